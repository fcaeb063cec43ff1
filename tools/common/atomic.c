/*
 * atomic.c: atomic file replacement (atomic.h): temp file in the same
 * directory, write, fsync, rename over the target, fsync the directory;
 * for a set of files, every temporary file first, then the renames.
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

const char *atomic_hint(int rc)
{
    switch (rc < 0 ? -rc : rc) {
    case ENOENT:
    case ENOTDIR: return "create the directory first, or check the path";
    case EACCES:
    case EPERM: return "check the directory's permissions, or write elsewhere";
    case EROFS: return "the file system is read-only: write elsewhere";
    case ENOSPC:
    case EDQUOT: return "free some space, or write elsewhere";
    case EFBIG: return "the file is larger than the file system or the file-size limit "
                       "(ulimit -f) allows: raise the limit, or write elsewhere";
    case EISDIR: return "the path names a directory: give a file name";
    case ENAMETOOLONG: return "use a shorter path";
    default: return "";
    }
}

void atomic_error_message(char *buf, size_t size, const char *path, atomic_step_t step, int rc)
{
    const char *hint = atomic_hint(rc);
    snprintf(buf, size, "cannot write %s: %s: %s%s%s", path, atomic_step_name(step),
             strerror(rc < 0 ? -rc : rc), *hint ? "; " : "", hint);
}

int atomic_stream_error(FILE *out)
{
    if (!ferror(out))
        return 0;
    /* errno now may be another call's (free, strtod's ERANGE, ...), so
     * ask the file again: flush what the buffer holds, which repeats the
     * failed write(2) with its own errno. When the buffer is empty (the
     * failed bytes went to write(2) directly, as a large fwrite's do, or
     * were dropped by the failure), one more byte does the same. The
     * stream's content is lost already: a failed stream is never renamed
     * into place (atomic_write_file). */
    errno = 0;
    fflush(out);
    if (errno == 0) {
        fputc('\n', out);
        fflush(out);
    }
    return errno > 0 ? -errno : -EIO;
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

/* The real calls where sys_in (may be NULL) leaves one NULL. */
static atomic_sys_t resolve_sys(const atomic_sys_t *sys_in)
{
    atomic_sys_t sys = {real_fchmod, real_fsync, real_close, real_rename};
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
    return sys;
}

/* A target and its durable temporary file, between steps 3 and 4; for a
 * set, also what the target was before, so a failed rename can be undone. */
typedef struct {
    const char *path;
    char *dir, *tmp; /* heap; tmp exists on disk while staged is 1 */
    int staged;
    char *keep; /* heap: tmp + ".old", a hard link to the previous target while kept is 1 */
    int kept;
    int absent; /* there was no previous target (restoring it means removing the new one) */
} staged_t;

static void unstage(staged_t *s)
{
    if (s->staged)
        unlink(s->tmp);
    if (s->kept)
        unlink(s->keep);
    s->staged = s->kept = 0;
    free(s->dir);
    free(s->tmp);
    free(s->keep);
    s->dir = s->tmp = s->keep = NULL;
}

/* Steps 1-3 (atomic.h): the temporary file written, fchmod'ed, fsynced and
 * closed, s->staged = 1. On failure nothing is left on disk (s->staged 0,
 * the names freed) and *failed names the step. */
static int stage(staged_t *s, const char *path, unsigned mode, atomic_writer_fn write, void *ctx,
                 atomic_step_t *failed, const atomic_sys_t *sys)
{
    FILE *out = NULL;
    int fd, dup_fd, r;

    s->path = path;
    s->dir = s->tmp = s->keep = NULL;
    s->staged = s->kept = s->absent = 0;
    if (!path || !*path || !write) {
        *failed = ATOMIC_STEP_ARGUMENT;
        return -EINVAL;
    }
    r = make_names(path, &s->dir, &s->tmp);
    if (r < 0) {
        *failed = ATOMIC_STEP_ARGUMENT;
        s->dir = s->tmp = NULL;
        return r;
    }

    *failed = ATOMIC_STEP_CREATE;
    fd = mkstemp(s->tmp);
    if (fd < 0) {
        r = neg_errno();
        goto free_names; /* nothing was created */
    }
    s->staged = 1;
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
    /* A stream that failed while the writer wrote (a file larger than the
     * stdio buffer meets a full disk there, not at the flush below): the
     * reason is the failed write's errno, also when the writer only said
     * -EIO. A writer's own specific code (-EINVAL, -ENOMEM) stands. */
    if ((r == 0 || r == -EIO) && ferror(out))
        r = atomic_stream_error(out);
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
    if (sys->fchmod(fd, mode) < 0) {
        r = neg_errno();
        goto remove_tmp;
    }
    *failed = ATOMIC_STEP_FSYNC;
    if (sync_fd(sys, fd) < 0) {
        r = neg_errno();
        goto remove_tmp;
    }
    *failed = ATOMIC_STEP_CLOSE;
    r = sys->close(fd);
    fd = -1; /* closed (or in an unspecified state) either way: never retry close */
    if (r < 0) {
        r = neg_errno();
        goto remove_tmp;
    }
    *failed = ATOMIC_STEP_NONE;
    return 0;

remove_tmp:
    if (fd >= 0)
        close(fd);
free_names:
    unstage(s);
    return r;
}

/* Step 4: the temporary file renamed over its target. On failure the
 * temporary file is removed. The names stay for sync_dir. */
