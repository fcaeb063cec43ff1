/*
 * test_atomic.c: the atomic file writer replaces a file whole or not at
 * all: on every failing step (the writer, a real kernel write error, each
 * durable system call, a missing or read-only directory) the previous
 * file keeps its exact content, no temporary file is left behind, and the
 * error names the step and the errno. The new file has mode 0644
 * whatever the umask. A set of files (the three calibration files) is
 * replaced together: a failure of the second or third before the renames
 * leaves all of them old; a failing rename leaves a mixed set that the
 * result reports exactly; the directory is synced once, after the renames.
 */
#include "testutil.h"

#include <dirent.h>
#include <errno.h>
#include <signal.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "atomic.h"

static const char OLD[] = "the previous calibration\n";
static const char NEW[] = "the new calibration, somewhat longer than the old one\n";

typedef struct {
    char dir[256];
    char path[300];
} fixture_t;

static int setup(void **state)
{
    fixture_t *f = calloc(1, sizeof(*f));
    const char *tmp = getenv("TMPDIR");
    if (!f)
        return -1;
    snprintf(f->dir, sizeof(f->dir), "%s/rectcal-atomic-XXXXXX", tmp ? tmp : "/tmp");
    if (!mkdtemp(f->dir))
        return -1;
    snprintf(f->path, sizeof(f->path), "%s/camera.json", f->dir);
    *state = f;
    return 0;
}

static int teardown(void **state)
{
    fixture_t *f = *state;
    DIR *d = opendir(f->dir);
    struct dirent *e;
    char p[600];
    chmod(f->dir, 0700);
    while (d && (e = readdir(d))) {
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
            continue;
        snprintf(p, sizeof(p), "%s/%s", f->dir, e->d_name);
        if (unlink(p) < 0)
            rmdir(p);
    }
    if (d)
        closedir(d);
    rmdir(f->dir);
    free(f);
    return 0;
}

static void put_file(const char *path, const char *text)
{
    FILE *o = fopen(path, "w");
    assert_non_null(o);
    fputs(text, o);
    assert_int_equal(fclose(o), 0);
}

static void assert_file_is(const char *path, const char *expected)
{
    char buf[512] = {0};
    FILE *i = fopen(path, "r");
    size_t n;
    if (!i)
        fail_msg("%s: cannot open: %s", path, strerror(errno));
    n = fread(buf, 1, sizeof(buf) - 1, i);
    fclose(i);
    buf[n] = '\0';
    if (strcmp(buf, expected) != 0)
        fail_msg("%s: got \"%s\", expected \"%s\"", path, buf, expected);
}

/* Entries of dir other than . and .. */
static int count_entries(const char *dir)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    int n = 0;
    assert_non_null(d);
    while ((e = readdir(d)))
        if (strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0)
            n++;
    closedir(d);
    return n;
}

static int write_new(FILE *out, void *ctx)
{
    (void)ctx;
    fputs(NEW, out);
    return 0;
}

static int write_half_then_fail(FILE *out, void *ctx)
{
    (void)ctx;
    fputs("half of it", out);
    return -ENOSPC;
}

/* Writes far more than RLIMIT_FSIZE allows (set by the caller). */
static int write_large(FILE *out, void *ctx)
{
    int i;
    (void)ctx;
    for (i = 0; i < 4096; i++)
        fputs("0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcde\n", out);
    return 0;
}

/* The same, as the calibration writers used to end: a plain -EIO for any
 * stream error, which hid the write's own errno (a full disk, a quota, a
 * file-size limit) whenever the file outgrew the stdio buffer. */
static int write_large_say_eio(FILE *out, void *ctx)
{
    write_large(out, ctx);
    return ferror(out) ? -EIO : 0;
}

/* And as they end now. */
static int write_large_stream_error(FILE *out, void *ctx)
{
    write_large(out, ctx);
    return atomic_stream_error(out);
}

/* A writer whose last call after the failed write set errno to something
 * else (calfile_format_real's strtod: ERANGE; a free), then asked. */
static int write_large_stale_errno(FILE *out, void *ctx)
{
    write_large(out, ctx);
    errno = ERANGE;
    return atomic_stream_error(out);
}

