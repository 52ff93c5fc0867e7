/* test_view_fixture: writes a synthetic run directory for crater view's tests and benchmark,
 * with the layout of `crater run` (docs/outputs.md) but made from crater_render_demo_snapshot, so it
 * is quick, deterministic and independent of the engine.
 *
 *   test_view_fixture DIR [--count N] [--steps K] [--first F] [--unfinished]
 *                     [--radius R] [--diameter D] [--depth H] [--total T]
 *
 * The bed is crater_render_demo_snapshot(N, R = 0.04, D = 1.6, H = 0: packed, seed 7): N grains
 * plus the fragments under the crater; --total T then drops intact grains from the top until
 * T particles are left. The paper's bed for benchmarks: --count 73318 --total 73318
 * --diameter 3.5 --depth 1.9.
 *
 * Writes steps F..F+K-1 (snapshots, the .pvd listing 0..F+K-1, blows.csv and timeseries.csv
 * up to the last step's time); --first F > 0 appends to a run written before, as a live run
 * grows. --unfinished leaves summary.json out and writes the CSV files as .partial. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "media/media.h"
#include "render/render.h"

#define STEP_DT 0.05
#define SERIES_DT 0.0005

static int write_text(const char *path, const char *text) {
  FILE *f = fopen(path, "wb");
  if (!f) return -1;
  fputs(text, f);
  return fclose(f);
}

/* the demo bed at step k: the same grains, the hammer lower and the numbers growing */
static double bed_radius = 0.04, bed_diameter = 1.6, bed_depth = 0.0;
static long long bed_total = 0; /* > 0: drop intact grains from the top down to this many particles */

static void trim_to_total(crater_snapshot *s, int64_t total) {
  int64_t keep = s->count;
  uint8_t *drop = calloc((size_t)s->count, 1);
  for (int64_t i = s->count - 1; i >= 0 && keep > total; i--)
    if (s->generation[i] == 0) drop[i] = 1, keep--;
  int64_t j = 0;
  for (int64_t i = 0; i < s->count; i++) {
    if (drop[i]) continue;
    s->id[j] = s->id[i];
    s->parent[j] = s->parent[i];
    s->generation[j] = s->generation[i];
    s->radius[j] = s->radius[i];
    s->stress[j] = s->stress[i];
    s->criticality[j] = s->criticality[i];
    for (int k = 0; k < 3; k++) {
      s->position[3 * j + k] = s->position[3 * i + k];
      s->velocity[3 * j + k] = s->velocity[3 * i + k];
      s->displacement[3 * j + k] = s->displacement[3 * i + k];
    }
    j++;
  }
  s->count = j;
  free(drop);
}

static void make_step(crater_snapshot *s, int64_t count, int k) {
  crater_render_demo_snapshot(s, count, bed_radius, bed_diameter, bed_depth, 7);
  if (bed_total > 0) trim_to_total(s, bed_total);
  s->step = 5 * k;
  s->time = STEP_DT * k;
  s->blow = 1 + k / 2;
  s->blows = 4;
  s->drop_height = 2.0;
  s->crater_depth = 0.02 * (k + 1);
  s->br = 0.001 * k;
  s->hammer_center[2] += 0.3 - 0.03 * k;
  /* fields that change from step to step */
  for (int64_t i = 0; i < s->count; i++) {
    s->stress[i] *= 1.0 + 0.25 * k;
    s->displacement[3 * i + 2] *= 1.0 + 0.5 * k;
  }
}

