/* VTK snapshots: write snapshots of known values, read them back bit for bit (the measures
 * stored as Float32 as the nearest float, saturating at +-FLT_MAX), and leave, for
 * each case NAME, NAME.vtp plus NAME.expected (every array's values printed with %a, that
 * is exactly, without going through the VTK writer) for the independent Python checker
 * tests/vtk_check.py, which decodes the file with the standard library only. Cases:
 *   vtk_5000  5000 particles: arrays span several 32 KiB compression blocks, the last partial
 *   vtk_4096  4096 particles: a Float64 array is exactly one full block (last size 0)
 *   vtk_0     no particles (the hammer's first drop on an empty container, say)
 *   vtk_ovito_5000, vtk_ovito_1, vtk_ovito_0: the same in the inline layout OVITO reads
 * and vtk.pvd + vtk_pvd.expected for the collection index; vtk_pieces.pvtp, vtk_5000's grains
 * in three pieces (one of them empty) and their list, with vtk_pieces.expected (the whole's
 * values), and vtk_contacts_pieces.pvtp, a contact network in two pieces. Also: corrupt and
 * truncated files fail with a message instead of crashing. */
#define _POSIX_C_SOURCE 200809L
#include <float.h>
#include <stdlib.h>

#include "check.h"
#include "media/media.h"

static void make_snapshot(crater_snapshot *s, int64_t n) {
  memset(s, 0, sizeof *s);
  crater_snapshot_alloc(s, n);
  s->step = 123456789012LL;
  s->time = 0.1 + 0.2; /* 0.30000000000000004: not a short decimal */
  s->blow = 3;
  s->blows = 10;
  s->drop_height = 10.0;
  s->crater_depth = 0.123456789;
  s->br = 0.04313;
  s->n_fragments = n * 4 / 5;
  s->container_diameter = 3.5;
  s->container_height = 3.25;
  s->hammer_present = 1;
  s->hammer_center[0] = 0.1, s->hammer_center[1] = -0.2, s->hammer_center[2] = 1.2345;
  s->hammer_quat[0] = cos(0.1), s->hammer_quat[2] = sin(0.1), s->hammer_quat[3] = -0.0;
  s->hammer_diameter = 0.5;
  s->hammer_height = 0.2;
  s->hammer_rim = 0.0605;
  s->hammer_axis_xy[0] = 0.01, s->hammer_axis_xy[1] = -0.02;
  for (int64_t i = 0; i < n; i++) {
    s->id[i] = 1000 + 7 * i;
    s->parent[i] = i % 5 == 0 ? -1 : 1000 + 7 * (i / 5);
    s->generation[i] = i % 5 == 0 ? 0 : (int32_t)(1 + i % 3);
    double *x = s->position + 3 * i, *v = s->velocity + 3 * i, *u = s->displacement + 3 * i;
    x[0] = (double)(i % 50) * 0.08 - 2.0 + 1e-9 * (double)i;
    x[1] = (double)((i / 50) % 50) * 0.08 - 2.0;
    x[2] = 0.04 + (double)(i / 2500) * 0.0693 + (double)i * 1e-12;
    s->radius[i] = 0.04 * pow(4.0, -s->generation[i] / 3.0);
    v[0] = sin((double)i * 0.37), v[1] = cos((double)i * 0.11) * 1e-3, v[2] = -(double)i * 1e-4;
    s->stress[i] = (double)(i % 7) * 1.5e5 + (double)i * 0.1;
    s->criticality[i] = (double)(i % 11) / 10.0;
    u[0] = 1e-6 * (double)i, u[1] = -1e-7 * (double)i, u[2] = -2e-5 * (double)(i % 13);
  }
  /* values that a decimal text format would get wrong */
  if (n > 4) {
    s->position[0] = -0.0;
    s->stress[1] = 4.9e-324;   /* subnormal */
    s->stress[2] = 1e300;
    s->criticality[3] = DBL_MAX;
    s->radius[4] = 0.1;
  }
}

