#define _POSIX_C_SOURCE 200809L
#include "app/cli.h"

#include <errno.h>
#include <math.h>
#include <omp.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "util/util.h"

int cli_int(const char *cmd, const char *flag, const char *text, int64_t lo, int64_t hi, int64_t *out) {
  char *end = NULL;
  errno = 0;
  long long v = strtoll(text, &end, 10);
  if (errno || end == text || *end) {
    fprintf(stderr, "crater %s: %s: expected an integer, got \"%s\"\n", cmd, flag, text);
    return -1;
  }
  if (v < lo || v > hi) {
    fprintf(stderr, "crater %s: %s: %lld is out of range [%lld, %lld]\n", cmd, flag, v, (long long)lo, (long long)hi);
    return -1;
  }
  *out = v;
  return 0;
}

int cli_real(const char *cmd, const char *flag, const char *text, double lo, double hi, double *out) {
  char *end = NULL;
  errno = 0;
  double v = strtod(text, &end);
  if (errno || end == text || *end || !isfinite(v)) {
    fprintf(stderr, "crater %s: %s: expected a number, got \"%s\"\n", cmd, flag, text);
    return -1;
  }
  if (v < lo || v > hi) {
    fprintf(stderr, "crater %s: %s: %g is out of range [%g, %g]\n", cmd, flag, v, lo, hi);
    return -1;
  }
  *out = v;
  return 0;
}

const char *cli_value(const char *cmd, int argc, char **argv, int *i) {
  if (*i + 1 >= argc) {
    fprintf(stderr, "crater %s: %s needs a value\n", cmd, argv[*i]);
    return NULL;
  }
  return argv[++*i];
}

void cli_set_threads(int64_t threads) {
  if (threads > 0) omp_set_num_threads((int)threads);
}

double cli_progress_interval(void) {
  const char *text = getenv("CRATER_PROGRESS_EVERY");
  char *end = NULL;
  double v = text ? strtod(text, &end) : NAN;
  return text && end != text && !*end && v >= 0.0 && isfinite(v) ? v : 30.0;
}

void cli_progress_init(cli_progress *p, int quiet) {
  p->enabled = !quiet;
  p->terminal = isatty(STDERR_FILENO);
  p->interval = cli_progress_interval();
  p->last_print = 0;
  p->printed = 0;
}

void cli_progress_print(cli_progress *p, const char *fmt, ...) {
  if (!p->enabled) return;
  double now = crater_wall_seconds();
  if (p->printed && now - p->last_print < (p->terminal ? 0.25 : p->interval)) return;
  p->last_print = now;
  p->printed = 1;
  va_list ap;
  va_start(ap, fmt);
  if (p->terminal) fputs("\r\033[K", stderr);
  vfprintf(stderr, fmt, ap);
  if (!p->terminal) fputc('\n', stderr);
  va_end(ap);
  fflush(stderr);
}

void cli_progress_warn(cli_progress *p, const char *fmt, ...) {
  if (p->terminal && p->printed) fputs("\r\033[K", stderr);
  va_list ap;
  va_start(ap, fmt);
  vfprintf(stderr, fmt, ap);
  va_end(ap);
  fputc('\n', stderr);
  fflush(stderr);
  p->last_print = 0; /* the progress line comes back at once on a terminal */
}

void cli_progress_done(cli_progress *p) {
  if (p->enabled && p->terminal && p->printed) fputs("\r\033[K", stderr);
  p->printed = 0;
}
