/* The hammer: a rigid clump of pebbles (docs/model.md §1, §7).
 *
 * Pebbles never touch each other; each meets particles and walls through the hammer's contact
 * law. Contacts are found every step from the cell grid of the last pair-list build: a
 * particle is at most half a skin from where it was binned, so searching the cells within
 * pebble radius + largest particle radius + skin of each pebble finds every overlap. They are
 * found in pebble order and then grid order (searched by several threads, a run of pebbles
 * each), and applied serially, so the hammer's force and every particle's force are summed in
 * an order that does not depend on threads.
 *
 * Motion: leapfrog for the centre of mass; the angular momentum (world frame) is advanced by
 * the torque, the angular velocity follows from the body-frame inertia, and the orientation
 * quaternion is turned by the exact rotation of angle |w| dt. The pebbles' layout is the
 * model's (model.c). */
#include "engine/hammer.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "engine/contact.h"
#include "engine/grid.h"
#include "engine/multirate.h"
#include "util/rotation.h"
#include "engine/walls.h"

static void update_pebbles(crater_hammer *h, const crater_hammer_model *hm) {
  for (int k = 0; k < hm->pebbles; k++) {
    double o[3];
    crater_quat_rotate(h->q, &hm->pebble_offset[3 * k], o);
    for (int c = 0; c < 3; c++) h->pebble_x[3 * k + c] = h->x[c] + o[c];
  }
}

void crater_hammer_update_pebbles(crater_state *state, const crater_model *model) {
  if (state->hammer.pebble_x) update_pebbles(&state->hammer, &model->hammer);
}

static void hammer_alloc(crater_state *state, const crater_hammer_model *hm) {
  crater_hammer *h = &state->hammer;
  if (h->pebble_x) return;
  state->hammer_pebbles = hm->pebbles;
  h->pebble_x = crater_calloc((size_t)hm->pebbles * 3, sizeof(double));
  h->wall_shear = crater_calloc((size_t)hm->pebbles * 6, sizeof(double));
  h->wall_dmax = crater_calloc((size_t)hm->pebbles * 2, sizeof(double));
}

double crater_hammer_bottom_z(const crater_state *state, const crater_model *model) {
  /* the bottom face's centre, along the hammer's axis */
  double axis[3], z_axis[3] = {0, 0, 1};
  crater_quat_rotate(state->hammer.q, z_axis, axis);
  return state->hammer.x[2] - 0.5 * model->hammer.height * axis[2];
}

