/* The DEM engine: static model, dynamic state, and the step (docs/model.md, docs/architecture.md).
 *
 * Data flow of one time step (crater_step):
 *   1. neighbours: if any particle moved more than half the skin since the last build, or the
 *      particle set changed, rebuild the cell grid and the pair list, carrying contact
 *      history over by particle-id pair (neighbor.c);
 *   2. pair forces: for every candidate pair, overlap -> hysteretic normal force and
 *      Coulomb-capped tangential spring (contact.h), scattered (1 thread) or stored per pair
 *      and gathered per particle in pair order (several threads): the same sums in the same
 *      order, so results are bit-identical at any thread count (forces.c);
 *   3. walls, gravity, local damping, leapfrog update of velocities and positions, energy
 *      sums over fixed-size blocks (integrate.c);
 *   4. time advances; structural changes (fragments) happen only between steps.
 *
 * Determinism: every floating-point sum has a fixed order that does not depend on the
 * number of threads: per particle in pair-index order, globally over fixed blocks of
 * particles or pairs added in block order. */
#ifndef CRATER_ENGINE_H
#define CRATER_ENGINE_H

#include <stdint.h>

#include "util/util.h"

/* ---------------------------------------------------------------- static model */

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
 * cover the whole cylinder but its rounded rim, so that no fragment fits inside (hammer.c). */
void crater_hammer_model_make(crater_hammer_model *h, int pebbles, double diameter, double height,
                              double density, double damping);
void crater_hammer_model_free(crater_hammer_model *h);

/* Grain strength (docs/model.md §8): F_lim = pi^3 sigma_lim^3 (3 r' / (4 E'))^2 with
 * sigma_lim = sigma_lim0 (d / d0)^(-3/m). */
/* How the overlapping fragments of a break are let apart (breakage.c): relaxed and bulking
 * shrink a sibling pair's reference overlap under a push cap (relax_force), raw lets the
 * whole overlap act at once. */
typedef enum crater_dispersal { CRATER_DISPERSAL_BULKING, CRATER_DISPERSAL_RELAXED, CRATER_DISPERSAL_RAW } crater_dispersal;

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

/* E' = ((1 - nu1^2)/E1 + (1 - nu2^2)/E2)^-1 */
double crater_effective_modulus(double e1, double nu1, double e2, double nu2);
/* sigma_lim of a grain of diameter d */
double crater_sigma_lim(const crater_strength_model *s, double diameter);
/* F_lim for a grain of diameter d in a contact of effective radius r' and modulus E' */
double crater_force_limit(const crater_strength_model *s, double diameter, double r_eff, double e_eff);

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
} crater_model;

enum { CRATER_WALL_PLATEN = 1, CRATER_WALL_CYLINDER = 2 };

void crater_model_free(crater_model *model);

/* ---------------------------------------------------------------- dynamic state */

/* Particles: dense struct-of-arrays; index i is dense and changes when particles are
 * reordered or removed, id is stable. */
typedef struct crater_particles {
  int64_t count, capacity;

  /* integrated every step (hot) */
  double *x;            /* (count x 3) position at step n, m */
  double *v;            /* (count x 3) velocity at n - 1/2 before the step, n + 1/2 after */
  double *w;            /* (count x 3) angular velocity, same staggering, rad/s */
  double *f;            /* (count x 3) force at step n: contacts + walls + gravity, N */
  double *t;            /* (count x 3) torque at step n, N m */
  double *radius;       /* (count) m */
  double *mass;         /* (count) kg */
  double *inv_mass;     /* (count) 1/kg */
  double *inv_inertia;  /* (count) 1/(kg m^2), sphere: 1 / (2/5 m r^2) */

  /* wall contact history: tangential force on the particle and maximum overlap */
  double *platen_shear;    /* (count x 3) */
  double *platen_dmax;     /* (count) */
  double *cylinder_shear;  /* (count x 3) */
  double *cylinder_dmax;   /* (count) */
  double *platen_roll;     /* (count x 3) rolling moment on the particle (rolling resistance only) */
  double *cylinder_roll;   /* (count x 3) */

  /* lineage and outputs (cold) */
  int64_t *id;          /* (count) stable id */
  int64_t *parent;      /* (count) parent id, -1 for an original grain */
  int32_t *generation;  /* (count) 0 original, +1 per breakage */
  double *birth_time;   /* (count) s */
  double *x_ref;        /* (count x 3) reference position for displacement output */
  double *strength;     /* (count) factor on sigma_lim: 1, or a Weibull draw with scatter */

  /* neighbour-list bookkeeping */
  double *x_build;      /* (count x 3) position at the last pair-list build */

  /* id -> dense index (-1 when the id is gone) */
  int64_t *index_of_id; /* (next_id) */
  int64_t next_id, id_capacity;
} crater_particles;

