/*
 * result_json.c: rectcal_result_t as "rectcal-result 1" JSON (result_json.h).
 *
 * The object is written section by section (RESULT_JSON_SECTIONS); each
 * section decides for itself which statuses it applies to. Numbers go
 * through json_kv_num / json_kv_nums, which drop a non-finite value's key,
 * so the output never holds NaN or Inf whatever the struct contains.
 */
#include "atomic.h"
#include "result_json.h"

#include "calfile.h"

#include <errno.h>
#include <math.h>
#include <string.h>

static const char *const side_names[4] = {"AB", "BC", "CD", "DA"};
static const char *const pair_names[2] = {"AB/CD", "BC/DA"};

const char *result_json_method_name(rectcal_method_t m)
{
    switch (m) {
    case RECTCAL_METHOD_PAPER: return "paper";
    case RECTCAL_METHOD_REFINED: return "refined";
    }
    return NULL;
}

#define STOP_NAME_(e, name) name,
static const char *const stop_names[] = {RECTCAL_STOP_LIST(STOP_NAME_)};
#undef STOP_NAME_

const char *result_json_stop_name(rectcal_stop_t s)
{
    if ((int)s < 0 || (int)s >= (int)RECTCAL_STOP_COUNT)
        return "unknown";
    return stop_names[s];
}

int result_every_view_flagged(const rectcal_result_t *r)
{
    return r->status == RECTCAL_OK && r->n_views > 0 && r->n_views < 32 &&
           r->inconsistent_views == (1u << r->n_views) - 1u;
}

const char *result_json_view_name(char *buf, size_t size, const result_json_info_t *info, int i)
{
    if (info && info->view_names && i >= 0 && i < info->n_names && info->view_names[i])
        return info->view_names[i];
    snprintf(buf, size, "%d", i + 1);
    return buf;
}

/* Statuses whose bad_side names an opposite pair (calib.h), not a side. */
static int side_is_pair(rectcal_status_t s)
{
    return s == RECTCAL_ERR_PARALLEL_SIDES;
}

static const char *bad_side_name(const rectcal_result_t *r)
{
    if (side_is_pair(r->status))
        return r->bad_side >= 0 && r->bad_side < 2 ? pair_names[r->bad_side] : NULL;
    return r->bad_side >= 0 && r->bad_side < 4 ? side_names[r->bad_side] : NULL;
}

/* The refusal of views that disagree (lib/views.c,
 * rectcal_views_refuse_disagreeing): by how much, and the views the
 * target test flags. */
static void disagreement_message(char *buf, size_t size, const rectcal_result_t *r,
                                 const result_json_info_t *info)
{
    double jk = r->sigma_jackknife.fx / r->cam.fx, rel = r->rel_sigma[RECTCAL_PARAM_FX];
    char num[16];
    int i, k, first = 1;
    k = snprintf(buf, size,
                 "the views disagree: leaving each out in turn moves f by %s%.2g%% (1 sigma over "
                 "the views, %.3g times the %.2g%% their residuals give), above the limit "
                 "(max_rel_sigma_f)",
                 r->warnings & (1u << RECTCAL_WARN_JACKKNIFE_SHORT) ? "at least " : "", 100.0 * jk,
                 rel > 0.0 ? jk / rel : 0.0, 100.0 * rel);
    for (i = 0; i < r->n_views && i < RECTCAL_MAX_VIEWS && k >= 0 && (size_t)k < size; i++)
        if ((r->inconsistent_views >> i) & 1u) {
            k += snprintf(buf + k, size - (size_t)k, "%s%s", first ? "; flagged: " : ", ",
                          result_json_view_name(num, sizeof(num), info, i));
            first = 0;
        }
    if (k >= 0 && (size_t)k < size)
        snprintf(buf + k, size - (size_t)k, "; %s", rectcal_advice_str(r->advice));
}

