/*
 * geom.h (internal to librectcal): small plane-geometry primitives the
 * solver, the detector and the refinement share.
 *
 * Conventions:
 *   - A point is (u, v) in pixels; a homogeneous point is (x, y, w) with
 *     (u, v) = (x/w, y/w); w = 0 is a point at infinity (a direction).
 *   - A line is (a, b, c) with a u + b v + c = 0. A *normalised* line has
 *     a^2 + b^2 = 1, so a u + b v + c is the signed distance of (u, v) to it
 *     (positive on the side the normal (a, b) points to).
 *   - The line through two homogeneous points is their cross product, and
 *     the meet of two lines is theirs (projective duality).
 *
 * Everything is a pure function: no state, no allocation.
 */
#ifndef RECTCAL_GEOM_H
#define RECTCAL_GEOM_H

#include "rectcal/core.h"

/* out = a x b (3-vectors; out may alias neither input). */
void rectcal_geom_cross3(double out[3], const double a[3], const double b[3]);

/* Homogeneous line through (u1, v1) and (u2, v2), normalised when the
 * points differ; returns 0 when they coincide (line left all zero), 1 otherwise. */
int rectcal_geom_line_through(double line[3], double u1, double v1, double u2, double v2);

/* Scales line so that a^2 + b^2 = 1; returns 0 (line unchanged) when a = b = 0. */
int rectcal_geom_line_normalise(double line[3]);

/*
 * Inhomogeneous meet of two lines: (*u, *v) = l1 x l2 dehomogenised.
 * Returns 0 when the lines are parallel to working precision, i.e. when
 * |w| <= 1e-12 |(x, y)| for the homogeneous meet (x, y, w) of the two
 * normalised lines (an angle of 1e-12 rad, a meet beyond 1e12 line-units
 * of the origin); *u, *v are then left unchanged.
 */
int rectcal_geom_meet(double *u, double *v, const double l1[3], const double l2[3]);

/*
 * Total-least-squares line fit (orthogonal regression).
 *
 * For points p_i with centroid m and scatter S = sum (p_i - m)(p_i - m)^T,
 * the line minimising sum_i dist(p_i, line)^2 passes through m with normal
 * the eigenvector of S's smaller eigenvalue; that eigenvalue is the minimum
 * sum of squared orthogonal residuals.
 */
typedef struct {
    double line[3];   /* normalised (a, b, c) */
    double cu, cv;    /* centroid, pixels */
    double ss_res;    /* sum of squared orthogonal residuals, px^2 (smaller eigenvalue) */
    double ss_along;  /* scatter along the line, px^2 (larger eigenvalue) */
    int n;            /* points */
} rectcal_line_fit_t;

/*
 * Fits from the centred moments of n points: the centroid (cu, cv) and
 * the scatter sums suu = sum (u - cu)^2, suv = sum (u - cu)(v - cv),
 * svv = sum (v - cv)^2. Callers that transform points on the fly (e.g. a
 * distortion correction) compute the moments themselves and share the
 * eigen-decomposition here. The smaller eigenvalue is formed as
 * det / larger; it keeps its relative accuracy only when the moments are
 * taken in a frame roughly aligned with the line (suv and svv small):
 * for an oblique line suu svv - suv^2 cancels, and ss_res is accurate
 * only to ~1e-16 ss_along. The direction is accurate either way.
 * Returns RECTCAL_ERR_COLLINEAR when the points coincide (ss_along == 0),
 * scatter isotropically (no direction is preferred) or n < 2;
 * RECTCAL_ERR_NONFINITE for non-finite moments.
 */
rectcal_status_t rectcal_geom_fit_moments(rectcal_line_fit_t *fit, int n, double cu, double cv,
                                          double suu, double suv, double svv);

/* Fit of pts ((n,2) pixels, interleaved u, v) in three passes: centroid,
 * centred sums, then ss_res summed from the points' own residuals, so it
 * keeps its relative accuracy at any orientation. Errors as above. */
rectcal_status_t rectcal_geom_fit_line(rectcal_line_fit_t *fit, const double *pts, int n);

/* Signed distance of (u, v) to a normalised line. */
double rectcal_geom_line_dist(const double line[3], double u, double v);

/*
 * One-sigma uncertainty of the fitted line's direction, radians, from
 * its own residuals: sigma_res / sqrt(ss_along), with
 * sigma_res^2 = ss_res / (n - 2) (0 for n <= 2: two points fit exactly).
 * Used to tell "parallel in the image" from "meets far away".
 */
double rectcal_geom_fit_angle_sigma(const rectcal_line_fit_t *fit);

/* Sine of the angle between two lines' directions, |a1 b2 - a2 b1| for
 * normalised lines: 0 parallel, 1 perpendicular. */
double rectcal_geom_lines_sin(const double l1[3], const double l2[3]);

/* Twice the signed area of triangle (p, q, r): > 0 when counter-clockwise
 * in (u, v) axes (clockwise on screen, v down). */
double rectcal_geom_orient(const double p[2], const double q[2], const double r[2]);

#endif /* RECTCAL_GEOM_H */
