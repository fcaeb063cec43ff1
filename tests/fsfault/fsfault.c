/*
 * fsfault.c: file-system faults for the daemon's end-to-end tests, as an
 * LD_PRELOAD interposer (build/fsfault.so) over fsync and fdatasync, so
 * the real, unmodified rectcald meets a full disk or a slow one without
 * privileges (no mount, no quota). tests/cli/daemon_files.sh uses it, and
 * also a real full tmpfs when `unshare -rm` is allowed.
 *
 * Why fsync: the calibration files go through tools/common/atomic.c, which
 * writes a temporary file with stdio (whose write(2) calls are internal to
 * libc and cannot be interposed) and then fsyncs it before the rename. A
 * file system that runs out of space with delayed allocation, or a quota
 * on NFS, reports ENOSPC exactly there; the daemon's handling is the same
 * for a failing write, flush or fsync (atomic.h).
 *
 * Environment (read at the first call):
 *   FSFAULT_DIR=DIR        only descriptors of files inside DIR are touched
 *                          (resolved through /proc/self/fd); unset: none
 *   FSFAULT_MATCH=STR      and of those only the ones whose base name
 *                          contains STR (".camera.json." picks the JSON's
 *                          temporary file: a set whose last file fails)
 *   FSFAULT_ERRNO=NAME     fsync of a regular file fails with ENOSPC, EIO,
 *                          EDQUOT or EROFS (the file is left as written)
 *   FSFAULT_DELAY_MS=N     each fsync of a regular file first takes N ms,
 *                          signals or not (a slow disk: a window for a
 *                          SIGTERM during the write)
 *   FSFAULT_FULL=1         a temporary file made by mkstemp inside DIR
 *                          (and matching) is backed by /dev/full instead:
 *                          every write(2) to it fails with ENOSPC, so stdio
 *                          meets a full disk where the data is written
 *                          (mid-writer for a file larger than its buffer,
 *                          at the flush for a smaller one); the file itself
 *                          exists, empty, and can be removed as usual
 *   FSFAULT_LOG=1          one line per touched call on stderr:
 *                          "fsfault: fsync PATH: delay 500 ms" / ": ENOSPC"
 * Directories (atomic.h's fsync of the directory) are never touched.
 * mkstemp is a call from the program (atomic.c) into libc, so it can be
 * interposed where stdio's own write(2) calls cannot.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

static struct {
    int loaded;
    char dir[PATH_MAX];
    char match[256];
    int err;
    long delay_ms;
    int log;
    int full;
} g;

static void load(void)
{
    const char *d = getenv("FSFAULT_DIR"), *e = getenv("FSFAULT_ERRNO");
    const char *ms = getenv("FSFAULT_DELAY_MS"), *log = getenv("FSFAULT_LOG");
    const char *match = getenv("FSFAULT_MATCH");
    if (g.loaded)
        return;
    g.loaded = 1;
    if (d && !realpath(d, g.dir))
        g.dir[0] = '\0';
    if (e) {
        if (strcmp(e, "ENOSPC") == 0)
            g.err = ENOSPC;
        else if (strcmp(e, "EIO") == 0)
            g.err = EIO;
        else if (strcmp(e, "EDQUOT") == 0)
            g.err = EDQUOT;
        else if (strcmp(e, "EROFS") == 0)
            g.err = EROFS;
        else {
            fprintf(stderr, "fsfault: FSFAULT_ERRNO=%s: not ENOSPC, EIO, EDQUOT or EROFS\n", e);
            _exit(2);
        }
    }
    if (match)
        snprintf(g.match, sizeof(g.match), "%s", match);
    g.delay_ms = ms ? strtol(ms, NULL, 10) : 0;
    g.log = log && *log == '1';
    g.full = getenv("FSFAULT_FULL") && strcmp(getenv("FSFAULT_FULL"), "1") == 0;
}

/* The file's path when fd is a regular file inside FSFAULT_DIR. */
static int touched(int fd, char *path, size_t size)
{
    char link[64];
    struct stat st;
    ssize_t n;
    size_t dl = strlen(g.dir);
    if (!dl || fstat(fd, &st) != 0 || !S_ISREG(st.st_mode))
        return 0;
    snprintf(link, sizeof(link), "/proc/self/fd/%d", fd);
    n = readlink(link, path, size - 1);
    if (n <= 0)
        return 0;
    path[n] = '\0';
    return strncmp(path, g.dir, dl) == 0 && path[dl] == '/' &&
           (!g.match[0] || strstr(strrchr(path, '/') + 1, g.match) != NULL);
}

static int fault(int fd, const char *call)
{
    char path[PATH_MAX];
    load();
    if (!touched(fd, path, sizeof(path)))
        return 0;
    if (g.delay_ms > 0) {
        struct timespec left = {g.delay_ms / 1000, (g.delay_ms % 1000) * 1000000L};
        if (g.log)
            fprintf(stderr, "fsfault: %s %s: delay %ld ms\n", call, path, g.delay_ms);
        while (nanosleep(&left, &left) != 0 && errno == EINTR)
            ;
    }
    if (g.err) {
        if (g.log)
            fprintf(stderr, "fsfault: %s %s: %s\n", call, path, strerror(g.err));
        errno = g.err;
        return -1;
    }
    return 0;
}

int fsync(int fd)
{
    static int (*real)(int);
    if (!real) /* POSIX's way from dlsym's void * to a function pointer */
        *(void **)(&real) = dlsym(RTLD_NEXT, "fsync");
    if (fault(fd, "fsync") != 0)
        return -1;
    return real(fd);
}

int fdatasync(int fd)
{
    static int (*real)(int);
    if (!real)
        *(void **)(&real) = dlsym(RTLD_NEXT, "fdatasync");
    if (fault(fd, "fdatasync") != 0)
        return -1;
    return real(fd);
}

/* FSFAULT_FULL: the new temporary file's descriptor replaced by /dev/full. */
static int full_disk(int fd)
{
    char path[PATH_MAX];
    int dev;
    load();
    if (fd < 0 || !g.full || !touched(fd, path, sizeof(path)))
        return fd;
    dev = open("/dev/full", O_WRONLY | O_CLOEXEC);
    if (dev < 0 || dup2(dev, fd) < 0) {
        fprintf(stderr, "fsfault: /dev/full: %s\n", strerror(errno));
        _exit(2);
    }
    close(dev);
    if (g.log)
        fprintf(stderr, "fsfault: mkstemp %s: writes go to /dev/full\n", path);
    return fd;
}

int mkstemp(char *tmpl)
{
    static int (*real)(char *);
    if (!real)
        *(void **)(&real) = dlsym(RTLD_NEXT, "mkstemp");
    return full_disk(real(tmpl));
}

int mkstemp64(char *tmpl)
{
    static int (*real)(char *);
    if (!real)
        *(void **)(&real) = dlsym(RTLD_NEXT, "mkstemp64");
    return full_disk(real(tmpl));
}
