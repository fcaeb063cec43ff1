/*
 * test_calib_options.c: what the user knows is honoured (a fixed principal
 * point, fixed k, a known pixel ratio other than 1, a known aspect with an
 * unknown ratio), the alternation's counting and stop reasons, and the
 * residuals: rms_px and noise_px measure the noise in the distorted image.
 */
#include "testutil.h"

#include "calib_scenes.h"

#define TOL 1e-9

static rectcal_status_t solve_scene(rectcal_result_t *r, const scene_t *s,
                                    const rectcal_calib_params_t *p, uint64_t seed)
{
    cs_engine_t e;
    cs_obs_t o;
    rectcal_status_t st;
    assert_int_equal(cs_sample(&o, s, seed), 0);
    assert_non_null(cs_engine(&e, s->n_views, s->points_per_side));
    st = rectcal_calib_solve(e.calib, r, o.views, s->n_views, s->width, s->height, p);
    cs_engine_free(&e);
    cs_free(&o);
    return st;
}

static void check_truth(const rectcal_result_t *r, const scene_t *s, double tol)
{
    assert_rel(r->cam.fx, s->cam.fx, tol, "fx");
    assert_rel(r->cam.fy, s->cam.fy, tol, "fy");
    assert_rel(r->cam.u0, s->cam.u0, tol, "u0");
    assert_rel(r->cam.v0, s->cam.v0, tol, "v0");
    assert_rel(r->aspect, s->ab / s->bc, tol, "mu");
}

/* A known principal point: C and f from the l_C lines and spheres alone
 * (two views with the ratio known, three with it unknown); the fixed
 * values come back untouched. */
static void fixed_principal_point_is_honoured(void **state)
{
    scene_rng_t rng;
    int k, unknown;
    (void)state;
    scene_rng_seed(&rng, 9100);
    for (unknown = 0; unknown < 2; unknown++)
        for (k = 0; k < 50; k++) {
            scene_t s;
            rectcal_result_t r;
            rectcal_calib_params_t p = rectcal_calib_params_default();
            cs_random_scene(&s, &rng, unknown ? 3 : 2, unknown);
            p.n_radial = 0;
            p.pixel_ratio_known = !unknown;
            p.fix_principal_point = 1;
            p.u0 = s.cam.u0;
            p.v0 = s.cam.v0;
            assert_status(solve_scene(&r, &s, &p, 9100 + k), RECTCAL_OK);
            assert_near(r.cam.u0, s.cam.u0, 0.0, "u0 as fixed");
            assert_near(r.cam.v0, s.cam.v0, 0.0, "v0 as fixed");
            check_truth(&r, &s, TOL);
        }
}

/* A known aspect with an unknown pixel ratio (eqs. 47-48 with C known:
 * linear in Lam, then Gauss-Newton on (c, Lam)). */
static void known_aspect_with_unknown_ratio(void **state)
{
    scene_rng_t rng;
    int k;
    (void)state;
    scene_rng_seed(&rng, 9200);
    for (k = 0; k < 100; k++) {
        scene_t s;
        rectcal_result_t r;
        rectcal_calib_params_t p = rectcal_calib_params_default();
        cs_random_scene(&s, &rng, 3, 1);
        p.n_radial = 0;
        p.pixel_ratio_known = 0;
        p.aspect = s.ab / s.bc;
        assert_status(solve_scene(&r, &s, &p, 9200 + k), RECTCAL_OK);
        check_truth(&r, &s, TOL);
        assert_true(r.lambda_estimated);
        assert_rel(r.lambda, s.cam.fx / s.cam.fy, TOL, "lambda");
    }
}

/* A known pixel ratio other than 1 (v' = lambda v, METHOD.md §1). */
static void known_pixel_ratio_other_than_one(void **state)
{
    scene_rng_t rng;
    int k;
    (void)state;
    scene_rng_seed(&rng, 9300);
    for (k = 0; k < 100; k++) {
        scene_t s;
        rectcal_result_t r;
        rectcal_calib_params_t p = rectcal_calib_params_default();
        cs_random_scene(&s, &rng, 3, 1);
        p.n_radial = 0;
        p.pixel_ratio = s.cam.fx / s.cam.fy;
        assert_status(solve_scene(&r, &s, &p, 9300 + k), RECTCAL_OK);
        check_truth(&r, &s, TOL);
        assert_false(r.lambda_estimated);
        assert_near(r.lambda, p.pixel_ratio, 1e-15, "lambda as given");
    }
}

/* The paper's scene with k fixed at the truth: no Nelder-Mead, the rounds
 * only re-correct with the new intrinsics, and converge to the truth. With
 * only k1 fixed, k2 is estimated. */
