#include <stdio.h>

#include "app/commands.h"

int cmd_render(int argc, char **argv) {
  (void)argc;
  (void)argv;
  fprintf(stderr, "crater render: not implemented yet\n");
  return 1;
}
