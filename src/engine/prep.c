/* Sample preparation (docs/model.md §6): spheres on a jittered simple-cubic lattice filling a column
 * of the container from the platen up (taller than the final bed), each with a small random
 * velocity from the packing stream, then settled under gravity with local damping. */
#include "engine/prep.h"

#include <math.h>

#include "engine/measure.h"
#include "engine/step.h"
#include "engine/timestep.h"

/* A radius of the uniform grading: mass passing F(d) = (d - d_min) / (d_max - d_min), so by
 * number the density of diameters is proportional to F'(d) / d^3 = 1/d^3, and the inverse of
 * its distribution function gives d = (d_min^-2 - u (d_min^-2 - d_max^-2))^(-1/2). */
static double graded_radius(crater_rng *rng, double r_min, double r_max) {
  double u = crater_rng_uniform(rng), a = 1.0 / (r_min * r_min), b = 1.0 / (r_max * r_max);
  return 1.0 / sqrt(a - u * (a - b));
}

int crater_bed_generate(crater_state *state, const crater_model *model, const crater_lattice *lattice,
                        crater_error *err) {
  double r = lattice->radius;
  double spacing = 2.25 * r;                  /* a loose lattice: 12.5 % gap between grains */
  double jitter = 0.5 * (spacing - 2.0 * r) * 0.95;
  double reach = model->container_radius - r - jitter * sqrt(2.0);
  int64_t half = (int64_t)floor(reach / spacing);
  /* lattice sites of one layer, inside the cylinder */
  int64_t per_layer = 0;
  for (int64_t iy = -half; iy <= half; iy++)
    for (int64_t ix = -half; ix <= half; ix++)
      if (hypot((double)ix * spacing, (double)iy * spacing) <= reach) per_layer++;
  if (per_layer == 0)
    return crater_fail(err, 2, "container.diameter %g m is too small for particles of radius %g m",
                       2.0 * model->container_radius, r);
  crater_rng rng, sizes;
  crater_rng_init(&rng, lattice->seed, RNG_STREAM_PACKING);
  /* a graded bed draws its radii from a stream of their own, so its positions are the
   * monodisperse bed's; the sites are spaced for the largest grain */
  int graded = lattice->graded;
  double r_min = lattice->radius_min;
  crater_rng_init(&sizes, lattice->seed, RNG_STREAM_GRADING);
  int64_t target = lattice->count;
  crater_particles_reserve(&state->particles, target);
  for (int64_t layer = 0; state->particles.count < target; layer++) {
    double z = r + jitter + (double)layer * spacing;
    for (int64_t iy = -half; iy <= half && state->particles.count < target; iy++)
      for (int64_t ix = -half; ix <= half && state->particles.count < target; ix++) {
        double x = (double)ix * spacing, y = (double)iy * spacing;
        if (hypot(x, y) > reach) continue;
        double pos[3];
        pos[0] = x + jitter * (2.0 * crater_rng_uniform(&rng) - 1.0);
        pos[1] = y + jitter * (2.0 * crater_rng_uniform(&rng) - 1.0);
        pos[2] = z + jitter * (2.0 * crater_rng_uniform(&rng) - 1.0);
        int64_t i = crater_particle_add(state, model, pos, graded ? graded_radius(&sizes, r_min, r) : r);
        for (int c = 0; c < 3; c++) state->particles.v[3 * i + c] = 0.25 * (2.0 * crater_rng_uniform(&rng) - 1.0);
      }
  }
  state->dt = crater_stable_dt(state, model);
  return 0;
}

int crater_bed_from_grains(crater_state *state, const crater_model *model, const crater_grains *grains,
                           crater_error *err) {
  crater_particles_reserve(&state->particles, grains->count);
  for (int64_t k = 0; k < grains->count; k++) {
    double pos[3] = {grains->x[k], grains->y[k], grains->z[k]};
    if (!(grains->r[k] > 0.0)) return crater_fail(err, 2, "particle %lld: radius must be positive", (long long)k);
    int64_t i = crater_particle_add(state, model, pos, grains->r[k]);
    if (grains->v)
      for (int c = 0; c < 3; c++) {
        state->particles.v[3 * i + c] = grains->v[6 * k + c];
        state->particles.w[3 * i + c] = grains->v[6 * k + 3 + c];
      }
  }
  state->dt = crater_stable_dt(state, model);
  return 0;
}

double crater_bed_settle(crater_state *state, const crater_model *model, double ratio,
                         double max_time, crater_progress_fn progress, void *user) {
  const int check_every = 100;
  double t_end = state->time + max_time, current = INFINITY;
  if (max_time <= 0.0) return current;
  crater_energy_reset(state, model);
  while (state->time < t_end) {
    crater_step(state, model);
    if (crater_guard_check(state, model)) break; /* the caller finds the warning */
    if (state->step % check_every != 0) continue;
    crater_contact_stats stats;
    crater_contact_stats_compute(state, model, &stats);
    current = stats.mean_contact_force > 0.0 ? stats.mean_unbalanced_force / stats.mean_contact_force : INFINITY;
    if (progress) progress(user, state, current);
    if (current < ratio) break;
  }
  return current;
}
