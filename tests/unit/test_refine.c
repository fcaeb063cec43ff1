/*
 * test_refine.c: the joint refinement (lib/refine.c) on synthetic scenes:
 * its analytic Jacobian against central differences, the paper's scene
 * §5.1.1 to 1e-6 px in a few steps, any number of views up to 20, the
 * robust loss against gross outliers, and a held-out view.
 */
#include "testutil.h"

#include "refine_scenes.h"

#include "../../lib/refine.h"

/* ---- the Jacobian ------------------------------------------------------------ */

/*
 * Every analytic derivative of one point's residual against a central
 * difference, at random globals (fx != fy, both k non-zero), random poses
 * and points up to 3 px off the sides (so the r dg_n/dq term of dr/dq
 * counts).
 * Step: 1e-5 relative (1e-5 absolute for k, rotations and T). The central
 * difference's truncation error (step^2 r''') is near 1e-10 of the
 * derivative; its rounding error is that of r itself (about 1e-13 px: r
 * is a difference of terms of the size of |m| before the division by the
 * gradient) over the step, near 1e-8. Tolerance 1e-6 of the derivative's
 * scale plus 1e-7 absolute; a wrong term (a factor 2, a sign, a missing
 * chain factor) misses by orders of magnitude more (derivatives are
 * 1e-2 to 1e3 px per unit).
 */
static void analytic_derivatives_match_central_differences(void **state)
{
    scene_rng_t rng;
    int trial, checked = 0;
    (void)state;
    scene_rng_seed(&rng, 2024);
    for (trial = 0; trial < 200; trial++) {
        double g[RECTCAL_REFINE_NG], R[9], T[3], w[3], I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
        double ud, vd, r, dg[RECTCAL_REFINE_NG], dp[RECTCAL_REFINE_NP];
        int side = (int)(scene_rng_uniform(&rng) * 4) & 3, q;
        g[0] = cs_uniform(&rng, 400, 1500);
        g[1] = g[0] * cs_uniform(&rng, 0.8, 1.25);
        g[2] = cs_uniform(&rng, 300, 400);
        g[3] = cs_uniform(&rng, 200, 300);
        g[4] = cs_uniform(&rng, -0.3, 0.3);
        g[5] = cs_uniform(&rng, -0.1, 0.1);
        g[6] = cs_uniform(&rng, 0.4, 2.5);
        w[0] = cs_uniform(&rng, -0.6, 0.6);
        w[1] = cs_uniform(&rng, -0.6, 0.6);
        w[2] = cs_uniform(&rng, -3, 3);
        rectcal_refine_rotate(R, w, I);
        T[0] = cs_uniform(&rng, -0.5, 0.5);
        T[1] = cs_uniform(&rng, -0.5, 0.5);
        T[2] = cs_uniform(&rng, 2, 5);
        {
            /* A point of the side, distorted, then moved up to 3 px off it. */
            static const double vx[4] = {0, 1, 1, 0}, vy[4] = {0, 0, 1, 1};
            double t = cs_uniform(&rng, 0, 1), X[3], Y[3];
            rectcal_camera_t cam = {g[0], g[1], g[2], g[3]};
            rectcal_distortion_t d = {2, {g[4], g[5]}};
            int i;
            X[0] = vx[side] + t * (vx[(side + 1) & 3] - vx[side]);
            X[1] = g[6] * (vy[side] + t * (vy[(side + 1) & 3] - vy[side]));
            X[2] = 0.0;
            for (i = 0; i < 3; i++)
                Y[i] = R[3 * i] * X[0] + R[3 * i + 1] * X[1] + R[3 * i + 2] * X[2] + T[i];
            if (!(Y[2] > 0.0) ||
                rectcal_distort(&ud, &vd, &cam, &d, g[0] * Y[0] / Y[2] + g[2],
                                g[1] * Y[1] / Y[2] + g[3], RECTCAL_INVERSE_NEWTON) != RECTCAL_OK)
                continue;
            ud += cs_uniform(&rng, -3, 3);
            vd += cs_uniform(&rng, -3, 3);
        }
        if (rectcal_refine_point(&r, dg, dp, g, R, T, side, ud, vd) != 0)
            continue;
        for (q = 0; q < RECTCAL_REFINE_NG + RECTCAL_REFINE_NP; q++) {
            double rp, rm, jd, jn, scale, tol;
            double gp[RECTCAL_REFINE_NG], gm[RECTCAL_REFINE_NG], Rp[9], Rm[9], Tp[3], Tm[3];
            double step, dd1[RECTCAL_REFINE_NG], dd2[RECTCAL_REFINE_NP];
            memcpy(gp, g, sizeof(g));
            memcpy(gm, g, sizeof(g));
            memcpy(Rp, R, sizeof(R));
            memcpy(Rm, R, sizeof(R));
            memcpy(Tp, T, sizeof(T));
            memcpy(Tm, T, sizeof(T));
            if (q < RECTCAL_REFINE_NG) {
                step = (q == 4 || q == 5) ? 1e-5 : 1e-5 * fabs(g[q]);
                gp[q] += step;
                gm[q] -= step;
                jd = dg[q];
            } else if (q < RECTCAL_REFINE_NG + 3) {
                double om[3] = {0, 0, 0};
                step = 1e-5;
                om[q - RECTCAL_REFINE_NG] = step;
                rectcal_refine_rotate(Rp, om, R);
                om[q - RECTCAL_REFINE_NG] = -step;
                rectcal_refine_rotate(Rm, om, R);
                jd = dp[q - RECTCAL_REFINE_NG];
            } else {
                step = 1e-5;
                Tp[q - RECTCAL_REFINE_NG - 3] += step;
                Tm[q - RECTCAL_REFINE_NG - 3] -= step;
                jd = dp[q - RECTCAL_REFINE_NG];
            }
            assert_int_equal(rectcal_refine_point(&rp, dd1, dd2, gp, Rp, Tp, side, ud, vd), 0);
            assert_int_equal(rectcal_refine_point(&rm, dd1, dd2, gm, Rm, Tm, side, ud, vd), 0);
            jn = (rp - rm) / (2.0 * step);
            scale = fabs(jn) + fabs(jd);
            tol = 1e-6 * scale + 1e-7;
            if (!(fabs(jd - jn) <= tol))
                fail_msg("trial %d side %d parameter %d: analytic %.12g, central difference "
                         "%.12g (r = %.6g px)",
                         trial, side, q, jd, jn, r);
            checked++;
        }
    }
    printf("%d derivatives checked\n", checked);
    assert_true(checked > 2000);
}

/*
 * The residual's |grad e| is sqrt(g_u^2 + g_v^2) where that square is a
 * normal double, hypot(g_u, g_v) where it over- or underflows
 * (lib/refine.c, GN2_MIN and GN2_MAX). Checked on one point: r against
 * r = e / hypot(G_u / fx, G_v / fy) computed here from the formulas at the
 * top of lib/refine.c (1e-13 relative: a few roundings), and the pose
 * scaled by k (R and T times k: the same rays, m times k^2, so r and dr/dg
 * unchanged) for k = 1e-80 and 1e80, where g_u^2 + g_v^2 underflows
 * (~1e-326) or overflows (~1e314): plain sqrt would give 0 or inf there
 * and the point would count as undefined.
 */
static void the_residual_holds_at_any_scale_of_the_pose(void **state)
{
    static const double ks[] = {1.0, 1e-80, 1e80, 1e-3, 1e3};
    double g[RECTCAL_REFINE_NG] = {800.0, 820.0, 330.0, 250.0, 0.1, -0.02, 0.75};
    double w[3] = {0.3, -0.2, 0.5}, I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, R[9];
    double T[3] = {0.1, -0.2, 3.0}, ud = 500.0, vd = 300.0;
    double P[3] = {1.0, 0.0, 0.0}, Q[3] = {1.0, 0.0, 0.0}, XP[3], XQ[3], m[3];
    double x, y, rho, sk, s1, a, e, Gu, Gv, r_ref, r1 = 0.0, dg1[RECTCAL_REFINE_NG], dg_max = 0.0;
    int i, k, q;
    (void)state;
    rectcal_refine_rotate(R, w, I);
    /* side 1 (B -> C): B = (1, 0, 0), C = (1, h, 0) */
    Q[1] = g[6];
    for (i = 0; i < 3; i++) {
        XP[i] = R[3 * i] * P[0] + R[3 * i + 1] * P[1] + T[i];
        XQ[i] = R[3 * i] * Q[0] + R[3 * i + 1] * Q[1] + T[i];
    }
    m[0] = XP[1] * XQ[2] - XP[2] * XQ[1];
    m[1] = XP[2] * XQ[0] - XP[0] * XQ[2];
    m[2] = XP[0] * XQ[1] - XP[1] * XQ[0];
    x = (ud - g[2]) / g[0];
    y = (vd - g[3]) / g[1];
    rho = x * x + y * y;
    sk = 1.0 + g[4] * rho + g[5] * rho * rho;
    s1 = g[4] + 2.0 * g[5] * rho;
    a = m[0] * x + m[1] * y;
    e = sk * a + m[2];
    Gu = sk * m[0] + 2.0 * s1 * a * x;
    Gv = sk * m[1] + 2.0 * s1 * a * y;
    r_ref = e / hypot(Gu / g[0], Gv / g[1]);
    for (k = 0; k < (int)(sizeof(ks) / sizeof(ks[0])); k++) {
        double Rk[9], Tk[3], r, dg[RECTCAL_REFINE_NG], dp[RECTCAL_REFINE_NP];
        for (i = 0; i < 9; i++)
            Rk[i] = ks[k] * R[i];
        for (i = 0; i < 3; i++)
            Tk[i] = ks[k] * T[i];
        assert_int_equal(rectcal_refine_point(&r, dg, dp, g, Rk, Tk, 1, ud, vd), 0);
        printf("pose times %g: r %.17g px (hypot here: %.17g)\n", ks[k], r, r_ref);
        assert_rel(r, r_ref, 1e-13, "r against e / hypot");
        if (k == 0) {
            r1 = r;
            memcpy(dg1, dg, sizeof(dg));
            for (q = 0; q < RECTCAL_REFINE_NG; q++)
                if (fabs(dg[q]) > dg_max)
                    dg_max = fabs(dg[q]);
            continue;
        }
        assert_rel(r, r1, 1e-13, "r at the pose's scale k");
        for (q = 0; q < RECTCAL_REFINE_NG; q++) /* 1e-12 of the largest (some are ~0) */
            assert_near(dg[q], dg1[q], 1e-12 * dg_max, "dr/dg at scale k");
    }
}

/* ---- the paper's scene ------------------------------------------------------------ */

static rectcal_status_t solve_scene(rectcal_result_t *r, const scene_t *s, uint64_t seed,
                                    const rectcal_calib_params_t *p)
{
    cs_obs_t o;
    cs_engine_t e;
    rectcal_status_t st;
    assert_int_equal(cs_sample(&o, s, seed), 0);
    assert_non_null(cs_engine(&e, s->n_views, s->points_per_side));
    st = rectcal_calib_solve(e.calib, r, o.views, s->n_views, s->width, s->height, p);
    cs_engine_free(&e);
    cs_free(&o);
    return st;
}

