/* Porosity and coordination profiles (sim/profiles.h) against values worked out by hand:
 * - one sphere: wholly inside a bin (4/3 pi r^3), cut by a slab (a sphere segment,
 *   pi h^2 (3r - h) / 3), inside a coaxial cylinder through its centre of radius a
 *   (4/3 pi [r^3 - (r^2 - a^2)^(3/2)]), and shared by two complementary rings (the parts add
 *   up to the whole sphere);
 * - a simple cubic lattice of touching spheres (spacing a = 2r): porosity 1 - pi/6 in a layer
 *   one cell thick that cuts through whole cells, and coordination number 6 inside. */
#include <math.h>
#include <stdio.h>

#include "check.h"
#include "engine_fixture.h"
#include "sim/profiles.h"

static const double PI = 3.14159265358979323846;

/* area shared by a disc of radius a at distance d and a disc of radius R (the two circular
 * segments' areas, written out here independently of the code under test) */
static double lens(double a, double R, double d) {
  if (d >= a + R) return 0;
  if (d <= fabs(R - a)) return PI * fmin(a, R) * fmin(a, R);
  double x = (d * d + a * a - R * R) / (2 * d); /* the chord's distance from a's centre */
  double seg_a = a * a * acos(x / a) - x * sqrt(a * a - x * x);
  double y = d - x;
  double seg_R = R * R * acos(y / R) - y * sqrt(R * R - y * y);
  return seg_a + seg_R;
}

/* midpoint rule over 400000 slices: the reference for a sphere the ring's walls cut */
static double reference_volume(const double c[3], double r, const crater_bin *b) {
  double u0 = fmax(b->z0 - c[2], -r), u1 = fmin(b->z1 - c[2], r), d = hypot(c[0], c[1]), v = 0;
  const int n = 400000;
  for (int k = 0; k < n; k++) {
    double u = u0 + (k + 0.5) * (u1 - u0) / n, a = sqrt(fmax(0, r * r - u * u));
    v += (lens(a, b->r1, d) - (b->r0 > 0 ? lens(a, b->r0, d) : 0)) * (u1 - u0) / n;
  }
  return v;
}

static void one_sphere(void) {
  const double axis[2] = {0, 0}, r = 0.04;
  double c[3] = {0.01, -0.02, 0.5};
  crater_bin big = {0, 1, 0, 1};
  CHECK_NEAR(crater_sphere_bin_volume(c, r, axis, &big), 4.0 / 3.0 * PI * r * r * r, 1e-15);
  /* a cap of height h = 0.015 above the slab's top face z1 is left out */
  double h = 0.015;
  crater_bin slab = {0, 1, 0, c[2] + r - h};
  CHECK_NEAR(crater_sphere_bin_volume(c, r, axis, &slab), 4.0 / 3.0 * PI * r * r * r - PI * h * h * (3 * r - h) / 3.0, 1e-15);
  /* centred on the axis, a cylinder of radius a through it */
  double on_axis[3] = {0, 0, 0.5}, a = 0.025;
  crater_bin core = {0, a, 0, 1};
  double napkin = 4.0 / 3.0 * PI * (r * r * r - pow(r * r - a * a, 1.5));
  CHECK_NEAR(crater_sphere_bin_volume(on_axis, r, axis, &core), napkin, 1e-9 * napkin);
  crater_bin sleeve = {a, 1, 0, 1};
  CHECK_NEAR(crater_sphere_bin_volume(on_axis, r, axis, &sleeve), 4.0 / 3.0 * PI * r * r * r - napkin, 1e-9 * napkin);
  /* off the axis and cut by the ring's wall and a slab: the two sides add up to the segment */
  double off[3] = {0.03, 0.01, 0.5};
  crater_bin inner = {0, 0.035, 0.47, 0.52}, outer = {0.035, 1, 0.47, 0.52};
  double u0 = 0.47 - 0.5, u1 = 0.52 - 0.5;
  double segment = PI * ((r * r * u1 - u1 * u1 * u1 / 3) - (r * r * u0 - u0 * u0 * u0 / 3));
  double vi = crater_sphere_bin_volume(off, r, axis, &inner), vo = crater_sphere_bin_volume(off, r, axis, &outer);
  CHECK(vi > 0.2 * segment && vo > 0.2 * segment);
  CHECK_NEAR(vi + vo, segment, 1e-9 * segment);
  CHECK_NEAR(vi, reference_volume(off, r, &inner), 1e-6 * vi);
  crater_bin thin_ring = {0.02, 0.045, 0.4, 0.6}; /* both walls cut it */
  double vt = crater_sphere_bin_volume(off, r, axis, &thin_ring);
  CHECK_NEAR(vt, reference_volume(off, r, &thin_ring), 1e-6 * vt);
  /* a wall through the centre of a sphere far from the axis is nearly a plane and cuts it
   * nearly in half: off by at most the sphere's cross-section times the wall's sagitta over
   * it, pi r^2 * r^2 / (2R) */
  double R = 100.0, far[3] = {R, 0, 0.5};
  crater_bin half = {0, R, 0, 1};
  double v_half = crater_sphere_bin_volume(far, r, axis, &half);
  CHECK_NEAR(v_half, 2.0 / 3.0 * PI * r * r * r, PI * r * r * r * r / (2 * R));
  CHECK(v_half < 2.0 / 3.0 * PI * r * r * r); /* the wall bends away from the sphere's outer half */
}

