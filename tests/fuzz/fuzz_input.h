/* Shared by the fuzz targets: the readers under test take a path, so each input is written
 * to a file of this process first (tmpfs when there is one). */
#ifndef CRATER_FUZZ_INPUT_H
#define CRATER_FUZZ_INPUT_H

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

static const char *fuzz_file(const uint8_t *data, size_t size, const char *suffix) {
  static char path[256];
  const char *dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
  snprintf(path, sizeof path, "%s/crater-fuzz-%ld%s", dir, (long)getpid(), suffix);
  FILE *fp = fopen(path, "wb");
  if (!fp) abort();
  if (size && fwrite(data, 1, size, fp) != size) abort();
  fclose(fp);
  return path;
}

#endif
