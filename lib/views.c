/*
 * views.c: what the calibration engine (rectcal/calib.h; calib_int.h says
 * which file does what) does beyond one solve of every view, with method
 * refined: views the paper's method cannot use (a fronto-parallel one)
 * joined to the refinement of the others' calibration
 * (rectcal_views_solve_joined); a view the others' calibration misses,
 * dropped (the leave-one-view-out check, rectcal_views_drop_view); one
 * or two views from elsewhere, dropped (rectcal_views_drop_stranger,
 * drop_pair); the views' jackknife, the spread of the calibrations that
 * leave one view out each (rectcal_views_jackknife); and the refusal of
 * views that disagree by more than the limit
 * (rectcal_views_refuse_disagreeing). Each section's comment gives its
 * rule and what it was measured on; README's "The joint refinement and
 * its uncertainty" describes them for users.
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "calib_int.h"
#include "geom.h"
#include "refine.h"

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

/* The fewest views the method calibrates from with these parameters. */
static int views_needed(const rectcal_calib_params_t *p)
{
    return !p->pixel_ratio_known ? 3 : (p->fix_principal_point ? 1 : 2);
}

/* Whether a check that drops a view may look at result: asked for
 * (drop_view_ratio), and result a refined calibration. */
static int drop_may_run(const rectcal_result_t *result, const rectcal_calib_params_t *p)
{
    return p->drop_view_ratio > 0.0 && p->method == RECTCAL_METHOD_REFINED &&
           result->status == RECTCAL_OK && result->method == RECTCAL_METHOD_REFINED;
}

int rectcal_views_joinable(rectcal_status_t st)
{
    return st == RECTCAL_ERR_PARALLEL_SIDES || st == RECTCAL_ERR_NO_ROOT ||
           st == RECTCAL_ERR_NO_SOLUTION || st == RECTCAL_ERR_NOT_CONVERGED ||
           st == RECTCAL_ERR_IDENTICAL_VIEWS;
}

/* The paper's method refused no view of the set but its alternation
 * found no start: a later round without a valid root, no convergence, a
 * correction that left the model's domain. */
static int alternation_failed(rectcal_status_t st)
{
    return st == RECTCAL_ERR_NO_ROOT || st == RECTCAL_ERR_NOT_CONVERGED ||
           st == RECTCAL_ERR_DISTORTION_DOMAIN || st == RECTCAL_ERR_NO_SOLUTION;
}

/*
 * The subset's start from the refined method instead: where the paper's
 * alternation fails, the refinement starts from its round of least
 * straightness cost (stop_reason fallback) and may still be a calibration
 * (fallback_accepted). Forced (its sigma is the subset's, not the one the
 * calibration of all will have) and marked as not refined, so that the
 * guard after the refinement of all sees whether that ran.
 */
static rectcal_status_t refined_start(rectcal_calib_t *c, rectcal_result_t *result,
                                      const rectcal_view_t *sub, int m, int width, int height,
                                      rectcal_calib_params_t *pp)
{
    rectcal_method_t method = pp->method;
    int force = pp->force;
    rectcal_status_t st;
    pp->method = RECTCAL_METHOD_REFINED; /* (pp is the caller's copy: no second one on the stack) */
    pp->force = 1;
    st = rectcal_cand_solve_views(c, result, sub, m, width, height, pp);
    pp->method = method;
    pp->force = force;
    if (st != RECTCAL_OK || result->method != RECTCAL_METHOD_REFINED)
        return st != RECTCAL_OK ? st : RECTCAL_ERR_NO_SOLUTION;
    result->method = RECTCAL_METHOD_PAPER;
    result->warnings &= ~(1u << RECTCAL_WARN_FORCED);
    return RECTCAL_OK;
}

