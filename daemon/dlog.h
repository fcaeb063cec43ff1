/*
 * dlog.h: the daemon's log. One line per event on stderr, which systemd
 * hands to the journal: when stderr is the journal stream ($JOURNAL_STREAM
 * names its device and inode) each line starts with the syslog priority
 * prefix "<N>" so the journal keeps the level; otherwise the line reads
 * "rectcald: warning: ...". Module prefix: dlog_.
 *
 * Not thread-safe (the daemon has one thread); never call it from a signal
 * handler.
 */
#ifndef RECTCALD_DLOG_H
#define RECTCALD_DLOG_H

#include <stdio.h>

/* X(enum, name for --log-level and config, syslog priority) */
#define DLOG_LEVEL_LIST(X)                                                     \
    X(DLOG_ERROR, "error", 3)                                                  \
    X(DLOG_WARNING, "warning", 4)                                              \
    X(DLOG_INFO, "info", 6)                                                    \
    X(DLOG_DEBUG, "debug", 7)

#define DLOG_ENUM_(e, name, prio) e,
typedef enum { DLOG_LEVEL_LIST(DLOG_ENUM_) DLOG_LEVEL_COUNT } dlog_level_t;
#undef DLOG_ENUM_

/* Where lines go (stderr unless a test points it elsewhere) and the most
 * verbose level printed. Journal prefixes are detected on the stream. */
void dlog_init(FILE *out, dlog_level_t max_level);
void dlog_set_level(dlog_level_t max_level);
int dlog_enabled(dlog_level_t level);

#if defined(__GNUC__)
#define DLOG_PRINTF_(a, b) __attribute__((format(printf, a, b)))
#else
#define DLOG_PRINTF_(a, b)
#endif

/* One line; a trailing newline is added. */
void dlog(dlog_level_t level, const char *fmt, ...) DLOG_PRINTF_(2, 3);

const char *dlog_level_name(dlog_level_t level);

#endif /* RECTCALD_DLOG_H */
