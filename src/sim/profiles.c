/* Porosity and coordination number in bins of the bed (profiles.h).
 *
 * The solid volume of a bin is summed sphere by sphere. A sphere's cut by the bin's slab is a
 * sphere segment; when its horizontal extent lies wholly inside the bin's ring (or wholly
 * outside it) the segment's volume is exact: V = pi [r^2 u - u^3 / 3] between the slab's
 * bounds, u = z - z_c. Only the spheres the ring's walls cut need the integral over z of the
 * area their slice (a disc of radius a(z) = sqrt(r^2 - u^2)) shares with the ring, a
 * difference of two circle-circle intersections. That area is smooth in z except where the
 * slice becomes tangent to a wall, so the integral is split at those heights and each piece
 * is integrated by Gauss-Legendre quadrature on a few panels. */
#include "sim/profiles.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

enum { GAUSS_POINTS = 12, GAUSS_PANELS = 4 };

/* Gauss-Legendre nodes and weights on [-1, 1], by Newton's method on P_n */
static void gauss_legendre(double x[GAUSS_POINTS], double w[GAUSS_POINTS]) {
  const int n = GAUSS_POINTS;
  for (int i = 0; i < n; i++) {
    double z = cos(CRATER_PI * (i + 0.75) / (n + 0.5)), dp = 1.0;
    for (int iter = 0; iter < 100; iter++) {
      double p0 = 1.0, p1 = z;
      for (int k = 2; k <= n; k++) {
        double pk = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
        p0 = p1, p1 = pk;
      }
      dp = n * (z * p1 - p0) / (z * z - 1.0);
      double dz = p1 / dp;
      z -= dz;
      if (fabs(dz) < 1e-16) break;
    }
    x[i] = z;
    w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
  }
}

/* Area shared by a disc of radius a centred at distance d from the axis and the disc of
 * radius R about the axis. */
static double disc_overlap(double a, double R, double d) {
  if (a <= 0.0 || R <= 0.0 || d >= a + R) return 0.0;
  if (d + a <= R) return CRATER_PI * a * a;
  if (d + R <= a) return CRATER_PI * R * R;
  double ca = (d * d + a * a - R * R) / (2.0 * d * a), cR = (d * d + R * R - a * a) / (2.0 * d * R);
  ca = ca > 1.0 ? 1.0 : ca < -1.0 ? -1.0 : ca;
  cR = cR > 1.0 ? 1.0 : cR < -1.0 ? -1.0 : cR;
  double k = (-d + a + R) * (d + a - R) * (d - a + R) * (d + a + R);
  return a * a * acos(ca) + R * R * acos(cR) - 0.5 * sqrt(k > 0.0 ? k : 0.0);
}

static double ring_overlap(double a, double r0, double r1, double d) {
  return disc_overlap(a, r1, d) - (r0 > 0.0 ? disc_overlap(a, r0, d) : 0.0);
}

/* the sphere segment between u0 and u1 (u = z - z_c, |u| <= r) */
static double segment_volume(double r, double u0, double u1) {
  return CRATER_PI * ((r * r * u1 - u1 * u1 * u1 / 3.0) - (r * r * u0 - u0 * u0 * u0 / 3.0));
}

static int compare_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

double crater_sphere_bin_volume(const double c[3], double r, const double axis_xy[2], const crater_bin *bin) {
  double u0 = fmax(bin->z0 - c[2], -r), u1 = fmin(bin->z1 - c[2], r);
  if (u1 <= u0) return 0.0;
  double d = hypot(c[0] - axis_xy[0], c[1] - axis_xy[1]);
  if (d + r <= bin->r1 && (bin->r0 <= 0.0 || d - r >= bin->r0)) return segment_volume(r, u0, u1);
  if (d - r >= bin->r1 || d + r <= bin->r0) return 0.0;
  /* split where the slice radius a(u) meets |R - d| or R + d, R a wall of the ring */
  double cuts[8 + 2];
  int n = 0;
  cuts[n++] = u0;
  cuts[n++] = u1;
  const double walls[2] = {bin->r0, bin->r1};
  for (int k = 0; k < 2; k++) {
    if (walls[k] <= 0.0) continue;
    const double radii[2] = {fabs(walls[k] - d), walls[k] + d};
    for (int j = 0; j < 2; j++) {
      if (radii[j] >= r) continue;
      double u = sqrt(r * r - radii[j] * radii[j]);
      if (-u > u0 && -u < u1) cuts[n++] = -u;
      if (u > u0 && u < u1) cuts[n++] = u;
    }
  }
  qsort(cuts, (size_t)n, sizeof cuts[0], compare_double);
  static double gx[GAUSS_POINTS], gw[GAUSS_POINTS];
  static int ready;
  if (!ready) { /* deterministic, and the same values whichever thread computes them first */
    gauss_legendre(gx, gw);
    ready = 1;
  }
  double volume = 0.0;
  for (int p = 0; p + 1 < n; p++) {
    double h = (cuts[p + 1] - cuts[p]) / GAUSS_PANELS;
    if (h <= 0.0) continue;
    for (int panel = 0; panel < GAUSS_PANELS; panel++) {
      double mid = cuts[p] + (panel + 0.5) * h;
      for (int q = 0; q < GAUSS_POINTS; q++) {
        double u = mid + 0.5 * h * gx[q], a2 = r * r - u * u;
        volume += 0.5 * h * gw[q] * ring_overlap(a2 > 0.0 ? sqrt(a2) : 0.0, bin->r0, bin->r1, d);
      }
    }
  }
  return volume;
}

