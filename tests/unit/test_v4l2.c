/*
 * test_v4l2.c: the V4L2 backend (cap_v4l2_ops) against an in-process fake
 * device (tests/fakecam/fakedev.c, the same fake driver the LD_PRELOAD
 * camera uses), plugged in through the backend's syscall table. The
 * story: the backend opens by a /dev/v4l/by-id link, negotiates and
 * believes the driver's G_FMT, streams every format single- and
 * multi-planar into correct gray views, handles EAGAIN, EINTR, dropped
 * frames, error-flagged and corrupt frames, reports an unplug as -ENODEV,
 * catches every driver lie we know of, and leaves no mapping or
 * descriptor behind on any exit path.
 */
/* The fake driver is compiled into this test (one fake, two hosts). */
#include "fakecam/fakedev.c"

#include "testutil.h"

#include <errno.h>
#include <fcntl.h>
#include <string.h>
#include <sys/mman.h>

#include "../../daemon/v4l2.h"
#include "image.h"

#define NODE "/dev/video7"
#define LINK "/dev/v4l/by-id/usb-rectcal_fake_camera-video-index0"
#define FAKE_FD 42

/* ---- the picture: a smooth ramp that moves with the frame number ----------- */

static uint8_t pattern(int x, int y, int w, int h, uint32_t n)
{
    return (uint8_t)(20 + (160 * x) / w + (60 * y) / h + (n % 8));
}

static void src_gray(void *ctx, uint32_t n, uint8_t *dst, int w, int h, size_t stride)
{
    int x, y;
    (void)ctx;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++)
            dst[(size_t)y * stride + x] = pattern(x, y, w, h, n);
}

static size_t src_jpeg(void *ctx, uint32_t n, uint8_t *dst, size_t cap, int w, int h)
{
    image_t img;
    uint8_t *out = NULL;
    size_t len = 0;
    if (image_alloc(&img, w, h, 1) != IMAGE_OK)
        return 0;
    src_gray(ctx, n, img.data, w, h, img.stride);
    if (image_encode(&out, &len, IMAGE_FORMAT_JPEG, &img, 92, NULL, 0) != IMAGE_OK || len > cap)
        len = 0;
    else
        memcpy(dst, out, len);
    free(out);
    image_free(&img);
    return len;
}

/* ---- the syscall table over the fake ------------------------------------------ */

typedef struct {
    fakedev_t *dev;
    uint8_t *mem;
    size_t mem_size;
    int is_open;
    int opens, closes;
    int maps, unmaps;
    struct {
        void *addr;
        size_t len;
        unsigned index;
    } map[FAKEDEV_MAX_BUFFERS];
    int auto_produce;   /* poll makes a frame when none is ready */
    uint64_t now_us;
    int eintr_each;     /* every ioctl fails once with EINTR before it works */
    int eintr_pending;
    int poll_eintr;     /* the next poll fails with EINTR */
    int not_chr;        /* fstat says regular file */
} fake_t;

static int f_open(void *ctx, const char *path, int flags)
{
    fake_t *f = ctx;
    if (strcmp(path, NODE) != 0) {
        errno = ENOENT;
        return -1;
    }
    assert_true(flags & O_NONBLOCK); /* the backend never blocks in DQBUF */
    assert_false(f->is_open);
    f->is_open = 1;
    f->opens++;
    return FAKE_FD;
}

static int f_close(void *ctx, int fd)
{
    fake_t *f = ctx;
    assert_int_equal(fd, FAKE_FD);
    assert_true(f->is_open);
    f->is_open = 0;
    f->closes++;
    return 0;
}

static int f_ioctl(void *ctx, int fd, unsigned long request, void *arg)
{
    fake_t *f = ctx;
    int rc;
    if (fd != FAKE_FD || !f->is_open) {
        errno = EBADF;
        return -1;
    }
    if (f->eintr_each) {
        f->eintr_pending = !f->eintr_pending;
        if (f->eintr_pending) {
            errno = EINTR;
            return -1;
        }
    }
    rc = fakedev_ioctl(f->dev, request, arg);
    if (rc < 0) {
        errno = -rc;
        return -1;
    }
    return 0;
}

