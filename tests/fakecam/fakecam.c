/*
 * fakecam.c: a fake /dev/video in userspace, as an LD_PRELOAD interposer
 * (build/fakecam.so), so the real, unmodified rectcald (or any V4L2
 * program that stays within the calls below) streams a recorded set of
 * frames with faults injected, on a machine with no camera and no kernel
 * modules. The V4L2 protocol is the fake driver of fakedev.c (the same one
 * the in-process unit test uses); this file is only its transport:
 *
 *   open, open64, openat, openat64, __open_2, __open64_2, __openat_2,
 *   __openat64_2   the device node (or its by-id link) opens an eventfd,
 *                  which is the fake descriptor: a real, pollable,
 *                  closeable kernel object, readable while the fake device
 *                  has a frame (or an error) to report
 *   close          closes it and the device
 *   ioctl          the V4L2 protocol (fakedev_ioctl)
 *   mmap, mmap64, munmap   buffers live in a memfd; a client mapping is a
 *                  real shared mapping of it, checked against QUERYBUF
 *   poll, ppoll, select   wait for frames: frames are made on time (at
 *                  FAKECAM_FPS) while a caller waits, POLLERR|POLLHUP
 *                  after an unplug
 *   read, __read_chk   EINVAL on the fake descriptor (no read() I/O, as
 *                  the capabilities say)
 *   fstat, fstat64 a character device (major 81, as V4L2's)
 *   realpath, __realpath_chk, readlink   the by-id link resolves to the
 *                  node (udev's relative ../../videoN), ENOENT while
 *                  unplugged
 * Everything else, and every other descriptor and path, goes straight to
 * libc. Not covered: epoll, dup/dup2 of the fake descriptor, fork.
 *
 * Environment (read once, at load):
 *   FAKECAM_FRAMES=DIR      the recorded set: PNG/JPEG/PGM files of one size,
 *                           played in byte order of their names (read with
 *                           the daemon's own replay backend), as gray.
 *                           Unset: fakecam does nothing at all.
 *   FAKECAM_DEVICE=PATH     the node to fake (default /dev/video0)
 *   FAKECAM_BYID=PATH       its stable name (default
 *                           /dev/v4l/by-id/usb-rectcal_fakecam-video-index0)
 *   FAKECAM_FORMATS=LIST    what ENUM_FMT offers, of GREY,YUYV,NV12,MJPG
 *                           (default YUYV,MJPG; MJPEG frames are encoded with
 *                           libjpeg at start-up, FAKECAM_JPEG_QUALITY, 90)
 *   FAKECAM_MPLANE=1        the multi-planar API only (default single-planar)
 *   FAKECAM_PAD=N           bytes of padding after each row (default 0)
 *   FAKECAM_BUFFERS=N       most buffers REQBUFS grants (default 8, 2..32)
 *   FAKECAM_FPS=N           frame rate (default 30); 0: a frame whenever the
 *                           previous one was taken (as fast as the client)
 *   FAKECAM_LOOP=0          stop after the last frame (the camera goes
 *                           silent: polls time out); default 1, loop
 *   FAKECAM_UNPLUG_AFTER=N[,M...]  unplug once the client has dequeued N
 *                           frames in all (then M, counted over the run):
 *                           open fds get ENODEV and POLLERR|POLLHUP, the
 *                           node vanishes (ENOENT) ...
 *   FAKECAM_REPLUG_MS=MS    ... for MS milliseconds (default 500; -1: never)
 *   FAKECAM_EAGAIN_EVERY=N  after every Nth frame (per open), DQBUF says
 *   FAKECAM_EAGAIN_BURST=M    EAGAIN M times (default 3) though poll said ready
 *   FAKECAM_CORRUPT_EVERY=N every Nth frame corrupt: MJPEG cut short or with
 *                           a stray marker in its scan data, raw frames cut
 *                           short
 *   FAKECAM_ERROR_EVERY=N   every Nth frame flagged V4L2_BUF_FLAG_ERROR
 *   FAKECAM_LOG=1|PATH      one line per event (open, format, stream,
 *                           unplug, replug, flagged frame) to stderr or PATH
 * A bad value is a message on stderr and exit status 2 at load: a test
 * harness mistake must not look like a camera fault.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <sys/mman.h>
#include <sys/select.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <time.h>
#include <unistd.h>

#include <linux/videodev2.h>

#include "fakedev.h"
#include "image.h"

#define FC_MAX_FDS 8
#define FC_MAX_MAPS 128
#define FC_MAX_UNPLUGS 16

/* Not declared without _FORTIFY_SOURCE. */
int __open_2(const char *path, int flags);
int __open64_2(const char *path, int flags);
int __openat_2(int dirfd, const char *path, int flags);
int __openat64_2(int dirfd, const char *path, int flags);
ssize_t __read_chk(int fd, void *buf, size_t n, size_t buflen);
char *__realpath_chk(const char *path, char *resolved, size_t resolvedlen);

/* ---- the real functions --------------------------------------------------------- */

