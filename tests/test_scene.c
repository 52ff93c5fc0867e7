/* Scene module, good input: defaults against the paper's parameters (numbers typed in by hand
 * from the paper's model, not taken from keys.h), loading nested YAML, --set overrides, name and
 * path resolution, validation, and the YAML round trip (write, load, compare). */
#define _POSIX_C_SOURCE 200809L
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "scene/scene.h"

#define DATA CRATER_TEST_DATA "/scenes/"

static crater_scene a, b; /* big: keep them off the stack */

static void test_defaults_match_spec(void) {
  crater_scene *s = &a;
  crater_scene_defaults(s);
  CHECK(s->seed == 1);
  CHECK(s->gravity == 9.8);
  CHECK(s->container_diameter == 3.5);
  CHECK(s->container_height == 3.5);
  CHECK(s->container_kn == 1e8);
  CHECK(s->container_ks == 1e8);
  CHECK(s->container_friction == 0.5);
  CHECK(s->container_young == 200e9);
  CHECK(s->container_poisson == 0.3);
  CHECK(s->particles_count == 73318);
  CHECK(s->particles_file[0] == 0);
  CHECK(s->particles_radius == 0.04);
  CHECK(s->particles_density == 2600);
  CHECK(s->particles_kn == 5e6);
  CHECK(s->particles_ks == 5e6);
  CHECK(s->particles_rh == 0.5);
  CHECK(s->particles_friction == 0.5);
  CHECK(s->particles_damping == 0.7);
  CHECK(s->particles_young == 70e9);
  CHECK(s->particles_poisson == 0.3);
  CHECK(s->settle_ratio == 1e-4);
  CHECK(s->settle_max_time == 5.0);
  CHECK(s->hammer_diameter == 0.5);
  CHECK(s->hammer_height == 0.2);
  CHECK(s->hammer_density == 7800);
  CHECK(s->hammer_spheres == 88);
  CHECK(s->hammer_kn == 5e6);
  CHECK(s->hammer_ks == 5e6);
  CHECK(s->hammer_friction == 0.5);
  CHECK(s->hammer_damping == 0.0);
  CHECK(s->hammer_young == 200e9);
  CHECK(s->hammer_poisson == 0.3);
  CHECK(s->tamping_drop_height == 10.0);
  CHECK(s->tamping_blows == 10);
  CHECK(s->tamping_rest_speed == 0.01);
  CHECK(s->tamping_rest_time == 0.02);
  CHECK(s->tamping_max_blow_time == 1.5);
  CHECK(s->hammer_guided == 1); /* a crane-guided tamper: vertical motion only */
  CHECK(s->breakage_enabled == 1);
  CHECK(s->breakage_sigma_lim0 == 3e9);
  CHECK(s->breakage_d0 == 0.002);
  CHECK(s->breakage_m == 10);
  CHECK(s->breakage_interval == 0.003);
  CHECK(s->breakage_min_diameter == 0.015);
  CHECK(s->breakage_dispersal == DISPERSAL_BULKING); /* fragments that take up more room than their parent */
  CHECK(s->breakage_relax_time == 0.003);
  CHECK(s->breakage_measure_diameter == 0.7);
  CHECK(s->breakage_measure_height == 0.5);
  CHECK(s->breakage_fractal_dimension == 2.5);
  CHECK(s->time_safety == 0.4);
  CHECK(s->time_duration == 0);
  CHECK(s->output_every == 0.005);
  CHECK(s->output_series_every == 0.0005);
  CHECK(s->output_snapshot_every == 0.25); /* crater: coarser than the paper's 0.025, for disk */
  CHECK(s->output_impact_time == 0.25);     /* crater keys: the cadence thins out after impact */
  CHECK(s->output_settle_every == 0.05);
  CHECK(s->output_frames == 1);
  CHECK(s->output_movie == 1);
  CHECK(s->output_snapshots == 1);
  CHECK(s->render_width == 1280);
  CHECK(s->render_height == 720);
  CHECK(s->render_fps == 30);
  CHECK(s->render_color == COLOR_GENERATION);
  CHECK(s->render_cut == 1);
  CHECK(s->render_camera_azimuth == 30);
  CHECK(s->render_camera_elevation == 15);
  CHECK(s->render_camera_distance == 6);
  /* keys marked (crater) */
  CHECK(s->breakage_scatter == 0);
  CHECK(s->render_show == SHOW_ALL);
  CHECK(s->render_cut_angle == 0);

  crater_error err = {0};
  CHECK(crater_scene_validate(s, &err) == 0);
}

