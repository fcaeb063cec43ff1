/*
 * test_daemon_faults.c: the daemon's error paths that its own tests do not
 * reach (listed by `make coverage`, tools/coverage.sh), each made to
 * happen and checked for its named outcome: a negative errno with a
 * message that says what failed, nothing left open, no crash.
 *
 *   V4L2 open       a resolved name too long for the device info, open
 *                   refused, fstat failing, a node that does not capture;
 *                   NULL arguments to every operation
 *   libcamera       NULL arguments to every operation of the adapter
 *                   (built with the shim or without)
 *   replay          a directory name too long, a directory of unreadable
 *                   frames only, wait and dequeue before start, a signal
 *                   during the pacing sleep (-EINTR), dequeue with every
 *                   frame lent out, requeue of a frame not lent
 *   sd_notify       a malformed WATCHDOG_PID; no descriptor left (socket
 *                   fails: RLIMIT_NOFILE lowered in a child process)
 *   control socket  a client with no room for the reply, a command with a
 *                   line break, no descriptor left for the client or the
 *                   server
 *   session         frames too large to size the detector for
 *   config          a config path too long, an empty output prefix
 *   event loop      no descriptor left for the signal pipe: rectcald
 *                   stops at once with EXIT_INTERNAL and says why; a
 *                   source that gives another frame size than asked is
 *                   named in the log
 * What is not made to happen here: allocation failures (test_daemon_oom.c)
 * and calls that fail only when made to, such as fcntl or poll on a valid
 * descriptor (test_daemon_inject.c, by -Wl,--wrap); README "Reliability".
 */
#include "testutil.h"
#include "daemon_testutil.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <linux/videodev2.h>
#include <signal.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include "capture.h"
#include "config.h"
#include "ctl.h"
#include "dlog.h"
#include "image.h"
#include "libcamera_shim.h"
#include "loop.h"
#include "notify.h"
#include "session.h"
#include "tool_exit.h"
#include "v4l2.h"

/* ---- a child process with no descriptor to spare ------------------------- */

typedef int (*child_fn)(void *ctx);

/* In the --coverage build of make coverage (which defines RECTCAL_COVERAGE)
 * the child's counts must be written before it dies by SIGKILL, or
 * tools/coverage.sh never sees the error paths it ran: libgcov's own entry
 * points. The child starts from zero counts (the parent writes its own at
 * exit). */
#ifdef RECTCAL_COVERAGE
extern void __gcov_reset(void);
extern void __gcov_dump(void);
#define COVERAGE_RESET() __gcov_reset()
#define COVERAGE_DUMP() __gcov_dump()
#else
#define COVERAGE_RESET() ((void)0)
#define COVERAGE_DUMP() ((void)0)
#endif

/* Runs fn in a child (without_fds: whose RLIMIT_NOFILE is the descriptors
 * already open, holes filled, so the next socket, pipe or open fails with
 * EMFILE);
 * returns what fn returned (0..255). The child sends that through a pipe
 * and then dies by SIGKILL: no atexit handler, no leak check of
 * valgrind's or LeakSanitizer's runs on a process that is only a copy of
 * the test's. */
static int run_in_child(child_fn fn, void *ctx, int without_fds)
{
    pid_t pid;
    int status, p[2];
    unsigned char code = 255;
    assert_int_equal(pipe(p), 0);
    fflush(NULL);
    pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        struct rlimit rl = {0, 0}, rl_before;
        int fd, top = 0, lowered = 0;
        COVERAGE_RESET();
        close(p[0]);
        for (fd = 0; without_fds && fd < 1024; fd++)
            if (fcntl(fd, F_GETFD) >= 0)
                top = fd + 1;
        /* the holes below the highest one too: a new descriptor takes the
         * lowest free number */
        for (fd = 0; fd < top; fd++)
            if (fcntl(fd, F_GETFD) < 0 && open("/dev/null", O_RDONLY) < 0)
                code = 202;
        /* the soft limit only: valgrind refuses a lower hard limit */
        if (without_fds && getrlimit(RLIMIT_NOFILE, &rl) != 0)
            code = 203;
        rl_before = rl;
        rl.rlim_cur = (rlim_t)top;
        if (without_fds && code == 255) {
            if (setrlimit(RLIMIT_NOFILE, &rl) != 0)
                code = 200;
            else
                lowered = 1;
        }
        if (code == 255)
            code = (unsigned char)(fn(ctx) & 255);
        fflush(NULL);
        if (write(p[1], &code, 1) != 1)
            code = 0;
        /* the dump needs descriptors for the .gcda files */
        if (lowered)
            (void)setrlimit(RLIMIT_NOFILE, &rl_before);
        COVERAGE_DUMP();
        raise(SIGKILL);
    }
    close(p[1]);
    assert_int_equal(read(p[0], &code, 1), 1);
    close(p[0]);
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_true(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
    return code;
}

