/* Multi-rate stepping (time.levels, src/engine/multirate.h) against closed forms: a light fast
 * fragment on a heavy slow grain, each at its own level. Every expected value is computed here
 * from the contact law's formulas (docs/model.md §2, §4), never from the code under test.
 *
 * The light grains are marked as fragments (generation 1, each of its own parent): multi-rate
 * holds the generation-0 grains to their single-rate step and lets the fragments sub-step. */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "engine/engine.h"
#include "engine_fixture.h"

#define PI 3.14159265358979323846

/* Grain i becomes a fragment of a parent of its own (not a sibling of any other grain). */
static void make_fragment(crater_state *s, int64_t i) {
  s->particles.generation[i] = 1;
  s->particles.parent[i] = 1000000 + s->particles.id[i];
}

static int level_of_id(const crater_state *s, int64_t id) { return s->particles.level[s->particles.index_of_id[id]]; }

/* The level a grain of stable step `own` gets under a step dt: the coarsest L with dt / 2^L at or
 * below it (docs/model.md §4). */
static int expected_level(double dt, double own) {
  int L = 0;
  while (dt / pow(2, L) > own) L++;
  return L;
}

typedef struct collision {
  double v_light, v_heavy;       /* after separation, along x, m/s */
  double momentum_before, momentum_drift; /* drift: the largest |p - p0| at a step boundary */
  double kinetic_before, kinetic_after;
  double peak_overlap;           /* the largest dmax the pair held, m */
  int contact_steps;             /* steps that ended with the pair in contact */
  double dt;                     /* the step */
  int light_level, heavy_level;
  double residual, hysteresis;   /* the energy ledger at the end, J */
} collision;

/* A light fragment (radius r1) at speed u1 along +x meets a heavy grain (r2) moving at u2, no
 * gravity, no walls, no damping, no friction. */
static collision collide(int levels, double safety, double rh, double r1, double r2, double u1, double u2) {
  crater_model model = fixture_model(5e6, rh, 0.0, 0.0, 0.0);
  model.safety = safety;
  model.levels = levels;
  crater_state s;
  crater_state_init(&s);
  double gap = 2e-4;
  double x1[3] = {-r1 - gap / 2, 0, 0}, x2[3] = {r2 + gap / 2, 0, 0};
  crater_particle_add(&s, &model, x1, r1);
  crater_particle_add(&s, &model, x2, r2);
  make_fragment(&s, 0);
  double m1 = s.particles.mass[0], m2 = s.particles.mass[1];
  s.particles.v[0] = u1, s.particles.v[3] = u2;
  s.dt = crater_stable_dt(&s, &model);
  crater_energy_reset(&s, &model);
  collision out = {0};
  out.momentum_before = m1 * u1 + m2 * u2;
  out.kinetic_before = 0.5 * m1 * u1 * u1 + 0.5 * m2 * u2 * u2;
  int touched = 0;
  for (int step = 0; step < 200000; step++) {
    crater_step(&s, &model);
    int64_t a = s.particles.index_of_id[0], b = s.particles.index_of_id[1];
    double p = m1 * s.particles.v[3 * a] + m2 * s.particles.v[3 * b];
    if (fabs(p - out.momentum_before) > out.momentum_drift) out.momentum_drift = fabs(p - out.momentum_before);
    if (step == 0) {
      out.dt = s.dt;
      out.light_level = level_of_id(&s, 0), out.heavy_level = level_of_id(&s, 1);
    }
    int in = s.pairs.count > 0 && s.pairs.dmax[0] > 0.0;
    if (in) {
      touched = 1;
      out.contact_steps++;
      if (s.pairs.dmax[0] > out.peak_overlap) out.peak_overlap = s.pairs.dmax[0];
    }
    if (touched && !in && s.particles.x[3 * b] - s.particles.x[3 * a] > r1 + r2 + 1e-4) break;
  }
  int64_t a = s.particles.index_of_id[0], b = s.particles.index_of_id[1];
  out.v_light = s.particles.v[3 * a], out.v_heavy = s.particles.v[3 * b];
  out.kinetic_after = 0.5 * m1 * out.v_light * out.v_light + 0.5 * m2 * out.v_heavy * out.v_heavy;
  out.residual = crater_energy_residual(&s.energy);
  out.hysteresis = s.energy.hysteresis;
  crater_state_free(&s);
  return out;
}

