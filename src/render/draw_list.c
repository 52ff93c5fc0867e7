/* The CPU half of rendering: snapshot + view -> flat draw list (no GL types).
 *
 * Culling is where the time goes. Drawing every sphere of a 73k bed costs ~245 ms a frame on
 * llvmpipe (measured on 2 cores at 1280x720), and most of those spheres are buried. The drawn spheres fill a
 * coarse occupancy grid (cells one grain diameter wide; a cell is dense when the grain
 * volume centred in it and its 26 neighbours fills 35 % of them; cells the cut plane passes
 * through count as empty, so the cut face is a boundary like the free surface); "thick"
 * cells are dense with dense neighbours all round. A sphere is culled when its line of sight
 * to the eye runs through CULL_DEPTH thick cells right after its own: a tube of dense
 * packing at least a diameter wide and four long hides it. So the spheres along the far
 * wall and the platen go too, not only the deep ones. Culling is off when the eye is inside
 * the grid. That it is invisible is checked in tests/test_render_golden.c by rendering with
 * and without it. */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "render/render.h"
#include "scene/scene.h"

#define PI 3.14159265358979323846
/* occupancy cell edge in largest radii: one grain diameter */
#define CULL_CELL_RADII 2.0
/* a cell is dense when the grains centred in it and its 26 neighbours fill this fraction of
 * their volume (one cell holds about one grain, too few to judge alone) */
#define CULL_SOLID_FRACTION 0.35
/* thick cells needed along a sphere's line of sight (cells = grain diameters) */
#define CULL_DEPTH 4
/* alpha of the faint intact grains of show = fragments */
#define GHOST_ALPHA 16
/* force chains: contacts weaker than this fraction of the colour bar's top are not drawn (the
 * weak network would hide the load path); a link's radius, in radii of its smaller grain,
 * grows from CHAIN_MIN_WIDTH to CHAIN_MAX_WIDTH with the normal force up to the bar's top */
#define CHAIN_MIN_FRACTION 0.15
#define CHAIN_MIN_WIDTH 0.08
#define CHAIN_MAX_WIDTH 0.6

crater_view crater_view_default(void) {
  crater_view v;
  memset(&v, 0, sizeof v);
  v.color = COLOR_GENERATION;
  v.show = SHOW_ALL;
  v.cut = 1;
  v.cut_angle = 0.0;
  v.azimuth = 30.0;
  v.elevation = 15.0;
  v.distance = 6.0;
  v.target_auto = 1;
  v.fov_y = 0.0;
  v.cull = 1;
  v.sort = 1;
  v.overlay = 1;
  return v;
}

crater_view crater_view_from_scene(const crater_scene *scene) {
  crater_view v = crater_view_default();
  v.color = scene->render_color;
  v.show = scene->render_show;
  v.cut = scene->render_cut;
  v.cut_angle = scene->render_cut_angle;
  v.azimuth = scene->render_camera_azimuth;
  v.elevation = scene->render_camera_elevation;
  v.distance = scene->render_camera_distance;
  v.chains = scene->render_chains;
  return v;
}

void crater_draw_list_free(crater_draw_list *list) {
  free(list->spheres);
  free(list->bonds);
  free(list->scratch);
  free(list->grid);
  memset(list, 0, sizeof *list);
}

static void *scratch(void **buffer, size_t *size, size_t bytes) {
  if (bytes > *size) {
    free(*buffer);
    *buffer = crater_alloc(bytes);
    *size = bytes;
  }
  return *buffer;
}

/* the k-th smallest of a[0, n) (reorders a) */
static double select_kth(double *a, size_t n, size_t k) {
  size_t lo = 0, hi = n - 1;
  while (lo < hi) {
    double pivot = a[lo + (hi - lo) / 2];
    size_t i = lo, j = hi;
    while (i <= j) {
      while (a[i] < pivot) i++;
      while (a[j] > pivot) j--;
      if (i <= j) {
        double t = a[i];
        a[i] = a[j];
        a[j] = t;
        i++;
        if (j == 0) break;
        j--;
      }
    }
    if (k <= j) hi = j;
    else if (k >= i) lo = i;
    else return a[k];
  }
  return a[k];
}

/* smallest of 1, 2, 2.5, 5 x 10^k that is >= x, so automatic ranges change in steps and a
 * movie's colour bar does not flicker */
static double nice_ceil(double x) {
  if (!(x > 0.0) || !isfinite(x)) return 1.0;
  double e = floor(log10(x));
  double base = pow(10.0, e);
  double f = x / base;
  static const double steps[] = {1.0, 2.0, 2.5, 5.0, 10.0};
  for (int i = 0; i < 5; i++)
    if (f <= steps[i] * (1.0 + 1e-12)) return steps[i] * base;
  return 10.0 * base;
}