static int in_child_without_fds(child_fn fn, void *ctx)
{
    return run_in_child(fn, ctx, 1);
}

static int in_child(child_fn fn, void *ctx)
{
    return run_in_child(fn, ctx, 0);
}

/* ---- V4L2 open --------------------------------------------------------------- */

typedef enum {
    F_OK_DEV,
    F_LONG_NAME,
    F_OPEN_FAILS,
    F_FSTAT_FAILS,
    F_NOT_CAPTURE,
    F_METADATA,
    F_NO_STREAMING
} fake_mode_t;

typedef struct {
    fake_mode_t mode;
    int open_fds; /* opened and not yet closed */
} fake_t;

static int f_open(void *ctx, const char *path, int flags)
{
    fake_t *f = ctx;
    (void)path;
    (void)flags;
    if (f->mode == F_OPEN_FAILS) {
        errno = EACCES;
        return -1;
    }
    f->open_fds++;
    return 42;
}

static int f_close(void *ctx, int fd)
{
    fake_t *f = ctx;
    assert_int_equal(fd, 42);
    f->open_fds--;
    return 0;
}

static int f_ioctl(void *ctx, int fd, unsigned long request, void *arg)
{
    fake_t *f = ctx;
    (void)fd;
    if (request == VIDIOC_QUERYCAP) {
        struct v4l2_capability *cap = arg;
        memset(cap, 0, sizeof(*cap));
        if (f->mode == F_METADATA) {
            /* a UVC camera's second node: the whole device captures, this
             * node only carries metadata */
            memcpy(cap->driver, "uvcvideo", 9);
            memcpy(cap->card, "HD Webcam", 10);
            cap->capabilities = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_META_CAPTURE |
                                V4L2_CAP_STREAMING | V4L2_CAP_DEVICE_CAPS;
            cap->device_caps = V4L2_CAP_META_CAPTURE | V4L2_CAP_STREAMING;
        } else if (f->mode == F_NO_STREAMING) {
            memcpy(cap->driver, "readonly", 9);
            memcpy(cap->card, "a read() camera", 16);
            cap->capabilities = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_READWRITE;
        } else {
            memcpy(cap->driver, "output", 7);
            memcpy(cap->card, "a video output", 15);
            cap->capabilities = V4L2_CAP_VIDEO_OUTPUT | V4L2_CAP_STREAMING |
                                V4L2_CAP_DEVICE_CAPS;
            cap->device_caps = V4L2_CAP_VIDEO_OUTPUT | V4L2_CAP_STREAMING;
        }
        return 0;
    }
    errno = ENOTTY;
    return -1;
}

static void *f_mmap(void *ctx, void *addr, size_t len, int prot, int flags, int fd, off_t off)
{
    (void)ctx, (void)addr, (void)len, (void)prot, (void)flags, (void)fd, (void)off;
    errno = ENODEV;
    return MAP_FAILED;
}

static int f_munmap(void *ctx, void *addr, size_t len)
{
    (void)ctx, (void)addr, (void)len;
    return 0;
}

static int f_poll(void *ctx, struct pollfd *fds, nfds_t n, int timeout_ms)
{
    (void)ctx, (void)fds, (void)n, (void)timeout_ms;
    errno = ENODEV;
    return -1;
}

static int f_fstat(void *ctx, int fd, struct stat *st)
{
    fake_t *f = ctx;
    (void)fd;
    if (f->mode == F_FSTAT_FAILS) {
        errno = EIO;
        return -1;
    }
    memset(st, 0, sizeof(*st));
    st->st_mode = S_IFCHR | 0660;
    return 0;
}

