/* Pair forces: every particle's contact forces summed in pair order, the order of the plain
 * one-thread loop, whatever the number of threads.
 *
 * The pair list is sorted by the lower dense index of each pair (it is built particle by
 * particle, in dense order, which the neighbour list keeps sorted by cell). With T threads,
 * the particles are cut into T contiguous ranges, balanced by pairs; thread t takes the pairs
 * whose lower particle is in its range, in order, and writes only its own particles. The few
 * pairs that reach into a later thread's range (those across the T - 1 cuts, a layer of cells
 * each) are computed first, by the thread that owns their upper particle: it adds their force
 * to that particle before any other, which is their place in pair order, because all of
 * them precede the pairs of its own range. They store their force, and their lower
 * particle's thread, once that range has published that it is done with them, adds it at
 * their place in its loop. So each particle gets the same additions in the same order as with
 * one thread: the bits do not depend on T, and with one thread nothing is stored at all.
 *
 * Energies are summed per block of ENERGY_BLOCK lower particles (the cuts are on block
 * boundaries), each pair's terms added in pair order within a block, the crossing pairs' at
 * their place; then block after block. */
#include "engine/forces.h"

#include <math.h>
#include <sched.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <omp.h>

#include "engine/contact.h"
#include "engine/contact_batch.h"
#include "engine/multirate.h"
#include "engine/relax.h"
#include "engine/threads.h"

/* a crossing pair's stored force on a, n x force, and rolling moment on a */
#define CROSS_FM 9
/* particles per energy block, and the granularity of the cuts between threads */
#define ENERGY_BLOCK 128
/* pairs whose contact test is made ahead of the loop at a time (the bits of a word) */
#define PAIR_CHUNK CRATER_BATCH

/* The contact test, made ahead of the pair loop and again in it: 1 when the spheres of radii
 * summing to reach at xa and xb are apart; d gets the vector from a to b, *dist2 its square. */
__attribute__((always_inline)) static inline int pair_apart(const double *xa, const double *xb, double reach,
                                                             double d[3], double *dist2) {
  d[0] = xb[0] - xa[0], d[1] = xb[1] - xa[1], d[2] = xb[2] - xa[2];
  *dist2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
  return *dist2 >= reach * reach;
}

/* Bits k0 .. k0 + count - 1 (count <= 64) of the bit array words, as bits 0 .. count - 1;
 * the word after the one that holds the last bit is read, and must exist. */
static inline uint64_t crater_bits_at(const uint64_t *words, int64_t k0, int count) {
  const int64_t w = k0 >> 6;
  const int off = (int)(k0 & 63);
  uint64_t bits = words[w] >> off;
  if (off) bits |= words[w + 1] << (64 - off);
  return count < 64 ? bits & ((1ull << count) - 1) : bits;
}

/* The pair is out of contact: its history ends. */
static inline void pair_history_end(double *shear, double *roll, double *dmax) {
  *dmax = 0.0;
  shear[0] = shear[1] = shear[2] = 0.0;
  if (roll) roll[0] = roll[1] = roll[2] = 0.0;
}

/* pair_contact_at for a pair whose contact test passed (pair_apart gave d and dist2), so that
 * the pair loop, which made the test ahead, does not make it again. 0 when the overlap is
 * not past a relaxing pair's reference. */
__attribute__((always_inline)) static inline int pair_touch(const crater_contact_law *law, double dt, double ra, double rb,
                                                             const double d[3], double dist2, const double *va,
                                                             const double *vb, const double *wa, const double *wb,
                                                             double *shear, double *roll, double *dmax, double offset,
                                                             double offset_drop, double force[3], double moment[3],
                                                             double mroll[3], crater_contact_energy *e, double *injected) {
  /* the history's size first: its divide then runs beside the distance's square root */
  double mag2 = crater_history_mag2(shear), inv_mag2 = crater_history_inverse(mag2);
  const double reach = ra + rb;
  double dist = sqrt(dist2);
  double inv = 1.0 / dist;
  double n[3] = {d[0] * inv, d[1] * inv, d[2] * inv};
  /* relaxing siblings push on each other only past their shrinking reference overlap */
  double overlap = reach - dist - offset;
  if (overlap <= 0.0) {
    pair_history_end(shear, roll, dmax);
    return 0;
  }
  /* One contact point for both grains, on the line of centres at s r_a from a and s r_b from
   * b, s = dist / (r_a + r_b): the two moments then balance the forces' couple, and the total
   * angular momentum is conserved (test_engine_conservation). Arms of the full radii would
   * put the points an overlap apart and leak delta n x F_s per contact.
   * contact-point velocity of b relative to a: v_b + w_b x (-s r_b n) - v_a - w_a x (s r_a n) */
  double s = dist / reach, sa = s * ra, sb = s * rb;
  double wsum[3] = {sa * wa[0] + sb * wb[0], sa * wa[1] + sb * wb[1], sa * wa[2] + sb * wb[2]};
  double spin[3];
  crater_cross(wsum, n, spin);
  double vrel[3] = {vb[0] - va[0] - spin[0], vb[1] - va[1] - spin[1], vb[2] - va[2] - spin[2]};
  double fn;
  if (roll) {
    double wrel[3] = {wb[0] - wa[0], wb[1] - wa[1], wb[2] - wa[2]};
    fn = crater_contact_force_rolling(law, n, overlap, vrel, wrel, ra * rb / reach, dt, shear, roll, dmax, force,
                                      mroll, e);
  } else {
    fn = crater_contact_force_from(law, n, overlap, vrel, dt, shear, mag2, inv_mag2, dmax, force, e);
  }
  /* the reference shrank by offset_drop at fixed positions: work put into the spring */
  *injected += fn * offset_drop;
  double sn[3] = {s * n[0], s * n[1], s * n[2]};
  crater_cross(sn, force, moment); /* the moment on a is r_a times it, on b r_b times it */
  return 1;
}