static void cubic_lattice(void) {
  crater_model m = fixture_model(1e6, 1.0, 1e6, 0.5, 0.0);
  crater_state s;
  crater_state_init(&s);
  const double r = 0.01, spacing = 2 * r * (1 - 1e-12); /* touching (an overlap of 2e-14 m counts) */
  const int n = 24;
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++)
      for (int k = 0; k < n; k++) {
        double x[3] = {(i - (n - 1) / 2.0) * spacing, (j - (n - 1) / 2.0) * spacing, r + k * spacing};
        crater_particle_add(&s, &m, x, r);
      }
  /* layers one cell thick between the mid-planes of the planes of centres (z = 2r k), in a
   * cylinder of radius 8 cells (and a ring 3 to 9 cells out, 16 layers high). The walls cut
   * cells, so the porosity is 1 - pi/6 only up to the cut cells' share: it must lie between
   * the values for no cut sphere counted and every cut sphere counted whole (counted here on
   * the lattice), and within 0.5 % of 1 - pi/6 (the lattice points in a circle follow its
   * area to within that, Gauss's circle problem, at 8 cells) */
  const double axis[2] = {0, 0};
  crater_bin bins[3] = {{0, 8 * 2 * r, 8 * 2 * r, 9 * 2 * r}, {0, 8 * 2 * r, 12 * 2 * r, 13 * 2 * r},
                        {3 * 2 * r, 9 * 2 * r, 4 * 2 * r, 20 * 2 * r}};
  crater_bin_measure out[3];
  crater_bin_measures(&s, axis, 3, bins, out);
  for (int b = 0; b < 3; b++) {
    int64_t whole = 0, touched = 0;
    for (int i = 0; i < n; i++)
      for (int j = 0; j < n; j++) {
        double d = hypot((i - (n - 1) / 2.0) * spacing, (j - (n - 1) / 2.0) * spacing);
        whole += d + r <= bins[b].r1 && d - r >= bins[b].r0;
        touched += d - r < bins[b].r1 && d + r > bins[b].r0;
      }
    int64_t planes = (int64_t)llround((bins[b].z1 - bins[b].z0) / (2 * r));
    double volume = PI * (bins[b].r1 * bins[b].r1 - bins[b].r0 * bins[b].r0) * (bins[b].z1 - bins[b].z0);
    double sphere = 4.0 / 3.0 * PI * r * r * r;
    double lo = 1 - (double)(touched * planes) * sphere / volume, hi = 1 - (double)(whole * planes) * sphere / volume;
    printf("bin %d: porosity %.6f in [%.6f, %.6f] (1 - pi/6 = %.6f), coordination %.3f over %lld particles\n", b,
           out[b].porosity, lo, hi, 1 - PI / 6, out[b].coordination, (long long)out[b].particles);
    CHECK(out[b].porosity > lo && out[b].porosity < hi);
    CHECK_NEAR(out[b].porosity, 1 - PI / 6, 5e-3 * (1 - PI / 6));
    CHECK(out[b].coordination == 6.0); /* interior grains only: 6 neighbours each */
    CHECK(out[b].particles > 100);
  }
  /* a layer's solid volume is exact where the slab cuts only whole spheres: summed over the
   * spheres centred in it, within the cylinder (the wall cutting some) */
  crater_bin column = {0, 1.0, 2 * r * 3, 2 * r * 4}; /* the whole plane k = 3: n^2 spheres */
  crater_bin_measure whole;
  crater_bin_measures(&s, axis, 1, &column, &whole);
  CHECK_NEAR(whole.solid_volume, n * n * 4.0 / 3.0 * PI * r * r * r, 1e-12);
  CHECK(whole.particles == n * n);
  /* on the lattice's faces a grain has 5 neighbours, on its edges 4 */
  crater_bin top = {0, 1.0, r + (n - 1) * spacing - r, r + (n - 1) * spacing + r};
  crater_bin_measure face;
  crater_bin_measures(&s, axis, 1, &top, &face);
  double want = (double)((n - 2) * (n - 2) * 5 + 4 * (n - 2) * 4 + 4 * 3) / (double)(n * n);
  CHECK_NEAR(face.coordination, want, 1e-12);
  crater_state_free(&s);
}

int main(void) {
  one_sphere();
  cubic_lattice();
  return check_exit("test_sim_profiles");
}
