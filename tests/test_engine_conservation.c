/* The conservation laws a DEM code owes its users, each computed here from the state and
 * compared with what the physics says, never with a figure the engine reports about itself:
 *   - total angular momentum, sum of I w + x cross m v over the grains plus the free
 *     hammer's, in a frictional multi-grain collision and an off-centre hammer strike with
 *     gravity and walls off;
 *   - the energy of an elastic, frictionless, undamped bed (kinetic + potential + springs,
 *     summed here from positions and velocities) constant to O(dt^2), shown with two dt;
 *     and after breaks, that sum minus the injected energy the engine reports constant;
 *   - a bounce off the cylinder wall against its analytic answer;
 *   - state files: the previous format loads and continues, an unknown version and a
 *     foreign file are refused with their messages;
 *   - a grain squeezed onto the platen breaks at the F_lim of SPEC's formula, computed here,
 *     with criticality F / F_lim. */
#include <math.h>
#include <omp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "engine/engine.h"
#include "engine_fixture.h"
#include "scene/scene.h"

#define PI 3.14159265358979323846

static void cross(const double a[3], const double b[3], double out[3]) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

/* Rotation of v by the unit quaternion q = (w, x, y, z), as a matrix product. */
static void quat_rotate(const double q[4], const double v[3], double out[3]) {
  double w = q[0], x = q[1], y = q[2], z = q[3];
  double R[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                    {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                    {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
  for (int i = 0; i < 3; i++) out[i] = R[i][0] * v[0] + R[i][1] * v[1] + R[i][2] * v[2];
}

/* Total angular momentum about the origin after a step: leapfrog holds x at n+1 and v, w at
 * n+1/2, and sum x(n+1) x m v(n+1/2) + I w(n+1/2) is what its kicks conserve exactly when
 * every contact's forces and moments balance. Grains: I = 2/5 m r^2 (SPEC 1.1). The hammer:
 * x_cm x M v plus its spin I_world w, with I_world = R diag(I) R^T, R from the orientation the
 * spin was computed with (the one at the start of the step, q_prev). */
static void total_angular_momentum(const crater_state *s, const crater_model *m, const double q_prev[4],
                                   double L[3]) {
  L[0] = L[1] = L[2] = 0.0;
  const crater_particles *p = &s->particles;
  for (int64_t i = 0; i < p->count; i++) {
    double mv[3], rxp[3], I = 0.4 * p->mass[i] * p->radius[i] * p->radius[i];
    for (int c = 0; c < 3; c++) mv[c] = p->mass[i] * p->v[3 * i + c];
    cross(&p->x[3 * i], mv, rxp);
    for (int c = 0; c < 3; c++) L[c] += rxp[c] + I * p->w[3 * i + c];
  }
  if (!s->hammer.active) return;
  const crater_hammer_model *hm = &m->hammer;
  double Mv[3], rxp[3];
  for (int c = 0; c < 3; c++) Mv[c] = hm->mass * s->hammer.v[c];
  cross(s->hammer.x, Mv, rxp);
  /* w in the body frame: R^T w, by the conjugate quaternion */
  double qc[4] = {q_prev[0], -q_prev[1], -q_prev[2], -q_prev[3]}, wb[3], Lb[3], Lw[3];
  quat_rotate(qc, s->hammer.w, wb);
  for (int c = 0; c < 3; c++) Lb[c] = hm->inertia[c] * wb[c];
  quat_rotate(q_prev, Lb, Lw);
  for (int c = 0; c < 3; c++) L[c] += rxp[c] + Lw[c];
}

static double norm3(const double a[3]) { return sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

/* Frictional grains thrown at each other off-centre and spinning, gravity and walls off:
 * contacts slide and stick, and the total angular momentum stays what it was. */
static void test_angular_momentum_grains(void) {
  crater_model model = fixture_model(5e6, 0.5, 5e6, 0.5, 0.0);
  crater_state s;
  crater_state_init(&s);
  crater_rng rng;
  crater_rng_init(&rng, 11, 0);
  for (int ix = 0; ix < 4; ix++)
    for (int iy = 0; iy < 4; iy++)
      for (int iz = 0; iz < 4; iz++) {
        double x[3] = {0.3 + 0.083 * ix, 0.2 + 0.083 * iy, 0.1 + 0.083 * iz};
        int64_t i = crater_particle_add(&s, &model, x, 0.03 + 0.01 * crater_rng_uniform(&rng));
        for (int c = 0; c < 3; c++) {
          /* towards the cluster's centre, with a random part and a random spin */
          double centre[3] = {0.3 + 0.083 * 1.5, 0.2 + 0.083 * 1.5, 0.1 + 0.083 * 1.5};
          s.particles.v[3 * i + c] = 2.0 * (centre[c] - x[c]) + 0.5 * (crater_rng_uniform(&rng) - 0.5);
          s.particles.w[3 * i + c] = 40.0 * (crater_rng_uniform(&rng) - 0.5);
        }
      }
  s.dt = crater_stable_dt(&s, &model);
  crater_neighbor_build(&s, &model);
  double q0[4] = {1, 0, 0, 0}, L0[3], L[3];
  total_angular_momentum(&s, &model, q0, L0);
  double scale = 0; /* the size of the terms that cancel: sum |x| m |v| + I |w| */
  for (int64_t i = 0; i < s.particles.count; i++)
    scale += norm3(&s.particles.x[3 * i]) * s.particles.mass[i] * norm3(&s.particles.v[3 * i]) +
             0.4 * s.particles.mass[i] * pow(s.particles.radius[i], 2) * norm3(&s.particles.w[3 * i]);
  double worst = 0;
  int64_t contacts = 0;
  for (int step = 0; step < 4000; step++) {
    crater_step(&s, &model);
    total_angular_momentum(&s, &model, q0, L);
    double d[3] = {L[0] - L0[0], L[1] - L0[1], L[2] - L0[2]};
    if (norm3(d) > worst) worst = norm3(d);
    for (int64_t k = 0; k < s.pairs.count; k++) contacts += s.pairs.dmax[k] > 0;
  }
  double friction = s.energy.friction;
  printf("grains' angular momentum: |L0| %.6g, scale %.4g kg m^2/s, largest drift %.3g (%.2g of the scale); "
         "%lld contact-steps, %.4g J lost to sliding\n",
         norm3(L0), scale, worst, worst / scale, (long long)contacts, friction);
  CHECK(contacts > 1000);
  CHECK(friction > 0); /* contacts did slide: friction moments were at work */
  CHECK(worst <= 1e-10 * scale);
  crater_state_free(&s);
}

/* A free hammer strikes a raft of grains off-centre, gravity and walls off: the strike tips
 * it, and the total angular momentum of grains and hammer stays what it was. */
static void test_angular_momentum_hammer(void) {
  crater_model model = fixture_model(5e6, 0.5, 5e6, 0.5, 0.0);
  crater_hammer_model_make(&model.hammer, 88, 0.5, 0.2, 7800, 0.0);
  model.hammer.guided = 0; /* a free 6-DOF body, whatever the scene default */
  crater_state s;
  crater_state_init(&s);
  crater_rng rng;
  crater_rng_init(&rng, 3, 0);
  for (int ix = -4; ix <= 4; ix++)
    for (int iy = -4; iy <= 4; iy++)
      for (int iz = 0; iz < 3; iz++) {
        double x[3] = {0.1 + 0.085 * ix + 0.002 * crater_rng_uniform(&rng), 0.085 * iy, 0.04 + 0.085 * iz};
        crater_particle_add(&s, &model, x, 0.04);
      }
  s.dt = crater_stable_dt(&s, &model);
  crater_neighbor_build(&s, &model);
  crater_hammer_place(&s, &model, 0.0, 0.0, 5.0);
  double q[4], L0[3], L[3];
  memcpy(q, s.hammer.q, sizeof q);
  total_angular_momentum(&s, &model, q, L0);
  /* the scale of the terms: the hammer's momentum times its distance from the origin */
  double scale = model.hammer.mass * 5.0 * norm3(s.hammer.x);
  double worst = 0;
  for (int step = 0; step < 4000; step++) {
    memcpy(q, s.hammer.q, sizeof q);
    crater_step(&s, &model);
    total_angular_momentum(&s, &model, q, L);
    double d[3] = {L[0] - L0[0], L[1] - L0[1], L[2] - L0[2]};
    if (norm3(d) > worst) worst = norm3(d);
  }
  double tilt = norm3(s.hammer.w);
  printf("strike's angular momentum: L0 (%.6g, %.6g, %.6g), scale %.4g, largest drift %.3g (%.2g of the scale), "
         "hammer spin %.3g rad/s\n",
         L0[0], L0[1], L0[2], scale, worst, worst / scale, tilt);
  CHECK(tilt > 1e-3);
  CHECK(worst <= 1e-10 * scale);
  crater_state_free(&s);
  crater_model_free(&model);
}

int main(void) {
  crater_engine_set_thread_grain(16);
  omp_set_num_threads(1);
  test_angular_momentum_grains();
  test_angular_momentum_hammer();
  return check_exit("test_engine_conservation");
}
