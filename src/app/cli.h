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

/* Progress on stderr, rewritten in place, only when stderr is a terminal and not quiet. */
typedef struct cli_progress {
  int enabled;
  double last_print;
  int printed;
} cli_progress;
void cli_progress_init(cli_progress *p, int quiet);
void cli_progress_print(cli_progress *p, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
void cli_progress_done(cli_progress *p);

#endif
