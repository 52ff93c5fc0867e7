/* report.html: one page beside the study's files (images and movies are linked, not copied).
 *
 * The table of the paper's trends (docs/paper-study.md) is worked out from the numbers of this study
 * only, and says "not measurable" with the reason whenever the study cannot tell (one drop
 * height, breakage never on, nothing broke, too few blows). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "media/media.h"
#include "study/study_internal.h"
#include "util/util.h"

const char *study_num(char buf[32], double x, int digits) {
  if (!isfinite(x)) snprintf(buf, 32, "n/a");
  else snprintf(buf, 32, "%.*g", digits, x);
  return buf;
}

static void html_text(FILE *fp, const char *s) {
  for (; *s; s++) {
    if (*s == '<') fputs("&lt;", fp);
    else if (*s == '>') fputs("&gt;", fp);
    else if (*s == '&') fputs("&amp;", fp);
    else if (*s == '"') fputs("&quot;", fp);
    else fputc(*s, fp);
  }
}

/* ---------------------------------------------------------------- numbers of a run */

static double blow_value(const study_run *r, int row, const char *column) {
  int c = crater_table_column(&r->blows_table, column);
  if (c < 0 || row < 0 || row >= r->blows_table.nrows) return NAN;
  return crater_table_at(&r->blows_table, row, c);
}
static int nblows(const study_run *r) { return r->loaded ? (int)r->blows_table.nrows : 0; }
static double last_value(const study_run *r, const char *column) { return blow_value(r, nblows(r) - 1, column); }
static double max_value(const study_run *r, const char *column) {
  double m = NAN;
  for (int k = 0; k < nblows(r); k++) {
    double v = blow_value(r, k, column);
    if (isfinite(v) && !(v <= m)) m = v;
  }
  return m;
}
static double sum_value(const study_run *r, const char *column) {
  double s = 0;
  for (int k = 0; k < nblows(r); k++) {
    double v = blow_value(r, k, column);
    if (isfinite(v)) s += v;
  }
  return s;
}

/* the varied values other than drop height and breakage, so runs can be compared in pairs */
static int same_except(const study *st, const study_run *a, const study_run *b, int skip1, int skip2) {
  for (int k = 0; k < st->naxes; k++)
    if (k != skip1 && k != skip2 && strcmp(a->values[k], b->values[k])) return 0;
  return 1;
}

/* Whether the study varies the drop height over two values or more. */
static int heights_varied(const study *st) { return st->height_axis >= 0 && st->axes[st->height_axis].nvalues >= 2; }

/* Whether run i starts its series: no earlier run (with breakage on, when breakage_only) has
 * the same values but on axes skip1 and skip2. One series per such combination. */
static int starts_series(const study *st, int i, int skip1, int skip2, int breakage_only) {
  for (int j = 0; j < i; j++)
    if ((!breakage_only || st->runs[j].breakage) && same_except(st, &st->runs[j], &st->runs[i], skip1, skip2)) return 0;
  return 1;
}

typedef struct trend {
  const char *claim;
  char verdict[32];
  char detail[2048];
} trend;

static void verdict(trend *t, int yes, int total) {
  snprintf(t->verdict, sizeof t->verdict, "%s", total == 0 ? "not measurable" : yes == total ? "yes" : yes == 0 ? "no" : "partly");
}

