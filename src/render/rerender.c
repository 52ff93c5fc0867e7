/* Drawing saved snapshots again: see rerender.h. */
#define _POSIX_C_SOURCE 200809L
#include "render/rerender.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "scene/keys.h"
#include "util/run_files.h"

int64_t crater_rerender_list(const char *dir, int64_t **steps) {
  char path[4400];
  crater_run_path(path, sizeof path, dir, CRATER_RUN_SNAPSHOT_INDEX);
  *steps = NULL;
  char *text = crater_file_exists(path) ? crater_read_file(path, NULL) : NULL;
  if (text && strstr(text, "<Collection")) {
    double *times = NULL;
    int64_t n = crater_pvd_parse_snapshots(text, steps, &times);
    free(times);
    free(text);
    return n;
  }
  free(text);
  CRATER_ARRAY(int64_t) found = {0};
  for (int64_t k = 0;; k++) {
    if (!crater_file_exists(crater_run_snapshot_path(path, sizeof path, dir, k))) break;
    crater_array_push(found, k);
  }
  *steps = found.data;
  return (int64_t)found.count;
}

int64_t crater_rerender_find(const int64_t *steps, int64_t n, int64_t step) {
  for (int64_t k = 0; k < n; k++)
    if (steps[k] == step) return k;
  return -1;
}

void crater_rerender_missing_text(char *out, size_t size, const int64_t *steps, int64_t n, int64_t step) {
  size_t len = 0;
#define PUT(...) (len += (size_t)snprintf(out + len, len < size ? size - len : 0, __VA_ARGS__))
  PUT("output step %lld has no snapshot (%lld snapshots, at steps %lld", (long long)step, (long long)n,
      (long long)steps[0]);
  for (int64_t k = 1; k < n && k < 8; k++) PUT(", %lld", (long long)steps[k]);
  if (n > 8) PUT(", ..., %lld", (long long)steps[n - 1]);
  PUT(")");
  int64_t below = -1, above = -1;
  for (int64_t k = 0; k < n; k++) {
    if (steps[k] < step && steps[k] > below) below = steps[k];
    if (steps[k] > step && (above < 0 || steps[k] < above)) above = steps[k];
  }
  if (below >= 0 && above >= 0) PUT("; the nearest are %lld and %lld", (long long)below, (long long)above);
  else if (below >= 0) PUT("; the last is %lld", (long long)below);
  else PUT("; the first is %lld", (long long)above);
#undef PUT
}

void crater_rerender_init(crater_rerender *job, const char *dir, const crater_view *view, int width, int height,
                          int hammer) {
  memset(job, 0, sizeof *job);
  job->dir = dir;
  job->view = *view;
  job->width = width;
  job->height = height;
  job->hammer = hammer;
}

void crater_rerender_free(crater_rerender *job) {
  if (job->renderer) {
    crater_renderer_destroy(job->renderer);
    crater_image_free(&job->image);
  }
  if (job->have_snap) crater_snapshot_free(&job->snap);
  job->renderer = NULL;
  job->have_snap = 0;
}

/* Loads the snapshot of output step k (and its contacts, for force chains) into job->snap. */
static int load(crater_rerender *job, int64_t k, crater_error *err) {
  char path[4400];
  crater_run_snapshot_path(path, sizeof path, job->dir, k);
  if (job->have_snap) crater_snapshot_free(&job->snap);
  job->have_snap = 0;
  if (crater_vtp_read(path, &job->snap, err)) return -1;
  job->have_snap = 1;
  if (job->view.chains) {
    crater_run_contacts_path(path, sizeof path, job->dir, k);
    if (!crater_file_exists(path))
      return crater_fail(err, 2, "%s: no such file: the run wrote no contacts for output step %lld (output.contacts "
                         "off, or a run from before contacts were written); --chains needs them", path, (long long)k);
    if (crater_vtp_read_contacts(path, &job->snap, err)) return -1;
  }
  if (!job->hammer) job->snap.hammer_present = 0;
  return 0;
}

/* Draws job->snap into job->image (the renderer is made at the first frame). */
static int draw(crater_rerender *job, crater_error *err) {
  if (!job->renderer) {
    crater_render_options ro = crater_render_default_options();
    ro.width = job->width;
    ro.height = job->height;
    job->renderer = crater_renderer_create(&ro, err);
    if (!job->renderer) return -1;
    if (crater_image_alloc(&job->image, job->width, job->height))
      return crater_fail(err, 1, "out of memory for a %dx%d frame", job->width, job->height);
  }
  return crater_render_frame(job->renderer, &job->snap, &job->view, &job->image, err);
}

int crater_rerender_step(crater_rerender *job, int64_t step, const char *png, double *time, int *blow,
                         crater_error *err) {
  if (load(job, step, err) || draw(job, err) || crater_png_write(png, &job->image, 0, 1, err)) return -1;
  *time = job->snap.time;
  *blow = job->snap.blow;
  return 0;
}

