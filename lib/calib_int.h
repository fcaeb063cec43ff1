/*
 * calib_int.h (internal to librectcal): what the four files of the
 * calibration engine (rectcal/calib.h) share: the engine's struct, a
 * candidate of the paper's method, the views' jackknife's sums, and the
 * functions one of them calls in another. Only those files include it.
 *
 *   calib.c       the entry points: names, defaults, sizes, init, the
 *                 input checks, rectcal_calib_solve, rectcal_calib_check_view
 *   alternate.c   the paper's alternation (METHOD.md §7): the corrected
 *                 points, their lines and the vertices (eqs. 53-54), the
 *                 straightness cost for Nelder-Mead, the distortion-first
 *                 start, the rounds of one candidate
 *   candidates.c  one solve of a set of views: round 0's candidates, their
 *                 order (METHOD.md §5), the result, the labelling check and
 *                 the joint refinement (refine.h) of the candidates
 *   views.c       the views the paper's method cannot use (joined), a view
 *                 the others disagree with (dropped), the views' jackknife
 *
 * rectcal_calib_solve runs rectcal_cand_solve_views on every view (and,
 * when the paper's method fails on them, rectcal_views_solve_joined), then
 * rectcal_views_drop_view, rectcal_views_drop_stranger,
 * rectcal_views_jackknife and rectcal_views_refuse_disagreeing. Each
 * function is documented where it is defined.
 */
#ifndef RECTCAL_LIB_CALIB_INT_H
#define RECTCAL_LIB_CALIB_INT_H

#include <stdint.h>

#include "lsolve.h"
#include "rectcal/calib.h"

#define CALIB_MAGIC 0x52434c42u

/* A function kept out of its caller, so that its locals live on the stack
 * only while it runs and not through the caller's whole call chain (the
 * stack figures of README's "Measured footprint"). GCC and Clang only;
 * elsewhere the compiler decides, as C99 leaves it. A call into another
 * of the engine's files is never inlined without link-time optimisation
 * (the Makefile has none); the mark keeps it so with it. */
#if defined(__GNUC__)
#define NOINLINE __attribute__((noinline))
#else
#define NOINLINE
#endif

typedef struct {
    double o[2], t[2], nrm[2]; /* frame of the side's line at k_ref */
    double n;                  /* points */
    /* Sums over the side's points of the products of the coefficient
     * vectors (over kappa = (1, dk1, dk2)) of the weight w, and of the
     * coordinates a (along the line) and b (along its normal). */
    double w[3];
    double wa[3][3], wb[3][3];
    double waa[3][3][3], wab[3][3][3], wbb[3][3][3];
} side_exp_t;

typedef struct {
    rectcal_lsol_t sol;
    double k[RECTCAL_MAX_RADIAL];
    int alive;
    rectcal_status_t status;
    int bad_view, bad_side;
    int rounds;
    rectcal_stop_t stop;
    double rms_px;
    /* Method refined: the alternation's round of least straightness cost
     * (keep_best, alternate.c), the refinement's start when a later round fails. */
    int has_best;
    rectcal_lsol_t best_sol;
    double best_k[RECTCAL_MAX_RADIAL], best_cost;
} cand_t;

struct rectcal_calib {
    uint32_t magic;
    int max_views, max_pts;
    double (*quad)[4][2];  /* [max_views] corrected vertices, input labelling */
    side_exp_t *exp;       /* [4 max_views] */
    double *view_rms;      /* [max_views] */
    void *lwork;
    size_t lwork_size;
    void *nm_scratch;
    size_t nm_size;
    void *rwork; /* the joint refinement's (refine.h) */
    size_t rwork_size;
    rectcal_view_t *sub;     /* [max_views] the views but one (views.c) */
    double (*left_out)[3];   /* [max_views] each view's left_out_* (views.c) */

    /* During one solve. */
    const rectcal_view_t *views;
    int n_views;
    const rectcal_calib_params_t *prm;
    double n_points;
    double rho_max; /* largest normalised radius^2 of any point at the current cam */
};

