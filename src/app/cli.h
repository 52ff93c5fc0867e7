/* Shared pieces of the command line: strict number parsing for flags, thread setup, and a
 * progress line that only a terminal sees. */
#ifndef CRATER_CLI_H
#define CRATER_CLI_H

#include <stdint.h>

/* Parse a whole string as an integer / number within [lo, hi]; on failure print
 * "crater CMD: FLAG: ..." and return -1 (the caller exits 2). */
int cli_int(const char *cmd, const char *flag, const char *text, int64_t lo, int64_t hi, int64_t *out);
int cli_real(const char *cmd, const char *flag, const char *text, double lo, double hi, double *out);

/* Takes the value of a flag that needs one: argv[*i] is the flag; returns NULL (and prints)
 * when it is missing. */
const char *cli_value(const char *cmd, int argc, char **argv, int *i);

/* --threads N (0: all cores). */
void cli_set_threads(int64_t threads);

/* Progress on stderr. On a terminal, one line rewritten in place (at most 4 times a second);
 * off a terminal (a log file, CI, a study's logs/), plain lines at a steady wall interval:
 * every CRATER_PROGRESS_EVERY seconds (default 30), so a log shows what happened. Nothing
 * with quiet. */
typedef struct cli_progress {
  int enabled;             /* 0: quiet */
  int terminal;            /* 1: rewrite in place; 0: plain lines */
  double interval;         /* s between plain lines */
  double last_print;
  int printed;
} cli_progress;
void cli_progress_init(cli_progress *p, int quiet);
void cli_progress_print(cli_progress *p, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* A line that must be seen (a warning): printed at once on its own line, even when quiet. */
void cli_progress_warn(cli_progress *p, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
void cli_progress_done(cli_progress *p);
/* The plain-line interval: CRATER_PROGRESS_EVERY, else 30 s. */
double cli_progress_interval(void);

#endif
