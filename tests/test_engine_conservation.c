/* The conservation laws a DEM code owes its users, each computed here from the state and
 * compared with what the physics says, never with a figure the engine reports about itself:
 *   - total angular momentum, sum of I w + x cross m v over the grains plus the free
 *     hammer's, in a frictional multi-grain collision and an off-centre hammer strike with
 *     gravity and walls off;
 *   - the energy of an elastic, frictionless, undamped bed (kinetic + potential + springs,
 *     summed here from positions and velocities) constant to O(dt^2), shown with two dt;
 *     and after breaks, that sum minus the injected energy the engine reports constant;
 *   - a bounce off the cylinder wall against its analytic answer;
 *   - state files: the two previous formats load and continue, an unknown version and a
 *     foreign file are refused with their messages;
 *   - a grain squeezed onto the platen breaks at the F_lim of the model's formula, computed here,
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
#include "sim/model.h"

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
 * every contact's forces and moments balance. Grains: I = 2/5 m r^2. The hammer:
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
  crater_hammer_place(&s, &model, 0.0, 0.0, 0.0, 5.0);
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

/* ---------------------------------------------------------------- energy */

/* An elastic, frictionless, undamped bed: grains dropped into the container, bouncing off
 * each other, the platen and the cylinder. Nothing dissipates, so kinetic + potential +
 * spring energy is a constant of the motion; leapfrog keeps it to O(dt^2). The test sums it
 * from positions and velocities: at step n, x(n) and v(n) = (v(n-1/2) + v(n+1/2))/2,
 * 1/2 m v^2 + 1/2 I w^2 - m g.x, and 1/2 k (delta - delta_ref)^2 over every overlapping pair
 * (delta_ref: a relaxing sibling pair's reference overlap, zero otherwise) and every wall
 * contact, k = k_m (R_h = 1). */
static crater_model elastic_model(void) {
  crater_scene sc;
  crater_scene_defaults(&sc);
  sc.tamping_blows = 0;
  sc.container_diameter = 0.6;
  sc.breakage_dispersal = DISPERSAL_RELAXED; /* set here: the scene default may change */
  crater_model m;
  crater_model_from_scene(&m, &sc);
  m.particle_law = crater_contact_law_make(5e6, 1.0, 0.0, 0.0);
  m.wall_law = crater_contact_law_make(2e7, 1.0, 0.0, 0.0);
  m.hammer_law = m.particle_law;
  m.damping = 0.0;
  return m;
}

/* x(n), v(n-1/2), w(n-1/2) at the start of the step, by particle id (a step may reorder the
 * dense arrays when it rebuilds the pair list) */
typedef struct energy_probe {
  double *x, *v, *w; /* (ids x 3) */
  int64_t capacity;
} energy_probe;

static void probe_before(energy_probe *e, const crater_state *s) {
  int64_t n = s->particles.next_id;
  if (n > e->capacity) {
    e->capacity = 2 * n;
    e->x = realloc(e->x, (size_t)e->capacity * 3 * sizeof(double));
    e->v = realloc(e->v, (size_t)e->capacity * 3 * sizeof(double));
    e->w = realloc(e->w, (size_t)e->capacity * 3 * sizeof(double));
  }
  for (int64_t i = 0; i < s->particles.count; i++) {
    int64_t id = s->particles.id[i];
    memcpy(&e->x[3 * id], &s->particles.x[3 * i], 3 * sizeof(double));
    memcpy(&e->v[3 * id], &s->particles.v[3 * i], 3 * sizeof(double));
    memcpy(&e->w[3 * id], &s->particles.w[3 * i], 3 * sizeof(double));
  }
}

static double spring_energy(double k, double overlap) { return overlap > 0 ? 0.5 * k * overlap * overlap : 0.0; }

/* The energy at the step just taken, from the probe (x(n), the half-step velocities before)
 * and the state (the half-step velocities after). */
