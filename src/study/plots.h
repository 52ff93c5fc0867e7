/* Publication-style plots of runs and studies with PLplot: every figure is written twice,
 * STEM.png (pngcairo) and STEM.svg, on a white page with dark axes, labelled axes with
 * units, and a legend.
 *
 * Two layers: crater_plot_write() draws a figure of panels of lines and knows nothing about
 * crater; the crater_plot_* functions below it turn the CSV files of runs (sim/outputs.c)
 * into the paper's figures (Figs 5-10). `crater study` calls both; `crater run` can call
 * crater_plot_run_dir() for one run's figures. PLplot keeps global state, so none of this is
 * thread-safe: draw from one thread. */
#ifndef CRATER_STUDY_PLOTS_H
#define CRATER_STUDY_PLOTS_H

#include <stdio.h>

#include "study/table.h"
#include "util/util.h"

/* ---- generic figures ---- */

enum { CRATER_PLOT_COLORS = 8 }; /* line colours, picked by index modulo this */

typedef struct crater_plot_line {
  const char *label;       /* legend text; NULL or "" leaves it out of the legend */
  int n;
  const double *x, *y;     /* (n); non-finite points break the line */
  int color;               /* 0.. (modulo CRATER_PLOT_COLORS) */
  double shade;            /* > 0: a colour of the ordered ramp instead, light (0) to dark (1), for a
                            * sequence (the PSD after each blow) */
  int dashed;
  int markers;             /* a symbol at every point */
  int no_line;             /* markers only */
} crater_plot_line;

typedef struct crater_plot_panel {
  const char *title, *xlabel, *ylabel;
  const char *note;        /* a line of text inside the panel (e.g. why it is empty) */
  int log_x;               /* x data are plain values, drawn on a log10 axis */
  double xmin, xmax, ymin, ymax; /* NAN: from the data */
  double xtick;            /* interval of the x ticks; 0: PLplot's choice */
  int legend;              /* 0 none, 1 top right, 2 top left, 3 bottom right, 4 bottom left */
  int legend_columns;      /* 0 or 1: one column */
  int nlines;
  const crater_plot_line *lines;
} crater_plot_panel;

typedef struct crater_plot_figure {
  int width, height;       /* pixels of the PNG (the SVG has the same aspect) */
  int ncols;               /* panels per row (1 for a single panel) */
  int npanels;
  const crater_plot_panel *panels;
} crater_plot_figure;

void crater_plot_panel_init(crater_plot_panel *p);

/* Writes STEM.png and STEM.svg. */
int crater_plot_write(const crater_plot_figure *fig, const char *stem, crater_error *err);

/* ---- the paper's figures from run outputs ---- */

typedef struct crater_plot_run {
  const char *label;       /* legend text, e.g. "H = 4 m, breakage on" */
  int color;               /* runs that differ only in breakage share a colour */
  int breakage;            /* 1: solid lines; 0: dashed */
  const crater_table *series, *blows, *psd; /* timeseries.csv, blows.csv, psd.csv of the run */
} crater_plot_run;

/* Least-squares fit Br = a + b ln N over the rows of blows.csv (Fig 10). When every Br is
 * the same (for instance 0 without breakage) the fit is the constant: b = 0, r2 = NaN and
 * `constant` set, so callers can print "not measurable" instead of a meaningless R². */
typedef struct crater_br_fit {
  double a, b, r2;
  int n;                   /* blows used */
  int constant;
  double br_last;          /* Br after the last blow */
} crater_br_fit;
void crater_br_fit_blows(const crater_table *blows, crater_br_fit *fit);

/* Fig 5: hammer displacement (downward settlement since the first placement) vs time. */
int crater_plot_hammer_displacement(const crater_plot_run *runs, int n, const char *title, const char *stem,
                                    crater_error *err);
/* Figs 6 and 8: impact stress vs time since the blow started, one panel per blow, every run
 * overlaid. */
int crater_plot_impact_stress(const crater_plot_run *runs, int n, const char *title, const char *stem,
                              crater_error *err);
/* Fig 7: crater depth vs blow number. */
int crater_plot_crater_depth(const crater_plot_run *runs, int n, const char *title, const char *stem,
                             crater_error *err);
/* Fig 8: the peak impact stress against drop height, the largest over each run's blows, one
 * line with breakage and one without, the runs in order of drop height. */
int crater_plot_peak_stress(const crater_plot_run *runs, int n, const char *title, const char *stem,
                            crater_error *err);
/* Fig 9: PSD in the measurement region after each blow of one run. Returns 1 without
 * writing anything when psd.csv has no rows. */
int crater_plot_psd(const crater_plot_run *run, const char *title, const char *stem, crater_error *err);
/* Fig 10: Br vs blow number with the fitted curves (fits: one per run). */
int crater_plot_br(const crater_plot_run *runs, int n, const crater_br_fit *fits, const char *title,
                   const char *stem, crater_error *err);

/* Porosity and mean coordination number against depth under the hammer and against the
 * distance from its axis, one line per blow (blow 0: before tamping), from a run's
 * profiles.csv. Returns 1 without writing anything when the file is missing or empty. */
int crater_plot_profiles(const char *profiles_csv, const char *title, const char *stem, crater_error *err);
/* Every figure of one finished run directory (RUN/timeseries.csv, blows.csv, psd.csv) into
 * OUT_DIR: hammer_displacement, impact_stress, crater_depth, psd (when there are PSD rows),
 * br, each .png and .svg, and br_fit.csv. */
enum { CRATER_PLOT_NAMES_HEIGHT = 1, CRATER_PLOT_NAMES_BREAKAGE = 2 };
/* label (NULL: none) starts the figures' titles; `named` (CRATER_PLOT_NAMES_*) says what it
 * names already, which the rest of the title then leaves out. */
int crater_plot_run_dir(const char *run_dir, const char *out_dir, const char *label, unsigned named, crater_error *err);

/* Writes the header and rows of a Br fit table: label,a,b,r2,blows,br_last,note. */
void crater_br_fit_csv_header(FILE *fp);
void crater_br_fit_csv_row(FILE *fp, const char *label, const crater_br_fit *fit);

#endif
