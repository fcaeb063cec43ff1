/*
 * test_detect_score.c: the detector's quality score and its parts
 * (rectcal_detect_score_t: contrast, straightness, coverage, blur, total)
 * measure what they say, against the rendered truth (tools/common/render.h,
 * issue 3's conditions unless a test changes one setting):
 *   - contrast is the rendered step (inside minus outside) within 1%, for
 *     steps of 40, 100 and 160 grey levels (the median of some 400 edge
 *     fits' step heights; noise 2 moves one fit's height by about 1 level);
 *   - straightness, the rms of the points to one quadratic per side, is the
 *     points' scatter: between 0.85 and 1.05 times their rms distance to the
 *     true distorted edge (a 3-parameter curve per side of 50+ points
 *     absorbs sqrt(1 - 3/50) = 0.97 of it at most; measured 0.96-0.98), and it grows
 *     with the image noise (noise 8 against 2: more than 2.5 times);
 *   - coverage is the least span of a side's points along the side,
 *     recomputed here from the points and the quad within 0.01;
 *   - total lies in (0, 1] and falls when the frame is blurred (1.2 px
 *     against 0.8) or noisy (8 against 2).
 */
#include "testutil.h"

#include "detect_testutil.h"

#define N_VIEWS 4

typedef struct {
    rectcal_detect_score_t score;
    double true_rms, coverage;
} measured_t;

/* Renders view v of seed's random views with p, detects, and measures. */
static measured_t measure(const render_params_t *p, uint64_t seed, int v)
{
    scene_t s = dt_scene(640, 480, 0.1);
    scene_rng_t rng;
    image_t img;
    rectcal_image_t view;
    rectcal_detection_t d;
    rectcal_detect_params_t dp = rectcal_detect_params_default();
    dt_measure_t m;
    measured_t out;
    void *mem;
    rectcal_detector_t *det = dt_detector(&mem, 640, 480);
    int i, k;
    assert_non_null(det);
    scene_rng_seed(&rng, seed);
    for (i = 0; i <= v; i++)
        dt_random_view(&s, &rng, 30.0, 0.4, 10.0);
    s.seed = seed * 100 + (uint64_t)v;
    dt_render(&img, &s, p);
    view = image_view(&img);
    assert_status(rectcal_detect(det, &d, &view, &dp), RECTCAL_OK);
    assert_int_equal(dt_measure(&m, &d, &s), 0);
    out.score = d.score;
    out.true_rms = m.rms_px;
    /* coverage from the points: the span of the first and last point along
     * the side (the quad's vertices are within 0.1 px of the truth) */
    out.coverage = 1.0;
    for (k = 0; k < 4; k++) {
        const double *a = d.quad[k], *b = d.quad[(k + 1) & 3];
        const double *p0 = d.view.pts[k], *p1 = d.view.pts[k] + 2 * (d.view.n[k] - 1);
        double ex = b[0] - a[0], ey = b[1] - a[1], len = sqrt(ex * ex + ey * ey);
        double span = fabs((p1[0] - p0[0]) * ex + (p1[1] - p0[1]) * ey) / (len * len);
        out.coverage = span < out.coverage ? span : out.coverage;
    }
    image_free(&img);
    free(mem);
    return out;
}

static void contrast_is_the_rendered_step(void **state)
{
    const double steps[3] = {40.0, 100.0, 160.0};
    render_params_t p;
    int i, v;
    (void)state;
    for (i = 0; i < 3; i++) {
        render_params_default(&p);
        p.level = 200.0;
        p.contrast = steps[i];
        for (v = 0; v < N_VIEWS; v++) {
            measured_t m = measure(&p, 31, v);
            printf("step %.0f, view %d: contrast %.2f\n", steps[i], v, m.score.contrast);
            assert_rel(m.score.contrast, steps[i], 0.01, "score.contrast against the rendered step");
        }
    }
}

static void straightness_is_the_points_scatter(void **state)
{
    render_params_t p;
    int v;
    (void)state;
    render_params_default(&p);
    for (v = 0; v < N_VIEWS; v++) {
        measured_t a, b;
        p.noise = 2.0;
        a = measure(&p, 32, v);
        p.noise = 8.0;
        b = measure(&p, 32, v);
        printf("view %d: straightness %.4f px (points to the true edge %.4f px) at noise 2; "
               "%.4f px (%.4f) at noise 8\n",
               v, a.score.straightness_px, a.true_rms, b.score.straightness_px, b.true_rms);
        assert_true(a.score.straightness_px >= 0.85 * a.true_rms);
        assert_true(a.score.straightness_px <= 1.05 * a.true_rms);
        assert_true(b.score.straightness_px >= 0.85 * b.true_rms);
        assert_true(b.score.straightness_px <= 1.05 * b.true_rms);
        assert_true(b.score.straightness_px > 2.5 * a.score.straightness_px);
    }
}

static void coverage_is_the_least_span_of_a_side(void **state)
{
    render_params_t p;
    int v;
    (void)state;
    render_params_default(&p);
    for (v = 0; v < N_VIEWS; v++) {
        measured_t m = measure(&p, 33, v);
        printf("view %d: score.coverage %.4f, recomputed %.4f\n", v, m.score.coverage, m.coverage);
        assert_near(m.score.coverage, m.coverage, 0.01, "score.coverage");
    }
}

static void total_falls_with_blur_and_noise(void **state)
{
    render_params_t p;
    int v;
    (void)state;
    for (v = 0; v < N_VIEWS; v++) {
        measured_t base, blurred, noisy;
        render_params_default(&p);
        base = measure(&p, 34, v);
        p.blur_px = 1.2;
        blurred = measure(&p, 34, v);
        render_params_default(&p);
        p.noise = 8.0;
        noisy = measure(&p, 34, v);
        printf("view %d: total %.3f (blur 0.8, noise 2), %.3f (blur 1.2), %.3f (noise 8)\n", v,
               base.score.total, blurred.score.total, noisy.score.total);
        assert_true(base.score.total > 0.0 && base.score.total <= 1.0);
        assert_true(blurred.score.total < base.score.total);
        assert_true(noisy.score.total < base.score.total);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(contrast_is_the_rendered_step),
        cmocka_unit_test(straightness_is_the_points_scatter),
        cmocka_unit_test(coverage_is_the_least_span_of_a_side),
        cmocka_unit_test(total_falls_with_blur_and_noise),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
