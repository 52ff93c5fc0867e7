/* A bed split over MPI ranks: the domain operations of engine/state.h (crater_domain_ops).
 *
 * Every grain keeps its one-process dense index (its global index, domain.gidx), and a
 * rank's arrays are a sorted part of the one-process arrays: the ghosts below its own range,
 * its own grains, the ghosts above. At a full build the ranks replay the one-process reorder
 * by cell (the new index of a grain is the count of grains in cells before its own, plus
 * those of its cell held by lower ranks, plus its place among its own rank's), cut the new
 * order into block-aligned ranges, move each grain to the rank of its range with the
 * contact history of its pairs, and send each rank the grains in the box of cells around its
 * own (its ghosts). The engine then builds each rank's pair list with the one-process loop,
 * which gives every own grain its pairs in the one-process order. After every integrate the
 * ghosts' positions and velocities come from their ranks. The hammer is on every rank; its
 * contacts' shares are gathered (op_gather) and added in the one-process order by
 * engine/hammer.c, and a grain's hammer contacts move with it. What reads the whole bed once
 * in a while (the hammer's placement, a checkpoint) works on the bed gathered on rank 0. */
#include "split/split.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "engine/grid.h"
#include "engine/hammer.h"
#include "engine/history.h"
#include "engine/measure.h"
#include "engine/neighbor.h"
#include "engine/breakage.h"
#include "engine/relax.h"

typedef struct split {
  MPI_Comm comm;
  int rank, ranks;
  int64_t *bounds;            /* (ranks + 1) each rank's own range of global indices */
  /* the ghosts' exchange after every integrate: the own grains sent to each rank, and the
   * dense indices each rank's ghosts go to, grouped by rank in the order they are sent */
  int *send_count, *recv_count, *send_displ, *recv_displ; /* (ranks), in grains */
  int64_t *send_index, *recv_index;
  int64_t *send_gidx, *recv_gidx;   /* the same grains by global index */
  int64_t send_total, recv_total;
  double *send_motion, *recv_motion; /* (grains x ghost_words) the ghosts' updates */
  int ghost_words;                   /* the widest update the buffers hold (at least MOTION) */
  /* MPI_Alltoallv's byte counts (ranks each) */
  int *bytes_out, *bytes_in, *displ_out, *displ_in;
  double *every;                    /* every rank's block sums, kept from step to step */
  int64_t every_capacity;
  char *rows;                       /* every rank's rows of the last op_gather */
  int64_t rows_capacity;            /* bytes */
  crater_split_stats stats;
} split;

#define MOTION 9 /* words of a ghost's motion: x, v, w */
/* A rank's ghosts: the grains in the cells within this many of its own grains' cells. One
 * would do for a full build (cells are 2 r_max + skin); a local update pairs a moved grain
 * with grains up to r_a + r_b + 1.25 skin from it, binned half a skin from where they are. */
#define GHOST_CELLS 2

static split *split_of(const crater_domain *d) { return (split *)d->comm; }

/* ---- the reductions ---- */

/* The time an operation takes goes to one of the stats' clocks. */
static void clock_add(double *clock, int64_t *calls, double since) {
  *clock += MPI_Wtime() - since;
  ++*calls;
}

static double max_of(const split *sp, double x) {
  double y;
  MPI_Allreduce(&x, &y, 1, MPI_DOUBLE, MPI_MAX, sp->comm);
  return y;
}

static int64_t sum_of(const split *sp, int64_t x) {
  int64_t y;
  MPI_Allreduce(&x, &y, 1, MPI_INT64_T, MPI_SUM, sp->comm);
  return y;
}

static double op_max(const crater_domain *d, double x) {
  split *sp = split_of(d);
  double t0 = MPI_Wtime(), y = max_of(sp, x);
  clock_add(&sp->stats.seconds_reduce, &sp->stats.reductions, t0);
  return y;
}

static double op_min(const crater_domain *d, double x) {
  split *sp = split_of(d);
  double t0 = MPI_Wtime(), y;
  MPI_Allreduce(&x, &y, 1, MPI_DOUBLE, MPI_MIN, sp->comm);
  clock_add(&sp->stats.seconds_reduce, &sp->stats.reductions, t0);
  return y;
}

static int64_t op_sum(const crater_domain *d, int64_t x) {
  split *sp = split_of(d);
  double t0 = MPI_Wtime();
  int64_t y = sum_of(sp, x);
  clock_add(&sp->stats.seconds_reduce, &sp->stats.reductions, t0);
  return y;
}

/* Every rank's blocks gathered in rank order, which is block order, and added in it. */
static void op_block_totals(const crater_domain *d, const double *sums, int64_t count, int terms, int max_from,
                            double *total) {
  split *sp = split_of(d);
  double t0 = MPI_Wtime();
  int mine = (int)(count * terms);
  MPI_Allgather(&mine, 1, MPI_INT, sp->bytes_in, 1, MPI_INT, sp->comm);
  int all = 0;
  for (int r = 0; r < sp->ranks; r++) sp->displ_in[r] = all, all += sp->bytes_in[r];
  if (all > sp->every_capacity) {
    sp->every_capacity = 2 * (int64_t)all;
    sp->every = crater_realloc(sp->every, (size_t)sp->every_capacity * sizeof(double));
  }
  double *every = sp->every;
  MPI_Allgatherv(sums, mine, MPI_DOUBLE, every, sp->bytes_in, sp->displ_in, MPI_DOUBLE, sp->comm);
  sp->stats.block_bytes_received += (int64_t)all * (int64_t)sizeof(double);
  for (int k = 0; k < terms; k++) total[k] = k < max_from ? 0.0 : -INFINITY;
  for (int64_t blk = 0; blk < all / terms; blk++)
    for (int k = 0; k < terms; k++) {
      double v = every[(size_t)blk * terms + k];
      if (k < max_from) total[k] += v;
      else if (v > total[k]) total[k] = v;
    }
  clock_add(&sp->stats.seconds_reduce, &sp->stats.reductions, t0);
}

/* ---- rows: a grain's or a pair's fields as bytes ---- */

static int held(unsigned have, const crater_field *f) { return (f->held_with & ~have) == 0; }

/* A grain's row: its global index, then every held field of the table. */
static size_t grain_row_size(const crater_particles *p) {
  size_t size = sizeof(int64_t);
  for (int k = 0; k < crater_particle_field_count; k++)
    if (held(p->held, &crater_particle_fields[k])) size += crater_particle_fields[k].element_size;
  return size;
}

static void grain_pack(const crater_particles *p, int64_t i, int64_t gidx, char *out) {
  memcpy(out, &gidx, sizeof gidx);
  out += sizeof gidx;
  for (int k = 0; k < crater_particle_field_count; k++) {
    const crater_field *f = &crater_particle_fields[k];
    if (!held(p->held, f)) continue;
    const char *data = *crater_field_data((void *)p, f);
    memcpy(out, data + (size_t)i * f->element_size, f->element_size);
    out += f->element_size;
  }
}

static void grain_unpack(crater_particles *p, int64_t i, const char *row) {
  row += sizeof(int64_t);
  for (int k = 0; k < crater_particle_field_count; k++) {
    const crater_field *f = &crater_particle_fields[k];
    if (!held(p->held, f)) continue;
    char *data = *crater_field_data(p, f);
    memcpy(data + (size_t)i * f->element_size, row, f->element_size);
    row += f->element_size;
  }
}

static int64_t row_gidx(const char *row) {
  int64_t g;
  memcpy(&g, row, sizeof g);
  return g;
}

/* A pair's row: the ids (or global indices) of its two grains, then its held fields but a, b. */
static size_t pair_row_size(const crater_pairs *pr) {
  size_t size = 2 * sizeof(int64_t);
  for (int k = 0; k < crater_pair_field_count; k++) {
    const crater_field *f = &crater_pair_fields[k];
    if (f->kind != CRATER_FIELD_PAIR && held(pr->held, f)) size += f->element_size;
  }
  return size;
}

