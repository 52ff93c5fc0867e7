#define _POSIX_C_SOURCE 200809L
#define _DEFAULT_SOURCE /* flock */
#include "sim/run.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include "engine/engine.h"
#include "sim/model.h"
#include "sim/outputs.h"
#include "sim/profiles.h"
#include "sim/psd.h"
#include "sim/ranks.h"
#include "util/run_files.h"

/* The run's phases. A blow: placed (BLOW_START), then falling, striking and settling (BLOW);
 * between blows the hammer is lifted and the bed comes to rest (LIFTED). */
enum { PHASE_BLOW_START = 0, PHASE_BLOW = 1, PHASE_DURATION = 2, PHASE_DONE = 3, PHASE_LIFTED = 4 };

/* Everything of the run loop that must survive a checkpoint (the physics is in the state). */
typedef struct run_progress {
  int32_t phase, blow;
  double t0;                  /* state time at the start of the run phase: t = 0 in the outputs */
  double z_ref;               /* hammer bottom at the first placement */
  double prev_crater_depth;
  double prev_rest_bottom;    /* the hammer's bottom at the end of the last blow (z_ref before blow 1) */
  int64_t series_index;       /* the next time-series row is due at t >= index * series_every */
  int64_t output_index;       /* the next output step is due at t >= index * every */
  int64_t run_steps;          /* steps of the run phase */
  double blow_start, rest_since, peak_stress, blow_residual_start;
  double rest_bottom;         /* the hammer's bottom when its speed fell below rest_speed */
  double place_bottom;        /* the hammer's bottom when it was placed for this blow */
  double first_contact_radius; /* from the axis, of the blow's first contact; -1 before it */
  double lift_start;          /* state time the hammer was lifted */
  int64_t blow_residual_pending; /* the blow's energy baseline is read after its first step */
  int64_t n_broken_blow, n_broken_total;
  int64_t bytes_timeseries, bytes_blows, bytes_psd, bytes_profiles;
  int64_t snapshots, frames;
  /* output steps taken: the next one's number, shared by its frame, its snapshot and the VTP
   * `step` field (see take_output_step) */
  int64_t output_steps;
  int64_t last_output_state_step; /* state step of the last output step (-1: none yet) */
  int32_t last_output_snapshot;   /* whether that output step saved a snapshot */
  int32_t pad_;
  int64_t break_index;        /* the next breakage check is due at t >= index * interval */
  double psd_s0, psd_d_max;   /* initial PSD integral in the measurement region; d_M */
  double psd_z_top;           /* top of the measurement region: the untamped surface */
  double br;                  /* relative breakage after the last blow */
  double bed_height, bed_porosity; /* of the settled bed, before the first blow */
  double wall_settle;         /* wall seconds of settling (not part of any deterministic output) */
  crater_settle_report settle;/* how the bed settled (saved with the bed, so a reused bed tells too) */
  double wall_run;
  int64_t particle_steps;
  /* the impact stress over the current time-series interval: its integral and duration */
  double stress_integral, stress_time;
  /* the strike's slow motion (output.impact_every): the state time of the blow's first hammer
   * contact (-1 before it), the next strike output step's index on its grid, and whether the
   * hammer is still moving down since that contact */
  double strike_start;
  int64_t strike_index;
  int32_t striking, pad2_;
  double strike_speed;        /* the hammer's downward speed at that contact (output.impact_frames) */
  int64_t strike_frames;      /* speed-keyed output steps of this strike so far */
} run_progress;

typedef struct run {
  const crater_scene *scene;
  const crater_run_options *opt;
  crater_model model;
  crater_state state;
  run_progress pr;
  crater_outputs out;
  double *snapshot_times;     /* (snapshots) */
  int64_t *snapshot_steps;    /* (snapshots) the output step of each snapshot */
  int64_t snapshot_capacity;
  double last_checkpoint_wall, start_wall, phase_wall_start;
  char settling_path[4096 + 80]; /* where the settling bed's progress is saved, while it settles */
  const char *settling_key;      /* and the bed's key it is saved under */
  int64_t phase_steps_start, phase_particle_steps_start;
  crater_snapshot snap;
  crater_image frame;
  int have_frame;
  /* a run whose bed is split over MPI ranks (opt->split): every rank runs this loop on its
   * part, and rank 0 (the writer) writes every file from the bed gathered on it */
  int writer;
  crater_state whole;         /* that bed, as of state step whole_step (-1: none) */
  int64_t whole_step;
  int64_t grains;             /* a split bed's grains on every rank (they change only by breakage) */
  int64_t contacts, contacts_step; /* the hammer's contacts on every rank, as of contacts_step */
} run;

void crater_run_options_default(crater_run_options *opt) {
  memset(opt, 0, sizeof *opt);
  opt->checkpoint_wall_seconds = 600.0;
}

/* ---------------------------------------------------------------- a split bed */

static int split_now(const run *r) { return r->state.domain.ops != NULL; }

/* The bed as one process holds it, for what reads all of it (outputs, the PSD, profiles):
 * the state itself, or on a split bed the bed gathered on rank 0 (other ranks get an empty
 * one), once a step. Collective on a split bed: every rank calls it at the same points. */
static const crater_state *bed(run *r) {
  if (!split_now(r)) return &r->state;
  if (r->whole_step != r->state.step) {
    crater_state_free(&r->whole);
    crater_state_init(&r->whole);
    run_ranks_gather(&r->state, &r->whole);
    /* what a loaded state makes from the rest: the grid, the relaxing pairs */
    if (r->writer) crater_neighbor_restore(&r->whole, &r->model);
    r->whole_step = r->state.step;
  }
  return &r->whole;
}

/* The gathered bed is out of date: the bed changed within the step (the hammer placed or
 * lifted, grains broken). */
static void bed_changed(run *r) { r->whole_step = -1; }

/* The fragments among grains lo .. hi - 1. */
static int64_t count_fragments(const crater_state *s, int64_t lo, int64_t hi) {
  int64_t n = 0;
  for (int64_t i = lo; i < hi; i++) n += s->particles.generation[i] > 0;
  return n;
}

/* The grains of the bed and how many of them are fragments (a sum over the ranks). */
static void bed_counts(const run *r, int64_t *grains, int64_t *fragments) {
  const crater_state *s = &r->state;
  const crater_domain *d = &s->domain;
  int64_t n = crater_own_hi(s) - crater_own_lo(s);
  *grains = d->ops ? d->ops->sum(d, n) : n;
  if (!fragments) return;
  int64_t f = count_fragments(s, crater_own_lo(s), crater_own_hi(s));
  *fragments = d->ops ? d->ops->sum(d, f) : f;
}

/* The hammer's contacts with the bed, over every rank (once a step on a split bed). */
static int64_t hammer_contacts(run *r) {
  const crater_domain *d = &r->state.domain;
  int64_t n = (int64_t)r->state.hammer.contacts.count;
  if (!d->ops) return n;
  if (r->contacts_step != r->state.step) r->contacts = d->ops->sum(d, n), r->contacts_step = r->state.step;
  return r->contacts;
}

/* A write of rank 0 failed while the ranks step together: every rank ends (the checkpoint
 * before stays whole). Alone: the error goes up as ever. */
static int wrote(run *r, int rc, const crater_error *err) {
  if (rc && split_now(r)) run_ranks_abort(err->msg);
  return rc;
}

/* Before the ranks step together: the worst of every rank's rc (0 or -1), err set on the
 * ranks that did not fail themselves. */
static int agree(const run *r, int rc, crater_error *err) {
  if (!r->opt->split) return rc;
  int worst = run_ranks_worst(rc ? 1 : 0);
  if (worst && !rc) crater_fail(err, 1, "rank 0 failed");
  return worst ? -1 : 0;
}

/* ---------------------------------------------------------------- bed cache */

/* A warning goes to the progress reporter: the terminal, or the log. */
static void warn(run *r, const char *text) {
  if (!r->writer || !r->opt->progress) return;
  crater_run_status st;
  memset(&st, 0, sizeof st);
  st.phase = "warning";
  st.message = text;
  r->opt->progress(r->opt->progress_user, &st);
}

/* What rank 0 of a split run takes on top of its own part when it gathers the whole bed (at
 * output steps, a blow's end, a checkpoint): the bed as one process holds it, about 1.4 kB a
 * grain (measured on a million grains with a 1280x720 frame and contacts: rank 0 held 2.06 GB,
 * rank 1 its own half in 0.68 GB; tests/bench/README.md). */
#define GATHER_BYTES_PER_GRAIN 1400.0