/* The same, but it says nothing (0): atomic_write_file asks the stream. */
static int write_large_stale_errno_say_ok(FILE *out, void *ctx)
{
    write_large(out, ctx);
    errno = ERANGE;
    return 0;
}

/* Old file intact, only it in the directory, error and step as expected. */
static void assert_failed_cleanly(const fixture_t *f, int r, atomic_step_t step, atomic_step_t want,
                                  int want_errno)
{
    if (r != -want_errno)
        fail_msg("return: got %d (%s), expected -%d (%s)", r, strerror(-r), want_errno,
                 strerror(want_errno));
    if (step != want)
        fail_msg("step: got \"%s\", expected \"%s\"", atomic_step_name(step),
                 atomic_step_name(want));
    assert_file_is(f->path, OLD);
    assert_int_equal(count_entries(f->dir), 1);
}

static void writes_new_file_with_mode_0644_whatever_the_umask(void **state)
{
    fixture_t *f = *state;
    struct stat st;
    atomic_step_t step;
    mode_t old = umask(077);
    int r = atomic_write_file(f->path, write_new, NULL, &step);
    umask(old);
    assert_int_equal(r, 0);
    assert_int_equal(step, ATOMIC_STEP_NONE);
    assert_file_is(f->path, NEW);
    assert_int_equal(stat(f->path, &st), 0);
    if ((st.st_mode & 07777) != 0644)
        fail_msg("mode: got %o, expected 644", (unsigned)(st.st_mode & 07777));
    assert_int_equal(count_entries(f->dir), 1);
}

static void replaces_existing_file(void **state)
{
    fixture_t *f = *state;
    put_file(f->path, OLD);
    assert_int_equal(atomic_write_buffer(f->path, NEW, strlen(NEW), NULL), 0);
    assert_file_is(f->path, NEW);
    assert_int_equal(count_entries(f->dir), 1);
}

static void failing_writer_keeps_old_file(void **state)
{
    fixture_t *f = *state;
    atomic_step_t step;
    int r;
    put_file(f->path, OLD);
    r = atomic_write_file(f->path, write_half_then_fail, NULL, &step);
    assert_failed_cleanly(f, r, step, ATOMIC_STEP_WRITE, ENOSPC);
}

/* What atomic_write_file returned and at which step, in a child. */
typedef struct {
    int r;
    atomic_step_t step;
} limited_write_t;

/*
 * atomic_write_file(PATH, WRITER) under a real kernel write error: in a
 * child whose RLIMIT_FSIZE is LIMIT bytes, with SIGXFSZ ignored so that a
 * write past it fails with EFBIG instead of killing, so the limit does not
 * outlive the call. The child sends its return and step back through a pipe.
 */
static limited_write_t write_under_fsize_limit(const char *path, rlim_t limit,
                                               atomic_writer_fn writer)
{
    limited_write_t got = {0, ATOMIC_STEP_NONE};
    int fd[2], status;
    pid_t pid;
    assert_int_equal(pipe(fd), 0);
    pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        struct rlimit rl;
        rl.rlim_cur = rl.rlim_max = limit;
        close(fd[0]);
        signal(SIGXFSZ, SIG_IGN);
        if (setrlimit(RLIMIT_FSIZE, &rl) < 0)
            _exit(10);
        got.r = atomic_write_file(path, writer, NULL, &got.step);
        _exit(write(fd[1], &got, sizeof(got)) == (ssize_t)sizeof(got) ? 0 : 11);
    }
    close(fd[1]);
    if (read(fd[0], &got, sizeof(got)) != (ssize_t)sizeof(got))
        got.r = 1; /* no report: the exit status below says why */
    close(fd[0]);
    assert_int_equal(waitpid(pid, &status, 0), pid);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
        fail_msg("the child under RLIMIT_FSIZE %ld did not report (status 0x%x)", (long)limit,
                 (unsigned)status);
    return got;
}

/* A real write error from the kernel (EFBIG past RLIMIT_FSIZE), which the
 * writer does not see: stdio reports it at the write or the flush. */