static void pair_pack(const crater_pairs *pr, int64_t k, int64_t first, int64_t second, char *out) {
  memcpy(out, &first, sizeof first), memcpy(out + sizeof first, &second, sizeof second);
  out += 2 * sizeof(int64_t);
  for (int j = 0; j < crater_pair_field_count; j++) {
    const crater_field *f = &crater_pair_fields[j];
    if (f->kind == CRATER_FIELD_PAIR || !held(pr->held, f)) continue;
    const char *data = *crater_field_data((void *)pr, f);
    memcpy(out, data + (size_t)k * f->element_size, f->element_size);
    out += f->element_size;
  }
}

static void pair_unpack(crater_pairs *pr, int64_t k, const char *row) {
  row += 2 * sizeof(int64_t);
  for (int j = 0; j < crater_pair_field_count; j++) {
    const crater_field *f = &crater_pair_fields[j];
    if (f->kind == CRATER_FIELD_PAIR || !held(pr->held, f)) continue;
    char *data = *crater_field_data(pr, f);
    memcpy(data + (size_t)k * f->element_size, row, f->element_size);
    row += f->element_size;
  }
}

/* ---- moving bytes ---- */

/* A buffer of rows bound for each rank: filled rank by rank (counted first, then packed). */
typedef struct outbox {
  size_t row;
  int64_t *count;  /* (ranks) rows */
  int64_t *fill;   /* (ranks) where the next row for each rank goes: its first, then on */
  char *bytes;
} outbox;

static void outbox_open(outbox *o, const split *sp, size_t row) {
  o->row = row;
  o->count = crater_calloc((size_t)sp->ranks, sizeof(int64_t));
  o->fill = crater_calloc((size_t)sp->ranks, sizeof(int64_t));
  o->bytes = NULL;
}

/* After counting: room for every row, each rank's after the ranks' before it. */
static void outbox_room(outbox *o, const split *sp) {
  int64_t rows = 0;
  for (int r = 0; r < sp->ranks; r++) o->fill[r] = rows, rows += o->count[r];
  o->bytes = crater_alloc((size_t)(rows > 0 ? rows : 1) * o->row);
}

static char *outbox_slot(outbox *o, int to) { return o->bytes + (size_t)o->fill[to]++ * o->row; }

/* Sends every rank its rows; returns the rows received, grouped by source rank, *rows of them,
 * and (if not NULL) how many came from each rank. */
static char *outbox_send(outbox *o, split *sp, int64_t *rows, int64_t *from) {
  int64_t out = 0;
  for (int r = 0; r < sp->ranks; r++) {
    sp->bytes_out[r] = (int)((size_t)o->count[r] * o->row);
    sp->displ_out[r] = (int)((size_t)out * o->row);
    out += o->count[r];
  }
  MPI_Alltoall(sp->bytes_out, 1, MPI_INT, sp->bytes_in, 1, MPI_INT, sp->comm);
  int64_t in = 0;
  for (int r = 0; r < sp->ranks; r++) {
    sp->displ_in[r] = (int)in;
    in += sp->bytes_in[r];
    if (from) from[r] = (int64_t)((size_t)sp->bytes_in[r] / o->row);
  }
  char *got = crater_alloc((size_t)(in > 0 ? in : 1));
  MPI_Alltoallv(o->bytes, sp->bytes_out, sp->displ_out, MPI_BYTE, got, sp->bytes_in, sp->displ_in, MPI_BYTE,
                sp->comm);
  free(o->count), free(o->fill), free(o->bytes);
  *rows = (int64_t)((size_t)in / o->row);
  return got;
}

/* The dense index of global index g here (it must be here). */
static int64_t index_of_gidx(const crater_domain *d, int64_t n, int64_t g) {
  int64_t a = 0, z = n - 1;
  while (a < z) {
    int64_t mid = (a + z) / 2;
    if (d->gidx[mid] < g) a = mid + 1;
    else z = mid;
  }
  return a;
}

/* The exchange lists' dense indices again, from their global indices. */
static void lists_reindex(split *sp, const crater_domain *d, int64_t n) {
  for (int64_t q = 0; q < sp->send_total; q++) sp->send_index[q] = index_of_gidx(d, n, sp->send_gidx[q]);
  for (int64_t q = 0; q < sp->recv_total; q++) sp->recv_index[q] = index_of_gidx(d, n, sp->recv_gidx[q]);
}

/* Room for the exchange lists' indices and the motion they carry. */
static void lists_room(split *sp) {
  size_t sends = (size_t)(sp->send_total > 0 ? sp->send_total : 1), recvs = (size_t)(sp->recv_total > 0 ? sp->recv_total : 1);
  sp->send_index = crater_realloc(sp->send_index, sends * sizeof(int64_t));
  sp->recv_index = crater_realloc(sp->recv_index, recvs * sizeof(int64_t));
  size_t words = (size_t)(sp->ghost_words > MOTION ? sp->ghost_words : MOTION);
  sp->send_motion = crater_realloc(sp->send_motion, sends * words * sizeof(double));
  sp->recv_motion = crater_realloc(sp->recv_motion, recvs * words * sizeof(double));
}

/* The own range's place in the arrays, from the global indices. */
static void own_range(split *sp, crater_domain *d, int64_t n) {
  int64_t lo = 0;
  while (lo < n && d->gidx[lo] < sp->bounds[sp->rank]) lo++;
  int64_t hi = lo;
  while (hi < n && d->gidx[hi] < sp->bounds[sp->rank + 1]) hi++;
  d->own_lo = lo, d->own_hi = hi;
  d->shift = sp->bounds[sp->rank] - lo;
}

static int in_box(const int64_t *b, const int64_t *c) {
  return c[0] >= b[0] && c[0] <= b[3] && c[1] >= b[1] && c[1] <= b[4] && c[2] >= b[2] && c[2] <= b[5];
}

/* Every rank's box of cells (lo x, y, z, hi x, y, z): its own grains' cells (n of them),
 * widened by GHOST_CELLS; empty (lo > hi) for none. */
static int64_t *gather_boxes(const split *sp, const int64_t *cells, int64_t n) {
  int64_t box[6] = {INT64_MAX, INT64_MAX, INT64_MAX, INT64_MIN, INT64_MIN, INT64_MIN};
  for (int64_t m = 0; m < n; m++)
    for (int k = 0; k < 3; k++) {
      if (cells[3 * m + k] - GHOST_CELLS < box[k]) box[k] = cells[3 * m + k] - GHOST_CELLS;
      if (cells[3 * m + k] + GHOST_CELLS > box[3 + k]) box[3 + k] = cells[3 * m + k] + GHOST_CELLS;
    }
  int64_t *boxes = crater_alloc((size_t)sp->ranks * 6 * sizeof(int64_t));
  MPI_Allgather(box, 6, MPI_INT64_T, boxes, 6, MPI_INT64_T, sp->comm);
  return boxes;
}

/* ---- the rearrangement at a full build ---- */

/* The rank whose range holds global index g. */
static int owner_of(const split *sp, int64_t g) {
  int lo = 0, hi = sp->ranks - 1;
  while (lo < hi) {
    int mid = (lo + hi + 1) / 2;
    if (sp->bounds[mid] <= g) lo = mid;
    else hi = mid - 1;
  }
  return lo;
}

/* Block-aligned ranges about equal in grains. */
static void cut_ranges(split *sp, int64_t total) {
  const int64_t B = CRATER_PARTICLE_BLOCK;
  sp->bounds[0] = 0, sp->bounds[sp->ranks] = total;
  for (int r = 1; r < sp->ranks; r++) {
    int64_t at = (total * r / sp->ranks + B / 2) / B * B;
    if (at < sp->bounds[r - 1]) at = sp->bounds[r - 1];
    sp->bounds[r] = at > total ? total : at;
  }
}

static int cmp_gidx(const void *a, const void *b) {
  int64_t x = row_gidx(*(char *const *)a), y = row_gidx(*(char *const *)b);
  return (x > y) - (x < y);
}

/* The arrays made again from rows, one a grain in any order: sorted by global index (rows
 * is sorted with them), the id map, the own range. */
