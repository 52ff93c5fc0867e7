/* Shared pieces: atomic files never replace what is not a regular file; numbers printed for
 * CSV read back to the same double. */
#define _POSIX_C_SOURCE 200809L
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "check.h"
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

int main(void) {
  test_atomic_file_refuses_special_files();
  test_exact_numbers();
  return check_exit("test_util");
}
