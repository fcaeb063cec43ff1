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
 * Decisions where DESIGN.md leaves room (documented in --help and README):
 *   --aspect takes a number, W:H (16:9 is |AB|:|BC| = 16:9) or a paper
 *     preset. A preset names the rectangle with AB its long side (a4 =
 *     sqrt 2, letter = 11/8.5, legal = 14/8.5); "-portrait" turns it so AB
 *     is the short side (a4-portrait = 1/sqrt 2). AB is the side from the
 *     first vertex to the second in the observation files.
 *   --fix principal-point holds (u0, v0) at --principal-point U,V, or at
 *     the image centre ((width - 1)/2, (height - 1)/2) in the pixel
 *     convention of the files: (0,0) is the centre of the top-left pixel.
 *     --principal-point alone implies the fix.
 *   --fix k holds every radial term at --k K1[,K2] (terms not given are 0),
 *     or at zero; --fix k1 / --fix k2 hold one term. --k alone implies
 *     --fix k.
 *   -o PREFIX writes PREFIX.yaml (OpenCV), PREFIX.ros.yaml (ROS) and
 *     PREFIX.json (calfile.h, each atomically) only when the status is ok;
 *     a failing write is status "io_error", exit 2, the message naming the
 *     file and the step.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "calfile.h"
#include "cli.h"
#include "commands.h"
#include "obs.h"
#include "result_json.h"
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
        "  --pixel-ratio R|unknown  known lambda = dy/dx (default 1), or estimate it\n"
        "  --method paper|refined   the paper's alternation, or the paper then the\n"
        "                           joint refinement (default: the library's)\n"
        "  --iterations N           rounds of the alternation after its t = 0 solve\n"
        "                           (default: the paper's stop rule, at most 50)\n"
        "  --distortion Q           radial terms 0..2 (default 2)\n"
        "  --aspect A               known |AB|/|BC|: a number, W:H (e.g. 16:9, 8:5), or\n"
        "                           a4, letter, legal (AB the long side; add -portrait\n"
        "                           when AB is the short side: a4-portrait = 1/sqrt 2)\n"
        "  --fix principal-point    hold (u0, v0) at --principal-point, or at the image\n"
        "                           centre ((w-1)/2, (h-1)/2)\n"
        "  --principal-point U,V    pixels; implies --fix principal-point\n"
        "  --fix k|k1|k2            hold the radial terms at --k, or at 0\n"
        "  --k K1[,K2]              the paper's correction model; implies --fix k\n"
        "  -o PREFIX                write PREFIX.yaml (OpenCV), PREFIX.ros.yaml (ROS)\n"
        "                           and PREFIX.json, only when the status is ok\n"
        "  -v, --verbose            one stderr line per round of the alternation\n"
        "  -q, --quiet              nothing on stderr but errors\n"
        "  --help                   this text\n"
        "\n"
        "Exit status: 0 ok; 2 bad usage or input (the message names file and line);\n"
        "3 ambiguous (all candidates in the JSON); 4 no solution.\n");
}

typedef struct {
    const char *name;
    double ratio; /* |AB| / |BC| with AB the long side */
} preset_t;

/* Paper and screen sizes: ISO 216 A series (1 : sqrt 2), US letter
 * (8.5 x 11 in), US legal (8.5 x 14 in). */
static const preset_t presets[] = {
    {"a3", 1.4142135623730951}, {"a4", 1.4142135623730951}, {"a5", 1.4142135623730951},
    {"letter", 11.0 / 8.5},     {"legal", 14.0 / 8.5},
};

/* A number, W:H, or a preset (optionally "-portrait"). */
static int parse_aspect(const char *s, double *out)
{
    double w, h;
    size_t i, n = strlen(s);
    const char *colon = strchr(s, ':');
    for (i = 0; i < sizeof(presets) / sizeof(presets[0]); i++) {
        size_t k = strlen(presets[i].name);
        if (strncmp(s, presets[i].name, k) != 0)
            continue;
        if (n == k) {
            *out = presets[i].ratio;
            return 1;
        }
        if (strcmp(s + k, "-portrait") == 0) {
            *out = 1.0 / presets[i].ratio;
            return 1;
        }
        if (strcmp(s + k, "-landscape") == 0) {
            *out = presets[i].ratio;
            return 1;
        }
    }
    if (colon) {
        char buf[64];
        if (n >= sizeof(buf))
            return 0;
        memcpy(buf, s, (size_t)(colon - s));
        buf[colon - s] = '\0';
        if (!cli_parse_double(buf, &w) || !cli_parse_double(colon + 1, &h) || !(w > 0) ||
            !(h > 0))
            return 0;
        *out = w / h;
        return isfinite(*out) && *out > 0;
    }
    return cli_parse_double(s, out) && *out > 0;
}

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

typedef struct {
    rectcal_calib_params_t p;
    int fix_pp, have_pp, have_k, n_k, method_given;
    double pp[2], k[RECTCAL_MAX_RADIAL];
    const char *prefix;
    int verbose, quiet;
    int n_files;
    const char **files;
} options_t;

static int parse_fix(const char *v, options_t *o)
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

