/*
 * alternate.c: the paper's alternation between the linear solve and the
 * distortion (METHOD.md §7), for the calibration engine (rectcal/calib.h;
 * calib_int.h says which file does what): the points corrected with a
 * candidate's intrinsics and k, their lines and the views' vertices
 * (eqs. 53-54), the distortion-weighted residuals, the straightness cost
 * Nelder-Mead minimises, the distortion-first start and the rounds t >= 1
 * of one candidate. Round 0's search and what becomes of the candidates
 * are candidates.c's.
 *
 * One round t >= 1 of the alternation (METHOD.md §7):
 *   1. k_t = argmin_k straightness(cam_{t-1}, k) by Nelder-Mead, started at
 *      k_{t-1} (the intrinsics of round t - 1 held fixed);
 *   2. the vertices of every view from the points corrected with
 *      (cam_{t-1}, k_t): one total-least-squares line per end segment of
 *      each side (eqs. 53-54), or per side when a segment would be short;
 *   3. the linear solve (lsolve.h) from those vertices gives cam_t.
 * Round 0 is step 3 with k = 0 on the raw points.
 *
 * The straightness cost (our reading of METHOD.md §7, see below) measures
 * each point's residual from its side's line in the *distorted* image:
 * a corrected-image residual b along the line's normal n becomes b / |J^T n|,
 * J the correction's Jacobian at the point (the smallest distorted-image
 * displacement that puts the corrected point on the line). Summing the
 * plain corrected-image b^2, as METHOD.md words it, lets k shrink the
 * noise with the image: E[sum b^2] carries sum s_i(k)^2 sigma^2, so the
 * minimum drifts with the noise power (on the paper's scene at +-3 px
 * uniform noise k1 came out 0.116 instead of 0.25, and the errors grew
 * with the square of the noise); in the distorted image the noise term is
 * N sigma^2 whatever k, and the errors grow linearly (tests/slow).
 *
 * The cost of step 1 is evaluated without touching the points: with cam
 * fixed, a corrected point is p(k) = c + s(k) delta, s(k) = 1 + k1 rho +
 * k2 rho^2, delta = p_d - c, rho = |delta|^2 in normalised units; in a
 * frame (o, t, n) fitted at the previous k_ref,
 *   a_i(k) = t . (p_i(k_ref) - o) + dk1 rho delta.t + dk2 rho^2 delta.t,
 * likewise b_i along n, with dk = k - k_ref: linear in kappa = (1, dk1, dk2).
 * The weight 1 / |J^T n|^2 is taken to first order in dk,
 *   w_i(k) = w_i0 (1 - 2 w_i0 j_0 . (dk1 j_1 + dk2 j_2)),
 * J^T n = j_0 + dk1 j_1 + dk2 j_2 (n held at the frame's), which makes the
 * cost's gradient exact at dk = 0: the alternation's fixed point k = k_ref
 * is the minimum of the weighted cost itself. Every weighted moment of a
 * side is then a cubic form in kappa whose 3x3x3 coefficients are summed
 * once per round; one evaluation is O(sides), not O(points). Expanding
 * about k_ref and in the side's own frame keeps the sums of the small
 * normal offsets free of cancellation.
 */
#include <math.h>
#include <string.h>

#include "calib_int.h"
#include "geom.h"
#include "lsolve.h"
#include "rectcal/model.h"

/* ---- corrected points and their lines ---------------------------------- */

rectcal_camera_t rectcal_alt_cam_of(const rectcal_lsol_t *s)
{
    rectcal_camera_t c;
    c.fx = s->f;
    c.fy = s->f / sqrt(s->Lam);
    c.u0 = s->u0;
    c.v0 = s->v0;
    return c;
}

rectcal_distortion_t rectcal_alt_dist_of(const double *k, int n)
{
    rectcal_distortion_t d;
    int i;
    memset(&d, 0, sizeof(d));
    d.n = n;
    for (i = 0; i < n && i < RECTCAL_MAX_RADIAL; i++)
        d.k[i] = k[i];
    return d;
}

/* Total-least-squares line of points [i0, i1) of pts, corrected with
 * (cam, dist), in three passes (geom.h: centroid, moments, residuals). */
