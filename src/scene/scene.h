/* Scene files (docs/scene-keys.md): YAML read with libfyaml, checked against the key table of
 * scene/keys.h, overridden by --set, printed back as YAML that loads to the same scene. */
#ifndef CRATER_SCENE_H
#define CRATER_SCENE_H

#include <stdint.h>

#include "scene/keys.h"
#include "util/util.h"

#define CRATER_TEXT_MAX 4096

#define CRATER_FIELD_REAL(f) double f;
#define CRATER_FIELD_INT(f) int64_t f;
#define CRATER_FIELD_BOOL(f) int f;
#define CRATER_FIELD_TEXT(f) char f[CRATER_TEXT_MAX];
#define CRATER_FIELD_PATH(f) char f[CRATER_TEXT_MAX];
#define CRATER_FIELD_ENUM(f) int f;
#define CRATER_SCENE_FIELD(f, path, type, dnum, dtext, lo, hi, bed, unit, doc) CRATER_FIELD_##type(f)

typedef struct crater_scene {
  CRATER_SCENE_KEYS(CRATER_SCENE_FIELD)
  /* where the scene came from, for messages and relative paths */
  char source_path[CRATER_TEXT_MAX]; /* the scene file, or "" for defaults only */
  char source_dir[CRATER_TEXT_MAX];  /* folder relative paths resolve against */
} crater_scene;

/* Every key at its default. */
void crater_scene_defaults(crater_scene *scene);

/* Reads a scene file over the defaults. On error returns -1 with err->code 2 and a message
 * "FILE:LINE: KEY: what is wrong" (no line when the file cannot be read at all). */
int crater_scene_load(crater_scene *scene, const char *path, crater_error *err);

/* Applies one "section.key=value" override (the value is parsed as YAML scalar text);
 * errors name the override: "--set KEY=VALUE: what is wrong". */
int crater_scene_set(crater_scene *scene, const char *assignment, crater_error *err);

/* Cross-key checks after loading and overrides (for example snapshot_every a multiple of
 * every, even frame sizes). */
int crater_scene_validate(const crater_scene *scene, crater_error *err);

/* Writes the fully resolved scene as YAML (every key, nested by section), loadable again. */
int crater_scene_write_yaml(const crater_scene *scene, FILE *out);

/* The same YAML as text (malloc'd): what scene.yaml holds, and how runs and studies compare
 * scenes. */
char *crater_scene_yaml_text(const crater_scene *scene);

/* The key reference (docs/scene-keys.md), as a Markdown table. */
void crater_scene_write_markdown(FILE *out);

/* Exact equality of every key (used by the bed cache and the run-directory guard). */
int crater_scene_equal(const crater_scene *a, const crater_scene *b);

/* ---- helpers for commands that take a scene (additive, scene module) ---- */

/* Recognises "--set K=V" and "--set=K=V" at argv[*i]: returns 1 with *assignment pointing
 * at "K=V" (and *i advanced past a separate value), 0 when argv[*i] is something else, -1
 * with err code 2 when --set has no value. Collect the assignments while parsing the
 * command line, then hand them to crater_scene_resolve(). */
int crater_scene_arg_set(int argc, char **argv, int *i, const char **assignment,
                         crater_error *err);

/* What every command does with a scene: load PATH (NULL: defaults only), apply the
 * "section.key=value" assignments in order, validate. */
int crater_scene_resolve(crater_scene *scene, const char *path, int set_count,
                         const char *const *sets, crater_error *err);

/* The value of one key as the YAML writer prints it (for reports and study folders);
 * -1 and "" for an unknown key. */
int crater_scene_value_text(const crater_scene *scene, const char *key, char *out, size_t n);

/* The text that identifies a settled bed: a line per key of keys.h's bed column, and a
 * packing file's contents hash (malloc'd). Two scenes with the same text share a bed. */
char *crater_scene_bed_key(const crater_scene *scene);

/* ---- particles.file ---- */
typedef struct crater_packing {
  int64_t count;
  double *x, *y, *z, *r;        /* (count) */
  double *v;                    /* (count x 6): vx,vy,vz,wx,wy,wz; zeros when absent */
} crater_packing;

/* Reads a CSV packing (a regular file; header names the columns in any order: x,y,z,r and
 * optionally vx,vy,vz and wx,wy,wz, each group whole); errors are "FILE:LINE: column C: what is wrong" with code 2. */
int crater_packing_read_csv(crater_packing *p, const char *path, crater_error *err);
void crater_packing_free(crater_packing *p);

/* Checks a packing read from path for sense against the scene's container: every radius in
 * [max(1e-6 m, 1e-5 container.diameter), half the smaller of diameter and height), every
 * grain inside the wall and above the platen (within 5 % of its radius) and at most 10
 * container heights up, no two grains overlapping by more than 5 % of the smaller radius.
 * Errors name the line, and for an overlap both grains (id = data row from 0). */
int crater_packing_check(const crater_packing *p, const crater_scene *scene, const char *path,
                         crater_error *err);

#endif
