/* The bed key: the text a settled bed is cached by (beds/bed-HASH.state, HASH its FNV-1a 64).
 * Which keys define a bed, and their order in the text, is keys.h's bed column; this file only
 * writes the text. A cached bed is reused only when its stored key text equals this one, so the
 * text must not change for a bed that did not: the lines are "path: value" as `crater check`
 * prints the value. */
#include "scene/scene.h"
#include "scene/scene_private.h"
#include "util/util.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static uint64_t file_fnv64(const char *path) {
  FILE *fp = fopen(path, "rb");
  if (!fp) return 0;
  uint64_t h = CRATER_FNV64_BASIS;
  unsigned char buf[65536];
  for (size_t n; (n = fread(buf, 1, sizeof buf, fp)) > 0;) h = crater_fnv64(h, buf, n);
  fclose(fp);
  return h;
}

static const scene_key *bed_key_at(int place) {
  for (int k = 0; k < scene_key_count; k++)
    if (abs(scene_keys[k].bed) == place) return &scene_keys[k];
  return NULL;
}

char *crater_scene_bed_key(const crater_scene *scene) {
  size_t cap = 4096, len = 0;
  char *text = crater_alloc(cap);
  text[0] = 0;
  const scene_key *key;
  for (int place = 1; (key = bed_key_at(place)); place++) {
    if (key->bed < 0 && scene->particles_psd == PSD_MONO) continue;
    char value[CRATER_TEXT_MAX + 64];
    crater_scene_value_text(scene, key->path, value, sizeof value);
    char line[CRATER_TEXT_MAX + 256];
    int n = snprintf(line, sizeof line, "%s: %s\n", key->path, value);
    const char *file = (const char *)scene + key->offset;
    if (key->type == KEY_PATH && file[0])
      n += snprintf(line + n, sizeof line - (size_t)n, "%s.fnv64: %016llx\n", key->path, (unsigned long long)file_fnv64(file));
    while (len + (size_t)n + 1 > cap) text = crater_realloc(text, cap *= 2);
    memcpy(text + len, line, (size_t)n + 1);
    len += (size_t)n;
  }
  return text;
}