/* An empty file is a scene with every default; its name is the file's stem. */
static void test_empty_file(void) {
  FILE *fp = fopen("empty_scene.yaml", "w");
  fputs("# nothing but a comment\n", fp);
  fclose(fp);
  crater_error err = {0};
  CHECK(crater_scene_load(&a, "empty_scene.yaml", &err) == 0);
  crater_scene_defaults(&b);
  snprintf(b.name, sizeof b.name, "empty_scene");
  CHECK(crater_scene_equal(&a, &b));
  CHECK(!strcmp(a.name, "empty_scene"));
  CHECK(!strcmp(a.source_path, "empty_scene.yaml"));
  CHECK(!strcmp(a.source_dir, "."));
}

static void test_load_nested(void) {
  crater_error err = {0};
  int rc = crater_scene_load(&a, DATA "good.yaml", &err);
  CHECK(rc == 0);
  if (rc) fprintf(stderr, "%s\n", err.msg);
  CHECK(!strcmp(a.name, "good-scene"));
  CHECK(a.seed == 42);
  CHECK(a.gravity == 9.81);
  CHECK(a.container_diameter == 3.0);
  CHECK(a.container_height == 2.5);
  CHECK(a.container_kn == 1e8); /* untouched keys keep their defaults */
  CHECK(a.particles_count == 5000);
  CHECK(a.particles_radius == 0.05);
  CHECK(a.particles_kn == 1e7);
  CHECK(a.particles_ks == 5.0e6);
  CHECK(a.particles_rh == 1.0);
  CHECK(a.breakage_enabled == 0);
  CHECK(a.breakage_dispersal == DISPERSAL_RAW);
  CHECK(a.breakage_measure_diameter == 0.6);
  CHECK(a.breakage_measure_height == 0.5);
  CHECK(a.render_width == 640);
  CHECK(a.render_color == COLOR_STRESS);
  CHECK(a.render_camera_azimuth == -45.5);
  CHECK(a.render_camera_distance == 7);
  CHECK(a.render_camera_elevation == 15);
  CHECK(!strcmp(a.source_dir, CRATER_TEST_DATA "/scenes"));
  CHECK(crater_scene_validate(&a, &err) == 0);
}

static void test_name_from_stem(void) {
  crater_error err = {0};
  CHECK(crater_scene_load(&a, DATA "with_packing.yaml", &err) == 0);
  CHECK(!strcmp(a.name, "with_packing"));
  /* --set name= with nothing falls back to the stem */
  CHECK(crater_scene_set(&a, "name=other", &err) == 0);
  CHECK(!strcmp(a.name, "other"));
  CHECK(crater_scene_set(&a, "name=", &err) == 0);
  CHECK(!strcmp(a.name, "with_packing"));
}

/* Single-quoted scalars, read by crater itself (libfyaml 0.7.12 misreads two escaped quotes in
 * a row). The expected texts follow YAML 1.2's rules by hand: '' is one quote, one line break
 * folds to a space, a break and k empty lines give k newlines, blanks next to a break go. */
