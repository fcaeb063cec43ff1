/*
 * candidates.c: one solve of a set of views for the calibration engine
 * (rectcal/calib.h; calib_int.h says which file does what). Round 0, the
 * linear solve's full search (METHOD.md §5-6, lsolve.c), gives up to four
 * candidates; each runs the alternation (METHOD.md §7, alternate.c); one
 * candidate per distinct calibration is kept, in the order of preference
 * (METHOD.md §5, pick_score). The paper's method reports them as they
 * are; with method refined each is refined (refine.c) after its views'
 * labelling is checked against the rectangle model, and the refinement
 * rules out those the data reject (refine_candidates). Here too the
 * result's fields from a candidate: vertices, poses (§8), residuals.
 */
#include <math.h>
#include <string.h>

#include "calib_int.h"
#include "lsolve.h"
#include "pose.h"
#include "rectcal/model.h"
#include "refine.h"

/* A refined candidate whose fit is worse than the best one's by a log
 * likelihood ratio above this is ruled out (refine_candidates): odds of
 * e^50 against it. */
#define REJECT_LOG_LR 50.0

/* The refinement's labelling check relabels a view only when the other
 * labelling fits better by a log likelihood ratio above this
 * (rectcal_cand_check_labels): odds of e^10. */
#define LABEL_LOG_LR 10.0

/* After the refinement the labelling is checked again (label_and_refine)
 * when some view's rms is above LABEL_MISFIT times the fit's robust noise
 * scale and above LABEL_MISFIT_PX. */
#define LABEL_MISFIT 5.0
#define LABEL_MISFIT_PX 0.5

/* Two candidates whose intrinsics agree this closely after the
 * alternation are one (relative to f, and in C). */
#define SAME_CANDIDATE_TOL 1e-7

/* ---- the result --------------------------------------------------------- */

void rectcal_cand_fail_result(rectcal_result_t *r, rectcal_status_t st, int bad_view,
                              int bad_side)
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

int rectcal_cand_all_finite(const rectcal_result_t *r)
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
    rectcal_camera_t cam = rectcal_alt_cam_of(&cd->sol);
    rectcal_distortion_t dist = rectcal_alt_dist_of(cd->k, c->prm->n_radial);
    double mu = rectcal_alt_aspect_of(cd->sol.C), rms, sum_d2 = 0.0;
    int bv, bs, i, s, have_vertices;

    have_vertices = rectcal_alt_estimate_vertices(c, &cam, &dist, &bv, &bs) == RECTCAL_OK;
    rectcal_alt_residuals(c, &rms, &cam, &dist);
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
    out->cam = rectcal_alt_cam_of(&cd->sol);
    out->dist = rectcal_alt_dist_of(cd->k, n_radial);
    out->lambda = sqrt(cd->sol.Lam);
    out->aspect = rectcal_alt_aspect_of(cd->sol.C);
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
    result->cam = rectcal_alt_cam_of(&cd->sol);
    result->lambda = sqrt(cd->sol.Lam);
    result->lambda_estimated = !p->pixel_ratio_known;
    result->dist = rectcal_alt_dist_of(cd->k, p->n_radial);
    result->C = cd->sol.C;
    result->aspect = rectcal_alt_aspect_of(cd->sol.C);
    result->iterations = cd->rounds;
    result->stop_reason = cd->stop;
    result->refine_iterations = 0;
    fill_views(c, result, cd);
}

/* ---- the labelling check ------------------------------------------------ */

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

/* refitted: result is a refined fit (rectcal_cand_refine_relabel), and the view's
 * current labelling is fitted from its refined pose as well as from the
 * vertices: from the vertices alone (the paper's calibration's) it can
 * land in a worse minimum than the fit's own pose and lose to the other
 * labelling unfairly, so the fit's own is kept unless the vertices' pose
 * fits significantly better (LABEL_LOG_LR, as between labellings): then
 * the fit's pose is the one stuck in a worse minimum (udacity's board cut
 * to 4 x 5 squares, started from a subset: calibration12 at 6.5 px where
 * its vertices' pose refits at the noise) and is replaced. Returns the
 * number of views whose labelling or pose changed. */
