/*
 * test_linalg.c: lib/linalg.h against GSL (Cholesky, least squares, SVD,
 * symmetric eigen) on random matrices with fixed seeds, and the 3 x 2
 * polar factor against its defining properties.
 */
#include "testutil.h"

#include <gsl/gsl_eigen.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_blas.h>
#include <gsl/gsl_matrix.h>

#include "../../lib/linalg.h"

static unsigned long long rng_state = 0x2545F4914F6CDD1Dull;
static double rnd(void) /* uniform in [-1, 1) */
{
    rng_state = rng_state * 6364136223846793005ull + 1442695040888963407ull;
    return (double)(rng_state >> 11) / 4503599627370496.0 - 1.0;
}

/* A = B B^T + n I is SPD; solve against GSL's Cholesky, invert and check
 * A A^-1 = I. n = 200 is the refinement's size. */
static void cholesky_solves_and_inverts_like_gsl(void **state)
{
    static double a[200 * 200], l[200 * 200], b[200], x[200], inv[200 * 200];
    int sizes[3] = {1, 7, 200}, t, i, j, k;
    (void)state;
    for (t = 0; t < 3; t++) {
        int n = sizes[t];
        gsl_matrix *g = gsl_matrix_alloc(n, n);
        gsl_vector *gb = gsl_vector_alloc(n), *gx = gsl_vector_alloc(n);
        for (i = 0; i < n; i++)
            for (j = 0; j <= i; j++) {
                double s = (i == j) ? n : 0.0;
                for (k = 0; k < 5; k++)
                    s += sin(i * 1.3 + k) * sin(j * 1.3 + k);
                a[i * n + j] = a[j * n + i] = s;
            }
        for (i = 0; i < n; i++) {
            b[i] = x[i] = rnd();
            gsl_vector_set(gb, i, b[i]);
            for (j = 0; j < n; j++)
                gsl_matrix_set(g, i, j, a[i * n + j]);
        }
        for (i = 0; i < n * n; i++)
            l[i] = inv[i] = a[i];
        assert_int_equal(rectcal_la_cholesky(l, n), 0);
        rectcal_la_cholesky_solve(l, n, x);
        gsl_linalg_cholesky_decomp1(g);
        gsl_linalg_cholesky_solve(g, gb, gx);
        for (i = 0; i < n; i++)
            assert_near(x[i], gsl_vector_get(gx, i), 1e-13, "x vs GSL");
        assert_int_equal(rectcal_la_cholesky(inv, n), 0);
        rectcal_la_cholesky_invert(inv, n);
        for (i = 0; i < n; i++)
            for (j = 0; j < n; j++) {
                double s = 0.0;
                for (k = 0; k < n; k++)
                    s += a[i * n + k] * inv[k * n + j];
                assert_near(s, i == j ? 1.0 : 0.0, 1e-12, "A A^-1");
            }
        gsl_vector_free(gx);
        gsl_vector_free(gb);
        gsl_matrix_free(g);
    }
}

static void cholesky_refuses_indefinite_matrix(void **state)
{
    double a[4] = {1.0, 2.0, 2.0, 1.0}; /* eigenvalues 3 and -1 */
    (void)state;
    assert_int_equal(rectcal_la_cholesky(a, 2), -1);
}

static void lstsq_matches_gsl_qr(void **state)
{
    enum { M = 60, N = 5 };
    double a[M * N], b[M], x[N], r;
    gsl_matrix *g = gsl_matrix_alloc(M, N);
    gsl_vector *gb = gsl_vector_alloc(M), *gx = gsl_vector_alloc(N), *tau = gsl_vector_alloc(N),
               *res = gsl_vector_alloc(M);
    int i;
    (void)state;
    for (i = 0; i < M * N; i++) {
        a[i] = rnd() * (1.0 + (i % N) * 100.0);
        gsl_matrix_set(g, i / N, i % N, a[i]);
    }
    for (i = 0; i < M; i++) {
        b[i] = rnd();
        gsl_vector_set(gb, i, b[i]);
    }
    assert_int_equal(rectcal_la_lstsq(x, &r, a, b, M, N), 0);
    gsl_linalg_QR_decomp(g, tau);
    gsl_linalg_QR_lssolve(g, tau, gb, gx, res);
    for (i = 0; i < N; i++)
        assert_rel(x[i], gsl_vector_get(gx, i), 1e-11, "x vs GSL QR");
    assert_rel(r, gsl_blas_dnrm2(res), 1e-11, "residual norm vs GSL");
    gsl_vector_free(res);
    gsl_vector_free(tau);
    gsl_vector_free(gx);
    gsl_vector_free(gb);
    gsl_matrix_free(g);
}

static void lstsq_reports_rank_deficiency(void **state)
{
    double a[6] = {1, 2, 2, 4, 3, 6}, b[3] = {1, 2, 3}, x[2];
    (void)state;
    assert_int_equal(rectcal_la_lstsq(x, NULL, a, b, 3, 2), -1);
}