/*
 * RECTCAL_METHOD_REFINED when the paper's method fails on all the views:
 * a view it cannot use (fronto-parallel: its vanishing points at
 * infinity; or one that breaks its linear solve, as a nearly frontal view
 * can without being refused) may still be a good view for the refinement,
 * which needs no vanishing point. So the paper's method is run again
 * without the view its error names (or, when it names none, without the
 * view of least perspective_strength), view by view, while at least its
 * minimum of views remains. Where it refuses no view but its alternation
 * fails on the rest (refined_start), the refined method's start on them
 * (its fallback) is tried before a view is taken away: udacity's 16
 * views with the end points of every side cut off (test_refine_real,
 * a_set_the_paper_cannot_start_is_joined_from_a_refined_subset) lose four
 * views to parallel_sides, and on the 12 left the paper's method finds no
 * valid root while the refined method calibrates (an ambiguous start is
 * none: tests/unit/test_joining.c). Once it succeeds (uniquely) on the rest, the
 * views left out get their poses from it (both labellings tried, as in
 * rectcal_cand_check_labels) and join the refinement of all. result->joined_views
 * names them. Returns RECTCAL_OK (or UNDERDETERMINED) with the joined
 * result, or RECTCAL_ERR_NO_SOLUTION when no such subset solves.
 */
rectcal_status_t rectcal_views_solve_joined(rectcal_calib_t *c, rectcal_result_t *result,
                                            const rectcal_view_t *views, int n_views, int width,
                                            int height, const rectcal_calib_params_t *p,
                                            int bad_view)
{
    rectcal_view_t sub[RECTCAL_MAX_VIEWS];
    int idx[RECTCAL_MAX_VIEWS], keep[RECTCAL_MAX_VIEWS], i, m, s, bv = -1, bs = -1;
    int min_views = views_needed(p);
    double strength[RECTCAL_MAX_VIEWS];
    rectcal_calib_params_t pp = *p;
    uint32_t joined = 0, fallback;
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
        st = rectcal_cand_solve_views(c, result, sub, m, width, height, &pp);
        if (st == RECTCAL_OK)
            break;
        if (result->bad_view < 0 && alternation_failed(st)) {
            /* the paper's status decides what follows when this fails
             * too: the weakest view is taken away (bad_view is the
             * refined attempt's, reset) */
            if (refined_start(c, result, sub, m, width, height, &pp) == RECTCAL_OK)
                break;
            result->bad_view = -1;
        }
        if (!rectcal_views_joinable(st))
            return RECTCAL_ERR_NO_SOLUTION;
        if (result->bad_view >= 0 && result->bad_view < m) {
            keep[idx[result->bad_view]] = 0;
        } else {
            int w = 0; /* m >= min_views >= 1 */
            for (i = 1; i < m; i++)
                if (strength[idx[i]] < strength[idx[w]])
                    w = i;
            keep[idx[w]] = 0;
        }
    }
    /* the subset's start a failed alternation's (refined_start): said
     * after the refinement of all too, as rectcal_calib_solve says it */
    fallback = result->warnings & (1u << RECTCAL_WARN_PAPER_FALLBACK);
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
    if (rectcal_alt_estimate_vertices(c, &result->cam, &result->dist, &bv, &bs) != RECTCAL_OK)
        return RECTCAL_ERR_NO_SOLUTION;
    rectcal_cand_check_labels(c, result, 0);
    for (i = 0; i < n_views; i++)
        if (!result->views[i].has_pose)
            return RECTCAL_ERR_NO_SOLUTION;
    st = rectcal_cand_refine_relabel(c, result, width, height, p);
    if (st != RECTCAL_OK)
        return st;
    if (result->method != RECTCAL_METHOD_REFINED)
        return RECTCAL_ERR_NO_SOLUTION; /* the joined views were never fitted */
    result->joined_views = joined;
    result->warnings |= (1u << RECTCAL_WARN_JOINED) | fallback;
    return rectcal_cand_all_finite(result) ? RECTCAL_OK : RECTCAL_ERR_NO_SOLUTION;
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

/* The views' left_out_* from c->left_out (kept there while
 * rectcal_views_drop_view tries one view fewer). */
void rectcal_views_put_left_out(rectcal_result_t *r, const rectcal_calib_t *c, int n_views)
{
    int j;
    for (j = 0; j < n_views; j++) {
        r->views[j].left_out_rms_px = c->left_out[j][0];
        r->views[j].left_out_noise_px = c->left_out[j][1];
        r->views[j].left_out_ratio = c->left_out[j][2];
    }
    r->left_out_checked = 1;
}

/* result, the others' calibration (the views but those of dropped, in
 * order), back to every view's order with the dropped ones in their
 * places (vr[k]: the k-th dropped view, in order, checked against them),
 * the views' masks widened (joined_views too), dropped_views and its
 * warning. */
