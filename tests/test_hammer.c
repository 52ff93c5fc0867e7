/* The hammer clump (docs/model.md §1): mass and inertia of the solid cylinder, ballistic free fall,
 * a rigid clump, momentum conservation when it strikes a free bed, and where it is set down
 * between blows. */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "engine/engine.h"
#include "engine_fixture.h"
#include "scene/scene.h"

#define PI 3.14159265358979323846

static void test_mass_inertia_layout(void) {
  crater_hammer_model h;
  crater_hammer_model_make(&h, 88, 0.5, 0.2, 7800, 0.0);
  /* the paper's hammer: 7800 * pi * 0.25^2 * 0.2 = 306.3 kg */
  double M = 7800 * PI * 0.0625 * 0.2;
  CHECK_REL(h.mass, M, 1e-14);
  CHECK_REL(h.inertia[0], M * (3 * 0.0625 + 0.04) / 12, 1e-14);
  CHECK_REL(h.inertia[1], M * (3 * 0.0625 + 0.04) / 12, 1e-14);
  CHECK_REL(h.inertia[2], M * 0.0625 / 2, 1e-14);
  CHECK(h.pebbles == 88);
  /* the pebbles fill the cylinder: a fragment of the smallest size the breakage makes (a
   * 15 mm sphere) finds no room inside the hammer, only in the shallow dips between the
   * pebbles of a face. 20,000 pseudo-random centres, uniform over the cylinder shrunk by
   * that radius */
  double rf = 0.0075;
  unsigned long long seed = 12345;
  int room = 0;
  double deepest = 0;
  for (int trial = 0; trial < 20000; trial++) {
    double u[3];
    for (int c = 0; c < 3; c++) {
      seed = seed * 6364136223846793005ull + 1442695040888963407ull;
      u[c] = (double)(seed >> 11) / 9007199254740992.0;
    }
    double rho = (0.25 - rf) * sqrt(u[0]), phi = 2 * PI * u[1], z = (0.1 - rf) * (2 * u[2] - 1);
    double x = rho * cos(phi), y = rho * sin(phi), clear = INFINITY;
    for (int k = 0; k < 88; k++) {
      const double *o = &h.pebble_offset[3 * k];
      double d = sqrt((x - o[0]) * (x - o[0]) + (y - o[1]) * (y - o[1]) + (z - o[2]) * (z - o[2])) - h.pebble_radius;
      if (d < clear) clear = d;
    }
    /* the rim is rounded (radius = pebble radius): a fragment there sits outside the clump */
    double rim_r = rho - (0.25 - h.pebble_radius), rim_z = fabs(z) - (0.1 - h.pebble_radius);
    if (rim_r > 0 && rim_z > 0 && hypot(rim_r, rim_z) > h.pebble_radius - rf) continue;
    /* depth inside the cylinder's surface */
    double depth = fmin(0.25 - rho, 0.1 - fabs(z));
    if (clear >= rf && depth > deepest) deepest = depth;
    room += clear >= rf;
  }
  printf("hammer: %d of 20000 fragment spots free, the deepest %.4g m inside the surface\n", room, deepest);
  /* free room only in the shallow dips between the pebbles of a face, never inside */
  CHECK(deepest < 0.012);
  CHECK(h.pebble_radius < 0.07); /* and the faces stay nearly flat */
  /* every pebble inside the cylinder; the lowest touch the bottom face, the outermost the side */
  double lowest = 1, highest = -1, widest = 0, cx = 0, cy = 0, cz = 0;
  for (int k = 0; k < 88; k++) {
    const double *o = &h.pebble_offset[3 * k];
    double rho = hypot(o[0], o[1]);
    CHECK(rho + h.pebble_radius <= 0.25 + 1e-12);
    CHECK(fabs(o[2]) + h.pebble_radius <= 0.1 + 1e-12);
    if (o[2] - h.pebble_radius < lowest) lowest = o[2] - h.pebble_radius;
    if (o[2] + h.pebble_radius > highest) highest = o[2] + h.pebble_radius;
    if (rho + h.pebble_radius > widest) widest = rho + h.pebble_radius;
    cx += o[0] / 88, cy += o[1] / 88, cz += o[2] / 88;
  }
  CHECK_NEAR(lowest, -0.1, 1e-12);
  CHECK_NEAR(highest, 0.1, 1e-12);
  CHECK_NEAR(widest, 0.25, 1e-3);
  printf("hammer: %d pebbles of radius %.4g m in %d layers, centroid (%.3g, %.3g, %.3g)\n", h.pebbles,
         h.pebble_radius, h.layers, cx, cy, cz);
  crater_hammer_model_free(&h);
}

