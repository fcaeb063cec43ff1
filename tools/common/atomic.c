/*
 * atomic.c: atomic file replacement (atomic.h): temp file in the same
 * directory, write, fsync, rename over the target, fsync the directory.
 */
#include "atomic.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define STEP_WORDS_(e, words) words,
static const char *const step_words[] = {ATOMIC_STEP_LIST(STEP_WORDS_)};
#undef STEP_WORDS_

const char *atomic_step_name(atomic_step_t step)
{
    if ((int)step < 0 || (int)step >= (int)ATOMIC_STEP_COUNT)
        return "unknown step";
    return step_words[step];
}

void atomic_error_message(char *buf, size_t size, const char *path, atomic_step_t step, int rc)
{
    snprintf(buf, size, "cannot write %s: %s: %s", path, atomic_step_name(step),
             strerror(rc < 0 ? -rc : rc));
}

/* ---- the real system calls --------------------------------------------- */

static int real_fchmod(int fd, unsigned mode) { return fchmod(fd, (mode_t)mode); }
static int real_fsync(int fd) { return fsync(fd); }
static int real_close(int fd) { return close(fd); }
static int real_rename(const char *from, const char *to) { return rename(from, to); }

/* fsync, retried on EINTR. */
static int sync_fd(const atomic_sys_t *sys, int fd)
{
    int r;
    do
        r = sys->fsync(fd);
    while (r < 0 && errno == EINTR);
    return r;
}

/* errno as a negative code, never 0 (a call that failed without setting
 * errno still fails). */
static int neg_errno(void)
{
    return errno > 0 ? -errno : -EIO;
}

/* Splits path into its directory ("." when it has none) and builds the
 * temporary name "<dir>/.<base>.XXXXXX". Both are heap strings. */
static int make_names(const char *path, char **dir, char **tmpl)
{
    const char *slash = strrchr(path, '/');
    const char *base = slash ? slash + 1 : path;
    size_t dlen = slash ? (size_t)(slash - path) : 1;
    if (*base == '\0')
        return -EISDIR; /* "out/" names a directory, not a file */
    *dir = malloc(dlen + 2);
    *tmpl = malloc(strlen(path) + 16);
    if (!*dir || !*tmpl) {
        free(*dir);
        free(*tmpl);
        return -ENOMEM;
    }
    if (!slash)
        strcpy(*dir, ".");
    else if (slash == path)
        strcpy(*dir, "/"); /* "/x" lives in "/" */
    else {
        memcpy(*dir, path, dlen);
        (*dir)[dlen] = '\0';
    }
    sprintf(*tmpl, "%.*s.%s.XXXXXX", (int)(slash ? (size_t)(slash - path) + 1 : 0), path, base);
    return 0;
}

int atomic_write_file_sys(const char *path, unsigned mode, atomic_writer_fn write, void *ctx,
                          atomic_step_t *failed, const atomic_sys_t *sys_in)
{
    atomic_sys_t sys = {real_fchmod, real_fsync, real_close, real_rename};
    atomic_step_t step_local;
    char *dir = NULL, *tmp = NULL;
    FILE *out = NULL;
    int fd = -1, dfd = -1, dup_fd, r;

    if (!failed)
        failed = &step_local;
    *failed = ATOMIC_STEP_NONE;
    if (sys_in) {
        if (sys_in->fchmod)
            sys.fchmod = sys_in->fchmod;
        if (sys_in->fsync)
            sys.fsync = sys_in->fsync;
        if (sys_in->close)
            sys.close = sys_in->close;
        if (sys_in->rename)
            sys.rename = sys_in->rename;
    }
    if (!path || !*path || !write) {
        *failed = ATOMIC_STEP_ARGUMENT;
        return -EINVAL;
    }
    r = make_names(path, &dir, &tmp);
    if (r < 0) {
        *failed = ATOMIC_STEP_ARGUMENT;
        return r;
    }

    *failed = ATOMIC_STEP_CREATE;
    fd = mkstemp(tmp);
    if (fd < 0) {
        r = neg_errno();
        goto free_names; /* nothing was created */
    }
    /* The writer gets a stream on a duplicate, so the durable steps below
     * (fchmod, fsync, close) act on our own descriptor through sys. */
    dup_fd = dup(fd);
    if (dup_fd < 0 || !(out = fdopen(dup_fd, "w"))) {
        r = neg_errno();
        if (dup_fd >= 0)
            close(dup_fd);
        goto remove_tmp;
    }

    *failed = ATOMIC_STEP_WRITE;
    errno = 0;
    r = write(out, ctx);
    if (r > 0)
        r = -EIO; /* a writer must return 0 or -errno */
    if (r == 0 && ferror(out))
        r = neg_errno();
    if (r < 0) {
        fclose(out);
        goto remove_tmp;
    }
    *failed = ATOMIC_STEP_FLUSH;
    errno = 0;
    if (fflush(out) != 0 || ferror(out)) {
        r = neg_errno();
        fclose(out);
        goto remove_tmp;
    }
    if (fclose(out) != 0) {
        r = neg_errno();
        goto remove_tmp;
    }

    *failed = ATOMIC_STEP_CHMOD;
    if (sys.fchmod(fd, mode) < 0) {
        r = neg_errno();
        goto remove_tmp;
    }
    *failed = ATOMIC_STEP_FSYNC;
    if (sync_fd(&sys, fd) < 0) {
        r = neg_errno();
        goto remove_tmp;
    }
    *failed = ATOMIC_STEP_CLOSE;
    r = sys.close(fd);
    fd = -1; /* closed (or in an unspecified state) either way: never retry close */
    if (r < 0) {
        r = neg_errno();
        goto remove_tmp;
    }

    *failed = ATOMIC_STEP_RENAME;
    if (sys.rename(tmp, path) < 0) {
        r = neg_errno();
        goto remove_tmp;
    }

    /* From here on the new file is in place. */
    *failed = ATOMIC_STEP_OPEN_DIR;
    do
        dfd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    while (dfd < 0 && errno == EINTR);
    if (dfd < 0) {
        r = neg_errno();
        goto free_names;
    }
    *failed = ATOMIC_STEP_FSYNC_DIR;
    if (sync_fd(&sys, dfd) < 0) {
        r = neg_errno();
        close(dfd);
        goto free_names;
    }
    close(dfd);
    *failed = ATOMIC_STEP_NONE;
    r = 0;
    goto free_names;

remove_tmp:
    if (fd >= 0)
        close(fd);
    unlink(tmp);
free_names:
    free(dir);
    free(tmp);
    return r;
}

int atomic_write_file(const char *path, atomic_writer_fn write, void *ctx, atomic_step_t *failed)
{
    return atomic_write_file_sys(path, 0644, write, ctx, failed, NULL);
}

typedef struct {
    const void *data;
    size_t len;
} buffer_t;

static int write_buffer(FILE *out, void *ctx)
{
    const buffer_t *b = ctx;
    if (b->len && fwrite(b->data, 1, b->len, out) != b->len)
        return errno > 0 ? -errno : -EIO;
    return 0;
}

int atomic_write_buffer(const char *path, const void *data, size_t len, atomic_step_t *failed)
{
    buffer_t b;
    b.data = data;
    b.len = len;
    return atomic_write_file(path, write_buffer, &b, failed);
}
