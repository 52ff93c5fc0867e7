/* The files of a run directory (docs/outputs.md) and the guard that keeps other results safe. */
#ifndef CRATER_OUTPUTS_H
#define CRATER_OUTPUTS_H

#include <stdint.h>
#include <stdio.h>

#include "engine/engine.h"
#include "media/media.h"
#include "scene/scene.h"

typedef struct crater_series_row {
  double t;                    /* simulated time since the first release, s */
  int blow, hammer;
  double hammer_z, hammer_vz, crater_depth, hammer_stress;
  double hammer_x, hammer_y, hammer_tilt; /* centre offset from the axis (m), axis tilt (deg) */
  int64_t n_particles, n_fragments;
  crater_energy energy;
  double residual, dt;
} crater_series_row;

typedef struct crater_blow_row {
  int blow;
  double drop_height, crater_depth, crater_increment, peak_stress;
  int64_t n_broken;
  double br, duration, impact_velocity, drop_energy, energy_residual;
  double start_height;         /* the hammer's bottom at placement over its bottom at the last blow's end, m */
  double first_contact_radius; /* distance from the axis of the grain first struck, m (-1: none) */
  double sibling_overlap;      /* siblings' remaining lens volume over their parents' volume */
} crater_blow_row;

/* How the bed's settling ended. */
typedef struct crater_settle_report {
  double ratio;                 /* mean unbalanced / mean contact force at the end (NaN: unknown) */
  double target;                /* settle.ratio */
  double time;                  /* simulated s of settling */
  double max_time;              /* settle.max_time */
  int32_t met;                  /* ratio < target (or settling skipped, or unknown) */
  int32_t skipped;              /* settle.max_time 0 */
  int32_t unknown;              /* a bed from before beds kept this report */
  int32_t pad_;
} crater_settle_report;
/* The warning of a bed that did not settle, for the terminal and summary.json alike. */
char *crater_settle_warning(const crater_settle_report *rep, char *out, size_t n);

typedef struct crater_outputs {
  char dir[4096];
  char frames_dir[4200];
  int frames_are_temporary;     /* output.frames off but a movie wanted */
  const crater_scene *scene;
  FILE *timeseries, *blows, *psd, *profiles;
  int64_t bytes_timeseries, bytes_blows, bytes_psd, bytes_profiles;
  /* for summary.json */
  int bed_reused;
  char bed_path[4300];
  double wall_settle, wall_run, dt, final_crater_depth, final_residual, final_input;
  int64_t run_steps, final_particles, broken_total;
  int64_t particle_steps;       /* sum over the run's steps of the particles stepped */
  double final_br;
  double bed_height, bed_porosity; /* the settled bed's surface height (m) and bulk porosity */
  crater_settle_report settle;
  crater_profile profile;
  /* the run's last words before summary.json (crater_run_options.finishing) */
  int (*finishing)(void *user, const char *dir, crater_error *err);
  void *finishing_user;
} crater_outputs;

/* Checks the directory (never overwrite another scene's results silently), creates
 * it, writes scene.yaml, and opens the partial CSV files. */
int crater_outputs_open(crater_outputs *o, const char *dir, const crater_scene *scene, int force, int resume,
                        crater_error *err);
int crater_outputs_series_row(crater_outputs *o, const crater_series_row *row, crater_error *err);
int crater_outputs_blow_row(crater_outputs *o, const crater_blow_row *row, crater_error *err);
/* psd rows: blow, diameter, fraction passing */
int crater_outputs_psd_rows(crater_outputs *o, int blow, int n, const double *diameter, const double *passing,
                            crater_error *err);
/* profiles rows: blow, profile ("depth" or "radius"), position (m), porosity, coordination, particles */
int crater_outputs_profile_row(crater_outputs *o, int blow, const char *profile, double position, double porosity,
                               double coordination, int64_t particles, crater_error *err);
/* Writes snapshot s as snapshots/snapshot_N.vtp (and contacts_N.vtp), N = steps[n - 1] (its
 * output step), its hammer, and the .pvd index of the n snapshots so far (steps[k] at
 * times[k]). With pieces > 0 (output.pieces) the grains and contacts are in pieces
 * 0 .. pieces - 1, written already (crater_outputs_piece): it writes their lists,
 * snapshot_N.pvtp and contacts_N.pvtp, in place of the whole files; s gives the rest. */
int crater_outputs_snapshot(crater_outputs *o, const crater_snapshot *s, int64_t n, const int64_t *steps,
                            const double *times, int pieces, crater_error *err);
/* Writes one rank's piece of output step grains->step in run folder DIR: the grains of
 * `grains` as snapshots/snapshot_N_K.vtp (K = piece) and, with output.contacts, the contacts
 * of `contacts` (whose contact indices name its own grains) as contacts_N_K.vtp. */
int crater_outputs_piece(const char *dir, const crater_scene *scene, const crater_snapshot *grains,
                         const crater_snapshot *contacts, int piece, crater_error *err);
int crater_outputs_frame(crater_outputs *o, const crater_image *frame, int64_t index, crater_error *err);
/* Flushes the partial files and records their lengths (for a checkpoint). */
int crater_outputs_flush(crater_outputs *o, crater_error *err);
/* After a resume: cut the partial files back to a checkpoint's lengths. */
int crater_outputs_truncate(crater_outputs *o, int64_t timeseries, int64_t blows, int64_t psd, int64_t profiles,
                            crater_error *err);
/* Moves the CSV files into place, encodes the movie from the frames, writes summary.json. */
int crater_outputs_finish(crater_outputs *o, int rendered, int64_t frames, double wall_total, crater_error *err);
void crater_outputs_close(crater_outputs *o);

#endif
