/* Shared pieces: atomic files never replace what is not a regular file; numbers printed for
 * CSV read back to the same double. */
#define _POSIX_C_SOURCE 200809L
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "check.h"
#include "util/run_files.h"
#include "util/util.h"

static void test_atomic_file_refuses_special_files(void) {
  char dir[] = "/tmp/crater-util-XXXXXX";
  CHECK(mkdtemp(dir) != NULL);
  char fifo[256], sub[256], plain[256];
  snprintf(fifo, sizeof fifo, "%s/pipe", dir);
  snprintf(sub, sizeof sub, "%s/folder", dir);
  snprintf(plain, sizeof plain, "%s/plain.txt", dir);
  CHECK(mkfifo(fifo, 0600) == 0);
  CHECK(mkdir(sub, 0700) == 0);
  const char *targets[] = {fifo, sub};
  for (int k = 0; k < 2; k++) {
    crater_afile f;
    crater_error err = {0};
    CHECK(crater_afile_open(&f, targets[k], &err) != 0);
    CHECK(err.code == 2);
    CHECK_STR_CONTAINS(err.msg, "not a regular file");
  }
  struct stat st;
  CHECK(stat(fifo, &st) == 0 && S_ISFIFO(st.st_mode)); /* still a pipe */
  CHECK(stat(sub, &st) == 0 && S_ISDIR(st.st_mode));    /* still a folder */
  /* a regular file is replaced atomically */
  crater_afile f;
  crater_error err = {0};
  CHECK(crater_afile_open(&f, plain, &err) == 0);
  fputs("one", f.fp);
  CHECK(crater_afile_commit(&f, &err) == 0);
  CHECK(crater_afile_open(&f, plain, &err) == 0);
  fputs("two", f.fp);
  CHECK(crater_afile_commit(&f, &err) == 0);
  char *text = crater_read_file(plain, NULL);
  CHECK(text && strcmp(text, "two") == 0);
  free(text);
  unlink(fifo), rmdir(sub), unlink(plain), rmdir(dir);
}

/* a killed writer's temporaries go, nothing else does */
static void test_temp_clean(void) {
  char dir[] = "/tmp/crater-util-XXXXXX";
  CHECK(mkdtemp(dir) != NULL);
  const char *names[] = {"plot.png.tmp.12738", "movie.mp4", "a.tmp.x", "b.tmp.", "c.tmp.12a", ".tmp.5", "plot.png"};
  const int stays[] = {0, 1, 1, 1, 1, 1, 1};
  char path[7][256];
  for (int k = 0; k < 7; k++) {
    snprintf(path[k], sizeof path[k], "%s/%s", dir, names[k]);
    FILE *fp = fopen(path[k], "w");
    CHECK(fp != NULL);
    if (fp) fclose(fp);
  }
  CHECK(crater_temp_clean(dir) == 1);
  for (int k = 0; k < 7; k++) {
    CHECK(crater_file_exists(path[k]) == stays[k]);
    unlink(path[k]);
  }
  CHECK(crater_temp_clean("/nonexistent-crater-folder") == 0);
  rmdir(dir);
}

static void test_exact_numbers(void) {
  const double xs[] = {0.1, 1.0 / 3.0, 2.892088567267169e-05, 306.30528372500417, 1e-300, -7.5, 0.0};
  for (size_t k = 0; k < sizeof xs / sizeof xs[0]; k++) {
    char buf[32];
    crater_fmt_double(buf, xs[k]);
    CHECK(strtod(buf, NULL) == xs[k]);
  }
  char buf[32];
  CHECK(strcmp(crater_fmt_double(buf, 0.1), "0.1") == 0); /* the shortest that reads back */
}

/* The run folder's names, as docs/outputs.md lists them: a rename here is a rename of every
 * run's files, so the text is held here. */
