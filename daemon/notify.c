/*
 * notify.c: sd_notify(3) without libsystemd (see notify.h).
 */
#include "notify.h"

#include <errno.h>
#include <fcntl.h>
#include <stddef.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

/* A strict unsigned decimal (WATCHDOG_USEC, WATCHDOG_PID): 0 or -EINVAL.
 * At least one digit: the first character is checked like every other,
 * so an empty string is refused there. */
static int parse_u64(const char *s, uint64_t *out)
{
    uint64_t v = 0;
    do {
        if (*s < '0' || *s > '9' || v > (UINT64_MAX - 9) / 10)
            return -EINVAL;
        v = v * 10 + (uint64_t)(*s - '0');
    } while (*++s);
    *out = v;
    return 0;
}

int notify_init(notify_t *n)
{
    const char *sock = getenv("NOTIFY_SOCKET");
    const char *wd = getenv("WATCHDOG_USEC");
    const char *wd_pid = getenv("WATCHDOG_PID");
    size_t len;
    uint64_t v;

    memset(n, 0, sizeof(*n));
    n->fd = -1;
    if (wd && *wd) {
        if (parse_u64(wd, &v) != 0)
            return -EINVAL;
        n->watchdog_us = v;
        /* The watchdog is meant for the process systemd started; a child
         * or a process started by hand with the variable inherited skips it. */
        if (wd_pid && *wd_pid) {
            if (parse_u64(wd_pid, &v) != 0)
                return -EINVAL;
            if (v != (uint64_t)getpid())
                n->watchdog_us = 0;
        }
    }
    if (!sock || !*sock)
        return 0;
    len = strlen(sock);
    if ((sock[0] != '/' && sock[0] != '@') || len >= sizeof(n->path))
        return -EINVAL;
    memcpy(n->path, sock, len);
    if (sock[0] == '@')
        n->path[0] = '\0'; /* abstract namespace: the name is the bytes after the NUL */
    n->path_len = (unsigned)len;
    n->fd = socket(AF_UNIX, SOCK_DGRAM, 0);
    if (n->fd < 0)
        return -errno;
    (void)fcntl(n->fd, F_SETFD, FD_CLOEXEC);
    return 0;
}

void notify_fini(notify_t *n)
{
    if (n->fd >= 0)
        close(n->fd);
    n->fd = -1;
}

int notify_enabled(const notify_t *n) { return n->fd >= 0; }

uint64_t notify_watchdog_usec(const notify_t *n) { return n->watchdog_us; }

int notify_send(notify_t *n, const char *text)
{
    struct sockaddr_un addr;
    socklen_t alen;
    ssize_t r;
    size_t len = strlen(text);

    if (n->fd < 0)
        return 0;
    memset(&addr, 0, sizeof(addr));
    addr.sun_family = AF_UNIX;
    memcpy(addr.sun_path, n->path, n->path_len);
    alen = (socklen_t)(offsetof(struct sockaddr_un, sun_path) + n->path_len);
    /* Never blocks: a service manager whose queue is full (a Unix datagram
     * socket holds net.unix.max_dgram_qlen, 10 by default) would otherwise
     * stop the loop in sendto, where no timer and no SIGTERM reach it (an
     * EINTR was retried). The notification is dropped (-EAGAIN); the next
     * watchdog ping or status goes out when there is room again. */
    do
        r = sendto(n->fd, text, len, MSG_NOSIGNAL | MSG_DONTWAIT, (const struct sockaddr *)&addr,
                   alen);
    while (r < 0 && errno == EINTR);
    if (r < 0)
        return -errno;
    return (size_t)r == len ? 0 : -EMSGSIZE;
}

int notify_ready(notify_t *n, const char *status)
{
    char buf[1536];
    snprintf(buf, sizeof(buf), "READY=1\nSTATUS=%s", status ? status : "ready");
    return notify_send(n, buf);
}

int notify_stopping(notify_t *n) { return notify_send(n, "STOPPING=1"); }

int notify_watchdog(notify_t *n) { return notify_send(n, "WATCHDOG=1"); }

int notify_status(notify_t *n, const char *fmt, ...)
{
    char buf[1536];
    va_list ap;
    int k;
    if (n->fd < 0)
        return 0;
    k = snprintf(buf, sizeof(buf), "STATUS=");
    va_start(ap, fmt);
    vsnprintf(buf + k, sizeof(buf) - (size_t)k, fmt, ap);
    va_end(ap);
    /* STATUS is one line: a newline would start another assignment. */
    for (char *p = buf; *p; p++)
        if (*p == '\n')
            *p = ' ';
    return notify_send(n, buf);
}
