/*
 * v4l2.c: frames from a V4L2 capture device (cap_v4l2_ops), after the
 * kernel's capture.c example and v4l-utils' v4l-helpers.h: mmap streaming
 * with poll timeouts, single- or multi-planar, GREY/YUYV/NV12/MJPEG.
 *
 * Open: the path's links are resolved (so /dev/v4l/by-id/... names work),
 * the node opened non-blocking, QUERYCAP checked for capture + streaming,
 * the formats enumerated and one chosen, S_FMT asked and G_FMT re-read to
 * learn what the driver really chose (size, bytesperline, sizeimage), then
 * REQBUFS/QUERYBUF/mmap. Nothing a driver returns is taken on trust: the
 * buffer count, each buffer's index, length and offset, each dequeued
 * index, bytesused and data_offset are checked, and a lie is -EPROTO (or,
 * for one frame's bytesused, a frame flagged as an error).
 *
 * Every ioctl goes through xioctl (EINTR retried), every ioctl struct is
 * cleared first, and every syscall goes through the cap_sys_t table
 * (v4l2.h), which is how the unit test's in-process fake device gets in.
 */
#define _XOPEN_SOURCE 700 /* realpath */
#include "v4l2.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <linux/videodev2.h>

#define CLEAR(x) memset(&(x), 0, sizeof(x))

/* ---- the real syscalls -------------------------------------------------------- */

static int real_open(void *ctx, const char *path, int flags)
{
    (void)ctx;
    return open(path, flags);
}

static int real_close(void *ctx, int fd)
{
    (void)ctx;
    return close(fd);
}

static int real_ioctl(void *ctx, int fd, unsigned long request, void *arg)
{
    (void)ctx;
    return ioctl(fd, request, arg);
}

static void *real_mmap(void *ctx, void *addr, size_t length, int prot, int flags, int fd,
                       off_t offset)
{
    (void)ctx;
    return mmap(addr, length, prot, flags, fd, offset);
}

static int real_munmap(void *ctx, void *addr, size_t length)
{
    (void)ctx;
    return munmap(addr, length);
}

static int real_poll(void *ctx, struct pollfd *fds, nfds_t nfds, int timeout_ms)
{
    (void)ctx;
    return poll(fds, nfds, timeout_ms);
}

static int real_fstat(void *ctx, int fd, struct stat *st)
{
    (void)ctx;
    return fstat(fd, st);
}

static char *real_realpath(void *ctx, const char *path, char *resolved)
{
    (void)ctx;
    return realpath(path, resolved);
}

const cap_sys_t cap_sys_real = {NULL,      real_open, real_close, real_ioctl,   real_mmap,
                                real_munmap, real_poll, real_fstat, real_realpath};

/* ---- the device ---------------------------------------------------------------- */

typedef struct {
    uint8_t *start; /* NULL: not mapped */
    size_t length;
    int queued;     /* owned by the driver (QBUF'd, not yet DQBUF'd) */
} vbuf_t;

struct cap_device {
    const cap_sys_t *sys;
    int fd;
    uint32_t type; /* V4L2_BUF_TYPE_VIDEO_CAPTURE or _MPLANE */
    int mplane;
    int streaming;
    cap_info_t info;
    uint32_t pixfmt;
    unsigned nbuf;  /* buffers the driver gave and we use (<= CAP_V4L2_MAX_BUFFERS) */
    unsigned nplanes;
    unsigned queued;
    vbuf_t buf[CAP_V4L2_MAX_BUFFERS];
    char err[320];
};

/* Records what failed (ops->error) and returns rc (capture.h). */
#define fail(d, ...) cap_fail((d)->err, sizeof((d)->err), __VA_ARGS__)

static int neg_errno(void)
{
    return errno > 0 ? -errno : -EIO;
}

/* The ioctl, EINTR retried: 0 or -errno. */
static int xioctl(cap_device_t *d, unsigned long request, void *arg)
{
    int r;
    do {
        r = d->sys->ioctl(d->sys->ctx, d->fd, request, arg);
    } while (r == -1 && errno == EINTR);
    return r == -1 ? neg_errno() : 0;
}

