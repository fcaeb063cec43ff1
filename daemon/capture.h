/*
 * capture.h: the one small table of operations every frame source
 * implements (V4L2, libcamera, replay), so the daemon's session code runs
 * the same on any of them and tests can put a fake behind it.
 *
 * Module prefix: cap_. Every operation returns 0 or a negative errno
 * (-EAGAIN: no frame yet; -ENODEV: the device went away; -ETIMEDOUT;
 * -EPROTO: the driver broke the protocol), never exits, and logs nothing:
 * the caller logs with context. Operations on one device are not
 * thread-safe; one thread owns a device.
 */
#ifndef RECTCAL_CAPTURE_H
#define RECTCAL_CAPTURE_H

#include <stddef.h>
#include <stdint.h>

#include "rectcal.h"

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

/* What the caller asks for; a backend may adjust it and reports what it
 * got in cap_info_t (the "try" pattern: asked, adjusted, or refused). */
typedef struct {
    const char *path;      /* V4L2 device or /dev/v4l/by-id link; replay directory */
    const char *camera_id; /* libcamera camera id; NULL: the first */
    int width, height;     /* 0: the driver's current/default */
    int format;            /* cap_format_t, or -1: the backend's preference */
    int buffers;           /* mmap buffers to request; 4 */
    int fps;               /* 0: as the device/recording goes */
} cap_config_t;

typedef struct {
    char driver[32], card[64], bus[64]; /* as reported (V4L2 QUERYCAP) */
    int width, height;
    cap_format_t format;
    size_t bytesperline; /* luma row stride in bytes as the driver set it */
    size_t sizeimage;
    int multiplanar;     /* V4L2_CAP_VIDEO_CAPTURE_MPLANE in use */
} cap_info_t;

typedef struct {
    const uint8_t *data; /* the frame's first plane, in the backend's buffer */
    size_t bytes;        /* bytes used in that buffer */
    int width, height;
    cap_format_t format;
    size_t bytesperline;
    uint32_t sequence;     /* the driver's frame counter */
    uint64_t timestamp_us; /* monotonic capture time */
    int index;             /* buffer index, handed back to requeue */
    int error;             /* 1: the driver flagged the buffer (V4L2_BUF_FLAG_ERROR) */
    const char *name;      /* replay: the file name; else NULL */
} cap_frame_t;

typedef struct cap_device cap_device_t;

typedef struct {
    const char *name; /* "v4l2", "libcamera", "replay" */
    int (*open)(cap_device_t **dev, cap_info_t *info, const cap_config_t *cfg);
    int (*start)(cap_device_t *dev);
    /* A descriptor that polls readable when a frame may be ready, or -1
     * when frames are always ready (replay). */
    int (*pollfd)(cap_device_t *dev);
    /* Waits up to timeout_ms for a frame: 0 ready, -ETIMEDOUT, -ENODEV, ... */
    int (*wait)(cap_device_t *dev, int timeout_ms);
    /* Takes the next frame: 0, -EAGAIN (none yet), -ENODEV, -ENODATA (replay: no more). */
    int (*dequeue)(cap_device_t *dev, cap_frame_t *frame);
    /* Gives the frame's buffer back to the device. */
    int (*requeue)(cap_device_t *dev, const cap_frame_t *frame);
    int (*stop)(cap_device_t *dev);
    void (*close)(cap_device_t *dev); /* also stops; NULL-safe */
} cap_ops_t;

extern const cap_ops_t cap_v4l2_ops;
extern const cap_ops_t cap_replay_ops;
/* NULL when built without libcamera. */
const cap_ops_t *cap_libcamera_ops(void);

/*
 * A gray view of a frame with no copy where the format allows it (GREY,
 * YUYV with step 2, NV12's Y plane), or MJPEG decoded into scratch
 * (width * height bytes). Returns 0, -EINVAL (bad geometry: bytesperline
 * or bytes too small for width x height), -EBADMSG (corrupt JPEG),
 * -ENOSPC (scratch too small), -ENOTSUP.
 */
int cap_frame_gray(rectcal_image_t *image, const cap_frame_t *frame, uint8_t *scratch,
                   size_t scratch_size);

#endif /* RECTCAL_CAPTURE_H */
