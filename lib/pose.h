/*
 * pose.h (internal to librectcal): the pose of the rectangle in one view
 * from its vanishing points and two vertices (METHOD.md §8, paper §4.3,
 * eqs. 56-65).
 */
#ifndef RECTCAL_POSE_H
#define RECTCAL_POSE_H

#include "rectcal/core.h"

/*
 * quad: the vertices A..D in the ideal (distortion-corrected) image,
 * pixels; cam: the intrinsics; mu = |AB| / |BC|. The rectangle frame has
 * its origin at A, x along A->B, y along A->D, lengths in units of |AB|,
 * so B = (1, 0, 0), D = (0, 1/mu, 0).
 *   r1 = +-K^-1 F / |K^-1 F|, r2 = +-K^-1 S / |K^-1 S|, signs such that
 *   B - A and D - A point along them with positive depths; [r1 r2]
 *   orthogonalised by its polar factor (U V^T of the SVD); r3 = r1 x r2;
 *   T = s_A K^-1 a = s_B K^-1 b - r1 with (s_A, s_B) by least squares
 *   (eqs. 62-65), averaged over the two vertices.
 * *tilt_deg: the angle between the rectangle's normal and the optical axis.
 * Returns RECTCAL_OK; RECTCAL_ERR_DEGENERATE_QUAD when the vanishing
 * directions are parallel or a vertex ends up behind the camera.
 */
rectcal_status_t rectcal_pose_from_quad(rectcal_pose_t *pose, double *tilt_deg,
                                        const double quad[4][2], const rectcal_camera_t *cam,
                                        double mu);

#endif /* RECTCAL_POSE_H */
