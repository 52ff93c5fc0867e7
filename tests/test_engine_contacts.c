/* Analytic cases of the contact law and the integrator (docs/model.md §2-§4). Every expected
 * value is computed here from the formulas, never from the code under test. */
#include <math.h>
#include <omp.h>
#include <stdint.h>
#include <stdio.h>

#include "check.h"
#include "engine/contact.h"
#include "engine/contact_batch.h"
#include "engine/engine.h"
#include "engine_fixture.h"
#include "scene/scene.h"
#include "sim/model.h"

#define PI 3.14159265358979323846

/* Two equal spheres approaching head-on along x with speed v each. Returns the contact
 * duration and the relative speed after, and tracks momentum and the minimum force. */
typedef struct impact {
  double duration, v_rel_after, momentum_before, momentum_after, min_normal_force;
} impact;

static impact two_sphere_impact(double kn, double rh, double v, double dt_fraction) {
  crater_model model = fixture_model(kn, rh, 0.0, 0.5, 0.0);
  crater_state s;
  crater_state_init(&s);
  double r = 0.04;
  double gap = 1e-3; /* start just apart */
  double xa[3] = {-r - gap / 2, 0, 0}, xb[3] = {r + gap / 2, 0, 0};
  crater_particle_add(&s, &model, xa, r);
  crater_particle_add(&s, &model, xb, r);
  s.particles.v[0] = v;
  s.particles.v[3] = -v;
  double m = s.particles.mass[0];
  double mstar = m / 2;
  double k_max = model.particle_law.k_unload;
  s.dt = dt_fraction * sqrt(mstar / k_max);
  impact out = {0, 0, 0, 0, 0};
  out.momentum_before = m * s.particles.v[0] + m * s.particles.v[3];
  int in_contact = 0, done = 0;
  double t_start = 0;
  for (int step = 0; step < 1000000 && !done; step++) {
    crater_step(&s, &model);
    /* contact force on particle 0 from the pair: f (no walls, no gravity) */
    double fx = s.particles.f[0];
    if (-fx < out.min_normal_force) out.min_normal_force = -fx; /* repulsive force on a is -x */
    int touching = s.pairs.count > 0 && s.pairs.dmax[0] > 0.0;
    double overlap = 2 * r - (s.particles.x[3] - s.particles.x[0]);
    (void)overlap;
    if (touching && !in_contact) in_contact = 1, t_start = s.time - s.dt;
    if (!touching && in_contact) {
      out.duration = (s.time - s.dt) - t_start;
      done = 1;
    }
  }
  /* v holds v(n+1/2) after the step: the velocity of free flight once separated */
  out.v_rel_after = s.particles.v[3] - s.particles.v[0];
  out.momentum_after = m * s.particles.v[0] + m * s.particles.v[3];
  crater_state_free(&s);
  return out;
}

static void test_elastic_impact(void) {
  double kn = 5e6, r = 0.04, m = sphere_mass(r, 2600);
  double expected = PI * sqrt((m / 2) / kn); /* pi sqrt(m_eff / k) */
  impact im = two_sphere_impact(kn, 1.0, 1.0, 0.02);
  /* the contact begins and ends between steps: duration is known to one step */
  double dt = 0.02 * sqrt((m / 2) / kn);
  CHECK_NEAR(im.duration, expected, 1.5 * dt);
  CHECK_REL(im.v_rel_after, 2.0, 1e-3); /* restitution 1: relative speed 2 m/s after */
  CHECK_NEAR(im.momentum_after, im.momentum_before, 1e-12);
}

static void test_hysteretic_restitution(void) {
  const double rhs[] = {1.0, 0.8, 0.5, 0.2};
  const double speeds[] = {0.1, 1.0, 5.0, 14.0};
  for (int a = 0; a < 4; a++)
    for (int b = 0; b < 4; b++) {
      double v = speeds[b] / 2; /* each sphere moves at half the impact speed */
      impact im = two_sphere_impact(5e6, rhs[a], v, 0.02);
      double e = im.v_rel_after / (2 * v);
      CHECK_REL(e, sqrt(rhs[a]), 5e-3);
      CHECK(im.min_normal_force >= 0.0); /* never tensile */
      CHECK_NEAR(im.momentum_after, im.momentum_before, 1e-12 * (1 + fabs(im.momentum_before)));
    }
  /* and at the default time step (safety 0.4 of sqrt(m/k_unload) with m the sphere mass) */
  impact im = two_sphere_impact(5e6, 0.5, 7.0, 0.4 / sqrt(0.5));
  CHECK_REL(im.v_rel_after / 14.0, sqrt(0.5), 0.03);
}