static void arrays_from_rows(crater_state *state, split *sp, char **rows, int64_t n) {
  crater_domain *d = &state->domain;
  crater_particles *p = &state->particles;
  qsort(rows, (size_t)n, sizeof *rows, cmp_gidx);
  crater_particles_reserve(p, n > 0 ? n : 1);
  for (int64_t id = 0; id < p->next_id; id++) p->index_of_id[id] = -1;
  if (d->gidx_capacity < n) {
    d->gidx_capacity = 2 * n;
    d->gidx = crater_realloc(d->gidx, (size_t)d->gidx_capacity * sizeof(int64_t));
  }
  for (int64_t i = 0; i < n; i++) {
    grain_unpack(p, i, rows[i]);
    d->gidx[i] = row_gidx(rows[i]);
    p->index_of_id[p->id[i]] = i;
  }
  p->count = n;
  crater_particles_fit(p);
  own_range(sp, d, n);
}

/* The cell coordinates of cell `cell` of grid g. */
static void cell_coords_of(const crater_grid *g, int64_t cell, int64_t c[3]) {
  c[0] = cell % g->dims[0], c[1] = (cell / g->dims[0]) % g->dims[1], c[2] = cell / (g->dims[0] * g->dims[1]);
}

/* The cell coordinates of position x in grid g. */
static void cell_coords(const crater_grid *g, const double *x, int64_t c[3]) {
  cell_coords_of(g, crater_grid_cell_of(g, 1.0 / g->cell_size, x), c);
}

/* The hammer's contacts of the grains that move, to their new ranks (dest: each own grain's),
 * so that their history goes with them; the others stay. */
static void migrate_hammer_contacts(crater_state *state, split *sp, const int *dest) {
  crater_hammer *h = &state->hammer;
  const crater_domain *d = &state->domain;
  const crater_particles *p = &state->particles;
  if (!h->active) return; /* the same on every rank: all or none go on to the exchange */
  outbox out;
  outbox_open(&out, sp, sizeof(crater_hammer_contact));
  size_t kept = 0;
  for (int pass = 0; pass < 2; pass++) {
    for (size_t k = 0; k < h->contacts.count; k++) {
      const crater_hammer_contact *c = &h->contacts.data[k];
      int64_t i = p->index_of_id[c->particle_id];
      int to = i >= d->own_lo && i < d->own_hi ? dest[i - d->own_lo] : sp->rank;
      if (to == sp->rank) {
        if (pass == 1) h->contacts.data[kept++] = *c;
      } else if (pass == 0) {
        out.count[to]++;
      } else {
        memcpy(outbox_slot(&out, to), c, sizeof *c);
      }
    }
    if (pass == 0) outbox_room(&out, sp);
  }
  int64_t came = 0;
  char *in = outbox_send(&out, sp, &came, NULL);
  h->contacts.count = kept;
  crater_array_reserve(h->contacts, kept + (size_t)came);
  memcpy(h->contacts.data + kept, in, (size_t)came * sizeof(crater_hammer_contact));
  h->contacts.count = kept + (size_t)came;
  free(in);
}

static void op_rearrange(crater_state *state, const crater_model *model, int reorder) {
  crater_domain *d = &state->domain;
  split *sp = split_of(d);
  crater_particles *p = &state->particles;
  const int64_t lo = d->own_lo, hi = d->own_hi, own = hi - lo;
  const double t0 = MPI_Wtime();

  /* 1. the history of this rank's pairs, by their dense indices here */
  crater_history_capture(state);
  const crater_history *hs = &state->history;

  /* 2. the one-process order: reordered by cell, grains in a cell by their old index */
  const int64_t total = sum_of(sp, own);
  int64_t *next = crater_alloc((size_t)(own > 0 ? own : 1) * sizeof(int64_t));
  double rmax = 0.0;
  for (int64_t i = lo; i < hi; i++)
    if (p->radius[i] > rmax) rmax = p->radius[i];
  rmax = max_of(sp, rmax);
  double cell_size = 2.0 * rmax + model->skin;
  if (cell_size <= 0.0) cell_size = 1.0;
  crater_grid_shape shape = crater_grid_shape_of_bed(state, p->x, cell_size);
  crater_grid grid;
  memset(&grid, 0, sizeof grid);
  memcpy(grid.origin, shape.origin, sizeof grid.origin);
  memcpy(grid.dims, shape.dims, sizeof grid.dims);
  grid.cell_size = shape.cell_size;
  const int64_t ncells = grid.dims[0] * grid.dims[1] * grid.dims[2];
  if (reorder) {
    int64_t *count = crater_calloc((size_t)ncells, sizeof(int64_t));
    int64_t *all = crater_alloc((size_t)ncells * sizeof(int64_t));
    int64_t *below = crater_calloc((size_t)ncells, sizeof(int64_t));
    const double inv = 1.0 / grid.cell_size;
    for (int64_t i = lo; i < hi; i++) count[crater_grid_cell_of(&grid, inv, &p->x[3 * i])]++;
    MPI_Allreduce(count, all, (int)ncells, MPI_INT64_T, MPI_SUM, sp->comm);
    MPI_Exscan(count, below, (int)ncells, MPI_INT64_T, MPI_SUM, sp->comm);
    if (sp->rank == 0) memset(below, 0, (size_t)ncells * sizeof(int64_t));
    int64_t start = 0; /* all[c] becomes the first index of cell c */
    for (int64_t c = 0; c < ncells; c++) {
      int64_t n = all[c];
      all[c] = start + below[c];
      start += n;
    }
    for (int64_t i = lo; i < hi; i++) next[i - lo] = all[crater_grid_cell_of(&grid, inv, &p->x[3 * i])]++;
    free(count), free(all), free(below);
  } else {
    for (int64_t i = lo; i < hi; i++) next[i - lo] = d->gidx[i];
  }
  cut_ranges(sp, total);
  int *dest = crater_alloc((size_t)(own > 0 ? own : 1) * sizeof(int)); /* each own grain's new rank */
  for (int64_t i = lo; i < hi; i++) dest[i - lo] = owner_of(sp, next[i - lo]);

  /* 3. grains to their new ranks, with the history of their pairs: a rank sends a pair to
   * the new rank of each of its own grains in it, so every rank that will own one of the
   * two has it */
  outbox grains, pairs;
  outbox_open(&grains, sp, grain_row_size(p));
  outbox_open(&pairs, sp, pair_row_size(&hs->entry));
  const int64_t entries = hs->entry.count;
  for (int pass = 0; pass < 2; pass++) { /* count, then pack */
    for (int64_t i = lo; i < hi; i++) {
      int to = dest[i - lo];
      if (to == sp->rank) continue;
      if (pass == 0) grains.count[to]++;
      else grain_pack(p, i, next[i - lo], outbox_slot(&grains, to));
    }
    for (int side = 0; side < 2; side++)
      for (int64_t e = 0; e < entries; e++) {
        int64_t i = side ? hs->entry.b[e] : hs->entry.a[e];
        if (i < lo || i >= hi) continue;
        int to = dest[i - lo];
        if (to == sp->rank) continue;
        if (pass == 0) pairs.count[to]++;
        else pair_pack(&hs->entry, e, p->id[hs->entry.a[e]], p->id[hs->entry.b[e]], outbox_slot(&pairs, to));
      }
    if (pass == 0) outbox_room(&grains, sp), outbox_room(&pairs, sp);
  }
  int64_t came = 0, pairs_came = 0;
  char *arrived = outbox_send(&grains, sp, &came, NULL);
  char *pairs_arrived = outbox_send(&pairs, sp, &pairs_came, NULL);
  migrate_hammer_contacts(state, sp, dest);

  /* the rows this rank keeps, its own grains from now on */
  const size_t grow = grain_row_size(p);
  int64_t kept = 0;
  for (int64_t i = lo; i < hi; i++) kept += dest[i - lo] == sp->rank;
  char *stay = crater_alloc((size_t)(kept > 0 ? kept : 1) * grow);
  for (int64_t i = lo, m = 0; i < hi; i++)
    if (dest[i - lo] == sp->rank) grain_pack(p, i, next[i - lo], stay + (size_t)m++ * grow);
  /* the history this rank keeps: its pairs by id, before the arrays change */
  const size_t prow = pair_row_size(&hs->entry);
  char *kept_pairs = crater_alloc((size_t)(entries > 0 ? entries : 1) * prow);
  for (int64_t e = 0; e < entries; e++)
    pair_pack(&hs->entry, e, p->id[hs->entry.a[e]], p->id[hs->entry.b[e]], kept_pairs + (size_t)e * prow);
  free(next), free(dest);

  /* 4. the own grains in order, their cells, and the box of cells around them */
  int64_t nown = kept + came;
  char **own_rows = crater_alloc((size_t)(nown > 0 ? nown : 1) * sizeof(char *));
  for (int64_t m = 0; m < kept; m++) own_rows[m] = stay + (size_t)m * grow;
  for (int64_t m = 0; m < came; m++) own_rows[kept + m] = arrived + (size_t)m * grow;
  qsort(own_rows, (size_t)nown, sizeof *own_rows, cmp_gidx);
  /* where a row keeps x: after the global index and the fields before x (x is the first) */
  const size_t x_at = sizeof(int64_t);
  int64_t *cells = crater_alloc((size_t)(nown > 0 ? nown : 1) * 3 * sizeof(int64_t));
  for (int64_t m = 0; m < nown; m++) {
    double x[3];
    memcpy(x, own_rows[m] + x_at, sizeof x);
    cell_coords(&grid, x, &cells[3 * m]);
  }
  int64_t *boxes = gather_boxes(sp, cells, nown);

  /* 5. ghosts: every rank gets the own grains of the others inside its box, and they are what
   * it is sent after every integrate until the next build, in this order */
  outbox ghosts;
  outbox_open(&ghosts, sp, grow);
  int64_t sends = 0;
  for (int pass = 0; pass < 2; pass++) {
    for (int r = 0; r < sp->ranks; r++) {
      if (r == sp->rank) continue;
      for (int64_t m = 0; m < nown; m++) {
        if (!in_box(&boxes[6 * r], &cells[3 * m])) continue;
        if (pass == 0) {
          ghosts.count[r]++;
          continue;
        }
        sp->send_gidx[ghosts.fill[r]] = row_gidx(own_rows[m]);
        memcpy(outbox_slot(&ghosts, r), own_rows[m], grow);
      }
    }
    if (pass == 0) {
      outbox_room(&ghosts, sp);
      for (int r = 0; r < sp->ranks; r++)
        sp->send_count[r] = (int)ghosts.count[r], sp->send_displ[r] = (int)ghosts.fill[r], sends += ghosts.count[r];
      sp->send_gidx = crater_realloc(sp->send_gidx, (size_t)(sends > 0 ? sends : 1) * sizeof(int64_t));
    }
  }
  sp->send_total = sends;
  int64_t nghost = 0;
  int64_t *ghosts_from = crater_alloc((size_t)sp->ranks * sizeof(int64_t));
  char *ghost_rows = outbox_send(&ghosts, sp, &nghost, ghosts_from);

  /* 6. the new arrays: ghosts and own grains in global order */
  int64_t n = nown + nghost;
  char **rows = crater_alloc((size_t)(n > 0 ? n : 1) * sizeof(char *));
  for (int64_t m = 0; m < nown; m++) rows[m] = own_rows[m];
  for (int64_t m = 0; m < nghost; m++) rows[nown + m] = ghost_rows + (size_t)m * grow;
  arrays_from_rows(state, sp, rows, n);

  /* 7. where each rank's ghosts went */
  sp->recv_gidx = crater_realloc(sp->recv_gidx, (size_t)(nghost > 0 ? nghost : 1) * sizeof(int64_t));
  for (int64_t m = 0; m < nghost; m++) sp->recv_gidx[m] = row_gidx(ghost_rows + (size_t)m * grow);
  for (int r = 0, at = 0; r < sp->ranks; r++) {
    sp->recv_count[r] = (int)ghosts_from[r];
    sp->recv_displ[r] = at;
    at += (int)ghosts_from[r];
  }
  sp->recv_total = nghost;
  lists_room(sp);
  lists_reindex(sp, d, n);

  /* 8. the history the build reads: this rank's and what came, for the pairs it now holds */
  crater_pairs tmp;
  memset(&tmp, 0, sizeof tmp);
  tmp.held = state->pairs.held;
  int64_t rows_in = entries + pairs_came, used = 0;
  crater_pairs_reserve(&tmp, rows_in + 1);
  for (int64_t e = 0; e < rows_in; e++) {
    const char *row = e < entries ? kept_pairs + (size_t)e * prow : pairs_arrived + (size_t)(e - entries) * prow;
    int64_t ia, ib;
    memcpy(&ia, row, sizeof ia), memcpy(&ib, row + sizeof ia, sizeof ib);
    int64_t a = ia < p->next_id ? p->index_of_id[ia] : -1, b = ib < p->next_id ? p->index_of_id[ib] : -1;
    if (a < 0 || b < 0) continue;
    tmp.a[used] = (int32_t)a, tmp.b[used] = (int32_t)b;
    pair_unpack(&tmp, used, row);
    used++;
  }
  tmp.count = used;
  crater_pairs keep = state->pairs;
  state->pairs = tmp;
  crater_history_capture(state);
  tmp = state->pairs;
  state->pairs = keep;
  state->pairs.count = 0;
  crater_pairs_free(&tmp);

  free(stay), free(arrived), free(pairs_arrived), free(kept_pairs), free(own_rows), free(boxes), free(cells);
  free(ghosts_from), free(ghost_rows), free(rows);
  clock_add(&sp->stats.seconds_rearrange, &sp->stats.rearranges, t0);
}