static double particle_value(const crater_snapshot *s, int color, int64_t i) {
  switch (color) {
  case COLOR_STRESS: return s->stress ? s->stress[i] : 0.0;
  case COLOR_CRITICALITY: return s->criticality ? s->criticality[i] : 0.0;
  case COLOR_SPEED: {
    if (!s->velocity) return 0.0;
    const double *v = s->velocity + 3 * i;
    return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  }
  case COLOR_DISPLACEMENT: {
    if (!s->displacement) return 0.0;
    const double *u = s->displacement + 3 * i;
    return sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  }
  default: return 0.0;
  }
}

/* picks the SI prefix that keeps the largest label in [1, 1000) */
static void bar_units(crater_color_bar *bar, const char *base_unit, int allow_milli) {
  double m = fmax(fabs(bar->min), fabs(bar->max));
  static const struct { double scale; const char *prefix; } prefixes[] = {
      {1e-9, "G"}, {1e-6, "M"}, {1e-3, "k"}, {1.0, ""}, {1e3, "m"}};
  int chosen = 3;
  for (int i = 0; i < 5; i++) {
    if (i == 4 && !allow_milli) break;
    if (m * prefixes[i].scale >= 1.0 - 1e-12 || i == 4) {
      chosen = i;
      break;
    }
  }
  if (m <= 0.0) chosen = 3;
  bar->label_scale = prefixes[chosen].scale;
  snprintf(bar->unit, sizeof bar->unit, "%s%s", prefixes[chosen].prefix, base_unit);
}

static void rotate_body_z(const double q_in[4], double axis[3]) {
  double w = q_in[0], x = q_in[1], y = q_in[2], z = q_in[3];
  double n = sqrt(w * w + x * x + y * y + z * z);
  if (!(n > 0.0)) {
    axis[0] = 0.0, axis[1] = 0.0, axis[2] = 1.0;
    return;
  }
  w /= n, x /= n, y /= n, z /= n;
  axis[0] = 2.0 * (x * z + w * y);
  axis[1] = 2.0 * (y * z - w * x);
  axis[2] = 1.0 - 2.0 * (x * x + y * y);
}

static void put_sphere(crater_draw_sphere *d, const crater_snapshot *s, int64_t i,
                       const uint8_t rgb[3], uint8_t alpha) {
  d->center[0] = (float)s->position[3 * i];
  d->center[1] = (float)s->position[3 * i + 1];
  d->center[2] = (float)s->position[3 * i + 2];
  d->radius = (float)s->radius[i];
  d->rgba[0] = rgb[0], d->rgba[1] = rgb[1], d->rgba[2] = rgb[2], d->rgba[3] = alpha;
}

