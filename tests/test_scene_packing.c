/* particles.file CSV packings: the two header forms, trailing blank lines, and each kind of
 * malformed file with its exact message (file, line, column). */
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

static void test_bad(void) {
  expect_error("bad_z.csv",
               "x,y,z,r\n0,0,1,0.1\n0,0,2,0.1\n0,0,3,0.1\n0,0,4,0.1\n0,0,5,0.1\n0,0,6,0.1\n"
               "0,0,7,0.1\n0,0,8,0.1\n0,0,9,0.1\n0,0,10,0.1\n0,0,abc,0.1\n",
               "bad_z.csv:12: column z: expected a number, got \"abc\"");
  expect_error("bad_header.csv", "x,y,r\n0,0,1\n",
               "bad_header.csv:1: header must be x,y,z,r or x,y,z,r,vx,vy,vz,wx,wy,wz, got \"x,y,r\"");
  expect_error("bad_header6.csv", "x,y,z,r,vx,vy\n0,0,1,1,0,0\n",
               "bad_header6.csv:1: header must be x,y,z,r or x,y,z,r,vx,vy,vz,wx,wy,wz, got "
               "\"x,y,z,r,vx,vy\"");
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
  test_bad();
  test_scene_with_bad_packing();
  return check_exit("test_scene_packing");
}