static void test_run_files(void) {
  char path[256];
  CHECK(strcmp(crater_run_path(path, sizeof path, "out/demo", CRATER_RUN_SUMMARY), "out/demo/summary.json") == 0);
  CHECK(strcmp(crater_run_partial_path(path, sizeof path, "d", CRATER_RUN_BLOWS), "d/blows.csv.partial") == 0);
  CHECK(strcmp(crater_run_path(path, sizeof path, "d", CRATER_RUN_SNAPSHOT_INDEX), "d/snapshots/snapshots.pvd") == 0);
  CHECK(strcmp(crater_run_step_path(path, sizeof path, "d", CRATER_STEP_FRAME, 12), "d/frames/frame_000012.png") == 0);
  CHECK(strcmp(crater_run_step_path(path, sizeof path, "d", CRATER_STEP_CONTACTS, 1234567), "d/snapshots/contacts_1234567.vtp") == 0);
  CHECK(strcmp(crater_run_step_path(path, sizeof path, "d", CRATER_STEP_RENDER, 7), "d/render_7.png") == 0);
  CHECK(crater_run_step_of("snapshot_000031.vtp", CRATER_STEP_SNAPSHOT) == 31);
  CHECK(crater_run_step_of("snapshot_31.vtp", CRATER_STEP_SNAPSHOT) == -1);    /* not the run's spelling */
  CHECK(crater_run_step_of("frame_000031.png.tmp.77", CRATER_STEP_FRAME) == -1); /* a killed write's temporary */
  CHECK(crater_run_step_of("hammer_000031.vtp", CRATER_STEP_SNAPSHOT) == -1);
  /* FNV-1a 64 of "a" (the published test vector) names the bed */
  CHECK(crater_text_fnv64("a") == 0xaf63dc4c8601ec8cull);
  CHECK(strcmp(crater_bed_path(path, sizeof path, "beds", 0xaf63dc4c8601ec8cull), "beds/bed-af63dc4c8601ec8c.state") == 0);
  CHECK(strcmp(crater_study_path(path, sizeof path, "s", CRATER_STUDY_REPORT), "s/report.html") == 0);
  /* a snapshot in pieces: its list, and rank K's piece */
  CHECK(strcmp(crater_run_step_path(path, sizeof path, "d", CRATER_STEP_SNAPSHOT_PIECES, 12), "d/snapshots/snapshot_000012.pvtp") == 0);
  CHECK(strcmp(crater_run_piece_name(path, sizeof path, CRATER_STEP_CONTACTS, 12, 3), "contacts_000012_3.vtp") == 0);
  CHECK(crater_run_step_of("snapshot_000012.pvtp", CRATER_STEP_SNAPSHOT_PIECES) == 12);
  CHECK(crater_run_step_of("snapshot_000012_0.vtp", CRATER_STEP_SNAPSHOT) == -1); /* a piece is not a snapshot */
}

/* What the host has left: at most MemTotal of /proc/meminfo (read here), more than nothing;
 * CRATER_MEMORY_AVAILABLE says it instead, and a value that is not a count of bytes is not
 * taken. */
static void test_memory_available(void) {
  FILE *fp = fopen("/proc/meminfo", "r");
  long long total_kb = -1;
  char line[256];
  while (fp && fgets(line, sizeof line, fp))
    if (sscanf(line, "MemTotal: %lld kB", &total_kb) == 1) break;
  if (fp) fclose(fp);
  unsetenv("CRATER_MEMORY_AVAILABLE");
  int64_t avail = crater_memory_available();
  if (total_kb > 0) CHECK(avail > 0 && avail <= (int64_t)total_kb * 1024);
  setenv("CRATER_MEMORY_AVAILABLE", "123456789", 1);
  CHECK(crater_memory_available() == 123456789);
  setenv("CRATER_MEMORY_AVAILABLE", "12 GB", 1);
  int64_t ignored = crater_memory_available(); /* not 12: the host's figure again */
  CHECK(ignored != 12 && (total_kb <= 0 || (ignored > 0 && ignored <= (int64_t)total_kb * 1024)));
  unsetenv("CRATER_MEMORY_AVAILABLE");
}

int main(void) {
  test_atomic_file_refuses_special_files();
  test_temp_clean();
  test_exact_numbers();
  test_run_files();
  test_memory_available();
  return check_exit("test_util");
}
