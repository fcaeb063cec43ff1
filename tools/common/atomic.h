/*
 * atomic.h: replace a file atomically, so a reader (or a crash, or a full
 * disk) never sees a half-written calibration.
 *
 *   1. create a temporary file in the target's directory (".NAME.XXXXXX",
 *      so it is on the same file system and hidden from globs),
 *   2. hand it to the caller's writer as a FILE*, then flush and check,
 *   3. fchmod 0644 (independent of the umask), fsync, close,
 *   4. rename it over the target,
 *   5. fsync the directory, so the rename itself is durable.
 *
 * On a failure in steps 1-4 the previous file (if any) is left exactly as
 * it was and the temporary file is removed. A failure in step 5 happens
 * after the rename: the new file is in place but its durability is not
 * guaranteed; it is still reported as an error.
 *
 * Every function returns 0 or -errno, and names the failing step through
 * *failed (atomic_step_name() gives the words for a log line, e.g.
 * "cannot write out/camera.json: fsync the temporary file: No space left
 * on device"). Not thread-safe with respect to the process umask or cwd
 * changing underneath; otherwise reentrant.
 */
#ifndef RECTCAL_ATOMIC_H
#define RECTCAL_ATOMIC_H

#include <stdio.h>

/* The steps, in order. X(ENUM, words for a message) */
#define ATOMIC_STEP_LIST(X)                                        \
    X(ATOMIC_STEP_NONE, "no step")                                 \
    X(ATOMIC_STEP_ARGUMENT, "check the arguments")                 \
    X(ATOMIC_STEP_CREATE, "create the temporary file")             \
    X(ATOMIC_STEP_WRITE, "write the temporary file")               \
    X(ATOMIC_STEP_FLUSH, "flush the temporary file")               \
    X(ATOMIC_STEP_CHMOD, "set the mode of the temporary file")     \
    X(ATOMIC_STEP_FSYNC, "fsync the temporary file")               \
    X(ATOMIC_STEP_CLOSE, "close the temporary file")               \
    X(ATOMIC_STEP_RENAME, "rename the temporary file over the target") \
    X(ATOMIC_STEP_OPEN_DIR, "open the directory")                  \
    X(ATOMIC_STEP_FSYNC_DIR, "fsync the directory")

#define ATOMIC_STEP_ENUM_(e, words) e,
typedef enum { ATOMIC_STEP_LIST(ATOMIC_STEP_ENUM_) ATOMIC_STEP_COUNT } atomic_step_t;
#undef ATOMIC_STEP_ENUM_

const char *atomic_step_name(atomic_step_t step);

/* What to do about a failed write's -errno, for a message ("create the
 * directory first, or check the path" for -ENOENT, ...); "" when there is
 * nothing better to say than the reason itself. */
const char *atomic_hint(int rc);

/* The message for a failed write, rc being the -errno a function below
 * returned: "cannot write PATH: STEP: REASON[; HINT]" into buf. */
void atomic_error_message(char *buf, size_t size, const char *path, atomic_step_t step, int rc);

/*
 * The caller's writer: writes the whole content to out and returns 0, or
 * a negative errno to abandon the write. A writer that ends with a stream
 * error returns atomic_stream_error(out) (the write's own errno: ENOSPC,
 * EDQUOT, EFBIG, EIO ...). Stream errors it does not notice itself
 * (ferror, a failing flush) are caught after it returns, and a plain -EIO
 * from a writer whose stream failed is replaced by the write's errno too,
 * so a full disk is reported as one whatever the file's size.
 */
typedef int (*atomic_writer_fn)(FILE *out, void *ctx);

/*
 * 0 when out has no error, else why its writes failed, as -errno. stdio
 * keeps no per-stream errno, so the file is asked again: out is flushed
 * (with one more byte when nothing is buffered) and that write's errno is
 * returned, whatever other calls (free, strtod's ERANGE) left in errno
 * since the failed write. -EIO when the repeated write succeeds (the
 * failure has passed and said nothing more). Only for a stream whose
 * content is abandoned on error, as atomic_write_file's is: the extra
 * byte lands in it. A writer ends its document with json_end_line, not
 * json_finish, and leaves the flushing to atomic_write_file.
 */
int atomic_stream_error(FILE *out);

/*
 * The system calls the durable steps use, so fault tests can fail any one
 * of them. NULL members (or a NULL table) mean the real call.
 */
typedef struct {
    int (*fchmod)(int fd, unsigned mode);
    int (*fsync)(int fd);
    int (*close)(int fd);
    int (*rename)(const char *from, const char *to);
} atomic_sys_t;

/* Replace path with what write() produces, mode 0644. */
int atomic_write_file(const char *path, atomic_writer_fn write, void *ctx, atomic_step_t *failed);

/* The same with a system-call table (tests) and an explicit mode. */
int atomic_write_file_sys(const char *path, unsigned mode, atomic_writer_fn write, void *ctx,
                          atomic_step_t *failed, const atomic_sys_t *sys);

/*
 * A set of files replaced together (the three calibration files): a reader
 * must never find a new one next to an old one because a write failed.
 *   1. steps 1-3 for every file: each temporary file written, fsynced and
 *      closed (where a full disk, a quota or an I/O error shows);
 *   2. the renames, in the order given;
 *   3. an fsync of each directory involved, once.
 * A failure in phase 1 removes every temporary file and leaves every target
 * exactly as it was: none is replaced. Before phase 2 each existing
 * target gets a hard link beside it (".NAME.XXXXXX.old"). A rename that
 * fails in phase 2 (the data is already durable, so only the directory
 * itself can refuse: EIO, a permission or a file system changed
 * underneath) puts the files before it back, last first: the previous
 * file renamed back from its link, or a target that did not exist
 * removed; why->restored counts them. Only when that fails too (the
 * directory refusing renames altogether, or a file system without hard
 * links) does a mixed set remain: why->renamed says how many files, the
 * first ones, are new. No temporary file or link is left either way. A
 * failure in phase 3 comes after every rename: the set is new and
 * consistent, its durability not guaranteed. A crash (power loss,
 * SIGKILL) during phase 2, a window of n rename calls, can leave a mixed
 * set and the hidden links; during phase 1 it leaves the old set and
 * hidden temporary files.
 */
#define ATOMIC_SET_MAX 8

typedef struct {
    const char *path;
    atomic_writer_fn write;
    void *ctx;
} atomic_file_t;

typedef struct {
    int file;           /* index of the file that failed, -1: none (or the arguments) */
    atomic_step_t step; /* its step */
    int renamed;        /* files new in place, the first ones in order: 0 .. n */
    int restored;       /* after a failed rename: files put back as they were */
} atomic_set_fail_t;

/* Replace files[0..n-1] (1 <= n <= ATOMIC_SET_MAX) as a set, mode 0644.
 * Returns 0 or the failing file's -errno, with *why (may be NULL) filled. */
int atomic_write_set(const atomic_file_t *files, int n, atomic_set_fail_t *why);

/* The same with an explicit mode and a system-call table (tests). */
int atomic_write_set_sys(const atomic_file_t *files, int n, unsigned mode, atomic_set_fail_t *why,
                         const atomic_sys_t *sys);

/* Convenience: replace path with len bytes of data. */
int atomic_write_buffer(const char *path, const void *data, size_t len, atomic_step_t *failed);

#endif /* RECTCAL_ATOMIC_H */