static rectcal_status_t fit_range(rectcal_line_fit_t *fit, const double *pts, int i0, int i1,
                                  const rectcal_camera_t *cam, const rectcal_distortion_t *dist)
{
    double su = 0.0, sv = 0.0, cu, cv, suu = 0.0, suv = 0.0, svv = 0.0, ss = 0.0, u, v;
    int i, n = i1 - i0;
    rectcal_status_t st;
    if (n < 2)
        return RECTCAL_ERR_COLLINEAR;
    for (i = i0; i < i1; i++) {
        rectcal_correct(&u, &v, cam, dist, pts[2 * i], pts[2 * i + 1]);
        su += u;
        sv += v;
    }
    cu = su / n;
    cv = sv / n;
    for (i = i0; i < i1; i++) {
        rectcal_correct(&u, &v, cam, dist, pts[2 * i], pts[2 * i + 1]);
        suu += (u - cu) * (u - cu);
        suv += (u - cu) * (v - cv);
        svv += (v - cv) * (v - cv);
    }
    st = rectcal_geom_fit_moments(fit, n, cu, cv, suu, suv, svv);
    if (st != RECTCAL_OK)
        return st;
    for (i = i0; i < i1; i++) {
        double d;
        rectcal_correct(&u, &v, cam, dist, pts[2 * i], pts[2 * i + 1]);
        d = fit->line[0] * (u - cu) + fit->line[1] * (v - cv);
        ss += d * d;
    }
    fit->ss_res = ss;
    return RECTCAL_OK;
}

/* Vertices of every view (eqs. 53-54) from the points corrected with
 * (cam, dist): vertex v is the meet of the first segment of side v and the
 * last segment of side v - 1 (each side runs from its first vertex). */
rectcal_status_t rectcal_alt_estimate_vertices(rectcal_calib_t *c, const rectcal_camera_t *cam,
                                               const rectcal_distortion_t *dist, int *bad_view,
                                               int *bad_side)
{
    const rectcal_calib_params_t *prm = c->prm;
    int i, s;
    for (i = 0; i < c->n_views; i++) {
        const rectcal_view_t *vw = &c->views[i];
        rectcal_line_fit_t first[4], last[4];
        for (s = 0; s < 4; s++) {
            int n = vw->n[s], N = prm->vertex_segments;
            rectcal_status_t st;
            if (N >= 2 && n / N >= prm->min_segment_points) {
                st = fit_range(&first[s], vw->pts[s], 0, n / N, cam, dist);
                if (st == RECTCAL_OK)
                    st = fit_range(&last[s], vw->pts[s], (int)((long)(N - 1) * n / N), n, cam,
                                   dist);
            } else {
                st = fit_range(&first[s], vw->pts[s], 0, n, cam, dist);
                last[s] = first[s];
            }
            if (st != RECTCAL_OK) {
                *bad_view = i;
                *bad_side = s;
                return st;
            }
        }
        for (s = 0; s < 4; s++)
            if (!rectcal_geom_meet(&c->quad[i][s][0], &c->quad[i][s][1], first[s].line,
                                   last[(s + 3) & 3].line)) {
                *bad_view = i;
                *bad_side = s;
                return RECTCAL_ERR_COLLINEAR;
            }
    }
    return RECTCAL_OK;
}

/* The distorted-image weight of a point: 1 / |J^T n|^2, J the correction's
 * Jacobian at the point, n a line normal (see the file comment):
 *   J^T n = s n + 2 s' (W delta)(delta . n),  W = diag(1/fx^2, 1/fy^2),
 * s = 1 + k1 rho + k2 rho^2, s' = k1 + 2 k2 rho. */
static double point_weight(const rectcal_camera_t *cam, const rectcal_distortion_t *dist,
                           const double n[2], double ud, double vd)
{
    double k1 = dist->n > 0 ? dist->k[0] : 0.0, k2 = dist->n > 1 ? dist->k[1] : 0.0;
    double du = ud - cam->u0, dv = vd - cam->v0;
    double wu = du / (cam->fx * cam->fx), wv = dv / (cam->fy * cam->fy);
    double rho = du * wu + dv * wv, sc = 1.0 + rho * (k1 + rho * k2), sp = k1 + 2.0 * k2 * rho;
    double dn = du * n[0] + dv * n[1];
    double ju = sc * n[0] + 2.0 * sp * wu * dn, jv = sc * n[1] + 2.0 * sp * wv * dn;
    double q = ju * ju + jv * jv;
    return q > 0.0 ? 1.0 / q : 0.0;
}