static char *f_realpath(void *ctx, const char *path, char *resolved)
{
    fake_t *f = ctx;
    if (f->mode == F_LONG_NAME) {
        /* a by-id link resolving to a name longer than cap_info_t.path */
        memset(resolved, 'v', 300);
        memcpy(resolved, "/dev/", 5);
        resolved[300] = '\0';
        return resolved;
    }
    snprintf(resolved, PATH_MAX, "%s", path);
    return resolved;
}

static int v4l2_open_with(fake_mode_t mode, cap_info_t *info)
{
    static fake_t fake;
    static cap_sys_t sys = {&fake, f_open, f_close, f_ioctl, f_mmap, f_munmap, f_poll, f_fstat,
                            f_realpath};
    cap_config_t cfg;
    cap_device_t *dev = (cap_device_t *)&fake; /* must be set to NULL */
    int rc;
    memset(&fake, 0, sizeof(fake));
    fake.mode = mode;
    memset(&cfg, 0, sizeof(cfg));
    cfg.path = "/dev/v4l/by-id/usb-fake-video-index0";
    cfg.format = -1;
    cfg.sys = &sys;
    rc = cap_v4l2_ops.open(&dev, info, &cfg);
    assert_null(dev);
    assert_int_equal(fake.open_fds, 0); /* nothing left open */
    printf("v4l2 open (mode %d): %d, \"%s\"\n", (int)mode, rc, info->error);
    assert_true(info->error[0] != '\0');
    return rc;
}

static void v4l2_open_failures_are_named_and_leave_nothing_open(void **state)
{
    cap_info_t info;
    cap_device_t *dev = NULL;
    cap_config_t cfg;
    (void)state;
    assert_int_equal(v4l2_open_with(F_LONG_NAME, &info), -ENAMETOOLONG);
    assert_non_null(strstr(info.error, "device name too long"));
    assert_int_equal(v4l2_open_with(F_OPEN_FAILS, &info), -EACCES);
    assert_non_null(strstr(info.error, "cannot open"));
    assert_int_equal(v4l2_open_with(F_FSTAT_FAILS, &info), -EIO);
    assert_non_null(strstr(info.error, "fstat"));
    /* a node that cannot capture is permanent, as no V4L2 at all is
     * (-ENOTTY: the loop exits 7, never retries; test_loop) */
    assert_int_equal(v4l2_open_with(F_NOT_CAPTURE, &info), -ENOTTY);
    assert_non_null(strstr(info.error, "(a video output) does not capture video"));
    assert_int_equal(v4l2_open_with(F_METADATA, &info), -ENOTTY);
    assert_non_null(strstr(info.error, "/dev/v4l/by-id/usb-fake-video-index0 (HD Webcam) does "
                                       "not capture video (capabilities 0x04800000): a metadata "
                                       "or output node? use the capture node, e.g. /dev/video0"));
    assert_int_equal(v4l2_open_with(F_NO_STREAMING, &info), -ENOTTY);
    assert_non_null(strstr(info.error, "(a read() camera) does not support streaming I/O: use "
                                       "the camera's capture node"));

    memset(&cfg, 0, sizeof(cfg));
    assert_int_equal(cap_v4l2_ops.open(NULL, &info, &cfg), -EINVAL);
    assert_int_equal(cap_v4l2_ops.open(&dev, NULL, &cfg), -EINVAL);
    assert_int_equal(cap_v4l2_ops.open(&dev, &info, NULL), -EINVAL);
    assert_int_equal(cap_v4l2_ops.start(NULL), -EINVAL);
    assert_int_equal(cap_v4l2_ops.dequeue(NULL, NULL), -EINVAL);
    assert_int_equal(cap_v4l2_ops.requeue(NULL, NULL), -EINVAL);
    assert_int_equal(cap_v4l2_ops.stop(NULL), -EINVAL);
    cap_v4l2_ops.close(NULL);
}

/* ---- libcamera: the adapter's argument checks ----------------------------------- */

/* The adapter itself, built with the shim or without: the checks come
 * before any use of it. */
static void libcamera_operations_refuse_null_arguments(void **state)
{
    const cap_ops_t *ops = &cap_libcamera_adapter_ops;
    cap_info_t info;
    cap_device_t *dev = NULL;
    cap_config_t cfg;
    (void)state;
    memset(&cfg, 0, sizeof(cfg));
    assert_int_equal(ops->open(NULL, &info, &cfg), -EINVAL);
    assert_int_equal(ops->open(&dev, NULL, &cfg), -EINVAL);
    assert_int_equal(ops->open(&dev, &info, NULL), -EINVAL);
    assert_int_equal(ops->start(NULL), -EINVAL);
    assert_int_equal(ops->dequeue(NULL, NULL), -EINVAL);
    assert_int_equal(ops->requeue(NULL, NULL), -EINVAL);
    assert_int_equal(ops->stop(NULL), -EINVAL);
    ops->close(NULL);
}

