/* The study module without runs: CSV tables, the Br = a + b ln N fit (exact data, flat
 * zeros), --vary parsing, and every per-run figure drawn from synthetic run files, with
 * breakage (PSD rows, Br > 0) and without (psd.csv only a header, Br = 0). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "check.h"
#include "study/plots.h"
#include "study/study.h"
#include "study/table.h"

static void write_file(const char *path, const char *text) {
  FILE *fp = fopen(path, "wb");
  fputs(text, fp);
  fclose(fp);
}

static long file_size(const char *path) {
  struct stat sb;
  return stat(path, &sb) ? -1 : (long)sb.st_size;
}

static char *slurp(const char *path) {
  FILE *fp = fopen(path, "rb");
  if (!fp) return NULL;
  static char buf[65536];
  size_t n = fread(buf, 1, sizeof buf - 1, fp);
  buf[n] = 0;
  fclose(fp);
  return buf;
}

/* a run folder: 5 blows, Br = br0 + br1 ln N; psd rows when with_psd */
static void make_run(const char *dir, double br0, double br1, int with_psd) {
  mkdir(dir, 0755);
  char path[512];
  snprintf(path, sizeof path, "%s/blows.csv", dir);
  FILE *fp = fopen(path, "wb");
  fputs("blow,drop_height,crater_depth,crater_increment,peak_stress,n_broken,br,duration,impact_velocity,drop_energy,"
        "energy_residual\n", fp);
  double prev = 0;
  for (int n = 1; n <= 5; n++) {
    double depth = 0.1 * log(1.0 + n);
    fprintf(fp, "%d,4,%.17g,%.17g,%.17g,%d,%.17g,0.5,8.85,12000,0.1\n", n, depth, depth - prev, 2e6 + 1e5 * n,
            br1 > 0 ? 10 * n : 0, br0 + br1 * log((double)n));
    prev = depth;
  }
  fclose(fp);
  snprintf(path, sizeof path, "%s/timeseries.csv", dir);
  fp = fopen(path, "wb");
  fputs("t,blow,hammer_z,hammer_vz,crater_depth,hammer_stress,n_particles\n", fp);
  for (int k = 0; k < 5 * 400; k++) {
    double t = 0.00125 * k, in_blow = fmod(t, 0.5);
    int blow = 1 + k / 400;
    double stress = in_blow < 0.02 ? 3e6 * sin(CRATER_PI * in_blow / 0.02) : 0;
    fprintf(fp, "%.17g,%d,%s,0,%.17g,%.17g,1000\n", t, blow, k == 7 ? "nan" : "0.5", 0.05 * blow + 0.01 * in_blow, stress);
  }
  fclose(fp);
  snprintf(path, sizeof path, "%s/psd.csv", dir);
  fp = fopen(path, "wb");
  fputs("blow,diameter,fraction_passing\n", fp);
  for (int b = 0; with_psd && b <= 5; b++) {
    static const double d[] = {0.015, 0.02, 0.03, 0.05, 0.08};
    for (int k = 0; k < 5; k++) fprintf(fp, "%d,%g,%g\n", b, d[k], k == 4 ? 1.0 : 0.02 * b * (k + 1));
  }
  fclose(fp);
}

static void check_figure(const char *dir, const char *stem) {
  char path[512];
  snprintf(path, sizeof path, "%s/%s.png", dir, stem);
  CHECK(file_size(path) > 5000);
  char *png = slurp(path);
  CHECK(png && !memcmp(png, "\x89PNG\r\n\x1a\n", 8));
  snprintf(path, sizeof path, "%s/%s.svg", dir, stem);
  CHECK(file_size(path) > 2000);
  CHECK_STR_CONTAINS(slurp(path), "<svg");
}

