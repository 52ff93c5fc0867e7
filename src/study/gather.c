/* crater study, gathering: each finished run's tables and summary.json, then study.csv (every
 * run's blows.csv, the varied keys in front), br_fit.csv and the study's figures. */
#define _POSIX_C_SOURCE 200809L
#include "study/study.h"


#include <dirent.h>
#include <json-c/json.h>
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

/* ---------------------------------------------------------------- gathering */

/* A number of summary.json by its path of member names (NULL-terminated): NaN when absent or
 * null, 1 and 0 for true and false. */
static double summary_number(json_object *summary, const char *const *path) {
  json_object *at = summary;
  for (; *path; path++)
    if (!json_object_is_type(at, json_type_object) || !json_object_object_get_ex(at, *path, &at)) return NAN;
  if (json_object_is_type(at, json_type_boolean)) return json_object_get_boolean(at) ? 1 : 0;
  if (json_object_is_type(at, json_type_double) || json_object_is_type(at, json_type_int)) return json_object_get_double(at);
  return NAN;
}

#define SUMMARY(...) summary_number(j, (const char *const[]){__VA_ARGS__, NULL})

static void load_summary(study_run *r, const char *dir) {
  char path[4400];
  crater_run_path(path, sizeof path, dir, CRATER_RUN_SUMMARY);
  char *text = crater_read_file(path, NULL);
  study_summary *s = &r->summary;
  memset(s, 0, sizeof *s);
  if (!text) return;
  s->present = 1;
  json_object *j = json_tokener_parse(text);
  free(text);
  s->wall_total = SUMMARY("wall_seconds", "total");
  s->wall_settle = SUMMARY("wall_seconds", "settle");
  s->wall_run = SUMMARY("wall_seconds", "run");
  s->wall_movie = SUMMARY("wall_seconds", "movie");
  s->particle_steps_per_s = SUMMARY("particle_steps_per_s");
  s->particles = SUMMARY("particles");
  s->steps = SUMMARY("steps");
  s->threads = SUMMARY("threads");
  s->bed_reused = SUMMARY("bed_reused") == 1;
  s->settle_met = SUMMARY("settling", "settle_met") != 0; /* true, or absent/null: no warning */
  s->settle_ratio_reached = SUMMARY("settling", "ratio_reached");
  s->settle_ratio = SUMMARY("settling", "settle_ratio");
  json_object_put(j);
}

#undef SUMMARY

/* a frame from the middle of the run (the first impact is long over, the crater is visible) */
static void find_frame(study_run *r, const char *dir) {
  char frames[4400];
  crater_run_path(frames, sizeof frames, dir, CRATER_RUN_FRAMES);
  DIR *d = opendir(frames);
  r->frame[0] = 0;
  if (!d) return;
  struct dirent *e;
  int count = 0;
  while ((e = readdir(d)))
    if (crater_run_step_of(e->d_name, CRATER_STEP_FRAME) >= 0) count++;
  closedir(d);
  char name[64];
  if (count > 0)
    sfmt(r->frame, sizeof r->frame, "%s/%s", crater_run_file_name(CRATER_RUN_FRAMES),
         crater_run_step_name(name, sizeof name, CRATER_STEP_FRAME, count / 2));
  char probe[4700];
  sfmt(probe, sizeof probe, "%s/%s", dir, r->frame);
  if (r->frame[0] && !crater_file_exists(probe)) r->frame[0] = 0;
}

void study_load_results(study *st) {
  for (int i = 0; i < st->nruns; i++) {
    study_run *r = &st->runs[i];
    char dir[4400], path[4500];
    sfmt(dir, sizeof dir, "%s/%s", st->dir, r->label);
    if (!study_path_exists(dir, CRATER_RUN_SUMMARY)) continue;
    crater_error e = {0};
    crater_run_path(path, sizeof path, dir, CRATER_RUN_TIMESERIES);
    if (crater_table_read(&r->series, path, &e)) continue;
    crater_run_path(path, sizeof path, dir, CRATER_RUN_BLOWS);
    if (crater_table_read(&r->blows_table, path, &e)) {
      crater_table_free(&r->series);
      continue;
    }
    crater_run_path(path, sizeof path, dir, CRATER_RUN_PSD);
    if (crater_table_read(&r->psd, path, &e)) memset(&r->psd, 0, sizeof r->psd);
    r->loaded = 1;
    crater_br_fit_blows(&r->blows_table, &r->fit);
    load_summary(r, dir);
    find_frame(r, dir);
    r->has_movie = study_path_exists(dir, CRATER_RUN_MOVIE);
  }
}


