/*
 * rectcal/calib.h: calibration from views of one rectangle.
 *
 * The engine runs the paper's method (METHOD.md §5-§8: vanishing geometry,
 * the linear solve for the intrinsics, the distortion alternation with
 * Nelder-Mead, pose and aspect ratio) and, with RECTCAL_METHOD_REFINED, a
 * joint refinement of every parameter started from the paper's result.
 *
 *   size_t n = rectcal_calib_size(max_views, max_points_per_side);
 *   rectcal_calib_t *c = rectcal_calib_init(mem, n, max_views, max_points_per_side);
 *   rectcal_calib_params_t p = rectcal_calib_params_default();
 *   rectcal_calib_solve(c, &result, views, n_views, width, height, &p);
 *
 * All memory is the caller's: the engine lives in mem; the result is a
 * plain struct; the views are read, never kept.
 */
#ifndef RECTCAL_CALIB_H
#define RECTCAL_CALIB_H

#include "rectcal/core.h"
#include "rectcal/nm.h"
#include "rectcal/refine.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Two labellings times two roots of the two-view quadratic (METHOD.md §5). */
#define RECTCAL_MAX_CANDIDATES 4

typedef enum {
    RECTCAL_METHOD_PAPER = 0, /* the paper's alternation only (METHOD.md §7) */
    RECTCAL_METHOD_REFINED    /* paper, then the joint refinement (lib/refine.c):
                               * Levenberg-Marquardt on every parameter and pose,
                               * the maximum-likelihood fit for isotropic pixel
                               * noise, with sigmas and diagnostics. The result's
                               * method says PAPER when the refinement could not
                               * start (a view without a pose). */
} rectcal_method_t;

/* Why the paper's alternation stopped (JSON "stop_reason"). */
#define RECTCAL_STOP_LIST(X)                                                    \
    X(RECTCAL_STOP_NO_DISTORTION, "no_distortion") /* n_radial 0 or k fixed: one solve */ \
    X(RECTCAL_STOP_RULE, "stop_rule")              /* eq. 55 fell below xi */          \
    X(RECTCAL_STOP_ITERATIONS, "iterations")       /* the requested rounds were run */ \
    X(RECTCAL_STOP_MAX_ROUNDS, "max_rounds")       /* the cap was hit first: the result is */ \
                                                   /* RECTCAL_ERR_NOT_CONVERGED, so this   */ \
                                                   /* name is seen only in progress logs   */ \
    X(RECTCAL_STOP_FALLBACK, "fallback")           /* method refined: a round failed (no   */ \
                                                   /* valid root, k out of the domain) or  */ \
                                                   /* max_rounds was hit; the refinement   */ \
                                                   /* started from the round of least      */ \
                                                   /* straightness cost (warning           */ \
                                                   /* paper_fallback; lib/alternate.c)     */

#define RECTCAL_STOP_ENUM_(e, name) e,
typedef enum { RECTCAL_STOP_LIST(RECTCAL_STOP_ENUM_) RECTCAL_STOP_COUNT } rectcal_stop_t;
#undef RECTCAL_STOP_ENUM_

const char *rectcal_stop_name(rectcal_stop_t s);

/*
 * How the alternation starts (rectcal_calib_params_t.start). The paper's
 * t = 0 solve takes the vertices of the uncorrected points (k = 0); with
 * a strong lens (|k1| r^2 of 0.1 and more at the image corners) the bent
 * sides move the vertices enough that the linear solve finds no valid
 * root or a wrong one, and the alternation cannot recover. "Distortion
 * first" (our addition, lib/alternate.c says how and why) estimates k from
 * the straightness of the sides alone, with provisional intrinsics,
 * before the t = 0 solve, and starts the paper's alternation there.
 */
typedef enum {
    RECTCAL_START_AUTO = 0, /* STRAIGHT with RECTCAL_METHOD_REFINED, ZERO with PAPER */
    RECTCAL_START_ZERO,     /* the paper's t = 0: k = 0 (METHOD.md §7) */
    RECTCAL_START_STRAIGHT  /* distortion first: k from straightness, then t = 0 */
} rectcal_start_t;

