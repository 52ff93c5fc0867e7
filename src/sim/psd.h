/* Measures of breakage in the measurement cylinder (docs/model.md §10): the particle size
 * distribution and Einav's relative breakage. */
#ifndef CRATER_PSD_H
#define CRATER_PSD_H

#include <stdint.h>

#include "engine/engine.h"

/* The measurement cylinder: centred on the axis, radius `radius`, from z_top - height to z_top. */
typedef struct crater_region {
  double radius, height, z_top;
} crater_region;

/* Mass fractions passing at each distinct diameter of the grains whose centres lie in the
 * region, ascending. Returns the number of diameters (at most max: when there are more, as in
 * a graded bed, max of them evenly spread, the smallest and the largest among them). */
int crater_psd(const crater_state *state, const crater_region *region, int max, double *diameter, double *passing);

/* S = integral of F(d) d(ln d) from d_m to d_M = sum_i w_i ln(d_M / d_i) over the grains in the
 * region (w_i their mass fractions). On a split bed, of the whole bed, on every rank (collective). */
double crater_psd_integral(const crater_state *state, const crater_region *region, double d_max);

/* B_p = integral of (F_u - F_0) d(ln d), F_u(d) = (d/d_M)^(3 - alpha); s0 the initial PSD's
 * integral. B_r = (S - s0) / B_p. */
double crater_br_potential(double d_min, double d_max, double alpha, double s0);

#endif
