/* Particle breakage (docs/model.md §8-§10): the strength criterion, the split, dispersal and its
 * energy, the cadence, the comminution limit and Einav's relative breakage. Expected values
 * come from the formulas. */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "engine/engine.h"
#include "engine_fixture.h"
#include "scene/scene.h"
#include "sim/model.h"
#include "sim/psd.h"

#define PI 3.14159265358979323846

static crater_model breakage_model(int dispersal) {
  crater_scene sc;
  crater_scene_defaults(&sc);
  sc.tamping_blows = 0;
  sc.breakage_dispersal = dispersal;
  crater_model m;
  crater_model_from_scene(&m, &sc);
  m.walls = 0;
  m.gravity = 0;
  m.gravity_vector[2] = 0;
  m.damping = 0;
  return m;
}

/* Two grains pressed together, gravity off; grain 0 made weak so that it breaks. */
static void pressed_pair(crater_state *s, const crater_model *m, double overlap) {
  crater_state_init(s);
  double r = 0.04, xa[3] = {0, 0, 0}, xb[3] = {2 * r - overlap, 0, 0};
  crater_particle_add(s, m, xa, r);
  crater_particle_add(s, m, xb, r);
  s->dt = crater_stable_dt(s, m);
  crater_neighbor_build(s, m);
}

/* F_lim's closed form against its definition F / (pi r_F(F)^2) = sigma_lim, solved here by
 * bisection, for several diameters, r' and E'; and its scaling. */
static void test_force_limit(void) {
  crater_model m = breakage_model(DISPERSAL_RELAXED);
  const crater_strength_model *st = &m.strength;
  const double ds[] = {0.08, 0.0504, 0.03}, rs[] = {0.02, 0.04, 0.012}, es[] = {3.8e10, 5.7e10, 1e11};
  for (int a = 0; a < 3; a++)
    for (int b = 0; b < 3; b++)
      for (int c = 0; c < 3; c++) {
        double sigma = 3e9 * pow(ds[a] / 0.002, -3.0 / 10.0);
        double lo = 1e-6, hi = 1e12;
        for (int it = 0; it < 200; it++) {
          double f = sqrt(lo * hi);
          double rF = cbrt(3 * f * rs[b] / (4 * es[c]));
          if (f / (PI * rF * rF) < sigma) lo = f; else hi = f;
        }
        CHECK_REL(crater_force_limit(st, ds[a], rs[b], es[c]), sqrt(lo * hi), 1e-9);
      }
  /* F_lim ~ E'^-2 r'^2 d^(-9/m) */
  double f0 = crater_force_limit(st, 0.08, 0.02, 3.8e10);
  CHECK_REL(crater_force_limit(st, 0.08, 0.02, 7.6e10), f0 / 4, 1e-12);
  CHECK_REL(crater_force_limit(st, 0.08, 0.04, 3.8e10), f0 * 4, 1e-12);
  CHECK_REL(crater_force_limit(st, 0.16, 0.02, 3.8e10), f0 * pow(2.0, -0.9), 1e-12);
  /* E' of two grains: E / (2 (1 - nu^2)) */
  CHECK_REL(st->e_particle_particle, 70e9 / (2 * (1 - 0.09)), 1e-12);
  printf("F_lim of a 0.08 m grain against another: %.4g N\n", crater_force_limit(st, 0.08, 0.02, st->e_particle_particle));
}

/* A split conserves mass, momentum and angular momentum; fragments of radius r 4^(-1/3) sit
 * on a regular tetrahedron inside the parent. */
