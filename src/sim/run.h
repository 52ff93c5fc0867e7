/* A run (docs/model.md §6, §7; docs/outputs.md): prepare or reuse the settled bed, run the blows (or
 * time.duration without a hammer), and write every output below the run directory.
 *
 * Data flow of an output step: state -> crater_snapshot -> {snapshots/snapshot_N.vtp, the caller's
 * renderer -> frames/frame_NNNNNN.png}; movie.mp4 is encoded from the frames at the end, so a
 * resumed run makes the same movie. CSV files grow as NAME.partial and are renamed into
 * place when the run ends: a killed run never leaves a CSV that looks complete. */
#ifndef CRATER_RUN_H
#define CRATER_RUN_H

#include <stdint.h>

#include "media/media.h"
#include "scene/scene.h"
#include "util/util.h"

typedef struct crater_run_status {
  const char *phase;        /* "settling", "blow", "running", "movie", or "warning" (message) */
  const char *message;      /* "warning": one line, to show whatever the terminal */
  int blow, blows;
  double time;              /* simulated, since the start of tamping (settling: since start) */
  double settle_ratio;      /* settling: unbalanced / contact force */
  double particle_steps_per_s;
  double fraction_done;     /* 0..1, a rough estimate */
  double wall_seconds;
  int64_t particles;
  double crater_depth;      /* m, the hammer's now ("blow") */
} crater_run_status;

typedef int (*crater_render_fn)(void *user, const crater_snapshot *snapshot, crater_image *frame,
                                crater_error *err);

typedef struct crater_run_options {
  const char *out_dir;
  const char *bed_dir;              /* NULL: "beds" beside out_dir */
  int force;                        /* replace another run's results */
  int resume;                       /* continue from out_dir/checkpoint.state */
  double checkpoint_wall_seconds;   /* at most this long between checkpoints (600) */
  crater_render_fn render;          /* NULL: no frames or movie */
  void *render_user;
  void (*progress)(void *user, const crater_run_status *status);
  void *progress_user;
  /* Called when every output of the finished run is in place but summary.json, which is
   * written last so that it alone says a run is finished (crater run draws plots/ here: a
   * run killed while drawing them is not taken for finished). NULL: nothing. */
  int (*finishing)(void *user, const char *dir, crater_error *err);
  void *finishing_user;
  /* 1: the bed is split over the ranks of MPI_COMM_WORLD (MPI initialised by the caller; a
   * build with MPI), every rank calls crater_run alike, and rank 0 writes every file, the
   * same bytes as one process (docs/design/one-bed-over-ranks.md), breakage and multi-rate
   * stepping included. */
  int split;
  /* for tests: stop (as if killed) after this many steps of the run phase; 0 never */
  int64_t stop_after_steps;
} crater_run_options;

void crater_run_options_default(crater_run_options *opt);

/* Runs the scene. With opt->resume the scene is read from out_dir/scene.yaml and `scene`
 * may be NULL. Returns 0, or -1 with err (code 2: bad input or a guarded directory). */
int crater_run(const crater_scene *scene, const crater_run_options *opt, crater_error *err);


#endif
