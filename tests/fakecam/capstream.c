/*
 * capstream.c: streams frames through the real V4L2 backend (cap_v4l2_ops,
 * real syscalls) and says what it got, one line per event, so a shell test
 * can run it under the fake camera (LD_PRELOAD=build/fakecam.so) and check
 * the whole path: open by a by-id name, negotiation, mmap streaming, poll,
 * conversion to gray, and the daemon's fault handling (ENODEV: close and
 * reopen with backoff; EAGAIN: try again; flagged or corrupt frames:
 * skipped and requeued).
 *
 *   capstream [--device PATH] [--format GREY|YUYV|NV12|MJPG] [--frames N]
 *             [--buffers N] [--timeout-ms MS] [--reopen-for-ms MS] [--expect DIR]
 *             [--wait backend|poll|ppoll|select]
 *
 * --timeout-ms (default 10000) bounds each wait for a frame, --reopen-for-ms
 * (default 10000) the reopening of a device that went away; --buffers asks
 * for that many (default: the backend's).
 * --wait says how to wait for a frame: the backend's wait() (poll on the
 * device), or the caller's own poll, ppoll or select on ops->pollfd(), as
 * a daemon with other descriptors in its loop does (POLLERR/POLLHUP or an
 * exceptional condition then means the device is gone).
 * Collects N good frames (default 10). With --expect DIR (the recorded set
 * the fake plays), each good frame is matched to the most similar frame of
 * the set and the line says which and the largest pixel difference.
 * Output lines:
 *   open PATH -> NODE driver=D WxH FMT bpl=B buffers=N mplane=M
 *   frame seq=S bytes=B [match=K diff=D]
 *   skip seq=S flagged | skip seq=S convert=ERRNO_NAME
 *   eagain | enodev: MESSAGE | reopen failed: MESSAGE | reopened after MS ms
 *   summary good=G flagged=F bad=C eagain=A reopens=R
 * Exit: 0 done; 1 usage; 3 timeout; 4 the device did not come back; 5 other.
 */
#define _GNU_SOURCE /* ppoll */
#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <sys/select.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "../../daemon/capture.h"
#include "image.h"

typedef struct {
    int count, width, height;
    uint8_t *gray;
} set_t;

static uint64_t now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000u + (uint64_t)ts.tv_nsec / 1000000u;
}

static void sleep_ms(int ms)
{
    struct timespec ts = {ms / 1000, (long)(ms % 1000) * 1000000L};
    nanosleep(&ts, NULL);
}

static const char *errname(int rc)
{
    switch (-rc) {
    case EINVAL: return "EINVAL";
    case EIO: return "EIO";
    case EBADMSG: return "EBADMSG";
    case ENOSPC: return "ENOSPC";
    case ENOTSUP: return "ENOTSUP";
    default: return strerror(-rc);
    }
}

/* The recorded set through the replay backend, as the fake reads it. */
static int load_set(set_t *s, const char *dir)
{
    cap_config_t c;
    cap_info_t info;
    cap_device_t *dev;
    int i;
    memset(&c, 0, sizeof(c));
    c.path = dir;
    c.format = -1;
    if (cap_replay_ops.open(&dev, &info, &c) < 0) {
        fprintf(stderr, "capstream: --expect %s: %s\n", dir, info.error);
        return -1;
    }
    s->count = info.frames;
    s->width = info.width;
    s->height = info.height;
    s->gray = malloc((size_t)s->count * (size_t)s->width * (size_t)s->height);
    if (!s->gray)
        return -1;
    cap_replay_ops.start(dev);
    for (i = 0; i < s->count; i++) {
        cap_frame_t fr;
        rectcal_image_t im;
        int y;
        if (cap_replay_ops.dequeue(dev, &fr) < 0 || cap_frame_gray(&im, &fr, NULL, 0) < 0 ||
            im.width != s->width || im.height != s->height)
            return -1;
        for (y = 0; y < s->height; y++)
            memcpy(s->gray + ((size_t)i * s->height + y) * s->width, im.data + y * im.stride,
                   (size_t)s->width);
        cap_replay_ops.requeue(dev, &fr);
    }
    cap_replay_ops.close(dev);
    return 0;
}

/* The set's frame closest to im (least mean absolute difference) and
 * the largest pixel difference to it. */