static void test_split(void) {
  crater_model m = breakage_model(DISPERSAL_RELAXED);
  crater_state s;
  pressed_pair(&s, &m, 2e-4);
  crater_step(&s, &m);
  double *v = &s.particles.v[0], *w = &s.particles.w[0];
  v[0] = 0.3, v[1] = -1.2, v[2] = 0.7, w[0] = 5, w[1] = -3, w[2] = 8;
  double r = s.particles.radius[0], mass = s.particles.mass[0], I = 0.4 * mass * r * r;
  double x0[3] = {s.particles.x[0], s.particles.x[1], s.particles.x[2]};
  double P0[3], L0[3];
  for (int c = 0; c < 3; c++) P0[c] = mass * v[c];
  double xv[3];
  xv[0] = x0[1] * v[2] - x0[2] * v[1], xv[1] = x0[2] * v[0] - x0[0] * v[2], xv[2] = x0[0] * v[1] - x0[1] * v[0];
  for (int c = 0; c < 3; c++) L0[c] = I * w[c] + mass * xv[c];
  s.particles.strength[0] = 1e-12;
  int64_t *ids = NULL;
  CHECK(crater_breakage_check(&s, &m, &ids) == 1);
  CHECK(ids && ids[0] == 0);
  free(ids);
  double M = 0, P[3] = {0, 0, 0}, L[3] = {0, 0, 0}, rf = r / cbrt(4.0), a = r - rf;
  double centres[4][3];
  int nf = 0;
  for (int64_t i = 0; i < s.particles.count; i++) {
    if (s.particles.parent[i] != 0) continue;
    const double *x = &s.particles.x[3 * i], *vi = &s.particles.v[3 * i], *wi = &s.particles.w[3 * i];
    double mi = s.particles.mass[i];
    CHECK(s.particles.generation[i] == 1);
    CHECK_REL(s.particles.radius[i], rf, 1e-15);
    CHECK_NEAR(sqrt(pow(x[0] - x0[0], 2) + pow(x[1] - x0[1], 2) + pow(x[2] - x0[2], 2)), a, 1e-15);
    memcpy(centres[nf++], x, 3 * sizeof(double));
    M += mi;
    double xvi[3] = {x[1] * vi[2] - x[2] * vi[1], x[2] * vi[0] - x[0] * vi[2], x[0] * vi[1] - x[1] * vi[0]};
    for (int c = 0; c < 3; c++) {
      P[c] += mi * vi[c];
      L[c] += 0.4 * mi * rf * rf * wi[c] + mi * xvi[c];
    }
  }
  CHECK(nf == 4);
  CHECK(M == mass); /* exactly: m/4 four times */
  for (int c = 0; c < 3; c++) {
    CHECK_NEAR(P[c], P0[c], 1e-14);
    CHECK_NEAR(L[c], L0[c], 1e-14);
  }
  /* regular tetrahedron: all six edges a sqrt(8/3) */
  for (int i = 0; i < 4; i++)
    for (int j = i + 1; j < 4; j++) {
      double d = sqrt(pow(centres[i][0] - centres[j][0], 2) + pow(centres[i][1] - centres[j][1], 2) +
                      pow(centres[i][2] - centres[j][2], 2));
      CHECK_REL(d, a * sqrt(8.0 / 3.0), 1e-12);
    }
  crater_state_free(&s);
}

/* Dispersal after a single break at rest, gravity off. Relaxed: a sibling pair's reference
 * overlap only ever drops, and only while the pair pushes with at most F_cap = relax_force
 * F_lim (F_lim of a fragment against its sibling); the work a dropping reference does is at most
 * F_cap times the drop, and each of the six pairs drops by its birth overlap delta_b at most,
 * so the kinetic energy the fragments reach is at most 6 F_cap delta_b. Raw: the injected
 * energy is reported and the books close. */