/* ---- more ghosts before a local update ---- */

/* The grains a local update moves (they will be binned where they are now) and the others
 * where they were binned: the cell of each own grain for the ghost boxes. */
static void own_cells(const crater_state *state, const crater_grid *g, double limit, int64_t *cells) {
  const crater_domain *d = &state->domain;
  const crater_particles *p = &state->particles;
  for (int64_t i = d->own_lo; i < d->own_hi; i++) {
    const double *x = crater_drift2(p, i) > limit * limit ? &p->x[3 * i] : &p->x_build[3 * i];
    cell_coords(g, x, &cells[3 * (i - d->own_lo)]);
  }
}

static void op_widen(crater_state *state, const crater_model *model, double limit) {
  crater_domain *d = &state->domain;
  split *sp = split_of(d);
  crater_particles *p = &state->particles;
  const crater_grid *g = &state->grid;
  const int64_t nown = d->own_hi - d->own_lo;
  const double t0 = MPI_Wtime();
  (void)model;
  int64_t *cells = crater_alloc((size_t)(nown > 0 ? nown : 1) * 3 * sizeof(int64_t));
  own_cells(state, g, limit, cells);
  int64_t *boxes = gather_boxes(sp, cells, nown);

  /* the own grains newly inside another rank's box, rank by rank, appended to what it is
   * sent; a ghost, once sent, stays until the next full build (the one-process list keeps
   * its pairs until then) */
  unsigned char *sent = crater_alloc((size_t)(nown > 0 ? nown : 1));
  CRATER_ARRAY(int64_t) added = {0}; /* own indices (from own_lo), grouped by rank */
  outbox fresh;
  outbox_open(&fresh, sp, grain_row_size(p));
  for (int r = 0; r < sp->ranks; r++) {
    if (r == sp->rank) continue;
    memset(sent, 0, (size_t)(nown > 0 ? nown : 1));
    for (int q = sp->send_displ[r]; q < sp->send_displ[r] + sp->send_count[r]; q++)
      sent[index_of_gidx(d, p->count, sp->send_gidx[q]) - d->own_lo] = 1;
    for (int64_t m = 0; m < nown; m++)
      if (!sent[m] && in_box(&boxes[6 * r], &cells[3 * m])) {
        crater_array_push(added, m);
        fresh.count[r]++;
      }
  }
  outbox_room(&fresh, sp);
  int64_t sends = sp->send_total + (int64_t)added.count, at = 0;
  int64_t *send_gidx = crater_alloc((size_t)(sends > 0 ? sends : 1) * sizeof(int64_t));
  for (int r = 0, q = 0; r < sp->ranks; r++) {
    int first = (int)at;
    for (int o = sp->send_displ[r]; o < sp->send_displ[r] + sp->send_count[r]; o++) send_gidx[at++] = sp->send_gidx[o];
    for (int64_t k = 0; k < fresh.count[r]; k++, q++) {
      int64_t i = d->own_lo + added.data[q];
      send_gidx[at++] = d->gidx[i];
      grain_pack(p, i, d->gidx[i], outbox_slot(&fresh, r));
    }
    sp->send_displ[r] = first;
    sp->send_count[r] = (int)(at - first);
  }
  crater_array_free(added);
  free(sp->send_gidx);
  sp->send_gidx = send_gidx;
  sp->send_total = sends;
  int64_t came = 0;
  int64_t *from = crater_alloc((size_t)sp->ranks * sizeof(int64_t));
  char *rows_in = outbox_send(&fresh, sp, &came, from);

  /* the new receive lists likewise: each rank's old ghosts, then its new ones */
  const size_t grow = grain_row_size(p);
  int64_t recvs = sp->recv_total + came;
  int64_t *recv_gidx = crater_alloc((size_t)(recvs > 0 ? recvs : 1) * sizeof(int64_t));
  at = 0;
  for (int r = 0, in = 0; r < sp->ranks; r++) {
    int first = (int)at;
    for (int q = sp->recv_displ[r]; q < sp->recv_displ[r] + sp->recv_count[r]; q++) recv_gidx[at++] = sp->recv_gidx[q];
    for (int64_t m = 0; m < from[r]; m++) recv_gidx[at++] = row_gidx(rows_in + (size_t)(in++) * grow);
    sp->recv_displ[r] = first;
    sp->recv_count[r] = (int)(at - first);
  }
  free(sp->recv_gidx);
  sp->recv_gidx = recv_gidx;
  sp->recv_total = recvs;

  /* the arrays with the new ghosts in their places, and the pair list's indices after them */
  if (came > 0) {
    int64_t n = p->count, total = n + came;
    char *old_rows = crater_alloc((size_t)(n > 0 ? n : 1) * grow);
    for (int64_t i = 0; i < n; i++) grain_pack(p, i, d->gidx[i], old_rows + (size_t)i * grow);
    char **rows = crater_alloc((size_t)total * sizeof(char *));
    for (int64_t i = 0; i < n; i++) rows[i] = old_rows + (size_t)i * grow;
    for (int64_t m = 0; m < came; m++) rows[n + m] = rows_in + (size_t)m * grow;
    arrays_from_rows(state, sp, rows, total);
    int64_t *moved_to = crater_alloc((size_t)(n > 0 ? n : 1) * sizeof(int64_t));
    for (int64_t i = 0; i < total; i++)
      if (rows[i] >= old_rows && rows[i] < old_rows + (size_t)n * grow) moved_to[(rows[i] - old_rows) / (ptrdiff_t)grow] = i;
    crater_pairs *pr = &state->pairs;
    for (int64_t k = 0; k < pr->count; k++) {
      pr->a[k] = (int32_t)moved_to[pr->a[k]];
      pr->b[k] = (int32_t)moved_to[pr->b[k]];
    }
    pr->version++;
    /* the grid binned as it was, the new ghosts where they were binned */
    crater_grid_shape shape;
    memcpy(shape.origin, g->origin, sizeof shape.origin);
    memcpy(shape.dims, g->dims, sizeof shape.dims);
    shape.cell_size = g->cell_size;
    crater_grid_bin_shaped(state, p->x_build, &shape);
    free(old_rows), free(rows), free(moved_to);
  }
  lists_room(sp);
  lists_reindex(sp, d, p->count);
  free(cells), free(boxes), free(sent), free(from), free(rows_in);
  clock_add(&sp->stats.seconds_widen, &sp->stats.widens, t0);
}

