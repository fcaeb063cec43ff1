/*
 * slow_refine.c (make check-slow): Monte Carlo of the joint refinement.
 *
 * 1. The paper's scene (METHOD.md §9, two views, 501 points per side, the
 *    aspect unknown) with uniform noise of +-0.5 px and +-3 px on both
 *    coordinates of every edge point (the paper's §5.1.2), 200 trials per
 *    level with fixed seeds, the same noisy points for both methods: the
 *    paper's method (15 rounds, as its Figs. 11-13) and the default
 *    (refined). The refinement must have the lower rms error in u0, v0, f,
 *    k1, k2 and the aspect, at both levels.
 * 2. The predicted sigma (the mean over the trials of the sigma the
 *    refinement reports) against the empirical spread (the standard
 *    deviation of the errors over the trials), for u0, v0, f, k1, k2 and
 *    the aspect, in the paper's scene at +-0.5 px and in a four-view scene
 *    (refine_scenes.h, Gaussian 0.3 px, 60 points per side, the aspect
 *    unknown): the ratio within [0.75, 1.25] (the brief's +-25%). The
 *    sample standard deviation of 200 trials has a relative spread of
 *    1/sqrt(2 * 199) = 5%, so a correct sigma lands inside with room to
 *    spare, and a sigma that ignored the poses' degrees of freedom or the
 *    parameters' correlations would not.
 * 3. The automatic robust stage (lib/refine.c): it must not run on the
 *    scenes above (noise without outliers: at most 1% of the trials, a
 *    Gaussian second difference beyond 5 robust sigmas being a 1 in 1.7
 *    million event), and with outliers (the four-view scene, Gaussian
 *    0.3 px, 3% of the points thrown 5-20 px in random directions, as in
 *    test_refine) it must run in every trial answered (at most 1% refused)
 *    and its sigmas (the M-estimator's, lib/refine.c's statistics) must
 *    again predict the spread within [0.75, 1.25].
 * Prints the tables the README quotes.
 */
#include "testutil.h"

#include "unit/refine_scenes.h"

#define TRIALS 200
#define NP_ 6

static const char *const names[NP_] = {"u0 (px)", "v0 (px)", "f (px)", "k1", "k2", "aspect"};

typedef struct {
    double sum[NP_], sum2[NP_], sig[NP_];
    int n, failed, robust; /* robust: trials where the automatic robust stage ran */
    int flagged;           /* trials where the target test flagged a view (target_not_flat) */
} acc_t;

static void add(acc_t *a, const rectcal_result_t *r, const scene_t *s)
{
    double e[NP_], sg[NP_];
    int i;
    e[0] = r->cam.u0 - s->cam.u0;
    e[1] = r->cam.v0 - s->cam.v0;
    e[2] = r->cam.fx - s->cam.fx;
    e[3] = r->dist.k[0] - s->dist.k[0];
    e[4] = r->dist.k[1] - s->dist.k[1];
    e[5] = r->aspect - s->ab / s->bc;
    sg[0] = r->sigma.u0;
    sg[1] = r->sigma.v0;
    sg[2] = r->sigma.fx;
    sg[3] = r->sigma.k[0];
    sg[4] = r->sigma.k[1];
    sg[5] = r->sigma.aspect;
    for (i = 0; i < NP_; i++) {
        a->sum[i] += e[i];
        a->sum2[i] += e[i] * e[i];
        a->sig[i] += sg[i];
    }
    a->n++;
    if (r->warnings & (1u << RECTCAL_WARN_OUTLIERS))
        a->robust++;
    if (r->warnings & (1u << RECTCAL_WARN_TARGET_NOT_FLAT))
        a->flagged++;
}

static double rms(const acc_t *a, int i)
{
    return a->n ? sqrt(a->sum2[i] / a->n) : HUGE_VAL;
}

static double sd(const acc_t *a, int i)
{
    double m = a->sum[i] / a->n;
    return a->n > 1 ? sqrt((a->sum2[i] - a->n * m * m) / (a->n - 1)) : HUGE_VAL;
}

