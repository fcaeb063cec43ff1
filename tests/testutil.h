/*
 * testutil.h: what every CMocka test here shares: the includes CMocka
 * needs, comparisons with stated tolerances that print got and expected,
 * and where the test data lives.
 */
#ifndef RECTCAL_TESTUTIL_H
#define RECTCAL_TESTUTIL_H

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

/* Tests run from the repository root (make check); RECTCAL_TESTDATA overrides. */
static inline const char *testdata_dir(void)
{
    const char *d = getenv("RECTCAL_TESTDATA");
    return d ? d : "tests/data";
}

/* A fresh scratch directory /tmp/rectcal-TAG-XXXXXX in buf; 0, or -1 when
 * it cannot be made. tu_remove_tree removes it and all below it; 0 on
 * success. */
static inline int tu_make_tmpdir(char *buf, size_t size, const char *tag)
{
    snprintf(buf, size, "/tmp/rectcal-%s-XXXXXX", tag);
    return mkdtemp(buf) ? 0 : -1;
}

static inline int tu_remove_tree(const char *dir)
{
    char cmd[192];
    snprintf(cmd, sizeof(cmd), "rm -rf '%s'", dir);
    return system(cmd) == 0 ? 0 : -1;
}

/* Whether a line of the file at path (a log the test captured) contains
 * text; each such line is printed, so a failing test shows what it saw. */
static inline int tu_file_has(const char *path, const char *text)
{
    char line[512];
    int found = 0;
    FILE *f = fopen(path, "r");
    if (!f) {
        printf("  cannot read %s\n", path);
        return 0;
    }
    while (fgets(line, sizeof(line), f))
        if (strstr(line, text)) {
            found = 1;
            printf("  log: %s", line);
        }
    fclose(f);
    return found;
}

/* |got - expected| <= tol, else fail with both values and the name. */
#define assert_near(got, expected, tol, what)                                          \
    do {                                                                               \
        double g_ = (got), e_ = (expected), t_ = (tol);                                \
        if (!(fabs(g_ - e_) <= t_))                                                    \
            fail_msg("%s: got %.17g, expected %.17g (|diff| %.3g > tol %.3g)", (what), g_, \
                     e_, fabs(g_ - e_), t_);                                            \
    } while (0)

/* Relative: |got - expected| <= tol * |expected|. */
#define assert_rel(got, expected, tol, what)                                           \
    do {                                                                               \
        double g_ = (got), e_ = (expected), t_ = (tol);                                \
        if (!(fabs(g_ - e_) <= t_ * fabs(e_)))                                         \
            fail_msg("%s: got %.17g, expected %.17g (rel %.3g > tol %.3g)", (what), g_, e_, \
                     fabs(g_ - e_) / fabs(e_), t_);                                     \
    } while (0)

#define assert_status(got, expected)                                                   \
    do {                                                                               \
        rectcal_status_t g_ = (got), e_ = (expected);                                  \
        if (g_ != e_)                                                                  \
            fail_msg("status: got %s, expected %s", rectcal_status_name(g_),             \
                     rectcal_status_name(e_));                                         \
    } while (0)

#endif /* RECTCAL_TESTUTIL_H */
