/* crater view: a small HTTP server that lets a browser explore a run directory, finished or
 * still growing (SPEC §3 `crater view`).
 *
 * The server only reads DIR: the step list comes from snapshots/snapshots.pvd, each step is
 * the integer index of snapshots/snapshot_NNNNNN.vtp, and the plots come from blows.csv and
 * timeseries.csv (or their .partial files while the run goes on). No request names a path:
 * the routes are fixed and every parameter is a number or a word from a short list.
 *
 * Frames are drawn by one renderer (one GL context) on one worker thread; a newer frame
 * request from the same page supersedes an older one still waiting (the older gets 204). */
#ifndef CRATER_VIEWER_H
#define CRATER_VIEWER_H

#include "util/util.h"

typedef struct crater_viewer_options {
  const char *dir;         /* the run directory */
  const char *bind;        /* numeric IPv4 or IPv6 address; NULL: 127.0.0.1 */
  int port;                /* 0: any free port (crater_viewer_port tells which) */
  int log;                 /* 1: one line per request on stderr */
} crater_viewer_options;

crater_viewer_options crater_viewer_default_options(void);

typedef struct crater_viewer crater_viewer;

/* Checks DIR, creates the renderer's worker and starts serving. NULL with a message (code 2
 * for bad input such as a missing DIR or a bad address, 1 when the port is taken). */
crater_viewer *crater_viewer_start(const crater_viewer_options *opt, crater_error *err);
int crater_viewer_port(const crater_viewer *v);
/* "http://127.0.0.1:8080/" (brackets around IPv6 addresses) */
const char *crater_viewer_url(const crater_viewer *v);
/* Stops serving, waits for the worker, frees everything. */
void crater_viewer_stop(crater_viewer *v);

#endif
