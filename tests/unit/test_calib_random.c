/*
 * test_calib_random.c: hundreds of random noise-free scenes without
 * distortion (fixed seeds; f 400-1500 px, tilts 20-50 degrees, any
 * in-plane rotation, aspect 0.3-3, images 640x480 to 1920x1080; see
 * calib_scenes.h). The solver must return the truth to 1e-9 relative in
 * fx, fy, u0, v0 and mu wherever the solution is unique, and list the
 * truth among the candidates where two views are ambiguous.
 *
 * Why 1e-9: the vertices come from exact lines (errors ~1e-13 px), the
 * roots are Newton-polished and the least squares Gauss-Newton-finished,
 * so what is left is the conditioning of the vanishing geometry (vanishing
 * points up to ~11 f away square that error into f^2); the measured worst
 * case is 1.8e-10 (two views), 5e-11 (three, unknown ratio); each family
 * prints its own.
 */
#include "testutil.h"

#include "calib_scenes.h"

#include "../../lib/vanish.h"

#define TOL 1e-9

/* Scenes per family: 300, or 60 under valgrind (tests/valgrind.sh sets
 * RECTCAL_UNDER_VALGRIND; its job there is memory, not statistics, and the
 * full test takes three minutes under it). */
static int n_scenes(void)
{
    return getenv("RECTCAL_UNDER_VALGRIND") ? 60 : 300;
}

typedef struct {
    int ok, ambiguous;
    double worst;
} tally_t;

/* Solves one scene; returns the smallest error of the result (or of any
 * candidate when ambiguous) and counts the status. */
static double solve_scene(tally_t *t, rectcal_calib_t *calib, const scene_t *s,
                          const rectcal_calib_params_t *p, uint64_t seed, int n_views)
{
    cs_obs_t o;
    rectcal_result_t r;
    rectcal_status_t st;
    double err;
    int i;
    assert_int_equal(cs_sample(&o, s, seed), 0);
    st = rectcal_calib_solve(calib, &r, o.views, n_views, s->width, s->height, p);
    cs_free(&o);
    if (st != RECTCAL_OK && st != RECTCAL_AMBIGUOUS)
        fail_msg("scene %llu: status %s (view %d, side %d)", (unsigned long long)seed,
                 rectcal_status_name(st), r.bad_view, r.bad_side);
    err = cs_max_rel_error(&r.cam, r.aspect, s);
    if (st == RECTCAL_AMBIGUOUS) {
        t->ambiguous++;
        assert_true(r.n_candidates >= 2 && r.n_candidates <= RECTCAL_MAX_CANDIDATES);
        for (i = 0; i < r.n_candidates; i++) {
            double e = cs_max_rel_error(&r.candidates[i].cam, r.candidates[i].aspect, s);
            if (e < err)
                err = e;
        }
    } else {
        t->ok++;
        assert_int_equal(r.n_candidates, 0);
    }
    if (err > t->worst)
        t->worst = err;
    if (!(err <= TOL))
        fail_msg("scene %llu (%s): relative error %.3g > %.0e: fx %.9f (true %.9f) u0 %.9f (%.9f) "
                 "v0 %.9f (%.9f) mu %.12f (%.12f)",
                 (unsigned long long)seed, rectcal_status_name(st), err, TOL, r.cam.fx, s->cam.fx,
                 r.cam.u0, s->cam.u0, r.cam.v0, s->cam.v0, r.aspect, s->ab / s->bc);
    return err;
}

static void run_family(int n_views, int ratio_unknown, int aspect_known, uint64_t seed0,
                       tally_t *t)
{
    cs_engine_t e;
    scene_rng_t rng;
    int k;
    memset(t, 0, sizeof(*t));
    assert_non_null(cs_engine(&e, 8, 100));
    scene_rng_seed(&rng, seed0);
    for (k = 0; k < n_scenes(); k++) {
        scene_t s;
        rectcal_calib_params_t p = rectcal_calib_params_default();
        cs_random_scene(&s, &rng, n_views, ratio_unknown);
        p.n_radial = 0;
        p.pixel_ratio_known = !ratio_unknown;
        if (aspect_known)
            p.aspect = s.ab / s.bc;
        solve_scene(t, e.calib, &s, &p, seed0 * 1000 + (uint64_t)k, n_views);
    }
    cs_engine_free(&e);
    printf("%d views, pixel ratio %s, aspect %s: %d unique, %d ambiguous, worst rel error %.3g\n",
           n_views, ratio_unknown ? "unknown" : "known", aspect_known ? "known" : "unknown", t->ok,
           t->ambiguous, t->worst);
}

