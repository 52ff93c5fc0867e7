/* Engine internals shared between its files (not part of the engine's API). */
#ifndef CRATER_ENGINE_INTERNAL_H
#define CRATER_ENGINE_INTERNAL_H

#include <math.h>
#include <stddef.h>

#include "engine/engine.h"

/* Every per-particle array, with the bytes one particle takes in it: growing, removing,
 * reordering and saving particles all walk this one list, so a new field is added once. */
typedef struct crater_field {
  const char *name;
  void **data;
  size_t element_size;
} crater_field;

int crater_particle_fields(crater_particles *p, crater_field *out, int max);

/* Applies a permutation: new index k holds the particle that was at order[k]. */
void crater_particles_permute(crater_state *state, const int64_t *order);

void crater_particles_reserve(crater_particles *p, int64_t capacity);

/* Sums of the per-block partials, in block order. */
void crater_block_sums_reserve(crater_state *state, int64_t blocks, int terms);

/* Threads to use for a stage over this many particles. */
#define CRATER_MIN_PARTICLES_PER_THREAD 4096
int crater_threads_for(int64_t particles);
/* The force stage's parallel region also carries two small jobs of the step, range by range,
 * so that a blow syncs its threads no more often per step than a bare bed does (each sync
 * costs, and costs most on a loaded machine where a thread may wait for one descheduled):
 * - one step of the relaxing siblings' reference overlaps, for the pairs whose upper particle
 *   lies in [first, last), the range whose thread reads them (breakage.c); returns how many
 *   stay live. Then, after all ranges, crater_siblings_finish with their sum.
 * - the hammer's contact search in `parts` runs of pebbles: begun serially, then each part
 *   on any thread (hammer.c); crater_hammer_contacts applies what they found. */
int64_t crater_siblings_update_range(crater_state *state, const crater_model *model, int64_t first, int64_t last);
void crater_siblings_finish(crater_state *state, int64_t live);
void crater_hammer_search_begin(crater_state *state, const crater_model *model, int parts);
void crater_hammer_search_part(crater_state *state, const crater_model *model, int part);
void crater_hammer_search_free(crater_hammer *h);

/* Marks the force stage's plan out of date (forces.c): after every build of the pair list. */
void crater_pair_plan_reset(crater_state *state);

/* Rebuilds the cell grid of a loaded state and marks the force plan out of date (neighbor.c). */
void crater_neighbor_restore(crater_state *state, const crater_model *model);
/* The cells lo..hi (inclusive) of the grid that hold every particle binned within `reach` of
 * x; 0 when there are none. */
int crater_grid_box(const crater_grid *g, const double x[3], double reach, int64_t lo[3], int64_t hi[3]);

/* Energy terms summed over blocks. */
enum { TERM_ELASTIC, TERM_HYSTERESIS, TERM_FRICTION, TERM_KINETIC, TERM_POTENTIAL, TERM_DAMPING,
       TERM_INJECTED, CRATER_BLOCK_TERMS };

/* Geometric overlap r_a + r_b - |x_b - x_a| of two particles (before any reference overlap). */
static inline double crater_pair_overlap(const crater_particles *p, int64_t a, int64_t b) {
  const double *xa = &p->x[3 * a], *xb = &p->x[3 * b];
  double dx = xb[0] - xa[0], dy = xb[1] - xa[1], dz = xb[2] - xa[2];
  return p->radius[a] + p->radius[b] - sqrt(dx * dx + dy * dy + dz * dz);
}

/* Overlap of particle i with pebble q of the hammer (at the pebbles' current positions). */
static inline double crater_pebble_overlap(const crater_state *state, const crater_model *model, int q, int64_t i) {
  const double *px = &state->hammer.pebble_x[3 * q], *xi = &state->particles.x[3 * i];
  double dx = px[0] - xi[0], dy = px[1] - xi[1], dz = px[2] - xi[2];
  return state->particles.radius[i] + model->hammer.pebble_radius - sqrt(dx * dx + dy * dy + dz * dz);
}

/* A fragment born at time t (a break replaces grains between steps, at one instant). */
static inline int crater_born_at(const crater_particles *p, int64_t i, double t) {
  return p->generation[i] > 0 && p->birth_time[i] == t;
}

/* Two fragments of the same break: same parent, born in the same instant. */
static inline int crater_siblings(const crater_particles *p, int64_t a, int64_t b) {
  return p->generation[a] > 0 && p->parent[a] == p->parent[b] && p->birth_time[a] == p->birth_time[b];
}

/* Contact history by particle id, taken from the pair list while its dense indices are valid;
 * crater_neighbor_build_with rebuilds the pair list and hands the history back (and frees it). */
typedef struct crater_history crater_history;
crater_history *crater_history_capture(const crater_state *state);
void crater_neighbor_build_with(crater_state *state, const crater_model *model, crater_history *history);

/* Finds the relaxing sibling pairs of the pair list (after a build or a load; breakage.c). */
void crater_siblings_scan(crater_state *state, const crater_model *model);

/* World position of a body-frame point of the hammer. */
void crater_quat_rotate(const double q[4], const double v[3], double out[3]);

/* The force limit F_lim (docs/model.md §8) for a grain of strength sigma_lim (crater_force_limit without
 * the power law, for callers that computed sigma_lim once per grain). */
static inline double crater_force_limit_at(double sigma, double r_eff, double e_eff) {
  double a = 3.0 * r_eff / (4.0 * e_eff);
  return CRATER_PI * CRATER_PI * CRATER_PI * sigma * sigma * sigma * a * a;
}

#endif
