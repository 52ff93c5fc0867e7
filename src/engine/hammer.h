/* The hammer (docs/model.md §1, §7): placement and removal, its contacts with grains and walls,
 * and its rigid-body motion. */
#ifndef CRATER_ENGINE_HAMMER_H
#define CRATER_ENGINE_HAMMER_H

#include "engine/state.h"
#include "engine/threads.h"

/* Places the hammer, axis vertical, centred on (x, y), `gap` above the lowest height at which
 * it overlaps no particle under its footprint, moving down at speed v0, and books the energy
 * this puts in. Returns the height of its bottom face. */
double crater_hammer_place(crater_state *state, const crater_model *model, double x, double y, double gap,
                           double v0);
/* crater_hammer_place in its two parts: the height of the hammer's centre standing level on
 * the bed at (x, y), which reads the whole bed, and the placement at that height, which reads
 * only the hammer (a split bed finds the height on one rank: split/split.h). */
double crater_hammer_standing_height(const crater_state *state, const crater_model *model, double x, double y);
double crater_hammer_place_at(crater_state *state, const crater_model *model, double x, double y, double zc,
                              double gap, double v0);
/* The key of the one-process order of the hammer's contacts with grain i (its dense index
 * here) at pebble: (pebble, the grain's cell in the grid of the last build, its one-process
 * dense index); and qsort's comparison of records that begin with such a key. */
void crater_hammer_key(const crater_state *state, int pebble, int64_t i, int64_t key[3]);
int crater_hammer_key_order(const void *a, const void *b);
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

/* The contact search, a run of pebbles per range of the force stage: the (pebble, particle)
 * pairs that touch, in pebble order and then grid order, from the cell grid of the last build. */
extern const crater_range_job crater_hammer_search_job;
/* Applies what the search found (or searches, serially, if it has not run), in pebble then
 * grid order: forces on grains and on the hammer; then the pebbles against the walls. */
void crater_hammer_contacts(crater_state *state, const crater_model *model);
/* Gravity, hammer damping, leapfrog of the centre of mass; unless guided, the angular momentum
 * and the orientation. With multi-rate, every sub-step. */
void crater_hammer_integrate(crater_state *state, const crater_model *model);

/* Multi-rate (multirate.h): after the step's first search, its near pairs are kept for the
 * later sub-steps, which find their contacts among them; a pair-list update inside a step
 * forgets them (a new grid, grains maybe reordered). */
void crater_hammer_near_found(crater_state *state, const crater_model *model);
void crater_hammer_near_forget(crater_state *state);
void crater_hammer_contacts_substep(crater_state *state, const crater_model *model);

#endif