/*
 * The views' jackknife (jackknife_min_views): the calibrations leaving one
 * view out, as sums of their differences from the calibration of all
 * (n of them; JK_* the parameters in rectcal_sigma_t's order), converged
 * refits only. The leave-one-view-out check gathers them as it goes, so
 * where it ran, measured every view with a converged refit and dropped
 * nothing the jackknife costs nothing more; otherwise it leaves n at 0
 * and rectcal_views_jackknife refits the others itself.
 */
enum { JK_FX, JK_FY, JK_U0, JK_V0, JK_K1, JK_ASPECT = JK_K1 + RECTCAL_MAX_RADIAL, JK_LAMBDA, JK_N };

typedef struct {
    int n;
    double sum[JK_N], sum2[JK_N];
    double low_fx; /* > 0: the spread of fx with refits that stopped short (a lower
                    * bound; rectcal_views_jackknife left has_jackknife 0) */
} jk_acc_t;

/* ---- calib.c: input checks ----------------------------------------------- */

/* RECTCAL_OK, or the error the parameters are (ARGUMENT, NONFINITE). */
rectcal_status_t rectcal_calib_check_params(const rectcal_calib_params_t *p);

/* Points present, finite, at least 2 and at most c's maximum per side;
 * else the error with *bad_view, *bad_side. */
rectcal_status_t rectcal_calib_check_points(const rectcal_calib_t *c, const rectcal_view_t *views,
                                            int n_views, int *bad_view, int *bad_side);

/* Each view's shape on the raw points: a convex quadrilateral of four
 * lines, no two opposite sides parallel; else the error with *bad_view,
 * *bad_side. */
rectcal_status_t rectcal_calib_check_shapes(const rectcal_view_t *views, int n_views, int width,
                                            int height, int *bad_view, int *bad_side);

/* ---- alternate.c: the paper's alternation ---------------------------------- */

/* A solution's intrinsics, and k's first n terms, as the model's types. */
rectcal_camera_t rectcal_alt_cam_of(const rectcal_lsol_t *s);
rectcal_distortion_t rectcal_alt_dist_of(const double *k, int n);

/* |AB| / |BC| from C = cos 2 alpha. */
double rectcal_alt_aspect_of(double C);

/* c->quad: every view's vertices from its points corrected with
 * (cam, dist); else RECTCAL_ERR_COLLINEAR with *bad_view, *bad_side. */
rectcal_status_t rectcal_alt_estimate_vertices(rectcal_calib_t *c, const rectcal_camera_t *cam,
                                               const rectcal_distortion_t *dist, int *bad_view,
                                               int *bad_side);

/* The mean squared distorted-image residual (px^2), *rms_px its root,
 * c->view_rms per view; every output HUGE_VAL when a side has no line. */
double rectcal_alt_residuals(rectcal_calib_t *c, double *rms_px, const rectcal_camera_t *cam,
                             const rectcal_distortion_t *dist);

/* The linear solve's problem of c's views, corrected vertices and the
 * user's knowledge. */
void rectcal_alt_lprob_of(rectcal_lprob_t *pb, const rectcal_calib_t *c);

/* cd's state as round `round` of candidate ci, to params->on_round. */
void rectcal_alt_report_round(rectcal_calib_t *c, const cand_t *cd, int ci, int round,
                              double change, int nm_evals, rectcal_nm_stop_t nm_stop);

/* cd no longer alive, with its error. */
void rectcal_alt_fail_cand(cand_t *cd, rectcal_status_t st, int bv, int bs);

/* The distortion-first k at the provisional intrinsics *cam0 it sets. */
rectcal_status_t rectcal_alt_straight_start(rectcal_calib_t *c, double *k, rectcal_camera_t *cam0,
                                            int width, int height);

/* That k carried from cam0's f to sol's. */
void rectcal_alt_start_k_for(double *k_out, const double *k0, const rectcal_camera_t *cam0,
                             const rectcal_lsol_t *sol, const rectcal_calib_params_t *p);

/* Rounds t >= 1 of the alternation for candidate ci. */
void rectcal_alt_rounds(rectcal_calib_t *c, cand_t *cd, int ci);