static void *f_mmap(void *ctx, void *addr, size_t len, int prot, int flags, int fd, off_t off)
{
    fake_t *f = ctx;
    unsigned index;
    int rc;
    (void)addr;
    assert_int_equal(fd, FAKE_FD);
    assert_true(prot & PROT_READ);
    assert_int_equal(flags & MAP_SHARED, MAP_SHARED);
    rc = fakedev_map(f->dev, off, len, &index);
    if (rc < 0) {
        errno = -rc;
        return MAP_FAILED;
    }
    f->map[index].addr = f->mem + off;
    f->map[index].len = len;
    f->map[index].index = index;
    f->maps++;
    return f->mem + off;
}

static int f_munmap(void *ctx, void *addr, size_t len)
{
    fake_t *f = ctx;
    unsigned i;
    for (i = 0; i < FAKEDEV_MAX_BUFFERS; i++) {
        if (f->map[i].addr == addr && f->map[i].len == len) {
            fakedev_unmap(f->dev, f->map[i].index);
            f->map[i].addr = NULL;
            f->unmaps++;
            return 0;
        }
    }
    fail_msg("munmap of %p (%zu bytes), which was never mapped", addr, len);
    return -1;
}

static int f_poll(void *ctx, struct pollfd *fds, nfds_t n, int timeout_ms)
{
    fake_t *f = ctx;
    nfds_t i;
    int ready = 0;
    (void)timeout_ms;
    if (f->poll_eintr) {
        f->poll_eintr = 0;
        errno = EINTR;
        return -1;
    }
    for (i = 0; i < n; i++) {
        short ev;
        fds[i].revents = 0;
        if (fds[i].fd != FAKE_FD)
            continue;
        ev = fakedev_poll(f->dev);
        if (ev == 0 && f->auto_produce) {
            f->now_us += 33333;
            fakedev_produce(f->dev, f->now_us);
            ev = fakedev_poll(f->dev);
        }
        fds[i].revents = ev & (fds[i].events | POLLERR | POLLHUP | POLLNVAL);
        ready += fds[i].revents != 0;
    }
    return ready; /* 0: the timeout passed, at once */
}

static int f_fstat(void *ctx, int fd, struct stat *st)
{
    fake_t *f = ctx;
    assert_int_equal(fd, FAKE_FD);
    memset(st, 0, sizeof(*st));
    st->st_mode = (f->not_chr ? S_IFREG : S_IFCHR) | 0660;
    return 0;
}

static char *f_realpath(void *ctx, const char *path, char *resolved)
{
    (void)ctx;
    if (strcmp(path, LINK) == 0 || strcmp(path, NODE) == 0) {
        strcpy(resolved, NODE);
        return resolved;
    }
    errno = ENOENT;
    return NULL;
}

static fake_t fake;
static cap_sys_t fake_sys = {&fake,    f_open,  f_close, f_ioctl,   f_mmap,
                             f_munmap, f_poll,  f_fstat, f_realpath};

static void fake_setup(const fakedev_config_t *cfg)
{
    static const fakedev_source_t src = {NULL, src_gray, src_jpeg};
    memset(&fake, 0, sizeof(fake));
    fake.mem_size = fakedev_mem_size(cfg);
    fake.mem = malloc(fake.mem_size);
    assert_non_null(fake.mem);
    fake.dev = fakedev_create(cfg, &src, fake.mem, fake.mem_size);
    assert_non_null(fake.dev);
    fake.auto_produce = 1;
}

/* Nothing left behind: every mapping undone, the descriptor closed, the
 * driver's buffers freed (REQBUFS 0 works only after every munmap). */
static void fake_teardown_checked(void)
{
    fakedev_state_t st;
    fakedev_state(&st, fake.dev);
    assert_int_equal(fake.maps, fake.unmaps);
    assert_int_equal(fake.opens, fake.closes);
    if (!st.unplugged)
        assert_int_equal(st.buffers, 0);
    fakedev_destroy(fake.dev);
    free(fake.mem);
}

