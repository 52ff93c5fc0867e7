/* The CPU half of the renderer, without a GL context: what gets drawn (cut, show =
 * fragments, culling), with which colour and radius, the colour maps' endpoints, the colour
 * bar ranges, and errors. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "render/render.h"
#include "scene/scene.h"

/* a handful of particles on the x axis and the y axis around a hammer on the z axis */
static void small_snapshot(crater_snapshot *s) {
  memset(s, 0, sizeof *s);
  crater_snapshot_alloc(s, 6);
  s->container_diameter = 2.0;
  s->container_height = 2.0;
  s->hammer_present = 1;
  s->hammer_diameter = 0.5;
  s->hammer_height = 0.2;
  s->hammer_center[2] = 1.0;
  s->hammer_quat[0] = 1.0;
  /* camera at azimuth 0 sits on -y: the near side is y < 0 */
  const double pos[6][3] = {{0.0, -0.5, 0.3}, {0.0, 0.5, 0.3}, {-0.5, 0.2, 0.3},
                            {0.5, 0.2, 0.3},  {0.0, -0.1, 0.6}, {0.0, 0.1, 0.6}};
  for (int i = 0; i < 6; i++) {
    memcpy(s->position + 3 * i, pos[i], sizeof pos[i]);
    s->radius[i] = 0.05 + 0.01 * i;
    s->id[i] = 100 + i;
    s->parent[i] = -1;
    s->generation[i] = i % 3;          /* 0, 1, 2, 0, 1, 2 */
    s->stress[i] = 1000.0 * i;         /* 0 .. 5 kPa */
    s->criticality[i] = 0.25 * i;      /* 0 .. 1.25 */
    s->velocity[3 * i + 2] = -(double)i;
  }
  s->n_fragments = 4;
}

static int find_sphere(const crater_draw_list *l, const double p[3]) {
  for (int64_t k = 0; k < l->count; k++)
    if (fabs(l->spheres[k].center[0] - p[0]) < 1e-6 && fabs(l->spheres[k].center[1] - p[1]) < 1e-6 &&
        fabs(l->spheres[k].center[2] - p[2]) < 1e-6)
      return (int)k;
  return -1;
}

