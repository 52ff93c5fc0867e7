/* The DEM engine: static model, dynamic state, and the step (docs/model.md, docs/architecture.md).
 * This header is the engine's whole API for the modules above it; inside the engine, each file
 * includes only the headers of the floors below it (docs/architecture.md, "The engine's files").
 *
 * Data flow of one time step (crater_step, step.c):
 *   1. neighbours: if any particle moved more than half the skin since the last build, or the
 *      particle set changed, rebuild the cell grid and the pair list, carrying contact
 *      history over by particle-id pair (neighbor.c);
 *   2. in one parallel region: one step of the relaxing siblings' reference overlaps (relax.c),
 *      the hammer's contact search (hammer.c), and the pair forces: for every candidate pair,
 *      overlap -> hysteretic normal force and Coulomb-capped tangential spring (contact.h),
 *      every grain's sum in pair order, so results are bit-identical at any thread count
 *      (forces.c);
 *   3. the hammer's contacts, applied serially (hammer.c);
 *   4. walls, gravity, local damping, leapfrog update of velocities and positions, energy
 *      sums over fixed-size blocks (integrate.c); the hammer's motion (hammer.c);
 *   5. time advances; structural changes (fragments) happen only between steps.
 *
 * Determinism: every floating-point sum has a fixed order that does not depend on the
 * number of threads: per particle in pair-index order, globally over fixed blocks of
 * particles or pairs added in block order. */
#ifndef CRATER_ENGINE_H
#define CRATER_ENGINE_H

#include "engine/breakage.h"
#include "engine/hammer.h"
#include "engine/measure.h"
#include "engine/model.h"
#include "engine/neighbor.h"
#include "engine/prep.h"
#include "engine/state.h"
#include "engine/statefile.h"
#include "engine/step.h"
#include "engine/strength.h"
#include "engine/threads.h"
#include "engine/timestep.h"

#endif
