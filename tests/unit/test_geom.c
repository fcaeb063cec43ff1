/*
 * test_geom.c: the plane-geometry primitives of lib/geom.h: homogeneous
 * lines and meets, and the total-least-squares line fit, checked against
 * exact constructions and against GSL's symmetric eigensolver.
 */
#include "testutil.h"

#include <gsl/gsl_eigen.h>
#include <gsl/gsl_matrix.h>

#include "../../lib/geom.h"

static void line_through_two_points_is_normalised_and_contains_them(void **state)
{
    double l[3];
    (void)state;
    assert_int_equal(rectcal_geom_line_through(l, 1.0, 2.0, 4.0, 6.0), 1);
    assert_near(hypot(l[0], l[1]), 1.0, 1e-15, "|normal|");
    assert_near(rectcal_geom_line_dist(l, 1.0, 2.0), 0.0, 1e-14, "dist of p1");
    assert_near(rectcal_geom_line_dist(l, 4.0, 6.0), 0.0, 1e-14, "dist of p2");
    /* The line is 4u - 3v + 2 = 0: (5, 0) is |20 + 2| / 5 away. */
    assert_near(fabs(rectcal_geom_line_dist(l, 5.0, 0.0)), 22.0 / 5.0, 1e-14, "dist (5,0)");
    assert_int_equal(rectcal_geom_line_through(l, 3.0, 3.0, 3.0, 3.0), 0);
}

static void meet_of_two_lines_and_parallel_lines(void **state)
{
    double l1[3], l2[3], u = -1, v = -1;
    (void)state;
    rectcal_geom_line_through(l1, 0.0, 0.0, 10.0, 10.0);
    rectcal_geom_line_through(l2, 0.0, 10.0, 10.0, 0.0);
    assert_int_equal(rectcal_geom_meet(&u, &v, l1, l2), 1);
    assert_near(u, 5.0, 1e-13, "meet u");
    assert_near(v, 5.0, 1e-13, "meet v");
    rectcal_geom_line_through(l2, 0.0, 1.0, 10.0, 11.0);
    u = v = 7.0;
    assert_int_equal(rectcal_geom_meet(&u, &v, l1, l2), 0);
    assert_near(u, 7.0, 0.0, "u left unchanged");
    /* Nearly parallel but meeting at a finite, far point (1e6 away). */
    rectcal_geom_line_through(l2, 0.0, 1.0, 1e6, 1e6);
    assert_int_equal(rectcal_geom_meet(&u, &v, l1, l2), 1);
    assert_rel(u, 1e6, 1e-9, "far meet u");
}

static void cross_product_of_points_is_the_line(void **state)
{
    double p[3] = {2.0, 3.0, 1.0}, q[3] = {-1.0, 5.0, 1.0}, l[3];
    (void)state;
    rectcal_geom_cross3(l, p, q);
    assert_near(l[0] * p[0] + l[1] * p[1] + l[2] * p[2], 0.0, 1e-14, "p on l");
    assert_near(l[0] * q[0] + l[1] * q[1] + l[2] * q[2], 0.0, 1e-14, "q on l");
}

/* Points on the line through (100, 200) with direction (cos t, sin t),
 * offset along the normal by +-h alternately: the TLS line is the middle
 * line and each residual is h. */
static void fit_recovers_line_and_residuals(void **state)
{
    double pts[2 * 101], t = 0.3, h = 0.25;
    rectcal_line_fit_t fit;
    int i;
    (void)state;
    for (i = 0; i < 101; i++) {
        /* Odd i at +h, even i at -h: sum (i - 50) (-1)^i = 0, so the
         * offsets do not tilt the fit. */
        double s = i - 50.0, o = (i % 2) ? h : -h;
        pts[2 * i] = 100.0 + s * cos(t) - o * sin(t);
        pts[2 * i + 1] = 200.0 + s * sin(t) + o * cos(t);
    }
    assert_status(rectcal_geom_fit_line(&fit, pts, 101), RECTCAL_OK);
    /* Normal is +-(-sin t, cos t). */
    assert_near(fabs(fit.line[0] * cos(t) + fit.line[1] * sin(t)), 0.0, 1e-4,
                "normal orthogonal to direction");
    assert_int_equal(fit.n, 101);
    /* 50 points at +h and 51 at -h: the centroid shifts by -h/101 along the
     * normal, so ss_res = 101 h^2 - 101 (h/101)^2 exactly. */
    assert_near(fit.ss_res, 101.0 * h * h - h * h / 101.0, 1e-6, "ss_res");
}

