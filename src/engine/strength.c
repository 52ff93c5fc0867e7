#include "engine/strength.h"

#include <math.h>

double crater_sigma_lim(const crater_strength_model *s, double diameter) {
  return s->sigma_lim0 * pow(diameter / s->d0, -3.0 / s->weibull_m);
}

double crater_force_limit(const crater_strength_model *s, double diameter, double r_eff, double e_eff) {
  return crater_force_limit_at(crater_sigma_lim(s, diameter), r_eff, e_eff);
}

/* (-ln U)^(1/m) / Gamma(1 + 1/m) */
double crater_strength_factor(const crater_strength_model *s, int64_t id) {
  crater_rng rng;
  crater_rng_init(&rng, s->seed ^ ((uint64_t)id * 0x9e3779b97f4a7c15ull), RNG_STREAM_STRENGTH);
  double u = crater_rng_uniform(&rng);
  if (u <= 0.0) u = 0x1.0p-53;
  double m = s->weibull_m;
  return pow(-log(u), 1.0 / m) / tgamma(1.0 + 1.0 / m);
}
