/* VTK XML snapshots: PolyData (.vtp) with appended, zlib-compressed raw binary arrays, and
 * the .pvd collection that gives ParaView the time of each file.
 *
 * Layout of a .vtp (VTK file format version 1.0, header_type UInt64):
 *   <VTKFile type="PolyData" ... compressor="vtkZLibDataCompressor">
 *     <PolyData>
 *       <FieldData> step metadata, one tuple each (TimeValue first, for ParaView) </FieldData>
 *       <Piece NumberOfPoints=N NumberOfVerts=N>
 *         <PointData> radius id generation parent velocity speed stress criticality
 *                     displacement </PointData>
 *         <Points> Points (Float64 x 3) </Points>
 *         <Verts> connectivity, offsets: one vertex cell per particle, so ParaView draws
 *                 the points without a Glyph filter </Verts>
 *   <AppendedData encoding="raw">_ then, for each array at its `offset` from the byte after
 *   the underscore: a header of UInt64 words
 *     [number of blocks][block size][size of the last block, 0 when it is full]
 *     [compressed size of block 0] ... [compressed size of block n-1]
 *   followed by the blocks, each compressed on its own with zlib (compress2).
 * The data are the machine's own numbers (byte_order says which). Positions, radii, ids and
 * the step metadata are Float64 and Int64, so crater_vtp_read gets them back bit for bit.
 * The per-particle measures (velocity, speed, stress, criticality, displacement) are
 * Float32: doubles of simulated noise barely compress, and these five were two thirds of a
 * snapshot's bytes; as floats a snapshot is a third smaller. They are rounded to nearest, and
 * saturate at +-FLT_MAX (crater_snapshot_round gives the values a file holds); what is read
 * back and written again gives the same bytes.
 *
 * OVITO's VTP particle importer reads neither appended nor compressed arrays (only ascii and
 * inline base64 `binary`), so CRATER_VTP_OVITO writes the same arrays inline: format="binary",
 * base64 of [UInt64 byte count][raw values], no compressor, about 1.4x the bytes.
 *
 * crater_vtp_read parses what crater_vtp_write writes, in either layout; it is not a general
 * VTK reader. */
#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#include "media/media.h"
#include "util/rotation.h"
#include "util/run_files.h"

enum { vtk_block_size = 1 << 15 }; /* VTK's own default block size */
/* doubles barely compress past level 1; the ids and cells shrink a lot at any level */
enum { vtk_zlib_level = 1 };

typedef struct vtk_array {
  const char *name;
  const char *type;   /* Float64, Float32, Int64 or Int32 */
  int components;
  int64_t tuples;
  const void *data;
  uint8_t *encoded;   /* as it goes into the file: header + compressed blocks, or base64 */
  size_t encoded_size;
  uint64_t offset;    /* from the start of the appended data (compressed layout) */
} vtk_array;

/* The attribute arrays of the two kinds of file, in their order: the writers and the list of
 * a file in pieces (.pvtp) name them from here. */
typedef struct vtk_decl {
  const char *name, *type;
  int components;
} vtk_decl;
/* a grain's point data */
static const vtk_decl GRAIN_ARRAYS[] = {
    {"radius", "Float64", 1},      {"id", "Int64", 1},           {"generation", "Int32", 1},
    {"parent", "Int64", 1},        {"velocity", "Float32", 3},   {"speed", "Float32", 1},
    {"stress", "Float32", 1},      {"criticality", "Float32", 1}, {"displacement", "Float32", 3},
};
#define GRAIN_SCALARS "radius"
#define GRAIN_VECTORS "velocity"
/* a contact's cell data */
static const vtk_decl CONTACT_ARRAYS[] = {
    {"id_a", "Int64", 1}, {"id_b", "Int64", 1}, {"force", "Float32", 3}, {"normal_force", "Float32", 1}, {"overlap", "Float32", 1},
};
#define CONTACT_SCALARS "normal_force"
#define CONTACT_VECTORS "force"

static const char base64_digits[] =
    "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/* base64 of (a, na) followed by (b, nb), as one stream */
static uint8_t *base64_encode(const uint8_t *a, size_t na, const uint8_t *b, size_t nb,
                              size_t *out_size) {
  size_t n = na + nb, at = 0;
  uint8_t *out = crater_alloc(4 * ((n + 2) / 3));
  for (size_t i = 0; i < n; i += 3) {
    uint32_t v = 0;
    int have = n - i < 3 ? (int)(n - i) : 3;
    for (int k = 0; k < 3; k++) {
      size_t j = i + (size_t)k;
      uint8_t byte = k >= have ? 0 : j < na ? a[j] : b[j - na];
      v = v << 8 | byte;
    }
    out[at++] = (uint8_t)base64_digits[v >> 18 & 63];
    out[at++] = (uint8_t)base64_digits[v >> 12 & 63];
    out[at++] = have > 1 ? (uint8_t)base64_digits[v >> 6 & 63] : '=';
    out[at++] = have > 2 ? (uint8_t)base64_digits[v & 63] : '=';
  }
  *out_size = at;
  return out;
}

/* Decodes base64 text in [p, end), skipping whitespace, into out (at most cap bytes). Returns
 * the decoded length, or -1 on a bad character or overflow. */
static long long base64_decode(const char *p, const char *end, uint8_t *out, size_t cap) {
  int8_t digit[256];
  memset(digit, -1, sizeof digit);
  for (int i = 0; i < 64; i++) digit[(uint8_t)base64_digits[i]] = (int8_t)i;
  uint32_t v = 0;
  int bits = 0, padding = 0;
  size_t at = 0;
  for (; p < end; p++) {
    int d = digit[(uint8_t)*p];
    if (*p == ' ' || *p == '\n' || *p == '\r' || *p == '\t') continue;
    if (*p == '=') {
      padding++;
      continue;
    }
    if (padding || d < 0) return -1;
    v = v << 6 | (uint32_t)d;
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      if (at >= cap) return -1;
      out[at++] = (uint8_t)(v >> bits);
    }
  }
  return (long long)at;
}

static size_t type_size(const char *type) { return strcmp(type, "Int32") && strcmp(type, "Float32") ? 8 : 4; }

float crater_snapshot_float(double v) {
  if (v > FLT_MAX) return FLT_MAX;
  if (v < -FLT_MAX) return -FLT_MAX;
  return (float)v;
}

void crater_snapshot_round(crater_snapshot *s) {
  double *arrays[] = {s->velocity, s->stress, s->criticality, s->displacement};
  int64_t counts[] = {3 * s->count, s->count, s->count, 3 * s->count};
  for (int a = 0; a < 4; a++)
    for (int64_t i = 0; arrays[a] && i < counts[a]; i++) arrays[a][i] = crater_snapshot_float(arrays[a][i]);
  double *contact_arrays[] = {s->contact_force, s->contact_normal, s->contact_overlap};
  int64_t contact_counts[] = {3 * s->contact_count, s->contact_count, s->contact_count};
  for (int a = 0; a < 3; a++)
    for (int64_t i = 0; contact_arrays[a] && i < contact_counts[a]; i++)
      contact_arrays[a][i] = crater_snapshot_float(contact_arrays[a][i]);
}

