/*
 * test_ctl.c: the control socket: created owner-only (0600); a stale
 * socket from a dead daemon is replaced but a live one is not; commands
 * are answered line by line however the bytes arrive; overlong lines, NUL
 * bytes and too many clients get an error; the client side (rectcald
 * --send) reads the reply and times out on a silent server.
 */
#include "testutil.h"

#include <errno.h>
#include <poll.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include "ctl.h"

static char g_path[96];

static int setup(void **state)
{
    (void)state;
    snprintf(g_path, sizeof(g_path), "/tmp/rectcal-ctl-%ld.sock", (long)getpid());
    unlink(g_path);
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    unlink(g_path);
    return 0;
}

/* The handler the daemon would install: counts recalibrations. */
static int handler(const char *cmd, char *reply, size_t size, void *ctx)
{
    int *recalibrations = ctx;
    if (strcmp(cmd, "status") == 0) {
        snprintf(reply, size, "state=collecting views=1/3");
        return 0;
    }
    if (strcmp(cmd, "recalibrate") == 0) {
        ++*recalibrations;
        snprintf(reply, size, "recalibrating");
        return 0;
    }
    snprintf(reply, size, "unknown command '%s'", cmd);
    return -1;
}

static int client(void)
{
    struct sockaddr_un a;
    int fd = socket(AF_UNIX, SOCK_STREAM, 0);
    memset(&a, 0, sizeof(a));
    a.sun_family = AF_UNIX;
    strcpy(a.sun_path, g_path);
    assert_int_equal(connect(fd, (struct sockaddr *)&a, sizeof(a)), 0);
    return fd;
}

/* One round of the daemon's loop: poll briefly and dispatch. */
static void serve(ctl_t *c, int *ctx)
{
    struct pollfd fds[1 + CTL_MAX_CLIENTS];
    int n = ctl_pollfds(c, fds, 1 + CTL_MAX_CLIENTS);
    if (poll(fds, (nfds_t)n, 50) > 0)
        ctl_dispatch(c, fds, n, handler, ctx);
}

/* Reads what has arrived within a few rounds of serving. */
static void read_reply(ctl_t *c, int *ctx, int fd, char *buf, size_t size, const char *want)
{
    size_t got = 0;
    int round;
    buf[0] = '\0';
    for (round = 0; round < 20 && strlen(buf) < strlen(want); round++) {
        ssize_t r;
        serve(c, ctx);
        r = recv(fd, buf + got, size - 1 - got, MSG_DONTWAIT);
        if (r == 0)
            break;
        if (r > 0) {
            got += (size_t)r;
            buf[got] = '\0';
        }
    }
    if (strcmp(buf, want) != 0)
        fail_msg("got \"%s\", expected \"%s\"", buf, want);
}

static void the_socket_is_owner_only(void **state)
{
    struct stat st;
    ctl_t c;
    (void)state;
    assert_int_equal(ctl_open(&c, g_path), 0);
    assert_int_equal(lstat(g_path, &st), 0);
    assert_true(S_ISSOCK(st.st_mode));
    if ((st.st_mode & 0777) != 0600)
        fail_msg("mode %03o, expected 0600", (unsigned)(st.st_mode & 0777));
    ctl_close(&c);
    assert_int_equal(lstat(g_path, &st), -1); /* removed on close */
}

static void commands_are_answered_line_by_line(void **state)
{
    char buf[512];
    int recal = 0, fd;
    ctl_t c;
    (void)state;
    assert_int_equal(ctl_open(&c, g_path), 0);
    fd = client();
    assert_int_equal(send(fd, "status\n", 7, 0), 7);
    read_reply(&c, &recal, fd, buf, sizeof(buf), "ok state=collecting views=1/3\n");
    /* two commands in one write, the second split across writes, CRLF, blanks */
    assert_int_equal(send(fd, "recalibrate\r\n  stat", 19, 0), 19);
    serve(&c, &recal);
    assert_int_equal(send(fd, "us  \nbogus\n\n", 12, 0), 12);
    read_reply(&c, &recal, fd, buf, sizeof(buf),
               "ok recalibrating\nok state=collecting views=1/3\nerror unknown command 'bogus'\n");
    assert_int_equal(recal, 1);
    close(fd);
    ctl_close(&c);
}

