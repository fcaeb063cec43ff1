/*
 * fuzz_solver.c: rectcal_calib_solve on arbitrary point sets, finite or
 * not, with arbitrary options.
 *
 * Input, in order (fuzz.h: bytes past the end read as zeros):
 *   u8   views: low 3 bits 0..7; bit 7 set: 0..40 (past RECTCAL_MAX_VIEWS)
 *   u8   engine: bit 0 sized one view short, bit 1 one point short, bit 2
 *        size 0 (init must refuse), bits 3-7 alignment offset of its memory
 *   u8   flags: pixel ratio known, method refined, n_radial (2 bits),
 *        fix principal point, fix k1, fix k2, pp_inside_image
 *   u8   rounds: iterations (-1..3) and max_rounds (1..8)
 *   u8   mode: 0 raw doubles (NaN, Inf, denormals, huge); else points on
 *        the sides of a quad given by 16-bit vertices, perturbed by
 *        (i8 / 2^(mode % 24)) px, so the solver gets past its input
 *        checks into the geometry, the alternation and Nelder-Mead
 *   u8   raw parameters: bit 0 takes pixel_ratio, aspect, u0, v0, k from
 *        the input as raw doubles (else sane ones); bit 1 also stop_xi,
 *        stop_D, nm.step and the segment settings
 *   i16  width, height
 *   then per view: 4 x u8 points per side (0..31) and the points.
 * Nelder-Mead is capped at 300 evaluations and the alternation at 8 rounds,
 * to keep one run in milliseconds; the code paths are the same.
 *
 * What must hold: the status is one of the list and equals result.status;
 * on RECTCAL_OK and RECTCAL_AMBIGUOUS every number in the result is finite,
 * focal lengths and aspect positive, candidates (2..4) only when
 * ambiguous; on error bad_view/bad_side are in range and the numbers are
 * zero (calib.h), never NaN.
 */
#include <math.h>

#include "fuzz.h"
#include "rectcal.h"

#define FZ_MAX_VIEWS 40
#define FZ_MAX_PTS 31

static double pts_store[FZ_MAX_VIEWS][4][2 * FZ_MAX_PTS];

static int finite_cam(const rectcal_camera_t *c)
{
    return isfinite(c->fx) && isfinite(c->fy) && isfinite(c->u0) && isfinite(c->v0);
}

static int finite_n(const double *v, int n)
{
    int i;
    for (i = 0; i < n; i++)
        if (!isfinite(v[i]))
            return 0;
    return 1;
}