static void fit_matches_gsl_eigenvectors_on_random_points(void **state)
{
    double pts[2 * 40];
    int trial, i;
    unsigned long x = 12345;
    (void)state;
    for (trial = 0; trial < 50; trial++) {
        double su = 0, sv = 0, cu, cv, s[3] = {0, 0, 0};
        rectcal_line_fit_t fit;
        gsl_matrix *m = gsl_matrix_alloc(2, 2), *evec = gsl_matrix_alloc(2, 2);
        gsl_vector *eval = gsl_vector_alloc(2);
        gsl_eigen_symmv_workspace *w = gsl_eigen_symmv_alloc(2);
        for (i = 0; i < 80; i++) {
            x = x * 6364136223846793005ul + 1442695040888963407ul;
            pts[i] = (double)(x >> 11) / 9007199254740992.0 * 500.0 * (1 + (i & 1) * trial);
        }
        for (i = 0; i < 40; i++) {
            su += pts[2 * i];
            sv += pts[2 * i + 1];
        }
        cu = su / 40;
        cv = sv / 40;
        for (i = 0; i < 40; i++) {
            double du = pts[2 * i] - cu, dv = pts[2 * i + 1] - cv;
            s[0] += du * du;
            s[1] += du * dv;
            s[2] += dv * dv;
        }
        gsl_matrix_set(m, 0, 0, s[0]);
        gsl_matrix_set(m, 0, 1, s[1]);
        gsl_matrix_set(m, 1, 0, s[1]);
        gsl_matrix_set(m, 1, 1, s[2]);
        gsl_eigen_symmv(m, eval, evec, w);
        gsl_eigen_symmv_sort(eval, evec, GSL_EIGEN_SORT_VAL_ASC);
        assert_status(rectcal_geom_fit_line(&fit, pts, 40), RECTCAL_OK);
        assert_rel(fit.ss_res, gsl_vector_get(eval, 0), 1e-10, "small eigenvalue vs GSL");
        assert_rel(fit.ss_along, gsl_vector_get(eval, 1), 1e-12, "large eigenvalue vs GSL");
        assert_near(fabs(fit.line[0] * gsl_matrix_get(evec, 0, 0) +
                         fit.line[1] * gsl_matrix_get(evec, 1, 0)),
                    1.0, 1e-10, "normal vs GSL eigenvector");
        gsl_eigen_symmv_free(w);
        gsl_vector_free(eval);
        gsl_matrix_free(evec);
        gsl_matrix_free(m);
    }
}

/* A nearly straight set far from the origin: the residual sum is 1e-14 of
 * the spread; det / big keeps it where half_tr - root would return noise. */
static void fit_keeps_tiny_residuals_accurate(void **state)
{
    double pts[2 * 3] = {1000.0, 1000.0, 1100.0, 1100.0 + 2e-6, 1200.0, 1200.0};
    rectcal_line_fit_t fit;
    (void)state;
    assert_status(rectcal_geom_fit_line(&fit, pts, 3), RECTCAL_OK);
    /* Offsets along the normal (1, -1)/sqrt 2: d = (0, -2e-6/sqrt 2, 0);
     * the pattern (1, -2, 1) has no linear trend, so the fit does not tilt
     * and ss_res = sum d^2 - (sum d)^2 / 3 = (2/3) (2e-6)^2 / 2. */
    assert_rel(fit.ss_res, (2.0 / 3.0) * 4e-12 / 2.0, 1e-6, "tiny ss_res");
}

static void coincident_points_are_collinear_error(void **state)
{
    double pts[6] = {5, 5, 5, 5, 5, 5};
    rectcal_line_fit_t fit;
    (void)state;
    assert_status(rectcal_geom_fit_line(&fit, pts, 3), RECTCAL_ERR_COLLINEAR);
    assert_status(rectcal_geom_fit_line(&fit, pts, 1), RECTCAL_ERR_COLLINEAR);
    pts[0] = NAN;
    assert_status(rectcal_geom_fit_line(&fit, pts, 3), RECTCAL_ERR_NONFINITE);
}

static void angle_sigma_and_sine(void **state)
{
    double pts[8] = {0, 0.1, 1, -0.1, 2, 0.1, 3, -0.1};
    double l1[3] = {0, 1, 0}, l2[3] = {1, 1, 0};
    rectcal_line_fit_t fit;
    (void)state;
    assert_status(rectcal_geom_fit_line(&fit, pts, 4), RECTCAL_OK);
    assert_near(rectcal_geom_fit_angle_sigma(&fit),
                sqrt(fit.ss_res / 2.0 / fit.ss_along), 1e-15, "sigma formula");
    assert_true(rectcal_geom_fit_angle_sigma(&fit) > 0.0);
    assert_near(rectcal_geom_lines_sin(l1, l2), sqrt(0.5), 1e-15, "sin 45 deg");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(line_through_two_points_is_normalised_and_contains_them),
        cmocka_unit_test(meet_of_two_lines_and_parallel_lines),
        cmocka_unit_test(cross_product_of_points_is_the_line),
        cmocka_unit_test(fit_recovers_line_and_residuals),
        cmocka_unit_test(fit_matches_gsl_eigenvectors_on_random_points),
        cmocka_unit_test(fit_keeps_tiny_residuals_accurate),
        cmocka_unit_test(coincident_points_are_collinear_error),
        cmocka_unit_test(angle_sigma_and_sine),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
