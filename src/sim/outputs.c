#define _POSIX_C_SOURCE 200809L
#include "sim/outputs.h"

#include "util/run_files.h"

#include <dirent.h>
#include <json-c/json.h>
#include <json-c/printbuf.h>
#include <errno.h>
#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static const char *const SERIES_HEADER =
    "t,blow,hammer_z,hammer_vz,crater_depth,hammer_stress,n_particles,n_fragments,kinetic_energy,"
    "energy_residual,potential_energy,elastic_energy,damping_energy,hysteresis_energy,friction_energy,"
    "breakage_energy,hammer_work,dt,hammer_x,hammer_y,hammer_tilt\n";
static const char *const BLOWS_HEADER =
    "blow,drop_height,crater_depth,crater_increment,peak_stress,n_broken,br,duration,impact_velocity,"
    "drop_energy,energy_residual,start_height,first_contact_radius,sibling_overlap\n";
static const char *const PSD_HEADER = "blow,diameter,fraction_passing\n";
static const char *const PROFILES_HEADER = "blow,profile,position,porosity,coordination,particles\n";

/* Unlinks the files of `folder` that `ours` picks. */
static void sweep(const char *folder, int (*ours)(const char *name)) {
  DIR *d = opendir(folder);
  if (!d) return;
  struct dirent *e;
  while ((e = readdir(d))) {
    if (!ours(e->d_name)) continue;
    char path[4600];
    snprintf(path, sizeof path, "%s/%s", folder, e->d_name);
    unlink(path);
  }
  closedir(d);
}

static int is_frame_or_snapshot(const char *n) {
  size_t len = strlen(n);
  return len > 4 && (!strcmp(n + len - 4, ".png") || !strcmp(n + len - 4, ".vtp") || !strcmp(n + len - 4, ".pvd") ||
                     (len > 5 && !strcmp(n + len - 5, ".pvtp")));
}

/* Removes the files a run writes (only those: anything else in the folder stays). */
static void remove_run_files(const char *dir) {
  static const crater_run_file files[] = {CRATER_RUN_TIMESERIES, CRATER_RUN_BLOWS, CRATER_RUN_PSD, CRATER_RUN_PROFILES};
  static const crater_run_file others[] = {CRATER_RUN_SUMMARY, CRATER_RUN_MOVIE, CRATER_RUN_CHECKPOINT, CRATER_RUN_SCENE};
  char path[4400];
  for (size_t k = 0; k < sizeof files / sizeof files[0]; k++) {
    unlink(crater_run_path(path, sizeof path, dir, files[k]));
    unlink(crater_run_partial_path(path, sizeof path, dir, files[k]));
  }
  for (size_t k = 0; k < sizeof others / sizeof others[0]; k++) unlink(crater_run_path(path, sizeof path, dir, others[k]));
  static const crater_run_file folders[] = {CRATER_RUN_FRAMES, CRATER_RUN_SNAPSHOTS, CRATER_RUN_FRAMES_HIDDEN};
  for (size_t k = 0; k < sizeof folders / sizeof folders[0]; k++) {
    crater_run_path(path, sizeof path, dir, folders[k]);
    sweep(path, is_frame_or_snapshot);
    rmdir(path);
  }
}

/* A killed run can leave the temporaries of its atomic writes (a snapshot, a frame, the
 * movie, a plot: a run is killed while drawing its plots too): a resumed run sweeps them
 * away, so the folder ends exactly as an uninterrupted run leaves it. */
static void remove_stale_temporaries(const char *dir) {
  static const crater_run_file folders[] = {CRATER_RUN_SNAPSHOTS, CRATER_RUN_FRAMES, CRATER_RUN_FRAMES_HIDDEN,
                                            CRATER_RUN_PLOTS};
  crater_temp_clean(dir);
  for (size_t k = 0; k < sizeof folders / sizeof folders[0]; k++) {
    char sub[4300];
    crater_temp_clean(crater_run_path(sub, sizeof sub, dir, folders[k]));
  }
}

