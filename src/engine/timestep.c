#include "engine/timestep.h"

#include "engine/threads.h"

double crater_stable_dt(const crater_state *state, const crater_model *model) {
  const crater_particles *p = &state->particles;
  double best = INFINITY; /* min of m_i / k_max,i (the same in any order) */
#pragma omp parallel num_threads(crater_threads_for(p->count))
  {
    double own = INFINITY;
#pragma omp for schedule(static) nowait
    for (int64_t i = 0; i < p->count; i++) {
      double q = crater_mass_per_stiffness(p, model, p->x, i);
      if (q < own) own = q;
    }
#pragma omp critical(crater_stable_dt)
    if (own < best) best = own;
  }
  if (!isfinite(best)) return 0.0;
  return model->safety * sqrt(best);
}
