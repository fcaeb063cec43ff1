/*
 * render.c: the renderer (render.h): coverage of the target's regions per
 * pixel through the exact correction model, then vignetting, blur, noise,
 * 8-bit rounding and JPEG; and the truth about the rendered rectangle.
 */
#include "render.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "atomic.h"
#include "scene_json.h"

#define PI 3.14159265358979323846

/* A pixel at least this far (image pixels, linearised) from a side is on
 * one side of it entirely: half the square's diagonal (0.7071) plus room
 * for the linearisation's error over the pixel. */
#define FULL_SIDE_PX 0.75
/* Nearest-point search on an edge: a scan, then golden section to this
 * width of the t bracket (t in [0, 1] along sides hundreds of px long). */
#define EDGE_SCAN_POINTS 65
#define EDGE_T_TOL 1e-12
#define IN_VIEW_POINTS 200
/* Clutter: shapes keep this far (px) from the target's bounding box. */
#define CLUTTER_CLEARANCE_PX 6.0
#define CLUTTER_TRIES_PER_SHAPE 60
#define RENDER_MAX_CLUTTER 64
/* Pixels per side of the tiles classified whole (render_view_linear). */
#define TILE 8

/* ---- status names --------------------------------------------------------- */

#define NAME_(e, name, msg) name,
#define MSG_(e, name, msg) msg,
static const char *const status_names[] = {RENDER_STATUS_LIST(NAME_)};
static const char *const status_msgs[] = {RENDER_STATUS_LIST(MSG_)};
#undef NAME_
#undef MSG_
#define ENUM_NAME_(e, name) name,
static const char *const target_names[] = {RENDER_TARGET_LIST(ENUM_NAME_)};
static const char *const background_names[] = {RENDER_BACKGROUND_LIST(ENUM_NAME_)};
#undef ENUM_NAME_

const char *render_status_name(render_status_t s)
{
    return (s >= 0 && s < RENDER_STATUS_COUNT) ? status_names[s] : "unknown";
}

const char *render_status_str(render_status_t s)
{
    return (s >= 0 && s < RENDER_STATUS_COUNT) ? status_msgs[s] : "unknown render status";
}

static render_status_t fail(render_status_t st, char *err, size_t err_size, const char *fmt, ...)
{
    if (err && err_size > 0) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err, err_size, fmt, ap);
        va_end(ap);
    }
    return st;
}

/* ---- settings --------------------------------------------------------------- */

void render_params_default(render_params_t *p)
{
    memset(p, 0, sizeof(*p));
    p->target = RENDER_TARGET_SHEET;
    p->level = 200.0;
    p->contrast = 100.0;
    p->blur_px = 0.8;
    p->noise = 2.0;
    p->vignetting = 0.0;
    p->corner_radius = 0.0;
    p->border = -1.0;
    p->margin = -1.0;
    p->background = RENDER_BACKGROUND_FLAT;
    p->background_level = 60.0;
    p->background_amplitude = 20.0;
    p->background_scale_px = 24.0;
    p->clutter = 0;
    p->supersampling = 0;
    p->corner_samples = 16;
    p->format = IMAGE_FORMAT_PNG;
    p->jpeg_quality = 90;
    p->has_seed = 0;
    p->seed = 0;
}

static double border_of(const render_params_t *p, const scene_t *s)
{
    return p->border >= 0.0 ? p->border : 0.08 * fmin(s->ab, s->bc);
}

static double margin_of(const render_params_t *p, const scene_t *s)
{
    return p->margin >= 0.0 ? p->margin : 0.1 * fmin(s->ab, s->bc);
}

typedef struct {
    const char *file;
    char *err;
    size_t err_size;
    int *line;
} pctx_t;

static render_status_t bad(pctx_t *c, const json_value_t *v, const char *fmt, ...)
{
    if (c->err && c->err_size > 0) {
        char what[256];
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(what, sizeof(what), fmt, ap);
        va_end(ap);
        snprintf(c->err, c->err_size, "%s:%d: %s", c->file ? c->file : "(scene)", v ? v->line : 0,
                 what);
    }
    if (c->line)
        *c->line = v ? v->line : 0;
    return RENDER_ERR_SETTINGS;
}

static render_status_t check_keys(pctx_t *c, const json_value_t *obj, const char *where,
                                  const char *const *keys, const char *list)
{
    const json_value_t *m, *n;
    for (m = obj->child; m; m = m->next) {
        int i, known = 0;
        for (i = 0; keys[i]; i++)
            known |= strcmp(m->key, keys[i]) == 0;
        if (!known)
            return bad(c, m, "unknown key '%.40s' in %s; the keys are %s", m->key, where, list);
        for (n = m->next; n; n = n->next)
            if (strcmp(n->key, m->key) == 0)
                return bad(c, n, "%s.%s given twice", where, m->key);
    }
    return RENDER_OK;
}

/* A number member in [lo, hi] with its unit in the message. */
static render_status_t get_num(pctx_t *c, const json_value_t *obj, const char *where,
                               const char *key, double lo, double hi, const char *unit,
                               double *out)
{
    const json_value_t *v = json_get(obj, key);
    if (!v)
        return RENDER_OK;
    if (v->type != JSON_NUMBER || !(v->number >= lo && v->number <= hi))
        return bad(c, v, "%s.%s must be a number in [%g, %g] (%s)", where, key, lo, hi, unit);
    *out = v->number;
    return RENDER_OK;
}

static render_status_t get_int(pctx_t *c, const json_value_t *obj, const char *where,
                               const char *key, double lo, double hi, const char *unit,
                               double *out)
{
    const json_value_t *v = json_get(obj, key);
    if (!v)
        return RENDER_OK;
    if (v->type != JSON_NUMBER || !(v->number >= lo && v->number <= hi) ||
        v->number != floor(v->number))
        return bad(c, v, "%s.%s must be an integer in [%.0f, %.0f] (%s)", where, key, lo, hi,
                   unit);
    *out = v->number;
    return RENDER_OK;
}

static render_status_t get_enum(pctx_t *c, const json_value_t *obj, const char *where,
                                const char *key, const char *const *names, int n, int *out)
{
    const json_value_t *v = json_get(obj, key);
    int i;
    char list[128] = "";
    if (!v)
        return RENDER_OK;
    for (i = 0; i < n; i++) {
        if (v->type == JSON_STRING && strcmp(v->string, names[i]) == 0) {
            *out = i;
            return RENDER_OK;
        }
        snprintf(list + strlen(list), sizeof(list) - strlen(list), "%s\"%s\"", i ? ", " : "",
                 names[i]);
    }
    return bad(c, v, "%s.%s must be one of %s", where, key, list);
}

