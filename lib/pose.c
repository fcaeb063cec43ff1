/*
 * pose.c: pose from vanishing points and two vertices (pose.h, METHOD.md §8).
 */
#include <math.h>

#include "geom.h"
#include "linalg.h"
#include "pose.h"

#define RAD_TO_DEG (180.0 / 3.14159265358979323846)

/* K^-1 of a homogeneous pixel point (x, y, w). */
static void back_project(double out[3], const rectcal_camera_t *cam, const double p[3])
{
    out[0] = (p[0] - cam->u0 * p[2]) / cam->fx;
    out[1] = (p[1] - cam->v0 * p[2]) / cam->fy;
    out[2] = p[2];
}

static int normalise3(double v[3])
{
    double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (!(n > 0.0) || !isfinite(n))
        return 0;
    v[0] /= n;
    v[1] /= n;
    v[2] /= n;
    return 1;
}

/* Vanishing direction of the lines p0 p1 and p3 p2 (homogeneous meet). */
static int vanishing_dir(double dir[3], const rectcal_camera_t *cam, const double p0[2],
                         const double p1[2], const double p3[2], const double p2[2])
{
    double l1[3], l2[3], h[3];
    if (!rectcal_geom_line_through(l1, p0[0], p0[1], p1[0], p1[1]) ||
        !rectcal_geom_line_through(l2, p3[0], p3[1], p2[0], p2[1]))
        return 0;
    rectcal_geom_cross3(h, l1, l2); /* may be at infinity: w = 0 is fine here */
    back_project(dir, cam, h);
    return normalise3(dir);
}

/* Sign of r so that q1 - q0 = rho r with q0 = s0 a, q1 = s1 b, s0, s1 > 0:
 * least squares of s1 b - s0 a = r; flip r when the depths come out negative. */
static int orient_dir(double r[3], const double a[3], const double b[3])
{
    double m[6], y[3], x[2];
    int i;
    for (i = 0; i < 3; i++) {
        m[2 * i] = b[i];
        m[2 * i + 1] = -a[i];
        y[i] = r[i];
    }
    if (rectcal_la_lstsq(x, NULL, m, y, 3, 2) != 0)
        return 0;
    if (x[0] + x[1] < 0.0)
        for (i = 0; i < 3; i++)
            r[i] = -r[i];
    return 1;
}

rectcal_status_t rectcal_pose_from_quad(rectcal_pose_t *pose, double *tilt_deg,
                                        const double quad[4][2], const rectcal_camera_t *cam,
                                        double mu)
{
    double r1[3], r2[3], r3[3], m[6], q[6], a[3], b[3], d[3], h[3];
    double sys[6], rhs[3], s[2];
    int i;

    if (!(mu > 0.0) || !isfinite(mu))
        return RECTCAL_ERR_DEGENERATE_QUAD;
    /* F: AB x CD (direction of x), S: AD x BC (direction of y). */
    if (!vanishing_dir(r1, cam, quad[0], quad[1], quad[3], quad[2]) ||
        !vanishing_dir(r2, cam, quad[0], quad[3], quad[1], quad[2]))
        return RECTCAL_ERR_DEGENERATE_QUAD;
    /* Rays to A, B and D. */
    h[2] = 1.0;
    h[0] = quad[0][0];
    h[1] = quad[0][1];
    back_project(a, cam, h);
    h[0] = quad[1][0];
    h[1] = quad[1][1];
    back_project(b, cam, h);
    h[0] = quad[3][0];
    h[1] = quad[3][1];
    back_project(d, cam, h);
    if (!orient_dir(r1, a, b) || !orient_dir(r2, a, d))
        return RECTCAL_ERR_DEGENERATE_QUAD;

    for (i = 0; i < 3; i++) {
        m[2 * i] = r1[i];
        m[2 * i + 1] = r2[i];
    }
    if (rectcal_la_polar32(q, m) != 0)
        return RECTCAL_ERR_DEGENERATE_QUAD;
    for (i = 0; i < 3; i++) {
        r1[i] = q[2 * i];
        r2[i] = q[2 * i + 1];
    }
    rectcal_geom_cross3(r3, r1, r2);

    /* s_A a - s_B b = -r1 (A at the origin, B = A + r1). */
    for (i = 0; i < 3; i++) {
        sys[2 * i] = a[i];
        sys[2 * i + 1] = -b[i];
        rhs[i] = -r1[i];
    }
    if (rectcal_la_lstsq(s, NULL, sys, rhs, 3, 2) != 0 || !(s[0] > 0.0) || !(s[1] > 0.0))
        return RECTCAL_ERR_DEGENERATE_QUAD;
    for (i = 0; i < 3; i++) {
        pose->T_cam_rect[i] = 0.5 * (s[0] * a[i] + (s[1] * b[i] - r1[i]));
        pose->R_cam_rect[3 * i] = r1[i];
        pose->R_cam_rect[3 * i + 1] = r2[i];
        pose->R_cam_rect[3 * i + 2] = r3[i];
    }
    /* Every vertex in front: A = T, B = T + r1, D = T + r2 / mu, C = B + r2 / mu. */
    {
        double zA = pose->T_cam_rect[2], zB = zA + r1[2], zD = zA + r2[2] / mu,
               zC = zB + r2[2] / mu;
        if (!(zA > 0.0 && zB > 0.0 && zC > 0.0 && zD > 0.0))
            return RECTCAL_ERR_DEGENERATE_QUAD;
    }
    *tilt_deg = acos(fabs(r3[2]) > 1.0 ? 1.0 : fabs(r3[2])) * RAD_TO_DEG;
    return RECTCAL_OK;
}
