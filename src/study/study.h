/* crater study: every combination of the varied keys is one run directory below
 * the study folder, all started from the same settled bed, N runs at a time, resumable; the
 * results are gathered into study.csv, plots and report.html.
 *
 * Every run is a child process running `crater run` (the executable given in the options):
 * a crash or a runaway run cannot take the others down, OpenMP (and under MPI, OpenMPI)
 * never shares a process with a run, and a run directory of a study is an ordinary run
 * directory that `crater run --resume`, `crater render` and `crater view` understand. The
 * parent only plans, waits, watches the runs' partial time series for its progress line,
 * and gathers. Under mpirun the runs are spread over the ranks, each running its own
 * children (see the end of this file).
 *
 * Layout of the study folder DIR:
 *   study.yaml        what was varied and the run folders (the study's identity, with base.yaml)
 *   base.yaml         the resolved scene before the varied keys are applied
 *   beds/             the settled beds the runs share (bed-HASH.state, see crater_scene_bed_key)
 *   logs/RUN.log      each run's stdout and stderr
 *   RUN/              one run directory per combination (docs/outputs.md)
 *   study.csv         every run's blows.csv rows, the varied keys as leading columns
 *   br_fit.csv        Br = a + b ln N per run
 *   plots/            the study figures, and plots/RUN/ with each run's own
 *   report.html       the page that shows it all */
#ifndef CRATER_STUDY_H
#define CRATER_STUDY_H

#include "util/util.h"

enum { CRATER_STUDY_MAX_AXES = 16, CRATER_STUDY_MAX_RUNS = 4096 };

/* One --vary: a scene key and its values, as given. */
typedef struct crater_study_axis {
  char key[256];
  int nvalues;
  char **values;
} crater_study_axis;

/* Parses "key=v1,v2,..." (no empty values); err code 2 on bad text. */
int crater_study_axis_parse(crater_study_axis *axis, const char *text, crater_error *err);
void crater_study_axis_free(crater_study_axis *axis);

typedef struct crater_study_options {
  const char *scene_path;          /* the scene file (NULL: defaults) */
  int nsets;
  const char *const *sets;         /* --set overrides applied to every run, before the axes */
  int naxes;
  const crater_study_axis *axes;
  const char *out_dir;             /* NULL: out/NAME-study */
  int jobs;                        /* runs at a time (>= 1) */
  int threads;                     /* OpenMP threads per run; 0: max(1, cores / jobs) */
  int no_render, force, quiet, replot;
  const char *exe;                 /* the crater executable the runs are started with */
  const char *command_line;        /* for the report: how the study was started */
} crater_study_options;

/* Plans, runs (or resumes), gathers and reports. Returns 0 when every run finished, -1 with
 * err otherwise (code 2: bad input or a guarded folder; code 1: a run failed or the study
 * was interrupted, and what finished is still gathered). */
int crater_study_run(const crater_study_options *opt, crater_error *err);

/* ---- over MPI (ranks.c; docs/architecture.md, "A study over MPI") ----
 * `mpirun -np N crater study ...`: rank 0 plans, settles the beds and hands out the runs, every
 * rank runs the runs it is given as children, N at a time (-j), and rank 0 gathers. */
typedef struct crater_study_world {
  int mpi;                         /* 1: started by an MPI launcher, MPI initialised */
  int rank, size;                  /* 0 and 1 on one host */
} crater_study_world;

/* First thing of crater study: initialises MPI when an MPI launcher started this process
 * (OMPI_COMM_WORLD_RANK, PMIX_RANK or PMI_RANK is set), else leaves the study on one host.
 * err code 2 when started by a launcher with several ranks but built without MPI. */
int crater_study_world_begin(int *argc, char ***argv, crater_study_world *world, crater_error *err);
/* Last thing of crater study, on every rank: rank 0 lets the other ranks go; MPI_Finalize. */
void crater_study_world_end(void);
int crater_study_mpi_built(void);  /* 1: this crater was built with MPI (CRATER_MPI) */

/* A rank other than 0: runs the runs rank 0 hands out, with the crater executable EXE, until
 * rank 0 lets it go. */
int crater_study_serve(const char *exe, int rank);

/* The study's children are `crater run`; the study puts its pid in their environment under
 * this name, and crater_study_child_follow, called first thing by crater, makes such a
 * child stop (SIGTERM: resumable) when the study dies, even by SIGKILL. */
#define CRATER_STUDY_PARENT_ENV "CRATER_STUDY_PARENT"
void crater_study_child_follow(void);

#endif