/* xioctl, recording "NAME on DEVICE: strerror" on failure (not for EAGAIN). */
static int xioctl_named(cap_device_t *d, unsigned long request, void *arg, const char *name)
{
    int rc = xioctl(d, request, arg);
    if (rc < 0 && rc != -EAGAIN)
        fail(d, rc, "%s on %s: %s", name, d->info.path, strerror(-rc));
    return rc;
}

#define XIOCTL(d, request, arg) xioctl_named((d), (request), (arg), #request)

static size_t page_size(void)
{
    long p = sysconf(_SC_PAGESIZE);
    return p > 0 ? (size_t)p : 4096;
}

static void copy_field(char *dst, size_t size, const uint8_t *src, size_t src_size)
{
    /* The kernel NUL-terminates these; a fake or broken driver may not. */
    snprintf(dst, size, "%.*s", (int)strnlen((const char *)src, src_size), (const char *)src);
}

static void fourcc_str(char out[5], uint32_t f)
{
    int i;
    for (i = 0; i < 4; i++) {
        char c = (char)((f >> (8 * i)) & 0xFF);
        out[i] = (c >= 32 && c < 127) ? c : '?';
    }
    out[4] = '\0';
}

/* Our format for a driver's fourcc; -1 if none. Some cameras call their
 * Motion-JPEG "JPEG": the same frames as far as we are concerned. */
static int format_of(uint32_t fourcc)
{
    int f;
    if (fourcc == V4L2_PIX_FMT_JPEG)
        return CAP_FMT_MJPEG;
    for (f = 0; f < CAP_FMT_COUNT; f++)
        if (cap_format_fourcc((cap_format_t)f) == fourcc)
            return f;
    return -1;
}

/* ---- open: capabilities, format, buffers ---------------------------------------- */

static int check_caps(cap_device_t *d)
{
    struct v4l2_capability cap;
    uint32_t caps;
    int rc;
    CLEAR(cap);
    rc = xioctl(d, VIDIOC_QUERYCAP, &cap);
    if (rc == -ENOTTY || rc == -EINVAL)
        return fail(d, -ENOTTY, "%s is no V4L2 device (VIDIOC_QUERYCAP: %s)", d->info.path,
                    strerror(-rc));
    if (rc < 0)
        return fail(d, rc, "VIDIOC_QUERYCAP on %s: %s", d->info.path, strerror(-rc));
    copy_field(d->info.driver, sizeof(d->info.driver), cap.driver, sizeof(cap.driver));
    copy_field(d->info.card, sizeof(d->info.card), cap.card, sizeof(cap.card));
    copy_field(d->info.bus, sizeof(d->info.bus), cap.bus_info, sizeof(cap.bus_info));
    /* device_caps describes this node; capabilities the whole device. */
    caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
    if (caps & V4L2_CAP_VIDEO_CAPTURE) {
        d->type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    } else if (caps & V4L2_CAP_VIDEO_CAPTURE_MPLANE) {
        d->type = V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE;
        d->mplane = 1;
    } else {
        /* permanent, as for no V4L2 at all: the node never starts to
         * capture (UVC's metadata node beside the camera's, an output) */
        return fail(d, -ENOTTY, "%s (%s) does not capture video (capabilities 0x%08x): a "
                    "metadata or output node? use the capture node, e.g. /dev/video0", d->info.path,
                    d->info.card, (unsigned)caps);
    }
    if (!(caps & V4L2_CAP_STREAMING))
        return fail(d, -ENOTTY, "%s (%s) does not support streaming I/O: use the camera's "
                    "capture node, e.g. /dev/video0", d->info.path, d->info.card);
    d->info.multiplanar = d->mplane;
    return 0;
}

/* Enumerates the formats; picks the asked one or our preference (the
 * uncompressed ones first: no decode, no JPEG artefacts on the edges). */
