/* The scene model: keys.h expanded into a descriptor table, defaults, typed and
 * range-checked assignment of one value, cross-key validation and comparison.
 *
 * Every way a value enters a scene (a YAML file, a --set override) goes through
 * scene_assign(), so the checks and the wording of errors are the same everywhere. */
#define _XOPEN_SOURCE 700 /* realpath */
#include "scene/scene_private.h"

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* ---- the descriptor table ---- */

#define KEY_CHOICES_REAL(f)
#define KEY_CHOICES_INT(f)
#define KEY_CHOICES_BOOL(f)
#define KEY_CHOICES_TEXT(f)
#define KEY_CHOICES_PATH(f)
#define KEY_CHOICES_ENUM(f) static const char *const choices_##f[] = {CRATER_ENUM_##f};
#define KEY_DEFINE_CHOICES(f, path, type, dnum, dtext, lo, hi, bed, unit, doc) KEY_CHOICES_##type(f)
CRATER_SCENE_KEYS(KEY_DEFINE_CHOICES)

#define KEY_CHOICE_LIST_REAL(f) NULL, 0
#define KEY_CHOICE_LIST_INT(f) NULL, 0
#define KEY_CHOICE_LIST_BOOL(f) NULL, 0
#define KEY_CHOICE_LIST_TEXT(f) NULL, 0
#define KEY_CHOICE_LIST_PATH(f) NULL, 0
#define KEY_CHOICE_LIST_ENUM(f) choices_##f, (int)(sizeof choices_##f / sizeof choices_##f[0])
#define KEY_DESCRIPTOR(f, path, type, dnum, dtext, lo, hi, bed, unit, doc) \
  {path, KEY_##type, dnum, dtext, lo, hi, unit, doc, offsetof(crater_scene, f), KEY_CHOICE_LIST_##type(f), bed},

const scene_key scene_keys[] = {CRATER_SCENE_KEYS(KEY_DESCRIPTOR)};
const int scene_key_count = (int)(sizeof scene_keys / sizeof scene_keys[0]);

#define FIELD(scene, key, T) ((T *)((char *)(scene) + (key)->offset))
#define CFIELD(scene, key, T) ((const T *)((const char *)(scene) + (key)->offset))

const scene_key *scene_key_find(const char *path, size_t len) {
  for (int i = 0; i < scene_key_count; i++)
    if (strlen(scene_keys[i].path) == len && !memcmp(scene_keys[i].path, path, len))
      return &scene_keys[i];
  return NULL;
}

int scene_is_section(const char *path, size_t len) {
  for (int i = 0; i < scene_key_count; i++) {
    const char *k = scene_keys[i].path;
    if (strlen(k) > len && !memcmp(k, path, len) && k[len] == '.') return 1;
  }
  return 0;
}

const char *scene_section_example(const char *section, size_t len) {
  for (int i = 0; i < scene_key_count; i++) {
    const char *k = scene_keys[i].path;
    if (strlen(k) > len && !memcmp(k, section, len) && k[len] == '.') return k;
  }
  return "";
}

/* ---- small text helpers ---- */

void scene_file_stem(const char *path, char *out, size_t n) {
  const char *base = strrchr(path, '/');
  base = base ? base + 1 : path;
  const char *dot = strrchr(base, '.');
  size_t len = (dot && dot != base) ? (size_t)(dot - base) : strlen(base);
  snprintf(out, n, "%.*s", (int)len, base);
}

void scene_quote_for_message(const char *text, size_t len, char *out, size_t n) {
  /* long values are cut so that the message stays one readable line */
  enum { SHOWN = 60 };
  size_t j = 0;
  if (n < 8) {
    if (n) out[0] = 0;
    return;
  }
  out[j++] = '"';
  for (size_t i = 0; i < len && j + 6 < n; i++) {
    if (i == SHOWN) {
      memcpy(out + j, "...", 3);
      j += 3;
      break;
    }
    unsigned char c = (unsigned char)text[i];
    out[j++] = (c < 0x20 || c == 0x7f) ? '?' : (char)c;
  }
  out[j++] = '"';
  out[j] = 0;
}

int scene_parse_number(const char *text, size_t len, double *out) {
  char buf[128];
  size_t i = 0, digits = 0;
  if (len == 0 || len >= sizeof buf) return -1;
  if (text[i] == '+' || text[i] == '-') i++;
  while (i < len && text[i] >= '0' && text[i] <= '9') i++, digits++;
  if (i < len && text[i] == '.') {
    i++;
    while (i < len && text[i] >= '0' && text[i] <= '9') i++, digits++;
  }
  if (digits == 0) return -1;
  if (i < len && (text[i] == 'e' || text[i] == 'E')) {
    size_t exp_digits = 0;
    i++;
    if (i < len && (text[i] == '+' || text[i] == '-')) i++;
    while (i < len && text[i] >= '0' && text[i] <= '9') i++, exp_digits++;
    if (exp_digits == 0) return -1;
  }
  if (i != len) return -1;
  memcpy(buf, text, len);
  buf[len] = 0;
  errno = 0;
  double x = strtod(buf, NULL);
  if (!isfinite(x)) return -1; /* 1e999 overflows: not a usable number */
  *out = x;
  return 0;
}

/* ---- nearest-key suggestion ---- */

static size_t edit_distance(const char *a, const char *b) {
  size_t la = strlen(a), lb = strlen(b);
  if (la > 127 || lb > 127) return (size_t)-1;
  size_t row[128];
  for (size_t j = 0; j <= lb; j++) row[j] = j;
  for (size_t i = 1; i <= la; i++) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= lb; j++) {
      size_t up = row[j];
      size_t best = diag + (a[i - 1] != b[j - 1]);
      if (up + 1 < best) best = up + 1;
      if (row[j - 1] + 1 < best) best = row[j - 1] + 1;
      row[j] = best;
      diag = up;
    }
  }
  return row[lb];
}

