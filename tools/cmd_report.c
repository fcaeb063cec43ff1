/*
 * cmd_report.c: `rectcal report FILE.json -o report.svg`: a calibration
 * for people who would rather look than read. One self-contained SVG:
 *   - the numbers: camera, distortion, aspect, residual, where it came from;
 *   - the distortion field over the frame: arrows from each distorted pixel
 *     to its ideal position (magnified, with the scale written beside),
 *     over a shading of the displacement's size, the principal point marked;
 *   - the residual of every view (a bar each), the views that fit worst
 *     standing out;
 *   - the sigma table (1-sigma of each parameter, when estimated; beside
 *     it the views' jackknife's, sigma_jackknife, when it ran) and the
 *     OpenCV forms with their deviations.
 * FILE.json is a PREFIX.json (calfile.h) or the JSON `rectcal solve`
 * printed; it must be an "ok" calibration.
 */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "atomic.h"
#include "calfile.h"
#include "cli.h"
#include "commands.h"
#include "json.h"
#include "tool_exit.h"

static const cli_cmd_t cmd = {"report", NULL};

static void help(void)
{
    printf("usage: rectcal report FILE.json -o report.svg\n"
           "\n"
           "Draws a calibration (the PREFIX.json of `rectcal solve -o PREFIX`, or the\n"
           "JSON it printed) as one SVG page: the numbers, the distortion field over the\n"
           "frame, the residual of every view, the 1-sigma table and the OpenCV forms.\n"
           "\n"
           "  -o FILE.svg   the output (required; replaced atomically)\n"
           "  --help        this text\n"
           "\n"
           "Prints one JSON object on stdout; exit 0 on success, 2 on bad usage, an\n"
           "unreadable file or one that is not an \"ok\" calibration.\n");
}

/* Page layout, SVG user units (px). */
#define PAGE_W 900
#define MARGIN 30
#define FIELD_W 560 /* width the frame is drawn at */
#define FIELD_NX 16 /* arrows across */
#define SHADE_NX 48 /* shading cells across */
#define BAR_H 16

typedef struct {
    const json_value_t *root;
    calfile_calib_t cal;
} report_t;

/* XML text: & < > " escaped; control characters dropped. */
static void xml_text(FILE *out, const char *s)
{
    for (; s && *s; s++) {
        unsigned char c = (unsigned char)*s;
        switch (c) {
        case '&': fputs("&amp;", out); break;
        case '<': fputs("&lt;", out); break;
        case '>': fputs("&gt;", out); break;
        case '"': fputs("&quot;", out); break;
        default:
            if (c >= 0x20 || c == '\t')
                fputc(c, out);
        }
    }
}

static void text(FILE *out, double x, double y, const char *attrs, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 5, 6)))
#endif
    ;

static void text(FILE *out, double x, double y, const char *attrs, const char *fmt, ...)
{
    char buf[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof(buf), fmt, ap);
    va_end(ap);
    fprintf(out, "<text x=\"%.1f\" y=\"%.1f\" %s>", x, y, attrs ? attrs : "");
    xml_text(out, buf);
    fputs("</text>\n", out);
}

static double num_or(const json_value_t *obj, const char *key, double dflt)
{
    const json_value_t *v = json_get(obj, key);
    return (v && v->type == JSON_NUMBER && isfinite(v->number)) ? v->number : dflt;
}

static const char *str_or(const json_value_t *obj, const char *key, const char *dflt)
{
    const json_value_t *v = json_get(obj, key);
    return (v && v->type == JSON_STRING) ? v->string : dflt;
}

/* ---- the distortion field ---------------------------------------------------- */

/* Correction displacement (ideal - distorted) at a distorted pixel, px. */
static void displacement(double *du, double *dv, const calfile_calib_t *c, double ud, double vd)
{
    double u, v;
    rectcal_correct(&u, &v, &c->cam, &c->dist, ud, vd);
    *du = u - ud;
    *dv = v - vd;
}

