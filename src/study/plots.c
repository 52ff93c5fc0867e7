/* PLplot figures (see plots.h). PLplot starts with white-on-black colour map 0 (axes in
 * red): every figure sets the background and the whole map first. Lines that are not
 * finite are split into segments, because a NaN handed to plline draws garbage. */
#define _POSIX_C_SOURCE 200809L
#include "study/plots.h"

#include <errno.h>
#include <math.h>
#include <plplot.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "scene/scene.h"
#include "util/run_files.h"

/* colour map 0: 0 page, 1 axes and text, 2 grid, then the line colours (Okabe-Ito, which
 * colour-blind readers can tell apart; the yellow is darkened to read on white) */
static const int PALETTE[][3] = {
    {255, 255, 255}, {25, 25, 25},   {215, 215, 215}, {0, 114, 178},  {213, 94, 0},  {0, 158, 115},
    {204, 121, 167}, {86, 180, 233}, {230, 159, 0},   {120, 120, 120}, {180, 150, 0}};
enum { COLOR_PAGE = 0, COLOR_INK = 1, COLOR_GRID = 2, COLOR_FIRST_LINE = 3 };
/* Hershey glyphs for the markers, the same in the plot and its legend */
static const char *const SYMBOL_SOLID = "#(228)", *const SYMBOL_DASHED = "#(225)";

/* PLplot's cairo driver leaves fontconfig's caches and libltdl's module list allocated at
 * exit; a sanitizer build (CRATER_SANITIZE) would call that a leak of ours and fail. */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void) { return "leak:libfontconfig.so\nleak:libltdl.so\nleak:libplplot.so\n"; }

void crater_plot_panel_init(crater_plot_panel *p) {
  memset(p, 0, sizeof *p);
  p->xmin = p->xmax = p->ymin = p->ymax = NAN;
  p->legend = 1;
}

/* the ordered ramp, from light to dark (viridis, its lightest yellow left out to read on
 * white): colour map 0's slots after the palette's */
enum { RAMP = 12, COLOR_FIRST_RAMP = 16 };
static const int RAMP_ENDS[][3] = {{122, 209, 81}, {34, 168, 132}, {42, 120, 142}, {65, 68, 135}, {68, 1, 84}};

static int line_color(const crater_plot_line *ln) {
  if (ln->shade > 0.0) {
    int k = (int)lround(fmin(ln->shade, 1.0) * (RAMP - 1));
    return COLOR_FIRST_RAMP + k;
  }
  int k = ln->color % CRATER_PLOT_COLORS;
  if (k < 0) k += CRATER_PLOT_COLORS;
  return COLOR_FIRST_LINE + k;
}

/* Slot k of the ramp: linear between its five ends. */
static void ramp_color(int k, int rgb[3]) {
  double at = (double)k / (RAMP - 1) * 4.0;
  int i = at >= 4.0 ? 3 : (int)at;
  double f = at - i;
  for (int c = 0; c < 3; c++) rgb[c] = (int)lround((1.0 - f) * RAMP_ENDS[i][c] + f * RAMP_ENDS[i + 1][c]);
}

static double plot_x(const crater_plot_panel *p, double x) {
  if (!p->log_x) return x;
  return x > 0 ? log10(x) : NAN;
}

/* The data range of a panel, widened where it is empty or flat. */
static void panel_range(const crater_plot_panel *p, double *x0, double *x1, double *y0, double *y1) {
  double xl = INFINITY, xh = -INFINITY, yl = INFINITY, yh = -INFINITY;
  for (int l = 0; l < p->nlines; l++) {
    const crater_plot_line *ln = &p->lines[l];
    for (int k = 0; k < ln->n; k++) {
      double x = plot_x(p, ln->x[k]), y = ln->y[k];
      if (!isfinite(x) || !isfinite(y)) continue;
      if (x < xl) xl = x;
      if (x > xh) xh = x;
      if (y < yl) yl = y;
      if (y > yh) yh = y;
    }
  }
  if (isfinite(p->xmin)) xl = plot_x(p, p->xmin);
  if (isfinite(p->xmax)) xh = plot_x(p, p->xmax);
  if (isfinite(p->ymin)) yl = p->ymin;
  if (isfinite(p->ymax)) yh = p->ymax;
  if (!isfinite(xl) || !isfinite(xh)) xl = 0, xh = 1;
  if (!isfinite(yl) || !isfinite(yh)) yl = 0, yh = 1;
  if (xh - xl <= 1e-12 * fmax(fabs(xl), fabs(xh))) {
    double w = xl != 0 ? 0.1 * fabs(xl) : 1;
    xl -= w, xh += w;
  }
  if (yh - yl <= 1e-12 * fmax(fabs(yl), fabs(yh))) {
    /* a flat line (Br = 0 everywhere): show it on a small axis rather than fail */
    double w = yl != 0 ? 0.1 * fabs(yl) : 1;
    if (isfinite(p->ymin)) yh = yl + 2 * w;
    else yl -= w, yh += w;
  }
  /* a margin above and below the data, unless the caller fixed the bound */
  double my = 0.05 * (yh - yl);
  if (!isfinite(p->ymin)) yl -= my;
  if (!isfinite(p->ymax)) yh += my;
  *x0 = xl, *x1 = xh, *y0 = yl, *y1 = yh;
}

