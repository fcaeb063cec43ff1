/*
 * calib.c: the entry points of the calibration engine (rectcal/calib.h):
 * the stop reasons' names, the default parameters, the engine's size and
 * init, the checks of the caller's input, rectcal_calib_solve and
 * rectcal_calib_check_view. The method is the paper's (METHOD.md: the
 * linear solve §5-6 in lsolve.c, the alternation §7 in alternate.c, pose
 * and aspect ratio §8), then the joint refinement (refine.c); README's
 * "The solver" and "The joint refinement and its uncertainty" describe
 * both. The engine is four files that share calib_int.h (which says
 * which does what): this one, alternate.c, candidates.c and views.c.
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "calib_int.h"
#include "geom.h"
#include "lsolve.h"
#include "pose.h"
#include "refine.h"

/* The most points per side an engine can be sized for. */
#define MAX_POINTS_PER_SIDE (1 << 22)

/* Two sides count as parallel in the image when their lines meet farther
 * than this many image diagonals from the image centre. A side pair whose
 * vanishing point is that far out is tilted out of the image plane by
 * less than about 0.5 degree (for f near the diagonal): no usable geometry,
 * and beyond what noise does to a truly fronto-parallel view (two lines of
 * 50 points with 0.3 px noise, 300 px apart, meet ~600 diagonals out). */
#define PARALLEL_MAX_DIAGONALS 100.0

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

/* ---- input checks ------------------------------------------------------ */

rectcal_status_t rectcal_calib_check_params(const rectcal_calib_params_t *p)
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
rectcal_status_t rectcal_calib_check_points(const rectcal_calib_t *c, const rectcal_view_t *views,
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
rectcal_status_t rectcal_calib_check_shapes(const rectcal_view_t *views, int n_views, int width,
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

/* ---- solving ---------------------------------------------------------- */

/* rectcal_calib_solve but the checks on the views: the paper's method and
 * the refinement (candidates.c), and the joining of views it cannot use
 * (views.c). */
rectcal_status_t rectcal_calib_solve_all(rectcal_calib_t *calib, rectcal_result_t *result,
                                  const rectcal_view_t *views, int n_views, int width, int height,
                                  const rectcal_calib_params_t *p)
{
    rectcal_status_t st, st2;
    st = rectcal_cand_solve_views(calib, result, views, n_views, width, height, p);
    if (st != RECTCAL_OK && p->method == RECTCAL_METHOD_REFINED && rectcal_views_joinable(st) &&
        n_views >= 2 && n_views <= RECTCAL_MAX_VIEWS) {
        int bv = result->bad_view, bs = result->bad_side;
        st2 = rectcal_views_solve_joined(calib, result, views, n_views, width, height, p, bv);
        if (st2 == RECTCAL_OK || st2 == RECTCAL_ERR_UNDERDETERMINED)
            st = st2;
        else
            /* the paper's error on all the views stands */
            rectcal_cand_fail_result(result, st, bv, bs);
    }
    return st;
}

/* rectcal_calib_solve_all, then the leave-one-view-out check (views.c), its refits
 * kept in acc for the jackknife. */
static rectcal_status_t solve_checked(rectcal_calib_t *calib, rectcal_result_t *result,
                                      const rectcal_view_t *views, int n_views, int width,
                                      int height, const rectcal_calib_params_t *p, jk_acc_t *acc)
{
    rectcal_status_t st = rectcal_calib_solve_all(calib, result, views, n_views, width, height, p);
    memset(acc, 0, sizeof(*acc));
    if (st == RECTCAL_OK &&
        rectcal_views_drop_view(calib, result, views, n_views, width, height, p, acc)) {
        st = rectcal_calib_solve_all(calib, result, views, n_views, width, height, p);
        if (st == RECTCAL_OK)
            rectcal_views_put_left_out(result, calib, n_views);
    }
    return st;
}

rectcal_status_t rectcal_calib_solve(rectcal_calib_t *calib, rectcal_result_t *result,
                                     const rectcal_view_t *views, int n_views, int width,
                                     int height, const rectcal_calib_params_t *params)
{
    rectcal_calib_params_t defaults = rectcal_calib_params_default();
    const rectcal_calib_params_t *p = params ? params : &defaults;
    jk_acc_t acc;
    rectcal_status_t st = solve_checked(calib, result, views, n_views, width, height, p, &acc);
    if (st == RECTCAL_OK &&
        rectcal_views_drop_stranger(calib, result, views, n_views, width, height, p)) {
        /* nothing dropped: the result as if that check had not run */
        st = solve_checked(calib, result, views, n_views, width, height, p, &acc);
    } else if (st == RECTCAL_OK && result->dropped_views) {
        /* a stranger dropped: acc holds refits with it in (a drop by the
         * leave-one-view-out check has emptied acc itself) */
        memset(&acc, 0, sizeof(acc));
    }
    if (st == RECTCAL_OK) {
        rectcal_views_jackknife(calib, result, views, n_views, p, &acc);
        st = rectcal_views_refuse_disagreeing(result, &acc, p);
    }
    return st;
}

/* ---- one view against a calibration -------------------------------------- */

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
    st = rectcal_calib_check_params(p);
    if (st == RECTCAL_OK)
        st = rectcal_calib_check_points(calib, view, 1, &bv, &bs);
    if (st == RECTCAL_OK)
        st = rectcal_calib_check_shapes(view, 1, width, height, &bv, &bs);
    if (st != RECTCAL_OK)
        return st;
    calib->views = view;
    calib->n_views = 1;
    calib->prm = p;
    st = rectcal_alt_estimate_vertices(calib, &cal->cam, &cal->dist, &bv, &bs);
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
