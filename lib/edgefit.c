/*
 * edgefit.c: sub-pixel step-edge fit on pixel columns or rows (edgefit.h
 * states the model and why it samples columns rather than normals).
 */
#include "edgefit.h"

#include <math.h>

#include "linalg.h"

#define MAX_COLS (2 * RECTCAL_EDGEFIT_MAX_HALF_WIDTH + 1)
#define MAX_LEN (2 * RECTCAL_EDGEFIT_MAX_HALF_LEN + 1)
#define MAX_SAMPLES (MAX_COLS * MAX_LEN)
#define NP 4

/* Levenberg-Marquardt stops when the crossing moves less than this
 * (pixels): 20 times below the noise of one fit (~0.02 px), and the step
 * after it would be smaller still (the convergence is about quadratic).
 * 1e-4 costs a third more time and changes no result of the accuracy
 * tests. */
#define STEP_TOL_PX 1e-3
#define MAX_ITERATIONS 12
/* The blur never goes below this: a pixel integrates the image over its
 * width, so even a perfectly sharp edge is a ramp across one pixel, close
 * to a Gaussian of sigma 1/sqrt(12) ~ 0.29 px. Sharper fits (JPEG
 * sharpening, ringing) would leave the crossing undetermined between two
 * samples. */
#define SIGMA_MIN_PX 0.3
#define SQRT1_2 0.70710678118654752440
#define INV_SQRT_2PI 0.39894228040143267794

static int pixel(const rectcal_image_t *img, int axis, int t, int c)
{
    int x = axis == 0 ? t : c, y = axis == 0 ? c : t;
    return img->data[(ptrdiff_t)y * img->stride + (ptrdiff_t)x * img->step];
}

/*
 * Phi(z) and phi(z) from one exponential: Abramowitz and Stegun 7.1.26,
 *   erfc(x) = (a1 t + a2 t^2 + a3 t^3 + a4 t^4 + a5 t^5) exp(-x^2),
 *   t = 1 / (1 + p x), x >= 0, |error| <= 1.5e-7,
 * with x = |z| / sqrt 2, so exp(-x^2) is also phi's exponential. An error
 * of 1.5e-7 in Phi is 1.5e-5 grey levels on a 100-level step: far below
 * any noise, and it moves the fitted crossing by less than 1e-6 px.
 */
static void cdf_pdf(double *cdf, double *pdf, double z)
{
    static const double P = 0.3275911, A1 = 0.254829592, A2 = -0.284496736,
                        A3 = 1.421413741, A4 = -1.453152027, A5 = 1.061405429;
    double t = 1.0 / (1.0 + P * SQRT1_2 * fabs(z)), e = exp(-0.5 * z * z);
    double tail = 0.5 * t * (A1 + t * (A2 + t * (A3 + t * (A4 + t * A5)))) * e;
    *cdf = z >= 0.0 ? 1.0 - tail : tail;
    *pdf = INV_SQRT_2PI * e;
}

/*
 * Residuals and normal equations at theta = (a, b, e, sigma):
 *   r_i = I_i - a - b Phi(z_i),  z_i = (y_i - slope j_i - e) / sigma,
 *   dmodel/da = 1, dmodel/db = Phi, dmodel/de = -b phi / sigma,
 *   dmodel/dsigma = -b phi z / sigma.
 * Fills jtj (4x4, lower triangle) and jtr = J^T r, J = dmodel/dtheta;
 * returns sum r^2. (A background slope as a fifth parameter was tried for
 * textured surfaces: it does not help, their texture varies within the
 * patch, and it costs a quarter more.)
 */
static double normal_equations(double *jtj, double *jtr, const double *val, const double *pos,
                               int n, const double *th)
{
    const int np = NP;
    double ss = 0.0;
    int i, r, c;
    for (i = 0; i < np * np; i++)
        jtj[i] = 0.0;
    for (i = 0; i < np; i++)
        jtr[i] = 0.0;
    for (i = 0; i < n; i++) {
        double z = (pos[i] - th[2]) / th[3], cdf, pdf, res, g[NP];
        cdf_pdf(&cdf, &pdf, z);
        res = val[i] - th[0] - th[1] * cdf;
        g[0] = 1.0;
        g[1] = cdf;
        g[2] = -th[1] * pdf / th[3];
        g[3] = g[2] * z;
        for (r = 0; r < np; r++) {
            jtr[r] += g[r] * res;
            for (c = 0; c <= r; c++)
                jtj[r * np + c] += g[r] * g[c];
        }
        ss += res * res;
    }
    return ss;
}

