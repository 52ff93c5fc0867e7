/* crater study: plan the grid, settle the shared beds, run N children at a time, gather.
 *
 * Resuming is a question asked of each run folder, never of a database: summary.json means
 * finished (skipped), checkpoint.state means interrupted (`crater run --resume`), scene.yaml
 * alone means it died before its first checkpoint (run again with --force), nothing means
 * fresh. The study folder's identity is study.yaml + base.yaml: a different scene, --set or
 * --vary list is another study, refused without --force.
 *
 * The beds are settled before any run starts, one child per distinct bed (blows 0, duration
 * 0, every output off), so that N runs never race to settle and save the same bed. */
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

/* snprintf for paths and labels: the folders are bounded and a cut path only fails to open,
 * so the compiler's truncation analysis (which cannot see those bounds) is not needed */
static int sfmt(char *out, size_t n, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static int sfmt(char *out, size_t n, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  int len = vsnprintf(out, n, fmt, ap);
  va_end(ap);
  /* what was written, so that appending calls stay inside the buffer */
  return len < 0 ? 0 : (size_t)len >= n ? (int)(n ? n - 1 : 0) : len;
}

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

static int path_exists(const char *dir, const char *name) {
  char path[4400];
  sfmt(path, sizeof path, "%s/%s", dir, name);
  return crater_file_exists(path);
}


static double mtime_of(const char *path) {
  struct stat sb;
  if (stat(path, &sb)) return -1;
  return (double)sb.st_mtim.tv_sec + 1e-9 * (double)sb.st_mtim.tv_nsec;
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

static int plan(study *st, crater_error *err) {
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
  long total = 1;
  for (int a = 0; a < st->naxes; a++) {
    const crater_study_axis *ax = &st->axes[a];
    char probe[64];
    if (crater_scene_value_text(&scene, ax->key, probe, sizeof probe)) {
      /* the scene module's message names the nearest key */
      char assignment[512];
      crater_error why = {0};
      sfmt(assignment, sizeof assignment, "%s=%s", ax->key, ax->values[0]);
      crater_scene_set(&scene, assignment, &why);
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
  st->nruns = (int)total;
  st->runs = crater_calloc((size_t)total, sizeof(study_run));
  int ngroups = 0;
  char **group_names = crater_calloc((size_t)total, sizeof(char *));
  for (int i = 0; i < st->nruns; i++) {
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
    if (crater_scene_resolve(&rs, opt->scene_path, r->nsets, r->sets, err)) {
      free(group_names);
      return -1;
    }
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
    for (int g = 0; g < ngroups; g++)
      if (!strcmp(group_names[g], r->group_pretty)) r->group = g;
    if (r->group < 0) {
      group_names[ngroups] = r->group_pretty;
      r->group = ngroups++;
    }
    for (int j = 0; j < i; j++)
      if (!strcmp(st->runs[j].label, r->label)) {
        free(group_names);
        return crater_fail(err, 2, "--vary: two values give the same run (%s): each value must differ", r->label);
      }
  }
  free(group_names);
  /* the identity of the study */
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
  st->study_yaml = text;
  return 0;
}

/* The guard: DIR is new, or holds this very study (resume), or --force. */
static int guard(study *st, crater_error *err) {
  char path[4400];
  sfmt(path, sizeof path, "%s/study.yaml", st->dir);
  if (crater_file_exists(path)) {
    char *theirs = crater_read_file(path, NULL), *base = NULL;
    sfmt(path, sizeof path, "%s/base.yaml", st->dir);
    base = crater_read_file(path, NULL);
    int same = theirs && base && !strcmp(theirs, st->study_yaml) && !strcmp(base, st->base_yaml);
    free(theirs);
    free(base);
    if (!same && !st->opt->force)
      return crater_fail(err, 2,
                         "%s holds another study (a different scene, --set or --vary): use --force to replace it, "
                         "or -o to choose another folder",
                         st->dir);
  } else if (crater_file_exists(st->dir) && !crater_dir_is_empty(st->dir) && !st->opt->force) {
    return crater_fail(err, 2, "%s is not empty and holds no crater study: use -o to choose another folder, or --force",
                       st->dir);
  }
  if (crater_mkdir_p(st->dir, err)) return -1;
  /* rewritten only when they change, so that re-running a finished study touches nothing */
  sfmt(path, sizeof path, "%s/base.yaml", st->dir);
  if (write_if_changed(path, st->base_yaml, err)) return -1;
  sfmt(path, sizeof path, "%s/study.yaml", st->dir);
  return write_if_changed(path, st->study_yaml, err);
}

static void classify(study *st) {
  for (int i = 0; i < st->nruns; i++) {
    study_run *r = &st->runs[i];
    char dir[4400];
    sfmt(dir, sizeof dir, "%s/%s", st->dir, r->label);
    if (st->opt->force) r->state = crater_file_exists(dir) ? RUN_REDO : RUN_FRESH;
    else if (path_exists(dir, "summary.json")) r->state = RUN_DONE;
    else if (path_exists(dir, "checkpoint.state") && path_exists(dir, "scene.yaml")) r->state = RUN_RESUME;
    else if (crater_file_exists(dir) && !crater_dir_is_empty(dir)) r->state = RUN_REDO;
    else r->state = RUN_FRESH;
    if (r->state == RUN_DONE) r->result = RESULT_SKIPPED;
  }
}

/* ---------------------------------------------------------------- children */

static volatile sig_atomic_t stop_signal = 0;
static void on_signal(int sig) { stop_signal = sig; }

typedef CRATER_ARRAY(char *) arg_list;

static void arg_push(arg_list *args, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void arg_push(arg_list *args, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  va_list again;
  va_copy(again, ap);
  int n = vsnprintf(NULL, 0, fmt, ap);
  char *text = crater_alloc((size_t)(n > 0 ? n : 0) + 1);
  vsnprintf(text, (size_t)(n > 0 ? n : 0) + 1, fmt, again);
  va_end(again);
  va_end(ap);
  crater_array_push(*args, text);
}

static void args_free(arg_list *args) {
  for (size_t k = 0; k < args->count; k++) free(args->data[k]);
  crater_array_free(*args);
}

/* Starts `exe ARGS` with stdout and stderr appended to LOG; returns the pid or -1. */
static pid_t spawn(const char *exe, arg_list *args, const char *log, int threads, crater_error *err) {
  crater_array_push(*args, NULL);
  int fd = open(log, O_WRONLY | O_CREAT | O_APPEND, 0644);
  if (fd < 0) {
    crater_fail(err, 1, "%s: cannot write: %s", log, strerror(errno));
    args->count--;
    return -1;
  }
  fflush(NULL);
  pid_t parent = getpid();
  pid_t pid = fork();
  if (pid == 0) {
    /* a study killed outright (SIGKILL gives it no chance to stop its runs) takes its runs
     * down with it: each stops as if interrupted, resumable from its last checkpoint */
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(127); /* the study died before the line above */
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    close(fd);
    int devnull = open("/dev/null", O_RDONLY);
    if (devnull >= 0) dup2(devnull, STDIN_FILENO);
    char lp[32];
    sfmt(lp, sizeof lp, "%d", threads);
    setenv("LP_NUM_THREADS", lp, 0); /* llvmpipe's rasteriser shares the run's cores */
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    execv(exe, args->data);
    fprintf(stderr, "crater study: cannot start %s: %s\n", exe, strerror(errno));
    _exit(127);
  }
  close(fd);
  args->count--;
  if (pid < 0) crater_fail(err, 1, "cannot start a run: %s", strerror(errno));
  return pid;
}

static void push_run_args(arg_list *args, const study *st, const study_run *r) {
  const crater_study_options *opt = st->opt;
  arg_push(args, "%s", opt->exe);
  arg_push(args, "run");
  if (opt->scene_path) arg_push(args, "%s", opt->scene_path);
  for (int s = 0; s < r->nsets; s++) {
    arg_push(args, "--set");
    arg_push(args, "%s", r->sets[s]);
  }
}

static int threads_per_run(const study *st, int concurrent) {
  if (st->opt->threads > 0) return st->opt->threads;
  long cores = sysconf(_SC_NPROCESSORS_ONLN);
  if (cores < 1) cores = 1;
  int t = (int)(cores / (concurrent > 0 ? concurrent : 1));
  return t < 1 ? 1 : t;
}

/* The last row of a run's partial time series: how far it is (for the progress line). */
static int run_position(const char *dir, int *blow, double *t) {
  char path[4400];
  sfmt(path, sizeof path, "%s/timeseries.csv.partial", dir);
  FILE *fp = fopen(path, "rb");
  if (!fp) return -1;
  char buf[4096];
  fseek(fp, 0, SEEK_END);
  long size = ftell(fp);
  long from = size > (long)sizeof buf - 1 ? size - (long)sizeof buf + 1 : 0;
  fseek(fp, from, SEEK_SET);
  size_t n = fread(buf, 1, sizeof buf - 1, fp);
  fclose(fp);
  buf[n] = 0;
  while (n && (buf[n - 1] == '\n' || buf[n - 1] == '\r')) buf[--n] = 0;
  char *line = strrchr(buf, '\n');
  line = line ? line + 1 : buf;
  char *end;
  *t = strtod(line, &end);
  if (end == line || *end != ',') return -1;
  *blow = (int)strtol(end + 1, NULL, 10);
  return 0;
}

/* The study's progress: on a terminal one line rewritten in place; off a terminal (plain)
 * a line every CRATER_PROGRESS_EVERY wall seconds (default 30), as crater run does. */
typedef struct progress_line {
  int enabled, printed;
  double last;
  int plain;
  double interval;
} progress_line;

static progress_line progress_line_make(int quiet) {
  progress_line p = {!quiet && isatty(STDERR_FILENO), 0, 0, !quiet && !isatty(STDERR_FILENO), 30.0};
  const char *text = getenv("CRATER_PROGRESS_EVERY");
  char *end = NULL;
  double v = text ? strtod(text, &end) : NAN;
  if (text && end != text && !*end && v >= 0.0 && isfinite(v)) p.interval = v;
  return p;
}

static void progress_clear(progress_line *p) {
  if (p->enabled && p->printed) fputs("\r\033[K", stderr);
  p->printed = 0;
}

static void say(const study *st, progress_line *p, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static void say(const study *st, progress_line *p, const char *fmt, ...) {
  if (st->opt->quiet) return;
  progress_clear(p);
  va_list ap;
  va_start(ap, fmt);
  fputs("crater study: ", stderr);
  vfprintf(stderr, fmt, ap);
  fputc('\n', stderr);
  va_end(ap);
}

static void show_progress(const study *st, progress_line *p, int done, int total, double t0) {
  if (!p->enabled && !p->plain) return;
  double now = crater_wall_seconds();
  if ((p->printed || p->plain) && now - p->last < (p->plain ? p->interval : 0.5)) return;
  p->last = now;
  char line[1024];
  int len = sfmt(line, sizeof line, "%d of %d runs done, %.0f s", done, total, now - t0);
  for (int i = 0; i < st->nruns && len < (int)sizeof line - 80; i++) {
    const study_run *r = &st->runs[i];
    if (r->pid <= 0) continue;
    char dir[4400];
    sfmt(dir, sizeof dir, "%s/%s", st->dir, r->label);
    int blow;
    double t;
    if (run_position(dir, &blow, &t) == 0)
      len += sfmt(line + len, sizeof line - (size_t)len, " | %s: blow %d/%d, t = %.2f s", r->pretty, blow, r->blows, t);
    else
      len += sfmt(line + len, sizeof line - (size_t)len, " | %s: starting", r->pretty);
  }
  if (p->plain) fprintf(stderr, "crater study: %s\n", line);
  else fprintf(stderr, "\r\033[K%.*s", 200, line);
  fflush(stderr);
  p->printed = 1;
}

/* Whether beds/ already holds the bed of this key, named as sim/run.c names it
 * (bed-FNV1a64(key).state). Should that naming change, the answer is "no" and the bed is
 * merely loaded once more by a settling child, which is slower but still right. */
static int bed_exists(const char *beds, const char *key) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (const char *c = key; *c; c++) h = (h ^ (unsigned char)*c) * 0x100000001b3ull;
  char path[4500];
  sfmt(path, sizeof path, "%s/bed-%016llx.state", beds, (unsigned long long)h);
  return crater_file_exists(path);
}

/* Settles every bed a fresh run needs, one child per distinct bed key. */
static int settle_beds(study *st, progress_line *pl, crater_error *err) {
  char beds[4400];
  sfmt(beds, sizeof beds, "%s/beds", st->dir);
  int nbeds = 0;
  for (int i = 0; i < st->nruns; i++) {
    study_run *r = &st->runs[i];
    if (r->state != RUN_FRESH && r->state != RUN_REDO) continue;
    int seen = 0;
    for (int j = 0; j < i; j++)
      if ((st->runs[j].state == RUN_FRESH || st->runs[j].state == RUN_REDO) && !strcmp(st->runs[j].bed_key, r->bed_key))
        seen = 1;
    if (seen || bed_exists(beds, r->bed_key)) continue;
    char dir[4400], log[4400];
    sfmt(dir, sizeof dir, "%s/settle-%d", beds, nbeds);
    sfmt(log, sizeof log, "%s/logs/settle-%d.log", st->dir, nbeds);
    nbeds++;
    arg_list args = {0};
    push_run_args(&args, st, r);
    static const char *const bed_only[] = {"tamping.blows=0", "time.duration=0", "output.frames=false",
                                           "output.movie=false", "output.snapshots=false"};
    for (size_t k = 0; k < sizeof bed_only / sizeof bed_only[0]; k++) {
      arg_push(&args, "--set");
      arg_push(&args, "%s", bed_only[k]);
    }
    int threads = threads_per_run(st, 1);
    arg_push(&args, "-o");
    arg_push(&args, "%s", dir);
    arg_push(&args, "--beds");
    arg_push(&args, "%s", beds);
    arg_push(&args, "--threads");
    arg_push(&args, "%d", threads);
    arg_push(&args, "--force");
    arg_push(&args, "--no-render");
    say(st, pl, "preparing the settled bed for %s (log: %s)", r->pretty, log);
    double t0 = crater_wall_seconds();
    pid_t pid = spawn(st->opt->exe, &args, log, threads, err);
    args_free(&args);
    if (pid < 0) return -1;
    int status = 0;
    for (;;) {
      pid_t w = waitpid(pid, &status, WNOHANG);
      if (w == pid) break;
      if (w < 0 && errno != EINTR) break;
      if (stop_signal) {
        kill(pid, SIGTERM);
        waitpid(pid, &status, 0);
        st->interrupted = 1;
        return crater_fail(err, 1, "interrupted while settling the bed; run the same command again to go on");
      }
      if (pl->enabled && !st->opt->quiet) {
        fprintf(stderr, "\r\033[Ksettling the bed: %.0f s", crater_wall_seconds() - t0);
        fflush(stderr);
        pl->printed = 1;
      }
      struct timespec ts = {0, 200000000};
      nanosleep(&ts, NULL);
    }
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
      return crater_fail(err, 1, "settling the bed failed (see %s)", log);
    say(st, pl, "bed settled in %.1f s", crater_wall_seconds() - t0);
    /* the settling run's own outputs are of no use: only the bed in beds/ stays */
    static const char *const files[] = {"scene.yaml", "timeseries.csv", "blows.csv", "psd.csv", "summary.json",
                                        "checkpoint.state"};
    for (size_t k = 0; k < sizeof files / sizeof files[0]; k++) {
      char path[4500];
      sfmt(path, sizeof path, "%s/%s", dir, files[k]);
      unlink(path);
    }
    rmdir(dir);
  }
  return 0;
}

/* 1 when run a is expected to take longer than run b */
static int longer_first(const study_run *a, const study_run *b) {
  if (a->breakage != b->breakage) return a->breakage > b->breakage;
  if (a->blows != b->blows) return a->blows > b->blows;
  return a->drop_height > b->drop_height;
}

static int run_all(study *st, crater_error *err) {
  const crater_study_options *opt = st->opt;
  progress_line pl = progress_line_make(opt->quiet);
  int todo = 0, done = 0;
  for (int i = 0; i < st->nruns; i++) {
    if (st->runs[i].state == RUN_DONE) done++;
    else todo++;
  }
  if (!todo) return 0;
  if (done) say(st, &pl, "%d of %d runs finished already; running the other %d", done, st->nruns, todo);
  struct sigaction sa, old_int, old_term;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);
  stop_signal = 0;
  char logs[4400];
  sfmt(logs, sizeof logs, "%s/logs", st->dir);
  int rc = crater_mkdir_p(logs, err);
  if (!rc) rc = settle_beds(st, &pl, err);
  int jobs = opt->jobs > 0 ? opt->jobs : 1;
  if (jobs > todo) jobs = todo;
  int threads = threads_per_run(st, jobs);
  double t0 = crater_wall_seconds();
  /* the likely longest runs first (breakage on, then the higher drops), so that with N at a
   * time the last run to finish is a short one: fragments multiply the particles and shrink dt */
  int *order = crater_alloc((size_t)st->nruns * sizeof(int));
  for (int i = 0; i < st->nruns; i++) order[i] = i;
  for (int i = 1; i < st->nruns; i++) /* insertion sort: stable, and the grid is small */
    for (int j = i; j > 0 && longer_first(&st->runs[order[j]], &st->runs[order[j - 1]]); j--) {
      int swap = order[j];
      order[j] = order[j - 1];
      order[j - 1] = swap;
    }
  int next = 0, running = 0, failed = 0;
  while (!rc) {
    while (!stop_signal && running < jobs && next < st->nruns) {
      study_run *r = &st->runs[order[next++]];
      if (r->state == RUN_DONE) continue;
      char dir[4400], log[4400], beds[4400];
      sfmt(dir, sizeof dir, "%s/%s", st->dir, r->label);
      sfmt(log, sizeof log, "%s/logs/%s.log", st->dir, r->label);
      sfmt(beds, sizeof beds, "%s/beds", st->dir);
      arg_list args = {0};
      if (r->state == RUN_RESUME) {
        arg_push(&args, "%s", opt->exe);
        arg_push(&args, "run");
        arg_push(&args, "--resume");
        arg_push(&args, "%s", dir);
      } else {
        push_run_args(&args, st, r);
        arg_push(&args, "-o");
        arg_push(&args, "%s", dir);
        arg_push(&args, "--beds");
        arg_push(&args, "%s", beds);
        if (r->state == RUN_REDO) arg_push(&args, "--force");
      }
      arg_push(&args, "--threads");
      arg_push(&args, "%d", threads);
      if (opt->no_render) arg_push(&args, "--no-render");
      r->started = crater_wall_seconds();
      r->pid = spawn(opt->exe, &args, log, threads, err);
      args_free(&args);
      if (r->pid < 0) {
        r->pid = 0;
        r->result = RESULT_FAILED;
        failed++;
        continue;
      }
      running++;
      say(st, &pl, "%s %s (%d thread%s)", r->state == RUN_RESUME ? "resuming" : "started", r->label, threads,
          threads == 1 ? "" : "s");
    }
    if (!running) break;
    int status = 0;
    pid_t w = waitpid(-1, &status, WNOHANG);
    if (w > 0) {
      for (int i = 0; i < st->nruns; i++) {
        study_run *r = &st->runs[i];
        if (r->pid != w) continue;
        r->pid = 0;
        running--;
        r->wall = crater_wall_seconds() - r->started;
        r->exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
        char dir[4400];
        sfmt(dir, sizeof dir, "%s/%s", st->dir, r->label);
        if (r->exit_code == 0 && path_exists(dir, "summary.json")) {
          r->result = RESULT_OK;
          done++;
          say(st, &pl, "finished %s in %.1f s (%d of %d)", r->label, r->wall, done, st->nruns);
        } else {
          r->result = RESULT_FAILED;
          failed++;
          if (!stop_signal)
            say(st, &pl, "FAILED %s (exit status %d; see %s/logs/%s.log)", r->label, r->exit_code, st->dir, r->label);
        }
      }
      continue;
    }
    if (stop_signal) {
      for (int i = 0; i < st->nruns; i++)
        if (st->runs[i].pid > 0) kill(st->runs[i].pid, SIGTERM);
      st->interrupted = 1;
    }
    if (!opt->quiet) show_progress(st, &pl, done, st->nruns, t0);
    struct timespec ts = {0, 100000000};
    nanosleep(&ts, NULL);
  }
  free(order);
  progress_clear(&pl);
  sigaction(SIGINT, &old_int, NULL);
  sigaction(SIGTERM, &old_term, NULL);
  if (rc) return rc;
  if (st->interrupted)
    return crater_fail(err, 1, "interrupted: %d of %d runs finished; run the same command again to resume the others", done,
                       st->nruns);
  if (failed) return crater_fail(err, 1, "%d of %d runs failed (their logs are in %s/logs)", failed, st->nruns, st->dir);
  return 0;
}

/* ---------------------------------------------------------------- gathering */

static double json_number(const char *text, const char *key) {
  char pattern[128];
  sfmt(pattern, sizeof pattern, "\"%s\":", key);
  const char *at = text ? strstr(text, pattern) : NULL;
  if (!at) return NAN;
  at += strlen(pattern);
  while (*at == ' ') at++;
  if (!strncmp(at, "true", 4)) return 1;
  if (!strncmp(at, "false", 5)) return 0;
  char *end;
  double v = strtod(at, &end);
  return end == at ? NAN : v;
}

static void load_summary(study_run *r, const char *dir) {
  char path[4400];
  sfmt(path, sizeof path, "%s/summary.json", dir);
  char *text = crater_read_file(path, NULL);
  study_summary *s = &r->summary;
  memset(s, 0, sizeof *s);
  if (!text) return;
  s->present = 1;
  s->wall_total = json_number(text, "total");
  s->wall_settle = json_number(text, "settle");
  s->wall_run = json_number(text, "run");
  s->wall_movie = json_number(text, "movie");
  s->particle_steps_per_s = json_number(text, "particle_steps_per_s");
  s->particles = json_number(text, "particles");
  s->steps = json_number(text, "steps");
  s->threads = json_number(text, "threads");
  s->bed_reused = json_number(text, "bed_reused") == 1;
  s->settle_met = json_number(text, "settle_met") != 0; /* true, or absent/null: no warning */
  s->settle_ratio_reached = json_number(text, "ratio_reached");
  s->settle_ratio = json_number(text, "settle_ratio");
  free(text);
}

/* a frame from the middle of the run (the first impact is long over, the crater is visible) */
static void find_frame(study_run *r, const char *dir) {
  char frames[4400];
  sfmt(frames, sizeof frames, "%s/frames", dir);
  DIR *d = opendir(frames);
  r->frame[0] = 0;
  if (!d) return;
  struct dirent *e;
  int count = 0;
  while ((e = readdir(d)))
    if (!strncmp(e->d_name, "frame_", 6) && strstr(e->d_name, ".png")) count++;
  closedir(d);
  if (count > 0) sfmt(r->frame, sizeof r->frame, "frames/frame_%06d.png", count / 2);
  char probe[4700];
  sfmt(probe, sizeof probe, "%s/%s", dir, r->frame);
  if (r->frame[0] && !crater_file_exists(probe)) r->frame[0] = 0;
}

static void load_results(study *st) {
  for (int i = 0; i < st->nruns; i++) {
    study_run *r = &st->runs[i];
    char dir[4400], path[4500];
    sfmt(dir, sizeof dir, "%s/%s", st->dir, r->label);
    if (!path_exists(dir, "summary.json")) continue;
    crater_error e = {0};
    sfmt(path, sizeof path, "%s/timeseries.csv", dir);
    if (crater_table_read(&r->series, path, &e)) continue;
    sfmt(path, sizeof path, "%s/blows.csv", dir);
    if (crater_table_read(&r->blows_table, path, &e)) {
      crater_table_free(&r->series);
      continue;
    }
    sfmt(path, sizeof path, "%s/psd.csv", dir);
    if (crater_table_read(&r->psd, path, &e)) memset(&r->psd, 0, sizeof r->psd);
    r->loaded = 1;
    crater_br_fit_blows(&r->blows_table, &r->fit);
    load_summary(r, dir);
    find_frame(r, dir);
    r->has_movie = path_exists(dir, "movie.mp4");
  }
}


/* study.csv: the varied keys, then each run's blows.csv rows exactly as the run wrote them. */
static int write_study_csv(const study *st, crater_error *err) {
  char path[4400];
  sfmt(path, sizeof path, "%s/study.csv", st->dir);
  crater_afile af;
  if (crater_afile_open(&af, path, err)) return -1;
  char *header = NULL;
  for (int i = 0; i < st->nruns; i++) {
    const study_run *r = &st->runs[i];
    if (!r->loaded) continue;
    if (!header) {
      header = r->blows_table.header;
      for (int a = 0; a < st->naxes; a++) {
        crater_csv_text(af.fp, st->axes[a].key);
        fputc(',', af.fp);
      }
      fprintf(af.fp, "%s\n", header);
    } else if (strcmp(header, r->blows_table.header)) {
      crater_afile_abort(&af);
      return crater_fail(err, 1, "%s/blows.csv has other columns than the first run's: cannot gather", r->label);
    }
    char blows_path[4500];
    sfmt(blows_path, sizeof blows_path, "%s/%s/blows.csv", st->dir, r->label);
    FILE *fp = fopen(blows_path, "rb");
    if (!fp) continue;
    char *line = NULL;
    size_t cap = 0;
    ssize_t n;
    int first = 1;
    while ((n = getline(&line, &cap, fp)) >= 0) {
      while (n && (line[n - 1] == '\n' || line[n - 1] == '\r')) line[--n] = 0;
      if (first || !n) {
        first = 0;
        continue;
      }
      for (int a = 0; a < st->naxes; a++) {
        crater_csv_text(af.fp, r->values[a]);
        fputc(',', af.fp);
      }
      fprintf(af.fp, "%s\n", line);
    }
    free(line);
    fclose(fp);
  }
  if (!header) {
    for (int a = 0; a < st->naxes; a++) {
      crater_csv_text(af.fp, st->axes[a].key);
      fputc(',', af.fp);
    }
    fputs("blow\n", af.fp);
  }
  return crater_afile_commit(&af, err);
}

static int write_fits_csv(const study *st, crater_error *err) {
  char path[4400];
  sfmt(path, sizeof path, "%s/br_fit.csv", st->dir);
  crater_afile af;
  if (crater_afile_open(&af, path, err)) return -1;
  /* the varied keys first, as in study.csv, then the fit of plots.h */
  for (int a = 0; a < st->naxes; a++) {
    crater_csv_text(af.fp, st->axes[a].key);
    fputc(',', af.fp);
  }
  crater_br_fit_csv_header(af.fp);
  for (int i = 0; i < st->nruns; i++) {
    if (!st->runs[i].loaded) continue;
    for (int a = 0; a < st->naxes; a++) {
      crater_csv_text(af.fp, st->runs[i].values[a]);
      fputc(',', af.fp);
    }
    crater_br_fit_csv_row(af.fp, st->runs[i].label, &st->runs[i].fit);
  }
  return crater_afile_commit(&af, err);
}

static crater_plot_run plot_run_of(const study_run *r) {
  crater_plot_run p = {r->pretty, r->group, r->breakage, &r->series, &r->blows_table, &r->psd};
  return p;
}

static int write_plots(study *st, crater_error *err) {
  char plots[4400], stem[4600];
  sfmt(plots, sizeof plots, "%s/plots", st->dir);
  if (crater_mkdir_p(plots, err)) return -1;
  crater_plot_run *all = crater_calloc((size_t)st->nruns, sizeof(crater_plot_run));
  crater_br_fit *fits = crater_calloc((size_t)st->nruns, sizeof(crater_br_fit));
  int n = 0, nbr = 0;
  for (int i = 0; i < st->nruns; i++)
    if (st->runs[i].loaded) all[n++] = plot_run_of(&st->runs[i]);
  int rc = 0;
  /* the study and what it varies: "paper-study: 10 runs varying tamping.drop_height, breakage.enabled" */
  char title[600];
  sfmt(title, sizeof title, "%s: %d run%s", st->name, n, n == 1 ? "" : "s");
  for (int a = 0; a < st->naxes; a++) {
    size_t used = strlen(title);
    snprintf(title + used, sizeof title - used, "%s%s", a ? ", " : " varying ", st->axes[a].key);
  }
  sfmt(stem, sizeof stem, "%s/hammer_displacement", plots);
  if (!rc) rc = crater_plot_hammer_displacement(all, n, title, stem, err);
  sfmt(stem, sizeof stem, "%s/crater_depth", plots);
  if (!rc) rc = crater_plot_crater_depth(all, n, title, stem, err);
  /* Br: the runs with breakage (all runs when none has it, so the figure says so) */
  crater_plot_run *br_runs = crater_calloc((size_t)st->nruns, sizeof(crater_plot_run));
  for (int i = 0; i < st->nruns; i++)
    if (st->runs[i].loaded && st->runs[i].breakage) {
      br_runs[nbr] = plot_run_of(&st->runs[i]);
      fits[nbr++] = st->runs[i].fit;
    }
  if (!nbr)
    for (int i = 0; i < st->nruns; i++)
      if (st->runs[i].loaded) {
        br_runs[nbr] = plot_run_of(&st->runs[i]);
        fits[nbr++] = st->runs[i].fit;
      }
  sfmt(stem, sizeof stem, "%s/br", plots);
  if (!rc) rc = crater_plot_br(br_runs, nbr, fits, title, stem, err);
  /* impact stress, one figure per group, with and without breakage overlaid */
  for (int g = 0; !rc; g++) {
    int m = 0;
    const char *group_label = NULL;
    for (int i = 0; i < st->nruns; i++)
      if (st->runs[i].loaded && st->runs[i].group == g) {
        all[m] = plot_run_of(&st->runs[i]);
        all[m].color = m; /* within one drop height, with and without breakage get their own colours */
        m++;
        group_label = st->runs[i].group_pretty;
      }
    int exists = 0;
    for (int i = 0; i < st->nruns; i++) exists |= st->runs[i].group == g;
    if (!exists) break;
    if (!m) continue;
    sfmt(stem, sizeof stem, "%s/impact_stress_%d", plots, g);
    char group_title[1200];
    sfmt(group_title, sizeof group_title, "%s: %s", st->name, group_label ? group_label : "");
    rc = crater_plot_impact_stress(all, m, group_title, stem, err);
  }
  /* every run's own figures, its PSD among them */
  for (int i = 0; i < st->nruns && !rc; i++) {
    const study_run *r = &st->runs[i];
    if (!r->loaded) continue;
    char run_dir[4400], out[4600];
    sfmt(run_dir, sizeof run_dir, "%s/%s", st->dir, r->label);
    sfmt(out, sizeof out, "%s/%s", plots, r->label);
    rc = crater_plot_run_dir(run_dir, out, r->pretty, err);
  }
  free(all);
  free(br_runs);
  free(fits);
  return rc;
}

/* Nothing ran and the report is newer than every run's summary: leave every file alone. */
static int up_to_date(const study *st) {
  char path[4400];
  sfmt(path, sizeof path, "%s/report.html", st->dir);
  double report = mtime_of(path);
  if (report < 0) return 0;
  sfmt(path, sizeof path, "%s/study.csv", st->dir);
  if (mtime_of(path) < 0) return 0;
  for (int i = 0; i < st->nruns; i++) {
    sfmt(path, sizeof path, "%s/%s/summary.json", st->dir, st->runs[i].label);
    double t = mtime_of(path);
    if (t < 0 || t > report) return 0;
  }
  return 1;
}

static void study_free(study *st) {
  for (int i = 0; i < st->nruns; i++) {
    study_run *r = &st->runs[i];
    for (int a = 0; a < st->naxes; a++) free(r->values ? r->values[a] : NULL);
    if (r->sets)
      for (int a = 0; a < st->naxes; a++) free((char *)r->sets[st->opt->nsets + a]);
    free(r->values);
    free(r->sets);
    free(r->yaml);
    free(r->bed_key);
    if (r->loaded) {
      crater_table_free(&r->series);
      crater_table_free(&r->blows_table);
      crater_table_free(&r->psd);
    }
  }
  free(st->runs);
  free(st->base_yaml);
  free(st->study_yaml);
}

int crater_study_run(const crater_study_options *opt, crater_error *err) {
  study st;
  memset(&st, 0, sizeof st);
  st.opt = opt;
  double t0 = crater_wall_seconds();
  int rc = plan(&st, err);
  if (!rc) {
    if (opt->out_dir) sfmt(st.dir, sizeof st.dir, "%s", opt->out_dir);
    else sfmt(st.dir, sizeof st.dir, "out/%.200s-study", st.name);
    rc = guard(&st, err);
  }
  if (rc) {
    study_free(&st);
    return rc;
  }
  classify(&st);
  int ran_any = 0;
  for (int i = 0; i < st.nruns; i++) ran_any |= st.runs[i].state != RUN_DONE;
  if (!ran_any && !opt->replot && up_to_date(&st)) {
    if (!opt->quiet)
      fprintf(stderr, "crater study: all %d runs of %s are finished and the report is up to date (--replot redraws it)\n",
              st.nruns, st.dir);
    study_free(&st);
    return 0;
  }
  crater_error run_err = {0};
  int run_rc = run_all(&st, &run_err);
  /* gather whatever finished, even after a failure */
  load_results(&st);
  int gathered = 0;
  for (int i = 0; i < st.nruns; i++) gathered += st.runs[i].loaded;
  if (gathered) {
    if (!opt->quiet) fprintf(stderr, "crater study: gathering %d run%s: study.csv, plots, report.html\n", gathered, gathered == 1 ? "" : "s");
    rc = write_study_csv(&st, err);
    if (!rc) rc = write_fits_csv(&st, err);
    if (!rc) rc = write_plots(&st, err);
    if (!rc) rc = study_write_report(&st, err);
  }
  if (!rc && run_rc) {
    *err = run_err;
    rc = -1;
  }
  if (!rc && !opt->quiet)
    fprintf(stderr, "crater study: done in %.1f s; report in %s/report.html\n", crater_wall_seconds() - t0, st.dir);
  study_free(&st);
  return rc;
}