render_status_t render_params_from_json(render_params_t *p, const json_value_t *render,
                                        const scene_t *s, const char *file, char *err,
                                        size_t err_size, int *err_line)
{
    static const char *const keys[] = {
        "target",        "level",  "contrast", "blur_px",    "noise",      "vignetting",
        "corner_radius", "border", "margin",   "background", "clutter",    "supersampling",
        "corner_samples", "format", "jpeg_quality", "seed",  NULL};
    static const char *const bg_keys[] = {"type", "level", "amplitude", "scale_px", NULL};
    static const char *const formats[] = {"png", "jpeg", "pgm"};
    pctx_t c = {file, err, err_size, err_line};
    render_status_t st = RENDER_OK;
    const json_value_t *bg, *v;
    double x, lo_level, hi_level, inner;
    int e;

    render_params_default(p);
    if (!render)
        return RENDER_OK;
    if (render->type != JSON_OBJECT)
        return bad(&c, render, "render must be an object of render settings");
    if ((st = check_keys(&c, render, "render", keys,
                         "target, level, contrast, blur_px, noise, vignetting, corner_radius, "
                         "border, margin, background, clutter, supersampling, corner_samples, "
                         "format, jpeg_quality, seed")))
        return st;
    e = (int)p->target;
    if ((st = get_enum(&c, render, "render", "target", target_names, RENDER_TARGET_COUNT, &e)))
        return st;
    p->target = (render_target_t)e;
    if ((st = get_num(&c, render, "render", "level", 0, 255, "grey levels", &p->level)) ||
        (st = get_num(&c, render, "render", "contrast", -255, 255, "grey levels", &p->contrast)) ||
        (st = get_num(&c, render, "render", "blur_px", 0, 20, "Gaussian sigma, pixels",
                      &p->blur_px)) ||
        (st = get_num(&c, render, "render", "noise", 0, 50, "Gaussian sigma, grey levels",
                      &p->noise)) ||
        (st = get_num(&c, render, "render", "vignetting", 0, 0.9,
                      "fraction of light lost at the far corner", &p->vignetting)) ||
        (st = get_num(&c, render, "render", "corner_radius", 0, HUGE_VAL, "world units",
                      &p->corner_radius)) ||
        (st = get_num(&c, render, "render", "border", 0, HUGE_VAL, "world units", &p->border)) ||
        (st = get_num(&c, render, "render", "margin", 0, HUGE_VAL, "world units", &p->margin)))
        return st;
    if ((v = json_get(render, "contrast")) && p->contrast == 0.0)
        return bad(&c, v, "render.contrast must not be 0 (grey levels; the edge would vanish)");
    x = p->clutter;
    if ((st = get_int(&c, render, "render", "clutter", 0, RENDER_MAX_CLUTTER, "shapes", &x)))
        return st;
    p->clutter = (int)x;
    x = p->supersampling;
    if ((st = get_int(&c, render, "render", "supersampling", 0, 64,
                      "0: analytic; N: N x N samples", &x)))
        return st;
    p->supersampling = (int)x;
    x = p->corner_samples;
    if ((st = get_int(&c, render, "render", "corner_samples", 2, 64, "N x N samples", &x)))
        return st;
    p->corner_samples = (int)x;
    e = 0;
    if ((st = get_enum(&c, render, "render", "format", formats, 3, &e)))
        return st;
    p->format = e == 1 ? IMAGE_FORMAT_JPEG : e == 2 ? IMAGE_FORMAT_PNM : IMAGE_FORMAT_PNG;
    x = p->jpeg_quality;
    if ((st = get_int(&c, render, "render", "jpeg_quality", 1, 100, "JPEG quality", &x)))
        return st;
    p->jpeg_quality = (int)x;
    if ((v = json_get(render, "seed"))) {
        if ((st = get_int(&c, render, "render", "seed", 0, 9007199254740992.0, "integer", &x)))
            return st;
        p->has_seed = 1;
        p->seed = (uint64_t)x;
    }
    if ((bg = json_get(render, "background"))) {
        if (bg->type != JSON_OBJECT)
            return bad(&c, bg, "render.background must be an object {\"type\": ...}");
        if ((st = check_keys(&c, bg, "render.background", bg_keys,
                             "type, level, amplitude, scale_px")))
            return st;
        e = 0;
        if ((st = get_enum(&c, bg, "render.background", "type", background_names,
                           RENDER_BACKGROUND_COUNT, &e)))
            return st;
        p->background = (render_background_t)e;
        if ((v = json_get(bg, "level")) && p->target == RENDER_TARGET_SHEET)
            return bad(&c, v, "render.background.level is for screens and frames; a sheet's "
                              "surface is level - contrast");
        if ((st = get_num(&c, bg, "render.background", "level", 0, 255, "grey levels",
                          &p->background_level)) ||
            (st = get_num(&c, bg, "render.background", "amplitude", 0, 255, "grey levels",
                          &p->background_amplitude)) ||
            (st = get_num(&c, bg, "render.background", "scale_px", 2, 10000, "pixels",
                          &p->background_scale_px)))
            return st;
    }
    /* Cross-checks: every level the frame can hold must be a grey level. */
    v = json_get(render, "contrast") ? json_get(render, "contrast") : render;
    inner = p->level - p->contrast;
    if (inner < 0.0 || inner > 255.0)
        return bad(&c, v, "render.level - render.contrast is %g, outside 0..255 grey levels",
                   inner);
    lo_level = p->target == RENDER_TARGET_SHEET ? inner : p->background_level;
    hi_level = lo_level;
    if (p->background != RENDER_BACKGROUND_FLAT) {
        lo_level -= p->background_amplitude;
        hi_level += p->background_amplitude;
    }
    if (lo_level < 0.0 || hi_level > 255.0)
        return bad(&c, bg ? bg : render,
                   "the background spans %g..%g grey levels, outside 0..255; lower "
                   "render.background.amplitude",
                   lo_level, hi_level);
    if (s && p->corner_radius >= 0.5 * fmin(s->ab, s->bc))
        return bad(&c, json_get(render, "corner_radius"),
                   "render.corner_radius %g must be below half the shorter side (%g)",
                   p->corner_radius, 0.5 * fmin(s->ab, s->bc));
    return RENDER_OK;
}

void render_params_write_json(json_writer_t *w, const render_params_t *p, const scene_t *s)
{
    json_kv_str(w, "target", target_names[p->target]);
    json_kv_num(w, "level", p->level);
    json_kv_num(w, "contrast", p->contrast);
    json_kv_num(w, "blur_px", p->blur_px);
    json_kv_num(w, "noise", p->noise);
    json_kv_num(w, "vignetting", p->vignetting);
    json_kv_num(w, "corner_radius", p->corner_radius);
    json_kv_num(w, "border", border_of(p, s));
    json_kv_num(w, "margin", margin_of(p, s));
    json_key(w, "background");
    json_begin_object(w);
    json_kv_str(w, "type", background_names[p->background]);
    if (p->target != RENDER_TARGET_SHEET)
        json_kv_num(w, "level", p->background_level);
    json_kv_num(w, "amplitude", p->background_amplitude);
    json_kv_num(w, "scale_px", p->background_scale_px);
    json_end_object(w);
    json_kv_int(w, "clutter", p->clutter);
    json_kv_int(w, "supersampling", p->supersampling);
    json_kv_int(w, "corner_samples", p->corner_samples);
    json_kv_str(w, "format", p->format == IMAGE_FORMAT_JPEG  ? "jpeg"
                             : p->format == IMAGE_FORMAT_PNM ? "pgm"
                                                             : "png");
    json_kv_int(w, "jpeg_quality", p->jpeg_quality);
    json_kv_int(w, "seed", (long long)(p->has_seed ? p->seed : s->seed));
}