static int choose_format(cap_device_t *d, int want, uint32_t *fourcc)
{
    static const cap_format_t preference[] = {CAP_FMT_GREY, CAP_FMT_YUYV, CAP_FMT_NV12,
                                              CAP_FMT_MJPEG};
    uint32_t offered[CAP_FMT_COUNT] = {0};
    char list[96] = "";
    unsigned i;
    size_t k;
    int rc;

    for (i = 0; i < 256; i++) {
        struct v4l2_fmtdesc desc;
        char name[5];
        int f;
        CLEAR(desc);
        desc.index = i;
        desc.type = d->type;
        rc = xioctl(d, VIDIOC_ENUM_FMT, &desc);
        if (rc == -EINVAL)
            break; /* the end of the list */
        if (rc < 0)
            return fail(d, rc, "VIDIOC_ENUM_FMT on %s: %s", d->info.path, strerror(-rc));
        f = format_of(desc.pixelformat);
        if (f >= 0 && !offered[f])
            offered[f] = desc.pixelformat;
        fourcc_str(name, desc.pixelformat);
        if (strlen(list) + 6 < sizeof(list))
            snprintf(list + strlen(list), sizeof(list) - strlen(list), "%s%s", *list ? " " : "",
                     name);
    }
    if (want >= 0) {
        if (want >= CAP_FMT_COUNT || !offered[want])
            return fail(d, -ENOTSUP, "%s does not offer %s (it offers: %s)", d->info.path,
                        cap_format_name((cap_format_t)want), *list ? list : "nothing");
        *fourcc = offered[want];
        return 0;
    }
    for (k = 0; k < sizeof(preference) / sizeof(preference[0]); k++) {
        if (offered[preference[k]]) {
            *fourcc = offered[preference[k]];
            return 0;
        }
    }
    return fail(d, -ENOTSUP, "%s offers none of GREY, YUYV, NV12, MJPG (it offers: %s)",
                d->info.path, *list ? list : "nothing");
}

/* G_FMT into a cleared fmt of our buffer type. */
static int get_format(cap_device_t *d, struct v4l2_format *fmt)
{
    CLEAR(*fmt);
    fmt->type = d->type;
    return XIOCTL(d, VIDIOC_G_FMT, fmt);
}

/* A cleared v4l2_buffer of our queue (our type, MMAP); multi-planar, with
 * planes (VIDEO_MAX_PLANES entries, cleared) of which nplanes are in use. */
static void buffer_init(const cap_device_t *d, struct v4l2_buffer *buf,
                        struct v4l2_plane *planes, unsigned nplanes)
{
    memset(buf, 0, sizeof(*buf));
    memset(planes, 0, VIDEO_MAX_PLANES * sizeof(*planes));
    buf->type = d->type;
    buf->memory = V4L2_MEMORY_MMAP;
    if (d->mplane) {
        buf->m.planes = planes;
        buf->length = nplanes;
    }
}

