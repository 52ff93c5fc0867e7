/* One bed split over MPI ranks (src/split): a bed of 4,000 grains fallen into a cylinder and
 * still settling, stepped 2,000 steps by one process and by every rank of
 * MPI_COMM_WORLD together, must come out the same to the bit: every field of every grain,
 * the pair list in order with its history, the energy books, the time and the step. Then the
 * same bed with the hammer set down on it at 4 m/s: the grains, the hammer's motion and
 * forces (the same on every rank) and its contacts with their history. Then both mid-run,
 * loaded with their pair lists, which the split takes over without a build. Run under mpiexec
 * with 1, 2 and 3 ranks (tests/mpi.cmake). */
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "engine/engine.h"
#include "engine/hammer.h"
#include "scene/scene.h"
#include "sim/model.h"
#include "split/split.h"

/* the hammer case's steps: it lands at about step 50 and leaves at about 550, so its
 * contacts, loaded and unloading, are many at the end (at 2.9e-5 s a step) */
enum { GRAINS = 4000, FALL = 15000, STEPS = 2000, HAMMER_STEPS = 350 };

/* The test's scene: 4,000 of the paper's grains in a cylinder of the given diameter,
 * single-rate. */
static void make_scene(crater_scene *scene, crater_model *model, double diameter) {
  crater_scene_defaults(scene);
  scene->container_diameter = diameter;
  scene->particles_count = GRAINS;
  crater_model_from_scene(model, scene);
  model->levels = 0;
}

/* The bed, thrown down into a heap so that most grains touch, across the ranks' boundaries
 * too, and still settling. */
static void make_bed(crater_state *s, const crater_scene *scene, const crater_model *model) {
  crater_state_init(s);
  crater_lattice lattice;
  crater_lattice_from_scene(&lattice, scene);
  crater_error err = {0};
  CHECK(crater_bed_generate(s, model, &lattice, &err) == 0);
  for (int64_t i = 0; i < s->particles.count; i++) s->particles.v[3 * i + 2] = -3.0;
  for (int k = 0; k < FALL; k++) crater_step(s, model);
}

/* Field f of owners a and b, count elements: 1 when the bytes agree (what: named in a message
 * when they do not; NULL: quiet). */
static int same_field(void *a, void *b, const crater_field *f, int64_t count, const char *what) {
  const char *x = *crater_field_data(a, f), *y = *crater_field_data(b, f);
  if (!x || !y) return x == y;
  for (int64_t i = 0; i < count; i++)
    if (memcmp(x + (size_t)i * f->element_size, y + (size_t)i * f->element_size, f->element_size)) {
      if (what) fprintf(stderr, "%s %s differs first at %lld\n", what, f->name, (long long)i);
      return 0;
    }
  return 1;
}

/* The split's own ghost exchange but at one step, where it is left out: ghosts a step
 * behind. The comparison must see that. */
static const crater_domain_ops *true_ops;
static int64_t skip_at;
static void ghosts_but_once(crater_state *state, unsigned what) {
  if (state->step != skip_at) true_ops->ghosts(state, what);
}

/* The bed saved by rank 0, loaded by every rank; its first step builds the pair list, or
 * with keep_list set it steps on from the loaded list (a cached bed, a checkpoint), which
 * the split hands out without a build. */
static int keep_list;
static void load_bed(crater_state *s, const crater_model *model, const char *path) {
  crater_state_init(s);
  crater_error err = {0};
  int rc = crater_state_load(s, model, path, NULL, NULL, NULL, &err);
  CHECK(rc == 0);
  if (rc) fprintf(stderr, "%s\n", err.msg);
  if (!keep_list) s->need_rebuild = 1;
}

/* The bed at path, stepped `steps` steps by one process (after the build of its first) and
 * saved to out: mid-run, its pair list built and updated, as a checkpoint holds it. */
static void save_stepped(const crater_model *model, const char *path, int steps, const char *out) {
  static crater_state s;
  load_bed(&s, model, path);
  for (int k = 0; k < steps; k++) crater_step(&s, model);
  CHECK(!s.need_rebuild && s.profile.local_updates + s.profile.rebuilds > 1);
  crater_error err = {0};
  CHECK(crater_state_save(&s, out, "test_split_mpi", NULL, 0, &err) == 0);
  crater_state_free(&s);
}

/* The hammer's pose, motion and forces: what every rank integrates, and must hold alike. */
static uint64_t hammer_hash(const crater_hammer *h) {
  uint64_t k = CRATER_FNV64_BASIS;
  const double *parts[] = {h->x, h->v, h->w, h->q, h->angular_momentum, h->f, h->t};
  const size_t sizes[] = {3, 3, 3, 4, 3, 3, 3};
  for (size_t m = 0; m < sizeof sizes / sizeof sizes[0]; m++) k = crater_fnv64(k, parts[m], sizes[m] * sizeof(double));
  k = crater_fnv64(k, &h->particle_force_z, sizeof h->particle_force_z);
  return crater_fnv64(k, &h->elastic, sizeof h->elastic);
}

