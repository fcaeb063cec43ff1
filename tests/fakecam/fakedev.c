/*
 * fakedev.c: the fake V4L2 device's protocol (fakedev.h). Where the
 * kernel's behaviour is not obvious the comment names the vb2 or V4L2
 * core rule it follows (drivers/media/common/videobuf2/videobuf2-core.c,
 * Documentation/userspace-api/media/v4l/).
 */
#include "fakedev.h"

#include <errno.h>
#include <poll.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <linux/videodev2.h>

enum { BUF_DEQUEUED, BUF_QUEUED, BUF_DONE };

typedef struct {
    int state;
    unsigned mapped;
    size_t bytesused;
    uint32_t flags, sequence;
    uint64_t ts_us;
} fbuf_t;

struct fakedev {
    fakedev_config_t cfg;
    fakedev_source_t src;
    uint8_t *mem;
    size_t mem_size, page;
    int unplugged;

    /* the format */
    int width, height;
    cap_format_t fmt;
    uint32_t pixfmt; /* what G_FMT reports (a lie may make it none of ours) */
    size_t bpl, sizeimage;
    int fps;

    /* the buffers and vb2's two lists, as FIFOs of indices */
    unsigned nbuf;
    size_t buf_len; /* sizeimage rounded up to pages: the offset step */
    fbuf_t b[FAKEDEV_MAX_BUFFERS];
    unsigned queued[FAKEDEV_MAX_BUFFERS], qhead, qlen;
    unsigned done[FAKEDEV_MAX_BUFFERS], dhead, dlen;
    int streaming, waiting_for_buffers;

    uint32_t sequence;
    uint64_t filled, dropped, dequeued;
    unsigned eagain_left;
    uint8_t *gray; /* max_width * max_height: one frame's picture */
};

/* ---- configuration -------------------------------------------------------- */

void fakedev_config_default(fakedev_config_t *c)
{
    memset(c, 0, sizeof(*c));
    c->min_width = 64;
    c->max_width = 1920;
    c->min_height = 48;
    c->max_height = 1080;
    c->step = 16;
    c->def_width = 640;
    c->def_height = 480;
    c->formats = (1u << CAP_FMT_COUNT) - 1;
    c->align = 1;
    c->min_buffers = 2;
    c->max_buffers = 8;
    c->fps = 30;
}

static size_t page_size(void)
{
    long p = sysconf(_SC_PAGESIZE);
    return p > 0 ? (size_t)p : 4096;
}

static size_t round_up(size_t v, size_t to)
{
    return to > 1 ? (v + to - 1) / to * to : v;
}

static size_t row_bytes(const fakedev_config_t *c, int width, cap_format_t f)
{
    int bpp = cap_format_bpp(f);
    if (bpp == 0)
        return 0;
    return round_up((size_t)width * (size_t)bpp, (size_t)(c->align > 0 ? c->align : 1)) +
           (size_t)c->pad;
}

/* sizeimage as a driver computes it: NV12 has its half-height chroma
 * plane after the luma plane; MJPEG gets a bound like a UVC camera's
 * dwMaxVideoFrameSize. */
static size_t image_bytes(const fakedev_config_t *c, int width, int height, cap_format_t f)
{
    size_t bpl = row_bytes(c, width, f);
    switch (f) {
    case CAP_FMT_NV12: return bpl * (size_t)height + bpl * (size_t)((height + 1) / 2);
    case CAP_FMT_MJPEG: return (size_t)width * (size_t)height * 2 + 16384;
    default: return bpl * (size_t)height;
    }
}

size_t fakedev_mem_size(const fakedev_config_t *c)
{
    size_t most = 0;
    int f;
    for (f = 0; f < CAP_FMT_COUNT; f++) {
        size_t n = image_bytes(c, c->max_width, c->max_height, (cap_format_t)f);
        if ((c->formats & (1u << f)) && n > most)
            most = n;
    }
    return (size_t)c->max_buffers * round_up(most, page_size());
}

static int config_ok(const fakedev_config_t *c)
{
    return c->min_width > 0 && c->min_width <= c->max_width && c->min_height > 0 &&
           c->min_height <= c->max_height && c->step > 0 && c->def_width >= c->min_width &&
           c->def_width <= c->max_width && c->def_height >= c->min_height &&
           c->def_height <= c->max_height && (c->formats & ((1u << CAP_FMT_COUNT) - 1)) &&
           c->min_buffers >= 1 && c->min_buffers <= c->max_buffers &&
           c->max_buffers <= FAKEDEV_MAX_BUFFERS && c->fps > 0;
}

