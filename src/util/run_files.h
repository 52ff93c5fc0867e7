/* The names of the files in a run folder and a study folder (docs/outputs.md), in one place:
 * `crater run` writes them, `crater study` looks for them to know a run's state and gathers
 * them, `crater render` and `crater view` read them. Nothing else spells a file name.
 *
 * Paths are "DIR/NAME" as text (no normalising: the text reaches summary.json and error
 * messages). Every function writes at most n bytes and returns out. */
#ifndef CRATER_RUN_FILES_H
#define CRATER_RUN_FILES_H

#include <stddef.h>
#include <stdint.h>

/* The files and folders of a run, by what they hold. */
typedef enum crater_run_file {
  CRATER_RUN_SCENE,          /* scene.yaml: the resolved scene */
  CRATER_RUN_TIMESERIES,     /* timeseries.csv */
  CRATER_RUN_BLOWS,          /* blows.csv */
  CRATER_RUN_PSD,            /* psd.csv */
  CRATER_RUN_PROFILES,       /* profiles.csv */
  CRATER_RUN_SUMMARY,        /* summary.json: written last, so it means "finished" */
  CRATER_RUN_CHECKPOINT,     /* checkpoint.state: only while the run is unfinished */
  CRATER_RUN_MOVIE,          /* movie.mp4 */
  CRATER_RUN_FRAMES,         /* frames/: frame_N.png */
  CRATER_RUN_FRAMES_HIDDEN,  /* .frames/: the frames of a movie when output.frames is off */
  CRATER_RUN_SNAPSHOTS,      /* snapshots/: snapshot_N.vtp, hammer_N.vtp, contacts_N.vtp, ... */
  CRATER_RUN_SNAPSHOT_INDEX, /* snapshots/snapshots.pvd */
  CRATER_RUN_CONTAINER,      /* snapshots/container.vtp */
  CRATER_RUN_PLOTS,          /* plots/ */
  CRATER_RUN_SNAPSHOT_FRAMES,/* snapshot_frames/: `crater render --all` of snapshots that are not the frames */
  CRATER_RUN_FILE_COUNT
} crater_run_file;

/* The files numbered by output step N (one numbering: sim/run.c). */
typedef enum crater_run_step_file {
  CRATER_STEP_FRAME,         /* frame_NNNNNN.png, in frames/ (or .frames/, snapshot_frames/) */
  CRATER_STEP_SNAPSHOT,      /* snapshots/snapshot_NNNNNN.vtp */
  CRATER_STEP_HAMMER,        /* snapshots/hammer_NNNNNN.vtp */
  CRATER_STEP_CONTACTS,      /* snapshots/contacts_NNNNNN.vtp */
  /* with output.pieces, in place of the two above: the list of each rank's piece
   * (snapshot_NNNNNN_K.vtp, contacts_NNNNNN_K.vtp: crater_run_piece_name) */
  CRATER_STEP_SNAPSHOT_PIECES, /* snapshots/snapshot_NNNNNN.pvtp */
  CRATER_STEP_CONTACTS_PIECES, /* snapshots/contacts_NNNNNN.pvtp */
  CRATER_STEP_RENDER         /* render_N.png: `crater render --step N`'s default picture (not zero-padded) */
} crater_run_step_file;

/* The suffix of a CSV file while the run writes it (renamed into place at the end). */
#define CRATER_RUN_PARTIAL ".partial"

/* The name inside the run folder: "scene.yaml", "snapshots/snapshots.pvd", "frames". */
const char *crater_run_file_name(crater_run_file f);
/* DIR/NAME */
char *crater_run_path(char *out, size_t n, const char *dir, crater_run_file f);
/* DIR/NAME.partial (the CSV files) */
char *crater_run_partial_path(char *out, size_t n, const char *dir, crater_run_file f);
/* The base name of a numbered file: "snapshot_000012.vtp". */
char *crater_run_step_name(char *out, size_t n, crater_run_step_file f, int64_t step);
/* Its path in the run folder DIR: "DIR/snapshots/snapshot_000012.vtp", "DIR/frames/frame_000012.png". */
char *crater_run_step_path(char *out, size_t n, const char *dir, crater_run_step_file f, int64_t step);
/* The base name of rank K's piece of a snapshot or contacts file in pieces (f is
 * CRATER_STEP_SNAPSHOT or CRATER_STEP_CONTACTS): "snapshot_000012_1.vtp". */
char *crater_run_piece_name(char *out, size_t n, crater_run_step_file f, int64_t step, int piece);
/* The grains' snapshot of output step `step` as it is on disk: snapshot_N.vtp, or else
 * snapshot_N.pvtp when that exists (a run with output.pieces). */
char *crater_run_snapshot_path(char *out, size_t n, const char *dir, int64_t step);
/* The same for the contact network: contacts_N.vtp, or contacts_N.pvtp when that exists. */
char *crater_run_contacts_path(char *out, size_t n, const char *dir, int64_t step);
/* The step of a numbered file's base name, or -1 when `name` is not one of kind f. */
int64_t crater_run_step_of(const char *name, crater_run_step_file f);

/* ---- settled beds, shared by runs and studies ---- */
#define CRATER_BEDS_FOLDER "beds" /* beside the run folder, or inside the study folder */
/* BEDS/bed-HHHHHHHHHHHHHHHH.state, the hash of the bed's key text (crater_scene_bed_key) */
char *crater_bed_path(char *out, size_t n, const char *beds_dir, uint64_t key_hash);
/* BEDS/bed-HHHHHHHHHHHHHHHH.state.settling: a settling bed's progress, until it is settled */
char *crater_bed_settling_path(char *out, size_t n, const char *beds_dir, uint64_t key_hash);
/* FNV-1a 64 of a text: the hash a bed is named by */
uint64_t crater_text_fnv64(const char *text);

/* ---- a study folder (study/study.h) ---- */
typedef enum crater_study_file {
  CRATER_STUDY_PLAN,         /* study.yaml: the varied keys */
  CRATER_STUDY_BASE,         /* base.yaml: the resolved scene every run starts from */
  CRATER_STUDY_TABLE,        /* study.csv */
  CRATER_STUDY_BR_FIT,       /* br_fit.csv */
  CRATER_STUDY_REPORT,       /* report.html */
  CRATER_STUDY_PLOTS,        /* plots/ */
  CRATER_STUDY_LOGS,         /* logs/: LABEL.log, settle-K.log */
  CRATER_STUDY_BEDS,         /* beds/ */
  CRATER_STUDY_FILE_COUNT
} crater_study_file;
const char *crater_study_file_name(crater_study_file f);
char *crater_study_path(char *out, size_t n, const char *dir, crater_study_file f);

#endif
