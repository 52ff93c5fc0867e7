/* Pieces of crater view shared between its files: text buffers, the run directory, the
 * render worker, picking and the in-memory PNG encoder. */
#ifndef CRATER_VIEWER_INTERNAL_H
#define CRATER_VIEWER_INTERNAL_H

#include <json-c/json.h>
#include <pthread.h>
#include <stddef.h>
#include <stdint.h>
#include <sys/types.h>

#include "media/media.h"
#include "render/render.h"
#include "util/util.h"

/* ---- a growable byte buffer (JSON bodies, PNG bytes) ---- */
typedef struct vbuf {
  char *data;
  size_t len, cap;
} vbuf;
void vbuf_append(vbuf *b, const void *bytes, size_t n);
void vbuf_printf(vbuf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* JSON bodies are built with json-c and written compact (no spaces), as the page reads them */
/* a number with the text %.9g gives, or NULL (null) when not finite */
json_object *vjson_number(double x);
/* appends o's compact text and releases o */
void vbuf_json(vbuf *b, json_object *o);
void vbuf_free(vbuf *b);
/* appends a string literal */
#define VSTR(b, literal) vbuf_append((b), (literal), sizeof(literal) - 1)

/* ---- the run directory (read only) ---- */
#define VIEWER_SNAPSHOT_CACHE 6

typedef struct viewer_snapshot {
  int64_t index;           /* output step N: snapshots/snapshot_%06d.vtp */
  time_t mtime;
  off_t size;
  long mtime_ns;
  crater_snapshot snap;
  int refs;                /* the cache's own reference plus users' */
  uint64_t last_use;
} viewer_snapshot;

typedef struct viewer_run {
  char dir[4096];
  char name[256];          /* the run folder's name */
  pthread_mutex_t lock;    /* guards everything below */
  /* step list, re-read when snapshots.pvd changes */
  time_t pvd_mtime;
  long pvd_mtime_ns;
  off_t pvd_size;
  int64_t steps;           /* snapshots listed */
  double *times;           /* (steps) */
  int64_t *numbers;        /* (steps) the output step of each, ascending */
  /* decoded snapshots */
  viewer_snapshot *cache[VIEWER_SNAPSHOT_CACHE];
  uint64_t clock;
  pthread_mutex_t load_lock; /* one load at a time */
} viewer_run;

int viewer_run_open(viewer_run *run, const char *dir, crater_error *err);
void viewer_run_close(viewer_run *run);
/* Re-reads the step list if the index changed; the step count after it. */
int64_t viewer_run_refresh(viewer_run *run);
/* The first listed output step after `step`, or -1. */
int64_t viewer_run_next_step(viewer_run *run, int64_t step);
/* JSON of the step list: {"run":..., "finished":..., "count": n, "times":[t...], "steps":[N...]} */
void viewer_run_steps_json(viewer_run *run, vbuf *out);
/* JSON of the plots: blows (crater depth per blow) and impact stress vs time */
void viewer_run_series_json(viewer_run *run, vbuf *out);
/* A decoded snapshot of output step `index` (one the list holds), shared: release it with viewer_snapshot_release.
 * NULL with a message (code 2: no such step; 1: unreadable file). */
viewer_snapshot *viewer_run_snapshot(viewer_run *run, int64_t index, crater_error *err);
/* The same, but when the step is not in the cache, abort_load(ctx) is asked just before
 * loading it; a yes returns NULL with *aborted = 1 (a request made stale while it waited). */
viewer_snapshot *viewer_run_snapshot_or_abort(viewer_run *run, int64_t index, int (*abort_load)(void *), void *ctx,
                                              int *aborted, crater_error *err);
/* JSON of a step's own figures (blow, time, crater depth, Br, counts) */
void viewer_snapshot_info_json(const viewer_snapshot *s, vbuf *out);
void viewer_snapshot_release(viewer_run *run, viewer_snapshot *s);

/* ---- what a frame or pick request asks for ---- */
typedef struct viewer_request {
  int64_t step;
  crater_view view;        /* colour, show, cut, camera */
  int min_generation;      /* particles of lower generation are left out */
  int width, height;       /* px */
  uint64_t client;         /* the page's id: its newer frames supersede its older ones */
} viewer_request;

/* Only the particles of generation >= min_generation (the arrays point into `out`'s own
 * allocation; free with crater_snapshot_free). */
void viewer_filter_snapshot(const crater_snapshot *in, int min_generation, crater_snapshot *out);

/* ---- picking: the particle under pixel (x, y) of the request's frame ---- */
typedef struct viewer_pick {
  int hit;                 /* 0 nothing, 1 a particle, 2 the hammer */
  int64_t index;           /* into the snapshot */
  int ghost;               /* 1: an intact grain drawn faint (show = fragments) */
  double distance;         /* m along the ray */
  double point[3];         /* where the ray meets it */
} viewer_pick;
int viewer_pick_particle(const crater_snapshot *snap, const viewer_request *req, double x, double y,
                         crater_draw_list *scratch, viewer_pick *out, crater_error *err);

/* ---- the render worker ---- */
typedef struct viewer_worker viewer_worker;
viewer_worker *viewer_worker_start(viewer_run *run, crater_error *err);
void viewer_worker_stop(viewer_worker *w);
/* Renders (or takes from the cache) the request's frame as PNG into png; render_ms gets the
 * time spent drawing it (0 from the cache) and encoding it, timing the stages as a
 * Server-Timing header value, and info the step's figures as JSON (viewer_snapshot_info_json),
 * so the page shows the numbers of the picture it shows. A request of a client that sent a
 * newer one while this one waited for its snapshot is answered 204 before loading it. Returns 200, 204
 * when a newer request of the same client superseded this one before it was drawn, 400 /
 * 404 with a message for a bad request, 500 / 503 for a failure. */
int viewer_worker_frame(viewer_worker *w, const viewer_request *req, vbuf *png, char *msg, size_t msg_size,
                        double *render_ms, char *timing, size_t timing_size, vbuf *info);
/* the last frames' render times, ms (median of the recent ones), for the log */
double viewer_worker_last_ms(viewer_worker *w);

/* ---- PNG into memory (RGB, fast settings) ---- */
int viewer_png_encode(const crater_image *img, vbuf *out, crater_error *err);

/* ---- the embedded page (generated at build time from src/view/page/) ---- */
typedef struct viewer_asset {
  const char *path;        /* "/", "/app.js", ... */
  const char *content_type;
  const unsigned char *data;
  size_t size;
} viewer_asset;
extern const viewer_asset viewer_assets[];
extern const size_t viewer_asset_count;

#endif