/*
 * One side's line in the corrected image, weighted for distorted-image
 * residuals: the plain fit gives the normal for the weights, then the
 * weighted total-least-squares line (weighted centroid, smallest
 * eigenvector of the weighted scatter). Returns the weighted sum of
 * squared residuals (px^2 in the distorted image); HUGE_VAL if degenerate.
 */
static double fit_side_weighted(rectcal_line_fit_t *fit, const double *pts, int n,
                                const rectcal_camera_t *cam, const rectcal_distortion_t *dist)
{
    rectcal_line_fit_t plain;
    double sw = 0.0, su = 0.0, sv = 0.0, cu, cv, suu = 0.0, suv = 0.0, svv = 0.0, ss = 0.0, u, v;
    int j;
    if (fit_range(&plain, pts, 0, n, cam, dist) != RECTCAL_OK)
        return HUGE_VAL;
    for (j = 0; j < n; j++) {
        double w = point_weight(cam, dist, plain.line, pts[2 * j], pts[2 * j + 1]);
        rectcal_correct(&u, &v, cam, dist, pts[2 * j], pts[2 * j + 1]);
        sw += w;
        su += w * u;
        sv += w * v;
    }
    if (!(sw > 0.0))
        return HUGE_VAL;
    cu = su / sw;
    cv = sv / sw;
    for (j = 0; j < n; j++) {
        double w = point_weight(cam, dist, plain.line, pts[2 * j], pts[2 * j + 1]);
        rectcal_correct(&u, &v, cam, dist, pts[2 * j], pts[2 * j + 1]);
        suu += w * (u - cu) * (u - cu);
        suv += w * (u - cu) * (v - cv);
        svv += w * (v - cv) * (v - cv);
    }
    if (rectcal_geom_fit_moments(fit, n, cu, cv, suu, suv, svv) != RECTCAL_OK)
        return HUGE_VAL;
    for (j = 0; j < n; j++) {
        double w = point_weight(cam, dist, plain.line, pts[2 * j], pts[2 * j + 1]), b;
        rectcal_correct(&u, &v, cam, dist, pts[2 * j], pts[2 * j + 1]);
        b = fit->line[0] * (u - cu) + fit->line[1] * (v - cv);
        ss += w * b * b;
    }
    fit->ss_res = ss;
    return ss;
}

/*
 * Residuals with (cam, dist), in the distorted image (see the file
 * comment): the mean squared residual over all points (px^2, the cost
 * Nelder-Mead minimises), with *rms_px its square root, and c->view_rms
 * each view's rms. When a side's corrected points admit no line (they
 * coincide: a correction that folds the image onto itself), every output
 * is HUGE_VAL, never left as it was.
 */
double rectcal_alt_residuals(rectcal_calib_t *c, double *rms_px, const rectcal_camera_t *cam,
                             const rectcal_distortion_t *dist)
{
    double total = 0.0;
    int i, s;
    for (i = 0; i < c->n_views; i++) {
        const rectcal_view_t *vw = &c->views[i];
        double view = 0.0, count = 0.0;
        for (s = 0; s < 4; s++) {
            rectcal_line_fit_t fit;
            double ss = fit_side_weighted(&fit, vw->pts[s], vw->n[s], cam, dist);
            if (!isfinite(ss)) {
                *rms_px = HUGE_VAL;
                for (i = 0; i < c->n_views; i++)
                    c->view_rms[i] = HUGE_VAL;
                return HUGE_VAL;
            }
            view += ss;
            count += vw->n[s];
        }
        c->view_rms[i] = sqrt(view / count);
        total += view;
    }
    *rms_px = sqrt(total / c->n_points);
    return total / c->n_points;
}

/* ---- the straightness cost for Nelder-Mead ----------------------------- */

