/* The run directory as the viewer sees it: read only, re-read as a live run grows.
 *
 * Steps are the snapshot files' indices. The list comes from snapshots/snapshots.pvd, which
 * the run rewrites atomically after each new snapshot file is complete, so any listed step
 * can be read. The file of step k is always snapshots/snapshot_%06d.vtp built here from the
 * integer; the names inside the .pvd are never opened. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "util/run_files.h"
#include "view/viewer_internal.h"

#define MAX_INDEX_BYTES (64u << 20)
#define MAX_CSV_BYTES (512u << 20)
#define SERIES_MAX_POINTS 4000

static char *read_file(const char *path, size_t limit, size_t *size_out) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  size_t cap = 1 << 16, len = 0;
  char *buf = crater_alloc(cap);
  for (;;) {
    if (len + 1 >= cap) {
      if (cap >= limit) break;
      cap *= 2;
      buf = crater_realloc(buf, cap);
    }
    size_t got = fread(buf + len, 1, cap - len - 1, f);
    if (got == 0) break;
    len += got;
  }
  fclose(f);
  buf[len] = '\0';
  if (size_out) *size_out = len;
  return buf;
}

static void scene_name(const char *dir, char *out, size_t n) {
  char path[4200];
  crater_run_path(path, sizeof path, dir, CRATER_RUN_SCENE);
  char *text = read_file(path, 1 << 20, NULL);
  out[0] = '\0';
  if (text) {
    for (char *line = text; line && *line; line = strchr(line, '\n') ? strchr(line, '\n') + 1 : NULL) {
      if (strncmp(line, "name:", 5) != 0) continue;
      char *v = line + 5;
      while (*v == ' ' || *v == '\t') v++;
      size_t len = strcspn(v, "\r\n#");
      while (len > 0 && (v[len - 1] == ' ' || v[len - 1] == '\t')) len--;
      if (len >= 2 && (v[0] == '"' || v[0] == '\'') && v[len - 1] == v[0]) v++, len -= 2;
      if (len >= n) len = n - 1;
      memcpy(out, v, len);
      out[len] = '\0';
      break;
    }
    free(text);
  }
  if (!out[0]) {
    /* the folder's own name */
    size_t len = strlen(dir);
    while (len > 1 && dir[len - 1] == '/') len--;
    size_t start = len;
    while (start > 0 && dir[start - 1] != '/') start--;
    size_t k = len - start < n - 1 ? len - start : n - 1;
    memcpy(out, dir + start, k);
    out[k] = '\0';
  }
}

int viewer_run_open(viewer_run *run, const char *dir, crater_error *err) {
  memset(run, 0, sizeof *run);
  struct stat st;
  if (!dir || !*dir) return crater_fail(err, 2, "no run directory given");
  if (strlen(dir) >= sizeof run->dir - 64) return crater_fail(err, 2, "%s: path too long", dir);
  if (stat(dir, &st) != 0) return crater_fail(err, 2, "%s: %s", dir, strerror(errno));
  if (!S_ISDIR(st.st_mode)) return crater_fail(err, 2, "%s: not a directory", dir);
  char probe[4200], probe2[4200];
  crater_run_path(probe, sizeof probe, dir, CRATER_RUN_SCENE);
  crater_run_path(probe2, sizeof probe2, dir, CRATER_RUN_SNAPSHOTS);
  if (!crater_file_exists(probe) && !crater_file_exists(probe2))
    return crater_fail(err, 2, "%s: not a crater run directory (no scene.yaml, no snapshots/)", dir);
  snprintf(run->dir, sizeof run->dir, "%s", dir);
  scene_name(dir, run->name, sizeof run->name);
  pthread_mutex_init(&run->lock, NULL);
  pthread_mutex_init(&run->load_lock, NULL);
  viewer_run_refresh(run);
  return 0;
}

static void snapshot_unref(viewer_snapshot *s) {
  if (--s->refs == 0) {
    crater_snapshot_free(&s->snap);
    free(s);
  }
}

void viewer_run_close(viewer_run *run) {
  for (int k = 0; k < VIEWER_SNAPSHOT_CACHE; k++)
    if (run->cache[k]) snapshot_unref(run->cache[k]);
  free(run->times);
  free(run->numbers);
  pthread_mutex_destroy(&run->lock);
  pthread_mutex_destroy(&run->load_lock);
  memset(run, 0, sizeof *run);
}