/* Bits of rectcal_calib_params_t.fix_k. */
#define RECTCAL_FIX_K1 1u
#define RECTCAL_FIX_K2 2u

/* One round of the alternation, for progress reports and tests. */
typedef struct {
    int round; /* 0 is the t = 0 solve (with k = 0, or the distortion-first k:
                * rectcal_start_t) */
    rectcal_camera_t cam;
    rectcal_distortion_t dist;
    double aspect;
    double change; /* the eq. 55 measure against the previous round; 0 at round 0 */
    double cost;   /* straightness cost after the round (mean squared, px^2): the
                    * points corrected with this round's cam and dist, one
                    * total-least-squares line per side, each point's residual
                    * carried back to the distorted image (b / |J^T n|, see
                    * rectcal_view_result_t.rms_px; the lines weighted to match),
                    * squared and averaged over all points of all views. This is
                    * what Nelder-Mead minimises (lib/alternate.c says why not the
                    * corrected-image residuals) */
    /* Added after the first release of this header: */
    int candidate;          /* which candidate this is (two-view ambiguity), 0.. */
    int nm_evals;           /* Nelder-Mead evaluations of this round's k; 0 at round 0 */
    rectcal_nm_stop_t nm_stop; /* why that Nelder-Mead stopped (meaningless at round 0) */
} rectcal_round_t;

typedef void (*rectcal_round_fn)(const rectcal_round_t *round, void *ctx);

