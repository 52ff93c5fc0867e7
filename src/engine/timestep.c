#include "engine/timestep.h"

#include "engine/threads.h"

crater_stiffness_bounds crater_mass_per_stiffness_bounds(const crater_state *state, const crater_model *model,
                                                         int64_t lo, int64_t hi) {
  const crater_particles *p = &state->particles;
  crater_stiffness_bounds all = {INFINITY, INFINITY, 0.0};
#pragma omp parallel num_threads(crater_threads_for(hi - lo))
  {
    crater_stiffness_bounds own = {INFINITY, INFINITY, 0.0};
#pragma omp for schedule(static) nowait
    for (int64_t i = lo; i < hi; i++) {
      double q = crater_mass_per_stiffness(p, model, p->x, i);
      if (q < own.finest) own.finest = q;
      if (p->generation[i] == 0 && q < own.originals) own.originals = q;
      if (q > own.coarsest) own.coarsest = q;
    }
#pragma omp critical(crater_mass_per_stiffness_bounds)
    {
      if (own.finest < all.finest) all.finest = own.finest;
      if (own.originals < all.originals) all.originals = own.originals;
      if (own.coarsest > all.coarsest) all.coarsest = own.coarsest;
    }
  }
  return all;
}

double crater_stable_dt(const crater_state *state, const crater_model *model) {
  double best = crater_mass_per_stiffness_bounds(state, model, 0, state->particles.count).finest;
  if (!isfinite(best)) return 0.0;
  return model->safety * sqrt(best);
}