static double field(FILE *out, const report_t *r, double y0)
{
    const calfile_calib_t *c = &r->cal;
    double s = (double)FIELD_W / c->width, H = c->height * s, x0 = MARGIN;
    double cell = (double)c->width / FIELD_NX, maxd = 0.0, mag;
    int ny = (int)(FIELD_NX * (double)c->height / c->width + 0.5), sx, sy, i, j;
    if (ny < 2)
        ny = 2;
    /* the largest displacement over the frame is at a corner or on the border */
    for (j = 0; j <= 64; j++)
        for (i = 0; i <= 64; i++) {
            double du, dv;
            displacement(&du, &dv, c, -0.5 + c->width * i / 64.0, -0.5 + c->height * j / 64.0);
            if (hypot(du, dv) > maxd)
                maxd = hypot(du, dv);
        }
    text(out, x0, y0, "class=\"h\"", "Distortion over the frame (%dx%d px)", c->width, c->height);
    y0 += 10;
    /* shading: the displacement's size, white (0) to orange (the largest) */
    sy = (int)(SHADE_NX * (double)c->height / c->width + 0.5);
    if (sy < 1)
        sy = 1;
    for (j = 0; j < sy; j++)
        for (sx = 0; sx < SHADE_NX; sx++) {
            double ud = (sx + 0.5) * c->width / SHADE_NX - 0.5;
            double vd = (j + 0.5) * c->height / sy - 0.5, du, dv, a;
            displacement(&du, &dv, c, ud, vd);
            a = maxd > 0.0 ? hypot(du, dv) / maxd : 0.0;
            fprintf(out,
                    "<rect x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\" "
                    "fill=\"#e8710a\" fill-opacity=\"%.3f\"/>\n",
                    x0 + sx * (double)FIELD_W / SHADE_NX, y0 + j * H / sy,
                    (double)FIELD_W / SHADE_NX + 0.05, H / sy + 0.05, 0.6 * a);
        }
    fprintf(out,
            "<rect x=\"%.1f\" y=\"%.1f\" width=\"%d\" height=\"%.1f\" fill=\"none\" "
            "stroke=\"#333\"/>\n",
            x0, y0, FIELD_W, H);
    /* arrows, magnified so the longest is 0.9 of the arrow spacing */
    mag = maxd > 0.0 ? 0.9 * cell / maxd : 1.0;
    for (j = 0; j < ny; j++)
        for (i = 0; i < FIELD_NX; i++) {
            double ud = (i + 0.5) * c->width / FIELD_NX - 0.5;
            double vd = (j + 0.5) * c->height / ny - 0.5, du, dv;
            displacement(&du, &dv, c, ud, vd);
            /* no arrowhead on arrows shorter than one (they would be all head) */
            fprintf(out,
                    "<line x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\" class=\"a\"%s/>"
                    "<circle cx=\"%.2f\" cy=\"%.2f\" r=\"1.2\" fill=\"#333\"/>\n",
                    x0 + (ud + 0.5) * s, y0 + (vd + 0.5) * s, x0 + (ud + 0.5 + mag * du) * s,
                    y0 + (vd + 0.5 + mag * dv) * s,
                    hypot(du, dv) * mag * s > 8.0 ? " marker-end=\"url(#ah)\"" : "",
                    x0 + (ud + 0.5) * s, y0 + (vd + 0.5) * s);
        }
    /* the principal point and the frame's centre */
    {
        double px = x0 + (c->cam.u0 + 0.5) * s, py = y0 + (c->cam.v0 + 0.5) * s;
        fprintf(out,
                "<path d=\"M%.1f %.1fh12M%.1f %.1fv12\" stroke=\"#c00\" stroke-width=\"2\"/>\n",
                px - 6, py, px, py - 6);
        fprintf(out, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"3\" fill=\"none\" stroke=\"#06c\"/>\n",
                x0 + FIELD_W / 2.0, y0 + H / 2.0);
    }
    {
        double lx = x0 + FIELD_W + 20, ly = y0 + 14;
        text(out, lx, ly, "", "Arrows: each distorted pixel to");
        text(out, lx, ly + 16, "", "its ideal position (rectcal's model),");
        text(out, lx, ly + 32, "", "drawn %.3g times longer.", mag);
        text(out, lx, ly + 56, "", "Shading: displacement size, up to");
        text(out, lx, ly + 72, "", "%.2f px (at the frame's edge).", maxd);
        text(out, lx, ly + 96, "fill=\"#c00\"", "+ principal point (%.1f, %.1f)", c->cam.u0,
             c->cam.v0);
        text(out, lx, ly + 112, "fill=\"#06c\"", "o centre of the frame");
    }
    return y0 + H + 36;
}

/* ---- residuals per view ----------------------------------------------------------- */

