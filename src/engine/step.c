/* The step: named stages in a fixed order, each timed into the profile. */
#include "engine/step.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "engine/forces.h"
#include "engine/hammer.h"
#include "engine/integrate.h"
#include "engine/multirate.h"
#include "engine/neighbor.h"
#include "engine/relax.h"

void crater_energy_reset(crater_state *state, const crater_model *model) {
  (void)model;
  state->energy_started = 0;
}

double crater_energy_residual(const crater_energy *e) {
  return e->initial + e->injected + e->hammer_work -
         (e->kinetic + e->potential + e->elastic + e->damping + e->hysteresis + e->friction);
}

double crater_energy_input(const crater_energy *e) {
  return e->initial - e->potential + e->injected + e->hammer_work;
}

/* The step's sums into the books: stored terms as they are now, dissipated ones added. */
static void account_energy(crater_state *state) {
  crater_energy *e = &state->energy;
  const double *s = state->step_energy;
  e->kinetic = s[TERM_KINETIC];
  e->potential = s[TERM_POTENTIAL];
  e->elastic = s[TERM_ELASTIC];
  if (!state->energy_started) {
    e->damping = e->hysteresis = e->friction = e->injected = e->hammer_work = 0.0;
    e->initial = e->kinetic + e->potential + e->elastic;
    state->energy_started = 1;
    state->guard_dt_start = state->dt;
    return;
  }
  e->damping += s[TERM_DAMPING];
  e->hysteresis += s[TERM_HYSTERESIS];
  e->friction += s[TERM_FRICTION];
  e->injected += s[TERM_INJECTED];
}

/* ---- sanity checks ----
 * Each is O(1) per step but the grain check, which rides on the integrate loop. Bounds are
 * loose: a sound run stays orders of magnitude inside them, a blow-up leaves them within a
 * few steps. */

/* The energy balance may be off by this fraction of the energy put in. Sound runs stay
 * below 1 % (leapfrog's measures close the balance exactly for linear springs; breakage
 * and the hysteretic law leave a little). */
#define GUARD_RESIDUAL 0.05
/* Kinetic energy may not exceed the energy put in by this factor. */
#define GUARD_KINETIC 1.5
/* The time step may fall (fragments are lighter) to this fraction of the stage's first. */
#define GUARD_DT 1e-4

/* The fastest grain: the one a blow-up starts from, named in messages. */
static int64_t fastest_grain(const crater_state *state) {
  const crater_particles *p = &state->particles;
  int64_t best = -1;
  double best_v2 = -1.0;
  for (int64_t i = 0; i < p->count; i++) {
    const double *v = &p->v[3 * i];
    double v2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    if (!(v2 <= best_v2)) best = i, best_v2 = v2; /* NaN first */
    if (isnan(v2)) break;
  }
  return best;
}

