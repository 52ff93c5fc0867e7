#define _POSIX_C_SOURCE 200809L
#include "sim/run.h"

#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "engine/engine.h"
#include "sim/outputs.h"
#include "sim/psd.h"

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
  int64_t bytes_timeseries, bytes_blows, bytes_psd;
  int64_t snapshots, frames;
  int64_t break_index;        /* the next breakage check is due at t >= index * interval */
  double psd_s0, psd_d_max;   /* initial PSD integral in the measurement region; d_M */
  double psd_z_top;           /* top of the measurement region: the untamped surface */
  double br;                  /* relative breakage after the last blow */
  double bed_height, bed_porosity; /* of the settled bed, before the first blow */
  double wall_settle;         /* wall seconds of settling (not part of any deterministic output) */
  double wall_run;
  int64_t particle_steps;
  /* the impact stress over the current time-series interval: its integral and duration */
  double stress_integral, stress_time;
} run_progress;

typedef struct run {
  const crater_scene *scene;
  const crater_run_options *opt;
  crater_model model;
  crater_state state;
  run_progress pr;
  crater_outputs out;
  double *snapshot_times;     /* (snapshots) */
  int64_t snapshot_capacity;
  double last_checkpoint_wall, start_wall, phase_wall_start;
  int64_t phase_steps_start, phase_particle_steps_start;
  crater_snapshot snap;
  crater_image frame;
  int have_frame;
} run;

void crater_run_options_default(crater_run_options *opt) {
  memset(opt, 0, sizeof *opt);
  opt->checkpoint_wall_seconds = 600.0;
}

/* ---------------------------------------------------------------- bed cache */

static uint64_t fnv_text(const char *s, uint64_t h) {
  for (; *s; s++) h = (h ^ (unsigned char)*s) * 0x100000001b3ull;
  return h;
}

static uint64_t file_hash(const char *path) {
  FILE *fp = fopen(path, "rb");
  uint64_t h = 0xcbf29ce484222325ull;
  if (!fp) return 0;
  int c;
  while ((c = fgetc(fp)) != EOF) h = (h ^ (unsigned char)c) * 0x100000001b3ull;
  fclose(fp);
  return h;
}

char *crater_bed_key(const crater_scene *scene) {
  static const char *const keys[] = {
      "seed", "gravity", "container.diameter", "container.height", "container.kn", "container.ks",
      "container.friction", "particles.count", "particles.file", "particles.radius", "particles.density",
      "particles.kn", "particles.ks", "particles.rh", "particles.friction", "particles.rolling_friction",
      "particles.damping",
      "settle.damping", "settle.ratio", "settle.max_time", "time.safety"};
  size_t cap = 4096, len = 0;
  char *text = crater_alloc(cap);
  text[0] = 0;
  for (size_t k = 0; k < sizeof keys / sizeof keys[0]; k++) {
    char value[CRATER_TEXT_MAX + 64];
    crater_scene_value_text(scene, keys[k], value, sizeof value);
    char line[CRATER_TEXT_MAX + 256];
    int n = snprintf(line, sizeof line, "%s: %s\n", keys[k], value);
    if (!strcmp(keys[k], "particles.file") && scene->particles_file[0])
      n += snprintf(line + n, sizeof line - (size_t)n, "particles.file.fnv64: %016llx\n",
                    (unsigned long long)file_hash(scene->particles_file));
    while (len + (size_t)n + 1 > cap) text = crater_realloc(text, cap *= 2);
    memcpy(text + len, line, (size_t)n + 1);
    len += (size_t)n;
  }
  return text;
}

static void settle_progress(void *user, const crater_state *s, double ratio) {
  run *r = user;
  if (!r->opt->progress) return;
  crater_run_status st = {"settling", 0, (int)r->scene->tamping_blows, s->time, ratio, 0, 0, 0, s->particles.count};
  double wall = crater_wall_seconds() - r->phase_wall_start;
  st.wall_seconds = wall;
  st.particle_steps_per_s = wall > 0 ? (double)(s->step - r->phase_steps_start) * (double)s->particles.count / wall : 0;
  st.fraction_done = r->scene->settle_max_time > 0 ? s->time / r->scene->settle_max_time : 1;
  r->opt->progress(r->opt->progress_user, &st);
}