static char *megabytes(char *out, size_t n, double bytes) {
  if (bytes >= 1e9) snprintf(out, n, "%.1f GB", bytes * 1e-9);
  else snprintf(out, n, "%.1f MB", bytes * 1e-6);
  return out;
}

/* Before a split run steps: a warning when a host has less memory left than the first gather
 * will take there, which would end the run (the kernel's out-of-memory killer): rank 0's host
 * for the outputs, and with breakage every rank's, since every rank gathers the whole bed
 * when a grain breaks (src/split). Collective. */
static void warn_memory(run *r) {
  const int every = r->scene->breakage_enabled;
  const int64_t free_bytes = crater_memory_available();
  const double bed = GATHER_BYTES_PER_GRAIN * (double)r->grains;
  double host[3];
  run_ranks_tightest_host(&r->state, every || r->writer ? bed : 0.0, free_bytes < 0 ? INFINITY : (double)free_bytes,
                          host);
  if (!r->writer || host[0] <= host[1]) return;
  char text[800], needed[32], left[32], who[300];
  if (!every)
    snprintf(who, sizeof who,
             "rank 0 gathers the whole bed of %lld grains at output steps, blow ends and checkpoints: about %s more "
             "than it holds now",
             (long long)r->grains, megabytes(needed, sizeof needed, host[0]));
  else
    snprintf(who, sizeof who,
             "every rank gathers the whole bed of %lld grains when grains break (rank 0 at output steps too): the "
             "%d rank(s) on one host need about %s more than they hold now",
             (long long)r->grains, (int)host[2], megabytes(needed, sizeof needed, host[0]));
  snprintf(text, sizeof text,
           "%s, and the host has %s left; the run would be killed at the first of them. Give the ranks hosts with "
           "more memory (mpirun's --map-by, a hostfile), or run fewer grains",
           who, megabytes(left, sizeof left, host[1]));
  warn(r, text);
}

/* Settling a big bed takes an hour and more: its progress is saved beside the bed every
 * checkpoint interval, so that an interrupted run (or study) goes on from there. */
static void save_settling(run *r) {
  int due = r->settling_path[0] && crater_wall_seconds() - r->last_checkpoint_wall >= r->opt->checkpoint_wall_seconds;
  run_ranks_share(&r->state, &due, sizeof due); /* a split bed: rank 0's clock decides */
  if (!due) return;
  const crater_state *whole = bed(r);
  r->last_checkpoint_wall = crater_wall_seconds();
  if (!r->writer) return;
  crater_error e = {0};
  if (crater_state_save(whole, r->settling_path, r->settling_key, NULL, 0, &e)) {
    char text[1100];
    snprintf(text, sizeof text, "could not save the settling bed's progress: %s", e.msg);
    warn(r, text);
  }
}

static void settle_progress(void *user, const crater_state *s, double ratio) {
  run *r = user;
  save_settling(r);
  crater_run_status st = {.phase = "settling", .blows = (int)r->scene->tamping_blows, .time = s->time,
                          .settle_ratio = ratio};
  bed_counts(r, &st.particles, NULL); /* collective: before the ranks that do not report leave */
  if (!r->writer || !r->opt->progress) return;
  double wall = crater_wall_seconds() - r->phase_wall_start;
  st.wall_seconds = wall;
  st.particle_steps_per_s = wall > 0 ? (double)(s->step - r->phase_steps_start) * (double)st.particles / wall : 0;
  st.fraction_done = r->scene->settle_max_time > 0 ? s->time / r->scene->settle_max_time : 1;
  r->opt->progress(r->opt->progress_user, &st);
}

/* How settling ended: the unbalanced/contact force ratio reached against
 * settle.ratio. A bed that ran out of settle.max_time is used all the same, but the run says
 * so: on the terminal, in summary.json and in a study's report. */
static crater_settle_report settle_report(const crater_scene *sc, double ratio, double time) {
  crater_settle_report rep;
  memset(&rep, 0, sizeof rep);
  rep.ratio = ratio;
  rep.target = sc->settle_ratio;
  rep.time = time;
  rep.max_time = sc->settle_max_time;
  rep.skipped = sc->settle_max_time <= 0.0;
  rep.met = rep.skipped || ratio < sc->settle_ratio;
  return rep;
}

/* a bed saved before beds kept their settling report */
static crater_settle_report settle_report_unknown(const crater_scene *sc) {
  crater_settle_report rep = settle_report(sc, NAN, NAN);
  rep.met = 1;
  rep.unknown = 1;
  return rep;
}

static void report_settling(run *r) {
  const crater_settle_report *rep = &r->pr.settle;
  r->out.settle = *rep;
  if (rep->met || !r->opt->progress) return;
  char text[512];
  warn(r, crater_settle_warning(rep, text, sizeof text));
}

/* Reuses the settled bed when one with the same key exists, else builds and saves it. */
static int prepare_bed(run *r, crater_error *err) {
  const crater_scene *sc = r->scene;
  char bed_dir[4096], path[4096 + 64];
  if (r->opt->bed_dir) snprintf(bed_dir, sizeof bed_dir, "%s", r->opt->bed_dir);
  else {
    char parent[4096];
    crater_path_dirname(parent, sizeof parent, r->opt->out_dir);
    crater_path_join(bed_dir, sizeof bed_dir, parent, CRATER_BEDS_FOLDER);
  }
  char *key = crater_scene_bed_key(sc);
  crater_bed_path(path, sizeof path, bed_dir, crater_text_fnv64(key));
  /* the bed is settled without a hammer, whatever this scene's blows */
  crater_model bed_model = r->model;
  memset(&bed_model.hammer, 0, sizeof bed_model.hammer);
  bed_model.levels = 0; /* a bed settles single-rate: it is shared by runs of every time.levels */
  if (sc->settle_damping >= 0.0) bed_model.damping = sc->settle_damping;
  char *tag = NULL;
  int reused = 0;
  if (crater_file_exists(path)) {
    crater_error e2 = {0};
    void *extra = NULL;
    size_t extra_size = 0;
    if (crater_state_load(&r->state, &bed_model, path, &tag, &extra, &extra_size, &e2) == 0 && tag && !strcmp(tag, key)) {
      reused = 1;
      r->pr.settle = settle_report_unknown(sc);
      if (extra && extra_size == sizeof r->pr.settle) memcpy(&r->pr.settle, extra, sizeof r->pr.settle);
    }
    free(extra);
    free(tag);
  }
  if (r->opt->split) reused = !run_ranks_worst(!reused); /* a split bed: reused by every rank, or by none */
  /* a settling interrupted earlier goes on from its last save */
  char partial[4096 + 80];
  crater_bed_settling_path(partial, sizeof partial, bed_dir, crater_text_fnv64(key));
  int resumed = 0;
  if (!reused && crater_file_exists(partial)) {
    crater_error e2 = {0};
    char *ptag = NULL;
    crater_state_free(&r->state);
    crater_state_init(&r->state);
    resumed = crater_state_load(&r->state, &bed_model, partial, &ptag, NULL, NULL, &e2) == 0 && ptag && !strcmp(ptag, key);
    free(ptag);
  }
  if (r->opt->split && !reused) resumed = !run_ranks_worst(!resumed);
  if (!reused && !resumed) {
    crater_state_free(&r->state);
    crater_state_init(&r->state);
    if (sc->particles_file[0]) {
      crater_packing packing;
      if (crater_packing_read_csv(&packing, sc->particles_file, err)) return free(key), -1;
      crater_grains grains = crater_grains_of_packing(&packing);
      int rc = crater_bed_from_grains(&r->state, &bed_model, &grains, err);
      crater_packing_free(&packing);
      if (rc) return free(key), -1;
    } else {
      crater_lattice lattice;
      crater_lattice_from_scene(&lattice, sc);
      if (crater_bed_generate(&r->state, &bed_model, &lattice, err)) return free(key), -1;
    }
    r->state.dt = crater_stable_dt(&r->state, &bed_model);
  }
  if (!reused) {
    /* a generated or read bed starts settling at t = 0; a resumed one has had state.time */
    if (agree(r, r->writer ? crater_mkdir_p(bed_dir, err) : 0, err)) return free(key), -1;
    snprintf(r->settling_path, sizeof r->settling_path, "%s", partial);
    r->settling_key = key;
    r->phase_wall_start = r->last_checkpoint_wall = crater_wall_seconds();
    r->phase_steps_start = r->state.step;
    /* a split run settles its bed split, then every rank takes the whole of it */
    if (r->opt->split && agree(r, run_ranks_begin(&r->state, &bed_model, err), err)) return free(key), -1;
    /* what is left of settle.max_time (none: skipped; crater_bed_settle then returns inf) */
    double ratio = crater_bed_settle(&r->state, &bed_model, sc->settle_ratio, sc->settle_max_time - r->state.time,
                                     settle_progress, r);
    run_ranks_join(&r->state, &bed_model);
    bed_changed(r);
    r->settling_path[0] = 0;
    r->settling_key = NULL;
    r->pr.wall_settle = crater_wall_seconds() - r->phase_wall_start;
    r->pr.settle = settle_report(sc, ratio, r->state.time);
    /* a bed that blew up while settling is not cached */
    if (r->state.warning[0]) {
      free(key);
      return crater_fail(err, 1, "settling the bed failed: %s", r->state.warning);
    }
    if (agree(r, r->writer ? crater_state_save(&r->state, path, key, &r->pr.settle, sizeof r->pr.settle, err) : 0, err))
      return free(key), -1;
    if (r->writer) remove(partial);
  }
  free(key);
  report_settling(r);
  r->out.bed_reused = reused;
  snprintf(r->out.bed_path, sizeof r->out.bed_path, "%s", path);
  return 0;
}