double crater_hammer_speed(const crater_state *state) {
  const double *v = state->hammer.v;
  return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

static double hammer_mechanical_energy(const crater_state *state, const crater_model *model) {
  const crater_hammer *h = &state->hammer;
  const crater_hammer_model *hm = &model->hammer;
  if (!h->active) return 0.0;
  const double *g = model->gravity_vector;
  double ke = 0.5 * hm->mass * (h->v[0] * h->v[0] + h->v[1] * h->v[1] + h->v[2] * h->v[2]);
  ke += 0.5 * (h->w[0] * h->angular_momentum[0] + h->w[1] * h->angular_momentum[1] + h->w[2] * h->angular_momentum[2]);
  return ke - hm->mass * (g[0] * h->x[0] + g[1] * h->x[1] + g[2] * h->x[2]) + h->elastic;
}

void crater_hammer_remove(crater_state *state, const crater_model *model) {
  crater_hammer *h = &state->hammer;
  if (!h->active) return;
  state->energy.hammer_work -= hammer_mechanical_energy(state, model);
  h->active = 0;
  h->contacts.count = h->contacts_prev.count = 0;
  h->elastic = 0.0;
  memset(h->v, 0, sizeof h->v);
  memset(h->w, 0, sizeof h->w);
  memset(h->angular_momentum, 0, sizeof h->angular_momentum);
}

/* The lowest hammer centre height at which no pebble overlaps particle i (-inf when the
 * particle is out of the hammer's reach sideways): each pebble must sit above the particle
 * by sqrt((r_p + r)^2 - d_xy^2). */
static double clearing_height(const crater_state *state, const crater_hammer_model *hm, int64_t i, double x,
                              double y) {
  const crater_particles *p = &state->particles;
  double reach = 0.5 * hm->diameter + state->max_radius, best = -INFINITY;
  double dx0 = p->x[3 * i] - x, dy0 = p->x[3 * i + 1] - y;
  if (dx0 * dx0 + dy0 * dy0 > reach * reach) return best;
  for (int k = 0; k < hm->pebbles; k++) {
    const double *o = &hm->pebble_offset[3 * k];
    double dx = dx0 - o[0], dy = dy0 - o[1];
    double sum = hm->pebble_radius + p->radius[i];
    double d2 = dx * dx + dy * dy;
    if (d2 >= sum * sum) continue;
    double need = p->x[3 * i + 2] + sqrt(sum * sum - d2) - o[2];
    if (need > best) best = need;
  }
  return best;
}

/* union-find root with path halving */
static int64_t root_of(int64_t *up, int64_t i) {
  while (up[i] != i) i = up[i] = up[up[i]];
  return i;
}

/* 1 for each grain that a chain of contacts joins to the platen or the cylinder wall. */
static unsigned char *supported_grains(const crater_state *state) {
  const crater_particles *p = &state->particles;
  const crater_pairs *pr = &state->pairs;
  const int64_t n = p->count, ground = n;
  int64_t *up = crater_alloc((size_t)(n + 1) * sizeof(int64_t));
  for (int64_t i = 0; i <= n; i++) up[i] = i;
  for (int64_t k = 0; k < pr->count; k++)
    if (pr->dmax[k] > 0.0) up[root_of(up, pr->a[k])] = root_of(up, pr->b[k]);
  for (int64_t i = 0; i < n; i++)
    if (p->platen_dmax[i] > 0.0 || p->cylinder_dmax[i] > 0.0) up[root_of(up, i)] = root_of(up, ground);
  unsigned char *bed = crater_calloc((size_t)(n > 0 ? n : 1), 1);
  int64_t g = root_of(up, ground);
  for (int64_t i = 0; i < n; i++) bed[i] = root_of(up, i) == g;
  free(up);
  return bed;
}

/* The centre height of the hammer standing level on the bed under its footprint: the lowest
 * at which no pebble overlaps a grain of the bed, and at least standing on the platen. */
static double bed_level(const crater_state *state, const crater_hammer_model *hm, const unsigned char *bed, double x,
                        double y) {
  double zc = 0.5 * hm->height;
  for (int64_t i = 0; i < state->particles.count; i++) {
    if (!bed[i]) continue;
    double need = clearing_height(state, hm, i, x, y);
    if (need > zc) zc = need;
  }
  return zc;
}

/* Whether grain i, not part of the bed, overlaps the hammer centred at height zc. */
static int in_the_way(const crater_state *state, const crater_hammer_model *hm, int64_t i, double x, double y,
                      double zc) {
  const crater_particles *p = &state->particles;
  return p->x[3 * i + 2] - p->radius[i] < zc + 0.5 * hm->height && clearing_height(state, hm, i, x, y) > zc;
}

void crater_hammer_footprint(const crater_state *state, const crater_model *model, double x, double y,
                             crater_footprint *out) {
  const crater_hammer_model *hm = &model->hammer;
  unsigned char *bed = supported_grains(state);
  double zc = bed_level(state, hm, bed, x, y);
  out->floor = zc - 0.5 * hm->height;
  out->in_flight = 0;
  for (int64_t i = 0; i < state->particles.count; i++)
    if (!bed[i] && in_the_way(state, hm, i, x, y, zc)) out->in_flight++;
  free(bed);
}

double crater_hammer_standing_height(const crater_state *state, const crater_model *model, double x, double y) {
  const crater_hammer_model *hm = &model->hammer;
  const crater_particles *p = &state->particles;
  /* On the bed under the footprint. The bed is what a chain of contacts joins to the platen
   * or the wall: a grain still in flight (one that fell off the lifted hammer, or was thrown
   * out by the blow, or a clump of fragments falling together) is not the surface. The run
   * waits until none is in the way (crater_hammer_footprint); if lift_time ran out first, the
   * hammer is raised over those in the way, and since raising it over one can bring its top
   * face up to another, they are swept until none overlaps. */
  unsigned char *bed = supported_grains(state);
  double zc = bed_level(state, hm, bed, x, y);
  for (int raised = 1; raised;) {
    raised = 0;
    for (int64_t i = 0; i < p->count; i++)
      if (!bed[i] && in_the_way(state, hm, i, x, y, zc)) zc = clearing_height(state, hm, i, x, y), raised = 1;
  }
  free(bed);
  return zc;
}

double crater_hammer_place_at(crater_state *state, const crater_model *model, double x, double y, double zc,
                              double gap, double v0) {
  crater_hammer *h = &state->hammer;
  const crater_hammer_model *hm = &model->hammer;
  crater_hammer_remove(state, model);
  hammer_alloc(state, hm);
  zc += gap > 1e-9 ? gap : 1e-9; /* clear, so the first step starts without overlap */
  h->x[0] = x, h->x[1] = y, h->x[2] = zc;
  h->q[0] = 1.0, h->q[1] = h->q[2] = h->q[3] = 0.0;
  /* leapfrog keeps v at half steps: v(-1/2) = v(0) - a dt/2 makes the free flight exact */
  for (int c = 0; c < 3; c++) h->v[c] = -0.5 * state->dt * model->gravity_vector[c];
  h->v[2] -= v0;
  memset(h->w, 0, sizeof h->w);
  memset(h->angular_momentum, 0, sizeof h->angular_momentum);
  memset(h->wall_shear, 0, (size_t)hm->pebbles * 6 * sizeof(double));
  memset(h->wall_dmax, 0, (size_t)hm->pebbles * 2 * sizeof(double));
  h->contacts.count = h->contacts_prev.count = 0;
  h->elastic = 0.0;
  h->active = 1;
  update_pebbles(h, hm);
  state->energy.hammer_work += hammer_mechanical_energy(state, model);
  return zc - 0.5 * hm->height;
}

double crater_hammer_place(crater_state *state, const crater_model *model, double x, double y, double gap,
                           double v0) {
  return crater_hammer_place_at(state, model, x, y, crater_hammer_standing_height(state, model, x, y), gap, v0);
}

double crater_hammer_contact_radius(const crater_state *state, const crater_model *model) {
  const crater_hammer *h = &state->hammer;
  const crater_particles *p = &state->particles;
  double best = -1.0, rho = -1.0;
  if (!h->active) return rho;
  for (size_t k = 0; k < h->contacts.count; k++) {
    const crater_hammer_contact *c = &h->contacts.data[k];
    int64_t i = p->index_of_id[c->particle_id];
    double overlap = crater_pebble_overlap(state, model, c->pebble, i);
    if (overlap <= best) continue;
    best = overlap;
    rho = hypot(p->x[3 * i] - h->x[0], p->x[3 * i + 1] - h->x[1]);
  }
  return rho;
}

/* ---- contacts ---- */

typedef struct slot { int64_t id; int32_t pebble; int32_t index; } slot;

static uint64_t slot_hash(int64_t id, int32_t pebble) {
  uint64_t h = (uint64_t)id * 0x9e3779b97f4a7c15ull + (uint64_t)pebble * 0xc2b2ae3d27d4eb4full;
  return h ^ (h >> 31);
}

/* Contact of particle i (at xi) with a moving rigid surface point: n from the particle towards
 * the hammer, c the contact point. Adds the force to the particle and keeps its reaction on
 * the hammer in share (hammer_take adds it).
 * Multi-rate: the contact steps with the grain, at its level, when the grain steps; the hammer,
 * which steps every sub-step, takes the contact's impulse over the grain's step at once, its
 * force times 2^(top - level) (the hammer is heavy: a contact with it is as stiff as a grain's
 * with another grain, and the grain's own step resolves it), which share then holds. */
static void apply_hammer_contact(crater_state *state, int64_t i, const double *xi, const double n[3], double overlap,
                                 const double c[3], double pebble_radius, double *shear, double *roll,
                                 double *dmax, const crater_contact_law *law, int multirate,
                                 crater_hammer_share *share) {
  crater_particles *p = &state->particles;
  crater_hammer *h = &state->hammer;
  const double *v = &p->v[3 * i], *w = &p->w[3 * i];
  const int level = multirate ? p->level[i] : 0;
  const double dt = multirate ? state->levels.dt[level] : state->dt;
  double mean_motion[6];
  if (multirate && crater_levels_mean_motion(state, i, level, mean_motion, mean_motion + 3))
    v = mean_motion, w = mean_motion + 3;
  double arm_h[3] = {c[0] - h->x[0], c[1] - h->x[1], c[2] - h->x[2]}, vh[3], vp[3];
  crater_cross(h->w, arm_h, vh);
  /* the particle's arm reaches the hammer's contact point, so that moment and reaction balance */
  double rn[3] = {c[0] - xi[0], c[1] - xi[1], c[2] - xi[2]};
  crater_cross(w, rn, vp);
  double vrel[3];
  for (int k = 0; k < 3; k++) vrel[k] = (h->v[k] + vh[k]) - (v[k] + vp[k]);
  double force[3], moment[3], rolling[3] = {0, 0, 0};
  /* the contact's energy terms alone, each added once to the hammer's sums later (as the
   * contact law adds them: once each, so the sums are the same) */
  crater_contact_energy own = {0, 0, 0};
  if (law->roll_friction > 0.0) {
    double wrel[3] = {h->w[0] - w[0], h->w[1] - w[1], h->w[2] - w[2]};
    double r = p->radius[i];
    crater_contact_force_rolling(law, n, overlap, vrel, wrel, r * pebble_radius / (r + pebble_radius), dt,
                                 shear, roll, dmax, force, rolling, &own);
  } else {
    crater_contact_force(law, n, overlap, vrel, dt, shear, dmax, force, &own);
  }
  crater_cross(rn, force, moment);
  if (multirate) {
    double tg[3] = {moment[0] + rolling[0], moment[1] + rolling[1], moment[2] + rolling[2]};
    crater_levels_receive(state, i, force, tg, level);
    double scale = (double)(1 << (state->levels.top - level));
    double reaction[3] = {-scale * force[0], -scale * force[1], -scale * force[2]};
    for (int k = 0; k < 3; k++) share->force[k] = scale * force[k], share->rolling[k] = scale * rolling[k];
    crater_cross(arm_h, reaction, share->moment);
    share->elastic = own.elastic, share->hysteresis = own.hysteresis, share->friction = own.friction;
    return;
  }
  double *f = &p->f[3 * i], *t = &p->t[3 * i];
  for (int k = 0; k < 3; k++) {
    f[k] += force[k];
    t[k] += moment[k];
  }
  if (law->roll_friction > 0.0)
    for (int k = 0; k < 3; k++) t[k] += rolling[k];
  double reaction[3] = {-force[0], -force[1], -force[2]};
  memcpy(share->force, force, sizeof force);
  memcpy(share->rolling, rolling, sizeof rolling);
  crater_cross(arm_h, reaction, share->moment);
  share->elastic = own.elastic, share->hysteresis = own.hysteresis, share->friction = own.friction;
}

/* The hammer's side of a contact: its reaction, moments and energy, added in turn. */
static void hammer_take(crater_hammer *h, const crater_hammer_share *s, int rolling, crater_contact_energy *e) {
  double before_z = h->f[2];
  for (int k = 0; k < 3; k++) h->f[k] -= s->force[k];
  if (rolling)
    for (int k = 0; k < 3; k++) h->t[k] -= s->rolling[k];
  for (int k = 0; k < 3; k++) h->t[k] += s->moment[k];
  h->particle_force_z += h->f[2] - before_z;
  e->elastic += s->elastic;
  e->hysteresis += s->hysteresis;
  e->friction += s->friction;
}

void crater_hammer_key(const crater_state *state, int pebble, int64_t i, int64_t key[3]) {
  key[0] = pebble, key[1] = state->grid.cell_of[i], key[2] = i + state->domain.shift;
}

int crater_hammer_key_order(const void *a, const void *b) {
  const int64_t *x = a, *y = b;
  for (int k = 0; k < 3; k++)
    if (x[k] != y[k]) return x[k] < y[k] ? -1 : 1;
  return 0;
}

/* The particles overlapping pebble k (centre px, radius rp), in grid order, appended to out.
 * near (multi-rate, not NULL): also those within `margin` of touching, appended there. */
static void find_touching(const crater_particles *p, const crater_grid *g, const double *px, double rp, double reach,
                          int k, crater_hammer_touch_list *out, crater_hammer_touch_list *near, double margin) {
  int64_t lo[3], hi[3];
  if (!crater_grid_box(g, px, reach, lo, hi)) return;
  CRATER_GRID_BOX_SLOTS(g, lo, hi, s) {
    int64_t i = g->cell_particles[s];
    const double *xi = &p->x[3 * i];
    double d[3] = {px[0] - xi[0], px[1] - xi[1], px[2] - xi[2]};
    double dist2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    double sum = rp + p->radius[i];
    crater_hammer_touch hit = {i, k};
    if (near && dist2 < (sum + margin) * (sum + margin)) crater_array_push(*near, hit);
    if (dist2 >= sum * sum || dist2 == 0.0) continue;
    crater_array_push(*out, hit);
  }
}

/* Multi-rate: how far the near pairs reach beyond touching. Inside a step a grain stays within
 * half a skin of where the pair list was built, so within a skin of where the step's first
 * search saw it; the pebbles are searched again once one has moved half a skin. */
static double near_margin(const crater_model *model) { return 1.5 * model->skin; }

static void search_begin(crater_state *state, const crater_model *model, int parts) {
  crater_hammer *h = &state->hammer;
  if (parts > model->hammer.pebbles) parts = model->hammer.pebbles > 0 ? model->hammer.pebbles : 1;
  if (parts > h->found_capacity) {
    h->found = crater_realloc(h->found, (size_t)parts * sizeof *h->found);
    memset(h->found + h->found_capacity, 0, (size_t)(parts - h->found_capacity) * sizeof *h->found);
    h->near = crater_realloc(h->near, (size_t)parts * sizeof *h->near);
    memset(h->near + h->found_capacity, 0, (size_t)(parts - h->found_capacity) * sizeof *h->near);
    h->found_capacity = parts;
  }
  h->found_parts = parts;
}

/* Run `part` of the pebbles: those of [pebbles * part / parts, pebbles * (part + 1) / parts). */
static void search_part(crater_state *state, const crater_model *model, int part) {
  crater_hammer *h = &state->hammer;
  const crater_hammer_model *hm = &model->hammer;
  if (part >= h->found_parts) return; /* fewer runs than threads: more threads than pebbles */
  crater_hammer_touch_list *out = h->found + part;
  out->count = 0;
  /* multi-rate: the near pairs too, for the later sub-steps */
  const int multirate = state->levels.active;
  crater_hammer_touch_list *near = multirate ? h->near + part : NULL;
  double margin = multirate ? near_margin(model) : 0.0;
  if (near) near->count = 0;
  double reach = hm->pebble_radius + state->max_radius + (multirate ? margin : model->skin);
  for (int k = hm->pebbles * part / h->found_parts; k < hm->pebbles * (part + 1) / h->found_parts; k++)
    find_touching(&state->particles, &state->grid, &h->pebble_x[3 * k], hm->pebble_radius, reach, k, out, near,
                  margin);
}

/* the search as a job of the force stage: a run of pebbles per range */
static int search_job_begin(crater_state *state, const crater_model *model, int ranges) {
  if (!state->hammer.active) return 0;
  search_begin(state, model, ranges);
  return 1;
}

static void search_job_part(crater_state *state, const crater_model *model, int range, int64_t first, int64_t last) {
  (void)first, (void)last;
  search_part(state, model, range);
}

const crater_range_job crater_hammer_search_job = {"hammer search", search_job_begin, search_job_part, NULL};

void crater_hammer_contacts(crater_state *state, const crater_model *model) {
  crater_hammer *h = &state->hammer;
  const crater_hammer_model *hm = &model->hammer;
  if (!h->active) return;
  const crater_particles *p = &state->particles;
  /* multi-rate: the hammer and its wall contacts step every sub-step, its contacts with grains
   * at the grains' levels (apply_hammer_contact); the stored energy is measured at sub-step 0,
   * where every contact steps */
  const crater_levels *lv = &state->levels;
  const int multirate = lv->active, measure = !multirate || lv->sub == 0;
  const double dt = multirate ? lv->dt[lv->top] : state->dt;
  memset(h->f, 0, sizeof h->f);
  memset(h->t, 0, sizeof h->t);
  h->particle_force_z = 0.0;
  crater_contact_energy e = {0, 0, 0};

  /* this step's list becomes last step's */
  {
    crater_hammer_contact_list tmp = h->contacts_prev;
    h->contacts_prev = h->contacts;
    h->contacts = tmp;
    h->contacts.count = 0;
  }
  /* index of last step's contacts by (particle id, pebble) */
  size_t nprev = h->contacts_prev.count, size = 16;
  while (size < 2 * nprev + 1) size *= 2;
  if (size > h->lookup_capacity) {
    free(h->lookup);
    h->lookup = crater_alloc(size * sizeof(slot));
    h->lookup_capacity = size;
  }
  slot *table = h->lookup;
  for (size_t k = 0; k < size; k++) table[k].id = -1;
  for (size_t k = 0; k < nprev; k++) {
    const crater_hammer_contact *c = &h->contacts_prev.data[k];
    size_t s = slot_hash(c->particle_id, c->pebble) & (size - 1);
    while (table[s].id != -1) s = (s + 1) & (size - 1);
    table[s].id = c->particle_id, table[s].pebble = c->pebble, table[s].index = (int32_t)k;
  }
  /* multi-rate: a grain off its step keeps its contacts as they are (they step with it) */
  if (multirate && lv->sub > 0)
    for (size_t k = 0; k < nprev; k++) {
      const crater_hammer_contact *c = &h->contacts_prev.data[k];
      int64_t i = p->index_of_id[c->particle_id];
      if (i >= 0 && p->level[i] < lv->due) crater_array_push(h->contacts, *c);
    }

  /* the touching (pebble, particle) pairs in pebble order, then grid order: searched in runs
   * of pebbles (on the force stage's threads, or here), the runs joined in order; applied
   * serially */
  if (h->found_parts == 0) {
    search_begin(state, model, 1);
    search_part(state, model, 0);
  }
  crater_hammer_touch_list *found = h->found;
  const int parts = h->found_parts;
  h->found_parts = 0;
  const crater_domain *dom = &state->domain;
  h->shares.count = 0;
  for (int t = 0; t < parts; t++) {
    for (size_t m = 0; m < found[t].count; m++) {
      int k = found[t].data[m].pebble;
      int64_t i = found[t].data[m].particle;
      if (multirate && p->level[i] < lv->due) continue; /* off its step: kept above */
      if (crater_is_ghost(state, i)) continue;          /* a split bed: its own rank's contact */
      double buf[3];
      const double *px = &h->pebble_x[3 * k], *xi = multirate ? crater_levels_position(state, i, buf) : &p->x[3 * i];
      double d[3] = {px[0] - xi[0], px[1] - xi[1], px[2] - xi[2]};
      double dist2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
      double sum = hm->pebble_radius + p->radius[i];
      double dist = sqrt(dist2), inv = 1.0 / dist;
      double n[3] = {d[0] * inv, d[1] * inv, d[2] * inv};
      /* the contact point divides the line of centres in the ratio of the radii */
      double arm = hm->pebble_radius * dist / sum;
      double c[3] = {px[0] - arm * n[0], px[1] - arm * n[1], px[2] - arm * n[2]};
      crater_hammer_contact hc = {p->id[i], k, {0, 0, 0}, 0.0, {0, 0, 0}};
      size_t slot_at = slot_hash(hc.particle_id, k) & (size - 1);
      while (table[slot_at].id != -1) {
        if (table[slot_at].id == hc.particle_id && table[slot_at].pebble == k) {
          const crater_hammer_contact *old = &h->contacts_prev.data[table[slot_at].index];
          memcpy(hc.shear, old->shear, sizeof hc.shear);
          memcpy(hc.roll, old->roll, sizeof hc.roll);
          hc.dmax = old->dmax;
          break;
        }
        slot_at = (slot_at + 1) & (size - 1);
      }
      crater_hammer_share share;
      apply_hammer_contact(state, i, xi, n, sum - dist, c, hm->pebble_radius, hc.shear, hc.roll, &hc.dmax,
                           &model->hammer_law, multirate, &share);
      crater_hammer_key(state, k, i, share.key);
      crater_array_push(h->shares, share);
      crater_array_push(h->contacts, hc);
    }
  }
  /* the hammer's side, in the one-process order: every rank's shares, sorted by their key */
  {
    crater_hammer_share *shares = h->shares.data;
    int64_t count = (int64_t)h->shares.count;
    if (dom->ops) {
      shares = dom->ops->gather(dom, h->shares.data, count, sizeof *shares, &count);
      qsort(shares, (size_t)count, sizeof *shares, crater_hammer_key_order);
    }
    const int rolling = model->hammer_law.roll_friction > 0.0;
    for (int64_t m = 0; m < count; m++) hammer_take(h, &shares[m], rolling, &e);
  }

  /* pebbles against the platen and the cylinder wall */
  crater_contact_energy ew = {0, 0, 0};
  for (int k = 0; k < hm->pebbles; k++) {
    const double *px = &h->pebble_x[3 * k];
    double rp = hm->pebble_radius;
    for (int wall = 0; wall < 2; wall++) {
      double n[3] = {0, 0, -1}, overlap = crater_platen_overlap(px, rp);
      if (wall == 1) {
        double rho = crater_axis_distance(px);
        overlap = crater_cylinder_overlap(model->container_radius, rho, rp);
        if (rho > 0) crater_cylinder_normal(px, rho, n);
      }
      double *shear = &h->wall_shear[6 * k + 3 * wall], *dmax = &h->wall_dmax[2 * k + wall];
      if (!(model->walls & (wall ? CRATER_WALL_CYLINDER : CRATER_WALL_PLATEN)) || overlap <= 0.0) {
        *dmax = 0.0;
        shear[0] = shear[1] = shear[2] = 0.0;
        continue;
      }
      double c[3] = {px[0] + rp * n[0], px[1] + rp * n[1], px[2] + rp * n[2]};
      double arm[3] = {c[0] - h->x[0], c[1] - h->x[1], c[2] - h->x[2]}, vh[3];
      crater_cross(h->w, arm, vh);
      double vrel[3] = {-(h->v[0] + vh[0]), -(h->v[1] + vh[1]), -(h->v[2] + vh[2])};
      double force[3], th[3];
      crater_contact_force(&model->wall_law, n, overlap, vrel, dt, shear, dmax, force, &ew);
      crater_cross(arm, force, th);
      for (int c2 = 0; c2 < 3; c2++) h->f[c2] += force[c2], h->t[c2] += th[c2];
    }
  }
  if (measure) {
    h->elastic = e.elastic + ew.elastic;
    state->step_energy[TERM_ELASTIC] += h->elastic;
  }
  if (multirate) h->impulse_z += h->particle_force_z * dt;
  state->step_energy[TERM_HYSTERESIS] += e.hysteresis + ew.hysteresis;
  state->step_energy[TERM_FRICTION] += e.friction + ew.friction;
}


void crater_hammer_integrate(crater_state *state, const crater_model *model) {
  crater_hammer *h = &state->hammer;
  const crater_hammer_model *hm = &model->hammer;
  if (!h->active) return;
  /* multi-rate: every sub-step; kinetic and potential energy measured at sub-step 0 */
  const crater_levels *lv = &state->levels;
  const int multirate = lv->active, measure = !multirate || lv->sub == 0;
  const double dt = multirate ? lv->dt[lv->top] : state->dt, M = hm->mass, alpha = hm->damping;
  const double *g = model->gravity_vector;
  double kinetic = 0.0, damping_work = 0.0;
  if (hm->guided) {
    /* the guide takes the sideways force and every torque; it does no work */
    h->f[0] = h->f[1] = 0.0;
    h->t[0] = h->t[1] = h->t[2] = 0.0;
  }
  for (int c = 0; c < 3; c++) {
    h->f[c] += hm->guided && c < 2 ? 0.0 : M * g[c];
    double fd = crater_local_damping(h->f[c], h->v[c], alpha);
    double v_old = h->v[c], v_new = v_old + dt * fd / M;
    damping_work += (fd - h->f[c]) * 0.5 * (v_old + v_new);
    kinetic += 0.5 * M * v_old * v_new;
    h->v[c] = v_new;
  }
  /* rotation: L += dt T (damped with w), w = R I^-1 R^T L */
  double w_old[3] = {h->w[0], h->w[1], h->w[2]};
  double L_old[3] = {h->angular_momentum[0], h->angular_momentum[1], h->angular_momentum[2]};
  double td[3];
  for (int c = 0; c < 3; c++) {
    td[c] = crater_local_damping(h->t[c], h->w[c], alpha);
    h->angular_momentum[c] += dt * td[c];
  }
  double Lb[3], wb[3];
  crater_quat_conj_rotate(h->q, h->angular_momentum, Lb);
  for (int c = 0; c < 3; c++) wb[c] = Lb[c] / hm->inertia[c];
  crater_quat_rotate(h->q, wb, h->w);
  for (int c = 0; c < 3; c++) {
    damping_work += (td[c] - h->t[c]) * 0.5 * (w_old[c] + h->w[c]);
    kinetic += 0.25 * (w_old[c] * h->angular_momentum[c] + h->w[c] * L_old[c]);
  }
  if (measure) {
    state->step_energy[TERM_KINETIC] += kinetic;
    state->step_energy[TERM_POTENTIAL] -= M * (g[0] * h->x[0] + g[1] * h->x[1] + g[2] * h->x[2]);
  }
  state->step_energy[TERM_DAMPING] -= damping_work * dt;
  /* positions to n + 1 */
  for (int c = 0; c < 3; c++) h->x[c] += dt * h->v[c];
  crater_quat_turn(h->q, h->w, dt);
  update_pebbles(h, hm);
}

/* ---- multi-rate: the later sub-steps ---- */

/* The near pairs are good while no pebble has moved half a skin since they were found. */
static int near_still_valid(const crater_hammer *h, const crater_model *model) {
  if (!h->near_valid) return 0;
  double limit = 0.5 * model->skin;
  for (int k = 0; k < model->hammer.pebbles; k++) {
    const double *a = &h->pebble_x[3 * k], *b = &h->near_pebble_x[3 * k];
    double d[3] = {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
    if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > limit * limit) return 0;
  }
  return 1;
}

void crater_hammer_near_found(crater_state *state, const crater_model *model) {
  crater_hammer *h = &state->hammer;
  if (!h->active) return;
  if (!h->near_pebble_x) h->near_pebble_x = crater_alloc((size_t)model->hammer.pebbles * 3 * sizeof(double));
  memcpy(h->near_pebble_x, h->pebble_x, (size_t)model->hammer.pebbles * 3 * sizeof(double));
  h->near_parts = h->found_parts;
  h->near_valid = h->found_parts > 0;
}

void crater_hammer_near_forget(crater_state *state) { state->hammer.near_valid = 0; }

/* The touching pairs of a later sub-step, among the near pairs of the step's first search, in
 * its order, so the list is the one a search of the grid would give (a full search, 88 pebbles
 * each sub-step, took a third of a breaking blow's time on a small bed); the grid is searched
 * again when the pebbles have moved too far or the pair list was updated. Only the grains that
 * step now: the others keep their contacts. */
void crater_hammer_contacts_substep(crater_state *state, const crater_model *model) {
  crater_hammer *h = &state->hammer;
  if (!h->active) return;
  const crater_particles *p = &state->particles;
  const crater_hammer_model *hm = &model->hammer;
  const crater_levels *lv = &state->levels;
  if (!near_still_valid(h, model)) {
    search_begin(state, model, 1);
    search_part(state, model, 0);
    crater_hammer_near_found(state, model);
    crater_hammer_contacts(state, model);
    return;
  }
  search_begin(state, model, 1);
  crater_hammer_touch_list *out = h->found;
  out->count = 0;
  for (int t = 0; t < h->near_parts; t++)
    for (size_t m = 0; m < h->near[t].count; m++) {
      int64_t i = h->near[t].data[m].particle;
      if (p->level[i] < lv->due) continue; /* off its step */
      int k = h->near[t].data[m].pebble;
      double buf[3];
      const double *xi = crater_levels_position(state, i, buf), *px = &h->pebble_x[3 * k];
      double d[3] = {px[0] - xi[0], px[1] - xi[1], px[2] - xi[2]};
      double dist2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
      double sum = hm->pebble_radius + p->radius[i];
      if (dist2 >= sum * sum || dist2 == 0.0) continue;
      crater_array_push(*out, h->near[t].data[m]);
    }
  crater_hammer_contacts(state, model);
}