/* ---- geometry --------------------------------------------------------------- */

/* Smallest positive s = r^2 with 1 + 3 k1 s + 5 k2 s^2 = 0 (where the
 * correction g(r) = r (1 + k1 r^2 + k2 r^4) stops increasing), or
 * HUGE_VAL when there is none (METHOD.md §2). */
static double monotonic_r2(const rectcal_distortion_t *d)
{
    double k1 = d->n > 0 ? d->k[0] : 0.0, k2 = d->n > 1 ? d->k[1] : 0.0;
    double a = 5.0 * k2, b = 3.0 * k1, best = HUGE_VAL;
    if (a == 0.0)
        return b < 0.0 ? -1.0 / b : HUGE_VAL;
    if (b * b - 4.0 * a >= 0.0) {
        double sq = sqrt(b * b - 4.0 * a);
        double q = -0.5 * (b + (b >= 0.0 ? sq : -sq));
        double s1 = q / a, s2 = q != 0.0 ? 1.0 / q : HUGE_VAL;
        if (s1 > 0.0)
            best = s1;
        if (s2 > 0.0 && s2 < best)
            best = s2;
    }
    return best;
}

static int invert3(double out[9], const double m[9])
{
    double c00 = m[4] * m[8] - m[5] * m[7], c01 = m[5] * m[6] - m[3] * m[8],
           c02 = m[3] * m[7] - m[4] * m[6];
    double det = m[0] * c00 + m[1] * c01 + m[2] * c02;
    double scale = fabs(m[0]) + fabs(m[1]) + fabs(m[2]) + fabs(m[3]) + fabs(m[4]) + fabs(m[5]) +
                   fabs(m[6]) + fabs(m[7]) + fabs(m[8]);
    if (!isfinite(det) || fabs(det) <= 1e-14 * scale * scale * scale)
        return -1;
    out[0] = c00 / det;
    out[1] = (m[2] * m[7] - m[1] * m[8]) / det;
    out[2] = (m[1] * m[5] - m[2] * m[4]) / det;
    out[3] = c01 / det;
    out[4] = (m[0] * m[8] - m[2] * m[6]) / det;
    out[5] = (m[2] * m[3] - m[0] * m[5]) / det;
    out[6] = c02 / det;
    out[7] = (m[1] * m[6] - m[0] * m[7]) / det;
    out[8] = (m[0] * m[4] - m[1] * m[3]) / det;
    return 0;
}

render_status_t render_geom_init(render_geom_t *g, const scene_t *s, int view)
{
    double H[9];
    if (!g || !s || view < 0 || view >= s->n_views)
        return RENDER_ERR_SCENE;
    memset(g, 0, sizeof(*g));
    g->cam = s->cam;
    g->dist = s->dist;
    scene_homography(H, s, view); /* H^-1 (u, v, 1) = (X, Y, 1) / depth */
    if (invert3(g->Hinv, H) != 0)
        return RENDER_ERR_SCENE; /* the plane seen edge-on */
    g->r2_max = monotonic_r2(&s->dist);
    return RENDER_OK;
}

int render_plane_point(double *X, double *Y, const render_geom_t *g, double ud, double vd)
{
    double u, v, a, b, w, xn = (ud - g->cam.u0) / g->cam.fx, yn = (vd - g->cam.v0) / g->cam.fy;
    if (!(xn * xn + yn * yn < g->r2_max))
        return -1;
    rectcal_correct(&u, &v, &g->cam, &g->dist, ud, vd);
    a = g->Hinv[0] * u + g->Hinv[1] * v + g->Hinv[2];
    b = g->Hinv[3] * u + g->Hinv[4] * v + g->Hinv[5];
    w = g->Hinv[6] * u + g->Hinv[7] * v + g->Hinv[8];
    if (!(w > 0.0))
        return -1;
    *X = a / w;
    *Y = b / w;
    return isfinite(*X) && isfinite(*Y) ? 0 : -1;
}

/* ---- coverage ----------------------------------------------------------------- */

typedef struct {
    double hx, hy, rc; /* half-sizes along world x, y; corner radius */
    double level;      /* grey level inside */
} region_t;

/* A pixel's plane point and the plane's motion across it. */
typedef struct {
    int ok;            /* centre sees the plane */
    int all_ok;        /* so do the four mid-edge points */
    double X, Y;
    double dXdx, dXdy, dYdx, dYdy; /* secants across the pixel, world units per px */
} pixel_geom_t;

static void pixel_geom(pixel_geom_t *pg, const render_geom_t *g, int x, int y)
{
    double xl, yl, xr, yr, xu, yu, xd, yd;
    int nl, nr, nu, nd;
    pg->ok = render_plane_point(&pg->X, &pg->Y, g, x, y) == 0;
    nl = render_plane_point(&xl, &yl, g, x - 0.5, y) == 0;
    nr = render_plane_point(&xr, &yr, g, x + 0.5, y) == 0;
    nu = render_plane_point(&xu, &yu, g, x, y - 0.5) == 0;
    nd = render_plane_point(&xd, &yd, g, x, y + 0.5) == 0;
    pg->all_ok = pg->ok && nl && nr && nu && nd;
    if (!pg->all_ok) {
        pg->dXdx = pg->dXdy = pg->dYdx = pg->dYdy = 0.0;
        return;
    }
    pg->dXdx = xr - xl;
    pg->dYdx = yr - yl;
    pg->dXdy = xd - xu;
    pg->dYdy = yd - yu;
}

static int inside_region(const region_t *r, double X, double Y)
{
    double ax = fabs(X), ay = fabs(Y);
    if (ax > r->hx || ay > r->hy)
        return 0;
    if (r->rc > 0.0 && ax > r->hx - r->rc && ay > r->hy - r->rc) {
        double dx = ax - (r->hx - r->rc), dy = ay - (r->hy - r->rc);
        return dx * dx + dy * dy <= r->rc * r->rc;
    }
    return 1;
}

/* n x n exact point tests across pixel (x, y). */
static double sampled_coverage(const render_geom_t *g, const region_t *r, int x, int y, int n)
{
    int i, j, hits = 0;
    for (j = 0; j < n; j++)
        for (i = 0; i < n; i++) {
            double X, Y;
            double ud = x - 0.5 + (i + 0.5) / n, vd = y - 0.5 + (j + 0.5) / n;
            if (render_plane_point(&X, &Y, g, ud, vd) == 0 && inside_region(r, X, Y))
                hits++;
        }
    return (double)hits / ((double)n * n);
}

/* Clips polygon (n vertices, (n,2)) to a gx dx + gy dy + s <= 0; returns the new count. */
static int clip_halfplane(double *out, const double *in, int n, double gx, double gy, double s)
{
    int i, m = 0;
    for (i = 0; i < n; i++) {
        const double *p = in + 2 * i, *q = in + 2 * ((i + 1) % n);
        double fp = gx * p[0] + gy * p[1] + s, fq = gx * q[0] + gy * q[1] + s;
        if (fp <= 0.0) {
            out[2 * m] = p[0];
            out[2 * m + 1] = p[1];
            m++;
        }
        if ((fp < 0.0 && fq > 0.0) || (fp > 0.0 && fq < 0.0)) {
            double t = fp / (fp - fq);
            out[2 * m] = p[0] + t * (q[0] - p[0]);
            out[2 * m + 1] = p[1] + t * (q[1] - p[1]);
            m++;
        }
    }
    return m;
}