static void fixed_k_is_honoured(void **state)
{
    scene_t s;
    rectcal_result_t r;
    rectcal_calib_params_t p = rectcal_calib_params_default();
    (void)state;
    scene_paper(&s);
    p.aspect = 0.75;
    p.fix_k = RECTCAL_FIX_K1 | RECTCAL_FIX_K2;
    p.k[0] = 0.25;
    p.k[1] = 0.04;
    p.iterations = 30;
    assert_status(solve_scene(&r, &s, &p, 1), RECTCAL_OK);
    assert_near(r.dist.k[0], 0.25, 0.0, "k1 as fixed");
    assert_near(r.dist.k[1], 0.04, 0.0, "k2 as fixed");
    assert_near(r.cam.u0, 450.0, 1e-6, "u0");
    assert_near(r.cam.v0, 320.0, 1e-6, "v0");
    assert_near(r.cam.fx, 600.0, 1e-6, "f");
    p.fix_k = RECTCAL_FIX_K1;
    p.k[1] = 0.0;
    p.iterations = 40;
    assert_status(solve_scene(&r, &s, &p, 1), RECTCAL_OK);
    assert_near(r.dist.k[0], 0.25, 0.0, "k1 as fixed");
    assert_near(r.dist.k[1], 0.04, 1e-6, "k2 estimated");
    assert_near(r.cam.fx, 600.0, 1e-5, "f with k1 fixed");
}

/* One radial term on a one-term scene. */
static void one_radial_term(void **state)
{
    scene_t s;
    rectcal_result_t r;
    rectcal_calib_params_t p = rectcal_calib_params_default();
    (void)state;
    scene_paper(&s);
    s.dist.n = 1;
    s.dist.k[1] = 0.0;
    p.aspect = 0.75;
    p.n_radial = 1;
    p.iterations = 40;
    assert_status(solve_scene(&r, &s, &p, 1), RECTCAL_OK);
    assert_int_equal(r.dist.n, 1);
    assert_near(r.dist.k[0], 0.25, 1e-7, "k1");
    assert_near(r.dist.k[1], 0.0, 0.0, "no k2");
    assert_near(r.cam.fx, 600.0, 1e-5, "f");
}

/* Counting (METHOD.md §7): iterations = N runs N rounds after t = 0; 0
 * runs none; no distortion to estimate is one solve. */
static void rounds_are_counted_as_section_7_says(void **state)
{
    scene_t s;
    rectcal_result_t r;
    rectcal_calib_params_t p = rectcal_calib_params_default();
    (void)state;
    scene_paper(&s);
    p.method = RECTCAL_METHOD_PAPER; /* the rounds' own numbers, unrefined */
    p.aspect = 0.75;
    p.iterations = 0;
    assert_status(solve_scene(&r, &s, &p, 1), RECTCAL_OK);
    assert_int_equal(r.iterations, 0);
    assert_int_equal(r.stop_reason, RECTCAL_STOP_ITERATIONS);
    assert_near(r.dist.k[0], 0.0, 0.0, "k at t = 0");
    p.iterations = 3;
    assert_status(solve_scene(&r, &s, &p, 1), RECTCAL_OK);
    assert_int_equal(r.iterations, 3);
    p.n_radial = 0;
    p.iterations = 15;
    assert_status(solve_scene(&r, &s, &p, 1), RECTCAL_OK);
    assert_int_equal(r.iterations, 0);
    assert_int_equal(r.stop_reason, RECTCAL_STOP_NO_DISTORTION);
    /* REFINED runs the paper's rounds, then the joint refinement, and
     * says so. */
    p = rectcal_calib_params_default();
    p.aspect = 0.75;
    p.method = RECTCAL_METHOD_REFINED;
    assert_status(solve_scene(&r, &s, &p, 1), RECTCAL_OK);
    assert_int_equal(r.method, RECTCAL_METHOD_REFINED);
    assert_true(r.refine_iterations >= 1);
}

/* Gaussian noise of sigma = 0.5 px on the distorted points: rms_px, the
 * distorted-image residual, is sigma sqrt(1 - 2 per side / n) and
 * noise_px sigma itself, to the sampling spread of 4008 squares (2.2% at
 * 1 sd; 6% is stated). Residuals measured in the corrected image instead
 * would come out ~1.1 sigma here, the correction's scale at the points. */
static void residuals_measure_the_noise_in_the_distorted_image(void **state)
{
    scene_t s;
    rectcal_result_t r;
    rectcal_calib_params_t p = rectcal_calib_params_default();
    int v;
    (void)state;
    scene_paper(&s);
    s.noise = SCENE_NOISE_GAUSSIAN;
    s.noise_px = 0.5;
    p.aspect = 0.75;
    p.iterations = 15;
    assert_status(solve_scene(&r, &s, &p, 77), RECTCAL_OK);
    printf("rms %.4f px, views %.4f %.4f px, noise %.4f px (sigma 0.5)\n", r.rms_px,
           r.views[0].rms_px, r.views[1].rms_px, r.noise_px);
    assert_rel(r.noise_px, 0.5, 0.06, "noise_px");
    assert_rel(r.rms_px, 0.5 * sqrt(1.0 - 8.0 / 2004.0), 0.06, "rms_px");
    for (v = 0; v < 2; v++)
        assert_rel(r.views[v].rms_px, 0.5, 0.08, "view rms_px");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(fixed_principal_point_is_honoured),
        cmocka_unit_test(known_aspect_with_unknown_ratio),
        cmocka_unit_test(known_pixel_ratio_other_than_one),
        cmocka_unit_test(fixed_k_is_honoured),
        cmocka_unit_test(one_radial_term),
        cmocka_unit_test(rounds_are_counted_as_section_7_says),
        cmocka_unit_test(residuals_measure_the_noise_in_the_distorted_image),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