static void print_doubles(FILE *fp, const char *sec, const char *name, int comps, int64_t n,
                          const double *v) {
  fprintf(fp, "%s %s Float64 %d", sec, name, comps);
  for (int64_t i = 0; i < n * comps; i++) fprintf(fp, " %a", v[i]);
  fputc('\n', fp);
}

static void print_floats(FILE *fp, const char *sec, const char *name, int comps, int64_t n,
                         const double *v) {
  fprintf(fp, "%s %s Float32 %d", sec, name, comps);
  for (int64_t i = 0; i < n * comps; i++) fprintf(fp, " %a", v[i]);
  fputc('\n', fp);
}

/* the value a Float32 array holds for v: the nearest float, saturating instead of overflowing */
static double as_float32(double v) { return v > FLT_MAX ? FLT_MAX : v < -FLT_MAX ? -FLT_MAX : (double)(float)v; }

static void round_measures(crater_snapshot *s) {
  for (int64_t i = 0; i < 3 * s->count; i++) {
    s->velocity[i] = as_float32(s->velocity[i]);
    s->displacement[i] = as_float32(s->displacement[i]);
  }
  for (int64_t i = 0; i < s->count; i++) {
    s->stress[i] = as_float32(s->stress[i]);
    s->criticality[i] = as_float32(s->criticality[i]);
  }
}

static void print_int64(FILE *fp, const char *sec, const char *name, int64_t n, const int64_t *v) {
  fprintf(fp, "%s %s Int64 1", sec, name);
  for (int64_t i = 0; i < n; i++) fprintf(fp, " %lld", (long long)v[i]);
  fputc('\n', fp);
}

/* The checker's expectations: one line per array, "section name type components values";
 * s's measures are already rounded to what the Float32 arrays hold. */
static void write_expected(const char *path, const crater_snapshot *s) {
  FILE *fp = fopen(path, "w");
  int64_t n = s->count;
  fprintf(fp, "count %lld\n", (long long)n);
  print_doubles(fp, "field", "TimeValue", 1, 1, &s->time);
  print_int64(fp, "field", "step", 1, &s->step);
  print_doubles(fp, "field", "time", 1, 1, &s->time);
  fprintf(fp, "field blow Int32 1 %d\nfield blows Int32 1 %d\n", s->blow, s->blows);
  print_doubles(fp, "field", "drop_height", 1, 1, &s->drop_height);
  print_doubles(fp, "field", "crater_depth", 1, 1, &s->crater_depth);
  print_doubles(fp, "field", "br", 1, 1, &s->br);
  print_int64(fp, "field", "n_fragments", 1, &s->n_fragments);
  print_doubles(fp, "field", "container_diameter", 1, 1, &s->container_diameter);
  print_doubles(fp, "field", "container_height", 1, 1, &s->container_height);
  fprintf(fp, "field hammer_present Int32 1 %d\n", s->hammer_present);
  print_doubles(fp, "field", "hammer_center", 3, 1, s->hammer_center);
  print_doubles(fp, "field", "hammer_quat", 4, 1, s->hammer_quat);
  print_doubles(fp, "field", "hammer_diameter", 1, 1, &s->hammer_diameter);
  print_doubles(fp, "field", "hammer_height", 1, 1, &s->hammer_height);
  print_doubles(fp, "field", "hammer_rim", 1, 1, &s->hammer_rim);
  print_doubles(fp, "field", "hammer_axis_xy", 2, 1, s->hammer_axis_xy);
  print_doubles(fp, "points", "Points", 3, n, s->position);
  print_doubles(fp, "pointdata", "radius", 1, n, s->radius);
  print_int64(fp, "pointdata", "id", n, s->id);
  fprintf(fp, "pointdata generation Int32 1");
  for (int64_t i = 0; i < n; i++) fprintf(fp, " %d", s->generation[i]);
  fputc('\n', fp);
  print_int64(fp, "pointdata", "parent", n, s->parent);
  print_floats(fp, "pointdata", "velocity", 3, n, s->velocity);
  print_floats(fp, "pointdata", "stress", 1, n, s->stress);
  print_floats(fp, "pointdata", "criticality", 1, n, s->criticality);
  print_floats(fp, "pointdata", "displacement", 3, n, s->displacement);
  fclose(fp);
}

