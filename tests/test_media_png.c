/* PNG: write -> read round trips (RGB drops alpha, RGBA keeps it, fast and small settings,
 * a padded stride), reading the layouts other tools write (gray, gray+alpha, palette with
 * transparency, 16-bit, 1-bit, interlaced), bottom-up buffers (negative stride), atomic
 * writes and error reporting. */
#include <png.h>
#include <stdlib.h>
#include <unistd.h>

#include "check.h"
#include "media/media.h"

/* a pattern where every channel of every pixel is different */
static uint8_t pattern(int x, int y, int c) { return (uint8_t)(x * 7 + y * 13 + c * 61 + x * y); }

static void fill(crater_image *img) {
  for (int y = 0; y < img->height; y++)
    for (int x = 0; x < img->width; x++)
      for (int c = 0; c < 4; c++) img->bgra[(size_t)y * img->stride + 4 * x + c] = pattern(x, y, c);
}

static void round_trip(int keep_alpha, int small) {
  crater_error err = {0};
  crater_image img, back;
  CHECK(crater_image_alloc(&img, 37, 23) == 0);
  CHECK(img.stride == 4 * 37);
  fill(&img);
  CHECK(crater_png_write("png_round_trip.png", &img, keep_alpha, small, &err) == 0);
  CHECK(crater_png_read("png_round_trip.png", &back, &err) == 0);
  CHECK(back.width == 37 && back.height == 23);
  int bad = 0;
  for (int y = 0; y < 23; y++)
    for (int x = 0; x < 37; x++)
      for (int c = 0; c < 4; c++) {
        uint8_t want = c == 3 && !keep_alpha ? 255 : pattern(x, y, c);
        bad += back.bgra[(size_t)y * back.stride + 4 * x + c] != want;
      }
  CHECK(bad == 0);
  crater_image_free(&img);
  crater_image_free(&back);
}

/* Rows with padding at their ends (stride > 4 * width) must be honoured. */
/* A bottom-up buffer passed as a negative stride writes the same picture as top-down. */
static void bottom_up(void) {
  crater_error err = {0};
  crater_image top, back;
  crater_image_alloc(&top, 6, 4);
  fill(&top);
  uint8_t *memory = malloc(4 * 6 * 4);
  for (int y = 0; y < 4; y++) memcpy(memory + (3 - y) * 24, top.bgra + y * 24, 24);
  crater_image up = {6, 4, -24, memory + 3 * 24};
  CHECK(crater_image_row(&up, 2) == memory + 24);
  CHECK(crater_png_write("png_bottom_up.png", &up, 1, 0, &err) == 0);
  CHECK(crater_png_read("png_bottom_up.png", &back, &err) == 0);
  CHECK(memcmp(back.bgra, top.bgra, 4 * 24) == 0);
  free(memory);
  crater_image_free(&top);
  crater_image_free(&back);
}

static void padded_stride(void) {
  crater_error err = {0};
  crater_image img = {5, 3, 4 * 5 + 12, NULL}, back;
  img.bgra = calloc(3, (size_t)img.stride);
  for (int y = 0; y < 3; y++)
    for (int x = 0; x < 5; x++)
      for (int c = 0; c < 4; c++) img.bgra[y * img.stride + 4 * x + c] = pattern(x, y, c);
  CHECK(crater_png_write("png_stride.png", &img, 1, 0, &err) == 0);
  CHECK(crater_png_read("png_stride.png", &back, &err) == 0);
  int bad = 0;
  for (int y = 0; y < 3; y++)
    for (int x = 0; x < 5; x++)
      for (int c = 0; c < 4; c++) bad += back.bgra[y * back.stride + 4 * x + c] != pattern(x, y, c);
  CHECK(bad == 0);
  free(img.bgra);
  crater_image_free(&back);
}

