/* Neighbour search: a cell grid sorted by counting sort, and a half pair list with a skin
 * (a Verlet list), rebuilt only when some particle has moved more than half the skin.
 *
 * Contact history (tangential force, maximum overlap, a sibling pair's reference overlap)
 * lives beside the pair list. At a rebuild the pairs that have history are kept, grouped by
 * their lower dense index, with the map from ids to those indices; every new pair maps its
 * ids to the old indices and finds its history there: history follows the pair of particles,
 * whatever their dense indices have become. Pairs keep the lower id first, so a history's
 * orientation never flips. Breakage captures the history before it replaces grains, while
 * the pair list's dense indices still name the right particles.
 *
 * Every so often the particles themselves are reordered by cell, so that neighbours sit
 * near each other in memory. The order of the pair list depends only on the dense order
 * and the positions, never on the number of threads. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <omp.h>

#include "engine/engine.h"
#include "engine/internal.h"

/* reorder the particles by cell at the first build, whenever the particle set changed
 * (fragments are appended at the end, far in memory from their neighbours), and then every
 * this many rebuilds */
#define REORDER_EVERY 16

/* ---- contact history of the last build, by the dense indices it had ----
 * The pairs that have a history, grouped by their lower index then (a CSR over the old
 * indices, in pair order within a group), and the id -> old index map of that moment. A pair
 * of the new list finds its history by mapping its two ids to old indices and scanning the
 * few old pairs of the lower one: no hashing, and the scans walk memory in about the order
 * of the new list, which is the old one's unless particles were reordered. */
typedef struct history_entry {
  int64_t other; /* the old index of the upper particle */
  double shear[3], roll[3], dmax, offset;
} history_entry;

struct crater_history {
  int64_t particles;    /* old particle count */
  int64_t *start;       /* (particles + 1) */
  history_entry *entry; /* (start[particles]) */
  int64_t ids;          /* next_id then */
  int64_t *old_index;   /* (ids): old index of each id, or -1 */
};
typedef struct crater_history history_table;

static void history_free(history_table *t) {
  free(t->start), free(t->entry), free(t->old_index);
  free(t);
}

/* the history of the pair of particles with ids a and b (in either order), or NULL */
static const history_entry *history_get(const history_table *t, int64_t a, int64_t b) {
  if (a >= t->ids || b >= t->ids) return NULL;
  int64_t oa = t->old_index[a], ob = t->old_index[b];
  if (oa < 0 || ob < 0) return NULL;
  int64_t lo = oa < ob ? oa : ob, hi = oa < ob ? ob : oa;
  for (int64_t k = t->start[lo]; k < t->start[lo + 1]; k++)
    if (t->entry[k].other == hi) return &t->entry[k];
  return NULL;
}

/* ---- grid ---- */
/* The grid's shape for positions xs (n x 3): origin at their lowest corner, cells of at least
 * cell_size (larger when a particle flung far away would make the grid huge). */
typedef struct grid_shape {
  double origin[3], cell_size;
  int64_t dims[3];
} grid_shape;

static grid_shape shape_of(const double *xs, int64_t n, double cell_size) {
  grid_shape sh;
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (int64_t i = 0; i < n; i++)
    for (int c = 0; c < 3; c++) {
      double xc = xs[3 * i + c];
      if (xc < lo[c]) lo[c] = xc;
      if (xc > hi[c]) hi[c] = xc;
    }
  if (n == 0) lo[0] = lo[1] = lo[2] = hi[0] = hi[1] = hi[2] = 0.0;
  for (;;) {
    int64_t cells = 1;
    for (int c = 0; c < 3; c++) {
      sh.dims[c] = (int64_t)floor((hi[c] - lo[c]) / cell_size) + 1;
      cells *= sh.dims[c];
    }
    if (cells <= 8 * n + 64) break;
    cell_size *= 1.5;
  }
  memcpy(sh.origin, lo, sizeof lo);
  sh.cell_size = cell_size;
  return sh;
}