/* ---- replay ------------------------------------------------------------------------- */

static char g_dir[64];

static void put_file(const char *name, const char *bytes)
{
    char path[160];
    FILE *f;
    snprintf(path, sizeof(path), "%s/%s", g_dir, name);
    f = fopen(path, "wb");
    assert_non_null(f);
    fputs(bytes, f);
    fclose(f);
}

static void put_pgm(const char *name, int w, int h)
{
    tu_put_flat_pgm(g_dir, name, w, h);
}

static int make_dir(void **state)
{
    (void)state;
    return tu_make_tmpdir(g_dir, sizeof(g_dir), "faults");
}

static int remove_dir(void **state)
{
    (void)state;
    return tu_remove_tree(g_dir);
}

static void on_alarm(int sig)
{
    (void)sig;
}

static void replay_faults_are_named(void **state)
{
    cap_info_t info;
    cap_config_t cfg;
    cap_device_t *dev = NULL;
    cap_frame_t fr[3], extra;
    char longname[5000], sub[128];
    struct sigaction sa;
    struct itimerval it;
    int i;
    (void)state;

    memset(&cfg, 0, sizeof(cfg));
    assert_int_equal(cap_replay_ops.open(NULL, &info, &cfg), -EINVAL);
    /* a directory name longer than the backend keeps */
    memset(longname, 'd', sizeof(longname) - 1);
    longname[0] = '/';
    longname[sizeof(longname) - 1] = '\0';
    cfg.path = longname;
    assert_int_equal(cap_replay_ops.open(&dev, &info, &cfg), -ENAMETOOLONG);
    printf("replay, long name: %s\n", info.error);
    assert_non_null(strstr(info.error, "too long"));
    /* only unreadable frames: the last one's reason */
    snprintf(sub, sizeof(sub), "%s/bad", g_dir);
    assert_int_equal(mkdir(sub, 0755), 0);
    put_file("bad/000.png", "not a png");
    put_file("bad/001.pgm", "P5\n4 4\n255\n");
    cfg.path = sub;
    assert_int_equal(cap_replay_ops.open(&dev, &info, &cfg), -EBADMSG);
    printf("replay, unreadable frames: %s\n", info.error);
    assert_non_null(strstr(info.error, "001.pgm"));
    assert_null(dev);

    /* a good recording of three frames at 1 fps, two buffers */
    snprintf(sub, sizeof(sub), "%s/good", g_dir);
    assert_int_equal(mkdir(sub, 0755), 0);
    put_pgm("good/000.pgm", 16, 12);
    put_pgm("good/001.pgm", 16, 12);
    put_pgm("good/002.pgm", 16, 12);
    cfg.path = sub;
    cfg.fps = 1;
    cfg.buffers = 2;
    assert_int_equal(cap_replay_ops.open(&dev, &info, &cfg), 0);
    assert_int_equal(cap_replay_ops.wait(dev, 0), -EINVAL); /* before start */
    assert_int_equal(cap_replay_ops.dequeue(dev, &fr[0]), -EINVAL);
    assert_non_null(strstr(cap_replay_ops.error(dev), "before start"));
    assert_int_equal(cap_replay_ops.start(dev), 0);
    assert_int_equal(cap_replay_ops.wait(dev, 1000), 0);
    assert_int_equal(cap_replay_ops.dequeue(dev, &fr[0]), 0); /* frame 0 is due at once */
    /* frame 1 is due in 1 s: a signal during the sleep is -EINTR. The
     * timer repeats every 20 ms, so that a signal falls in the sleep even
     * when this process is preempted past the first one (a one-shot timer
     * could fire before the sleep began, and the wait would sleep on to
     * the frame, or to its timeout). */
    memset(&sa, 0, sizeof(sa));
    sa.sa_handler = on_alarm; /* no SA_RESTART */
    assert_int_equal(sigaction(SIGALRM, &sa, NULL), 0);
    memset(&it, 0, sizeof(it));
    it.it_value.tv_usec = 20000;
    it.it_interval.tv_usec = 20000;
    assert_int_equal(setitimer(ITIMER_REAL, &it, NULL), 0);
    assert_int_equal(cap_replay_ops.wait(dev, 5000), -EINTR);
    assert_int_equal(cap_replay_ops.wait(dev, 200), -EINTR); /* within the timeout's sleep */
    memset(&it, 0, sizeof(it));
    assert_int_equal(setitimer(ITIMER_REAL, &it, NULL), 0);
    /* not due yet: some 50 ms since start; it is late only after 1 s */
    assert_int_equal(cap_replay_ops.dequeue(dev, &fr[1]), -EAGAIN);
    assert_int_equal(cap_replay_ops.stop(dev), 0);
    cap_replay_ops.close(dev);

    /* unpaced: dequeue with every buffer lent is -EAGAIN; requeue of a
     * frame not lent is -EINVAL */
    cfg.fps = 0;
    assert_int_equal(cap_replay_ops.open(&dev, &info, &cfg), 0);
    assert_int_equal(cap_replay_ops.start(dev), 0);
    for (i = 0; i < 2; i++)
        assert_int_equal(cap_replay_ops.dequeue(dev, &fr[i]), 0);
    assert_int_equal(cap_replay_ops.dequeue(dev, &extra), -EAGAIN);
    assert_int_equal(cap_replay_ops.requeue(dev, &fr[0]), 0);
    assert_int_equal(cap_replay_ops.requeue(dev, &fr[0]), -EINVAL);
    printf("replay, requeue twice: %s\n", cap_replay_ops.error(dev));
    assert_int_equal(cap_replay_ops.requeue(NULL, &fr[1]), -EINVAL);
    assert_int_equal(cap_replay_ops.start(NULL), -EINVAL);
    assert_int_equal(cap_replay_ops.stop(NULL), -EINVAL);
    assert_int_equal(cap_replay_ops.wait(NULL, 0), -EINVAL);
    assert_int_equal(cap_replay_ops.dequeue(NULL, &extra), -EINVAL);
    cap_replay_ops.close(dev);
}