static double predicted(const acc_t *a, int i)
{
    return a->n ? a->sig[i] / a->n : 0.0;
}

/* Throws each point of o with probability frac 5-20 px in a random direction. */
static void throw_outliers(cs_obs_t *o, int n_views, double frac, uint64_t seed)
{
    scene_rng_t rng;
    int v, side, j;
    scene_rng_seed(&rng, seed);
    for (v = 0; v < n_views; v++)
        for (side = 0; side < 4; side++)
            for (j = 0; j < o->views[v].n[side]; j++)
                if (scene_rng_uniform(&rng) < frac) {
                    double *q = (double *)o->views[v].pts[side] + 2 * j;
                    double a = cs_uniform(&rng, 0, 2 * CS_PI), m = cs_uniform(&rng, 5, 20);
                    q[0] += m * cos(a);
                    q[1] += m * sin(a);
                }
}

/* Trials of scene s (noise as given in s) by both methods; with
 * outlier_frac > 0 that fraction of the points thrown away first. */
static void run_with(acc_t *paper, acc_t *refined, const scene_t *s0, uint64_t seed0,
                     double outlier_frac)
{
    cs_engine_t e;
    int t;
    if (paper)
        memset(paper, 0, sizeof(*paper));
    memset(refined, 0, sizeof(*refined));
    assert_non_null(cs_engine(&e, s0->n_views, s0->points_per_side));
    for (t = 0; t < TRIALS; t++) {
        cs_obs_t o;
        rectcal_result_t r;
        rectcal_calib_params_t p = rectcal_calib_params_default();
        rectcal_status_t st;
        assert_int_equal(cs_sample(&o, s0, seed0 + (uint64_t)t), 0);
        if (outlier_frac > 0.0)
            throw_outliers(&o, s0->n_views, outlier_frac, 7000 + seed0 + (uint64_t)t);
        if (paper) {
            p.method = RECTCAL_METHOD_PAPER;
            p.iterations = 15;
            st = rectcal_calib_solve(e.calib, &r, o.views, s0->n_views, s0->width, s0->height,
                                     &p);
            /* Two views: the paper's candidates, the preferred one's numbers. */
            if (st == RECTCAL_OK || st == RECTCAL_AMBIGUOUS)
                add(paper, &r, s0);
            else
                paper->failed++;
        }
        p = rectcal_calib_params_default();
        st = rectcal_calib_solve(e.calib, &r, o.views, s0->n_views, s0->width, s0->height, &p);
        if (st == RECTCAL_OK && r.has_sigma) {
            add(refined, &r, s0);
        }
        else {
            refined->failed++;
            printf("trial %d: refined %s\n", t, rectcal_status_name(st));
        }
        cs_free(&o);
    }
    cs_engine_free(&e);
}

static void run(acc_t *paper, acc_t *refined, const scene_t *s0, uint64_t seed0)
{
    run_with(paper, refined, s0, seed0, 0.0);
}

static void check_sigmas(const char *scene, const acc_t *r)
{
    int i;
    printf("\nPredicted sigma against the empirical spread, %s, %d trials:\n\n", scene, r->n);
    printf("| parameter | predicted sigma (mean) | empirical sd | ratio |\n|---|---:|---:|---:|\n");
    for (i = 0; i < NP_; i++)
        printf("| %s | %.3g | %.3g | %.3f |\n", names[i], predicted(r, i), sd(r, i),
               predicted(r, i) / sd(r, i));
    for (i = 0; i < NP_; i++) {
        double ratio = predicted(r, i) / sd(r, i);
        if (!(ratio >= 0.75 && ratio <= 1.25))
            fail_msg("%s, %s: predicted sigma %.4g against the empirical %.4g (ratio %.3f) "
                     "outside [0.75, 1.25]",
                     scene, names[i], predicted(r, i), sd(r, i), ratio);
    }
}

