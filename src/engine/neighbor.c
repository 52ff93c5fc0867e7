/* Neighbour search: a half pair list with a skin (a Verlet list) from the cell grid (grid.c),
 * rebuilt only when some particle has moved more than half the skin.
 *
 * Contact history (tangential force, maximum overlap, a sibling pair's reference overlap)
 * lives beside the pair list. At a rebuild the pairs that have history are captured by id
 * (history.c), and every new pair finds its history there: history follows the pair of
 * particles, whatever their dense indices have become. Pairs keep the lower id first, so a
 * history's orientation never flips. Breakage captures the history before it replaces grains,
 * while the pair list's dense indices still name the right particles.
 *
 * Every so often the particles themselves are reordered by cell, so that neighbours sit
 * near each other in memory. The order of the pair list depends only on the dense order
 * and the positions, never on the number of threads. */
#include "engine/neighbor.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <omp.h>

#include "engine/grid.h"
#include "engine/history.h"
#include "engine/relax.h"
#include "engine/threads.h"
#include "engine/timestep.h"

/* reorder the particles by cell at the first build, whenever the particle set changed
 * (fragments are appended at the end, far in memory from their neighbours), and then every
 * this many rebuilds */
#define REORDER_EVERY 16

__attribute__((noinline)) static void buffer_grow(crater_pair_buffer *buf) {
  buf->capacity = buf->capacity ? 2 * buf->capacity : 4096;
  buf->a = crater_realloc(buf->a, (size_t)buf->capacity * sizeof(int32_t));
  buf->b = crater_realloc(buf->b, (size_t)buf->capacity * sizeof(int32_t));
}

static inline void buffer_push(crater_pair_buffer *buf, int32_t a, int32_t b) {
  if (__builtin_expect(buf->count == buf->capacity, 0)) buffer_grow(buf);
  buf->a[buf->count] = a;
  buf->b[buf->count++] = b;
}

/* The pair of i and j, lower id first. */
static inline void push_pair(crater_pair_buffer *buf, const crater_particles *p, int64_t i, int64_t j) {
  if (p->id[i] < p->id[j]) buffer_push(buf, (int32_t)i, (int32_t)j);
  else buffer_push(buf, (int32_t)j, (int32_t)i);
}

/* The build's candidate buffers, one per thread, emptied (kept from build to build). */
static crater_pair_buffer *found_buffers(crater_neighbor_scratch *ns, int threads) {
  if (threads > ns->found_threads) {
    ns->found = crater_realloc(ns->found, (size_t)threads * sizeof *ns->found);
    memset(ns->found + ns->found_threads, 0, (size_t)(threads - ns->found_threads) * sizeof *ns->found);
    ns->found_threads = threads;
  }
  for (int t = 0; t < threads; t++) ns->found[t].count = 0;
  return ns->found;
}

/* After any change of the pair list: what is made from it is out of date, and its relaxing
 * pairs are found again. */
static void pairs_changed(crater_state *state, const crater_model *model) {
  state->pairs.version++;
  crater_relax_scan(state, model);
}

/* Reordered by cell at this build: at the first, when the particle set changed (fragments are
 * appended far in memory from their neighbours), and every REORDER_EVERY builds. */
static int reorder_due(const crater_state *state, int need_rebuild, int64_t n) {
  return (need_rebuild || state->profile.rebuilds % REORDER_EVERY == 0) && n > 1;
}

/* Any rank's flag, for a split bed (a rank's own value otherwise). */
static int any_rank(const crater_state *state, int flag) {
  const crater_domain *d = &state->domain;
  return d->ops ? d->ops->max(d, flag ? 1.0 : 0.0) > 0.0 : flag;
}

/* crater_stable_dt over every grain of the bed, split or not. */
static double bed_stable_dt(const crater_state *state, const crater_model *model) {
  const crater_domain *d = &state->domain;
  double dt = crater_stable_dt(state, model);
  return d->ops ? d->ops->min(d, state->particles.count > 0 ? dt : INFINITY) : dt;
}

void crater_neighbor_build(crater_state *state, const crater_model *model) {
  const crater_domain *d = &state->domain;
  if (d->ops) { /* a split bed: the grains where the one-process build puts them, and the ghosts */
    int need = any_rank(state, state->need_rebuild);
    state->need_rebuild = need;
    d->ops->rearrange(state, model, reorder_due(state, need, d->ops->sum(d, d->own_hi - d->own_lo)));
  } else {
    crater_history_capture(state);
  }
  crater_neighbor_build_captured(state, model);
}

