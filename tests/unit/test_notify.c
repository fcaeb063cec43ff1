/*
 * test_notify.c: sd_notify without libsystemd, against test listeners on
 * a path socket and an abstract one: READY, STATUS, STOPPING and WATCHDOG
 * arrive as the datagrams systemd expects; the watchdog interval is read
 * and ignored when meant for another process; no $NOTIFY_SOCKET means
 * silent success; a malformed one is refused; a listener that does not
 * read cannot make a send wait (the daemon's loop would stop in it).
 */
#include "testutil.h"

#include <errno.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include "notify.h"

/* A datagram listener like systemd's: bound at name ('@' for abstract). */
static int listener(const char *name)
{
    struct sockaddr_un a;
    socklen_t len;
    int fd = socket(AF_UNIX, SOCK_DGRAM, 0);
    assert_true(fd >= 0);
    memset(&a, 0, sizeof(a));
    a.sun_family = AF_UNIX;
    memcpy(a.sun_path, name, strlen(name));
    if (name[0] == '@')
        a.sun_path[0] = '\0';
    len = (socklen_t)(offsetof(struct sockaddr_un, sun_path) + strlen(name));
    assert_int_equal(bind(fd, (struct sockaddr *)&a, len), 0);
    return fd;
}

static void expect_datagram(int fd, const char *want)
{
    char buf[600];
    ssize_t r = recv(fd, buf, sizeof(buf) - 1, MSG_DONTWAIT);
    if (r < 0) {
        fail_msg("no datagram (expected \"%s\"): %s", want, strerror(errno));
        return;
    }
    buf[r] = '\0';
    if (strcmp(buf, want) != 0)
        fail_msg("got \"%s\", expected \"%s\"", buf, want);
}

static void clear_env(void)
{
    unsetenv("NOTIFY_SOCKET");
    unsetenv("WATCHDOG_USEC");
    unsetenv("WATCHDOG_PID");
}

static void sends_the_protocol_to_a_path_socket(void **state)
{
    char path[64];
    notify_t n;
    int fd;
    (void)state;
    clear_env();
    snprintf(path, sizeof(path), "/tmp/rectcal-notify-%ld", (long)getpid());
    unlink(path);
    fd = listener(path);
    setenv("NOTIFY_SOCKET", path, 1);
    assert_int_equal(notify_init(&n), 0);
    assert_true(notify_enabled(&n));
    assert_int_equal(notify_ready(&n, "collecting views"), 0);
    expect_datagram(fd, "READY=1\nSTATUS=collecting views");
    assert_int_equal(notify_status(&n, "view %d of %d\naccepted", 2, 3), 0);
    expect_datagram(fd, "STATUS=view 2 of 3 accepted"); /* one line: a newline would inject a key */
    assert_int_equal(notify_watchdog(&n), 0);
    expect_datagram(fd, "WATCHDOG=1");
    assert_int_equal(notify_stopping(&n), 0);
    expect_datagram(fd, "STOPPING=1");
    notify_fini(&n);
    close(fd);
    unlink(path);
}

static void sends_to_an_abstract_socket(void **state)
{
    char name[64];
    notify_t n;
    int fd;
    (void)state;
    clear_env();
    snprintf(name, sizeof(name), "@rectcal-notify-test-%ld", (long)getpid());
    fd = listener(name);
    setenv("NOTIFY_SOCKET", name, 1);
    assert_int_equal(notify_init(&n), 0);
    assert_int_equal(notify_ready(&n, NULL), 0);
    expect_datagram(fd, "READY=1\nSTATUS=ready");
    notify_fini(&n);
    close(fd);
}

static void without_a_service_manager_every_send_is_a_quiet_no_op(void **state)
{
    notify_t n;
    (void)state;
    clear_env();
    assert_int_equal(notify_init(&n), 0);
    assert_false(notify_enabled(&n));
    assert_int_equal(notify_ready(&n, "x"), 0);
    assert_int_equal(notify_status(&n, "y"), 0);
    assert_int_equal(notify_watchdog_usec(&n), 0);
    notify_fini(&n);
}

