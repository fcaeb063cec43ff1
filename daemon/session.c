/*
 * session.c: view gating and the calibration it leads to (see session.h).
 */
#include "session.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "detect_io.h"

#define DEG (180.0 / 3.14159265358979323846)
#define SES_NAME_MAX 64

#define VERDICT_NAME_(e, name, logged) name,
static const char *const verdict_names[] = {SES_VERDICT_LIST(VERDICT_NAME_)};
#undef VERDICT_NAME_
#define VERDICT_LOGGED_(e, name, logged) logged,
static const int verdict_logged[] = {SES_VERDICT_LIST(VERDICT_LOGGED_)};
#undef VERDICT_LOGGED_

const char *ses_verdict_name(ses_verdict_code_t v)
{
    return (int)v >= 0 && v < SES_VERDICT_COUNT ? verdict_names[v] : "unknown";
}

const char *ses_state_name(ses_state_t s)
{
    static const char *const names[] = {"collecting", "done", "failed", "stopped"};
    return (int)s >= 0 && s <= SES_STOPPED ? names[s] : "unknown";
}

struct ses {
    ses_params_t p;
    int width, height;
    double focal_px; /* for the tilt test */
    ses_state_t state;

    /* engines, in memory allocated at create */
    void *det_mem, *calib_mem;
    rectcal_detector_t *det;
    rectcal_calib_t *calib;

    /* accepted views: points of view i, side k at pts + (i*4 + k) * cap * 2 */
    int cap; /* points per side per view */
    double *pts;
    rectcal_view_t views[RECTCAL_MAX_VIEWS];
    double normals[RECTCAL_MAX_VIEWS][3];
    char names[RECTCAL_MAX_VIEWS][SES_NAME_MAX];
    int n_views;

    /* stillness: the previous frame's quad and the run of still frames */
    int have_prev;
    double prev[4][2];
    int still;
    int judged;                      /* the current still run's view has been judged */
    ses_verdict_code_t judged_code;  /* and what it got */
    int size_warned;                 /* wrong-size frames reported in this run */

    rectcal_result_t result;
};

void ses_params_from_cfg(ses_params_t *p, const cfg_t *c)
{
    memset(p, 0, sizeof(*p));
    p->views = c->views;
    p->max_views = c->max_views;
    p->target_sigma_f = c->target_sigma_f;
    p->min_tilt_deg = c->min_tilt_deg;
    p->min_side_tilt_deg = c->min_side_tilt_deg;
    p->min_novelty_deg = c->min_novelty_deg;
    p->max_blur_px = c->max_blur_px;
    p->stable_frames = c->stable_frames;
    p->stable_px = c->stable_px;
    p->focal_guess_px = c->focal_guess_px;
    if (c->source == CFG_SOURCE_REPLAY) /* (a longer name the replay backend refuses) */
        snprintf(p->recording, sizeof(p->recording), "%.*s", (int)sizeof(p->recording) - 1,
                 c->replay);

    p->detect = rectcal_detect_params_default();
    p->detect.polarity = (rectcal_polarity_t)c->polarity;
    p->detect.min_area_frac = c->min_area;
    p->detect.points_per_side = c->points_per_side;
    /* The detector refuses frames blurrier than its own limit before we see
     * them; keep it no stricter than ours so the session can say "blurred"
     * about a still view. */
    if (p->detect.max_blur_px < c->max_blur_px)
        p->detect.max_blur_px = c->max_blur_px;

    p->calib = rectcal_calib_params_default();
    p->calib.method = (rectcal_method_t)c->method;
    p->calib.pixel_ratio_known = c->pixel_ratio != 0;
    p->calib.pixel_ratio = c->pixel_ratio != 0 ? c->pixel_ratio : 1;
    p->calib.n_radial = c->distortion;
    p->calib.aspect = c->aspect;
    p->calib.force = c->force;
    p->calib.drop_view_ratio = c->drop_view_ratio;
    p->calib.jackknife_min_views = c->jackknife_min_views;
}

/* ---- geometry ----------------------------------------------------------- */