static cap_format_t first_format(const fakedev_config_t *c)
{
    int f;
    for (f = 0; f < CAP_FMT_COUNT; f++)
        if (c->formats & (1u << f))
            return (cap_format_t)f;
    return CAP_FMT_GREY;
}

/* A size as a stepwise driver adjusts it: clamped, then down to the step grid. */
static int adjust(int v, int lo, int hi, int step)
{
    if (v < lo)
        v = lo;
    if (v > hi)
        v = hi;
    return lo + (v - lo) / step * step;
}

static void set_format(fakedev_t *d, int width, int height, cap_format_t f)
{
    d->width = width;
    d->height = height;
    d->fmt = f;
    d->pixfmt = cap_format_fourcc(f);
    d->bpl = row_bytes(&d->cfg, width, f);
    d->sizeimage = image_bytes(&d->cfg, width, height, f);
}

fakedev_t *fakedev_create(const fakedev_config_t *cfg, const fakedev_source_t *src, uint8_t *mem,
                          size_t mem_size)
{
    fakedev_t *d;
    if (!cfg || !src || !src->gray || !mem || !config_ok(cfg) || mem_size < fakedev_mem_size(cfg))
        return NULL;
    d = calloc(1, sizeof(*d));
    if (!d)
        return NULL;
    d->gray = malloc((size_t)cfg->max_width * (size_t)cfg->max_height);
    if (!d->gray) {
        free(d);
        return NULL;
    }
    d->cfg = *cfg;
    d->src = *src;
    d->mem = mem;
    d->mem_size = mem_size;
    d->page = page_size();
    d->fps = cfg->fps;
    set_format(d, cfg->def_width, cfg->def_height, first_format(cfg));
    return d;
}

void fakedev_destroy(fakedev_t *d)
{
    if (!d)
        return;
    free(d->gray);
    free(d);
}

void fakedev_unplug(fakedev_t *d)
{
    d->unplugged = 1;
}

/* ---- format ioctls ---------------------------------------------------------- */

static uint32_t buf_type(const fakedev_t *d)
{
    return d->cfg.mplane ? V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE : V4L2_BUF_TYPE_VIDEO_CAPTURE;
}

static int querycap(fakedev_t *d, struct v4l2_capability *cap)
{
    memset(cap, 0, sizeof(*cap));
    strcpy((char *)cap->driver, "fakedev");
    strcpy((char *)cap->card, "rectcal fake camera");
    strcpy((char *)cap->bus_info, "platform:fakecam");
    cap->version = 0x060100;
    cap->device_caps = (d->cfg.mplane ? V4L2_CAP_VIDEO_CAPTURE_MPLANE : V4L2_CAP_VIDEO_CAPTURE) |
                       V4L2_CAP_STREAMING;
    cap->capabilities = cap->device_caps | V4L2_CAP_DEVICE_CAPS;
    return 0;
}

static int enum_fmt(fakedev_t *d, struct v4l2_fmtdesc *f)
{
    unsigned i = 0;
    int k;
    if (f->type != buf_type(d))
        return -EINVAL;
    for (k = 0; k < CAP_FMT_COUNT; k++) {
        if (!(d->cfg.formats & (1u << k)))
            continue;
        if (i++ == f->index) {
            uint32_t index = f->index, type = f->type;
            memset(f, 0, sizeof(*f));
            f->index = index;
            f->type = type;
            f->flags = k == CAP_FMT_MJPEG ? V4L2_FMT_FLAG_COMPRESSED : 0;
            strcpy((char *)f->description, cap_format_name((cap_format_t)k));
            f->pixelformat = cap_format_fourcc((cap_format_t)k);
            return 0;
        }
    }
    return -EINVAL;
}

