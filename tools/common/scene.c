/*
 * scene.c: synthetic scenes for simulation, rendering and tests (scene.h).
 */
#include "scene.h"

#include <math.h>
#include <string.h>

#define DEG (3.14159265358979323846 / 180.0)

void scene_paper(scene_t *s)
{
    static const double ang[2][3] = {{105, 35, -45}, {65, -35, 40}};
    static const double T[2][3] = {{0, 0.25, 10}, {0, -1, 9}};
    memset(s, 0, sizeof(*s));
    s->cam.fx = s->cam.fy = 600.0;
    s->cam.u0 = 450.0;
    s->cam.v0 = 320.0;
    s->width = 800;
    s->height = 600;
    s->dist.n = 2;
    s->dist.k[0] = 0.25;
    s->dist.k[1] = 0.04;
    s->ab = 6.0;
    s->bc = 8.0;
    s->n_views = 2;
    memcpy(s->angles_deg, ang, sizeof(ang));
    memcpy(s->T, T, sizeof(T));
    s->points_per_side = 501;
    s->noise = SCENE_NOISE_NONE;
    s->inverse = RECTCAL_INVERSE_NEWTON;
}

static void mat_mul(double out[9], const double a[9], const double b[9])
{
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            out[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
}

void scene_rotation(double R[9], const scene_t *s, int view)
{
    double p = s->angles_deg[view][0] * DEG, q = s->angles_deg[view][1] * DEG,
           a = s->angles_deg[view][2] * DEG;
    double Rz[9] = {cos(p), -sin(p), 0, sin(p), cos(p), 0, 0, 0, 1};
    double Ry[9] = {cos(q), 0, sin(q), 0, 1, 0, -sin(q), 0, cos(q)};
    double Rx[9] = {1, 0, 0, 0, cos(a), -sin(a), 0, sin(a), cos(a)};
    double zy[9], zyx[9];
    int i, j;
    mat_mul(zy, Rz, Ry);
    mat_mul(zyx, zy, Rx);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            R[3 * i + j] = zyx[3 * j + i];
}

void scene_homography(double H[9], const scene_t *s, int view)
{
    double R[9];
    const double *T = s->T[view];
    int i;
    scene_rotation(R, s, view);
    for (i = 0; i < 3; i++) {
        double k = i == 0 ? s->cam.fx : i == 1 ? s->cam.fy : 1.0;
        double o = i == 0 ? s->cam.u0 : i == 1 ? s->cam.v0 : 0.0;
        H[3 * i] = k * R[3 * i] + o * R[6];
        H[3 * i + 1] = k * R[3 * i + 1] + o * R[7];
        H[3 * i + 2] = k * T[i] + o * T[2];
    }
}

void scene_vertex(double p[3], const scene_t *s, int vertex)
{
    static const double sx[4] = {-1, -1, 1, 1}, sy[4] = {1, -1, -1, 1};
    p[0] = 0.5 * s->bc * sx[vertex & 3];
    p[1] = 0.5 * s->ab * sy[vertex & 3];
    p[2] = 0.0;
}

rectcal_status_t scene_project(double *ud, double *vd, double *u, double *v, const scene_t *s,
                               int view, const double p[3])
{
    double R[9], c[3];
    int i;
    scene_rotation(R, s, view);
    for (i = 0; i < 3; i++)
        c[i] = R[3 * i] * p[0] + R[3 * i + 1] * p[1] + R[3 * i + 2] * p[2] + s->T[view][i];
    if (!(c[2] > 0.0))
        return RECTCAL_ERR_ARGUMENT;
    *u = s->cam.fx * c[0] / c[2] + s->cam.u0;
    *v = s->cam.fy * c[1] / c[2] + s->cam.v0;
    return rectcal_distort(ud, vd, &s->cam, &s->dist, *u, *v, s->inverse);
}

void scene_rng_seed(scene_rng_t *r, uint64_t seed)
{
    r->state = seed;
}

static uint64_t rng_next(scene_rng_t *r)
{
    uint64_t z = (r->state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

double scene_rng_uniform(scene_rng_t *r)
{
    return (double)(rng_next(r) >> 11) * (1.0 / 9007199254740992.0);
}

double scene_rng_gauss(scene_rng_t *r)
{
    /* Box-Muller; u1 in (0, 1] keeps the log finite. */
    double u1 = 1.0 - scene_rng_uniform(r), u2 = scene_rng_uniform(r);
    return sqrt(-2.0 * log(u1)) * cos(2.0 * 3.14159265358979323846 * u2);
}

static double noise_draw(const scene_t *s, scene_rng_t *rng)
{
    switch (s->noise) {
    case SCENE_NOISE_UNIFORM:
        return s->noise_px * (2.0 * scene_rng_uniform(rng) - 1.0);
    case SCENE_NOISE_GAUSSIAN:
        return s->noise_px * scene_rng_gauss(rng);
    default:
        return 0.0;
    }
}

rectcal_status_t scene_sample_view(rectcal_view_t *view, double *pts, const scene_t *s, int i,
                                   scene_rng_t *rng)
{
    int n = s->points_per_side, side, j;
    if (n < 2 || i < 0 || i >= s->n_views)
        return RECTCAL_ERR_ARGUMENT;
    for (side = 0; side < 4; side++) {
        double a[3], b[3];
        double *out = pts + 2 * (size_t)side * (size_t)n;
        scene_vertex(a, s, side);
        scene_vertex(b, s, (side + 1) & 3);
        for (j = 0; j < n; j++) {
            double t = (double)j / (double)(n - 1), p[3], u, v;
            rectcal_status_t st;
            p[0] = a[0] + t * (b[0] - a[0]);
            p[1] = a[1] + t * (b[1] - a[1]);
            p[2] = 0.0;
            st = scene_project(&out[2 * j], &out[2 * j + 1], &u, &v, s, i, p);
            if (st != RECTCAL_OK)
                return st;
            out[2 * j] += noise_draw(s, rng);
            out[2 * j + 1] += noise_draw(s, rng);
        }
        view->pts[side] = out;
        view->n[side] = n;
    }
    return RECTCAL_OK;
}