#define SAME_ARRAY(a, b, count) \
  ((count) == 0 || memcmp((a), (b), (size_t)(count) * sizeof *(a)) == 0)

static int same_snapshot(const crater_snapshot *a, const crater_snapshot *b) {
  int64_t n = a->count;
  int same = a->count == b->count && a->step == b->step && a->blow == b->blow &&
             a->blows == b->blows && a->n_fragments == b->n_fragments &&
             a->hammer_present == b->hammer_present;
  /* doubles compared as bytes, so -0.0 and the last bit count */
  const double *da[] = {&a->time, &a->drop_height, &a->crater_depth, &a->br,
                        &a->container_diameter, &a->container_height, &a->hammer_diameter,
                        &a->hammer_height, &a->hammer_rim};
  const double *db[] = {&b->time, &b->drop_height, &b->crater_depth, &b->br,
                        &b->container_diameter, &b->container_height, &b->hammer_diameter,
                        &b->hammer_height, &b->hammer_rim};
  for (int i = 0; i < 9; i++) same &= memcmp(da[i], db[i], sizeof(double)) == 0;
  same &= SAME_ARRAY(a->hammer_center, b->hammer_center, 3);
  same &= SAME_ARRAY(a->hammer_quat, b->hammer_quat, 4);
  same &= SAME_ARRAY(a->hammer_axis_xy, b->hammer_axis_xy, 2);
  if (!same) return 0;
  same &= SAME_ARRAY(a->id, b->id, n);
  same &= SAME_ARRAY(a->parent, b->parent, n);
  same &= SAME_ARRAY(a->generation, b->generation, n);
  same &= SAME_ARRAY(a->position, b->position, 3 * n);
  same &= SAME_ARRAY(a->radius, b->radius, n);
  same &= SAME_ARRAY(a->velocity, b->velocity, 3 * n);
  same &= SAME_ARRAY(a->stress, b->stress, n);
  same &= SAME_ARRAY(a->criticality, b->criticality, n);
  same &= SAME_ARRAY(a->displacement, b->displacement, 3 * n);
  return same;
}

static int same_file(const char *a, const char *b) {
  FILE *fa = fopen(a, "rb"), *fb = fopen(b, "rb");
  int same = fa && fb, ca = 0, cb = 0;
  while (same && (ca != EOF || cb != EOF)) {
    ca = fgetc(fa), cb = fgetc(fb);
    same = ca == cb;
  }
  if (fa) fclose(fa);
  if (fb) fclose(fb);
  return same;
}

static void round_trip(const char *name, int64_t n, crater_vtp_layout layout) {
  crater_error err = {0};
  crater_snapshot s, back;
  char vtp[256], expected[256];
  snprintf(vtp, sizeof vtp, "%s.vtp", name);
  snprintf(expected, sizeof expected, "%s.expected", name);
  make_snapshot(&s, n);
  CHECK(crater_vtp_write_layout(vtp, &s, layout, &err) == 0);
  round_measures(&s);
  write_expected(expected, &s);
  int rc = crater_vtp_read(vtp, &back, &err);
  CHECK(rc == 0);
  if (rc) fprintf(stderr, "  %s\n", err.msg);
  if (rc == 0) {
    CHECK(same_snapshot(&s, &back));
    /* and writing what was read gives the same bytes (snapshots are bit-identical, docs/model.md §13) */
    char again[256];
    snprintf(again, sizeof again, "%s_again.vtp", name);
    CHECK(crater_vtp_write_layout(again, &back, layout, &err) == 0);
    CHECK(same_file(vtp, again));
    remove(again);
    crater_snapshot_free(&back);
  }
  crater_snapshot_free(&s);
}