static float *floats_of(const double *v, size_t n) {
  float *out = crater_alloc((n > 0 ? n : 1) * sizeof *out);
  for (size_t i = 0; i < n; i++) out[i] = crater_snapshot_float(v[i]);
  return out;
}

static int host_little_endian(void) {
  const uint16_t one = 1;
  uint8_t first;
  memcpy(&first, &one, 1);
  return first == 1;
}

static void put_u64(uint8_t *p, uint64_t v) { memcpy(p, &v, 8); }
static uint64_t get_u64(const uint8_t *p) {
  uint64_t v;
  memcpy(&v, p, 8);
  return v;
}

static int vtk_encode(vtk_array *a, crater_vtp_layout layout, crater_error *err) {
  size_t total = (size_t)a->tuples * (size_t)a->components * type_size(a->type);
  if (layout == CRATER_VTP_OVITO) {
    uint8_t header[8];
    put_u64(header, total);
    a->encoded = base64_encode(header, 8, a->data, total, &a->encoded_size);
    return 0;
  }
  size_t nblocks = (total + vtk_block_size - 1) / vtk_block_size;
  size_t header = (3 + nblocks) * 8;
  size_t bound = compressBound(vtk_block_size);
  a->encoded = crater_alloc(header + nblocks * bound);
  put_u64(a->encoded, nblocks);
  put_u64(a->encoded + 8, vtk_block_size);
  put_u64(a->encoded + 16, total % vtk_block_size);
  size_t at = header;
  const uint8_t *src = a->data;
  for (size_t b = 0; b < nblocks; b++) {
    size_t n = b + 1 < nblocks || total % vtk_block_size == 0 ? vtk_block_size
                                                                : total % vtk_block_size;
    uLongf out = (uLongf)bound;
    int rc = compress2(a->encoded + at, &out, src + b * vtk_block_size, (uLong)n,
                       vtk_zlib_level);
    if (rc != Z_OK) return crater_fail(err, 1, "zlib failed on array %s (%d)", a->name, rc);
    put_u64(a->encoded + 24 + 8 * b, out);
    at += out;
  }
  a->encoded_size = at;
  return 0;
}

static void write_array_tag(FILE *fp, const char *indent, const vtk_array *a, int field,
                            crater_vtp_layout layout) {
  fprintf(fp, "%s<DataArray type=\"%s\" Name=\"%s\" NumberOfComponents=\"%d\"", indent, a->type,
          a->name, a->components);
  if (field) fprintf(fp, " NumberOfTuples=\"%lld\"", (long long)a->tuples);
  if (layout == CRATER_VTP_OVITO) {
    fprintf(fp, " format=\"binary\">\n%s  ", indent);
    fwrite(a->encoded, 1, a->encoded_size, fp);
    fprintf(fp, "\n%s</DataArray>\n", indent);
  } else {
    fprintf(fp, " format=\"appended\" offset=\"%llu\"/>\n", (unsigned long long)a->offset);
  }
}

/* A PolyData file of one piece: the field data, then the attribute arrays of the piece (point
 * data of vertex cells, or cell data of line cells), then Points, connectivity and offsets,
 * which are the last three of arrays. Encodes every array, writes the file atomically. */
typedef struct vtp_piece {
  const char *attributes; /* "PointData" or "CellData" */
  const char *scalars, *vectors;
  const char *cells; /* "Verts" or "Lines" */
  int64_t npoints, ncells;
} vtp_piece;

static int write_polydata(const char *path, crater_vtp_layout layout, vtk_array *fields, int nfields,
                          vtk_array *arrays, int narrays, const vtp_piece *piece, crater_error *err) {
  const int first_points = narrays - 3, first_cells = narrays - 2;
  vtk_array **all = crater_alloc((size_t)(nfields + narrays) * sizeof *all);
  for (int i = 0; i < nfields; i++) all[i] = &fields[i];
  for (int i = 0; i < narrays; i++) all[nfields + i] = &arrays[i];
  int rc = 0;
  uint64_t offset = 0;
  for (int i = 0; i < nfields + narrays && rc == 0; i++) {
    if (all[i]->tuples > 0 && !all[i]->data) rc = crater_fail(err, 2, "%s: array %s missing", path, all[i]->name);
    if (rc == 0) rc = vtk_encode(all[i], layout, err);
    all[i]->offset = offset;
    offset += all[i]->encoded_size;
  }
  crater_afile file;
  if (rc == 0) rc = crater_afile_open(&file, path, err);
  if (rc == 0) {
    FILE *fp = file.fp;
    int verts = !strcmp(piece->cells, "Verts");
    fprintf(fp,
            "<?xml version=\"1.0\"?>\n"
            "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"%s\" "
            "header_type=\"UInt64\"%s>\n"
            "  <PolyData>\n    <FieldData>\n",
            host_little_endian() ? "LittleEndian" : "BigEndian",
            layout == CRATER_VTP_OVITO ? "" : " compressor=\"vtkZLibDataCompressor\"");
    for (int i = 0; i < nfields; i++) write_array_tag(fp, "      ", &fields[i], 1, layout);
    fprintf(fp,
            "    </FieldData>\n"
            "    <Piece NumberOfPoints=\"%lld\" NumberOfVerts=\"%lld\" NumberOfLines=\"%lld\" "
            "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n"
            "      <%s Scalars=\"%s\" Vectors=\"%s\">\n",
            (long long)piece->npoints, (long long)(verts ? piece->ncells : 0),
            (long long)(verts ? 0 : piece->ncells), piece->attributes, piece->scalars, piece->vectors);
    for (int i = 0; i < first_points; i++) write_array_tag(fp, "        ", &arrays[i], 0, layout);
    fprintf(fp, "      </%s>\n      <Points>\n", piece->attributes);
    write_array_tag(fp, "        ", &arrays[first_points], 0, layout);
    fprintf(fp, "      </Points>\n      <%s>\n", piece->cells);
    for (int i = first_cells; i < narrays; i++) write_array_tag(fp, "        ", &arrays[i], 0, layout);
    fprintf(fp, "      </%s>\n    </Piece>\n  </PolyData>\n", piece->cells);
    if (layout == CRATER_VTP_COMPRESSED) {
      fprintf(fp, "  <AppendedData encoding=\"raw\">\n   _");
      for (int i = 0; i < nfields + narrays; i++) fwrite(all[i]->encoded, 1, all[i]->encoded_size, fp);
      fprintf(fp, "\n  </AppendedData>\n");
    }
    fprintf(fp, "</VTKFile>\n");
    rc = crater_afile_commit(&file, err); /* checks the stream for write errors */
  }
  for (int i = 0; i < nfields + narrays; i++) free(all[i]->encoded);
  free(all);
  return rc;
}

int crater_vtp_write(const char *path, const crater_snapshot *s, crater_error *err) {
  return crater_vtp_write_layout(path, s, CRATER_VTP_COMPRESSED, err);
}

