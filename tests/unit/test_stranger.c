/*
 * test_stranger.c: the rules by which the check for a view from elsewhere
 * (lib/views.c, rectcal_views_drop_stranger) drops a view or none, each
 * one pinned. test_refine shows the check dropping a real stranger and
 * tests/slow/slow_drop.c its rates; the cases where it must drop nothing
 * because another subset is clean too, or one could not be solved or
 * measured, or the stranger is not missed by enough or not alone, do not
 * come out of a scene on demand. So this test links the library with
 * -Wl,--wrap for the check's two calls into calib.c (the Makefile's
 * TEST_WRAP_test_stranger): the others' solve (rectcal_calib_solve_all)
 * and the left-out view's measure (rectcal_calib_check_view) run for real
 * and a scripted case then changes what one left-out view's call returns.
 * calib.c's own calls are not wrapped (a wrap replaces undefined
 * references only), so the solves before and after the check are real.
 *
 * Two fixtures. One view from elsewhere: five views of one camera
 * (scene_random, seed 2001, 0.1 px),
 * the second through 1.8 times the focal length (put_stranger), the one
 * test_refine drops. Unscripted, it is dropped here too (the control);
 * each scripted case that breaks one rule drops nothing, and its result
 * is the one where the check could not run, to the byte: a refusal, the
 * views disagreeing (advice check_views; the jackknife's refits stop short
 * in that bent fit, so by at least the spread they give: jackknife_short).
 * Two views from elsewhere (drop_pair): eight views (seed 5008), 1 and 6
 * through 1.8 times the focal length, the pair test_refine drops; each
 * rule of the pair check broken in turn (another pair's rest clean, a
 * rest unsolvable, one of the pair missed below Q, the rest above 1.2
 * times the local noise) drops nothing.
 */
#include "testutil.h"

#include "refine_scenes.h"

rectcal_status_t __real_rectcal_calib_solve_all(rectcal_calib_t *calib, rectcal_result_t *result,
                                                const rectcal_view_t *views, int n_views,
                                                int width, int height,
                                                const rectcal_calib_params_t *p);
rectcal_status_t __wrap_rectcal_calib_solve_all(rectcal_calib_t *calib, rectcal_result_t *result,
                                                const rectcal_view_t *views, int n_views,
                                                int width, int height,
                                                const rectcal_calib_params_t *p);
rectcal_status_t __real_rectcal_calib_check_view(rectcal_calib_t *calib,
                                                 rectcal_view_result_t *out,
                                                 const rectcal_view_t *view,
                                                 const rectcal_result_t *calibration, int width,
                                                 int height, const rectcal_calib_params_t *p);
rectcal_status_t __wrap_rectcal_calib_check_view(rectcal_calib_t *calib,
                                                 rectcal_view_result_t *out,
                                                 const rectcal_view_t *view,
                                                 const rectcal_result_t *calibration, int width,
                                                 int height, const rectcal_calib_params_t *p);

#define N_VIEWS 5 /* the fixture of one stranger */
#define STRANGER 1
#define N_PAIR 8 /* the fixture of two: views 1 and 6 */
#define PAIR ((1u << 1) | (1u << 6))
#define MAX_VIEWS 8

/* What the calls of one subset return (the views left out: out), or the
 * measures of one view; view -1: nothing scripted. */
typedef enum {
    AS_IS,          /* the real answers */
    OTHERS_CLEAN,   /* the others of view look like a clean calibration */
    OTHERS_FAIL,    /* the others of view cannot be solved */
    MEASURE_FAIL,   /* the view cannot be measured against its others */
    MISSED_BY,      /* the view's rms under its others set to factor times their noise */
    REST_AT         /* the others of view fit at factor times the local noise */
} script_kind_t;