static void test_dispersal(void) {
  double r = 0.04, rf = r / cbrt(4.0), a = r - rf, delta_b = 2 * rf - a * sqrt(8.0 / 3.0);
  crater_contact_law law = crater_contact_law_make(5e6, 0.5, 5e6, 0.5);
  double raw_energy = 6 * 0.5 * law.k_load * delta_b * delta_b;
  /* the paper's defaults: sigma_lim0 3 GPa at d0 2 mm, m 10; E' of two grains of E 70 GPa, nu 0.3 */
  double sigma = 3e9 * pow(2 * rf / 0.002, -0.3), e_pp = 1.0 / (2 * (1 - 0.09) / 70e9);
  double flim = pow(PI, 3) * pow(sigma, 3) * pow(3 * (0.5 * rf) / (4 * e_pp), 2);
  double bound = 6 * 0.02 * flim * delta_b; /* relax_force 0.02, the default */
  /* at the default time step (safety 0.4) and at a quarter of it */
  double ke[2][2], injected[2][2], residual[2][2];
  const double safeties[2] = {0.4, 0.1};
  for (int fine = 0; fine < 2; fine++)
    for (int mode = 0; mode < 2; mode++) {
      crater_model m = breakage_model(mode == 0 ? DISPERSAL_RELAXED : DISPERSAL_RAW);
      m.safety = safeties[fine];
      crater_state s;
      pressed_pair(&s, &m, 1e-5); /* a light touch: the neighbour takes almost nothing */
      crater_energy_reset(&s, &m);
      crater_step(&s, &m);
      s.particles.strength[0] = 1e-12;
      CHECK(crater_breakage_check(&s, &m, NULL) == 1);
      ke[fine][mode] = 0;
      double t_end = s.time + 20000 * s.dt; /* the same simulated time at either step */
      while (s.time < t_end) {
        crater_step(&s, &m);
        if (s.energy.kinetic > ke[fine][mode]) ke[fine][mode] = s.energy.kinetic;
      }
      injected[fine][mode] = s.energy.injected;
      residual[fine][mode] = crater_energy_residual(&s.energy);
      crater_state_free(&s);
    }
  for (int fine = 0; fine < 2; fine++)
    printf("dispersal at safety %.1f: relaxed KE max %.4g J (bound %.4g J), injected %.4g J, residual %.3g J (%.2g); "
           "raw KE max %.4g J, injected %.4g J (6 x 1/2 k_load delta_b^2 = %.4g J), residual %.3g J (%.2g)\n",
           safeties[fine], ke[fine][0], bound, injected[fine][0], residual[fine][0], residual[fine][0] / injected[fine][0],
           ke[fine][1], injected[fine][1], raw_energy, residual[fine][1], residual[fine][1] / injected[fine][1]);
  CHECK(ke[0][0] <= bound);
  CHECK(injected[0][0] <= bound);
  CHECK(ke[0][0] <= injected[0][0] + fabs(residual[0][0]));
  CHECK_REL(injected[0][1], raw_energy, 1e-3); /* what raw puts in is the overlap's loading work */
  CHECK(ke[0][1] > 10 * ke[0][0]);               /* relaxed is far gentler than raw */
  /* The books: what is left unaccounted is the integrator's error in the fragments' violent
   * first steps, not a missing term, for it falls with dt. Raw: as dt^2 (16x for a quarter of
   * dt; 12x asked), under 10 % of the injected energy at the default step (9.2 % when this
   * was written) and 1 % at a quarter of it. Relaxed: the work of the shrinking reference is
   * booked as this step's force times the drop, a one-sided rule, so it falls as dt (4x; 3x
   * asked): under 1 % at the default step (0.8 %), 0.3 % at a quarter (0.16 %). */
  CHECK(fabs(residual[1][1]) * 12 < fabs(residual[0][1]));
  CHECK(fabs(residual[1][0]) * 3 < fabs(residual[0][0]));
  CHECK(fabs(residual[0][0]) < 0.01 * injected[0][0]);
  CHECK(fabs(residual[0][1]) < 0.1 * injected[0][1]);
  CHECK(fabs(residual[1][0]) < 3e-3 * injected[1][0]);
  CHECK(fabs(residual[1][1]) < 0.01 * injected[1][1]);
}

/* Bulking: the siblings' lens volume at birth against the lens formula worked out here
 * (equal spheres of radius rf at distance d share pi (4 rf + d) (2 rf - d)^2 / 12; six pairs
 * over the four fragments, whose volume is the parent's), and after a break at rest the
 * fragments part until no lens is left, while what they take from the push stays under the
 * bound 6 F_cap delta_b with F_cap = bulk_force F_lim. */
