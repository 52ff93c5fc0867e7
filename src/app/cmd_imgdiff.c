/* crater imgdiff A.png B.png [--tolerance T] [--threshold N] [--diff OUT.png]
 * Exit 0 when the images match within tolerance, 1 when not (or their sizes differ),
 * 2 when a file cannot be read or the flags are wrong. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/commands.h"
#include "media/media.h"

static const double default_tolerance = 0.001;
static const int default_threshold = 2;

static void imgdiff_usage(FILE *out) {
  fprintf(out,
          "usage: crater imgdiff A.png B.png [--tolerance T] [--threshold N] [--diff OUT.png]\n\n"
          "Compares two images of the same size for visual regression.\n"
          "A pixel differs when any channel (R, G, B, A) differs by more than the threshold.\n\n"
          "  --tolerance T   largest accepted fraction of differing pixels, 0..1 (default %g)\n"
          "  --threshold N   largest ignored channel difference, 0..255 (default %d)\n"
          "  --diff OUT.png  write an image of where they differ: a faded gray copy of A with\n"
          "                  the differing pixels in red\n"
          "  -h, --help      show this help\n\n"
          "exit status: 0 match within tolerance, 1 mismatch or different sizes,\n"
          "             2 unreadable file or bad usage\n",
          default_tolerance, default_threshold);
}

/* Accepts "--flag value" and "--flag=value"; returns the value or NULL when absent. */
static const char *flag_value(int argc, char **argv, int *i, const char *flag) {
  size_t n = strlen(flag);
  if (strncmp(argv[*i], flag, n)) return NULL;
  if (argv[*i][n] == '=') return argv[*i] + n + 1;
  if (argv[*i][n] != '\0') return NULL;
  if (*i + 1 >= argc) return "";
  return argv[++*i];
}

static int parse_double(const char *s, double *out) {
  char *end;
  errno = 0;
  double v = strtod(s, &end);
  if (!*s || *end || errno || !isfinite(v)) return -1;
  *out = v;
  return 0;
}

int cmd_imgdiff(int argc, char **argv) {
  const char *paths[2] = {NULL, NULL}, *diff_path = NULL;
  int npaths = 0;
  double tolerance = default_tolerance, threshold_value = default_threshold;
  for (int i = 1; i < argc; i++) {
    const char *v;
    if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
      imgdiff_usage(stdout);
      return 0;
    } else if ((v = flag_value(argc, argv, &i, "--tolerance"))) {
      if (parse_double(v, &tolerance) || tolerance < 0 || tolerance > 1) {
        fprintf(stderr, "crater imgdiff: --tolerance wants a fraction in [0, 1], got '%s'\n", v);
        return 2;
      }
    } else if ((v = flag_value(argc, argv, &i, "--threshold"))) {
      if (parse_double(v, &threshold_value) || threshold_value < 0 || threshold_value > 255 ||
          threshold_value != floor(threshold_value)) {
        fprintf(stderr, "crater imgdiff: --threshold wants an integer in [0, 255], got '%s'\n", v);
        return 2;
      }
    } else if ((v = flag_value(argc, argv, &i, "--diff"))) {
      if (!*v) {
        fprintf(stderr, "crater imgdiff: --diff wants an output file name\n");
        return 2;
      }
      diff_path = v;
    } else if (argv[i][0] == '-' && argv[i][1] != '\0') {
      fprintf(stderr, "crater imgdiff: unknown option '%s' (crater imgdiff --help)\n", argv[i]);
      return 2;
    } else if (npaths < 2) {
      paths[npaths++] = argv[i];
    } else {
      fprintf(stderr, "crater imgdiff: too many arguments ('%s')\n", argv[i]);
      return 2;
    }
  }
  if (npaths != 2) {
    imgdiff_usage(stderr);
    return 2;
  }

  crater_error err = {0};
  crater_image a = {0}, b = {0}, diff = {0};
  if (crater_png_read(paths[0], &a, &err) || crater_png_read(paths[1], &b, &err)) {
    fprintf(stderr, "crater imgdiff: %s\n", err.msg);
    crater_image_free(&a);
    return 2;
  }
  crater_imgdiff_result r;
  int status;
  if (crater_imgdiff(&a, &b, (int)threshold_value, &r, diff_path ? &diff : NULL, &err)) {
    fprintf(stderr, "crater imgdiff: %s vs %s: %s\n", paths[0], paths[1], err.msg);
    status = err.code ? err.code : 1;
  } else {
    int match = r.fraction <= tolerance;
    printf("%s: %lld of %lld pixels differ (fraction %.6g, tolerance %g, threshold %d, "
           "max channel difference %d)\n",
           match ? "match" : "MISMATCH", (long long)r.differing, (long long)r.pixels,
           r.fraction, tolerance, (int)threshold_value, r.max_difference);
    status = match ? 0 : 1;
    if (diff_path) {
      if (crater_png_write(diff_path, &diff, 0, 0, &err)) {
        fprintf(stderr, "crater imgdiff: %s\n", err.msg);
        status = 2;
      } else {
        printf("diff image: %s\n", diff_path);
      }
    }
  }
  crater_image_free(&a);
  crater_image_free(&b);
  if (diff.bgra) crater_image_free(&diff);
  return status;
}