/* ---- sd_notify ------------------------------------------------------------------------ */

static int notify_in_child(void *ctx)
{
    notify_t n;
    int rc;
    (void)ctx;
    rc = notify_init(&n);
    notify_fini(&n);
    return -rc;
}

static void notify_faults_are_errors(void **state)
{
    notify_t n;
    (void)state;
    setenv("WATCHDOG_USEC", "3000000", 1);
    setenv("WATCHDOG_PID", "12x", 1);
    assert_int_equal(notify_init(&n), -EINVAL);
    notify_fini(&n);
    unsetenv("WATCHDOG_PID");
    unsetenv("WATCHDOG_USEC");
    setenv("NOTIFY_SOCKET", "/run/systemd/notify", 1);
    assert_int_equal(in_child_without_fds(notify_in_child, NULL), EMFILE);
    unsetenv("NOTIFY_SOCKET");
}

/* ---- the control socket --------------------------------------------------------------- */

static int ctl_open_in_child(void *ctx)
{
    ctl_t c;
    int rc = ctl_open(&c, ctx);
    ctl_close(&c);
    return -rc;
}

static int ctl_request_in_child(void *ctx)
{
    char reply[64];
    return -ctl_request(ctx, "status", reply, sizeof(reply), 100);
}

static void control_socket_faults_are_errors(void **state)
{
    char path[128], reply[64];
    (void)state;
    snprintf(path, sizeof(path), "%s/control", g_dir);
    assert_int_equal(ctl_request(path, "status", reply, 0, 100), -EINVAL);
    assert_int_equal(ctl_request(path, "status\nstop", reply, sizeof(reply), 100), -EINVAL);
    assert_int_equal(in_child_without_fds(ctl_request_in_child, path), EMFILE);
    assert_int_equal(in_child_without_fds(ctl_open_in_child, path), EMFILE);
}

/* ---- session, config --------------------------------------------------------------------- */

static void session_refuses_frames_it_cannot_size_for(void **state)
{
    cfg_t c;
    ses_params_t p;
    char err[256];
    (void)state;
    cfg_defaults(&c);
    ses_params_from_cfg(&p, &c);
    assert_null(ses_create(&p, 40000, 480, err, sizeof(err)));
    printf("%s\n", err);
    assert_non_null(strstr(err, "cannot be sized for 40000x480"));
}

