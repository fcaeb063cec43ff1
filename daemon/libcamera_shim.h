/*
 * libcamera_shim.h: the C ABI of the libcamera shim. libcamera is C++;
 * everything C++ in the daemon lives in libcamera_shim.cpp behind this
 * table of functions, and the daemon sees libcamera only as cap_ops_t
 * through the C adapter in libcamera.c. The shim is built when Debian's
 * libcamera-dev is present (pkg-config libcamera; written to the API that
 * 0.0.3 and later releases share); then lcs_libcamera is the real table
 * and RECTCAL_HAVE_LIBCAMERA is defined for libcamera.c.
 *
 * Contract of every entry: 0 or a negative errno, as in capture.h; never
 * throws (the shim catches everything at the ABI), never prints (libcamera's
 * own log goes where LIBCAMERA_LOG_FILE / LIBCAMERA_LOG_LEVELS say; unless
 * LIBCAMERA_LOG_LEVELS is set, the shim sets it to errors only before the
 * camera manager is first made).
 * "No camera" is a normal outcome: open says -ENODEV and why.
 * Threads: libcamera completes requests on its own thread; the shim hands
 * them over through a queue and an eventfd, so every entry here is called
 * from the one thread that owns the camera.
 */
#ifndef RECTCAL_LIBCAMERA_SHIM_H
#define RECTCAL_LIBCAMERA_SHIM_H

#include <stddef.h>
#include <stdint.h>

#include "capture.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct lcs_camera lcs_camera_t;

/* One completed request's buffer (the first plane), mapped by the shim. */
typedef struct {
    const uint8_t *data;
    size_t bytes;          /* bytes used */
    uint32_t sequence;     /* libcamera's frame sequence */
    uint64_t timestamp_us; /* sensor timestamp, monotonic */
    int index;             /* hand back to requeue */
    int error;             /* the request or frame did not complete */
} lcs_frame_t;

struct lcs_api {
    /* Opens camera id (NULL or "": the first), asks for width x height
     * (0: the default) in format (cap_format_t; -1: GREY, YUYV, NV12 or
     * MJPEG, in that order of preference) with `buffers` buffers, and
     * fills info with what the camera settled on (path: the camera id,
     * card: its model; error: why it failed). -ENODEV: no camera, or none
     * with that id; -ENOTSUP: no format we take; -EBUSY: in use. */
    int (*open)(lcs_camera_t **cam, cap_info_t *info, const char *id, int width, int height,
                int format, int buffers);
    int (*start)(lcs_camera_t *cam);
    /* Readable (POLLIN) while a completed request waits. */
    int (*fd)(lcs_camera_t *cam);
    /* The oldest completed request: 0, or -EAGAIN when none. */
    int (*next)(lcs_camera_t *cam, lcs_frame_t *frame);
    /* Queues buffer index again; -EINVAL if it is not the caller's. */
    int (*requeue)(lcs_camera_t *cam, int index);
    int (*stop)(lcs_camera_t *cam);
    void (*close)(lcs_camera_t *cam); /* also stops; NULL-safe */
    /* The last failure in words; "" when none. Never NULL. */
    const char *(*error)(const lcs_camera_t *cam);
    /* Writes the camera ids, one per line, into buf; returns how many
     * cameras there are (0 is a normal answer), or a negative errno with
     * the reason in buf. */
    int (*list)(char *buf, size_t size);
};

#ifdef RECTCAL_HAVE_LIBCAMERA
extern const struct lcs_api lcs_libcamera;
#endif

/* cap_ops_t over whichever lcs_api cap_config_t.lcs names (the real one
 * when it is NULL; then -ENOTSUP when built without libcamera). What
 * cap_libcamera_ops() returns when libcamera is built in. */
extern const cap_ops_t cap_libcamera_adapter_ops;

#ifdef __cplusplus
}
#endif

#endif /* RECTCAL_LIBCAMERA_SHIM_H */
