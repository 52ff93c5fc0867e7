/* Multi-rate stepping: the levels, and the kicks (multirate.h; docs/model.md §4).
 *
 * Why dt is the generation-0 grains' single-rate step. An earlier version chose dt by cost
 * among power-of-two multiples of the finest grain's step, up to the coarsest grain's own: the
 * grains deep in a bed then stepped at their own stable step, 4.5 times the single-rate step the
 * walls set (2.9e-5 s against 1.3e-4 s on the paper's bed). Their contacts' own O(dt^2) error
 * grew with it, and a plain blow's energy residual came to 4e-4 of M g H against the 2e-4
 * single-rate keeps; a grain-grain contact took 7 steps instead of 30. Holding the bed's
 * original grains to the step they have without fragments keeps what single-rate gives them,
 * and it is the fragments, a few per cent of a bed, that single-rate makes everyone wait for.
 *
 * Why the levels are made only when the pair list is built or updated: a grain's stable step
 * depends on its mass and on whether a wall is within skin of it, and single-rate takes both
 * from where the grains are at a build or update (crater_stable_dt); made every step, they cost
 * passes over every grain and pair. Made from the same positions, the step of a bed without
 * fragments is single-rate's to the bit. */
#include "engine/multirate.h"

#include <math.h>
#include <string.h>

#include <omp.h>

#include "engine/threads.h"
#include "engine/timestep.h"

/* Room for the particles and pairs of the state and the fine ones; the kicks' buffer starts
 * zero and is kept zero but for the grains kicked in a sub-step. */
static void levels_reserve(crater_levels *lv, int64_t particles, int64_t pairs) {
  if (particles > lv->particle_capacity) {
    int64_t cap = particles + particles / 4 + 16, old = lv->particle_capacity;
    lv->kick = crater_realloc(lv->kick, (size_t)cap * 6 * sizeof(double));
    lv->kick_on = crater_realloc(lv->kick_on, (size_t)cap);
    lv->kicked = crater_realloc(lv->kicked, (size_t)cap * sizeof(int64_t));
    lv->grains = crater_realloc(lv->grains, (size_t)cap * sizeof(int64_t));
    memset(lv->kick + 6 * old, 0, (size_t)(cap - old) * 6 * sizeof(double));
    memset(lv->kick_on + old, 0, (size_t)(cap - old));
    lv->particle_capacity = cap;
  }
  if (pairs > lv->pair_capacity) {
    int64_t cap = pairs + pairs / 4 + 16;
    lv->pair_level = crater_realloc(lv->pair_level, (size_t)cap);
    lv->slow_bits = crater_realloc(lv->slow_bits, (size_t)(cap / 64 + 2) * sizeof(uint64_t));
    lv->pairs = crater_realloc(lv->pairs, (size_t)cap * sizeof(int64_t));
    lv->pair_relax = crater_realloc(lv->pair_relax, (size_t)cap * sizeof(int64_t));
    lv->pair_capacity = cap;
  }
}

static inline int pair_level_of(const crater_particles *p, const crater_pairs *pr, int64_t k) {
  int la = p->level[pr->a[k]], lb = p->level[pr->b[k]];
  return la > lb ? la : lb;
}

/* The pairs' flags and the lists, from the grains' levels and kickable flags (which the
 * coarser grain of every pair of two levels joins). A split bed (state.h, crater_domain): the
 * finest level and the slow paths' flag are every rank's, the ghosts' levels and flags their
 * own ranks' (a ghost's pairs are not all here), the grains' list the own grains alone;
 * collective, as every rank makes its lists at the same steps. */
