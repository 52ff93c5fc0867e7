/* crater study: every combination of the varied keys from one settled bed. The
 * work is in src/study; this file is the command line. */
#define _POSIX_C_SOURCE 200809L
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "app/cli.h"
#include "app/commands.h"
#include "scene/scene.h"
#include "study/study.h"

static void usage(FILE *out) {
  fprintf(out,
          "usage: crater study SCENE --vary KEY=V1,V2,... [--vary ...] [-j N] [-o DIR] [--set KEY=VALUE]...\n"
          "                    [--threads N] [--no-render] [--force] [--replot] [--quiet]\n\n"
          "Runs every combination of the varied keys, each in its own run directory below DIR, all from\n"
          "one settled bed (settled first, in DIR/beds), N runs at a time, then gathers DIR/study.csv\n"
          "(every run's blows.csv, the varied keys as leading columns), DIR/br_fit.csv, the figures in\n"
          "DIR/plots (PNG and SVG) and DIR/report.html.\n\n"
          "Run the same command again to go on after an interruption: finished runs (summary.json) are\n"
          "skipped, interrupted ones resume from their checkpoint.\n\n"
          "  --vary K=V,...  a scene key and its values; several --vary make a grid\n"
          "                  (e.g. --vary tamping.drop_height=2,4,6,8,10 --vary breakage.enabled=true,false)\n"
          "  -j N            runs at a time (default 1); under mpirun, on each rank\n"
          "  -o DIR          study folder (default out/NAME-study)\n"
          "  --set K=V       override a scene key in every run\n"
          "  --threads N     OpenMP threads per run (default: cores / N, at least 1; under\n"
          "                  mpirun, the rank's cores: see below)\n"
          "  --no-render     no frames and no movies\n"
          "  --force         replace another study (or this one's results) in DIR\n"
          "  --replot        redraw study.csv, plots and report.html even when nothing ran\n"
          "  --quiet         no progress\n\n"
          "Each run's output goes to DIR/logs/RUN.log. The paper's grid (docs/paper-study.md):\n"
          "  crater study scenes/paper-study.yaml --vary tamping.drop_height=2,4,6,8,10 \\\n"
          "               --vary breakage.enabled=true,false -j 2\n\n"
          "Over MPI (this crater was built %s):\n"
          "  mpirun -np N [--hostfile H] crater study SCENE --vary ... -o DIR\n"
          "spreads the runs over N ranks, on hosts that share a filesystem holding SCENE and DIR at\n"
          "the same paths. Rank 0 settles the bed, hands the runs out one at a time to whichever rank\n"
          "has a slot free, and gathers, as one host does: the run folders are the same to the byte.\n"
          "Every rank, rank 0 too, runs up to -j N runs at a time, each with --threads threads, or\n"
          "else with its share of the rank's cores: OMP_NUM_THREADS when mpirun passes it\n"
          "(-x OMP_NUM_THREADS=4), else the cores mpirun bound the rank to, else the host's cores\n"
          "divided among the ranks on it. A rank killed mid-study stops its runs, resumable: run\n"
          "the same command again to finish the study.\n\n"
          "exit status: 0 success, 1 runtime failure (a run failed or was interrupted), 2 bad input or usage\n",
          crater_study_mpi_built() ? "with MPI" : "without MPI: CRATER_MPI=OFF, or CMake found none");
}

