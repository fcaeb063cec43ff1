/*
 * test_loop.c: rectcald's event loop against a fake frame source (a
 * cap_ops_t in this file), in-process: a device that goes away is reopened
 * with doubling waits; EAGAIN, EINTR, frames the driver flags and POLLHUP
 * are handled; oneshot gives up at its timeout and when a recording ends,
 * with the exit status and the log line saying why; SIGTERM stops either
 * mode; the control socket answers while it runs; systemd hears READY,
 * WATCHDOG and STOPPING.
 *
 * The fake's frames are blank (no rectangle) unless a test shows views:
 * then it plays frames rendered from a synthetic scene (tools/common/
 * render.h: 320x240, f = 300 px, three views tilted about different axes),
 * each held for HOLD frames with GAP blank frames between, over and over,
 * and the daemon calibrates and writes its files.
 *
 * Time: the machine that runs this is shared and loaded, so a test that
 * waits for something to happen ends when it has happened (the fake raises
 * SIGTERM at a frame: live_until_frame), not at a timeout a slow run might
 * reach first; the timeouts there are safety nets. Where time is what is
 * tested (timeouts, reopen waits, watchdog pings), a wait is never shorter
 * than asked (a lower bound scheduling cannot break), the waits the loop
 * schedules are read from its own log, and upper bounds only catch gross
 * errors (seconds, not tenths).
 */
#define _DEFAULT_SOURCE /* SCM_TIMESTAMP */
#include "testutil.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "capture.h"
#include "config.h"
#include "ctl.h"
#include "dlog.h"
#include "loop.h"
#include "render.h"
#include "scene.h"
#include "tool_exit.h"

#define FW 320
#define FH 240
#define MAX_OPENS 16
#define N_VIEWS 3
#define HOLD 8 /* frames a view is held */
#define GAP 3  /* blank frames between views */

/* ---- the fake source ------------------------------------------------------ */

typedef struct {
    /* script */
    int live;            /* 1: a pollable descriptor (a camera); 0: a recording */
    int n_frames;        /* recording: frames before -ENODATA; live: ignored */
    int open_failures;   /* the first this many opens fail with -ENOENT */
    int not_a_device;    /* every open fails with -ENOTTY (not a V4L2 device) */
    int reopen_failures; /* after a first good open, this many more fail */
    int enodev_at;       /* dequeue says -ENODEV at this frame (1-based; 0 never), once */
    int hup_at;          /* the descriptor hangs up after this frame, once */
    int eagain_every;    /* every Nth dequeue says -EAGAIN ... */
    int eintr_every;     /* every Nth dequeue says -EINTR */
    int flag_every;      /* every Nth frame is flagged damaged */
    int sigterm_at;      /* raise SIGTERM when this frame is taken */
    int width2, height2; /* after the first reopen: this size (0: same) */
    int show_views;      /* 1: play the rendered views (else blank frames) */
    int start_fails;     /* the first start fails with -EIO, "VIDIOC_STREAMON: ..." */
    int eproto_at;       /* dequeue says -EPROTO at this frame, once */
    int eio_every;       /* every Nth dequeue says -EIO (one bad frame, carry on) */
    int short_at;        /* this frame's bytes are too few for its geometry */
    int requeue_enodev_at; /* requeue of this frame says -ENODEV */
    int tiny;            /* frames of 4x4 pixels: no session can be made for them */
    int unpaced;         /* live: a new frame whenever one is asked for */
    int sighup_at;       /* raise SIGHUP when this frame is taken */
    char error[80];      /* what ops->error says */
    int fix_dir_at;      /* at this frame create fix_dir and raise SIGHUP */
    const char *fix_dir;
    /* record */
    int opens, closes, dequeues, frames, requeues, held;
    double open_time[MAX_OPENS];
    int hung;
    double next_frame_at;
    int pipe_fd[2];
    uint8_t pixels[FW * FH * 4];
    int width, height;
} fake_t;

static fake_t g_fake;
static image_t g_views[N_VIEWS]; /* rendered once, in setup */
struct cap_device {
    int dummy;
};
static struct cap_device g_dev;

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + t.tv_nsec * 1e-9;
}

static int fake_open(cap_device_t **dev, cap_info_t *info, const cap_config_t *cfg)
{
    fake_t *f = &g_fake;
    (void)cfg;
    if (f->opens < MAX_OPENS)
        f->open_time[f->opens] = now_s();
    f->opens++;
    memset(info, 0, sizeof(*info));
    if (f->not_a_device) {
        snprintf(info->error, sizeof(info->error), "/dev/fake is no V4L2 device");
        *dev = NULL;
        return -ENOTTY;
    }
    if (f->opens <= f->open_failures ||
        (f->opens > 1 && f->opens <= 1 + f->reopen_failures)) {
        snprintf(info->error, sizeof(info->error), "open /dev/fake: No such file or directory");
        *dev = NULL;
        return -ENOENT;
    }
    f->width = f->tiny ? 4 : f->opens > 1 && f->width2 ? f->width2 : FW;
    f->height = f->tiny ? 4 : f->opens > 1 && f->height2 ? f->height2 : FH;
    info->width = f->width;
    info->height = f->height;
    info->format = CAP_FMT_GREY;
    info->bytesperline = (size_t)f->width;
    snprintf(info->driver, sizeof(info->driver), "fake");
    snprintf(info->card, sizeof(info->card), "Fake Camera");
    snprintf(info->path, sizeof(info->path), "/dev/fake");
    if (f->live) {
        assert_int_equal(pipe(f->pipe_fd), 0);
        assert_int_equal(write(f->pipe_fd[1], "x", 1), 1); /* always readable */
    }
    f->hung = 0;
    *dev = &g_dev;
    return 0;
}

static int fake_start(cap_device_t *dev)
{
    (void)dev;
    if (g_fake.start_fails) {
        g_fake.start_fails--;
        snprintf(g_fake.error, sizeof(g_fake.error), "VIDIOC_STREAMON on /dev/fake: I/O error");
        return -EIO;
    }
    return 0;
}
static int fake_stop(cap_device_t *dev) { (void)dev; return 0; }