static int same_shape(const crater_grid *g, const grid_shape *sh) {
  return memcmp(g->origin, sh->origin, sizeof sh->origin) == 0 && g->cell_size == sh->cell_size &&
         memcmp(g->dims, sh->dims, sizeof sh->dims) == 0;
}

/* The cell of position x (positions on the upper faces go to the last cells); inv is
 * 1 / g->cell_size, computed once by the caller: this runs for every particle at a build. */
static inline int64_t cell_of_point(const crater_grid *g, double inv, const double *x) {
  int64_t c[3];
  for (int k = 0; k < 3; k++) {
    c[k] = (int64_t)((x[k] - g->origin[k]) * inv);
    if (c[k] >= g->dims[k]) c[k] = g->dims[k] - 1;
  }
  return (c[2] * g->dims[1] + c[1]) * g->dims[0] + c[0];
}

int crater_grid_box(const crater_grid *g, const double x[3], double reach, int64_t lo[3], int64_t hi[3]) {
  if (g->ncells == 0) return 0;
  for (int c = 0; c < 3; c++) {
    lo[c] = (int64_t)floor((x[c] - reach - g->origin[c]) / g->cell_size);
    hi[c] = (int64_t)floor((x[c] + reach - g->origin[c]) / g->cell_size);
    if (hi[c] < 0 || lo[c] >= g->dims[c]) return 0;
    if (lo[c] < 0) lo[c] = 0;
    if (hi[c] >= g->dims[c]) hi[c] = g->dims[c] - 1;
  }
  return 1;
}

/* Bins positions xs (particles x 3) into a grid of the given shape. */
static void grid_bin_shaped(crater_state *state, const double *xs, const grid_shape *sh) {
  crater_particles *p = &state->particles;
  crater_grid *g = &state->grid;
  int64_t n = p->count;
  memcpy(g->origin, sh->origin, sizeof sh->origin);
  memcpy(g->dims, sh->dims, sizeof sh->dims);
  g->cell_size = sh->cell_size;
  g->ncells = g->dims[0] * g->dims[1] * g->dims[2];
  if (g->ncells + 1 > g->ncells_capacity) {
    g->ncells_capacity = 2 * (g->ncells + 1);
    g->cell_start = crater_realloc(g->cell_start, (size_t)g->ncells_capacity * sizeof(int64_t));
  }
  if (n > g->particles_capacity) {
    g->particles_capacity = 2 * n;
    g->cell_particles = crater_realloc(g->cell_particles, (size_t)g->particles_capacity * sizeof(int64_t));
    g->cell_of = crater_realloc(g->cell_of, (size_t)g->particles_capacity * sizeof(int64_t));
  }
  memset(g->cell_start, 0, (size_t)(g->ncells + 1) * sizeof(int64_t));
  const double inv = 1.0 / g->cell_size;
  for (int64_t i = 0; i < n; i++) {
    int64_t cell = cell_of_point(g, inv, &xs[3 * i]);
    g->cell_of[i] = cell;
    g->cell_start[cell + 1]++;
  }
  for (int64_t c = 0; c < g->ncells; c++) g->cell_start[c + 1] += g->cell_start[c];
  /* counting sort, stable in dense index */
  int64_t *fill = crater_alloc((size_t)g->ncells * sizeof(int64_t));
  memcpy(fill, g->cell_start, (size_t)g->ncells * sizeof(int64_t));
  for (int64_t i = 0; i < n; i++) g->cell_particles[fill[g->cell_of[i]]++] = i;
  free(fill);
}

static void grid_bin(crater_state *state, const double *xs, double cell_size) {
  grid_shape sh = shape_of(xs, state->particles.count, cell_size);
  grid_bin_shaped(state, xs, &sh);
}

static void pairs_reserve(crater_pairs *pr, int64_t count) {
  if (count > pr->capacity) {
    int64_t cap = pr->capacity ? pr->capacity : 1024;
    while (cap < count) cap *= 2;
    pr->a = crater_realloc(pr->a, (size_t)cap * sizeof(int32_t));
    pr->b = crater_realloc(pr->b, (size_t)cap * sizeof(int32_t));
    pr->shear = crater_realloc(pr->shear, (size_t)cap * 3 * sizeof(double));
    pr->roll = crater_realloc(pr->roll, (size_t)cap * 3 * sizeof(double));
    pr->dmax = crater_realloc(pr->dmax, (size_t)cap * sizeof(double));
    pr->offset = crater_realloc(pr->offset, (size_t)cap * sizeof(double));
    pr->offset_drop = crater_realloc(pr->offset_drop, (size_t)cap * sizeof(double));
    pr->capacity = cap;
  }
}