void crater_neighbor_build_captured(crater_state *state, const crater_model *model) {
  crater_particles *p = &state->particles;
  crater_pairs *pr = &state->pairs;
  crater_grid *g = &state->grid;
  const crater_history *history = &state->history;
  int64_t n = p->count;
  double skin = model->skin;

  /* 1. the history of the pairs that have one, by id (captured by the caller) */
  int64_t active = crater_history_count(history);

  /* 2. bin, and now and then reorder the particles by cell for locality (a split bed was
   * reordered by the rearrangement) */
  const crater_domain *d = &state->domain;
  double rmax = 0.0;
  for (int64_t i = 0; i < n; i++)
    if (p->radius[i] > rmax) rmax = p->radius[i];
  if (d->ops) rmax = d->ops->max(d, rmax);
  state->max_radius = rmax;
  double cell_size = 2.0 * rmax + skin;
  if (cell_size <= 0.0) cell_size = 1.0;
  crater_grid_shape shape = crater_grid_shape_of_bed(state, p->x, cell_size);
  crater_grid_bin_shaped(state, p->x, &shape);
  if (!d->ops && reorder_due(state, state->need_rebuild, n)) {
    crater_particles_permute(state, g->cell_particles);
    crater_grid_bin(state, p->x, cell_size);
  }

  /* 3. candidate pairs: each thread takes a contiguous range of particles and the ranges
   * are joined in order, so the list is the same for any number of threads */
  int threads = crater_threads_for(n);
  crater_pair_buffer *buffers = found_buffers(&state->neighbor, threads);
#pragma omp parallel num_threads(threads)
  {
    int t = omp_get_thread_num(), nt = omp_get_num_threads();
    int64_t lo = n * t / nt, hi = n * (t + 1) / nt;
    crater_pair_buffer *buf = &buffers[t];
    for (int64_t i = lo; i < hi; i++) {
      const double *xi = &p->x[3 * i];
      double ri = p->radius[i];
      int ghost = crater_is_ghost(state, i);
      int64_t box_lo[3], box_hi[3];
      crater_grid_neighbours(g, g->cell_of[i], box_lo, box_hi);
      CRATER_GRID_BOX_SLOTS(g, box_lo, box_hi, s) {
        int64_t j = g->cell_particles[s];
        if (j <= i || (ghost && crater_is_ghost(state, j))) continue; /* no pair of two ghosts */
        double dx = p->x[3 * j] - xi[0], dy = p->x[3 * j + 1] - xi[1], dz = p->x[3 * j + 2] - xi[2];
        double cut = ri + p->radius[j] + skin;
        if (dx * dx + dy * dy + dz * dz < cut * cut) push_pair(buf, p, i, j);
      }
    }
  }
  int64_t total = 0;
  for (int t = 0; t < threads; t++) total += buffers[t].count;
  crater_pairs_reserve(pr, total);
  pr->count = 0;
  for (int t = 0; t < threads; t++) {
    memcpy(pr->a + pr->count, buffers[t].a, (size_t)buffers[t].count * sizeof(int32_t));
    memcpy(pr->b + pr->count, buffers[t].b, (size_t)buffers[t].count * sizeof(int32_t));
    pr->count += buffers[t].count;
  }

  /* 4. history back by id; a new pair of a fragment born now may take over its parent's
   * reference overlap */
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int64_t k = 0; k < pr->count; k++) {
    int64_t e = active ? crater_history_find(history, p->id[pr->a[k]], p->id[pr->b[k]]) : -1;
    if (e >= 0) {
      crater_pairs_take_history(pr, k, &history->entry, e);
    } else {
      crater_pairs_clear_history(pr, k);
      crater_relax_inherit(state, k);
    }
  }

  pairs_changed(state, model);
  memcpy(p->x_build, p->x, (size_t)n * 3 * sizeof(double));
  if (model->dt_at_rebuild) state->dt = bed_stable_dt(state, model);
  state->need_rebuild = 0;
  state->profile.rebuilds++;
}

/* After loading a state file: the cell grid as the last build binned it (from the positions
 * of that build), which the hammer's contact search reads; the force stage makes its plan
 * from the saved pair list. Both are functions of saved data, so a loaded state steps on
 * exactly as the saved one would have. */
void crater_neighbor_restore(crater_state *state, const crater_model *model) {
  crater_relax_scan(state, model);
  if (state->particles.count > 0) crater_grid_bin(state, state->particles.x_build, 2.0 * state->max_radius + model->skin);
  state->pairs.version++;
}