/* Fills fmt with the format (width, height, f) as G_FMT reports it. */
static void fill_format(const fakedev_t *d, struct v4l2_format *fmt, int width, int height,
                        cap_format_t f, uint32_t pixfmt)
{
    size_t bpl = row_bytes(&d->cfg, width, f), size = image_bytes(&d->cfg, width, height, f);
    uint32_t type = fmt->type;
    if (d->cfg.lie_bpl && bpl > 0)
        bpl = (size_t)width * (size_t)cap_format_bpp(f) - 2;
    memset(&fmt->fmt, 0, sizeof(fmt->fmt));
    fmt->type = type;
    if (d->cfg.mplane) {
        struct v4l2_pix_format_mplane *mp = &fmt->fmt.pix_mp;
        mp->width = (uint32_t)width;
        mp->height = (uint32_t)height;
        mp->pixelformat = pixfmt;
        mp->field = V4L2_FIELD_NONE;
        mp->colorspace = f == CAP_FMT_MJPEG ? V4L2_COLORSPACE_JPEG : V4L2_COLORSPACE_SRGB;
        mp->num_planes = 1;
        mp->plane_fmt[0].bytesperline = (uint32_t)bpl;
        mp->plane_fmt[0].sizeimage = (uint32_t)size;
    } else {
        struct v4l2_pix_format *p = &fmt->fmt.pix;
        p->width = (uint32_t)width;
        p->height = (uint32_t)height;
        p->pixelformat = pixfmt;
        p->field = V4L2_FIELD_NONE;
        p->colorspace = f == CAP_FMT_MJPEG ? V4L2_COLORSPACE_JPEG : V4L2_COLORSPACE_SRGB;
        p->bytesperline = (uint32_t)bpl;
        p->sizeimage = (uint32_t)size;
    }
}

/* TRY_FMT and S_FMT: a driver adjusts what it cannot do, never refuses
 * (except a wrong buffer type, and S_FMT while buffers exist: EBUSY). */
static int try_fmt(fakedev_t *d, struct v4l2_format *fmt, int set)
{
    uint32_t want_fourcc, w, h;
    int f, width, height;
    cap_format_t chosen = first_format(&d->cfg);
    if (fmt->type != buf_type(d))
        return -EINVAL;
    if (set && d->nbuf > 0)
        return -EBUSY;
    if (d->cfg.mplane) {
        want_fourcc = fmt->fmt.pix_mp.pixelformat;
        w = fmt->fmt.pix_mp.width;
        h = fmt->fmt.pix_mp.height;
    } else {
        want_fourcc = fmt->fmt.pix.pixelformat;
        w = fmt->fmt.pix.width;
        h = fmt->fmt.pix.height;
    }
    for (f = 0; f < CAP_FMT_COUNT; f++)
        if ((d->cfg.formats & (1u << f)) && cap_format_fourcc((cap_format_t)f) == want_fourcc)
            chosen = (cap_format_t)f;
    width = adjust(w > 65535 ? 65535 : (int)w, d->cfg.min_width, d->cfg.max_width, d->cfg.step);
    height =
        adjust(h > 65535 ? 65535 : (int)h, d->cfg.min_height, d->cfg.max_height, d->cfg.step);
    if (set) {
        set_format(d, width, height, chosen);
        if (d->cfg.lie_format)
            d->pixfmt = 0x58585858; /* "XXXX" */
    }
    fill_format(d, fmt, width, height, chosen,
                set ? d->pixfmt : cap_format_fourcc(chosen));
    return 0;
}

static int g_fmt(fakedev_t *d, struct v4l2_format *fmt)
{
    if (fmt->type != buf_type(d))
        return -EINVAL;
    fill_format(d, fmt, d->width, d->height, d->fmt, d->pixfmt);
    return 0;
}

static int parm(fakedev_t *d, struct v4l2_streamparm *p, int set)
{
    if (p->type != buf_type(d))
        return -EINVAL;
    if (set && p->parm.capture.timeperframe.numerator > 0) {
        uint32_t fps = p->parm.capture.timeperframe.denominator /
                       p->parm.capture.timeperframe.numerator;
        d->fps = fps < 1 ? 1 : fps > 240 ? 240 : (int)fps;
    }
    memset(&p->parm, 0, sizeof(p->parm));
    p->parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
    p->parm.capture.timeperframe.numerator = 1;
    p->parm.capture.timeperframe.denominator = (uint32_t)d->fps;
    p->parm.capture.readbuffers = 0;
    return 0;
}

/* ---- buffers ---------------------------------------------------------------- */

static unsigned mapped_buffers(const fakedev_t *d)
{
    unsigned i, n = 0;
    for (i = 0; i < d->nbuf; i++)
        n += d->b[i].mapped > 0;
    return n;
}

static void drop_lists(fakedev_t *d)
{
    unsigned i;
    for (i = 0; i < d->nbuf; i++)
        d->b[i].state = BUF_DEQUEUED;
    d->qhead = d->qlen = d->dhead = d->dlen = 0;
    d->eagain_left = 0;
}

/* vb2_core_reqbufs: EBUSY while streaming or while any buffer is still
 * mapped; count 0 frees; the count is clamped to what the driver can do. */
