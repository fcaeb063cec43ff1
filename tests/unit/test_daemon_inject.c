/*
 * test_daemon_inject.c: the daemon's error paths behind calls that no file
 * system, descriptor limit or input makes fail on demand, each failed on
 * purpose and checked for its named outcome: the negative errno, the log
 * line that says what failed, the exit status, nothing left behind (no
 * socket file, no descriptor, no signal handler, no calibration file).
 *
 *   control socket  ctl_open: each of the three fcntl calls on the new
 *                   socket, chmod, listen: the socket file is removed;
 *                   unlinking a stale socket: it is left as it was
 *   signal pipe     sig_init: each of the six fcntl calls on the pipe: no
 *                   descriptor and no handler stays behind
 *   session         ses_create: the detector's or the solver's init
 *                   refusing the workspace its own size query gave
 *   event loop      loop_run: poll failing (not EINTR), the signal pipe,
 *                   the control socket, the session failing: EXIT_INTERNAL
 *                   and the reason in the log, no calibration written
 *
 * How: the link wraps them (Makefile, TEST_WRAP_test_daemon_inject:
 * -Wl,--wrap=fcntl and so on), so every call the daemon's objects and this
 * program make goes to __wrap_f below, which calls the real function
 * (__real_f) unless a failure is armed: then exactly the k-th call from
 * arming fails, with the errno chosen, and the later ones go through.
 * Shared libraries (libc itself, cmocka) are not relinked: their own calls
 * are never touched.
 */
#include "testutil.h"
#include "daemon_testutil.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdarg.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include "config.h"
#include "ctl.h"
#include "dlog.h"
#include "image.h"
#include "loop.h"
#include "session.h"
#include "sig.h"
#include "tool_exit.h"

/* ---- the wrapped calls ------------------------------------------------------------ */

typedef enum { W_FCNTL, W_UNLINK, W_CHMOD, W_LISTEN, W_POLL, W_DETECTOR_INIT, W_CALIB_INIT,
               W_COUNT } wrapped_t;

static const char *const g_name[W_COUNT] = {"fcntl", "unlink", "chmod", "listen", "poll",
                                            "rectcal_detector_init", "rectcal_calib_init"};

static struct {
    int armed;
    long countdown; /* calls to let through before the failing one */
    int err;
    int injected;
} g_w[W_COUNT];

/* The k-th call of w from now (0: the next) fails with errno err. */
static void fail_at(wrapped_t w, long k, int err)
{
    g_w[w].armed = 1;
    g_w[w].countdown = k;
    g_w[w].err = err;
    g_w[w].injected = 0;
}

/* Nothing armed for w any more; returns whether the failure happened. */
static int disarm(wrapped_t w)
{
    g_w[w].armed = 0;
    return g_w[w].injected;
}

static int fail_now(wrapped_t w)
{
    if (!g_w[w].armed || g_w[w].countdown-- > 0)
        return 0;
    g_w[w].armed = 0;
    g_w[w].injected = 1;
    errno = g_w[w].err;
    return 1;
}

int __real_fcntl(int fd, int cmd, ...);
int __real_unlink(const char *path);
int __real_chmod(const char *path, mode_t mode);
int __real_listen(int fd, int backlog);
int __real_poll(struct pollfd *fds, nfds_t n, int timeout_ms);
/* What the daemon calls instead when built with _FORTIFY_SOURCE (glibc's
 * poll on an array of known size) or with 64-bit offsets on a 32-bit
 * target (fcntl64): failed alike, so the test does not depend on CFLAGS. */
int __real___poll_chk(struct pollfd *fds, nfds_t n, int timeout_ms, size_t fds_len);
int __real_fcntl64(int fd, int cmd, ...);
rectcal_detector_t *__real_rectcal_detector_init(void *mem, size_t size, int max_width,
                                                  int max_height);
rectcal_calib_t *__real_rectcal_calib_init(void *mem, size_t size, int max_views,
                                           int max_points_per_side);

/* The commands the daemon and this program use take no argument (F_GETFD,
 * F_GETFL) or an int (F_SETFD, F_SETFL). */