/* `steps` steps of the bed split over every rank, gathered on rank 0 into whole (the hammer's
 * contacts too, and rank 0's hammer); with faulty set, one ghost exchange left out. */
static uint64_t split_hammer; /* the split's hammer (hammer_hash), after its steps */
static crater_contact_stats split_stats; /* the settling test's figures of the split, chained over ranks */

static double hammer_y; /* where place_hammer put it (every rank) */

static void run_split(crater_state *whole, const crater_model *model, const char *path, int steps, int faulty,
                      int place) {
  static crater_state split;
  static crater_domain_ops broken;
  load_bed(&split, model, path);
  crater_split_begin(&split, model, MPI_COMM_WORLD);
  if (place) { /* a step, then the hammer placed on the split bed */
    crater_step(&split, model);
    crater_split_hammer_place(&split, model, 0.0, hammer_y, 0.002, 2.0);
  }
  if (faulty) {
    true_ops = split.domain.ops;
    broken = *true_ops;
    broken.ghosts = ghosts_but_once;
    skip_at = split.step + steps / 2;
    split.domain.ops = &broken;
  }
  int most_ranks = 0; /* the most ranks whose grains touched the hammer at one step */
  for (int k = 0; k < steps && !split.warning[0]; k++) {
    crater_step(&split, model);
    int touching = split.hammer.shares.count > 0, ranks_touching = 0;
    MPI_Allreduce(&touching, &ranks_touching, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
    if (ranks_touching > most_ranks) most_ranks = ranks_touching;
  }
  if (split.warning[0]) fprintf(stderr, "%s\n", split.warning);
  CHECK(split.warning[0] == 0);
  crater_contact_stats stats; /* collective: every rank computes them */
  crater_contact_stats_compute(&split, model, &stats);
  if (!faulty) split_stats = stats;
  crater_split_gather(&split, whole);
  if (split.hammer.active && !faulty) {
    /* every rank integrated the same hammer */
    uint64_t mine = hammer_hash(&split.hammer), lo = 0, hi = 0;
    MPI_Allreduce(&mine, &lo, 1, MPI_UINT64_T, MPI_MIN, MPI_COMM_WORLD);
    MPI_Allreduce(&mine, &hi, 1, MPI_UINT64_T, MPI_MAX, MPI_COMM_WORLD);
    CHECK(lo == hi);
    split_hammer = mine;
    int rank, ranks;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &ranks);
    if (rank == 0) printf("the grains of at most %d ranks touched the hammer at one step\n", most_ranks);
    if (rank == 0) CHECK(ranks == 1 || most_ranks >= 2); /* its contacts were added across ranks */
  }
  if (!faulty) {
    int rank;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    int64_t own = split.domain.own_hi - split.domain.own_lo, across = 0;
    for (int64_t k = 0; k < split.pairs.count; k++)
      across += split.pairs.dmax[k] > 0.0 && (crater_is_ghost(&split, split.pairs.a[k]) || crater_is_ghost(&split, split.pairs.b[k]));
    int64_t most = 0;
    MPI_Reduce(&across, &most, 1, MPI_INT64_T, MPI_MAX, 0, MPI_COMM_WORLD);
    if (rank == 0) {
      printf("rank 0 owns %lld grains and holds %lld ghosts; the most pairs touching across a rank's boundary %lld\n",
             (long long)own, (long long)(split.particles.count - own), (long long)most);
      int ranks;
      MPI_Comm_size(MPI_COMM_WORLD, &ranks);
      CHECK(ranks == 1 || most > 10); /* the ranks' grains touch */
    }
  }
  crater_split_end(&split);
  crater_state_free(&split);
}

/* 1 when the two files hold the same bytes. */
static int same_file(const char *a, const char *b) {
  FILE *x = fopen(a, "rb"), *y = fopen(b, "rb");
  int same = x && y;
  while (same) {
    int c = fgetc(x), d = fgetc(y);
    same = c == d;
    if (c == EOF || d == EOF) break;
  }
  if (x) fclose(x);
  if (y) fclose(y);
  return same;
}