static void make_lists(crater_state *state) {
  crater_levels *lv = &state->levels;
  crater_particles *p = &state->particles;
  const crater_pairs *pr = &state->pairs;
  const crater_relax *rx = &state->relax;
  const crater_domain *d = &state->domain;
  const int64_t n = p->count, np = pr->count, lo = crater_own_lo(state), hi = crater_own_hi(state);
  levels_reserve(lv, n, np);
  /* the finest level and the updates of a step (this rank's), from the grains' levels (a
   * loaded state has only those) */
  int top = 0;
  int64_t updates = 0;
  for (int64_t i = lo; i < hi; i++) {
    if (p->level[i] > top) top = p->level[i];
    updates += (int64_t)1 << p->level[i];
  }
  if (d->ops) top = (int)d->ops->max(d, (double)top);
  lv->top = top, lv->updates = updates;
  for (int L = 0; L <= CRATER_MAX_LEVELS; L++) lv->dt[L] = ldexp(state->dt, -L);
  /* The passes over the pairs, threaded: each thread a contiguous run of them (in the second,
   * of whole words of slow_bits). A grain of several pairs may be marked kickable by two
   * threads at once (the same byte set to 1: relaxed atomic stores). The fine pairs go into
   * their levels' lists in pair order: each thread's run of each level after the runs before
   * it. */
  const int threads = crater_threads_for(np / 4); /* a pair costs a fraction of a grain update */
  int64_t (*count_t)[CRATER_MAX_LEVELS + 2] = lv->list_counts;
  if (threads > lv->list_count_threads) {
    lv->list_counts = count_t = crater_realloc(lv->list_counts, (size_t)threads * sizeof *count_t);
    lv->list_count_threads = threads;
  }
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    for (int64_t k = np * t / nt; k < np * (t + 1) / nt; k++) {
      int64_t a = pr->a[k], b = pr->b[k];
      if (p->level[a] < p->level[b]) __atomic_store_n(&p->kickable[a], 1, __ATOMIC_RELAXED);
      else if (p->level[b] < p->level[a]) __atomic_store_n(&p->kickable[b], 1, __ATOMIC_RELAXED);
    }
  }
  if (d->ops) d->ops->ghosts(state, CRATER_GHOSTS_LEVELS);
  int runs = 1; /* the threads the runtime gave, each a run of pairs */
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    const int64_t k0 = np * t / nt / 64 * 64, k1 = t + 1 == nt ? np : np * (t + 1) / nt / 64 * 64;
    if (t == 0) runs = nt;
    int64_t *own = count_t[t];
    memset(own, 0, sizeof count_t[t]);
    uint64_t bits = 0; /* (k0 is a word's first bit) */
    for (int64_t k = k0; k < k1; k++) {
      int64_t a = pr->a[k], b = pr->b[k];
      int lc = pair_level_of(p, pr, k);
      uint8_t flag = (uint8_t)(lc > 0 || p->kickable[a] || p->kickable[b] ? 0x80 | lc : 0);
      lv->pair_level[k] = flag;
      bits |= (uint64_t)(flag != 0) << (k & 63);
      if ((k & 63) == 63 || k + 1 == k1) lv->slow_bits[k >> 6] = bits, bits = 0;
      own[lc]++;
    }
    if (t + 1 == nt) lv->slow_bits[(np + 63) / 64] = 0; /* (a chunk's bits read the word after) */
#pragma omp barrier
    /* where this thread's run of each level starts: the level's place, finest first, then the
     * runs of the threads before (every thread works the same sums out) */
    int64_t at[CRATER_MAX_LEVELS + 2], from = 0;
    for (int L = CRATER_MAX_LEVELS + 1; L >= 1; L--) {
      at[L] = from;
      for (int u = 0; u < nt; u++) from += count_t[u][L], at[L] += u < t ? count_t[u][L] : 0;
    }
    for (int64_t k = k0; k < k1; k++) {
      int lc = lv->pair_level[k] & 0x7f;
      if (lc > 0) lv->pairs[at[lc]++] = k;
    }
  }
  int64_t count[CRATER_MAX_LEVELS + 2] = {0}, at[CRATER_MAX_LEVELS + 2];
  for (int u = 0; u < runs; u++)
    for (int L = 0; L <= CRATER_MAX_LEVELS + 1; L++) count[L] += count_t[u][L];
  lv->pairs_from[top + 1] = 0;
  for (int L = top; L >= 0; L--) lv->pairs_from[L] = lv->pairs_from[L + 1] + count[L];
  /* each fine pair's place among the relaxing pairs (both lists are in pair order within a
   * level): a sub-step would otherwise search for it */
  for (int L = top; L >= 1; L--) {
    int64_t r = 0;
    for (int64_t j = lv->pairs_from[L + 1]; j < lv->pairs_from[L]; j++) {
      int64_t k = lv->pairs[j];
      while (r < rx->count && rx->pairs[r] < k) r++;
      lv->pair_relax[j] = r < rx->count && rx->pairs[r] == k ? r : -1;
    }
  }
  memset(count, 0, sizeof count);
  for (int64_t i = lo; i < hi; i++) count[p->level[i]]++;
  lv->grains_from[top + 1] = 0;
  for (int L = top; L >= 0; L--) lv->grains_from[L] = lv->grains_from[L + 1] + count[L];
  for (int L = top; L >= 1; L--) at[L] = lv->grains_from[L + 1];
  for (int64_t i = lo; i < hi; i++)
    if (p->level[i] > 0) lv->grains[at[p->level[i]]++] = i;
  int64_t fine = lv->pairs_from[1];
  if (fine > lv->fine_pair_capacity) {
    lv->fine_pair_capacity = fine + fine / 4 + 16;
    lv->pair_terms = crater_realloc(lv->pair_terms, (size_t)lv->fine_pair_capacity * 13 * sizeof(double));
  }
  /* the slow paths run while some grain steps finer than dt or is kickable (kicks of the step
   * before to honour, or a finer pair) */
  int any = 0;
  for (int64_t i = lo; i < hi && !any; i++) any = p->kickable[i];
  if (d->ops) any = d->ops->max(d, (double)any) > 0.0;
  lv->active = top > 0 || any;
  lv->pairs_version = state->pairs.version;
}