static double residuals(FILE *out, const report_t *r, double y0)
{
    const json_value_t *views = json_get(r->root, "views"), *v;
    double worst = 0.0, all = num_or(r->root, "rms", -1.0), scale;
    int n = 0;
    text(out, MARGIN, y0, "class=\"h\"", "Residual per view (rms distance of the edge points "
                                         "to their sides, px)");
    y0 += 12;
    if (!views || views->type != JSON_ARRAY || views->count == 0) {
        text(out, MARGIN, y0 + 14, "", "(no views in the file)");
        return y0 + 40;
    }
    for (v = views->child; v; v = v->next)
        if (num_or(v, "rms", -1.0) > worst)
            worst = num_or(v, "rms", -1.0);
    scale = worst > 0.0 ? 500.0 / worst : 0.0;
    for (v = views->child; v; v = v->next, n++) {
        double rms = num_or(v, "rms", -1.0), y = y0 + n * (BAR_H + 4);
        const json_value_t *rl = json_get(v, "relabelled");
        int relabelled = rl && rl->type == JSON_BOOL && rl->number != 0.0;
        text(out, MARGIN, y + BAR_H - 4, "", "%s%s", str_or(v, "name", "?"),
             relabelled ? " (relabelled)" : "");
        if (rms >= 0.0) {
            fprintf(out,
                    "<rect x=\"%d\" y=\"%.1f\" width=\"%.1f\" height=\"%d\" fill=\"%s\"/>\n",
                    MARGIN + 200, y, rms * scale, BAR_H,
                    rms > 2.0 * (all > 0 ? all : worst) ? "#c00" : "#4a90d9");
            text(out, MARGIN + 200 + rms * scale + 6, y + BAR_H - 4, "", "%.3g", rms);
        } else {
            text(out, MARGIN + 200, y + BAR_H - 4, "", "not known");
        }
    }
    y0 += n * (BAR_H + 4) + 8;
    if (all >= 0.0)
        text(out, MARGIN, y0 + 10, "", "All views: %.3g px rms. A bar twice the overall rms "
                                       "is red: look at that view.",
             all);
    return y0 + 40;
}

/* ---- the numbers and the sigma table ------------------------------------------------- */

/* One sigma of key (element idx of an array when idx >= 0) from the
 * object sig, in the column at x: "-" when sig lacks it, "not estimated"
 * when there is no sig. */
static void sigma_cell(FILE *out, double x, double y, const json_value_t *sig, const char *key,
                       int idx)
{
    const json_value_t *s = json_get(sig, key);
    if (s && idx >= 0 && s->type == JSON_ARRAY && json_at(s, idx))
        s = json_at(s, idx);
    if (s && s->type == JSON_NUMBER)
        text(out, x, y, "", "%.3g", s->number);
    else
        text(out, x, y, "fill=\"#888\"", "%s", sig ? "-" : "not estimated");
}

/* A row of the table: the value, its sigma and, when the views' jackknife
 * ran (jk), its sigma over the views. */
static void param_row(FILE *out, double y, const char *name, double value, const json_value_t *sig,
                      const json_value_t *jk, const char *key, int idx, const char *unit)
{
    text(out, MARGIN, y, "", "%s", name);
    text(out, MARGIN + 120, y, "", "%.10g", value);
    sigma_cell(out, MARGIN + 320, y, sig, key, idx);
    if (jk)
        sigma_cell(out, MARGIN + 420, y, jk, key, idx);
    text(out, MARGIN + (jk ? 540 : 460), y, "fill=\"#666\"", "%s", unit);
}

/* Whether the result's warnings hold code. */
static int warned(const json_value_t *root, const char *code)
{
    const json_value_t *w = json_get(root, "warnings"), *e;
    for (e = w && w->type == JSON_ARRAY ? w->child : NULL; e; e = e->next)
        if (strcmp(str_or(e, "code", ""), code) == 0)
            return 1;
    return 0;
}

