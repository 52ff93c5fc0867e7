/* The container's geometry: the platen z = 0 and the cylinder wall of radius R about the z
 * axis. A sphere of radius r at x overlaps the platen by r - z and the wall by r - (R - rho),
 * rho its distance from the axis; positive overlaps touch. Every wall contact, measure and
 * energy sum takes its overlaps from here. */
#ifndef CRATER_ENGINE_WALLS_H
#define CRATER_ENGINE_WALLS_H

#include <math.h>

/* rho^2 = x^2 + y^2 */
static inline double crater_axis_distance2(const double x[3]) { return x[0] * x[0] + x[1] * x[1]; }
/* rho, as the contacts measure it */
static inline double crater_axis_distance(const double x[3]) { return sqrt(crater_axis_distance2(x)); }

static inline double crater_platen_overlap(const double x[3], double r) { return r - x[2]; }

/* The overlap with the wall of radius R of a sphere of radius r whose centre is rho from the
 * axis. */
static inline double crater_cylinder_overlap(double R, double rho, double r) { return r - (R - rho); }

/* The wall's outward normal at x, rho > 0 from the axis (from the sphere towards the wall). */
static inline void crater_cylinder_normal(const double x[3], double rho, double n[3]) {
  n[0] = x[0] / rho, n[1] = x[1] / rho, n[2] = 0.0;
}

#endif
