#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <omp.h>

#include "engine/engine.h"
#include "engine/internal.h"

crater_contact_law crater_contact_law_make(double k_mean, double rh, double k_shear, double friction) {
  crater_contact_law law;
  law.k_load = 2.0 * rh * k_mean / (1.0 + rh);
  law.k_unload = 2.0 * k_mean / (1.0 + rh);
  law.rh = rh;
  law.k_shear = k_shear;
  law.friction = friction;
  law.half_compliance_unload = 0.5 / law.k_unload;
  law.half_compliance_shear = k_shear > 0.0 ? 0.5 / k_shear : 0.0;
  law.roll_friction = 0.0;
  return law;
}

double crater_effective_modulus(double e1, double nu1, double e2, double nu2) {
  return 1.0 / ((1.0 - nu1 * nu1) / e1 + (1.0 - nu2 * nu2) / e2);
}

double crater_sigma_lim(const crater_strength_model *s, double diameter) {
  return s->sigma_lim0 * pow(diameter / s->d0, -3.0 / s->weibull_m);
}

double crater_force_limit(const crater_strength_model *s, double diameter, double r_eff, double e_eff) {
  return crater_force_limit_at(crater_sigma_lim(s, diameter), r_eff, e_eff);
}

void crater_model_free(crater_model *model) { crater_hammer_model_free(&model->hammer); }

/* Threads are worth their fork and barrier only with enough particles per thread; below that
 * the one-thread path runs. Both paths give bit-identical results, so this changes speed only. */
static int64_t thread_grain = CRATER_MIN_PARTICLES_PER_THREAD;

void crater_engine_set_thread_grain(int64_t particles_per_thread) {
  thread_grain = particles_per_thread > 0 ? particles_per_thread : 1;
}

int crater_threads_for(int64_t particles) {
  int threads = omp_get_max_threads();
  return particles >= thread_grain * 2 ? threads : 1;
}

int crater_particle_fields(crater_particles *p, crater_field *out, int max) {
  const size_t d = sizeof(double);
  crater_field fields[] = {
      {"x", (void **)&p->x, 3 * d},
      {"v", (void **)&p->v, 3 * d},
      {"w", (void **)&p->w, 3 * d},
      {"f", (void **)&p->f, 3 * d},
      {"t", (void **)&p->t, 3 * d},
      {"radius", (void **)&p->radius, d},
      {"mass", (void **)&p->mass, d},
      {"inv_mass", (void **)&p->inv_mass, d},
      {"inv_inertia", (void **)&p->inv_inertia, d},
      {"platen_shear", (void **)&p->platen_shear, 3 * d},
      {"platen_dmax", (void **)&p->platen_dmax, d},
      {"cylinder_shear", (void **)&p->cylinder_shear, 3 * d},
      {"cylinder_dmax", (void **)&p->cylinder_dmax, d},
      {"platen_roll", (void **)&p->platen_roll, 3 * d},
      {"cylinder_roll", (void **)&p->cylinder_roll, 3 * d},
      {"id", (void **)&p->id, sizeof(int64_t)},
      {"parent", (void **)&p->parent, sizeof(int64_t)},
      {"generation", (void **)&p->generation, sizeof(int32_t)},
      {"birth_time", (void **)&p->birth_time, d},
      {"x_ref", (void **)&p->x_ref, 3 * d},
      {"strength", (void **)&p->strength, d},
      {"x_build", (void **)&p->x_build, 3 * d},
  };
  int n = (int)(sizeof fields / sizeof fields[0]);
  if (n > max) n = max;
  memcpy(out, fields, (size_t)n * sizeof fields[0]);
  return n;
}

void crater_particles_reserve(crater_particles *p, int64_t capacity) {
  if (capacity <= p->capacity) return;
  int64_t cap = p->capacity ? p->capacity : 256;
  while (cap < capacity) cap *= 2;
  crater_field fields[32];
  int nf = crater_particle_fields(p, fields, 32);
  for (int k = 0; k < nf; k++)
    *fields[k].data = crater_realloc(*fields[k].data, (size_t)cap * fields[k].element_size);
  p->capacity = cap;
}

void crater_state_init(crater_state *state) { memset(state, 0, sizeof *state); }

