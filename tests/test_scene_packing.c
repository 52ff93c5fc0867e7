/* particles.file CSV packings: headers naming their columns in any order, trailing blank
 * lines, each kind of malformed file with its exact message (file, line, column), and the
 * sense checks against the container (radii, positions, overlaps). */
#define _POSIX_C_SOURCE 200809L
#include <string.h>

#include "check.h"
#include "scene/scene.h"

#define DATA CRATER_TEST_DATA "/scenes/"

static void write_file(const char *path, const char *text) {
  FILE *fp = fopen(path, "w");
  fputs(text, fp);
  fclose(fp);
}

static void expect_error(const char *file, const char *text, const char *expect) {
  crater_packing p;
  crater_error err = {0};
  if (text) write_file(file, text);
  int rc = crater_packing_read_csv(&p, file, &err);
  CHECK(rc == -1);
  CHECK(err.code == 2);
  check_count++;
  if (strcmp(err.msg, expect) != 0) {
    check_failures++;
    fprintf(stderr, "%s:\n  expected: %s\n  got:      %s\n", file, expect, rc ? err.msg : "(no error)");
  }
  if (rc == 0) crater_packing_free(&p);
}

static void test_good(void) {
  crater_packing p;
  crater_error err = {0};
  int rc = crater_packing_read_csv(&p, DATA "packing.csv", &err);
  CHECK(rc == 0);
  if (rc) fprintf(stderr, "%s\n", err.msg);
  CHECK(p.count == 4);
  CHECK(p.x[1] == 0.1 && p.y[1] == 0 && p.z[1] == 0.04 && p.r[1] == 0.04);
  CHECK(p.x[2] == -0.1 && p.y[2] == 0.05 && p.r[2] == 0.035);
  CHECK(p.z[3] == 1.5e-1 && p.r[3] == 4e-2);
  for (int i = 0; i < 4 * 6; i++) CHECK(p.v[i] == 0); /* no velocity columns: at rest */
  crater_packing_free(&p);
  CHECK(p.count == 0 && p.x == NULL);

  rc = crater_packing_read_csv(&p, DATA "packing_v.csv", &err);
  CHECK(rc == 0);
  if (rc) fprintf(stderr, "%s\n", err.msg);
  CHECK(p.count == 2);
  for (int k = 0; k < 6; k++) CHECK(p.v[k] == k + 1);
  CHECK(p.v[6 + 2] == -1.5 && p.v[6 + 5] == 0.25);
  crater_packing_free(&p);

  /* Windows line ends and several trailing blank lines */
  write_file("crlf.csv", "x,y,z,r\r\n1,2,3,0.5\r\n\r\n\n  \n");
  rc = crater_packing_read_csv(&p, "crlf.csv", &err);
  CHECK(rc == 0);
  CHECK(p.count == 1 && p.r[0] == 0.5);
  if (rc == 0) crater_packing_free(&p);
}

/* Columns in any order, and each optional group alone. */
static void test_any_order(void) {
  crater_packing p;
  crater_error err = {0};
  write_file("reordered.csv", "r, z ,y,x\n0.5,3,2,1\n0.25,-3,-2,-1\n");
  int rc = crater_packing_read_csv(&p, "reordered.csv", &err);
  CHECK(rc == 0);
  if (rc) fprintf(stderr, "%s\n", err.msg);
  else {
    CHECK(p.count == 2);
    CHECK(p.x[0] == 1 && p.y[0] == 2 && p.z[0] == 3 && p.r[0] == 0.5);
    CHECK(p.x[1] == -1 && p.y[1] == -2 && p.z[1] == -3 && p.r[1] == 0.25);
    for (int i = 0; i < 12; i++) CHECK(p.v[i] == 0);
    crater_packing_free(&p);
  }
  /* velocities without spins: the spins are 0 */
  write_file("velocities.csv", "x,y,z,r,vx,vy,vz\n0,0,1,0.1,4,5,6\n");
  rc = crater_packing_read_csv(&p, "velocities.csv", &err);
  CHECK(rc == 0);
  if (rc == 0) {
    CHECK(p.v[0] == 4 && p.v[1] == 5 && p.v[2] == 6);
    CHECK(p.v[3] == 0 && p.v[4] == 0 && p.v[5] == 0);
    crater_packing_free(&p);
  }
  /* spins alone, first and in their own order: the velocities are 0 */
  write_file("spins.csv", "wz,wx,wy,x,y,z,r\n9,7,8,0,0,1,0.1\n");
  rc = crater_packing_read_csv(&p, "spins.csv", &err);
  CHECK(rc == 0);
  if (rc == 0) {
    CHECK(p.v[0] == 0 && p.v[1] == 0 && p.v[2] == 0);
    CHECK(p.v[3] == 7 && p.v[4] == 8 && p.v[5] == 9);
    crater_packing_free(&p);
  }
}

