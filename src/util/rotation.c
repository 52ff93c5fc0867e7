#include "util/rotation.h"

#include <math.h>

void crater_quat_rotate(const double q[4], const double v[3], double out[3]) {
  /* v' = v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z) */
  double u[3] = {q[1], q[2], q[3]}, c[3], cc[3];
  crater_cross(u, v, c);
  crater_cross(u, c, cc);
  for (int i = 0; i < 3; i++) out[i] = v[i] + 2.0 * (q[0] * c[i] + cc[i]);
}

void crater_quat_conj_rotate(const double q[4], const double v[3], double out[3]) {
  double qc[4] = {q[0], -q[1], -q[2], -q[3]};
  crater_quat_rotate(qc, v, out);
}

void crater_quat_turn(double q[4], const double w[3], double dt) {
  double wmag = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  if (!(wmag > 0.0)) return;
  double half = 0.5 * wmag * dt, s = sin(half) / wmag;
  double dq[4] = {cos(half), w[0] * s, w[1] * s, w[2] * s};
  double nq[4];
  nq[0] = dq[0] * q[0] - dq[1] * q[1] - dq[2] * q[2] - dq[3] * q[3];
  nq[1] = dq[0] * q[1] + dq[1] * q[0] + dq[2] * q[3] - dq[3] * q[2];
  nq[2] = dq[0] * q[2] - dq[1] * q[3] + dq[2] * q[0] + dq[3] * q[1];
  nq[3] = dq[0] * q[3] + dq[1] * q[2] - dq[2] * q[1] + dq[3] * q[0];
  double norm = sqrt(nq[0] * nq[0] + nq[1] * nq[1] + nq[2] * nq[2] + nq[3] * nq[3]);
  for (int c = 0; c < 4; c++) q[c] = nq[c] / norm;
}