/* ---------------------------------------------------------------- monitors */

/* The impact stress at this step (docs/model.md §7). The time series reports its mean over each
 * series interval, as a load cell sampled at that rate would: the contact force on a rigid
 * hammer rings at the grain-contact frequency, and a sample taken every series_every would
 * alias that ringing into the series and its peak. */
static double impact_stress(const run *r) {
  if (!r->state.hammer.active) return 0.0;
  double R = 0.5 * r->model.hammer.diameter;
  return r->state.hammer.particle_force_z / (CRATER_PI * R * R);
}

static double crater_depth_now(const run *r) {
  if (!r->state.hammer.active || r->pr.blow < 1) return r->pr.prev_crater_depth;
  return r->pr.z_ref - crater_hammer_bottom_z(&r->state, &r->model);
}

static int write_series_row(run *r, crater_error *err) {
  const crater_state *s = &r->state;
  const crater_energy *e = &s->energy;
  crater_series_row row;
  memset(&row, 0, sizeof row);
  row.t = s->time - r->pr.t0;
  row.blow = r->pr.phase == PHASE_DURATION ? 0 : r->pr.blow;
  row.hammer = s->hammer.active;
  row.hammer_z = s->hammer.active ? crater_hammer_bottom_z(s, &r->model) : 0;
  row.hammer_vz = s->hammer.v[2];
  row.hammer_x = s->hammer.x[0];
  row.hammer_y = s->hammer.x[1];
  if (s->hammer.active) {
    /* the axis's z component is 1 - 2 (qx^2 + qy^2) */
    const double *q = s->hammer.q;
    double cz = 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]);
    row.hammer_tilt = acos(cz > 1.0 ? 1.0 : cz < -1.0 ? -1.0 : cz) * 180.0 / CRATER_PI;
  }
  row.crater_depth = crater_depth_now(r);
  row.hammer_stress = r->pr.stress_time > 0.0 ? r->pr.stress_integral / r->pr.stress_time : impact_stress(r);
  r->pr.stress_integral = r->pr.stress_time = 0.0;
  if (r->pr.phase == PHASE_BLOW && row.hammer_stress > r->pr.peak_stress) r->pr.peak_stress = row.hammer_stress;
  bed_counts(r, &row.n_particles, &row.n_fragments);
  row.energy = *e;
  row.residual = crater_energy_residual(e);
  row.dt = s->dt;
  return r->writer ? wrote(r, crater_outputs_series_row(&r->out, &row, err), err) : 0;
}

/* ---------------------------------------------------------------- output steps */

/* The measurement cylinder of PSD and Br (breakage.measure_*): on the axis, from the untamped
 * surface down. */
static crater_region measure_region(const run *r) {
  const crater_scene *sc = r->scene;
  return (crater_region){0.5 * sc->breakage_measure_diameter, sc->breakage_measure_height, r->pr.psd_z_top};
}

/* Relative breakage Br of the bed as it is now, against the grading as tamping started. */
static double br_of_state(const run *r, const crater_state *whole) {
  const crater_scene *sc = r->scene;
  crater_region region = measure_region(r);
  double bp = crater_br_potential(sc->breakage_min_diameter, r->pr.psd_d_max, sc->breakage_fractal_dimension, r->pr.psd_s0);
  double bt = crater_psd_integral(whole, &region, r->pr.psd_d_max) - r->pr.psd_s0;
  return bp > 0.0 ? bt / bp : 0.0;
}

/* Br for a frame or snapshot drawn mid-blow: the state's, not the last finished blow's. */
static double br_now(const run *r, const crater_state *whole) {
  return r->scene->breakage_enabled && r->pr.blow >= 1 ? br_of_state(r, whole) : r->pr.br;
}

/* psd.csv's rows of the measurement cylinder for a blow (0: as tamping starts, F_0). */
static int write_psd(run *r, int blow, const crater_state *whole, crater_error *err) {
  crater_region region = measure_region(r);
  enum { MAX_SIZES = 256 };
  double diameter[MAX_SIZES], passing[MAX_SIZES];
  int n = crater_psd(whole, &region, MAX_SIZES, diameter, passing);
  return wrote(r, crater_outputs_psd_rows(&r->out, blow, n, diameter, passing, err), err);
}

/* The contact network of grains lo .. hi - 1 of the state (contacts_N.vtp, the force chains of
 * a frame): the pairs whose lower grain is one of them (crater_pair_contacts), into snap with
 * the state's dense indices. */
static void fill_contacts(run *r, const crater_state *s, int64_t lo, int64_t hi, crater_snapshot *snap) {
  crater_snapshot_alloc_contacts(snap, s->pairs.count); /* room for every pair */
  snap->contact_count = crater_pair_contacts(s, &r->model, lo, hi, snap->contact_index, snap->contact_force,
                                             snap->contact_normal, snap->contact_overlap);
  for (int64_t k = 0; k < 2 * snap->contact_count; k++) snap->contact_id[k] = s->particles.id[snap->contact_index[k]];
}

/* The snapshot of grains lo .. hi - 1 of state s (all of a whole bed, or a rank's own in
 * pieces), with the step's metadata: br and the fragments are the whole bed's. */
static void fill_snapshot(run *r, const crater_state *s, int64_t lo, int64_t hi, double br, int64_t fragments,
                          int64_t output_step_number) {
  const crater_particles *p = &s->particles;
  crater_snapshot *snap = &r->snap;
  const int64_t count = hi - lo;
  if (snap->count != count) {
    crater_snapshot_free(snap);
    crater_snapshot_alloc(snap, count);
  }
  snap->step = output_step_number;
  snap->time = s->time - r->pr.t0;
  snap->blow = r->pr.blow;
  snap->blows = (int)r->scene->tamping_blows;
  snap->drop_height = r->scene->tamping_drop_height;
  snap->crater_depth = crater_depth_now(r);
  snap->br = br;
  snap->n_fragments = fragments;
  snap->container_diameter = r->scene->container_diameter;
  snap->container_height = r->scene->container_height;
  snap->hammer_present = s->hammer.active;
  memcpy(snap->hammer_center, s->hammer.x, sizeof snap->hammer_center);
  memcpy(snap->hammer_quat, s->hammer.active ? s->hammer.q : (const double[4]){1, 0, 0, 0}, sizeof snap->hammer_quat);
  snap->hammer_diameter = r->scene->hammer_diameter;
  snap->hammer_height = r->scene->hammer_height;
  snap->hammer_rim = r->model.hammer.pebble_radius;
  snap->hammer_axis_xy[0] = snap->hammer_axis_xy[1] = 0.0;
  for (int64_t i = lo; i < hi; i++) {
    int64_t j = i - lo;
    snap->id[j] = p->id[i];
    snap->parent[j] = p->parent[i];
    snap->generation[j] = p->generation[i];
    snap->radius[j] = p->radius[i];
    for (int c = 0; c < 3; c++) {
      snap->position[3 * j + c] = p->x[3 * i + c];
      snap->velocity[3 * j + c] = p->v[3 * i + c];
      snap->displacement[3 * j + c] = p->x[3 * i + c] - p->x_ref[3 * i + c];
    }
  }
  if (lo == 0 && hi == p->count) {
    crater_particle_measures(s, &r->model, snap->stress, snap->criticality);
  } else { /* a rank's own grains: their contacts are all in its pair list */
    double *stress = crater_alloc(((size_t)p->count + 1) * sizeof(double)), *critical = crater_alloc(((size_t)p->count + 1) * sizeof(double));
    crater_particle_measures(s, &r->model, stress, critical);
    memcpy(snap->stress, stress + lo, (size_t)count * sizeof(double));
    memcpy(snap->criticality, critical + lo, (size_t)count * sizeof(double));
    free(stress), free(critical);
  }
}