int crater_vtp_write_layout(const char *path, const crater_snapshot *s, crater_vtp_layout layout,
                            crater_error *err) {
  if (!s || s->count < 0) return crater_fail(err, 2, "%s: invalid snapshot", path);
  if (layout != CRATER_VTP_COMPRESSED && layout != CRATER_VTP_OVITO)
    return crater_fail(err, 2, "%s: unknown .vtp layout %d", path, (int)layout);
  size_t n = (size_t)s->count;
  int32_t hammer_present = s->hammer_present, blow = s->blow, blows = s->blows;

  /* derived arrays: |v| for colouring in ParaView, and the vertex cells */
  float *speed = crater_alloc((n > 0 ? n : 1) * sizeof *speed);
  float *velocity = floats_of(s->velocity, 3 * n), *stress = floats_of(s->stress, n);
  float *criticality = floats_of(s->criticality, n), *displacement = floats_of(s->displacement, 3 * n);
  int64_t *connectivity = crater_alloc(n * sizeof *connectivity);
  int64_t *offsets = crater_alloc(n * sizeof *offsets);
  for (size_t i = 0; i < n; i++) {
    /* from the stored velocity, so a snapshot read back and written again is the same file */
    double v[3] = {velocity[3 * i], velocity[3 * i + 1], velocity[3 * i + 2]};
    speed[i] = crater_snapshot_float(sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
    connectivity[i] = (int64_t)i;
    offsets[i] = (int64_t)i + 1;
  }

  vtk_array fields[] = {
      {"TimeValue", "Float64", 1, 1, &s->time, NULL, 0, 0},
      {"step", "Int64", 1, 1, &s->step, NULL, 0, 0},
      {"time", "Float64", 1, 1, &s->time, NULL, 0, 0},
      {"blow", "Int32", 1, 1, &blow, NULL, 0, 0},
      {"blows", "Int32", 1, 1, &blows, NULL, 0, 0},
      {"drop_height", "Float64", 1, 1, &s->drop_height, NULL, 0, 0},
      {"crater_depth", "Float64", 1, 1, &s->crater_depth, NULL, 0, 0},
      {"br", "Float64", 1, 1, &s->br, NULL, 0, 0},
      {"n_fragments", "Int64", 1, 1, &s->n_fragments, NULL, 0, 0},
      {"container_diameter", "Float64", 1, 1, &s->container_diameter, NULL, 0, 0},
      {"container_height", "Float64", 1, 1, &s->container_height, NULL, 0, 0},
      {"hammer_present", "Int32", 1, 1, &hammer_present, NULL, 0, 0},
      {"hammer_center", "Float64", 3, 1, s->hammer_center, NULL, 0, 0},
      {"hammer_quat", "Float64", 4, 1, s->hammer_quat, NULL, 0, 0},
      {"hammer_diameter", "Float64", 1, 1, &s->hammer_diameter, NULL, 0, 0},
      {"hammer_height", "Float64", 1, 1, &s->hammer_height, NULL, 0, 0},
      {"hammer_rim", "Float64", 1, 1, &s->hammer_rim, NULL, 0, 0},
      {"hammer_axis_xy", "Float64", 2, 1, s->hammer_axis_xy, NULL, 0, 0},
  };
  const void *data[] = {s->radius, s->id, s->generation, s->parent, velocity, speed, stress, criticality, displacement};
  _Static_assert(sizeof data / sizeof data[0] == sizeof GRAIN_ARRAYS / sizeof GRAIN_ARRAYS[0], "one datum an array");
  enum { GRAIN_DATA = sizeof GRAIN_ARRAYS / sizeof GRAIN_ARRAYS[0] };
  vtk_array points[GRAIN_DATA + 3];
  for (int k = 0; k < GRAIN_DATA; k++)
    points[k] = (vtk_array){GRAIN_ARRAYS[k].name, GRAIN_ARRAYS[k].type, GRAIN_ARRAYS[k].components, s->count, data[k], NULL, 0, 0};
  points[GRAIN_DATA] = (vtk_array){"Points", "Float64", 3, s->count, s->position, NULL, 0, 0};
  points[GRAIN_DATA + 1] = (vtk_array){"connectivity", "Int64", 1, s->count, connectivity, NULL, 0, 0};
  points[GRAIN_DATA + 2] = (vtk_array){"offsets", "Int64", 1, s->count, offsets, NULL, 0, 0};
  const vtp_piece piece = {"PointData", GRAIN_SCALARS, GRAIN_VECTORS, "Verts", s->count, s->count};
  int rc = write_polydata(path, layout, fields, (int)(sizeof fields / sizeof fields[0]), points,
                          (int)(sizeof points / sizeof points[0]), &piece, err);
  free(speed);
  free(velocity), free(stress), free(criticality), free(displacement);
  free(connectivity);
  free(offsets);
  return rc;
}

/* ---- reading ---- */

typedef struct vtp_file {
  const char *path;
  uint8_t *bytes;
  size_t size;
  const char *xml_end;  /* where <AppendedData starts (or the end): every tag lies before it */
  const uint8_t *base;  /* first byte after the '_', NULL without appended data */
  int compressed;       /* the VTKFile names vtkZLibDataCompressor */
} vtp_file;

typedef struct span {
  const char *begin, *end;
} span;

/* Finds attribute key="..." in the tag starting at tag; copies its value. */
static int tag_attr(const char *tag, const char *key, char *out, size_t n) {
  const char *end = strchr(tag, '>');
  size_t klen = strlen(key);
  for (const char *p = tag + 1; end && p + klen + 2 < end; p++) {
    if ((p[-1] != ' ' && p[-1] != '\n' && p[-1] != '\t') || strncmp(p, key, klen) ||
        p[klen] != '=' || p[klen + 1] != '"')
      continue;
    const char *v = p + klen + 2, *q = strchr(v, '"');
    if (!q || q > end || (size_t)(q - v) >= n) return -1;
    memcpy(out, v, (size_t)(q - v));
    out[q - v] = '\0';
    return 0;
  }
  return -1;
}

static span find_section(const vtp_file *f, const char *open, const char *close) {
  span s = {NULL, NULL};
  const char *b = strstr((const char *)f->bytes, open);
  if (!b || b >= f->xml_end) return s;
  const char *e = strstr(b, close);
  if (!e || e >= f->xml_end) return s;
  s.begin = b;
  s.end = e;
  return s;
}

static const char *find_array(span sec, const char *name) {
  char value[128];
  for (const char *p = sec.begin; p && (p = strstr(p, "<DataArray")) && p < sec.end; p++)
    if (tag_attr(p, "Name", value, sizeof value) == 0 && !strcmp(value, name)) return p;
  return NULL;
}

/* An inline format="binary" array without compression: base64 of [UInt64 bytes][values]. */
static int read_inline_array(const vtp_file *f, const char *tag, const char *name,
                             size_t expected, void *out, crater_error *err) {
  if (f->compressed)
    return crater_fail(err, 2, "%s: array '%s': compressed inline data is not supported",
                       f->path, name);
  const char *text = strchr(tag, '>');
  const char *close = text ? strstr(text, "</DataArray>") : NULL;
  if (!text || text[-1] == '/' || !close || close > f->xml_end)
    return crater_fail(err, 2, "%s: array '%s' has no inline data", f->path, name);
  uint8_t *raw = crater_alloc(expected + 8);
  long long got = base64_decode(text + 1, close, raw, expected + 8);
  int ok = got == (long long)(expected + 8) && get_u64(raw) == expected;
  if (ok) memcpy(out, raw + 8, expected);
  free(raw);
  if (!ok)
    return crater_fail(err, 2, "%s: array '%s': corrupt or short inline data", f->path, name);
  return 0;
}

/* Decodes array `name` of section sec into out, which holds tuples x components values. */
static int read_array(const vtp_file *f, span sec, const char *name, const char *type,
                      int components, int64_t tuples, void *out, crater_error *err) {
  const char *tag = sec.begin ? find_array(sec, name) : NULL;
  if (!tag) return crater_fail(err, 2, "%s: no array '%s'", f->path, name);
  char value[64];
  if (tag_attr(tag, "type", value, sizeof value) || strcmp(value, type))
    return crater_fail(err, 2, "%s: array '%s' is not %s", f->path, name, type);
  int found_components = 1;
  if (tag_attr(tag, "NumberOfComponents", value, sizeof value) == 0) found_components = atoi(value);
  if (found_components != components)
    return crater_fail(err, 2, "%s: array '%s' has %d components, expected %d", f->path, name,
                       found_components, components);
  size_t expected = (size_t)tuples * (size_t)components * type_size(type);
  if (tag_attr(tag, "format", value, sizeof value) == 0 && !strcmp(value, "binary"))
    return read_inline_array(f, tag, name, expected, out, err);
  if (tag_attr(tag, "format", value, sizeof value) || strcmp(value, "appended") || !f->base ||
      !f->compressed || tag_attr(tag, "offset", value, sizeof value))
    return crater_fail(err, 2, "%s: array '%s' is not compressed appended data", f->path, name);
  char *end;
  errno = 0;
  unsigned long long offset = strtoull(value, &end, 10);
  const uint8_t *limit = f->bytes + f->size;
  if (*end || errno || offset > (unsigned long long)(limit - f->base))
    return crater_fail(err, 2, "%s: array '%s' has a bad offset", f->path, name);

  const uint8_t *p = f->base + offset;
  if (limit - p < 24) return crater_fail(err, 2, "%s: array '%s' truncated", f->path, name);
  uint64_t nblocks = get_u64(p), block = get_u64(p + 8), last = get_u64(p + 16);
  uint64_t total = nblocks == 0 ? 0 : (nblocks - 1) * block + (last ? last : block);
  if (block == 0 || block > (1u << 30) || last >= block || total != expected ||
      (uint64_t)(limit - p - 24) / 8 < nblocks)
    return crater_fail(err, 2, "%s: array '%s' has a bad compression header", f->path, name);
  const uint8_t *data = p + 24 + 8 * nblocks;
  uint8_t *dst = out;
  for (uint64_t b = 0; b < nblocks; b++) {
    uint64_t csize = get_u64(p + 24 + 8 * b);
    uLongf want = (uLongf)(b + 1 < nblocks || !last ? block : last), got = want;
    uLong used = (uLong)csize; /* uncompress2 says how much input the stream really took */
    if (csize > (uint64_t)(limit - data) ||
        uncompress2(dst, &got, data, &used) != Z_OK || got != want || used != csize)
      return crater_fail(err, 2, "%s: array '%s': corrupt compressed block %llu", f->path, name,
                         (unsigned long long)b);
    data += csize;
    dst += want;
  }
  return 0;
}

/* A real array stored as Float32 (what crater writes) or Float64 (snapshots before the
 * change), widened into doubles. */
static int read_reals(const vtp_file *f, span sec, const char *name, int components, int64_t tuples,
                      double *out, crater_error *err) {
  const char *tag = sec.begin ? find_array(sec, name) : NULL;
  char value[64];
  if (!tag || tag_attr(tag, "type", value, sizeof value) || strcmp(value, "Float32"))
    return read_array(f, sec, name, "Float64", components, tuples, out, err);
  size_t n = (size_t)tuples * (size_t)components;
  float *tmp = crater_alloc((n > 0 ? n : 1) * sizeof *tmp);
  int rc = read_array(f, sec, name, "Float32", components, tuples, tmp, err);
  for (size_t i = 0; rc == 0 && i < n; i++) out[i] = tmp[i];
  free(tmp);
  return rc;
}

static int load_file(vtp_file *f, const char *path, crater_error *err) {
  memset(f, 0, sizeof *f);
  f->path = path;
  FILE *fp = fopen(path, "rb");
  if (!fp) return crater_fail(err, 2, "%s: cannot open: %s", path, strerror(errno));
  size_t cap = 1 << 16;
  f->bytes = crater_alloc(cap + 1);
  size_t got;
  while ((got = fread(f->bytes + f->size, 1, cap - f->size, fp)) > 0) {
    f->size += got;
    if (f->size == cap) f->bytes = crater_realloc(f->bytes, (cap *= 2) + 1);
  }
  int bad = ferror(fp);
  fclose(fp);
  if (bad) return crater_fail(err, 2, "%s: read error", path);
  f->bytes[f->size] = '\0'; /* the XML part can be searched as a string */
  const char *appended = strstr((const char *)f->bytes, "<AppendedData");
  const char *underscore = appended ? strchr(appended, '_') : NULL;
  if (appended && !underscore) return crater_fail(err, 2, "%s: appended data without '_'", path);
  /* a file cut short (a crash mid-write of a copy, say) lacks the closing tag */
  size_t tail = f->size;
  while (tail > 0 && (f->bytes[tail - 1] == '\n' || f->bytes[tail - 1] == ' ')) tail--;
  if (tail < 10 || memcmp(f->bytes + tail - 10, "</VTKFile>", 10))
    return crater_fail(err, 2, "%s: truncated (no closing </VTKFile>)", path);
  f->xml_end = appended ? appended : (const char *)f->bytes + f->size;
  f->base = appended ? (const uint8_t *)underscore + 1 : NULL;
  return 0;
}

static int read_one(const char *path, crater_snapshot *s, crater_error *err) {
  vtp_file f;
  crater_snapshot r;
  memset(&r, 0, sizeof r);
  int rc = load_file(&f, path, err);
  const char *vtkfile = rc ? NULL : strstr((const char *)f.bytes, "<VTKFile");
  char value[64];
  if (rc == 0 && (!vtkfile || vtkfile > f.xml_end ||
                  tag_attr(vtkfile, "type", value, sizeof value) || strcmp(value, "PolyData")))
    rc = crater_fail(err, 2, "%s: not a VTK PolyData file", path);
  if (rc == 0 && (tag_attr(vtkfile, "byte_order", value, sizeof value) ||
                  strcmp(value, host_little_endian() ? "LittleEndian" : "BigEndian")))
    rc = crater_fail(err, 2, "%s: byte order differs from this machine's", path);
  if (rc == 0 && (tag_attr(vtkfile, "header_type", value, sizeof value) || strcmp(value, "UInt64")))
    rc = crater_fail(err, 2, "%s: header_type must be UInt64", path);
  if (rc == 0 && tag_attr(vtkfile, "compressor", value, sizeof value) == 0) {
    if (strcmp(value, "vtkZLibDataCompressor"))
      rc = crater_fail(err, 2, "%s: compressor must be vtkZLibDataCompressor", path);
    f.compressed = 1;
  }

  const char *piece = rc ? NULL : strstr((const char *)f.bytes, "<Piece");
  long long count = -1;
  if (rc == 0 && piece && piece < f.xml_end &&
      !tag_attr(piece, "NumberOfPoints", value, sizeof value))
    count = strtoll(value, NULL, 10);
  /* zlib packs at most ~1032:1 and each point has 24 bytes of Points, so a count beyond
   * this bound is a corrupt file, not a reason to allocate gigabytes */
  if (rc == 0 && (count < 0 || (uint64_t)count > 64 * (uint64_t)f.size + 1024))
    rc = crater_fail(err, 2, "%s: bad or missing NumberOfPoints", path);

  if (rc == 0) {
    span fd = find_section(&f, "<FieldData", "</FieldData>");
    int32_t hammer_present = 0;
    struct {
      const char *name, *type;
      int components;
      void *out;
    } fields[] = {
        {"step", "Int64", 1, &r.step},
        {"time", "Float64", 1, &r.time},
        {"blow", "Int32", 1, &r.blow},
        {"blows", "Int32", 1, &r.blows},
        {"drop_height", "Float64", 1, &r.drop_height},
        {"crater_depth", "Float64", 1, &r.crater_depth},
        {"br", "Float64", 1, &r.br},
        {"n_fragments", "Int64", 1, &r.n_fragments},
        {"container_diameter", "Float64", 1, &r.container_diameter},
        {"container_height", "Float64", 1, &r.container_height},
        {"hammer_present", "Int32", 1, &hammer_present},
        {"hammer_center", "Float64", 3, r.hammer_center},
        {"hammer_quat", "Float64", 4, r.hammer_quat},
        {"hammer_diameter", "Float64", 1, &r.hammer_diameter},
        {"hammer_height", "Float64", 1, &r.hammer_height},
        {"hammer_axis_xy", "Float64", 2, r.hammer_axis_xy},
    };
    _Static_assert(sizeof r.blow == 4 && sizeof r.blows == 4, "blow fields are stored as Int32");
    for (size_t i = 0; i < sizeof fields / sizeof fields[0] && rc == 0; i++)
      rc = read_array(&f, fd, fields[i].name, fields[i].type, fields[i].components, 1,
                      fields[i].out, err);
    /* the rim came later: snapshots without it have a sharp-edged hammer */
    if (rc == 0 && find_array(fd, "hammer_rim"))
      rc = read_array(&f, fd, "hammer_rim", "Float64", 1, 1, &r.hammer_rim, err);
    r.hammer_present = hammer_present;
  }
  if (rc == 0) {
    crater_snapshot_alloc(&r, (int64_t)count);
    span pd = find_section(&f, "<PointData", "</PointData>");
    span pts = find_section(&f, "<Points>", "</Points>");
    int64_t n = r.count;
    if (!rc) rc = read_array(&f, pts, "Points", "Float64", 3, n, r.position, err);
    if (!rc) rc = read_array(&f, pd, "radius", "Float64", 1, n, r.radius, err);
    if (!rc) rc = read_array(&f, pd, "id", "Int64", 1, n, r.id, err);
    if (!rc) rc = read_array(&f, pd, "generation", "Int32", 1, n, r.generation, err);
    if (!rc) rc = read_array(&f, pd, "parent", "Int64", 1, n, r.parent, err);
    if (!rc) rc = read_reals(&f, pd, "velocity", 3, n, r.velocity, err);
    if (!rc) rc = read_reals(&f, pd, "stress", 1, n, r.stress, err);
    if (!rc) rc = read_reals(&f, pd, "criticality", 1, n, r.criticality, err);
    if (!rc) rc = read_reals(&f, pd, "displacement", 3, n, r.displacement, err);
    if (rc) crater_snapshot_free(&r);
  }
  free(f.bytes);
  if (rc == 0) *s = r;
  return rc;
}

/* ---- contacts: the force network as lines ---- */

/* contacts_N.vtp: one Lines cell per contact between two points, the centres of its grains
 * (2 points a contact, so a contact's cell k joins points 2k and 2k + 1 and the file stands
 * alone); CellData id_a, id_b (Int64), force on a from b (Float32 x 3), normal_force and
 * overlap (Float32). Same layout as the grains' file: appended, zlib-compressed. */
int crater_vtp_write_contacts(const char *path, const crater_snapshot *s, crater_error *err) {
  if (!s || s->contact_count < 0) return crater_fail(err, 2, "%s: invalid snapshot", path);
  size_t n = (size_t)s->contact_count;
  double *points = crater_alloc((6 * n + 1) * sizeof *points);
  int64_t *id_a = crater_alloc((n + 1) * sizeof *id_a), *id_b = crater_alloc((n + 1) * sizeof *id_b);
  int64_t *connectivity = crater_alloc((2 * n + 1) * sizeof *connectivity);
  int64_t *offsets = crater_alloc((n + 1) * sizeof *offsets);
  int rc = 0;
  for (size_t k = 0; k < n && rc == 0; k++) {
    for (int end = 0; end < 2; end++) {
      int64_t i = s->contact_index[2 * k + end];
      if (i < 0 || i >= s->count) {
        rc = crater_fail(err, 2, "%s: contact %zu names grain index %lld of %lld", path, k, (long long)i,
                         (long long)s->count);
        break;
      }
      memcpy(points + 6 * k + 3 * end, s->position + 3 * i, 3 * sizeof(double));
      connectivity[2 * k + end] = (int64_t)(2 * k) + end;
    }
    id_a[k] = s->contact_id[2 * k];
    id_b[k] = s->contact_id[2 * k + 1];
    offsets[k] = (int64_t)(2 * k + 2);
  }
  float *force = floats_of(s->contact_force, 3 * n), *normal = floats_of(s->contact_normal, n);
  float *overlap = floats_of(s->contact_overlap, n);
  vtk_array fields[] = {
      {"TimeValue", "Float64", 1, 1, &s->time, NULL, 0, 0},
      {"step", "Int64", 1, 1, &s->step, NULL, 0, 0},
  };
  const void *data[] = {id_a, id_b, force, normal, overlap};
  _Static_assert(sizeof data / sizeof data[0] == sizeof CONTACT_ARRAYS / sizeof CONTACT_ARRAYS[0], "one datum an array");
  enum { CONTACT_DATA = sizeof CONTACT_ARRAYS / sizeof CONTACT_ARRAYS[0] };
  vtk_array cells[CONTACT_DATA + 3];
  for (int k = 0; k < CONTACT_DATA; k++)
    cells[k] = (vtk_array){CONTACT_ARRAYS[k].name, CONTACT_ARRAYS[k].type, CONTACT_ARRAYS[k].components, (int64_t)n, data[k], NULL, 0, 0};
  cells[CONTACT_DATA] = (vtk_array){"Points", "Float64", 3, (int64_t)(2 * n), points, NULL, 0, 0};
  cells[CONTACT_DATA + 1] = (vtk_array){"connectivity", "Int64", 1, (int64_t)(2 * n), connectivity, NULL, 0, 0};
  cells[CONTACT_DATA + 2] = (vtk_array){"offsets", "Int64", 1, (int64_t)n, offsets, NULL, 0, 0};
  const vtp_piece piece = {"CellData", CONTACT_SCALARS, CONTACT_VECTORS, "Lines", (int64_t)(2 * n), (int64_t)n};
  if (rc == 0)
    rc = write_polydata(path, CRATER_VTP_COMPRESSED, fields, (int)(sizeof fields / sizeof fields[0]), cells,
                        (int)(sizeof cells / sizeof cells[0]), &piece, err);
  free(points), free(id_a), free(id_b), free(connectivity), free(offsets);
  free(force), free(normal), free(overlap);
  return rc;
}

typedef struct id_index {
  int64_t id, index;
} id_index;

static int compare_id(const void *x, const void *y) {
  int64_t a = ((const id_index *)x)->id, b = ((const id_index *)y)->id;
  return (a > b) - (a < b);
}

/* A contacts file's contacts into c (ids, not yet indices). */
static int read_contacts_one(const char *path, crater_snapshot *out, crater_error *err) {
  vtp_file f;
  int rc = load_file(&f, path, err);
  char value[64];
  const char *piece = rc ? NULL : strstr((const char *)f.bytes, "<Piece");
  long long count = -1;
  if (rc == 0) {
    const char *vtkfile = strstr((const char *)f.bytes, "<VTKFile");
    if (vtkfile && vtkfile < f.xml_end && tag_attr(vtkfile, "compressor", value, sizeof value) == 0) f.compressed = 1;
    if (piece && piece < f.xml_end && !tag_attr(piece, "NumberOfLines", value, sizeof value))
      count = strtoll(value, NULL, 10);
    if (count < 0 || (uint64_t)count > 64 * (uint64_t)f.size + 1024)
      rc = crater_fail(err, 2, "%s: bad or missing NumberOfLines", path);
  }
  crater_snapshot c;
  memset(&c, 0, sizeof c);
  if (rc == 0) {
    crater_snapshot_alloc_contacts(&c, (int64_t)count);
    span cd = find_section(&f, "<CellData", "</CellData>");
    int64_t *ids = crater_alloc(((size_t)count + 1) * sizeof *ids);
    rc = read_array(&f, cd, "id_a", "Int64", 1, count, ids, err);
    for (long long k = 0; rc == 0 && k < count; k++) c.contact_id[2 * k] = ids[k];
    if (rc == 0) rc = read_array(&f, cd, "id_b", "Int64", 1, count, ids, err);
    for (long long k = 0; rc == 0 && k < count; k++) c.contact_id[2 * k + 1] = ids[k];
    free(ids);
    if (rc == 0) rc = read_reals(&f, cd, "force", 3, count, c.contact_force, err);
    if (rc == 0) rc = read_reals(&f, cd, "normal_force", 1, count, c.contact_normal, err);
    if (rc == 0) rc = read_reals(&f, cd, "overlap", 1, count, c.contact_overlap, err);
  }
  free(f.bytes);
  if (rc) crater_snapshot_free(&c);
  else *out = c;
  return rc;
}

static void write_xml_attr_value(FILE *fp, const char *s);

/* ---- files in pieces (.pvtp) ----
 * A run with output.pieces writes each rank's grains (and contacts) as a .vtp of their own,
 * and a .pvtp that lists them: VTK's parallel PolyData, which ParaView opens as one data set.
 * The pieces are contiguous runs of the one-process order, listed in rank order, so read
 * one after the other they are the whole file's arrays. */

static int has_suffix(const char *s, const char *suffix) {
  size_t n = strlen(s), k = strlen(suffix);
  return n >= k && !strcmp(s + n - k, suffix);
}

static void put_p_arrays(FILE *fp, const char *section, const char *scalars, const char *vectors, const vtk_decl *d,
                         size_t n) {
  fprintf(fp, "    <P%s Scalars=\"%s\" Vectors=\"%s\">\n", section, scalars, vectors);
  for (size_t k = 0; k < n; k++)
    fprintf(fp, "      <PDataArray type=\"%s\" Name=\"%s\" NumberOfComponents=\"%d\"/>\n", d[k].type, d[k].name,
            d[k].components);
  fprintf(fp, "    </P%s>\n", section);
}

int crater_pvtp_write(const char *path, crater_vtp_kind kind, int pieces, const char *const *sources, crater_error *err) {
  if (pieces < 1 || !sources) return crater_fail(err, 2, "%s: a file in pieces needs at least one piece", path);
  crater_afile file;
  if (crater_afile_open(&file, path, err)) return -1;
  FILE *fp = file.fp;
  fprintf(fp,
          "<?xml version=\"1.0\"?>\n"
          "<VTKFile type=\"PPolyData\" version=\"1.0\" byte_order=\"%s\" header_type=\"UInt64\">\n"
          "  <PPolyData GhostLevel=\"0\">\n",
          host_little_endian() ? "LittleEndian" : "BigEndian");
  if (kind == CRATER_VTP_GRAINS)
    put_p_arrays(fp, "PointData", GRAIN_SCALARS, GRAIN_VECTORS, GRAIN_ARRAYS, sizeof GRAIN_ARRAYS / sizeof GRAIN_ARRAYS[0]);
  else
    put_p_arrays(fp, "CellData", CONTACT_SCALARS, CONTACT_VECTORS, CONTACT_ARRAYS,
                 sizeof CONTACT_ARRAYS / sizeof CONTACT_ARRAYS[0]);
  fprintf(fp, "    <PPoints>\n      <PDataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"/>\n"
              "    </PPoints>\n");
  for (int k = 0; k < pieces; k++) {
    fprintf(fp, "    <Piece Source=\"");
    write_xml_attr_value(fp, sources[k]);
    fprintf(fp, "\"/>\n");
  }
  fprintf(fp, "  </PPolyData>\n</VTKFile>\n");
  return crater_afile_commit(&file, err);
}

static void free_list(char **list, int n) {
  for (int k = 0; k < n; k++) free(list[k]);
  free(list);
}

/* The pieces a .pvtp lists, as paths beside it; their count, -1 on error. */
static int list_pieces(const char *path, char ***out, crater_error *err) {
  vtp_file f;
  if (load_file(&f, path, err)) return free(f.bytes), -1;
  const char *text = (const char *)f.bytes, *vtkfile = strstr(text, "<VTKFile");
  char value[64];
  if (!vtkfile || tag_attr(vtkfile, "type", value, sizeof value) || strcmp(value, "PPolyData")) {
    free(f.bytes);
    return crater_fail(err, 2, "%s: not a VTK parallel PolyData file", path), -1;
  }
  const char *slash = strrchr(path, '/');
  int folder = slash ? (int)(slash - path + 1) : 0;
  CRATER_ARRAY(char *) list = {0};
  int rc = 0;
  for (const char *p = strstr(text, "<Piece"); p && rc == 0; p = strstr(p + 6, "<Piece")) {
    char source[1024];
    if (tag_attr(p, "Source", source, sizeof source) || !source[0] || strchr(source, '/') || strstr(source, "&")) {
      rc = crater_fail(err, 2, "%s: a Piece without a plain Source file name beside it", path);
      break;
    }
    size_t size = (size_t)folder + strlen(source) + 1;
    char *full = crater_alloc(size);
    snprintf(full, size, "%.*s%s", folder, path, source);
    crater_array_push(list, full);
  }
  if (rc == 0 && list.count == 0) rc = crater_fail(err, 2, "%s: lists no piece", path);
  free(f.bytes);
  if (rc) return free_list(list.data, (int)list.count), -1;
  *out = list.data;
  return (int)list.count;
}

/* Every piece a .pvtp lists, each read by `read` into pieces[k]: their count, -1 on error
 * (then nothing is left to free). */
static int read_each_piece(const char *path, int (*read)(const char *, crater_snapshot *, crater_error *),
                           crater_snapshot **pieces, crater_error *err) {
  char **sources;
  int n = list_pieces(path, &sources, err);
  if (n < 0) return -1;
  crater_snapshot *piece = crater_alloc((size_t)n * sizeof *piece);
  int got = 0;
  while (got < n && read(sources[got], &piece[got], err) == 0) got++;
  free_list(sources, n);
  if (got < n) { /* the one that failed holds nothing */
    for (int k = 0; k < got; k++) crater_snapshot_free(&piece[k]);
    free(piece);
    return -1;
  }
  *pieces = piece;
  return n;
}

static void free_pieces(crater_snapshot *piece, int n) {
  for (int k = 0; k < n; k++) crater_snapshot_free(&piece[k]);
  free(piece);
}

/* The grains of every piece, one after the other; the step's metadata from the first. */
static int read_pieces(const char *path, crater_snapshot *s, crater_error *err) {
  crater_snapshot *piece;
  int n = read_each_piece(path, read_one, &piece, err);
  if (n < 0) return -1;
  int64_t total = 0;
  for (int k = 0; k < n; k++) total += piece[k].count;
  crater_snapshot all = piece[0]; /* the step's metadata; the arrays are made anew */
  crater_snapshot_alloc(&all, total);
  int64_t at = 0;
  for (int k = 0; k < n; k++) {
    const crater_snapshot *q = &piece[k];
    size_t m = (size_t)q->count;
    memcpy(all.id + at, q->id, m * sizeof *q->id);
    memcpy(all.parent + at, q->parent, m * sizeof *q->parent);
    memcpy(all.generation + at, q->generation, m * sizeof *q->generation);
    memcpy(all.position + 3 * at, q->position, 3 * m * sizeof *q->position);
    memcpy(all.radius + at, q->radius, m * sizeof *q->radius);
    memcpy(all.velocity + 3 * at, q->velocity, 3 * m * sizeof *q->velocity);
    memcpy(all.stress + at, q->stress, m * sizeof *q->stress);
    memcpy(all.criticality + at, q->criticality, m * sizeof *q->criticality);
    memcpy(all.displacement + 3 * at, q->displacement, 3 * m * sizeof *q->displacement);
    at += q->count;
  }
  free_pieces(piece, n);
  *s = all;
  return 0;
}

int crater_vtp_read(const char *path, crater_snapshot *s, crater_error *err) {
  return has_suffix(path, ".pvtp") ? read_pieces(path, s, err) : read_one(path, s, err);
}

/* The contacts of a file, or of every piece of a .pvtp one after the other. */
static int read_contacts_any(const char *path, crater_snapshot *c, crater_error *err) {
  if (!has_suffix(path, ".pvtp")) return read_contacts_one(path, c, err);
  crater_snapshot *piece;
  int n = read_each_piece(path, read_contacts_one, &piece, err);
  if (n < 0) return -1;
  int64_t total = 0;
  for (int k = 0; k < n; k++) total += piece[k].contact_count;
  memset(c, 0, sizeof *c);
  crater_snapshot_alloc_contacts(c, total);
  int64_t at = 0;
  for (int k = 0; k < n; k++) {
    const crater_snapshot *q = &piece[k];
    size_t m = (size_t)q->contact_count;
    memcpy(c->contact_id + 2 * at, q->contact_id, 2 * m * sizeof *q->contact_id);
    memcpy(c->contact_force + 3 * at, q->contact_force, 3 * m * sizeof *q->contact_force);
    memcpy(c->contact_normal + at, q->contact_normal, m * sizeof *q->contact_normal);
    memcpy(c->contact_overlap + at, q->contact_overlap, m * sizeof *q->contact_overlap);
    at += q->contact_count;
  }
  free_pieces(piece, n);
  return 0;
}

int crater_vtp_read_contacts(const char *path, crater_snapshot *s, crater_error *err) {
  crater_snapshot c;
  memset(&c, 0, sizeof c);
  int rc = read_contacts_any(path, &c, err);
  /* the grains' indices in s, by id */
  if (rc == 0) {
    id_index *map = crater_alloc(((size_t)s->count + 1) * sizeof *map);
    for (int64_t i = 0; i < s->count; i++) map[i].id = s->id[i], map[i].index = i;
    qsort(map, (size_t)s->count, sizeof *map, compare_id);
    for (int64_t k = 0; rc == 0 && k < 2 * c.contact_count; k++) {
      id_index key = {c.contact_id[k], 0};
      const id_index *hit = s->count ? bsearch(&key, map, (size_t)s->count, sizeof *map, compare_id) : NULL;
      if (!hit) rc = crater_fail(err, 2, "%s: contact %lld names grain id %lld, which the snapshot does not hold", path,
                                 (long long)(k / 2), (long long)c.contact_id[k]);
      else c.contact_index[k] = hit->index;
    }
    free(map);
  }
  if (rc == 0) {
    s->contact_count = c.contact_count;
    free(s->contact_id), free(s->contact_index), free(s->contact_force), free(s->contact_normal), free(s->contact_overlap);
    s->contact_id = c.contact_id, s->contact_index = c.contact_index, s->contact_force = c.contact_force;
    s->contact_normal = c.contact_normal, s->contact_overlap = c.contact_overlap;
  } else {
    crater_snapshot_free(&c);
  }
  return rc;
}

/* ---- the .pvd collection ---- */

static void write_xml_attr_value(FILE *fp, const char *s) {
  for (; *s; s++) {
    switch (*s) {
      case '&': fputs("&amp;", fp); break;
      case '<': fputs("&lt;", fp); break;
      case '>': fputs("&gt;", fp); break;
      case '"': fputs("&quot;", fp); break;
      default: fputc(*s, fp);
    }
  }
}

int crater_pvd_write_parts(const char *path, int n, const char *const *files, const double *times, const int *parts,
                           crater_error *err) {
  if (n < 0 || (n > 0 && (!files || !times)))
    return crater_fail(err, 2, "%s: invalid collection", path);
  crater_afile file;
  if (crater_afile_open(&file, path, err)) return -1;
  FILE *fp = file.fp;
  fprintf(fp,
          "<?xml version=\"1.0\"?>\n"
          "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"%s\">\n  <Collection>\n",
          host_little_endian() ? "LittleEndian" : "BigEndian");
  for (int i = 0; i < n; i++) {
    char t[32];
    fprintf(fp, "    <DataSet timestep=\"%s\" group=\"\" part=\"%d\" file=\"", crater_fmt_double(t, times[i]),
            parts ? parts[i] : 0);
    write_xml_attr_value(fp, files[i]);
    fprintf(fp, "\"/>\n");
  }
  fprintf(fp, "  </Collection>\n</VTKFile>\n");
  return crater_afile_commit(&file, err);
}

int crater_pvd_write(const char *path, int n, const char *const *files, const double *times,
                     crater_error *err) {
  return crater_pvd_write_parts(path, n, files, times, NULL, err);
}

/* ---- the hammer and the container as surfaces ---- */

enum { vtk_ring_segments = 48 };

/* A surface in VTK XML PolyData with inline ascii arrays: a few hundred points, so plain text
 * costs nothing and any VTK reader takes it. */
static int write_surface(const char *path, double time, int npoints, const double *points, int npolys,
                         const int64_t *connectivity, const int64_t *offsets, crater_error *err) {
  crater_afile file;
  if (crater_afile_open(&file, path, err)) return -1;
  FILE *fp = file.fp;
  char b[32];
  fprintf(fp,
          "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"%s\" "
          "header_type=\"UInt64\">\n  <PolyData>\n    <FieldData>\n"
          "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">%s</DataArray>\n"
          "    </FieldData>\n    <Piece NumberOfPoints=\"%d\" NumberOfPolys=\"%d\">\n      <Points>\n"
          "        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"ascii\">\n",
          host_little_endian() ? "LittleEndian" : "BigEndian", crater_fmt_double(b, time), npoints, npolys);
  for (int i = 0; i < npoints; i++) {
    char x[32], y[32], z[32];
    fprintf(fp, "          %s %s %s\n", crater_fmt_double(x, points[3 * i]), crater_fmt_double(y, points[3 * i + 1]),
            crater_fmt_double(z, points[3 * i + 2]));
  }
  fprintf(fp, "        </DataArray>\n      </Points>\n      <Polys>\n"
              "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
  for (int k = 0; k < npolys; k++) {
    fputs("         ", fp);
    for (int64_t j = k ? offsets[k - 1] : 0; j < offsets[k]; j++) fprintf(fp, " %lld", (long long)connectivity[j]);
    fputc('\n', fp);
  }
  fprintf(fp, "        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
  for (int k = 0; k < npolys; k++) fprintf(fp, "%s%lld%s", k % 16 ? " " : "          ", (long long)offsets[k],
                                           k % 16 == 15 || k == npolys - 1 ? "\n" : "");
  fprintf(fp, "        </DataArray>\n      </Polys>\n    </Piece>\n  </PolyData>\n</VTKFile>\n");
  return crater_afile_commit(&file, err);
}

/* v rotated by the unit quaternion q = (w, x, y, z) */

/* A cylinder of radius r from z0 to z1 in its own frame: a ring of points at each end and,
 * with caps, their centres. Polygons face outwards: the side quads counter-clockwise seen from
 * outside, the top cap up, the bottom cap (the platen's top face when it is the only cap) down
 * or up as `bottom_up` says. */
typedef struct surface {
  double points[3 * (2 * vtk_ring_segments + 2)];
  int64_t connectivity[4 * vtk_ring_segments + 6 * vtk_ring_segments];
  int64_t offsets[3 * vtk_ring_segments];
  int npoints, npolys, nconn;
} surface;

static void surface_poly(surface *s, int n, const int64_t *ids) {
  for (int k = 0; k < n; k++) s->connectivity[s->nconn++] = ids[k];
  s->offsets[s->npolys++] = s->nconn;
}

static void cylinder_surface(surface *s, double r, double z0, double z1, int side, int top, int bottom, int bottom_up) {
  const int n = vtk_ring_segments;
  memset(s, 0, sizeof *s);
  for (int end = 0; end < 2; end++)
    for (int i = 0; i < n; i++) {
      double a = 2.0 * 3.14159265358979323846 * i / n;
      double *p = s->points + 3 * (end * n + i);
      p[0] = r * cos(a), p[1] = r * sin(a), p[2] = end ? z1 : z0;
    }
  int64_t bottom_c = 2 * n, top_c = 2 * n + 1;
  s->points[3 * bottom_c + 2] = z0;
  s->points[3 * top_c + 2] = z1;
  s->npoints = 2 * n + 2;
  for (int i = 0; i < n; i++) {
    int64_t j = (i + 1) % n;
    if (side) surface_poly(s, 4, (const int64_t[]){i, j, n + j, n + i});
    if (top) surface_poly(s, 3, (const int64_t[]){top_c, n + i, n + j});
    if (bottom) surface_poly(s, 3, bottom_up ? (const int64_t[]){bottom_c, i, j} : (const int64_t[]){bottom_c, j, i});
  }
}

int crater_vtp_write_hammer(const char *path, const crater_snapshot *snap, crater_error *err) {
  surface s;
  double h = snap->hammer_height;
  cylinder_surface(&s, 0.5 * snap->hammer_diameter, -0.5 * h, 0.5 * h, 1, 1, 1, 0);
  for (int i = 0; i < s.npoints; i++) {
    double world[3];
    crater_quat_rotate(snap->hammer_quat, s.points + 3 * i, world);
    for (int c = 0; c < 3; c++) s.points[3 * i + c] = world[c] + snap->hammer_center[c];
  }
  return write_surface(path, snap->time, s.npoints, s.points, s.npolys, s.connectivity, s.offsets, err);
}

int crater_vtp_write_container(const char *path, const crater_snapshot *snap, crater_error *err) {
  surface s;
  cylinder_surface(&s, 0.5 * snap->container_diameter, 0.0, snap->container_height, 1, 0, 1, 1);
  return write_surface(path, 0.0, s.npoints, s.points, s.npolys, s.connectivity, s.offsets, err);
}

int64_t crater_pvd_parse_snapshots(const char *text, int64_t **steps_out, double **times_out) {
  CRATER_ARRAY(int64_t) steps = {0};
  CRATER_ARRAY(double) times = {0};
  for (const char *p = strstr(text, "<DataSet"); p; p = strstr(p + 8, "<DataSet")) {
    const char *end = strchr(p, '>');
    if (!end) break; /* cut short: the rest is not there yet */
    const char *t = strstr(p, "timestep=\"");
    const char *f = strstr(p, "file=\"");
    if (!t || t > end || !f || f > end) continue;
    /* the grains' part: snapshot_N.vtp (util/run_files.h names it) */
    char name[64];
    size_t len = strcspn(f + 6, "\"");
    if (len >= sizeof name) continue;
    memcpy(name, f + 6, len);
    name[len] = 0;
    int64_t number = crater_run_step_of(name, CRATER_STEP_SNAPSHOT);
    if (number < 0) number = crater_run_step_of(name, CRATER_STEP_SNAPSHOT_PIECES);
    if (number < 0) continue;
    crater_array_push(steps, number);
    crater_array_push(times, strtod(t + 10, NULL));
  }
  *steps_out = steps.data;
  *times_out = times.data;
  return (int64_t)steps.count;
}
