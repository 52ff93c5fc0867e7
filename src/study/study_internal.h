/* What study.c (planning, running, gathering) and report.c (report.html) share. */
#ifndef CRATER_STUDY_INTERNAL_H
#define CRATER_STUDY_INTERNAL_H

#include <sys/types.h>

#include "study/plots.h"
#include "study/study.h"
#include "study/table.h"

enum { RUN_FRESH = 0, RUN_DONE, RUN_RESUME, RUN_REDO }; /* what a run needs when the study starts */
enum { RESULT_NOT_RUN = 0, RESULT_OK, RESULT_FAILED, RESULT_SKIPPED };

typedef struct study_summary {    /* figures from summary.json */
  int present;
  double wall_total, wall_settle, wall_run, wall_movie, particle_steps_per_s, particles, steps, threads;
  int bed_reused;
  int settle_met;                 /* 0: the bed did not reach settle.ratio */
  double settle_ratio_reached, settle_ratio;
} study_summary;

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
  pid_t pid;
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
  char *base_yaml;
  char *study_yaml;
  int interrupted;
} study;

/* report.c */
int study_write_report(const study *st, crater_error *err);
/* the shortest text of a number for prose ("0.12") */
const char *study_num(char buf[32], double x, int digits);

#endif