static double table(FILE *out, const report_t *r, double y0)
{
    const calfile_calib_t *c = &r->cal;
    const json_value_t *sig = json_get(r->root, "sigma");
    const json_value_t *jk = sig ? json_get(r->root, "sigma_jackknife") : NULL;
    double y = y0;
    int i;
    text(out, MARGIN, y, "class=\"h\"", "Parameters and their 1-sigma uncertainty");
    y += 22;
    text(out, MARGIN, y, "class=\"b\"", "parameter");
    text(out, MARGIN + 120, y, "class=\"b\"", "value");
    text(out, MARGIN + 320, y, "class=\"b\"", "1-sigma");
    if (jk)
        text(out, MARGIN + 420, y, "class=\"b\"", "over the views");
    y += 18;
    param_row(out, y, "fx", c->cam.fx, sig, jk, "fx", -1, "px");
    param_row(out, y += 18, "fy", c->cam.fy, sig, jk, "fy", -1, "px");
    param_row(out, y += 18, "u0", c->cam.u0, sig, jk, "u0", -1, "px");
    param_row(out, y += 18, "v0", c->cam.v0, sig, jk, "v0", -1, "px");
    for (i = 0; i < c->dist.n; i++) {
        char name[8];
        snprintf(name, sizeof(name), "k%d", i + 1);
        param_row(out, y += 18, name, c->dist.k[i], sig, jk, "k", i,
                  "paper model, distorted -> ideal");
    }
    param_row(out, y += 18, "aspect", num_or(r->root, "aspect", NAN), sig, jk, "aspect", -1,
              "|AB| / |BC| of the rectangle");
    param_row(out, y += 18, "lambda", c->lambda, sig, jk, "lambda", -1, "dy/dx = fx/fy");
    if (sig)
        text(out, MARGIN, y += 24, "fill=\"#666\"", "noise estimated from the residuals: %.3g px",
             num_or(r->root, "noise_px", NAN));
    if (jk)
        text(out, MARGIN, y += 18, "fill=\"#666\"",
             "over the views: the spread of the calibrations leaving each view out (the "
             "views' jackknife)%s",
             warned(r->root, "views_disagree")
                 ? "; the views disagree beyond their noise: trust this column"
                 : "");
    return y + 40;
}

static double opencv_table(FILE *out, const report_t *r, double y0)
{
    const json_value_t *o = json_get(r->root, "opencv");
    static const char *const forms[2] = {"plumb_bob", "rational_polynomial"};
    double y = y0;
    int f;
    if (!o || strcmp(str_or(o, "status", ""), "ok") != 0)
        return y0;
    text(out, MARGIN, y, "class=\"h\"", "In OpenCV's models (largest deviation over the frame)");
    y += 22;
    text(out, MARGIN, y, "class=\"b\"", "form");
    text(out, MARGIN + 200, y, "class=\"b\"", "max px");
    text(out, MARGIN + 300, y, "class=\"b\"", "rms px");
    text(out, MARGIN + 400, y, "class=\"b\"", "undistort max px");
    for (f = 0; f < 2; f++) {
        const json_value_t *e = json_get(o, forms[f]);
        int chosen = strcmp(str_or(o, "chosen", ""), forms[f]) == 0;
        if (!e)
            continue;
        y += 18;
        text(out, MARGIN, y, chosen ? "class=\"b\"" : "", "%s%s", forms[f],
             chosen ? " (in the files)" : "");
        text(out, MARGIN + 200, y, "", "%.2g", num_or(e, "max_px", NAN));
        text(out, MARGIN + 300, y, "", "%.2g", num_or(e, "rms_px", NAN));
        text(out, MARGIN + 400, y, "", "%.2g", num_or(e, "max_undistort_px", NAN));
    }
    y += 22;
    text(out, MARGIN, y, "fill=\"#666\"", "tolerance %.3g px: %s", num_or(o, "tolerance_px", NAN),
         json_get(o, "meets_tolerance") && json_get(o, "meets_tolerance")->number != 0.0
             ? "met"
             : "NOT met (the files carry the closest form)");
    return y + 40;
}

/* ---- the page ----------------------------------------------------------------------- */

