/*
 * rectcal/refine.h: the vocabulary of the joint refinement (what
 * RECTCAL_METHOD_REFINED adds to the paper's method): robust losses, the
 * names of the calibration's parameters, why the refinement stopped, what
 * is wrong with a calibration (warnings) and what view would help
 * (advice). Each list is defined once, as an X-macro, with its stable
 * lower-case names (the JSON's) and its messages.
 *
 * The refinement itself is run by rectcal_calib_solve (rectcal/calib.h);
 * its cost, derivatives and statistics are documented in lib/refine.c.
 */
#ifndef RECTCAL_REFINE_H
#define RECTCAL_REFINE_H

#include "rectcal/core.h"

#ifdef __cplusplus
extern "C" {
#endif

/*
 * Robust losses for the refinement (rectcal_calib_params_t.refine_loss,
 * used when refine_loss_px = c > 0). With r a point's distance to its side
 * in the distorted image:
 *   HUBER   rho(r) = r^2 for |r| <= c, 2 c |r| - c^2 beyond (convex: an
 *           outlier's pull grows like |r|, not r^2);
 *   CAUCHY  rho(r) = c^2 log(1 + r^2 / c^2) (redescending: a gross
 *           outlier's pull vanishes; not convex, so it needs a good start).
 * Both equal r^2 for |r| << c, so c is about 2-3 times the noise.
 */
#define RECTCAL_LOSS_LIST(X) \
    X(RECTCAL_LOSS_HUBER, "huber") \
    X(RECTCAL_LOSS_CAUCHY, "cauchy")

#define RECTCAL_LOSS_ENUM_(e, name) e,
typedef enum { RECTCAL_LOSS_LIST(RECTCAL_LOSS_ENUM_) RECTCAL_LOSS_COUNT } rectcal_loss_t;
#undef RECTCAL_LOSS_ENUM_

/* "huber", "cauchy"; "unknown" when out of range. */
const char *rectcal_loss_name(rectcal_loss_t l);

/*
 * The calibration's parameters, in the order of rectcal_sigma_t. "aspect"
 * is the rectangle's |AB| / |BC|. RECTCAL_PARAM_COUNT stands for "none"
 * (rectcal_param_name gives "none").
 */
#define RECTCAL_PARAM_LIST(X) \
    X(RECTCAL_PARAM_FX, "fx")  \
    X(RECTCAL_PARAM_FY, "fy")  \
    X(RECTCAL_PARAM_U0, "u0")  \
    X(RECTCAL_PARAM_V0, "v0")  \
    X(RECTCAL_PARAM_K1, "k1")  \
    X(RECTCAL_PARAM_K2, "k2")  \
    X(RECTCAL_PARAM_ASPECT, "aspect")

#define RECTCAL_PARAM_ENUM_(e, name) e,
typedef enum { RECTCAL_PARAM_LIST(RECTCAL_PARAM_ENUM_) RECTCAL_PARAM_COUNT } rectcal_param_t;
#undef RECTCAL_PARAM_ENUM_

const char *rectcal_param_name(rectcal_param_t p);

/* Why the refinement stopped (JSON "refine_stop_reason"). */
#define RECTCAL_REFINE_STOP_LIST(X)                                                       \
    X(RECTCAL_REFINE_STOP_NONE, "none")                     /* not run (method paper) */  \
    X(RECTCAL_REFINE_STOP_CONVERGED, "converged")           /* every step below 1e-10 */  \
    X(RECTCAL_REFINE_STOP_MAX_ITERATIONS, "max_iterations") /* refine_max_iterations */   \
    X(RECTCAL_REFINE_STOP_NO_PROGRESS, "no_progress")       /* no damping lowers the cost */

#define RECTCAL_REFINE_STOP_ENUM_(e, name) e,
typedef enum {
    RECTCAL_REFINE_STOP_LIST(RECTCAL_REFINE_STOP_ENUM_) RECTCAL_REFINE_STOP_COUNT
} rectcal_refine_stop_t;
#undef RECTCAL_REFINE_STOP_ENUM_

const char *rectcal_refine_stop_name(rectcal_refine_stop_t s);

/*
 * What view would help when a parameter is poorly determined
 * (rectcal_result_t.advice). X(ENUM, name, message).
 */
#define RECTCAL_ADVICE_LIST(X)                                                           \
    X(RECTCAL_ADVICE_NONE, "none", "the views determine every parameter well")          \
    X(RECTCAL_ADVICE_ADD_VIEW, "add_view",                                                \
      "add a view with the rectangle tilted by 30 to 45 degrees about an axis the "     \
      "other views do not use")                                                          \
    X(RECTCAL_ADVICE_MORE_TILT, "more_tilt",                                              \
      "the views are nearly frontal: add views with the rectangle tilted by 30 to 45 "  \
      "degrees from facing the camera")                                                  \
    X(RECTCAL_ADVICE_TILT_ABOUT_VERTICAL, "tilt_about_vertical",                          \
      "every view is tilted about the same, nearly horizontal axis: add a view tilted " \
      "about the vertical axis (the rectangle's left or right edge farther from the "   \
      "camera)")                                                                         \
    X(RECTCAL_ADVICE_TILT_ABOUT_HORIZONTAL, "tilt_about_horizontal",                      \
      "every view is tilted about the same, nearly vertical axis: add a view tilted "   \
      "about the horizontal axis (the rectangle's top or bottom edge farther from the " \
      "camera)")                                                                         \
    X(RECTCAL_ADVICE_COVER_CORNERS, "cover_corners",                                      \
      "the distortion is poorly determined: add views with the rectangle's sides near " \
      "the image's edges and corners (let it fill the frame)")                           \
    X(RECTCAL_ADVICE_CHECK_VIEWS, "check_views",                                          \
      "check that every view shows the same flat rectangle through the same camera "    \
      "and zoom, and retake or leave out the views the target test flags "              \
      "(inconsistent_views)")

#define RECTCAL_ADVICE_ENUM_(e, name, msg) e,
typedef enum { RECTCAL_ADVICE_LIST(RECTCAL_ADVICE_ENUM_) RECTCAL_ADVICE_COUNT } rectcal_advice_t;
#undef RECTCAL_ADVICE_ENUM_

const char *rectcal_advice_name(rectcal_advice_t a);
/* The advice as a sentence; never NULL. */
const char *rectcal_advice_str(rectcal_advice_t a);

/*
 * What a calibration should be read with (rectcal_result_t.warnings, bit
 * 1u << code). X(ENUM, name, message).
 */
#define RECTCAL_WARNING_LIST(X)                                                          \
    X(RECTCAL_WARN_TARGET_NOT_FLAT, "target_not_flat",                                   \
      "the residuals of some views are systematic, well above the noise along the "    \
      "sides: the target is not a flat rectangle there (curled paper, a keystoned "    \
      "screen), or the lens needs more distortion terms; flatten the target, or use a " \
      "rigid one, and check the named views")                                           \
    X(RECTCAL_WARN_WEAK_PARAMETER, "weak_parameter",                                     \
      "a parameter is poorly determined (relative sigma above weak_rel_sigma); see "   \
      "weakest and advice")                                                              \
    X(RECTCAL_WARN_FORCED, "forced",                                                     \
      "the relative sigma of f (the jackknife's where the views disagree) exceeds "     \
      "max_rel_sigma_f: reported only because it was forced; do not trust this "        \
      "calibration")                                          \
    X(RECTCAL_WARN_NOT_CONVERGED, "refine_not_converged",                                \
      "the joint refinement stopped before converging; the result is the best point "  \
      "it reached")                                                                     \
    X(RECTCAL_WARN_JOINED, "joined_views",                                               \
      "the paper's method could not use some views (nearly fronto-parallel, or they "  \
      "broke its linear solve); they were left out of it and joined in the "           \
      "refinement (joined_views)")                                                     \
    X(RECTCAL_WARN_PAPER_FALLBACK, "paper_fallback",                                     \
      "the paper's alternation could not finish (a round found no valid root, or it "  \
      "did not converge); the refinement started from its round of least straightness " \
      "cost (stop_reason fallback)")                                                     \
    X(RECTCAL_WARN_OUTLIERS, "outliers",                                                 \
      "some points jump away from their neighbours along a side (by more than "        \
      "outlier_sigmas robust sigmas): the least-squares fit was redone with the "       \
      "Cauchy loss at loss_px, which down-weights them (n_downweighted); check the "    \
      "corner or edge detection of the views with the largest residuals")           \
    X(RECTCAL_WARN_DROPPED_VIEW, "dropped_view",                                         \
      "a view disagrees with the others: the calibration of the other views misses "   \
      "it by more than drop_view_ratio times their noise, and they fit cleanly without " \
      "it; it "                                                                          \
      "was dropped (dropped_views) and the calibration is the others'; check that "     \
      "view's detection, or retake it")                                                 \
    X(RECTCAL_WARN_VIEWS_DISAGREE, "views_disagree",                                     \
      "the views disagree more than their residual noise explains: leaving each out "  \
      "in turn moves f or the principal point by several times its sigma "             \
      "(sigma_jackknife against sigma); the points' errors are systematic within "     \
      "views (a target that is not flat, biased corner or edge detection), and "       \
      "sigma_jackknife, not sigma, says how sure the calibration is")                  \
    X(RECTCAL_WARN_JACKKNIFE_SHORT, "jackknife_short",                                   \
      "some of the views' jackknife refits stopped short of their optimum, so the "    \
      "spread they give (sigma_jackknife.fx beside a refusal, check_views) is a lower " \
      "bound: the views disagree at least that much")

#define RECTCAL_WARNING_ENUM_(e, name, msg) e,
typedef enum { RECTCAL_WARNING_LIST(RECTCAL_WARNING_ENUM_) RECTCAL_WARNING_COUNT } rectcal_warning_t;
#undef RECTCAL_WARNING_ENUM_

const char *rectcal_warning_name(rectcal_warning_t w);
const char *rectcal_warning_str(rectcal_warning_t w);

#ifdef __cplusplus
}
#endif

#endif /* RECTCAL_REFINE_H */