void crater_levels_make(crater_state *state, const crater_model *model) {
  crater_levels *lv = &state->levels;
  crater_particles *p = &state->particles;
  const crater_domain *d = &state->domain;
  const int64_t n = p->count, lo = crater_own_lo(state), hi = crater_own_hi(state);
  levels_reserve(lv, n, state->pairs.count);
  /* each grain's m / k_max and the bounds of dt: the generation-0 grains' step, and the finest
   * grain's times 2^levels (before the roots, as crater_stable_dt takes them), over every
   * rank's grains */
  const crater_stiffness_bounds bounds = crater_mass_per_stiffness_bounds(state, model, lo, hi);
  double originals = bounds.originals, finest = bounds.finest, coarsest = bounds.coarsest;
  int64_t grains = hi - lo;
  if (d->ops) {
    originals = d->ops->min(d, originals), finest = d->ops->min(d, finest), coarsest = d->ops->max(d, coarsest);
    grains = d->ops->sum(d, grains);
  }
  if (grains > 0) {
    double ceiling = model->safety * sqrt(isfinite(originals) ? originals : coarsest);
    double fine = ldexp(model->safety * sqrt(finest), model->levels);
    state->dt = ceiling < fine ? ceiling : fine;
  }
  double dt[CRATER_MAX_LEVELS + 1];
  for (int L = 0; L <= CRATER_MAX_LEVELS; L++) dt[L] = ldexp(state->dt, -L);
  /* each grain the coarsest level whose step is within its own; kickable at first when kicks
   * of the step before are still to be honoured (the clock's epoch of the last interval of
   * level 0, the whole step) */
  const int64_t before = state->step > 0 ? (state->step - 1) * CRATER_CLOCK_STEP + 1 : -1;
  int64_t carried = 0; /* (this rank's) */
#pragma omp parallel for schedule(static) num_threads(crater_threads_for(n)) reduction(+ : carried)
  for (int64_t i = 0; i < n; i++) { /* (a split bed's ghosts get theirs from their ranks) */
    double own = model->safety * sqrt(crater_mass_per_stiffness(p, model, p->x, i));
    int L = 0;
    while (L < model->levels && dt[L] > own) L++;
    p->level[i] = (uint8_t)L;
    int carry = p->kick_epoch[CRATER_MAX_LEVELS * i] == before;
    p->kickable[i] = (uint8_t)carry;
    carried += carry && !crater_is_ghost(state, i);
  }
  lv->carried = carried;
  lv->list_updates = state->profile.rebuilds + state->profile.local_updates;
  make_lists(state);
}

void crater_levels_relist(crater_state *state) { make_lists(state); }

void crater_levels_refresh(crater_state *state, const crater_model *model) {
  crater_levels *lv = &state->levels;
  const crater_domain *d = &state->domain;
  if (state->profile.rebuilds + state->profile.local_updates != lv->list_updates) {
    crater_levels_make(state, model);
    return;
  }
  int changed = lv->pairs_version != state->pairs.version;
  if (d->ops) changed = d->ops->max(d, (double)changed) > 0.0; /* every rank makes its lists then */
  if (changed) make_lists(state);
}

