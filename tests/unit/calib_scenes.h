/*
 * calib_scenes.h: what the solver's tests share: random scenes of the
 * brief's ranges (scene_t from tools/common/scene.h), an engine in heap
 * memory, and the truth of a scene in the solver's terms.
 *
 * Random views: a tilt theta of the rectangle's normal from the optical
 * axis in [tilt_lo, tilt_hi], in any direction, and any in-plane rotation,
 * except that a side within ~15 degrees of the tilt axis puts its vanishing
 * point near infinity (a degenerate view, METHOD.md §10): such draws, and
 * those that leave the image, are redrawn. With R = (Rz(phi) Ry(psi)
 * Rx(alpha))^T the normal in the camera is (-sin psi, sin alpha cos psi,
 * cos alpha cos psi), so psi = -asin(sin theta cos beta) and
 * alpha = atan2(sin theta sin beta, cos theta) tilt by theta towards beta,
 * and phi turns the rectangle in its plane.
 */
#ifndef CALIB_SCENES_H
#define CALIB_SCENES_H

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "rectcal.h"
#include "scene.h"

#define CS_PI 3.14159265358979323846
#define CS_DEG (CS_PI / 180.0)

static inline double cs_uniform(scene_rng_t *r, double lo, double hi)
{
    return lo + (hi - lo) * scene_rng_uniform(r);
}

/* Smallest |z| of the two side directions that the generator accepts:
 * the side is at least 5 degrees out of the image plane. */
#define CS_MIN_SIDE_Z 0.087

static inline int cs_view_ok(const scene_t *s, int v)
{
    double R[9], p[3], ud, vd, u, w;
    int k;
    scene_rotation(R, s, v);
    /* AB runs along world -y, AD along world +x. */
    if (fabs(R[7]) < CS_MIN_SIDE_Z || fabs(R[6]) < CS_MIN_SIDE_Z)
        return 0;
    for (k = 0; k < 4; k++) {
        scene_vertex(p, s, k);
        if (scene_project(&ud, &vd, &u, &w, s, v, p) != RECTCAL_OK)
            return 0;
        if (ud < 5 || ud > s->width - 6 || vd < 5 || vd > s->height - 6)
            return 0;
    }
    return 1;
}

/* Draws view v of s until it lies in the image. */
static inline void cs_random_view(scene_t *s, int v, scene_rng_t *r, double tilt_lo, double tilt_hi)
{
    int tries;
    for (tries = 0; tries < 10000; tries++) {
        double th = cs_uniform(r, tilt_lo, tilt_hi) * CS_DEG, be = cs_uniform(r, 0, 2 * CS_PI);
        double side = s->ab > s->bc ? s->ab : s->bc, frac = cs_uniform(r, 0.35, 0.7), z;
        s->angles_deg[v][0] = cs_uniform(r, 0, 360);
        s->angles_deg[v][1] = -asin(sin(th) * cos(be)) / CS_DEG;
        s->angles_deg[v][2] = atan2(sin(th) * sin(be), cos(th)) / CS_DEG;
        z = s->cam.fx * side / (frac * (s->width < s->height ? s->width : s->height));
        s->T[v][0] = z * cs_uniform(r, -0.15, 0.15) * s->width / s->cam.fx;
        s->T[v][1] = z * cs_uniform(r, -0.15, 0.15) * s->height / s->cam.fy;
        s->T[v][2] = z;
        if (cs_view_ok(s, v))
            return;
    }
    abort(); /* the ranges below always leave room; never seen */
}

/* A scene of the brief's ranges: f 400-1500 px, images 640x480 to
 * 1920x1080, aspect 0.3-3, principal point within 5% of the centre,
 * lambda = 1 or (ratio_unknown) in [0.8, 1.25]; no distortion, no noise. */