/* marks buried spheres in `buried` (1 = cull); `included` says which spheres are drawn */
static int64_t cull_buried(const crater_snapshot *s, const uint8_t *included, uint8_t *buried,
                           const double eye[3], crater_draw_list *list) {
  const double *cut_n = list->cut_normal, *cut_p = list->cut_point;
  double lo[3] = {DBL_MAX, DBL_MAX, DBL_MAX}, hi[3] = {-DBL_MAX, -DBL_MAX, -DBL_MAX};
  double rmax = 0.0;
  int64_t n_in = 0;
  for (int64_t i = 0; i < s->count; i++) {
    if (!included[i]) continue;
    n_in++;
    for (int k = 0; k < 3; k++) {
      lo[k] = fmin(lo[k], s->position[3 * i + k]);
      hi[k] = fmax(hi[k], s->position[3 * i + k]);
    }
    rmax = fmax(rmax, s->radius[i]);
  }
  if (n_in == 0 || !(rmax > 0.0)) return 0;
  double cell = CULL_CELL_RADII * rmax;
  /* an eye inside the bed could see anything */
  int inside = 1;
  for (int k = 0; k < 3; k++)
    if (eye[k] < lo[k] - cell || eye[k] > hi[k] + cell) inside = 0;
  if (inside) return 0;
  int64_t dim[3];
  for (int k = 0; k < 3; k++) dim[k] = (int64_t)floor((hi[k] - lo[k]) / cell) + 1;
  if (dim[0] < 3 || dim[1] < 3 || dim[2] < 3) return 0; /* nothing can be buried */
  int64_t cells = dim[0] * dim[1] * dim[2];
  if (cells > 64 * 1024 * 1024) return 0;
  /* volume per cell, a blurred copy, then two masks */
  float *volume = scratch(&list->grid, &list->grid_bytes, (size_t)cells * (2 * sizeof(float) + 2));
  float *blurred = volume + cells;
  uint8_t *solid = (uint8_t *)(blurred + cells);
  uint8_t *tmp = solid + cells;
  int64_t stride[3] = {1, dim[0], dim[0] * dim[1]};
  memset(volume, 0, (size_t)cells * sizeof *volume);
#define CELL_OF(i, c)                                                             \
  do {                                                                            \
    for (int k_ = 0; k_ < 3; k_++) {                                              \
      int64_t q_ = (int64_t)floor((s->position[3 * (i) + k_] - lo[k_]) / cell);   \
      c[k_] = q_ < 0 ? 0 : q_ >= dim[k_] ? dim[k_] - 1 : q_;                      \
    }                                                                             \
  } while (0)
  for (int64_t i = 0; i < s->count; i++) {
    if (!included[i]) continue;
    int64_t c[3];
    CELL_OF(i, c);
    double r = s->radius[i];
    volume[(c[2] * dim[1] + c[1]) * dim[0] + c[0]] += (float)(4.0 / 3.0 * PI * r * r * r);
  }
  /* 3 x 3 x 3 box sum, separable; cells beyond the grid hold nothing */
  for (int axis = 0; axis < 3; axis++) {
    for (int64_t c = 0; c < cells; c++) {
      int64_t coord = (c / stride[axis]) % dim[axis];
      float sum = volume[c];
      if (coord > 0) sum += volume[c - stride[axis]];
      if (coord + 1 < dim[axis]) sum += volume[c + stride[axis]];
      blurred[c] = sum;
    }
    memcpy(volume, blurred, (size_t)cells * sizeof *volume);
  }
  float threshold = (float)(CULL_SOLID_FRACTION * 27.0 * cell * cell * cell);
  for (int64_t c = 0; c < cells; c++) solid[c] = volume[c] >= threshold;
  /* a cell the cut plane passes through is half empty however full its far half is */
  if (list->cut) {
    double reach = 0.5 * cell * (fabs(cut_n[0]) + fabs(cut_n[1]) + fabs(cut_n[2]));
    for (int64_t c = 0; c < cells; c++) {
      if (!solid[c]) continue;
      double centre[3] = {lo[0] + (c % dim[0] + 0.5) * cell, lo[1] + ((c / dim[0]) % dim[1] + 0.5) * cell,
                          lo[2] + (c / (dim[0] * dim[1]) + 0.5) * cell};
      double dist = (centre[0] - cut_p[0]) * cut_n[0] + (centre[1] - cut_p[1]) * cut_n[1] +
                    (centre[2] - cut_p[2]) * cut_n[2];
      if (dist > -reach) solid[c] = 0;
    }
  }
  /* erode by one cell along each axis in turn (a separable min filter; cells beyond the
   * grid count as empty): a "thick" cell is dense and so are its 26 neighbours */
  for (int axis = 0; axis < 3; axis++) {
    for (int64_t c = 0; c < cells; c++) {
      int64_t coord = (c / stride[axis]) % dim[axis];
      uint8_t v = solid[c];
      if (v && (coord == 0 || !solid[c - stride[axis]])) v = 0;
      if (v && (coord + 1 == dim[axis] || !solid[c + stride[axis]])) v = 0;
      tmp[c] = v;
    }
    memcpy(solid, tmp, (size_t)cells);
  }
  /* A sphere is hidden when the first CULL_DEPTH cells of its line of sight to the eye (after
   * its own cell) are all thick: a tube at least a grain diameter wide of dense packing,
   * CULL_DEPTH diameters long, then stands between it and the camera. Sampled every half
   * cell. */
  int64_t culled = 0;
  for (int64_t i = 0; i < s->count; i++) {
    if (!included[i]) continue;
    const double *p = s->position + 3 * i;
    double dir[3] = {eye[0] - p[0], eye[1] - p[1], eye[2] - p[2]};
    double len = sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
    if (!(len > (CULL_DEPTH + 2) * cell)) continue;
    int hidden = 1;
    for (int step = 2; step <= 2 * (CULL_DEPTH + 1) && hidden; step++) {
      double t = 0.5 * step * cell / len;
      int64_t c[3];
      for (int k = 0; k < 3; k++) {
        double q = floor((p[k] + t * dir[k] - lo[k]) / cell);
        if (q < 0 || q >= (double)dim[k]) {
          hidden = 0;
          break;
        }
        c[k] = (int64_t)q;
      }
      if (hidden && !solid[(c[2] * dim[1] + c[1]) * dim[0] + c[0]]) hidden = 0;
    }
    if (hidden) {
      buried[i] = 1;
      culled++;
    }
  }
#undef CELL_OF
  return culled;
}

