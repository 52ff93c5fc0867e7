/* The render worker: one thread owns the one renderer (and its GL context) and draws frame
 * requests one at a time, oldest first.
 *
 * While a user drags, the page asks for a frame at every mouse move, far faster than frames
 * can be drawn. A request waits in the queue until the worker is free; a newer request from
 * the same client (the page's random id) takes the place of any of that client's requests
 * still waiting, which are answered 204 at once. So the worker only ever draws the newest
 * view of each page, and several pages share it fairly in arrival order.
 *
 * The worker hands back raw pixels; the request's own thread encodes the PNG, so encoding
 * one frame overlaps drawing the next. Finished PNGs are kept in a small cache keyed by the
 * whole request and the snapshot file's identity (a live run never changes a written step,
 * but a resumed one may). */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "view/viewer_internal.h"

#define PNG_CACHE_ENTRIES 24
#define PNG_CACHE_BYTES (48u << 20)
#define WAIT_SECONDS 120
#define TIMING_WINDOW 16

enum { JOB_QUEUED, JOB_RUNNING, JOB_DONE, JOB_SUPERSEDED };

typedef struct job {
  viewer_request req;
  viewer_snapshot *snap;   /* a reference the request holds */
  int state;
  int status;              /* HTTP status when done */
  char msg[1200];
  crater_image image;      /* the frame (worker-allocated) */
  double render_ms;
  crater_render_profile profile;
  struct job *next;
} job;

typedef struct cache_entry {
  char key[512];
  vbuf png;
  uint64_t last_use;
} cache_entry;

/* each client's newest request number: a request that is no longer its client's newest
 * when its snapshot would be loaded is stale */
#define CLIENTS 64
typedef struct client_seq {
  uint64_t client, seq, last_use;
} client_seq;

struct viewer_worker {
  viewer_run *run;
  client_seq clients[CLIENTS];
  pthread_t thread;
  pthread_mutex_t lock;
  pthread_cond_t wake, done;
  job *head, *tail;
  int stop;
  int started;             /* 1 ok, -1 failed (init_error) */
  crater_error init_error;

  /* the next step, loaded ahead on its own thread while the worker draws this one, so
   * playing through a run does not wait for each snapshot to be read */
  pthread_t prefetch_thread;
  pthread_cond_t prefetch_wake;
  int64_t prefetch_step;   /* -1: nothing to do */

  /* worker-thread only */
  crater_renderer *renderer;
  int width, height;

  cache_entry cache[PNG_CACHE_ENTRIES];
  uint64_t clock;
  double ms[TIMING_WINDOW];
  int ms_count;
};

static crater_renderer *make_renderer(int width, int height, crater_error *err) {
  crater_render_options opt = crater_render_default_options();
  opt.width = width;
  opt.height = height;
  return crater_renderer_create(&opt, err);
}

static void render_job(viewer_worker *w, job *j) {
  const viewer_request *req = &j->req;
  crater_error err = {0};
  double t0 = crater_wall_seconds();
  if (!w->renderer || w->width != req->width || w->height != req->height) {
    /* a new frame size needs new frame buffers: the renderer fixes its size */
    crater_renderer_destroy(w->renderer);
    w->renderer = make_renderer(req->width, req->height, &err);
    w->width = w->renderer ? req->width : 0;
    w->height = w->renderer ? req->height : 0;
    if (!w->renderer) {
      j->status = 500;
      snprintf(j->msg, sizeof j->msg, "renderer: %s", err.msg);
      return;
    }
  }
  if (crater_image_alloc(&j->image, req->width, req->height) != 0) {
    j->status = 500;
    snprintf(j->msg, sizeof j->msg, "out of memory for a %dx%d frame", req->width, req->height);
    return;
  }
  const crater_snapshot *snap = &j->snap->snap;
  crater_snapshot filtered;
  int filter = req->min_generation > 0;
  if (filter) {
    viewer_filter_snapshot(snap, req->min_generation, &filtered);
    snap = &filtered;
  }
  crater_view view = req->view;
  view.aspect = 0.0; /* the renderer's own */
  int rc = crater_render_frame(w->renderer, snap, &view, &j->image, &err);
  if (filter) crater_snapshot_free(&filtered);
  if (rc != 0) {
    crater_image_free(&j->image);
    j->status = err.code == 2 ? 400 : 500;
    snprintf(j->msg, sizeof j->msg, "%s", err.msg);
    return;
  }
  j->status = 200;
  j->render_ms = 1e3 * (crater_wall_seconds() - t0);
  j->profile = crater_renderer_profile(w->renderer);
  w->ms[w->ms_count++ % TIMING_WINDOW] = j->render_ms;
}

