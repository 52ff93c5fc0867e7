/* Colour maps and the generation palette.
 *
 * The continuous maps are perceptually uniform (viridis, inferno, cividis). Each is given by
 * nine anchor colours at even steps of t and interpolated in CIELAB, which keeps the
 * lightness ramp of the original maps (a straight sRGB blend between anchors would not).
 * crater_colormap() computes one colour per call (no global tables); the draw list samples
 * it into a 256-entry table once per frame.
 *
 * Generations use the Okabe-Ito palette, which stays distinguishable under the common
 * colour-vision deficiencies; original grains are a muted sand so that every fragment
 * colour stands out against the bed. */
#include <math.h>

#include "render/render.h"

static const uint8_t map_anchors[3][9][3] = {
    /* viridis */
    {{0x44, 0x01, 0x54}, {0x47, 0x2d, 0x7b}, {0x3b, 0x52, 0x8b}, {0x2c, 0x72, 0x8e}, {0x21, 0x91, 0x8c},
     {0x28, 0xae, 0x80}, {0x5e, 0xc9, 0x62}, {0xad, 0xdc, 0x30}, {0xfd, 0xe7, 0x25}},
    /* inferno */
    {{0x00, 0x00, 0x04}, {0x1f, 0x0c, 0x48}, {0x55, 0x0f, 0x6d}, {0x88, 0x22, 0x6a}, {0xba, 0x36, 0x55},
     {0xe3, 0x59, 0x33}, {0xf9, 0x95, 0x0a}, {0xf8, 0xc9, 0x32}, {0xfc, 0xff, 0xa4}},
    /* cividis */
    {{0x00, 0x20, 0x4d}, {0x12, 0x36, 0x70}, {0x42, 0x4e, 0x6c}, {0x62, 0x65, 0x70}, {0x7c, 0x7b, 0x78},
     {0x9a, 0x92, 0x77}, {0xb9, 0xaa, 0x70}, {0xdc, 0xc4, 0x5f}, {0xff, 0xea, 0x46}},
};

static double srgb_to_linear(double c) {
  return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4);
}
static double linear_to_srgb(double c) {
  if (c <= 0.0) return 0.0;
  if (c >= 1.0) return 1.0;
  return c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
}
static double lab_f(double t) {
  return t > 216.0 / 24389.0 ? cbrt(t) : (24389.0 / 27.0 * t + 16.0) / 116.0;
}
static double lab_finv(double t) {
  return t * t * t > 216.0 / 24389.0 ? t * t * t : (116.0 * t - 16.0) * 27.0 / 24389.0;
}

/* D65 white */
static void rgb_to_lab(const uint8_t rgb[3], double lab[3]) {
  double r = srgb_to_linear(rgb[0] / 255.0), g = srgb_to_linear(rgb[1] / 255.0),
         b = srgb_to_linear(rgb[2] / 255.0);
  double x = (0.4124564 * r + 0.3575761 * g + 0.1804375 * b) / 0.95047;
  double y = 0.2126729 * r + 0.7151522 * g + 0.0721750 * b;
  double z = (0.0193339 * r + 0.1191920 * g + 0.9503041 * b) / 1.08883;
  double fx = lab_f(x), fy = lab_f(y), fz = lab_f(z);
  lab[0] = 116.0 * fy - 16.0;
  lab[1] = 500.0 * (fx - fy);
  lab[2] = 200.0 * (fy - fz);
}

static void lab_to_rgb(const double lab[3], uint8_t rgb[3]) {
  double fy = (lab[0] + 16.0) / 116.0, fx = fy + lab[1] / 500.0, fz = fy - lab[2] / 200.0;
  double x = lab_finv(fx) * 0.95047, y = lab_finv(fy), z = lab_finv(fz) * 1.08883;
  double r = 3.2404542 * x - 1.5371385 * y - 0.4985314 * z;
  double g = -0.9692660 * x + 1.8760108 * y + 0.0415560 * z;
  double b = 0.0556434 * x - 0.2040259 * y + 1.0572252 * z;
  double c[3] = {r, g, b};
  for (int i = 0; i < 3; i++) rgb[i] = (uint8_t)lround(linear_to_srgb(c[i]) * 255.0);
}

void crater_colormap(int map, double t, uint8_t rgb[3]) {
  if (map < 0 || map > 2) map = 0;
  if (!(t > 0.0)) t = 0.0; /* NaN reads as the bottom of the map */
  if (t > 1.0) t = 1.0;
  double s = t * 8.0;
  int i = (int)s;
  if (i >= 8) i = 7;
  double f = s - i;
  if (f <= 0.0) {
    for (int k = 0; k < 3; k++) rgb[k] = map_anchors[map][i][k];
    return;
  }
  if (f >= 1.0) {
    for (int k = 0; k < 3; k++) rgb[k] = map_anchors[map][i + 1][k];
    return;
  }
  double a[3], b[3], m[3];
  rgb_to_lab(map_anchors[map][i], a);
  rgb_to_lab(map_anchors[map][i + 1], b);
  for (int k = 0; k < 3; k++) m[k] = a[k] + f * (b[k] - a[k]);
  lab_to_rgb(m, rgb);
}

static const uint8_t generation_palette[8][3] = {
    {0xc8, 0xbc, 0xa4}, /* original grains: muted sand */
    {0xd5, 0x5e, 0x00}, /* 1: vermillion */
    {0x00, 0x72, 0xb2}, /* 2: blue */
    {0x00, 0x9e, 0x73}, /* 3: bluish green */
    {0xcc, 0x79, 0xa7}, /* 4: reddish purple */
    {0xe6, 0x9f, 0x00}, /* 5: orange */
    {0x56, 0xb4, 0xe9}, /* 6: sky blue */
    {0xf0, 0xe4, 0x42}, /* 7: yellow */
};

void crater_generation_color(int generation, uint8_t rgb[3]) {
  int i = generation <= 0 ? 0 : 1 + (generation - 1) % 7;
  for (int k = 0; k < 3; k++) rgb[k] = generation_palette[i][k];
}
