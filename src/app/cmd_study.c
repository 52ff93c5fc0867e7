#include <stdio.h>

#include "app/commands.h"

int cmd_study(int argc, char **argv) {
  (void)argc;
  (void)argv;
  fprintf(stderr, "crater study: not implemented yet\n");
  return 1;
}