static cap_config_t config(const char *path, int format)
{
    cap_config_t c;
    memset(&c, 0, sizeof(c));
    c.path = path;
    c.format = format;
    c.sys = &fake_sys;
    return c;
}

/* Streams n frames and checks each against the pattern: raw formats
 * exactly, MJPEG within 6 gray levels (quality 92 of a smooth ramp: the
 * measured worst error is 2-3 levels; 6 leaves room for other libjpeg
 * builds yet catches a wrong stride, step or plane). */
static void stream_and_check(cap_device_t *dev, const cap_info_t *info, int n)
{
    uint8_t *scratch = malloc((size_t)info->width * (size_t)info->height);
    uint32_t last = 0;
    int i;
    assert_non_null(scratch);
    assert_int_equal(cap_v4l2_ops.start(dev), 0);
    for (i = 0; i < n; i++) {
        cap_frame_t fr;
        rectcal_image_t im;
        int x, y, worst = 0, rc;
        assert_int_equal(cap_v4l2_ops.wait(dev, 100), 0);
        assert_int_equal(cap_v4l2_ops.dequeue(dev, &fr), 0);
        assert_false(fr.error);
        if (i > 0 && fr.sequence != last + 1)
            fail_msg("sequence: got %u after %u", fr.sequence, last);
        last = fr.sequence;
        rc = cap_frame_gray(&im, &fr, scratch, (size_t)info->width * info->height);
        if (rc != 0)
            fail_msg("%s frame %d: cap_frame_gray %d", cap_format_name(info->format), i, rc);
        assert_int_equal(im.width, info->width);
        assert_int_equal(im.height, info->height);
        for (y = 0; y < im.height; y++) {
            for (x = 0; x < im.width; x++) {
                int got = im.data[y * im.stride + x * im.step];
                int want = pattern(x, y, im.width, im.height, (uint32_t)i);
                int e = abs(got - want);
                if (e > worst)
                    worst = e;
            }
        }
        if (worst > (info->format == CAP_FMT_MJPEG ? 6 : 0))
            fail_msg("%s frame %d: worst pixel error %d", cap_format_name(info->format), i,
                     worst);
        assert_int_equal(cap_v4l2_ops.requeue(dev, &fr), 0);
    }
    free(scratch);
}

/* ---- the tests --------------------------------------------------------------------- */

static void opens_by_id_link_and_reports_driver_node(void **state)
{
    fakedev_config_t cfg;
    cap_config_t c = config(LINK, -1);
    cap_info_t info;
    cap_device_t *dev;
    (void)state;
    fakedev_config_default(&cfg);
    fake_setup(&cfg);
    assert_int_equal(cap_v4l2_ops.open(&dev, &info, &c), 0);
    assert_string_equal(info.path, NODE);
    assert_string_equal(info.driver, "fakedev");
    assert_string_equal(info.card, "rectcal fake camera");
    assert_int_equal(info.width, 640);
    assert_int_equal(info.height, 480);
    assert_int_equal(info.format, CAP_FMT_GREY); /* uncompressed preferred */
    assert_int_equal(info.bytesperline, 640);
    assert_int_equal(info.buffers, 4);
    assert_int_equal(info.multiplanar, 0);
    cap_v4l2_ops.close(dev);
    fake_teardown_checked();
}

/* Asked 650x470 YUYV of a driver that steps sizes by 16 and aligns rows
 * to 64 bytes plus 8 of padding: the backend reports what G_FMT says. */