static int fcntl_through(int (*real)(int, int, ...), int fd, int cmd, va_list ap)
{
    if (fail_now(W_FCNTL))
        return -1;
    if (cmd == F_GETFD || cmd == F_GETFL)
        return real(fd, cmd);
    return real(fd, cmd, va_arg(ap, int));
}

int __wrap_fcntl(int fd, int cmd, ...)
{
    va_list ap;
    int r;
    va_start(ap, cmd);
    r = fcntl_through(__real_fcntl, fd, cmd, ap);
    va_end(ap);
    return r;
}

int __wrap_fcntl64(int fd, int cmd, ...)
{
    va_list ap;
    int r;
    va_start(ap, cmd);
    r = fcntl_through(__real_fcntl64, fd, cmd, ap);
    va_end(ap);
    return r;
}

int __wrap_unlink(const char *path)
{
    return fail_now(W_UNLINK) ? -1 : __real_unlink(path);
}

int __wrap_chmod(const char *path, mode_t mode)
{
    return fail_now(W_CHMOD) ? -1 : __real_chmod(path, mode);
}

int __wrap_listen(int fd, int backlog)
{
    return fail_now(W_LISTEN) ? -1 : __real_listen(fd, backlog);
}

int __wrap_poll(struct pollfd *fds, nfds_t n, int timeout_ms)
{
    return fail_now(W_POLL) ? -1 : __real_poll(fds, n, timeout_ms);
}

int __wrap___poll_chk(struct pollfd *fds, nfds_t n, int timeout_ms, size_t fds_len)
{
    return fail_now(W_POLL) ? -1 : __real___poll_chk(fds, n, timeout_ms, fds_len);
}

rectcal_detector_t *__wrap_rectcal_detector_init(void *mem, size_t size, int max_width,
                                                  int max_height)
{
    return fail_now(W_DETECTOR_INIT) ? NULL
                                     : __real_rectcal_detector_init(mem, size, max_width, max_height);
}

rectcal_calib_t *__wrap_rectcal_calib_init(void *mem, size_t size, int max_views,
                                           int max_points_per_side)
{
    return fail_now(W_CALIB_INIT) ? NULL
                                  : __real_rectcal_calib_init(mem, size, max_views,
                                                              max_points_per_side);
}

/* ---- helpers --------------------------------------------------------------------- */

static char g_dir[64];

static int make_dir(void **state)
{
    (void)state;
    /* no sd_notify socket: its own fcntl would come before the signal pipe's */
    unsetenv("NOTIFY_SOCKET");
    unsetenv("WATCHDOG_USEC");
    unsetenv("WATCHDOG_PID");
    return tu_make_tmpdir(g_dir, sizeof(g_dir), "inject");
}

static int remove_dir(void **state)
{
    (void)state;
    return tu_remove_tree(g_dir);
}

/* Descriptors open in this process (the ones below 1024). */
static int open_fds(void)
{
    int fd, n = 0;
    for (fd = 0; fd < 1024; fd++)
        if (__real_fcntl(fd, F_GETFD) >= 0)
            n++;
    return n;
}

static int exists(const char *path)
{
    struct stat st;
    return lstat(path, &st) == 0;
}

static int is_socket(const char *path)
{
    struct stat st;
    return lstat(path, &st) == 0 && S_ISSOCK(st.st_mode);
}

/* A socket file nobody listens on: what a daemon that died leaves. */
static void make_stale_socket(const char *path)
{
    struct sockaddr_un a;
    int fd = socket(AF_UNIX, SOCK_STREAM, 0);
    assert_true(fd >= 0);
    memset(&a, 0, sizeof(a));
    a.sun_family = AF_UNIX;
    assert_true(strlen(path) < sizeof(a.sun_path));
    memcpy(a.sun_path, path, strlen(path) + 1);
    assert_int_equal(bind(fd, (const struct sockaddr *)&a, sizeof(a)), 0);
    close(fd);
    assert_true(is_socket(path));
}

/* ---- the control socket ----------------------------------------------------------- */