/* Returns -1 when the options are fine, else the exit status after the
 * usage error (or help) was printed. */
static int parse_options(options_t *o, int argc, char **argv)
{
    int i;
    o->p = rectcal_calib_params_default();
    o->files = calloc((size_t)argc, sizeof(*o->files));
    if (!o->files)
        return cli_error(&cmd, "io_error", "out of memory", NULL, 0, EXIT_USAGE);
    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *v = NULL;
        long n;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            help();
            return EXIT_OK;
        }
        if (strcmp(a, "-v") == 0 || strcmp(a, "--verbose") == 0) {
            o->verbose = 1;
            continue;
        }
        if (strcmp(a, "-q") == 0 || strcmp(a, "--quiet") == 0) {
            o->quiet = 1;
            continue;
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
        /* Every other option takes a value. */
        if (!(strcmp(a, "--pixel-ratio") == 0 || strcmp(a, "--method") == 0 ||
              strcmp(a, "--iterations") == 0 || strcmp(a, "--distortion") == 0 ||
              strcmp(a, "--aspect") == 0 || strcmp(a, "--fix") == 0 ||
              strcmp(a, "--principal-point") == 0 || strcmp(a, "--k") == 0 ||
              strcmp(a, "-o") == 0 || strcmp(a, "--output") == 0))
            return cli_usage_error(&cmd, "unknown option '%s'", a);
        if (!(v = cli_value(argc, argv, &i)))
            return cli_usage_error(&cmd, "%s needs a value", a);
        if (strcmp(a, "--pixel-ratio") == 0) {
            if (strcmp(v, "unknown") == 0) {
                o->p.pixel_ratio_known = 0;
            } else if (cli_parse_double(v, &o->p.pixel_ratio) && o->p.pixel_ratio > 0) {
                o->p.pixel_ratio_known = 1;
            } else {
                return cli_usage_error(&cmd, "--pixel-ratio needs a number > 0 (dy/dx) or "
                                             "'unknown'; got '%s'",
                                       v);
            }
        } else if (strcmp(a, "--method") == 0) {
            o->method_given = 1;
            if (strcmp(v, result_json_method_name(RECTCAL_METHOD_PAPER)) == 0)
                o->p.method = RECTCAL_METHOD_PAPER;
            else if (strcmp(v, result_json_method_name(RECTCAL_METHOD_REFINED)) == 0)
                o->p.method = RECTCAL_METHOD_REFINED;
            else
                return cli_usage_error(&cmd, "--method is 'paper' or 'refined'; got '%s'", v);
        } else if (strcmp(a, "--iterations") == 0) {
            if (!cli_parse_int(v, 0, 100000, &n))
                return cli_usage_error(&cmd, "--iterations needs an integer from 0 to 100000; "
                                             "got '%s'",
                                       v);
            o->p.iterations = (int)n;
        } else if (strcmp(a, "--distortion") == 0) {
            if (!cli_parse_int(v, 0, RECTCAL_MAX_RADIAL, &n))
                return cli_usage_error(&cmd, "--distortion needs the number of radial terms, 0 "
                                             "to %d; got '%s'",
                                       RECTCAL_MAX_RADIAL, v);
            o->p.n_radial = (int)n;
        } else if (strcmp(a, "--aspect") == 0) {
            if (!parse_aspect(v, &o->p.aspect))
                return cli_usage_error(&cmd, "--aspect needs |AB|/|BC| as a number > 0, W:H, or "
                                             "a4, letter, legal (-portrait); got '%s'",
                                       v);
        } else if (strcmp(a, "--fix") == 0) {
            if (!parse_fix(v, o))
                return cli_usage_error(&cmd, "--fix takes principal-point, k, k1 or k2 "
                                             "(comma-separated); got '%s'",
                                       v);
        } else if (strcmp(a, "--principal-point") == 0) {
            if (!cli_parse_pair(v, o->pp))
                return cli_usage_error(&cmd, "--principal-point needs U,V in pixels, e.g. "
                                             "319.5,239.5; got '%s'",
                                       v);
            o->have_pp = o->fix_pp = 1;
        } else if (strcmp(a, "--k") == 0) {
            if (!parse_k(v, o->k, &o->n_k))
                return cli_usage_error(&cmd, "--k needs 1 to %d numbers K1[,K2]; got '%s'",
                                       RECTCAL_MAX_RADIAL, v);
            o->have_k = 1;
        } else {
            if (!*v)
                return cli_usage_error(&cmd, "-o needs a PREFIX");
            o->prefix = v;
        }
    }
    if (o->n_files == 0)
        return cli_usage_error(&cmd, "no observation file given; usage: rectcal solve [options] "
                                     "FILE.obs...");
    if (o->have_k) {
        int i2;
        if (!(o->p.fix_k & (RECTCAL_FIX_K1 | RECTCAL_FIX_K2)))
            o->p.fix_k = RECTCAL_FIX_K1 | RECTCAL_FIX_K2;
        if (o->n_k > o->p.n_radial)
            return cli_usage_error(&cmd, "--k gives %d terms but --distortion is %d", o->n_k,
                                   o->p.n_radial);
        for (i2 = 0; i2 < RECTCAL_MAX_RADIAL; i2++)
            o->p.k[i2] = i2 < o->n_k ? o->k[i2] : 0.0;
    } else if (o->p.fix_k) {
        o->p.k[0] = o->p.k[1] = 0.0;
    }
    return -1;
}