/* ---- local updates ----
 * Long after an impact, a rebuild is mostly called for by a handful of grains: fragments
 * thrown up by the blow fly for the best part of a second, and each crosses half the skin in
 * a few dozen steps. Rebuilding the whole list for them cost a tenth of a blow. Instead, when
 * few grains have moved more than LOCAL_DRIFT skins, only their pairs are found again, and
 * only they get a new reference position x_build.
 *
 * Why no contact is missed. Every grain stays within half the skin of its own x_build (the
 * trigger). A pair left out by a full build was at least r_a + r_b + skin apart, and its two
 * grains can close that by at most two half skins. A pair with a grain s of the moved set S
 * left out by a local update was at least r_s + r_j + skin + LOCAL_DRIFT skin apart, and j
 * was within LOCAL_DRIFT skin of its own reference (j is not in S): s can close the gap by
 * half a skin from its new reference, j by half a skin from its reference plus what it had
 * already moved from it. Pairs of two grains of S need only a full build's distance. The cell
 * grid stays binned at the reference positions (the hammer's search and the next local update
 * rely on it), so a moved grain that changed cells is binned again.
 *
 * The pair list stays sorted by lower dense index (the force stage's plan needs it): in each
 * group the pairs that stay come first, in their order, then the group's new pairs by upper
 * index. History follows a pair that stays in the list. All of it is serial and depends only
 * on the state, so the list is the same for any number of threads. */
#define LOCAL_DRIFT 0.25 /* skins: grains that moved more are found again */
#define LOCAL_MAX_FRACTION 256 /* at most one grain in this many (and at least LOCAL_MIN) */
#define LOCAL_MIN 64

typedef struct crater_local_pair {
  int32_t lo, hi; /* dense indices, lo < hi */
  int32_t a, b;   /* the same, lower id first */
  int64_t before; /* its history: an index into the scratch's `before` pairs, or -1 for none */
} local_pair;

static int local_pair_cmp(const void *pa, const void *pb) {
  const local_pair *x = pa, *y = pb;
  if (x->lo != y->lo) return x->lo < y->lo ? -1 : 1;
  return (x->hi > y->hi) - (x->hi < y->hi);
}

static local_pair make_local_pair(const crater_particles *p, int64_t i, int64_t j) {
  local_pair q;
  q.lo = (int32_t)(i < j ? i : j), q.hi = (int32_t)(i < j ? j : i);
  int i_first = p->id[i] < p->id[j];
  q.a = (int32_t)(i_first ? i : j), q.b = (int32_t)(i_first ? j : i);
  q.before = -1;
  return q;
}

/* Appends q to the list *out of *count, *cap (kept from update to update). */
static void local_push(local_pair **out, int64_t *count, int64_t *cap, local_pair q) {
  if (*count == *cap) *out = crater_realloc(*out, (size_t)(*cap = *cap ? 2 * *cap : 256) * sizeof **out);
  (*out)[(*count)++] = q;
}

/* The pairs of the moved grains (flag[i] set, listed in moved[]) as a full build at this moment
 * would need them, sorted, into the scratch's `fresh` list; returns how many. */
static int64_t local_search(crater_state *state, const crater_model *model, const unsigned char *flag,
                            const int64_t *moved, int64_t nmoved) {
  const crater_particles *p = &state->particles;
  const crater_grid *g = &state->grid;
  crater_neighbor_scratch *ns = &state->neighbor;
  const double skin = model->skin, extra = LOCAL_DRIFT * skin;
  int64_t count = 0;
  for (int64_t m = 0; m < nmoved; m++) {
    int64_t s = moved[m];
    const double *xs = &p->x[3 * s];
    double rs = p->radius[s];
    int ghost = crater_is_ghost(state, s); /* a split bed builds no pair of two ghosts */
    /* binned positions lie within `extra` of the current ones */
    double reach = rs + state->max_radius + skin + 2.0 * extra;
    int64_t lo[3], hi[3];
    if (crater_grid_box(g, xs, reach, lo, hi)) {
      CRATER_GRID_BOX_SLOTS(g, lo, hi, slot) {
        int64_t j = g->cell_particles[slot];
        if (flag[j] || (ghost && crater_is_ghost(state, j))) continue; /* moved grains among themselves: below */
        const double *xj = &p->x[3 * j];
        double dx = xj[0] - xs[0], dy = xj[1] - xs[1], dz = xj[2] - xs[2];
        double cut = rs + p->radius[j] + skin + extra;
        if (dx * dx + dy * dy + dz * dz >= cut * cut) continue;
        local_push(&ns->fresh, &count, &ns->fresh_capacity, make_local_pair(p, s, j));
      }
    }
    for (int64_t m2 = m + 1; m2 < nmoved; m2++) {
      int64_t j = moved[m2];
      if (ghost && crater_is_ghost(state, j)) continue;
      const double *xj = &p->x[3 * j];
      double dx = xj[0] - xs[0], dy = xj[1] - xs[1], dz = xj[2] - xs[2];
      double cut = rs + p->radius[j] + skin;
      if (dx * dx + dy * dy + dz * dz >= cut * cut) continue;
      local_push(&ns->fresh, &count, &ns->fresh_capacity, make_local_pair(p, s, j));
    }
  }
  if (count > 1) qsort(ns->fresh, (size_t)count, sizeof *ns->fresh, local_pair_cmp);
  return count;
}