static void append(char *out, size_t n, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static void append(char *out, size_t n, const char *fmt, ...) {
  size_t len = strlen(out);
  if (len + 1 >= n) return;
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(out + len, n - len, fmt, ap);
  va_end(ap);
}

/* crater depth grows with drop height: within each series that differs only in H */
static void trend_depth_height(const study *st, trend *t) {
  t->claim = "Crater depth grows with drop height";
  if (!heights_varied(st)) {
    verdict(t, 0, 0);
    snprintf(t->detail, sizeof t->detail, "only one drop height in this study");
    return;
  }
  int yes = 0, total = 0;
  for (int i = 0; i < st->nruns; i++) {
    const study_run *lead = &st->runs[i];
    if (!starts_series(st, i, st->height_axis, -1, 0)) continue;
    const study_run *lo = NULL, *hi = NULL;
    int monotone = 1, count = 0;
    double prev_h = -INFINITY, prev_d = -INFINITY;
    /* runs of the series in increasing H */
    for (;;) {
      const study_run *best = NULL;
      for (int j = 0; j < st->nruns; j++) {
        const study_run *r = &st->runs[j];
        if (!r->loaded || !nblows(r) || !same_except(st, r, lead, st->height_axis, -1)) continue;
        if (r->drop_height > prev_h && (!best || r->drop_height < best->drop_height)) best = r;
      }
      if (!best) break;
      double d = last_value(best, "crater_depth");
      if (count && !(d > prev_d)) monotone = 0;
      prev_h = best->drop_height, prev_d = d;
      if (!lo) lo = best;
      hi = best;
      count++;
    }
    if (count < 2) continue;
    total++;
    yes += monotone;
    char a[32], b[32], c[32], e[32];
    append(t->detail, sizeof t->detail, "%s%s: %s m at %s m, %s m at %s m after blow %d%s", t->detail[0] ? "; " : "",
           lead->breakage ? "breakage on" : "breakage off", study_num(a, last_value(lo, "crater_depth"), 3),
           study_num(b, lo->drop_height, 3), study_num(c, last_value(hi, "crater_depth"), 3),
           study_num(e, hi->drop_height, 3), nblows(hi), monotone ? "" : " (not monotonic)");
  }
  verdict(t, yes, total);
  if (!total) snprintf(t->detail, sizeof t->detail, "fewer than two finished runs per series");
}

static void trend_depth_blows(const study *st, trend *t, int increments) {
  t->claim = increments ? "Crater increments shrink from blow to blow" : "Crater depth grows with the number of blows";
  /* increments: judged on the overall trend (the last below the first), with how many runs
   * shrink at every single blow said beside it */
  int yes = 0, strict = 0, total = 0;
  const study_run *example = NULL;
  for (int i = 0; i < st->nruns; i++) {
    const study_run *r = &st->runs[i];
    int n = nblows(r);
    if (n < (increments ? 3 : 2)) continue;
    total++;
    int every = 1;
    for (int k = 1; k < n; k++) {
      if (increments) every &= blow_value(r, k, "crater_increment") < blow_value(r, k - 1, "crater_increment");
      else every &= blow_value(r, k, "crater_depth") > blow_value(r, k - 1, "crater_depth");
    }
    strict += every;
    yes += increments ? blow_value(r, n - 1, "crater_increment") < blow_value(r, 0, "crater_increment") : every;
    if (!example || (r->drop_height > example->drop_height)) example = r;
  }
  verdict(t, yes, total);
  if (!total) {
    snprintf(t->detail, sizeof t->detail, "needs at least %d blows per run", increments ? 3 : 2);
    return;
  }
  char a[32], b[32];
  int n = nblows(example);
  if (increments)
    snprintf(t->detail, sizeof t->detail,
             "the last increment is smaller than the first in %d of %d runs (smaller at every blow in %d); %s: %s m at "
             "blow 1, %s m at blow %d",
             yes, total, strict, example->pretty, study_num(a, blow_value(example, 0, "crater_increment"), 3),
             study_num(b, blow_value(example, n - 1, "crater_increment"), 3), n);
  else
    snprintf(t->detail, sizeof t->detail, "deeper after every blow in %d of %d runs; %s: %s m after blow 1, %s m after blow %d",
             yes, total, example->pretty, study_num(a, blow_value(example, 0, "crater_depth"), 3),
             study_num(b, blow_value(example, n - 1, "crater_depth"), 3), n);
}

static int any_broke(const study *st) {
  for (int i = 0; i < st->nruns; i++)
    if (st->runs[i].loaded && st->runs[i].breakage && (sum_value(&st->runs[i], "n_broken") > 0 || max_value(&st->runs[i], "br") > 0))
      return 1;
  return 0;
}

/* breakage vs none, in pairs that differ only in breakage.enabled */
static void trend_breakage_pairs(const study *st, trend *t, int stress) {
  t->claim = stress ? "Breakage raises the peak hammer stress" : "Breakage reduces the crater depth";
  if (st->breakage_axis < 0) {
    verdict(t, 0, 0);
    snprintf(t->detail, sizeof t->detail, "breakage.enabled is not varied: no runs to compare with and without breakage");
    return;
  }
  if (!any_broke(st)) {
    verdict(t, 0, 0);
    snprintf(t->detail, sizeof t->detail, "no particle broke in the breakage-on runs (n_broken = 0, Br = 0): the pairs are the same model");
    return;
  }
  int yes = 0, total = 0;
  for (int i = 0; i < st->nruns; i++) {
    const study_run *on = &st->runs[i];
    if (!on->loaded || !on->breakage || !nblows(on)) continue;
    for (int j = 0; j < st->nruns; j++) {
      const study_run *off = &st->runs[j];
      if (!off->loaded || off->breakage || !nblows(off) || !same_except(st, on, off, st->breakage_axis, -1)) continue;
      total++;
      char a[32], b[32];
      double von, voff;
      if (stress) {
        von = max_value(on, "peak_stress"), voff = max_value(off, "peak_stress");
        yes += von > voff;
        append(t->detail, sizeof t->detail, "%s%s: %s MPa with, %s MPa without", t->detail[0] ? "; " : "", on->group_pretty,
               study_num(a, 1e-6 * von, 3), study_num(b, 1e-6 * voff, 3));
      } else {
        von = last_value(on, "crater_depth"), voff = last_value(off, "crater_depth");
        yes += von < voff;
        append(t->detail, sizeof t->detail, "%s%s: %s m with, %s m without", t->detail[0] ? "; " : "", on->group_pretty,
               study_num(a, von, 3), study_num(b, voff, 3));
      }
    }
  }
  verdict(t, yes, total);
  if (stress && total) append(t->detail, sizeof t->detail, " (largest peak over the blows)");
  if (!stress && total) append(t->detail, sizeof t->detail, " (after the last blow)");
  if (!total) snprintf(t->detail, sizeof t->detail, "no finished pair of runs with and without breakage");
}

/* the crater's spread over the drop heights after the last blow, with and without breakage,
 * in each series that differs only in those two */
static void trend_spread(const study *st, trend *t) {
  t->claim = "Breakage narrows the crater depth's spread across drop heights";
  if (st->breakage_axis < 0 || !heights_varied(st)) {
    verdict(t, 0, 0);
    snprintf(t->detail, sizeof t->detail, "needs drop height and breakage.enabled both varied");
    return;
  }
  int yes = 0, total = 0;
  for (int i = 0; i < st->nruns; i++) {
    const study_run *lead = &st->runs[i];
    if (!starts_series(st, i, st->height_axis, st->breakage_axis, 0)) continue;
    /* the heights with both runs finished */
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY}, h_lo = INFINITY, h_hi = -INFINITY;
    int heights = 0;
    for (int j = 0; j < st->nruns; j++) {
      const study_run *on = &st->runs[j];
      if (!on->loaded || !on->breakage || !nblows(on) || !same_except(st, on, lead, st->height_axis, st->breakage_axis)) continue;
      for (int k = 0; k < st->nruns; k++) {
        const study_run *off = &st->runs[k];
        if (!off->loaded || off->breakage || !nblows(off) || off->drop_height != on->drop_height ||
            !same_except(st, off, lead, st->height_axis, st->breakage_axis))
          continue;
        const double d[2] = {last_value(on, "crater_depth"), last_value(off, "crater_depth")};
        for (int b = 0; b < 2; b++) lo[b] = fmin(lo[b], d[b]), hi[b] = fmax(hi[b], d[b]);
        h_lo = fmin(h_lo, on->drop_height), h_hi = fmax(h_hi, on->drop_height);
        heights++;
      }
    }
    if (heights < 2) continue;
    total++;
    yes += hi[0] - lo[0] < hi[1] - lo[1];
    char a[32], b[32], c[32], e[32];
    append(t->detail, sizeof t->detail, "%sover %d heights from %s to %s m, after the last blow: %s m with breakage, %s m without",
           t->detail[0] ? "; " : "", heights, study_num(c, h_lo, 3), study_num(e, h_hi, 3),
           study_num(a, hi[0] - lo[0], 3), study_num(b, hi[1] - lo[1], 3));
  }
  verdict(t, yes, total);
  if (!total) snprintf(t->detail, sizeof t->detail, "fewer than two drop heights with both runs finished");
}