static void build_expansion(rectcal_calib_t *c, const rectcal_camera_t *cam, const double *k_ref,
                            int nk)
{
    rectcal_distortion_t dref = rectcal_alt_dist_of(k_ref, nk);
    double k1 = nk > 0 ? k_ref[0] : 0.0, k2 = nk > 1 ? k_ref[1] : 0.0;
    int i, s, j, p, q, r;
    c->rho_max = 0.0;
    for (i = 0; i < c->n_views; i++)
        for (s = 0; s < 4; s++) {
            const rectcal_view_t *vw = &c->views[i];
            side_exp_t *e = &c->exp[4 * i + s];
            rectcal_line_fit_t fit;
            memset(e, 0, sizeof(*e));
            if (fit_range(&fit, vw->pts[s], 0, vw->n[s], cam, &dref) != RECTCAL_OK) {
                /* Cannot happen after the input checks; an empty expansion
                 * makes the side cost zero rather than NaN. */
                continue;
            }
            e->o[0] = fit.cu;
            e->o[1] = fit.cv;
            e->nrm[0] = fit.line[0];
            e->nrm[1] = fit.line[1];
            e->t[0] = -fit.line[1];
            e->t[1] = fit.line[0];
            e->n = vw->n[s];
            for (j = 0; j < vw->n[s]; j++) {
                double du = vw->pts[s][2 * j] - cam->u0, dv = vw->pts[s][2 * j + 1] - cam->v0;
                double wu = du / (cam->fx * cam->fx), wv = dv / (cam->fy * cam->fy);
                double rho = du * wu + dv * wv, u, v, a[3], b[3], w[3], jn[3][2], w0, q0;
                double dt = du * e->t[0] + dv * e->t[1], dn = du * e->nrm[0] + dv * e->nrm[1];
                double sc = 1.0 + rho * (k1 + rho * k2), sp = k1 + 2.0 * k2 * rho;
                if (rho > c->rho_max)
                    c->rho_max = rho;
                rectcal_correct(&u, &v, cam, &dref, vw->pts[s][2 * j], vw->pts[s][2 * j + 1]);
                a[0] = (u - e->o[0]) * e->t[0] + (v - e->o[1]) * e->t[1];
                b[0] = (u - e->o[0]) * e->nrm[0] + (v - e->o[1]) * e->nrm[1];
                a[1] = rho * dt;
                b[1] = rho * dn;
                a[2] = rho * rho * dt;
                b[2] = rho * rho * dn;
                /* J^T n = j_0 + dk1 j_1 + dk2 j_2 (point_weight's formula,
                 * linear in k), and w to first order in dk. */
                jn[0][0] = sc * e->nrm[0] + 2.0 * sp * wu * dn;
                jn[0][1] = sc * e->nrm[1] + 2.0 * sp * wv * dn;
                jn[1][0] = rho * e->nrm[0] + 2.0 * wu * dn;
                jn[1][1] = rho * e->nrm[1] + 2.0 * wv * dn;
                jn[2][0] = rho * rho * e->nrm[0] + 4.0 * rho * wu * dn;
                jn[2][1] = rho * rho * e->nrm[1] + 4.0 * rho * wv * dn;
                q0 = jn[0][0] * jn[0][0] + jn[0][1] * jn[0][1];
                w0 = q0 > 0.0 ? 1.0 / q0 : 0.0;
                w[0] = w0;
                w[1] = -2.0 * w0 * w0 * (jn[0][0] * jn[1][0] + jn[0][1] * jn[1][1]);
                w[2] = -2.0 * w0 * w0 * (jn[0][0] * jn[2][0] + jn[0][1] * jn[2][1]);
                for (p = 0; p < 3; p++) {
                    e->w[p] += w[p];
                    for (q = 0; q < 3; q++) {
                        e->wa[p][q] += w[p] * a[q];
                        e->wb[p][q] += w[p] * b[q];
                        for (r = 0; r < 3; r++) {
                            e->waa[p][q][r] += w[p] * a[q] * a[r];
                            e->wab[p][q][r] += w[p] * a[q] * b[r];
                            e->wbb[p][q][r] += w[p] * b[q] * b[r];
                        }
                    }
                }
            }
        }
}

typedef struct {
    rectcal_calib_t *c;
    double k_ref[RECTCAL_MAX_RADIAL];
    double k_fixed[RECTCAL_MAX_RADIAL]; /* values of the fixed terms */
    int idx[RECTCAL_MAX_RADIAL];        /* x[j] is k[idx[j]] */
    int nfree, nk;
} nm_ctx_t;

/* Smallest value of g'(r)/1 = 1 + 3 k1 s + 5 k2 s^2 over s = r^2 in
 * [0, smax] > 0: the correction stays monotonic over every point. */
static int monotonic_over(double k1, double k2, double smax)
{
    double v = 1.0 + 3.0 * k1 * smax + 5.0 * k2 * smax * smax;
    if (!(v > 0.0))
        return 0;
    if (k2 > 0.0) {
        double s = -3.0 * k1 / (10.0 * k2);
        if (s > 0.0 && s < smax && !(1.0 + 3.0 * k1 * s + 5.0 * k2 * s * s > 0.0))
            return 0;
    }
    return 1;
}

