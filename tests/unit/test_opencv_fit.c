/*
 * test_opencv_fit.c: the paper's distortion restated in OpenCV's forms
 * (rectcal/opencv.h). The targets of issue 4, the honesty of the reported
 * deviations (checked by an independent path: ideal points distorted by
 * the paper model's Newton inverse, rectcal_distort, at seeded random
 * points the fit never saw), and the policy that picks a form.
 * OpenCV itself checks the coefficients in tests/cv/test_opencv_model.cpp.
 */
#include "testutil.h"

#include "rectcal.h"
#include "scene.h"

/* The paper's camera (METHOD.md §9). */
static const rectcal_camera_t paper_cam = {600.0, 600.0, 450.0, 320.0};

static void fit_both(rectcal_opencv_fit_t fits[RECTCAL_OPENCV_FORM_COUNT],
                     const rectcal_camera_t *cam, double k1, double k2, int w, int h)
{
    rectcal_distortion_t d = {2, {k1, k2}};
    int f;
    for (f = 0; f < RECTCAL_OPENCV_FORM_COUNT; f++)
        assert_status(rectcal_opencv_fit(&fits[f], (rectcal_opencv_form_t)f, cam, &d, w, h, NULL),
                      RECTCAL_OK);
}

/*
 * Largest |paper - OpenCV| in distorted pixels at n seeded random ideal
 * points whose distorted position (by the paper's Newton inverse) falls
 * inside the frame's outer pixel edges.
 */
static double independent_max_px(const rectcal_camera_t *cam, double k1, double k2, int w, int h,
                                  const rectcal_opencv_fit_t *fit, int n)
{
    rectcal_distortion_t d = {2, {k1, k2}};
    scene_rng_t rng;
    double worst = 0.0;
    int i, used = 0;
    scene_rng_seed(&rng, 20140611u);
    for (i = 0; used < n && i < 100 * n; i++) {
        /* ideal points over a box a little larger than the frame */
        double u = -0.3 * w + 1.6 * w * scene_rng_uniform(&rng);
        double v = -0.3 * h + 1.6 * h * scene_rng_uniform(&rng);
        double ud, vd, uo, vo, e;
        if (rectcal_distort(&ud, &vd, cam, &d, u, v, RECTCAL_INVERSE_NEWTON) != RECTCAL_OK)
            continue;
        if (ud < -0.5 || ud > w - 0.5 || vd < -0.5 || vd > h - 0.5)
            continue;
        rectcal_opencv_distort(&uo, &vo, cam, fit, u, v);
        e = hypot(uo - ud, vo - vd);
        if (e > worst)
            worst = e;
        used++;
    }
    assert_int_equal(used, n);
    return worst;
}

/* Reported max within 1% (plus 1e-9 px of rounding) of the largest error at
 * 5000 points it never saw: the check grid is 3 px apart, and the radial
 * error changes by far less than 1% of its extreme over 3 px. And not
 * grossly above it either (the report is the real worst case, not a bound
 * from somewhere else): within 20%, since random points rarely hit the
 * exact corner where the worst case sits. */
static void assert_report_honest(const rectcal_camera_t *cam, double k1, double k2, int w, int h,
                                 const rectcal_opencv_fit_t *fit)
{
    double got = independent_max_px(cam, k1, k2, w, h, fit, 5000);
    if (!(got <= fit->max_px * 1.01 + 1e-9) || !(got >= 0.8 * fit->max_px - 1e-9))
        fail_msg("%s k = (%g, %g): reported max %.6g px, found %.6g px at random points",
                 rectcal_opencv_form_name(fit->form), k1, k2, fit->max_px, got);
}

static void no_distortion_gives_zero_coefficients(void **state)
{
    rectcal_opencv_fit_t fits[RECTCAL_OPENCV_FORM_COUNT];
    int f, c;
    (void)state;
    fit_both(fits, &paper_cam, 0.0, 0.0, 800, 600);
    for (f = 0; f < RECTCAL_OPENCV_FORM_COUNT; f++) {
        assert_int_equal(fits[f].n_coeffs, rectcal_opencv_form_coeffs((rectcal_opencv_form_t)f));
        for (c = 0; c < RECTCAL_OPENCV_MAX_COEFFS; c++)
            assert_near(fits[f].coeffs[c], 0.0, 1e-12, "coefficient for k = 0");
        assert_near(fits[f].max_px, 0.0, 1e-9, "max deviation for k = 0");
        assert_true(fits[f].monotonic);
    }
}

