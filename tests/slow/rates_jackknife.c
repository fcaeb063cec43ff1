/*
 * rates_jackknife.c (make check-rates, not part of CI): the chance rate of the warning
 * views_disagree, by Monte Carlo on test_jackknife's scene (its eight
 * views and two more placed by the same rule, 30 points a side), the first
 * n views with independent 0.2 px Gaussian noise and nothing else: what
 * the Jacobian's sigma assumes, so every warning is a false alarm.
 * 20000 solves for n = 5, 6, 7, 8 and 10, 5000 for 3 and 4 (with
 * jackknife_min_views 3), fixed seeds. Per n it prints how often the
 * largest of the three ratios sigma_jackknife / sigma (fx, u0, v0)
 * exceeded each of 2.0 .. 4.0 and how often the warning fired, the table
 * lib/views.c's jk_disagree and README's "The views' jackknife" quote.
 * The warning's rate must stay at most 5 per 20000 (1 per 5000) for every
 * n >= 4 (the thresholds' rule: a chance rate below 2.5e-4 per solve, a
 * quarter of the 1e-3 aimed at) and 0 with 3 views (it never fires
 * there). About 20 minutes on one core.
 */
#include "testutil.h"

#include "unit/refine_scenes.h"

#define MAX_VIEWS 10
#define PTS 30

/* test_jackknife.c's scene (refine_scenes.h's scene_ring), ten views. */
static void scene_ten(scene_t *s)
{
    assert_int_equal(scene_ring(s, MAX_VIEWS, 0.2, PTS), 0);
}

static void false_alarms(int n, int trials, uint64_t seed)
{
    static const double levels[9] = {2.0, 2.25, 2.5, 2.75, 3.0, 3.25, 3.5, 3.75, 4.0};
    static double pts[MAX_VIEWS][8 * PTS];
    rectcal_view_t views[MAX_VIEWS];
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_result_t r;
    scene_rng_t rng;
    scene_t s;
    cs_engine_t e;
    int t, v, i, over[9] = {0}, measured = 0, warned = 0;
    double largest = 0.0;

    if (n < 5)
        p.jackknife_min_views = 3;
    scene_ten(&s);
    assert_non_null(cs_engine(&e, MAX_VIEWS, PTS));
    scene_rng_seed(&rng, seed);
    for (t = 0; t < trials; t++) {
        double ratio;
        for (v = 0; v < n; v++)
            assert_status(scene_sample_view(&views[v], pts[v], &s, v, &rng), RECTCAL_OK);
        assert_status(rectcal_calib_solve(e.calib, &r, views, n, s.width, s.height, &p),
                      RECTCAL_OK);
        assert_int_equal(r.dropped_views, 0);
        warned += (int)((r.warnings >> RECTCAL_WARN_VIEWS_DISAGREE) & 1u);
        if (!r.has_jackknife)
            continue;
        measured++;
        ratio = r.sigma_jackknife.fx / r.sigma.fx;
        ratio = r.sigma_jackknife.u0 / r.sigma.u0 > ratio ? r.sigma_jackknife.u0 / r.sigma.u0
                                                           : ratio;
        ratio = r.sigma_jackknife.v0 / r.sigma.v0 > ratio ? r.sigma_jackknife.v0 / r.sigma.v0
                                                           : ratio;
        largest = ratio > largest ? ratio : largest;
        for (i = 0; i < 9; i++)
            over[i] += ratio > levels[i];
    }
    printf("%2d views: %d solves, jackknife in %d, views_disagree in %d; largest ratio %.2f; "
           "above",
           n, trials, measured, warned, largest);
    for (i = 0; i < 9; i++)
        printf(" %.2f: %d%s", levels[i], over[i], i < 8 ? "," : "\n");
    fflush(stdout);
    if (n == 3)
        assert_int_equal(warned, 0);
    else
        assert_true(warned <= trials / 4000);
    cs_engine_free(&e);
}

static void views_disagree_by_chance(void **state)
{
    static const int n[7] = {3, 4, 5, 6, 7, 8, 10};
    static const uint64_t seed[7] = {403, 404, 205, 206, 207, 208, 310};
    int i;
    (void)state;
    for (i = 0; i < 7; i++)
        false_alarms(n[i], n[i] < 5 ? 5000 : 20000, seed[i]);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(views_disagree_by_chance),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