rectcal_status_t rectcal_edgefit(rectcal_edgefit_t *out, const rectcal_image_t *img,
                                 const rectcal_edgefit_query_t *q)
{
    double val[MAX_SAMPLES], pos[MAX_SAMPLES];
    double th[NP], lambda = 1e-3, ss, lo_sum = 0.0, hi_sum = 0.0;
    int n = 0, j, k, it, lo_n = 0, hi_n = 0, along_len, cross_len, centre_start = 0;
    int converged = 0;
    const int np = NP;

    if (!out || !img || !q || !img->data || q->axis < 0 || q->axis > 1 || q->half_width < 0 ||
        q->half_width > RECTCAL_EDGEFIT_MAX_HALF_WIDTH || q->half_len < 2 ||
        q->half_len > RECTCAL_EDGEFIT_MAX_HALF_LEN || !isfinite(q->pred) ||
        !isfinite(q->slope) || fabs(q->slope) > 2.0)
        return RECTCAL_ERR_ARGUMENT;
    along_len = q->axis == 0 ? img->width : img->height;
    cross_len = q->axis == 0 ? img->height : img->width;
    if (q->t - q->half_width < 0 || q->t + q->half_width >= along_len)
        return RECTCAL_ERR_ARGUMENT;

    /* Each column's window is centred on the predicted crossing in that
     * column, so steep edges stay inside their windows. */
    for (j = -q->half_width; j <= q->half_width; j++) {
        double pj = q->pred + q->slope * j;
        int c0;
        if (!(pj > -1e6 && pj < 1e6))
            return RECTCAL_ERR_ARGUMENT;
        c0 = (int)floor(pj + 0.5) - q->half_len;
        if (c0 < 0 || c0 + 2 * q->half_len >= cross_len)
            return RECTCAL_ERR_ARGUMENT;
        if (j == 0)
            centre_start = n;
        for (k = 0; k <= 2 * q->half_len; k++) {
            val[n] = pixel(img, q->axis, q->t + j, c0 + k);
            /* the position relative to the edge line through (0, e):
             * y - slope j, so that the model needs e alone */
            pos[n] = (c0 + k) - q->slope * j;
            if (k < 2) {
                lo_sum += val[n];
                lo_n++;
            } else if (k > 2 * q->half_len - 2) {
                hi_sum += val[n];
                hi_n++;
            }
            n++;
        }
    }

    th[0] = lo_sum / lo_n;
    th[1] = hi_sum / hi_n - th[0];
    if (th[1] == 0.0)
        return RECTCAL_ERR_NOT_FOUND;
    /* Start at the centre column's mid-level crossing nearest the
     * prediction, linearly interpolated. */
    th[2] = q->pred;
    {
        double mid = th[0] + 0.5 * th[1], best = 1e30;
        for (k = 0; k < 2 * q->half_len; k++) {
            double v0 = val[centre_start + k] - mid, v1 = val[centre_start + k + 1] - mid;
            if ((v0 <= 0.0 && v1 > 0.0) || (v0 >= 0.0 && v1 < 0.0)) {
                double y = pos[centre_start + k] + v0 / (v0 - v1);
                if (fabs(y - q->pred) < best) {
                    best = fabs(y - q->pred);
                    th[2] = y;
                }
            }
        }
    }
    th[3] = q->sigma0 > 0.3 && q->sigma0 < q->half_len ? q->sigma0 : 1.0;

    /* Levenberg-Marquardt; the normal equations are formed at each trial
     * point, so an accepted step (the usual case) costs one pass. */
    {
        double jtj[NP * NP], jtr[NP];
        ss = normal_equations(jtj, jtr, val, pos, n, th);
        for (it = 0; it < MAX_ITERATIONS && !converged; it++) {
            double a[NP * NP], step[NP], trial[NP];
            double tj[NP * NP], tr[NP], ss_trial;
            int i, tries;
            for (tries = 0; tries < 8; tries++) {
                for (i = 0; i < np * np; i++)
                    a[i] = jtj[i];
                for (i = 0; i < np; i++) {
                    a[i * np + i] *= 1.0 + lambda;
                    step[i] = jtr[i];
                }
                if (rectcal_la_cholesky(a, np) != 0) {
                    lambda *= 10.0;
                    continue;
                }
                rectcal_la_cholesky_solve(a, np, step);
                /* A step is trusted for about a pixel in e and a factor of
                 * two in sigma; beyond that the model is far off. */
                if (fabs(step[2]) > 1.0) {
                    double sc = 1.0 / fabs(step[2]);
                    for (i = 0; i < np; i++)
                        step[i] *= sc;
                }
                for (i = 0; i < np; i++)
                    trial[i] = th[i] + step[i];
                if (trial[3] < 0.5 * th[3])
                    trial[3] = 0.5 * th[3];
                if (trial[3] < SIGMA_MIN_PX)
                    trial[3] = SIGMA_MIN_PX;
                if (trial[3] > 2.0 * th[3])
                    trial[3] = 2.0 * th[3];
                ss_trial = normal_equations(tj, tr, val, pos, n, trial);
                if (ss_trial <= ss) {
                    converged = fabs(trial[2] - th[2]) < STEP_TOL_PX &&
                                fabs(trial[3] - th[3]) < 10.0 * STEP_TOL_PX;
                    for (i = 0; i < np; i++) {
                        th[i] = trial[i];
                        jtr[i] = tr[i];
                    }
                    for (i = 0; i < np * np; i++)
                        jtj[i] = tj[i];
                    ss = ss_trial;
                    lambda = lambda > 1e-6 ? lambda * 0.1 : lambda;
                    break;
                }
                lambda *= 10.0;
            }
            if (tries == 8)
                converged = 1; /* no descent left: a minimum to working precision */
            if (th[3] > q->half_len)
                return RECTCAL_ERR_NOT_FOUND;
        }
    }
    if (!converged || !isfinite(th[2]))
        return RECTCAL_ERR_NOT_FOUND;
    /* the crossing must lie inside the patch, a pixel clear of its ends */
    if (fabs(th[2] - floor(q->pred + 0.5)) > q->half_len - 1)
        return RECTCAL_ERR_NOT_FOUND;

    out->a = th[0];
    out->b = th[1];
    out->e = th[2];
    out->sigma = th[3];
    out->rms = sqrt(ss / n);
    out->iterations = it;
    return RECTCAL_OK;
}
