#include "sim/psd.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static int in_region(const crater_particles *p, int64_t i, const crater_region *r) {
  const double *x = &p->x[3 * i];
  return x[0] * x[0] + x[1] * x[1] <= r->radius * r->radius && x[2] <= r->z_top && x[2] >= r->z_top - r->height;
}

typedef struct sized { double d, m; } sized;

static int cmp_sized(const void *a, const void *b) {
  double x = ((const sized *)a)->d, y = ((const sized *)b)->d;
  return x < y ? -1 : x > y;
}

int crater_psd(const crater_state *state, const crater_region *region, int max, double *diameter, double *passing) {
  const crater_particles *p = &state->particles;
  sized *list = crater_alloc((size_t)(p->count > 0 ? p->count : 1) * sizeof *list);
  int64_t n = 0;
  double total = 0.0;
  for (int64_t i = 0; i < p->count; i++)
    if (in_region(p, i, region)) {
      list[n].d = 2.0 * p->radius[i];
      list[n].m = p->mass[i];
      total += list[n++].m;
    }
  qsort(list, (size_t)n, sizeof *list, cmp_sized);
  /* one point per distinct diameter (fragments of one generation share theirs), kept in place
   * at the front of list */
  int64_t points = 0;
  double below = 0.0;
  for (int64_t k = 0; k < n; k++) {
    below += list[k].m;
    int last_of_size = k + 1 == n || list[k + 1].d > list[k].d * (1.0 + 1e-9);
    if (!last_of_size) continue;
    list[points].d = list[k].d;
    list[points++].m = below / total;
  }
  /* a graded bed has a size per grain: then max of the points, evenly spread over them, the
   * smallest and the largest (100 %) among them */
  int out = points <= max ? (int)points : max;
  for (int k = 0; k < out; k++) {
    int64_t at = points <= max ? k : (out > 1 ? (int64_t)k * (points - 1) / (out - 1) : points - 1);
    diameter[k] = list[at].d;
    passing[k] = list[at].m;
  }
  free(list);
  return out;
}

double crater_psd_integral(const crater_state *state, const crater_region *region, double d_max) {
  const crater_particles *p = &state->particles;
  const crater_domain *d = &state->domain;
  /* the mass and its log-size moment; on a split bed chained over the ranks in the
   * one-process order, so the sums are one process's to the bit */
  double sums[2] = {0.0, 0.0};
  if (d->ops) d->ops->chain(d, sums, 2, 0);
  for (int64_t i = crater_own_lo(state); i < crater_own_hi(state); i++)
    if (in_region(p, i, region)) {
      sums[0] += p->mass[i];
      sums[1] += p->mass[i] * log(d_max / (2.0 * p->radius[i]));
    }
  if (d->ops) d->ops->chain(d, sums, 2, 1);
  return sums[0] > 0.0 ? sums[1] / sums[0] : 0.0;
}

double crater_br_potential(double d_min, double d_max, double alpha, double s0) {
  double e = 3.0 - alpha;
  return (1.0 - pow(d_min / d_max, e)) / e - s0;
}