/* A sphere dropped on the platen with speed v0 and no gravity: restitution sqrt(R_h). */
static void test_platen_impact(void) {
  const double rhs[] = {1.0, 0.5, 0.2};
  for (int a = 0; a < 3; a++) {
    crater_model model = fixture_model(1e8, rhs[a], 1e8, 0.5, 0.0);
    model.walls = CRATER_WALL_PLATEN;
    crater_state s;
    crater_state_init(&s);
    double r = 0.04, x[3] = {0, 0, r + 1e-4};
    crater_particle_add(&s, &model, x, r);
    s.particles.v[2] = -3.0;
    s.dt = 0.02 * sqrt(s.particles.mass[0] / model.wall_law.k_unload);
    for (int i = 0; i < 100000 && !(s.particles.v[2] > 0 && s.particles.x[2] > r + 1e-4); i++) crater_step(&s, &model);
    CHECK_REL(s.particles.v[2] / 3.0, sqrt(rhs[a]), 3e-3);
    CHECK_NEAR(s.particles.v[0], 0.0, 1e-12); /* head-on: no sideways kick, no spin */
    CHECK_NEAR(s.particles.w[1], 0.0, 1e-12);
    crater_state_free(&s);
  }
}

/* A sphere resting on the platen: force m g; overlap m g / k for the elastic law, and on the
 * unloading line delta0 + m g / k_unload for the hysteretic one. */
static void test_resting_sphere(void) {
  const double rhs[] = {1.0, 0.5};
  for (int a = 0; a < 2; a++) {
    double k = 1e8, g = 9.8;
    crater_model model = fixture_model(k, rhs[a], 1e8, 0.5, 0.7);
    model.walls = CRATER_WALL_PLATEN;
    model.gravity = g;
    model.gravity_vector[2] = -g;
    crater_state s;
    crater_state_init(&s);
    double r = 0.04, x[3] = {0, 0, r + 0.001};
    crater_particle_add(&s, &model, x, r);
    s.dt = crater_stable_dt(&s, &model);
    for (int i = 0; i < 20000; i++) crater_step(&s, &model);
    double m = s.particles.mass[0];
    double overlap = r - s.particles.x[2];
    crater_contact_law law = crater_contact_law_make(k, rhs[a], 1e8, 0.5);
    double dmax = s.particles.platen_dmax[0];
    double expected = rhs[a] == 1.0 ? m * g / k : dmax * (1 - law.rh) + m * g / law.k_unload;
    CHECK_REL(overlap, expected, 1e-6);
    /* contact force = weight: the unbalanced force f (contact + gravity) vanishes */
    CHECK_NEAR(s.particles.f[2], 0.0, 1e-6 * m * g);
    crater_state_free(&s);
  }
}

/* Mass on a spring: a sphere pressed onto the platen by gravity oscillates about m g / k with
 * period 2 pi sqrt(m/k) while it stays in contact. The conventional energy (1/2 m v^2 with
 * v the mean of the half-step velocities) has a bounded error that shrinks as dt^2;
 * leapfrog's own measure closes to rounding. */
typedef struct spring_run {
  double period, conventional_error, leapfrog_error;
} spring_run;

