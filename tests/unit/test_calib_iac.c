/*
 * test_calib_iac.c: an independent formulation as a cross-check: the image
 * of the absolute conic omega = K^-T K^-1 (zero skew) from each view's
 * homography H = [h1 h2 h3] of the unit square onto A, B, C, D, with the
 * rectangle's unknown aspect ratio:
 *     h1^T omega h2 = 0,   m h1^T omega h1 = h2^T omega h2,   m = (|AD|/|AB|)^2.
 * Solved with GSL: the orthogonality rows give omega's null space (SVD),
 * the norm rows a 2x2 pencil in m (a quadratic, gsl_poly_solve_quadratic).
 * It shares no code with the geometric solver (vanishing points, spheres,
 * d(C)); on noise-free scenes both must agree to 1e-8 relative.
 *
 * The homography is the closed-form square-to-quad map (Heckbert 1989,
 * "Fundamentals of texture mapping", §2.2.3) on the exact projected
 * vertices; the solver gets the sampled side points.
 */
#include "testutil.h"

#include <gsl/gsl_linalg.h>
#include <gsl/gsl_poly.h>

#include "calib_scenes.h"

#define TOL 1e-8
#define N_SCENES 200

typedef struct {
    double fx, fy, u0, v0, mu;
} iac_sol_t;

/* H with (0,0) -> q0, (1,0) -> q1, (1,1) -> q2, (0,1) -> q3. */
static void square_to_quad(double H[9], const double q[4][2])
{
    double sx = q[0][0] - q[1][0] + q[2][0] - q[3][0], sy = q[0][1] - q[1][1] + q[2][1] - q[3][1];
    double dx1 = q[1][0] - q[2][0], dx2 = q[3][0] - q[2][0], dy1 = q[1][1] - q[2][1],
           dy2 = q[3][1] - q[2][1], den = dx1 * dy2 - dy1 * dx2;
    double g = (sx * dy2 - sy * dx2) / den, h = (dx1 * sy - dy1 * sx) / den;
    H[0] = q[1][0] - q[0][0] + g * q[1][0];
    H[1] = q[3][0] - q[0][0] + h * q[3][0];
    H[2] = q[0][0];
    H[3] = q[1][1] - q[0][1] + g * q[1][1];
    H[4] = q[3][1] - q[0][1] + h * q[3][1];
    H[5] = q[0][1];
    H[6] = g;
    H[7] = h;
    H[8] = 1.0;
}

/* h_i^T omega h_j as a row over the unknowns: with a known pixel ratio
 * (w1 = w3) w = (w1, w2, w4, w5), else w = (w1, w2, w3, w4, w5), where
 * omega = [[w1, 0, w2], [0, w3, w4], [w2, w4, w5]]. Columns are scaled by
 * the image size s (u = s u~) so the unknowns are O(1). */
static int omega_row(double *row, const double H[9], int i, int j, int square, double s)
{
    double a[3] = {H[i] / s, H[3 + i] / s, H[6 + i]}, b[3] = {H[j] / s, H[3 + j] / s, H[6 + j]};
    int k = 0;
    if (square) {
        row[k++] = a[0] * b[0] + a[1] * b[1];
    } else {
        row[k++] = a[0] * b[0];
    }
    row[k++] = a[0] * b[2] + a[2] * b[0];
    if (!square)
        row[k++] = a[1] * b[1];
    row[k++] = a[1] * b[2] + a[2] * b[1];
    row[k++] = a[2] * b[2];
    return k;
}

/* Every valid (omega positive definite, m > 0) solution for the views'
 * homographies. Uses views 0 and 1 for the pencil; further views pick the
 * root that satisfies their norm rows too. */