static void draw_line(const crater_plot_panel *p, const crater_plot_line *ln) {
  if (ln->n <= 0) return;
  double *xs = crater_alloc((size_t)ln->n * sizeof(double)), *ys = crater_alloc((size_t)ln->n * sizeof(double));
  plcol0(line_color(ln));
  plwidth(2.0);
  pllsty(ln->dashed ? 3 : 1);
  int m = 0;
  for (int k = 0; k <= ln->n; k++) {
    double x = k < ln->n ? plot_x(p, ln->x[k]) : NAN, y = k < ln->n ? ln->y[k] : NAN;
    if (isfinite(x) && isfinite(y)) {
      xs[m] = x, ys[m] = y, m++;
      continue;
    }
    if (m > 1 && !ln->no_line) {
      /* long series (a paper run has 30,000 rows) are thinned to the minimum and maximum of
       * each of ~2000 buckets: peaks survive, and the SVG stays a few hundred kB */
      int keep = m;
      if (m > 4000 && !ln->markers) {
        int buckets = 2000, out = 0;
        for (int bk = 0; bk < buckets; bk++) {
          int from = (int)((long)m * bk / buckets), to = (int)((long)m * (bk + 1) / buckets);
          if (to <= from) continue;
          int lo = from, hi = from;
          for (int j = from; j < to; j++) {
            if (ys[j] < ys[lo]) lo = j;
            if (ys[j] > ys[hi]) hi = j;
          }
          int first = lo < hi ? lo : hi, second = lo < hi ? hi : lo;
          double fx = xs[first], fy = ys[first], sx = xs[second], sy = ys[second];
          xs[out] = fx, ys[out] = fy, out++;
          if (second != first) xs[out] = sx, ys[out] = sy, out++;
        }
        keep = out;
      }
      plline(keep, xs, ys);
    }
    if (m > 0 && (ln->markers || ln->no_line || m == 1)) {
      pllsty(1);
      plstring(m, xs, ys, ln->dashed ? SYMBOL_DASHED : SYMBOL_SOLID);
      pllsty(ln->dashed ? 3 : 1);
    }
    m = 0;
  }
  pllsty(1);
  free(xs);
  free(ys);
}

/* The panel's title above it; one too long for the panel (a run's title with its key values,
 * in a figure of several panels) is split at its first ": " or else its last ", " that fits,
 * onto two smaller lines. */
static void draw_title(const char *title, int single) {
  if (!title || !title[0]) return;
  size_t fits = single ? 80 : 44; /* characters across a panel at the figure's character size */
  size_t len = strlen(title);
  if (len <= fits) {
    plmtex("t", 2.0, 0.5, 0.5, title);
    return;
  }
  const char *cut = strstr(title, ": ");
  size_t skip = 2;
  if (!cut || (size_t)(cut - title) > fits) {
    cut = NULL;
    for (const char *q = strstr(title, ", "); q && (size_t)(q - title) <= fits; q = strstr(q + 1, ", ")) cut = q;
  }
  if (!cut) {
    plmtex("t", 2.0, 0.5, 0.5, title);
    return;
  }
  char first[512];
  size_t n = (size_t)(cut - title) < sizeof first - 1 ? (size_t)(cut - title) : sizeof first - 1;
  memcpy(first, title, n);
  first[n] = 0;
  PLFLT def_mm, now_mm; /* plgchr: the default and the current character height */
  plgchr(&def_mm, &now_mm);
  double scale = def_mm > 0 ? now_mm / def_mm : 1.0;
  plschr(0, 0.8 * scale);
  plmtex("t", 2.9, 0.5, 0.5, first);
  plmtex("t", 1.5, 0.5, 0.5, cut + skip);
  plschr(0, scale);
}

static void draw_legend(const crater_plot_panel *p) {
  int n = 0;
  for (int l = 0; l < p->nlines; l++) n += p->lines[l].label && p->lines[l].label[0];
  if (!n || !p->legend) return;
  PLINT *opt = crater_calloc((size_t)n, sizeof(PLINT)), *colors = crater_calloc((size_t)n, sizeof(PLINT));
  PLINT *styles = crater_calloc((size_t)n, sizeof(PLINT)), *symbol_numbers = crater_calloc((size_t)n, sizeof(PLINT));
  PLINT *text_colors = crater_calloc((size_t)n, sizeof(PLINT));
  PLFLT *widths = crater_calloc((size_t)n, sizeof(PLFLT)), *symbol_scales = crater_calloc((size_t)n, sizeof(PLFLT));
  const char **text = crater_calloc((size_t)n, sizeof(char *)), **symbols = crater_calloc((size_t)n, sizeof(char *));
  int k = 0;
  for (int l = 0; l < p->nlines; l++) {
    const crater_plot_line *ln = &p->lines[l];
    if (!ln->label || !ln->label[0]) continue;
    opt[k] = (ln->no_line ? 0 : PL_LEGEND_LINE) | (ln->markers || ln->no_line ? PL_LEGEND_SYMBOL : 0);
    colors[k] = line_color(ln);
    text_colors[k] = COLOR_INK;
    styles[k] = ln->dashed ? 3 : 1;
    widths[k] = 2.0;
    symbol_numbers[k] = 1;
    symbol_scales[k] = 1.0;
    symbols[k] = ln->dashed ? SYMBOL_DASHED : SYMBOL_SOLID;
    text[k] = ln->label;
    k++;
  }
  static const PLINT where[] = {0, PL_POSITION_TOP | PL_POSITION_RIGHT, PL_POSITION_TOP | PL_POSITION_LEFT,
                                PL_POSITION_BOTTOM | PL_POSITION_RIGHT, PL_POSITION_BOTTOM | PL_POSITION_LEFT};
  PLFLT lw, lh;
  pllsty(1);
  plwidth(1.0);
  pllegend(&lw, &lh, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX, where[p->legend > 4 ? 1 : p->legend] | PL_POSITION_INSIDE,
           0.02, 0.02, 0.05, COLOR_PAGE, COLOR_INK, 1, 0, p->legend_columns > 1 ? p->legend_columns : 0, n, opt, 1.0,
           0.8, 1.8, 0.0, text_colors,
           (const char *const *)text, NULL, NULL, NULL, NULL, colors, styles, widths, colors, symbol_scales,
           symbol_numbers, (const char *const *)symbols);
  free(opt), free(colors), free(styles), free(symbol_numbers), free(text_colors);
  free(widths), free(symbol_scales), free(text), free(symbols);
}

