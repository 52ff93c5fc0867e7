/* The relaxation of sibling fragments (relax.h; docs/model.md §9). */
#include "engine/relax.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <omp.h>

#include "engine/history.h"
#include "engine/strength.h"

/* Overlap between two siblings at birth: fragments of radius rf at distance edge = a sqrt(8/3). */
static double sibling_birth_overlap(double fragment_radius) {
  double parent = fragment_radius * cbrt(4.0);
  double a = parent - fragment_radius;
  return 2.0 * fragment_radius - a * sqrt(8.0 / 3.0);
}

/* The relaxation's schedule at `age`: the whole birth overlap up to birth (ages at or below
 * zero, which rounding of t - t_birth can give), falling linearly to zero at relax_time. */
static double scheduled_overlap(const crater_model *model, double rf, double age) {
  double tau = model->strength.relax_time;
  if (tau <= 0.0 || age >= tau) return 0.0;
  double left = age <= 0.0 ? 1.0 : 1.0 - age / tau;
  return sibling_birth_overlap(rf) * left;
}

/* Relaxing pairs: siblings while their schedule runs, and any pair that still holds a
 * reference overlap (siblings after it, and fragments that took one over from their parent). */
static int sibling_scheduled(const crater_particles *p, const crater_model *model, int64_t a, int64_t b, double t) {
  return crater_siblings(p, a, b) && t - p->birth_time[a] < model->strength.relax_time;
}

static int relaxing_pair(const crater_particles *p, const crater_pairs *pr, const crater_model *model, int64_t k,
                         double t) {
  return model->strength.dispersal != CRATER_DISPERSAL_RAW &&
         (pr->offset[k] > 0.0 || sibling_scheduled(p, model, pr->a[k], pr->b[k], t));
}

/* The elastic overlap at which a pair pushes with relax_force F_lim (F_lim of the smaller grain
 * against the other; on the loading line, where a fresh pair is). */
static double relax_slack(const crater_model *model, double ra, double rb) {
  const crater_strength_model *st = &model->strength;
  double flim = crater_force_limit(st, 2.0 * (ra < rb ? ra : rb), ra * rb / (ra + rb), st->e_particle_particle);
  return st->relax_force * flim / model->particle_law.k_load;
}

/* The relaxing pairs in pair order: each thread counts its run of the list, then fills its
 * share at the offset the counts before it give, so the list is the one-thread list. */
void crater_relax_scan(crater_state *state, const crater_model *model) {
  crater_pairs *pr = &state->pairs;
  crater_relax *rx = &state->relax;
  const crater_particles *p = &state->particles;
  const int64_t np = pr->count;
  rx->count = 0;
  if (model->strength.dispersal == CRATER_DISPERSAL_RAW || np == 0) return;
  int threads = crater_threads_for(p->count);
  if (threads + 1 > rx->scan_capacity) {
    rx->scan_capacity = threads + 1;
    rx->scan_start = crater_realloc(rx->scan_start, (size_t)rx->scan_capacity * sizeof(int64_t));
  }
  int64_t *start = rx->scan_start;
  memset(start, 0, ((size_t)threads + 1) * sizeof(int64_t));
#pragma omp parallel num_threads(threads)
  {
    int t = omp_get_thread_num(), nt = omp_get_num_threads();
    int64_t lo = np * t / nt, hi = np * (t + 1) / nt, count = 0;
    for (int64_t k = lo; k < hi; k++) count += relaxing_pair(p, pr, model, k, state->time);
    start[t + 1] = count;
#pragma omp barrier
#pragma omp single
    {
      for (int u = 0; u < nt; u++) start[u + 1] += start[u];
      rx->count = start[nt];
      if (rx->count > rx->capacity) {
        rx->capacity = rx->count > 2 * rx->capacity ? rx->count : 2 * rx->capacity;
        rx->pairs = crater_realloc(rx->pairs, (size_t)rx->capacity * sizeof(int64_t));
        rx->slack = crater_realloc(rx->slack, (size_t)rx->capacity * sizeof(double));
      }
    } /* (a barrier) */
    for (int64_t k = lo, j = start[t]; k < hi && j < start[t + 1]; k++) {
      if (!relaxing_pair(p, pr, model, k, state->time)) continue;
      int64_t a = pr->a[k], b = pr->b[k];
      /* siblings met for the first time start on the schedule (at birth: the birth overlap);
       * a relaxing pair without a reference is always such a pair */
      if (pr->offset[k] <= 0.0) pr->offset[k] = scheduled_overlap(model, p->radius[a], state->time - p->birth_time[a]);
      rx->slack[j] = relax_slack(model, p->radius[a], p->radius[b]);
      rx->pairs[j++] = k;
    }
  }
}

