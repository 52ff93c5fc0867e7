/* imgdiff: counts on hand-made images (the expected numbers are worked out in the comments),
 * the threshold, the diff image, and `crater imgdiff`'s output and exit statuses. */
#define _POSIX_C_SOURCE 200809L
#include <stdlib.h>
#include <sys/wait.h>

#include "check.h"
#include "media/media.h"

static uint8_t *px(crater_image *img, int x, int y) { return crater_image_row(img, y) + 4 * x; }

/* a 10x10 opaque gradient; channels stay in 20..230 so +-10 never clips */
static void make_base(crater_image *img, int w, int h) {
  crater_image_alloc(img, w, h);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      uint8_t *p = px(img, x, y);
      p[0] = (uint8_t)(20 + 20 * x), p[1] = (uint8_t)(20 + 20 * y), p[2] = 128, p[3] = 255;
    }
}

static void copy(crater_image *dst, const crater_image *src) {
  crater_image_alloc(dst, src->width, src->height);
  memcpy(dst->bgra, src->bgra, (size_t)src->height * src->stride);
}

/* Runs a shell command, returns its exit status and its stdout+stderr in out. */
static int run(const char *cmd, char *out, size_t n) {
  char full[4096];
  snprintf(full, sizeof full, "%s 2>&1", cmd);
  FILE *p = popen(full, "r");
  size_t got = p ? fread(out, 1, n - 1, p) : 0;
  out[got] = '\0';
  int status = p ? pclose(p) : -1;
  return status >= 0 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

static void library(void) {
  crater_error err = {0};
  crater_image a, b, diff;
  crater_imgdiff_result r;
  make_base(&a, 10, 10);
  copy(&b, &a);

  /* identical: nothing differs */
  CHECK(crater_imgdiff(&a, &b, 2, &r, NULL, &err) == 0);
  CHECK(r.pixels == 100 && r.differing == 0 && r.fraction == 0 && r.max_difference == 0);

  /* 3 pixels changed by 10 in one channel each (blue, green, red): 3 / 100 = 0.03 */
  px(&b, 1, 1)[0] += 10;
  px(&b, 5, 2)[1] -= 10;
  px(&b, 9, 9)[2] += 10;
  CHECK(crater_imgdiff(&a, &b, 2, &r, NULL, &err) == 0);
  CHECK(r.pixels == 100);
  CHECK(r.differing == 3);
  CHECK_NEAR(r.fraction, 0.03, 1e-15);
  CHECK(r.max_difference == 10);

  /* threshold: a difference equal to it is ignored, one above it counts */
  CHECK(crater_imgdiff(&a, &b, 10, &r, NULL, &err) == 0);
  CHECK(r.differing == 0 && r.max_difference == 10);
  CHECK(crater_imgdiff(&a, &b, 9, &r, NULL, &err) == 0);
  CHECK(r.differing == 3);
  px(&b, 0, 0)[1] += 2; /* +2 at the default threshold 2: not different */
  px(&b, 3, 0)[0] += 3; /* +3: different */
  CHECK(crater_imgdiff(&a, &b, 2, &r, NULL, &err) == 0);
  CHECK(r.differing == 4);
  CHECK_NEAR(r.fraction, 0.04, 1e-15);
  CHECK(crater_imgdiff(&a, &b, 0, &r, NULL, &err) == 0);
  CHECK(r.differing == 5);

  /* alpha counts like any channel */
  px(&b, 7, 7)[3] = 200;
  CHECK(crater_imgdiff(&a, &b, 2, &r, NULL, &err) == 0);
  CHECK(r.differing == 5 && r.max_difference == 55);

  /* the diff image: red where different, a light gray copy of a elsewhere */
  CHECK(crater_imgdiff(&a, &b, 2, &r, &diff, &err) == 0);
  CHECK(diff.width == 10 && diff.height == 10);
  const int red[][2] = {{1, 1}, {5, 2}, {9, 9}, {3, 0}, {7, 7}};
  int bad = 0, reds = 0;
  for (int y = 0; y < 10; y++)
    for (int x = 0; x < 10; x++) {
      const uint8_t *d = px(&diff, x, y), *s = px(&a, x, y);
      int is_red = 0;
      for (int k = 0; k < 5; k++) is_red |= red[k][0] == x && red[k][1] == y;
      if (is_red) {
        reds++;
        bad += !(d[0] == 0 && d[1] == 0 && d[2] == 255 && d[3] == 255);
      } else {
        /* luma of a (Rec. 709) mapped from 0..255 onto 160..255 */
        int luma = (2126 * s[2] + 7152 * s[1] + 722 * s[0] + 5000) / 10000;
        int want = 160 + luma * 95 / 255;
        bad += !(d[0] == want && d[1] == want && d[2] == want && d[3] == 255);
      }
    }
  CHECK(reds == 5 && bad == 0);
  crater_image_free(&diff);

  /* black maps to 160 and white to 255 */
  crater_image bw;
  crater_image_alloc(&bw, 2, 1);
  px(&bw, 0, 0)[3] = 255;
  memset(px(&bw, 1, 0), 255, 4);
  CHECK(crater_imgdiff(&bw, &bw, 2, &r, &diff, &err) == 0);
  CHECK(px(&diff, 0, 0)[0] == 160 && px(&diff, 0, 0)[2] == 160);
  CHECK(px(&diff, 1, 0)[0] == 255 && px(&diff, 1, 0)[2] == 255);
  crater_image_free(&diff);
  crater_image_free(&bw);

  /* a bottom-up copy (negative stride) of a equals a */
  uint8_t *memory = malloc(10 * 40);
  for (int y = 0; y < 10; y++) memcpy(memory + (9 - y) * 40, px(&a, 0, y), 40);
  crater_image up = {10, 10, -40, memory + 9 * 40};
  CHECK(crater_imgdiff(&a, &up, 0, &r, NULL, &err) == 0 && r.differing == 0);
  px(&up, 2, 8)[1] ^= 0x80;
  CHECK(crater_imgdiff(&a, &up, 0, &r, &diff, &err) == 0 && r.differing == 1);
  CHECK(px(&diff, 2, 8)[2] == 255 && px(&diff, 2, 8)[1] == 0);
  crater_image_free(&diff);
  free(memory);

  /* different sizes: a runtime mismatch (1), with both sizes in the message */
  crater_image c;
  make_base(&c, 10, 12);
  CHECK(crater_imgdiff(&a, &c, 2, &r, &diff, &err) == -1);
  CHECK(err.code == 1);
  CHECK_STR_CONTAINS(err.msg, "10x10 vs 10x12");
  CHECK(diff.bgra == NULL);
  crater_image_free(&c);
  crater_image_free(&a);
  crater_image_free(&b);
}

static void command_line(void) {
  crater_error err = {0};
  crater_image a, b, c;
  make_base(&a, 10, 10);
  copy(&b, &a);
  px(&b, 1, 1)[0] += 10;
  px(&b, 5, 2)[1] -= 10;
  px(&b, 9, 9)[2] += 10;
  make_base(&c, 12, 10);
  CHECK(crater_png_write("imgdiff_a.png", &a, 0, 0, &err) == 0);
  CHECK(crater_png_write("imgdiff_b.png", &b, 0, 0, &err) == 0);
  CHECK(crater_png_write("imgdiff_c.png", &c, 0, 0, &err) == 0);
  FILE *fp = fopen("imgdiff_text.png", "w");
  fputs("not a png", fp);
  fclose(fp);

  static char out[8192];
  const char *bin = CRATER_BINARY;
  char cmd[2048];
#define CLI(status, args)                                        \
  do {                                                           \
    snprintf(cmd, sizeof cmd, "'%s' imgdiff %s", bin, args);     \
    int got_ = run(cmd, out, sizeof out);                        \
    CHECK(got_ == (status));                                     \
    if (got_ != (status)) fprintf(stderr, "  %s\n  -> %d: %s\n", cmd, got_, out); \
  } while (0)

  CLI(0, "imgdiff_a.png imgdiff_a.png");
  CHECK_STR_CONTAINS(out, "0 of 100 pixels differ");
  CLI(1, "imgdiff_a.png imgdiff_b.png"); /* 0.03 > default 0.001 */
  CHECK_STR_CONTAINS(out, "3 of 100 pixels differ");
  CHECK_STR_CONTAINS(out, "fraction 0.03");
  CHECK_STR_CONTAINS(out, "max channel difference 10");
  CLI(0, "imgdiff_a.png imgdiff_b.png --tolerance 0.05");
  CLI(0, "imgdiff_a.png imgdiff_b.png --tolerance=0.03"); /* at the tolerance: a match */
  CLI(1, "imgdiff_a.png imgdiff_b.png --tolerance 0.02");
  CLI(0, "imgdiff_a.png imgdiff_b.png --threshold 10");
  CLI(1, "--threshold 9 imgdiff_a.png imgdiff_b.png");

  remove("imgdiff_diff.png");
  CLI(1, "imgdiff_a.png imgdiff_b.png --diff imgdiff_diff.png");
  crater_image d, want;
  CHECK(crater_png_read("imgdiff_diff.png", &d, &err) == 0);
  crater_imgdiff_result r;
  crater_imgdiff(&a, &b, 2, &r, &want, &err);
  CHECK(crater_imgdiff(&d, &want, 0, &r, NULL, &err) == 0 && r.differing == 0);
  crater_image_free(&d);
  crater_image_free(&want);

  CLI(2, "imgdiff_a.png imgdiff_b.png --diff no_such_dir/d.png"); /* cannot write the diff */
  CHECK_STR_CONTAINS(out, "no_such_dir/d.png");
  CLI(1, "imgdiff_a.png imgdiff_c.png");
  CHECK_STR_CONTAINS(out, "differ in size: 10x10 vs 12x10");
  CLI(2, "imgdiff_a.png no_such_file.png");
  CHECK_STR_CONTAINS(out, "no_such_file.png");
  CLI(2, "imgdiff_text.png imgdiff_a.png");
  CHECK_STR_CONTAINS(out, "not a PNG");
  CLI(2, "imgdiff_a.png");
  CLI(2, "imgdiff_a.png imgdiff_b.png imgdiff_c.png");
  CLI(2, "imgdiff_a.png imgdiff_b.png --bogus");
  CHECK_STR_CONTAINS(out, "--bogus");
  CLI(2, "imgdiff_a.png imgdiff_b.png --tolerance");
  CLI(2, "imgdiff_a.png imgdiff_b.png --tolerance abc");
  CLI(2, "imgdiff_a.png imgdiff_b.png --tolerance 1.5");
  CLI(2, "imgdiff_a.png imgdiff_b.png --threshold 2.5");
  CLI(2, "imgdiff_a.png imgdiff_b.png --threshold -1");
  CLI(0, "--help");
  CHECK_STR_CONTAINS(out, "usage: crater imgdiff");
  CHECK_STR_CONTAINS(out, "--threshold");
#undef CLI
  crater_image_free(&a);
  crater_image_free(&b);
  crater_image_free(&c);
}

int main(void) {
  library();
  command_line();
  return check_exit("test_media_imgdiff");
}