static void cross3(double out[3], const double a[3], const double b[3])
{
    double x = a[1] * b[2] - a[2] * b[1];
    double y = a[2] * b[0] - a[0] * b[2];
    double z = a[0] * b[1] - a[1] * b[0];
    out[0] = x, out[1] = y, out[2] = z;
}

static double norm3(const double a[3]) { return sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

/* Scales a to unit length; -1 when it is (numerically) zero. */
static int unit3(double a[3], double scale)
{
    double n = norm3(a);
    if (!(n > 1e-12 * scale))
        return -1;
    a[0] /= n, a[1] /= n, a[2] /= n;
    return 0;
}

/* Vanishing point of the lines p0p1 and p2p3 (homogeneous, normalised
 * coordinates), as a unit vector: the lines' common direction in space. */
static int vanishing(double out[3], const double p0[3], const double p1[3], const double p2[3],
                     const double p3[3])
{
    double l1[3], l2[3];
    cross3(l1, p0, p1);
    cross3(l2, p2, p3);
    /* Each line's coefficients are about as large as its points' spread;
     * normalise so the test below is scale-free. */
    if (unit3(l1, 1) || unit3(l2, 1))
        return -1;
    cross3(out, l1, l2);
    return unit3(out, 1e-3); /* the lines coincide: no single point */
}

int ses_quad_geometry(ses_geometry_t *g, const double *quad, int width, int height, double f)
{
    double p[4][3], F[3], S[3], n[3];
    double u0 = (width - 1) / 2.0, v0 = (height - 1) / 2.0;
    int i;
    if (!(f > 0))
        return -1;
    for (i = 0; i < 4; i++) {
        p[i][0] = (quad[2 * i] - u0) / f;
        p[i][1] = (quad[2 * i + 1] - v0) / f;
        p[i][2] = 1;
    }
    /* F: AB and DC; S: AD and BC (METHOD.md §1) */
    if (vanishing(F, p[0], p[1], p[3], p[2]) || vanishing(S, p[0], p[3], p[1], p[2]))
        return -1;
    cross3(n, F, S);
    if (unit3(n, 1e-3)) /* F and S coincide: three vertices in a line */
        return -1;
    if (n[2] < 0)
        n[0] = -n[0], n[1] = -n[1], n[2] = -n[2];
    g->tilt_deg = acos(fmin(1.0, n[2])) * DEG;
    g->side_tilt_deg[0] = asin(fmin(1.0, fabs(F[2]))) * DEG;
    g->side_tilt_deg[1] = asin(fmin(1.0, fabs(S[2]))) * DEG;
    memcpy(g->normal, n, sizeof(n));
    return 0;
}

/* ---- lifetime ----------------------------------------------------------- */

static int params_valid(const ses_params_t *p, char *err, size_t err_size)
{
    const char *why = NULL;
    if (p->views < 2 || p->views > RECTCAL_MAX_VIEWS)
        why = "views must be 2 to RECTCAL_MAX_VIEWS";
    else if (p->max_views < p->views || p->max_views > RECTCAL_MAX_VIEWS)
        why = "max_views must be views to RECTCAL_MAX_VIEWS";
    else if (p->stable_frames < 1)
        why = "stable_frames must be 1 or more";
    else if (p->detect.points_per_side < 2 ||
             p->detect.points_per_side > RECTCAL_DETECT_MAX_POINTS_PER_SIDE)
        why = "points_per_side out of range";
    else if (!(p->target_sigma_f >= 0) || !(p->max_blur_px > 0) || !(p->stable_px > 0) ||
             !(p->focal_guess_px >= 0) || !(p->min_tilt_deg >= 0) ||
             !(p->min_side_tilt_deg >= 0) || !(p->min_novelty_deg >= 0))
        why = "a threshold is negative or not a number";
    else if (p->target_sigma_f > 0 && p->calib.method == RECTCAL_METHOD_PAPER)
        why = "target_sigma_f needs method = refined (the paper's method gives no sigma)";
    if (why)
        snprintf(err, err_size, "%s", why);
    return why ? -1 : 0;
}

/* Points kept per side: the detector aims at points_per_side "about";
 * room for twice that, and thinning past it (keep_view). */
static int side_capacity(const ses_params_t *p)
{
    int cap = 2 * p->detect.points_per_side;
    return cap < RECTCAL_DETECT_MAX_POINTS_PER_SIDE ? cap : RECTCAL_DETECT_MAX_POINTS_PER_SIDE;
}

ses_t *ses_create(const ses_params_t *p, int width, int height, char *err, size_t err_size)
{
    ses_t *s;
    size_t det_size, calib_size;

    if (params_valid(p, err, err_size) != 0)
        return NULL;
    if (width < 8 || height < 8) {
        snprintf(err, err_size, "frame size %dx%d is too small", width, height);
        return NULL;
    }
    det_size = rectcal_detector_size(width, height);
    calib_size = rectcal_calib_size(p->max_views, side_capacity(p));
    if (det_size == 0 || calib_size == 0) {
        snprintf(err, err_size, "the detector or the solver cannot be sized for %dx%d frames "
                 "and %d views of %d points per side", width, height, p->max_views,
                 side_capacity(p));
        return NULL;
    }
    s = calloc(1, sizeof(*s));
    if (!s) {
        snprintf(err, err_size, "out of memory");
        return NULL;
    }
    s->p = *p;
    s->width = width;
    s->height = height;
    s->focal_px = p->focal_guess_px > 0 ? p->focal_guess_px : 0.8 * width;
    s->cap = side_capacity(p);
    s->det_mem = malloc(det_size);
    s->calib_mem = malloc(calib_size);
    s->pts = malloc(sizeof(double) * 2 * 4 * (size_t)s->cap * (size_t)p->max_views);
    if (!s->det_mem || !s->calib_mem || !s->pts) {
        snprintf(err, err_size, "out of memory (%zu bytes for the detector, %zu for the solver)",
                 det_size, calib_size);
        goto destroy;
    }
    s->det = rectcal_detector_init(s->det_mem, det_size, width, height);
    s->calib = rectcal_calib_init(s->calib_mem, calib_size, p->max_views, s->cap);
    if (!s->det || !s->calib) {
        snprintf(err, err_size, "the detector or the solver refused its workspace");
        goto destroy;
    }
    ses_restart(s);
    return s;

destroy:
    ses_destroy(s);
    return NULL;
}

void ses_destroy(ses_t *s)
{
    if (!s)
        return;
    free(s->pts);
    free(s->calib_mem);
    free(s->det_mem);
    free(s);
}

void ses_restart(ses_t *s)
{
    s->state = SES_COLLECTING;
    s->n_views = 0;
    s->have_prev = 0;
    s->still = 0;
    s->judged = 0;
    s->size_warned = 0;
    memset(&s->result, 0, sizeof(s->result));
}

void ses_stop(ses_t *s) { s->state = SES_STOPPED; }
ses_state_t ses_state(const ses_t *s) { return s->state; }
int ses_n_views(const ses_t *s) { return s->n_views; }
int ses_width(const ses_t *s) { return s->width; }
int ses_height(const ses_t *s) { return s->height; }
const ses_params_t *ses_params(const ses_t *s) { return &s->p; }
const rectcal_view_t *ses_views(const ses_t *s) { return s->views; }
const char *ses_view_name(const ses_t *s, int i) { return s->names[i]; }
const rectcal_result_t *ses_result(const ses_t *s) { return &s->result; }

/* sigma(f)/f of a result with sigmas: from the calibration while it has
 * its numbers (a refusal of views that disagree keeps them), else (an
 * error keeps only the diagnostics) the library's rel_sigma, which is
 * the same ratio. Once the views' jackknife runs
 * (has_jackknife: from jackknife_min_views views, 5 unless configured)
 * the larger of the two sigmas: where the views disagree beyond their
 * noise the Jacobian's under-states it, and target_sigma_f is reached
 * only when both say so. */
static double rel_sigma_f(const rectcal_result_t *r)
{
    double sf;
    if (!r->has_sigma)
        return 0;
    if (!(r->cam.fx > 0))
        return r->rel_sigma[RECTCAL_PARAM_FX];
    sf = r->sigma.fx;
    if (r->has_jackknife && r->sigma_jackknife.fx > sf)
        sf = r->sigma_jackknife.fx;
    return sf / r->cam.fx;
}

int ses_advice(const ses_t *s, char *buf, size_t size, rectcal_advice_t *advice)
{
    const rectcal_result_t *r = &s->result;
    rectcal_advice_t a = RECTCAL_ADVICE_NONE;
    char head[96];
    double rel = rel_sigma_f(r);
    int known = r->method == RECTCAL_METHOD_REFINED && r->has_sigma &&
                (unsigned)r->weakest < (unsigned)RECTCAL_PARAM_COUNT;
    int short_of_target = r->status == RECTCAL_OK && s->state == SES_COLLECTING &&
                          s->p.target_sigma_f > 0 && known && rel > s->p.target_sigma_f;
    if (size)
        buf[0] = '\0';
    if (advice)
        *advice = RECTCAL_ADVICE_NONE;
    if (r->status != RECTCAL_ERR_UNDERDETERMINED && !short_of_target)
        return 0;
    if (!known) {
        snprintf(buf, size, "calibration underdetermined: the uncertainty of f is not known");
        return 1;
    }
    a = r->advice;
    if (short_of_target)
        snprintf(head, sizeof(head), "f uncertain by %.2g%%, target %.2g%%", 100.0 * rel,
                 100.0 * s->p.target_sigma_f);
    else
        snprintf(head, sizeof(head), "calibration underdetermined: f uncertain by %.2g%%",
                 100.0 * rel);
    if (a == RECTCAL_ADVICE_NONE)
        snprintf(buf, size, "%s (weakest: %s)", head, rectcal_param_name(r->weakest));
    else
        snprintf(buf, size, "%s (weakest: %s); %s", head, rectcal_param_name(r->weakest),
                 rectcal_advice_str(a));
    if (advice)
        *advice = a;
    return 1;
}

/* ---- judging ------------------------------------------------------------ */

static void verdict(ses_verdict_t *v, ses_verdict_code_t code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

static void verdict(ses_verdict_t *v, ses_verdict_code_t code, const char *fmt, ...)
{
    va_list ap;
    v->code = code;
    v->logged = verdict_logged[code];
    va_start(ap, fmt);
    vsnprintf(v->message, sizeof(v->message), fmt, ap);
    va_end(ap);
}

/* Copies the detection's points into view slot i, each side's evenly
 * thinned to the slot's capacity when the detector gave more (it aims at
 * points_per_side, "about"). -1 when a side has fewer than 2. */
static int keep_view(ses_t *s, int i, const rectcal_view_t *src, const char *name)
{
    int k, j;
    for (k = 0; k < 4; k++)
        if (src->n[k] < 2 || !src->pts[k])
            return -1;
    for (k = 0; k < 4; k++) {
        double *dst = s->pts + ((size_t)i * 4 + (size_t)k) * (size_t)s->cap * 2;
        int n = src->n[k] < s->cap ? src->n[k] : s->cap;
        for (j = 0; j < n; j++) {
            /* j-th of n evenly spaced indices from 0 to n_src - 1 */
            int from = n == src->n[k] ? j : (int)((long)j * (src->n[k] - 1) / (n - 1));
            dst[2 * j] = src->pts[k][2 * from];
            dst[2 * j + 1] = src->pts[k][2 * from + 1];
        }
        s->views[i].pts[k] = dst;
        s->views[i].n[k] = n;
    }
    snprintf(s->names[i], sizeof(s->names[i]), "%s", name ? name : "frame");
    return 0;
}

/* The names of the views the target test flags in the session's result:
 * "view0, view1 and view2" ("view" and the list of one). */
static void flagged_names(const ses_t *s, char *buf, size_t size)
{
    uint32_t m = s->result.inconsistent_views;
    int i, n = 0, total = 0, k = 0;
    for (i = 0; i < s->n_views; i++)
        total += (m >> i) & 1u;
    k = snprintf(buf, size, "%s", total == 1 ? "view " : "views ");
    for (i = 0; i < s->n_views && k >= 0 && (size_t)k < size; i++)
        if ((m >> i) & 1u) {
            n++;
            k += snprintf(buf + k, size - (size_t)k, "%s%s",
                          n == 1 ? "" : n == total ? " and " : ", ", s->names[i]);
        }
}

/* After a new view: solve when there are enough, and decide whether the
 * session is done. Appends the outcome to the verdict's message. */
static void solve_if_ready(ses_t *s, ses_verdict_t *v)
{
    const rectcal_result_t *r = &s->result;
    size_t len = strlen(v->message);
    char *tail = v->message + len;
    size_t room = sizeof(v->message) - len;
    char sigma[64], advice[SES_MESSAGE_MAX], names[SES_MESSAGE_MAX / 2];
    double rel;
    int bent;

    if (s->n_views < s->p.views)
        return;
    rectcal_calib_solve(s->calib, &s->result, s->views, s->n_views, s->width, s->height,
                        &s->p.calib);
    v->solved = 1;
    v->solve = r->status;
    bent = r->status == RECTCAL_OK && r->inconsistent_views != 0;
    if (bent && s->n_views < s->p.max_views) {
        /* more views: a view from elsewhere is told out from 5 views
         * (lib/views.c), and with more a bent target shows for what it is */
        flagged_names(s, names, sizeof(names));
        snprintf(tail, room,
                 "; the residuals of %s are systematic (target_not_flat): the target is not a "
                 "flat rectangle, or a view is of another one or through another camera or "
                 "zoom; collecting more, up to %d",
                 names, s->p.max_views);
        return;
    }
    if (r->status == RECTCAL_OK) {
        rel = rel_sigma_f(r);
        if (s->p.target_sigma_f <= 0 || (r->has_sigma && rel <= s->p.target_sigma_f)) {
            int i, k;
            s->state = SES_DONE;
            k = snprintf(tail, room, "; calibrated: f %.1f px, rms %.2f px", r->cam.fx, r->rms_px);
            if (bent && k >= 0 && (size_t)k < room) {
                flagged_names(s, names, sizeof(names));
                k += snprintf(tail + k, room - (size_t)k,
                              "; warning: the residuals of %s are still systematic with %d "
                              "views (target_not_flat): flatten the target or use a rigid one, "
                              "and check those views",
                              names, s->n_views);
            }
            /* a view the solver's leave-one-view-out check dropped (calib.h) */
            for (i = 0; i < s->n_views && k >= 0 && (size_t)k < room; i++)
                if ((r->dropped_views >> i) & 1u)
                    k += snprintf(tail + k, room - (size_t)k,
                                  "; view %s dropped: the other views' calibration misses it "
                                  "by %.2f px, %.1f times their noise",
                                  s->names[i], r->views[i].left_out_rms_px,
                                  r->views[i].left_out_ratio);
            return;
        }
        if (!r->has_sigma)
            snprintf(sigma, sizeof(sigma), "no uncertainty estimate");
        else
            snprintf(sigma, sizeof(sigma), "sigma of f %.3g%%", 100 * rel);
        if (s->n_views >= s->p.max_views) {
            s->state = SES_FAILED;
            s->result.status = RECTCAL_ERR_UNDERDETERMINED;
            snprintf(tail, room, "; %s, target %.3g%%, with %d views (max_views)", sigma,
                     100 * s->p.target_sigma_f, s->n_views);
            return;
        }
        if (ses_advice(s, advice, sizeof(advice), NULL))
            snprintf(tail, room, "; %s: collecting more", advice);
        else
            snprintf(tail, room, "; %s, target %.3g%%: collecting more", sigma,
                     100 * s->p.target_sigma_f);
        return;
    }
    if (s->n_views >= s->p.max_views) {
        s->state = SES_FAILED;
        if (ses_advice(s, advice, sizeof(advice), NULL))
            snprintf(tail, room, "; calibration failed with %d views (max_views): %s",
                     s->n_views, advice);
        else
            snprintf(tail, room, "; calibration failed with %d views (max_views): %s: %s",
                     s->n_views, rectcal_status_name(r->status), rectcal_status_str(r->status));
        return;
    }
    if (ses_advice(s, advice, sizeof(advice), NULL))
        snprintf(tail, room, "; %s: collecting more, up to %d", advice, s->p.max_views);
    else
        snprintf(tail, room, "; calibration not yet possible (%s): collecting more, up to %d",
                 rectcal_status_name(r->status), s->p.max_views);
}

/* Judges a view that has been still for stable_frames frames. */
static void judge(ses_t *s, ses_verdict_t *v, const rectcal_detection_t *det, const char *name)
{
    ses_geometry_t g;
    double novelty = 180;
    int i, nearest = -1;

    if (det->score.blur_px > s->p.max_blur_px) {
        verdict(v, SES_BLURRED, "view rejected: blurred (edge blur %.1f px > %.1f): focus, "
                "hold still or add light (%s)", det->score.blur_px, s->p.max_blur_px, name);
        return;
    }
    if (ses_quad_geometry(&g, &det->quad[0][0], s->width, s->height, s->focal_px) != 0) {
        verdict(v, SES_DEGENERATE, "view rejected: the quadrilateral is degenerate (%s)", name);
        return;
    }
    v->tilt_deg = g.tilt_deg;
    if (g.tilt_deg < s->p.min_tilt_deg) {
        verdict(v, SES_LOW_TILT, "view rejected: tilt %.0f deg < %.0f: tilt the rectangle "
                "more, about one of its diagonals (%s)", g.tilt_deg, s->p.min_tilt_deg, name);
        return;
    }
    for (i = 0; i < 2; i++)
        if (g.side_tilt_deg[i] < s->p.min_side_tilt_deg) {
            verdict(v, SES_SIDES_PARALLEL, "view rejected: tilt %.0f deg, but sides %s are "
                    "nearly parallel in the image (%.1f deg < %.1f): turn the rectangle so it "
                    "tilts about a diagonal, not about a side (%s)", g.tilt_deg,
                    i == 0 ? "AB and CD" : "BC and DA", g.side_tilt_deg[i],
                    s->p.min_side_tilt_deg, name);
            return;
        }
    for (i = 0; i < s->n_views; i++) {
        const double *n = s->normals[i];
        double c = fabs(n[0] * g.normal[0] + n[1] * g.normal[1] + n[2] * g.normal[2]);
        double a = acos(fmin(1.0, c)) * DEG;
        if (a < novelty)
            novelty = a, nearest = i;
    }
    if (nearest >= 0 && novelty < s->p.min_novelty_deg) {
        verdict(v, SES_NOT_NOVEL, "view rejected: tilt %.0f deg, but only %.1f deg from "
                "accepted view %d (< %.0f): turn the rectangle another way (%s)", g.tilt_deg,
                novelty, nearest + 1, s->p.min_novelty_deg, name);
        return;
    }
    if (keep_view(s, s->n_views, &det->view, name) != 0) {
        verdict(v, SES_DEGENERATE, "view rejected: a side has fewer than 2 edge points (%s)",
                name);
        return;
    }
    memcpy(s->normals[s->n_views], g.normal, sizeof(g.normal));
    v->view = s->n_views++;
    if (s->n_views <= s->p.views)
        verdict(v, SES_ACCEPTED, "view %d of %d accepted: tilt %.0f deg (blur %.1f px, %s)",
                s->n_views, s->p.views, g.tilt_deg, det->score.blur_px, name);
    else
        verdict(v, SES_ACCEPTED, "view %d (of up to %d) accepted: tilt %.0f deg (blur %.1f px, "
                "%s)", s->n_views, s->p.max_views, g.tilt_deg, det->score.blur_px, name);
    solve_if_ready(s, v);
}

void ses_offer(ses_t *s, ses_verdict_t *v, const rectcal_detection_t *det, int width, int height,
               const char *name)
{
    char fallback[32];
    memset(v, 0, sizeof(*v));
    v->view = -1;
    v->detect = det->status;
    if (!name) {
        snprintf(fallback, sizeof(fallback), "frame");
        name = fallback;
    }
    if (s->state != SES_COLLECTING) {
        verdict(v, SES_IDLE, "not collecting (%s)", ses_state_name(s->state));
        return;
    }
    if (width != s->width || height != s->height) {
        /* named ("0015a.pgm refused", "frame 1234 refused"): in a recording the
         * file to take out. A camera can be set to another size; a
         * recording's frames keep their files' sizes (width and height do
         * not change them), and the session has the size of its first
         * frame, so restarting would refuse the same files again. */
        if (s->p.recording[0])
            verdict(v, SES_WRONG_SIZE, "%s refused: %dx%d, but this calibration is for %dx%d "
                    "frames, the size of the recording's first frame; the recording %.200s mixes "
                    "frame sizes: take the %dx%d frames out of it (or replay them on their own "
                    "to calibrate that size), or record again at one size", name, width, height,
                    s->width, s->height, s->p.recording, width, height);
        else
            verdict(v, SES_WRONG_SIZE, "%s refused: %dx%d, but this calibration is for %dx%d "
                    "frames (restart rectcald, or set width and height, to calibrate another "
                    "size)", name, width, height, s->width, s->height);
        v->logged = !s->size_warned; /* once per run of wrong-size frames */
        s->size_warned = 1;
        s->have_prev = 0;
        return;
    }
    s->size_warned = 0;
    if (det->status != RECTCAL_OK) {
        s->have_prev = 0;
        s->still = 0;
        s->judged = 0;
        verdict(v, SES_NOT_FOUND, "%s: %s", rectcal_status_name(det->status),
                rectcal_status_str(det->status));
        return;
    }
    /* held still: no corner moved more than stable_px (over the labellings a
     * detector may pick for the same quad; the measure `rectcal calibrate`
     * uses for its --same-view) */
    if (s->have_prev &&
        detect_io_quad_distance(det->quad, (const double(*)[2])s->prev) <= s->p.stable_px) {
        s->still++;
    } else {
        s->still = 1;
        s->judged = 0;
    }
    memcpy(s->prev, det->quad, sizeof(s->prev));
    s->have_prev = 1;
    if (s->still < s->p.stable_frames) {
        verdict(v, SES_MOVING, "rectangle moving (%d of %d still frames)", s->still,
                s->p.stable_frames);
        return;
    }
    /* A judged view is judged again only while it was too blurred (an
     * autofocus may still be settling); the log hears of it only when the
     * verdict changes. */
    if (s->judged && s->judged_code != SES_BLURRED) {
        verdict(v, SES_HELD, "view already judged: %s", ses_verdict_name(s->judged_code));
        return;
    }
    judge(s, v, det, name);
    if (s->judged && s->judged_code == SES_BLURRED && v->code == SES_BLURRED)
        v->logged = 0;
    s->judged = 1;
    s->judged_code = v->code;
}

void ses_process(ses_t *s, ses_verdict_t *v, const rectcal_image_t *image, const char *name)
{
    rectcal_detection_t det;
    if (s->state != SES_COLLECTING) {
        memset(v, 0, sizeof(*v));
        v->view = -1;
        verdict(v, SES_IDLE, "not collecting (%s)", ses_state_name(s->state));
        return;
    }
    if (image->width != s->width || image->height != s->height) {
        memset(&det, 0, sizeof(det));
        det.status = RECTCAL_ERR_ARGUMENT;
        ses_offer(s, v, &det, image->width, image->height, name);
        return;
    }
    memset(&det, 0, sizeof(det));
    rectcal_detect(s->det, &det, image, &s->p.detect);
    ses_offer(s, v, &det, image->width, image->height, name);
}
