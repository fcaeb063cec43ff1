/*
 * test_jackknife.c: the views' jackknife (rectcal_calib_params_t
 * jackknife_min_views, result sigma_jackknife, warning views_disagree),
 * by Monte Carlo on eight synthetic views.
 *
 * Two kinds of error:
 *   - independent noise, 0.2 px on every point: what the Jacobian's sigma
 *     assumes. Both sigmas must then match the spread of the estimates
 *     over the trials, and the warning must stay quiet;
 *   - the same noise plus one error shared by all the points of a side: a
 *     shift along the side's normal, 0.3 px rms over the sides (an edge
 *     detector biased by the side's shading, a margin of paper curled the
 *     same way along its length). The Jacobian's sigma counts 30 points a
 *     side as 30 independent measurements and falls well short of the
 *     spread; the jackknife's must still match it, and the warning must
 *     say so.
 * "Match": the rms of the predicted sigmas over the trials within 25% of
 * the empirical standard deviation of the estimates (issue 4's tolerance
 * for the Jacobian's sigma), for fx, u0 and v0. Measured (seeds fixed):
 * the Jacobian 0.91-1.08 of the spread with independent noise and
 * 0.40-0.52 with the shared shifts, the jackknife 1.07-1.20 and 1.10-1.13
 * (it errs high by design: the jackknife variance is biased upwards; with
 * the first 5 views 1.19-1.28).
 * Then: the warning's false alarms with 5 views (its threshold there,
 * lib/views.c jk_disagree), the leave-one-view-out check's refits reused
 * as the jackknife's against the jackknife's own (bit for bit), and a
 * refit stopped short by refine_max_iterations leaving the jackknife
 * unmeasured.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "rectcal.h"
#include "refine_scenes.h"
#include "testutil.h"

#define N_VIEWS 8
#define PTS 30

/* 200 trials (issue 4's count for the Jacobian's sigma); under valgrind
 * (tests/valgrind.sh sets RECTCAL_UNDER_VALGRIND) 12, and the statistics
 * are printed but not held to their tolerances: its job there is memory. */
static int under_valgrind(void)
{
    return getenv("RECTCAL_UNDER_VALGRIND") != NULL;
}

static int n_trials(void)
{
    return under_valgrind() ? 12 : 200;
}

/* The eight views of refine_scenes.h's scene_ring. */
static void scene_eight(scene_t *s, double noise_px)
{
    assert_int_equal(scene_ring(s, N_VIEWS, noise_px, PTS), 0);
}

/* Shift every point of each side of view vw by one N(0, bias_px) along
 * the side's normal (from its end points). */
static void bias_sides(rectcal_view_t *vw, double *pts, double bias_px, scene_rng_t *rng)
{
    int side, j, n;
    for (side = 0; side < 4; side++) {
        double *q = pts + 2 * PTS * side, du, dv, len, d;
        n = vw->n[side];
        du = q[2 * (n - 1)] - q[0];
        dv = q[2 * (n - 1) + 1] - q[1];
        len = sqrt(du * du + dv * dv);
        d = bias_px * scene_rng_gauss(rng);
        for (j = 0; j < n; j++) {
            q[2 * j] += d * -dv / len;
            q[2 * j + 1] += d * du / len;
        }
    }
}

typedef struct {
    int n, n_jk, n_warned;
    double sum[3], sum2[3];  /* fx, u0, v0 estimates */
    double jac2[3], jk2[3];  /* sums of the predicted variances */
    double max_ratio;        /* the largest jackknife / Jacobian sigma of fx, u0, v0 */
} stats_t;

static void run_trials_of(stats_t *st, int n_views, int trials, double bias_px, uint64_t seed)
{
    static double pts[N_VIEWS][8 * PTS];
    rectcal_view_t views[N_VIEWS];
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_result_t r;
    scene_rng_t rng;
    scene_t s;
    cs_engine_t e;
    int t, v, i;

    memset(st, 0, sizeof(*st));
    scene_eight(&s, 0.2);
    assert_non_null(cs_engine(&e, N_VIEWS, PTS));
    scene_rng_seed(&rng, seed);
    for (t = 0; t < trials; t++) {
        double est[3], jac[3], jk[3];
        double ratio = 0.0;
        for (v = 0; v < n_views; v++) {
            assert_status(scene_sample_view(&views[v], pts[v], &s, v, &rng), RECTCAL_OK);
            bias_sides(&views[v], pts[v], bias_px, &rng);
        }
        assert_status(rectcal_calib_solve(e.calib, &r, views, n_views, s.width, s.height, &p),
                      RECTCAL_OK);
        assert_int_equal(r.dropped_views, 0);
        est[0] = r.cam.fx, est[1] = r.cam.u0, est[2] = r.cam.v0;
        jac[0] = r.sigma.fx, jac[1] = r.sigma.u0, jac[2] = r.sigma.v0;
        jk[0] = r.sigma_jackknife.fx, jk[1] = r.sigma_jackknife.u0, jk[2] = r.sigma_jackknife.v0;
        st->n++;
        st->n_jk += r.has_jackknife;
        st->n_warned += (r.warnings >> RECTCAL_WARN_VIEWS_DISAGREE) & 1u;
        for (i = 0; i < 3; i++) {
            ratio = jk[i] / jac[i] > ratio ? jk[i] / jac[i] : ratio;
            st->sum[i] += est[i];
            st->sum2[i] += est[i] * est[i];
            st->jac2[i] += jac[i] * jac[i];
            st->jk2[i] += jk[i] * jk[i];
        }
        st->max_ratio = ratio > st->max_ratio ? ratio : st->max_ratio;
    }
    cs_engine_free(&e);
}

