/*
 * test_libcamera.c: the libcamera backend through its C ABI. Two halves:
 *  - the cap_ops_t adapter (daemon/libcamera.c) over a fake implementation
 *    of the ABI (libcamera_shim.h): frames flow with the negotiated
 *    geometry, buffer ownership is enforced, "no camera" and shim lies
 *    become clear errors, waits time out;
 *  - the real shim (daemon/libcamera_shim.cpp, when built): it starts the
 *    real camera manager, and on a machine without a camera (containers,
 *    CI) open reports -ENODEV with a message saying so, cleanly. With a
 *    camera attached it must stream one frame. Built without libcamera
 *    (and as build/tests/test_libcamera_without, linked with the adapter
 *    built so whether or not the build has libcamera: Makefile, NOLC_DIR),
 *    cap_libcamera_ops() is NULL and the adapter's open without a fake
 *    refuses: -ENOTSUP, saying how to get libcamera, nothing allocated.
 */
#define _DEFAULT_SOURCE /* eventfd */
#include "testutil.h"

#include <errno.h>
#include <string.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include "../../daemon/libcamera_shim.h"

/* ---- a fake implementation of the ABI ----------------------------------------- */

#define FAKE_W 64
#define FAKE_H 48
#define FAKE_BUFS 3

struct lcs_camera {
    int efd;
    int started;
    uint8_t pixels[FAKE_BUFS][FAKE_W * 2 * FAKE_H];
    int queued[FAKE_BUFS];
    int done[FAKE_BUFS], ndone;
    uint32_t seq;
    int bad_index;  /* next() answers an index it never had */
    int error_next; /* the next completion failed */
    int errors[FAKE_BUFS];
    char err[64];
};

static struct lcs_camera fake_cam;
static int fake_no_camera, fake_bad_info, fake_closed;

static int f_open(lcs_camera_t **cam, cap_info_t *info, const char *id, int w, int h,
                  int format, int buffers)
{
    (void)w;
    (void)h;
    (void)buffers;
    if (fake_no_camera || (id && strcmp(id, "fake0") != 0)) {
        snprintf(info->error, sizeof(info->error), "libcamera found no camera%s%s",
                 id ? " with id " : "", id ? id : "");
        return -ENODEV;
    }
    if (format >= 0 && format != CAP_FMT_YUYV) {
        snprintf(info->error, sizeof(info->error), "camera fake0 offers only YUYV");
        return -ENOTSUP;
    }
    memset(&fake_cam, 0, sizeof(fake_cam));
    fake_cam.efd = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    assert_true(fake_cam.efd >= 0);
    snprintf(info->path, sizeof(info->path), "fake0");
    snprintf(info->card, sizeof(info->card), "fake sensor");
    info->width = FAKE_W;
    info->height = FAKE_H;
    info->format = CAP_FMT_YUYV;
    info->bytesperline = FAKE_W * 2;
    info->sizeimage = sizeof(fake_cam.pixels[0]);
    info->buffers = fake_bad_info ? 0 : FAKE_BUFS;
    fake_closed = 0;
    *cam = &fake_cam;
    return 0;
}

static int f_start(lcs_camera_t *c)
{
    int i;
    c->started = 1;
    for (i = 0; i < FAKE_BUFS; i++)
        c->queued[i] = 1;
    return 0;
}

static int f_fd(lcs_camera_t *c)
{
    return c->efd;
}

/* The camera thread's part: a queued request completes. */
static int fake_complete(lcs_camera_t *c)
{
    int i;
    uint64_t one = 1;
    for (i = 0; i < FAKE_BUFS; i++) {
        if (c->queued[i]) {
            int x, y;
            c->queued[i] = 0;
            for (y = 0; y < FAKE_H; y++)
                for (x = 0; x < FAKE_W; x++) {
                    c->pixels[i][y * FAKE_W * 2 + 2 * x] = (uint8_t)(x + y + c->seq);
                    c->pixels[i][y * FAKE_W * 2 + 2 * x + 1] = 128;
                }
            c->errors[i] = c->error_next;
            c->error_next = 0;
            c->done[c->ndone++] = i;
            assert_int_equal(write(c->efd, &one, sizeof(one)), sizeof(one));
            return i;
        }
    }
    return -1;
}