typedef struct pair_buffer {
  int32_t *a, *b;
  int64_t count, capacity;
} pair_buffer;

__attribute__((noinline)) static void buffer_grow(pair_buffer *buf) {
  buf->capacity = buf->capacity ? 2 * buf->capacity : 4096;
  buf->a = crater_realloc(buf->a, (size_t)buf->capacity * sizeof(int32_t));
  buf->b = crater_realloc(buf->b, (size_t)buf->capacity * sizeof(int32_t));
}

static inline void buffer_push(pair_buffer *buf, int32_t a, int32_t b) {
  if (__builtin_expect(buf->count == buf->capacity, 0)) buffer_grow(buf);
  buf->a[buf->count] = a;
  buf->b[buf->count++] = b;
}

static int has_history(const crater_pairs *pr, int64_t k) { return pr->dmax[k] > 0.0 || pr->offset[k] > 0.0; }

crater_history *crater_history_capture(const crater_state *state) {
  const crater_particles *p = &state->particles;
  const crater_pairs *pr = &state->pairs;
  const int64_t n = p->count;
  history_table *t = crater_alloc(sizeof *t);
  t->particles = n;
  t->start = crater_calloc((size_t)n + 2, sizeof(int64_t));
  /* a counting sort by lower index (stable: pair order within a group) */
  for (int64_t k = 0; k < pr->count; k++)
    if (has_history(pr, k)) t->start[(pr->a[k] < pr->b[k] ? pr->a[k] : pr->b[k]) + 2]++;
  for (int64_t i = 0; i < n; i++) t->start[i + 2] += t->start[i + 1];
  t->entry = crater_alloc(((size_t)t->start[n + 1] + 1) * sizeof *t->entry);
  int64_t *fill = t->start + 1; /* fill[lo] runs from start[lo] to start[lo + 1] */
  for (int64_t k = 0; k < pr->count; k++) {
    if (!has_history(pr, k)) continue;
    int64_t lo = pr->a[k] < pr->b[k] ? pr->a[k] : pr->b[k];
    history_entry *e = &t->entry[fill[lo]++];
    e->other = pr->a[k] < pr->b[k] ? pr->b[k] : pr->a[k];
    memcpy(e->shear, &pr->shear[3 * k], sizeof e->shear);
    memcpy(e->roll, &pr->roll[3 * k], sizeof e->roll);
    e->dmax = pr->dmax[k];
    e->offset = pr->offset[k];
  }
  t->ids = p->next_id;
  t->old_index = crater_alloc(((size_t)p->next_id + 1) * sizeof(int64_t));
  memcpy(t->old_index, p->index_of_id, (size_t)p->next_id * sizeof(int64_t));
  return t;
}

void crater_neighbor_build(crater_state *state, const crater_model *model) {
  crater_neighbor_build_with(state, model, crater_history_capture(state));
}

