/*
 * solve_cli.c: the solver's options, summary and calibration files, for
 * `rectcal solve` and `rectcal calibrate` (solve_cli.h).
 *
 * Decisions where DESIGN.md leaves room (documented in --help and README):
 *   --aspect takes a number, W:H (16:9 is |AB|:|BC| = 16:9) or a paper
 *     preset (a4, letter, legal, -portrait): tools/common/aspect.h, the
 *     parser rectcald's aspect key uses too.
 *   --fix principal-point holds (u0, v0) at --principal-point U,V, or at
 *     the image centre ((width - 1)/2, (height - 1)/2) in the pixel
 *     convention of the files: (0,0) is the centre of the top-left pixel.
 *     --principal-point alone implies the fix.
 *   --fix k holds every radial term at --k K1[,K2] (terms not given are 0),
 *     or at zero; --fix k1 / --fix k2 hold one term. --k alone implies
 *     --fix k.
 *   --force reports a calibration the refinement finds underdetermined
 *     (sigma(f)/f above --max-rel-sigma-f, default 5%, the Jacobian's or,
 *     where the views disagree, the jackknife's: "underdetermined", exit 4,
 *     without it), with the warning "forced".
 *   --loss huber|cauchy with --loss-px C (default 0.5 px) is the
 *     refinement's robust loss against outlying points. Without --loss the
 *     refinement is least squares with the library's automatic robust
 *     stage (outlier_sigmas, --outlier-sigmas K, 0 turns it off);
 *     --loss none is least squares only.
 *   --drop-ratio Q is the leave-one-view-out check's threshold
 *     (drop_view_ratio: a view the other views' calibration misses by Q
 *     times their noise, and 3 times more than any other view, is dropped,
 *     by the leave-one-view-out check or as a view from elsewhere; or two
 *     from elsewhere, each missed by Q times the rest's noise; lib/views.c); --no-drop (or --drop-ratio 0) never drops a view, and
 *     in `rectcal calibrate` also turns off its search without each frame
 *     when no solution is found.
 *   --jackknife-min-views N is the views' jackknife's minimum
 *     (jackknife_min_views, default 5: with that many views in the fit,
 *     each is left out in turn and the spread of the others' calibrations
 *     is "sigma_jackknife"); --no-jackknife (or N = 0) turns it off. N
 *     must be 0 or at least 3.
 *   --holdout NAME[,NAME...] keeps those views out of the fit and checks
 *     them against the calibration (rectcal_calib_check_view): "holdout"
 *     in the JSON (and PREFIX.json), one entry per view with its rms (px)
 *     under the fitted calibration (its pose fitted, nothing else), or its
 *     error. A name no view has is a usage error.
 *   -o PREFIX writes PREFIX.yaml (OpenCV), PREFIX.ros.yaml (ROS) and
 *     PREFIX.json (calfile.h, each atomically) only when the status is ok.
 */
#include "solve_cli.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "aspect.h"
#include "atomic.h"
#include "calfile.h"
#include "cli.h"
#include "tool_exit.h"

/* Comma-separated radial terms, at most RECTCAL_MAX_RADIAL. */
static int parse_k(const char *s, double k[RECTCAL_MAX_RADIAL], int *n)
{
    char buf[128], *p, *comma;
    if (strlen(s) >= sizeof(buf))
        return 0;
    strcpy(buf, s);
    *n = 0;
    for (p = buf;; p = comma + 1) {
        comma = strchr(p, ',');
        if (comma)
            *comma = '\0';
        if (*n >= RECTCAL_MAX_RADIAL || !cli_parse_double(p, &k[*n]))
            return 0;
        (*n)++;
        if (!comma)
            return 1;
    }
}

static int parse_fix(const char *v, solve_cli_opts_t *o)
{
    char buf[128], *tok, *save = NULL;
    if (strlen(v) >= sizeof(buf))
        return 0;
    strcpy(buf, v);
    for (tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        if (strcmp(tok, "principal-point") == 0 || strcmp(tok, "pp") == 0)
            o->fix_pp = 1;
        else if (strcmp(tok, "k") == 0)
            o->p.fix_k |= RECTCAL_FIX_K1 | RECTCAL_FIX_K2;
        else if (strcmp(tok, "k1") == 0)
            o->p.fix_k |= RECTCAL_FIX_K1;
        else if (strcmp(tok, "k2") == 0)
            o->p.fix_k |= RECTCAL_FIX_K2;
        else
            return 0;
    }
    return 1;
}