static int f_next(lcs_camera_t *c, lcs_frame_t *f)
{
    uint64_t v;
    int i;
    if (c->ndone == 0) {
        (void)!read(c->efd, &v, sizeof(v)); /* drained: not readable */
        return -EAGAIN;
    }
    i = c->done[0];
    memmove(c->done, c->done + 1, sizeof(int) * (size_t)--c->ndone);
    if (c->ndone == 0)
        (void)!read(c->efd, &v, sizeof(v));
    f->data = c->pixels[i];
    f->bytes = sizeof(c->pixels[i]);
    f->sequence = c->seq++;
    f->timestamp_us = 1000u * f->sequence;
    f->index = c->bad_index ? 7 : i;
    f->error = c->errors[i];
    return 0;
}

static int f_requeue(lcs_camera_t *c, int index)
{
    if (index < 0 || index >= FAKE_BUFS || c->queued[index]) {
        snprintf(c->err, sizeof(c->err), "buffer %d not the caller's", index);
        return -EINVAL;
    }
    c->queued[index] = 1;
    return 0;
}

static int f_stop(lcs_camera_t *c)
{
    int i;
    c->started = 0;
    c->ndone = 0;
    for (i = 0; i < FAKE_BUFS; i++)
        c->queued[i] = 0;
    return 0;
}

static void f_close(lcs_camera_t *c)
{
    if (!c)
        return;
    close(c->efd);
    fake_closed = 1;
}

static const char *f_error(const lcs_camera_t *c)
{
    return c ? c->err : "";
}

static int f_list(char *buf, size_t size)
{
    snprintf(buf, size, "fake0\n");
    return 1;
}

static const struct lcs_api fake_api = {f_open,    f_start, f_fd,    f_next, f_requeue,
                                        f_stop,    f_close, f_error, f_list};

static cap_config_t fake_config(void)
{
    cap_config_t c;
    memset(&c, 0, sizeof(c));
    c.format = -1;
    c.lcs = &fake_api;
    return c;
}

/* ---- the adapter -------------------------------------------------------------------- */

static void adapter_streams_frames_with_the_negotiated_geometry(void **state)
{
    const cap_ops_t *ops = &cap_libcamera_adapter_ops;
    cap_config_t c = fake_config();
    cap_info_t info;
    cap_device_t *dev;
    int i;
    (void)state;
    assert_int_equal(ops->open(&dev, &info, &c), 0);
    assert_string_equal(info.path, "fake0");
    assert_int_equal(ops->start(dev), 0);
    assert_int_equal(ops->pollfd(dev), fake_cam.efd);
    assert_int_equal(ops->wait(dev, 0), -ETIMEDOUT);
    for (i = 0; i < 5; i++) {
        cap_frame_t fr, none;
        rectcal_image_t im;
        fake_complete(&fake_cam);
        assert_int_equal(ops->wait(dev, 1000), 0);
        assert_int_equal(ops->dequeue(dev, &fr), 0);
        assert_int_equal(fr.sequence, i);
        assert_int_equal(fr.width, FAKE_W);
        assert_int_equal(fr.format, CAP_FMT_YUYV);
        assert_int_equal(cap_frame_gray(&im, &fr, NULL, 0), 0);
        assert_int_equal(im.data[5 * im.stride + 7 * im.step], (uint8_t)(5 + 7 + i));
        assert_int_equal(ops->dequeue(dev, &none), -EAGAIN);
        assert_int_equal(none.index, -1);
        assert_int_equal(ops->requeue(dev, &fr), 0);
    }
    ops->close(dev);
    assert_true(fake_closed);
}

static void adapter_enforces_buffer_ownership(void **state)
{
    const cap_ops_t *ops = &cap_libcamera_adapter_ops;
    cap_config_t c = fake_config();
    cap_info_t info;
    cap_device_t *dev;
    cap_frame_t fr[FAKE_BUFS];
    int i;
    (void)state;
    assert_int_equal(ops->open(&dev, &info, &c), 0);
    assert_int_equal(ops->start(dev), 0);
    for (i = 0; i < FAKE_BUFS; i++) {
        fake_complete(&fake_cam);
        assert_int_equal(ops->dequeue(dev, &fr[i]), 0);
    }
    assert_int_equal(ops->wait(dev, 10), -ENOBUFS);
    assert_int_equal(ops->requeue(dev, &fr[0]), 0);
    assert_int_equal(ops->requeue(dev, &fr[0]), -EINVAL);
    assert_int_equal(ops->stop(dev), 0);
    assert_int_equal(ops->start(dev), -EBUSY); /* two frames still lent out */
    assert_non_null(strstr(ops->error(dev), "held"));
    assert_int_equal(ops->requeue(dev, &fr[1]), 0);
    assert_int_equal(ops->requeue(dev, &fr[2]), 0);
    assert_int_equal(ops->start(dev), 0);
    fake_complete(&fake_cam);
    assert_int_equal(ops->dequeue(dev, &fr[0]), 0);
    ops->close(dev);
}

