/* libFuzzer target: one --set assignment (the input up to its first NUL) over the
 * defaults. */
#include <string.h>

#include "fuzz_input.h"
#include "scene/scene.h"

static crater_scene scene;

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  char text[8192];
  if (size >= sizeof text) return 0;
  memcpy(text, data, size);
  text[size] = 0;
  crater_error err = {0};
  crater_scene_defaults(&scene);
  crater_scene_set(&scene, text, &err);
  return 0;
}
