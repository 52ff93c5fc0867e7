/* Many-particle properties of the engine: the cell-grid pair list equals brute force, local
 * updates of it for a few fast grains miss no contact, the energy balance of a settling bed
 * closes (an elastic bed's energy, summed independently: test_engine_conservation), results are bit-identical at 1 and 2 threads,
 * and a run continued from a saved state equals a run that never stopped. */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "engine_fixture.h"
#include "engine/engine.h"
#include "scene/scene.h"
#include "sim/model.h"

static void small_scene(crater_scene *scene, int64_t count) {
  crater_scene_defaults(scene);
  scene->container_diameter = 0.6;
  scene->particles_count = count;
}

static void make_bed(crater_state *s, crater_model *model, const crater_scene *scene) {
  crater_model_from_scene(model, scene);
  crater_state_init(s);
  crater_error err = {0};
  crater_lattice lattice;
  crater_lattice_from_scene(&lattice, scene);
  int rc = crater_bed_generate(s, model, &lattice, &err);
  CHECK(rc == 0);
}

static int cmp_pair(const void *pa, const void *pb) {
  const int64_t *a = pa, *b = pb;
  return a[0] < b[0] ? -1 : a[0] > b[0] ? 1 : a[1] < b[1] ? -1 : a[1] > b[1];
}

/* Pairs as sorted (id, id) lists. */
static int64_t *pair_ids(const crater_state *s, int64_t n, const int32_t *a, const int32_t *b) {
  int64_t *ids = malloc((size_t)(2 * n + 1) * sizeof(int64_t));
  for (int64_t k = 0; k < n; k++) {
    ids[2 * k] = s->particles.id[a[k]];
    ids[2 * k + 1] = s->particles.id[b[k]];
  }
  qsort(ids, (size_t)n, 2 * sizeof(int64_t), cmp_pair);
  return ids;
}

static void test_grid_equals_brute_force(void) {
  crater_model model;
  crater_state s;
  crater_scene scene;
  small_scene(&scene, 1500);
  make_bed(&s, &model, &scene);
  /* polydisperse and jumbled: random radii and positions, as after breakage */
  crater_rng rng;
  crater_rng_init(&rng, 7, 99);
  for (int64_t i = 0; i < s.particles.count; i++) {
    s.particles.radius[i] = 0.01 + 0.03 * crater_rng_uniform(&rng);
    for (int c = 0; c < 3; c++) s.particles.x[3 * i + c] = 0.6 * crater_rng_uniform(&rng);
  }
  for (int threads = 1; threads <= 2; threads++) {
    omp_set_num_threads(threads);
    s.profile.rebuilds = 1; /* no reorder: compare on the same dense indices */
    crater_neighbor_build(&s, &model);
    int32_t *ba, *bb;
    int64_t nb = crater_pairs_brute_force(&s, model.skin, &ba, &bb);
    CHECK(nb == s.pairs.count);
    CHECK(nb > 1000);
    if (nb == s.pairs.count) {
      int64_t *g = pair_ids(&s, nb, s.pairs.a, s.pairs.b), *f = pair_ids(&s, nb, ba, bb);
      CHECK(memcmp(g, f, (size_t)(2 * nb) * sizeof(int64_t)) == 0);
      free(g), free(f);
    }
    for (int64_t k = 0; k < s.pairs.count; k++) CHECK(s.particles.id[s.pairs.a[k]] < s.particles.id[s.pairs.b[k]]);
    free(ba), free(bb);
  }
  /* and after a reorder by cell, the same set of id pairs */
  s.profile.rebuilds = 0;
  crater_neighbor_build(&s, &model);
  int32_t *ba, *bb;
  int64_t nb = crater_pairs_brute_force(&s, model.skin, &ba, &bb);
  CHECK(nb == s.pairs.count);
  if (nb == s.pairs.count) {
    int64_t *g = pair_ids(&s, nb, s.pairs.a, s.pairs.b), *f = pair_ids(&s, nb, ba, bb);
    CHECK(memcmp(g, f, (size_t)(2 * nb) * sizeof(int64_t)) == 0);
    free(g), free(f);
  }
  free(ba), free(bb);
  crater_state_free(&s);
}