int rectcal_cand_check_labels(rectcal_calib_t *c, rectcal_result_t *result, int refitted)
{
    int i, rot, s, changed = 0;
    for (i = 0; i < c->n_views; i++) {
        rectcal_view_result_t *vr = &result->views[i], tv[2], tf;
        double cost[2] = {HUGE_VAL, HUGE_VAL}, n, s2, cf, s2f;
        int cur = vr->relabelled & 1, take, stuck = 0;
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
        n = c->views[i].n[0] + c->views[i].n[1] + c->views[i].n[2] + c->views[i].n[3];
        s2f = cost[cur] < HUGE_VAL ? cost[cur] / (n > 7.0 ? n - 6.0 : 1.0) : 0.0;
        /* (where the fit's own pose cannot be refitted, the vertices' fit
         * stands for the current labelling and the pose is kept, as before) */
        if (refitted && vr->has_pose &&
            rectcal_refine_view_pose(&tf, &cf, &c->views[i], cur, &vr->pose, result, c->prm,
                                     c->rwork, c->rwork_size) == RECTCAL_OK) {
            if (cost[cur] < cf - 2.0 * LABEL_LOG_LR * s2f - 1e-6 * n) {
                stuck = 1; /* the fit's own pose is in a worse minimum: the
                            * vertices' pose, in the same labelling, is taken */
            } else {
                cost[cur] = cf;
                tv[cur] = tf;
            }
        }
        /* The other labelling only when it fits significantly better (a
         * log likelihood ratio above LABEL_LOG_LR, the noise from its own
         * fit); a near-square fits both alike and keeps its labels. */
        s2 = cost[1 - cur] < HUGE_VAL ? cost[1 - cur] / (n > 7.0 ? n - 6.0 : 1.0) : 0.0;
        take = -1;
        if (!vr->has_pose || !(cost[cur] < HUGE_VAL))
            take = cost[1 - cur] < cost[cur] ? 1 - cur : (cost[cur] < HUGE_VAL ? cur : -1);
        else if (cost[1 - cur] < cost[cur] - 2.0 * LABEL_LOG_LR * s2 - 1e-6 * n)
            take = 1 - cur;
        else if (stuck)
            take = cur;
        if (take >= 0 && (take != cur || !vr->has_pose || stuck)) {
            changed++;
            vr->relabelled = tv[take].relabelled;
            vr->pose = tv[take].pose;
            vr->has_pose = 1;
            vr->tilt_deg = tv[take].tilt_deg;
            memcpy(vr->vertices, tv[take].vertices, sizeof(vr->vertices));
        }
    }
    return changed;
}

/*
 * The labelling check (label_and_refine; rectcal_cand_refine_relabel
 * after the caller's), then the refinement (rectcal_refine_run, forced), then,
 * where a view misfits (its rms LABEL_MISFIT times the fit's
 * robust noise scale, and LABEL_MISFIT_PX), the labelling check again
 * under the refined calibration (each view's current labelling fitted
 * from its refined pose too) and, when it turns a view or replaces a
 * stuck pose, the refinement again from there; a second fit that does not refine is
 * RECTCAL_ERR_NO_SOLUTION (the first fit's calibration does not go with
 * the new labels). Last, p's refusal of an underdetermined fit
 * (rectcal_refine_refuse), so that a fit the relabelling makes
 * determined is not refused for the labelling it started from.
 * rectcal_cand_check_labels before the refinement judges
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
rectcal_status_t rectcal_cand_refine_relabel(rectcal_calib_t *c, rectcal_result_t *result,
                                             int width, int height,
                                             const rectcal_calib_params_t *p)
{
    rectcal_calib_params_t forced = *p;
    rectcal_status_t st;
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
    if (misfit && rectcal_cand_check_labels(c, result, 1) > 0) {
        /* rectcal_refine_run marks REFINED only when it refines; a
         * second fit that could not would leave the first fit's
         * calibration beside the new labels: no calibration then */
        result->method = RECTCAL_METHOD_PAPER;
        st = rectcal_refine_run(result, c->views, c->n_views, width, height, &forced, c->rwork,
                                c->rwork_size);
        if (st != RECTCAL_OK)
            return st;
        if (result->method != RECTCAL_METHOD_REFINED)
            return RECTCAL_ERR_NO_SOLUTION;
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
    rectcal_cand_check_labels(c, result, 0);
    return rectcal_cand_refine_relabel(c, result, width, height, p);
}

/* ---- the refinement of the candidates ------------------------------------ */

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
    /* (set for every alive candidate by the first loop; zeroed so that
     * no reader, nor cppcheck, has to follow nalive > 1 to see it) */
    double ss[RECTCAL_LSOLVE_MAX_SOLS] = {0}, best_ss = HUGE_VAL, dof = 0.0;
    int refined[RECTCAL_LSOLVE_MAX_SOLS] = {0}, i, j, nalive = 0, first = -1, rejected = 0;
    int last = -1; /* the candidate whose refinement result still holds */
    rectcal_status_t st;

    memset(ref, 0, sizeof(ref));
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

/* ---- one solve ------------------------------------------------------------ */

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
 * refinement): rectcal_calib_solve without the joining of views (views.c). */
