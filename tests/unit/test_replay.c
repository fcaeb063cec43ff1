/*
 * test_replay.c: the replay backend plays a directory's PNG, JPEG and PGM
 * files in byte order of their names as GREY frames, skips other files,
 * lends at most `buffers` frames at a time, turns an unreadable file into
 * one error frame (with a message naming it), paces frames at cfg->fps,
 * and says -ENODATA at the end; an empty or missing directory fails open
 * with a message.
 */
#include "testutil.h"

#include <errno.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "../../daemon/capture.h"
#include "image.h"

static char dir[64];

static void put_image(const char *name, image_format_t fmt, int w, int h, uint8_t level)
{
    char path[128];
    image_t img;
    int x, y;
    snprintf(path, sizeof(path), "%s/%s", dir, name);
    assert_int_equal(image_alloc(&img, w, h, 1), IMAGE_OK);
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++)
            img.data[(size_t)y * img.stride + x] = (uint8_t)(level + (x + y) % 4);
    assert_int_equal(image_write(path, fmt, &img, 95, NULL, 0), IMAGE_OK);
    image_free(&img);
}

static void put_bytes(const char *name, const char *bytes)
{
    char path[128];
    FILE *f;
    snprintf(path, sizeof(path), "%s/%s", dir, name);
    f = fopen(path, "wb");
    assert_non_null(f);
    fputs(bytes, f);
    fclose(f);
}

static int setup(void **state)
{
    (void)state;
    if (tu_make_tmpdir(dir, sizeof(dir), "replay") != 0)
        return -1;
    /* Written out of order; played 000 001 002 003 010. */
    put_image("010.png", IMAGE_FORMAT_PNG, 40, 30, 200);
    put_image("002.png", IMAGE_FORMAT_PNG, 40, 30, 100);
    put_image("000.pgm", IMAGE_FORMAT_PNM, 40, 30, 10);
    put_image("001.JPG", IMAGE_FORMAT_JPEG, 40, 30, 50);
    put_bytes("003.png", "this is not a PNG"); /* damaged */
    put_bytes("notes.txt", "ignored");
    put_image(".hidden.png", IMAGE_FORMAT_PNG, 8, 8, 0); /* ignored */
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    return tu_remove_tree(dir);
}

static cap_config_t config(const char *path)
{
    cap_config_t c;
    memset(&c, 0, sizeof(c));
    c.path = path;
    c.format = -1;
    return c;
}

static void plays_frames_in_name_order_and_ends_with_enodata(void **state)
{
    static const char *const order[] = {"000.pgm", "001.JPG", "002.png", "003.png", "010.png"};
    static const int level[] = {10, 50, 100, -1, 200};
    cap_config_t c = config(dir);
    cap_info_t info;
    cap_device_t *dev;
    cap_frame_t fr;
    int i;
    (void)state;
    assert_int_equal(cap_replay_ops.open(&dev, &info, &c), 0);
    assert_int_equal(info.frames, 5);
    assert_int_equal(info.width, 40);
    assert_int_equal(info.height, 30);
    assert_int_equal(info.format, CAP_FMT_GREY);
    assert_int_equal(cap_replay_ops.pollfd(dev), -1);
    assert_int_equal(cap_replay_ops.start(dev), 0);
    for (i = 0; i < 5; i++) {
        rectcal_image_t im;
        assert_int_equal(cap_replay_ops.wait(dev, 100), 0);
        assert_int_equal(cap_replay_ops.dequeue(dev, &fr), 0);
        assert_string_equal(fr.name, order[i]);
        assert_int_equal(fr.sequence, i);
        if (level[i] < 0) {
            assert_true(fr.error);
            assert_non_null(strstr(cap_replay_ops.error(dev), "003.png"));
            assert_int_equal(cap_frame_gray(&im, &fr, NULL, 0), -EIO);
        } else {
            int got;
            assert_false(fr.error);
            assert_int_equal(cap_frame_gray(&im, &fr, NULL, 0), 0);
            got = im.data[0];
            /* JPEG quality 95 of a flat patch: within 3 levels; the others exact. */
            assert_near(got, level[i], i == 1 ? 3 : 0, order[i]);
        }
        assert_int_equal(cap_replay_ops.requeue(dev, &fr), 0);
    }
    assert_int_equal(cap_replay_ops.dequeue(dev, &fr), -ENODATA);
    assert_int_equal(cap_replay_ops.wait(dev, 100), 0);
    assert_int_equal(cap_replay_ops.dequeue(dev, &fr), -ENODATA);
    cap_replay_ops.close(dev);
}