/* Settling: gravity does work, damping, hysteresis and friction dissipate it. */
static void test_energy_balance(void) {
  omp_set_num_threads(2);
  crater_model model;
  crater_state s;
  crater_scene scene;
  small_scene(&scene, 600);
  make_bed(&s, &model, &scene);
  crater_energy_reset(&s, &model);
  for (int i = 0; i < 20000; i++) crater_step(&s, &model);
  const crater_energy *e = &s.energy;
  double input = crater_energy_input(e);
  double residual = crater_energy_residual(e);
  printf("settling energy: in %.6g J, kinetic %.4g, elastic %.4g, damping %.4g, hysteresis %.4g, friction %.4g, residual %.3g (%.3g %%)\n",
         input, e->kinetic, e->elastic, e->damping, e->hysteresis, e->friction, residual, 100 * residual / input);
  CHECK(input > 0);
  CHECK(e->damping > 0 && e->hysteresis > 0 && e->friction > 0);
  /* the README's claim: under 0.01 % of the energy put in (0.0032 % measured here) */
  CHECK(fabs(residual) < 1e-4 * input);
  crater_state_free(&s);
}

static void run_steps(crater_state *s, const crater_model *model, int steps) {
  for (int i = 0; i < steps; i++) crater_step(s, model);
}

static int same_state(const crater_state *a, const crater_state *b) {
  int64_t n = a->particles.count;
  if (n != b->particles.count) return 0;
  return memcmp(a->particles.x, b->particles.x, (size_t)n * 3 * sizeof(double)) == 0 &&
         memcmp(a->particles.v, b->particles.v, (size_t)n * 3 * sizeof(double)) == 0 &&
         memcmp(a->particles.w, b->particles.w, (size_t)n * 3 * sizeof(double)) == 0 &&
         memcmp(a->particles.id, b->particles.id, (size_t)n * sizeof(int64_t)) == 0 &&
         memcmp(&a->energy, &b->energy, sizeof a->energy) == 0;
}

/* The Verlet list's promise, checked by brute force: every pair of grains closer than
 * r_a + r_b + skin - d_a - d_b (d: how far each moved from its reference position) is listed,
 * so no contact can begin unseen before the next update. Also: sorted by lower dense index
 * (the force stage's plan needs it), lower id first, no pair twice. Returns the pairs missed. */
static int64_t verlet_misses(const crater_state *s, const crater_model *model) {
  const crater_particles *p = &s->particles;
  const crater_pairs *pr = &s->pairs;
  int64_t n = p->count, misses = 0;
  unsigned char *listed = calloc((size_t)(n * n), 1);
  for (int64_t k = 0; k < pr->count; k++) {
    int32_t a = pr->a[k], b = pr->b[k], lo = a < b ? a : b, hi = a < b ? b : a;
    CHECK(p->id[a] < p->id[b]);
    if (k > 0) CHECK((pr->a[k - 1] < pr->b[k - 1] ? pr->a[k - 1] : pr->b[k - 1]) <= lo);
    CHECK(!listed[lo * n + hi]);
    listed[lo * n + hi] = 1;
  }
  double drift[4096];
  CHECK(n <= 4096);
  for (int64_t i = 0; i < n && i < 4096; i++) {
    const double *x = &p->x[3 * i], *xb = &p->x_build[3 * i];
    drift[i] = sqrt((x[0] - xb[0]) * (x[0] - xb[0]) + (x[1] - xb[1]) * (x[1] - xb[1]) + (x[2] - xb[2]) * (x[2] - xb[2]));
    CHECK(drift[i] <= 0.5 * model->skin * (1 + 1e-9) + 3.0 * 3.0 * s->dt); /* the trigger, one step late at most */
  }
  for (int64_t i = 0; i < n && i < 4096; i++)
    for (int64_t j = i + 1; j < n; j++) {
      const double *xi = &p->x[3 * i], *xj = &p->x[3 * j];
      double d = sqrt((xi[0] - xj[0]) * (xi[0] - xj[0]) + (xi[1] - xj[1]) * (xi[1] - xj[1]) + (xi[2] - xj[2]) * (xi[2] - xj[2]));
      if (d < p->radius[i] + p->radius[j] + model->skin - drift[i] - drift[j] && !listed[i * n + j]) misses++;
    }
  free(listed);
  return misses;
}