/* The fragments' share of the mass in the last snapshot of run r: within the hammer's
 * radius of its axis (in[0]) and beyond twice it (out[0]); 0 when there is no snapshot. */
static int fragment_shares(const study *st, const study_run *r, double *in, double *out, double *radius) {
  char dir[4096 + 1100], path[4096 + 1200];
  snprintf(dir, sizeof dir, "%s/%s", st->dir, r->label);
  char *index = crater_read_file(crater_run_path(path, sizeof path, dir, CRATER_RUN_SNAPSHOT_INDEX), NULL);
  int64_t *steps = NULL;
  double *times = NULL;
  int64_t n = index ? crater_pvd_parse_snapshots(index, &steps, &times) : 0;
  free(index);
  crater_snapshot s;
  crater_error err = {0};
  int ok = n > 0 && crater_vtp_read(crater_run_snapshot_path(path, sizeof path, dir, steps[n - 1]), &s, &err) == 0;
  free(steps), free(times);
  if (!ok) return 0;
  const double R = 0.5 * s.hammer_diameter;
  double mass[2][2] = {{0, 0}, {0, 0}}; /* [inside, beyond][all, fragments]; the grains share one density */
  for (int64_t i = 0; i < s.count; i++) {
    const double dx = s.position[3 * i] - s.hammer_axis_xy[0], dy = s.position[3 * i + 1] - s.hammer_axis_xy[1];
    const double d = sqrt(dx * dx + dy * dy), m = s.radius[i] * s.radius[i] * s.radius[i];
    const int where = d < R ? 0 : d > 2.0 * R ? 1 : -1;
    if (where < 0) continue;
    mass[where][0] += m;
    if (s.generation[i] > 0) mass[where][1] += m;
  }
  crater_snapshot_free(&s);
  *in = mass[0][0] > 0 ? mass[0][1] / mass[0][0] : 0.0;
  *out = mass[1][0] > 0 ? mass[1][1] / mass[1][0] : 0.0;
  *radius = R;
  return 1;
}

