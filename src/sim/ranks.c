/* A run's ranks (sim/ranks.h): MPI_COMM_WORLD in a build with MPI; one process otherwise. */
#define _POSIX_C_SOURCE 200809L /* nanosleep */
#include "sim/ranks.h"

#include <stdio.h>
#include <stdlib.h>

#include "engine/breakage.h"

#ifdef CRATER_HAVE_SPLIT
#include <mpi.h>
#include <time.h>

#include "split/split.h"

int run_ranks_rank(void) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  return rank;
}

/* Polled, not blocked on: OpenMPI's blocking wait spins on a core, and the ranks wait here
 * while rank 0 alone works (the movie and plots at the end of a run), on the cores it needs. */
int run_ranks_worst(int status) {
  int worst = status, done = 0;
  MPI_Request request;
  MPI_Iallreduce(&status, &worst, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD, &request);
  const struct timespec nap = {0, 1000000};
  while (MPI_Test(&request, &done, MPI_STATUS_IGNORE) == MPI_SUCCESS && !done) nanosleep(&nap, NULL);
  return worst;
}

void run_ranks_share(void *data, size_t bytes) { MPI_Bcast(data, (int)bytes, MPI_BYTE, 0, MPI_COMM_WORLD); }

int run_ranks_begin(crater_state *state, const crater_model *model, crater_error *err) {
  return crater_split_begin(state, model, MPI_COMM_WORLD, err);
}

void run_ranks_gather(const crater_state *state, crater_state *whole) { crater_split_gather(state, whole); }

double run_ranks_place(crater_state *state, const crater_model *model, double x, double y, double gap, double v0) {
  return crater_split_hammer_place(state, model, x, y, gap, v0);
}

void run_ranks_footprint(const crater_state *state, const crater_model *model, double x, double y,
                         crater_footprint *out) {
  crater_split_hammer_footprint(state, model, x, y, out);
}

int64_t run_ranks_breakage(crater_state *state, const crater_model *model) {
  return crater_split_breakage_check(state, model);
}

void run_ranks_join(crater_state *state, const crater_model *model) { crater_split_join(state, model); }

void run_ranks_end(crater_state *state) { crater_split_end(state); }

_Noreturn void run_ranks_abort(const char *message) {
  fprintf(stderr, "crater: %s (rank %d; every rank stops: resume from the last checkpoint)\n", message,
          run_ranks_rank());
  fflush(stderr);
  MPI_Abort(MPI_COMM_WORLD, 1);
  exit(1); /* MPI_Abort does not return */
}

#else /* one process */

int run_ranks_rank(void) { return 0; }
int run_ranks_worst(int status) { return status; }
void run_ranks_share(void *data, size_t bytes) { (void)data, (void)bytes; }

int run_ranks_begin(crater_state *state, const crater_model *model, crater_error *err) {
  (void)state, (void)model;
  return crater_fail(err, 2, "this crater was built without MPI: it cannot split a bed over ranks");
}

void run_ranks_gather(const crater_state *state, crater_state *whole) { (void)state, (void)whole; }

double run_ranks_place(crater_state *state, const crater_model *model, double x, double y, double gap, double v0) {
  return crater_hammer_place(state, model, x, y, gap, v0);
}

void run_ranks_footprint(const crater_state *state, const crater_model *model, double x, double y,
                         crater_footprint *out) {
  crater_hammer_footprint(state, model, x, y, out);
}

int64_t run_ranks_breakage(crater_state *state, const crater_model *model) {
  return crater_breakage_check(state, model, NULL);
}

void run_ranks_join(crater_state *state, const crater_model *model) { (void)state, (void)model; }

void run_ranks_end(crater_state *state) { (void)state; }

_Noreturn void run_ranks_abort(const char *message) {
  fprintf(stderr, "crater: %s\n", message);
  exit(1);
}

#endif