void solve_cli_init(solve_cli_opts_t *o, const char *cmd_name)
{
    memset(o, 0, sizeof(*o));
    o->p = rectcal_calib_params_default();
    o->cmd_name = cmd_name;
}

int solve_cli_parse_option(solve_cli_opts_t *o, int argc, char **argv, int *i, char *msg,
                           size_t msg_size)
{
    const char *a = argv[*i], *v;
    long n;
    if (strcmp(a, "-v") == 0 || strcmp(a, "--verbose") == 0) {
        o->verbose = 1;
        return 1;
    }
    if (strcmp(a, "-q") == 0 || strcmp(a, "--quiet") == 0) {
        o->quiet = 1;
        return 1;
    }
    if (strcmp(a, "--force") == 0) {
        o->p.force = 1;
        return 1;
    }
    if (strcmp(a, "--no-drop") == 0) {
        o->p.drop_view_ratio = 0.0;
        o->no_drop = 1;
        return 1;
    }
    if (strcmp(a, "--no-jackknife") == 0) {
        o->p.jackknife_min_views = 0;
        return 1;
    }
    /* Every other option takes a value. */
    if (!(strcmp(a, "--pixel-ratio") == 0 || strcmp(a, "--method") == 0 ||
          strcmp(a, "--iterations") == 0 || strcmp(a, "--distortion") == 0 ||
          strcmp(a, "--aspect") == 0 || strcmp(a, "--fix") == 0 ||
          strcmp(a, "--principal-point") == 0 || strcmp(a, "--k") == 0 ||
          strcmp(a, "--loss") == 0 || strcmp(a, "--loss-px") == 0 ||
          strcmp(a, "--outlier-sigmas") == 0 || strcmp(a, "--drop-ratio") == 0 ||
          strcmp(a, "--jackknife-min-views") == 0 ||
          strcmp(a, "--max-rel-sigma-f") == 0 || strcmp(a, "--holdout") == 0 ||
          strcmp(a, "-o") == 0 || strcmp(a, "--output") == 0))
        return 0;
    if (!(v = cli_value(argc, argv, i))) {
        snprintf(msg, msg_size, "%s needs a value", a);
        return -1;
    }
    if (strcmp(a, "--pixel-ratio") == 0) {
        if (strcmp(v, "unknown") == 0) {
            o->p.pixel_ratio_known = 0;
        } else if (cli_parse_double(v, &o->p.pixel_ratio) && o->p.pixel_ratio > 0) {
            o->p.pixel_ratio_known = 1;
        } else {
            snprintf(msg, msg_size,
                     "--pixel-ratio needs a number > 0 (dy/dx) or 'unknown'; got '%s'", v);
            return -1;
        }
    } else if (strcmp(a, "--method") == 0) {
        o->method_given = 1;
        if (strcmp(v, result_json_method_name(RECTCAL_METHOD_PAPER)) == 0)
            o->p.method = RECTCAL_METHOD_PAPER;
        else if (strcmp(v, result_json_method_name(RECTCAL_METHOD_REFINED)) == 0)
            o->p.method = RECTCAL_METHOD_REFINED;
        else {
            snprintf(msg, msg_size, "--method is 'paper' or 'refined'; got '%s'", v);
            return -1;
        }
    } else if (strcmp(a, "--iterations") == 0) {
        if (!cli_parse_int(v, 0, 100000, &n)) {
            snprintf(msg, msg_size, "--iterations needs an integer from 0 to 100000; got '%s'", v);
            return -1;
        }
        o->p.iterations = (int)n;
        o->iterations_given = 1;
    } else if (strcmp(a, "--distortion") == 0) {
        if (!cli_parse_int(v, 0, RECTCAL_MAX_RADIAL, &n)) {
            snprintf(msg, msg_size,
                     "--distortion needs the number of radial terms, 0 to %d; got '%s'",
                     RECTCAL_MAX_RADIAL, v);
            return -1;
        }
        o->p.n_radial = (int)n;
    } else if (strcmp(a, "--aspect") == 0) {
        if (aspect_parse(v, &o->p.aspect) != 0) {
            snprintf(msg, msg_size, "--aspect needs |AB|/|BC| as " ASPECT_FORMS "; got '%s'", v);
            return -1;
        }
    } else if (strcmp(a, "--fix") == 0) {
        if (!parse_fix(v, o)) {
            snprintf(msg, msg_size,
                     "--fix takes principal-point, k, k1 or k2 (comma-separated); got '%s'", v);
            return -1;
        }
    } else if (strcmp(a, "--principal-point") == 0) {
        if (!cli_parse_pair(v, o->pp)) {
            snprintf(msg, msg_size,
                     "--principal-point needs U,V in pixels, e.g. 319.5,239.5; got '%s'", v);
            return -1;
        }
        o->have_pp = o->fix_pp = 1;
    } else if (strcmp(a, "--k") == 0) {
        if (!parse_k(v, o->k, &o->n_k)) {
            snprintf(msg, msg_size, "--k needs 1 to %d numbers K1[,K2]; got '%s'",
                     RECTCAL_MAX_RADIAL, v);
            return -1;
        }
        o->have_k = 1;
    } else if (strcmp(a, "--loss") == 0) {
        o->loss_given = 1;
        if (strcmp(v, "none") == 0) {
            o->loss_given = 0;
            o->p.outlier_sigmas = 0.0;
        }
        else if (strcmp(v, rectcal_loss_name(RECTCAL_LOSS_HUBER)) == 0)
            o->p.refine_loss = RECTCAL_LOSS_HUBER;
        else if (strcmp(v, rectcal_loss_name(RECTCAL_LOSS_CAUCHY)) == 0)
            o->p.refine_loss = RECTCAL_LOSS_CAUCHY;
        else {
            snprintf(msg, msg_size, "--loss is none, huber or cauchy; got '%s'", v);
            return -1;
        }
    } else if (strcmp(a, "--loss-px") == 0) {
        if (!cli_parse_double(v, &o->p.refine_loss_px) || !(o->p.refine_loss_px > 0)) {
            snprintf(msg, msg_size,
                     "--loss-px needs the loss's scale in pixels, > 0 (about 2-3 times the "
                     "noise); got '%s'",
                     v);
            return -1;
        }
        o->loss_px_given = 1;
    } else if (strcmp(a, "--outlier-sigmas") == 0) {
        if (!cli_parse_double(v, &o->p.outlier_sigmas) || !(o->p.outlier_sigmas >= 0)) {
            snprintf(msg, msg_size,
                     "--outlier-sigmas needs a number of robust noise sigmas, >= 0 (5 is the "
                     "default, 0 turns the automatic robust stage off); got '%s'",
                     v);
            return -1;
        }
    } else if (strcmp(a, "--drop-ratio") == 0) {
        if (!cli_parse_double(v, &o->p.drop_view_ratio) || !(o->p.drop_view_ratio >= 0)) {
            snprintf(msg, msg_size,
                     "--drop-ratio needs a ratio of residual to noise, >= 0 (5 is the default, "
                     "0 turns the leave-one-view-out check off); got '%s'",
                     v);
            return -1;
        }
    } else if (strcmp(a, "--jackknife-min-views") == 0) {
        if (!cli_parse_int(v, 0, RECTCAL_MAX_VIEWS, &n) || n == 1 || n == 2) {
            snprintf(msg, msg_size,
                     "--jackknife-min-views needs a number of views: 0 (off) or 3..%d (5 is "
                     "the default); got '%s'",
                     RECTCAL_MAX_VIEWS, v);
            return -1;
        }
        o->p.jackknife_min_views = (int)n;
    } else if (strcmp(a, "--max-rel-sigma-f") == 0) {
        if (!cli_parse_double(v, &o->p.max_rel_sigma_f) || !(o->p.max_rel_sigma_f > 0)) {
            snprintf(msg, msg_size, "--max-rel-sigma-f needs a number > 0 (0.05 is 5%%); got '%s'",
                     v);
            return -1;
        }
    } else if (strcmp(a, "--holdout") == 0) {
        if (!*v) {
            snprintf(msg, msg_size, "--holdout needs view names, NAME[,NAME...]");
            return -1;
        }
        o->holdout = v;
    } else {
        if (!*v) {
            snprintf(msg, msg_size, "-o needs a PREFIX");
            return -1;
        }
        if (calfile_check_prefix(v, msg, msg_size) != 0)
            return -1;
        o->prefix = v;
    }
    return 1;
}