int64_t viewer_run_refresh(viewer_run *run) {
  char path[4200];
  crater_run_path(path, sizeof path, run->dir, CRATER_RUN_SNAPSHOT_INDEX);
  struct stat st;
  pthread_mutex_lock(&run->lock);
  int64_t steps = run->steps;
  if (stat(path, &st) == 0 && S_ISREG(st.st_mode) &&
      (st.st_mtime != run->pvd_mtime || st.st_mtim.tv_nsec != run->pvd_mtime_ns || st.st_size != run->pvd_size)) {
    pthread_mutex_unlock(&run->lock);
    char *text = read_file(path, MAX_INDEX_BYTES, NULL);
    double *times = NULL;
    int64_t *numbers = NULL;
    int64_t n = text ? crater_pvd_parse_snapshots(text, &numbers, &times) : 0;
    free(text);
    pthread_mutex_lock(&run->lock);
    if (text) {
      free(run->times);
      free(run->numbers);
      run->times = times;
      run->numbers = numbers;
      run->steps = n;
      run->pvd_mtime = st.st_mtime;
      run->pvd_mtime_ns = st.st_mtim.tv_nsec;
      run->pvd_size = st.st_size;
    } else {
      free(times);
      free(numbers);
    }
    steps = run->steps;
  }
  pthread_mutex_unlock(&run->lock);
  return steps;
}

int64_t viewer_run_next_step(viewer_run *run, int64_t step) {
  viewer_run_refresh(run);
  int64_t next = -1;
  pthread_mutex_lock(&run->lock);
  for (int64_t k = 0; k < run->steps; k++)
    if (run->numbers[k] > step) {
      next = run->numbers[k];
      break;
    }
  pthread_mutex_unlock(&run->lock);
  return next;
}

void viewer_run_steps_json(viewer_run *run, vbuf *out) {
  viewer_run_refresh(run);
  char path[4200];
  crater_run_path(path, sizeof path, run->dir, CRATER_RUN_SUMMARY);
  int finished = crater_file_exists(path);
  pthread_mutex_lock(&run->lock);
  json_object *j = json_object_new_object(), *times = json_object_new_array(), *steps = json_object_new_array();
  json_object_object_add(j, "run", json_object_new_string(run->name));
  json_object_object_add(j, "finished", json_object_new_boolean(finished));
  json_object_object_add(j, "count", json_object_new_int64(run->steps));
  for (int64_t i = 0; i < run->steps; i++) json_object_array_add(times, vjson_number(run->times[i]));
  for (int64_t i = 0; i < run->steps; i++) json_object_array_add(steps, json_object_new_int64(run->numbers[i]));
  json_object_object_add(j, "times", times);
  json_object_object_add(j, "steps", steps);
  vbuf_json(out, j);
  pthread_mutex_unlock(&run->lock);
}

/* ---- CSV series ---- */
typedef struct csv_table {
  char *text;
  char *columns[64];
  int ncolumns;
  char *rows;              /* first data row */
} csv_table;

/* the finished file, else the one being written (its last line may be incomplete) */
static int csv_open(const viewer_run *run, crater_run_file name, csv_table *t) {
  memset(t, 0, sizeof *t);
  char path[4300];
  crater_run_path(path, sizeof path, run->dir, name);
  size_t size = 0;
  t->text = read_file(path, MAX_CSV_BYTES, &size);
  if (!t->text) {
    crater_run_partial_path(path, sizeof path, run->dir, name);
    t->text = read_file(path, MAX_CSV_BYTES, &size);
  }
  if (!t->text) return -1;
  /* drop an incomplete last line */
  char *last_nl = strrchr(t->text, '\n');
  if (!last_nl) {
    t->text[0] = '\0';
    return -1;
  }
  last_nl[1] = '\0';
  char *nl = strchr(t->text, '\n');
  *nl = '\0';
  if (nl > t->text && nl[-1] == '\r') nl[-1] = '\0';
  t->rows = nl + 1;
  for (char *c = t->text; c && t->ncolumns < 64;) {
    t->columns[t->ncolumns++] = c;
    char *comma = strchr(c, ',');
    if (comma) *comma = '\0', c = comma + 1;
    else c = NULL;
  }
  return 0;
}

