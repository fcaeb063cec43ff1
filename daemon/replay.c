/*
 * replay.c: recorded frames as a capture device (cap_replay_ops), for
 * offline runs, `make demo` and the tests. The device is a directory of
 * PNG, JPEG and PGM/PPM files (by extension, case-insensitive; dot files
 * skipped), played in byte order of their names (strcmp: zero-pad frame
 * numbers, 0001.png before 0010.png), each decoded to gray by the shared
 * image reader (tools/common/image.h) and presented as a GREY frame.
 * After the last one, dequeue says -ENODATA.
 *
 * Like a camera it lends its frames: up to cfg->buffers (default 4) may be
 * held at once; a file that cannot be read becomes a frame with error set
 * (and ops->error says why), so a damaged recording costs one frame, not
 * the run. Frames keep the size of their file: a recording that changes
 * size mid-way shows it in frame->width/height, and the session refuses
 * such frames. With cfg->fps > 0, wait() paces the frames at that rate;
 * otherwise they come as fast as they are read.
 */
#define _XOPEN_SOURCE 700 /* strdup, nanosleep */
#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "capture.h"
#include "image.h"

#define REPLAY_MAX_SLOTS 16

typedef struct {
    image_t img;
    int held;
} slot_t;

struct cap_device {
    char dir[256];
    char **names; /* sorted file names, n of them */
    int n, next;
    int started;
    int fps;
    uint64_t t0_us;
    int nslots;
    slot_t slot[REPLAY_MAX_SLOTS];
    char err[320];
};

/* Records what failed (ops->error) and returns rc (capture.h). */
#define fail(d, ...) cap_fail((d)->err, sizeof((d)->err), __VA_ARGS__)

static uint64_t now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u;
}

