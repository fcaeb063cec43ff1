/*
 * test_undistort.c: undistorting a frame rendered through the paper's
 * distortion gives back the ideal picture (tools/common/undistort.h).
 *
 * The scene is a smooth pattern defined in ideal pixels,
 *   I(u, v) = 128 + 100 sin(2 pi u / 40) cos(2 pi v / 30),
 * rendered distorted (each distorted pixel shows I at its ideal position,
 * by the paper's correction) and undistorted again. Bilinear reading costs
 * at most (h^2 / 8) |I''| = (1/8) 100 (2 pi / 30)^2 = 0.55 gray levels per
 * axis, rounding 0.5 twice: a largest error of 3 levels and an rms of 1.
 * Without the remap the error is tens of levels (checked too, so the test
 * can fail).
 */
#include "testutil.h"

#include <string.h>

#include "undistort.h"

#define PI 3.14159265358979323846

static double pattern(double u, double v)
{
    return 128.0 + 100.0 * sin(2.0 * PI * u / 40.0) * cos(2.0 * PI * v / 30.0);
}

static void undistort_recovers_the_ideal_picture(void **state)
{
    const rectcal_camera_t cam = {600.0, 600.0, 450.0, 320.0};
    const rectcal_distortion_t dist = {2, {0.25, 0.04}}; /* the paper's lens */
    image_t in, out;
    long outside, n = 0;
    double worst = 0.0, sum = 0.0, sum_raw = 0.0;
    int x, y;
    (void)state;
    assert_int_equal(image_alloc(&in, 800, 600, 1), IMAGE_OK);
    for (y = 0; y < 600; y++)
        for (x = 0; x < 800; x++) {
            double u, v;
            rectcal_correct(&u, &v, &cam, &dist, x, y);
            in.data[(size_t)y * in.stride + x] = (uint8_t)(pattern(u, v) + 0.5);
        }
    assert_int_equal(undistort_gray(&out, &outside, &in, &cam, &dist, 0), IMAGE_OK);
    assert_int_equal(out.width, 800);
    assert_int_equal(out.height, 600);
    for (y = 0; y < 600; y++)
        for (x = 0; x < 800; x++) {
            double ud, vd, e, raw;
            /* only pixels whose source is inside the frame, with a margin
             * of one pixel for the border clamp */
            if (rectcal_distort(&ud, &vd, &cam, &dist, x, y, RECTCAL_INVERSE_NEWTON) != RECTCAL_OK ||
                ud < 1 || vd < 1 || ud > 798 || vd > 598)
                continue;
            e = fabs(out.data[(size_t)y * out.stride + x] - pattern(x, y));
            raw = in.data[(size_t)y * in.stride + x] - pattern(x, y);
            if (e > worst)
                worst = e;
            sum += e * e;
            sum_raw += raw * raw;
            n++;
        }
    printf("undistorted vs ideal: max %.2f, rms %.3f gray levels over %ld px (%ld px without "
           "source); not undistorted: rms %.1f\n",
           worst, sqrt(sum / n), n, outside, sqrt(sum_raw / n));
    assert_true(n > 400000);
    assert_true(worst <= 3.0);
    assert_true(sqrt(sum / n) <= 1.0);
    assert_true(sqrt(sum_raw / n) > 20.0);
    /* barrel (k1 > 0): the output is the middle of the field, every
     * output pixel has a source */
    assert_int_equal(outside, 0);
    image_free(&in);
    image_free(&out);
}

/* Pincushion (k1 < 0): the corners of the output have no source and get
 * the fill; the middle does. */
static void pincushion_corners_get_the_fill(void **state)
{
    const rectcal_camera_t cam = {600.0, 600.0, 399.5, 299.5};
    const rectcal_distortion_t dist = {1, {-0.1, 0.0}};
    image_t in, out;
    long outside;
    (void)state;
    assert_int_equal(image_alloc(&in, 800, 600, 1), IMAGE_OK);
    memset(in.data, 200, (size_t)800 * 600);
    assert_int_equal(undistort_gray(&out, &outside, &in, &cam, &dist, 17), IMAGE_OK);
    printf("pincushion k1 = -0.1: %ld px without source\n", outside);
    assert_true(outside > 0);
    assert_int_equal(out.data[0], 17);
    assert_int_equal(out.data[(size_t)599 * out.stride + 799], 17);
    assert_int_equal(out.data[(size_t)300 * out.stride + 400], 200);
    image_free(&in);
    image_free(&out);
}

static void no_distortion_is_the_identity(void **state)
{
    const rectcal_camera_t cam = {500.0, 500.0, 31.5, 23.5};
    image_t in, out;
    long outside;
    size_t i;
    (void)state;
    assert_int_equal(image_alloc(&in, 64, 48, 1), IMAGE_OK);
    for (i = 0; i < (size_t)64 * 48; i++)
        in.data[i] = (uint8_t)(i * 7);
    assert_int_equal(undistort_gray(&out, &outside, &in, &cam, NULL, 0), IMAGE_OK);
    assert_int_equal(outside, 0);
    assert_memory_equal(out.data, in.data, (size_t)64 * 48);
    image_free(&in);
    image_free(&out);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(undistort_recovers_the_ideal_picture),
        cmocka_unit_test(pincushion_corners_get_the_fill),
        cmocka_unit_test(no_distortion_is_the_identity),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
