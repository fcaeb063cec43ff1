/*
 * ctl.c: the control socket and its line protocol (see ctl.h).
 */
#include "ctl.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

static int set_flags(int fd)
{
    int fl = fcntl(fd, F_GETFL);
    if (fl < 0 || fcntl(fd, F_SETFL, fl | O_NONBLOCK) < 0 || fcntl(fd, F_SETFD, FD_CLOEXEC) < 0)
        return -errno;
    return 0;
}

static int fill_addr(struct sockaddr_un *a, const char *path)
{
    size_t len = strlen(path);
    memset(a, 0, sizeof(*a));
    a->sun_family = AF_UNIX;
    if (len == 0 || len >= sizeof(a->sun_path))
        return -ENAMETOOLONG;
    memcpy(a->sun_path, path, len + 1);
    return 0;
}

void ctl_none(ctl_t *c)
{
    int i;
    memset(c, 0, sizeof(*c));
    c->listen_fd = -1;
    for (i = 0; i < CTL_MAX_CLIENTS; i++)
        c->clients[i].fd = -1;
}

/* 1 when a process accepts connections on the socket at path. */
static int socket_alive(const struct sockaddr_un *a)
{
    int fd = socket(AF_UNIX, SOCK_STREAM, 0), alive;
    if (fd < 0)
        return 0;
    alive = connect(fd, (const struct sockaddr *)a, sizeof(*a)) == 0;
    close(fd);
    return alive;
}

int ctl_open(ctl_t *c, const char *path)
{
    struct sockaddr_un a;
    struct stat st;
    mode_t old_mask;
    int fd, rc;

    ctl_none(c);
    rc = fill_addr(&a, path);
    if (rc)
        return rc;
    if (lstat(path, &st) == 0) {
        if (!S_ISSOCK(st.st_mode))
            return -EEXIST;
        if (socket_alive(&a))
            return -EADDRINUSE;
        if (unlink(path) != 0) /* stale: left by a daemon that died */
            return -errno;
    }
    fd = socket(AF_UNIX, SOCK_STREAM, 0);
    if (fd < 0)
        return -errno;
    /* The umask makes the socket 0600 from the moment it exists (no window
     * in which another user could connect); the chmod states it. */
    old_mask = umask(0177);
    rc = bind(fd, (const struct sockaddr *)&a, sizeof(a)) == 0 ? 0 : -errno;
    umask(old_mask);
    if (rc)
        goto close_fd;
    if (chmod(path, 0600) != 0 || listen(fd, CTL_MAX_CLIENTS) != 0) {
        rc = -errno;
        goto unlink_path;
    }
    rc = set_flags(fd);
    if (rc)
        goto unlink_path;
    c->listen_fd = fd;
    memcpy(c->path, a.sun_path, sizeof(c->path));
    return 0;

unlink_path:
    unlink(path);
close_fd:
    close(fd);
    return rc;
}

static void drop_client(ctl_client_t *cl)
{
    if (cl->fd >= 0)
        close(cl->fd);
    cl->fd = -1;
    cl->len = 0;
}

void ctl_close(ctl_t *c)
{
    int i;
    for (i = 0; i < CTL_MAX_CLIENTS; i++)
        drop_client(&c->clients[i]);
    if (c->listen_fd >= 0) {
        close(c->listen_fd);
        unlink(c->path);
    }
    c->listen_fd = -1;
}

int ctl_pollfds(const ctl_t *c, struct pollfd *fds, int max)
{
    int i, n = 0;
    if (c->listen_fd < 0 || max < 1)
        return 0;
    fds[n].fd = c->listen_fd;
    fds[n].events = POLLIN;
    fds[n++].revents = 0;
    for (i = 0; i < CTL_MAX_CLIENTS && n < max; i++)
        if (c->clients[i].fd >= 0) {
            fds[n].fd = c->clients[i].fd;
            fds[n].events = POLLIN;
            fds[n++].revents = 0;
        }
    return n;
}

/* Replies are short and the socket buffer is large: a client that does not
 * read its replies is dropped rather than waited for. */
static void append(char *line, size_t *k, size_t room, const char *s)
{
    size_t n = strlen(s);
    if (n > room - *k)
        n = room - *k;
    memcpy(line + *k, s, n);
    *k += n;
}

/* "head text\n", cut to the buffer (the line break kept): built by hand,
 * so that nothing in it can fail. */
static int send_line(int fd, const char *head, const char *text)
{
    char line[CTL_REPLY_MAX + 16];
    size_t k = 0, room = sizeof(line) - 1; /* the last byte for the line break */
    ssize_t w;
    append(line, &k, room, head);
    if (*text) {
        append(line, &k, room, " ");
        append(line, &k, room, text);
    }
    line[k++] = '\n';
    do
        w = send(fd, line, k, MSG_NOSIGNAL);
    while (w < 0 && errno == EINTR);
    return w >= 0 && (size_t)w == k ? 0 : -EIO;
}