static void svd_matches_gsl_and_reconstructs(void **state)
{
    enum { M = 8, N = 4 };
    double a[M * N], u[M * N], s[N], v[N * N], work[N];
    gsl_matrix *g = gsl_matrix_alloc(M, N), *gv = gsl_matrix_alloc(N, N);
    gsl_vector *gs = gsl_vector_alloc(N), *gw = gsl_vector_alloc(N);
    int i, j, k;
    (void)state;
    (void)work;
    for (i = 0; i < M * N; i++) {
        a[i] = u[i] = rnd();
        gsl_matrix_set(g, i / N, i % N, a[i]);
    }
    assert_int_equal(rectcal_la_svd(u, s, v, M, N), 0);
    gsl_linalg_SV_decomp(g, gv, gs, gw);
    for (j = 0; j < N; j++)
        assert_rel(s[j], gsl_vector_get(gs, j), 1e-13, "singular value vs GSL");
    for (i = 0; i < M; i++)
        for (j = 0; j < N; j++) {
            double r = 0.0;
            for (k = 0; k < N; k++)
                r += u[i * N + k] * s[k] * v[j * N + k];
            assert_near(r, a[i * N + j], 1e-14, "U S V^T = A");
        }
    gsl_vector_free(gw);
    gsl_vector_free(gs);
    gsl_matrix_free(gv);
    gsl_matrix_free(g);
}

static void sym_eig_matches_gsl(void **state)
{
    enum { N = 6 };
    double a[N * N], w[N], v[N * N], keep[N * N];
    gsl_matrix *g = gsl_matrix_alloc(N, N), *gv = gsl_matrix_alloc(N, N);
    gsl_vector *gw = gsl_vector_alloc(N);
    gsl_eigen_symmv_workspace *ws = gsl_eigen_symmv_alloc(N);
    int i, j, k;
    (void)state;
    for (i = 0; i < N; i++)
        for (j = 0; j <= i; j++)
            a[i * N + j] = a[j * N + i] = rnd();
    for (i = 0; i < N * N; i++) {
        keep[i] = a[i];
        gsl_matrix_set(g, i / N, i % N, a[i]);
    }
    assert_int_equal(rectcal_la_sym_eig(w, v, a, N), 0);
    gsl_eigen_symmv(g, gw, gv, ws);
    gsl_eigen_symmv_sort(gw, gv, GSL_EIGEN_SORT_VAL_ASC);
    for (i = 0; i < N; i++)
        assert_near(w[i], gsl_vector_get(gw, i), 1e-13, "eigenvalue vs GSL");
    for (j = 0; j < N; j++) /* A v_j = w_j v_j */
        for (i = 0; i < N; i++) {
            double r = 0.0;
            for (k = 0; k < N; k++)
                r += keep[i * N + k] * v[k * N + j];
            assert_near(r, w[j] * v[i * N + j], 1e-13, "A v = w v");
        }
    gsl_eigen_symmv_free(ws);
    gsl_vector_free(gw);
    gsl_matrix_free(gv);
    gsl_matrix_free(g);
}

/* The polar factor Q of M has orthonormal columns, and Q^T M is symmetric
 * positive definite (M = Q P): the defining properties. */
static void polar32_is_orthonormal_and_nearest(void **state)
{
    double m[6] = {0.9, 0.1, 0.05, 1.1, -0.2, 0.02}, q[6], qtm[4];
    int i, j, k;
    (void)state;
    assert_int_equal(rectcal_la_polar32(q, m), 0);
    for (i = 0; i < 2; i++)
        for (j = 0; j < 2; j++) {
            double s = 0.0, t = 0.0;
            for (k = 0; k < 3; k++) {
                s += q[k * 2 + i] * q[k * 2 + j];
                t += q[k * 2 + i] * m[k * 2 + j];
            }
            assert_near(s, i == j ? 1.0 : 0.0, 1e-15, "Q^T Q = I");
            qtm[i * 2 + j] = t;
        }
    assert_near(qtm[1], qtm[2], 1e-15, "Q^T M symmetric");
    assert_true(qtm[0] > 0.0 && qtm[0] * qtm[3] - qtm[1] * qtm[2] > 0.0);
    m[1] = 0.9 * 2.0; /* rank 1: columns parallel */
    m[3] = 0.05 * 2.0;
    m[5] = -0.2 * 2.0;
    assert_int_equal(rectcal_la_polar32(q, m), -1);
}

static void mat3_helpers(void **state)
{
    double a[9] = {2, 0, 1, 1, 3, 0, 0, 1, 4}, at[9], p[9], v[3] = {1, 2, 3}, r[3];
    (void)state;
    assert_near(rectcal_la_mat3_det(a), 2 * 12 - 0 + 1 * 1, 1e-15, "det");
    rectcal_la_mat3_transpose(at, a);
    assert_near(at[1], 1.0, 0.0, "transpose");
    rectcal_la_mat3_mul(p, a, at);
    assert_near(p[0], 5.0, 1e-15, "(A A^T)_00");
    rectcal_la_mat3_vec(r, a, v);
    assert_near(r[2], 14.0, 1e-15, "A v");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(cholesky_solves_and_inverts_like_gsl),
        cmocka_unit_test(cholesky_refuses_indefinite_matrix),
        cmocka_unit_test(lstsq_matches_gsl_qr),
        cmocka_unit_test(lstsq_reports_rank_deficiency),
        cmocka_unit_test(svd_matches_gsl_and_reconstructs),
        cmocka_unit_test(sym_eig_matches_gsl),
        cmocka_unit_test(polar32_is_orthonormal_and_nearest),
        cmocka_unit_test(mat3_helpers),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
