/* The cell grid: particles binned by counting sort into cubic cells at least as large as the
 * largest contact reach, so that every candidate partner of a particle lies in the box of
 * cells around it. The pair-list build, its local updates and the hammer's contact search
 * read it. */
#ifndef CRATER_ENGINE_GRID_H
#define CRATER_ENGINE_GRID_H

#include "engine/state.h"

/* The grid's shape for positions xs (n x 3): origin at their lowest corner, cells of at least
 * cell_size (larger when a particle flung far away would make the grid huge). */
typedef struct crater_grid_shape {
  double origin[3], cell_size;
  int64_t dims[3];
} crater_grid_shape;

crater_grid_shape crater_grid_shape_of(const double *xs, int64_t n, double cell_size);
/* The lowest and highest coordinates of positions first .. end - 1 of xs (+-inf for none), and
 * the shape for n positions within them: crater_grid_shape_of in two parts, so that a split
 * bed can take the bounds of every rank's grains. */
void crater_grid_bounds(const double *xs, int64_t first, int64_t end, double lo[3], double hi[3]);
crater_grid_shape crater_grid_shape_within(const double lo[3], const double hi[3], int64_t n, double cell_size);
/* The shape for the positions xs of the whole bed: of every rank's own grains when it is split. */
crater_grid_shape crater_grid_shape_of_bed(const crater_state *state, const double *xs, double cell_size);
int crater_grid_same_shape(const crater_grid *g, const crater_grid_shape *shape);

/* Bins positions xs (particles x 3) into a grid of the given shape, or of the shape
 * crater_grid_shape_of gives for cells of cell_size. Stable: a cell's particles in dense order. */
void crater_grid_bin_shaped(crater_state *state, const double *xs, const crater_grid_shape *shape);
void crater_grid_bin(crater_state *state, const double *xs, double cell_size);

/* The cell of position x (positions on the upper faces go to the last cells); inv is
 * 1 / g->cell_size, computed once by the caller: this runs for every particle at a build. */
static inline int64_t crater_grid_cell_of(const crater_grid *g, double inv, const double *x) {
  int64_t c[3];
  for (int k = 0; k < 3; k++) {
    c[k] = (int64_t)((x[k] - g->origin[k]) * inv);
    if (c[k] >= g->dims[k]) c[k] = g->dims[k] - 1;
  }
  return (c[2] * g->dims[1] + c[1]) * g->dims[0] + c[0];
}

/* The cells lo..hi (inclusive) of the grid that hold every particle binned within `reach` of
 * x; 0 when there are none. */
int crater_grid_box(const crater_grid *g, const double x[3], double reach, int64_t lo[3], int64_t hi[3]);

/* The cell and its neighbours (the 3 x 3 x 3 block around it, clipped to the grid). */
static inline void crater_grid_neighbours(const crater_grid *g, int64_t cell, int64_t lo[3], int64_t hi[3]) {
  int64_t c[3] = {cell % g->dims[0], (cell / g->dims[0]) % g->dims[1], cell / (g->dims[0] * g->dims[1])};
  for (int k = 0; k < 3; k++) {
    lo[k] = c[k] > 0 ? c[k] - 1 : 0;
    hi[k] = c[k] + 1 < g->dims[k] ? c[k] + 1 : g->dims[k] - 1;
  }
}

/* Runs the statement that follows for every slot of cell_particles in the cells lo..hi: row by
 * row (z, then y), each row's cells lo[0]..hi[0] being one run of slots. Grid order, the same
 * order whoever asks. `continue` goes on to the next slot; do not `break` out of it. */
#define CRATER_GRID_ROW(g, y, z) (((z) * (g)->dims[1] + (y)) * (g)->dims[0])
#define CRATER_GRID_BOX_SLOTS(g, lo, hi, slot)                                                    \
  for (int64_t box_z_ = (lo)[2]; box_z_ <= (hi)[2]; box_z_++)                                     \
    for (int64_t box_y_ = (lo)[1]; box_y_ <= (hi)[1]; box_y_++)                                   \
      for (int64_t slot = (g)->cell_start[CRATER_GRID_ROW(g, box_y_, box_z_) + (lo)[0]],          \
                   box_end_ = (g)->cell_start[CRATER_GRID_ROW(g, box_y_, box_z_) + (hi)[0] + 1]; \
           slot < box_end_; slot++)

#endif