static void check_single_quoted(const char *yaml, const char *expected) {
  FILE *fp = fopen("quoted_scene.yaml", "w");
  fputs(yaml, fp);
  fclose(fp);
  crater_error err = {0};
  int rc = crater_scene_load(&a, "quoted_scene.yaml", &err);
  CHECK(rc == 0);
  if (rc) fprintf(stderr, "%s: %s\n", yaml, err.msg);
  else if (strcmp(a.name, expected)) fprintf(stderr, "%s: got [%s], want [%s]\n", yaml, a.name, expected);
  CHECK(rc == 0 && !strcmp(a.name, expected));
}

static void test_single_quoted(void) {
  check_single_quoted("name: 'it''s'\n", "it's");
  check_single_quoted("name: 'a''''b'\n", "a''b");
  check_single_quoted("name: '''a'''\n", "'a'");
  check_single_quoted("name: ''''''\n", "''");
  check_single_quoted("name: ' lead and trail '\n", " lead and trail ");
  check_single_quoted("name: 'one  \n   two'\n", "one two");
  check_single_quoted("name: 'one\r\n  two'\n", "one two");
  check_single_quoted("name: 'x''\n  ''y'\n", "x' 'y");
  check_single_quoted("'name': 'n''''m'\n", "n''m");
  /* a key with escaped quotes: the key table sees the unquoted text */
  crater_error err = {0};
  FILE *fp = fopen("quoted_scene.yaml", "w");
  fputs("'na''''me': 1\n", fp);
  fclose(fp);
  CHECK(crater_scene_load(&a, "quoted_scene.yaml", &err) != 0);
  CHECK(strstr(err.msg, ":1: na''me: unknown key") != NULL);
  CHECK(crater_scene_set(&a, "name='q''''r'", &err) == 0);
  CHECK(!strcmp(a.name, "q''r"));
  /* a break followed by an empty line folds to a newline, which a name may not hold */
  fp = fopen("quoted_scene.yaml", "w");
  fputs("name: 'a\n\n  b'\n", fp);
  fclose(fp);
  CHECK(crater_scene_load(&a, "quoted_scene.yaml", &err) == 0);
  CHECK(!strcmp(a.name, "a\nb"));
  CHECK(crater_scene_validate(&a, &err) != 0);
  CHECK(strstr(err.msg, "control character") != NULL);
}

/* particles.file resolves against the scene's folder, and is stored absolute */
static void test_packing_path(void) {
  crater_error err = {0};
  CHECK(crater_scene_load(&a, DATA "with_packing.yaml", &err) == 0);
  CHECK(a.particles_file[0] == '/');
  CHECK_STR_CONTAINS(a.particles_file, "/scenes/packing.csv");
  CHECK(crater_file_exists(a.particles_file));
  CHECK(crater_scene_validate(&a, &err) == 0);
  /* --set paths resolve against the current folder */
  char cwd[4096], expect[4200];
  CHECK(getcwd(cwd, sizeof cwd) != NULL);
  FILE *fp = fopen("here.csv", "w");
  fputs("x,y,z,r\n0,0,1,0.5\n", fp);
  fclose(fp);
  CHECK(crater_scene_set(&a, "particles.file=here.csv", &err) == 0);
  snprintf(expect, sizeof expect, "%s/here.csv", cwd);
  CHECK(!strcmp(a.particles_file, expect));
  CHECK(crater_scene_set(&a, "particles.file=", &err) == 0);
  CHECK(a.particles_file[0] == 0);
}