int main(void) {
  crater_error err = {0};
  /* ---- tables */
  write_file("study_t.csv", "a,b,c\n1,nan,false\n2.5,,3\n");
  crater_table t;
  CHECK(crater_table_read(&t, "study_t.csv", &err) == 0);
  CHECK(t.ncols == 3 && t.nrows == 2);
  CHECK(crater_table_column(&t, "c") == 2 && crater_table_column(&t, "d") == -1);
  CHECK(crater_table_at(&t, 0, 0) == 1 && isnan(crater_table_at(&t, 0, 1)) && isnan(crater_table_at(&t, 0, 2)));
  CHECK(crater_table_at(&t, 1, 0) == 2.5 && isnan(crater_table_at(&t, 1, 1)) && crater_table_at(&t, 1, 2) == 3);
  CHECK(!strcmp(t.header, "a,b,c"));
  crater_table_free(&t);
  write_file("study_h.csv", "blow,diameter,fraction_passing\n");
  CHECK(crater_table_read(&t, "study_h.csv", &err) == 0 && t.nrows == 0);
  crater_table_free(&t);
  CHECK(crater_table_read(&t, "study_missing.csv", &err) == -1 && err.code == 1);

  /* ---- --vary */
  crater_study_axis ax;
  CHECK(crater_study_axis_parse(&ax, "tamping.drop_height=2,4,6", &err) == 0);
  CHECK(!strcmp(ax.key, "tamping.drop_height") && ax.nvalues == 3 && !strcmp(ax.values[2], "6"));
  crater_study_axis_free(&ax);
  CHECK(crater_study_axis_parse(&ax, "=1,2", &err) == -1 && err.code == 2);
  CHECK(crater_study_axis_parse(&ax, "k=1,", &err) == -1 && err.code == 2);
  CHECK(crater_study_axis_parse(&ax, "k", &err) == -1 && err.code == 2);

  /* ---- a run with breakage: exact logarithmic Br */
  make_run("study_run_on", 0.01, 0.02, 1);
  CHECK(crater_table_read(&t, "study_run_on/blows.csv", &err) == 0);
  crater_br_fit fit;
  crater_br_fit_blows(&t, &fit);
  CHECK(fit.n == 5 && !fit.constant);
  CHECK_NEAR(fit.a, 0.01, 1e-12);
  CHECK_NEAR(fit.b, 0.02, 1e-12);
  CHECK_NEAR(fit.r2, 1.0, 1e-9);
  CHECK_NEAR(fit.br_last, 0.01 + 0.02 * log(5.0), 1e-12);
  crater_table_free(&t);
  CHECK(crater_plot_run_dir("study_run_on", "study_plots_on", "H = 4 m, breakage on",
                            CRATER_PLOT_NAMES_HEIGHT | CRATER_PLOT_NAMES_BREAKAGE, &err) == 0);
  const char *stems[] = {"hammer_displacement", "impact_stress", "crater_depth", "br", "psd"};
  for (int k = 0; k < 5; k++) check_figure("study_plots_on", stems[k]);
  char *fits = slurp("study_plots_on/br_fit.csv");
  CHECK_STR_CONTAINS(fits, "run,a,b,r2,blows,br_last,note\n");
  CHECK_STR_CONTAINS(fits, "\"H = 4 m, breakage on\",0.0100000");

  /* ---- a run without breakage: Br = 0 everywhere, psd.csv only a header */
  make_run("study_run_off", 0, 0, 0);
  CHECK(crater_table_read(&t, "study_run_off/blows.csv", &err) == 0);
  crater_br_fit_blows(&t, &fit);
  CHECK(fit.constant && fit.a == 0 && fit.b == 0 && isnan(fit.r2) && fit.n == 5);
  crater_table_free(&t);
  CHECK(crater_plot_run_dir("study_run_off", "study_plots_off", "H = 4 m, breakage off",
                            CRATER_PLOT_NAMES_HEIGHT | CRATER_PLOT_NAMES_BREAKAGE, &err) == 0);
  for (int k = 0; k < 4; k++) check_figure("study_plots_off", stems[k]);
  CHECK(file_size("study_plots_off/psd.png") < 0); /* skipped, not an empty figure */
  CHECK_STR_CONTAINS(slurp("study_plots_off/br_fit.csv"), ",0,0,nan,5,0,Br constant");

  /* ---- Fig 8 of the two runs: peak stress against drop height, with and without breakage */
  crater_table on_blows, off_blows;
  CHECK(crater_table_read(&on_blows, "study_run_on/blows.csv", &err) == 0);
  CHECK(crater_table_read(&off_blows, "study_run_off/blows.csv", &err) == 0);
  crater_plot_run pair[2] = {{"H = 4 m, breakage on", 0, 1, NULL, &on_blows, NULL},
                             {"H = 4 m, breakage off", 0, 0, NULL, &off_blows, NULL}};
  CHECK(crater_plot_peak_stress(pair, 2, "two runs", "study_peak_stress", &err) == 0);
  check_figure(".", "study_peak_stress");
  crater_table_free(&on_blows);
  crater_table_free(&off_blows);

  /* ---- an unwritable place is an error, not an exit inside PLplot */
  crater_plot_panel p;
  crater_plot_panel_init(&p);
  crater_plot_figure fig = {400, 300, 1, 1, &p};
  CHECK(crater_plot_write(&fig, "study_no_such_dir/x", &err) == -1 && err.code == 1);
  CHECK(crater_plot_write(&fig, "study_empty", &err) == 0); /* no lines at all */
  return check_exit("test_study_plots");
}
