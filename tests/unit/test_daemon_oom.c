/*
 * test_daemon_oom.c: the daemon's allocation failures (make coverage listed
 * them as error paths no test reached), each made to happen and checked for
 * its named outcome: a NULL or a negative errno with "out of memory" in the
 * message, nothing leaked (valgrind, make check-valgrind), no crash.
 *
 *   session      ses_create: each of its four allocations fails in turn
 *                (the session, the detector's and the solver's workspace,
 *                the views' points), then it succeeds
 *   capture      the first allocation of opening a V4L2 device, a
 *                recording, a libcamera camera: -ENOMEM, "out of memory"
 *   event loop   loop_run's own state: EXIT_INTERNAL; with an MJPEG camera
 *                (a fake cap_ops_t: one frame, then the end), each
 *                allocation in turn up to the decode buffer's: EXIT_INTERNAL,
 *                the buffer's named in the log
 *
 * How: this program's own malloc, calloc and realloc (the daemon's code is
 * linked statically into it, so it calls them) forward to glibc's
 * __libc_malloc, __libc_calloc and __libc_realloc and fail exactly one
 * call, the one numbered oom_fail_at() chose, counted from then on; every
 * other call, and every call when nothing is armed, goes through. free is
 * glibc's own (the same allocator). Under AddressSanitizer (make check
 * SANITIZE=1), whose allocator these definitions would bypass, the test
 * skips (exit 77).
 */
#include "testutil.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "capture.h"
#include "config.h"
#include "dlog.h"
#include "image.h"
#include "libcamera_shim.h"
#include "loop.h"
#include "session.h"
#include "tool_exit.h"

#if defined(__SANITIZE_ADDRESS__)
#define OOM_INJECT 0
#else
#define OOM_INJECT 1
#endif

#if OOM_INJECT
extern void *__libc_malloc(size_t n);
extern void *__libc_calloc(size_t n, size_t size);
extern void *__libc_realloc(void *p, size_t n);

/* volatile: a compiler takes malloc for a builtin that reads no global of
 * ours, and would drop a store to these just before one */
static volatile long oom_countdown = -1; /* calls to let through before the failing one; -1: none */
static volatile int oom_injected; /* failures injected since oom_fail_at() */

static int oom_now(void)
{
    if (oom_countdown < 0)
        return 0;
    if (oom_countdown-- > 0)
        return 0;
    oom_injected++;
    errno = ENOMEM;
    return 1;
}

void *malloc(size_t n)
{
    return oom_now() ? NULL : __libc_malloc(n);
}

void *calloc(size_t n, size_t size)
{
    return oom_now() ? NULL : __libc_calloc(n, size);
}

void *realloc(void *p, size_t n)
{
    return oom_now() ? NULL : __libc_realloc(p, n);
}

/* The k-th allocation from now (0: the next) fails; the others succeed. */
static void oom_fail_at(long k)
{
    oom_injected = 0;
    oom_countdown = k;
}

/* Nothing armed any more; returns whether the failure was injected. */
static int oom_disarm(void)
{
    oom_countdown = -1;
    return oom_injected;
}

/* ---- the session ------------------------------------------------------------------- */

static void session_allocation_failures_are_named(void **state)
{
    cfg_t cfg;
    ses_params_t p;
    char err[256];
    long k;
    int failed = 0;
    (void)state;
    cfg_defaults(&cfg);
    ses_params_from_cfg(&p, &cfg);
    for (k = 0; k < 16; k++) {
        ses_t *s;
        int injected;
        err[0] = '\0';
        oom_fail_at(k);
        s = ses_create(&p, 640, 480, err, sizeof(err));
        injected = oom_disarm();
        if (!injected) { /* past the last allocation: it succeeds */
            assert_non_null(s);
            ses_destroy(s);
            break;
        }
        printf("ses_create, allocation %ld fails: %s \"%s\"\n", k, s ? "a session" : "NULL", err);
        assert_null(s);
        assert_non_null(strstr(err, "out of memory"));
        failed++;
    }
    /* the session itself, then the detector's, the solver's and the points'
     * memory (the three together name their sizes) */
    printf("ses_create: %d allocations, each failure named\n", failed);
    assert_int_equal(failed, 4);
    oom_fail_at(0);
    assert_null(ses_create(&p, 640, 480, err, sizeof(err)));
    oom_disarm();
    assert_string_equal(err, "out of memory");
    oom_fail_at(1);
    assert_null(ses_create(&p, 640, 480, err, sizeof(err)));
    oom_disarm();
    assert_non_null(strstr(err, "out of memory ("));
    assert_non_null(strstr(err, "bytes for the detector"));
}

