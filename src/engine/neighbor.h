/* The neighbour stage: a half pair list with a skin (a Verlet list) from the cell grid, rebuilt
 * only when some particle has moved more than half the skin or the particle set changed, or
 * patched for a few fast grains; contact history carried over by id pair. */
#ifndef CRATER_ENGINE_NEIGHBOR_H
#define CRATER_ENGINE_NEIGHBOR_H

#include "engine/state.h"

/* The stage: a build, a local update or nothing. */
void crater_neighbor_update(crater_state *state, const crater_model *model);
/* A full build (captures the history first). */
void crater_neighbor_build(crater_state *state, const crater_model *model);
/* A full build from the history captured before (crater_history_capture): breakage captures
 * it, replaces grains, then builds. */
void crater_neighbor_build_captured(crater_state *state, const crater_model *model);
/* Rebuilds the cell grid of a loaded state, finds its relaxing pairs and marks what was made
 * from the pair list out of date. */
void crater_neighbor_restore(crater_state *state, const crater_model *model);

/* Brute-force candidate pairs (for tests): fills pairs (a < b by id) within cutoff + skin. */
int64_t crater_pairs_brute_force(const crater_state *state, double skin, int32_t **a, int32_t **b);

#endif