static double bed_energy(const energy_probe *e, const crater_state *s, const crater_model *m) {
  const crater_particles *p = &s->particles;
  const double *g = m->gravity_vector;
  double total = 0;
  for (int64_t i = 0; i < p->count; i++) {
    int64_t id = p->id[i];
    const double *x = &e->x[3 * id];
    double r = p->radius[i], mass = p->mass[i], I = 0.4 * mass * r * r;
    for (int c = 0; c < 3; c++) {
      double v = 0.5 * (e->v[3 * id + c] + p->v[3 * i + c]), w = 0.5 * (e->w[3 * id + c] + p->w[3 * i + c]);
      total += 0.5 * mass * v * v + 0.5 * I * w * w - mass * g[c] * x[c];
    }
    total += spring_energy(m->wall_law.k_load, r - x[2]);
    total += spring_energy(m->wall_law.k_load, r - (m->container_radius - hypot(x[0], x[1])));
  }
  /* pairs: the list's (unlisted_contacts checks that none within reach is missing), with a
   * sibling pair's reference overlap */
  for (int64_t k = 0; k < s->pairs.count; k++) {
    int32_t a = s->pairs.a[k], b = s->pairs.b[k];
    const double *xa = &e->x[3 * p->id[a]], *xb = &e->x[3 * p->id[b]];
    double d = sqrt(pow(xb[0] - xa[0], 2) + pow(xb[1] - xa[1], 2) + pow(xb[2] - xa[2], 2));
    total += spring_energy(m->particle_law.k_load, p->radius[a] + p->radius[b] - d - s->pairs.offset[k]);
  }
  return total;
}

/* Pairs within reach that the list leaves out (it must leave out none, or bed_energy would
 * miss their springs). */
static int64_t unlisted_contacts(const energy_probe *e, const crater_state *s) {
  const crater_particles *p = &s->particles;
  int64_t n = p->count, missing = 0;
  unsigned char *listed = calloc((size_t)(n * n), 1);
  for (int64_t k = 0; k < s->pairs.count; k++) listed[s->pairs.a[k] * n + s->pairs.b[k]] = listed[s->pairs.b[k] * n + s->pairs.a[k]] = 1;
  for (int64_t i = 0; i < n; i++)
    for (int64_t j = i + 1; j < n; j++) {
      const double *xa = &e->x[3 * p->id[i]], *xb = &e->x[3 * p->id[j]];
      double d = sqrt(pow(xb[0] - xa[0], 2) + pow(xb[1] - xa[1], 2) + pow(xb[2] - xa[2], 2));
      missing += d < p->radius[i] + p->radius[j] && !listed[i * n + j];
    }
  free(listed);
  return missing;
}

typedef struct bed_run {
  double drift;      /* largest |E(n) - E(0)|, J */
  double scale;      /* largest kinetic energy reached, J */
  double injected;   /* reported by the engine, J */
  double closure;    /* largest |E(n) - injected(n) - E(0)| after the breaks, J */
  int64_t broken, contacts, missing;
} bed_run;

/* Grains dropped into the container for `duration`; with `breaks`, three grains in contact
 * are made weak at 0.2 s, as the bed lands, and break at once. */