/* ---- the capture backends --------------------------------------------------------------- */

static void open_fails(const cap_ops_t *ops, const char *what, const char *path)
{
    cap_info_t info;
    cap_config_t cfg;
    cap_device_t *dev = NULL;
    int rc;
    memset(&cfg, 0, sizeof(cfg));
    cfg.path = path;
    cfg.format = -1;
    oom_fail_at(0);
    rc = ops->open(&dev, &info, &cfg);
    assert_int_equal(oom_disarm(), 1);
    printf("%s open, first allocation fails: %d \"%s\"\n", what, rc, info.error);
    assert_int_equal(rc, -ENOMEM);
    assert_null(dev);
    assert_string_equal(info.error, "out of memory");
}

static void capture_open_allocation_failures_are_enomem(void **state)
{
    (void)state;
    /* names that exist nowhere: should the failure not be injected, no
     * real device or directory is touched; the libcamera adapter
     * allocates before it looks for the shim, with or without it */
    open_fails(&cap_v4l2_ops, "v4l2", "/dev/rectcal-test-no-such-video");
    open_fails(&cap_replay_ops, "replay", "/rectcal-test-no-such-directory");
    open_fails(&cap_libcamera_adapter_ops, "libcamera", NULL);
}

/* ---- the event loop ------------------------------------------------------------------- */

static void event_loop_without_memory_exits_internal(void **state)
{
    cfg_t cfg;
    int code;
    char err[256];
    (void)state;
    cfg_defaults(&cfg);
    /* should the failure not be injected: a recording that is not there,
     * given up after a second */
    assert_int_equal(cfg_set(&cfg, "source", "replay", "test", 1, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&cfg, "replay", "/rectcal-test-no-such-directory", "test", 2, err,
                             sizeof(err)), 0);
    assert_int_equal(cfg_set(&cfg, "oneshot", "yes", "test", 3, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&cfg, "timeout", "1", "test", 4, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&cfg, "control_socket", "none", "test", 5, err, sizeof(err)), 0);
    dlog_init(stdout, DLOG_INFO);
    oom_fail_at(0);
    code = loop_run(&cfg, &cap_replay_ops);
    assert_int_equal(oom_disarm(), 1);
    printf("loop_run, first allocation fails: exit %d\n", code);
    assert_int_equal(code, EXIT_INTERNAL);
}

/* ---- the event loop with an MJPEG source --------------------------------------------- */

/* A camera that sends one 64x48 MJPEG frame, then ends (-ENODATA, as a
 * recording does): the loop needs a decode buffer for it. */
#define MJ_W 64
#define MJ_H 48

static struct {
    uint8_t *jpeg;
    size_t bytes;
    int served;
} g_mj;

static int mj_open(cap_device_t **dev, cap_info_t *info, const cap_config_t *cfg)
{
    (void)cfg;
    memset(info, 0, sizeof(*info));
    info->width = MJ_W;
    info->height = MJ_H;
    info->format = CAP_FMT_MJPEG;
    info->buffers = 1;
    snprintf(info->path, sizeof(info->path), "an MJPEG camera");
    g_mj.served = 0;
    *dev = (cap_device_t *)&g_mj;
    return 0;
}

static int mj_start(cap_device_t *dev) { return dev ? 0 : -EINVAL; }
static int mj_pollfd(cap_device_t *dev) { (void)dev; return -1; }
static int mj_wait(cap_device_t *dev, int timeout_ms) { (void)dev, (void)timeout_ms; return 0; }

static int mj_dequeue(cap_device_t *dev, cap_frame_t *f)
{
    (void)dev;
    if (g_mj.served)
        return -ENODATA;
    memset(f, 0, sizeof(*f));
    f->data = g_mj.jpeg;
    f->bytes = g_mj.bytes;
    f->width = MJ_W;
    f->height = MJ_H;
    f->format = CAP_FMT_MJPEG;
    g_mj.served = 1;
    return 0;
}

static int mj_requeue(cap_device_t *dev, const cap_frame_t *f) { (void)dev, (void)f; return 0; }
static int mj_stop(cap_device_t *dev) { (void)dev; return 0; }
static void mj_close(cap_device_t *dev) { (void)dev; }
static const char *mj_error(const cap_device_t *dev) { (void)dev; return ""; }