static int by_name(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static void free_names(cap_device_t *d)
{
    int i;
    for (i = 0; i < d->n; i++)
        free(d->names[i]);
    free(d->names);
    d->names = NULL;
    d->n = 0;
}

/* The frame files of the directory, sorted. */
static int list_frames(cap_device_t *d)
{
    DIR *dir = opendir(d->dir);
    struct dirent *e;
    int cap = 0, rc = 0;
    if (!dir)
        return fail(d, errno > 0 ? -errno : -EIO, "replay directory %s: %s", d->dir,
                    strerror(errno));
    while ((e = readdir(dir)) != NULL) {
        image_format_t fmt;
        if (e->d_name[0] == '.' || image_format_from_name(&fmt, e->d_name) < 0)
            continue;
        if (d->n == cap) {
            int ncap = cap ? 2 * cap : 64;
            char **p = realloc(d->names, (size_t)ncap * sizeof(*p));
            if (!p) {
                rc = fail(d, -ENOMEM, "out of memory listing %s", d->dir);
                break;
            }
            d->names = p;
            cap = ncap;
        }
        d->names[d->n] = strdup(e->d_name);
        if (!d->names[d->n]) {
            rc = fail(d, -ENOMEM, "out of memory listing %s", d->dir);
            break;
        }
        d->n++;
    }
    closedir(dir);
    if (rc < 0)
        return rc;
    if (d->n == 0)
        return fail(d, -ENOENT, "no frames (.png, .jpg, .pgm) in %s", d->dir);
    qsort(d->names, (size_t)d->n, sizeof(*d->names), by_name);
    return 0;
}

static int read_frame(cap_device_t *d, image_t *img, int i)
{
    char path[sizeof(d->dir) + 256 + 2], msg[256];
    image_status_t st;
    snprintf(path, sizeof(path), "%s/%s", d->dir, d->names[i]);
    st = image_read(img, path, msg, sizeof(msg));
    if (st != IMAGE_OK)
        return fail(d, -EBADMSG, "%s (%s)", msg, image_status_name(st));
    return 0;
}

static void replay_close(cap_device_t *d)
{
    int i;
    if (!d)
        return;
    for (i = 0; i < REPLAY_MAX_SLOTS; i++)
        image_free(&d->slot[i].img);
    free_names(d);
    free(d);
}

static int replay_open(cap_device_t **out, cap_info_t *info, const cap_config_t *cfg)
{
    cap_device_t *d;
    image_t first = {0, 0, 0, 0, NULL};
    int i, rc;

    if (!out || !info || !cfg)
        return -EINVAL;
    *out = NULL;
    memset(info, 0, sizeof(*info));
    if (!cfg->path || !*cfg->path) {
        snprintf(info->error, sizeof(info->error), "replay needs a directory of frames");
        return -EINVAL;
    }
    d = calloc(1, sizeof(*d));
    if (!d) {
        snprintf(info->error, sizeof(info->error), "out of memory");
        return -ENOMEM;
    }
    if (strlen(cfg->path) >= sizeof(d->dir)) {
        snprintf(info->error, sizeof(info->error), "replay directory name too long");
        free(d);
        return -ENAMETOOLONG;
    }
    snprintf(d->dir, sizeof(d->dir), "%s", cfg->path);
    d->fps = cfg->fps > 0 ? cfg->fps : 0;
    d->nslots = cfg->buffers > 0 ? cfg->buffers : 4;
    if (d->nslots > REPLAY_MAX_SLOTS)
        d->nslots = REPLAY_MAX_SLOTS;

    rc = list_frames(d);
    /* The size the recording reports is that of its first readable frame. */
    for (i = 0; rc == 0 && i < d->n; i++) {
        memset(&first, 0, sizeof(first));
        if (read_frame(d, &first, i) == 0)
            break;
    }
    if (rc == 0 && i == d->n)
        rc = -EBADMSG; /* d->err says why the last one failed */
    if (rc < 0) {
        snprintf(info->error, sizeof(info->error), "%.*s", (int)sizeof(info->error) - 1, d->err);
        replay_close(d);
        return rc;
    }
    snprintf(info->driver, sizeof(info->driver), "replay");
    snprintf(info->card, sizeof(info->card), "recorded frames");
    snprintf(info->bus, sizeof(info->bus), "file");
    snprintf(info->path, sizeof(info->path), "%s", d->dir);
    info->width = first.width;
    info->height = first.height;
    info->format = CAP_FMT_GREY;
    info->bytesperline = first.stride;
    info->sizeimage = first.stride * (size_t)first.height;
    info->buffers = d->nslots;
    info->frames = d->n;
    image_free(&first);
    *out = d;
    return 0;
}

static int replay_start(cap_device_t *d)
{
    if (!d)
        return -EINVAL;
    if (!d->started) {
        /* Restarted after stop: the pace carries on from the next frame. */
        d->started = 1;
        d->t0_us = now_us();
        if (d->fps > 0)
            d->t0_us -= (uint64_t)d->next * 1000000u / (uint64_t)d->fps;
    }
    return 0;
}

static int replay_pollfd(cap_device_t *d)
{
    (void)d;
    return -1;
}

static int free_slot(const cap_device_t *d)
{
    int i;
    for (i = 0; i < d->nslots; i++)
        if (!d->slot[i].held)
            return i;
    return -1;
}

/* The due time of frame i at the configured rate. */
static uint64_t due_us(const cap_device_t *d, int i)
{
    return d->t0_us + (uint64_t)i * 1000000u / (uint64_t)d->fps;
}

static int replay_wait(cap_device_t *d, int timeout_ms)
{
    uint64_t now, due;
    struct timespec ts;
    if (!d || !d->started)
        return d ? fail(d, -EINVAL, "replay: wait before start") : -EINVAL;
    if (d->next >= d->n)
        return 0; /* dequeue says -ENODATA */
    if (free_slot(d) < 0)
        return fail(d, -ENOBUFS, "replay: every frame is held by the caller; requeue frames");
    if (d->fps == 0)
        return 0;
    now = now_us();
    due = due_us(d, d->next);
    if (due <= now)
        return 0;
    if (timeout_ms >= 0 && due - now > (uint64_t)timeout_ms * 1000u) {
        ts.tv_sec = timeout_ms / 1000;
        ts.tv_nsec = (long)(timeout_ms % 1000) * 1000000L;
        if (nanosleep(&ts, NULL) < 0)
            return -EINTR;
        return fail(d, -ETIMEDOUT, "replay: no frame due within %d ms", timeout_ms);
    }
    ts.tv_sec = (time_t)((due - now) / 1000000u);
    ts.tv_nsec = (long)((due - now) % 1000000u) * 1000L;
    if (nanosleep(&ts, NULL) < 0)
        return -EINTR;
    return 0;
}

static int replay_dequeue(cap_device_t *d, cap_frame_t *frame)
{
    slot_t *s;
    int k, i;
    if (!d || !frame)
        return -EINVAL;
    memset(frame, 0, sizeof(*frame));
    frame->index = -1;
    if (!d->started)
        return fail(d, -EINVAL, "replay: dequeue before start");
    if (d->next >= d->n)
        return -ENODATA;
    if (d->fps > 0 && due_us(d, d->next) > now_us())
        return -EAGAIN;
    k = free_slot(d);
    if (k < 0)
        return -EAGAIN;
    s = &d->slot[k];
    i = d->next++;
    image_free(&s->img);
    s->held = 1;
    frame->index = k;
    frame->sequence = (uint32_t)i;
    frame->timestamp_us = d->fps > 0 ? due_us(d, i) : now_us();
    frame->name = d->names[i];
    frame->format = CAP_FMT_GREY;
    if (read_frame(d, &s->img, i) < 0) {
        frame->error = 1; /* the message is in d->err */
        return 0;
    }
    frame->data = s->img.data;
    frame->width = s->img.width;
    frame->height = s->img.height;
    frame->bytesperline = s->img.stride;
    frame->bytes = s->img.stride * (size_t)s->img.height;
    return 0;
}

static int replay_requeue(cap_device_t *d, const cap_frame_t *frame)
{
    if (!d || !frame)
        return -EINVAL;
    if (frame->index < 0 || frame->index >= d->nslots || !d->slot[frame->index].held)
        return fail(d, -EINVAL, "replay: requeue of frame %d, which is not the caller's",
                    frame->index);
    d->slot[frame->index].held = 0;
    image_free(&d->slot[frame->index].img);
    return 0;
}

static int replay_stop(cap_device_t *d)
{
    if (!d)
        return -EINVAL;
    d->started = 0;
    return 0;
}

static const char *replay_error(const cap_device_t *d)
{
    return d ? d->err : "";
}

const cap_ops_t cap_replay_ops = {
    "replay",       replay_open,    replay_start, replay_pollfd, replay_wait,
    replay_dequeue, replay_requeue, replay_stop,  replay_close,  replay_error,
};
