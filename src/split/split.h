/* One bed split over MPI ranks (docs/design/one-bed-over-ranks.md): the state's domain
 * (engine/state.h) served by MPI. Each rank steps its own grains with the ghosts it needs,
 * and the results are the one-process run's bits at any number of ranks.
 *
 * The hammer steps on every rank alike: each rank finds its own grains' contacts, and every
 * rank adds every rank's contacts to the hammer in the one-process order (engine/hammer.c).
 * Between blows the hammer is placed with crater_split_hammer_place; grains break with
 * crater_split_breakage_check. Multi-rate sub-steps exchange the ghosts' kicks and take their
 * energy sums in the one-process order (engine/multirate.h). */
#ifndef CRATER_SPLIT_SPLIT_H
#define CRATER_SPLIT_SPLIT_H

#include <mpi.h>

#include "engine/engine.h"
#include "engine/hammer.h"

/* Splits the state every rank of comm holds alike (the same bed, loaded or made the same
 * way) over the ranks: rank 0 keeps every grain until the first step's build, which must be
 * a full one (state->need_rebuild set, as for a new bed), hands them out. */
void crater_split_begin(crater_state *state, const crater_model *model, MPI_Comm comm);

/* The whole bed on rank 0, as the one-process run holds it (its particles in their dense
 * order, its pair list in order, the hammer with its contacts in order, its scalars): what a
 * state file of the one-process run holds, so rank 0 can save the checkpoint one process
 * would; other ranks leave whole untouched. Collective. */
void crater_split_gather(const crater_state *state, crater_state *whole);

/* The hammer between blows on a split bed, as crater_hammer_place and crater_hammer_footprint
 * (engine/hammer.h) on the whole: the bed is gathered on rank 0, which finds the height (or
 * the footprint) and tells every rank. Collective; once a blow, so the gather costs little
 * beside the blow's steps, but rank 0 must hold the whole bed then. */
double crater_split_hammer_place(crater_state *state, const crater_model *model, double x, double y, double gap,
                                 double v0);
void crater_split_hammer_footprint(const crater_state *state, const crater_model *model, double x, double y,
                                   crater_footprint *out);

/* Breakage on a split bed (engine/breakage.h: crater_breakage_check): each rank looks for
 * failing grains among its own; when any fails, every rank gathers the whole bed, breaks it
 * as one process would, and the bed is split again (rank 0 holds it until the next step's
 * build, a full one, hands it out). Returns the grains broken, on every rank. Collective. */
int64_t crater_split_breakage_check(crater_state *state, const crater_model *model);

/* The whole bed back on every rank, as one process holds it (what a state file holds, and
 * what a loaded state makes from it), and the split ended. Collective. */
void crater_split_join(crater_state *state, const crater_model *model);

/* What the split has cost this rank since crater_split_begin or the last reset: the seconds
 * spent in its operations (the MPI calls, the packing around them, and the waits for slower
 * ranks), how often each ran, and the ghosts as they are now. */
typedef struct crater_split_stats {
  double seconds_ghosts;     /* the x, v, w exchange after every integrate */
  double seconds_reduce;     /* the reductions: largest, smallest, sums, block totals */
  double seconds_rearrange;  /* full builds: the reorder replayed, migration, ghosts made */
  double seconds_widen;      /* the ghosts added before local updates */
  int64_t exchanges, reductions, rearranges, widens;
  int64_t ghost_bytes_sent;  /* by the exchanges after integrate, in all */
  int64_t block_bytes_received; /* every rank's block sums, gathered for the block totals */
  int64_t own, ghosts;       /* grains held now: own and ghosts */
  int64_t ghosts_sent;       /* own grains sent to other ranks at each exchange */
  int64_t neighbours;        /* ranks sent to at each exchange */
} crater_split_stats;
void crater_split_stats_get(const crater_state *state, crater_split_stats *out);
void crater_split_stats_reset(crater_state *state);

/* Frees what the split holds; the state is then this rank's part alone. */
void crater_split_end(crater_state *state);

#endif
