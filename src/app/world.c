/* A command's MPI world (app/world.h). */
#include "app/world.h"

#include <stdio.h>

#include "util/util.h"

#ifdef CRATER_HAVE_SPLIT
#include <mpi.h>
#endif

int cli_world_begin(cli_world *w, const char *command) {
  int size = 1, rank = crater_launcher_rank(&size);
  w->split = 0, w->rank = 0, w->ranks = 1;
  if (rank < 0) return 0;
#ifdef CRATER_HAVE_SPLIT
  (void)command;
  MPI_Init(NULL, NULL);
  MPI_Comm_rank(MPI_COMM_WORLD, &w->rank);
  MPI_Comm_size(MPI_COMM_WORLD, &w->ranks);
  w->split = 1;
  return 0;
#else
  if (size == 1) return 0; /* mpirun -np 1: one process */
  if (rank == 0)
    fprintf(stderr, "crater %s: started by an MPI launcher with several ranks, but this crater was built without "
                    "MPI (CRATER_MPI=OFF, or CMake found no MPI): run crater %s without mpirun\n", command, command);
  return 2;
#endif
}

int cli_world_end(const cli_world *w, int status) {
#ifdef CRATER_HAVE_SPLIT
  if (w->split) {
    int worst = status;
    MPI_Allreduce(&status, &worst, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    MPI_Finalize();
    return worst;
  }
#else
  (void)w;
#endif
  return status;
}

int cli_world_threads(const cli_world *w) {
#ifdef CRATER_HAVE_SPLIT
  if (w->split) {
    MPI_Comm host;
    int here = 1;
    if (MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &host) == MPI_SUCCESS) {
      MPI_Comm_size(host, &here);
      MPI_Comm_free(&host);
    }
    return crater_rank_cores(here);
  }
#else
  (void)w;
#endif
  return 0;
}