static int fake_pollfd(cap_device_t *dev)
{
    (void)dev;
    return g_fake.live ? g_fake.pipe_fd[0] : -1;
}

static int fake_wait(cap_device_t *dev, int timeout_ms)
{
    (void)dev;
    (void)timeout_ms;
    return 0;
}

static int fake_dequeue(cap_device_t *dev, cap_frame_t *fr)
{
    fake_t *f = &g_fake;
    (void)dev;
    f->dequeues++;
    if (f->hung)
        return -EAGAIN; /* hung up: no more frames; poll says POLLHUP */
    if (f->eintr_every && f->dequeues % f->eintr_every == 0)
        return -EINTR;
    if (f->eagain_every && f->dequeues % f->eagain_every == 0)
        return -EAGAIN;
    if (!f->live && f->frames >= f->n_frames)
        return -ENODATA;
    if (f->eio_every && f->dequeues % f->eio_every == 0)
        return -EIO;
    if (f->eproto_at && f->frames + 1 == f->eproto_at) {
        f->eproto_at = 0;
        snprintf(f->error, sizeof(f->error), "VIDIOC_DQBUF on /dev/fake: index 9 of 4 buffers");
        return -EPROTO;
    }
    if (f->held >= 2)
        return -EAGAIN; /* every buffer is with the caller */
    /* A 200 fps camera: a new frame every 5 ms, and never a second one
     * while the loop holds the first (held: taken, not yet requeued). So
     * the loop judges every frame, and a script's "at frame N" means the
     * same on a loaded machine, where the loop could otherwise be
     * preempted for 5 ms between two dequeues and find two (the newer
     * superseding the older: its flag or its SIGTERM would count late). */
    if (f->live && !f->unpaced && f->held >= 1)
        return -EAGAIN;
    if (f->live && !f->unpaced) {
        double t = now_s();
        if (t < f->next_frame_at)
            return -EAGAIN;
        f->next_frame_at = t + 0.005;
    }
    if (f->enodev_at && f->frames + 1 == f->enodev_at) {
        f->enodev_at = 0;
        return -ENODEV;
    }
    f->frames++;
    if (f->hup_at && f->frames == f->hup_at) {
        f->hup_at = 0;
        close(f->pipe_fd[1]); /* the read end now polls POLLHUP */
        f->pipe_fd[1] = -1;
        f->hung = 1;
    }
    if (f->sigterm_at && f->frames == f->sigterm_at)
        raise(SIGTERM);
    if (f->sighup_at && f->frames == f->sighup_at)
        raise(SIGHUP);
    if (f->fix_dir_at && f->frames == f->fix_dir_at) {
        assert_int_equal(mkdir(f->fix_dir, 0755), 0);
        raise(SIGHUP);
    }
    memset(fr, 0, sizeof(*fr));
    fr->data = f->pixels;
    if (f->show_views) {
        int k = (f->frames - 1) % (N_VIEWS * (HOLD + GAP));
        if (k % (HOLD + GAP) < HOLD)
            fr->data = g_views[k / (HOLD + GAP)].data;
    }
    fr->width = f->width;
    fr->height = f->height;
    fr->bytesperline = (size_t)f->width;
    fr->bytes = (size_t)f->width * (size_t)f->height;
    fr->format = CAP_FMT_GREY;
    fr->sequence = (uint32_t)f->frames;
    fr->error = f->flag_every && f->frames % f->flag_every == 0;
    if (f->short_at == f->frames)
        fr->bytes = 100;
    f->held++;
    return 0;
}

static int fake_requeue(cap_device_t *dev, const cap_frame_t *fr)
{
    (void)dev;
    g_fake.requeues++;
    g_fake.held--;
    if (g_fake.requeue_enodev_at && (int)fr->sequence == g_fake.requeue_enodev_at) {
        g_fake.requeue_enodev_at = 0;
        return -ENODEV;
    }
    return 0;
}

static void fake_close(cap_device_t *dev)
{
    fake_t *f = &g_fake;
    if (!dev)
        return;
    f->closes++;
    if (f->live) {
        close(f->pipe_fd[0]);
        if (f->pipe_fd[1] >= 0)
            close(f->pipe_fd[1]);
    }
    f->held = 0;
}

static const char *fake_error(const cap_device_t *dev)
{
    (void)dev;
    return g_fake.error;
}

static const cap_ops_t fake_ops = {"fake",       fake_open,    fake_start, fake_pollfd,
                                   fake_wait,    fake_dequeue, fake_requeue, fake_stop,
                                   fake_close,   fake_error};

/* ---- running the loop ---------------------------------------------------- */

static char *g_log;
static size_t g_log_len;

static void reset(cfg_t *c)
{
    memset(&g_fake, 0, sizeof(g_fake));
    memset(g_fake.pixels, 128, sizeof(g_fake.pixels));
    g_fake.pipe_fd[0] = g_fake.pipe_fd[1] = -1;
    cfg_defaults(c);
    /* a test that calibrates names its own directory; by default a write fails */
    snprintf(c->output, sizeof(c->output), "/nonexistent/rectcal-loop-test/camera");
    c->control_socket[0] = '\0'; /* "none" */
    c->oneshot = 1;
    c->timeout = 60; /* a safety net; a test of the timeout sets its own */
    c->reopen_max_s = 1;
    unsetenv("NOTIFY_SOCKET");
    unsetenv("WATCHDOG_USEC");
    unsetenv("WATCHDOG_PID");
}

/* A live camera that stops the run with SIGTERM when frame n is taken:
 * oneshot then exits EXIT_INTERRUPTED (and continuous EXIT_OK). The
 * timeout is a safety net only. */
static void live_until_frame(cfg_t *c, int n)
{
    reset(c);
    g_fake.live = 1;
    g_fake.sigterm_at = n;
    c->timeout = 30;
}