/* Particle-particle contacts of every particle (pairs that overlap), by a hash grid of cells
 * of the largest diameter. */
static void count_contacts(const crater_particles *p, int32_t *contacts) {
  int64_t n = p->count;
  memset(contacts, 0, (size_t)n * sizeof *contacts);
  if (n < 2) return;
  double rmax = 0.0, lo[3] = {INFINITY, INFINITY, INFINITY};
  for (int64_t i = 0; i < n; i++) {
    rmax = fmax(rmax, p->radius[i]);
    for (int c = 0; c < 3; c++) lo[c] = fmin(lo[c], p->x[3 * i + c]);
  }
  double cell = 2.0 * rmax;
  int64_t buckets = 1;
  while (buckets < 2 * n) buckets *= 2;
  int64_t *head = malloc((size_t)buckets * sizeof *head), *next = malloc((size_t)n * sizeof *next);
  int64_t (*key)[3] = malloc((size_t)n * sizeof *key);
  for (int64_t b = 0; b < buckets; b++) head[b] = -1;
#define CELL_HASH(i, j, k) \
  ((int64_t)(((uint64_t)(i) * 73856093u ^ (uint64_t)(j) * 19349663u ^ (uint64_t)(k) * 83492791u) & (uint64_t)(buckets - 1)))
  for (int64_t i = 0; i < n; i++) {
    for (int c = 0; c < 3; c++) key[i][c] = (int64_t)floor((p->x[3 * i + c] - lo[c]) / cell);
    int64_t b = CELL_HASH(key[i][0], key[i][1], key[i][2]);
    next[i] = head[b];
    head[b] = i;
  }
  for (int64_t i = 0; i < n; i++)
    for (int64_t di = -1; di <= 1; di++)
      for (int64_t dj = -1; dj <= 1; dj++)
        for (int64_t dk = -1; dk <= 1; dk++) {
          int64_t ci = key[i][0] + di, cj = key[i][1] + dj, ck = key[i][2] + dk;
          for (int64_t j = head[CELL_HASH(ci, cj, ck)]; j >= 0; j = next[j]) {
            if (j <= i || key[j][0] != ci || key[j][1] != cj || key[j][2] != ck) continue;
            double dx = p->x[3 * j] - p->x[3 * i], dy = p->x[3 * j + 1] - p->x[3 * i + 1],
                   dz = p->x[3 * j + 2] - p->x[3 * i + 2], reach = p->radius[i] + p->radius[j];
            if (dx * dx + dy * dy + dz * dz < reach * reach) contacts[i]++, contacts[j]++;
          }
        }
#undef CELL_HASH
  free(head), free(next), free(key);
}

void crater_bin_measures(const crater_state *state, const double axis_xy[2], int nbins, const crater_bin *bins,
                         crater_bin_measure *out) {
  const crater_particles *p = &state->particles;
  int32_t *contacts = malloc((size_t)(p->count > 0 ? p->count : 1) * sizeof *contacts);
  count_contacts(p, contacts);
  int64_t *contact_sum = calloc((size_t)(nbins > 0 ? nbins : 1), sizeof *contact_sum);
  memset(out, 0, (size_t)nbins * sizeof *out);
  for (int64_t i = 0; i < p->count; i++) {
    const double *c = p->x + 3 * i;
    double r = p->radius[i], d = hypot(c[0] - axis_xy[0], c[1] - axis_xy[1]);
    for (int b = 0; b < nbins; b++) {
      const crater_bin *bin = &bins[b];
      if (c[2] + r <= bin->z0 || c[2] - r >= bin->z1 || d - r >= bin->r1 || d + r <= bin->r0) continue;
      out[b].solid_volume += crater_sphere_bin_volume(c, r, axis_xy, bin);
      if (c[2] >= bin->z0 && c[2] < bin->z1 && d >= bin->r0 && d < bin->r1) {
        out[b].particles++;
        contact_sum[b] += contacts[i];
      }
    }
  }
  for (int b = 0; b < nbins; b++) {
    const crater_bin *bin = &bins[b];
    double volume = CRATER_PI * (bin->r1 * bin->r1 - bin->r0 * bin->r0) * (bin->z1 - bin->z0);
    out[b].porosity = volume > 0.0 ? 1.0 - out[b].solid_volume / volume : NAN;
    out[b].coordination = out[b].particles ? (double)contact_sum[b] / (double)out[b].particles : NAN;
  }
  free(contacts);
  free(contact_sum);
}
