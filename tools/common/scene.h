/*
 * scene.h: synthetic scenes (DESIGN.md "Scene file"): a camera with the
 * paper's distortion, one rectangle, views given as angles and
 * translations. Samples edge points for `rectcal simulate`, truth for the
 * renderer, and scenes for the tests. Host-side, shared by tools and tests.
 *
 * World frame (the paper's §5.1.1 layout, generalised): the rectangle lies
 * in z = 0 centred on the origin, with |AB| = ab along y and |BC| = bc
 * along x:  A(-bc/2, ab/2), B(-bc/2, -ab/2), C(bc/2, -ab/2), D(bc/2, ab/2).
 * A view's angles (phi, psi, alpha) in degrees give
 *     R_cam_world = (Rz(phi) Ry(psi) Rx(alpha))^T,  p_cam = R p_world + T
 * (METHOD.md §9).
 */
#ifndef RECTCAL_SCENE_H
#define RECTCAL_SCENE_H

#include <stdint.h>

#include "rectcal.h"

#define SCENE_MAX_VIEWS RECTCAL_MAX_VIEWS

typedef enum { SCENE_NOISE_NONE = 0, SCENE_NOISE_UNIFORM, SCENE_NOISE_GAUSSIAN } scene_noise_t;

typedef struct {
    rectcal_camera_t cam;
    int width, height;          /* pixels */
    rectcal_distortion_t dist;  /* paper correction model */
    double ab, bc;              /* |AB|, |BC|, world units */
    int n_views;
    double angles_deg[SCENE_MAX_VIEWS][3]; /* phi, psi, alpha */
    double T[SCENE_MAX_VIEWS][3];          /* world units */
    int points_per_side;        /* samples per side, corners included, >= 2 */
    scene_noise_t noise;
    double noise_px;            /* uniform: half-width a (+-a); gaussian: sigma */
    uint64_t seed;
    rectcal_inverse_t inverse;  /* how ideal points are distorted */
} scene_t;

/* The paper's simulation §5.1.1 (METHOD.md §9), noise-free, Newton inverse. */
void scene_paper(scene_t *s);

/* R_cam_world (row-major) of view i. */
void scene_rotation(double R[9], const scene_t *s, int view);

/* H = K [r1 r2 T] (row-major) of view i: the rectangle's plane point
 * (X, Y, 1) maps to depth * (u, v, 1), the third row being the depth, so
 * H^-1 (u, v, 1) = (X, Y, 1) / depth (K = [fx 0 u0; 0 fy v0; 0 0 1],
 * r1, r2 the first two columns of R_cam_world). */
void scene_homography(double H[9], const scene_t *s, int view);

/* World position of vertex 0..3 (A..D). */
void scene_vertex(double p[3], const scene_t *s, int vertex);

/* Ideal (undistorted) and distorted pixel of world point p in view i.
 * Returns RECTCAL_ERR_DISTORTION_DOMAIN when the point cannot be distorted
 * and RECTCAL_ERR_ARGUMENT when it is behind the camera. */
rectcal_status_t scene_project(double *ud, double *vd, double *u, double *v, const scene_t *s,
                               int view, const double p[3]);

/* A small deterministic PRNG (splitmix64), so scenes are the same on
 * every machine. */
typedef struct { uint64_t state; } scene_rng_t;
void scene_rng_seed(scene_rng_t *r, uint64_t seed);
double scene_rng_uniform(scene_rng_t *r);  /* [0, 1) */
double scene_rng_gauss(scene_rng_t *r);    /* N(0, 1) */

/*
 * Samples the four sides of view i into pts ((4 * points_per_side), 2),
 * side s occupying points [s * n, (s + 1) * n), each from its first vertex
 * to its second, with the scene's noise drawn from rng (one rng for the
 * whole scene, views in order, keeps files reproducible). Fills view to
 * point into pts.
 */
rectcal_status_t scene_sample_view(rectcal_view_t *view, double *pts, const scene_t *s, int i,
                                   scene_rng_t *rng);

#endif /* RECTCAL_SCENE_H */