static void check_result(const rectcal_result_t *r, rectcal_status_t st, int n_views,
                         const rectcal_calib_params_t *p)
{
    int i;
    FUZZ_CHECK((unsigned)st < RECTCAL_STATUS_COUNT);
    FUZZ_CHECK(r->status == st);
    FUZZ_CHECK(finite_cam(&r->cam) && isfinite(r->lambda) && isfinite(r->aspect));
    FUZZ_CHECK(isfinite(r->C) && isfinite(r->rms_px) && isfinite(r->noise_px));
    FUZZ_CHECK(finite_n(r->dist.k, RECTCAL_MAX_RADIAL));
    if (st != RECTCAL_OK && st != RECTCAL_AMBIGUOUS) {
        FUZZ_CHECK(r->bad_view >= -1 && r->bad_view < n_views);
        FUZZ_CHECK(r->bad_side >= -1 && r->bad_side < 4);
        /* calib.h: on error the numbers are zero, never NaN */
        FUZZ_CHECK(r->cam.fx == 0 && r->cam.fy == 0 && r->cam.u0 == 0 && r->cam.v0 == 0);
        FUZZ_CHECK(r->aspect == 0 && r->n_candidates == 0);
        return;
    }
    FUZZ_CHECK(r->cam.fx > 0 && r->cam.fy > 0 && r->lambda > 0 && r->aspect > 0);
    FUZZ_CHECK(fabs(r->C) < 1);
    FUZZ_CHECK(r->rms_px >= 0);
    FUZZ_CHECK(r->dist.n >= 0 && r->dist.n <= RECTCAL_MAX_RADIAL);
    FUZZ_CHECK(r->dist.n == p->n_radial);
    FUZZ_CHECK(r->n_views == n_views);
    FUZZ_CHECK(r->iterations >= 0);
    for (i = 0; i < n_views; i++) {
        const rectcal_view_result_t *v = &r->views[i];
        FUZZ_CHECK(v->relabelled == 0 || v->relabelled == 1);
        FUZZ_CHECK(isfinite(v->rms_px) && v->rms_px >= 0);
        FUZZ_CHECK(finite_n(&v->vertices[0][0], 8));
        FUZZ_CHECK(finite_n(v->pose.R_cam_rect, 9) && finite_n(v->pose.T_cam_rect, 3));
        FUZZ_CHECK(isfinite(v->tilt_deg));
    }
    if (st == RECTCAL_OK) {
        FUZZ_CHECK(r->n_candidates == 0);
    } else {
        FUZZ_CHECK(r->n_candidates >= 2 && r->n_candidates <= RECTCAL_MAX_CANDIDATES);
        for (i = 0; i < r->n_candidates; i++) {
            const rectcal_candidate_t *cd = &r->candidates[i];
            FUZZ_CHECK(finite_cam(&cd->cam) && cd->cam.fx > 0 && cd->cam.fy > 0);
            FUZZ_CHECK(finite_n(cd->dist.k, RECTCAL_MAX_RADIAL));
            FUZZ_CHECK(isfinite(cd->lambda) && isfinite(cd->aspect) && cd->aspect > 0);
            FUZZ_CHECK(isfinite(cd->rms_px));
        }
    }
    if (r->has_sigma) {
        const rectcal_sigma_t *s = &r->sigma;
        FUZZ_CHECK(isfinite(s->fx) && isfinite(s->fy) && isfinite(s->u0) && isfinite(s->v0));
        FUZZ_CHECK(finite_n(s->k, RECTCAL_MAX_RADIAL) && isfinite(s->aspect));
        FUZZ_CHECK(isfinite(s->lambda) && isfinite(r->condition));
    }
    if (r->has_jackknife) { /* only beside the Jacobian's sigma (calib.h) */
        const rectcal_sigma_t *s = &r->sigma_jackknife;
        FUZZ_CHECK(st == RECTCAL_OK && r->has_sigma);
        FUZZ_CHECK(s->fx >= 0 && s->fy >= 0 && s->u0 >= 0 && s->v0 >= 0);
        FUZZ_CHECK(finite_n(s->k, RECTCAL_MAX_RADIAL) && isfinite(s->aspect));
        FUZZ_CHECK(isfinite(s->fx) && isfinite(s->u0) && isfinite(s->lambda));
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_cursor_t c = fuzz_cursor(data, size);
    unsigned vb = fuzz_u8(&c), eng = fuzz_u8(&c), fl = fuzz_u8(&c), rb = fuzz_u8(&c);
    unsigned mode = fuzz_u8(&c), rawp = fuzz_u8(&c);
    int n_views = (vb & 0x80) ? (int)(vb % 41) : (int)(vb & 7);
    int width = fuzz_i16(&c), height = fuzz_i16(&c);
    rectcal_view_t views[FZ_MAX_VIEWS];
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_result_t r;
    rectcal_calib_t *calib;
    rectcal_status_t st;
    int i, s, j, max_pts = 2, max_views;
    size_t bytes, off = (eng >> 3) & 31;
    unsigned char *mem;

    p.pixel_ratio_known = fl & 1;
    p.method = (fl & 2) ? RECTCAL_METHOD_REFINED : RECTCAL_METHOD_PAPER;
    p.n_radial = (int)((fl >> 2) & 3); /* 3 is out of range: bad_argument */
    p.fix_principal_point = (fl >> 4) & 1;
    p.fix_k = (fl >> 5) & 3;
    p.pp_inside_image = (fl >> 7) & 1;
    p.iterations = (int)(rb % 5) - 1;
    p.max_rounds = 1 + (int)((rb >> 3) & 7);
    p.nm.max_evals = 300;
    if (rawp & 1) {
        p.pixel_ratio = fuzz_f64(&c);
        p.aspect = fuzz_f64(&c);
        p.u0 = fuzz_f64(&c);
        p.v0 = fuzz_f64(&c);
        p.k[0] = fuzz_f64(&c);
        p.k[1] = fuzz_f64(&c);
    } else {
        p.pixel_ratio = 1.0 + fuzz_i16(&c) / 65536.0;
        p.aspect = (rawp & 4) ? 0.5 + fuzz_u8(&c) / 64.0 : 0.0;
        p.u0 = 0.5 * width + fuzz_i16(&c) / 64.0;
        p.v0 = 0.5 * height + fuzz_i16(&c) / 64.0;
        p.k[0] = fuzz_i16(&c) / 65536.0;
        p.k[1] = fuzz_i16(&c) / 65536.0;
    }
    if (rawp & 2) {
        p.stop_xi = fuzz_f64(&c);
        p.stop_D = fuzz_f64(&c);
        p.nm.step = fuzz_f64(&c);
        p.vertex_segments = fuzz_i16(&c);
        p.min_segment_points = fuzz_i16(&c);
    }

    for (i = 0; i < n_views; i++) {
        double vx[4][2], scale = ldexp(1.0, -(int)(mode % 24)), bow[4];
        if (mode) {
            for (s = 0; s < 4; s++) {
                vx[s][0] = fuzz_i16(&c) / 16.0;
                vx[s][1] = fuzz_i16(&c) / 16.0;
                bow[s] = (int8_t)fuzz_u8(&c) / 8.0;
            }
        }
        for (s = 0; s < 4; s++) {
            int n = (int)(fuzz_u8(&c) % (FZ_MAX_PTS + 1));
            views[i].pts[s] = pts_store[i][s];
            views[i].n[s] = n;
            if (n > max_pts)
                max_pts = n;
            for (j = 0; j < n; j++) {
                double *q = &pts_store[i][s][2 * j];
                if (!mode) {
                    q[0] = fuzz_f64(&c);
                    q[1] = fuzz_f64(&c);
                } else {
                    /* From vertex s to vertex s+1, bowed outwards by bow px
                     * in the middle (lens-like curvature), then perturbed. */
                    double t = n > 1 ? (double)j / (n - 1) : 0.0;
                    const double *a = vx[s], *b = vx[(s + 1) & 3];
                    double dx = b[0] - a[0], dy = b[1] - a[1], len = hypot(dx, dy);
                    double h = 4.0 * t * (1.0 - t) * bow[s];
                    q[0] = a[0] + t * dx + (len > 0 ? -dy / len * h : 0.0);
                    q[1] = a[1] + t * dy + (len > 0 ? dx / len * h : 0.0);
                    q[0] += (int8_t)fuzz_u8(&c) * scale;
                    q[1] += (int8_t)fuzz_u8(&c) * scale;
                }
            }
        }
    }

    max_views = n_views > 0 ? n_views : 1;
    if (eng & 1)
        max_views = max_views > 1 ? max_views - 1 : 1;
    if (max_views > RECTCAL_MAX_VIEWS)
        max_views = RECTCAL_MAX_VIEWS;
    if (eng & 2)
        max_pts = max_pts > 2 ? max_pts - 1 : 2;
    bytes = rectcal_calib_size(max_views, max_pts);
    FUZZ_CHECK(bytes > 0);
    mem = malloc(bytes + off);
    if (!mem)
        return 0;
    if (eng & 4) {
        FUZZ_CHECK(rectcal_calib_init(mem + off, bytes - 1, max_views, max_pts) == NULL);
        free(mem);
        return 0;
    }
    calib = rectcal_calib_init(mem + off, bytes, max_views, max_pts);
    FUZZ_CHECK(calib != NULL);
    memset(&r, 0xA5, sizeof(r)); /* garbage in: the solver must overwrite it */
    st = rectcal_calib_solve(calib, &r, views, n_views, width, height, &p);
    check_result(&r, st, n_views, &p);
    free(mem);
    return 0;
}
