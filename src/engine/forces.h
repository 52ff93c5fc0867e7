/* The pair forces: overlap -> contact law (contact.h, with the relaxing siblings' reference
 * overlaps, relax.h) -> force and moment on both grains, every grain's sum in pair order
 * whatever the number of threads; energy terms per fixed block of grains. */
#ifndef CRATER_ENGINE_FORCES_H
#define CRATER_ENGINE_FORCES_H

#include "engine/state.h"
#include "engine/threads.h"

/* Zeroes particles.f and .t and adds every pair's contact force. The stage's parallel region
 * also runs the njobs jobs (threads.h), each range's part before its pairs; jobs_seconds
 * (njobs + 1) receives the thread time of each job and then of the pairs, summed over ranges. */
void crater_pair_forces(crater_state *state, const crater_model *model, const crater_range_job *const *jobs,
                        int njobs, double *jobs_seconds);
/* The plan the step's pair stage ran on (its ranges: cut, range t on thread t mod threads),
 * when it ran on several threads and the plan is still the one for these pairs and grains;
 * NULL otherwise. */
const crater_force_plan *crater_force_plan_of_step(const crater_state *state);
/* A later sub-step of a multi-rate step (multirate.h): the pairs whose level steps now, each grain
 * where it is now; their forces go to the grains that step now and kick the others. */
void crater_pair_forces_substep(crater_state *state, const crater_model *model);

#endif