static long file_size(const char *path) {
  FILE *fp = fopen(path, "rb");
  if (!fp) return -1;
  fseek(fp, 0, SEEK_END);
  long n = ftell(fp);
  fclose(fp);
  return n;
}

/* Copies path to out, cut to `keep` bytes or with byte `flip` inverted. */
static void damaged_copy(const char *path, const char *out, long keep, long flip) {
  long n = file_size(path);
  unsigned char *buf = malloc((size_t)n);
  FILE *fp = fopen(path, "rb");
  CHECK(fread(buf, 1, (size_t)n, fp) == (size_t)n);
  fclose(fp);
  if (flip >= 0) buf[flip] ^= 0xff;
  fp = fopen(out, "wb");
  fwrite(buf, 1, (size_t)(keep >= 0 ? keep : n), fp);
  fclose(fp);
  free(buf);
}

static void errors(void) {
  crater_error err = {0};
  crater_snapshot s;
  CHECK(crater_vtp_read("no_such_file.vtp", &s, &err) == -1);
  CHECK(err.code == 2);
  CHECK_STR_CONTAINS(err.msg, "no_such_file.vtp");

  FILE *fp = fopen("vtk_text.vtp", "w");
  fputs("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\"></VTKFile>\n", fp);
  fclose(fp);
  CHECK(crater_vtp_read("vtk_text.vtp", &s, &err) == -1);

  /* every cut of the file fails cleanly (the reader checks every size it reads) */
  long n = file_size("vtk_5000.vtp");
  int failures = 0, tries = 0;
  for (long keep = 0; keep < n; keep += n / 97 + 1) {
    damaged_copy("vtk_5000.vtp", "vtk_cut.vtp", keep, -1);
    failures += crater_vtp_read("vtk_cut.vtp", &s, &err) == -1;
    tries++;
  }
  CHECK(failures == tries);

  /* a damaged byte inside the compressed positions is caught by zlib's checksum */
  char *text = malloc((size_t)n + 1);
  fp = fopen("vtk_5000.vtp", "rb");
  CHECK(fread(text, 1, (size_t)n, fp) == (size_t)n);
  fclose(fp);
  text[n] = '\0';
  const char *points = strstr(text, "Name=\"Points\"");
  const char *offset = points ? strstr(points, "offset=\"") : NULL;
  const char *base = strstr(text, "<AppendedData");
  base = base ? strchr(base, '_') : NULL;
  CHECK(offset && base);
  long flip = offset && base ? (long)(base + 1 - text) + atol(offset + 8) + 1000 : 0;
  free(text);
  damaged_copy("vtk_5000.vtp", "vtk_flip.vtp", -1, flip);
  CHECK(crater_vtp_read("vtk_flip.vtp", &s, &err) == -1);
  CHECK_STR_CONTAINS(err.msg, "corrupt");

  crater_snapshot ok;
  make_snapshot(&ok, 3);
  CHECK(crater_vtp_write("no_such_dir/x.vtp", &ok, &err) == -1);
  CHECK(err.code == 1);
  crater_snapshot_free(&ok);
}

