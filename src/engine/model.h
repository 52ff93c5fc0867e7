/* The static model (docs/model.md): what the scene describes, built once from plain numbers
 * and never changed by a step. The contact laws' coefficients, the hammer's pebbles, the
 * strength law's constants, gravity, the container and the neighbour skin. Every stage reads
 * it as `const crater_model *`; sim/model.c compiles a scene into it. */
#ifndef CRATER_ENGINE_MODEL_H
#define CRATER_ENGINE_MODEL_H

#include <stdint.h>

#include "util/util.h"

/* One contact type's coefficients (docs/model.md §2): hysteretic linear normal spring and a
 * Coulomb-capped linear tangential spring. */
typedef struct crater_contact_law {
  double k_load;    /* 2 R_h k_m / (1 + R_h), N/m */
  double k_unload;  /* 2 k_m / (1 + R_h), N/m */
  double rh;        /* k_load / k_unload */
  double k_shear;   /* N/m */
  double friction;  /* mu */
  double half_compliance_unload; /* 1 / (2 k_unload), for the stored energy */
  double half_compliance_shear;  /* 1 / (2 k_shear), 0 without a shear spring */
  double roll_friction;  /* mu_r of the rolling resistance (0: none); k_r = k_shear R^2 */
} crater_contact_law;

crater_contact_law crater_contact_law_make(double k_mean, double rh, double k_shear, double friction);

/* E' = ((1 - nu1^2)/E1 + (1 - nu2^2)/E2)^-1 */
double crater_effective_modulus(double e1, double nu1, double e2, double nu2);

/* The hammer (docs/model.md §1): a rigid clump of pebbles filling a solid cylinder, with the mass
 * and inertia of the solid cylinder. Body frame: origin at the centre of mass, z along the
 * axis. */
typedef struct crater_hammer_model {
  int pebbles;
  double diameter, height;     /* m */
  double mass;                 /* rho pi (d/2)^2 h, kg */
  double inertia[3];           /* principal moments, kg m^2: M(3R^2+h^2)/12 twice, M R^2/2 */
  double pebble_radius;        /* m */
  double *pebble_offset;       /* (pebbles x 3) body frame, m */
  double damping;              /* local damping alpha of the hammer */
  int guided;                  /* 1: vertical translation only (no tilt, no sideways drift) */
  int layers;                  /* pebble layers along the axis */
} crater_hammer_model;

/* Mass and inertia of the solid cylinder, and the pebbles: layers of rings that touch the
 * side and both faces, with the smallest pebble radius (over layer counts) whose pebbles
 * cover the whole cylinder but its rounded rim, so that no fragment fits inside (model.c). */
void crater_hammer_model_make(crater_hammer_model *h, int pebbles, double diameter, double height,
                              double density, double damping);
void crater_hammer_model_free(crater_hammer_model *h);

/* How the overlapping fragments of a break are let apart (relax.c): relaxed and bulking
 * shrink a sibling pair's reference overlap under a push cap (relax_force), raw lets the
 * whole overlap act at once. */
typedef enum crater_dispersal {
  CRATER_DISPERSAL_BULKING,
  CRATER_DISPERSAL_RELAXED,
  CRATER_DISPERSAL_RAW
} crater_dispersal;

/* Grain strength (docs/model.md §8; the law itself is in strength.h). */
typedef struct crater_strength_model {
  int enabled;                    /* breakage on */
  double sigma_lim0, d0, weibull_m;
  double min_diameter;            /* comminution limit: no fragment smaller */
  double breakable_diameter;      /* min_diameter * 4^(1/3): smaller grains never break */
  double e_particle_particle;     /* E' of a grain-grain contact, Pa */
  double e_particle_wall;         /* E' of a grain-wall contact */
  double e_particle_hammer;       /* E' of a grain-hammer contact */
  int scatter;                    /* per-grain Weibull strength factor from the seeded stream */
  crater_dispersal dispersal;     /* how the overlapping fragments of a break are let apart */
  double relax_time;              /* s, decay of the siblings' reference overlap (relaxed) */
  double relax_force;             /* cap on a relaxing sibling pair's push, fraction of its F_lim
                                   * (breakage.relax_force, or breakage.bulk_force when bulking) */
  uint64_t seed;
} crater_strength_model;

typedef struct crater_model {
  double gravity;                    /* m/s^2, magnitude */
  double gravity_vector[3];          /* m/s^2, (0, 0, -gravity) unless a test tilts it */
  double container_radius;           /* m */
  double container_height;           /* m */
  crater_contact_law particle_law;   /* particle-particle */
  double density;                    /* kg/m^3 */
  double damping;                    /* local damping alpha of particles */
  double safety;                     /* dt = safety * min sqrt(m / k_max) */
  crater_contact_law wall_law;       /* particle-platen and particle-cylinder */
  crater_contact_law hammer_law;     /* particle-hammer */
  crater_hammer_model hammer;        /* pebbles = 0 when the scene has no hammer */
  crater_strength_model strength;
  double skin;                       /* neighbour-list skin, m */
  int walls;                         /* bit 0 platen, bit 1 cylinder (tests turn them off) */
  int dt_at_rebuild;                 /* recompute dt (crater_stable_dt) at every pair-list rebuild */
  int levels;                        /* multi-rate stepping (multirate.c): grains sub-step down to
                                      * dt / 2^levels; 0: one dt for every grain */
} crater_model;

/* The most levels of multi-rate stepping (time.levels' bound): 16 sub-steps a step. */
#define CRATER_MAX_LEVELS 4

enum { CRATER_WALL_PLATEN = 1, CRATER_WALL_CYLINDER = 2 };

void crater_model_free(crater_model *model);

#endif
