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

/* Gauss-Newton stops when the crossing moves less than this (pixels):
 * two orders of magnitude below the noise of one fit (~0.02 px). */
#define STEP_TOL_PX 1e-4
#define MAX_ITERATIONS 12
#define SQRT1_2 0.70710678118654752440
#define INV_SQRT_2PI 0.39894228040143267794

static int pixel(const rectcal_image_t *img, int axis, int t, int c)
{
    int x = axis == 0 ? t : c, y = axis == 0 ? c : t;
    return img->data[(ptrdiff_t)y * img->stride + (ptrdiff_t)x * img->step];
}

/*
 * Residuals and normal equations at theta = (a, b, e, sigma):
 *   r_i = I_i - a - b Phi(z_i),  z_i = (y_i - slope j_i - e) / sigma,
 *   dr/da = -1, dr/db = -Phi, dr/de = b phi / sigma, dr/dsigma = b phi z / sigma.
 * Fills jtj (4x4, lower triangle), jtr (4) with J = -dr/dtheta, returns sum r^2.
 */
static double normal_equations(double jtj[16], double jtr[4], const double *val,
                               const double *pos, int n, const double th[4])
{
    double ss = 0.0;
    int i, r, c;
    for (i = 0; i < 16; i++)
        jtj[i] = 0.0;
    for (i = 0; i < 4; i++)
        jtr[i] = 0.0;
    for (i = 0; i < n; i++) {
        double z = (pos[i] - th[2]) / th[3];
        double cdf = 0.5 * erfc(-z * SQRT1_2);
        double pdf = INV_SQRT_2PI * exp(-0.5 * z * z);
        double res = val[i] - th[0] - th[1] * cdf;
        double g[4];
        g[0] = 1.0;
        g[1] = cdf;
        g[2] = -th[1] * pdf / th[3];
        g[3] = -th[1] * pdf * z / th[3];
        for (r = 0; r < 4; r++) {
            jtr[r] += g[r] * res;
            for (c = 0; c <= r; c++)
                jtj[r * 4 + c] += g[r] * g[c];
        }
        ss += res * res;
    }
    return ss;
}

static double sum_squares(const double *val, const double *pos, int n, const double th[4])
{
    double ss = 0.0;
    int i;
    for (i = 0; i < n; i++) {
        double z = (pos[i] - th[2]) / th[3];
        double res = val[i] - th[0] - th[1] * 0.5 * erfc(-z * SQRT1_2);
        ss += res * res;
    }
    return ss;
}

rectcal_status_t rectcal_edgefit(rectcal_edgefit_t *out, const rectcal_image_t *img,
                                 const rectcal_edgefit_query_t *q)
{
    double val[MAX_SAMPLES], pos[MAX_SAMPLES];
    double th[4], lambda = 1e-3, ss, lo_sum = 0.0, hi_sum = 0.0;
    int n = 0, j, k, it, lo_n = 0, hi_n = 0, along_len, cross_len, centre_start = 0;
    int converged = 0;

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

    ss = sum_squares(val, pos, n, th);
    for (it = 0; it < MAX_ITERATIONS && !converged; it++) {
        double jtj[16], jtr[4], a[16], step[4], trial[4], ss_trial;
        int i, tries;
        normal_equations(jtj, jtr, val, pos, n, th);
        for (tries = 0; tries < 8; tries++) {
            for (i = 0; i < 16; i++)
                a[i] = jtj[i];
            for (i = 0; i < 4; i++) {
                a[i * 4 + i] *= 1.0 + lambda;
                step[i] = jtr[i];
            }
            if (rectcal_la_cholesky(a, 4) != 0) {
                lambda *= 10.0;
                continue;
            }
            rectcal_la_cholesky_solve(a, 4, step);
            /* A Gauss-Newton step is trusted for about a pixel in e and a
             * factor of two in sigma; beyond that the model is far off. */
            if (fabs(step[2]) > 1.0) {
                double s = 1.0 / fabs(step[2]);
                for (i = 0; i < 4; i++)
                    step[i] *= s;
            }
            for (i = 0; i < 4; i++)
                trial[i] = th[i] + step[i];
            if (trial[3] < 0.5 * th[3])
                trial[3] = 0.5 * th[3];
            if (trial[3] > 2.0 * th[3])
                trial[3] = 2.0 * th[3];
            ss_trial = sum_squares(val, pos, n, trial);
            if (ss_trial <= ss) {
                converged = fabs(trial[2] - th[2]) < STEP_TOL_PX &&
                            fabs(trial[3] - th[3]) < 10.0 * STEP_TOL_PX;
                for (i = 0; i < 4; i++)
                    th[i] = trial[i];
                ss = ss_trial;
                lambda = lambda > 1e-6 ? lambda * 0.1 : lambda;
                break;
            }
            lambda *= 10.0;
        }
        if (tries == 8)
            converged = 1; /* no descent left: at a minimum to working precision */
        if (th[3] < 0.2 || th[3] > q->half_len)
            return RECTCAL_ERR_NOT_FOUND;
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
