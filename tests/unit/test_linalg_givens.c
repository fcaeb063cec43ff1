/*
 * test_linalg_givens.c: the row-by-row Givens least squares of lib/linalg.h
 * agrees with GSL's Householder QR (the same problem, rows added one at a
 * time), reports the residual norm, and gives the basic solution when
 * columns are dependent (where rectcal_la_lstsq refuses).
 */
#include "testutil.h"

#include <gsl/gsl_blas.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_matrix.h>

#include "../../lib/linalg.h"

static unsigned long long rng_state = 0x9E3779B97F4A7C15ull;
static double rnd(void) /* uniform in [-1, 1) */
{
    rng_state = rng_state * 6364136223846793005ull + 1442695040888963407ull;
    return (double)(rng_state >> 11) / 4503599627370496.0 - 1.0;
}

/* 500 rows, 6 columns scaled 1..1e5 apart (the OpenCV fit's shape): x and
 * the residual norm to 1e-10 relative of GSL. */
static void givens_matches_gsl_qr(void **state)
{
    enum { M = 500, N = 6 };
    rectcal_la_givens_t q;
    double x[N];
    gsl_matrix *g = gsl_matrix_alloc(M, N);
    gsl_vector *gb = gsl_vector_alloc(M), *gx = gsl_vector_alloc(N), *tau = gsl_vector_alloc(N),
               *res = gsl_vector_alloc(M);
    int i, j;
    (void)state;
    rectcal_la_givens_reset(&q, N);
    for (i = 0; i < M; i++) {
        double a[N], b = rnd();
        for (j = 0; j < N; j++) {
            a[j] = rnd() * pow(10.0, j);
            gsl_matrix_set(g, i, j, a[j]);
        }
        gsl_vector_set(gb, i, b);
        rectcal_la_givens_add(&q, a, b);
    }
    assert_int_equal(rectcal_la_givens_solve(x, &q), 0);
    gsl_linalg_QR_decomp(g, tau);
    gsl_linalg_QR_lssolve(g, tau, gb, gx, res);
    for (j = 0; j < N; j++)
        assert_rel(x[j], gsl_vector_get(gx, j), 1e-10, "x vs GSL QR");
    assert_rel(rectcal_la_givens_resid(&q), gsl_blas_dnrm2(res), 1e-10, "residual vs GSL");
    gsl_vector_free(res);
    gsl_vector_free(tau);
    gsl_vector_free(gx);
    gsl_vector_free(gb);
    gsl_matrix_free(g);
}

/* Columns 2 = 2 x column 1: the second unknown is set to 0 and the fit is
 * still exact for b in the span (b = 3 column 1 -> x = (3, 0)). */
static void givens_gives_the_basic_solution_for_dependent_columns(void **state)
{
    rectcal_la_givens_t q;
    double x[2] = {9, 9};
    int i;
    (void)state;
    rectcal_la_givens_reset(&q, 2);
    for (i = 1; i <= 4; i++) {
        double a[2] = {(double)i, 2.0 * i};
        rectcal_la_givens_add(&q, a, 3.0 * i);
    }
    assert_int_equal(rectcal_la_givens_solve(x, &q), 0);
    assert_near(x[0], 3.0, 1e-12, "x0");
    assert_near(x[1], 0.0, 1e-12, "x1 (dependent)");
    assert_near(rectcal_la_givens_resid(&q), 0.0, 1e-12, "residual");
}

/* A damped step: appending sqrt(lambda) e_j rows solves
 * (A^T A + lambda I) x = A^T b; checked on a 1-unknown problem by hand:
 * rows (1, 1), (2, 2), lambda = 5: x = (1 + 4) / (1 + 4 + 5) = 0.5. */
static void givens_damping_rows_solve_the_damped_normal_equations(void **state)
{
    rectcal_la_givens_t q;
    double x, a;
    (void)state;
    rectcal_la_givens_reset(&q, 1);
    a = 1.0;
    rectcal_la_givens_add(&q, &a, 1.0);
    a = 2.0;
    rectcal_la_givens_add(&q, &a, 2.0);
    a = sqrt(5.0);
    rectcal_la_givens_add(&q, &a, 0.0);
    assert_int_equal(rectcal_la_givens_solve(&x, &q), 0);
    assert_near(x, 0.5, 1e-15, "damped solution");
}

static void givens_without_equations_fails(void **state)
{
    rectcal_la_givens_t q;
    double x[3];
    (void)state;
    rectcal_la_givens_reset(&q, 3);
    assert_int_equal(rectcal_la_givens_solve(x, &q), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(givens_matches_gsl_qr),
        cmocka_unit_test(givens_gives_the_basic_solution_for_dependent_columns),
        cmocka_unit_test(givens_damping_rows_solve_the_damped_normal_equations),
        cmocka_unit_test(givens_without_equations_fails),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
