#include <stdio.h>

#include "app/commands.h"

int cmd_imgdiff(int argc, char **argv) {
  (void)argc;
  (void)argv;
  fprintf(stderr, "crater imgdiff: not implemented yet\n");
  return 1;
}