static struct {
    const rectcal_view_t *all; /* the test's views, to tell which are left out */
    int n_all;
    script_kind_t kind;
    uint32_t out;     /* the subset scripted (its views left out) */
    int view;         /* the view whose measures are scripted */
    uint32_t when;    /* and only against this subset's calibration; 0: any */
    double factor;
    double others_at; /* > 0: every other view's rms so many times its others' noise */
    int solves, measures; /* calls seen */
    uint32_t last_out;    /* the subset of the last solve */
    uint32_t pairs[8];    /* the pairs left out, in order */
    int n_pairs;
    double ratio[MAX_VIEWS]; /* the left-out ratio each view's last measure returned */
} script;

/* The test's views missing from views[0..n-1]. */
static uint32_t left_out_of(const rectcal_view_t *views, int n)
{
    uint32_t out = 0;
    int j, i;
    for (j = 0; j < script.n_all; j++) {
        for (i = 0; i < n; i++)
            if (views[i].pts[0] == script.all[j].pts[0])
                break;
        if (i == n)
            out |= 1u << j;
    }
    return out;
}

/* The view measured: the test's view with the same points. */
static int view_index(const rectcal_view_t *view)
{
    int j;
    for (j = 0; j < script.n_all; j++)
        if (view->pts[0] == script.all[j].pts[0])
            return j;
    return -1;
}

rectcal_status_t __wrap_rectcal_calib_solve_all(rectcal_calib_t *calib, rectcal_result_t *result,
                                                const rectcal_view_t *views, int n_views,
                                                int width, int height,
                                                const rectcal_calib_params_t *p)
{
    rectcal_status_t st =
        __real_rectcal_calib_solve_all(calib, result, views, n_views, width, height, p);
    uint32_t out = left_out_of(views, n_views);
    script.solves++;
    script.last_out = out;
    if ((out & (out - 1u)) && script.n_pairs < 8)
        script.pairs[script.n_pairs++] = out;
    if (!out || out != script.out)
        return st;
    if (script.kind == OTHERS_FAIL) {
        result->status = RECTCAL_ERR_NO_SOLUTION;
        return RECTCAL_ERR_NO_SOLUTION;
    }
    if (script.kind == REST_AT && st == RECTCAL_OK) {
        result->noise_px = script.factor * result->local_noise_px;
        return st;
    }
    if (script.kind == OTHERS_CLEAN && st == RECTCAL_OK) {
        /* what clean_rest (lib/views.c) asks of a calibration */
        result->inconsistent_views = 0;
        result->warnings &= ~((1u << RECTCAL_WARN_NOT_CONVERGED) | (1u << RECTCAL_WARN_FORCED) |
                              (1u << RECTCAL_WARN_TARGET_NOT_FLAT));
        result->noise_px = fmin(result->robust_noise_px, result->local_noise_px);
    }
    return st;
}

rectcal_status_t __wrap_rectcal_calib_check_view(rectcal_calib_t *calib,
                                                 rectcal_view_result_t *out,
                                                 const rectcal_view_t *view,
                                                 const rectcal_result_t *calibration, int width,
                                                 int height, const rectcal_calib_params_t *p)
{
    rectcal_status_t st =
        __real_rectcal_calib_check_view(calib, out, view, calibration, width, height, p);
    int j = view_index(view);
    int mine = j >= 0 && j == script.view && (!script.when || script.when == script.last_out);
    script.measures++;
    if (mine && script.kind == MEASURE_FAIL)
        return RECTCAL_ERR_NO_SOLUTION;
    if (mine && script.kind == MISSED_BY && st == RECTCAL_OK)
        out->rms_px = script.factor * calibration->noise_px;
    else if (j >= 0 && script.others_at > 0.0 && st == RECTCAL_OK)
        out->rms_px = script.others_at * calibration->noise_px;
    if (j >= 0 && st == RECTCAL_OK && calibration->noise_px > 0.0)
        script.ratio[j] = out->rms_px / calibration->noise_px;
    return st;
}

typedef struct {
    int n;
    scene_t s;
    cs_obs_t o, o2, o3;
    cs_engine_t e;
    rectcal_result_t plain; /* the result where the check cannot run */
} fixture_t;