static int run_loop_at(const cfg_t *c, dlog_level_t level)
{
    FILE *log;
    int rc;
    free(g_log);
    g_log = NULL;
    log = open_memstream(&g_log, &g_log_len);
    dlog_init(log, level);
    rc = loop_run(c, &fake_ops);
    fclose(log);
    dlog_init(stderr, DLOG_INFO);
    print_message("--- log (exit %d):\n%s", rc, g_log);
    return rc;
}

static int run_loop(const cfg_t *c)
{
    return run_loop_at(c, DLOG_INFO);
}

static void expect_log(const char *phrase)
{
    if (!strstr(g_log, phrase))
        fail_msg("the log lacks \"%s\"", phrase);
}

/* ---- tests ------------------------------------------------------------------ */

static void oneshot_gives_up_at_its_timeout_saying_why(void **state)
{
    cfg_t c;
    double t0;
    int rc;
    (void)state;
    reset(&c);
    g_fake.live = 1;
    c.timeout = 0.5;
    t0 = now_s();
    rc = run_loop(&c);
    assert_int_equal(rc, EXIT_TIMEOUT);
    /* never early; late only by the scheduling of a loaded machine (2 s
     * would be a loop sleeping through its deadline, e.g. until the 10 s
     * progress timer) */
    t0 = now_s() - t0;
    print_message("timed out after %.3f s\n", t0);
    assert_true(t0 >= 0.5);
    assert_true(t0 < 0.5 + 2.0);
    expect_log("timeout after 0.5 s: 0 of 3 views accepted (last: not_found");
    /* it kept taking frames to the end: about 100 at 200 fps, 40 or more
     * under valgrind; 3 whatever the load */
    print_message("%d frames taken\n", g_fake.frames);
    assert_true(g_fake.frames >= 3);
    assert_int_equal(g_fake.requeues, g_fake.frames); /* every buffer went back */
}

static void a_path_that_is_no_video_device_fails_at_once_with_status_7(void **state)
{
    cfg_t c;
    int oneshot;
    (void)state;
    for (oneshot = 1; oneshot >= 0; oneshot--) {
        reset(&c);
        c.oneshot = oneshot;
        g_fake.live = 1;
        g_fake.not_a_device = 1;
        c.timeout = 30; /* a safety net: it must not wait for it */
        assert_int_equal(run_loop(&c), EXIT_SOURCE);
        assert_int_equal(g_fake.opens, 1); /* never retried */
        expect_log("error: cannot open fake /dev/video0: /dev/fake is no V4L2 device; this is "
                   "not a video capture device: give --device the camera's node");
    }
}

static void a_device_that_never_opens_times_out_naming_the_error(void **state)
{
    cfg_t c;
    (void)state;
    reset(&c);
    g_fake.live = 1;
    g_fake.open_failures = 1000;
    c.timeout = 1.7;
    assert_int_equal(run_loop(&c), EXIT_TIMEOUT);
    expect_log("cannot open fake /dev/video0: open /dev/fake: No such file or directory; "
               "retrying in 0.25 s");
    expect_log("never opened (open /dev/fake: No such file or directory)");
    /* Opens at 0, 0.25, 0.75 and 1.75 s at the soonest: a fourth before
     * the 1.7 s timeout would be a wait cut short (exact: waits are never
     * shorter); the third may be 0.95 s late before it misses the timeout
     * (a gross error: a lost timer) */
    print_message("opens at %.3f and %.3f s after the first\n",
                  g_fake.open_time[1] - g_fake.open_time[0],
                  g_fake.open_time[2] - g_fake.open_time[0]);
    assert_int_equal(g_fake.opens, 3);
    assert_true(g_fake.open_time[1] - g_fake.open_time[0] >= 0.25);
    assert_true(g_fake.open_time[2] - g_fake.open_time[1] >= 0.5);
}

static void an_unplugged_device_is_reopened(void **state)
{
    cfg_t c;
    (void)state;
    live_until_frame(&c, 25);
    g_fake.enodev_at = 20;
    assert_int_equal(run_loop(&c), EXIT_INTERRUPTED);
    expect_log("fake /dev/video0 lost: the device went away; reopening in 0.25 s");
    expect_log("fake reopened /dev/fake: 320x240 GREY (Fake Camera)");
    assert_int_equal(g_fake.opens, 2);
    assert_true(g_fake.open_time[1] - g_fake.open_time[0] >= 0.25);
    assert_int_equal(g_fake.frames, 25); /* streaming again after the reopen */
    assert_int_equal(g_fake.closes, 2);
}

static void failed_reopens_wait_longer_each_time_up_to_the_limit(void **state)
{
    /* after the hang-up at frame 5: 0.25 s, fail, 0.5 s, fail, 0.6 s (the
     * cap, not 1 s), back; SIGTERM 3 frames after. The waits scheduled are
     * the log's (the repeated open error is logged at debug level); the
     * waits measured are never shorter, and at most a loaded machine's
     * scheduling longer (2 s would be a lost timer). */
    static const double waits[3] = {0.25, 0.5, 0.6};
    cfg_t c;
    int i;
    (void)state;
    live_until_frame(&c, 8);
    g_fake.hup_at = 5;
    g_fake.reopen_failures = 2;
    c.reopen_max_s = 0.6;
    assert_int_equal(run_loop_at(&c, DLOG_DEBUG), EXIT_INTERRUPTED);
    expect_log("lost: poll: POLLHUP; reopening in 0.25 s");
    expect_log("cannot open fake /dev/video0: open /dev/fake: No such file or directory; "
               "retrying in 0.5 s");
    expect_log("cannot open fake /dev/video0: open /dev/fake: No such file or directory; "
               "retrying in 0.6 s");
    expect_log("fake reopened /dev/fake");
    assert_null(strstr(g_log, "retrying in 1 s"));
    assert_int_equal(g_fake.opens, 4);
    for (i = 0; i < 3; i++) {
        double d = g_fake.open_time[i + 1] - g_fake.open_time[i];
        print_message("open %d after %.3f s (scheduled %.2f s after the previous event)\n", i + 2,
                      d, waits[i]);
        if (!(d >= waits[i] && d < waits[i] + 2.0))
            fail_msg("wait before open %d: %.3f s, expected %.2f s", i + 2, d, waits[i]);
    }
}

