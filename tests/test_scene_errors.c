/* Scene module, bad input: every kind of mistake comes back as -1, code 2 and one message
 * naming the file, the line and the key. Each case writes its scene to a file in the test's
 * working folder and checks the whole expected message, so the line number is checked too. */
#define _POSIX_C_SOURCE 200809L
#include <string.h>

#include "check.h"
#include "scene/scene.h"

static crater_scene scene;

/* Writes text (unless NULL) to file, loads it and expects the message `expect` exactly. */
static void expect_load_error(const char *file, const char *text, const char *expect) {
  if (text) {
    FILE *fp = fopen(file, "w");
    CHECK(fp != NULL);
    if (!fp) return;
    fputs(text, fp);
    fclose(fp);
  }
  crater_error err = {0};
  int rc = crater_scene_load(&scene, file, &err);
  CHECK(rc == -1);
  CHECK(err.code == 2);
  if (strcmp(err.msg, expect) != 0) {
    check_failures++;
    fprintf(stderr, "%s:\n  expected: %s\n  got:      %s\n", file, expect, rc ? err.msg : "(no error)");
  }
  check_count++;
}

/* Loads a valid file, then expects validation to fail with `expect`. */
static void expect_validate_error(const char *file, const char *text, const char *expect) {
  FILE *fp = fopen(file, "w");
  fputs(text, fp);
  fclose(fp);
  crater_error err = {0};
  int rc = crater_scene_load(&scene, file, &err);
  CHECK(rc == 0);
  if (rc) fprintf(stderr, "%s: %s\n", file, err.msg);
  rc = crater_scene_validate(&scene, &err);
  CHECK(rc == -1);
  CHECK(err.code == 2);
  if (strcmp(err.msg, expect) != 0) {
    check_failures++;
    fprintf(stderr, "%s:\n  expected: %s\n  got:      %s\n", file, expect, rc ? err.msg : "(no error)");
  }
  check_count++;
}

static void expect_set_error(const char *assignment, const char *expect) {
  crater_error err = {0};
  crater_scene_defaults(&scene);
  int rc = crater_scene_set(&scene, assignment, &err);
  CHECK(rc == -1);
  CHECK(err.code == 2);
  if (strcmp(err.msg, expect) != 0) {
    check_failures++;
    fprintf(stderr, "--set %s:\n  expected: %s\n  got:      %s\n", assignment, expect,
            rc ? err.msg : "(no error)");
  }
  check_count++;
}