static int study_command(int argc, char **argv, const char *exe) {
  const char *scene_path = NULL, *out_dir = NULL;
  const char *sets[256];
  crater_study_axis axes[CRATER_STUDY_MAX_AXES];
  int nsets = 0, naxes = 0, quiet = 0, no_render = 0, force = 0, replot = 0;
  int64_t jobs = 1, threads = 0;
  crater_error err = {0};
  int status = 2;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i], *v, *assignment;
    int r = crater_scene_arg_set(argc, argv, &i, &assignment, &err);
    if (r < 0) {
      fprintf(stderr, "crater study: %s\n", err.msg);
      goto out;
    }
    if (r > 0) {
      if (nsets == 256) {
        fprintf(stderr, "crater study: too many --set\n");
        goto out;
      }
      sets[nsets++] = assignment;
      continue;
    }
    if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
      usage(stdout);
      status = 0;
      goto out;
    }
    if (!strcmp(a, "--quiet")) quiet = 1;
    else if (!strcmp(a, "--no-render")) no_render = 1;
    else if (!strcmp(a, "--force")) force = 1;
    else if (!strcmp(a, "--replot")) replot = 1;
    else if (!strncmp(a, "--vary=", 7) || !strcmp(a, "--vary")) {
      if (a[6] == '=') v = a + 7;
      else if (!(v = cli_value("study", argc, argv, &i))) goto out;
      if (naxes == CRATER_STUDY_MAX_AXES) {
        fprintf(stderr, "crater study: at most %d --vary\n", CRATER_STUDY_MAX_AXES);
        goto out;
      }
      if (crater_study_axis_parse(&axes[naxes], v, &err)) {
        fprintf(stderr, "crater study: %s\n", err.msg);
        goto out;
      }
      naxes++;
    } else if (!strcmp(a, "-o") || !strcmp(a, "-j") || !strcmp(a, "--jobs") || !strcmp(a, "--threads")) {
      if (!(v = cli_value("study", argc, argv, &i))) goto out;
      if (!strcmp(a, "-o")) out_dir = v;
      else if (!strcmp(a, "--threads")) {
        if (cli_int("study", a, v, 0, 4096, &threads)) goto out;
      } else if (cli_int("study", a, v, 1, 1024, &jobs)) {
        goto out;
      }
    } else if (a[0] == '-' && a[1]) {
      fprintf(stderr, "crater study: unknown option '%s' (crater study --help)\n", a);
      goto out;
    } else if (!scene_path) {
      scene_path = a;
    } else {
      fprintf(stderr, "crater study: one scene at a time ('%s' and '%s')\n", scene_path, a);
      goto out;
    }
  }
  if (!scene_path) {
    fprintf(stderr, "crater study: which scene? (crater study --help)\n");
    goto out;
  }
  if (!naxes) {
    fprintf(stderr, "crater study: nothing to vary: give at least one --vary KEY=V1,V2,... (crater study --help)\n");
    goto out;
  }
  char command_line[8192];
  size_t len = (size_t)snprintf(command_line, sizeof command_line, "crater");
  for (int i = 0; i < argc && len < sizeof command_line; i++)
    len += (size_t)snprintf(command_line + len, sizeof command_line - len, " %s", argv[i]);

  crater_study_options opt;
  memset(&opt, 0, sizeof opt);
  opt.scene_path = scene_path;
  opt.nsets = nsets;
  opt.sets = sets;
  opt.naxes = naxes;
  opt.axes = axes;
  opt.out_dir = out_dir;
  opt.jobs = (int)jobs;
  opt.threads = (int)threads;
  opt.no_render = no_render;
  opt.force = force;
  opt.quiet = quiet;
  opt.replot = replot;
  opt.exe = exe;
  opt.command_line = command_line;
  if (crater_study_run(&opt, &err)) {
    fprintf(stderr, "crater study: %s\n", err.msg);
    status = err.code == 2 ? 2 : 1;
  } else {
    status = 0;
  }
out:
  for (int k = 0; k < naxes; k++) crater_study_axis_free(&axes[k]);
  return status;
}

int cmd_study(int argc, char **argv) {
  crater_study_world world;
  crater_error err = {0};
  if (crater_study_world_begin(&argc, &argv, &world, &err)) {
    if (world.rank <= 0) fprintf(stderr, "crater study: %s\n", err.msg);
    return 2;
  }
  /* the runs are children running this very executable */
  char exe[PATH_MAX];
  ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (n > 0) exe[n] = 0;
  else snprintf(exe, sizeof exe, "%s", argv[-1] ? argv[-1] : "crater");
  /* under mpirun only rank 0 reads the command line (so only it says what is wrong with
   * it); the others run what it hands out */
  int status = world.rank > 0 ? crater_study_serve(exe, world.rank) : study_command(argc, argv, exe);
  crater_study_world_end();
  return status;
}