static void bad_input_gets_an_error_and_the_door(void **state)
{
    char buf[512], big[CTL_LINE_MAX + 10];
    int recal = 0, fd;
    ctl_t c;
    (void)state;
    assert_int_equal(ctl_open(&c, g_path), 0);
    fd = client();
    memset(big, 'x', sizeof(big));
    assert_int_equal(send(fd, big, sizeof(big), 0), (ssize_t)sizeof(big));
    read_reply(&c, &recal, fd, buf, sizeof(buf), "error command line too long\n");
    /* closed: end of file, or a reset since the rest of the line was never read */
    assert_true(recv(fd, buf, sizeof(buf), 0) <= 0);
    close(fd);

    fd = client();
    assert_int_equal(send(fd, "sta\0tus\n", 8, 0), 8);
    read_reply(&c, &recal, fd, buf, sizeof(buf), "error NUL byte in the command\n");
    close(fd);
    ctl_close(&c);
}

static void too_many_clients_are_told_busy(void **state)
{
    char buf[512];
    int fds[CTL_MAX_CLIENTS + 1], recal = 0, i;
    ctl_t c;
    (void)state;
    assert_int_equal(ctl_open(&c, g_path), 0);
    for (i = 0; i <= CTL_MAX_CLIENTS; i++) {
        fds[i] = client();
        serve(&c, &recal);
    }
    read_reply(&c, &recal, fds[CTL_MAX_CLIENTS], buf, sizeof(buf),
               "error busy: too many control connections\n");
    /* the others still work */
    assert_int_equal(send(fds[0], "status\n", 7, 0), 7);
    read_reply(&c, &recal, fds[0], buf, sizeof(buf), "ok state=collecting views=1/3\n");
    for (i = 0; i <= CTL_MAX_CLIENTS; i++)
        close(fds[i]);
    ctl_close(&c);
}

static void a_stale_socket_is_replaced_but_a_live_one_is_not(void **state)
{
    struct sockaddr_un a;
    ctl_t c1, c2;
    int fd;
    (void)state;
    /* a daemon that died without removing its socket */
    fd = socket(AF_UNIX, SOCK_STREAM, 0);
    memset(&a, 0, sizeof(a));
    a.sun_family = AF_UNIX;
    strcpy(a.sun_path, g_path);
    assert_int_equal(bind(fd, (struct sockaddr *)&a, sizeof(a)), 0);
    close(fd);
    assert_int_equal(ctl_open(&c1, g_path), 0);
    assert_int_equal(ctl_open(&c2, g_path), -EADDRINUSE);
    ctl_close(&c1);
}

static void paths_that_are_not_sockets_are_left_alone(void **state)
{
    char longp[200];
    FILE *f;
    ctl_t c;
    (void)state;
    f = fopen(g_path, "w");
    fputs("precious\n", f);
    fclose(f);
    assert_int_equal(ctl_open(&c, g_path), -EEXIST);
    assert_int_equal(access(g_path, F_OK), 0);
    unlink(g_path);
    memset(longp, 'a', sizeof(longp) - 1);
    longp[0] = '/';
    longp[sizeof(longp) - 1] = '\0';
    assert_int_equal(ctl_open(&c, longp), -ENAMETOOLONG);
    assert_int_equal(ctl_open(&c, "/nonexistent-dir/ctl.sock"), -ENOENT);
}

static void the_client_reads_one_reply_and_times_out_on_silence(void **state)
{
    char reply[CTL_REPLY_MAX];
    int recal = 0, status, i;
    pid_t pid;
    ctl_t c;
    (void)state;
    assert_int_equal(ctl_open(&c, g_path), 0);
    pid = fork();
    if (pid == 0) {
        int rc = ctl_request(g_path, "recalibrate", reply, sizeof(reply), 60000);
        _exit(rc == 0 && strcmp(reply, "ok recalibrating") == 0 ? 0 : 1);
    }
    /* served until the request came (the bounds are safety nets: a
     * loaded machine, or valgrind, may take seconds to run the child) */
    for (i = 0; i < 1200 && recal == 0; i++)
        serve(&c, &recal);
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_true(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    assert_int_equal(recal, 1);
    /* a server that never answers */
    assert_int_equal(ctl_request(g_path, "status", reply, sizeof(reply), 200), -ETIMEDOUT);
    ctl_close(&c);
    assert_int_equal(ctl_request(g_path, "status", reply, sizeof(reply), 200), -ENOENT);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(the_socket_is_owner_only, setup, teardown),
        cmocka_unit_test_setup_teardown(commands_are_answered_line_by_line, setup, teardown),
        cmocka_unit_test_setup_teardown(bad_input_gets_an_error_and_the_door, setup, teardown),
        cmocka_unit_test_setup_teardown(too_many_clients_are_told_busy, setup, teardown),
        cmocka_unit_test_setup_teardown(a_stale_socket_is_replaced_but_a_live_one_is_not, setup,
                                        teardown),
        cmocka_unit_test_setup_teardown(paths_that_are_not_sockets_are_left_alone, setup,
                                        teardown),
        cmocka_unit_test_setup_teardown(the_client_reads_one_reply_and_times_out_on_silence,
                                        setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