static FILE *open_partial(crater_outputs *o, crater_run_file name, const char *header, int resume, crater_error *err) {
  char path[4400];
  crater_run_partial_path(path, sizeof path, o->dir, name);
  FILE *fp = fopen(path, resume ? "r+b" : "wb");
  if (!fp) {
    crater_fail(err, 1, "%s: cannot write: %s", path, strerror(errno));
    return NULL;
  }
  if (!resume) fputs(header, fp);
  return fp;
}

int crater_outputs_open(crater_outputs *o, const char *dir, const crater_scene *scene, int force, int resume,
                        crater_error *err) {
  memset(o, 0, sizeof *o);
  snprintf(o->dir, sizeof o->dir, "%s", dir);
  o->scene = scene;
  char path[4400];
  crater_run_path(path, sizeof path, dir, CRATER_RUN_SCENE);
  char *mine = crater_scene_yaml_text(scene);
  if (!resume && crater_file_exists(path)) {
    char *theirs = crater_read_file(path, NULL);
    int same = theirs && !strcmp(theirs, mine);
    free(theirs);
    if (!force) {
      free(mine);
      if (same)
        return crater_fail(err, 2,
                           "%s already holds results of this scene: use --resume to continue an unfinished run, "
                           "or --force to run it again",
                           dir);
      return crater_fail(err, 2,
                         "%s holds the results of another scene: use --force to replace them, or -o to choose "
                         "another folder",
                         dir);
    }
    remove_run_files(dir);
  } else if (!resume && crater_file_exists(dir) && !crater_dir_is_empty(dir) && !force) {
    free(mine);
    return crater_fail(err, 2, "%s is not empty and holds no crater run: use -o to choose another folder", dir);
  } else if (!resume && force) {
    remove_run_files(dir);
  }
  if (crater_mkdir_p(dir, err)) return free(mine), -1;
  if (resume) remove_stale_temporaries(dir);
  o->frames_are_temporary = !scene->output_frames;
  crater_run_path(o->frames_dir, sizeof o->frames_dir, dir,
                  o->frames_are_temporary ? CRATER_RUN_FRAMES_HIDDEN : CRATER_RUN_FRAMES);
  char snaps[4400];
  crater_run_path(snaps, sizeof snaps, dir, CRATER_RUN_SNAPSHOTS);
  if ((scene->output_frames || scene->output_movie) && crater_mkdir_p(o->frames_dir, err)) return free(mine), -1;
  if (scene->output_snapshots && crater_mkdir_p(snaps, err)) return free(mine), -1;
  if (!resume) {
    crater_afile af;
    if (crater_afile_open(&af, path, err)) return free(mine), -1;
    fputs(mine, af.fp);
    if (crater_afile_commit(&af, err)) return free(mine), -1;
  }
  free(mine);
  if (!(o->timeseries = open_partial(o, CRATER_RUN_TIMESERIES, SERIES_HEADER, resume, err))) return -1;
  if (!(o->blows = open_partial(o, CRATER_RUN_BLOWS, BLOWS_HEADER, resume, err))) return -1;
  if (!(o->psd = open_partial(o, CRATER_RUN_PSD, PSD_HEADER, resume, err))) return -1;
  if (!(o->profiles = open_partial(o, CRATER_RUN_PROFILES, PROFILES_HEADER, resume, err))) return -1;
  return 0;
}

static void put_number(FILE *fp, double x, int last) {
  char buf[32];
  fputs(crater_fmt_double(buf, x), fp);
  fputc(last ? '\n' : ',', fp);
}