static void adapter_flags_failed_requests_and_catches_shim_lies(void **state)
{
    const cap_ops_t *ops = &cap_libcamera_adapter_ops;
    cap_config_t c = fake_config();
    cap_info_t info;
    cap_device_t *dev;
    cap_frame_t fr;
    (void)state;
    assert_int_equal(ops->open(&dev, &info, &c), 0);
    assert_int_equal(ops->start(dev), 0);
    fake_cam.error_next = 1;
    fake_complete(&fake_cam);
    assert_int_equal(ops->dequeue(dev, &fr), 0);
    assert_true(fr.error);
    assert_int_equal(ops->requeue(dev, &fr), 0);
    fake_cam.bad_index = 1;
    fake_complete(&fake_cam);
    assert_int_equal(ops->dequeue(dev, &fr), -EPROTO);
    ops->close(dev);

    fake_bad_info = 1;
    assert_int_equal(ops->open(&dev, &info, &c), -EPROTO);
    assert_non_null(strstr(info.error, "0 buffers"));
    assert_true(fake_closed);
    fake_bad_info = 0;
}

static void adapter_reports_no_camera_as_enodev(void **state)
{
    const cap_ops_t *ops = &cap_libcamera_adapter_ops;
    cap_config_t c = fake_config();
    cap_info_t info;
    cap_device_t *dev = (cap_device_t *)&c;
    (void)state;
    fake_no_camera = 1;
    assert_int_equal(ops->open(&dev, &info, &c), -ENODEV);
    assert_null(dev);
    assert_string_equal(info.error, "libcamera found no camera");
    fake_no_camera = 0;
    c.camera_id = "/base/soc/i2c0mux/i2c@1/imx219@10";
    assert_int_equal(ops->open(&dev, &info, &c), -ENODEV);
    assert_non_null(strstr(info.error, "imx219"));
    c.camera_id = NULL;
    c.format = CAP_FMT_NV12;
    assert_int_equal(ops->open(&dev, &info, &c), -ENOTSUP);
}

/* ---- the real shim ---------------------------------------------------------------- */

static void real_camera_manager_reports_no_camera_cleanly(void **state)
{
    const cap_ops_t *ops = cap_libcamera_ops();
    cap_config_t c;
    cap_info_t info;
    cap_device_t *dev = NULL;
    int rc;
    (void)state;
    memset(&c, 0, sizeof(c));
    c.format = -1;
    if (!ops) {
        print_message("built without libcamera: cap_libcamera_ops() is NULL\n");
        dev = (cap_device_t *)&c; /* must be set to NULL */
        rc = cap_libcamera_adapter_ops.open(&dev, &info, &c);
        print_message("the adapter's own open: %d (%s) %s\n", rc, strerror(-rc), info.error);
        assert_int_equal(rc, -ENOTSUP);
        assert_null(dev);
        assert_non_null(strstr(info.error, "built without libcamera (install libcamera-dev"));
        return;
    }
    rc = ops->open(&dev, &info, &c);
    print_message("libcamera open: %d (%s) %s\n", rc, rc ? strerror(-rc) : "ok",
                  rc ? info.error : info.path);
    if (rc == -ENODEV) {
        assert_null(dev);
        assert_non_null(strstr(info.error, "no camera"));
        return;
    }
    /* A camera is attached: it must give one frame within 5 s. */
    assert_int_equal(rc, 0);
    assert_int_equal(ops->start(dev), 0);
    for (;;) {
        cap_frame_t fr;
        assert_int_equal(ops->wait(dev, 5000), 0);
        rc = ops->dequeue(dev, &fr);
        if (rc == -EAGAIN)
            continue;
        assert_int_equal(rc, 0);
        assert_int_equal(ops->requeue(dev, &fr), 0);
        break;
    }
    ops->close(dev);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(adapter_streams_frames_with_the_negotiated_geometry),
        cmocka_unit_test(adapter_enforces_buffer_ownership),
        cmocka_unit_test(adapter_flags_failed_requests_and_catches_shim_lies),
        cmocka_unit_test(adapter_reports_no_camera_as_enodev),
        cmocka_unit_test(real_camera_manager_reports_no_camera_cleanly),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