/* Force on a from b for pair k, and n x force; with rolling resistance (roll not NULL) the
 * rolling moment on a into mroll. Returns 1 when in contact. */
__attribute__((always_inline)) static inline int pair_contact_at(const crater_particles *p, const crater_contact_law *law,
                                                                  double dt, int64_t ia, int64_t ib, const double *xa,
                                                                  const double *xb, const double *va, const double *vb,
                                                                  const double *wa, const double *wb, double *shear,
                                                                  double *roll, double *dmax, double offset,
                                                                  double offset_drop, double force[3], double moment[3],
                                                                  double mroll[3], crater_contact_energy *e,
                                                                  double *injected) {
  double ra = p->radius[ia], rb = p->radius[ib];
  double reach = ra + rb, d[3], dist2;
  if (pair_apart(xa, xb, reach, d, &dist2)) {
    if (*dmax != 0.0) pair_history_end(shear, roll, dmax); /* the pair separated */
    return 0;
  }
  return pair_touch(law, dt, ra, rb, d, dist2, va, vb, wa, wb, shear, roll, dmax, offset, offset_drop, force, moment,
                    mroll, e, injected);
}

/* The pair's contact with both grains where they are, at their velocities (single-rate). */
__attribute__((always_inline)) static inline int pair_contact(const crater_particles *p, const crater_contact_law *law, double dt,
                               int64_t ia, int64_t ib, double *shear, double *roll, double *dmax, double offset,
                               double offset_drop, double force[3], double moment[3], double mroll[3],
                               crater_contact_energy *e, double *injected) {
  return pair_contact_at(p, law, dt, ia, ib, &p->x[3 * ia], &p->x[3 * ib], &p->v[3 * ia], &p->v[3 * ib], &p->w[3 * ia],
                         &p->w[3 * ib], shear, roll, dmax, offset, offset_drop, force, moment, mroll, e, injected);
}

/* ---- multi-rate (multirate.h): a slow pair, one that steps at a finer level than dt or has a
 * grain that kicks may have reached, at sub-step 0, where every grain steps: at its level's dt,
 * each grain's mean motion over the pair's last interval, and each grain takes its share of the
 * force, 2^-(level difference) of it (the pair steps that much more often than the grain). */


/* Pair k's contact at its level, its grains at xa and xb: the level's dt, and each grain's mean
 * motion over the pair's last interval when kicks changed its velocity inside it. */
__attribute__((always_inline)) static inline int level_pair_contact(const crater_state *state,
                                                                     const crater_contact_law *law, int64_t k,
                                                                     const double *xa, const double *xb, double *shear,
                                                                     double *roll, double *dmax, double offset,
                                                                     double offset_drop, double fm[9],
                                                                     crater_contact_energy *e, double *injected) {
  const crater_particles *p = &state->particles;
  const crater_pairs *pr = &state->pairs;
  int64_t ia = pr->a[k], ib = pr->b[k];
  int level = state->levels.pair_level[k] & 0x7f;
  const double *va = &p->v[3 * ia], *vb = &p->v[3 * ib], *wa = &p->w[3 * ia], *wb = &p->w[3 * ib];
  double mv[12];
  if (crater_levels_mean_motion(state, ia, level, mv, mv + 3)) va = mv, wa = mv + 3;
  if (crater_levels_mean_motion(state, ib, level, mv + 6, mv + 9)) vb = mv + 6, wb = mv + 9;
  return pair_contact_at(p, law, state->levels.dt[level], ia, ib, xa, xb, va, vb, wa, wb, shear, roll, dmax, offset,
                         offset_drop, fm, fm + 3, fm + 6, e, injected);
}

/* A slow pair at sub-step 0, where every grain is at its x: off the plain loop's path. */
__attribute__((noinline)) static int slow_pair_contact(const crater_state *state, const crater_contact_law *law, int64_t k,
                                                       double *shear, double *roll, double *dmax, double offset,
                                                       double offset_drop, double fm[9], crater_contact_energy *e,
                                                       double *injected) {
  const double *x = state->particles.x;
  return level_pair_contact(state, law, k, &x[3 * state->pairs.a[k]], &x[3 * state->pairs.b[k]], shear, roll, dmax,
                            offset, offset_drop, fm, e, injected);
}

/* Grain i of slow pair k takes its share of the pair's force on a (sign +1 for a, -1 for b). */
static inline void slow_pair_add(crater_particles *p, const crater_levels *lv, int64_t k, int64_t i, double sign,
                                 const double fm[9], int rolling) {
  double w = crater_level_share((lv->pair_level[k] & 0x7f) - p->level[i]), sw = sign * w, r = p->radius[i];
  double *f = &p->f[3 * i], *t = &p->t[3 * i];
  f[0] += sw * fm[0], f[1] += sw * fm[1], f[2] += sw * fm[2];
  t[0] += w * (r * fm[3]), t[1] += w * (r * fm[4]), t[2] += w * (r * fm[5]);
  if (rolling) t[0] += sw * fm[6], t[1] += sw * fm[7], t[2] += sw * fm[8];
}

/* One grain's side of a pair (sign +1 for a, -1 for b): the force on a, f, the moment arm's
 * s n x f, m, of which the grain's moment is its radius r times, and (roll not NULL) the
 * rolling moment on a. A sign of +-1 multiplies exactly: the same bits as adding or
 * subtracting. */
