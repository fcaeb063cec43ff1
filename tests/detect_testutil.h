/*
 * detect_testutil.h: what the detector tests share: issue 3's rendered
 * views (tools/common/render.h draws them from the exact camera model, so
 * every frame comes with its truth), and the measurement of a detection
 * against that truth: the perpendicular distance of each edge point to the
 * true distorted edge (render_edge_distance) and the distance of each
 * vertex to the true one.
 */
#ifndef RECTCAL_DETECT_TESTUTIL_H
#define RECTCAL_DETECT_TESTUTIL_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "render.h"
#include "rectcal/detect.h"

/* Issue 3's camera: 640x480 (or w x h with the same field of view),
 * f = 600 px at 640, principal point a little off centre, k1 = 0.1 in
 * the paper's model; an A4 sheet (21 x 29.7 units). */
static inline scene_t dt_scene(int w, int h, double k1)
{
    scene_t s;
    memset(&s, 0, sizeof(s));
    s.width = w;
    s.height = h;
    s.cam.fx = s.cam.fy = 600.0 * w / 640.0;
    s.cam.u0 = 0.5 * w + 2.3;
    s.cam.v0 = 0.5 * h - 3.1;
    s.dist.n = 1;
    s.dist.k[0] = k1;
    s.ab = 21.0;
    s.bc = 29.7;
    s.n_views = 1;
    s.points_per_side = 10;
    s.seed = 1;
    s.inverse = RECTCAL_INVERSE_NEWTON;
    return s;
}

/* The angle between the rectangle's normal and the optical axis, degrees. */
static inline double dt_tilt_deg(const scene_t *s)
{
    double R[9];
    scene_rotation(R, s, 0);
    return acos(fabs(R[8])) * 180.0 / 3.14159265358979323846;
}

/* Horizontal extent of the true rectangle in the image, pixels. */
static inline double dt_width_px(const scene_t *s)
{
    double uv[8], lo = 1e30, hi = -1e30;
    int k;
    if (render_true_vertices(uv, s, 0) != RENDER_OK)
        return 0.0;
    for (k = 0; k < 4; k++) {
        lo = uv[2 * k] < lo ? uv[2 * k] : lo;
        hi = uv[2 * k] > hi ? uv[2 * k] : hi;
    }
    return hi - lo;
}

/*
 * A random view within issue 3's conditions: any in-plane rotation, a
 * tilt of at most max_tilt degrees, the sheet at least min_width_frac of
 * the image width and at least margin px inside it. Draws until one fits.
 */
static inline void dt_random_view(scene_t *s, scene_rng_t *rng, double max_tilt,
                                  double min_width_frac, double margin)
{
    for (;;) {
        s->angles_deg[0][0] = (scene_rng_uniform(rng) * 2.0 - 1.0) * 180.0;
        s->angles_deg[0][1] = (scene_rng_uniform(rng) * 2.0 - 1.0) * max_tilt;
        s->angles_deg[0][2] = (scene_rng_uniform(rng) * 2.0 - 1.0) * max_tilt;
        s->T[0][0] = (scene_rng_uniform(rng) * 2.0 - 1.0) * 2.0;
        s->T[0][1] = (scene_rng_uniform(rng) * 2.0 - 1.0) * 2.0;
        s->T[0][2] = 42.0 + scene_rng_uniform(rng) * 18.0;
        if (dt_tilt_deg(s) <= max_tilt && dt_width_px(s) >= min_width_frac * s->width &&
            render_rectangle_in_view(s, 0, margin))
            return;
    }
}

/* How a detection compares with the truth. */
typedef struct {
    double rms_px;      /* edge points to the true distorted edge, all sides */
    double max_px;      /* the worst point */
    double vertex_px;   /* the worst vertex */
    int min_points;     /* the fewest points on a side */
    double min_coverage;
    double max_side_rms_px;
} dt_measure_t;

/*
 * Matches the detected vertices to the true ones (nearest; the detector's
 * labels are its own), and each detected side to the true side between the
 * matched vertices, then measures. Returns 0, or -1 when the matching is
 * not a relabelling of A..D (the quad is not the rectangle).
 */
static inline int dt_measure(dt_measure_t *m, const rectcal_detection_t *det, const scene_t *s)
{
    double uv[8], ss = 0.0;
    int map[4], k, j, n = 0, used = 0;
    memset(m, 0, sizeof(*m));
    m->min_points = 1 << 30;
    m->min_coverage = 1.0;
    if (render_true_vertices(uv, s, 0) != RENDER_OK)
        return -1;
    for (k = 0; k < 4; k++) {
        double best = 1e30;
        for (j = 0; j < 4; j++) {
            double d = hypot(det->quad[k][0] - uv[2 * j], det->quad[k][1] - uv[2 * j + 1]);
            if (d < best) {
                best = d;
                map[k] = j;
            }
        }
        used |= 1 << map[k];
        m->vertex_px = best > m->vertex_px ? best : m->vertex_px;
    }
    if (used != 15)
        return -1;
    for (k = 0; k < 4; k++) {
        int a = map[k], b = map[(k + 1) & 3], side;
        double s2 = 0.0;
        if (((b - a + 4) & 3) == 1)
            side = a;
        else if (((a - b + 4) & 3) == 1)
            side = b;
        else
            return -1;
        for (j = 0; j < det->view.n[k]; j++) {
            double d;
            render_edge_distance(&d, NULL, s, 0, side, det->view.pts[k][2 * j],
                                 det->view.pts[k][2 * j + 1]);
            s2 += d * d;
            m->max_px = fabs(d) > m->max_px ? fabs(d) : m->max_px;
        }
        ss += s2;
        n += det->view.n[k];
        if (det->view.n[k] > 0 && sqrt(s2 / det->view.n[k]) > m->max_side_rms_px)
            m->max_side_rms_px = sqrt(s2 / det->view.n[k]);
        m->min_points = det->view.n[k] < m->min_points ? det->view.n[k] : m->min_points;
        m->min_coverage =
            det->side[k].coverage < m->min_coverage ? det->side[k].coverage : m->min_coverage;
    }
    m->rms_px = n > 0 ? sqrt(ss / n) : 0.0;
    return 0;
}

/* A detector for w x h frames, malloc'd (tests only). */
static inline rectcal_detector_t *dt_detector(void **mem, int w, int h)
{
    size_t size = rectcal_detector_size(w, h);
    *mem = malloc(size);
    return *mem ? rectcal_detector_init(*mem, size, w, h) : NULL;
}

/* Renders view 0 of s into gray; aborts the test on failure. */
static inline void dt_render(image_t *gray, const scene_t *s, const render_params_t *p)
{
    char err[256];
    if (render_view(gray, s, 0, p, err, sizeof(err)) != RENDER_OK) {
        fprintf(stderr, "render: %s\n", err);
        abort();
    }
}

#endif /* RECTCAL_DETECT_TESTUTIL_H */
