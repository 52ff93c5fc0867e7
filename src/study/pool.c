/* crater study, the pool: settle the shared beds, then run N children (`crater run`) at a
 * time, longest first, each with its log in logs/, a progress line for the whole study, and
 * SIGINT/SIGTERM passed on so that every child stops, resumable from its last checkpoint.
 *
 * The beds are settled before any run starts, one child per distinct bed (blows 0, duration
 * 0, every output off), so that N runs never race to settle and save the same bed.
 *
 * Under MPI (ranks.c) rank 0 runs this pool as it does on one host, and every other rank is
 * more slots: a rank with a slot free asks for a run, rank 0 hands out the next one in the
 * same order, and the rank starts the child and says when it ended (crater_study_serve, at
 * the end of this file). The beds are settled by rank 0 before the others are told to ask.
 *
 * Children are started with posix_spawn, not fork: under MPI the parent is an OpenMPI
 * process, with its progress threads and, on an InfiniBand cluster, memory registered with
 * the network card, and OpenMPI warns against fork() (mpi_warn_on_fork: the child can
 * corrupt or crash on the registered pages, and only async-signal-safe calls are allowed
 * before exec in a threaded process). glibc's posix_spawn shares the parent's memory until
 * the exec (CLONE_VM | CLONE_VFORK), copies no page and runs no fork handler, and one way to
 * start a child is kept for one host and MPI alike. What the forked child used to do before
 * its exec, the child now does itself: crater_study_child_follow. */
#define _GNU_SOURCE /* environ */
#include "study/study.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <signal.h>
#include <spawn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "scene/scene.h"
#include "sim/run.h"
#include "study/study_internal.h"
#include "util/run_files.h"

/* ---------------------------------------------------------------- children */

static volatile sig_atomic_t stop_signal = 0;
static void on_signal(int sig) { stop_signal = sig; }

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

void study_nap(double seconds) {
  struct timespec ts = {(time_t)seconds, (long)(1e9 * (seconds - floor(seconds)))};
  nanosleep(&ts, NULL);
}

/* The child's environment: the study's, with llvmpipe's rasteriser sharing the run's cores,
 * the study's pid for crater_study_child_follow, and none of the MPI launcher's variables: a
 * run is a process of its own, never a rank of the study's MPI job. */
static void child_environment(arg_list *env, int threads) {
  static const char *const launcher[] = {"OMPI_", "PMIX_", "PMI_", CRATER_STUDY_PARENT_ENV "="};
  int lp = 0;
  for (char **e = environ; *e; e++) {
    int skip = 0;
    for (size_t k = 0; k < sizeof launcher / sizeof launcher[0]; k++) skip |= !strncmp(*e, launcher[k], strlen(launcher[k]));
    lp |= !strncmp(*e, "LP_NUM_THREADS=", 15);
    if (!skip) arg_push(env, "%s", *e);
  }
  if (!lp) arg_push(env, "LP_NUM_THREADS=%d", threads);
  arg_push(env, "%s=%ld", CRATER_STUDY_PARENT_ENV, (long)getpid());
}

/* Starts `exe ARGS` with stdout and stderr appended to LOG, stdin from /dev/null and SIGINT
 * and SIGTERM at their defaults; returns the pid or -1. */
