#define _POSIX_C_SOURCE 200809L
/* crater bench: the engine's speed on a standard settled bed. By default the bed of the
 * LAMMPS decks in tests/bench/lammps: 20,000 spheres r = 0.04 m, density 2600, in a cylinder
 * of radius 0.875 m (scaled with sqrt(N / 20000) to keep the bed's height), kn = ks = 5e6 N/m
 * between particles (a linear spring, R_h = 1, as in the deck) and 1e8 N/m at the walls,
 * friction 0.5, dt = 5e-5 s. The bed is settled once and cached; then a fixed number of
 * steps is timed. */
#include <math.h>
#include <omp.h>
#include <sys/resource.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/bench_bed.h"
#include "app/cli.h"
#include "app/commands.h"
#include "engine/engine.h"
#include "scene/scene.h"
#include "sim/model.h"

static void usage(FILE *out) {
  fprintf(out,
          "usage: crater bench [--particles N] [--steps S] [--relax R] [--threads N]\n"
          "                    [--packing FILE.csv] [--cache DIR] [--set KEY=VALUE]... [--quiet]\n"
          "                    [--write-bed FILE]\n\n"
          "Times the engine on a standard settled bed and prints particle-steps per second and\n"
          "the peak resident memory. The last line of the output is one JSON object.\n\n"
          "The default bed (20,000 spheres) ships settled inside crater, so the first bench\n"
          "times at once; any other bed is settled once (minutes to hours: about 4 s of\n"
          "simulated time) and kept in the cache.\n\n"
          "  --particles N   spheres in the bed (default 20000; the cylinder radius scales as\n"
          "                  0.875 m * sqrt(N / 20000) to keep the bed's height)\n"
          "  --steps S       timed steps (default 2000)\n"
          "  --relax R       untimed steps before timing, to warm up and rebuild contact\n"
          "                  history (default 500)\n"
          "  --threads N     OpenMP threads (default: all cores)\n"
          "  --packing FILE  start from this packing (CSV x,y,z,r) instead of settling one, for\n"
          "                  side-by-side runs on the identical bed (tests/bench/compare_lammps.sh)\n"
          "  --cache DIR     where settled beds are kept (default out/bench)\n"
          "  --set K=V       override a scene key of the benchmark bed\n"
          "  --write-bed FILE  settle the bed (or take it from the cache, never the shipped\n"
          "                  one) and write it in the shipped form: how src/app/bench_bed.bin\n"
          "                  is made\n"
          "  --quiet         no progress line\n");
}

/* The bench's bed from a packing (a --packing file, or the shipped bed), which it frees. */
static int bed_of_packing(crater_state *state, const crater_model *model, crater_packing *packing, crater_error *err) {
  crater_grains grains = crater_grains_of_packing(packing);
  int rc = crater_bed_from_grains(state, model, &grains, err);
  crater_packing_free(packing);
  return rc;
}

static void settle_progress(void *user, const crater_state *s, double ratio) {
  cli_progress_print(user, "settling bench bed: t = %.3f s, unbalanced/contact force %.2e", s->time, ratio);
}

/* The process's peak resident size so far, bytes: Linux's VmHWM, which starts afresh at exec.
 * getrusage's ru_maxrss does not: it keeps the peak of the process before the exec, so a
 * bench started by a large parent (a Python test that had read the shipped bed) reported
 * the parent's size as its own startup and peak. */
static double peak_resident_bytes(void) {
  FILE *fp = fopen("/proc/self/status", "r");
  char line[256];
  double kib = -1.0;
  while (fp && fgets(line, sizeof line, fp))
    if (strncmp(line, "VmHWM:", 6) == 0) kib = strtod(line + 6, NULL);
  if (fp) fclose(fp);
  if (kib < 0.0) { /* no /proc: the rusage figure, with the caveat above */
    struct rusage usage;
    getrusage(RUSAGE_SELF, &usage);
    kib = (double)usage.ru_maxrss;
  }
  return 1024.0 * kib;
}