/* Fits the bed's cylinder (radius r, height h, on the container axis; only its far half with
 * the cut on) in the frame: returns the vertical field of view, and when `recentre` is set
 * first slides the eye and target along the camera's up vector (the view direction does not
 * change) so that the bed sits in the middle of the frame, a little low. */
static double fit_view(crater_draw_list *l, double r, double h, double aspect, int recentre) {
  if (!(r > 0.0) || !(h > 0.0)) return 40.0;
  double f[3], len = 0.0;
  for (int k = 0; k < 3; k++) f[k] = l->target[k] - l->eye[k], len += f[k] * f[k];
  len = sqrt(len);
  for (int k = 0; k < 3; k++) f[k] /= len;
  /* right = f x z, up = right x f */
  double right[3] = {f[1], -f[0], 0.0};
  double rl = hypot(right[0], right[1]);
  if (rl < 1e-9) right[0] = 1.0, right[1] = 0.0, rl = 1.0;
  right[0] /= rl, right[1] /= rl;
  double up[3] = {right[1] * f[2] - right[2] * f[1], right[2] * f[0] - right[0] * f[2],
                  right[0] * f[1] - right[1] * f[0]};
  double tan_lo = 0.0, tan_hi = 0.0, tan_h = 0.0;
  for (int pass = 0; pass < (recentre ? 3 : 1); pass++) {
    tan_lo = 1e300, tan_hi = -1e300, tan_h = 0.0;
    for (int ring = 0; ring < 2; ring++)
      for (int i = 0; i < 32; i++) {
        double a = 2.0 * PI * i / 32.0;
        double wx = l->container_center[0] + r * cos(a), wy = l->container_center[1] + r * sin(a);
        /* with the cut on, only the far half is drawn: fit that (the cut line's ends included) */
        if (l->cut && (wx - l->cut_point[0]) * l->cut_normal[0] + (wy - l->cut_point[1]) * l->cut_normal[1] > 1e-9 * r) {
          double side = (wx - l->cut_point[0]) * -l->cut_normal[1] + (wy - l->cut_point[1]) * l->cut_normal[0];
          wx = l->cut_point[0] + (side >= 0 ? 1.0 : -1.0) * r * -l->cut_normal[1];
          wy = l->cut_point[1] + (side >= 0 ? 1.0 : -1.0) * r * l->cut_normal[0];
        }
        double p[3] = {wx - l->eye[0], wy - l->eye[1], ring * h - l->eye[2]};
        double depth = p[0] * f[0] + p[1] * f[1] + p[2] * f[2];
        if (depth <= 1e-6) return 60.0; /* the eye is inside: a wide view */
        double x = p[0] * right[0] + p[1] * right[1] + p[2] * right[2];
        double y = p[0] * up[0] + p[1] * up[1] + p[2] * up[2];
        tan_lo = fmin(tan_lo, y / depth);
        tan_hi = fmax(tan_hi, y / depth);
        tan_h = fmax(tan_h, fabs(x) / depth);
      }
    if (recentre && pass < 2) {
      double shift = 0.5 * (tan_lo + tan_hi) * len;
      for (int k = 0; k < 3; k++) l->eye[k] += shift * up[k], l->target[k] += shift * up[k];
    }
  }
  double tan_v = fmax(fabs(tan_lo), fabs(tan_hi));
  double t = fmax(tan_v, tan_h / aspect) * 1.28;
  /* and a little below the middle, clear of the overlay's panels in the top corners */
  if (recentre) {
    double shift = 0.12 * t * len;
    for (int k = 0; k < 3; k++) l->eye[k] += shift * up[k], l->target[k] += shift * up[k];
  }
  double fov = 2.0 * atan(t) * 180.0 / PI;
  return fov < 1.0 ? 1.0 : fov > 120.0 ? 120.0 : fov;
}

static void reserve_spheres(crater_draw_list *list, int64_t n) {
  if (n > list->capacity) {
    int64_t cap = list->capacity ? list->capacity : 1024;
    while (cap < n) cap *= 2;
    list->spheres = crater_realloc(list->spheres, (size_t)cap * sizeof *list->spheres);
    list->capacity = cap;
  }
}

/* Opaque spheres front to back: with the impostors' conservative depth, llvmpipe tests depth
 * before shading, so spheres drawn behind nearer ones cost almost nothing. A stable counting
 * sort on the distance from the eye (the draw list stays deterministic). */
