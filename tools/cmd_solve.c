/*
 * cmd_solve.c: `rectcal solve [options] FILE.obs...`: calibrates from
 * observation files (DESIGN.md) and answers with one "rectcal-result 1"
 * JSON object on stdout, errors included; progress and a readable summary
 * go to stderr.
 *
 * Exit status (tool_exit.h): 0 ok; 2 bad usage, an unreadable or
 * malformed file (the message names file and line), or input the solver
 * cannot use (too few views, too few points, NaN); 3 ambiguous (every
 * candidate in "candidates", no file written); 4 no solution (degenerate
 * views, no valid root, not converged).
 *
 * The options, the summary and the files are solve_cli.h's (shared with
 * `rectcal calibrate`; the decisions where DESIGN.md leaves room are
 * stated in solve_cli.c). A failing write of -o PREFIX is status
 * "io_error", exit 2, the message naming the file and the step.
 *   --holdout NAME[,NAME...] (solve's own) keeps those views out of the fit
 *     and checks them against the calibration (rectcal_calib_check_view):
 *     "holdout" in the JSON, one entry per view with its rms (px) under
 *     the fitted calibration (its pose fitted, nothing else), or its error.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "commands.h"
#include "obs.h"
#include "result_json.h"
#include "solve_cli.h"
#include "tool_exit.h"

static const cli_cmd_t cmd = {"solve", RESULT_JSON_FORMAT};

static void help(void)
{
    printf(
        "usage: rectcal solve [options] FILE.obs...\n"
        "\n"
        "Calibrates a camera from observation files (rectcal-obs 1; - reads stdin): 2 or\n"
        "more views of one rectangle (3 or more with --pixel-ratio unknown). Prints\n"
        "one JSON object (\"rectcal-result 1\") on stdout; progress and a summary on\n"
        "stderr.\n"
        "\n"
        SOLVE_CLI_HELP
        "  --holdout NAME[,NAME..]  leave these views out of the fit and report their\n"
        "                           residuals under the calibration (\"holdout\")\n"
        "  --help                   this text\n"
        "\n"
        "Exit status: 0 ok; 2 bad usage or input (the message names file and line);\n"
        "3 ambiguous (all candidates in the JSON); 4 no solution.\n");
}

typedef struct {
    solve_cli_opts_t s;
    const char *holdout; /* --holdout's comma-separated names */
    int n_files;
    const char **files;
} options_t;

/* Returns -1 when the options are fine, else the exit status after the
 * usage error (or help) was printed. */
static int parse_options(options_t *o, int argc, char **argv)
{
    char msg[512];
    int i, r;
    solve_cli_init(&o->s, "solve");
    o->files = calloc((size_t)argc, sizeof(*o->files));
    if (!o->files)
        return cli_error(&cmd, "io_error", "out of memory", NULL, 0, EXIT_USAGE);
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            help();
            return EXIT_OK;
        }
        if (a[0] != '-' || strcmp(a, "-") == 0) {
            o->files[o->n_files++] = a;
            continue;
        }
        if (strcmp(a, "--") == 0) {
            while (++i < argc)
                o->files[o->n_files++] = argv[i];
            break;
        }
        if (strcmp(a, "--holdout") == 0) {
            const char *v = cli_value(argc, argv, &i);
            if (!v)
                return cli_usage_error(&cmd, "--holdout needs a value");
            if (!*v)
                return cli_usage_error(&cmd, "--holdout needs view names, NAME[,NAME...]");
            o->holdout = v;
            continue;
        }
        r = solve_cli_parse_option(&o->s, argc, argv, &i, msg, sizeof(msg));
        if (r < 0)
            return cli_usage_error(&cmd, "%s", msg);
        if (r == 0)
            return cli_usage_error(&cmd, "unknown option '%s'", a);
    }
    if (o->n_files == 0)
        return cli_usage_error(&cmd, "no observation file given; usage: rectcal solve [options] "
                                     "FILE.obs...");
    if (solve_cli_finish(&o->s, msg, sizeof(msg)) < 0)
        return cli_usage_error(&cmd, "%s", msg);
    return -1;
}

/* ---- held-out views ---------------------------------------------------------- */

typedef struct {
    int n;
    int index[RECTCAL_MAX_VIEWS];          /* into the file set */
    rectcal_status_t status[RECTCAL_MAX_VIEWS];
    rectcal_view_result_t vr[RECTCAL_MAX_VIEWS];
    const obs_set_t *set;
} holdout_t;

