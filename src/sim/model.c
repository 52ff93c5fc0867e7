#include "sim/model.h"

#include <math.h>
#include <string.h>

static crater_dispersal dispersal_of(int scene_dispersal) {
  switch (scene_dispersal) {
  case DISPERSAL_RELAXED: return CRATER_DISPERSAL_RELAXED;
  case DISPERSAL_RAW: return CRATER_DISPERSAL_RAW;
  default: return CRATER_DISPERSAL_BULKING;
  }
}

void crater_model_from_scene(crater_model *model, const crater_scene *s) {
  memset(model, 0, sizeof *model);
  model->gravity = s->gravity;
  model->gravity_vector[2] = -s->gravity;
  model->container_radius = 0.5 * s->container_diameter;
  model->container_height = s->container_height;
  model->particle_law = crater_contact_law_make(s->particles_kn, s->particles_rh, s->particles_ks,
                                                s->particles_friction);
  model->wall_law = crater_contact_law_make(s->container_kn, s->particles_rh, s->container_ks,
                                            s->container_friction);
  model->hammer_law = crater_contact_law_make(s->hammer_kn, s->particles_rh, s->hammer_ks,
                                              s->hammer_friction);
  /* rolling resistance, one coefficient for every contact type, as R_h */
  model->particle_law.roll_friction = model->wall_law.roll_friction = model->hammer_law.roll_friction =
      s->particles_rolling_friction;
  model->density = s->particles_density;
  model->damping = s->particles_damping;
  model->safety = s->time_safety;
  model->levels = (int)s->time_levels;
  /* a tenth of a grain diameter, as in the LAMMPS benchmark deck */
  model->skin = 0.2 * s->particles_radius;
  model->walls = CRATER_WALL_PLATEN | CRATER_WALL_CYLINDER;
  crater_strength_model *st = &model->strength;
  st->enabled = s->breakage_enabled;
  st->sigma_lim0 = s->breakage_sigma_lim0;
  st->d0 = s->breakage_d0;
  st->weibull_m = s->breakage_m;
  st->min_diameter = s->breakage_min_diameter;
  st->breakable_diameter = s->breakage_min_diameter * cbrt(4.0);
  st->scatter = s->breakage_scatter;
  st->dispersal = dispersal_of(s->breakage_dispersal);
  st->relax_time = s->breakage_relax_time;
  /* both capped modes share the mechanism; each has its own cap */
  st->relax_force = s->breakage_dispersal == DISPERSAL_BULKING ? s->breakage_bulk_force : s->breakage_relax_force;
  st->seed = (uint64_t)s->seed;
  st->e_particle_particle = crater_effective_modulus(s->particles_young, s->particles_poisson, s->particles_young,
                                                     s->particles_poisson);
  st->e_particle_wall = crater_effective_modulus(s->particles_young, s->particles_poisson, s->container_young,
                                                 s->container_poisson);
  st->e_particle_hammer = crater_effective_modulus(s->particles_young, s->particles_poisson, s->hammer_young,
                                                   s->hammer_poisson);
  if (s->tamping_blows > 0)
    crater_hammer_model_make(&model->hammer, (int)s->hammer_spheres, s->hammer_diameter, s->hammer_height,
                             s->hammer_density, s->hammer_damping);
  model->hammer.guided = (int)s->hammer_guided;
}

void crater_lattice_from_scene(crater_lattice *lattice, const crater_scene *s) {
  memset(lattice, 0, sizeof *lattice);
  lattice->count = s->particles_count;
  lattice->radius = s->particles_radius;
  /* a graded bed's smallest grain is half the largest unless the scene says */
  lattice->radius_min = s->particles_radius_min > 0.0 ? s->particles_radius_min : 0.5 * s->particles_radius;
  lattice->graded = s->particles_psd == PSD_UNIFORM;
  lattice->seed = (uint64_t)s->seed;
}

crater_grains crater_grains_of_packing(const crater_packing *packing) {
  crater_grains g = {packing->count, packing->x, packing->y, packing->z, packing->r, packing->v};
  return g;
}