/* Pair `to` becomes the fresh pair q: its history, or none. */
static void pair_put(crater_pairs *pr, int64_t to, const local_pair *q, const crater_pairs *before) {
  if (q->before >= 0) crater_pairs_copy(pr, to, before, q->before);
  else crater_pairs_clear_history(pr, to);
  pr->a[to] = q->a, pr->b[to] = q->b;
}

/* Replaces the moved grains' pairs by `fresh` (sorted, history filled in), in place, keeping
 * the list sorted by lower index: the pairs that stay close up, then from the back each
 * fresh pair goes in after the pairs that stay of its group. */
static void local_merge(crater_pairs *pr, const unsigned char *flag, const local_pair *fresh, int64_t nfresh,
                        const crater_pairs *before) {
  /* the pairs that stay close up, run by run (moved a pair at a time, through every field,
   * this was a third of a local update's time) */
  int64_t kept = 0;
  for (int64_t k = 0; k < pr->count;) {
    if (flag[pr->a[k]] || flag[pr->b[k]]) {
      k++;
      continue;
    }
    int64_t start = k;
    while (k < pr->count && !flag[pr->a[k]] && !flag[pr->b[k]]) k++;
    crater_pairs_move(pr, kept, start, k - start);
    kept += k - start;
  }
  crater_pairs_reserve(pr, kept + nfresh);
  int64_t out = kept + nfresh, k = kept, f = nfresh;
  while (f > 0) { /* once the fresh pairs are in, the rest is in place */
    int64_t run = 0; /* the pairs above the next fresh one, which move up past it */
    while (k - run > 0 && fresh[f - 1].lo < crater_pair_lo(pr, k - run - 1)) run++;
    out -= run, k -= run;
    crater_pairs_move(pr, out, k, run);
    pair_put(pr, --out, &fresh[--f], before);
  }
  pr->count = kept + nfresh;
}

/* The scratch's moved list and flags, room for `most` + 1 moved grains and n flags (all clear). */
static void local_scratch(crater_neighbor_scratch *ns, int64_t most, int64_t n) {
  if (most + 1 > ns->moved_capacity) {
    ns->moved_capacity = 2 * (most + 1);
    ns->moved = crater_realloc(ns->moved, (size_t)ns->moved_capacity * sizeof(int64_t));
  }
  if (n > ns->flag_capacity) { /* flags are cleared after every use: a new buffer starts clear */
    ns->flag_capacity = 2 * n;
    free(ns->flag);
    ns->flag = crater_calloc((size_t)ns->flag_capacity, 1);
  }
}

