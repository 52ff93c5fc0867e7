#define _GNU_SOURCE /* sched_getaffinity */
/* What an MPI launcher told this process: its rank, and the cores it may use. */
#include <sched.h>
#include <stdlib.h>
#include <unistd.h>

#include "util/util.h"

int crater_launcher_rank(int *size) {
  static const char *const vars[][2] = {{"OMPI_COMM_WORLD_RANK", "OMPI_COMM_WORLD_SIZE"},
                                        {"PMIX_RANK", NULL},
                                        {"PMI_RANK", "PMI_SIZE"}};
  for (size_t k = 0; k < sizeof vars / sizeof vars[0]; k++) {
    const char *rank = getenv(vars[k][0]);
    if (!rank || !*rank) continue;
    const char *n = vars[k][1] ? getenv(vars[k][1]) : NULL;
    *size = n && *n ? atoi(n) : 0;
    return atoi(rank);
  }
  *size = 1;
  return -1;
}

/* The cores of the host, divided among the ranks on it unless mpirun bound this rank to
 * fewer; OMP_NUM_THREADS (mpirun -x OMP_NUM_THREADS=4) says it outright. */
int crater_rank_cores(int ranks_here) {
  const char *omp = getenv("OMP_NUM_THREADS");
  char *end = NULL;
  long n = omp ? strtol(omp, &end, 10) : 0;
  if (omp && end != omp && (*end == 0 || *end == ',') && n >= 1 && n <= 4096) return (int)n;
  long online = sysconf(_SC_NPROCESSORS_ONLN);
  if (online < 1) online = 1;
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) < online) return CPU_COUNT(&set);
  long share = online / (ranks_here > 0 ? ranks_here : 1);
  return share < 1 ? 1 : (int)share;
}
