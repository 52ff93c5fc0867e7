/* libFuzzer target: a state file (bed or checkpoint) through crater_state_load. The last 8
 * bytes of a state file are an FNV-1a checksum of the rest: the target writes the right one,
 * so that the fuzzer explores the reader behind it rather than the checksum. */
#include <string.h>

#include "engine/engine.h"
#include "fuzz_input.h"
#include "scene/scene.h"
#include "sim/model.h"
#include "util/util.h"

static crater_scene scene;
static crater_model model;
static int ready;

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (!ready) {
    crater_scene_defaults(&scene);
    crater_model_from_scene(&model, &scene);
    ready = 1;
  }
  if (size > (1 << 20)) return 0;
  uint8_t *copy = malloc(size + 8);
  memcpy(copy, data, size);
  uint64_t h = crater_fnv64(CRATER_FNV64_BASIS, copy, size);
  memcpy(copy + size, &h, 8);
  const char *path = fuzz_file(copy, size + 8, ".state");
  free(copy);
  crater_state state;
  crater_state_init(&state);
  crater_error err = {0};
  char *tag = NULL;
  void *extra = NULL;
  size_t extra_size = 0;
  crater_state_load(&state, &model, path, &tag, &extra, &extra_size, &err);
  free(tag);
  free(extra);
  crater_state_free(&state);
  return 0;
}