static void kernel_write_error_keeps_old_file(void **state)
{
    fixture_t *f = *state;
    limited_write_t got;
    put_file(f->path, OLD);
    got = write_under_fsize_limit(f->path, 1000, write_large);
    if (got.r != -EFBIG)
        fail_msg("got %d (%s), expected -EFBIG", got.r, strerror(-got.r));
    if (got.step != ATOMIC_STEP_WRITE && got.step != ATOMIC_STEP_FLUSH)
        fail_msg("step \"%s\", expected a write or flush", atomic_step_name(got.step));
    assert_file_is(f->path, OLD);
    assert_int_equal(count_entries(f->dir), 1);
}

/* A file larger than the stdio buffer meets the limit while the writer
 * writes: the reason (EFBIG here, ENOSPC or EDQUOT on a full disk) must
 * reach the caller and its hint, whether the writer returns -EIO, its
 * stream's error or nothing. */
static void write_error_inside_the_writer_keeps_its_errno(void **state)
{
    static const atomic_writer_fn writers[] = {write_large, write_large_say_eio,
                                               write_large_stream_error, write_large_stale_errno,
                                               write_large_stale_errno_say_ok};
    fixture_t *f = *state;
    size_t w;
    put_file(f->path, OLD);
    for (w = 0; w < sizeof(writers) / sizeof(writers[0]); w++) {
        /* past the stdio buffer, short of the content */
        limited_write_t got = write_under_fsize_limit(f->path, 16384, writers[w]);
        char msg[512];
        atomic_error_message(msg, sizeof(msg), f->path, got.step, got.r);
        if (got.r != -EFBIG || got.step != ATOMIC_STEP_WRITE || !strstr(msg, strerror(EFBIG)) ||
            !strstr(msg, "ulimit -f"))
            fail_msg("writer %d: got %d (%s) at \"%s\": \"%s\"; expected -EFBIG at \"write the "
                     "temporary file\" with its hint",
                     (int)w, got.r, strerror(-got.r), atomic_step_name(got.step), msg);
        assert_file_is(f->path, OLD);
        assert_int_equal(count_entries(f->dir), 1);
    }
}

/* A writer's own specific reason is not replaced by the stream's. */
static int write_large_then_refuse(FILE *out, void *ctx)
{
    write_large(out, ctx);
    return -EINVAL;
}

static void writer_reason_stands_over_the_stream_error(void **state)
{
    fixture_t *f = *state;
    limited_write_t got;
    put_file(f->path, OLD);
    got = write_under_fsize_limit(f->path, 16384, write_large_then_refuse);
    if (got.r != -EINVAL)
        fail_msg("got %d (%s), expected -EINVAL (the writer's)", got.r, strerror(-got.r));
    assert_file_is(f->path, OLD);
}

static void stream_error_is_the_write_errno(void **state)
{
    FILE *full = fopen("/dev/full", "w");
    char big[65536];
    (void)state;
    if (!full)
        skip();
    assert_int_equal(atomic_stream_error(full), 0);
    memset(big, 'x', sizeof(big));
    fwrite(big, 1, sizeof(big), full); /* more than the buffer: write(2) fails now */
    assert_true(ferror(full));
    assert_int_equal(atomic_stream_error(full), -ENOSPC);
    fclose(full);
}

/* Text written in small pieces (the writers' fprintf) fails with bytes
 * left in the buffer; another call then sets errno (strtod's ERANGE, a
 * free): the answer is still the write's ENOSPC, not the stale ERANGE. */
static void stream_error_is_not_a_later_calls_errno(void **state)
{
    FILE *full = fopen("/dev/full", "w");
    int i;
    (void)state;
    if (!full)
        skip();
    for (i = 0; i < 1000 && !ferror(full); i++)
        fprintf(full, "%d %.17g\n", i, i / 7.0);
    assert_true(ferror(full));
    (void)strtod("1e999", NULL); /* ERANGE */
    assert_int_equal(errno, ERANGE);
    assert_int_equal(atomic_stream_error(full), -ENOSPC);
    fclose(full);
}

/* ---- injected system-call failures -------------------------------------- */

static int fsync_calls, fail_fsync_call;

static int fail_fchmod(int fd, unsigned mode)
{
    (void)fd;
    (void)mode;
    errno = EPERM;
    return -1;
}

/* Fails the fail_fsync_call-th fsync (1: the file, 2: the directory). */
static int counting_fsync(int fd)
{
    if (++fsync_calls == fail_fsync_call) {
        errno = EIO;
        return -1;
    }
    return fsync(fd);
}

