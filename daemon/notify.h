/*
 * notify.h: the systemd notification protocol (sd_notify(3)) without
 * libsystemd: datagrams of "KEY=value" lines sent to the AF_UNIX socket
 * named by $NOTIFY_SOCKET, a path ("/run/systemd/notify") or, with a
 * leading '@', an abstract name. Modelled on systemd's
 * man/notify-selfcontained-example.c and chrony's main.c.
 *
 * The watchdog: when $WATCHDOG_USEC is set (and $WATCHDOG_PID, if set,
 * is our pid) the service manager expects "WATCHDOG=1" at least that
 * often; notify_watchdog_usec() reports it and the event loop pings at
 * half that interval.
 *
 * Module prefix: notify_. Not running under systemd ($NOTIFY_SOCKET
 * unset) is not an error: every send is then a no-op returning 0.
 * Functions return 0 or a negative errno; the caller logs.
 */
#ifndef RECTCALD_NOTIFY_H
#define RECTCALD_NOTIFY_H

#include <stdint.h>

typedef struct {
    int fd;               /* datagram socket, -1 when not under systemd */
    char path[108];       /* sun_path as sent (abstract: leading NUL) */
    unsigned path_len;    /* bytes of path that count (abstract names are not NUL-terminated) */
    uint64_t watchdog_us; /* 0: no watchdog requested */
} notify_t;

/* Reads $NOTIFY_SOCKET, $WATCHDOG_USEC and $WATCHDOG_PID. Returns 0 (also
 * when not under systemd), -EINVAL for a malformed variable (a relative
 * path, a name longer than sun_path, a non-numeric WATCHDOG_USEC), or the
 * socket's -errno. */
int notify_init(notify_t *n);
void notify_fini(notify_t *n);

/* 1 when a service manager listens. */
int notify_enabled(const notify_t *n);

/* Sends text (one or more "KEY=value" lines) as one datagram: 0 or -errno.
 * Never waits: -EAGAIN when the listener's queue is full (it is dropped). */
int notify_send(notify_t *n, const char *text);

/* Shorthands. notify_status formats like printf into "STATUS=...". */
int notify_ready(notify_t *n, const char *status);
int notify_stopping(notify_t *n);
int notify_watchdog(notify_t *n);
int notify_status(notify_t *n, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* The watchdog interval in microseconds, 0 when none was requested. */
uint64_t notify_watchdog_usec(const notify_t *n);

#endif /* RECTCALD_NOTIFY_H */