/* concentrated: the fragments' share of the mass under the hammer's footprint at least ten
 * times their share beyond twice its radius, in the last snapshot of each breakage run */
static void trend_concentration(const study *st, trend *t) {
  t->claim = "Breakage concentrates under the impact point";
  if (!any_broke(st)) {
    verdict(t, 0, 0);
    snprintf(t->detail, sizeof t->detail, "no particle broke%s",
             st->breakage_axis < 0 && st->nruns && !st->runs[0].breakage ? " (breakage off)" : "");
    return;
  }
  int yes = 0, total = 0;
  double radius = 0.0;
  for (int i = 0; i < st->nruns; i++) {
    const study_run *r = &st->runs[i];
    double in, out;
    if (!r->loaded || !r->breakage || !fragment_shares(st, r, &in, &out, &radius)) continue;
    total++;
    yes += in > 0.0 && in >= 10.0 * out;
    char a[32], b[32];
    append(t->detail, sizeof t->detail, "%s%s: %s %% under, %s %% beyond", t->detail[0] ? "; " : "", r->group_pretty,
           study_num(a, 100.0 * in, 3), study_num(b, 100.0 * out, 2));
  }
  verdict(t, yes, total);
  char a[32], b[32];
  if (total)
    append(t->detail, sizeof t->detail,
           " (the fragments' share of the mass in each breakage run's last snapshot, under the hammer's footprint: within "
           "%s m of its axis; beyond: farther than %s m; concentrated when under is at least ten times beyond)",
           study_num(a, radius, 3), study_num(b, 2.0 * radius, 3));
  else
    snprintf(t->detail, sizeof t->detail, "no breakage run left a snapshot (output.snapshots off)");
}

