/* crater check SCENE [--set k=v]... | crater check --keys
 * Loads, overrides and validates a scene, then prints it fully resolved, so a user sees
 * exactly what a run would use. Bad input exits 2 with one message on stderr. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/commands.h"
#include "scene/scene.h"

static void check_usage(FILE *out) {
  fprintf(out,
          "usage: crater check SCENE [--set section.key=value]...\n"
          "       crater check --keys\n\n"
          "Validates a scene file and prints it fully resolved as YAML: every key with the\n"
          "value a run would use (defaults filled in, overrides applied, particles.file made\n"
          "absolute). Errors name the file, the line and the key.\n\n"
          "options:\n"
          "  --set K=V   override one key after loading, for example --set particles.kn=1e7;\n"
          "              V is read as a YAML scalar; repeat for several keys (later wins);\n"
          "              a relative particles.file given here resolves against the current folder\n"
          "  --keys      print the reference of every scene key (default, unit, range, meaning)\n"
          "              as a Markdown table; needs no SCENE\n"
          "  -h, --help  show this help\n\n"
          "exit status: 0 the scene is valid, 2 bad scene or usage\n");
}

int cmd_check(int argc, char **argv) {
  const char *scene_path = NULL;
  const char **sets = calloc((size_t)argc + 1, sizeof *sets);
  int set_count = 0, keys = 0, status = 0;
  crater_error err = {0};

  for (int i = 1; i < argc; i++) {
    const char *assignment = NULL;
    int taken = crater_scene_arg_set(argc, argv, &i, &assignment, &err);
    if (taken < 0) {
      fprintf(stderr, "crater check: %s\n", err.msg);
      status = 2;
      goto done;
    }
    if (taken) {
      sets[set_count++] = assignment;
    } else if (!strcmp(argv[i], "-h") || !strcmp(argv[i], "--help")) {
      check_usage(stdout);
      goto done;
    } else if (!strcmp(argv[i], "--keys")) {
      keys = 1;
    } else if (argv[i][0] == '-' && argv[i][1]) {
      fprintf(stderr, "crater check: unknown option '%s' (crater check --help lists them)\n", argv[i]);
      status = 2;
      goto done;
    } else if (scene_path) {
      fprintf(stderr, "crater check: one scene at a time (got '%s' and '%s')\n", scene_path, argv[i]);
      status = 2;
      goto done;
    } else {
      scene_path = argv[i];
    }
  }

  if (keys) {
    if (scene_path || set_count) {
      fprintf(stderr, "crater check: --keys takes no scene and no --set\n");
      status = 2;
      goto done;
    }
    crater_scene_write_markdown(stdout);
    goto done;
  }
  if (!scene_path) {
    check_usage(stderr);
    status = 2;
    goto done;
  }

  crater_scene *scene = malloc(sizeof *scene);
  if (!scene) {
    fprintf(stderr, "crater: out of memory\n");
    status = 1;
    goto done;
  }
  if (crater_scene_resolve(scene, scene_path, set_count, sets, &err) != 0) {
    fprintf(stderr, "crater: %s\n", err.msg);
    status = err.code ? err.code : 2;
  } else if (crater_scene_write_yaml(scene, stdout) != 0 || fflush(stdout) != 0) {
    fprintf(stderr, "crater: cannot write the scene to standard output\n");
    status = 1;
  }
  free(scene);

done:
  free(sets);
  if (status == 0 && fflush(stdout) != 0) status = 1;
  return status;
}