int solve_cli_option(void *ctx, int argc, char **argv, int *i, char *msg, size_t msg_size)
{
    return solve_cli_parse_option(ctx, argc, argv, i, msg, msg_size);
}

int solve_cli_finish(solve_cli_opts_t *o, char *msg, size_t msg_size)
{
    int i;
    if (o->have_k) {
        if (!(o->p.fix_k & (RECTCAL_FIX_K1 | RECTCAL_FIX_K2)))
            o->p.fix_k = RECTCAL_FIX_K1 | RECTCAL_FIX_K2;
        if (o->n_k > o->p.n_radial) {
            snprintf(msg, msg_size, "--k gives %d terms but --distortion is %d", o->n_k,
                     o->p.n_radial);
            return -1;
        }
        for (i = 0; i < RECTCAL_MAX_RADIAL; i++)
            o->p.k[i] = i < o->n_k ? o->k[i] : 0.0;
    } else if (o->p.fix_k) {
        o->p.k[0] = o->p.k[1] = 0.0;
    }
    if (o->loss_px_given && !o->loss_given) {
        snprintf(msg, msg_size, "--loss-px needs --loss huber or cauchy");
        return -1;
    }
    if (o->loss_given && !o->loss_px_given)
        o->p.refine_loss_px = 0.5;
    if (!o->loss_given)
        o->p.refine_loss_px = 0.0;
    return 0;
}