static void config_path_and_output_faults_are_named(void **state)
{
    cfg_t c;
    char path[CFG_STR_MAX + 10], err[CFG_STR_MAX + 256];
    (void)state;
    memset(path, 'c', sizeof(path) - 1);
    path[0] = '/';
    path[sizeof(path) - 1] = '\0';
    cfg_defaults(&c);
    assert_int_equal(cfg_load(&c, path, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "path longer than"));
    cfg_defaults(&c);
    c.output[0] = '\0';
    assert_int_equal(cfg_check(&c, err, sizeof(err)), -1);
    printf("%s\n", err);
    assert_non_null(strstr(err, "output needs a prefix"));
}

/* ---- the event loop ------------------------------------------------------------------------ */

static char g_log[160];

static int loop_in_child(void *ctx)
{
    FILE *log = fopen(g_log, "w");
    int rc;
    if (!log)
        return 201;
    dlog_init(log, DLOG_DEBUG);
    rc = loop_run(ctx, &cap_replay_ops);
    fclose(log);
    return rc;
}

static int loop_in_child_no_fds(void *ctx)
{
    dlog_init(stderr, DLOG_DEBUG);
    return loop_run(ctx, &cap_replay_ops);
}

/* Whether the captured log has a line with text. */
static int log_has(const char *text)
{
    return tu_file_has(g_log, text);
}

static void event_loop_faults_stop_it_with_a_reason(void **state)
{
    static cfg_t c;
    char err[512], sub[128], out[160], want[512];
    int rc;
    (void)state;
    snprintf(sub, sizeof(sub), "%s/loop", g_dir);
    assert_int_equal(mkdir(sub, 0755), 0);
    put_pgm("loop/000.pgm", 64, 48);
    put_pgm("loop/001.pgm", 64, 48);
    snprintf(out, sizeof(out), "%s/out/camera", g_dir);
    cfg_defaults(&c);
    assert_int_equal(cfg_set(&c, "source", "replay", "test", 0, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&c, "replay", sub, "test", 0, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&c, "output", out, "test", 0, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&c, "oneshot", "yes", "test", 0, err, sizeof(err)), 0);
    /* a safety net: the two frames end the run long before (under valgrind
     * on a loaded machine 0.5 s was not always enough, and EXIT_TIMEOUT
     * would hide the EXIT_SOURCE this checks) */
    assert_int_equal(cfg_set(&c, "timeout", "60", "test", 0, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&c, "control_socket", "none", "test", 0, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&c, "width", "320", "test", 0, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&c, "height", "240", "test", 0, err, sizeof(err)), 0);
    assert_int_equal(cfg_check(&c, err, sizeof(err)), 0);

    /* no descriptor for the signal pipe */
    assert_int_equal(in_child_without_fds(loop_in_child_no_fds, &c), EXIT_INTERNAL);

    /* 64x48 frames asked for as 320x240: a recording's size is its files',
     * said with what to do, then the recording ends */
    snprintf(g_log, sizeof(g_log), "%s/loop.log", g_dir);
    rc = in_child(loop_in_child, &c);
    printf("rectcald loop: exit %d\n", rc);
    snprintf(want, sizeof(want), "asked for 320x240 frames (width, height), but a recording plays "
             "at the size of its files: %s's first frame is 64x48, and the calibration will be for "
             "that; drop width and height for a recording, or replay one of 320x240 frames", sub);
    if (!log_has(want))
        fail_msg("no line \"%s\" in the log", want);
    assert_int_equal(rc, EXIT_SOURCE); /* the recording ended without a calibration */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(v4l2_open_failures_are_named_and_leave_nothing_open),
        cmocka_unit_test(libcamera_operations_refuse_null_arguments),
        cmocka_unit_test(replay_faults_are_named),
        cmocka_unit_test(notify_faults_are_errors),
        cmocka_unit_test(control_socket_faults_are_errors),
        cmocka_unit_test(session_refuses_frames_it_cannot_size_for),
        cmocka_unit_test(config_path_and_output_faults_are_named),
        cmocka_unit_test(event_loop_faults_stop_it_with_a_reason),
    };
    return cmocka_run_group_tests(tests, make_dir, remove_dir);
}