/*
 * METHOD.md §9, the paper's two views, its aspect unknown. The paper's
 * alternation (its stop rule) stops 0.1-0.2 px off; the refinement, from
 * there, must land within 1e-6 px of u0, v0, f and 1e-8 of k1, k2 in at
 * most 10 steps (the brief; Gauss-Newton converges quadratically on
 * noise-free data, so it takes 3-4). Two views without the aspect leave
 * the paper's method two candidates (its second labelling cannot
 * straighten the sides); the refined fit rules it out and the answer is
 * unique.
 */
static void paper_scene_refined_to_1e6_px_in_10_steps(void **state)
{
    rectcal_result_t r, pr;
    rectcal_calib_params_t p = rectcal_calib_params_default();
    scene_t s;
    (void)state;
    scene_paper(&s);
    p.method = RECTCAL_METHOD_PAPER;
    assert_status(solve_scene(&pr, &s, 1, &p), RECTCAL_AMBIGUOUS);
    p.method = RECTCAL_METHOD_REFINED;
    assert_status(solve_scene(&r, &s, 1, &p), RECTCAL_OK);
    printf("paper (stop rule, %d rounds): u0 %.6f v0 %.6f f %.6f k1 %.9f k2 %.9f\n",
           pr.iterations, pr.cam.u0, pr.cam.v0, pr.cam.fx, pr.dist.k[0], pr.dist.k[1]);
    printf("refined (%d steps, %s): u0 %.9f v0 %.9f f %.9f k1 %.12f k2 %.12f mu %.12f\n",
           r.refine_iterations, rectcal_refine_stop_name(r.refine_stop), r.cam.u0, r.cam.v0,
           r.cam.fx, r.dist.k[0], r.dist.k[1], r.aspect);
    assert_int_equal(r.method, RECTCAL_METHOD_REFINED);
    assert_int_equal(r.refine_stop, RECTCAL_REFINE_STOP_CONVERGED);
    assert_true(r.refine_iterations <= 10);
    assert_int_equal(r.rejected_candidates, 1);
    assert_near(r.cam.u0, 450.0, 1e-6, "u0");
    assert_near(r.cam.v0, 320.0, 1e-6, "v0");
    assert_near(r.cam.fx, 600.0, 1e-6, "f");
    assert_near(r.cam.fy, 600.0, 1e-6, "fy");
    assert_near(r.dist.k[0], 0.25, 1e-8, "k1");
    assert_near(r.dist.k[1], 0.04, 1e-8, "k2");
    assert_near(r.aspect, 0.75, 1e-9, "aspect");
    assert_true(r.rms_px < 1e-9);
    /* The paper's own answer was well off: the refinement did the work. */
    assert_true(fabs(pr.cam.fx - 600.0) > 1e-3);
}

/* The same with the aspect given (6:8): no candidate to rule out. */
static void paper_scene_with_known_aspect_refines_alike(void **state)
{
    rectcal_result_t r;
    rectcal_calib_params_t p = rectcal_calib_params_default();
    scene_t s;
    (void)state;
    scene_paper(&s);
    p.aspect = 0.75;
    assert_status(solve_scene(&r, &s, 1, &p), RECTCAL_OK);
    printf("refined (%d steps): u0 %.9f v0 %.9f f %.9f k1 %.12f k2 %.12f\n", r.refine_iterations,
           r.cam.u0, r.cam.v0, r.cam.fx, r.dist.k[0], r.dist.k[1]);
    assert_true(r.refine_iterations <= 10);
    assert_near(r.cam.u0, 450.0, 1e-6, "u0");
    assert_near(r.cam.v0, 320.0, 1e-6, "v0");
    assert_near(r.cam.fx, 600.0, 1e-6, "f");
    assert_near(r.dist.k[0], 0.25, 1e-8, "k1");
    assert_near(r.dist.k[1], 0.04, 1e-8, "k2");
    assert_near(r.aspect, 0.75, 0.0, "aspect (given)");
    assert_near(r.sigma.aspect, 0.0, 0.0, "sigma of a given aspect");
}

static void print_result(const char *what, const rectcal_result_t *r)
{
    printf("%-28s %s: f %.3f (sigma %.3f) u0 %.3f (%.3f) v0 %.3f (%.3f) k %.4f %.4f noise %.3f "
           "px, %d steps %s\n",
           what, rectcal_status_name(r->status), r->cam.fx, r->sigma.fx, r->cam.u0, r->sigma.u0,
           r->cam.v0, r->sigma.v0, r->dist.k[0], r->dist.k[1], r->noise_px, r->refine_iterations,
           rectcal_refine_stop_name(r->refine_stop));
}

/* |estimate - truth| within n sigma for f, u0, v0, k1. */
static void check_within_sigmas(const rectcal_result_t *r, const scene_t *s, double n)
{
    assert_true(r->has_sigma);
    assert_near(r->cam.fx, s->cam.fx, n * r->sigma.fx, "f within n sigma");
    assert_near(r->cam.u0, s->cam.u0, n * r->sigma.u0, "u0 within n sigma");
    assert_near(r->cam.v0, s->cam.v0, n * r->sigma.v0, "v0 within n sigma");
    assert_near(r->dist.k[0], s->dist.k[0], n * r->sigma.k[0], "k1 within n sigma");
}

/* ---- any number of views ---------------------------------------------------------------- */

/*
 * From the fewest views up to 20 (of RECTCAL_MAX_VIEWS = 32): random views
 * tilted 20-50 degrees, 0.2 px noise, the aspect unknown (known for two
 * views, which are otherwise a two-labelling problem). Every run converges,
 * lands within 4 of its own sigmas of the truth (a 4-sigma miss has odds
 * of 6e-5 per parameter), and the sigma of f shrinks with the views
 * (20 views at least 1.5 times tighter than 3; about sqrt(20/3) = 2.6 is
 * expected).
 */
static void any_number_of_views_up_to_20(void **state)
{
    static const int counts[] = {2, 3, 5, 10, 20};
    double sigma3 = 0.0, sigma20 = 0.0;
    size_t c;
    (void)state;
    for (c = 0; c < sizeof(counts) / sizeof(counts[0]); c++) {
        rectcal_calib_params_t p = rectcal_calib_params_default();
        rectcal_result_t r;
        scene_rng_t rng;
        scene_t s;
        char what[32];
        int v, n = counts[c];
        scene_base(&s, n, 0.2, 60);
        scene_rng_seed(&rng, 700 + (uint64_t)n);
        for (v = 0; v < n; v++)
            cs_random_view(&s, v, &rng, 20.0, 50.0);
        if (n == 2)
            p.aspect = s.ab / s.bc;
        assert_status(solve_scene(&r, &s, 31, &p), RECTCAL_OK);
        snprintf(what, sizeof(what), "%d views", n);
        print_result(what, &r);
        assert_int_equal(r.method, RECTCAL_METHOD_REFINED);
        assert_int_equal(r.refine_stop, RECTCAL_REFINE_STOP_CONVERGED);
        assert_int_equal(r.n_views, n);
        check_within_sigmas(&r, &s, 4.0);
        assert_rel(r.noise_px, 0.2, 0.1, "noise_px");
        if (n == 3)
            sigma3 = r.sigma.fx;
        if (n == 20)
            sigma20 = r.sigma.fx;
    }
    assert_true(sigma20 < sigma3 / 1.5);
}

/* ---- the robust loss ---------------------------------------------------------------------- */

/*
 * Four views, 0.1 px noise, and 5% of the points thrown 5-20 px away in
 * random directions (a detector that latched onto clutter). Least squares
 * only (outlier_sigmas 0) is dragged by them: f misses by more than 10 px
 * (its own sigma, from the inflated residuals, is ~17 px). Huber and
 * Cauchy at 0.3 px (three times the noise) recover it: f within 3 px
 * (Cauchy) and 5 px (Huber: an outlier still pulls linearly), the
 * principal point within 3 px, and Cauchy's noise estimate near the true
 * 0.1 px. The default (least squares, then the automatic robust stage)
 * finds the outliers itself: warning outliers, the Cauchy loss at about
 * 2.4 times the noise, at least the thrown points down-weighted, f within
 * 3 px and within 3 of its sigmas (measured: 0.2 px, sigma 0.9 px).
 */
/* scene_four at 0.1 px with 5% of the points thrown 5-20 px; returns how
 * many. */
static int four_views_with_outliers(scene_t *s, cs_obs_t *o)
{
    scene_rng_t rng;
    int v, side, j, n_out = 0;
    scene_four(s, 0.1);
    assert_int_equal(cs_sample(o, s, 11), 0);
    scene_rng_seed(&rng, 99);
    for (v = 0; v < 4; v++)
        for (side = 0; side < 4; side++)
            for (j = 0; j < o->views[v].n[side]; j++)
                if (scene_rng_uniform(&rng) < 0.05) {
                    double *q = (double *)o->views[v].pts[side] + 2 * j;
                    double a = cs_uniform(&rng, 0, 2 * CS_PI), m = cs_uniform(&rng, 5, 20);
                    q[0] += m * cos(a);
                    q[1] += m * sin(a);
                    n_out++;
                }
    return n_out;
}