/* S_FMT, then G_FMT: the driver's word on what it does, checked. */
static int negotiate(cap_device_t *d, const cap_config_t *cfg, uint32_t fourcc)
{
    struct v4l2_format fmt;
    uint32_t width, height, pixfmt, field, bpl, size;
    int rc, f, bpp;
    size_t luma, need;
    char name[5];

    rc = get_format(d, &fmt);
    if (rc < 0)
        return rc;
    /* Start from the current format so fields we do not set stay sane. */
    if (d->mplane) {
        if (cfg->width > 0)
            fmt.fmt.pix_mp.width = (uint32_t)cfg->width;
        if (cfg->height > 0)
            fmt.fmt.pix_mp.height = (uint32_t)cfg->height;
        fmt.fmt.pix_mp.pixelformat = fourcc;
        fmt.fmt.pix_mp.field = V4L2_FIELD_NONE;
        fmt.fmt.pix_mp.num_planes = 1;
        fmt.fmt.pix_mp.plane_fmt[0].bytesperline = 0; /* the driver's choice */
        fmt.fmt.pix_mp.plane_fmt[0].sizeimage = 0;
    } else {
        if (cfg->width > 0)
            fmt.fmt.pix.width = (uint32_t)cfg->width;
        if (cfg->height > 0)
            fmt.fmt.pix.height = (uint32_t)cfg->height;
        fmt.fmt.pix.pixelformat = fourcc;
        fmt.fmt.pix.field = V4L2_FIELD_NONE;
        fmt.fmt.pix.bytesperline = 0;
        fmt.fmt.pix.sizeimage = 0;
    }
    rc = XIOCTL(d, VIDIOC_S_FMT, &fmt);
    if (rc == -EBUSY)
        return fail(d, rc, "VIDIOC_S_FMT on %s: device busy (another program is using it?)",
                    d->info.path);
    if (rc < 0)
        return rc;

    rc = get_format(d, &fmt);
    if (rc < 0)
        return rc;
    if (d->mplane) {
        const struct v4l2_pix_format_mplane *mp = &fmt.fmt.pix_mp;
        if (mp->num_planes < 1 || mp->num_planes > VIDEO_MAX_PLANES)
            return fail(d, -EPROTO, "%s: driver reports %u planes", d->info.path,
                        (unsigned)mp->num_planes);
        width = mp->width;
        height = mp->height;
        pixfmt = mp->pixelformat;
        field = mp->field;
        bpl = mp->plane_fmt[0].bytesperline;
        size = mp->plane_fmt[0].sizeimage;
        d->nplanes = mp->num_planes;
    } else {
        width = fmt.fmt.pix.width;
        height = fmt.fmt.pix.height;
        pixfmt = fmt.fmt.pix.pixelformat;
        field = fmt.fmt.pix.field;
        bpl = fmt.fmt.pix.bytesperline;
        size = fmt.fmt.pix.sizeimage;
        d->nplanes = 1;
    }
    fourcc_str(name, pixfmt);
    f = format_of(pixfmt);
    if (f < 0)
        return fail(d, -ENOTSUP, "%s: driver switched to pixel format %s, which we do not take",
                    d->info.path, name);
    if (width == 0 || height == 0 || width > 32767 || height > 32767)
        return fail(d, -EPROTO, "%s: driver reports a %ux%u frame", d->info.path,
                    (unsigned)width, (unsigned)height);
    if (field != V4L2_FIELD_NONE && field != V4L2_FIELD_ANY && field != V4L2_FIELD_INTERLACED &&
        field != V4L2_FIELD_INTERLACED_TB && field != V4L2_FIELD_INTERLACED_BT)
        return fail(d, -ENOTSUP, "%s: field order %u (separate fields) is not supported",
                    d->info.path, (unsigned)field);
    bpp = cap_format_bpp((cap_format_t)f);
    if (bpp > 0) {
        luma = (size_t)width * (size_t)bpp;
        if (bpl == 0)
            bpl = (uint32_t)luma; /* drivers may leave it to us for packed formats */
        if (bpl < luma)
            return fail(d, -EPROTO, "%s: bytesperline %u is less than a %ux%s row (%zu)",
                        d->info.path, (unsigned)bpl, (unsigned)width, name, luma);
        need = (size_t)bpl * height;
        if (f == CAP_FMT_NV12 && d->nplanes == 1)
            need += (size_t)bpl * ((height + 1) / 2);
        if (size == 0)
            size = (uint32_t)need;
        if (size < need)
            return fail(d, -EPROTO, "%s: sizeimage %u is less than a %ux%u %s frame (%zu)",
                        d->info.path, (unsigned)size, (unsigned)width, (unsigned)height, name,
                        need);
    } else {
        bpl = 0;
    }
    d->pixfmt = pixfmt;
    d->info.width = (int)width;
    d->info.height = (int)height;
    d->info.format = (cap_format_t)f;
    d->info.bytesperline = bpl;
    d->info.sizeimage = size;
    return 0;
}

/* The frame rate, if asked and the driver has one to set; not fatal. */
static void set_rate(cap_device_t *d, int fps)
{
    struct v4l2_streamparm parm;
    CLEAR(parm);
    parm.type = d->type;
    if (fps <= 0 || xioctl(d, VIDIOC_G_PARM, &parm) < 0 ||
        !(parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME))
        return;
    CLEAR(parm);
    parm.type = d->type;
    parm.parm.capture.timeperframe.numerator = 1;
    parm.parm.capture.timeperframe.denominator = (uint32_t)fps;
    (void)xioctl(d, VIDIOC_S_PARM, &parm);
}