/* The OVITO layout: no appended data and no compressor, and the reader still catches damage. */
static void ovito_layout(void) {
  crater_error err = {0};
  long n = file_size("vtk_ovito_5000.vtp");
  char *text = malloc((size_t)n + 1);
  FILE *fp = fopen("vtk_ovito_5000.vtp", "rb");
  CHECK(fread(text, 1, (size_t)n, fp) == (size_t)n);
  fclose(fp);
  text[n] = '\0';
  CHECK(strstr(text, "AppendedData") == NULL);
  CHECK(strstr(text, "compressor") == NULL);
  CHECK(strstr(text, "format=\"appended\"") == NULL);
  CHECK_STR_CONTAINS(text, "format=\"binary\"");
  /* inline base64 costs 4/3 of the raw bytes plus 8 per array: bigger than compressed */
  CHECK(n > file_size("vtk_5000.vtp"));

  crater_snapshot s;
  int failures = 0, tries = 0;
  for (long keep = 0; keep < n; keep += n / 97 + 1) {
    damaged_copy("vtk_ovito_5000.vtp", "vtk_cut.vtp", keep, -1);
    failures += crater_vtp_read("vtk_cut.vtp", &s, &err) == -1;
    tries++;
  }
  CHECK(failures == tries);
  /* a base64 digit turned into another character inside the positions */
  const char *points = strstr(text, "Name=\"Points\"");
  long at = points ? (long)(strchr(points, '>') - text) + 200 : 0;
  damaged_copy("vtk_ovito_5000.vtp", "vtk_flip.vtp", -1, at); /* ~digit becomes a high byte */
  CHECK(crater_vtp_read("vtk_flip.vtp", &s, &err) == -1);
  CHECK_STR_CONTAINS(err.msg, "Points");
  free(text);

  crater_snapshot ok;
  make_snapshot(&ok, 3);
  CHECK(crater_vtp_write_layout("vtk_bad_layout.vtp", &ok, (crater_vtp_layout)7, &err) == -1);
  CHECK(err.code == 2);
  crater_snapshot_free(&ok);
}

static void collection(void) {
  crater_error err = {0};
  const char *files[] = {"vtk_0.vtp", "vtk_4096.vtp", "vtk_5000.vtp", "odd & <name>.vtp"};
  const double times[] = {0.0, 0.005, 0.1 + 0.2, 1.25};
  CHECK(crater_pvd_write("vtk.pvd", 4, files, times, &err) == 0);
  FILE *fp = fopen("vtk_pvd.expected", "w");
  for (int i = 0; i < 4; i++) fprintf(fp, "%a %s\n", times[i], files[i]);
  fclose(fp);

  char text[2048] = {0};
  fp = fopen("vtk.pvd", "r");
  CHECK(fread(text, 1, sizeof text - 1, fp) > 0);
  fclose(fp);
  CHECK_STR_CONTAINS(text, "<VTKFile type=\"Collection\"");
  CHECK_STR_CONTAINS(text, "timestep=\"0.30000000000000004\"");
  CHECK_STR_CONTAINS(text, "file=\"odd &amp; &lt;name&gt;.vtp\"");
  CHECK(crater_pvd_write("vtk_empty.pvd", 0, NULL, NULL, &err) == 0);
}

/* The hammer and the container as surfaces, for vtk_reader_check.py (which checks the
 * geometry with VTK): a hammer at (1, 2, 3) turned 90 degrees about +x, a 1.2 m x 1.5 m
 * container; and the .pvd parts that put them beside the grains. */
static void geometry(void) {
  crater_error err = {0};
  crater_snapshot s;
  make_snapshot(&s, 3);
  s.hammer_present = 1;
  s.hammer_center[0] = 1, s.hammer_center[1] = 2, s.hammer_center[2] = 3;
  s.hammer_quat[0] = sqrt(0.5), s.hammer_quat[1] = sqrt(0.5), s.hammer_quat[2] = 0, s.hammer_quat[3] = 0;
  s.hammer_diameter = 0.5, s.hammer_height = 0.2;
  s.container_diameter = 1.2, s.container_height = 1.5;
  CHECK(crater_vtp_write_hammer("vtk_hammer.vtp", &s, &err) == 0);
  CHECK(crater_vtp_write_container("vtk_container.vtp", &s, &err) == 0);
  crater_snapshot_free(&s);
  const char *files[] = {"snapshot_000007.vtp", "hammer_000007.vtp", "container.vtp"};
  const double times[] = {0.5, 0.5, 0.5};
  const int parts[] = {0, 1, 2};
  CHECK(crater_pvd_write_parts("vtk_parts.pvd", 3, files, times, parts, &err) == 0);
  size_t size = 0;
  char *text = crater_read_file("vtk_parts.pvd", &size);
  CHECK(text != NULL);
  CHECK_STR_CONTAINS(text, "part=\"1\" file=\"hammer_000007.vtp\"");
  CHECK_STR_CONTAINS(text, "part=\"2\" file=\"container.vtp\"");
  int64_t *steps = NULL;
  double *at = NULL;
  /* only the grains are snapshots: the viewer and crater render list output step 7 once */
  CHECK(crater_pvd_parse_snapshots(text, &steps, &at) == 1);
  CHECK(steps && steps[0] == 7 && at[0] == 0.5);
  free(steps), free(at), free(text);
}