void result_json_message(char *buf, size_t size, const rectcal_result_t *r,
                         const result_json_info_t *info)
{
    char num[16];
    const char *side = bad_side_name(r);
    size_t n = 0;
    if (info && info->message) {
        snprintf(buf, size, "%s", info->message);
        return;
    }
    if (r->status == RECTCAL_OK && r->dropped_views) {
        int i, k, n_dropped = 0, first = 1;
        for (i = 0; i < r->n_views && i < RECTCAL_MAX_VIEWS; i++)
            n_dropped += (int)((r->dropped_views >> i) & 1u);
        k = snprintf(buf, size, "calibrated from %d of %d views; dropped", r->n_views - n_dropped,
                     r->n_views);
        for (i = 0; i < r->n_views && i < RECTCAL_MAX_VIEWS && k >= 0 && (size_t)k < size; i++)
            if ((r->dropped_views >> i) & 1u) {
                k += snprintf(buf + k, size - (size_t)k,
                              "%s %s (the other views' calibration misses it by %.2f px rms, "
                              "%.1f times their noise of %.3f px)",
                              first ? "" : ",", result_json_view_name(num, sizeof(num), info, i),
                              r->views[i].left_out_rms_px, r->views[i].left_out_ratio,
                              r->views[i].left_out_noise_px);
                first = 0;
            }
        return;
    }
    if (r->status == RECTCAL_OK) {
        snprintf(buf, size, "calibrated from %d views", r->n_views);
        return;
    }
    if (r->status == RECTCAL_ERR_UNDERDETERMINED && r->advice == RECTCAL_ADVICE_CHECK_VIEWS &&
        r->has_jackknife && r->cam.fx > 0.0) {
        disagreement_message(buf, size, r, info);
        return;
    }
    if (r->status == RECTCAL_ERR_UNDERDETERMINED && r->method == RECTCAL_METHOD_REFINED &&
        (unsigned)r->weakest < (unsigned)RECTCAL_PARAM_COUNT) {
        /* the larger of the two sigmas of f where the views' jackknife ran
         * (rectcald's target_sigma_f decides on it: a session that misses
         * its target keeps its calibration's numbers, and so f) */
        double rel = r->rel_sigma[RECTCAL_PARAM_FX];
        int over_views = r->has_jackknife && r->cam.fx > 0.0 &&
                         r->sigma_jackknife.fx / r->cam.fx > rel;
        if (over_views)
            rel = r->sigma_jackknife.fx / r->cam.fx;
        snprintf(buf, size,
                 "the views cannot pin the calibration down: f is uncertain by %.2g%% (1 sigma%s), "
                 "above the limit; the weakest parameter is %s (relative sigma %.2g); %s",
                 100.0 * rel, over_views ? ", over the views" : "", rectcal_param_name(r->weakest),
                 r->rel_sigma[r->weakest], rectcal_advice_str(r->advice));
        return;
    }
    if (r->status == RECTCAL_AMBIGUOUS) {
        snprintf(buf, size, "%d candidate calibrations: %s", r->n_candidates,
                 rectcal_status_str(r->status));
        return;
    }
    buf[0] = '\0';
    if (r->bad_view >= 0) {
        int k = snprintf(buf, size, "view %s: ", result_json_view_name(num, sizeof(num), info,
                                                                        r->bad_view));
        n = k > 0 && (size_t)k < size ? (size_t)k : 0;
    }
    if (r->status == RECTCAL_ERR_PARALLEL_SIDES && side) {
        /* The library's words name no side; with the pair known, say which. */
        snprintf(buf + n, size - n,
                 "sides %.2s and %.2s are parallel in the image (a fronto-parallel view); tilt "
                 "the rectangle by 20 degrees or more",
                 side, side + 3);
        return;
    }
    if (side) {
        int k = snprintf(buf + n, size - n, "side %s: ", side);
        n += k > 0 && (size_t)k < size - n ? (size_t)k : 0;
    }
    if (r->status == RECTCAL_ERR_NOT_CONVERGED && info && info->iterations_option) {
        /* lib/ gives not_converged for two causes: the stop rule not met
         * within max_rounds (stop reason max_rounds), and a result that is
         * not finite (a safety net, lib/candidates.c). Only the first is
         * helped by more rounds, and only when the user set none. */
        int limit = !info->iterations_given &&
                    (info->round_limit_hit || r->stop_reason == RECTCAL_STOP_MAX_ROUNDS);
        if (limit)
            snprintf(buf + n, size - n,
                     "the paper's alternation did not settle within its limit of rounds (the "
                     "paper's stop rule); give %s N to run N rounds without the stop rule and "
                     "judge the result by its residuals and sigmas, or add views tilted about "
                     "other axes",
                     info->iterations_option);
        else if (info->iterations_given)
            snprintf(buf + n, size - n,
                     "the solve gave no finite calibration with the rounds %s asked for (more "
                     "rounds would not help); add views tilted about other axes, or leave %s out "
                     "to use the paper's stop rule",
                     info->iterations_option, info->iterations_option);
        else
            snprintf(buf + n, size - n,
                     "the solve gave no finite calibration (the alternation stopped before its "
                     "round limit, so more rounds would not help); add views tilted about other "
                     "axes");
        return;
    }
    snprintf(buf + n, size - n, "%s", rectcal_status_str(r->status));
}

