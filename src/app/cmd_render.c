/* crater render DIR [--step N | --all] [view flags] [-o FILE]: draw saved snapshots again,
 * with another colour, cut or camera, without simulating anything.
 *
 * This file is the command line: the flags, the run folder's checks, the view (DIR/scene.yaml's
 * render.* keys, the flags over them) and where the result goes. The drawing itself, one step
 * or every snapshot to a movie, is render/rerender.c. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "app/cli.h"
#include "app/commands.h"
#include "scene/scene.h"
#ifdef CRATER_HAVE_RENDER
#include "render/rerender.h"
#endif
#include "util/run_files.h"

static void usage(FILE *out) {
  fprintf(out,
          "usage: crater render DIR [--step N | --all] [--color MODE] [--cut on|off]\n"
          "                     [--cut-angle DEG] [--show all|fragments] [--chains on|off]\n"
          "                     [--camera AZ,EL,DIST]\n"
          "                     [--fov DEG] [--target X,Y,Z] [--hammer on|off] [--size WxH]\n"
          "                     [--range LO,HI|frame] [--no-overlay] [--fps N] [-o FILE] [--force]\n"
          "                     [--quiet]\n\n"
          "Draws the snapshots a run saved (DIR/snapshots/snapshot_N.vtp) again, with another\n"
          "colour, cut or camera, without simulating anything. The view starts from the render.*\n"
          "keys of DIR/scene.yaml; the flags override them.\n\n"
          "  --step N        draw the snapshot of output step N (default: the last) to one PNG.\n"
          "                  Output steps are numbered once for the whole run: step N is\n"
          "                  frames/frame_N.png and, when it saved one, snapshots/snapshot_N.vtp\n"
          "                  (the viewer's step N too)\n"
          "  --all           draw every snapshot and rebuild DIR/movie.mp4 from them. This works\n"
          "                  from the snapshots, not from the simulation: when the run saved a\n"
          "                  snapshot at every output step (output.snapshot_every = output.every),\n"
          "                  each is drawn to DIR/frames/frame_N.png (replacing the run's frame N)\n"
          "                  and the movie has the run's frames and frame rate; otherwise every\n"
          "                  snapshot is drawn to DIR/snapshot_frames/frame_K.png and the movie has\n"
          "                  one frame per snapshot, at a frame rate that keeps the run's playback\n"
          "                  speed (render.fps x output.every / output.snapshot_every)\n"
          "  --color MODE    generation, stress, criticality, speed or displacement\n"
          "  --cut on|off    cut away the near half of the bed through the hammer axis\n"
          "  --cut-angle DEG turn the cut plane about the axis (0: facing the camera)\n"
          "  --show WHAT     all, or fragments (intact grains drawn faint)\n"
          "  --chains on|off force chains: a cylinder between the centres of every two grains in\n"
          "                  contact, width and colour by normal force (--range then in N), the\n"
          "                  grains faint; needs the run's contacts_N.vtp (output.contacts)\n"
          "  --camera AZ,EL,DIST  azimuth and elevation in degrees, distance in m; leave a field\n"
          "                  empty to keep it (e.g. --camera ,35,)\n"
          "  --fov DEG       vertical field of view; 0 (default) fits the bed in the frame, and\n"
          "                  then the camera distance only sets the perspective, not the size\n"
          "  --target X,Y,Z  the point the camera looks at, m (default: the hammer axis at half the\n"
          "                  bed's height); with --fov, zooms on a part of the bed\n"
          "  --hammer on|off draw the hammer (default on); off bares the crater beneath it\n"
          "  --size WxH      frame size in pixels (even for --all)\n"
          "  --range LO,HI   colour-map range in SI units (Pa, m/s, m; criticality 0..1);\n"
          "                  default: automatic (0 to the 99th percentile of the drawn grains,\n"
          "                  rounded up); with --all one range for the whole movie, the widest\n"
          "                  of the frames' automatic ranges\n"
          "  --range frame   with --all: an automatic range for each frame on its own\n"
          "  --no-overlay    no text and no colour bar\n"
          "  --fps N         frame rate of the rebuilt movie (--all)\n"
          "  -o FILE         --step: the PNG (default DIR/render_K.png); --all: the movie\n"
          "                  (default DIR/movie.mp4)\n"
          "  --force         overwrite FILE when it exists (DIR/movie.mp4 is always rebuilt)\n"
          "  --quiet         no progress line\n\n"
          "The OpenGL backend is OSMesa unless CRATER_GL=egl.\n"
          "exit status: 0 success, 1 runtime failure (e.g. no GL context), 2 bad usage, bad DIR\n"
          "             or a step out of range\n");
}

/* "--flag value" or "--flag=value" at argv[*i]; NULL when argv[*i] is another flag, "" with
 * a message when the value is missing (*bad set). */