static void negotiation_believes_what_the_driver_chose(void **state)
{
    fakedev_config_t cfg;
    cap_config_t c = config(NODE, CAP_FMT_YUYV);
    cap_info_t info;
    cap_device_t *dev;
    fakedev_state_t st;
    (void)state;
    fakedev_config_default(&cfg);
    cfg.align = 64;
    cfg.pad = 8;
    fake_setup(&cfg);
    c.width = 650;
    c.height = 470;
    c.buffers = 3;
    assert_int_equal(cap_v4l2_ops.open(&dev, &info, &c), 0);
    fakedev_state(&st, fake.dev);
    assert_int_equal(info.width, 64 + (650 - 64) / 16 * 16);
    assert_int_equal(info.height, 48 + (470 - 48) / 16 * 16);
    assert_int_equal(info.width, st.width);
    assert_int_equal(info.height, st.height);
    assert_int_equal(info.format, CAP_FMT_YUYV);
    assert_int_equal(info.bytesperline, (640 * 2 + 63) / 64 * 64 + 8);
    assert_int_equal(info.sizeimage, info.bytesperline * 464);
    assert_int_equal(info.buffers, 3);
    stream_and_check(dev, &info, 3);
    cap_v4l2_ops.close(dev);
    fake_teardown_checked();
}

static void streams_format(cap_format_t f, int mplane, int pad)
{
    fakedev_config_t cfg;
    cap_config_t c = config(NODE, f);
    cap_info_t info;
    cap_device_t *dev;
    fakedev_config_default(&cfg);
    cfg.mplane = mplane;
    cfg.pad = pad;
    fake_setup(&cfg);
    c.width = 320;
    c.height = 240;
    assert_int_equal(cap_v4l2_ops.open(&dev, &info, &c), 0);
    assert_int_equal(info.format, f);
    assert_int_equal(info.multiplanar, mplane);
    if (f != CAP_FMT_MJPEG)
        assert_int_equal(info.bytesperline, 320 * (size_t)cap_format_bpp(f) + (size_t)pad);
    stream_and_check(dev, &info, 6);
    cap_v4l2_ops.close(dev);
    fake_teardown_checked();
}

static void streams_every_format_single_planar(void **state)
{
    int f;
    (void)state;
    for (f = 0; f < CAP_FMT_COUNT; f++)
        streams_format((cap_format_t)f, 0, 0);
}

static void streams_every_format_multi_planar(void **state)
{
    int f;
    (void)state;
    for (f = 0; f < CAP_FMT_COUNT; f++)
        streams_format((cap_format_t)f, 1, 0);
}

static void streams_with_odd_row_padding(void **state)
{
    int f;
    (void)state;
    for (f = 0; f < CAP_FMT_COUNT; f++) {
        streams_format((cap_format_t)f, 0, 13);
        streams_format((cap_format_t)f, 1, 13);
    }
}

static void dequeue_says_eagain_until_a_frame_is_ready(void **state)
{
    fakedev_config_t cfg;
    cap_config_t c = config(NODE, CAP_FMT_GREY);
    cap_info_t info;
    cap_device_t *dev;
    cap_frame_t fr;
    (void)state;
    fakedev_config_default(&cfg);
    fake_setup(&cfg);
    fake.auto_produce = 0;
    assert_int_equal(cap_v4l2_ops.open(&dev, &info, &c), 0);
    assert_int_equal(cap_v4l2_ops.start(dev), 0);
    assert_int_equal(cap_v4l2_ops.dequeue(dev, &fr), -EAGAIN);
    assert_int_equal(cap_v4l2_ops.wait(dev, 10), -ETIMEDOUT);
    assert_int_equal(fakedev_produce(fake.dev, 1000), 1);
    assert_int_equal(cap_v4l2_ops.wait(dev, 10), 0);
    assert_int_equal(cap_v4l2_ops.dequeue(dev, &fr), 0);
    assert_int_equal(fr.sequence, 0);
    assert_int_equal(fr.timestamp_us, 1000);
    assert_int_equal(cap_v4l2_ops.dequeue(dev, &fr), -EAGAIN);
    cap_v4l2_ops.close(dev);
    fake_teardown_checked();
}

/* After every 2nd frame the driver wakes poll but DQBUF says EAGAIN 3
 * times: the caller retries and loses nothing. */