/* ---- sections ------------------------------------------------------------ */

typedef void (*section_fn)(json_writer_t *w, const rectcal_result_t *r,
                           const result_json_info_t *info);

static int is_ok(const rectcal_result_t *r)
{
    return r->status == RECTCAL_OK;
}

/* format, status, message, the error's view and side, image, method */
static void section_header(json_writer_t *w, const rectcal_result_t *r,
                           const result_json_info_t *info)
{
    char msg[768], num[16];
    const char *method = result_json_method_name(r->method);
    json_kv_str(w, "format", RESULT_JSON_FORMAT);
    json_kv_str(w, "status", rectcal_status_name(r->status));
    result_json_message(msg, sizeof(msg), r, info);
    json_kv_str(w, "message", msg);
    if (!is_ok(r) && r->status != RECTCAL_AMBIGUOUS) {
        if (r->bad_view >= 0)
            json_kv_str(w, "view", result_json_view_name(num, sizeof(num), info, r->bad_view));
        if (bad_side_name(r))
            json_kv_str(w, "side", bad_side_name(r));
    }
    if (info && info->width > 0 && info->height > 0) {
        json_key(w, "image");
        json_begin_array(w);
        json_int(w, info->width);
        json_int(w, info->height);
        json_end_array(w);
    }
    if (method)
        json_kv_str(w, "method", method);
}

/* fx, fy, u0, v0, lambda, lambda_estimated, k, aspect, rms */
static void section_intrinsics(json_writer_t *w, const rectcal_result_t *r,
                               const result_json_info_t *info)
{
    int q = r->dist.n;
    (void)info;
    if (!is_ok(r))
        return;
    json_kv_num(w, "fx", r->cam.fx);
    json_kv_num(w, "fy", r->cam.fy);
    json_kv_num(w, "u0", r->cam.u0);
    json_kv_num(w, "v0", r->cam.v0);
    json_kv_num(w, "lambda", r->lambda);
    json_kv_bool(w, "lambda_estimated", r->lambda_estimated);
    if (q >= 0 && q <= RECTCAL_MAX_RADIAL)
        json_kv_nums(w, "k", r->dist.k, q);
    json_kv_num(w, "aspect", r->aspect);
    json_kv_num(w, "rms", r->rms_px);
}

/* iterations, stop_reason, refine_iterations */
static void section_iterations(json_writer_t *w, const rectcal_result_t *r,
                               const result_json_info_t *info)
{
    (void)info;
    if (!is_ok(r))
        return;
    json_kv_int(w, "iterations", r->iterations);
    json_kv_str(w, "stop_reason", result_json_stop_name(r->stop_reason));
    if (r->method == RECTCAL_METHOD_REFINED)
        json_kv_int(w, "refine_iterations", r->refine_iterations);
}

/* [u, v] of finite numbers */
static void pair(json_writer_t *w, const double p[2])
{
    json_begin_array(w);
    json_double(w, p[0]);
    json_double(w, p[1]);
    json_end_array(w);
}

static void write_view(json_writer_t *w, const rectcal_result_t *r, const result_json_info_t *info,
                       int i)
{
    const rectcal_view_result_t *v = &r->views[i];
    char num[16];
    int j;
    json_begin_object(w);
    json_kv_str(w, "name", result_json_view_name(num, sizeof(num), info, i));
    if (is_ok(r)) {
        json_kv_bool(w, "relabelled", v->relabelled);
        json_kv_num(w, "rms", v->rms_px);
        if (json_all_finite(&v->vertices[0][0], 8)) {
            json_key(w, "vertices");
            json_begin_array(w);
            for (j = 0; j < 4; j++)
                pair(w, v->vertices[j]);
            json_end_array(w);
        }
        result_json_write_pose(w, v);
        if (r->method == RECTCAL_METHOD_REFINED)
            result_json_write_view_diagnostics(w, r, i);
    }
    json_end_object(w);
}

