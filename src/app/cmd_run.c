#include <stdio.h>

#include "app/commands.h"

int cmd_run(int argc, char **argv) {
  (void)argc;
  (void)argv;
  fprintf(stderr, "crater run: not implemented yet\n");
  return 1;
}
