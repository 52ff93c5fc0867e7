/* The contact law (docs/model.md §2), shared by particle-particle, particle-wall and particle-hammer
 * contacts. Two small pieces, each with its own coefficients:
 *
 *   normal:     hysteretic linear spring (Walton-Braun). Loading follows k_load*delta, unloading
 *               and reloading follow k_unload*(delta - delta0), delta0 = dmax*(1 - R_h), so the
 *               force is min(k_load*delta, k_unload*(delta - delta0)), never tensile.
 *   tangential: incremental linear spring k_s, rotated into the current contact plane,
 *               capped at mu*F_n (rescaled to the cap when sliding).
 *   rolling:    (optional, mu_r > 0) PFC's rolling-resistance linear model: an incremental
 *               spring on the relative rolling rotation of the two bodies, of stiffness
 *               k_r = k_s R^2 (R = r_a r_b / (r_a + r_b), r for a wall), its moment capped at
 *               mu_r R F_n. It stands for the grains' departure from spheres, which lets a
 *               packing carry loads that perfect spheres roll away from.
 *
 * Energy. The elastic energy stored in a contact is F_n^2/(2 k_unload) + |F_s|^2/(2 k_s): what
 * unloading would give back. When dmax grows the loading line has put in 1/2 k_load delta^2
 * of which only 1/2 k_load R_h delta^2 is recoverable, so hysteresis dissipates
 * 1/2 k_load (1 - R_h) (dmax_new^2 - dmax_old^2). Sliding dissipates the work of the trapezoid
 * rule (the rule leapfrog integrates with) that the tangential spring did not store. */
#ifndef CRATER_CONTACT_H
#define CRATER_CONTACT_H

#include <float.h>
#include <math.h>

#include "engine/model.h"
#include "util/rotation.h"

typedef struct crater_contact_energy {
  double elastic;     /* stored now */
  double hysteresis;  /* dissipated this step */
  double friction;    /* dissipated this step */
} crater_contact_energy;

/* Normal force magnitude for overlap delta > 0 (updates dmax). */
__attribute__((always_inline)) static inline double crater_normal_force(const crater_contact_law *law, double overlap,
                                         double *dmax, crater_contact_energy *e) {
  double d0 = *dmax;
  if (overlap > d0) {
    e->hysteresis += 0.5 * law->k_load * (1.0 - law->rh) * (overlap * overlap - d0 * d0);
    *dmax = overlap;
    return law->k_load * overlap;
  }
  double force = law->k_unload * (overlap - d0 * (1.0 - law->rh));
  return force > 0.0 ? force : 0.0;
}

/* Tangential force on the body, from the contact-point velocity of the other body relative
 * to it (vrel), over one step dt. shear holds the force of the previous step (history);
 * mag2 is its squared size and inv_mag2 = crater_history_inverse(mag2), which a caller may
 * work out early, off the contact's chain of dependent operations. Returns the elastic
 * energy the tangential spring stores; *slip gets the work sliding dissipated (0 when it
 * sticks). The rolling spring is the same algebra, moments for forces and angular velocities
 * for velocities (crater_rolling_moment). */