static int map_buffers(cap_device_t *d, int want)
{
    struct v4l2_requestbuffers req;
    size_t page = page_size();
    unsigned i, count = want > 0 ? (unsigned)want : 4;
    int rc;

    if (count < 2)
        count = 2;
    if (count > CAP_V4L2_MAX_BUFFERS)
        count = CAP_V4L2_MAX_BUFFERS;
    CLEAR(req);
    req.count = count;
    req.type = d->type;
    req.memory = V4L2_MEMORY_MMAP;
    rc = xioctl(d, VIDIOC_REQBUFS, &req);
    if (rc == -EINVAL)
        return fail(d, -ENOTSUP, "%s does not support memory-mapped streaming", d->info.path);
    if (rc < 0)
        return fail(d, rc, "VIDIOC_REQBUFS on %s: %s", d->info.path, strerror(-rc));
    /* A driver may give more than asked (its minimum); we use what we can
     * hold. Set before any check, so a failure frees them (REQBUFS 0). */
    d->nbuf = req.count < CAP_V4L2_MAX_BUFFERS ? req.count : CAP_V4L2_MAX_BUFFERS;
    d->info.buffers = (int)d->nbuf;
    if (req.count < 2)
        return fail(d, -ENOMEM, "%s: the driver gave %u buffer(s), 2 are needed", d->info.path,
                    (unsigned)req.count);

    for (i = 0; i < d->nbuf; i++) {
        struct v4l2_buffer buf;
        struct v4l2_plane planes[VIDEO_MAX_PLANES];
        size_t length;
        off_t offset;
        void *p;
        buffer_init(d, &buf, planes, VIDEO_MAX_PLANES);
        buf.index = i;
        rc = XIOCTL(d, VIDIOC_QUERYBUF, &buf);
        if (rc < 0)
            return rc;
        if (buf.index != i || buf.type != d->type || buf.memory != V4L2_MEMORY_MMAP)
            return fail(d, -EPROTO, "%s: VIDIOC_QUERYBUF %u answered for buffer %u", d->info.path,
                        i, (unsigned)buf.index);
        if (d->mplane) {
            if (buf.length < 1 || buf.length > VIDEO_MAX_PLANES)
                return fail(d, -EPROTO, "%s: buffer %u has %u planes", d->info.path, i,
                            (unsigned)buf.length);
            length = planes[0].length;
            offset = (off_t)planes[0].m.mem_offset;
        } else {
            length = buf.length;
            offset = (off_t)buf.m.offset;
        }
        if (length == 0 || length < d->info.sizeimage)
            return fail(d, -EPROTO, "%s: buffer %u is %zu bytes, the format needs %zu",
                        d->info.path, i, length, d->info.sizeimage);
        if ((size_t)offset % page != 0)
            return fail(d, -EPROTO, "%s: buffer %u's offset 0x%lx is not page-aligned",
                        d->info.path, i, (unsigned long)offset);
        p = d->sys->mmap(d->sys->ctx, NULL, length, PROT_READ, MAP_SHARED, d->fd, offset);
        if (p == MAP_FAILED)
            return fail(d, neg_errno(), "mmap of buffer %u of %s: %s", i, d->info.path,
                        strerror(errno));
        d->buf[i].start = p;
        d->buf[i].length = length;
    }
    return 0;
}

static void unmap_buffers(cap_device_t *d)
{
    struct v4l2_requestbuffers req;
    unsigned i;
    /* Unmapped first: vb2 refuses to free buffers that are still mapped. */
    for (i = 0; i < d->nbuf; i++) {
        if (d->buf[i].start) {
            d->sys->munmap(d->sys->ctx, d->buf[i].start, d->buf[i].length);
            d->buf[i].start = NULL;
        }
    }
    if (d->nbuf > 0) {
        /* Frees the driver's buffers; fails harmlessly on a gone device.
         * (A driver that gave 0 buffers has none to free.) */
        CLEAR(req);
        req.count = 0;
        req.type = d->type;
        req.memory = V4L2_MEMORY_MMAP;
        (void)xioctl(d, VIDIOC_REQBUFS, &req);
    }
    d->nbuf = 0;
}

static void v4l2_close(cap_device_t *d);