static void put_dropped_views(rectcal_result_t *result, const rectcal_calib_t *c, int n_views,
                              uint32_t dropped, const rectcal_view_result_t *vr)
{
    int j, m, k;
    for (j = k = 0; j < n_views; j++)
        k += (int)((dropped >> j) & 1u);
    for (j = n_views - 1, m = n_views - k - 1; j >= 0; j--)
        if ((dropped >> j) & 1u)
            result->views[j] = vr[--k];
        else
            result->views[j] = result->views[m--];
    result->n_views = n_views;
    rectcal_views_put_left_out(result, c, n_views);
    for (j = 0; j < n_views; j++)
        if ((dropped >> j) & 1u) {
            result->redundant_views = insert_bit(result->redundant_views, j);
            result->inconsistent_views = insert_bit(result->inconsistent_views, j);
            result->joined_views = insert_bit(result->joined_views, j);
        }
    result->warnings |= 1u << RECTCAL_WARN_DROPPED_VIEW;
    result->dropped_views = dropped;
}

/*
 * The check on result (RECTCAL_OK from rectcal_calib_solve_all, calib.c,
 * with every view). When a view is dropped, result becomes the others'
 * calibration with that view checked against it; when the others cannot
 * be refined into a calibration after all, it returns 1: the caller
 * solves the views again,
 * every one kept (the solve is deterministic: the result with every view,
 * as before), outside this frame so that the solve's deep chain does not
 * carry it.
 */
