/* What the study's files share: plan.c, pool.c, gather.c, report.c and study.c, which runs them. */
#ifndef CRATER_STUDY_INTERNAL_H
#define CRATER_STUDY_INTERNAL_H

#include <stdarg.h>
#include <stdio.h>
#include <sys/types.h>

#include "study/plots.h"
#include "study/study.h"
#include "study/table.h"
#include "util/run_files.h"

enum { RUN_FRESH = 0, RUN_DONE, RUN_RESUME, RUN_REDO }; /* what a run needs when the study starts */
enum { RESULT_NOT_RUN = 0, RESULT_OK, RESULT_FAILED, RESULT_SKIPPED };

typedef struct study_summary {    /* figures from summary.json */
  int present;
  double wall_total, wall_settle, wall_run, wall_movie, particle_steps_per_s, particles, steps, threads;
  int bed_reused;
  int settle_met;                 /* 0: the bed did not reach settle.ratio */
  double settle_ratio_reached, settle_ratio;
} study_summary;

typedef CRATER_ARRAY(char *) arg_list; /* a child's argv, each string malloc'd */

typedef struct study_run {
  char label[1024];               /* folder name: tamping.drop_height-4_breakage.enabled-false */
  char pretty[512];               /* legend text: H = 4 m, breakage off */
  char group_pretty[512];         /* the same without breakage: H = 4 m */
  char **values;                  /* (naxes) the varied values as the scene prints them */
  const char **sets;              /* (nsets + naxes) --set text for this run */
  int nsets;
  char *yaml;                     /* the run's resolved scene, as scene.yaml will hold it */
  char *bed_key;
  int group;                      /* index of the combination of the non-breakage axes */
  int breakage;                   /* breakage.enabled of the run's scene */
  double drop_height;
  int blows;
  int state, result, exit_code;
  int running;                    /* its child is out: here (pid) or on another rank (rank) */
  pid_t pid;
  int rank;
  double started, wall;           /* wall seconds of this invocation's child */
  /* gathered results */
  int loaded;
  crater_table series, blows_table, psd;
  crater_br_fit fit;
  study_summary summary;
  char frame[256];                /* a frame of the run's movie (relative to the study folder), or "" */
  int has_movie;
} study_run;

typedef struct study {
  const crater_study_options *opt;
  char dir[4096];
  char name[256];
  int naxes;
  const crater_study_axis *axes;
  int breakage_axis, height_axis; /* index in axes, or -1 */
  int nruns;
  study_run *runs;
  int ngroups;                    /* the runs' groups: 0 .. ngroups - 1, each with a run */
  char *base_yaml;
  char *study_yaml;
  int interrupted;
} study;


/* snprintf for paths and labels: the folders are bounded and a cut path only fails to open,
 * so the compiler's truncation analysis (which cannot see those bounds) is not needed */
static inline int sfmt(char *out, size_t n, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static inline int sfmt(char *out, size_t n, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  int len = vsnprintf(out, n, fmt, ap);
  va_end(ap);
  /* what was written, so that appending calls stay inside the buffer */
  return len < 0 ? 0 : (size_t)len >= n ? (int)(n ? n - 1 : 0) : len;
}

/* study.c */
int study_path_exists(const char *dir, crater_run_file file); /* the run folder DIR holds it */
/* plan.c */
int study_plan(study *st, crater_error *err);   /* the runs of the grid, from the options */
int study_guard(study *st, crater_error *err);  /* refuses another study's folder; writes base.yaml, study.yaml */
void study_classify(study *st);                 /* each run's state: fresh, done, to resume, to redo */
/* pool.c */
int study_run_all(study *st, crater_error *err); /* settles the beds, runs every run not done */
void study_nap(double seconds);                  /* sleeps (a signal cuts it short) */
/* ranks.c: the other ranks, under MPI (see its head for the messages); on one host
 * study_ranks() is 1 and the rest is never reached */
enum { STUDY_WANTS_WORK = 1, STUDY_INTERRUPTED = 2, STUDY_NOT_STARTED = 4 }; /* a READY's flags */
typedef struct study_rank_report {
  int rank, run, status, flags, threads; /* status: the child's, as waitpid gives it */
} study_rank_report;
int study_ranks(void);                           /* the study's ranks: 1 on one host */
int study_rank_cores(void);                      /* the cores this rank may use (docs: threads per rank) */
void study_ranks_open(int jobs, int threads);    /* rank 0: the others start asking for runs */
int study_ranks_collect(study_rank_report *rep); /* rank 0: 1 and a run that ended elsewhere, or 0 */
int study_ranks_idle(int *threads);              /* rank 0: a rank with a slot free (taken), or 0 */
void study_ranks_give(int rank, int run, const char *log, const arg_list *args);
void study_ranks_interrupt(void);                /* rank 0: every rank stops its runs */
void study_ranks_release(void);                  /* rank 0, no run out: every rank leaves */
enum { STUDY_ORDER_SLOTS = 1, STUDY_ORDER_WORK, STUDY_ORDER_NO_WORK, STUDY_ORDER_INTERRUPT, STUDY_ORDER_END };
typedef struct study_order {
  int kind;
  int jobs, threads;                             /* SLOTS */
  int run;                                       /* WORK: the run, its log and argv */
  char *log;
  arg_list args;
} study_order;
int study_order_next(study_order *o);            /* another rank: rank 0's next order, or 0 */
void study_report(int run, int status, int flags, int threads);
/* gather.c */
void study_load_results(study *st);              /* the tables and summary of every finished run */
int study_write_table(const study *st, crater_error *err); /* study.csv */
int study_write_fits(const study *st, crater_error *err);  /* br_fit.csv */
int study_write_plots(study *st, crater_error *err);       /* plots/ */
int study_up_to_date(const study *st);           /* report.html newer than every run's summary */
/* report.c */
int study_write_report(const study *st, crater_error *err);
/* the shortest text of a number for prose ("0.12") */
const char *study_num(char buf[32], double x, int digits);

#endif
