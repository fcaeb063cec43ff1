/*
 * opencv_model.c: fits OpenCV's distortion models (plumb_bob,
 * rational_polynomial) to the paper's correction model over a whole image,
 * and says how faithful each fit is (rectcal/opencv.h).
 *
 * Both models are radial about (u0, v0), so each maps a point along its
 * own direction and only radii need to agree. In normalised coordinates,
 * with r_d the distorted and r_n the ideal radius:
 *
 *   paper (METHOD.md §2, eq. 6):  r_n = g(r_d) = r_d (1 + k1 r_d^2 + k2 r_d^4)
 *   OpenCV (projectPoints):       r_d = h(r_n) = r_n P(t) / Q(t),  t = r_n^2 / S
 *       P(t) = 1 + a1 t + a2 t^2 + a3 t^3,  Q(t) = 1 + b1 t + b2 t^2 + b3 t^3
 *       a_j = k_j S^j (k1 k2 k3),  b_j = k_{j+3} S^j (k4 k5 k6)
 *
 * S = r_max^2, the largest ideal radius in the frame, scales t to [0, 1] so
 * the columns of the least-squares problems are of one size (the raw
 * monomials differ by S^3, a factor 1e3 for a wide lens).
 *
 * What is minimised: the largest distorted-pixel error over the frame,
 * max |W (h(r_n) - r_d)| over the radii the frame covers (W = max(fx, fy)
 * turns normalised units into pixels), because that is the number the
 * files report and the user's tolerance is about. The samples are radii:
 * distorted radii evenly over the frame's range, each with its ideal
 * radius by the paper's correction in closed form, so the pairs are exact
 * (no Newton inverse involved).
 *   1. A least-squares start. plumb_bob (Q = 1) is linear in a: one solve.
 *      rational_polynomial: the better of the plumb_bob fit (b = 0) and the
 *      linearised "equation error" fit W (r_n P - r_d Q) = 0, then
 *      Levenberg-Marquardt on the pixel error.
 *   2. Minimax by Lawson's reweighting (below), which halves the largest
 *      error of that least-squares fit (and raises the rms); a least-squares
 *      fit over the pixels instead, which gives the corners only their
 *      small area, is 4 to 8 times worse at the corners.
 *   3. The check: the deviations on a pixel grid over the frame with the
 *      true pixel scale along each direction, and how far out the fitted
 *      model stays monotonic.
 * The small least-squares problems are solved by Givens rotations one row
 * at a time (linalg.h: QR without storing the matrix, and without squaring
 * its condition as normal equations would), so the fit needs no memory
 * beyond a few small arrays on the stack (about 5.5 KB in all, opencv.h).
 */
#include <math.h>
#include <string.h>

#include "linalg.h"
#include "rectcal/model.h"
#include "rectcal/opencv.h"

#define NAME_(e, name, n) name,
static const char *const form_names[] = {RECTCAL_OPENCV_FORM_LIST(NAME_)};
#undef NAME_
#define NCOEF_(e, name, n) n,
static const int form_ncoeffs[] = {RECTCAL_OPENCV_FORM_LIST(NCOEF_)};
#undef NCOEF_

/* Radial unknowns: a1..a3 for plumb_bob, a1..a3 b1..b3 for rational. */
#define MAX_UNKNOWNS 6
#define GRID_MIN 8
#define GRID_MAX 4096
/* The monotonicity check looks out to twice the frame's largest radius,
 * in this many steps of t. */
#define MONOTONIC_REACH 2.0
#define MONOTONIC_SAMPLES 4096
/* Levenberg-Marquardt: stop when an accepted step lowers the cost by less
 * than this fraction (the cost is then at double-precision noise). */
#define LM_REL_DECREASE 1e-14
#define LM_LAMBDA_START 1e-6
#define LM_LAMBDA_MIN 1e-15
#define LM_LAMBDA_MAX 1e12
/* LM steps per minimax round of the rational model. */
#define LM_MINIMAX_STEPS 3
/* Radii sampled by the fit: 128 over the frame's range of radii resolve
 * error curves with a handful of extrema (4 for plumb_bob, 7 for the
 * rational model) finely enough that the largest error between samples
 * exceeds the largest at them by well under 1% (the check grid measures
 * the real one). Also the stack the minimax weights take: 2 x 1 KB. */
