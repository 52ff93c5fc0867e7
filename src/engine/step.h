/* The step: the stages in a fixed order, each timed into the profile; the energy books; the
 * sanity checks a run makes after every step. */
#ifndef CRATER_ENGINE_STEP_H
#define CRATER_ENGINE_STEP_H

#include "engine/state.h"

/* Advances one step of state->dt. */
void crater_step(crater_state *state, const crater_model *model);

/* Starts the energy bookkeeping from the current state (after the first force evaluation). */
void crater_energy_reset(crater_state *state, const crater_model *model);

double crater_energy_residual(const crater_energy *e);
double crater_energy_input(const crater_energy *e); /* initial - potential change + injected */

/* The sanity checks a run makes after every step, settling included: no grain out of the
 * container, finite kinetic energy, the time step above 1e-4 of the stage's first, the
 * energy residual within 5 % of the energy put in, kinetic energy within 1.5 times it.
 * Returns 0 when all pass, else 1 with state->warning naming the check, the step and
 * (where one is to blame) the grain. O(1) unless a check fails. */
int crater_guard_check(crater_state *state, const crater_model *model);

#endif
