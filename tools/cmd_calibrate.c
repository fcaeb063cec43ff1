/*
 * cmd_calibrate.c: `rectcal calibrate IMAGE... [options] [-o PREFIX]`:
 * finds the rectangle in every frame (rectcal/detect.h, as `rectcal
 * detect` does), skips and names the frames it cannot use, calibrates
 * from the rest (rectcal/calib.h, as `rectcal solve` does) and answers
 * with the same "rectcal-result 1" JSON, plus "frames": what became of
 * each frame and why. Progress goes to stderr.
 *
 * A frame is skipped when it cannot be read, has another size than the
 * first one used, the rectangle is not found, several are, it is cut by
 * the border or blurred (the detector's statuses), or it is too frontal:
 * a pair of opposite sides so close to parallel that the view constrains
 * nothing (METHOD.md §10). "Too frontal" is judged from the quad: the
 * pair's meet, at distance d from the image centre, would be seen by a
 * camera with f equal to the image diagonal at a tilt of
 * atan(diagonal / d); below --min-tilt (1 degree: d beyond 57 diagonals)
 * the frame is skipped. The solver refuses views beyond 100 diagonals
 * itself; the margin keeps one bad view from failing the whole call.
 *
 * A frame whose quad lies within --same-view pixels (default 1.5, every
 * corner) of a frame already in use is the same view and is skipped
 * ("same_view", naming that frame): frames from a video hold each pose
 * for several frames, and the paper's linear solve refuses two views that
 * constrain the camera the same way (identical_views, lsolve.c), while
 * the refinement would count the held pose several times over. rectcald
 * takes one view per still pose the same way (stable_px, 1.5 px).
 *
 * When three or more frames are used and the solver finds no solution
 * (no valid root, no solution, not converged, underdetermined), each frame
 * is left out in turn; the solution with the smallest residual among
 * those that succeed is the answer, and the frame left out is named
 * "dropped" with the reason. --no-drop turns this off.
 *
 * --holdout NAME,... (solve_cli.h) keeps those frames (named after their
 * files, as in "frames") out of the fit and checks them against the
 * calibration: fate "held_out", and "holdout" in the JSON as with solve.
 *
 * Labels: the detector names AB the longer pair of sides in the image; the
 * solver relabels views that disagree (3+ views), or give --aspect.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "commands.h"
#include "detect_cli.h"
#include "detect_io.h"
#include "result_json.h"
#include "solve_cli.h"
#include "tool_exit.h"

static const cli_cmd_t cmd = {"calibrate", RESULT_JSON_FORMAT};

static void help(void)
{
    printf("usage: rectcal calibrate IMAGE... [options] [-o PREFIX]\n"
           "\n"
           "Finds the rectangle (a sheet of paper, a screen, the inner edge of a printed\n"
           "frame) in each IMAGE (PNG, JPEG, PGM/PPM; all of one size), skips the frames\n"
           "where it is missing, cut by the border, blurred or too frontal (and says\n"
           "why), and calibrates from the rest: 2 or more frames (3 or more with\n"
           "--pixel-ratio unknown). Prints one JSON object (\"rectcal-result 1\", the same\n"
           "as rectcal solve, with \"frames\" added) on stdout; progress on stderr.\n"
           "\n"
           "Detection:\n" DETECT_CLI_HELP
           "  --min-tilt DEG    skip frames where a pair of opposite sides is this close to\n"
           "                    parallel (the tilt a camera with f = the image diagonal\n"
           "                    would need); default 1\n"
           "  --same-view PX    skip a frame whose four corners are all within PX pixels\n"
           "                    of a frame already in use: the same view (a pose held in a\n"
           "                    video) counts once; default 1.5, 0 skips exact repeats only\n"
           "\n"
           "Calibration:\n");
    fputs(SOLVE_CLI_HELP, stdout);
    printf("  --help                   this text\n"
           "\n"
           "Exit status: 0 ok; 2 bad usage, no readable image or too few usable frames;\n"
           "3 ambiguous (all candidates in the JSON); 4 no solution.\n");
}

typedef enum { FRAME_USED, FRAME_SKIPPED, FRAME_DROPPED, FRAME_HELD_OUT } frame_fate_t;

typedef struct {
    const char *file;
    char name[OBS_NAME_MAX];
    frame_fate_t fate;
    const char *status;  /* the detector's (or the tool's) status name */
    char reason[384];
    int n[4];            /* points per side when detected */
    detect_io_frame_t *f;
} frame_t;

