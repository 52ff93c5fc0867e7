/* Golden images of the OSMesa renderer: a small deterministic bed (tests/test_render_fixture.h)
 * in several colour modes, with the cut on and off, fragments only, and the overlay; plus
 * two equivalence checks that need no golden: CPU culling must not change the picture of a
 * dense bed (beyond a few isolated pixels), and rendering the same list twice gives the same
 * bytes. */
#define _POSIX_C_SOURCE 200809L
#include <sys/stat.h>

#include "test_render_fixture.h"

static int copy_file(const char *from, const char *to, const char *replace_with) {
  FILE *in = replace_with ? NULL : fopen(from, "rb"), *out = fopen(to, "wb");
  if ((!in && !replace_with) || !out) return -1;
  if (replace_with) fputs(replace_with, out);
  else {
    char buf[4096];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, in)) > 0) fwrite(buf, 1, n, out);
    fclose(in);
  }
  return fclose(out);
}

/* a shader that does not compile: the renderer says which file and what the compiler said */
static void test_shader_errors(void) {
  const char *names[] = {"sphere.vert", "sphere.frag", "mesh.vert", "mesh.frag", "post.vert", "post.frag"};
  mkdir("broken_shaders", 0755);
  for (int i = 0; i < 6; i++) {
    char from[4096], to[4096];
    snprintf(from, sizeof from, "%s/../shaders/%s", CRATER_TEST_DATA, names[i]);
    snprintf(to, sizeof to, "broken_shaders/%s", names[i]);
    CHECK(copy_file(from, to, i == 1 ? "#version 330 core\nvoid main() { this is not glsl; }\n" : NULL) == 0);
  }
  setenv("CRATER_SHADER_DIR", "broken_shaders", 1);
  crater_error err = {0};
  crater_render_options opt = crater_render_default_options();
  opt.width = 64;
  opt.height = 64;
  CHECK(crater_renderer_create(&opt, &err) == NULL);
  CHECK_STR_CONTAINS(err.msg, "broken_shaders/sphere.frag");
  CHECK_STR_CONTAINS(err.msg, "does not compile");
  CHECK_STR_CONTAINS(err.msg, "error");
  printf("broken shader: %s\n", err.msg);
  unsetenv("CRATER_SHADER_DIR");
}

static void render_case(crater_renderer *r, const crater_snapshot *s, const char *name,
                        crater_view view, crater_image *img) {
  crater_error err = {0};
  int rc = crater_render_frame(r, s, &view, img, &err);
  if (rc != 0) fprintf(stderr, "%s: %s\n", name, err.msg);
  CHECK(rc == 0);
  if (rc == 0) render_check_golden(name, img);
}