/* A snapshot of the whole bed (rank 0's, gathered on a split bed), with its contacts when
 * they are written or drawn. */
static void fill_whole(run *r, const crater_state *whole, int64_t output_step_number) {
  const int64_t n = whole->particles.count;
  fill_snapshot(r, whole, 0, n, br_now(r, whole), count_fragments(whole, 0, n), output_step_number);
  if (r->scene->output_contacts || r->scene->render_chains) fill_contacts(r, whole, 0, n, &r->snap);
  crater_snapshot_round(&r->snap); /* what the file will hold, so the frame is what a re-render draws */
}

/* Output step `number`'s snapshot in pieces (output.pieces): every rank writes its own grains
 * and their contacts (the pairs whose lower grain it owns) as its piece `piece`; nothing is
 * gathered. Collective on a split bed. A rank that cannot write ends every rank. */
static int write_piece(run *r, int64_t number, int piece, crater_error *err) {
  const crater_state *s = &r->state;
  const int64_t lo = crater_own_lo(s), hi = crater_own_hi(s);
  int64_t grains, fragments;
  bed_counts(r, &grains, &fragments);
  /* br_now on the split bed: the PSD's sums are chained over the ranks */
  fill_snapshot(r, s, lo, hi, br_now(r, s), fragments, number);
  /* the contacts index the state's grains, ghosts too: their file takes the positions from there */
  crater_snapshot contacts;
  memset(&contacts, 0, sizeof contacts);
  contacts.step = number, contacts.time = r->snap.time;
  contacts.count = s->particles.count, contacts.position = s->particles.x;
  if (r->scene->output_contacts) fill_contacts(r, s, lo, hi, &contacts);
  crater_snapshot_round(&r->snap);
  crater_snapshot_round(&contacts); /* its contacts: it holds no grain arrays */
  int rc = crater_outputs_piece(r->opt->out_dir, r->scene, &r->snap, &contacts, piece, err);
  contacts.position = NULL;
  crater_snapshot_free(&contacts);
  return wrote(r, rc, err);
}

/* Whether output step r->pr.output_index is taken. Once a blow is output.impact_time past its
 * release the hammer only settles, and output steps thin out to one every
 * output.settle_every: the frames and snapshots of a long blow are mostly of a bed at rest. */
static int output_step_due(const run *r) {
  const crater_scene *sc = r->scene;
  if (r->pr.phase == PHASE_DURATION || (r->pr.phase == PHASE_BLOW && r->state.time - r->pr.blow_start <= sc->output_impact_time))
    return 1;
  int64_t per_settle = (int64_t)llround(sc->output_settle_every / sc->output_every);
  return per_settle <= 1 || r->pr.output_index % per_settle == 0;
}

/* One numbering of output steps: step N is frames/frame_N.png and, when it saves one,
 * snapshots/snapshot_N.vtp, whose `step` field is N; `crater render --step N` and the viewer
 * use the same N. The numbers advance whether or not frames are drawn, so a --no-render run
 * numbers its snapshots as a rendered one does. The end of a blow and of the run are output
 * steps of their own (a snapshot and a frame), unless the state was output at that very step
 * already: then that output step gains the snapshot if it had none, and nothing is written
 * twice. */
static int output_step_untimed(run *r, int force_snapshot, crater_error *err) {
  const crater_scene *sc = r->scene;
  if (!force_snapshot && !output_step_due(r)) return 0;
  int64_t per_snapshot = (int64_t)llround(sc->output_snapshot_every / sc->output_every);
  if (per_snapshot < 1) per_snapshot = 1;
  int want_snapshot = sc->output_snapshots && (force_snapshot || r->pr.output_index % per_snapshot == 0);
  int want_frame = r->opt->render && (sc->output_frames || sc->output_movie);
  int64_t number = r->pr.output_steps;
  if (force_snapshot && r->pr.output_steps > 0 && r->pr.last_output_state_step == r->state.step) {
    if (!want_snapshot || r->pr.last_output_snapshot) return 0;
    number = r->pr.output_steps - 1; /* the step just taken: its frame is drawn already */
    want_frame = 0;
  } else {
    r->pr.output_steps++;
    r->pr.last_output_state_step = r->state.step;
    r->pr.last_output_snapshot = 0;
  }
  if (!want_snapshot && !want_frame) return 0;
  /* in pieces, every rank writes its own grains; the whole bed is gathered only for a frame */
  int pieces = 0, piece = want_snapshot && sc->output_pieces ? run_ranks_piece(&r->state, &pieces) : 0;
  if (pieces && write_piece(r, number, piece, err)) return -1;
  const crater_state *whole = want_frame || !pieces ? bed(r) : NULL;
  if (!r->writer) { /* the books as rank 0 keeps them, which decide the next output step */
    if (want_snapshot) r->pr.snapshots++, r->pr.last_output_snapshot = 1;
    if (want_frame) r->pr.frames++;
    return 0;
  }
  if (want_snapshot) {
    if (r->pr.snapshots + 1 > r->snapshot_capacity) {
      r->snapshot_capacity = 2 * (r->pr.snapshots + 16);
      r->snapshot_times = crater_realloc(r->snapshot_times, (size_t)r->snapshot_capacity * sizeof(double));
      r->snapshot_steps = crater_realloc(r->snapshot_steps, (size_t)r->snapshot_capacity * sizeof(int64_t));
    }
    if (!pieces) fill_whole(r, whole, number); /* in pieces, r->snap is rank 0's piece: its metadata serve */
    r->snapshot_times[r->pr.snapshots] = r->snap.time;
    r->snapshot_steps[r->pr.snapshots] = number;
    if (wrote(r, crater_outputs_snapshot(&r->out, &r->snap, r->pr.snapshots + 1, r->snapshot_steps, r->snapshot_times,
                                         pieces, err),
              err))
      return -1;
    r->pr.snapshots++;
    r->pr.last_output_snapshot = 1;
  }
  if (want_frame && (pieces || !want_snapshot)) fill_whole(r, whole, number);
  if (want_frame) {
    if (!r->have_frame) {
      crater_image_alloc(&r->frame, (int)sc->render_width, (int)sc->render_height);
      r->have_frame = 1;
    }
    if (wrote(r, r->opt->render(r->opt->render_user, &r->snap, &r->frame, err), err)) return -1;
    if (wrote(r, crater_outputs_frame(&r->out, &r->frame, number, err), err)) return -1;
    r->pr.frames++;
  }
  return 0;
}

/* An output step (snapshot, frame), its wall time booked in the profile. */
static int output_step(run *r, int force_snapshot, crater_error *err) {
  double start = crater_wall_seconds();
  int rc = output_step_untimed(r, force_snapshot, err);
  r->state.profile.outputs += crater_wall_seconds() - start;
  return rc;
}

/* ---------------------------------------------------------------- checkpoints */

/* A checkpoint is the engine's state file (engine/statefile.c: magic, format version, checksum)
 * with this tag and the run's progress as its extra block. The tag says, as text, what the file
 * belongs to and how to read the rest:
 *
 *   crater checkpoint
 *   scene.fnv64: 0123456789abcdef      the resolved scene (scene.yaml as this build writes it,
 *                                       without its comment lines, which name where it was read)
 *   run_progress: 1, 424 bytes          the layout of run_progress below, and its size
 *   crater: 0.1.0                       the build that wrote it (for the messages)
 *
 * so that --resume refuses a scene.yaml edited since the run started, a checkpoint copied from
 * another run, and progress it cannot read: a build whose run_progress differs bumps
 * RUN_PROGRESS_VERSION, and an older or newer checkpoint is refused by name instead of being
 * read into the wrong fields. Checkpoints written before the tag had its run_progress line hold
 * version 1 (the layout did not change when the line came). */
#define RUN_PROGRESS_VERSION 1
#define CHECKPOINT_MAGIC_LINE "crater checkpoint\n"

static uint64_t scene_hash(const crater_scene *scene) {
  char *yaml = crater_scene_yaml_text(scene);
  uint64_t h = CRATER_FNV64_BASIS;
  for (const char *line = yaml; *line;) {
    const char *end = strchr(line, '\n');
    size_t len = end ? (size_t)(end - line) + 1 : strlen(line);
    if (line[0] != '#') h = crater_fnv64(h, line, len);
    line += len;
  }
  free(yaml);
  return h;
}