static void trend_br_height(const study *st, trend *t) {
  t->claim = "Br grows with drop height";
  int on_runs = 0;
  for (int i = 0; i < st->nruns; i++) on_runs += st->runs[i].loaded && st->runs[i].breakage;
  if (!on_runs) {
    verdict(t, 0, 0);
    snprintf(t->detail, sizeof t->detail, "breakage off in every run");
    return;
  }
  if (!any_broke(st)) {
    verdict(t, 0, 0);
    snprintf(t->detail, sizeof t->detail, "Br = 0 in every run: nothing broke");
    return;
  }
  if (!heights_varied(st)) {
    verdict(t, 0, 0);
    snprintf(t->detail, sizeof t->detail, "only one drop height in this study");
    return;
  }
  int yes = 0, total = 0;
  for (int i = 0; i < st->nruns; i++) {
    const study_run *lead = &st->runs[i];
    if (!lead->breakage) continue;
    if (!starts_series(st, i, st->height_axis, -1, 1)) continue;
    const study_run *lo = NULL, *hi = NULL;
    int monotone = 1, count = 0;
    double prev_h = -INFINITY, prev_br = -INFINITY;
    for (;;) {
      const study_run *best = NULL;
      for (int j = 0; j < st->nruns; j++) {
        const study_run *r = &st->runs[j];
        if (!r->loaded || !r->breakage || !nblows(r) || !same_except(st, r, lead, st->height_axis, -1)) continue;
        if (r->drop_height > prev_h && (!best || r->drop_height < best->drop_height)) best = r;
      }
      if (!best) break;
      double br = last_value(best, "br");
      if (count && !(br > prev_br)) monotone = 0;
      prev_h = best->drop_height, prev_br = br;
      if (!lo) lo = best;
      hi = best;
      count++;
    }
    if (count < 2) continue;
    total++;
    yes += monotone;
    char a[32], b[32], c[32], d[32];
    append(t->detail, sizeof t->detail, "%sBr = %s at %s m, %s at %s m after blow %d%s", t->detail[0] ? "; " : "",
           study_num(a, last_value(lo, "br"), 3), study_num(b, lo->drop_height, 3), study_num(c, last_value(hi, "br"), 3),
           study_num(d, hi->drop_height, 3), nblows(hi), monotone ? "" : " (not monotonic)");
  }
  verdict(t, yes, total);
  if (!total) snprintf(t->detail, sizeof t->detail, "fewer than two finished breakage runs per series");
}

static void trend_br_log(const study *st, trend *t) {
  t->claim = "Br grows roughly logarithmically with the number of blows";
  if (!any_broke(st)) {
    verdict(t, 0, 0);
    snprintf(t->detail, sizeof t->detail, "%s", st->nruns && st->breakage_axis < 0 && !st->runs[0].breakage ? "breakage off" : "Br = 0 in every run: nothing broke");
    return;
  }
  int yes = 0, total = 0;
  double r2_lo = INFINITY, r2_hi = -INFINITY;
  for (int i = 0; i < st->nruns; i++) {
    const study_run *r = &st->runs[i];
    if (!r->loaded || !r->breakage || r->fit.constant || r->fit.n < 3 || !isfinite(r->fit.r2)) continue;
    total++;
    yes += r->fit.r2 >= 0.9 && r->fit.b > 0;
    if (r->fit.r2 < r2_lo) r2_lo = r->fit.r2;
    if (r->fit.r2 > r2_hi) r2_hi = r->fit.r2;
  }
  verdict(t, yes, total);
  char a[32], b[32];
  if (total)
    snprintf(t->detail, sizeof t->detail, "Br = a + b ln N with b > 0 and R² ≥ 0.9 in %d of %d runs (R² from %s to %s; br_fit.csv)",
             yes, total, study_num(a, r2_lo, 3), study_num(b, r2_hi, 3));
  else
    snprintf(t->detail, sizeof t->detail, "needs at least 3 blows with breakage to judge a fit");
}

/* ---------------------------------------------------------------- the page */

static void figure(FILE *fp, const char *stem, const char *caption, int wide) {
  fprintf(fp, "<figure%s><a", wide ? " class=\"wide\"" : "");
  fprintf(fp, " href=\"%s.svg\"><img src=\"%s.png\" alt=\"", stem, stem);
  html_text(fp, caption);
  fprintf(fp, "\" loading=\"lazy\"></a><figcaption>");
  html_text(fp, caption);
  fprintf(fp, " (<a href=\"%s.svg\">SVG</a>)</figcaption></figure>\n", stem);
}

