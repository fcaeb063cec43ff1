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
 * stated in solve_cli.c, --holdout included). A failing write of -o
 * PREFIX is status "io_error", exit 2, the message naming the file and the
 * step.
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
        "  --help                   this text\n"
        "\n"
        "Exit status: 0 ok; 2 bad usage or input (the message names file and line);\n"
        "3 ambiguous (all candidates in the JSON); 4 no solution.\n");
}

typedef struct {
    solve_cli_opts_t s;
    int n_files;
    const char **files;
} options_t;

/* Returns -1 when the options are fine, else the exit status after the
 * usage error (or help) was printed. */
static int parse_options(options_t *o, int argc, char **argv)
{
    char msg[512];
    int r;
    solve_cli_init(&o->s, "solve");
    o->files = calloc((size_t)argc, sizeof(*o->files));
    if (!o->files)
        return cli_error(&cmd, "io_error", "out of memory", NULL, 0, EXIT_USAGE);
    {
        cli_args_t args = {NULL, 0, solve_cli_option, &o->s, o->files, argc, NULL, 0, help,
                           "rectcal solve [options] FILE.obs..."};
        if ((r = cli_scan(&cmd, &args, argc, argv)) >= 0)
            return r;
        o->n_files = args.n_pos;
    }
    if (o->n_files == 0)
        return cli_usage_error(&cmd, "no observation file given; usage: rectcal solve [options] "
                                     "FILE.obs...");
    if (solve_cli_finish(&o->s, msg, sizeof(msg)) < 0)
        return cli_usage_error(&cmd, "%s", msg);
    return -1;
}

/* "holdout" in the JSON and the files. */
static void holdout_json(json_writer_t *w, const rectcal_result_t *r,
                         const result_json_info_t *info)
{
    (void)r;
    solve_cli_holdout_json(w, info->extra_ctx);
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
    solve_cli_holdout_t *hold = NULL;
    rectcal_view_t *fit_views = NULL;
    const char **fit_names = NULL;
    int n_fit = 0;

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
    fit_views = calloc((size_t)set.n_views + 1, sizeof(*fit_views));
    fit_names = calloc((size_t)set.n_views + 1, sizeof(*fit_names));
    if (!hold || !fit_views || !fit_names) {
        rc = cli_error(&cmd, "io_error", "out of memory", NULL, 0, EXIT_USAGE);
        goto done;
    }
    if (solve_cli_split_holdout(hold, fit_views, fit_names, &n_fit, &o.s, set.views,
                                (const char *const *)set.names, set.n_views, message,
                                sizeof(message)) != 0) {
        rc = cli_usage_error(&cmd, "%s in the files", message);
        goto done;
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
    solve_cli_rounds_reset(&o.s);
    rectcal_calib_solve(calib, res, fit_views, n_fit, set.width, set.height, &o.s.p);
    solve_cli_check_holdout(hold, calib, set.views, res, set.width, set.height, &o.s.p);

    memset(&info, 0, sizeof(info));
    solve_cli_rounds_info(&info, &o.s);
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
        solve_cli_write_fail_t wf;
        int n = snprintf(source, sizeof(source), "rectcal solve");
        for (i = 0; i < o.n_files && n >= 0 && (size_t)n < sizeof(source); i++)
            n += snprintf(source + n, sizeof(source) - (size_t)n, " %s", o.files[i]);
        if (solve_cli_write_files(&o.s, res, &info, set.width, set.height, source, message,
                                  sizeof(message), &wf) < 0) {
            rc = cli_error(&cmd, wf.status, message, wf.file, 0, wf.exit_code);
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
    solve_cli_holdout_summary(hold, res, &o.s);
    json_init(&w, stdout, 1);
    result_json_write(&w, res, &info);
    rc = cli_finish(&w, rc);

done:
    free(hold);
    free(fit_views);
    free(fit_names);
    free(mem);
    free(res);
    free(o.files);
    obs_free(&set);
    return rc;
}