__attribute__((always_inline)) static inline double crater_tangential_force_from(
    const crater_contact_law *law, const double n[3], const double vrel[3], double dt, double normal_force,
    double shear[3], double mag2, double inv_mag2, double *slip) {
  *slip = 0.0;
  if (law->k_shear <= 0.0) {
    shear[0] = shear[1] = shear[2] = 0.0;
    return 0.0;
  }
  /* Rotate last step's force into the current contact plane, keeping its magnitude. The
   * projection shortens it: |old|^2 = |F|^2 (1 - x), x = sn^2 / |F|^2, so the rescale is
   * 1 / sqrt(1 - x) = 1 + x/2 + 3x^2/8 + ... Below x = 1e-8 the terms after x/2 are under
   * 4e-17, less than half the spacing of doubles at 1, and 1 + x/2 is the rescale to rounding,
   * a multiplication where the exact form takes a divide and a square root on the contact's
   * critical path; in a bed the contact planes turn by less than 1e-4 rad a step at almost
   * every contact. */
  double sn = shear[0] * n[0] + shear[1] * n[1] + shear[2] * n[2];
  double old[3] = {shear[0] - sn * n[0], shear[1] - sn * n[1], shear[2] - sn * n[2]};
  double sn2 = sn * sn;
  if (sn2 < 1e-8 * mag2) {
    double scale = 1.0 + 0.5 * (sn2 * inv_mag2);
    old[0] *= scale, old[1] *= scale, old[2] *= scale;
  } else if (sn2 > 0.0) {
    double mag2_after = old[0] * old[0] + old[1] * old[1] + old[2] * old[2];
    if (mag2_after > 0.0) {
      double scale = sqrt(mag2 / mag2_after);
      old[0] *= scale, old[1] *= scale, old[2] *= scale;
    }
  }
  double vn = vrel[0] * n[0] + vrel[1] * n[1] + vrel[2] * n[2];
  double du[3] = {(vrel[0] - vn * n[0]) * dt, (vrel[1] - vn * n[1]) * dt, (vrel[2] - vn * n[2]) * dt};
  double s[3] = {old[0] + law->k_shear * du[0], old[1] + law->k_shear * du[1],
                 old[2] + law->k_shear * du[2]};
  double s2 = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
  double cap = law->friction * normal_force;
  if (s2 > cap * cap) {
    double scale = s2 > 0.0 ? cap / sqrt(s2) : 0.0;
    s[0] *= scale, s[1] *= scale, s[2] *= scale;
    double old2 = old[0] * old[0] + old[1] * old[1] + old[2] * old[2];
    s2 = s[0] * s[0] + s[1] * s[1] + s[2] * s[2]; /* at the cap now */
    double work = 0.5 * ((old[0] + s[0]) * du[0] + (old[1] + s[1]) * du[1] + (old[2] + s[2]) * du[2]);
    *slip = work - (s2 - old2) * law->half_compliance_shear;
  }
  shear[0] = s[0], shear[1] = s[1], shear[2] = s[2];
  return s2 * law->half_compliance_shear;
}

/* The squared size of a history vector, and its inverse: 1 below the smallest normal double
 * (for no history, or a force under 1e-154 N), where the inverse of a subnormal would be
 * infinite and 0 times it, for a component exactly in the plane, not a number; the rescale is
 * then 1, as it is to rounding. */
static inline double crater_history_mag2(const double h[3]) { return h[0] * h[0] + h[1] * h[1] + h[2] * h[2]; }
static inline double crater_history_inverse(double mag2) { return 1.0 / (mag2 >= DBL_MIN ? mag2 : 1.0); }

__attribute__((always_inline)) static inline double crater_tangential_force(const crater_contact_law *law, const double n[3],
                                           const double vrel[3], double dt, double normal_force,
                                           double shear[3], double *slip) {
  double mag2 = crater_history_mag2(shear);
  return crater_tangential_force_from(law, n, vrel, dt, normal_force, shear, mag2, crater_history_inverse(mag2), slip);
}

/* Rolling moment on the body (history in roll), from the angular velocity of the other body
 * relative to it (wrel, the twist about n left out) over one step dt, for a contact of
 * effective radius r_eff carrying normal force fn. Returns the elastic energy the rolling
 * spring stores; *slip gets the work dissipated when it rolls at the cap. */
__attribute__((always_inline)) static inline double crater_rolling_moment(const crater_contact_law *law, const double n[3],
                                                                          const double wrel[3], double r_eff, double dt,
                                                                          double fn, double roll[3], double *slip) {
  crater_contact_law spring;
  spring.k_shear = law->k_shear * r_eff * r_eff;
  spring.friction = law->roll_friction * r_eff;
  spring.half_compliance_shear = spring.k_shear > 0.0 ? 0.5 / spring.k_shear : 0.0;
  return crater_tangential_force(&spring, n, wrel, dt, fn, roll, slip);
}

/* A full contact: n is the unit normal from the body towards the other, overlap > 0.
 * Writes the force on the body; returns the normal force magnitude. With rolling resistance
 * (roll not NULL) it also writes the rolling moment on the body into moment, from wrel (the
 * other body's angular velocity relative to the body's) and r_eff. Each energy term of e gets
 * at most one addition per contact, so a contact's terms computed apart (into a zeroed e)
 * and added later give the same sums (forces.c relies on it). */
