/* crater study, planning: the grid of runs from the --vary axes (labels, legend text, each run's
 * resolved scene and bed key), the study folder's identity and what each run needs.
 *
 * Resuming is a question asked of each run folder, never of a database: summary.json means
 * finished (skipped), checkpoint.state means interrupted (`crater run --resume`), scene.yaml
 * alone means it died before its first checkpoint (run again with --force), nothing means
 * fresh. The study folder's identity is study.yaml + base.yaml: a different scene, --set or
 * --vary list is another study, refused without --force. */
#define _POSIX_C_SOURCE 200809L
#include "study/study.h"


#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <signal.h>
#include <sys/prctl.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "scene/scene.h"
#include "sim/run.h"
#include "study/study_internal.h"
#include "util/run_files.h"

/* ---------------------------------------------------------------- axes */

int crater_study_axis_parse(crater_study_axis *axis, const char *text, crater_error *err) {
  memset(axis, 0, sizeof *axis);
  const char *eq = strchr(text, '=');
  if (!eq || eq == text)
    return crater_fail(err, 2, "--vary %s: expected KEY=V1,V2,... (for example tamping.drop_height=2,4,6)", text);
  size_t klen = (size_t)(eq - text);
  if (klen >= sizeof axis->key) return crater_fail(err, 2, "--vary %s: key too long", text);
  memcpy(axis->key, text, klen);
  axis->key[klen] = 0;
  const char *v = eq + 1;
  if (!*v) return crater_fail(err, 2, "--vary %s: no values after '='", text);
  for (;;) {
    const char *comma = strchr(v, ',');
    size_t n = comma ? (size_t)(comma - v) : strlen(v);
    if (n == 0) {
      crater_study_axis_free(axis);
      return crater_fail(err, 2, "--vary %s: empty value in the list", text);
    }
    char *value = crater_alloc(n + 1);
    memcpy(value, v, n);
    value[n] = 0;
    axis->values = crater_realloc(axis->values, (size_t)(axis->nvalues + 1) * sizeof(char *));
    axis->values[axis->nvalues++] = value;
    if (!comma) break;
    v = comma + 1;
  }
  return 0;
}

void crater_study_axis_free(crater_study_axis *axis) {
  for (int k = 0; k < axis->nvalues; k++) free(axis->values[k]);
  free(axis->values);
  memset(axis, 0, sizeof *axis);
}

/* ---------------------------------------------------------------- small helpers */

static int write_text(const char *path, const char *text, crater_error *err) {
  crater_afile af;
  if (crater_afile_open(&af, path, err)) return -1;
  fputs(text, af.fp);
  return crater_afile_commit(&af, err);
}

static int write_if_changed(const char *path, const char *text, crater_error *err) {
  char *old = crater_read_file(path, NULL);
  int same = old && !strcmp(old, text);
  free(old);
  return same ? 0 : write_text(path, text, err);
}

/* a folder-safe version of a key or value: letters, digits and . + - stay */
static void safe_append(char *out, size_t n, const char *text) {
  size_t len = strlen(out);
  for (const char *c = text; *c && len + 1 < n; c++) {
    char ch = *c;
    int ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '.' ||
             ch == '+' || ch == '-' || ch == '_';
    out[len++] = ok ? ch : '-';
  }
  out[len] = 0;
}

static const char *unit_of(const char *key) {
#define UNIT_ROW(f, path, type, dnum, dtext, lo, hi, bed, unit, doc) {path, unit},
  static const struct {
    const char *path, *unit;
  } units[] = {CRATER_SCENE_KEYS(UNIT_ROW)};
#undef UNIT_ROW
  for (size_t k = 0; k < sizeof units / sizeof units[0]; k++)
    if (!strcmp(units[k].path, key)) return units[k].unit;
  return "";
}

/* legend text for one varied value */
/* legend text for one varied value */
static void pretty_append(char *out, size_t n, const char *key, const char *value) {
  size_t len = strlen(out);
  const char *sep = len ? ", " : "";
  if (!strcmp(key, "tamping.drop_height"))
    sfmt(out + len, n - len, "%sH = %s m", sep, value);
  else if (!strcmp(key, "breakage.enabled"))
    sfmt(out + len, n - len, "%sbreakage %s", sep, !strcmp(value, "true") ? "on" : "off");
  else {
    const char *unit = unit_of(key);
    const char *leaf = strrchr(key, '.');
    sfmt(out + len, n - len, "%s%s = %s%s%s", sep, leaf ? leaf + 1 : key, value, unit[0] ? " " : "", unit);
  }
}