static struct {
    int (*open)(const char *, int, ...);
    int (*open64)(const char *, int, ...);
    int (*openat)(int, const char *, int, ...);
    int (*openat64)(int, const char *, int, ...);
    int (*close)(int);
    int (*ioctl)(int, unsigned long, ...);
    void *(*mmap)(void *, size_t, int, int, int, off_t);
    void *(*mmap64)(void *, size_t, int, int, int, off64_t);
    int (*munmap)(void *, size_t);
    int (*poll)(struct pollfd *, nfds_t, int);
    int (*ppoll)(struct pollfd *, nfds_t, const struct timespec *, const sigset_t *);
    int (*select)(int, fd_set *, fd_set *, fd_set *, struct timeval *);
    ssize_t (*read)(int, void *, size_t);
    int (*fstat)(int, struct stat *);
    int (*fstat64)(int, struct stat64 *);
    char *(*realpath)(const char *, char *);
    ssize_t (*readlink)(const char *, char *, size_t);
} real;

/* POSIX's way of turning dlsym's void * into a function pointer. */
#define RESOLVE(name) (*(void **)(&real.name) = dlsym(RTLD_NEXT, #name))

static void resolve(void)
{
    RESOLVE(open);
    RESOLVE(open64);
    RESOLVE(openat);
    RESOLVE(openat64);
    RESOLVE(close);
    RESOLVE(ioctl);
    RESOLVE(mmap);
    RESOLVE(mmap64);
    RESOLVE(munmap);
    RESOLVE(poll);
    RESOLVE(ppoll);
    RESOLVE(select);
    RESOLVE(read);
    RESOLVE(fstat);
    RESOLVE(fstat64);
    RESOLVE(realpath);
    RESOLVE(readlink);
}

static pthread_once_t resolved_once = PTHREAD_ONCE_INIT;
#define REAL() pthread_once(&resolved_once, resolve)

/* ---- state -------------------------------------------------------------------------- */

typedef struct {
    int fd;          /* the eventfd the client holds; -1: free slot */
    fakedev_t *dev;
    int memfd;
    uint8_t *mem;    /* our mapping of the memfd, to write frames */
    size_t mem_size;
    int nonblock;
    int signalled;   /* the eventfd's counter is non-zero */
    uint64_t t_next; /* when the next frame is due (FAKECAM_FPS > 0) */
} fakefd_t;

typedef struct {
    void *addr;
    size_t len;
    fakefd_t *owner; /* NULL once its descriptor closed */
    unsigned index;
} fakemap_t;

static struct {
    int active;
    char device[256], byid[256];
    fakedev_config_t dcfg;
    int on_demand; /* FAKECAM_FPS=0 */
    uint64_t period_us;
    int loop;
    int replug_ms;
    unsigned long unplug_at[FC_MAX_UNPLUGS];
    int n_unplug, next_unplug;
    int quality;
    int log_fd;

    /* the recorded set */
    int count, width, height;
    uint8_t *gray;        /* count frames of width * height */
    uint8_t **jpeg;
    size_t *jpeg_len;
    uint64_t next_image;  /* over the whole run, across replugs */

    int absent;           /* unplugged, node gone until back_at_us */
    uint64_t back_at_us;
    uint64_t dequeued;    /* frames handed to the client, over the run */

    fakefd_t fds[FC_MAX_FDS];
    fakemap_t maps[FC_MAX_MAPS];
} fc;

static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;

static uint64_t now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u;
}

static void fc_log(const char *fmt, ...)
{
    char line[512];
    va_list ap;
    int n;
    if (fc.log_fd < 0)
        return;
    n = snprintf(line, sizeof(line), "fakecam: ");
    va_start(ap, fmt);
    n += vsnprintf(line + n, sizeof(line) - (size_t)n - 1, fmt, ap);
    va_end(ap);
    if (n > (int)sizeof(line) - 2)
        n = (int)sizeof(line) - 2;
    line[n++] = '\n';
    (void)!write(fc.log_fd, line, (size_t)n);
}

static void die(const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "fakecam: ");
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fprintf(stderr, "\n");
    exit(2);
}

/* ---- configuration and the recorded set --------------------------------------------- */

static long env_long(const char *name, long def, long lo, long hi)
{
    const char *s = getenv(name);
    char *end;
    long v;
    if (!s || !*s)
        return def;
    errno = 0;
    v = strtol(s, &end, 10);
    if (errno || *end || v < lo || v > hi)
        die("%s=%s: expected an integer in %ld..%ld", name, s, lo, hi);
    return v;
}

static void env_path(char *dst, size_t size, const char *name, const char *def)
{
    const char *s = getenv(name);
    if (!s || !*s)
        s = def;
    if (s[0] != '/' || strlen(s) >= size)
        die("%s=%s: expected an absolute path", name, s);
    snprintf(dst, size, "%s", s);
}

static unsigned env_formats(void)
{
    const char *s = getenv("FAKECAM_FORMATS");
    char buf[128], *tok, *save = NULL;
    unsigned mask = 0;
    if (!s || !*s)
        s = "YUYV,MJPG";
    snprintf(buf, sizeof(buf), "%s", s);
    for (tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        int f = cap_format_from_name(tok);
        if (f < 0)
            die("FAKECAM_FORMATS=%s: %s is none of GREY, YUYV, NV12, MJPG", s, tok);
        mask |= 1u << f;
    }
    if (!mask)
        die("FAKECAM_FORMATS is empty");
    return mask;
}

