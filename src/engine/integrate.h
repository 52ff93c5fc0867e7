/* The per-particle stage (docs/model.md §3): wall contacts, gravity, local damping and the
 * leapfrog update, with the step's kinetic, potential and damping energy per block. */
#ifndef CRATER_ENGINE_INTEGRATE_H
#define CRATER_ENGINE_INTEGRATE_H

#include "engine/state.h"

/* Every grain (with multi-rate, sub-step 0: each grain at its level). */
void crater_integrate(crater_state *state, const crater_model *model);
/* A later sub-step of a multi-rate step: the grains whose level steps now. */
void crater_integrate_substep(crater_state *state, const crater_model *model);

#endif
