#include "engine/timestep.h"

double crater_stable_dt(const crater_state *state, const crater_model *model) {
  const crater_particles *p = &state->particles;
  double best = INFINITY; /* min of m_i / k_max,i */
  for (int64_t i = 0; i < p->count; i++) {
    double q = crater_mass_per_stiffness(p, model, p->x, i);
    if (q < best) best = q;
  }
  if (!isfinite(best)) return 0.0;
  return model->safety * sqrt(best);
}
