/* Image comparison for visual regression tests (crater imgdiff).
 *
 * Rendered frames differ by a unit here and there between CPU instruction sets (llvmpipe:
 * forcing SSE4.1 instead of AVX2 changed a few pixels by 1), so a pixel counts as different only when one of its channels moves by more
 * than a threshold, and the caller decides how many such pixels it accepts. */
#include <stdlib.h>

#include "media/media.h"

/* Size of the largest 8-connected region of set pixels, by flood fill with an explicit stack
 * (a region can be the whole frame); clears the mask. */
static int64_t largest_region(unsigned char *mask, int width, int height) {
  int64_t n = (int64_t)width * height, best = 0;
  int64_t *stack = NULL;
  for (int64_t start = 0; start < n; start++) {
    if (!mask[start]) continue;
    if (!stack) stack = crater_alloc((size_t)n * sizeof(int64_t));
    int64_t top = 0, size = 0;
    stack[top++] = start;
    mask[start] = 0;
    while (top > 0) {
      int64_t at = stack[--top];
      size++;
      int x = (int)(at % width), y = (int)(at / width);
      for (int dy = -1; dy <= 1; dy++)
        for (int dx = -1; dx <= 1; dx++) {
          int nx = x + dx, ny = y + dy;
          if (nx < 0 || ny < 0 || nx >= width || ny >= height) continue;
          int64_t next = (int64_t)ny * width + nx;
          if (mask[next]) mask[next] = 0, stack[top++] = next;
        }
    }
    if (size > best) best = size;
  }
  free(stack);
  return best;
}

int crater_imgdiff(const crater_image *a, const crater_image *b, int threshold,
                   crater_imgdiff_result *result, crater_image *diff, crater_error *err) {
  if (diff) diff->bgra = NULL;
  if (!a || !b || !a->bgra || !b->bgra) return crater_fail(err, 2, "imgdiff: missing image");
  if (a->width != b->width || a->height != b->height)
    return crater_fail(err, 1, "images differ in size: %dx%d vs %dx%d", a->width, a->height,
                       b->width, b->height);
  if (diff && crater_image_alloc(diff, a->width, a->height))
    return crater_fail(err, 2, "imgdiff: invalid size %dx%d", a->width, a->height);

  crater_imgdiff_result r = {0};
  r.pixels = (int64_t)a->width * a->height;
  unsigned char *mask = crater_calloc((size_t)(r.pixels > 0 ? r.pixels : 1), 1);
  for (int y = 0; y < a->height; y++) {
    const uint8_t *pa = crater_image_row(a, y);
    const uint8_t *pb = crater_image_row(b, y);
    uint8_t *pd = diff ? crater_image_row(diff, y) : NULL;
    for (int x = 0; x < a->width; x++, pa += 4, pb += 4) {
      int worst = 0;
      for (int c = 0; c < 4; c++) {
        int d = abs((int)pa[c] - (int)pb[c]);
        if (d > worst) worst = d;
      }
      if (worst > r.max_difference) r.max_difference = worst;
      int differs = worst > threshold;
      r.differing += differs;
      mask[(int64_t)y * a->width + x] = (unsigned char)differs;
      if (!pd) continue;
      if (differs) {
        pd[0] = 0, pd[1] = 0, pd[2] = 255;
      } else {
        /* Rec. 709 luma of a, lifted towards white so the red marks stand out */
        int luma = (2126 * pa[2] + 7152 * pa[1] + 722 * pa[0] + 5000) / 10000;
        uint8_t faded = (uint8_t)(160 + luma * 95 / 255);
        pd[0] = pd[1] = pd[2] = faded;
      }
      pd[3] = 255;
      pd += 4;
    }
  }
  r.fraction = r.pixels ? (double)r.differing / (double)r.pixels : 0.0;
  r.largest_region = largest_region(mask, a->width, a->height);
  free(mask);
  if (result) *result = r;
  return 0;
}