/* A bed at rest without gravity, and a few grains shot through it: most of the list's updates
 * are local ones, for the grains that moved, and the list keeps its promise at every step,
 * with the same results at 1 and 2 threads. */
static void test_local_updates(void) {
  crater_scene scene;
  small_scene(&scene, 600);
  crater_model model;
  crater_state run[2];
  for (int threads = 1; threads <= 2; threads++) {
    crater_state *s = &run[threads - 1];
    omp_set_num_threads(threads);
    make_bed(s, &model, &scene);
    model.gravity_vector[2] = 0.0;
    crater_rng rng;
    crater_rng_init(&rng, 3, 5);
    /* most grains drift slowly, each at its own speed (so that some have moved almost as far
     * as a local update allows when a fast one calls for it) */
    for (int64_t i = 0; i < s->particles.count; i++)
      for (int c = 0; c < 3; c++) s->particles.v[3 * i + c] = 0.02 * (2.0 * crater_rng_uniform(&rng) - 1.0);
    for (int k = 0; k < 8; k++) {
      int64_t i = (int64_t)(crater_rng_uniform(&rng) * (double)s->particles.count);
      for (int c = 0; c < 3; c++) s->particles.v[3 * i + c] = 3.0 * (2.0 * crater_rng_uniform(&rng) - 1.0);
    }
    int64_t misses = 0, changed = 0, builds = s->profile.rebuilds;
    crater_state resumed;
    crater_state_init(&resumed);
    for (int step = 0; step < 3000; step++) {
      if (step == 1000 && threads == 2) { /* a state saved between local updates goes on the same */
        crater_error err = {0};
        CHECK(crater_state_save(s, "test_engine_bed_local.state", "", NULL, 0, &err) == 0);
        CHECK(crater_state_load(&resumed, &model, "test_engine_bed_local.state", NULL, NULL, NULL, &err) == 0);
        remove("test_engine_bed_local.state");
        CHECK(s->profile.local_updates > 0);
      }
      int64_t before = s->pairs.count, local = s->profile.local_updates, full = s->profile.rebuilds;
      int going = step >= 1000 && threads == 2; /* the resumed copy steps beside */
      if (step == 2000) /* too many for a local update */
        for (int k = 0; k < 200; k++) {
          s->particles.v[3 * (3 * k) + 2] = 0.5;
          if (going) resumed.particles.v[3 * (3 * k) + 2] = 0.5;
        }
      crater_step(s, &model);
      if (going) crater_step(&resumed, &model);
      if (threads == 1) misses += verlet_misses(s, &model);
      changed += s->profile.local_updates > local && s->profile.rebuilds == full && s->pairs.count != before;
    }
    printf("local updates at %d thread(s): %lld local, %lld full, %lld of them changed the pairs; %lld pairs missed\n",
           threads, (long long)s->profile.local_updates, (long long)(s->profile.rebuilds - builds), (long long)changed,
           (long long)misses);
    CHECK(misses == 0);
    CHECK(s->profile.local_updates > 20);
    CHECK(changed > 5);
    CHECK(s->profile.rebuilds - builds > 1); /* and full builds when too many moved */
    if (threads == 2) {
      CHECK(same_state(s, &resumed));
      crater_state_free(&resumed);
    }
  }
  CHECK(same_state(&run[0], &run[1]));
  crater_state_free(&run[0]), crater_state_free(&run[1]);
}

