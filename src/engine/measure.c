/* Measures computed on demand from the current state (not in the hot loop). */
#include "engine/measure.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "engine/contact.h"
#include "engine/strength.h"
#include "engine/threads.h"
#include "engine/walls.h"

void crater_contact_stats_compute(const crater_state *state, const crater_model *model,
                                  crater_contact_stats *out) {
  const crater_particles *p = &state->particles;
  const crater_pairs *pr = &state->pairs;
  const crater_contact_law *law = &model->particle_law;
  const crater_domain *d = &state->domain;
  /* a split bed: each rank its own grains and the pairs of its own lower grains, the sums
   * chained over the ranks in the one-process order (pairs first, then grains) */
  const int64_t lo = d->ops ? d->own_lo : 0, hi = d->ops ? d->own_hi : p->count;
  int64_t contacts = 0, wall_contacts = 0;
  double sums[2] = {0.0, 0.0}; /* the contact forces, the unbalanced forces */
  if (d->ops) d->ops->chain(d, sums, 1, 0);
  double force_sum = sums[0];
  for (int64_t k = 0; k < pr->count; k++) {
    if (d->ops) {
      int64_t low = crater_pair_lo(pr, k);
      if (low < lo || low >= hi) continue;
    }
    double overlap = crater_pair_overlap(p, pr->a[k], pr->b[k]);
    if (overlap <= 0.0) continue;
    double dmax = pr->dmax[k];
    crater_contact_energy e = {0, 0, 0};
    force_sum += crater_normal_force(law, overlap, &dmax, &e);
    contacts++;
  }
  if (d->ops) {
    sums[0] = force_sum;
    d->ops->chain(d, sums, 1, 1);
    d->ops->chain(d, sums, 2, 0);
    force_sum = sums[0];
  }
  for (int64_t i = lo; i < hi; i++) {
    if (p->platen_dmax[i] > 0.0) {
      double dmax = p->platen_dmax[i], overlap = crater_platen_overlap(&p->x[3 * i], p->radius[i]);
      crater_contact_energy e = {0, 0, 0};
      if (overlap > 0.0) force_sum += crater_normal_force(&model->wall_law, overlap, &dmax, &e), wall_contacts++;
    }
    if (p->cylinder_dmax[i] > 0.0) {
      double rho = crater_axis_distance(&p->x[3 * i]);
      double dmax = p->cylinder_dmax[i], overlap = crater_cylinder_overlap(model->container_radius, rho, p->radius[i]);
      crater_contact_energy e = {0, 0, 0};
      if (overlap > 0.0) force_sum += crater_normal_force(&model->wall_law, overlap, &dmax, &e), wall_contacts++;
    }
  }
  double unbalanced = sums[1];
  for (int64_t i = lo; i < hi; i++) {
    const double *f = &p->f[3 * i];
    unbalanced += sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
  }
  int64_t grains = hi - lo;
  if (d->ops) {
    sums[0] = force_sum, sums[1] = unbalanced;
    d->ops->chain(d, sums, 2, 1);
    force_sum = sums[0], unbalanced = sums[1];
    contacts = d->ops->sum(d, contacts);
    wall_contacts = d->ops->sum(d, wall_contacts);
    grains = d->ops->sum(d, grains);
  }
  out->contacts = contacts;
  out->wall_contacts = wall_contacts;
  out->mean_contact_force = contacts + wall_contacts ? force_sum / (double)(contacts + wall_contacts) : 0.0;
  out->mean_unbalanced_force = grains ? unbalanced / (double)grains : 0.0;
  out->contacts_per_particle = grains ? 2.0 * (double)contacts / (double)grains : 0.0;
}

/* the lens two spheres of radii a and b share at centre distance d < a + b */
static double lens_volume(double a, double b, double d) {
  if (d >= a + b) return 0.0;
  double small = a < b ? a : b, large = a < b ? b : a;
  if (d <= large - small) return 4.0 / 3.0 * CRATER_PI * small * small * small;
  double s = a + b - d;
  return CRATER_PI * s * s * (d * d + 2.0 * d * (a + b) - 3.0 * (a - b) * (a - b)) / (12.0 * d);
}

double crater_sibling_overlap(const crater_state *state) {
  const crater_particles *p = &state->particles;
  const crater_pairs *pr = &state->pairs;
  double lens = 0.0, fragments = 0.0;
  for (int64_t k = 0; k < pr->count; k++) {
    int64_t a = pr->a[k], b = pr->b[k];
    if (!crater_siblings(p, a, b)) continue;
    const double *xa = &p->x[3 * a], *xb = &p->x[3 * b];
    double d = sqrt((xb[0] - xa[0]) * (xb[0] - xa[0]) + (xb[1] - xa[1]) * (xb[1] - xa[1]) +
                    (xb[2] - xa[2]) * (xb[2] - xa[2]));
    lens += lens_volume(p->radius[a], p->radius[b], d);
  }
  for (int64_t i = 0; i < p->count; i++)
    if (p->generation[i] > 0) fragments += 4.0 / 3.0 * CRATER_PI * p->radius[i] * p->radius[i] * p->radius[i];
  return fragments > 0.0 ? lens / fragments : 0.0;
}

