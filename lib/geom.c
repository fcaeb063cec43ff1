/*
 * geom.c: plane-geometry primitives (geom.h): homogeneous lines and
 * points, and the total-least-squares line fit.
 */
#include <math.h>

#include "geom.h"

void rectcal_geom_cross3(double out[3], const double a[3], const double b[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

int rectcal_geom_line_normalise(double line[3])
{
    double n = hypot(line[0], line[1]);
    if (!(n > 0.0))
        return 0;
    line[0] /= n;
    line[1] /= n;
    line[2] /= n;
    return 1;
}

int rectcal_geom_line_through(double line[3], double u1, double v1, double u2, double v2)
{
    /* (u1, v1, 1) x (u2, v2, 1), written out so the normal is exact. */
    line[0] = v1 - v2;
    line[1] = u2 - u1;
    line[2] = u1 * v2 - u2 * v1;
    if (!rectcal_geom_line_normalise(line)) {
        line[0] = line[1] = line[2] = 0.0;
        return 0;
    }
    return 1;
}

int rectcal_geom_meet(double *u, double *v, const double l1[3], const double l2[3])
{
    double a[3] = {l1[0], l1[1], l1[2]}, b[3] = {l2[0], l2[1], l2[2]}, p[3];
    if (!rectcal_geom_line_normalise(a) || !rectcal_geom_line_normalise(b))
        return 0;
    rectcal_geom_cross3(p, a, b);
    /* |w| is the sine of the angle between the lines; |(x, y)| / |w| is
     * the distance of the meet from the origin. */
    if (!(fabs(p[2]) > 1e-12 * hypot(p[0], p[1])) || p[2] == 0.0)
        return 0;
    *u = p[0] / p[2];
    *v = p[1] / p[2];
    return 1;
}

rectcal_status_t rectcal_geom_fit_moments(rectcal_line_fit_t *fit, int n, double cu, double cv,
                                          double suu, double suv, double svv)
{
    double half_tr, half_diff, root, big, small, det, nu, nv, len;

    if (!isfinite(cu) || !isfinite(cv) || !isfinite(suu) || !isfinite(suv) || !isfinite(svv))
        return RECTCAL_ERR_NONFINITE;
    if (n < 2)
        return RECTCAL_ERR_COLLINEAR;

    /* Eigenvalues of [[suu, suv], [suv, svv]]: half_tr +- root. */
    half_tr = 0.5 * (suu + svv);
    half_diff = 0.5 * (suu - svv);
    root = hypot(half_diff, suv);
    big = half_tr + root;
    if (!(big > 0.0))
        return RECTCAL_ERR_COLLINEAR;
    /* small = det / big keeps its relative accuracy when small << big
     * (half_tr - root would cancel). */
    det = suu * svv - suv * suv;
    small = det / big;
    if (small < 0.0)
        small = 0.0;

    /* Normal = eigenvector of the small eigenvalue: (S - small I) n = 0.
     * Row 1 gives n ~ (-suv, suu - small), row 2 n ~ (svv - small, -suv);
     * take the row whose diagonal is the larger (no cancellation). */
    if (suu >= svv) {
        nu = -suv;
        nv = suu - small;
    } else {
        nu = svv - small;
        nv = -suv;
    }
    len = hypot(nu, nv);
    if (!(len > 0.0))
        return RECTCAL_ERR_COLLINEAR; /* isotropic scatter: no direction is a line */
    nu /= len;
    nv /= len;

    fit->line[0] = nu;
    fit->line[1] = nv;
    fit->line[2] = -(nu * cu + nv * cv);
    fit->cu = cu;
    fit->cv = cv;
    fit->ss_res = small;
    fit->ss_along = big;
    fit->n = n;
    return RECTCAL_OK;
}

rectcal_status_t rectcal_geom_fit_line(rectcal_line_fit_t *fit, const double *pts, int n)
{
    double su = 0.0, sv = 0.0, cu, cv, suu = 0.0, suv = 0.0, svv = 0.0, ss = 0.0;
    rectcal_status_t st;
    int i;
    if (n < 2)
        return RECTCAL_ERR_COLLINEAR;
    for (i = 0; i < n; i++) {
        su += pts[2 * i];
        sv += pts[2 * i + 1];
    }
    cu = su / n;
    cv = sv / n;
    for (i = 0; i < n; i++) {
        double du = pts[2 * i] - cu, dv = pts[2 * i + 1] - cv;
        suu += du * du;
        suv += du * dv;
        svv += dv * dv;
    }
    st = rectcal_geom_fit_moments(fit, n, cu, cv, suu, suv, svv);
    if (st != RECTCAL_OK)
        return st;
    /* Third pass: the residual sum straight from the points. The normal is
     * accurate to a few ulps (its eigenvalue gap is the whole spread), the
     * moments' det / big is not when the line is oblique to the axes. */
    for (i = 0; i < n; i++) {
        double d = fit->line[0] * (pts[2 * i] - cu) + fit->line[1] * (pts[2 * i + 1] - cv);
        ss += d * d;
    }
    fit->ss_res = ss;
    return RECTCAL_OK;
}

double rectcal_geom_line_dist(const double line[3], double u, double v)
{
    return line[0] * u + line[1] * v + line[2];
}

double rectcal_geom_fit_angle_sigma(const rectcal_line_fit_t *fit)
{
    if (fit->n <= 2 || !(fit->ss_along > 0.0))
        return 0.0;
    return sqrt(fit->ss_res / (fit->n - 2) / fit->ss_along);
}

double rectcal_geom_lines_sin(const double l1[3], const double l2[3])
{
    double n1 = hypot(l1[0], l1[1]), n2 = hypot(l2[0], l2[1]);
    if (!(n1 > 0.0) || !(n2 > 0.0))
        return 0.0;
    return fabs(l1[0] * l2[1] - l1[1] * l2[0]) / (n1 * n2);
}

double rectcal_geom_orient(const double p[2], const double q[2], const double r[2])
{
    return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]);
}