/* Counts the rounds (whether the round limit was reached: a failed
 * result cannot say so, result_json.h) and, with -v, prints them. */
static void on_round(const rectcal_round_t *r, void *ctx)
{
    solve_cli_opts_t *o = ctx;
    if (r->round > o->max_round)
        o->max_round = r->round;
    if (!o->verbose || o->quiet)
        return;
    fprintf(stderr,
            "rectcal %s: round %2d: fx %.6f fy %.6f u0 %.4f v0 %.4f k1 %.3e k2 %.3e aspect "
            "%.6f change %.2e cost %.3e px^2\n",
            o->cmd_name, r->round, r->cam.fx, r->cam.fy, r->cam.u0, r->cam.v0,
            r->dist.n > 0 ? r->dist.k[0] : 0, r->dist.n > 1 ? r->dist.k[1] : 0, r->aspect,
            r->change, r->cost);
}

void solve_cli_rounds_reset(solve_cli_opts_t *o)
{
    o->max_round = 0;
}

void solve_cli_rounds_info(result_json_info_t *info, const solve_cli_opts_t *o)
{
    info->iterations_option = "--iterations";
    info->iterations_given = o->iterations_given;
    info->round_limit_hit = o->p.iterations < 0 && o->max_round >= o->p.max_rounds;
}

void solve_cli_apply(solve_cli_opts_t *o, int width, int height)
{
    if (o->fix_pp) {
        o->p.fix_principal_point = 1;
        o->p.u0 = o->have_pp ? o->pp[0] : 0.5 * (width - 1);
        o->p.v0 = o->have_pp ? o->pp[1] : 0.5 * (height - 1);
    }
    o->p.on_round = on_round;
    o->p.on_round_ctx = o;
}

/* a / b, or 0 when b is 0 (a parameter held fixed) */
static double ratio_or_0(double a, double b)
{
    return b > 0.0 ? a / b : 0.0;
}

