/*
 * ctl.h: the control socket: a Unix stream socket, mode 0600 (only the
 * daemon's user may connect), with a line protocol. A client sends one
 * command per line; the daemon answers each with exactly one line that
 * starts with "ok" or "error":
 *
 *   status        ok state=collecting views=1/3 frames=240 ...
 *   recalibrate   ok recalibrating
 *   help          ok commands: status recalibrate help
 *
 * Module prefix: ctl_. One thread; the event loop polls the descriptors
 * ctl_pollfds() gives and calls ctl_dispatch() with what poll returned.
 * Functions return 0 or a negative errno; the caller logs.
 */
#ifndef RECTCALD_CTL_H
#define RECTCALD_CTL_H

#include <poll.h>
#include <stddef.h>

#define CTL_MAX_CLIENTS 4
#define CTL_LINE_MAX 256 /* longest command line, newline included */
#define CTL_REPLY_MAX 1536 /* a status reply, the library's advice included */

typedef struct {
    int fd; /* -1: free slot */
    char buf[CTL_LINE_MAX];
    size_t len;
} ctl_client_t;

typedef struct {
    int listen_fd; /* -1: no socket */
    char path[108];
    ctl_client_t clients[CTL_MAX_CLIENTS];
} ctl_t;

/* Answers one command (the line without its newline, trimmed) into reply
 * (reply_size bytes, no newline): the text after "ok " or "error ". Returns
 * 0 for ok, -1 for error. */
typedef int (*ctl_handler_fn)(const char *command, char *reply, size_t reply_size, void *ctx);

/* No socket; ctl_close is then a no-op. */
void ctl_none(ctl_t *c);

/* Creates the socket at path, mode 0600, and listens. A stale socket left
 * by a dead daemon is replaced; returns -EADDRINUSE when a running daemon
 * answers on it, -EEXIST when path is something other than a socket,
 * -ENAMETOOLONG past 107 bytes, or the failing call's -errno. */
int ctl_open(ctl_t *c, const char *path);

/* Closes every connection and removes the socket file. */
void ctl_close(ctl_t *c);

/* Fills up to max pollfd entries (listener first, then clients); returns
 * how many. */
int ctl_pollfds(const ctl_t *c, struct pollfd *fds, int max);

/* Accepts connections and answers complete lines on the descriptors poll
 * reported in fds[0..n) (as filled by ctl_pollfds). A client past
 * CTL_MAX_CLIENTS is told "error busy" and closed; a line longer than
 * CTL_LINE_MAX is answered with an error and the client closed. */
void ctl_dispatch(ctl_t *c, const struct pollfd *fds, int n, ctl_handler_fn fn, void *ctx);

/* Client side (rectcald --send): connects to path, sends command, reads
 * one reply line into reply (without newline), within timeout_ms.
 * Returns 0 when the reply starts with "ok", 1 when it starts with
 * "error", or a negative errno (-ETIMEDOUT, -ECONNREFUSED, ...). */
int ctl_request(const char *path, const char *command, char *reply, size_t reply_size,
                int timeout_ms);

#endif /* RECTCALD_CTL_H */