/* Candidate contacts between particles (half list: each pair once, the lower id first),
 * with the contact history that must persist while the pair stays in contact. */
typedef struct crater_pairs {
  int64_t count, capacity;
  int32_t *a, *b;       /* (count) dense indices, id[a] < id[b] */
  double *shear;        /* (count x 3) tangential force on a, N (history) */
  double *dmax;         /* (count) maximum overlap since the contact began, m (history) */
  double *roll;         /* (count x 3) rolling moment on a, N m (history; rolling resistance only) */
  /* relaxed dispersal: the reference overlap a pair subtracts from its overlap (sibling
   * fragments, and fragments that took one over from their parent; history: it only ever
   * shrinks, see breakage.c), and how much it shrank at this step; 0 for every other pair */
  double *offset;       /* (count) m */
  double *offset_drop;  /* (count) m */
  int64_t relaxing;     /* pairs with a reference overlap; 0: the force loop ignores offset */
  int64_t *relax_pairs; /* (relaxing) their indices */
  double *relax_slack;  /* (relaxing) the elastic overlap at the pair's push cap, m */
  /* the force stage's plan for plan_threads threads (forces.c; 0: to be made): particle
   * ranges cut[t] .. cut[t+1] and their first pairs cut_pair[t], and the pairs that reach
   * from one range into a later one ("crossing"), computed first, their force stored */
  int plan_threads;
  int64_t *cut, *cut_pair; /* (plan_threads + 1) */
  /* the cuts' balance: they are kept across plans for the same threads and particle count,
   * and moved now and then so that each range takes the same time (results do not depend
   * on where the cuts are) */
  int cut_threads;
  int64_t cut_particles;
  double *range_seconds;   /* (cut_threads) wall time of each range since the cuts were set */
  int64_t *range_live;     /* (cut_threads) relaxing pairs that stay live, per range, this step */
  int64_t range_steps;     /* steps measured */
  int64_t crossing;
  int64_t *cross;          /* (crossing) pair indices, in pair order */
  double *cross_fm;        /* (crossing x 6) force on a, then n x force (torque on a or b: r * it) */
  double *cross_e;         /* (crossing x 4) the pair's energy terms of the step */
  unsigned char *cross_on; /* (crossing) 1 when in contact */
} crater_pairs;

/* The cell grid used to build the pair list. */
typedef struct crater_grid {
  double origin[3], cell_size;
  int64_t dims[3], ncells, ncells_capacity;
  int64_t *cell_start;     /* (ncells + 1) */
  int64_t *cell_particles; /* (particles) dense indices sorted by cell */
  int64_t *cell_of;        /* (particles) scratch */
  int64_t particles_capacity;
} crater_grid;

/* Energy bookkeeping (docs/model.md §12), J. The balance:
 *   energy in  = E0 + work of gravity + injected,
 *   accounted  = kinetic + elastic + dissipated (damping + hysteresis + friction),
 *   residual   = energy in - accounted. */
typedef struct crater_energy {
  double kinetic;            /* at step n: 1/2 m v(n-1/2).v(n+1/2) + rotation (leapfrog's own measure) */
  double potential;          /* m g z of every body, relative to z = 0 */
  double elastic;            /* stored in contact springs, normal + tangential */
  double damping;            /* dissipated by local damping, cumulative */
  double hysteresis;         /* dissipated by the hysteretic normal law, cumulative */
  double friction;           /* dissipated by Coulomb sliding, cumulative */
  double injected;           /* put in by fragment creation, cumulative */
  double hammer_work;        /* put in by placing and releasing the hammer, cumulative */
  double initial;            /* kinetic + potential + elastic when bookkeeping started */
} crater_energy;

double crater_energy_residual(const crater_energy *e);
double crater_energy_input(const crater_energy *e); /* initial - potential change + injected */

/* Time spent in each stage, wall seconds, cumulative. */
typedef struct crater_profile {
  double neighbor, pairs, integrate, total; /* wall s of the step's stages, and of the step */
  double breakage;                          /* wall s in breakage checks and replacements */
  double outputs;                           /* wall s writing outputs (set by the run) */
  int64_t rebuilds;                         /* full pair-list builds */
  int64_t local_updates;                    /* pair lists patched for a few moved grains (neighbor.c) */
  int64_t split_steps;                      /* steps whose pair forces were split between threads */
} crater_profile;