static void test_overrides(void) {
  crater_error err = {0};
  crater_scene_defaults(&a);
  CHECK(crater_scene_set(&a, "particles.kn=2.5e7", &err) == 0);
  CHECK(a.particles_kn == 2.5e7);
  CHECK(crater_scene_set(&a, "particles.count=1000", &err) == 0);
  CHECK(a.particles_count == 1000);
  CHECK(crater_scene_set(&a, "particles.count=1e4", &err) == 0); /* integral, so an integer */
  CHECK(a.particles_count == 10000);
  CHECK(crater_scene_set(&a, "seed=4294967295", &err) == 0);
  CHECK(a.seed == 4294967295LL);
  CHECK(crater_scene_set(&a, "breakage.enabled=false", &err) == 0);
  CHECK(a.breakage_enabled == 0);
  CHECK(crater_scene_set(&a, "breakage.dispersal=raw", &err) == 0);
  CHECK(a.breakage_dispersal == DISPERSAL_RAW);
  CHECK(crater_scene_set(&a, "render.color=criticality", &err) == 0);
  CHECK(a.render_color == COLOR_CRITICALITY);
  CHECK(crater_scene_set(&a, "render.camera.azimuth=-90", &err) == 0);
  CHECK(a.render_camera_azimuth == -90);
  CHECK(crater_scene_set(&a, "breakage.measure.height=0.25", &err) == 0);
  CHECK(a.breakage_measure_height == 0.25);
  CHECK(crater_scene_set(&a, "name='quoted name'", &err) == 0);
  CHECK(!strcmp(a.name, "quoted name"));
  CHECK(crater_scene_set(&a, "name=123", &err) == 0); /* text keys take any scalar */
  CHECK(!strcmp(a.name, "123"));
  /* the last of several overrides wins */
  CHECK(crater_scene_set(&a, "gravity=1", &err) == 0);
  CHECK(crater_scene_set(&a, "gravity=2", &err) == 0);
  CHECK(a.gravity == 2);

  /* the command-line helper */
  char *argv[] = {"check", "--set", "gravity=3", "--set=seed=7", "scene.yaml", "--set"};
  int argc = 6;
  const char *assignment = NULL;
  int i = 1;
  CHECK(crater_scene_arg_set(argc, argv, &i, &assignment, &err) == 1);
  CHECK(i == 2 && !strcmp(assignment, "gravity=3"));
  i = 3;
  CHECK(crater_scene_arg_set(argc, argv, &i, &assignment, &err) == 1);
  CHECK(i == 3 && !strcmp(assignment, "seed=7"));
  i = 4;
  CHECK(crater_scene_arg_set(argc, argv, &i, &assignment, &err) == 0);
  i = 5;
  CHECK(crater_scene_arg_set(argc, argv, &i, &assignment, &err) == -1);
  CHECK(err.code == 2);

  const char *sets[] = {"particles.rh=0.8", "tamping.blows=3"};
  CHECK(crater_scene_resolve(&a, DATA "good.yaml", 2, sets, &err) == 0);
  CHECK(a.particles_rh == 0.8 && a.tamping_blows == 3 && a.seed == 42);

  char text[64];
  CHECK(crater_scene_value_text(&a, "breakage.dispersal", text, sizeof text) == 0);
  CHECK(!strcmp(text, "raw"));
  CHECK(crater_scene_value_text(&a, "particles.rh", text, sizeof text) == 0);
  CHECK(!strcmp(text, "0.8"));
  CHECK(crater_scene_value_text(&a, "no.such", text, sizeof text) == -1);
}

/* Writes s, loads the output back into out; returns the load status. */
static int round_trip(const crater_scene *s, crater_scene *out, const char *file) {
  FILE *fp = fopen(file, "w");
  CHECK(fp != NULL);
  if (!fp) return -1;
  CHECK(crater_scene_write_yaml(s, fp) == 0);
  fclose(fp);
  crater_error err = {0};
  int rc = crater_scene_load(out, file, &err);
  if (rc) fprintf(stderr, "round trip of %s: %s\n", file, err.msg);
  return rc;
}

