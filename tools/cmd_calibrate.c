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

/* One call: its frames, what became of them, and the options they share. */
typedef struct {
    frame_t *fr;
    int n_frames;
    int n_used;   /* frames that are views (FRAME_USED so far) */
    int n_same;   /* frames skipped as a view already in use */
    int width, height; /* of the frames in use (0: none yet) */
    rectcal_detect_params_t dp;
    solve_cli_opts_t so;
    double min_tilt, same_view_px;
} calibrate_t;

/* Frame i's view name: its file's, made unique with "-<i+1>" when an
 * earlier frame has it (view names must be unique). */
static void name_frame(frame_t *fr, int i)
{
    frame_t *f = &fr[i];
    int k;
    detect_io_view_name(f->name, f->file);
    for (k = 0; k < i; k++)
        if (strcmp(fr[k].name, f->name) == 0) {
            char num[16];
            size_t len = strlen(f->name), nl;
            snprintf(num, sizeof(num), "-%d", (i + 1) % 100000);
            nl = strlen(num);
            memcpy(f->name + (len + nl < OBS_NAME_MAX ? len : OBS_NAME_MAX - 1 - nl), num, nl + 1);
            return;
        }
}

/* The verdict on frame i, whose rectangle was found: the same view as a
 * frame in use, too frontal, one view too many, or used. */
static void judge_found(calibrate_t *c, int i)
{
    frame_t *f = &c->fr[i];
    const double(*q)[2] = (const double(*)[2])f->f->det.quad;
    int w = f->f->gray.width, h = f->f->gray.height, same = -1, k;
    double t0 = pair_tilt_deg(q[0], q[1], q[3], q[2], w, h);
    double t1 = pair_tilt_deg(q[1], q[2], q[0], q[3], w, h), dist = 0.0;
    for (k = 0; k < 4; k++)
        f->n[k] = f->f->det.view.n[k];
    for (k = 0; k < i && same < 0; k++)
        if (c->fr[k].fate == FRAME_USED) {
            dist = detect_io_quad_distance((const double(*)[2])c->fr[k].f->det.quad, q);
            if (dist <= c->same_view_px)
                same = k;
        }
    f->status = "ok";
    if (same >= 0) {
        f->status = "same_view";
        snprintf(f->reason, sizeof(f->reason),
                 "the same view as %s (every corner within %.2f px of it; --same-view %g): a "
                 "pose held over several frames counts once",
                 c->fr[same].file, dist, c->same_view_px);
        c->n_same++;
    } else if (t0 < c->min_tilt || t1 < c->min_tilt) {
        f->status = "too_frontal";
        snprintf(f->reason, sizeof(f->reason),
                 "sides %s are nearly parallel in the image (a tilt of about %.2f degrees); "
                 "tilt the rectangle by 20 degrees or more",
                 t0 < t1 ? "AB and CD" : "BC and DA", t0 < t1 ? t0 : t1);
    } else if (c->n_used >= RECTCAL_MAX_VIEWS) {
        f->status = "too_many_views";
        snprintf(f->reason, sizeof(f->reason), "rectcal takes at most %d views",
                 RECTCAL_MAX_VIEWS);
    } else {
        f->fate = FRAME_USED;
        c->width = w;
        c->height = h;
        c->n_used++;
    }
}

/* Reads frame i, finds the rectangle in it and judges it (a frame not in
 * use is released at once). Returns -1, or the exit code of an error that
 * ends the call (out of memory; a --roi outside the frame). */
