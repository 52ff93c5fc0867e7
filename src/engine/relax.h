/* The relaxation of sibling fragments, a contact sub-model of the pair contacts (docs/model.md
 * §9, breakage.dispersal relaxed and bulking). The four fragments of a break fill their
 * parent's sphere only by overlapping; a relaxing pair measures its overlap from a reference
 * (crater_pairs.offset) that shrinks from the birth overlap to zero over relax_time, but no
 * faster than the pair's push stays under relax_force F_lim. The pair contact subtracts the
 * reference from the overlap and books fn * offset_drop, the work the shrinking reference put
 * into the spring, as injected energy (forces.c).
 *
 * The sub-model keeps an index of the relaxing pairs (crater_relax), found after every change
 * of the pair list, and steps their references once per step as a job of the force stage's
 * parallel region (crater_relax_job), each range's thread the references it reads. */
#ifndef CRATER_ENGINE_RELAX_H
#define CRATER_ENGINE_RELAX_H

#include "engine/state.h"
#include "engine/threads.h"

/* Finds the relaxing pairs of the pair list (after a build, a local update or a load): siblings
 * while their schedule runs, and every pair that still holds a reference overlap. Siblings met
 * for the first time start on the schedule. */
void crater_relax_scan(crater_state *state, const crater_model *model);

/* A new pair k of a build, without history, one of whose grains is a fragment born at this
 * instant: it takes over its parent's reference overlap with the other grain, from the
 * captured history (a fragment lies inside its parent, so it overlaps no more than the parent
 * did): a grain that breaks while still overlapping its own siblings must not hand its
 * fragments that overlap at full stiffness. */
void crater_relax_inherit(crater_state *state, int64_t k);

/* One step of the references, range by range, on the force stage's threads. */
extern const crater_range_job crater_relax_job;

/* One step of relaxing pair j (relax.pairs[j]) alone, at time t with its grains `overlap` apart;
 * 1 while it still relaxes. The references' job steps every pair this way, and a multi-rate
 * sub-step the fine pairs at their own rate (forces.c). */
int crater_relax_pair_step(crater_state *state, const crater_model *model, int64_t j, double overlap, double t);

/* The first relaxing pair at or after pair k (rx->pairs is in pair order): the force loops find
 * the relaxing pairs by a cursor instead of reading offset and offset_drop beside every pair
 * (a pair that left the list keeps its last drop, which must not be booked again). */
static inline int64_t crater_relax_from(const crater_relax *rx, int64_t k) {
  int64_t lo = 0, hi = rx->count;
  while (lo < hi) {
    int64_t mid = lo + (hi - lo) / 2;
    if (rx->pairs[mid] < k) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}

#endif