static spring_run mass_on_spring(double safety) {
  double k = 1e8, g = 9.8, r = 0.04;
  crater_model model = fixture_model(k, 1.0, 0.0, 0.0, 0.0);
  model.walls = CRATER_WALL_PLATEN;
  model.gravity = g;
  model.gravity_vector[2] = -g;
  crater_state s;
  crater_state_init(&s);
  double m = sphere_mass(r, 2600);
  double eq = m * g / k;
  double x[3] = {0, 0, r - eq - 0.5 * eq}; /* displaced by half the static overlap: stays in contact */
  crater_particle_add(&s, &model, x, r);
  s.dt = safety * sqrt(m / k);
  double z_eq = r - eq;
  double E0 = 0.5 * k * (1.5 * eq) * (1.5 * eq) + m * g * x[2];
  double first = -1, last = -1;
  int crossings = 0;
  double prev = x[2] - z_eq, conv_err = 0, lf_err = 0;
  crater_energy_reset(&s, &model);
  for (int i = 0; i < 200000; i++) {
    double z_before = s.particles.x[2];
    double v_before = s.particles.v[2];
    crater_step(&s, &model);
    /* step n evaluated at z_before; v(n) ~ (v(n-1/2) + v(n+1/2))/2 */
    double vn = 0.5 * (v_before + s.particles.v[2]);
    double delta = r - z_before;
    double e_conv = 0.5 * m * vn * vn + 0.5 * k * delta * delta + m * g * z_before;
    if (i > 0 && fabs(e_conv - E0) > conv_err) conv_err = fabs(e_conv - E0);
    double lf = fabs(crater_energy_residual(&s.energy));
    if (lf > lf_err) lf_err = lf;
    double now = s.particles.x[2] - z_eq;
    if (prev < 0 && now >= 0) {
      double t_cross = s.time - s.dt * now / (now - prev); /* interpolated */
      if (first < 0) first = t_cross;
      last = t_cross;
      crossings++;
    }
    prev = now;
  }
  spring_run out;
  out.period = (last - first) / (crossings - 1);
  out.conventional_error = conv_err / (0.5 * k * (0.5 * eq) * (0.5 * eq));
  out.leapfrog_error = lf_err / (0.5 * k * (0.5 * eq) * (0.5 * eq));
  crater_state_free(&s);
  return out;
}

static void test_mass_on_spring(void) {
  double k = 1e8, m = sphere_mass(0.04, 2600);
  double T = 2 * PI * sqrt(m / k);
  spring_run coarse = mass_on_spring(0.2), fine = mass_on_spring(0.1);
  CHECK_REL(coarse.period, T, 3e-3);  /* leapfrog: relative period error (w dt)^2/24 */
  CHECK_REL(fine.period, T, 1e-3);
  CHECK(fabs(fine.period - T) < fabs(coarse.period - T));
  CHECK(coarse.conventional_error < 0.05);                 /* bounded */
  double ratio = coarse.conventional_error / fine.conventional_error;
  CHECK(ratio > 3.0 && ratio < 5.0);                        /* second order: ~4 */
  CHECK(coarse.leapfrog_error < 1e-6);
  printf("mass on spring: T %.6g s, periods %.6g / %.6g, energy error %.3g / %.3g (ratio %.2f), leapfrog %.2g\n",
         T, coarse.period, fine.period, coarse.conventional_error, fine.conventional_error, ratio,
         coarse.leapfrog_error);
}

/* A sphere on an incline (gravity tilted by theta) with friction mu, starting at rest at its
 * static overlap: it rolls without slipping, a = 5/7 g sin(theta), while tan(theta) < 3.5 mu,
 * and slides, a = g (sin(theta) - mu cos(theta)), above. */
static double incline_acceleration(double theta, double mu, double *spin_ratio) {
  double g = 9.8, k = 1e8, r = 0.04;
  crater_model model = fixture_model(k, 1.0, k, mu, 0.0);
  model.walls = CRATER_WALL_PLATEN;
  model.gravity = g;
  model.gravity_vector[0] = g * sin(theta);
  model.gravity_vector[2] = -g * cos(theta);
  crater_state s;
  crater_state_init(&s);
  double m = sphere_mass(r, 2600);
  double x[3] = {0, 0, r - m * g * cos(theta) / k};
  crater_particle_add(&s, &model, x, r);
  s.dt = 0.1 * sqrt(m / k);
  double T = 0.2;
  while (s.time < T) crater_step(&s, &model);
  /* x(t) = a t^2 / 2 from rest */
  double a = 2 * s.particles.x[0] / (s.time * s.time);
  /* rolling: v = w r; sliding: v > w r */
  *spin_ratio = s.particles.w[1] * r / s.particles.v[0];
  crater_state_free(&s);
  return a;
}

