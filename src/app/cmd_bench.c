#include <stdio.h>

#include "app/commands.h"

int cmd_bench(int argc, char **argv) {
  (void)argc;
  (void)argv;
  fprintf(stderr, "crater bench: not implemented yet\n");
  return 1;
}
