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
 * The scene: five views of one camera (scene_random, seed 2001, 0.1 px),
 * the second through 1.8 times the focal length (put_stranger), the one
 * test_refine drops. Unscripted, it is dropped here too (the control);
 * each scripted case that breaks one rule drops nothing, and its result
 * is the one where the check could not run, to the byte: a refusal, the
 * views disagreeing (advice check_views; the jackknife's refits stop short
 * in that bent fit, so by at least the spread they give: jackknife_short).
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

#define N_VIEWS 5
#define STRANGER 1

/* What one left-out view's calls return; view -1: nothing scripted. */
typedef enum {
    AS_IS,          /* the real answers */
    OTHERS_CLEAN,   /* the others of view look like a clean calibration */
    OTHERS_FAIL,    /* the others of view cannot be solved */
    MEASURE_FAIL,   /* the view cannot be measured against its others */
    MISSED_BY,      /* the view's rms under its others set to factor times their noise */
    REST_AT         /* the others of view fit at factor times the local noise */
} script_kind_t;

static struct {
    const rectcal_view_t *all; /* the test's views, to tell which one is left out */
    script_kind_t kind;
    int view;
    double factor;
    double others_at; /* > 0: every other view's rms so many times its others' noise */
    int solves, measures; /* calls seen */
    double ratio[N_VIEWS]; /* the left-out ratio each view's measure returned */
} script;

/* The one of the test's views missing from views[0..n-1], or -1. */
static int left_out_of(const rectcal_view_t *views, int n)
{
    int j, i;
    for (j = 0; j < N_VIEWS; j++) {
        for (i = 0; i < n; i++)
            if (views[i].pts[0] == script.all[j].pts[0])
                break;
        if (i == n)
            return j;
    }
    return -1;
}

/* The view measured: the test's view with the same points. */
static int view_index(const rectcal_view_t *view)
{
    int j;
    for (j = 0; j < N_VIEWS; j++)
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
    int j = left_out_of(views, n_views);
    script.solves++;
    if (j < 0 || j != script.view)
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
    script.measures++;
    if (j == script.view && script.kind == MEASURE_FAIL)
        return RECTCAL_ERR_NO_SOLUTION;
    if (j == script.view && script.kind == MISSED_BY && st == RECTCAL_OK)
        out->rms_px = script.factor * calibration->noise_px;
    else if (j >= 0 && script.others_at > 0.0 && st == RECTCAL_OK)
        out->rms_px = script.others_at * calibration->noise_px;
    if (j >= 0 && st == RECTCAL_OK && calibration->noise_px > 0.0)
        script.ratio[j] = out->rms_px / calibration->noise_px;
    return st;
}

typedef struct {
    scene_t s;
    cs_obs_t o, o2;
    cs_engine_t e;
    rectcal_result_t plain; /* the result where the check cannot run */
} fixture_t;

static void script_set(const fixture_t *f, script_kind_t kind, int view, double factor)
{
    memset(&script, 0, sizeof(script));
    script.all = f->o.views;
    script.kind = kind;
    script.view = view;
    script.factor = factor;
}

static int setup(void **state)
{
    fixture_t *f = calloc(1, sizeof(*f));
    rectcal_calib_params_t p = rectcal_calib_params_default();
    scene_rng_t rng;
    if (!f)
        return -1;
    scene_rng_seed(&rng, 2001);
    if (scene_random(&f->s, N_VIEWS, 0.1, 60, &rng) != 0 || cs_sample(&f->o, &f->s, 1) != 0)
        return -1;
    put_stranger(&f->o, &f->o2, &f->s, STRANGER, 1, 8);
    if (!cs_engine(&f->e, N_VIEWS, 60))
        return -1;
    /* the check needs every view's others solved: the first failing, it
     * returns at once and the caller solves again as if it had not run */
    script_set(f, OTHERS_FAIL, 0, 0.0);
    rectcal_calib_solve(f->e.calib, memset(&f->plain, 0, sizeof(f->plain)), f->o.views, N_VIEWS,
                        f->s.width, f->s.height, &p);
    if (script.solves != 1)
        return -1;
    *state = f;
    return 0;
}

static int teardown(void **state)
{
    fixture_t *f = *state;
    if (!f)
        return 0;
    cs_engine_free(&f->e);
    cs_free(&f->o);
    cs_free(&f->o2);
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
    rectcal_calib_solve(f->e.calib, r, f->o.views, N_VIEWS, f->s.width, f->s.height, &p);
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
    return cmocka_run_group_tests(tests, setup, teardown);
}
