/* Particle breakage by fragment replacement (docs/model.md §8, §9).
 *
 * The check reads every grain's criticality (max over its contacts of F_n / F_lim) from the
 * current state; grains at or past 1 that are above the comminution limit are queued and
 * replaced serially, in id order, between steps, so the run stays deterministic. A parent of
 * radius r becomes 4 fragments of radius r 4^(-1/3) and mass m/4 (division by 4 is exact, so
 * mass is conserved to the bit), centred on a regular tetrahedron of circumradius r - r_f
 * whose orientation comes from a stream seeded by (seed, parent id).
 *
 * Momentum. Fragments move with the parent as a rigid body, v + w x offset; their spin is
 * set so that angular momentum is conserved exactly: I_f w_f = (I w - sum m_f o x (w x o)) / 4.
 * (Giving each fragment the parent's w would lose the part of the spin's angular momentum
 * that smaller fragments cannot hold; angular momentum is to be conserved exactly.)
 *
 * Energy. A break changes the books in three ways, each measured from the state: the kinetic
 * energy of the new velocities, the elastic energy the parent's contacts held (released),
 * and the loading work of the fragments' first overlaps with their neighbours, which the next
 * force evaluation books as elastic energy plus hysteresis. Their sum is `injected`.
 *
 * Dispersal. The four fragments fill their parent's sphere only by overlapping (each pair by
 * 0.656 r at birth, r the parent's radius); how that overlap is let go is the model's choice:
 *   raw:     the full overlap force acts at once (about 30 F_lim for the defaults): the
 *            fragments fly apart and crush their neighbours, which break in turn;
 *   relaxed: a sibling pair's overlap is measured from a reference that shrinks from the birth
 *            overlap to zero over relax_time, but no faster than the pair's push stays under
 *            relax_force F_lim (relax.c). Free siblings part; siblings held
 *            by a load above that small cap (2 %) stay overlapped, and their lenses are solid
 *            volume the break destroyed;
 *   bulking: the same reference, capped at bulk_force F_lim, a cap chosen so that siblings
 *            push their way apart under the loads of a bed (so the fragments take up more room
 *            than their parent, as crushed grains do) while no neighbour can break from one
 *            break's push alone: three siblings push a fragment with at most 2.45 times the cap
 *            (the tetrahedron's geometry), and the weakest contact a fragment can make holds
 *            0.32 F_lim of a fragment pair (a first-generation fragment against a grain at the
 *            comminution limit, where the fragment itself breaks first; the default sizes and
 *            strengths), so caps below 0.13 are safe: the default is 0.1. Each sibling pair puts
 *            in at most cap F_lim times its birth
 *            overlap, the bound on a break's injection (6 pairs).
 * The work the shrinking references do is booked by the pair stage; in raw dispersal the full
 * overlap's loading work is part of the break's injection. */
#include "engine/breakage.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "engine/contact.h"
#include "engine/history.h"
#include "engine/measure.h"
#include "engine/neighbor.h"
#include "util/rotation.h"
#include "engine/strength.h"
#include "engine/timestep.h"
#include "engine/walls.h"

void crater_fragment_offsets(const crater_model *model, int64_t id, double radius, double offsets[4][3],
                             double *fragment_radius) {
  double rf = radius / cbrt(4.0);
  double a = radius - rf;
  /* a regular tetrahedron: alternate corners of a cube, circumradius sqrt(3) */
  static const double corner[4][3] = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  /* a uniform random rotation (Shoemake's quaternion from three uniforms) */
  crater_rng rng;
  crater_rng_init(&rng, model->strength.seed ^ ((uint64_t)id * 0xd6e8feb86659fd93ull), RNG_STREAM_BREAKAGE);
  double u1 = crater_rng_uniform(&rng), u2 = crater_rng_uniform(&rng), u3 = crater_rng_uniform(&rng);
  double q[4] = {sqrt(1 - u1) * sin(2 * CRATER_PI * u2), sqrt(1 - u1) * cos(2 * CRATER_PI * u2),
                 sqrt(u1) * sin(2 * CRATER_PI * u3), sqrt(u1) * cos(2 * CRATER_PI * u3)};
  double scale = a / sqrt(3.0);
  for (int k = 0; k < 4; k++) {
    double c[3] = {corner[k][0] * scale, corner[k][1] * scale, corner[k][2] * scale};
    crater_quat_rotate(q, c, offsets[k]);
  }
  *fragment_radius = rf;
}

static double kinetic(const crater_particles *p, int64_t i) {
  const double *v = &p->v[3 * i], *w = &p->w[3 * i];
  double inertia = 1.0 / p->inv_inertia[i];
  return 0.5 * p->mass[i] * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) +
         0.5 * inertia * (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
}