static void run_trials(stats_t *st, double bias_px, uint64_t seed)
{
    run_trials_of(st, N_VIEWS, n_trials(), bias_px, seed);
}

/* Prints the table and returns, per parameter, the empirical sd and the
 * rms of the two predictions. */
static void report(const char *what, const stats_t *st, double sd[3], double jac[3], double jk[3])
{
    static const char *const names[] = {"fx", "u0", "v0"};
    int i;
    printf("%s: %d trials, jackknife measured in %d, views_disagree in %d\n", what, st->n,
           st->n_jk, st->n_warned);
    for (i = 0; i < 3; i++) {
        double m = st->sum[i] / st->n;
        sd[i] = sqrt((st->sum2[i] / st->n - m * m) * st->n / (st->n - 1));
        jac[i] = sqrt(st->jac2[i] / st->n);
        jk[i] = sqrt(st->jk2[i] / st->n);
        printf("  %s: empirical sd %.3f px; Jacobian sigma %.3f (%.2f of it), jackknife %.3f "
               "(%.2f)\n",
               names[i], sd[i], jac[i], jac[i] / sd[i], jk[i], jk[i] / sd[i]);
    }
}

/* run_trials, then report; every trial must have measured the jackknife.
 * Returns whether the statistics are to be held to their tolerances (not
 * under valgrind). */
static int measure(stats_t *st, double sd[3], double jac[3], double jk[3], double bias_px,
                   uint64_t seed, const char *what)
{
    run_trials(st, bias_px, seed);
    report(what, st, sd, jac, jk);
    assert_int_equal(st->n_jk, st->n);
    return !under_valgrind();
}

static void with_independent_noise_both_sigmas_match_the_spread(void **state)
{
    stats_t st;
    double sd[3], jac[3], jk[3];
    int i;
    (void)state;
    if (!measure(&st, sd, jac, jk, 0.0, 11, "independent noise 0.2 px"))
        return;
    for (i = 0; i < 3; i++) {
        assert_rel(jac[i], sd[i], 0.25, "Jacobian sigma / spread");
        assert_rel(jk[i], sd[i], 0.25, "jackknife sigma / spread");
    }
    /* chance alone: 8 views' threshold (lib/views.c, jk_disagree) is far
     * out in the tail */
    assert_true(st.n_warned <= st.n / 50);
}

static void with_errors_shared_along_a_side_only_the_jackknife_matches(void **state)
{
    stats_t st;
    double sd[3], jac[3], jk[3];
    int i;
    (void)state;
    if (!measure(&st, sd, jac, jk, 0.3, 12, "plus a shift shared along each side, 0.3 px"))
        return;
    for (i = 0; i < 3; i++) {
        assert_true(jac[i] / sd[i] < 0.6); /* the Jacobian's sigma under-states it */
        assert_rel(jk[i], sd[i], 0.25, "jackknife sigma / spread");
    }
    assert_true(st.n_warned >= st.n / 2);
}

/*
 * The false alarms of views_disagree at the fewest views the jackknife
 * runs on by default: the first 5 of the eight views, independent noise
 * only, 1000 trials (6 s here). The threshold on the ratio of the two
 * sigmas at 5 views (lib/views.c, jk_disagree: 3.75) is set for a chance
 * rate below 1e-3 per solve on this scene (measured there, other noise:
 * 4 in 20000); here at most 1 in 1000 (measured: 0; the fixed 2.5 used
 * before warned in 31). The jackknife errs higher with few views: printed,
 * its rms over the spread of the estimates.
 */
