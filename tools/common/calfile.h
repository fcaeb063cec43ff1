/*
 * calfile.h: the calibration files other programs read, written in one
 * place for the tool (`rectcal solve/calibrate -o PREFIX`) and the daemon
 * (`rectcald --output PREFIX`), and the loader that reads one back.
 *
 *   PREFIX.yaml      OpenCV cv::FileStorage (%YAML:1.0): camera_matrix and
 *                    distortion_coefficients as !!opencv-matrix,
 *                    image_width, image_height, and rectcal's keys
 *   PREFIX.ros.yaml  ROS sensor_msgs/CameraInfo in camera_calibration_parsers'
 *                    layout (plain YAML 1.1)
 *   PREFIX.json      the "rectcal-result 1" object (result_json.h) with
 *                    everything, plus the file's metadata
 *
 * The distortion: the paper's correction model (distorted -> ideal) has no
 * exact OpenCV equivalent, so the files carry a fit (rectcal/opencv.h). Both
 * forms are fitted; the OpenCV and ROS files carry the one the policy
 * chooses (rectcal_opencv_choose: plumb_bob when it is within the
 * tolerance, else rational_polynomial), the same form in both, with its
 * deviation from the paper model written beside it; the JSON has both.
 *
 * The three are replaced as a set (atomic_write_set, atomic.h): every
 * temporary file is written and fsynced before the first rename, so a full
 * disk, a quota or an I/O error leaves all three previous files as they
 * were, never a new .yaml next to an old .json. The renames go in the
 * order .yaml, .ros.yaml, .json.
 * Nothing is written for a result that is not "ok" (an ambiguous result
 * included) or holds a non-finite number: no file ever contains NaN.
 */
#ifndef RECTCAL_CALFILE_H
#define RECTCAL_CALFILE_H

#include <stdio.h>

#include "json.h"
#include "rectcal.h"
#include "result_json.h"

/* "format" of the OpenCV YAML's rectcal keys (rectcal_format). */
#define CALFILE_YAML_FORMAT "rectcal-opencv 1"

typedef struct {
    int width, height;       /* frame size the calibration is for, pixels */
    const char *camera_name; /* ROS camera_name; NULL: "camera" */
    const char *source;      /* what the views came from, e.g. "solve views.obs" or
                              * "/dev/video0"; NULL: omitted */
    const char *tool;        /* NULL: "rectcal " RECTCAL_VERSION_STRING */
    const char *date;        /* calibration time, ISO 8601 UTC; NULL: now */
    double tol_px;           /* tolerance for the OpenCV form, distorted pixels;
                              * <= 0: RECTCAL_OPENCV_DEFAULT_TOL_PX */
} calfile_meta_t;

/* Both OpenCV forms for one calibration and the policy's choice. */
typedef struct {
    rectcal_status_t status;  /* RECTCAL_OK, or why no form could be fitted
                               * (RECTCAL_ERR_DISTORTION_DOMAIN: the paper's
                               * correction folds over inside the frame) */
    rectcal_opencv_fit_t fits[RECTCAL_OPENCV_FORM_COUNT];
    rectcal_opencv_form_t chosen;
    int meets;                /* 1: the chosen form is within tol_px */
    double tol_px;
} calfile_opencv_t;

/* Fits both forms to r's camera and distortion for width x height frames;
 * returns o->status. */
rectcal_status_t calfile_opencv_compute(calfile_opencv_t *o, const rectcal_result_t *r,
                                        int width, int height, double tol_px);

/* One line for a log or stderr saying which form the files carry and how
 * close it is, and why when it is not plumb_bob (a strong lens) or when
 * nothing meets the tolerance, e.g.
 *   "OpenCV: plumb_bob, within 0.0067 px of rectcal's model"
 *   "OpenCV: rational_polynomial, within 2e-07 px (plumb_bob would be 0.14 px
 *    off: a strong lens)". */
void calfile_opencv_summary(char *buf, size_t size, const calfile_opencv_t *o);

/* Writes the "opencv" key and its object (README "PREFIX.json"). */
void calfile_opencv_json(json_writer_t *w, const calfile_opencv_t *o);

/* The OpenCV FileStorage file and the ROS camera_info file, to a stream.
 * r must be an "ok" result (calfile_check_result). Return 0, or the failed
 * write's -errno (atomic_stream_error: -ENOSPC on a full disk, -EIO if unknown). */
int calfile_write_opencv_yaml(FILE *out, const rectcal_result_t *r, const calfile_opencv_t *o,
                              const calfile_meta_t *meta);
int calfile_write_ros_yaml(FILE *out, const rectcal_result_t *r, const calfile_opencv_t *o,
                           const calfile_meta_t *meta);