static void draw_panel(const crater_plot_panel *p, int single) {
  pladv(0);
  if (single) plvpor(0.12, 0.95, 0.13, 0.9);
  else plvpor(0.17, 0.96, 0.18, 0.88);
  double x0, x1, y0, y1;
  panel_range(p, &x0, &x1, &y0, &y1);
  plwind(x0, x1, y0, y1);
  /* a log axis labels only whole decades, and a PSD often spans less than one: label
   * 1, 2 and 5 times the powers of ten by hand */
  const char *xopt = p->log_x ? "bclst" : "bcnst";
  /* a light grid under the data, the dark frame and ticks over it */
  plcol0(COLOR_GRID);
  plwidth(0.5);
  pllsty(1);
  plbox(p->log_x ? "gl" : "g", p->xtick, 0, "g", 0, 0);
  for (int l = 0; l < p->nlines; l++) draw_line(p, &p->lines[l]);
  plcol0(COLOR_INK);
  plwidth(1.0);
  pllsty(1);
  plbox(xopt, p->xtick, 0, "bcnstv", 0, 0);
  if (p->log_x) {
    /* the mantissas 1, 2, 5 when they give at least four labels; a narrower axis (a PSD of
     * fragments of one size or two) gets more of them, down to every 1..9 */
    static const int mantissas[3][9] = {{1, 2, 5}, {1, 2, 3, 5, 7}, {1, 2, 3, 4, 5, 6, 7, 8, 9}};
    static const int counts[3] = {3, 5, 9};
    int set = 0;
    for (; set < 2; set++) {
      int labels = 0;
      for (int e = (int)floor(x0) - 1; e <= (int)ceil(x1); e++)
        for (int k = 0; k < counts[set]; k++) {
          double at = (log10(mantissas[set][k]) + e - x0) / (x1 - x0);
          labels += at >= -1e-9 && at <= 1 + 1e-9;
        }
      if (labels >= 4) break;
    }
    for (int e = (int)floor(x0) - 1; e <= (int)ceil(x1); e++)
      for (int k = 0; k < counts[set]; k++) {
        double v = mantissas[set][k] * pow(10.0, e), at = (log10(v) - x0) / (x1 - x0);
        if (at < -1e-9 || at > 1 + 1e-9) continue;
        char text[32];
        snprintf(text, sizeof text, "%g", v);
        plmtex("b", 1.6, at, 0.5, text);
      }
  }
  pllab(p->xlabel ? p->xlabel : "", p->ylabel ? p->ylabel : "", "");
  draw_title(p->title, single);
  if (p->note && p->note[0]) plptex(0.5 * (x0 + x1), 0.5 * (y0 + y1), 1, 0, 0.5, p->note);
  draw_legend(p);
}

/* Whether the file PLplot wrote is whole: a PNG ends with its IEND chunk, an SVG with its
 * closing tag (PLplot reports no write error, so a full disk leaves a short file). */
static int figure_complete(const char *path, const char *device) {
  FILE *fp = fopen(path, "rb");
  if (!fp) return 0;
  char tail[16] = {0};
  long size = 0;
  if (fseek(fp, 0, SEEK_END) == 0 && (size = ftell(fp)) >= (long)sizeof tail - 1 &&
      fseek(fp, size - (long)(sizeof tail - 1), SEEK_SET) == 0)
    size = (long)fread(tail, 1, sizeof tail - 1, fp);
  else
    size = 0;
  int synced = fsync(fileno(fp)) == 0;
  fclose(fp);
  if (!synced || size != (long)sizeof tail - 1) return 0;
  if (!strcmp(device, "svg")) return strstr(tail, "</svg>") != NULL;
  return !memcmp(tail + sizeof tail - 1 - 8, "IEND\xae\x42\x60\x82", 8);
}

/* Draws into a temporary file beside path and renames it into place once it is whole, so a
 * failed or interrupted plot never leaves a complete-looking figure. */
static int draw_figure(const crater_plot_figure *fig, const char *device, const char *path, crater_error *err) {
  char tmp[4200];
  crater_temp_path(tmp, sizeof tmp, path);
  /* PLplot exits the process when it cannot open its file: find out first */
  FILE *probe = fopen(tmp, "wb");
  if (!probe) return crater_fail(err, 1, "%s: cannot write: %s", path, strerror(errno));
  fclose(probe);
  int ncols = fig->ncols > 0 ? fig->ncols : 1;
  int nrows = (fig->npanels + ncols - 1) / ncols;
  if (nrows < 1) nrows = 1;
  plsdev(device);
  plsfnam(tmp);
  plspage(0, 0, fig->width > 0 ? fig->width : 1000, fig->height > 0 ? fig->height : 700, 0, 0);
  plscolbg(PALETTE[0][0], PALETTE[0][1], PALETTE[0][2]);
  int ncolors = (int)(sizeof PALETTE / sizeof PALETTE[0]);
  plscmap0n(COLOR_FIRST_RAMP + RAMP);
  for (int k = 0; k < ncolors; k++) plscol0(k, PALETTE[k][0], PALETTE[k][1], PALETTE[k][2]);
  for (int k = 0; k < RAMP; k++) {
    int rgb[3];
    ramp_color(k, rgb);
    plscol0(COLOR_FIRST_RAMP + k, rgb[0], rgb[1], rgb[2]);
  }
  plssub(ncols, nrows);
  plinit();
  plfontld(1);
  if (nrows > 1 || ncols > 1) {
    /* PLplot sizes the characters of a grid of subpages by the mean of the page's width and
     * height and the number of rows alone, so a wide grid (ten blows: 5 x 2 panels on a
     * 2400 x 760 page) got letters half as large again as a square one's, and the panels'
     * titles and axis labels fell off their subpages. Every panel is about 380 px high:
     * letters of 4.3 % of a panel's height, what a 3 x 3 grid gets */
    PLFLT xp, yp, def_mm, now_mm;
    PLINT xleng, yleng, xoff, yoff;
    plgpage(&xp, &yp, &xleng, &yleng, &xoff, &yoff);
    plgchr(&def_mm, &now_mm);
    double panel_mm = (double)yleng / nrows / (yp > 0 ? yp / 25.4 : 90.0 / 25.4);
    plschr(0, def_mm > 0 ? 0.043 * panel_mm / def_mm : 1.1);
  }
  for (int k = 0; k < fig->npanels; k++) draw_panel(&fig->panels[k], fig->npanels == 1);
  if (fig->npanels == 0) pladv(0);
  plend();
  if (!figure_complete(tmp, device)) {
    unlink(tmp);
    return crater_fail(err, 1, "%s: write failed (the figure came out incomplete: is the disk full?)", path);
  }
  if (rename(tmp, path) != 0) {
    int saved = errno;
    unlink(tmp);
    return crater_fail(err, 1, "%s: cannot write: %s", path, strerror(saved));
  }
  return 0;
}

