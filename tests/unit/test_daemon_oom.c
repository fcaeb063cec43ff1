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
 *   event loop   loop_run's own state: EXIT_INTERNAL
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
    const cap_ops_t *lc = cap_libcamera_ops();
    (void)state;
    /* names that exist nowhere: should the failure not be injected, no
     * real device or directory is touched */
    open_fails(&cap_v4l2_ops, "v4l2", "/dev/rectcal-test-no-such-video");
    open_fails(&cap_replay_ops, "replay", "/rectcal-test-no-such-directory");
    if (lc)
        open_fails(lc, "libcamera", NULL);
    else
        printf("built without libcamera: its open is not checked\n");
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
#endif /* OOM_INJECT */

int main(void)
{
#if OOM_INJECT
    void *volatile probe;
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(session_allocation_failures_are_named),
        cmocka_unit_test(capture_open_allocation_failures_are_enomem),
        cmocka_unit_test(event_loop_without_memory_exits_internal),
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
