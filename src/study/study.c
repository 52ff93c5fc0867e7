/* crater study: plan the grid, settle the shared beds, run N children at a time, gather,
 * report. Each job has its file: plan.c (the grid, the folder's identity, what each run needs),
 * pool.c (the beds and the children), gather.c (study.csv, br_fit.csv, the figures) and
 * report.c (report.html); this file runs them in order. */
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

int study_path_exists(const char *dir, crater_run_file file) {
  char path[4400];
  return crater_file_exists(crater_run_path(path, sizeof path, dir, file));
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
  int rc = study_plan(&st, err);
  if (!rc) {
    if (opt->out_dir) sfmt(st.dir, sizeof st.dir, "%s", opt->out_dir);
    else sfmt(st.dir, sizeof st.dir, "out/%.200s-study", st.name);
    rc = study_guard(&st, err);
  }
  if (rc) {
    study_free(&st);
    return rc;
  }
  study_classify(&st);
  int ran_any = 0;
  for (int i = 0; i < st.nruns; i++) ran_any |= st.runs[i].state != RUN_DONE;
  if (!ran_any && !opt->replot && study_up_to_date(&st)) {
    if (!opt->quiet)
      fprintf(stderr, "crater study: all %d runs of %s are finished and the report is up to date (--replot redraws it)\n",
              st.nruns, st.dir);
    study_free(&st);
    return 0;
  }
  crater_error run_err = {0};
  int run_rc = study_run_all(&st, &run_err);
  study_ranks_release(); /* under MPI the other ranks are done: they leave while rank 0 gathers */
  /* gather whatever finished, even after a failure */
  study_load_results(&st);
  int gathered = 0;
  for (int i = 0; i < st.nruns; i++) gathered += st.runs[i].loaded;
  if (gathered) {
    if (!opt->quiet) fprintf(stderr, "crater study: gathering %d run%s: study.csv, plots, report.html\n", gathered, gathered == 1 ? "" : "s");
    rc = study_write_table(&st, err);
    if (!rc) rc = study_write_fits(&st, err);
    if (!rc) rc = study_write_plots(&st, err);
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