void crater_bed_surface(const crater_state *state, const crater_model *model, double *height, double *porosity) {
  const crater_particles *p = &state->particles;
  const double R = model->container_radius, cell = 4.0 * state->max_radius;
  const int64_t side = cell > 0.0 ? (int64_t)ceil(2.0 * R / cell) : 0;
  *height = *porosity = 0.0;
  if (p->count == 0 || side <= 0 || side > 4096) return;
  double *top = crater_alloc((size_t)(side * side) * sizeof(double)), solid = 0.0;
  for (int64_t c = 0; c < side * side; c++) top[c] = -INFINITY;
  for (int64_t i = 0; i < p->count; i++) {
    const double *x = &p->x[3 * i];
    double r = p->radius[i];
    solid += 4.0 / 3.0 * CRATER_PI * r * r * r;
    int64_t cx = (int64_t)floor((x[0] + R) / cell), cy = (int64_t)floor((x[1] + R) / cell);
    if (cx < 0 || cy < 0 || cx >= side || cy >= side) continue;
    double z = x[2] + r;
    if (z > top[cy * side + cx]) top[cy * side + cx] = z;
  }
  /* the cells whose every point is at least one cell from the wall */
  double sum = 0.0;
  int64_t cells = 0;
  for (int64_t cy = 0; cy < side; cy++)
    for (int64_t cx = 0; cx < side; cx++) {
      double fx = fmax(fabs(-R + cx * cell), fabs(-R + (cx + 1) * cell));
      double fy = fmax(fabs(-R + cy * cell), fabs(-R + (cy + 1) * cell));
      if (fx * fx + fy * fy > (R - cell) * (R - cell) || !isfinite(top[cy * side + cx])) continue;
      sum += top[cy * side + cx], cells++;
    }
  free(top);
  if (cells == 0) return;
  *height = sum / (double)cells;
  *porosity = 1.0 - solid / (CRATER_PI * R * R * *height);
}

/* flim is the grain's own limit: the closed form times its strength factor */
static void add_measure(double *stress, double *criticality, int64_t i, double r, double fn, double flim) {
  if (stress) stress[i] += r * fn;
  if (criticality && flim > 0.0) {
    double c = fn / flim;
    if (c > criticality[i]) criticality[i] = c;
  }
}

/* Whether pair k pushes (its overlap beyond a relaxing sibling pair's reference is positive),
 * and then its normal force *fn as the force stage computes it (from the positions and a copy
 * of the pair's history); d = x_b - x_a and its length either way. */
static int pair_pushes(const crater_particles *p, const crater_pairs *pr, const crater_contact_law *law, int64_t k,
                       double *fn, double d[3], double *dist) {
  int64_t a = pr->a[k], b = pr->b[k];
  const double *xa = &p->x[3 * a], *xb = &p->x[3 * b];
  d[0] = xb[0] - xa[0], d[1] = xb[1] - xa[1], d[2] = xb[2] - xa[2];
  *dist = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  double overlap = p->radius[a] + p->radius[b] - *dist - pr->offset[k];
  if (overlap <= 0.0) return 0;
  double dmax = pr->dmax[k]; /* a copy: the history is the engine's */
  crater_contact_energy e = {0, 0, 0};
  *fn = crater_normal_force(law, overlap, &dmax, &e);
  return 1;
}