static void answer(ctl_client_t *cl, char *cmd, ctl_handler_fn fn, void *ctx)
{
    char reply[CTL_REPLY_MAX];
    char *e = cmd + strlen(cmd);
    int rc;
    while (*cmd == ' ' || *cmd == '\t')
        cmd++;
    while (e > cmd && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r'))
        *--e = '\0';
    if (!*cmd)
        return;
    reply[0] = '\0';
    rc = fn(cmd, reply, sizeof(reply), ctx);
    if (send_line(cl->fd, rc == 0 ? "ok" : "error", reply) != 0)
        drop_client(cl);
}

static void read_client(ctl_client_t *cl, ctl_handler_fn fn, void *ctx)
{
    ssize_t r;
    char *nl;
    do
        r = recv(cl->fd, cl->buf + cl->len, sizeof(cl->buf) - 1 - cl->len, 0);
    while (r < 0 && errno == EINTR);
    if (r < 0 && (errno == EAGAIN || errno == EWOULDBLOCK))
        return;
    if (r <= 0) {
        drop_client(cl);
        return;
    }
    cl->len += (size_t)r;
    cl->buf[cl->len] = '\0';
    if (memchr(cl->buf, '\0', cl->len)) {
        send_line(cl->fd, "error", "NUL byte in the command");
        drop_client(cl);
        return;
    }
    while (cl->fd >= 0 && (nl = strchr(cl->buf, '\n')) != NULL) {
        size_t used = (size_t)(nl - cl->buf) + 1;
        *nl = '\0';
        answer(cl, cl->buf, fn, ctx);
        if (cl->fd < 0)
            return;
        memmove(cl->buf, cl->buf + used, cl->len - used + 1);
        cl->len -= used;
    }
    if (cl->len >= sizeof(cl->buf) - 1) {
        send_line(cl->fd, "error", "command line too long");
        drop_client(cl);
    }
}

static void accept_clients(ctl_t *c)
{
    for (;;) {
        int fd = accept(c->listen_fd, NULL, NULL), i;
        if (fd < 0)
            return; /* EAGAIN: no more; other errors: the peer went away first */
        if (set_flags(fd) != 0) {
            close(fd);
            continue;
        }
        for (i = 0; i < CTL_MAX_CLIENTS && c->clients[i].fd >= 0; i++)
            ;
        if (i == CTL_MAX_CLIENTS) {
            send_line(fd, "error", "busy: too many control connections");
            close(fd);
            continue;
        }
        c->clients[i].fd = fd;
        c->clients[i].len = 0;
    }
}

void ctl_dispatch(ctl_t *c, const struct pollfd *fds, int n, ctl_handler_fn fn, void *ctx)
{
    int i, j;
    if (c->listen_fd < 0)
        return;
    /* Clients first, so a slot a client frees can take a new one. */
    for (i = 1; i < n; i++) {
        if (!fds[i].revents)
            continue;
        for (j = 0; j < CTL_MAX_CLIENTS; j++)
            if (c->clients[j].fd == fds[i].fd) {
                read_client(&c->clients[j], fn, ctx);
                break;
            }
    }
    if (n > 0 && fds[0].fd == c->listen_fd && (fds[0].revents & POLLIN))
        accept_clients(c);
}

static long ms_left(const struct timespec *deadline)
{
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    return (long)(deadline->tv_sec - now.tv_sec) * 1000 +
           (deadline->tv_nsec - now.tv_nsec) / 1000000;
}

int ctl_request(const char *path, const char *command, char *reply, size_t reply_size,
                int timeout_ms)
{
    struct sockaddr_un a;
    struct timespec deadline;
    char line[CTL_LINE_MAX + 1];
    size_t got = 0;
    int fd, rc, k;

    if (reply_size == 0)
        return -EINVAL;
    reply[0] = '\0';
    rc = fill_addr(&a, path);
    if (rc)
        return rc;
    k = snprintf(line, sizeof(line), "%s\n", command);
    if (k < 0 || (size_t)k >= CTL_LINE_MAX || strchr(command, '\n'))
        return -EINVAL;
    fd = socket(AF_UNIX, SOCK_STREAM, 0);
    if (fd < 0)
        return -errno;
    {
        /* connect and send on a Unix socket block on a full backlog: bound them too. */
        struct timeval tv;
        tv.tv_sec = timeout_ms / 1000;
        tv.tv_usec = (timeout_ms % 1000) * 1000;
        (void)setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof(tv));
    }
    if (connect(fd, (const struct sockaddr *)&a, sizeof(a)) != 0 ||
        send(fd, line, (size_t)k, MSG_NOSIGNAL) != k) {
        rc = -errno;
        goto close_fd;
    }
    clock_gettime(CLOCK_MONOTONIC, &deadline);
    deadline.tv_sec += timeout_ms / 1000;
    deadline.tv_nsec += (long)(timeout_ms % 1000) * 1000000;
    if (deadline.tv_nsec >= 1000000000)
        deadline.tv_sec++, deadline.tv_nsec -= 1000000000;
    for (;;) {
        struct pollfd p = {fd, POLLIN, 0};
        long left = ms_left(&deadline);
        ssize_t r;
        char *nl;
        if (left <= 0) {
            rc = -ETIMEDOUT;
            break;
        }
        if (poll(&p, 1, (int)left) < 0) {
            if (errno == EINTR)
                continue;
            rc = -errno;
            break;
        }
        if (!p.revents)
            continue;
        r = recv(fd, reply + got, reply_size - 1 - got, 0);
        if (r < 0 && errno == EINTR)
            continue;
        if (r <= 0) {
            rc = r < 0 ? -errno : -ECONNRESET;
            break;
        }
        got += (size_t)r;
        reply[got] = '\0';
        nl = strchr(reply, '\n');
        if (nl || got == reply_size - 1) {
            if (nl)
                *nl = '\0';
            rc = strncmp(reply, "ok", 2) == 0 ? 0 : 1;
            break;
        }
    }
close_fd:
    close(fd);
    return rc;
}
