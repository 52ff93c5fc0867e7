/* The static model built from plain numbers: the contact laws' coefficients and the hammer's
 * pebbles (docs/model.md §1, §2). */
#include "engine/model.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

crater_contact_law crater_contact_law_make(double k_mean, double rh, double k_shear, double friction) {
  crater_contact_law law;
  law.k_load = 2.0 * rh * k_mean / (1.0 + rh);
  law.k_unload = 2.0 * k_mean / (1.0 + rh);
  law.rh = rh;
  law.k_shear = k_shear;
  law.friction = friction;
  law.half_compliance_unload = 0.5 / law.k_unload;
  law.half_compliance_shear = k_shear > 0.0 ? 0.5 / k_shear : 0.0;
  law.roll_friction = 0.0;
  return law;
}

double crater_effective_modulus(double e1, double nu1, double e2, double nu2) {
  return 1.0 / ((1.0 - nu1 * nu1) / e1 + (1.0 - nu2 * nu2) / e2);
}

void crater_model_free(crater_model *model) { crater_hammer_model_free(&model->hammer); }

/* ---- the hammer's pebbles ---- */

/* Rings of pebble centres on a disc of radius disc, from the rim inwards a spacing s apart,
 * each with about 2 pi rho / s of them, and one at the centre. Returns the ring count and
 * the pebble count. */
static int rings_at(double s, double disc, double *rho, int *count, int max_rings, int *total) {
  int rings = 0;
  *total = 0;
  for (double r = disc; r > 0.5 * s && rings < max_rings - 1; r -= s, rings++) {
    rho[rings] = r;
    count[rings] = (int)fmax(1.0, floor(2.0 * CRATER_PI * r / s + 0.5));
    *total += count[rings];
  }
  rho[rings] = 0.0, count[rings] = 1, *total += 1;
  return rings + 1;
}

/* Rings for n pebbles: the spacing found by bisection (the count falls as it grows), the
 * outer ring taking what the rounding leaves. */
static int disc_rings(int n, double disc, double *rho, int *count, int max_rings) {
  double lo = 1e-6 * (disc + 1.0), hi = 4.0 * disc + 1e-3;
  int total;
  for (int pass = 0; pass < 80; pass++) {
    double s = 0.5 * (lo + hi);
    rings_at(s, disc, rho, count, max_rings, &total);
    if (total > n) lo = s;
    else hi = s;
  }
  int rings = rings_at(hi, disc, rho, count, max_rings, &total);
  count[0] += n - total;
  return rings;
}

/* Places `pebbles` pebbles of radius rp in `layers` layers: centres from rp above the bottom
 * face to rp below the top one (lower layers take the remainder, so the base has the most),
 * each layer in rings whose outermost touches the side wall, alternate layers turned by half
 * a spacing. */
static void hammer_layout(crater_hammer_model *h, int pebbles, double R, double height, int layers, double rp) {
  enum { MAX_RINGS = 64 };
  h->layers = layers;
  h->pebble_radius = rp;
  free(h->pebble_offset);
  h->pebble_offset = crater_calloc((size_t)pebbles * 3, sizeof(double));
  int k = 0;
  for (int layer = 0; layer < layers; layer++) {
    int n = pebbles / layers + (layer < pebbles % layers ? 1 : 0);
    double z = layers > 1 ? -0.5 * height + rp + (height - 2.0 * rp) * layer / (layers - 1) : 0.0;
    double rho[MAX_RINGS];
    int count[MAX_RINGS];
    int rings = n > 1 ? disc_rings(n, R - rp, rho, count, MAX_RINGS) : 1;
    if (n <= 1) rho[0] = 0.0, count[0] = n;
    for (int g = 0; g < rings; g++)
      for (int j = 0; j < count[g] && k < pebbles; j++, k++) {
        double angle = 2.0 * CRATER_PI * (j + 0.5 * (layer % 2) + 0.25 * g) / count[g];
        h->pebble_offset[3 * k + 0] = rho[g] * cos(angle);
        h->pebble_offset[3 * k + 1] = rho[g] * sin(angle);
        h->pebble_offset[3 * k + 2] = z;
      }
  }
}

/* Whether every point of a grid over the cylinder lies inside some pebble: from 0.3 rp inside
 * its faces and side, leaving out the rim, which spheres can only round (radius rp). */
static int hammer_covers(const crater_hammer_model *h, double R, double height) {
  enum { NR = 14, NA = 40, NZ = 12 };
  double rp = h->pebble_radius, in = 0.3 * rp;
  for (int iz = 0; iz <= NZ; iz++) {
    double z = -0.5 * height + in + (height - 2.0 * in) * iz / NZ;
    for (int ir = 0; ir <= NR; ir++) {
      double rho = (R - in) * ir / NR;
      if (rho > R - rp && fabs(z) > 0.5 * height - rp) continue; /* the rounded rim */
      int na = ir == 0 ? 1 : NA;
      for (int ia = 0; ia < na; ia++) {
        double angle = 2.0 * CRATER_PI * ia / na;
        double x = rho * cos(angle), y = rho * sin(angle);
        int covered = 0;
        for (int k = 0; k < h->pebbles && !covered; k++) {
          const double *o = &h->pebble_offset[3 * k];
          double dx = x - o[0], dy = y - o[1], dz = z - o[2];
          covered = dx * dx + dy * dy + dz * dz < rp * rp;
        }
        if (!covered) return 0;
      }
    }
  }
  return 1;
}

void crater_hammer_model_make(crater_hammer_model *h, int pebbles, double diameter, double height,
                              double density, double damping) {
  memset(h, 0, sizeof *h);
  double R = 0.5 * diameter;
  h->pebbles = pebbles;
  h->diameter = diameter;
  h->height = height;
  h->damping = damping;
  h->mass = density * CRATER_PI * R * R * height;
  h->inertia[0] = h->inertia[1] = h->mass * (3.0 * R * R + height * height) / 12.0;
  h->inertia[2] = 0.5 * h->mass * R * R;
  /* The pebbles must fill the cylinder, not just outline it: a clump with gaps between its
   * pebbles lets fragments into the hammer (a layout of 3 layers of 29 pebbles that just touch
   * took 543 fragments of 15-50 mm inside it in one 10 m blow on the paper's bed). So: layers
   * of pebbles in rings (hammer_layout), the outermost touching the side wall, the bottom and
   * top layers the faces; for each layer count, the smallest pebble radius whose union covers
   * the cylinder (hammer_covers); of those, the smallest radius: the flattest faces and the
   * sharpest rim that still leave no hole. */
  int best = 1;
  double best_rp = INFINITY;
  const double rp_max = fmin(0.5 * height, R) + 1e-12;
  for (int layers = 1; layers <= pebbles && layers <= 16; layers++)
    /* radii up from the layer's own (layers touching), only while they could beat the best */
    for (double rp = 0.5 * height / layers; rp <= rp_max && rp < best_rp; rp += 0.0025 * height) {
      hammer_layout(h, pebbles, R, height, layers, rp);
      if (hammer_covers(h, R, height)) {
        best_rp = rp, best = layers;
        break;
      }
    }
  if (!isfinite(best_rp)) best_rp = fmin(0.5 * height, R); /* too few pebbles to cover: the biggest */
  hammer_layout(h, pebbles, R, height, best, best_rp);
}

void crater_hammer_model_free(crater_hammer_model *h) {
  free(h->pebble_offset);
  memset(h, 0, sizeof *h);
}