/* 1 when done; 0 when too many grains moved for it to pay (then the caller rebuilds). */
static int local_update(crater_state *state, const crater_model *model) {
  crater_particles *p = &state->particles;
  crater_pairs *pr = &state->pairs;
  crater_grid *g = &state->grid;
  crater_neighbor_scratch *ns = &state->neighbor;
  const crater_domain *d = &state->domain;
  const double limit = LOCAL_DRIFT * model->skin;
  int64_t n = p->count, *moved, nmoved = 0;
  if (d->ops) {
    /* a split bed: the decision over every rank's grains, then the ghosts the moved grains
     * need where they are now (the arrays may grow), and each rank patches its own list */
    int64_t total = d->ops->sum(d, d->own_hi - d->own_lo), mine = 0;
    int64_t most = total / LOCAL_MAX_FRACTION > LOCAL_MIN ? total / LOCAL_MAX_FRACTION : LOCAL_MIN;
    if (total < 2 * most) return 0;
    for (int64_t i = d->own_lo; i < d->own_hi; i++) mine += crater_drift2(p, i) > limit * limit;
    if (d->ops->sum(d, mine) > most) return 0;
    d->ops->widen(state, model, limit);
    n = p->count;
    local_scratch(ns, most, n);
    moved = ns->moved;
    for (int64_t i = 0; i < n; i++)
      if (crater_drift2(p, i) > limit * limit) moved[nmoved++] = i;
  } else {
    int64_t most = n / LOCAL_MAX_FRACTION > LOCAL_MIN ? n / LOCAL_MAX_FRACTION : LOCAL_MIN;
    if (g->ncells == 0 || n < 2 * most) return 0;
    local_scratch(ns, most, n);
    moved = ns->moved;
    for (int64_t i = 0; i < n && nmoved <= most; i++)
      if (crater_drift2(p, i) > limit * limit) moved[nmoved++] = i;
    if (nmoved > most) return 0;
  }
  unsigned char *flag = ns->flag;
  for (int64_t m = 0; m < nmoved; m++) flag[moved[m]] = 1;

  /* the pairs the moved grains have now (their fields kept aside in `before`), and the ones
   * they should have */
  int64_t nold = 0;
  for (int64_t k = 0; k < pr->count; k++) {
    if (!flag[pr->a[k]] && !flag[pr->b[k]]) continue;
    local_pair q = make_local_pair(p, pr->a[k], pr->b[k]);
    q.before = nold;
    crater_pairs_reserve(&ns->before, nold + 1);
    crater_pairs_copy(&ns->before, nold, pr, k);
    local_push(&ns->old, &nold, &ns->old_capacity, q);
  }
  local_pair *old = ns->old;
  if (nold > 1) qsort(old, (size_t)nold, sizeof *old, local_pair_cmp);
  int64_t nfresh = local_search(state, model, flag, moved, nmoved);
  local_pair *fresh = ns->fresh;
  /* history for the pairs that stay */
  int same = nfresh == nold;
  for (int64_t f = 0, o = 0; f < nfresh; f++) {
    while (o < nold && local_pair_cmp(&old[o], &fresh[f]) < 0) o++;
    if (o < nold && local_pair_cmp(&old[o], &fresh[f]) == 0) fresh[f].before = old[o].before;
    else same = 0;
  }
  /* a merge moves every moved grain's pairs that stay behind their group's other pairs: a
   * split bed merges on every rank when it changes the list of any (the one-process list) */
  if (any_rank(state, !same)) {
    local_merge(pr, flag, fresh, nfresh, &ns->before);
    pairs_changed(state, model);
  }

  /* new references; bin again unless the grid would come out the same (a state file holds
   * the references, and a loaded state bins them: it must find this very grid) */
  for (int64_t m = 0; m < nmoved; m++) memcpy(&p->x_build[3 * moved[m]], &p->x[3 * moved[m]], 3 * sizeof(double));
  crater_grid_shape sh = crater_grid_shape_of_bed(state, p->x_build, 2.0 * state->max_radius + model->skin);
  int rebin = !crater_grid_same_shape(g, &sh);
  const double inv = 1.0 / g->cell_size;
  for (int64_t m = 0; m < nmoved && !rebin; m++)
    rebin = crater_grid_cell_of(g, inv, &p->x_build[3 * moved[m]]) != g->cell_of[moved[m]];
  if (any_rank(state, rebin)) crater_grid_bin_shaped(state, p->x_build, &sh);
  for (int64_t m = 0; m < nmoved; m++) flag[moved[m]] = 0;
  if (model->dt_at_rebuild) state->dt = bed_stable_dt(state, model);
  state->profile.local_updates++;
  return 1;
}

void crater_neighbor_update(crater_state *state, const crater_model *model) {
  double half = 0.5 * model->skin;
  if (any_rank(state, state->need_rebuild)) crater_neighbor_build(state, model);
  else if (state->max_drift2 > half * half && !local_update(state, model)) crater_neighbor_build(state, model);
}

int64_t crater_pairs_brute_force(const crater_state *state, double skin, int32_t **a_out, int32_t **b_out) {
  const crater_particles *p = &state->particles;
  crater_pair_buffer buf = {0};
  for (int64_t i = 0; i < p->count; i++)
    for (int64_t j = i + 1; j < p->count; j++) {
      double dx = p->x[3 * j] - p->x[3 * i], dy = p->x[3 * j + 1] - p->x[3 * i + 1], dz = p->x[3 * j + 2] - p->x[3 * i + 2];
      double cut = p->radius[i] + p->radius[j] + skin;
      if (dx * dx + dy * dy + dz * dz < cut * cut) push_pair(&buf, p, i, j);
    }
  *a_out = buf.a;
  *b_out = buf.b;
  return buf.count;
}
