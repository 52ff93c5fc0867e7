/* The overlay: step facts (time, blow k of N, drop height, crater depth, fragments) and the
 * colour bar or generation legend, drawn with Cairo straight onto the BGRA frame (Cairo's
 * ARGB32 is the same bytes on little endian). Sizes scale with the frame height so a 540p
 * and a 1080p frame look alike. */
#include <cairo.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "render/render_internal.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static void rounded_box(cairo_t *cr, double x, double y, double w, double h, double radius) {
  cairo_new_sub_path(cr);
  cairo_arc(cr, x + w - radius, y + radius, radius, -M_PI / 2, 0);
  cairo_arc(cr, x + w - radius, y + h - radius, radius, 0, M_PI / 2);
  cairo_arc(cr, x + radius, y + h - radius, radius, M_PI / 2, M_PI);
  cairo_arc(cr, x + radius, y + radius, radius, M_PI, 3 * M_PI / 2);
  cairo_close_path(cr);
}

static void panel(cairo_t *cr, double x, double y, double w, double h, double s) {
  rounded_box(cr, x, y, w, h, 6 * s);
  cairo_set_source_rgba(cr, 1.0, 1.0, 1.0, 0.78);
  cairo_fill_preserve(cr);
  cairo_set_source_rgba(cr, 0.2, 0.2, 0.2, 0.35);
  cairo_set_line_width(cr, 1.0);
  cairo_stroke(cr);
}

static double text_width(cairo_t *cr, const char *text) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, text, &e);
  return e.x_advance;
}

/* a tick label: as few digits as show the step */
static void format_value(char *out, size_t n, double v, double step) {
  int decimals = 0;
  if (step > 0.0) {
    while (decimals < 6) {
      double scaled = step * pow(10.0, decimals);
      if (scaled >= 1.0 - 1e-9 && fabs(scaled - round(scaled)) < 1e-6 * scaled) break;
      decimals++;
    }
  }
  if (fabs(v) < 0.5 * step * 1e-6) v = 0.0;
  snprintf(out, n, "%.*f", decimals, v);
}

static void draw_info(cairo_t *cr, const crater_draw_list *l, double s) {
  char lines[5][96];
  int count = 0;
  snprintf(lines[count++], sizeof lines[0], "t = %.3f s", l->time);
  if (l->blows > 0)
    snprintf(lines[count++], sizeof lines[0], "blow %d of %d, drop height %.3g m", l->blow, l->blows, l->drop_height);
  else
    snprintf(lines[count++], sizeof lines[0], "no blows");
  snprintf(lines[count++], sizeof lines[0], "crater depth %.3f m", l->crater_depth);
  snprintf(lines[count++], sizeof lines[0], "fragments %lld", (long long)l->n_fragments);
  if (l->br > 0.0) snprintf(lines[count++], sizeof lines[0], "relative breakage Br %.4f", l->br);
  double font = 17 * s, pad = 9 * s, line_h = 1.35 * font;
  cairo_set_font_size(cr, font);
  double w = 0.0;
  for (int i = 0; i < count; i++) w = fmax(w, text_width(cr, lines[i]));
  double x = 14 * s, y = 14 * s;
  panel(cr, x, y, w + 2 * pad, count * line_h + 2 * pad - 0.3 * font, s);
  cairo_set_source_rgb(cr, 0.08, 0.08, 0.08);
  for (int i = 0; i < count; i++) {
    cairo_move_to(cr, x + pad, y + pad + font * 0.95 + i * line_h);
    cairo_show_text(cr, lines[i]);
  }
}