static void views_disagree_rarely_fires_by_chance_with_five_views(void **state)
{
    stats_t st;
    double sd[3], jac[3], jk[3];
    int trials = under_valgrind() ? 12 : 1000;
    (void)state;
    run_trials_of(&st, 5, trials, 0.0, 21);
    report("5 views, independent noise 0.2 px", &st, sd, jac, jk);
    printf("  the largest ratio of the jackknife's sigma to the Jacobian's: %.2f\n",
           st.max_ratio);
    assert_int_equal(st.n_jk, st.n);
    assert_true(st.n_warned <= st.n / 1000);
}

/* Outlying points: 3% of every view's thrown 5-20 px (the automatic robust
 * stage's evidence, so the leave-one-view-out check runs). */
static void throw_some(rectcal_view_t *vw, double *pts, scene_rng_t *rng)
{
    int side, j;
    for (side = 0; side < 4; side++)
        for (j = 0; j < vw->n[side]; j++)
            if (scene_rng_uniform(rng) < 0.03) {
                double *q = pts + 2 * PTS * side + 2 * j;
                double a = 2.0 * CS_PI * scene_rng_uniform(rng);
                double m = 5.0 + 15.0 * scene_rng_uniform(rng);
                q[0] += m * cos(a);
                q[1] += m * sin(a);
            }
}

/* The eight views with independent 0.2 px noise (seed), outliers thrown
 * or not. */
static void sample_eight(rectcal_view_t *views, double (*pts)[8 * PTS], const scene_t *s,
                         int outliers, uint64_t seed)
{
    scene_rng_t rng;
    int v;
    scene_rng_seed(&rng, seed);
    for (v = 0; v < N_VIEWS; v++) {
        assert_status(scene_sample_view(&views[v], pts[v], s, v, &rng), RECTCAL_OK);
        if (outliers)
            throw_some(&views[v], pts[v], &rng);
    }
}

/*
 * Where the leave-one-view-out check ran and dropped nothing, the
 * jackknife reuses its refits (lib/views.c, rectcal_views_drop_view): they must be the
 * refits the jackknife makes itself. Eight views with outliers (the robust
 * stage runs, so does the check), the default against drop_view_ratio 0
 * (no check: the jackknife refits): sigma_jackknife the same bit for bit.
 */
static void the_checks_refits_are_the_jackknifes(void **state)
{
    static double pts[N_VIEWS][8 * PTS];
    rectcal_view_t views[N_VIEWS];
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_result_t with, without;
    scene_t s;
    cs_engine_t e;
    (void)state;
    scene_eight(&s, 0.2);
    assert_non_null(cs_engine(&e, N_VIEWS, PTS));
    sample_eight(views, pts, &s, 1, 31);
    assert_status(rectcal_calib_solve(e.calib, &with, views, N_VIEWS, s.width, s.height, &p),
                  RECTCAL_OK);
    p.drop_view_ratio = 0.0;
    assert_status(rectcal_calib_solve(e.calib, &without, views, N_VIEWS, s.width, s.height, &p),
                  RECTCAL_OK);
    printf("outliers: robust loss %.3f px, checked %d / %d, dropped %#x; jackknife fx %.17g / "
           "%.17g, u0 %.17g / %.17g\n",
           with.robust_loss_px, with.left_out_checked, without.left_out_checked,
           with.dropped_views, with.sigma_jackknife.fx, without.sigma_jackknife.fx,
           with.sigma_jackknife.u0, without.sigma_jackknife.u0);
    assert_true(with.warnings & (1u << RECTCAL_WARN_OUTLIERS));
    assert_int_equal(with.left_out_checked, 1);
    assert_int_equal(without.left_out_checked, 0);
    assert_int_equal(with.dropped_views, 0);
    assert_int_equal(with.has_jackknife, 1);
    assert_int_equal(without.has_jackknife, 1);
    assert_true(memcmp(&with.sigma_jackknife, &without.sigma_jackknife,
                       sizeof(with.sigma_jackknife)) == 0);
    assert_true(with.cam.fx == without.cam.fx);
    cs_engine_free(&e);
}

/*
 * A refit stopped by refine_max_iterations before it converged sits
 * between the optimum of all and the others' own: counted, it would
 * shrink the jackknife towards 0. With 2 steps per fit (the refits from
 * the optimum need more to meet the step tolerance; with outliers 3 now
 * suffice, the robust fit handing over to its exact-curvature stage after
 * one step) the jackknife is not measured, clean (the jackknife's own
 * refits) and with outliers (the check's refits, then its own); with the
 * default 50 it is.
 */