static double nm_cost(const double *x, void *vctx)
{
    const nm_ctx_t *m = vctx;
    const rectcal_calib_t *c = m->c;
    double k[RECTCAL_MAX_RADIAL] = {0.0}, w[3], total = 0.0;
    int i, p, q, r;
    for (i = 0; i < m->nk; i++)
        k[i] = m->k_fixed[i];
    for (i = 0; i < m->nfree; i++)
        k[m->idx[i]] = x[i];
    if (!monotonic_over(k[0], m->nk > 1 ? k[1] : 0.0, c->rho_max))
        return HUGE_VAL;
    w[0] = 1.0;
    w[1] = m->nk > 0 ? k[0] - m->k_ref[0] : 0.0;
    w[2] = m->nk > 1 ? k[1] - m->k_ref[1] : 0.0;
    for (i = 0; i < 4 * c->n_views; i++) {
        const side_exp_t *e = &c->exp[i];
        double M0 = 0, Ma = 0, Mb = 0, Maa = 0, Mab = 0, Mbb = 0, suu, suv, svv, big, det;
        if (!(e->n >= 2.0))
            continue;
        for (p = 0; p < 3; p++) {
            M0 += w[p] * e->w[p];
            for (q = 0; q < 3; q++) {
                double wpq = w[p] * w[q];
                Ma += wpq * e->wa[p][q];
                Mb += wpq * e->wb[p][q];
                for (r = 0; r < 3; r++) {
                    double wpqr = wpq * w[r];
                    Maa += wpqr * e->waa[p][q][r];
                    Mab += wpqr * e->wab[p][q][r];
                    Mbb += wpqr * e->wbb[p][q][r];
                }
            }
        }
        if (!(M0 > 0.0))
            return HUGE_VAL; /* the first-order weights broke down: too far from k_ref */
        suu = Maa - Ma * Ma / M0;
        suv = Mab - Ma * Mb / M0;
        svv = Mbb - Mb * Mb / M0;
        /* Smaller eigenvalue of the side's weighted scatter = its weighted
         * sum of squared orthogonal residuals; det / big as in geom.c
         * (suv, svv are small in the side's own frame: no cancellation). */
        big = 0.5 * (suu + svv) + hypot(0.5 * (suu - svv), suv);
        det = suu * svv - suv * suv;
        if (big > 0.0 && det > 0.0)
            total += det / big;
    }
    return total / c->n_points;
}

/* ---- the alternation ---------------------------------------------------- */

void rectcal_alt_lprob_of(rectcal_lprob_t *pb, const rectcal_calib_t *c)
{
    const rectcal_calib_params_t *p = c->prm;
    memset(pb, 0, sizeof(*pb));
    pb->n = c->n_views;
    pb->quad = (const double(*)[4][2])c->quad;
    pb->lambda_known = p->pixel_ratio_known;
    pb->lambda = p->pixel_ratio;
    if (p->aspect > 0.0) {
        pb->C_known = 1;
        pb->C = (1.0 - p->aspect * p->aspect) / (1.0 + p->aspect * p->aspect);
    }
    pb->pp_known = p->fix_principal_point;
    pb->u0 = p->u0;
    pb->v0 = p->v0;
}

double rectcal_alt_aspect_of(double C)
{
    return sqrt((1.0 - C) / (1.0 + C)); /* METHOD.md §1, paper eq. 66 */
}

/* Paper eq. 55: relative change of (c, f) plus change of k. */
static double change55(const rectcal_lsol_t *a, const double *ka, const rectcal_lsol_t *b,
                       const double *kb, int nk, double D)
{
    double dc = hypot(a->u0 - b->u0, a->v0 - b->v0), df = fabs(a->f - b->f);
    double cn = hypot(b->u0, b->v0), dk = 0.0, kn = 0.0;
    int i;
    for (i = 0; i < nk; i++) {
        dk += (ka[i] - kb[i]) * (ka[i] - kb[i]);
        kn += kb[i] * kb[i];
    }
    return (dc + df) / (cn + fabs(b->f)) + sqrt(dk) / (sqrt(kn) + D);
}