static void test_incline(void) {
  double g = 9.8, mu = 0.3, spin;
  double theta_roll = atan(0.5 * 3.5 * mu);  /* well below tan(theta) = 3.5 mu */
  double a_roll = incline_acceleration(theta_roll, mu, &spin);
  CHECK_REL(a_roll, 5.0 / 7.0 * g * sin(theta_roll), 0.01);
  CHECK_REL(spin, 1.0, 0.02);
  double theta_slide = atan(1.5 * 3.5 * mu); /* above */
  double a_slide = incline_acceleration(theta_slide, mu, &spin);
  CHECK_REL(a_slide, g * (sin(theta_slide) - mu * cos(theta_slide)), 0.01);
  CHECK(spin < 0.9);
  printf("incline: rolling a = %.5g (5/7 g sin = %.5g), sliding a = %.5g (expected %.5g)\n", a_roll,
         5.0 / 7.0 * g * sin(theta_roll), a_slide, g * (sin(theta_slide) - mu * cos(theta_slide)));
}

/* Local damping, no gravity: a sphere bounces on an elastic contact and leaves with its speed
 * times sqrt((1 - alpha)/(1 + alpha)). */
static void test_local_damping(void) {
  const double alphas[] = {0.7, 0.3, 0.0};
  for (int a = 0; a < 3; a++) {
    crater_model model = fixture_model(1e8, 1.0, 0.0, 0.0, alphas[a]);
    model.walls = CRATER_WALL_PLATEN;
    crater_state s;
    crater_state_init(&s);
    double r = 0.04, x[3] = {0, 0, r + 1e-4};
    crater_particle_add(&s, &model, x, r);
    s.particles.v[2] = -2.0;
    s.dt = 0.01 * sqrt(s.particles.mass[0] / 1e8);
    while (!(s.particles.x[2] > r + 1e-4 && s.particles.v[2] > 0)) crater_step(&s, &model);
    double expected = sqrt((1 - alphas[a]) / (1 + alphas[a]));
    CHECK_REL(s.particles.v[2] / 2.0, expected, 5e-3);
    crater_state_free(&s);
  }
}

/* The stable time step (docs/model.md §4): safety * min_i sqrt(m_i / k_max,i), where a grain is held
 * to the wall's stiffness only when it is within the skin of a wall. The scene's defaults:
 * k_unload = 2 k_m / (1 + R_h) = 6.667e6 N/m between grains (and against the hammer's
 * pebbles), 1.333e8 N/m against a wall; density 2600; skin 0.2 x 0.04 m = 8 mm. */
static void test_stable_dt(void) {
  crater_scene sc;
  crater_scene_defaults(&sc);
  crater_model model;
  crater_model_from_scene(&model, &sc);
  double k_free = 2 * 5e6 / 1.5, k_wall = 2 * 1e8 / 1.5;
  double r_big = 0.04, r_small = 0.01, R = 0.5 * sc.container_diameter;
  double m_big = 2600 * 4.0 / 3.0 * PI * pow(r_big, 3), m_small = 2600 * 4.0 / 3.0 * PI * pow(r_small, 3);
  /* a big grain on the platen, a small one in the middle of the container, far from walls:
   * the small grain's own contact with grains sets dt, not the wall's stiffness */
  crater_state s;
  crater_state_init(&s);
  double on_platen[3] = {0, 0, r_big}, middle[3] = {0.5, 0, 1.0};
  crater_particle_add(&s, &model, on_platen, r_big);
  int64_t small = crater_particle_add(&s, &model, middle, r_small);
  double free_dt = 0.4 * fmin(sqrt(m_small / k_free), sqrt(m_big / k_wall));
  CHECK_REL(crater_stable_dt(&s, &model), free_dt, 1e-12);
  /* the small grain 7 mm from the cylinder (within the skin): the wall's stiffness */
  s.particles.x[3 * small] = R - r_small - 0.007;
  CHECK_REL(crater_stable_dt(&s, &model), 0.4 * sqrt(m_small / k_wall), 1e-12);
  /* 9 mm from it (beyond the skin): its own again */
  s.particles.x[3 * small] = R - r_small - 0.009;
  CHECK_REL(crater_stable_dt(&s, &model), free_dt, 1e-12);
  /* 5 mm above the platen: the wall's */
  s.particles.x[3 * small] = 0.5, s.particles.x[3 * small + 2] = r_small + 0.005;
  CHECK_REL(crater_stable_dt(&s, &model), 0.4 * sqrt(m_small / k_wall), 1e-12);
  printf("stable dt: %.4g s free, %.4g s at a wall\n", free_dt, 0.4 * sqrt(m_small / k_wall));
  crater_state_free(&s);
  crater_model_free(&model);
}