/* 0 when r can be written (status ok, every number finite, fx, fy > 0, a
 * frame size of at least 2 x 2); else -EINVAL with the reason in msg. */
int calfile_check_result(const rectcal_result_t *r, const calfile_meta_t *meta, char *msg,
                         size_t msg_size);

/* 0 when prefix can name the three files; -EINVAL with msg saying what
 * to give when it is empty or names a directory ("out/", "out/.", "..":
 * the files would be the hidden out/.yaml, ...). */
int calfile_check_prefix(const char *prefix, char *msg, size_t msg_size);

/*
 * Writes PREFIX.yaml, PREFIX.ros.yaml and PREFIX.json (in that order, each
 * atomically) for a width x height calibration (meta). info gives the JSON's
 * view names and extra keys (may be NULL); its image size and tolerance are
 * replaced by meta's so all three files agree. The JSON also gets the keys
 * camera_name, source, tool, date. opencv (may be NULL) receives the fits
 * the files carry, for the caller's log line (warn when !opencv->meets).
 * Returns 0; -EINVAL when the result cannot be written (msg says why:
 * not "ok", non-finite, or no OpenCV form; nothing is touched); or -errno
 * of the file that failed, msg naming it, the step, and what the failure
 * left:
 *   before the renames (create, write, flush, chmod, fsync, close):
 *     "cannot write out/cam.ros.yaml: fsync the temporary file: No space
 *     left on device; none of the three files was replaced (the previous
 *     ones are kept)";
 *   a rename (rare: the directory refused): "...; a mixed set: out/cam.yaml
 *     is new, out/cam.ros.yaml and out/cam.json are the previous ones:
 *     write again";
 *   the directory's fsync, after every rename: "out/cam.yaml, ... are in
 *     place, but the last step failed (fsync the directory: ...); they may
 *     not survive a crash".
 * No temporary file is left behind in any case.
 */
int calfile_write(const char *prefix, const rectcal_result_t *r, const result_json_info_t *info,
                  const calfile_meta_t *meta, calfile_opencv_t *opencv, char *msg,
                  size_t msg_size);

/* What calfile_write_why says about a failure besides msg. */
typedef struct {
    /* RECTCAL_OK when a file failed (rc is its -errno) or the arguments
     * were wrong; else why the result cannot be written at all, as
     * rectcal_opencv_fit said: RECTCAL_ERR_DISTORTION_DOMAIN when its
     * distortion folds over inside the frame, so no OpenCV form (and no
     * YAML file) can hold it; any other status likewise (no form). */
    rectcal_status_t status;
    char file[1024]; /* the file that failed (PREFIX.yaml when the set cannot be written); "" none */
} calfile_fail_t;

/* calfile_write, and *fail (may be NULL) filled on failure. */
int calfile_write_why(const char *prefix, const rectcal_result_t *r,
                      const result_json_info_t *info, const calfile_meta_t *meta,
                      calfile_opencv_t *opencv, char *msg, size_t msg_size, calfile_fail_t *fail);

/* ---- reading a calibration back (rectcal undistort, the daemon) ------------ */

typedef struct {
    int width, height;          /* the frame size it is for ("image") */
    rectcal_camera_t cam;
    rectcal_distortion_t dist;  /* the paper's model ("k") */
    double lambda;
    char camera_name[64];       /* "" when absent */
    char source[256];           /* "" when absent; cut at 255 bytes */
} calfile_calib_t;

/*
 * Reads PREFIX.json (a "rectcal-result 1" object with status "ok").
 * Returns 0; -errno when the file cannot be read; -EINVAL when it is not a
 * usable calibration, with msg naming the file (and line) and saying what
 * to do (an "ambiguous" result, an error result, a missing or non-finite
 * fx, fy, u0, v0, k or image).
 */
int calfile_read_json(calfile_calib_t *c, const char *path, char *msg, size_t msg_size);

/*
 * 0 when a frame of width x height may use calibration c; else -EINVAL
 * with msg saying so: a calibration is for the frame size it was made at
 * (a resized or cropped frame has other intrinsics). what names the frame
 * ("IMAGE.png", "/dev/video0") for the message.
 */
int calfile_check_size(const calfile_calib_t *c, const char *calib_path, const char *what,
                       int width, int height, char *msg, size_t msg_size);

/* A number as YAML and FileStorage read it back exactly: the shortest of
 * %.15g..%.17g that round-trips, always with a '.' before any exponent
 * ("600.0", "1.0e+20"), so every YAML 1.1 reader resolves it as a float. */
void calfile_format_real(char buf[40], double v);

/* ISO 8601 UTC of now ("2024-05-01T12:00:00Z") into buf (at least 21). */
void calfile_now_utc(char *buf, size_t size);

#endif /* RECTCAL_CALFILE_H */
