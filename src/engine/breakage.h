/* Particle breakage by fragment replacement (docs/model.md §8, §9), between steps. */
#ifndef CRATER_ENGINE_BREAKAGE_H
#define CRATER_ENGINE_BREAKAGE_H

#include "engine/state.h"

/* Replaces every breakable grain whose criticality has reached 1 (F >= F_lim at any contact)
 * by 4 fragments, in id order, then rebuilds the pair list. Books the energy the breaks put
 * in. Returns the number of grains broken; broken_ids (if not NULL) receives their ids. */
int64_t crater_breakage_check(crater_state *state, const crater_model *model, int64_t **broken_ids);

/* Fragment geometry, for tests: the 4 centres (body offsets from the parent centre) of a
 * break of grain `id` (orientation from the seeded stream) and their radius. */
void crater_fragment_offsets(const crater_model *model, int64_t id, double radius, double offsets[4][3],
                             double *fragment_radius);

#endif