/* Writes text as a packing, reads it and checks it against the default container
 * (diameter 3.5 m, height 3.5 m); expect NULL means it must pass. */
static void expect_sense(const char *file, const char *text, const char *expect) {
  static crater_scene scene;
  crater_scene_defaults(&scene);
  crater_packing p;
  crater_error err = {0};
  write_file(file, text);
  int rc = crater_packing_read_csv(&p, file, &err);
  CHECK(rc == 0);
  if (rc) {
    fprintf(stderr, "%s\n", err.msg);
    return;
  }
  rc = crater_packing_check(&p, &scene, file, &err);
  crater_packing_free(&p);
  check_count++;
  if (!expect) {
    if (rc != 0) check_failures++, fprintf(stderr, "%s: expected no error, got %s\n", file, err.msg);
    return;
  }
  CHECK(err.code == 2);
  if (rc != -1 || strcmp(err.msg, expect) != 0) {
    check_failures++;
    fprintf(stderr, "%s:\n  expected: %s\n  got:      %s\n", file, expect, rc ? err.msg : "(no error)");
  }
}

static void test_sense(void) {
  /* radius range: 1e-5 * 3.5 m = 3.5e-5 m up to half of 3.5 m */
  expect_sense("tiny_radius.csv", "x,y,z,r\n0,0,1,0.04\n0.5,0,1,1e-300\n",
               "tiny_radius.csv:3: column r: radius 1e-300 m is outside [3.5e-05, 1.75) m (at least "
               "1e-05 container diameters; the grain must fit in the container)");
  expect_sense("huge_radius.csv", "x,y,z,r\n0,0,1,1e6\n",
               "huge_radius.csv:2: column r: radius 1000000 m is outside [3.5e-05, 1.75) m (at least "
               "1e-05 container diameters; the grain must fit in the container)");
  /* positions: the wall at radius 1.75 m, the platen at z = 0 */
  expect_sense("far_away.csv", "x,y,z,r\n0,0,1,0.04\n1e300,0,1,0.04\n",
               "far_away.csv:3: grain 1 at x = 1e+300, y = 0 lies outside the container wall "
               "(container.diameter 3.5)");
  expect_sense("through_wall.csv", "x,y,z,r\n1.25,1.25,1,0.04\n",
               "through_wall.csv:2: grain 0 at x = 1.25, y = 1.25 lies outside the container wall "
               "(container.diameter 3.5)"); /* hypot(1.25, 1.25) = 1.768 > 1.75 */
  expect_sense("below_platen.csv", "x,y,z,r\n0,0,0.01,0.04\n",
               "below_platen.csv:2: grain 0 at z = 0.01 lies below the platen (z = 0)");
  expect_sense("sky_high.csv", "x,y,z,r\n0,0,35.1,0.04\n",
               "sky_high.csv:2: grain 0 at z = 35.1 is more than 10 container heights above the "
               "platen (container.height 3.5)");
  /* touching the wall and the platen within 5 % of a radius is accepted (a settled bed) */
  expect_sense("touching.csv", "x,y,z,r\n1.711,0,0.039,0.04\n0,0,34,0.04\n", NULL);
  /* overlaps: two grains at one place overlap by a whole diameter, 200.0 % of the radius */
  expect_sense("same_place.csv", "x,y,z,r\n0,0,1,0.04\n0.5,0,1,0.04\n0,0,1,0.04\n",
               "same_place.csv:4: grains 0 and 2 (lines 2 and 4) overlap by 0.08 m, 200.0 % of the "
               "smaller radius (at most 5 % is accepted)");
  /* 4 % of 0.04 m (centres 0.0784 m apart) passes, 6 % (0.0776 m) does not */
  expect_sense("overlap_4pc.csv", "x,y,z,r\n0,0,1,0.04\n0.0784,0,1,0.04\n", NULL);
  expect_sense("overlap_6pc.csv", "x,y,z,r\n0,0,1,0.04\n0,0.0776,1,0.04\n",
               "overlap_6pc.csv:3: grains 0 and 1 (lines 2 and 3) overlap by 0.0024 m, 6.0 % of the "
               "smaller radius (at most 5 % is accepted)");
  /* the first pair is the one whose later grain comes first: 2 overlaps 1 (by 0.01 m of a
   * 0.02 m radius), 3 overlaps 0 */
  expect_sense("first_pair.csv",
               "x,y,z,r\n-1,0,1,0.04\n1,0,1,0.04\n1.05,0,1,0.02\n-1,0,1.05,0.04\n",
               "first_pair.csv:4: grains 1 and 2 (lines 3 and 4) overlap by 0.01 m, 50.0 % of the "
               "smaller radius (at most 5 % is accepted)");
  /* grains of very different sizes: the small one inside the large one, 0.51 - sqrt(0.03) */
  expect_sense("nested.csv", "x,y,z,r\n0,0,1,0.5\n0.1,0.1,1.1,0.01\n",
               "nested.csv:3: grains 0 and 1 (lines 2 and 3) overlap by 0.3368 m, 3367.9 % of the "
               "smaller radius (at most 5 % is accepted)");
  /* the shipped test packing is sound */
  expect_sense("good_copy.csv", "x,y,z,r\n0,0,0.04,0.04\n0.1,0,0.04,0.04\n-0.1,0.05,0.05,0.035\n"
               "0.0,-0.1,1.5e-1,4e-2\n", NULL);
}

