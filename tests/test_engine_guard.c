/* The sanity checks a run makes after every step (crater_guard_check): a small bed in a
 * cylinder on a platen passes them step after step; each fault put into it by hand (a grain
 * thrown out through the wall, one below the platen, energy that came from nowhere, a
 * collapsed time step, a NaN) fails the check it should, naming the step and the grain. */
#include <math.h>
#include <string.h>

#include "check.h"
#include "engine_fixture.h"

/* 27 grains of radius 0.05 m on a 0.11 m lattice, resting on the platen of a cylinder of
 * radius 0.5 m, under gravity, with damping. */
static void make_bed(crater_state *s, crater_model *m) {
  *m = fixture_model(1e6, 1.0, 0.0, 0.0, 0.7);
  m->walls = CRATER_WALL_PLATEN | CRATER_WALL_CYLINDER;
  m->container_radius = 0.5;
  m->container_height = 1.0;
  m->gravity = 9.81;
  m->gravity_vector[2] = -9.81;
  crater_state_init(s);
  for (int k = 0; k < 27; k++) {
    double x[3] = {0.11 * (k % 3 - 1), 0.11 * (k / 3 % 3 - 1), 0.05 + 0.11 * (k / 9)};
    crater_particle_add(s, m, x, 0.05);
  }
  s->dt = crater_stable_dt(s, m);
  crater_energy_reset(s, m);
}

static int run_steps(crater_state *s, const crater_model *m, int n) {
  for (int k = 0; k < n; k++) {
    crater_step(s, m);
    if (crater_guard_check(s, m)) return k + 1;
  }
  return 0;
}

int main(void) {
  crater_state s;
  crater_model m;

  /* a sound bed passes every check for 2000 steps */
  make_bed(&s, &m);
  int failed_at = run_steps(&s, &m, 2000);
  CHECK(failed_at == 0);
  if (failed_at) fprintf(stderr, "sound bed failed: %s\n", s.warning);

  /* a grain thrown out through the wall (1 m out, twice the radius) */
  int64_t victim = 13;
  s.particles.x[3 * victim + 0] = 1.0;
  failed_at = run_steps(&s, &m, 5);
  CHECK(failed_at == 1);
  CHECK_STR_CONTAINS(s.warning, "grain left the container");
  CHECK_STR_CONTAINS(s.warning, "out through the wall");
  CHECK_STR_CONTAINS(s.warning, "grain 13 at");
  crater_state_free(&s);

  /* a grain below the platen */
  make_bed(&s, &m);
  run_steps(&s, &m, 10);
  s.particles.x[3 * 4 + 2] = -0.5;
  CHECK(run_steps(&s, &m, 5) == 1);
  CHECK_STR_CONTAINS(s.warning, "below the platen");
  CHECK_STR_CONTAINS(s.warning, "grain 4 at");
  crater_state_free(&s);

  /* energy from nowhere: a grain given 30 m/s upwards without booking it. Its 1/2 m v^2 =
   * 0.5 * 1.361 kg * 900 = 612 J is far above 5 % of what the bed took in falling */
  make_bed(&s, &m);
  run_steps(&s, &m, 200);
  s.particles.v[3 * 20 + 2] = 30.0;
  CHECK(run_steps(&s, &m, 5) == 1);
  CHECK_STR_CONTAINS(s.warning, "energy balance broken");
  CHECK_STR_CONTAINS(s.warning, "grain 20 at");
  crater_state_free(&s);

  /* the time step collapsing to below 1e-4 of its start */
  make_bed(&s, &m);
  run_steps(&s, &m, 10);
  s.dt *= 1e-5;
  CHECK(run_steps(&s, &m, 5) == 1);
  CHECK_STR_CONTAINS(s.warning, "time step below its floor");
  crater_state_free(&s);

  /* a NaN velocity: named as the grain the blow-up starts from */
  make_bed(&s, &m);
  run_steps(&s, &m, 10);
  s.particles.v[3 * 7 + 1] = NAN;
  CHECK(run_steps(&s, &m, 5) >= 1);
  CHECK(strstr(s.warning, "non-finite kinetic energy") || strstr(s.warning, "grain left the container"));
  CHECK_STR_CONTAINS(s.warning, "grain 7 at");
  crater_state_free(&s);
  return check_exit("test_engine_guard");
}