/* The margin of a local update, by hand: grain j has moved 0.2 skin away from grain s (less
 * than a local update's 0.25), s has moved 0.6 skin towards it and calls for an update, which
 * leaves them 2r + 1.1 skin apart. Then j goes back to where it was: they are 2r + 0.9 skin
 * apart, neither has moved from its reference, so the pair must be listed; a local update
 * that searched only r_s + r_j + skin around s would have left it out. A pair in contact keeps
 * its history when one of its grains is found again. */
static void test_local_update_margin(void) {
  crater_model model = fixture_model(1e5, 1.0, 0.0, 0.0, 0.0);
  crater_state s;
  crater_state_init(&s);
  const double r = 0.01, skin = model.skin;
  for (int k = 0; k < 200; k++) { /* bystanders, far away: a local update needs a bed around it */
    double x[3] = {1.0 + 0.05 * k, 0.0, 0.0};
    crater_particle_add(&s, &model, x, r);
  }
  double xj[3] = {0.0, 0.0, 0.0}, xs[3] = {2 * r + 1.5 * skin, 0.0, 0.0};
  crater_particle_add(&s, &model, xj, r), crater_particle_add(&s, &model, xs, r);
  /* and a pair in contact, with history, whose one grain moves on (it must keep the history) */
  double xa[3] = {0.0, 0.5, 0.0}, xb[3] = {1.9 * r, 0.5, 0.0};
  crater_particle_add(&s, &model, xa, r), crater_particle_add(&s, &model, xb, r);
  crater_neighbor_build(&s, &model);
  CHECK(s.pairs.count == 1);
  s.pairs.dmax[0] = 0.1 * r, s.pairs.shear[0] = 1.5;
  const int64_t *at = s.particles.index_of_id; /* dense indices, reordered by cell */
  s.particles.x[3 * at[200]] = -0.2 * skin;
  s.particles.x[3 * at[201]] = 2 * r + 0.9 * skin;
  s.particles.x[3 * at[203] + 1] += 0.3 * skin;
  s.max_drift2 = (0.6 * skin) * (0.6 * skin);
  crater_neighbor_update(&s, &model);
  CHECK(s.profile.local_updates == 1 && s.profile.rebuilds == 1);
  s.particles.x[3 * at[200]] = 0.0;
  CHECK(verlet_misses(&s, &model) == 0);
  CHECK(s.pairs.count == 2);
  int kept = 0;
  for (int64_t k = 0; k < s.pairs.count; k++)
    if (s.particles.id[s.pairs.a[k]] == 202) kept = s.pairs.dmax[k] == 0.1 * r && s.pairs.shear[3 * k] == 1.5;
  CHECK(kept);
  crater_state_free(&s);
}

static void test_threads_bit_identical(void) {
  crater_scene scene;
  small_scene(&scene, 800);
  crater_model model;
  crater_state one, two;
  omp_set_num_threads(1);
  make_bed(&one, &model, &scene);
  run_steps(&one, &model, 3000);
  omp_set_num_threads(2);
  make_bed(&two, &model, &scene);
  run_steps(&two, &model, 1500);
  /* the cuts between the threads follow measured time; pretend range 0 was 5 times slower,
   * which moves its cut down: nothing may change but the speed */
  int64_t cut_before = two.plan.cut[1];
  two.plan.range_seconds[0] = 5.0, two.plan.range_seconds[1] = 1.0;
  two.plan.range_steps = 1000, two.plan.threads = 0;
  run_steps(&two, &model, 1);
  printf("cut between 2 threads: particle %lld, then %lld after a made-up imbalance (of %lld)\n",
         (long long)cut_before, (long long)two.plan.cut[1], (long long)two.particles.count);
  CHECK(two.plan.cut[1] < cut_before);
  run_steps(&two, &model, 1499);
  CHECK(one.profile.rebuilds > 5);
  CHECK(one.plan.crossing == 0 && two.plan.cut_threads == 2 && two.plan.crossing > 0); /* really split */
  CHECK(same_state(&one, &two));
  crater_state_free(&one), crater_state_free(&two);
}

