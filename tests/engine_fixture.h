/* Small builders for engine tests: a model with chosen coefficients and no scene file. */
#ifndef CRATER_TEST_ENGINE_FIXTURE_H
#define CRATER_TEST_ENGINE_FIXTURE_H

#include <string.h>

#include "engine/engine.h"

static inline crater_model fixture_model(double kn, double rh, double ks, double mu, double damping) {
  crater_model m;
  memset(&m, 0, sizeof m);
  m.particle_law = crater_contact_law_make(kn, rh, ks, mu);
  m.wall_law = m.particle_law;
  m.hammer_law = m.particle_law;
  m.density = 2600.0;
  m.damping = damping;
  m.safety = 0.4;
  m.skin = 0.008;
  m.container_radius = 1e3;
  m.container_height = 1e3;
  m.walls = 0;
  return m;
}

static inline double sphere_mass(double r, double density) {
  return density * 4.0 / 3.0 * 3.14159265358979323846 * r * r * r;
}

#endif
