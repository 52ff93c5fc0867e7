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

/* reorder the particles by cell at the first build and then every this many rebuilds */
#define REORDER_EVERY 16

/* ---- contact history of the last build, by the dense indices it had ----
 * The pairs that have a history, grouped by their lower index then (a CSR over the old
 * indices, in pair order within a group), and the id -> old index map of that moment. A pair
 * of the new list finds its history by mapping its two ids to old indices and scanning the
 * few old pairs of the lower one: no hashing, and the scans walk memory in about the order
 * of the new list, which is the old one's unless particles were reordered. */
typedef struct history_entry {
  int64_t other; /* the old index of the upper particle */
  double shear[3], dmax, offset;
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
/* Bins positions xs (particles x 3) into the grid. */
static void grid_bin(crater_state *state, const double *xs, double cell_size) {
  crater_particles *p = &state->particles;
  crater_grid *g = &state->grid;
  int64_t n = p->count;
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (int64_t i = 0; i < n; i++)
    for (int c = 0; c < 3; c++) {
      double xc = xs[3 * i + c];
      if (xc < lo[c]) lo[c] = xc;
      if (xc > hi[c]) hi[c] = xc;
    }
  if (n == 0) lo[0] = lo[1] = lo[2] = hi[0] = hi[1] = hi[2] = 0.0;
  /* a particle flung far away must not make the grid huge: grow the cells instead */
  for (;;) {
    int64_t cells = 1;
    for (int c = 0; c < 3; c++) {
      g->dims[c] = (int64_t)floor((hi[c] - lo[c]) / cell_size) + 1;
      cells *= g->dims[c];
    }
    if (cells <= 8 * n + 64) break;
    cell_size *= 1.5;
  }
  memcpy(g->origin, lo, sizeof lo);
  g->cell_size = cell_size;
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
  double inv = 1.0 / cell_size;
  for (int64_t i = 0; i < n; i++) {
    int64_t ix = (int64_t)((xs[3 * i + 0] - lo[0]) * inv);
    int64_t iy = (int64_t)((xs[3 * i + 1] - lo[1]) * inv);
    int64_t iz = (int64_t)((xs[3 * i + 2] - lo[2]) * inv);
    if (ix >= g->dims[0]) ix = g->dims[0] - 1;
    if (iy >= g->dims[1]) iy = g->dims[1] - 1;
    if (iz >= g->dims[2]) iz = g->dims[2] - 1;
    int64_t cell = (iz * g->dims[1] + iy) * g->dims[0] + ix;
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

static void pairs_reserve(crater_pairs *pr, int64_t count) {
  if (count > pr->capacity) {
    int64_t cap = pr->capacity ? pr->capacity : 1024;
    while (cap < count) cap *= 2;
    pr->a = crater_realloc(pr->a, (size_t)cap * sizeof(int32_t));
    pr->b = crater_realloc(pr->b, (size_t)cap * sizeof(int32_t));
    pr->shear = crater_realloc(pr->shear, (size_t)cap * 3 * sizeof(double));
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
  if (state->profile.rebuilds % REORDER_EVERY == 0 && n > 1) {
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
      pr->dmax[k] = e->dmax;
      pr->offset[k] = e->offset;
    } else {
      pr->shear[3 * k] = pr->shear[3 * k + 1] = pr->shear[3 * k + 2] = 0.0;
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

void crater_neighbor_update(crater_state *state, const crater_model *model) {
  double half = 0.5 * model->skin;
  if (state->need_rebuild || state->max_drift2 > half * half) crater_neighbor_build(state, model);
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