static int csv_column(const csv_table *t, const char *name) {
  for (int k = 0; k < t->ncolumns; k++)
    if (!strcmp(t->columns[k], name)) return k;
  return -1;
}

/* reads the next row's fields (as numbers) into v; 0 at the end */
static int csv_next(char **cursor, double *v, int ncolumns) {
  char *p = *cursor;
  if (!p || !*p) return 0;
  char *end = strchr(p, '\n');
  if (end) *end = '\0';
  int k = 0;
  while (k < ncolumns) {
    char *stop;
    v[k] = strtod(p, &stop);
    if (stop == p) v[k] = NAN;
    k++;
    char *comma = strchr(p, ',');
    if (!comma) break;
    p = comma + 1;
  }
  for (; k < ncolumns; k++) v[k] = NAN;
  *cursor = end ? end + 1 : NULL;
  return 1;
}

void viewer_run_series_json(viewer_run *run, vbuf *out) {
  csv_table t;
  double v[64];
  json_object *j = json_object_new_object(), *blows = json_object_new_array();
  if (csv_open(run, CRATER_RUN_BLOWS, &t) == 0) {
    int cb = csv_column(&t, "blow"), cd = csv_column(&t, "crater_depth"), cp = csv_column(&t, "peak_stress"),
        cr = csv_column(&t, "br");
    for (char *cur = t.rows; cb >= 0 && cd >= 0 && csv_next(&cur, v, t.ncolumns);) {
      json_object *row = json_object_new_object();
      json_object_object_add(row, "blow", vjson_number(v[cb]));
      json_object_object_add(row, "crater_depth", vjson_number(v[cd]));
      json_object_object_add(row, "peak_stress", vjson_number(cp >= 0 ? v[cp] : NAN));
      json_object_object_add(row, "br", vjson_number(cr >= 0 ? v[cr] : NAN));
      json_object_array_add(blows, row);
    }
  }
  free(t.text);
  json_object_object_add(j, "blows", blows);
  json_object *stress = json_object_new_object(), *tv = json_object_new_array(), *sv = json_object_new_array();
  if (csv_open(run, CRATER_RUN_TIMESERIES, &t) == 0) {
    int ct = csv_column(&t, "t"), cs = csv_column(&t, "hammer_stress");
    CRATER_ARRAY(double) ts = {0};
    CRATER_ARRAY(double) ss = {0};
    for (char *cur = t.rows; ct >= 0 && cs >= 0 && csv_next(&cur, v, t.ncolumns);) {
      crater_array_push(ts, v[ct]);
      crater_array_push(ss, v[cs]);
    }
    /* too many points for a plot: keep each bucket's first point and its peak, so the
     * impacts' spikes survive */
    size_t n = ts.count, buckets = n > SERIES_MAX_POINTS ? SERIES_MAX_POINTS / 2 : n;
    for (size_t b = 0; b < buckets; b++) {
      size_t lo = b * n / buckets, hi = (b + 1) * n / buckets;
      size_t peak = lo;
      for (size_t i = lo; i < hi; i++)
        if (ss.data[i] > ss.data[peak]) peak = i;
      size_t pick[2] = {lo, peak};
      for (int k = 0; k < (peak != lo ? 2 : 1); k++) {
        json_object_array_add(tv, vjson_number(ts.data[pick[k]]));
        json_object_array_add(sv, vjson_number(ss.data[pick[k]]));
      }
    }
    crater_array_free(ts);
    crater_array_free(ss);
  }
  free(t.text);
  json_object_object_add(stress, "t", tv);
  json_object_object_add(stress, "v", sv);
  json_object_object_add(j, "stress", stress);
  vbuf_json(out, j);
}

/* ---- snapshots ---- */
static viewer_snapshot *cache_find(viewer_run *run, int64_t index, const struct stat *st) {
  for (int k = 0; k < VIEWER_SNAPSHOT_CACHE; k++) {
    viewer_snapshot *c = run->cache[k];
    if (c && c->index == index && c->mtime == st->st_mtime && c->mtime_ns == st->st_mtim.tv_nsec &&
        c->size == st->st_size) {
      c->refs++;
      c->last_use = ++run->clock;
      return c;
    }
  }
  return NULL;
}