rectcal_status_t rectcal_cand_solve_views(rectcal_calib_t *calib, rectcal_result_t *result,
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
        rectcal_cand_fail_result(result, RECTCAL_ERR_ARGUMENT, -1, -1);
        return RECTCAL_ERR_ARGUMENT;
    }
    st = rectcal_calib_check_params(p);
    if (st != RECTCAL_OK) {
        rectcal_cand_fail_result(result, st, -1, -1);
        return st;
    }
    if (n_views > calib->max_views) {
        rectcal_cand_fail_result(result, RECTCAL_ERR_CAPACITY, -1, -1);
        return RECTCAL_ERR_CAPACITY;
    }

    calib->views = views;
    calib->n_views = n_views;
    calib->prm = p;
    rectcal_alt_lprob_of(&pb, calib);
    if (n_views < 1 || n_views < rectcal_lsolve_min_views(&pb)) {
        rectcal_cand_fail_result(result, RECTCAL_ERR_TOO_FEW_VIEWS, -1, -1);
        return RECTCAL_ERR_TOO_FEW_VIEWS;
    }
    st = rectcal_calib_check_points(calib, views, n_views, &bv, &bs);
    if (st == RECTCAL_OK)
        st = rectcal_calib_check_shapes(views, n_views, width, height, &bv, &bs);
    if (st != RECTCAL_OK) {
        rectcal_cand_fail_result(result, st, bv, bs);
        return st;
    }
    calib->n_points = 0.0;
    for (i = 0; i < n_views; i++)
        calib->n_points += views[i].n[0] + views[i].n[1] + views[i].n[2] + views[i].n[3];

    /* Round 0: the full search on the vertices of the raw points (k = 0,
     * the paper's), or of the points corrected with the distortion-first
     * k (rectcal_alt_straight_start). */
    straight = start_straight(p);
    if (straight) {
        st = rectcal_alt_straight_start(calib, k0, &cam0, width, height);
        if (st == RECTCAL_OK) {
            rectcal_distortion_t d0 = rectcal_alt_dist_of(k0, p->n_radial);
            st = rectcal_alt_estimate_vertices(calib, &cam0, &d0, &bv, &bs);
        }
    } else {
        rectcal_camera_t ident = {1.0, 1.0, 0.0, 0.0};
        rectcal_distortion_t none = rectcal_alt_dist_of(NULL, 0);
        st = rectcal_alt_estimate_vertices(calib, &ident, &none, &bv, &bs);
    }
    if (st == RECTCAL_OK)
        st = rectcal_lsolve_search(sols, &nsol, &bv, &bs, &pb, calib->lwork, calib->lwork_size);
    if (st != RECTCAL_OK) {
        rectcal_cand_fail_result(result, st, bv, bs);
        return st;
    }

    for (i = 0; i < nsol; i++) {
        memset(&cands[i], 0, sizeof(cands[i]));
        cands[i].sol = sols[i];
        cands[i].alive = 1;
        if (straight)
            rectcal_alt_start_k_for(cands[i].k, k0, &cam0, &sols[i], p);
        rectcal_alt_report_round(calib, &cands[i], i, 0, 0.0, 0, RECTCAL_NM_STOP_XTOL);
        rectcal_alt_rounds(calib, &cands[i], i);
        if (cands[i].alive && p->pp_inside_image && !p->fix_principal_point &&
            !(cands[i].sol.u0 >= 0.0 && cands[i].sol.u0 <= width - 1 && cands[i].sol.v0 >= 0.0 &&
              cands[i].sol.v0 <= height - 1))
            rectcal_alt_fail_cand(&cands[i], RECTCAL_ERR_NO_ROOT, -1, -1);
        if (cands[i].alive) {
            rectcal_camera_t cam = rectcal_alt_cam_of(&cands[i].sol);
            rectcal_distortion_t dist = rectcal_alt_dist_of(cands[i].k, p->n_radial);
            /* A k that folds a side's points onto one point is outside the
             * model's invertible domain: no calibration. */
            if (!isfinite(rectcal_alt_residuals(calib, &cands[i].rms_px, &cam, &dist)))
                rectcal_alt_fail_cand(&cands[i], RECTCAL_ERR_DISTORTION_DOMAIN, -1, -1);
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
        rectcal_cand_fail_result(result, cands[0].status, cands[0].bad_view, cands[0].bad_side);
        return cands[0].status;
    }

    if (p->method == RECTCAL_METHOD_REFINED) {
        /* The joint refinement (refine.h) from the paper's result. */
        st = refine_candidates(calib, result, cands, nsol, width, height);
        if (st != RECTCAL_OK && st != RECTCAL_AMBIGUOUS) {
            if (st != RECTCAL_ERR_UNDERDETERMINED)
                rectcal_cand_fail_result(result, st, -1, -1);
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
    if (!rectcal_cand_all_finite(result)) {
        rectcal_cand_fail_result(result, RECTCAL_ERR_NOT_CONVERGED, -1, -1);
        return RECTCAL_ERR_NOT_CONVERGED;
    }
    return result->status;
}