static void test_light_on_heavy(void) {
  const double kn = 5e6, r1 = 0.02, r2 = 0.07, u1 = 3.0, u2 = -0.2;
  const double rhs[] = {1.0, 0.5};
  double m1 = sphere_mass(r1, 2600), m2 = sphere_mass(r2, 2600), mstar = m1 * m2 / (m1 + m2);
  for (int c = 0; c < 2; c++) {
    double rh = rhs[c];
    double k_load = 2 * rh * kn / (1 + rh), k_unload = 2 * kn / (1 + rh);
    double safety = 0.02;
    collision mr = collide(4, safety, rh, r1, r2, u1, u2);
    /* the step: the heavy (generation-0) grain's own, safety sqrt(m2 / k_unload); the light
     * fragment's level: the coarsest whose step is within its own (6.5 times shorter: level 3) */
    double dt_heavy = safety * sqrt(m2 / k_unload), dt_light = safety * sqrt(m1 / k_unload);
    CHECK_REL(mr.dt, dt_heavy, 1e-12);
    CHECK(mr.heavy_level == 0);
    CHECK(mr.light_level == expected_level(dt_heavy, dt_light));
    CHECK(mr.light_level == 3);
    /* restitution sqrt(R_h) and the closed-form exit velocities */
    double e = sqrt(rh), vin = u1 - u2;
    double v1 = (m1 * u1 + m2 * u2 - m2 * e * vin) / (m1 + m2), v2 = (m1 * u1 + m2 * u2 + m1 * e * vin) / (m1 + m2);
    printf("R_h %.1f: dt %.4g s, light level %d; v_light %.6f (closed form %.6f), v_heavy %.6f (%.6f)\n", rh,
           mr.dt, mr.light_level, mr.v_light, v1, mr.v_heavy, v2);
    CHECK_REL((mr.v_heavy - mr.v_light) / vin, e, 2e-3);
    CHECK_NEAR(mr.v_light, v1, 2e-3 * vin);
    CHECK_NEAR(mr.v_heavy, v2, 2e-3 * vin);
    /* peak overlap: loading line, v_in sqrt(m* / k_load) */
    CHECK_REL(mr.peak_overlap, vin * sqrt(mstar / k_load), 2e-3);
    /* duration of the pair's history: a quarter period of loading, one of unloading to the
     * permanent overlap delta_max (1 - R_h), then free flight at e v_in out of it; known to a
     * step at each end */
    double duration = 0.5 * PI * (sqrt(mstar / k_load) + sqrt(mstar / k_unload)) +
                      vin * sqrt(mstar / k_load) * (1 - rh) / (e * vin);
    printf("  contact %d steps of %.4g s = %.5g s, closed form %.5g s\n", mr.contact_steps, mr.dt,
           mr.contact_steps * mr.dt, duration);
    CHECK_NEAR(mr.contact_steps * mr.dt, duration, 1.5 * mr.dt);
    /* momentum at every step boundary: to rounding */
    CHECK(mr.momentum_drift <= 1e-13 * fabs(mr.momentum_before) + 1e-15);
    /* energy: the kinetic energy lost is what the hysteresis took (closed form: 1 - e^2 of the
     * relative motion's), and the ledger closes */
    double lost = 0.5 * mstar * vin * vin * (1 - rh);
    printf("  kinetic %.6g -> %.6g J (closed form %.6g), hysteresis %.6g J, residual %.3g J\n", mr.kinetic_before,
           mr.kinetic_after, mr.kinetic_before - lost, mr.hysteresis, mr.residual);
    CHECK_NEAR(mr.kinetic_after, mr.kinetic_before - lost, 4e-3 * mr.kinetic_before);
    CHECK_NEAR(mr.residual, 0.0, 1e-3 * mr.kinetic_before);
    /* and at the default safety: restitution within the single-rate test's 3 % */
    collision coarse = collide(4, 0.4, rh, r1, r2, u1, u2);
    CHECK_REL((coarse.v_heavy - coarse.v_light) / vin, e, 0.03);
    CHECK(coarse.momentum_drift <= 1e-13 * fabs(coarse.momentum_before) + 1e-15);
    /* levels 1: the fragment may step only half the heavy grain's step, so the step shrinks to
     * twice the fragment's own */
    collision capped = collide(1, safety, rh, r1, r2, u1, u2);
    CHECK_REL(capped.dt, 2 * dt_light, 1e-12);
    CHECK(capped.light_level == 1 && capped.heavy_level == 0);
  }
}