/* Reuses the settled bed when one with the same key exists, else builds and saves it. */
static int prepare_bed(run *r, crater_error *err) {
  const crater_scene *sc = r->scene;
  char bed_dir[4096], path[4096 + 64];
  if (r->opt->bed_dir) snprintf(bed_dir, sizeof bed_dir, "%s", r->opt->bed_dir);
  else {
    char parent[4096];
    crater_path_dirname(parent, sizeof parent, r->opt->out_dir);
    crater_path_join(bed_dir, sizeof bed_dir, parent, "beds");
  }
  char *key = crater_bed_key(sc);
  snprintf(path, sizeof path, "%s/bed-%016llx.state", bed_dir, (unsigned long long)fnv_text(key, 0xcbf29ce484222325ull));
  /* the bed is settled without a hammer, whatever this scene's blows */
  crater_model bed_model = r->model;
  memset(&bed_model.hammer, 0, sizeof bed_model.hammer);
  if (sc->settle_damping >= 0.0) bed_model.damping = sc->settle_damping;
  char *tag = NULL;
  int reused = 0;
  if (crater_file_exists(path)) {
    crater_error e2 = {0};
    if (crater_state_load(&r->state, &bed_model, path, &tag, NULL, NULL, &e2) == 0 && tag && !strcmp(tag, key))
      reused = 1;
    free(tag);
  }
  if (!reused) {
    crater_state_free(&r->state);
    crater_state_init(&r->state);
    if (sc->particles_file[0]) {
      crater_packing packing;
      if (crater_packing_read_csv(&packing, sc->particles_file, err)) return free(key), -1;
      int rc = crater_bed_from_packing(&r->state, &bed_model, &packing, err);
      crater_packing_free(&packing);
      if (rc) return free(key), -1;
    } else if (crater_bed_generate(&r->state, &bed_model, sc, err)) {
      return free(key), -1;
    }
    r->state.dt = crater_stable_dt(&r->state, &bed_model);
    r->phase_wall_start = crater_wall_seconds();
    r->phase_steps_start = r->state.step;
    crater_bed_settle(&r->state, &bed_model, sc->settle_ratio, sc->settle_max_time, settle_progress, r);
    r->pr.wall_settle = crater_wall_seconds() - r->phase_wall_start;
    if (crater_mkdir_p(bed_dir, err) || crater_state_save(&r->state, path, key, NULL, 0, err)) return free(key), -1;
  }
  free(key);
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

static int64_t count_fragments(const crater_state *s) {
  int64_t n = 0;
  for (int64_t i = 0; i < s->particles.count; i++) n += s->particles.generation[i] > 0;
  return n;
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
  row.n_particles = s->particles.count;
  row.n_fragments = count_fragments(s);
  row.energy = *e;
  row.residual = crater_energy_residual(e);
  row.dt = s->dt;
  return crater_outputs_series_row(&r->out, &row, err);
}

/* ---------------------------------------------------------------- output steps */

static void fill_snapshot(run *r) {
  const crater_state *s = &r->state;
  const crater_particles *p = &s->particles;
  crater_snapshot *snap = &r->snap;
  if (snap->count != p->count) {
    crater_snapshot_free(snap);
    crater_snapshot_alloc(snap, p->count);
  }
  snap->step = r->pr.output_index;
  snap->time = s->time - r->pr.t0;
  snap->blow = r->pr.blow;
  snap->blows = (int)r->scene->tamping_blows;
  snap->drop_height = r->scene->tamping_drop_height;
  snap->crater_depth = crater_depth_now(r);
  snap->br = r->pr.br;
  snap->n_fragments = count_fragments(s);
  snap->container_diameter = r->scene->container_diameter;
  snap->container_height = r->scene->container_height;
  snap->hammer_present = s->hammer.active;
  memcpy(snap->hammer_center, s->hammer.x, sizeof snap->hammer_center);
  memcpy(snap->hammer_quat, s->hammer.active ? s->hammer.q : (const double[4]){1, 0, 0, 0}, sizeof snap->hammer_quat);
  snap->hammer_diameter = r->scene->hammer_diameter;
  snap->hammer_height = r->scene->hammer_height;
  snap->hammer_rim = r->model.hammer.pebble_radius;
  snap->hammer_axis_xy[0] = snap->hammer_axis_xy[1] = 0.0;
  for (int64_t i = 0; i < p->count; i++) {
    snap->id[i] = p->id[i];
    snap->parent[i] = p->parent[i];
    snap->generation[i] = p->generation[i];
    snap->radius[i] = p->radius[i];
    for (int c = 0; c < 3; c++) {
      snap->position[3 * i + c] = p->x[3 * i + c];
      snap->velocity[3 * i + c] = p->v[3 * i + c];
      snap->displacement[3 * i + c] = p->x[3 * i + c] - p->x_ref[3 * i + c];
    }
  }
  crater_particle_measures(s, &r->model, snap->stress, snap->criticality);
  crater_snapshot_round(snap); /* what the file will hold, so the frame is what a re-render draws */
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

static int output_step_untimed(run *r, int force_snapshot, crater_error *err) {
  const crater_scene *sc = r->scene;
  if (!force_snapshot && !output_step_due(r)) return 0;
  int64_t per_snapshot = (int64_t)llround(sc->output_snapshot_every / sc->output_every);
  if (per_snapshot < 1) per_snapshot = 1;
  int want_snapshot = sc->output_snapshots && (force_snapshot || r->pr.output_index % per_snapshot == 0);
  int want_frame = r->opt->render && (sc->output_frames || sc->output_movie) && !force_snapshot;
  if (!want_snapshot && !want_frame) return 0;
  fill_snapshot(r);
  if (want_snapshot) {
    if (r->pr.snapshots + 1 > r->snapshot_capacity) {
      r->snapshot_capacity = 2 * (r->pr.snapshots + 16);
      r->snapshot_times = crater_realloc(r->snapshot_times, (size_t)r->snapshot_capacity * sizeof(double));
    }
    r->snapshot_times[r->pr.snapshots] = r->snap.time;
    if (crater_outputs_snapshot(&r->out, &r->snap, r->pr.snapshots, r->snapshot_times, err)) return -1;
    r->pr.snapshots++;
  }
  if (want_frame) {
    if (!r->have_frame) {
      crater_image_alloc(&r->frame, (int)sc->render_width, (int)sc->render_height);
      r->have_frame = 1;
    }
    if (r->opt->render(r->opt->render_user, &r->snap, &r->frame, err)) return -1;
    if (crater_outputs_frame(&r->out, &r->frame, r->pr.frames, err)) return -1;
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

static int checkpoint(run *r, crater_error *err) {
  if (crater_outputs_flush(&r->out, err)) return -1;
  r->pr.bytes_timeseries = r->out.bytes_timeseries;
  r->pr.bytes_blows = r->out.bytes_blows;
  r->pr.bytes_psd = r->out.bytes_psd;
  size_t extra_size = sizeof r->pr + (size_t)r->pr.snapshots * sizeof(double);
  char *extra = crater_alloc(extra_size);
  memcpy(extra, &r->pr, sizeof r->pr);
  if (r->pr.snapshots) memcpy(extra + sizeof r->pr, r->snapshot_times, (size_t)r->pr.snapshots * sizeof(double));
  char path[4096 + 32];
  snprintf(path, sizeof path, "%s/checkpoint.state", r->opt->out_dir);
  int rc = crater_state_save(&r->state, path, "checkpoint", extra, extra_size, err);
  free(extra);
  r->last_checkpoint_wall = crater_wall_seconds();
  return rc;
}

/* ---------------------------------------------------------------- the run */

static void report(run *r, const char *phase) {
  if (!r->opt->progress) return;
  const crater_scene *sc = r->scene;
  crater_run_status st;
  memset(&st, 0, sizeof st);
  st.phase = phase;
  st.blow = r->pr.blow;
  st.blows = (int)sc->tamping_blows;
  st.time = r->state.time - r->pr.t0;
  st.particles = r->state.particles.count;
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
  if (sc->breakage_enabled) {
    crater_region region = {0.5 * sc->breakage_measure_diameter, sc->breakage_measure_height, r->pr.psd_z_top};
    enum { MAX_SIZES = 256 };
    double diameter[MAX_SIZES], passing[MAX_SIZES];
    int n = crater_psd(&r->state, &region, MAX_SIZES, diameter, passing);
    if (crater_outputs_psd_rows(&r->out, r->pr.blow, n, diameter, passing, err)) return -1;
    double bp = crater_br_potential(sc->breakage_min_diameter, r->pr.psd_d_max, sc->breakage_fractal_dimension, r->pr.psd_s0);
    double bt = crater_psd_integral(&r->state, &region, r->pr.psd_d_max) - r->pr.psd_s0;
    r->pr.br = bp > 0.0 ? bt / bp : 0.0;
  }
  row.br = r->pr.br;
  row.duration = r->state.time - r->pr.blow_start;
  row.impact_velocity = sqrt(2.0 * r->model.gravity * sc->tamping_drop_height);
  row.drop_energy = r->model.hammer.mass * r->model.gravity * sc->tamping_drop_height;
  row.energy_residual = crater_energy_residual(&r->state.energy) - r->pr.blow_residual_start;
  row.start_height = r->pr.place_bottom - r->pr.prev_rest_bottom;
  row.first_contact_radius = r->pr.first_contact_radius;
  row.sibling_overlap = crater_sibling_overlap(&r->state);
  if (crater_outputs_blow_row(&r->out, &row, err)) return -1;
  r->pr.prev_crater_depth = depth;
  r->pr.prev_rest_bottom = crater_hammer_bottom_z(&r->state, &r->model);
  /* a snapshot at the end of every blow */
  if (output_step(r, 1, err)) return -1;
  if (r->pr.blow < sc->tamping_blows) {
    /* the crane lifts the hammer: the grains on its top face fall back, the bed comes to rest */
    crater_hammer_remove(&r->state, &r->model);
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
  double bottom = crater_hammer_place(&r->state, &r->model, 0.0, 0.0, sc->tamping_gap, v0);
  r->pr.place_bottom = bottom;
  r->pr.first_contact_radius = -1.0;
  if (r->pr.blow == 1) {
    /* the reference is the untamped surface under the hammer, not the gap above it */
    r->pr.z_ref = bottom - sc->tamping_gap;
    r->pr.prev_rest_bottom = r->pr.z_ref;
    /* the measurement region's top is the untamped surface; its initial PSD is F_0 */
    r->pr.psd_z_top = bottom;
    double dmax = 0.0;
    for (int64_t i = 0; i < r->state.particles.count; i++)
      if (2.0 * r->state.particles.radius[i] > dmax) dmax = 2.0 * r->state.particles.radius[i];
    r->pr.psd_d_max = dmax;
    crater_region region = {0.5 * sc->breakage_measure_diameter, sc->breakage_measure_height, bottom};
    r->pr.psd_s0 = crater_psd_integral(&r->state, &region, dmax);
  }
  r->pr.blow_start = r->state.time;
  r->pr.rest_since = -1.0;
  r->pr.peak_stress = 0.0;
  r->pr.n_broken_blow = 0;
  r->pr.blow_residual_pending = 1;
  r->pr.phase = PHASE_BLOW;
  return 0;
}

/* With the hammer lifted, the bed's largest grain speed is read every this many steps (a pass
 * over the grains; rest_time spans many of them). */
enum { BED_REST_CHECK_EVERY = 20 };

/* One step of the run phase with its monitors. Returns 1 when the phase is over. */
static int run_step(run *r, crater_error *err) {
  const crater_scene *sc = r->scene;
  crater_state *s = &r->state;
  crater_step(s, &r->model);
  r->pr.run_steps++;
  r->pr.particle_steps += s->particles.count;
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
  if (sc->breakage_enabled &&
      t >= (double)r->pr.break_index * sc->breakage_interval - 1e-12 * sc->breakage_interval) {
    if (r->pr.break_index > 0) {
      int64_t broken = crater_breakage_check(s, &r->model, NULL);
      r->pr.n_broken_blow += broken;
      r->pr.n_broken_total += broken;
    }
    r->pr.break_index++;
  }
  if (r->pr.phase == PHASE_BLOW) {
    if (r->pr.first_contact_radius < 0.0 && s->hammer.contacts.count > 0)
      r->pr.first_contact_radius = crater_hammer_contact_radius(s, &r->model);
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
    /* the bed is at rest when every grain stays slower than rest_speed for rest_time */
    if (r->pr.run_steps % BED_REST_CHECK_EVERY == 0) {
      if (crater_max_speed(s) < sc->tamping_rest_speed) {
        if (r->pr.rest_since < 0) r->pr.rest_since = s->time;
      } else {
        r->pr.rest_since = -1.0;
      }
    }
    int at_rest = r->pr.rest_since >= 0 && s->time - r->pr.rest_since >= sc->tamping_rest_time;
    if (at_rest || s->time - r->pr.lift_start >= sc->tamping_lift_time) return 1;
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
    if (r->pr.phase == PHASE_BLOW_START) start_blow(r);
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
      if (crater_wall_seconds() - r->last_checkpoint_wall >= r->opt->checkpoint_wall_seconds && checkpoint(r, err))
        return -1;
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
  memset(&r->pr, 0, sizeof r->pr);
  r->pr.wall_settle = wall_settle;
  r->pr.t0 = s->time;
  r->pr.rest_since = -1.0;
  r->pr.phase = r->scene->tamping_blows > 0 ? PHASE_BLOW_START : PHASE_DURATION;
  crater_bed_surface(s, &r->model, &r->pr.bed_height, &r->pr.bed_porosity);
  crater_energy_reset(s, &r->model);
  return 0;
}

int crater_run(const crater_scene *scene_in, const crater_run_options *opt, crater_error *err) {
  run r;
  memset(&r, 0, sizeof r);
  r.opt = opt;
  crater_scene resumed;
  r.start_wall = crater_wall_seconds();
  if (opt->resume) {
    char path[4096 + 32];
    snprintf(path, sizeof path, "%s/scene.yaml", opt->out_dir);
    if (!crater_file_exists(path)) return crater_fail(err, 2, "%s: no run to resume here (no scene.yaml)", opt->out_dir);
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
  if (crater_outputs_open(&r.out, opt->out_dir, sc, opt->force, opt->resume, err)) goto done;
  if (opt->resume) {
    char path[4096 + 32];
    snprintf(path, sizeof path, "%s/checkpoint.state", opt->out_dir);
    void *extra = NULL;
    size_t extra_size = 0;
    if (!crater_file_exists(path)) {
      crater_fail(err, 2, "%s: no checkpoint to resume from", opt->out_dir);
      goto done;
    }
    if (crater_state_load(&r.state, &r.model, path, NULL, &extra, &extra_size, err)) goto done;
    if (extra_size < sizeof r.pr) {
      free(extra);
      crater_fail(err, 1, "%s: checkpoint has no run progress", path);
      goto done;
    }
    memcpy(&r.pr, extra, sizeof r.pr);
    r.snapshot_capacity = r.pr.snapshots + 16;
    r.snapshot_times = crater_alloc((size_t)r.snapshot_capacity * sizeof(double));
    memcpy(r.snapshot_times, (char *)extra + sizeof r.pr, (size_t)r.pr.snapshots * sizeof(double));
    free(extra);
    if (crater_outputs_truncate(&r.out, r.pr.bytes_timeseries, r.pr.bytes_blows, r.pr.bytes_psd, err)) goto done;
  } else {
    if (prepare_bed(&r, err)) goto done;
    begin_run_phase(&r);
    if (checkpoint(&r, err)) goto done;
  }
  if (run_loop(&r, err)) goto done;
  /* the end of the run: a last snapshot, the files into place, the movie */
  if (output_step(&r, 1, err)) goto done;
  r.out.wall_settle = r.pr.wall_settle;
  r.out.wall_run = r.pr.wall_run;
  r.out.run_steps = r.pr.run_steps;
  r.out.particle_steps = r.pr.particle_steps;
  r.out.final_particles = r.state.particles.count;
  r.out.final_crater_depth = r.pr.prev_crater_depth;
  r.out.broken_total = r.pr.n_broken_total;
  r.out.final_br = r.pr.br;
  r.out.bed_height = r.pr.bed_height;
  r.out.bed_porosity = r.pr.bed_porosity;
  r.out.final_residual = crater_energy_residual(&r.state.energy);
  r.out.final_input = crater_energy_input(&r.state.energy);
  r.out.dt = r.state.dt;
  r.out.profile = r.state.profile;
  if (opt->progress) {
    crater_run_status st = {"movie", r.pr.blow, (int)sc->tamping_blows, 0, 0, 0, 1, 0, 0};
    opt->progress(opt->progress_user, &st);
  }
  if (crater_outputs_finish(&r.out, r.opt->render != NULL, r.pr.frames, crater_wall_seconds() - r.start_wall, err)) goto done;
  char path[4096 + 32];
  snprintf(path, sizeof path, "%s/checkpoint.state", opt->out_dir);
  unlink(path);
  rc = 0;
done:
  crater_outputs_close(&r.out);
  crater_state_free(&r.state);
  crater_model_free(&r.model);
  crater_snapshot_free(&r.snap);
  if (r.have_frame) crater_image_free(&r.frame);
  free(r.snapshot_times);
  return rc;
}