static void checkpoint_tag(const crater_scene *scene, char *out, size_t n) {
  snprintf(out, n, CHECKPOINT_MAGIC_LINE "scene.fnv64: %016llx\nrun_progress: %d, %zu bytes\ncrater: %s\n",
           (unsigned long long)scene_hash(scene), RUN_PROGRESS_VERSION, sizeof(run_progress), CRATER_VERSION_STRING);
}

/* What a checkpoint's tag says; the fields it lacks stay at their defaults. */
typedef struct checkpoint_header {
  int is_checkpoint;          /* the first line is CHECKPOINT_MAGIC_LINE */
  int has_scene;
  unsigned long long scene;
  int progress_version;       /* 1 when the tag has no run_progress line */
  size_t progress_bytes;      /* 0: not stated */
  char written_by[64];        /* "" when not stated */
} checkpoint_header;

static checkpoint_header checkpoint_header_read(const char *tag) {
  checkpoint_header h = {0};
  h.progress_version = 1;
  if (!tag || strncmp(tag, CHECKPOINT_MAGIC_LINE, strlen(CHECKPOINT_MAGIC_LINE))) return h;
  h.is_checkpoint = 1;
  for (const char *line = tag; line && *line; line = strchr(line, '\n') ? strchr(line, '\n') + 1 : NULL) {
    int version;
    size_t bytes;
    if (sscanf(line, "scene.fnv64: %llx", &h.scene) == 1) h.has_scene = 1;
    else if (sscanf(line, "run_progress: %d, %zu bytes", &version, &bytes) == 2) h.progress_version = version, h.progress_bytes = bytes;
    else sscanf(line, "crater: %63[^\n]", h.written_by);
  }
  return h;
}

static int checkpoint(run *r, crater_error *err) {
  bed_changed(r); /* a checkpoint holds the bed as it is, the hammer's changes included */
  const crater_state *whole = bed(r);
  r->last_checkpoint_wall = crater_wall_seconds();
  if (!r->writer) return 0;
  if (wrote(r, crater_outputs_flush(&r->out, err), err)) return -1;
  r->pr.bytes_timeseries = r->out.bytes_timeseries;
  r->pr.bytes_blows = r->out.bytes_blows;
  r->pr.bytes_psd = r->out.bytes_psd;
  r->pr.bytes_profiles = r->out.bytes_profiles;
  size_t times_size = (size_t)r->pr.snapshots * sizeof(double), steps_size = (size_t)r->pr.snapshots * sizeof(int64_t);
  size_t extra_size = sizeof r->pr + times_size + steps_size;
  char *extra = crater_alloc(extra_size);
  memcpy(extra, &r->pr, sizeof r->pr);
  if (r->pr.snapshots) {
    memcpy(extra + sizeof r->pr, r->snapshot_times, times_size);
    memcpy(extra + sizeof r->pr + times_size, r->snapshot_steps, steps_size);
  }
  char path[4096 + 32], tag[256];
  crater_run_path(path, sizeof path, r->opt->out_dir, CRATER_RUN_CHECKPOINT);
  checkpoint_tag(r->scene, tag, sizeof tag);
  int rc = crater_state_save(whole, path, tag, extra, extra_size, err);
  free(extra);
  return wrote(r, rc, err);
}

/* ---------------------------------------------------------------- the run */

static void report(run *r, const char *phase) {
  crater_run_status st;
  memset(&st, 0, sizeof st);
  bed_counts(r, &st.particles, NULL); /* collective: before the ranks that do not report leave */
  if (!r->writer || !r->opt->progress) return;
  const crater_scene *sc = r->scene;
  st.phase = phase;
  st.blow = r->pr.blow;
  st.blows = (int)sc->tamping_blows;
  st.time = r->state.time - r->pr.t0;
  st.crater_depth = crater_depth_now(r);
  double wall = crater_wall_seconds() - r->phase_wall_start;
  st.wall_seconds = wall;
  st.particle_steps_per_s = wall > 0 ? (double)(r->pr.particle_steps - r->phase_particle_steps_start) / wall : 0;
  if (sc->tamping_blows > 0) {
    double in_blow = fmin(1.0, (r->state.time - r->pr.blow_start) / fmax(sc->tamping_max_blow_time, 1e-9));
    st.fraction_done = ((double)(r->pr.blow > 0 ? r->pr.blow - 1 : 0) + (r->pr.phase == PHASE_BLOW ? in_blow : 0)) /
                       (double)sc->tamping_blows;
  } else {
    st.fraction_done = sc->time_duration > 0 ? st.time / sc->time_duration : 1;
  }
  r->opt->progress(r->opt->progress_user, &st);
}

/* Porosity and coordination number of the bed (profiles.csv) before the first blow (blow 0)
 * and after each: against depth below the untamped surface, in layers one original grain
 * diameter thick inside the hammer's radius, from the crater's floor down to the platen; and
 * against the radius, in rings one diameter wide across the container, over the
 * breakage.measure.height of bed just under the crater's floor. */
static int write_profiles(run *r, int blow, const crater_state *whole, crater_error *err) {
  const crater_scene *sc = r->scene;
  double dz = r->pr.psd_d_max, floor_z = crater_hammer_bottom_z(&r->state, &r->model);
  if (!(dz > 0.0) || !r->state.hammer.active || !r->writer) return 0;
  enum { MAX_BINS = 1024 };
  crater_bin bins[MAX_BINS];
  double position[MAX_BINS];
  int depth_bins = 0, n = 0;
  for (int k = 0; n < MAX_BINS / 2 && r->pr.z_ref - (k + 1) * dz >= 0.0; k++) {
    double top = r->pr.z_ref - k * dz;
    if (top > floor_z + 1e-12) continue; /* the hammer is there */
    bins[n] = (crater_bin){0.0, 0.5 * sc->hammer_diameter, top - dz, top};
    position[n++] = (k + 0.5) * dz;
  }
  depth_bins = n;
  double z1 = floor_z, z0 = fmax(0.0, floor_z - sc->breakage_measure_height);
  for (int k = 0; n < MAX_BINS && (k + 1) * dz <= 0.5 * sc->container_diameter + 1e-12; k++) {
    bins[n] = (crater_bin){k * dz, (k + 1) * dz, z0, z1};
    position[n++] = (k + 0.5) * dz;
  }
  crater_bin_measure measure[MAX_BINS];
  const double axis[2] = {0.0, 0.0};
  crater_bin_measures(whole, axis, n, bins, measure);
  for (int b = 0; b < n; b++)
    if (wrote(r, crater_outputs_profile_row(&r->out, blow, b < depth_bins ? "depth" : "radius", position[b],
                                            measure[b].porosity, measure[b].coordination, measure[b].particles, err),
              err))
      return -1;
  return 0;
}

/* The PSD of the measurement cylinder as tamping starts (blow 0 of psd.csv): the grading Br
 * is measured against, monodisperse or graded. */
static int write_initial_psd(run *r, const crater_state *whole, crater_error *err) {
  return r->scene->breakage_enabled && r->writer ? write_psd(r, 0, whole, err) : 0;
}

static int finish_blow(run *r, crater_error *err) {
  const crater_scene *sc = r->scene;
  double depth = r->pr.z_ref - crater_hammer_bottom_z(&r->state, &r->model);
  crater_blow_row row;
  memset(&row, 0, sizeof row);
  row.blow = r->pr.blow;
  row.drop_height = sc->tamping_drop_height;
  row.crater_depth = depth;
  row.crater_increment = depth - r->pr.prev_crater_depth;
  row.peak_stress = r->pr.peak_stress;
  row.n_broken = r->pr.n_broken_blow;
  const crater_state *whole = bed(r);
  if (sc->breakage_enabled && r->writer) {
    if (write_psd(r, r->pr.blow, whole, err)) return -1;
    r->pr.br = br_of_state(r, whole);
  }
  if (sc->breakage_enabled) run_ranks_share(&r->state, &r->pr.br, sizeof r->pr.br); /* for snapshots in pieces */
  row.br = r->pr.br;
  row.duration = r->state.time - r->pr.blow_start;
  row.impact_velocity = sqrt(2.0 * r->model.gravity * sc->tamping_drop_height);
  row.drop_energy = r->model.hammer.mass * r->model.gravity * sc->tamping_drop_height;
  row.energy_residual = crater_energy_residual(&r->state.energy) - r->pr.blow_residual_start;
  row.start_height = r->pr.place_bottom - r->pr.prev_rest_bottom;
  row.first_contact_radius = r->pr.first_contact_radius;
  row.sibling_overlap = crater_sibling_overlap(whole);
  if (r->writer && wrote(r, crater_outputs_blow_row(&r->out, &row, err), err)) return -1;
  if (write_profiles(r, r->pr.blow, whole, err)) return -1;
  r->pr.prev_crater_depth = depth;
  r->pr.prev_rest_bottom = crater_hammer_bottom_z(&r->state, &r->model);
  /* a snapshot at the end of every blow */
  if (output_step(r, 1, err)) return -1;
  if (r->pr.blow < sc->tamping_blows) {
    /* the crane lifts the hammer: the grains on its top face fall back, the bed comes to rest */
    crater_hammer_remove(&r->state, &r->model);
    bed_changed(r);
    r->pr.phase = PHASE_LIFTED;
    r->pr.lift_start = r->state.time;
    r->pr.rest_since = -1.0;
  } else {
    r->pr.phase = PHASE_DONE;
  }
  return checkpoint(r, err);
}