static int reqbufs(fakedev_t *d, struct v4l2_requestbuffers *r)
{
    unsigned count;
    if (r->type != buf_type(d) || r->memory != V4L2_MEMORY_MMAP)
        return -EINVAL;
    if (d->streaming)
        return -EBUSY;
    if (d->nbuf > 0 && mapped_buffers(d) > 0)
        return -EBUSY;
    drop_lists(d);
    memset(d->b, 0, sizeof(d->b));
    d->nbuf = 0;
    r->capabilities = V4L2_BUF_CAP_SUPPORTS_MMAP;
    if (r->count == 0)
        return 0;
    count = r->count;
    if (count < d->cfg.min_buffers)
        count = d->cfg.min_buffers;
    if (count > d->cfg.max_buffers)
        count = d->cfg.max_buffers;
    d->buf_len = round_up(d->sizeimage, d->page);
    while (count > 0 && count * d->buf_len > d->mem_size)
        count--;
    if (count == 0)
        return -ENOMEM;
    if (d->cfg.lie_count)
        count = 1;
    d->nbuf = count;
    r->count = count;
    return 0;
}

static uint32_t buf_flags(const fakedev_t *d, unsigned i)
{
    uint32_t fl = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
    if (d->b[i].mapped)
        fl |= V4L2_BUF_FLAG_MAPPED;
    if (d->b[i].state == BUF_QUEUED)
        fl |= V4L2_BUF_FLAG_QUEUED;
    if (d->b[i].state == BUF_DONE)
        fl |= V4L2_BUF_FLAG_DONE;
    return fl;
}

static size_t buf_offset(const fakedev_t *d, unsigned i)
{
    return (size_t)i * d->buf_len + (d->cfg.lie_offset ? 64 : 0);
}

/* The checks vb2 makes of a v4l2_buffer the application passes in. */
static int buf_check(const fakedev_t *d, const struct v4l2_buffer *b)
{
    if (b->type != buf_type(d) || b->memory != V4L2_MEMORY_MMAP)
        return -EINVAL;
    if (d->cfg.mplane && (b->length < 1 || !b->m.planes))
        return -EINVAL;
    return 0;
}

static void fill_buf(const fakedev_t *d, struct v4l2_buffer *b, unsigned i)
{
    const fbuf_t *fb = &d->b[i];
    struct v4l2_plane *planes = d->cfg.mplane ? b->m.planes : NULL;
    size_t length = d->cfg.lie_length ? d->sizeimage / 2 : d->buf_len;
    uint32_t type = b->type, memory = b->memory;
    memset(b, 0, sizeof(*b));
    b->type = type;
    b->memory = memory;
    b->index = i;
    b->flags = buf_flags(d, i) | fb->flags;
    b->field = V4L2_FIELD_NONE;
    b->sequence = fb->sequence;
    b->timestamp.tv_sec = (time_t)(fb->ts_us / 1000000);
    b->timestamp.tv_usec = (suseconds_t)(fb->ts_us % 1000000);
    if (planes) {
        memset(&planes[0], 0, sizeof(planes[0]));
        planes[0].length = (uint32_t)length;
        planes[0].m.mem_offset = (uint32_t)buf_offset(d, i);
        planes[0].bytesused = (uint32_t)fb->bytesused;
        b->m.planes = planes;
        b->length = 1;
    } else {
        b->length = (uint32_t)length;
        b->m.offset = (uint32_t)buf_offset(d, i);
        b->bytesused = (uint32_t)fb->bytesused;
    }
}

static int querybuf(fakedev_t *d, struct v4l2_buffer *b)
{
    int rc = buf_check(d, b);
    if (rc)
        return rc;
    if (b->index >= d->nbuf)
        return -EINVAL;
    fill_buf(d, b, b->index);
    return 0;
}

static int qbuf(fakedev_t *d, struct v4l2_buffer *b)
{
    int rc = buf_check(d, b);
    unsigned i;
    if (rc)
        return rc;
    if (d->nbuf == 0 || b->index >= d->nbuf)
        return -EINVAL;
    i = b->index;
    if (d->b[i].state != BUF_DEQUEUED)
        return -EINVAL; /* vb2: "buffer is not in dequeued state" */
    d->b[i].state = BUF_QUEUED;
    d->b[i].flags = 0;
    d->b[i].bytesused = 0;
    d->queued[(d->qhead + d->qlen) % FAKEDEV_MAX_BUFFERS] = i;
    d->qlen++;
    d->waiting_for_buffers = 0;
    fill_buf(d, b, i);
    return 0;
}

