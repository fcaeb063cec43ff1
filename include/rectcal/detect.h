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
 *
 * How it works (lib/detect.c has the details and the reasons):
 *   1. Segmentation, on a working image decimated so that its longer side
 *      is at most RECTCAL_DETECT_WORK_MAX_SIDE pixels: each pixel is
 *      bright, dark, or (where its neighbourhood has less contrast than
 *      min_contrast) unknown, by a local threshold halfway between the
 *      neighbourhood's minimum and maximum (as AprilTag's quad
 *      thresholding does).
 *   2. The outer boundary of every bright and every dark region (4-
 *      connected) is traced; boundaries enclosing at least min_area_frac of
 *      the image are simplified to polygons and read as four sides (short
 *      pieces between long sides are rounded corners and are left out).
 *   3. Each such quad is checked against the image with sub-pixel edge
 *      fits at a few points per side; the survivors are the candidates.
 *      A candidate inside another that covers at least nest_area_ratio of
 *      it is that one's inner edge (a printed frame, a screen in its
 *      bezel) and wins over it; smaller ones inside are its content.
 *   4. On the chosen quad each side is tracked at full resolution from its
 *      middle towards both corners: the next crossing is predicted from
 *      the last points, measured on a short patch of pixel columns (or
 *      rows) across the edge by fitting a blurred step (lib/edgefit.h), so
 *      the points follow sides bent by lens distortion. Tracking stops
 *      short of the corners (and of a rounding); each vertex is the meet of
 *      quadratic fits to the points of its two sides near it.
 *
 * Labels: A, B, C, D run clockwise on screen (v down); AB and CD are the
 * pair of opposite sides that is longer in the image, and A is the one of
 * its two candidate vertices nearer the image's top-left (smaller u + v).
 * The image cannot always tell which pair is longer on the rectangle
 * itself: the solver relabels views that disagree (3+ views), or pass the
 * aspect ratio when it is known.
 */
#ifndef RECTCAL_DETECT_H
#define RECTCAL_DETECT_H

#include "rectcal/core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The most edge points the detector reports on one side. */
#define RECTCAL_DETECT_MAX_POINTS_PER_SIDE 1024
/* Automatic decimation keeps the segmentation image's longer side at
 * most this many pixels (a 1280x720 frame is segmented at 640x360). */
#define RECTCAL_DETECT_WORK_MAX_SIDE 800

typedef enum {
    RECTCAL_POLARITY_AUTO = 0,       /* either; see the nesting rule above */
    RECTCAL_POLARITY_BRIGHT_ON_DARK, /* inside brighter than just outside: a sheet of paper
                                      * on a darker desk, a lit screen, the inner edge of a
                                      * dark frame printed on white (paper's Fig. 15) */
    RECTCAL_POLARITY_DARK_ON_BRIGHT  /* inside darker: a dark card on a light table, the
                                      * outer edge of a dark frame */
} rectcal_polarity_t;

typedef struct {
    rectcal_polarity_t polarity; /* RECTCAL_POLARITY_AUTO */

    /* Geometry accepted. Areas are fractions of the image (or of the ROI);
     * the aspect is the ratio of the longer pair of opposite image sides to
     * the shorter (mean lengths), >= 1 by construction. */
    double min_area_frac; /* smallest quad area; 0.02 (a 90x70 px quad in 640x480) */
    double min_aspect;    /* smallest image aspect accepted, >= 1; 1 */
    double max_aspect;    /* largest; 6 (a sheet seen almost edge on fails anyway) */

    /* Region of interest, pixels: only this part of the frame is searched
     * and read; the border rules below then apply to its border.
     * roi_w = 0 (or roi_h = 0): the whole image. */
    int roi_x, roi_y, roi_w, roi_h;

    /* Photometry. */
    double min_contrast; /* grey levels across an edge for it to count; 20. Lower finds
                          * fainter rectangles and more clutter. */
    double max_blur_px;  /* edge blur sigma (pixels, across the edge) above which the frame
                          * is RECTCAL_ERR_BLURRED; 2.5. Sharp focus gives 0.6-1.2. */

    /* Results. */
    int border_margin_px; /* a vertex nearer the image (ROI) border than this, or a region
                           * touching the border, is RECTCAL_ERR_CUT_BY_BORDER; 3 */
    int points_per_side;  /* the most edge points per side (never more: size copies by it),
                           * evenly spaced at whole pixels, 8..RECTCAL_DETECT_MAX_POINTS_PER_SIDE;
                           * 100 (a side usually gets 70-95% of it) */
    double min_coverage;  /* fraction of every side's length its points must span, 0..1;
                           * 0.5. Below it the quad is not trusted (NOT_FOUND). Rendered
                           * frames give 0.85-0.95; real paper with curled corners 0.6. */

    /* Choosing among candidates. */
    double nest_area_ratio;     /* an inner candidate covering at least this fraction of an
                                 * outer one replaces it (inner edge of a frame); 0.3 */
    double multiple_area_ratio; /* two separate candidates whose areas are within this
                                 * ratio are RECTCAL_ERR_MULTIPLE; 0.5 (otherwise the
                                 * larger wins) */

    int decimate; /* segmentation decimation: 0 automatic (see above), or 1..4 */
} rectcal_detect_params_t;