typedef struct {
    frame_t *frames;
    int n_frames;
    const solve_cli_holdout_t *hold; /* --holdout's views */
} frames_ctx_t;

static const char *const FATE_NAMES[] = {"used", "skipped", "dropped", "held_out"};

static void write_frames(json_writer_t *w, const rectcal_result_t *r,
                         const result_json_info_t *info)
{
    const frames_ctx_t *c = info->extra_ctx;
    int i, k;
    (void)r;
    json_key(w, "frames");
    json_begin_array(w);
    for (i = 0; i < c->n_frames; i++) {
        const frame_t *f = &c->frames[i];
        json_begin_object(w);
        json_kv_str(w, "file", f->file);
        json_kv_str(w, "name", f->name);
        json_kv_str(w, "fate", FATE_NAMES[f->fate]);
        json_kv_str(w, "status", f->status);
        if (f->reason[0])
            json_kv_str(w, "reason", f->reason);
        if (f->n[0] > 0) {
            json_key(w, "points");
            json_begin_array(w);
            for (k = 0; k < 4; k++)
                json_int(w, f->n[k]);
            json_end_array(w);
        }
        json_end_object(w);
    }
    json_end_array(w);
    solve_cli_holdout_json(w, c->hold);
}

/* The tilt (degrees) a camera with f = the image diagonal would need to see
 * the meet of lines a-b and c-d where it is: atan(diagonal / distance to
 * the image centre); 0 when they are parallel. */
static double pair_tilt_deg(const double a[2], const double b[2], const double c[2],
                            const double d[2], int width, int height)
{
    double l1[3] = {a[1] - b[1], b[0] - a[0], a[0] * b[1] - a[1] * b[0]};
    double l2[3] = {c[1] - d[1], d[0] - c[0], c[0] * d[1] - c[1] * d[0]};
    double x = l1[1] * l2[2] - l1[2] * l2[1], y = l1[2] * l2[0] - l1[0] * l2[2];
    double w = l1[0] * l2[1] - l1[1] * l2[0], diag = hypot(width, height), dist;
    if (w == 0.0)
        return 0.0;
    dist = hypot(x / w - 0.5 * (width - 1), y / w - 0.5 * (height - 1));
    return atan2(diag, dist) * 180.0 / 3.14159265358979323846;
}

/* Solves with the frames in the fit (FRAME_USED) except `leave_out` (-1:
 * none) into res, with calib (sized for every used frame). */
static rectcal_status_t solve_used(rectcal_result_t *res, rectcal_calib_t *calib,
                                   const frame_t *fr, int n, int leave_out, int width,
                                   int height, solve_cli_opts_t *so,
                                   const char **names, int *n_names)
{
    rectcal_view_t views[RECTCAL_MAX_VIEWS];
    int i, nv = 0;
    for (i = 0; i < n; i++) {
        if (fr[i].fate != FRAME_USED || i == leave_out || nv >= RECTCAL_MAX_VIEWS)
            continue;
        views[nv] = fr[i].f->det.view;
        names[nv++] = fr[i].name;
    }
    *n_names = nv;
    memset(res, 0, sizeof(*res));
    solve_cli_rounds_reset(so);
    rectcal_calib_solve(calib, res, views, nv, width, height, &so->p);
    return res->status;
}

static int no_solution(rectcal_status_t s)
{
    return s == RECTCAL_ERR_NO_ROOT || s == RECTCAL_ERR_NO_SOLUTION ||
           s == RECTCAL_ERR_NOT_CONVERGED || s == RECTCAL_ERR_UNDERDETERMINED;
}

