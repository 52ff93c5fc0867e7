/* Drawing a run's saved snapshots again (`crater render`), without the command line: the
 * snapshots of a run folder by output step, one step drawn to a PNG, or every snapshot drawn
 * to a new movie. app/cmd_render.c parses the flags into a crater_view and calls these.
 *
 * Output steps have one numbering (sim/run.c): step N is frames/frame_N.png and, when it saved
 * one, snapshots/snapshot_N.vtp. The movie of every snapshot has one colour range for the
 * whole movie unless the view fixes one (or per_frame_range):
 *   - when every output step saved a snapshot (output.snapshot_every equal to output.every)
 *     the snapshots are the frames: snapshot N is drawn to frames/frame_N.png and the movie
 *     gets the run's own frame count and frame rate;
 *   - otherwise every snapshot is drawn, in order, to snapshot_frames/frame_K.png (the run's
 *     frames/ stay as they are) and the movie has one frame per snapshot, at a frame rate
 *     that keeps the run's playback speed (render.fps x every / snapshot_every, at least 1). */
#ifndef CRATER_RERENDER_H
#define CRATER_RERENDER_H

#include <stddef.h>
#include <stdint.h>

#include "render/render.h"

/* The output steps of the snapshots in run folder DIR, in order: those snapshots/snapshots.pvd
 * lists (what the run lists once each file is complete), else the files snapshot_000000.vtp,
 * ... that exist in a row. Returns the count; *steps is malloc'd (NULL when none). */
int64_t crater_rerender_list(const char *dir, int64_t **steps);
/* Position of output step `step` in steps[0..n), or -1. */
int64_t crater_rerender_find(const int64_t *steps, int64_t n, int64_t step);
/* Why step has no snapshot: "output step 62 has no snapshot (23 snapshots, at steps 0, 5, ...,
 * 131); the nearest are 60 and 65". */
void crater_rerender_missing_text(char *out, size_t size, const int64_t *steps, int64_t n, int64_t step);

/* What every drawing of a run shares: the folder, the view, the picture's size. */
typedef struct crater_rerender {
  const char *dir;
  crater_view view;
  int width, height;
  int hammer;                    /* 0: leave the hammer out of the picture */
  /* private */
  crater_renderer *renderer;
  crater_image image;
  crater_snapshot snap;
  int have_snap;
} crater_rerender;

void crater_rerender_init(crater_rerender *job, const char *dir, const crater_view *view, int width, int height,
                          int hammer);
void crater_rerender_free(crater_rerender *job);

/* Draws output step `step` to the PNG `png`; *time and *blow are the snapshot's. */
int crater_rerender_step(crater_rerender *job, int64_t step, const char *png, double *time, int *blow,
                         crater_error *err);

typedef struct crater_rerender_movie {
  /* in */
  const int64_t *steps;          /* (n) the snapshots' output steps */
  int64_t n;
  const char *target;            /* the movie (written beside it, renamed over it when complete) */
  int fps;                       /* 0: the run's (see above) */
  int per_frame_range;           /* 1: each frame its own colour range */
  int output_frames;             /* the run's output.frames: redraw frames/ when the snapshots are the frames */
  double output_every, snapshot_every;
  int render_fps;
  void (*progress)(void *user, const char *text);
  void *progress_user;
  /* out */
  int64_t frames;
  int movie_fps;
  int movie_range;               /* 1: one range over the movie was found and used */
  int wrote_frames;
  char frames_dir[4400];
} crater_rerender_movie;

/* Draws every snapshot to m->target (and the frames, see above). */
int crater_rerender_all(crater_rerender *job, crater_rerender_movie *m, crater_error *err);

#endif