static double region_coverage(const render_geom_t *g, const pixel_geom_t *pg, const region_t *r,
                              int x, int y, int samples, int corner_samples)
{
    /* Sides AB, BC, CD, DA: n . (X, Y) - h <= 0 inside (scene.h's layout:
     * AB at X = -hx, BC at Y = -hy, CD at X = +hx, DA at Y = +hy). */
    static const double nx[4] = {-1, 0, 1, 0}, ny[4] = {0, -1, 0, 1};
    double sv[4], gx[4], gy[4], d[4];
    double poly[2][2 * 12];
    int j, n, cur, all_in = 1;

    if (!pg->all_ok) /* the horizon or the domain's rim crosses the pixel */
        return sampled_coverage(g, r, x, y, corner_samples);
    for (j = 0; j < 4; j++) {
        double h = (j & 1) ? r->hy : r->hx, gn;
        sv[j] = nx[j] * pg->X + ny[j] * pg->Y - h;
        gx[j] = nx[j] * pg->dXdx + ny[j] * pg->dYdx;
        gy[j] = nx[j] * pg->dXdy + ny[j] * pg->dYdy;
        gn = sqrt(gx[j] * gx[j] + gy[j] * gy[j]);
        if (!(gn > 0.0) || !isfinite(gn))
            return sampled_coverage(g, r, x, y, corner_samples);
        d[j] = sv[j] / gn;
        if (d[j] > FULL_SIDE_PX)
            return 0.0;
        if (d[j] > -FULL_SIDE_PX)
            all_in = 0;
    }
    if (r->rc > 0.0) {
        /* The pixel's footprint on the plane, generously: does it reach
         * a corner's rounded zone? */
        double ex = FULL_SIDE_PX * (fabs(pg->dXdx) + fabs(pg->dXdy));
        double ey = FULL_SIDE_PX * (fabs(pg->dYdx) + fabs(pg->dYdy));
        if (fabs(pg->X) + ex > r->hx - r->rc && fabs(pg->Y) + ey > r->hy - r->rc)
            return sampled_coverage(g, r, x, y, corner_samples);
    }
    if (all_in)
        return 1.0;
    if (samples > 0)
        return sampled_coverage(g, r, x, y, samples);
    /* The pixel square, clipped by each nearby side's half-plane. */
    poly[0][0] = -0.5, poly[0][1] = -0.5, poly[0][2] = 0.5, poly[0][3] = -0.5;
    poly[0][4] = 0.5, poly[0][5] = 0.5, poly[0][6] = -0.5, poly[0][7] = 0.5;
    n = 4;
    cur = 0;
    for (j = 0; j < 4 && n > 0; j++) {
        if (d[j] <= -FULL_SIDE_PX)
            continue;
        n = clip_halfplane(poly[1 - cur], poly[cur], n, gx[j], gy[j], sv[j]);
        cur = 1 - cur;
    }
    {
        double area = 0.0;
        int i;
        for (i = 0; i < n; i++) {
            const double *p = poly[cur] + 2 * i, *q = poly[cur] + 2 * ((i + 1) % n);
            area += p[0] * q[1] - q[0] * p[1];
        }
        area = 0.5 * fabs(area);
        return area > 1.0 ? 1.0 : area;
    }
}

double render_pixel_coverage(const render_geom_t *g, double hx, double hy, double rc, int x, int y,
                             int samples, int corner_samples)
{
    pixel_geom_t pg;
    region_t r;
    r.hx = hx;
    r.hy = hy;
    r.rc = rc;
    r.level = 0.0;
    pixel_geom(&pg, g, x, y);
    return region_coverage(g, &pg, &r, x, y, samples, corner_samples > 1 ? corner_samples : 16);
}

/* ---- truth -------------------------------------------------------------------- */

static void exact_scene(scene_t *e, const scene_t *s)
{
    *e = *s;
    e->inverse = RECTCAL_INVERSE_NEWTON;
}

render_status_t render_edge_point(double *ud, double *vd, const scene_t *s, int view, int side,
                                  double t)
{
    scene_t e;
    double a[3], b[3], p[3], u, v;
    if (!s || view < 0 || view >= s->n_views || side < 0 || side > 3 || !isfinite(t))
        return RENDER_ERR_SCENE;
    exact_scene(&e, s);
    scene_vertex(a, s, side);
    scene_vertex(b, s, (side + 1) & 3);
    p[0] = a[0] + t * (b[0] - a[0]);
    p[1] = a[1] + t * (b[1] - a[1]);
    p[2] = 0.0;
    return scene_project(ud, vd, &u, &v, &e, view, p) == RECTCAL_OK ? RENDER_OK
                                                                     : RENDER_ERR_SCENE;
}

render_status_t render_true_vertices(double uv[8], const scene_t *s, int view)
{
    int i;
    for (i = 0; i < 4; i++) {
        render_status_t st = render_edge_point(&uv[2 * i], &uv[2 * i + 1], s, view, i, 0.0);
        if (st != RENDER_OK)
            return st;
    }
    return RENDER_OK;
}

static double edge_d2(const scene_t *s, int view, int side, double t, double u, double v)
{
    double ud, vd;
    if (render_edge_point(&ud, &vd, s, view, side, t) != RENDER_OK)
        return HUGE_VAL;
    return (ud - u) * (ud - u) + (vd - v) * (vd - v);
}