/* ---- the ghosts after every integrate ---- */

/* What a ghost's update carries (what: CRATER_GHOSTS_*, state.h), in 8-byte words: x, v and w;
 * the kicks' epochs and moments, which a ghost's mean motion reads (multi-rate sub-steps); its
 * level and kickable flag (when the levels are made). */
static int ghost_words(unsigned what) {
  return (what & CRATER_GHOSTS_MOTION ? MOTION : 0) + (what & CRATER_GHOSTS_KICKS ? 7 * CRATER_MAX_LEVELS : 0) +
         (what & CRATER_GHOSTS_LEVELS ? 1 : 0);
}

static void ghost_pack(const crater_particles *p, int64_t i, unsigned what, double *m) {
  if (what & CRATER_GHOSTS_MOTION) {
    memcpy(m, &p->x[3 * i], 3 * sizeof(double));
    memcpy(m + 3, &p->v[3 * i], 3 * sizeof(double));
    memcpy(m + 6, &p->w[3 * i], 3 * sizeof(double));
    m += MOTION;
  }
  if (what & CRATER_GHOSTS_KICKS) {
    memcpy(m, &p->kick_epoch[CRATER_MAX_LEVELS * i], CRATER_MAX_LEVELS * sizeof(int64_t));
    memcpy(m + CRATER_MAX_LEVELS, &p->kick_moment[6 * CRATER_MAX_LEVELS * i], 6 * CRATER_MAX_LEVELS * sizeof(double));
    m += 7 * CRATER_MAX_LEVELS;
  }
  if (what & CRATER_GHOSTS_LEVELS) {
    unsigned char *b = (unsigned char *)m;
    memset(b, 0, sizeof(double));
    b[0] = p->level[i], b[1] = p->kickable[i];
  }
}

static void ghost_unpack(crater_particles *p, int64_t i, unsigned what, const double *m) {
  if (what & CRATER_GHOSTS_MOTION) {
    memcpy(&p->x[3 * i], m, 3 * sizeof(double));
    memcpy(&p->v[3 * i], m + 3, 3 * sizeof(double));
    memcpy(&p->w[3 * i], m + 6, 3 * sizeof(double));
    m += MOTION;
  }
  if (what & CRATER_GHOSTS_KICKS) {
    memcpy(&p->kick_epoch[CRATER_MAX_LEVELS * i], m, CRATER_MAX_LEVELS * sizeof(int64_t));
    memcpy(&p->kick_moment[6 * CRATER_MAX_LEVELS * i], m + CRATER_MAX_LEVELS, 6 * CRATER_MAX_LEVELS * sizeof(double));
    m += 7 * CRATER_MAX_LEVELS;
  }
  if (what & CRATER_GHOSTS_LEVELS) {
    const unsigned char *b = (const unsigned char *)m;
    p->level[i] = b[0], p->kickable[i] = b[1];
  }
}

static void op_ghosts(crater_state *state, unsigned what) {
  crater_domain *d = &state->domain;
  split *sp = split_of(d);
  crater_particles *p = &state->particles;
  const double t0 = MPI_Wtime();
  const int words = ghost_words(what);
  if (words > sp->ghost_words) { /* room for the widest update asked for so far */
    sp->ghost_words = words;
    lists_room(sp);
  }
  for (int64_t q = 0; q < sp->send_total; q++) ghost_pack(p, sp->send_index[q], what, &sp->send_motion[words * q]);
  const int bytes = words * (int)sizeof(double); /* sent as bytes: the epochs are integers */
  for (int r = 0; r < sp->ranks; r++) {
    sp->bytes_out[r] = sp->send_count[r] * bytes, sp->displ_out[r] = sp->send_displ[r] * bytes;
    sp->bytes_in[r] = sp->recv_count[r] * bytes, sp->displ_in[r] = sp->recv_displ[r] * bytes;
  }
  MPI_Alltoallv(sp->send_motion, sp->bytes_out, sp->displ_out, MPI_BYTE, sp->recv_motion, sp->bytes_in,
                sp->displ_in, MPI_BYTE, sp->comm);
  for (int64_t q = 0; q < sp->recv_total; q++) ghost_unpack(p, sp->recv_index[q], what, &sp->recv_motion[words * q]);
  sp->stats.ghost_bytes_sent += sp->send_total * (int64_t)bytes;
  clock_add(&sp->stats.seconds_ghosts, &sp->stats.exchanges, t0);
}

/* ---- rows from every rank ---- */