static inline void cs_random_scene(scene_t *s, scene_rng_t *r, int n_views, int ratio_unknown)
{
    double lam = ratio_unknown ? exp(cs_uniform(r, log(0.8), log(1.25))) : 1.0, mu;
    int v;
    memset(s, 0, sizeof(*s));
    s->width = (int)cs_uniform(r, 640, 1921);
    s->height = (int)(s->width * cs_uniform(r, 0.5625, 0.75)); /* 16:9 to 4:3 */
    if (s->height < 480)
        s->height = 480;
    if (s->height > 1080)
        s->height = 1080;
    s->cam.fx = cs_uniform(r, 400, 1500);
    s->cam.fy = s->cam.fx / lam;
    s->cam.u0 = 0.5 * (s->width - 1) + cs_uniform(r, -0.05, 0.05) * s->width;
    s->cam.v0 = 0.5 * (s->height - 1) + cs_uniform(r, -0.05, 0.05) * s->height;
    s->dist.n = 0;
    mu = exp(cs_uniform(r, log(0.3), log(3.0)));
    s->bc = 1.0;
    s->ab = mu;
    s->n_views = n_views;
    s->points_per_side = 50;
    s->noise = SCENE_NOISE_NONE;
    s->inverse = RECTCAL_INVERSE_NEWTON;
    for (v = 0; v < n_views; v++)
        cs_random_view(s, v, r, 20.0, 50.0);
}

/* Sampled points of every view, and the views pointing into them. */
typedef struct {
    double *pts;
    rectcal_view_t views[SCENE_MAX_VIEWS];
    int n_views;
} cs_obs_t;

static inline int cs_sample(cs_obs_t *o, const scene_t *s, uint64_t seed)
{
    scene_rng_t rng;
    int v;
    o->pts = malloc(sizeof(double) * 8 * (size_t)s->points_per_side * (size_t)s->n_views);
    if (!o->pts)
        return -1;
    scene_rng_seed(&rng, seed);
    for (v = 0; v < s->n_views; v++)
        if (scene_sample_view(&o->views[v], o->pts + 8 * (size_t)s->points_per_side * v, s, v,
                              &rng) != RECTCAL_OK)
            return -1;
    o->n_views = s->n_views;
    return 0;
}

static inline void cs_free(cs_obs_t *o)
{
    free(o->pts);
    o->pts = NULL;
}

/* Relabels view v of o by one vertex: A, B, C, D read as B, C, D, A
 * (sides BC, CD, DA, AB become AB, BC, CD, DA). */
static inline void cs_shift_labels(cs_obs_t *o, int v)
{
    rectcal_view_t w = o->views[v];
    int k;
    for (k = 0; k < 4; k++) {
        o->views[v].pts[k] = w.pts[(k + 1) & 3];
        o->views[v].n[k] = w.n[(k + 1) & 3];
    }
}

/* Relabels by 180 degrees: A, B, C, D read as C, D, A, B. */
static inline void cs_rotate_labels_180(cs_obs_t *o, int v)
{
    cs_shift_labels(o, v);
    cs_shift_labels(o, v);
}

typedef struct {
    void *mem;
    rectcal_calib_t *calib;
} cs_engine_t;

static inline rectcal_calib_t *cs_engine(cs_engine_t *e, int max_views, int max_points)
{
    size_t n = rectcal_calib_size(max_views, max_points);
    e->mem = malloc(n);
    e->calib = e->mem ? rectcal_calib_init(e->mem, n, max_views, max_points) : NULL;
    return e->calib;
}

static inline void cs_engine_free(cs_engine_t *e)
{
    free(e->mem);
}

/* |rel| error of every intrinsic and the aspect against the truth. */
static inline double cs_max_rel_error(const rectcal_camera_t *cam, double aspect, const scene_t *s)
{
    double e[5], m = 0.0;
    int i;
    e[0] = fabs(cam->fx - s->cam.fx) / s->cam.fx;
    e[1] = fabs(cam->fy - s->cam.fy) / s->cam.fy;
    e[2] = fabs(cam->u0 - s->cam.u0) / s->cam.u0;
    e[3] = fabs(cam->v0 - s->cam.v0) / s->cam.v0;
    e[4] = fabs(aspect - s->ab / s->bc) / (s->ab / s->bc);
    for (i = 0; i < 5; i++)
        if (!(e[i] <= m))
            m = isfinite(e[i]) ? (e[i] > m ? e[i] : m) : HUGE_VAL;
    return m;
}

#endif /* CALIB_SCENES_H */