/* calibrate's own options, then the detection and the solver options. */
typedef struct {
    rectcal_detect_params_t *dp;
    solve_cli_opts_t *so;
    double *min_tilt;
    double *same_view_px;
} options_t;

static int option(void *ctx, int argc, char **argv, int *i, char *msg, size_t msg_size)
{
    options_t *o = ctx;
    const char *a = argv[*i];
    int r;
    if (strcmp(a, "--min-tilt") == 0) {
        if (!cli_parse_double(cli_value(argc, argv, i), o->min_tilt) || *o->min_tilt < 0.0 ||
            *o->min_tilt >= 90.0) {
            snprintf(msg, msg_size, "--min-tilt needs degrees from 0 to 90");
            return -1;
        }
        return 1;
    }
    if (strcmp(a, "--same-view") == 0) {
        if (!cli_parse_double(cli_value(argc, argv, i), o->same_view_px) ||
            *o->same_view_px < 0.0 || *o->same_view_px > 1000.0) {
            snprintf(msg, msg_size, "--same-view needs pixels from 0 to 1000");
            return -1;
        }
        return 1;
    }
    r = detect_cli_parse_option(o->dp, argc, argv, i, msg, msg_size);
    return r != 0 ? r : solve_cli_parse_option(o->so, argc, argv, i, msg, msg_size);
}

