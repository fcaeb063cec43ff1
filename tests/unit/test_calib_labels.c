/*
 * test_calib_labels.c: inconsistent labelling (METHOD.md §1, §5). Shifting
 * a view's labels by one vertex (A, B, C, D read as B, C, D, A) turns mu
 * into 1/mu and C into -C for that view: with 3+ views the solver must
 * find it from consistency and report it; a 180-degree relabelling or the
 * reversed order B, A, D, C is harmless; with 2 views both labellings are
 * candidates; a known aspect ratio removes both ambiguities.
 * Random noise-free scenes without distortion (calib_scenes.h), fixed seeds;
 * tolerances as in test_calib_random.c (1e-9 relative).
 */
#include "testutil.h"

#include "calib_scenes.h"

#define TOL 1e-9
#define N_SCENES 60

static rectcal_calib_params_t params(int ratio_unknown, double aspect)
{
    rectcal_calib_params_t p = rectcal_calib_params_default();
    p.n_radial = 0;
    p.pixel_ratio_known = !ratio_unknown;
    p.aspect = aspect;
    return p;
}

/* Solves with view `shifted` relabelled (-1: none) and checks the result
 * and the relabelled flags against what is expected. */
static void check_shifted(rectcal_calib_t *calib, const scene_t *s, uint64_t seed,
                          const int *shifted, int n_shifted, const rectcal_calib_params_t *p,
                          unsigned expect_mask, double expect_mu)
{
    cs_obs_t o;
    rectcal_result_t r;
    rectcal_status_t st;
    int i;
    unsigned mask = 0;
    assert_int_equal(cs_sample(&o, s, seed), 0);
    for (i = 0; i < n_shifted; i++)
        cs_shift_labels(&o, shifted[i]);
    st = rectcal_calib_solve(calib, &r, o.views, s->n_views, s->width, s->height, p);
    cs_free(&o);
    if (st != RECTCAL_OK)
        fail_msg("seed %llu: %s", (unsigned long long)seed, rectcal_status_name(st));
    for (i = 0; i < r.n_views; i++)
        mask |= (unsigned)r.views[i].relabelled << i;
    if (mask != expect_mask)
        fail_msg("seed %llu: relabelled views 0x%x, expected 0x%x", (unsigned long long)seed,
                 mask, expect_mask);
    assert_rel(r.cam.fx, s->cam.fx, TOL, "fx");
    assert_rel(r.cam.fy, s->cam.fy, TOL, "fy");
    assert_rel(r.cam.u0, s->cam.u0, TOL, "u0");
    assert_rel(r.cam.v0, s->cam.v0, TOL, "v0");
    assert_rel(r.aspect, expect_mu, TOL, "mu in view 0's labelling");
}

static void shifted_view_is_found_and_reported(int ratio_unknown, uint64_t seed0)
{
    cs_engine_t e;
    scene_rng_t rng;
    int k;
    assert_non_null(cs_engine(&e, 8, 100));
    scene_rng_seed(&rng, seed0);
    for (k = 0; k < N_SCENES; k++) {
        scene_t s;
        rectcal_calib_params_t p = params(ratio_unknown, 0.0);
        int one = 1 + k % 2, zero = 0, both[2] = {1, 2};
        double mu = s.ab / s.bc;
        cs_random_scene(&s, &rng, 3, ratio_unknown);
        mu = s.ab / s.bc;
        check_shifted(e.calib, &s, seed0 + k, &one, 1, &p, 1u << one, mu);
        check_shifted(e.calib, &s, seed0 + k, both, 2, &p, 6u, mu);
        /* View 0 fixes the labelling: shifting it marks the others, and mu
         * comes out in view 0's (shifted) labelling. */
        check_shifted(e.calib, &s, seed0 + k, &zero, 1, &p, 6u, 1.0 / mu);
    }
    cs_engine_free(&e);
}

static void three_views_shifted_labels_are_relabelled(void **state)
{
    (void)state;
    shifted_view_is_found_and_reported(0, 8100);
}

static void three_views_unknown_ratio_shifted_labels_are_relabelled(void **state)
{
    (void)state;
    shifted_view_is_found_and_reported(1, 8200);
}