#define FIT_SAMPLES 128

const char *rectcal_opencv_form_name(rectcal_opencv_form_t form)
{
    return ((unsigned)form < (unsigned)RECTCAL_OPENCV_FORM_COUNT) ? form_names[form] : "unknown";
}

int rectcal_opencv_form_coeffs(rectcal_opencv_form_t form)
{
    return ((unsigned)form < (unsigned)RECTCAL_OPENCV_FORM_COUNT) ? form_ncoeffs[form] : 0;
}

rectcal_opencv_params_t rectcal_opencv_params_default(void)
{
    rectcal_opencv_params_t p;
    p.check_grid = 256;
    p.minimax_rounds = 100;
    p.lm_iterations = 50;
    return p;
}

/* ---- the radial problem -----------------------------------------------------
 * The fit samples radii, not pixels: M distorted radii evenly over
 * [rd_lo, rd_hi], the range the frame covers (rd_lo = 0 when the principal
 * point is inside it), each with its ideal radius by the paper's
 * correction. The residual is the distorted-pixel error W (h(r_n) - r_d)
 * with W = max(fx, fy), exact for square pixels and an upper bound
 * otherwise, so the largest residual is the largest pixel error at that
 * radius anywhere in the frame. */
typedef struct {
    double k1, k2;
    double S;            /* r_max^2: largest ideal radius squared */
    double rd_lo, rd_hi; /* distorted radii the frame covers */
    double W;            /* pixels per normalised unit, max(fx, fy) */
} radial_t;

typedef struct {
    double rn, rd; /* ideal and distorted normalised radius */
    double t;      /* rn^2 / S */
} sample_t;

static void radial_sample(sample_t *s, const radial_t *R, int m)
{
    double rd = R->rd_lo + (R->rd_hi - R->rd_lo) * (double)m / (FIT_SAMPLES - 1);
    double rd2 = rd * rd;
    s->rd = rd;
    s->rn = rd * (1.0 + rd2 * (R->k1 + rd2 * R->k2));
    s->t = s->rn * s->rn / R->S;
}

/* P(t) and Q(t) with their derivatives in t. np = 3 (Q = 1) or 6. */
static void eval_pq(double *P, double *Q, double *dP, double *dQ, const double *p, int np,
                    double t)
{
    *P = 1.0 + t * (p[0] + t * (p[1] + t * p[2]));
    *dP = p[0] + t * (2.0 * p[1] + t * 3.0 * p[2]);
    if (np == 6) {
        *Q = 1.0 + t * (p[3] + t * (p[4] + t * p[5]));
        *dQ = p[3] + t * (2.0 * p[4] + t * 3.0 * p[5]);
    } else {
        *Q = 1.0;
        *dQ = 0.0;
    }
}

/* Residuals of all samples: the weighted sum of squares (wt NULL: all 1)
 * and the largest |residual|; HUGE_VAL for both when Q <= 0 at a sample
 * (a pole inside the frame). e may be NULL. */
static double radial_cost(double *max_abs, double *e, const radial_t *R, const double *p,
                          int np, const double *wt)
{
    double sum = 0.0, mx = 0.0;
    int m;
    for (m = 0; m < FIT_SAMPLES; m++) {
        sample_t s;
        double P, Q, dP, dQ, r;
        radial_sample(&s, R, m);
        eval_pq(&P, &Q, &dP, &dQ, p, np, s.t);
        if (!(Q > 0.0)) {
            *max_abs = HUGE_VAL;
            return HUGE_VAL;
        }
        r = R->W * (s.rn * P / Q - s.rd);
        if (e)
            e[m] = r;
        sum += (wt ? wt[m] : 1.0) * r * r;
        if (fabs(r) > mx)
            mx = fabs(r);
    }
    *max_abs = mx;
    return sum;
}

/* The linearised rational fit ("equation error"), a start for LM:
 * W (rn (P - 1) - rd (Q - 1)) = W (rd - rn), linear in a and b. */
static int fit_equation_error(double *p, const radial_t *R)
{
    rectcal_la_givens_t q;
    int m, j;
    rectcal_la_givens_reset(&q, 6);
    for (m = 0; m < FIT_SAMPLES; m++) {
        sample_t s;
        double a[MAX_UNKNOWNS], tj = 1.0;
        radial_sample(&s, R, m);
        for (j = 0; j < 3; j++) {
            tj *= s.t;
            a[j] = R->W * s.rn * tj;
            a[j + 3] = -R->W * s.rd * tj;
        }
        rectcal_la_givens_add(&q, a, R->W * (s.rd - s.rn));
    }
    return rectcal_la_givens_solve(p, &q);
}