/* The script for the measures of view (any subset's) and for the subset
 * without view alone. */
static void script_set(const fixture_t *f, script_kind_t kind, int view, double factor)
{
    memset(&script, 0, sizeof(script));
    script.all = f->o.views;
    script.n_all = f->n;
    script.kind = kind;
    script.view = view;
    script.out = view >= 0 ? 1u << view : 0u;
    script.factor = factor;
}

/* The script for the subset without the views of out. */
static void script_subset(const fixture_t *f, script_kind_t kind, uint32_t out)
{
    script_set(f, kind, -1, 0.0);
    script.out = out;
}

/* scene_random (seed, n views, 0.1 px), views a and b (b -1: none) through
 * 1.8 times the focal length, and the result where the check cannot run:
 * it needs every view's others solved; the first failing, it returns at
 * once and the caller solves again as if it had not run. */
static int setup_scene(void **state, uint64_t seed, int n, int a, int b)
{
    fixture_t *f = calloc(1, sizeof(*f));
    rectcal_calib_params_t p = rectcal_calib_params_default();
    scene_rng_t rng;
    *state = f;
    if (!f)
        return -1;
    f->n = n;
    scene_rng_seed(&rng, seed);
    if (scene_random(&f->s, n, 0.1, 60, &rng) != 0 || cs_sample(&f->o, &f->s, 1) != 0)
        return -1;
    put_stranger(&f->o, &f->o2, &f->s, a, 1, 8);
    if (b >= 0)
        put_stranger(&f->o, &f->o3, &f->s, b, 1, 9);
    if (!cs_engine(&f->e, n, 60))
        return -1;
    script_set(f, OTHERS_FAIL, 0, 0.0);
    rectcal_calib_solve(f->e.calib, memset(&f->plain, 0, sizeof(f->plain)), f->o.views, n,
                        f->s.width, f->s.height, &p);
    return script.solves == 1 ? 0 : -1;
}

static int setup(void **state) { return setup_scene(state, 2001, N_VIEWS, STRANGER, -1); }
static int setup_pair(void **state) { return setup_scene(state, 5008, N_PAIR, 1, 6); }

static int teardown(void **state)
{
    fixture_t *f = *state;
    if (!f)
        return 0;
    cs_engine_free(&f->e);
    cs_free(&f->o);
    cs_free(&f->o2);
    cs_free(&f->o3);
    free(f);
    return 0;
}

/* Solve under the script; the result in r (checked by the caller: a
 * stranger dropped is a calibration, nothing dropped the fixture's
 * refusal). */
static void solve(fixture_t *f, rectcal_result_t *r)
{
    rectcal_calib_params_t p = rectcal_calib_params_default();
    memset(r, 0, sizeof(*r));
    rectcal_calib_solve(f->e.calib, r, f->o.views, f->n, f->s.width, f->s.height, &p);
}

/* Nothing dropped, and the result is the one where the check did not run. */
static void assert_dropped_nothing(const fixture_t *f, const rectcal_result_t *r, const char *why)
{
    printf("%s: %d solves, %d measures, dropped %#x, flagged %#x\n", why, script.solves,
           script.measures, r->dropped_views, r->inconsistent_views);
    assert_int_equal(r->dropped_views, 0);
    assert_false(r->warnings & (1u << RECTCAL_WARN_DROPPED_VIEW));
    assert_memory_equal(r, &f->plain, sizeof(*r));
}

/*
 * The control: unscripted, every view's others are solved and measured
 * (5 solves, one more to come back to the stranger's others unless it was
 * last), only the stranger's are clean, its others miss it by far more
 * than drop_view_ratio and three times more than any other view is
 * missed, and it is dropped. The result where the check could not run
 * (the fixture's) has every view flagged, nothing dropped.
 */