__attribute__((always_inline)) static inline void grain_add(double *force, double *torque, double r, double sign,
                                                            const double f[3], const double m[3], const double *roll) {
  force[0] += sign * f[0], force[1] += sign * f[1], force[2] += sign * f[2];
  torque[0] += r * m[0], torque[1] += r * m[1], torque[2] += r * m[2];
  if (roll) torque[0] += sign * roll[0], torque[1] += sign * roll[1], torque[2] += sign * roll[2];
}

/* Lane j of the batch: pair k, its test's d and dist2 in g. */
static inline void batch_gather(crater_contact_batch *b, int j, const crater_particles *p, const crater_pairs *pr,
                                int64_t k, const double g[4]) {
  const int64_t ia = pr->a[k], ib = pr->b[k];
  const double *va = &p->v[3 * ia], *vb = &p->v[3 * ib], *wa = &p->w[3 * ia], *wb = &p->w[3 * ib];
  const double *h = &pr->shear[3 * k];
  for (int c = 0; c < 3; c++) {
    b->d[c][j] = g[c], b->dv[c][j] = vb[c] - va[c];
    b->wa[c][j] = wa[c], b->wb[c][j] = wb[c], b->shear[c][j] = h[c];
  }
  b->dist2[j] = g[3], b->ra[j] = p->radius[ia], b->rb[j] = p->radius[ib], b->dmax[j] = pr->dmax[k];
}

/* Cuts for `threads` threads about equal in pairs. */
static void cuts_by_pairs(crater_force_plan *pl, const crater_pairs *pr, int64_t n, int threads) {
  const int64_t np = pr->count, B = ENERGY_BLOCK;
  pl->cut[0] = 0, pl->cut[threads] = n;
  for (int t = 1; t < threads; t++) {
    int64_t k = np * t / threads;
    int64_t at = np > 0 ? (int64_t)crater_pair_lo(pr, k) / B * B : n * t / threads / B * B;
    pl->cut[t] = at < pl->cut[t - 1] ? pl->cut[t - 1] : at > n ? n : at;
  }
}

/* A split bed (state.h, crater_domain): the ghosts below as range 0, the own grains cut into
 * `threads` ranges about equal in pairs on block boundaries of the one-process index, the
 * ghosts above as the last range. Ghosts have no pairs of their own (no pair of two ghosts is
 * built), so the ghost ranges only take the pairs that cross into them, as any range does. */
static void cuts_split(crater_state *state, int threads) {
  const crater_pairs *pr = &state->pairs;
  crater_force_plan *pl = &state->plan;
  const int64_t B = ENERGY_BLOCK, n = state->particles.count, np = pr->count;
  const int64_t lo = state->domain.own_lo, hi = state->domain.own_hi, shift = state->domain.shift;
  int64_t first = 0; /* the own grains' pairs: first .. last - 1 */
  while (first < np && crater_pair_lo(pr, first) < lo) first++;
  int64_t last = first;
  while (last < np && crater_pair_lo(pr, last) < hi) last++;
  pl->cut[0] = 0, pl->cut[1] = lo, pl->cut[threads + 1] = hi, pl->cut[threads + 2] = n;
  for (int t = 1; t < threads; t++) {
    int64_t k = first + (last - first) * t / threads;
    int64_t at = k < last ? (int64_t)crater_pair_lo(pr, k) : lo + (hi - lo) * t / threads;
    at = (at + shift) / B * B - shift;
    pl->cut[t + 1] = at < pl->cut[t] ? pl->cut[t] : at > hi ? hi : at;
  }
}

/* The plan's ranges for `workers` threads: theirs, and a split bed's ghosts' two. */
static int plan_ranges(const crater_state *state, int workers) { return workers + (state->domain.ops ? 2 : 0); }

const crater_force_plan *crater_force_plan_of_step(const crater_state *state) {
  const crater_force_plan *pl = &state->plan;
  const int workers = crater_threads_for(crater_own_hi(state) - crater_own_lo(state));
  return workers > 1 && pl->threads == plan_ranges(state, workers) && pl->pairs_version == state->pairs.version &&
                 pl->cut[pl->threads] == state->particles.count
             ? pl
             : NULL;
}

/* The plan for `threads` threads: particle ranges on block boundaries, cut about equal in
 * time (at first in pairs); and the pairs across them. A split bed has two ranges more, its
 * ghosts', and its cuts are made afresh with each plan. */
