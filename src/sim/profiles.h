/* Profiles of the bed: porosity and mean coordination number in bins of a region around a
 * vertical axis (what compaction is for: the bed under the hammer grows denser and better
 * connected, blow after blow).
 *
 * A bin is a coaxial ring r0 <= rho <= r1 (rho the distance from the axis; r0 = 0 for a
 * solid cylinder) cut by the slab z0 <= z <= z1. Its porosity is 1 - (the volume of the
 * spheres inside the bin) / (the bin's volume), the spheres' volume cut exactly by the bin's
 * faces (no counting by centres, so thin layers are right too); its coordination number is
 * the mean, over the particles whose centres lie in the bin, of their particle-particle
 * contacts (pairs that overlap; the walls and the hammer do not count). */
#ifndef CRATER_PROFILES_H
#define CRATER_PROFILES_H

#include <stdint.h>

#include "engine/engine.h"

typedef struct crater_bin {
  double r0, r1;           /* m, radial extent about the axis */
  double z0, z1;           /* m, vertical extent */
} crater_bin;

typedef struct crater_bin_measure {
  double porosity;         /* 1 - solid volume / bin volume */
  double coordination;     /* mean contacts per particle centred in the bin (NaN: none) */
  double solid_volume;     /* m^3 of sphere inside the bin */
  int64_t particles;       /* centred in the bin */
} crater_bin_measure;

/* Volume of the sphere (centre c, radius r) inside the bin around the vertical axis through
 * axis_xy: exact where the sphere's cut is a sphere segment, else integrated over z (Gauss
 * quadrature between the heights where the cut changes shape; relative error below 1e-6). */
double crater_sphere_bin_volume(const double c[3], double r, const double axis_xy[2], const crater_bin *bin);

/* Measures every bin over the state's particles. */
void crater_bin_measures(const crater_state *state, const double axis_xy[2], int nbins, const crater_bin *bins,
                         crater_bin_measure *out);

#endif
