/*
 * fakedev.h: a fake V4L2 capture device, the ioctl protocol of a vb2
 * driver in userspace: QUERYCAP, ENUM_FMT, G/S/TRY_FMT (sizes clamped and
 * stepped like a driver, bytesperline aligned and padded), G/S_PARM,
 * REQBUFS, QUERYBUF, QBUF, DQBUF, STREAMON/OFF, with vb2's poll rules,
 * sequence numbers (gaps when no buffer was queued), page-aligned buffer
 * offsets, single- or multi-planar API, and ENODEV after unplug. It has no
 * file descriptors, clocks or threads of its own: a host gives it buffer
 * memory and decides when a frame is made (fakedev_produce), so the same
 * model serves the in-process unit test (tests/unit/test_v4l2.c, through
 * the backend's cap_sys_t table) and the LD_PRELOAD fake camera
 * (tests/fakecam/fakecam.c, under the real daemon).
 *
 * Faults a test can ask for: frames flagged V4L2_BUF_FLAG_ERROR, corrupt
 * frames (MJPEG cut short or with a stray marker in its scan data; raw
 * formats cut short), bursts of EAGAIN from DQBUF after poll said ready,
 * and driver lies that a careful backend must catch (misaligned offsets,
 * short buffers, too few buffers, a bytesperline too small, an unknown
 * pixel format, an out-of-range index, bytesused past the buffer).
 *
 * Not thread-safe: the host serialises calls.
 */
#ifndef RECTCAL_FAKEDEV_H
#define RECTCAL_FAKEDEV_H

#include <stddef.h>
#include <stdint.h>
#include <sys/types.h>

#include "../../daemon/capture.h"

#define FAKEDEV_MAX_BUFFERS 32

typedef struct {
    /* Frame sizes: [min, max] in steps of step from min (stepwise, like
     * V4L2_FRMSIZE_TYPE_STEPWISE); min == max is one fixed size. */
    int min_width, max_width, min_height, max_height, step;
    int def_width, def_height;   /* the size before any S_FMT */
    unsigned formats;            /* bit (1 << cap_format_t) per format offered */
    int mplane;                  /* VIDEO_CAPTURE_MPLANE only, else VIDEO_CAPTURE only */
    int align;                   /* bytesperline rounded up to a multiple of this; 1: none */
    int pad;                     /* bytes added to bytesperline after alignment */
    unsigned min_buffers, max_buffers; /* REQBUFS clamps the count to these */
    int fps;                     /* G_PARM's frame rate; S_PARM may change it (1..240) */
    /* Faults, counted over frames filled (1-based; 0: never). */
    unsigned error_every;        /* every Nth frame flagged V4L2_BUF_FLAG_ERROR */
    unsigned corrupt_every;      /* every Nth frame corrupt (see above) */
    unsigned eagain_every;       /* after every Nth frame, DQBUF says EAGAIN ... */
    unsigned eagain_burst;       /* ... this many times although poll said ready */
    /* Driver lies. */
    int lie_offset;    /* QUERYBUF: offsets off the page grid */
    int lie_length;    /* QUERYBUF: buffers shorter than sizeimage */
    int lie_count;     /* REQBUFS: grants 1 buffer */
    int lie_bpl;       /* G/S_FMT: bytesperline shorter than a row */
    int lie_format;    /* S_FMT: switches to a pixel format nobody asked for */
    int lie_index;     /* DQBUF: an index past the last buffer */
    int lie_bytesused; /* DQBUF: bytesused past the buffer's length */
} fakedev_config_t;

/* The picture of frame n (n counts frames filled from 0), width x height gray,
 * and its JPEG (returns bytes written to dst, 0 if none fits in cap). */
typedef struct {
    void *ctx;
    void (*gray)(void *ctx, uint32_t n, uint8_t *dst, int width, int height, size_t stride);
    size_t (*jpeg)(void *ctx, uint32_t n, uint8_t *dst, size_t cap, int width, int height);
} fakedev_source_t;

typedef struct fakedev fakedev_t;

/* Defaults: 64..1920 x 48..1080 in steps of 16, 640x480, all four formats,
 * single-planar, align 1, pad 0, 2..8 buffers, 30 fps, no faults. */
void fakedev_config_default(fakedev_config_t *cfg);
/* Buffer memory the host must give fakedev_create: max_buffers buffers of
 * the largest sizeimage, each rounded up to pages. */
size_t fakedev_mem_size(const fakedev_config_t *cfg);
/* NULL on a bad config or out of memory. mem: fakedev_mem_size bytes
 * the host can also map to the client (in-process: the same pointer;
 * fakecam: a memfd). */
fakedev_t *fakedev_create(const fakedev_config_t *cfg, const fakedev_source_t *src, uint8_t *mem,
                          size_t mem_size);
void fakedev_destroy(fakedev_t *d);

/* The ioctl: 0 or -errno, as the kernel would answer. */
int fakedev_ioctl(fakedev_t *d, unsigned long request, void *arg);
/* poll(2) events now: POLLIN|POLLRDNORM, POLLERR (not streaming, or
 * streaming with no buffer ever queued: vb2's rule), POLLERR|POLLHUP
 * after unplug, or 0. */
short fakedev_poll(const fakedev_t *d);
/* Makes one frame at time now_us (monotonic): the sequence advances;
 * the oldest queued buffer is filled and moves to the done queue.
 * Returns 1 filled, 0 dropped (no buffer queued), -EINVAL not streaming,
 * -ENODEV unplugged. */
int fakedev_produce(fakedev_t *d, uint64_t now_us);
/* mmap/munmap bookkeeping: checks that (offset, length) is one whole
 * buffer as QUERYBUF gave it (vb2: length <= the buffer's). Returns 0 and
 * the buffer's index, -EINVAL, or -ENODEV after unplug. */
int fakedev_map(fakedev_t *d, off_t offset, size_t length, unsigned *index);
void fakedev_unmap(fakedev_t *d, unsigned index);
/* The device goes away: every ioctl and map answers ENODEV from now on. */
void fakedev_unplug(fakedev_t *d);

/* For tests and hosts. */
typedef struct {
    int streaming, unplugged;
    unsigned buffers, mapped, queued, done;
    uint32_t sequence;            /* next sequence number */
    uint64_t filled, dropped, dequeued;
    int fps;
    int width, height;
    cap_format_t format;
} fakedev_state_t;
void fakedev_state(fakedev_state_t *st, const fakedev_t *d);

#endif /* RECTCAL_FAKEDEV_H */
