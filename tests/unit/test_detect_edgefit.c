/*
 * test_detect_edgefit.c: the detector's sub-pixel step fit (lib/edgefit.h)
 * on its own, on patches made here from the physics it models: a straight
 * edge, its pixels' coverage integrated exactly (box aperture), a
 * continuous Gaussian blur, then noise. Checks: no bias against the edge's
 * sub-pixel phase and slope, the blur recovered, the noise of one fit near
 * its Cramer-Rao bound, the blur floor for sharp edges, and flat or
 * out-of-image patches refused by name.
 */
#include "testutil.h"

#include <string.h>

#include "../../lib/edgefit.h"
#include "scene.h"

#define N 48

/* Pixel (x, y) of an edge x = x0 + slope (y - yc) (axis 1: rows cross it),
 * bright (hi) on the right, blurred by a Gaussian of sigma along the rows
 * and integrated over the pixel: exactly along the row (psi(z) = z Phi(z) +
 * phi(z) is the antiderivative of Phi), by 8 sub-rows across it. Along a
 * row the profile is then close to a Gaussian step of sigma^2 + 1/12 (the
 * pixel's width) + slope^2 / 12 (the edge's shift within the pixel). */
static double Phi(double z)
{
    return 0.5 * erfc(-z / sqrt(2.0));
}

static double psi(double z)
{
    return z * Phi(z) + exp(-0.5 * z * z) / sqrt(2.0 * 3.14159265358979323846);
}

static void make_patch(uint8_t *img, double x0, double slope, double sigma, double lo, double hi,
                       double noise, scene_rng_t *rng)
{
    int x, y, j;
    for (y = 0; y < N; y++)
        for (x = 0; x < N; x++) {
            double cov = 0.0, v;
            for (j = 0; j < 8; j++) {
                double yy = y - 0.5 + (j + 0.5) / 8.0, e = x0 + slope * (yy - N / 2);
                /* fraction of [x - 1/2, x + 1/2] right of the blurred edge */
                cov += sigma * (psi((x + 0.5 - e) / sigma) - psi((x - 0.5 - e) / sigma)) / 8.0;
            }
            v = lo + (hi - lo) * cov + (noise > 0 ? noise * scene_rng_gauss(rng) : 0.0);
            img[y * N + x] = (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : floor(v + 0.5));
        }
}

static rectcal_status_t fit_at(rectcal_edgefit_t *f, const uint8_t *img, double pred,
                               double slope, int half_len)
{
    rectcal_image_t im = {N, N, N, 1, img};
    rectcal_edgefit_query_t q;
    memset(&q, 0, sizeof(q));
    q.axis = 1;
    q.t = N / 2;
    q.half_width = 1;
    q.half_len = half_len;
    q.pred = pred;
    q.slope = slope;
    q.sigma0 = 1.0;
    return rectcal_edgefit(f, &im, &q);
}

/* Noise-free: every sub-pixel phase and slopes up to 45 degrees, blur
 * sigma 0.8: the crossing within 0.01 px and the blur within 0.02 px of the
 * along-row blur. What remains is the rounding of the pixels to 8 bits
 * (+-0.5 grey level on a step of 130, the same in every noise-free patch
 * at one phase); with noise it dithers out (the next test: mean errors
 * below 0.002 px). */
static void crossing_is_unbiased_at_every_phase_and_slope(void **state)
{
    static const double slopes[] = {0.0, 0.1, 0.4, 1.0};
    uint8_t img[N * N];
    double worst = 0.0, worst_sigma = 0.0;
    int s, k;
    (void)state;
    for (s = 0; s < 4; s++)
        for (k = 0; k < 10; k++) {
            rectcal_edgefit_t f;
            double x0 = N / 2 + 0.1 * k;
            double along = sqrt(0.64 + (1.0 + slopes[s] * slopes[s]) / 12.0);
            make_patch(img, x0, slopes[s], 0.8, 60.0, 190.0, 0.0, NULL);
            assert_status(fit_at(&f, img, x0 + 0.3, slopes[s], 5), RECTCAL_OK);
            worst = fabs(f.e - x0) > worst ? fabs(f.e - x0) : worst;
            worst_sigma = fabs(f.sigma - along) > worst_sigma ? fabs(f.sigma - along) : worst_sigma;
            assert_near(f.b, 130.0, 1.5, "step height");
        }
    printf("noise-free: worst crossing error %.5f px (tol 0.01), worst blur error %.4f px "
           "(tol 0.02)\n",
           worst, worst_sigma);
    assert_true(worst <= 0.01);
    assert_true(worst_sigma <= 0.02);
}

/*
 * Noise sigma 2 on a step of 100, blur 0.8: over 400 patches per phase the
 * mean error stays within 0.005 px (no bias) and the standard deviation
 * within 1.4 times the Cramer-Rao bound of a 3-column fit of known levels
 * and blur, sqrt(2 sqrt(pi) sigma_b) sigma_n / (b sqrt 3) = 0.020 px for
 * sigma_b = sqrt(0.8^2 + 1/12): the fit uses the pixels nearly as well as
 * an estimator of the crossing alone could (it also fits the two levels
 * and the blur, which costs 10-30%).
 */
