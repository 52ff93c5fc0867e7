#include "util/run_files.h"
#include "util/util.h"

#include <inttypes.h>
#include <stdio.h>
#include <string.h>

static const char *const RUN_NAMES[CRATER_RUN_FILE_COUNT] = {
    [CRATER_RUN_SCENE] = "scene.yaml",
    [CRATER_RUN_TIMESERIES] = "timeseries.csv",
    [CRATER_RUN_BLOWS] = "blows.csv",
    [CRATER_RUN_PSD] = "psd.csv",
    [CRATER_RUN_PROFILES] = "profiles.csv",
    [CRATER_RUN_SUMMARY] = "summary.json",
    [CRATER_RUN_CHECKPOINT] = "checkpoint.state",
    [CRATER_RUN_MOVIE] = "movie.mp4",
    [CRATER_RUN_FRAMES] = "frames",
    [CRATER_RUN_FRAMES_HIDDEN] = ".frames",
    [CRATER_RUN_SNAPSHOTS] = "snapshots",
    [CRATER_RUN_SNAPSHOT_INDEX] = "snapshots/snapshots.pvd",
    [CRATER_RUN_CONTAINER] = "snapshots/container.vtp",
    [CRATER_RUN_PLOTS] = "plots",
    [CRATER_RUN_SNAPSHOT_FRAMES] = "snapshot_frames",
};

/* prefix, folder inside the run, digits */
static const struct {
  const char *prefix, *folder, *format;
} STEP_FILES[] = {
    [CRATER_STEP_FRAME] = {"frame_", "frames", "frame_%06" PRId64 ".png"},
    [CRATER_STEP_SNAPSHOT] = {"snapshot_", "snapshots", "snapshot_%06" PRId64 ".vtp"},
    [CRATER_STEP_HAMMER] = {"hammer_", "snapshots", "hammer_%06" PRId64 ".vtp"},
    [CRATER_STEP_CONTACTS] = {"contacts_", "snapshots", "contacts_%06" PRId64 ".vtp"},
    [CRATER_STEP_SNAPSHOT_PIECES] = {"snapshot_", "snapshots", "snapshot_%06" PRId64 ".pvtp"},
    [CRATER_STEP_CONTACTS_PIECES] = {"contacts_", "snapshots", "contacts_%06" PRId64 ".pvtp"},
    [CRATER_STEP_RENDER] = {"render_", "", "render_%" PRId64 ".png"},
};

static const char *const STUDY_NAMES[CRATER_STUDY_FILE_COUNT] = {
    [CRATER_STUDY_PLAN] = "study.yaml",   [CRATER_STUDY_BASE] = "base.yaml",
    [CRATER_STUDY_TABLE] = "study.csv",   [CRATER_STUDY_BR_FIT] = "br_fit.csv",
    [CRATER_STUDY_REPORT] = "report.html", [CRATER_STUDY_PLOTS] = "plots",
    [CRATER_STUDY_LOGS] = "logs",         [CRATER_STUDY_BEDS] = CRATER_BEDS_FOLDER,
};

const char *crater_run_file_name(crater_run_file f) { return RUN_NAMES[f]; }

char *crater_run_path(char *out, size_t n, const char *dir, crater_run_file f) {
  snprintf(out, n, "%s/%s", dir, RUN_NAMES[f]);
  return out;
}

char *crater_run_partial_path(char *out, size_t n, const char *dir, crater_run_file f) {
  snprintf(out, n, "%s/%s" CRATER_RUN_PARTIAL, dir, RUN_NAMES[f]);
  return out;
}

char *crater_run_step_name(char *out, size_t n, crater_run_step_file f, int64_t step) {
  snprintf(out, n, STEP_FILES[f].format, step);
  return out;
}

char *crater_run_step_path(char *out, size_t n, const char *dir, crater_run_step_file f, int64_t step) {
  char name[64];
  crater_run_step_name(name, sizeof name, f, step);
  if (STEP_FILES[f].folder[0]) snprintf(out, n, "%s/%s/%s", dir, STEP_FILES[f].folder, name);
  else snprintf(out, n, "%s/%s", dir, name);
  return out;
}

char *crater_run_piece_name(char *out, size_t n, crater_run_step_file f, int64_t step, int piece) {
  snprintf(out, n, "%s%06" PRId64 "_%d.vtp", STEP_FILES[f].prefix, step, piece);
  return out;
}

/* the whole file of kind f when it is there, else its list of pieces */
static char *whole_or_pieces(char *out, size_t n, const char *dir, crater_run_step_file f, crater_run_step_file pieces,
                             int64_t step) {
  crater_run_step_path(out, n, dir, f, step);
  if (crater_file_exists(out)) return out;
  char other[4400];
  if (crater_file_exists(crater_run_step_path(other, sizeof other, dir, pieces, step))) snprintf(out, n, "%s", other);
  return out;
}

char *crater_run_snapshot_path(char *out, size_t n, const char *dir, int64_t step) {
  return whole_or_pieces(out, n, dir, CRATER_STEP_SNAPSHOT, CRATER_STEP_SNAPSHOT_PIECES, step);
}

char *crater_run_contacts_path(char *out, size_t n, const char *dir, int64_t step) {
  return whole_or_pieces(out, n, dir, CRATER_STEP_CONTACTS, CRATER_STEP_CONTACTS_PIECES, step);
}

int64_t crater_run_step_of(const char *name, crater_run_step_file f) {
  size_t len = strlen(STEP_FILES[f].prefix);
  if (strncmp(name, STEP_FILES[f].prefix, len)) return -1;
  long long step;
  int used = 0;
  if (sscanf(name + len, "%lld%n", &step, &used) != 1 || step < 0) return -1;
  char again[64];
  crater_run_step_name(again, sizeof again, f, (int64_t)step);
  return strcmp(again, name) ? -1 : (int64_t)step;
}

uint64_t crater_text_fnv64(const char *text) { return crater_fnv64(CRATER_FNV64_BASIS, text, strlen(text)); }

char *crater_bed_path(char *out, size_t n, const char *beds_dir, uint64_t key_hash) {
  snprintf(out, n, "%s/bed-%016llx.state", beds_dir, (unsigned long long)key_hash);
  return out;
}

char *crater_bed_settling_path(char *out, size_t n, const char *beds_dir, uint64_t key_hash) {
  snprintf(out, n, "%s/bed-%016llx.state.settling", beds_dir, (unsigned long long)key_hash);
  return out;
}

const char *crater_study_file_name(crater_study_file f) { return STUDY_NAMES[f]; }

char *crater_study_path(char *out, size_t n, const char *dir, crater_study_file f) {
  snprintf(out, n, "%s/%s", dir, STUDY_NAMES[f]);
  return out;
}