static int v4l2_open(cap_device_t **out, cap_info_t *info, const cap_config_t *cfg)
{
    cap_device_t *d;
    const char *path;
    char resolved[PATH_MAX];
    struct stat st;
    uint32_t fourcc = 0;
    int rc;

    if (!out || !info || !cfg)
        return -EINVAL;
    *out = NULL;
    memset(info, 0, sizeof(*info));
    d = calloc(1, sizeof(*d));
    if (!d) {
        snprintf(info->error, sizeof(info->error), "out of memory");
        return -ENOMEM;
    }
    d->sys = cfg->sys ? cfg->sys : &cap_sys_real;
    d->fd = -1;
    path = cfg->path ? cfg->path : "/dev/video0";
    snprintf(d->info.path, sizeof(d->info.path), "%s", path);

    if (!d->sys->realpath(d->sys->ctx, path, resolved)) {
        rc = fail(d, neg_errno(), "%s: %s", path, strerror(errno));
        goto fail_free;
    }
    if (strlen(resolved) >= sizeof(d->info.path)) {
        rc = fail(d, -ENAMETOOLONG, "%s: device name too long", path);
        goto fail_free;
    }
    memcpy(d->info.path, resolved, strlen(resolved) + 1); /* fits: checked above */
    d->fd = d->sys->open(d->sys->ctx, resolved, O_RDWR | O_NONBLOCK | O_CLOEXEC);
    if (d->fd < 0) {
        rc = fail(d, neg_errno(), "cannot open %s: %s", resolved, strerror(errno));
        goto fail_free;
    }
    if (d->sys->fstat(d->sys->ctx, d->fd, &st) < 0) {
        rc = fail(d, neg_errno(), "fstat %s: %s", resolved, strerror(errno));
        goto fail_close;
    }
    if (!S_ISCHR(st.st_mode)) {
        rc = fail(d, -ENOTTY, "%s is not a device node", resolved);
        goto fail_close;
    }
    rc = check_caps(d);
    if (rc < 0)
        goto fail_close;
    rc = choose_format(d, cfg->format, &fourcc);
    if (rc < 0)
        goto fail_close;
    rc = negotiate(d, cfg, fourcc);
    if (rc < 0)
        goto fail_close;
    set_rate(d, cfg->fps);
    rc = map_buffers(d, cfg->buffers);
    if (rc < 0)
        goto fail_unmap;
    *info = d->info;
    *out = d;
    return 0;

fail_unmap:
    unmap_buffers(d);
fail_close:
    d->sys->close(d->sys->ctx, d->fd);
fail_free:
    *info = d->info;
    snprintf(info->error, sizeof(info->error), "%s", d->err);
    free(d);
    return rc;
}

/* ---- streaming ------------------------------------------------------------------- */

static int queue_buffer(cap_device_t *d, unsigned i)
{
    struct v4l2_buffer buf;
    struct v4l2_plane planes[VIDEO_MAX_PLANES];
    int rc;
    buffer_init(d, &buf, planes, d->nplanes);
    buf.index = i;
    rc = XIOCTL(d, VIDIOC_QBUF, &buf);
    if (rc < 0)
        return rc;
    d->buf[i].queued = 1;
    d->queued++;
    return 0;
}

static int v4l2_start(cap_device_t *d)
{
    int type, rc;
    unsigned i;
    if (!d)
        return -EINVAL;
    if (d->streaming)
        return 0;
    for (i = 0; i < d->nbuf; i++) {
        if (!d->buf[i].queued) {
            rc = queue_buffer(d, i);
            if (rc < 0)
                return rc;
        }
    }
    type = (int)d->type;
    rc = XIOCTL(d, VIDIOC_STREAMON, &type);
    if (rc < 0)
        return rc;
    d->streaming = 1;
    return 0;
}

static int v4l2_pollfd(cap_device_t *d)
{
    return d ? d->fd : -1;
}

static int v4l2_wait(cap_device_t *d, int timeout_ms)
{
    struct pollfd pfd;
    int r;
    if (!d || !d->streaming)
        return d ? fail(d, -EINVAL, "%s: wait before start", d->info.path) : -EINVAL;
    if (d->queued == 0)
        return fail(d, -ENOBUFS, "%s: every buffer is held by the caller; requeue frames",
                    d->info.path);
    pfd.fd = d->fd;
    pfd.events = POLLIN;
    pfd.revents = 0;
    r = d->sys->poll(d->sys->ctx, &pfd, 1, timeout_ms);
    if (r < 0) {
        if (errno == EINTR)
            return -EINTR;
        return fail(d, neg_errno(), "poll on %s: %s", d->info.path, strerror(errno));
    }
    if (r == 0)
        return fail(d, -ETIMEDOUT, "%s: no frame within %d ms", d->info.path, timeout_ms);
    /* POLLERR with buffers queued while streaming: the device is gone or
     * its queue is in error; either way only a reopen brings it back. */
    if (pfd.revents & (POLLERR | POLLHUP | POLLNVAL))
        return fail(d, -ENODEV, "poll on %s:%s%s%s (device unplugged?)", d->info.path,
                    (pfd.revents & POLLERR) ? " POLLERR" : "",
                    (pfd.revents & POLLHUP) ? " POLLHUP" : "",
                    (pfd.revents & POLLNVAL) ? " POLLNVAL" : "");
    return 0;
}