static void ctl_open_fails(wrapped_t w, long k, int err, const char *path)
{
    ctl_t c;
    int fds = open_fds(), rc;
    fail_at(w, k, err);
    rc = ctl_open(&c, path);
    assert_true(disarm(w));
    printf("ctl_open, %s call %ld fails: %d (%s)\n", g_name[w], k, rc, strerror(-rc));
    assert_int_equal(rc, -err);
    assert_int_equal(c.listen_fd, -1);
    assert_int_equal(open_fds(), fds);
    ctl_close(&c);
}

static void control_socket_failures_leave_no_socket(void **state)
{
    char path[128];
    ctl_t c;
    long k;
    (void)state;
    snprintf(path, sizeof(path), "%s/control", g_dir);
    /* fcntl on the new socket: F_GETFL, F_SETFL, F_SETFD */
    for (k = 0; k < 3; k++) {
        ctl_open_fails(W_FCNTL, k, EINVAL, path);
        assert_false(exists(path));
    }
    ctl_open_fails(W_CHMOD, 0, EPERM, path);
    assert_false(exists(path));
    ctl_open_fails(W_LISTEN, 0, EOPNOTSUPP, path);
    assert_false(exists(path));
    /* a stale socket that cannot be removed: left as it was */
    make_stale_socket(path);
    ctl_open_fails(W_UNLINK, 0, EACCES, path);
    assert_true(is_socket(path));
    /* and nothing failing: the stale socket is replaced, then removed at close */
    assert_int_equal(ctl_open(&c, path), 0);
    assert_true(is_socket(path));
    ctl_close(&c);
    assert_false(exists(path));
}

/* ---- the signal pipe ----------------------------------------------------------------- */

static void signal_pipe_failures_undo_everything(void **state)
{
    struct sigaction before, now;
    long k;
    int fd, fds, rc;
    (void)state;
    assert_int_equal(sigaction(SIGTERM, NULL, &before), 0);
    /* F_GETFL, F_SETFL, F_SETFD on each end of the pipe */
    for (k = 0; k < 6; k++) {
        fds = open_fds();
        fd = -2;
        fail_at(W_FCNTL, k, EINVAL);
        rc = sig_init(&fd);
        assert_true(disarm(W_FCNTL));
        printf("sig_init, fcntl call %ld fails: %d (%s)\n", k, rc, strerror(-rc));
        assert_int_equal(rc, -EINVAL);
        assert_int_equal(fd, -2); /* not set */
        assert_int_equal(open_fds(), fds);
        assert_int_equal(sigaction(SIGTERM, NULL, &now), 0);
        assert_true(now.sa_handler == before.sa_handler);
    }
    /* nothing failing: it works after all of them */
    assert_int_equal(sig_init(&fd), 0);
    assert_true(fd >= 0);
    assert_int_equal(sigaction(SIGTERM, NULL, &now), 0);
    assert_true(now.sa_handler != before.sa_handler);
    sig_fini();
    assert_int_equal(sigaction(SIGTERM, NULL, &now), 0);
    assert_true(now.sa_handler == before.sa_handler);
}

/* ---- the session ------------------------------------------------------------------------ */

static void session_names_a_refused_workspace(void **state)
{
    static const wrapped_t which[] = {W_DETECTOR_INIT, W_CALIB_INIT};
    cfg_t c;
    ses_params_t p;
    ses_t *s;
    char err[256];
    int i;
    (void)state;
    cfg_defaults(&c);
    ses_params_from_cfg(&p, &c);
    for (i = 0; i < 2; i++) {
        err[0] = '\0';
        fail_at(which[i], 0, 0);
        s = ses_create(&p, 640, 480, err, sizeof(err));
        assert_true(disarm(which[i]));
        printf("ses_create, %s init refuses: %s \"%s\"\n", i ? "the solver's" : "the detector's",
               s ? "a session" : "NULL", err);
        assert_null(s); /* and nothing leaked: valgrind, LeakSanitizer */
        assert_string_equal(err, "the detector or the solver refused its workspace");
    }
    s = ses_create(&p, 640, 480, err, sizeof(err));
    assert_non_null(s);
    ses_destroy(s);
}

/* ---- the event loop ------------------------------------------------------------------- */

static char g_log[160];

static void put_pgm(const char *name, int w, int h)
{
    tu_put_flat_pgm(g_dir, name, w, h);
}