/* A heavy grain resting on a light fragment on the platen, under gravity, undamped and elastic:
 * the heavy one at level 0, the light one (and both its contacts) finer. The bodies bounce on
 * the springs; the energy the test sums from positions and velocities (kinetic + potential +
 * the springs' 1/2 k delta^2) must stay bounded: a reaction held back for the heavy grain's own
 * step would pump it up. */
static double stack_energy(const crater_state *s, const crater_model *model, double kn) {
  const crater_particles *p = &s->particles;
  double e = 0.0;
  for (int i = 0; i < 2; i++) {
    const double *v = &p->v[3 * i], *x = &p->x[3 * i];
    e += 0.5 * p->mass[i] * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) + p->mass[i] * model->gravity * x[2];
    double platen = p->radius[i] - x[2];
    if (platen > 0) e += 0.5 * kn * platen * platen;
  }
  double d = p->x[5] - p->x[2], pair = p->radius[0] + p->radius[1] - fabs(d);
  if (pair > 0) e += 0.5 * kn * pair * pair;
  return e;
}

static void test_heavy_on_light(void) {
  const double kn = 5e6, r1 = 0.02, r2 = 0.07;
  crater_model model = fixture_model(kn, 1.0, 0.0, 0.0, 0.0);
  model.levels = 4;
  model.walls = CRATER_WALL_PLATEN;
  model.gravity = 9.8, model.gravity_vector[2] = -9.8;
  crater_state s;
  crater_state_init(&s);
  double m1 = sphere_mass(r1, 2600), m2 = sphere_mass(r2, 2600);
  /* started from springs free, so the stack oscillates about its rest */
  double x1[3] = {0, 0, r1}, x2[3] = {0, 0, 2 * r1 + r2};
  crater_particle_add(&s, &model, x1, r1);
  crater_particle_add(&s, &model, x2, r2);
  make_fragment(&s, 0);
  s.dt = crater_stable_dt(&s, &model);
  double e0 = 0.0, swing = (m1 + m2) * model.gravity * (m1 + 2 * m2) * model.gravity / kn;
  double worst = 0.0, first = 0.0, last = 0.0;
  int steps = 40000;
  for (int step = 0; step < steps; step++) {
    crater_step(&s, &model);
    double e = stack_energy(&s, &model, kn);
    if (step == 0) e0 = e;
    if (fabs(e - e0) > worst) worst = fabs(e - e0);
    if (step < steps / 4 && fabs(e - e0) > first) first = fabs(e - e0);
    if (step >= 3 * steps / 4 && fabs(e - e0) > last) last = fabs(e - e0);
  }
  double k_unload = 2 * kn / 2.0; /* R_h = 1 */
  double dt_heavy = model.safety * sqrt(m2 / k_unload), dt_light = model.safety * sqrt(m1 / k_unload);
  printf("heavy on light: dt %.4g s, levels %d and %d, %d steps (%.3g s): energy drift %.3g J of a %.3g J swing\n",
         s.dt, level_of_id(&s, 0), level_of_id(&s, 1), steps, s.time, worst, swing);
  CHECK_REL(s.dt, dt_heavy, 1e-12);
  CHECK(level_of_id(&s, 0) == expected_level(dt_heavy, dt_light));
  CHECK(level_of_id(&s, 1) == 0);
  /* bounded, not growing: holding the heavy grain's reaction back to its own step instead made
   * it grow to 600 J in 125 s */
  printf("  worst %.3g J in the first quarter, %.3g J in the last\n", first, last);
  CHECK(worst < 0.4 * swing);
  CHECK(last < 1.5 * first + 0.01 * swing);
  crater_state_free(&s);
}