typedef struct {
    rectcal_method_t method; /* RECTCAL_METHOD_REFINED */

    /* Pixel aspect lambda = dy/dx (METHOD.md §1). Known (the three-parameter
     * model, 2+ views) or estimated (four-parameter model, 3+ views). */
    int pixel_ratio_known; /* 1 */
    double pixel_ratio;    /* lambda when known; 1 for square pixels */

    int n_radial; /* radial terms of the correction model, 0..2; 2 */

    /* The alternation (METHOD.md §7). iterations >= 0 runs exactly that
     * many rounds after the t = 0 solve; -1 uses the stop rule (eq. 55)
     *   (|c' - c| + |f' - f|) / (|c| + |f|) + |k' - k| / (|k| + stop_D) < stop_xi
     * capped at max_rounds rounds. */
    int iterations;   /* -1 */
    int max_rounds;   /* 50 */
    double stop_xi;   /* 1e-3, the paper's */
    double stop_D;    /* 1, the paper's */

    /* Vertex re-estimation (eqs. 53-54): each side split into this many
     * segments when every segment has at least min_segment_points points,
     * else one line per side. */
    int vertex_segments;    /* 4 */
    int min_segment_points; /* 4 */

    rectcal_nm_params_t nm; /* step 0.05, xtol 1e-12, ftol 1e-15, 2000 evals */

    /* What the user knows (0: unknown). */
    double aspect;           /* |AB| / |BC| of the rectangle, > 0, or 0 */
    int fix_principal_point; /* 1: use u0, v0 below */
    double u0, v0;           /* pixels */
    unsigned fix_k;          /* RECTCAL_FIX_K1 | RECTCAL_FIX_K2: use k below */
    double k[RECTCAL_MAX_RADIAL];

    /* Joint refinement (RECTCAL_METHOD_REFINED, lib/refine.c). */
    int refine_max_iterations; /* Levenberg-Marquardt steps tried per stage; 50 (a
                                * Cauchy fit has two stages, the reweighted one and
                                * its polish, and runs them a second time, without
                                * the early hand-over, when the polish does not
                                * converge: at most 4 times this; refine_iterations
                                * counts them all) */
    double refine_loss_px;     /* robust loss scale c in px (0: plain least squares); 0.
                                * About 2-3 times the noise: residuals well below c
                                * count as in least squares */
    double max_rel_sigma_f;    /* refuse (RECTCAL_ERR_UNDERDETERMINED) when sigma(f)/f
                                * exceeds this; 0.05 (5%: a calibration that loose is
                                * worse than a guess from the lens's data sheet). The
                                * views' jackknife's sigma of f too, where the views
                                * disagree beyond what their information explains
                                * (lib/views.c; advice check_views) */
    int force;                 /* 1: report a calibration even when underdetermined
                                * (with the warning RECTCAL_WARN_FORCED); 0 */
    rectcal_loss_t refine_loss; /* with refine_loss_px > 0; RECTCAL_LOSS_HUBER */
    double weak_rel_sigma;     /* a parameter whose relative sigma (rectcal_result_t
                                * rel_sigma) exceeds this is weak: warning and advice;
                                * 0.01 */
    double redundant_rel;      /* a view is redundant when removing it raises no free
                                * parameter's sigma by more than this fraction; 0.03 */
    double flat_ratio;         /* a view's residuals are systematic (target not flat)
                                * when its residual variance exceeds flat_ratio times
                                * the local noise variance ... ; 4 */
    double flat_min_px;        /* ... and its rms exceeds this many pixels (a floor for
                                * noise-free data and correlated edge points); 0.15 */

    /* Optional progress callback, called after every round. */
    rectcal_round_fn on_round;
    void *on_round_ctx;

    /* Added after the first release of this header: */
    int pp_inside_image; /* 1: a calibration whose principal point falls outside the
                          * image ([0, width-1] x [0, height-1]) is no solution (a
                          * candidate dropped; none left: RECTCAL_ERR_NO_ROOT);
                          * not applied to a fixed principal point. 0: keep it
                          * (lenses with shift). 1 */
    rectcal_start_t start; /* the t = 0 solve's k (rectcal_start_t); RECTCAL_START_AUTO */
    double outlier_sigmas; /* the automatic robust stage of the refinement (with
                            * refine_loss_px = 0 and 3 views or more; lib/refine.c):
                            * when a point's residual jumps from its neighbours'
                            * along the side (a second difference of the residuals)
                            * by more than outlier_sigmas robust sigmas (1.4826 times
                            * the median), the fit is redone with the Cauchy loss at
                            * 2.385 robust noise sigmas (result robust_loss_px,
                            * n_downweighted; warning outliers). 0: never. 5 (a
                            * Gaussian value lies that far once in 1.7 million) */
    double drop_view_ratio; /* two checks that drop a view (lib/views.c; result
                             * dropped_views, warning dropped_view; one view, or two
                             * from elsewhere).
                             * The leave-one-view-out check (3 views or more, run when
                             * the automatic robust stage found outliers): each view is
                             * left out in turn and checked against the others'
                             * calibration refined from the optimum; the view the
                             * others miss by more than drop_view_ratio times their
                             * noise, three times more than any other view, and that
                             * the target test does not flag, is dropped when the
                             * others fit cleanly and consistently and determine f
                             * (max_rel_sigma_f) without it. A view from elsewhere (5
                             * views or more, run when the target test flags a view and
                             * the noise is above 3 times local_noise_px): each view is
                             * left out and the others solved afresh; the one view
                             * whose others alone are a clean calibration at the local
                             * noise, and that they miss by drop_view_ratio times
                             * their noise (three times more than any other), is
                             * dropped; where none is, from 6 views, the one pair of
                             * the four views whose others fit best whose rest is, and
                             * misses each of the two so. 0: never. 5 */
    int jackknife_min_views; /* the views' jackknife (result sigma_jackknife), after a
                              * refinement of at least this many views (those the
                              * calibration uses: a dropped view not counted): each is
                              * left out in turn, the others refined from the optimum,
                              * and the spread of their calibrations is a 1-sigma that
                              * also holds when the points' errors are correlated
                              * within a view (a target not flat, biased corners), as
                              * sigma from the Jacobian does not (warning
                              * views_disagree). It costs a few refinement steps per
                              * view. 0: never. 5 */
} rectcal_calib_params_t;

rectcal_calib_params_t rectcal_calib_params_default(void);

typedef struct {
    double fx, fy, u0, v0; /* pixels */
    double k[RECTCAL_MAX_RADIAL];
    double aspect, lambda;
} rectcal_sigma_t;