int crater_plot_write(const crater_plot_figure *fig, const char *stem, crater_error *err) {
  char path[4200];
  snprintf(path, sizeof path, "%s.png", stem);
  if (draw_figure(fig, "pngcairo", path, err)) return -1;
  snprintf(path, sizeof path, "%s.svg", stem);
  return draw_figure(fig, "svg", path, err);
}

/* ---------------------------------------------------------------- the paper's figures */

static int column(const crater_table *t, const char *name) { return t ? crater_table_column(t, name) : -1; }

void crater_br_fit_blows(const crater_table *blows, crater_br_fit *fit) {
  memset(fit, 0, sizeof *fit);
  fit->r2 = NAN;
  int cb = column(blows, "blow"), cr = column(blows, "br");
  if (cb < 0 || cr < 0) return;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (int64_t r = 0; r < blows->nrows; r++) {
    double N = crater_table_at(blows, r, cb), br = crater_table_at(blows, r, cr);
    if (!(N >= 1) || !isfinite(br)) continue;
    double x = log(N);
    sx += x, sy += br, sxx += x * x, sxy += x * br;
    n++;
    fit->br_last = br;
  }
  fit->n = n;
  if (!n) return;
  double mx = sx / n, my = sy / n, vxx = sxx / n - mx * mx, vxy = sxy / n - mx * my;
  fit->a = my;
  double ss_tot = 0, ss_res = 0;
  int flat = 1;
  for (int64_t r = 0; r < blows->nrows; r++) {
    double N = crater_table_at(blows, r, cb), br = crater_table_at(blows, r, cr);
    if (!(N >= 1) || !isfinite(br)) continue;
    if (br != crater_table_at(blows, 0, cr)) flat = 0;
  }
  if (flat || n < 2 || vxx <= 0) {
    fit->constant = flat;
    return;
  }
  fit->b = vxy / vxx;
  fit->a = my - fit->b * mx;
  for (int64_t r = 0; r < blows->nrows; r++) {
    double N = crater_table_at(blows, r, cb), br = crater_table_at(blows, r, cr);
    if (!(N >= 1) || !isfinite(br)) continue;
    double e = br - (fit->a + fit->b * log(N));
    ss_res += e * e;
    ss_tot += (br - my) * (br - my);
  }
  fit->r2 = ss_tot > 0 ? 1.0 - ss_res / ss_tot : NAN;
}

void crater_br_fit_csv_header(FILE *fp) { fputs("run,a,b,r2,blows,br_last,note\n", fp); }


void crater_br_fit_csv_row(FILE *fp, const char *label, const crater_br_fit *fit) {
  char a[32], b[32], r2[32], last[32];
  crater_csv_text(fp, label);
  const char *note = fit->n == 0 ? "no blows" : fit->constant ? "Br constant: no breakage measured" : fit->n < 3 ? "fewer than 3 blows" : "";
  fprintf(fp, ",%s,%s,%s,%d,%s,%s\n", crater_fmt_double(a, fit->a), crater_fmt_double(b, fit->b),
          isfinite(fit->r2) ? crater_fmt_double(r2, fit->r2) : "nan", fit->n, crater_fmt_double(last, fit->br_last), note);
}

/* Lines of one run: the rows of `table` selected by blow (0: every row), x and y columns. */
typedef struct run_lines {
  CRATER_ARRAY(crater_plot_line) lines;
  CRATER_ARRAY(double *) buffers;
} run_lines;

static double *keep(run_lines *rl, double *buffer) {
  crater_array_push(rl->buffers, buffer);
  return buffer;
}

static void run_lines_free(run_lines *rl) {
  for (size_t k = 0; k < rl->buffers.count; k++) free(rl->buffers.data[k]);
  crater_array_free(rl->buffers);
  crater_array_free(rl->lines);
}

/* The single-panel figure of p with the lines of rl (freed here), 1000 x 650; `empty` the note
 * of a panel without lines (NULL: none). */
static int write_panel(crater_plot_panel *p, run_lines *rl, const char *empty, const char *stem, crater_error *err) {
  p->nlines = (int)rl->lines.count;
  p->lines = rl->lines.data;
  if (!p->nlines && empty) p->note = empty;
  crater_plot_figure fig = {1000, 650, 1, 1, p};
  int rc = crater_plot_write(&fig, stem, err);
  run_lines_free(rl);
  return rc;
}

