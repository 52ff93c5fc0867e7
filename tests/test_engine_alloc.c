/* No allocation inside a time step in the steady state: once the stages' buffers are large
 * enough, a step that leaves the pair list as it is allocates nothing, with everything a step
 * can run (pair forces split between two threads, relaxing siblings, the hammer's search and
 * contacts); a step that builds or patches the pair list allocates only to grow a buffer.
 * The test links with -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc and counts the calls
 * while it steps. */
#include <omp.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>

#include "check.h"
#include "engine/engine.h"
#include "scene/scene.h"
#include "sim/model.h"

void *__real_malloc(size_t n);
void *__real_calloc(size_t n, size_t size);
void *__real_realloc(void *p, size_t n);

static atomic_long allocations;
static atomic_int counting;

void *__wrap_malloc(size_t n) {
  if (atomic_load(&counting)) atomic_fetch_add(&allocations, 1);
  return __real_malloc(n);
}
void *__wrap_calloc(size_t n, size_t size) {
  if (atomic_load(&counting)) atomic_fetch_add(&allocations, 1);
  return __real_calloc(n, size);
}
void *__wrap_realloc(void *p, size_t n) {
  if (atomic_load(&counting)) atomic_fetch_add(&allocations, 1);
  return __real_realloc(p, n);
}

/* Steps n times; returns the allocations of the steps that left the pair list alone, and adds
 * those of the others to *at_changes. */
static long steps_allocating(crater_state *s, const crater_model *m, int n, long *at_changes, int *changes) {
  long steady = 0;
  for (int k = 0; k < n; k++) {
    int64_t builds = s->profile.rebuilds, local = s->profile.local_updates;
    atomic_store(&allocations, 0);
    atomic_store(&counting, 1);
    crater_step(s, m);
    atomic_store(&counting, 0);
    long a = atomic_load(&allocations);
    if (s->profile.rebuilds != builds || s->profile.local_updates != local) *at_changes += a, ++*changes;
    else steady += a;
  }
  return steady;
}

/* A block of grains on the platen, each touching its neighbours (a simple cubic lattice a
 * hair closer than touching): in contact from the first step, so nothing needs to settle. */
static void lattice_bed(crater_state *s, const crater_model *m, double r, int side, int layers) {
  int64_t n = (int64_t)side * side * layers;
  double *x = malloc((size_t)n * sizeof(double)), *y = malloc((size_t)n * sizeof(double));
  double *z = malloc((size_t)n * sizeof(double)), *radius = malloc((size_t)n * sizeof(double));
  double spacing = 1.999 * r;
  int64_t k = 0;
  for (int l = 0; l < layers; l++)
    for (int j = 0; j < side; j++)
      for (int i = 0; i < side; i++, k++) {
        x[k] = (i - 0.5 * (side - 1)) * spacing, y[k] = (j - 0.5 * (side - 1)) * spacing;
        z[k] = 0.999 * r + l * spacing, radius[k] = r;
      }
  crater_grains grains = {n, x, y, z, radius, NULL};
  crater_error err = {0};
  CHECK(crater_bed_from_grains(s, m, &grains, &err) == 0);
  free(x), free(y), free(z), free(radius);
}

int main(void) {
  omp_set_num_threads(2);
  crater_engine_set_thread_grain(100); /* 500 grains: the force stage splits between two threads */
  crater_scene scene;
  crater_scene_defaults(&scene);
  scene.container_diameter = 1.2;
  scene.hammer_diameter = 0.3;
  scene.breakage_dispersal = DISPERSAL_RELAXED;
  crater_model model;
  crater_model_from_scene(&model, &scene);
  model.strength.relax_time = 1.0; /* siblings relax through the whole test */
  crater_state s;
  crater_state_init(&s);
  lattice_bed(&s, &model, 0.04, 10, 5);
  crater_energy_reset(&s, &model);
  for (int k = 0; k < 200; k++) crater_step(&s, &model);
  /* the hammer set down on the bed, and a few grains made weak enough to break now */
  crater_hammer_place(&s, &model, 0.0, 0.0, 1e-4, 0.0);
  for (int64_t i = 0; i < s.particles.count; i += s.particles.count / 8) s.particles.strength[i] = 1e-12;
  int64_t broken = crater_breakage_check(&s, &model, NULL);
  long at_changes = 0;
  int changes = 0;
  steps_allocating(&s, &model, 1500, &at_changes, &changes); /* buffers grow to size */
  int64_t split_before = s.profile.split_steps;
  at_changes = 0, changes = 0;
  long steady = steps_allocating(&s, &model, 1000, &at_changes, &changes);
  printf("%lld grains broken, %lld relaxing pairs, %zu hammer contacts; %ld allocations in steps that "
         "kept the pair list, %ld in the %d that changed it\n",
         (long long)broken, (long long)s.relax.count, s.hammer.contacts.count, steady, at_changes, changes);
  CHECK(broken > 0 && s.relax.count > 0 && s.hammer.active && s.hammer.contacts.count > 0);
  CHECK(s.profile.split_steps - split_before == 1000);
  CHECK(steady == 0);
  CHECK(at_changes <= changes); /* at most one growth a change, and seldom that */
  /* without rolling resistance its history arrays are not held at all */
  CHECK(!(s.particles.held & CRATER_HOLD_ROLLING) && !s.particles.platen_roll && !s.particles.cylinder_roll && !s.pairs.roll &&
        !s.history.entry.roll);
  /* nor, single-rate, multi-rate's levels and kicks */
  CHECK(!(s.particles.held & CRATER_HOLD_LEVELS) && !s.particles.level && !s.particles.impulse &&
        !s.particles.kick_moment && !s.particles.kick_epoch);
  crater_state_free(&s);
  crater_model_free(&model);
  return check_exit("test_engine_alloc");
}
