/* A run's ranks (run.c): a run alone, or one whose bed is split over the ranks of
 * MPI_COMM_WORLD (src/split), each rank stepping its part and rank 0 writing every output
 * from the bed gathered on it. Built without MPI a run is always alone, and these do what
 * one process does. */
#ifndef CRATER_SIM_RANKS_H
#define CRATER_SIM_RANKS_H

#include <stddef.h>

#include "engine/engine.h"
#include "engine/hammer.h"

/* This process's rank and the number of ranks of a split run (0 and 1 alone). */
int run_ranks_rank(void);
/* This rank's piece of a snapshot in pieces and (in *pieces) their number: the rank and the
 * ranks of a split bed, 0 of 1 otherwise (a run alone, under mpirun or not). */
int run_ranks_piece(const crater_state *state, int *pieces);
/* The worst (largest) of every rank's status. Collective. */
int run_ranks_worst(int status);
/* Memory before a split run steps: each rank gives what it will need on top of what it holds
 * (bytes) and what its host has left (INFINITY when it cannot tell); the ranks of one host
 * (MPI_COMM_TYPE_SHARED) add their needs. On rank 0, host gets the host of the smallest
 * margin: its ranks' need, what it has left and its number of ranks (alone: the arguments
 * and 1). Collective when the bed is split. */
void run_ranks_tightest_host(const crater_state *state, double need, double available, double host[3]);
/* Rank 0's bytes, to every rank, when the bed is split. Collective then. */
void run_ranks_share(const crater_state *state, void *data, size_t bytes);
/* Splits the bed every rank holds alike (src/split: crater_split_begin). Collective. */
int run_ranks_begin(crater_state *state, const crater_model *model, crater_error *err);
/* The whole bed on rank 0, as one process holds it (crater_split_gather); nothing alone.
 * Collective. From here on, each does what one process does when the bed is not split. */
void run_ranks_gather(const crater_state *state, crater_state *whole);
/* The hammer's placement and footprint (crater_hammer_place, _footprint; split:
 * crater_split_hammer_place, _footprint). */
double run_ranks_place(crater_state *state, const crater_model *model, double x, double y, double gap, double v0);
void run_ranks_footprint(const crater_state *state, const crater_model *model, double x, double y,
                         crater_footprint *out);
/* Breakage (crater_breakage_check; split: crater_split_breakage_check): the grains broken,
 * on every rank. */
int64_t run_ranks_breakage(crater_state *state, const crater_model *model);
/* The whole bed back on every rank and the split ended (crater_split_join). Collective. */
void run_ranks_join(crater_state *state, const crater_model *model);
void run_ranks_end(crater_state *state);
/* Rank 0 alone failed (a file it writes) while the ranks step together: every rank ends
 * (MPI_Abort), as it cannot tell the others without a collective they are not in. */
_Noreturn void run_ranks_abort(const char *message);

#endif