void solve_cli_summary(const rectcal_result_t *r, const result_json_info_t *info,
                       const solve_cli_opts_t *o, const char *message)
{
    int i;
    char num[16];
    if (r->status != RECTCAL_OK) {
        fprintf(stderr, "rectcal %s: %s: %s\n", o->cmd_name, rectcal_status_name(r->status),
                message);
        for (i = 0; r->status == RECTCAL_AMBIGUOUS && i < r->n_candidates; i++)
            fprintf(stderr,
                    "  candidate %d: fx %.2f fy %.2f u0 %.2f v0 %.2f aspect %.4f rms %.3f px\n",
                    i + 1, r->candidates[i].cam.fx, r->candidates[i].cam.fy,
                    r->candidates[i].cam.u0, r->candidates[i].cam.v0, r->candidates[i].aspect,
                    r->candidates[i].rms_px);
        return;
    }
    fprintf(stderr, "rectcal %s: %s (method %s)\n", o->cmd_name, message,
            result_json_method_name(r->method));
    fprintf(stderr, "  focal length     fx %.2f px, fy %.2f px (pixel ratio %.6f, %s)\n",
            r->cam.fx, r->cam.fy, r->lambda, r->lambda_estimated ? "estimated" : "given");
    fprintf(stderr, "  principal point  u0 %.2f px, v0 %.2f px%s\n", r->cam.u0, r->cam.v0,
            o->fix_pp ? " (fixed)" : "");
    fprintf(stderr, "  distortion      ");
    if (r->dist.n == 0)
        fprintf(stderr, " none (--distortion 0)");
    for (i = 0; i < r->dist.n; i++)
        fprintf(stderr, " k%d %.6f", i + 1, r->dist.k[i]);
    fprintf(stderr, "%s (the paper's correction model)\n", o->p.fix_k ? " (fixed)" : "");
    fprintf(stderr, "  rectangle        |AB|/|BC| %.5f%s\n", r->aspect,
            o->p.aspect > 0 ? " (given)" : "");
    fprintf(stderr, "  residual         rms %.3f px; %d rounds, stopped by %s\n", r->rms_px,
            r->iterations, result_json_stop_name(r->stop_reason));
    if (r->has_sigma) {
        fprintf(stderr, "  1-sigma          fx %.2f px, u0 %.2f px, v0 %.2f px", r->sigma.fx,
                r->sigma.u0, r->sigma.v0);
        for (i = 0; i < r->dist.n; i++)
            fprintf(stderr, ", k%d %.2g", i + 1, r->sigma.k[i]);
        fprintf(stderr, "; noise %.3f px (local %.3f px); condition %.3g\n", r->noise_px,
                r->local_noise_px, r->condition);
        if (r->has_jackknife)
            fprintf(stderr,
                    "  over the views   fx %.2f px, u0 %.2f px, v0 %.2f px (1-sigma, the views' "
                    "jackknife: %.1fx, %.1fx, %.1fx the above)\n",
                    r->sigma_jackknife.fx, r->sigma_jackknife.u0, r->sigma_jackknife.v0,
                    ratio_or_0(r->sigma_jackknife.fx, r->sigma.fx),
                    ratio_or_0(r->sigma_jackknife.u0, r->sigma.u0),
                    ratio_or_0(r->sigma_jackknife.v0, r->sigma.v0));
        fprintf(stderr, "  refinement       %d steps, %s\n", r->refine_iterations,
                rectcal_refine_stop_name(r->refine_stop));
    }
    for (i = 0; i < r->n_views; i++) {
        fprintf(stderr, "  view %-12s rms %.3f px",
                result_json_view_name(num, sizeof(num), info, i), r->views[i].rms_px);
        if (r->views[i].has_pose)
            fprintf(stderr, ", tilt %.1f deg", r->views[i].tilt_deg);
        if (r->method == RECTCAL_METHOD_REFINED) {
            if ((r->redundant_views >> i) & 1u)
                fprintf(stderr, ", redundant (adds %.1f%% at most)", 100.0 * r->views[i].sigma_gain);
            if ((r->inconsistent_views >> i) & 1u)
                fprintf(stderr, ", INCONSISTENT (residual %.1fx the local noise)",
                        sqrt(r->views[i].excess));
            if ((r->dropped_views >> i) & 1u)
                fprintf(stderr, "; DROPPED (that rms is under the calibration of the others, "
                                "which missed it by %.1fx their noise of %.3f px)",
                        r->views[i].left_out_ratio, r->views[i].left_out_noise_px);
            else if (r->left_out_checked && r->views[i].left_out_ratio >= 0.0)
                fprintf(stderr, ", left out %.1fx the others' noise", r->views[i].left_out_ratio);
            else if (r->left_out_checked)
                fprintf(stderr, ", left out: not measured (the others alone do not solve)");
        }
        fprintf(stderr, "%s\n", r->views[i].relabelled ? ", relabelled" : "");
    }
    for (i = 0; i < RECTCAL_WARNING_COUNT; i++)
        if ((r->warnings >> i) & 1u)
            fprintf(stderr, "  warning: %s\n", rectcal_warning_str((rectcal_warning_t)i));
    if (r->method == RECTCAL_METHOD_REFINED && r->advice != RECTCAL_ADVICE_NONE)
        fprintf(stderr, "  weakest: %s (relative sigma %.2g); %s\n",
                rectcal_param_name(r->weakest),
                (unsigned)r->weakest < RECTCAL_PARAM_COUNT ? r->rel_sigma[r->weakest] : 0.0,
                rectcal_advice_str(r->advice));
}