static void *op_gather(const crater_domain *d, const void *rows, int64_t count, size_t row_size, int64_t *total) {
  split *sp = split_of(d);
  const double t0 = MPI_Wtime();
  int mine = (int)((size_t)count * row_size), all = 0;
  MPI_Allgather(&mine, 1, MPI_INT, sp->bytes_in, 1, MPI_INT, sp->comm);
  for (int r = 0; r < sp->ranks; r++) sp->displ_in[r] = all, all += sp->bytes_in[r];
  if (all > sp->rows_capacity) { /* kept from step to step: the hammer gathers every step */
    sp->rows_capacity = 2 * (int64_t)all;
    sp->rows = crater_realloc(sp->rows, (size_t)sp->rows_capacity);
  }
  char *every = sp->rows;
  MPI_Allgatherv(rows, mine, MPI_BYTE, every, sp->bytes_in, sp->displ_in, MPI_BYTE, sp->comm);
  *total = (int64_t)((size_t)all / row_size);
  clock_add(&sp->stats.seconds_reduce, &sp->stats.reductions, t0);
  return every;
}

/* The chain of a serial sum: ranks add their parts in rank order, which is the one-process
 * order; R - 1 messages in a row and a broadcast, for sums made once in many steps. */
static void op_chain(const crater_domain *d, double *sums, int n, int phase) {
  split *sp = split_of(d);
  const double t0 = MPI_Wtime();
  if (phase == 0) {
    if (sp->rank > 0) MPI_Recv(sums, n, MPI_DOUBLE, sp->rank - 1, 0, sp->comm, MPI_STATUS_IGNORE);
  } else {
    if (sp->rank + 1 < sp->ranks) MPI_Send(sums, n, MPI_DOUBLE, sp->rank + 1, 0, sp->comm);
    MPI_Bcast(sums, n, MPI_DOUBLE, sp->ranks - 1, sp->comm);
  }
  clock_add(&sp->stats.seconds_reduce, &sp->stats.reductions, t0);
}

static const crater_domain_ops split_ops = {op_max,       op_min,   op_sum,    op_block_totals,
                                            op_rearrange, op_widen, op_ghosts, op_gather, op_chain};

/* ---- begin, gather, end ---- */

/* Marks (1) the grains of other ranks that rank q needs as ghosts: those in its box, and the
 * partners of its own grains in the pair list. */
static void mark_ghosts_of(const crater_state *state, const int *owner, const int64_t *coords, const int64_t *box,
                           int q, unsigned char *need) {
  const crater_pairs *pr = &state->pairs;
  const int64_t n = state->particles.count;
  for (int64_t i = 0; i < n; i++) need[i] = owner[i] != q && in_box(box, &coords[3 * i]);
  for (int64_t k = 0; k < pr->count; k++) {
    int64_t a = pr->a[k], b = pr->b[k];
    if (owner[a] == q && owner[b] != q) need[b] = 1;
    if (owner[b] == q && owner[a] != q) need[a] = 1;
  }
}

/* A bed whose pair list is loaded (a settled bed from the cache, a checkpoint) and held whole
 * by every rank, as one process holds it: each rank keeps its part without a build, so the
 * steps go on from the loaded list as one process's do. The ranges are cut in the loaded
 * order (the last reorder's, up to how far grains have moved since). A rank keeps its own
 * grains and, as ghosts, the other ranks' grains in its box of cells (its own grains' cells
 * where the last build binned them, widened by GHOST_CELLS, as a build's ghosts are) and
 * every partner of its own grains' pairs; its pairs are the loaded list's with an own grain,
 * in their order, and its hammer contacts those of its own grains. Every rank holds the whole,
 * so each works out what every other rank needs without a message. */
static void hand_out_loaded(crater_state *state, const crater_model *model, split *sp) {
  crater_domain *d = &state->domain;
  crater_particles *p = &state->particles;
  crater_pairs *pr = &state->pairs;
  const crater_grid *g = &state->grid;
  const int64_t n = p->count;
  const int me = sp->rank;
  cut_ranges(sp, n);
  int *owner = crater_alloc((size_t)(n > 0 ? n : 1) * sizeof(int));
  int64_t *coords = crater_alloc((size_t)(n > 0 ? n : 1) * 3 * sizeof(int64_t));
  int64_t *boxes = crater_alloc((size_t)sp->ranks * 6 * sizeof(int64_t));
  for (int r = 0; r < sp->ranks; r++)
    for (int k = 0; k < 3; k++) boxes[6 * r + k] = INT64_MAX, boxes[6 * r + 3 + k] = INT64_MIN;
  for (int64_t i = 0; i < n; i++) {
    owner[i] = owner_of(sp, i);
    cell_coords_of(g, g->cell_of[i], &coords[3 * i]);
    int64_t *b = &boxes[6 * owner[i]];
    for (int k = 0; k < 3; k++) {
      if (coords[3 * i + k] - GHOST_CELLS < b[k]) b[k] = coords[3 * i + k] - GHOST_CELLS;
      if (coords[3 * i + k] + GHOST_CELLS > b[3 + k]) b[3 + k] = coords[3 * i + k] + GHOST_CELLS;
    }
  }

  /* what this rank is sent (its ghosts, grouped by owner in dense order) and sends (its own
   * grains each other rank needs, in dense order) after every integrate */
  unsigned char *need = crater_alloc((size_t)(n > 0 ? n : 1));
  unsigned char *keep = crater_calloc((size_t)(n > 0 ? n : 1), 1);
  mark_ghosts_of(state, owner, coords, &boxes[6 * me], me, need);
  int64_t recvs = 0;
  for (int r = 0; r < sp->ranks; r++) sp->recv_count[r] = 0;
  for (int64_t i = 0; i < n; i++) {
    keep[i] = owner[i] == me || need[i];
    if (owner[i] != me && need[i]) sp->recv_count[owner[i]]++, recvs++;
  }
  sp->recv_gidx = crater_realloc(sp->recv_gidx, (size_t)(recvs > 0 ? recvs : 1) * sizeof(int64_t));
  for (int r = 0, at = 0; r < sp->ranks; r++) {
    sp->recv_displ[r] = at;
    for (int64_t i = sp->bounds[r]; i < sp->bounds[r + 1]; i++)
      if (r != me && need[i]) sp->recv_gidx[at++] = i;
  }
  sp->recv_total = recvs;
  CRATER_ARRAY(int64_t) sends = {0};
  for (int r = 0; r < sp->ranks; r++) {
    sp->send_displ[r] = (int)sends.count;
    if (r != me) {
      mark_ghosts_of(state, owner, coords, &boxes[6 * r], r, need);
      for (int64_t i = sp->bounds[me]; i < sp->bounds[me + 1]; i++)
        if (need[i]) crater_array_push(sends, i);
    }
    sp->send_count[r] = (int)((int64_t)sends.count - sp->send_displ[r]);
  }
  free(sp->send_gidx);
  sp->send_gidx = crater_alloc((sends.count > 0 ? sends.count : 1) * sizeof(int64_t));
  if (sends.count) memcpy(sp->send_gidx, sends.data, sends.count * sizeof(int64_t));
  sp->send_total = (int64_t)sends.count;
  crater_array_free(sends);

  /* the pairs with an own grain, in order, by the ids of their grains */
  const size_t prow = pair_row_size(pr);
  int64_t npairs = 0;
  for (int64_t k = 0; k < pr->count; k++) npairs += owner[pr->a[k]] == me || owner[pr->b[k]] == me;
  char *pair_rows = crater_alloc((size_t)(npairs > 0 ? npairs : 1) * prow);
  for (int64_t k = 0, m = 0; k < pr->count; k++)
    if (owner[pr->a[k]] == me || owner[pr->b[k]] == me)
      pair_pack(pr, k, p->id[pr->a[k]], p->id[pr->b[k]], pair_rows + (size_t)m++ * prow);

  /* the arrays: the grains kept, in global order */
  const size_t grow = grain_row_size(p);
  int64_t nkeep = 0;
  for (int64_t i = 0; i < n; i++) nkeep += keep[i];
  char *grain_rows = crater_alloc((size_t)(nkeep > 0 ? nkeep : 1) * grow);
  char **rows = crater_alloc((size_t)(nkeep > 0 ? nkeep : 1) * sizeof(char *));
  for (int64_t i = 0, m = 0; i < n; i++)
    if (keep[i]) rows[m] = grain_rows + (size_t)m * grow, grain_pack(p, i, i, rows[m]), m++;
  crater_grid_shape shape;
  memcpy(shape.origin, g->origin, sizeof shape.origin);
  memcpy(shape.dims, g->dims, sizeof shape.dims);
  shape.cell_size = g->cell_size;
  arrays_from_rows(state, sp, rows, nkeep);
  pr->count = 0;
  crater_pairs_reserve(pr, npairs > 0 ? npairs : 1);
  for (int64_t k = 0; k < npairs; k++) {
    const char *row = pair_rows + (size_t)k * prow;
    int64_t ia, ib;
    memcpy(&ia, row, sizeof ia), memcpy(&ib, row + sizeof ia, sizeof ib);
    pr->a[k] = (int32_t)p->index_of_id[ia], pr->b[k] = (int32_t)p->index_of_id[ib];
    pair_unpack(pr, k, row);
  }
  pr->count = npairs;
  crater_hammer *h = &state->hammer;
  size_t kept = 0;
  for (size_t k = 0; k < h->contacts.count; k++) {
    int64_t i = p->index_of_id[h->contacts.data[k].particle_id];
    if (i >= d->own_lo && i < d->own_hi) h->contacts.data[kept++] = h->contacts.data[k];
  }
  h->contacts.count = kept;
  lists_room(sp);
  lists_reindex(sp, d, p->count);
  /* the grid of the whole, binned where the last build put the grains (the hammer's contact
   * keys and local updates read it); what is made from the pair list, made again */
  crater_grid_bin_shaped(state, p->x_build, &shape);
  crater_relax_scan(state, model);
  pr->version++;
  free(owner), free(coords), free(boxes), free(need), free(keep), free(pair_rows), free(grain_rows), free(rows);
}