static void refined_beats_the_paper_and_its_sigmas_are_right(void **state)
{
    acc_t pa[2], re[2], four, outl;
    scene_t s;
    int lv, i;
    static const double amp[2] = {0.5, 3.0};
    (void)state;
    for (lv = 0; lv < 2; lv++) {
        scene_paper(&s);
        s.noise = SCENE_NOISE_UNIFORM;
        s.noise_px = amp[lv];
        run(&pa[lv], &re[lv], &s, 50000 + 10000 * (uint64_t)lv);
    }
    printf("\nThe paper's scene, uniform noise, %d trials per level, the same points for both "
           "methods (paper: 15 rounds; refined: the default):\n\n",
           TRIALS);
    printf("| parameter | paper, +-0.5 px | refined, +-0.5 px | paper, +-3 px | refined, +-3 px "
           "|\n|---|---:|---:|---:|---:|\n");
    for (i = 0; i < NP_; i++)
        printf("| %s | %.3g | %.3g | %.3g | %.3g |\n", names[i], rms(&pa[0], i), rms(&re[0], i),
               rms(&pa[1], i), rms(&re[1], i));
    printf("\nfailed: paper %d + %d, refined %d + %d\n", pa[0].failed, pa[1].failed, re[0].failed,
           re[1].failed);

    scene_four(&s, 0.3);
    run(NULL, &four, &s, 90000);
    scene_four(&s, 0.3);
    run_with(NULL, &outl, &s, 95000, 0.03);
    printf("\nthe automatic robust stage ran in %d + %d (paper's scene), %d (four views) and "
           "%d (four views with 3%% outliers) of %d trials each\n",
           re[0].robust, re[1].robust, four.robust, outl.robust, TRIALS);
    printf("the target test flagged a view (a flat target) in %d + %d, %d and %d of them\n",
           re[0].flagged, re[1].flagged, four.flagged, outl.flagged);

    assert_int_equal(pa[0].failed + pa[1].failed + re[0].failed + re[1].failed + four.failed, 0);
    for (lv = 0; lv < 2; lv++)
        for (i = 0; i < NP_; i++)
            if (!(rms(&re[lv], i) < rms(&pa[lv], i)))
                fail_msg("+-%.1f px, %s: refined rms %.4g not below the paper's %.4g", amp[lv],
                         names[i], rms(&re[lv], i), rms(&pa[lv], i));
    check_sigmas("the paper's scene, uniform +-0.5 px", &re[0]);
    check_sigmas("the paper's scene, uniform +-3 px", &re[1]);
    check_sigmas("four views, Gaussian 0.3 px", &four);
    check_sigmas("four views, Gaussian 0.3 px, 3% outliers (the automatic robust stage)", &outl);
    if (re[0].robust + re[1].robust > 0 || four.robust > TRIALS / 100)
        fail_msg("the automatic robust stage ran without outliers: %d, %d, %d trials",
                 re[0].robust, re[1].robust, four.robust);
    /* A trial may be refused (1 in 200: the paper's method cannot start with
     * these outliers, and the refinement from its best round leaves the
     * image, candidates.c fallback_accepted), never answered wrong: the sigmas
     * above cover every answered trial. */
    if (outl.robust != outl.n || outl.failed > TRIALS / 100)
        fail_msg("with outliers the automatic robust stage ran in %d of %d trials (%d refused)",
                 outl.robust, outl.n, outl.failed);
    /* The target is flat: the target test (on the inliers under the robust
     * stage's loss) must not call the outliers a bent target. */
    if (four.flagged + outl.flagged > 0)
        fail_msg("the target test flagged a flat target: %d trials (four views), %d (with "
                 "outliers)", four.flagged, outl.flagged);
    printf("\nrms error with 3%% outliers, automatic robust stage: u0 %.3g px, v0 %.3g px, "
           "f %.3g px\n", rms(&outl, 0), rms(&outl, 1), rms(&outl, 2));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(refined_beats_the_paper_and_its_sigmas_are_right),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