/* ---- held-out views ----------------------------------------------------------- */

int solve_cli_split_holdout(solve_cli_holdout_t *h, rectcal_view_t *fit_views,
                            const char **fit_names, int *n_fit, const solve_cli_opts_t *o,
                            const rectcal_view_t *views, const char *const *names, int n,
                            char *msg, size_t msg_size)
{
    char buf[1024], *tok, *save = NULL;
    int i, held[RECTCAL_MAX_VIEWS + 1] = {0};
    memset(h, 0, sizeof(*h));
    *n_fit = 0;
    if (o->holdout) {
        if (strlen(o->holdout) >= sizeof(buf)) {
            snprintf(msg, msg_size, "--holdout: a list of %zu bytes is too long",
                     strlen(o->holdout));
            return -1;
        }
        strcpy(buf, o->holdout);
        for (tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
            for (i = 0; i < n && i < RECTCAL_MAX_VIEWS; i++)
                if (strcmp(names[i], tok) == 0)
                    break;
            if (i == n || i == RECTCAL_MAX_VIEWS) {
                snprintf(msg, msg_size, "--holdout names '%s', which is none of the %d views", tok,
                         n);
                return -1;
            }
            held[i] = 1;
        }
    }
    for (i = 0; i < n; i++) {
        if (i < RECTCAL_MAX_VIEWS && held[i]) {
            h->index[h->n] = i;
            h->name[h->n++] = names[i];
            continue;
        }
        fit_views[*n_fit] = views[i];
        fit_names[(*n_fit)++] = names[i];
    }
    return 0;
}

void solve_cli_check_holdout(solve_cli_holdout_t *h, rectcal_calib_t *calib,
                             const rectcal_view_t *views, const rectcal_result_t *res,
                             int width, int height, const rectcal_calib_params_t *p)
{
    int i;
    for (i = 0; i < h->n; i++)
        h->status[i] = res->status == RECTCAL_OK
                           ? rectcal_calib_check_view(calib, &h->vr[i], &views[h->index[i]], res,
                                                      width, height, p)
                           : RECTCAL_ERR_ARGUMENT;
}

void solve_cli_holdout_json(json_writer_t *w, const solve_cli_holdout_t *h)
{
    int i;
    if (!h || h->n == 0)
        return;
    json_key(w, "holdout");
    json_begin_array(w);
    for (i = 0; i < h->n; i++) {
        const rectcal_view_result_t *v = &h->vr[i];
        json_begin_object(w);
        json_kv_str(w, "name", h->name[i]);
        json_kv_str(w, "status", rectcal_status_name(h->status[i]));
        if (h->status[i] == RECTCAL_OK) {
            json_kv_num(w, "rms", v->rms_px);
            json_kv_int(w, "n_points", v->n_points);
            json_kv_bool(w, "relabelled", v->relabelled);
            result_json_write_pose(w, v);
        } else {
            json_kv_str(w, "message", rectcal_status_str(h->status[i]));
        }
        json_end_object(w);
    }
    json_end_array(w);
}