static void test_continue_from_saved_state(void) {
  crater_scene scene;
  small_scene(&scene, 500);
  crater_model model;
  crater_state straight, saved;
  omp_set_num_threads(2);
  make_bed(&straight, &model, &scene);
  run_steps(&straight, &model, 1500);
  crater_error err = {0};
  const char *path = "test_engine_bed.state";
  CHECK(crater_state_save(&straight, path, "tag text", "xy", 2, &err) == 0);
  run_steps(&straight, &model, 1500);

  crater_state_init(&saved);
  char *tag = NULL;
  void *extra = NULL;
  size_t extra_size = 0;
  omp_set_num_threads(1); /* and with another thread count */
  CHECK(crater_state_load(&saved, &model, path, &tag, &extra, &extra_size, &err) == 0);
  CHECK(tag && strcmp(tag, "tag text") == 0);
  CHECK(extra_size == 2 && memcmp(extra, "xy", 2) == 0);
  run_steps(&saved, &model, 1500);
  CHECK(same_state(&straight, &saved));
  free(tag), free(extra);

  /* a damaged file is refused */
  FILE *fp = fopen(path, "r+b");
  fseek(fp, 100, SEEK_SET);
  fputc('!', fp);
  fclose(fp);
  crater_state bad;
  crater_state_init(&bad);
  CHECK(crater_state_load(&bad, &model, path, NULL, NULL, NULL, &err) != 0);
  CHECK_STR_CONTAINS(err.msg, "checksum");
  crater_state_free(&bad);
  remove(path);
  crater_state_free(&straight), crater_state_free(&saved);
}

/* particles.psd: uniform. Every radius lies in [radius_min, radius]; the mass passing at the
 * middle diameter is 1/2, as a grading linear in diameter has it (20,000 grains: the
 * estimate's standard deviation is 0.004, measured over 100 seeds, so 0.02 is five of them);
 * a quarter of the way, 1/4. The sites are the monodisperse bed's, exactly: the radii come
 * from a stream of their own. */
static void test_graded_bed(void) {
  crater_scene scene;
  crater_scene_defaults(&scene);
  scene.container_diameter = 3.5;
  scene.particles_count = 20000;
  crater_state mono, graded;
  crater_model model;
  make_bed(&mono, &model, &scene);
  crater_model_free(&model);
  scene.particles_psd = PSD_UNIFORM;
  scene.particles_radius_min = 0.02;
  make_bed(&graded, &model, &scene);
  CHECK(graded.particles.count == 20000 && mono.particles.count == 20000);
  double r_lo = INFINITY, r_hi = 0, total = 0, half = 0, quarter = 0;
  int same_sites = 1;
  for (int64_t i = 0; i < graded.particles.count; i++) {
    double r = graded.particles.radius[i], m = graded.particles.mass[i];
    r_lo = fmin(r_lo, r), r_hi = fmax(r_hi, r);
    total += m;
    if (2 * r < 0.06) half += m;
    if (2 * r < 0.05) quarter += m;
    for (int c = 0; c < 3; c++) same_sites &= graded.particles.x[3 * i + c] == mono.particles.x[3 * i + c];
    CHECK(mono.particles.radius[i] == 0.04);
  }
  CHECK(r_lo >= 0.02 && r_hi <= 0.04 && r_lo < 0.0201 && r_hi > 0.0399);
  CHECK_NEAR(half / total, 0.5, 0.02);
  CHECK_NEAR(quarter / total, 0.25, 0.02);
  CHECK(same_sites);
  crater_state_free(&mono);
  crater_state_free(&graded);
  crater_model_free(&model);
}

int main(void) {
  test_graded_bed();
  /* small beds: lower the grain so that two threads really share the work */
  crater_engine_set_thread_grain(64);
  test_grid_equals_brute_force();
  test_energy_balance();
  test_threads_bit_identical();
  test_local_updates();
  test_local_update_margin();
  test_continue_from_saved_state();
  return check_exit("test_engine_bed");
}