static void three_views_known_ratio_recover_truth(void **state)
{
    tally_t t;
    (void)state;
    run_family(3, 0, 0, 101, &t);
    assert_int_equal(t.ambiguous, 0); /* a third view removes the ambiguity (§5) */
}

static void three_views_unknown_ratio_recover_truth(void **state)
{
    tally_t t;
    (void)state;
    run_family(3, 1, 0, 202, &t);
    assert_int_equal(t.ambiguous, 0);
}

static void more_views_recover_truth(void **state)
{
    tally_t t;
    (void)state;
    run_family(5, 0, 0, 303, &t);
    assert_int_equal(t.ambiguous, 0);
    run_family(6, 1, 0, 304, &t);
    assert_int_equal(t.ambiguous, 0);
}

/* Two views: either unique or ambiguous with the truth among the
 * candidates. Both must occur in a tenth of the scenes (METHOD.md §5
 * reports 19% of two-view scenes with two valid roots, before counting the
 * second labelling), or the test would not be testing the ambiguity. */
static void two_views_are_unique_or_list_the_truth(void **state)
{
    tally_t t;
    (void)state;
    run_family(2, 0, 0, 404, &t);
    assert_true(t.ambiguous >= n_scenes() / 10);
    assert_true(t.ok >= n_scenes() / 10);
}

static void two_views_with_known_aspect_are_unique(void **state)
{
    tally_t t;
    (void)state;
    run_family(2, 0, 1, 505, &t);
    assert_int_equal(t.ambiguous, 0);
}

/*
 * The geometry itself, independent of the solver (METHOD.md §3-§4) on the
 * exact projected vertices: the camera centre lies on the sphere of
 * diameter FS, |c - M|^2 + f^2 = R^2; the diagonal vanishing points are
 * harmonic (the chosen one inside the circle); and the principal point
 * lies on l_C: e . (c - M) = d(C) with the true C.
 */
static void per_view_geometry_holds_for_the_truth(void **state)
{
    scene_rng_t rng;
    int k, v, i;
    (void)state;
    scene_rng_seed(&rng, 606);
    for (k = 0; k < n_scenes(); k++) {
        scene_t s;
        cs_random_scene(&s, &rng, 1, 0);
        for (v = 0; v < s.n_views; v++) {
            double q[4][2], mu = s.ab / s.bc, C = (1 - mu * mu) / (1 + mu * mu);
            double c[2] = {s.cam.u0, s.cam.v0}, f = s.cam.fx, sphere, lc;
            rectcal_vanish_t g;
            int bp;
            for (i = 0; i < 4; i++) {
                double p[3], ud, vd;
                scene_vertex(p, &s, i);
                assert_status(scene_project(&ud, &vd, &q[i][0], &q[i][1], &s, v, p), RECTCAL_OK);
            }
            assert_status(rectcal_vanish_from_quad(&g, &bp, (const double(*)[2])q), RECTCAL_OK);
            sphere = (c[0] - g.M[0]) * (c[0] - g.M[0]) + (c[1] - g.M[1]) * (c[1] - g.M[1]) + f * f;
            assert_rel(sphere, g.R * g.R, 1e-11, "|c - M|^2 + f^2 = R^2");
            assert_true(g.L < g.R);
            lc = g.e[0] * (c[0] - g.M[0]) + g.e[1] * (c[1] - g.M[1]);
            assert_near(lc, rectcal_vanish_d(&g, C, NULL), 1e-9 * g.R, "e.(c - M) = d(C)");
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(per_view_geometry_holds_for_the_truth),
        cmocka_unit_test(three_views_known_ratio_recover_truth),
        cmocka_unit_test(three_views_unknown_ratio_recover_truth),
        cmocka_unit_test(more_views_recover_truth),
        cmocka_unit_test(two_views_are_unique_or_list_the_truth),
        cmocka_unit_test(two_views_with_known_aspect_are_unique),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