void solve_cli_holdout_summary(const solve_cli_holdout_t *h, const rectcal_result_t *res,
                               const solve_cli_opts_t *o)
{
    int i;
    for (i = 0; !o->quiet && res->status == RECTCAL_OK && i < h->n; i++) {
        if (h->status[i] == RECTCAL_OK)
            fprintf(stderr, "  held out %-8s rms %.3f px under the calibration (noise %.3f px)\n",
                    h->name[i], h->vr[i].rms_px, res->noise_px);
        else
            fprintf(stderr, "  held out %-8s %s: %s\n", h->name[i],
                    rectcal_status_name(h->status[i]), rectcal_status_str(h->status[i]));
    }
}

/*
 * Where the paper's correction r (1 + k1 r^2 + k2 r^4) folds over: the
 * smallest distorted normalised radius r (the correction's argument,
 * rectcal/model.h: distorted -> ideal) at which its derivative
 * 1 + 3 k1 r^2 + 5 k2 r^4 reaches 0 (a quadratic in x = r^2); -1 when it
 * never does for r > 0. Compared with the frame corner's distorted
 * normalised radius.
 */
static double fold_radius(const rectcal_distortion_t *d)
{
    double a = d->n > 1 ? 5.0 * d->k[1] : 0.0, b = d->n > 0 ? 3.0 * d->k[0] : 0.0, x = -1.0;
    if (a == 0.0) {
        if (b < 0.0)
            x = -1.0 / b;
    } else {
        double disc = b * b - 4.0 * a, q, x1, x2;
        if (disc >= 0.0) {
            q = -0.5 * (b + (b >= 0 ? 1.0 : -1.0) * sqrt(disc)); /* no cancellation */
            x1 = q / a;
            x2 = q != 0.0 ? 1.0 / q : -1.0; /* the product of the roots is 1 / a */
            if (x1 > 0.0 && (x2 <= 0.0 || x1 < x2))
                x = x1;
            else if (x2 > 0.0)
                x = x2;
        }
    }
    return x > 0.0 ? sqrt(x) : -1.0;
}

/*
 * What to do when -o is refused because no OpenCV form holds the
 * calibration: its distortion folds over inside the frame (FOLD), or
 * fitting OpenCV's models to it failed otherwise (NO_FORM: its
 * coefficients overflow, for one, with a focal length so long that the
 * frame spans almost no normalised radius; calfile_check_result has
 * already refused non-finite numbers and fx, fy <= 0, so this is rare).
 */
#define FOLD_ADVICE                                                                        \
    "Few lenses do this: add views whose rectangle reaches into the frame's corners, or "  \
    "give the lens's distortion with --k K1[,K2] if it is known; without -o the "         \
    "calibration is printed as it is (\"opencv\": distortion_domain)"
#define NO_FORM_ADVICE                                                                     \
    "Run without -o to see the calibration as it is, and check the views: a calibration "  \
    "this far from an ordinary camera is more likely a wrong solve than a lens"

/* When the target test flags every view, the distortion is more likely
 * the fit bending to hold views that do not belong together than a lens. */
#define BENT_FIT_ADVICE                                                                    \
    "Every view's residuals are systematic (target_not_flat), so this is more likely the " \
    "fit bending to hold views that are not of one flat rectangle through one camera than " \
    "a lens: check that every view shows the same rectangle, flat, through the same "       \
    "camera and zoom (from 5 views a single view from elsewhere is usually found and dropped; "  \
    "here none was)"