static void *worker_main(void *arg) {
  viewer_worker *w = arg;
  /* create the first renderer here: the GL context belongs to this thread, and a broken
   * setup (no shaders, no OSMesa) should stop `crater view` at once */
  crater_error err = {0};
  w->renderer = make_renderer(960, 540, &err);
  pthread_mutex_lock(&w->lock);
  if (w->renderer) {
    w->width = 960, w->height = 540;
    w->started = 1;
  } else {
    w->init_error = err;
    w->started = -1;
  }
  pthread_cond_broadcast(&w->done);
  if (w->started < 0) {
    pthread_mutex_unlock(&w->lock);
    return NULL;
  }
  for (;;) {
    while (!w->stop && !w->head) pthread_cond_wait(&w->wake, &w->lock);
    if (w->stop) break;
    job *j = w->head;
    w->head = j->next;
    if (!w->head) w->tail = NULL;
    j->next = NULL;
    j->state = JOB_RUNNING;
    pthread_mutex_unlock(&w->lock);
    render_job(w, j);
    pthread_mutex_lock(&w->lock);
    j->state = JOB_DONE;
    pthread_cond_broadcast(&w->done);
  }
  /* whatever still waits is answered */
  for (job *j = w->head; j; j = j->next) {
    j->state = JOB_DONE;
    j->status = 503;
    snprintf(j->msg, sizeof j->msg, "the server is stopping");
  }
  w->head = w->tail = NULL;
  pthread_cond_broadcast(&w->done);
  pthread_mutex_unlock(&w->lock);
  crater_renderer_destroy(w->renderer);
  w->renderer = NULL;
  return NULL;
}

static void *prefetch_main(void *arg) {
  viewer_worker *w = arg;
  pthread_mutex_lock(&w->lock);
  for (;;) {
    while (!w->stop && w->prefetch_step < 0) pthread_cond_wait(&w->prefetch_wake, &w->lock);
    if (w->stop) break;
    int64_t step = w->prefetch_step;
    w->prefetch_step = -1;
    pthread_mutex_unlock(&w->lock);
    crater_error err = {0};
    viewer_snapshot *s = step >= 0 ? viewer_run_snapshot(w->run, step, &err) : NULL;
    viewer_snapshot_release(w->run, s);
    pthread_mutex_lock(&w->lock);
  }
  pthread_mutex_unlock(&w->lock);
  return NULL;
}

viewer_worker *viewer_worker_start(viewer_run *run, crater_error *err) {
  viewer_worker *w = crater_calloc(1, sizeof *w);
  w->run = run;
  pthread_mutex_init(&w->lock, NULL);
  pthread_cond_init(&w->wake, NULL);
  pthread_cond_init(&w->done, NULL);
  pthread_cond_init(&w->prefetch_wake, NULL);
  w->prefetch_step = -1;
  if (pthread_create(&w->thread, NULL, worker_main, w) != 0) {
    crater_fail(err, 1, "cannot start the render thread: %s", strerror(errno));
    free(w);
    return NULL;
  }
  pthread_mutex_lock(&w->lock);
  while (!w->started) pthread_cond_wait(&w->done, &w->lock);
  pthread_mutex_unlock(&w->lock);
  if (w->started < 0) {
    pthread_join(w->thread, NULL);
    crater_fail(err, 1, "%s", w->init_error.msg);
    free(w);
    return NULL;
  }
  if (pthread_create(&w->prefetch_thread, NULL, prefetch_main, w) != 0) {
    crater_fail(err, 1, "cannot start the prefetch thread: %s", strerror(errno));
    pthread_mutex_lock(&w->lock);
    w->stop = 1;
    pthread_cond_broadcast(&w->wake);
    pthread_mutex_unlock(&w->lock);
    pthread_join(w->thread, NULL);
    free(w);
    return NULL;
  }
  return w;
}

