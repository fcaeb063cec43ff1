/*
 * test_dlog.c: the daemon's log lines: "rectcald: ..." with the level
 * named (info unnamed), levels above the threshold dropped, and when
 * stderr is the journal's stream ($JOURNAL_STREAM = its device:inode) the
 * syslog priority prefix "<N>" instead, so journalctl keeps the level.
 */
#include "testutil.h"

#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "dlog.h"

static char *read_all(FILE *f)
{
    static char buf[1024];
    size_t n;
    rewind(f);
    n = fread(buf, 1, sizeof(buf) - 1, f);
    buf[n] = '\0';
    return buf;
}

static void lines_name_their_level_and_respect_the_threshold(void **state)
{
    FILE *f = tmpfile();
    (void)state;
    unsetenv("JOURNAL_STREAM");
    dlog_init(f, DLOG_INFO);
    dlog(DLOG_ERROR, "cannot %s", "write");
    dlog(DLOG_WARNING, "frame %d skipped", 3);
    dlog(DLOG_INFO, "view 1 of 3 accepted");
    dlog(DLOG_DEBUG, "not shown");
    assert_string_equal(read_all(f), "rectcald: error: cannot write\n"
                                     "rectcald: warning: frame 3 skipped\n"
                                     "rectcald: view 1 of 3 accepted\n");
    assert_false(dlog_enabled(DLOG_DEBUG));
    dlog_set_level(DLOG_DEBUG);
    assert_true(dlog_enabled(DLOG_DEBUG));
    assert_string_equal(dlog_level_name(DLOG_WARNING), "warning");
    assert_string_equal(dlog_level_name((dlog_level_t)99), "unknown");
    dlog_init(stderr, DLOG_INFO);
    fclose(f);
}

static void the_journal_gets_syslog_priorities(void **state)
{
    FILE *f = tmpfile();
    struct stat st;
    char js[64];
    (void)state;
    assert_int_equal(fstat(fileno(f), &st), 0);
    snprintf(js, sizeof(js), "%llu:%llu", (unsigned long long)st.st_dev,
             (unsigned long long)st.st_ino);
    setenv("JOURNAL_STREAM", js, 1);
    dlog_init(f, DLOG_DEBUG);
    dlog(DLOG_ERROR, "e");
    dlog(DLOG_WARNING, "w");
    dlog(DLOG_INFO, "i");
    dlog(DLOG_DEBUG, "d");
    assert_string_equal(read_all(f), "<3>e\n<4>w\n<6>i\n<7>d\n");
    /* another stream (a terminal, a pipe) is not the journal */
    setenv("JOURNAL_STREAM", "1:2", 1);
    dlog_init(f, DLOG_INFO);
    dlog(DLOG_INFO, "x");
    assert_non_null(strstr(read_all(f), "rectcald: x\n"));
    unsetenv("JOURNAL_STREAM");
    dlog_init(stderr, DLOG_INFO);
    fclose(f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(lines_name_their_level_and_respect_the_threshold),
        cmocka_unit_test(the_journal_gets_syslog_priorities),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