static void robust_loss_recovers_what_least_squares_does_not(void **state)
{
    scene_t s;
    cs_obs_t o;
    cs_engine_t e;
    int n_out, l;
    (void)state;
    n_out = four_views_with_outliers(&s, &o);
    printf("%d of %d points are outliers\n", n_out, 4 * 4 * 60);
    assert_non_null(cs_engine(&e, 4, 60));
    for (l = 0; l < 4; l++) {
        rectcal_calib_params_t p = rectcal_calib_params_default();
        rectcal_result_t r;
        static const char *const names[] = {"least squares only", "huber 0.3 px",
                                            "cauchy 0.3 px", "default (automatic)"};
        p.force = 1;
        if (l == 0)
            p.outlier_sigmas = 0.0;
        if (l == 1 || l == 2) {
            p.refine_loss_px = 0.3;
            p.refine_loss = l == 1 ? RECTCAL_LOSS_HUBER : RECTCAL_LOSS_CAUCHY;
        }
        assert_status(rectcal_calib_solve(e.calib, &r, o.views, 4, s.width, s.height, &p),
                      RECTCAL_OK);
        print_result(names[l], &r);
        assert_int_equal(r.refine_stop, RECTCAL_REFINE_STOP_CONVERGED);
        if (l == 0) {
            assert_true(fabs(r.cam.fx - s.cam.fx) > 10.0);
            assert_false(r.warnings & (1u << RECTCAL_WARN_OUTLIERS));
            assert_true(r.robust_loss_px == 0.0);
        } else if (l == 3) {
            printf("  automatic: %s at %.3f px (robust noise %.3f px), %d points down-weighted\n",
                   rectcal_loss_name(r.robust_loss), r.robust_loss_px, r.robust_noise_px,
                   r.n_downweighted);
            assert_true(r.warnings & (1u << RECTCAL_WARN_OUTLIERS));
            assert_int_equal(r.robust_loss, RECTCAL_LOSS_CAUCHY);
            assert_near(r.robust_noise_px, 0.1, 0.02, "robust noise scale");
            assert_near(r.robust_loss_px, 2.385 * r.robust_noise_px, 1e-12, "Cauchy scale");
            assert_true(r.n_downweighted >= n_out);
            assert_near(r.cam.fx, s.cam.fx, 3.0, "f under the automatic stage");
            assert_near(r.cam.fx, s.cam.fx, 3.0 * r.sigma.fx, "f within 3 sigma");
            assert_near(r.cam.u0, s.cam.u0, 3.0, "u0 under the automatic stage");
            assert_near(r.cam.v0, s.cam.v0, 3.0, "v0 under the automatic stage");
        } else {
            assert_near(r.cam.fx, s.cam.fx, l == 1 ? 5.0 : 3.0, "f under the robust loss");
            assert_near(r.cam.u0, s.cam.u0, 3.0, "u0 under the robust loss");
            assert_near(r.cam.v0, s.cam.v0, 3.0, "v0 under the robust loss");
        }
        if (l == 2)
            assert_near(r.noise_px, 0.1, 0.03, "noise under the Cauchy loss");
        if (l >= 2) { /* the target test on the inliers: the outliers are no bent target */
            printf("  target test: local noise %.3f px, excess %.2f %.2f %.2f %.2f\n",
                   r.local_noise_px, r.views[0].excess, r.views[1].excess, r.views[2].excess,
                   r.views[3].excess);
            assert_int_equal(r.inconsistent_views, 0);
            assert_false(r.warnings & (1u << RECTCAL_WARN_TARGET_NOT_FLAT));
            assert_rel(r.local_noise_px, 0.1, 0.15, "local noise of the inliers");
        }
    }
    cs_engine_free(&e);
    cs_free(&o);
}

/*
 * The robust fit (lm_robust) hands its first stage (iteratively reweighted
 * least squares: safe from afar, linear near the optimum) over to the
 * exact-curvature stage as soon as a step lowers the cost by less than 1%
 * of it, instead of after the first stage's own convergence (up to the
 * 50-step cap). What it lands on must still be the optimum: refined again
 * from it under the same loss and scale (rectcal_refine_run, the loss
 * given), the fit converges within 3 steps and moves by less than 1e-7 px
 * (the step tolerance is 1e-10 of f: 7e-8 px here), and the hand-over
 * pays: the default solve of the four views with outliers takes at most
 * 45 steps (55 before it; 38 with it).
 */
static void the_robust_fit_stops_at_its_optimum_in_few_steps(void **state)
{
    static double work[8192];
    scene_t s;
    cs_obs_t o;
    cs_engine_t e;
    rectcal_calib_params_t p = rectcal_calib_params_default(), q;
    rectcal_result_t r, again;
    int i;
    (void)state;
    assert_true(rectcal_refine_work_size(4) <= sizeof(work));
    four_views_with_outliers(&s, &o);
    assert_non_null(cs_engine(&e, 4, 60));
    assert_status(rectcal_calib_solve(e.calib, &r, o.views, 4, s.width, s.height, &p),
                  RECTCAL_OK);
    assert_int_equal(r.robust_loss, RECTCAL_LOSS_CAUCHY);
    assert_int_equal(r.dropped_views, 0);
    q = p;
    q.refine_loss = r.robust_loss;
    q.refine_loss_px = r.robust_loss_px;
    again = r;
    assert_status(rectcal_refine_run(&again, o.views, 4, s.width, s.height, &q, work,
                                     sizeof(work)),
                  RECTCAL_OK);
    printf("default: %d steps, %s; refined again from it: %d steps, %s, f moved %.3g px, "
           "u0 %.3g px, v0 %.3g px, k1 %.3g\n",
           r.refine_iterations, rectcal_refine_stop_name(r.refine_stop),
           again.refine_iterations, rectcal_refine_stop_name(again.refine_stop),
           again.cam.fx - r.cam.fx, again.cam.u0 - r.cam.u0, again.cam.v0 - r.cam.v0,
           again.dist.k[0] - r.dist.k[0]);
    assert_int_equal(r.refine_stop, RECTCAL_REFINE_STOP_CONVERGED);
    assert_true(r.refine_iterations <= 45);
    assert_int_equal(again.method, RECTCAL_METHOD_REFINED);
    assert_int_equal(again.refine_stop, RECTCAL_REFINE_STOP_CONVERGED);
    assert_true(again.refine_iterations <= 3);
    assert_near(again.cam.fx, r.cam.fx, 1e-7, "f refined again");
    assert_near(again.cam.u0, r.cam.u0, 1e-7, "u0 refined again");
    assert_near(again.cam.v0, r.cam.v0, 1e-7, "v0 refined again");
    for (i = 0; i < r.dist.n; i++)
        assert_near(again.dist.k[i], r.dist.k[i], 1e-10, "k refined again");
    cs_engine_free(&e);
    cs_free(&o);
}

/*
 * The automatic robust stage leaves clean data alone: four views without
 * noise (residuals ~1e-12 px, whose rounding is no Gaussian: RB_FLOOR_PX)
 * and with Gaussian noise of 0.1 and 0.5 px (at 5 robust sigmas a Gaussian
 * second difference trips it once in 1.7 million; slow_refine counts 0 in
 * 600 trials) give the least-squares result to the bit, without the
 * warning outliers, loss "none".
 */
static void automatic_robust_stage_leaves_clean_data_alone(void **state)
{
    static const double noise[3] = {0.0, 0.1, 0.5};
    int i;
    (void)state;
    for (i = 0; i < 3; i++) {
        scene_t s;
        rectcal_result_t ls, au;
        rectcal_calib_params_t p = rectcal_calib_params_default();
        scene_four(&s, noise[i]);
        p.outlier_sigmas = 0.0;
        assert_status(solve_scene(&ls, &s, 21, &p), RECTCAL_OK);
        p.outlier_sigmas = 5.0;
        assert_status(solve_scene(&au, &s, 21, &p), RECTCAL_OK);
        printf("noise %.1f px: f %.6f (least squares only %.6f), robust noise %.3g px, loss %s\n",
               noise[i], au.cam.fx, ls.cam.fx, au.robust_noise_px,
               au.robust_loss_px > 0.0 ? rectcal_loss_name(au.robust_loss) : "none");
        assert_false(au.warnings & (1u << RECTCAL_WARN_OUTLIERS));
        assert_true(au.robust_loss_px == 0.0 && au.n_downweighted == 0);
        assert_true(au.cam.fx == ls.cam.fx && au.cam.u0 == ls.cam.u0 && au.cam.v0 == ls.cam.v0);
        assert_true(au.sigma.fx == ls.sigma.fx);
        if (noise[i] > 0.0)
            assert_rel(au.robust_noise_px, noise[i], 0.15, "robust noise scale");
    }
}

/* ---- uncertainty, degeneracy and advice ------------------------------------------------------ */

/*
 * Three views tilted only 10 degrees (0.5 px noise): the vanishing points
 * lie 6 image widths out and f is loose (sigma above 1%, the weak limit)
 * but below the refusal limit of 5%: "ok" with the weak_parameter warning,
 * and the advice is more tilt.
 */
static void nearly_frontal_views_are_weak_and_ask_for_tilt(void **state)
{
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_result_t r;
    scene_t s;
    (void)state;
    scene_base(&s, 3, 0.5, 60);
    scene_view(&s, 0, 10, 10, 0, 0.6, 0, 0);
    scene_view(&s, 1, 100, 10, 120, 0.6, 0.05, 0);
    scene_view(&s, 2, 200, 10, 240, 0.6, -0.05, 0.05);
    assert_status(solve_scene(&r, &s, 1, &p), RECTCAL_OK);
    print_result("tilted 10 degrees", &r);
    printf("rel sigma f %.4f, weakest %s, advice %s\n", r.rel_sigma[RECTCAL_PARAM_FX],
           rectcal_param_name(r.weakest), rectcal_advice_name(r.advice));
    assert_true(r.rel_sigma[RECTCAL_PARAM_FX] > p.weak_rel_sigma);
    assert_true(r.rel_sigma[RECTCAL_PARAM_FX] < p.max_rel_sigma_f);
    assert_true(r.warnings & (1u << RECTCAL_WARN_WEAK_PARAMETER));
    assert_int_equal(r.advice, RECTCAL_ADVICE_MORE_TILT);
    check_within_sigmas(&r, &s, 4.0);
}

/*
 * Two views tilted about the same axis with the rectangle's sides close to
 * it (turned 20 degrees in its plane): the views leave f loose along one
 * direction of the image (the condition number is in the thousands). The
 * advice names the other axis: horizontal tilt axis -> tilt about the
 * vertical, and the other way round.
 */
static void views_about_one_axis_ask_for_the_other(void **state)
{
    int axis;
    (void)state;
    for (axis = 0; axis < 2; axis++) {
        rectcal_calib_params_t p = rectcal_calib_params_default();
        rectcal_result_t r;
        scene_t s;
        /* beta 90/270: normals in the y-z plane, tilted about the horizontal
         * image axis; beta 0/180: about the vertical axis. */
        double b0 = axis == 0 ? 90 : 0, ph = axis == 0 ? 20 : 70;
        scene_base(&s, 2, 0.2, 60);
        scene_view(&s, 0, ph, 35, b0, 0.6, 0, 0);
        scene_view(&s, 1, -ph + (axis == 0 ? 0 : 180), 30, b0 + 180, 0.6, 0.05, 0);
        p.force = 1;
        assert_status(solve_scene(&r, &s, 1, &p), RECTCAL_OK);
        print_result(axis == 0 ? "about the horizontal axis" : "about the vertical axis", &r);
        printf("rel sigma f %.4f, weakest %s, advice %s, condition %.3g\n",
               r.rel_sigma[RECTCAL_PARAM_FX], rectcal_param_name(r.weakest),
               rectcal_advice_name(r.advice), r.condition);
        assert_true(r.warnings & (1u << RECTCAL_WARN_WEAK_PARAMETER));
        assert_int_equal(r.advice, axis == 0 ? RECTCAL_ADVICE_TILT_ABOUT_VERTICAL
                                             : RECTCAL_ADVICE_TILT_ABOUT_HORIZONTAL);
    }
}

/*
 * The same, turned 5 degrees in the plane: sigma(f)/f passes 5%
 * (max_rel_sigma_f), and the calibration is refused as underdetermined,
 * with the diagnostics kept (weakest f, the advice, the sigmas) and the
 * calibration's numbers zero; forced, it is reported with the warning
 * "forced".
 */