static bed_run elastic_bed(double safety, int breaks, double duration) {
  crater_model m = elastic_model();
  crater_state s;
  crater_state_init(&s);
  crater_rng rng;
  crater_rng_init(&rng, 5, 0);
  for (int iz = 0; iz < 6; iz++)
    for (int ix = -2; ix <= 2; ix++)
      for (int iy = -2; iy <= 2; iy++) {
        if (ix * ix + iy * iy > 5) continue;
        double x[3] = {0.1 * ix + 0.01 * crater_rng_uniform(&rng), 0.1 * iy + 0.01 * crater_rng_uniform(&rng),
                       0.05 + 0.1 * iz};
        int64_t i = crater_particle_add(&s, &m, x, 0.035 + 0.01 * crater_rng_uniform(&rng));
        for (int c = 0; c < 3; c++) s.particles.v[3 * i + c] = crater_rng_uniform(&rng) - 0.5;
      }
  m.safety = safety;
  s.dt = crater_stable_dt(&s, &m);
  crater_neighbor_build(&s, &m);
  energy_probe e = {0};
  bed_run out = {0};
  double E0 = 0;
  int broke = 0;
  for (int64_t step = 0; s.time < duration; step++) {
    probe_before(&e, &s);
    crater_step(&s, &m);
    double E = bed_energy(&e, &s, &m);
    if (step == 0) E0 = E;
    double ke = 0;
    for (int64_t i = 0; i < s.particles.count; i++)
      for (int c = 0; c < 3; c++) ke += 0.5 * s.particles.mass[i] * pow(s.particles.v[3 * i + c], 2);
    if (ke > out.scale) out.scale = ke;
    if (!broke && fabs(E - E0) > out.drift) out.drift = fabs(E - E0);
    if (broke && fabs(E - s.energy.injected - E0) > out.closure) out.closure = fabs(E - s.energy.injected - E0);
    if (step % 200 == 0) out.missing += unlisted_contacts(&e, &s);
    for (int64_t k = 0; k < s.pairs.count; k++) out.contacts += s.pairs.dmax[k] > 0;
    if (breaks && !broke && s.time >= 0.2) {
      /* three grains that touch others, made weak: they break at this check */
      int weak = 0;
      for (int64_t k = 0; k < s.pairs.count && weak < 3; k++)
        if (s.pairs.dmax[k] > 0 && s.particles.strength[s.pairs.a[k]] == 1.0 && s.particles.strength[s.pairs.b[k]] == 1.0)
          s.particles.strength[s.pairs.a[k]] = 1e-9, weak++;
      out.broken = crater_breakage_check(&s, &m, NULL);
      broke = 1;
    }
  }
  out.injected = s.energy.injected;
  free(e.x), free(e.v), free(e.w);
  crater_state_free(&s);
  crater_model_free(&m);
  return out;
}

static void test_elastic_bed_energy(void) {
  bed_run coarse = elastic_bed(0.2, 0, 0.3), fine = elastic_bed(0.1, 0, 0.3);
  double ratio = coarse.drift / fine.drift;
  printf("elastic bed: energy drift %.4g J at safety 0.2, %.4g J at 0.1 (ratio %.2f), of a kinetic energy up to %.4g J; "
         "%lld contact-steps, %lld contacts the list missed\n",
         coarse.drift, fine.drift, ratio, coarse.scale, (long long)coarse.contacts, (long long)(coarse.missing + fine.missing));
  CHECK(coarse.contacts > 10000);
  CHECK(coarse.missing == 0 && fine.missing == 0);
  CHECK(coarse.drift < 1e-2 * coarse.scale); /* bounded */
  CHECK(ratio > 3.0 && ratio < 5.3);         /* second order: 4 per halving */
}

/* After breaks the energy the test sums moves by what the engine reports injected (the
 * fragments' kinetic energy, the contacts they release and load, the work of the siblings'
 * shrinking references): energy - injected stays E(0), to 1e-3 of the injected energy on top
 * of the integrator's own O(dt^2) drift, measured on the same bed without the breaks. The
 * fragments are light and the siblings' springs stiff, so the integrator's error after the
 * breaks is larger than before them; it falls as dt^2 (0.47 % of the injected energy at
 * safety 0.1, 0.1 % at 0.05 when this was written), so the books are right and the time step
 * is a fine one. */
static void test_energy_after_breaks(void) {
  bed_run whole = elastic_bed(0.05, 0, 0.3), b = elastic_bed(0.05, 1, 0.3);
  printf("elastic bed with %lld breaks: injected %.4g J (reported), energy - injected drifts by %.4g J (%.2g of the "
         "injected); the same bed unbroken drifts by %.4g J\n",
         (long long)b.broken, b.injected, b.closure, b.closure / fabs(b.injected), whole.drift);
  CHECK(b.broken >= 2); /* of the three made weak: a contact may have opened by the check */
  CHECK(fabs(b.injected) > 1.0);
  CHECK(b.closure <= 1e-3 * fabs(b.injected) + whole.drift);
}

