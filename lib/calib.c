/*
 * calib.c: the calibration engine (rectcal/calib.h): input checks, the
 * paper's alternation between the linear solve and the distortion
 * (METHOD.md §7), pose and aspect ratio (§8), residuals and the result.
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
#include <stdint.h>
#include <string.h>

#include "geom.h"
#include "lsolve.h"
#include "pose.h"
#include "rectcal/calib.h"
#include "refine.h"
#include "rectcal/model.h"

#define CALIB_MAGIC 0x52434c42u

/* A function kept out of its caller, so that its locals live on the stack
 * only while it runs and not through the caller's whole call chain (the
 * stack figures of README's "Measured footprint"). GCC and Clang only;
 * elsewhere the compiler decides, as C99 leaves it. */
#if defined(__GNUC__)
#define NOINLINE __attribute__((noinline))
#else
#define NOINLINE
#endif
/* The most points per side an engine can be sized for. */
#define MAX_POINTS_PER_SIDE (1 << 22)

/* Two sides count as parallel in the image when their lines meet farther
 * than this many image diagonals from the image centre. A side pair whose
 * vanishing point is that far out is tilted out of the image plane by
 * less than about 0.5 degree (for f near the diagonal): no usable geometry,
 * and beyond what noise does to a truly fronto-parallel view (two lines of
 * 50 points with 0.3 px noise, 300 px apart, meet ~600 diagonals out). */
#define PARALLEL_MAX_DIAGONALS 100.0

/* A refined candidate whose fit is worse than the best one's by a log
 * likelihood ratio above this is ruled out (refine_candidates): odds of
 * e^50 against it. */
#define REJECT_LOG_LR 50.0

/* The refinement's labelling check relabels a view only when the other
 * labelling fits better by a log likelihood ratio above this (check_labels):
 * odds of e^10. */
#define LABEL_LOG_LR 10.0

/* After the refinement the labelling is checked again (label_and_refine)
 * when some view's rms is above LABEL_MISFIT times the fit's robust noise
 * scale and above LABEL_MISFIT_PX. */
#define LABEL_MISFIT 5.0
#define LABEL_MISFIT_PX 0.5

/* Two candidates whose intrinsics agree this closely after the
 * alternation are one (relative to f, and in C). */
#define SAME_CANDIDATE_TOL 1e-7

typedef struct {
    double o[2], t[2], nrm[2]; /* frame of the side's line at k_ref */
    double n;                  /* points */
    /* Sums over the side's points of the products of the coefficient
     * vectors (over kappa = (1, dk1, dk2)) of the weight w, and of the
     * coordinates a (along the line) and b (along its normal). */
    double w[3];
    double wa[3][3], wb[3][3];
    double waa[3][3][3], wab[3][3][3], wbb[3][3][3];
} side_exp_t;

typedef struct {
    rectcal_lsol_t sol;
    double k[RECTCAL_MAX_RADIAL];
    int alive;
    rectcal_status_t status;
    int bad_view, bad_side;
    int rounds;
    rectcal_stop_t stop;
    double rms_px;
    /* Method refined: the alternation's round of least straightness cost
     * (keep_best), the refinement's start when a later round fails. */
    int has_best;
    rectcal_lsol_t best_sol;
    double best_k[RECTCAL_MAX_RADIAL], best_cost;
} cand_t;

struct rectcal_calib {
    uint32_t magic;
    int max_views, max_pts;
    double (*quad)[4][2];  /* [max_views] corrected vertices, input labelling */
    side_exp_t *exp;       /* [4 max_views] */
    double *view_rms;      /* [max_views] */
    void *lwork;
    size_t lwork_size;
    void *nm_scratch;
    size_t nm_size;
    void *rwork; /* the joint refinement's (refine.h) */
    size_t rwork_size;
    rectcal_view_t *sub;     /* [max_views] the views but one (drop_view) */
    double (*left_out)[3];   /* [max_views] each view's left_out_* (drop_view) */

    /* During one solve. */
    const rectcal_view_t *views;
    int n_views;
    const rectcal_calib_params_t *prm;
    double n_points;
    double rho_max; /* largest normalised radius^2 of any point at the current cam */
};

/* ---- names, defaults, sizes -------------------------------------------- */

#define STOP_NAME_(e, name) name,
static const char *const stop_names[] = {RECTCAL_STOP_LIST(STOP_NAME_)};
#undef STOP_NAME_

const char *rectcal_stop_name(rectcal_stop_t s)
{
    return (unsigned)s < (unsigned)RECTCAL_STOP_COUNT ? stop_names[s] : "unknown";
}

rectcal_calib_params_t rectcal_calib_params_default(void)
{
    rectcal_calib_params_t p;
    memset(&p, 0, sizeof(p));
    p.method = RECTCAL_METHOD_REFINED;
    p.pixel_ratio_known = 1;
    p.pixel_ratio = 1.0;
    p.n_radial = 2;
    p.iterations = -1;
    p.max_rounds = 50;
    p.stop_xi = 1e-3;
    p.stop_D = 1.0;
    p.vertex_segments = 4;
    p.min_segment_points = 4;
    p.nm = rectcal_nm_params_default();
    p.aspect = 0.0;
    p.fix_principal_point = 0;
    p.fix_k = 0;
    p.refine_max_iterations = 50;
    p.refine_loss_px = 0.0;
    p.max_rel_sigma_f = 0.05;
    p.force = 0;
    p.refine_loss = RECTCAL_LOSS_HUBER;
    p.weak_rel_sigma = 0.01;
    p.redundant_rel = 0.03;
    p.flat_ratio = 4.0;
    p.flat_min_px = 0.15;
    p.on_round = NULL;
    p.on_round_ctx = NULL;
    p.pp_inside_image = 1;
    p.start = RECTCAL_START_AUTO;
    p.outlier_sigmas = 5.0;
    p.drop_view_ratio = 5.0;
    p.jackknife_min_views = 5;
    return p;
}

#define ALIGN_UP(x) (((x) + sizeof(double) - 1) / sizeof(double) * sizeof(double))

size_t rectcal_calib_size(int max_views, int max_points_per_side)
{
    size_t s;
    if (max_views < 1 || max_views > RECTCAL_MAX_VIEWS || max_points_per_side < 2 ||
        max_points_per_side > MAX_POINTS_PER_SIDE)
        return 0;
    s = sizeof(double); /* slack to align mem */
    s += ALIGN_UP(sizeof(struct rectcal_calib));
    s += ALIGN_UP((size_t)max_views * sizeof(double[4][2]));
    s += ALIGN_UP((size_t)max_views * 4 * sizeof(side_exp_t));
    s += ALIGN_UP((size_t)max_views * sizeof(double));
    s += ALIGN_UP(rectcal_lsolve_work_size(max_views));
    s += ALIGN_UP(rectcal_nm_scratch_size(RECTCAL_MAX_RADIAL));
    s += ALIGN_UP(rectcal_refine_work_size(max_views));
    s += ALIGN_UP((size_t)max_views * sizeof(rectcal_view_t));
    s += ALIGN_UP((size_t)max_views * sizeof(double[3]));
    return s;
}

rectcal_calib_t *rectcal_calib_init(void *mem, size_t size, int max_views,
                                    int max_points_per_side)
{
    size_t need = rectcal_calib_size(max_views, max_points_per_side), r;
    char *p;
    rectcal_calib_t *c;
    if (!mem || need == 0 || size < need)
        return NULL;
    p = mem;
    r = (uintptr_t)p % sizeof(double);
    if (r)
        p += sizeof(double) - r;
    c = (rectcal_calib_t *)(void *)p;
    memset(c, 0, sizeof(*c));
    p += ALIGN_UP(sizeof(*c));
    c->quad = (double(*)[4][2])(void *)p;
    p += ALIGN_UP((size_t)max_views * sizeof(double[4][2]));
    c->exp = (side_exp_t *)(void *)p;
    p += ALIGN_UP((size_t)max_views * 4 * sizeof(side_exp_t));
    c->view_rms = (double *)(void *)p;
    p += ALIGN_UP((size_t)max_views * sizeof(double));
    c->lwork = p;
    c->lwork_size = ALIGN_UP(rectcal_lsolve_work_size(max_views));
    p += c->lwork_size;
    c->nm_scratch = p;
    c->nm_size = ALIGN_UP(rectcal_nm_scratch_size(RECTCAL_MAX_RADIAL));
    p += c->nm_size;
    c->rwork = p;
    c->rwork_size = ALIGN_UP(rectcal_refine_work_size(max_views));
    p += c->rwork_size;
    c->sub = (rectcal_view_t *)(void *)p;
    p += ALIGN_UP((size_t)max_views * sizeof(rectcal_view_t));
    c->left_out = (double(*)[3])(void *)p;
    c->max_views = max_views;
    c->max_pts = max_points_per_side;
    c->magic = CALIB_MAGIC;
    return c;
}

/* ---- corrected points and their lines ---------------------------------- */

static rectcal_camera_t cam_of(const rectcal_lsol_t *s)
{
    rectcal_camera_t c;
    c.fx = s->f;
    c.fy = s->f / sqrt(s->Lam);
    c.u0 = s->u0;
    c.v0 = s->v0;
    return c;
}