static const char *flag_value(int argc, char **argv, int *i, const char *flag, int *bad) {
  size_t n = strlen(flag);
  if (strncmp(argv[*i], flag, n)) return NULL;
  if (argv[*i][n] == '=') return argv[*i] + n + 1;
  if (argv[*i][n] != '\0') return NULL;
  if (*i + 1 >= argc) {
    fprintf(stderr, "crater render: %s needs a value\n", flag);
    *bad = 1;
    return "";
  }
  return argv[++*i];
}

static int pick(const char *flag, const char *text, const char *const *names, int n, int *out) {
  for (int k = 0; k < n; k++)
    if (!strcmp(text, names[k])) return *out = k, 0;
  fprintf(stderr, "crater render: %s: \"%s\" is not one of", flag, text);
  for (int k = 0; k < n; k++) fprintf(stderr, "%s %s", k ? (k == n - 1 ? " or" : ",") : "", names[k]);
  fprintf(stderr, "\n");
  return -1;
}

/* "A,B[,C]" with empty fields kept (set[k] = 0) */
static int real_list(const char *flag, const char *text, int n, double *v, int *set, int allow_empty) {
  const char *p = text;
  for (int k = 0; k < n; k++) {
    const char *end = strchr(p, ',');
    size_t len = end ? (size_t)(end - p) : strlen(p);
    if ((k < n - 1) != (end != NULL)) {
      fprintf(stderr, "crater render: %s: expected %d numbers separated by commas, got \"%s\"\n", flag, n, text);
      return -1;
    }
    char field[64];
    if (len >= sizeof field) len = sizeof field - 1;
    memcpy(field, p, len);
    field[len] = '\0';
    set[k] = len > 0;
    if (!len && !allow_empty) {
      fprintf(stderr, "crater render: %s: expected %d numbers separated by commas, got \"%s\"\n", flag, n, text);
      return -1;
    }
    if (len && cli_real("render", flag, field, -1e300, 1e300, &v[k])) return -1;
    p = end ? end + 1 : p + len;
  }
  return 0;
}