static void an_underdetermined_calibration_is_refused_unless_forced(void **state)
{
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_result_t r;
    scene_t s;
    (void)state;
    scene_base(&s, 2, 0.2, 60);
    scene_view(&s, 0, 5, 35, 90, 0.6, 0, 0);
    scene_view(&s, 1, -5, 30, 270, 0.6, 0.05, 0);
    assert_status(solve_scene(&r, &s, 1, &p), RECTCAL_ERR_UNDERDETERMINED);
    printf("refused: rel sigma f %.4f (limit %.2f), weakest %s, advice %s\n",
           r.rel_sigma[RECTCAL_PARAM_FX], p.max_rel_sigma_f, rectcal_param_name(r.weakest),
           rectcal_advice_name(r.advice));
    assert_int_equal(r.status, RECTCAL_ERR_UNDERDETERMINED);
    assert_true(r.rel_sigma[RECTCAL_PARAM_FX] > p.max_rel_sigma_f);
    assert_int_equal(r.weakest, RECTCAL_PARAM_FX);
    assert_int_equal(r.advice, RECTCAL_ADVICE_TILT_ABOUT_VERTICAL);
    assert_true(r.has_sigma && r.sigma.fx > 0.0);
    assert_near(r.cam.fx, 0.0, 0.0, "no focal length with an error");
    assert_int_equal(r.n_views, 2);

    p.force = 1;
    assert_status(solve_scene(&r, &s, 1, &p), RECTCAL_OK);
    print_result("forced", &r);
    assert_true(r.warnings & (1u << RECTCAL_WARN_FORCED));
    assert_true(r.warnings & (1u << RECTCAL_WARN_WEAK_PARAMETER));
    assert_true(r.cam.fx > 0.0);

    /* A looser limit accepts it without force. */
    p.force = 0;
    p.max_rel_sigma_f = 2.0 * r.rel_sigma[RECTCAL_PARAM_FX];
    assert_status(solve_scene(&r, &s, 1, &p), RECTCAL_OK);
    assert_false(r.warnings & (1u << RECTCAL_WARN_FORCED));
}

/*
 * A view is redundant when removing it raises no free parameter's sigma
 * by more than redundant_rel (3%): what it adds, the rest already know.
 * With three views each one matters (each raises some sigma by far more);
 * with twenty random views some are redundant, and those named have
 * sigma_gain below 3% while the others are above.
 */
static void redundant_views_are_named(void **state)
{
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_result_t r;
    scene_rng_t rng;
    scene_t s;
    int v, named = 0;
    (void)state;
    scene_four(&s, 0.2);
    s.n_views = 3;
    assert_status(solve_scene(&r, &s, 1, &p), RECTCAL_OK);
    for (v = 0; v < 3; v++) {
        printf("3 views: view %d sigma_gain %.3f\n", v, r.views[v].sigma_gain);
        assert_true(r.views[v].sigma_gain > 0.1);
    }
    assert_int_equal(r.redundant_views, 0);

    scene_base(&s, 20, 0.2, 60);
    scene_rng_seed(&rng, 720);
    for (v = 0; v < 20; v++)
        cs_random_view(&s, v, &rng, 20.0, 50.0);
    assert_status(solve_scene(&r, &s, 31, &p), RECTCAL_OK);
    for (v = 0; v < 20; v++) {
        int red = (r.redundant_views >> v) & 1u;
        printf("20 views: view %2d sigma_gain %.4f%s\n", v, r.views[v].sigma_gain,
               red ? " redundant" : "");
        named += red;
        assert_true(red ? r.views[v].sigma_gain < p.redundant_rel
                        : r.views[v].sigma_gain >= p.redundant_rel);
    }
    assert_true(named >= 1 && named < 20);
}

/* ---- the target test ----------------------------------------------------------------------------- */

/* Every 37th point of each view thrown 10 px (+8, -6): outlying points,
 * the automatic robust stage's evidence. */
static void throw_every_37th(double *pts, int n_points)
{
    int j;
    for (j = 0; j < n_points; j += 37) {
        pts[2 * j] += 8.0;
        pts[2 * j + 1] -= 6.0;
    }
}

/* The views of sample_bent solved with the defaults (forced), with
 * outliers when `outliers` (throw_every_37th). */
static void solve_bent(rectcal_result_t *r, const scene_t *s, int kind, double amount,
                       int outliers)
{
    static double pts[4][4 * 60 * 2];
    rectcal_view_t views[4];
    rectcal_calib_params_t p = rectcal_calib_params_default();
    scene_rng_t rng;
    cs_engine_t e;
    int v;
    scene_rng_seed(&rng, 5);
    for (v = 0; v < s->n_views; v++) {
        sample_bent(pts[v], &views[v], s, v, kind, amount, &rng);
        if (outliers)
            throw_every_37th(pts[v], 4 * s->points_per_side);
    }
    assert_non_null(cs_engine(&e, s->n_views, s->points_per_side));
    p.force = 1; /* a keystone biases f a lot; the test is about the warning */
    assert_status(rectcal_calib_solve(e.calib, r, views, s->n_views, s->width, s->height, &p),
                  RECTCAL_OK);
    cs_engine_free(&e);
    printf("%-10s %.3f%s: f %.1f, rms %.3f px, local noise %.3f px, excess",
           kind == 0 ? "flat" : kind == 1 ? "curled" : "keystoned", amount,
           outliers ? " with outliers" : "", r->cam.fx, r->rms_px, r->local_noise_px);
    for (v = 0; v < s->n_views; v++)
        printf(" %.2f%s", r->views[v].excess, (r->inconsistent_views >> v) & 1u ? "*" : "");
    printf("\n");
}

/*
 * Four views, 0.1 px noise. Flat: every view's residual variance is the
 * local noise's (excess 1 within its sampling spread, sqrt(2/240) = 9%),
 * nothing flagged. A sheet sagging by 2% of its width (a curl the eye
 * would call slight): the residuals are 3.5 times the noise, every view
 * is flagged. A screen keystoned by 2% (one side 2% shorter, all sides
 * straight, so no single view shows it): the views disagree about the
 * rectangle and those that show it most are named.
 */
static void a_curled_or_keystoned_target_is_flagged(void **state)
{
    rectcal_result_t r;
    scene_t s;
    int v;
    (void)state;
    scene_four(&s, 0.1);
    solve_bent(&r, &s, 0, 0.0, 0);
    assert_int_equal(r.inconsistent_views, 0);
    assert_false(r.warnings & (1u << RECTCAL_WARN_TARGET_NOT_FLAT));
    for (v = 0; v < 4; v++)
        assert_near(r.views[v].excess, 1.0, 0.3, "excess of a flat view");
    assert_rel(r.local_noise_px, 0.1, 0.1, "local noise");

    solve_bent(&r, &s, 1, 0.02, 0);
    assert_int_equal(r.inconsistent_views, 0xf);
    assert_true(r.warnings & (1u << RECTCAL_WARN_TARGET_NOT_FLAT));
    assert_rel(r.local_noise_px, 0.1, 0.15, "local noise is blind to the curl");
    assert_int_equal(r.dropped_views, 0); /* a bent target is not one view's fault */

    solve_bent(&r, &s, 2, 0.02, 0);
    assert_true(r.inconsistent_views != 0);
    assert_true(r.warnings & (1u << RECTCAL_WARN_TARGET_NOT_FLAT));
    assert_int_equal(r.dropped_views, 0);
    assert_false(r.warnings & (1u << RECTCAL_WARN_DROPPED_VIEW));
}

/*
 * The same four views with outlying points (every 37th point thrown 10 px:
 * the automatic robust stage runs, warning outliers). The target test is
 * then taken over the inliers (points the Cauchy loss weighs >= 1/2; the
 * second differences over triples of them, lib/refine.c): the outliers
 * neither hide the misfit (the loss down-weights it in sum w r^2) nor
 * inflate the local noise (a point 10 px off makes second differences of
 * 10-20 px). Flat: excess 1 within its spread, nothing flagged. Curled by
 * 2%: every view flagged. Keystoned by 2%: flagged (before: f +12% and
 * only the warning outliers). The leave-one-view-out check, run on the
 * outliers' evidence, drops no view the target test flags, nor one whose
 * removal leaves the others flagged: nothing is dropped, the warning
 * stays.
 */
static void a_bent_target_with_outliers_is_still_flagged(void **state)
{
    rectcal_result_t r;
    scene_t s;
    int v;
    (void)state;
    scene_four(&s, 0.1);
    solve_bent(&r, &s, 0, 0.0, 1);
    assert_true(r.warnings & (1u << RECTCAL_WARN_OUTLIERS));
    assert_int_equal(r.inconsistent_views, 0);
    assert_false(r.warnings & (1u << RECTCAL_WARN_TARGET_NOT_FLAT));
    for (v = 0; v < 4; v++)
        assert_near(r.views[v].excess, 1.0, 0.3, "excess of a flat view with outliers");
    assert_rel(r.local_noise_px, 0.1, 0.15, "local noise of the inliers");

    solve_bent(&r, &s, 1, 0.02, 1);
    assert_true(r.warnings & (1u << RECTCAL_WARN_OUTLIERS));
    assert_int_equal(r.inconsistent_views, 0xf);
    assert_true(r.warnings & (1u << RECTCAL_WARN_TARGET_NOT_FLAT));
    assert_rel(r.local_noise_px, 0.1, 0.15, "local noise of the inliers, blind to the curl");
    assert_int_equal(r.dropped_views, 0);

    solve_bent(&r, &s, 2, 0.02, 1);
    assert_true(r.warnings & (1u << RECTCAL_WARN_OUTLIERS));
    assert_true(r.inconsistent_views != 0);
    assert_true(r.warnings & (1u << RECTCAL_WARN_TARGET_NOT_FLAT));
    assert_int_equal(r.dropped_views, 0);
    assert_false(r.warnings & (1u << RECTCAL_WARN_DROPPED_VIEW));
}

/*
 * Why the leave-one-view-out check (lib/views.c) never drops a view the
 * target test flags: the screen keystoned by 2% above, its four
 * views each left out in turn (rectcal_refine_leave_one_out). The others'
 * calibration misses one view far more than the rest, the others then fit
 * at the noise, consistently, and their f is several percent off: a drop
 * would hide the defect (the warning target_not_flat gone) instead of
 * curing it; that view is the one the target test flags most. With
 * outlying points as well (every 37th point thrown 10 px: the robust
 * stage's evidence, so the check runs) the target test, on the inliers,
 * still flags views (before: none, the Cauchy loss down-weighting the
 * keystone's misfit and the outliers inflating the local noise), and
 * nothing is dropped: the warning target_not_flat stays.
 */