void crater_neighbor_build_with(crater_state *state, const crater_model *model, crater_history *history) {
  crater_particles *p = &state->particles;
  crater_pairs *pr = &state->pairs;
  crater_grid *g = &state->grid;
  int64_t n = p->count;
  double skin = model->skin;

  /* 1. the history of the pairs that have one, by id (captured by the caller) */
  const history_table *table = history;
  int64_t active = history->start[history->particles];

  /* 2. bin, and now and then reorder the particles by cell for locality */
  double rmax = 0.0;
  for (int64_t i = 0; i < n; i++)
    if (p->radius[i] > rmax) rmax = p->radius[i];
  state->max_radius = rmax;
  double cell_size = 2.0 * rmax + skin;
  if (cell_size <= 0.0) cell_size = 1.0;
  grid_bin(state, p->x, cell_size);
  if ((state->need_rebuild || state->profile.rebuilds % REORDER_EVERY == 0) && n > 1) {
    crater_particles_permute(state, g->cell_particles);
    grid_bin(state, p->x, cell_size);
  }

  /* 3. candidate pairs: each thread takes a contiguous range of particles and the ranges
   * are joined in order, so the list is the same for any number of threads */
  int threads = crater_threads_for(n);
  pair_buffer *buffers = crater_calloc((size_t)threads, sizeof *buffers);
#pragma omp parallel num_threads(threads)
  {
    int t = omp_get_thread_num(), nt = omp_get_num_threads();
    int64_t lo = n * t / nt, hi = n * (t + 1) / nt;
    pair_buffer *buf = &buffers[t];
    for (int64_t i = lo; i < hi; i++) {
      const double *xi = &p->x[3 * i];
      double ri = p->radius[i];
      int64_t cell = g->cell_of[i];
      int64_t cx = cell % g->dims[0], cy = (cell / g->dims[0]) % g->dims[1], cz = cell / (g->dims[0] * g->dims[1]);
      for (int64_t z = cz - 1; z <= cz + 1; z++) {
        if (z < 0 || z >= g->dims[2]) continue;
        for (int64_t y = cy - 1; y <= cy + 1; y++) {
          if (y < 0 || y >= g->dims[1]) continue;
          int64_t row = (z * g->dims[1] + y) * g->dims[0];
          int64_t x0 = cx > 0 ? cx - 1 : 0, x1 = cx + 1 < g->dims[0] ? cx + 1 : g->dims[0] - 1;
          for (int64_t s = g->cell_start[row + x0]; s < g->cell_start[row + x1 + 1]; s++) {
            int64_t j = g->cell_particles[s];
            if (j <= i) continue;
            double dx = p->x[3 * j] - xi[0], dy = p->x[3 * j + 1] - xi[1], dz = p->x[3 * j + 2] - xi[2];
            double cut = ri + p->radius[j] + skin;
            if (dx * dx + dy * dy + dz * dz < cut * cut) {
              if (p->id[i] < p->id[j]) buffer_push(buf, (int32_t)i, (int32_t)j);
              else buffer_push(buf, (int32_t)j, (int32_t)i);
            }
          }
        }
      }
    }
  }
  int64_t total = 0;
  for (int t = 0; t < threads; t++) total += buffers[t].count;
  pairs_reserve(pr, total);
  pr->count = 0;
  for (int t = 0; t < threads; t++) {
    memcpy(pr->a + pr->count, buffers[t].a, (size_t)buffers[t].count * sizeof(int32_t));
    memcpy(pr->b + pr->count, buffers[t].b, (size_t)buffers[t].count * sizeof(int32_t));
    pr->count += buffers[t].count;
    free(buffers[t].a), free(buffers[t].b);
  }
  free(buffers);

  /* 4. history back by id */
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int64_t k = 0; k < pr->count; k++) {
    const history_entry *e = active ? history_get(table, p->id[pr->a[k]], p->id[pr->b[k]]) : NULL;
    if (e) {
      memcpy(&pr->shear[3 * k], e->shear, 3 * sizeof(double));
      memcpy(&pr->roll[3 * k], e->roll, 3 * sizeof(double));
      pr->dmax[k] = e->dmax;
      pr->offset[k] = e->offset;
    } else {
      pr->shear[3 * k] = pr->shear[3 * k + 1] = pr->shear[3 * k + 2] = 0.0;
      pr->roll[3 * k] = pr->roll[3 * k + 1] = pr->roll[3 * k + 2] = 0.0;
      pr->dmax[k] = pr->offset[k] = 0.0;
      /* a fragment born at this instant takes over its parent's reference overlap with the
       * other particle (a fragment lies inside its parent, so it overlaps no more than the
       * parent did): a grain that breaks while still overlapping its own siblings must not
       * hand its fragments that overlap at full stiffness */
      int64_t a = pr->a[k], b = pr->b[k];
      int born_a = crater_born_at(p, a, state->time), born_b = crater_born_at(p, b, state->time);
      if (active && (born_a || born_b)) {
        int64_t ia = born_a ? p->parent[a] : p->id[a], ib = born_b ? p->parent[b] : p->id[b];
        const history_entry *pe = ia != ib ? history_get(table, ia, ib) : NULL; /* either order */
        if (pe && pe->offset > 0.0) {
          /* no more than the fragment's own overlap: a reference above it would hold the
           * spring slack, and lowering it to the overlap does no work */
          double overlap = crater_pair_overlap(p, a, b);
          pr->offset[k] = overlap < pe->offset ? (overlap > 0.0 ? overlap : 0.0) : pe->offset;
        }
      }
    }
    pr->offset_drop[k] = 0.0;
  }
  history_free(history);

  crater_pair_plan_reset(state);
  crater_siblings_scan(state, model);
  memcpy(p->x_build, p->x, (size_t)n * 3 * sizeof(double));
  if (model->dt_at_rebuild) state->dt = crater_stable_dt(state, model);
  state->need_rebuild = 0;
  state->profile.rebuilds++;
}

