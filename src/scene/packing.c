/* particles.file: a CSV packing with the header x,y,z,r and optionally vx,vy,vz,wx,wy,wz.
 * The format is strict (no comments, no quoting, one header) so that a typo is reported
 * with its line and column instead of silently becoming a zero. Blank lines may end the
 * file but not interrupt the data. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "scene/scene_private.h"

static const char *const column_names[10] = {"x", "y", "z", "r", "vx", "vy", "vz", "wx", "wy", "wz"};

/* Splits line in place at commas; trims blanks around each field. Returns the field count
 * (at most max; one more than max means "too many"). */
static int split_fields(char *line, char **fields, int max) {
  int n = 0;
  char *start = line;
  for (;;) {
    char *comma = strchr(start, ',');
    if (comma) *comma = 0;
    while (*start == ' ' || *start == '\t') start++;
    char *end = start + strlen(start);
    while (end > start && (end[-1] == ' ' || end[-1] == '\t')) *--end = 0;
    if (n < max) fields[n] = start;
    n++;
    if (!comma) break;
    start = comma + 1;
  }
  return n > max ? max + 1 : n;
}

static int is_blank(const char *s) {
  for (; *s; s++)
    if (*s != ' ' && *s != '\t') return 0;
  return 1;
}

void crater_packing_free(crater_packing *p) {
  free(p->x);
  free(p->y);
  free(p->z);
  free(p->r);
  free(p->v);
  memset(p, 0, sizeof *p);
}

int crater_packing_read_csv(crater_packing *p, const char *path, crater_error *err) {
  memset(p, 0, sizeof *p);
  FILE *fp = fopen(path, "rb");
  if (!fp) return crater_fail(err, 2, "%s: cannot read: %s", path, strerror(errno));

  CRATER_ARRAY(double) x = {0}, y = {0}, z = {0}, r = {0}, v = {0};
  char *line = NULL;
  size_t line_cap = 0;
  ssize_t got;
  long line_no = 0, blank_line = 0;
  int columns = 0, status = 0;

  while ((got = getline(&line, &line_cap, fp)) >= 0) {
    line_no++;
    while (got > 0 && (line[got - 1] == '\n' || line[got - 1] == '\r')) line[--got] = 0;
    char *text = line;
    if (line_no == 1 && !memcmp(text, "\xef\xbb\xbf", 3)) text += 3; /* UTF-8 byte order mark */
    char shown[96];

    if (line_no == 1) {
      char *fields[11];
      char original[256];
      snprintf(original, sizeof original, "%s", text);
      int n = split_fields(text, fields, 10);
      int ok = n == 4 || n == 10;
      for (int i = 0; ok && i < n; i++) ok = !strcmp(fields[i], column_names[i]);
      if (!ok) {
        scene_quote_for_message(original, strlen(original), shown, sizeof shown);
        status = crater_fail(err, 2,
                             "%s:1: header must be x,y,z,r or x,y,z,r,vx,vy,vz,wx,wy,wz, got %s",
                             path, is_blank(original) ? "an empty line" : shown);
        break;
      }
      columns = n;
      continue;
    }

    if (is_blank(text)) {
      if (!blank_line) blank_line = line_no;
      continue;
    }
    if (blank_line) {
      status = crater_fail(err, 2, "%s:%ld: blank line inside the data (blank lines may only end the file)",
                           path, blank_line);
      break;
    }

    char *fields[11];
    int n = split_fields(text, fields, 10);
    if (n != columns) {
      status = crater_fail(err, 2, "%s:%ld: expected %d columns, got %s%d", path, line_no,
                           columns, n > 10 ? "more than " : "", n > 10 ? 10 : n);
      break;
    }
    double values[10] = {0};
    for (int i = 0; i < n && status == 0; i++) {
      if (scene_parse_number(fields[i], strlen(fields[i]), &values[i]) != 0) {
        scene_quote_for_message(fields[i], strlen(fields[i]), shown, sizeof shown);
        status = crater_fail(err, 2, "%s:%ld: column %s: expected a number, got %s", path,
                             line_no, column_names[i], fields[i][0] ? shown : "nothing");
      }
    }
    if (status) break;
    if (!(values[3] > 0)) {
      status = crater_fail(err, 2, "%s:%ld: column r: radius must be positive, got %s", path,
                           line_no, fields[3]);
      break;
    }
    crater_array_push(x, values[0]);
    crater_array_push(y, values[1]);
    crater_array_push(z, values[2]);
    crater_array_push(r, values[3]);
    for (int i = 4; i < 10; i++) crater_array_push(v, values[i]);
  }
  if (status == 0 && ferror(fp))
    status = crater_fail(err, 2, "%s: cannot read: %s", path, strerror(errno));
  if (status == 0 && line_no == 0)
    status = crater_fail(err, 2, "%s:1: empty file, expected the header x,y,z,r", path);
  if (status == 0 && x.count == 0)
    status = crater_fail(err, 2, "%s:%ld: no particles after the header", path, line_no + 1);
  free(line);
  fclose(fp);

  if (status) {
    crater_array_free(x);
    crater_array_free(y);
    crater_array_free(z);
    crater_array_free(r);
    crater_array_free(v);
    return -1;
  }
  p->count = (int64_t)x.count;
  p->x = x.data;
  p->y = y.data;
  p->z = z.data;
  p->r = r.data;
  p->v = v.data;
  return 0;
}