/* A particle-pebble contact of the hammer, with its history. */
typedef struct crater_hammer_contact {
  int64_t particle_id;
  int32_t pebble;
  double shear[3];  /* tangential force on the particle, N */
  double dmax;      /* m */
  double roll[3];   /* rolling moment on the particle, N m */
} crater_hammer_contact;

typedef CRATER_ARRAY(crater_hammer_contact) crater_hammer_contact_list;

/* The hammer's motion: leapfrog like the particles, with the angular momentum in the world
 * frame and the orientation as a unit quaternion. */
typedef struct crater_hammer {
  int active;              /* in the container (during a blow) */
  double x[3];             /* centre of mass at step n, m */
  double v[3];             /* velocity at n - 1/2 (n + 1/2 after the step), m/s */
  double q[4];             /* orientation at n, body to world, (w, x, y, z) */
  double angular_momentum[3]; /* world frame, at n - 1/2, kg m^2/s */
  double w[3];             /* angular velocity at n - 1/2, world frame, rad/s */
  double f[3], t[3];       /* force and torque about the centre of mass at step n (with gravity) */
  double particle_force_z; /* vertical force from particles on the pebbles at step n, N */
  double *pebble_x;        /* (pebbles x 3) world positions at step n */
  crater_hammer_contact_list contacts;      /* this step's, in a fixed order */
  crater_hammer_contact_list contacts_prev; /* last step's, for the history */
  double *wall_shear;      /* (pebbles x 6) platen then cylinder tangential force */
  double *wall_dmax;       /* (pebbles x 2) */
  double elastic;          /* energy stored in its contacts at step n, J */
  void *lookup;            /* scratch: last step's contacts by (particle id, pebble), reused */
  size_t lookup_capacity;  /* slots */
  void *found;             /* scratch: this step's touching (particle, pebble) pairs, a list per run of pebbles */
  int found_parts;         /* runs searched this step (0: not searched yet) */
  int found_capacity;      /* lists allocated */
} crater_hammer;

typedef struct crater_state {
  crater_particles particles;
  crater_pairs pairs;
  crater_grid grid;
  crater_energy energy;
  crater_profile profile;
  crater_hammer hammer;
  int64_t hammer_pebbles;  /* size of the hammer's arrays (0 until it is first placed) */

  double time;           /* simulated, s */
  int64_t step;          /* steps taken */
  double dt;             /* current time step, s */
  int need_rebuild;      /* particle set changed */
  double max_drift2;     /* largest squared displacement since the last pair-list build */
  int energy_started;    /* 0 until the first step after crater_energy_reset */
  double step_energy[8]; /* this step's energy terms (internal.h TERM_*) */
  double max_radius;     /* of the current particle set */

  /* per-block partial sums (fixed block size, so sums do not depend on thread count) */
  double *block_sums;    /* (blocks x CRATER_BLOCK_TERMS) */
  int64_t block_capacity;

  /* the sanity checks of every step (crater_guard_check) */
  int64_t outside;       /* first grain the last integrate found out of the container, or -1 */
  double guard_dt_start; /* dt when the energy balance started (0: unknown, after a load) */

  /* runtime warnings (the library never exits): NaN, runaway overlap, a failed sanity
   * check (crater_guard_check) */
  char warning[256];
} crater_state;

/* Fixed block sizes of the deterministic reductions. */
#define CRATER_PARTICLE_BLOCK 1024
#define CRATER_PAIR_BLOCK 2048

/* ---------------------------------------------------------------- lifecycle */

/* Stages use several threads only with at least this many particles per thread (default
 * 4096); results are the same either way. Tests lower it to exercise the threaded path on
 * small beds (the environment variable CRATER_THREAD_GRAIN does the same for crater). */
void crater_engine_set_thread_grain(int64_t particles_per_thread);

void crater_state_init(crater_state *state);
void crater_state_free(crater_state *state);

/* Appends a particle at rest; returns its dense index. Sets need_rebuild. */
int64_t crater_particle_add(crater_state *state, const crater_model *model, const double x[3],
                            double radius);
/* Removes by dense index (swap with the last), keeping the id map right. */
void crater_particle_remove(crater_state *state, int64_t index);