viewer_snapshot *viewer_run_snapshot_or_abort(viewer_run *run, int64_t index, int (*abort_load)(void *), void *ctx,
                                              int *aborted, crater_error *err) {
  if (aborted) *aborted = 0;
  int64_t steps = viewer_run_refresh(run);
  pthread_mutex_lock(&run->lock);
  int listed = 0;
  for (int64_t k = steps - 1; k >= 0 && !listed; k--) listed = run->numbers[k] == index;
  int64_t first = steps ? run->numbers[0] : 0, last = steps ? run->numbers[steps - 1] : 0;
  pthread_mutex_unlock(&run->lock);
  if (!listed) {
    if (!steps) return crater_fail(err, 2, "no step %lld (the run has no snapshots yet)", (long long)index), NULL;
    return crater_fail(err, 2, "no step %lld (the run's %lld snapshots are at output steps %lld..%lld)",
                       (long long)index, (long long)steps, (long long)first, (long long)last), NULL;
  }
  char path[4300];
  crater_run_snapshot_path(path, sizeof path, run->dir, index);
  struct stat st;
  if (stat(path, &st) != 0 || !S_ISREG(st.st_mode))
    return crater_fail(err, 1, "step %lld: snapshot file missing", (long long)index), NULL;
  /* a hit needs only the short lock; a miss waits for the loads before it, which may have
   * brought this step in, or made the request stale */
  pthread_mutex_lock(&run->lock);
  viewer_snapshot *hit = cache_find(run, index, &st);
  pthread_mutex_unlock(&run->lock);
  if (hit) return hit;
  pthread_mutex_lock(&run->load_lock);
  pthread_mutex_lock(&run->lock);
  hit = cache_find(run, index, &st);
  pthread_mutex_unlock(&run->lock);
  if (hit) {
    pthread_mutex_unlock(&run->load_lock);
    return hit;
  }
  if (abort_load && abort_load(ctx)) {
    pthread_mutex_unlock(&run->load_lock);
    if (aborted) *aborted = 1;
    return crater_fail(err, 1, "superseded before loading"), NULL;
  }
  viewer_snapshot *s = crater_calloc(1, sizeof *s);
  crater_error load_err = {0};
  if (crater_vtp_read(path, &s->snap, &load_err) != 0) {
    pthread_mutex_unlock(&run->load_lock);
    free(s);
    crater_fail(err, 1, "step %lld: cannot read its snapshot: %s", (long long)index, load_err.msg);
    return NULL;
  }
  /* the contact network beside it, when the run wrote one (the force chains) */
  char contacts[4300];
  crater_run_contacts_path(contacts, sizeof contacts, run->dir, index);
  if (crater_file_exists(contacts) && crater_vtp_read_contacts(contacts, &s->snap, &load_err) != 0) {
    pthread_mutex_unlock(&run->load_lock);
    crater_snapshot_free(&s->snap);
    free(s);
    crater_fail(err, 1, "step %lld: cannot read its contacts: %s", (long long)index, load_err.msg);
    return NULL;
  }
  s->index = index;
  s->mtime = st.st_mtime;
  s->mtime_ns = st.st_mtim.tv_nsec;
  s->size = st.st_size;
  s->refs = 2; /* the cache's and the caller's */
  pthread_mutex_lock(&run->lock);
  s->last_use = ++run->clock;
  int slot = 0;
  for (int k = 0; k < VIEWER_SNAPSHOT_CACHE; k++) {
    if (!run->cache[k]) {
      slot = k;
      break;
    }
    if (run->cache[k]->last_use < run->cache[slot]->last_use) slot = k;
  }
  if (run->cache[slot]) snapshot_unref(run->cache[slot]);
  run->cache[slot] = s;
  pthread_mutex_unlock(&run->lock);
  pthread_mutex_unlock(&run->load_lock);
  return s;
}

viewer_snapshot *viewer_run_snapshot(viewer_run *run, int64_t index, crater_error *err) {
  return viewer_run_snapshot_or_abort(run, index, NULL, NULL, NULL, err);
}

void viewer_snapshot_release(viewer_run *run, viewer_snapshot *s) {
  if (!s) return;
  pthread_mutex_lock(&run->lock);
  snapshot_unref(s);
  pthread_mutex_unlock(&run->lock);
}