NOINLINE int rectcal_views_drop_view(rectcal_calib_t *c, rectcal_result_t *result,
                                     const rectcal_view_t *views, int n_views, int width,
                                     int height, const rectcal_calib_params_t *p, jk_acc_t *acc)
{
    const uint32_t kept = (1u << RECTCAL_WARN_JOINED) | (1u << RECTCAL_WARN_PAPER_FALLBACK);
    rectcal_refine_loo_t loo, loo_best;
    rectcal_view_result_t vr;
    rectcal_pose_t pose;
    double q_best = -1.0, q_next = 0.0, cost;
    int j, m, best = -1, rot, unmeasured = 0, refit_short = 0;
    uint32_t joined, warnings;
    rectcal_status_t st;

    if (!drop_may_run(result, p) || n_views < 3 || n_views - 1 < views_needed(p) ||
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
    rectcal_views_put_left_out(result, c, n_views);
    /* The measurement of j can fail where the others' refit did not (the
     * target test, j's own pose, a noise of 0), and a refit stopped short
     * of its optimum is not a calibration of the others: rectcal_views_jackknife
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
    put_dropped_views(result, c, n_views, 1u << best, &vr);
    result->joined_views = joined;
    result->warnings |= warnings & kept;
    acc->n = 0; /* those were calibrations with the dropped view */
    return 0;
}

/* ---- a view from elsewhere -------------------------------------------------------- */

/* Views the others must be at least: three views of a target that is not
 * flat can absorb the bend into f, the aspect and the principal point and
 * fit at the noise (tests/slow/slow_drop.c: a keystone of 2-5% among 4
 * random views, 4 of 60 scenes had one view's others clean, f off by up
 * to 42%); four did not in 120 scenes of 5 and 6 views. */
#define STRANGER_MIN_OTHERS 4
/* The fit's noise over the local noise (blind to smooth misfits) from
 * which a view from elsewhere is looked for. */
#define STRANGER_NOISE_RATIO 3.0

/* A calibration of its own, clean: refined to convergence, no view the
 * target test flags, its noise near its robust scale, f determined by its
 * own sigma (not forced: a singular fit has no sigma to judge). */
static int clean_calibration(const rectcal_result_t *r, const rectcal_calib_params_t *p)
{
    return r->status == RECTCAL_OK && r->method == RECTCAL_METHOD_REFINED && r->has_sigma &&
           r->inconsistent_views == 0 &&
           !(r->warnings & ((1u << RECTCAL_WARN_NOT_CONVERGED) | (1u << RECTCAL_WARN_FORCED))) &&
           r->rel_sigma[RECTCAL_PARAM_FX] <= p->max_rel_sigma_f &&
           r->noise_px <= DROP_CLEAN * r->robust_noise_px;
}

/* What is left once views from elsewhere are taken away must fit at the
 * local noise, within this factor: a keystone of 2% among 5 to 7 views
 * can leave a rest that the target test flags nowhere and within
 * DROP_CLEAN of its robust scale, but at 1.30-1.65 times the local noise
 * (a view or two that show the keystone were dropped, f 3-8% off); the
 * rest of one or two strangers fit at 0.98-1.02 times it. */
#define REST_NOISE 1.2

/* The calibration of the views left once one or two from elsewhere are
 * taken away: clean, and at the local noise. */
static int clean_rest(const rectcal_result_t *r, const rectcal_calib_params_t *p)
{
    return clean_calibration(r, p) && r->noise_px <= REST_NOISE * r->local_noise_px;
}

/* The calibration of the views but those of out (solved afresh: the
 * paper's method, the refinement, views it cannot use joined) into
 * result; c->sub holds them. */
static rectcal_status_t solve_without(rectcal_calib_t *c, rectcal_result_t *result,
                                      const rectcal_view_t *views, int n_views, uint32_t out,
                                      int width, int height, const rectcal_calib_params_t *p)
{
    int i, m;
    for (i = m = 0; i < n_views; i++)
        if (!((out >> i) & 1u))
            c->sub[m++] = views[i];
    return rectcal_calib_solve_all(c, result, c->sub, m, width, height, p);
}

/* View j checked against result, the calibration of views without it
 * (vr; c->left_out[j]: its rms, their noise, the ratio). */
static rectcal_status_t measure_left_out(rectcal_calib_t *c, rectcal_view_result_t *vr,
                                         const rectcal_view_t *views, int j,
                                         const rectcal_result_t *result, int width, int height,
                                         const rectcal_calib_params_t *p)
{
    rectcal_status_t st = rectcal_calib_check_view(c, vr, &views[j], result, width, height, p);
    if (st != RECTCAL_OK || !(result->noise_px > 0.0))
        return st != RECTCAL_OK ? st : RECTCAL_ERR_NO_SOLUTION;
    c->left_out[j][0] = vr->rms_px;
    c->left_out[j][1] = result->noise_px;
    c->left_out[j][2] = vr->rms_px / result->noise_px;
    return RECTCAL_OK;
}

/* Views whose pairs the check for two views from elsewhere tries: those
 * whose others fit best. */
#define PAIR_CANDIDATES 4

/*
 * Two views from elsewhere (rectcal_views_drop_stranger found no view
 * whose others alone are clean, each view's others measured): with one
 * stranger left among the others of each, the others of a stranger still
 * fit better than those of a good view (half the bend is gone), so the
 * pairs of the PAIR_CANDIDATES views whose others' noise is lowest are
 * left out in turn and the rest solved afresh; the pair is dropped when
 * the rest alone are a clean calibration, no other pair's rest is, every
 * pair's rest could be solved, and the rest miss each of the two by
 * drop_view_ratio times their noise. The rest must be
 * STRANGER_MIN_OTHERS views or more (6 views). vr: the caller's room for
 * the two views' checks (one frame on the solve's deepest chain). Returns
 * as rectcal_views_drop_stranger.
 */
static int drop_pair(rectcal_calib_t *c, rectcal_result_t *result, const rectcal_view_t *views,
                     int n_views, int width, int height, const rectcal_calib_params_t *p,
                     rectcal_view_result_t vr[2])
{
    int cand[PAIR_CANDIDATES] = {0}, nc = 0, i, k, a, b, n_clean = 0;
    uint32_t pair = 0, last = 0;

    if (n_views - 2 < STRANGER_MIN_OTHERS || n_views - 2 < views_needed(p))
        return 1;
    for (i = 0; i < n_views; i++) { /* i among the lowest noises, in order */
        k = nc < PAIR_CANDIDATES ? nc++ : PAIR_CANDIDATES;
        while (k > 0 && c->left_out[i][1] < c->left_out[cand[k - 1]][1]) {
            if (k < PAIR_CANDIDATES)
                cand[k] = cand[k - 1];
            k--;
        }
        if (k < PAIR_CANDIDATES)
            cand[k] = i;
    }
    for (a = 0; a < nc; a++)
        for (b = a + 1; b < nc; b++) {
            last = (1u << cand[a]) | (1u << cand[b]);
            if (solve_without(c, result, views, n_views, last, width, height, p) != RECTCAL_OK)
                return 1;
            if (clean_rest(result, p)) {
                n_clean++;
                pair = last;
            }
        }
    if (n_clean != 1 ||
        (last != pair &&
         solve_without(c, result, views, n_views, pair, width, height, p) != RECTCAL_OK))
        return 1;
    for (i = k = 0; i < n_views; i++)
        if ((pair >> i) & 1u) {
            if (measure_left_out(c, &vr[k], views, i, result, width, height, p) != RECTCAL_OK ||
                !(c->left_out[i][2] >= p->drop_view_ratio))
                return 1;
            k++;
        }
    put_dropped_views(result, c, n_views, pair, vr);
    return 0;
}

/*
 * One view may be from elsewhere: another camera, zoom or frame size, a
 * different rectangle. The calibration of all then bends to hold it, the
 * target test flags views (most or all, the stranger among them) and the
 * fit's noise is several times the local noise along the sides, so
 * rectcal_views_drop_view, which never drops a flagged view, cannot tell
 * it apart, and its refits from the optimum of all stay in that bent
 * minimum. So where the target test flags a view and the noise is more
 * than STRANGER_NOISE_RATIO (3) times the local noise (the real sets:
 * 0.9-1.9; a stranger 6-80; test_refine's keystoned screen 2.8), with 5
 * views or more (STRANGER_MIN_OTHERS), each view j is left out in turn
 * and the others are solved afresh; j is dropped when the others alone
 * are a clean calibration at the local noise (clean_rest), no other
 * view's others are, every view's others could be solved and checked,
 * and they miss j by drop_view_ratio times their noise, three times more
 * than any other view is missed by its others (DROP_SEPARATION). Where no
 * view's others are clean, two views may be from elsewhere (drop_pair,
 * from 6 views). A target that is not flat, or a lens beyond the model,
 * stays wrong without any one view; when several views' others are
 * clean, which one does not belong is not known, and none is dropped.
 *
 * Each rule that keeps a view: tests/unit/test_stranger.c.
 * Measured (tests/slow/slow_drop.c, random scenes; test_refine
 * a_view_from_another_camera_is_dropped; test_session
 * a_view_from_another_zoom_is_collected_past_and_dropped): a view
 * through 0.6 or 1.8 times the focal length, or of a square among views
 * of an A-series sheet, is dropped in most scenes of 5 and 6 views, a
 * good view never, and the calibration lands within 4 sigma of the
 * truth; no bent target (curled or keystoned by 2-5%) has a view dropped.
 * Two strangers among 6, 8 and 10 views are both dropped in 23, 24 and 28
 * of 30 scenes (slow_drop two_views_from_elsewhere_are_dropped_together;
 * test_refine two_views_from_elsewhere_are_dropped), and no bent target
 * among 4 to 8 views loses a view or two.
 *
 * n_views solves (one more to come back to the stranger's others, 6 or 7
 * more for the pairs, and the caller's of every view when nothing is
 * dropped), only where it runs. Returns 0 with result the
 * others' calibration and the dropped view checked against it
 * (dropped_views, warning dropped_view; left_out_* each view's as
 * measured here), or when it does not run; else 1: result was scratch
 * and the caller solves again as if the check had not run.
 */
NOINLINE int rectcal_views_drop_stranger(rectcal_calib_t *c, rectcal_result_t *result,
                                         const rectcal_view_t *views, int n_views, int width,
                                         int height, const rectcal_calib_params_t *p)
{
    rectcal_view_result_t vr[2];
    int j, stranger = -1, n_clean = 0, last = -1;

    if (!drop_may_run(result, p) || result->dropped_views ||
        n_views - 1 < STRANGER_MIN_OTHERS || n_views - 1 < views_needed(p) ||
        result->inconsistent_views == 0 ||
        !(result->noise_px > STRANGER_NOISE_RATIO * result->local_noise_px))
        return 0;
    for (j = 0; j < n_views; j++) {
        last = j;
        /* the others of every view must be measured, as in
         * rectcal_views_drop_view: one that could not be might be clean */
        if (solve_without(c, result, views, n_views, 1u << j, width, height, p) != RECTCAL_OK ||
            measure_left_out(c, vr, views, j, result, width, height, p) != RECTCAL_OK)
            return 1;
        if (clean_rest(result, p)) {
            n_clean++;
            stranger = j;
        }
    }
    if (n_clean == 0)
        return drop_pair(c, result, views, n_views, width, height, p, vr);
    if (n_clean != 1 || !(c->left_out[stranger][2] >= p->drop_view_ratio))
        return 1;
    for (j = 0; j < n_views; j++) /* it alone stands out */
        if (j != stranger && !(c->left_out[stranger][2] >= DROP_SEPARATION * c->left_out[j][2]))
            return 1;
    if (last != stranger &&
        solve_without(c, result, views, n_views, 1u << stranger, width, height, p) != RECTCAL_OK)
        return 1;
    if (rectcal_calib_check_view(c, vr, &views[stranger], result, width, height, p) !=
        RECTCAL_OK)
        return 1;
    put_dropped_views(result, c, n_views, 1u << stranger, vr);
    return 0;
}

/* ---- the views' jackknife ------------------------------------------------------- */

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

NOINLINE void rectcal_views_jackknife(rectcal_calib_t *c, rectcal_result_t *result,
                                      const rectcal_view_t *views, int n_views,
                                      const rectcal_calib_params_t *p, jk_acc_t *acc)
{
    double sig[JK_N], fixed[JK_N];
    rectcal_sigma_t *jk = &result->sigma_jackknife;
    rectcal_refine_loo_t loo;
    double var[JK_N], t;
    int j, n_fit = 0, i, short_refits = 0;

    result->has_jackknife = 0;
    memset(jk, 0, sizeof(*jk));
    for (j = 0; j < n_views; j++)
        n_fit += !((result->dropped_views >> j) & 1u);
    /* Not without the Jacobian's sigma (a singular information matrix,
     * kept by force): a parameter the views do not pin down has no
     * spread worth reporting, each refit stopping anywhere along it. */
    if (p->jackknife_min_views <= 0 || p->method != RECTCAL_METHOD_REFINED ||
        result->status != RECTCAL_OK || result->method != RECTCAL_METHOD_REFINED ||
        !result->has_sigma || n_fit < p->jackknife_min_views)
        return;
    if (acc->n != n_fit) {
        memset(acc, 0, sizeof(*acc));
        for (j = 0; j < n_views; j++) {
            if ((result->dropped_views >> j) & 1u)
                continue;
            if (rectcal_refine_others(&loo, result, views, n_views, j, result->dropped_views,
                                      c->sub, p, c->rwork, c->rwork_size) != RECTCAL_OK)
                return;
            /* a refit that stopped short of the others' optimum sits near
             * the optimum of all and shrinks the spread: then not
             * measured, but the spread is a lower bound (acc->low_fx) */
            short_refits += !loo.converged;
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
        sig[i] = fixed[i] == 0.0 ? 0.0 : sqrt(var[i]);
    if (short_refits) {
        acc->low_fx = sig[JK_FX];
        return;
    }
    jk->fx = sig[JK_FX];
    jk->fy = sig[JK_FY];
    jk->u0 = sig[JK_U0];
    jk->v0 = sig[JK_V0];
    memcpy(jk->k, sig + JK_K1, sizeof(jk->k));
    jk->aspect = sig[JK_ASPECT];
    jk->lambda = sig[JK_LAMBDA];
    result->has_jackknife = 1;
    t = jk_disagree(n_fit);
    if (t > 0.0 &&
        (jk->fx > t * result->sigma.fx || jk->u0 > t * result->sigma.u0 ||
         jk->v0 > t * result->sigma.v0))
        result->warnings |= 1u << RECTCAL_WARN_VIEWS_DISAGREE;
}

/*
 * How sure the calibration is, where the views disagree: the jackknife's
 * sigma of f, when it is above max_rel_sigma_f (the limit the refinement
 * holds the Jacobian's sigma to: RECTCAL_ERR_UNDERDETERMINED) and more
 * than the views' own information explains, refuses the calibration too.
 * Views that do not belong together are the usual cause, where the check
 * for views from elsewhere cannot tell them out: two frames through
 * another camera among 7 bend f by 24% while the Jacobian's sigma says
 * 0.54% and the jackknife's 12.1% (test_refine,
 * views_that_disagree_beyond_the_limit_are_refused).
 *
 * "More than their information explains": a view that alone pins a
 * parameter down makes the jackknife large while the calibration with it
 * is sound (four nearly frontal views and one tilted: the jackknife's
 * sigma of f up to 4.7% with f within 0.6%). Without view j the
 * Jacobian's sigma of f would be about (1 + g_j) sigma (g_j its
 * sigma_gain, the largest over the parameters, so no smaller than f's),
 * and the leave-one-out estimates then spread by about
 *     E = (n - 1) / n sigma^2 sum_j ((1 + g_j)^2 - 1)
 * (sigma^2 for n views alike, g_j ~ 1 / 2n; the largest gain over every
 * parameter, so a view essential to k2 alone keeps E large and the
 * calibration: conservative); the refusal asks the
 * jackknife's variance to exceed T(n)^2 E, views_disagree's threshold
 * against that larger spread. In the frontal scenes above E puts the
 * threshold near 13% (g 4-11); in the scene of two strangers the views'
 * gains are below 1.2. On the bundled real sets the jackknife's sigma of
 * f is 0.37-1.63% and nothing changes. The refusal keeps the diagnostics
 * as the refinement's does, and beside them what says why: the
 * calibration's numbers (cam: the scale of the sigmas), the jackknife's
 * sigma, the views the target test flags, advice check_views. Forced,
 * the calibration is kept with the warning forced.
 *
 * Where some of the jackknife's refits stopped short (a fit bent by views
 * that do not belong together is where they do: of two strangers among
 * 6-10 views not dropped as a pair, none had its jackknife measured), the
 * spread of what they reached is a lower bound (each stopped nearer the
 * optimum of all), acc->low_fx, and the same rule on it refuses with the
 * warning jackknife_short ("at least"). In random scenes (0.1 px, 10
 * each): two strangers among 6 views, 14 of the 16 not dropped as a pair
 * refused so, the other 2 still answered with every view flagged; one
 * stranger among 5 or 6 views not dropped, 5 of 24; a screen keystoned
 * by 2-5% among 5 or 6 views, 35 of 40 (f up to 22% off when answered);
 * sheets curled by 2-5% (f within about 6%), 1 of 40.
 */
rectcal_status_t rectcal_views_refuse_disagreeing(rectcal_result_t *result, const jk_acc_t *acc,
                                                 const rectcal_calib_params_t *p)
{
    rectcal_camera_t cam = result->cam;
    rectcal_sigma_t jk = result->sigma_jackknife;
    uint32_t inconsistent = result->inconsistent_views;
    double e = 0.0, t;
    int j, n_fit = 0, low = 0;
    if (result->status != RECTCAL_OK)
        return result->status;
    if (!result->has_jackknife && acc->low_fx > 0.0) { /* refits stopped short */
        memset(&jk, 0, sizeof(jk));
        jk.fx = acc->low_fx;
        low = 1;
    } else if (!result->has_jackknife ||
               !(result->warnings & (1u << RECTCAL_WARN_VIEWS_DISAGREE))) {
        return result->status;
    }
    if (jk.fx <= p->max_rel_sigma_f * cam.fx)
        return result->status;
    for (j = 0; j < result->n_views; j++)
        if (!((result->dropped_views >> j) & 1u)) {
            double g = 1.0 + result->views[j].sigma_gain;
            e += g * g - 1.0;
            n_fit++;
        }
    t = jk_disagree(n_fit);
    e *= (double)(n_fit - 1) / n_fit * result->sigma.fx * result->sigma.fx;
    if (!(t > 0.0) || !(jk.fx * jk.fx > t * t * e))
        return result->status;
    if (p->force) {
        result->warnings |= 1u << RECTCAL_WARN_FORCED;
        result->warnings |= (uint32_t)low << RECTCAL_WARN_JACKKNIFE_SHORT;
        return RECTCAL_OK;
    }
    rectcal_refine_refuse(result);
    /* the calibration refused had dropped none (a drop leaves a clean
     * rest), but the error keeps no dropped view to go with the warning */
    result->warnings &= ~(1u << RECTCAL_WARN_DROPPED_VIEW);
    result->warnings |= (uint32_t)low << RECTCAL_WARN_JACKKNIFE_SHORT;
    result->cam = cam;
    result->has_jackknife = 1;
    result->sigma_jackknife = jk;
    result->inconsistent_views = inconsistent;
    result->weakest = RECTCAL_PARAM_FX;
    result->advice = RECTCAL_ADVICE_CHECK_VIEWS;
    return RECTCAL_ERR_UNDERDETERMINED;
}
