/*
 * undistort.h: a distorted frame remapped to the ideal pinhole image of
 * the same camera matrix, so straight lines in the scene are straight in
 * the picture (`rectcal undistort`). Host-side: allocates the output.
 */
#ifndef RECTCAL_UNDISTORT_H
#define RECTCAL_UNDISTORT_H

#include "image.h"
#include "rectcal.h"

/*
 * out(u, v) = in(distort(u, v)): every output pixel is an ideal point of
 * the camera (fx, fy, u0, v0), its source the distorted point by the
 * paper's model (rectcal_distort, Newton), read with bilinear
 * interpolation. The output has the input's size and camera matrix
 * (nothing is rescaled to fit): with a barrel lens (k1 > 0 in the paper's
 * model) the output shows the middle of the field and the frame's edges
 * fall outside it; with a pincushion lens (k1 < 0) the output's corners
 * have no source. Those pixels, and any whose ideal point has no distorted
 * position, get fill; *outside (may be NULL) counts them.
 * in is gray (channels 1); out is allocated here (image_free it).
 * Returns IMAGE_OK, IMAGE_ERR_ARGUMENT or IMAGE_ERR_NO_MEMORY.
 */
image_status_t undistort_gray(image_t *out, long *outside, const image_t *in,
                              const rectcal_camera_t *cam, const rectcal_distortion_t *dist,
                              uint8_t fill);

#endif /* RECTCAL_UNDISTORT_H */
