/* Growable byte buffers for response bodies, and an in-memory PNG encoder (the media
 * module writes PNG files; a response needs the bytes). */
#include <math.h>
#include <png.h>
#include <zlib.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "view/viewer_internal.h"

static void vbuf_reserve(vbuf *b, size_t extra) {
  if (b->len + extra + 1 <= b->cap) return;
  size_t cap = b->cap ? b->cap : 256;
  while (cap < b->len + extra + 1) cap *= 2;
  b->data = crater_realloc(b->data, cap);
  b->cap = cap;
}

void vbuf_append(vbuf *b, const void *bytes, size_t n) {
  vbuf_reserve(b, n);
  memcpy(b->data + b->len, bytes, n);
  b->len += n;
  b->data[b->len] = '\0';
}

void vbuf_printf(vbuf *b, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  char small[256];
  int n = vsnprintf(small, sizeof small, fmt, ap);
  va_end(ap);
  if (n < 0) return;
  if ((size_t)n < sizeof small) {
    vbuf_append(b, small, (size_t)n);
    return;
  }
  vbuf_reserve(b, (size_t)n);
  va_start(ap, fmt);
  vsnprintf(b->data + b->len, (size_t)n + 1, fmt, ap);
  va_end(ap);
  b->len += (size_t)n;
}

json_object *vjson_number(double x) {
  if (!isfinite(x)) return NULL;
  char text[32];
  snprintf(text, sizeof text, "%.9g", x);
  return json_object_new_double_s(x, text);
}

void vbuf_json(vbuf *b, json_object *o) {
  size_t len = 0;
  const char *text = json_object_to_json_string_length(o, JSON_C_TO_STRING_PLAIN | JSON_C_TO_STRING_NOSLASHESCAPE, &len);
  vbuf_append(b, text, len);
  json_object_put(o);
}

void vbuf_free(vbuf *b) {
  free(b->data);
  memset(b, 0, sizeof *b);
}

/* ---- PNG ---- */
typedef struct png_sink {
  vbuf *out;
  crater_error *err;
} png_sink;

static void sink_write(png_structp png, png_bytep data, png_size_t n) {
  png_sink *sink = png_get_io_ptr(png);
  vbuf_append(sink->out, data, n);
}

static void sink_flush(png_structp png) { (void)png; }

static void sink_error(png_structp png, png_const_charp msg) {
  png_sink *sink = png_get_error_ptr(png);
  crater_fail(sink->err, 1, "png: %s", msg);
  png_longjmp(png, 1);
}

static void sink_warning(png_structp png, png_const_charp msg) {
  (void)png;
  (void)msg;
}

int viewer_png_encode(const crater_image *img, vbuf *out, crater_error *err) {
  if (!img || !img->bgra || img->width < 1 || img->height < 1)
    return crater_fail(err, 2, "png: empty image");
  png_sink sink = {out, err};
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &sink, sink_error, sink_warning);
  if (!png) return crater_fail(err, 1, "png: out of memory");
  png_infop info = png_create_info_struct(png);
  /* volatile: survives the longjmp */
  uint8_t *volatile row = NULL;
  if (!info || setjmp(png_jmpbuf(png))) {
    free(row);
    png_destroy_write_struct(&png, info ? &info : NULL);
    if (!err || !err->code) crater_fail(err, 1, "png: encoding failed");
    return -1;
  }
  png_set_write_fn(png, &sink, sink_write, sink_flush);
  /* the fastest settings that still compress the flat background well */
  png_set_compression_level(png, 1);
  png_set_compression_strategy(png, Z_RLE);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);
  png_set_IHDR(png, info, (png_uint_32)img->width, (png_uint_32)img->height, 8, PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  row = crater_alloc((size_t)img->width * 3);
  for (int y = 0; y < img->height; y++) {
    const uint8_t *src = crater_image_row(img, y);
    for (int x = 0; x < img->width; x++) {
      row[3 * x + 0] = src[4 * x + 2];
      row[3 * x + 1] = src[4 * x + 1];
      row[3 * x + 2] = src[4 * x + 0];
    }
    png_write_row(png, row);
  }
  png_write_end(png, NULL);
  free(row);
  png_destroy_write_struct(&png, &info);
  return 0;
}