/* Issue 4: plumb_bob within 0.02 px for |k1| <= 0.1 (the paper's camera). */
static void plumb_bob_within_0_02_px_for_k1_up_to_0_1(void **state)
{
    static const double k1s[] = {-0.1, -0.07, -0.03, 0.03, 0.07, 0.1};
    size_t i;
    (void)state;
    for (i = 0; i < sizeof(k1s) / sizeof(k1s[0]); i++) {
        rectcal_opencv_fit_t fits[RECTCAL_OPENCV_FORM_COUNT];
        fit_both(fits, &paper_cam, k1s[i], 0.0, 800, 600);
        printf("plumb_bob k1 = %+.2f: max %.3g px, rms %.3g px\n", k1s[i],
               fits[0].max_px, fits[0].rms_px);
        assert_true(fits[0].monotonic);
        if (!(fits[0].max_px <= 0.02))
            fail_msg("plumb_bob k1 = %g: max %.4g px > 0.02 px", k1s[i], fits[0].max_px);
        assert_report_honest(&paper_cam, k1s[i], 0.0, 800, 600, &fits[0]);
    }
}

/* Issue 4: rational_polynomial within 1e-3 px over the paper's k range
 * (k1 in [0, 0.25], k2 in [0, 0.04], §5.1.1), and on the strong side. */
static void rational_within_1e_3_px_over_the_paper_k_range(void **state)
{
    static const double ks[][2] = {{0.25, 0.04}, {0.25, 0.0}, {0.1, 0.04}, {0.0, 0.04},
                                   {0.15, 0.02}, {-0.1, 0.0}, {0.4, 0.1}};
    size_t i;
    (void)state;
    for (i = 0; i < sizeof(ks) / sizeof(ks[0]); i++) {
        rectcal_opencv_fit_t fits[RECTCAL_OPENCV_FORM_COUNT];
        fit_both(fits, &paper_cam, ks[i][0], ks[i][1], 800, 600);
        printf("k = (%+.2f, %.2f): rational max %.3g px (plumb_bob %.3g px)\n", ks[i][0],
               ks[i][1], fits[1].max_px, fits[0].max_px);
        assert_true(fits[1].monotonic);
        if (!(fits[1].max_px <= 1e-3))
            fail_msg("rational k = (%g, %g): max %.4g px > 1e-3 px", ks[i][0], ks[i][1],
                     fits[1].max_px);
        assert_report_honest(&paper_cam, ks[i][0], ks[i][1], 800, 600, &fits[1]);
        assert_report_honest(&paper_cam, ks[i][0], ks[i][1], 800, 600, &fits[0]);
    }
}

/* Non-square pixels, a principal point off centre and a portrait frame:
 * the report stays honest (the fit's pixel scale is an upper bound there,
 * the check uses the true one). */
static void report_is_honest_for_odd_cameras(void **state)
{
    static const rectcal_camera_t cams[] = {
        {820.0, 780.0, 700.0, 300.0}, /* lambda = 1.05, pp far right of centre */
        {500.0, 500.0, 239.5, 319.5}, /* portrait 480x640 */
    };
    static const int sizes[][2] = {{1024, 768}, {480, 640}};
    size_t i;
    int f;
    (void)state;
    for (i = 0; i < 2; i++) {
        rectcal_opencv_fit_t fits[RECTCAL_OPENCV_FORM_COUNT];
        fit_both(fits, &cams[i], 0.12, 0.01, sizes[i][0], sizes[i][1]);
        for (f = 0; f < RECTCAL_OPENCV_FORM_COUNT; f++)
            assert_report_honest(&cams[i], 0.12, 0.01, sizes[i][0], sizes[i][1], &fits[f]);
    }
}

/* A principal point outside the frame (a crop): only the radii the frame
 * covers are fitted, and the report still holds. */
static void principal_point_outside_the_frame(void **state)
{
    rectcal_camera_t cam = {600.0, 600.0, -100.0, 320.0};
    rectcal_opencv_fit_t fits[RECTCAL_OPENCV_FORM_COUNT];
    int f;
    (void)state;
    fit_both(fits, &cam, 0.05, 0.0, 640, 480);
    for (f = 0; f < RECTCAL_OPENCV_FORM_COUNT; f++)
        assert_report_honest(&cam, 0.05, 0.0, 640, 480, &fits[f]);
}