static void make_plan(crater_state *state, int threads) {
  const crater_particles *p = &state->particles;
  const crater_pairs *pr = &state->pairs;
  crater_force_plan *pl = &state->plan;
  const int64_t n = p->count, np = pr->count;
  const int split = state->domain.ops != NULL;
  for (int64_t k = 1; k < np && threads > 1; k++)
    if (crater_pair_lo(pr, k) < crater_pair_lo(pr, k - 1)) threads = 1; /* never as built; one thread is exact anyway */
  int ranges = threads + (split ? 2 : 0);
  if (ranges > pl->range_capacity) {
    pl->range_capacity = ranges;
    pl->cut = crater_realloc(pl->cut, (size_t)(ranges + 1) * sizeof(int64_t));
    pl->cut_pair = crater_realloc(pl->cut_pair, (size_t)(ranges + 1) * sizeof(int64_t));
    pl->old_cut = crater_realloc(pl->old_cut, (size_t)(ranges + 1) * sizeof(int64_t));
    pl->range_seconds = crater_realloc(pl->range_seconds, (size_t)ranges * sizeof(double));
    pl->incoming_done = crater_realloc(pl->incoming_done, (size_t)ranges * sizeof(int64_t));
    for (int t = 0; t < ranges; t++) pl->incoming_done[t] = -1;
  }
  if (split) {
    cuts_split(state, threads);
    pl->cut_threads = 0;
    memset(pl->range_seconds, 0, (size_t)ranges * sizeof(double));
    pl->range_steps = 0;
  } else if (threads != pl->cut_threads) {
    cuts_by_pairs(pl, pr, n, threads);
    pl->cut_threads = threads, pl->cut_particles = n;
    memset(pl->range_seconds, 0, (size_t)threads * sizeof(double));
    pl->range_steps = 0;
  } else if (n != pl->cut_particles) {
    /* grains were added or removed (a break: the build after it sorts the fragments into
     * place): the cuts stay where the measured times put them, within the new count. Cut
     * again by pairs, they were off balance by up to 28 % for the 200 steps before the next
     * balancing, and in a blow's breakage a break comes every 180 steps. */
    for (int t = 1; t < threads; t++) {
      int64_t at = pl->cut[t] < n ? pl->cut[t] : n / ENERGY_BLOCK * ENERGY_BLOCK;
      pl->cut[t] = at < pl->cut[t - 1] ? pl->cut[t - 1] : at;
    }
    pl->cut[threads] = n;
    pl->cut_particles = n;
  } else if (pl->range_steps >= CRATER_BALANCE_STEPS) {
    /* by measured time: pairs are not all equally dear (at the bottom of a bed more of them
     * are in contact, and on the paper's bed cut by pairs the lower of two ranges took 28 %
     * longer than the upper) */
    crater_cuts_balance(pl->cut, pl->old_cut, pl->range_seconds, threads, n, ENERGY_BLOCK);
    memset(pl->range_seconds, 0, (size_t)threads * sizeof(double));
    pl->range_steps = 0;
  }
  threads = ranges;
  /* the first pair of each range, and the pairs whose upper particle is in a later range */
  int64_t crossing = 0;
  pl->cut_pair[0] = 0, pl->cut_pair[threads] = np;
  for (int t = 1, k = 0; t < threads; t++) {
    while (k < np && crater_pair_lo(pr, k) < pl->cut[t]) k++;
    pl->cut_pair[t] = k;
  }
  for (int t = 0; t + 1 < threads; t++) /* the last range has nothing after it */
    for (int64_t k = pl->cut_pair[t]; k < pl->cut_pair[t + 1]; k++) crossing += crater_pair_hi(pr, k) >= pl->cut[t + 1];
  pl->crossing = crossing;
  if (crossing > pl->cross_capacity || !pl->cross) {
    size_t cap = (size_t)(crossing > 2 * pl->cross_capacity ? crossing : 2 * pl->cross_capacity);
    if (cap == 0) cap = 1;
    pl->cross = crater_realloc(pl->cross, cap * sizeof(int64_t));
    pl->cross_fm = crater_realloc(pl->cross_fm, cap * CROSS_FM * sizeof(double));
    pl->cross_e = crater_realloc(pl->cross_e, cap * 4 * sizeof(double));
    pl->cross_on = crater_realloc(pl->cross_on, cap);
    pl->cross_capacity = (int64_t)cap;
  }
  int64_t q = 0;
  for (int t = 0; t + 1 < threads; t++)
    for (int64_t k = pl->cut_pair[t]; k < pl->cut_pair[t + 1]; k++)
      if (crater_pair_hi(pr, k) >= pl->cut[t + 1]) pl->cross[q++] = k;
  pl->threads = threads;
  pl->pairs_version = pr->version;
}

/* Crossing pair q: 1 when touching; its force on a and n x force into cross_fm, its energy
 * terms into cross_e (one value per term: the contact law adds each term once, so adding
 * them later gives the sums the pair would have made in place). */
__attribute__((always_inline)) static inline int crossing_terms(const crater_state *state, crater_pairs *pr,
                                                                const crater_force_plan *pl, const crater_relax *rx,
                                                                const crater_particles *p,
                                                                const crater_contact_law *law, double dt,
                                                                const uint8_t *slow, int64_t q) {
  int64_t k = pl->cross[q];
  double *fm = &pl->cross_fm[CROSS_FM * q], *eq = &pl->cross_e[4 * q];
  crater_contact_energy e = {0, 0, 0};
  double injected = 0.0, off = 0.0, drop = 0.0;
  int64_t r = crater_relax_from(rx, k);
  if (r < rx->count && rx->pairs[r] == k) off = pr->offset[k], drop = pr->offset_drop[k];
  double *roll = law->roll_friction > 0.0 ? &pr->roll[3 * k] : NULL;
  int touch = slow && slow[k]
                  ? slow_pair_contact(state, law, k, &pr->shear[3 * k], roll, &pr->dmax[k], off, drop, fm, &e, &injected)
                  : pair_contact(p, law, dt, pr->a[k], pr->b[k], &pr->shear[3 * k], roll, &pr->dmax[k], off, drop,
                                 fm, fm + 3, fm + 6, &e, &injected);
  eq[0] = e.elastic, eq[1] = e.hysteresis, eq[2] = e.friction, eq[3] = injected;
  return touch;
}

/* The range that particle i is in, searched from range u on. */
static inline int range_of(const crater_force_plan *pl, int64_t i, int u) {
  while (i >= pl->cut[u + 1]) u++;
  return u;
}

/* Waits until range u's phase 1 of this step is done (its thread publishes the epoch with
 * release order, so its crossing pairs' stored terms are seen whole); returns the seconds
 * waited. The thread it waits for is running, not blocked: it only spins, then yields. */
static double wait_incoming(const crater_force_plan *pl, int u) {
  if (__atomic_load_n(&pl->incoming_done[u], __ATOMIC_ACQUIRE) == pl->epoch) return 0.0;
  double start = omp_get_wtime();
  for (unsigned spins = 0; __atomic_load_n(&pl->incoming_done[u], __ATOMIC_ACQUIRE) != pl->epoch; spins++)
    if (spins > 4096) sched_yield();
  return omp_get_wtime() - start;
}