static crater_plot_line run_line(const crater_plot_run *run) {
  crater_plot_line ln;
  memset(&ln, 0, sizeof ln);
  ln.label = run->label;
  ln.color = run->color;
  ln.dashed = !run->breakage;
  return ln;
}

int crater_plot_hammer_displacement(const crater_plot_run *runs, int n, const char *title, const char *stem,
                                    crater_error *err) {
  run_lines rl = {0};
  for (int k = 0; k < n; k++) {
    const crater_table *t = runs[k].series;
    int ct = column(t, "t"), cd = column(t, "crater_depth"), cb = column(t, "blow");
    if (ct < 0 || cd < 0) continue;
    double *x = keep(&rl, crater_alloc((size_t)(t->nrows + 1) * sizeof(double)));
    double *y = keep(&rl, crater_alloc((size_t)(t->nrows + 1) * sizeof(double)));
    int m = 0;
    for (int64_t r = 0; r < t->nrows; r++) {
      if (cb >= 0 && crater_table_at(t, r, cb) < 1) continue;
      x[m] = crater_table_at(t, r, ct);
      y[m] = -crater_table_at(t, r, cd); /* downward, as in the paper's Fig 5 */
      m++;
    }
    crater_plot_line ln = run_line(&runs[k]);
    ln.n = m, ln.x = x, ln.y = y;
    crater_array_push(rl.lines, ln);
  }
  crater_plot_panel p;
  crater_plot_panel_init(&p);
  p.title = title;
  p.xlabel = "Time t (s)";
  p.ylabel = "Hammer displacement (m)";
  p.xmin = 0;
  p.legend = 4;
  return write_panel(&p, &rl, "no time series", stem, err);
}

static int max_blow(const crater_plot_run *runs, int n) {
  int blows = 0;
  for (int k = 0; k < n; k++) {
    const crater_table *t = runs[k].blows;
    int cb = column(t, "blow");
    for (int64_t r = 0; cb >= 0 && r < t->nrows; r++)
      if (crater_table_at(t, r, cb) > blows) blows = (int)crater_table_at(t, r, cb);
  }
  return blows;
}

int crater_plot_impact_stress(const crater_plot_run *runs, int n, const char *title, const char *stem,
                              crater_error *err) {
  int blows = max_blow(runs, n);
  if (blows < 1) blows = 1;
  run_lines *per_blow = crater_calloc((size_t)blows, sizeof(run_lines));
  crater_plot_panel *panels = crater_calloc((size_t)blows, sizeof(crater_plot_panel));
  char(*titles)[256] = crater_calloc((size_t)blows, 256);
  for (int b = 1; b <= blows; b++) {
    run_lines *rl = &per_blow[b - 1];
    double peak = 0, t_last = 0;
    for (int k = 0; k < n; k++) {
      const crater_table *t = runs[k].series;
      int ct = column(t, "t"), cs = column(t, "hammer_stress"), cb = column(t, "blow");
      if (ct < 0 || cs < 0 || cb < 0) continue;
      double *x = keep(rl, crater_alloc((size_t)(t->nrows + 1) * sizeof(double)));
      double *y = keep(rl, crater_alloc((size_t)(t->nrows + 1) * sizeof(double)));
      int m = 0;
      double t0 = NAN;
      for (int64_t r = 0; r < t->nrows; r++) {
        if (crater_table_at(t, r, cb) != b) continue;
        double tr = crater_table_at(t, r, ct), s = crater_table_at(t, r, cs);
        if (!isfinite(t0)) t0 = tr;
        x[m] = 1e3 * (tr - t0);
        y[m] = 1e-6 * s;
        if (isfinite(y[m]) && y[m] > peak) peak = y[m];
        m++;
      }
      crater_plot_line ln = run_line(&runs[k]);
      ln.n = m, ln.x = x, ln.y = y;
      if (b > 1) ln.label = NULL; /* one legend, in the first panel */
      crater_array_push(rl->lines, ln);
    }
    /* zoom on the impact: up to where the stress has fallen for good below 10 % of the peak */
    for (size_t l = 0; l < rl->lines.count; l++) {
      const crater_plot_line *ln = &rl->lines.data[l];
      for (int k = 0; k < ln->n; k++)
        if (ln->y[k] > 0.1 * peak && ln->x[k] > t_last) t_last = ln->x[k];
    }
    crater_plot_panel *p = &panels[b - 1];
    crater_plot_panel_init(p);
    /* the panel's own part first: a long title is split after its first ": " (draw_title) */
    snprintf(titles[b - 1], 256, "blow %d%s%s", b, title && title[0] ? ", " : "", title ? title : "");
    p->title = titles[b - 1];
    p->xlabel = "Time since release (ms)";
    p->ylabel = "Impact stress (MPa)";
    p->xmin = 0;
    p->xmax = peak > 0 ? fmax(1.0, 1.4 * t_last) : NAN;
    p->ymin = 0;
    p->nlines = (int)rl->lines.count;
    p->lines = rl->lines.data;
    if (peak <= 0) p->note = "no contact force";
  }
  int ncols = blows <= 1 ? 1 : blows <= 4 ? 2 : blows <= 9 ? 3 : 5;
  int nrows = (blows + ncols - 1) / ncols;
  crater_plot_figure fig = {ncols == 1 ? 1000 : 480 * ncols, ncols == 1 ? 650 : 380 * nrows, ncols, blows, panels};
  int rc = crater_plot_write(&fig, stem, err);
  for (int b = 0; b < blows; b++) run_lines_free(&per_blow[b]);
  free(per_blow);
  free(panels);
  free(titles);
  return rc;
}