static void a_bent_target_is_not_cured_by_dropping_a_view(void **state)
{
    static double pts[4][4 * 60 * 2];
    rectcal_view_t views[4];
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_result_t r;
    rectcal_refine_loo_t loo;
    rectcal_view_t others[3];
    scene_rng_t rng;
    scene_t s;
    cs_engine_t e;
    size_t ws = rectcal_refine_work_size(4);
    void *work = malloc(ws);
    double q_max = 0.0, q_next = 0.0, f_without = 0.0;
    int v, j, worst = -1;
    (void)state;
    assert_non_null(work);
    scene_four(&s, 0.1);
    scene_rng_seed(&rng, 5);
    for (v = 0; v < 4; v++)
        sample_bent(pts[v], &views[v], &s, v, 2, 0.02, &rng);
    assert_non_null(cs_engine(&e, 4, 60));
    p.force = 1;
    assert_status(rectcal_calib_solve(e.calib, &r, views, 4, s.width, s.height, &p), RECTCAL_OK);
    assert_true(r.warnings & (1u << RECTCAL_WARN_TARGET_NOT_FLAT));
    assert_int_equal(r.left_out_checked, 0);
    for (v = 0; v < 4; v++) {
        double q;
        assert_status(rectcal_refine_leave_one_out(&loo, &r, views, 4, v, 0u, others, &p, work, ws),
                      RECTCAL_OK);
        q = loo.miss_px / loo.noise_px;
        printf("keystoned, view %d left out: it misses by %.3f px, %.1f times the others' noise "
               "%.3f px; their f %.1f (truth %.1f), %d of them flagged\n",
               v, loo.miss_px, q, loo.noise_px, loo.fx, s.cam.fx, loo.n_inconsistent);
        if (q > q_max) {
            q_next = q_max;
            q_max = q;
            worst = v;
            f_without = loo.fx;
            j = loo.n_inconsistent;
        } else if (q > q_next) {
            q_next = q;
        }
    }
    /* The rule would single the worst view out, and the others would look
     * fine; but the target test flags it in the fit of all. */
    assert_true(q_max >= p.drop_view_ratio && q_max >= 3.0 * q_next);
    assert_int_equal(j, 0);
    assert_true((r.inconsistent_views >> worst) & 1u);
    assert_true(fabs(f_without - s.cam.fx) > 0.02 * s.cam.fx);
    printf("without view %d: f %+.1f%%: so a flagged view is never dropped\n", worst,
           100.0 * (f_without - s.cam.fx) / s.cam.fx);

    /* Outlying points as well: the check's evidence, but the target test
     * (on the inliers under the robust stage's loss) still flags views. */
    for (v = 0; v < 4; v++)
        throw_every_37th(pts[v], 4 * 60);
    assert_status(rectcal_calib_solve(e.calib, &r, views, 4, s.width, s.height, &p), RECTCAL_OK);
    printf("keystoned with outliers: f %.1f, inconsistent %#x, excess", r.cam.fx,
           r.inconsistent_views);
    for (v = 0; v < 4; v++)
        printf(" %.2f", r.views[v].excess);
    printf(", left-out ratios");
    for (v = 0; v < 4; v++)
        printf(" %.2f", r.views[v].left_out_ratio);
    printf(", dropped %#x\n", r.dropped_views);
    assert_true(r.warnings & (1u << RECTCAL_WARN_OUTLIERS));
    assert_true(r.inconsistent_views != 0);
    assert_true(r.warnings & (1u << RECTCAL_WARN_TARGET_NOT_FLAT));
    assert_true(r.left_out_checked);
    assert_int_equal(r.dropped_views, 0);
    cs_engine_free(&e);
    free(work);
}

/*
 * The views' jackknife after a drop refits the others with the dropped
 * view excluded (rectcal_refine_others' mask): that must be the refit of
 * the views without it, bit for bit. Five random views, 0.2 px noise,
 * clean (least squares) and with 3% of the points thrown 5-20 px (the
 * automatic robust stage's Cauchy loss, which the refits keep); every
 * pair of a view left out j and a view excluded k: the same out as the
 * views array without k and r with view k removed (r.views[] without it,
 * n_views - 1) give, left_out j's index there.
 */
static void an_excluded_view_is_as_if_it_were_not_there(void **state)
{
    enum { N = 5 };
    size_t ws = rectcal_refine_work_size(N);
    void *work = malloc(ws);
    rectcal_view_t others[N], fewer[N];
    int pass;
    (void)state;
    assert_non_null(work);
    for (pass = 0; pass < 2; pass++) {
        rectcal_calib_params_t p = rectcal_calib_params_default();
        rectcal_result_t r, rk;
        rectcal_refine_loo_t a, b;
        scene_rng_t rng;
        scene_t s;
        cs_obs_t o;
        cs_engine_t e;
        int v, side, i, j, k, m, pairs = 0;
        scene_base(&s, N, 0.2, 30);
        scene_rng_seed(&rng, 4242);
        for (v = 0; v < N; v++)
            cs_random_view(&s, v, &rng, 25.0, 50.0);
        assert_int_equal(cs_sample(&o, &s, 4243), 0);
        for (v = 0; v < N && pass == 1; v++)
            for (side = 0; side < 4; side++)
                for (i = 0; i < o.views[v].n[side]; i++)
                    if (scene_rng_uniform(&rng) < 0.03) {
                        double *q = (double *)o.views[v].pts[side] + 2 * i;
                        double t = cs_uniform(&rng, 0, 2 * CS_PI), d = cs_uniform(&rng, 5, 20);
                        q[0] += d * cos(t);
                        q[1] += d * sin(t);
                    }
        assert_non_null(cs_engine(&e, N, 30));
        p.jackknife_min_views = 0;
        assert_status(rectcal_calib_solve(e.calib, &r, o.views, N, s.width, s.height, &p),
                      RECTCAL_OK);
        assert_int_equal(r.method, RECTCAL_METHOD_REFINED);
        assert_int_equal(r.dropped_views, 0);
        /* the clean pass by least squares, the other under the robust stage's loss */
        assert_int_equal(r.robust_loss_px > 0.0, pass == 1);
        for (k = 0; k < N; k++) {
            rk = r;
            for (v = m = 0; v < N; v++)
                if (v != k) {
                    fewer[m] = o.views[v];
                    rk.views[m++] = r.views[v];
                }
            rk.n_views = N - 1;
            for (j = 0; j < N; j++) {
                if (j == k)
                    continue;
                assert_status(rectcal_refine_others(&a, &r, o.views, N, j, 1u << k, others, &p,
                                                    work, ws),
                              RECTCAL_OK);
                assert_status(rectcal_refine_others(&b, &rk, fewer, N - 1, j - (j > k), 0u,
                                                    others, &p, work, ws),
                              RECTCAL_OK);
                if (memcmp(&a, &b, sizeof(a)) != 0)
                    fail_msg("%s, view %d left out, %d excluded: fx %.17g against %.17g, u0 "
                             "%.17g against %.17g, converged %d and %d",
                             pass ? "outliers" : "clean", j, k, a.fx, b.fx, a.u0, b.u0,
                             a.converged, b.converged);
                pairs++;
            }
        }
        printf("%s: %d pairs (left out, excluded), the refit with the mask equal bit for bit "
               "to the refit without the excluded view (last fx %.6f)\n",
               pass ? "3% of the points thrown, Cauchy loss" : "clean, least squares", pairs,
               a.fx);
        assert_int_equal(pairs, N * (N - 1));
        cs_engine_free(&e);
        cs_free(&o);
    }
    free(work);
}

/* ---- a view the others disagree with ------------------------------------------------------------ */

/* The second half of side `side` of view v moved off the side by 2-3 px
 * along its normal, each point with a random sign: a corner detector that
 * misread half a side (as opencv-left's left02 in tests/data, about 2 px). */
static void corrupt_half_side(cs_obs_t *o, int v, int side, scene_rng_t *rng)
{
    double *q = (double *)o->views[v].pts[side];
    int n = o->views[v].n[side], j;
    double du = q[2 * (n - 1)] - q[0], dv = q[2 * (n - 1) + 1] - q[1], len = hypot(du, dv);
    for (j = n / 2; j < n; j++) {
        double m = cs_uniform(rng, 2.0, 3.0) * (scene_rng_uniform(rng) < 0.5 ? -1.0 : 1.0);
        q[2 * j] += m * -dv / len;
        q[2 * j + 1] += m * du / len;
    }
}

/*
 * Three and four views of nine points per side (a chessboard's corner
 * rows), 0.1 px noise, one view's side DA misread on half its length, 12
 * scenes each. The automatic robust stage finds outliers, so the
 * leave-one-view-out check (lib/views.c) runs.
 *   - Three views: the two others (least squares, as two views are fitted)
 *     miss the misread view by 5.7-9.1 times their noise. It is dropped where
 *     it stands out (measured: 5 of 12; elsewhere the pair of it and a
 *     good view has a calibration the other good view misses by 3.7-8.6 times
 *     too, and the rule keeps every view); then it is named (dropped_views,
 *     warning dropped_view), its left_out_* and its residual under the
 *     final calibration reported (the same as rectcal_calib_check_view
 *     gives), and the calibration is the others'. A good view is never
 *     dropped.
 *   - Four views: measured as the fit measures (the Cauchy loss of the
 *     robust stage), the misread points are down-weighted there too and no
 *     view misses the others' calibration by more than 2 times their
 *     noise: nothing is dropped.
 * Every calibration with the view dropped, and every one of four views,
 * lies within 4 of its sigmas of the truth (three views keeping the
 * misread one can miss by more: seed 3, u0 4.2 sigmas off, where no view
 * stands out: left-out ratios 5.7, 4.5, 3.7).
 */
/*
 * The same views in the orders that put the dropped view (index bad of r)
 * second and last: the same calibration (to 1e-9 relative), the drop's bit
 * and the per-view results moving with the view, the others' bitmasks
 * (redundant, inconsistent) following their views.
 */
static void the_drop_follows_the_view_in_any_order(const cs_engine_t *e, const rectcal_view_t *views,
                                                   int n, int bad, const scene_t *s,
                                                   const rectcal_calib_params_t *p,
                                                   const rectcal_result_t *r)
{
    int at;
    for (at = 1; at < n; at++) {
        rectcal_view_t moved[SCENE_MAX_VIEWS];
        int from[SCENE_MAX_VIEWS], v, k;
        rectcal_result_t q;
        for (v = 0, k = 0; v < n; v++) /* the others in their order, bad inserted at at */
            if (v != bad)
                from[k < at ? k : k + 1] = v, k++;
        from[at] = bad;
        for (v = 0; v < n; v++)
            moved[v] = views[from[v]];
        assert_status(rectcal_calib_solve(e->calib, &q, moved, n, s->width, s->height, p),
                      RECTCAL_OK);
        printf("the dropped view moved to %d: f %.9f (was %.9f), dropped %#x\n", at, q.cam.fx,
               r->cam.fx, q.dropped_views);
        assert_int_equal(q.dropped_views, 1u << at);
        assert_near(q.cam.fx, r->cam.fx, 1e-9 * r->cam.fx, "fx in another order");
        assert_near(q.cam.u0, r->cam.u0, 1e-9 * r->cam.fx, "u0 in another order");
        assert_near(q.cam.v0, r->cam.v0, 1e-9 * r->cam.fx, "v0 in another order");
        for (v = 0; v < n; v++) {
            assert_near(q.views[v].rms_px, r->views[from[v]].rms_px, 1e-9, "a view's rms");
            assert_near(q.views[v].left_out_ratio, r->views[from[v]].left_out_ratio, 1e-6,
                        "a view's left-out ratio");
            assert_int_equal((q.redundant_views >> v) & 1u, (r->redundant_views >> from[v]) & 1u);
            assert_int_equal((q.inconsistent_views >> v) & 1u,
                             (r->inconsistent_views >> from[v]) & 1u);
        }
    }
}