static void the_stranger_alone_is_dropped(void **state)
{
    fixture_t *f = *state;
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_result_t r;
    int j;
    printf("where the check cannot run: %s (advice %s, f moves by at least %.1f%% over the "
           "views), flagged %#x\n",
           rectcal_status_name(f->plain.status), rectcal_advice_name(f->plain.advice),
           100.0 * f->plain.sigma_jackknife.fx / f->plain.cam.fx, f->plain.inconsistent_views);
    assert_int_equal(f->plain.status, RECTCAL_ERR_UNDERDETERMINED);
    assert_int_equal(f->plain.advice, RECTCAL_ADVICE_CHECK_VIEWS);
    assert_true(f->plain.warnings & (1u << RECTCAL_WARN_JACKKNIFE_SHORT));
    assert_int_equal(f->plain.dropped_views, 0);
    assert_int_equal(f->plain.inconsistent_views, (1u << N_VIEWS) - 1u);
    script_set(f, AS_IS, -1, 0.0);
    solve(f, &r);
    assert_int_equal(r.status, RECTCAL_OK);
    printf("unscripted: %d solves, %d measures, dropped %#x; left-out ratios", script.solves,
           script.measures, r.dropped_views);
    for (j = 0; j < N_VIEWS; j++)
        printf(" %.2f", script.ratio[j]);
    printf("\n");
    assert_int_equal(r.status, RECTCAL_OK);
    assert_int_equal(r.dropped_views, 1u << STRANGER);
    assert_int_equal(script.solves, N_VIEWS + 1);
    assert_int_equal(script.measures, N_VIEWS + 1);
    assert_true(script.ratio[STRANGER] >= p.drop_view_ratio);
    for (j = 0; j < N_VIEWS; j++)
        if (j != STRANGER)
            assert_true(script.ratio[STRANGER] >= 3.0 * script.ratio[j]);
}

/* Another view's others clean too (before the stranger, and after it):
 * which view does not belong is not known, none is dropped. */
static void two_clean_subsets_drop_nothing(void **state)
{
    fixture_t *f = *state;
    static const int other[2] = {0, 4};
    rectcal_result_t r;
    int k;
    for (k = 0; k < 2; k++) {
        script_set(f, OTHERS_CLEAN, other[k], 0.0);
        solve(f, &r);
        assert_int_equal(script.solves, N_VIEWS);
        assert_dropped_nothing(f, &r, other[k] ? "view 4's others clean too" :
                                                 "view 0's others clean too");
    }
}

/* One view's others cannot be solved (the first, the stranger's, the
 * last): they might have been clean, none is dropped. */
static void an_unsolvable_subset_drops_nothing(void **state)
{
    fixture_t *f = *state;
    static const int view[3] = {0, STRANGER, N_VIEWS - 1};
    rectcal_result_t r;
    int k;
    for (k = 0; k < 3; k++) {
        script_set(f, OTHERS_FAIL, view[k], 0.0);
        solve(f, &r);
        assert_int_equal(script.solves, view[k] + 1);
        assert_dropped_nothing(f, &r, "a view's others unsolvable");
    }
}

/* A view that cannot be measured against its others (another view's,
 * the stranger's): none is dropped. */
static void an_unmeasured_view_drops_nothing(void **state)
{
    fixture_t *f = *state;
    static const int view[2] = {N_VIEWS - 1, STRANGER};
    rectcal_result_t r;
    int k;
    for (k = 0; k < 2; k++) {
        script_set(f, MEASURE_FAIL, view[k], 0.0);
        solve(f, &r);
        assert_dropped_nothing(f, &r, "a view not measured");
    }
}

/*
 * The stranger's miss (every other view missed by its others' noise):
 * below drop_view_ratio times its others' noise, none is dropped; just
 * above it, it is. Another view missed by more than a third of
 * the stranger's miss (DROP_SEPARATION 3): none is dropped; by a little
 * less, the stranger is.
 */