/* loop_run on the 2-frame recording with w's k-th call failing; its log in g_log. */
static int loop_with(const cfg_t *c, wrapped_t w, long k, int err)
{
    FILE *log;
    int code;
    snprintf(g_log, sizeof(g_log), "%s/loop.log", g_dir);
    log = fopen(g_log, "w");
    assert_non_null(log);
    dlog_init(log, DLOG_DEBUG);
    fail_at(w, k, err);
    code = loop_run(c, &cap_replay_ops);
    assert_true(disarm(w));
    dlog_init(stderr, DLOG_INFO);
    fclose(log);
    printf("loop_run, %s call %ld fails: exit %d\n", g_name[w], k, code);
    return code;
}

/* Whether the captured log has a line with text. */
static int log_has(const char *text)
{
    return tu_file_has(g_log, text);
}

static void event_loop_failures_stop_it_with_the_reason(void **state)
{
    static cfg_t c;
    char err[512], sub[128], out[160], ctl[160], want[320], file[200];
    (void)state;
    snprintf(sub, sizeof(sub), "%s/rec", g_dir);
    assert_int_equal(mkdir(sub, 0755), 0);
    put_pgm("rec/000.pgm", 64, 48);
    put_pgm("rec/001.pgm", 64, 48);
    snprintf(out, sizeof(out), "%s/out/camera", g_dir);
    snprintf(ctl, sizeof(ctl), "%s/ctl", g_dir);
    snprintf(file, sizeof(file), "%s.json", out);
    cfg_defaults(&c);
    assert_int_equal(cfg_set(&c, "source", "replay", "test", 0, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&c, "replay", sub, "test", 0, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&c, "output", out, "test", 0, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&c, "oneshot", "yes", "test", 0, err, sizeof(err)), 0);
    /* a safety net: every run below ends at its first poll or before */
    assert_int_equal(cfg_set(&c, "timeout", "60", "test", 0, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&c, "control_socket", ctl, "test", 0, err, sizeof(err)), 0);
    assert_int_equal(cfg_check(&c, err, sizeof(err)), 0);

    /* poll failing, not with EINTR: the loop cannot wait for anything */
    assert_int_equal(loop_with(&c, W_POLL, 0, ENOMEM), EXIT_INTERNAL);
    assert_true(log_has("rectcald: error: poll: Cannot allocate memory"));
    assert_false(exists(ctl));
    assert_false(exists(file));

    /* the signal pipe */
    assert_int_equal(loop_with(&c, W_FCNTL, 0, EINVAL), EXIT_INTERNAL);
    assert_true(log_has("rectcald: error: cannot set up signal handling: Invalid argument"));
    assert_false(exists(ctl));

    /* the control socket: listen, then a stale socket that cannot be removed */
    assert_int_equal(loop_with(&c, W_LISTEN, 0, EOPNOTSUPP), EXIT_INTERNAL);
    snprintf(want, sizeof(want), "rectcald: error: cannot create the control socket %s: %s", ctl,
             strerror(EOPNOTSUPP));
    assert_true(log_has(want));
    assert_false(exists(ctl));
    make_stale_socket(ctl);
    assert_int_equal(loop_with(&c, W_UNLINK, 0, EACCES), EXIT_INTERNAL);
    snprintf(want, sizeof(want), "rectcald: error: cannot create the control socket %s: %s", ctl,
             strerror(EACCES));
    assert_true(log_has(want));
    assert_true(is_socket(ctl));
    assert_int_equal(unlink(ctl), 0);

    /* the session for the recording's frames */
    assert_int_equal(loop_with(&c, W_DETECTOR_INIT, 0, 0), EXIT_INTERNAL);
    assert_true(log_has("rectcald: error: cannot set up the session for 64x48 frames: the "
                        "detector or the solver refused its workspace"));
    assert_false(exists(ctl));
    assert_false(exists(file));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(control_socket_failures_leave_no_socket),
        cmocka_unit_test(signal_pipe_failures_undo_everything),
        cmocka_unit_test(session_names_a_refused_workspace),
        cmocka_unit_test(event_loop_failures_stop_it_with_the_reason),
    };
    return cmocka_run_group_tests(tests, make_dir, remove_dir);
}