#define SORT_BUCKETS 4096
static void sort_front_to_back(crater_draw_list *l, int64_t first, int64_t count) {
  if (count < 2) return;
  double dmin = 1e300, dmax = -1e300;
  size_t dist_bytes = ((size_t)count * sizeof(float) + 15) & ~(size_t)15;
  char *buffer = scratch(&l->grid, &l->grid_bytes, dist_bytes + (size_t)count * sizeof(crater_draw_sphere));
  float *dist = (float *)buffer;
  crater_draw_sphere *sorted = (crater_draw_sphere *)(buffer + dist_bytes);
  for (int64_t i = 0; i < count; i++) {
    const crater_draw_sphere *s = &l->spheres[first + i];
    double dx = s->center[0] - l->eye[0], dy = s->center[1] - l->eye[1], dz = s->center[2] - l->eye[2];
    double d = sqrt(dx * dx + dy * dy + dz * dz) - s->radius;
    dist[i] = (float)d;
    dmin = fmin(dmin, dist[i]);
    dmax = fmax(dmax, dist[i]);
  }
  double scale = dmax > dmin ? (SORT_BUCKETS - 1) / (dmax - dmin) : 0.0;
  int64_t start[SORT_BUCKETS + 1];
  memset(start, 0, sizeof start);
#define BUCKET(i) (int)fmin(SORT_BUCKETS - 1, fmax(0.0, ((double)dist[i] - dmin) * scale))
  for (int64_t i = 0; i < count; i++) start[1 + BUCKET(i)]++;
  for (int b = 0; b < SORT_BUCKETS; b++) start[b + 1] += start[b];
  for (int64_t i = 0; i < count; i++) sorted[start[BUCKET(i)]++] = l->spheres[first + i];
#undef BUCKET
  memcpy(l->spheres + first, sorted, (size_t)count * sizeof *sorted);
}

/* A contact is drawn when neither of its grains is cut away. */
static int chain_drawn(const crater_snapshot *s, const uint8_t *included, int64_t k) {
  int64_t a = s->contact_index[2 * k], b = s->contact_index[2 * k + 1];
  return a >= 0 && b >= 0 && a < s->count && b < s->count && included[a] && included[b];
}

/* The colour bar of the force chains: normal force, 0 to the 99th percentile of the drawn
 * contacts (rounded up), or the view's range. */
static void chain_bar(const crater_snapshot *s, const crater_view *view, const uint8_t *included,
                      crater_color_bar *bar) {
  size_t nc = (size_t)(s->contact_count > 0 ? s->contact_count : 0);
  double *values = crater_alloc((nc + 1) * sizeof *values);
  size_t nv = 0;
  for (int64_t k = 0; k < s->contact_count; k++)
    if (chain_drawn(s, included, k)) values[nv++] = isfinite(s->contact_normal[k]) ? s->contact_normal[k] : 0.0;
  bar->kind = CRATER_BAR_CONTINUOUS;
  bar->map = CRATER_MAP_INFERNO;
  bar->map_low = 0.1;
  bar->map_high = 0.82;
  if (view->range_max > view->range_min) {
    bar->min = view->range_min;
    bar->max = view->range_max;
  } else {
    double p99 = nv ? select_kth(values, nv, (size_t)floor(0.99 * (double)(nv - 1))) : 0.0;
    bar->min = 0.0;
    bar->max = nice_ceil(p99);
  }
  free(values);
  snprintf(bar->title, sizeof bar->title, "contact normal force");
  bar_units(bar, "N", 0);
}

/* One cylinder per drawn contact of at least CHAIN_MIN_FRACTION of the bar's top, from centre
 * to centre, width and colour by normal force. */
static void put_chains(const crater_snapshot *s, const uint8_t *included, uint8_t lut[256][3], crater_draw_list *out) {
  const crater_color_bar *bar = &out->bar;
  double span = bar->max - bar->min;
  if (s->contact_count > out->bond_capacity) {
    out->bond_capacity = s->contact_count;
    out->bonds = realloc(out->bonds, (size_t)out->bond_capacity * sizeof *out->bonds);
    if (!out->bonds) abort();
  }
  for (int64_t k = 0; k < s->contact_count; k++) {
    if (!chain_drawn(s, included, k)) continue;
    double fn = s->contact_normal[k];
    double t = span > 0.0 ? (fn - bar->min) / span : 0.0;
    if (!(t >= CHAIN_MIN_FRACTION)) {
      out->contacts_faint++;
      continue;
    }
    if (t > 1.0) t = 1.0;
    int64_t a = s->contact_index[2 * k], b = s->contact_index[2 * k + 1];
    crater_draw_bond *d = &out->bonds[out->bond_count++];
    for (int c = 0; c < 3; c++) d->start[c] = (float)s->position[3 * a + c], d->end[c] = (float)s->position[3 * b + c];
    double r_small = fmin(s->radius[a], s->radius[b]);
    d->radius = (float)(r_small * (CHAIN_MIN_WIDTH + (CHAIN_MAX_WIDTH - CHAIN_MIN_WIDTH) * t));
    memcpy(d->rgba, lut[(int)lround(t * 255.0)], 3);
    d->rgba[3] = 255;
  }
}