/* the page's head, title and what the study varies */
static void write_head(FILE *fp, const study *st) {
  fprintf(fp, "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>crater study: ");
  html_text(fp, st->name);
  fprintf(fp, "</title>\n<style>\n"
              "body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222;background:#fff}\n"
              "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:.3em .6em;text-align:left;vertical-align:top}\n"
              "th{background:#eee}td.num{text-align:right;font-variant-numeric:tabular-nums}\n"
              "figure{display:inline-block;margin:.5em;width:47%%;vertical-align:top}figure.wide{width:97%%}\n"
              "figure img{width:100%%;border:1px solid #ddd}figcaption{font-size:90%%}\n"
              "img.frame{max-width:240px}pre{background:#f6f6f6;padding:1em;overflow:auto;max-height:30em}\n"
              ".yes{color:#060;font-weight:bold}.no{color:#a00;font-weight:bold}.partly{color:#a60;font-weight:bold}.nm{color:#666}\n"
              "</style></head><body>\n");
  fprintf(fp, "<h1>crater study: ");
  html_text(fp, st->name);
  fprintf(fp, "</h1>\n<p>%d runs: every combination of ", st->nruns);
  for (int k = 0; k < st->naxes; k++) {
    fprintf(fp, "%s<code>", k ? (k == st->naxes - 1 ? " and " : ", ") : "");
    html_text(fp, st->axes[k].key);
    fprintf(fp, "</code> = ");
    for (int v = 0; v < st->axes[k].nvalues; v++) {
      fprintf(fp, "%s", v ? ", " : "");
      html_text(fp, st->axes[k].values[v]);
    }
  }
  const char *table = crater_study_file_name(CRATER_STUDY_TABLE), *fits = crater_study_file_name(CRATER_STUDY_BR_FIT),
             *base = crater_study_file_name(CRATER_STUDY_BASE);
  fprintf(fp, ", all from one settled bed. Numbers: <a href=\"%s\">%s</a> (every blow of every run), "
              "<a href=\"%s\">%s</a>; the scene: <a href=\"%s\">%s</a>.</p>\n", table, table, fits, fits, base, base);
  if (st->opt->command_line) {
    fprintf(fp, "<p>Made with: <code>");
    html_text(fp, st->opt->command_line);
    fprintf(fp, "</code></p>\n");
  }
}

/* the paper's trends, each with its verdict from this study's numbers */
static void write_trends(FILE *fp, const study *st) {
  enum { TRENDS = 9 };
  trend trends[TRENDS];
  memset(trends, 0, sizeof trends);
  trend_depth_height(st, &trends[0]);
  trend_depth_blows(st, &trends[1], 0);
  trend_depth_blows(st, &trends[2], 1);
  trend_breakage_pairs(st, &trends[3], 0);
  trend_spread(st, &trends[4]);
  trend_breakage_pairs(st, &trends[5], 1);
  trend_concentration(st, &trends[6]);
  trend_br_height(st, &trends[7]);
  trend_br_log(st, &trends[8]);
  fprintf(fp, "<h2>The paper's trends, from this study's numbers</h2>\n<table><tr><th>Trend</th><th>Reproduced?</th><th>Evidence</th></tr>\n");
  for (int k = 0; k < TRENDS; k++) {
    const char *cls = !strcmp(trends[k].verdict, "yes") ? "yes" : !strcmp(trends[k].verdict, "no") ? "no" : !strcmp(trends[k].verdict, "partly") ? "partly" : "nm";
    fprintf(fp, "<tr><td>%s</td><td class=\"%s\">%s</td><td>", trends[k].claim, cls, trends[k].verdict);
    html_text(fp, trends[k].detail);
    fprintf(fp, "</td></tr>\n");
  }
  fprintf(fp, "</table>\n");
}

static void write_figures(FILE *fp, const study *st) {
  fprintf(fp, "<h2>Figures</h2>\n");
  figure(fp, "plots/hammer_displacement", "Hammer displacement vs time, all blows (paper Fig 5); dashed: breakage off", 0);
  figure(fp, "plots/crater_depth", "Crater depth vs blow number (paper Fig 7); dashed: breakage off", 0);
  figure(fp, "plots/peak_stress",
         "Peak impact stress vs drop height, the largest over each run's blows (paper Fig 8); dashed: breakage off", 0);
  for (int g = 0; g < st->ngroups; g++) {
    const study_run *first = NULL;
    for (int i = 0; i < st->nruns && !first; i++)
      if (st->runs[i].group == g) first = &st->runs[i];
    int loaded = 0;
    for (int i = 0; i < st->nruns; i++) loaded |= st->runs[i].group == g && st->runs[i].loaded;
    if (!loaded) continue;
    char stem[64], caption[700];
    snprintf(stem, sizeof stem, "plots/impact_stress_%d", g);
    snprintf(caption, sizeof caption, "Impact stress vs time for each blow, %s, with and without breakage (paper Fig 6)",
             first->group_pretty);
    figure(fp, stem, caption, first->blows > 2);
    if (st->ngroups > 1) { /* as gather.c draws them: one per group when there are several */
      snprintf(stem, sizeof stem, "plots/hammer_displacement_%d", g);
      snprintf(caption, sizeof caption, "Hammer displacement vs time, %s; dashed: breakage off (paper Fig 5)",
               first->group_pretty);
      figure(fp, stem, caption, 0);
    }
  }
  figure(fp, "plots/br", "Relative breakage Br vs blow number with fitted Br = a + b ln N (paper Fig 10)", 0);
  int psd_shown = 0;
  for (int i = 0; i < st->nruns; i++) {
    const study_run *r = &st->runs[i];
    if (!r->loaded || r->psd.nrows == 0) continue;
    char stem[1200], caption[700];
    snprintf(stem, sizeof stem, "plots/%s/psd", r->label);
    snprintf(caption, sizeof caption, "PSD in the measurement region after each blow, %s (paper Fig 9)", r->pretty);
    figure(fp, stem, caption, 0);
    psd_shown++;
  }
  if (!psd_shown) fprintf(fp, "<p>No PSD figure (paper Fig 9): psd.csv has no rows in any run.</p>\n");
}