static int is_dir(const char *path) {
  struct stat st;
  return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

#ifdef CRATER_HAVE_RENDER
static int exit_code(const crater_error *err) { return err->code == 2 ? 2 : 1; }

static void print_progress(void *user, const char *text) { cli_progress_print(user, "%s", text); }
#endif

/* the output steps of the run's snapshots, in order (freed by cmd_render) */
static int64_t *snapshot_steps;

static int render_command(int argc, char **argv) {
  const char *dir = NULL, *out_file = NULL, *v;
  int64_t step = -1, fps = 0;
  int all = 0, force = 0, quiet = 0, bad = 0;
  /* overrides: -1 = from the scene */
  int color = -1, cut = -1, show = -1, chains = -1, overlay = 1, hammer = 1, range_per_frame = 0;
  double fov = 0.0;
  double cut_angle = NAN, camera[3] = {0, 0, 0}, range[2] = {0, 0};
  int camera_set[3] = {0, 0, 0}, range_set[2] = {0, 0}, target_set[3] = {0, 0, 0};
  double target_xyz[3] = {0, 0, 0};
  int64_t width = 0, height = 0;
  static const char *const colors[] = {CRATER_ENUM_render_color};
  static const char *const shows[] = {CRATER_ENUM_render_show};
  static const char *const on_off[] = {"off", "on"};
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    if (!strcmp(a, "--help") || !strcmp(a, "-h")) return usage(stdout), 0;
    if (!strcmp(a, "--all")) all = 1;
    else if (!strcmp(a, "--force")) force = 1;
    else if (!strcmp(a, "--quiet")) quiet = 1;
    else if (!strcmp(a, "--no-overlay")) overlay = 0;
    else if ((v = flag_value(argc, argv, &i, "--step", &bad))) {
      if (bad || cli_int("render", "--step", v, 0, INT64_MAX, &step)) return 2;
    } else if ((v = flag_value(argc, argv, &i, "--color", &bad))) {
      if (bad || pick("--color", v, colors, (int)(sizeof colors / sizeof *colors), &color)) return 2;
    } else if ((v = flag_value(argc, argv, &i, "--cut-angle", &bad))) {
      if (bad || cli_real("render", "--cut-angle", v, -360, 360, &cut_angle)) return 2;
    } else if ((v = flag_value(argc, argv, &i, "--cut", &bad))) {
      if (bad || pick("--cut", v, on_off, 2, &cut)) return 2;
    } else if ((v = flag_value(argc, argv, &i, "--chains", &bad))) {
      if (bad || pick("--chains", v, on_off, 2, &chains)) return 2;
    } else if ((v = flag_value(argc, argv, &i, "--hammer", &bad))) {
      if (bad || pick("--hammer", v, on_off, 2, &hammer)) return 2;
    } else if ((v = flag_value(argc, argv, &i, "--target", &bad))) {
      if (bad || real_list("--target", v, 3, target_xyz, target_set, 0)) return 2;
    } else if ((v = flag_value(argc, argv, &i, "--fov", &bad))) {
      if (bad || cli_real("render", "--fov", v, 0, 170, &fov)) return 2;
    } else if ((v = flag_value(argc, argv, &i, "--show", &bad))) {
      if (bad || pick("--show", v, shows, (int)(sizeof shows / sizeof *shows), &show)) return 2;
    } else if ((v = flag_value(argc, argv, &i, "--camera", &bad))) {
      if (bad || real_list("--camera", v, 3, camera, camera_set, 1)) return 2;
      if (camera_set[0] && fabs(camera[0]) > 360) return fprintf(stderr, "crater render: --camera: azimuth %g is out of range [-360, 360]\n", camera[0]), 2;
      if (camera_set[1] && fabs(camera[1]) > 90) return fprintf(stderr, "crater render: --camera: elevation %g is out of range [-90, 90]\n", camera[1]), 2;
      if (camera_set[2] && !(camera[2] >= 1e-3 && camera[2] <= 1e5))
        return fprintf(stderr, "crater render: --camera: distance %g is out of range [0.001, 1e5] m\n", camera[2]), 2;
    } else if ((v = flag_value(argc, argv, &i, "--size", &bad))) {
      char w[32], h[32], extra;
      if (bad) return 2;
      if (sscanf(v, "%31[0-9]x%31[0-9]%c", w, h, &extra) != 2)
        return fprintf(stderr, "crater render: --size: expected WIDTHxHEIGHT in pixels (e.g. 960x540), got \"%s\"\n", v), 2;
      if (cli_int("render", "--size width", w, 16, 8192, &width) || cli_int("render", "--size height", h, 16, 8192, &height)) return 2;
    } else if ((v = flag_value(argc, argv, &i, "--range", &bad))) {
      if (bad) return 2;
      if (!strcmp(v, "frame")) {
        range_per_frame = 1;
        continue;
      }
      if (real_list("--range", v, 2, range, range_set, 0)) return 2;
      if (!(range[1] > range[0])) return fprintf(stderr, "crater render: --range: LO must be below HI (got \"%s\")\n", v), 2;
    } else if ((v = flag_value(argc, argv, &i, "--fps", &bad))) {
      if (bad || cli_int("render", "--fps", v, 1, 240, &fps)) return 2;
    } else if ((v = flag_value(argc, argv, &i, "-o", &bad)) || (v = flag_value(argc, argv, &i, "--output", &bad))) {
      if (bad) return 2;
      if (!*v) return fprintf(stderr, "crater render: -o needs a file name\n"), 2;
      out_file = v;
    } else if (a[0] == '-' && a[1]) {
      return fprintf(stderr, "crater render: unknown option '%s' (crater render --help)\n", a), 2;
    } else if (!dir) {
      dir = a;
    } else {
      return fprintf(stderr, "crater render: one run directory at a time ('%s' and '%s')\n", dir, a), 2;
    }
  }
  if (!dir) return fprintf(stderr, "crater render: which run directory? (crater render --help)\n"), 2;
  if (all && step >= 0) return fprintf(stderr, "crater render: --step and --all exclude each other\n"), 2;
  if (!all && fps) return fprintf(stderr, "crater render: --fps is for --all (the movie)\n"), 2;
  if (!all && range_per_frame) return fprintf(stderr, "crater render: --range frame is for --all (the movie)\n"), 2;

  /* the run directory */
  if (!is_dir(dir)) {
    if (crater_file_exists(dir)) return fprintf(stderr, "crater render: %s is not a directory\n", dir), 2;
    return fprintf(stderr, "crater render: %s: no such directory\n", dir), 2;
  }
  char path[4400];
  crater_error err = {0};
  crater_scene scene;
  crater_run_path(path, sizeof path, dir, CRATER_RUN_SCENE);
  int have_scene = crater_file_exists(path);
  if (have_scene) {
    if (crater_scene_load(&scene, path, &err)) return fprintf(stderr, "crater render: %s\n", err.msg), 2;
  } else {
    crater_scene_defaults(&scene);
  }
  char snaps_dir[4400];
  crater_run_path(snaps_dir, sizeof snaps_dir, dir, CRATER_RUN_SNAPSHOTS);
  if (!have_scene && !is_dir(snaps_dir))
    return fprintf(stderr, "crater render: %s has no snapshots (and no scene.yaml: not a crater run directory)\n", dir), 2;
  int64_t n = crater_rerender_list(dir, &snapshot_steps);
  if (n == 0) {
    fprintf(stderr, "crater render: %s has no snapshots", dir);
    if (have_scene && !scene.output_snapshots) fprintf(stderr, " (the run had output.snapshots: false)");
    fprintf(stderr, "\n");
    return 2;
  }
  if (!all) {
    if (step < 0) step = snapshot_steps[n - 1];
    if (crater_rerender_find(snapshot_steps, n, step) < 0) {
      char why[1024];
      crater_rerender_missing_text(why, sizeof why, snapshot_steps, n, step);
      return fprintf(stderr, "crater render: %s: %s\n", dir, why), 2;
    }
  }
  if (!have_scene && !quiet) fprintf(stderr, "crater render: %s has no scene.yaml; the render.* keys are at their defaults\n", dir);

  if (!width) {
    width = scene.render_width;
    height = scene.render_height;
  }
  if (all && (width % 2 || height % 2))
    return fprintf(stderr, "crater render: --size %lldx%lld: the movie needs an even width and height\n", (long long)width, (long long)height), 2;

  /* where the result goes */
  char target[4400];
  if (out_file) snprintf(target, sizeof target, "%s", out_file);
  else if (all) crater_run_path(target, sizeof target, dir, CRATER_RUN_MOVIE);
  else crater_run_step_path(target, sizeof target, dir, CRATER_STEP_RENDER, step);
  if (out_file && crater_file_exists(target) && !force)
    return fprintf(stderr, "crater render: %s exists (--force to overwrite it)\n", target), 2;
  if (!out_file && !all && crater_file_exists(target) && !force)
    return fprintf(stderr, "crater render: %s exists (--force to overwrite it, or -o FILE)\n", target), 2;
  /* the result is written beside the target and renamed over it: never over a device, a
   * pipe or a folder */
  struct stat target_st;
  if (stat(target, &target_st) == 0 && !S_ISREG(target_st.st_mode))
    return fprintf(stderr, "crater render: %s is not a regular file\n", target), 2;

#ifndef CRATER_HAVE_RENDER
  (void)cut_angle, (void)overlay, (void)fov, (void)hammer, (void)chains;
  fprintf(stderr, "crater render: this crater was built without the renderer (OSMesa)\n");
  return 1;
#else
  crater_view view = crater_view_from_scene(&scene);
  if (color >= 0) view.color = color;
  if (cut >= 0) view.cut = cut;
  if (show >= 0) view.show = show;
  if (chains >= 0) view.chains = chains;
  if (!isnan(cut_angle)) view.cut_angle = cut_angle;
  if (camera_set[0]) view.azimuth = camera[0];
  if (camera_set[1]) view.elevation = camera[1];
  if (camera_set[2]) view.distance = camera[2];
  if (range_set[0]) view.range_min = range[0], view.range_max = range[1];
  view.overlay = overlay;
  view.fov_y = fov;
  if (target_set[0]) {
    view.target_auto = 0;
    memcpy(view.target, target_xyz, sizeof view.target);
  }
  crater_rerender job;
  crater_rerender_init(&job, dir, &view, (int)width, (int)height, hammer);
  int rc = 0;

  if (!all) {
    double time = 0.0;
    int blow = 0;
    if (crater_rerender_step(&job, step, target, &time, &blow, &err)) {
      fprintf(stderr, "crater render: %s\n", err.msg);
      rc = exit_code(&err);
    } else if (!quiet) {
      fprintf(stderr, "crater render: output step %lld (snapshot %lld of %lld, t = %.4f s, blow %d) -> %s\n",
              (long long)step, (long long)crater_rerender_find(snapshot_steps, n, step) + 1, (long long)n, time,
              blow, target);
    }
    crater_rerender_free(&job);
    return rc;
  }

  cli_progress progress;
  cli_progress_init(&progress, quiet);
  crater_rerender_movie movie = {.steps = snapshot_steps, .n = n, .target = target, .fps = (int)fps,
                                 .per_frame_range = range_per_frame, .output_frames = scene.output_frames,
                                 .output_every = scene.output_every, .snapshot_every = scene.output_snapshot_every,
                                 .render_fps = (int)scene.render_fps, .progress = print_progress,
                                 .progress_user = &progress};
  double t0 = crater_wall_seconds();
  if (crater_rerender_all(&job, &movie, &err)) rc = exit_code(&err);
  cli_progress_done(&progress);
  if (rc) {
    fprintf(stderr, "crater render: %s\n", err.msg);
  } else if (!quiet) {
    fprintf(stderr, "crater render: %lld frames from %lld snapshots", (long long)movie.frames, (long long)n);
    if (job.view.range_max > job.view.range_min)
      fprintf(stderr, ", colours %s %g to %g", movie.movie_range ? "over the movie's range" : "from", job.view.range_min,
              job.view.range_max);
    fprintf(stderr, " in %.1f s -> %s at %d fps", crater_wall_seconds() - t0, target, movie.movie_fps);
    if (movie.wrote_frames) fprintf(stderr, ", frames in %s", movie.frames_dir);
    fprintf(stderr, "\n");
  }
  crater_rerender_free(&job);
  return rc;
#endif
}

int cmd_render(int argc, char **argv) {
  int rc = render_command(argc, argv);
  free(snapshot_steps);
  snapshot_steps = NULL;
  return rc;
}