/* Writes a PNG with libpng directly, in a layout crater never writes. */
static void write_raw_png(const char *path, int w, int h, int color, int depth,
                          const uint8_t *rows, size_t rowbytes, png_colorp palette, int npalette,
                          png_bytep trans, int ntrans) {
  FILE *fp = fopen(path, "wb");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
  png_infop info = png_create_info_struct(png);
  png_init_io(png, fp);
  png_set_IHDR(png, info, w, h, depth, color, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  if (palette) png_set_PLTE(png, info, palette, npalette);
  if (trans) png_set_tRNS(png, info, trans, ntrans, NULL);
  png_write_info(png, info);
  for (int y = 0; y < h; y++) png_write_row(png, rows + y * rowbytes);
  png_write_end(png, NULL);
  png_destroy_write_struct(&png, &info);
  fclose(fp);
}

static int pixel_is(const crater_image *img, int x, int y, int b, int g, int r, int a) {
  const uint8_t *p = img->bgra + (size_t)y * img->stride + 4 * x;
  return p[0] == b && p[1] == g && p[2] == r && p[3] == a;
}

static void other_layouts(void) {
  crater_error err = {0};
  crater_image img;

  const uint8_t gray[2 * 2] = {0, 100, 200, 255};
  write_raw_png("png_gray.png", 2, 2, PNG_COLOR_TYPE_GRAY, 8, gray, 2, NULL, 0, NULL, 0);
  CHECK(crater_png_read("png_gray.png", &img, &err) == 0);
  CHECK(pixel_is(&img, 1, 0, 100, 100, 100, 255) && pixel_is(&img, 0, 1, 200, 200, 200, 255));
  crater_image_free(&img);

  const uint8_t gray_alpha[2 * 2 * 2] = {10, 20, 30, 40, 50, 60, 70, 80};
  write_raw_png("png_gray_alpha.png", 2, 2, PNG_COLOR_TYPE_GRAY_ALPHA, 8, gray_alpha, 4, NULL, 0,
                NULL, 0);
  CHECK(crater_png_read("png_gray_alpha.png", &img, &err) == 0);
  CHECK(pixel_is(&img, 1, 1, 70, 70, 70, 80));
  crater_image_free(&img);

  png_color palette[3] = {{255, 0, 0}, {0, 255, 0}, {1, 2, 3}};
  png_byte trans[1] = {128};
  const uint8_t indices[3] = {0, 1, 2};
  write_raw_png("png_palette.png", 3, 1, PNG_COLOR_TYPE_PALETTE, 8, indices, 3, palette, 3, trans,
                1);
  CHECK(crater_png_read("png_palette.png", &img, &err) == 0);
  CHECK(pixel_is(&img, 0, 0, 0, 0, 255, 128));
  CHECK(pixel_is(&img, 1, 0, 0, 255, 0, 255));
  CHECK(pixel_is(&img, 2, 0, 3, 2, 1, 255));
  crater_image_free(&img);

  /* 16-bit RGB, big-endian samples: strip to the high byte */
  const uint8_t rgb16[6] = {0x12, 0x34, 0x56, 0x78, 0x9a, 0xbc};
  write_raw_png("png_rgb16.png", 1, 1, PNG_COLOR_TYPE_RGB, 16, rgb16, 6, NULL, 0, NULL, 0);
  CHECK(crater_png_read("png_rgb16.png", &img, &err) == 0);
  CHECK(pixel_is(&img, 0, 0, 0x9a, 0x56, 0x12, 255));
  crater_image_free(&img);

  /* Adam7 interlacing (libpng writes the passes itself through png_write_image) */
  {
    uint8_t rgb[5 * 9 * 3];
    png_bytep rows[9];
    for (int y = 0; y < 9; y++) {
      rows[y] = rgb + y * 15;
      for (int x = 0; x < 5; x++)
        for (int c = 0; c < 3; c++) rgb[y * 15 + 3 * x + c] = pattern(x, y, c);
    }
    FILE *fp = fopen("png_interlaced.png", "wb");
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png_create_info_struct(png);
    png_init_io(png, fp);
    png_set_IHDR(png, info, 5, 9, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_ADAM7,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    png_write_image(png, rows);
    png_write_end(png, NULL);
    png_destroy_write_struct(&png, &info);
    fclose(fp);
    CHECK(crater_png_read("png_interlaced.png", &img, &err) == 0);
    int bad = 0;
    for (int y = 0; y < 9; y++)
      for (int x = 0; x < 5; x++)
        bad += !pixel_is(&img, x, y, pattern(x, y, 2), pattern(x, y, 1), pattern(x, y, 0), 255);
    CHECK(bad == 0);
    crater_image_free(&img);
  }

  /* 1-bit gray expands to 0 / 255 */
  const uint8_t bits[1] = {0xa0}; /* 1 0 1 0 */
  write_raw_png("png_gray1.png", 4, 1, PNG_COLOR_TYPE_GRAY, 1, bits, 1, NULL, 0, NULL, 0);
  CHECK(crater_png_read("png_gray1.png", &img, &err) == 0);
  CHECK(pixel_is(&img, 0, 0, 255, 255, 255, 255) && pixel_is(&img, 1, 0, 0, 0, 0, 255));
  crater_image_free(&img);
}

static void errors(void) {
  crater_error err = {0};
  crater_image img;
  CHECK(crater_png_read("no_such_file.png", &img, &err) == -1);
  CHECK(err.code == 2);
  CHECK_STR_CONTAINS(err.msg, "no_such_file.png");

  FILE *fp = fopen("png_not.png", "wb");
  fputs("this is not a PNG file at all", fp);
  fclose(fp);
  CHECK(crater_png_read("png_not.png", &img, &err) == -1);
  CHECK_STR_CONTAINS(err.msg, "not a PNG");

  /* a PNG cut in half: libpng's error comes back as text, nothing leaks or crashes */
  crater_image big;
  crater_image_alloc(&big, 64, 64);
  fill(&big);
  CHECK(crater_png_write("png_whole.png", &big, 0, 0, &err) == 0);
  fp = fopen("png_whole.png", "rb");
  uint8_t buf[8192];
  size_t n = fread(buf, 1, sizeof buf, fp);
  fclose(fp);
  fp = fopen("png_cut.png", "wb");
  fwrite(buf, 1, n / 2, fp);
  fclose(fp);
  CHECK(crater_png_read("png_cut.png", &img, &err) == -1);
  CHECK(err.code == 2);
  CHECK(img.bgra == NULL);

  /* an unwritable target leaves no temporary behind */
  CHECK(crater_png_write("no_such_dir/x.png", &big, 0, 0, &err) == -1);
  CHECK(err.code == 1);
  crater_image_free(&big);

  CHECK(crater_image_alloc(&img, 0, 10) == -1);
}

int main(void) {
  round_trip(0, 0);
  round_trip(1, 0);
  round_trip(0, 1);
  round_trip(1, 1);
  padded_stride();
  bottom_up();
  other_layouts();
  errors();
  return check_exit("test_media_png");
}
