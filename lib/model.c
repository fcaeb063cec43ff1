/*
 * model.c: the paper's radial correction model and its inverse
 * (METHOD.md §2, paper eqs. 6-9).
 *
 * In normalised coordinates x = (u - u0)/fx, y = (v - v0)/fy the correction
 * scales the distorted radius r_d to the ideal radius
 *
 *     r_n = g(r_d) = r_d (1 + k1 r_d^2 + k2 r_d^4),
 *
 * along the same direction. Distorting an ideal point means solving
 * g(r_d) = r_n for r_d. g is increasing where
 *
 *     g'(r) = 1 + 3 k1 r^2 + 5 k2 r^4 > 0,
 *
 * which holds on [0, r_max) with r_max the smallest positive root of g'
 * (none when k1, k2 >= 0). Only that branch is physical: outside it the
 * correction folds the image onto itself, so points with r_n >= g(r_max)
 * have no distorted position and are reported as a domain error.
 */
#include <math.h>

#include "rectcal/model.h"

/* Newton stops when the step in r_d is below this; normalised radius
 * units, i.e. about 1e-11 px at f = 1000 px (METHOD.md §2). */
#define NEWTON_STEP_TOL 1e-14
#define NEWTON_MAX_ITER 100
/* The paper's fixed-point iteration count (its simulation, eqs. 7-9). */
#define PAPER_FIXED_POINT_STEPS 15

static double dist_k(const rectcal_distortion_t *d, int i)
{
    return (d && i < d->n && i < RECTCAL_MAX_RADIAL) ? d->k[i] : 0.0;
}

void rectcal_correct(double *u, double *v, const rectcal_camera_t *cam,
                     const rectcal_distortion_t *dist, double ud, double vd)
{
    double du = ud - cam->u0, dv = vd - cam->v0;
    double x = du / cam->fx, y = dv / cam->fy;
    double r2 = x * x + y * y;
    double s = 1.0 + r2 * (dist_k(dist, 0) + r2 * dist_k(dist, 1));
    *u = cam->u0 + s * du;
    *v = cam->v0 + s * dv;
}

/* Smallest positive r with g'(r) = 0, or HUGE_VAL when g' > 0 for all r.
 * g'(r) = 1 + 3 k1 s + 5 k2 s^2 with s = r^2 >= 0. */
static double monotonic_limit(double k1, double k2)
{
    double a = 5.0 * k2, b = 3.0 * k1, best = HUGE_VAL;
    if (a == 0.0) {
        if (b < 0.0)
            best = -1.0 / b;
    } else {
        double disc = b * b - 4.0 * a;
        if (disc >= 0.0) {
            double sq = sqrt(disc);
            /* Roots of a s^2 + b s + 1, computed without cancellation. */
            double q = -0.5 * (b + (b >= 0.0 ? sq : -sq));
            double s1 = q / a, s2 = (q != 0.0) ? 1.0 / q : HUGE_VAL;
            if (s1 > 0.0 && s1 < best)
                best = s1;
            if (s2 > 0.0 && s2 < best)
                best = s2;
        }
    }
    return best == HUGE_VAL ? HUGE_VAL : sqrt(best);
}

static double g_of(double r, double k1, double k2)
{
    double r2 = r * r;
    return r * (1.0 + r2 * (k1 + r2 * k2));
}

/* Solves g(r) = rn for r in [0, r_max) by Newton's method kept inside a
 * bracket (bisection when a step would leave it). */
static rectcal_status_t invert_radius(double *rd, double rn, double k1, double k2)
{
    double rmax = monotonic_limit(k1, k2);
    double lo = 0.0, hi;
    int it;

    if (rmax != HUGE_VAL) {
        if (rn >= g_of(rmax, k1, k2))
            return RECTCAL_ERR_DISTORTION_DOMAIN;
        hi = rmax;
    } else {
        /* g increases without bound: grow hi until it brackets rn. */
        hi = rn > 0.0 ? rn : 1.0;
        for (it = 0; g_of(hi, k1, k2) < rn; it++) {
            if (it > 200)
                return RECTCAL_ERR_DISTORTION_DOMAIN;
            hi *= 2.0;
        }
    }

    double r = rn < hi ? rn : 0.5 * (lo + hi);
    for (it = 0; it < NEWTON_MAX_ITER; it++) {
        double r2 = r * r;
        double g = r * (1.0 + r2 * (k1 + r2 * k2)) - rn;
        double dg = 1.0 + r2 * (3.0 * k1 + 5.0 * k2 * r2);
        if (g > 0.0)
            hi = r;
        else
            lo = r;
        double next = (dg > 0.0) ? r - g / dg : 0.5 * (lo + hi);
        if (!(next > lo && next < hi))
            next = 0.5 * (lo + hi);
        double step = next - r;
        r = next;
        if (fabs(step) < NEWTON_STEP_TOL)
            break;
    }
    *rd = r;
    return RECTCAL_OK;
}

rectcal_status_t rectcal_distort(double *ud, double *vd, const rectcal_camera_t *cam,
                                 const rectcal_distortion_t *dist, double u, double v,
                                 rectcal_inverse_t method)
{
    double k1 = dist_k(dist, 0), k2 = dist_k(dist, 1);
    double x, y, rn, rd;

    if (!ud || !vd || !cam)
        return RECTCAL_ERR_ARGUMENT;
    if (!isfinite(u) || !isfinite(v) || !isfinite(k1) || !isfinite(k2))
        return RECTCAL_ERR_NONFINITE;
    if (!(cam->fx > 0.0) || !(cam->fy > 0.0))
        return RECTCAL_ERR_ARGUMENT;

    x = (u - cam->u0) / cam->fx;
    y = (v - cam->v0) / cam->fy;
    rn = sqrt(x * x + y * y);
    if (rn == 0.0) {
        *ud = u;
        *vd = v;
        return RECTCAL_OK;
    }

    if (method == RECTCAL_INVERSE_PAPER15) {
        /* Paper eqs. 7-9: r_d <- r_n / (1 + k1 r_d^2 + k2 r_d^4), 15 times
         * from r_d = r_n. Exact only near the paper's scene (METHOD.md §2). */
        int i;
        rd = rn;
        for (i = 0; i < PAPER_FIXED_POINT_STEPS; i++) {
            double r2 = rd * rd;
            rd = rn / (1.0 + r2 * (k1 + r2 * k2));
        }
        if (!isfinite(rd))
            return RECTCAL_ERR_DISTORTION_DOMAIN;
    } else {
        rectcal_status_t st = invert_radius(&rd, rn, k1, k2);
        if (st != RECTCAL_OK)
            return st;
    }

    double scale = rd / rn;
    *ud = cam->u0 + scale * (u - cam->u0);
    *vd = cam->v0 + scale * (v - cam->v0);
    return RECTCAL_OK;
}
