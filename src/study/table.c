#define _POSIX_C_SOURCE 200809L
#include "study/table.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void chomp(char *line) {
  size_t n = strlen(line);
  while (n && (line[n - 1] == '\n' || line[n - 1] == '\r')) line[--n] = 0;
}

int crater_table_read(crater_table *t, const char *path, crater_error *err) {
  memset(t, 0, sizeof *t);
  FILE *fp = fopen(path, "rb");
  if (!fp) return crater_fail(err, 1, "%s: cannot read: %s", path, strerror(errno));
  char *line = NULL;
  size_t cap = 0;
  if (getline(&line, &cap, fp) < 0) {
    free(line);
    fclose(fp);
    return crater_fail(err, 1, "%s: empty file (no header)", path);
  }
  chomp(line);
  t->header = crater_strdup(line);
  t->ncols = 1;
  for (const char *c = line; *c; c++) t->ncols += *c == ',';
  t->names = crater_alloc((size_t)t->ncols * sizeof(char *));
  char *save = NULL, *tok = strtok_r(line, ",", &save);
  for (int k = 0; k < t->ncols; k++) {
    t->names[k] = crater_strdup(tok ? tok : "");
    tok = strtok_r(NULL, ",", &save);
  }
  size_t rows_cap = 0;
  while (getline(&line, &cap, fp) >= 0) {
    chomp(line);
    if (!line[0]) continue;
    if ((size_t)t->nrows + 1 > rows_cap) {
      rows_cap = rows_cap ? 2 * rows_cap : 256;
      t->data = crater_realloc(t->data, rows_cap * (size_t)t->ncols * sizeof(double));
    }
    double *row = t->data + t->nrows * t->ncols;
    const char *c = line;
    for (int k = 0; k < t->ncols; k++) {
      char *end = NULL;
      double v = strtod(c, &end);
      if (end == c || (*end && *end != ',')) v = NAN;
      row[k] = v;
      const char *comma = strchr(c, ',');
      c = comma ? comma + 1 : c + strlen(c);
    }
    t->nrows++;
  }
  free(line);
  fclose(fp);
  return 0;
}

void crater_table_free(crater_table *t) {
  for (int k = 0; k < t->ncols; k++) free(t->names[k]);
  free(t->names);
  free(t->data);
  free(t->header);
  memset(t, 0, sizeof *t);
}

int crater_table_column(const crater_table *t, const char *name) {
  for (int k = 0; k < t->ncols; k++)
    if (!strcmp(t->names[k], name)) return k;
  return -1;
}

double *crater_table_copy_column(const crater_table *t, const char *name) {
  int col = crater_table_column(t, name);
  if (col < 0) return NULL;
  double *out = crater_alloc((size_t)(t->nrows > 0 ? t->nrows : 1) * sizeof(double));
  for (int64_t r = 0; r < t->nrows; r++) out[r] = crater_table_at(t, r, col);
  return out;
}