static void on_round(const rectcal_round_t *r, void *ctx)
{
    (void)ctx;
    fprintf(stderr,
            "rectcal solve: round %2d: fx %.6f fy %.6f u0 %.4f v0 %.4f k1 %.3e k2 %.3e aspect "
            "%.6f change %.2e cost %.3e px^2\n",
            r->round, r->cam.fx, r->cam.fy, r->cam.u0, r->cam.v0, r->dist.n > 0 ? r->dist.k[0] : 0,
            r->dist.n > 1 ? r->dist.k[1] : 0, r->aspect, r->change, r->cost);
}

/* A readable summary of the result on stderr. */
static void summary(const rectcal_result_t *r, const result_json_info_t *info,
                    const options_t *o, const char *message)
{
    int i;
    char num[16];
    if (r->status != RECTCAL_OK) {
        fprintf(stderr, "rectcal solve: %s: %s\n", rectcal_status_name(r->status), message);
        for (i = 0; r->status == RECTCAL_AMBIGUOUS && i < r->n_candidates; i++)
            fprintf(stderr,
                    "  candidate %d: fx %.2f fy %.2f u0 %.2f v0 %.2f aspect %.4f rms %.3f px\n",
                    i + 1, r->candidates[i].cam.fx, r->candidates[i].cam.fy,
                    r->candidates[i].cam.u0, r->candidates[i].cam.v0, r->candidates[i].aspect,
                    r->candidates[i].rms_px);
        return;
    }
    fprintf(stderr, "rectcal solve: %s (method %s)\n", message, result_json_method_name(r->method));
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
    for (i = 0; i < r->n_views; i++) {
        fprintf(stderr, "  view %-12s rms %.3f px",
                result_json_view_name(num, sizeof(num), info, i), r->views[i].rms_px);
        if (r->views[i].has_pose)
            fprintf(stderr, ", tilt %.1f deg", r->views[i].tilt_deg);
        fprintf(stderr, "%s\n", r->views[i].relabelled ? ", relabelled" : "");
    }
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
    if (!o.quiet)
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
    if (o.fix_pp) {
        o.p.fix_principal_point = 1;
        o.p.u0 = o.have_pp ? o.pp[0] : 0.5 * (set.width - 1);
        o.p.v0 = o.have_pp ? o.pp[1] : 0.5 * (set.height - 1);
    }
    if (o.verbose && !o.quiet)
        o.p.on_round = on_round;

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
    rectcal_calib_solve(calib, res, set.views, set.n_views, set.width, set.height, &o.p);

    memset(&info, 0, sizeof(info));
    info.width = set.width;
    info.height = set.height;
    info.view_names = (const char *const *)set.names;
    info.n_names = set.n_views;
    rc = tool_exit_for_status(res->status);

    if (res->status == RECTCAL_OK && o.prefix) {
        calfile_meta_t meta;
        calfile_opencv_t cv;
        char source[512], why[OBS_PATH_MAX];
        int e, n = snprintf(source, sizeof(source), "rectcal solve");
        for (i = 0; i < o.n_files && n >= 0 && (size_t)n < sizeof(source); i++)
            n += snprintf(source + n, sizeof(source) - (size_t)n, " %s", o.files[i]);
        memset(&meta, 0, sizeof(meta));
        meta.width = set.width;
        meta.height = set.height;
        meta.source = source;
        e = calfile_write(o.prefix, res, &info, &meta, &cv, why, sizeof(why));
        if (e < 0) {
            snprintf(message, sizeof(message), "%s; the calibration was not saved%s", why,
                     e == -EINVAL ? "" : " (check the directory, its permissions and free space)");
            rc = cli_error(&cmd, "io_error", message, o.prefix, 0, EXIT_USAGE);
            goto done;
        }
        if (!o.quiet) {
            char line[512];
            calfile_opencv_summary(line, sizeof(line), &cv);
            fprintf(stderr, "rectcal solve: wrote %s.yaml, %s.ros.yaml, %s.json\n", o.prefix,
                    o.prefix, o.prefix);
            fprintf(stderr, "rectcal solve: %s\n", line);
        }
    }

    if (!o.quiet && res->method != o.p.method)
        fprintf(stderr, "rectcal solve: note: method %s %s; the library ran %s\n",
                result_json_method_name(o.p.method),
                o.method_given ? "was asked for" : "is the default",
                result_json_method_name(res->method));
    result_json_message(message, sizeof(message), res, &info);
    if (!o.quiet || res->status != RECTCAL_OK)
        summary(res, &info, &o, message);
    json_init(&w, stdout, 1);
    result_json_write(&w, res, &info);
    rc = cli_finish(&w, rc);

done:
    free(mem);
    free(res);
    free(o.files);
    obs_free(&set);
    return rc;
}
