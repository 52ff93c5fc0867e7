/* The thread policy: how many threads a stage over n particles uses, and the jobs that ride on
 * another stage's parallel region. Results never depend on either: every sum has an order of
 * its own (docs/architecture.md, "Determinism in the code"). */
#ifndef CRATER_ENGINE_THREADS_H
#define CRATER_ENGINE_THREADS_H

#include <stdint.h>

struct crater_state;
struct crater_model;

/* Stages use several threads only with at least this many particles per thread (default
 * 4096); results are the same either way. Tests lower it to exercise the threaded path on
 * small beds (the environment variable CRATER_THREAD_GRAIN does the same for crater). */
#define CRATER_MIN_PARTICLES_PER_THREAD 4096
void crater_engine_set_thread_grain(int64_t particles_per_thread);

/* Threads to use for a stage over this many particles, or of this much work counted in grain
 * updates (a stage whose items cost more passes their count times their cost). */
int crater_threads_for(int64_t particles);

/* Steps between balancings of a stage's cuts (crater_cuts_balance). */
#define CRATER_BALANCE_STEPS 200

/* The cuts between `ranges` contiguous ranges of [0, n), moved so that each range would take
 * the same time, from each range's measured seconds since they were set (each range's time
 * spread evenly over its width): half the way there (times of a few hundred steps on a shared
 * machine are noisy), to the nearest multiple of `align`. old is scratch of ranges + 1. Where
 * the cuts are never changes results, only which thread computes what. */
void crater_cuts_balance(int64_t *cut, int64_t *old, const double *seconds, int ranges, int64_t n, int64_t align);

/* A job that rides on the force stage's parallel region, a part for each of its particle
 * ranges, so that a step syncs its threads once (each sync costs, and costs most on a loaded
 * machine where a thread may wait for one descheduled). begin runs serially before the region
 * with the number of ranges, and returns 0 when the job has nothing to do this step; part
 * runs for range `range`, the particles [first, last), on that range's thread, before the
 * range's pairs; end (may be NULL) runs serially after the region. The step names the jobs
 * (step.c); the force stage only runs them. */
typedef struct crater_range_job {
  const char *name;
  int (*begin)(struct crater_state *state, const struct crater_model *model, int ranges);
  void (*part)(struct crater_state *state, const struct crater_model *model, int range, int64_t first,
               int64_t last);
  void (*end)(struct crater_state *state, const struct crater_model *model, int ranges);
} crater_range_job;

#endif