int crater_outputs_series_row(crater_outputs *o, const crater_series_row *row, crater_error *err) {
  FILE *fp = o->timeseries;
  const crater_energy *e = &row->energy;
  double nan_if_none = row->hammer ? 0.0 : NAN;
  put_number(fp, row->t, 0);
  fprintf(fp, "%d,", row->blow);
  put_number(fp, row->hammer ? row->hammer_z : nan_if_none, 0);
  put_number(fp, row->hammer ? row->hammer_vz : nan_if_none, 0);
  put_number(fp, row->crater_depth, 0);
  put_number(fp, row->hammer_stress, 0);
  fprintf(fp, "%lld,%lld,", (long long)row->n_particles, (long long)row->n_fragments);
  put_number(fp, e->kinetic, 0);
  put_number(fp, row->residual, 0);
  put_number(fp, e->potential, 0);
  put_number(fp, e->elastic, 0);
  put_number(fp, e->damping, 0);
  put_number(fp, e->hysteresis, 0);
  put_number(fp, e->friction, 0);
  put_number(fp, e->injected, 0);
  put_number(fp, e->hammer_work, 0);
  put_number(fp, row->dt, 0);
  put_number(fp, row->hammer ? row->hammer_x : nan_if_none, 0);
  put_number(fp, row->hammer ? row->hammer_y : nan_if_none, 0);
  put_number(fp, row->hammer ? row->hammer_tilt : nan_if_none, 1);
  if (ferror(fp)) return crater_fail(err, 1, "%s/%s" CRATER_RUN_PARTIAL ": write failed", o->dir, crater_run_file_name(CRATER_RUN_TIMESERIES));
  return 0;
}

int crater_outputs_blow_row(crater_outputs *o, const crater_blow_row *row, crater_error *err) {
  FILE *fp = o->blows;
  fprintf(fp, "%d,", row->blow);
  put_number(fp, row->drop_height, 0);
  put_number(fp, row->crater_depth, 0);
  put_number(fp, row->crater_increment, 0);
  put_number(fp, row->peak_stress, 0);
  fprintf(fp, "%lld,", (long long)row->n_broken);
  put_number(fp, row->br, 0);
  put_number(fp, row->duration, 0);
  put_number(fp, row->impact_velocity, 0);
  put_number(fp, row->drop_energy, 0);
  put_number(fp, row->energy_residual, 0);
  put_number(fp, row->start_height, 0);
  put_number(fp, row->first_contact_radius, 0);
  put_number(fp, row->sibling_overlap, 1);
  if (ferror(fp)) return crater_fail(err, 1, "%s/%s" CRATER_RUN_PARTIAL ": write failed", o->dir, crater_run_file_name(CRATER_RUN_BLOWS));
  return 0;
}

int crater_outputs_psd_rows(crater_outputs *o, int blow, int n, const double *diameter, const double *passing,
                            crater_error *err) {
  for (int k = 0; k < n; k++) {
    fprintf(o->psd, "%d,", blow);
    put_number(o->psd, diameter[k], 0);
    put_number(o->psd, passing[k], 1);
  }
  if (ferror(o->psd)) return crater_fail(err, 1, "%s/%s" CRATER_RUN_PARTIAL ": write failed", o->dir, crater_run_file_name(CRATER_RUN_PSD));
  return 0;
}

int crater_outputs_profile_row(crater_outputs *o, int blow, const char *profile, double position, double porosity,
                               double coordination, int64_t particles, crater_error *err) {
  fprintf(o->profiles, "%d,%s,", blow, profile);
  put_number(o->profiles, position, 0);
  put_number(o->profiles, porosity, 0);
  put_number(o->profiles, coordination, 0);
  fprintf(o->profiles, "%lld\n", (long long)particles);
  if (ferror(o->profiles)) return crater_fail(err, 1, "%s/%s" CRATER_RUN_PARTIAL ": write failed", o->dir, crater_run_file_name(CRATER_RUN_PROFILES));
  return 0;
}

/* The base name of path (inside snapshots/), for the .pvd, which names its parts relative to
 * its own folder. */
static char *base_name(const char *path) {
  const char *slash = strrchr(path, '/'), *name = slash ? slash + 1 : path;
  size_t size = strlen(name) + 1;
  return memcpy(crater_alloc(size), name, size);
}