static void write_fits(FILE *fp, const study *st) {
  char a[32], b[32], c[32], d[32];
  fprintf(fp, "<h2>Br = a + b ln N</h2>\n<table><tr><th>Run</th><th>a</th><th>b</th><th>R²</th><th>blows</th><th>Br after the last blow</th><th>note</th></tr>\n");
  for (int i = 0; i < st->nruns; i++) {
    const study_run *r = &st->runs[i];
    if (!r->loaded) continue;
    const crater_br_fit *f = &r->fit;
    fprintf(fp, "<tr><td>");
    html_text(fp, r->pretty);
    fprintf(fp, "</td><td class=\"num\">%s</td><td class=\"num\">%s</td><td class=\"num\">%s</td><td class=\"num\">%d</td><td class=\"num\">%s</td><td>%s</td></tr>\n",
            study_num(a, f->a, 4), study_num(b, f->b, 4), study_num(c, f->r2, 4), f->n, study_num(d, f->br_last, 4),
            !r->breakage ? "breakage off" : f->constant ? "Br constant: no breakage measured" : f->n < 3 ? "fewer than 3 blows" : "");
  }
  fprintf(fp, "</table>\n");
}

/* one row of the runs' table: its figures, a frame, its files, or where its log is */
static void write_run_row(FILE *fp, const study_run *r) {
  char a[32], b[32], c[32];
  const char *status = r->loaded ? (r->result == RESULT_SKIPPED ? "finished earlier" : "finished")
                                 : r->result == RESULT_FAILED ? "FAILED" : "not finished";
  fprintf(fp, "<tr><td>");
  html_text(fp, r->pretty);
  fprintf(fp, "<br><small><code>");
  html_text(fp, r->label);
  fprintf(fp, "</code></small></td><td>%s%s</td>", status,
          r->loaded && r->summary.present && !r->summary.settle_met ? "<br><strong>bed not settled</strong>" : "");
  if (r->loaded) {
    const study_summary *s = &r->summary;
    fprintf(fp, "<td class=\"num\">%d</td><td class=\"num\">%s</td><td class=\"num\">%s</td><td class=\"num\">%s</td>", nblows(r),
            study_num(a, last_value(r, "crater_depth"), 4), study_num(b, 1e-6 * max_value(r, "peak_stress"), 4),
            study_num(c, last_value(r, "br"), 4));
    fprintf(fp, "<td class=\"num\">%s</td>", study_num(a, s->particles, 8));
    char w1[32], w2[32], w3[32], w4[32];
    fprintf(fp, "<td class=\"num\">%s / %s / %s / %s%s</td><td class=\"num\">%s</td><td class=\"num\">%s</td>",
            study_num(w1, s->wall_settle, 3), study_num(w2, s->wall_run, 3), study_num(w3, s->wall_movie, 3),
            study_num(w4, s->wall_total, 3), s->bed_reused ? " (bed reused)" : "", study_num(b, s->particle_steps_per_s, 3),
            study_num(c, s->threads, 3));
    fprintf(fp, "<td>");
    if (r->frame[0]) {
      fprintf(fp, "<a href=\"");
      html_text(fp, r->label);
      fprintf(fp, "/%s\"><img class=\"frame\" src=\"", r->frame);
      html_text(fp, r->label);
      fprintf(fp, "/%s\" alt=\"a frame of the run\" loading=\"lazy\"></a>", r->frame);
    } else {
      fprintf(fp, "no frames (--no-render or output.frames off)");
    }
    fprintf(fp, "</td><td>");
    if (r->has_movie) {
      fprintf(fp, "<a href=\"");
      html_text(fp, r->label);
      fprintf(fp, "/%s\">%s</a><br>", crater_run_file_name(CRATER_RUN_MOVIE), crater_run_file_name(CRATER_RUN_MOVIE));
    }
    static const crater_run_file links[] = {CRATER_RUN_BLOWS, CRATER_RUN_TIMESERIES, CRATER_RUN_PSD, CRATER_RUN_SUMMARY,
                                            CRATER_RUN_SCENE};
    for (size_t k = 0; k < sizeof links / sizeof links[0]; k++) {
      fprintf(fp, "<a href=\"");
      html_text(fp, r->label);
      fprintf(fp, "/%s\">%s</a> ", crater_run_file_name(links[k]), crater_run_file_name(links[k]));
    }
    fprintf(fp, "<br>plots: ");
    static const char *const plots[] = {"hammer_displacement", "impact_stress", "crater_depth", "br"};
    for (size_t k = 0; k < sizeof plots / sizeof plots[0]; k++) {
      fprintf(fp, "<a href=\"plots/");
      html_text(fp, r->label);
      fprintf(fp, "/%s.png\">%s</a> ", plots[k], plots[k]);
    }
    if (r->psd.nrows) {
      fprintf(fp, "<a href=\"plots/");
      html_text(fp, r->label);
      fprintf(fp, "/psd.png\">psd</a>");
    }
    fprintf(fp, "</td>");
  } else {
    fprintf(fp, "<td colspan=\"10\">see <a href=\"logs/");
    html_text(fp, r->label);
    fprintf(fp, ".log\">its log</a></td>");
  }
  fprintf(fp, "</tr>\n");
}

