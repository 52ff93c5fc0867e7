/* Sample preparation (docs/model.md §6): a generated or given bed, settled under gravity. */
#ifndef CRATER_ENGINE_PREP_H
#define CRATER_ENGINE_PREP_H

#include "engine/state.h"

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

#endif