static void lends_only_as_many_frames_as_buffers(void **state)
{
    cap_config_t c = config(dir);
    cap_info_t info;
    cap_device_t *dev;
    cap_frame_t a, b, x;
    (void)state;
    c.buffers = 2;
    assert_int_equal(cap_replay_ops.open(&dev, &info, &c), 0);
    assert_int_equal(info.buffers, 2);
    assert_int_equal(cap_replay_ops.start(dev), 0);
    assert_int_equal(cap_replay_ops.dequeue(dev, &a), 0);
    assert_int_equal(cap_replay_ops.dequeue(dev, &b), 0);
    assert_int_equal(cap_replay_ops.wait(dev, 10), -ENOBUFS);
    assert_int_equal(cap_replay_ops.dequeue(dev, &x), -EAGAIN);
    assert_int_equal(cap_replay_ops.requeue(dev, &a), 0);
    assert_int_equal(cap_replay_ops.requeue(dev, &a), -EINVAL);
    assert_int_equal(cap_replay_ops.dequeue(dev, &x), 0);
    assert_string_equal(x.name, "002.png");
    assert_near(b.data[0], 50, 3, "001.JPG, still readable while held");
    cap_replay_ops.close(dev); /* with frames held: no leak (ASan build) */
}

/* 5 frames at 100 fps take at least 4 frame periods (40 ms). Only the
 * lower bound is checked: a loaded machine may be slower, never faster. */
static void paces_frames_at_the_asked_rate(void **state)
{
    cap_config_t c = config(dir);
    cap_info_t info;
    cap_device_t *dev;
    struct timespec t0, t1;
    double ms;
    int n = 0;
    uint64_t first = 0;
    (void)state;
    c.fps = 100;
    assert_int_equal(cap_replay_ops.open(&dev, &info, &c), 0);
    clock_gettime(CLOCK_MONOTONIC, &t0);
    assert_int_equal(cap_replay_ops.start(dev), 0);
    for (;;) {
        cap_frame_t fr;
        int rc = cap_replay_ops.wait(dev, 1000);
        assert_int_equal(rc, 0);
        rc = cap_replay_ops.dequeue(dev, &fr);
        if (rc == -ENODATA)
            break;
        assert_int_equal(rc, 0);
        if (n == 0)
            first = fr.timestamp_us;
        assert_int_equal(fr.timestamp_us - first, (uint64_t)n * 10000); /* due times */
        n++;
        cap_replay_ops.requeue(dev, &fr);
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    ms = (double)(t1.tv_sec - t0.tv_sec) * 1e3 + (double)(t1.tv_nsec - t0.tv_nsec) / 1e6;
    assert_int_equal(n, 5);
    if (ms < 40.0)
        fail_msg("5 frames at 100 fps in %.1f ms, expected >= 40", ms);
    cap_replay_ops.close(dev);
}

static void empty_or_missing_directory_fails_with_a_message(void **state)
{
    char empty[80];
    cap_config_t c = config("/nonexistent/frames");
    cap_info_t info;
    cap_device_t *dev = (cap_device_t *)&c;
    (void)state;
    assert_int_equal(cap_replay_ops.open(&dev, &info, &c), -ENOENT);
    assert_null(dev);
    assert_non_null(strstr(info.error, "/nonexistent/frames"));
    snprintf(empty, sizeof(empty), "%s/empty", dir);
    assert_int_equal(mkdir(empty, 0755), 0);
    c = config(empty);
    assert_int_equal(cap_replay_ops.open(&dev, &info, &c), -ENOENT);
    assert_non_null(strstr(info.error, "no frames"));
    c = config(NULL);
    assert_int_equal(cap_replay_ops.open(&dev, &info, &c), -EINVAL);
    rmdir(empty);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(plays_frames_in_name_order_and_ends_with_enodata),
        cmocka_unit_test(lends_only_as_many_frames_as_buffers),
        cmocka_unit_test(paces_frames_at_the_asked_rate),
        cmocka_unit_test(empty_or_missing_directory_fails_with_a_message),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
