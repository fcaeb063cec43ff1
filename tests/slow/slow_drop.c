/*
 * slow_drop.c (make check-slow): the rates of the check for a view from
 * elsewhere (lib/views.c, rectcal_views_drop_stranger) over random scenes
 * (refine_scenes.h scene_random: 800 x 600, f 700, k 0.1 and 0.02, views
 * tilted 20-45 degrees about random directions, 60 points per side,
 * Gaussian 0.1 px).
 *
 * 1. One view from elsewhere among 4, 5 and 6 (put_stranger: through a
 *    camera of 0.6 or 1.8 times the focal length, of a square instead of
 *    the A-series sheet, or through another lens, k1 -0.2), 10 scenes
 *    each: a good view is never dropped; among 5 and among 6 views the
 *    stranger of another focal length or rectangle is dropped in at least
 *    20 of the 30 scenes (measured: 26 and 28 of the 29 answered), and the
 *    calibration then lands within 4 of its sigmas of the truth; where it
 *    is not dropped it is flagged, with target_not_flat; among 4 (three
 *    others, which can fit a bent target: STRANGER_MIN_OTHERS) never. The
 *    other lens bends the fit less: dropped in 2 and 2 of 10, else the one
 *    view flagged.
 * 2. Bent targets (sample_bent: a sheet sagging by 2% or 5% of its width,
 *    a screen keystoned by 2% or 5%) among 4, 5 and 6 views, 15 scenes
 *    each: never a view dropped, target_not_flat always; among 5 and 6
 *    views the check runs (a view flagged, the fit's noise above 3 times
 *    the local noise) in at least half of them (measured: 114 of 120).
 *    Before STRANGER_MIN_OTHERS, 4 of the 60 keystoned 4-view scenes had
 *    one view whose three others fit at the noise, and dropping it hid
 *    the keystone with f off by 6-42%.
 * Prints what it counts.
 */
#include "testutil.h"

#include "unit/refine_scenes.h"

static void solve_forced(rectcal_result_t *r, const rectcal_view_t *views, const scene_t *s)
{
    rectcal_calib_params_t p = rectcal_calib_params_default();
    cs_engine_t e;
    assert_non_null(cs_engine(&e, s->n_views, s->points_per_side));
    p.force = 1;
    rectcal_calib_solve(e.calib, r, views, s->n_views, s->width, s->height, &p);
    cs_engine_free(&e);
}

static void a_view_from_elsewhere_is_dropped_and_only_it(void **state)
{
    static const char *const kinds[4] = {"f x 0.6", "f x 1.8", "a square", "another lens"};
    int kind, nv;
    (void)state;
    for (nv = 4; nv <= 6; nv++) {
        int right[4] = {0}, flagged[4] = {0}, answered[4] = {0};
        for (kind = 0; kind < 4; kind++) {
            int seed;
            for (seed = 1; seed <= 10; seed++) {
                rectcal_result_t r;
                scene_rng_t rng;
                scene_t s;
                cs_obs_t o, o2;
                int bad = seed % nv;
                scene_rng_seed(&rng, 2000 + (uint64_t)seed);
                if (scene_random(&s, nv, 0.1, 60, &rng) != 0)
                    continue;
                assert_int_equal(cs_sample(&o, &s, (uint64_t)seed), 0);
                put_stranger(&o, &o2, &s, bad, kind, (uint64_t)seed + 7);
                solve_forced(&r, o.views, &s);
                cs_free(&o);
                cs_free(&o2);
                if (r.status != RECTCAL_OK)
                    continue; /* refused (no valid root): not a lie */
                answered[kind]++;
                if (r.dropped_views && r.dropped_views != 1u << bad)
                    fail_msg("%d views, %s at view %d, scene %d: view mask %#x dropped", nv,
                             kinds[kind], bad, seed, r.dropped_views);
                if (r.dropped_views) {
                    right[kind]++;
                    assert_true(r.views[bad].left_out_ratio >= 5.0);
                    assert_int_equal(r.inconsistent_views, 0);
                    assert_near(r.cam.fx, s.cam.fx, 4.0 * r.sigma.fx, "f within 4 sigma");
                    assert_near(r.cam.u0, s.cam.u0, 4.0 * r.sigma.u0, "u0 within 4 sigma");
                    assert_near(r.cam.v0, s.cam.v0, 4.0 * r.sigma.v0, "v0 within 4 sigma");
                } else {
                    flagged[kind] += (r.inconsistent_views >> bad) & 1u;
                    assert_true(r.warnings & (1u << RECTCAL_WARN_TARGET_NOT_FLAT));
                }
            }
            printf("%d views, a stranger (%s): %d answered, dropped in %d, else flagged in %d\n",
                   nv, kinds[kind], answered[kind], right[kind], flagged[kind]);
        }
        if (nv == 4) {
            assert_int_equal(right[0] + right[1] + right[2] + right[3], 0);
        } else {
            if (right[0] + right[1] + right[2] < 20)
                fail_msg("%d views: the stranger dropped in only %d scenes", nv,
                         right[0] + right[1] + right[2]);
            assert_true(flagged[3] >= answered[3] - right[3]);
        }
    }
}

