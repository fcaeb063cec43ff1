/*
 * edgefit.h (internal to librectcal): the sub-pixel position of a straight
 * step edge where it crosses a short patch of pixel columns (or rows), by
 * fitting a blurred-step model to the pixels themselves.
 *
 * Why columns and rows rather than profiles along the edge normal: a
 * profile along the normal has to interpolate the image, and bilinear
 * interpolation of a sharp edge moves it by up to a few hundredths of a
 * pixel depending on the sub-pixel phase. A pixel column crosses the edge
 * at some angle, but its samples are exact, and the crossing point (t, e)
 * it measures lies on the edge itself: the reported point is a point of
 * the edge curve, whatever the angle. The along-column blur is the edge's
 * blur divided by the cosine of that angle; the position is unbiased.
 *
 * The model, for the pixel at along-axis offset j (column t + j) and cross
 * coordinate y (row):
 *
 *     I(j, y) = a + b Phi((y - e - slope j) / sigma),
 *     Phi(z)  = (1 + erf(z / sqrt 2)) / 2,
 *
 * a Gaussian-blurred step of height b (signed: b > 0 brighter at larger
 * y) crossing the centre column at e. Pixel integration (a box of width 1)
 * convolved with a Gaussian blur is close to a wider Gaussian and, being
 * symmetric, leaves e unbiased. a, b, e and sigma are fitted by
 * Gauss-Newton with Levenberg damping over (2 half_width + 1) columns of
 * (2 half_len + 1) pixels; slope (the edge's d cross / d t, from the
 * caller's prediction) is held fixed. Its error shifts the outer columns
 * by +-delta in opposite directions, so to first order it cancels in e.
 *
 * Pure function of the image; no state, no allocation.
 */
#ifndef RECTCAL_EDGEFIT_H
#define RECTCAL_EDGEFIT_H

#include "rectcal/core.h"

/* The largest patch: (2 * 2 + 1) columns of (2 * 24 + 1) pixels. */
#define RECTCAL_EDGEFIT_MAX_HALF_WIDTH 2
#define RECTCAL_EDGEFIT_MAX_HALF_LEN 24

typedef struct {
    int axis;       /* 0: columns (t = x, the cross coordinate is y); 1: rows (t = y, cross x) */
    int t;          /* centre column (axis 0) or row (axis 1), pixels */
    int half_width; /* columns t - half_width .. t + half_width; 0..2 */
    int half_len;   /* pixels each side of the predicted crossing; 2..24 */
    double pred;    /* predicted crossing on the centre column, cross coordinate, pixels */
    double slope;   /* d cross / d t of the edge near t */
    double sigma0;  /* starting blur, pixels along the column; e.g. 1 */
} rectcal_edgefit_query_t;

typedef struct {
    double e;     /* crossing on the centre column, cross coordinate, pixels */
    double sigma; /* blur along the column, pixels */
    double a;     /* grey level far on the low-cross side */
    double b;     /* step height, grey levels, signed: > 0 brighter towards larger cross */
    double rms;   /* residual rms, grey levels */
    int iterations;
} rectcal_edgefit_t;

/*
 * Fits the model above. RECTCAL_OK with *out filled when the fit
 * converged with the crossing inside the patch (at least 1 px from its
 * ends) and a blur below the patch half length (sigma is held at 0.3 px
 * or more: what one pixel's width alone gives);
 * RECTCAL_ERR_ARGUMENT for a query out of range or a patch reaching past
 * the image; RECTCAL_ERR_NOT_FOUND when the pixels hold no such edge (flat
 * patch, no convergence, crossing outside). Callers check the sign and the
 * size of b themselves.
 */
rectcal_status_t rectcal_edgefit(rectcal_edgefit_t *out, const rectcal_image_t *img,
                                 const rectcal_edgefit_query_t *q);

#endif /* RECTCAL_EDGEFIT_H */