typedef struct {
    int relabelled;        /* 1: labels shifted by one vertex to agree with view 0
                            * (or, with a known aspect, with it): this view's
                            * A, B, C, D are read as B, C, D, A */
    double rms_px;         /* rms distance of the points to their sides, distorted
                            * image: each side's line is fitted to the corrected
                            * points, and a residual b along the line's normal n
                            * is carried back as b / |J^T n|, J the correction's
                            * Jacobian at the point (the smallest displacement in
                            * the distorted image that puts the corrected point on
                            * the line); the line fit is weighted by 1 / |J^T n|^2 */
    double vertices[4][2]; /* A..D as estimated (eqs. 53-54 with the final
                            * intrinsics and k), in the labelling used (B, C, D, A
                            * of the input when relabelled), distorted image, pixels */
    int has_pose;          /* 0 when the pose came out degenerate (pose and tilt 0) */
    rectcal_pose_t pose;   /* in this view's (possibly relabelled) rectangle frame */
    double tilt_deg;       /* angle between the rectangle's normal and the optical axis */
    /* Added with the joint refinement (0 with RECTCAL_METHOD_PAPER): */
    int n_points;          /* points of this view (all four sides) */
    double sigma_gain;     /* what this view adds: the largest sigma(p without the view)
                            * / sigma(p) - 1 over the free parameters p, at the same
                            * noise level; 1e6 when without it a parameter is
                            * undetermined */
    double excess;         /* residual variance over the local noise variance
                            * (local_noise_px), with the view's degrees of freedom:
                            * about 1 for a flat rectangle and a good lens model;
                            * under a robust loss over the inliers, unweighted
                            * (lib/refine.c, the target test) */
    /* Added after the first release of this header: with the result's
     * left_out_checked (the leave-one-view-out check, drop_view_ratio): */
    double left_out_rms_px;   /* rms of this view under the calibration of the other
                               * views (refined without it; its pose fitted, nothing
                               * else), distorted image, pixels; under a robust loss
                               * (the others' fit's) the root mean weighted square */
    double left_out_noise_px; /* the noise of that fit of the other views */
    double left_out_ratio;    /* left_out_rms_px / left_out_noise_px: about 1 for a view
                               * that agrees with the others. All three -1 when the
                               * others could not be refined without this view (not
                               * measured; then no view is dropped) */
} rectcal_view_result_t;

typedef struct {
    rectcal_camera_t cam;
    rectcal_distortion_t dist;
    double lambda;
    double aspect;        /* |AB| / |BC| in view 0's labelling */
    double rms_px;        /* straightness residual of this candidate (as the
                           * result's rms_px, distorted image, pixels) */
    unsigned relabelled;  /* bit i: view i relabelled in this candidate */
} rectcal_candidate_t;

