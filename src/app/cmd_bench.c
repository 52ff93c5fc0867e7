#define _POSIX_C_SOURCE 200809L
/* crater bench: the engine's speed on a standard settled bed. By default the bed of the
 * LAMMPS decks in tests/bench/lammps: 20,000 spheres r = 0.04 m, density 2600, in a cylinder
 * of radius 0.875 m (scaled with sqrt(N / 20000) to keep the bed's height), kn = ks = 5e6 N/m
 * between particles (a linear spring, R_h = 1, as in the deck) and 1e8 N/m at the walls,
 * friction 0.5, dt = 5e-5 s. The bed is settled once and cached; then a fixed number of
 * steps is timed. Under mpirun (a build with MPI) the bed is split over the ranks
 * (src/split) and the bench also says what each rank held and spent in the split's
 * messages. */
#include <math.h>
#include <omp.h>
#include <sys/resource.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/bench_bed.h"
#include "app/cli.h"
#include "app/commands.h"
#include "app/world.h"
#include "engine/engine.h"
#include "scene/scene.h"
#include "sim/model.h"

#ifdef CRATER_HAVE_SPLIT
#include <mpi.h>

#include "split/split.h"
#endif

static void usage(FILE *out) {
  fprintf(out,
          "usage: crater bench [--particles N] [--steps S] [--relax R] [--threads N]\n"
          "                    [--packing FILE.csv] [--cache DIR] [--set KEY=VALUE]... [--quiet]\n"
          "                    [--write-bed FILE]\n\n"
          "Times the engine on a standard settled bed and prints particle-steps per second and\n"
          "the peak resident memory. The last line of the output is one JSON object; its bed_hash\n"
          "(FNV-1a of every grain's position and velocities after the timed steps) is the same at\n"
          "any --threads and over any number of ranks.\n\n"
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
          "  --quiet         no progress line\n\n"
          "Under mpirun (this crater was built %s), the bed is split over the ranks by space, as\n"
          "one run of crater would be, and each rank steps its part with the threads it is\n"
          "given (OMP_NUM_THREADS, else the cores mpirun bound it to, else its share of the\n"
          "host's); the bench then also prints, per rank, the grains it owns and the ghosts it\n"
          "holds, its resident memory and the seconds it spent in the split's messages:\n"
          "  mpirun -np 2 crater bench --threads 1\n",
#ifdef CRATER_HAVE_SPLIT
          "with MPI"
#else
          "without MPI: it cannot split a bed"
#endif
  );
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

/* A size of the process, bytes, from Linux's /proc/self/status (field "VmHWM:" or "VmRSS:"),
 * -1 when there is none. */
static double status_bytes(const char *field) {
  FILE *fp = fopen("/proc/self/status", "r");
  char line[256];
  double kib = -1.0;
  size_t n = strlen(field);
  while (fp && fgets(line, sizeof line, fp))
    if (strncmp(line, field, n) == 0) kib = strtod(line + n, NULL);
  if (fp) fclose(fp);
  return kib < 0.0 ? -1.0 : 1024.0 * kib;
}

/* The process's peak resident size so far, bytes: Linux's VmHWM, which starts afresh at exec.
 * getrusage's ru_maxrss does not: it keeps the peak of the process before the exec, so a
 * bench started by a large parent (a Python test that had read the shipped bed) reported
 * the parent's size as its own startup and peak. */
static double peak_resident_bytes(void) {
  double kib = status_bytes("VmHWM:") / 1024.0;
  if (kib < 0.0) { /* no /proc: the rusage figure, with the caveat above */
    struct rusage usage;
    getrusage(RUSAGE_SELF, &usage);
    kib = (double)usage.ru_maxrss;
  }
  return 1024.0 * kib;
}

/* The bench's settled bed: from the --packing file, the cache, the shipped bed, or settled
 * (then cached) from a lattice; *bed says which. Returns 0, or the exit status with err set. */
static int bench_bed_load(crater_state *state, const crater_model *model, const crater_scene *scene,
                          const char *packing_path, const char *cache, const char *write_bed, double dt, int quiet,
                          cli_progress *progress, const char **bed, crater_error *err) {
  const int64_t particles = scene->particles_count;
  *bed = "packing";
  if (packing_path) {
    crater_packing packing;
    if (crater_packing_read_csv(&packing, packing_path, err) || bed_of_packing(state, model, &packing, err)) return 2;
    return 0;
  }
  /* the cache key: the bed-defining scene keys and the bench's own constants */
  char *scene_key = crater_scene_bed_key(scene);
  size_t key_len = strlen(scene_key) + 128;
  char *key = crater_alloc(key_len);
  snprintf(key, key_len, "%sbench.skin: %g\nbench.dt: %g\n", scene_key, model->skin, dt);
  free(scene_key);
  uint64_t key_hash = crater_fnv64(CRATER_FNV64_BASIS, key, strlen(key));
  char path[4096];
  snprintf(path, sizeof path, "%s/bed-%lld.state", cache, (long long)particles);
  char *tag = NULL;
  crater_packing shipped;
  crater_error ship_err = {0};
  int rc = 0;
  if (crater_file_exists(path) && crater_state_load(state, model, path, &tag, NULL, NULL, err) == 0 && tag &&
      !strcmp(tag, key)) {
    *bed = "cached";
    if (!quiet) fprintf(stderr, "crater bench: reusing the settled bed %s\n", path);
  } else if (!write_bed && !bench_bed_read(crater_bench_bed, crater_bench_bed_size, key_hash, &shipped, &ship_err)) {
    crater_state_free(state);
    crater_state_init(state);
    if (bed_of_packing(state, model, &shipped, err)) rc = 1;
    *bed = "shipped";
    if (!rc && !quiet) fprintf(stderr, "crater bench: the settled bed shipped with crater (%lld spheres)\n", (long long)particles);
  } else {
    crater_state_free(state);
    crater_state_init(state);
    crater_lattice lattice;
    crater_lattice_from_scene(&lattice, scene);
    if (crater_bed_generate(state, model, &lattice, err)) {
      rc = 2;
    } else {
      state->dt = dt;
      double t0 = crater_wall_seconds();
      double ratio = crater_bed_settle(state, model, scene->settle_ratio, scene->settle_max_time, settle_progress, progress);
      cli_progress_done(progress);
      if (!quiet)
        fprintf(stderr, "crater bench: settled %lld spheres in %.1f s of wall time (ratio %.2e); saved %s\n",
                (long long)particles, crater_wall_seconds() - t0, ratio, path);
      crater_error save_err = {0};
      if (crater_mkdir_p(cache, &save_err) || crater_state_save(state, path, key, NULL, 0, &save_err))
        fprintf(stderr, "crater bench: warning: %s\n", save_err.msg);
      *bed = "settled";
    }
  }
  free(tag);
  free(key);
  if (!rc && write_bed) {
    if (bench_bed_write(state, key_hash, write_bed, err)) rc = 1;
    else if (!quiet) fprintf(stderr, "crater bench: wrote the bed to %s\n", write_bed);
  }
  return rc;
}

#ifdef CRATER_HAVE_SPLIT
/* A split bench's report, after the timing: what every rank held and spent, gathered to rank
 * 0, which prints it (text lines, then its part of the JSON object); the bed gathered on rank
 * 0 into whole for the contact figures. */
typedef struct rank_row {
  double own, ghosts, pairs, rss, peak, seconds_split, seconds_ghosts, seconds_reduce, seconds_builds,
      ghost_bytes_per_step, neighbours, reductions_per_step, block_bytes_per_step;
} rank_row;

static void split_report(crater_state *state, const cli_world *w, int64_t steps, crater_state *whole,
                         char *json, size_t json_size) {
  crater_split_stats st;
  crater_split_stats_get(state, &st);
  rank_row mine = {(double)st.own, (double)st.ghosts, (double)state->pairs.count, status_bytes("VmRSS:"),
                   peak_resident_bytes(),
                   st.seconds_ghosts + st.seconds_reduce + st.seconds_rearrange + st.seconds_widen, st.seconds_ghosts,
                   st.seconds_reduce, st.seconds_rearrange + st.seconds_widen,
                   (double)st.ghost_bytes_sent / (double)steps, (double)st.neighbours,
                   (double)st.reductions / (double)steps, (double)st.block_bytes_received / (double)steps};
  const int nf = (int)(sizeof mine / sizeof(double));
  double *all = w->rank == 0 ? crater_alloc((size_t)w->ranks * sizeof mine) : NULL;
  MPI_Gather(&mine, nf, MPI_DOUBLE, all, nf, MPI_DOUBLE, 0, MPI_COMM_WORLD);
  crater_split_gather(state, whole);
  if (w->rank != 0) return;
  const rank_row *rows = (const rank_row *)all;
  for (int r = 0; r < w->ranks; r++) {
    const rank_row *q = &rows[r];
    printf("  rank %d: owns %.0f grains, holds %.0f ghosts and %.0f pairs; resident %.1f MiB (peak %.1f MiB); "
           "%.3f s in the split (ghosts %.3f, reductions %.3f, builds %.3f); a step, it sends %.0f bytes of ghosts "
           "to %.0f ranks and takes part in %.1f reductions that gather %.0f bytes\n",
           r, q->own, q->ghosts, q->pairs, q->rss / 1048576.0, q->peak / 1048576.0, q->seconds_split,
           q->seconds_ghosts, q->seconds_reduce, q->seconds_builds, q->ghost_bytes_per_step, q->neighbours,
           q->reductions_per_step, q->block_bytes_per_step);
  }
  static const char *const names[] = {"own", "ghosts", "pairs", "rss_bytes", "peak_rss_bytes", "split_seconds",
                                      "ghost_seconds", "reduce_seconds", "build_seconds", "ghost_bytes_per_step",
                                      "neighbours", "reductions_per_step", "block_bytes_per_step"};
  size_t at = (size_t)snprintf(json, json_size, "\"ranks\": %d", w->ranks);
  for (int k = 0; k < nf && at < json_size; k++) {
    at += (size_t)snprintf(json + at, json_size - at, ", \"rank_%s\": [", names[k]);
    for (int r = 0; r < w->ranks && at < json_size; r++)
      at += (size_t)snprintf(json + at, json_size - at, "%s%.6g", r ? ", " : "", ((const double *)&rows[r])[k]);
    if (at < json_size) at += (size_t)snprintf(json + at, json_size - at, "]");
  }
  free(all);
}
#endif

int cmd_bench(int argc, char **argv) {
  int64_t particles = 20000, steps = 2000, relax = 500, threads = 0;
  const char *packing_path = NULL, *cache = "out/bench", *write_bed = NULL;
  const char *sets[64];
  int nsets = 0, quiet = 0;
  crater_error err = {0};
  /* under mpirun, only rank 0 speaks: the ranks read the same command line and bed */
  int launcher_size = 1;
  if (crater_launcher_rank(&launcher_size) > 0 && !freopen("/dev/null", "w", stderr)) return 1;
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
  if (write_bed && launcher_size != 1)
    return fprintf(stderr, "crater bench: --write-bed writes the bed of one process: run it without mpirun\n"), 2;
  cli_world world;
  if (cli_world_begin(&world, "bench")) return 2;
  cli_set_threads(threads ? threads : cli_world_threads(&world));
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
    if (crater_scene_set(&scene, sets[k], &err))
      return fprintf(stderr, "crater bench: %s\n", err.msg), cli_world_end(&world, 2);
  crater_model model;
  crater_model_from_scene(&model, &scene);
  model.skin = 0.008; /* the deck's neighbour skin */
  const double dt = 5e-5;

  crater_state state;
  crater_state_init(&state);
  const char *bed = "packing"; /* where the bed came from: packing, cached, shipped or settled */
  cli_progress progress;
  cli_progress_init(&progress, quiet);
  /* a split bench: rank 0 takes the bed first (it may settle and cache it), the others then
   * read what it left */
  int rc = 0;
#ifdef CRATER_HAVE_SPLIT
  if (world.split) {
    if (world.rank == 0) rc = bench_bed_load(&state, &model, &scene, packing_path, cache, NULL, dt, quiet, &progress, &bed, &err);
    MPI_Bcast(&rc, 1, MPI_INT, 0, MPI_COMM_WORLD);
    if (!rc && world.rank != 0) rc = bench_bed_load(&state, &model, &scene, packing_path, cache, NULL, dt, 1, &progress, &bed, &err);
  } else
#endif
    rc = bench_bed_load(&state, &model, &scene, packing_path, cache, write_bed, dt, quiet, &progress, &bed, &err);
  if (rc) return fprintf(stderr, "crater bench: %s\n", err.msg), cli_world_end(&world, rc);
  state.dt = dt; /* the deck's step, whatever the bed's stable step */
#ifdef CRATER_HAVE_SPLIT
  if (world.split) crater_split_begin(&state, &model, MPI_COMM_WORLD);
#endif

  for (int64_t s = 0; s < relax; s++) crater_step(&state, &model);
  memset(&state.profile, 0, sizeof state.profile);
#ifdef CRATER_HAVE_SPLIT
  if (world.split) crater_split_stats_reset(&state), MPI_Barrier(MPI_COMM_WORLD);
#endif
  double t0 = crater_wall_seconds();
  for (int64_t s = 0; s < steps; s++) crater_step(&state, &model);
#ifdef CRATER_HAVE_SPLIT
  if (world.split) MPI_Barrier(MPI_COMM_WORLD); /* the slowest rank's time */
#endif
  double seconds = crater_wall_seconds() - t0;
  const double peak_rss = peak_resident_bytes();
  char split_json[4096] = "";
  crater_state whole_state, *measured = &state;
#ifdef CRATER_HAVE_SPLIT
  if (world.split) {
    crater_state_init(&whole_state);
    if (world.rank == 0) printf("crater bench: the bed split over %d ranks (%d threads each)\n", world.ranks, nthreads);
    split_report(&state, &world, steps, &whole_state, split_json, sizeof split_json);
    measured = &whole_state;
  }
#else
  (void)whole_state;
#endif
  if (world.rank == 0) {
    crater_contact_stats stats;
    crater_contact_stats_compute(measured, &model, &stats);
    const int64_t grains = measured->particles.count;
    double rate = (double)grains * (double)steps / seconds;
    const crater_profile *pf = &state.profile;
    const double per_particle = (peak_rss - startup_rss) / (double)grains;
    /* the bed's motion after the timed steps, to the bit: the same at any thread or rank count */
    const crater_particles *mp = &measured->particles;
    uint64_t bed_hash = CRATER_FNV64_BASIS;
    const double *motion[] = {mp->x, mp->v, mp->w};
    for (int k = 0; k < 3; k++) bed_hash = crater_fnv64(bed_hash, motion[k], (size_t)grains * 3 * sizeof(double));
    printf("crater bench: %lld particles, %lld steps, %d threads%s: %.3f s, %.4g particle-steps/s, "
           "%.2f contacts per particle\n",
           (long long)grains, (long long)steps, nthreads, world.split ? " a rank" : "", seconds, rate,
           stats.contacts_per_particle);
    printf("  time in stages%s: neighbour %.1f %%, pair forces %.1f %%, integrate %.1f %% (%lld rebuilds)\n",
           world.split ? " (rank 0)" : "", 100 * pf->neighbor / pf->total, 100 * pf->pairs / pf->total,
           100 * pf->integrate / pf->total, (long long)pf->rebuilds);
    printf("  peak resident memory %.1f MiB%s: %.1f MiB at start, then %.0f bytes per particle (bed: %s)\n",
           peak_rss / 1048576.0, world.split ? " (rank 0)" : "", startup_rss / 1048576.0, per_particle, bed);
    printf("{\"particles\": %lld, \"steps\": %lld, \"threads\": %d, \"seconds\": %.6f, \"particle_steps_per_s\": %.6g, "
           "\"contacts_per_particle\": %.4f, \"pairs_per_particle\": %.4f, \"dt\": %g, \"rebuilds\": %lld, "
           "\"fraction_neighbor\": %.4f, \"fraction_pairs\": %.4f, \"fraction_integrate\": %.4f, "
           "\"cut_pairs\": %.4f, \"peak_rss_bytes\": %.0f, \"startup_rss_bytes\": %.0f, \"bytes_per_particle\": %.1f, "
           "\"bed\": \"%s\", \"bed_hash\": \"%016llx\"%s%s}\n",
           (long long)grains, (long long)steps, nthreads, seconds, rate, stats.contacts_per_particle,
           (double)measured->pairs.count / (double)grains, state.dt, (long long)pf->rebuilds,
           pf->neighbor / pf->total, pf->pairs / pf->total, pf->integrate / pf->total,
           state.pairs.count ? (double)state.plan.crossing / (double)state.pairs.count : 0.0, peak_rss,
           startup_rss, per_particle, bed, (unsigned long long)bed_hash, split_json[0] ? ", " : "", split_json);
  }
#ifdef CRATER_HAVE_SPLIT
  if (world.split) crater_split_end(&state), crater_state_free(&whole_state);
#endif
  crater_state_free(&state);
  return cli_world_end(&world, 0);
}
