/* Image comparison for visual regression tests (crater imgdiff).
 *
 * Rendered frames differ by a unit here and there between CPU instruction sets (llvmpipe:
 * forcing SSE4.1 instead of AVX2 changed a few pixels by 1), so a pixel counts as different only when one of its channels moves by more
 * than a threshold, and the caller decides how many such pixels it accepts. */
#include <stdlib.h>

#include "media/media.h"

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
  if (result) *result = r;
  return 0;
}