static void test_bulking(void) {
  double r = 0.04, rf = r / cbrt(4.0), a = r - rf, d = a * sqrt(8.0 / 3.0), delta_b = 2 * rf - d;
  double lens = PI * (4 * rf + d) * (2 * rf - d) * (2 * rf - d) / 12.0;
  double birth_fraction = 6 * lens / (4.0 / 3.0 * PI * r * r * r);
  double sigma = 3e9 * pow(2 * rf / 0.002, -0.3), e_pp = 1.0 / (2 * (1 - 0.09) / 70e9);
  double flim = pow(PI, 3) * pow(sigma, 3) * pow(3 * (0.5 * rf) / (4 * e_pp), 2);
  double bound = 6 * 0.1 * flim * delta_b; /* bulk_force 0.1, the default */
  crater_model m = breakage_model(DISPERSAL_BULKING);
  CHECK(m.strength.relax_force == 0.1);
  crater_state s;
  pressed_pair(&s, &m, 1e-5);
  crater_energy_reset(&s, &m);
  crater_step(&s, &m);
  s.particles.strength[0] = 1e-12;
  CHECK(crater_breakage_check(&s, &m, NULL) == 1);
  CHECK_REL(crater_sibling_overlap(&s), birth_fraction, 1e-9);
  double ke = 0;
  for (int i = 0; i < 20000; i++) {
    crater_step(&s, &m);
    if (s.energy.kinetic > ke) ke = s.energy.kinetic;
  }
  printf("bulking: lens fraction at birth %.4f, after %.3g; KE max %.4g J, injected %.4g J (bound %.4g J)\n",
         birth_fraction, crater_sibling_overlap(&s), ke, s.energy.injected, bound);
  CHECK(crater_sibling_overlap(&s) < 1e-6);
  CHECK(ke <= bound);
  CHECK(s.energy.injected <= bound);
  crater_state_free(&s);
}

/* Cadence: a grain loaded slowly past F_lim breaks at the first check after the crossing. */
static void test_cadence(void) {
  crater_model m = breakage_model(DISPERSAL_RELAXED);
  m.walls = CRATER_WALL_PLATEN;
  m.damping = 0.7;
  crater_state s;
  crater_state_init(&s);
  double r = 0.04, x[3] = {0, 0, r};
  crater_particle_add(&s, &m, x, r);
  s.dt = crater_stable_dt(&s, &m);
  crater_neighbor_build(&s, &m);
  double flim = crater_force_limit(&m.strength, 2 * r, r, m.strength.e_particle_wall);
  double mass = s.particles.mass[0];
  double ramp = 2 * flim / mass / 0.2; /* gravity grows to twice the breaking value in 0.2 s */
  double interval = 0.003, t_break = -1, last_check_crit = 0;
  int checks = 0;
  for (int i = 0; i < 1000000 && t_break < 0; i++) {
    m.gravity_vector[2] = -ramp * s.time;
    crater_step(&s, &m);
    if (s.time >= (checks + 1) * interval) {
      checks++;
      double crit;
      crater_particle_measures(&s, &m, NULL, &crit);
      if (crater_breakage_check(&s, &m, NULL)) {
        t_break = s.time;
        CHECK(crit >= 1.0);
        CHECK(last_check_crit < 1.0); /* not before: the previous check was under F_lim */
      }
      last_check_crit = crit;
    }
  }
  /* quasi-static crossing: m g(t) = F_lim */
  double t_cross = flim / mass / ramp;
  printf("cadence: F_lim %.4g N reached at t = %.5f s, broke at the check at %.5f s\n", flim, t_cross, t_break);
  CHECK(t_break >= t_cross - 1e-3 && t_break <= t_cross + interval + 1e-3);
  crater_state_free(&s);
}

