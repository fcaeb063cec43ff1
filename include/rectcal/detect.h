/*
 * rectcal/detect.h: find the rectangle in a gray frame, with sub-pixel
 * edge points along each side, ready for the solver.
 *
 *   size_t n = rectcal_detector_size(max_width, max_height);
 *   rectcal_detector_t *d = rectcal_detector_init(mem, n, max_width, max_height);
 *   rectcal_detect_params_t p = rectcal_detect_params_default();
 *   rectcal_detect(d, &det, &image, &p);    // det.view points into d's memory
 *
 * The detector never copies or allocates: the image is read in place
 * (any row stride and pixel step) and everything per frame lives in the
 * workspace sized at init. det.view stays valid until the next call.
 */
#ifndef RECTCAL_DETECT_H
#define RECTCAL_DETECT_H

#include "rectcal/core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The most edge points the detector reports on one side. */
#define RECTCAL_DETECT_MAX_POINTS_PER_SIDE 1024

typedef enum {
    RECTCAL_POLARITY_AUTO = 0,       /* either; the stronger candidate wins */
    RECTCAL_POLARITY_BRIGHT_ON_DARK, /* a sheet of paper on a darker desk, a screen */
    RECTCAL_POLARITY_DARK_ON_BRIGHT  /* the inner edge of a dark frame printed on white */
} rectcal_polarity_t;

typedef struct {
    rectcal_polarity_t polarity; /* RECTCAL_POLARITY_AUTO */
    double min_area_frac;        /* smallest quad area, fraction of the image (or ROI); 0.02 */
    double min_aspect;           /* smallest image-side ratio accepted; 0.2 */
    double max_aspect;           /* largest; 5 */
    int roi_x, roi_y, roi_w, roi_h; /* region of interest, pixels; roi_w = 0: whole image */
    double min_contrast;         /* grey levels across the edge; 20 */
    double max_blur_px;          /* edge blur sigma above which the frame is "blurred"; 3 */
    int border_margin_px;        /* a vertex closer than this to the border is "cut"; 2 */
    int points_per_side;         /* edge points sampled per side, <= RECTCAL_DETECT_MAX_POINTS_PER_SIDE; 100 */
} rectcal_detect_params_t;

rectcal_detect_params_t rectcal_detect_params_default(void);

typedef struct {
    double contrast;        /* grey levels between the two sides of the edge */
    double straightness_px; /* rms residual of the edge points to a smooth side curve */
    double coverage;        /* fraction of the side lengths that carry points, 0..1 */
    double blur_px;         /* estimated edge blur sigma */
    double total;           /* combined quality, 0..1 */
} rectcal_detect_score_t;

typedef struct {
    rectcal_status_t status; /* RECTCAL_OK or NOT_FOUND, MULTIPLE, CUT_BY_BORDER, BLURRED, ... */
    double quad[4][2];       /* A, B, C, D, pixels */
    rectcal_view_t view;     /* sub-pixel edge points per side, in the detector's memory */
    rectcal_detect_score_t score;
    int n_candidates;        /* quads that passed the geometric tests */
} rectcal_detection_t;

typedef struct rectcal_detector rectcal_detector_t;

size_t rectcal_detector_size(int max_width, int max_height);
rectcal_detector_t *rectcal_detector_init(void *mem, size_t size, int max_width,
                                          int max_height);
rectcal_status_t rectcal_detect(rectcal_detector_t *det, rectcal_detection_t *out,
                                const rectcal_image_t *image,
                                const rectcal_detect_params_t *params);

#ifdef __cplusplus
}
#endif

#endif /* RECTCAL_DETECT_H */