void rectcal_alt_report_round(rectcal_calib_t *c, const cand_t *cd, int ci, int round,
                              double change, int nm_evals, rectcal_nm_stop_t nm_stop)
{
    const rectcal_calib_params_t *p = c->prm;
    rectcal_round_t r;
    double rms;
    if (!p->on_round)
        return;
    memset(&r, 0, sizeof(r));
    r.round = round;
    r.cam = rectcal_alt_cam_of(&cd->sol);
    r.dist = rectcal_alt_dist_of(cd->k, p->n_radial);
    r.aspect = rectcal_alt_aspect_of(cd->sol.C);
    r.change = change;
    r.cost = rectcal_alt_residuals(c, &rms, &r.cam, &r.dist);
    r.candidate = ci;
    r.nm_evals = nm_evals;
    r.nm_stop = nm_stop;
    p->on_round(&r, p->on_round_ctx);
}

void rectcal_alt_fail_cand(cand_t *cd, rectcal_status_t st, int bv, int bs)
{
    cd->alive = 0;
    cd->status = st;
    cd->bad_view = bv;
    cd->bad_side = bs;
}

/*
 * The distortion step of one round: k = argmin_k straightness(cam, k) by
 * Nelder-Mead from k (the settings of METHOD.md §7), the terms the user
 * fixed held at theirs. k is in and out; *rep says how the minimiser
 * stopped. Returns RECTCAL_OK (the evaluation cap included: the best k
 * seen is still the round's estimate), or RECTCAL_ERR_DISTORTION_DOMAIN
 * when no k near the start keeps the correction monotonic, or the
 * minimiser's own error.
 */
static rectcal_status_t fit_k(rectcal_calib_t *c, double *k, rectcal_nm_report_t *rep,
                              const rectcal_camera_t *cam, unsigned hold)
{
    const rectcal_calib_params_t *p = c->prm;
    double x[RECTCAL_MAX_RADIAL];
    nm_ctx_t m;
    rectcal_status_t st;
    int i, nk = p->n_radial;

    memset(&m, 0, sizeof(m));
    memset(rep, 0, sizeof(*rep));
    m.c = c;
    m.nk = nk;
    for (i = 0; i < nk; i++) {
        if (p->fix_k & (1u << i)) {
            m.k_fixed[i] = p->k[i];
            k[i] = p->k[i];
        } else if (hold & (1u << i)) {
            m.k_fixed[i] = k[i];
        } else {
            m.idx[m.nfree++] = i;
        }
    }
    if (m.nfree == 0)
        return RECTCAL_OK;
    for (i = 0; i < nk; i++)
        m.k_ref[i] = k[i];
    build_expansion(c, cam, k, nk);
    for (i = 0; i < m.nfree; i++)
        x[i] = k[m.idx[i]];
    st = rectcal_nm_minimize(x, rep, m.nfree, nm_cost, &m, &p->nm, c->nm_scratch, c->nm_size);
    if (st != RECTCAL_OK && st != RECTCAL_ERR_NOT_CONVERGED)
        return st == RECTCAL_ERR_NONFINITE ? RECTCAL_ERR_DISTORTION_DOMAIN : st;
    for (i = 0; i < m.nfree; i++)
        k[m.idx[i]] = x[i];
    return RECTCAL_OK;
}

/*
 * Distortion first (rectcal_start_t STRAIGHT; our addition, beyond the
 * paper, whose t = 0 solve takes k = 0). The correction in pixels,
 *   p = c + (1 + k1 r^2 / f^2 + k2 r^4 / f^4) (p_d - c),   r = |p_d - c|,
 * bends the sides straight through kappa1 = k1 / f^2 and kappa2 = k2 / f^4
 * (square pixels) about the distortion centre c; the straightness cost
 * alone cannot tell f from k, only kappa, and it depends on c weakly (a
 * centre a few percent of the image off moves kappa by little). So with
 * provisional intrinsics cam0, the principal point at the image centre
 * and f0 the image diagonal (any f0 gives the same kappa; the diagonal
 * keeps the corners' normalised radius near 0.5, as in a normal lens, so
 * that the Nelder-Mead steps of METHOD.md §7 have their usual scale), k1
 * minimises the straightness cost of §7 exactly as a round's distortion
 * step does, from k = 0, with k2 held at 0: on two or three views with 6
 * to 9 points per side the straightness alone cannot tell k2 from k1
 * (udacity-lane-camcal's two views gave k2 = 17.8 with k1 = -0.34 where
 * k1 alone is 0.48, near the 0.46 of the full calibration carried to
 * f0), and the alternation estimates both from the start. The cost is
 * expanded about the k it starts from (the file comment), to first order
 * in the points' weights, so the minimisation is repeated from its own
 * result until k settles: the first pass of a strong lens moves k1 by
 * 0.3, where the first-order weights are a few percent off.
 *
 * The t = 0 solve then takes the vertices of the points corrected with
 * (cam0, k) and each solution's k is carried to its own f so that kappa
 * is kept: k_j (f / f0)^(2j). The alternation of METHOD.md §7 follows
 * unchanged. The terms the user fixed are held at theirs throughout.
 */