static const char *leaf_of(const char *path) {
  const char *dot = strrchr(path, '.');
  return dot ? dot + 1 : path;
}

void scene_suggest(const char *path, char *out, size_t n) {
  char best[256] = "";
  size_t best_distance = (size_t)-1;
  /* candidates: every key and every section it lies in ("breakage", "breakage.measure") */
  for (int i = 0; i < scene_key_count; i++) {
    const char *k = scene_keys[i].path;
    for (const char *end = strchr(k, '.');; end = strchr(end + 1, '.')) {
      char candidate[256];
      snprintf(candidate, sizeof candidate, "%.*s", (int)(end ? (size_t)(end - k) : strlen(k)), k);
      size_t d = edit_distance(path, candidate);
      if (d < best_distance) {
        best_distance = d;
        snprintf(best, sizeof best, "%s", candidate);
      }
      if (!end) break;
    }
  }
  /* the leaf is what was mistyped: "contaner" may be 2 edits off, "rhh" only 1 */
  size_t allowed = strlen(leaf_of(path)) / 3;
  if (allowed < 1) allowed = 1;
  if (allowed > 3) allowed = 3;
  if (best_distance <= allowed) {
    snprintf(out, n, " (did you mean %s?)", best);
    return;
  }
  /* a known key put in the wrong section: the same leaf name elsewhere */
  const char *leaf = leaf_of(path);
  const scene_key *match = NULL;
  int matches = 0;
  for (int i = 0; i < scene_key_count; i++)
    if (!strcmp(leaf_of(scene_keys[i].path), leaf)) match = &scene_keys[i], matches++;
  if (matches == 1 && leaf != path) snprintf(out, n, " (did you mean %s?)", match->path);
  else if (n) out[0] = 0;
}

/* ---- defaults, comparison ---- */

void crater_scene_defaults(crater_scene *scene) {
  memset(scene, 0, sizeof *scene);
  for (int i = 0; i < scene_key_count; i++) {
    const scene_key *k = &scene_keys[i];
    switch (k->type) {
      case KEY_REAL: *FIELD(scene, k, double) = k->default_number; break;
      case KEY_INT: *FIELD(scene, k, int64_t) = (int64_t)k->default_number; break;
      case KEY_BOOL: *FIELD(scene, k, int) = k->default_number != 0; break;
      case KEY_ENUM: *FIELD(scene, k, int) = (int)k->default_number; break;
      case KEY_TEXT:
      case KEY_PATH: snprintf(FIELD(scene, k, char), CRATER_TEXT_MAX, "%s", k->default_text); break;
    }
  }
  /* the name defaults to the scene file's stem; a scene made of defaults only is "scene" */
  snprintf(scene->name, sizeof scene->name, "scene");
}

