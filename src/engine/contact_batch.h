/* The contact law for a batch of plain grain-grain contacts at once, a lane per contact, in a
 * loop the compiler turns into vector instructions (contact_batch.c). A plain contact is the
 * pair loop's common case: touching at its test, single-rate, not relaxing, not into another
 * thread's range, with a shear spring and without rolling resistance. Every lane makes the
 * operations pair_touch and the contact law (contact.h) make for it, in the same order, and
 * vector additions, multiplications, divisions and square roots round as the scalar ones do,
 * so a lane gives the bits the pair-by-pair path gives; branches become selections of values
 * both sides computed. The pair loop gathers the batch, runs it, and adds its forces and
 * energies to the grains and the sums in pair order. */
#ifndef CRATER_CONTACT_BATCH_H
#define CRATER_CONTACT_BATCH_H

#include "engine/model.h"

#define CRATER_BATCH 64 /* lanes: the pair loop's chunk of pairs */

typedef struct crater_contact_batch {
  /* in: b's centre from a's and its square, the radii, b's velocity less a's, the angular
   * velocities; in and out: the history (shear force, largest overlap) */
  double d[3][CRATER_BATCH], dist2[CRATER_BATCH], ra[CRATER_BATCH], rb[CRATER_BATCH];
  double dv[3][CRATER_BATCH], wa[3][CRATER_BATCH], wb[3][CRATER_BATCH];
  double shear[3][CRATER_BATCH], dmax[CRATER_BATCH];
  /* out: the force on a, s n x force (the moment on a is r_a times it, on b r_b times it),
   * the energy terms, and 1 where the overlap is positive (0: the history ended) */
  double f[3][CRATER_BATCH], m[3][CRATER_BATCH];
  double elastic[CRATER_BATCH], hysteresis[CRATER_BATCH], friction[CRATER_BATCH], on[CRATER_BATCH];
} crater_contact_batch;

/* Lanes 0 .. count - 1 over one step dt. law->k_shear > 0, law->roll_friction == 0. */
void crater_contact_batch_run(crater_contact_batch *b, int count, const crater_contact_law *law, double dt);

#endif