/*
 * Levenberg-Marquardt on the weighted pixel error sum_m wt_m e_m^2, from p
 * (wt NULL: all 1). e = W (rn P/Q - rd); de/da_j = W rn t^j / Q,
 * de/db_j = -W rn P t^j / Q^2. The damped step solves
 *   [sqrt(wt) J; sqrt(lambda) D] delta = [-sqrt(wt) e; 0],  D^2 = diag(J^T wt J),
 * by Givens rotations, i.e. (J^T wt J + lambda D^2) delta = -J^T wt e.
 * np = 3 is linear in p: its first step (lambda ~ 0) is the optimum.
 */
static void fit_lm(double *p, const radial_t *R, int np, const double *wt, int max_iterations)
{
    double mx, cost = radial_cost(&mx, NULL, R, p, np, wt), lambda = LM_LAMBDA_START;
    int it = 0;
    while (it < max_iterations) {
        rectcal_la_givens_t q;
        double colsq[MAX_UNKNOWNS] = {0}, delta[MAX_UNKNOWNS], trial[MAX_UNKNOWNS], c;
        int m, k;
        rectcal_la_givens_reset(&q, np);
        for (m = 0; m < FIT_SAMPLES; m++) {
            sample_t s;
            double P, Q, dP, dQ, a[MAX_UNKNOWNS], tj = 1.0, sw = wt ? sqrt(wt[m]) : 1.0;
            radial_sample(&s, R, m);
            eval_pq(&P, &Q, &dP, &dQ, p, np, s.t);
            for (k = 0; k < 3; k++) {
                tj *= s.t;
                a[k] = sw * R->W * s.rn * tj / Q;
                if (np == 6)
                    a[k + 3] = -sw * R->W * s.rn * P * tj / (Q * Q);
            }
            for (k = 0; k < np; k++)
                colsq[k] += a[k] * a[k];
            rectcal_la_givens_add(&q, a, -sw * R->W * (s.rn * P / Q - s.rd));
        }
        for (;;) {
            rectcal_la_givens_t qd = q;
            for (k = 0; k < np; k++) {
                double a[MAX_UNKNOWNS] = {0};
                a[k] = sqrt(lambda * colsq[k]);
                rectcal_la_givens_add(&qd, a, 0.0);
            }
            if (rectcal_la_givens_solve(delta, &qd) != 0)
                return;
            for (k = 0; k < np; k++)
                trial[k] = p[k] + delta[k];
            c = radial_cost(&mx, NULL, R, trial, np, wt);
            it++;
            if (c < cost)
                break;
            lambda *= 10.0;
            if (lambda >= LM_LAMBDA_MAX || it >= max_iterations)
                return;
        }
        for (k = 0; k < np; k++)
            p[k] = trial[k];
        if (cost - c <= LM_REL_DECREASE * cost)
            return;
        cost = c;
        lambda = lambda * 0.1 > LM_LAMBDA_MIN ? lambda * 0.1 : LM_LAMBDA_MIN;
    }
}

/*
 * Minimax by Lawson's iteratively reweighted least squares (C. L. Lawson,
 * "Contributions to the theory of linear least maximum approximation",
 * thesis, UCLA 1961; see Rice and Usow, Math. Comp. 22:118-127, 1968):
 * each round multiplies every sample's weight by its |residual| and refits;
 * the weights concentrate on the extremal radii and the fit tends to the
 * one with the smallest largest error. Keeps the best fit seen. A rational
 * model is refitted by a few LM steps per round from the previous fit.
 */