static int v4l2_dequeue(cap_device_t *d, cap_frame_t *frame)
{
    struct v4l2_buffer buf;
    struct v4l2_plane planes[VIDEO_MAX_PLANES];
    size_t used, offset = 0;
    unsigned i;
    int rc;

    if (!d || !frame)
        return -EINVAL;
    memset(frame, 0, sizeof(*frame));
    frame->index = -1;
    buffer_init(d, &buf, planes, d->nplanes);
    rc = XIOCTL(d, VIDIOC_DQBUF, &buf);
    if (rc < 0)
        return rc; /* -EAGAIN: none yet; -ENODEV: gone; -EIO: a driver error */
    i = buf.index;
    if (i >= d->nbuf || !d->buf[i].queued)
        return fail(d, -EPROTO, "%s: VIDIOC_DQBUF gave buffer %u, which was not queued (of %u)",
                    d->info.path, i, d->nbuf);
    d->buf[i].queued = 0;
    d->queued--;
    if (d->mplane) {
        if (buf.length < 1) {
            used = 0;
        } else {
            used = planes[0].bytesused;
            offset = planes[0].data_offset;
        }
    } else {
        used = buf.bytesused;
    }
    frame->error = (buf.flags & V4L2_BUF_FLAG_ERROR) != 0;
    /* A driver's bytesused past the buffer, or a data offset past the
     * data, would have us read beyond the mapping: flag, clamp, move on. */
    if (used > d->buf[i].length) {
        used = d->buf[i].length;
        frame->error = 1;
    }
    if (offset > used) {
        offset = used;
        frame->error = 1;
    }
    if (used == offset)
        frame->error = 1; /* nothing arrived */
    frame->data = d->buf[i].start + offset;
    frame->bytes = used - offset;
    frame->width = d->info.width;
    frame->height = d->info.height;
    frame->format = d->info.format;
    frame->bytesperline = d->info.bytesperline;
    frame->sequence = buf.sequence;
    frame->timestamp_us =
        (uint64_t)buf.timestamp.tv_sec * 1000000u + (uint64_t)buf.timestamp.tv_usec;
    frame->index = (int)i;
    frame->name = NULL;
    return 0;
}

static int v4l2_requeue(cap_device_t *d, const cap_frame_t *frame)
{
    if (!d || !frame)
        return -EINVAL;
    if (frame->index < 0 || (unsigned)frame->index >= d->nbuf || d->buf[frame->index].queued)
        return fail(d, -EINVAL, "%s: requeue of buffer %d, which is not the caller's",
                    d->info.path, frame->index);
    return queue_buffer(d, (unsigned)frame->index);
}

/* STREAMOFF returns every buffer to us, queued or done. */
static int v4l2_stop(cap_device_t *d)
{
    int type, rc;
    unsigned i;
    if (!d)
        return -EINVAL;
    if (!d->streaming)
        return 0;
    type = (int)d->type;
    rc = XIOCTL(d, VIDIOC_STREAMOFF, &type);
    d->streaming = 0;
    for (i = 0; i < d->nbuf; i++)
        d->buf[i].queued = 0;
    d->queued = 0;
    return rc;
}

static void v4l2_close(cap_device_t *d)
{
    if (!d)
        return;
    (void)v4l2_stop(d);
    unmap_buffers(d);
    if (d->fd >= 0)
        d->sys->close(d->sys->ctx, d->fd);
    free(d);
}

static const char *v4l2_error(const cap_device_t *d)
{
    return d ? d->err : "";
}

const cap_ops_t cap_v4l2_ops = {
    "v4l2",      v4l2_open,    v4l2_start, v4l2_pollfd, v4l2_wait,
    v4l2_dequeue, v4l2_requeue, v4l2_stop,  v4l2_close,  v4l2_error,
};
