/*
 * refine.h (internal to librectcal): the joint refinement of every
 * calibration parameter and every view's pose (RECTCAL_METHOD_REFINED),
 * its uncertainty and its diagnostics. The cost, its derivation, the
 * Jacobian and the statistics are documented in refine.c.
 *
 * The calibration engine owns it (calib_int.h): calib.c sizes the
 * workspace with rectcal_refine_work_size; candidates.c runs the paper's
 * method and hands the result to rectcal_refine_run, which replaces it by
 * the refined one; views.c refits the views but one
 * (rectcal_refine_leave_one_out, rectcal_refine_others).
 */
#ifndef RECTCAL_LIB_REFINE_H
#define RECTCAL_LIB_REFINE_H

#include "rectcal/calib.h"

/* The global parameters of the refinement, in the order of rectcal_param_t;
 * the aspect's slot holds h = |BC| / |AB| = 1 / aspect. */
#define RECTCAL_REFINE_NG RECTCAL_PARAM_COUNT
/* Pose parameters of one view: a rotation increment (3) and T (3). */
#define RECTCAL_REFINE_NP 6

/*
 * Bytes of workspace for up to max_views views (any number of points: the
 * refinement never stores per-point data): about 1.7 KB per view (its
 * normal-equation blocks, its pose twice, its statistics), 54 KB for
 * RECTCAL_MAX_VIEWS; 0 when max_views is out of range.
 */
size_t rectcal_refine_work_size(int max_views);

/*
 * Refines the paper's result r (status RECTCAL_OK, every view with a pose,
 * views[i].relabelled saying how view i's sides map to the rectangle) in
 * place. On RECTCAL_OK r is the refined calibration with its sigmas and
 * diagnostics (method RECTCAL_METHOD_REFINED), or, when the refinement
 * cannot start (a view without a pose, fewer points than parameters, a
 * start outside the model's domain), r unchanged (method PAPER).
 * RECTCAL_ERR_UNDERDETERMINED: sigma(f)/f above params->max_rel_sigma_f
 * without params->force; r is an error result that keeps the diagnostics
 * (calib.h). RECTCAL_ERR_MEMORY when work is too small.
 */
rectcal_status_t rectcal_refine_run(rectcal_result_t *r, const rectcal_view_t *views, int n_views,
                                    int width, int height, const rectcal_calib_params_t *params,
                                    void *work, size_t work_size);

/*
 * r (a refined fit that carries the warning RECTCAL_WARN_FORCED: sigma(f)/f
 * above max_rel_sigma_f, or no sigma) turned into the error
 * RECTCAL_ERR_UNDERDETERMINED that rectcal_refine_run gives without
 * force: the calibration's numbers zeroed, the diagnostics that say why
 * (sigma, rel_sigma, weakest, advice, condition, ...) kept, the warning
 * taken away. The same result, to the bit, as the run without force.
 */
void rectcal_refine_refuse(rectcal_result_t *r);

/*
 * One view's pose with every calibration parameter of cal held: started
 * from *pose (in the labelling rot: rectangle side s is the view's side
 * (s + rot) & 3), refined by the same cost as rectcal_refine_run. out gets
 * pose, tilt_deg, vertices, has_pose, relabelled = rot, n_points, rms_px;
 * *cost the sum of squared residuals (px^2). Returns RECTCAL_OK, or
 * RECTCAL_ERR_NO_SOLUTION when the start lies outside the model's domain.
 */
rectcal_status_t rectcal_refine_view_pose(rectcal_view_result_t *out, double *cost,
                                          const rectcal_view_t *view, int rot,
                                          const rectcal_pose_t *pose,
                                          const rectcal_result_t *cal,
                                          const rectcal_calib_params_t *params, void *work,
                                          size_t work_size);

/*
 * What leaving one view out says (rectcal_refine_leave_one_out): the
 * others' calibration (fx, fy, u0, v0: pixels; k, aspect, lambda = fx /
 * fy), their fit's noise_px and robust scale (robust_px: 1.4826 median |r|
 * with the degrees of freedom), sigma(f)/f (1e6 when their information is
 * singular), how many of them the target test flags and whether their fit
 * converged; and miss_px, the residual (distorted pixels, the root mean
 * weighted square under the others' loss: the rms for least squares) of
 * the view left out under their calibration, its pose fitted and nothing
 * else.
 */
typedef struct {
    double miss_px;
    double noise_px;
    double robust_px;
    double rel_sigma_f;
    double fx, fy, u0, v0;
    double k[RECTCAL_MAX_RADIAL];
    double aspect, lambda;
    int n_inconsistent;
    int converged;
} rectcal_refine_loo_t;

/*
 * The views of r (a refined result with status RECTCAL_OK, every view
 * with a pose) but left_out and those of the mask excluded (bit i: view
 * i; they take no part at all) refined from r's optimum under r's loss,
 * and left_out checked against that calibration; others is the caller's
 * room for n_views - 1 views (the others, copied). Returns RECTCAL_OK;
 * RECTCAL_ERR_UNDERDETERMINED when the others have no redundancy,
 * RECTCAL_ERR_NO_SOLUTION when a fit leaves the model's domain,
 * RECTCAL_ERR_ARGUMENT, RECTCAL_ERR_MEMORY (work sized by
 * rectcal_refine_work_size(n_views)).
 */
/*
 * The others' calibration alone (the first half of
 * rectcal_refine_leave_one_out: out's fx, fy, u0, v0, k, aspect, lambda
 * and converged; the rest 0), for the views' jackknife.
 */
rectcal_status_t rectcal_refine_others(rectcal_refine_loo_t *out, const rectcal_result_t *r,
                                       const rectcal_view_t *views, int n_views, int left_out,
                                       uint32_t excluded, rectcal_view_t *others,
                                       const rectcal_calib_params_t *p, void *work,
                                       size_t work_size);

rectcal_status_t rectcal_refine_leave_one_out(rectcal_refine_loo_t *out, const rectcal_result_t *r,
                                              const rectcal_view_t *views, int n_views,
                                              int left_out, uint32_t excluded,
                                              rectcal_view_t *others,
                                              const rectcal_calib_params_t *p, void *work,
                                              size_t work_size);

/*
 * One point's residual (distorted pixels) and its analytic derivatives,
 * exposed for the test that checks them against finite differences.
 *   g:  fx, fy, u0, v0, k1, k2, h (RECTCAL_REFINE_NG)
 *   R_cam_rect (9, row-major), T_cam_rect (3): the view's pose
 *   side: the rectangle's side 0..3 (AB, BC, CD, DA) the point belongs to
 *   (ud, vd): the point, distorted pixels
 * *r gets the residual, dg[NG] dr/dg, dpose[6] dr/d(omega, T) with the
 * rotation perturbed as R <- exp([omega]x) R. Returns 0, or -1 where the
 * residual is undefined (the side's projection degenerates).
 */
int rectcal_refine_point(double *r, double dg[RECTCAL_REFINE_NG], double dpose[RECTCAL_REFINE_NP],
                         const double g[RECTCAL_REFINE_NG], const double R_cam_rect[9],
                         const double T_cam_rect[3], int side, double ud, double vd);

/* exp([omega]x) R, the pose update of the refinement (Rodrigues). */
void rectcal_refine_rotate(double out[9], const double omega[3], const double R[9]);

#endif /* RECTCAL_LIB_REFINE_H */
