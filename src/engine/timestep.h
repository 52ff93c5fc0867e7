/* The stable time step (docs/model.md §4). */
#ifndef CRATER_ENGINE_TIMESTEP_H
#define CRATER_ENGINE_TIMESTEP_H

#include "engine/state.h"

/* dt = safety * min_i sqrt(m_i / k_max,i) (docs/model.md §4), k_max,i the stiffest unloading stiffness
 * grain i can meet before the pair list is next rebuilt: another grain's or the hammer's
 * always, a wall's only when i is within skin of it (between rebuilds no grain moves more
 * than half the skin). Recomputed when the particle set changes and, in a run, after every
 * rebuild, so a grain that drifts towards a wall is stepped stably when it gets there. With
 * walls and equal grains the wall sets dt exactly as a global minimum would; fragments deep
 * in the bed are not held to the wall's stiffness (sqrt(20) = 4.5x larger steps with the
 * defaults). */
double crater_stable_dt(const crater_state *state, const crater_model *model);

#endif