static int detect_frame(calibrate_t *c, int i)
{
    frame_t *f = &c->fr[i];
    char msg[1024];
    image_status_t st;
    name_frame(c->fr, i);
    f->fate = FRAME_SKIPPED;
    f->f = malloc(sizeof(*f->f));
    if (!f->f)
        return cli_error(&cmd, "io_error", "out of memory", NULL, 0, EXIT_USAGE);
    st = detect_io_frame(f->f, f->file, &c->dp, f->reason, sizeof(f->reason));
    if (st == IMAGE_OK &&
        detect_cli_roi_outside(&c->dp, f->f->gray.width, f->f->gray.height, msg, sizeof(msg)))
        /* bad usage, the same for every frame of this size: say so once,
         * before the frames are judged one by one */
        return cli_usage_error(&cmd, "%s (%s)", msg, f->file);
    if (st != IMAGE_OK) {
        f->status = image_status_name(st);
    } else if (c->width && (f->f->gray.width != c->width || f->f->gray.height != c->height)) {
        f->status = "size_mismatch";
        snprintf(f->reason, sizeof(f->reason), "%dx%d, the frames before it are %dx%d",
                 f->f->gray.width, f->f->gray.height, c->width, c->height);
    } else if (f->f->det.status != RECTCAL_OK) {
        f->status = rectcal_status_name(f->f->det.status);
        snprintf(f->reason, sizeof(f->reason), "%s (%s)", rectcal_status_str(f->f->det.status),
                 f->f->det.detail);
    } else {
        judge_found(c, i);
    }
    if (!c->so.quiet) {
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
    return -1;
}

/* The answer when fewer than 2 frames are left in the fit: too_few_views,
 * with "frames" saying why the others were skipped. */
static int too_few_frames(const calibrate_t *c, const solve_cli_holdout_t *hold,
                          result_json_info_t *info, rectcal_result_t *res)
{
    char held[32] = "", message[2048];
    json_writer_t w;
    if (hold->n)
        snprintf(held, sizeof(held), ", %d of them held out", hold->n);
    snprintf(message, sizeof(message),
             "%d usable frame%s of %d%s; 2 or more are needed in the fit (3 with "
             "--pixel-ratio unknown): see \"frames\" for why the others were skipped",
             c->n_used, c->n_used == 1 ? "" : "s", c->n_frames, held);
    res->status = RECTCAL_ERR_TOO_FEW_VIEWS;
    info->message = message;
    if (!c->so.quiet)
        fprintf(stderr, "rectcal calibrate: %s\n", message);
    json_init(&w, stdout, 1);
    result_json_write(&w, res, info);
    return cli_finish(&w, EXIT_USAGE);
}

/* One engine for every solve and check, sized for all frames in use, in
 * *mem (the caller frees it); NULL after the capacity error is answered
 * (*rc its exit code). */
static rectcal_calib_t *solver_for(const rectcal_view_t *views, int n, void **mem, int *rc)
{
    int i, k, max_pts = 2;
    size_t size;
    rectcal_calib_t *calib;
    char message[256];
    for (i = 0; i < n; i++)
        for (k = 0; k < 4; k++)
            max_pts = views[i].n[k] > max_pts ? views[i].n[k] : max_pts;
    size = rectcal_calib_size(n, max_pts);
    *mem = size ? malloc(size) : NULL;
    calib = *mem ? rectcal_calib_init(*mem, size, n, max_pts) : NULL;
    if (!calib) {
        snprintf(message, sizeof(message),
                 "cannot set up the solver for %d views of up to %d points per side (%zu "
                 "bytes); give fewer --points",
                 n, max_pts, size);
        *rc = cli_error(&cmd, rectcal_status_name(RECTCAL_ERR_CAPACITY), message, NULL, 0,
                        EXIT_USAGE);
    }
    return calib;
}

/* Solves with the frames in the fit into res (names: their views' names);
 * when that finds no solution with 3 or more, solves without each frame in
 * turn and keeps the smallest residual, naming the frame left out
 * "dropped" (not with --no-drop). trial is scratch for the turns. */
static void solve_dropping_a_frame(calibrate_t *c, rectcal_calib_t *calib, int n_fit,
                                   rectcal_result_t *res, rectcal_result_t *trial,
                                   const char **names, int *n_names)
{
    const char *trial_names[RECTCAL_MAX_VIEWS];
    rectcal_status_t first;
    double best_rms = HUGE_VAL;
    int i, nt, dropped = -1;
    frame_t *fr = c->fr;
    solve_used(res, calib, fr, c->n_frames, -1, c->width, c->height, &c->so, names, n_names);
    if (!no_solution(res->status) || n_fit < 3 || c->so.no_drop)
        return;
    first = res->status;
    if (!c->so.quiet)
        fprintf(stderr, "rectcal calibrate: %s with all %d; trying without each frame\n",
                rectcal_status_name(first), n_fit);
    for (i = 0; i < c->n_frames; i++)
        if (fr[i].fate == FRAME_USED &&
            solve_used(trial, calib, fr, c->n_frames, i, c->width, c->height, &c->so,
                       trial_names, &nt) == RECTCAL_OK &&
            trial->rms_px < best_rms) {
            best_rms = trial->rms_px;
            dropped = i;
        }
    /* the answer solved again: the turns overwrote the engine's state */
    solve_used(res, calib, fr, c->n_frames, dropped, c->width, c->height, &c->so, names,
               n_names);
    if (dropped < 0)
        return;
    fr[dropped].fate = FRAME_DROPPED;
    fr[dropped].status = "ok";
    snprintf(fr[dropped].reason, sizeof(fr[dropped].reason),
             "with it the solver found no solution (%s); without it, the smallest residual of "
             "the frames left out in turn",
             rectcal_status_name(first));
    if (!c->so.quiet)
        fprintf(stderr, "rectcal calibrate: dropped %s (%s)\n", fr[dropped].file,
                fr[dropped].reason);
}

/* A view the solver's leave-one-view-out check dropped: its frame's fate. */
static void mark_dropped_views(calibrate_t *c, const rectcal_result_t *res,
                               const char *const *names, int n_names)
{
    int i, k;
    for (i = 0; res->status == RECTCAL_OK && i < n_names; i++)
        if ((res->dropped_views >> i) & 1u)
            for (k = 0; k < c->n_frames; k++) {
                frame_t *f = &c->fr[k];
                if (f->fate != FRAME_USED || strcmp(f->name, names[i]) != 0)
                    continue;
                f->fate = FRAME_DROPPED;
                snprintf(f->reason, sizeof(f->reason),
                         "the calibration of the other frames misses it by %.3f px rms, %.1f "
                         "times their noise of %.3f px, and they fit cleanly without it "
                         "(\"dropped\"; its residual under the calibration: %.3f px)",
                         res->views[i].left_out_rms_px, res->views[i].left_out_ratio,
                         res->views[i].left_out_noise_px, res->views[i].rms_px);
                if (!c->so.quiet)
                    fprintf(stderr, "rectcal calibrate: dropped %s (%s)\n", f->file, f->reason);
            }
}

/* The files' "source": the command and the frames in use. */
static void describe_source(char *source, size_t size, const calibrate_t *c)
{
    int i, n = snprintf(source, size, "rectcal calibrate");
    for (i = 0; i < c->n_frames && n >= 0 && (size_t)n < size; i++)
        if (c->fr[i].fate == FRAME_USED)
            n += snprintf(source + n, size - (size_t)n, " %s", c->fr[i].file);
}

int cmd_calibrate(int argc, char **argv)
{
    calibrate_t c;
    frames_ctx_t ctx;
    rectcal_result_t *res = NULL, *trial = NULL;
    result_json_info_t info;
    const char *names[RECTCAL_MAX_VIEWS];
    int i, k, rc = EXIT_USAGE, n_names = 0, n_fit = 0;
    int used[RECTCAL_MAX_VIEWS]; /* frame of each used view */
    rectcal_view_t used_views[RECTCAL_MAX_VIEWS], fit_views[RECTCAL_MAX_VIEWS];
    const char *used_names[RECTCAL_MAX_VIEWS], *fit_names[RECTCAL_MAX_VIEWS];
    solve_cli_holdout_t *hold = NULL;
    const char **files = NULL;
    rectcal_calib_t *calib;
    void *mem = NULL;
    char msg[1024], message[2048];
    json_writer_t w;

    memset(&c, 0, sizeof(c));
    c.dp = rectcal_detect_params_default();
    c.min_tilt = 1.0;
    c.same_view_px = 1.5;
    solve_cli_init(&c.so, "calibrate");
    c.fr = calloc((size_t)argc, sizeof(*c.fr));
    res = calloc(1, sizeof(*res));
    trial = calloc(1, sizeof(*trial));
    hold = calloc(1, sizeof(*hold));
    files = calloc((size_t)argc, sizeof(*files));
    if (!c.fr || !res || !trial || !hold || !files) {
        rc = cli_error(&cmd, "io_error", "out of memory", NULL, 0, EXIT_USAGE);
        goto done;
    }
    {
        options_t o = {&c.dp, &c.so, &c.min_tilt, &c.same_view_px};
        cli_args_t args = {NULL, 0, option, &o, files, argc, NULL, 0, help,
                           "rectcal calibrate IMAGE... [options] [-o PREFIX]"};
        if ((rc = cli_scan(&cmd, &args, argc, argv)) >= 0)
            goto done;
        for (c.n_frames = 0; c.n_frames < args.n_pos; c.n_frames++)
            c.fr[c.n_frames].file = files[c.n_frames];
    }
    if (c.n_frames == 0) {
        rc = cli_usage_error(&cmd, "no image given; usage: rectcal calibrate IMAGE... [options]");
        goto done;
    }
    if (solve_cli_finish(&c.so, msg, sizeof(msg)) < 0) {
        rc = cli_usage_error(&cmd, "%s", msg);
        goto done;
    }

    for (i = 0; i < c.n_frames; i++)
        if ((rc = detect_frame(&c, i)) >= 0)
            goto done;

    /* the frames in use as views; --holdout's among them leave the fit */
    for (i = 0, k = 0; i < c.n_frames; i++)
        if (c.fr[i].fate == FRAME_USED) {
            used[k] = i;
            used_views[k] = c.fr[i].f->det.view;
            used_names[k++] = c.fr[i].name;
        }
    if (solve_cli_split_holdout(hold, fit_views, fit_names, &n_fit, &c.so, used_views,
                                used_names, c.n_used, msg, sizeof(msg)) != 0) {
        rc = cli_usage_error(&cmd, "%s of the frames in use (named after their files, as in "
                             "\"frames\")", msg);
        goto done;
    }
    for (k = 0; k < hold->n; k++) {
        frame_t *f = &c.fr[used[hold->index[k]]];
        f->fate = FRAME_HELD_OUT;
        snprintf(f->reason, sizeof(f->reason),
                 "held out of the fit (--holdout) and checked against the calibration");
    }
    ctx.frames = c.fr;
    ctx.n_frames = c.n_frames;
    ctx.hold = hold;
    memset(&info, 0, sizeof(info));
    solve_cli_rounds_info(&info, &c.so);
    info.width = c.width;
    info.height = c.height;
    info.extra = write_frames;
    info.extra_ctx = &ctx;
    if (n_fit < 2) {
        rc = too_few_frames(&c, hold, &info, res);
        goto done;
    }
    if (!(calib = solver_for(used_views, c.n_used, &mem, &rc)))
        goto done;

    solve_cli_apply(&c.so, c.width, c.height);
    if (!c.so.quiet) {
        char same[96] = "";
        if (c.n_same)
            snprintf(same, sizeof(same), "; %d repeat%s a view already in use (same_view)",
                     c.n_same, c.n_same == 1 ? "s" : "");
        fprintf(stderr, "rectcal calibrate: solving with %d of %d frames%s%s\n", n_fit,
                c.n_frames, hold->n ? " (the others skipped or held out)" : "", same);
    }
    solve_dropping_a_frame(&c, calib, n_fit, res, trial, names, &n_names);
    mark_dropped_views(&c, res, names, n_names);
    solve_cli_check_holdout(hold, calib, used_views, res, c.width, c.height, &c.so.p);
    info.view_names = names;
    info.n_names = n_names;
    rc = tool_exit_for_status(res->status);

    if (res->status == RECTCAL_OK && c.so.prefix) {
        char source[1024];
        solve_cli_write_fail_t wf;
        describe_source(source, sizeof(source), &c);
        if (solve_cli_write_files(&c.so, res, &info, c.width, c.height, source, message,
                                  sizeof(message), &wf) < 0) {
            rc = cli_error(&cmd, wf.status, message, wf.file, 0, wf.exit_code);
            goto done;
        }
    }
    result_json_message(message, sizeof(message), res, &info);
    if (!c.so.quiet || res->status != RECTCAL_OK)
        solve_cli_summary(res, &info, &c.so, message);
    solve_cli_holdout_summary(hold, res, &c.so);
    json_init(&w, stdout, 1);
    result_json_write(&w, res, &info);
    rc = cli_finish(&w, rc);

done:
    for (i = 0; c.fr && i < c.n_frames; i++)
        if (c.fr[i].f) {
            detect_io_frame_free(c.fr[i].f);
            free(c.fr[i].f);
        }
    free(c.fr);
    free(res);
    free(trial);
    free(hold);
    free(mem);
    free(files);
    return rc;
}