static crater_model hammer_model(double gravity) {
  crater_model m = fixture_model(5e6, 0.5, 5e6, 0.5, 0.0);
  crater_hammer_model_make(&m.hammer, 88, 0.5, 0.2, 7800, 0.0);
  m.hammer.guided = 0; /* a free 6-DOF body, whatever the scene default */
  m.gravity = gravity;
  m.gravity_vector[2] = -gravity;
  return m;
}

static void test_free_fall(void) {
  crater_model model = hammer_model(9.8);
  crater_state s;
  crater_state_init(&s);
  double x[3] = {0, 0, 0.04}; /* one grain far off to the side, so there is a grid */
  x[0] = 50;
  crater_particle_add(&s, &model, x, 0.04);
  s.dt = 1e-4;
  crater_neighbor_build(&s, &model);
  double z_bottom = crater_hammer_place(&s, &model, 0, 0, 0.0, 3.0);
  CHECK_NEAR(z_bottom, 0.0, 1e-8); /* nothing under it: it stands on the platen */
  /* lift it: start 20 m up */
  s.hammer.x[2] += 20;
  double z0 = s.hammer.x[2];
  for (int i = 1; i <= 10000; i++) {
    crater_step(&s, &model);
    double t = i * s.dt;
    double expected = z0 - 3.0 * t - 0.5 * 9.8 * t * t;
    if (i % 1000 == 0) CHECK_NEAR(s.hammer.x[2], expected, 1e-9 * (1 + fabs(expected)));
  }
  CHECK_NEAR(s.hammer.x[0], 0.0, 1e-15);
  crater_state_free(&s);
  crater_model_free(&model);
}

/* A hammer strikes a loose raft of grains off-centre with gravity and walls off: momentum
 * is conserved and the strike tips the hammer (its angular momentum: test_engine_conservation). */
static void test_strike_free_bed(void) {
  omp_set_num_threads(2);
  crater_model model = hammer_model(0.0);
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
  crater_hammer_place(&s, &model, 0.0, 0.0, 0.0, 5.0);
  double M = model.hammer.mass;
  double P0[3] = {M * s.hammer.v[0], M * s.hammer.v[1], M * s.hammer.v[2]};
  for (int64_t i = 0; i < s.particles.count; i++)
    for (int c = 0; c < 3; c++) P0[c] += s.particles.mass[i] * s.particles.v[3 * i + c];
  int contacts_seen = 0;
  for (int step = 0; step < 4000; step++) {
    crater_step(&s, &model);
    if (s.hammer.contacts.count > 0) contacts_seen++;
  }
  double P[3] = {M * s.hammer.v[0], M * s.hammer.v[1], M * s.hammer.v[2]};
  for (int64_t i = 0; i < s.particles.count; i++)
    for (int c = 0; c < 3; c++) P[c] += s.particles.mass[i] * s.particles.v[3 * i + c];
  CHECK(contacts_seen > 100);
  double spin = sqrt(s.hammer.w[0] * s.hammer.w[0] + s.hammer.w[1] * s.hammer.w[1]);
  CHECK(spin > 1e-3); /* the off-centre strike tips it */
  for (int c = 0; c < 3; c++) CHECK_NEAR(P[c], P0[c], 1e-10 * fabs(P0[2]));
  /* the hammer gave momentum to the grains */
  CHECK(fabs(s.hammer.v[2]) < 5.0 * 0.99);
  printf("strike: P0z %.10g, Pz %.10g, hammer vz %.4g, spin %.3g rad/s\n", P0[2], P[2], s.hammer.v[2], spin);
  crater_state_free(&s);
  crater_model_free(&model);
}