/* The shear force carried into a turned contact plane (docs/model.md §2): last step's force
 * F, in the plane normal to z, is projected onto the plane normal to n, z turned by theta, and
 * rescaled to its magnitude. With no relative motion and no sliding the new force is that
 * vector, worked out here in long double. The small angles take the series form of the
 * rescale (x = (F.n)^2 / |F|^2 = 0.2 sin^2(theta) below 1e-8), the larger ones the square
 * root; a rescale of 1 + x instead of 1 + x/2, or none, is off by x/2 |F|, 3e-11 N at 1e-5
 * rad against a tolerance of 4e-15 N (both fail here). */
static void test_shear_rotation(void) {
  crater_contact_law law = crater_contact_law_make(5e6, 1.0, 5e6, 1e3);
  const double angles[] = {1e-7, 1e-5, 1e-3, 0.3};
  for (int a = 0; a < 4; a++) {
    double sin_t = sin(angles[a]), cos_t = cos(angles[a]);
    double n[3] = {0.8 * sin_t, 0.6 * sin_t, cos_t}, vrel[3] = {0, 0, 0};
    double shear[3] = {3.0, -1.5, 0.0}, slip = -1.0;
    long double f[3] = {3.0L, -1.5L, 0.0L}, fn = 0.0L, proj[3], size = 0.0L, size_proj = 0.0L;
    for (int c = 0; c < 3; c++) fn += f[c] * n[c];
    for (int c = 0; c < 3; c++) proj[c] = f[c] - fn * n[c], size += f[c] * f[c], size_proj += proj[c] * proj[c];
    long double scale = sqrtl(size / size_proj);
    double stored = crater_tangential_force(&law, n, vrel, 1e-5, 1e3, shear, &slip);
    double tol = 1.2e-15 * sqrt((double)size);
    for (int c = 0; c < 3; c++) CHECK_NEAR(shear[c], (double)(proj[c] * scale), tol);
    CHECK_NEAR(slip, 0.0, 0.0); /* it sticks */
    /* the stored energy is |F|^2 / (2 k_s): the magnitude kept */
    CHECK_REL(stored, (double)(size / (2.0L * 5e6L)), 4e-15);
  }
  /* a force so small that |F|^2 is subnormal, exactly in the plane: kept as it is (its inverse
   * once made a not-a-number of 0 times infinity that blew up a settle) */
  double n[3] = {0, 0, 1}, vrel[3] = {0, 0, 0}, shear[3] = {8e-156, -6e-156, 0.0}, slip = -1.0; /* |F|^2 = 1e-310 */
  crater_tangential_force(&law, n, vrel, 1e-5, 1e3, shear, &slip);
  CHECK(shear[0] == 8e-156 && shear[1] == -6e-156 && shear[2] == 0.0);
}

/* The batch of contacts (contact_batch.h), one vector loop for many contacts, against the
 * scalar contact law lane by lane: the same bits for every output, over lanes that load and
 * unload (to zero force too), stick and slide, carry a history turned a little or much, or
 * none, and lanes whose spheres are apart. The reference is the pair loop's scalar path written
 * out from the formulas of docs/model.md §2 over crater_contact_force. */
static uint64_t lcg_state = 12345;
static double uniform(void) {
  lcg_state = lcg_state * 6364136223846793005ull + 1442695040888963407ull;
  return (double)(lcg_state >> 11) * 0x1.0p-53;
}

