/* libFuzzer target: a packing CSV through crater_packing_read_csv and the sense checks
 * against the default container. */
#include "fuzz_input.h"
#include "scene/scene.h"

static crater_scene scene;

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  crater_error err = {0};
  crater_packing packing;
  const char *path = fuzz_file(data, size, ".csv");
  if (crater_packing_read_csv(&packing, path, &err) != 0) return 0;
  crater_scene_defaults(&scene);
  crater_packing_check(&packing, &scene, path, &err);
  crater_packing_free(&packing);
  return 0;
}