/* Seven views: more than the enumeration's 4 free views, so the
 * incremental search and the greedy polish decide; two of them shifted. */
static void many_views_greedy_search_finds_shifted_views(void **state)
{
    cs_engine_t e;
    scene_rng_t rng;
    int k;
    (void)state;
    assert_non_null(cs_engine(&e, 8, 100));
    scene_rng_seed(&rng, 8300);
    for (k = 0; k < 20; k++) {
        scene_t s;
        rectcal_calib_params_t p = params(0, 0.0);
        int sh[2] = {2, 5};
        cs_random_scene(&s, &rng, 7, 0);
        check_shifted(e.calib, &s, 8300 + k, sh, 2, &p, (1u << 2) | (1u << 5), s.ab / s.bc);
    }
    cs_engine_free(&e);
}

/* The most views an engine takes (32), five of them shifted, both pixel
 * ratio models: the incremental search (views join one at a time with the
 * labelling that fits those before them) finds them all. */
static void thirty_two_views_find_every_shifted_view(void **state)
{
    cs_engine_t e;
    scene_rng_t rng;
    int k, unknown;
    (void)state;
    assert_non_null(cs_engine(&e, RECTCAL_MAX_VIEWS, 100));
    scene_rng_seed(&rng, 8350);
    for (unknown = 0; unknown < 2; unknown++)
        for (k = 0; k < 5; k++) {
            scene_t s;
            rectcal_calib_params_t p = params(unknown, 0.0);
            int sh[5] = {1, 4, 9 + k, 17, 31 - k}, i;
            unsigned mask = 0;
            cs_random_scene(&s, &rng, RECTCAL_MAX_VIEWS, unknown);
            for (i = 0; i < 5; i++)
                mask |= 1u << sh[i];
            check_shifted(e.calib, &s, 8350 + k, sh, 5, &p, mask, s.ab / s.bc);
        }
    cs_engine_free(&e);
}

/* 180 degrees (A <-> C, B <-> D) keeps every pair of sides: no relabelling,
 * the same answer. */
static void half_turn_relabelling_is_harmless(void **state)
{
    cs_engine_t e;
    scene_rng_t rng;
    int k;
    (void)state;
    assert_non_null(cs_engine(&e, 3, 100));
    scene_rng_seed(&rng, 8400);
    for (k = 0; k < N_SCENES; k++) {
        scene_t s;
        cs_obs_t o;
        rectcal_result_t r;
        rectcal_calib_params_t p = params(0, 0.0);
        cs_random_scene(&s, &rng, 3, 0);
        assert_int_equal(cs_sample(&o, &s, 8400 + k), 0);
        cs_rotate_labels_180(&o, 1);
        cs_rotate_labels_180(&o, 0);
        assert_status(rectcal_calib_solve(e.calib, &r, o.views, 3, s.width, s.height, &p),
                      RECTCAL_OK);
        cs_free(&o);
        assert_int_equal(r.views[0].relabelled + r.views[1].relabelled + r.views[2].relabelled, 0);
        assert_true(cs_max_rel_error(&r.cam, r.aspect, &s) <= TOL);
    }
    cs_engine_free(&e);
}

/* B, A, D, C: every side reversed and AB <-> BA, BC <-> AD ...: the sides
 * become (AB reversed, DA reversed, CD reversed, BC reversed). Harmless. */
static void reversed_order_is_harmless(void **state)
{
    cs_engine_t e;
    scene_rng_t rng;
    int k;
    (void)state;
    assert_non_null(cs_engine(&e, 3, 100));
    scene_rng_seed(&rng, 8500);
    for (k = 0; k < 20; k++) {
        scene_t s;
        cs_obs_t o;
        rectcal_result_t r;
        rectcal_calib_params_t p = params(0, 0.0);
        static double rev[4][2 * 50];
        static const int from[4] = {0, 3, 2, 1};
        int side, j;
        cs_random_scene(&s, &rng, 3, 0);
        assert_int_equal(cs_sample(&o, &s, 8500 + k), 0);
        for (side = 0; side < 4; side++) {
            const double *src = o.views[1].pts[from[side]];
            int n = o.views[1].n[from[side]];
            for (j = 0; j < n; j++) {
                rev[side][2 * j] = src[2 * (n - 1 - j)];
                rev[side][2 * j + 1] = src[2 * (n - 1 - j) + 1];
            }
        }
        for (side = 0; side < 4; side++)
            o.views[1].pts[side] = rev[side];
        assert_status(rectcal_calib_solve(e.calib, &r, o.views, 3, s.width, s.height, &p),
                      RECTCAL_OK);
        cs_free(&o);
        assert_int_equal(r.views[1].relabelled, 0);
        assert_true(cs_max_rel_error(&r.cam, r.aspect, &s) <= TOL);
    }
    cs_engine_free(&e);
}