void result_json_write_pose(json_writer_t *w, const rectcal_view_result_t *v)
{
    if (!v->has_pose || !json_all_finite(v->pose.R_cam_rect, 9) ||
        !json_all_finite(v->pose.T_cam_rect, 3))
        return;
    json_kv_num(w, "tilt_deg", v->tilt_deg);
    json_key(w, "pose");
    json_begin_object(w);
    json_kv_nums(w, "R_cam_rect", v->pose.R_cam_rect, 9);
    json_kv_nums(w, "T_cam_rect", v->pose.T_cam_rect, 3);
    json_end_object(w);
}

void result_json_write_view_diagnostics(json_writer_t *w, const rectcal_result_t *r, int i)
{
    const rectcal_view_result_t *v = &r->views[i];
    json_kv_int(w, "n_points", v->n_points);
    json_kv_num(w, "sigma_gain", v->sigma_gain);
    json_kv_bool(w, "redundant", (r->redundant_views >> i) & 1u);
    json_kv_num(w, "excess", v->excess);
    json_kv_bool(w, "inconsistent", (r->inconsistent_views >> i) & 1u);
    if (r->left_out_checked) {
        if (v->left_out_ratio >= 0.0) { /* -1: not measured, the keys left out */
            json_kv_num(w, "left_out_rms", v->left_out_rms_px);
            json_kv_num(w, "left_out_noise_px", v->left_out_noise_px);
            json_kv_num(w, "left_out_ratio", v->left_out_ratio);
        }
        json_kv_bool(w, "dropped", (r->dropped_views >> i) & 1u);
    }
}

/* views: one per input view, when the result says how many there were */
static void section_views(json_writer_t *w, const rectcal_result_t *r,
                          const result_json_info_t *info)
{
    int i, n = r->n_views;
    if (n <= 0 && info)
        n = info->n_names; /* an error before the solve counted the views */
    if (n <= 0)
        return;
    if (n > RECTCAL_MAX_VIEWS)
        n = RECTCAL_MAX_VIEWS;
    json_key(w, "views");
    json_begin_array(w);
    for (i = 0; i < n; i++) {
        if (i < r->n_views)
            write_view(w, r, info, i);
        else {
            char num[16];
            json_begin_object(w);
            json_kv_str(w, "name", result_json_view_name(num, sizeof(num), info, i));
            json_end_object(w);
        }
    }
    json_end_array(w);
}

/* candidates: every calibration the views admit, with "ambiguous" */
static void section_candidates(json_writer_t *w, const rectcal_result_t *r,
                               const result_json_info_t *info)
{
    int i, j, n = r->n_candidates;
    if (r->status != RECTCAL_AMBIGUOUS)
        return;
    if (n < 0)
        n = 0;
    if (n > RECTCAL_MAX_CANDIDATES)
        n = RECTCAL_MAX_CANDIDATES;
    json_key(w, "candidates");
    json_begin_array(w);
    for (i = 0; i < n; i++) {
        const rectcal_candidate_t *c = &r->candidates[i];
        json_begin_object(w);
        json_kv_num(w, "fx", c->cam.fx);
        json_kv_num(w, "fy", c->cam.fy);
        json_kv_num(w, "u0", c->cam.u0);
        json_kv_num(w, "v0", c->cam.v0);
        json_kv_num(w, "lambda", c->lambda);
        if (c->dist.n >= 0 && c->dist.n <= RECTCAL_MAX_RADIAL)
            json_kv_nums(w, "k", c->dist.k, c->dist.n);
        json_kv_num(w, "aspect", c->aspect);
        json_kv_num(w, "rms", c->rms_px);
        json_key(w, "relabelled");
        json_begin_array(w);
        for (j = 0; j < r->n_views && j < RECTCAL_MAX_VIEWS; j++)
            if (c->relabelled & (1u << j)) {
                char num[16];
                json_str(w, result_json_view_name(num, sizeof(num), info, j));
            }
        json_end_array(w);
        json_end_object(w);
    }
    json_end_array(w);
}

/* One set of 1-sigmas (rectcal_sigma_t) as the object key. */
static void sigma_object(json_writer_t *w, const char *key, const rectcal_sigma_t *s, int q)
{
    json_key(w, key);
    json_begin_object(w);
    json_kv_num(w, "fx", s->fx);
    json_kv_num(w, "fy", s->fy);
    json_kv_num(w, "u0", s->u0);
    json_kv_num(w, "v0", s->v0);
    if (q >= 0 && q <= RECTCAL_MAX_RADIAL)
        json_kv_nums(w, "k", s->k, q);
    json_kv_num(w, "aspect", s->aspect);
    json_kv_num(w, "lambda", s->lambda);
    json_end_object(w);
}