/* ---------------------------------------------------------------- planning */

/* The varied keys are scene keys, each varied once and not also set; *total is the grid's
 * run count. */
static int check_axes(study *st, crater_scene *scene, long *total_out, crater_error *err) {
  const crater_study_options *opt = st->opt;
  long total = 1;
  for (int a = 0; a < st->naxes; a++) {
    const crater_study_axis *ax = &st->axes[a];
    char probe[64];
    if (crater_scene_value_text(scene, ax->key, probe, sizeof probe)) {
      /* the scene module's message names the nearest key */
      char assignment[512];
      crater_error why = {0};
      sfmt(assignment, sizeof assignment, "%s=%s", ax->key, ax->values[0]);
      crater_scene_set(scene, assignment, &why);
      const char *hint = strstr(why.msg, "unknown key");
      return crater_fail(err, 2, "--vary %s: %s", ax->key, hint ? hint : "no such scene key (crater check SCENE lists them)");
    }
    for (int b = 0; b < a; b++)
      if (!strcmp(st->axes[b].key, ax->key)) return crater_fail(err, 2, "--vary %s given twice", ax->key);
    size_t klen = strlen(ax->key);
    for (int s = 0; s < opt->nsets; s++)
      if (!strncmp(opt->sets[s], ax->key, klen) && opt->sets[s][klen] == '=')
        return crater_fail(err, 2, "%s is both set (--set %s) and varied (--vary): choose one", ax->key, opt->sets[s]);
    if (!strcmp(ax->key, "breakage.enabled")) st->breakage_axis = a;
    if (!strcmp(ax->key, "tamping.drop_height")) st->height_axis = a;
    total *= ax->nvalues;
    if (total > CRATER_STUDY_MAX_RUNS) return crater_fail(err, 2, "more than %d runs: vary fewer values", CRATER_STUDY_MAX_RUNS);
  }
  *total_out = total;
  return 0;
}

/* Run i of the grid (mixed radix over the axes, the first axis slowest): its --set list, its
 * resolved scene and bed key, its folder label, legend text and figure group. */
static int plan_run(study *st, int i, char **group_names, int *ngroups, crater_error *err) {
  const crater_study_options *opt = st->opt;
  study_run *r = &st->runs[i];
  r->nsets = opt->nsets + st->naxes;
  r->sets = crater_calloc((size_t)r->nsets, sizeof(char *));
  r->values = crater_calloc((size_t)st->naxes, sizeof(char *));
  for (int s = 0; s < opt->nsets; s++) r->sets[s] = opt->sets[s];
  /* mixed radix, the first axis slowest */
  int rest = i;
  int idx[CRATER_STUDY_MAX_AXES];
  for (int a = st->naxes - 1; a >= 0; a--) {
    idx[a] = rest % st->axes[a].nvalues;
    rest /= st->axes[a].nvalues;
  }
  for (int a = 0; a < st->naxes; a++) {
    size_t n = strlen(st->axes[a].key) + strlen(st->axes[a].values[idx[a]]) + 2;
    char *set = crater_alloc(n);
    sfmt(set, n, "%s=%s", st->axes[a].key, st->axes[a].values[idx[a]]);
    r->sets[opt->nsets + a] = set;
  }
  crater_scene rs;
  if (crater_scene_resolve(&rs, opt->scene_path, r->nsets, r->sets, err)) return -1;
  r->yaml = crater_scene_yaml_text(&rs);
  r->bed_key = crater_scene_bed_key(&rs);
  r->breakage = rs.breakage_enabled;
  r->drop_height = rs.tamping_drop_height;
  r->blows = (int)rs.tamping_blows;
  char group[512] = "";
  for (int a = 0; a < st->naxes; a++) {
    char value[CRATER_TEXT_MAX];
    crater_scene_value_text(&rs, st->axes[a].key, value, sizeof value);
    r->values[a] = crater_strdup(value);
    if (a) safe_append(r->label, sizeof r->label, "_");
    safe_append(r->label, sizeof r->label, st->axes[a].key);
    safe_append(r->label, sizeof r->label, "-");
    safe_append(r->label, sizeof r->label, value);
    pretty_append(r->pretty, sizeof r->pretty, st->axes[a].key, value);
    if (a != st->breakage_axis) pretty_append(group, sizeof group, st->axes[a].key, value);
  }
  sfmt(r->group_pretty, sizeof r->group_pretty, "%s", group[0] ? group : "all runs");
  r->group = -1;
  for (int g = 0; g < *ngroups; g++)
    if (!strcmp(group_names[g], r->group_pretty)) r->group = g;
  if (r->group < 0) {
    group_names[*ngroups] = r->group_pretty;
    r->group = (*ngroups)++;
  }
  for (int j = 0; j < i; j++)
    if (!strcmp(st->runs[j].label, r->label))
      return crater_fail(err, 2, "--vary: two values give the same run (%s): each value must differ", r->label);
  return 0;
}