static void the_miss_must_be_large_and_alone(void **state)
{
    fixture_t *f = *state;
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_result_t r;
    double q;
    int j, other = 3;

    /* every other view missed by its others' noise, so that the
     * separation does not decide */
    script_set(f, MISSED_BY, STRANGER, 0.99 * p.drop_view_ratio);
    script.others_at = 1.0;
    solve(f, &r);
    assert_dropped_nothing(f, &r, "the stranger missed by 0.99 drop_view_ratio");
    script_set(f, MISSED_BY, STRANGER, 1.01 * p.drop_view_ratio);
    script.others_at = 1.0;
    solve(f, &r);
    for (j = 0; j < N_VIEWS; j++)
        assert_near(script.ratio[j], j == STRANGER ? 1.01 * p.drop_view_ratio : 1.0, 1e-9,
                    "the scripted ratios");
    assert_int_equal(r.status, RECTCAL_OK);
    assert_int_equal(r.dropped_views, 1u << STRANGER);

    script_set(f, AS_IS, -1, 0.0);
    solve(f, &r);
    q = script.ratio[STRANGER];
    script_set(f, MISSED_BY, other, q / 2.9);
    solve(f, &r);
    assert_dropped_nothing(f, &r, "another view missed by a third of the stranger's miss");
    script_set(f, MISSED_BY, other, q / 3.1);
    solve(f, &r);
    printf("another view missed by %.2f, the stranger by %.2f: dropped %#x\n", q / 3.1, q,
           r.dropped_views);
    assert_int_equal(r.status, RECTCAL_OK);
    assert_int_equal(r.dropped_views, 1u << STRANGER);
}

/* The stranger's others fit at about the local noise (0.98-1.02 in scenes);
 * a rest must fit within 1.2 times it (lib/views.c, clean_rest: a
 * keystoned screen leaves rests at 1.30-1.65): at 1.3 times, nothing is
 * dropped; at 1.15 times, the stranger is (its miss then measured against
 * that noise). */
static void the_rest_must_fit_at_the_local_noise(void **state)
{
    fixture_t *f = *state;
    rectcal_result_t r;
    script_set(f, REST_AT, STRANGER, 1.3);
    solve(f, &r);
    assert_dropped_nothing(f, &r, "the stranger's others at 1.3 times the local noise");
    script_set(f, REST_AT, STRANGER, 1.15);
    solve(f, &r);
    assert_int_equal(r.status, RECTCAL_OK);
    assert_int_equal(r.dropped_views, 1u << STRANGER);
}

/* ---- two views from elsewhere (drop_pair) ------------------------------------- */

static uint32_t tried[8]; /* the pairs the control left out, in order */
static int n_tried;

/*
 * The control: eight views, 1 and 6 through 1.8 times the focal length.
 * No single view's others are clean (8 solves), so the pairs of the four
 * views whose others fit best are left out (6 solves, one more to come
 * back to the clean pair's rest unless it was last); only the rest of 1
 * and 6 is clean, it misses each by more than drop_view_ratio, and both
 * are dropped. Where the check cannot run: refused, the views disagreeing.
 */
static void the_pair_alone_is_dropped(void **state)
{
    fixture_t *f = *state;
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_result_t r;
    int k, at = -1;
    assert_int_equal(f->plain.status, RECTCAL_ERR_UNDERDETERMINED);
    assert_int_equal(f->plain.advice, RECTCAL_ADVICE_CHECK_VIEWS);
    script_set(f, AS_IS, -1, 0.0);
    solve(f, &r);
    printf("unscripted: %d solves, %d measures, dropped %#x; the pairs tried", script.solves,
           script.measures, r.dropped_views);
    for (k = 0; k < script.n_pairs; k++) {
        printf(" %#x", script.pairs[k]);
        if (script.pairs[k] == PAIR && at < 0)
            at = k;
    }
    printf("; misses %.1f, %.1f\n", script.ratio[1], script.ratio[6]);
    assert_int_equal(r.status, RECTCAL_OK);
    assert_int_equal(r.dropped_views, PAIR);
    assert_true(script.n_pairs >= 6 && at >= 0);
    assert_int_equal(script.solves, N_PAIR + 6 + (at == 5 ? 0 : 1));
    assert_true(script.ratio[1] >= p.drop_view_ratio && script.ratio[6] >= p.drop_view_ratio);
    for (n_tried = 0; n_tried < 6; n_tried++)
        tried[n_tried] = script.pairs[n_tried];
}