static void test_load_errors(void) {
  /* 1. a word where a number belongs */
  expect_load_error("bad_number.yaml",
                    "# stiffness given as a word\n"
                    "container:\n"
                    "  diameter: 3.5\n"
                    "particles:\n"
                    "  radius: 0.04\n"
                    "  density: 2600\n"
                    "  kn: stiff\n",
                    "bad_number.yaml:7: particles.kn: expected a number, got \"stiff\"");
  /* 2. an unknown top-level key, with the nearest key suggested */
  expect_load_error("bad_unknown.yaml", "name: x\nseed: 3\ncontaner:\n  diameter: 3\n",
                    "bad_unknown.yaml:3: contaner: unknown key (did you mean container?)");
  /* 3. an unknown key two levels down */
  expect_load_error("bad_unknown_deep.yaml", "render:\n  width: 640\n  camera:\n    azimut: 20\n",
                    "bad_unknown_deep.yaml:4: render.camera.azimut: unknown key "
                    "(did you mean render.camera.azimuth?)");
  /* 4. out of range */
  expect_load_error("bad_range.yaml", "particles:\n  kn: 5e6\n\n\n  rh: 1.5\n",
                    "bad_range.yaml:5: particles.rh: 1.5 is out of range [1e-06, 1]");
  /* 5. not one of the choices */
  expect_load_error("bad_enum.yaml", "breakage:\n  enabled: true\n  interval: 0.003\n  dispersal: soft\n",
                    "bad_enum.yaml:4: breakage.dispersal: \"soft\" is not one of bulking, relaxed, raw");
  /* 6. YAML syntax error, line from libfyaml */
  expect_load_error("bad_syntax.yaml", "seed: 2\ncontainer:\n  diameter: 3\n   height: 2\n",
                    "bad_syntax.yaml:4: YAML syntax error: invalid multiline plain key");
  /* 7. duplicate key, both lines named */
  expect_load_error("bad_duplicate.yaml", "particles:\n  kn: 1e6\n  ks: 1e6\n  kn: 2e6\n",
                    "bad_duplicate.yaml:4: particles.kn: duplicate key (first given on line 2)");
  /* 8. a section given a scalar */
  expect_load_error("bad_section_scalar.yaml", "seed: 1\ncontainer: 3.5\n",
                    "bad_section_scalar.yaml:2: container: is a section and needs a mapping of its "
                    "keys (for example container: {diameter: ...}), got \"3.5\"");
  /* 9. a scalar key given a mapping */
  expect_load_error("bad_key_mapping.yaml", "particles:\n  kn:\n    value: 5\n",
                    "bad_key_mapping.yaml:2: particles.kn: expected a number, got a mapping");
  /* 10. a top level that is not a mapping */
  expect_load_error("bad_top.yaml", "# a list is not a scene\n- seed\n- 1\n",
                    "bad_top.yaml:2: a scene is a mapping of keys and sections, got a sequence");
  /* 11. an integer key given a fraction */
  expect_load_error("bad_int.yaml", "particles:\n  count: 1000.5\n",
                    "bad_int.yaml:2: particles.count: expected an integer, got \"1000.5\"");
  /* 12. a boolean key given YAML 1.1's yes */
  expect_load_error("bad_bool.yaml", "output:\n  movie: yes\n",
                    "bad_bool.yaml:2: output.movie: expected true or false, got \"yes\"");
  /* 13. a quoted number is a string */
  expect_load_error("bad_quoted.yaml", "gravity: \"9.8\"\n",
                    "bad_quoted.yaml:1: gravity: expected a number, got \"9.8\"");
  /* 14. an empty value */
  expect_load_error("bad_empty_value.yaml", "hammer:\n  diameter:\n  height: 0.2\n",
                    "bad_empty_value.yaml:2: hammer.diameter: expected a number, got nothing");
  /* 15. a missing scene file */
  expect_load_error("/nonexistent/folder/missing.yaml", NULL,
                    "/nonexistent/folder/missing.yaml: cannot read: No such file or directory");
  /* 16. particles.file pointing to a missing file (resolved against the scene's folder) */
  expect_load_error("bad_packing_path.yaml", "particles:\n  file: no_such_packing.csv\n",
                    "bad_packing_path.yaml:2: particles.file: no_such_packing.csv: cannot read: "
                    "No such file or directory");
  /* 17. a flat dotted key */
  expect_load_error("bad_flat.yaml", "seed: 1\ncontainer.diameter: 3\n",
                    "bad_flat.yaml:2: container.diameter: unknown key (sections nest: write "
                    "container: {diameter: ...})");
  /* 18. two YAML documents */
  expect_load_error("bad_two_docs.yaml", "seed: 1\n---\nseed: 2\n",
                    "bad_two_docs.yaml:3: a scene file holds one YAML document, found a second");
  /* 19. a flow mapping with a bad value keeps its line */
  expect_load_error("bad_flow.yaml", "seed: 1\n\ncontainer: {diameter: 3, height: tall}\n",
                    "bad_flow.yaml:3: container.height: expected a number, got \"tall\"");
  /* 20. a section given a sequence */
  expect_load_error("bad_section_seq.yaml", "render:\n  - 1\n",
                    "bad_section_seq.yaml:1: render: is a section and needs a mapping of its "
                    "keys (for example render: {width: ...}), got a sequence");
  /* 21. an undefined alias */
  expect_load_error("bad_alias.yaml", "particles:\n  kn: 1e6\n  ks: *stiffness\n",
                    "bad_alias.yaml:3: particles.ks: unknown alias *stiffness");
  /* 22. a duplicated section */
  expect_load_error("bad_dup_section.yaml", "hammer:\n  kn: 1e6\nseed: 1\nhammer:\n  ks: 1e6\n",
                    "bad_dup_section.yaml:4: hammer: duplicate key (first given on line 1)");
  /* 23. a number too large for a double */
  expect_load_error("bad_overflow.yaml", "gravity: 1e999\n",
                    "bad_overflow.yaml:1: gravity: expected a number, got \"1e999\"");
}