/* study.yaml: the study folder's identity, the varied keys and the run folders */
static char *study_identity(const study *st) {
  char *text = NULL;
  size_t len = 0;
  FILE *mem = open_memstream(&text, &len);
  fprintf(mem, "# crater study: the varied keys and one run folder per combination;\n");
  fprintf(mem, "# every run is base.yaml (the resolved scene) with its values set.\n");
  fprintf(mem, "name: %s\nvary:\n", st->name);
  for (int a = 0; a < st->naxes; a++) {
    fprintf(mem, "  %s: [", st->axes[a].key);
    for (int v = 0; v < st->axes[a].nvalues; v++) fprintf(mem, "%s%s", v ? ", " : "", st->axes[a].values[v]);
    fprintf(mem, "]\n");
  }
  fprintf(mem, "runs:\n");
  for (int i = 0; i < st->nruns; i++) fprintf(mem, "  - %s\n", st->runs[i].label);
  fclose(mem);
  return text;
}

int study_plan(study *st, crater_error *err) {
  const crater_study_options *opt = st->opt;
  st->naxes = opt->naxes;
  st->axes = opt->axes;
  st->breakage_axis = st->height_axis = -1;
  if (opt->naxes < 1) return crater_fail(err, 2, "nothing to vary: give at least one --vary KEY=V1,V2,...");
  if (opt->naxes > CRATER_STUDY_MAX_AXES) return crater_fail(err, 2, "at most %d --vary", CRATER_STUDY_MAX_AXES);
  crater_scene scene;
  if (crater_scene_resolve(&scene, opt->scene_path, opt->nsets, opt->sets, err)) return -1;
  sfmt(st->name, sizeof st->name, "%s", scene.name);
  st->base_yaml = crater_scene_yaml_text(&scene);
  long total = 0;
  if (check_axes(st, &scene, &total, err)) return -1;
  st->nruns = (int)total;
  st->runs = crater_calloc((size_t)total, sizeof(study_run));
  int rc = 0;
  char **group_names = crater_calloc((size_t)total, sizeof(char *));
  st->ngroups = 0;
  for (int i = 0; i < st->nruns && !rc; i++) rc = plan_run(st, i, group_names, &st->ngroups, err);
  free(group_names);
  if (rc) return -1;
  st->study_yaml = study_identity(st);
  return 0;
}

/* A resolved scene past its header comments, which say where it was read from: the same scene
 * named by another path (relative, absolute, or on another machine where the study's kept runs
 * were put back) is the same study. */
static const char *past_header(const char *yaml) {
  while (*yaml == '#') {
    const char *eol = strchr(yaml, '\n');
    if (!eol) return yaml + strlen(yaml);
    yaml = eol + 1;
  }
  return yaml;
}

/* Where two texts first differ: the 1-based line of `a`, and that line of each, without its
 * comment (at most n bytes each; "" past the end). */