/* The minimax rounds are why the largest error is small: against the
 * least-squares fit over the same radii (0 rounds) they lower it at least
 * 1.5 times (measured: 2 times; a least-squares fit over the pixels, which
 * weights the corners by their small area, is 7 times worse). */
static void minimax_lowers_the_largest_error(void **state)
{
    rectcal_distortion_t d = {2, {0.1, 0.0}};
    rectcal_opencv_params_t p = rectcal_opencv_params_default();
    rectcal_opencv_fit_t ls, mm;
    (void)state;
    p.minimax_rounds = 0;
    assert_status(rectcal_opencv_fit(&ls, RECTCAL_OPENCV_PLUMB_BOB, &paper_cam, &d, 800, 600, &p),
                  RECTCAL_OK);
    assert_status(rectcal_opencv_fit(&mm, RECTCAL_OPENCV_PLUMB_BOB, &paper_cam, &d, 800, 600, NULL),
                  RECTCAL_OK);
    printf("plumb_bob k1 = 0.1: least squares max %.3g px, minimax max %.3g px\n", ls.max_px,
           mm.max_px);
    if (!(mm.max_px * 1.5 <= ls.max_px))
        fail_msg("minimax %.4g px is not 1.5x below least squares %.4g px", mm.max_px, ls.max_px);
}

/* A barrel lens of k1 = 0.25 in the paper's sense is k1 < 0 for OpenCV,
 * and the first coefficient is about -k1 (series inverse of eq. 6:
 * r_d = r_n (1 - k1 r_n^2 + ...)); a sign convention test. */
static void opencv_k1_has_the_opposite_sign(void **state)
{
    rectcal_distortion_t d = {1, {0.05, 0.0}};
    rectcal_opencv_fit_t fit;
    (void)state;
    assert_status(rectcal_opencv_fit(&fit, RECTCAL_OPENCV_PLUMB_BOB, &paper_cam, &d, 800, 600, NULL),
                  RECTCAL_OK);
    assert_near(fit.coeffs[0], -0.05, 0.01, "OpenCV k1 for paper k1 = 0.05");
    assert_near(fit.coeffs[2], 0.0, 0.0, "p1");
    assert_near(fit.coeffs[3], 0.0, 0.0, "p2");
}

/* The policy: plumb_bob when it meets the tolerance, rational otherwise,
 * and "does not meet" when neither does. */
static void policy_prefers_plumb_bob_when_it_meets_the_tolerance(void **state)
{
    rectcal_opencv_fit_t mild[RECTCAL_OPENCV_FORM_COUNT], strong[RECTCAL_OPENCV_FORM_COUNT];
    int meets = -1;
    (void)state;
    fit_both(mild, &paper_cam, 0.05, 0.0, 800, 600);
    fit_both(strong, &paper_cam, 0.25, 0.04, 800, 600);
    assert_int_equal(rectcal_opencv_choose(&meets, mild, RECTCAL_OPENCV_DEFAULT_TOL_PX),
                     RECTCAL_OPENCV_PLUMB_BOB);
    assert_int_equal(meets, 1);
    assert_int_equal(rectcal_opencv_choose(&meets, strong, RECTCAL_OPENCV_DEFAULT_TOL_PX),
                     RECTCAL_OPENCV_RATIONAL);
    assert_int_equal(meets, 1);
    /* a tolerance nothing meets: the more faithful one, flagged */
    assert_int_equal(rectcal_opencv_choose(&meets, strong, 1e-12), RECTCAL_OPENCV_RATIONAL);
    assert_int_equal(meets, 0);
    /* a loose tolerance: plumb_bob even for the strong lens */
    assert_int_equal(rectcal_opencv_choose(&meets, strong, 1.0), RECTCAL_OPENCV_PLUMB_BOB);
    assert_int_equal(meets, 1);
}

/* A form that folds over inside the frame is never chosen while another
 * does not: a wide lens where plumb_bob turns back before the corner. */
static void policy_never_picks_a_folding_form(void **state)
{
    rectcal_camera_t wide = {500.0, 500.0, 639.5, 359.5};
    rectcal_opencv_fit_t fits[RECTCAL_OPENCV_FORM_COUNT];
    int meets;
    (void)state;
    fit_both(fits, &wide, 0.4, 0.1, 1280, 720);
    assert_false(fits[RECTCAL_OPENCV_PLUMB_BOB].monotonic);
    assert_true(fits[RECTCAL_OPENCV_RATIONAL].monotonic);
    assert_int_equal(rectcal_opencv_choose(&meets, fits, 1e3), RECTCAL_OPENCV_RATIONAL);
}

