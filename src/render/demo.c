/* A synthetic, deterministic snapshot that looks like a tamped bed: grains on a jittered
 * lattice in the container, a bowl-shaped crater under the axis with the hammer resting in
 * it, fragments of a few generations under the crater floor, and smooth stress,
 * criticality, velocity and displacement fields around the impact point. Tests, the render
 * benchmark and `crater render --demo`-style previews use it; it is not physics. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "render/render.h"

#define PI 3.14159265358979323846

typedef struct grain { double x[3], r; int generation; int64_t parent; } grain;
typedef CRATER_ARRAY(grain) grain_array;

static void add_fragments(grain_array *out, const grain *g, crater_rng *rng, int depth_left,
                          double break_probability, int64_t *next_id, int64_t self_id) {
  /* four children on a randomly rotated tetrahedron, as the engine does (docs/model.md §9) */
  static const double tet[4][3] = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  double rc = g->r * pow(4.0, -1.0 / 3.0), offset = g->r - rc;
  double a = 2 * PI * crater_rng_uniform(rng), b = acos(2 * crater_rng_uniform(rng) - 1), c = 2 * PI * crater_rng_uniform(rng);
  double ca = cos(a), sa = sin(a), cb = cos(b), sb = sin(b), cc = cos(c), sc = sin(c);
  double rot[3][3] = {{ca * cc - sa * cb * sc, -ca * sc - sa * cb * cc, sa * sb},
                      {sa * cc + ca * cb * sc, -sa * sc + ca * cb * cc, -ca * sb},
                      {sb * sc, sb * cc, cb}};
  for (int k = 0; k < 4; k++) {
    grain child = {{0, 0, 0}, rc, g->generation + 1, self_id};
    for (int i = 0; i < 3; i++) {
      double v = 0.0;
      for (int j = 0; j < 3; j++) v += rot[i][j] * tet[k][j] / sqrt(3.0);
      child.x[i] = g->x[i] + offset * v;
    }
    int64_t child_id = (*next_id)++;
    if (depth_left > 0 && crater_rng_uniform(rng) < break_probability)
      add_fragments(out, &child, rng, depth_left - 1, break_probability * 0.6, next_id, child_id);
    else {
      child.parent = self_id;
      crater_array_push(*out, child);
    }
  }
}

void crater_render_demo_snapshot(crater_snapshot *s, int64_t count, double radius,
                                 double container_diameter, double depth, uint64_t seed) {
  crater_rng rng;
  crater_rng_init(&rng, seed, 99);
  double R = 0.5 * container_diameter;
  double inner = R - radius;
  /* lattice spacing that puts `count` sites inside the cylinder up to `depth` */
  double a = depth > 0.0 ? cbrt(PI * inner * inner * depth / (double)count) : 2.05 * radius;
  double jitter = 0.25 * a;
  double hammer_r = fmin(0.25, 0.3 * R), hammer_h = 0.2 * hammer_r / 0.25;
  double crater_depth = 0.6 * hammer_h + 2.0 * radius;
  double top = depth > 0.0 ? depth : count * a * a * a / (PI * inner * inner);
  double bowl = 1.6 * hammer_r;

  grain_array grains = {0};
  int64_t placed = 0, next_id = 0;
  int n_side = (int)ceil(inner / a);
  for (int layer = 0; placed < count && layer < 100000; layer++) {
    double z = radius + layer * a;
    for (int iy = -n_side; iy <= n_side && placed < count; iy++)
      for (int ix = -n_side; ix <= n_side && placed < count; ix++) {
        double x = (ix + 0.5 * (layer & 1)) * a, y = (iy + 0.5 * (layer & 1)) * a;
        double jx = jitter * (2 * crater_rng_uniform(&rng) - 1), jy = jitter * (2 * crater_rng_uniform(&rng) - 1),
               jz = jitter * (2 * crater_rng_uniform(&rng) - 1);
        x += jx, y += jy;
        double zz = z + jz;
        if (x * x + y * y > inner * inner || zz < radius) continue;
        /* the crater: a bowl of depth crater_depth under the hammer */
        double rho = sqrt(x * x + y * y);
        double floor_z = top - crater_depth * fmax(0.0, 1.0 - (rho / bowl) * (rho / bowl));
        if (zz > floor_z) continue;
        placed++;
        grain g = {{x, y, zz}, radius, 0, -1};
        /* breakage under the crater floor, fading with distance */
        double dz = (top - crater_depth) - zz;
        double d2 = (rho * rho) / (hammer_r * hammer_r) + (dz * dz) / (0.8 * hammer_r * 0.8 * hammer_r);
        double p_break = 0.85 * exp(-d2);
        int64_t id = next_id++;
        if (crater_rng_uniform(&rng) < p_break) add_fragments(&grains, &g, &rng, 2, 0.55, &next_id, id);
        else crater_array_push(grains, g);
      }
  }

  crater_snapshot_alloc(s, (int64_t)grains.count);
  s->step = 42;
  s->time = 1.234;
  s->blow = 3;
  s->blows = 10;
  s->drop_height = 10.0;
  s->crater_depth = crater_depth;
  s->container_diameter = container_diameter;
  s->container_height = fmax(1.2 * top, top + 4 * hammer_h);
  s->hammer_present = 1;
  s->hammer_diameter = 2 * hammer_r;
  s->hammer_height = hammer_h;
  s->hammer_center[0] = 0.0;
  s->hammer_center[1] = 0.0;
  s->hammer_center[2] = top - crater_depth + 0.5 * hammer_h;
  s->hammer_quat[0] = 1.0;
  s->hammer_axis_xy[0] = 0.0;
  s->hammer_axis_xy[1] = 0.0;
  int64_t fragments = 0;
  double impact[3] = {0.0, 0.0, top - crater_depth};
  for (size_t i = 0; i < grains.count; i++) {
    const grain *g = &grains.data[i];
    s->id[i] = (int64_t)i;
    s->parent[i] = g->parent;
    s->generation[i] = g->generation;
    s->radius[i] = g->r;
    double d2 = 0.0;
    for (int k = 0; k < 3; k++) {
      s->position[3 * i + k] = g->x[k];
      d2 += (g->x[k] - impact[k]) * (g->x[k] - impact[k]);
    }
    double d = sqrt(d2) / hammer_r;
    s->stress[i] = 4.0e6 * exp(-0.7 * d * d) + 2.0e4 * fmax(0.0, top - g->x[2]);
    s->criticality[i] = fmin(1.2, 1.1 * exp(-0.5 * d * d)) * (0.8 + 0.2 * crater_rng_uniform(&rng));
    double v = 3.0 * exp(-d);
    s->velocity[3 * i + 0] = 0.3 * v * (g->x[0] - impact[0]) / (d * hammer_r + 1e-9);
    s->velocity[3 * i + 1] = 0.3 * v * (g->x[1] - impact[1]) / (d * hammer_r + 1e-9);
    s->velocity[3 * i + 2] = -v;
    s->displacement[3 * i + 2] = -0.2 * exp(-0.5 * d);
    s->displacement[3 * i + 0] = 0.05 * exp(-0.5 * d) * g->x[0];
    if (g->generation > 0) fragments++;
  }
  s->n_fragments = fragments;
  crater_array_free(grains);
}
