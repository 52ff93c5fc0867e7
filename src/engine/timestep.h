/* The stable time step (docs/model.md §4). */
#ifndef CRATER_ENGINE_TIMESTEP_H
#define CRATER_ENGINE_TIMESTEP_H

#include "engine/state.h"
#include "engine/walls.h"

/* m_i / k_max,i of grain i at x (its position, or where it was at the last build): k_max,i
 * the stiffest unloading stiffness it can meet before the pair list is next rebuilt, another
 * grain's or the hammer's always, a wall's only when it is within skin of it (between
 * rebuilds no grain moves more than half the skin). Its stable step is safety times the root. */
static inline double crater_mass_per_stiffness(const crater_particles *p, const crater_model *model, const double *x,
                                               int64_t i) {
  double k_free = model->particle_law.k_unload;
  if (model->hammer.pebbles > 0 && model->hammer_law.k_unload > k_free) k_free = model->hammer_law.k_unload;
  double k_wall = model->walls && model->wall_law.k_unload > k_free ? model->wall_law.k_unload : k_free;
  int platen = (model->walls & CRATER_WALL_PLATEN) != 0, cylinder = (model->walls & CRATER_WALL_CYLINDER) != 0;
  double reach = model->skin, k = k_free;
  if (k_wall > k_free) {
    const double *xi = &x[3 * i];
    double r = p->radius[i];
    /* within skin of a wall: its overlap above -skin */
    if ((platen && crater_platen_overlap(xi, r) > -reach) ||
        (cylinder && crater_cylinder_overlap(model->container_radius, crater_axis_distance(xi), r) > -reach))
      k = k_wall;
  }
  return p->mass[i] / k;
}

/* dt = safety * min_i sqrt(m_i / k_max,i) (docs/model.md §4), at the grains' current positions.
 * Recomputed when the particle set changes and, in a run, after every rebuild, so a grain that
 * drifts towards a wall is stepped stably when it gets there. With walls and equal grains the
 * wall sets dt exactly as a global minimum would; fragments deep in the bed are not held to the
 * wall's stiffness (sqrt(20) = 4.5x larger steps with the defaults). */
double crater_stable_dt(const crater_state *state, const crater_model *model);

/* The bounds of crater_mass_per_stiffness over grains lo .. hi - 1 at their positions: the
 * least (finest), the least among the generation-0 grains (originals), the greatest
 * (coarsest); INFINITY, INFINITY and 0 for no grain. On the threads: minima and maxima are the
 * same in any order. */
typedef struct crater_stiffness_bounds {
  double finest, originals, coarsest;
} crater_stiffness_bounds;
crater_stiffness_bounds crater_mass_per_stiffness_bounds(const crater_state *state, const crater_model *model,
                                                         int64_t lo, int64_t hi);

#endif