static void test_round_trip(void) {
  crater_error err = {0};
  /* defaults */
  crater_scene_defaults(&a);
  CHECK(round_trip(&a, &b, "rt_defaults.yaml") == 0);
  CHECK(crater_scene_equal(&a, &b));

  /* a loaded file */
  CHECK(crater_scene_load(&a, DATA "good.yaml", &err) == 0);
  CHECK(round_trip(&a, &b, "rt_good.yaml") == 0);
  CHECK(crater_scene_equal(&a, &b));

  /* overrides with awkward numbers and text that needs quoting */
  const char *sets[] = {"particles.kn=0.1", "particles.ks=123456789.123456789",
                        "gravity=9.80665", "container.young=2.0000000000000004e11",
                        "particles.poisson=-0.25", "seed=0", "name='run: \"7\" #x'",
                        "render.show=fragments", "breakage.scatter=true", "output.movie=false",
                        "time.safety=0.30000000000000004"};
  for (size_t i = 0; i < sizeof sets / sizeof sets[0]; i++) {
    int rc = crater_scene_set(&a, sets[i], &err);
    CHECK(rc == 0);
    if (rc) fprintf(stderr, "%s\n", err.msg);
  }
  CHECK(a.particles_ks == 123456789.123456789);
  CHECK(!strcmp(a.name, "run: \"7\" #x"));
  CHECK(round_trip(&a, &b, "rt_overrides.yaml") == 0);
  CHECK(crater_scene_equal(&a, &b));
  CHECK(!strcmp(b.name, a.name));

  /* names that look like other types must stay text */
  const char *names[] = {"true", "1e5", "null", "~", "-x", "a b", "é", "yes", ".inf"};
  for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
    snprintf(a.name, sizeof a.name, "%s", names[i]);
    CHECK(round_trip(&a, &b, "rt_name.yaml") == 0);
    CHECK(!strcmp(b.name, names[i]));
  }

  /* with a packing file: the absolute path survives a move to another folder */
  CHECK(crater_scene_load(&a, DATA "with_packing.yaml", &err) == 0);
  CHECK(crater_mkdir_p("rt_sub/deeper", &err) == 0);
  CHECK(round_trip(&a, &b, "rt_sub/deeper/scene.yaml") == 0);
  CHECK(crater_scene_equal(&a, &b));
  CHECK(!strcmp(a.particles_file, b.particles_file));

  /* equal notices a change in any kind of key */
  crater_scene_defaults(&a);
  crater_scene_defaults(&b);
  CHECK(crater_scene_equal(&a, &b));
  b.hammer_damping = 1e-300;
  CHECK(!crater_scene_equal(&a, &b));
  crater_scene_defaults(&b);
  b.render_show = SHOW_FRAGMENTS;
  CHECK(!crater_scene_equal(&a, &b));
  crater_scene_defaults(&b);
  snprintf(b.name, sizeof b.name, "x");
  CHECK(!crater_scene_equal(&a, &b));
}

static void test_yaml_shape(void) {
  crater_error err = {0};
  CHECK(crater_scene_load(&a, DATA "good.yaml", &err) == 0);
  FILE *fp = fopen("shape.yaml", "w");
  crater_scene_write_yaml(&a, fp);
  fclose(fp);
  fp = fopen("shape.yaml", "r");
  char text[20000];
  size_t n = fread(text, 1, sizeof text - 1, fp);
  text[n] = 0;
  fclose(fp);
  CHECK(text[0] == '#');
  CHECK_STR_CONTAINS(text, "\ncontainer:\n  diameter: 3 ");
  CHECK_STR_CONTAINS(text, "\nbreakage:\n  enabled: false");
  CHECK_STR_CONTAINS(text, "\n  measure:\n    diameter: 0.6 ");
  CHECK_STR_CONTAINS(text, "\n  fractal_dimension: 2.5 ");
  CHECK_STR_CONTAINS(text, "\n  camera:\n    azimuth: -45.5 ");
  CHECK_STR_CONTAINS(text, "\n  file: \"\" ");
  CHECK_STR_CONTAINS(text, "\nname: good-scene ");
  /* each section appears once */
  const char *first = strstr(text, "\nrender:");
  CHECK(first && !strstr(first + 1, "\nrender:"));
  first = strstr(text, "\nbreakage:");
  CHECK(first && !strstr(first + 1, "\nbreakage:"));
}

