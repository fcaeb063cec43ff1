/*
 * refine_scenes.h: the refinement tests' scenes (tests/unit/test_refine.c,
 * tests/slow/slow_refine.c), on calib_scenes.h: an 800 x 600 camera with
 * mild barrel distortion, views placed by tilt, tilt direction and size.
 */
#ifndef REFINE_SCENES_H
#define REFINE_SCENES_H

#include "calib_scenes.h"

/* An 800 x 600 camera, f = 700 px, mild barrel distortion (k = 0.1, 0.02),
 * an A-series sheet (|AB|/|BC| = 1.41), Gaussian noise of noise_px. */
static inline void scene_base(scene_t *s, int n_views, double noise_px, int points_per_side)
{
    memset(s, 0, sizeof(*s));
    s->width = 800;
    s->height = 600;
    s->cam.fx = s->cam.fy = 700.0;
    s->cam.u0 = 405.0;
    s->cam.v0 = 296.0;
    s->dist.n = 2;
    s->dist.k[0] = 0.1;
    s->dist.k[1] = 0.02;
    s->ab = 1.41;
    s->bc = 1.0;
    s->n_views = n_views;
    s->points_per_side = points_per_side;
    s->noise = SCENE_NOISE_GAUSSIAN;
    s->noise_px = noise_px;
    s->inverse = RECTCAL_INVERSE_NEWTON;
}

/* View v: in-plane turn phi, the normal tilted by tilt towards the image
 * direction beta (0: the rectangle turned about the vertical axis, 90:
 * about the horizontal axis; calib_scenes.h), filling frac of the image
 * height, centred at (dx, dy) of the image size from the centre. */
static inline void scene_view(scene_t *s, int v, double phi, double tilt, double beta, double frac,
                       double dx, double dy)
{
    double th = tilt * CS_DEG, be = beta * CS_DEG, z = s->cam.fx * s->ab / (frac * s->height);
    s->angles_deg[v][0] = phi;
    s->angles_deg[v][1] = -asin(sin(th) * cos(be)) / CS_DEG;
    s->angles_deg[v][2] = atan2(sin(th) * sin(be), cos(th)) / CS_DEG;
    s->T[v][0] = z * dx * s->width / s->cam.fx;
    s->T[v][1] = z * dy * s->height / s->cam.fy;
    s->T[v][2] = z;
}

/* Four views tilted 30-40 degrees about four different axes. */
static inline void scene_four(scene_t *s, double noise_px)
{
    scene_base(s, 4, noise_px, 60);
    scene_view(s, 0, 10, 35, 0, 0.6, 0, 0);
    scene_view(s, 1, 60, 30, 90, 0.6, 0.05, 0);
    scene_view(s, 2, 130, 40, 210, 0.6, -0.05, 0.05);
    scene_view(s, 3, 70, 35, 300, 0.6, 0, 0.05);
}

/* n_views views tilted 25-45 degrees about as many directions, at
 * different places in the image, points_per_side points a side: each
 * view's in-plane turn is the first from its nominal one, by steps of 5
 * degrees, that shows both pairs of sides in perspective and keeps the
 * sheet in the image (cs_view_ok). The views' jackknife's scene
 * (test_jackknife.c, rates_jackknife.c: the first n of the same views).
 * Returns 0, or -1 when some view finds no such turn. */
static inline int scene_ring(scene_t *s, int n_views, double noise_px, int points_per_side)
{
    int v, step;
    scene_base(s, n_views, noise_px, points_per_side);
    for (v = 0; v < n_views; v++) {
        for (step = 0; step < 72; step++) {
            scene_view(s, v, 15.0 + 40.0 * v + 5.0 * step, 25.0 + 10.0 * (v % 3), 45.0 * v, 0.55,
                       0.06 * ((v % 3) - 1), 0.05 * (((v + 1) % 3) - 1));
            if (cs_view_ok(s, v))
                break;
        }
        if (step == 72)
            return -1;
    }
    return 0;
}

/* Points of view v of s, the rectangle bent (kind 1: a sheet sagging by
 * amount * |BC| across BC, its sides BC and DA arcs; kind 2: keystoned,
 * CD shorter than AB by the fraction amount, its sides straight), with the
 * scene's Gaussian noise. */
static inline void sample_bent(double *pts, rectcal_view_t *vw, const scene_t *s, int v, int kind,
                        double amount, scene_rng_t *rng)
{
    int n = s->points_per_side, side, j, i;
    for (side = 0; side < 4; side++) {
        double *q = pts + 2 * n * side, a[3], b[3];
        scene_vertex(a, s, side);
        scene_vertex(b, s, (side + 1) & 3);
        for (j = 0; j < n; j++) {
            double p[3], t = (double)j / (n - 1), ud, vd, u, w;
            for (i = 0; i < 3; i++)
                p[i] = a[i] + t * (b[i] - a[i]);
            if (kind == 1) {
                double xn = 2.0 * p[0] / s->bc;
                p[2] += amount * s->bc * (1.0 - xn * xn);
            } else if (kind == 2) {
                p[1] *= 1.0 - amount * (p[0] / s->bc + 0.5);
            }
            assert_int_equal(scene_project(&ud, &vd, &u, &w, s, v, p), RECTCAL_OK);
            q[2 * j] = ud + s->noise_px * scene_rng_gauss(rng);
            q[2 * j + 1] = vd + s->noise_px * scene_rng_gauss(rng);
        }
        vw->pts[side] = q;
        vw->n[side] = n;
    }
}

/* n views at random: turn, tilt 20-45 degrees about a random direction,
 * size 0.45-0.7 of the height, centre within 0.1 of the image's. 0, or -1
 * when a view finds no placement inside the image. */
static inline int scene_random(scene_t *s, int n_views, double noise_px, int points_per_side,
                        scene_rng_t *rng)
{
    int v, tries;
    scene_base(s, n_views, noise_px, points_per_side);
    for (v = 0; v < n_views; v++) {
        for (tries = 0; tries < 100; tries++) {
            scene_view(s, v, cs_uniform(rng, 0, 360), cs_uniform(rng, 20, 45),
                       cs_uniform(rng, 0, 180), cs_uniform(rng, 0.45, 0.7),
                       cs_uniform(rng, -0.1, 0.1), cs_uniform(rng, -0.1, 0.1));
            if (cs_view_ok(s, v))
                break;
        }
        if (tries == 100)
            return -1;
    }
    return 0;
}

/* View bad of o replaced by the same view seen through another camera or
 * of another rectangle (kind 0: f x 0.6; 1: f x 1.8; 2: a square instead
 * of the A-series sheet; 3: another lens, k1 -0.2 instead of 0.1). o2 holds
 * the stranger's points. */
static inline void put_stranger(cs_obs_t *o, cs_obs_t *o2, const scene_t *s, int bad, int kind,
                         uint64_t seed)
{
    scene_t s2 = *s;
    int i;
    if (kind <= 1) {
        double k = kind == 0 ? 0.6 : 1.8;
        s2.cam.fx *= k;
        s2.cam.fy *= k;
        for (i = 0; i < 3; i++)
            s2.T[bad][i] *= k;
    } else if (kind == 2) {
        s2.ab = 1.0;
    } else {
        s2.dist.k[0] = -0.2;
    }
    assert_int_equal(cs_sample(o2, &s2, seed), 0);
    o->views[bad] = o2->views[bad];
}

#endif /* REFINE_SCENES_H */