rectcal_detect_params_t rectcal_detect_params_default(void);

typedef struct {
    double contrast;        /* median step height across the edges, grey levels */
    double straightness_px; /* rms residual of the edge points to one smooth curve per side
                             * (a quadratic: lens distortion bends sides smoothly, so this
                             * measures the points' noise and the edges' raggedness) */
    double coverage;        /* the smallest fraction of a side's length its points span, 0..1 */
    double blur_px;         /* median edge blur sigma across the edge, pixels */
    double total;           /* combined quality in 0..1 (see rectcal_detect) */
} rectcal_detect_score_t;

typedef struct {
    int n;               /* points on this side */
    double coverage;     /* fraction of the side's length the points span */
    double contrast;     /* median step height, grey levels */
    double blur_px;      /* median blur sigma across the edge, pixels */
    double rms_px;       /* rms residual to the side's quadratic, pixels */
    double sagitta_px;   /* largest distance of the side's points from its chord: the
                          * bending that lens distortion causes, pixels */
} rectcal_detect_side_t;

typedef struct {
    rectcal_status_t status; /* RECTCAL_OK or NOT_FOUND, MULTIPLE, CUT_BY_BORDER, BLURRED,
                              * ARGUMENT, CAPACITY */
    const char *detail;      /* one line on why (a static string, never NULL) */
    double quad[4][2];       /* A, B, C, D, pixels (also set for MULTIPLE and BLURRED:
                              * the best candidate; zero when nothing was found) */
    rectcal_view_t view;     /* sub-pixel edge points per side, in the detector's memory;
                              * n[s] = 0 unless status is RECTCAL_OK */
    rectcal_detect_side_t side[4]; /* AB, BC, CD, DA */
    rectcal_detect_score_t score;
    int bright_inside;       /* 1 when the quad's inside is brighter than its outside */
    int n_candidates;        /* quads that passed the geometric and edge tests */
    int decimation;          /* the segmentation decimation used */
} rectcal_detection_t;

typedef struct rectcal_detector rectcal_detector_t;

/* Bytes a detector needs for frames up to max_width x max_height (with
 * any ROI and the automatic decimation, or an explicit one that keeps the
 * working image within RECTCAL_DETECT_WORK_MAX_SIDE); 0 when the sizes
 * are out of range (1..32767). About 1.25 bytes per working pixel plus
 * 0.3 kB per pixel of the longer side plus 50 kB: 0.15 MB for 192x144,
 * 0.69 MB for 640x480, 1.26 MB for 1280x720 (segmented at 640x360, but a
 * frame of up to 800 px a side that is not decimated must fit too). */
size_t rectcal_detector_size(int max_width, int max_height);

