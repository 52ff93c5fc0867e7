#include "engine/timestep.h"

#include "engine/walls.h"

double crater_stable_dt(const crater_state *state, const crater_model *model) {
  const crater_particles *p = &state->particles;
  double k_free = model->particle_law.k_unload;
  if (model->hammer.pebbles > 0 && model->hammer_law.k_unload > k_free) k_free = model->hammer_law.k_unload;
  double k_wall = model->walls && model->wall_law.k_unload > k_free ? model->wall_law.k_unload : k_free;
  int platen = (model->walls & CRATER_WALL_PLATEN) != 0, cylinder = (model->walls & CRATER_WALL_CYLINDER) != 0;
  double reach = model->skin, best = INFINITY; /* min of m_i / k_max,i */
  for (int64_t i = 0; i < p->count; i++) {
    double k = k_free;
    if (k_wall > k_free) {
      const double *x = &p->x[3 * i];
      double r = p->radius[i];
      /* within skin of a wall: its overlap above -skin */
      if ((platen && crater_platen_overlap(x, r) > -reach) ||
          (cylinder && crater_cylinder_overlap(model->container_radius, crater_axis_distance(x), r) > -reach))
        k = k_wall;
    }
    double q = p->mass[i] / k;
    if (q < best) best = q;
  }
  if (!isfinite(best)) return 0.0;
  return model->safety * sqrt(best);
}
