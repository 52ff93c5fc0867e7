/* Numeric CSV tables (the run's timeseries.csv, blows.csv and psd.csv): a header row of
 * column names, then rows of numbers. Text that is not a number ("nan", "", "false") reads
 * as NaN, so a reader never fails on a column it does not use. */
#ifndef CRATER_STUDY_TABLE_H
#define CRATER_STUDY_TABLE_H

#include <stdint.h>

#include "util/util.h"

typedef struct crater_table {
  int ncols;
  char **names;       /* (ncols) */
  int64_t nrows;
  double *data;       /* (nrows x ncols), row-major */
  char *header;       /* the header line as read, without the newline */
} crater_table;

/* Reads PATH; a missing or unreadable file is an error (code 1), a file with only a header
 * gives nrows = 0. */
int crater_table_read(crater_table *t, const char *path, crater_error *err);
void crater_table_free(crater_table *t);
/* Index of the named column, or -1. */
int crater_table_column(const crater_table *t, const char *name);
static inline double crater_table_at(const crater_table *t, int64_t row, int col) {
  return t->data[row * t->ncols + col];
}
/* Copies one column into a new array (malloc'd, nrows values); NULL for an unknown name. */
double *crater_table_copy_column(const crater_table *t, const char *name);

#endif
