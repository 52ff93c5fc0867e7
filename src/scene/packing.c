/* particles.file: a CSV packing whose header names its columns: x,y,z,r in any order, and
 * optionally the velocity group vx,vy,vz and the spin group wx,wy,wz (each whole or absent).
 * The format is strict (no comments, no quoting, one header) so that a typo is reported
 * with its line and column instead of silently becoming a zero. Blank lines may end the
 * file but not interrupt the data.
 *
 * crater_packing_check() then checks the grains for sense against the scene's container:
 * radii in a physical range, every grain inside, no two grains overlapping by more than a
 * small fraction of a radius. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "scene/scene_private.h"

enum { COLUMNS = 10 };
static const char *const column_names[COLUMNS] = {"x", "y", "z", "r", "vx", "vy", "vz", "wx", "wy", "wz"};

/* A packing is text of about 60 bytes a grain: a gigabyte is some 15 million grains. */
#define PACKING_BYTES_MAX (1LL << 30)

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

/* Reads the header: which_column[c] is the packing column (0..9) of CSV column c. */
static int read_header(char *text, const char *path, int which_column[COLUMNS], int *columns,
                       int *has_velocity, int *has_spin, crater_error *err) {
  char shown[96];
  if (is_blank(text))
    return crater_fail(err, 2, "%s:1: header must name the columns x,y,z,r (and optionally "
                       "vx,vy,vz and wx,wy,wz), got an empty line", path);
  char *fields[COLUMNS + 1];
  int n = split_fields(text, fields, COLUMNS);
  if (n > COLUMNS)
    return crater_fail(err, 2, "%s:1: more than %d columns in the header (x,y,z,r,vx,vy,vz,wx,wy,wz)",
                       path, COLUMNS);
  int seen[COLUMNS];
  for (int k = 0; k < COLUMNS; k++) seen[k] = -1;
  for (int c = 0; c < n; c++) {
    int k = 0;
    while (k < COLUMNS && strcmp(fields[c], column_names[k])) k++;
    scene_quote_for_message(fields[c], strlen(fields[c]), shown, sizeof shown);
    if (k == COLUMNS)
      return crater_fail(err, 2, "%s:1: column %d: unknown column %s (known: "
                         "x,y,z,r,vx,vy,vz,wx,wy,wz)", path, c + 1, fields[c][0] ? shown : "\"\"");
    if (seen[k] >= 0)
      return crater_fail(err, 2, "%s:1: column %d: %s repeated (first given as column %d)", path,
                         c + 1, shown, seen[k] + 1);
    seen[k] = c;
    which_column[c] = k;
  }
  for (int k = 0; k < 4; k++)
    if (seen[k] < 0)
      return crater_fail(err, 2, "%s:1: header has no column %s (x,y,z,r are required)", path,
                         column_names[k]);
  /* a group is whole or absent, so a missing vz never silently becomes 0 */
  for (int group = 4; group < COLUMNS; group += 3) {
    int given = (seen[group] >= 0) + (seen[group + 1] >= 0) + (seen[group + 2] >= 0);
    if (given != 0 && given != 3) {
      int missing = seen[group] < 0 ? group : seen[group + 1] < 0 ? group + 1 : group + 2;
      return crater_fail(err, 2, "%s:1: header has no column %s: give %s,%s,%s together or "
                         "none of them", path, column_names[missing], column_names[group],
                         column_names[group + 1], column_names[group + 2]);
    }
  }
  *columns = n;
  *has_velocity = seen[4] >= 0;
  *has_spin = seen[7] >= 0;
  return 0;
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
  /* a device or a folder is not a packing: /dev/zero would be read until memory runs out */
  struct stat st;
  if (fstat(fileno(fp), &st) != 0) {
    int saved = errno;
    fclose(fp);
    return crater_fail(err, 2, "%s: cannot read: %s", path, strerror(saved));
  }
  if (!S_ISREG(st.st_mode)) {
    fclose(fp);
    return crater_fail(err, 2, "%s: not a regular file (a packing is a CSV file)", path);
  }
  if (st.st_size > PACKING_BYTES_MAX) {
    fclose(fp);
    return crater_fail(err, 2, "%s: %lld bytes: larger than the %lld bytes a packing may have",
                       path, (long long)st.st_size, PACKING_BYTES_MAX);
  }

  CRATER_ARRAY(double) x = {0}, y = {0}, z = {0}, r = {0}, v = {0};
  char *line = NULL;
  size_t line_cap = 0;
  ssize_t got;
  long line_no = 0, blank_line = 0;
  int columns = 0, status = 0, has_velocity = 0, has_spin = 0;
  int which_column[COLUMNS];
  long long bytes = 0;

  while ((got = getline(&line, &line_cap, fp)) >= 0) {
    line_no++;
    bytes += got;
    if (bytes > PACKING_BYTES_MAX) { /* the file grew while it was read */
      status = crater_fail(err, 2, "%s:%ld: larger than the %lld bytes a packing may have", path,
                           line_no, PACKING_BYTES_MAX);
      break;
    }
    while (got > 0 && (line[got - 1] == '\n' || line[got - 1] == '\r')) line[--got] = 0;
    char *text = line;
    if (line_no == 1 && !memcmp(text, "\xef\xbb\xbf", 3)) text += 3; /* UTF-8 byte order mark */
    if ((size_t)got != strlen(line)) {
      status = crater_fail(err, 2, "%s:%ld: NUL byte (a packing is text)", path, line_no);
      break;
    }
    char shown[96];

    if (line_no == 1) {
      status = read_header(text, path, which_column, &columns, &has_velocity, &has_spin, err);
      if (status) break;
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

    char *fields[COLUMNS + 1];
    int n = split_fields(text, fields, COLUMNS);
    if (n != columns) {
      status = crater_fail(err, 2, "%s:%ld: expected %d columns, got %s%d", path, line_no,
                           columns, n > COLUMNS ? "more than " : "", n > COLUMNS ? COLUMNS : n);
      break;
    }
    double values[COLUMNS] = {0};
    for (int c = 0; c < n && status == 0; c++) {
      int k = which_column[c];
      if (scene_parse_number(fields[c], strlen(fields[c]), &values[k]) != 0) {
        scene_quote_for_message(fields[c], strlen(fields[c]), shown, sizeof shown);
        status = crater_fail(err, 2, "%s:%ld: column %s: expected a number, got %s", path,
                             line_no, column_names[k], fields[c][0] ? shown : "nothing");
      }
    }
    if (status) break;
    if (!(values[3] > 0)) {
      int c = 0;
      while (which_column[c] != 3) c++;
      status = crater_fail(err, 2, "%s:%ld: column r: radius must be positive, got %s", path,
                           line_no, fields[c]);
      break;
    }
    crater_array_push(x, values[0]);
    crater_array_push(y, values[1]);
    crater_array_push(z, values[2]);
    crater_array_push(r, values[3]);
    for (int k = 4; k < COLUMNS; k++) crater_array_push(v, values[k]);
  }
  if (status == 0 && ferror(fp))
    status = crater_fail(err, 2, "%s: cannot read: %s", path, strerror(errno));
  if (status == 0 && line_no == 0)
    status = crater_fail(err, 2, "%s:1: empty file, expected the header x,y,z,r", path);
  if (status == 0 && x.count == 0)
    status = crater_fail(err, 2, "%s:%ld: no particles after the header", path, line_no + 1);
  free(line);
  fclose(fp);
  (void)has_velocity;
  (void)has_spin;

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

/* ---- sense ---- */

/* A grain may press into a wall, the platen or another grain by this fraction of its (the
 * smaller) radius: a settled bed overlaps by well under 1 %, two grains put at one place by
 * 200 %. */
#define OVERLAP_ACCEPTED 0.05
/* The smallest radius, as a fraction of the container diameter: below it a bed of any
 * useful height has more grains than a run can hold, and the time step goes to zero. */
#define RADIUS_MIN_FRACTION 1e-5
/* Grains may start above the open top (a column that settles into the container), but not
 * further up than this many container heights. */
#define HEIGHTS_ABOVE_MAX 10.0

static uint64_t cell_hash(double x, double y, double z, double inv_cell, int dx, int dy, int dz) {
  uint64_t ix = (uint64_t)((int64_t)floor(x * inv_cell) + dx);
  uint64_t iy = (uint64_t)((int64_t)floor(y * inv_cell) + dy);
  uint64_t iz = (uint64_t)((int64_t)floor(z * inv_cell) + dz);
  return (ix * 73856093u) ^ (iy * 19349663u) ^ (iz * 83492791u);
}

int crater_packing_check(const crater_packing *p, const crater_scene *s, const char *path,
                         crater_error *err) {
  double wall = 0.5 * s->container_diameter, height = s->container_height;
  double r_lo = fmax(1e-6, RADIUS_MIN_FRACTION * s->container_diameter);
  double r_hi = 0.5 * fmin(s->container_diameter, height);
  double r_max = 0.0;
  char a[32], b[32], c[32];
  for (int64_t k = 0; k < p->count; k++) {
    long long line = (long long)k + 2, id = (long long)k;
    double x = p->x[k], y = p->y[k], z = p->z[k], r = p->r[k], tol = OVERLAP_ACCEPTED * r;
    if (!(r >= r_lo && r < r_hi))
      return crater_fail(err, 2, "%s:%lld: column r: radius %s m is outside [%.4g, %.4g) m (at least "
                         "%g container diameters; the grain must fit in the container)", path, line,
                         crater_fmt_double(a, r), r_lo, r_hi, RADIUS_MIN_FRACTION);
    if (!(hypot(x, y) + r <= wall + tol))
      return crater_fail(err, 2, "%s:%lld: grain %lld at x = %s, y = %s lies outside the container "
                         "wall (container.diameter %s)", path, line, id, crater_fmt_double(a, x),
                         crater_fmt_double(b, y), crater_fmt_double(c, s->container_diameter));
    if (!(z - r >= -tol))
      return crater_fail(err, 2, "%s:%lld: grain %lld at z = %s lies below the platen (z = 0)",
                         path, line, id, crater_fmt_double(a, z));
    if (!(z <= HEIGHTS_ABOVE_MAX * height))
      return crater_fail(err, 2, "%s:%lld: grain %lld at z = %s is more than %g container heights "
                         "above the platen (container.height %s)", path, line, id,
                         crater_fmt_double(a, z), HEIGHTS_ABOVE_MAX, crater_fmt_double(b, height));
    if (r > r_max) r_max = r;
  }

  /* overlaps: grains binned by a hashed cell grid of cells one largest diameter wide; the
   * first pair reported is the one whose later grain comes first, with its earliest partner */
  size_t buckets = 64;
  while (buckets < 2 * (size_t)p->count) buckets *= 2;
  int64_t *start = crater_alloc((buckets + 1) * sizeof *start);
  int64_t *order = crater_alloc((size_t)p->count * sizeof *order);
  memset(start, 0, (buckets + 1) * sizeof *start);
  double inv_cell = 1.0 / (2.0 * r_max);
  for (int64_t k = 0; k < p->count; k++)
    start[(cell_hash(p->x[k], p->y[k], p->z[k], inv_cell, 0, 0, 0) & (buckets - 1)) + 1]++;
  for (size_t q = 0; q < buckets; q++) start[q + 1] += start[q];
  int64_t *fill = crater_alloc(buckets * sizeof *fill);
  memcpy(fill, start, buckets * sizeof *fill);
  for (int64_t k = 0; k < p->count; k++)
    order[fill[cell_hash(p->x[k], p->y[k], p->z[k], inv_cell, 0, 0, 0) & (buckets - 1)]++] = k;
  free(fill);

  int status = 0;
  for (int64_t j = 0; j < p->count && !status; j++) {
    int64_t first = -1;
    double first_overlap = 0.0;
    for (int dz = -1; dz <= 1; dz++)
      for (int dy = -1; dy <= 1; dy++)
        for (int dx = -1; dx <= 1; dx++) {
          size_t q = cell_hash(p->x[j], p->y[j], p->z[j], inv_cell, dx, dy, dz) & (buckets - 1);
          for (int64_t m = start[q]; m < start[q + 1]; m++) {
            int64_t i = order[m];
            if (i >= j || (first >= 0 && i >= first)) continue;
            double ex = p->x[j] - p->x[i], ey = p->y[j] - p->y[i], ez = p->z[j] - p->z[i];
            double overlap = p->r[i] + p->r[j] - sqrt(ex * ex + ey * ey + ez * ez);
            if (overlap > OVERLAP_ACCEPTED * fmin(p->r[i], p->r[j])) first = i, first_overlap = overlap;
          }
        }
    if (first >= 0)
      status = crater_fail(err, 2, "%s:%lld: grains %lld and %lld (lines %lld and %lld) overlap by "
                           "%.4g m, %.1f %% of the smaller radius (at most %g %% is accepted)", path,
                           (long long)j + 2, (long long)first, (long long)j, (long long)first + 2,
                           (long long)j + 2, first_overlap,
                           100.0 * first_overlap / fmin(p->r[first], p->r[j]),
                           100.0 * OVERLAP_ACCEPTED);
  }
  free(start);
  free(order);
  return status;
}