static void test_validate_errors(void) {
  expect_validate_error("bad_width.yaml", "render:\n  width: 1281\n",
                        "bad_width.yaml: render.width: 1281 must be even (H.264 yuv420p frames)");
  expect_validate_error("bad_snapshot.yaml", "output:\n  every: 0.005\n  snapshot_every: 0.012\n",
                        "bad_snapshot.yaml: output.snapshot_every: 0.012 is not a multiple of "
                        "output.every (0.005)");
  expect_validate_error("bad_hammer.yaml", "container: {diameter: 0.4}\nbreakage:\n  measure: {diameter: 0.3}\n",
                        "bad_hammer.yaml: hammer.diameter: 0.5 does not fit in the container "
                        "(container.diameter 0.4)");
  expect_validate_error("bad_min_diameter.yaml", "breakage:\n  min_diameter: 0.08\n",
                        "bad_min_diameter.yaml: breakage.min_diameter: 0.08 must be smaller than "
                        "the grain diameter 2*particles.radius = 0.08 (or set breakage.enabled: false)");
  expect_validate_error("bad_measure.yaml", "container: {height: 0.4}\n",
                        "bad_measure.yaml: breakage.measure.height: 0.5 is taller than the "
                        "container (container.height 0.4)");

  /* validation passes for what it should pass */
  crater_error err = {0};
  crater_scene_defaults(&scene);
  scene.output_every = 0.001;
  scene.output_snapshot_every = 0.003; /* 3 steps, within rounding */
  CHECK(crater_scene_validate(&scene, &err) == 0);
  scene.output_series_every = 0.01; /* series slower than output is allowed */
  CHECK(crater_scene_validate(&scene, &err) == 0);
  scene.tamping_blows = 0; /* no hammer: its size does not matter */
  scene.hammer_diameter = 10;
  CHECK(crater_scene_validate(&scene, &err) == 0);
  scene.breakage_enabled = 0;
  scene.breakage_min_diameter = 1;
  CHECK(crater_scene_validate(&scene, &err) == 0);
}

static void test_set_errors(void) {
  expect_set_error("particles.kn=stiff", "--set particles.kn=stiff: expected a number, got \"stiff\"");
  expect_set_error("contaner.diameter=3",
                   "--set contaner.diameter=3: unknown key contaner.diameter (did you mean "
                   "container.diameter?)");
  expect_set_error("particles.rh=2", "--set particles.rh=2: 2 is out of range [1e-06, 1]");
  expect_set_error("render.color=pink",
                   "--set render.color=pink: \"pink\" is not one of generation, stress, "
                   "criticality, speed, displacement");
  expect_set_error("container=3",
                   "--set container=3: container is a section; set one of its keys, for example "
                   "container.diameter");
  expect_set_error("gravity", "--set gravity: expected section.key=value");
  expect_set_error("=3", "--set =3: expected section.key=value");
  expect_set_error("particles.kn=[1, 2]", "--set particles.kn=[1, 2]: expected a number, got a sequence");
  expect_set_error("particles.kn=", "--set particles.kn=: expected a number, got nothing");
  expect_set_error("breakage.enabled=1", "--set breakage.enabled=1: expected true or false, got \"1\"");
  expect_set_error("particles.file=/no/such.csv",
                   "--set particles.file=/no/such.csv: /no/such.csv: cannot read: No such file or "
                   "directory");
  expect_set_error("seed=-1", "--set seed=-1: -1 is out of range [0, 4294967295]");
  expect_set_error("particles.kn=[1", "--set particles.kn=[1: not a valid YAML value: flow sequence "
                   "without a closing bracket");
}

int main(void) {
  test_load_errors();
  test_validate_errors();
  test_set_errors();
  return check_exit("test_scene_errors");
}