static int same_bits(const void *a, const void *b, size_t n) { return memcmp(a, b, n) == 0; }

/* Kill + resume: a state file written between two multi-rate steps holds what the next step
 * needs (the kicks of the last interval of the step before, for the damping and the tangential
 * increments), so a run continued from it gives the bits of a run that never stopped. Light
 * fragments under a heavy grain, with friction and damping, so those fields are not zero. */
static void test_resume(void) {
  const double kn = 5e6, r1 = 0.02, r2 = 0.07;
  crater_model model = fixture_model(kn, 0.5, 0.8 * kn, 0.5, 0.7);
  model.levels = 4;
  model.walls = CRATER_WALL_PLATEN;
  model.gravity = 9.8, model.gravity_vector[2] = -9.8;
  crater_state a;
  crater_state_init(&a);
  const double light[3][3] = {{0, 0, r1}, {2.05 * r1, 0, r1}, {r1, 1.8 * r1, r1}};
  for (int k = 0; k < 3; k++) crater_particle_add(&a, &model, light[k], r1), make_fragment(&a, k);
  /* resting in the three's hollow, 1 mm up */
  double heavy[3] = {3.05 * r1 / 3, 0.6 * r1, 0.0}, reach2 = 0.0;
  for (int k = 0; k < 3; k++) {
    double dx = heavy[0] - light[k][0], dy = heavy[1] - light[k][1];
    if (dx * dx + dy * dy > reach2) reach2 = dx * dx + dy * dy;
  }
  heavy[2] = r1 + sqrt((r1 + r2) * (r1 + r2) - reach2) + 0.001;
  crater_particle_add(&a, &model, heavy, r2);
  a.particles.v[3 * 3] = 0.02, a.particles.w[3 * 3 + 2] = 1.0;
  a.dt = crater_stable_dt(&a, &model);
  crater_energy_reset(&a, &model);
  for (int step = 0; step < 1500; step++) crater_step(&a, &model);
  const char *path = "test_multirate_resume.state";
  crater_error err = {0};
  CHECK(crater_state_save(&a, path, "tag", NULL, 0, &err) == 0);
  int kicked = 0;
  for (int64_t i = 0; i < a.particles.count * CRATER_MAX_LEVELS * 6; i++) kicked += a.particles.kick_moment[i] != 0.0;
  crater_state b;
  crater_state_init(&b);
  int rc = crater_state_load(&b, &model, path, NULL, NULL, NULL, &err);
  if (rc) fprintf(stderr, "%s\n", err.msg);
  CHECK(rc == 0);
  for (int step = 0; step < 1500; step++) {
    crater_step(&a, &model);
    if (rc == 0) crater_step(&b, &model);
  }
  size_t n = (size_t)a.particles.count * 3 * sizeof(double);
  int same = rc == 0 && same_bits(a.particles.x, b.particles.x, n) && same_bits(a.particles.v, b.particles.v, n) &&
             same_bits(a.particles.w, b.particles.w, n) && same_bits(&a.energy, &b.energy, sizeof a.energy);
  printf("resume: %d non-zero kick moments in the file; continued run %s the uninterrupted one\n", kicked,
         same ? "has the bits of" : "DIFFERS from");
  CHECK(kicked > 0);
  CHECK(same);
  crater_state_free(&a), crater_state_free(&b);
  remove(path);
}

/* A hammer strikes a raft of big grains and small fragments on a stiff platen (the small ones
 * by the platen finer): the same bits on 1, 2 and 3 threads (the sub-steps after the first are
 * applied serially; the first goes through the threaded stages). With no fragment at all, the
 * bits of a single-rate run. */
typedef struct strike_result {
  double *x, *v, *w;
  double hammer[6];
  crater_energy energy;
  int64_t count, split, substeps;
  int top;
} strike_result;