int crater_draw_list_build(const crater_snapshot *s, const crater_view *view,
                           crater_draw_list *out, crater_error *err) {
  if (!s || !view || !out) return crater_fail(err, 2, "render: NULL snapshot, view or list");
  if (s->count < 0) return crater_fail(err, 2, "render: negative particle count %lld", (long long)s->count);
  if (s->count > 0 && (!s->position || !s->radius))
    return crater_fail(err, 2, "render: snapshot has particles but no positions or radii");
  if (view->color < COLOR_GENERATION || view->color > COLOR_DISPLACEMENT)
    return crater_fail(err, 2, "render: unknown colour mode %d", view->color);
  if (!(view->distance > 0.0) || !(view->fov_y >= 0.0 && view->fov_y < 180.0))
    return crater_fail(err, 2, "render: camera distance must be > 0 and fov in (0, 180) degrees");
  for (int64_t i = 0; i < s->count; i++) {
    const double *p = s->position + 3 * i;
    if (!isfinite(p[0]) || !isfinite(p[1]) || !isfinite(p[2]) || !(s->radius[i] > 0.0) ||
        !isfinite(s->radius[i]))
      return crater_fail(err, 2, "render: particle %lld (id %lld) has a non-finite position or a "
                                 "radius that is not > 0",
                         (long long)i, s->id ? (long long)s->id[i] : (long long)i);
  }

  out->count = out->opaque_count = 0;
  out->particles = s->count;
  out->cut_away = out->ghosts = out->culled = 0;

  /* camera: target the middle of the bed on the hammer axis. The bed's top is the 98th
   * percentile of the grains' tops, so grains thrown up by an impact do not move the camera. */
  double container_r = 0.5 * s->container_diameter;
  double bed_height = 0.0;
  if (s->count > 0) {
    double *tops = scratch(&out->scratch, &out->scratch_bytes, (size_t)s->count * sizeof(double));
    for (int64_t i = 0; i < s->count; i++) tops[i] = s->position[3 * i + 2] + s->radius[i];
    bed_height = fmax(0.0, select_kth(tops, (size_t)s->count, (size_t)floor(0.98 * (double)(s->count - 1))));
  }
  if (s->container_height > 0.0) bed_height = fmin(bed_height, s->container_height);
  if (view->target_auto) {
    out->target[0] = s->hammer_axis_xy[0];
    out->target[1] = s->hammer_axis_xy[1];
    out->target[2] = 0.5 * bed_height;
  } else {
    memcpy(out->target, view->target, sizeof out->target);
  }
  double az = view->azimuth * PI / 180.0, el = view->elevation * PI / 180.0;
  out->eye[0] = out->target[0] + view->distance * cos(el) * sin(az);
  out->eye[1] = out->target[1] - view->distance * cos(el) * cos(az);
  out->eye[2] = out->target[2] + view->distance * sin(el);
  out->up[0] = 0.0, out->up[1] = 0.0, out->up[2] = 1.0;
  out->container_center[0] = 0.0, out->container_center[1] = 0.0;
  out->cut = view->cut;
  double cut_az = az + view->cut_angle * PI / 180.0;
  out->cut_normal[0] = sin(cut_az);
  out->cut_normal[1] = -cos(cut_az);
  out->cut_normal[2] = 0.0;
  out->cut_point[0] = s->hammer_axis_xy[0];
  out->cut_point[1] = s->hammer_axis_xy[1];
  out->cut_point[2] = 0.0;
  out->fov_y = view->fov_y > 0.0 ? view->fov_y
                                 : fit_view(out, container_r, bed_height + 1.5 * s->hammer_height,
                                            view->aspect > 0.0 ? view->aspect : 16.0 / 9.0, view->target_auto);

  /* the cut plane (set above) passes through the hammer axis and faces the camera, turned
   * by cut_angle */

  /* which spheres are drawn, and how */
  size_t n = (size_t)s->count;
  size_t flags_bytes = (2 * n + 7) & ~(size_t)7;
  uint8_t *included = scratch(&out->scratch, &out->scratch_bytes, flags_bytes + n * sizeof(double));
  memset(included, 0, 2 * n);
  for (int64_t i = 0; i < s->count; i++) {
    const double *p = s->position + 3 * i;
    if (view->cut && (p[0] - out->cut_point[0]) * out->cut_normal[0] +
                             (p[1] - out->cut_point[1]) * out->cut_normal[1] > 0.0) {
      out->cut_away++;
      continue;
    }
    included[i] = 1;
  }

  /* colour range from the drawn spheres: 0 to the 99th percentile, rounded up */
  crater_color_bar *bar = &out->bar;
  memset(bar, 0, sizeof *bar);
  if (view->chains) {
    chain_bar(s, view, included, bar);
  } else if (view->color == COLOR_GENERATION) {
    bar->kind = CRATER_BAR_CATEGORIES;
    int max_gen = 0;
    for (int64_t i = 0; i < s->count; i++) {
      int g = s->generation ? s->generation[i] : 0;
      if (g > max_gen) max_gen = g;
    }
    bar->categories = max_gen + 1 < CRATER_BAR_MAX_CATEGORIES ? max_gen + 1 : CRATER_BAR_MAX_CATEGORIES;
    for (int c = 0; c < bar->categories; c++) {
      uint8_t rgb[3];
      crater_generation_color(c, rgb);
      memcpy(bar->category_rgba[c], rgb, 3);
      bar->category_rgba[c][3] = 255;
      if (c == 0) snprintf(bar->category_name[c], sizeof bar->category_name[c], "original");
      else if (c == CRATER_BAR_MAX_CATEGORIES - 1 && max_gen > c)
        snprintf(bar->category_name[c], sizeof bar->category_name[c], "generation %d+", c);
      else snprintf(bar->category_name[c], sizeof bar->category_name[c], "generation %d", c);
    }
    for (int64_t i = 0; i < s->count; i++) {
      int g = s->generation ? s->generation[i] : 0;
      if (g < 0) g = 0;
      if (g >= bar->categories) g = bar->categories - 1;
      bar->category_count[g]++;
    }
    snprintf(bar->title, sizeof bar->title, "breakage generation");
  } else {
    bar->kind = CRATER_BAR_CONTINUOUS;
    double *values = (double *)((char *)out->scratch + flags_bytes);
    size_t nv = 0;
    for (int64_t i = 0; i < s->count; i++)
      if (included[i]) {
        double v = particle_value(s, view->color, i);
        values[nv++] = isfinite(v) ? v : 0.0;
      }
    if (view->range_max > view->range_min) {
      bar->min = view->range_min;
      bar->max = view->range_max;
    } else if (view->color == COLOR_CRITICALITY) {
      bar->min = 0.0;
      bar->max = 1.0; /* 1 = about to break */
    } else {
      double p99 = nv ? select_kth(values, nv, (size_t)floor(0.99 * (double)(nv - 1))) : 0.0;
      bar->min = 0.0;
      bar->max = nice_ceil(p99);
    }
    switch (view->color) {
    case COLOR_STRESS:
      bar->map = CRATER_MAP_VIRIDIS;
      snprintf(bar->title, sizeof bar->title, "mean stress p");
      bar_units(bar, "Pa", 0);
      break;
    case COLOR_CRITICALITY:
      bar->map = CRATER_MAP_INFERNO;
      bar->map_low = 0.15;
      snprintf(bar->title, sizeof bar->title, "criticality F/F_lim");
      bar->label_scale = 1.0;
      bar->unit[0] = '\0';
      break;
    case COLOR_SPEED:
      bar->map = CRATER_MAP_INFERNO;
      bar->map_low = 0.15;
      snprintf(bar->title, sizeof bar->title, "speed |v|");
      bar_units(bar, "m/s", 1);
      break;
    default:
      bar->map = CRATER_MAP_CIVIDIS;
      snprintf(bar->title, sizeof bar->title, "displacement |u|");
      bar_units(bar, "m", 1);
      break;
    }
  }

  /* show = fragments: fragments opaque, intact grains faint (and only the outer shell of
   * them, after culling, so the fragments inside stay visible) */
  uint8_t *buried = included + n;
  if (view->cull) out->culled = cull_buried(s, included, buried, out->eye, out);
  int fragments_only = view->show == SHOW_FRAGMENTS;

  uint8_t lut[256][3];
  if (bar->kind == CRATER_BAR_CONTINUOUS)
    for (int k = 0; k < 256; k++) {
      double top = bar->map_high > 0.0 ? bar->map_high : 1.0;
      crater_colormap(bar->map, bar->map_low + (top - bar->map_low) * k / 255.0, lut[k]);
    }
  double span = bar->max - bar->min;

  reserve_spheres(out, s->count);
  int64_t ghosts = 0;
  for (int pass = 0; pass < 2; pass++) {
    for (int64_t i = 0; i < s->count; i++) {
      if (!included[i]) continue;
      int g = s->generation ? s->generation[i] : 0;
      int ghost = view->chains || (fragments_only && g == 0);
      if (ghost != pass) continue;
      if (buried[i] && !(fragments_only && !ghost)) continue; /* fragments are never culled */
      uint8_t rgb[3];
      if (ghost) {
        rgb[0] = 150, rgb[1] = 146, rgb[2] = 138;
      } else if (bar->kind == CRATER_BAR_CATEGORIES) {
        crater_generation_color(g, rgb);
      } else {
        double t = span > 0.0 ? (particle_value(s, view->color, i) - bar->min) / span : 0.0;
        if (!(t > 0.0)) t = 0.0;
        if (t > 1.0) t = 1.0;
        memcpy(rgb, lut[(int)lround(t * 255.0)], 3);
      }
      put_sphere(&out->spheres[out->count++], s, i, rgb, ghost ? GHOST_ALPHA : 255);
      if (ghost) ghosts++;
    }
    if (pass == 0) out->opaque_count = out->count;
  }
  /* culled counts only spheres that culling removed from the list */
  if (fragments_only) {
    int64_t culled = 0;
    for (int64_t i = 0; i < s->count; i++)
      if (included[i] && buried[i] && (s->generation ? s->generation[i] : 0) == 0) culled++;
    out->culled = culled;
  }
  out->ghosts = ghosts;
  if (view->sort) sort_front_to_back(out, 0, out->opaque_count);
  out->bond_count = out->contacts_faint = 0;
  if (view->chains) put_chains(s, included, lut, out);

  /* hammer */
  out->hammer = s->hammer_present && s->hammer_diameter > 0.0 && s->hammer_height > 0.0;
  memcpy(out->hammer_center, s->hammer_center, sizeof out->hammer_center);
  rotate_body_z(s->hammer_quat, out->hammer_axis);
  out->hammer_radius = 0.5 * s->hammer_diameter;
  out->hammer_height = s->hammer_height;
  out->hammer_rim = fmax(0.0, fmin(s->hammer_rim, fmin(out->hammer_radius, 0.5 * out->hammer_height)));
  out->hammer_rgba[0] = 96, out->hammer_rgba[1] = 104, out->hammer_rgba[2] = 116, out->hammer_rgba[3] = 255;

  out->container_radius = container_r;
  out->container_height = s->container_height;

  /* near and far planes around everything drawn */
  double dir[3], len = 0.0;
  for (int k = 0; k < 3; k++) dir[k] = out->target[k] - out->eye[k], len += dir[k] * dir[k];
  len = sqrt(len);
  for (int k = 0; k < 3; k++) dir[k] /= len;
  double dmin = DBL_MAX, dmax = -DBL_MAX;
#define EXTEND(x, y, z, r)                                                                  \
  do {                                                                                      \
    double d_ = ((x) - out->eye[0]) * dir[0] + ((y) - out->eye[1]) * dir[1] + ((z) - out->eye[2]) * dir[2]; \
    dmin = fmin(dmin, d_ - (r));                                                            \
    dmax = fmax(dmax, d_ + (r));                                                            \
  } while (0)
  for (int64_t i = 0; i < out->count; i++) {
    const crater_draw_sphere *d = &out->spheres[i];
    EXTEND(d->center[0], d->center[1], d->center[2], d->radius);
  }
  for (int64_t k = 0; k < out->bond_count; k++) {
    const crater_draw_bond *b = &out->bonds[k];
    EXTEND(b->start[0], b->start[1], b->start[2], b->radius);
    EXTEND(b->end[0], b->end[1], b->end[2], b->radius);
  }
  if (container_r > 0.0) {
    double cr = sqrt(container_r * container_r + 0.25 * s->container_height * s->container_height);
    EXTEND(0.0, 0.0, 0.5 * s->container_height, cr + 0.05 * container_r);
  }
  if (out->hammer)
    EXTEND(out->hammer_center[0], out->hammer_center[1], out->hammer_center[2],
           hypot(out->hammer_radius, 0.5 * out->hammer_height));
#undef EXTEND
  if (dmax < dmin) dmin = 0.1, dmax = 10.0;
  out->z_far = dmax * 1.01 + 1e-3;
  out->z_near = fmax(dmin * 0.99, out->z_far * 1e-4);

  out->time = s->time;
  out->drop_height = s->drop_height;
  out->crater_depth = s->crater_depth;
  out->br = s->br;
  out->blow = s->blow;
  out->blows = s->blows;
  out->n_fragments = s->n_fragments;
  out->overlay = view->overlay;
  return 0;
}