static void fit_minimax(double *p, const radial_t *R, int np, int rounds, int lm_iterations)
{
    double wt[FIT_SAMPLES], e[FIT_SAMPLES], best[MAX_UNKNOWNS], best_max, mx;
    int m, k, it;
    radial_cost(&best_max, e, R, p, np, NULL);
    for (k = 0; k < np; k++)
        best[k] = p[k];
    for (m = 0; m < FIT_SAMPLES; m++)
        wt[m] = 1.0;
    for (it = 0; it < rounds && best_max < HUGE_VAL; it++) {
        double wmax = 0.0;
        for (m = 0; m < FIT_SAMPLES; m++) {
            wt[m] *= fabs(e[m]);
            if (wt[m] > wmax)
                wmax = wt[m];
        }
        if (!(wmax > 0.0))
            break; /* exact fit */
        for (m = 0; m < FIT_SAMPLES; m++)
            wt[m] /= wmax;
        fit_lm(p, R, np, wt, np == 3 ? 1 : lm_iterations);
        radial_cost(&mx, e, R, p, np, NULL);
        if (mx < best_max) {
            best_max = mx;
            for (k = 0; k < np; k++)
                best[k] = p[k];
        }
    }
    for (k = 0; k < np; k++)
        p[k] = best[k];
}

/* The largest t_v <= MONOTONIC_REACH^2 with h'(r) > 0 and Q > 0 on
 * t in [0, t_v] (t = r^2/S, so t = 1 is the frame's corner), where
 *   h'(r) = d(r P/Q)/dr = P/Q + 2 t (P' Q - P Q')/Q^2.
 * The fitted h is a ratio of cubics in t with a few turning points at most,
 * so samples MONOTONIC_REACH^2 / MONOTONIC_SAMPLES apart resolve any dip of
 * h' that matters. */
static double fit_monotonic_reach(const double *p, int np)
{
    double tmax = MONOTONIC_REACH * MONOTONIC_REACH, last = 0.0;
    int i;
    for (i = 0; i <= MONOTONIC_SAMPLES; i++) {
        double t = tmax * i / MONOTONIC_SAMPLES, P, Q, dP, dQ;
        eval_pq(&P, &Q, &dP, &dQ, p, np, t);
        if (!(Q > 0.0) || !(P / Q + 2.0 * t * (dP * Q - P * dQ) / (Q * Q) > 0.0))
            return last;
        last = t;
    }
    return tmax;
}

/* The r in [0, r_hi] with h(r) = rd, by Newton's method from r0 kept
 * inside the bracket (bisection when a step would leave it); h increases
 * on [0, r_hi]. When h(r_hi) < rd (no inverse), returns r_hi. */
static double radial_inverse(const double *p, int np, double S, double r_hi, double rd,
                             double r0)
{
    double lo = 0.0, hi = r_hi, r, P, Q, dP, dQ;
    int it;
    eval_pq(&P, &Q, &dP, &dQ, p, np, hi * hi / S);
    if (hi * P / Q < rd)
        return r_hi;
    r = (r0 > lo && r0 < hi) ? r0 : 0.5 * (lo + hi);
    for (it = 0; it < 200; it++) {
        double t = r * r / S, h, dh, next;
        eval_pq(&P, &Q, &dP, &dQ, p, np, t);
        h = r * P / Q;
        dh = P / Q + 2.0 * t * (dP * Q - P * dQ) / (Q * Q);
        if (h > rd)
            hi = r;
        else
            lo = r;
        next = (dh > 0.0) ? r - (h - rd) / dh : 0.5 * (lo + hi);
        if (!(next > lo && next < hi))
            next = 0.5 * (lo + hi);
        if (fabs(next - r) < 1e-15 || !(hi - lo > 1e-15)) {
            r = next;
            break;
        }
        r = next;
    }
    return r;
}

/* ---- the check over the frame ------------------------------------------------
 * The deviations are measured on a pixel grid over the whole frame (its
 * pixels' outer edges), with the true pixel scale along each point's
 * direction, w = sqrt((fx cos)^2 + (fy sin)^2): the distorted-pixel error of
 * h, and the ideal-pixel error of h's exact inverse (Newton on h(r) = rd
 * from the paper's rn). */