static void eagain_eintr_and_flagged_frames_keep_the_loop_going(void **state)
{
    cfg_t c;
    (void)state;
    live_until_frame(&c, 45);
    g_fake.eagain_every = 3;
    g_fake.eintr_every = 7;
    g_fake.flag_every = 4;
    assert_int_equal(run_loop(&c), EXIT_INTERRUPTED);
    assert_int_equal(g_fake.opens, 1); /* never taken for a lost device */
    expect_log("frame 4 flagged as damaged by the driver, skipped (1 so far)");
    expect_log("flagged as damaged by the driver, skipped (10 so far)");
    assert_int_equal(g_fake.requeues, g_fake.frames);
}

static void a_recording_that_ends_early_fails_oneshot_with_status_7(void **state)
{
    cfg_t c;
    (void)state;
    reset(&c);
    g_fake.live = 0;
    g_fake.n_frames = 12;
    c.timeout = 60; /* a safety net: the event ends it */
    assert_int_equal(run_loop(&c), EXIT_SOURCE);
    expect_log("the recording ended after 12 frames");
    expect_log("the recording ended with 0 of 3 views accepted");
    assert_int_equal(g_fake.frames, 12);
}

static void sigterm_stops_oneshot_with_status_8_and_continuous_with_0(void **state)
{
    cfg_t c;
    (void)state;
    reset(&c);
    g_fake.live = 1;
    g_fake.sigterm_at = 30;
    c.timeout = 60; /* a safety net: the event ends it */
    assert_int_equal(run_loop(&c), EXIT_INTERRUPTED);
    expect_log("stopping on SIGTERM");
    assert_int_equal(g_fake.frames, 30);
    assert_int_equal(g_fake.closes, 1);

    reset(&c);
    g_fake.live = 1;
    g_fake.sigterm_at = 30;
    c.oneshot = 0;
    assert_int_equal(run_loop(&c), EXIT_OK);
    expect_log("stopping on SIGTERM");
}

static void a_size_change_before_any_view_starts_over(void **state)
{
    cfg_t c;
    (void)state;
    live_until_frame(&c, 12);
    g_fake.enodev_at = 10;
    g_fake.width2 = 160;
    g_fake.height2 = 120;
    assert_int_equal(run_loop(&c), EXIT_INTERRUPTED);
    expect_log("frame size changed from 320x240 to 160x120 before any view: starting over");
}

static double realtime_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_REALTIME, &t);
    return (double)t.tv_sec + t.tv_nsec * 1e-9;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* A datagram listener bound at path, as systemd's notify socket is. */
static int notify_listener(const char *path)
{
    struct sockaddr_un a;
    int fd = socket(AF_UNIX, SOCK_DGRAM, 0);
    assert_true(fd >= 0);
    unlink(path);
    memset(&a, 0, sizeof(a));
    a.sun_family = AF_UNIX;
    snprintf(a.sun_path, sizeof(a.sun_path), "%s", path);
    assert_int_equal(bind(fd, (struct sockaddr *)&a, sizeof(a)), 0);
    return fd;
}

#define END_OF_TEST "END-OF-TEST" /* the test's own last datagram */

typedef struct {
    double t; /* the kernel's time of arrival (SO_TIMESTAMP, CLOCK_REALTIME) */
    char text[600];
} datagram_t;

/* The service manager, in a child process: takes each datagram as it
 * arrives (the socket queues only net.unix.max_dgram_qlen, 10 by default,
 * and notify_send drops what does not fit) until END_OF_TEST, and writes
 * them to out with the kernel's arrival stamps, so that the times are the
 * sender's, not this reader's scheduling. The poll timeout is a safety net. */
static void serve_notifications(int fd, int out)
{
    int on = 1;
    if (setsockopt(fd, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof(on)) != 0)
        _exit(3);
    for (;;) {
        union {
            char buf[CMSG_SPACE(sizeof(struct timeval))];
            struct cmsghdr align;
        } ctrl;
        datagram_t d;
        struct iovec iov;
        struct msghdr m;
        struct cmsghdr *cm;
        struct pollfd p = {fd, POLLIN, 0};
        struct timeval tv = {0, 0};
        ssize_t r;
        if (poll(&p, 1, 120000) != 1)
            _exit(4);
        memset(&d, 0, sizeof(d));
        iov.iov_base = d.text;
        iov.iov_len = sizeof(d.text) - 1;
        memset(&m, 0, sizeof(m));
        m.msg_iov = &iov;
        m.msg_iovlen = 1;
        m.msg_control = ctrl.buf;
        m.msg_controllen = sizeof(ctrl.buf);
        r = recvmsg(fd, &m, 0);
        if (r < 0 && errno == EINTR)
            continue;
        if (r < 0)
            _exit(5);
        for (cm = CMSG_FIRSTHDR(&m); cm; cm = CMSG_NXTHDR(&m, cm))
            if (cm->cmsg_level == SOL_SOCKET && cm->cmsg_type == SCM_TIMESTAMP)
                memcpy(&tv, CMSG_DATA(cm), sizeof(tv));
        d.t = (double)tv.tv_sec + 1e-6 * (double)tv.tv_usec;
        if (strcmp(d.text, END_OF_TEST) == 0)
            _exit(0);
        if (write(out, &d, sizeof(d)) != (ssize_t)sizeof(d))
            _exit(6);
    }
}

/* systemd hears READY (with a STATUS), WATCHDOG=1 at half of
 * WATCHDOG_USEC, and STOPPING, from a listener that reads as they come. */