int cmd_bench(int argc, char **argv) {
  int64_t particles = 20000, steps = 2000, relax = 500, threads = 0;
  const char *packing_path = NULL, *cache = "out/bench", *write_bed = NULL;
  const char *sets[64];
  int nsets = 0, quiet = 0;
  crater_error err = {0};
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i], *v;
    const char *assignment;
    int r = crater_scene_arg_set(argc, argv, &i, &assignment, &err);
    if (r < 0) return fprintf(stderr, "crater bench: %s\n", err.msg), 2;
    if (r > 0) {
      if (nsets == 64) return fprintf(stderr, "crater bench: too many --set\n"), 2;
      sets[nsets++] = assignment;
      continue;
    }
    if (!strcmp(a, "--help") || !strcmp(a, "-h")) return usage(stdout), 0;
    if (!strcmp(a, "--quiet")) { quiet = 1; continue; }
    if (!strcmp(a, "--particles") || !strcmp(a, "--steps") || !strcmp(a, "--relax") || !strcmp(a, "--threads") ||
        !strcmp(a, "--packing") || !strcmp(a, "--cache") || !strcmp(a, "--write-bed")) {
      if (!(v = cli_value("bench", argc, argv, &i))) return 2;
      if (!strcmp(a, "--particles") && cli_int("bench", a, v, 1, 100000000, &particles)) return 2;
      if (!strcmp(a, "--steps") && cli_int("bench", a, v, 1, 1000000000, &steps)) return 2;
      if (!strcmp(a, "--relax") && cli_int("bench", a, v, 0, 1000000000, &relax)) return 2;
      if (!strcmp(a, "--threads") && cli_int("bench", a, v, 0, 4096, &threads)) return 2;
      if (!strcmp(a, "--packing")) packing_path = v;
      if (!strcmp(a, "--cache")) cache = v;
      if (!strcmp(a, "--write-bed")) write_bed = v;
      continue;
    }
    fprintf(stderr, "crater bench: unknown option '%s' (crater bench --help)\n", a);
    return 2;
  }
  if (write_bed && packing_path) return fprintf(stderr, "crater bench: --write-bed writes a settled bed, not a --packing\n"), 2;
  cli_set_threads(threads);
  /* the memory of the program before the bed: libraries and tables */
  const double startup_rss = peak_resident_bytes();
  int nthreads = omp_get_max_threads();

  /* the benchmark bed as a scene, so --set can change any of it */
  crater_scene scene;
  crater_scene_defaults(&scene);
  snprintf(scene.name, sizeof scene.name, "bench");
  scene.particles_count = particles;
  scene.particles_rh = 1.0;
  scene.container_diameter = 2.0 * 0.875 * sqrt((double)particles / 20000.0);
  scene.container_height = 8.0;
  /* grains start spread over the 8 m column and need about 4 s to land and come to rest:
   * settle to the ratio (the deck's 42,000 steps of 5e-5 s left a falling cloud here, 0.77
   * contacts per grain), at most 10 s */
  scene.settle_max_time = 10.0;
  scene.settle_ratio = 1e-3;
  for (int k = 0; k < nsets; k++)
    if (crater_scene_set(&scene, sets[k], &err)) return fprintf(stderr, "crater bench: %s\n", err.msg), 2;
  crater_model model;
  crater_model_from_scene(&model, &scene);
  model.skin = 0.008; /* the deck's neighbour skin */
  const double dt = 5e-5;

  crater_state state;
  crater_state_init(&state);
  const char *bed = "packing"; /* where the bed came from: packing, cached, shipped or settled */
  cli_progress progress;
  cli_progress_init(&progress, quiet);
  if (packing_path) {
    crater_packing packing;
    if (crater_packing_read_csv(&packing, packing_path, &err) || bed_of_packing(&state, &model, &packing, &err))
      return fprintf(stderr, "crater bench: %s\n", err.msg), 2;
  } else {
    /* the cache key: the bed-defining scene keys and the bench's own constants */
    char *scene_key = crater_scene_bed_key(&scene);
    size_t key_len = strlen(scene_key) + 128;
    char *key = crater_alloc(key_len);
    snprintf(key, key_len, "%sbench.skin: %g\nbench.dt: %g\n", scene_key, model.skin, dt);
    free(scene_key);
    uint64_t key_hash = crater_fnv64(CRATER_FNV64_BASIS, key, strlen(key));
    char path[4096];
    snprintf(path, sizeof path, "%s/bed-%lld.state", cache, (long long)particles);
    char *tag = NULL;
    crater_packing shipped;
    crater_error ship_err = {0};
    if (crater_file_exists(path) && crater_state_load(&state, &model, path, &tag, NULL, NULL, &err) == 0 &&
        tag && !strcmp(tag, key)) {
      bed = "cached";
      if (!quiet) fprintf(stderr, "crater bench: reusing the settled bed %s\n", path);
    } else if (!write_bed && !bench_bed_read(crater_bench_bed, crater_bench_bed_size, key_hash, &shipped, &ship_err)) {
      crater_state_free(&state);
      crater_state_init(&state);
      if (bed_of_packing(&state, &model, &shipped, &err)) return fprintf(stderr, "crater bench: %s\n", err.msg), 1;
      bed = "shipped";
      if (!quiet) fprintf(stderr, "crater bench: the settled bed shipped with crater (%lld spheres)\n", (long long)particles);
    } else {
      crater_state_free(&state);
      crater_state_init(&state);
      crater_lattice lattice;
      crater_lattice_from_scene(&lattice, &scene);
      if (crater_bed_generate(&state, &model, &lattice, &err)) return fprintf(stderr, "crater bench: %s\n", err.msg), 2;
      state.dt = dt;
      double t0 = crater_wall_seconds();
      double ratio = crater_bed_settle(&state, &model, scene.settle_ratio, scene.settle_max_time, settle_progress, &progress);
      cli_progress_done(&progress);
      if (!quiet)
        fprintf(stderr, "crater bench: settled %lld spheres in %.1f s of wall time (ratio %.2e); saved %s\n",
                (long long)particles, crater_wall_seconds() - t0, ratio, path);
      if (crater_mkdir_p(cache, &err) || crater_state_save(&state, path, key, NULL, 0, &err))
        fprintf(stderr, "crater bench: warning: %s\n", err.msg);
      bed = "settled";
    }
    free(tag);
    free(key);
    if (write_bed) {
      if (bench_bed_write(&state, key_hash, write_bed, &err)) return fprintf(stderr, "crater bench: %s\n", err.msg), 1;
      if (!quiet) fprintf(stderr, "crater bench: wrote the bed to %s\n", write_bed);
    }
  }
  state.dt = dt; /* the deck's step, whatever the bed's stable step */

  for (int64_t s = 0; s < relax; s++) crater_step(&state, &model);
  memset(&state.profile, 0, sizeof state.profile);
  double t0 = crater_wall_seconds();
  for (int64_t s = 0; s < steps; s++) crater_step(&state, &model);
  double seconds = crater_wall_seconds() - t0;
  crater_contact_stats stats;
  crater_contact_stats_compute(&state, &model, &stats);
  double rate = (double)state.particles.count * (double)steps / seconds;
  const crater_profile *pf = &state.profile;
  const double peak_rss = peak_resident_bytes();
  const double per_particle = (peak_rss - startup_rss) / (double)state.particles.count;
  printf("crater bench: %lld particles, %lld steps, %d threads: %.3f s, %.4g particle-steps/s, "
         "%.2f contacts per particle\n",
         (long long)state.particles.count, (long long)steps, nthreads, seconds, rate, stats.contacts_per_particle);
  printf("  time in stages: neighbour %.1f %%, pair forces %.1f %%, integrate %.1f %% (%lld rebuilds)\n",
         100 * pf->neighbor / pf->total, 100 * pf->pairs / pf->total, 100 * pf->integrate / pf->total,
         (long long)pf->rebuilds);
  printf("  peak resident memory %.1f MiB: %.1f MiB at start, then %.0f bytes per particle (bed: %s)\n",
         peak_rss / 1048576.0, startup_rss / 1048576.0, per_particle, bed);
  printf("{\"particles\": %lld, \"steps\": %lld, \"threads\": %d, \"seconds\": %.6f, \"particle_steps_per_s\": %.6g, "
         "\"contacts_per_particle\": %.4f, \"pairs_per_particle\": %.4f, \"dt\": %g, \"rebuilds\": %lld, "
         "\"fraction_neighbor\": %.4f, \"fraction_pairs\": %.4f, \"fraction_integrate\": %.4f, "
         "\"cut_pairs\": %.4f, \"peak_rss_bytes\": %.0f, \"startup_rss_bytes\": %.0f, \"bytes_per_particle\": %.1f, \"bed\": \"%s\"}\n",
         (long long)state.particles.count, (long long)steps, nthreads, seconds, rate, stats.contacts_per_particle,
         (double)state.pairs.count / (double)state.particles.count, state.dt, (long long)pf->rebuilds,
         pf->neighbor / pf->total, pf->pairs / pf->total, pf->integrate / pf->total,
         state.pairs.count ? (double)state.plan.crossing / (double)state.pairs.count : 0.0, peak_rss,
         startup_rss, per_particle, bed);
  crater_state_free(&state);
  return 0;
}