static void test_cut_and_colours(void) {
  crater_snapshot s;
  small_snapshot(&s);
  crater_view v = crater_view_default();
  v.azimuth = 0.0;
  v.cull = 0;
  crater_draw_list l = {0};
  crater_error err = {0};
  CHECK(crater_draw_list_build(&s, &v, &l, &err) == 0);
  /* the cut plane faces the camera (normal -y) through the hammer axis */
  CHECK_NEAR(l.cut_normal[0], 0.0, 1e-12);
  CHECK_NEAR(l.cut_normal[1], -1.0, 1e-12);
  CHECK(l.eye[1] < 0.0);
  CHECK(l.cut_away == 2);   /* particles 0 and 4 are at y < 0 */
  CHECK(l.count == 4);
  CHECK(l.opaque_count == 4);
  CHECK(find_sphere(&l, s.position + 0) < 0);
  CHECK(find_sphere(&l, s.position + 12) < 0);
  int k = find_sphere(&l, s.position + 3);
  CHECK(k >= 0);
  if (k >= 0) {
    CHECK_NEAR(l.spheres[k].radius, s.radius[1], 1e-7);
    uint8_t rgb[3];
    crater_generation_color(1, rgb);
    CHECK(memcmp(l.spheres[k].rgba, rgb, 3) == 0);
    CHECK(l.spheres[k].rgba[3] == 255);
  }
  /* originals are the muted sand, fragments Okabe-Ito vermillion and blue */
  uint8_t g0[3], g1[3], g2[3];
  crater_generation_color(0, g0);
  crater_generation_color(1, g1);
  crater_generation_color(2, g2);
  CHECK(g1[0] == 0xd5 && g1[1] == 0x5e && g1[2] == 0x00);
  CHECK(g2[0] == 0x00 && g2[1] == 0x72 && g2[2] == 0xb2);
  CHECK(abs(g0[0] - g0[2]) < 48); /* low saturation */
  /* the legend counts every particle of the snapshot by generation */
  CHECK(l.bar.kind == CRATER_BAR_CATEGORIES);
  CHECK(l.bar.categories == 3);
  CHECK(l.bar.category_count[0] == 2 && l.bar.category_count[1] == 2 && l.bar.category_count[2] == 2);
  CHECK_STR_CONTAINS(l.bar.category_name[0], "original");
  /* hammer and container come through */
  CHECK(l.hammer == 1);
  CHECK_NEAR(l.hammer_radius, 0.25, 1e-12);
  CHECK_NEAR(l.hammer_axis[2], 1.0, 1e-12);
  CHECK_NEAR(l.container_radius, 1.0, 1e-12);
  CHECK(l.z_near > 0.0 && l.z_far > l.z_near);
  CHECK(l.fov_y > 5.0 && l.fov_y < 90.0);

  /* cut off: everything; cut turned by 180 degrees: the other half */
  v.cut = 0;
  CHECK(crater_draw_list_build(&s, &v, &l, &err) == 0);
  CHECK(l.count == 6 && l.cut_away == 0);
  v.cut = 1;
  v.cut_angle = 180.0;
  CHECK(crater_draw_list_build(&s, &v, &l, &err) == 0);
  CHECK(l.cut_away == 4);
  CHECK(find_sphere(&l, s.position + 0) >= 0);
  CHECK(find_sphere(&l, s.position + 12) >= 0);
  /* cut_angle 90 with the camera at azimuth 0: the plane x = 0 facing +x */
  v.cut_angle = 90.0;
  CHECK(crater_draw_list_build(&s, &v, &l, &err) == 0);
  CHECK_NEAR(l.cut_normal[0], 1.0, 1e-12);
  CHECK(find_sphere(&l, s.position + 9) < 0); /* x = +0.5 is cut away */
  CHECK(find_sphere(&l, s.position + 6) >= 0);

  /* show = fragments: fragments opaque first, intact grains faint after them */
  v.cut = 0;
  v.cut_angle = 0.0;
  v.show = SHOW_FRAGMENTS;
  CHECK(crater_draw_list_build(&s, &v, &l, &err) == 0);
  CHECK(l.count == 6);
  CHECK(l.opaque_count == 4);
  CHECK(l.ghosts == 2);
  for (int64_t i = 0; i < l.count; i++) {
    if (i < l.opaque_count) CHECK(l.spheres[i].rgba[3] == 255);
    else CHECK(l.spheres[i].rgba[3] < 80);
  }
  CHECK(find_sphere(&l, s.position + 0) >= l.opaque_count);
  crater_draw_list_free(&l);
  crater_snapshot_free(&s);
}