void crater_split_begin(crater_state *state, const crater_model *model, MPI_Comm comm) {
  split *sp = crater_calloc(1, sizeof *sp);
  sp->comm = comm;
  MPI_Comm_rank(comm, &sp->rank);
  MPI_Comm_size(comm, &sp->ranks);
  size_t r = (size_t)sp->ranks;
  sp->bounds = crater_calloc(r + 1, sizeof(int64_t));
  int **counts[] = {&sp->send_count, &sp->recv_count, &sp->send_displ, &sp->recv_displ,
                    &sp->bytes_out, &sp->bytes_in, &sp->displ_out, &sp->displ_in};
  for (size_t k = 0; k < sizeof counts / sizeof counts[0]; k++) *counts[k] = crater_calloc(r, sizeof(int));
  crater_domain *d = &state->domain;
  crater_particles *p = &state->particles;
  d->ops = &split_ops;
  d->comm = sp;
  if (!state->need_rebuild) {
    d->gidx_capacity = p->count > 0 ? p->count : 1;
    d->gidx = crater_alloc((size_t)d->gidx_capacity * sizeof(int64_t));
    hand_out_loaded(state, model, sp);
    return;
  }
  /* a bed to be built: rank 0 holds it until the first build hands it out */
  if (sp->rank != 0) {
    for (int64_t i = 0; i < p->count; i++) p->index_of_id[p->id[i]] = -1;
    p->count = 0;
    state->pairs.count = 0;
    state->hammer.contacts.count = 0;
  }
  d->gidx_capacity = p->count > 0 ? p->count : 1;
  d->gidx = crater_alloc((size_t)d->gidx_capacity * sizeof(int64_t));
  for (int64_t i = 0; i < p->count; i++) d->gidx[i] = i;
  d->own_lo = 0, d->own_hi = p->count, d->shift = 0;
}

/* A hammer contact with the key of the one-process order of the contact list (pebble, the
 * grain's cell at the search, its global index). */
typedef struct keyed_contact {
  int64_t key[3]; /* first: crater_hammer_key_order sorts by it */
  crater_hammer_contact contact;
} keyed_contact;

/* The hammer on rank 0's whole (every rank's with everyone set): rank 0's (every rank holds
 * the same), with every rank's contacts in the one-process order. Collective. */
static void gather_hammer(const crater_state *state, crater_state *whole, int everyone) {
  const crater_domain *d = &state->domain;
  split *sp = split_of(d);
  const crater_hammer *h = &state->hammer;
  const crater_particles *p = &state->particles;
  int64_t mine = (int64_t)h->contacts.count, total = 0;
  keyed_contact *rows = crater_alloc((size_t)(mine > 0 ? mine : 1) * sizeof *rows);
  for (int64_t k = 0; k < mine; k++) {
    const crater_hammer_contact *c = &h->contacts.data[k];
    int64_t i = p->index_of_id[c->particle_id];
    memset(&rows[k], 0, sizeof rows[k]);
    crater_hammer_key(state, c->pebble, i, rows[k].key);
    rows[k].contact = *c;
  }
  keyed_contact *every = op_gather(d, rows, mine, sizeof *rows, &total);
  free(rows);
  if (sp->rank == 0 || everyone) {
    qsort(every, (size_t)total, sizeof *every, crater_hammer_key_order);
    crater_hammer *wh = &whole->hammer;
    crater_hammer_contact_list contacts = wh->contacts, prev = wh->contacts_prev;
    double *pebble_x = wh->pebble_x, *wall_shear = wh->wall_shear, *wall_dmax = wh->wall_dmax;
    const int64_t pebbles = state->hammer_pebbles;
    if (pebbles > 0 && whole->hammer_pebbles != pebbles) {
      pebble_x = crater_realloc(pebble_x, (size_t)pebbles * 3 * sizeof(double));
      wall_shear = crater_realloc(wall_shear, (size_t)pebbles * 6 * sizeof(double));
      wall_dmax = crater_realloc(wall_dmax, (size_t)pebbles * 2 * sizeof(double));
    }
    /* the scalars as they are; the arrays whole's own */
    memcpy(wh->x, h->x, sizeof wh->x), memcpy(wh->v, h->v, sizeof wh->v), memcpy(wh->w, h->w, sizeof wh->w);
    memcpy(wh->q, h->q, sizeof wh->q), memcpy(wh->angular_momentum, h->angular_momentum, sizeof wh->angular_momentum);
    memcpy(wh->f, h->f, sizeof wh->f), memcpy(wh->t, h->t, sizeof wh->t);
    wh->particle_force_z = h->particle_force_z, wh->elastic = h->elastic, wh->active = h->active;
    wh->pebble_x = pebble_x, wh->wall_shear = wall_shear, wh->wall_dmax = wall_dmax;
    whole->hammer_pebbles = pebbles;
    if (pebbles > 0 && h->pebble_x) {
      memcpy(pebble_x, h->pebble_x, (size_t)pebbles * 3 * sizeof(double));
      memcpy(wall_shear, h->wall_shear, (size_t)pebbles * 6 * sizeof(double));
      memcpy(wall_dmax, h->wall_dmax, (size_t)pebbles * 2 * sizeof(double));
    }
    contacts.count = 0;
    crater_array_reserve(contacts, (size_t)total + 1);
    for (int64_t k = 0; k < total; k++) contacts.data[contacts.count++] = every[k].contact;
    wh->contacts = contacts, wh->contacts_prev = prev;
  }
}

