/* The benchmark's default bed, shipped inside the binary so that the first `crater bench` on a
 * new machine times the engine within seconds instead of settling for a quarter of an hour.
 *
 * It is the bed `crater bench` settles itself (deterministic: the same bits at any thread
 * count), written by `crater bench --write-bed FILE` from that settled state: the grains'
 * centres rounded to BED_QUANTUM, as three columns of little-endian int32 (all x, then all y,
 * then all z), compressed by zlib. The header holds the FNV-1a 64 of the bench's cache key
 * (the bed-defining scene keys and the bench's own constants), so a build whose benchmark bed
 * differs does not use it. Rounding moves a grain by at most 0.05 um, a thousandth of a
 * typical overlap (about 50 um under the bed's weight); velocities are not stored, and the
 * bench's untimed warm-up steps rebuild the contacts' history from the positions.
 *
 * Layout: "crater-bench-bed 1\n", then uint64 key hash, int64 count, double radius, double
 * quantum, uint64 compressed bytes (little-endian), then the zlib stream. */
#include "app/bench_bed.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#include "util/util.h"

#define BED_MAGIC "crater-bench-bed 1\n"
#define BED_QUANTUM 1e-7 /* m */
#define BED_HEADER (sizeof BED_MAGIC - 1 + 5 * 8)

static void put_u64(unsigned char *p, uint64_t v) {
  for (int k = 0; k < 8; k++) p[k] = (unsigned char)(v >> (8 * k));
}
static uint64_t get_u64(const unsigned char *p) {
  uint64_t v = 0;
  for (int k = 0; k < 8; k++) v |= (uint64_t)p[k] << (8 * k);
  return v;
}
static void put_f64(unsigned char *p, double x) {
  uint64_t v;
  memcpy(&v, &x, 8);
  put_u64(p, v);
}
static double get_f64(const unsigned char *p) {
  uint64_t v = get_u64(p);
  double x;
  memcpy(&x, &v, 8);
  return x;
}

int bench_bed_write(const crater_state *state, uint64_t key_hash, const char *path, crater_error *err) {
  const crater_particles *p = &state->particles;
  const int64_t n = p->count;
  if (n < 1) return crater_fail(err, 1, "%s: the bed has no grains", path);
  for (int64_t i = 1; i < n; i++)
    if (p->radius[i] != p->radius[0])
      return crater_fail(err, 1, "%s: the bench bed must be monodisperse (grain %lld has radius %g m, not %g m)", path,
                         (long long)i, p->radius[i], p->radius[0]);
  size_t raw_size = (size_t)n * 12;
  unsigned char *raw = crater_alloc(raw_size);
  for (int c = 0; c < 3; c++)
    for (int64_t i = 0; i < n; i++) {
      double q = round(p->x[3 * i + c] / BED_QUANTUM);
      if (!(fabs(q) < 2147483647.0)) {
        free(raw);
        return crater_fail(err, 1, "%s: grain %lld lies too far out to be written", path, (long long)i);
      }
      uint32_t u = (uint32_t)(int32_t)q;
      unsigned char *d = &raw[4 * ((size_t)c * (size_t)n + (size_t)i)];
      for (int k = 0; k < 4; k++) d[k] = (unsigned char)(u >> (8 * k));
    }
  uLongf packed_size = compressBound((uLong)raw_size);
  unsigned char *out = crater_alloc(BED_HEADER + packed_size);
  int zrc = compress2(out + BED_HEADER, &packed_size, raw, (uLong)raw_size, 9);
  free(raw);
  if (zrc != Z_OK) {
    free(out);
    return crater_fail(err, 1, "%s: zlib failed (%d)", path, zrc);
  }
  memcpy(out, BED_MAGIC, sizeof BED_MAGIC - 1);
  unsigned char *h = out + sizeof BED_MAGIC - 1;
  put_u64(h, key_hash);
  put_u64(h + 8, (uint64_t)n);
  put_f64(h + 16, p->radius[0]);
  put_f64(h + 24, BED_QUANTUM);
  put_u64(h + 32, (uint64_t)packed_size);
  crater_afile f;
  int rc = crater_afile_open(&f, path, err);
  if (!rc && fwrite(out, 1, BED_HEADER + packed_size, f.fp) != BED_HEADER + packed_size) {
    crater_afile_abort(&f);
    rc = crater_fail(err, 1, "%s: write failed", path);
  } else if (!rc) {
    rc = crater_afile_commit(&f, err);
  }
  free(out);
  return rc;
}

int bench_bed_read(const unsigned char *data, size_t size, uint64_t key_hash, crater_packing *out,
                   crater_error *err) {
  memset(out, 0, sizeof *out);
  if (size < BED_HEADER || memcmp(data, BED_MAGIC, sizeof BED_MAGIC - 1))
    return crater_fail(err, 1, "the shipped bench bed is not a bench bed");
  const unsigned char *h = data + sizeof BED_MAGIC - 1;
  if (get_u64(h) != key_hash) return crater_fail(err, 1, "the shipped bench bed belongs to another benchmark bed");
  uint64_t n = get_u64(h + 8), packed_size = get_u64(h + 32);
  double radius = get_f64(h + 16), quantum = get_f64(h + 24);
  if (n < 1 || n > 100000000 || packed_size != size - BED_HEADER || !(radius > 0.0) || !(quantum > 0.0))
    return crater_fail(err, 1, "the shipped bench bed's header is damaged");
  uLongf raw_size = (uLongf)(n * 12);
  unsigned char *raw = crater_alloc(raw_size);
  if (uncompress(raw, &raw_size, data + BED_HEADER, (uLong)packed_size) != Z_OK || raw_size != n * 12) {
    free(raw);
    return crater_fail(err, 1, "the shipped bench bed's data is damaged");
  }
  out->count = (int64_t)n;
  out->x = crater_alloc(n * sizeof(double));
  out->y = crater_alloc(n * sizeof(double));
  out->z = crater_alloc(n * sizeof(double));
  out->r = crater_alloc(n * sizeof(double));
  double *column[3] = {out->x, out->y, out->z};
  for (int c = 0; c < 3; c++)
    for (uint64_t i = 0; i < n; i++) {
      const unsigned char *s = &raw[4 * (c * n + i)];
      uint32_t u = (uint32_t)s[0] | (uint32_t)s[1] << 8 | (uint32_t)s[2] << 16 | (uint32_t)s[3] << 24;
      column[c][i] = (double)(int32_t)u * quantum;
    }
  for (uint64_t i = 0; i < n; i++) out->r[i] = radius;
  free(raw);
  return 0;
}