/* Two views: both labellings of view 1 are candidate problems; the truth is
 * among the candidates with the labelling that makes it consistent. */
static void two_views_offer_both_labellings(void **state)
{
    cs_engine_t e;
    scene_rng_t rng;
    int k, shifted, n_amb = 0;
    (void)state;
    assert_non_null(cs_engine(&e, 2, 100));
    scene_rng_seed(&rng, 8600);
    for (k = 0; k < N_SCENES; k++) {
        scene_t s;
        cs_random_scene(&s, &rng, 2, 0);
        for (shifted = 0; shifted < 2; shifted++) {
            cs_obs_t o;
            rectcal_result_t r;
            rectcal_calib_params_t p = params(0, 0.0);
            rectcal_status_t st;
            int i, found = 0;
            assert_int_equal(cs_sample(&o, &s, 8600 + k), 0);
            if (shifted)
                cs_shift_labels(&o, 1);
            st = rectcal_calib_solve(e.calib, &r, o.views, 2, s.width, s.height, &p);
            cs_free(&o);
            if (st == RECTCAL_OK) {
                found = cs_max_rel_error(&r.cam, r.aspect, &s) <= TOL &&
                        r.views[1].relabelled == shifted;
            } else {
                assert_status(st, RECTCAL_AMBIGUOUS);
                n_amb++;
                for (i = 0; i < r.n_candidates; i++)
                    if (cs_max_rel_error(&r.candidates[i].cam, r.candidates[i].aspect, &s) <= TOL &&
                        r.candidates[i].relabelled == (shifted ? 2u : 0u))
                        found = 1;
            }
            if (!found)
                fail_msg("scene %d, view 1 %s: the truth is not among the answers", k,
                         shifted ? "shifted" : "as labelled");
        }
    }
    printf("%d of %d two-view problems ambiguous\n", n_amb, 2 * N_SCENES);
    assert_true(n_amb > 0);
    cs_engine_free(&e);
}

/* A known aspect ratio fixes C: two views are unique whatever the
 * labelling, and every view whose labels contradict it, view 0 included,
 * is reported relabelled. */
static void known_aspect_removes_both_ambiguities(void **state)
{
    cs_engine_t e;
    scene_rng_t rng;
    int k;
    (void)state;
    assert_non_null(cs_engine(&e, 3, 100));
    scene_rng_seed(&rng, 8700);
    for (k = 0; k < N_SCENES; k++) {
        scene_t s;
        int one = 1, zero = 0;
        rectcal_calib_params_t p;
        cs_random_scene(&s, &rng, 2, 0);
        p = params(0, s.ab / s.bc);
        check_shifted(e.calib, &s, 8700 + k, NULL, 0, &p, 0u, s.ab / s.bc);
        check_shifted(e.calib, &s, 8700 + k, &one, 1, &p, 2u, s.ab / s.bc);
        check_shifted(e.calib, &s, 8700 + k, &zero, 1, &p, 1u, s.ab / s.bc);
    }
    cs_engine_free(&e);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(three_views_shifted_labels_are_relabelled),
        cmocka_unit_test(three_views_unknown_ratio_shifted_labels_are_relabelled),
        cmocka_unit_test(many_views_greedy_search_finds_shifted_views),
        cmocka_unit_test(thirty_two_views_find_every_shifted_view),
        cmocka_unit_test(half_turn_relabelling_is_harmless),
        cmocka_unit_test(reversed_order_is_harmless),
        cmocka_unit_test(two_views_offer_both_labellings),
        cmocka_unit_test(known_aspect_removes_both_ambiguities),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