static int fail_close(int fd)
{
    close(fd);
    errno = EIO;
    return -1;
}

static int fail_rename(const char *from, const char *to)
{
    (void)from;
    (void)to;
    errno = EXDEV;
    return -1;
}

static void each_failing_system_call_keeps_old_file(void **state)
{
    fixture_t *f = *state;
    struct {
        atomic_sys_t sys;
        atomic_step_t step;
        int err;
    } cases[] = {
        {{fail_fchmod, NULL, NULL, NULL}, ATOMIC_STEP_CHMOD, EPERM},
        {{NULL, counting_fsync, NULL, NULL}, ATOMIC_STEP_FSYNC, EIO},
        {{NULL, NULL, fail_close, NULL}, ATOMIC_STEP_CLOSE, EIO},
        {{NULL, NULL, NULL, fail_rename}, ATOMIC_STEP_RENAME, EXDEV},
    };
    size_t i;
    for (i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
        atomic_step_t step;
        int r;
        put_file(f->path, OLD);
        fsync_calls = 0;
        fail_fsync_call = 1;
        r = atomic_write_file_sys(f->path, 0644, write_new, NULL, &step, &cases[i].sys);
        print_message("case %zu: %s -> %d\n", i, atomic_step_name(step), r);
        assert_failed_cleanly(f, r, step, cases[i].step, cases[i].err);
    }
}

/* The directory fsync comes after the rename: the new file is in place,
 * and the caller still hears that it may not be durable. */
static void directory_fsync_failure_is_reported_after_the_rename(void **state)
{
    fixture_t *f = *state;
    atomic_sys_t sys = {NULL, counting_fsync, NULL, NULL};
    atomic_step_t step;
    int r;
    put_file(f->path, OLD);
    fsync_calls = 0;
    fail_fsync_call = 2;
    r = atomic_write_file_sys(f->path, 0644, write_new, NULL, &step, &sys);
    assert_int_equal(r, -EIO);
    assert_int_equal(step, ATOMIC_STEP_FSYNC_DIR);
    assert_file_is(f->path, NEW);
    assert_int_equal(count_entries(f->dir), 1);
}


/* ---- a set of files ------------------------------------------------------ */

static const char *const SET_NAMES[3] = {"camera.yaml", "camera.ros.yaml", "camera.json"};

typedef struct {
    char path[3][320];
    atomic_file_t files[3];
} set_t;

static int fail_writer_call, writer_calls;

static int write_new_counting(FILE *out, void *ctx)
{
    (void)ctx;
    if (++writer_calls == fail_writer_call)
        return -ENOSPC;
    fputs(NEW, out);
    return 0;
}

static void set_init(set_t *s, const fixture_t *f, const char *old)
{
    int i;
    for (i = 0; i < 3; i++) {
        snprintf(s->path[i], sizeof(s->path[i]), "%s/%s", f->dir, SET_NAMES[i]);
        if (old)
            put_file(s->path[i], old);
        s->files[i].path = s->path[i];
        s->files[i].write = write_new_counting;
        s->files[i].ctx = NULL;
    }
    writer_calls = 0;
    fail_writer_call = 0;
    fsync_calls = 0;
    fail_fsync_call = 0;
}

static int rename_calls, fail_rename_call, fail_rename_call2;

/* Fails the fail_rename_call-th and the fail_rename_call2-th rename with EIO. */
static int counting_rename(const char *from, const char *to)
{
    ++rename_calls;
    if (rename_calls == fail_rename_call || rename_calls == fail_rename_call2) {
        errno = EIO;
        return -1;
    }
    return rename(from, to);
}

/* The three files hold a, b, c, and nothing else is in the directory. */
static void assert_set_is(const set_t *s, const fixture_t *f, const char *a, const char *b,
                          const char *c)
{
    assert_file_is(s->path[0], a);
    assert_file_is(s->path[1], b);
    assert_file_is(s->path[2], c);
    assert_int_equal(count_entries(f->dir), 3);
}

/* Replaces an old set with the fail_fsync-th fsync and the fail_writer-th
 * writer failing (0: none). */