static void guard_fail(crater_state *state, const char *check, int64_t grain, const char *detail) {
  const crater_particles *p = &state->particles;
  char who[96] = "";
  if (grain >= 0 && grain < p->count) {
    const double *x = &p->x[3 * grain], *v = &p->v[3 * grain];
    snprintf(who, sizeof who, ", grain %lld at (%.3g, %.3g, %.3g) m moving %.3g m/s", (long long)p->id[grain],
             x[0], x[1], x[2], sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
  }
  snprintf(state->warning, sizeof state->warning, "%s at step %lld (t = %.6g s)%s: %s", check,
           (long long)state->step, state->time, who, detail);
}

int crater_guard_check(crater_state *state, const crater_model *model) {
  /* the step's own NaN warning is restated below with the grain it started from */
  if (!strncmp(state->warning, "non-finite kinetic energy", 25)) state->warning[0] = 0;
  if (state->warning[0]) return 1;
  const crater_energy *e = &state->energy;
  char detail[160];
  if (state->outside == CRATER_OUTSIDE_ELSEWHERE) {
    guard_fail(state, "grain left the container", -1, "a grain of another rank went out of the container");
    return 1;
  }
  if (state->outside >= 0) {
    const double *x = &state->particles.x[3 * state->outside];
    double reach = model->container_radius + 2.0 * state->max_radius;
    const char *where = x[2] < -2.0 * state->max_radius              ? "below the platen"
                        : x[0] * x[0] + x[1] * x[1] > reach * reach ? "out through the wall"
                                                                     : "far out of the container";
    snprintf(detail, sizeof detail, "a grain went %s (the simulation is unstable: try a smaller time.safety "
             "or particle stiffness)", where);
    guard_fail(state, "grain left the container", state->outside, detail);
    return 1;
  }
  if (!isfinite(e->kinetic)) {
    guard_fail(state, "non-finite kinetic energy", fastest_grain(state), "the simulation blew up");
    return 1;
  }
  if (state->guard_dt_start > 0.0 && !(state->dt >= GUARD_DT * state->guard_dt_start)) {
    snprintf(detail, sizeof detail, "the time step %.3g s fell below %g of the %.3g s it started with", state->dt,
             GUARD_DT, state->guard_dt_start);
    guard_fail(state, "time step below its floor", -1, detail);
    return 1;
  }
  /* the energy put in, with a floor of 1 % of the energy at the start (the balance starts
   * at 0 put in), so round-off of the first steps is not a failure */
  double input = crater_energy_input(e);
  double scale = fmax(input, 0.01 * fabs(e->initial));
  double residual = crater_energy_residual(e);
  if (!(fabs(residual) <= GUARD_RESIDUAL * scale)) {
    snprintf(detail, sizeof detail, "energy residual %.4g J is more than %g %% of the %.4g J put in", residual,
             100.0 * GUARD_RESIDUAL, input);
    guard_fail(state, "energy balance broken", fastest_grain(state), detail);
    return 1;
  }
  if (!(e->kinetic <= GUARD_KINETIC * scale)) {
    snprintf(detail, sizeof detail, "kinetic energy %.4g J exceeds the %.4g J of work done on the grains",
             e->kinetic, input);
    guard_fail(state, "kinetic energy above the work done", fastest_grain(state), detail);
    return 1;
  }
  return 0;
}

/* The jobs that ride on the force stage's parallel region (threads.h), in the order each
 * range runs them: one step of the relaxing siblings' reference overlaps, for the pairs the
 * range reads, and the hammer's contact search, a run of pebbles each. */
static const crater_range_job *const force_jobs[] = {&crater_relax_job, &crater_hammer_search_job};
enum { JOB_RELAX, JOB_HAMMER_SEARCH, FORCE_JOBS };

/* ---- multi-rate stepping (multirate.h): the sub-steps after the first ---- */

/* A sub-step that starts with some grain's flight ending past half the skin: the list is
 * updated here, with every grain where it is now; the grains keep their levels and the step its
 * dt (the levels are made again at the end of the step). */
static void update_list_inside(crater_state *state, const crater_model *model) {
  crater_levels_bring_to_now(state);
  double dt = state->dt;
  crater_neighbor_update(state, model);
  state->dt = dt;
  crater_hammer_near_forget(state);
  crater_levels_relist(state);
  crater_levels_fly_on(state);
  state->profile.substep_updates++;
}

/* Sub-step s of the step: the pairs, the hammer's contacts and the grains whose level steps
 * now, then the hammer; the kicks of the grains off their step in between. */
static void substep(crater_state *state, const crater_model *model, int s) {
  crater_levels *lv = &state->levels;
  crater_particles *p = &state->particles;
  crater_profile *profile = &state->profile;
  lv->sub = s;
  lv->due = lv->top - __builtin_ctz((unsigned)s);
  double t0 = crater_wall_seconds(), half = 0.5 * model->skin;
  if (state->max_drift2 > half * half) update_list_inside(state, model);
  const int64_t due = lv->grains_from[lv->due];
  for (int64_t m = 0; m < due; m++) {
    int64_t i = lv->grains[m];
    memset(&p->f[3 * i], 0, 3 * sizeof(double));
    memset(&p->t[3 * i], 0, 3 * sizeof(double));
  }
  double t1 = crater_wall_seconds();
  crater_pair_forces_substep(state, model);
  double t2 = crater_wall_seconds();
  crater_hammer_contacts_substep(state, model);
  double t3 = crater_wall_seconds();
  crater_levels_apply_kicks(state);
  crater_integrate_substep(state, model); /* (a split bed: the largest drift of every rank) */
  /* a split bed: the ghosts where they are now, and the kicks their mean motion reads */
  if (state->domain.ops) state->domain.ops->ghosts(state, CRATER_GHOSTS_MOTION | CRATER_GHOSTS_KICKS);
  double t4 = crater_wall_seconds();
  crater_hammer_integrate(state, model);
  double t5 = crater_wall_seconds();
  profile->neighbor += t1 - t0;
  profile->pairs += t2 - t1;
  profile->hammer += (t3 - t2) + (t5 - t4);
  profile->integrate += t4 - t3;
  profile->substeps++;
  if (lv->observe) lv->observe(state, lv->observe_user);
}

void crater_step(crater_state *state, const crater_model *model) {
  crater_profile *profile = &state->profile;
  crater_levels *lv = &state->levels;
  if (crater_model_holds(model) & ~state->particles.held) crater_state_hold(state, crater_model_holds(model));
  double t0 = crater_wall_seconds();
  crater_neighbor_update(state, model);
  if (model->levels > 0) { /* multi-rate: the levels after a build or update of the pair list */
    crater_levels_refresh(state, model);
    if (lv->active) state->hammer.impulse_z = 0.0;
  }
  double t1 = crater_wall_seconds();
  /* relaxation, hammer search and pair forces: one parallel region */
  double seconds[FORCE_JOBS + 1];
  crater_pair_forces(state, model, force_jobs, FORCE_JOBS, seconds);
  double t2 = crater_wall_seconds();
  if (lv->active) crater_hammer_near_found(state, model);
  crater_hammer_contacts(state, model);
  double t3 = crater_wall_seconds();
  crater_integrate(state, model);
  if (state->domain.ops) state->domain.ops->ghosts(state, CRATER_GHOSTS_MOTION); /* a split bed: the ghosts where they are now */
  double t4 = crater_wall_seconds();
  crater_hammer_integrate(state, model);
  double t5 = crater_wall_seconds();
  /* multi-rate: the sub-steps after the first */
  if (lv->top > 0 && lv->observe) lv->observe(state, lv->observe_user);
  for (int s = 1; s < 1 << lv->top; s++) substep(state, model, s);
  state->particle_steps = lv->active ? lv->updates : crater_own_hi(state) - crater_own_lo(state);
  if (lv->active) {
    lv->sub = 0, lv->due = 0;
    if (state->hammer.active) state->hammer.particle_force_z = state->hammer.impulse_z / state->dt;
  }
  double t6 = crater_wall_seconds();
  account_energy(state);
  state->time += state->dt;
  state->step++;
  /* the pair list updated inside the step: the levels again, from where the grains are now */
  if (model->levels > 0) crater_levels_refresh(state, model);
  /* the region's wall time split between its jobs and the pairs in proportion to their
   * thread time */
  double busy = seconds[JOB_RELAX] + seconds[JOB_HAMMER_SEARCH] + seconds[FORCE_JOBS];
  double region = t2 - t1, share = busy > 0.0 ? region / busy : 0.0;
  profile->neighbor += t1 - t0;
  profile->relax += share * seconds[JOB_RELAX];
  profile->hammer += share * seconds[JOB_HAMMER_SEARCH] + (t3 - t2) + (t5 - t4);
  profile->pairs += busy > 0.0 ? share * seconds[FORCE_JOBS] : region;
  profile->integrate += t4 - t3;
  profile->total += t6 - t0;
  if (!isfinite(state->energy.kinetic) && !state->warning[0])
    snprintf(state->warning, sizeof state->warning, "non-finite kinetic energy at step %lld (t = %g s)",
             (long long)state->step, state->time);
}
