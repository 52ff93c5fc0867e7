/* One bed split over MPI ranks (docs/design/one-bed-over-ranks.md): the state's domain
 * (engine/state.h) served by MPI. Each rank steps its own grains with the ghosts it needs,
 * and the results are the one-process run's bits at any number of ranks.
 *
 * Not built yet: the hammer, breakage, multi-rate stepping and local updates of the pair
 * list; a split run that meets one of them stops with a warning (crater_split_begin refuses
 * the first three). */
#ifndef CRATER_SPLIT_SPLIT_H
#define CRATER_SPLIT_SPLIT_H

#include <mpi.h>

#include "engine/engine.h"

/* Splits the state every rank of comm holds alike (the same bed, loaded or made the same
 * way) over the ranks: rank 0 keeps every grain until the first step's build, which must be
 * a full one (state->need_rebuild set, as for a new bed), hands them out. Returns 0, or -1
 * with a message in err when the model or state is one a split run cannot step yet. */
int crater_split_begin(crater_state *state, const crater_model *model, MPI_Comm comm, crater_error *err);

/* The whole bed on rank 0, as the one-process run holds it (its particles in their dense
 * order, its pair list in order, its scalars); other ranks leave whole untouched. Collective. */
void crater_split_gather(const crater_state *state, crater_state *whole);

/* Frees what the split holds; the state is then this rank's part alone. */
void crater_split_end(crater_state *state);

#endif
