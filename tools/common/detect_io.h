/*
 * detect_io.h: the rectangle detector (rectcal/detect.h) on saved frames,
 * for `rectcal detect` and `rectcal calibrate`: one frame read and
 * detected with an allocated detector, the detection as JSON, and the
 * overlay that shows a person what was found.
 * Host-side (allocates); reentrant.
 */
#ifndef RECTCAL_DETECT_IO_H
#define RECTCAL_DETECT_IO_H

#include <stdio.h>

#include "image.h"
#include "json.h"
#include "obs.h"
#include "rectcal/detect.h"

/* One frame: read, detected. The detection's points live in the frame's own
 * copy (pts), so it stays valid after the detector is gone. */
typedef struct {
    image_t gray;                 /* the frame as read (gray) */
    rectcal_detection_t det;
    double pts[4][2 * RECTCAL_DETECT_MAX_POINTS_PER_SIDE]; /* det.view points here */
} detect_io_frame_t;

/*
 * Reads path and detects in it. Returns IMAGE_OK (then f->det.status says
 * what the detector found) or the image error (msg says what and where;
 * f is then zeroed). f->gray must be released with detect_io_frame_free.
 */
image_status_t detect_io_frame(detect_io_frame_t *f, const char *path,
                               const rectcal_detect_params_t *p, char *msg, size_t msg_size);
void detect_io_frame_free(detect_io_frame_t *f);

/* Writes the detection's members into w's open object: status, message,
 * detail, quad (RECTCAL_OK only; "rejected_quad" for MULTIPLE, BLURRED and
 * CUT_BY_BORDER when one was measured), points per side, sides, score. */
void detect_io_write_json(json_writer_t *w, const rectcal_detection_t *det);

/* The overlay: the frame in gray, the quad (green when found, red when
 * rejected), the edge points, the labels A-D and the status. */
image_status_t detect_io_overlay(image_t *canvas, const rectcal_image_t *gray,
                                 const rectcal_detection_t *det);

/* A view name for the observation file from an image path: its file name
 * without the extension, characters outside [A-Za-z0-9._-] replaced by '_'. */
void detect_io_view_name(char name[OBS_NAME_MAX], const char *path);

/*
 * How far apart two quads (A..D, pixels) are as views: the largest
 * distance between corresponding corners, under the correspondence
 * (rotation or reflection of the labels A..D) that makes it least, so a
 * relabelled detection of the same pose is still the same view. 0 for two
 * detections of one held pose in identical frames.
 */
double detect_io_quad_distance(const double a[4][2], const double b[4][2]);

#endif /* RECTCAL_DETECT_IO_H */