/* ---------------------------------------------------------------- walls */

/* A grain thrown radially at the cylinder wall, no gravity, no platen. The hysteretic
 * spring's half cycles: loading with k_load to delta_max = v0 sqrt(m / k_load) in
 * (pi/2) sqrt(m / k_load), unloading with k_unload in (pi/2) sqrt(m / k_unload); it leaves
 * radially at sqrt(R_h) v0 with no sideways speed and no spin. The thrown direction is off
 * the axes, so the wall's normal is computed, not read off x or y. */
static void test_cylinder_bounce(void) {
  const double rhs[] = {1.0, 0.5};
  for (int a = 0; a < 2; a++) {
    double k = 1e8, rh = rhs[a], r = 0.04, R = 0.5, v0 = 2.0, angle = 0.7;
    crater_model model = fixture_model(k, rh, k, 0.5, 0.0);
    model.walls = CRATER_WALL_CYLINDER;
    model.container_radius = R;
    crater_state s;
    crater_state_init(&s);
    double out[2] = {cos(angle), sin(angle)}, start = R - r - 1e-4;
    double x[3] = {start * out[0], start * out[1], 0.3};
    crater_particle_add(&s, &model, x, r);
    s.particles.v[0] = v0 * out[0], s.particles.v[1] = v0 * out[1];
    double m = s.particles.mass[0];
    crater_contact_law law = crater_contact_law_make(k, rh, k, 0.5);
    s.dt = 0.005 * sqrt(m / law.k_unload);
    double t_in = -1, t_out = -1, deepest = 0;
    for (int i = 0; i < 1000000 && t_out < 0; i++) {
      crater_step(&s, &model);
      double overlap = r - (R - hypot(s.particles.x[0], s.particles.x[1]));
      if (overlap > deepest) deepest = overlap;
      if (t_in < 0 && s.particles.cylinder_dmax[0] > 0) t_in = s.time - s.dt;
      if (t_in >= 0 && s.particles.cylinder_dmax[0] == 0) t_out = s.time - s.dt;
    }
    double radial = s.particles.v[0] * out[0] + s.particles.v[1] * out[1];
    double sideways = -s.particles.v[0] * out[1] + s.particles.v[1] * out[0];
    /* the force ends at delta0 = delta_max (1 - R_h); the grain then flies free at sqrt(R_h) v0
     * until it leaves the wall, when the contact's history ends */
    double delta_max = v0 * sqrt(m / law.k_load), delta0 = delta_max * (1 - rh);
    double duration = 0.5 * PI * (sqrt(m / law.k_load) + sqrt(m / law.k_unload)) + delta0 / (sqrt(rh) * v0);
    printf("cylinder bounce, R_h %.1f: out at %.6g m/s (sqrt(R_h) v0 = %.6g), contact %.6g s (%.6g), depth %.6g m (%.6g)\n",
           rh, -radial, sqrt(rh) * v0, t_out - t_in, duration, deepest, v0 * sqrt(m / law.k_load));
    CHECK_REL(-radial, sqrt(rh) * v0, 1e-3);
    CHECK_NEAR(sideways, 0.0, 1e-12);
    CHECK_NEAR(norm3(s.particles.w), 0.0, 1e-9);
    CHECK_NEAR(s.particles.v[2], 0.0, 1e-15);
    CHECK_NEAR(t_out - t_in, duration, 2 * s.dt);
    CHECK_REL(deepest, v0 * sqrt(m / law.k_load), 1e-3);
    crater_state_free(&s);
  }
}

/* ---------------------------------------------------------------- state files */

typedef struct blob {
  unsigned char *data;
  size_t size;
} blob;

static blob read_blob(const char *path) {
  blob b = {0, 0};
  FILE *fp = fopen(path, "rb");
  if (!fp) return b;
  fseek(fp, 0, SEEK_END);
  b.size = (size_t)ftell(fp);
  fseek(fp, 0, SEEK_SET);
  b.data = malloc(b.size);
  if (fread(b.data, 1, b.size, fp) != b.size) b.size = 0;
  fclose(fp);
  return b;
}