static void progress(const crater_rerender_movie *m, const char *fmt, long long k, long long n) {
  if (!m->progress) return;
  char text[256];
  snprintf(text, sizeof text, fmt, k, n);
  m->progress(m->progress_user, text);
}

/* The snapshots are the run's frames again when every output step has one (they are then
 * numbered 0, 1, 2, ... with no gap): snapshot N is redrawn to frames/frame_N.png and the
 * movie keeps the run's frame rate. Otherwise each snapshot is one frame of
 * snapshot_frames/, in order, at a rate that keeps the run's playback speed. */
static int plan_frames(const crater_rerender *job, crater_rerender_movie *m, crater_error *err) {
  int as_frames = 1;
  for (int64_t k = 0; k < m->n; k++) as_frames &= m->steps[k] == k;
  int64_t per_snapshot = (int64_t)llround(m->snapshot_every / m->output_every);
  if (per_snapshot < 1) per_snapshot = 1;
  m->movie_fps = m->render_fps;
  if (!as_frames) m->movie_fps = (int)fmax(1.0, floor((double)m->render_fps / (double)per_snapshot + 0.5));
  if (m->fps) m->movie_fps = m->fps;
  m->wrote_frames = !as_frames || m->output_frames;
  crater_run_path(m->frames_dir, sizeof m->frames_dir, job->dir, as_frames ? CRATER_RUN_FRAMES : CRATER_RUN_SNAPSHOT_FRAMES);
  return m->wrote_frames ? crater_mkdir_p(m->frames_dir, err) : 0;
}

/* One colour range for the whole movie: the widest of the frames' automatic ranges, found
 * from the draw lists alone (no GL), so a grain's colour means the same value in every frame. */
static int movie_range(crater_rerender *job, crater_rerender_movie *m, crater_error *err) {
  m->movie_range = !m->per_frame_range && !(job->view.range_max > job->view.range_min) &&
                   job->view.color != COLOR_GENERATION && job->view.color != COLOR_CRITICALITY;
  if (!m->movie_range) return 0;
  crater_draw_list list;
  memset(&list, 0, sizeof list);
  crater_view probe = job->view;
  probe.aspect = (double)job->width / (double)job->height;
  double lo = INFINITY, hi = -INFINITY;
  int rc = 0;
  for (int64_t k = 0; k < m->n && !rc; k++) {
    progress(m, "colour range: snapshot %lld of %lld", (long long)k + 1, (long long)m->n);
    if (load(job, m->steps[k], err) || crater_draw_list_build(&job->snap, &probe, &list, err)) rc = -1;
    else lo = fmin(lo, list.bar.min), hi = fmax(hi, list.bar.max);
  }
  crater_draw_list_free(&list);
  if (!rc && hi > lo) job->view.range_min = lo, job->view.range_max = hi;
  return rc;
}

/* Every snapshot drawn into the movie (built beside the target, renamed over it only when
 * complete) and, when wanted, into the frames folder. */
static int draw_movie(crater_rerender *job, crater_rerender_movie *m, crater_error *err) {
  char movie_tmp[4500];
  snprintf(movie_tmp, sizeof movie_tmp, "%s.partial.mp4", m->target);
  crater_movie *movie = NULL;
  int rc = 0;
  m->frames = 0;
  for (int64_t k = 0; k < m->n && !rc; k++) {
    progress(m, "snapshot %lld of %lld", (long long)k + 1, (long long)m->n);
    if (load(job, m->steps[k], err) || draw(job, err)) rc = -1;
    else if (!movie && !(movie = crater_movie_open(movie_tmp, job->width, job->height, m->movie_fps, err))) rc = -1;
    else if (crater_movie_add_frame(movie, &job->image, err)) rc = -1;
    else if (m->wrote_frames) {
      char frame[4500], name[64];
      snprintf(frame, sizeof frame, "%s/%s", m->frames_dir, crater_run_step_name(name, sizeof name, CRATER_STEP_FRAME, k));
      if (crater_png_write(frame, &job->image, 0, 0, err)) rc = -1;
    }
    if (!rc) m->frames++;
  }
  if (movie) {
    crater_error close_err = {0};
    if (crater_movie_close(movie, rc ? NULL : &close_err) && !rc) {
      *err = close_err;
      rc = -1;
    }
    if (!rc && rename(movie_tmp, m->target) != 0) rc = crater_fail(err, 1, "%s: cannot write: %s", m->target, strerror(errno));
    if (rc) unlink(movie_tmp);
  }
  return rc;
}

int crater_rerender_all(crater_rerender *job, crater_rerender_movie *m, crater_error *err) {
  if (plan_frames(job, m, err) || movie_range(job, m, err)) return -1;
  return draw_movie(job, m, err);
}