/* Marks the views --holdout names (held[i] = 1); 0, or -1 with the
 * unknown name in *bad. */
static int parse_holdout(int *held, const char *list, const obs_set_t *set, char *bad,
                         size_t bad_size)
{
    char buf[1024], *tok, *save = NULL;
    int i;
    if (strlen(list) >= sizeof(buf)) {
        snprintf(bad, bad_size, "(a list of %zu bytes)", strlen(list));
        return -1;
    }
    strcpy(buf, list);
    for (tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        for (i = 0; i < set->n_views; i++)
            if (strcmp(set->names[i], tok) == 0)
                break;
        if (i == set->n_views) {
            snprintf(bad, bad_size, "%s", tok);
            return -1;
        }
        held[i] = 1;
    }
    return 0;
}

/* "holdout": one entry per held-out view, in the JSON and the files. */
static void holdout_json(json_writer_t *w, const rectcal_result_t *r,
                         const result_json_info_t *info)
{
    const holdout_t *h = info->extra_ctx;
    int i;
    (void)r;
    if (!h || h->n == 0)
        return;
    json_key(w, "holdout");
    json_begin_array(w);
    for (i = 0; i < h->n; i++) {
        const rectcal_view_result_t *v = &h->vr[i];
        json_begin_object(w);
        json_kv_str(w, "name", h->set->names[h->index[i]]);
        json_kv_str(w, "status", rectcal_status_name(h->status[i]));
        if (h->status[i] == RECTCAL_OK) {
            json_kv_num(w, "rms", v->rms_px);
            json_kv_int(w, "n_points", v->n_points);
            json_kv_bool(w, "relabelled", v->relabelled);
            json_kv_num(w, "tilt_deg", v->tilt_deg);
            json_key(w, "pose");
            json_begin_object(w);
            json_kv_nums(w, "R_cam_rect", v->pose.R_cam_rect, 9);
            json_kv_nums(w, "T_cam_rect", v->pose.T_cam_rect, 3);
            json_end_object(w);
        } else {
            json_kv_str(w, "message", rectcal_status_str(h->status[i]));
        }
        json_end_object(w);
    }
    json_end_array(w);
}