/* dt = safety * min_i sqrt(m_i / k_max,i) (docs/model.md §4), k_max,i the stiffest unloading stiffness
 * grain i can meet before the pair list is next rebuilt: another grain's or the hammer's
 * always, a wall's only when i is within skin of it (between rebuilds no grain moves more
 * than half the skin). Recomputed when the particle set changes and, in a run, after every
 * rebuild, so a grain that drifts towards a wall is stepped stably when it gets there. With
 * walls and equal grains the wall sets dt exactly as a global minimum would; fragments deep
 * in the bed are not held to the wall's stiffness (sqrt(20) = 4.5x larger steps with the
 * defaults). */
double crater_stable_dt(const crater_state *state, const crater_model *model);

/* Starts the energy bookkeeping from the current state (after the first force evaluation). */
void crater_energy_reset(crater_state *state, const crater_model *model);

/* ---------------------------------------------------------------- the step */

/* Advances one step of state->dt. */
void crater_step(crater_state *state, const crater_model *model);

/* The sanity checks a run makes after every step, settling included: no grain out of the
 * container, finite kinetic energy, the time step above 1e-4 of the stage's first, the
 * energy residual within 5 % of the energy put in, kinetic energy within 1.5 times it.
 * Returns 0 when all pass, else 1 with state->warning naming the check, the step and
 * (where one is to blame) the grain. O(1) unless a check fails. */
int crater_guard_check(crater_state *state, const crater_model *model);

/* Stage entry points (the step calls them in order; tests call them one by one). */
void crater_neighbor_update(crater_state *state, const crater_model *model);
void crater_neighbor_build(crater_state *state, const crater_model *model);
void crater_pair_forces(crater_state *state, const crater_model *model);
void crater_hammer_contacts(crater_state *state, const crater_model *model);
void crater_integrate(crater_state *state, const crater_model *model);
void crater_hammer_integrate(crater_state *state, const crater_model *model);

/* ---------------------------------------------------------------- the hammer */

/* Places the hammer, axis vertical, centred on (x, y), `gap` above the lowest height at which
 * it overlaps no particle under its footprint, moving down at speed v0, and books the energy
 * this puts in. Returns the height of its bottom face. */
double crater_hammer_place(crater_state *state, const crater_model *model, double x, double y, double gap,
                           double v0);
/* What the bed under the hammer's footprint looks like to a hammer about to be set down on
 * it (the hammer's pose does not matter: it is lifted). */
typedef struct crater_footprint {
  double floor;         /* the height of its bottom face standing level on the bed (m) */
  int64_t in_flight;    /* grains not joined to the bed that it would overlap standing there */
} crater_footprint;
void crater_hammer_footprint(const crater_state *state, const crater_model *model, double x, double y,
                             crater_footprint *out);
/* The distance from the hammer's axis of the grain in its deepest contact (m), -1 without one. */
double crater_hammer_contact_radius(const crater_state *state, const crater_model *model);
/* Takes the hammer out (between blows), booking the energy that leaves with it. */
void crater_hammer_remove(crater_state *state, const crater_model *model);
/* Recomputes the pebbles' world positions from the hammer's pose. */
void crater_hammer_update_pebbles(crater_state *state, const crater_model *model);
double crater_hammer_bottom_z(const crater_state *state, const crater_model *model);
double crater_hammer_speed(const crater_state *state);

/* Brute-force candidate pairs (for tests): fills pairs (a < b by id) within cutoff + skin. */
int64_t crater_pairs_brute_force(const crater_state *state, double skin, int32_t **a, int32_t **b);

/* ---------------------------------------------------------------- measures */

typedef struct crater_contact_stats {
  int64_t contacts;            /* particle-particle contacts with overlap > 0 */
  int64_t wall_contacts;
  double mean_contact_force;   /* mean normal force over all contacts, N */
  double mean_unbalanced_force;/* mean |f| over particles (contacts + walls + gravity), N */
  double contacts_per_particle;/* 2 * contacts / particles (particle-particle only) */
} crater_contact_stats;

void crater_contact_stats_compute(const crater_state *state, const crater_model *model,
                                  crater_contact_stats *out);

/* The lens volume of every pair of overlapping sibling fragments over the volume of all
 * fragments: 0 when fragments have parted, 0.50 for four fragments just born. */
double crater_sibling_overlap(const crater_state *state);

/* The bed's surface height (m): the mean over columns of 4 grain radii square, away from the
 * wall, of the highest grain top in each; and its bulk porosity 1 - V_grains / (pi R^2 height). */