#define START_F0_DIAGONALS 1.0
/* Passes of the distortion-first minimisation; it settles in 3-6. */
#define START_MAX_PASSES 20
/* It has settled when no term moved by more than this in a pass (k units;
 * a start needs far less: the alternation polishes). */
#define START_KTOL 1e-9

rectcal_status_t rectcal_alt_straight_start(rectcal_calib_t *c, double *k, rectcal_camera_t *cam0,
                                            int width, int height)
{
    const rectcal_calib_params_t *p = c->prm;
    double lambda = p->pixel_ratio_known ? p->pixel_ratio : 1.0;
    int pass, i;

    cam0->u0 = 0.5 * (width - 1);
    cam0->v0 = 0.5 * (height - 1);
    cam0->fx = START_F0_DIAGONALS * hypot(width, height);
    cam0->fy = cam0->fx / lambda;
    for (i = 0; i < RECTCAL_MAX_RADIAL; i++)
        k[i] = 0.0;
    for (pass = 0; pass < START_MAX_PASSES; pass++) {
        double prev[RECTCAL_MAX_RADIAL], moved = 0.0;
        rectcal_nm_report_t rep;
        rectcal_status_t st;
        for (i = 0; i < p->n_radial; i++)
            prev[i] = k[i];
        st = fit_k(c, k, &rep, cam0, RECTCAL_FIX_K2);
        if (st != RECTCAL_OK)
            return st;
        for (i = 0; i < p->n_radial; i++)
            if (fabs(k[i] - prev[i]) > moved)
                moved = fabs(k[i] - prev[i]);
        if (moved <= START_KTOL)
            break;
    }
    return RECTCAL_OK;
}

/* The start's k carried from f0 to the solution's f (kappa kept; the fixed
 * terms are the user's, in the solution's units already). */
void rectcal_alt_start_k_for(double *k_out, const double *k0, const rectcal_camera_t *cam0,
                             const rectcal_lsol_t *sol, const rectcal_calib_params_t *p)
{
    double r = (sol->f / cam0->fx) * (sol->f / cam0->fx), sc = r;
    int i;
    for (i = 0; i < RECTCAL_MAX_RADIAL; i++) {
        k_out[i] = i < p->n_radial ? ((p->fix_k & (1u << i)) ? p->k[i] : k0[i] * sc) : 0.0;
        sc *= r;
    }
}

/*
 * With method refined the alternation is the refinement's start, and the
 * start it hands on is its round of least straightness cost (the cost of
 * METHOD.md §7, over rounds 0..t), not necessarily its last: the rounds
 * do not lower that cost monotonically. Each round minimises it over k
 * with the intrinsics held, but the linear solve that follows moves the
 * principal point from the vertices alone, and with a strong lens it can
 * move it away (random three-view scenes with k1 r_c^2 = 0.2-0.35 and
 * 0.1 px noise: the distortion-first round 0 had f within 0.3% and k1
 * within 1%, the principal point 87 px off; the rounds after it raised
 * the cost by half and settled nowhere). Our addition: the paper's method
 * alone (method paper) reports its last round as the paper does.
 *
 * A candidate whose alternation failed in a round t >= 1 (no valid root
 * in that round's linear solve, vertices or k outside the model's domain,
 * the stop rule not met within max_rounds) lives on in the same way with
 * method refined (fall_back): its failure says that the paper's
 * fixed-point iteration could not settle (two views with few points per
 * side: the roots of the quadratic wander off as k moves, or k2
 * oscillates), not that the data hold no calibration. It keeps its round
 * of least straightness cost (a state that passed the linear solve's
 * validity tests) with stop reason RECTCAL_STOP_FALLBACK; the
 * refinement's own tests (the likelihood, the principal point inside the
 * image, the sigma of f) judge it, and the refinement must converge and
 * determine f to 1% (fallback_accepted, candidates.c). The paper's method alone keeps
 * the error.
 */