int cmd_solve(int argc, char **argv)
{
    options_t o;
    obs_set_t set;
    obs_error_t err;
    rectcal_result_t *res = NULL;
    result_json_info_t info;
    void *mem = NULL;
    rectcal_calib_t *calib;
    size_t size;
    json_writer_t w;
    char message[OBS_PATH_MAX + 512];
    int i, rc, max_pts;
    holdout_t *hold = NULL;
    rectcal_view_t *fit_views = NULL;
    const char **fit_names = NULL;
    int n_fit = 0, *held = NULL;

    memset(&o, 0, sizeof(o));
    obs_init(&set);
    rc = parse_options(&o, argc, argv);
    if (rc >= 0)
        goto done;

    for (i = 0; i < o.n_files; i++) {
        obs_status_t st = strcmp(o.files[i], "-") == 0
                              ? obs_read_stream(&set, stdin, "(stdin)", &err)
                              : obs_read_file(&set, o.files[i], &err);
        if (st != OBS_OK) {
            rc = cli_error(&cmd, st == OBS_ERR_PARSE ? "parse_error" : "io_error", err.message,
                           err.file, err.line, EXIT_USAGE);
            goto done;
        }
    }
    if (!o.s.quiet)
        fprintf(stderr, "rectcal solve: %d view%s from %d file%s, image %dx%d\n", set.n_views,
                set.n_views == 1 ? "" : "s", o.n_files, o.n_files == 1 ? "" : "s", set.width,
                set.height);
    if (set.n_views > RECTCAL_MAX_VIEWS) {
        snprintf(message, sizeof(message), "%d views; rectcal takes at most %d in one call",
                 set.n_views, RECTCAL_MAX_VIEWS);
        rc = cli_error(&cmd, rectcal_status_name(RECTCAL_ERR_CAPACITY), message, NULL, 0,
                       EXIT_USAGE);
        goto done;
    }
    solve_cli_apply(&o.s, set.width, set.height);

    /* The views of the fit: all but the held-out ones. */
    hold = calloc(1, sizeof(*hold));
    held = calloc((size_t)set.n_views + 1, sizeof(*held));
    fit_views = calloc((size_t)set.n_views + 1, sizeof(*fit_views));
    fit_names = calloc((size_t)set.n_views + 1, sizeof(*fit_names));
    if (!hold || !held || !fit_views || !fit_names) {
        rc = cli_error(&cmd, "io_error", "out of memory", NULL, 0, EXIT_USAGE);
        goto done;
    }
    hold->set = &set;
    if (o.holdout && parse_holdout(held, o.holdout, &set, message, sizeof(message)) != 0) {
        char what[OBS_PATH_MAX + 600];
        snprintf(what, sizeof(what), "--holdout names view '%s', which no file has", message);
        rc = cli_usage_error(&cmd, "%s", what);
        goto done;
    }
    for (i = 0; i < set.n_views; i++) {
        if (held[i]) {
            hold->index[hold->n++] = i;
            continue;
        }
        fit_views[n_fit] = set.views[i];
        fit_names[n_fit++] = set.names[i];
    }

    max_pts = obs_max_points_per_side(&set);
    size = rectcal_calib_size(set.n_views, max_pts);
    res = calloc(1, sizeof(*res));
    mem = size ? malloc(size) : NULL;
    calib = mem ? rectcal_calib_init(mem, size, set.n_views, max_pts) : NULL;
    if (!calib || !res) {
        snprintf(message, sizeof(message),
                 "cannot set up the solver for %d views of up to %d points per side (%zu bytes); "
                 "give fewer points",
                 set.n_views, max_pts, size);
        rc = cli_error(&cmd, rectcal_status_name(RECTCAL_ERR_CAPACITY), message, NULL, 0,
                       EXIT_USAGE);
        goto done;
    }
    rectcal_calib_solve(calib, res, fit_views, n_fit, set.width, set.height, &o.s.p);
    for (i = 0; i < hold->n; i++)
        hold->status[i] = res->status == RECTCAL_OK
                              ? rectcal_calib_check_view(calib, &hold->vr[i],
                                                         &set.views[hold->index[i]], res,
                                                         set.width, set.height, &o.s.p)
                              : RECTCAL_ERR_ARGUMENT;

    memset(&info, 0, sizeof(info));
    info.width = set.width;
    info.height = set.height;
    info.view_names = fit_names;
    info.n_names = n_fit;
    if (hold->n > 0 && res->status == RECTCAL_OK) {
        info.extra = holdout_json;
        info.extra_ctx = hold;
    }
    rc = tool_exit_for_status(res->status);

    if (res->status == RECTCAL_OK && o.s.prefix) {
        char source[512];
        int n = snprintf(source, sizeof(source), "rectcal solve");
        for (i = 0; i < o.n_files && n >= 0 && (size_t)n < sizeof(source); i++)
            n += snprintf(source + n, sizeof(source) - (size_t)n, " %s", o.files[i]);
        if (solve_cli_write_files(&o.s, res, &info, set.width, set.height, source, message,
                                  sizeof(message)) < 0) {
            rc = cli_error(&cmd, "io_error", message, o.s.prefix, 0, EXIT_USAGE);
            goto done;
        }
    }

    if (!o.s.quiet && res->method != o.s.p.method)
        fprintf(stderr, "rectcal solve: note: method %s %s; the library ran %s\n",
                result_json_method_name(o.s.p.method),
                o.s.method_given ? "was asked for" : "is the default",
                result_json_method_name(res->method));
    result_json_message(message, sizeof(message), res, &info);
    if (!o.s.quiet || res->status != RECTCAL_OK)
        solve_cli_summary(res, &info, &o.s, message);
    for (i = 0; !o.s.quiet && res->status == RECTCAL_OK && i < hold->n; i++) {
        if (hold->status[i] == RECTCAL_OK)
            fprintf(stderr, "  held out %-8s rms %.3f px under the calibration (noise %.3f px)\n",
                    set.names[hold->index[i]], hold->vr[i].rms_px, res->noise_px);
        else
            fprintf(stderr, "  held out %-8s %s: %s\n", set.names[hold->index[i]],
                    rectcal_status_name(hold->status[i]), rectcal_status_str(hold->status[i]));
    }
    json_init(&w, stdout, 1);
    result_json_write(&w, res, &info);
    rc = cli_finish(&w, rc);

done:
    free(hold);
    free(held);
    free(fit_views);
    free(fit_names);
    free(mem);
    free(res);
    free(o.files);
    obs_free(&set);
    return rc;
}
