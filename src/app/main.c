#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "engine/engine.h"

#include "app/commands.h"
#include "study/study.h"

static const struct {
  const char *name;
  int (*run)(int, char **);
  const char *summary;
} commands[] = {
    {"run", cmd_run, "prepare (or reuse) the bed, run the blows, write every output"},
    {"check", cmd_check, "validate a scene and print it fully resolved"},
    {"render", cmd_render, "re-render frames from saved snapshots"},
    {"imgdiff", cmd_imgdiff, "compare two images for visual regression"},
    {"bench", cmd_bench, "time the engine on a standard settled bed"},
    {"study", cmd_study, "run every combination of varied keys and report"},
    {"view", cmd_view, "explore a run in a browser"},
};

static void usage(FILE *out) {
  fprintf(out,
          "crater %s: DEM engine and headless renderer for dynamic compaction of crushable soil\n\n"
          "usage: crater COMMAND [options]   (crater COMMAND --help for its options)\n\ncommands:\n",
          CRATER_VERSION);
  for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
    fprintf(out, "  %-8s %s\n", commands[i].name, commands[i].summary);
  fprintf(out, "\nexit status: 0 success, 1 runtime failure, 2 bad input or usage\n");
}

int main(int argc, char **argv) {
  crater_study_child_follow(); /* a run of a study stops with the study */
  const char *grain = getenv("CRATER_THREAD_GRAIN");
  if (grain && *grain) crater_engine_set_thread_grain(atoll(grain));
  if (argc < 2) {
    usage(stderr);
    return 2;
  }
  if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
    usage(stdout);
    return 0;
  }
  if (!strcmp(argv[1], "--version")) {
    printf("crater %s\n", CRATER_VERSION);
    return 0;
  }
  for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
    if (!strcmp(argv[1], commands[i].name)) return commands[i].run(argc - 1, argv + 1);
  fprintf(stderr, "crater: unknown command '%s' (crater --help lists them)\n", argv[1]);
  return 2;
}
