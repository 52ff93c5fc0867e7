/* The state's storage: the field tables, and everything that grows, moves, reorders and
 * frees the state's arrays through them. */
#include "engine/state.h"

#include <stdlib.h>
#include <string.h>

#include "engine/threads.h"

#define D sizeof(double)
#define PARTICLE(name, size, since) {#name, offsetof(crater_particles, name), size, since, CRATER_FIELD_PLAIN, 0}
#define PARTICLE_ROLLING(name, size, since) \
  {#name, offsetof(crater_particles, name), size, since, CRATER_FIELD_PLAIN, CRATER_HOLD_ROLLING}
#define SPARSE_LEVELS(name, size, since) \
  {#name, offsetof(crater_particles, name), size, since, CRATER_FIELD_SPARSE, CRATER_HOLD_LEVELS}
const crater_field crater_particle_fields[] = {
    PARTICLE(x, 3 * D, 2),
    PARTICLE(v, 3 * D, 2),
    PARTICLE(w, 3 * D, 2),
    PARTICLE(f, 3 * D, 2),
    PARTICLE(t, 3 * D, 2),
    PARTICLE(radius, D, 2),
    PARTICLE(mass, D, 2),
    PARTICLE(inv_mass, D, 2),
    PARTICLE(inv_inertia, D, 2),
    PARTICLE(platen_shear, 3 * D, 2),
    PARTICLE(platen_dmax, D, 2),
    PARTICLE(cylinder_shear, 3 * D, 2),
    PARTICLE(cylinder_dmax, D, 2),
    PARTICLE_ROLLING(platen_roll, 3 * D, 4),
    PARTICLE_ROLLING(cylinder_roll, 3 * D, 4),
    PARTICLE(id, sizeof(int64_t), 2),
    PARTICLE(parent, sizeof(int64_t), 2),
    PARTICLE(generation, sizeof(int32_t), 2),
    PARTICLE(birth_time, D, 2),
    PARTICLE(x_ref, 3 * D, 2),
    PARTICLE(strength, D, 2),
    PARTICLE(x_build, 3 * D, 2),
    /* multi-rate: the levels and the kicks the next step needs, saved only by the files of a
     * multi-rate run that has some (version 5) */
    SPARSE_LEVELS(level, 1, 5),
    SPARSE_LEVELS(kickable, 1, 5),
    SPARSE_LEVELS(impulse, 6 * D, 5),
    SPARSE_LEVELS(kick_moment, CRATER_MAX_LEVELS * 6 * D, 5),
    SPARSE_LEVELS(kick_epoch, CRATER_MAX_LEVELS * sizeof(int64_t), 5),
};
const int crater_particle_field_count = (int)(sizeof crater_particle_fields / sizeof crater_particle_fields[0]);

#define PAIR(name, size, since, kind) {#name, offsetof(crater_pairs, name), size, since, kind, 0}
#define PAIR_ROLLING(name, size, since, kind) {#name, offsetof(crater_pairs, name), size, since, kind, CRATER_HOLD_ROLLING}
const crater_field crater_pair_fields[] = {
    PAIR(a, sizeof(int32_t), 2, CRATER_FIELD_PAIR),
    PAIR(b, sizeof(int32_t), 2, CRATER_FIELD_PAIR),
    PAIR(shear, 3 * D, 2, CRATER_FIELD_HISTORY),
    PAIR_ROLLING(roll, 3 * D, 4, CRATER_FIELD_HISTORY),
    PAIR(dmax, D, 2, CRATER_FIELD_HISTORY),
    PAIR(offset, D, 3, CRATER_FIELD_HISTORY),
    PAIR(offset_drop, D, 0, CRATER_FIELD_STEP),
};
const int crater_pair_field_count = (int)(sizeof crater_pair_fields / sizeof crater_pair_fields[0]);
#undef D

/* One element of es bytes; the fixed sizes let the compiler copy without a call. */
static inline void copy_element(char *to, const char *from, size_t es) {
  switch (es) {
  case 4: memcpy(to, from, 4); break;
  case 8: memcpy(to, from, 8); break;
  case 24: memcpy(to, from, 24); break;
  default: memcpy(to, from, es);
  }
}

/* Every array of a table that is held (held_with within `held`) reallocated to hold cap
 * elements, larger or smaller. */
static void fields_resize(void *owner, const crater_field *fields, int nf, unsigned held, int64_t *capacity,
                          int64_t cap) {
  for (int k = 0; k < nf; k++) {
    if (fields[k].held_with & ~held) continue;
    void **data = crater_field_data(owner, &fields[k]);
    *data = crater_realloc(*data, (size_t)cap * fields[k].element_size);
  }
  *capacity = cap;
}

/* Grows every held array of a table to hold `need` elements: from `first`, doubling. */
static void fields_reserve(void *owner, const crater_field *fields, int nf, unsigned held, int64_t *capacity,
                           int64_t need, int64_t first) {
  if (need <= *capacity) return;
  int64_t cap = *capacity ? *capacity : first;
  while (cap < need) cap *= 2;
  fields_resize(owner, fields, nf, held, capacity, cap);
}

/* The arrays of the `bits` a table does not hold yet, zero, at its capacity. */
static void fields_hold(void *owner, const crater_field *fields, int nf, unsigned *held, unsigned bits,
                        int64_t capacity) {
  unsigned fresh = bits & ~*held;
  if (!fresh) return;
  *held |= fresh;
  for (int k = 0; k < nf; k++)
    if ((fields[k].held_with & fresh) && capacity > 0)
      *crater_field_data(owner, &fields[k]) = crater_calloc((size_t)capacity, fields[k].element_size);
}

static void fields_free(void *owner, const crater_field *fields, int nf) {
  for (int k = 0; k < nf; k++) free(*crater_field_data(owner, &fields[k]));
}

/* ---- particles ---- */

void crater_particles_reserve(crater_particles *p, int64_t capacity) {
  fields_reserve(p, crater_particle_fields, crater_particle_field_count, p->held, &p->capacity, capacity, 256);
}

void crater_particles_fit(crater_particles *p) {
  const int64_t need = p->count + p->count / 4;
  if (p->capacity <= 256 || p->capacity <= p->count + p->count / 2) return;
  fields_resize(p, crater_particle_fields, crater_particle_field_count, p->held, &p->capacity, need > 256 ? need : 256);
}

static void set_mass(crater_particles *p, int64_t i, double density) {
  double r = p->radius[i];
  double m = density * (4.0 / 3.0) * CRATER_PI * r * r * r;
  p->mass[i] = m;
  p->inv_mass[i] = 1.0 / m;
  p->inv_inertia[i] = 1.0 / (0.4 * m * r * r);
}

int64_t crater_particle_add(crater_state *state, const crater_model *model, const double x[3],
                            double radius) {
  crater_particles *p = &state->particles;
  crater_particles_reserve(p, p->count + 1);
  int64_t i = p->count++;
  for (int k = 0; k < crater_particle_field_count; k++) {
    const crater_field *f = &crater_particle_fields[k];
    char *data = *crater_field_data(p, f);
    if (data) memset(data + (size_t)i * f->element_size, 0, f->element_size);
  }
  memcpy(&p->x[3 * i], x, 3 * sizeof(double));
  memcpy(&p->x_ref[3 * i], x, 3 * sizeof(double));
  memcpy(&p->x_build[3 * i], x, 3 * sizeof(double));
  p->radius[i] = radius;
  set_mass(p, i, model->density);
  p->parent[i] = -1;
  p->strength[i] = 1.0;
  p->birth_time[i] = state->time;
  if (p->next_id >= p->id_capacity) {
    int64_t cap = p->id_capacity ? 2 * p->id_capacity : 1024;
    p->index_of_id = crater_realloc(p->index_of_id, (size_t)cap * sizeof(int64_t));
    p->id_capacity = cap;
  }
  p->id[i] = p->next_id;
  p->index_of_id[p->next_id++] = i;
  if (radius > state->max_radius) state->max_radius = radius;
  state->need_rebuild = 1;
  return i;
}

void crater_particle_remove(crater_state *state, int64_t index) {
  crater_particles *p = &state->particles;
  int64_t last = p->count - 1;
  p->index_of_id[p->id[index]] = -1;
  if (index != last) {
    for (int k = 0; k < crater_particle_field_count; k++) {
      const crater_field *f = &crater_particle_fields[k];
      char *data = *crater_field_data(p, f);
      size_t es = f->element_size;
      if (data) memcpy(data + (size_t)index * es, data + (size_t)last * es, es);
    }
    p->index_of_id[p->id[index]] = index;
  }
  p->count--;
  state->need_rebuild = 1;
}

void crater_particles_permute(crater_state *state, const int64_t *order) {
  crater_particles *p = &state->particles;
  crater_neighbor_scratch *ns = &state->neighbor;
  int64_t n = p->count;
  size_t max_es = 0;
  for (int k = 0; k < crater_particle_field_count; k++)
    if (crater_particle_fields[k].element_size > max_es) max_es = crater_particle_fields[k].element_size;
  if ((size_t)n * max_es > ns->permute_bytes) {
    ns->permute_bytes = (size_t)p->capacity * max_es;
    free(ns->permute);
    ns->permute = crater_alloc(ns->permute_bytes);
  }
  char *scratch = ns->permute;
  for (int k = 0; k < crater_particle_field_count; k++) {
    const crater_field *f = &crater_particle_fields[k];
    size_t es = f->element_size;
    char *data = *crater_field_data(p, f);
    if (!data) continue;
#pragma omp parallel for schedule(static) num_threads(crater_threads_for(n))
    for (int64_t i = 0; i < n; i++) memcpy(scratch + (size_t)i * es, data + (size_t)order[i] * es, es);
    memcpy(data, scratch, (size_t)n * es);
  }
  for (int64_t i = 0; i < n; i++) p->index_of_id[p->id[i]] = i;
}

/* ---- pairs ---- */

void crater_pairs_reserve(crater_pairs *pr, int64_t count) {
  fields_reserve(pr, crater_pair_fields, crater_pair_field_count, pr->held, &pr->capacity, count, 1024);
}

void crater_pairs_free(crater_pairs *pr) {
  fields_free(pr, crater_pair_fields, crater_pair_field_count);
  memset(pr, 0, sizeof *pr);
}

/* crater_pairs_copy, and its restrictions to the history */
enum { COPY_ALL, COPY_HISTORY, CLEAR_HISTORY };

static void pair_fields_set(crater_pairs *dst, int64_t i, const crater_pairs *src, int64_t j, int what) {
  for (int k = 0; k < crater_pair_field_count; k++) {
    const crater_field *f = &crater_pair_fields[k];
    size_t es = f->element_size;
    char *to_data = *crater_field_data(dst, f);
    if (!to_data) continue; /* an array dst does not hold */
    char *to = to_data + (size_t)i * es;
    const char *from = src ? *crater_field_data((void *)src, f) : NULL;
    if (from && (what == COPY_ALL || (what == COPY_HISTORY && f->kind == CRATER_FIELD_HISTORY)))
      copy_element(to, from + (size_t)j * es, es);
    else if (f->kind != CRATER_FIELD_PAIR)
      memset(to, 0, es);
  }
}

void crater_pairs_copy(crater_pairs *dst, int64_t i, const crater_pairs *src, int64_t j) {
  pair_fields_set(dst, i, src, j, COPY_ALL);
}

void crater_pairs_move(crater_pairs *pr, int64_t to, int64_t from, int64_t count) {
  if (count <= 0 || to == from) return;
  for (int k = 0; k < crater_pair_field_count; k++) {
    const crater_field *f = &crater_pair_fields[k];
    char *data = *crater_field_data(pr, f);
    if (data) memmove(data + (size_t)to * f->element_size, data + (size_t)from * f->element_size,
                      (size_t)count * f->element_size);
  }
}

void crater_pairs_take_history(crater_pairs *dst, int64_t i, const crater_pairs *src, int64_t j) {
  pair_fields_set(dst, i, src, j, COPY_HISTORY);
}

void crater_pairs_clear_history(crater_pairs *pr, int64_t i) { pair_fields_set(pr, i, NULL, 0, CLEAR_HISTORY); }

/* ---- the whole state ---- */

void crater_block_sums_reserve(crater_state *state, int64_t blocks, int terms) {
  int64_t need = blocks * terms;
  if (need > state->block_capacity) {
    state->block_sums = crater_realloc(state->block_sums, (size_t)need * sizeof(double));
    state->block_capacity = need;
  }
}

void crater_state_init(crater_state *state) {
  memset(state, 0, sizeof *state);
  state->levels.pairs_version = -1;
}

int crater_model_rolling(const crater_model *model) {
  return model->particle_law.roll_friction > 0.0 || model->wall_law.roll_friction > 0.0 ||
         model->hammer_law.roll_friction > 0.0;
}

unsigned crater_model_holds(const crater_model *model) {
  return (crater_model_rolling(model) ? CRATER_HOLD_ROLLING : 0u) | (model->levels > 0 ? CRATER_HOLD_LEVELS : 0u);
}

void crater_state_hold(crater_state *state, unsigned bits) {
  crater_particles *p = &state->particles;
  fields_hold(p, crater_particle_fields, crater_particle_field_count, &p->held, bits, p->capacity);
  crater_pairs *lists[] = {&state->pairs, &state->history.entry, &state->neighbor.before};
  for (size_t l = 0; l < sizeof lists / sizeof lists[0]; l++)
    fields_hold(lists[l], crater_pair_fields, crater_pair_field_count, &lists[l]->held, bits, lists[l]->capacity);
}

void crater_state_free(crater_state *state) {
  fields_free(&state->particles, crater_particle_fields, crater_particle_field_count);
  free(state->particles.index_of_id);
  crater_pairs_free(&state->pairs);
  crater_relax *rx = &state->relax;
  free(rx->pairs), free(rx->slack), free(rx->range_live), free(rx->scan_start);
  crater_force_plan *pl = &state->plan;
  free(pl->cut), free(pl->cut_pair), free(pl->range_seconds), free(pl->old_cut);
  free(pl->cross), free(pl->cross_fm), free(pl->cross_e), free(pl->cross_on), free(pl->job_seconds);
  free(pl->incoming_done);
  crater_integrate_plan *ip = &state->integrate_plan;
  free(ip->cut), free(ip->old_cut), free(ip->seconds);
  crater_grid *g = &state->grid;
  free(g->cell_start), free(g->cell_fill), free(g->cell_particles), free(g->cell_of);
  crater_history *hs = &state->history;
  free(hs->start), free(hs->other), free(hs->old_index);
  crater_pairs_free(&hs->entry);
  crater_neighbor_scratch *ns = &state->neighbor;
  for (int t = 0; t < ns->found_threads; t++) free(ns->found[t].a), free(ns->found[t].b);
  free(ns->found), free(ns->permute), free(ns->moved), free(ns->flag), free(ns->old), free(ns->fresh);
  crater_pairs_free(&ns->before);
  free(state->block_sums);
  crater_levels *lv = &state->levels;
  free(lv->pair_level), free(lv->slow_bits), free(lv->pairs), free(lv->pair_relax), free(lv->grains);
  free(lv->kick), free(lv->kicked), free(lv->kick_on), free(lv->pair_terms), free(lv->sum_rows), free(lv->list_counts);
  crater_hammer *h = &state->hammer;
  free(h->pebble_x), free(h->wall_shear), free(h->wall_dmax), free(h->lookup);
  crater_array_free(h->shares);
  for (int t = 0; t < h->found_capacity; t++) {
    crater_array_free(h->found[t]);
    crater_array_free(h->near[t]);
  }
  free(h->found), free(h->near), free(h->near_pebble_x);
  crater_array_free(h->contacts);
  crater_array_free(h->contacts_prev);
  memset(state, 0, sizeof *state);
}
