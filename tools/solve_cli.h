/*
 * solve_cli.h: what `rectcal solve` and `rectcal calibrate` share: the
 * solver's options (one parser, one help text), the views held out of the
 * fit (--holdout), the readable summary on stderr, the progress callback,
 * and writing the calibration files.
 */
#ifndef RECTCAL_SOLVE_CLI_H
#define RECTCAL_SOLVE_CLI_H

#include <stddef.h>

#include "rectcal.h"
#include "result_json.h"

/* The option lines of both commands' --help. */
#define SOLVE_CLI_HELP                                                                           \
    "  --pixel-ratio R|unknown  known lambda = dy/dx (default 1), or estimate it\n"              \
    "  --method paper|refined   the paper's alternation, or the paper then the\n"                \
    "                           joint refinement (default: the library's)\n"                     \
    "  --iterations N           rounds of the alternation after its t = 0 solve\n"              \
    "                           (default: the paper's stop rule, at most 50)\n"                  \
    "  --distortion Q           radial terms 0..2 (default 2)\n"                                 \
    "  --aspect A               known |AB|/|BC|: a number, W:H (e.g. 16:9, 8:5), or\n"          \
    "                           a4, letter, legal (AB the long side; add -portrait\n"           \
    "                           when AB is the short side: a4-portrait = 1/sqrt 2)\n"           \
    "  --fix principal-point    hold (u0, v0) at --principal-point, or at the image\n"          \
    "                           centre ((w-1)/2, (h-1)/2)\n"                                      \
    "  --principal-point U,V    pixels; implies --fix principal-point\n"                         \
    "  --fix k|k1|k2            hold the radial terms at --k, or at 0\n"                         \
    "  --k K1[,K2]              the paper's correction model; implies --fix k\n"                 \
    "  --loss none|huber|cauchy the refinement's loss against outlying points\n"                \
    "                           (default: least squares, redone with Cauchy when a\n"           \
    "                           point lies beyond --outlier-sigmas; none: least\n"              \
    "                           squares only)\n"                                                 \
    "  --outlier-sigmas K       the automatic robust stage's threshold, robust noise\n"          \
    "                           sigmas (default 5; 0: never)\n"                                  \
    "  --drop-ratio Q           drop the one view the other views' calibration misses\n"        \
    "                           by Q times their noise, 3 times more than any other\n"         \
    "                           (checked where the robust stage found outliers, never\n"     \
    "                           a view that looks bent; and, from 5 views, a view from\n"   \
    "                           elsewhere that bends them all; default 5; 0: never)\n"     \
    "  --no-drop                never drop a view: --drop-ratio 0 and, in calibrate,\n"        \
    "                           no search without each frame when no solution is found\n"     \
    "  --jackknife-min-views N  with N views or more in the fit, leave each out in\n"        \
    "                           turn: the spread is \"sigma_jackknife\" (default 5;\n"        \
    "                           0: never)\n"                                                   \
    "  --no-jackknife           --jackknife-min-views 0\n"                                     \
    "  --loss-px C              the robust loss's scale, px (default 0.5; about 2-3\n"           \
    "                           times the noise)\n"                                              \
    "  --max-rel-sigma-f X      refuse a calibration whose sigma(f)/f exceeds X\n"               \
    "                           (default 0.05) as \"underdetermined\" (exit 4); the\n"          \
    "                           jackknife's too where the views disagree\n"                     \
    "  --force                  report it anyway (warning \"forced\")\n"                       \
    "  --holdout NAME[,NAME..]  leave these views out of the fit and report their\n"           \
    "                           residuals under the calibration (\"holdout\")\n"                 \
    "  -o PREFIX                write PREFIX.yaml (OpenCV), PREFIX.ros.yaml (ROS)\n"             \
    "                           and PREFIX.json, only when the status is ok\n"                   \
    "  -v, --verbose            one stderr line per round of the alternation\n"                  \
    "  -q, --quiet              nothing on stderr but errors\n"

typedef struct {
    rectcal_calib_params_t p;
    int fix_pp, have_pp, have_k, n_k, method_given, loss_given, loss_px_given;
    double pp[2], k[RECTCAL_MAX_RADIAL];
    const char *prefix;
    const char *holdout; /* --holdout's comma-separated view names, or NULL */
    int verbose, quiet;
    int no_drop; /* --no-drop */
    const char *cmd_name; /* "solve", "calibrate": for the stderr lines */
    int iterations_given; /* --iterations was given */
    int max_round;        /* the largest round the last solve reported (on_round) */
} solve_cli_opts_t;

void solve_cli_init(solve_cli_opts_t *o, const char *cmd_name);

/*
 * Parses the solver option at argv[*i] (advancing *i past its value).
 * Returns 1 when it was one (and valid), 0 when argv[*i] is not a solver
 * option, -1 when it is one with a bad or missing value (msg says why).
 */
