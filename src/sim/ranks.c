/* A run's ranks (sim/ranks.h): MPI_COMM_WORLD in a build with MPI; one process otherwise.
 * What works on the bed asks the bed whether it is split (its domain), so the run calls the
 * same function either way. */
#define _POSIX_C_SOURCE 200809L /* nanosleep */
#include "sim/ranks.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "engine/breakage.h"

#ifdef CRATER_HAVE_SPLIT
#include <mpi.h>
#include <time.h>

#include "split/split.h"
#define SPLIT(state) ((state)->domain.ops != NULL)
#endif

int run_ranks_rank(void) {
  int rank = 0;
#ifdef CRATER_HAVE_SPLIT
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
#endif
  return rank;
}

int run_ranks_piece(const crater_state *state, int *pieces) {
  int rank = 0, ranks = 1;
#ifdef CRATER_HAVE_SPLIT
  if (SPLIT(state)) MPI_Comm_rank(MPI_COMM_WORLD, &rank), MPI_Comm_size(MPI_COMM_WORLD, &ranks);
#else
  (void)state;
#endif
  *pieces = ranks;
  return rank;
}

/* Polled, not blocked on: OpenMPI's blocking wait spins on a core, and the ranks wait here
 * while rank 0 alone works (the movie and plots at the end of a run), on the cores it needs. */
int run_ranks_worst(int status) {
  int worst = status;
#ifdef CRATER_HAVE_SPLIT
  int done = 0;
  MPI_Request request;
  MPI_Iallreduce(&status, &worst, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD, &request);
  const struct timespec nap = {0, 1000000};
  while (MPI_Test(&request, &done, MPI_STATUS_IGNORE) == MPI_SUCCESS && !done) nanosleep(&nap, NULL);
#endif
  return worst;
}

void run_ranks_tightest_host(const crater_state *state, double need, double available, double host[3]) {
  host[0] = need, host[1] = available, host[2] = 1.0;
#ifdef CRATER_HAVE_SPLIT
  if (!SPLIT(state)) return;
  MPI_Comm node;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
  double mine[3] = {0.0, available, 1.0};
  MPI_Allreduce(&need, &mine[0], 1, MPI_DOUBLE, MPI_SUM, node);
  int on_host = 1, ranks = 1, rank = 0;
  MPI_Comm_size(node, &on_host);
  MPI_Comm_free(&node);
  mine[2] = (double)on_host;
  MPI_Comm_size(MPI_COMM_WORLD, &ranks), MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  double *every = rank == 0 ? malloc((size_t)ranks * sizeof mine) : NULL;
  MPI_Gather(mine, 3, MPI_DOUBLE, every, 3, MPI_DOUBLE, 0, MPI_COMM_WORLD);
  if (rank != 0) return;
  host[0] = 0.0, host[1] = INFINITY, host[2] = 1.0;
  for (int q = 0; q < ranks; q++) /* the smallest margin; a host that cannot tell has none to miss */
    if (every[3 * q + 1] - every[3 * q] < host[1] - host[0]) memcpy(host, &every[3 * q], sizeof mine);
  free(every);
#else
  (void)state;
#endif
}

void run_ranks_share(const crater_state *state, void *data, size_t bytes) {
#ifdef CRATER_HAVE_SPLIT
  if (SPLIT(state)) MPI_Bcast(data, (int)bytes, MPI_BYTE, 0, MPI_COMM_WORLD);
#else
  (void)state, (void)data, (void)bytes;
#endif
}

int run_ranks_begin(crater_state *state, const crater_model *model, crater_error *err) {
#ifdef CRATER_HAVE_SPLIT
  (void)err;
  crater_split_begin(state, model, MPI_COMM_WORLD);
  return 0;
#else
  (void)state, (void)model;
  return crater_fail(err, 2, "this crater was built without MPI: it cannot split a bed over ranks");
#endif
}

void run_ranks_gather(const crater_state *state, crater_state *whole) {
#ifdef CRATER_HAVE_SPLIT
  if (SPLIT(state)) crater_split_gather(state, whole);
#else
  (void)state, (void)whole;
#endif
}

double run_ranks_place(crater_state *state, const crater_model *model, double x, double y, double gap, double v0) {
#ifdef CRATER_HAVE_SPLIT
  if (SPLIT(state)) return crater_split_hammer_place(state, model, x, y, gap, v0);
#endif
  return crater_hammer_place(state, model, x, y, gap, v0);
}

void run_ranks_footprint(const crater_state *state, const crater_model *model, double x, double y,
                         crater_footprint *out) {
#ifdef CRATER_HAVE_SPLIT
  if (SPLIT(state)) {
    crater_split_hammer_footprint(state, model, x, y, out);
    return;
  }
#endif
  crater_hammer_footprint(state, model, x, y, out);
}

int64_t run_ranks_breakage(crater_state *state, const crater_model *model) {
#ifdef CRATER_HAVE_SPLIT
  if (SPLIT(state)) return crater_split_breakage_check(state, model);
#endif
  return crater_breakage_check(state, model, NULL);
}

void run_ranks_join(crater_state *state, const crater_model *model) {
#ifdef CRATER_HAVE_SPLIT
  if (SPLIT(state)) crater_split_join(state, model);
#else
  (void)state, (void)model;
#endif
}

void run_ranks_end(crater_state *state) {
#ifdef CRATER_HAVE_SPLIT
  if (SPLIT(state)) crater_split_end(state);
#else
  (void)state;
#endif
}

_Noreturn void run_ranks_abort(const char *message) {
#ifdef CRATER_HAVE_SPLIT
  fprintf(stderr, "crater: %s (rank %d; every rank stops: resume from the last checkpoint)\n", message,
          run_ranks_rank());
  fflush(stderr);
  MPI_Abort(MPI_COMM_WORLD, 1);
#else
  fprintf(stderr, "crater: %s\n", message);
#endif
  exit(1); /* MPI_Abort does not return */
}
