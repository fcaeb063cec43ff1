/*
 * dlog.c: the daemon's log lines (see dlog.h).
 */
#include "dlog.h"

#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define DLOG_NAME_(e, name, prio) name,
static const char *const level_names[] = {DLOG_LEVEL_LIST(DLOG_NAME_)};
#undef DLOG_NAME_

#define DLOG_PRIO_(e, name, prio) prio,
static const int level_prio[] = {DLOG_LEVEL_LIST(DLOG_PRIO_)};
#undef DLOG_PRIO_

static struct {
    FILE *out;
    dlog_level_t max;
    int journal; /* 1: the stream is the journal's: prefix "<prio>" */
} g_log = {NULL, DLOG_INFO, 0};

/* systemd sets JOURNAL_STREAM=<dev>:<ino> for a service whose stderr is
 * connected to the journal (systemd.exec(5)). */
static int stream_is_journal(FILE *out)
{
    const char *js = getenv("JOURNAL_STREAM");
    unsigned long long dev, ino;
    struct stat st;
    if (!js || sscanf(js, "%llu:%llu", &dev, &ino) != 2)
        return 0;
    if (fstat(fileno(out), &st) != 0)
        return 0;
    return (unsigned long long)st.st_dev == dev && (unsigned long long)st.st_ino == ino;
}

void dlog_init(FILE *out, dlog_level_t max_level)
{
    g_log.out = out;
    g_log.max = max_level;
    g_log.journal = out ? stream_is_journal(out) : 0;
}

void dlog_set_level(dlog_level_t max_level) { g_log.max = max_level; }

int dlog_enabled(dlog_level_t level) { return level <= g_log.max; }

const char *dlog_level_name(dlog_level_t level)
{
    return (int)level >= 0 && level < DLOG_LEVEL_COUNT ? level_names[level] : "unknown";
}

void dlog(dlog_level_t level, const char *fmt, ...)
{
    FILE *out = g_log.out ? g_log.out : stderr;
    char line[1024];
    va_list ap;
    if (!dlog_enabled(level))
        return;
    va_start(ap, fmt);
    vsnprintf(line, sizeof(line), fmt, ap);
    va_end(ap);
    if (g_log.journal)
        fprintf(out, "<%d>%s\n", level_prio[level], line);
    else if (level == DLOG_INFO)
        fprintf(out, "rectcald: %s\n", line);
    else
        fprintf(out, "rectcald: %s: %s\n", level_names[level], line);
    fflush(out);
}