/*
 * An upper bound on rectcal_detector_size(max_width, max_height) as an
 * integer constant expression, for a workspace sized at compile time:
 *   static unsigned char det_mem[RECTCAL_DETECTOR_SIZE_BOUND(640, 480)];
 * It holds for the sizes the query accepts (1..32767 a side) on targets
 * with 8-byte doubles and 4- or 8-byte pointers (Cortex-M, RV32/RV64,
 * x86-64, AArch64), and exceeds the query by less than 2 kB: checked for
 * a grid of sizes on the host (tests/unit/test_limits.c) and on Cortex-M7
 * and M4 (tests/firmware/fw_test.c, make cross-check). The arguments are
 * evaluated more than once. The query stays the exact figure: pass the
 * buffer's size to rectcal_detector_init, which checks it.
 */
#define RECTCAL_DETECTOR_SIZE_BOUND(max_width, max_height)                        \
    ((size_t)42496                                       /* the engine itself */ \
     + RECTCAL_DETECT_HALF_(max_width) * RECTCAL_DETECT_HALF_(max_height)        \
     + (RECTCAL_DETECT_CAP_(max_width) + 2) * (RECTCAL_DETECT_CAP_(max_height) + 2) \
     + 4 * ((RECTCAL_DETECT_CAP_(max_width) + 7) / 8) *                          \
           ((RECTCAL_DETECT_CAP_(max_height) + 7) / 8)                           \
     + 8 * (6 * (RECTCAL_DETECT_CAP_(max_width) + RECTCAL_DETECT_CAP_(max_height)) + 64) \
     + 288 * RECTCAL_DETECT_PTS_(max_width, max_height))
/* Helpers of the bound (not API): the working side, the decimated
 * image's side, and the points kept per side. */
#define RECTCAL_DETECT_CAP_(n)                                                    \
    ((size_t)((n) < RECTCAL_DETECT_WORK_MAX_SIDE ? (n) : RECTCAL_DETECT_WORK_MAX_SIDE))
#define RECTCAL_DETECT_HALF_(n)                                                   \
    ((size_t)(n) / 2 < RECTCAL_DETECT_CAP_(n) ? (size_t)(n) / 2 : RECTCAL_DETECT_CAP_(n))
#define RECTCAL_DETECT_PTS_(w, h)                                                 \
    ((size_t)((w) > (h) ? (w) : (h)) < 16 ? (size_t)16                           \
     : (size_t)((w) > (h) ? (w) : (h)) > RECTCAL_DETECT_MAX_POINTS_PER_SIDE      \
         ? (size_t)RECTCAL_DETECT_MAX_POINTS_PER_SIDE                            \
         : (size_t)((w) > (h) ? (w) : (h)))

/* Places the detector in mem (size bytes, any alignment). NULL when mem
 * is NULL, size is below rectcal_detector_size(max_width, max_height), or
 * the sizes are out of range (then that query is 0). */
rectcal_detector_t *rectcal_detector_init(void *mem, size_t size, int max_width,
                                          int max_height);

/*
 * Finds the rectangle in image. Returns out->status:
 *   RECTCAL_OK                 quad, points and scores are set;
 *   RECTCAL_ERR_NOT_FOUND      no quad passed the tests (or the chosen one's points
 *                              did not cover min_coverage of every side);
 *   RECTCAL_ERR_MULTIPLE       two or more separate candidates of similar area;
 *   RECTCAL_ERR_CUT_BY_BORDER  the rectangle reaches the image (ROI) border;
 *   RECTCAL_ERR_BLURRED        found, but its edges are blurred beyond max_blur_px;
 *   RECTCAL_ERR_ARGUMENT       a null pointer (params too: unlike rectcal_calib_solve,
 *                              no defaults for NULL), a bad image view or parameter;
 *   RECTCAL_ERR_CAPACITY       the image (or ROI) is larger than the detector was sized for.
 * score.total = coverage * min(1, contrast / (4 min_contrast)) * min(1, 1.2 px / blur_px)
 *               / (1 + (straightness_px / 0.25 px)^2)
 * (rendered frames at issue 3's conditions score about 0.9, sharp JPEG
 * photos of a paper sheet 0.6-0.8).
 * Thread safety: one detector per thread; the image is only read.
 */
rectcal_status_t rectcal_detect(rectcal_detector_t *det, rectcal_detection_t *out,
                                const rectcal_image_t *image,
                                const rectcal_detect_params_t *params);

#ifdef __cplusplus
}
#endif

#endif /* RECTCAL_DETECT_H */
