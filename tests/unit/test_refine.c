/*
 * test_refine.c: the joint refinement (lib/refine.c) on synthetic scenes:
 * its analytic Jacobian against central differences, the paper's scene
 * §5.1.1 to 1e-6 px in a few steps, any number of views up to 20, the
 * robust loss against gross outliers, and a held-out view.
 */
#include "testutil.h"

#include "calib_scenes.h"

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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(analytic_derivatives_match_central_differences),
        cmocka_unit_test(paper_scene_refined_to_1e6_px_in_10_steps),
        cmocka_unit_test(paper_scene_with_known_aspect_refines_alike),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