static void eagain_bursts_after_poll_lose_no_frame(void **state)
{
    fakedev_config_t cfg;
    cap_config_t c = config(NODE, CAP_FMT_YUYV);
    cap_info_t info;
    cap_device_t *dev;
    int got = 0, eagain = 0, guard;
    uint32_t expect = 0;
    (void)state;
    fakedev_config_default(&cfg);
    cfg.eagain_every = 2;
    cfg.eagain_burst = 3;
    fake_setup(&cfg);
    assert_int_equal(cap_v4l2_ops.open(&dev, &info, &c), 0);
    assert_int_equal(cap_v4l2_ops.start(dev), 0);
    for (guard = 0; guard < 100 && got < 6; guard++) {
        cap_frame_t fr;
        int rc;
        assert_int_equal(cap_v4l2_ops.wait(dev, 100), 0);
        rc = cap_v4l2_ops.dequeue(dev, &fr);
        if (rc == -EAGAIN) {
            eagain++;
            continue;
        }
        assert_int_equal(rc, 0);
        assert_int_equal(fr.sequence, expect);
        expect++;
        got++;
        assert_int_equal(cap_v4l2_ops.requeue(dev, &fr), 0);
    }
    assert_int_equal(got, 6);
    assert_int_equal(eagain, 3 * 3); /* after frames 2, 4, 6 */
    cap_v4l2_ops.close(dev);
    fake_teardown_checked();
}

/* A caller that holds every buffer: wait says so (-ENOBUFS) instead of
 * timing out, the driver drops frames meanwhile, and the sequence shows
 * the gap once buffers come back. */
static void held_buffers_give_enobufs_and_sequence_gaps(void **state)
{
    fakedev_config_t cfg;
    cap_config_t c = config(NODE, CAP_FMT_GREY);
    cap_info_t info;
    cap_device_t *dev;
    cap_frame_t held[2], fr;
    fakedev_state_t st;
    (void)state;
    fakedev_config_default(&cfg);
    fake_setup(&cfg);
    fake.auto_produce = 0;
    c.buffers = 2;
    assert_int_equal(cap_v4l2_ops.open(&dev, &info, &c), 0);
    assert_int_equal(info.buffers, 2);
    assert_int_equal(cap_v4l2_ops.start(dev), 0);
    fakedev_produce(fake.dev, 1);
    fakedev_produce(fake.dev, 2);
    assert_int_equal(cap_v4l2_ops.dequeue(dev, &held[0]), 0);
    assert_int_equal(cap_v4l2_ops.dequeue(dev, &held[1]), 0);
    assert_int_equal(cap_v4l2_ops.wait(dev, 10), -ENOBUFS);
    assert_int_equal(fakedev_produce(fake.dev, 3), 0); /* dropped */
    assert_int_equal(fakedev_produce(fake.dev, 4), 0);
    fakedev_state(&st, fake.dev);
    assert_int_equal(st.dropped, 2);
    assert_int_equal(cap_v4l2_ops.requeue(dev, &held[0]), 0);
    assert_int_equal(cap_v4l2_ops.requeue(dev, &held[0]), -EINVAL); /* not the caller's now */
    assert_int_equal(fakedev_produce(fake.dev, 5), 1);
    assert_int_equal(cap_v4l2_ops.dequeue(dev, &fr), 0);
    assert_int_equal(held[1].sequence, 1);
    assert_int_equal(fr.sequence, 4); /* 2 and 3 were dropped */
    assert_int_equal(cap_v4l2_ops.requeue(dev, &fr), 0);
    assert_int_equal(cap_v4l2_ops.requeue(dev, &held[1]), 0);
    cap_v4l2_ops.close(dev);
    fake_teardown_checked();
}

static void error_flagged_buffers_are_reported_and_requeued(void **state)
{
    fakedev_config_t cfg;
    cap_config_t c = config(NODE, CAP_FMT_YUYV);
    cap_info_t info;
    cap_device_t *dev;
    uint8_t scratch[16];
    int i, flagged = 0;
    (void)state;
    fakedev_config_default(&cfg);
    cfg.error_every = 3;
    fake_setup(&cfg);
    assert_int_equal(cap_v4l2_ops.open(&dev, &info, &c), 0);
    assert_int_equal(cap_v4l2_ops.start(dev), 0);
    for (i = 1; i <= 9; i++) {
        cap_frame_t fr;
        rectcal_image_t im;
        assert_int_equal(cap_v4l2_ops.wait(dev, 100), 0);
        assert_int_equal(cap_v4l2_ops.dequeue(dev, &fr), 0);
        if (fr.error != (i % 3 == 0))
            fail_msg("frame %d: error flag %d", i, fr.error);
        flagged += fr.error;
        assert_int_equal(cap_frame_gray(&im, &fr, scratch, sizeof(scratch)),
                         fr.error ? -EIO : 0);
        assert_int_equal(cap_v4l2_ops.requeue(dev, &fr), 0);
    }
    assert_int_equal(flagged, 3);
    cap_v4l2_ops.close(dev);
    fake_teardown_checked();
}

