/*
 * rectcal/core.h: the vocabulary every part of librectcal shares.
 *
 * Status codes (one enum for the whole library, defined once as an X-macro),
 * the plain value types (camera, distortion, pose, view of one rectangle,
 * gray image view) and the caller-memory conventions.
 *
 * Conventions, stated once:
 *   - Pixels: u to the right, v down, (0,0) at the centre of the top-left
 *     pixel. Units are pixels unless a name says otherwise.
 *   - Matrices are row-major double[9] (3x3); vectors are column vectors.
 *   - Frames in names: R_cam_rect maps rectangle coordinates to camera
 *     coordinates, p_cam = R_cam_rect p_rect + T_cam_rect.
 *   - The rectangle's vertices are A, B, C, D in order around it; its sides
 *     are AB, BC, CD, DA (index 0..3), each sampled from its first vertex
 *     to its second. mu = |AB| / |BC|.
 *   - Memory: nothing in librectcal allocates. An engine reports the bytes
 *     it needs for stated maxima (rectcal_x_size()), the caller hands it
 *     that much memory (rectcal_x_init(mem, size, ...)), and every later
 *     call works inside it. Memory handed in needs no particular alignment.
 *     Memory too small (below the query) makes the init return NULL. The
 *     engine keeps pointers into its memory: never move or copy it (init
 *     again at the new place). For a buffer sized at compile time,
 *     RECTCAL_CALIB_SIZE_BOUND and RECTCAL_DETECTOR_SIZE_BOUND are upper
 *     bounds of the queries as constant expressions.
 *   - Thread safety: functions are reentrant; an engine (and its memory) is
 *     used by one thread at a time.
 */
#ifndef RECTCAL_CORE_H
#define RECTCAL_CORE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define RECTCAL_VERSION_MAJOR 0
#define RECTCAL_VERSION_MINOR 2
#define RECTCAL_VERSION_PATCH 0
#define RECTCAL_VERSION_STRING "0.2.0"

/* The most views one calibration takes (result arrays are this long). */
#define RECTCAL_MAX_VIEWS 32
/* The most radial terms of the correction model (METHOD.md §2). */
#define RECTCAL_MAX_RADIAL 2

/*
 * Status codes. X(ENUM, name, class, message)
 *   name:    stable lower-case identifier, used as "status" in the JSON
 *            output; never renamed once released.
 *   class:   what kind of failure it is, which fixes the tools' exit code:
 *            OK (exit 0), AMBIGUOUS (3), INPUT (bad or unusable input: 2),
 *            SOLUTION (the views do not determine a calibration: 4).
 *   message: what went wrong and what to do about it.
 */
#define RECTCAL_STATUS_LIST(X)                                                 \
    X(RECTCAL_OK, "ok", OK, "success")                                         \
    X(RECTCAL_AMBIGUOUS, "ambiguous", AMBIGUOUS,                               \
      "the views admit more than one calibration; add a third view tilted "    \
      "about another axis, or give the rectangle's aspect ratio")              \
    X(RECTCAL_ERR_ARGUMENT, "bad_argument", INPUT,                             \
      "invalid argument (null pointer, size or option out of range)")          \
    X(RECTCAL_ERR_MEMORY, "workspace_too_small", INPUT,                        \
      "the workspace is smaller than the size query asked for")               \
    X(RECTCAL_ERR_CAPACITY, "too_large", INPUT,                                \
      "more views, points or pixels than the engine was sized for; size it "   \
      "for the larger maxima")                                                 \
    X(RECTCAL_ERR_NONFINITE, "nonfinite_input", INPUT,                         \
      "a coordinate or parameter is NaN or infinite")                          \
    X(RECTCAL_ERR_TOO_FEW_VIEWS, "too_few_views", INPUT,                       \
      "not enough views: 2 are needed with a known pixel ratio, 3 with an "    \
      "unknown one")                                                           \
    X(RECTCAL_ERR_TOO_FEW_POINTS, "too_few_points", INPUT,                     \
      "a side has fewer than 2 points; give at least 2 points per side")      \
    X(RECTCAL_ERR_COLLINEAR, "collinear_points", SOLUTION,                     \
      "the points of a side do not define a line (they coincide), or two "     \
      "sides lie on one line; check the labelling and the point order")      \
    X(RECTCAL_ERR_DEGENERATE_QUAD, "degenerate_quad", SOLUTION,               \
      "the four sides do not form a convex quadrilateral; check that the "    \
      "sides are given in order AB, BC, CD, DA")                              \
    X(RECTCAL_ERR_PARALLEL_SIDES, "parallel_sides", SOLUTION,                  \
      "two opposite sides are parallel in the image (a fronto-parallel "     \
      "view); tilt the rectangle by 20 degrees or more")                     \
    X(RECTCAL_ERR_IDENTICAL_VIEWS, "identical_views", SOLUTION,                \
      "two views constrain the camera the same way (the same or nearly the "  \
      "same view); move the rectangle or the camera between views")          \
    X(RECTCAL_ERR_NO_ROOT, "no_valid_root", SOLUTION,                          \
      "no physically valid solution (focal length squared must be positive "  \
      "in every view); check the views and the labelling, or add views")     \
    X(RECTCAL_ERR_NO_SOLUTION, "no_solution", SOLUTION,                        \
      "the linear solve gave no valid pixel ratio or aspect ratio; add "      \
      "views tilted about different axes")                                    \
    X(RECTCAL_ERR_NOT_CONVERGED, "not_converged", SOLUTION,                    \
      "the iteration did not converge within its limit; raise the limit or "   \
      "add better-conditioned views")                                          \
    X(RECTCAL_ERR_DISTORTION_DOMAIN, "distortion_domain", SOLUTION,            \
      "a point lies outside the domain where the distortion model is "        \
      "invertible; the distortion estimate is implausible for this lens")    \
    X(RECTCAL_ERR_UNDERDETERMINED, "underdetermined", SOLUTION,               \
      "the views cannot pin the calibration down (uncertainty above the "     \
      "limit); add views tilted about another axis")                          \
    X(RECTCAL_ERR_NOT_FOUND, "not_found", SOLUTION,                            \
      "no rectangle found in the image; check the contrast between the "      \
      "rectangle and its background")                                          \
    X(RECTCAL_ERR_MULTIPLE, "multiple_candidates", SOLUTION,                   \
      "several rectangles of similar quality; leave only one in view or set " \
      "a region of interest")                                                 \
    X(RECTCAL_ERR_CUT_BY_BORDER, "cut_by_border", SOLUTION,                    \
      "the rectangle touches the image border; bring it fully into view")     \
    X(RECTCAL_ERR_BLURRED, "blurred", SOLUTION,                                \
      "the rectangle's edges are too blurred to measure; focus, hold still "   \
      "or add light")