static void match(int *best, int *diff, const set_t *s, const rectcal_image_t *im)
{
    double best_mad = 1e300;
    int k;
    *best = -1;
    *diff = 256;
    if (im->width != s->width || im->height != s->height)
        return;
    for (k = 0; k < s->count; k++) {
        const uint8_t *ref = s->gray + (size_t)k * s->width * s->height;
        double sum = 0;
        int x, y, worst = 0;
        for (y = 0; y < im->height; y++)
            for (x = 0; x < im->width; x++) {
                int d = abs(im->data[y * im->stride + x * im->step] - ref[y * s->width + x]);
                sum += d;
                worst = d > worst ? d : worst;
            }
        if (sum < best_mad) {
            best_mad = sum;
            *best = k;
            *diff = worst;
        }
    }
}

static int open_dev(cap_device_t **dev, const cap_config_t *c, int announce)
{
    cap_info_t info;
    int rc = cap_v4l2_ops.open(dev, &info, c);
    if (rc < 0) {
        printf("reopen failed: %s\n", info.error);
        return rc;
    }
    if (announce)
        printf("open %s -> %s driver=%s %dx%d %s bpl=%zu buffers=%d mplane=%d\n", c->path,
               info.path, info.driver, info.width, info.height, cap_format_name(info.format),
               info.bytesperline, info.buffers, info.multiplanar);
    rc = cap_v4l2_ops.start(*dev);
    if (rc < 0) {
        printf("start failed: %s\n", cap_v4l2_ops.error(*dev));
        cap_v4l2_ops.close(*dev);
        *dev = NULL;
    }
    return rc;
}

typedef enum { WAIT_BACKEND, WAIT_POLL, WAIT_PPOLL, WAIT_SELECT } wait_t;

/* Waits on the device descriptor the way a daemon's own loop would:
 * 0 ready, -ETIMEDOUT, -EINTR, -ENODEV. */
static int own_wait(cap_device_t *dev, wait_t how, int timeout_ms)
{
    int fd = cap_v4l2_ops.pollfd(dev), r;
    struct pollfd pfd = {fd, POLLIN, 0};
    if (how == WAIT_SELECT) {
        fd_set rd, ex;
        struct timeval tv = {timeout_ms / 1000, (timeout_ms % 1000) * 1000};
        FD_ZERO(&rd);
        FD_ZERO(&ex);
        FD_SET(fd, &rd);
        FD_SET(fd, &ex);
        r = select(fd + 1, &rd, NULL, &ex, &tv);
        if (r < 0)
            return -errno;
        if (r == 0)
            return -ETIMEDOUT;
        /* select cannot tell POLLERR from POLLIN: dequeue says ENODEV */
        return 0;
    }
    if (how == WAIT_PPOLL) {
        struct timespec ts = {timeout_ms / 1000, (long)(timeout_ms % 1000) * 1000000L};
        sigset_t none;
        sigemptyset(&none);
        r = ppoll(&pfd, 1, &ts, &none);
    } else {
        r = poll(&pfd, 1, timeout_ms);
    }
    if (r < 0)
        return -errno;
    if (r == 0)
        return -ETIMEDOUT;
    if (pfd.revents & (POLLERR | POLLHUP | POLLNVAL))
        return -ENODEV;
    return 0;
}

/* After -ENODEV: close, then reopen with backoff (20 ms doubling to 500 ms). */
static int reopen(cap_device_t **dev, const cap_config_t *c, int for_ms)
{
    uint64_t t0 = now_ms();
    int backoff = 20;
    cap_v4l2_ops.close(*dev);
    *dev = NULL;
    for (;;) {
        sleep_ms(backoff);
        if (open_dev(dev, c, 0) == 0) {
            printf("reopened after %d ms\n", (int)(now_ms() - t0));
            return 0;
        }
        if ((int)(now_ms() - t0) >= for_ms)
            return -ENODEV;
        backoff = backoff * 2 > 500 ? 500 : backoff * 2;
    }
}

