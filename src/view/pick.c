/* Which particle is under a pixel: the ray through the pixel, cast with the renderer's own
 * camera (crater_draw_list_build gives the eye, target and field of view for the request's
 * view and aspect), against every sphere the frame draws. Buried spheres are not culled
 * here: they lie behind visible ones, so the nearest hit is the same. The hammer is a solid
 * cylinder in front of what it hides. Fragments of a show = fragments frame win over the
 * faint intact grains in front of them, as the eye sees them. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "view/viewer_internal.h"

void viewer_filter_snapshot(const crater_snapshot *in, int min_generation, crater_snapshot *out) {
  int64_t kept = 0;
  for (int64_t i = 0; i < in->count; i++)
    if ((in->generation ? in->generation[i] : 0) >= min_generation) kept++;
  crater_snapshot meta = *in;
  crater_snapshot_alloc(out, kept);
  crater_snapshot arrays = *out;
  *out = meta;
  out->count = kept;
  out->id = arrays.id;
  out->parent = arrays.parent;
  out->generation = arrays.generation;
  out->position = arrays.position;
  out->radius = arrays.radius;
  out->velocity = arrays.velocity;
  out->stress = arrays.stress;
  out->criticality = arrays.criticality;
  out->displacement = arrays.displacement;
  int64_t j = 0;
  for (int64_t i = 0; i < in->count; i++) {
    int g = in->generation ? in->generation[i] : 0;
    if (g < min_generation) continue;
    out->id[j] = in->id ? in->id[i] : i;
    out->parent[j] = in->parent ? in->parent[i] : -1;
    out->generation[j] = g;
    memcpy(out->position + 3 * j, in->position + 3 * i, 3 * sizeof(double));
    out->radius[j] = in->radius[i];
    if (in->velocity) memcpy(out->velocity + 3 * j, in->velocity + 3 * i, 3 * sizeof(double));
    out->stress[j] = in->stress ? in->stress[i] : 0.0;
    out->criticality[j] = in->criticality ? in->criticality[i] : 0.0;
    if (in->displacement) memcpy(out->displacement + 3 * j, in->displacement + 3 * i, 3 * sizeof(double));
    j++;
  }
  /* the contacts between kept grains, their indices renumbered (the output owns its arrays) */
  out->contact_count = 0;
  out->contact_id = out->contact_index = NULL;
  out->contact_force = out->contact_normal = out->contact_overlap = NULL;
  int64_t *new_index = crater_alloc(((size_t)in->count + 1) * sizeof *new_index);
  j = 0;
  for (int64_t i = 0; i < in->count; i++)
    new_index[i] = (in->generation ? in->generation[i] : 0) >= min_generation ? j++ : -1;
  int64_t contacts = 0;
  for (int64_t k = 0; k < in->contact_count; k++) {
    int64_t a = in->contact_index[2 * k], b = in->contact_index[2 * k + 1];
    contacts += a >= 0 && b >= 0 && a < in->count && b < in->count && new_index[a] >= 0 && new_index[b] >= 0;
  }
  crater_snapshot_alloc_contacts(out, contacts);
  int64_t c = 0;
  for (int64_t k = 0; k < in->contact_count; k++) {
    int64_t a = in->contact_index[2 * k], b = in->contact_index[2 * k + 1];
    if (!(a >= 0 && b >= 0 && a < in->count && b < in->count && new_index[a] >= 0 && new_index[b] >= 0)) continue;
    out->contact_index[2 * c] = new_index[a], out->contact_index[2 * c + 1] = new_index[b];
    out->contact_id[2 * c] = in->contact_id[2 * k], out->contact_id[2 * c + 1] = in->contact_id[2 * k + 1];
    memcpy(out->contact_force + 3 * c, in->contact_force + 3 * k, 3 * sizeof(double));
    out->contact_normal[c] = in->contact_normal[k];
    out->contact_overlap[c] = in->contact_overlap[k];
    c++;
  }
  free(new_index);
}

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static void normalize3(double a[3]) {
  double n = sqrt(dot3(a, a));
  if (n > 0.0) a[0] /= n, a[1] /= n, a[2] /= n;
}

static void cross3(const double a[3], const double b[3], double out[3]) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

/* nearest t > 0 where the ray o + t d (d unit) meets the sphere, or INFINITY */
static double ray_sphere(const double o[3], const double d[3], const double c[3], double r) {
  double oc[3] = {o[0] - c[0], o[1] - c[1], o[2] - c[2]};
  double b = dot3(oc, d), cc = dot3(oc, oc) - r * r;
  double disc = b * b - cc;
  if (disc < 0.0) return INFINITY;
  double s = sqrt(disc);
  double t = -b - s;
  if (t > 0.0) return t;
  t = -b + s;
  return t > 0.0 ? t : INFINITY;
}

