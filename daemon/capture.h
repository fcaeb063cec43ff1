/*
 * capture.h: the one small table of operations every frame source
 * implements (V4L2, libcamera, replay), so the daemon's session code runs
 * the same on any of them and tests can put a fake behind it.
 *
 * Module prefix: cap_. Every operation returns 0 or a negative errno,
 * never exits, and logs nothing: the caller logs with context, and
 * ops->error(dev) (or cap_info_t.error after a failed open) says what
 * failed in words ("VIDIOC_S_FMT on /dev/video0: Invalid argument").
 * The codes, shared by all backends:
 *   -EAGAIN     no frame yet (try again after wait()).
 *   -EINTR      wait() was interrupted by a signal: check the flags, call again.
 *   -ETIMEDOUT  wait(): no frame within the timeout.
 *   -ENODEV     the device went away (unplugged, POLLERR/POLLHUP): close it
 *               and reopen with backoff. open() also returns -ENODEV or
 *               -ENOENT when the device is not (yet) there.
 *   -ENODATA    replay: no more frames.
 *   -ENOBUFS    wait() with every buffer held by the caller: requeue first.
 *   -EPROTO     the driver broke the protocol (bad buffer count, length,
 *               offset, index, format); a bug in the driver, not transient.
 *   -ENOTTY     open(): the path is not a device node, not a V4L2
 *               device (/dev/null, a regular file), or a V4L2 node that
 *               does not capture video or has no streaming I/O (a UVC
 *               metadata node, an output): permanent, never retried.
 *   -ENOTSUP    the device offers no format or mode we take.
 *   -EIO        a transient driver error on one frame; carry on.
 * Operations on one device are not thread-safe; one thread owns a device.
 */
#ifndef RECTCAL_CAPTURE_H
#define RECTCAL_CAPTURE_H

#include <stddef.h>
#include <stdint.h>

#include "rectcal.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Pixel formats the daemon takes, defined once:
 * X(enum, V4L2 fourcc characters, bytes per pixel of the luma plane (0: compressed)) */
#define CAP_FORMAT_LIST(X)                                                     \
    X(CAP_FMT_GREY, "GREY", 1)                                                 \
    X(CAP_FMT_YUYV, "YUYV", 2)                                                 \
    X(CAP_FMT_NV12, "NV12", 1)                                                 \
    X(CAP_FMT_MJPEG, "MJPG", 0)

#define CAP_FORMAT_ENUM_(e, fourcc, bpp) e,
typedef enum { CAP_FORMAT_LIST(CAP_FORMAT_ENUM_) CAP_FMT_COUNT } cap_format_t;
#undef CAP_FORMAT_ENUM_

/* "YUYV" etc.; "unknown" out of range. */
const char *cap_format_name(cap_format_t f);
/* Format from its four characters ("YUYV"), -1 when not one of ours. */
int cap_format_from_name(const char *name);
/* Bytes per pixel of the luma plane; 0 for compressed formats and out of range. */
int cap_format_bpp(cap_format_t f);
/* The V4L2 fourcc (v4l2_fourcc of the four characters). */
uint32_t cap_format_fourcc(cap_format_t f);

/* Tests only: the backends' seams. NULL in normal use. */
struct cap_sys; /* daemon/v4l2.h: the syscalls the V4L2 backend makes */
struct lcs_api; /* daemon/libcamera_shim.h: the libcamera shim's C ABI */

/* What the caller asks for; a backend may adjust it and reports what it
 * got in cap_info_t (the "try" pattern: asked, adjusted, or refused).
 * Zero-initialise it and set what you need: fields may be added. */
typedef struct {
    const char *path;      /* V4L2 device or /dev/v4l/by-id link; replay directory */
    const char *camera_id; /* libcamera camera id; NULL: the first */
    int width, height;     /* 0: the driver's current/default; else adjusted by the driver */
    int format;            /* cap_format_t, or -1: the backend's preference (refused,
                              -ENOTSUP, when the device does not offer it) */
    int buffers;           /* mmap buffers to request; 0: 4 */
    int fps;               /* 0: as the device/recording goes; replay: as fast as read */
    const struct cap_sys *sys; /* V4L2: syscalls to make instead of the real ones */
    const struct lcs_api *lcs; /* libcamera: shim ABI to use instead of the real one */
} cap_config_t;