static void corrupt_frames_are_refused_by_the_conversion(void **state)
{
    fakedev_config_t cfg;
    cap_config_t c = config(NODE, CAP_FMT_MJPEG);
    cap_info_t info;
    cap_device_t *dev;
    uint8_t *scratch;
    int i, bad = 0;
    (void)state;
    fakedev_config_default(&cfg);
    cfg.corrupt_every = 2;
    fake_setup(&cfg);
    assert_int_equal(cap_v4l2_ops.open(&dev, &info, &c), 0);
    scratch = malloc((size_t)info.width * info.height);
    assert_int_equal(cap_v4l2_ops.start(dev), 0);
    for (i = 1; i <= 8; i++) {
        cap_frame_t fr;
        rectcal_image_t im;
        int rc;
        assert_int_equal(cap_v4l2_ops.wait(dev, 100), 0);
        assert_int_equal(cap_v4l2_ops.dequeue(dev, &fr), 0);
        rc = cap_frame_gray(&im, &fr, scratch, (size_t)info.width * info.height);
        if (rc != (i % 2 == 0 ? -EBADMSG : 0))
            fail_msg("frame %d: cap_frame_gray %d", i, rc);
        bad += rc != 0;
        assert_int_equal(cap_v4l2_ops.requeue(dev, &fr), 0);
    }
    assert_int_equal(bad, 4); /* 2 cut short, 2 with a stray marker */
    free(scratch);
    cap_v4l2_ops.close(dev);
    fake_teardown_checked();
}

/* Unplugged mid-stream: wait, dequeue and requeue say -ENODEV, and close
 * still unmaps everything and closes the descriptor. */
static void unplug_mid_stream_is_enodev_everywhere(void **state)
{
    fakedev_config_t cfg;
    cap_config_t c = config(NODE, CAP_FMT_YUYV);
    cap_info_t info;
    cap_device_t *dev;
    cap_frame_t fr, held;
    (void)state;
    fakedev_config_default(&cfg);
    fake_setup(&cfg);
    assert_int_equal(cap_v4l2_ops.open(&dev, &info, &c), 0);
    assert_int_equal(cap_v4l2_ops.start(dev), 0);
    assert_int_equal(cap_v4l2_ops.wait(dev, 100), 0);
    assert_int_equal(cap_v4l2_ops.dequeue(dev, &held), 0);
    fakedev_unplug(fake.dev);
    assert_int_equal(cap_v4l2_ops.wait(dev, 100), -ENODEV);
    assert_non_null(strstr(cap_v4l2_ops.error(dev), "POLLERR"));
    assert_int_equal(cap_v4l2_ops.dequeue(dev, &fr), -ENODEV);
    assert_non_null(strstr(cap_v4l2_ops.error(dev), "VIDIOC_DQBUF on " NODE));
    assert_int_equal(cap_v4l2_ops.requeue(dev, &held), -ENODEV);
    assert_int_equal(cap_v4l2_ops.stop(dev), -ENODEV);
    cap_v4l2_ops.close(dev);
    fake_teardown_checked();
}