static int iac_solve(iac_sol_t *out, const double (*H)[9], int n, int square, double s)
{
    int nu = square ? 4 : 5, i, j, k, nsol = 0;
    gsl_matrix *A = gsl_matrix_calloc(nu, nu), *V = gsl_matrix_alloc(nu, nu);
    gsl_vector *S = gsl_vector_alloc(nu), *work = gsl_vector_alloc(nu);
    double N[5][2], P[RECTCAL_MAX_VIEWS][2], Q[RECTCAL_MAX_VIEWS][2], roots[2];
    int nr;

    /* Orthogonality rows, padded to a square matrix for GSL's SVD. */
    for (i = 0; i < n; i++) {
        double row[5];
        omega_row(row, H[i], 0, 1, square, s);
        for (k = 0; k < nu; k++)
            gsl_matrix_set(A, i, k, row[k]);
    }
    gsl_linalg_SV_decomp(A, V, S, work);
    for (k = 0; k < nu; k++) {
        N[k][0] = gsl_matrix_get(V, k, nu - 2);
        N[k][1] = gsl_matrix_get(V, k, nu - 1);
    }
    for (i = 0; i < n; i++) {
        double r11[5], r22[5];
        omega_row(r11, H[i], 0, 0, square, s);
        omega_row(r22, H[i], 1, 1, square, s);
        for (j = 0; j < 2; j++) {
            P[i][j] = Q[i][j] = 0.0;
            for (k = 0; k < nu; k++) {
                P[i][j] += r11[k] * N[k][j];
                Q[i][j] += r22[k] * N[k][j];
            }
        }
    }
    /* det(m P - Q) = 0 on views 0, 1. */
    nr = gsl_poly_solve_quadratic(P[0][0] * P[1][1] - P[0][1] * P[1][0],
                                  -(P[0][0] * Q[1][1] + Q[0][0] * P[1][1] - P[0][1] * Q[1][0] -
                                    Q[0][1] * P[1][0]),
                                  Q[0][0] * Q[1][1] - Q[0][1] * Q[1][0], &roots[0], &roots[1]);
    for (k = 0; k < nr; k++) {
        double m = roots[k], y[2], w[5], om[5], kk, resid = 0.0;
        if (!(m > 0.0))
            continue;
        /* y spans the null space of row 0 of (m P - Q). */
        y[0] = -(m * P[0][1] - Q[0][1]);
        y[1] = m * P[0][0] - Q[0][0];
        for (j = 0; j < nu; j++)
            w[j] = N[j][0] * y[0] + N[j][1] * y[1];
        for (i = 2; i < n; i++) {
            double r = (m * P[i][0] - Q[i][0]) * y[0] + (m * P[i][1] - Q[i][1]) * y[1];
            resid += r * r / (y[0] * y[0] + y[1] * y[1]);
        }
        if (n > 2 && resid > 1e-16)
            continue;
        if (square) {
            om[0] = w[0];
            om[1] = w[1];
            om[2] = w[0];
            om[3] = w[2];
            om[4] = w[3];
        } else {
            for (j = 0; j < 5; j++)
                om[j] = w[j];
        }
        if (om[0] < 0.0)
            for (j = 0; j < 5; j++)
                om[j] = -om[j];
        kk = om[4] - om[1] * om[1] / om[0] - om[3] * om[3] / om[2];
        if (!(om[0] > 0.0 && om[2] > 0.0 && kk > 0.0))
            continue;
        out[nsol].u0 = -om[1] / om[0] * s;
        out[nsol].v0 = -om[3] / om[2] * s;
        out[nsol].fx = sqrt(kk / om[0]) * s;
        out[nsol].fy = sqrt(kk / om[2]) * s;
        out[nsol].mu = 1.0 / sqrt(m);
        nsol++;
    }
    gsl_vector_free(work);
    gsl_vector_free(S);
    gsl_matrix_free(V);
    gsl_matrix_free(A);
    return nsol;
}

static double rel_diff(const iac_sol_t *a, const rectcal_camera_t *c, double mu)
{
    double e[5], m = 0.0;
    int i;
    e[0] = fabs(a->fx - c->fx) / a->fx;
    e[1] = fabs(a->fy - c->fy) / a->fy;
    e[2] = fabs(a->u0 - c->u0) / a->u0;
    e[3] = fabs(a->v0 - c->v0) / a->v0;
    e[4] = fabs(a->mu - mu) / a->mu;
    for (i = 0; i < 5; i++)
        m = e[i] > m ? e[i] : m;
    return m;
}

/* Homographies of the views' exact vertices; view `shift` (or none, -1)
 * read as B, C, D, A. */
static void homographies(double (*H)[9], const scene_t *s, int shift)
{
    int v, k;
    for (v = 0; v < s->n_views; v++) {
        double q[4][2];
        for (k = 0; k < 4; k++) {
            double p[3], ud, vd;
            scene_vertex(p, s, (k + (v == shift ? 1 : 0)) & 3);
            scene_project(&ud, &vd, &q[k][0], &q[k][1], s, v, p);
        }
        square_to_quad(H[v], (const double(*)[2])q);
    }
}

