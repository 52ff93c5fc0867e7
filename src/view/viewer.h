/* crater view: a small HTTP server that lets a browser explore a run directory, finished or
 * still growing.
 *
 * The server only reads DIR: the step list comes from snapshots/snapshots.pvd, each step is
 * the integer index of snapshots/snapshot_NNNNNN.vtp, and the plots come from blows.csv and
 * timeseries.csv (or their .partial files while the run goes on). No request names a path:
 * the routes are fixed and every parameter is a number or a word from a short list.
 *
 * Frames are drawn by one renderer (one GL context) on one worker thread; a newer frame
 * request from the same page supersedes an older one still waiting (the older gets 204).
 *
 * Routes (GET or HEAD; anything else is 405, an unknown route 404, a bad parameter 400 with a
 * one-line message):
 *   /  /app.js  /style.css   the page, embedded in the binary
 *   /api/steps               {"run", "finished", "count", "times": [s per step], "steps": [N per
 *                            step]}: the output steps that saved a snapshot (step N is
 *                            frames/frame_N.png and snapshots/snapshot_N.vtp), ascending
 *   /api/series              {"blows": [{blow, crater_depth, peak_stress, br}],
 *                             "stress": {"t": [s], "v": [Pa]}} (impact stress, peaks kept)
 *   /api/info?step=K         {step, output_step, time, blow, blows, drop_height, crater_depth,
 *                             br, particles, fragments}
 *   /api/frame?step=K&w=W&h=H[&color=generation|stress|criticality|speed|displacement]
 *             [&show=all|fragments][&mingen=0..64][&cut=0|1][&cut_angle=-360..360]
 *             [&az=-3600..3600][&el=-89..89][&dist=0.05..1000][&overlay=0|1][&cid=N]
 *                            a PNG (W 16..2560, H 16..1600, W*H <= 2560*1440), with the
 *                            step's figures in X-Crater-Step and the stages in Server-Timing;
 *                            204 when superseded by a newer request of the same cid
 *   /api/pick?(the frame's parameters)&x=X&y=Y   the particle under pixel (X, Y) of that
 *                            frame: {hit: "particle"|"hammer"|null, id, generation, parent,
 *                            ghost, diameter, stress, criticality, speed, displacement,
 *                            position} */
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
