/*
 * sig.c: flag-only signal handlers and the self-pipe (see sig.h).
 */
#include "sig.h"

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <string.h>
#include <unistd.h>

static volatile sig_atomic_t g_stop, g_hup;
static volatile sig_atomic_t g_stop_signo;
static int g_pipe[2] = {-1, -1};
static struct sigaction g_old_term, g_old_int, g_old_hup, g_old_pipe;

static void on_signal(int signo)
{
    int saved = errno;
    char c = 0;
    if (signo == SIGHUP) {
        g_hup = 1;
    } else {
        g_stop = 1;
        g_stop_signo = signo;
    }
    /* A full pipe already wakes poll: the byte may be dropped. */
    if (g_pipe[1] >= 0 && write(g_pipe[1], &c, 1) < 0) {
    }
    errno = saved;
}

static int nonblock_cloexec(int fd)
{
    int fl = fcntl(fd, F_GETFL);
    if (fl < 0 || fcntl(fd, F_SETFL, fl | O_NONBLOCK) < 0 || fcntl(fd, F_SETFD, FD_CLOEXEC) < 0)
        return -errno;
    return 0;
}

int sig_init(int *fd)
{
    struct sigaction sa;
    int rc;
    if (pipe(g_pipe) != 0)
        return -errno;
    if ((rc = nonblock_cloexec(g_pipe[0])) != 0 || (rc = nonblock_cloexec(g_pipe[1])) != 0) {
        sig_fini();
        return rc;
    }
    g_stop = g_hup = g_stop_signo = 0;
    memset(&sa, 0, sizeof(sa));
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0; /* no SA_RESTART: blocking calls return EINTR */
    sigaction(SIGTERM, &sa, &g_old_term);
    sigaction(SIGINT, &sa, &g_old_int);
    sigaction(SIGHUP, &sa, &g_old_hup);
    sa.sa_handler = SIG_IGN;
    sigaction(SIGPIPE, &sa, &g_old_pipe);
    *fd = g_pipe[0];
    return 0;
}

void sig_fini(void)
{
    int i;
    if (g_pipe[0] >= 0) {
        sigaction(SIGTERM, &g_old_term, NULL);
        sigaction(SIGINT, &g_old_int, NULL);
        sigaction(SIGHUP, &g_old_hup, NULL);
        sigaction(SIGPIPE, &g_old_pipe, NULL);
    }
    for (i = 0; i < 2; i++) {
        if (g_pipe[i] >= 0)
            close(g_pipe[i]);
        g_pipe[i] = -1;
    }
}

unsigned sig_take(void)
{
    char buf[64];
    unsigned flags = 0;
    while (g_pipe[0] >= 0 && read(g_pipe[0], buf, sizeof(buf)) > 0)
        ;
    if (g_stop)
        flags |= SIG_STOP;
    if (g_hup) {
        flags |= SIG_RECALIBRATE;
        g_hup = 0;
    }
    return flags;
}

int sig_stop_signal(void) { return g_stop_signo; }