/* Remembers cd's current state when its straightness cost is the least
 * so far (method refined). */
static void keep_best(rectcal_calib_t *c, cand_t *cd)
{
    rectcal_camera_t cam = rectcal_alt_cam_of(&cd->sol);
    rectcal_distortion_t dist = rectcal_alt_dist_of(cd->k, c->prm->n_radial);
    double rms, cost = rectcal_alt_residuals(c, &rms, &cam, &dist);
    if (isfinite(cost) && (!cd->has_best || cost < cd->best_cost)) {
        cd->has_best = 1;
        cd->best_cost = cost;
        cd->best_sol = cd->sol;
        memcpy(cd->best_k, cd->k, sizeof(cd->best_k));
    }
}

/* The remembered state (method refined; without one, the current). */
static void take_best(cand_t *cd)
{
    if (!cd->has_best)
        return;
    cd->sol = cd->best_sol;
    memcpy(cd->k, cd->best_k, sizeof(cd->k));
}

static void fall_back(cand_t *cd)
{
    if (!cd->has_best)
        return;
    take_best(cd);
    cd->alive = 1;
    cd->stop = RECTCAL_STOP_FALLBACK;
}

/* Rounds t >= 1 for one candidate (METHOD.md §7). */
void rectcal_alt_rounds(rectcal_calib_t *c, cand_t *cd, int ci)
{
    const rectcal_calib_params_t *p = c->prm;
    rectcal_lprob_t pb;
    int nk = p->n_radial, i, t, nfree = 0, any_fixed_nonzero = 0;

    for (i = 0; i < nk; i++) {
        if (!(p->fix_k & (1u << i)))
            nfree++;
        else if (p->k[i] != 0.0)
            any_fixed_nonzero = 1;
    }
    cd->rounds = 0;
    if (nfree == 0 && !any_fixed_nonzero) {
        cd->stop = RECTCAL_STOP_NO_DISTORTION;
        return;
    }
    if (p->iterations == 0) {
        cd->stop = RECTCAL_STOP_ITERATIONS;
        return;
    }
    rectcal_alt_lprob_of(&pb, c);
    cd->has_best = 0;
    if (p->method == RECTCAL_METHOD_REFINED)
        keep_best(c, cd);

    for (t = 1;; t++) {
        rectcal_camera_t cam = rectcal_alt_cam_of(&cd->sol);
        rectcal_distortion_t dist;
        rectcal_lsol_t next;
        double knew[RECTCAL_MAX_RADIAL] = {0.0}, change;
        rectcal_nm_report_t rep;
        int bv = -1, bs = -1;
        rectcal_status_t st;

        for (i = 0; i < nk; i++)
            knew[i] = cd->k[i];
        st = fit_k(c, knew, &rep, &cam, 0u);
        if (st != RECTCAL_OK) {
            rectcal_alt_fail_cand(cd, st, -1, -1);
            fall_back(cd);
            return;
        }
        dist = rectcal_alt_dist_of(knew, nk);
        st = rectcal_alt_estimate_vertices(c, &cam, &dist, &bv, &bs);
        if (st == RECTCAL_OK)
            st = rectcal_lsolve_track(&next, &bv, &bs, &pb, &cd->sol, c->lwork, c->lwork_size);
        if (st != RECTCAL_OK) {
            rectcal_alt_fail_cand(cd, st, bv, bs);
            fall_back(cd);
            return;
        }
        change = change55(&cd->sol, cd->k, &next, knew, nk, p->stop_D);
        cd->sol = next;
        for (i = 0; i < nk; i++)
            cd->k[i] = knew[i];
        cd->rounds = t;
        rectcal_alt_report_round(c, cd, ci, t, change, rep.evals, rep.stop);
        if (p->method == RECTCAL_METHOD_REFINED)
            keep_best(c, cd);

        if (p->iterations >= 0) {
            if (t >= p->iterations) {
                cd->stop = RECTCAL_STOP_ITERATIONS;
                take_best(cd);
                return;
            }
        } else if (change < p->stop_xi) {
            cd->stop = RECTCAL_STOP_RULE;
            take_best(cd);
            return;
        } else if (t >= p->max_rounds) {
            cd->stop = RECTCAL_STOP_MAX_ROUNDS;
            rectcal_alt_fail_cand(cd, RECTCAL_ERR_NOT_CONVERGED, -1, -1);
            fall_back(cd);
            return;
        }
    }
}