static strike_result strike(int threads, int levels, int fragments) {
  omp_set_num_threads(threads);
  crater_model model = fixture_model(5e6, 0.5, 4e6, 0.5, 0.3);
  model.wall_law = crater_contact_law_make(1e8, 0.5, 8e7, 0.5);
  crater_hammer_model_make(&model.hammer, 88, 0.5, 0.2, 7800, 0.0);
  model.hammer.guided = 0;
  model.levels = levels;
  model.walls = CRATER_WALL_PLATEN;
  model.gravity = 9.8, model.gravity_vector[2] = -9.8;
  crater_state s;
  crater_state_init(&s);
  for (int ix = -3; ix <= 3; ix++)
    for (int iy = -3; iy <= 3; iy++)
      for (int iz = 0; iz < 2; iz++) {
        int small = fragments && (ix + iy + iz) % 3 == 0;
        double r = small ? 0.015 : 0.04;
        double x[3] = {0.05 + 0.085 * ix + 0.003 * iz, 0.085 * iy, 0.04 + 0.085 * iz + (r - 0.04)};
        int64_t i = crater_particle_add(&s, &model, x, r);
        if (small) make_fragment(&s, i);
      }
  s.dt = crater_stable_dt(&s, &model);
  crater_neighbor_build(&s, &model);
  crater_hammer_place(&s, &model, 0.0, 0.0, 0.0, 4.0);
  crater_energy_reset(&s, &model);
  int top = 0;
  for (int step = 0; step < 300; step++) {
    crater_step(&s, &model);
    if (s.levels.top > top) top = s.levels.top;
  }
  strike_result out;
  out.split = s.profile.split_steps, out.substeps = s.profile.substeps;
  out.count = s.particles.count, out.top = top;
  size_t n = (size_t)out.count * 3 * sizeof(double);
  out.x = malloc(n), out.v = malloc(n), out.w = malloc(n);
  memcpy(out.x, s.particles.x, n), memcpy(out.v, s.particles.v, n), memcpy(out.w, s.particles.w, n);
  memcpy(out.hammer, s.hammer.x, 3 * sizeof(double)), memcpy(out.hammer + 3, s.hammer.v, 3 * sizeof(double));
  out.energy = s.energy;
  crater_state_free(&s);
  crater_model_free(&model);
  return out;
}

static int same_strike(const strike_result *a, const strike_result *b) {
  size_t n = (size_t)a->count * 3 * sizeof(double);
  return a->count == b->count && same_bits(a->x, b->x, n) && same_bits(a->v, b->v, n) && same_bits(a->w, b->w, n) &&
         same_bits(a->hammer, b->hammer, sizeof a->hammer) && same_bits(&a->energy, &b->energy, sizeof a->energy);
}

static void strike_free(strike_result *r) { free(r->x), free(r->v), free(r->w); }

static void test_threads(void) {
  crater_engine_set_thread_grain(16);
  strike_result one = strike(1, 4, 1);
  CHECK(one.top >= 2);
  for (int threads = 2; threads <= 3; threads++) {
    strike_result more = strike(threads, 4, 1);
    int same = same_strike(&one, &more);
    printf("strike at levels 4 (finest level %d, %lld sub-steps): %d threads %s 1 thread\n", one.top,
           (long long)one.substeps, threads, same ? "give the bits of" : "DIFFER from");
    CHECK(same);
    CHECK(more.split > 0); /* the pair forces were split between threads */
    strike_free(&more);
  }
  printf("  residual %.3g J of %.4g J put in\n", crater_energy_residual(&one.energy), crater_energy_input(&one.energy));
  CHECK(fabs(crater_energy_residual(&one.energy)) < 0.01 * crater_energy_input(&one.energy));
  strike_free(&one);
  /* no fragments: levels 4 is single-rate, bit for bit */
  strike_result single = strike(2, 0, 0), multi = strike(2, 4, 0);
  int same = same_strike(&single, &multi);
  printf("strike without fragments: levels 4 (finest %d) %s levels 0\n", multi.top,
         same ? "gives the bits of" : "DIFFERS from");
  CHECK(multi.top == 0 && multi.substeps == 0);
  CHECK(same);
  strike_free(&single), strike_free(&multi);
  crater_engine_set_thread_grain(CRATER_MIN_PARTICLES_PER_THREAD);
}