static int write_old_set(set_t *s, const fixture_t *f, atomic_set_fail_t *why, int fail_fsync,
                         int fail_writer)
{
    atomic_sys_t sys = {NULL, counting_fsync, NULL, NULL};
    set_init(s, f, OLD);
    fail_fsync_call = fail_fsync;
    fail_writer_call = fail_writer;
    return atomic_write_set_sys(s->files, 3, 0644, why, &sys);
}

static void set_replaces_all_files_and_syncs_the_directory_once(void **state)
{
    fixture_t *f = *state;
    atomic_set_fail_t why;
    set_t s;
    assert_int_equal(write_old_set(&s, f, &why, 0, 0), 0);
    assert_set_is(&s, f, NEW, NEW, NEW);
    assert_int_equal(why.renamed, 3);
    assert_int_equal(why.file, -1);
    /* three temporary files and one directory */
    print_message("fsync calls: got %d, expected 4\n", fsync_calls);
    assert_int_equal(fsync_calls, 4);
}

/* A full disk at the second or the third file's fsync, or a writer that
 * gives up on the third, comes before any rename: every file stays old. */
static void set_failure_before_the_renames_keeps_every_old_file(void **state)
{
    fixture_t *f = *state;
    struct {
        int fail_fsync, fail_writer, file, err;
        atomic_step_t step;
    } cases[] = {
        {2, 0, 1, EIO, ATOMIC_STEP_FSYNC},
        {3, 0, 2, EIO, ATOMIC_STEP_FSYNC},
        {0, 3, 2, ENOSPC, ATOMIC_STEP_WRITE},
    };
    size_t c;
    for (c = 0; c < sizeof(cases) / sizeof(cases[0]); c++) {
        atomic_set_fail_t why;
        set_t s;
        int r = write_old_set(&s, f, &why, cases[c].fail_fsync, cases[c].fail_writer);
        print_message("case %zu: file %d, %s -> %d, renamed %d\n", c, why.file,
                      atomic_step_name(why.step), r, why.renamed);
        assert_int_equal(r, -cases[c].err);
        assert_int_equal(why.file, cases[c].file);
        assert_int_equal(why.step, cases[c].step);
        assert_int_equal(why.renamed, 0);
        assert_set_is(&s, f, OLD, OLD, OLD); /* and no temporary file left */
    }
}

/* Replaces a set (the previous files holding old, or none when NULL) with
 * the fail1-th and fail2-th rename calls failing (0: none); the renames
 * that put files back count too. Returns what atomic_write_set_sys did. */
static int write_set_failing_renames(set_t *s, const fixture_t *f, const char *old, int fail1,
                                     int fail2, atomic_set_fail_t *why)
{
    atomic_sys_t sys = {NULL, NULL, NULL, counting_rename};
    int r;
    set_init(s, f, old);
    rename_calls = 0;
    fail_rename_call = fail1;
    fail_rename_call2 = fail2;
    r = atomic_write_set_sys(s->files, 3, 0644, why, &sys);
    print_message("renames %d and %d fail: -> %d, file %d, renamed %d, restored %d\n", fail1,
                  fail2, r, why->file, why->renamed, why->restored);
    return r;
}

/* The second or the third rename fails: the files renamed before it are
 * put back, every file is the previous one, and no temporary file or link
 * is left. */
static void set_failing_rename_puts_the_previous_files_back(void **state)
{
    fixture_t *f = *state;
    int fail;
    for (fail = 2; fail <= 3; fail++) {
        atomic_set_fail_t why;
        set_t s;
        assert_int_equal(write_set_failing_renames(&s, f, OLD, fail, 0, &why), -EIO);
        assert_int_equal(why.file, fail - 1);
        assert_int_equal(why.step, ATOMIC_STEP_RENAME);
        assert_int_equal(why.renamed, 0);
        assert_int_equal(why.restored, fail - 1);
        assert_set_is(&s, f, OLD, OLD, OLD);
    }
}

/* No previous set: a failing second rename removes the first new file,
 * leaving the directory as empty as it was. */
static void set_failing_rename_without_previous_files_leaves_none(void **state)
{
    fixture_t *f = *state;
    atomic_set_fail_t why;
    set_t s;
    assert_int_equal(write_set_failing_renames(&s, f, NULL, 2, 0, &why), -EIO);
    assert_int_equal(why.renamed, 0);
    assert_int_equal(why.restored, 1);
    assert_int_equal(count_entries(f->dir), 0);
}