static void fit_deviation(rectcal_opencv_fit_t *fit, const rectcal_camera_t *cam,
                          const radial_t *R, int width, int height, int n_long,
                          const double *p, int np, double r_hi)
{
    double max_d = 0.0, sum = 0.0, max_u = 0.0;
    int nu = n_long, nv = n_long, i, j;
    if (width >= height)
        nv = (int)((double)n_long * height / width + 0.5);
    else
        nu = (int)((double)n_long * width / height + 0.5);
    if (nu < GRID_MIN)
        nu = GRID_MIN;
    if (nv < GRID_MIN)
        nv = GRID_MIN;
    for (j = 0; j < nv; j++)
        for (i = 0; i < nu; i++) {
            double ud = -0.5 + width * (double)i / (nu - 1);
            double vd = -0.5 + height * (double)j / (nv - 1);
            double x = (ud - cam->u0) / cam->fx, y = (vd - cam->v0) / cam->fy;
            double rd2 = x * x + y * y, rd = sqrt(rd2), w, rn, t, P, Q, dP, dQ, e, r;
            if (!(rd > 0.0))
                continue;
            w = sqrt(cam->fx * cam->fx * x * x + cam->fy * cam->fy * y * y) / rd;
            rn = rd * (1.0 + rd2 * (R->k1 + rd2 * R->k2));
            t = rn * rn / R->S;
            eval_pq(&P, &Q, &dP, &dQ, p, np, t);
            e = w * fabs(rn * P / Q - rd);
            sum += e * e;
            if (e > max_d)
                max_d = e;
            r = radial_inverse(p, np, R->S, r_hi, rd, rn);
            e = w * fabs(r - rn);
            if (e > max_u)
                max_u = e;
        }
    fit->max_px = max_d;
    fit->rms_px = sqrt(sum / ((double)nu * nv));
    fit->max_undistort_px = max_u;
}

/* min of g'(r) = 1 + 3 k1 s + 5 k2 s^2 over s = r^2 in [0, smax]. */
static double min_slope(double k1, double k2, double smax)
{
    double m = 1.0, e = 1.0 + smax * (3.0 * k1 + 5.0 * k2 * smax);
    if (e < m)
        m = e;
    if (k2 != 0.0) {
        double sv = -3.0 * k1 / (10.0 * k2);
        if (sv > 0.0 && sv < smax) {
            double v = 1.0 + sv * (3.0 * k1 + 5.0 * k2 * sv);
            if (v < m)
                m = v;
        }
    }
    return m;
}