/* After loading a state file: the cell grid as the last build binned it (from the positions
 * of that build), which the hammer's contact search reads; the force stage makes its plan
 * from the saved pair list. Both are functions of saved data, so a loaded state steps on
 * exactly as the saved one would have. */
void crater_neighbor_restore(crater_state *state, const crater_model *model) {
  crater_siblings_scan(state, model);
  if (state->particles.count > 0) grid_bin(state, state->particles.x_build, 2.0 * state->max_radius + model->skin);
  crater_pair_plan_reset(state);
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

typedef struct local_pair {
  int32_t lo, hi; /* dense indices, lo < hi */
  int32_t a, b;   /* the same, lower id first */
  int64_t old;    /* its index in the old list, or -1 */
  double shear[3], roll[3], dmax, offset, drop; /* its history (from the old list, or none) */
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
  q.old = -1;
  q.shear[0] = q.shear[1] = q.shear[2] = q.dmax = q.offset = q.drop = 0.0;
  q.roll[0] = q.roll[1] = q.roll[2] = 0.0;
  return q;
}

static double drift2(const crater_particles *p, int64_t i) {
  const double *x = &p->x[3 * i], *xb = &p->x_build[3 * i];
  double dx = x[0] - xb[0], dy = x[1] - xb[1], dz = x[2] - xb[2];
  return dx * dx + dy * dy + dz * dz;
}

/* The pairs of the moved grains (flag[i] set, listed in moved[]) as a full build at this moment
 * would need them, sorted; *count_out of them. */
static local_pair *local_search(const crater_state *state, const crater_model *model, const unsigned char *flag,
                                const int64_t *moved, int64_t nmoved, int64_t *count_out) {
  const crater_particles *p = &state->particles;
  const crater_grid *g = &state->grid;
  const double skin = model->skin, extra = LOCAL_DRIFT * skin;
  local_pair *out = NULL;
  int64_t count = 0, cap = 0;
  for (int64_t m = 0; m < nmoved; m++) {
    int64_t s = moved[m];
    const double *xs = &p->x[3 * s];
    double rs = p->radius[s];
    /* binned positions lie within `extra` of the current ones */
    double reach = rs + state->max_radius + skin + 2.0 * extra;
    int64_t lo[3], hi[3];
    if (crater_grid_box(g, xs, reach, lo, hi)) {
      for (int64_t cz = lo[2]; cz <= hi[2]; cz++)
        for (int64_t cy = lo[1]; cy <= hi[1]; cy++) {
          int64_t row = (cz * g->dims[1] + cy) * g->dims[0];
          for (int64_t slot = g->cell_start[row + lo[0]]; slot < g->cell_start[row + hi[0] + 1]; slot++) {
            int64_t j = g->cell_particles[slot];
            if (flag[j]) continue; /* moved grains among themselves: below */
            const double *xj = &p->x[3 * j];
            double dx = xj[0] - xs[0], dy = xj[1] - xs[1], dz = xj[2] - xs[2];
            double cut = rs + p->radius[j] + skin + extra;
            if (dx * dx + dy * dy + dz * dz >= cut * cut) continue;
            if (count == cap) out = crater_realloc(out, (size_t)(cap = cap ? 2 * cap : 256) * sizeof *out);
            out[count++] = make_local_pair(p, s, j);
          }
        }
    }
    for (int64_t m2 = m + 1; m2 < nmoved; m2++) {
      int64_t j = moved[m2];
      const double *xj = &p->x[3 * j];
      double dx = xj[0] - xs[0], dy = xj[1] - xs[1], dz = xj[2] - xs[2];
      double cut = rs + p->radius[j] + skin;
      if (dx * dx + dy * dy + dz * dz >= cut * cut) continue;
      if (count == cap) out = crater_realloc(out, (size_t)(cap = cap ? 2 * cap : 256) * sizeof *out);
      out[count++] = make_local_pair(p, s, j);
    }
  }
  if (count > 1) qsort(out, (size_t)count, sizeof *out, local_pair_cmp);
  *count_out = count;
  return out;
}

static void pair_move(crater_pairs *pr, int64_t to, int64_t from) {
  pr->a[to] = pr->a[from], pr->b[to] = pr->b[from];
  memcpy(&pr->shear[3 * to], &pr->shear[3 * from], 3 * sizeof(double));
  memcpy(&pr->roll[3 * to], &pr->roll[3 * from], 3 * sizeof(double));
  pr->dmax[to] = pr->dmax[from], pr->offset[to] = pr->offset[from], pr->offset_drop[to] = pr->offset_drop[from];
}

static void pair_put(crater_pairs *pr, int64_t to, const local_pair *q) {
  pr->a[to] = q->a, pr->b[to] = q->b;
  memcpy(&pr->shear[3 * to], q->shear, 3 * sizeof(double));
  memcpy(&pr->roll[3 * to], q->roll, 3 * sizeof(double));
  pr->dmax[to] = q->dmax, pr->offset[to] = q->offset, pr->offset_drop[to] = q->drop;
}

/* Replaces the moved grains' pairs by `fresh` (sorted, history filled in), in place, keeping
 * the list sorted by lower index: the pairs that stay close up, then from the back each
 * fresh pair goes in after the pairs that stay of its group. */
static void local_merge(crater_pairs *pr, const unsigned char *flag, const local_pair *fresh, int64_t nfresh) {
  int64_t kept = 0;
  for (int64_t k = 0; k < pr->count; k++)
    if (!flag[pr->a[k]] && !flag[pr->b[k]]) {
      if (kept != k) pair_move(pr, kept, k);
      kept++;
    }
  pairs_reserve(pr, kept + nfresh);
  int64_t out = kept + nfresh, k = kept, f = nfresh;
  while (f > 0) { /* once the fresh pairs are in, the rest is in place */
    int32_t lo = k > 0 ? (pr->a[k - 1] < pr->b[k - 1] ? pr->a[k - 1] : pr->b[k - 1]) : -1;
    if (k > 0 && fresh[f - 1].lo < lo) pair_move(pr, --out, --k);
    else pair_put(pr, --out, &fresh[--f]);
  }
  pr->count = kept + nfresh;
}

/* 1 when done; 0 when too many grains moved for it to pay (then the caller rebuilds). */
static int local_update(crater_state *state, const crater_model *model) {
  crater_particles *p = &state->particles;
  crater_pairs *pr = &state->pairs;
  crater_grid *g = &state->grid;
  const int64_t n = p->count;
  const double limit = LOCAL_DRIFT * model->skin;
  int64_t most = n / LOCAL_MAX_FRACTION > LOCAL_MIN ? n / LOCAL_MAX_FRACTION : LOCAL_MIN;
  if (g->ncells == 0 || n < 2 * most) return 0;
  int64_t *moved = crater_alloc((size_t)(most + 1) * sizeof(int64_t)), nmoved = 0;
  for (int64_t i = 0; i < n && nmoved <= most; i++)
    if (drift2(p, i) > limit * limit) moved[nmoved++] = i;
  if (nmoved > most) {
    free(moved);
    return 0;
  }
  unsigned char *flag = crater_calloc((size_t)n, 1);
  for (int64_t m = 0; m < nmoved; m++) flag[moved[m]] = 1;

  /* the pairs the moved grains have now, and the ones they should have */
  int64_t nold = 0, old_cap = 0;
  local_pair *old = NULL;
  for (int64_t k = 0; k < pr->count; k++) {
    if (!flag[pr->a[k]] && !flag[pr->b[k]]) continue;
    if (nold == old_cap) old = crater_realloc(old, (size_t)(old_cap = old_cap ? 2 * old_cap : 256) * sizeof *old);
    old[nold] = make_local_pair(p, pr->a[k], pr->b[k]);
    old[nold++].old = k;
  }
  if (nold > 1) qsort(old, (size_t)nold, sizeof *old, local_pair_cmp);
  int64_t nfresh = 0;
  local_pair *fresh = local_search(state, model, flag, moved, nmoved, &nfresh);
  /* history for the pairs that stay */
  int same = nfresh == nold;
  for (int64_t f = 0, o = 0; f < nfresh; f++) {
    while (o < nold && local_pair_cmp(&old[o], &fresh[f]) < 0) o++;
    if (o < nold && local_pair_cmp(&old[o], &fresh[f]) == 0) {
      int64_t k = old[o].old;
      memcpy(fresh[f].shear, &pr->shear[3 * k], sizeof fresh[f].shear);
      memcpy(fresh[f].roll, &pr->roll[3 * k], sizeof fresh[f].roll);
      fresh[f].dmax = pr->dmax[k], fresh[f].offset = pr->offset[k], fresh[f].drop = pr->offset_drop[k];
    } else {
      same = 0;
    }
  }
  if (!same) {
    local_merge(pr, flag, fresh, nfresh);
    crater_pair_plan_reset(state);
    crater_siblings_scan(state, model);
  }
  free(old), free(fresh);

  /* new references; bin again unless the grid would come out the same (a state file holds
   * the references, and a loaded state bins them: it must find this very grid) */
  for (int64_t m = 0; m < nmoved; m++) memcpy(&p->x_build[3 * moved[m]], &p->x[3 * moved[m]], 3 * sizeof(double));
  grid_shape sh = shape_of(p->x_build, n, 2.0 * state->max_radius + model->skin);
  int rebin = !same_shape(g, &sh);
  const double inv = 1.0 / g->cell_size;
  for (int64_t m = 0; m < nmoved && !rebin; m++) rebin = cell_of_point(g, inv, &p->x_build[3 * moved[m]]) != g->cell_of[moved[m]];
  if (rebin) grid_bin_shaped(state, p->x_build, &sh);
  free(moved), free(flag);
  if (model->dt_at_rebuild) state->dt = crater_stable_dt(state, model);
  state->profile.local_updates++;
  return 1;
}

void crater_neighbor_update(crater_state *state, const crater_model *model) {
  double half = 0.5 * model->skin;
  if (state->need_rebuild) crater_neighbor_build(state, model);
  else if (state->max_drift2 > half * half && !local_update(state, model)) crater_neighbor_build(state, model);
}

int64_t crater_pairs_brute_force(const crater_state *state, double skin, int32_t **a_out, int32_t **b_out) {
  const crater_particles *p = &state->particles;
  pair_buffer buf = {0};
  for (int64_t i = 0; i < p->count; i++)
    for (int64_t j = i + 1; j < p->count; j++) {
      double dx = p->x[3 * j] - p->x[3 * i], dy = p->x[3 * j + 1] - p->x[3 * i + 1], dz = p->x[3 * j + 2] - p->x[3 * i + 2];
      double cut = p->radius[i] + p->radius[j] + skin;
      if (dx * dx + dy * dy + dz * dz < cut * cut) {
        if (p->id[i] < p->id[j]) buffer_push(&buf, (int32_t)i, (int32_t)j);
        else buffer_push(&buf, (int32_t)j, (int32_t)i);
      }
    }
  *a_out = buf.a;
  *b_out = buf.b;
  return buf.count;
}