void crater_bed_surface(const crater_state *state, const crater_model *model, double *height, double *porosity);

/* Per-particle mean stress p (Pa, compression positive: p = (1/(3V)) sum_c r_c F_n,c, the
 * trace of (1/V) sum_c f_c (x) (x_c - x_p) with f_c the force the grain exerts at its contact
 * point) and criticality (max over contacts of F_n / F_lim, docs/model.md §11), from the current
 * positions and contact history. Either output may be NULL. */
void crater_particle_measures(const crater_state *state, const crater_model *model, double *stress,
                              double *criticality);

/* The grain-grain contacts that carry a force now, for the force-chain outputs: for each, the
 * two grains' dense indices (index[2k] = a, index[2k + 1] = b, id[a] < id[b]), the force on a
 * from b (N: the normal force from the current positions and the contact's history, as
 * crater_particle_measures computes it, plus the tangential spring's force of the last step),
 * its normal part |F_n| (N) and the overlap r_a + r_b - |x_b - x_a| (m). Pairs whose overlap is
 * within a relaxing sibling pair's reference overlap push not at all and are left out. Reads
 * the state only; the arrays must hold state->pairs.count contacts (x2 for index, x3 for
 * force). Returns the number of contacts written. */
int64_t crater_pair_contacts(const crater_state *state, const crater_model *model, int64_t *index, double *force,
                             double *normal_force, double *overlap);

/* ---------------------------------------------------------------- breakage (docs/model.md §8) */

/* Replaces every breakable grain whose criticality has reached 1 (F >= F_lim at any contact)
 * by 4 fragments, in id order, then rebuilds the pair list. Books the energy the breaks put
 * in. Returns the number of grains broken; broken_ids (if not NULL) receives their ids. */
int64_t crater_breakage_check(crater_state *state, const crater_model *model, int64_t **broken_ids);

/* Fragment geometry, for tests: the 4 centres (body offsets from the parent centre) of a
 * break of grain `id` (orientation from the seeded stream) and their radius. */
void crater_fragment_offsets(const crater_model *model, int64_t id, double radius, double offsets[4][3],
                             double *fragment_radius);

/* ---------------------------------------------------------------- preparation (docs/model.md §6) */

/* A generated bed: `count` grains of radius `radius`, or with `graded` of radii drawn from the
 * uniform grading between radius_min and radius, on a lattice spaced for `radius`. */
typedef struct crater_lattice {
  int64_t count;
  double radius, radius_min; /* m */
  int graded;
  uint64_t seed;             /* the packing and grading streams */
} crater_lattice;

/* Places lattice->count spheres without overlap on a jittered lattice filling a taller column
 * of the container, with a small seeded random velocity. */
int crater_bed_generate(crater_state *state, const crater_model *model, const crater_lattice *lattice,
                        crater_error *err);

/* Grains given one by one (a packing file): count of them, positions and radii in plain
 * arrays, v (count x 6: velocity then spin) or NULL for grains at rest. */
typedef struct crater_grains {
  int64_t count;
  const double *x, *y, *z, *r; /* (count) m */
  const double *v;             /* (count x 6) m/s and rad/s, or NULL */
} crater_grains;

/* Adds the grains, at their positions and velocities. */
int crater_bed_from_grains(crater_state *state, const crater_model *model, const crater_grains *grains,
                           crater_error *err);

typedef void (*crater_progress_fn)(void *user, const crater_state *state, double ratio);

/* Settles under gravity until mean unbalanced / mean contact force < ratio or max_time.
 * Returns the final ratio. */
double crater_bed_settle(crater_state *state, const crater_model *model, double ratio,
                         double max_time, crater_progress_fn progress, void *user);

/* ---------------------------------------------------------------- state files */

/* Saves everything that determines the future of the run (particles, contact history, the
 * pair list in its order, energy sums, time), atomically, with a checksum; `tag` is free
 * text stored with it (the bed-defining scene keys, for the bed cache). */
int crater_state_save(const crater_state *state, const char *path, const char *tag,
                      const void *extra, size_t extra_size, crater_error *err);
/* Loads a state file; *tag_out (malloc'd) receives the tag, *extra_out/extra_size the extra
 * block, when not NULL. */
int crater_state_load(crater_state *state, const crater_model *model, const char *path,
                      char **tag_out, void **extra_out, size_t *extra_size, crater_error *err);

#endif