static void a_gone_listener_is_reported(void **state)
{
    notify_t n;
    int rc;
    (void)state;
    clear_env();
    setenv("NOTIFY_SOCKET", "/tmp/rectcal-no-such-notify-socket", 1);
    assert_int_equal(notify_init(&n), 0);
    rc = notify_ready(&n, "x");
    if (rc != -ENOENT && rc != -ECONNREFUSED)
        fail_msg("got %d (%s), expected -ENOENT or -ECONNREFUSED", rc, strerror(-rc));
    notify_fini(&n);
}

static void on_alarm(int signo)
{
    static const char msg[] = "notify_send blocked on a listener that does not read\n";
    (void)signo;
    if (write(2, msg, sizeof(msg) - 1) < 0) {
    }
    _exit(1);
}

/* A Unix datagram socket queues net.unix.max_dgram_qlen datagrams (10 by
 * default); past that a blocking sendto waits for the reader, for ever if
 * it never reads, and retrying on EINTR made even SIGTERM powerless. The
 * sends must come back at once with -EAGAIN instead. The alarm turns the
 * old behaviour (a hang) into a failure. */
static void a_listener_that_does_not_read_cannot_make_a_send_wait(void **state)
{
    char path[64];
    notify_t n;
    int fd, i, rc = 0;
    (void)state;
    clear_env();
    snprintf(path, sizeof(path), "/tmp/rectcal-notify-full-%ld", (long)getpid());
    unlink(path);
    fd = listener(path);
    setenv("NOTIFY_SOCKET", path, 1);
    assert_int_equal(notify_init(&n), 0);
    signal(SIGALRM, on_alarm);
    alarm(60);
    for (i = 0; i < 100000 && (rc = notify_watchdog(&n)) == 0; i++)
        ;
    alarm(0);
    signal(SIGALRM, SIG_DFL);
    print_message("the listener's queue was full after %d datagrams\n", i);
    assert_int_equal(rc, -EAGAIN);
    assert_true(i >= 1);
    expect_datagram(fd, "WATCHDOG=1"); /* the ones queued are intact */
    assert_int_equal(notify_watchdog(&n), 0); /* and there is room again */
    notify_fini(&n);
    close(fd);
    unlink(path);
}

static void malformed_variables_are_refused(void **state)
{
    static const char *bad_socket[] = {"run/notify", "x", NULL};
    char long_name[200];
    notify_t n;
    int i;
    (void)state;
    for (i = 0; bad_socket[i]; i++) {
        clear_env();
        setenv("NOTIFY_SOCKET", bad_socket[i], 1);
        assert_int_equal(notify_init(&n), -EINVAL);
    }
    memset(long_name, 'a', sizeof(long_name) - 1);
    long_name[0] = '/';
    long_name[sizeof(long_name) - 1] = '\0';
    clear_env();
    setenv("NOTIFY_SOCKET", long_name, 1);
    assert_int_equal(notify_init(&n), -EINVAL); /* longer than sun_path */
    clear_env();
    setenv("WATCHDOG_USEC", "30s", 1);
    assert_int_equal(notify_init(&n), -EINVAL);
    clear_env();
}

static void the_watchdog_interval_is_ours_only_for_our_pid(void **state)
{
    char pid[32];
    notify_t n;
    (void)state;
    clear_env();
    setenv("WATCHDOG_USEC", "30000000", 1);
    assert_int_equal(notify_init(&n), 0);
    assert_int_equal(notify_watchdog_usec(&n), 30000000);
    snprintf(pid, sizeof(pid), "%ld", (long)getpid());
    setenv("WATCHDOG_PID", pid, 1);
    assert_int_equal(notify_init(&n), 0);
    assert_int_equal(notify_watchdog_usec(&n), 30000000);
    snprintf(pid, sizeof(pid), "%ld", (long)getpid() + 1);
    setenv("WATCHDOG_PID", pid, 1);
    assert_int_equal(notify_init(&n), 0);
    assert_int_equal(notify_watchdog_usec(&n), 0);
    clear_env();
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(sends_the_protocol_to_a_path_socket),
        cmocka_unit_test(sends_to_an_abstract_socket),
        cmocka_unit_test(without_a_service_manager_every_send_is_a_quiet_no_op),
        cmocka_unit_test(a_gone_listener_is_reported),
        cmocka_unit_test(a_listener_that_does_not_read_cannot_make_a_send_wait),
        cmocka_unit_test(malformed_variables_are_refused),
        cmocka_unit_test(the_watchdog_interval_is_ours_only_for_our_pid),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