static void test_continuous_modes(void) {
  crater_snapshot s;
  small_snapshot(&s);
  crater_view v = crater_view_default();
  v.cut = 0;
  v.cull = 0;
  crater_draw_list l = {0};
  crater_error err = {0};
  uint8_t lo[3], hi[3];

  /* stress: 0 to the 99th percentile rounded up (5000 Pa), labelled in kPa */
  v.color = COLOR_STRESS;
  CHECK(crater_draw_list_build(&s, &v, &l, &err) == 0);
  CHECK(l.bar.kind == CRATER_BAR_CONTINUOUS);
  CHECK(l.bar.map == CRATER_MAP_VIRIDIS);
  CHECK_NEAR(l.bar.min, 0.0, 0.0);
  CHECK_NEAR(l.bar.max, 5000.0, 1e-9);
  CHECK_STR_CONTAINS(l.bar.unit, "kPa");
  CHECK_NEAR(l.bar.label_scale, 1e-3, 1e-15);
  crater_colormap(CRATER_MAP_VIRIDIS, 0.0, lo);
  crater_colormap(CRATER_MAP_VIRIDIS, 1.0, hi);
  int k0 = find_sphere(&l, s.position + 0), k5 = find_sphere(&l, s.position + 15);
  CHECK(k0 >= 0 && k5 >= 0);
  if (k0 >= 0 && k5 >= 0) {
    CHECK(memcmp(l.spheres[k0].rgba, lo, 3) == 0);
    CHECK(memcmp(l.spheres[k5].rgba, hi, 3) == 0);
  }
  /* an explicit range wins and clamps */
  v.range_min = 0.0;
  v.range_max = 2000.0;
  CHECK(crater_draw_list_build(&s, &v, &l, &err) == 0);
  CHECK_NEAR(l.bar.max, 2000.0, 0.0);
  k0 = find_sphere(&l, s.position + 9);
  CHECK(k0 >= 0);
  if (k0 >= 0) CHECK(memcmp(l.spheres[k0].rgba, hi, 3) == 0);
  v.range_min = v.range_max = 0.0;

  /* criticality: a fixed 0..1 (1 = about to break) on inferno from above black; 1.25
   * clamps to the top */
  v.color = COLOR_CRITICALITY;
  CHECK(crater_draw_list_build(&s, &v, &l, &err) == 0);
  CHECK(l.bar.map == CRATER_MAP_INFERNO);
  CHECK_NEAR(l.bar.max, 1.0, 0.0);
  CHECK(l.bar.map_low > 0.0 && l.bar.map_low < 0.3);
  crater_colormap(CRATER_MAP_INFERNO, 1.0, hi);
  crater_colormap(CRATER_MAP_INFERNO, l.bar.map_low, lo);
  k5 = find_sphere(&l, s.position + 15);
  CHECK(k5 >= 0); /* drawn: a missing sphere fails here, not silently below */
  if (k5 >= 0) CHECK(memcmp(l.spheres[k5].rgba, hi, 3) == 0);
  k0 = find_sphere(&l, s.position + 0);
  CHECK(k0 >= 0);
  if (k0 >= 0) CHECK(memcmp(l.spheres[k0].rgba, lo, 3) == 0);

  /* speed: |v| up to 5 m/s */
  v.color = COLOR_SPEED;
  CHECK(crater_draw_list_build(&s, &v, &l, &err) == 0);
  CHECK_NEAR(l.bar.max, 5.0, 1e-12);
  CHECK_STR_CONTAINS(l.bar.unit, "m/s");
  /* displacement: all zero -> a unit range, no NaN */
  v.color = COLOR_DISPLACEMENT;
  CHECK(crater_draw_list_build(&s, &v, &l, &err) == 0);
  CHECK(l.bar.max > l.bar.min);
  CHECK(l.bar.map == CRATER_MAP_CIVIDIS);
  crater_draw_list_free(&l);
  crater_snapshot_free(&s);
}

static double lightness(const uint8_t rgb[3]) {
  double c[3];
  for (int k = 0; k < 3; k++) {
    double v = rgb[k] / 255.0;
    c[k] = v <= 0.04045 ? v / 12.92 : pow((v + 0.055) / 1.055, 2.4);
  }
  double y = 0.2126729 * c[0] + 0.7151522 * c[1] + 0.0721750 * c[2];
  return y > 216.0 / 24389.0 ? 116.0 * cbrt(y) - 16.0 : y * 24389.0 / 27.0;
}