/* Two views from elsewhere among 6, 8 and 10 (views seed % n and
 * (seed + 3) % n, both of one kind), 10 scenes of each kind: never a good
 * view dropped; where two are dropped, they are the strangers and the
 * calibration lands within 4 sigma of the truth. */
static void two_views_from_elsewhere_are_dropped_together(void **state)
{
    static const int counts[3] = {6, 8, 10};
    int c, kind;
    (void)state;
    for (c = 0; c < 3; c++) {
        int nv = counts[c], both = 0, answered = 0, refused = 0;
        for (kind = 0; kind < 3; kind++) {
            int seed;
            for (seed = 1; seed <= 10; seed++) {
                rectcal_result_t r;
                scene_rng_t rng;
                scene_t s;
                cs_obs_t o, o2, o3;
                int a = seed % nv, b = (seed + 3) % nv;
                uint32_t pair = (1u << a) | (1u << b);
                scene_rng_seed(&rng, 3000 + (uint64_t)seed);
                if (scene_random(&s, nv, 0.1, 60, &rng) != 0)
                    continue;
                assert_int_equal(cs_sample(&o, &s, (uint64_t)seed), 0);
                put_stranger(&o, &o2, &s, a, kind, (uint64_t)seed + 7);
                put_stranger(&o, &o3, &s, b, kind, (uint64_t)seed + 11);
                solve_forced(&r, o.views, &s);
                cs_free(&o);
                cs_free(&o2);
                cs_free(&o3);
                if (r.status != RECTCAL_OK)
                    continue;
                answered++;
                refused += (r.warnings & (1u << RECTCAL_WARN_FORCED)) != 0;
                if (r.dropped_views & ~pair)
                    fail_msg("%d views, strangers %d and %d, scene %d: view mask %#x dropped", nv,
                             a, b, seed, r.dropped_views);
                if (r.dropped_views == pair) {
                    both++;
                    assert_int_equal(r.inconsistent_views, 0);
                    assert_near(r.cam.fx, s.cam.fx, 4.0 * r.sigma.fx, "f within 4 sigma");
                    assert_near(r.cam.u0, s.cam.u0, 4.0 * r.sigma.u0, "u0 within 4 sigma");
                    assert_near(r.cam.v0, s.cam.v0, 4.0 * r.sigma.v0, "v0 within 4 sigma");
                }
            }
        }
        printf("%d views, two strangers (f x 0.6, f x 1.8, a square; 10 scenes each): %d answered, "
               "both dropped in %d, refused unforced (the views disagree) in %d\n",
               nv, answered, both, refused);
        if (both < (nv == 6 ? 20 : nv == 8 ? 21 : 25))
            fail_msg("%d views: both strangers dropped in only %d scenes", nv, both);
    }
}

static void a_bent_target_is_never_cured_by_a_drop(void **state)
{
    static double pts[8][4 * 60 * 2];
    static const double amounts[2] = {0.02, 0.05};
    int nv, kind, a, seed, runs = 0, checked = 0; /* among 5 to 8 views */
    (void)state;
    for (nv = 4; nv <= 8; nv++)
        for (kind = 1; kind <= 2; kind++)
            for (a = 0; a < 2; a++)
                for (seed = 1; seed <= 15; seed++) {
                    rectcal_view_t views[8];
                    rectcal_result_t r;
                    scene_rng_t rng;
                    scene_t s;
                    int v;
                    scene_rng_seed(&rng, 1000 + (uint64_t)seed);
                    if (scene_random(&s, nv, 0.1, 60, &rng) != 0)
                        continue;
                    for (v = 0; v < nv; v++)
                        sample_bent(pts[v], &views[v], &s, v, kind, amounts[a], &rng);
                    solve_forced(&r, views, &s);
                    if (r.status != RECTCAL_OK)
                        continue;
                    runs += nv >= 5;
                    checked += nv >= 5 && r.inconsistent_views &&
                               r.noise_px > 3.0 * r.local_noise_px;
                    if (r.dropped_views)
                        fail_msg("%d views, %s %.0f%%, scene %d: view mask %#x dropped, f %.1f",
                                 nv, kind == 1 ? "curled" : "keystoned", 100 * amounts[a], seed,
                                 r.dropped_views, r.cam.fx);
                    assert_true(r.warnings & (1u << RECTCAL_WARN_TARGET_NOT_FLAT));
                }
    printf("bent targets among 5 to 8 views: %d scenes answered, the check ran (a view "
           "flagged, noise above 3 times the local) in %d; nothing dropped among 4 to 8\n",
           runs, checked);
    assert_true(checked >= runs / 2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(a_view_from_elsewhere_is_dropped_and_only_it),
        cmocka_unit_test(two_views_from_elsewhere_are_dropped_together),
        cmocka_unit_test(a_bent_target_is_never_cured_by_a_drop),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