typedef struct {
    rectcal_status_t status;
    int bad_view; /* the view the status is about, or -1 */
    int bad_side; /* the side (0..3, AB..DA) or the pair (0: AB/CD, 1: BC/DA), or -1 */

    rectcal_method_t method;
    rectcal_camera_t cam;
    double lambda;        /* dy/dx = fx/fy */
    int lambda_estimated; /* 1 when the four-parameter model estimated it */
    rectcal_distortion_t dist;
    double aspect;        /* |AB| / |BC| (view 0's labelling) */
    double C;             /* cos(2 alpha) = (1 - mu^2)/(1 + mu^2), METHOD.md §1 */

    int iterations;       /* rounds of the alternation after t = 0 */
    rectcal_stop_t stop_reason;
    int refine_iterations;
    double rms_px;        /* over all points of all views, distorted image */

    int n_views;
    rectcal_view_result_t views[RECTCAL_MAX_VIEWS];

    /* With RECTCAL_AMBIGUOUS: every candidate (2..4), the preferred one
     * first, and the result's own fields are those of candidates[0]
     * (for a caller forced to pick). Preference: a candidate whose sides
     * stay significantly less straight than the best one's comes last
     * (its residual sum of squares above the best's by more than ten
     * chi-square standard deviations); then the principal point inside the
     * image, nearest its centre (METHOD.md §5). 0 with RECTCAL_OK. */
    int n_candidates;
    rectcal_candidate_t candidates[RECTCAL_MAX_CANDIDATES];

    int has_sigma;          /* 1 after the refinement (method paper: 0, sigma all 0) */
    rectcal_sigma_t sigma;  /* 1-sigma, 0 for fixed parameters: sqrt of the diagonal of
                             * noise_px^2 (J^T W J)^-1 at the optimum (lib/refine.c) */
    double noise_px;        /* noise level estimated from the residuals. Refined: the
                             * distorted-image residuals' (weighted) sum of squares over
                             * (points - free parameters, poses included). Paper: over
                             * (points - 2 per side) */
    double condition;       /* refined: condition number of the information matrix of
                             * the calibration parameters (poses eliminated), scaled to
                             * unit diagonal; 0 with method paper */

    /* Added with the joint refinement (0 with RECTCAL_METHOD_PAPER). With
     * RECTCAL_ERR_UNDERDETERMINED these fields, has_sigma, sigma, condition
     * and n_views are kept (they say why and what would help); the
     * calibration's own numbers are zero as with every error. */
    rectcal_refine_stop_t refine_stop;
    uint32_t warnings;            /* bit 1u << w for each rectcal_warning_t w that applies */
    /* Relative 1-sigma of each parameter, on one scale (the change of the
     * image at its corners relative to their distance from the principal
     * point): fx, fy: sigma/f; u0: sigma/fx, v0: sigma/fy (the optical
     * axis, radians); k1: sigma r_c^2, k2: sigma r_c^4 with r_c the
     * normalised radius of the farthest image corner; aspect: sigma/aspect.
     * 0 for fixed parameters. */
    double rel_sigma[RECTCAL_PARAM_COUNT];
    double dist_rel_sigma;        /* the distortion as a whole: sigma of k1 r_c^2 + k2 r_c^4
                                   * (their correlation included) */
    rectcal_param_t weakest;      /* the free parameter with the largest relative sigma,
                                   * the distortion counted once (dist_rel_sigma, as the k
                                   * with the larger rel_sigma); RECTCAL_PARAM_COUNT: none */
    rectcal_advice_t advice;      /* what view would help when weakest is weak */
    uint32_t redundant_views;     /* bit i: view i is redundant (redundant_rel) */
    uint32_t inconsistent_views;  /* bit i: view i's residuals are systematic (flat_ratio) */
    double local_noise_px;        /* noise from the second differences of the residuals
                                   * along each side: blind to smooth model errors (under
                                   * a robust loss, of the inliers only) */
    int n_params;                 /* free parameters of the refinement, poses included */
    int rejected_candidates;      /* candidates of the paper's method (two-view ambiguity)
                                   * that the refined fit ruled out (candidates.c) */
    uint32_t joined_views;        /* bit i: view i was left out of the paper's method (it
                                   * could not use it: fronto-parallel, or it broke the
                                   * linear solve) and joined in the refinement (views.c) */
    /* Added after the first release of this header: */
    double robust_noise_px;       /* the fit's robust noise scale: 1.4826 times the median
                                   * |residual|, times sqrt(points / (points - n_params))
                                   * (0 with method paper) */
    double robust_loss_px;        /* the loss the refined fit used: 0 least squares, else
                                   * robust_loss at this scale (the user's, or the
                                   * automatic stage's: warning outliers) */
    rectcal_loss_t robust_loss;   /* with robust_loss_px > 0 */
    int n_downweighted;           /* points whose robust weight is below 1/2 (beyond
                                   * robust_loss_px for Cauchy, 2 robust_loss_px for Huber) */
    int left_out_checked;         /* 1: the leave-one-view-out check ran (drop_view_ratio;
                                   * every view's left_out_*), or the check for a view
                                   * from elsewhere dropped one (then each view's
                                   * left_out_* are from the others solved afresh
                                   * without it, the stranger among them for the views
                                   * kept, and left_out_rms the plain rms) or two (the
                                   * pair's from their rest, the others' as for one) */
    uint32_t dropped_views;       /* bit i: view i was dropped by that check (warning
                                   * dropped_view): the calibration is the other views',
                                   * and views[i] is the dropped view checked against it
                                   * (pose, rms_px, n_points, as rectcal_calib_check_view;
                                   * excess and sigma_gain 0) */
    int has_jackknife;            /* 1: sigma_jackknife was measured (jackknife_min_views;
                                   * only with has_sigma: never for a fit kept by force
                                   * with a singular information matrix, where a
                                   * parameter the views do not pin down has no spread;
                                   * 0 also when the others could not be refined without
                                   * one of the views, or when such a refit stopped at
                                   * refine_max_iterations before it converged: a refit
                                   * stopped short lies between the calibration of all
                                   * and the others' own and would shrink the spread) */
    rectcal_sigma_t sigma_jackknife; /* the views' jackknife 1-sigma of each parameter
                                   * (0 for fixed ones): sqrt((n - 1) / n sum_i (p_i -
                                   * mean p)^2) over the n calibrations each leaving one
                                   * of the n views out (refined from the optimum under
                                   * the fit's loss). About sigma when the views agree
                                   * within their noise (tests/unit/test_jackknife.c);
                                   * several times it when their errors are systematic
                                   * (warning views_disagree: the ratio for fx, u0 or v0
                                   * above 3.75 with 5 views in the fit down to 2.5 from
                                   * 10, lib/views.c jk_disagree) */
} rectcal_result_t;