/* Elastic energy stored in the contacts of each flagged grain (pairs, walls, hammer). */
static double flagged_elastic(const crater_state *state, const crater_model *model, const unsigned char *flag) {
  const crater_particles *p = &state->particles;
  const crater_pairs *pr = &state->pairs;
  double total = 0.0;
  for (int64_t k = 0; k < pr->count; k++) {
    int64_t a = pr->a[k], b = pr->b[k];
    if (!flag[a] && !flag[b]) continue;
    if (pr->dmax[k] <= 0.0) continue;
    double overlap = crater_pair_overlap(p, a, b) - pr->offset[k];
    if (overlap <= 0.0) continue;
    double r_eff = p->radius[a] * p->radius[b] / (p->radius[a] + p->radius[b]);
    total += crater_contact_stored_energy(&model->particle_law, overlap, pr->dmax[k], &pr->shear[3 * k],
                                          pr->roll ? &pr->roll[3 * k] : NULL, r_eff);
  }
  for (int64_t i = 0; i < p->count; i++) {
    if (!flag[i]) continue;
    const double *x = &p->x[3 * i];
    double r = p->radius[i], platen = crater_platen_overlap(x, r);
    if (p->platen_dmax[i] > 0.0 && platen > 0.0)
      total += crater_contact_stored_energy(&model->wall_law, platen, p->platen_dmax[i], &p->platen_shear[3 * i],
                                            p->platen_roll ? &p->platen_roll[3 * i] : NULL, r);
    /* hypot, not crater_axis_distance: these books have always measured rho so, and their bits
     * reach the energy outputs */
    double overlap = crater_cylinder_overlap(model->container_radius, hypot(x[0], x[1]), r);
    if (p->cylinder_dmax[i] > 0.0 && overlap > 0.0)
      total += crater_contact_stored_energy(&model->wall_law, overlap, p->cylinder_dmax[i], &p->cylinder_shear[3 * i],
                                            p->cylinder_roll ? &p->cylinder_roll[3 * i] : NULL, r);
  }
  const crater_hammer *h = &state->hammer;
  if (h->active)
    for (size_t k = 0; k < h->contacts.count; k++) {
      const crater_hammer_contact *c = &h->contacts.data[k];
      int64_t i = c->particle_id < p->next_id ? p->index_of_id[c->particle_id] : -1;
      if (i < 0 || !flag[i] || c->dmax <= 0.0) continue;
      double overlap = crater_pebble_overlap(state, model, c->pebble, i);
      if (overlap <= 0.0) continue;
      total += crater_contact_stored_energy(&model->hammer_law, overlap, c->dmax, c->shear, c->roll,
                                            p->radius[i] * model->hammer.pebble_radius /
                                                (p->radius[i] + model->hammer.pebble_radius));
    }
  return total;
}

/* Loading work of the first overlaps of newborn fragments: new contacts have no history, so
 * the next force evaluation loads them from zero to their overlap, 1/2 k_load delta^2. */
static double newborn_loading_work(const crater_state *state, const crater_model *model, double birth) {
  const crater_particles *p = &state->particles;
  const crater_pairs *pr = &state->pairs;
  double work = 0.0;
  for (int64_t k = 0; k < pr->count; k++) {
    int64_t a = pr->a[k], b = pr->b[k];
    if (!crater_born_at(p, a, birth) && !crater_born_at(p, b, birth)) continue;
    double overlap = crater_pair_overlap(p, a, b) - pr->offset[k];
    if (overlap > 0.0) work += 0.5 * model->particle_law.k_load * overlap * overlap;
  }
  for (int64_t i = 0; i < p->count; i++) {
    if (!crater_born_at(p, i, birth)) continue;
    const double *x = &p->x[3 * i];
    double r = p->radius[i], platen = crater_platen_overlap(x, r);
    if ((model->walls & CRATER_WALL_PLATEN) && platen > 0.0) work += 0.5 * model->wall_law.k_load * platen * platen;
    double overlap = crater_cylinder_overlap(model->container_radius, hypot(x[0], x[1]), r); /* hypot: as above */
    if ((model->walls & CRATER_WALL_CYLINDER) && overlap > 0.0)
      work += 0.5 * model->wall_law.k_load * overlap * overlap;
    const crater_hammer *h = &state->hammer;
    if (!h->active) continue;
    for (int q = 0; q < model->hammer.pebbles; q++) {
      double d = crater_pebble_overlap(state, model, q, i);
      if (d > 0.0) work += 0.5 * model->hammer_law.k_load * d * d;
    }
  }
  return work;
}

static int cmp_id(const void *a, const void *b) {
  int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
  return x < y ? -1 : x > y;
}