int main(int argc, char **argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: test_view_fixture DIR [--count N] [--steps K] [--first F] [--unfinished]\n");
    return 2;
  }
  const char *dir = argv[1];
  long long count = 1500;
  int steps = 3, first = 0, unfinished = 0;
  for (int i = 2; i < argc; i++) {
    if (!strcmp(argv[i], "--unfinished")) unfinished = 1;
    else if (i + 1 < argc && !strcmp(argv[i], "--count")) count = atoll(argv[++i]);
    else if (i + 1 < argc && !strcmp(argv[i], "--steps")) steps = atoi(argv[++i]);
    else if (i + 1 < argc && !strcmp(argv[i], "--first")) first = atoi(argv[++i]);
    else if (i + 1 < argc && !strcmp(argv[i], "--radius")) bed_radius = atof(argv[++i]);
    else if (i + 1 < argc && !strcmp(argv[i], "--diameter")) bed_diameter = atof(argv[++i]);
    else if (i + 1 < argc && !strcmp(argv[i], "--depth")) bed_depth = atof(argv[++i]);
    else if (i + 1 < argc && !strcmp(argv[i], "--total")) bed_total = atoll(argv[++i]);
    else {
      fprintf(stderr, "test_view_fixture: unknown option %s\n", argv[i]);
      return 2;
    }
  }
  crater_error err = {0};
  char path[4200];
  snprintf(path, sizeof path, "%s/snapshots", dir);
  if (crater_mkdir_p(path, &err) != 0) {
    fprintf(stderr, "test_view_fixture: %s\n", err.msg);
    return 1;
  }
  snprintf(path, sizeof path, "%s/scene.yaml", dir);
  write_text(path, "# synthetic run for crater view's tests (tests/test_view_fixture.c)\nname: view-fixture\n");
  int total = first + steps;
  for (int k = first; k < total; k++) {
    crater_snapshot s;
    make_step(&s, count, k);
    snprintf(path, sizeof path, "%s/snapshots/snapshot_%06d.vtp", dir, k);
    if (crater_vtp_write(path, &s, &err) != 0) {
      fprintf(stderr, "test_view_fixture: %s\n", err.msg);
      return 1;
    }
    crater_snapshot_free(&s);
  }
  char **names = malloc((size_t)total * sizeof *names);
  double *times = malloc((size_t)total * sizeof *times);
  for (int k = 0; k < total; k++) {
    names[k] = malloc(32);
    snprintf(names[k], 32, "snapshot_%06d.vtp", k);
    times[k] = STEP_DT * k;
  }
  snprintf(path, sizeof path, "%s/snapshots/snapshots.pvd", dir);
  if (crater_pvd_write(path, total, (const char *const *)names, times, &err) != 0) {
    fprintf(stderr, "test_view_fixture: %s\n", err.msg);
    return 1;
  }
  for (int k = 0; k < total; k++) free(names[k]);
  free(names);
  free(times);

  /* series: an impact every 2 steps */
  const char *suffix = unfinished ? ".partial" : "";
  snprintf(path, sizeof path, "%s/timeseries.csv%s", dir, suffix);
  FILE *f = fopen(path, "wb");
  fprintf(f, "t,blow,hammer_z,hammer_vz,crater_depth,hammer_stress,n_particles,n_fragments,kinetic_energy,"
             "energy_residual\n");
  double t_end = STEP_DT * (total - 1);
  for (int64_t i = 0; i * SERIES_DT <= t_end + 1e-12; i++) {
    double t = i * SERIES_DT, phase = fmod(t, 2 * STEP_DT);
    double stress = 2.0e6 * exp(-phase / 0.004) * (phase > 0.001 ? 1.0 : phase / 0.001);
    fprintf(f, "%.6g,%d,0.3,0,%.6g,%.6g,%lld,0,1,0\n", t, 1 + (int)(t / (2 * STEP_DT)), 0.01 * t / STEP_DT,
            stress, count);
  }
  fclose(f);
  snprintf(path, sizeof path, "%s/blows.csv%s", dir, suffix);
  f = fopen(path, "wb");
  fprintf(f, "blow,drop_height,crater_depth,crater_increment,peak_stress,n_broken,br\n");
  for (int b = 1; 2 * b <= total - 1; b++)
    fprintf(f, "%d,2,%.6g,%.6g,%.6g,%d,%.6g\n", b, 0.04 * b - 0.004 * b * b, 0.04 - 0.008 * b, 2.0e6, 10 * b,
            0.002 * b);
  fclose(f);
  if (!unfinished) {
    snprintf(path, sizeof path, "%s/summary.json", dir);
    write_text(path, "{\"synthetic\": true}\n");
  }
  return 0;
}