static void a_view_with_half_a_side_misread_is_dropped(void **state)
{
    static const int n_views[2] = {3, 4};
    int c;
    (void)state;
    for (c = 0; c < 2; c++) {
        int bad = c == 0 ? 0 : 2, seed, dropped = 0, checked = 0;
        double q_max = 0.0;
        for (seed = 1; seed <= 12; seed++) {
            rectcal_calib_params_t p = rectcal_calib_params_default();
            rectcal_result_t r;
            rectcal_view_result_t vr;
            scene_rng_t rng;
            scene_t s;
            cs_obs_t o;
            cs_engine_t e;
            int v;
            scene_four(&s, 0.1);
            s.n_views = n_views[c];
            s.points_per_side = 9;
            assert_int_equal(cs_sample(&o, &s, 40 + (uint64_t)seed), 0);
            scene_rng_seed(&rng, 60 + (uint64_t)seed);
            corrupt_half_side(&o, bad, 3, &rng);
            assert_non_null(cs_engine(&e, s.n_views, 9));
            assert_status(rectcal_calib_solve(e.calib, &r, o.views, s.n_views, s.width, s.height,
                                              &p),
                          RECTCAL_OK);
            printf("%d views, seed %2d, view %d misread: f %.2f (sigma %.2f), u0 %.1f v0 %.1f, "
                   "left-out ratios",
                   s.n_views, seed, bad, r.cam.fx, r.sigma.fx, r.cam.u0, r.cam.v0);
            for (v = 0; v < s.n_views; v++)
                printf(" %.2f", r.views[v].left_out_ratio);
            printf("; dropped %#x; target test %#x\n", r.dropped_views, r.inconsistent_views);
            checked += r.left_out_checked;
            assert_int_equal(r.n_views, s.n_views);
            assert_true(r.dropped_views == 0 || r.dropped_views == 1u << bad);
            if (r.dropped_views || c == 1)
                check_within_sigmas(&r, &s, 4.0);
            for (v = 0; v < s.n_views; v++)
                if (v != bad && r.views[v].left_out_ratio > q_max)
                    q_max = r.views[v].left_out_ratio;
            if (c == 1 && r.views[bad].left_out_ratio > q_max)
                q_max = r.views[bad].left_out_ratio;
            if (r.dropped_views) {
                if (dropped == 0)
                    the_drop_follows_the_view_in_any_order(&e, o.views, s.n_views, bad, &s, &p,
                                                           &r);
                dropped++;
                assert_true(r.warnings & (1u << RECTCAL_WARN_DROPPED_VIEW));
                assert_true(r.views[bad].left_out_ratio >= p.drop_view_ratio);
                for (v = 0; v < s.n_views; v++)
                    if (v != bad)
                        assert_true(r.views[v].left_out_ratio <
                                    r.views[bad].left_out_ratio / 3.0);
                /* the dropped view, checked against the calibration as a held-out one */
                assert_status(rectcal_calib_check_view(e.calib, &vr, &o.views[bad], &r, s.width,
                                                       s.height, &p),
                              RECTCAL_OK);
                assert_near(r.views[bad].rms_px, vr.rms_px, 1e-6, "the dropped view's rms");
                assert_true(r.views[bad].rms_px > 4.0 * r.noise_px);
                assert_int_equal(r.views[bad].n_points, 4 * 9);
                assert_true(r.views[bad].has_pose);
                assert_near(r.noise_px, 0.1, 0.03, "the others' noise");
            } else {
                assert_false(r.warnings & (1u << RECTCAL_WARN_DROPPED_VIEW));
            }
            cs_engine_free(&e);
            cs_free(&o);
        }
        printf("%d views: checked in %d of 12 scenes, the misread view dropped in %d; largest "
               "left-out ratio of %s %.2f\n",
               n_views[c], checked, dropped, c == 0 ? "a good view" : "any view", q_max);
        assert_true(checked >= 10);
        if (c == 0)
            assert_true(dropped >= 4);
        else
            assert_true(dropped == 0 && q_max < 2.0);
    }
}

/*
 * A view from elsewhere: five views of one camera's scene (scene_random),
 * one of them replaced by the same pose through a camera of 1.8 times
 * the focal length (put_stranger). The fit of all bends to hold it, the
 * target test flags every view and the noise is 5.5 times the local, so
 * rectcal_views_drop_view (which never drops a flagged view) cannot tell
 * it out; the others solved afresh without it are clean, without any
 * other view they are not (rectcal_views_drop_stranger). It is dropped,
 * the calibration lands within 4 sigma of the truth, and in other orders
 * the drop follows it. Without the check (drop_view_ratio 0) every view
 * is flagged and the views disagree by more than the limit (refused,
 * check_views, unless forced); with four views (three others, which a bent target can fit:
 * lib/views.c, STRANGER_MIN_OTHERS) nothing is dropped and the views stay
 * flagged.
 * The rates over scenes, and bent targets never cured so:
 * tests/slow/slow_drop.c.
 */
static void a_view_from_another_camera_is_dropped(void **state)
{
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_result_t r;
    scene_rng_t rng;
    scene_t s;
    cs_obs_t o, o2;
    cs_engine_t e;
    const int bad = 1;
    int v;
    (void)state;
    scene_rng_seed(&rng, 2001);
    assert_int_equal(scene_random(&s, 5, 0.1, 60, &rng), 0);
    assert_int_equal(cs_sample(&o, &s, 1), 0);
    put_stranger(&o, &o2, &s, bad, 1, 8);
    assert_non_null(cs_engine(&e, 5, 60));

    assert_status(rectcal_calib_solve(e.calib, &r, o.views, 5, s.width, s.height, &p), RECTCAL_OK);
    print_result("a stranger among five", &r);
    printf("dropped %#x, inconsistent %#x, left-out ratios", r.dropped_views,
           r.inconsistent_views);
    for (v = 0; v < 5; v++)
        printf(" %.2f", r.views[v].left_out_ratio);
    printf("\n");
    assert_int_equal(r.n_views, 5);
    assert_int_equal(r.dropped_views, 1u << bad);
    assert_true(r.warnings & (1u << RECTCAL_WARN_DROPPED_VIEW));
    assert_false(r.warnings & (1u << RECTCAL_WARN_TARGET_NOT_FLAT));
    assert_int_equal(r.inconsistent_views, 0);
    assert_true(r.left_out_checked);
    assert_true(r.views[bad].left_out_ratio >= p.drop_view_ratio);
    assert_true(r.views[bad].rms_px > 10.0 * r.noise_px);
    assert_true(r.views[bad].has_pose);
    assert_near(r.noise_px, 0.1, 0.03, "the others' noise");
    check_within_sigmas(&r, &s, 4.0);
    the_drop_follows_the_view_in_any_order(&e, o.views, 5, bad, &s, &p, &r);

    p.drop_view_ratio = 0.0;
    assert_status(rectcal_calib_solve(e.calib, &r, o.views, 5, s.width, s.height, &p),
                  RECTCAL_ERR_UNDERDETERMINED);
    assert_int_equal(r.advice, RECTCAL_ADVICE_CHECK_VIEWS);
    assert_true(r.warnings & (1u << RECTCAL_WARN_JACKKNIFE_SHORT));
    p.force = 1;
    assert_status(rectcal_calib_solve(e.calib, &r, o.views, 5, s.width, s.height, &p), RECTCAL_OK);
    print_result("the same, no drop, forced", &r);
    printf("noise %.3f px, %.1f times the local noise %.3f px\n", r.noise_px,
           r.noise_px / r.local_noise_px, r.local_noise_px);
    assert_true(r.noise_px > 3.0 * r.local_noise_px);
    assert_int_equal(r.inconsistent_views, 0x1f);
    assert_int_equal(r.dropped_views, 0);
    assert_true(r.warnings & (1u << RECTCAL_WARN_TARGET_NOT_FLAT));

    p = rectcal_calib_params_default();
    p.force = 1;
    assert_status(rectcal_calib_solve(e.calib, &r, o.views + 1, 4, s.width, s.height, &p),
                  RECTCAL_OK);
    print_result("the stranger among four", &r);
    printf("inconsistent %#x\n", r.inconsistent_views);
    assert_int_equal(r.dropped_views, 0);
    assert_true(r.warnings & (1u << RECTCAL_WARN_TARGET_NOT_FLAT));
    cs_engine_free(&e);
    cs_free(&o);
    cs_free(&o2);
}

/* n views of scene_random (seed, 0.1 px, 60 points a side), views a and
 * b through 1.8 times the focal length (put_stranger: o2, o3 hold their
 * points), and an engine for them (free_two_strangers after). */
static void scene_two_strangers(scene_t *s, cs_obs_t *o, cs_obs_t *o2, cs_obs_t *o3,
                                cs_engine_t *e, uint64_t seed, int n, int a, int b)
{
    scene_rng_t rng;
    scene_rng_seed(&rng, seed);
    assert_int_equal(scene_random(s, n, 0.1, 60, &rng), 0);
    assert_int_equal(cs_sample(o, s, 1), 0);
    put_stranger(o, o2, s, a, 1, 8);
    put_stranger(o, o3, s, b, 1, 9);
    assert_non_null(cs_engine(e, n, 60));
}

static void free_two_strangers(cs_obs_t *o, cs_obs_t *o2, cs_obs_t *o3, cs_engine_t *e)
{
    cs_engine_free(e);
    cs_free(o);
    cs_free(o2);
    cs_free(o3);
}

/*
 * Two views from elsewhere among eight (scene_random, seed 5008, 0.1 px;
 * views 1 and 6 through 1.8 times the focal length): no single view's
 * others are clean (the other stranger stays among them), so the pairs of
 * the four views whose others fit best are left out in turn
 * (lib/views.c, drop_pair); the rest of views 1 and 6 alone is clean and
 * at the local noise, and both are dropped; the calibration of the six
 * lands within 4 sigma of the truth. Without the checks (drop_view_ratio
 * 0) the fit of all bends, f off by more than 5%, every view flagged.
 */