#define RECTCAL_STATUS_ENUM_(e, name, cls, msg) e,
typedef enum { RECTCAL_STATUS_LIST(RECTCAL_STATUS_ENUM_) RECTCAL_STATUS_COUNT } rectcal_status_t;
#undef RECTCAL_STATUS_ENUM_

typedef enum {
    RECTCAL_CLASS_OK,
    RECTCAL_CLASS_AMBIGUOUS,
    RECTCAL_CLASS_INPUT,
    RECTCAL_CLASS_SOLUTION
} rectcal_status_class_t;

/* Stable lower-case name ("parallel_sides"); "unknown" for out-of-range. */
const char *rectcal_status_name(rectcal_status_t s);
/* Human message: what went wrong and what to do. Never NULL. */
const char *rectcal_status_str(rectcal_status_t s);
/* The class that decides a program's exit code. */
rectcal_status_class_t rectcal_status_class(rectcal_status_t s);

/* Intrinsics without distortion. fy = fx / lambda, lambda = dy/dx. */
typedef struct {
    double fx, fy; /* focal lengths, pixels */
    double u0, v0; /* principal point, pixels */
} rectcal_camera_t;

/*
 * The paper's radial correction model (METHOD.md §2, paper eq. 6),
 * evaluated at the distorted point:
 *   x_d = (u_d - u0)/fx, y_d = (v_d - v0)/fy, r^2 = x_d^2 + y_d^2,
 *   (u, v) = (u0, v0) + (1 + k1 r^2 + k2 r^4) (u_d - u0, v_d - v0).
 * k1 > 0 is barrel distortion. Terms past n are zero.
 */
typedef struct {
    int n;                      /* number of radial terms, 0..RECTCAL_MAX_RADIAL */
    double k[RECTCAL_MAX_RADIAL]; /* k1, k2 (dimensionless, normalised radius) */
} rectcal_distortion_t;

/* Pose of the rectangle in the camera: p_cam = R_cam_rect p_rect + T_cam_rect.
 * The rectangle frame: origin A, x along A->B, y along A->D, z = x cross y,
 * lengths in units of |AB| (METHOD.md §8). */
typedef struct {
    double R_cam_rect[9]; /* row-major rotation, det +1 */
    double T_cam_rect[3]; /* units of |AB| */
} rectcal_pose_t;

/*
 * One view of the rectangle: points along each side in the distorted
 * image, side s = 0..3 for AB, BC, CD, DA, each from its first vertex to
 * its second (vertices may be included). pts[s] is (n[s],2) pixels,
 * interleaved u, v. The view does not own the points.
 */
typedef struct {
    const double *pts[4]; /* (n[s],2) pixels */
    int n[4];             /* points per side, >= 2 */
} rectcal_view_t;

/*
 * A gray image view over caller memory; never owns or copies the pixels.
 * Pixel (x, y) is data[y * stride + x * step]. step 1: GREY or the Y plane
 * of NV12; step 2: the Y bytes of YUYV read in place.
 */
typedef struct {
    int width, height; /* pixels */
    ptrdiff_t stride;  /* bytes from one row to the next */
    int step;          /* bytes from one pixel to the next, >= 1 */
    const uint8_t *data;
} rectcal_image_t;

#ifdef __cplusplus
}
#endif

#endif /* RECTCAL_CORE_H */