int crater_scene_equal(const crater_scene *a, const crater_scene *b) {
  for (int i = 0; i < scene_key_count; i++) {
    const scene_key *k = &scene_keys[i];
    switch (k->type) {
      case KEY_REAL:
        if (*CFIELD(a, k, double) != *CFIELD(b, k, double)) return 0;
        break;
      case KEY_INT:
        if (*CFIELD(a, k, int64_t) != *CFIELD(b, k, int64_t)) return 0;
        break;
      case KEY_BOOL:
      case KEY_ENUM:
        if (*CFIELD(a, k, int) != *CFIELD(b, k, int)) return 0;
        break;
      case KEY_TEXT:
      case KEY_PATH:
        if (strcmp(CFIELD(a, k, char), CFIELD(b, k, char))) return 0;
        break;
    }
  }
  return 1;
}

/* ---- assignment of one value ---- */

static int is_null_text(const scene_value *v) {
  if (v->kind == VALUE_NULL) return 1;
  if (v->kind != VALUE_SCALAR || v->quoted) return 0;
  static const char *const nulls[] = {"", "~", "null", "Null", "NULL"};
  for (size_t i = 0; i < sizeof nulls / sizeof nulls[0]; i++)
    if (strlen(nulls[i]) == v->len && !memcmp(nulls[i], v->text, v->len)) return 1;
  return 0;
}

static const char *kind_name(const scene_value *v) {
  switch (v->kind) {
    case VALUE_MAPPING: return "a mapping";
    case VALUE_SEQUENCE: return "a sequence";
    case VALUE_NULL: return "nothing";
    default: return "a scalar";
  }
}

/* "got ..." part of a type error: the text itself for scalars, the kind otherwise */
static void describe_value(const scene_value *v, char *out, size_t n) {
  if (v->kind == VALUE_SCALAR && v->len > 0) scene_quote_for_message(v->text, v->len, out, n);
  else if (v->kind == VALUE_SCALAR) snprintf(out, n, "nothing");
  else snprintf(out, n, "%s", kind_name(v));
}

static void format_bound(double x, scene_key_type type, char *out, size_t n) {
  if (type == KEY_INT) snprintf(out, n, "%.0f", x);
  else snprintf(out, n, "%g", x);
}

static int range_error(const scene_key *k, const char *where, const scene_value *v,
                       crater_error *err) {
  char lo[40], hi[40];
  format_bound(k->min, k->type, lo, sizeof lo);
  format_bound(k->max, k->type, hi, sizeof hi);
  /* the value is a valid number here, so it is short and printable: show it as written */
  return crater_fail(err, 2, "%s: %.*s is out of range [%s, %s]", where, (int)v->len, v->text,
                     lo, hi);
}

static int assign_path(crater_scene *scene, const scene_key *k, const char *text,
                       const char *where, const char *base_dir, crater_error *err) {
  char *field = FIELD(scene, k, char);
  if (!text[0]) {
    field[0] = 0;
    return 0;
  }
  char joined[CRATER_TEXT_MAX + 8];
  crater_path_join(joined, sizeof joined, base_dir, text);
  struct stat st;
  if (stat(joined, &st) != 0)
    return crater_fail(err, 2, "%s: %s: cannot read: %s", where, joined, strerror(errno));
  if (S_ISDIR(st.st_mode))
    return crater_fail(err, 2, "%s: %s: is a folder, not a file", where, joined);
  /* stored absolute, so a scene.yaml written into a run folder still finds the file */
  char *absolute = realpath(joined, NULL);
  if (!absolute)
    return crater_fail(err, 2, "%s: %s: cannot read: %s", where, joined, strerror(errno));
  size_t len = strlen(absolute);
  if (len >= CRATER_TEXT_MAX) {
    free(absolute);
    return crater_fail(err, 2, "%s: path longer than %d characters", where, CRATER_TEXT_MAX - 1);
  }
  memcpy(field, absolute, len + 1);
  free(absolute);
  return 0;
}

