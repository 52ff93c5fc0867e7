/* Inside the scene module only: the key table of keys.h turned into an array of
 * descriptors, so the loader, the --set parser, the writers and the comparison walk one
 * list instead of each expanding the X-macro. */
#ifndef CRATER_SCENE_PRIVATE_H
#define CRATER_SCENE_PRIVATE_H

#include <stddef.h>

#include "scene/scene.h"

typedef enum { KEY_REAL, KEY_INT, KEY_BOOL, KEY_TEXT, KEY_PATH, KEY_ENUM } scene_key_type;

typedef struct scene_key {
  const char *path;             /* "breakage.measure.diameter" */
  scene_key_type type;
  double default_number;
  const char *default_text;
  double min, max;              /* inclusive, REAL and INT only */
  const char *unit, *doc;
  size_t offset;                /* of the field in crater_scene */
  const char *const *choices;   /* ENUM only */
  int choice_count;
  int bed;                      /* keys.h's bed column: 0, BED(n) or BED_GRADED(n) */
} scene_key;

extern const scene_key scene_keys[];
extern const int scene_key_count;

/* The key with this dotted path, or NULL. */
const scene_key *scene_key_find(const char *path, size_t len);

/* 1 when path (len bytes) is a section, i.e. the prefix of some key before a dot. */
int scene_is_section(const char *path, size_t len);

/* The first key of a section, for examples in messages ("container.diameter"). */
const char *scene_section_example(const char *section, size_t len);

/* Writes the value of one key as YAML scalar text (numbers exact, strings quoted when
 * plain text would read back differently). */
void scene_format_value(const crater_scene *scene, const scene_key *key, char *out, size_t n);

/* One value as YAML gave it (a --set value is parsed as YAML too). */
typedef enum { VALUE_SCALAR, VALUE_NULL, VALUE_MAPPING, VALUE_SEQUENCE } scene_value_kind;
typedef struct scene_value {
  scene_value_kind kind;
  const char *text;             /* VALUE_SCALAR: the scalar's text (not NUL-terminated) */
  size_t len;
  int quoted;                   /* quoted scalars are strings, never numbers or booleans */
} scene_value;

/* Checks one value against its key and stores it. On error returns -1 with the message
 * "<where>: <problem>" (where is "FILE:LINE: KEY" or "--set KEY=VALUE"). Relative PATH
 * values resolve against base_dir ("" for the current folder). */
int scene_assign(crater_scene *scene, const scene_key *key, const scene_value *value,
                 const char *where, const char *base_dir, crater_error *err);

/* " (did you mean X?)" for the nearest known key or section, or "" when none is near. */
void scene_suggest(const char *path, char *out, size_t n);

/* The run name a scene file gives by default: its file name without the extension. */
void scene_file_stem(const char *path, char *out, size_t n);

/* Quotes a value for an error message ("stiff"), shortened when it is long. */
void scene_quote_for_message(const char *text, size_t len, char *out, size_t n);

/* Strict number syntax: [+-] digits [. digits] [e [+-] digits] (no hex, inf or nan). */
int scene_parse_number(const char *text, size_t len, double *out);

#endif