/* nearest t > 0 where the ray meets the solid cylinder (centre c, unit axis a, radius r,
 * height h), or INFINITY */
static double ray_cylinder(const double o[3], const double d[3], const double c[3], const double a[3],
                           double r, double h) {
  double oc[3] = {o[0] - c[0], o[1] - c[1], o[2] - c[2]};
  double oa = dot3(oc, a), da = dot3(d, a);
  double op[3] = {oc[0] - oa * a[0], oc[1] - oa * a[1], oc[2] - oa * a[2]};
  double dp[3] = {d[0] - da * a[0], d[1] - da * a[1], d[2] - da * a[2]};
  double best = INFINITY;
  /* the side */
  double qa = dot3(dp, dp), qb = dot3(op, dp), qc = dot3(op, op) - r * r;
  if (qa > 1e-12) {
    double disc = qb * qb - qa * qc;
    if (disc >= 0.0) {
      double s = sqrt(disc);
      for (int k = 0; k < 2; k++) {
        double t = (-qb + (k ? s : -s)) / qa;
        if (t > 0.0 && fabs(oa + t * da) <= 0.5 * h && t < best) best = t;
      }
    }
  }
  /* the two faces */
  if (fabs(da) > 1e-12)
    for (int k = 0; k < 2; k++) {
      double t = ((k ? 0.5 : -0.5) * h - oa) / da;
      if (!(t > 0.0) || t >= best) continue;
      double p[3] = {op[0] + t * dp[0], op[1] + t * dp[1], op[2] + t * dp[2]};
      if (dot3(p, p) <= r * r) best = t;
    }
  return best;
}

int viewer_pick_particle(const crater_snapshot *snap, const viewer_request *req, double x, double y,
                         crater_draw_list *list, viewer_pick *out, crater_error *err) {
  memset(out, 0, sizeof *out);
  out->index = -1;
  crater_view view = req->view;
  view.aspect = (double)req->width / req->height;
  view.cull = 0; /* only the camera and the cut are needed */
  view.sort = 0;
  if (crater_draw_list_build(snap, &view, list, err) != 0) return -1;

  /* the camera of the renderer's look_at and flipped perspective: row 0 is the top */
  double f[3] = {list->target[0] - list->eye[0], list->target[1] - list->eye[1], list->target[2] - list->eye[2]};
  normalize3(f);
  double up[3] = {list->up[0], list->up[1], list->up[2]};
  if (fabs(dot3(f, up)) > 0.999) up[0] = 0.0, up[1] = 1.0, up[2] = 0.0;
  double s[3], u[3];
  cross3(f, up, s);
  normalize3(s);
  cross3(s, f, u);
  double tan_half = tan(0.5 * list->fov_y * CRATER_PI / 180.0);
  double aspect = (double)req->width / req->height;
  double px = (2.0 * x / req->width - 1.0) * tan_half * aspect;
  double py = (1.0 - 2.0 * y / req->height) * tan_half;
  double d[3];
  for (int k = 0; k < 3; k++) d[k] = f[k] + px * s[k] + py * u[k];
  normalize3(d);
  const double *o = list->eye;

  double best_opaque = INFINITY, best_ghost = INFINITY;
  int64_t opaque = -1, ghost = -1;
  int ghosts_drawn = req->view.show == SHOW_FRAGMENTS;
  for (int64_t i = 0; i < snap->count; i++) {
    const double *p = snap->position + 3 * i;
    if (list->cut && (p[0] - list->cut_point[0]) * list->cut_normal[0] +
                             (p[1] - list->cut_point[1]) * list->cut_normal[1] > 0.0)
      continue;
    double t = ray_sphere(o, d, p, snap->radius[i]);
    if (!isfinite(t)) continue;
    int is_ghost = ghosts_drawn && (snap->generation ? snap->generation[i] : 0) == 0;
    if (is_ghost) {
      if (t < best_ghost) best_ghost = t, ghost = i;
    } else if (t < best_opaque) {
      best_opaque = t, opaque = i;
    }
  }
  double hammer_t = list->hammer ? ray_cylinder(o, d, list->hammer_center, list->hammer_axis,
                                                list->hammer_radius, list->hammer_height)
                                 : INFINITY;
  double t = INFINITY;
  if (opaque >= 0 && best_opaque < hammer_t) {
    out->hit = 1, out->index = opaque, t = best_opaque;
  } else if (isfinite(hammer_t) && hammer_t <= best_opaque) {
    out->hit = 2, t = hammer_t;
  } else if (ghost >= 0) {
    out->hit = 1, out->index = ghost, out->ghost = 1, t = best_ghost;
  }
  if (out->hit) {
    out->distance = t;
    for (int k = 0; k < 3; k++) out->point[k] = o[k] + t * d[k];
  }
  return 0;
}