static const cap_ops_t mj_ops = {"mjpeg", mj_open, mj_start, mj_pollfd, mj_wait,
                                 mj_dequeue, mj_requeue, mj_stop, mj_close, mj_error};

static char g_log[128];

/* loop_run over the MJPEG camera with allocation k failing (-1: none);
 * its log in g_log; returns the exit status, *injected whether k failed. */
static int mjpeg_run(const cfg_t *cfg, long k, int *injected)
{
    FILE *log = fopen(g_log, "w");
    int code;
    assert_non_null(log);
    fputs("run\n", log); /* the stream's buffer is allocated before the count starts */
    dlog_init(log, DLOG_INFO);
    if (k >= 0)
        oom_fail_at(k);
    code = loop_run(cfg, &mj_ops);
    *injected = oom_disarm();
    dlog_init(stdout, DLOG_INFO);
    fclose(log);
    return code;
}

/* Whether the captured log has a line with text. */
static int log_has(const char *text)
{
    return tu_file_has(g_log, text);
}

static void mjpeg_decode_buffer_allocation_failure_exits_internal(void **state)
{
    char dir[64], err[256];
    image_t img;
    cfg_t cfg;
    long k;
    int code, injected, found = 0, x, y;
    (void)state;
    assert_int_equal(tu_make_tmpdir(dir, sizeof(dir), "oom"), 0);
    snprintf(g_log, sizeof(g_log), "%s/loop.log", dir);
    assert_int_equal(image_alloc(&img, MJ_W, MJ_H, 1), IMAGE_OK);
    for (y = 0; y < MJ_H; y++)
        for (x = 0; x < MJ_W; x++)
            img.data[(size_t)y * img.stride + (size_t)x] = (uint8_t)(x * 4);
    assert_int_equal(image_encode(&g_mj.jpeg, &g_mj.bytes, IMAGE_FORMAT_JPEG, &img, 90, err,
                                  sizeof(err)), IMAGE_OK);
    image_free(&img);
    cfg_defaults(&cfg);
    assert_int_equal(cfg_set(&cfg, "oneshot", "yes", "test", 1, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&cfg, "timeout", "60", "test", 2, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&cfg, "control_socket", "none", "test", 3, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&cfg, "stats", "yes", "test", 4, err, sizeof(err)), 0);

    /* nothing fails: the frame is decoded and judged, then the camera ends */
    code = mjpeg_run(&cfg, -1, &injected);
    printf("MJPEG camera, no failure: exit %d\n", code);
    assert_int_equal(code, EXIT_SOURCE);
    assert_true(log_has("1 frames dequeued, 1 judged"));
    assert_true(log_has("0 corrupt, 0 unreadable"));

    /* each allocation in turn, up to the decode buffer's: each before it
     * (the loop's state, the session's) stops the run too */
    for (k = 0; k < 32 && !found; k++) {
        code = mjpeg_run(&cfg, k, &injected);
        printf("MJPEG camera, allocation %ld fails: exit %d\n", k, code);
        assert_true(injected);
        assert_int_equal(code, EXIT_INTERNAL);
        found = log_has("out of memory for decoding 64x48 MJPEG frames");
    }
    assert_true(found);
    free(g_mj.jpeg);
    assert_int_equal(tu_remove_tree(dir), 0);
}
#endif /* OOM_INJECT */

int main(void)
{
#if OOM_INJECT
    void *volatile probe;
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(session_allocation_failures_are_named),
        cmocka_unit_test(capture_open_allocation_failures_are_enomem),
        cmocka_unit_test(event_loop_without_memory_exits_internal),
        cmocka_unit_test(mjpeg_decode_buffer_allocation_failure_exits_internal),
    };
    /* Does this program's malloc take effect? valgrind replaces it with its
     * own (make check-valgrind): then nothing can be injected, and the
     * test says so and passes; anywhere else that is a failure. */
    oom_fail_at(0);
    probe = malloc(16);
    oom_disarm();
    if (probe) {
        free(probe);
        if (getenv("RECTCAL_UNDER_VALGRIND")) {
            printf("under valgrind its allocator replaces this program's: no failure can be "
                   "injected, nothing checked\n");
            return 0;
        }
        printf("FAIL: an injected allocation failure did not happen (another allocator "
               "replaces this program's malloc)\n");
        return 1;
    }
    return cmocka_run_group_tests(tests, NULL, NULL);
#else
    printf("skip: allocation failures are injected only without AddressSanitizer\n");
    return 77;
#endif
}