static int dqbuf(fakedev_t *d, struct v4l2_buffer *b)
{
    int rc = buf_check(d, b);
    unsigned i;
    if (rc)
        return rc;
    if (!d->streaming)
        return -EINVAL;
    if (d->eagain_left > 0) {
        d->eagain_left--;
        return -EAGAIN;
    }
    if (d->dlen == 0)
        return -EAGAIN; /* the fake is always non-blocking */
    i = d->done[d->dhead];
    d->dhead = (d->dhead + 1) % FAKEDEV_MAX_BUFFERS;
    d->dlen--;
    d->b[i].state = BUF_DEQUEUED;
    d->dequeued++;
    fill_buf(d, b, i);
    if (d->cfg.lie_index)
        b->index = d->nbuf + 3;
    if (d->cfg.lie_bytesused) {
        if (d->cfg.mplane)
            b->m.planes[0].bytesused = (uint32_t)(d->buf_len + 100);
        else
            b->bytesused = (uint32_t)(d->buf_len + 100);
    }
    return 0;
}

static int streamon(fakedev_t *d, const int *type)
{
    if ((uint32_t)*type != buf_type(d) || d->nbuf == 0)
        return -EINVAL;
    if (d->streaming)
        return 0;
    d->streaming = 1;
    d->sequence = 0; /* drivers restart the count at start_streaming */
    /* V4L2's quirk_poll_must_check_waiting_for_buffers: POLLERR until the
     * first QBUF when streaming starts with nothing queued. */
    d->waiting_for_buffers = d->qlen == 0;
    return 0;
}

/* vb2_core_streamoff: every buffer back to the application, dequeued. */
static int streamoff(fakedev_t *d, const int *type)
{
    if ((uint32_t)*type != buf_type(d))
        return -EINVAL;
    d->streaming = 0;
    d->waiting_for_buffers = 0;
    drop_lists(d);
    return 0;
}

int fakedev_ioctl(fakedev_t *d, unsigned long request, void *arg)
{
    if (d->unplugged)
        return -ENODEV;
    if (!arg)
        return -EFAULT;
    switch (request) {
    case VIDIOC_QUERYCAP: return querycap(d, arg);
    case VIDIOC_ENUM_FMT: return enum_fmt(d, arg);
    case VIDIOC_G_FMT: return g_fmt(d, arg);
    case VIDIOC_TRY_FMT: return try_fmt(d, arg, 0);
    case VIDIOC_S_FMT: return try_fmt(d, arg, 1);
    case VIDIOC_G_PARM: return parm(d, arg, 0);
    case VIDIOC_S_PARM: return parm(d, arg, 1);
    case VIDIOC_REQBUFS: return reqbufs(d, arg);
    case VIDIOC_QUERYBUF: return querybuf(d, arg);
    case VIDIOC_QBUF: return qbuf(d, arg);
    case VIDIOC_DQBUF: return dqbuf(d, arg);
    case VIDIOC_STREAMON: return streamon(d, arg);
    case VIDIOC_STREAMOFF: return streamoff(d, arg);
    default: return -ENOTTY;
    }
}

/* vb2_core_poll, for a capture queue. */
short fakedev_poll(const fakedev_t *d)
{
    if (d->unplugged)
        return POLLERR | POLLHUP;
    if (!d->streaming || d->waiting_for_buffers)
        return POLLERR;
    if (d->dlen > 0)
        return POLLIN | POLLRDNORM;
    return 0;
}

/* ---- frames ------------------------------------------------------------------- */

/* A gray picture into the buffer in the device's format. */
static size_t render(fakedev_t *d, uint8_t *dst, size_t cap, uint32_t n)
{
    int x, y, w = d->width, h = d->height;
    const uint8_t *g = d->gray;
    if (d->fmt == CAP_FMT_MJPEG)
        return d->src.jpeg ? d->src.jpeg(d->src.ctx, n, dst, cap, w, h) : 0;
    d->src.gray(d->src.ctx, n, d->gray, w, h, (size_t)w);
    for (y = 0; y < h; y++) {
        uint8_t *row = dst + (size_t)y * d->bpl;
        const uint8_t *src = g + (size_t)y * (size_t)w;
        if (d->fmt == CAP_FMT_YUYV) {
            for (x = 0; x < w; x++) {
                row[2 * x] = src[x];
                row[2 * x + 1] = 128; /* U, V: no colour */
            }
        } else {
            memcpy(row, src, (size_t)w);
        }
        memset(row + (size_t)w * (size_t)cap_format_bpp(d->fmt), 0xEE,
               d->bpl - (size_t)w * (size_t)cap_format_bpp(d->fmt)); /* padding: junk */
    }
    if (d->fmt == CAP_FMT_NV12)
        memset(dst + d->bpl * (size_t)h, 128, d->bpl * (size_t)((h + 1) / 2));
    return d->sizeimage;
}