static int commit(staged_t *s, atomic_step_t *failed, const atomic_sys_t *sys)
{
    int r = 0;
    *failed = ATOMIC_STEP_RENAME;
    if (sys->rename(s->tmp, s->path) < 0) {
        r = neg_errno();
        unlink(s->tmp);
    } else {
        *failed = ATOMIC_STEP_NONE;
    }
    s->staged = 0;
    return r;
}

/* Before a set's renames: a hard link to the target's current file beside
 * it (".NAME.XXXXXX.old"), or the note that there is none. Where the file
 * system has no hard links (FAT, some FUSE) or the link fails otherwise,
 * this file cannot be put back and a failed set stays mixed, as reported. */
static void keep_previous(staged_t *s)
{
    s->keep = malloc(strlen(s->tmp) + 5);
    if (!s->keep)
        return;
    sprintf(s->keep, "%s.old", s->tmp);
    if (link(s->path, s->keep) == 0)
        s->kept = 1;
    else if (errno == ENOENT)
        s->absent = 1;
}

/* Undoes commit(): the previous file renamed back over the target, or the
 * new target removed when there was none. 0, or -1 when it cannot. */
static int restore_previous(staged_t *s, const atomic_sys_t *sys)
{
    if (s->kept) {
        if (sys->rename(s->keep, s->path) < 0)
            return -1;
        /* rename between two links of one file does nothing and leaves the
         * link (POSIX): gone either way now */
        if (unlink(s->keep) != 0 && errno != ENOENT)
            return -1;
        s->kept = 0;
        return 0;
    }
    if (s->absent)
        return unlink(s->path) == 0 || errno == ENOENT ? 0 : -1;
    return -1;
}

/* Step 5: fsync of the directory, so the renames in it are durable. */
static int sync_dir(const char *dir, atomic_step_t *failed, const atomic_sys_t *sys)
{
    int dfd;
    *failed = ATOMIC_STEP_OPEN_DIR;
    do
        dfd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    while (dfd < 0 && errno == EINTR);
    if (dfd < 0)
        return neg_errno();
    *failed = ATOMIC_STEP_FSYNC_DIR;
    if (sync_fd(sys, dfd) < 0) {
        int r = neg_errno();
        close(dfd);
        return r;
    }
    close(dfd);
    *failed = ATOMIC_STEP_NONE;
    return 0;
}

int atomic_write_file_sys(const char *path, unsigned mode, atomic_writer_fn write, void *ctx,
                          atomic_step_t *failed, const atomic_sys_t *sys_in)
{
    atomic_sys_t sys = resolve_sys(sys_in);
    atomic_step_t step_local;
    staged_t s;
    int r;

    if (!failed)
        failed = &step_local;
    *failed = ATOMIC_STEP_NONE;
    r = stage(&s, path, mode, write, ctx, failed, &sys);
    if (r < 0)
        return r;
    r = commit(&s, failed, &sys);
    if (r == 0)
        r = sync_dir(s.dir, failed, &sys); /* from here on the new file is in place */
    unstage(&s);
    return r;
}

int atomic_write_set_sys(const atomic_file_t *files, int n, unsigned mode, atomic_set_fail_t *why,
                         const atomic_sys_t *sys_in)
{
    atomic_sys_t sys = resolve_sys(sys_in);
    atomic_set_fail_t why_local;
    staged_t s[ATOMIC_SET_MAX];
    int i, j, r = 0;

    if (!why)
        why = &why_local;
    why->file = -1;
    why->step = ATOMIC_STEP_NONE;
    why->renamed = why->restored = 0;
    if (!files || n < 1 || n > ATOMIC_SET_MAX) {
        why->step = ATOMIC_STEP_ARGUMENT;
        return -EINVAL;
    }
    /* One path twice is no set (its two renames would race each other, and
     * putting back one would leave the other's link behind). */
    for (i = 0; i < n; i++)
        for (j = 0; j < i; j++)
            if (files[i].path && files[j].path && strcmp(files[i].path, files[j].path) == 0) {
                why->file = i;
                why->step = ATOMIC_STEP_ARGUMENT;
                return -EINVAL;
            }
    /* 1. every temporary file durable, or none left and no target touched */
    for (i = 0; i < n; i++) {
        r = stage(&s[i], files[i].path, mode, files[i].write, files[i].ctx, &why->step, &sys);
        if (r < 0) {
            why->file = i;
            while (i-- > 0)
                unstage(&s[i]);
            return r;
        }
    }
    /* 1b. what each target was, so that phase 2 can be undone */
    for (i = 0; i < n; i++)
        keep_previous(&s[i]);
    /* 2. the renames, in order; a failing one puts back the files before it */
    for (i = 0; i < n; i++) {
        r = commit(&s[i], &why->step, &sys);
        if (r < 0) {
            why->file = i;
            break;
        }
        why->renamed = i + 1;
    }
    while (r < 0 && why->renamed > 0 && restore_previous(&s[why->renamed - 1], &sys) == 0) {
        why->renamed--;
        why->restored++;
    }
    /* 3. each directory once, when every rename is done */
    for (i = 0; r == 0 && i < n; i++) {
        for (j = 0; j < i && strcmp(s[j].dir, s[i].dir) != 0; j++)
            ;
        if (j < i)
            continue;
        r = sync_dir(s[i].dir, &why->step, &sys);
        if (r < 0)
            why->file = i;
    }
    for (i = 0; i < n; i++)
        unstage(&s[i]); /* removes the temporaries a failed rename left */
    return r;
}

int atomic_write_set(const atomic_file_t *files, int n, atomic_set_fail_t *why)
{
    return atomic_write_set_sys(files, n, 0644, why, NULL);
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
