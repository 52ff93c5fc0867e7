/* The strength law (docs/model.md §8): a grain of diameter d fails when a contact's normal
 * force reaches F_lim = pi^3 sigma_lim^3 (3 r' / (4 E'))^2, sigma_lim = sigma_lim0 (d / d0)^(-3/m),
 * r' and E' the contact's effective radius and modulus; with scatter, times the grain's
 * Weibull factor. */
#ifndef CRATER_ENGINE_STRENGTH_H
#define CRATER_ENGINE_STRENGTH_H

#include "engine/model.h"

/* sigma_lim of a grain of diameter d */
double crater_sigma_lim(const crater_strength_model *s, double diameter);
/* F_lim for a grain of diameter d in a contact of effective radius r' and modulus E' */
double crater_force_limit(const crater_strength_model *s, double diameter, double r_eff, double e_eff);

/* The force limit F_lim for a grain of strength sigma_lim (crater_force_limit without the power
 * law, for callers that computed sigma_lim once per grain). */
static inline double crater_force_limit_at(double sigma, double r_eff, double e_eff) {
  double a = 3.0 * r_eff / (4.0 * e_eff);
  return CRATER_PI * CRATER_PI * CRATER_PI * sigma * sigma * sigma * a * a;
}

/* The strength factor of grain `id` with scatter: a Weibull draw of modulus m and mean 1 from
 * the stream seeded by (seed, id). */
double crater_strength_factor(const crater_strength_model *s, int64_t id);

#endif
