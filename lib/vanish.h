/*
 * vanish.h (internal to librectcal): the per-view vanishing geometry of
 * one rectangle (METHOD.md §3) and the diagonal constraint d(C) (§4).
 *
 * Works in whatever pixel frame the vertices are given in: square-pixel
 * coordinates (v multiplied by lambda) for the known-pixel-ratio solve,
 * raw pixels for the unknown-ratio solve of §6.
 */
#ifndef RECTCAL_VANISH_H
#define RECTCAL_VANISH_H

#include "rectcal/core.h"

typedef struct {
    double F[2];   /* vanishing point of AB and CD, pixels */
    double S[2];   /* vanishing point of AD and BC, pixels */
    double M[2];   /* (F + S) / 2: centre of the sphere of diameter FS */
    double R;      /* |F - S| / 2, pixels */
    double t[2];   /* (F - S) / |F - S| */
    double L;      /* |x|: distance from M of the diagonal vanishing point inside the circle */
    int s;         /* sign of x along t: +1 on F's side (the paper's S_L = 1), +1 at x = 0 */
    double e[2];   /* s t */
    /* d(C) = (P Cb + Q) / (D Cb + E), Cb = s C (METHOD.md §6 notation) */
    double P, Q, D, E;
} rectcal_vanish_t;

/*
 * Geometry of the quadrilateral q = A, B, C, D (pixels), METHOD.md §3:
 * F = AB x CD, S = AD x BC, the vanishing line l = F x S, the diagonal
 * vanishing points G = l x AC and H = l x BD (harmonic conjugates of F and
 * S: g h = R^2, so exactly one lies inside the circle of diameter FS).
 * Returns RECTCAL_OK; RECTCAL_ERR_PARALLEL_SIDES with *bad_pair 0 (AB/CD)
 * or 1 (BC/DA) when a pair of opposite sides is parallel to working
 * precision (its vanishing point at infinity); RECTCAL_ERR_DEGENERATE_QUAD
 * when the vertices do not span a quadrilateral (coincident vertices, a
 * diagonal on the vanishing line); RECTCAL_ERR_NONFINITE for non-finite input.
 */
rectcal_status_t rectcal_vanish_from_quad(rectcal_vanish_t *g, int *bad_pair,
                                          const double q[4][2]);

/*
 * The foot of the principal point on the vanishing direction (METHOD.md
 * §4, paper Theorem 2, eqs. 16-20): c lies on e . (c - M) = d(C),
 *   d(C) = (Cb (L^2 + R^2) + 2 R L) / (2 Cb L + R + L^2 / R),  Cb = s C.
 * Defined for |C| < 1, where the denominator is >= (R - L)^2 / R > 0.
 * *dd_dC (may be NULL) gets the derivative in C.
 */
double rectcal_vanish_d(const rectcal_vanish_t *g, double C, double *dd_dC);

/* The C with d(C) = d (d is a Moebius map of Cb); returns 0 when d is the
 * map's pole value (no finite C), 1 otherwise. |C| may come out >= 1. */
int rectcal_vanish_d_inverse(double *C, const rectcal_vanish_t *g, double d);

#endif /* RECTCAL_VANISH_H */