/* FNV-1a 64 of the bytes before the last 8, written into those 8: the file's checksum. */
static void write_blob(const char *path, blob b) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (size_t i = 0; i + 8 < b.size; i++) h = (h ^ b.data[i]) * 0x100000001b3ull;
  memcpy(b.data + b.size - 8, &h, 8);
  FILE *fp = fopen(path, "wb");
  fwrite(b.data, 1, b.size, fp);
  fclose(fp);
}

static int same_particles(const crater_state *a, const crater_state *b) {
  int64_t n = a->particles.count;
  return n == b->particles.count &&
         memcmp(a->particles.x, b->particles.x, (size_t)n * 3 * sizeof(double)) == 0 &&
         memcmp(a->particles.v, b->particles.v, (size_t)n * 3 * sizeof(double)) == 0 &&
         memcmp(a->particles.w, b->particles.w, (size_t)n * 3 * sizeof(double)) == 0;
}

/* A state file as its blocks: "CRATERST", a u32 version, blocks of (u64 length, bytes), an
 * FNV-1a 64 checksum. */
typedef struct blocks {
  uint32_t version;
  size_t count;
  const unsigned char *at[256];
  size_t len[256];
} blocks;

static int split_blocks(blob b, blocks *out) {
  if (b.size < 20 || memcmp(b.data, "CRATERST", 8) != 0) return -1;
  memcpy(&out->version, b.data + 8, 4);
  size_t pos = 12;
  out->count = 0;
  while (pos + 8 < b.size && out->count < 256) {
    uint64_t len;
    memcpy(&len, b.data + pos, 8);
    out->at[out->count] = b.data + pos + 8, out->len[out->count] = (size_t)len;
    out->count++;
    pos += 8 + (size_t)len;
  }
  return pos + 8 == b.size ? 0 : -1; /* the blocks tile the file up to the checksum */
}

/* Joins blocks (skipping those with keep[k] == 0) into a file of the given version. */
static blob join_blocks(const blocks *bl, const unsigned char *keep, uint32_t version) {
  size_t size = 12 + 8;
  for (size_t k = 0; k < bl->count; k++)
    if (keep[k]) size += 8 + bl->len[k];
  blob out = {malloc(size), size};
  memcpy(out.data, "CRATERST", 8);
  memcpy(out.data + 8, &version, 4);
  size_t pos = 12;
  for (size_t k = 0; k < bl->count; k++) {
    if (!keep[k]) continue;
    uint64_t len = bl->len[k];
    memcpy(out.data + pos, &len, 8);
    memcpy(out.data + pos + 8, bl->at[k], bl->len[k]);
    pos += 8 + bl->len[k];
  }
  return out;
}

/* The previous formats, written here from the format's history: version 4 (current) has, per
 * particle field, a name block and an array block, the rolling moments among them (names
 * ending in _roll), then index_of_id and the pairs' a, b, shear, roll, dmax and reference
 * overlap, then four hammer blocks. Version 3 lacks every rolling block; version 2 (every
 * cached bed before relaxed dispersal) also the reference overlaps. Both must still load, with
 * the missing parts zero, and go on exactly as the current file of the same state does. An
 * unknown version and a foreign file are refused with their messages. */