/* The distortion that folds over inside the WIDTH x HEIGHT frame, and where. */
static void describe_fold(char *what, size_t size, const rectcal_result_t *res, int width,
                          int height)
{
    const rectcal_camera_t *c = &res->cam;
    double du = fmax(c->u0 + 0.5, width - 0.5 - c->u0) / c->fx;
    double dv = fmax(c->v0 + 0.5, height - 0.5 - c->v0) / c->fy;
    double rf = fold_radius(&res->dist);
    char where[160] = "", k[96] = "";
    int i, n = 0;
    for (i = 0; i < res->dist.n && n >= 0 && (size_t)n < sizeof(k); i++)
        n += snprintf(k + n, sizeof(k) - (size_t)n, "%s%.4g", i ? ", " : "", res->dist.k[i]);
    if (rf > 0)
        snprintf(where, sizeof(where),
                 " (its correction turns back at normalised radius %.3g, %.0f px from the "
                 "principal point; the frame's corner is at %.3g)",
                 rf, rf * c->fx, sqrt(du * du + dv * dv));
    snprintf(what, size, "the calibration's distortion (k = [%s]) folds over inside the %dx%d "
             "frame%s", k, width, height, where);
}

/*
 * The refusal of -o for a calibration no OpenCV form holds: WHAT it is and
 * why, that no file was written, and ADVICE. It exits 4 under the status
 * that says why, as every refusal that leaves nothing written.
 */
static void refuse_unholdable(char *msg, size_t msg_size, solve_cli_write_fail_t *fail,
                              rectcal_status_t status, const char *prefix, const char *what,
                              const char *advice)
{
    fail->status = rectcal_status_name(status);
    fail->exit_code = EXIT_NO_SOLUTION;
    snprintf(msg, msg_size,
             "%s, so no OpenCV or ROS file can hold it: none of %s.yaml, %s.ros.yaml, %s.json "
             "was written (any previous ones are kept). %s",
             what, prefix, prefix, prefix, advice);
}

int solve_cli_write_files(const solve_cli_opts_t *o, const rectcal_result_t *res,
                          const result_json_info_t *info, int width, int height,
                          const char *source, char *msg, size_t msg_size,
                          solve_cli_write_fail_t *fail)
{
    calfile_meta_t meta;
    calfile_opencv_t cv;
    calfile_fail_t why_fail;
    char why[1024];
    int e;
    if (res->status != RECTCAL_OK || !o->prefix)
        return 0;
    memset(&meta, 0, sizeof(meta));
    meta.width = width;
    meta.height = height;
    meta.source = source;
    e = calfile_write_why(o->prefix, res, info, &meta, &cv, why, sizeof(why), &why_fail);
    if (e < 0) {
        const char *hint = atomic_hint(e);
        snprintf(fail->file, sizeof(fail->file), "%s", why_fail.file[0] ? why_fail.file : o->prefix);
        fail->status = "io_error";
        fail->exit_code = EXIT_USAGE;
        if (why_fail.status != RECTCAL_OK) {
            /* Not an I/O error: the calibration solved, but no OpenCV form
             * holds it. Say why and what to do; nothing was written. */
            int fold = why_fail.status == RECTCAL_ERR_DISTORTION_DOMAIN;
            char what[512];
            if (fold)
                describe_fold(what, sizeof(what), res, width, height);
            else
                snprintf(what, sizeof(what),
                         "the calibration (fx %.6g, fy %.6g px for %dx%d frames) has no OpenCV "
                         "form (fitting OpenCV's distortion models to it gave %s)",
                         res->cam.fx, res->cam.fy, width, height,
                         rectcal_status_name(why_fail.status));
            refuse_unholdable(msg, msg_size, fail, why_fail.status, o->prefix, what,
                              result_every_view_flagged(res) ? BENT_FIT_ADVICE
                              : fold                  ? FOLD_ADVICE
                                                      : NO_FORM_ADVICE);
            return -1;
        }
        snprintf(msg, msg_size, "%s; %s", why,
                 e == -EINVAL ? "the calibration was not saved"
                 : *hint      ? hint
                              : "check the directory, its permissions and free space");
        return -1;
    }
    if (!o->quiet) {
        char line[512];
        calfile_opencv_summary(line, sizeof(line), &cv);
        fprintf(stderr, "rectcal %s: wrote %s.yaml, %s.ros.yaml, %s.json\n", o->cmd_name,
                o->prefix, o->prefix, o->prefix);
        fprintf(stderr, "rectcal %s: %s\n", o->cmd_name, line);
    }
    return 0;
}