void viewer_worker_stop(viewer_worker *w) {
  if (!w) return;
  pthread_mutex_lock(&w->lock);
  w->stop = 1;
  pthread_cond_broadcast(&w->wake);
  pthread_cond_broadcast(&w->prefetch_wake);
  pthread_mutex_unlock(&w->lock);
  pthread_join(w->thread, NULL);
  pthread_join(w->prefetch_thread, NULL);
  pthread_cond_destroy(&w->prefetch_wake);
  for (int k = 0; k < PNG_CACHE_ENTRIES; k++) vbuf_free(&w->cache[k].png);
  pthread_mutex_destroy(&w->lock);
  pthread_cond_destroy(&w->wake);
  pthread_cond_destroy(&w->done);
  free(w);
}

static void request_key(const viewer_request *r, const viewer_snapshot *s, char *key, size_t n) {
  const crater_view *v = &r->view;
  snprintf(key, n, "%lld/%lld.%ld.%lld/%dx%d/c%d/s%d/g%d/cut%d,%.17g/cam%.17g,%.17g,%.17g/o%d/f%d",
           (long long)r->step, (long long)s->mtime, s->mtime_ns, (long long)s->size, r->width, r->height,
           v->color, v->show, r->min_generation, v->cut, v->cut_angle, v->azimuth, v->elevation,
           v->distance, v->overlay, v->chains);
}

static int cache_get(viewer_worker *w, const char *key, vbuf *png) {
  int found = 0;
  pthread_mutex_lock(&w->lock);
  for (int k = 0; k < PNG_CACHE_ENTRIES; k++) {
    cache_entry *e = &w->cache[k];
    if (e->png.len && !strcmp(e->key, key)) {
      vbuf_append(png, e->png.data, e->png.len);
      e->last_use = ++w->clock;
      found = 1;
      break;
    }
  }
  pthread_mutex_unlock(&w->lock);
  return found;
}

static void cache_put(viewer_worker *w, const char *key, const vbuf *png) {
  pthread_mutex_lock(&w->lock);
  int slot = 0;
  for (int k = 0; k < PNG_CACHE_ENTRIES; k++) {
    if (!w->cache[k].png.len) {
      slot = k;
      break;
    }
    if (w->cache[k].last_use < w->cache[slot].last_use) slot = k;
  }
  cache_entry *e = &w->cache[slot];
  e->png.len = 0;
  vbuf_append(&e->png, png->data, png->len);
  snprintf(e->key, sizeof e->key, "%s", key);
  e->last_use = ++w->clock;
  /* keep the cache's memory bounded */
  size_t total = 0;
  for (int k = 0; k < PNG_CACHE_ENTRIES; k++) total += w->cache[k].png.cap;
  while (total > PNG_CACHE_BYTES) {
    int oldest = -1;
    for (int k = 0; k < PNG_CACHE_ENTRIES; k++)
      if (k != slot && w->cache[k].png.len && (oldest < 0 || w->cache[k].last_use < w->cache[oldest].last_use))
        oldest = k;
    if (oldest < 0) break;
    total -= w->cache[oldest].png.cap;
    vbuf_free(&w->cache[oldest].png);
  }
  pthread_mutex_unlock(&w->lock);
}

/* the request number of this client's new request */
static uint64_t client_next(viewer_worker *w, uint64_t client) {
  pthread_mutex_lock(&w->lock);
  int slot = 0;
  for (int k = 0; k < CLIENTS; k++) {
    if (w->clients[k].last_use && w->clients[k].client == client) {
      slot = k;
      goto found;
    }
    if (w->clients[k].last_use < w->clients[slot].last_use) slot = k;
  }
  w->clients[slot].client = client;
  w->clients[slot].seq = 0;
found:
  w->clients[slot].last_use = ++w->clock;
  uint64_t seq = ++w->clients[slot].seq;
  pthread_mutex_unlock(&w->lock);
  return seq;
}

typedef struct stale_check {
  viewer_worker *w;
  uint64_t client, seq;
} stale_check;

static int is_stale(void *ctx) {
  stale_check *c = ctx;
  int stale = 0;
  pthread_mutex_lock(&c->w->lock);
  for (int k = 0; k < CLIENTS; k++)
    if (c->w->clients[k].last_use && c->w->clients[k].client == c->client) stale = c->w->clients[k].seq != c->seq;
  pthread_mutex_unlock(&c->w->lock);
  return stale;
}