static void test_state_versions(void) {
  crater_scene scene;
  crater_scene_defaults(&scene);
  scene.container_diameter = 0.6;
  scene.particles_count = 300;
  crater_model model;
  crater_model_from_scene(&model, &scene);
  crater_state straight;
  crater_state_init(&straight);
  crater_error err = {0};
  crater_lattice lattice;
  crater_lattice_from_scene(&lattice, &scene);
  CHECK(crater_bed_generate(&straight, &model, &lattice, &err) == 0);
  for (int i = 0; i < 500; i++) crater_step(&straight, &model);
  const char *now = "test_conservation_now.state", *old = "test_conservation_old.state";
  CHECK(crater_state_save(&straight, now, "tag", NULL, 0, &err) == 0);
  int64_t saved_pairs = straight.pairs.count;
  for (int i = 0; i < 500; i++) crater_step(&straight, &model);

  blob b = read_blob(now);
  blocks bl = {0, 0, {0}, {0}};
  CHECK(split_blocks(b, &bl) == 0);
  CHECK(bl.version == 4);
  size_t n = bl.count;
  CHECK(n > 12 && bl.len[n - 5] == 8 * (size_t)saved_pairs && bl.len[n - 7] == 24 * (size_t)saved_pairs);
  unsigned char keep3[256], keep2[256];
  int dropped_fields = 0;
  for (size_t k = 0; k < n; k++) keep3[k] = 1;
  for (size_t k = 3; k + 1 < n - 11; k += 2) /* the (name, array) pairs of the particle fields */
    if (bl.len[k] > 5 && memcmp(bl.at[k] + bl.len[k] - 5, "_roll", 5) == 0) keep3[k] = keep3[k + 1] = 0, dropped_fields++;
  keep3[n - 7] = 0; /* the pairs' rolling moments */
  memcpy(keep2, keep3, sizeof keep2);
  keep2[n - 5] = 0; /* the reference overlaps */
  CHECK(dropped_fields >= 2);
  for (uint32_t version = 3; version >= 2; version--) {
    blob older = join_blocks(&bl, version == 3 ? keep3 : keep2, version);
    write_blob(old, older);
    crater_state resumed;
    crater_state_init(&resumed);
    err.msg[0] = 0;
    int rc = crater_state_load(&resumed, &model, old, NULL, NULL, NULL, &err);
    if (rc) fprintf(stderr, "version %u: %s\n", version, err.msg);
    CHECK(rc == 0);
    for (int i = 0; i < 500 && rc == 0; i++) crater_step(&resumed, &model);
    CHECK(rc == 0 && same_particles(&straight, &resumed));
    printf("state files: version %u (%zu bytes, from the current %zu) loads and goes on as the current one does\n",
           version, older.size, b.size);
    crater_state_free(&resumed);
    free(older.data);
  }

  /* a version this crater does not know, checksum right: refused, saying why */
  uint32_t unknown = 99;
  memcpy(b.data + 8, &unknown, 4);
  write_blob(old, b);
  crater_state bad;
  crater_state_init(&bad);
  err.msg[0] = 0;
  CHECK(crater_state_load(&bad, &model, old, NULL, NULL, NULL, &err) != 0);
  CHECK_STR_CONTAINS(err.msg, "written by another version of crater");
  CHECK_STR_CONTAINS(err.msg, old);
  /* not a state file at all */
  memcpy(b.data, "CRATERSX", 8);
  write_blob(old, b);
  err.msg[0] = 0;
  CHECK(crater_state_load(&bad, &model, old, NULL, NULL, NULL, &err) != 0);
  CHECK_STR_CONTAINS(err.msg, "not a crater state file");
  crater_state_free(&bad);
  free(b.data);
  remove(old), remove(now);
  crater_state_free(&straight);
  crater_model_free(&model);
}

/* ---------------------------------------------------------------- strength */

/* A grain pressed onto the platen by a heavy, unbreakable sphere above it, under a gravity
 * that grows slowly (quasi-static, damped). F_lim = pi^3 sigma_lim^3
 * (3 r' / (4 E'))^2, sigma_lim = sigma_lim0 (d / d0)^(-3/m); at the platen r' = r and
 * E' = ((1 - nu^2)/E + (1 - nu_w^2)/E_w)^-1. The platen carries both weights and its
 * F_lim is the lowest of the grain's (the sphere above, of radius R, makes r' = rR/(r+R) and
 * E' that of two grains, so F_lim there is 1.8 times higher), so the grain's criticality is
 * F_platen / F_lim with F_platen = k_load delta from its overlap with the platen, and it
 * breaks at the first check at which that reaches 1. */