void crater_levels_loaded(crater_state *state) {
  state->levels.list_updates = state->profile.rebuilds + state->profile.local_updates;
  state->levels.pairs_version = -1;
}

void crater_levels_apply_kicks(crater_state *state) {
  crater_levels *lv = &state->levels;
  crater_particles *p = &state->particles;
  const double h = lv->dt[lv->top];
  const int64_t clock = crater_levels_clock(state);
  double drift2 = state->max_drift2;
  for (int64_t m = 0; m < lv->kicked_count; m++) {
    int64_t i = lv->kicked[m];
    double *q = &lv->kick[6 * i], *x = &p->x[3 * i], *v = &p->v[3 * i], *w = &p->w[3 * i];
    double *impulse = &p->impulse[6 * i], dv[6];
    double ahead = (double)crater_levels_ahead(state, i) * h;
    for (int c = 0; c < 3; c++) {
      dv[c] = q[c] * p->inv_mass[i], dv[3 + c] = q[3 + c] * p->inv_inertia[i];
      x[c] += ahead * dv[c]; /* the end of its flight moves with the new velocity */
      v[c] += dv[c];
      w[c] += dv[3 + c];
      impulse[c] += q[c], impulse[3 + c] += q[3 + c];
    }
    /* for the contacts of every level coarser than a sub-step: the kick's share of the
     * displacement over their interval, which their increments must not miss */
    for (int L = 0; L < lv->top; L++) {
      int64_t length = CRATER_CLOCK_STEP >> L, start = clock - (clock & (length - 1));
      int64_t *epoch = &p->kick_epoch[CRATER_MAX_LEVELS * i + L];
      double *moment = &p->kick_moment[6 * (CRATER_MAX_LEVELS * i + L)];
      if (*epoch != start + 1) *epoch = start + 1, memset(moment, 0, 6 * sizeof(double));
      double into = (double)(clock - start) / (double)length;
      for (int k = 0; k < 6; k++) moment[k] += dv[k] * into;
    }
    memset(q, 0, 6 * sizeof(double));
    lv->kick_on[i] = 0;
    double d2 = crater_drift2(p, i);
    if (d2 > drift2) drift2 = d2;
  }
  lv->kicked_count = 0;
  state->max_drift2 = drift2;
}

void crater_levels_list_sums(const crater_state *state, const double *rows, int64_t count, double sums[3]) {
  const crater_domain *d = &state->domain;
  int64_t total = 0;
  const double *every = d->ops->gather(d, rows, count, 4 * sizeof(double), &total);
  sums[0] = sums[1] = sums[2] = 0.0;
  for (int L = state->levels.top; L >= 0; L--)
    for (int64_t m = 0; m < total; m++) {
      const double *row = &every[4 * m];
      if (row[0] != (double)L) continue;
      sums[0] += row[1], sums[1] += row[2], sums[2] += row[3];
    }
}

double *crater_levels_sum_rows(crater_levels *lv, int64_t count) {
  if (count > lv->sum_row_capacity) {
    lv->sum_row_capacity = count + count / 4 + 16;
    lv->sum_rows = crater_realloc(lv->sum_rows, (size_t)lv->sum_row_capacity * 4 * sizeof(double));
  }
  return lv->sum_rows;
}

static void fly(crater_state *state, double sign) {
  crater_particles *p = &state->particles;
  const double h = state->levels.dt[state->levels.top];
  for (int64_t i = 0; i < p->count; i++) {
    int ahead = crater_levels_ahead(state, i);
    if (ahead == 0) continue;
    double lag = sign * (double)ahead * h, *x = &p->x[3 * i];
    const double *v = &p->v[3 * i];
    x[0] += lag * v[0], x[1] += lag * v[1], x[2] += lag * v[2];
  }
}

void crater_levels_bring_to_now(crater_state *state) { fly(state, -1.0); }

void crater_levels_fly_on(crater_state *state) {
  fly(state, 1.0);
  const crater_particles *p = &state->particles;
  const crater_domain *d = &state->domain;
  double drift2 = 0.0;
  for (int64_t i = crater_own_lo(state); i < crater_own_hi(state); i++) {
    double d2 = crater_drift2(p, i);
    if (d2 > drift2) drift2 = d2;
  }
  state->max_drift2 = d->ops ? d->ops->max(d, drift2) : drift2;
}