/* The second rename fails and so does putting the first file back (the
 * third rename call): the first file is new, the others old, the result
 * says exactly that, and no temporary file or link is left. */
static void set_failing_rename_and_restore_reports_the_mixed_set(void **state)
{
    fixture_t *f = *state;
    atomic_set_fail_t why;
    set_t s;
    assert_int_equal(write_set_failing_renames(&s, f, OLD, 2, 3, &why), -EIO);
    assert_int_equal(why.file, 1);
    assert_int_equal(why.step, ATOMIC_STEP_RENAME);
    assert_int_equal(why.renamed, 1);
    assert_int_equal(why.restored, 0);
    assert_set_is(&s, f, NEW, OLD, OLD);
}

/* The directory's fsync fails after every rename: the set is new. */
static void set_directory_fsync_failure_comes_after_every_rename(void **state)
{
    fixture_t *f = *state;
    atomic_set_fail_t why;
    set_t s;
    assert_int_equal(write_old_set(&s, f, &why, 4, 0), -EIO);
    assert_int_equal(why.step, ATOMIC_STEP_FSYNC_DIR);
    assert_int_equal(why.renamed, 3);
    assert_set_is(&s, f, NEW, NEW, NEW);
}

/* A set into a missing directory fails at its first file, creating nothing;
 * an empty or oversized set is refused. */
static void set_bad_arguments_are_refused(void **state)
{
    fixture_t *f = *state;
    atomic_set_fail_t why;
    atomic_file_t many[ATOMIC_SET_MAX + 1];
    set_t s;
    set_init(&s, f, NULL);
    assert_int_equal(atomic_write_set(s.files, 0, &why), -EINVAL);
    assert_int_equal(why.step, ATOMIC_STEP_ARGUMENT);
    memset(many, 0, sizeof(many));
    assert_int_equal(atomic_write_set(many, ATOMIC_SET_MAX + 1, &why), -EINVAL);
    assert_int_equal(why.step, ATOMIC_STEP_ARGUMENT);
    s.files[1].path = ""; /* the second is bad: the first's temporary file is removed */
    assert_int_equal(atomic_write_set(s.files, 3, &why), -EINVAL);
    assert_int_equal(why.file, 1);
    assert_int_equal(why.step, ATOMIC_STEP_ARGUMENT);
    assert_int_equal(count_entries(f->dir), 0);
    s.files[1].path = s.files[0].path; /* one path twice is no set: refused, nothing made */
    assert_int_equal(atomic_write_set(s.files, 3, &why), -EINVAL);
    assert_int_equal(why.file, 1);
    assert_int_equal(why.step, ATOMIC_STEP_ARGUMENT);
    assert_int_equal(count_entries(f->dir), 0);
}

/* ---- real failures -------------------------------------------------------- */

static void missing_directory_fails_at_create(void **state)
{
    fixture_t *f = *state;
    char p[400];
    atomic_step_t step;
    int r;
    snprintf(p, sizeof(p), "%s/no-such-dir/camera.json", f->dir);
    r = atomic_write_file(p, write_new, NULL, &step);
    assert_int_equal(r, -ENOENT);
    assert_int_equal(step, ATOMIC_STEP_CREATE);
    assert_int_equal(count_entries(f->dir), 0);
}

static void rename_onto_a_directory_fails_and_removes_temp(void **state)
{
    fixture_t *f = *state;
    char inner[400];
    atomic_step_t step;
    int r;
    assert_int_equal(mkdir(f->path, 0755), 0);
    snprintf(inner, sizeof(inner), "%s/keep", f->path);
    put_file(inner, OLD); /* non-empty, so rename cannot replace it */
    r = atomic_write_file(f->path, write_new, NULL, &step);
    if (r != -EISDIR && r != -ENOTEMPTY && r != -EEXIST)
        fail_msg("got %d (%s), expected -EISDIR", r, strerror(-r));
    assert_int_equal(step, ATOMIC_STEP_RENAME);
    assert_file_is(inner, OLD);
    assert_int_equal(count_entries(f->dir), 1);
    unlink(inner);
}