__attribute__((always_inline)) static inline double crater_contact_force_from(const crater_contact_law *law, const double n[3],
                                          double overlap, const double vrel[3], double dt,
                                          double shear[3], double mag2, double inv_mag2, double *dmax, double force[3],
                                          crater_contact_energy *e) {
  double fn = crater_normal_force(law, overlap, dmax, e), slip;
  double tangential = crater_tangential_force_from(law, n, vrel, dt, fn, shear, mag2, inv_mag2, &slip);
  e->elastic += fn * fn * law->half_compliance_unload + tangential;
  e->friction += slip;
  force[0] = shear[0] - fn * n[0];
  force[1] = shear[1] - fn * n[1];
  force[2] = shear[2] - fn * n[2];
  return fn;
}

__attribute__((always_inline)) static inline double crater_contact_force(const crater_contact_law *law, const double n[3],
                                          double overlap, const double vrel[3], double dt,
                                          double shear[3], double *dmax, double force[3],
                                          crater_contact_energy *e) {
  double mag2 = crater_history_mag2(shear);
  return crater_contact_force_from(law, n, overlap, vrel, dt, shear, mag2, crater_history_inverse(mag2), dmax, force, e);
}

/* crater_contact_force with rolling resistance: also the rolling moment on the body. */
__attribute__((always_inline)) static inline double crater_contact_force_rolling(
    const crater_contact_law *law, const double n[3], double overlap, const double vrel[3], const double wrel[3],
    double r_eff, double dt, double shear[3], double roll[3], double *dmax, double force[3], double moment[3],
    crater_contact_energy *e) {
  double fn = crater_normal_force(law, overlap, dmax, e), slip, roll_slip;
  double tangential = crater_tangential_force(law, n, vrel, dt, fn, shear, &slip);
  double rolling = crater_rolling_moment(law, n, wrel, r_eff, dt, fn, roll, &roll_slip);
  e->elastic += fn * fn * law->half_compliance_unload + (tangential + rolling);
  e->friction += slip + roll_slip;
  force[0] = shear[0] - fn * n[0];
  force[1] = shear[1] - fn * n[1];
  force[2] = shear[2] - fn * n[2];
  moment[0] = roll[0], moment[1] = roll[1], moment[2] = roll[2];
  return fn;
}

/* The elastic energy a contact holds now, from its overlap and history (read, not changed):
 * F_n^2/(2 k_unload) + |F_s|^2/(2 k_s), and with rolling resistance |M|^2/(2 k_s R^2) for a
 * contact of effective radius r_eff: what unloading would give back. */
static inline double crater_contact_stored_energy(const crater_contact_law *law, double overlap, double dmax,
                                                  const double shear[3], const double roll[3], double r_eff) {
  crater_contact_energy e = {0, 0, 0};
  double fn = crater_normal_force(law, overlap, &dmax, &e);
  double rolling = 0.0;
  if (roll && !(law->roll_friction <= 0.0 || law->k_shear <= 0.0))
    rolling = (roll[0] * roll[0] + roll[1] * roll[1] + roll[2] * roll[2]) * law->half_compliance_shear / (r_eff * r_eff);
  return fn * fn * law->half_compliance_unload +
         (shear[0] * shear[0] + shear[1] * shear[1] + shear[2] * shear[2]) * law->half_compliance_shear + rolling;
}

/* PFC's local damping of one degree of freedom, F - alpha |M| sign(v), M the force whose size
 * sets it: F itself single-rate, the mean force of the grain's own step multi-rate. Branch-free:
 * in a bed at rest the signs of the velocity components are random, and a branch on each
 * mispredicts half the time. Multiplying by sign(v) in {-1, 0, 1} is exact, so the result is
 * the same bits as the branching form. The sign is a selection of doubles (NaN's is 0), which
 * integration's loop over grains makes in vector registers; an int among the doubles kept that
 * loop scalar for SSE2. */
static inline double crater_local_damping_of(double force, double mean, double velocity, double alpha) {
  double sign = velocity > 0.0 ? 1.0 : velocity < 0.0 ? -1.0 : 0.0;
  return force - alpha * fabs(mean) * sign;
}

static inline double crater_local_damping(double force, double velocity, double alpha) {
  return crater_local_damping_of(force, force, velocity, alpha);
}

#endif