static void stop_returns_every_buffer_and_restart_streams_again(void **state)
{
    fakedev_config_t cfg;
    cap_config_t c = config(NODE, CAP_FMT_NV12);
    cap_info_t info;
    cap_device_t *dev;
    cap_frame_t fr;
    fakedev_state_t st;
    (void)state;
    fakedev_config_default(&cfg);
    fake_setup(&cfg);
    assert_int_equal(cap_v4l2_ops.open(&dev, &info, &c), 0);
    stream_and_check(dev, &info, 3);
    assert_int_equal(cap_v4l2_ops.wait(dev, 100), 0);
    assert_int_equal(cap_v4l2_ops.dequeue(dev, &fr), 0); /* held across stop */
    assert_int_equal(cap_v4l2_ops.stop(dev), 0);
    fakedev_state(&st, fake.dev);
    assert_int_equal(st.streaming, 0);
    assert_int_equal(st.queued + st.done, 0);
    assert_int_equal(cap_v4l2_ops.start(dev), 0); /* queues all 4 again */
    fakedev_state(&st, fake.dev);
    assert_int_equal(st.queued, 4);
    assert_int_equal(cap_v4l2_ops.wait(dev, 100), 0);
    assert_int_equal(cap_v4l2_ops.dequeue(dev, &fr), 0);
    assert_int_equal(fr.sequence, 0); /* the driver restarts its count */
    cap_v4l2_ops.close(dev);
    fake_teardown_checked();
}

static void interrupted_calls_are_retried_or_reported(void **state)
{
    fakedev_config_t cfg;
    cap_config_t c = config(NODE, CAP_FMT_GREY);
    cap_info_t info;
    cap_device_t *dev;
    (void)state;
    fakedev_config_default(&cfg);
    fake_setup(&cfg);
    fake.eintr_each = 1; /* every ioctl is interrupted once */
    assert_int_equal(cap_v4l2_ops.open(&dev, &info, &c), 0);
    stream_and_check(dev, &info, 2);
    fake.poll_eintr = 1; /* a signal in poll goes back to the caller's loop */
    assert_int_equal(cap_v4l2_ops.wait(dev, 100), -EINTR);
    assert_int_equal(cap_v4l2_ops.wait(dev, 100), 0);
    cap_v4l2_ops.close(dev);
    fake_teardown_checked();
}

typedef struct {
    const char *what;
    int *flag;
    int expect;
    const char *message; /* a piece of the error message */
} lie_t;

/* Each lie makes open fail with its code and a message that names it,
 * with nothing left mapped or open. */
static void driver_lies_at_open_are_caught(void **state)
{
    fakedev_config_t cfg;
    lie_t lies[] = {
        {"offset", &cfg.lie_offset, -EPROTO, "not page-aligned"},
        {"length", &cfg.lie_length, -EPROTO, "the format needs"},
        {"count", &cfg.lie_count, -ENOMEM, "2 are needed"},
        {"bytesperline", &cfg.lie_bpl, -EPROTO, "bytesperline"},
        {"format", &cfg.lie_format, -ENOTSUP, "XXXX"},
    };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof(lies) / sizeof(lies[0]); i++) {
        cap_config_t c = config(NODE, CAP_FMT_YUYV);
        cap_info_t info;
        cap_device_t *dev = (cap_device_t *)&c;
        int rc;
        fakedev_config_default(&cfg);
        *lies[i].flag = 1;
        fake_setup(&cfg);
        rc = cap_v4l2_ops.open(&dev, &info, &c);
        if (rc != lies[i].expect || !strstr(info.error, lies[i].message))
            fail_msg("lie %s: got %d \"%s\", expected %d with \"%s\"", lies[i].what, rc,
                     info.error, lies[i].expect, lies[i].message);
        assert_null(dev);
        fake_teardown_checked();
    }
}