static int start_blow(run *r) {
  const crater_scene *sc = r->scene;
  r->pr.blow++;
  double v0 = sqrt(2.0 * r->model.gravity * sc->tamping_drop_height);
  double bottom = run_ranks_place(&r->state, &r->model, 0.0, 0.0, sc->tamping_gap, v0);
  bed_changed(r);
  r->pr.place_bottom = bottom;
  r->pr.first_contact_radius = -1.0;
  if (r->pr.blow == 1) {
    /* the reference is the untamped surface under the hammer, not the gap above it */
    r->pr.z_ref = bottom - sc->tamping_gap;
    r->pr.prev_rest_bottom = r->pr.z_ref;
    /* the measurement region's top is the untamped surface; its initial PSD is F_0 */
    r->pr.psd_z_top = bottom;
    const crater_state *whole = bed(r);
    double dmax = 0.0;
    for (int64_t i = 0; i < whole->particles.count; i++)
      if (2.0 * whole->particles.radius[i] > dmax) dmax = 2.0 * whole->particles.radius[i];
    r->pr.psd_d_max = dmax;
    crater_region region = measure_region(r);
    r->pr.psd_s0 = crater_psd_integral(whole, &region, dmax);
    /* rank 0's, on every rank of a split bed: a snapshot in pieces works Br out on the ranks */
    double psd[2] = {r->pr.psd_d_max, r->pr.psd_s0};
    run_ranks_share(&r->state, psd, sizeof psd);
    r->pr.psd_d_max = psd[0], r->pr.psd_s0 = psd[1];
  }
  r->pr.blow_start = r->state.time;
  r->pr.strike_start = -1.0;
  r->pr.striking = 0;
  r->pr.rest_since = -1.0;
  r->pr.peak_stress = 0.0;
  r->pr.n_broken_blow = 0;
  r->pr.blow_residual_pending = 1;
  r->pr.phase = PHASE_BLOW;
  return 0;
}

/* The strike in slow motion: from the blow's first hammer contact until the hammer first stops
 * going down (the crater forms in between), output steps with a snapshot besides the regular
 * ones: every output.impact_every on a grid of its own that starts at the contact, and (with
 * output.impact_frames N) each time the hammer's downward speed falls below another k/N step
 * down from its speed at the contact, so that a strike of any duration shows in N of them,
 * densest where the hammer decelerates hardest; the last at the deepest point. Outputs only
 * read the state, so the run's physics is the same with or without them. */
static int strike_outputs(run *r, crater_error *err) {
  const crater_scene *sc = r->scene;
  const crater_state *s = &r->state;
  double every = sc->output_impact_every;
  int64_t frames = sc->output_impact_frames;
  if ((!(every > 0.0) && frames <= 0) || r->pr.phase != PHASE_BLOW) return 0;
  if (r->pr.strike_start < 0.0) {
    if (hammer_contacts(r) == 0) return 0;
    r->pr.strike_start = s->time;
    r->pr.strike_index = 0;
    r->pr.strike_speed = -s->hammer.v[2];
    r->pr.strike_frames = 0;
    r->pr.striking = r->pr.strike_speed > 0.0;
    if (r->pr.striking && output_step(r, 1, err)) return -1; /* the first contact */
  }
  if (!r->pr.striking) return 0;
  int stopped = s->hammer.v[2] >= 0.0, due = stopped;
  while (every > 0.0 && s->time - r->pr.strike_start >= (double)(r->pr.strike_index + 1) * every - 1e-12 * every)
    r->pr.strike_index++, due = 1;
  if (frames > 0) {
    double lost = (r->pr.strike_speed + s->hammer.v[2]) / r->pr.strike_speed; /* fraction of the speed lost */
    int64_t reached = (int64_t)floor(lost * (double)frames);
    if (reached > frames) reached = frames;
    if (reached > r->pr.strike_frames) due = 1, r->pr.strike_frames = reached;
  }
  if (due && output_step(r, 1, err)) return -1;
  if (stopped) r->pr.striking = 0;
  return 0;
}

/* With the hammer lifted, the bed under its footprint is looked at every this many steps (a
 * pass over the contacts and the grains; rest_time spans many of them). */
enum { BED_REST_CHECK_EVERY = 100 };

/* One step of the run phase with its monitors. Returns 1 when the phase is over. */
static int run_step(run *r, crater_error *err) {
  const crater_scene *sc = r->scene;
  crater_state *s = &r->state;
  crater_step(s, &r->model);
  r->pr.run_steps++;
  /* a split bed steps single-rate: every grain once a step, without a reduction */
  r->pr.particle_steps += split_now(r) ? r->grains : s->particle_steps;
  crater_guard_check(s, &r->model);
  if (s->warning[0]) return crater_fail(err, 1, "the simulation failed: %s", s->warning);
  if (r->pr.blow_residual_pending) {
    r->pr.blow_residual_start = crater_energy_residual(&s->energy);
    r->pr.blow_residual_pending = 0;
  }
  double t = s->time - r->pr.t0;
  r->pr.stress_integral += impact_stress(r) * s->dt;
  r->pr.stress_time += s->dt;
  while (t >= (double)r->pr.series_index * sc->output_series_every - 1e-12 * sc->output_series_every) {
    if (write_series_row(r, err)) return -1;
    r->pr.series_index++;
  }
  while (t >= (double)r->pr.output_index * sc->output_every - 1e-12 * sc->output_every) {
    if (output_step(r, 0, err)) return -1;
    r->pr.output_index++;
  }
  if (strike_outputs(r, err)) return -1;
  if (sc->breakage_enabled &&
      t >= (double)r->pr.break_index * sc->breakage_interval - 1e-12 * sc->breakage_interval) {
    if (r->pr.break_index > 0) {
      int64_t broken = run_ranks_breakage(s, &r->model);
      if (broken) bed_changed(r);
      if (broken && split_now(r)) bed_counts(r, &r->grains, NULL);
      r->pr.n_broken_blow += broken;
      r->pr.n_broken_total += broken;
    }
    r->pr.break_index++;
  }
  if (r->pr.phase == PHASE_BLOW) {
    if (r->pr.first_contact_radius < 0.0 && hammer_contacts(r) > 0) {
      const crater_state *whole = bed(r);
      r->pr.first_contact_radius = r->writer ? crater_hammer_contact_radius(whole, &r->model) : 0.0;
      run_ranks_share(s, &r->pr.first_contact_radius, sizeof r->pr.first_contact_radius);
    }
    /* at rest: slower than rest_speed for rest_time, and no deeper than when it slowed down
     * by more than rest_speed * rest_time (the crater no longer deepens) */
    double speed = crater_hammer_speed(s), bottom = crater_hammer_bottom_z(s, &r->model);
    int slow = speed < sc->tamping_rest_speed &&
               (r->pr.rest_since < 0 || r->pr.rest_bottom - bottom <= sc->tamping_rest_speed * sc->tamping_rest_time);
    if (!slow) {
      r->pr.rest_since = -1.0;
    } else if (r->pr.rest_since < 0) {
      r->pr.rest_since = s->time;
      r->pr.rest_bottom = bottom;
    }
    int at_rest = r->pr.rest_since >= 0 && s->time - r->pr.rest_since >= sc->tamping_rest_time;
    if (at_rest || s->time - r->pr.blow_start >= sc->tamping_max_blow_time) return 1;
  } else if (r->pr.phase == PHASE_LIFTED) {
    /* The hammer is set down when the bed under its footprint is ready for it: no grain in
     * flight (thrown out by the blow, or falling off the lifted hammer's top face) where it
     * will stand, and the floor it will stand on no higher or lower by more than rest_speed *
     * rest_time over rest_time, the blows' own rest rule. Single grains go on moving: thrown
     * ones bounce about the surface for a second and more, and small fragments rattle in the
     * crushed zone at 0.1 m/s a second after a blow; the floor they make has stopped. */
    if (r->pr.run_steps % BED_REST_CHECK_EVERY == 0) {
      crater_footprint fp;
      run_ranks_footprint(s, &r->model, 0.0, 0.0, &fp);
      int still = fp.in_flight == 0 && (r->pr.rest_since < 0 ||
                                         fabs(fp.floor - r->pr.rest_bottom) <= sc->tamping_rest_speed * sc->tamping_rest_time);
      if (!still) {
        r->pr.rest_since = -1.0;
      } else if (r->pr.rest_since < 0) {
        r->pr.rest_since = s->time;
        r->pr.rest_bottom = fp.floor;
      }
    }
    int at_rest = r->pr.rest_since >= 0 && s->time - r->pr.rest_since >= sc->tamping_rest_time;
    if (at_rest) return 1;
    if (s->time - r->pr.lift_start >= sc->tamping_lift_time) {
      crater_footprint fp;
      run_ranks_footprint(s, &r->model, 0.0, 0.0, &fp);
      char text[320];
      snprintf(text, sizeof text,
               "blow %d: tamping.lift_time (%.3g s) ran out before the bed under the footprint was at rest (%lld grains "
               "in flight where the hammer stands); the hammer is set down over them",
               r->pr.blow + 1, sc->tamping_lift_time, (long long)fp.in_flight);
      warn(r, text);
      return 1;
    }
  } else if (r->pr.phase == PHASE_DURATION) {
    if (t >= sc->time_duration) return 1;
  }
  return 0;
}

