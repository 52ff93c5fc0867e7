/* crater run: prepare (or reuse) the bed, run the blows, write every output. */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/cli.h"
#include "app/commands.h"
#include "app/world.h"
#include "scene/scene.h"
#include "sim/run.h"
#include "study/plots.h"
#include "util/run_files.h"
#ifdef CRATER_HAVE_RENDER
#include "render/render.h"
#endif

static void usage(FILE *out) {
  fprintf(out,
          "usage: crater run SCENE [-o DIR] [--set KEY=VALUE]... [--threads N] [--no-render]\n"
          "                  [--force] [--beds DIR] [--quiet]\n"
          "       crater run --resume DIR [--threads N] [--no-render] [--quiet]\n\n"
          "Prepares (or reuses) the settled bed, runs the blows of tamping, and writes every output\n"
          "below DIR: scene.yaml, timeseries.csv, blows.csv, psd.csv, frames/, movie.mp4, plots/,\n"
          "snapshots/ and summary.json.\n\n"
          "  -o DIR          run directory (default out/NAME)\n"
          "  --set K=V       override a scene key, e.g. --set tamping.drop_height=4\n"
          "  --threads N     OpenMP threads (default: all cores); results do not depend on it\n"
          "  --no-render     no frames and no movie\n"
          "  --force         replace the results already in DIR\n"
          "  --resume DIR    continue an interrupted run from its last checkpoint\n"
          "  --beds DIR      cache of settled beds (default: beds/ beside DIR)\n"
          "  --checkpoint-every S  wall seconds between checkpoints (default 600; one is\n"
          "                  also written at the end of every blow)\n"
          "  --quiet         no progress line (warnings are still printed)\n\n"
          "Progress goes to stderr: on a terminal one line rewritten in place; otherwise (a log\n"
          "file, CI) a plain line every CRATER_PROGRESS_EVERY wall seconds (default 30).\n\n"
          "Under mpirun (this crater was built %s), the bed is split over the ranks by\n"
          "space; each rank steps its part with its share of its host's cores (or --threads), and\n"
          "rank 0 writes every file, the same bytes as one process. A rank owns whole blocks of\n"
          "1,024 grains: below that many grains a rank, some ranks are left without any. With\n"
          "breakage and multi-rate stepping (time.levels) too, as the paper's scenes run:\n"
          "  mpirun -np 2 crater run scenes/small.yaml -o out/small-2 --no-render\n\n"
          "exit status: 0 success, 1 runtime failure, 2 bad input or usage\n",
#ifdef CRATER_HAVE_SPLIT
          "with MPI"
#else
          "without MPI: it cannot split a bed"
#endif
  );
}

typedef struct run_ui {
  cli_progress progress;
  double last_rate;
#ifdef CRATER_HAVE_RENDER
  crater_renderer *renderer;
  crater_view view;
  int width, height;
#endif
} run_ui;

static void on_progress(void *user, const crater_run_status *s) {
  run_ui *ui = user;
  if (!strcmp(s->phase, "warning")) {
    cli_progress_warn(&ui->progress, "crater run: warning: %s", s->message);
    return;
  }
  if (!strcmp(s->phase, "settling")) {
    cli_progress_print(&ui->progress, "settling %lld grains: t = %.3f s, unbalanced/contact force %.2e, %.3g particle-steps/s",
                       (long long)s->particles, s->time, s->settle_ratio, s->particle_steps_per_s);
    return;
  }
  if (!strcmp(s->phase, "movie")) {
    cli_progress_print(&ui->progress, "encoding the movie");
    return;
  }
  double left = s->fraction_done > 0.01 ? s->wall_seconds * (1.0 - s->fraction_done) / s->fraction_done : NAN;
  char eta[64] = "?";
  if (isfinite(left)) snprintf(eta, sizeof eta, "%.0f min %02.0f s", floor(left / 60), fmod(left, 60));
  if (s->blows > 0)
    cli_progress_print(&ui->progress, "blow %d of %d: t = %.4f s, crater depth %.3f m, %.3g particle-steps/s, about %s left",
                       s->blow, s->blows, s->time, s->crater_depth, s->particle_steps_per_s, eta);
  else
    cli_progress_print(&ui->progress, "t = %.4f s, %.3g particle-steps/s, about %s left", s->time,
                       s->particle_steps_per_s, eta);
}

/* the run's own figures (hammer displacement, impact stress, crater depth, PSD, Br), drawn
 * before summary.json is written (crater_run_options.finishing) */
static int draw_plots(void *user, const char *dir, crater_error *err) {
  (void)user;
  crater_scene done;
  crater_error unread = {0};
  char path[4200];
  crater_run_path(path, sizeof path, dir, CRATER_RUN_SCENE);
  if (crater_scene_load(&done, path, &unread) || done.tamping_blows <= 0) return 0;
  char plots[4200];
  crater_run_path(plots, sizeof plots, dir, CRATER_RUN_PLOTS);
  if (crater_plot_run_dir(dir, plots, done.name, 0, err) == 0) return 0;
  char why[sizeof err->msg];
  snprintf(why, sizeof why, "%s", err->msg);
  return crater_fail(err, 1, "the run's plots failed: %s", why);
}

#ifdef CRATER_HAVE_RENDER
static int render_frame(void *user, const crater_snapshot *snap, crater_image *frame, crater_error *err) {
  run_ui *ui = user;
  if (!ui->renderer) {
    crater_render_options ro = crater_render_default_options();
    ro.width = ui->width;
    ro.height = ui->height;
    ui->renderer = crater_renderer_create(&ro, err);
    if (!ui->renderer) return -1;
  }
  return crater_render_frame(ui->renderer, snap, &ui->view, frame, err);
}
#endif

