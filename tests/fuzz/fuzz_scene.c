/* libFuzzer target: a scene file through crater_scene_load (screening, libfyaml, the key
 * table). A hang here is what the loader's watchdog guards against in normal builds; under
 * the fuzzer the watchdog is off so that libFuzzer's -timeout reports it. */
#include "fuzz_input.h"
#include "scene/scene.h"

static crater_scene scene;

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  crater_error err = {0};
  const char *path = fuzz_file(data, size, ".yaml");
  if (crater_scene_load(&scene, path, &err) == 0) crater_scene_validate(&scene, &err);
  return 0;
}