int main(void) {
  crater_error err = {0};
  crater_render_options opt = crater_render_default_options();
  opt.width = RENDER_WIDTH;
  opt.height = RENDER_HEIGHT;
  opt.backend = CRATER_GL_OSMESA;
  crater_renderer *r = crater_renderer_create(&opt, &err);
  if (!r) {
    fprintf(stderr, "cannot create the renderer: %s\n", err.msg);
    CHECK(r != NULL);
    return check_exit("test_render_golden");
  }
  printf("%s: %s, %s\n", crater_renderer_backend(r), crater_renderer_gl_version(r),
         crater_renderer_gl_renderer(r));
  crater_snapshot s;
  render_fixture_snapshot(&s);
  printf("fixture: %lld particles, %lld fragments\n", (long long)s.count, (long long)s.n_fragments);
  crater_image img = {0};
  crater_image_alloc(&img, RENDER_WIDTH, RENDER_HEIGHT);

  crater_view v = crater_view_default();
  v.overlay = 0; /* text depends on the fonts installed: only one case draws it */
  v.distance = 2.2;
  render_case(r, &s, "render_generation_cut", v, &img);
  v.cut = 0;
  render_case(r, &s, "render_generation_whole", v, &img);
  v.cut = 1;
  v.cut_angle = 60.0;
  v.color = COLOR_STRESS;
  render_case(r, &s, "render_stress_cut60", v, &img);
  v.cut_angle = 0.0;
  v.color = COLOR_CRITICALITY;
  v.elevation = 35.0;
  render_case(r, &s, "render_criticality_high", v, &img);
  v.elevation = 15.0;
  v.color = COLOR_GENERATION;
  v.show = SHOW_FRAGMENTS;
  v.cut = 0;
  render_case(r, &s, "render_fragments", v, &img);
  v.show = SHOW_ALL;
  v.cut = 1;
  v.color = COLOR_SPEED;
  v.overlay = 1;
  render_case(r, &s, "render_speed_overlay", v, &img);

  /* one small fragment lost: the golden comparison must fail, though the share of differing
   * pixels alone (RENDER_FRACTION) would let it through. Every fragment of the fragments-only
   * view is moved out of sight in turn; the one whose loss changes the number of pixels
   * nearest 30 (a small fragment's size on screen) is the case. */
  {
    crater_view f = crater_view_default();
    f.overlay = 0, f.distance = 2.2, f.color = COLOR_GENERATION, f.show = SHOW_FRAGMENTS, f.cut = 0;
    crater_image full = {0}, lost = {0};
    crater_image_alloc(&full, RENDER_WIDTH, RENDER_HEIGHT);
    crater_image_alloc(&lost, RENDER_WIDTH, RENDER_HEIGHT);
    CHECK(crater_render_frame(r, &s, &f, &full, &err) == 0);
    crater_image golden = {0};
    char path[4096];
    snprintf(path, sizeof path, "%s/golden/render_fragments.png", CRATER_TEST_DATA);
    int have_golden = crater_png_read(path, &golden, &err) == 0;
    CHECK(have_golden);
    int64_t found = -1, best = INT64_MAX;
    crater_imgdiff_result lost_vs_full = {0}, lost_vs_golden = {0};
    for (int64_t i = 0; i < s.count && have_golden; i++) {
      if (s.generation[i] == 0) continue;
      double keep[3];
      memcpy(keep, &s.position[3 * i], sizeof keep);
      s.position[3 * i] = 100.0, s.position[3 * i + 1] = 100.0, s.position[3 * i + 2] = -100.0;
      CHECK(crater_render_frame(r, &s, &f, &lost, &err) == 0);
      memcpy(&s.position[3 * i], keep, sizeof keep);
      crater_imgdiff_result d = {0};
      crater_imgdiff(&lost, &full, RENDER_THRESHOLD, &d, NULL, &err);
      if (d.differing > 0 && llabs(d.differing - 30) < best) best = llabs(d.differing - 30), found = i, lost_vs_full = d;
    }
    if (found >= 0) { /* render that case again, against the golden */
      double keep[3];
      memcpy(keep, &s.position[3 * found], sizeof keep);
      s.position[3 * found] = 100.0, s.position[3 * found + 1] = 100.0, s.position[3 * found + 2] = -100.0;
      CHECK(crater_render_frame(r, &s, &f, &lost, &err) == 0);
      memcpy(&s.position[3 * found], keep, sizeof keep);
      crater_imgdiff(&lost, &golden, RENDER_THRESHOLD, &lost_vs_golden, NULL, &err);
    }
    printf("one fragment (id %lld, r = %.3g m) lost: %lld pixels differ from the full picture, %lld from the golden "
           "(largest region %lld px; a share of %.2g %%)\n",
           found >= 0 ? (long long)s.id[found] : -1LL, found >= 0 ? s.radius[found] : 0.0, (long long)lost_vs_full.differing,
           (long long)lost_vs_golden.differing, (long long)lost_vs_golden.largest_region, 100 * lost_vs_golden.fraction);
    CHECK(found >= 0 && lost_vs_full.differing >= 15 && lost_vs_full.differing <= 60);
    CHECK(lost_vs_golden.fraction <= RENDER_FRACTION); /* the share alone would pass it */
    CHECK(!render_images_match(&lost_vs_golden));       /* the region bound does not */
    crater_image_free(&golden);
    crater_image_free(&full);
    crater_image_free(&lost);
  }

  /* the same frame twice: identical bytes */
  {
    crater_image again = {0};
    crater_image_alloc(&again, RENDER_WIDTH, RENDER_HEIGHT);
    CHECK(crater_render_frame(r, &s, &v, &again, &err) == 0);
    CHECK(memcmp(again.bgra, img.bgra, (size_t)img.stride * img.height) == 0);
    crater_image_free(&again);
  }

  /* culling is invisible: a dense bed with and without it */
  {
    crater_snapshot bed;
    memset(&bed, 0, sizeof bed);
    crater_render_demo_snapshot(&bed, 12000, 0.03, 1.6, 0.0, 3);
    crater_view c = crater_view_default();
    c.overlay = 0;
    c.distance = 3.0;
    for (int cut = 0; cut <= 1; cut++) {
      c.cut = cut;
      crater_image with = {0}, without = {0};
      crater_image_alloc(&with, RENDER_WIDTH, RENDER_HEIGHT);
      crater_image_alloc(&without, RENDER_WIDTH, RENDER_HEIGHT);
      c.cull = 1;
      CHECK(crater_render_frame(r, &bed, &c, &with, &err) == 0);
      crater_draw_list l = {0};
      crater_view cv = c;
      cv.aspect = (double)RENDER_WIDTH / RENDER_HEIGHT;
      CHECK(crater_draw_list_build(&bed, &cv, &l, &err) == 0);
      c.cull = 0;
      CHECK(crater_render_frame(r, &bed, &c, &without, &err) == 0);
      crater_imgdiff_result d = {0};
      CHECK(crater_imgdiff(&with, &without, RENDER_THRESHOLD, &d, NULL, &err) == 0);
      printf("culling (cut %s): %lld of %lld spheres culled; %lld pixels differ (max %d)\n",
             cut ? "on" : "off", (long long)l.culled, (long long)bed.count, (long long)d.differing,
             d.max_difference);
      CHECK(l.culled > (cut ? bed.count / 100 : bed.count / 10));
      /* this loose, lattice-like bed (packing ~0.48) has straight channels through a few
       * layers, so a handful of isolated pixels may show a culled grain: allow 0.1 % */
      CHECK(d.fraction <= 0.001);
      if (d.fraction > 0.001 || getenv("CRATER_KEEP_IMAGES")) {
        crater_png_write(cut ? "render_cull_on_cut.png" : "render_cull_on.png", &with, 0, 0, &err);
        crater_png_write(cut ? "render_cull_off_cut.png" : "render_cull_off.png", &without, 0, 0, &err);
      }
      crater_draw_list_free(&l);
      crater_image_free(&with);
      crater_image_free(&without);
    }
    crater_snapshot_free(&bed);
  }

  /* an empty container without a hammer renders (background, platen and outline only) */
  {
    crater_snapshot empty;
    memset(&empty, 0, sizeof empty);
    empty.container_diameter = 1.0;
    empty.container_height = 1.0;
    crater_view e = crater_view_default();
    CHECK(crater_render_frame(r, &empty, &e, &img, &err) == 0);
    e.cut = 0;
    e.color = COLOR_STRESS;
    CHECK(crater_render_frame(r, &empty, &e, &img, &err) == 0);
  }

  /* bad input comes back as text */
  {
    crater_image wrong = {0};
    crater_image_alloc(&wrong, 64, 64);
    CHECK(crater_render_frame(r, &s, &v, &wrong, &err) == -1);
    CHECK_STR_CONTAINS(err.msg, "320x180");
    crater_image_free(&wrong);
    crater_render_options bad = opt;
    bad.width = 0;
    CHECK(crater_renderer_create(&bad, &err) == NULL);
    CHECK_STR_CONTAINS(err.msg, "frame size");
  }

  crater_image_free(&img);
  crater_snapshot_free(&s);
  crater_renderer_destroy(r);
  test_shader_errors();
  return check_exit("test_render_golden");
}