static void test_colormaps(void) {
  uint8_t c[3];
  crater_colormap(CRATER_MAP_VIRIDIS, 0.0, c);
  CHECK(c[0] == 0x44 && c[1] == 0x01 && c[2] == 0x54);
  crater_colormap(CRATER_MAP_VIRIDIS, 1.0, c);
  CHECK(c[0] == 0xfd && c[1] == 0xe7 && c[2] == 0x25);
  crater_colormap(CRATER_MAP_INFERNO, 0.0, c);
  CHECK(c[0] == 0x00 && c[1] == 0x00 && c[2] == 0x04);
  crater_colormap(CRATER_MAP_INFERNO, 1.0, c);
  CHECK(c[0] == 0xfc && c[1] == 0xff && c[2] == 0xa4);
  crater_colormap(CRATER_MAP_CIVIDIS, 0.0, c);
  CHECK(c[0] == 0x00 && c[1] == 0x20 && c[2] == 0x4d);
  crater_colormap(CRATER_MAP_CIVIDIS, 1.0, c);
  CHECK(c[0] == 0xff && c[1] == 0xea && c[2] == 0x46);
  /* out of range and NaN clamp to the ends */
  uint8_t d[3];
  crater_colormap(CRATER_MAP_VIRIDIS, 7.0, d);
  crater_colormap(CRATER_MAP_VIRIDIS, 1.0, c);
  CHECK(memcmp(c, d, 3) == 0);
  crater_colormap(CRATER_MAP_VIRIDIS, NAN, d);
  crater_colormap(CRATER_MAP_VIRIDIS, 0.0, c);
  CHECK(memcmp(c, d, 3) == 0);
  /* perceptually ordered: lightness rises steadily along every map */
  for (int map = 0; map < 3; map++) {
    double prev = -1.0, min_step = 1e9, max_step = 0.0;
    for (int i = 0; i <= 64; i++) {
      crater_colormap(map, i / 64.0, c);
      double L = lightness(c);
      if (i > 0) {
        min_step = fmin(min_step, L - prev);
        max_step = fmax(max_step, L - prev);
      }
      prev = L;
    }
    CHECK(min_step > 0.0);
    CHECK(max_step < 4.0 * (min_step + 0.2));
  }
}

/* a dense block of spheres (a cubic lattice of touching spheres, jittered so that no row
 * lines up with the culling grid): the interior is culled, the skin is not */
static double jitter(uint64_t *state) {
  *state = *state * 6364136223846793005ull + 1442695040888963407ull;
  return ((double)(*state >> 11) / 9007199254740992.0 - 0.5) * 0.2;
}

