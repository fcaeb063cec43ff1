/*
 * slow_noise.c (make check-slow): noise Monte Carlo on the paper's scene
 * (METHOD.md §9, the paper's §5.1.2 and Figs. 11-13): uniform noise of
 * +-0.5 px and +-3 px on both coordinates of every edge point, 100 trials
 * each (fixed seeds), the paper's method (RECTCAL_METHOD_PAPER) with 15
 * rounds of the alternation, aspect unknown (two
 * views are then a two-labelling problem: the result's fields are the
 * preferred candidate, see calib.h). Prints the rms errors of u0, v0, f,
 * k1, k2 and mu, and requires that they grow linearly with the noise: the
 * ratio of the +-3 px to the +-0.5 px rms in [4.5, 7.5] for each (6 for
 * exactly linear error propagation; the band allows for the Monte Carlo
 * spread of 100 trials, about +-14% on each rms, and mild nonlinearity).
 */
#include "testutil.h"

#include "unit/calib_scenes.h"

#define TRIALS 100
#define N_PARAMS 6

static const char *names[N_PARAMS] = {"u0 (px)", "v0 (px)", "f (px)", "k1", "k2", "mu"};

typedef struct {
    double rms[N_PARAMS], mean[N_PARAMS];
    int ok, ambiguous, failed, wrong_pick;
} stats_t;

static void run(stats_t *st, double amplitude, uint64_t seed0)
{
    cs_engine_t e;
    static cs_obs_t o;
    int t, i;
    double sum2[N_PARAMS] = {0}, sum[N_PARAMS] = {0};
    memset(st, 0, sizeof(*st));
    assert_non_null(cs_engine(&e, 2, 501));
    for (t = 0; t < TRIALS; t++) {
        scene_t s;
        rectcal_result_t r;
        rectcal_calib_params_t p = rectcal_calib_params_default();
        rectcal_status_t status;
        double err[N_PARAMS];
        scene_paper(&s);
        s.noise = SCENE_NOISE_UNIFORM;
        s.noise_px = amplitude;
        assert_int_equal(cs_sample(&o, &s, seed0 + (uint64_t)t), 0);
        p.method = RECTCAL_METHOD_PAPER; /* the paper's method, as its Figs. 11-13 */
        p.iterations = 15;
        status = rectcal_calib_solve(e.calib, &r, o.views, 2, s.width, s.height, &p);
        cs_free(&o);
        if (status != RECTCAL_OK && status != RECTCAL_AMBIGUOUS) {
            st->failed++;
            printf("trial %d (+-%.1f px): %s\n", t, amplitude, rectcal_status_name(status));
            continue;
        }
        if (status == RECTCAL_OK)
            st->ok++;
        else
            st->ambiguous++;
        err[0] = r.cam.u0 - 450.0;
        err[1] = r.cam.v0 - 320.0;
        err[2] = r.cam.fx - 600.0;
        err[3] = r.dist.k[0] - 0.25;
        err[4] = r.dist.k[1] - 0.04;
        err[5] = r.aspect - 0.75;
        if (fabs(err[2]) > 100.0)
            st->wrong_pick++;
        for (i = 0; i < N_PARAMS; i++) {
            sum[i] += err[i];
            sum2[i] += err[i] * err[i];
        }
    }
    cs_engine_free(&e);
    for (i = 0; i < N_PARAMS; i++) {
        int n = st->ok + st->ambiguous;
        st->rms[i] = n ? sqrt(sum2[i] / n) : HUGE_VAL;
        st->mean[i] = n ? sum[i] / n : HUGE_VAL;
    }
}

static void noise_errors_grow_linearly(void **state)
{
    stats_t a, b;
    int i;
    (void)state;
    run(&a, 0.5, 50000);
    run(&b, 3.0, 60000);
    printf("\nNoise Monte Carlo, the paper's scene, %d trials per level, 15 rounds:\n\n", TRIALS);
    printf("| parameter | rms error, +-0.5 px | rms error, +-3 px | ratio |\n");
    printf("|---|---:|---:|---:|\n");
    for (i = 0; i < N_PARAMS; i++)
        printf("| %s | %.3g | %.3g | %.2f |\n", names[i], a.rms[i], b.rms[i], b.rms[i] / a.rms[i]);
    printf("\n+-0.5 px: %d ok, %d ambiguous (preferred candidate used), %d failed, %d far from "
           "the truth\n",
           a.ok, a.ambiguous, a.failed, a.wrong_pick);
    printf("+-3 px:   %d ok, %d ambiguous (preferred candidate used), %d failed, %d far from "
           "the truth\n",
           b.ok, b.ambiguous, b.failed, b.wrong_pick);
    printf("mean errors (bias) +-3 px: u0 %.3g v0 %.3g f %.3g k1 %.3g k2 %.3g mu %.3g\n",
           b.mean[0], b.mean[1], b.mean[2], b.mean[3], b.mean[4], b.mean[5]);
    assert_int_equal(a.failed + b.failed, 0);
    assert_int_equal(a.wrong_pick + b.wrong_pick, 0);
    for (i = 0; i < N_PARAMS; i++) {
        double ratio = b.rms[i] / a.rms[i];
        if (!(ratio >= 4.5 && ratio <= 7.5))
            fail_msg("%s: rms ratio +-3 px / +-0.5 px = %.2f outside [4.5, 7.5]", names[i], ratio);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(noise_errors_grow_linearly),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
