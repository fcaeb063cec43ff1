/*
 * rectcal/opencv.h: the paper's distortion restated in OpenCV's models.
 *
 * The paper corrects (distorted -> ideal, METHOD.md §2); OpenCV distorts
 * (ideal -> distorted, cv::projectPoints). Converting one into the other is
 * a fit, not a renaming. In normalised coordinates x = (u - u0)/fx,
 * y = (v - v0)/fy, with r the ideal radius, OpenCV's radial model is
 *
 *   x_d = x (1 + k1 r^2 + k2 r^4 + k3 r^6) / (1 + k4 r^2 + k5 r^4 + k6 r^6)
 *
 * (tangential p1 = p2 = 0: the paper's model is radial about (u0, v0)).
 *   plumb_bob:            k4 = k5 = k6 = 0; coefficients k1 k2 p1 p2 k3;
 *   rational_polynomial:  all six; coefficients k1 k2 p1 p2 k3 k4 k5 k6.
 *
 * The fit covers the whole frame: it minimises the largest distance, in
 * distorted pixels, between the paper's distorted point and OpenCV's
 * projection of the same ideal point, over every point of the frame. Each
 * fit reports how faithful it is: the largest and rms deviation over the
 * frame in distorted pixels (what cv::projectPoints gets wrong), and the
 * largest in ideal pixels (what an exact cv::undistortPoints gets wrong).
 * Outside the frame the fitted polynomials are extrapolations (see
 * r_monotonic).
 *
 * How faithful, for the paper's camera (800x600, f = 600, its farthest
 * corner 0.92 focal lengths from the principal point): plumb_bob is within
 * 0.014 px for |k1| <= 0.1 and degrades fast beyond (0.14 px at the
 * paper's k = (0.25, 0.04)); with the corner at 1.0 focal lengths,
 * k1 = -0.1 already costs 0.024 px, and wider fields of view need
 * rational_polynomial sooner. rational_polynomial is within 1e-5 px over
 * the paper's k range (k1 <= 0.25, k2 <= 0.04). The README has the tables
 * (tools/bench/bench_opencv_fit.c, `make bench`).
 *
 * Nothing here allocates and nothing is kept between calls: the fit needs
 * about 5.5 KB of stack (arm-none-eabi-gcc -O2 -fstack-usage, Cortex-M4:
 * rectcal_opencv_fit 1.2 KB + the minimax 2.2 KB + LM 1.7 KB) and takes
 * a few milliseconds per form on a desktop core. Reentrant.
 */
#ifndef RECTCAL_OPENCV_H
#define RECTCAL_OPENCV_H

#include "rectcal/core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* X(ENUM, name as OpenCV/ROS spell it, number of coefficients) */
#define RECTCAL_OPENCV_FORM_LIST(X)                                            \
    X(RECTCAL_OPENCV_PLUMB_BOB, "plumb_bob", 5)                                \
    X(RECTCAL_OPENCV_RATIONAL, "rational_polynomial", 8)

#define RECTCAL_OPENCV_FORM_ENUM_(e, name, n) e,
typedef enum {
    RECTCAL_OPENCV_FORM_LIST(RECTCAL_OPENCV_FORM_ENUM_) RECTCAL_OPENCV_FORM_COUNT
} rectcal_opencv_form_t;
#undef RECTCAL_OPENCV_FORM_ENUM_

#define RECTCAL_OPENCV_MAX_COEFFS 8

/* The tolerance the tools use to choose a form when the user gives none:
 * well below the edge-point noise of a good calibration (0.05-0.2 px), and
 * the accuracy plumb_bob reaches for |k1| <= 0.1 at ordinary fields of view. */
#define RECTCAL_OPENCV_DEFAULT_TOL_PX 0.02

/* "plumb_bob", "rational_polynomial"; "unknown" out of range. */
const char *rectcal_opencv_form_name(rectcal_opencv_form_t form);
/* 5, 8; 0 out of range. */
int rectcal_opencv_form_coeffs(rectcal_opencv_form_t form);

typedef struct {
    int check_grid;     /* deviation samples across the longer image side (the
                         * other in proportion), 8..4096: 256 puts them 3 px apart
                         * on an 800 px frame, where the smooth radial error
                         * changes by far less than its own size; 256 */
    int minimax_rounds; /* reweighting rounds that turn the least-squares fit into
                         * the one with the smallest largest error (0: least
                         * squares over the radii); 100 halve the largest error */
    int lm_iterations;  /* Levenberg-Marquardt iterations of the rational model's
                         * least-squares start; 50 */
} rectcal_opencv_params_t;

rectcal_opencv_params_t rectcal_opencv_params_default(void);

typedef struct {
    rectcal_opencv_form_t form;
    int n_coeffs;                             /* 5 or 8 */
    double coeffs[RECTCAL_OPENCV_MAX_COEFFS]; /* k1 k2 p1 p2 k3 [k4 k5 k6], OpenCV's order */
    double max_px;           /* largest |paper - OpenCV| over the image, distorted pixels */
    double rms_px;           /* rms of the same over the image (area-weighted) */
    double max_undistort_px; /* largest |paper correction - exact inverse of OpenCV's
                              * model| over the image, ideal pixels */
    double r_max;            /* largest ideal normalised radius in the image */
    int monotonic;           /* 1: OpenCV's radius increases with the ideal radius over
                              * the image (undistortion is unique); a form with 0 must
                              * not be used */
    double r_monotonic;      /* the ideal normalised radius (up to 2 r_max) up to which
                              * it increases and has no pole: points projected from
                              * beyond it are garbage. A strong lens's correction folds
                              * just outside the frame; the fit inherits that. */
} rectcal_opencv_fit_t;

/*
 * Fit one form for a camera (fx, fy, u0, v0), the paper's correction model
 * dist and width x height frames (pixel centres 0..width-1, the fit covers
 * the pixels' outer edges -0.5..width-0.5).
 * RECTCAL_OK; RECTCAL_ERR_ARGUMENT (null, size < 2, fx or fy <= 0, grid out
 * of range 8..4096); RECTCAL_ERR_NONFINITE; RECTCAL_ERR_DISTORTION_DOMAIN
 * when the paper's correction folds over inside the image (its derivative
 * 1 + 3 k1 r^2 + 5 k2 r^4 reaches 0), so no OpenCV model can match it.
 * params may be NULL for the defaults. On error *fit is zeroed.
 */
rectcal_status_t rectcal_opencv_fit(rectcal_opencv_fit_t *fit, rectcal_opencv_form_t form,
                                    const rectcal_camera_t *cam,
                                    const rectcal_distortion_t *dist, int width, int height,
                                    const rectcal_opencv_params_t *params);

/*
 * The policy: the form whose max_px is within tol_px, plumb_bob when it is
 * (fewer terms, what every reader supports), else rational_polynomial when
 * it is; when neither meets it, the more faithful monotonic one, and
 * *meets = 0 (meets may be NULL). fits[] is indexed by form.
 */
rectcal_opencv_form_t rectcal_opencv_choose(int *meets,
                                            const rectcal_opencv_fit_t fits[RECTCAL_OPENCV_FORM_COUNT],
                                            double tol_px);

/*
 * OpenCV's projection of an ideal pixel (u, v) with a fitted form (the
 * zero-skew, p1 = p2 = 0 case of cv::projectPoints): the distorted pixel.
 */
void rectcal_opencv_distort(double *ud, double *vd, const rectcal_camera_t *cam,
                            const rectcal_opencv_fit_t *fit, double u, double v);

#ifdef __cplusplus
}
#endif

#endif /* RECTCAL_OPENCV_H */