static int run_loop(run *r, crater_error *err) {
  const crater_scene *sc = r->scene;
  r->phase_wall_start = crater_wall_seconds();
  r->last_checkpoint_wall = r->phase_wall_start;
  double wall_before = r->pr.wall_run;
  int64_t steps_at_start = r->pr.run_steps;
  int64_t since_report = 0;
  r->phase_particle_steps_start = r->pr.particle_steps;
  while (r->pr.phase != PHASE_DONE) {
    if (r->pr.phase == PHASE_BLOW_START) {
      start_blow(r);
      /* the bed before tamping: blow 0 of profiles.csv and psd.csv (F_0, the initial grading) */
      if (r->pr.blow == 1 && (write_profiles(r, 0, bed(r), err) || write_initial_psd(r, bed(r), err))) return -1;
    }
    int over = run_step(r, err);
    if (over < 0) return -1;
    if (over) {
      if (r->pr.phase == PHASE_BLOW) {
        if (finish_blow(r, err)) return -1;
      } else if (r->pr.phase == PHASE_LIFTED) {
        r->pr.phase = PHASE_BLOW_START;
      } else {
        r->pr.phase = PHASE_DONE;
      }
    }
    r->pr.wall_run = wall_before + crater_wall_seconds() - r->phase_wall_start;
    if (++since_report >= 50) {
      since_report = 0;
      report(r, sc->tamping_blows > 0 ? "blow" : "running");
      int due = crater_wall_seconds() - r->last_checkpoint_wall >= r->opt->checkpoint_wall_seconds;
      run_ranks_share(&r->state, &due, sizeof due); /* a split bed: rank 0's clock decides */
      if (due && checkpoint(r, err)) return -1;
    }
    if (r->opt->stop_after_steps > 0 && r->pr.run_steps - steps_at_start >= r->opt->stop_after_steps)
      return crater_fail(err, 1, "stopped after %lld steps (test)", (long long)r->opt->stop_after_steps);
  }
  return 0;
}

static int begin_run_phase(run *r) {
  crater_state *s = &r->state;
  s->dt = crater_stable_dt(s, &r->model);
  /* displacement is measured from the bed as tamping starts */
  memcpy(s->particles.x_ref, s->particles.x, (size_t)s->particles.count * 3 * sizeof(double));
  double wall_settle = r->pr.wall_settle;
  crater_settle_report settle = r->pr.settle;
  memset(&r->pr, 0, sizeof r->pr);
  r->pr.wall_settle = wall_settle;
  r->pr.settle = settle;
  r->pr.t0 = s->time;
  r->pr.rest_since = -1.0;
  r->pr.last_output_state_step = -1;
  r->pr.phase = r->scene->tamping_blows > 0 ? PHASE_BLOW_START : PHASE_DURATION;
  crater_bed_surface(s, &r->model, &r->pr.bed_height, &r->pr.bed_porosity);
  crater_energy_reset(s, &r->model);
  return 0;
}

/* ---------------------------------------------------------------- run folder guards */

/* One writer per run folder: an exclusive lock on the folder itself (not on a file in it,
 * which --force could remove), held until the process ends, however it ends. Returns the
 * descriptor holding the lock. */
static int lock_run_folder(const char *dir, int create, crater_error *err) {
  if (create && crater_mkdir_p(dir, err)) return -1;
  int fd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOENT) return crater_fail(err, 2, "%s: no run to resume here (no such folder)", dir);
    return crater_fail(err, 2, "%s: cannot open the run folder: %s", dir, strerror(errno));
  }
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
    int busy = errno == EWOULDBLOCK;
    int saved = errno;
    close(fd);
    if (busy)
      return crater_fail(err, 2, "%s: another crater run is writing this folder; wait for it to end "
                         "or choose another folder with -o", dir);
    return crater_fail(err, 2, "%s: cannot lock the run folder: %s", dir, strerror(saved));
  }
  return fd;
}

/* Whether the checkpoint's tag lets this build resume it: a checkpoint of a run (not a bed),
 * of this scene, with run progress of this layout. */
static int refuse_checkpoint_tag(const crater_scene *scene, const char *tag, const char *path, const char *dir,
                                 crater_error *err) {
  checkpoint_header head = checkpoint_header_read(tag);
  if (!head.is_checkpoint || !head.has_scene)
    return crater_fail(err, 2, "%s: not the checkpoint of a run (a settled bed, or written by a crater "
                       "that did not record the scene)", path);
  if (head.scene != (unsigned long long)scene_hash(scene))
    return crater_fail(err, 2, "%s: written for another scene than %s/scene.yaml (scene.yaml was "
                       "changed since the run started, or the checkpoint comes from another run): "
                       "restore the scene, or use --force to run it again", path, dir);
  if (head.progress_version != RUN_PROGRESS_VERSION ||
      (head.progress_bytes && head.progress_bytes != sizeof(run_progress)))
    return crater_fail(err, 2, "%s: written by crater %s, whose run progress (version %d, %zu bytes) this "
                       "crater %s cannot read (version %d, %zu bytes): finish the run with the crater that "
                       "started it, or use --force to run it again", path, head.written_by[0] ? head.written_by : "(older)",
                       head.progress_version, head.progress_bytes, CRATER_VERSION_STRING, RUN_PROGRESS_VERSION,
                       sizeof(run_progress));
  return 0;
}

/* Every partial output is at least as long as the checkpoint recorded (extending a cut file
 * would fill it with NUL bytes). A run stopped while it put its outputs into place (renamed,
 * but summary.json not yet written: the movie, the plots) has NAME where NAME.partial was;
 * those go back to NAME.partial, once every file has passed, and the run goes on from its
 * last checkpoint like any other. */
static int check_partial_outputs(const char *dir, const run_progress *pr, crater_error *err) {
  const struct { crater_run_file name; int64_t bytes; } partial[] = {
      {CRATER_RUN_TIMESERIES, pr->bytes_timeseries},
      {CRATER_RUN_BLOWS, pr->bytes_blows},
      {CRATER_RUN_PSD, pr->bytes_psd},
      {CRATER_RUN_PROFILES, pr->bytes_profiles},
  };
  enum { COUNT = sizeof partial / sizeof partial[0] };
  int promoted[COUNT] = {0};
  char file[COUNT][4096 + 64], done[COUNT][4096 + 64];
  for (size_t k = 0; k < COUNT; k++) {
    crater_run_partial_path(file[k], sizeof file[k], dir, partial[k].name);
    crater_run_path(done[k], sizeof done[k], dir, partial[k].name);
    struct stat fs;
    char problem[128] = "";
    if (stat(file[k], &fs) != 0 && stat(done[k], &fs) == 0 && S_ISREG(fs.st_mode)) promoted[k] = 1;
    else if (stat(file[k], &fs) != 0) snprintf(problem, sizeof problem, "missing");
    if (!problem[0] && !S_ISREG(fs.st_mode)) snprintf(problem, sizeof problem, "not a regular file");
    else if (!problem[0] && (int64_t)fs.st_size < partial[k].bytes)
      snprintf(problem, sizeof problem, "only %lld bytes", (long long)fs.st_size);
    if (problem[0])
      return crater_fail(err, 2, "%s: %s, but the checkpoint records %lld bytes of it: cannot resume; "
                         "use --force to run it again", promoted[k] ? done[k] : file[k], problem, (long long)partial[k].bytes);
  }
  for (size_t k = 0; k < COUNT; k++)
    if (promoted[k] && rename(done[k], file[k]) != 0)
      return crater_fail(err, 1, "%s: cannot resume: %s", done[k], strerror(errno));
  return 0;
}

