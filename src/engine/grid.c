#include "engine/grid.h"

#include <string.h>

void crater_grid_bounds(const double *xs, int64_t first, int64_t end, double lo[3], double hi[3]) {
  for (int c = 0; c < 3; c++) lo[c] = INFINITY, hi[c] = -INFINITY;
  for (int64_t i = first; i < end; i++)
    for (int c = 0; c < 3; c++) {
      double xc = xs[3 * i + c];
      if (xc < lo[c]) lo[c] = xc;
      if (xc > hi[c]) hi[c] = xc;
    }
}

crater_grid_shape crater_grid_shape_of(const double *xs, int64_t n, double cell_size) {
  double lo[3], hi[3];
  crater_grid_bounds(xs, 0, n, lo, hi);
  return crater_grid_shape_within(lo, hi, n, cell_size);
}

crater_grid_shape crater_grid_shape_within(const double lo_in[3], const double hi_in[3], int64_t n, double cell_size) {
  crater_grid_shape sh;
  double lo[3], hi[3];
  memcpy(lo, lo_in, sizeof lo), memcpy(hi, hi_in, sizeof hi);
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

int crater_grid_same_shape(const crater_grid *g, const crater_grid_shape *sh) {
  return memcmp(g->origin, sh->origin, sizeof sh->origin) == 0 && g->cell_size == sh->cell_size &&
         memcmp(g->dims, sh->dims, sizeof sh->dims) == 0;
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

void crater_grid_bin_shaped(crater_state *state, const double *xs, const crater_grid_shape *sh) {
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
    g->cell_fill = crater_realloc(g->cell_fill, (size_t)g->ncells_capacity * sizeof(int64_t));
  }
  if (n > g->particles_capacity) {
    g->particles_capacity = 2 * n;
    g->cell_particles = crater_realloc(g->cell_particles, (size_t)g->particles_capacity * sizeof(int64_t));
    g->cell_of = crater_realloc(g->cell_of, (size_t)g->particles_capacity * sizeof(int64_t));
  }
  memset(g->cell_start, 0, (size_t)(g->ncells + 1) * sizeof(int64_t));
  const double inv = 1.0 / g->cell_size;
  for (int64_t i = 0; i < n; i++) {
    int64_t cell = crater_grid_cell_of(g, inv, &xs[3 * i]);
    g->cell_of[i] = cell;
    g->cell_start[cell + 1]++;
  }
  for (int64_t c = 0; c < g->ncells; c++) g->cell_start[c + 1] += g->cell_start[c];
  /* counting sort, stable in dense index */
  int64_t *fill = g->cell_fill;
  memcpy(fill, g->cell_start, (size_t)g->ncells * sizeof(int64_t));
  for (int64_t i = 0; i < n; i++) g->cell_particles[fill[g->cell_of[i]]++] = i;
}

void crater_grid_bin(crater_state *state, const double *xs, double cell_size) {
  crater_grid_shape sh = crater_grid_shape_of(xs, state->particles.count, cell_size);
  crater_grid_bin_shaped(state, xs, &sh);
}

crater_grid_shape crater_grid_shape_of_bed(const crater_state *state, const double *xs, double cell_size) {
  const crater_domain *d = &state->domain;
  if (!d->ops) return crater_grid_shape_of(xs, state->particles.count, cell_size);
  double lo[3], hi[3];
  crater_grid_bounds(xs, d->own_lo, d->own_hi, lo, hi);
  for (int c = 0; c < 3; c++) lo[c] = d->ops->min(d, lo[c]), hi[c] = d->ops->max(d, hi[c]);
  return crater_grid_shape_within(lo, hi, d->ops->sum(d, d->own_hi - d->own_lo), cell_size);
}
