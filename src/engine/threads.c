#include "engine/threads.h"

#include <omp.h>

/* Threads are worth their fork and barrier only with enough particles per thread; below that
 * the one-thread path runs. Both paths give bit-identical results, so this changes speed only. */
static int64_t thread_grain = CRATER_MIN_PARTICLES_PER_THREAD;

void crater_engine_set_thread_grain(int64_t particles_per_thread) {
  thread_grain = particles_per_thread > 0 ? particles_per_thread : 1;
}

int crater_threads_for(int64_t particles) {
  int threads = omp_get_max_threads();
  return particles >= thread_grain * 2 ? threads : 1;
}
