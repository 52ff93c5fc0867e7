/* One bed split over MPI ranks (src/split): a bed of 4,000 grains fallen into a cylinder and
 * still settling, stepped 2,000 steps by one process and by every rank of
 * MPI_COMM_WORLD together, must come out the same to the bit: every field of every grain,
 * the pair list in order with its history, the energy books, the time and the step. Run
 * under mpiexec with 1, 2 and 3 ranks (tests/mpi.cmake). */
#include <mpi.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "engine/engine.h"
#include "scene/scene.h"
#include "sim/model.h"
#include "split/split.h"

enum { GRAINS = 4000, FALL = 15000, STEPS = 2000 };

/* The test's scene: 4,000 of the paper's grains in a 1.4 m cylinder, single-rate. */
static void make_scene(crater_scene *scene, crater_model *model) {
  crater_scene_defaults(scene);
  scene->container_diameter = 1.4;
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
static void ghosts_but_once(crater_state *state) {
  if (state->step != skip_at) true_ops->ghosts(state);
}

/* The bed saved by rank 0, loaded by every rank; its first step builds the pair list. */
static void load_bed(crater_state *s, const crater_model *model, const char *path) {
  crater_state_init(s);
  crater_error err = {0};
  int rc = crater_state_load(s, model, path, NULL, NULL, NULL, &err);
  CHECK(rc == 0);
  if (rc) fprintf(stderr, "%s\n", err.msg);
  s->need_rebuild = 1;
}

/* STEPS steps of the bed split over every rank, gathered on rank 0 into whole; with
 * faulty set, one ghost exchange left out. */
static void run_split(crater_state *whole, const crater_model *model, const char *path, int faulty) {
  static crater_state split;
  static crater_domain_ops broken;
  load_bed(&split, model, path);
  crater_error err = {0};
  CHECK(crater_split_begin(&split, model, MPI_COMM_WORLD, &err) == 0);
  if (faulty) {
    true_ops = split.domain.ops;
    broken = *true_ops;
    broken.ghosts = ghosts_but_once;
    skip_at = split.step + STEPS / 2;
    split.domain.ops = &broken;
  }
  for (int k = 0; k < STEPS && !split.warning[0]; k++) crater_step(&split, model);
  if (split.warning[0]) fprintf(stderr, "%s\n", split.warning);
  CHECK(split.warning[0] == 0);
  crater_split_gather(&split, whole);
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
      CHECK(ranks == 1 || most > 20); /* the ranks' grains touch */
    }
  }
  crater_split_end(&split);
  crater_state_free(&split);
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

int main(int argc, char **argv) {
  MPI_Init(&argc, &argv);
  int rank, ranks;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  static crater_state one, whole, broken;
  crater_model model;
  char path[64];
  snprintf(path, sizeof path, "test_split_mpi_%d.state", ranks);
  crater_scene scene;
  make_scene(&scene, &model);
  if (rank == 0) {
    make_bed(&one, &scene, &model);
    crater_error err = {0};
    CHECK(crater_state_save(&one, path, "test_split_mpi", NULL, 0, &err) == 0);
    crater_state_free(&one);
  }
  MPI_Barrier(MPI_COMM_WORLD);

  /* one process: the reference */
  if (rank == 0) {
    load_bed(&one, &model, path);
    for (int k = 0; k < STEPS; k++) crater_step(&one, &model);
  }
  crater_state_init(&whole);
  crater_state_init(&broken);
  run_split(&whole, &model, path, 0);
  if (ranks > 1) run_split(&broken, &model, path, 1);

  if (rank == 0) {
    /* the reference exercised what the split replays: full builds (with reorders), local
     * updates, and contacts */
    int64_t touching = 0;
    for (int64_t k = 0; k < one.pairs.count; k++) touching += one.pairs.dmax[k] > 0.0;
    printf("%d ranks: %lld grains, %lld pairs (%lld touching), %lld builds, %lld local updates\n", ranks,
           (long long)one.particles.count, (long long)one.pairs.count, (long long)touching,
           (long long)one.profile.rebuilds, (long long)one.profile.local_updates);
    CHECK(one.profile.rebuilds > 16);
    CHECK(one.profile.local_updates > 0);
    CHECK(touching > GRAINS / 2);
    CHECK(same_state(&whole, &one, 0));
    /* and the comparison sees a fault: one ghost exchange left out */
    if (ranks > 1) CHECK(!same_state(&broken, &one, 1));
    remove(path);
  }
  int failed = check_failures, any = 0;
  MPI_Allreduce(&failed, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  MPI_Finalize();
  return any ? 1 : check_exit("test_split_mpi");
}