/* ---- candidates.c: one solve of a set of views ------------------------------ */

/* r an error result: zeroed, with status st and the view and side named. */
void rectcal_cand_fail_result(rectcal_result_t *r, rectcal_status_t st, int bad_view,
                              int bad_side);

/* Every number r reports finite. */
int rectcal_cand_all_finite(const rectcal_result_t *r);

/* Each view's labelling checked against the rectangle model under
 * result's calibration (refitted: result is a refined fit, and a view's
 * pose stuck in a worse minimum is replaced too). Returns how many views
 * it changed (labelling or pose). */
int rectcal_cand_check_labels(rectcal_calib_t *c, rectcal_result_t *result, int refitted);

/* The refinement of result with the labelling checked again where a view
 * misfits, then p's refusal of an underdetermined fit. */
rectcal_status_t rectcal_cand_refine_relabel(rectcal_calib_t *c, rectcal_result_t *result,
                                             int width, int height,
                                             const rectcal_calib_params_t *p);

/* The paper's method on views (and, with RECTCAL_METHOD_REFINED, the
 * refinement): the input checked, result filled, its status returned. */
rectcal_status_t rectcal_cand_solve_views(rectcal_calib_t *calib, rectcal_result_t *result,
                                          const rectcal_view_t *views, int n_views, int width,
                                          int height, const rectcal_calib_params_t *p);

/* ---- calib.c ---------------------------------------------------------------- */

/* rectcal_calib_solve without the checks on the views (dropped, jackknifed):
 * the paper's method, the refinement, the views it cannot use joined. */
rectcal_status_t rectcal_calib_solve_all(rectcal_calib_t *calib, rectcal_result_t *result,
                                         const rectcal_view_t *views, int n_views, int width,
                                         int height, const rectcal_calib_params_t *p);

/* ---- views.c: joined, dropped, jackknifed ----------------------------------- */

/* An error of the paper's method that joining views may get past. */
int rectcal_views_joinable(rectcal_status_t st);

/* The paper's method on a subset, the rest joined to the refinement. */
rectcal_status_t rectcal_views_solve_joined(rectcal_calib_t *c, rectcal_result_t *result,
                                            const rectcal_view_t *views, int n_views, int width,
                                            int height, const rectcal_calib_params_t *p,
                                            int bad_view);

/* The views' left_out_* from c->left_out. */
void rectcal_views_put_left_out(rectcal_result_t *r, const rectcal_calib_t *c, int n_views);

/* The leave-one-view-out check on result; 1 when the caller must solve
 * again with every view. */
NOINLINE int rectcal_views_drop_view(rectcal_calib_t *c, rectcal_result_t *result,
                                     const rectcal_view_t *views, int n_views, int width,
                                     int height, const rectcal_calib_params_t *p, jk_acc_t *acc);

/* The check for a view from elsewhere (a view flagged, the noise above 3
 * times the local, 5 views or more); 1 when the caller must solve again
 * with every view. */
NOINLINE int rectcal_views_drop_stranger(rectcal_calib_t *c, rectcal_result_t *result,
                                         const rectcal_view_t *views, int n_views, int width,
                                         int height, const rectcal_calib_params_t *p);

/* The views' jackknife: result->sigma_jackknife and views_disagree. */
NOINLINE void rectcal_views_jackknife(rectcal_calib_t *c, rectcal_result_t *result,
                                      const rectcal_view_t *views, int n_views,
                                      const rectcal_calib_params_t *p, jk_acc_t *acc);

/* After the jackknife: refuses (RECTCAL_ERR_UNDERDETERMINED, advice
 * check_views) a calibration whose views' jackknife sigma of f (or, where
 * refits stopped short, acc->low_fx: warning jackknife_short) exceeds
 * max_rel_sigma_f and T(n)^2 times the spread the views' sigma_gain
 * explain, unless p->force (warning forced); else RECTCAL_OK. */
rectcal_status_t rectcal_views_refuse_disagreeing(rectcal_result_t *result, const jk_acc_t *acc,
                                                 const rectcal_calib_params_t *p);

#endif /* RECTCAL_LIB_CALIB_INT_H */