render_status_t render_edge_distance(double *dist, double *t_nearest, const scene_t *s, int view,
                                     int side, double u, double v)
{
    /* Golden section: bracket [a, b] shrinks by 1/phi per step. */
    const double ratio = 0.5 * (sqrt(5.0) - 1.0);
    double best = HUGE_VAL, a, b, c1, c2, f1, f2, t, d2, X, Y;
    int i, ibest = 0;
    render_geom_t g;
    if (!dist || !s || view < 0 || view >= s->n_views || side < 0 || side > 3 || !isfinite(u) ||
        !isfinite(v))
        return RENDER_ERR_SCENE;
    for (i = 0; i < EDGE_SCAN_POINTS; i++) {
        double f = edge_d2(s, view, side, (double)i / (EDGE_SCAN_POINTS - 1), u, v);
        if (f < best) {
            best = f;
            ibest = i;
        }
    }
    if (best == HUGE_VAL)
        return RENDER_ERR_SCENE;
    a = (double)(ibest > 0 ? ibest - 1 : 0) / (EDGE_SCAN_POINTS - 1);
    b = (double)(ibest < EDGE_SCAN_POINTS - 1 ? ibest + 1 : EDGE_SCAN_POINTS - 1) /
        (EDGE_SCAN_POINTS - 1);
    c1 = b - ratio * (b - a);
    c2 = a + ratio * (b - a);
    f1 = edge_d2(s, view, side, c1, u, v);
    f2 = edge_d2(s, view, side, c2, u, v);
    while (b - a > EDGE_T_TOL) {
        if (f1 <= f2) {
            b = c2;
            c2 = c1;
            f2 = f1;
            c1 = b - ratio * (b - a);
            f1 = edge_d2(s, view, side, c1, u, v);
        } else {
            a = c1;
            c1 = c2;
            f1 = f2;
            c2 = a + ratio * (b - a);
            f2 = edge_d2(s, view, side, c2, u, v);
        }
    }
    t = 0.5 * (a + b);
    d2 = edge_d2(s, view, side, t, u, v);
    /* The ends themselves (the bracket never reaches them exactly). */
    if (ibest == 0 && edge_d2(s, view, side, 0.0, u, v) <= d2) {
        t = 0.0;
        d2 = edge_d2(s, view, side, 0.0, u, v);
    }
    if (ibest == EDGE_SCAN_POINTS - 1 && edge_d2(s, view, side, 1.0, u, v) <= d2) {
        t = 1.0;
        d2 = edge_d2(s, view, side, 1.0, u, v);
    }
    *dist = sqrt(d2);
    if (t_nearest)
        *t_nearest = t;
    /* Sign from the side's half-plane on the rectangle's plane. */
    if (render_geom_init(&g, s, view) == RENDER_OK && render_plane_point(&X, &Y, &g, u, v) == 0) {
        static const double nx[4] = {-1, 0, 1, 0}, ny[4] = {0, -1, 0, 1};
        double h = (side & 1) ? 0.5 * s->ab : 0.5 * s->bc;
        if (nx[side] * X + ny[side] * Y - h < 0.0)
            *dist = -*dist;
    }
    return RENDER_OK;
}

int render_rectangle_in_view(const scene_t *s, int view, double margin)
{
    int side, i;
    for (side = 0; side < 4; side++)
        for (i = 0; i < IN_VIEW_POINTS; i++) {
            double u, v;
            if (render_edge_point(&u, &v, s, view, side, (double)i / IN_VIEW_POINTS) != RENDER_OK)
                return 0;
            if (u < -0.5 + margin || v < -0.5 + margin || u > s->width - 0.5 - margin ||
                v > s->height - 0.5 - margin)
                return 0;
        }
    return 1;
}

/* ---- the frame ------------------------------------------------------------------- */