static void test_bad(void) {
  expect_error("bad_z.csv",
               "x,y,z,r\n0,0,1,0.1\n0,0,2,0.1\n0,0,3,0.1\n0,0,4,0.1\n0,0,5,0.1\n0,0,6,0.1\n"
               "0,0,7,0.1\n0,0,8,0.1\n0,0,9,0.1\n0,0,10,0.1\n0,0,abc,0.1\n",
               "bad_z.csv:12: column z: expected a number, got \"abc\"");
  expect_error("bad_header.csv", "x,y,r\n0,0,1\n",
               "bad_header.csv:1: header has no column z (x,y,z,r are required)");
  expect_error("bad_header6.csv", "x,y,z,r,vx,vy\n0,0,1,1,0,0\n",
               "bad_header6.csv:1: header has no column vz: give vx,vy,vz together or none of them");
  expect_error("bad_spin_group.csv", "wz,x,y,z,r\n0,0,0,1,1\n",
               "bad_spin_group.csv:1: header has no column wx: give wx,wy,wz together or none of them");
  expect_error("bad_unknown_column.csv", "x,y,z,radius\n0,0,1,1\n",
               "bad_unknown_column.csv:1: column 4: unknown column \"radius\" (known: "
               "x,y,z,r,vx,vy,vz,wx,wy,wz)");
  expect_error("bad_empty_name.csv", "x,,y,z,r\n0,0,0,1,1\n",
               "bad_empty_name.csv:1: column 2: unknown column \"\" (known: x,y,z,r,vx,vy,vz,wx,wy,wz)");
  expect_error("bad_repeated.csv", "x,y,z,r,x\n0,0,1,1,0\n",
               "bad_repeated.csv:1: column 5: \"x\" repeated (first given as column 1)");
  expect_error("bad_header_empty.csv", "\n0,0,1,1\n",
               "bad_header_empty.csv:1: header must name the columns x,y,z,r (and optionally "
               "vx,vy,vz and wx,wy,wz), got an empty line");
  expect_error("bad_header_long.csv", "x,y,z,r,vx,vy,vz,wx,wy,wz,t\n",
               "bad_header_long.csv:1: more than 10 columns in the header (x,y,z,r,vx,vy,vz,wx,wy,wz)");
  /* the radius column is named by the header wherever it stands */
  expect_error("bad_radius_first.csv", "r,x,y,z\n-1,0,0,1\n",
               "bad_radius_first.csv:2: column r: radius must be positive, got -1");
  expect_error("bad_column_named.csv", "z,r,x,y\n1,0.1,0,zero\n",
               "bad_column_named.csv:2: column y: expected a number, got \"zero\"");
  /* not a regular file: a device would be read until memory ran out, a folder is no CSV */
  expect_error("/dev/zero", NULL, "/dev/zero: not a regular file (a packing is a CSV file)");
  expect_error(".", NULL, ".: not a regular file (a packing is a CSV file)");
  FILE *fp = fopen("bad_nul.csv", "wb");
  CHECK(fp != NULL);
  if (fp) {
    fwrite("x,y,z,r\n0,0\0,1,1\n", 1, 18, fp);
    fclose(fp);
  }
  expect_error("bad_nul.csv", NULL, "bad_nul.csv:2: NUL byte (a packing is text)");
  expect_error("bad_columns.csv", "x,y,z,r\n0,0,1,0.1\n0,0,1\n",
               "bad_columns.csv:3: expected 4 columns, got 3");
  expect_error("bad_columns_many.csv", "x,y,z,r\n0,0,1,0.1,5\n",
               "bad_columns_many.csv:2: expected 4 columns, got 5");
  expect_error("bad_radius.csv", "x,y,z,r\n0,0,1,0.1\n0,0,1,-0.1\n",
               "bad_radius.csv:3: column r: radius must be positive, got -0.1");
  expect_error("bad_zero_radius.csv", "x,y,z,r\n0,0,1,0\n",
               "bad_zero_radius.csv:2: column r: radius must be positive, got 0");
  expect_error("bad_vz.csv", "x,y,z,r,vx,vy,vz,wx,wy,wz\n0,0,1,0.1,0,0,fast,0,0,0\n",
               "bad_vz.csv:2: column vz: expected a number, got \"fast\"");
  expect_error("bad_empty_field.csv", "x,y,z,r\n0,,1,0.1\n",
               "bad_empty_field.csv:2: column y: expected a number, got nothing");
  expect_error("bad_nan.csv", "x,y,z,r\nnan,0,1,0.1\n",
               "bad_nan.csv:2: column x: expected a number, got \"nan\"");
  expect_error("bad_blank.csv", "x,y,z,r\n0,0,1,0.1\n\n0,0,2,0.1\n",
               "bad_blank.csv:3: blank line inside the data (blank lines may only end the file)");
  expect_error("bad_empty.csv", "", "bad_empty.csv:1: empty file, expected the header x,y,z,r");
  expect_error("bad_only_header.csv", "x,y,z,r\n", "bad_only_header.csv:2: no particles after the header");
  expect_error("bad_comment.csv", "x,y,z,r\n# a comment\n",
               "bad_comment.csv:2: expected 4 columns, got 1");
  expect_error("/no/such/packing.csv", NULL, "/no/such/packing.csv: cannot read: No such file or directory");
}

/* A scene whose packing is malformed fails validation with the CSV's own message. */
static void test_scene_with_bad_packing(void) {
  static crater_scene scene;
  crater_error err = {0};
  write_file("bad_rows.csv", "x,y,z,r\n0,0,1,0.1\n0,0,oops,0.1\n");
  write_file("scene_bad_rows.yaml", "particles:\n  file: bad_rows.csv\n");
  CHECK(crater_scene_load(&scene, "scene_bad_rows.yaml", &err) == 0);
  CHECK(crater_scene_validate(&scene, &err) == -1);
  CHECK(err.code == 2);
  CHECK_STR_CONTAINS(err.msg, "/bad_rows.csv:3: column z: expected a number, got \"oops\"");
}

int main(void) {
  test_good();
  test_any_order();
  test_bad();
  test_sense();
  test_scene_with_bad_packing();
  return check_exit("test_scene_packing");
}
