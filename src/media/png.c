/* PNG frames through libpng.
 *
 * Frames are written at zlib level 1 with only the SUB filter: on rendered frames that is
 * ~2.5x faster than libpng's defaults for ~7 % more bytes (17 ms against 45 ms at 1280x720,
 * measured), and a run writes
 * one PNG per output step. The BGRA buffer goes to libpng as it is: png_set_bgr swaps the
 * channels and, for RGB files, png_set_filler drops the alpha byte, so no row is copied.
 * Files are written to a temporary and renamed, so a reader never sees half a frame. */
#include <errno.h>
#include <png.h>
#include <setjmp.h>
#include <stdlib.h>
#include <string.h>

#include "media/media.h"

int crater_image_alloc(crater_image *img, int width, int height) {
  memset(img, 0, sizeof *img);
  if (width <= 0 || height <= 0 || width > (1 << 15) || height > (1 << 15)) return -1;
  img->width = width;
  img->height = height;
  img->stride = 4 * width;
  img->bgra = crater_calloc((size_t)height, (size_t)img->stride);
  return 0;
}

void crater_image_free(crater_image *img) {
  free(img->bgra);
  memset(img, 0, sizeof *img);
}

/* libpng reports errors through a callback that must not return: keep its text, jump back. */
typedef struct png_context {
  char msg[256];
  png_bytep *rows; /* freed by the error path too; lives in memory whose address escapes */
} png_context;

static void on_png_error(png_structp png, png_const_charp msg) {
  png_context *ctx = png_get_error_ptr(png);
  snprintf(ctx->msg, sizeof ctx->msg, "%s", msg);
  png_longjmp(png, 1);
}

static void on_png_warning(png_structp png, png_const_charp msg) {
  (void)png;
  (void)msg; /* benign (for example an unknown ancillary chunk) */
}

int crater_png_write(const char *path, const crater_image *img, int keep_alpha, int small,
                     crater_error *err) {
  if (!img || !img->bgra || img->width <= 0 || img->height <= 0 ||
      abs(img->stride) < 4 * img->width)
    return crater_fail(err, 2, "%s: invalid image", path);
  crater_afile file;
  if (crater_afile_open(&file, path, err)) return -1;

  png_context ctx = {{0}, NULL};
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &ctx, on_png_error,
                                            on_png_warning);
  png_infop info = png ? png_create_info_struct(png) : NULL;
  if (!info) {
    png_destroy_write_struct(&png, NULL);
    crater_afile_abort(&file);
    return crater_fail(err, 1, "%s: out of memory in libpng", path);
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    crater_afile_abort(&file);
    return crater_fail(err, 1, "%s: PNG write failed: %s", path, ctx.msg);
  }
  png_init_io(png, file.fp);
  png_set_IHDR(png, info, (png_uint_32)img->width, (png_uint_32)img->height, 8,
               keep_alpha ? PNG_COLOR_TYPE_RGB_ALPHA : PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  if (!small) {
    png_set_compression_level(png, 1);
    png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);
  }
  png_write_info(png, info);
  png_set_bgr(png);
  if (!keep_alpha) png_set_filler(png, 0, PNG_FILLER_AFTER); /* on write: strip byte 4 */
  for (int y = 0; y < img->height; y++)
    png_write_row(png, crater_image_row(img, y));
  png_write_end(png, NULL);
  png_destroy_write_struct(&png, &info);
  return crater_afile_commit(&file, err);
}

int crater_png_read(const char *path, crater_image *img, crater_error *err) {
  memset(img, 0, sizeof *img);
  FILE *fp = fopen(path, "rb");
  if (!fp) return crater_fail(err, 2, "%s: cannot open: %s", path, strerror(errno));
  unsigned char sig[8];
  if (fread(sig, 1, 8, fp) != 8 || png_sig_cmp(sig, 0, 8)) {
    fclose(fp);
    return crater_fail(err, 2, "%s: not a PNG file", path);
  }

  png_context ctx = {{0}, NULL};
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &ctx, on_png_error,
                                           on_png_warning);
  png_infop info = png ? png_create_info_struct(png) : NULL;
  if (!info) {
    png_destroy_read_struct(&png, NULL, NULL);
    fclose(fp);
    return crater_fail(err, 1, "%s: out of memory in libpng", path);
  }
  /* img lives outside this frame, so what it holds survives the longjmp */
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, NULL);
    fclose(fp);
    free(ctx.rows);
    crater_image_free(img);
    return crater_fail(err, 2, "%s: bad PNG: %s", path, ctx.msg);
  }
  png_init_io(png, fp);
  png_set_sig_bytes(png, 8);
  png_read_info(png, info);
  png_uint_32 width = png_get_image_width(png, info), height = png_get_image_height(png, info);
  int color = png_get_color_type(png, info), depth = png_get_bit_depth(png, info);

  /* every layout becomes 8-bit B,G,R,A; values pass through unchanged (no gamma handling) */
  if (color == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (color == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (png_get_valid(png, info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(png);
  if (depth == 16) png_set_strip_16(png);
  if (color == PNG_COLOR_TYPE_GRAY || color == PNG_COLOR_TYPE_GRAY_ALPHA) png_set_gray_to_rgb(png);
  png_set_bgr(png);
  png_set_add_alpha(png, 0xff, PNG_FILLER_AFTER); /* no-op when alpha is already there */
  png_set_interlace_handling(png);
  png_read_update_info(png, info);

  if (png_get_rowbytes(png, info) != 4 * (size_t)width ||
      crater_image_alloc(img, (int)width, (int)height)) {
    png_destroy_read_struct(&png, &info, NULL);
    fclose(fp);
    return crater_fail(err, 2, "%s: unsupported PNG (%ux%u)", path, (unsigned)width,
                       (unsigned)height);
  }
  ctx.rows = crater_alloc(height * sizeof *ctx.rows);
  for (png_uint_32 y = 0; y < height; y++)
    ctx.rows[y] = img->bgra + (size_t)y * (size_t)img->stride;
  png_read_image(png, ctx.rows);
  png_read_end(png, NULL);
  free(ctx.rows);
  png_destroy_read_struct(&png, &info, NULL);
  fclose(fp);
  return 0;
}