static rectcal_distortion_t dist_of(const double *k, int n)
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
static rectcal_status_t estimate_vertices(rectcal_calib_t *c, const rectcal_camera_t *cam,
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
static double residuals(rectcal_calib_t *c, double *rms_px, const rectcal_camera_t *cam,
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
    rectcal_distortion_t dref = dist_of(k_ref, nk);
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

/* ---- input checks ------------------------------------------------------ */

static rectcal_status_t check_params(const rectcal_calib_params_t *p)
{
    int i;
    if (p->method != RECTCAL_METHOD_PAPER && p->method != RECTCAL_METHOD_REFINED)
        return RECTCAL_ERR_ARGUMENT;
    if (p->start != RECTCAL_START_AUTO && p->start != RECTCAL_START_ZERO &&
        p->start != RECTCAL_START_STRAIGHT)
        return RECTCAL_ERR_ARGUMENT;
    if (p->n_radial < 0 || p->n_radial > RECTCAL_MAX_RADIAL)
        return RECTCAL_ERR_ARGUMENT;
    if (p->pixel_ratio_known && (!isfinite(p->pixel_ratio) || !(p->pixel_ratio > 0.0)))
        return RECTCAL_ERR_ARGUMENT;
    if (p->iterations < -1 || (p->iterations == -1 && p->max_rounds < 1))
        return RECTCAL_ERR_ARGUMENT;
    if (!(p->stop_xi > 0.0) || !isfinite(p->stop_xi) || !(p->stop_D > 0.0) ||
        !isfinite(p->stop_D))
        return RECTCAL_ERR_ARGUMENT;
    if (p->vertex_segments < 1 || p->min_segment_points < 2)
        return RECTCAL_ERR_ARGUMENT;
    if (!isfinite(p->aspect) || p->aspect < 0.0)
        return RECTCAL_ERR_ARGUMENT;
    if (p->fix_principal_point && (!isfinite(p->u0) || !isfinite(p->v0)))
        return RECTCAL_ERR_NONFINITE;
    for (i = 0; i < RECTCAL_MAX_RADIAL; i++)
        if ((p->fix_k & (1u << i)) && !isfinite(p->k[i]))
            return RECTCAL_ERR_NONFINITE;
    if (p->fix_k & ~(RECTCAL_FIX_K1 | RECTCAL_FIX_K2))
        return RECTCAL_ERR_ARGUMENT;
    if (p->method == RECTCAL_METHOD_REFINED &&
        (p->refine_max_iterations < 1 || !(p->refine_loss_px >= 0.0) ||
         !isfinite(p->refine_loss_px) || (unsigned)p->refine_loss >= RECTCAL_LOSS_COUNT ||
         !(p->max_rel_sigma_f > 0.0) || !(p->weak_rel_sigma > 0.0) ||
         !(p->redundant_rel >= 0.0) || !(p->flat_ratio > 0.0) || !(p->flat_min_px >= 0.0) ||
         !(p->outlier_sigmas >= 0.0) || !isfinite(p->outlier_sigmas) ||
         !(p->drop_view_ratio >= 0.0) || !isfinite(p->drop_view_ratio) ||
         p->jackknife_min_views < 0 || p->jackknife_min_views == 1 ||
         p->jackknife_min_views == 2))
        return RECTCAL_ERR_ARGUMENT;
    return RECTCAL_OK;
}

/* Points present, finite, enough, not too many. */
static rectcal_status_t check_points(const rectcal_calib_t *c, const rectcal_view_t *views,
                                     int n_views, int *bad_view, int *bad_side)
{
    int i, s, j;
    for (i = 0; i < n_views; i++)
        for (s = 0; s < 4; s++) {
            const rectcal_view_t *vw = &views[i];
            *bad_view = i;
            *bad_side = s;
            if (vw->n[s] < 2)
                return RECTCAL_ERR_TOO_FEW_POINTS;
            if (vw->n[s] > c->max_pts)
                return RECTCAL_ERR_CAPACITY;
            if (!vw->pts[s])
                return RECTCAL_ERR_ARGUMENT;
            for (j = 0; j < 2 * vw->n[s]; j++)
                if (!isfinite(vw->pts[s][j]))
                    return RECTCAL_ERR_NONFINITE;
        }
    *bad_view = *bad_side = -1;
    return RECTCAL_OK;
}

/* Lines a and b parallel: they meet farther than PARALLEL_MAX_DIAGONALS
 * image diagonals from the centre (cu, cv), or not at all. */
static int lines_parallel(const double a[3], const double b[3], double cu, double cv, double diag)
{
    double u, v;
    if (!rectcal_geom_meet(&u, &v, a, b))
        return 1;
    return !(hypot(u - cu, v - cv) <= PARALLEL_MAX_DIAGONALS * diag);
}

/* The shape of each view on the raw points: sides that are lines, meet
 * their neighbours, are not parallel to their opposites, and run from
 * their first vertex to their second around a convex quadrilateral. */
static rectcal_status_t check_views(const rectcal_view_t *views, int n_views, int width,
                                    int height, int *bad_view, int *bad_side)
{
    double cu = 0.5 * (width - 1), cv = 0.5 * (height - 1), diag = hypot(width, height);
    int i, s;
    for (i = 0; i < n_views; i++) {
        rectcal_line_fit_t fit[4];
        double q[4][2], o0 = 0.0;
        *bad_view = i;
        for (s = 0; s < 4; s++) {
            *bad_side = s;
            if (rectcal_geom_fit_line(&fit[s], views[i].pts[s], views[i].n[s]) != RECTCAL_OK)
                return RECTCAL_ERR_COLLINEAR;
        }
        for (s = 0; s < 4; s++) {
            *bad_side = (s + 1) & 3;
            if (lines_parallel(fit[s].line, fit[(s + 1) & 3].line, cu, cv, diag))
                return RECTCAL_ERR_COLLINEAR;
        }
        for (s = 0; s < 2; s++) {
            *bad_side = s;
            if (lines_parallel(fit[s].line, fit[s + 2].line, cu, cv, diag))
                return RECTCAL_ERR_PARALLEL_SIDES;
        }
        for (s = 0; s < 4; s++) {
            *bad_side = s;
            if (!rectcal_geom_meet(&q[s][0], &q[s][1], fit[s].line, fit[(s + 3) & 3].line))
                return RECTCAL_ERR_COLLINEAR;
        }
        for (s = 0; s < 4; s++) {
            double o = rectcal_geom_orient(q[s], q[(s + 1) & 3], q[(s + 2) & 3]);
            const double *p0 = views[i].pts[s];
            double d0 = hypot(p0[0] - q[s][0], p0[1] - q[s][1]);
            double d1 = hypot(p0[0] - q[(s + 1) & 3][0], p0[1] - q[(s + 1) & 3][1]);
            *bad_side = s;
            if (s == 0)
                o0 = o;
            if (!(o * o0 > 0.0))
                return RECTCAL_ERR_DEGENERATE_QUAD;
            /* The side's first point belongs to its first vertex. */
            if (!(d0 < d1))
                return RECTCAL_ERR_DEGENERATE_QUAD;
        }
    }
    *bad_view = *bad_side = -1;
    return RECTCAL_OK;
}

/* ---- the alternation ---------------------------------------------------- */

static void lprob_of(rectcal_lprob_t *pb, const rectcal_calib_t *c)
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

static double aspect_of(double C)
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

static void report_round(rectcal_calib_t *c, const cand_t *cd, int ci, int round, double change,
                         int nm_evals, rectcal_nm_stop_t nm_stop)
{
    const rectcal_calib_params_t *p = c->prm;
    rectcal_round_t r;
    double rms;
    if (!p->on_round)
        return;
    memset(&r, 0, sizeof(r));
    r.round = round;
    r.cam = cam_of(&cd->sol);
    r.dist = dist_of(cd->k, p->n_radial);
    r.aspect = aspect_of(cd->sol.C);
    r.change = change;
    r.cost = residuals(c, &rms, &r.cam, &r.dist);
    r.candidate = ci;
    r.nm_evals = nm_evals;
    r.nm_stop = nm_stop;
    p->on_round(&r, p->on_round_ctx);
}

static void fail_cand(cand_t *cd, rectcal_status_t st, int bv, int bs)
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

static rectcal_status_t straight_start(rectcal_calib_t *c, double *k, rectcal_camera_t *cam0,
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
static void start_k_for(double *k_out, const double *k0, const rectcal_camera_t *cam0,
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
 * determine f to 1% (fallback_accepted). The paper's method alone keeps
 * the error.
 */

/* Remembers cd's current state when its straightness cost is the least
 * so far (method refined). */
static void keep_best(rectcal_calib_t *c, cand_t *cd)
{
    rectcal_camera_t cam = cam_of(&cd->sol);
    rectcal_distortion_t dist = dist_of(cd->k, c->prm->n_radial);
    double rms, cost = residuals(c, &rms, &cam, &dist);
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
static void alternate(rectcal_calib_t *c, cand_t *cd, int ci)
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
    lprob_of(&pb, c);
    cd->has_best = 0;
    if (p->method == RECTCAL_METHOD_REFINED)
        keep_best(c, cd);

    for (t = 1;; t++) {
        rectcal_camera_t cam = cam_of(&cd->sol);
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
            fail_cand(cd, st, -1, -1);
            fall_back(cd);
            return;
        }
        dist = dist_of(knew, nk);
        st = estimate_vertices(c, &cam, &dist, &bv, &bs);
        if (st == RECTCAL_OK)
            st = rectcal_lsolve_track(&next, &bv, &bs, &pb, &cd->sol, c->lwork, c->lwork_size);
        if (st != RECTCAL_OK) {
            fail_cand(cd, st, bv, bs);
            fall_back(cd);
            return;
        }
        change = change55(&cd->sol, cd->k, &next, knew, nk, p->stop_D);
        cd->sol = next;
        for (i = 0; i < nk; i++)
            cd->k[i] = knew[i];
        cd->rounds = t;
        report_round(c, cd, ci, t, change, rep.evals, rep.stop);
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
            fail_cand(cd, RECTCAL_ERR_NOT_CONVERGED, -1, -1);
            fall_back(cd);
            return;
        }
    }
}

/* ---- the result --------------------------------------------------------- */

static void fail_result(rectcal_result_t *r, rectcal_status_t st, int bad_view, int bad_side)
{
    memset(r, 0, sizeof(*r));
    r->status = st;
    r->bad_view = bad_view;
    r->bad_side = bad_side;
}

/*
 * Preference when one candidate has to stand first. METHOD.md §5: the
 * principal point inside the image, then nearest its centre. Before that
 * (our addition) the fit: a candidate whose sides stay significantly less
 * straight than the best candidate's, with distortion estimated for each,
 * explains the data worse. "Significantly": its residual sum of squares
 * exceeds the best's by more than ten standard deviations of a chi-square
 * with the residuals' degrees of freedom (relative sd sqrt(2 / dof)), plus
 * (1e-3 px)^2 per point so that noise-free rounding never decides.
 * The ambiguity is still reported; this only orders the candidates.
 */
static double pick_score(const cand_t *cd, double best_rms, double n_points, double dof,
                         int width, int height)
{
    double du = cd->sol.u0 - 0.5 * (width - 1), dv = cd->sol.v0 - 0.5 * (height - 1);
    double rss = cd->rms_px * cd->rms_px * n_points, best = best_rms * best_rms * n_points;
    int inside = cd->sol.u0 >= 0.0 && cd->sol.u0 <= width - 1 && cd->sol.v0 >= 0.0 &&
                 cd->sol.v0 <= height - 1;
    int worse = dof > 0.0 && rss > best * (1.0 + 10.0 * sqrt(2.0 / dof)) + 1e-6 * n_points;
    return (worse ? 2e30 : 0.0) + (inside ? 0.0 : 1e30) + hypot(du, dv);
}

static int all_finite(const rectcal_result_t *r)
{
    /* The struct is doubles, ints and enums: check every double field we
     * wrote through a flat walk of the numeric members. */
    const double *d[] = {&r->cam.fx, &r->cam.fy, &r->cam.u0, &r->cam.v0, &r->lambda,
                         &r->dist.k[0], &r->dist.k[1], &r->aspect, &r->C, &r->rms_px,
                         &r->noise_px, &r->condition};
    size_t i;
    int v, s;
    for (i = 0; i < sizeof(d) / sizeof(d[0]); i++)
        if (!isfinite(*d[i]))
            return 0;
    for (v = 0; v < r->n_views; v++) {
        const rectcal_view_result_t *vr = &r->views[v];
        if (!isfinite(vr->rms_px) || !isfinite(vr->tilt_deg))
            return 0;
        for (s = 0; s < 4; s++)
            if (!isfinite(vr->vertices[s][0]) || !isfinite(vr->vertices[s][1]))
                return 0;
        for (s = 0; s < 9; s++)
            if (!isfinite(vr->pose.R_cam_rect[s]))
                return 0;
        for (s = 0; s < 3; s++)
            if (!isfinite(vr->pose.T_cam_rect[s]))
                return 0;
    }
    for (v = 0; v < r->n_candidates; v++) {
        const rectcal_candidate_t *cd = &r->candidates[v];
        if (!isfinite(cd->cam.fx) || !isfinite(cd->cam.fy) || !isfinite(cd->cam.u0) ||
            !isfinite(cd->cam.v0) || !isfinite(cd->dist.k[0]) || !isfinite(cd->dist.k[1]) ||
            !isfinite(cd->lambda) || !isfinite(cd->aspect) || !isfinite(cd->rms_px))
            return 0;
    }
    return 1;
}

/* Per-view results of the chosen candidate: vertices with its final
 * intrinsics and k (relabelled views in their new order), carried back to
 * the distorted image, pose, residuals. */
static void fill_views(rectcal_calib_t *c, rectcal_result_t *r, const cand_t *cd)
{
    rectcal_camera_t cam = cam_of(&cd->sol);
    rectcal_distortion_t dist = dist_of(cd->k, c->prm->n_radial);
    double mu = aspect_of(cd->sol.C), rms, sum_d2 = 0.0;
    int bv, bs, i, s, have_vertices;

    have_vertices = estimate_vertices(c, &cam, &dist, &bv, &bs) == RECTCAL_OK;
    residuals(c, &rms, &cam, &dist);
    r->rms_px = rms;
    r->n_views = c->n_views;
    for (i = 0; i < c->n_views; i++) {
        rectcal_view_result_t *vr = &r->views[i];
        double q[4][2];
        int rot = (cd->sol.mask >> i) & 1u;
        vr->relabelled = rot;
        vr->rms_px = c->view_rms[i];
        sum_d2 += c->view_rms[i] * c->view_rms[i] *
                  (c->views[i].n[0] + c->views[i].n[1] + c->views[i].n[2] + c->views[i].n[3]);
        if (!have_vertices)
            continue;
        for (s = 0; s < 4; s++) {
            q[s][0] = c->quad[i][(s + rot) & 3][0];
            q[s][1] = c->quad[i][(s + rot) & 3][1];
            /* Back to the distorted image; a vertex the inverse cannot
             * reach (outside the model's monotonic domain) stays ideal. */
            if (rectcal_distort(&vr->vertices[s][0], &vr->vertices[s][1], &cam, &dist, q[s][0],
                                q[s][1], RECTCAL_INVERSE_NEWTON) != RECTCAL_OK) {
                vr->vertices[s][0] = q[s][0];
                vr->vertices[s][1] = q[s][1];
            }
        }
        vr->has_pose = rectcal_pose_from_quad(&vr->pose, &vr->tilt_deg, (const double(*)[2])q,
                                              &cam, mu) == RECTCAL_OK;
        if (!vr->has_pose) {
            memset(&vr->pose, 0, sizeof(vr->pose));
            vr->tilt_deg = 0.0;
        }
    }
    /* Noise level from the residuals: each side's line takes 2 degrees of
     * freedom (the intrinsics' few are negligible beside them). */
    {
        double dof = c->n_points - 8.0 * c->n_views;
        r->noise_px = dof > 0.0 ? sqrt(sum_d2 / dof) : 0.0;
    }
}

static void fill_candidate(rectcal_candidate_t *out, const cand_t *cd, int n_radial)
{
    memset(out, 0, sizeof(*out));
    out->cam = cam_of(&cd->sol);
    out->dist = dist_of(cd->k, n_radial);
    out->lambda = sqrt(cd->sol.Lam);
    out->aspect = aspect_of(cd->sol.C);
    out->rms_px = cd->rms_px;
    out->relabelled = cd->sol.mask;
}

/* The result (status RECTCAL_OK) of one candidate of the paper's method. */
static void fill_from_candidate(rectcal_calib_t *c, rectcal_result_t *result, const cand_t *cd)
{
    const rectcal_calib_params_t *p = c->prm;
    memset(result, 0, sizeof(*result));
    result->status = RECTCAL_OK;
    result->bad_view = result->bad_side = -1;
    result->method = RECTCAL_METHOD_PAPER; /* the refinement says REFINED once it has run */
    result->cam = cam_of(&cd->sol);
    result->lambda = sqrt(cd->sol.Lam);
    result->lambda_estimated = !p->pixel_ratio_known;
    result->dist = dist_of(cd->k, p->n_radial);
    result->C = cd->sol.C;
    result->aspect = aspect_of(cd->sol.C);
    result->iterations = cd->rounds;
    result->stop_reason = cd->stop;
    result->refine_iterations = 0;
    fill_views(c, result, cd);
}

/*
 * Before the refinement: each view's labelling checked against the
 * rectangle model. The paper's method decides a view's labelling from the
 * sign of its C alone (METHOD.md §5), which a view that constrains C
 * weakly can get wrong; started in the wrong labelling (the rectangle
 * turned by one vertex: aspect 1/mu where mu was seen), the refinement
 * would start metres from the data (tens of pixels) and could end in a
 * false minimum. So the view's pose is fitted in both labellings with the
 * paper's calibration held (rectcal_refine_view_pose, from the vertices
 * c->quad that fill_views estimated with it) and the labelling that fits
 * significantly better is the one refined (LABEL_LOG_LR; a wrong labelling
 * of a rectangle far from square misses by pixels). For a square (mu = 1)
 * both fit alike and the labels stay as the paper's method left them:
 * relabelled by the noise, a square's views would disagree slightly
 * about its aspect, which can pull a weak set's f by percents.
 */
static unsigned relabel_mask(const rectcal_result_t *r)
{
    unsigned m = 0;
    int i;
    for (i = 0; i < r->n_views; i++)
        if (r->views[i].relabelled)
            m |= 1u << i;
    return m;
}

/* refitted: result is a refined fit (refine_relabel), and the view's
 * current labelling is fitted from its refined pose as well as from the
 * vertices, the better kept: from the vertices alone (the paper's
 * calibration's) it can land in a worse minimum than the fit's own pose
 * and lose to the other labelling unfairly. */
static void check_labels(rectcal_calib_t *c, rectcal_result_t *result, int refitted)
{
    int i, rot, s;
    for (i = 0; i < c->n_views; i++) {
        rectcal_view_result_t *vr = &result->views[i], tv[2], tf;
        double cost[2] = {HUGE_VAL, HUGE_VAL}, n, s2, cf;
        int cur = vr->relabelled & 1, take;
        for (rot = 0; rot < 2; rot++) {
            rectcal_pose_t pose;
            double q[4][2], tilt;
            for (s = 0; s < 4; s++) {
                q[s][0] = c->quad[i][(s + rot) & 3][0];
                q[s][1] = c->quad[i][(s + rot) & 3][1];
            }
            if (rectcal_pose_from_quad(&pose, &tilt, (const double(*)[2])q, &result->cam,
                                       result->aspect) != RECTCAL_OK ||
                rectcal_refine_view_pose(&tv[rot], &cost[rot], &c->views[i], rot, &pose, result,
                                         c->prm, c->rwork, c->rwork_size) != RECTCAL_OK)
                cost[rot] = HUGE_VAL;
        }
        if (refitted && vr->has_pose &&
            rectcal_refine_view_pose(&tf, &cf, &c->views[i], cur, &vr->pose, result, c->prm,
                                     c->rwork, c->rwork_size) == RECTCAL_OK &&
            cf < cost[cur]) {
            cost[cur] = cf;
            tv[cur] = tf;
        }
        /* The other labelling only when it fits significantly better (a
         * log likelihood ratio above LABEL_LOG_LR, the noise from its own
         * fit); a near-square fits both alike and keeps its labels. */
        n = c->views[i].n[0] + c->views[i].n[1] + c->views[i].n[2] + c->views[i].n[3];
        s2 = cost[1 - cur] < HUGE_VAL ? cost[1 - cur] / (n > 7.0 ? n - 6.0 : 1.0) : 0.0;
        take = -1;
        if (!vr->has_pose || !(cost[cur] < HUGE_VAL))
            take = cost[1 - cur] < cost[cur] ? 1 - cur : (cost[cur] < HUGE_VAL ? cur : -1);
        else if (cost[1 - cur] < cost[cur] - 2.0 * LABEL_LOG_LR * s2 - 1e-6 * n)
            take = 1 - cur;
        if (take >= 0 && (take != cur || !vr->has_pose)) {
            vr->relabelled = tv[take].relabelled;
            vr->pose = tv[take].pose;
            vr->has_pose = 1;
            vr->tilt_deg = tv[take].tilt_deg;
            memcpy(vr->vertices, tv[take].vertices, sizeof(vr->vertices));
        }
    }
}

/*
 * The labelling check (label_and_refine; refine_relabel after the
 * caller's), then the refinement (rectcal_refine_run, forced), then,
 * where a view misfits (its rms LABEL_MISFIT times the fit's
 * robust noise scale, and LABEL_MISFIT_PX), the labelling check again
 * under the refined calibration (each view's current labelling fitted
 * from its refined pose too) and, when it turns a view, the refinement
 * again from there; a second fit that does not refine is
 * RECTCAL_ERR_NO_SOLUTION (the first fit's calibration does not go with
 * the new labels). Last, p's refusal of an underdetermined fit
 * (rectcal_refine_refuse), so that a fit the relabelling makes
 * determined is not refused for the labelling it started from. check_labels before the refinement judges
 * each view under the paper's calibration, and that can be wrong in the
 * way the labels are: a rectangle near square (udacity-lane-camcal's
 * board cut to 6 x 5 squares, test_refine_real's
 * every_sub_rectangle_of_the_board_misses_alike) comes out of the paper's
 * method named from B (aspect 0.83 for 1.2: the same rectangle), the
 * views that agree relabelled, and four nearly frontal views, joined,
 * left in their own labelling; refined,
 * those four fit at 3-30 px where the others fit at 0.3, the automatic
 * robust stage down-weights them as outliers, and without this check the
 * calibration is reported (ok, with warnings). Under the refined
 * calibration their other labelling fits at the noise. Elsewhere (every
 * view within LABEL_MISFIT of the noise, or the check turning none) the
 * result is the single refinement's, to the bit.
 */
static rectcal_status_t refine_relabel(rectcal_calib_t *c, rectcal_result_t *result, int width,
                                       int height, const rectcal_calib_params_t *p)
{
    rectcal_calib_params_t forced = *p;
    rectcal_status_t st;
    unsigned before;
    int i, misfit = 0;
    /* forced until the last fit, so that a fit made determined by the
     * relabelling is not refused before it (p's refusal at the end, to
     * the bit as rectcal_refine_run under p would give it) */
    forced.force = 1;
    st = rectcal_refine_run(result, c->views, c->n_views, width, height, &forced, c->rwork,
                            c->rwork_size);
    if (st != RECTCAL_OK || result->method != RECTCAL_METHOD_REFINED)
        return st;
    for (i = 0; i < result->n_views; i++)
        misfit |= result->views[i].rms_px > LABEL_MISFIT * result->robust_noise_px &&
                  result->views[i].rms_px > LABEL_MISFIT_PX;
    if (misfit) {
        before = relabel_mask(result);
        check_labels(c, result, 1);
        if (relabel_mask(result) != before) {
            /* rectcal_refine_run marks REFINED only when it refines; a
             * second fit that could not would leave the first fit's
             * calibration beside the new labels: no calibration then */
            result->method = RECTCAL_METHOD_PAPER;
            st = rectcal_refine_run(result, c->views, c->n_views, width, height, &forced,
                                    c->rwork, c->rwork_size);
            if (st != RECTCAL_OK)
                return st;
            if (result->method != RECTCAL_METHOD_REFINED)
                return RECTCAL_ERR_NO_SOLUTION;
        }
    }
    if (!p->force && (result->warnings & (1u << RECTCAL_WARN_FORCED))) {
        rectcal_refine_refuse(result);
        return RECTCAL_ERR_UNDERDETERMINED;
    }
    return RECTCAL_OK;
}

static rectcal_status_t label_and_refine(rectcal_calib_t *c, rectcal_result_t *result, int width,
                                         int height, const rectcal_calib_params_t *p)
{
    check_labels(c, result, 0);
    return refine_relabel(c, result, width, height, p);
}

/*
 * A refinement started from a failed alternation (RECTCAL_STOP_FALLBACK)
 * is a calibration only when it converged and pins f down to
 * weak_rel_sigma (1%): the paper's failure already says the views are
 * weak, and from such a start a refinement that stops at its iteration
 * cap, or one whose f is uncertain by percents, has found no more than the
 * alternation did (udacity-lane-camcal's two views with the Huber loss:
 * converged, sigma(f)/f 3%, the principal point 96 px off at a sigma of
 * 19 px, k2 = 4.5 +- 1.7). Nor when its principal point left the image
 * (pp_inside_image, as for every candidate): four views with 3% of their
 * points thrown 5-20 px (slow_refine, 1 trial in 200) fail the paper's
 * method, and the robust refinement from its best round converges to f
 * 1499 px (truth 700) with v0 at -153, confidently.
 */
static int fallback_accepted(const rectcal_result_t *r, const rectcal_calib_params_t *p, int width,
                             int height)
{
    if (p->pp_inside_image && !p->fix_principal_point &&
        !(r->cam.u0 >= 0.0 && r->cam.u0 <= width - 1 && r->cam.v0 >= 0.0 &&
          r->cam.v0 <= height - 1))
        return 0;
    return r->method == RECTCAL_METHOD_REFINED && r->refine_stop == RECTCAL_REFINE_STOP_CONVERGED &&
           r->rel_sigma[RECTCAL_PARAM_FX] <= p->weak_rel_sigma;
}

/*
 * RECTCAL_METHOD_REFINED: the joint refinement of the preferred candidate
 * into result. With several candidates (the two-view ambiguity, METHOD.md
 * §5) each is refined first, and those the data reject are ruled out:
 * their refined residual sum of squares exceeds the best one's by more
 * than 2 REJECT_LOG_LR noise variances (the noise estimated from the
 * best fit), i.e. the likelihood ratio of the two under Gaussian noise is
 * above e^REJECT_LOG_LR, plus (1e-3 px)^2 per point so that noise-free
 * rounding never decides. Both candidates are fitted to the same points,
 * so their difference does not carry the noise's own chi-square spread
 * (the straightness rule of pick_score must allow for it). The maximum-
 * likelihood fit of every parameter tells the labellings apart where the
 * straightness alone could only order them; so is one whose refined
 * principal point left the image (pp_inside_image). result->rejected_candidates counts them. When
 * one remains the result is it (RECTCAL_OK, or UNDERDETERMINED); when
 * several do, RECTCAL_AMBIGUOUS with each refined candidate (the
 * underdetermination test is then left to the caller's pick).
 */
static rectcal_status_t refine_candidates(rectcal_calib_t *c, rectcal_result_t *result,
                                          cand_t *cands, int nsol, int width, int height)
{
    const rectcal_calib_params_t *p = c->prm;
    rectcal_calib_params_t forced = *p;
    rectcal_candidate_t ref[RECTCAL_LSOLVE_MAX_SOLS];
    double ss[RECTCAL_LSOLVE_MAX_SOLS], best_ss = HUGE_VAL, dof = 0.0;
    int refined[RECTCAL_LSOLVE_MAX_SOLS], i, j, nalive = 0, first = -1, rejected = 0;
    int last = -1; /* the candidate whose refinement result still holds */
    rectcal_status_t st;

    forced.force = 1;
    for (i = 0; i < nsol; i++)
        nalive += cands[i].alive;
    if (nalive > 1) {
        /* Last to first, so that result is left holding the lowest alive
         * candidate's refinement, which is usually the one chosen below
         * (the order decides nothing else: ties in ss keep the same
         * best_ss, and dof is every candidate's). */
        for (i = nsol - 1; i >= 0; i--) {
            refined[i] = 0;
            if (!cands[i].alive)
                continue;
            fill_from_candidate(c, result, &cands[i]);
            st = label_and_refine(c, result, width, height, &forced);
            if (st != RECTCAL_OK)
                return st;
            last = i;
            memset(&ref[i], 0, sizeof(ref[i]));
            ref[i].cam = result->cam;
            ref[i].dist = result->dist;
            ref[i].lambda = result->lambda;
            ref[i].aspect = result->aspect;
            ref[i].rms_px = result->rms_px;
            ref[i].relabelled = relabel_mask(result);
            refined[i] = result->method == RECTCAL_METHOD_REFINED;
            if (cands[i].stop == RECTCAL_STOP_FALLBACK && !fallback_accepted(result, p, width, height)) {
                cands[i].alive = 0; /* a failed alternation is only a start */
                nalive--;
                continue;
            }
            ss[i] = result->rms_px * result->rms_px * c->n_points;
            if (refined[i] && ss[i] < best_ss) {
                best_ss = ss[i];
                dof = c->n_points - result->n_params;
            }
        }
        /* Two candidates refined to one minimum are one (the labelling check
         * can turn a candidate's view into the other's labelling; and every
         * view relabelled is the same problem with the aspect inverted: the
         * rectangle named from B instead of A). */
        for (i = 0; i < nsol; i++)
            for (j = 0; j < i; j++)
                if (cands[i].alive && cands[j].alive && refined[i] && refined[j] &&
                    fabs(ref[i].cam.fx - ref[j].cam.fx) <= 1e-6 * ref[j].cam.fx &&
                    hypot(ref[i].cam.u0 - ref[j].cam.u0, ref[i].cam.v0 - ref[j].cam.v0) <=
                        1e-6 * ref[j].cam.fx &&
                    (fabs(ref[i].aspect - ref[j].aspect) <= 1e-6 * ref[j].aspect ||
                     fabs(ref[i].aspect * ref[j].aspect - 1.0) <= 1e-6)) {
                    cands[i].alive = 0;
                    nalive--;
                }
        /* As for the paper's candidates, a refined principal point outside
         * the image rules a candidate out (pp_inside_image). */
        for (i = 0; i < nsol; i++)
            if (cands[i].alive && refined[i] &&
                ((dof > 0.0 &&
                  ss[i] - best_ss > REJECT_LOG_LR * 2.0 * best_ss / dof + 1e-6 * c->n_points) ||
                 (p->pp_inside_image && !p->fix_principal_point &&
                  !(ref[i].cam.u0 >= 0.0 && ref[i].cam.u0 <= width - 1 && ref[i].cam.v0 >= 0.0 &&
                    ref[i].cam.v0 <= height - 1)))) {
                cands[i].alive = 0;
                rejected++;
                nalive--;
            }
    }
    for (i = 0; i < nsol && first < 0; i++)
        if (cands[i].alive)
            first = i;
    if (first < 0) {
        /* Every refined principal point left the image, or every candidate
         * was a failed alternation the refinement could not take up: the
         * first one's own error. */
        for (i = 0; i < nsol; i++)
            if (cands[i].stop == RECTCAL_STOP_FALLBACK && cands[i].status != RECTCAL_OK)
                return cands[i].status;
        return RECTCAL_ERR_NO_ROOT;
    }
    /* The chosen candidate's refinement is already in result when it was
     * the last refined above, under the same parameters: forced, which
     * differs from p only in what an underdetermined fit reports (the
     * warning RECTCAL_WARN_FORCED, which p's own run would turn into
     * RECTCAL_ERR_UNDERDETERMINED: then it is run again under p). The
     * labelling check and the refinement are deterministic, so the run
     * again would give this very result. */
    if (!(first == last &&
          (nalive > 1 || p->force || !(result->warnings & (1u << RECTCAL_WARN_FORCED))))) {
        fill_from_candidate(c, result, &cands[first]);
        st = label_and_refine(c, result, width, height, nalive > 1 ? &forced : p);
        if (st != RECTCAL_OK)
            return st;
    }
    if (cands[first].stop == RECTCAL_STOP_FALLBACK) {
        if (!fallback_accepted(result, p, width, height))
            return cands[first].status; /* the paper's error stands */
        result->warnings |= 1u << RECTCAL_WARN_PAPER_FALLBACK;
    }
    result->rejected_candidates = rejected;
    if (nalive > 1) {
        result->status = RECTCAL_AMBIGUOUS;
        for (i = 0; i < nsol; i++)
            if (cands[i].alive)
                result->candidates[result->n_candidates++] = ref[i];
    }
    return result->status;
}

/* Whether round 0 starts from the distortion-first k (rectcal_start_t):
 * only when some radial term is free to estimate. */
static int start_straight(const rectcal_calib_params_t *p)
{
    rectcal_start_t s = p->start;
    int i, nfree = 0;
    if (s == RECTCAL_START_AUTO)
        s = p->method == RECTCAL_METHOD_REFINED ? RECTCAL_START_STRAIGHT : RECTCAL_START_ZERO;
    for (i = 0; i < p->n_radial; i++)
        if (!(p->fix_k & (1u << i)))
            nfree++;
    return s == RECTCAL_START_STRAIGHT && nfree > 0;
}

/* The paper's method on views (then, with RECTCAL_METHOD_REFINED, the
 * refinement): rectcal_calib_solve without the joining of views below. */
static rectcal_status_t solve_views(rectcal_calib_t *calib, rectcal_result_t *result,
                                    const rectcal_view_t *views, int n_views, int width,
                                    int height, const rectcal_calib_params_t *p)
{
    rectcal_lsol_t sols[RECTCAL_LSOLVE_MAX_SOLS];
    cand_t cands[RECTCAL_LSOLVE_MAX_SOLS];
    rectcal_lprob_t pb;
    rectcal_status_t st;
    int bv = -1, bs = -1, nsol = 0, i, j, nalive, best, straight;
    double k0[RECTCAL_MAX_RADIAL] = {0.0};
    rectcal_camera_t cam0 = {1.0, 1.0, 0.0, 0.0};

    if (!result)
        return RECTCAL_ERR_ARGUMENT;
    if (!calib || calib->magic != CALIB_MAGIC || (!views && n_views > 0) || width <= 0 ||
        height <= 0) {
        fail_result(result, RECTCAL_ERR_ARGUMENT, -1, -1);
        return RECTCAL_ERR_ARGUMENT;
    }
    st = check_params(p);
    if (st != RECTCAL_OK) {
        fail_result(result, st, -1, -1);
        return st;
    }
    if (n_views > calib->max_views) {
        fail_result(result, RECTCAL_ERR_CAPACITY, -1, -1);
        return RECTCAL_ERR_CAPACITY;
    }

    calib->views = views;
    calib->n_views = n_views;
    calib->prm = p;
    lprob_of(&pb, calib);
    if (n_views < 1 || n_views < rectcal_lsolve_min_views(&pb)) {
        fail_result(result, RECTCAL_ERR_TOO_FEW_VIEWS, -1, -1);
        return RECTCAL_ERR_TOO_FEW_VIEWS;
    }
    st = check_points(calib, views, n_views, &bv, &bs);
    if (st == RECTCAL_OK)
        st = check_views(views, n_views, width, height, &bv, &bs);
    if (st != RECTCAL_OK) {
        fail_result(result, st, bv, bs);
        return st;
    }
    calib->n_points = 0.0;
    for (i = 0; i < n_views; i++)
        calib->n_points += views[i].n[0] + views[i].n[1] + views[i].n[2] + views[i].n[3];

    /* Round 0: the full search on the vertices of the raw points (k = 0,
     * the paper's), or of the points corrected with the distortion-first
     * k (straight_start). */
    straight = start_straight(p);
    if (straight) {
        st = straight_start(calib, k0, &cam0, width, height);
        if (st == RECTCAL_OK) {
            rectcal_distortion_t d0 = dist_of(k0, p->n_radial);
            st = estimate_vertices(calib, &cam0, &d0, &bv, &bs);
        }
    } else {
        rectcal_camera_t ident = {1.0, 1.0, 0.0, 0.0};
        rectcal_distortion_t none = dist_of(NULL, 0);
        st = estimate_vertices(calib, &ident, &none, &bv, &bs);
    }
    if (st == RECTCAL_OK)
        st = rectcal_lsolve_search(sols, &nsol, &bv, &bs, &pb, calib->lwork, calib->lwork_size);
    if (st != RECTCAL_OK) {
        fail_result(result, st, bv, bs);
        return st;
    }

    for (i = 0; i < nsol; i++) {
        memset(&cands[i], 0, sizeof(cands[i]));
        cands[i].sol = sols[i];
        cands[i].alive = 1;
        if (straight)
            start_k_for(cands[i].k, k0, &cam0, &sols[i], p);
        report_round(calib, &cands[i], i, 0, 0.0, 0, RECTCAL_NM_STOP_XTOL);
        alternate(calib, &cands[i], i);
        if (cands[i].alive && p->pp_inside_image && !p->fix_principal_point &&
            !(cands[i].sol.u0 >= 0.0 && cands[i].sol.u0 <= width - 1 && cands[i].sol.v0 >= 0.0 &&
              cands[i].sol.v0 <= height - 1))
            fail_cand(&cands[i], RECTCAL_ERR_NO_ROOT, -1, -1);
        if (cands[i].alive) {
            rectcal_camera_t cam = cam_of(&cands[i].sol);
            rectcal_distortion_t dist = dist_of(cands[i].k, p->n_radial);
            /* A k that folds a side's points onto one point is outside the
             * model's invertible domain: no calibration. */
            if (!isfinite(residuals(calib, &cands[i].rms_px, &cam, &dist)))
                fail_cand(&cands[i], RECTCAL_ERR_DISTORTION_DOMAIN, -1, -1);
        }
    }
    /* One candidate per distinct calibration. */
    for (i = 0; i < nsol; i++)
        for (j = 0; j < i; j++)
            if (cands[i].alive && cands[j].alive &&
                fabs(cands[i].sol.C - cands[j].sol.C) <= SAME_CANDIDATE_TOL &&
                hypot(cands[i].sol.u0 - cands[j].sol.u0, cands[i].sol.v0 - cands[j].sol.v0) <=
                    SAME_CANDIDATE_TOL * cands[j].sol.f &&
                fabs(cands[i].sol.f - cands[j].sol.f) <= SAME_CANDIDATE_TOL * cands[j].sol.f)
                cands[i].alive = 0;

    nalive = 0;
    best = -1;
    {
        double best_rms = HUGE_VAL, dof = calib->n_points - 8.0 * n_views, score[RECTCAL_LSOLVE_MAX_SOLS];
        for (i = 0; i < nsol; i++)
            if (cands[i].alive && cands[i].rms_px < best_rms)
                best_rms = cands[i].rms_px;
        for (i = 0; i < nsol; i++)
            if (cands[i].alive) {
                nalive++;
                score[i] = pick_score(&cands[i], best_rms, calib->n_points, dof, width, height);
                if (best < 0 || score[i] < score[best])
                    best = i;
            }
        /* Order the candidates by preference (insertion sort of at most 4). */
        for (i = 1; i < nsol; i++)
            for (j = i; j > 0 && cands[j].alive &&
                        (!cands[j - 1].alive || score[j] < score[j - 1]);
                 j--) {
                cand_t tc = cands[j];
                double ts = score[j];
                cands[j] = cands[j - 1];
                cands[j - 1] = tc;
                score[j] = score[j - 1];
                score[j - 1] = ts;
            }
        best = 0;
    }
    if (nalive == 0) {
        fail_result(result, cands[0].status, cands[0].bad_view, cands[0].bad_side);
        return cands[0].status;
    }

    if (p->method == RECTCAL_METHOD_REFINED) {
        /* The joint refinement (refine.h) from the paper's result. */
        st = refine_candidates(calib, result, cands, nsol, width, height);
        if (st != RECTCAL_OK && st != RECTCAL_AMBIGUOUS) {
            if (st != RECTCAL_ERR_UNDERDETERMINED)
                fail_result(result, st, -1, -1);
            return st;
        }
    } else {
        fill_from_candidate(calib, result, &cands[best]);
        result->status = nalive > 1 ? RECTCAL_AMBIGUOUS : RECTCAL_OK;
        if (nalive > 1)
            for (i = 0; i < nsol; i++) /* every candidate, the preferred one first */
                if (cands[i].alive)
                    fill_candidate(&result->candidates[result->n_candidates++], &cands[i],
                                   p->n_radial);
    }
    if (!all_finite(result)) {
        fail_result(result, RECTCAL_ERR_NOT_CONVERGED, -1, -1);
        return RECTCAL_ERR_NOT_CONVERGED;
    }
    return result->status;
}

rectcal_status_t rectcal_calib_check_view(rectcal_calib_t *calib, rectcal_view_result_t *out,
                                          const rectcal_view_t *view,
                                          const rectcal_result_t *calibration, int width,
                                          int height, const rectcal_calib_params_t *params)
{
    rectcal_calib_params_t defaults = rectcal_calib_params_default();
    const rectcal_calib_params_t *p = params ? params : &defaults;
    const rectcal_result_t *cal = calibration;
    rectcal_view_result_t best, vr;
    double best_cost = HUGE_VAL, cost;
    int bv = -1, bs = -1, rot, s;
    rectcal_status_t st;

    if (!calib || calib->magic != CALIB_MAGIC || !out || !view || !cal || width <= 0 ||
        height <= 0 || cal->status != RECTCAL_OK || !(cal->cam.fx > 0.0) ||
        !(cal->cam.fy > 0.0) || !(cal->aspect > 0.0))
        return RECTCAL_ERR_ARGUMENT;
    st = check_params(p);
    if (st == RECTCAL_OK)
        st = check_points(calib, view, 1, &bv, &bs);
    if (st == RECTCAL_OK)
        st = check_views(view, 1, width, height, &bv, &bs);
    if (st != RECTCAL_OK)
        return st;
    calib->views = view;
    calib->n_views = 1;
    calib->prm = p;
    st = estimate_vertices(calib, &cal->cam, &cal->dist, &bv, &bs);
    if (st != RECTCAL_OK)
        return st;
    /* Both labellings (a shift by one vertex is another rectangle unless
     * the aspect is 1); the better fit is the view's. */
    for (rot = 0; rot < 2; rot++) {
        rectcal_pose_t pose;
        double q[4][2], tilt;
        for (s = 0; s < 4; s++) {
            q[s][0] = calib->quad[0][(s + rot) & 3][0];
            q[s][1] = calib->quad[0][(s + rot) & 3][1];
        }
        if (rectcal_pose_from_quad(&pose, &tilt, (const double(*)[2])q, &cal->cam,
                                   cal->aspect) != RECTCAL_OK)
            continue;
        if (rectcal_refine_view_pose(&vr, &cost, view, rot, &pose, cal, p, calib->rwork,
                                     calib->rwork_size) == RECTCAL_OK &&
            cost < best_cost) {
            best_cost = cost;
            best = vr;
        }
    }
    if (best_cost == HUGE_VAL)
        return RECTCAL_ERR_DEGENERATE_QUAD;
    *out = best;
    return RECTCAL_OK;
}

/* ---- views the paper's method cannot use ------------------------------------------ */

/*
 * How strongly a view shows perspective: for each pair of opposite sides
 * (lines fitted to the raw points), diag / max(d, diag) with d the
 * distance of their vanishing point from the image centre (0 at
 * infinity); 0 for a fronto-parallel view, up to 2.
 */
static double perspective_strength(const rectcal_view_t *v, int width, int height)
{
    double cu = 0.5 * (width - 1), cv = 0.5 * (height - 1), diag = hypot(width, height), sum = 0.0;
    rectcal_line_fit_t fit[4];
    int s;
    for (s = 0; s < 4; s++)
        if (rectcal_geom_fit_line(&fit[s], v->pts[s], v->n[s]) != RECTCAL_OK)
            return 0.0;
    for (s = 0; s < 2; s++) {
        double h[3], d;
        rectcal_geom_cross3(h, fit[s].line, fit[s + 2].line);
        if (!(fabs(h[2]) > 0.0))
            continue;
        d = hypot(h[0] / h[2] - cu, h[1] / h[2] - cv);
        sum += diag / (d > diag ? d : diag);
    }
    return sum;
}

static int joinable_error(rectcal_status_t st)
{
    return st == RECTCAL_ERR_PARALLEL_SIDES || st == RECTCAL_ERR_NO_ROOT ||
           st == RECTCAL_ERR_NO_SOLUTION || st == RECTCAL_ERR_NOT_CONVERGED ||
           st == RECTCAL_ERR_IDENTICAL_VIEWS;
}

/*
 * RECTCAL_METHOD_REFINED when the paper's method fails on all the views:
 * a view it cannot use (fronto-parallel: its vanishing points at
 * infinity; or one that breaks its linear solve, as a nearly frontal view
 * can without being refused) may still be a good view for the refinement,
 * which needs no vanishing point. So the paper's method is run again
 * without the view its error names (or, when it names none, without the
 * view of least perspective_strength), view by view, while at least its
 * minimum of views remains; once it succeeds (uniquely) on the rest, the
 * views left out get their poses from it (both labellings tried, as in
 * check_labels) and join the refinement of all. result->joined_views
 * names them. Returns RECTCAL_OK (or UNDERDETERMINED) with the joined
 * result, or RECTCAL_ERR_NO_SOLUTION when no such subset solves.
 */
static rectcal_status_t solve_joined(rectcal_calib_t *c, rectcal_result_t *result,
                                     const rectcal_view_t *views, int n_views, int width,
                                     int height, const rectcal_calib_params_t *p, int bad_view)
{
    rectcal_view_t sub[RECTCAL_MAX_VIEWS];
    int idx[RECTCAL_MAX_VIEWS], keep[RECTCAL_MAX_VIEWS], i, m, s, bv = -1, bs = -1;
    int min_views = !p->pixel_ratio_known ? 3 : (p->fix_principal_point ? 1 : 2);
    double strength[RECTCAL_MAX_VIEWS];
    rectcal_calib_params_t pp = *p;
    uint32_t joined = 0;
    rectcal_status_t st;

    pp.method = RECTCAL_METHOD_PAPER;
    if (pp.start == RECTCAL_START_AUTO) /* the refined method's start, kept */
        pp.start = RECTCAL_START_STRAIGHT;
    for (i = 0; i < n_views; i++) {
        keep[i] = i != bad_view;
        strength[i] = perspective_strength(&views[i], width, height);
    }
    for (;;) {
        for (i = m = 0; i < n_views; i++)
            if (keep[i]) {
                idx[m] = i;
                sub[m++] = views[i];
            }
        if (m < min_views)
            return RECTCAL_ERR_NO_SOLUTION;
        st = solve_views(c, result, sub, m, width, height, &pp);
        if (st == RECTCAL_OK)
            break;
        if (!joinable_error(st))
            return RECTCAL_ERR_NO_SOLUTION;
        if (result->bad_view >= 0 && result->bad_view < m) {
            keep[idx[result->bad_view]] = 0;
        } else {
            int w = -1;
            for (i = 0; i < m; i++)
                if (w < 0 || strength[idx[i]] < strength[idx[w]])
                    w = i;
            keep[idx[w]] = 0;
        }
    }
    /* Back to the input's order; the views left out have no pose yet. */
    for (i = n_views - 1, m--; i >= 0; i--) {
        if (m >= 0 && idx[m] == i) {
            result->views[i] = result->views[m--];
        } else {
            memset(&result->views[i], 0, sizeof(result->views[i]));
            joined |= 1u << i;
        }
    }
    result->n_views = n_views;
    c->views = views;
    c->n_views = n_views;
    c->prm = p;
    c->n_points = 0.0;
    for (i = 0; i < n_views; i++)
        for (s = 0; s < 4; s++)
            c->n_points += views[i].n[s];
    if (estimate_vertices(c, &result->cam, &result->dist, &bv, &bs) != RECTCAL_OK)
        return RECTCAL_ERR_NO_SOLUTION;
    check_labels(c, result, 0);
    for (i = 0; i < n_views; i++)
        if (!result->views[i].has_pose)
            return RECTCAL_ERR_NO_SOLUTION;
    st = refine_relabel(c, result, width, height, p);
    if (st != RECTCAL_OK)
        return st;
    if (result->method != RECTCAL_METHOD_REFINED)
        return RECTCAL_ERR_NO_SOLUTION; /* the joined views were never fitted */
    result->joined_views = joined;
    result->warnings |= 1u << RECTCAL_WARN_JOINED;
    return all_finite(result) ? RECTCAL_OK : RECTCAL_ERR_NO_SOLUTION;
}

/* ---- a view the others disagree with ---------------------------------------------- */

/*
 * The leave-one-view-out check (drop_view_ratio), after a refinement of 3
 * views or more that shows evidence of bad points: the automatic robust
 * stage found some (warning outliers; so not with --loss given, nor with
 * outlier_sigmas 0). A view the target test flags (target_not_flat: its
 * residuals smooth and systematic) is never the one dropped: a target
 * that is not a flat rectangle, or a lens beyond the model, is wrong in
 * every view, and dropping the view that shows it most only hides it
 * (test_refine's screen keystoned by 2%, four views: dropping the one the
 * others miss most, a flagged one, leaves three that fit at the noise
 * with f 3.6% off, and no warning). A view that is not flagged itself
 * can still bend the others' fit until one of them is (opencv-left's
 * left02 among three: left11 flagged): it is dropped when the others then
 * fit cleanly, every one unflagged. Elsewhere the check does not run, so
 * a clean calibration is untouched and costs nothing more.
 *
 * Each view j is left out in turn: the others are refined from the
 * optimum of all (rectcal_refine_leave_one_out: a few steps) under the
 * fit's loss (least squares when they are two: the robust stage does not
 * run on two views), and j's pose alone is fitted under their calibration
 * and loss. Its residual there over their noise (both as noise_px
 * measures: sqrt of the weighted squares),
 *     q_j = left_out_rms_px / left_out_noise_px,
 * is about 1 for a view that agrees with the others (its own noise, plus
 * the others' calibration error carried to its points, small beside it).
 * The view of largest q is dropped when
 *   the target test does not flag it in the fit of all,
 *   q >= drop_view_ratio (5),
 *   q >= DROP_SEPARATION (3) times every other view's q (it stands out
 *     alone; with three views, a pair of a bad view and a good one can
 *     have a calibration the other good view misses too),
 *   the others fit cleanly: their noise within DROP_CLEAN (2) times their
 *     robust scale (1.4826 median |r| with the degrees of freedom; a fit
 *     that still holds a bad view has its noise far above it: opencv-left's
 *     pairs with left02 at 3.2 and 3.9; clean fits 0.95-1.6, the pairs of
 *     few points per side lowest: a fit of 16 parameters to 72 points has
 *     its median residual below its rms), their fit
 *     converged, the target test flags none of them, and they determine f
 *     (sigma(f)/f <= max_rel_sigma_f),
 * and the others refined again on their own (the robust stage included)
 * are a calibration. At most one view is dropped.
 *
 * Measured (tests/unit/test_refine_real.c, test_refine.c):
 *   - opencv-left's 3 views: the target test flags left11 (excess 11.2)
 *     and not left02 (3.0); left02 (corners 2 px off along half of side
 *     DA) q 7.95, left08 0.95, left11 0.65; without left02 the others'
 *     noise is 0.98 times their robust scale (without left08 or left11,
 *     the pair holding left02 is at 3.2 and 3.9). left02 is dropped: f
 *     +0.38%, the principal point within 4.3 px (with it: -2.44%, v0 +14).
 *   - zhang-msr-1998's 3: q 2.86, 1.61, 0.85, each pair at 1.4-1.6 of its
 *     robust scale (two views alone are weak): nothing dropped. Its 5,
 *     opencv-left's 13, udacity-lane-camcal's 16 (the Cauchy fits): q at
 *     most 1.59 (left02 among 13: its corners down-weighted there; it and
 *     left03 flagged, as are five of udacity's views: none dropped).
 *   - synthetic, views that agree, 3% of their points thrown 5-20 px: q
 *     below 1.4 with four views, below 3.5 with three (two least-squares
 *     others, outliers included).
 *   - synthetic, three views, one with half a side misread by 2-3 px: q
 *     5.7-9.1, dropped in 5 of 12 scenes; in the other 7 the pair of it and a
 *     good view gives a calibration the other good view misses by 3.7-8.6
 *     times too, and nothing is dropped. A good view is never dropped.
 * The dropped view keeps its place in result->views, checked against the
 * final calibration (its pose fitted, as rectcal_calib_check_view does
 * for a held-out view).
 */
#define DROP_SEPARATION 3.0
#define DROP_CLEAN 2.0

/*
 * The views' jackknife (jackknife_min_views): the calibrations leaving one
 * view out, as sums of their differences from the calibration of all
 * (n of them; JK_* the parameters in rectcal_sigma_t's order), converged
 * refits only. The leave-one-view-out check gathers them as it goes, so
 * where it ran, measured every view with a converged refit and dropped
 * nothing the jackknife costs nothing more; otherwise it leaves n at 0
 * and view_jackknife refits the others itself.
 */
enum { JK_FX, JK_FY, JK_U0, JK_V0, JK_K1, JK_ASPECT = JK_K1 + RECTCAL_MAX_RADIAL, JK_LAMBDA, JK_N };

typedef struct {
    int n;
    double sum[JK_N], sum2[JK_N];
} jk_acc_t;

static void jk_vector(double v[JK_N], double fx, double fy, double u0, double v0, const double *k,
                      double aspect, double lambda)
{
    int i;
    v[JK_FX] = fx;
    v[JK_FY] = fy;
    v[JK_U0] = u0;
    v[JK_V0] = v0;
    for (i = 0; i < RECTCAL_MAX_RADIAL; i++)
        v[JK_K1 + i] = k[i];
    v[JK_ASPECT] = aspect;
    v[JK_LAMBDA] = lambda;
}

static void jk_add(jk_acc_t *acc, const rectcal_refine_loo_t *loo, const rectcal_result_t *r)
{
    double all[JK_N], one[JK_N], k[RECTCAL_MAX_RADIAL] = {0.0};
    int i;
    for (i = 0; i < r->dist.n && i < RECTCAL_MAX_RADIAL; i++)
        k[i] = r->dist.k[i];
    jk_vector(all, r->cam.fx, r->cam.fy, r->cam.u0, r->cam.v0, k, r->aspect, r->lambda);
    jk_vector(one, loo->fx, loo->fy, loo->u0, loo->v0, loo->k, loo->aspect, loo->lambda);
    for (i = 0; i < JK_N; i++) {
        double d = one[i] - all[i];
        acc->sum[i] += d;
        acc->sum2[i] += d * d;
    }
    acc->n++;
}

/* mask with a zero bit inserted at position at (indices of the views but
 * one back to those of all). */
static uint32_t insert_bit(uint32_t mask, int at)
{
    uint32_t low = mask & ((1u << at) - 1u);
    if (at >= 31)
        return low; /* nothing above: a shift by 32 would be undefined */
    return low | ((mask >> at) << (at + 1));
}

/* The views' left_out_* from c->left_out (kept there while drop_view
 * tries one view fewer). */
static void put_left_out(rectcal_result_t *r, const rectcal_calib_t *c, int n_views)
{
    int j;
    for (j = 0; j < n_views; j++) {
        r->views[j].left_out_rms_px = c->left_out[j][0];
        r->views[j].left_out_noise_px = c->left_out[j][1];
        r->views[j].left_out_ratio = c->left_out[j][2];
    }
    r->left_out_checked = 1;
}

/* rectcal_calib_solve but the leave-one-view-out check: the paper's
 * method and the refinement, and the joining of views it cannot use. */
static rectcal_status_t solve_all(rectcal_calib_t *calib, rectcal_result_t *result,
                                  const rectcal_view_t *views, int n_views, int width, int height,
                                  const rectcal_calib_params_t *p)
{
    rectcal_status_t st = solve_views(calib, result, views, n_views, width, height, p), st2;
    if (st != RECTCAL_OK && p->method == RECTCAL_METHOD_REFINED && joinable_error(st) &&
        n_views >= 2 && n_views <= RECTCAL_MAX_VIEWS) {
        int bv = result->bad_view, bs = result->bad_side;
        st2 = solve_joined(calib, result, views, n_views, width, height, p, bv);
        if (st2 == RECTCAL_OK || st2 == RECTCAL_ERR_UNDERDETERMINED)
            st = st2;
        else
            fail_result(result, st, bv, bs); /* the paper's error on all the views stands */
    }
    return st;
}

/*
 * The check on result (RECTCAL_OK from solve_all with every view). When a
 * view is dropped, result becomes the others' calibration with that view
 * checked against it; when the others cannot be refined into a
 * calibration after all, it returns 1: the caller solves the views again,
 * every one kept (the solve is deterministic: the result with every view,
 * as before), outside this frame so that the solve's deep chain does not
 * carry it.
 */
static NOINLINE int drop_view(rectcal_calib_t *c, rectcal_result_t *result,
                              const rectcal_view_t *views, int n_views, int width, int height,
                              const rectcal_calib_params_t *p, jk_acc_t *acc)
{
    const uint32_t kept = (1u << RECTCAL_WARN_JOINED) | (1u << RECTCAL_WARN_PAPER_FALLBACK);
    int min_views = !p->pixel_ratio_known ? 3 : (p->fix_principal_point ? 1 : 2);
    rectcal_refine_loo_t loo, loo_best;
    rectcal_view_result_t vr;
    rectcal_pose_t pose;
    double q_best = -1.0, q_next = 0.0, cost;
    int j, m, best = -1, rot, unmeasured = 0, refit_short = 0;
    uint32_t joined, warnings;
    rectcal_status_t st;

    if (!(p->drop_view_ratio > 0.0) || p->method != RECTCAL_METHOD_REFINED ||
        result->status != RECTCAL_OK || result->method != RECTCAL_METHOD_REFINED ||
        n_views < 3 || n_views - 1 < min_views ||
        !(result->warnings & (1u << RECTCAL_WARN_OUTLIERS)))
        return 0;
    memset(&loo_best, 0, sizeof(loo_best));
    for (j = 0; j < n_views; j++) {
        double q;
        c->left_out[j][0] = c->left_out[j][1] = c->left_out[j][2] = -1.0; /* not measured */
        st = rectcal_refine_leave_one_out(&loo, result, views, n_views, j, 0u, c->sub, p,
                                          c->rwork, c->rwork_size);
        if (st != RECTCAL_OK || !(loo.noise_px > 0.0) || !isfinite(loo.miss_px)) {
            unmeasured++; /* the others alone say nothing about j */
            continue;
        }
        if (loo.converged)
            jk_add(acc, &loo, result);
        else
            refit_short = 1;
        q = loo.miss_px / loo.noise_px;
        c->left_out[j][0] = loo.miss_px;
        c->left_out[j][1] = loo.noise_px;
        c->left_out[j][2] = q;
        if (q > q_best) {
            q_next = q_best > q_next ? q_best : q_next;
            q_best = q;
            best = j;
            loo_best = loo;
        } else if (q > q_next) {
            q_next = q;
        }
    }
    put_left_out(result, c, n_views);
    /* The measurement of j can fail where the others' refit did not (the
     * target test, j's own pose, a noise of 0), and a refit stopped short
     * of its optimum is not a calibration of the others: view_jackknife
     * then refits them itself (rectcal_refine_others) and decides. */
    if (unmeasured > 0 || refit_short)
        acc->n = 0;
    /* A view the others could not be checked against might be the one that
     * stands out, and would weaken the separation test: no drop then. Nor
     * of a view the target test flags (the top of this section). */
    if (best < 0 || unmeasured > 0 || ((result->inconsistent_views >> best) & 1u) ||
        q_best < p->drop_view_ratio || q_best < DROP_SEPARATION * q_next ||
        !loo_best.converged || loo_best.n_inconsistent > 0 ||
        !(loo_best.rel_sigma_f <= p->max_rel_sigma_f) ||
        !(loo_best.noise_px <= DROP_CLEAN * loo_best.robust_px))
        return 0;

    /* The others, refined again as a calibration of their own. */
    pose = result->views[best].pose;
    rot = result->views[best].relabelled & 1;
    joined = result->joined_views;
    warnings = result->warnings;
    for (j = m = 0; j < n_views; j++)
        if (j != best) {
            c->sub[m] = views[j];
            result->views[m++] = result->views[j];
        }
    result->n_views = m;
    /* rectcal_refine_run sets REFINED only when it refines; where it lets
     * the start stand (every view's calibration here) the guard below
     * must see that, so the start is marked as not refined. */
    result->method = RECTCAL_METHOD_PAPER;
    st = rectcal_refine_run(result, c->sub, m, width, height, p, c->rwork, c->rwork_size);
    if (st != RECTCAL_OK || result->method != RECTCAL_METHOD_REFINED ||
        !(result->rel_sigma[RECTCAL_PARAM_FX] <= p->max_rel_sigma_f) ||
        rectcal_refine_view_pose(&vr, &cost, &views[best], rot, &pose, result, p, c->rwork,
                                 c->rwork_size) != RECTCAL_OK)
        return 1;
    /* Back to the input's order, the dropped view in its place. */
    for (j = n_views - 1, m--; j >= 0; j--)
        if (j != best)
            result->views[j] = result->views[m--];
    result->views[best] = vr;
    result->n_views = n_views;
    put_left_out(result, c, n_views);
    result->redundant_views = insert_bit(result->redundant_views, best);
    result->inconsistent_views = insert_bit(result->inconsistent_views, best);
    result->joined_views = joined;
    result->warnings |= (warnings & kept) | (1u << RECTCAL_WARN_DROPPED_VIEW);
    result->dropped_views = 1u << best;
    acc->n = 0; /* those were calibrations with the dropped view */
    return 0;
}

/*
 * The views' jackknife (jackknife_min_views, after the check above): over
 * the n views the calibration uses, the others' calibration with each
 * left out in turn (rectcal_refine_others, the check's refit: from the
 * optimum, under the fit's loss), and
 *     sigma_jackknife(p) = sqrt((n - 1) / n sum_i (p_i - mean p)^2),
 * the jackknife's standard error. The Jacobian's sigma assumes the points'
 * errors independent; points of one view that share an error (the paper
 * curled the same way along a side, a corner detector biased by the
 * view's blur) move that view's contribution together, and only the
 * spread between views shows it. When the jackknife's sigma of fx, u0 or
 * v0 is above jk_disagree(n) times the Jacobian's, the warning
 * views_disagree says which to trust.
 *
 * The threshold depends on n: with independent noise the ratio of the two
 * sigmas scatters about 1 the more widely the fewer the views (its square
 * is roughly a chi-square with n - 1 degrees of freedom over n - 1, with
 * a heavier tail: the jackknife errs high, by 19-28% of the spread at 5
 * views against 7-20% at 8 (test_jackknife), and the largest of three
 * correlated ratios is taken). Each threshold is the smallest multiple of 0.25 that the
 * largest of the three ratios exceeded at most 5 times in 20000 solves of
 * test_jackknife's scene (its eight views, the first n, 0.2 px of
 * independent noise; tests/slow/rates_jackknife.c, make check-rates, which
 * holds the rule and prints the counts), a false-alarm rate below
 * 2.5e-4 per solve, a quarter of the 1e-3 aimed at:
 *     n       3      4      5      6      7      8      10
 *     T(n)    never  4.5    3.75   3.5    3.25   2.5    2.5
 *     rate    -      0      2e-4   0      1e-4   1.5e-4 2e-4  (20000 solves; 3, 4: 5000)
 *     at 2.5  74%    9.2%   3.3%   1.2%   0.55%  1.5e-4 2e-4
 * (the last row: how often the fixed 2.5 used before fired by chance).
 * With 3 views (jackknife_min_views 3) each refit has 2 views, and the
 * ratio is no test at all: above 4 in 2517 of 4909 solves, the largest
 * 23.3 (91 of 5000 had a refit stopped short, no jackknife), so there
 * the warning never fires and sigma_jackknife is only a rough number.
 * 9 views take 8's threshold and more than 10 take 10's (the scatter
 * narrows with n, so these err towards silence). test_jackknife checks
 * the rate at 5 views (1000 solves of other noise: at most 1 false
 * alarm). The evidence on the real sets is stronger than any of these
 * (tests/cli/jackknife_real.sh: the largest ratio 4.7 at 5 views, 3.8-4.8
 * at 13 and 16): they warn, as chessboards' corner rows share their errors
 * along a side.
 *
 * test_jackknife, 8 views: the warning never fires in 200 trials of
 * independent noise, in 69% of those with an error shared along each
 * side, where the Jacobian's sigma is 0.4-0.5 of the spread and the
 * jackknife's 1.1 of it. Its cost is n refinements from the optimum:
 * with 8 and 16 views of 30 points a side 3 and 4 times the solve's (make
 * bench), nothing where the check above ran, measured every view with a
 * converged refit and dropped nothing (its refits are these). A refit that
 * fails, or stops (refine_max_iterations) before it converges, leaves the
 * jackknife unmeasured (has_jackknife 0): it is not an error.
 */
static double jk_disagree(int n)
{
    /* T(n) for n = 3 .. 10 (9: 8's); 0: never */
    static const double t[8] = {0.0, 4.5, 3.75, 3.5, 3.25, 2.5, 2.5, 2.5};
    return t[(n < 3 ? 3 : n > 10 ? 10 : n) - 3];
}

static NOINLINE void view_jackknife(rectcal_calib_t *c, rectcal_result_t *result,
                                    const rectcal_view_t *views, int n_views,
                                    const rectcal_calib_params_t *p, jk_acc_t *acc)
{
    double sig[JK_N], fixed[JK_N];
    rectcal_sigma_t *jk = &result->sigma_jackknife;
    rectcal_refine_loo_t loo;
    double var[JK_N], t;
    int j, n_fit = 0, i;

    result->has_jackknife = 0;
    memset(jk, 0, sizeof(*jk));
    for (j = 0; j < n_views; j++)
        n_fit += !((result->dropped_views >> j) & 1u);
    if (p->jackknife_min_views <= 0 || p->method != RECTCAL_METHOD_REFINED ||
        result->status != RECTCAL_OK || result->method != RECTCAL_METHOD_REFINED ||
        n_fit < p->jackknife_min_views)
        return;
    if (acc->n != n_fit) {
        memset(acc, 0, sizeof(*acc));
        for (j = 0; j < n_views; j++) {
            if ((result->dropped_views >> j) & 1u)
                continue;
            if (rectcal_refine_others(&loo, result, views, n_views, j, result->dropped_views,
                                      c->sub, p, c->rwork, c->rwork_size) != RECTCAL_OK ||
                !loo.converged)
                return; /* not measured: a refit that stopped short of the others'
                         * optimum sits near the optimum of all and would shrink
                         * the spread */
            jk_add(acc, &loo, result);
        }
    }
    for (i = 0; i < JK_N; i++) {
        var[i] = (double)(acc->n - 1) / acc->n *
                 (acc->sum2[i] - acc->sum[i] * acc->sum[i] / acc->n);
        if (!isfinite(var[i]))
            return;
        var[i] = var[i] > 0.0 ? var[i] : 0.0;
    }
    /* the parameters held fixed (sigma 0) stay 0, the rounding of the
     * others' fits aside */
    jk_vector(fixed, result->sigma.fx, result->sigma.fy, result->sigma.u0, result->sigma.v0,
              result->sigma.k, result->sigma.aspect, result->sigma.lambda);
    for (i = 0; i < JK_N; i++)
        sig[i] = result->has_sigma && fixed[i] == 0.0 ? 0.0 : sqrt(var[i]);
    jk->fx = sig[JK_FX];
    jk->fy = sig[JK_FY];
    jk->u0 = sig[JK_U0];
    jk->v0 = sig[JK_V0];
    memcpy(jk->k, sig + JK_K1, sizeof(jk->k));
    jk->aspect = sig[JK_ASPECT];
    jk->lambda = sig[JK_LAMBDA];
    result->has_jackknife = 1;
    t = jk_disagree(n_fit);
    if (result->has_sigma && t > 0.0 &&
        (jk->fx > t * result->sigma.fx || jk->u0 > t * result->sigma.u0 ||
         jk->v0 > t * result->sigma.v0))
        result->warnings |= 1u << RECTCAL_WARN_VIEWS_DISAGREE;
}

rectcal_status_t rectcal_calib_solve(rectcal_calib_t *calib, rectcal_result_t *result,
                                     const rectcal_view_t *views, int n_views, int width,
                                     int height, const rectcal_calib_params_t *params)
{
    rectcal_calib_params_t defaults = rectcal_calib_params_default();
    const rectcal_calib_params_t *p = params ? params : &defaults;
    rectcal_status_t st = solve_all(calib, result, views, n_views, width, height, p);
    jk_acc_t acc;
    memset(&acc, 0, sizeof(acc));
    if (st == RECTCAL_OK && drop_view(calib, result, views, n_views, width, height, p, &acc)) {
        st = solve_all(calib, result, views, n_views, width, height, p);
        if (st == RECTCAL_OK)
            put_left_out(result, calib, n_views);
    }
    if (st == RECTCAL_OK)
        view_jackknife(calib, result, views, n_views, p, &acc);
    return st;
}