int crater_plot_crater_depth(const crater_plot_run *runs, int n, const char *title, const char *stem,
                             crater_error *err) {
  run_lines rl = {0};
  for (int k = 0; k < n; k++) {
    double *x = crater_table_copy_column(runs[k].blows, "blow"), *y = crater_table_copy_column(runs[k].blows, "crater_depth");
    if (!x || !y) {
      free(x), free(y);
      continue;
    }
    keep(&rl, x), keep(&rl, y);
    crater_plot_line ln = run_line(&runs[k]);
    ln.n = (int)runs[k].blows->nrows, ln.x = x, ln.y = y, ln.markers = 1;
    crater_array_push(rl.lines, ln);
  }
  crater_plot_panel p;
  crater_plot_panel_init(&p);
  p.title = title;
  p.xlabel = "Blow number N";
  p.ylabel = "Crater depth (m)";
  p.xmin = 0;
  p.xmax = max_blow(runs, n) + 0.5;
  p.xtick = p.xmax <= 13 ? 1 : 0;
  p.ymin = 0;
  p.legend = 2;
  return write_panel(&p, &rl, "no finished blows", stem, err);
}

/* The largest of a run's peak stresses over its blows, and its drop height (NAN when blows.csv
 * has neither). */
static void run_peak(const crater_plot_run *run, double *height, double *peak) {
  const crater_table *t = run->blows;
  int ch = column(t, "drop_height"), cs = column(t, "peak_stress");
  *height = *peak = NAN;
  for (int64_t r = 0; ch >= 0 && cs >= 0 && r < t->nrows; r++) {
    double s = crater_table_at(t, r, cs);
    *height = crater_table_at(t, r, ch);
    if (isfinite(s) && !(s <= *peak)) *peak = s;
  }
}

int crater_plot_peak_stress(const crater_plot_run *runs, int n, const char *title, const char *stem,
                            crater_error *err) {
  run_lines rl = {0};
  double hmax = 0.0, smax = 0.0;
  for (int on = 1; on >= 0; on--) {
    double *x = keep(&rl, crater_alloc((size_t)(n + 1) * sizeof(double)));
    double *y = keep(&rl, crater_alloc((size_t)(n + 1) * sizeof(double)));
    int m = 0;
    for (int k = 0; k < n; k++) {
      if (!runs[k].breakage != !on) continue;
      double h, s;
      run_peak(&runs[k], &h, &s);
      if (!isfinite(h) || !isfinite(s)) continue;
      int at = m++; /* by drop height */
      while (at > 0 && x[at - 1] > h) x[at] = x[at - 1], y[at] = y[at - 1], at--;
      x[at] = h, y[at] = 1e-6 * s;
      hmax = fmax(hmax, h), smax = fmax(smax, 1e-6 * s);
    }
    if (!m) continue;
    crater_plot_line ln;
    memset(&ln, 0, sizeof ln);
    ln.label = on ? "breakage on" : "breakage off";
    ln.color = on ? 0 : 1;
    ln.dashed = !on;
    ln.markers = 1;
    ln.n = m, ln.x = x, ln.y = y;
    crater_array_push(rl.lines, ln);
  }
  crater_plot_panel p;
  crater_plot_panel_init(&p);
  p.title = title;
  p.xlabel = "Drop height H (m)";
  p.ylabel = "Peak impact stress, largest over the blows (MPa)";
  p.xmin = 0;
  p.ymin = 0;
  if (hmax > 0.0) p.xmax = 1.1 * hmax; /* room for the points at the largest height */
  if (smax > 0.0) p.ymax = 1.15 * smax;
  p.legend = 2;
  return write_panel(&p, &rl, "no finished blows", stem, err);
}

int crater_plot_psd(const crater_plot_run *run, const char *title, const char *stem, crater_error *err) {
  const crater_table *t = run->psd;
  int cb = column(t, "blow"), cd = column(t, "diameter"), cf = column(t, "fraction_passing");
  if (cb < 0 || cd < 0 || cf < 0 || t->nrows == 0) return 1;
  run_lines rl = {0};
  CRATER_ARRAY(char *) labels = {0};
  int64_t r = 0;
  int curve = 0;
  while (r < t->nrows) {
    int b = (int)crater_table_at(t, r, cb);
    double *x = keep(&rl, crater_alloc((size_t)t->nrows * sizeof(double)));
    double *y = keep(&rl, crater_alloc((size_t)t->nrows * sizeof(double)));
    int m = 0;
    for (; r < t->nrows && crater_table_at(t, r, cb) == b; r++) {
      x[m] = crater_table_at(t, r, cd);
      y[m] = 100.0 * crater_table_at(t, r, cf);
      m++;
    }
    char *label = crater_alloc(64);
    if (b == 0) snprintf(label, 64, "initial");
    else snprintf(label, 64, "blow %d", b);
    crater_array_push(labels, label);
    crater_plot_line ln;
    memset(&ln, 0, sizeof ln);
    ln.label = label;
    ln.color = curve++;
    ln.n = m, ln.x = x, ln.y = y, ln.markers = m < 30;
    crater_array_push(rl.lines, ln);
  }
  /* a sequence: the later the blow, the darker; the palette's eight colours would repeat */
  for (size_t k = 0; k < rl.lines.count; k++) rl.lines.data[k].shade = (double)(k + 1) / (double)rl.lines.count;
  crater_plot_panel p;
  crater_plot_panel_init(&p);
  p.title = title;
  p.xlabel = "Particle diameter d (m)";
  p.ylabel = "Mass passing (%)";
  p.log_x = 1;
  p.ymin = 0;
  p.ymax = 100;
  /* bottom right, where mass-passing curves are least: they all climb to 100 % at the largest
   * diameter; after each blow, in columns, to keep it low */
  p.legend = 3;
  p.legend_columns = rl.lines.count > 8 ? 3 : rl.lines.count > 4 ? 2 : 1;
  int rc = write_panel(&p, &rl, NULL, stem, err);
  for (size_t k = 0; k < labels.count; k++) free(labels.data[k]);
  crater_array_free(labels);
  return rc;
}