/* grains lo .. hi - 1 of s, as a snapshot of their own that shares s's arrays */
static crater_snapshot part_of(const crater_snapshot *s, int64_t lo, int64_t hi) {
  crater_snapshot q = *s;
  q.count = hi - lo;
  q.id += lo, q.parent += lo, q.generation += lo, q.radius += lo, q.stress += lo, q.criticality += lo;
  q.position += 3 * lo, q.velocity += 3 * lo, q.displacement += 3 * lo;
  return q;
}

/* A snapshot in pieces (output.pieces): the 5000 grains of vtk_5000 written as pieces of
 * 3000, 0 and 2000 grains, listed by vtk_pieces.pvtp, read back whole; a contact network in
 * two pieces; and the lists' errors. */
static void pieces(void) {
  crater_error err = {0};
  crater_snapshot s, back;
  make_snapshot(&s, 5000);
  round_measures(&s);
  const int64_t cut[] = {0, 3000, 3000, 5000};
  const char *names[] = {"vtk_pieces_0.vtp", "vtk_pieces_1.vtp", "vtk_pieces_2.vtp"};
  for (int k = 0; k < 3; k++) {
    crater_snapshot q = part_of(&s, cut[k], cut[k + 1]);
    CHECK(crater_vtp_write(names[k], &q, &err) == 0);
  }
  CHECK(crater_pvtp_write("vtk_pieces.pvtp", CRATER_VTP_GRAINS, 3, names, &err) == 0);
  write_expected("vtk_pieces.expected", &s);
  int rc = crater_vtp_read("vtk_pieces.pvtp", &back, &err);
  CHECK(rc == 0);
  if (rc) fprintf(stderr, "  %s\n", err.msg);
  if (rc == 0) {
    CHECK(same_snapshot(&s, &back));
    crater_snapshot_free(&back);
  }
  size_t size = 0;
  char *text = crater_read_file("vtk_pieces.pvtp", &size);
  CHECK(text != NULL);
  CHECK_STR_CONTAINS(text, "<VTKFile type=\"PPolyData\"");
  CHECK_STR_CONTAINS(text, "<PDataArray type=\"Float32\" Name=\"criticality\" NumberOfComponents=\"1\"/>");
  CHECK_STR_CONTAINS(text, "<Piece Source=\"vtk_pieces_2.vtp\"/>");
  free(text);

  /* contacts: grain k touches grain k + 1, the first 40 contacts in one piece, 59 in the other */
  crater_snapshot c = s;
  c.contact_count = 99;
  crater_snapshot_alloc_contacts(&c, 99);
  for (int64_t k = 0; k < 99; k++) {
    c.contact_index[2 * k] = k, c.contact_index[2 * k + 1] = k + 1;
    c.contact_id[2 * k] = s.id[k], c.contact_id[2 * k + 1] = s.id[k + 1];
    c.contact_force[3 * k] = 0.5 * (double)k, c.contact_force[3 * k + 2] = -(double)k;
    c.contact_normal[k] = (double)k, c.contact_overlap[k] = 1e-5 * (double)k;
  }
  crater_snapshot head = c, tail = c;
  head.contact_count = 40;
  tail.contact_count = 59;
  tail.contact_id += 80, tail.contact_index += 80, tail.contact_force += 120;
  tail.contact_normal += 40, tail.contact_overlap += 40;
  const char *contact_names[] = {"vtk_contacts_pieces_0.vtp", "vtk_contacts_pieces_1.vtp"};
  CHECK(crater_vtp_write_contacts(contact_names[0], &head, &err) == 0);
  CHECK(crater_vtp_write_contacts(contact_names[1], &tail, &err) == 0);
  CHECK(crater_pvtp_write("vtk_contacts_pieces.pvtp", CRATER_VTP_CONTACTS, 2, contact_names, &err) == 0);
  CHECK(crater_vtp_write_contacts("vtk_contacts_whole.vtp", &c, &err) == 0);
  crater_snapshot a = s, b = s;
  a.contact_count = b.contact_count = 0;
  a.contact_id = a.contact_index = b.contact_id = b.contact_index = NULL;
  a.contact_force = a.contact_normal = a.contact_overlap = b.contact_force = b.contact_normal = b.contact_overlap = NULL;
  CHECK(crater_vtp_read_contacts("vtk_contacts_pieces.pvtp", &a, &err) == 0);
  CHECK(crater_vtp_read_contacts("vtk_contacts_whole.vtp", &b, &err) == 0);
  CHECK(a.contact_count == 99 && b.contact_count == 99);
  if (a.contact_count == 99 && b.contact_count == 99) {
    CHECK(SAME_ARRAY(a.contact_id, b.contact_id, 198) && SAME_ARRAY(a.contact_index, c.contact_index, 198));
    CHECK(SAME_ARRAY(a.contact_force, b.contact_force, 297) && SAME_ARRAY(a.contact_normal, b.contact_normal, 99));
    CHECK(SAME_ARRAY(a.contact_overlap, b.contact_overlap, 99));
  }
  free(a.contact_id), free(a.contact_index), free(a.contact_force), free(a.contact_normal), free(a.contact_overlap);
  free(b.contact_id), free(b.contact_index), free(b.contact_force), free(b.contact_normal), free(b.contact_overlap);
  free(c.contact_id), free(c.contact_index), free(c.contact_force), free(c.contact_normal), free(c.contact_overlap);

  /* a list whose piece is missing names it; a Source outside the list's folder is refused;
   * a plain .vtp is not a list */
  const char *missing[] = {"vtk_pieces_0.vtp", "vtk_pieces_gone.vtp"};
  CHECK(crater_pvtp_write("vtk_pieces_missing.pvtp", CRATER_VTP_GRAINS, 2, missing, &err) == 0);
  CHECK(crater_vtp_read("vtk_pieces_missing.pvtp", &back, &err) == -1);
  CHECK_STR_CONTAINS(err.msg, "vtk_pieces_gone.vtp");
  const char *outside[] = {"../vtk_pieces_0.vtp"};
  CHECK(crater_pvtp_write("vtk_pieces_outside.pvtp", CRATER_VTP_GRAINS, 1, outside, &err) == 0);
  CHECK(crater_vtp_read("vtk_pieces_outside.pvtp", &back, &err) == -1);
  CHECK_STR_CONTAINS(err.msg, "Source");
  CHECK(crater_pvtp_write("vtk_pieces_none.pvtp", CRATER_VTP_GRAINS, 0, names, &err) == -1);
  FILE *fp = fopen("vtk_pieces_fake.pvtp", "w");
  fputs("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\">\n</VTKFile>\n", fp);
  fclose(fp);
  CHECK(crater_vtp_read("vtk_pieces_fake.pvtp", &back, &err) == -1);
  CHECK_STR_CONTAINS(err.msg, "parallel");
  crater_snapshot_free(&s);
}

int main(void) {
  geometry();
  round_trip("vtk_5000", 5000, CRATER_VTP_COMPRESSED);
  round_trip("vtk_4096", 4096, CRATER_VTP_COMPRESSED);
  round_trip("vtk_0", 0, CRATER_VTP_COMPRESSED);
  round_trip("vtk_ovito_5000", 5000, CRATER_VTP_OVITO);
  round_trip("vtk_ovito_1", 1, CRATER_VTP_OVITO); /* 1 point: base64 padding on every array */
  round_trip("vtk_ovito_0", 0, CRATER_VTP_OVITO);
  ovito_layout();
  collection();
  pieces();
  errors();
  return check_exit("test_media_vtk");
}
