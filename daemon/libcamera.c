/*
 * libcamera.c: the libcamera shim's C ABI (libcamera_shim.h) as a capture
 * device (cap_ops_t). The shim does the C++; this adapter does what every
 * backend does (poll with a timeout, frame geometry from the negotiated
 * format, buffer ownership), so it is tested with a fake implementation
 * of the ABI (tests/unit/test_libcamera.c) on machines with no camera.
 * The frames are the formats convert.c takes, so their conversion is the
 * V4L2 backend's, tested there.
 */
#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libcamera_shim.h"

#define LCA_MAX_BUFFERS 32

struct cap_device {
    const struct lcs_api *api;
    lcs_camera_t *cam;
    cap_info_t info;
    int streaming;
    unsigned char held[LCA_MAX_BUFFERS]; /* the caller has it */
    int nheld;
    char err[160];
};

/* Records what failed (ops->error) and returns rc (capture.h). */
#define fail(d, ...) cap_fail((d)->err, sizeof((d)->err), __VA_ARGS__)

/* The shim's message for the last failure, kept as ours. */
static int shim_fail(cap_device_t *d, int rc)
{
    return fail(d, rc, "libcamera %s: %s", d->info.path, d->api->error(d->cam));
}

static const struct lcs_api *real_api(void)
{
#ifdef RECTCAL_HAVE_LIBCAMERA
    return &lcs_libcamera;
#else
    return NULL;
#endif
}

static int lca_open(cap_device_t **out, cap_info_t *info, const cap_config_t *cfg)
{
    cap_device_t *d;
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
    d->api = cfg->lcs ? cfg->lcs : real_api();
    if (!d->api) {
        snprintf(info->error, sizeof(info->error),
                 "rectcald was built without libcamera (install libcamera-dev and rebuild)");
        free(d);
        return -ENOTSUP;
    }
    rc = d->api->open(&d->cam, info, cfg->camera_id, cfg->width, cfg->height, cfg->format,
                      cfg->buffers);
    if (rc < 0) {
        if (!info->error[0])
            snprintf(info->error, sizeof(info->error), "libcamera: %s", strerror(-rc));
        free(d);
        return rc;
    }
    if (info->buffers <= 0 || info->buffers > LCA_MAX_BUFFERS || info->width <= 0 ||
        info->height <= 0 || (unsigned)info->format >= CAP_FMT_COUNT) {
        snprintf(info->error, sizeof(info->error),
                 "libcamera shim reported %d buffers of %dx%d format %d", info->buffers,
                 info->width, info->height, (int)info->format);
        d->api->close(d->cam);
        free(d);
        return -EPROTO;
    }
    d->info = *info;
    *out = d;
    return 0;
}

static int lca_start(cap_device_t *d)
{
    int rc;
    if (!d)
        return -EINVAL;
    if (d->streaming)
        return 0;
    /* The shim's start queues every request, so none may be lent out. */
    if (d->nheld > 0)
        return fail(d, -EBUSY, "libcamera %s: requeue the %d held frame(s) before start",
                    d->info.path, d->nheld);
    rc = d->api->start(d->cam);
    if (rc < 0)
        return shim_fail(d, rc);
    d->streaming = 1;
    return 0;
}

static int lca_pollfd(cap_device_t *d)
{
    return d ? d->api->fd(d->cam) : -1;
}

static int lca_wait(cap_device_t *d, int timeout_ms)
{
    struct pollfd pfd;
    int r;
    if (!d || !d->streaming)
        return d ? fail(d, -EINVAL, "libcamera %s: wait before start", d->info.path) : -EINVAL;
    if (d->nheld >= d->info.buffers)
        return fail(d, -ENOBUFS, "libcamera %s: every buffer is held by the caller",
                    d->info.path);
    pfd.fd = d->api->fd(d->cam);
    pfd.events = POLLIN;
    pfd.revents = 0;
    r = poll(&pfd, 1, timeout_ms);
    if (r < 0)
        return errno == EINTR ? -EINTR
                              : fail(d, -errno, "poll on libcamera %s: %s", d->info.path,
                                     strerror(errno));
    if (r == 0)
        return fail(d, -ETIMEDOUT, "libcamera %s: no frame within %d ms", d->info.path,
                    timeout_ms);
    if (pfd.revents & (POLLERR | POLLHUP | POLLNVAL))
        return fail(d, -ENODEV, "libcamera %s: completion descriptor failed", d->info.path);
    return 0;
}

static int lca_dequeue(cap_device_t *d, cap_frame_t *frame)
{
    lcs_frame_t f;
    int rc;
    if (!d || !frame)
        return -EINVAL;
    memset(frame, 0, sizeof(*frame));
    frame->index = -1;
    memset(&f, 0, sizeof(f));
    rc = d->api->next(d->cam, &f);
    if (rc == -EAGAIN)
        return rc;
    if (rc < 0)
        return shim_fail(d, rc);
    if (f.index < 0 || f.index >= d->info.buffers || d->held[f.index])
        return fail(d, -EPROTO, "libcamera %s: completed buffer %d is not one it had",
                    d->info.path, f.index);
    d->held[f.index] = 1;
    d->nheld++;
    frame->data = f.data;
    frame->bytes = f.bytes;
    frame->width = d->info.width;
    frame->height = d->info.height;
    frame->format = d->info.format;
    frame->bytesperline = d->info.bytesperline;
    frame->sequence = f.sequence;
    frame->timestamp_us = f.timestamp_us;
    frame->index = f.index;
    frame->error = f.error || !f.data || f.bytes == 0;
    return 0;
}

static int lca_requeue(cap_device_t *d, const cap_frame_t *frame)
{
    int rc;
    if (!d || !frame)
        return -EINVAL;
    if (frame->index < 0 || frame->index >= d->info.buffers || !d->held[frame->index])
        return fail(d, -EINVAL, "libcamera %s: requeue of buffer %d, which is not the caller's",
                    d->info.path, frame->index);
    d->held[frame->index] = 0;
    d->nheld--;
    if (!d->streaming)
        return 0; /* stopped: start() queues every request again */
    rc = d->api->requeue(d->cam, frame->index);
    return rc < 0 ? shim_fail(d, rc) : 0;
}

static int lca_stop(cap_device_t *d)
{
    int rc;
    if (!d)
        return -EINVAL;
    if (!d->streaming)
        return 0;
    d->streaming = 0; /* frames the caller holds stay its own until requeued */
    rc = d->api->stop(d->cam);
    return rc < 0 ? shim_fail(d, rc) : 0;
}

static void lca_close(cap_device_t *d)
{
    if (!d)
        return;
    d->api->close(d->cam); /* stops too */
    free(d);
}

static const char *lca_error(const cap_device_t *d)
{
    return d ? d->err : "";
}

const cap_ops_t cap_libcamera_adapter_ops = {
    "libcamera", lca_open,    lca_start, lca_pollfd, lca_wait,
    lca_dequeue, lca_requeue, lca_stop,  lca_close,  lca_error,
};

const cap_ops_t *cap_libcamera_ops(void)
{
    return real_api() ? &cap_libcamera_adapter_ops : NULL;
}