static void write_runs(FILE *fp, const study *st) {
  fprintf(fp, "<h2>Runs</h2>\n");
  /* a bed that ran out of settle.max_time before it reached settle.ratio is used as it is;
   * the report says so above the table, where it cannot be missed */
  for (int i = 0; i < st->nruns; i++) {
    const study_run *r = &st->runs[i];
    if (!r->loaded || !r->summary.present || r->summary.settle_met) continue;
    char a1[32], a2[32];
    fprintf(fp, "<p class=\"warning\"><strong>Warning:</strong> the bed of ");
    html_text(fp, r->pretty);
    fprintf(fp, " did not settle: unbalanced/contact force %s, above settle.ratio %s (settle.max_time ran out). "
                "Its results come from a bed that was still moving.</p>\n",
            study_num(a1, r->summary.settle_ratio_reached, 3), study_num(a2, r->summary.settle_ratio, 3));
  }
  fprintf(fp, "<table><table><tr><th>Run</th><th>Status</th><th>Blows</th><th>Crater depth (m)</th><th>Peak stress (MPa)</th>"
              "<th>Br</th><th>Particles</th><th>Wall time (s): settle / run / movie / total</th><th>Particle-steps/s</th>"
              "<th>Threads</th><th>Frame</th><th>Files</th></tr>\n");
  for (int i = 0; i < st->nruns; i++) write_run_row(fp, &st->runs[i]);
  fprintf(fp, "</table>\n");
}

static void write_scene(FILE *fp, const study *st) {
  fprintf(fp, "<h2>Scene</h2>\n<p>The resolved scene every run starts from, before the varied keys are set:</p>\n<pre>");
  html_text(fp, st->base_yaml);
  fprintf(fp, "</pre>\n<p><small>Written by crater study. Wall times and rates are of the machine that ran each run.</small></p>\n</body></html>\n");
}

int study_write_report(const study *st, crater_error *err) {
  char path[4400];
  crater_study_path(path, sizeof path, st->dir, CRATER_STUDY_REPORT);
  crater_afile af;
  if (crater_afile_open(&af, path, err)) return -1;
  write_head(af.fp, st);
  write_trends(af.fp, st);
  write_figures(af.fp, st);
  write_fits(af.fp, st);
  write_runs(af.fp, st);
  write_scene(af.fp, st);
  return crater_afile_commit(&af, err);
}