int scene_assign(crater_scene *scene, const scene_key *k, const scene_value *v,
                 const char *where, const char *base_dir, crater_error *err) {
  char got[96];
  describe_value(v, got, sizeof got);
  int is_scalar = v->kind == VALUE_SCALAR || v->kind == VALUE_NULL;

  switch (k->type) {
    case KEY_REAL:
    case KEY_INT: {
      double x;
      const char *want = k->type == KEY_REAL ? "a number" : "an integer";
      if (!is_scalar || v->kind == VALUE_NULL || v->quoted ||
          scene_parse_number(v->text, v->len, &x) != 0)
        return crater_fail(err, 2, "%s: expected %s, got %s", where, want, got);
      if (k->type == KEY_INT && (x != floor(x) || fabs(x) > 9.0e18))
        return crater_fail(err, 2, "%s: expected an integer, got %s", where, got);
      if (!(x >= k->min && x <= k->max)) return range_error(k, where, v, err);
      if (k->type == KEY_REAL) {
        *FIELD(scene, k, double) = x;
      } else {
        /* plain digits convert exactly; 1e5 style goes through the (integral) double */
        char buf[128]; /* scene_parse_number accepted it, so it is shorter than this */
        int64_t value = (int64_t)x;
        memcpy(buf, v->text, v->len);
        buf[v->len] = 0;
        if (strcspn(buf, ".eE") == v->len) value = (int64_t)strtoll(buf, NULL, 10);
        *FIELD(scene, k, int64_t) = value;
      }
      return 0;
    }
    case KEY_BOOL: {
      static const char *const yes[] = {"true", "True", "TRUE"};
      static const char *const no[] = {"false", "False", "FALSE"};
      if (is_scalar && v->kind == VALUE_SCALAR && !v->quoted)
        for (int i = 0; i < 3; i++) {
          if (strlen(yes[i]) == v->len && !memcmp(yes[i], v->text, v->len)) {
            *FIELD(scene, k, int) = 1;
            return 0;
          }
          if (strlen(no[i]) == v->len && !memcmp(no[i], v->text, v->len)) {
            *FIELD(scene, k, int) = 0;
            return 0;
          }
        }
      return crater_fail(err, 2, "%s: expected true or false, got %s", where, got);
    }
    case KEY_ENUM: {
      char list[512] = "";
      if (v->kind == VALUE_SCALAR)
        for (int i = 0; i < k->choice_count; i++)
          if (strlen(k->choices[i]) == v->len && !memcmp(k->choices[i], v->text, v->len)) {
            *FIELD(scene, k, int) = i;
            return 0;
          }
      for (int i = 0; i < k->choice_count; i++) {
        size_t used = strlen(list);
        snprintf(list + used, sizeof list - used, "%s%s", i ? ", " : "", k->choices[i]);
      }
      return crater_fail(err, 2, "%s: %s is not one of %s", where, got, list);
    }
    case KEY_TEXT:
    case KEY_PATH: {
      if (!is_scalar) return crater_fail(err, 2, "%s: expected text, got %s", where, got);
      char text[CRATER_TEXT_MAX];
      if (is_null_text(v)) {
        text[0] = 0;
      } else {
        if (v->len >= CRATER_TEXT_MAX)
          return crater_fail(err, 2, "%s: text longer than %d characters", where, CRATER_TEXT_MAX - 1);
        if (memchr(v->text, 0, v->len))
          return crater_fail(err, 2, "%s: text contains a NUL character", where);
        memcpy(text, v->text, v->len);
        text[v->len] = 0;
      }
      if (k->type == KEY_PATH) return assign_path(scene, k, text, where, base_dir, err);
      /* an empty name falls back to the default: the scene file's stem */
      if (!text[0] && k->offset == offsetof(crater_scene, name)) {
        if (scene->source_path[0]) scene_file_stem(scene->source_path, text, sizeof text);
        else snprintf(text, sizeof text, "scene");
      }
      snprintf(FIELD(scene, k, char), CRATER_TEXT_MAX, "%s", text);
      return 0;
    }
  }
  return crater_fail(err, 2, "%s: unsupported key type", where);
}

/* ---- cross-key checks ---- */

