/* Shared by the GL render tests: the small deterministic scene and the golden-image check.
 *
 * Goldens live in tests/golden/render_*.png (see tests/golden/README.md). A pixel differs when
 * one of its channels moves by more than RENDER_THRESHOLD; a picture matches when at most
 * RENDER_FRACTION of its pixels differ AND no 8-connected region of differing pixels is larger
 * than RENDER_REGION pixels. llvmpipe changes a few scattered pixels by a unit or two between
 * CPU vector widths (SSE4.1 against AVX2); the threshold and the share absorb that, while the region
 * bound fails on any lost, added or shifted object bigger than a few pixels: the smallest
 * fragment of the fixture covers about 30 (test_render_golden removes one and sees the
 * comparison fail). On a mismatch the rendered picture and a diff image (red = differing
 * pixel) are left in the test's build folder. With CRATER_UPDATE_GOLDEN=1 (exactly "1") the
 * goldens are rewritten instead. */
#ifndef CRATER_TEST_RENDER_FIXTURE_H
#define CRATER_TEST_RENDER_FIXTURE_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "media/media.h"
#include "render/render.h"

#define RENDER_WIDTH 320
#define RENDER_HEIGHT 180
#define RENDER_THRESHOLD 12
#define RENDER_FRACTION 0.003
#define RENDER_REGION 8
#define RENDER_SEED 7

/* ~300 grains of r = 5 cm in a 1 m container, 0.45 m deep, fragments of generations 1-3 */
static inline void render_fixture_snapshot(crater_snapshot *s) {
  memset(s, 0, sizeof *s);
  crater_render_demo_snapshot(s, 300, 0.05, 1.0, 0.45, RENDER_SEED);
}

/* only "1" rewrites: "true", "yes", "false" or a typo leave the goldens alone */
static inline int render_update_golden(void) {
  const char *u = getenv("CRATER_UPDATE_GOLDEN");
  return u && strcmp(u, "1") == 0;
}

/* the golden criterion */
static inline int render_images_match(const crater_imgdiff_result *r) {
  return r->fraction <= RENDER_FRACTION && r->largest_region <= RENDER_REGION;
}

/* compares img with tests/golden/NAME.png; returns 1 on a match */
static inline int render_check_golden(const char *name, const crater_image *img) {
  char golden[4096], actual[4096], diff_path[4096];
  snprintf(golden, sizeof golden, "%s/golden/%s.png", CRATER_TEST_DATA, name);
  snprintf(actual, sizeof actual, "%s.png", name);
  snprintf(diff_path, sizeof diff_path, "%s_diff.png", name);
  crater_error err = {0};
  if (render_update_golden()) {
    int ok = crater_png_write(golden, img, 0, 1, &err) == 0;
    if (!ok) fprintf(stderr, "%s: cannot write the golden: %s\n", name, err.msg);
    else printf("%s: golden rewritten (%s)\n", name, golden);
    CHECK(ok);
    return ok;
  }
  crater_image expected = {0};
  if (crater_png_read(golden, &expected, &err) != 0) {
    fprintf(stderr, "%s: no golden (%s); run with CRATER_UPDATE_GOLDEN=1 to make it\n", name, err.msg);
    crater_png_write(actual, img, 0, 0, &err);
    CHECK(!"golden image missing");
    return 0;
  }
  crater_imgdiff_result r = {0};
  crater_image diff = {0};
  int match = 0;
  if (crater_imgdiff(img, &expected, RENDER_THRESHOLD, &r, &diff, &err) != 0) {
    fprintf(stderr, "%s: %s\n", name, err.msg);
  } else {
    match = render_images_match(&r);
    printf("%s: %lld of %lld pixels differ by more than %d (max difference %d), largest region %lld px%s\n", name,
           (long long)r.differing, (long long)r.pixels, RENDER_THRESHOLD, r.max_difference,
           (long long)r.largest_region, match ? "" : ": MISMATCH");
  }
  if (!match) {
    crater_error e2 = {0};
    crater_png_write(actual, img, 0, 0, &e2);
    if (diff.bgra) crater_png_write(diff_path, &diff, 0, 0, &e2);
    fprintf(stderr, "%s: rendered picture in %s, differences in %s, golden %s\n", name, actual,
            diff_path, golden);
  }
  CHECK(match);
  crater_image_free(&diff);
  crater_image_free(&expected);
  return match;
}

#endif