static void systemd_hears_ready_watchdog_and_stopping(void **state)
{
    char path[64], all[4096] = "";
    datagram_t d;
    double ping_s[64], gap[64], t0, t1, median;
    int fd, pipefd[2], status, n_watchdog = 0, n = 0, i;
    pid_t pid;
    cfg_t c;
    (void)state;
    reset(&c);
    snprintf(path, sizeof(path), "/tmp/rectcal-loop-notify-%ld", (long)getpid());
    fd = notify_listener(path);
    assert_int_equal(pipe(pipefd), 0);
    pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        close(pipefd[0]);
        serve_notifications(fd, pipefd[1]);
    }
    close(pipefd[1]);
    setenv("NOTIFY_SOCKET", path, 1);
    setenv("WATCHDOG_USEC", "200000", 1); /* pings every 0.1 s */
    g_fake.live = 1;
    c.timeout = 1.0;
    t0 = realtime_s();
    assert_int_equal(run_loop(&c), EXIT_TIMEOUT);
    t1 = realtime_s();
    /* the loop's last datagram is in the queue before this one */
    {
        struct sockaddr_un a;
        memset(&a, 0, sizeof(a));
        a.sun_family = AF_UNIX;
        snprintf(a.sun_path, sizeof(a.sun_path), "%s", path);
        assert_int_equal(sendto(fd, END_OF_TEST, strlen(END_OF_TEST), 0, (struct sockaddr *)&a,
                                sizeof(a)),
                         (ssize_t)strlen(END_OF_TEST));
    }
    while (read(pipefd[0], &d, sizeof(d)) == (ssize_t)sizeof(d)) {
        n++;
        if (strcmp(d.text, "WATCHDOG=1") == 0) {
            assert_true(d.t > 0); /* the kernel stamped it */
            if (n_watchdog < 64)
                ping_s[n_watchdog] = d.t;
            n_watchdog++;
        } else if (strlen(all) + strlen(d.text) + 2 < sizeof(all)) {
            strcat(strcat(all, d.text), "|");
        }
    }
    close(pipefd[0]);
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_true(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    close(fd);
    unlink(path);
    print_message("notifications in %.3f s: %s (%d watchdog pings)\n", t1 - t0, all, n_watchdog);
    assert_null(strstr(g_log, "cannot notify")); /* nothing was dropped */
    /* the open's status comes first, then READY with the status after it */
    assert_non_null(strstr(all, "READY=1\nSTATUS=collecting: 0 of 3 views accepted|"));
    assert_non_null(strstr(all, "|STOPPING=1|"));
    /* Exact: the first ping at the start, ping k (from 0) no sooner than
     * k * 0.1 s after it (the loop schedules each from the time it sent
     * the last; scheduling can only make one late); 2 ms for the realtime
     * stamp against the loop's monotonic clock. That also bounds the
     * count: at most 1 + (t1 - t0) / 0.1. */
    if (n_watchdog < 1 || n_watchdog > 64)
        fail_msg("%d watchdog pings in %.3f s, expected about 10", n_watchdog, t1 - t0);
    for (i = 0; i < n_watchdog; i++)
        if (ping_s[i] < t0 + 0.1 * i - 0.002)
            fail_msg("ping %d came %.4f s after the start, sooner than %.1f s", i + 1,
                     ping_s[i] - t0, 0.1 * i);
    for (i = 1; i < n_watchdog; i++)
        gap[i - 1] = ping_s[i] - ping_s[i - 1];
    qsort(gap, (size_t)(n_watchdog - 1), sizeof(gap[0]), cmp_double);
    median = n_watchdog > 1 ? gap[(n_watchdog - 1) / 2] : 0;
    print_message("gaps between pings: median %.4f s, longest %.4f s\n", median,
                  n_watchdog > 1 ? gap[n_watchdog - 2] : 0);
    /* Gross errors only: the run lasts at least its 1 s timeout, so 4
     * pings or fewer means the loop does not ping from its timers; and a
     * loop pinging at the full WATCHDOG_USEC (0.2 s) instead of half would
     * have every gap at least 0.2 s, so a median below it tells them
     * apart whatever the load (half the pings would have to be 0.1 s
     * late to break it). */
    if (n_watchdog <= 4)
        fail_msg("%d watchdog pings in %.3f s, expected about 10", n_watchdog, t1 - t0);
    if (!(median < 0.2))
        fail_msg("median gap %.4f s between pings, expected 0.1 s (half of WATCHDOG_USEC)",
                 median);
}

static void on_alarm(int signo)
{
    static const char msg[] = "test_loop: the loop is stuck (alarm)\n";
    (void)signo;
    if (write(2, msg, sizeof(msg) - 1) < 0) {
    }
    _exit(1);
}

/* A service manager that stops reading (hung, or slow) must not stop the
 * loop: once its queue is full, a notification is dropped and said so,
 * and the loop goes on to its SIGTERM. It used to wait in sendto for
 * ever, deaf to SIGTERM; the alarm makes that a failure, not a hang. */
static void a_service_manager_that_does_not_read_cannot_stop_the_loop(void **state)
{
    char path[64];
    int fd;
    cfg_t c;
    (void)state;
    live_until_frame(&c, 60); /* about 0.3 s */
    snprintf(path, sizeof(path), "/tmp/rectcal-loop-deaf-%ld", (long)getpid());
    fd = notify_listener(path);
    setenv("NOTIFY_SOCKET", path, 1);
    setenv("WATCHDOG_USEC", "10000", 1); /* a ping every 5 ms: the queue fills */
    signal(SIGALRM, on_alarm);
    alarm(120);
    assert_int_equal(run_loop(&c), EXIT_INTERRUPTED);
    alarm(0);
    signal(SIGALRM, SIG_DFL);
    close(fd);
    unlink(path);
    expect_log("stopping on SIGTERM");
    expect_log("warning: cannot notify the service manager: Resource temporarily unavailable "
               "(1 so far)");
    assert_int_equal(g_fake.frames, 60);
}

