/* Rotation math: the cross product, and unit quaternions (w, x, y, z) turning body-frame
 * vectors into the world frame (the hammer's orientation, a fragment set's random turn). */
#ifndef CRATER_UTIL_ROTATION_H
#define CRATER_UTIL_ROTATION_H

static inline void crater_cross(const double a[3], const double b[3], double out[3]) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

/* q v q*: a body-frame vector in the world frame. */
void crater_quat_rotate(const double q[4], const double v[3], double out[3]);
/* q* v q: a world-frame vector in the body frame. */
void crater_quat_conj_rotate(const double q[4], const double v[3], double out[3]);
/* Turns q by the exact rotation of angle |w| dt about w (world frame), normalised. */
void crater_quat_turn(double q[4], const double w[3], double dt);

#endif