static void two_views_from_elsewhere_are_dropped(void **state)
{
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_result_t r;
    scene_t s;
    cs_obs_t o, o2, o3;
    cs_engine_t e;
    int v;
    (void)state;
    scene_two_strangers(&s, &o, &o2, &o3, &e, 5008, 8, 1, 6);
    assert_status(rectcal_calib_solve(e.calib, &r, o.views, 8, s.width, s.height, &p), RECTCAL_OK);
    print_result("two strangers among eight", &r);
    printf("dropped %#x, flagged %#x, noise %.3f px (local %.3f), left-out ratios", r.dropped_views,
           r.inconsistent_views, r.noise_px, r.local_noise_px);
    for (v = 0; v < 8; v++)
        printf(" %.2f", r.views[v].left_out_ratio);
    printf("\n");
    assert_int_equal(r.n_views, 8);
    assert_int_equal(r.dropped_views, (1u << 1) | (1u << 6));
    assert_true(r.warnings & (1u << RECTCAL_WARN_DROPPED_VIEW));
    assert_false(r.warnings & (1u << RECTCAL_WARN_TARGET_NOT_FLAT));
    assert_int_equal(r.inconsistent_views, 0);
    assert_true(r.left_out_checked);
    for (v = 0; v < 8; v++)
        if (v == 1 || v == 6) {
            assert_true(r.views[v].left_out_ratio >= p.drop_view_ratio);
            assert_true(r.views[v].has_pose && r.views[v].rms_px > 10.0 * r.noise_px);
        }
    assert_near(r.noise_px, 0.1, 0.03, "the rest's noise");
    check_within_sigmas(&r, &s, 4.0);

    p.drop_view_ratio = 0.0;
    assert_status(rectcal_calib_solve(e.calib, &r, o.views, 8, s.width, s.height, &p),
                  RECTCAL_ERR_UNDERDETERMINED);
    printf("the same, no drop: %s, f %.1f (%+.1f%%), flagged %#x\n", rectcal_status_name(r.status),
           r.cam.fx, 100.0 * (r.cam.fx - s.cam.fx) / s.cam.fx, r.inconsistent_views);
    assert_true(fabs(r.cam.fx - s.cam.fx) > 0.05 * s.cam.fx);
    assert_int_equal(r.inconsistent_views, 0xff);
    free_two_strangers(&o, &o2, &o3, &e);
}

/*
 * Two views from elsewhere among seven (scene_random, seed 5009, 0.1 px;
 * views 1 and 5 through 1.8 times the focal length) that the check for
 * views from elsewhere cannot tell out (no single view's others and no
 * pair's rest are clean): the fit of all bends (f +24%) with every view
 * flagged while the Jacobian's sigma of f says 0.54%. The views' jackknife
 * measures the spread (12.1% in f, views_disagree), and a calibration
 * whose views disagree by more than max_rel_sigma_f (5%) is refused as
 * the Jacobian's would be (lib/views.c, rectcal_views_refuse_disagreeing):
 * underdetermined, advice check_views, the calibration's numbers kept
 * beside the jackknife's sigma and the flagged views, so that the message
 * can say by how much. Forced, it is reported with the warnings forced
 * and views_disagree.
 */
static void views_that_disagree_beyond_the_limit_are_refused(void **state)
{
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_result_t r, forced;
    scene_t s;
    cs_obs_t o, o2, o3;
    cs_engine_t e;
    double jk;
    (void)state;
    scene_two_strangers(&s, &o, &o2, &o3, &e, 5009, 7, 1, 5);

    assert_status(rectcal_calib_solve(e.calib, &r, o.views, 7, s.width, s.height, &p),
                  RECTCAL_ERR_UNDERDETERMINED);
    jk = r.sigma_jackknife.fx / r.cam.fx;
    printf("two strangers among seven: %s, f %.2f (%+.1f%%), sigma of f %.2f%% (Jacobian), "
           "%.2f%% (jackknife), flagged %#x, advice %s\n",
           rectcal_status_name(r.status), r.cam.fx, 100.0 * (r.cam.fx - s.cam.fx) / s.cam.fx,
           100.0 * r.rel_sigma[RECTCAL_PARAM_FX], 100.0 * jk, r.inconsistent_views,
           rectcal_advice_name(r.advice));
    assert_int_equal(r.status, RECTCAL_ERR_UNDERDETERMINED);
    assert_int_equal(r.advice, RECTCAL_ADVICE_CHECK_VIEWS);
    assert_int_equal(r.weakest, RECTCAL_PARAM_FX);
    assert_true(r.has_sigma && r.has_jackknife);
    assert_true(r.rel_sigma[RECTCAL_PARAM_FX] < p.max_rel_sigma_f); /* not the Jacobian's */
    assert_true(jk > p.max_rel_sigma_f);
    assert_true(r.warnings & (1u << RECTCAL_WARN_VIEWS_DISAGREE));
    assert_false(r.warnings & (1u << RECTCAL_WARN_FORCED));
    assert_int_equal(r.inconsistent_views & 0x22u, 0x22u);
    assert_true(fabs(r.cam.fx - s.cam.fx) > 0.05 * s.cam.fx); /* what it would have said */
    assert_int_equal(r.dropped_views, 0);

    p.force = 1;
    assert_status(rectcal_calib_solve(e.calib, &forced, o.views, 7, s.width, s.height, &p),
                  RECTCAL_OK);
    assert_true(forced.warnings & (1u << RECTCAL_WARN_FORCED));
    assert_true(forced.warnings & (1u << RECTCAL_WARN_VIEWS_DISAGREE));
    assert_true(forced.has_jackknife);
    assert_true(forced.cam.fx == r.cam.fx && forced.cam.u0 == r.cam.u0);
    assert_true(forced.sigma_jackknife.fx == r.sigma_jackknife.fx);
    assert_int_equal(forced.inconsistent_views, r.inconsistent_views);

    /* a looser limit holds it, as it would the Jacobian's sigma */
    p = rectcal_calib_params_default();
    p.max_rel_sigma_f = 1.1 * jk;
    assert_status(rectcal_calib_solve(e.calib, &forced, o.views, 7, s.width, s.height, &p),
                  RECTCAL_OK);
    assert_false(forced.warnings & (1u << RECTCAL_WARN_FORCED));
    free_two_strangers(&o, &o2, &o3, &e);
}

/*
 * A view that alone pins f down (four views 3-6 degrees from frontal, one
 * tilted 25-40 degrees; seed 904, 0.2 px) makes the jackknife large, 4.7%
 * in f with the Jacobian's 0.51%, views_disagree, while the calibration
 * is sound (f within 0.5%): the tilted view's sigma_gain is 7, and the
 * spread the views' gains explain puts the refusal's threshold far above.
 * Under a limit of 4% (below the jackknife's sigma) it is still a
 * calibration.
 */
static void a_view_that_alone_pins_f_is_no_disagreement(void **state)
{
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_result_t r;
    scene_rng_t rng;
    scene_t s;
    cs_obs_t o;
    cs_engine_t e;
    int v;
    (void)state;
    scene_rng_seed(&rng, 904);
    scene_base(&s, 5, 0.2, 40);
    for (v = 0; v < 4; v++)
        scene_view(&s, v, cs_uniform(&rng, -20, 20), cs_uniform(&rng, 3, 6),
                   cs_uniform(&rng, 0, 360), cs_uniform(&rng, 0.45, 0.6),
                   cs_uniform(&rng, -0.1, 0.1), cs_uniform(&rng, -0.1, 0.1));
    scene_view(&s, 4, cs_uniform(&rng, -20, 20), cs_uniform(&rng, 25, 40), 90, 0.5, 0, 0);
    assert_int_equal(cs_sample(&o, &s, 5), 0);
    assert_non_null(cs_engine(&e, 5, 40));
    p.max_rel_sigma_f = 0.04;
    assert_status(rectcal_calib_solve(e.calib, &r, o.views, 5, s.width, s.height, &p), RECTCAL_OK);
    printf("four nearly frontal views and one tilted: f %+.2f%%, sigma of f %.2f%% (Jacobian), "
           "%.2f%% (jackknife), the tilted view's sigma_gain %.2f\n",
           100.0 * (r.cam.fx - s.cam.fx) / s.cam.fx, 100.0 * r.rel_sigma[RECTCAL_PARAM_FX],
           100.0 * r.sigma_jackknife.fx / r.cam.fx, r.views[4].sigma_gain);
    assert_true(r.has_jackknife && r.sigma_jackknife.fx > p.max_rel_sigma_f * r.cam.fx);
    assert_true(r.warnings & (1u << RECTCAL_WARN_VIEWS_DISAGREE));
    assert_false(r.warnings & (1u << RECTCAL_WARN_FORCED));
    assert_true(r.views[4].sigma_gain > 3.0);
    assert_near(r.cam.fx, s.cam.fx, 0.01 * s.cam.fx, "f");
    cs_engine_free(&e);
    cs_free(&o);
}

/*
 * Where the check for a view from elsewhere runs and drops nothing (a
 * sheet curled by 5% among five views: views flagged, the noise above 3
 * times the local, no view whose others alone are clean), the result is
 * the one without any check (drop_view_ratio 0: the leave-one-view-out
 * check does not run here either, the robust stage having found no
 * outliers), to the byte: the check's solves were scratch.
 */
static void a_check_that_drops_nothing_leaves_the_result_as_it_was(void **state)
{
    static double pts[5][4 * 60 * 2];
    rectcal_view_t views[5];
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_result_t *with = calloc(1, sizeof(*with)), *without = calloc(1, sizeof(*without));
    scene_rng_t rng;
    scene_t s;
    cs_engine_t e;
    int v;
    (void)state;
    assert_non_null(with);
    assert_non_null(without);
    scene_rng_seed(&rng, 1003);
    assert_int_equal(scene_random(&s, 5, 0.1, 60, &rng), 0);
    for (v = 0; v < 5; v++)
        sample_bent(pts[v], &views[v], &s, v, 1, 0.05, &rng);
    assert_non_null(cs_engine(&e, 5, 60));
    p.force = 1;
    assert_status(rectcal_calib_solve(e.calib, with, views, 5, s.width, s.height, &p), RECTCAL_OK);
    printf("curled 5%%, five views: f %.1f, flagged %#x, noise %.3f px (local %.3f), dropped %#x, "
           "left_out_checked %d\n",
           with->cam.fx, with->inconsistent_views, with->noise_px, with->local_noise_px,
           with->dropped_views, with->left_out_checked);
    assert_true(with->inconsistent_views != 0 && with->noise_px > 3.0 * with->local_noise_px);
    assert_false(with->warnings & (1u << RECTCAL_WARN_OUTLIERS));
    assert_int_equal(with->dropped_views, 0);
    p.drop_view_ratio = 0.0;
    assert_status(rectcal_calib_solve(e.calib, without, views, 5, s.width, s.height, &p),
                  RECTCAL_OK);
    assert_memory_equal(with, without, sizeof(*with));
    cs_engine_free(&e);
    free(with);
    free(without);
}

/*
 * Where no view is to blame, nothing is dropped: 3 and 4 random views,
 * 0.2 px noise, 3% of the points of every view thrown 5-20 px (the robust
 * stage's evidence, so the check runs), 20 scenes each: nothing is
 * dropped. With four views (the others fitted and the view measured under
 * the Cauchy loss) every left-out ratio stays below 2; with three (two
 * others, least squares, outliers and all) below drop_view_ratio (printed:
 * the largest, 3.5). Clean scenes (no outliers) do not run the check.
 */