static pid_t spawn(const char *exe, arg_list *args, const char *log, int threads, crater_error *err) {
  int fd = open(log, O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) {
    crater_fail(err, 1, "%s: cannot write: %s", log, strerror(errno));
    return -1;
  }
  arg_list env = {0};
  child_environment(&env, threads);
  crater_array_push(env, NULL);
  crater_array_push(*args, NULL);
  posix_spawn_file_actions_t files;
  posix_spawn_file_actions_init(&files);
  posix_spawn_file_actions_adddup2(&files, fd, STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&files, fd, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&files, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none, stops;
  sigemptyset(&none);
  sigemptyset(&stops);
  sigaddset(&stops, SIGINT);
  sigaddset(&stops, SIGTERM);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setsigdefault(&attr, &stops);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  pid_t pid = -1;
  int rc = posix_spawn(&pid, exe, &files, &attr, args->data, env.data);
  posix_spawnattr_destroy(&attr);
  posix_spawn_file_actions_destroy(&files);
  close(fd);
  args->count--;
  env.count--;
  args_free(&env);
  if (rc) {
    crater_fail(err, 1, "cannot start %s: %s", exe, strerror(rc));
    return -1;
  }
  return pid;
}

void crater_study_child_follow(void) {
  const char *text = getenv(CRATER_STUDY_PARENT_ENV);
  if (!text) return;
  pid_t study = (pid_t)atol(text);
  unsetenv(CRATER_STUDY_PARENT_ENV);
  /* a study killed outright (SIGKILL gives it no chance to stop its runs) takes its runs
   * down with it: each stops as if interrupted, resumable from its last checkpoint */
  prctl(PR_SET_PDEATHSIG, SIGTERM);
  if (getppid() != study) {
    fprintf(stderr, "crater: the study that started this run (pid %ld) has ended; not running\n", (long)study);
    exit(1);
  }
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

/* --threads N, else this rank's cores (on one host, the host's) shared by CONCURRENT runs */
static int threads_for(int option, int concurrent) {
  if (option > 0) return option;
  int t = study_rank_cores() / (concurrent > 0 ? concurrent : 1);
  return t < 1 ? 1 : t;
}

/* The last row of a run's partial time series: how far it is (for the progress line). */
static int run_position(const char *dir, int *blow, double *t) {
  char path[4400];
  crater_run_partial_path(path, sizeof path, dir, CRATER_RUN_TIMESERIES);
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
    if (!r->running) continue;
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
  char path[4500];
  return crater_file_exists(crater_bed_path(path, sizeof path, beds, crater_text_fnv64(key)));
}

/* Settles every bed a fresh run needs, one child per distinct bed key. */
static int settle_beds(study *st, progress_line *pl, crater_error *err) {
  char beds[4400];
  crater_study_path(beds, sizeof beds, st->dir, CRATER_STUDY_BEDS);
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
    sfmt(log, sizeof log, "%s/%s/settle-%d.log", st->dir, crater_study_file_name(CRATER_STUDY_LOGS), nbeds);
    nbeds++;
    arg_list args = {0};
    push_run_args(&args, st, r);
    static const char *const bed_only[] = {"tamping.blows=0", "time.duration=0", "output.frames=false",
                                           "output.movie=false", "output.snapshots=false"};
    for (size_t k = 0; k < sizeof bed_only / sizeof bed_only[0]; k++) {
      arg_push(&args, "--set");
      arg_push(&args, "%s", bed_only[k]);
    }
    int threads = threads_for(st->opt->threads, 1);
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
      study_nap(0.2);
    }
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
      return crater_fail(err, 1, "settling the bed failed (see %s)", log);
    say(st, pl, "bed settled in %.1f s", crater_wall_seconds() - t0);
    /* the settling run's own outputs are of no use: only the bed in beds/ stays */
    static const crater_run_file files[] = {CRATER_RUN_SCENE, CRATER_RUN_TIMESERIES, CRATER_RUN_BLOWS, CRATER_RUN_PSD,
                                            CRATER_RUN_SUMMARY, CRATER_RUN_CHECKPOINT};
    for (size_t k = 0; k < sizeof files / sizeof files[0]; k++) {
      char path[4500];
      unlink(crater_run_path(path, sizeof path, dir, files[k]));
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

/* The likely longest runs first (breakage on, then the higher drops), so that with N at a
 * time the last run to finish is a short one: fragments multiply the particles and shrink dt.
 * Returns the run indices in that order (malloc'd). */
static int *run_order(const study *st) {
  int *order = crater_alloc((size_t)st->nruns * sizeof(int));
  for (int i = 0; i < st->nruns; i++) order[i] = i;
  for (int i = 1; i < st->nruns; i++) /* insertion sort: stable, and the grid is small */
    for (int j = i; j > 0 && longer_first(&st->runs[order[j]], &st->runs[order[j - 1]]); j--) {
      int swap = order[j];
      order[j] = order[j - 1];
      order[j - 1] = swap;
    }
  return order;
}

/* Starts run r: its child here (rank 0), or on RANK, which gives each run THREADS threads;
 * 0 when it runs. */
static int start_run(const study *st, study_run *r, int rank, int threads, progress_line *pl, crater_error *err) {
  const crater_study_options *opt = st->opt;
  char dir[4400], log[4400], beds[4400];
  sfmt(dir, sizeof dir, "%s/%s", st->dir, r->label);
  sfmt(log, sizeof log, "%s/%s/%s.log", st->dir, crater_study_file_name(CRATER_STUDY_LOGS), r->label);
  crater_study_path(beds, sizeof beds, st->dir, CRATER_STUDY_BEDS);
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
  if (opt->no_render) arg_push(&args, "--no-render");
  r->started = crater_wall_seconds();
  r->rank = rank;
  if (rank) {
    study_ranks_give(rank, (int)(r - st->runs), log, &args); /* the rank adds its --threads */
  } else {
    arg_push(&args, "--threads");
    arg_push(&args, "%d", threads);
    r->pid = spawn(opt->exe, &args, log, threads, err);
  }
  args_free(&args);
  if (!rank && r->pid < 0) {
    r->pid = 0;
    r->result = RESULT_FAILED;
    return -1;
  }
  r->running = 1;
  char where[64] = "";
  if (study_ranks() > 1) sfmt(where, sizeof where, " on rank %d", rank);
  say(st, pl, "%s %s%s (%d thread%s)", r->state == RUN_RESUME ? "resuming" : "started", r->label, where, threads,
      threads == 1 ? "" : "s");
  return 0;
}

/* Run r's child ended with status (as waitpid gives it): its result. Returns 1 when it
 * finished, 0 when it failed. */
static int reap_run(const study *st, study_run *r, int status, int done, progress_line *pl) {
  r->pid = 0;
  r->running = 0;
  r->wall = crater_wall_seconds() - r->started;
  r->exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  char dir[4400];
  sfmt(dir, sizeof dir, "%s/%s", st->dir, r->label);
  if (r->exit_code == 0 && study_path_exists(dir, CRATER_RUN_SUMMARY)) {
    r->result = RESULT_OK;
    say(st, pl, "finished %s in %.1f s (%d of %d)", r->label, r->wall, done + 1, st->nruns);
    return 1;
  }
  r->result = RESULT_FAILED;
  if (!stop_signal && !st->interrupted)
    say(st, pl, "FAILED %s (exit status %d; see %s/%s/%s.log)", r->label, r->exit_code, st->dir,
        crater_study_file_name(CRATER_STUDY_LOGS), r->label);
  return 0;
}

typedef struct pool_count {
  int done, failed, running, here; /* here: the children of this process */
} pool_count;

/* Hands out the runs in order while a slot is free: one of this process's JOBS first, then a
 * rank that asked for work. */
static void hand_out(study *st, const int *order, int *next, int jobs, int threads, pool_count *n, progress_line *pl,
                     crater_error *err) {
  while (!stop_signal && !st->interrupted && *next < st->nruns) {
    study_run *r = &st->runs[order[*next]];
    if (r->state == RUN_DONE) {
      (*next)++;
      continue;
    }
    int rank = 0, rank_threads = threads;
    if (n->here >= jobs && !(rank = study_ranks_idle(&rank_threads))) return;
    (*next)++;
    if (start_run(st, r, rank, rank_threads, pl, err)) {
      n->failed++;
      continue;
    }
    n->running++;
    n->here += !rank;
  }
}

/* The runs that ended, here (waitpid) and on the other ranks (their reports). */
static void reap_ended(study *st, pool_count *n, progress_line *pl) {
  study_rank_report rep;
  while (study_ranks_collect(&rep)) {
    study_run *r = &st->runs[rep.run];
    n->running--;
    if (rep.flags & STUDY_INTERRUPTED) st->interrupted = 1;
    if (rep.flags & STUDY_NOT_STARTED) { /* the rank was stopping: the run stays as it was */
      r->running = 0;
      continue;
    }
    if (reap_run(st, r, rep.status, n->done, pl)) n->done++;
    else n->failed++;
  }
  int status = 0;
  pid_t w;
  while ((w = waitpid(-1, &status, WNOHANG)) > 0)
    for (int i = 0; i < st->nruns; i++) {
      study_run *r = &st->runs[i];
      if (!r->running || r->rank || r->pid != w) continue;
      n->running--;
      n->here--;
      if (reap_run(st, r, status, n->done, pl)) n->done++;
      else n->failed++;
    }
}

static void install_stop_handlers(struct sigaction *old_int, struct sigaction *old_term) {
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, old_int);
  sigaction(SIGTERM, &sa, old_term);
  stop_signal = 0;
}

int study_run_all(study *st, crater_error *err) {
  const crater_study_options *opt = st->opt;
  progress_line pl = progress_line_make(opt->quiet);
  pool_count n = {0};
  int todo = 0;
  for (int i = 0; i < st->nruns; i++) {
    if (st->runs[i].state == RUN_DONE) n.done++;
    else todo++;
  }
  if (!todo) return 0;
  if (n.done) say(st, &pl, "%d of %d runs finished already; running the other %d", n.done, st->nruns, todo);
  struct sigaction old_int, old_term;
  install_stop_handlers(&old_int, &old_term);
  char logs[4400];
  crater_study_path(logs, sizeof logs, st->dir, CRATER_STUDY_LOGS);
  int rc = crater_mkdir_p(logs, err);
  if (!rc) rc = settle_beds(st, &pl, err);
  int jobs = opt->jobs > 0 ? opt->jobs : 1;
  if (jobs > todo) jobs = todo;
  int threads = threads_for(opt->threads, jobs);
  if (!rc && study_ranks() > 1)
    say(st, &pl, "%d ranks, each running up to %d run%s at a time", study_ranks(), jobs, jobs == 1 ? "" : "s");
  if (!rc) study_ranks_open(jobs, opt->threads);
  double t0 = crater_wall_seconds();
  int *order = run_order(st);
  int next = 0;
  while (!rc) {
    hand_out(st, order, &next, jobs, threads, &n, &pl, err);
    if (!n.running) break;
    reap_ended(st, &n, &pl);
    if (stop_signal || st->interrupted) {
      for (int i = 0; i < st->nruns; i++)
        if (st->runs[i].running && !st->runs[i].rank) kill(st->runs[i].pid, SIGTERM);
      study_ranks_interrupt();
      st->interrupted = 1;
    }
    if (!opt->quiet) show_progress(st, &pl, n.done, st->nruns, t0);
    study_nap(0.1);
  }
  free(order);
  progress_clear(&pl);
  sigaction(SIGINT, &old_int, NULL);
  sigaction(SIGTERM, &old_term, NULL);
  if (rc) return rc;
  if (st->interrupted)
    return crater_fail(err, 1, "interrupted: %d of %d runs finished; run the same command again to resume the others", n.done,
                       st->nruns);
  if (n.failed) return crater_fail(err, 1, "%d of %d runs failed (their logs are in %s/logs)", n.failed, st->nruns, st->dir);
  return 0;
}

/* ---------------------------------------------------------------- another rank */

typedef struct rank_child {
  pid_t pid;
  int run;
} rank_child;

int crater_study_serve(const char *exe, int rank) {
  struct sigaction old_int, old_term;
  install_stop_handlers(&old_int, &old_term);
  CRATER_ARRAY(rank_child) children = {0};
  int threads = 1, stopping = 0, signalled = 0, left = 0;
  while (!left) {
    study_order o;
    while (!left && study_order_next(&o)) {
      if (o.kind == STUDY_ORDER_SLOTS) {
        threads = threads_for(o.threads, o.jobs);
        for (int k = 0; k < o.jobs; k++) study_report(-1, 0, STUDY_WANTS_WORK, threads);
      } else if (o.kind == STUDY_ORDER_WORK && stopping) {
        study_report(o.run, 0, STUDY_NOT_STARTED | STUDY_INTERRUPTED, threads);
      } else if (o.kind == STUDY_ORDER_WORK) {
        crater_error why = {0};
        pid_t pid = -1;
        if (!o.args.count) {
          crater_fail(&why, 1, "run %d came without a command", o.run);
        } else { /* this rank's own crater, which need not be at rank 0's path */
          free(o.args.data[0]);
          o.args.data[0] = crater_strdup(exe);
          arg_push(&o.args, "--threads");
          arg_push(&o.args, "%d", threads);
          pid = spawn(exe, &o.args, o.log, threads, &why);
        }
        if (pid > 0) {
          rank_child c = {pid, o.run};
          crater_array_push(children, c);
        } else {
          fprintf(stderr, "crater study: rank %d: %s\n", rank, why.msg);
          study_report(o.run, 127 << 8, STUDY_WANTS_WORK, threads); /* as a child that could not exec */
        }
      } else if (o.kind == STUDY_ORDER_INTERRUPT) {
        stopping = 1;
      } else if (o.kind == STUDY_ORDER_END) {
        left = 1;
      }
      free(o.log);
      args_free(&o.args);
    }
    stopping |= stop_signal != 0;
    if (stopping && !signalled) { /* once: no child starts while stopping */
      for (size_t k = 0; k < children.count; k++) kill(children.data[k].pid, SIGTERM);
      signalled = 1;
    }
    /* a slot that ran a run asks for the next, unless this rank is stopping: then it closes */
    int status = 0;
    pid_t w;
    while ((w = waitpid(-1, &status, WNOHANG)) > 0)
      for (size_t k = 0; k < children.count; k++) {
        if (children.data[k].pid != w) continue;
        study_report(children.data[k].run, status, stopping ? STUDY_INTERRUPTED : STUDY_WANTS_WORK, threads);
        children.data[k] = children.data[--children.count];
        break;
      }
    if (!left) study_nap(0.1);
  }
  crater_array_free(children); /* END comes when every slot is closed: no child is left */
  sigaction(SIGINT, &old_int, NULL);
  sigaction(SIGTERM, &old_term, NULL);
  return 0;
}