/* Grains' plus hammer's momentum, summed by the test. */
static void total_momentum(const crater_state *s, double mass_hammer, double P[3]) {
  for (int c = 0; c < 3; c++) P[c] = mass_hammer * s->hammer.v[c];
  for (int64_t i = 0; i < s->particles.count; i++)
    for (int c = 0; c < 3; c++) P[c] += s->particles.mass[i] * s->particles.v[3 * i + c];
}

typedef struct substep_watch {
  double mass_hammer, P0[3], drift;
  int64_t seen;
} substep_watch;

static void watch_substep(const crater_state *s, void *user) {
  substep_watch *w = user;
  double P[3];
  total_momentum(s, w->mass_hammer, P);
  for (int c = 0; c < 3; c++)
    if (fabs(P[c] - w->P0[c]) > w->drift) w->drift = fabs(P[c] - w->P0[c]);
  w->seen++;
}

/* The hammer's contacts step at their grains' levels and the hammer takes each one's impulse
 * at once: with gravity and walls off, grains plus hammer keep their momentum at every step,
 * and at every sub-step inside one (each contact's impulse given to both its bodies then). */
static void test_strike_momentum(void) {
  omp_set_num_threads(1);
  crater_model model = fixture_model(5e6, 0.5, 4e6, 0.5, 0.0);
  crater_hammer_model_make(&model.hammer, 88, 0.5, 0.2, 7800, 0.0);
  model.hammer.guided = 0;
  model.levels = 4;
  crater_state s;
  crater_state_init(&s);
  for (int ix = -3; ix <= 3; ix++)
    for (int iy = -3; iy <= 3; iy++)
      for (int iz = 0; iz < 2; iz++) {
        int small = (ix + iy + iz) % 3 == 0;
        double r = small ? 0.012 : 0.04;
        double x[3] = {0.05 + 0.085 * ix, 0.085 * iy + 0.003 * iz, 0.04 + 0.085 * iz};
        int64_t i = crater_particle_add(&s, &model, x, r);
        if (small) make_fragment(&s, i);
      }
  s.dt = crater_stable_dt(&s, &model);
  crater_neighbor_build(&s, &model);
  crater_hammer_place(&s, &model, 0.0, 0.0, 0.0, 4.0);
  const double M = model.hammer.mass;
  double P0[3], drift = 0.0;
  int touched = 0, levels_seen = 0;
  substep_watch watch = {M, {0, 0, 0}, 0.0, 0};
  for (int step = 0; step <= 300; step++) {
    if (step > 0) crater_step(&s, &model);
    double P[3];
    total_momentum(&s, M, P);
    if (step == 0) {
      memcpy(P0, P, sizeof P0), memcpy(watch.P0, P, sizeof P0);
      s.levels.observe = watch_substep, s.levels.observe_user = &watch;
    }
    for (int c = 0; c < 3; c++)
      if (fabs(P[c] - P0[c]) > drift) drift = fabs(P[c] - P0[c]);
    touched += s.hammer.contacts.count > 0;
    if (s.levels.top > levels_seen) levels_seen = s.levels.top;
  }
  printf("free strike at levels 4 (finest %d): %d steps with hammer contacts, momentum drift %.3g of %.4g N s; "
         "at %lld sub-step boundaries %.3g\n",
         levels_seen, touched, drift, fabs(P0[2]), (long long)watch.seen, watch.drift);
  CHECK(touched > 50 && levels_seen >= 2);
  CHECK(drift <= 1e-12 * fabs(P0[2]));
  CHECK(watch.seen > 300 && watch.drift <= 1e-12 * fabs(P0[2]));
  crater_state_free(&s);
  crater_model_free(&model);
}

int main(void) {
  test_strike_momentum();
  test_threads();
  test_resume();
  test_heavy_on_light();
  omp_set_num_threads(1);
  test_light_on_heavy();
  return check_exit("test_engine_multirate");
}
