/*
 * test_model.c: the paper's correction model and its inverse (METHOD.md §2).
 */
#include "testutil.h"

#include "rectcal.h"

static const rectcal_camera_t cam = {600.0, 600.0, 450.0, 320.0};

static void distort_then_correct_is_identity(void **state)
{
    rectcal_distortion_t d = {2, {0.25, 0.04}};
    int i, j;
    (void)state;
    for (i = 0; i <= 8; i++)
        for (j = 0; j <= 6; j++) {
            double u = i * 100.0, v = j * 100.0, ud, vd, uc, vc;
            assert_status(rectcal_distort(&ud, &vd, &cam, &d, u, v, RECTCAL_INVERSE_NEWTON),
                          RECTCAL_OK);
            rectcal_correct(&uc, &vc, &cam, &d, ud, vd);
            assert_near(uc, u, 1e-9, "u after distort+correct");
            assert_near(vc, v, 1e-9, "v after distort+correct");
        }
}

static void correct_matches_equation_6(void **state)
{
    rectcal_distortion_t d = {2, {0.1, -0.02}};
    double u, v, x = (700.0 - 450.0) / 600.0, y = (100.0 - 320.0) / 600.0;
    double r2 = x * x + y * y, s = 1.0 + 0.1 * r2 - 0.02 * r2 * r2;
    (void)state;
    rectcal_correct(&u, &v, &cam, &d, 700.0, 100.0);
    assert_near(u, 450.0 + s * 250.0, 1e-12, "u");
    assert_near(v, 320.0 - s * 220.0, 1e-12, "v");
}

static void paper15_agrees_with_newton_near_the_paper_scene(void **state)
{
    rectcal_distortion_t d = {2, {0.25, 0.04}};
    double un, vn, up, vp;
    (void)state;
    assert_status(rectcal_distort(&un, &vn, &cam, &d, 500.0, 350.0, RECTCAL_INVERSE_NEWTON),
                  RECTCAL_OK);
    assert_status(rectcal_distort(&up, &vp, &cam, &d, 500.0, 350.0, RECTCAL_INVERSE_PAPER15),
                  RECTCAL_OK);
    assert_near(up, un, 1e-9, "u paper15 vs newton");
    assert_near(vp, vn, 1e-9, "v paper15 vs newton");
}

static void pincushion_outside_domain_is_an_error(void **state)
{
    /* k1 < 0: g(r) = r (1 - 0.5 r^2) peaks at r = sqrt(2/3), g = 0.544;
     * an ideal radius of 1 (u = 1050) has no distorted position. */
    rectcal_distortion_t d = {1, {-0.5, 0.0}};
    double ud, vd;
    (void)state;
    assert_status(rectcal_distort(&ud, &vd, &cam, &d, 1050.0, 320.0, RECTCAL_INVERSE_NEWTON),
                  RECTCAL_ERR_DISTORTION_DOMAIN);
    assert_status(rectcal_distort(&ud, &vd, &cam, &d, 700.0, 320.0, RECTCAL_INVERSE_NEWTON),
                  RECTCAL_OK);
}

static void nonfinite_input_is_refused(void **state)
{
    rectcal_distortion_t d = {1, {0.1, 0.0}};
    double ud, vd;
    (void)state;
    assert_status(rectcal_distort(&ud, &vd, &cam, &d, NAN, 1.0, RECTCAL_INVERSE_NEWTON),
                  RECTCAL_ERR_NONFINITE);
    assert_status(rectcal_distort(&ud, &vd, &cam, &d, 1.0, INFINITY, RECTCAL_INVERSE_NEWTON),
                  RECTCAL_ERR_NONFINITE);
}

static void every_status_has_a_name_and_message(void **state)
{
    int s;
    (void)state;
    for (s = 0; s < RECTCAL_STATUS_COUNT; s++) {
        assert_non_null(rectcal_status_name((rectcal_status_t)s));
        assert_true(rectcal_status_str((rectcal_status_t)s)[0] != '\0');
    }
    assert_string_equal(rectcal_status_name(RECTCAL_ERR_PARALLEL_SIDES), "parallel_sides");
    assert_string_equal(rectcal_status_name((rectcal_status_t)999), "unknown");
    assert_int_equal(rectcal_status_class(RECTCAL_AMBIGUOUS), RECTCAL_CLASS_AMBIGUOUS);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(distort_then_correct_is_identity),
        cmocka_unit_test(correct_matches_equation_6),
        cmocka_unit_test(paper15_agrees_with_newton_near_the_paper_scene),
        cmocka_unit_test(pincushion_outside_domain_is_an_error),
        cmocka_unit_test(nonfinite_input_is_refused),
        cmocka_unit_test(every_status_has_a_name_and_message),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
