/* libFuzzer target: a VTK snapshot through crater_vtp_read; an input that names PPolyData
 * goes in as a .pvtp, the list of a snapshot in pieces (whose pieces, beside it, are mostly
 * not there: the list's own parsing is what is fuzzed). */
#define _GNU_SOURCE /* memmem */
#include <string.h>

#include "fuzz_input.h"
#include "media/media.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  crater_error err = {0};
  crater_snapshot snap;
  memset(&snap, 0, sizeof snap);
  const char *path = fuzz_file(data, size, memmem(data, size, "PPolyData", 9) ? ".pvtp" : ".vtp");
  if (crater_vtp_read(path, &snap, &err) == 0) crater_snapshot_free(&snap);
  return 0;
}