int crater_scene_validate(const crater_scene *s, crater_error *err) {
  char where[CRATER_TEXT_MAX + 4] = "";
  char a[32], b[32];
  if (s->source_path[0]) snprintf(where, sizeof where, "%s: ", s->source_path);

  /* the name becomes the run folder out/NAME */
  if (!s->name[0] || strchr(s->name, '/') || !strcmp(s->name, ".") || !strcmp(s->name, ".."))
    return crater_fail(err, 2, "%sname: \"%s\" cannot be used as a folder name", where, s->name);
  for (const char *c = s->name; *c; c++)
    if ((unsigned char)*c < 0x20)
      return crater_fail(err, 2, "%sname: contains a control character", where);

  /* H.264 with yuv420p needs even frame sizes */
  if (s->render_width % 2)
    return crater_fail(err, 2, "%srender.width: %" PRId64 " must be even (H.264 yuv420p frames)",
                       where, s->render_width);
  if (s->render_height % 2)
    return crater_fail(err, 2, "%srender.height: %" PRId64 " must be even (H.264 yuv420p frames)",
                       where, s->render_height);

  /* snapshots and the settling cadence are taken on output steps, so their periods are a
   * whole number of them */
  const struct { const char *key; double value; } periods[] = {
      {"output.snapshot_every", s->output_snapshot_every},
      {"output.settle_every", s->output_settle_every},
  };
  for (size_t k = 0; k < sizeof periods / sizeof periods[0]; k++) {
    double ratio = periods[k].value / s->output_every;
    double whole = floor(ratio + 0.5);
    if (whole < 1 || fabs(ratio - whole) > 1e-9 * whole)
      return crater_fail(err, 2, "%s%s: %s is not a multiple of output.every (%s)", where, periods[k].key,
                         crater_fmt_double(a, periods[k].value), crater_fmt_double(b, s->output_every));
  }

  if (s->tamping_blows > 0 && s->hammer_diameter >= s->container_diameter)
    return crater_fail(err, 2,
                       "%shammer.diameter: %s does not fit in the container (container.diameter %s)",
                       where, crater_fmt_double(a, s->hammer_diameter),
                       crater_fmt_double(b, s->container_diameter));

  if (s->breakage_measure_diameter > s->container_diameter)
    return crater_fail(err, 2,
                       "%sbreakage.measure.diameter: %s is wider than the container "
                       "(container.diameter %s)",
                       where, crater_fmt_double(a, s->breakage_measure_diameter),
                       crater_fmt_double(b, s->container_diameter));
  if (s->breakage_measure_height > s->container_height)
    return crater_fail(err, 2,
                       "%sbreakage.measure.height: %s is taller than the container "
                       "(container.height %s)",
                       where, crater_fmt_double(a, s->breakage_measure_height),
                       crater_fmt_double(b, s->container_height));

  if (!s->particles_file[0]) {
    /* generated grains: they must fit, and breakage must be able to split them */
    double d = 2 * s->particles_radius;
    if (d >= s->container_diameter || d >= s->container_height)
      return crater_fail(err, 2,
                         "%sparticles.radius: %s: grains do not fit in the container "
                         "(container.diameter %s)",
                         where, crater_fmt_double(a, s->particles_radius),
                         crater_fmt_double(b, s->container_diameter));
    if (s->particles_psd == PSD_UNIFORM && s->particles_radius_min > s->particles_radius)
      return crater_fail(err, 2, "%sparticles.radius_min: %s is larger than particles.radius %s", where,
                         crater_fmt_double(a, s->particles_radius_min), crater_fmt_double(b, s->particles_radius));
    if (s->breakage_enabled && s->breakage_min_diameter >= d)
      return crater_fail(err, 2,
                         "%sbreakage.min_diameter: %s must be smaller than the grain diameter "
                         "2*particles.radius = %s (or set breakage.enabled: false)",
                         where, crater_fmt_double(a, s->breakage_min_diameter),
                         crater_fmt_double(b, d));
  } else {
    /* the packing is read here so that `crater check` reports a bad CSV before a run */
    crater_packing packing;
    if (crater_packing_read_csv(&packing, s->particles_file, err) != 0) return -1;
    int rc = crater_packing_check(&packing, s, s->particles_file, err);
    crater_packing_free(&packing);
    if (rc != 0) return -1;
  }
  return 0;
}

/* ---- command-line helpers ---- */

int crater_scene_arg_set(int argc, char **argv, int *i, const char **assignment,
                         crater_error *err) {
  const char *arg = argv[*i];
  if (!strncmp(arg, "--set=", 6)) {
    *assignment = arg + 6;
    return 1;
  }
  if (strcmp(arg, "--set") != 0) return 0;
  if (*i + 1 >= argc)
    return crater_fail(err, 2, "--set needs a section.key=value argument");
  *i += 1;
  *assignment = argv[*i];
  return 1;
}

int crater_scene_resolve(crater_scene *scene, const char *path, int set_count,
                         const char *const *sets, crater_error *err) {
  if (path) {
    if (crater_scene_load(scene, path, err) != 0) return -1;
  } else {
    crater_scene_defaults(scene);
  }
  for (int i = 0; i < set_count; i++)
    if (crater_scene_set(scene, sets[i], err) != 0) return -1;
  return crater_scene_validate(scene, err);
}

int crater_scene_value_text(const crater_scene *scene, const char *key, char *out, size_t n) {
  const scene_key *k = scene_key_find(key, strlen(key));
  if (!k) {
    if (n) out[0] = 0;
    return -1;
  }
  scene_format_value(scene, k, out, n);
  return 0;
}