static void the_control_socket_answers_while_the_loop_runs(void **state)
{
    char sock[64], reply[CTL_REPLY_MAX];
    int pipefd[2], status;
    ssize_t r;
    pid_t pid;
    cfg_t c;
    (void)state;
    reset(&c);
    snprintf(sock, sizeof(sock), "/tmp/rectcal-loop-ctl-%ld", (long)getpid());
    snprintf(c.control_socket, sizeof(c.control_socket), "%s", sock);
    g_fake.live = 1;
    c.oneshot = 0;
    unlink(sock);
    assert_int_equal(pipe(pipefd), 0);
    pid = fork();
    if (pid == 0) {
        /* The client: waits for the socket (the loop makes it once its
         * signal handlers are in), asks, and stops the loop whatever it
         * got. The waits are safety nets, for a machine that is slow. */
        char out[2 * CTL_REPLY_MAX];
        int rc1, rc2, i;
        struct timespec pause = {0, 10000000};
        for (i = 0; i < 6000 && access(sock, F_OK) != 0; i++)
            nanosleep(&pause, NULL);
        rc1 = ctl_request(sock, "status", reply, sizeof(reply), 30000);
        snprintf(out, sizeof(out), "%d %s\n", rc1, reply);
        rc2 = ctl_request(sock, "recalibrate", reply, sizeof(reply), 30000);
        snprintf(out + strlen(out), sizeof(out) - strlen(out), "%d %s\n", rc2, reply);
        rc1 = write(pipefd[1], out, strlen(out)) < 0;
        kill(getppid(), SIGTERM);
        _exit(rc1 ? 2 : 0);
    }
    close(pipefd[1]);
    assert_int_equal(run_loop(&c), EXIT_OK);
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_true(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    r = read(pipefd[0], reply, sizeof(reply) - 1);
    close(pipefd[0]);
    assert_true(r > 0);
    reply[r] = '\0';
    print_message("client saw:\n%s", reply);
    assert_non_null(strstr(reply, "0 ok state=collecting views=0/3"));
    assert_non_null(strstr(reply, "source=fake size=320x240"));
    assert_non_null(strstr(reply, "0 ok recalibrating"));
    expect_log("control socket");
    expect_log("recalibration requested on the control socket: collecting 3 views");
    assert_int_equal(access(sock, F_OK), -1); /* removed at exit */
}

static void every_capture_error_path_ends_where_it_should(void **state)
{
    cfg_t c;
    (void)state;
    /* start fails: closed and reopened */
    live_until_frame(&c, 5);
    g_fake.start_fails = 1;
    assert_int_equal(run_loop(&c), EXIT_INTERRUPTED);
    expect_log("cannot open fake /dev/video0: VIDIOC_STREAMON on /dev/fake: I/O error; "
               "retrying in 0.25 s");
    expect_log("fake opened /dev/fake");
    assert_int_equal(g_fake.opens, 2);
    assert_int_equal(g_fake.closes, 2);

    /* a driver breaking the protocol: the device is closed and reopened */
    live_until_frame(&c, 10);
    g_fake.eproto_at = 5;
    assert_int_equal(run_loop(&c), EXIT_INTERRUPTED);
    expect_log("lost: VIDIOC_DQBUF on /dev/fake: index 9 of 4 buffers; reopening in 0.25 s");
    assert_int_equal(g_fake.opens, 2);

    /* a requeue that finds the device gone */
    live_until_frame(&c, 10);
    g_fake.requeue_enodev_at = 6;
    assert_int_equal(run_loop(&c), EXIT_INTERRUPTED);
    expect_log("lost: the device went away; reopening in 0.25 s");
    assert_int_equal(g_fake.opens, 2);

    /* EIO on one dequeue, a frame too short for its geometry: carry on */
    live_until_frame(&c, 10);
    g_fake.eio_every = 4;
    g_fake.short_at = 3;
    assert_int_equal(run_loop(&c), EXIT_INTERRUPTED);
    expect_log("frame 3 skipped: Invalid argument (1 so far)");
    assert_int_equal(g_fake.opens, 1);
}

static void frames_no_session_can_take_end_the_run(void **state)
{
    cfg_t c;
    (void)state;
    reset(&c);
    g_fake.live = 1;
    g_fake.tiny = 1;
    assert_int_equal(run_loop(&c), EXIT_INTERNAL);
    expect_log("cannot set up the session for 4x4 frames: frame size 4x4 is too small");
}

static void a_malformed_notify_socket_is_an_internal_error(void **state)
{
    cfg_t c;
    (void)state;
    reset(&c);
    setenv("NOTIFY_SOCKET", "relative/path", 1);
    assert_int_equal(run_loop(&c), EXIT_INTERNAL);
    expect_log("NOTIFY_SOCKET or WATCHDOG_USEC is malformed");
    unsetenv("NOTIFY_SOCKET");
}

/* ---- with views: calibrating ------------------------------------------------ */

static int render_views(void **state)
{
    scene_t s;
    render_params_t rp;
    char err[256];
    static const double angles[N_VIEWS][3] = {{40, 0, 30}, {-50, 35, 0}, {120, -25, 25}};
    int i;
    (void)state;
    memset(&s, 0, sizeof(s));
    s.cam.fx = s.cam.fy = 300;
    s.cam.u0 = 161;
    s.cam.v0 = 118;
    s.width = FW;
    s.height = FH;
    s.dist.n = 2;
    s.dist.k[0] = 0.05; /* mild barrel, in the paper's correction model */
    s.ab = 6;
    s.bc = 8;
    s.n_views = N_VIEWS;
    for (i = 0; i < N_VIEWS; i++) {
        memcpy(s.angles_deg[i], angles[i], sizeof(angles[i]));
        s.T[i][2] = 20;
    }
    s.points_per_side = 50;
    s.seed = 7;
    s.inverse = RECTCAL_INVERSE_NEWTON;
    render_params_default(&rp);
    for (i = 0; i < N_VIEWS; i++)
        if (render_view(&g_views[i], &s, i, &rp, err, sizeof(err)) != RENDER_OK) {
            fprintf(stderr, "render view %d: %s\n", i, err);
            return -1;
        }
    return 0;
}

static int free_views(void **state)
{
    int i;
    (void)state;
    for (i = 0; i < N_VIEWS; i++)
        image_free(&g_views[i]);
    free(g_log);
    return 0;
}

static void temp_dir(char *buf, size_t size)
{
    assert_int_equal(tu_make_tmpdir(buf, size, "loop-out"), 0);
}

static void remove_tree(const char *dir)
{
    assert_int_equal(tu_remove_tree(dir), 0);
}

static void expect_calibration_files(const char *prefix)
{
    static const char *const ext[] = {".yaml", ".ros.yaml", ".json"};
    char path[256], *text;
    struct stat st;
    FILE *f;
    long len;
    int i;
    for (i = 0; i < 3; i++) {
        snprintf(path, sizeof(path), "%s%s", prefix, ext[i]);
        if (stat(path, &st) != 0)
            fail_msg("%s was not written", path);
        if ((st.st_mode & 0777) != 0644)
            fail_msg("%s has mode %03o, expected 0644", path, (unsigned)(st.st_mode & 0777));
    }
    snprintf(path, sizeof(path), "%s.json", prefix);
    f = fopen(path, "r");
    fseek(f, 0, SEEK_END);
    len = ftell(f);
    rewind(f);
    text = calloc(1, (size_t)len + 1);
    assert_int_equal(fread(text, 1, (size_t)len, f), (size_t)len);
    fclose(f);
    assert_non_null(strstr(text, "\"status\": \"ok\""));
    assert_non_null(strstr(text, "\"image\": [320, 240]") ? "" : strstr(text, "320"));
    assert_non_null(strstr(text, "\"capture\""));
    assert_non_null(strstr(text, "\"backend\": \"fake\""));
    free(text);
}

static void oneshot_calibrates_writes_the_files_and_exits_0(void **state)
{
    char dir[64], prefix[96];
    cfg_t c;
    (void)state;
    reset(&c);
    temp_dir(dir, sizeof(dir));
    snprintf(prefix, sizeof(prefix), "%s/camera", dir);
    snprintf(c.output, sizeof(c.output), "%s", prefix);
    g_fake.live = 0;
    g_fake.n_frames = 10 * N_VIEWS * (HOLD + GAP);
    g_fake.show_views = 1;
    c.timeout = 300; /* a safety net: the recording ends it */
    assert_int_equal(run_loop(&c), EXIT_OK);
    expect_log("view 1 of 3 accepted: tilt");
    expect_log("view 3 of 3 accepted: tilt");
    expect_log("calibrated: f ");
    expect_log("wrote ");
    expect_calibration_files(prefix);
    remove_tree(dir);
}

static void a_size_change_after_a_view_refuses_the_new_frames(void **state)
{
    cfg_t c;
    (void)state;
    live_until_frame(&c, 15);
    g_fake.show_views = 1;
    g_fake.enodev_at = 12; /* after view 1 (frame 3) */
    g_fake.width2 = 160;
    g_fake.height2 = 120;
    c.width = 320; /* asked for, and given until the reopen */
    c.height = 240;
    assert_int_equal(run_loop(&c), EXIT_INTERRUPTED);
    expect_log("view 1 of 3 accepted");
    expect_log("warning: asked for 320x240 frames; the source gives 160x120\n");
    expect_log("the source now delivers 160x120 frames, but this calibration is for 320x240: "
               "its frames will be refused");
    expect_log("warning: frame 1");
    /* a camera's advice: its size can be set again (a recording's is its files') */
    expect_log(" refused: 160x120, but this calibration is for 320x240 frames (restart "
               "rectcald, or set width and height, to calibrate another size)");
}

static void without_calibrate_on_start_it_waits_for_sighup(void **state)
{
    char dir[64];
    cfg_t c;
    const char *hup, *view;
    (void)state;
    reset(&c);
    temp_dir(dir, sizeof(dir));
    snprintf(c.output, sizeof(c.output), "%s/camera", dir);
    c.oneshot = 0;
    c.calibrate_on_start = 0;
    g_fake.live = 1;
    g_fake.show_views = 1;
    g_fake.sighup_at = 40;
    g_fake.sigterm_at = 200;
    assert_int_equal(run_loop(&c), EXIT_OK);
    hup = strstr(g_log, "SIGHUP: collecting 3 views");
    view = strstr(g_log, "view 1 of 3 accepted");
    assert_non_null(hup);
    assert_non_null(view);
    assert_true(view > hup); /* nothing was judged before */
    expect_calibration_files(c.output);
    remove_tree(dir);
}

static void continuous_mode_starts_over_after_a_failed_calibration(void **state)
{
    cfg_t c;
    (void)state;
    reset(&c);
    c.oneshot = 0;
    c.max_views = 3;
    c.target_sigma_f = 1e-9;
    g_fake.live = 1;
    g_fake.show_views = 1;
    g_fake.sigterm_at = 120;
    assert_int_equal(run_loop(&c), EXIT_OK);
    expect_log("warning: calibration failed: the views cannot pin the calibration down");
    expect_log("; starting over");
}

/* The stats line's median, p95 and max, in that order, from the log. */
static void expect_ordered_stats(const char *prefix)
{
    const char *at = strstr(g_log, prefix);
    double median, p95, max = 0;
    int n;
    if (!at)
        fail_msg("the log lacks \"%s\"", prefix);
    n = sscanf(at + strlen(prefix), "median %lf ms, p95 %lf ms, max %lf ms", &median, &p95, &max);
    if (n < 2)
        fail_msg("cannot read the figures after \"%s\"", prefix);
    print_message("%s median %.2f, p95 %.2f, max %.2f (%d read)\n", prefix, median, p95, max, n);
    assert_true(median <= p95);
    if (n == 3)
        assert_true(p95 <= max);
}

static void a_fast_camera_is_drained_and_the_stats_say_so(void **state)
{
    cfg_t c;
    (void)state;
    live_until_frame(&c, 100);
    g_fake.unpaced = 1;
    c.stats = 1;
    assert_int_equal(run_loop(&c), EXIT_INTERRUPTED);
    expect_log("stats: ");
    expect_log(" judged, ");
    expect_log("stats: per judged frame (gray view, detection, gating, solves): median ");
    expect_log("stats: the same in CPU time: median ");
    expect_log("stats: CPU per dequeued frame ");
    expect_ordered_stats("stats: per judged frame (gray view, detection, gating, solves): ");
    expect_ordered_stats("stats: the same in CPU time: ");
    assert_null(strstr(g_log, " 0 superseded")); /* older frames were dropped unjudged */
    assert_int_equal(g_fake.requeues, g_fake.frames);
}

/* Two judged frames of different cost (rendered views: the detector and the
 * solver run): the p95 is the slower one, never below the median. */
static void the_stats_order_median_p95_and_max_however_few_frames(void **state)
{
    cfg_t c;
    (void)state;
    live_until_frame(&c, 2);
    g_fake.show_views = 1;
    c.stats = 1;
    assert_int_equal(run_loop(&c), EXIT_INTERRUPTED);
    expect_log("stats: 2 frames dequeued, 2 judged");
    expect_ordered_stats("stats: per judged frame (gray view, detection, gating, solves): ");
    expect_ordered_stats("stats: the same in CPU time: ");
}

static void oneshot_exits_6_when_the_files_cannot_be_written(void **state)
{
    char dir[64], prefix[128];
    cfg_t c;
    (void)state;
    reset(&c);
    temp_dir(dir, sizeof(dir));
    snprintf(prefix, sizeof(prefix), "%s/missing/camera", dir);
    snprintf(c.output, sizeof(c.output), "%s", prefix);
    g_fake.live = 0;
    g_fake.n_frames = 10 * N_VIEWS * (HOLD + GAP);
    g_fake.show_views = 1;
    c.timeout = 300; /* a safety net: the recording ends it */
    assert_int_equal(run_loop(&c), EXIT_OUTPUT);
    /* (main refuses a missing directory at start, cfg_check_paths; this is
     * one that is gone by the time the files are written) and says what to
     * do, as the tool does */
    expect_log("/missing/camera.yaml: create the temporary file: No such file or directory; "
               "none of the three files was replaced (the previous ones are kept); create the "
               "directory first, or check the path");
    remove_tree(dir);
}

static void oneshot_fails_with_4_when_max_views_do_not_meet_the_target(void **state)
{
    cfg_t c;
    (void)state;
    reset(&c);
    g_fake.live = 0;
    g_fake.n_frames = 10 * N_VIEWS * (HOLD + GAP);
    g_fake.show_views = 1;
    c.timeout = 300; /* a safety net: the recording ends it */
    c.max_views = 3;
    c.target_sigma_f = 1e-9; /* far below what 3 noisy views give */
    assert_int_equal(run_loop(&c), EXIT_NO_SOLUTION);
    expect_log("with 3 views (max_views)");
    expect_log("calibration failed: the views cannot pin the calibration down");
}

static void continuous_mode_outlives_a_write_failure_and_recalibrates_on_sighup(void **state)
{
    char dir[64], fixed[96], prefix[128];
    cfg_t c;
    (void)state;
    reset(&c);
    temp_dir(dir, sizeof(dir));
    snprintf(fixed, sizeof(fixed), "%s/later", dir);
    snprintf(prefix, sizeof(prefix), "%s/camera", fixed);
    snprintf(c.output, sizeof(c.output), "%s", prefix);
    c.oneshot = 0;
    g_fake.live = 1;
    g_fake.show_views = 1;
    /* the first calibration needs one pass (33 frames), its write fails;
     * at frame 80 the directory appears and SIGHUP asks again; the second
     * pass writes; SIGTERM at frame 400 */
    g_fake.fix_dir_at = 80;
    g_fake.fix_dir = fixed;
    g_fake.sigterm_at = 400;
    assert_int_equal(run_loop(&c), EXIT_OK);
    expect_log("create the temporary file: No such file or directory; none of the three files "
               "was replaced (the previous ones are kept); create the directory first, or check "
               "the path; still running");
    expect_log("SIGHUP: collecting 3 views");
    expect_log("wrote ");
    expect_log("stopping on SIGTERM");
    expect_calibration_files(prefix);
    remove_tree(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(oneshot_gives_up_at_its_timeout_saying_why),
        cmocka_unit_test(a_device_that_never_opens_times_out_naming_the_error),
        cmocka_unit_test(a_path_that_is_no_video_device_fails_at_once_with_status_7),
        cmocka_unit_test(an_unplugged_device_is_reopened),
        cmocka_unit_test(failed_reopens_wait_longer_each_time_up_to_the_limit),
        cmocka_unit_test(eagain_eintr_and_flagged_frames_keep_the_loop_going),
        cmocka_unit_test(a_recording_that_ends_early_fails_oneshot_with_status_7),
        cmocka_unit_test(sigterm_stops_oneshot_with_status_8_and_continuous_with_0),
        cmocka_unit_test(a_size_change_before_any_view_starts_over),
        cmocka_unit_test(systemd_hears_ready_watchdog_and_stopping),
        cmocka_unit_test(a_service_manager_that_does_not_read_cannot_stop_the_loop),
        cmocka_unit_test(the_control_socket_answers_while_the_loop_runs),
        cmocka_unit_test(every_capture_error_path_ends_where_it_should),
        cmocka_unit_test(frames_no_session_can_take_end_the_run),
        cmocka_unit_test(a_malformed_notify_socket_is_an_internal_error),
        cmocka_unit_test(oneshot_calibrates_writes_the_files_and_exits_0),
        cmocka_unit_test(oneshot_fails_with_4_when_max_views_do_not_meet_the_target),
        cmocka_unit_test(oneshot_exits_6_when_the_files_cannot_be_written),
        cmocka_unit_test(a_size_change_after_a_view_refuses_the_new_frames),
        cmocka_unit_test(without_calibrate_on_start_it_waits_for_sighup),
        cmocka_unit_test(continuous_mode_starts_over_after_a_failed_calibration),
        cmocka_unit_test(a_fast_camera_is_drained_and_the_stats_say_so),
        cmocka_unit_test(the_stats_order_median_p95_and_max_however_few_frames),
        cmocka_unit_test(continuous_mode_outlives_a_write_failure_and_recalibrates_on_sighup),
    };
    return cmocka_run_group_tests(tests, render_views, free_views);
}
