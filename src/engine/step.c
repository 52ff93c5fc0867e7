/* The step: named stages in a fixed order, each timed into the profile. */
#include <math.h>
#include <stdio.h>

#include "engine/engine.h"
#include "engine/internal.h"

void crater_energy_reset(crater_state *state, const crater_model *model) {
  (void)model;
  state->energy_started = 0;
}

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
    return;
  }
  e->damping += s[TERM_DAMPING];
  e->hysteresis += s[TERM_HYSTERESIS];
  e->friction += s[TERM_FRICTION];
  e->injected += s[TERM_INJECTED];
}

void crater_step(crater_state *state, const crater_model *model) {
  double t0 = crater_wall_seconds();
  crater_neighbor_update(state, model);
  double t1 = crater_wall_seconds();
  crater_pair_forces(state, model); /* with the siblings' references and the hammer's search */
  crater_hammer_contacts(state, model);
  double t2 = crater_wall_seconds();
  crater_integrate(state, model);
  crater_hammer_integrate(state, model);
  double t3 = crater_wall_seconds();
  account_energy(state);
  state->time += state->dt;
  state->step++;
  state->profile.neighbor += t1 - t0;
  state->profile.pairs += t2 - t1;
  state->profile.integrate += t3 - t2;
  state->profile.total += t3 - t0;
  if (!isfinite(state->energy.kinetic) && !state->warning[0])
    snprintf(state->warning, sizeof state->warning, "non-finite kinetic energy at step %lld (t = %g s)",
             (long long)state->step, state->time);
}
