#include <stdio.h>

#include "app/commands.h"

int cmd_check(int argc, char **argv) {
  (void)argc;
  (void)argv;
  fprintf(stderr, "crater check: not implemented yet\n");
  return 1;
}
