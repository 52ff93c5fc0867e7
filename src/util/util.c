#define _POSIX_C_SOURCE 200809L
#include "util/util.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

int crater_fail(crater_error *err, int code, const char *fmt, ...) {
  if (err) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err->msg, sizeof err->msg, fmt, ap);
    va_end(ap);
    err->code = code;
  }
  return -1;
}

static void out_of_memory(size_t bytes) {
  fprintf(stderr, "crater: out of memory (%zu bytes)\n", bytes);
  abort();
}

void *crater_alloc(size_t bytes) {
  void *p = malloc(bytes ? bytes : 1);
  if (!p) out_of_memory(bytes);
  return p;
}

void *crater_realloc(void *p, size_t bytes) {
  void *q = realloc(p, bytes ? bytes : 1);
  if (!q) out_of_memory(bytes);
  return q;
}

void *crater_calloc(size_t n, size_t size) {
  void *p = calloc(n ? n : 1, size ? size : 1);
  if (!p) out_of_memory(n * size);
  return p;
}

char *crater_strdup(const char *s) {
  size_t n = strlen(s) + 1;
  char *d = crater_alloc(n);
  memcpy(d, s, n);
  return d;
}

static uint64_t splitmix64(uint64_t *x) {
  uint64_t z = (*x += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

void crater_rng_init(crater_rng *rng, uint64_t seed, uint64_t stream) {
  uint64_t x = seed ^ (stream * 0xd1342543de82ef95ull);
  for (int i = 0; i < 4; i++) rng->s[i] = splitmix64(&x);
}

static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

uint64_t crater_rng_next(crater_rng *rng) {
  uint64_t *s = rng->s;
  uint64_t result = rotl(s[1] * 5, 7) * 9;
  uint64_t t = s[1] << 17;
  s[2] ^= s[0];
  s[3] ^= s[1];
  s[1] ^= s[2];
  s[0] ^= s[3];
  s[2] ^= t;
  s[3] = rotl(s[3], 45);
  return result;
}

double crater_rng_uniform(crater_rng *rng) {
  return (double)(crater_rng_next(rng) >> 11) * 0x1.0p-53;
}

uint64_t crater_fnv64(uint64_t h, const void *data, size_t n) {
  const unsigned char *c = data;
  for (size_t i = 0; i < n; i++) h = (h ^ c[i]) * 0x100000001b3ull;
  return h;
}

double crater_wall_seconds(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

char *crater_fmt_double(char buf[32], double x) {
  for (int digits = 15; digits <= 17; digits++) {
    snprintf(buf, 32, "%.*g", digits, x);
    if (digits == 17 || strtod(buf, NULL) == x) break;
  }
  return buf;
}

char *crater_temp_path(char *buf, size_t n, const char *path) {
  snprintf(buf, n, "%s.tmp.%ld", path, (long)getpid());
  return buf;
}

int crater_temp_clean(const char *dir) {
  DIR *d = opendir(dir);
  if (!d) return 0;
  int removed = 0;
  for (struct dirent *e; (e = readdir(d));) {
    const char *tmp = strstr(e->d_name, ".tmp.");
    if (!tmp || tmp == e->d_name || !tmp[5] || strspn(tmp + 5, "0123456789") != strlen(tmp + 5)) continue;
    char path[4096 + 256];
    snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
    if (unlink(path) == 0) removed++;
  }
  closedir(d);
  return removed;
}

int crater_afile_open(crater_afile *f, const char *path, crater_error *err) {
  memset(f, 0, sizeof *f);
  /* the rename at commit replaces whatever is there: never a device, a pipe or a folder
   * (run as root, "-o /dev/null" would otherwise turn /dev/null into a file) */
  struct stat st;
  if (stat(path, &st) == 0 && !S_ISREG(st.st_mode))
    return crater_fail(err, 2, "%s: exists and is not a regular file; not replacing it", path);
  snprintf(f->path, sizeof f->path, "%s", path);
  crater_temp_path(f->tmp, sizeof f->tmp, path);
  f->fp = fopen(f->tmp, "wb");
  if (!f->fp) return crater_fail(err, 1, "%s: cannot write: %s", f->tmp, strerror(errno));
  return 0;
}

int crater_afile_commit(crater_afile *f, crater_error *err) {
  if (!f->fp) return crater_fail(err, 1, "%s: not open", f->path);
  int bad = fflush(f->fp) != 0 || ferror(f->fp);
  if (!bad) bad = fsync(fileno(f->fp)) != 0;
  bad |= fclose(f->fp) != 0;
  f->fp = NULL;
  if (bad) {
    unlink(f->tmp);
    return crater_fail(err, 1, "%s: write failed: %s", f->path, strerror(errno));
  }
  if (rename(f->tmp, f->path) != 0) {
    int e = errno;
    unlink(f->tmp);
    return crater_fail(err, 1, "%s: cannot replace: %s", f->path, strerror(e));
  }
  return 0;
}

void crater_afile_abort(crater_afile *f) {
  if (f->fp) fclose(f->fp);
  f->fp = NULL;
  if (f->tmp[0]) unlink(f->tmp);
}

int crater_mkdir_p(const char *path, crater_error *err) {
  char buf[4096];
  snprintf(buf, sizeof buf, "%s", path);
  for (char *p = buf + 1; *p; p++) {
    if (*p != '/') continue;
    *p = 0;
    if (mkdir(buf, 0777) != 0 && errno != EEXIST)
      return crater_fail(err, 1, "%s: cannot create folder: %s", buf, strerror(errno));
    *p = '/';
  }
  if (mkdir(buf, 0777) != 0 && errno != EEXIST)
    return crater_fail(err, 1, "%s: cannot create folder: %s", buf, strerror(errno));
  return 0;
}

/* the first number in a file, after `key` when one is given; -1 when there is none */
static int64_t number_in(const char *path, const char *key) {
  char *text = crater_read_file(path, NULL);
  if (!text) return -1;
  const char *at = key ? strstr(text, key) : text;
  long long v = -1;
  if (at && sscanf(at + (key ? strlen(key) : 0), "%lld", &v) != 1) v = -1;
  free(text);
  return (int64_t)v;
}

/* The line of /proc/self/cgroup for `controller` ("0::" for v2, ":memory:" for v1): the
 * group's path (empty for the root); 0 when there is none. */
static int cgroup_of(const char *controller, char *group, size_t n) {
  char *self = crater_read_file("/proc/self/cgroup", NULL), *line = self ? strstr(self, controller) : NULL;
  int found = line != NULL;
  group[0] = 0;
  if (line) {
    const char *at = line + strlen(controller);
    size_t len = strcspn(at, "\n");
    if (len >= n) len = n - 1;
    memcpy(group, at, len), group[len] = 0;
  }
  free(self);
  if (!strcmp(group, "/")) group[0] = 0;
  return found;
}

/* What is left under a cgroup's limit: the files limit and used of its folder below mount.
 * A container mounts its own group as the root, so the path's leading folders are dropped
 * until it names a folder that is there. -1 when there is no limit or it cannot be read. */
static int64_t cgroup_left(const char *controller, const char *mount, const char *limit_file, const char *used_file) {
  char group[1024], path[1300];
  if (!cgroup_of(controller, group, sizeof group)) return -1;
  const char *tail = group;
  for (;;) {
    snprintf(path, sizeof path, "%s%s/%s", mount, tail, limit_file);
    if (crater_file_exists(path) || !*tail) break;
    const char *next = strchr(tail + 1, '/');
    tail = next ? next : "";
  }
  memmove(group, tail, strlen(tail) + 1);
  int64_t limit = number_in(path, NULL); /* v2's "max" reads as no number */
  snprintf(path, sizeof path, "%s%s/%s", mount, group, used_file);
  int64_t used = number_in(path, NULL);
  /* v1 says "no limit" with a huge number (a page-aligned LONG_MAX) */
  if (limit < 0 || used < 0 || limit >= ((int64_t)1 << 60)) return -1;
  return limit > used ? limit - used : 0;
}

int64_t crater_memory_available(void) {
  const char *told = getenv("CRATER_MEMORY_AVAILABLE");
  if (told && *told) {
    char *end;
    long long v = strtoll(told, &end, 10);
    if (*end == 0 && v >= 0) return (int64_t)v;
  }
  int64_t kb = number_in("/proc/meminfo", "MemAvailable:");
  int64_t avail = kb >= 0 ? kb * 1024 : -1;
  const int64_t left[] = {cgroup_left("0::", "/sys/fs/cgroup", "memory.max", "memory.current"),
                          cgroup_left(":memory:", "/sys/fs/cgroup/memory", "memory.limit_in_bytes", "memory.usage_in_bytes")};
  for (int k = 0; k < 2; k++)
    if (left[k] >= 0 && (avail < 0 || left[k] < avail)) avail = left[k];
  return avail;
}

int crater_file_exists(const char *path) {
  struct stat st;
  return stat(path, &st) == 0;
}

void crater_path_join(char *out, size_t n, const char *dir, const char *rel) {
  if (rel[0] == '/' || !dir || !dir[0] || strcmp(dir, ".") == 0)
    snprintf(out, n, "%s", rel);
  else
    snprintf(out, n, "%s/%s", dir, rel);
}

void crater_path_dirname(char *out, size_t n, const char *path) {
  const char *slash = strrchr(path, '/');
  if (!slash) snprintf(out, n, ".");
  else if (slash == path) snprintf(out, n, "/");
  else snprintf(out, n, "%.*s", (int)(slash - path), path);
}

char *crater_read_file(const char *path, size_t *length) {
  FILE *fp = fopen(path, "rb");
  if (!fp) return NULL;
  size_t cap = 4096, len = 0, n;
  char *text = crater_alloc(cap);
  while ((n = fread(text + len, 1, cap - len - 1, fp)) > 0) {
    len += n;
    if (cap - len - 1 == 0) text = crater_realloc(text, cap *= 2);
  }
  int bad = ferror(fp);
  fclose(fp);
  if (bad) {
    free(text);
    return NULL;
  }
  text[len] = 0;
  if (length) *length = len;
  return text;
}

int crater_dir_is_empty(const char *path) {
  DIR *d = opendir(path);
  if (!d) return 1;
  struct dirent *e;
  int empty = 1;
  while ((e = readdir(d)))
    if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) empty = 0;
  closedir(d);
  return empty;
}

void crater_csv_text(FILE *fp, const char *s) {
  if (!strpbrk(s, ",\"\n\r")) {
    fputs(s, fp);
    return;
  }
  fputc('"', fp);
  for (; *s; s++) {
    if (*s == '"') fputc('"', fp);
    fputc(*s, fp);
  }
  fputc('"', fp);
}