int viewer_worker_frame(viewer_worker *w, const viewer_request *req, vbuf *png, char *msg, size_t msg_size,
                        double *render_ms, char *timing, size_t timing_size, vbuf *info) {
  crater_error err = {0};
  *render_ms = 0.0;
  snprintf(timing, timing_size, "cache;dur=0");
  stale_check stale = {w, req->client, client_next(w, req->client)};
  int aborted = 0;
  viewer_snapshot *snap = viewer_run_snapshot_or_abort(w->run, req->step, is_stale, &stale, &aborted, &err);
  if (!snap) {
    if (aborted) {
      snprintf(msg, msg_size, "superseded by a newer request");
      return 204;
    }
    snprintf(msg, msg_size, "%s", err.msg);
    return err.code == 2 ? 404 : 500;
  }
  viewer_snapshot_info_json(snap, info);
  int64_t next = viewer_run_next_step(w->run, req->step);
  pthread_mutex_lock(&w->lock);
  w->prefetch_step = next;
  pthread_cond_signal(&w->prefetch_wake);
  pthread_mutex_unlock(&w->lock);
  char key[512];
  request_key(req, snap, key, sizeof key);
  if (cache_get(w, key, png)) {
    viewer_snapshot_release(w->run, snap);
    return 200;
  }

  job *j = crater_calloc(1, sizeof *j);
  j->req = *req;
  j->snap = snap;
  pthread_mutex_lock(&w->lock);
  /* supersede this client's requests that have not started */
  job **link = &w->head;
  w->tail = NULL;
  while (*link) {
    job *q = *link;
    if (q->req.client == req->client) {
      *link = q->next;
      q->next = NULL;
      q->state = JOB_SUPERSEDED;
      q->status = 204;
      continue;
    }
    w->tail = q;
    link = &q->next;
  }
  if (w->tail) w->tail->next = j;
  else w->head = j;
  w->tail = j;
  pthread_cond_broadcast(&w->done);
  pthread_cond_signal(&w->wake);
  struct timespec deadline;
  clock_gettime(CLOCK_REALTIME, &deadline);
  deadline.tv_sec += WAIT_SECONDS;
  int timed_out = 0;
  while (j->state == JOB_QUEUED || j->state == JOB_RUNNING) {
    if (pthread_cond_timedwait(&w->done, &w->lock, &deadline) == ETIMEDOUT) {
      timed_out = 1;
      break;
    }
  }
  if (timed_out) {
    if (j->state == JOB_QUEUED) {
      /* take it out of the queue: nobody waits for it */
      job **l = &w->head;
      w->tail = NULL;
      while (*l) {
        if (*l == j) {
          *l = j->next;
          continue;
        }
        w->tail = *l;
        l = &(*l)->next;
      }
    } else {
      /* the worker still holds it: leave it; wait for it to finish to free it */
      while (j->state == JOB_RUNNING) pthread_cond_wait(&w->done, &w->lock);
    }
    pthread_mutex_unlock(&w->lock);
    crater_image_free(&j->image);
    viewer_snapshot_release(w->run, snap);
    free(j);
    snprintf(msg, msg_size, "the renderer is busy: no frame within %d s", WAIT_SECONDS);
    return 503;
  }
  pthread_mutex_unlock(&w->lock);

  int status = j->status;
  if (status == 200) {
    double t0 = crater_wall_seconds();
    int rc = viewer_png_encode(&j->image, png, &err);
    double png_ms = 1e3 * (crater_wall_seconds() - t0);
    *render_ms = j->render_ms + png_ms;
    snprintf(timing, timing_size, "render;dur=%.1f, build;dur=%.1f, gl;dur=%.1f, readback;dur=%.1f, overlay;dur=%.1f, png;dur=%.1f",
             j->render_ms, j->profile.build_ms, j->profile.gl_ms, j->profile.readback_ms, j->profile.overlay_ms, png_ms);
    if (rc != 0) {
      status = 500;
      snprintf(msg, msg_size, "%s", err.msg);
    } else {
      cache_put(w, key, png);
    }
  } else if (status == 204) {
    snprintf(msg, msg_size, "superseded by a newer request");
  } else {
    snprintf(msg, msg_size, "%s", j->msg);
  }
  crater_image_free(&j->image);
  viewer_snapshot_release(w->run, snap);
  free(j);
  return status;
}

double viewer_worker_last_ms(viewer_worker *w) {
  pthread_mutex_lock(&w->lock);
  double v = w->ms_count ? w->ms[(w->ms_count - 1) % TIMING_WINDOW] : NAN;
  pthread_mutex_unlock(&w->lock);
  return v;
}