static int first_difference(const char *a, const char *b, char *line_a, char *line_b, size_t n) {
  int line = 1;
  while (*a || *b) {
    size_t la = strcspn(a, "\n"), lb = strcspn(b, "\n");
    if (la != lb || strncmp(a, b, la)) {
      const char *ca = memchr(a, '#', la), *cb = memchr(b, '#', lb);
      size_t ka = ca ? (size_t)(ca - a) : la, kb = cb ? (size_t)(cb - b) : lb;
      while (ka > 0 && a[ka - 1] == ' ') ka--;
      while (kb > 0 && b[kb - 1] == ' ') kb--;
      snprintf(line_a, n, "%.*s", (int)ka, a);
      snprintf(line_b, n, "%.*s", (int)kb, b);
      return line;
    }
    a += la + (a[la] == '\n'), b += lb + (b[lb] == '\n');
    line++;
  }
  return 0;
}

/* The guard: DIR is new, or holds this very study (resume), or --force. */
int study_guard(study *st, crater_error *err) {
  char path[4400];
  int same = 0;
  crater_study_path(path, sizeof path, st->dir, CRATER_STUDY_PLAN);
  if (crater_file_exists(path)) {
    char *theirs = crater_read_file(path, NULL), *base = NULL;
    crater_study_path(path, sizeof path, st->dir, CRATER_STUDY_BASE);
    base = crater_read_file(path, NULL);
    same = theirs && base && !strcmp(theirs, st->study_yaml) && !strcmp(past_header(base), past_header(st->base_yaml));
    /* what differs, for the message: the varied keys, or the first line of the resolved scene */
    char where[1200] = "", kept[400], now[400];
    if (!same && theirs && strcmp(theirs, st->study_yaml))
      snprintf(where, sizeof where, " (its %s varies other keys or values)", crater_study_file_name(CRATER_STUDY_PLAN));
    else if (!same && base) {
      const char *b = past_header(base), *ours = past_header(st->base_yaml);
      int header_lines = 0;
      for (const char *c = base; c < b; c++) header_lines += *c == '\n';
      int line = first_difference(b, ours, kept, now, sizeof kept);
      if (line)
        snprintf(where, sizeof where, " (its %s, line %d, holds \"%s\" where this study's scene has \"%s\": another scene, "
                 "--set, or a crater that writes other keys)", crater_study_file_name(CRATER_STUDY_BASE), header_lines + line,
                 kept, now);
    }
    free(theirs);
    free(base);
    if (!same && !st->opt->force)
      return crater_fail(err, 2, "%s holds another study%s: use --force to replace it, or -o to choose another folder",
                         st->dir, where[0] ? where : " (a different scene, --set or --vary)");
  } else if (crater_file_exists(st->dir) && !crater_dir_is_empty(st->dir) && !st->opt->force) {
    return crater_fail(err, 2, "%s is not empty and holds no crater study: use -o to choose another folder, or --force",
                       st->dir);
  }
  if (crater_mkdir_p(st->dir, err)) return -1;
  /* rewritten only when they change, so that re-running a finished study touches nothing (the
   * same study read from another path keeps the base.yaml it has) */
  crater_study_path(path, sizeof path, st->dir, CRATER_STUDY_BASE);
  if (!same && write_if_changed(path, st->base_yaml, err)) return -1;
  crater_study_path(path, sizeof path, st->dir, CRATER_STUDY_PLAN);
  return write_if_changed(path, st->study_yaml, err);
}

void study_classify(study *st) {
  for (int i = 0; i < st->nruns; i++) {
    study_run *r = &st->runs[i];
    char dir[4400];
    sfmt(dir, sizeof dir, "%s/%s", st->dir, r->label);
    if (st->opt->force) r->state = crater_file_exists(dir) ? RUN_REDO : RUN_FRESH;
    else if (study_path_exists(dir, CRATER_RUN_SUMMARY)) r->state = RUN_DONE;
    else if (study_path_exists(dir, CRATER_RUN_CHECKPOINT) && study_path_exists(dir, CRATER_RUN_SCENE)) r->state = RUN_RESUME;
    else if (crater_file_exists(dir) && !crater_dir_is_empty(dir)) r->state = RUN_REDO;
    else r->state = RUN_FRESH;
    if (r->state == RUN_DONE) r->result = RESULT_SKIPPED;
  }
}