int crater_plot_br(const crater_plot_run *runs, int n, const crater_br_fit *fits, const char *title,
                   const char *stem, crater_error *err) {
  run_lines rl = {0};
  CRATER_ARRAY(char *) labels = {0};
  int blows = max_blow(runs, n), measured = 0;
  for (int k = 0; k < n; k++) {
    double *x = crater_table_copy_column(runs[k].blows, "blow"), *y = crater_table_copy_column(runs[k].blows, "br");
    if (!x || !y) {
      free(x), free(y);
      continue;
    }
    keep(&rl, x), keep(&rl, y);
    crater_plot_line pts = run_line(&runs[k]);
    pts.n = (int)runs[k].blows->nrows, pts.x = x, pts.y = y, pts.no_line = 1;
    const crater_br_fit *f = &fits[k];
    char *label = crater_alloc(512);
    crater_array_push(labels, label);
    if (f->n >= 2 && !f->constant) {
      measured = 1;
      snprintf(label, 512, "%s: %.3g %s %.3g ln N (R#u2#d = %.3f)", runs[k].label, f->a, f->b < 0 ? "-" : "+", fabs(f->b),
               isfinite(f->r2) ? f->r2 : 0.0);
      pts.label = label;
      crater_array_push(rl.lines, pts);
      /* the fitted curve, sampled finely */
      int m = 60;
      double *fx = keep(&rl, crater_alloc((size_t)m * sizeof(double))), *fy = keep(&rl, crater_alloc((size_t)m * sizeof(double)));
      for (int j = 0; j < m; j++) {
        fx[j] = 1.0 + (double)j * (fmax(blows, 2) - 1.0) / (m - 1);
        fy[j] = f->a + f->b * log(fx[j]);
      }
      crater_plot_line fl = run_line(&runs[k]);
      fl.label = NULL, fl.n = m, fl.x = fx, fl.y = fy;
      crater_array_push(rl.lines, fl);
    } else {
      snprintf(label, 512, "%s: Br = %.3g (no fit)", runs[k].label, f->n ? f->br_last : 0.0);
      pts.label = label;
      crater_array_push(rl.lines, pts);
    }
  }
  crater_plot_panel p;
  crater_plot_panel_init(&p);
  p.title = title;
  p.xlabel = "Blow number N";
  p.ylabel = "Relative breakage B#dr#u";
  p.xmin = 0;
  p.xmax = blows + 0.5;
  p.xtick = p.xmax <= 13 ? 1 : 0;
  p.ymin = 0;
  p.legend = 2;
  if (!measured) p.ymax = 0.1; /* Br is in [0, 1]; a flat 0 needs no more room */
  if (!measured) p.note = rl.lines.count ? "B#dr#u = 0 after every blow: no breakage measured" : "no finished blows";
  int rc = write_panel(&p, &rl, NULL, stem, err);
  for (size_t k = 0; k < labels.count; k++) free(labels.data[k]);
  crater_array_free(labels);
  return rc;
}

int crater_plot_profiles(const char *profiles_csv, const char *title, const char *stem, crater_error *err) {
  FILE *fp = fopen(profiles_csv, "r");
  if (!fp) return 1;
  char line[512];
  if (!fgets(line, sizeof line, fp)) return fclose(fp), 1;
  /* (blow, kind) lines: kind 0 depth, 1 radius */
  typedef struct series {
    int blow, kind;
    CRATER_ARRAY(double) x, porosity, coordination;
  } series;
  CRATER_ARRAY(series) all = {0};
  while (fgets(line, sizeof line, fp)) {
    int blow;
    char kind[16];
    double x, phi, z;
    if (sscanf(line, "%d,%15[a-z],%lf,%lf,%lf", &blow, kind, &x, &phi, &z) != 5) continue;
    int k = !strcmp(kind, "radius");
    if (!all.count || all.data[all.count - 1].blow != blow || all.data[all.count - 1].kind != k) {
      series fresh;
      memset(&fresh, 0, sizeof fresh);
      fresh.blow = blow, fresh.kind = k;
      crater_array_push(all, fresh);
    }
    series *cur = &all.data[all.count - 1];
    crater_array_push(cur->x, x);
    crater_array_push(cur->porosity, phi);
    crater_array_push(cur->coordination, z);
  }
  fclose(fp);
  if (!all.count) {
    crater_array_free(all);
    return 1;
  }
  char(*labels)[32] = crater_calloc(all.count, 32);
  int counts[4] = {0, 0, 0, 0};
  crater_plot_line *per_panel[4];
  for (int p = 0; p < 4; p++) per_panel[p] = crater_calloc(all.count, sizeof(crater_plot_line));
  for (size_t k = 0; k < all.count; k++) {
    series *sr = &all.data[k];
    if (sr->blow == 0) snprintf(labels[k], 32, "before tamping");
    else snprintf(labels[k], 32, "after blow %d", sr->blow);
    for (int measure = 0; measure < 2; measure++) {
      int panel = 2 * sr->kind + measure;
      crater_plot_line *ln = &per_panel[panel][counts[panel]++];
      ln->label = labels[k];
      ln->n = (int)sr->x.count;
      ln->x = sr->x.data;
      ln->y = measure ? sr->coordination.data : sr->porosity.data;
      ln->color = sr->blow;
      ln->markers = ln->n < 30;
    }
  }
  char titles[4][320];
  static const char *const what[4] = {"porosity under the hammer", "coordination under the hammer",
                                      "porosity across the bed", "coordination across the bed"};
  crater_plot_panel panels[4];
  for (int p = 0; p < 4; p++) {
    crater_plot_panel_init(&panels[p]);
    snprintf(titles[p], sizeof titles[p], "%s%s%s", what[p], title && title[0] ? ", " : "", title && title[0] ? title : "");
    panels[p].title = titles[p];
    panels[p].xlabel = p < 2 ? "Depth below the untamped surface (m)" : "Distance from the hammer axis (m)";
    panels[p].ylabel = p % 2 ? "Mean coordination number" : "Porosity";
    panels[p].xmin = 0;
    panels[p].legend = p == 0 ? 1 : 0;
    panels[p].nlines = counts[p];
    panels[p].lines = per_panel[p];
    if (!counts[p]) panels[p].note = "no bins";
  }
  crater_plot_figure fig = {1200, 900, 2, 4, panels};
  int rc = crater_plot_write(&fig, stem, err);
  for (size_t k = 0; k < all.count; k++) {
    crater_array_free(all.data[k].x);
    crater_array_free(all.data[k].porosity);
    crater_array_free(all.data[k].coordination);
  }
  crater_array_free(all);
  for (int p = 0; p < 4; p++) free(per_panel[p]);
  free(labels);
  return rc;
}

