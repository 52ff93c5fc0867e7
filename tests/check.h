/* A minimal test harness: CHECK macros count failures, print where they happened, and
 * check_exit() turns the count into the exit status ctest reads (a test with no check fails). */
#ifndef CRATER_TEST_CHECK_H
#define CRATER_TEST_CHECK_H

#include <math.h>
#include <stdio.h>
#include <string.h>

static int check_failures = 0;
static int check_count = 0;

#define CHECK(cond)                                                                   \
  do {                                                                                \
    check_count++;                                                                    \
    if (!(cond)) {                                                                    \
      check_failures++;                                                               \
      fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond);        \
    }                                                                                 \
  } while (0)

/* |a - b| <= tol */
#define CHECK_NEAR(a, b, tol)                                                         \
  do {                                                                                \
    double a_ = (a), b_ = (b), t_ = (tol);                                            \
    check_count++;                                                                    \
    if (!(fabs(a_ - b_) <= t_)) {                                                     \
      check_failures++;                                                               \
      fprintf(stderr, "%s:%d: CHECK_NEAR failed: %s = %.10g, %s = %.10g, tol %.3g\n", \
              __FILE__, __LINE__, #a, a_, #b, b_, t_);                                \
    }                                                                                 \
  } while (0)

/* |a - b| <= rel * |b| */
#define CHECK_REL(a, b, rel)                                                          \
  do {                                                                                \
    double a_ = (a), b_ = (b), r_ = (rel);                                            \
    check_count++;                                                                    \
    if (!(fabs(a_ - b_) <= r_ * fabs(b_))) {                                          \
      check_failures++;                                                               \
      fprintf(stderr, "%s:%d: CHECK_REL failed: %s = %.10g, %s = %.10g, rel %.3g\n",  \
              __FILE__, __LINE__, #a, a_, #b, b_, r_);                                \
    }                                                                                 \
  } while (0)

#define CHECK_STR_CONTAINS(haystack, needle)                                          \
  do {                                                                                \
    const char *h_ = (haystack), *n_ = (needle);                                      \
    check_count++;                                                                    \
    if (!h_ || !strstr(h_, n_)) {                                                     \
      check_failures++;                                                               \
      fprintf(stderr, "%s:%d: expected \"%s\" in \"%s\"\n", __FILE__, __LINE__, n_,   \
              h_ ? h_ : "(null)");                                                    \
    }                                                                                 \
  } while (0)

/* A test that ran no check tested nothing: it fails. */
static inline int check_exit(const char *name) {
  printf("%s: %d checks, %d failed\n", name, check_count, check_failures);
  if (check_count == 0) {
    fprintf(stderr, "%s: no check ran\n", name);
    return 1;
  }
  return check_failures ? 1 : 0;
}

#endif