int main(int argc, char **argv)
{
    cap_config_t c;
    cap_device_t *dev = NULL;
    set_t set = {0, 0, 0, NULL};
    const char *expect = NULL;
    wait_t how = WAIT_BACKEND;
    /* the waits are safety nets (a loaded machine, an ASan build): a test
     * that wants one to expire passes its own */
    int want = 10, timeout_ms = 10000, reopen_for_ms = 10000;
    int good = 0, flagged = 0, bad = 0, eagain = 0, reopens = 0, i, rc = 0;
    uint8_t *scratch;

    memset(&c, 0, sizeof(c));
    c.path = "/dev/video0";
    c.format = -1;
    for (i = 1; i < argc; i += 2) { /* --option value pairs */
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!v)
            goto usage;
        if (strcmp(argv[i], "--device") == 0)
            c.path = v;
        else if (strcmp(argv[i], "--format") == 0 && (c.format = cap_format_from_name(v)) >= 0)
            ;
        else if (strcmp(argv[i], "--frames") == 0)
            want = atoi(v);
        else if (strcmp(argv[i], "--buffers") == 0)
            c.buffers = atoi(v);
        else if (strcmp(argv[i], "--timeout-ms") == 0)
            timeout_ms = atoi(v);
        else if (strcmp(argv[i], "--reopen-for-ms") == 0)
            reopen_for_ms = atoi(v);
        else if (strcmp(argv[i], "--expect") == 0)
            expect = v;
        else if (strcmp(argv[i], "--wait") == 0 && strcmp(v, "backend") == 0)
            how = WAIT_BACKEND;
        else if (strcmp(argv[i], "--wait") == 0 && strcmp(v, "poll") == 0)
            how = WAIT_POLL;
        else if (strcmp(argv[i], "--wait") == 0 && strcmp(v, "ppoll") == 0)
            how = WAIT_PPOLL;
        else if (strcmp(argv[i], "--wait") == 0 && strcmp(v, "select") == 0)
            how = WAIT_SELECT;
        else
            goto usage;
    }
    if (expect && load_set(&set, expect) < 0)
        return 5;
    if (open_dev(&dev, &c, 1) < 0)
        return 5;
    scratch = malloc(32767u * 2u * 1024u);
    if (!scratch)
        return 5;

    while (good < want) {
        cap_frame_t fr;
        rectcal_image_t im;
        const char *lost = NULL; /* why -ENODEV, when our own wait said so */
        rc = how == WAIT_BACKEND ? cap_v4l2_ops.wait(dev, timeout_ms)
                                 : own_wait(dev, how, timeout_ms);
        if (rc == -ENODEV && how != WAIT_BACKEND)
            lost = "own wait: POLLERR/POLLHUP";
        if (rc == 0)
            rc = cap_v4l2_ops.dequeue(dev, &fr);
        if (rc == -EAGAIN) {
            printf("eagain\n");
            eagain++;
            continue;
        }
        if (rc == -EINTR)
            continue;
        if (rc == -ENODEV) {
            printf("enodev: %s\n", lost ? lost : cap_v4l2_ops.error(dev));
            if (reopen(&dev, &c, reopen_for_ms) < 0) {
                printf("the device did not come back within %d ms\n", reopen_for_ms);
                rc = 4;
                goto out;
            }
            reopens++;
            continue;
        }
        if (rc == -ETIMEDOUT) {
            printf("timeout: %s\n", cap_v4l2_ops.error(dev));
            rc = 3;
            goto out;
        }
        if (rc < 0) {
            printf("error %d: %s\n", rc, cap_v4l2_ops.error(dev));
            rc = 5;
            goto out;
        }
        if (fr.error) {
            printf("skip seq=%u flagged\n", fr.sequence);
            flagged++;
        } else if ((rc = cap_frame_gray(&im, &fr, scratch, 32767u * 2u * 1024u)) < 0) {
            printf("skip seq=%u convert=%s\n", fr.sequence, errname(rc));
            bad++;
        } else {
            printf("frame seq=%u bytes=%zu", fr.sequence, fr.bytes);
            if (expect) {
                int k, d;
                match(&k, &d, &set, &im);
                printf(" match=%d diff=%d", k, d);
            }
            printf("\n");
            good++;
        }
        rc = cap_v4l2_ops.requeue(dev, &fr);
        if (rc == -ENODEV)
            continue; /* the next wait says so too */
        if (rc < 0) {
            printf("requeue: %s\n", cap_v4l2_ops.error(dev));
            rc = 5;
            goto out;
        }
    }
    rc = 0;
out:
    printf("summary good=%d flagged=%d bad=%d eagain=%d reopens=%d\n", good, flagged, bad, eagain,
           reopens);
    cap_v4l2_ops.close(dev);
    free(scratch);
    free(set.gray);
    return rc;

usage:
    fprintf(stderr, "usage: capstream [--device PATH] [--format GREY|YUYV|NV12|MJPG] "
                    "[--frames N] [--buffers N] [--timeout-ms MS] [--reopen-for-ms MS] "
                    "[--expect DIR] "
                    "[--wait backend|poll|ppoll|select]\n");
    return 1;
}