/* Phase 1 of range t: zero its particles and sums, then the pairs from earlier ranges into it,
 * in pair order: the first additions to its particles. slow (multi-rate): the pairs' slow-path
 * flags, NULL in a single-rate step (each phase has an instance for each, below). */
__attribute__((always_inline)) static inline void run_incoming(const crater_state *state, crater_pairs *pr, crater_force_plan *pl, const crater_relax *rx,
                         crater_particles *p, const crater_contact_law *law, double dt, const uint8_t *slow,
                         double *sums, int t) {
  const int64_t B = ENERGY_BLOCK, first = pl->cut[t], last = pl->cut[t + 1], shift = crater_block_shift(state);
  if (last > first) {
    memset(&p->f[3 * first], 0, (size_t)(last - first) * 3 * sizeof(double));
    memset(&p->t[3 * first], 0, (size_t)(last - first) * 3 * sizeof(double));
  }
  for (int64_t blk = (first + shift) / B; blk < (last + shift + B - 1) / B; blk++)
    memset(&sums[4 * blk], 0, 4 * sizeof(double));
  for (int64_t q = 0; q < pl->crossing; q++) {
    int64_t k = pl->cross[q];
    int32_t hi = crater_pair_hi(pr, k);
    if (hi < first || hi >= last) continue;
    const double *fm = &pl->cross_fm[CROSS_FM * q];
    pl->cross_on[q] = (unsigned char)crossing_terms(state, pr, pl, rx, p, law, dt, slow, q);
    if (!pl->cross_on[q]) continue;
    if (slow && slow[k]) {
      slow_pair_add(p, &state->levels, k, hi, hi == pr->b[k] ? -1.0 : 1.0, fm, law->roll_friction > 0.0);
      continue;
    }
    grain_add(&p->f[3 * hi], &p->t[3 * hi], p->radius[hi], hi == pr->b[k] ? -1.0 : 1.0, fm, fm + 3,
              law->roll_friction > 0.0 ? fm + 6 : NULL);
  }
  __atomic_store_n(&pl->incoming_done[t], pl->epoch, __ATOMIC_RELEASE);
}

/* Phase 2 of range t: its pairs in order. A pair into a later range waits for that range's
 * phase 1, which computed it; returns the seconds waited. */
