/* crater view's picking (src/view/pick.c) on a hand-made snapshot: the ray through the pixel
 * where a sphere's centre projects (with the renderer's camera conventions, written out
 * here independently: look_at with z up, vertical field of view, row 0 at the top) meets
 * that sphere, or whatever stands in front of it; the cut hides what it cuts away; faint
 * intact grains of show = fragments do not hide fragments; the hammer hides what is behind
 * it; the sky hits nothing; and the generation filter keeps only what it should. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "view/viewer_internal.h"

enum { W = 640, H = 360 };

static void make_scene(crater_snapshot *s) {
  memset(s, 0, sizeof *s);
  crater_snapshot_alloc(s, 3);
  s->container_diameter = 1.0;
  s->container_height = 1.0;
  s->hammer_quat[0] = 1.0;
  /* A on the axis, B behind it (+y, away from an az = 0 camera), C in front of it (-y) */
  const double pos[3][3] = {{0.0, 0.0, 0.5}, {0.0, 0.35, 0.5}, {0.0, -0.3, 0.5}};
  for (int i = 0; i < 3; i++) {
    s->id[i] = 10 + i;
    s->parent[i] = -1;
    s->radius[i] = 0.1;
    memcpy(s->position + 3 * i, pos[i], sizeof pos[i]);
  }
}

/* the pixel where world point p appears in the request's frame */
static void project(const crater_snapshot *s, const viewer_request *req, const double p[3], double *x, double *y) {
  crater_draw_list list;
  memset(&list, 0, sizeof list);
  crater_view v = req->view;
  v.aspect = (double)req->width / req->height;
  crater_error err = {0};
  CHECK(crater_draw_list_build(s, &v, &list, &err) == 0);
  double f[3], r[3], u[3], d[3];
  for (int k = 0; k < 3; k++) f[k] = list.target[k] - list.eye[k], d[k] = p[k] - list.eye[k];
  double n = sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
  for (int k = 0; k < 3; k++) f[k] /= n;
  /* right = f x z, up = right x f */
  r[0] = f[1], r[1] = -f[0], r[2] = 0.0;
  n = hypot(r[0], r[1]);
  r[0] /= n, r[1] /= n;
  u[0] = r[1] * f[2] - r[2] * f[1], u[1] = r[2] * f[0] - r[0] * f[2], u[2] = r[0] * f[1] - r[1] * f[0];
  double depth = d[0] * f[0] + d[1] * f[1] + d[2] * f[2];
  double t = tan(0.5 * list.fov_y * CRATER_PI / 180.0);
  double ndc_x = (d[0] * r[0] + d[1] * r[1] + d[2] * r[2]) / depth / (t * v.aspect);
  double ndc_y = (d[0] * u[0] + d[1] * u[1] + d[2] * u[2]) / depth / t;
  *x = 0.5 * (ndc_x + 1.0) * req->width;
  *y = 0.5 * (1.0 - ndc_y) * req->height;
  crater_draw_list_free(&list);
}

static viewer_pick pick_at_point(const crater_snapshot *s, const viewer_request *req, const double p[3]) {
  double x, y;
  project(s, req, p, &x, &y);
  if (!(x > 0 && x < W && y > 0 && y < H)) fprintf(stderr, "projected to %g %g\n", x, y);
  CHECK(x > 0 && x < W && y > 0 && y < H);
  crater_draw_list scratch;
  memset(&scratch, 0, sizeof scratch);
  viewer_pick pick;
  crater_error err = {0};
  CHECK(viewer_pick_particle(s, req, x, y, &scratch, &pick, &err) == 0);
  crater_draw_list_free(&scratch);
  return pick;
}

int main(void) {
  crater_snapshot s;
  make_scene(&s);
  viewer_request req;
  memset(&req, 0, sizeof req);
  req.view = crater_view_default();
  req.view.azimuth = 0.0;
  req.view.elevation = 10.0;
  req.width = W;
  req.height = H;
  const double *a = s.position;

  /* cut on: C (in front) is cut away, so A's centre shows A */
  viewer_pick p = pick_at_point(&s, &req, a);
  CHECK(p.hit == 1 && p.index == 0 && !p.ghost);
  /* the hit lies on A's surface, on A's camera-facing side */
  CHECK_NEAR(hypot(hypot(p.point[0] - a[0], p.point[1] - a[1]), p.point[2] - a[2]), 0.1, 1e-9);
  CHECK(p.point[1] < a[1]);
  /* just off A's edge, above it, is B's top (B is behind and seen over A) or nothing */
  double above_a[3] = {0.0, 0.0, 0.5 + 0.1 + 0.005};
  p = pick_at_point(&s, &req, above_a);
  CHECK(p.hit == 0 || (p.hit == 1 && p.index == 1));

  /* cut off: C stands in front of A */
  req.view.cut = 0;
  p = pick_at_point(&s, &req, a);
  CHECK(p.hit == 1 && p.index == 2);

  /* the sky */
  crater_draw_list scratch;
  memset(&scratch, 0, sizeof scratch);
  crater_error err = {0};
  CHECK(viewer_pick_particle(&s, &req, 1.0, 1.0, &scratch, &p, &err) == 0);
  CHECK(p.hit == 0 && p.index == -1);
  crater_draw_list_free(&scratch);

  /* show = fragments: C (intact, faint) does not hide the fragment A behind it */
  s.generation[0] = 1;
  req.view.show = SHOW_FRAGMENTS;
  p = pick_at_point(&s, &req, a);
  CHECK(p.hit == 1 && p.index == 0);
  /* where only the faint grain is, it is picked, and said to be faint */
  double c_low[3] = {0.0, -0.3, 0.5 - 0.085};
  p = pick_at_point(&s, &req, c_low);
  CHECK(p.hit == 1 && p.index == 2 && p.ghost);
  req.view.show = SHOW_ALL;

  /* the generation filter keeps A only */
  crater_snapshot only;
  viewer_filter_snapshot(&s, 1, &only);
  CHECK(only.count == 1 && only.id[0] == 10 && only.generation[0] == 1);
  CHECK(only.position[2] == 0.5 && only.radius[0] == 0.1 && only.container_diameter == 1.0);
  p = pick_at_point(&only, &req, a);
  CHECK(p.hit == 1 && p.index == 0 && only.id[p.index] == 10);
  double beside[3] = {0.25, 0.0, 0.5};
  p = pick_at_point(&only, &req, beside);
  CHECK(p.hit == 0);
  crater_snapshot_free(&only);

  /* the hammer in front of A hides it */
  s.hammer_present = 1;
  s.hammer_diameter = 0.3;
  s.hammer_height = 0.3;
  s.hammer_center[0] = 0.0, s.hammer_center[1] = -0.6, s.hammer_center[2] = 0.5;
  s.hammer_axis_xy[0] = 0.0, s.hammer_axis_xy[1] = 0.0;
  p = pick_at_point(&s, &req, a);
  CHECK(p.hit == 2);
  crater_snapshot_free(&s);
  return check_exit("test_view_pick");
}
