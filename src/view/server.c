/* The HTTP side of crater view (libmicrohttpd, one thread per connection, so a slow client
 * holds only its own thread and a frame request can simply wait for the render worker).
 *
 * Hostile input is the normal case for a server, even on loopback: every route is a fixed
 * string, a request names no path (steps are integers), every parameter is known to its
 * route, appears once and is parsed whole and range-checked, and any failure is a 4xx
 * with a one-line message while the server goes on. On a loopback address a request whose
 * Host is not a loopback name is refused, so a web page elsewhere cannot reach the server
 * through DNS rebinding. */
#define _POSIX_C_SOURCE 200809L
#include <arpa/inet.h>
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <microhttpd.h>
#include <netinet/in.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>

#include "view/viewer.h"
#include "view/viewer_internal.h"

#define MAX_PARAMS 24
#define MAX_VALUE_CHARS 40
#define MAX_CONNECTIONS 128
#define CONNECTION_TIMEOUT_S 15
/* A client has this long to send a whole request (line and headers), counted from the
 * connection or from its last response. libmicrohttpd's timeout is an idle timeout, reset by
 * every byte: 128 clients trickling a header line a second would hold every connection
 * for ever. */
#define REQUEST_DEADLINE_S 8.0

/* A connection, as the deadline's reaper sees it. */
typedef struct conn_slot {
  int fd;
  int busy;             /* a request is being answered: no deadline */
  int reaped;
  double since;         /* wall seconds: the connection opened or its last response ended */
  struct conn_slot *prev, *next;
} conn_slot;

struct crater_viewer {
  viewer_run run;
  viewer_worker *worker;
  struct MHD_Daemon *daemon;
  int port;
  int loopback;
  int log;
  char url[128];
  /* the request deadline */
  pthread_mutex_t conns_lock;
  pthread_cond_t reaper_wake;
  conn_slot *conns;
  pthread_t reaper;
  int reaper_running, stopping;
};

crater_viewer_options crater_viewer_default_options(void) {
  crater_viewer_options o;
  memset(&o, 0, sizeof o);
  o.bind = "127.0.0.1";
  o.port = 8080;
  return o;
}

/* ---- query parameters ---- */
typedef struct params {
  const char *key[MAX_PARAMS];
  const char *value[MAX_PARAMS];
  int count;
  int overflow;
  char error[256];
} params;

static enum MHD_Result collect(void *cls, enum MHD_ValueKind kind, const char *key, const char *value) {
  (void)kind;
  params *p = cls;
  if (p->count >= MAX_PARAMS) {
    p->overflow = 1;
    return MHD_NO;
  }
  p->key[p->count] = key;
  p->value[p->count] = value;
  p->count++;
  return MHD_YES;
}

