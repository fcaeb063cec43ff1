/*
 * test_config_roundtrip.c: what fuzz_config found (tests/fuzz/regress/
 * fuzz_config/): a value set on the command line (cfg_set) that a config
 * file cannot hold, such as "/dev/video0\nsource = replay", was taken, and
 * --print-config then wrote a file that reads back as other settings (here
 * a second key). cfg_set now refuses such values by name, and every value
 * it takes survives cfg_print and cfg_load unchanged.
 */
#include "testutil.h"

#include <string.h>
#include <unistd.h>

#include "config.h"

/* cfg_print of c, read back with cfg_load into back: 0 or -1 (err says). */
static int print_and_reload(cfg_t *back, const cfg_t *c, char *err, size_t err_size)
{
    char path[] = "/tmp/rectcal-cfgrt-XXXXXX";
    int fd = mkstemp(path), rc;
    FILE *f;
    assert_true(fd >= 0);
    f = fdopen(fd, "w");
    assert_non_null(f);
    cfg_print(c, f);
    assert_int_equal(fclose(f), 0);
    cfg_defaults(back);
    rc = cfg_load(back, path, err, err_size);
    unlink(path);
    return rc;
}

static void values_a_file_cannot_hold_are_refused_by_name(void **state)
{
    static const char *const bad[] = {
        "/dev/video0\nsource = replay", /* a line break: a second line, another key */
        "cam\r",                        /* CR: the reader trims it */
        "tab\x01here",                  /* any other control character */
        " padded",                      /* blanks at the ends are trimmed */
        "padded\t",
        "#first",                       /* '#' at the start or after a blank: a comment */
        "name #tag",
    };
    cfg_t c;
    char err[512];
    size_t i;
    (void)state;
    for (i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
        cfg_defaults(&c);
        err[0] = '\0';
        if (cfg_set(&c, "camera_name", bad[i], "command line", 0, err, sizeof(err)) == 0)
            fail_msg("value %zu taken: '%s'", i, bad[i]);
        printf("refused value %zu: %s\n", i, err);
        assert_non_null(strstr(err, "command line: camera_name: the value"));
        assert_string_equal(c.camera_name, "camera"); /* unchanged */
    }
}

static void values_it_takes_read_back_the_same(void **state)
{
    static const char *const good[] = {"/dev/v4l/by-id/usb-Cam_#1-video-index0", "a\tb",
                                       "x#y", "ünïcode-name", "-"};
    cfg_t c, back;
    char err[512];
    size_t i;
    (void)state;
    for (i = 0; i < sizeof(good) / sizeof(good[0]); i++) {
        cfg_defaults(&c);
        if (cfg_set(&c, "device", good[i], "command line", 0, err, sizeof(err)) != 0)
            fail_msg("value '%s' refused: %s", good[i], err);
        assert_int_equal(cfg_set(&c, "camera_name", good[i], "command line", 0, err,
                                 sizeof(err)), 0);
        if (print_and_reload(&back, &c, err, sizeof(err)) != 0)
            fail_msg("printed config with '%s' does not load: %s", good[i], err);
        assert_string_equal(back.device, good[i]);
        assert_string_equal(back.camera_name, good[i]);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(values_a_file_cannot_hold_are_refused_by_name),
        cmocka_unit_test(values_it_takes_read_back_the_same),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