/* The page's body, into out; returns the page's height. */
static double write_body(FILE *out, const report_t *r)
{
    const calfile_calib_t *c = &r->cal;
    const json_value_t *views = json_get(r->root, "views");
    double y = 40;
    text(out, MARGIN, y, "font-size=\"20\" font-weight=\"bold\"", "rectcal calibration report");
    y += 22;
    text(out, MARGIN, y, "fill=\"#555\"", "%s%s%s%s%s",
         str_or(r->root, "source", "source not recorded"), json_get(r->root, "date") ? ", " : "",
         str_or(r->root, "date", ""), json_get(r->root, "tool") ? ", " : "",
         str_or(r->root, "tool", ""));
    y += 20;
    text(out, MARGIN, y, "",
         "fx %.2f  fy %.2f  u0 %.2f  v0 %.2f px;  k = (%.6g, %.6g);  method %s, %d views",
         c->cam.fx, c->cam.fy, c->cam.u0, c->cam.v0, c->dist.n > 0 ? c->dist.k[0] : 0.0,
         c->dist.n > 1 ? c->dist.k[1] : 0.0, str_or(r->root, "method", "?"),
         views && views->type == JSON_ARRAY ? views->count : 0);
    y += 36;
    y = field(out, r, y);
    y = residuals(out, r, y);
    y = table(out, r, y);
    y = opencv_table(out, r, y);
    return y + 10;
}

/* The body goes to memory first: the page's height is known only after it. */
static int write_svg(FILE *out, void *ctx)
{
    const report_t *r = ctx;
    char *body = NULL;
    size_t len = 0;
    double h;
    int rc;
    FILE *mem = open_memstream(&body, &len);
    if (!mem)
        return -ENOMEM;
    h = write_body(mem, r);
    if (fclose(mem) != 0 || !body) {
        free(body);
        return -ENOMEM;
    }
    fprintf(out,
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%.0f\" "
            "viewBox=\"0 0 %d %.0f\" font-family=\"sans-serif\" font-size=\"13\">\n"
            "<style>.h{font-size:16px;font-weight:bold}.b{font-weight:bold}"
            ".a{stroke:#222;stroke-width:1.2}</style>\n"
            "<defs><marker id=\"ah\" viewBox=\"0 0 6 6\" refX=\"5\" refY=\"3\" "
            "markerWidth=\"5\" markerHeight=\"5\" orient=\"auto\"><path d=\"M0 0L6 3L0 6z\" "
            "fill=\"#222\"/></marker></defs>\n"
            "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n",
            PAGE_W, h, PAGE_W, h);
    fwrite(body, 1, len, out);
    fputs("</svg>\n", out);
    rc = atomic_stream_error(out); /* before free, which may set errno */
    free(body);
    return rc;
}

int cmd_report(int argc, char **argv)
{
    const char *in_path = NULL, *out_path = NULL;
    report_t r;
    json_value_t *root;
    atomic_step_t step;
    char msg[1024];
    json_writer_t w;
    int rc;
    const cli_opt_t opts[] = {{"-o", "--output", &out_path, "an output file (report.svg)"}};
    cli_args_t args = {opts, 1, NULL, NULL, &in_path, 1, "one calibration file only", 0, help,
                       "rectcal report CALIB.json -o report.svg"};

    if ((rc = cli_scan(&cmd, &args, argc, argv)) >= 0)
        return rc;
    if (!in_path)
        return cli_usage_error(&cmd, "no calibration file given (PREFIX.json)");
    if (!out_path)
        return cli_usage_error(&cmd, "no output given: -o report.svg");
    {
        size_t n = strlen(out_path);
        if (n < 4 || strcasecmp(out_path + n - 4, ".svg") != 0)
            return cli_usage_error(&cmd,
                                   "'%s': the report is an SVG page; give an output ending in "
                                   ".svg (convert it to PNG with e.g. rsvg-convert)",
                                   out_path);
    }

    rc = calfile_read_json(&r.cal, in_path, msg, sizeof(msg));
    if (rc)
        return cli_error(&cmd, rc == -EINVAL ? "parse_error" : "io_error", msg, in_path, 0,
                         EXIT_USAGE);
    root = json_parse_file(in_path, msg, sizeof(msg));
    if (!root)
        return cli_error(&cmd, "parse_error", msg, in_path, 0, EXIT_USAGE);
    r.root = root;
    rc = atomic_write_file(out_path, write_svg, &r, &step);
    json_free(root);
    if (rc) {
        char m2[1200];
        atomic_error_message(m2, sizeof(m2), out_path, step, rc);
        return cli_error(&cmd, "io_error", m2, out_path, 0, EXIT_USAGE);
    }
    json_init(&w, stdout, 1);
    json_begin_object(&w);
    json_kv_str(&w, "status", "ok");
    json_kv_str(&w, "message", "report written");
    json_kv_str(&w, "input", in_path);
    json_kv_str(&w, "output", out_path);
    json_end_object(&w);
    return cli_finish(&w, EXIT_OK);
}