/* 1 when every field of every grain and pair, the books, time and dt agree to the bit. */
static int same_state(const crater_state *a, const crater_state *b, int quiet) {
  if (a->particles.count != b->particles.count || a->pairs.count != b->pairs.count) return 0;
  int same = 1;
  for (int k = 0; k < crater_particle_field_count; k++)
    same &= same_field((void *)&a->particles, (void *)&b->particles, &crater_particle_fields[k], a->particles.count,
                       quiet ? NULL : "grain");
  for (int k = 0; k < crater_pair_field_count; k++)
    if (crater_pair_fields[k].kind != CRATER_FIELD_STEP)
      same &= same_field((void *)&a->pairs, (void *)&b->pairs, &crater_pair_fields[k], a->pairs.count,
                         quiet ? NULL : "pair");
  same &= !memcmp(&a->energy, &b->energy, sizeof a->energy);
  same &= a->time == b->time && a->step == b->step && a->dt == b->dt;
  return same;
}

/* The hammer, set down at 2 m/s on the shallow bed saved at path, where the lowest boundary
 * between the ranks' ranges lies: on the row of cells of the grain that will start the second
 * non-empty range
 * (ranges are cut at multiples of 1,024 grains, as split.c cuts them, in the order the first
 * build gives, which one step of one process shows). The bed is about one grain deep, so
 * ranges meet along a line across it, and the hammer's contacts are with the grains of two
 * ranks, summed in the one-process order over them. */
static void place_hammer(crater_state *bed, const crater_model *model, const char *path, int ranks) {
  static crater_state probe;
  load_bed(&probe, model, path);
  crater_step(&probe, model);
  const int64_t n = probe.particles.count, B = CRATER_PARTICLE_BLOCK;
  int64_t at = n / 2;
  for (int r = 1; r < ranks; r++) {
    int64_t b = (n * r / ranks + B / 2) / B * B;
    if (b > 0 && b < n) { at = b; break; }
  }
  /* the grains below `at` fill the rows of cells below its row and its row up to it: the
   * hammer on the axis across its row covers rows of both ranges */
  const double y = probe.particles.x[3 * at + 1];
  printf("the hammer over grain %lld's row of cells, at (0, %.3f) m\n", (long long)at, y);
  crater_hammer_place(bed, model, 0.0, y, 0.002, 2.0);
  hammer_y = y;
  crater_state_free(&probe);
}

/* One case: the bed saved at path, stepped STEPS (HAMMER_STEPS) steps by one process (rank 0) and by every
 * rank split; with the hammer, its contacts and motion too. */
/* hammer: 0 none, 1 in the saved bed, 2 placed after a first step of the split bed (one
 * process: after its first step) */
static void compare(const crater_model *model, const char *path, int hammer) {
  int rank, ranks;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  static crater_state one, whole, broken;
  const int steps = hammer ? HAMMER_STEPS : STEPS;
  if (rank == 0) {
    load_bed(&one, model, path);
    if (hammer == 2) crater_step(&one, model), crater_hammer_place(&one, model, 0.0, hammer_y, 0.002, 2.0);
    for (int k = 0; k < steps; k++) crater_step(&one, model);
  }
  crater_state_init(&whole);
  crater_state_init(&broken);
  run_split(&whole, model, path, steps, 0, hammer == 2);
  if (ranks > 1 && !hammer) run_split(&broken, model, path, steps, 1, 0);
  if (rank == 0) {
    /* the reference exercised what the split replays: full builds (with reorders), local
     * updates, and contacts */
    int64_t touching = 0;
    for (int64_t k = 0; k < one.pairs.count; k++) touching += one.pairs.dmax[k] > 0.0;
    printf("%d ranks%s%s: %lld grains, %lld pairs (%lld touching), %lld builds, %lld local updates\n", ranks,
           hammer == 2 ? ", the hammer placed on the split bed" : hammer ? ", the hammer" : "",
           keep_list ? ", from a loaded pair list" : "", (long long)one.particles.count, (long long)one.pairs.count,
           (long long)touching, (long long)one.profile.rebuilds, (long long)one.profile.local_updates);
    if (!hammer) {
      CHECK(one.profile.rebuilds > 16);
      CHECK(one.profile.local_updates > 0);
      CHECK(touching > GRAINS / 2);
    }
    CHECK(same_state(&whole, &one, 0));
    /* what a checkpoint holds: the gathered split bed saved by rank 0 is the one-process
     * state file, byte for byte */
    char one_file[96], split_file[96];
    snprintf(one_file, sizeof one_file, "test_split_mpi_%d_one.state", ranks);
    snprintf(split_file, sizeof split_file, "test_split_mpi_%d_split.state", ranks);
    crater_error err = {0};
    CHECK(crater_state_save(&one, one_file, "checkpoint", NULL, 0, &err) == 0);
    CHECK(crater_state_save(&whole, split_file, "checkpoint", NULL, 0, &err) == 0);
    CHECK(same_file(one_file, split_file));
    remove(one_file), remove(split_file);
    /* the settling test's sums over every pair and grain, chained over the ranks */
    crater_contact_stats stats;
    crater_contact_stats_compute(&one, model, &stats);
    printf("  contacts %lld, at walls %lld, mean contact force %.6g N, mean unbalanced %.6g N\n",
           (long long)stats.contacts, (long long)stats.wall_contacts, stats.mean_contact_force,
           stats.mean_unbalanced_force);
    CHECK(stats.contacts > 0 && !memcmp(&stats, &split_stats, sizeof stats));
    if (hammer) {
      /* the split's gathered in the one-process order */
      const crater_hammer_contact_list *a = &one.hammer.contacts, *b = &whole.hammer.contacts;
      printf("  the hammer: %zu contacts at the end, %zu on the ranks; hammer at z = %.4f m, v = %.4f m/s\n", a->count,
             b->count, one.hammer.x[2], one.hammer.v[2]);
      CHECK(a->count > 0); /* it is in the bed (10 or 11 contacts, as rounding falls), so the lists compared are not empty */
      int same = a->count == b->count;
      for (size_t k = 0; same && k < a->count; k++) {
        const crater_hammer_contact *x = &a->data[k], *y = &b->data[k];
        same = x->particle_id == y->particle_id && x->pebble == y->pebble && !memcmp(x->shear, y->shear, sizeof x->shear) &&
               !memcmp(&x->dmax, &y->dmax, sizeof x->dmax) && !memcmp(x->roll, y->roll, sizeof x->roll);
      }
      CHECK(same); /* the same contacts, with the same history */
      CHECK(hammer_hash(&one.hammer) == split_hammer);
    }
    /* and the comparison sees a fault: one ghost exchange left out */
    if (ranks > 1 && !hammer) CHECK(!same_state(&broken, &one, 1));
  }
  crater_state_free(&one), crater_state_free(&whole), crater_state_free(&broken);
}

