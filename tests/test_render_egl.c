/* The EGL surfaceless backend draws the same pictures as OSMesa (within the golden
 * tolerance), and both can live in one process. Skipped (exit 77) when EGL cannot give a
 * context on this machine. Also checks that a bad CRATER_GL is a clear error. */
#define _POSIX_C_SOURCE 200809L
#include "test_render_fixture.h"

int main(void) {
  crater_error err = {0};
  setenv("CRATER_GL", "vulkan", 1);
  CHECK(crater_renderer_create(NULL, &err) == NULL);
  CHECK_STR_CONTAINS(err.msg, "CRATER_GL=vulkan");
  unsetenv("CRATER_GL");

  crater_render_options opt = crater_render_default_options();
  opt.width = RENDER_WIDTH;
  opt.height = RENDER_HEIGHT;
  opt.backend = CRATER_GL_EGL;
  crater_renderer *egl = crater_renderer_create(&opt, &err);
  if (!egl) {
    printf("SKIP: EGL backend unavailable here: %s\n", err.msg);
    return check_failures ? 1 : 77;
  }
  opt.backend = CRATER_GL_OSMESA;
  crater_renderer *osmesa = crater_renderer_create(&opt, &err);
  CHECK(osmesa != NULL);
  if (!osmesa) {
    fprintf(stderr, "OSMesa: %s\n", err.msg);
    crater_renderer_destroy(egl);
    return check_exit("test_render_egl");
  }
  printf("%s: %s, %s\n", crater_renderer_backend(egl), crater_renderer_gl_version(egl),
         crater_renderer_gl_renderer(egl));
  CHECK(strcmp(crater_renderer_backend(egl), "EGL") == 0);

  crater_snapshot s;
  render_fixture_snapshot(&s);
  crater_image a = {0}, b = {0};
  crater_image_alloc(&a, RENDER_WIDTH, RENDER_HEIGHT);
  crater_image_alloc(&b, RENDER_WIDTH, RENDER_HEIGHT);
  crater_view v = crater_view_default();
  v.distance = 2.2;
  for (int mode = 0; mode < 3; mode++) {
    v.color = mode == 0 ? COLOR_GENERATION : mode == 1 ? COLOR_STRESS : COLOR_GENERATION;
    v.show = mode == 2 ? SHOW_FRAGMENTS : SHOW_ALL;
    v.cut = mode != 2;
    /* interleaved on purpose: each frame makes its own context current */
    CHECK(crater_render_frame(egl, &s, &v, &a, &err) == 0);
    CHECK(crater_render_frame(osmesa, &s, &v, &b, &err) == 0);
    crater_imgdiff_result d = {0};
    CHECK(crater_imgdiff(&a, &b, RENDER_THRESHOLD, &d, NULL, &err) == 0);
    printf("mode %d: EGL vs OSMesa: %lld pixels differ by more than %d (max %d)\n", mode,
           (long long)d.differing, RENDER_THRESHOLD, d.max_difference);
    CHECK(d.fraction <= RENDER_FRACTION);
    if (d.fraction > RENDER_FRACTION) {
      crater_png_write("render_egl.png", &a, 0, 0, &err);
      crater_png_write("render_osmesa.png", &b, 0, 0, &err);
    }
  }
  /* the EGL frame also matches the OSMesa golden */
  v = crater_view_default();
  v.overlay = 0;
  v.distance = 2.2;
  CHECK(crater_render_frame(egl, &s, &v, &a, &err) == 0);
  if (!render_update_golden()) render_check_golden("render_generation_cut", &a);

  crater_image_free(&a);
  crater_image_free(&b);
  crater_snapshot_free(&s);
  crater_renderer_destroy(egl);
  crater_renderer_destroy(osmesa);
  return check_exit("test_render_egl");
}