static void views_that_agree_are_never_dropped(void **state)
{
    static const int counts[2] = {3, 4};
    int c;
    (void)state;
    for (c = 0; c < 2; c++) {
        double q_max = 0.0, ex_max = 0.0;
        int scene, checked = 0;
        for (scene = 0; scene < 20; scene++) {
            rectcal_calib_params_t p = rectcal_calib_params_default();
            rectcal_result_t r;
            scene_rng_t rng;
            scene_t s;
            cs_obs_t o;
            cs_engine_t e;
            int v, side, j, n = counts[c];
            scene_base(&s, n, 0.2, 30);
            scene_rng_seed(&rng, 900 + 37 * (uint64_t)scene + (uint64_t)n);
            for (v = 0; v < n; v++)
                cs_random_view(&s, v, &rng, 25.0, 50.0);
            assert_int_equal(cs_sample(&o, &s, 77 + (uint64_t)scene), 0);
            assert_non_null(cs_engine(&e, n, 30));
            p.force = 1;
            assert_status(rectcal_calib_solve(e.calib, &r, o.views, n, s.width, s.height, &p),
                          RECTCAL_OK);
            assert_int_equal(r.left_out_checked, 0); /* no evidence */
            for (v = 0; v < n; v++)
                for (side = 0; side < 4; side++)
                    for (j = 0; j < o.views[v].n[side]; j++)
                        if (scene_rng_uniform(&rng) < 0.03) {
                            double *q = (double *)o.views[v].pts[side] + 2 * j;
                            double a = cs_uniform(&rng, 0, 2 * CS_PI), m = cs_uniform(&rng, 5, 20);
                            q[0] += m * cos(a);
                            q[1] += m * sin(a);
                        }
            if (rectcal_calib_solve(e.calib, &r, o.views, n, s.width, s.height, &p) == RECTCAL_OK) {
                assert_int_equal(r.dropped_views, 0);
                if (r.warnings & (1u << RECTCAL_WARN_OUTLIERS)) {
                    for (v = 0; v < n; v++)
                        if (r.views[v].excess > ex_max)
                            ex_max = r.views[v].excess;
                    assert_int_equal(r.inconsistent_views, 0); /* outliers, no bent target */
                }
                checked += r.left_out_checked;
                for (v = 0; v < n && r.left_out_checked; v++)
                    if (r.views[v].left_out_ratio > q_max)
                        q_max = r.views[v].left_out_ratio;
            }
            cs_engine_free(&e);
            cs_free(&o);
        }
        printf("%d views, 20 scenes with 3%% outliers: checked %d, nothing dropped, largest "
               "left-out ratio %.2f, nothing flagged by the target test, largest excess %.2f\n",
               counts[c], checked, q_max, ex_max);
        assert_true(checked >= 15);
        assert_true(q_max < (counts[c] == 3 ? 5.0 : 2.0));
    }
}

/* ---- held-out views ---------------------------------------------------------------------------- */

/*
 * Calibrated from three views, a fourth view of the same camera fits the
 * calibration at the noise level (its pose fitted, nothing else); the same
 * view seen by a camera with a 10% longer focal length does not.
 */
static void a_held_out_view_is_checked_against_the_calibration(void **state)
{
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_result_t r;
    rectcal_view_result_t vr;
    scene_t s, other;
    cs_obs_t o, oo;
    cs_engine_t e;
    (void)state;
    scene_four(&s, 0.2);
    assert_int_equal(cs_sample(&o, &s, 3), 0);
    assert_non_null(cs_engine(&e, 4, 60));
    assert_status(rectcal_calib_solve(e.calib, &r, o.views, 3, s.width, s.height, &p), RECTCAL_OK);
    assert_status(rectcal_calib_check_view(e.calib, &vr, &o.views[3], &r, s.width, s.height, &p),
                  RECTCAL_OK);
    printf("held out, same camera: rms %.3f px (noise %.3f px), tilt %.1f deg\n", vr.rms_px,
           r.noise_px, vr.tilt_deg);
    assert_rel(vr.rms_px, 0.2, 0.15, "held-out rms");
    assert_int_equal(vr.n_points, 240);
    assert_int_equal(vr.relabelled, 0);
    assert_near(vr.tilt_deg, 35.0, 1.0, "held-out tilt");

    other = s;
    other.cam.fx = other.cam.fy = 1.1 * s.cam.fx;
    assert_int_equal(cs_sample(&oo, &other, 3), 0);
    assert_status(rectcal_calib_check_view(e.calib, &vr, &oo.views[3], &r, s.width, s.height, &p),
                  RECTCAL_OK);
    printf("held out, another camera: rms %.3f px\n", vr.rms_px);
    assert_true(vr.rms_px > 3.0 * r.noise_px);

    /* Not a calibration: refused. */
    r.status = RECTCAL_ERR_NO_ROOT;
    assert_status(rectcal_calib_check_view(e.calib, &vr, &o.views[3], &r, s.width, s.height, &p),
                  RECTCAL_ERR_ARGUMENT);
    cs_engine_free(&e);
    cs_free(&o);
    cs_free(&oo);
}

/* ---- views the paper's method cannot use ----------------------------------------------------- */

/*
 * Three tilted views and one facing the camera squarely (its opposite
 * sides parallel in the image). The paper's method refuses the set
 * (parallel_sides, naming the view); the default solves the three
 * without it, then joins it in the refinement, where a frontal view is
 * as good as any (its points still constrain the distortion and, through
 * its pose, the principal point): "ok", the view named in joined_views,
 * within 4 sigma of the truth.
 */
static void a_fronto_parallel_view_is_joined_in_the_refinement(void **state)
{
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_result_t r;
    scene_t s;
    (void)state;
    scene_four(&s, 0.2);
    scene_view(&s, 2, 0, 0, 0, 0.6, 0.02, -0.02);
    p.method = RECTCAL_METHOD_PAPER;
    assert_status(solve_scene(&r, &s, 1, &p), RECTCAL_ERR_PARALLEL_SIDES);
    assert_int_equal(r.bad_view, 2);
    p.method = RECTCAL_METHOD_REFINED;
    assert_status(solve_scene(&r, &s, 1, &p), RECTCAL_OK);
    print_result("a frontal view joined", &r);
    assert_int_equal(r.joined_views, 1u << 2);
    assert_true(r.warnings & (1u << RECTCAL_WARN_JOINED));
    assert_int_equal(r.n_views, 4);
    assert_true(r.views[2].has_pose);
    assert_near(r.views[2].tilt_deg, 0.0, 1.0, "the joined view's tilt");
    assert_rel(r.views[2].rms_px, 0.2, 0.15, "the joined view's rms");
    check_within_sigmas(&r, &s, 4.0);
}

/* ---- what the user knows ------------------------------------------------------------------- */

/*
 * What the user gives is held exactly and has no sigma: the principal
 * point, k1 and the aspect given, then only f, k2 and the poses are
 * refined (n_params = 2 + 6 per view). With the pixel ratio unknown, fx
 * and fy are refined apart (lambda = fx/fy 0.95 here), both within 4
 * sigmas, and lambda gets its sigma.
 */
static void what_the_user_gives_is_held_and_has_no_sigma(void **state)
{
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_result_t r;
    scene_t s;
    (void)state;
    scene_four(&s, 0.2);
    p.fix_principal_point = 1;
    p.u0 = s.cam.u0;
    p.v0 = s.cam.v0;
    p.fix_k = RECTCAL_FIX_K1;
    p.k[0] = s.dist.k[0];
    p.aspect = s.ab / s.bc;
    assert_status(solve_scene(&r, &s, 4, &p), RECTCAL_OK);
    print_result("u0, v0, k1, aspect given", &r);
    assert_int_equal(r.n_params, 2 + 6 * 4);
    assert_near(r.cam.u0, s.cam.u0, 0.0, "u0 as given");
    assert_near(r.cam.v0, s.cam.v0, 0.0, "v0 as given");
    assert_near(r.dist.k[0], s.dist.k[0], 0.0, "k1 as given");
    assert_near(r.aspect, s.ab / s.bc, 0.0, "aspect as given");
    assert_near(r.sigma.u0 + r.sigma.v0 + r.sigma.k[0] + r.sigma.aspect + r.sigma.lambda, 0.0, 0.0,
                "no sigma for what is given");
    assert_true(r.sigma.fx > 0.0 && r.sigma.k[1] > 0.0);
    assert_near(r.cam.fx, s.cam.fx, 4.0 * r.sigma.fx, "f within 4 sigma");

    p = rectcal_calib_params_default();
    p.pixel_ratio_known = 0;
    s.cam.fy = s.cam.fx / 0.95;
    assert_status(solve_scene(&r, &s, 4, &p), RECTCAL_OK);
    print_result("pixel ratio unknown", &r);
    printf("fy %.3f (sigma %.3f), lambda %.6f (sigma %.2g)\n", r.cam.fy, r.sigma.fy, r.lambda,
           r.sigma.lambda);
    assert_true(r.lambda_estimated);
    assert_int_equal(r.n_params, 7 + 6 * 4);
    check_within_sigmas(&r, &s, 4.0);
    assert_near(r.cam.fy, s.cam.fy, 4.0 * r.sigma.fy, "fy within 4 sigma");
    assert_near(r.lambda, 0.95, 4.0 * r.sigma.lambda, "lambda within 4 sigma");
    assert_true(r.sigma.lambda > 0.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(analytic_derivatives_match_central_differences),
        cmocka_unit_test(the_residual_holds_at_any_scale_of_the_pose),
        cmocka_unit_test(paper_scene_refined_to_1e6_px_in_10_steps),
        cmocka_unit_test(paper_scene_with_known_aspect_refines_alike),
        cmocka_unit_test(any_number_of_views_up_to_20),
        cmocka_unit_test(robust_loss_recovers_what_least_squares_does_not),
        cmocka_unit_test(the_robust_fit_stops_at_its_optimum_in_few_steps),
        cmocka_unit_test(automatic_robust_stage_leaves_clean_data_alone),
        cmocka_unit_test(nearly_frontal_views_are_weak_and_ask_for_tilt),
        cmocka_unit_test(views_about_one_axis_ask_for_the_other),
        cmocka_unit_test(an_underdetermined_calibration_is_refused_unless_forced),
        cmocka_unit_test(redundant_views_are_named),
        cmocka_unit_test(a_curled_or_keystoned_target_is_flagged),
        cmocka_unit_test(a_bent_target_with_outliers_is_still_flagged),
        cmocka_unit_test(a_bent_target_is_not_cured_by_dropping_a_view),
        cmocka_unit_test(an_excluded_view_is_as_if_it_were_not_there),
        cmocka_unit_test(a_view_with_half_a_side_misread_is_dropped),
        cmocka_unit_test(a_view_from_another_camera_is_dropped),
        cmocka_unit_test(a_check_that_drops_nothing_leaves_the_result_as_it_was),
        cmocka_unit_test(two_views_from_elsewhere_are_dropped),
        cmocka_unit_test(views_that_disagree_beyond_the_limit_are_refused),
        cmocka_unit_test(a_view_that_alone_pins_f_is_no_disagreement),
        cmocka_unit_test(views_that_agree_are_never_dropped),
        cmocka_unit_test(a_held_out_view_is_checked_against_the_calibration),
        cmocka_unit_test(a_fronto_parallel_view_is_joined_in_the_refinement),
        cmocka_unit_test(what_the_user_gives_is_held_and_has_no_sigma),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
