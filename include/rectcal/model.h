/*
 * rectcal/model.h: the camera and distortion model (METHOD.md §2).
 *
 * Correction (distorted -> ideal) is the paper's polynomial, closed form.
 * Distortion (ideal -> distorted) inverts it along the radius, by Newton's
 * method inside the domain where the correction is monotonic, or by the
 * paper's 15-step fixed point (eqs. 7-9) when reproducing its simulation.
 */
#ifndef RECTCAL_MODEL_H
#define RECTCAL_MODEL_H

#include "rectcal/core.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    RECTCAL_INVERSE_NEWTON = 0, /* Newton to |step| < 1e-14, domain-checked */
    RECTCAL_INVERSE_PAPER15     /* the paper's 15 fixed-point steps, unchecked */
} rectcal_inverse_t;

/* Distorted pixel (ud, vd) -> ideal pixel (*u, *v), paper eq. 6. */
void rectcal_correct(double *u, double *v, const rectcal_camera_t *cam,
                     const rectcal_distortion_t *dist, double ud, double vd);

/* Ideal pixel (u, v) -> distorted pixel (*ud, *vd).
 * RECTCAL_ERR_DISTORTION_DOMAIN when no distorted radius inside the
 * monotonic domain 1 + 3 k1 r^2 + 5 k2 r^4 > 0 maps to the point. */
rectcal_status_t rectcal_distort(double *ud, double *vd, const rectcal_camera_t *cam,
                                 const rectcal_distortion_t *dist, double u, double v,
                                 rectcal_inverse_t method);

#ifdef __cplusplus
}
#endif

#endif /* RECTCAL_MODEL_H */
