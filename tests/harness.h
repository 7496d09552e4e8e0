/* tests/harness.h - the small test harness every test file uses.
 *
 * A test file defines its cases with TEST(name) and lists them in main() with
 * RUN(name); TEST_MAIN_END() prints "N passed, M failed" for the file and
 * returns non-zero on any failure. tests/run.sh sums the files' lines into the
 * suite's closing line. A case fails when any CHECK inside it fails; the first
 * failing checks print file:line and the values involved. */
#ifndef TESTS_HARNESS_H
#define TESTS_HARNESS_H

#include <math.h>
#include <stdio.h>
#include <string.h>

static int th_passed, th_failed, th_case_failures;
static const char *th_case_name = "";

#define TEST(name) static void name(void)

#define RUN(name)                                                        \
    do {                                                                 \
        th_case_failures = 0;                                            \
        th_case_name = #name;                                            \
        name();                                                          \
        if (th_case_failures == 0) {                                     \
            th_passed++;                                                 \
            printf("  ok    %s\n", #name);                               \
        } else {                                                         \
            th_failed++;                                                 \
            printf("  FAIL  %s\n", #name);                               \
        }                                                                \
        fflush(stdout);                                                  \
    } while (0)

#define TH_FAIL_AT(...)                                                  \
    do {                                                                 \
        th_case_failures++;                                              \
        if (th_case_failures <= 5) {                                     \
            printf("    %s:%d: %s: ", __FILE__, __LINE__, th_case_name); \
            printf(__VA_ARGS__);                                         \
            printf("\n");                                                \
        }                                                                \
    } while (0)

/* CHECK(cond, fmt, ...): fails the case when cond is false. */
#define CHECK(cond, ...)                                                 \
    do {                                                                 \
        if (!(cond)) TH_FAIL_AT("CHECK(" #cond ") " __VA_ARGS__);        \
    } while (0)

/* CHECK_NEAR(a, b, tol): |a-b| <= tol, NaN always fails. */
#define CHECK_NEAR(a, b, tol)                                            \
    do {                                                                 \
        double th_a = (double)(a), th_b = (double)(b), th_t = (double)(tol); \
        if (!(fabs(th_a - th_b) <= th_t))                                \
            TH_FAIL_AT("%s = %.17g vs %s = %.17g (|d| = %.3g > %.3g)",   \
                       #a, th_a, #b, th_b, fabs(th_a - th_b), th_t);     \
    } while (0)

/* CHECK_REL(a, b, rel): |a-b| <= rel * max(|a|,|b|, tiny). */
#define CHECK_REL(a, b, rel)                                             \
    do {                                                                 \
        double th_a = (double)(a), th_b = (double)(b), th_r = (double)(rel); \
        double th_s = fmax(fmax(fabs(th_a), fabs(th_b)), 1e-300);        \
        if (!(fabs(th_a - th_b) <= th_r * th_s))                         \
            TH_FAIL_AT("%s = %.17g vs %s = %.17g (rel %.3g > %.3g)",     \
                       #a, th_a, #b, th_b, fabs(th_a - th_b) / th_s, th_r); \
    } while (0)

#define TEST_MAIN_END()                                                  \
    do {                                                                 \
        printf("%d passed, %d failed\n", th_passed, th_failed);          \
        return th_failed ? 1 : 0;                                        \
    } while (0)

#endif