/* A read-only directory. root ignores directory permissions, so as root
 * the attempt runs in a child that has given up root (uid/gid 65534). */
static void read_only_directory_keeps_old_file(void **state)
{
    fixture_t *f = *state;
    pid_t pid;
    int status;
    put_file(f->path, OLD);
    assert_int_equal(chmod(f->path, 0644), 0);
    assert_int_equal(chmod(f->dir, 0555), 0);
    pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        atomic_step_t step;
        int r;
        if (geteuid() == 0 && (setgid(65534) < 0 || setuid(65534) < 0))
            _exit(10);
        r = atomic_write_file(f->path, write_new, NULL, &step);
        if (r != -EACCES || step != ATOMIC_STEP_CREATE) {
            fprintf(stderr, "child: got %d (%s) at \"%s\", expected -EACCES at create\n", r,
                    strerror(-r), atomic_step_name(step));
            _exit(11);
        }
        _exit(0);
    }
    assert_int_equal(waitpid(pid, &status, 0), pid);
    chmod(f->dir, 0700);
    assert_true(WIFEXITED(status));
    assert_int_equal(WEXITSTATUS(status), 0);
    assert_file_is(f->path, OLD);
    assert_int_equal(count_entries(f->dir), 1);
}

static void bad_arguments_are_refused(void **state)
{
    fixture_t *f = *state;
    char p[400];
    atomic_step_t step;
    (void)f;
    assert_int_equal(atomic_write_file(NULL, write_new, NULL, &step), -EINVAL);
    assert_int_equal(step, ATOMIC_STEP_ARGUMENT);
    assert_int_equal(atomic_write_file("x.json", NULL, NULL, &step), -EINVAL);
    snprintf(p, sizeof(p), "%s/", f->dir);
    assert_int_equal(atomic_write_file(p, write_new, NULL, &step), -EISDIR);
    assert_string_equal(atomic_step_name(ATOMIC_STEP_FSYNC_DIR), "fsync the directory");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(writes_new_file_with_mode_0644_whatever_the_umask, setup,
                                        teardown),
        cmocka_unit_test_setup_teardown(replaces_existing_file, setup, teardown),
        cmocka_unit_test_setup_teardown(failing_writer_keeps_old_file, setup, teardown),
        cmocka_unit_test_setup_teardown(kernel_write_error_keeps_old_file, setup, teardown),
        cmocka_unit_test_setup_teardown(write_error_inside_the_writer_keeps_its_errno, setup,
                                        teardown),
        cmocka_unit_test_setup_teardown(writer_reason_stands_over_the_stream_error, setup,
                                        teardown),
        cmocka_unit_test(stream_error_is_the_write_errno),
        cmocka_unit_test(stream_error_is_not_a_later_calls_errno),
        cmocka_unit_test_setup_teardown(each_failing_system_call_keeps_old_file, setup, teardown),
        cmocka_unit_test_setup_teardown(directory_fsync_failure_is_reported_after_the_rename,
                                        setup, teardown),
        cmocka_unit_test_setup_teardown(missing_directory_fails_at_create, setup, teardown),
        cmocka_unit_test_setup_teardown(rename_onto_a_directory_fails_and_removes_temp, setup,
                                        teardown),
        cmocka_unit_test_setup_teardown(read_only_directory_keeps_old_file, setup, teardown),
        cmocka_unit_test_setup_teardown(bad_arguments_are_refused, setup, teardown),
        cmocka_unit_test_setup_teardown(set_replaces_all_files_and_syncs_the_directory_once, setup,
                                        teardown),
        cmocka_unit_test_setup_teardown(set_failure_before_the_renames_keeps_every_old_file,
                                        setup, teardown),
        cmocka_unit_test_setup_teardown(set_failing_rename_puts_the_previous_files_back, setup,
                                        teardown),
        cmocka_unit_test_setup_teardown(set_failing_rename_without_previous_files_leaves_none,
                                        setup, teardown),
        cmocka_unit_test_setup_teardown(set_failing_rename_and_restore_reports_the_mixed_set,
                                        setup, teardown),
        cmocka_unit_test_setup_teardown(set_directory_fsync_failure_comes_after_every_rename,
                                        setup, teardown),
        cmocka_unit_test_setup_teardown(set_bad_arguments_are_refused, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