/* sigma: the uncertainties, when the solve estimated them; sigma_jackknife
 * when the views' jackknife ran */
static void section_sigma(json_writer_t *w, const rectcal_result_t *r,
                          const result_json_info_t *info)
{
    (void)info;
    if (!is_ok(r) || !r->has_sigma)
        return;
    sigma_object(w, "sigma", &r->sigma, r->dist.n);
    if (r->has_jackknife)
        sigma_object(w, "sigma_jackknife", &r->sigma_jackknife, r->dist.n);
    json_kv_num(w, "noise_px", r->noise_px);
    json_kv_num(w, "condition", r->condition);
}

/* The views named by the bits of mask, as an array of names. */
static void view_list(json_writer_t *w, const char *key, uint32_t mask, const rectcal_result_t *r,
                      const result_json_info_t *info)
{
    char num[16];
    int i;
    json_key(w, key);
    json_begin_array(w);
    for (i = 0; i < r->n_views && i < RECTCAL_MAX_VIEWS; i++)
        if ((mask >> i) & 1u)
            json_str(w, result_json_view_name(num, sizeof(num), info, i));
    json_end_array(w);
}

/* "dropped": each view the leave-one-view-out check dropped, with its
 * reason and, as "holdout" says of a held-out view, its residual under the
 * final calibration (its pose fitted, nothing else). */
static void section_dropped(json_writer_t *w, const rectcal_result_t *r,
                            const result_json_info_t *info)
{
    char num[16];
    int i;
    if (!r->dropped_views)
        return;
    json_key(w, "dropped");
    json_begin_array(w);
    for (i = 0; i < r->n_views && i < RECTCAL_MAX_VIEWS; i++) {
        const rectcal_view_result_t *v = &r->views[i];
        char why[256];
        if (!((r->dropped_views >> i) & 1u))
            continue;
        snprintf(why, sizeof(why),
                 "the calibration of the other views misses it by %.3f px rms, %.1f times "
                 "their noise of %.3f px, and they fit cleanly without it",
                 v->left_out_rms_px, v->left_out_ratio, v->left_out_noise_px);
        json_begin_object(w);
        json_kv_str(w, "name", result_json_view_name(num, sizeof(num), info, i));
        json_kv_str(w, "reason", "disagrees_with_others");
        json_kv_str(w, "message", why);
        json_kv_num(w, "left_out_rms", v->left_out_rms_px);
        json_kv_num(w, "left_out_noise_px", v->left_out_noise_px);
        json_kv_num(w, "left_out_ratio", v->left_out_ratio);
        json_kv_num(w, "rms", v->rms_px);
        json_kv_int(w, "n_points", v->n_points);
        json_kv_bool(w, "relabelled", v->relabelled);
        result_json_write_pose(w, v);
        json_end_object(w);
    }
    json_end_array(w);
}

/* The joint refinement's diagnostics (rectcal/refine.h): with status "ok"
 * after the refinement, and with "underdetermined" (why, and what view
 * would help). */
