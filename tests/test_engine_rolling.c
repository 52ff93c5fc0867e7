/* Rolling resistance (the contact law's optional rolling spring, capped at mu_r R F_n), against
 * analytic answers:
 *   - a ball rolling on the platen: with the moment at its cap mu_r r m g and rolling without
 *     slip, (m + I / r^2) a = -mu_r m g, so a = -(5/7) mu_r g; it stops after 7 v0^2 / (10 mu_r g);
 *   - its kinetic energy goes into the rolling slip, which the books take as friction;
 *   - two frictionless grains that spin against each other: the pair's rolling moments are
 *     equal and opposite and its normal force central, so the total angular momentum
 *     sum(I w + x x m v) stays what it was (leapfrog keeps it exactly: x(n+1) x v(n+1/2) =
 *     x(n) x v(n+1/2)); with friction the arms r_a, r_b of the tangential force would leave
 *     a torque of overlap x F_t. */
#include <math.h>
#include <stdio.h>

#include "check.h"
#include "engine_fixture.h"

static const double G = 9.8, R = 0.04;

static void rolling_on_platen(void) {
  const double mu_r = 0.1, v0 = 1.0;
  crater_model m = fixture_model(1e6, 0.5, 1e6, 0.5, 0.0);
  m.walls = CRATER_WALL_PLATEN;
  m.gravity = G;
  m.gravity_vector[2] = -G;
  m.wall_law.roll_friction = mu_r;
  crater_state s;
  crater_state_init(&s);
  double mass = sphere_mass(R, m.density);
  /* resting on its loading line: k_load delta = m g */
  double x[3] = {0.0, 0.0, R - mass * G / m.wall_law.k_load};
  crater_particle_add(&s, &m, x, R);
  s.particles.v[0] = v0;
  s.particles.w[1] = v0 / R; /* rolling: the contact point at rest */
  s.dt = 1e-4;
  crater_neighbor_build(&s, &m);
  crater_energy_reset(&s, &m);
  const double a = 5.0 / 7.0 * mu_r * G;
  const double t_half = 0.5 * v0 / a;
  while (s.time < t_half - 0.5 * s.dt) crater_step(&s, &m);
  /* the velocity lives at half steps */
  double t_v = s.time - 0.5 * s.dt;
  CHECK_REL(s.particles.v[0], v0 - a * t_v, 2e-3);
  /* still rolling, not sliding: the contact point moves only by the ringing of the undamped
   * tangential spring, which starts slack while the rolling needs m a from it: velocity
   * amplitude m a / sqrt(k_s m_eff), with m_eff = 2 m / 7 the mass of the rolling mode */
  double ringing = mass * a / sqrt(m.wall_law.k_shear * 2.0 * mass / 7.0);
  CHECK(fabs(s.particles.w[1] * R - s.particles.v[0]) <= 1.2 * ringing);
  double e0 = 0.5 * mass * v0 * v0 + 0.5 * 0.4 * mass * R * R * (v0 / R) * (v0 / R);
  /* energy: kinetic lost = dissipated (rolling slip, booked as friction) */
  CHECK(fabs(crater_energy_residual(&s.energy)) < 1e-5 * e0);
  CHECK(s.energy.friction > 0.4 * e0);
  while (s.time < 3.0 * v0 / a && fabs(s.particles.v[0]) > 1e-9) crater_step(&s, &m);
  double stop = 7.0 * v0 * v0 / (10.0 * mu_r * G);
  CHECK_REL(s.particles.x[0], stop, 3e-3);
  CHECK(fabs(s.particles.v[0]) < 1e-3);
  crater_state_free(&s);
}

static void angular_momentum(const crater_state *s, double L[3]) {
  const crater_particles *p = &s->particles;
  L[0] = L[1] = L[2] = 0.0;
  for (int64_t i = 0; i < p->count; i++) {
    const double *x = &p->x[3 * i], *v = &p->v[3 * i], *w = &p->w[3 * i];
    double inertia = 1.0 / p->inv_inertia[i], m = p->mass[i];
    L[0] += inertia * w[0] + m * (x[1] * v[2] - x[2] * v[1]);
    L[1] += inertia * w[1] + m * (x[2] * v[0] - x[0] * v[2]);
    L[2] += inertia * w[2] + m * (x[0] * v[1] - x[1] * v[0]);
  }
}

/* Two frictionless grains pressed together, spinning about the same axis in opposite senses;
 * returns the spin left on the first after they part. */
static double counter_spin(double mu_r) {
  crater_model m = fixture_model(1e6, 0.5, 1e6, 0.0, 0.0);
  m.particle_law.roll_friction = mu_r;
  crater_state s;
  crater_state_init(&s);
  double xa[3] = {0.0, 0.0, 0.0}, xb[3] = {2.0 * R - 0.004, 0.001, -0.002};
  crater_particle_add(&s, &m, xa, R);
  crater_particle_add(&s, &m, xb, R);
  s.particles.w[1] = 30.0, s.particles.w[2] = 5.0;
  s.particles.w[3 + 1] = -30.0, s.particles.w[3 + 0] = 7.0;
  s.particles.v[3 + 1] = 0.2;
  s.dt = 2e-5;
  crater_neighbor_build(&s, &m);
  double L0[3], L1[3];
  /* leapfrog: the momenta at a half step, before the first step's forces */
  angular_momentum(&s, L0);
  for (int k = 0; k < 4000; k++) crater_step(&s, &m);
  angular_momentum(&s, L1);
  double scale = fabs(L0[0]) + fabs(L0[1]) + fabs(L0[2]);
  for (int c = 0; c < 3; c++) CHECK_NEAR(L1[c], L0[c], 1e-12 * scale);
  /* the rolling moments' history is held only in a run with rolling resistance */
  CHECK((s.particles.platen_roll != NULL && s.pairs.roll != NULL) == (mu_r > 0.0));
  double spin = s.particles.w[1];
  crater_state_free(&s);
  return spin;
}

int main(void) {
  rolling_on_platen();
  double free_spin = counter_spin(0.0), resisted_spin = counter_spin(0.3);
  /* the rolling moment opposed the relative rotation while they touched */
  CHECK(resisted_spin < free_spin - 1e-3);
  return check_exit("test_engine_rolling");
}