static int run_command(int argc, char **argv, const cli_world *world);

int cmd_run(int argc, char **argv) {
  cli_world world;
  if (cli_world_begin(&world, "run")) return 2;
  /* under mpirun only rank 0 speaks: every rank reads the same command line and files */
  if (world.rank > 0 && (!freopen("/dev/null", "w", stderr) || !freopen("/dev/null", "w", stdout)))
    return cli_world_end(&world, 1);
  return cli_world_end(&world, run_command(argc, argv, &world));
}

static int run_command(int argc, char **argv, const cli_world *world) {
  const char *scene_path = NULL, *out_dir = NULL, *beds = NULL, *resume_dir = NULL;
  const char *sets[256];
  int nsets = 0, quiet = 0, no_render = 0, force = 0;
  int64_t threads = 0;
  double checkpoint_every = 600.0;
  crater_error err = {0};
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i], *v, *assignment;
    int r = crater_scene_arg_set(argc, argv, &i, &assignment, &err);
    if (r < 0) return fprintf(stderr, "crater run: %s\n", err.msg), 2;
    if (r > 0) {
      if (nsets == 256) return fprintf(stderr, "crater run: too many --set\n"), 2;
      sets[nsets++] = assignment;
      continue;
    }
    if (!strcmp(a, "--help") || !strcmp(a, "-h")) return usage(stdout), 0;
    if (!strcmp(a, "--quiet")) quiet = 1;
    else if (!strcmp(a, "--no-render")) no_render = 1;
    else if (!strcmp(a, "--force")) force = 1;
    else if (!strcmp(a, "--checkpoint-every")) {
      if (!(v = cli_value("run", argc, argv, &i)) || cli_real("run", a, v, 0.0, 1e9, &checkpoint_every)) return 2;
    } else if (!strcmp(a, "-o") || !strcmp(a, "--beds") || !strcmp(a, "--resume") || !strcmp(a, "--threads")) {
      if (!(v = cli_value("run", argc, argv, &i))) return 2;
      if (!strcmp(a, "-o")) out_dir = v;
      if (!strcmp(a, "--beds")) beds = v;
      if (!strcmp(a, "--resume")) resume_dir = v;
      if (!strcmp(a, "--threads") && cli_int("run", a, v, 0, 4096, &threads)) return 2;
    } else if (a[0] == '-' && a[1]) {
      return fprintf(stderr, "crater run: unknown option '%s' (crater run --help)\n", a), 2;
    } else if (!scene_path) {
      scene_path = a;
    } else {
      return fprintf(stderr, "crater run: one scene at a time ('%s' and '%s')\n", scene_path, a), 2;
    }
  }
  if (!resume_dir && !scene_path) return fprintf(stderr, "crater run: which scene? (crater run --help)\n"), 2;
  if (resume_dir && (scene_path || nsets || out_dir || force))
    return fprintf(stderr, "crater run: --resume DIR takes the scene from DIR/scene.yaml; give no scene, -o, --set or --force\n"), 2;
  cli_set_threads(threads ? threads : cli_world_threads(world));

  crater_scene scene;
  char dir[4096];
  if (!resume_dir) {
    if (crater_scene_resolve(&scene, scene_path, nsets, sets, &err)) return fprintf(stderr, "crater: %s\n", err.msg), 2;
    if (out_dir) snprintf(dir, sizeof dir, "%s", out_dir);
    else snprintf(dir, sizeof dir, "out/%.200s", scene.name);
  } else {
    snprintf(dir, sizeof dir, "%s", resume_dir);
  }

  run_ui ui;
  memset(&ui, 0, sizeof ui);
  cli_progress_init(&ui.progress, quiet);
  crater_run_options opt;
  crater_run_options_default(&opt);
  opt.out_dir = dir;
  opt.bed_dir = beds;
  opt.force = force;
  opt.resume = resume_dir != NULL;
  opt.checkpoint_wall_seconds = checkpoint_every;
  opt.progress = on_progress;
  opt.progress_user = &ui;
  opt.finishing = draw_plots;
  opt.split = world->split && world->ranks > 1;
  const char *stop = getenv("CRATER_TEST_STOP_AFTER_STEPS");
  if (stop) opt.stop_after_steps = atoll(stop);
#ifdef CRATER_HAVE_RENDER
  if (!no_render) {
    crater_scene view_scene;
    const crater_scene *vs = &scene;
    if (resume_dir) {
      char path[4200];
      crater_run_path(path, sizeof path, dir, CRATER_RUN_SCENE);
      if (crater_scene_load(&view_scene, path, &err)) return fprintf(stderr, "crater: %s\n", err.msg), 2;
      vs = &view_scene;
    }
    ui.view = crater_view_from_scene(vs);
    ui.width = (int)vs->render_width;
    ui.height = (int)vs->render_height;
    opt.render = render_frame;
    opt.render_user = &ui;
  }
#else
  (void)no_render;
#endif
  double t0 = crater_wall_seconds();
  int rc = crater_run(resume_dir ? NULL : &scene, &opt, &err);
  cli_progress_done(&ui.progress);
#ifdef CRATER_HAVE_RENDER
  if (ui.renderer) crater_renderer_destroy(ui.renderer);
#endif
  if (rc) {
    fprintf(stderr, "crater: %s\n", err.msg);
    return err.code == 2 ? 2 : 1;
  }
  if (!quiet) fprintf(stderr, "crater run: done in %.1f s; results in %s\n", crater_wall_seconds() - t0, dir);
  return 0;
}