static void driver_lies_in_dqbuf_are_caught(void **state)
{
    fakedev_config_t cfg;
    cap_config_t c = config(NODE, CAP_FMT_GREY);
    cap_info_t info;
    cap_device_t *dev;
    cap_frame_t fr;
    int mplane;
    (void)state;
    for (mplane = 0; mplane <= 1; mplane++) {
        fakedev_config_default(&cfg);
        cfg.mplane = mplane;
        cfg.lie_bytesused = 1;
        fake_setup(&cfg);
        assert_int_equal(cap_v4l2_ops.open(&dev, &info, &c), 0);
        assert_int_equal(cap_v4l2_ops.start(dev), 0);
        assert_int_equal(cap_v4l2_ops.wait(dev, 100), 0);
        assert_int_equal(cap_v4l2_ops.dequeue(dev, &fr), 0);
        assert_true(fr.error); /* clamped to the mapping and flagged */
        assert_true(fr.bytes <= (size_t)640 * 480 + 4096);
        assert_int_equal(cap_v4l2_ops.requeue(dev, &fr), 0);
        cap_v4l2_ops.close(dev);
        fake_teardown_checked();
    }

    fakedev_config_default(&cfg);
    cfg.lie_index = 1;
    fake_setup(&cfg);
    assert_int_equal(cap_v4l2_ops.open(&dev, &info, &c), 0);
    assert_int_equal(cap_v4l2_ops.start(dev), 0);
    assert_int_equal(cap_v4l2_ops.wait(dev, 100), 0);
    assert_int_equal(cap_v4l2_ops.dequeue(dev, &fr), -EPROTO);
    assert_non_null(strstr(cap_v4l2_ops.error(dev), "not queued"));
    cap_v4l2_ops.close(dev);
    fake_teardown_checked();
}

static void open_failures_say_what_and_leave_nothing_open(void **state)
{
    fakedev_config_t cfg;
    cap_config_t c = config("/dev/v4l/by-id/usb-missing-video-index0", -1);
    cap_info_t info;
    cap_device_t *dev;
    (void)state;
    fakedev_config_default(&cfg);
    cfg.formats = 1u << CAP_FMT_MJPEG;
    fake_setup(&cfg);
    assert_int_equal(cap_v4l2_ops.open(&dev, &info, &c), -ENOENT);
    assert_non_null(strstr(info.error, "usb-missing"));

    c = config(NODE, CAP_FMT_YUYV);
    assert_int_equal(cap_v4l2_ops.open(&dev, &info, &c), -ENOTSUP);
    assert_non_null(strstr(info.error, "does not offer YUYV (it offers: MJPG)"));

    fake.not_chr = 1;
    assert_int_equal(cap_v4l2_ops.open(&dev, &info, &c), -ENOTTY);
    assert_non_null(strstr(info.error, "not a device node"));
    fake_teardown_checked();
}

static void frame_rate_is_asked_of_the_driver(void **state)
{
    fakedev_config_t cfg;
    cap_config_t c = config(NODE, -1);
    cap_info_t info;
    cap_device_t *dev;
    fakedev_state_t st;
    (void)state;
    fakedev_config_default(&cfg);
    fake_setup(&cfg);
    c.fps = 15;
    assert_int_equal(cap_v4l2_ops.open(&dev, &info, &c), 0);
    fakedev_state(&st, fake.dev);
    assert_int_equal(st.fps, 15);
    cap_v4l2_ops.close(dev);
    fake_teardown_checked();
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(opens_by_id_link_and_reports_driver_node),
        cmocka_unit_test(negotiation_believes_what_the_driver_chose),
        cmocka_unit_test(streams_every_format_single_planar),
        cmocka_unit_test(streams_every_format_multi_planar),
        cmocka_unit_test(streams_with_odd_row_padding),
        cmocka_unit_test(dequeue_says_eagain_until_a_frame_is_ready),
        cmocka_unit_test(eagain_bursts_after_poll_lose_no_frame),
        cmocka_unit_test(held_buffers_give_enobufs_and_sequence_gaps),
        cmocka_unit_test(error_flagged_buffers_are_reported_and_requeued),
        cmocka_unit_test(corrupt_frames_are_refused_by_the_conversion),
        cmocka_unit_test(unplug_mid_stream_is_enodev_everywhere),
        cmocka_unit_test(stop_returns_every_buffer_and_restart_streams_again),
        cmocka_unit_test(interrupted_calls_are_retried_or_reported),
        cmocka_unit_test(driver_lies_at_open_are_caught),
        cmocka_unit_test(driver_lies_in_dqbuf_are_caught),
        cmocka_unit_test(open_failures_say_what_and_leave_nothing_open),
        cmocka_unit_test(frame_rate_is_asked_of_the_driver),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