/* One step of relaxation. The reference follows the schedule down, but never so far below
 * the pair's actual overlap that the pair would push harder than the cap:
 *   reference = min(reference before, max(schedule, overlap - slack)).
 * Free siblings part on the schedule; siblings that their neighbours hold in place keep
 * their overlap (the fragments fill the parent's volume, which spheres cannot do without
 * overlapping) and push on each other with at most relax_force F_lim, so they cannot crush
 * the grains around them. The reference only shrinks: pushed together, the pair resists with
 * the full stiffness. Its drop at fixed positions is work put into the pair's spring, which
 * the force stage books as injected energy. */
int crater_relax_pair_step(crater_state *state, const crater_model *model, int64_t j, double overlap, double t) {
  crater_pairs *pr = &state->pairs;
  const crater_relax *rx = &state->relax;
  const crater_particles *p = &state->particles;
  int64_t k = rx->pairs[j], a = pr->a[k], b = pr->b[k];
  int siblings = crater_siblings(p, a, b);
  double age = t - p->birth_time[a];
  /* siblings follow their decay; a reference taken over from a parent falls as fast as the
   * cap allows */
  double schedule = siblings ? scheduled_overlap(model, p->radius[a], age) : 0.0;
  double held = overlap - rx->slack[j];
  double target = schedule > held ? schedule : held;
  double before = pr->offset[k];
  double now = target < before ? target : before;
  if (now < 0.0) now = 0.0;
  pr->offset[k] = now;
  pr->offset_drop[k] = before - now;
  return now > 0.0 || (siblings && age < model->strength.relax_time);
}

static int64_t relax_range(crater_state *state, const crater_model *model, int64_t first, int64_t last) {
  const crater_pairs *pr = &state->pairs;
  const crater_relax *rx = &state->relax;
  const crater_particles *p = &state->particles;
  int64_t live = 0;
  for (int64_t j = 0; j < rx->count; j++) {
    int64_t k = rx->pairs[j], a = pr->a[k], b = pr->b[k];
    int64_t hi = a > b ? a : b;
    if (hi < first || hi >= last) continue;
    live += crater_relax_pair_step(state, model, j, crater_pair_overlap(p, a, b), state->time);
  }
  return live;
}

/* ---- the job of the force stage: each range's thread steps the references of the pairs whose
 * upper particle lies in its range, the pairs it reads (its own, and those coming in from
 * earlier ranges); then the live ones are counted. */

static int relax_begin(crater_state *state, const crater_model *model, int ranges) {
  (void)model;
  crater_relax *rx = &state->relax;
  if (rx->count == 0) return 0;
  if (ranges > rx->range_capacity) {
    rx->range_capacity = ranges;
    rx->range_live = crater_realloc(rx->range_live, (size_t)ranges * sizeof(int64_t));
  }
  return 1;
}

static void relax_part(crater_state *state, const crater_model *model, int range, int64_t first, int64_t last) {
  state->relax.range_live[range] = relax_range(state, model, first, last);
}

/* When no pair stays live, the relaxation is over: the step that took the last references to
 * zero has booked their drops, and later steps must see none. */
static void relax_end(crater_state *state, const crater_model *model, int ranges) {
  (void)model;
  crater_relax *rx = &state->relax;
  int64_t live = 0;
  for (int t = 0; t < ranges; t++) live += rx->range_live[t];
  if (live > 0) return;
  for (int64_t j = 0; j < rx->count; j++) state->pairs.offset_drop[rx->pairs[j]] = 0.0;
  rx->count = 0;
}

const crater_range_job crater_relax_job = {"relax", relax_begin, relax_part, relax_end};

void crater_relax_inherit(crater_state *state, int64_t k) {
  const crater_history *h = &state->history;
  if (crater_history_count(h) == 0) return;
  const crater_particles *p = &state->particles;
  crater_pairs *pr = &state->pairs;
  int64_t a = pr->a[k], b = pr->b[k];
  int born_a = crater_born_at(p, a, state->time), born_b = crater_born_at(p, b, state->time);
  if (!born_a && !born_b) return;
  int64_t ia = born_a ? p->parent[a] : p->id[a], ib = born_b ? p->parent[b] : p->id[b];
  int64_t e = ia != ib ? crater_history_find(h, ia, ib) : -1; /* either order */
  if (e < 0 || !(h->entry.offset[e] > 0.0)) return;
  /* no more than the fragment's own overlap: a reference above it would hold the spring slack,
   * and lowering it to the overlap does no work */
  double overlap = crater_pair_overlap(p, a, b);
  pr->offset[k] = overlap < h->entry.offset[e] ? (overlap > 0.0 ? overlap : 0.0) : h->entry.offset[e];
}