typedef struct rectcal_calib rectcal_calib_t;

/* Bytes the engine needs for up to max_views views of up to
 * max_points_per_side points on any side; 0 when out of range. */
size_t rectcal_calib_size(int max_views, int max_points_per_side);

/*
 * An upper bound on rectcal_calib_size(max_views, any points per side) as
 * an integer constant expression, for a workspace sized at compile time:
 *   static unsigned char cal_mem[RECTCAL_CALIB_SIZE_BOUND(3)];
 * The engine's memory does not grow with the points (the views are the
 * caller's, read in place). It holds for 1..RECTCAL_MAX_VIEWS views on
 * targets with 8-byte doubles and 4- or 8-byte pointers (Cortex-M,
 * RV32/RV64, x86-64, AArch64), and exceeds the query by less than 2 kB:
 * checked on the host (tests/unit/test_limits.c) and on Cortex-M7 and M4
 * (tests/firmware/fw_test.c, make cross-check). The query stays the exact
 * figure: pass the buffer's size to rectcal_calib_init, which checks it.
 */
#define RECTCAL_CALIB_SIZE_BOUND(max_views) ((size_t)1024 + (size_t)5632 * (size_t)(max_views))

/* Place the engine in mem (size bytes, any alignment). NULL when mem is
 * NULL, too small, or the maxima are out of range (there is no status to
 * say which: rectcal_calib_size() is 0 for maxima out of range, else size
 * is below it). */
rectcal_calib_t *rectcal_calib_init(void *mem, size_t size, int max_views,
                                    int max_points_per_side);

