/* `crater check` as a user runs it: the built binary, its exit status, stdout and stderr. */
#define _POSIX_C_SOURCE 200809L
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include "check.h"
#include "scene/scene.h"

#define DATA CRATER_TEST_DATA "/scenes/"

static char out_text[200000], err_text[20000];

static void slurp(const char *path, char *buf, size_t n) {
  FILE *fp = fopen(path, "r");
  size_t got = fp ? fread(buf, 1, n - 1, fp) : 0;
  buf[got] = 0;
  if (fp) fclose(fp);
}

/* Runs `crater check ARGS`; returns the exit status, output in out_text / err_text. */
static int run_check(const char *args) {
  char command[8192];
  snprintf(command, sizeof command, "'%s' check %s >cli_out.txt 2>cli_err.txt", CRATER_BINARY, args);
  int status = system(command);
  slurp("cli_out.txt", out_text, sizeof out_text);
  slurp("cli_err.txt", err_text, sizeof err_text);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

int main(void) {
  static crater_scene printed, loaded;
  crater_error err = {0};

  /* a bad value: status 2, one message on stderr with file, line and key, nothing on stdout */
  CHECK(run_check("'" DATA "bad_kn.yaml'") == 2);
  CHECK(!strcmp(err_text, "crater: " DATA "bad_kn.yaml:6: particles.kn: expected a number, got \"stiff\"\n"));
  CHECK(out_text[0] == 0);

  /* a good scene prints YAML that loads back to the same scene */
  CHECK(run_check("'" DATA "good.yaml'") == 0);
  CHECK(err_text[0] == 0);
  CHECK_STR_CONTAINS(out_text, "\nname: good-scene ");
  CHECK(crater_scene_load(&printed, "cli_out.txt", &err) == 0);
  CHECK(crater_scene_load(&loaded, DATA "good.yaml", &err) == 0);
  CHECK(crater_scene_equal(&printed, &loaded));

  /* overrides, both spellings, later wins */
  CHECK(run_check("'" DATA "good.yaml' --set particles.kn=2e7 --set=seed=9 --set seed=11") == 0);
  CHECK_STR_CONTAINS(out_text, "\n  kn: 20000000 ");
  CHECK_STR_CONTAINS(out_text, "\nseed: 11 ");

  /* a bad override */
  CHECK(run_check("'" DATA "good.yaml' --set particles.rh=7") == 2);
  CHECK(!strcmp(err_text, "crater: --set particles.rh=7: 7 is out of range [1e-06, 1]\n"));

  /* validation errors exit 2 too */
  CHECK(run_check("'" DATA "good.yaml' --set render.width=641") == 2);
  CHECK_STR_CONTAINS(err_text, "render.width: 641 must be even");

  /* a missing scene */
  CHECK(run_check("no_such_scene.yaml") == 2);
  CHECK(!strcmp(err_text, "crater: no_such_scene.yaml: cannot read: No such file or directory\n"));

  /* the key table needs no scene */
  CHECK(run_check("--keys") == 0);
  CHECK_STR_CONTAINS(out_text, "| key | default | unit | range | meaning |");
  CHECK_STR_CONTAINS(out_text, "| `breakage.measure.diameter` | 0.7 | m |");

  /* help explains every flag */
  CHECK(run_check("--help") == 0);
  CHECK_STR_CONTAINS(out_text, "usage: crater check SCENE");
  CHECK_STR_CONTAINS(out_text, "--set K=V");
  CHECK_STR_CONTAINS(out_text, "--keys");
  CHECK_STR_CONTAINS(out_text, "--help");

  /* usage errors */
  CHECK(run_check("") == 2);
  CHECK_STR_CONTAINS(err_text, "usage: crater check SCENE");
  CHECK(run_check("--frobnicate") == 2);
  CHECK_STR_CONTAINS(err_text, "crater check: unknown option '--frobnicate'");
  CHECK(run_check("a.yaml b.yaml") == 2);
  CHECK_STR_CONTAINS(err_text, "crater check: one scene at a time");
  CHECK(run_check("'" DATA "good.yaml' --set") == 2);
  CHECK_STR_CONTAINS(err_text, "crater check: --set needs a section.key=value argument");
  CHECK(run_check("--keys '" DATA "good.yaml'") == 2);
  CHECK_STR_CONTAINS(err_text, "--keys takes no scene");

  return check_exit("test_scene_check_cli");
}