int cmd_calibrate(int argc, char **argv)
{
    rectcal_detect_params_t dp = rectcal_detect_params_default();
    solve_cli_opts_t so;
    frame_t *fr = NULL;
    frames_ctx_t ctx;
    rectcal_result_t *res = NULL, *trial = NULL;
    result_json_info_t info;
    const char *names[RECTCAL_MAX_VIEWS], *trial_names[RECTCAL_MAX_VIEWS];
    double min_tilt = 1.0, same_view_px = 1.5;
    int i, k, rc = EXIT_USAGE, n_frames = 0, n_used = 0, n_same = 0, width = 0, height = 0;
    int n_names = 0, dropped = -1, n_fit = 0, max_pts = 2;
    int used[RECTCAL_MAX_VIEWS];                  /* frame of each used view */
    rectcal_view_t used_views[RECTCAL_MAX_VIEWS], fit_views[RECTCAL_MAX_VIEWS];
    const char *used_names[RECTCAL_MAX_VIEWS], *fit_names[RECTCAL_MAX_VIEWS];
    solve_cli_holdout_t *hold = NULL;
    const char **files = NULL;
    rectcal_calib_t *calib;
    void *mem = NULL;
    size_t size;
    char msg[1024], message[2048];
    json_writer_t w;

    solve_cli_init(&so, "calibrate");
    fr = calloc((size_t)argc, sizeof(*fr));
    res = calloc(1, sizeof(*res));
    trial = calloc(1, sizeof(*trial));
    hold = calloc(1, sizeof(*hold));
    if (!fr || !res || !trial || !hold) {
        rc = cli_error(&cmd, "io_error", "out of memory", NULL, 0, EXIT_USAGE);
        goto done;
    }
    files = calloc((size_t)argc, sizeof(*files));
    if (!files) {
        rc = cli_error(&cmd, "io_error", "out of memory", NULL, 0, EXIT_USAGE);
        goto done;
    }
    {
        options_t o = {&dp, &so, &min_tilt, &same_view_px};
        cli_args_t args = {NULL, 0, option, &o, files, argc, NULL, 0, help,
                           "rectcal calibrate IMAGE... [options] [-o PREFIX]"};
        if ((rc = cli_scan(&cmd, &args, argc, argv)) >= 0)
            goto done;
        for (n_frames = 0; n_frames < args.n_pos; n_frames++)
            fr[n_frames].file = files[n_frames];
    }
    if (n_frames == 0) {
        rc = cli_usage_error(&cmd, "no image given; usage: rectcal calibrate IMAGE... [options]");
        goto done;
    }
    if (solve_cli_finish(&so, msg, sizeof(msg)) < 0) {
        rc = cli_usage_error(&cmd, "%s", msg);
        goto done;
    }

    /* detect in every frame */
    for (i = 0; i < n_frames; i++) {
        frame_t *f = &fr[i];
        image_status_t st;
        detect_io_view_name(f->name, f->file);
        for (k = 0; k < i; k++)
            if (strcmp(fr[k].name, f->name) == 0) { /* view names must be unique */
                char num[16];
                size_t len = strlen(f->name), nl;
                snprintf(num, sizeof(num), "-%d", (i + 1) % 100000);
                nl = strlen(num);
                memcpy(f->name + (len + nl < OBS_NAME_MAX ? len : OBS_NAME_MAX - 1 - nl), num,
                       nl + 1);
                break;
            }
        f->fate = FRAME_SKIPPED;
        f->f = malloc(sizeof(*f->f));
        if (!f->f) {
            rc = cli_error(&cmd, "io_error", "out of memory", NULL, 0, EXIT_USAGE);
            goto done;
        }
        st = detect_io_frame(f->f, f->file, &dp, f->reason, sizeof(f->reason));
        if (st == IMAGE_OK &&
            detect_cli_roi_outside(&dp, f->f->gray.width, f->f->gray.height, msg, sizeof(msg))) {
            /* bad usage, the same for every frame of this size: say so once,
             * before the frames are judged one by one */
            rc = cli_usage_error(&cmd, "%s (%s)", msg, f->file);
            goto done;
        }
        if (st != IMAGE_OK) {
            f->status = image_status_name(st);
        } else if (width && (f->f->gray.width != width || f->f->gray.height != height)) {
            f->status = "size_mismatch";
            snprintf(f->reason, sizeof(f->reason), "%dx%d, the frames before it are %dx%d",
                     f->f->gray.width, f->f->gray.height, width, height);
        } else if (f->f->det.status != RECTCAL_OK) {
            f->status = rectcal_status_name(f->f->det.status);
            snprintf(f->reason, sizeof(f->reason), "%s (%s)", rectcal_status_str(f->f->det.status),
                     f->f->det.detail);
        } else {
            const double(*q)[2] = (const double(*)[2])f->f->det.quad;
            double t0 = pair_tilt_deg(q[0], q[1], q[3], q[2], f->f->gray.width, f->f->gray.height);
            double t1 = pair_tilt_deg(q[1], q[2], q[0], q[3], f->f->gray.width, f->f->gray.height);
            int same = -1;
            double dist = 0.0;
            for (k = 0; k < 4; k++)
                f->n[k] = f->f->det.view.n[k];
            for (k = 0; k < i && same < 0; k++)
                if (fr[k].fate == FRAME_USED) {
                    dist = detect_io_quad_distance(
                        (const double(*)[2])fr[k].f->det.quad, q);
                    if (dist <= same_view_px)
                        same = k;
                }
            f->status = "ok";
            if (same >= 0) {
                f->status = "same_view";
                snprintf(f->reason, sizeof(f->reason),
                         "the same view as %s (every corner within %.2f px of it; "
                         "--same-view %g): a pose held over several frames counts once",
                         fr[same].file, dist, same_view_px);
                n_same++;
            } else if (t0 < min_tilt || t1 < min_tilt) {
                f->status = "too_frontal";
                snprintf(f->reason, sizeof(f->reason),
                         "sides %s are nearly parallel in the image (a tilt of about %.2f "
                         "degrees); tilt the rectangle by 20 degrees or more",
                         t0 < t1 ? "AB and CD" : "BC and DA", t0 < t1 ? t0 : t1);
            } else if (n_used >= RECTCAL_MAX_VIEWS) {
                f->status = "too_many_views";
                snprintf(f->reason, sizeof(f->reason), "rectcal takes at most %d views",
                         RECTCAL_MAX_VIEWS);
            } else {
                f->fate = FRAME_USED;
                width = f->f->gray.width;
                height = f->f->gray.height;
                n_used++;
            }
        }
        if (!so.quiet) {
            if (f->fate == FRAME_USED)
                fprintf(stderr, "rectcal calibrate: %s: found, %d %d %d %d points, score %.2f\n",
                        f->file, f->n[0], f->n[1], f->n[2], f->n[3], f->f->det.score.total);
            else
                fprintf(stderr, "rectcal calibrate: %s: skipped: %s%s%s\n", f->file, f->status,
                        f->reason[0] ? ": " : "", f->reason);
        }
        if (f->fate != FRAME_USED) {
            detect_io_frame_free(f->f);
            free(f->f);
            f->f = NULL;
        }
    }

    /* the frames in use as views; --holdout's among them leave the fit */
    for (i = 0, k = 0; i < n_frames; i++)
        if (fr[i].fate == FRAME_USED) {
            used[k] = i;
            used_views[k] = fr[i].f->det.view;
            used_names[k++] = fr[i].name;
        }
    if (solve_cli_split_holdout(hold, fit_views, fit_names, &n_fit, &so, used_views, used_names,
                                n_used, msg, sizeof(msg)) != 0) {
        rc = cli_usage_error(&cmd, "%s of the frames in use (named after their files, as in "
                             "\"frames\")", msg);
        goto done;
    }
    for (k = 0; k < hold->n; k++) {
        frame_t *f = &fr[used[hold->index[k]]];
        f->fate = FRAME_HELD_OUT;
        snprintf(f->reason, sizeof(f->reason),
                 "held out of the fit (--holdout) and checked against the calibration");
    }
    ctx.frames = fr;
    ctx.n_frames = n_frames;
    ctx.hold = hold;
    memset(&info, 0, sizeof(info));
    solve_cli_rounds_info(&info, &so);
    info.width = width;
    info.height = height;
    info.extra = write_frames;
    info.extra_ctx = &ctx;
    if (n_fit < 2) {
        char held[32] = "";
        if (hold->n)
            snprintf(held, sizeof(held), ", %d of them held out", hold->n);
        snprintf(message, sizeof(message),
                 "%d usable frame%s of %d%s; 2 or more are needed in the fit (3 with "
                 "--pixel-ratio unknown): see \"frames\" for why the others were skipped",
                 n_used, n_used == 1 ? "" : "s", n_frames, held);
        res->status = RECTCAL_ERR_TOO_FEW_VIEWS;
        info.message = message;
        if (!so.quiet)
            fprintf(stderr, "rectcal calibrate: %s\n", message);
        json_init(&w, stdout, 1);
        result_json_write(&w, res, &info);
        rc = cli_finish(&w, EXIT_USAGE);
        goto done;
    }

    /* one engine for every solve and check, sized for all frames in use */
    for (i = 0; i < n_used; i++)
        for (k = 0; k < 4; k++)
            max_pts = used_views[i].n[k] > max_pts ? used_views[i].n[k] : max_pts;
    size = rectcal_calib_size(n_used, max_pts);
    mem = size ? malloc(size) : NULL;
    calib = mem ? rectcal_calib_init(mem, size, n_used, max_pts) : NULL;
    if (!calib) {
        snprintf(message, sizeof(message),
                 "cannot set up the solver for %d views of up to %d points per side (%zu "
                 "bytes); give fewer --points",
                 n_used, max_pts, size);
        rc = cli_error(&cmd, rectcal_status_name(RECTCAL_ERR_CAPACITY), message, NULL, 0,
                       EXIT_USAGE);
        goto done;
    }

    /* solve; when that finds nothing, without each frame in turn */
    solve_cli_apply(&so, width, height);
    if (!so.quiet)
    {
        char same[96] = "";
        if (n_same)
            snprintf(same, sizeof(same), "; %d repeat%s a view already in use (same_view)",
                     n_same, n_same == 1 ? "s" : "");
        fprintf(stderr, "rectcal calibrate: solving with %d of %d frames%s%s\n", n_fit, n_frames,
                hold->n ? " (the others skipped or held out)" : "", same);
    }
    solve_used(res, calib, fr, n_frames, -1, width, height, &so, names, &n_names);
    if (no_solution(res->status) && n_fit >= 3 && !so.no_drop) {
        rectcal_status_t first = res->status;
        double best_rms = HUGE_VAL;
        if (!so.quiet)
            fprintf(stderr, "rectcal calibrate: %s with all %d; trying without each frame\n",
                    rectcal_status_name(first), n_fit);
        for (i = 0; i < n_frames; i++) {
            int nt;
            if (fr[i].fate != FRAME_USED)
                continue;
            if (solve_used(trial, calib, fr, n_frames, i, width, height, &so, trial_names,
                           &nt) ==
                    RECTCAL_OK &&
                trial->rms_px < best_rms) {
                best_rms = trial->rms_px;
                dropped = i;
            }
        }
        if (dropped >= 0) {
            solve_used(res, calib, fr, n_frames, dropped, width, height, &so, names,
                       &n_names);
            fr[dropped].fate = FRAME_DROPPED;
            fr[dropped].status = "ok";
            snprintf(fr[dropped].reason, sizeof(fr[dropped].reason),
                     "with it the solver found no solution (%s); without it, the smallest "
                     "residual of the frames left out in turn",
                     rectcal_status_name(first));
            if (!so.quiet)
                fprintf(stderr, "rectcal calibrate: dropped %s (%s)\n", fr[dropped].file,
                        fr[dropped].reason);
        } else {
            solve_used(res, calib, fr, n_frames, -1, width, height, &so, names, &n_names);
        }
    }
    /* a view the solver's leave-one-view-out check dropped: that frame's fate */
    for (i = 0; res->status == RECTCAL_OK && i < n_names; i++)
        if ((res->dropped_views >> i) & 1u)
            for (k = 0; k < n_frames; k++)
                if (fr[k].fate == FRAME_USED && strcmp(fr[k].name, names[i]) == 0) {
                    fr[k].fate = FRAME_DROPPED;
                    snprintf(fr[k].reason, sizeof(fr[k].reason),
                             "the calibration of the other frames misses it by %.3f px rms, "
                             "%.1f times their noise of %.3f px, and no other frame stands out "
                             "(\"dropped\"; its residual under the calibration: %.3f px)",
                             res->views[i].left_out_rms_px, res->views[i].left_out_ratio,
                             res->views[i].left_out_noise_px, res->views[i].rms_px);
                    if (!so.quiet)
                        fprintf(stderr, "rectcal calibrate: dropped %s (%s)\n", fr[k].file,
                                fr[k].reason);
                }
    solve_cli_check_holdout(hold, calib, used_views, res, width, height, &so.p);
    info.view_names = names;
    info.n_names = n_names;
    rc = tool_exit_for_status(res->status);

    if (res->status == RECTCAL_OK && so.prefix) {
        char source[1024];
        solve_cli_write_fail_t wf;
        int n = snprintf(source, sizeof(source), "rectcal calibrate");
        for (i = 0; i < n_frames && n >= 0 && (size_t)n < sizeof(source); i++)
            if (fr[i].fate == FRAME_USED)
                n += snprintf(source + n, sizeof(source) - (size_t)n, " %s", fr[i].file);
        if (solve_cli_write_files(&so, res, &info, width, height, source, message,
                                  sizeof(message), &wf) < 0) {
            rc = cli_error(&cmd, wf.status, message, wf.file, 0, wf.exit_code);
            goto done;
        }
    }
    result_json_message(message, sizeof(message), res, &info);
    if (!so.quiet || res->status != RECTCAL_OK)
        solve_cli_summary(res, &info, &so, message);
    solve_cli_holdout_summary(hold, res, &so);
    json_init(&w, stdout, 1);
    result_json_write(&w, res, &info);
    rc = cli_finish(&w, rc);

done:
    for (i = 0; fr && i < n_frames; i++)
        if (fr[i].f) {
            detect_io_frame_free(fr[i].f);
            free(fr[i].f);
        }
    free(fr);
    free(res);
    free(trial);
    free(hold);
    free(mem);
    free(files);
    return rc;
}