static void test_squeezed_grain(void) {
  crater_scene sc;
  crater_scene_defaults(&sc);
  sc.tamping_blows = 0;
  crater_model m;
  crater_model_from_scene(&m, &sc);
  m.walls = CRATER_WALL_PLATEN;
  m.damping = 0.7;
  crater_state s;
  crater_state_init(&s);
  double r = 0.04, R = 0.2;
  double xg[3] = {0, 0, r}, xs[3] = {0, 0, 2 * r + R};
  int64_t grain = crater_particle_add(&s, &m, xg, r);
  int64_t sphere = crater_particle_add(&s, &m, xs, R);
  int64_t grain_id = s.particles.id[grain], sphere_id = s.particles.id[sphere];
  s.particles.strength[sphere] = 1e6; /* the upper platen does not break */
  s.dt = crater_stable_dt(&s, &m);
  crater_neighbor_build(&s, &m);
  /* F_lim from the formula with the scene's defaults, written out */
  double d = 2 * r, sigma = 3e9 * pow(d / 0.002, -3.0 / 10.0);
  double e_wall = 1.0 / ((1 - 0.3 * 0.3) / 70e9 + (1 - 0.3 * 0.3) / 200e9);
  double e_pair = 1.0 / (2 * (1 - 0.3 * 0.3) / 70e9), r_pair = r * R / (r + R);
  double flim = pow(PI, 3) * pow(sigma, 3) * pow(3 * r / (4 * e_wall), 2);
  double flim_pair = pow(PI, 3) * pow(sigma, 3) * pow(3 * r_pair / (4 * e_pair), 2);
  double k_load = m.wall_law.k_load;
  double weight = s.particles.mass[grain] + s.particles.mass[sphere];
  double ramp = 2 * flim / weight / 0.2; /* gravity reaches twice the breaking value in 0.2 s */
  double interval = 0.003, worst = 0, f_at_break = -1, f_before = -1;
  int checks = 0, broken = 0;
  for (int i = 0; i < 2000000 && !broken; i++) {
    m.gravity_vector[2] = -ramp * s.time;
    crater_step(&s, &m);
    if (s.time < (checks + 1) * interval) continue;
    checks++;
    int64_t gi = s.particles.index_of_id[grain_id];
    double f = k_load * (r - s.particles.x[3 * gi + 2]); /* on the loading line: the load only grows */
    double crit[2];
    crater_particle_measures(&s, &m, NULL, crit);
    double c = crit[gi];
    if (fabs(c - f / flim) > worst) worst = fabs(c - f / flim);
    int64_t *ids = NULL;
    int64_t n = crater_breakage_check(&s, &m, &ids);
    if (n) {
      broken = 1;
      f_at_break = f;
      CHECK(n == 1 && ids[0] == grain_id);
    } else {
      f_before = f;
    }
    free(ids);
  }
  printf("squeezed grain: F_lim %.6g N (at the sphere above %.6g N), broke at F %.6g N after %.6g N at the check "
         "before; criticality - F/F_lim at most %.2g\n",
         flim, flim_pair, f_at_break, f_before, worst);
  CHECK(broken);
  CHECK(f_at_break >= flim);
  CHECK(f_before < flim);
  CHECK(f_at_break < flim * 1.05); /* a slow ramp: the check after the crossing */
  CHECK(worst < 1e-9);
  CHECK(s.particles.index_of_id[sphere_id] >= 0); /* the sphere above stays whole */
  CHECK(flim_pair > 1.5 * flim);
  crater_state_free(&s);
  crater_model_free(&m);
}

int main(void) {
  crater_engine_set_thread_grain(16);
  omp_set_num_threads(1);
  test_angular_momentum_grains();
  test_angular_momentum_hammer();
  test_elastic_bed_energy();
  test_energy_after_breaks();
  test_cylinder_bounce();
  test_state_versions();
  test_squeezed_grain();
  return check_exit("test_engine_conservation");
}