/* The least clearance between the hammer's pebbles and grain i (negative: they overlap). */
static double clearance(const crater_state *s, const crater_model *m, int64_t i) {
  const crater_particles *p = &s->particles;
  double best = INFINITY;
  for (int k = 0; k < m->hammer.pebbles; k++) {
    const double *o = &m->hammer.pebble_offset[3 * k];
    double dx = p->x[3 * i] - (s->hammer.x[0] + o[0]), dy = p->x[3 * i + 1] - (s->hammer.x[1] + o[1]);
    double dz = p->x[3 * i + 2] - (s->hammer.x[2] + o[2]);
    double c = sqrt(dx * dx + dy * dy + dz * dz) - m->hammer.pebble_radius - p->radius[i];
    if (c < best) best = c;
  }
  return best;
}

/* Between blows (docs/model.md §7): a raft of grains on the platen is the bed; grains in
 * flight where the hammer will stand are reported, and the hammer set down over them clears
 * every one, however they are ordered; a grain above where its top face will be is not in
 * its way. */
static void test_footprint_in_flight(void) {
  crater_model model = hammer_model(9.8);
  model.walls = CRATER_WALL_PLATEN;
  crater_state s;
  crater_state_init(&s);
  /* two grains in flight over the footprint, the higher one first (a single sweep in index
   * order would clear the lower and leave the higher inside the hammer), and one far above */
  double high[3] = {0.10, 0.0, 0.29}, low[3] = {-0.05, 0.05, 0.20}, far[3] = {0.0, -0.1, 0.9};
  crater_particle_add(&s, &model, high, 0.02);
  crater_particle_add(&s, &model, low, 0.02);
  crater_particle_add(&s, &model, far, 0.02);
  /* the raft: grains of 40 mm pressed 0.1 mm into the platen and into each other */
  for (int ix = -5; ix <= 5; ix++)
    for (int iy = -5; iy <= 5; iy++) {
      double x[3] = {0.0799 * ix, 0.0799 * iy, 0.0399};
      crater_particle_add(&s, &model, x, 0.04);
    }
  s.dt = 1e-6;
  crater_neighbor_build(&s, &model);
  crater_step(&s, &model); /* the contacts' histories start */
  crater_footprint fp;
  crater_hammer_footprint(&s, &model, 0.0, 0.0, &fp);
  CHECK(fp.in_flight == 2);
  /* the raft's tops are at 0.0799 m, and the hammer's bottom layer of pebbles stands on the
   * grain at the middle, under the middle pebble's lowest point */
  CHECK_NEAR(fp.floor, 0.0799, 1e-8); /* less what one step of 1 us moved it */
  const int64_t *at = s.particles.index_of_id; /* the neighbour build sorts the grains */
  double bottom = crater_hammer_place(&s, &model, 0.0, 0.0, 0.002, 0.0);
  for (int64_t i = 0; i < s.particles.count; i++) CHECK(clearance(&s, &model, i) > 0.0);
  /* no higher than the gap (2 mm, vertically) over the grain it clears last */
  CHECK(fmin(clearance(&s, &model, at[0]), clearance(&s, &model, at[1])) <= 0.002 + 1e-12);
  CHECK(bottom > 0.29 - 0.02 - model.hammer.pebble_radius); /* over the higher grain */
  CHECK(s.particles.x[3 * at[2] + 2] - 0.02 > s.hammer.x[2] + 0.1); /* the far grain is above it */
  crater_state_free(&s);
  crater_model_free(&model);
}

int main(void) {
  crater_engine_set_thread_grain(16);
  omp_set_num_threads(1);
  test_mass_inertia_layout();
  test_free_fall();
  test_strike_free_bed();
  test_footprint_in_flight();
  return check_exit("test_hammer");
}