/* "LABEL: 3 blows from 10 m, 3,500 grains of 8 cm, breakage on": the run and its defining
 * values, from its scene.yaml (NULL: unreadable, the label alone) and its time series (the
 * grain count as tamping began, which a packing file sets). */
static void run_title(char *out, size_t n, const char *label, unsigned named, const crater_scene *scene,
                      const crater_table *series) {
  if (!scene) {
    snprintf(out, n, "%s", label ? label : "");
    return;
  }
  double grains = (double)scene->particles_count;
  int cp = column(series, "n_particles");
  if (cp >= 0 && series->nrows > 0) grains = crater_table_at(series, 0, cp);
  char count[32];
  long long g = (long long)llround(grains);
  if (g >= 1000) snprintf(count, sizeof count, "%lld,%03lld", g / 1000, g % 1000);
  else snprintf(count, sizeof count, "%lld", g);
  const int names_height = named & CRATER_PLOT_NAMES_HEIGHT, names_breakage = named & CRATER_PLOT_NAMES_BREAKAGE;
  char blows[96], height[48] = "";
  if (!names_height) snprintf(height, sizeof height, " from %g m", scene->tamping_drop_height);
  if (scene->tamping_blows > 0)
    snprintf(blows, sizeof blows, "%lld blow%s%s, ", (long long)scene->tamping_blows, scene->tamping_blows == 1 ? "" : "s",
             height);
  else
    blows[0] = 0;
  snprintf(out, n, "%s%s%s%s grains of %g cm%s%s%s", label && label[0] ? label : "", label && label[0] ? ": " : "", blows,
           count, 200.0 * scene->particles_radius, scene->particles_psd == PSD_UNIFORM ? " (graded)" : "",
           names_breakage ? "" : ", breakage ", names_breakage ? "" : scene->breakage_enabled ? "on" : "off");
}

int crater_plot_run_dir(const char *run_dir, const char *out_dir, const char *label, unsigned named, crater_error *err) {
  crater_table series, blows, psd;
  char path[4400];
  crater_run_path(path, sizeof path, run_dir, CRATER_RUN_TIMESERIES);
  if (crater_table_read(&series, path, err)) return -1;
  crater_run_path(path, sizeof path, run_dir, CRATER_RUN_BLOWS);
  if (crater_table_read(&blows, path, err)) return crater_table_free(&series), -1;
  crater_run_path(path, sizeof path, run_dir, CRATER_RUN_PSD);
  if (crater_table_read(&psd, path, err)) return crater_table_free(&series), crater_table_free(&blows), -1;
  /* solid lines for a run with breakage, dashed without, as in the study figures */
  crater_scene scene;
  crater_error scene_err = {0};
  crater_run_path(path, sizeof path, run_dir, CRATER_RUN_SCENE);
  int scene_read = crater_scene_load(&scene, path, &scene_err) == 0;
  int breakage = scene_read ? scene.breakage_enabled : 1;
  /* the figures' title: which run, and the values that make it what it is */
  char title[1024];
  run_title(title, sizeof title, label, named, scene_read ? &scene : NULL, &series);
  crater_plot_run run = {label, 0, breakage, &series, &blows, &psd};
  crater_br_fit fit;
  crater_br_fit_blows(&blows, &fit);
  int rc = crater_mkdir_p(out_dir, err);
  char stem[4400];
#define STEM(name) (snprintf(stem, sizeof stem, "%s/%s", out_dir, name), stem)
  if (!rc) rc = crater_plot_hammer_displacement(&run, 1, title, STEM("hammer_displacement"), err);
  if (!rc) rc = crater_plot_impact_stress(&run, 1, title, STEM("impact_stress"), err);
  if (!rc) rc = crater_plot_crater_depth(&run, 1, title, STEM("crater_depth"), err);
  if (!rc && crater_plot_psd(&run, title, STEM("psd"), err) < 0) rc = -1;
  if (!rc) rc = crater_plot_br(&run, 1, &fit, title, STEM("br"), err);
  crater_run_path(path, sizeof path, run_dir, CRATER_RUN_PROFILES);
  if (!rc && crater_plot_profiles(path, title, STEM("profiles"), err) < 0) rc = -1;
#undef STEM
  if (!rc) {
    crater_afile af;
    crater_study_path(path, sizeof path, out_dir, CRATER_STUDY_BR_FIT); /* the run's plots/ holds its own fit */
    rc = crater_afile_open(&af, path, err);
    if (!rc) {
      crater_br_fit_csv_header(af.fp);
      crater_br_fit_csv_row(af.fp, label, &fit);
      rc = crater_afile_commit(&af, err);
    }
  }
  crater_table_free(&series);
  crater_table_free(&blows);
  crater_table_free(&psd);
  return rc;
}