static void env_unplugs(void)
{
    const char *s = getenv("FAKECAM_UNPLUG_AFTER");
    unsigned long last = 0;
    while (s && *s) {
        char *end;
        unsigned long v;
        errno = 0;
        v = strtoul(s, &end, 10);
        if (errno || end == s || v <= last || fc.n_unplug == FC_MAX_UNPLUGS ||
            (*end && *end != ','))
            die("FAKECAM_UNPLUG_AFTER=%s: expected up to %d increasing frame counts, N,M,...",
                getenv("FAKECAM_UNPLUG_AFTER"), FC_MAX_UNPLUGS);
        fc.unplug_at[fc.n_unplug++] = last = v;
        s = *end ? end + 1 : end;
    }
}

/* The set, read with the daemon's replay backend: the same file order and
 * decoding the daemon would use on the same directory. */
static void load_frames(const char *dir)
{
    cap_config_t c;
    cap_info_t info;
    cap_device_t *dev;
    int i, rc;
    memset(&c, 0, sizeof(c));
    c.path = dir;
    c.format = -1;
    c.buffers = 1;
    rc = cap_replay_ops.open(&dev, &info, &c);
    if (rc < 0)
        die("FAKECAM_FRAMES=%s: %s", dir, info.error);
    fc.count = info.frames;
    fc.width = info.width;
    fc.height = info.height;
    fc.gray = malloc((size_t)fc.count * (size_t)fc.width * (size_t)fc.height);
    fc.jpeg = calloc((size_t)fc.count, sizeof(*fc.jpeg));
    fc.jpeg_len = calloc((size_t)fc.count, sizeof(*fc.jpeg_len));
    if (!fc.gray || !fc.jpeg || !fc.jpeg_len)
        die("out of memory for %d frames of %dx%d", fc.count, fc.width, fc.height);
    cap_replay_ops.start(dev);
    for (i = 0; i < fc.count; i++) {
        cap_frame_t fr;
        rectcal_image_t im;
        uint8_t *dst = fc.gray + (size_t)i * (size_t)fc.width * (size_t)fc.height;
        int y;
        if (cap_replay_ops.dequeue(dev, &fr) < 0 || fr.error)
            die("FAKECAM_FRAMES: %s", cap_replay_ops.error(dev));
        if (fr.width != fc.width || fr.height != fc.height)
            die("FAKECAM_FRAMES: %s is %dx%d, the first frame %dx%d: one size, please", fr.name,
                fr.width, fr.height, fc.width, fc.height);
        if (cap_frame_gray(&im, &fr, NULL, 0) < 0)
            die("FAKECAM_FRAMES: %s: not a usable gray frame", fr.name);
        for (y = 0; y < fc.height; y++)
            memcpy(dst + (size_t)y * (size_t)fc.width, im.data + y * im.stride,
                   (size_t)fc.width);
        if (fc.dcfg.formats & (1u << CAP_FMT_MJPEG)) {
            image_t img = {fc.width, fc.height, 1, (size_t)fc.width, dst};
            char err[256];
            if (image_encode(&fc.jpeg[i], &fc.jpeg_len[i], IMAGE_FORMAT_JPEG, &img, fc.quality,
                             err, sizeof(err)) != IMAGE_OK)
                die("encoding %s as JPEG: %s", fr.name, err);
        }
        cap_replay_ops.requeue(dev, &fr);
    }
    cap_replay_ops.close(dev);
}

static void src_gray(void *ctx, uint32_t n, uint8_t *dst, int w, int h, size_t stride)
{
    size_t i = (size_t)(fc.next_image++ % (uint64_t)fc.count);
    const uint8_t *src = fc.gray + i * (size_t)fc.width * (size_t)fc.height;
    int y;
    (void)ctx;
    (void)n;
    for (y = 0; y < h && y < fc.height; y++)
        memcpy(dst + (size_t)y * stride, src + (size_t)y * (size_t)fc.width,
               (size_t)(w < fc.width ? w : fc.width));
}

static size_t src_jpeg(void *ctx, uint32_t n, uint8_t *dst, size_t cap, int w, int h)
{
    size_t i = (size_t)(fc.next_image++ % (uint64_t)fc.count);
    (void)ctx;
    (void)n;
    if (w != fc.width || h != fc.height || fc.jpeg_len[i] > cap)
        return 0;
    memcpy(dst, fc.jpeg[i], fc.jpeg_len[i]);
    return fc.jpeg_len[i];
}

static const fakedev_source_t source = {NULL, src_gray, src_jpeg};