static int fail(params *p, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static int fail(params *p, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(p->error, sizeof p->error, fmt, ap);
  va_end(ap);
  return -1;
}

/* a printable, shortened copy of untrusted text for messages */
static const char *quote(const char *s, char *buf, size_t n) {
  size_t k = 0;
  for (; s && *s && k + 4 < n; s++) buf[k++] = isprint((unsigned char)*s) ? *s : '?';
  if (s && *s) buf[k++] = '.', buf[k++] = '.', buf[k++] = '.';
  buf[k] = '\0';
  return buf;
}

/* every key must be one of `allowed` (NULL-terminated) and appear once, with a value */
static int check_keys(params *p, const char *const *allowed) {
  char q[64];
  if (p->overflow) return fail(p, "too many parameters (at most %d)", MAX_PARAMS);
  for (int i = 0; i < p->count; i++) {
    int known = 0;
    for (const char *const *a = allowed; *a; a++)
      if (!strcmp(p->key[i], *a)) known = 1;
    if (!known) return fail(p, "unknown parameter '%s'", quote(p->key[i], q, sizeof q));
    for (int k = 0; k < i; k++)
      if (!strcmp(p->key[i], p->key[k])) return fail(p, "parameter '%s' given twice", p->key[i]);
    if (!p->value[i] || !*p->value[i]) return fail(p, "parameter '%s' has no value", p->key[i]);
    if (strlen(p->value[i]) > MAX_VALUE_CHARS)
      return fail(p, "parameter '%s': value too long (at most %d characters)", p->key[i], MAX_VALUE_CHARS);
  }
  return 0;
}

static const char *get(const params *p, const char *key) {
  for (int i = 0; i < p->count; i++)
    if (!strcmp(p->key[i], key)) return p->value[i];
  return NULL;
}

/* an integer in [lo, hi]: optional '-', digits only */
static int param_int(params *p, const char *key, int required, int64_t lo, int64_t hi, int64_t *out) {
  const char *v = get(p, key);
  char q[64];
  if (!v) return required ? fail(p, "missing parameter '%s'", key) : 0;
  const char *d = v + (*v == '-');
  if (!*d || strspn(d, "0123456789") != strlen(d) || strlen(d) > 18)
    return fail(p, "%s: not an integer: '%s'", key, quote(v, q, sizeof q));
  long long x = strtoll(v, NULL, 10);
  if (x < lo || x > hi) return fail(p, "%s: %lld is out of range [%lld, %lld]", key, x, (long long)lo, (long long)hi);
  *out = x;
  return 0;
}

/* a finite decimal number in [lo, hi]: digits, sign, point and exponent only (no nan, inf
 * or hex) */
static int param_real(params *p, const char *key, int required, double lo, double hi, double *out) {
  const char *v = get(p, key);
  char q[64];
  if (!v) return required ? fail(p, "missing parameter '%s'", key) : 0;
  char *end;
  errno = 0;
  double x = strtod(v, &end);
  if (strspn(v, "0123456789+-.eE") != strlen(v) || *end || end == v || errno == ERANGE || !isfinite(x))
    return fail(p, "%s: not a finite number: '%s'", key, quote(v, q, sizeof q));
  if (x < lo || x > hi) return fail(p, "%s: %g is out of range [%g, %g]", key, x, lo, hi);
  *out = x;
  return 0;
}

static int param_word(params *p, const char *key, const char *const *words, int *out) {
  const char *v = get(p, key);
  char q[64], list[256] = "";
  if (!v) return 0;
  for (int k = 0; words[k]; k++) {
    if (!strcmp(v, words[k])) {
      *out = k;
      return 0;
    }
    size_t used = strlen(list);
    snprintf(list + used, sizeof list - used, "%s%s", k ? ", " : "", words[k]);
  }
  return fail(p, "%s: '%s' is not one of %s", key, quote(v, q, sizeof q), list);
}

static const char *const COLOR_WORDS[] = {"generation", "stress", "criticality", "speed", "displacement", NULL};
static const char *const SHOW_WORDS[] = {"all", "fragments", NULL};
static const char *const ON_OFF_WORDS[] = {"0", "1", NULL};

/* the view of /api/frame and /api/pick */
static int parse_view(params *p, viewer_request *r) {
  memset(r, 0, sizeof *r);
  r->view = crater_view_default();
  int64_t step = 0, w = 0, h = 0, mingen = 0, cid = 0;
  int cut = 1, overlay = 1, chains = 0;
  if (param_int(p, "step", 1, 0, INT32_MAX, &step) || param_int(p, "w", 1, 16, 2560, &w) ||
      param_int(p, "h", 1, 16, 1600, &h) || param_word(p, "color", COLOR_WORDS, &r->view.color) ||
      param_word(p, "show", SHOW_WORDS, &r->view.show) || param_word(p, "cut", ON_OFF_WORDS, &cut) ||
      param_word(p, "overlay", ON_OFF_WORDS, &overlay) || param_word(p, "chains", ON_OFF_WORDS, &chains) ||
      param_real(p, "cut_angle", 0, -360.0, 360.0, &r->view.cut_angle) ||
      param_real(p, "az", 0, -3600.0, 3600.0, &r->view.azimuth) ||
      param_real(p, "el", 0, -89.0, 89.0, &r->view.elevation) ||
      param_real(p, "dist", 0, 0.05, 1000.0, &r->view.distance) ||
      param_int(p, "mingen", 0, 0, 64, &mingen) || param_int(p, "cid", 0, 0, (int64_t)1 << 53, &cid))
    return -1;
  if (w * h > 2560 * 1440) return fail(p, "w x h: %lld pixels is more than %d", (long long)(w * h), 2560 * 1440);
  r->step = step;
  r->width = (int)w;
  r->height = (int)h;
  r->min_generation = (int)mingen;
  r->client = (uint64_t)cid;
  r->view.cut = cut;
  r->view.overlay = overlay;
  r->view.chains = chains;
  return 0;
}

/* ---- responses ---- */
static enum MHD_Result respond(struct MHD_Connection *c, unsigned status, const char *type, void *body,
                               size_t size, int owned) {
  struct MHD_Response *r = MHD_create_response_from_buffer(size, body, owned ? MHD_RESPMEM_MUST_FREE
                                                                             : MHD_RESPMEM_PERSISTENT);
  if (!r) {
    if (owned) free(body);
    return MHD_NO;
  }
  if (type) MHD_add_response_header(r, "Content-Type", type);
  MHD_add_response_header(r, "Cache-Control", "no-store");
  MHD_add_response_header(r, "X-Content-Type-Options", "nosniff");
  MHD_add_response_header(r, "Content-Security-Policy",
                          "default-src 'self'; img-src 'self' blob: data:; style-src 'self' 'unsafe-inline'");
  enum MHD_Result rc = MHD_queue_response(c, status, r);
  MHD_destroy_response(r);
  return rc;
}

static enum MHD_Result respond_text(struct MHD_Connection *c, unsigned status, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static enum MHD_Result respond_text(struct MHD_Connection *c, unsigned status, const char *fmt, ...) {
  char buf[1400];
  va_list ap;
  va_start(ap, fmt);
  int n = vsnprintf(buf, sizeof buf - 1, fmt, ap);
  va_end(ap);
  if (n < 0) n = 0;
  if ((size_t)n > sizeof buf - 2) n = (int)sizeof buf - 2;
  buf[n++] = '\n';
  buf[n] = '\0';
  return respond(c, status, "text/plain; charset=utf-8", crater_strdup(buf), (size_t)n, 1);
}

static enum MHD_Result respond_json(struct MHD_Connection *c, vbuf *b) {
  if (!b->data) VSTR(b, "{}");
  size_t len = b->len;
  char *data = b->data;
  b->data = NULL;
  b->len = b->cap = 0;
  return respond(c, 200, "application/json", data, len, 1);
}

/* Host must name a loopback address when the server listens on one */
static int host_allowed(struct MHD_Connection *c, const crater_viewer *v) {
  if (!v->loopback) return 1;
  const char *host = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Host");
  if (!host) return 1; /* HTTP/1.0 without Host: not a browser */
  char name[256];
  size_t len = strlen(host);
  if (len >= sizeof name) return 0;
  memcpy(name, host, len + 1);
  /* strip the port */
  char *colon = strrchr(name, ':');
  if (colon && (name[0] != '[' || colon > strchr(name, ']'))) *colon = '\0';
  /* numeric loopback addresses only: a name like 127.example.com is anyone's */
  struct in_addr a;
  if (inet_pton(AF_INET, name, &a) == 1) return (ntohl(a.s_addr) >> 24) == 127;
  return !strcmp(name, "localhost") || !strcmp(name, "[::1]");
}

/* ---- routes ---- */
static const char *const STEPS_KEYS[] = {NULL};
static const char *const INFO_KEYS[] = {"step", NULL};
static const char *const FRAME_KEYS[] = {"step", "w", "h", "color", "show", "cut", "cut_angle", "az", "el",
                                         "dist", "mingen", "cid", "overlay", "chains", NULL};
static const char *const PICK_KEYS[] = {"step", "w", "h", "color", "show", "cut", "cut_angle", "az", "el",
                                        "dist", "mingen", "cid", "overlay", "chains", "x", "y", NULL};

void viewer_snapshot_info_json(const viewer_snapshot *vs, vbuf *b) {
  const crater_snapshot *s = &vs->snap;
  json_object *j = json_object_new_object();
  json_object_object_add(j, "step", json_object_new_int64(vs->index));
  json_object_object_add(j, "output_step", json_object_new_int64(s->step));
  json_object_object_add(j, "time", vjson_number(s->time));
  json_object_object_add(j, "blow", json_object_new_int(s->blow));
  json_object_object_add(j, "blows", json_object_new_int(s->blows));
  json_object_object_add(j, "drop_height", vjson_number(s->drop_height));
  json_object_object_add(j, "crater_depth", vjson_number(s->crater_depth));
  json_object_object_add(j, "br", vjson_number(s->br));
  json_object_object_add(j, "particles", json_object_new_int64(s->count));
  json_object_object_add(j, "fragments", json_object_new_int64(s->n_fragments));
  vbuf_json(b, j);
}

static enum MHD_Result route_pick(crater_viewer *v, struct MHD_Connection *c, params *p) {
  viewer_request req;
  double x = 0.0, y = 0.0;
  if (check_keys(p, PICK_KEYS) || parse_view(p, &req) || param_real(p, "x", 1, 0.0, req.width, &x) ||
      param_real(p, "y", 1, 0.0, req.height, &y))
    return respond_text(c, 400, "bad request: %s", p->error);
  crater_error err = {0};
  viewer_snapshot *vs = viewer_run_snapshot(&v->run, req.step, &err);
  if (!vs) return respond_text(c, err.code == 2 ? 404 : 500, "%s", err.msg);
  const crater_snapshot *s = &vs->snap;
  crater_snapshot filtered;
  int filter = req.min_generation > 0;
  if (filter) {
    viewer_filter_snapshot(s, req.min_generation, &filtered);
    s = &filtered;
  }
  crater_draw_list list;
  memset(&list, 0, sizeof list);
  viewer_pick pick;
  int rc = viewer_pick_particle(s, &req, x, y, &list, &pick, &err);
  crater_draw_list_free(&list);
  vbuf b = {0};
  if (rc == 0) {
    json_object *j = json_object_new_object();
    json_object_object_add(j, "step", json_object_new_int64(req.step));
    json_object_object_add(j, "hit", pick.hit == 1 ? json_object_new_string("particle")
                                     : pick.hit == 2 ? json_object_new_string("hammer") : NULL);
    if (pick.hit == 1) {
      int64_t i = pick.index;
      double speed = s->velocity ? sqrt(s->velocity[3 * i] * s->velocity[3 * i] +
                                        s->velocity[3 * i + 1] * s->velocity[3 * i + 1] +
                                        s->velocity[3 * i + 2] * s->velocity[3 * i + 2])
                                 : NAN;
      double disp = s->displacement ? sqrt(s->displacement[3 * i] * s->displacement[3 * i] +
                                           s->displacement[3 * i + 1] * s->displacement[3 * i + 1] +
                                           s->displacement[3 * i + 2] * s->displacement[3 * i + 2])
                                    : NAN;
      json_object_object_add(j, "id", json_object_new_int64(s->id ? s->id[i] : i));
      json_object_object_add(j, "generation", json_object_new_int(s->generation ? s->generation[i] : 0));
      json_object_object_add(j, "parent", json_object_new_int64(s->parent ? s->parent[i] : -1));
      json_object_object_add(j, "ghost", json_object_new_boolean(pick.ghost));
      json_object_object_add(j, "diameter", vjson_number(2.0 * s->radius[i]));
      json_object_object_add(j, "stress", vjson_number(s->stress ? s->stress[i] : NAN));
      json_object_object_add(j, "criticality", vjson_number(s->criticality ? s->criticality[i] : NAN));
      json_object_object_add(j, "speed", vjson_number(speed));
      json_object_object_add(j, "displacement", vjson_number(disp));
      json_object *position = json_object_new_array();
      for (int k = 0; k < 3; k++) json_object_array_add(position, vjson_number(s->position[3 * i + k]));
      json_object_object_add(j, "position", position);
    }
    vbuf_json(&b, j);
  }
  if (filter) crater_snapshot_free(&filtered);
  viewer_snapshot_release(&v->run, vs);
  if (rc != 0) {
    vbuf_free(&b);
    return respond_text(c, err.code == 2 ? 400 : 500, "%s", err.msg);
  }
  return respond_json(c, &b);
}

static enum MHD_Result route(crater_viewer *v, struct MHD_Connection *c, const char *url) {
  params p;
  memset(&p, 0, sizeof p);
  MHD_get_connection_values(c, MHD_GET_ARGUMENT_KIND, collect, &p);

  for (size_t k = 0; k < viewer_asset_count; k++) {
    const viewer_asset *a = &viewer_assets[k];
    if (strcmp(url, a->path)) continue;
    if (check_keys(&p, STEPS_KEYS)) return respond_text(c, 400, "bad request: %s", p.error);
    return respond(c, 200, a->content_type, (void *)a->data, a->size, 0);
  }
  if (!strcmp(url, "/api/steps")) {
    if (check_keys(&p, STEPS_KEYS)) return respond_text(c, 400, "bad request: %s", p.error);
    vbuf b = {0};
    viewer_run_steps_json(&v->run, &b);
    return respond_json(c, &b);
  }
  if (!strcmp(url, "/api/series")) {
    if (check_keys(&p, STEPS_KEYS)) return respond_text(c, 400, "bad request: %s", p.error);
    vbuf b = {0};
    viewer_run_series_json(&v->run, &b);
    return respond_json(c, &b);
  }
  if (!strcmp(url, "/api/info")) {
    int64_t step = 0;
    if (check_keys(&p, INFO_KEYS) || param_int(&p, "step", 1, 0, INT32_MAX, &step))
      return respond_text(c, 400, "bad request: %s", p.error);
    crater_error err = {0};
    viewer_snapshot *vs = viewer_run_snapshot(&v->run, step, &err);
    if (!vs) return respond_text(c, err.code == 2 ? 404 : 500, "%s", err.msg);
    vbuf b = {0};
    viewer_snapshot_info_json(vs, &b);
    viewer_snapshot_release(&v->run, vs);
    return respond_json(c, &b);
  }
  if (!strcmp(url, "/api/frame")) {
    viewer_request req;
    if (check_keys(&p, FRAME_KEYS) || parse_view(&p, &req)) return respond_text(c, 400, "bad request: %s", p.error);
    vbuf png = {0};
    char msg[1200] = "";
    double render_ms = 0.0;
    char timing[256];
    vbuf info = {0};
    int status = viewer_worker_frame(v->worker, &req, &png, msg, sizeof msg, &render_ms, timing, sizeof timing, &info);
    if (status == 200) {
      struct MHD_Response *r = MHD_create_response_from_buffer(png.len, png.data, MHD_RESPMEM_MUST_FREE);
      if (!r) {
        vbuf_free(&png);
        vbuf_free(&info);
        return MHD_NO;
      }
      MHD_add_response_header(r, "Content-Type", "image/png");
      MHD_add_response_header(r, "Cache-Control", "no-store");
      MHD_add_response_header(r, "X-Content-Type-Options", "nosniff");
      MHD_add_response_header(r, "Server-Timing", timing);
      if (info.data) MHD_add_response_header(r, "X-Crater-Step", info.data);
      vbuf_free(&info);
      enum MHD_Result rc = MHD_queue_response(c, 200, r);
      MHD_destroy_response(r);
      return rc;
    }
    vbuf_free(&png);
    vbuf_free(&info);
    if (status == 204) return respond(c, 204, NULL, (void *)"", 0, 0);
    return respond_text(c, (unsigned)status, "%s", msg);
  }
  if (!strcmp(url, "/api/pick")) return route_pick(v, c, &p);
  char q[80];
  return respond_text(c, 404, "not found: %s (the routes are /, /app.js, /style.css, /api/steps, /api/info, "
                              "/api/frame, /api/pick, /api/series)", quote(url, q, sizeof q));
}

/* ---- the request deadline ---- */

static conn_slot *slot_of(struct MHD_Connection *c) {
  const union MHD_ConnectionInfo *info = MHD_get_connection_info(c, MHD_CONNECTION_INFO_SOCKET_CONTEXT);
  return info ? info->socket_context : NULL;
}

static void set_busy(crater_viewer *v, struct MHD_Connection *c, int busy) {
  conn_slot *slot = slot_of(c);
  if (!slot) return;
  pthread_mutex_lock(&v->conns_lock);
  slot->busy = busy;
  slot->since = crater_wall_seconds();
  pthread_mutex_unlock(&v->conns_lock);
}

static void on_connection(void *cls, struct MHD_Connection *c, void **socket_context,
                          enum MHD_ConnectionNotificationCode code) {
  crater_viewer *v = cls;
  pthread_mutex_lock(&v->conns_lock);
  if (code == MHD_CONNECTION_NOTIFY_STARTED) {
    const union MHD_ConnectionInfo *info = MHD_get_connection_info(c, MHD_CONNECTION_INFO_CONNECTION_FD);
    conn_slot *slot = calloc(1, sizeof *slot);
    if (slot && info) {
      slot->fd = info->connect_fd;
      slot->since = crater_wall_seconds();
      slot->next = v->conns;
      if (v->conns) v->conns->prev = slot;
      v->conns = slot;
    } else {
      free(slot);
      slot = NULL;
    }
    *socket_context = slot;
  } else if (*socket_context) { /* closed: before libmicrohttpd closes the socket */
    conn_slot *slot = *socket_context;
    if (slot->prev) slot->prev->next = slot->next;
    else v->conns = slot->next;
    if (slot->next) slot->next->prev = slot->prev;
    free(slot);
    *socket_context = NULL;
  }
  pthread_mutex_unlock(&v->conns_lock);
}

static void on_completed(void *cls, struct MHD_Connection *c, void **state, enum MHD_RequestTerminationCode toe) {
  (void)state;
  (void)toe;
  set_busy(cls, c, 0);
}

/* Once a second: shuts down the sockets of connections past their deadline, which ends
 * them in their own threads as if the client had gone. */
static void *reaper_main(void *arg) {
  crater_viewer *v = arg;
  pthread_mutex_lock(&v->conns_lock);
  while (!v->stopping) {
    struct timespec at;
    clock_gettime(CLOCK_REALTIME, &at);
    at.tv_sec += 1;
    pthread_cond_timedwait(&v->reaper_wake, &v->conns_lock, &at);
    double now = crater_wall_seconds();
    for (conn_slot *slot = v->conns; slot; slot = slot->next)
      if (!slot->busy && !slot->reaped && now - slot->since > REQUEST_DEADLINE_S) {
        shutdown(slot->fd, SHUT_RDWR);
        slot->reaped = 1;
      }
  }
  pthread_mutex_unlock(&v->conns_lock);
  return NULL;
}

static enum MHD_Result on_request(void *cls, struct MHD_Connection *c, const char *url, const char *method,
                                  const char *version, const char *upload_data, size_t *upload_size,
                                  void **state) {
  (void)version;
  (void)upload_data;
  crater_viewer *v = cls;
  static int marker;
  if (!*state) {
    *state = &marker;
    set_busy(v, c, 1);
    if (strcmp(method, "GET") && strcmp(method, "HEAD")) {
      struct MHD_Response *r = MHD_create_response_from_buffer(strlen("method not allowed: only GET\n"),
                                                               (void *)"method not allowed: only GET\n",
                                                               MHD_RESPMEM_PERSISTENT);
      MHD_add_response_header(r, "Allow", "GET, HEAD");
      MHD_add_response_header(r, "Content-Type", "text/plain; charset=utf-8");
      enum MHD_Result rc = MHD_queue_response(c, 405, r);
      MHD_destroy_response(r);
      return rc;
    }
    if (*upload_size) return respond_text(c, 400, "bad request: a GET has no body");
    if (!host_allowed(c, v)) return respond_text(c, 403, "forbidden: Host is not a loopback address");
  }
  if (*upload_size) {
    *upload_size = 0; /* discard */
    return MHD_YES;
  }
  double t0 = crater_wall_seconds();
  enum MHD_Result rc = route(v, c, url);
  if (v->log) {
    char q[120];
    fprintf(stderr, "crater view: %s %s %.1f ms\n", method, quote(url, q, sizeof q), 1e3 * (crater_wall_seconds() - t0));
  }
  return rc;
}

/* %XX decoding of the path and the query, as libmicrohttpd's own, except that %00 becomes
 * DEL: a NUL would end the C string early, so "/app.js%00.png" would read as "/app.js" */
static size_t unescape(void *cls, struct MHD_Connection *c, char *s) {
  (void)cls;
  (void)c;
  char *out = s;
  for (const char *in = s; *in;) {
    if (in[0] == '%' && isxdigit((unsigned char)in[1]) && isxdigit((unsigned char)in[2])) {
      char hex[3] = {in[1], in[2], 0};
      int byte = (int)strtol(hex, NULL, 16);
      *out++ = byte ? (char)byte : 0x7f;
      in += 3;
    } else {
      *out++ = *in++;
    }
  }
  *out = '\0';
  return (size_t)(out - s);
}

static void on_log(void *cls, const char *fmt, va_list ap) {
  crater_viewer *v = cls;
  if (!v->log) return;
  fprintf(stderr, "crater view: microhttpd: ");
  vfprintf(stderr, fmt, ap);
}

crater_viewer *crater_viewer_start(const crater_viewer_options *opt_in, crater_error *err) {
  crater_viewer_options opt = opt_in ? *opt_in : crater_viewer_default_options();
  if (!opt.bind) opt.bind = "127.0.0.1";
  if (opt.port < 0 || opt.port > 65535) return crater_fail(err, 2, "port %d out of range [0, 65535]", opt.port), NULL;
  struct sockaddr_in a4;
  struct sockaddr_in6 a6;
  memset(&a4, 0, sizeof a4);
  memset(&a6, 0, sizeof a6);
  int ipv6 = 0;
  if (inet_pton(AF_INET, opt.bind, &a4.sin_addr) == 1) {
    a4.sin_family = AF_INET;
    a4.sin_port = htons((uint16_t)opt.port);
  } else if (inet_pton(AF_INET6, opt.bind, &a6.sin6_addr) == 1) {
    ipv6 = 1;
    a6.sin6_family = AF_INET6;
    a6.sin6_port = htons((uint16_t)opt.port);
  } else {
    return crater_fail(err, 2, "--bind %s: not a numeric IPv4 or IPv6 address (e.g. 127.0.0.1, ::1, 0.0.0.0)",
                       opt.bind), NULL;
  }

  crater_viewer *v = crater_calloc(1, sizeof *v);
  v->log = opt.log;
  v->loopback = ipv6 ? IN6_IS_ADDR_LOOPBACK(&a6.sin6_addr) : (ntohl(a4.sin_addr.s_addr) >> 24) == 127;
  if (viewer_run_open(&v->run, opt.dir, err) != 0) {
    free(v);
    return NULL;
  }
  v->worker = viewer_worker_start(&v->run, err);
  if (!v->worker) {
    viewer_run_close(&v->run);
    free(v);
    return NULL;
  }
  pthread_mutex_init(&v->conns_lock, NULL);
  pthread_cond_init(&v->reaper_wake, NULL);
  unsigned flags = MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_THREAD_PER_CONNECTION | MHD_USE_POLL |
                   MHD_USE_ERROR_LOG | (ipv6 ? MHD_USE_IPv6 : 0);
  v->daemon = MHD_start_daemon(flags, (uint16_t)opt.port, NULL, NULL, on_request, v,
                               MHD_OPTION_SOCK_ADDR, ipv6 ? (struct sockaddr *)&a6 : (struct sockaddr *)&a4,
                               MHD_OPTION_CONNECTION_LIMIT, (unsigned)MAX_CONNECTIONS,
                               MHD_OPTION_CONNECTION_TIMEOUT, (unsigned)CONNECTION_TIMEOUT_S,
                               MHD_OPTION_CONNECTION_MEMORY_LIMIT, (size_t)32768,
                               MHD_OPTION_UNESCAPE_CALLBACK, unescape, NULL,
                               MHD_OPTION_NOTIFY_CONNECTION, on_connection, v,
                               MHD_OPTION_NOTIFY_COMPLETED, on_completed, v,
                               MHD_OPTION_EXTERNAL_LOGGER, on_log, v, MHD_OPTION_END);
  if (!v->daemon) {
    crater_fail(err, 1, "cannot listen on %s port %d (in use? try --port 0 for any free port)", opt.bind, opt.port);
    viewer_worker_stop(v->worker);
    viewer_run_close(&v->run);
    free(v);
    return NULL;
  }
  v->reaper_running = pthread_create(&v->reaper, NULL, reaper_main, v) == 0;
  const union MHD_DaemonInfo *info = MHD_get_daemon_info(v->daemon, MHD_DAEMON_INFO_BIND_PORT);
  v->port = info ? info->port : opt.port;
  snprintf(v->url, sizeof v->url, ipv6 ? "http://[%s]:%d/" : "http://%s:%d/", opt.bind, v->port);
  return v;
}

int crater_viewer_port(const crater_viewer *v) { return v->port; }
const char *crater_viewer_url(const crater_viewer *v) { return v->url; }

void crater_viewer_stop(crater_viewer *v) {
  if (!v) return;
  if (v->reaper_running) {
    pthread_mutex_lock(&v->conns_lock);
    v->stopping = 1;
    pthread_cond_signal(&v->reaper_wake);
    pthread_mutex_unlock(&v->conns_lock);
    pthread_join(v->reaper, NULL);
  }
  MHD_stop_daemon(v->daemon);
  pthread_cond_destroy(&v->reaper_wake);
  pthread_mutex_destroy(&v->conns_lock);
  viewer_worker_stop(v->worker);
  viewer_run_close(&v->run);
  free(v);
}