static void test_markdown(void) {
  FILE *fp = fopen("keys.md", "w");
  crater_scene_write_markdown(fp);
  fclose(fp);
  fp = fopen("keys.md", "r");
  char text[40000];
  size_t n = fread(text, 1, sizeof text - 1, fp);
  text[n] = 0;
  fclose(fp);
  CHECK_STR_CONTAINS(text, "| key | default | unit | range | meaning |\n| --- |");
  CHECK_STR_CONTAINS(text, "| `particles.rh` | 0.5 |  | [1e-06, 1] |");
  CHECK_STR_CONTAINS(text, "| `breakage.dispersal` | bulking |  | bulking, relaxed, raw |");
  CHECK_STR_CONTAINS(text, "| `render.camera.distance` | 6 | m |");
  CHECK_STR_CONTAINS(text, "| `particles.count` | 73318 |  | [1, 100000000] |");
  CHECK_STR_CONTAINS(text, "| `name` | file stem |");
  CHECK_STR_CONTAINS(text, "| `particles.file` | none |");
  CHECK_STR_CONTAINS(text, "| `output.frames` | true |  | true, false |");
  int rows = 0;
  for (char *p = text; (p = strstr(p, "\n| `")); p++) rows++;
  CHECK(rows == 85); /* one row per key of keys.h: 65 of the published table and 20 marked (crater) */
}

/* The bed key names every cached bed (beds/bed-HASH.state): its text is held here, written
 * out by hand from the keys that shape a settled bed, so that a change of keys.h's bed column
 * (a key left out, a place moved) fails here instead of silently orphaning every cached bed.
 * The text is the one sim/run.c wrote before keys.h marked the keys. */
static void test_bed_key(void) {
  static const char *const mono =
      "seed: 1\ngravity: 9.8\ncontainer.diameter: 3.5\ncontainer.height: 3.5\ncontainer.kn: 100000000\n"
      "container.ks: 100000000\ncontainer.friction: 0.5\nparticles.count: 73318\nparticles.file: \"\"\n"
      "particles.radius: 0.04\nparticles.density: 2600\nparticles.kn: 5000000\nparticles.ks: 5000000\n"
      "particles.rh: 0.5\nparticles.friction: 0.5\nparticles.rolling_friction: 0\nparticles.damping: 0.7\n"
      "settle.damping: 0.1\nsettle.ratio: 0.0001\nsettle.max_time: 5\ntime.safety: 0.4\n";
  crater_scene sc;
  crater_scene_defaults(&sc);
  char *key = crater_scene_bed_key(&sc);
  CHECK(strcmp(key, mono) == 0);
  free(key);
  /* what does not shape the bed leaves the key alone; what does changes it */
  sc.particles_young = 1e9;
  sc.tamping_drop_height = 3;
  key = crater_scene_bed_key(&sc);
  CHECK(strcmp(key, mono) == 0);
  free(key);
  sc.settle_damping = 0.2;
  key = crater_scene_bed_key(&sc);
  CHECK_STR_CONTAINS(key, "\nsettle.damping: 0.2\nsettle.ratio: 0.0001\n");
  free(key);
  /* a graded bed adds its grading after particles.radius */
  crater_scene_defaults(&sc);
  sc.particles_psd = PSD_UNIFORM;
  key = crater_scene_bed_key(&sc);
  CHECK_STR_CONTAINS(key, "\nparticles.radius: 0.04\nparticles.psd: uniform\nparticles.radius_min: 0\nparticles.density: 2600\n");
  CHECK(strlen(key) == strlen(mono) + strlen("particles.psd: uniform\nparticles.radius_min: 0\n"));
  free(key);
}

int main(void) {
  test_defaults_match_spec();
  test_empty_file();
  test_load_nested();
  test_name_from_stem();
  test_single_quoted();
  test_packing_path();
  test_overrides();
  test_round_trip();
  test_yaml_shape();
  test_markdown();
  test_bed_key();
  return check_exit("test_scene");
}