static double clampd(double x, double lo, double hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

rectcal_status_t rectcal_opencv_fit(rectcal_opencv_fit_t *fit, rectcal_opencv_form_t form,
                                    const rectcal_camera_t *cam,
                                    const rectcal_distortion_t *dist, int width, int height,
                                    const rectcal_opencv_params_t *params)
{
    rectcal_opencv_params_t prm = params ? *params : rectcal_opencv_params_default();
    radial_t R;
    double p[MAX_UNKNOWNS] = {0}, rd2max = 0.0, rmax, dx, dy, mx, tv;
    int np, c;

    if (!fit)
        return RECTCAL_ERR_ARGUMENT;
    memset(fit, 0, sizeof(*fit));
    if (!cam || (unsigned)form >= (unsigned)RECTCAL_OPENCV_FORM_COUNT || width < 2 || height < 2 ||
        prm.check_grid < GRID_MIN || prm.check_grid > GRID_MAX || prm.minimax_rounds < 0 ||
        prm.lm_iterations < 1)
        return RECTCAL_ERR_ARGUMENT;
    R.k1 = (dist && dist->n >= 1) ? dist->k[0] : 0.0;
    R.k2 = (dist && dist->n >= 2) ? dist->k[1] : 0.0;
    if (!isfinite(cam->fx) || !isfinite(cam->fy) || !isfinite(cam->u0) || !isfinite(cam->v0) ||
        !isfinite(R.k1) || !isfinite(R.k2))
        return RECTCAL_ERR_NONFINITE;
    if (!(cam->fx > 0.0) || !(cam->fy > 0.0))
        return RECTCAL_ERR_ARGUMENT;

    /* The farthest point of the frame from (u0, v0) is a corner; the
     * nearest is (u0, v0) clamped into the frame. */
    for (c = 0; c < 4; c++) {
        double x = ((c & 1 ? width - 0.5 : -0.5) - cam->u0) / cam->fx;
        double y = ((c & 2 ? height - 0.5 : -0.5) - cam->v0) / cam->fy;
        if (x * x + y * y > rd2max)
            rd2max = x * x + y * y;
    }
    dx = (clampd(cam->u0, -0.5, width - 0.5) - cam->u0) / cam->fx;
    dy = (clampd(cam->v0, -0.5, height - 0.5) - cam->v0) / cam->fy;
    if (!(min_slope(R.k1, R.k2, rd2max) > 0.0))
        return RECTCAL_ERR_DISTORTION_DOMAIN;
    rmax = sqrt(rd2max) * (1.0 + rd2max * (R.k1 + rd2max * R.k2));
    R.S = rmax * rmax;
    if (!(R.S > 0.0) || !isfinite(R.S))
        return RECTCAL_ERR_DISTORTION_DOMAIN;
    R.rd_lo = sqrt(dx * dx + dy * dy);
    R.rd_hi = sqrt(rd2max);
    R.W = cam->fx > cam->fy ? cam->fx : cam->fy;

    /* plumb_bob by least squares (one linear step), then minimax. */
    fit_lm(p, &R, 3, NULL, 1);
    np = 3;
    if (form == RECTCAL_OPENCV_RATIONAL) {
        double q[MAX_UNKNOWNS] = {0}, cp, cq;
        np = 6;
        if (fit_equation_error(q, &R) == 0) {
            fit_lm(q, &R, 6, NULL, prm.lm_iterations);
            cq = radial_cost(&mx, NULL, &R, q, 6, NULL);
            cp = radial_cost(&mx, NULL, &R, p, 6, NULL);
            if (cq < cp)
                memcpy(p, q, sizeof(q));
        }
        fit_lm(p, &R, 6, NULL, prm.lm_iterations);
    }
    fit_minimax(p, &R, np, prm.minimax_rounds, LM_MINIMAX_STEPS);

    fit->form = form;
    fit->n_coeffs = form_ncoeffs[form];
    fit->r_max = rmax;
    fit->coeffs[0] = p[0] / R.S;
    fit->coeffs[1] = p[1] / (R.S * R.S);
    fit->coeffs[4] = p[2] / (R.S * R.S * R.S);
    if (np == 6) {
        fit->coeffs[5] = p[3] / R.S;
        fit->coeffs[6] = p[4] / (R.S * R.S);
        fit->coeffs[7] = p[5] / (R.S * R.S * R.S);
    }
    for (c = 0; c < RECTCAL_OPENCV_MAX_COEFFS; c++)
        if (!isfinite(fit->coeffs[c])) {
            memset(fit, 0, sizeof(*fit));
            return RECTCAL_ERR_NO_SOLUTION;
        }
    tv = fit_monotonic_reach(p, np);
    fit->monotonic = tv >= 1.0;
    fit->r_monotonic = sqrt(tv * R.S);
    fit_deviation(fit, cam, &R, width, height, prm.check_grid, p, np, fit->r_monotonic);
    return RECTCAL_OK;
}

rectcal_opencv_form_t rectcal_opencv_choose(int *meets,
                                            const rectcal_opencv_fit_t fits[RECTCAL_OPENCV_FORM_COUNT],
                                            double tol_px)
{
    const rectcal_opencv_fit_t *pb = &fits[RECTCAL_OPENCV_PLUMB_BOB];
    const rectcal_opencv_fit_t *ra = &fits[RECTCAL_OPENCV_RATIONAL];
    rectcal_opencv_form_t best;
    int ok = 1;
    if (pb->monotonic && pb->max_px <= tol_px)
        best = RECTCAL_OPENCV_PLUMB_BOB;
    else if (ra->monotonic && ra->max_px <= tol_px)
        best = RECTCAL_OPENCV_RATIONAL;
    else {
        ok = 0;
        if (ra->monotonic && (!pb->monotonic || ra->max_px < pb->max_px))
            best = RECTCAL_OPENCV_RATIONAL;
        else
            best = RECTCAL_OPENCV_PLUMB_BOB;
    }
    if (meets)
        *meets = ok;
    return best;
}

void rectcal_opencv_distort(double *ud, double *vd, const rectcal_camera_t *cam,
                            const rectcal_opencv_fit_t *fit, double u, double v)
{
    const double *k = fit->coeffs;
    double x = (u - cam->u0) / cam->fx, y = (v - cam->v0) / cam->fy;
    double r2 = x * x + y * y;
    double num = 1.0 + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
    double den = 1.0;
    double s;
    if (fit->n_coeffs >= 8)
        den = 1.0 + r2 * (k[5] + r2 * (k[6] + r2 * k[7]));
    s = num / den;
    *ud = cam->u0 + cam->fx * x * s;
    *vd = cam->v0 + cam->fy * y * s;
}