int main(int argc, char **argv) {
  MPI_Init(&argc, &argv);
  int rank, ranks;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  /* a deep bed (1.4 m across); a shallow one (5 m across, about one grain deep: ranks' ranges
   * meet along lines across it, and a local update of the pair list can change the pairs of
   * one rank's moved grains and not another's); the shallow one with the hammer, whose
   * contacts then reach the grains of more than one rank */
  crater_model model, wide;
  char path[64], shallow_path[64], hammer_path[64], mid_path[64], mid_hammer_path[64];
  snprintf(path, sizeof path, "test_split_mpi_%d.state", ranks);
  snprintf(shallow_path, sizeof shallow_path, "test_split_mpi_%d_shallow.state", ranks);
  snprintf(hammer_path, sizeof hammer_path, "test_split_mpi_%d_hammer.state", ranks);
  snprintf(mid_path, sizeof mid_path, "test_split_mpi_%d_mid.state", ranks);
  snprintf(mid_hammer_path, sizeof mid_hammer_path, "test_split_mpi_%d_mid_hammer.state", ranks);
  crater_scene scene, wide_scene;
  make_scene(&scene, &model, 1.4);
  make_scene(&wide_scene, &wide, 5.0);
  if (rank == 0) {
    static crater_state bed;
    crater_error err = {0};
    make_bed(&bed, &scene, &model);
    CHECK(crater_state_save(&bed, path, "test_split_mpi", NULL, 0, &err) == 0);
    crater_state_free(&bed);
    make_bed(&bed, &wide_scene, &wide);
    CHECK(crater_state_save(&bed, shallow_path, "test_split_mpi", NULL, 0, &err) == 0);
    place_hammer(&bed, &wide, shallow_path, ranks);
    CHECK(crater_state_save(&bed, hammer_path, "test_split_mpi", NULL, 0, &err) == 0);
    crater_state_free(&bed);
    save_stepped(&model, path, 300, mid_path);
    save_stepped(&wide, hammer_path, 100, mid_hammer_path);
  }
  MPI_Barrier(MPI_COMM_WORLD);
  MPI_Bcast(&hammer_y, 1, MPI_DOUBLE, 0, MPI_COMM_WORLD);
  compare(&model, path, 0);
  compare(&wide, shallow_path, 0);
  compare(&wide, hammer_path, 1);
  compare(&wide, shallow_path, 2);
  /* the deep bed and the hammer's, mid-run: the split takes over the loaded pair list */
  keep_list = 1;
  compare(&model, mid_path, 0);
  compare(&wide, mid_hammer_path, 1);
  if (rank == 0) remove(path), remove(shallow_path), remove(hammer_path), remove(mid_path), remove(mid_hammer_path);
  int failed = check_failures, any = 0;
  MPI_Allreduce(&failed, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  MPI_Finalize();
  return any ? 1 : check_exit("test_split_mpi");
}