static void test_culling(void) {
  uint64_t rng = 12345;
  const int n = 24;
  const double r = 0.05, a = 2.0 * r;
  crater_snapshot s;
  memset(&s, 0, sizeof s);
  crater_snapshot_alloc(&s, (int64_t)n * n * n);
  s.container_diameter = 4.0;
  s.container_height = 4.0;
  int64_t i = 0;
  for (int z = 0; z < n; z++)
    for (int y = 0; y < n; y++)
      for (int x = 0; x < n; x++, i++) {
        s.position[3 * i + 0] = (x - 0.5 * (n - 1) + jitter(&rng)) * a;
        s.position[3 * i + 1] = (y - 0.5 * (n - 1) + jitter(&rng)) * a;
        s.position[3 * i + 2] = r + (z + jitter(&rng)) * a;
        s.radius[i] = r;
        s.id[i] = i;
        s.parent[i] = -1;
      }
  crater_view v = crater_view_default();
  v.cut = 0;
  crater_draw_list l = {0};
  crater_error err = {0};
  CHECK(crater_draw_list_build(&s, &v, &l, &err) == 0);
  printf("culling: %lld of %lld culled\n", (long long)l.culled, (long long)s.count);
  CHECK(l.culled > s.count / 5);
  CHECK(l.count + l.culled == s.count);
  /* every sphere of the faces the camera sees (azimuth 30, elevation 15: the +x, -y and +z
   * faces) is still drawn; spheres under them, seen at a grazing angle through the outer
   * layers, and those along the far faces, hidden behind the block, may go. (Whether what
   * goes is really invisible is checked on pictures in test_render_golden.) */
  CHECK(l.eye[0] > 0.0 && l.eye[1] < 0.0 && l.eye[2] > 0.0);
  int64_t skin_missing = 0;
  i = 0;
  for (int z = 0; z < n; z++)
    for (int y = 0; y < n; y++)
      for (int x = 0; x < n; x++, i++) {
        int depth = n - 1 - x;
        if (y < depth) depth = y;
        if (n - 1 - z < depth) depth = n - 1 - z;
        int drawn = find_sphere(&l, s.position + 3 * i) >= 0;
        if (depth < 1 && !drawn) skin_missing++;
      }
  /* more go than the spheres buried four layers deep on every side: hidden ones too */
  CHECK(l.culled > (int64_t)(n - 8) * (n - 8) * (n - 8));
  CHECK(skin_missing == 0);
  /* with the cut on, the cut face is a boundary too: spheres next to the plane stay */
  v.cut = 1;
  v.azimuth = 0.0;
  v.elevation = 0.0;
  CHECK(crater_draw_list_build(&s, &v, &l, &err) == 0);
  CHECK(l.culled > 0);
  int64_t face_missing = 0;
  for (i = 0; i < s.count; i++) {
    double y = s.position[3 * i + 1];
    if (y > 0.0 && y < 3.0 * a && find_sphere(&l, s.position + 3 * i) < 0) face_missing++;
  }
  CHECK(face_missing == 0);
  /* culling off, or the eye inside the block: nothing culled */
  v.cull = 0;
  CHECK(crater_draw_list_build(&s, &v, &l, &err) == 0);
  CHECK(l.culled == 0);
  v.cull = 1;
  v.cut = 0;
  v.target_auto = 0;
  v.target[0] = 0.0, v.target[1] = 0.0, v.target[2] = 1.2;
  v.distance = 0.3;
  v.fov_y = 60.0;
  CHECK(crater_draw_list_build(&s, &v, &l, &err) == 0);
  CHECK(l.culled == 0);
  crater_draw_list_free(&l);
  crater_snapshot_free(&s);
}

static void test_errors_and_scene(void) {
  crater_snapshot s;
  small_snapshot(&s);
  crater_view v = crater_view_default();
  crater_draw_list l = {0};
  crater_error err = {0};
  s.position[4] = NAN;
  CHECK(crater_draw_list_build(&s, &v, &l, &err) == -1);
  CHECK_STR_CONTAINS(err.msg, "id 101");
  CHECK_STR_CONTAINS(err.msg, "non-finite");
  CHECK(err.code == 2);
  s.position[4] = 0.5;
  s.radius[2] = 0.0;
  CHECK(crater_draw_list_build(&s, &v, &l, &err) == -1);
  CHECK_STR_CONTAINS(err.msg, "id 102");
  s.radius[2] = 0.07;
  v.color = 99;
  CHECK(crater_draw_list_build(&s, &v, &l, &err) == -1);
  CHECK_STR_CONTAINS(err.msg, "colour mode");
  /* an empty snapshot is fine: only the container */
  crater_snapshot empty;
  memset(&empty, 0, sizeof empty);
  empty.container_diameter = 3.5;
  empty.container_height = 3.5;
  v = crater_view_default();
  CHECK(crater_draw_list_build(&empty, &v, &l, &err) == 0);
  CHECK(l.count == 0);

  crater_scene scene;
  crater_scene_defaults(&scene);
  v = crater_view_from_scene(&scene);
  CHECK(v.color == COLOR_GENERATION);
  CHECK(v.cut == 1);
  CHECK_NEAR(v.azimuth, 30.0, 0.0);
  CHECK_NEAR(v.elevation, 15.0, 0.0);
  CHECK_NEAR(v.distance, 6.0, 0.0);
  crater_draw_list_free(&l);
  crater_snapshot_free(&s);
}

/* Force chains: one cylinder per contact whose grains both survive the cut, from centre to
 * centre, its width and colour growing with the normal force; contacts under 15 % of the bar's
 * top left out; every grain a faint ghost. */