/* The whole bed on rank 0, or with everyone set on every rank. Collective. */
static void gather_whole(const crater_state *state, crater_state *whole, int everyone) {
  const crater_domain *d = &state->domain;
  split *sp = split_of(d);
  const crater_particles *p = &state->particles;
  const crater_pairs *pr = &state->pairs;
  const size_t grow = grain_row_size(p), prow = pair_row_size(pr);
  int64_t nown = d->own_hi - d->own_lo, npairs = 0;
  for (int64_t k = 0; k < pr->count; k++) {
    int64_t low = crater_pair_lo(pr, k);
    npairs += low >= d->own_lo && low < d->own_hi;
  }
  char *g = crater_alloc((size_t)(nown > 0 ? nown : 1) * grow), *q = crater_alloc((size_t)(npairs > 0 ? npairs : 1) * prow);
  for (int64_t i = d->own_lo; i < d->own_hi; i++) grain_pack(p, i, d->gidx[i], g + (size_t)(i - d->own_lo) * grow);
  for (int64_t k = 0, m = 0; k < pr->count; k++) {
    int64_t low = crater_pair_lo(pr, k);
    if (low < d->own_lo || low >= d->own_hi) continue;
    pair_pack(pr, k, d->gidx[pr->a[k]], d->gidx[pr->b[k]], q + (size_t)m++ * prow);
  }
  int mine[2] = {(int)((size_t)nown * grow), (int)((size_t)npairs * prow)};
  int *sizes = crater_alloc((size_t)sp->ranks * 2 * sizeof(int)), *gs = sp->bytes_in, *gd = sp->displ_in;
  const int receives = sp->rank == 0 || everyone;
  if (everyone) MPI_Allgather(mine, 2, MPI_INT, sizes, 2, MPI_INT, sp->comm);
  else MPI_Gather(mine, 2, MPI_INT, sizes, 2, MPI_INT, 0, sp->comm);
  int64_t gtotal = 0, ptotal = 0;
  if (receives)
    for (int r = 0; r < sp->ranks; r++) gtotal += sizes[2 * r], ptotal += sizes[2 * r + 1];
  char *all_g = crater_alloc((size_t)(gtotal > 0 ? gtotal : 1)), *all_p = crater_alloc((size_t)(ptotal > 0 ? ptotal : 1));
  for (int pass = 0; pass < 2; pass++) {
    if (receives)
      for (int r = 0, at = 0; r < sp->ranks; r++) gs[r] = sizes[2 * r + pass], gd[r] = at, at += gs[r];
    if (everyone)
      MPI_Allgatherv(pass ? q : g, mine[pass], MPI_BYTE, pass ? all_p : all_g, gs, gd, MPI_BYTE, sp->comm);
    else
      MPI_Gatherv(pass ? q : g, mine[pass], MPI_BYTE, pass ? all_p : all_g, gs, gd, MPI_BYTE, 0, sp->comm);
  }
  if (receives) {
    crater_particles *wp = &whole->particles;
    int64_t n = gtotal / (int64_t)grow, np = ptotal / (int64_t)prow;
    wp->held = p->held;
    crater_particles_reserve(wp, n > 0 ? n : 1);
    wp->count = n;
    for (int64_t i = 0; i < n; i++) grain_unpack(wp, i, all_g + (size_t)i * grow);
    crater_pairs *wr = &whole->pairs;
    wr->held = pr->held;
    crater_pairs_reserve(wr, np > 0 ? np : 1);
    wr->count = np;
    for (int64_t k = 0; k < np; k++) {
      const char *row = all_p + (size_t)k * prow;
      int64_t a, b;
      memcpy(&a, row, sizeof a), memcpy(&b, row + sizeof a, sizeof b);
      wr->a[k] = (int32_t)a, wr->b[k] = (int32_t)b;
      pair_unpack(wr, k, row);
    }
    whole->time = state->time, whole->step = state->step, whole->dt = state->dt;
    whole->energy = state->energy;
    whole->max_radius = state->max_radius;
    /* what a state file holds besides: the same on every rank */
    whole->max_drift2 = state->max_drift2, whole->need_rebuild = state->need_rebuild;
    whole->energy_started = state->energy_started, whole->profile.rebuilds = state->profile.rebuilds;
    memcpy(whole->step_energy, state->step_energy, sizeof whole->step_energy);
    if (wp->id_capacity < p->next_id) {
      wp->id_capacity = p->next_id;
      wp->index_of_id = crater_realloc(wp->index_of_id, (size_t)(p->next_id > 0 ? p->next_id : 1) * sizeof(int64_t));
    }
    wp->next_id = p->next_id;
    for (int64_t id = 0; id < wp->next_id; id++) wp->index_of_id[id] = -1;
    for (int64_t i = 0; i < n; i++) wp->index_of_id[wp->id[i]] = i;
  }
  free(g), free(q), free(sizes), free(all_g), free(all_p);
  gather_hammer(state, whole, everyone);
}

void crater_split_gather(const crater_state *state, crater_state *whole) { gather_whole(state, whole, 0); }

/* ---- breakage ---- */

int64_t crater_split_breakage_check(crater_state *state, const crater_model *model) {
  const crater_strength_model *st = &model->strength;
  if (!st->enabled) return 0;
  split *sp = split_of(&state->domain);
  const crater_particles *p = &state->particles;
  /* a grain's criticality is its largest contact's, so its own rank finds the one-process value */
  double *criticality = crater_alloc((size_t)(p->count > 0 ? p->count : 1) * sizeof(double));
  crater_particle_measures(state, model, NULL, criticality);
  int64_t failing = 0;
  for (int64_t i = state->domain.own_lo; i < state->domain.own_hi; i++)
    failing += 2.0 * p->radius[i] >= st->breakable_diameter && criticality[i] >= 1.0;
  free(criticality);
  if (sum_of(sp, failing) == 0) return 0;
  /* every rank breaks the whole bed as one process does, then it is split again: rank 0
   * holds it until the next step's build (breakage asks for one) hands it out */
  MPI_Comm comm = sp->comm;
  crater_split_join(state, model);
  int64_t broken = crater_breakage_check(state, model, NULL);
  crater_split_begin(state, model, comm);
  return broken;
}

void crater_split_join(crater_state *state, const crater_model *model) {
  crater_state whole;
  crater_state_init(&whole);
  gather_whole(state, &whole, 1);
  crater_neighbor_restore(&whole, model); /* what a loaded state makes from the rest */
  /* what a state file does not hold */
  whole.profile = state->profile;
  whole.guard_dt_start = state->guard_dt_start;
  whole.outside = state->outside;
  memcpy(whole.warning, state->warning, sizeof whole.warning);
  crater_split_end(state);
  crater_state_free(state);
  *state = whole;
}

void crater_split_stats_get(const crater_state *state, crater_split_stats *out) {
  const crater_domain *d = &state->domain;
  const split *sp = split_of(d);
  *out = sp->stats;
  out->own = d->own_hi - d->own_lo;
  out->ghosts = state->particles.count - out->own;
  out->ghosts_sent = sp->send_total;
  out->neighbours = 0;
  for (int r = 0; r < sp->ranks; r++) out->neighbours += sp->send_count[r] > 0;
}

void crater_split_stats_reset(crater_state *state) {
  split *sp = split_of(&state->domain);
  memset(&sp->stats, 0, sizeof sp->stats);
}

/* ---- the hammer between blows: what reads the whole bed, on rank 0 ---- */

double crater_split_hammer_place(crater_state *state, const crater_model *model, double x, double y, double gap,
                                 double v0) {
  split *sp = split_of(&state->domain);
  crater_state whole;
  crater_state_init(&whole);
  crater_split_gather(state, &whole);
  double zc = 0.0;
  if (sp->rank == 0) zc = crater_hammer_standing_height(&whole, model, x, y);
  MPI_Bcast(&zc, 1, MPI_DOUBLE, 0, sp->comm);
  crater_state_free(&whole);
  return crater_hammer_place_at(state, model, x, y, zc, gap, v0);
}

void crater_split_hammer_footprint(const crater_state *state, const crater_model *model, double x, double y,
                                   crater_footprint *out) {
  split *sp = split_of(&state->domain);
  crater_state whole;
  crater_state_init(&whole);
  crater_split_gather(state, &whole);
  double got[2] = {0.0, 0.0};
  if (sp->rank == 0) {
    crater_hammer_footprint(&whole, model, x, y, out);
    got[0] = out->floor, got[1] = (double)out->in_flight;
  }
  MPI_Bcast(got, 2, MPI_DOUBLE, 0, sp->comm);
  out->floor = got[0], out->in_flight = (int64_t)got[1];
  crater_state_free(&whole);
}

void crater_split_end(crater_state *state) {
  crater_domain *d = &state->domain;
  split *sp = split_of(d);
  if (!sp) return;
  free(sp->bounds), free(sp->send_count), free(sp->recv_count), free(sp->send_displ), free(sp->recv_displ);
  free(sp->send_index), free(sp->recv_index), free(sp->send_motion), free(sp->recv_motion);
  free(sp->send_gidx), free(sp->recv_gidx), free(sp->every), free(sp->rows);
  free(sp->bytes_out), free(sp->bytes_in), free(sp->displ_out), free(sp->displ_in);
  free(sp);
  free(d->gidx);
  memset(d, 0, sizeof *d);
}
