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

/* The same for bytes that a C string cannot hold (NUL bytes). */
static void expect_bytes_error(const char *file, const char *bytes, size_t len, const char *expect) {
  FILE *fp = fopen(file, "wb");
  CHECK(fp != NULL);
  if (!fp) return;
  fwrite(bytes, 1, len, fp);
  fclose(fp);
  expect_load_error(file, NULL, expect);
}

/* Text libfyaml would read wrongly or not at all is refused before it is parsed. Each of
 * these used to load as the default scene (exit 0), or never return ("%\xff"). */
static void test_screened_input(void) {
  /* "seed: 1\n" in UTF-16 LE with its byte order mark, as Windows editors save it */
  static const char utf16[] = "\xff\xfes\0e\0e\0d\0:\0 \0001\0\n\0";
  expect_bytes_error("utf16.yaml", utf16, sizeof utf16 - 1,
                     "utf16.yaml:1: the text is UTF-16 (little-endian); save it as UTF-8");
  static const char utf16be[] = "\xfe\xff\0s\0e";
  expect_bytes_error("utf16be.yaml", utf16be, sizeof utf16be - 1,
                     "utf16be.yaml:1: the text is UTF-16 (big-endian); save it as UTF-8");
  static const char utf32[] = "\xff\xfe\0\0s\0\0\0";
  expect_bytes_error("utf32.yaml", utf32, sizeof utf32 - 1,
                     "utf32.yaml:1: the text is UTF-32 (little-endian); save it as UTF-8");
  /* UTF-16 without a byte order mark shows as NUL bytes: "s\0" on line 1, column 2 */
  static const char utf16_bare[] = "s\0e\0e\0d\0";
  expect_bytes_error("utf16_bare.yaml", utf16_bare, sizeof utf16_bare - 1,
                     "utf16_bare.yaml:1: NUL byte at column 2 (a scene is UTF-8 text; UTF-16 and "
                     "UTF-32 are not read)");
  static const char nul[] = "seed: 1\nname: a\0b\n";
  expect_bytes_error("nul.yaml", nul, sizeof nul - 1,
                     "nul.yaml:2: NUL byte at column 8 (a scene is UTF-8 text; UTF-16 and UTF-32 "
                     "are not read)");
  /* the input that made libfyaml 0.7.12 spin for ever: an invalid byte in a directive */
  expect_load_error("spin.yaml", "seed: 1\n%\xff",
                    "spin.yaml:2: invalid UTF-8 (byte 0xFF) at column 2; a scene is UTF-8 text");
  expect_load_error("stray_ff.yaml", "seed: 1\nname: a\xff\n",
                    "stray_ff.yaml:2: invalid UTF-8 (byte 0xFF) at column 8; a scene is UTF-8 text");
  /* an overlong encoding of '/' and a lone UTF-16 surrogate are not UTF-8 either */
  expect_load_error("overlong.yaml", "name: \xc0\xaf\n",
                    "overlong.yaml:1: invalid UTF-8 (byte 0xC0) at column 7; a scene is UTF-8 text");
  expect_load_error("surrogate.yaml", "name: \xed\xa0\x80\n",
                    "surrogate.yaml:1: invalid UTF-8 (byte 0xED) at column 7; a scene is UTF-8 text");
  expect_load_error("truncated_utf8.yaml", "name: \xc3",
                    "truncated_utf8.yaml:1: invalid UTF-8 (byte 0xC3) at column 7; a scene is UTF-8 text");
  expect_load_error("control.yaml", "seed: 1\x01\n",
                    "control.yaml:1: control character 0x01 at column 8");
  expect_load_error("yaml2.yaml", "%YAML 2.0\n---\nseed: 1\n",
                    "yaml2.yaml:1: unsupported YAML directive \"%YAML 2.0\" (only %YAML 1.x and "
                    "%TAG are read)");
  expect_load_error("reserved.yaml", "seed: 1\n%FOO bar\n",
                    "reserved.yaml:2: unsupported YAML directive \"%FOO bar\" (only %YAML 1.x and "
                    "%TAG are read)");
  expect_load_error("no_document.yaml", "# only a comment\n...\n",
                    "no_document.yaml:2: no YAML document (a scene is a mapping of keys and sections)");

  /* what must still load: UTF-8 with its byte order mark, %YAML 1.1 and 1.2, CRLF lines,
   * a non-ASCII name, comments only */
  static const struct { const char *file, *text; long seed; } good[] = {
      {"bom.yaml", "\xef\xbb\xbfseed: 4\n", 4},
      {"yaml11.yaml", "%YAML 1.1\n---\nseed: 5\n", 5},
      {"yaml12_crlf.yaml", "%YAML 1.2 # the version\r\n---\r\nseed: 6\r\n", 6},
      {"accented.yaml", "name: \"b\xc3\xa9ton\"\nseed: 7\n", 7},
      {"comments.yaml", "# nothing\n\n   # else\n", 1}, /* the default seed */
  };
  for (size_t i = 0; i < sizeof good / sizeof good[0]; i++) {
    FILE *fp = fopen(good[i].file, "wb");
    CHECK(fp != NULL);
    if (!fp) continue;
    fputs(good[i].text, fp);
    fclose(fp);
    crater_error err = {0};
    int rc = crater_scene_load(&scene, good[i].file, &err);
    CHECK(rc == 0);
    if (rc) fprintf(stderr, "%s: %s\n", good[i].file, err.msg);
    else CHECK(scene.seed == good[i].seed);
  }
  CHECK(!strcmp(scene.name, "comments"));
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
  /* leapfrog is unstable well before safety 2 (the probe that crashed the neighbour grid) */
  expect_set_error("time.safety=2", "--set time.safety=2: 2 is out of range [1e-06, 0.8]");
  expect_set_error("time.safety=1.5", "--set time.safety=1.5: 1.5 is out of range [1e-06, 0.8]");
  /* a --set value is one scalar: a second document, a directive or a bad byte is refused */
  expect_set_error("seed=1\n--- 2", "--set seed=1?--- 2: a value is one YAML scalar, found a second document");
  expect_set_error("seed=%YAML 2.0", "--set seed=%YAML 2.0: unsupported YAML directive \"%YAML 2.0\" "
                   "(only %YAML 1.x and %TAG are read)");
  expect_set_error("name=a\xff", "--set name=a?: invalid UTF-8 (byte 0xFF) at column 2; a scene is UTF-8 text");
  expect_set_error("particles.kn=[1", "--set particles.kn=[1: not a valid YAML value: flow sequence "
                   "without a closing bracket");
}

int main(void) {
  test_load_errors();
  test_screened_input();
  test_validate_errors();
  test_set_errors();
  return check_exit("test_scene_errors");
}