/* The offset of the first byte of a JPEG's scan data (after the SOS
 * segment), or 0 if there is none. */
static size_t scan_start(const uint8_t *j, size_t len)
{
    size_t i = 2;
    while (i + 4 <= len && j[i] == 0xFF) {
        size_t seg = 2 + ((size_t)j[i + 2] << 8 | j[i + 3]);
        if (j[i + 1] == 0xDA)
            return i + seg < len ? i + seg : 0;
        i += seg;
    }
    return 0;
}

/* Corrupt frame k: MJPEG alternately cut in half (no EOI: "premature end")
 * and with a stray DHT marker in the middle of its scan data ("corrupt
 * data: premature end of data segment"); raw frames cut in half. */
static size_t corrupt(fakedev_t *d, uint8_t *dst, size_t used, uint64_t k)
{
    size_t scan = d->fmt == CAP_FMT_MJPEG ? scan_start(dst, used) : 0;
    if (scan > 0 && (k / d->cfg.corrupt_every) % 2 == 0 && scan + 8 < used) {
        size_t mid = (scan + used - 2) / 2;
        dst[mid] = 0xFF;
        dst[mid + 1] = 0xC4;
        return used;
    }
    return used / 2;
}

int fakedev_produce(fakedev_t *d, uint64_t now_us)
{
    unsigned i;
    fbuf_t *fb;
    uint8_t *dst;
    size_t used;
    uint64_t k;
    if (d->unplugged)
        return -ENODEV;
    if (!d->streaming)
        return -EINVAL;
    if (d->qlen == 0) {
        d->sequence++; /* the frame happened; nobody had a buffer for it */
        d->dropped++;
        return 0;
    }
    i = d->queued[d->qhead];
    d->qhead = (d->qhead + 1) % FAKEDEV_MAX_BUFFERS;
    d->qlen--;
    fb = &d->b[i];
    dst = d->mem + (size_t)i * d->buf_len;
    used = render(d, dst, d->buf_len, (uint32_t)d->filled);
    k = ++d->filled;
    fb->flags = 0;
    if (used == 0)
        fb->flags |= V4L2_BUF_FLAG_ERROR; /* the picture did not fit */
    if (d->cfg.corrupt_every && k % d->cfg.corrupt_every == 0)
        used = corrupt(d, dst, used, k);
    if (d->cfg.error_every && k % d->cfg.error_every == 0)
        fb->flags |= V4L2_BUF_FLAG_ERROR;
    if (d->cfg.eagain_every && k % d->cfg.eagain_every == 0)
        d->eagain_left = d->cfg.eagain_burst;
    fb->bytesused = used;
    fb->sequence = d->sequence++;
    fb->ts_us = now_us;
    fb->state = BUF_DONE;
    d->done[(d->dhead + d->dlen) % FAKEDEV_MAX_BUFFERS] = i;
    d->dlen++;
    return 1;
}

int fakedev_map(fakedev_t *d, off_t offset, size_t length, unsigned *index)
{
    unsigned i;
    if (d->unplugged)
        return -ENODEV;
    for (i = 0; i < d->nbuf; i++) {
        if ((size_t)offset == (size_t)i * d->buf_len && length > 0 && length <= d->buf_len) {
            d->b[i].mapped++;
            *index = i;
            return 0;
        }
    }
    return -EINVAL;
}

void fakedev_unmap(fakedev_t *d, unsigned index)
{
    if (index < d->nbuf && d->b[index].mapped > 0)
        d->b[index].mapped--;
}

void fakedev_state(fakedev_state_t *st, const fakedev_t *d)
{
    memset(st, 0, sizeof(*st));
    st->streaming = d->streaming;
    st->unplugged = d->unplugged;
    st->buffers = d->nbuf;
    st->mapped = mapped_buffers(d);
    st->queued = d->qlen;
    st->done = d->dlen;
    st->sequence = d->sequence;
    st->filled = d->filled;
    st->dropped = d->dropped;
    st->dequeued = d->dequeued;
    st->fps = d->fps;
    st->width = d->width;
    st->height = d->height;
    st->format = d->fmt;
}