static void draw_continuous_bar(cairo_t *cr, const crater_draw_list *l, int width, int height, double s) {
  const crater_color_bar *b = &l->bar;
  double font = 15 * s, pad = 9 * s;
  double bar_w = 20 * s, bar_h = 0.42 * height;
  char title[96];
  if (b->unit[0]) snprintf(title, sizeof title, "%s [%s]", b->title, b->unit);
  else snprintf(title, sizeof title, "%s", b->title);

  /* ticks: five values across the range, in display units */
  double lo = b->min * b->label_scale, hi = b->max * b->label_scale;
  int ticks = 5;
  double step = (hi - lo) / (ticks - 1);
  char labels[5][32];
  cairo_set_font_size(cr, font);
  double label_w = 0.0;
  for (int i = 0; i < ticks; i++) {
    format_value(labels[i], sizeof labels[i], lo + i * step, step);
    label_w = fmax(label_w, text_width(cr, labels[i]));
  }
  double title_w = text_width(cr, title);
  double box_w = fmax(title_w, bar_w + 8 * s + label_w) + 2 * pad;
  double box_h = bar_h + font * 1.6 + 2 * pad + 0.5 * font;
  double x = width - 14 * s - box_w, y = 14 * s;
  panel(cr, x, y, box_w, box_h, s);
  cairo_set_source_rgb(cr, 0.08, 0.08, 0.08);
  cairo_move_to(cr, x + pad, y + pad + font);
  cairo_show_text(cr, title);

  double bx = x + pad, by = y + pad + font * 1.6 + 0.25 * font;
  /* the bar, top = max: one row per pixel from the same map the spheres use */
  int rows = (int)ceil(bar_h);
  for (int i = 0; i < rows; i++) {
    uint8_t rgb[3];
    crater_colormap(b->map, b->map_low + ((b->map_high > 0.0 ? b->map_high : 1.0) - b->map_low) * (1.0 - (i + 0.5) / rows), rgb);
    cairo_set_source_rgb(cr, rgb[0] / 255.0, rgb[1] / 255.0, rgb[2] / 255.0);
    cairo_rectangle(cr, bx, by + i * bar_h / rows, bar_w, bar_h / rows + 0.6);
    cairo_fill(cr);
  }
  cairo_set_source_rgba(cr, 0.1, 0.1, 0.1, 0.8);
  cairo_set_line_width(cr, 1.0);
  cairo_rectangle(cr, bx, by, bar_w, bar_h);
  cairo_stroke(cr);
  for (int i = 0; i < ticks; i++) {
    double ty = by + bar_h - bar_h * i / (ticks - 1);
    cairo_new_path(cr);
    cairo_move_to(cr, bx + bar_w, ty);
    cairo_line_to(cr, bx + bar_w + 4 * s, ty);
    cairo_stroke(cr);
    cairo_move_to(cr, bx + bar_w + 8 * s, ty + 0.35 * font);
    cairo_show_text(cr, labels[i]);
  }
}

static void draw_legend(cairo_t *cr, const crater_draw_list *l, int width, double s) {
  const crater_color_bar *b = &l->bar;
  double font = 15 * s, pad = 9 * s, line_h = 1.45 * font, dot = 0.42 * font;
  char rows[CRATER_BAR_MAX_CATEGORIES][64];
  cairo_set_font_size(cr, font);
  double w = text_width(cr, b->title);
  for (int c = 0; c < b->categories; c++) {
    snprintf(rows[c], sizeof rows[c], "%s (%lld)", b->category_name[c], (long long)b->category_count[c]);
    w = fmax(w, 2.6 * dot + text_width(cr, rows[c]));
  }
  double box_w = w + 2 * pad, box_h = (b->categories + 1) * line_h + 2 * pad - 0.3 * font;
  double x = width - 14 * s - box_w, y = 14 * s;
  panel(cr, x, y, box_w, box_h, s);
  cairo_set_source_rgb(cr, 0.08, 0.08, 0.08);
  cairo_move_to(cr, x + pad, y + pad + font);
  cairo_show_text(cr, b->title);
  for (int c = 0; c < b->categories; c++) {
    double cy = y + pad + font + (c + 1) * line_h;
    cairo_new_path(cr);
    cairo_arc(cr, x + pad + dot, cy - 0.35 * font, dot, 0, 2 * M_PI);
    cairo_set_source_rgb(cr, b->category_rgba[c][0] / 255.0, b->category_rgba[c][1] / 255.0,
                         b->category_rgba[c][2] / 255.0);
    cairo_fill_preserve(cr);
    cairo_set_source_rgba(cr, 0.1, 0.1, 0.1, 0.7);
    cairo_set_line_width(cr, 1.0);
    cairo_stroke(cr);
    cairo_move_to(cr, x + pad + 2.6 * dot, cy);
    cairo_show_text(cr, rows[c]);
  }
}

int crater_render_overlay(const crater_draw_list *l, crater_image *frame, crater_error *err) {
  cairo_surface_t *surface = cairo_image_surface_create_for_data(
      frame->bgra, CAIRO_FORMAT_ARGB32, frame->width, frame->height, frame->stride);
  if (cairo_surface_status(surface) != CAIRO_STATUS_SUCCESS) {
    cairo_surface_destroy(surface);
    return crater_fail(err, 1, "render: Cairo cannot wrap the %dx%d frame", frame->width, frame->height);
  }
  cairo_t *cr = cairo_create(surface);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  double s = frame->height / 720.0;
  if (s < 0.45) s = 0.45;
  draw_info(cr, l, s);
  if (l->bar.kind == CRATER_BAR_CONTINUOUS) draw_continuous_bar(cr, l, frame->width, frame->height, s);
  else if (l->bar.kind == CRATER_BAR_CATEGORIES) draw_legend(cr, l, frame->width, s);
  cairo_status_t status = cairo_status(cr);
  cairo_destroy(cr);
  cairo_surface_flush(surface);
  cairo_surface_destroy(surface);
  if (status != CAIRO_STATUS_SUCCESS)
    return crater_fail(err, 1, "render: Cairo: %s", cairo_status_to_string(status));
  return 0;
}