static void section_refine(json_writer_t *w, const rectcal_result_t *r,
                           const result_json_info_t *info)
{
    int i, under = r->status == RECTCAL_ERR_UNDERDETERMINED;
    if (r->method != RECTCAL_METHOD_REFINED || (!is_ok(r) && !under))
        return;
    json_kv_str(w, "refine_stop_reason", rectcal_refine_stop_name(r->refine_stop));
    if (under) {
        json_kv_int(w, "refine_iterations", r->refine_iterations);
        json_kv_num(w, "condition", r->condition);
    }
    json_key(w, "rel_sigma");
    json_begin_object(w);
    for (i = 0; i < RECTCAL_PARAM_COUNT; i++)
        json_kv_num(w, rectcal_param_name((rectcal_param_t)i), r->rel_sigma[i]);
    json_end_object(w);
    json_key(w, "weakest");
    json_begin_object(w);
    json_kv_str(w, "parameter", rectcal_param_name(r->weakest));
    if ((unsigned)r->weakest < (unsigned)RECTCAL_PARAM_COUNT)
        json_kv_num(w, "rel_sigma", r->rel_sigma[r->weakest]);
    json_kv_str(w, "advice", rectcal_advice_name(r->advice));
    json_kv_str(w, "message", rectcal_advice_str(r->advice));
    json_end_object(w);
    json_key(w, "warnings");
    json_begin_array(w);
    for (i = 0; i < RECTCAL_WARNING_COUNT; i++)
        if ((r->warnings >> i) & 1u) {
            json_begin_object(w);
            json_kv_str(w, "code", rectcal_warning_name((rectcal_warning_t)i));
            json_kv_str(w, "message", rectcal_warning_str((rectcal_warning_t)i));
            json_end_object(w);
        }
    json_end_array(w);
    if (under) {
        /* views that disagree (advice check_views): by how much, and which */
        if (r->has_jackknife && r->cam.fx > 0.0) {
            json_kv_num(w, "jackknife_rel_sigma_f", r->sigma_jackknife.fx / r->cam.fx);
            view_list(w, "inconsistent_views", r->inconsistent_views, r, info);
        }
        return;
    }
    json_kv_num(w, "local_noise_px", r->local_noise_px);
    json_kv_int(w, "n_params", r->n_params);
    json_kv_int(w, "rejected_candidates", r->rejected_candidates);
    json_kv_num(w, "robust_noise_px", r->robust_noise_px);
    json_kv_str(w, "loss", r->robust_loss_px > 0.0 ? rectcal_loss_name(r->robust_loss) : "none");
    json_kv_num(w, "loss_px", r->robust_loss_px);
    json_kv_int(w, "n_downweighted", r->n_downweighted);
    view_list(w, "redundant_views", r->redundant_views, r, info);
    view_list(w, "inconsistent_views", r->inconsistent_views, r, info);
    view_list(w, "joined_views", r->joined_views, r, info);
    json_kv_bool(w, "left_out_checked", r->left_out_checked);
    view_list(w, "dropped_views", r->dropped_views, r, info);
    section_dropped(w, r, info);
}

/* opencv: the distortion in OpenCV's forms (calfile.h), fitted here so
 * every JSON the tools print or save carries the same numbers. */
static void section_opencv(json_writer_t *w, const rectcal_result_t *r,
                           const result_json_info_t *info)
{
    calfile_opencv_t o;
    if (!is_ok(r) || !info || info->width < 2 || info->height < 2)
        return;
    /* A non-finite or non-positive camera has no OpenCV form to speak of;
     * its own keys are already missing. */
    if (calfile_opencv_compute(&o, r, info->width, info->height, info->opencv_tol_px) ==
            RECTCAL_ERR_NONFINITE ||
        o.status == RECTCAL_ERR_ARGUMENT)
        return;
    calfile_opencv_json(w, &o);
}

/* The order of the keys in the object. Add a section here to add keys. */
#define RESULT_JSON_SECTIONS(X) \
    X(section_header)           \
    X(section_intrinsics)       \
    X(section_iterations)       \
    X(section_sigma)            \
    X(section_refine)           \
    X(section_opencv)           \
    X(section_views)            \
    X(section_candidates)

#define SECTION_ENTRY_(fn) fn,
static const section_fn sections[] = {RESULT_JSON_SECTIONS(SECTION_ENTRY_)};
#undef SECTION_ENTRY_

void result_json_write(json_writer_t *w, const rectcal_result_t *r, const result_json_info_t *info)
{
    size_t i;
    json_begin_object(w);
    for (i = 0; i < sizeof(sections) / sizeof(sections[0]); i++)
        sections[i](w, r, info);
    if (info && info->extra)
        info->extra(w, r, info);
    json_end_object(w);
}

void result_json_write_error(json_writer_t *w, const char *status, const char *message,
                             const char *file, int line)
{
    json_begin_object(w);
    json_kv_str(w, "format", RESULT_JSON_FORMAT);
    json_kv_str(w, "status", status);
    json_kv_str(w, "message", message);
    if (file)
        json_kv_str(w, "file", file);
    if (line > 0)
        json_kv_int(w, "line", line);
    json_end_object(w);
}

typedef struct {
    const rectcal_result_t *r;
    const result_json_info_t *info;
} save_ctx_t;

static int write_result(FILE *out, void *ctx)
{
    const save_ctx_t *c = ctx;
    json_writer_t w;
    json_init(&w, out, 1);
    result_json_write(&w, c->r, c->info);
    json_end_line(&w);
    return atomic_stream_error(out);
}

int result_json_save(const char *path, const rectcal_result_t *r, const result_json_info_t *info,
                     atomic_step_t *failed)
{
    save_ctx_t c;
    c.r = r;
    c.info = info;
    return atomic_write_file(path, write_result, &c, failed);
}
