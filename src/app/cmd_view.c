#include <stdio.h>

#include "app/commands.h"

int cmd_view(int argc, char **argv) {
  (void)argc;
  (void)argv;
  fprintf(stderr, "crater view: not implemented yet\n");
  return 1;
}