int crater_outputs_piece(const char *dir, const crater_scene *scene, const crater_snapshot *grains,
                         const crater_snapshot *contacts, int piece, crater_error *err) {
  char path[4400], name[64];
  crater_run_piece_name(name, sizeof name, CRATER_STEP_SNAPSHOT, grains->step, piece);
  snprintf(path, sizeof path, "%s/%s/%s", dir, crater_run_file_name(CRATER_RUN_SNAPSHOTS), name);
  if (crater_vtp_write(path, grains, err)) return -1;
  if (!scene->output_contacts) return 0;
  crater_run_piece_name(name, sizeof name, CRATER_STEP_CONTACTS, grains->step, piece);
  snprintf(path, sizeof path, "%s/%s/%s", dir, crater_run_file_name(CRATER_RUN_SNAPSHOTS), name);
  return crater_vtp_write_contacts(path, contacts, err);
}

/* The list of a step's pieces (.pvtp) of kind `kind`, pieces 0 .. pieces - 1. */
static int write_piece_list(const char *dir, crater_run_step_file list, crater_run_step_file kind, crater_vtp_kind what,
                            int64_t step, int pieces, crater_error *err) {
  char path[4400];
  char **names = crater_alloc((size_t)pieces * sizeof *names);
  for (int k = 0; k < pieces; k++) crater_run_piece_name(names[k] = crater_alloc(64), 64, kind, step, k);
  int rc = crater_pvtp_write(crater_run_step_path(path, sizeof path, dir, list, step), what, pieces,
                             (const char *const *)names, err);
  for (int k = 0; k < pieces; k++) free(names[k]);
  free(names);
  return rc;
}

/* The .pvd lists, at each snapshot's time, the grains (part 0: snapshot_N.vtp, or
 * snapshot_N.pvtp in pieces), the hammer where it was (part 1: hammer_N.vtp, when the snapshot
 * has one), the container (part 2: container.vtp, one file for the whole run) and the contact
 * network (part 3: contacts_N.vtp or .pvtp, with output.contacts), so ParaView opens them
 * together. */
int crater_outputs_snapshot(crater_outputs *o, const crater_snapshot *s, int64_t n, const int64_t *steps,
                            const double *times, int pieces, crater_error *err) {
  char path[4400];
  const int64_t step = steps[n - 1];
  if (pieces > 0) {
    if (write_piece_list(o->dir, CRATER_STEP_SNAPSHOT_PIECES, CRATER_STEP_SNAPSHOT, CRATER_VTP_GRAINS, step, pieces, err))
      return -1;
    if (o->scene->output_contacts &&
        write_piece_list(o->dir, CRATER_STEP_CONTACTS_PIECES, CRATER_STEP_CONTACTS, CRATER_VTP_CONTACTS, step, pieces, err))
      return -1;
  } else {
    crater_run_step_path(path, sizeof path, o->dir, CRATER_STEP_SNAPSHOT, step);
    if (crater_vtp_write(path, s, err)) return -1;
    if (o->scene->output_contacts) {
      crater_run_step_path(path, sizeof path, o->dir, CRATER_STEP_CONTACTS, step);
      if (crater_vtp_write_contacts(path, s, err)) return -1;
    }
  }
  if (s->hammer_present) {
    crater_run_step_path(path, sizeof path, o->dir, CRATER_STEP_HAMMER, step);
    if (crater_vtp_write_hammer(path, s, err)) return -1;
  }
  crater_run_path(path, sizeof path, o->dir, CRATER_RUN_CONTAINER);
  if (!crater_file_exists(path) && crater_vtp_write_container(path, s, err)) return -1;
  /* the index lists every snapshot so far, so it is valid at any moment of the run; a run
   * writes its snapshots whole or in pieces throughout (output.pieces), resumed or not */
  const crater_run_step_file grains = o->scene->output_pieces ? CRATER_STEP_SNAPSHOT_PIECES : CRATER_STEP_SNAPSHOT;
  const crater_run_step_file contacts = o->scene->output_pieces ? CRATER_STEP_CONTACTS_PIECES : CRATER_STEP_CONTACTS;
  char **names = crater_alloc((size_t)(4 * n) * sizeof(char *));
  double *at = crater_alloc((size_t)(4 * n) * sizeof(double));
  int *parts = crater_alloc((size_t)(4 * n) * sizeof(int));
  int count = 0;
  for (int64_t k = 0; k < n; k++) {
    for (int part = 0; part < 4; part++) {
      if (part == 0) crater_run_step_path(path, sizeof path, o->dir, grains, steps[k]);
      else if (part == 1) crater_run_step_path(path, sizeof path, o->dir, CRATER_STEP_HAMMER, steps[k]);
      else if (part == 2) crater_run_path(path, sizeof path, o->dir, CRATER_RUN_CONTAINER);
      else crater_run_step_path(path, sizeof path, o->dir, contacts, steps[k]);
      if ((part == 1 || part == 3) && !crater_file_exists(path)) continue;
      names[count] = base_name(path);
      at[count] = times[k];
      parts[count] = part;
      count++;
    }
  }
  crater_run_path(path, sizeof path, o->dir, CRATER_RUN_SNAPSHOT_INDEX);
  int rc = crater_pvd_write_parts(path, count, (const char *const *)names, at, parts, err);
  for (int k = 0; k < count; k++) free(names[k]);
  free(names), free(at), free(parts);
  return rc;
}