/* Before --resume touches any file: the checkpoint is a regular file of this run (same
 * resolved scene, a progress record of this build: refuse_checkpoint_tag) and every partial
 * output is at least as long as it recorded (check_partial_outputs). */
static int load_checkpoint(run *r, crater_error *err) {
  const char *dir = r->opt->out_dir;
  char path[4096 + 64];
  crater_run_path(path, sizeof path, dir, CRATER_RUN_CHECKPOINT);
  struct stat st;
  if (stat(path, &st) != 0) {
    char summary[4096 + 64];
    crater_run_path(summary, sizeof summary, dir, CRATER_RUN_SUMMARY);
    if (crater_file_exists(summary))
      return crater_fail(err, 2, "%s: the run is finished (summary.json is written): nothing to "
                         "resume; use --force to run it again", dir);
    return crater_fail(err, 2, "%s: no checkpoint to resume from", dir);
  }
  if (!S_ISREG(st.st_mode)) return crater_fail(err, 2, "%s: not a regular file", path);
  char *tag = NULL;
  void *extra = NULL;
  size_t extra_size = 0;
  if (crater_state_load(&r->state, &r->model, path, &tag, &extra, &extra_size, err)) return -1;
  int refused = refuse_checkpoint_tag(r->scene, tag, path, dir, err);
  free(tag);
  if (refused) return free(extra), -1;
  run_progress pr;
  if (!extra || extra_size < sizeof pr) {
    free(extra);
    return crater_fail(err, 2, "%s: written by another build of crater (no run progress it can read)", path);
  }
  memcpy(&pr, extra, sizeof pr);
  const size_t per_snapshot = sizeof(double) + sizeof(int64_t); /* its time and its output step */
  if (pr.snapshots < 0 || (size_t)pr.snapshots > (extra_size - sizeof pr) / per_snapshot ||
      extra_size != sizeof pr + (size_t)pr.snapshots * per_snapshot) {
    free(extra);
    return crater_fail(err, 2, "%s: written by another build of crater (run progress of %zu bytes)",
                       path, extra_size);
  }
  if (check_partial_outputs(dir, &pr, err)) return free(extra), -1;
  r->pr = pr;
  r->snapshot_capacity = r->pr.snapshots + 16;
  r->snapshot_times = crater_alloc((size_t)r->snapshot_capacity * sizeof(double));
  r->snapshot_steps = crater_alloc((size_t)r->snapshot_capacity * sizeof(int64_t));
  if (r->pr.snapshots) {
    size_t times_size = (size_t)r->pr.snapshots * sizeof(double);
    memcpy(r->snapshot_times, (char *)extra + sizeof pr, times_size);
    memcpy(r->snapshot_steps, (char *)extra + sizeof pr + times_size, (size_t)r->pr.snapshots * sizeof(int64_t));
  }
  free(extra);
  return 0;
}

static int run_in_folder(const crater_scene *scene_in, const crater_run_options *opt, int writer, crater_error *err);

int crater_run(const crater_scene *scene_in, const crater_run_options *opt, crater_error *err) {
  /* a split run's files are rank 0's */
  int writer = !opt->split || run_ranks_rank() == 0;
  int lock = writer ? lock_run_folder(opt->out_dir, !opt->resume, err) : INT_MAX;
  if (opt->split && run_ranks_worst(lock < 0)) {
    if (lock >= 0) crater_fail(err, 1, "rank 0 failed");
    lock = -1;
  }
  if (lock < 0) return -1;
  int rc = run_in_folder(scene_in, opt, writer, err);
  if (lock != INT_MAX) close(lock);
  return rc;
}

static int run_in_folder(const crater_scene *scene_in, const crater_run_options *opt, int writer, crater_error *err) {
  run r;
  memset(&r, 0, sizeof r);
  r.opt = opt;
  r.writer = writer;
  r.whole_step = r.contacts_step = -1;
  crater_state_init(&r.whole);
  crater_scene resumed;
  r.start_wall = crater_wall_seconds();
  if (opt->resume) {
    char path[4096 + 32];
    if (!crater_file_exists(crater_run_path(path, sizeof path, opt->out_dir, CRATER_RUN_SCENE))) return crater_fail(err, 2, "%s: no run to resume here (no scene.yaml)", opt->out_dir);
    if (crater_scene_load(&resumed, path, err) || crater_scene_validate(&resumed, err)) return -1;
    r.scene = &resumed;
  } else {
    r.scene = scene_in;
  }
  const crater_scene *sc = r.scene;
  crater_model_from_scene(&r.model, sc);
  r.model.dt_at_rebuild = 1; /* fragments far from the walls step at their own stable dt */
  crater_state_init(&r.state);
  int rc = -1;
  /* every rank reads the checkpoint; rank 0 opens the files */
  if (agree(&r, opt->resume ? load_checkpoint(&r, err) : 0, err)) goto done;
  if (agree(&r, r.writer ? crater_outputs_open(&r.out, opt->out_dir, sc, opt->force, opt->resume, err) : 0, err)) goto done;
  if (opt->resume) {
    r.out.settle = r.pr.settle; /* the outputs were opened after the checkpoint was read */
    if (agree(&r, r.writer ? crater_outputs_truncate(&r.out, r.pr.bytes_timeseries, r.pr.bytes_blows, r.pr.bytes_psd,
                                                     r.pr.bytes_profiles, err) : 0, err))
      goto done;
  } else {
    /* every rank takes the cached bed, or settles it with the others (rank 0 writes it) */
    if (agree(&r, prepare_bed(&r, err), err)) goto done;
    begin_run_phase(&r);
    if (agree(&r, checkpoint(&r, err), err)) goto done;
  }
  if (opt->split && agree(&r, run_ranks_begin(&r.state, &r.model, err), err)) goto done;
  if (opt->split) bed_counts(&r, &r.grains, NULL), warn_memory(&r);
  if (run_loop(&r, err)) goto done;
  /* the end of the run: a last snapshot, the files into place, the movie */
  if (output_step(&r, 1, err)) goto done;
  r.out.wall_settle = r.pr.wall_settle;
  r.out.wall_run = r.pr.wall_run;
  r.out.run_steps = r.pr.run_steps;
  r.out.particle_steps = r.pr.particle_steps;
  bed_counts(&r, &r.out.final_particles, NULL);
  r.out.final_crater_depth = r.pr.prev_crater_depth;
  r.out.broken_total = r.pr.n_broken_total;
  r.out.final_br = r.pr.br;
  r.out.bed_height = r.pr.bed_height;
  r.out.bed_porosity = r.pr.bed_porosity;
  r.out.final_residual = crater_energy_residual(&r.state.energy);
  r.out.final_input = crater_energy_input(&r.state.energy);
  r.out.dt = r.state.dt;
  r.out.profile = r.state.profile;
  r.out.finishing = opt->finishing;
  r.out.finishing_user = opt->finishing_user;
  if (r.writer) {
    if (opt->progress) {
      crater_run_status st = {.phase = "movie", .blow = r.pr.blow, .blows = (int)sc->tamping_blows, .fraction_done = 1};
      opt->progress(opt->progress_user, &st);
    }
    rc = crater_outputs_finish(&r.out, r.opt->render != NULL, r.pr.frames, crater_wall_seconds() - r.start_wall, err);
    char path[4096 + 32];
    if (rc == 0) unlink(crater_run_path(path, sizeof path, opt->out_dir, CRATER_RUN_CHECKPOINT));
  } else {
    rc = 0;
  }
  rc = agree(&r, rc, err);
done:
  run_ranks_end(&r.state);
  crater_outputs_close(&r.out);
  crater_state_free(&r.state);
  crater_state_free(&r.whole);
  crater_model_free(&r.model);
  crater_snapshot_free(&r.snap);
  if (r.have_frame) crater_image_free(&r.frame);
  free(r.snapshot_times);
  free(r.snapshot_steps);
  return rc;
}