static void three_views_unknown_ratio_agree_with_the_iac(void **state)
{
    cs_engine_t e;
    scene_rng_t rng;
    double worst = 0.0;
    int k;
    (void)state;
    assert_non_null(cs_engine(&e, 3, 100));
    scene_rng_seed(&rng, 7001);
    for (k = 0; k < N_SCENES; k++) {
        scene_t s;
        cs_obs_t o;
        rectcal_result_t r;
        rectcal_calib_params_t p = rectcal_calib_params_default();
        double H[3][9], d;
        iac_sol_t iac[2];
        int n;
        cs_random_scene(&s, &rng, 3, 1);
        homographies(H, &s, -1);
        n = iac_solve(iac, (const double(*)[9])H, 3, 0, s.width);
        assert_int_equal(n, 1);
        assert_int_equal(cs_sample(&o, &s, (uint64_t)k), 0);
        p.n_radial = 0;
        p.pixel_ratio_known = 0;
        assert_status(rectcal_calib_solve(e.calib, &r, o.views, 3, s.width, s.height, &p),
                      RECTCAL_OK);
        cs_free(&o);
        d = rel_diff(&iac[0], &r.cam, r.aspect);
        if (d > worst)
            worst = d;
        if (!(d <= TOL))
            fail_msg("scene %d: solver and IAC differ by %.3g: f %.9f / %.9f, fy %.9f / %.9f, "
                     "u0 %.9f / %.9f, v0 %.9f / %.9f, mu %.12f / %.12f",
                     k, d, r.cam.fx, iac[0].fx, r.cam.fy, iac[0].fy, r.cam.u0, iac[0].u0,
                     r.cam.v0, iac[0].v0, r.aspect, iac[0].mu);
    }
    cs_engine_free(&e);
    printf("%d scenes, 3 views, unknown pixel ratio: worst relative difference %.3g\n", N_SCENES,
           worst);
}

/* Two views, known ratio: the IAC's valid roots for each labelling of view
 * 1 are exactly the solver's candidates with that labelling. */
static void two_views_every_root_agrees_with_the_iac(void **state)
{
    cs_engine_t e;
    scene_rng_t rng;
    double worst = 0.0;
    int k, lab, total_iac = 0, total_solver = 0;
    (void)state;
    assert_non_null(cs_engine(&e, 2, 100));
    scene_rng_seed(&rng, 7002);
    for (k = 0; k < N_SCENES; k++) {
        scene_t s;
        cs_obs_t o;
        rectcal_result_t r;
        rectcal_calib_params_t p = rectcal_calib_params_default();
        rectcal_status_t st;
        cs_random_scene(&s, &rng, 2, 0);
        assert_int_equal(cs_sample(&o, &s, (uint64_t)k), 0);
        p.n_radial = 0;
        p.pp_inside_image = 0; /* every root, wherever its principal point */
        st = rectcal_calib_solve(e.calib, &r, o.views, 2, s.width, s.height, &p);
        cs_free(&o);
        assert_true(st == RECTCAL_OK || st == RECTCAL_AMBIGUOUS);
        if (st == RECTCAL_OK) { /* one candidate: the result itself */
            r.n_candidates = 1;
            r.candidates[0].cam = r.cam;
            r.candidates[0].aspect = r.aspect;
            r.candidates[0].relabelled = r.views[1].relabelled ? 2u : 0u;
        }
        total_solver += r.n_candidates;
        for (lab = 0; lab < 2; lab++) {
            double H[2][9];
            iac_sol_t iac[2];
            int n, i, j, matched;
            homographies(H, &s, lab ? 1 : -1);
            n = iac_solve(iac, (const double(*)[9])H, 2, 1, s.width);
            total_iac += n;
            for (i = 0; i < n; i++) {
                double best = HUGE_VAL;
                for (j = 0; j < r.n_candidates; j++)
                    if (r.candidates[j].relabelled == (lab ? 2u : 0u)) {
                        double d = rel_diff(&iac[i], &r.candidates[j].cam, r.candidates[j].aspect);
                        best = d < best ? d : best;
                    }
                if (!(best <= TOL))
                    fail_msg("scene %d, labelling %d: IAC root f %.6f u0 %.6f v0 %.6f mu %.9f has "
                             "no solver candidate within %.0e (closest %.3g)",
                             k, lab, iac[i].fx, iac[i].u0, iac[i].v0, iac[i].mu, TOL, best);
                worst = best > worst ? best : worst;
            }
            /* And no solver candidate without an IAC root. */
            matched = 0;
            for (j = 0; j < r.n_candidates; j++)
                if (r.candidates[j].relabelled == (lab ? 2u : 0u))
                    matched++;
            if (matched != n)
                fail_msg("scene %d, labelling %d: %d solver candidates, %d IAC roots", k, lab,
                         matched, n);
        }
    }
    cs_engine_free(&e);
    printf("%d scenes, 2 views: %d IAC roots, %d solver candidates, worst difference %.3g\n",
           N_SCENES, total_iac, total_solver, worst);
    assert_int_equal(total_iac, total_solver);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(three_views_unknown_ratio_agree_with_the_iac),
        cmocka_unit_test(two_views_every_root_agrees_with_the_iac),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