typedef struct {
    char driver[32], card[64], bus[64]; /* as reported (V4L2 QUERYCAP) */
    char path[256];      /* what was opened: the device node with links resolved,
                            the replay directory, the libcamera camera id */
    int width, height;
    cap_format_t format;
    size_t bytesperline; /* luma row stride in bytes as the driver set it (0: MJPEG) */
    size_t sizeimage;
    int multiplanar;     /* V4L2_CAP_VIDEO_CAPTURE_MPLANE in use */
    int buffers;         /* buffers the driver gave */
    int frames;          /* replay: frames in the directory; else 0 */
    char error[320];     /* after a failed open: what failed, in words */
} cap_info_t;

typedef struct {
    const uint8_t *data; /* the frame's first plane, in the backend's buffer */
    size_t bytes;        /* bytes used in that buffer (from data on) */
    int width, height;
    cap_format_t format;
    size_t bytesperline;
    uint32_t sequence;     /* the driver's frame counter (gaps: dropped frames) */
    uint64_t timestamp_us; /* monotonic capture time */
    int index;             /* buffer index, handed back to requeue */
    int error;             /* 1: the driver flagged the buffer (V4L2_BUF_FLAG_ERROR),
                              or it is otherwise unusable (empty, unreadable file):
                              skip it, but requeue it */
    const char *name;      /* replay: the file name; else NULL */
} cap_frame_t;

typedef struct cap_device cap_device_t;

typedef struct {
    const char *name; /* "v4l2", "libcamera", "replay" */
    /* Opens and negotiates; fills *info (info->error on failure, *dev NULL). */
    int (*open)(cap_device_t **dev, cap_info_t *info, const cap_config_t *cfg);
    int (*start)(cap_device_t *dev);
    /* A descriptor that polls readable when a frame may be ready, or -1
     * when frames are always ready (replay). */
    int (*pollfd)(cap_device_t *dev);
    /* Waits up to timeout_ms for a frame: 0 ready, -ETIMEDOUT, -EINTR,
     * -ENODEV, -ENOBUFS. */
    int (*wait)(cap_device_t *dev, int timeout_ms);
    /* Takes the next frame: 0, -EAGAIN (none yet), -ENODEV, -ENODATA
     * (replay: no more), -EIO, -EPROTO. A frame with error set is still
     * the caller's to requeue. */
    int (*dequeue)(cap_device_t *dev, cap_frame_t *frame);
    /* Gives the frame's buffer back to the device. */
    int (*requeue)(cap_device_t *dev, const cap_frame_t *frame);
    int (*stop)(cap_device_t *dev);
    void (*close)(cap_device_t *dev); /* also stops; NULL-safe */
    /* What the last failed operation did, in words; "" when none. Never NULL. */
    const char *(*error)(const cap_device_t *dev);
} cap_ops_t;

extern const cap_ops_t cap_v4l2_ops;
extern const cap_ops_t cap_replay_ops;
/* NULL when built without libcamera. */
const cap_ops_t *cap_libcamera_ops(void);

/*
 * For the backends: writes a failed operation's message into err (size
 * bytes, the device's buffer that ops->error returns) and returns rc, so a
 * failure path reads `return fail(d, -EPROTO, "VIDIOC_DQBUF on %s: ...")`
 * with each backend's one-line fail() macro over it.
 */
int cap_fail(char *err, size_t size, int rc, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

/*
 * A gray view of a frame with no copy where the format allows it (GREY,
 * YUYV with step 2, NV12's Y plane), or MJPEG decoded into scratch
 * (width * height bytes; the view's stride is then width). Returns 0,
 * -EINVAL (bad geometry: width or height not positive, bytesperline or
 * bytes too small for width x height), -EIO (the frame is flagged as
 * damaged: frame->error), -EBADMSG
 * (corrupt or truncated JPEG, or one of another size), -ENOSPC (scratch
 * too small), -ENOTSUP (format not ours). bytes must cover the luma plane:
 * (height - 1) * bytesperline + width * bytes per pixel.
 */
int cap_frame_gray(rectcal_image_t *image, const cap_frame_t *frame, uint8_t *scratch,
                   size_t scratch_size);

#ifdef __cplusplus
}
#endif

#endif /* RECTCAL_CAPTURE_H */
