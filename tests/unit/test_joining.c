/*
 * test_joining.c: the joining of views (lib/views.c,
 * rectcal_views_solve_joined) when the refined method's start on a subset
 * comes back ambiguous. On udacity's 16 views with the ends of every side
 * cut off (test_refine_real,
 * a_set_the_paper_cannot_start_is_joined_from_a_refined_subset) the paper's
 * method refuses four views and its alternation finds no root on the 12
 * left; the refined method's start on those 12 (refined_start) calibrates,
 * and the four are joined. An ambiguous start there is no start: the
 * weakest view is taken away and the rest tried again, and where every
 * start is ambiguous the set is refused with the paper's error, never
 * answered from an ambiguous subset. No real set makes the refined start
 * ambiguous on demand, so this test links the library with -Wl,--wrap of
 * rectcal_cand_solve_views (the Makefile's TEST_WRAP_test_joining; the
 * calls of calib.c and views.c go through the wrap): each runs for real,
 * and the first n refined starts of the joining (the refined method,
 * forced: refined_start's; the test's own parameters force nothing) are
 * then answered ambiguous.
 */
#include "testutil.h"

#include <string.h>

#include "obs_set.h"
#include "rectcal.h"

#include "../../lib/calib_int.h"

rectcal_status_t __real_rectcal_cand_solve_views(rectcal_calib_t *calib, rectcal_result_t *result,
                                                 const rectcal_view_t *views, int n_views,
                                                 int width, int height,
                                                 const rectcal_calib_params_t *p);
rectcal_status_t __wrap_rectcal_cand_solve_views(rectcal_calib_t *calib, rectcal_result_t *result,
                                                 const rectcal_view_t *views, int n_views,
                                                 int width, int height,
                                                 const rectcal_calib_params_t *p);

static struct {
    int ambiguous;          /* refined attempts to answer ambiguous */
    int refined;            /* refined starts seen */
    int views[32];          /* the views of each */
} script;

rectcal_status_t __wrap_rectcal_cand_solve_views(rectcal_calib_t *calib, rectcal_result_t *result,
                                                 const rectcal_view_t *views, int n_views,
                                                 int width, int height,
                                                 const rectcal_calib_params_t *p)
{
    rectcal_status_t st =
        __real_rectcal_cand_solve_views(calib, result, views, n_views, width, height, p);
    if (p->method != RECTCAL_METHOD_REFINED || !p->force)
        return st;
    if (script.refined < 32)
        script.views[script.refined] = n_views;
    if (script.refined++ < script.ambiguous) {
        result->status = RECTCAL_AMBIGUOUS;
        return RECTCAL_AMBIGUOUS;
    }
    return st;
}

typedef struct {
    obs_set_t obs;
    void *mem;
    rectcal_calib_t *c;
    rectcal_view_t cut[RECTCAL_MAX_VIEWS];
    uint32_t four; /* the views the paper's method refuses */
} fixture_t;

static int setup(void **state)
{
    static const char *const refused[] = {"calibration6", "calibration8", "calibration12",
                                          "calibration19"};
    fixture_t *f = calloc(1, sizeof(*f));
    int v, k;
    *state = f;
    if (!f)
        return -1;
    f->c = read_set(&f->obs, &f->mem, "udacity-lane-camcal", "all");
    if (f->obs.n_views != 16)
        return -1;
    cut_side_ends(f->cut, &f->obs);
    for (v = 0; v < f->obs.n_views; v++)
        for (k = 0; k < 4; k++)
            if (strcmp(f->obs.names[v], refused[k]) == 0)
                f->four |= 1u << v;
    return 0;
}

static int teardown(void **state)
{
    fixture_t *f = *state;
    if (!f)
        return 0;
    free(f->mem);
    obs_free(&f->obs);
    free(f);
    return 0;
}

static int bits(uint32_t m)
{
    int n = 0;
    for (; m; m &= m - 1)
        n++;
    return n;
}

static rectcal_status_t solve(fixture_t *f, rectcal_result_t *r, int ambiguous)
{
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_status_t st;
    memset(&script, 0, sizeof(script));
    script.ambiguous = ambiguous;
    st = rectcal_calib_solve(f->c, r, f->cut, f->obs.n_views, f->obs.width, f->obs.height, &p);
    printf("%d refined starts ambiguous: %s, %d refined starts (first on %d views), joined %#x, "
           "f %.2f, rms %.3f px\n",
           ambiguous, rectcal_status_name(st), script.refined, script.views[0], r->joined_views,
           st == RECTCAL_OK ? r->cam.fx : 0.0, st == RECTCAL_OK ? r->rms_px : 0.0);
    return st;
}

/* Unscripted: one refined start, on the 12 views, and the four joined
 * (as test_refine_real has it). */
static void the_refined_start_joins_the_four(void **state)
{
    fixture_t *f = *state;
    rectcal_result_t r;
    assert_status(solve(f, &r, 0), RECTCAL_OK);
    assert_int_equal(script.refined, 1);
    assert_int_equal(script.views[0], 12);
    assert_int_equal(r.joined_views, f->four);
    assert_true(r.warnings & (1u << RECTCAL_WARN_PAPER_FALLBACK));
}

/* The start on the 12 ambiguous: it is not taken; one more view (the one
 * of least perspective) is taken away, the start on 11 calibrates, and
 * five views are joined, the four among them. */
static void an_ambiguous_start_takes_one_more_view_away(void **state)
{
    fixture_t *f = *state;
    rectcal_result_t r;
    assert_status(solve(f, &r, 1), RECTCAL_OK);
    assert_int_equal(script.refined, 2);
    assert_int_equal(script.views[0], 12);
    assert_int_equal(script.views[1], 11);
    assert_int_equal(r.method, RECTCAL_METHOD_REFINED);
    assert_int_equal(bits(r.joined_views), 5);
    assert_int_equal(r.joined_views & f->four, f->four);
    assert_true(r.warnings & (1u << RECTCAL_WARN_JOINED));
    assert_true(r.rms_px < 1.0);
}

/* Every start ambiguous: the start on 12 is refused, a view taken away,
 * and on the 11 left the paper's alternation leaves the distortion's
 * domain, its start from the refined method is refused too, and a
 * distortion_domain is no view's fault to take away (rectcal_views_joinable):
 * the set is refused with the paper's error on all the views (its first
 * refused view's parallel_sides), no calibration in the result. */
static void starts_all_ambiguous_refuse_the_set(void **state)
{
    fixture_t *f = *state;
    rectcal_result_t r;
    int i;
    assert_status(solve(f, &r, 1000), RECTCAL_ERR_PARALLEL_SIDES);
    assert_int_equal(r.status, RECTCAL_ERR_PARALLEL_SIDES);
    assert_int_equal(script.refined, 2);
    for (i = 0; i < script.refined; i++)
        assert_int_equal(script.views[i], 12 - i);
    assert_int_equal(r.joined_views, 0);
    assert_int_equal(r.n_candidates, 0);
    assert_true(r.cam.fx == 0.0 && r.rms_px == 0.0);
    assert_true(r.bad_view >= 0 && ((f->four >> r.bad_view) & 1u));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_refined_start_joins_the_four),
        cmocka_unit_test(an_ambiguous_start_takes_one_more_view_away),
        cmocka_unit_test(starts_all_ambiguous_refuse_the_set),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