static void test_chains(void) {
  crater_snapshot s;
  small_snapshot(&s);
  /* 1-2, 2-3 and 1-3 behind the cut, 0-1 across it (0 is cut away), 3-5 too weak to draw */
  const int64_t ends[5][2] = {{1, 2}, {2, 3}, {1, 3}, {0, 1}, {3, 5}};
  const double normal[5] = {1000.0, 500.0, 250.0, 2000.0, 10.0};
  crater_snapshot_alloc_contacts(&s, 5);
  for (int k = 0; k < 5; k++) {
    s.contact_index[2 * k] = ends[k][0], s.contact_index[2 * k + 1] = ends[k][1];
    s.contact_id[2 * k] = s.id[ends[k][0]], s.contact_id[2 * k + 1] = s.id[ends[k][1]];
    s.contact_normal[k] = normal[k];
    s.contact_force[3 * k + 2] = -normal[k];
  }
  crater_view v = crater_view_default();
  v.azimuth = 0.0;
  v.cull = 0;
  v.chains = 1;
  v.range_min = 0.0, v.range_max = 1000.0;
  crater_draw_list l = {0};
  crater_error err = {0};
  CHECK(crater_draw_list_build(&s, &v, &l, &err) == 0);
  CHECK(l.bond_count == 3);
  CHECK(l.contacts_faint == 1);
  CHECK(l.opaque_count == 0 && l.count == 4 && l.ghosts == 4); /* every grain behind the cut, faint */
  CHECK(l.bar.kind == CRATER_BAR_CONTINUOUS);
  CHECK_STR_CONTAINS(l.bar.title, "normal force");
  CHECK(!strcmp(l.bar.unit, "kN"));
  if (l.bond_count == 3) {
    /* in contact order: 1-2 at the bar's top, 2-3 at half, 1-3 at a quarter */
    for (int c = 0; c < 3; c++) {
      CHECK_NEAR(l.bonds[0].start[c], s.position[3 * 1 + c], 1e-6);
      CHECK_NEAR(l.bonds[0].end[c], s.position[3 * 2 + c], 1e-6);
    }
    /* radius: (0.08 + 0.52 t) times the smaller grain's radius */
    CHECK_NEAR(l.bonds[0].radius, 0.06 * 0.6, 1e-7);
    CHECK_NEAR(l.bonds[1].radius, 0.07 * (0.08 + 0.52 * 0.5), 1e-7);
    CHECK_NEAR(l.bonds[2].radius, 0.06 * (0.08 + 0.52 * 0.25), 1e-7);
    uint8_t top[3], half[3];
    crater_colormap(CRATER_MAP_INFERNO, l.bar.map_high, top);
    crater_colormap(CRATER_MAP_INFERNO, l.bar.map_low + (l.bar.map_high - l.bar.map_low) * 128.0 / 255.0, half);
    CHECK(memcmp(l.bonds[0].rgba, top, 3) == 0 && l.bonds[0].rgba[3] == 255);
    CHECK(memcmp(l.bonds[1].rgba, half, 3) == 0);
  }
  /* without the cut, 0-1 is drawn too; the automatic range is then 0 to the 99th percentile
   * of the drawn contacts' forces (of 10, 250, 500, 1000, 2000 N: the 4th, 1000 N) */
  v.cut = 0;
  v.range_min = v.range_max = 0.0;
  CHECK(crater_draw_list_build(&s, &v, &l, &err) == 0);
  CHECK(l.bond_count == 4);
  CHECK_NEAR(l.bar.max, 1000.0, 1e-9);
  crater_draw_list_free(&l);
  crater_snapshot_free(&s);
}

int main(void) {
  test_cut_and_colours();
  test_continuous_modes();
  test_colormaps();
  test_culling();
  test_errors_and_scene();
  test_chains();
  return check_exit("test_render_draw_list");
}