void crater_state_free(crater_state *state) {
  crater_field fields[32];
  int nf = crater_particle_fields(&state->particles, fields, 32);
  for (int k = 0; k < nf; k++) free(*fields[k].data);
  free(state->particles.index_of_id);
  crater_pairs *pr = &state->pairs;
  free(pr->a), free(pr->b), free(pr->shear), free(pr->dmax), free(pr->roll), free(pr->cut), free(pr->cut_pair), free(pr->range_seconds), free(pr->range_live);
  free(pr->cross), free(pr->cross_fm), free(pr->cross_e), free(pr->cross_on), free(pr->offset), free(pr->offset_drop), free(pr->relax_pairs), free(pr->relax_slack);
  crater_grid *g = &state->grid;
  free(g->cell_start), free(g->cell_particles), free(g->cell_of);
  free(state->block_sums);
  crater_hammer *h = &state->hammer;
  free(h->pebble_x), free(h->wall_shear), free(h->wall_dmax), free(h->lookup);
  crater_hammer_search_free(h);
  crater_array_free(h->contacts);
  crater_array_free(h->contacts_prev);
  memset(state, 0, sizeof *state);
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
  crater_field fields[32];
  int nf = crater_particle_fields(p, fields, 32);
  for (int k = 0; k < nf; k++)
    memset((char *)*fields[k].data + (size_t)i * fields[k].element_size, 0, fields[k].element_size);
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
    crater_field fields[32];
    int nf = crater_particle_fields(p, fields, 32);
    for (int k = 0; k < nf; k++) {
      size_t es = fields[k].element_size;
      memcpy((char *)*fields[k].data + (size_t)index * es, (char *)*fields[k].data + (size_t)last * es, es);
    }
    p->index_of_id[p->id[index]] = index;
  }
  p->count--;
  state->need_rebuild = 1;
}

void crater_particles_permute(crater_state *state, const int64_t *order) {
  crater_particles *p = &state->particles;
  int64_t n = p->count;
  crater_field fields[32];
  int nf = crater_particle_fields(p, fields, 32);
  size_t max_es = 0;
  for (int k = 0; k < nf; k++)
    if (fields[k].element_size > max_es) max_es = fields[k].element_size;
  char *scratch = crater_alloc((size_t)n * max_es);
  for (int k = 0; k < nf; k++) {
    size_t es = fields[k].element_size;
    char *data = *fields[k].data;
#pragma omp parallel for schedule(static) num_threads(crater_threads_for(n))
    for (int64_t i = 0; i < n; i++) memcpy(scratch + (size_t)i * es, data + (size_t)order[i] * es, es);
    memcpy(data, scratch, (size_t)n * es);
  }
  free(scratch);
  for (int64_t i = 0; i < n; i++) p->index_of_id[p->id[i]] = i;
}

void crater_block_sums_reserve(crater_state *state, int64_t blocks, int terms) {
  int64_t need = blocks * terms;
  if (need > state->block_capacity) {
    state->block_sums = crater_realloc(state->block_sums, (size_t)need * sizeof(double));
    state->block_capacity = need;
  }
}

double crater_stable_dt(const crater_state *state, const crater_model *model) {
  const crater_particles *p = &state->particles;
  double k_free = model->particle_law.k_unload;
  if (model->hammer.pebbles > 0 && model->hammer_law.k_unload > k_free) k_free = model->hammer_law.k_unload;
  double k_wall = model->walls && model->wall_law.k_unload > k_free ? model->wall_law.k_unload : k_free;
  int platen = (model->walls & CRATER_WALL_PLATEN) != 0, cylinder = (model->walls & CRATER_WALL_CYLINDER) != 0;
  double reach = model->skin, best = INFINITY; /* min of m_i / k_max,i */
  for (int64_t i = 0; i < p->count; i++) {
    double k = k_free;
    if (k_wall > k_free) {
      const double *x = &p->x[3 * i];
      double r = p->radius[i];
      if ((platen && x[2] - r < reach) ||
          (cylinder && model->container_radius - sqrt(x[0] * x[0] + x[1] * x[1]) - r < reach))
        k = k_wall;
    }
    double q = p->mass[i] / k;
    if (q < best) best = q;
  }
  if (!isfinite(best)) return 0.0;
  return model->safety * sqrt(best);
}

double crater_energy_residual(const crater_energy *e) {
  return e->initial + e->injected + e->hammer_work -
         (e->kinetic + e->potential + e->elastic + e->damping + e->hysteresis + e->friction);
}

double crater_energy_input(const crater_energy *e) {
  return e->initial - e->potential + e->injected + e->hammer_work;
}