/* Comminution limit: grains below min_diameter 4^(1/3) never break; no fragment is smaller
 * than min_diameter. */
static void test_comminution_limit(void) {
  crater_model m = breakage_model(DISPERSAL_RELAXED);
  double dmin = m.strength.min_diameter, limit = dmin * cbrt(4.0);
  crater_state s;
  crater_state_init(&s);
  double below = 0.5 * limit * 0.999, above = 0.5 * limit * 1.001;
  double xa[3] = {0, 0, 0}, xb[3] = {below + above - 1e-5, 0, 0};
  crater_particle_add(&s, &m, xa, below);
  crater_particle_add(&s, &m, xb, above);
  s.dt = crater_stable_dt(&s, &m);
  crater_neighbor_build(&s, &m);
  crater_step(&s, &m);
  s.particles.strength[0] = s.particles.strength[1] = 1e-12;
  CHECK(crater_breakage_check(&s, &m, NULL) == 1);
  CHECK(s.particles.index_of_id[0] >= 0); /* the small one stays whole */
  CHECK(s.particles.index_of_id[1] < 0);  /* the other one broke */
  for (int64_t i = 0; i < s.particles.count; i++) CHECK(2 * s.particles.radius[i] >= dmin);
  for (int k = 0; k < 20; k++) {
    crater_step(&s, &m);
    for (int64_t i = 0; i < s.particles.count; i++) s.particles.strength[i] = 1e-12;
    CHECK(crater_breakage_check(&s, &m, NULL) == 0);
  }
  crater_state_free(&s);
}

/* Einav's relative breakage: the worked example of docs/model.md §10. Monodisperse d_M = 0.08, d_m = 0.005,
 * alpha = 2.5 gives B_p = 1.5; with 10 % of the mass broken once (d = 0.0504) and 2 % twice
 * (d = 0.0317), B_t = 0.06469 and B_r = 0.04313. */
static void test_relative_breakage(void) {
  crater_model m = breakage_model(DISPERSAL_RELAXED);
  crater_state s;
  crater_state_init(&s);
  crater_region region = {100, 10, 5};
  double r0 = 0.04, r1 = r0 / cbrt(4.0), r2 = r1 / cbrt(4.0);
  int k = 0;
  for (int i = 0; i < 88; i++, k++) crater_particle_add(&s, &m, (double[3]){0.2 * k, 0, 0}, r0);
  double bp0 = crater_br_potential(0.005, 0.08, 2.5, crater_psd_integral(&s, &region, 0.08));
  CHECK_NEAR(bp0, 1.5, 1e-12);
  CHECK_NEAR(crater_psd_integral(&s, &region, 0.08), 0.0, 1e-15); /* Br = 0 untouched */
  for (int i = 0; i < 40; i++, k++) crater_particle_add(&s, &m, (double[3]){0.2 * k, 0, 0}, r1);
  for (int i = 0; i < 32; i++, k++) crater_particle_add(&s, &m, (double[3]){0.2 * k, 0, 0}, r2);
  double bt = crater_psd_integral(&s, &region, 0.08);
  double br = bt / bp0;
  printf("Br example: B_p %.6g, B_t %.6g, B_r %.6g\n", bp0, bt, br);
  CHECK_NEAR(bt, 0.06469, 1e-4); /* the example rounds d to 0.0504 and 0.0317 */
  CHECK_NEAR(br, 0.04313, 1e-4);
  double d[8], f[8];
  int n = crater_psd(&s, &region, 8, d, f);
  CHECK(n == 3);
  CHECK_NEAR(f[0], 0.02, 1e-12);
  CHECK_NEAR(f[1], 0.12, 1e-12);
  CHECK_NEAR(f[2], 1.0, 1e-12);
  crater_state_free(&s);
}

int main(void) {
  omp_set_num_threads(1);
  test_force_limit();
  test_split();
  test_dispersal();
  test_bulking();
  test_cadence();
  test_comminution_limit();
  test_relative_breakage();
  return check_exit("test_breakage");
}