void crater_particle_measures(const crater_state *state, const crater_model *model, double *stress,
                              double *criticality) {
  const crater_particles *p = &state->particles;
  const crater_pairs *pr = &state->pairs;
  const crater_strength_model *st = &model->strength;
  int64_t n = p->count;
  if (stress) memset(stress, 0, (size_t)n * sizeof(double));
  if (criticality) memset(criticality, 0, (size_t)n * sizeof(double));
  crater_contact_energy e = {0, 0, 0};
  /* each grain's sigma_lim once (a power law), not once per contact, and once for a run of
   * grains of one size (a bed's grains come in a few sizes) */
  const int threads = crater_threads_for(n);
  double *sigma = crater_alloc(((size_t)n + 1) * sizeof(double));
#pragma omp parallel num_threads(threads)
  {
    double size = NAN, value = 0.0; /* (NaN: the first grain computes it) */
#pragma omp for schedule(static)
    for (int64_t i = 0; i < n; i++) {
      if (p->radius[i] != size) size = p->radius[i], value = crater_sigma_lim(st, 2 * size);
      sigma[i] = value;
    }
  }
  /* each pair's normal force (-1 where it does not push: a force is never negative) on the
   * threads, then added to the grains in pair order */
  const int64_t np = pr->count;
  double *pair_fn = crater_alloc(((size_t)np + 1) * sizeof(double));
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int64_t k = 0; k < np; k++) {
    double fn, d[3], dist;
    pair_fn[k] = pair_pushes(p, pr, &model->particle_law, k, &fn, d, &dist) ? fn : -1.0;
  }
  for (int64_t k = 0; k < np; k++) {
    int64_t a = pr->a[k], b = pr->b[k];
    double ra = p->radius[a], rb = p->radius[b];
    /* relaxing siblings: the force (and so the stress) acts only past the reference overlap */
    const double fn = pair_fn[k];
    if (fn < 0.0) continue;
    double r_eff = ra * rb / (ra + rb);
    /* siblings of one break overlap by construction: their mutual push is an artifact of the
     * replacement, not a load that crushes either of them, so it counts in their stress but
     * not in their criticality */
    if (crater_siblings(p, a, b)) {
      if (stress) stress[a] += ra * fn, stress[b] += rb * fn;
      continue;
    }
    add_measure(stress, criticality, a, ra, fn, p->strength[a] * crater_force_limit_at(sigma[a], r_eff, st->e_particle_particle));
    add_measure(stress, criticality, b, rb, fn, p->strength[b] * crater_force_limit_at(sigma[b], r_eff, st->e_particle_particle));
  }
  for (int64_t i = 0; i < n; i++) {
    double r = p->radius[i];
    double flim = p->strength[i] * crater_force_limit_at(sigma[i], r, st->e_particle_wall);
    double platen = crater_platen_overlap(&p->x[3 * i], r);
    if (p->platen_dmax[i] > 0.0 && platen > 0.0) {
      double dmax = p->platen_dmax[i];
      add_measure(stress, criticality, i, r, crater_normal_force(&model->wall_law, platen, &dmax, &e), flim);
    }
    double overlap = crater_cylinder_overlap(model->container_radius, crater_axis_distance(&p->x[3 * i]), r);
    if (p->cylinder_dmax[i] > 0.0 && overlap > 0.0) {
      double dmax = p->cylinder_dmax[i];
      add_measure(stress, criticality, i, r, crater_normal_force(&model->wall_law, overlap, &dmax, &e), flim);
    }
  }
  const crater_hammer *h = &state->hammer;
  if (h->active) {
    double rp = model->hammer.pebble_radius;
    for (size_t k = 0; k < h->contacts.count; k++) {
      const crater_hammer_contact *c = &h->contacts.data[k];
      int64_t i = c->particle_id < p->next_id ? p->index_of_id[c->particle_id] : -1;
      if (i < 0) continue;
      double r = p->radius[i];
      double overlap = crater_pebble_overlap(state, model, c->pebble, i);
      if (overlap <= 0.0) continue;
      double dmax = c->dmax;
      double fn = crater_normal_force(&model->hammer_law, overlap, &dmax, &e);
      add_measure(stress, criticality, i, r, fn,
                  p->strength[i] * crater_force_limit_at(sigma[i], r * rp / (r + rp), st->e_particle_hammer));
    }
  }
  free(sigma), free(pair_fn);
  if (stress)
    for (int64_t i = 0; i < n; i++) {
      double r = p->radius[i];
      stress[i] /= 3.0 * (4.0 / 3.0) * CRATER_PI * r * r * r;
    }
}

int64_t crater_pair_contacts(const crater_state *state, const crater_model *model, int64_t lo, int64_t hi, int64_t *index,
                             double *force, double *normal_force, double *overlap) {
  const crater_particles *p = &state->particles;
  const crater_pairs *pr = &state->pairs;
  int64_t n = 0;
  for (int64_t k = 0; k < pr->count; k++) {
    int64_t ia = pr->a[k], ib = pr->b[k], lower = ia < ib ? ia : ib;
    if (lower < lo || lower >= hi) continue;
    double fn, d[3], dist;
    if (!pair_pushes(p, pr, &model->particle_law, k, &fn, d, &dist) || !(dist > 0.0)) continue;
    double geometric = p->radius[ia] + p->radius[ib] - dist;
    /* the force on a, as forces.c writes it: shear - fn n, n from a towards b */
    for (int c = 0; c < 3; c++) force[3 * n + c] = pr->shear[3 * k + c] - fn * d[c] / dist;
    index[2 * n] = ia, index[2 * n + 1] = ib;
    normal_force[n] = fn;
    overlap[n] = geometric;
    n++;
  }
  return n;
}
