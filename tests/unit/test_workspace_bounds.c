/*
 * test_workspace_bounds.c: the workspace a firmware sizes at compile time.
 *
 * RECTCAL_CALIB_SIZE_BOUND(views) (calib.h) and
 * RECTCAL_DETECTOR_SIZE_BOUND(width, height) (detect.h) are integer
 * constant expressions (this file sizes static arrays with them, so it
 * would not compile otherwise) that are never below the exact size
 * queries and less than BOUND_SLACK bytes above them: every view count,
 * and every frame width from 1 to 2100 against heights around the working
 * side (800), the point cap (1024) and up to 32767, both ways round. Here
 * on the host's LP64 ABI; tests/firmware/fw_test.c checks the same on the
 * 32-bit Cortex-M7 and M4 (make cross-check). Memory at any alignment
 * takes the exact size, one byte less is refused (NULL). And the result
 * struct is the size calib.h tells firmware to keep off a small stack.
 */
#include "testutil.h"

#include "rectcal.h"

#define BOUND_SLACK 2048 /* bytes: the bound's room over the query, on any ABI */

/* The example firmware's arena: 640 x 480 frames, three views. */
static unsigned char arena[RECTCAL_DETECTOR_SIZE_BOUND(640, 480) + RECTCAL_CALIB_SIZE_BOUND(3)];
/* A constant expression in a case label too (C99 6.8.4.2). */
static int is_bound_of_one_view(size_t n)
{
    switch (n) {
    case RECTCAL_CALIB_SIZE_BOUND(1):
        return 1;
    default:
        return 0;
    }
}

static void calib_bound_covers_every_view_count(void **state)
{
    size_t most = 0, least = (size_t)-1;
    int v;
    (void)state;
    assert_true(is_bound_of_one_view(RECTCAL_CALIB_SIZE_BOUND(1)));
    for (v = 1; v <= RECTCAL_MAX_VIEWS; v++) {
        size_t exact = rectcal_calib_size(v, 2), bound = RECTCAL_CALIB_SIZE_BOUND(v);
        if (exact == 0 || bound < exact || bound - exact >= BOUND_SLACK)
            fail_msg("%d views: bound %zu, query %zu (allowed 0..%d over)", v, bound, exact,
                     BOUND_SLACK - 1);
        /* the points do not enter it */
        assert_int_equal(rectcal_calib_size(v, RECTCAL_DETECT_MAX_POINTS_PER_SIDE), exact);
        if (bound - exact > most)
            most = bound - exact;
        if (bound - exact < least)
            least = bound - exact;
    }
    printf("RECTCAL_CALIB_SIZE_BOUND over the query: %zu..%zu bytes (tolerance < %d)\n", least,
           most, BOUND_SLACK);
}

static int detector_bound_ok(int w, int h, size_t *least, size_t *most)
{
    size_t exact = rectcal_detector_size(w, h), bound = RECTCAL_DETECTOR_SIZE_BOUND(w, h);
    if (exact == 0 || bound < exact || bound - exact >= BOUND_SLACK) {
        print_error("%d x %d: bound %zu, query %zu (allowed 0..%d over)\n", w, h, bound, exact,
                    BOUND_SLACK - 1);
        return 0;
    }
    if (bound - exact > *most)
        *most = bound - exact;
    if (bound - exact < *least)
        *least = bound - exact;
    return 1;
}

static void detector_bound_covers_frames_up_to_32767(void **state)
{
    static const int heights[] = {1,    2,    3,    15,   16,   17,   31,   32,   100,
                                  144,  240,  360,  480,  720,  798,  799,  800,  801,
                                  802,  1023, 1024, 1025, 1080, 1599, 1600, 1601, 1602,
                                  2048, 4095, 4096, 8191, 16384, 32766, 32767};
    size_t most = 0, least = (size_t)-1, i;
    int w, bad = 0;
    (void)state;
    for (w = 1; w <= 2100 && bad < 10; w++)
        for (i = 0; i < sizeof(heights) / sizeof(heights[0]); i++) {
            bad += !detector_bound_ok(w, heights[i], &least, &most);
            bad += !detector_bound_ok(heights[i], w, &least, &most);
        }
    for (i = 0; i < sizeof(heights) / sizeof(heights[0]); i++)
        bad += !detector_bound_ok(32767, heights[i], &least, &most);
    printf("RECTCAL_DETECTOR_SIZE_BOUND over the query: %zu..%zu bytes (tolerance < %d)\n", least,
           most, BOUND_SLACK);
    assert_int_equal(bad, 0);
}

/* calib.h: the result is about 8.5 kB, too big for a small task stack. */
static void result_is_about_eight_and_a_half_kilobytes(void **state)
{
    (void)state;
    printf("sizeof(rectcal_result_t) = %zu bytes (calib.h: 8-9 kB)\n", sizeof(rectcal_result_t));
    assert_true(sizeof(rectcal_result_t) >= 8000 && sizeof(rectcal_result_t) <= 9000);
}

/* The arena as the example firmware splits it, at every misalignment: the
 * exact sizes are taken, one byte less is refused. */
static void bound_sized_arena_takes_both_engines_at_any_alignment(void **state)
{
    size_t dn = rectcal_detector_size(640, 480), cn = rectcal_calib_size(3, 1024);
    unsigned off;
    (void)state;
    assert_true(dn > 0 && cn > 0);
    assert_true(dn + cn + 15 <= sizeof(arena));
    printf("RECTCAL_DETECTOR_SIZE_BOUND(640, 480) + RECTCAL_CALIB_SIZE_BOUND(3) = %zu bytes"
           " (queries: %zu + %zu)\n", sizeof(arena), dn, cn);
    for (off = 0; off < 16; off++) {
        unsigned char *m = arena + off;
        assert_null(rectcal_detector_init(m, dn - 1, 640, 480));
        assert_null(rectcal_calib_init(m + dn, cn - 1, 3, 1024));
        assert_non_null(rectcal_detector_init(m, dn, 640, 480));
        assert_non_null(rectcal_calib_init(m + dn, cn, 3, 1024));
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(calib_bound_covers_every_view_count),
        cmocka_unit_test(detector_bound_covers_frames_up_to_32767),
        cmocka_unit_test(bound_sized_arena_takes_both_engines_at_any_alignment),
        cmocka_unit_test(result_is_about_eight_and_a_half_kilobytes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