__attribute__((always_inline)) static inline double run_range(const crater_state *state, crater_pairs *pr, const crater_force_plan *pl,
                      const crater_relax *rx, crater_particles *p, const crater_contact_law *law, double dt,
                      const uint8_t *slow, double *sums, int t) {
  const int64_t B = ENERGY_BLOCK, nrelax = rx->count, shift = crater_block_shift(state);
  const int rolling = law->roll_friction > 0.0;
  crater_contact_energy e = {0, 0, 0};
  double injected = 0.0;
  int64_t blk = -1, q = 0, r = crater_relax_from(rx, pl->cut_pair[t]);
  while (q < pl->crossing && pl->cross[q] < pl->cut_pair[t]) q++;
  int64_t next_cross = q < pl->crossing ? pl->cross[q] : INT64_MAX;
  int64_t next_relax = r < nrelax ? rx->pairs[r] : INT64_MAX;
  double waited = 0.0;
  const int64_t end = pl->cut_pair[t + 1];
  /* plain contacts go through the batch when the law is the batch's */
  const int batched = !rolling && law->k_shear > 0.0;
  crater_contact_batch batch_store, *batch = &batch_store;
  for (int64_t k0 = pl->cut_pair[t]; k0 < end; k0 += PAIR_CHUNK) {
    const int64_t kn = k0 + PAIR_CHUNK < end ? k0 + PAIR_CHUNK : end;
    /* The chunk's pairs that go through the loop below: those touching, and those that always
     * do (a pair into a later range, a relaxing pair, a slow pair). A pair that does not touch
     * adds nothing to any sum, and skipping it here rather than at a branch in the loop spares
     * a mispredicted branch at about one pair in three; those that separated lose their
     * history here. The test is pair_contact_at's own (pair_apart), and the loop takes its
     * results from here rather than make it again. */
    uint64_t forced = 0, todo = 0, separated = 0;
    double geom[PAIR_CHUNK][4]; /* each pair's d and dist2 from the test, for the loop */
    for (int64_t m = q; m < pl->crossing && pl->cross[m] < kn; m++) forced |= 1ull << (pl->cross[m] - k0);
    for (int64_t m = r; m < nrelax && rx->pairs[m] < kn; m++) forced |= 1ull << (rx->pairs[m] - k0);
    if (slow) forced |= crater_bits_at(state->levels.slow_bits, k0, (int)(kn - k0));
    for (int64_t k = k0; k < kn; k++) {
      const int64_t a = pr->a[k], b = pr->b[k];
      double *g = geom[k - k0];
      uint64_t apart = (uint64_t)pair_apart(&p->x[3 * a], &p->x[3 * b], p->radius[a] + p->radius[b], g, &g[3]);
      todo |= (apart ^ 1u) << (k - k0);
      separated |= (apart & (pr->dmax[k] != 0.0)) << (k - k0);
    }
    separated &= ~forced; /* (a forced pair's history is its own path's: a crossing pair's is
                           * another thread's) */
    const uint64_t touching = todo;
    todo |= forced;
    for (; separated; separated &= separated - 1) {
      int64_t k = k0 + __builtin_ctzll(separated);
      pair_history_end(&pr->shear[3 * k], rolling ? &pr->roll[3 * k] : NULL, &pr->dmax[k]);
    }
    /* the plain contacts' law all at once (contact_batch.h), lane after lane in pair order */
    const uint64_t plain = batched ? touching & ~forced : 0;
    int lanes = 0, lane = 0;
    for (uint64_t bits = plain; bits; bits &= bits - 1, lanes++)
      batch_gather(batch, lanes, p, pr, k0 + __builtin_ctzll(bits), geom[__builtin_ctzll(bits)]);
    if (lanes) crater_contact_batch_run(batch, lanes, law, dt);
    for (; todo; todo &= todo - 1) {
      const int64_t k = k0 + __builtin_ctzll(todo);
      int64_t ia = pr->a[k], ib = pr->b[k];
      /* (before reading the pair's reference, which that range's relaxation steps) */
      if (__builtin_expect(k == next_cross, 0)) waited += wait_incoming(pl, range_of(pl, crater_pair_hi(pr, k), t + 1));
      int64_t kblk = ((ia < ib ? ia : ib) + shift) / B;
      if (kblk != blk) { /* energies per block of lower particles */
        if (blk >= 0) {
          double *sb = &sums[4 * blk];
          sb[0] = e.elastic, sb[1] = e.hysteresis, sb[2] = e.friction, sb[3] = injected;
        }
        e.elastic = e.hysteresis = e.friction = injected = 0.0;
        blk = kblk;
      }
      double off = 0.0, drop = 0.0;
      if (__builtin_expect(k == next_relax, 0)) {
        off = pr->offset[k], drop = pr->offset_drop[k];
        r++;
        next_relax = r < nrelax ? rx->pairs[r] : INT64_MAX;
      }
      double *fa = &p->f[3 * ia], *fb = &p->f[3 * ib], *ta = &p->t[3 * ia], *tb = &p->t[3 * ib];
      double ra = p->radius[ia], rb = p->radius[ib];
      if (plain >> (k - k0) & 1u) {
        const int j = lane++;
        double *h = &pr->shear[3 * k];
        h[0] = batch->shear[0][j], h[1] = batch->shear[1][j], h[2] = batch->shear[2][j];
        pr->dmax[k] = batch->dmax[j];
        if (batch->on[j] == 0.0) continue;
        e.hysteresis += batch->hysteresis[j];
        e.elastic += batch->elastic[j];
        e.friction += batch->friction[j];
        const double f[3] = {batch->f[0][j], batch->f[1][j], batch->f[2][j]};
        const double m[3] = {batch->m[0][j], batch->m[1][j], batch->m[2][j]};
        grain_add(fa, ta, ra, 1.0, f, m, NULL);
        grain_add(fb, tb, rb, -1.0, f, m, NULL);
        continue;
      }
      if (__builtin_expect(k == next_cross, 0)) { /* into a later range: our side */
        const double *fm = &pl->cross_fm[CROSS_FM * q], *eq = &pl->cross_e[4 * q];
        int on = pl->cross_on[q++];
        next_cross = q < pl->crossing ? pl->cross[q] : INT64_MAX;
        e.elastic += eq[0], e.hysteresis += eq[1], e.friction += eq[2], injected += eq[3];
        if (!on) continue;
        if (slow && slow[k]) {
          int64_t lo = ia < ib ? ia : ib;
          slow_pair_add(p, &state->levels, k, lo, lo == ia ? 1.0 : -1.0, fm, rolling);
          continue;
        }
        if (ia < ib) grain_add(fa, ta, ra, 1.0, fm, fm + 3, rolling ? fm + 6 : NULL);
        else grain_add(fb, tb, rb, -1.0, fm, fm + 3, rolling ? fm + 6 : NULL);
        continue;
      }
      double fm[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
      if (__builtin_expect(slow && slow[k], 0)) {
        if (slow_pair_contact(state, law, k, &pr->shear[3 * k], rolling ? &pr->roll[3 * k] : NULL, &pr->dmax[k], off,
                              drop, fm, &e, &injected)) {
          slow_pair_add(p, &state->levels, k, ia, 1.0, fm, rolling);
          slow_pair_add(p, &state->levels, k, ib, -1.0, fm, rolling);
        }
        continue;
      }
      double *roll = rolling ? &pr->roll[3 * k] : NULL;
      if (!(touching >> (k - k0) & 1u)) { /* a relaxing pair apart */
        if (pr->dmax[k] != 0.0) pair_history_end(&pr->shear[3 * k], roll, &pr->dmax[k]);
        continue;
      }
      const double *g = geom[k - k0];
      if (!pair_touch(law, dt, ra, rb, g, g[3], &p->v[3 * ia], &p->v[3 * ib], &p->w[3 * ia], &p->w[3 * ib],
                      &pr->shear[3 * k], roll, &pr->dmax[k], off, drop, fm, fm + 3, fm + 6, &e, &injected))
        continue;
      grain_add(fa, ta, ra, 1.0, fm, fm + 3, rolling ? fm + 6 : NULL);
      grain_add(fb, tb, rb, -1.0, fm, fm + 3, rolling ? fm + 6 : NULL);
    }
  }
  if (blk >= 0) {
    double *sb = &sums[4 * blk];
    sb[0] = e.elastic, sb[1] = e.hysteresis, sb[2] = e.friction, sb[3] = injected;
  }
  return waited;
}

/* Each phase's single-rate instance, where the compiler knows there is no slow pair, and its
 * multi-rate one. */
static void run_incoming_single(const crater_state *state, crater_pairs *pr, crater_force_plan *pl,
                                const crater_relax *rx, crater_particles *p, const crater_contact_law *law, double dt,
                                double *sums, int t) {
  run_incoming(state, pr, pl, rx, p, law, dt, NULL, sums, t);
}
static void run_incoming_levels(const crater_state *state, crater_pairs *pr, crater_force_plan *pl,
                                const crater_relax *rx, crater_particles *p, const crater_contact_law *law, double dt,
                                const uint8_t *slow, double *sums, int t) {
  run_incoming(state, pr, pl, rx, p, law, dt, slow, sums, t);
}
static double run_range_single(const crater_state *state, crater_pairs *pr, const crater_force_plan *pl,
                               const crater_relax *rx, crater_particles *p, const crater_contact_law *law, double dt,
                               double *sums, int t) {
  return run_range(state, pr, pl, rx, p, law, dt, NULL, sums, t);
}
static double run_range_levels(const crater_state *state, crater_pairs *pr, const crater_force_plan *pl,
                               const crater_relax *rx, crater_particles *p, const crater_contact_law *law, double dt,
                               const uint8_t *slow, double *sums, int t) {
  return run_range(state, pr, pl, rx, p, law, dt, slow, sums, t);
}

/* The stage. One parallel region, one particle range per thread (should the runtime give
 * fewer threads, some take several): each range first runs its part of every job and takes
 * the pairs coming in from earlier ranges, then its own pairs (waiting, at a pair into a later
 * range, for that range's incoming pairs, not for every range at a barrier). Each range's
 * thread time goes to jobs_seconds (per job, then the pairs) for the step's profile. */
void crater_pair_forces(crater_state *state, const crater_model *model, const crater_range_job *const *jobs,
                        int njobs, double *jobs_seconds) {
  crater_particles *p = &state->particles;
  crater_pairs *pr = &state->pairs;
  crater_force_plan *pl = &state->plan;
  const crater_relax *rx = &state->relax;
  const crater_domain *d = &state->domain;
  const int64_t shift = crater_block_shift(state);
  const int64_t blocks = (p->count + shift + ENERGY_BLOCK - 1) / ENERGY_BLOCK;
  enum { TERMS = 4 };
  crater_block_sums_reserve(state, blocks > 0 ? blocks : 1, TERMS);
  int workers = crater_threads_for(crater_own_hi(state) - crater_own_lo(state));
  int threads = plan_ranges(state, workers);
  /* made again for new pairs, and every CRATER_BALANCE_STEPS steps to balance the cuts */
  if (pl->threads != threads || pl->pairs_version != pr->version || pl->range_steps >= CRATER_BALANCE_STEPS)
    make_plan(state, workers);
  threads = pl->threads; /* one, if the list were ever out of order */
  if (workers > 1) state->profile.split_steps++;
  double *sums = state->block_sums;
  const crater_contact_law *law = &model->particle_law;
  /* multi-rate: the pairs that take the slow path (none in a single-rate step) */
  const uint8_t *slow = state->levels.active ? state->levels.pair_level : NULL;
  const int columns = njobs + 1; /* the jobs, then the pairs */
  if (threads * columns > pl->job_capacity) {
    pl->job_capacity = threads * columns;
    pl->job_seconds = crater_realloc(pl->job_seconds, (size_t)pl->job_capacity * sizeof(double));
  }
  memset(pl->job_seconds, 0, (size_t)(threads * columns) * sizeof(double));
  unsigned runs = 0; /* bit j: job j runs this step */
  for (int j = 0; j < njobs; j++)
    if (jobs[j]->begin(state, model, threads)) runs |= 1u << j;
  pl->epoch++;
  /* One thread runs the same body without forking. A thread runs phase 1 of all its ranges
   * before phase 2 of any, so every wait in phase 2 is for a phase 1 that needs nothing. A
   * range's time, the measure its cut is balanced by, is both phases, less the waits: with no
   * barrier between them, a thread's ranges end when their own work is done. */
#pragma omp parallel num_threads(workers) if (workers > 1)
  {
    int id = omp_get_thread_num(), nt = omp_get_num_threads();
    for (int t = id; t < threads; t += nt) {
      double *seconds = &pl->job_seconds[t * columns], start = omp_get_wtime(), now;
      for (int j = 0; j < njobs; j++) {
        if (!(runs & 1u << j)) continue;
        jobs[j]->part(state, model, t, pl->cut[t], pl->cut[t + 1]);
        now = omp_get_wtime(), seconds[j] += now - start, start = now;
      }
      if (slow) run_incoming_levels(state, pr, pl, rx, p, law, state->dt, slow, sums, t);
      else run_incoming_single(state, pr, pl, rx, p, law, state->dt, sums, t);
      double took = omp_get_wtime() - start;
      seconds[njobs] += took;
      pl->range_seconds[t] += took;
    }
    for (int t = id; t < threads; t += nt) {
      double start = omp_get_wtime(), waited;
      if (slow) waited = run_range_levels(state, pr, pl, rx, p, law, state->dt, slow, sums, t);
      else waited = run_range_single(state, pr, pl, rx, p, law, state->dt, sums, t);
      double took = omp_get_wtime() - start - waited;
      pl->range_seconds[t] += took;
      pl->job_seconds[t * columns + njobs] += took;
    }
  }
  if (!d->ops && threads > 1) pl->range_steps++;
  for (int j = 0; j < njobs; j++)
    if (runs & 1u << j && jobs[j]->end) jobs[j]->end(state, model, threads);
  for (int c = 0; c < columns; c++) {
    jobs_seconds[c] = 0.0;
    for (int t = 0; t < threads; t++) jobs_seconds[c] += pl->job_seconds[t * columns + c];
  }
  double total[TERMS] = {0.0, 0.0, 0.0, 0.0};
  if (d->ops) { /* every rank's own blocks, in block order */
    int64_t first = (d->own_lo + shift) / ENERGY_BLOCK, end = (d->own_hi + shift + ENERGY_BLOCK - 1) / ENERGY_BLOCK;
    d->ops->block_totals(d, sums + TERMS * first, end - first, TERMS, TERMS, total);
  } else {
    for (int64_t blk = 0; blk < blocks; blk++)
      for (int k = 0; k < TERMS; k++) total[k] += sums[TERMS * blk + k];
  }
  state->step_energy[TERM_ELASTIC] = total[0];
  state->step_energy[TERM_HYSTERESIS] = total[1];
  state->step_energy[TERM_FRICTION] = total[2];
  state->step_energy[TERM_INJECTED] = total[3];
}

/* A sub-step after the first of a multi-rate step (multirate.h): the pairs whose level steps now,
 * finest first and in pair order within a level, each grain where it is at this sub-step; a
 * relaxing pair's reference shrinks at the pair's own steps (held for a coarse step, it would
 * drop in chunks the spring takes at once, and the work booked at the loaded end of each chunk
 * outgrew the work done: a blow on tiny.yaml at levels 2 gained 2-3 J a step and failed the
 * energy guard). Each pair's force on any thread (it writes only its own history), then all
 * given to the grains and summed serially in that order, so nothing depends on the threads. Only
 * the dissipated and injected energies are booked: the stored ones are measured at sub-step 0. */
enum { SUB_PAIR_TERMS = 13 }; /* force and moments (9), hysteresis, friction, injected, touching */
enum { SUB_PAIR_WORK = 4 };   /* a sub-step pair's cost in grain updates, roughly (the thread policy's unit) */

void crater_pair_forces_substep(crater_state *state, const crater_model *model) {
  crater_particles *p = &state->particles;
  crater_pairs *pr = &state->pairs;
  const crater_levels *lv = &state->levels;
  const crater_contact_law *law = &model->particle_law;
  const int rolling = law->roll_friction > 0.0;
  const int64_t due = lv->pairs_from[lv->due];
  const double now = state->time + (double)lv->sub * lv->dt[lv->top];
  double *terms = lv->pair_terms;
  /* threads by work: a sub-step pair (its grains' places and mean motion, the law, its terms
   * kept) costs several grain updates, and the fine pairs of a breakage blow (a few thousand)
   * ran on one thread, as slow on two as on one */
#pragma omp parallel for schedule(static) num_threads(crater_threads_for(SUB_PAIR_WORK * due))
  for (int64_t j = 0; j < due; j++) {
    int64_t k = lv->pairs[j], ia = pr->a[k], ib = pr->b[k];
    double bufa[3], bufb[3], *out = &terms[SUB_PAIR_TERMS * j];
    const double *xa = crater_levels_position(state, ia, bufa), *xb = crater_levels_position(state, ib, bufb);
    double off = 0.0, drop = 0.0;
    if (lv->pair_relax[j] >= 0 && lv->pair_relax[j] < state->relax.count) { /* (the relaxation may be over) */
      double d[3] = {xb[0] - xa[0], xb[1] - xa[1], xb[2] - xa[2]};
      double overlap = p->radius[ia] + p->radius[ib] - sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      crater_relax_pair_step(state, model, lv->pair_relax[j], overlap, now);
      off = pr->offset[k], drop = pr->offset_drop[k];
    }
    crater_contact_energy e = {0, 0, 0};
    double injected = 0.0;
    for (int c = 0; c < 9; c++) out[c] = 0.0;
    int touch = level_pair_contact(state, law, k, xa, xb, &pr->shear[3 * k], rolling ? &pr->roll[3 * k] : NULL,
                                   &pr->dmax[k], off, drop, out, &e, &injected);
    out[9] = e.hysteresis, out[10] = e.friction, out[11] = injected, out[12] = touch;
  }
  /* each pair adds at most one term to each sum (crater_contact_force), so these are the sums
   * a serial loop adding in place would make; a split bed's pairs count on the rank of their
   * lower grain, their sums taken in the one-process order */
  const int split = state->domain.ops != NULL;
  double *rows = split ? crater_levels_sum_rows(&state->levels, due) : NULL;
  int64_t own = 0;
  crater_contact_energy e = {0, 0, 0};
  double injected = 0.0;
  for (int64_t j = 0; j < due; j++) {
    const double *fm = &terms[SUB_PAIR_TERMS * j];
    int64_t k = lv->pairs[j], ia = pr->a[k], ib = pr->b[k];
    int level = lv->pair_level[k] & 0x7f;
    if (!split) e.hysteresis += fm[9], e.friction += fm[10], injected += fm[11];
    else if (!crater_is_ghost(state, ia < ib ? ia : ib)) {
      double *row = &rows[4 * own++];
      row[0] = (double)level, row[1] = fm[9], row[2] = fm[10], row[3] = fm[11];
    }
    if (fm[12] == 0.0) continue;
    double ra = p->radius[ia], rb = p->radius[ib];
    double fa[3] = {fm[0], fm[1], fm[2]}, fb[3] = {-fm[0], -fm[1], -fm[2]};
    double ta[3] = {ra * fm[3], ra * fm[4], ra * fm[5]}, tb[3] = {rb * fm[3], rb * fm[4], rb * fm[5]};
    if (rolling)
      for (int c = 0; c < 3; c++) ta[c] += fm[6 + c], tb[c] -= fm[6 + c];
    crater_levels_receive(state, ia, fa, ta, level);
    crater_levels_receive(state, ib, fb, tb, level);
  }
  if (split) {
    double sums[3];
    crater_levels_list_sums(state, rows, own, sums);
    e.hysteresis = sums[0], e.friction = sums[1], injected = sums[2];
  }
  state->step_energy[TERM_HYSTERESIS] += e.hysteresis;
  state->step_energy[TERM_FRICTION] += e.friction;
  state->step_energy[TERM_INJECTED] += injected;
}