__attribute__((constructor)) static void fc_init(void)
{
    const char *dir = getenv("FAKECAM_FRAMES");
    const char *log = getenv("FAKECAM_LOG");
    long fps;
    int i;
    REAL();
    fc.log_fd = -1;
    for (i = 0; i < FC_MAX_FDS; i++)
        fc.fds[i].fd = -1;
    if (!dir || !*dir)
        return; /* inert */
    if (log && *log)
        fc.log_fd = (strcmp(log, "1") == 0 || strcmp(log, "stderr") == 0)
                        ? 2
                        : real.open(log, O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
    env_path(fc.device, sizeof(fc.device), "FAKECAM_DEVICE", "/dev/video0");
    env_path(fc.byid, sizeof(fc.byid), "FAKECAM_BYID",
             "/dev/v4l/by-id/usb-rectcal_fakecam-video-index0");
    fakedev_config_default(&fc.dcfg);
    fc.dcfg.formats = env_formats();
    fc.dcfg.mplane = (int)env_long("FAKECAM_MPLANE", 0, 0, 1);
    fc.dcfg.pad = (int)env_long("FAKECAM_PAD", 0, 0, 4096);
    fc.dcfg.max_buffers = (unsigned)env_long("FAKECAM_BUFFERS", 8, 2, FAKEDEV_MAX_BUFFERS);
    fps = env_long("FAKECAM_FPS", 30, 0, 240);
    fc.on_demand = fps == 0;
    fc.dcfg.fps = fps > 0 ? (int)fps : 30;
    fc.period_us = 1000000u / (uint64_t)fc.dcfg.fps;
    fc.loop = (int)env_long("FAKECAM_LOOP", 1, 0, 1);
    fc.replug_ms = (int)env_long("FAKECAM_REPLUG_MS", 500, -1, 3600000);
    fc.dcfg.eagain_every = (unsigned)env_long("FAKECAM_EAGAIN_EVERY", 0, 0, 1000000);
    fc.dcfg.eagain_burst = (unsigned)env_long("FAKECAM_EAGAIN_BURST", 3, 1, 1000);
    fc.dcfg.corrupt_every = (unsigned)env_long("FAKECAM_CORRUPT_EVERY", 0, 0, 1000000);
    fc.dcfg.error_every = (unsigned)env_long("FAKECAM_ERROR_EVERY", 0, 0, 1000000);
    fc.quality = (int)env_long("FAKECAM_JPEG_QUALITY", 90, 1, 100);
    env_unplugs();
    load_frames(dir);
    /* One fixed frame size, like a camera with a single mode. */
    fc.dcfg.min_width = fc.dcfg.max_width = fc.dcfg.def_width = fc.width;
    fc.dcfg.min_height = fc.dcfg.max_height = fc.dcfg.def_height = fc.height;
    fc.dcfg.step = 1;
    fc.active = 1;
    fc_log("%s (%s): %d frames of %dx%d from %s", fc.device, fc.byid, fc.count, fc.width,
           fc.height, dir);
}

/* ---- the fake descriptors -------------------------------------------------------------- */

static fakefd_t *lookup(int fd)
{
    int i;
    if (!fc.active || fd < 0)
        return NULL;
    for (i = 0; i < FC_MAX_FDS; i++)
        if (fc.fds[i].fd == fd)
            return &fc.fds[i];
    return NULL;
}

static int is_device(const char *path)
{
    return fc.active && path && (strcmp(path, fc.device) == 0 || strcmp(path, fc.byid) == 0);
}

/* The node exists unless unplugged and not yet back. Call locked. */
static int present(void)
{
    if (fc.absent && now_us() >= fc.back_at_us) {
        fc.absent = 0;
        fc_log("%s replugged", fc.device);
    }
    return !fc.absent;
}

/* Keeps the eventfd readable exactly while the device has events, so a
 * real poll on it wakes up. Call locked. */
static void sync_ready(fakefd_t *f)
{
    int ready = fakedev_poll(f->dev) != 0;
    uint64_t v = 1;
    if (ready && !f->signalled)
        (void)!write(f->fd, &v, sizeof(v));
    else if (!ready && f->signalled)
        (void)!real.read(f->fd, &v, sizeof(v));
    f->signalled = ready;
}

static int silent(void)
{
    return !fc.loop && fc.next_image >= (uint64_t)fc.count;
}

/* Makes the frames due by now. Call locked. */
static void pump(fakefd_t *f, uint64_t now)
{
    fakedev_state_t st;
    fakedev_state(&st, f->dev);
    if (!st.streaming || st.unplugged || silent())
        return;
    if (fc.on_demand) {
        if (st.done == 0 && st.queued > 0)
            fakedev_produce(f->dev, now);
        return;
    }
    while (now >= f->t_next && !silent()) {
        fakedev_produce(f->dev, f->t_next);
        f->t_next += fc.period_us;
        if (now > f->t_next + 1000000u)
            f->t_next = now; /* a client asleep for a second: no catching up */
    }
}

static void unplug_all(void)
{
    int i;
    for (i = 0; i < FC_MAX_FDS; i++) {
        if (fc.fds[i].fd >= 0) {
            fakedev_unplug(fc.fds[i].dev);
            sync_ready(&fc.fds[i]);
        }
    }
    fc.absent = 1;
    fc.back_at_us = fc.replug_ms < 0 ? UINT64_MAX : now_us() + (uint64_t)fc.replug_ms * 1000u;
    if (fc.replug_ms < 0)
        fc_log("%s unplugged after frame %llu, for good", fc.device,
               (unsigned long long)fc.dequeued);
    else
        fc_log("%s unplugged after frame %llu, back in %d ms", fc.device,
               (unsigned long long)fc.dequeued, fc.replug_ms);
}

static int fake_open(const char *path, int flags)
{
    fakefd_t *f = NULL;
    int i, err = 0;
    pthread_mutex_lock(&lock);
    if (!present()) {
        err = ENOENT;
        goto out;
    }
    for (i = 0; i < FC_MAX_FDS && !f; i++)
        if (fc.fds[i].fd < 0)
            f = &fc.fds[i];
    if (!f) {
        err = EMFILE;
        goto out;
    }
    memset(f, 0, sizeof(*f));
    f->fd = -1;
    f->memfd = memfd_create("fakecam-buffers", MFD_CLOEXEC);
    f->mem_size = fakedev_mem_size(&fc.dcfg);
    if (f->memfd < 0 || ftruncate(f->memfd, (off_t)f->mem_size) < 0) {
        err = errno;
        goto undo_memfd;
    }
    f->mem = real.mmap(NULL, f->mem_size, PROT_READ | PROT_WRITE, MAP_SHARED, f->memfd, 0);
    if (f->mem == MAP_FAILED) {
        err = errno;
        goto undo_memfd;
    }
    f->dev = fakedev_create(&fc.dcfg, &source, f->mem, f->mem_size);
    if (!f->dev) {
        err = ENOMEM;
        goto undo_map;
    }
    f->fd = eventfd(0, EFD_NONBLOCK | ((flags & O_CLOEXEC) ? EFD_CLOEXEC : 0));
    if (f->fd < 0) {
        err = errno;
        goto undo_dev;
    }
    f->nonblock = (flags & O_NONBLOCK) != 0;
    sync_ready(f);
    fc_log("open %s: fd %d%s", path, f->fd, f->nonblock ? "" : " (blocking)");
    pthread_mutex_unlock(&lock);
    return f->fd;

undo_dev:
    fakedev_destroy(f->dev);
undo_map:
    real.munmap(f->mem, f->mem_size);
undo_memfd:
    if (f->memfd >= 0)
        real.close(f->memfd);
    f->fd = -1;
out:
    pthread_mutex_unlock(&lock);
    errno = err;
    return -1;
}

static void fake_close(fakefd_t *f)
{
    int i;
    fakedev_destroy(f->dev);
    real.munmap(f->mem, f->mem_size);
    real.close(f->memfd);
    for (i = 0; i < FC_MAX_MAPS; i++)
        if (fc.maps[i].owner == f)
            fc.maps[i].owner = NULL; /* the client's mapping outlives the fd, as in V4L2 */
    fc_log("close fd %d", f->fd);
    f->fd = -1;
}

/* ---- open, close --------------------------------------------------------------------------- */

static mode_t mode_arg(int flags, va_list ap)
{
    return (flags & (O_CREAT | O_TMPFILE)) ? (mode_t)va_arg(ap, int) : 0;
}

int open(const char *path, int flags, ...)
{
    va_list ap;
    mode_t mode;
    va_start(ap, flags);
    mode = mode_arg(flags, ap);
    va_end(ap);
    REAL();
    if (is_device(path))
        return fake_open(path, flags);
    return real.open(path, flags, mode);
}

int open64(const char *path, int flags, ...)
{
    va_list ap;
    mode_t mode;
    va_start(ap, flags);
    mode = mode_arg(flags, ap);
    va_end(ap);
    REAL();
    if (is_device(path))
        return fake_open(path, flags);
    return real.open64(path, flags, mode);
}

int openat(int dirfd, const char *path, int flags, ...)
{
    va_list ap;
    mode_t mode;
    va_start(ap, flags);
    mode = mode_arg(flags, ap);
    va_end(ap);
    REAL();
    if (is_device(path))
        return fake_open(path, flags);
    return real.openat(dirfd, path, flags, mode);
}

int openat64(int dirfd, const char *path, int flags, ...)
{
    va_list ap;
    mode_t mode;
    va_start(ap, flags);
    mode = mode_arg(flags, ap);
    va_end(ap);
    REAL();
    if (is_device(path))
        return fake_open(path, flags);
    return real.openat64(dirfd, path, flags, mode);
}

int __open_2(const char *path, int flags)
{
    return open(path, flags);
}

int __open64_2(const char *path, int flags)
{
    return open64(path, flags);
}

int __openat_2(int dirfd, const char *path, int flags)
{
    return openat(dirfd, path, flags);
}

int __openat64_2(int dirfd, const char *path, int flags)
{
    return openat64(dirfd, path, flags);
}

int close(int fd)
{
    fakefd_t *f;
    REAL();
    pthread_mutex_lock(&lock);
    f = lookup(fd);
    if (f)
        fake_close(f);
    pthread_mutex_unlock(&lock);
    return real.close(fd);
}

/* ---- ioctl ---------------------------------------------------------------------------------- */

static const char *fourcc_name(const struct v4l2_format *fmt)
{
    static char s[5];
    uint32_t p = fmt->type == V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE ? fmt->fmt.pix_mp.pixelformat
                                                                 : fmt->fmt.pix.pixelformat;
    int i;
    for (i = 0; i < 4; i++)
        s[i] = (char)((p >> (8 * i)) & 0xFF);
    s[4] = '\0';
    return s;
}

/* What the fake does besides the protocol: clocks, counts, unplugs. Locked. */
static void after_ioctl(fakefd_t *f, unsigned long request, void *arg)
{
    fakedev_state_t st;
    switch (request) {
    case VIDIOC_S_FMT:
        fc_log("fd %d: S_FMT -> %s", f->fd, fourcc_name(arg));
        break;
    case VIDIOC_STREAMON:
        f->t_next = now_us() + (fc.on_demand ? 0 : fc.period_us);
        fakedev_state(&st, f->dev);
        fc_log("fd %d: streaming %s %dx%d, %d buffers", f->fd, cap_format_name(st.format),
               st.width, st.height, st.buffers);
        break;
    case VIDIOC_STREAMOFF:
        fc_log("fd %d: stream off", f->fd);
        break;
    case VIDIOC_DQBUF: {
        const struct v4l2_buffer *b = arg;
        fc.dequeued++;
        if (b->flags & V4L2_BUF_FLAG_ERROR)
            fc_log("fd %d: frame %llu (sequence %u) flagged as error", f->fd,
                   (unsigned long long)fc.dequeued, b->sequence);
        if (fc.next_unplug < fc.n_unplug && fc.dequeued >= fc.unplug_at[fc.next_unplug]) {
            fc.next_unplug++;
            unplug_all();
        }
        break;
    }
    default:
        break;
    }
}

int ioctl(int fd, unsigned long request, ...)
{
    va_list ap;
    void *arg;
    fakefd_t *f;
    int rc, waited_ms = 0;
    va_start(ap, request);
    arg = va_arg(ap, void *);
    va_end(ap);
    REAL();
    pthread_mutex_lock(&lock);
    f = lookup(fd);
    if (!f) {
        pthread_mutex_unlock(&lock);
        return real.ioctl(fd, request, arg);
    }
    for (;;) {
        fakedev_state_t st;
        if (request == VIDIOC_DQBUF)
            pump(f, now_us());
        rc = fakedev_ioctl(f->dev, request, arg);
        fakedev_state(&st, f->dev);
        /* A blocking descriptor waits in DQBUF, as a driver would (up to 10 s). */
        if (rc != -EAGAIN || request != VIDIOC_DQBUF || f->nonblock || !st.streaming ||
            waited_ms >= 10000)
            break;
        pthread_mutex_unlock(&lock);
        usleep(1000);
        waited_ms++;
        pthread_mutex_lock(&lock);
        if (lookup(fd) != f) {
            rc = -EBADF;
            break;
        }
    }
    if (rc == 0)
        after_ioctl(f, request, arg);
    if (lookup(fd) == f)
        sync_ready(f);
    pthread_mutex_unlock(&lock);
    if (rc < 0) {
        errno = -rc;
        return -1;
    }
    return 0;
}

/* ---- mmap, munmap ----------------------------------------------------------------------------- */

static void *fake_mmap(fakefd_t *f, void *addr, size_t len, int prot, int flags, off_t off)
{
    unsigned index;
    int rc, i;
    void *p;
    if (!(flags & MAP_SHARED)) {
        errno = EINVAL; /* vb2: buffers are shared mappings */
        return MAP_FAILED;
    }
    rc = fakedev_map(f->dev, off, len, &index);
    if (rc < 0) {
        errno = -rc;
        return MAP_FAILED;
    }
    for (i = 0; i < FC_MAX_MAPS && fc.maps[i].addr; i++)
        ;
    if (i == FC_MAX_MAPS) {
        fakedev_unmap(f->dev, index);
        errno = ENOMEM;
        return MAP_FAILED;
    }
    p = real.mmap(addr, len, prot, flags, f->memfd, off);
    if (p == MAP_FAILED) {
        fakedev_unmap(f->dev, index);
        return MAP_FAILED;
    }
    fc.maps[i].addr = p;
    fc.maps[i].len = len;
    fc.maps[i].owner = f;
    fc.maps[i].index = index;
    return p;
}

void *mmap(void *addr, size_t len, int prot, int flags, int fd, off_t off)
{
    fakefd_t *f;
    void *p;
    REAL();
    pthread_mutex_lock(&lock);
    f = lookup(fd);
    if (!f) {
        pthread_mutex_unlock(&lock);
        return real.mmap(addr, len, prot, flags, fd, off);
    }
    p = fake_mmap(f, addr, len, prot, flags, off);
    pthread_mutex_unlock(&lock);
    return p;
}

void *mmap64(void *addr, size_t len, int prot, int flags, int fd, off64_t off)
{
    fakefd_t *f;
    void *p;
    REAL();
    pthread_mutex_lock(&lock);
    f = lookup(fd);
    if (!f) {
        pthread_mutex_unlock(&lock);
        return real.mmap64(addr, len, prot, flags, fd, off);
    }
    p = fake_mmap(f, addr, len, prot, flags, (off_t)off);
    pthread_mutex_unlock(&lock);
    return p;
}

int munmap(void *addr, size_t len)
{
    int i;
    REAL();
    if (fc.active) {
        pthread_mutex_lock(&lock);
        for (i = 0; i < FC_MAX_MAPS; i++) {
            if (fc.maps[i].addr == addr && fc.maps[i].len == len) {
                if (fc.maps[i].owner)
                    fakedev_unmap(fc.maps[i].owner->dev, fc.maps[i].index);
                memset(&fc.maps[i], 0, sizeof(fc.maps[i]));
                break;
            }
        }
        pthread_mutex_unlock(&lock);
    }
    return real.munmap(addr, len);
}

/* ---- waiting: poll, ppoll, select ------------------------------------------------------------- */

static int has_fake(const struct pollfd *fds, nfds_t n)
{
    nfds_t i;
    int any = 0;
    pthread_mutex_lock(&lock);
    for (i = 0; i < n && !any; i++)
        any = lookup(fds[i].fd) != NULL;
    pthread_mutex_unlock(&lock);
    return any;
}

/* The fake descriptors' events, after making the frames due. Returns
 * whether any has one and, in *wake, when the next frame is due. Locked. */
static int fake_events(struct pollfd *fds, nfds_t n, uint64_t *wake, int write_back)
{
    nfds_t i;
    int any = 0;
    uint64_t now = now_us();
    *wake = UINT64_MAX;
    for (i = 0; i < n; i++) {
        fakefd_t *f = lookup(fds[i].fd);
        fakedev_state_t st;
        short ev;
        if (!f)
            continue;
        pump(f, now);
        sync_ready(f);
        ev = fakedev_poll(f->dev) & (fds[i].events | POLLERR | POLLHUP);
        if (write_back)
            fds[i].revents = ev;
        any |= ev != 0;
        fakedev_state(&st, f->dev);
        if (st.streaming && !st.unplugged && !fc.on_demand && !silent() && f->t_next < *wake)
            *wake = f->t_next;
    }
    return any;
}

/*
 * poll with fake descriptors in the set: the real poll waits on all of them
 * (the fake ones are eventfds kept readable while they have events), but
 * wakes when the next frame is due, so the frame can be made on time; the
 * fake descriptors' revents are then the fake device's.
 */
static int fake_poll(struct pollfd *fds, nfds_t n, int timeout_ms, const sigset_t *mask,
                     int use_ppoll)
{
    uint64_t start = now_us();
    uint64_t deadline = timeout_ms < 0 ? UINT64_MAX : start + (uint64_t)timeout_ms * 1000u;
    for (;;) {
        uint64_t wake, until, now;
        int any, r, t_ms, count;
        nfds_t i;
        pthread_mutex_lock(&lock);
        any = fake_events(fds, n, &wake, 0);
        pthread_mutex_unlock(&lock);
        now = now_us();
        until = wake < deadline ? wake : deadline;
        if (any || until <= now)
            t_ms = 0;
        else if (until == UINT64_MAX)
            t_ms = -1;
        else
            t_ms = (int)((until - now + 999) / 1000);
        if (use_ppoll) {
            struct timespec ts = {t_ms / 1000, (long)(t_ms % 1000) * 1000000L};
            r = real.ppoll(fds, n, t_ms < 0 ? NULL : &ts, mask);
        } else {
            r = real.poll(fds, n, t_ms);
        }
        if (r < 0)
            return r;
        pthread_mutex_lock(&lock);
        fake_events(fds, n, &wake, 1);
        pthread_mutex_unlock(&lock);
        for (count = 0, i = 0; i < n; i++)
            count += fds[i].revents != 0;
        if (count > 0 || now_us() >= deadline)
            return count;
    }
}

int poll(struct pollfd *fds, nfds_t n, int timeout_ms)
{
    REAL();
    if (!fc.active || !has_fake(fds, n))
        return real.poll(fds, n, timeout_ms);
    return fake_poll(fds, n, timeout_ms, NULL, 0);
}

int ppoll(struct pollfd *fds, nfds_t n, const struct timespec *tmo, const sigset_t *mask)
{
    int ms;
    REAL();
    if (!fc.active || !has_fake(fds, n))
        return real.ppoll(fds, n, tmo, mask);
    ms = tmo ? (int)(tmo->tv_sec * 1000 + (tmo->tv_nsec + 999999) / 1000000) : -1;
    return fake_poll(fds, n, ms, mask, 1);
}

int select(int nfds, fd_set *rd, fd_set *wr, fd_set *ex, struct timeval *tv)
{
    struct pollfd fds[FD_SETSIZE];
    nfds_t n = 0, i;
    int fd, r, any = 0, ms;
    REAL();
    if (!fc.active || nfds <= 0 || nfds > FD_SETSIZE)
        return real.select(nfds, rd, wr, ex, tv);
    for (fd = 0; fd < nfds; fd++) {
        short ev = (short)((rd && FD_ISSET(fd, rd) ? POLLIN : 0) |
                           (wr && FD_ISSET(fd, wr) ? POLLOUT : 0) |
                           (ex && FD_ISSET(fd, ex) ? POLLPRI : 0));
        if (!ev)
            continue;
        fds[n].fd = fd;
        fds[n].events = ev;
        fds[n].revents = 0;
        n++;
    }
    any = has_fake(fds, n);
    if (!any)
        return real.select(nfds, rd, wr, ex, tv);
    ms = tv ? (int)(tv->tv_sec * 1000 + (tv->tv_usec + 999) / 1000) : -1;
    r = fake_poll(fds, n, ms, NULL, 0);
    if (r < 0)
        return r;
    if (rd)
        FD_ZERO(rd);
    if (wr)
        FD_ZERO(wr);
    if (ex)
        FD_ZERO(ex);
    for (r = 0, i = 0; i < n; i++) {
        short re = fds[i].revents;
        if (rd && (fds[i].events & POLLIN) && (re & (POLLIN | POLLHUP | POLLERR))) {
            FD_SET(fds[i].fd, rd);
            r++;
        }
        if (wr && (fds[i].events & POLLOUT) && (re & (POLLOUT | POLLERR))) {
            FD_SET(fds[i].fd, wr);
            r++;
        }
        if (ex && (fds[i].events & POLLPRI) && (re & POLLPRI)) {
            FD_SET(fds[i].fd, ex);
            r++;
        }
    }
    return r;
}

/* ---- read, fstat, names ------------------------------------------------------------------------ */

static int is_fake_fd(int fd)
{
    int yes;
    pthread_mutex_lock(&lock);
    yes = lookup(fd) != NULL;
    pthread_mutex_unlock(&lock);
    return yes;
}

ssize_t read(int fd, void *buf, size_t n)
{
    REAL();
    if (fc.active && is_fake_fd(fd)) {
        errno = EINVAL; /* no V4L2_CAP_READWRITE */
        return -1;
    }
    return real.read(fd, buf, n);
}

ssize_t __read_chk(int fd, void *buf, size_t n, size_t buflen)
{
    (void)buflen;
    return read(fd, buf, n);
}

/* V4L2 nodes are major 81; the minor from the name's digits (video3: 3). */
static dev_t fake_rdev(void)
{
    const char *p = fc.device + strlen(fc.device);
    while (p > fc.device && p[-1] >= '0' && p[-1] <= '9')
        p--;
    return makedev(81, (unsigned)atoi(p));
}

int fstat(int fd, struct stat *st)
{
    int rc;
    REAL();
    rc = real.fstat(fd, st);
    if (rc == 0 && fc.active && is_fake_fd(fd)) {
        st->st_mode = S_IFCHR | 0660;
        st->st_rdev = fake_rdev();
    }
    return rc;
}

int fstat64(int fd, struct stat64 *st)
{
    int rc;
    REAL();
    rc = real.fstat64(fd, st);
    if (rc == 0 && fc.active && is_fake_fd(fd)) {
        st->st_mode = S_IFCHR | 0660;
        st->st_rdev = fake_rdev();
    }
    return rc;
}

static int node_present(void)
{
    int yes;
    pthread_mutex_lock(&lock);
    yes = present();
    pthread_mutex_unlock(&lock);
    return yes;
}

char *realpath(const char *path, char *resolved)
{
    char *out;
    REAL();
    if (!is_device(path))
        return real.realpath(path, resolved);
    if (!node_present()) {
        errno = ENOENT;
        return NULL;
    }
    out = resolved ? resolved : malloc(PATH_MAX);
    if (!out) {
        errno = ENOMEM;
        return NULL;
    }
    snprintf(out, PATH_MAX, "%s", fc.device);
    return out;
}

char *__realpath_chk(const char *path, char *resolved, size_t resolvedlen)
{
    (void)resolvedlen;
    return realpath(path, resolved);
}

/* udev's by-id links are relative: ../../video0. */
ssize_t readlink(const char *path, char *buf, size_t size)
{
    char target[sizeof(fc.device) + 8];
    size_t len;
    REAL();
    if (!fc.active || strcmp(path, fc.byid) != 0) {
        if (is_device(path) && node_present()) {
            errno = EINVAL; /* the node itself is no link */
            return -1;
        }
        return real.readlink(path, buf, size);
    }
    if (!node_present()) {
        errno = ENOENT;
        return -1;
    }
    if (strncmp(fc.device, "/dev/", 5) == 0 && !strchr(fc.device + 5, '/'))
        snprintf(target, sizeof(target), "../../%.*s", (int)sizeof(fc.device) - 6, fc.device + 5);
    else
        snprintf(target, sizeof(target), "%.*s", (int)sizeof(fc.device) - 1, fc.device);
    len = strlen(target);
    if (len > size)
        len = size;
    memcpy(buf, target, len);
    return (ssize_t)len;
}