int crater_outputs_frame(crater_outputs *o, const crater_image *frame, int64_t index, crater_error *err) {
  char path[4400];
  char name[64];
  snprintf(path, sizeof path, "%s/%s", o->frames_dir, crater_run_step_name(name, sizeof name, CRATER_STEP_FRAME, index));
  return crater_png_write(path, frame, 0, 0, err);
}

static int flush_one(FILE *fp, int64_t *bytes, const char *dir, crater_run_file name, crater_error *err) {
  char path[4400];
  if (fflush(fp) != 0 || fsync(fileno(fp)) != 0)
    return crater_fail(err, 1, "%s: write failed: %s", crater_run_partial_path(path, sizeof path, dir, name), strerror(errno));
  *bytes = (int64_t)ftell(fp);
  return 0;
}

int crater_outputs_flush(crater_outputs *o, crater_error *err) {
  if (flush_one(o->timeseries, &o->bytes_timeseries, o->dir, CRATER_RUN_TIMESERIES, err)) return -1;
  if (flush_one(o->blows, &o->bytes_blows, o->dir, CRATER_RUN_BLOWS, err)) return -1;
  if (flush_one(o->profiles, &o->bytes_profiles, o->dir, CRATER_RUN_PROFILES, err)) return -1;
  return flush_one(o->psd, &o->bytes_psd, o->dir, CRATER_RUN_PSD, err);
}

static int truncate_one(FILE *fp, int64_t bytes, const char *dir, crater_run_file name, crater_error *err) {
  char path[4400];
  fflush(fp);
  if (ftruncate(fileno(fp), (off_t)bytes) != 0 || fseek(fp, (long)bytes, SEEK_SET) != 0)
    return crater_fail(err, 1, "%s: cannot resume: %s", crater_run_partial_path(path, sizeof path, dir, name), strerror(errno));
  return 0;
}

int crater_outputs_truncate(crater_outputs *o, int64_t timeseries, int64_t blows, int64_t psd, int64_t profiles,
                            crater_error *err) {
  if (truncate_one(o->timeseries, timeseries, o->dir, CRATER_RUN_TIMESERIES, err)) return -1;
  if (truncate_one(o->profiles, profiles, o->dir, CRATER_RUN_PROFILES, err)) return -1;
  if (truncate_one(o->blows, blows, o->dir, CRATER_RUN_BLOWS, err)) return -1;
  return truncate_one(o->psd, psd, o->dir, CRATER_RUN_PSD, err);
}

static int promote(crater_outputs *o, FILE **fp, crater_run_file name, crater_error *err) {
  char from[4400], to[4400];
  crater_run_partial_path(from, sizeof from, o->dir, name);
  crater_run_path(to, sizeof to, o->dir, name);
  int bad = fflush(*fp) != 0 || fsync(fileno(*fp)) != 0;
  bad |= fclose(*fp) != 0;
  *fp = NULL;
  if (bad || rename(from, to) != 0) return crater_fail(err, 1, "%s: cannot write: %s", to, strerror(errno));
  return 0;
}

