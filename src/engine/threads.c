#include "engine/threads.h"

#include <omp.h>
#include <string.h>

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

void crater_cuts_balance(int64_t *cut, int64_t *old, const double *seconds, int ranges, int64_t n, int64_t align) {
  double total = 0.0;
  for (int t = 0; t < ranges; t++) total += seconds[t];
  if (!(total > 0.0)) return;
  memcpy(old, cut, (size_t)(ranges + 1) * sizeof(int64_t)); /* the cuts are rewritten in place */
  double before = 0.0; /* the time of the ranges before range t */
  for (int c = 1, t = 0; c < ranges; c++) {
    double target = total * c / ranges;
    while (t < ranges - 1 && before + seconds[t] < target) before += seconds[t++];
    int64_t width = old[t + 1] - old[t];
    double share = seconds[t] > 0.0 ? (target - before) / seconds[t] : 0.5;
    if (share < 0.0) share = 0.0;
    if (share > 1.0) share = 1.0;
    /* (rounded down, a cut stayed put while its ranges were 3 % apart: half the way was
     * under one alignment step) */
    double aim = (double)old[t] + share * (double)width;
    int64_t at = (int64_t)(0.5 * (aim + (double)old[c]) + 0.5 * (double)align) / align * align;
    cut[c] = at < cut[c - 1] ? cut[c - 1] : at > n ? n : at;
  }
}