/* Another pair's rest clean too (the first tried other than 1 and 6, and
 * the last): which pair does not belong is not known, none is dropped. */
static void two_clean_pairs_drop_nothing(void **state)
{
    fixture_t *f = *state;
    rectcal_result_t r;
    uint32_t other = tried[0] == PAIR ? tried[1] : tried[0];
    assert_int_equal(n_tried, 6);
    script_subset(f, OTHERS_CLEAN, other);
    solve(f, &r);
    assert_dropped_nothing(f, &r, "another pair's rest clean too");
    script_subset(f, OTHERS_CLEAN, tried[5] == PAIR ? tried[4] : tried[5]);
    solve(f, &r);
    assert_dropped_nothing(f, &r, "the last pair's rest clean too");
}

/* A pair's rest unsolvable (the first tried, or 1 and 6's own): it
 * might have been clean, none is dropped. */
static void an_unsolvable_rest_drops_nothing(void **state)
{
    fixture_t *f = *state;
    rectcal_result_t r;
    script_subset(f, OTHERS_FAIL, tried[0] == PAIR ? tried[1] : tried[0]);
    solve(f, &r);
    assert_dropped_nothing(f, &r, "a pair's rest unsolvable");
    script_subset(f, OTHERS_FAIL, PAIR);
    solve(f, &r);
    assert_dropped_nothing(f, &r, "the strangers' rest unsolvable");
}

/* One of the two missed by less than drop_view_ratio times the rest's
 * noise (view 6, 0.9 Q): none is dropped; at 1.1 Q, both are. The rest
 * must fit at 1.2 times the local noise: at 1.3, none is dropped. */
static void each_of_the_pair_is_missed_by_the_rest(void **state)
{
    fixture_t *f = *state;
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_result_t r;
    script_set(f, MISSED_BY, 6, 0.9 * p.drop_view_ratio);
    script.out = 0;
    script.when = PAIR;
    solve(f, &r);
    assert_dropped_nothing(f, &r, "view 6 missed by 0.9 drop_view_ratio");
    script_set(f, MISSED_BY, 6, 1.1 * p.drop_view_ratio);
    script.out = 0;
    script.when = PAIR;
    solve(f, &r);
    assert_int_equal(r.status, RECTCAL_OK);
    assert_int_equal(r.dropped_views, PAIR);
    script_subset(f, REST_AT, PAIR);
    script.factor = 1.3;
    solve(f, &r);
    assert_dropped_nothing(f, &r, "the strangers' rest at 1.3 times the local noise");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_stranger_alone_is_dropped),
        cmocka_unit_test(two_clean_subsets_drop_nothing),
        cmocka_unit_test(an_unsolvable_subset_drops_nothing),
        cmocka_unit_test(an_unmeasured_view_drops_nothing),
        cmocka_unit_test(the_miss_must_be_large_and_alone),
        cmocka_unit_test(the_rest_must_fit_at_the_local_noise),
    };
    const struct CMUnitTest pair_tests[] = {
        cmocka_unit_test(the_pair_alone_is_dropped),
        cmocka_unit_test(two_clean_pairs_drop_nothing),
        cmocka_unit_test(an_unsolvable_rest_drops_nothing),
        cmocka_unit_test(each_of_the_pair_is_missed_by_the_rest),
    };
    int failed = cmocka_run_group_tests_name("one view from elsewhere", tests, setup, teardown);
    return failed + cmocka_run_group_tests_name("two views from elsewhere", pair_tests, setup_pair,
                                                teardown);
}