static int encode_movie(crater_outputs *o, int64_t frames, crater_error *err) {
  const crater_scene *sc = o->scene;
  char path[4400];
  crater_run_path(path, sizeof path, o->dir, CRATER_RUN_MOVIE);
  crater_movie *m = crater_movie_open(path, (int)sc->render_width, (int)sc->render_height, (int)sc->render_fps, err);
  if (!m) return -1;
  for (int64_t k = 0; k < frames; k++) {
    char frame_path[4400], name[64];
    snprintf(frame_path, sizeof frame_path, "%s/%s", o->frames_dir, crater_run_step_name(name, sizeof name, CRATER_STEP_FRAME, k));
    crater_image img;
    if (crater_png_read(frame_path, &img, err)) {
      crater_movie_close(m, NULL);
      return -1;
    }
    int rc = crater_movie_add_frame(m, &img, err);
    crater_image_free(&img);
    if (rc) {
      crater_movie_close(m, NULL);
      return -1;
    }
    if (o->frames_are_temporary) unlink(frame_path);
  }
  if (o->frames_are_temporary) rmdir(o->frames_dir);
  return crater_movie_close(m, err);
}

/* Bytes in a file, or in the regular files of a folder (one level: frames/, snapshots/). */
static long long tree_bytes(const char *path) {
  struct stat st;
  if (stat(path, &st) != 0) return 0;
  if (!S_ISDIR(st.st_mode)) return S_ISREG(st.st_mode) ? (long long)st.st_size : 0;
  DIR *d = opendir(path);
  if (!d) return 0;
  long long total = 0;
  struct dirent *e;
  char child[4400 + 260];
  while ((e = readdir(d))) {
    if (e->d_name[0] == '.') continue;
    int n = snprintf(child, sizeof child, "%s/%s", path, e->d_name);
    if (n > 0 && (size_t)n < sizeof child && stat(child, &st) == 0 && S_ISREG(st.st_mode))
      total += (long long)st.st_size;
  }
  closedir(d);
  return total;
}

/* ---------------------------------------------------------------- summary.json (json-c)
 *
 * The layout is the one summary.json always had: one member per line at the top, the nested
 * objects and the warnings on one line each ({"settle": 1.2, "run": 3.4}). json-c writes the
 * top level (JSON_C_TO_STRING_PRETTY | SPACED, slashes unescaped) and escapes every string;
 * the one-line members get the serializer below. Numbers keep the text they always had (the
 * shortest round-trip text of crater_fmt_double, %.6g, %.3f, %.0f): json_object_new_double_s
 * stores the value with its text. A number that is not finite is null (it was written "nan"
 * or "inf" before, which made the file unreadable as JSON). */
#define SUMMARY_FLAGS (JSON_C_TO_STRING_PRETTY | JSON_C_TO_STRING_SPACED | JSON_C_TO_STRING_NOSLASHESCAPE)

static int one_line(json_object *o, struct printbuf *pb, int level, int flags) {
  (void)level;
  flags &= ~JSON_C_TO_STRING_PRETTY;
  int array = json_object_is_type(o, json_type_array);
  printbuf_memappend(pb, array ? "[" : "{", 1);
  if (array) {
    for (size_t k = 0; k < json_object_array_length(o); k++) {
      if (k) printbuf_strappend(pb, ", ");
      const char *item = json_object_to_json_string_ext(json_object_array_get_idx(o, k), flags);
      printbuf_memappend(pb, item, (int)strlen(item));
    }
  } else {
    int first = 1;
    json_object_object_foreach(o, key, value) {
      if (!first) printbuf_strappend(pb, ", ");
      first = 0;
      json_object *name = json_object_new_string(key);
      const char *quoted = json_object_to_json_string_ext(name, flags);
      printbuf_memappend(pb, quoted, (int)strlen(quoted));
      json_object_put(name);
      printbuf_strappend(pb, ": ");
      const char *text = value ? json_object_to_json_string_ext(value, flags) : "null";
      printbuf_memappend(pb, text, (int)strlen(text));
    }
  }
  return printbuf_memappend(pb, array ? "]" : "}", 1) < 0 ? -1 : 0;
}