static void noise_of_one_fit_is_near_the_cramer_rao_bound(void **state)
{
    uint8_t img[N * N];
    scene_rng_t rng;
    double sb = sqrt(0.64 + 1.0 / 12.0), crb = sqrt(2.0 * sqrt(3.14159265358979323846) * sb) *
                                                      2.0 / (100.0 * sqrt(3.0));
    int k, r;
    (void)state;
    scene_rng_seed(&rng, 9);
    for (k = 0; k < 4; k++) {
        double x0 = N / 2 + 0.25 * k, s1 = 0.0, s2 = 0.0, mean, sd;
        for (r = 0; r < 400; r++) {
            rectcal_edgefit_t f;
            make_patch(img, x0, 0.05, 0.8, 70.0, 170.0, 2.0, &rng);
            assert_status(fit_at(&f, img, x0 - 0.4, 0.05, 5), RECTCAL_OK);
            s1 += f.e - x0;
            s2 += (f.e - x0) * (f.e - x0);
        }
        mean = s1 / 400;
        sd = sqrt(s2 / 400 - mean * mean);
        printf("phase %.2f: mean error %+.4f px (tol 0.005), sd %.4f px (bound %.4f, tol 1.4x)\n",
               0.25 * k, mean, sd, crb);
        assert_true(fabs(mean) <= 0.005);
        assert_true(sd <= 1.4 * crb);
    }
}

/* A blur far from the start (0.5 and 3 px) is recovered; a perfectly
 * sharp edge (no blur at all, one partly covered pixel) holds sigma at the
 * floor of 0.3 px instead of failing, and still finds the crossing. */
static void blur_is_recovered_and_sharp_edges_hold_the_floor(void **state)
{
    uint8_t img[N * N];
    rectcal_edgefit_t f;
    (void)state;
    make_patch(img, N / 2 + 0.37, 0.0, 0.5, 50.0, 200.0, 0.0, NULL);
    assert_status(fit_at(&f, img, N / 2, 0.0, 5), RECTCAL_OK);
    assert_near(f.sigma, sqrt(0.25 + 1.0 / 12.0), 0.05, "blur 0.5 (with the pixel's width)");
    make_patch(img, N / 2 + 0.37, 0.0, 3.0, 50.0, 200.0, 0.0, NULL);
    assert_status(fit_at(&f, img, N / 2, 0.0, 12), RECTCAL_OK);
    assert_near(f.sigma, sqrt(9.0 + 1.0 / 12.0), 0.05, "blur 3");
    assert_near(f.e, N / 2 + 0.37, 0.005, "crossing under blur 3");
    make_patch(img, N / 2 + 0.37, 0.0, 0.01, 50.0, 200.0, 0.0, NULL);
    assert_status(fit_at(&f, img, N / 2, 0.0, 5), RECTCAL_OK);
    assert_true(f.sigma >= 0.3 - 1e-12);
    assert_near(f.e, N / 2 + 0.37, 0.05, "crossing of a sharp edge");
}

static void flat_and_outside_patches_are_refused(void **state)
{
    uint8_t img[N * N];
    rectcal_edgefit_t f;
    rectcal_image_t im = {N, N, N, 1, img};
    rectcal_edgefit_query_t q;
    (void)state;
    memset(img, 120, sizeof(img));
    assert_status(fit_at(&f, img, N / 2, 0.0, 5), RECTCAL_ERR_NOT_FOUND);
    make_patch(img, N / 2 + 0.2, 0.0, 0.8, 60.0, 190.0, 0.0, NULL);
    /* the patch would reach past the image */
    assert_status(fit_at(&f, img, 2.0, 0.0, 5), RECTCAL_ERR_ARGUMENT);
    assert_status(fit_at(&f, img, N - 3.0, 0.0, 5), RECTCAL_ERR_ARGUMENT);
    /* an edge at the end of the patch is not trusted */
    assert_status(fit_at(&f, img, N / 2 + 4.6, 0.0, 5), RECTCAL_ERR_NOT_FOUND);
    memset(&q, 0, sizeof(q));
    q.axis = 2;
    q.half_len = 5;
    assert_status(rectcal_edgefit(&f, &im, &q), RECTCAL_ERR_ARGUMENT);
    q.axis = 0;
    q.t = N / 2;
    q.half_len = 1;
    assert_status(rectcal_edgefit(&f, &im, &q), RECTCAL_ERR_ARGUMENT);
    q.half_len = 5;
    q.pred = NAN;
    assert_status(rectcal_edgefit(&f, &im, &q), RECTCAL_ERR_ARGUMENT);
    assert_status(rectcal_edgefit(NULL, &im, &q), RECTCAL_ERR_ARGUMENT);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(crossing_is_unbiased_at_every_phase_and_slope),
        cmocka_unit_test(noise_of_one_fit_is_near_the_cramer_rao_bound),
        cmocka_unit_test(blur_is_recovered_and_sharp_edges_hold_the_floor),
        cmocka_unit_test(flat_and_outside_patches_are_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