int64_t crater_breakage_check(crater_state *state, const crater_model *model, int64_t **broken_ids) {
  crater_particles *p = &state->particles;
  const crater_strength_model *st = &model->strength;
  int64_t n = p->count;
  if (broken_ids) *broken_ids = NULL;
  if (!st->enabled || n == 0) return 0;
  double wall_start = crater_wall_seconds();
  double *criticality = crater_alloc((size_t)n * sizeof(double));
  crater_particle_measures(state, model, NULL, criticality);
  CRATER_ARRAY(int64_t) ids = {0};
  unsigned char *flag = crater_calloc((size_t)n, 1);
  for (int64_t i = 0; i < n; i++)
    if (2.0 * p->radius[i] >= st->breakable_diameter && criticality[i] >= 1.0) {
      crater_array_push(ids, p->id[i]);
      flag[i] = 1;
    }
  free(criticality);
  if (ids.count == 0) {
    free(flag);
    state->profile.breakage += crater_wall_seconds() - wall_start;
    return 0;
  }
  qsort(ids.data, ids.count, sizeof(int64_t), cmp_id);
  double released = flagged_elastic(state, model, flag);
  free(flag);
  /* the contact history by id, while the pair list's indices still name the right grains */
  crater_history_capture(state);

  double kinetic_change = 0.0, potential_change = 0.0;
  const double *g = model->gravity_vector;
  for (size_t e = 0; e < ids.count; e++) {
    int64_t i = p->index_of_id[ids.data[e]];
    double x[3], v[3], w[3], x_ref[3], r = p->radius[i], m = p->mass[i], inertia = 1.0 / p->inv_inertia[i];
    memcpy(x, &p->x[3 * i], sizeof x), memcpy(v, &p->v[3 * i], sizeof v), memcpy(w, &p->w[3 * i], sizeof w);
    memcpy(x_ref, &p->x_ref[3 * i], sizeof x_ref);
    int64_t parent_id = p->id[i];
    int32_t generation = p->generation[i];
    kinetic_change -= kinetic(p, i);
    potential_change += m * (g[0] * x[0] + g[1] * x[1] + g[2] * x[2]);
    double o[4][3], rf;
    crater_fragment_offsets(model, parent_id, r, o, &rf);
    double mf = 0.25 * m, inertia_f = 0.4 * mf * rf * rf;
    /* spin that conserves angular momentum: 4 I_f w_f = I w - sum m_f o x (w x o) */
    double orbital[3] = {0, 0, 0};
    for (int k = 0; k < 4; k++) {
      double wxo[3], oxwxo[3];
      crater_cross(w, o[k], wxo);
      crater_cross(o[k], wxo, oxwxo);
      for (int c = 0; c < 3; c++) orbital[c] += mf * oxwxo[c];
    }
    double wf[3];
    for (int c = 0; c < 3; c++) wf[c] = (inertia * w[c] - orbital[c]) / (4.0 * inertia_f);
    crater_particle_remove(state, i);
    for (int k = 0; k < 4; k++) {
      double xf[3] = {x[0] + o[k][0], x[1] + o[k][1], x[2] + o[k][2]}, wxo[3];
      int64_t j = crater_particle_add(state, model, xf, rf);
      p->mass[j] = mf;
      p->inv_mass[j] = 1.0 / mf;
      p->inv_inertia[j] = 1.0 / inertia_f;
      crater_cross(w, o[k], wxo);
      for (int c = 0; c < 3; c++) {
        p->v[3 * j + c] = v[c] + wxo[c];
        p->w[3 * j + c] = wf[c];
      }
      p->generation[j] = generation + 1;
      p->parent[j] = parent_id;
      p->birth_time[j] = state->time;
      p->strength[j] = st->scatter ? crater_strength_factor(st, p->id[j]) : 1.0;
      /* displacement stays measured from where the parent started */
      for (int c = 0; c < 3; c++) p->x_ref[3 * j + c] = x_ref[c] + o[k][c];
      kinetic_change += kinetic(p, j);
      potential_change -= mf * (g[0] * xf[0] + g[1] * xf[1] + g[2] * xf[2]);
    }
  }
  crater_neighbor_build_captured(state, model);
  /* the particle set changed: a new dt (the build already set it when it does at every rebuild) */
  if (!model->dt_at_rebuild) state->dt = crater_stable_dt(state, model);
  double loading = newborn_loading_work(state, model, state->time);
  state->energy.injected += kinetic_change + potential_change + loading - released;
  if (broken_ids) *broken_ids = ids.data;
  else free(ids.data);
  state->profile.breakage += crater_wall_seconds() - wall_start;
  return (int64_t)ids.count;
}