static json_object *one_line_object(void) {
  json_object *o = json_object_new_object();
  json_object_set_serializer(o, one_line, NULL, NULL);
  return o;
}

/* a number with its exact text; null when it is not finite (the text was "nan" or "inf", which
 * no JSON reader takes) */
static json_object *exact(double x) {
  char buf[32];
  if (!isfinite(x)) return NULL;
  return json_object_new_double_s(x, crater_fmt_double(buf, x));
}

static json_object *formatted(double x, const char *format) {
  char buf[64];
  if (!isfinite(x)) return NULL;
  snprintf(buf, sizeof buf, format, x);
  return json_object_new_double_s(x, buf);
}

static void add(json_object *o, const char *key, json_object *value) { json_object_object_add(o, key, value); }

char *crater_settle_warning(const crater_settle_report *rep, char *out, size_t n) {
  snprintf(out, n,
           "the bed did not settle: unbalanced/contact force %.3g after %.3g s of settling, above settle.ratio %.3g "
           "(settle.max_time %.3g s ran out); it is used as it is",
           rep->ratio, rep->time, rep->target, rep->max_time);
  return out;
}

static json_object *summary_json(const crater_outputs *o, double t_movie, double wall_total, double disk,
                                 double disk_per_blow, double rate) {
  const crater_scene *sc = o->scene;
  json_object *j = json_object_new_object();
  add(j, "name", json_object_new_string(sc->name));
  add(j, "crater_version", json_object_new_string(CRATER_VERSION_STRING));
  add(j, "particles", json_object_new_int64(o->final_particles));
  add(j, "blows", json_object_new_int64(sc->tamping_blows));
  add(j, "drop_height", exact(sc->tamping_drop_height));
  add(j, "final_crater_depth", exact(o->final_crater_depth));
  add(j, "energy_residual", exact(o->final_residual));
  add(j, "energy_input", exact(o->final_input));
  add(j, "dt", exact(o->dt));
  add(j, "grains_broken", json_object_new_int64(o->broken_total));
  add(j, "final_br", exact(o->final_br));
  add(j, "steps", json_object_new_int64(o->run_steps));
  add(j, "threads", json_object_new_int(omp_get_max_threads()));
  add(j, "bed_reused", json_object_new_boolean(o->bed_reused));
  add(j, "bed", json_object_new_string(o->bed_path));
  add(j, "bed_height", formatted(o->bed_height, "%.6g"));
  add(j, "bed_porosity", formatted(o->bed_porosity, "%.6g"));
  json_object *wall = one_line_object();
  add(wall, "settle", formatted(o->wall_settle, "%.3f"));
  add(wall, "run", formatted(o->wall_run, "%.3f"));
  add(wall, "movie", formatted(t_movie, "%.3f"));
  add(wall, "total", formatted(wall_total, "%.3f"));
  add(j, "wall_seconds", wall);
  add(j, "particle_steps_per_s", formatted(rate, "%.6g"));
  add(j, "disk_bytes", formatted(disk, "%.0f"));
  add(j, "disk_bytes_per_blow", formatted(disk_per_blow, "%.0f"));
  json_object *prof = one_line_object();
  add(prof, "neighbor", formatted(o->profile.neighbor, "%.3f"));
  add(prof, "relax", formatted(o->profile.relax, "%.3f"));
  add(prof, "forces", formatted(o->profile.pairs, "%.3f"));
  add(prof, "hammer", formatted(o->profile.hammer, "%.3f"));
  add(prof, "integrate", formatted(o->profile.integrate, "%.3f"));
  add(prof, "breakage", formatted(o->profile.breakage, "%.3f"));
  add(prof, "outputs", formatted(o->profile.outputs, "%.3f"));
  add(prof, "rebuilds", json_object_new_int64(o->profile.rebuilds));
  add(prof, "local_updates", json_object_new_int64(o->profile.local_updates));
  add(prof, "split_steps", json_object_new_int64(o->profile.split_steps));
  add(j, "profile_seconds", prof);
  /* last, so that none of its names comes before the figures above for a reader that looks
   * a name up by its first occurrence */
  const crater_settle_report *st = &o->settle;
  json_object *settling = one_line_object();
  add(settling, "ratio_reached", st->unknown || st->skipped ? NULL : exact(st->ratio));
  add(settling, "settle_ratio", exact(st->target));
  add(settling, "settled_seconds", st->unknown || st->skipped ? NULL : exact(st->time));
  add(settling, "settle_max_time", exact(st->max_time));
  add(settling, "settle_met", st->unknown ? NULL : json_object_new_boolean(st->met));
  add(settling, "skipped", json_object_new_boolean(st->skipped));
  add(j, "settling", settling);
  json_object *warnings = json_object_new_array();
  json_object_set_serializer(warnings, one_line, NULL, NULL);
  if (!st->met) {
    char text[512];
    json_object_array_add(warnings, json_object_new_string(crater_settle_warning(st, text, sizeof text)));
  }
  add(j, "warnings", warnings);
  return j;
}