/* The splitmix64 finaliser as a hash (Steele, Lea, Flood 2014). */
static uint64_t mix64(uint64_t z)
{
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* One stream per (seed, view, purpose), so changing the noise does not move
 * the clutter and views render independently. The state is hashed: seeds
 * that differ by multiples of splitmix's increment would otherwise give
 * the same sequence shifted. */
static void stream_seed(scene_rng_t *r, uint64_t seed, int view, int purpose)
{
    scene_rng_seed(r, mix64(seed ^ mix64(0x5EED0000ull + 4u * (uint64_t)view + (uint64_t)purpose)));
}

static int build_regions(region_t reg[3], const scene_t *s, const render_params_t *p,
                         double *surface)
{
    double hx = 0.5 * s->bc, hy = 0.5 * s->ab, rc = p->corner_radius;
    double b = border_of(p, s), m = margin_of(p, s), edge_out = p->level - p->contrast;
    switch (p->target) {
    case RENDER_TARGET_SCREEN:
        reg[0] = (region_t){hx + b, hy + b, rc > 0.0 ? rc + b : 0.0, edge_out};
        reg[1] = (region_t){hx, hy, rc, p->level};
        *surface = p->background_level;
        return 2;
    case RENDER_TARGET_FRAME:
        reg[0] = (region_t){hx + b + m, hy + b + m, 0.0, p->level};
        reg[1] = (region_t){hx + b, hy + b, 0.0, edge_out};
        reg[2] = (region_t){hx, hy, rc, p->level};
        *surface = p->background_level;
        return 3;
    default:
        reg[0] = (region_t){hx, hy, rc, p->level};
        *surface = edge_out;
        return 1;
    }
}

/* One octave of value noise in [-1, 1]: a lattice of uniform values
 * every `cell` px, blended with smoothstep weights (C1). */
static int value_noise(double *acc, int w, int h, double amp, double cell, scene_rng_t *rng)
{
    int gw = (int)(w / cell) + 2, gh = (int)(h / cell) + 2, x, y, i;
    double *lat = malloc((size_t)gw * (size_t)gh * sizeof(*lat));
    if (!lat)
        return -1;
    for (i = 0; i < gw * gh; i++)
        lat[i] = 2.0 * scene_rng_uniform(rng) - 1.0;
    for (y = 0; y < h; y++) {
        double fy = y / cell, ty;
        int iy = (int)fy;
        const double *l0 = lat + (size_t)iy * gw, *l1 = l0 + gw;
        ty = fy - iy;
        ty = ty * ty * (3.0 - 2.0 * ty);
        for (x = 0; x < w; x++) {
            double fx = x / cell, tx, a, b;
            int ix = (int)fx;
            tx = fx - ix;
            tx = tx * tx * (3.0 - 2.0 * tx);
            a = l0[ix] + tx * (l0[ix + 1] - l0[ix]);
            b = l1[ix] + tx * (l1[ix + 1] - l1[ix]);
            acc[(size_t)y * w + x] += amp * (a + ty * (b - a));
        }
    }
    free(lat);
    return 0;
}

/* A surface texture: three octaves of value noise (cells of scale,
 * scale / 2, scale / 4 px, weights 4:2:1 summing to 1), so no lattice shows
 * and the values stay within level +- amp. */
static int texture(double *bg, int w, int h, double level, double amp, double cell,
                   scene_rng_t *rng)
{
    size_t i;
    for (i = 0; i < (size_t)w * (size_t)h; i++)
        bg[i] = level;
    if (value_noise(bg, w, h, amp * 4.0 / 7.0, cell, rng) != 0 ||
        value_noise(bg, w, h, amp * 2.0 / 7.0, fmax(cell / 2.0, 2.0), rng) != 0 ||
        value_noise(bg, w, h, amp * 1.0 / 7.0, fmax(cell / 4.0, 2.0), rng) != 0)
        return -1;
    return 0;
}

/* The target's bounding box in the distorted image: the outermost
 * region's outline, 64 points a side. Returns -1 when part of it cannot be
 * projected (then no clutter is placed). */
static int target_bbox(double box[4], const scene_t *s, int view, const region_t *outer)
{
    static const double cx[4] = {-1, -1, 1, 1}, cy[4] = {1, -1, -1, 1};
    scene_t e;
    int side, i;
    exact_scene(&e, s);
    box[0] = box[1] = HUGE_VAL;
    box[2] = box[3] = -HUGE_VAL;
    for (side = 0; side < 4; side++)
        for (i = 0; i < 64; i++) {
            double t = i / 64.0, p[3], ud, vd, u, v;
            int n = (side + 1) & 3;
            p[0] = outer->hx * (cx[side] + t * (cx[n] - cx[side]));
            p[1] = outer->hy * (cy[side] + t * (cy[n] - cy[side]));
            p[2] = 0.0;
            if (scene_project(&ud, &vd, &u, &v, &e, view, p) != RECTCAL_OK)
                return -1;
            box[0] = fmin(box[0], ud);
            box[1] = fmin(box[1], vd);
            box[2] = fmax(box[2], ud);
            box[3] = fmax(box[3], vd);
        }
    return 0;
}

/* Shapes around the target: discs, tilted boxes and bars at random
 * places outside its bounding box, with about the target's contrast, so a
 * detector meets distractors. Coverage from the signed distance to the
 * shape (clamped 0.5 - d), which is good enough for distractors. */
static void clutter(double *bg, const scene_t *s, int view, const render_params_t *p,
                    const region_t *outer, double surface, scene_rng_t *rng)
{
    int w = s->width, h = s->height, k, tries;
    double box[4], size = fmin(w, h) / 5.0, amp = fabs(p->contrast);
    if (target_bbox(box, s, view, outer) != 0)
        return;
    box[0] -= CLUTTER_CLEARANCE_PX;
    box[1] -= CLUTTER_CLEARANCE_PX;
    box[2] += CLUTTER_CLEARANCE_PX;
    box[3] += CLUTTER_CLEARANCE_PX;
    for (k = 0; k < p->clutter; k++)
        for (tries = 0; tries < CLUTTER_TRIES_PER_SHAPE; tries++) {
            int type = (int)(3.0 * scene_rng_uniform(rng));
            double cx = scene_rng_uniform(rng) * w, cy = scene_rng_uniform(rng) * h;
            double a = 3.0 + scene_rng_uniform(rng) * size / 2.0;
            double b = type == 2 ? 1.0 + 1.5 * scene_rng_uniform(rng)
                                 : 3.0 + scene_rng_uniform(rng) * size / 2.0;
            double th = PI * scene_rng_uniform(rng), c = cos(th), sn = sin(th);
            double sign = scene_rng_uniform(rng) < 0.5 ? -1.0 : 1.0;
            double level = surface + sign * amp * (0.4 + 0.6 * scene_rng_uniform(rng));
            double reach;
            int x0, x1, y0, y1, x, y;
            if (type == 2)
                a *= 2.0; /* bars: long and thin */
            reach = type == 0 ? a : sqrt(a * a + b * b);
            if (cx + reach > box[0] && cx - reach < box[2] && cy + reach > box[1] &&
                cy - reach < box[3])
                continue;
            level = fmin(255.0, fmax(0.0, level));
            x0 = (int)fmax(0.0, floor(cx - reach - 1));
            x1 = (int)fmin(w - 1.0, ceil(cx + reach + 1));
            y0 = (int)fmax(0.0, floor(cy - reach - 1));
            y1 = (int)fmin(h - 1.0, ceil(cy + reach + 1));
            for (y = y0; y <= y1; y++)
                for (x = x0; x <= x1; x++) {
                    double dx = x - cx, dy = y - cy, sd, cov;
                    if (type == 0) {
                        sd = sqrt(dx * dx + dy * dy) - a;
                    } else {
                        double lx = fabs(c * dx + sn * dy) - a, ly = fabs(-sn * dx + c * dy) - b;
                        double ox = fmax(lx, 0.0), oy = fmax(ly, 0.0);
                        sd = sqrt(ox * ox + oy * oy) + fmin(fmax(lx, ly), 0.0);
                    }
                    cov = fmin(1.0, fmax(0.0, 0.5 - sd));
                    bg[(size_t)y * w + x] += cov * (level - bg[(size_t)y * w + x]);
                }
            break;
        }
}

/* Separable Gaussian, radius ceil(4 sigma), borders replicated. */
static int blur(double *img, int w, int h, double sigma)
{
    int r = (int)ceil(4.0 * sigma), n = w > h ? w : h, x, y, k;
    double *kern = malloc((size_t)(2 * r + 1) * sizeof(*kern));
    double *line = malloc((size_t)n * sizeof(*line));
    double sum = 0.0;
    if (!kern || !line) {
        free(kern);
        free(line);
        return -1;
    }
    for (k = -r; k <= r; k++)
        sum += kern[k + r] = exp(-0.5 * k * k / (sigma * sigma));
    for (k = 0; k <= 2 * r; k++)
        kern[k] /= sum;
    for (y = 0; y < h; y++) {
        double *row = img + (size_t)y * w;
        memcpy(line, row, (size_t)w * sizeof(*line));
        for (x = 0; x < w; x++) {
            double acc = 0.0;
            for (k = -r; k <= r; k++) {
                int xx = x + k < 0 ? 0 : x + k >= w ? w - 1 : x + k;
                acc += kern[k + r] * line[xx];
            }
            row[x] = acc;
        }
    }
    for (x = 0; x < w; x++) {
        for (y = 0; y < h; y++)
            line[y] = img[(size_t)y * w + x];
        for (y = 0; y < h; y++) {
            double acc = 0.0;
            for (k = -r; k <= r; k++) {
                int yy = y + k < 0 ? 0 : y + k >= h ? h - 1 : y + k;
                acc += kern[k + r] * line[yy];
            }
            img[(size_t)y * w + x] = acc;
        }
    }
    free(kern);
    free(line);
    return 0;
}

/* v = bg + sum_k c_k (L_k - L_{k-1}) over the nested regions, L_0 = bg. */
static void shade_pixel(double *o, const render_geom_t *g, const region_t *reg, int nreg, int x,
                        int y, const render_params_t *p)
{
    pixel_geom_t pg;
    double prev = *o, v = *o;
    int k;
    pixel_geom(&pg, g, x, y);
    if (!pg.ok) {
        /* A pixel that sees no plane at its centre may still see some at
         * its corners (the horizon, the domain's rim): then it is sampled. */
        double X, Y;
        int any = render_plane_point(&X, &Y, g, x - 0.5, y - 0.5) == 0 ||
                  render_plane_point(&X, &Y, g, x + 0.5, y + 0.5) == 0 ||
                  render_plane_point(&X, &Y, g, x + 0.5, y - 0.5) == 0 ||
                  render_plane_point(&X, &Y, g, x - 0.5, y + 0.5) == 0;
        if (!any)
            return;
    }
    for (k = 0; k < nreg; k++) {
        double c = region_coverage(g, &pg, &reg[k], x, y, p->supersampling, p->corner_samples);
        if (c == 0.0)
            break; /* nested: the inner ones are empty too */
        v += c * (reg[k].level - prev);
        prev = reg[k].level;
    }
    *o = v;
}

/* The value of a pixel of a classified tile: the first n regions cover it
 * fully, the rest not at all. */
static double tile_value(double bg, const region_t *reg, int nreg, int n)
{
    int k;
    double v = bg, prev = bg;
    for (k = 0; k < n && k < nreg; k++) {
        v += reg[k].level - prev;
        prev = reg[k].level;
    }
    return v;
}

/*
 * Whether the tile of pixels x0..x1, y0..y1 lies wholly inside the first
 * n regions and wholly outside the rest (returns 1, n in *inside), from
 * the plane point at its centre and the secant Jacobian across it. The
 * margin is 1.5 times the tile's half-diagonal plus a pixel, and tiles
 * where the Jacobian varies by more than 25% across (strong distortion,
 * the horizon) or where any corner sees no plane are left to the pixels:
 * a pixel of a classified tile gets exactly what shade_pixel would give.
 */
static int classify_tile(int *inside, const render_geom_t *g, const region_t *reg, int nreg,
                         int x0, int y0, int x1, int y1)
{
    static const double nx[4] = {-1, 0, 1, 0}, ny[4] = {0, -1, 0, 1};
    double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
    double ax = 0.5 * (x1 - x0) + 0.5, ay = 0.5 * (y1 - y0) + 0.5; /* half-extents, px */
    double P[4][2], C[2], jx[2], jy[2], tx[2], bx[2], margin;
    int i, k, n = 0;
    const double cu[4] = {cx - ax, cx + ax, cx - ax, cx + ax};
    const double cv[4] = {cy - ay, cy - ay, cy + ay, cy + ay};
    if (render_plane_point(&C[0], &C[1], g, cx, cy) != 0)
        return 0;
    for (i = 0; i < 4; i++)
        if (render_plane_point(&P[i][0], &P[i][1], g, cu[i], cv[i]) != 0)
            return 0;
    for (i = 0; i < 2; i++) {
        tx[i] = (P[1][i] - P[0][i]) / (2.0 * ax); /* along the top edge */
        bx[i] = (P[3][i] - P[2][i]) / (2.0 * ax); /* along the bottom edge */
        jx[i] = 0.5 * (tx[i] + bx[i]);
        jy[i] = 0.5 * ((P[2][i] - P[0][i]) + (P[3][i] - P[1][i])) / (2.0 * ay);
    }
    if (hypot(tx[0] - bx[0], tx[1] - bx[1]) > 0.25 * hypot(jx[0], jx[1]))
        return 0;
    margin = 1.5 * hypot(ax, ay) + 1.0;
    for (k = 0; k < nreg; k++) {
        const region_t *r = &reg[k];
        int in = 1, j;
        for (j = 0; j < 4; j++) {
            double hh = (j & 1) ? r->hy : r->hx;
            double s = nx[j] * C[0] + ny[j] * C[1] - hh;
            double gx = nx[j] * jx[0] + ny[j] * jx[1], gy = nx[j] * jy[0] + ny[j] * jy[1];
            double gn = sqrt(gx * gx + gy * gy), d;
            if (!(gn > 0.0) || !isfinite(gn))
                return 0;
            d = s / gn;
            if (d > margin) {
                *inside = n; /* out of this region, so of every inner one */
                return 1;
            }
            if (d > -margin)
                in = 0;
        }
        if (!in)
            return 0;
        if (r->rc > 0.0) {
            double ex = 1.5 * (fabs(jx[0]) * ax + fabs(jy[0]) * ay);
            double ey = 1.5 * (fabs(jx[1]) * ax + fabs(jy[1]) * ay);
            if (fabs(C[0]) + ex > r->hx - r->rc && fabs(C[1]) + ey > r->hy - r->rc)
                return 0;
        }
        n++;
    }
    *inside = n;
    return 1;
}

render_status_t render_view_linear(double *out, const scene_t *s, int view,
                                   const render_params_t *p, char *err, size_t err_size)
{
    render_geom_t g;
    region_t reg[3];
    scene_rng_t rng;
    double surface, uv[8];
    int nreg, w, h, x, y;
    uint64_t seed;

    if (!out || !s || !p)
        return fail(RENDER_ERR_SETTINGS, err, err_size, "null argument");
    if (view < 0 || view >= s->n_views)
        return fail(RENDER_ERR_SCENE, err, err_size, "view %d: the scene has %d views", view + 1,
                    s->n_views);
    w = s->width;
    h = s->height;
    if (w <= 0 || h <= 0 || (long)w * h > IMAGE_MAX_PIXELS || w > IMAGE_MAX_SIDE ||
        h > IMAGE_MAX_SIDE)
        return fail(RENDER_ERR_SCENE, err, err_size, "a %dx%d image cannot be rendered", w, h);
    if (render_geom_init(&g, s, view) != RENDER_OK)
        return fail(RENDER_ERR_SCENE, err, err_size,
                    "view %d: the rectangle's plane is seen edge-on", view + 1);
    if (render_true_vertices(uv, s, view) != RENDER_OK)
        return fail(RENDER_ERR_SCENE, err, err_size,
                    "view %d: a vertex is behind the camera or outside the distortion's "
                    "domain; move the rectangle or lower k",
                    view + 1);
    seed = p->has_seed ? p->seed : s->seed;
    nreg = build_regions(reg, s, p, &surface);

    /* The surface: flat, a left-to-right ramp, or value-noise texture; then clutter. */
    if (p->background == RENDER_BACKGROUND_TEXTURE) {
        stream_seed(&rng, seed, view, 1);
        if (texture(out, w, h, surface, p->background_amplitude, p->background_scale_px, &rng))
            return fail(RENDER_ERR_MEMORY, err, err_size, "no memory for the texture");
    } else {
        for (y = 0; y < h; y++)
            for (x = 0; x < w; x++)
                out[(size_t)y * w + x] =
                    p->background == RENDER_BACKGROUND_GRADIENT
                        ? surface + p->background_amplitude * (2.0 * x / (w > 1 ? w - 1 : 1) - 1.0)
                        : surface;
    }
    if (p->clutter > 0) {
        stream_seed(&rng, seed, view, 2);
        clutter(out, s, view, p, &reg[0], surface, &rng);
    }

    /* The target, tile by tile: whole tiles in or out of every region are
     * filled at once, the others shaded pixel by pixel. */
    for (y = 0; y < h; y += TILE)
        for (x = 0; x < w; x += TILE) {
            int x1 = x + TILE < w ? x + TILE : w, y1 = y + TILE < h ? y + TILE : h, xx, yy;
            int add;
            if (classify_tile(&add, &g, reg, nreg, x, y, x1 - 1, y1 - 1)) {
                for (yy = y; yy < y1; yy++)
                    for (xx = x; xx < x1; xx++)
                        out[(size_t)yy * w + xx] =
                            tile_value(out[(size_t)yy * w + xx], reg, nreg, add);
                continue;
            }
            for (yy = y; yy < y1; yy++)
                for (xx = x; xx < x1; xx++)
                    shade_pixel(&out[(size_t)yy * w + xx], &g, reg, nreg, xx, yy, p);
        }

    if (p->vignetting > 0.0) {
        double r2c = 0.0;
        double cu[2] = {-0.5, w - 0.5}, cv[2] = {-0.5, h - 0.5};
        int i, j;
        for (i = 0; i < 2; i++)
            for (j = 0; j < 2; j++) {
                double du = cu[i] - s->cam.u0, dv = cv[j] - s->cam.v0;
                r2c = fmax(r2c, du * du + dv * dv);
            }
        for (y = 0; y < h; y++)
            for (x = 0; x < w; x++) {
                double du = x - s->cam.u0, dv = y - s->cam.v0;
                out[(size_t)y * w + x] *= 1.0 - p->vignetting * (du * du + dv * dv) / r2c;
            }
    }
    if (p->blur_px > 0.0 && blur(out, w, h, p->blur_px) != 0)
        return fail(RENDER_ERR_MEMORY, err, err_size, "no memory for the blur");
    return RENDER_OK;
}

render_status_t render_view(image_t *gray, const scene_t *s, int view, const render_params_t *p,
                            char *err, size_t err_size)
{
    double *lin;
    render_status_t st;
    scene_rng_t rng;
    size_t i, n;
    if (!gray || !s || !p)
        return fail(RENDER_ERR_SETTINGS, err, err_size, "null argument");
    memset(gray, 0, sizeof(*gray));
    if (s->width <= 0 || s->height <= 0 || (long)s->width * s->height > IMAGE_MAX_PIXELS)
        return fail(RENDER_ERR_SCENE, err, err_size, "a %dx%d image cannot be rendered",
                    s->width, s->height);
    n = (size_t)s->width * (size_t)s->height;
    lin = malloc(n * sizeof(*lin));
    if (!lin)
        return fail(RENDER_ERR_MEMORY, err, err_size, "no memory for a %dx%d frame", s->width,
                    s->height);
    st = render_view_linear(lin, s, view, p, err, err_size);
    if (st == RENDER_OK && image_alloc(gray, s->width, s->height, 1) != IMAGE_OK)
        st = fail(RENDER_ERR_MEMORY, err, err_size, "no memory for a %dx%d frame", s->width,
                  s->height);
    if (st != RENDER_OK) {
        free(lin);
        return st;
    }
    stream_seed(&rng, p->has_seed ? p->seed : s->seed, view, 0);
    for (i = 0; i < n; i++) {
        double v = lin[i];
        if (p->noise > 0.0)
            v += p->noise * scene_rng_gauss(&rng);
        v = floor(v + 0.5);
        gray->data[i] = (uint8_t)(v < 0.0 ? 0.0 : v > 255.0 ? 255.0 : v);
    }
    free(lin);
    if (p->format == IMAGE_FORMAT_JPEG) {
        uint8_t *bytes = NULL;
        size_t len = 0;
        image_t back;
        char ierr[256];
        if (image_encode(&bytes, &len, IMAGE_FORMAT_JPEG, gray, p->jpeg_quality, ierr,
                         sizeof(ierr)) != IMAGE_OK ||
            image_decode(&back, bytes, len, "frame", ierr, sizeof(ierr)) != IMAGE_OK) {
            free(bytes);
            image_free(gray);
            return fail(RENDER_ERR_MEMORY, err, err_size, "JPEG round trip: %s", ierr);
        }
        free(bytes);
        image_free(gray);
        *gray = back;
    }
    return RENDER_OK;
}

/* ---- the truth file --------------------------------------------------------------- */

typedef struct {
    const scene_t *s;
    const render_params_t *p;
    const char (*names)[OBS_NAME_MAX];
    const char *const *files;
} truth_ctx_t;

static void write_points(json_writer_t *w, const char *key, const double *uv, int n)
{
    int i;
    json_key(w, key);
    json_begin_array(w);
    for (i = 0; i < n; i++) {
        json_begin_array(w);
        json_double(w, uv[2 * i]);
        json_double(w, uv[2 * i + 1]);
        json_end_array(w);
    }
    json_end_array(w);
}

static int truth_writer(FILE *out, void *vctx)
{
    const truth_ctx_t *c = vctx;
    const scene_t *s = c->s;
    json_writer_t w;
    int i, j;
    json_init(&w, out, 1);
    json_begin_object(&w);
    scene_json_write_members(&w, s, c->names);
    json_key(&w, "render");
    json_begin_object(&w);
    render_params_write_json(&w, c->p, s);
    json_end_object(&w);
    json_key(&w, "truth");
    json_begin_object(&w);
    json_kv_str(&w, "format", "rectcal-truth 1");
    json_kv_num(&w, "aspect", s->ab / s->bc);
    json_key(&w, "views");
    json_begin_array(&w);
    for (i = 0; i < s->n_views; i++) {
        double uv[8], ideal[8], R[9], A[3], Rrect[9], Trect[3];
        /* Rectangle frame (METHOD.md §8): origin A, x along A->B, y along
         * A->D, lengths in |AB|. In scene.h's world frame A->B is -y and
         * A->D is +x, so R_cam_rect = R [e_x e_y e_z] with e_x = (0,-1,0),
         * e_y = (1,0,0), e_z = (0,0,1); T_cam_rect = (R A + T) / |AB|. */
        json_begin_object(&w);
        if (c->names)
            json_kv_str(&w, "name", c->names[i]);
        if (c->files && c->files[i])
            json_kv_str(&w, "file", c->files[i]);
        if (render_true_vertices(uv, s, i) == RENDER_OK)
            write_points(&w, "vertices", uv, 4);
        for (j = 0; j < 4; j++) {
            double p[3], ud, vd;
            scene_t e;
            exact_scene(&e, s);
            scene_vertex(p, s, j);
            if (scene_project(&ud, &vd, &ideal[2 * j], &ideal[2 * j + 1], &e, i, p) != RECTCAL_OK)
                break;
        }
        if (j == 4)
            write_points(&w, "vertices_ideal", ideal, 4);
        scene_rotation(R, s, i);
        json_kv_nums(&w, "R_cam_world", R, 9);
        json_kv_nums(&w, "T_cam_world", s->T[i], 3);
        scene_vertex(A, s, 0);
        for (j = 0; j < 3; j++) {
            Rrect[3 * j + 0] = -R[3 * j + 1];
            Rrect[3 * j + 1] = R[3 * j + 0];
            Rrect[3 * j + 2] = R[3 * j + 2];
            Trect[j] = (R[3 * j] * A[0] + R[3 * j + 1] * A[1] + R[3 * j + 2] * A[2] + s->T[i][j]) /
                       s->ab;
        }
        json_key(&w, "pose");
        json_begin_object(&w);
        json_kv_nums(&w, "R_cam_rect", Rrect, 9);
        json_kv_nums(&w, "T_cam_rect", Trect, 3);
        json_end_object(&w);
        json_kv_bool(&w, "in_view", render_rectangle_in_view(s, i, 0.0));
        json_end_object(&w);
    }
    json_end_array(&w);
    json_end_object(&w);
    json_end_object(&w);
    json_end_line(&w);
    return atomic_stream_error(out); /* the failed write's errno (ENOSPC ...) */
}

render_status_t render_write_truth(const char *path, const scene_t *s, const render_params_t *p,
                                   const char (*names)[OBS_NAME_MAX], const char *const *files,
                                   char *err, size_t err_size)
{
    truth_ctx_t c;
    atomic_step_t step = ATOMIC_STEP_NONE;
    int rc;
    c.s = s;
    c.p = p;
    c.names = names;
    c.files = files;
    rc = atomic_write_file(path, truth_writer, &c, &step);
    if (rc != 0)
        return fail(RENDER_ERR_WRITE, err, err_size, "%s: %s: %s%s%s", path,
                    atomic_step_name(step), strerror(-rc), *atomic_hint(rc) ? "; " : "",
                    atomic_hint(rc));
    return RENDER_OK;
}