static void test_contact_batch(void) {
  crater_contact_law law = crater_contact_law_make(1e6, 0.5, 8e5, 0.5);
  enum { BATCHES = 40 };
  int seen[6] = {0}; /* apart, loading, unloading, at zero force, sliding, turned far */
  for (int batch_no = 0; batch_no < BATCHES; batch_no++) {
    crater_contact_batch b;
    const int count = CRATER_BATCH - batch_no % 7;
    for (int j = 0; j < count; j++) {
      double ra = 0.01 + 0.02 * uniform(), rb = 0.01 + 0.02 * uniform(), reach = ra + rb;
      double u[3] = {uniform() - 0.5, uniform() - 0.5, uniform() - 0.5};
      double len = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
      double dist = j % 13 == 0 ? reach * (1.0 + 1e-3) : reach * (1.0 - 0.02 * uniform());
      double overlap = reach - dist, speed = j % 3 == 0 ? 1.0 : 0.01;
      for (int c = 0; c < 3; c++) {
        b.d[c][j] = dist * u[c] / len;
        b.dv[c][j] = speed * (uniform() - 0.5), b.wa[c][j] = 10.0 * (uniform() - 0.5), b.wb[c][j] = 10.0 * (uniform() - 0.5);
      }
      b.dist2[j] = b.d[0][j] * b.d[0][j] + b.d[1][j] * b.d[1][j] + b.d[2][j] * b.d[2][j];
      b.ra[j] = ra, b.rb[j] = rb;
      const double dmax_of[4] = {0.0, 0.5 * overlap, 1.5 * overlap, 3.0 * overlap};
      b.dmax[j] = dmax_of[j % 4];
      /* a history in the plane of n, with a normal part of 1e-6 of it (a small turn, the
       * series rescale), 3e-4 (x = 1e-7, just past the series) or 1e-2, or none */
      double n[3] = {u[0] / len, u[1] / len, u[2] / len}, t[3] = {n[1], -n[0], 0.0};
      double size = j % 5 == 0 ? 0.0 : 200.0 * overlap * uniform(), normal = j % 7 == 0 ? 1e-2 : j % 11 == 0 ? 3e-4 : 1e-6;
      for (int c = 0; c < 3; c++) b.shear[c][j] = size * (t[c] + normal * n[c]);
    }
    crater_contact_batch in = b;
    crater_contact_batch_run(&b, count, &law, 1e-5);
    for (int j = 0; j < count; j++) {
      double d[3] = {in.d[0][j], in.d[1][j], in.d[2][j]}, shear[3] = {in.shear[0][j], in.shear[1][j], in.shear[2][j]};
      double ra = in.ra[j], rb = in.rb[j], reach = ra + rb, dist = sqrt(in.dist2[j]), inv = 1.0 / dist;
      double n[3] = {d[0] * inv, d[1] * inv, d[2] * inv}, overlap = reach - dist, dmax = in.dmax[j];
      if (overlap <= 0.0) {
        seen[0]++;
        CHECK(b.on[j] == 0.0 && b.dmax[j] == 0.0 && b.shear[0][j] == 0.0 && b.shear[1][j] == 0.0 && b.shear[2][j] == 0.0);
        continue;
      }
      double s = dist / reach, sa = s * ra, sb = s * rb, wsum[3], spin[3], vrel[3], force[3], arm[3], moment[3];
      for (int c = 0; c < 3; c++) wsum[c] = sa * in.wa[c][j] + sb * in.wb[c][j];
      crater_cross(wsum, n, spin);
      for (int c = 0; c < 3; c++) vrel[c] = in.dv[c][j] - spin[c];
      double mag2 = crater_history_mag2(shear), sn = shear[0] * n[0] + shear[1] * n[1] + shear[2] * n[2];
      seen[5] += sn * sn >= 1e-8 * mag2 && mag2 > 0.0;
      seen[overlap > dmax ? 1 : 2]++;
      crater_contact_energy e = {0, 0, 0};
      double fn = crater_contact_force(&law, n, overlap, vrel, 1e-5, shear, &dmax, force, &e);
      seen[3] += fn == 0.0;
      seen[4] += e.friction != 0.0;
      for (int c = 0; c < 3; c++) arm[c] = s * n[c];
      crater_cross(arm, force, moment);
      CHECK(b.on[j] == 1.0 && b.dmax[j] == dmax);
      for (int c = 0; c < 3; c++) CHECK(b.f[c][j] == force[c] && b.m[c][j] == moment[c] && b.shear[c][j] == shear[c]);
      CHECK(b.elastic[j] == e.elastic && b.hysteresis[j] == e.hysteresis && b.friction[j] == e.friction);
    }
  }
  for (int k = 0; k < 6; k++) CHECK(seen[k] > 0); /* every case came up */
}

int main(void) {
  omp_set_num_threads(1);
  test_stable_dt();
  test_elastic_impact();
  test_hysteretic_restitution();
  test_platen_impact();
  test_resting_sphere();
  test_mass_on_spring();
  test_incline();
  test_local_damping();
  test_shear_rotation();
  test_contact_batch();
  return check_exit("test_engine_contacts");
}