int crater_outputs_finish(crater_outputs *o, int rendered, int64_t frames, double wall_total, crater_error *err) {
  if (promote(o, &o->timeseries, CRATER_RUN_TIMESERIES, err) || promote(o, &o->blows, CRATER_RUN_BLOWS, err) ||
      promote(o, &o->psd, CRATER_RUN_PSD, err) || promote(o, &o->profiles, CRATER_RUN_PROFILES, err))
    return -1;
  double t_movie = crater_wall_seconds();
  if (rendered && o->scene->output_movie && frames > 0 && encode_movie(o, frames, err)) return -1;
  t_movie = crater_wall_seconds() - t_movie;
  if (o->finishing && o->finishing(o->finishing_user, o->dir, err)) return -1;
  char path[4400];
  /* disk used by the run's outputs (the bed cache and checkpoints aside), per blow */
  static const crater_run_file parts[] = {CRATER_RUN_FRAMES, CRATER_RUN_SNAPSHOTS, CRATER_RUN_MOVIE, CRATER_RUN_TIMESERIES,
                                          CRATER_RUN_BLOWS, CRATER_RUN_PSD, CRATER_RUN_PROFILES, CRATER_RUN_SCENE};
  double disk = 0.0;
  for (size_t k = 0; k < sizeof parts / sizeof parts[0]; k++) disk += (double)tree_bytes(crater_run_path(path, sizeof path, o->dir, parts[k]));
  int64_t blows = o->scene->tamping_blows > 0 ? o->scene->tamping_blows : 1;
  crater_run_path(path, sizeof path, o->dir, CRATER_RUN_SUMMARY);
  /* the particles stepped, step by step: breakage grows the count during the run */
  double rate = o->wall_run > 0 ? (double)o->particle_steps / o->wall_run : 0;
  json_object *summary = summary_json(o, t_movie, wall_total, disk, disk / (double)blows, rate);
  const char *text = json_object_to_json_string_ext(summary, SUMMARY_FLAGS);
  crater_afile af;
  int rc = crater_afile_open(&af, path, err);
  if (!rc) {
    fputs(text, af.fp);
    fputc('\n', af.fp);
    rc = crater_afile_commit(&af, err);
  }
  json_object_put(summary);
  return rc;
}

void crater_outputs_close(crater_outputs *o) {
  if (o->timeseries) fclose(o->timeseries);
  if (o->blows) fclose(o->blows);
  if (o->psd) fclose(o->psd);
  if (o->profiles) fclose(o->profiles);
  o->timeseries = o->blows = o->psd = o->profiles = NULL;
}