/* study.csv: the varied keys, then each run's blows.csv rows exactly as the run wrote them. */
int study_write_table(const study *st, crater_error *err) {
  char path[4400];
  crater_study_path(path, sizeof path, st->dir, CRATER_STUDY_TABLE);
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
    char run_dir[4400];
    sfmt(run_dir, sizeof run_dir, "%s/%s", st->dir, r->label);
    crater_run_path(blows_path, sizeof blows_path, run_dir, CRATER_RUN_BLOWS);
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

int study_write_fits(const study *st, crater_error *err) {
  char path[4400];
  crater_study_path(path, sizeof path, st->dir, CRATER_STUDY_BR_FIT);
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

int study_write_plots(study *st, crater_error *err) {
  char plots[4400], stem[4600];
  crater_study_path(plots, sizeof plots, st->dir, CRATER_STUDY_PLOTS);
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
  sfmt(stem, sizeof stem, "%s/peak_stress", plots);
  if (!rc) rc = crater_plot_peak_stress(all, n, title, stem, err);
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
  /* impact stress, one figure per group, with and without breakage overlaid; and when the study
   * has several groups (drop heights), the hammer's displacement per group too, which the
   * figure of every run crowds */
  for (int g = 0; g < st->ngroups && !rc; g++) {
    int m = 0;
    const char *group_label = NULL;
    for (int i = 0; i < st->nruns; i++)
      if (st->runs[i].loaded && st->runs[i].group == g) {
        all[m] = plot_run_of(&st->runs[i]);
        all[m].color = m; /* within one drop height, with and without breakage get their own colours */
        m++;
        group_label = st->runs[i].group_pretty;
      }
    if (!m) continue;
    sfmt(stem, sizeof stem, "%s/impact_stress_%d", plots, g);
    char group_title[1200];
    sfmt(group_title, sizeof group_title, "%s: %s", st->name, group_label ? group_label : "");
    rc = crater_plot_impact_stress(all, m, group_title, stem, err);
    if (!rc && st->ngroups > 1) {
      sfmt(stem, sizeof stem, "%s/hammer_displacement_%d", plots, g);
      rc = crater_plot_hammer_displacement(all, m, group_title, stem, err);
    }
  }
  /* every run's own figures, its PSD among them; the label names every varied key, so the
   * figures' titles need not say them again */
  const unsigned named = (st->height_axis >= 0 ? CRATER_PLOT_NAMES_HEIGHT : 0) |
                         (st->breakage_axis >= 0 ? CRATER_PLOT_NAMES_BREAKAGE : 0);
  for (int i = 0; i < st->nruns && !rc; i++) {
    const study_run *r = &st->runs[i];
    if (!r->loaded) continue;
    char run_dir[4400], out[4600];
    sfmt(run_dir, sizeof run_dir, "%s/%s", st->dir, r->label);
    sfmt(out, sizeof out, "%s/%s", plots, r->label);
    rc = crater_plot_run_dir(run_dir, out, r->pretty, named, err);
  }
  free(all);
  free(br_runs);
  free(fits);
  return rc;
}

/* Nothing ran and the report is newer than every run's summary: leave every file alone. */

static double mtime_of(const char *path) {
  struct stat sb;
  if (stat(path, &sb)) return -1;
  return (double)sb.st_mtim.tv_sec + 1e-9 * (double)sb.st_mtim.tv_nsec;
}

int study_up_to_date(const study *st) {
  char path[4400];
  crater_study_path(path, sizeof path, st->dir, CRATER_STUDY_REPORT);
  double report = mtime_of(path);
  if (report < 0) return 0;
  crater_study_path(path, sizeof path, st->dir, CRATER_STUDY_TABLE);
  if (mtime_of(path) < 0) return 0;
  for (int i = 0; i < st->nruns; i++) {
    char run_dir[4400];
    sfmt(run_dir, sizeof run_dir, "%s/%s", st->dir, st->runs[i].label);
    crater_run_path(path, sizeof path, run_dir, CRATER_RUN_SUMMARY);
    double t = mtime_of(path);
    if (t < 0 || t > report) return 0;
  }
  return 1;
}

