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
