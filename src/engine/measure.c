/* Measures computed on demand from the current state (not in the hot loop). */
#include <math.h>

#include "engine/contact.h"
#include "engine/engine.h"
#include "engine/internal.h"

void crater_contact_stats_compute(const crater_state *state, const crater_model *model,
                                  crater_contact_stats *out) {
  const crater_particles *p = &state->particles;
  const crater_pairs *pr = &state->pairs;
  const crater_contact_law *law = &model->particle_law;
  int64_t contacts = 0, wall_contacts = 0;
  double force_sum = 0.0;
  for (int64_t k = 0; k < pr->count; k++) {
    int64_t a = pr->a[k], b = pr->b[k];
    double dx = p->x[3 * b] - p->x[3 * a], dy = p->x[3 * b + 1] - p->x[3 * a + 1], dz = p->x[3 * b + 2] - p->x[3 * a + 2];
    double overlap = p->radius[a] + p->radius[b] - sqrt(dx * dx + dy * dy + dz * dz);
    if (overlap <= 0.0) continue;
    double dmax = pr->dmax[k];
    crater_contact_energy e = {0, 0, 0};
    force_sum += crater_normal_force(law, overlap, &dmax, &e);
    contacts++;
  }
  for (int64_t i = 0; i < p->count; i++) {
    if (p->platen_dmax[i] > 0.0) {
      double dmax = p->platen_dmax[i], overlap = p->radius[i] - p->x[3 * i + 2];
      crater_contact_energy e = {0, 0, 0};
      if (overlap > 0.0) force_sum += crater_normal_force(&model->wall_law, overlap, &dmax, &e), wall_contacts++;
    }
    if (p->cylinder_dmax[i] > 0.0) {
      double rho = sqrt(p->x[3 * i] * p->x[3 * i] + p->x[3 * i + 1] * p->x[3 * i + 1]);
      double dmax = p->cylinder_dmax[i], overlap = p->radius[i] - (model->container_radius - rho);
      crater_contact_energy e = {0, 0, 0};
      if (overlap > 0.0) force_sum += crater_normal_force(&model->wall_law, overlap, &dmax, &e), wall_contacts++;
    }
  }
  double unbalanced = 0.0;
  for (int64_t i = 0; i < p->count; i++) {
    const double *f = &p->f[3 * i];
    unbalanced += sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
  }
  out->contacts = contacts;
  out->wall_contacts = wall_contacts;
  out->mean_contact_force = contacts + wall_contacts ? force_sum / (double)(contacts + wall_contacts) : 0.0;
  out->mean_unbalanced_force = p->count ? unbalanced / (double)p->count : 0.0;
  out->contacts_per_particle = p->count ? 2.0 * (double)contacts / (double)p->count : 0.0;
}