/*
 * Calibrate from n_views views of one rectangle seen in width x height
 * frames. Returns result->status: RECTCAL_OK; RECTCAL_AMBIGUOUS with every
 * candidate in result->candidates; or an error with result->bad_view and
 * bad_side naming what it is about. On error no numeric field is
 * meaningful (they are zero, never NaN); on success none is NaN.
 *
 * params NULL means rectcal_calib_params_default(). The result is a large
 * struct (sizeof(rectcal_result_t) is about 8.5 kB on Cortex-M and
 * x86-64, RECTCAL_MAX_VIEWS per-view results; tests/unit/
 * test_workspace_bounds.c holds it to 8-9 kB): on a small task stack make it
 * static or put it in RAM of your own; the README's stack figures do not
 * include it. One engine can solve any number of times (each solve starts
 * afresh and leaves earlier results, the caller's memory, untouched).
 * on_round, when set, is called on the calling thread inside the solve.
 * Thread safety: one engine per thread at a time; engines in separate
 * memory solve concurrently (the library has no global state).
 *
 * Views needed: 2 with a known pixel ratio (1 when the principal point is
 * fixed too), 3 with an unknown one. Two views without a known aspect are
 * usually RECTCAL_AMBIGUOUS: both labellings of view 1 are candidate
 * problems (METHOD.md §1, §5) and each can have two roots.
 *
 * With RECTCAL_METHOD_REFINED a view the paper's method cannot use (a
 * fronto-parallel view: RECTCAL_ERR_PARALLEL_SIDES; or one that makes its
 * linear solve fail) is left out of it and joined in the refinement, when
 * the other views solve on their own (result->joined_views); the errors
 * below are then those of the views as a whole.
 *
 * Errors (bad_view / bad_side):
 *   RECTCAL_ERR_ARGUMENT       NULL calib/views, size <= 0, a parameter out of range (-1/-1)
 *   RECTCAL_ERR_CAPACITY       more views or points than the engine was sized for
 *   RECTCAL_ERR_TOO_FEW_VIEWS  (-1/-1)
 *   RECTCAL_ERR_TOO_FEW_POINTS a side with < 2 points (view/side)
 *   RECTCAL_ERR_NONFINITE      a NaN or infinite coordinate (view/side) or parameter (-1/-1)
 *   RECTCAL_ERR_COLLINEAR      a side's points coincide (view/side), or two adjacent
 *                              sides lie on one line (view/the second side)
 *   RECTCAL_ERR_PARALLEL_SIDES opposite sides parallel in the image (view/pair 0 AB-CD,
 *                              1 BC-DA): their lines meet more than 100 image diagonals
 *                              from the image centre (the pair is tilted out of the image
 *                              plane by less than ~0.5 degree)
 *   RECTCAL_ERR_DEGENERATE_QUAD not a convex quadrilateral, or a side's points run from
 *                              its second vertex to its first (view/side)
 *   RECTCAL_ERR_IDENTICAL_VIEWS two views with the same vanishing geometry (the later view)
 *   RECTCAL_ERR_NO_ROOT        no solution with |C| < 1 and f^2 > 0 (in both views of a
 *                              two-view solve, on average over 3+ views), or (with
 *                              pp_inside_image) none with its principal point inside the image
 *   RECTCAL_ERR_NO_SOLUTION    unknown pixel ratio: the linear solve gives Lam <= 0 or |C| >= 1
 *   RECTCAL_ERR_UNDERDETERMINED refined: sigma(f)/f > max_rel_sigma_f and not force
 *                              (weakest, advice, rel_sigma, sigma say why; -1/-1);
 *                              or the views' jackknife's, where they disagree (advice
 *                              check_views: cam, sigma_jackknife, has_jackknife and
 *                              inconsistent_views kept beside them)
 *   RECTCAL_ERR_NOT_CONVERGED  the stop rule (eq. 55) was not met within max_rounds rounds
 *                              (the alternation oscillates or drifts: its numbers are not
 *                              a calibration); or a non-finite number came out (a safety net)
 * The Nelder-Mead evaluation cap is not an error: the round keeps the best k
 * seen and on_round's nm_stop says so.
 */
rectcal_status_t rectcal_calib_solve(rectcal_calib_t *calib, rectcal_result_t *result,
                                     const rectcal_view_t *views, int n_views, int width,
                                     int height, const rectcal_calib_params_t *params);

/*
 * A held-out view checked against a calibration (a refined or paper
 * result with status RECTCAL_OK, for frames of width x height): the
 * view's pose is fitted by the refinement's cost with every calibration
 * parameter held, in both labellings unless the aspect makes one
 * impossible, and out gets the better one's pose, tilt, vertices,
 * relabelled, n_points and rms_px (distorted image). An rms well above
 * the calibration's noise_px says the calibration does not carry over to
 * views it was not fitted to. Uses calib's memory (any earlier result
 * stays valid: it is the caller's). Returns RECTCAL_OK or the view's
 * error (as rectcal_calib_solve names them for one view; RECTCAL_ERR_
 * ARGUMENT for a calibration that is not "ok").
 */
rectcal_status_t rectcal_calib_check_view(rectcal_calib_t *calib, rectcal_view_result_t *out,
                                          const rectcal_view_t *view,
                                          const rectcal_result_t *calibration, int width,
                                          int height, const rectcal_calib_params_t *params);

#ifdef __cplusplus
}
#endif

#endif /* RECTCAL_CALIB_H */