int solve_cli_parse_option(solve_cli_opts_t *o, int argc, char **argv, int *i, char *msg,
                           size_t msg_size);

/* The same for cli_scan (cli.h): ctx is the solve_cli_opts_t. */
int solve_cli_option(void *ctx, int argc, char **argv, int *i, char *msg, size_t msg_size);

/* After the last option: ties --k to --fix and --distortion. 0, or -1
 * with msg. */
int solve_cli_finish(solve_cli_opts_t *o, char *msg, size_t msg_size);

/* Once the frame size is known: the principal point to hold, if any, and
 * the progress callback with --verbose. */
void solve_cli_apply(solve_cli_opts_t *o, int width, int height);

/* Call before each rectcal_calib_solve with o->p: forgets the rounds of
 * the previous solve. solve_cli_apply installs the on_round hook that
 * counts them (and prints them with -v). */
void solve_cli_rounds_reset(solve_cli_opts_t *o);

/* The not_converged keys of info (result_json.h) for the last solve:
 * iterations_option "--iterations", iterations_given, and round_limit_hit
 * (the stop rule was in force and a round numbered max_rounds was run). */
void solve_cli_rounds_info(result_json_info_t *info, const solve_cli_opts_t *o);

/* The readable summary of a result on stderr. */
void solve_cli_summary(const rectcal_result_t *r, const result_json_info_t *info,
                       const solve_cli_opts_t *o, const char *message);

/* ---- held-out views (--holdout) ------------------------------------------- */

/* The views --holdout keeps out of the fit, and how each fares under the
 * calibration (rectcal_calib_check_view: its pose fitted, nothing else). */
typedef struct {
    int n;
    int index[RECTCAL_MAX_VIEWS];            /* into the caller's views */
    const char *name[RECTCAL_MAX_VIEWS];
    rectcal_status_t status[RECTCAL_MAX_VIEWS];
    rectcal_view_result_t vr[RECTCAL_MAX_VIEWS];
} solve_cli_holdout_t;

/*
 * Splits the n views (names[i] each) by o->holdout: the held-out ones into
 * h, the rest, in order, into fit_views / fit_names (room for n) with
 * *n_fit. Returns 0, or -1 with msg ("--holdout names 'X', which is none
 * of the 4 views") for the caller to complete (" in the files").
 */
int solve_cli_split_holdout(solve_cli_holdout_t *h, rectcal_view_t *fit_views,
                            const char **fit_names, int *n_fit, const solve_cli_opts_t *o,
                            const rectcal_view_t *views, const char *const *names, int n,
                            char *msg, size_t msg_size);

/* Checks each held-out view against res (an "ok" calibration; else each
 * gets RECTCAL_ERR_ARGUMENT) with calib, an engine sized for them. */
void solve_cli_check_holdout(solve_cli_holdout_t *h, rectcal_calib_t *calib,
                             const rectcal_view_t *views, const rectcal_result_t *res,
                             int width, int height, const rectcal_calib_params_t *p);

/* "holdout": one entry per held-out view (nothing when there is none). */
void solve_cli_holdout_json(json_writer_t *w, const solve_cli_holdout_t *h);

/* One stderr line per held-out view (with status ok, unless --quiet). */
void solve_cli_holdout_summary(const solve_cli_holdout_t *h, const rectcal_result_t *res,
                               const solve_cli_opts_t *o);

/* How a failed -o is to be answered (cli_error's status, file, exit). */
typedef struct {
    const char *status; /* "io_error", or the status that keeps the result out of
                         * the files ("distortion_domain", or whatever else
                         * rectcal_opencv_fit said: calfile_fail_t.status) */
    char file[1024];    /* the file that failed (PREFIX.yaml for the whole set) */
    int exit_code;      /* EXIT_USAGE for an I/O error, EXIT_NO_SOLUTION for the rest */
} solve_cli_write_fail_t;

/*
 * -o PREFIX with status ok: writes PREFIX.yaml, .ros.yaml and .json
 * (calfile.h) with source as their provenance line, and says so on stderr.
 * Returns 0 (also when there is nothing to write), or -1 with msg and
 * *fail for the caller to report: a file that could not be written
 * ("io_error", exit 2, naming that file), or a calibration the files
 * cannot hold (no OpenCV form: its distortion folds over inside the
 * frame, "distortion_domain", or another failure of rectcal_opencv_fit
 * under its own status name; exit 4 either way, what to do in msg).
 */
int solve_cli_write_files(const solve_cli_opts_t *o, const rectcal_result_t *res,
                          const result_json_info_t *info, int width, int height,
                          const char *source, char *msg, size_t msg_size,
                          solve_cli_write_fail_t *fail);

#endif /* RECTCAL_SOLVE_CLI_H */