static void a_refit_that_stops_short_leaves_the_jackknife_unmeasured(void **state)
{
    static double pts[N_VIEWS][8 * PTS];
    rectcal_view_t views[N_VIEWS];
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_result_t r;
    scene_t s;
    cs_engine_t e;
    int outliers;
    (void)state;
    scene_eight(&s, 0.2);
    assert_non_null(cs_engine(&e, N_VIEWS, PTS));
    for (outliers = 0; outliers < 2; outliers++) {
        sample_eight(views, pts, &s, outliers, 41);
        p.refine_max_iterations = 50;
        assert_status(rectcal_calib_solve(e.calib, &r, views, N_VIEWS, s.width, s.height, &p),
                      RECTCAL_OK);
        assert_int_equal(r.has_jackknife, 1);
        assert_int_equal(r.left_out_checked, outliers);
        p.refine_max_iterations = 2;
        assert_status(rectcal_calib_solve(e.calib, &r, views, N_VIEWS, s.width, s.height, &p),
                      RECTCAL_OK);
        printf("%s, 2 steps: method %s, checked %d, has_jackknife %d, sigma_jackknife.fx %g\n",
               outliers ? "outliers" : "clean",
               r.method == RECTCAL_METHOD_REFINED ? "refined" : "paper", r.left_out_checked,
               r.has_jackknife, r.sigma_jackknife.fx);
        assert_int_equal(r.method, RECTCAL_METHOD_REFINED);
        assert_int_equal(r.left_out_checked, outliers);
        assert_int_equal(r.has_jackknife, 0);
        assert_true(r.sigma_jackknife.fx == 0.0);
        assert_false(r.warnings & (1u << RECTCAL_WARN_VIEWS_DISAGREE));
    }
    cs_engine_free(&e);
}

/* Fewer views than jackknife_min_views, or the check off: no jackknife. */
static void the_jackknife_runs_from_its_minimum_of_views(void **state)
{
    static double pts[N_VIEWS][8 * PTS];
    rectcal_view_t views[N_VIEWS];
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_result_t r;
    scene_rng_t rng;
    scene_t s;
    cs_engine_t e;
    int v;
    (void)state;
    scene_eight(&s, 0.2);
    assert_non_null(cs_engine(&e, N_VIEWS, PTS));
    scene_rng_seed(&rng, 3);
    for (v = 0; v < N_VIEWS; v++)
        assert_status(scene_sample_view(&views[v], pts[v], &s, v, &rng), RECTCAL_OK);
    assert_int_equal(p.jackknife_min_views, 5);
    assert_status(rectcal_calib_solve(e.calib, &r, views, 4, s.width, s.height, &p), RECTCAL_OK);
    assert_int_equal(r.has_jackknife, 0);
    assert_true(r.sigma_jackknife.fx == 0.0);
    assert_status(rectcal_calib_solve(e.calib, &r, views, 5, s.width, s.height, &p), RECTCAL_OK);
    assert_int_equal(r.has_jackknife, 1);
    assert_true(r.sigma_jackknife.fx > 0.0 && r.sigma_jackknife.u0 > 0.0);
    assert_true(r.sigma_jackknife.lambda == 0.0); /* held at 1: fixed parameters stay 0 */
    p.jackknife_min_views = 0;
    assert_status(rectcal_calib_solve(e.calib, &r, views, 8, s.width, s.height, &p), RECTCAL_OK);
    assert_int_equal(r.has_jackknife, 0);
    p.jackknife_min_views = 2; /* one view left: nothing to refine */
    assert_status(rectcal_calib_solve(e.calib, &r, views, 8, s.width, s.height, &p),
                  RECTCAL_ERR_ARGUMENT);
    p.jackknife_min_views = -1;
    assert_status(rectcal_calib_solve(e.calib, &r, views, 8, s.width, s.height, &p),
                  RECTCAL_ERR_ARGUMENT);
    p = rectcal_calib_params_default();
    p.method = RECTCAL_METHOD_PAPER; /* the jackknife is the refinement's */
    assert_status(rectcal_calib_solve(e.calib, &r, views, 8, s.width, s.height, &p), RECTCAL_OK);
    assert_int_equal(r.has_jackknife, 0);
    cs_engine_free(&e);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_jackknife_runs_from_its_minimum_of_views),
        cmocka_unit_test(with_independent_noise_both_sigmas_match_the_spread),
        cmocka_unit_test(with_errors_shared_along_a_side_only_the_jackknife_matches),
        cmocka_unit_test(views_disagree_rarely_fires_by_chance_with_five_views),
        cmocka_unit_test(the_checks_refits_are_the_jackknifes),
        cmocka_unit_test(a_refit_that_stops_short_leaves_the_jackknife_unmeasured),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