/* The paper's correction folds inside the frame: k1 = -0.5 has
 * g'(r) = 1 - 1.5 r^2 = 0 at r = 0.816, inside the paper's frame (corner
 * at 0.92). No OpenCV model can match that; a named error. */
static void correction_folding_inside_the_frame_is_an_error(void **state)
{
    rectcal_distortion_t d = {1, {-0.5, 0.0}};
    rectcal_opencv_fit_t fit;
    (void)state;
    assert_status(rectcal_opencv_fit(&fit, RECTCAL_OPENCV_PLUMB_BOB, &paper_cam, &d, 800, 600, NULL),
                  RECTCAL_ERR_DISTORTION_DOMAIN);
    assert_near(fit.max_px, 0.0, 0.0, "zeroed on error");
}

static void bad_arguments_are_refused(void **state)
{
    rectcal_distortion_t d = {2, {0.1, 0.0}}, dn = {2, {NAN, 0.0}};
    rectcal_camera_t bad = {0.0, 600.0, 450.0, 320.0}, inf = {600.0, 600.0, INFINITY, 320.0};
    rectcal_opencv_params_t p = rectcal_opencv_params_default();
    rectcal_opencv_fit_t fit;
    (void)state;
    assert_status(rectcal_opencv_fit(NULL, RECTCAL_OPENCV_PLUMB_BOB, &paper_cam, &d, 800, 600, NULL),
                  RECTCAL_ERR_ARGUMENT);
    assert_status(rectcal_opencv_fit(&fit, RECTCAL_OPENCV_PLUMB_BOB, NULL, &d, 800, 600, NULL),
                  RECTCAL_ERR_ARGUMENT);
    assert_status(rectcal_opencv_fit(&fit, RECTCAL_OPENCV_FORM_COUNT, &paper_cam, &d, 800, 600,
                                     NULL),
                  RECTCAL_ERR_ARGUMENT);
    assert_status(rectcal_opencv_fit(&fit, RECTCAL_OPENCV_PLUMB_BOB, &paper_cam, &d, 1, 600, NULL),
                  RECTCAL_ERR_ARGUMENT);
    assert_status(rectcal_opencv_fit(&fit, RECTCAL_OPENCV_PLUMB_BOB, &bad, &d, 800, 600, NULL),
                  RECTCAL_ERR_ARGUMENT);
    assert_status(rectcal_opencv_fit(&fit, RECTCAL_OPENCV_PLUMB_BOB, &inf, &d, 800, 600, NULL),
                  RECTCAL_ERR_NONFINITE);
    assert_status(rectcal_opencv_fit(&fit, RECTCAL_OPENCV_PLUMB_BOB, &paper_cam, &dn, 800, 600,
                                     NULL),
                  RECTCAL_ERR_NONFINITE);
    p.check_grid = 2;
    assert_status(rectcal_opencv_fit(&fit, RECTCAL_OPENCV_PLUMB_BOB, &paper_cam, &d, 800, 600, &p),
                  RECTCAL_ERR_ARGUMENT);
    assert_string_equal(rectcal_opencv_form_name(RECTCAL_OPENCV_RATIONAL), "rational_polynomial");
    assert_string_equal(rectcal_opencv_form_name(RECTCAL_OPENCV_FORM_COUNT), "unknown");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(no_distortion_gives_zero_coefficients),
        cmocka_unit_test(plumb_bob_within_0_02_px_for_k1_up_to_0_1),
        cmocka_unit_test(rational_within_1e_3_px_over_the_paper_k_range),
        cmocka_unit_test(report_is_honest_for_odd_cameras),
        cmocka_unit_test(principal_point_outside_the_frame),
        cmocka_unit_test(minimax_lowers_the_largest_error),
        cmocka_unit_test(opencv_k1_has_the_opposite_sign),
        cmocka_unit_test(policy_prefers_plumb_bob_when_it_meets_the_tolerance),
        cmocka_unit_test(policy_never_picks_a_folding_form),
        cmocka_unit_test(correction_folding_inside_the_frame_is_an_error),
        cmocka_unit_test(bad_arguments_are_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
