/*
 * test_config.c: rectcald's config file: every documented default is a
 * value the parser takes; good files set what they say; every bad key or
 * value is refused with the file and line named; --print-config output
 * reads back to the same settings; and the strict number reader under it.
 */
#include "testutil.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cnum.h"
#include "config.h"
#include "session.h"

static char g_dir[64];

static int setup_dir(void **state)
{
    (void)state;
    return tu_make_tmpdir(g_dir, sizeof(g_dir), "cfg");
}

static int remove_dir(void **state)
{
    (void)state;
    return tu_remove_tree(g_dir);
}

/* Writes text to a file in the test directory; returns its path. */
static const char *write_file(const char *name, const char *text, size_t len)
{
    static char path[128];
    FILE *f;
    snprintf(path, sizeof(path), "%s/%s", g_dir, name);
    f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(text, 1, len, f), len);
    fclose(f);
    return path;
}

static void every_default_is_a_value_the_parser_accepts(void **state)
{
    cfg_t c;
    char err[512];
    int k;
    (void)state;
    cfg_defaults(&c);
    for (k = 0; k < CFG_KEY_COUNT; k++)
        if (cfg_set(&c, cfg_key_name((cfg_key_t)k), cfg_key_default((cfg_key_t)k), "default",
                    0, err, sizeof(err)) != 0)
            fail_msg("default of %s refused: %s", cfg_key_name((cfg_key_t)k), err);
    assert_int_equal(cfg_check(&c, err, sizeof(err)), 0);
}

static void defaults_are_the_documented_ones(void **state)
{
    cfg_t c;
    (void)state;
    cfg_defaults(&c);
    assert_int_equal(c.source, CFG_SOURCE_V4L2);
    assert_string_equal(c.device, "/dev/video0");
    assert_near(c.timeout, 120, 0, "timeout (DESIGN.md: default 120 s)");
    assert_int_equal(c.oneshot, 0);
    assert_int_equal(c.views, 3);
    assert_int_equal(c.width, 0);
    assert_int_equal(c.format, -1);
    assert_string_equal(c.camera_id, "");
    assert_near(c.pixel_ratio, 1, 0, "pixel_ratio");
    assert_near(c.aspect, 0, 0, "aspect unknown");
    assert_string_equal(c.control_socket, "auto");
}

/* The solver's two checks whose cost grows with the views default to the
 * library's own defaults, and the session's calib params carry what the
 * file says. */
static void the_solver_checks_default_to_the_librarys_and_reach_the_session(void **state)
{
    static const char text[] = "drop_view_ratio = 2.5\njackknife_min_views = 0\n";
    const rectcal_calib_params_t lib = rectcal_calib_params_default();
    const char *path = write_file("checks.conf", text, sizeof(text) - 1);
    ses_params_t p;
    cfg_t c;
    char err[512] = "";
    (void)state;
    cfg_defaults(&c);
    assert_near(c.drop_view_ratio, lib.drop_view_ratio, 0, "drop_view_ratio default");
    assert_int_equal(c.jackknife_min_views, lib.jackknife_min_views);
    ses_params_from_cfg(&p, &c);
    assert_near(p.calib.drop_view_ratio, lib.drop_view_ratio, 0, "session's drop_view_ratio");
    assert_int_equal(p.calib.jackknife_min_views, lib.jackknife_min_views);

    if (cfg_load(&c, path, err, sizeof(err)) != 0)
        fail_msg("refused: %s", err);
    assert_near(c.drop_view_ratio, 2.5, 0, "drop_view_ratio from the file");
    assert_int_equal(c.jackknife_min_views, 0);
    assert_int_equal(c.origin_line[CFG_KEY_jackknife_min_views], 2);
    assert_int_equal(cfg_check(&c, err, sizeof(err)), 0);
    ses_params_from_cfg(&p, &c);
    assert_near(p.calib.drop_view_ratio, 2.5, 0, "session's drop_view_ratio from the file");
    assert_int_equal(p.calib.jackknife_min_views, 0);

    cfg_defaults(&c);
    assert_int_equal(cfg_set(&c, "jackknife_min_views", "3", "--set", 0, err, sizeof(err)), 0);
    assert_int_equal(c.jackknife_min_views, 3);
    assert_int_equal(cfg_set(&c, "jackknife_min_views", "32", "--set", 0, err, sizeof(err)), 0);
    assert_int_equal(c.jackknife_min_views, 32);
    assert_int_equal(cfg_set(&c, "drop_view_ratio", "0", "--set", 0, err, sizeof(err)), 0);
    assert_near(c.drop_view_ratio, 0, 0, "drop_view_ratio 0 (off)");
}

/* A file written before the two keys existed loads as it did: the keys
 * at their defaults, unset. */
static void a_file_without_the_solver_check_keys_loads_unchanged(void **state)
{
    static const char text[] = "views = 4\nmax_views = 9\ntarget_sigma_f = 0.005\n";
    const char *path = write_file("old.conf", text, sizeof(text) - 1);
    cfg_t c;
    char err[512] = "";
    (void)state;
    cfg_defaults(&c);
    if (cfg_load(&c, path, err, sizeof(err)) != 0)
        fail_msg("refused: %s", err);
    assert_int_equal(cfg_check(&c, err, sizeof(err)), 0);
    assert_near(c.drop_view_ratio, 5, 0, "drop_view_ratio");
    assert_int_equal(c.jackknife_min_views, 5);
    assert_null(c.origin[CFG_KEY_drop_view_ratio]);
    assert_null(c.origin[CFG_KEY_jackknife_min_views]);
}

static void a_good_file_sets_its_keys_and_remembers_the_lines(void **state)
{
    static const char text[] = "# rectcald test config\n"
                               "\n"
                               "source = replay\n"
                               "replay=/data/set one  \n"
                               "   views = 4   # four views\n"
                               "max_views = 9\n"
                               "timeout = 2.5e1\n"
                               "oneshot = yes\n"
                               "pixel_ratio = unknown\n"
                               "format = MJPG\n"
                               "output = out/cam#1\n"
                               "polarity = dark-on-bright\n"
                               "log_level = debug\n"
                               "control_socket = none\n"
                               "target_sigma_f = 0.005\n";
    const char *path = write_file("good.conf", text, sizeof(text) - 1);
    cfg_t c;
    char err[512] = "";
    (void)state;
    cfg_defaults(&c);
    if (cfg_load(&c, path, err, sizeof(err)) != 0)
        fail_msg("refused: %s", err);
    assert_int_equal(c.source, CFG_SOURCE_REPLAY);
    assert_string_equal(c.replay, "/data/set one");
    assert_int_equal(c.views, 4);
    assert_int_equal(c.max_views, 9);
    assert_near(c.timeout, 25, 0, "timeout");
    assert_int_equal(c.oneshot, 1);
    assert_near(c.pixel_ratio, 0, 0, "unknown pixel ratio reads as 0");
    assert_string_equal(cfg_choice_name(CFG_KEY_format, c.format), "MJPG");
    assert_string_equal(c.output, "out/cam#1"); /* '#' not after a blank is data */
    assert_string_equal(cfg_choice_name(CFG_KEY_polarity, c.polarity), "dark-on-bright");
    assert_string_equal(c.control_socket, "");
    assert_near(c.target_sigma_f, 0.005, 0, "target_sigma_f");
    assert_int_equal(c.origin_line[CFG_KEY_views], 5);
    assert_string_equal(c.origin[CFG_KEY_views], path);
    assert_null(c.origin[CFG_KEY_device]);
    assert_int_equal(cfg_check(&c, err, sizeof(err)), 0);
}

/* rectcald's polarity names are the long ones; the short forms of
 * `rectcal --polarity` mean the same, and the file prints the long name. */
static void polarity_takes_the_tools_short_forms(void **state)
{
    static const char *const forms[][2] = {{"bright", "bright-on-dark"},
                                           {"dark", "dark-on-bright"},
                                           {"bright-on-dark", "bright-on-dark"},
                                           {"dark-on-bright", "dark-on-bright"}};
    size_t i;
    (void)state;
    for (i = 0; i < sizeof(forms) / sizeof(forms[0]); i++) {
        char text[64], err[512] = "";
        const char *path;
        cfg_t c;
        int n = snprintf(text, sizeof(text), "polarity = %s\n", forms[i][0]);
        path = write_file("polarity.conf", text, (size_t)n);
        cfg_defaults(&c);
        if (cfg_load(&c, path, err, sizeof(err)) != 0)
            fail_msg("polarity = %s refused: %s", forms[i][0], err);
        assert_string_equal(cfg_choice_name(CFG_KEY_polarity, c.polarity), forms[i][1]);
    }
}

static void the_command_line_overrides_the_file(void **state)
{
    static const char text[] = "views = 5\ntimeout = 60\n";
    const char *path = write_file("override.conf", text, sizeof(text) - 1);
    cfg_t c;
    char err[512];
    (void)state;
    cfg_defaults(&c);
    assert_int_equal(cfg_load(&c, path, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&c, "timeout", "7", "--timeout", 0, err, sizeof(err)), 0);
    assert_near(c.timeout, 7, 0, "timeout from the command line");
    assert_int_equal(c.views, 5);
    assert_string_equal(c.origin[CFG_KEY_timeout], "--timeout");
}

typedef struct {
    const char *text;
    int line;           /* the line the message must name */
    const char *phrase; /* and a phrase it must contain */
} bad_case_t;

static void every_bad_line_is_an_error_naming_file_and_line(void **state)
{
    static const bad_case_t cases[] = {
        {"views = 3\nvoews = 4\n", 2, "unknown key 'voews'"},
        {"views 3\n", 1, "expected 'key = value'"},
        {"\n\ntimeout = nan\n", 3, "timeout: 'nan' is not a decimal number"},
        {"timeout = inf\n", 1, "'inf'"},
        {"timeout = 0x10\n", 1, "'0x10'"},
        {"timeout = 1,5\n", 1, "'1,5'"},
        {"timeout = 12s\n", 1, "'12s'"},
        {"timeout = 0\n", 1, "from 0.001 to 604800"},
        {"timeout =\n", 1, "timeout: '' is not"},
        {"views = 2.5\n", 1, "views: '2.5' is not a whole number from 2 to 32"},
        {"views = 33\n", 1, "from 2 to 32"},
        {"views = 99999999999999999999\n", 1, "not a whole number"},
        {"oneshot = maybe\n", 1, "oneshot: 'maybe' is not yes or no"},
        {"source = usb\n", 1, "source: 'usb' is not one of v4l2, libcamera, replay"},
        {"format = RGB3\n", 1, "is not one of auto, GREY, YUYV, NV12, MJPG"},
        {"device =\n", 1, "device needs a value"},
        {"views = 3\nviews = 4\n", 2, "views is already set on line 1"},
        {"Views = 3\n", 1, "is not a key"},
        {"= 3\n", 1, "is not a key"},
        {"pixel_ratio = -1\n", 1, "pixel_ratio: '-1'"},
        {"width = 640x480\n", 1, "width: '640x480'"},
        {"views = 5\njackknife_min_views = 1\n", 2,
         "jackknife_min_views: '1' is not a whole number from 3 to 32 or 0"},
        {"jackknife_min_views = 2\n", 1, "from 3 to 32 or 0"},
        {"jackknife_min_views = 33\n", 1, "jackknife_min_views: '33'"},
        {"jackknife_min_views = -1\n", 1, "jackknife_min_views: '-1'"},
        {"jackknife_min_views = 5.5\n", 1, "jackknife_min_views: '5.5'"},
        {"jackknife_min_views = off\n", 1, "jackknife_min_views: 'off'"},
        {"\ndrop_view_ratio = -1\n", 2,
         "drop_view_ratio: '-1' is not a decimal number from 0 to 1e+06"},
        {"drop_view_ratio = nan\n", 1, "drop_view_ratio: 'nan'"},
        {"drop_view_ratio = 1e7\n", 1, "drop_view_ratio: '1e7'"},
        {"drop_view_ratio = never\n", 1, "drop_view_ratio: 'never'"},
    };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
        const char *path = write_file("bad.conf", cases[i].text, strlen(cases[i].text));
        char want[256], err[512] = "";
        cfg_t c;
        cfg_defaults(&c);
        if (cfg_load(&c, path, err, sizeof(err)) == 0)
            fail_msg("case %zu accepted: %s", i, cases[i].text);
        snprintf(want, sizeof(want), "%s:%d: ", path, cases[i].line);
        if (strncmp(err, want, strlen(want)) != 0 || !strstr(err, cases[i].phrase))
            fail_msg("case %zu: got \"%s\", expected \"%s...%s\"", i, err, want, cases[i].phrase);
        print_message("refused as expected: %s\n", err);
    }
}

static void binary_and_overlong_lines_are_refused(void **state)
{
    static const char nul[] = "views = 3\nvie\0ws = 4\n";
    char *big = malloc(3000);
    const char *path;
    char err[512] = "";
    cfg_t c;
    (void)state;
    path = write_file("nul.conf", nul, sizeof(nul) - 1);
    cfg_defaults(&c);
    assert_int_equal(cfg_load(&c, path, err, sizeof(err)), -1);
    assert_non_null(strstr(err, ":2: NUL byte"));

    memset(big, 'a', 2999);
    memcpy(big, "output = ", 9);
    path = write_file("long.conf", big, 2999);
    cfg_defaults(&c);
    assert_int_equal(cfg_load(&c, path, err, sizeof(err)), -1);
    assert_non_null(strstr(err, ":1: line longer than"));
    free(big);
}

static void a_missing_file_is_an_error_naming_it(void **state)
{
    cfg_t c;
    char err[512] = "";
    (void)state;
    cfg_defaults(&c);
    assert_int_equal(cfg_load(&c, "/nonexistent/rectcald.conf", err, sizeof(err)), -1);
    assert_non_null(strstr(err, "/nonexistent/rectcald.conf: cannot read the config file"));
    assert_int_equal(cfg_load(&c, g_dir, err, sizeof(err)), -1); /* a directory */
    assert_non_null(strstr(err, ": not a regular file"));
}

static void keys_are_checked_against_each_other(void **state)
{
    cfg_t c;
    char err[512] = "";
    (void)state;
    cfg_defaults(&c);
    assert_int_equal(cfg_set(&c, "views", "10", "--views", 0, err, sizeof(err)), 0);
    assert_int_equal(cfg_check(&c, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "max_views (8) is smaller than views (10)"));

    cfg_defaults(&c);
    assert_int_equal(cfg_set(&c, "source", "replay", "test.conf", 4, err, sizeof(err)), 0);
    assert_int_equal(cfg_check(&c, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "test.conf:4: source is replay but no replay directory"));

    cfg_defaults(&c);
    assert_int_equal(cfg_set(&c, "pixel_ratio", "unknown", "x.conf", 2, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&c, "views", "2", "x.conf", 3, err, sizeof(err)), 0);
    assert_int_equal(cfg_check(&c, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "unknown pixel ratio needs views = 3"));

    cfg_defaults(&c);
    assert_int_equal(cfg_set(&c, "target_sigma_f", "0.01", "x.conf", 5, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&c, "method", "paper", "x.conf", 6, err, sizeof(err)), 0);
    assert_int_equal(cfg_check(&c, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "x.conf:5: target_sigma_f needs method = refined"));

    cfg_defaults(&c);
    assert_int_equal(cfg_set(&c, "width", "640", "x.conf", 2, err, sizeof(err)), 0);
    assert_int_equal(cfg_check(&c, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "x.conf:2: give both width and height"));
}

static void a_replay_directory_does_not_choose_the_source_and_is_warned_about(void **state)
{
    static const char alone[] = "replay = /rec\n";
    static const char beside[] = "source = v4l2\nreplay = /rec\n";
    static const char after[] = "replay = /rec\nsource = libcamera\n";
    static const char played[] = "replay = /rec\nsource = replay\n";
    cfg_t c;
    char err[1024] = "", msg[1024] = "";
    (void)state;
    /* a file that names a recording and no source keeps the camera, as it
     * always did (a stale replay line must not turn a camera's boot into a
     * playback), but says so */
    cfg_defaults(&c);
    assert_int_equal(cfg_load(&c, write_file("alone.conf", alone, sizeof(alone) - 1), err,
                              sizeof(err)), 0);
    assert_int_equal(c.source, CFG_SOURCE_V4L2);
    assert_null(c.origin[CFG_KEY_source]);
    assert_int_equal(cfg_check(&c, err, sizeof(err)), 0);
    assert_int_equal(cfg_replay_ignored(&c, msg, sizeof(msg)), 1);
    assert_non_null(strstr(msg, "alone.conf:1: replay = /rec ignored: source is v4l2 (the "
                                "default); set source = replay to play the recording"));
    /* the command line may choose another source over the file's recording: no warning */
    assert_int_equal(cfg_set(&c, "source", "v4l2", "--device", 0, err, sizeof(err)), 0);
    assert_int_equal(cfg_check(&c, err, sizeof(err)), 0);
    assert_int_equal(cfg_replay_ignored(&c, msg, sizeof(msg)), 0);

    /* beside another source chosen in the file, before or after it: the
     * same warning, naming both lines (a config that loaded before loads) */
    cfg_defaults(&c);
    assert_int_equal(cfg_load(&c, write_file("beside.conf", beside, sizeof(beside) - 1), err,
                              sizeof(err)), 0);
    assert_int_equal(cfg_check(&c, err, sizeof(err)), 0);
    assert_int_equal(cfg_replay_ignored(&c, msg, sizeof(msg)), 1);
    assert_non_null(strstr(msg, "beside.conf:2: replay = /rec ignored: source is v4l2 ("));
    assert_non_null(strstr(msg, "beside.conf:1); set source = replay to play the recording"));
    cfg_defaults(&c);
    assert_int_equal(cfg_load(&c, write_file("after.conf", after, sizeof(after) - 1), err,
                              sizeof(err)), 0);
    assert_int_equal(cfg_check(&c, err, sizeof(err)), 0);
    assert_int_equal(c.source, CFG_SOURCE_LIBCAMERA);
    assert_int_equal(cfg_replay_ignored(&c, msg, sizeof(msg)), 1);
    assert_non_null(strstr(msg, "after.conf:1: replay = /rec ignored: source is libcamera ("));
    assert_non_null(strstr(msg, "after.conf:2); set source = replay"));
    /* source = replay plays it, in either order */
    cfg_defaults(&c);
    assert_int_equal(cfg_load(&c, write_file("played.conf", played, sizeof(played) - 1), err,
                              sizeof(err)), 0);
    assert_int_equal(c.source, CFG_SOURCE_REPLAY);
    assert_int_equal(cfg_replay_ignored(&c, msg, sizeof(msg)), 0);

    /* on the command line alone: --set replay=DIR does not choose the source either */
    cfg_defaults(&c);
    assert_int_equal(cfg_set(&c, "replay", "/rec", "--set", 0, err, sizeof(err)), 0);
    assert_int_equal(c.source, CFG_SOURCE_V4L2);
    assert_int_equal(cfg_replay_ignored(&c, msg, sizeof(msg)), 1);
    assert_non_null(strstr(msg, "--set: replay = /rec ignored: source is v4l2 (the default)"));
    assert_int_equal(cfg_set(&c, "source", "v4l2", "--device", 0, err, sizeof(err)), 0);
    assert_int_equal(cfg_replay_ignored(&c, msg, sizeof(msg)), 1);
    assert_non_null(strstr(msg, "--set: replay = /rec ignored: source is v4l2 (--device)"));
    /* and "none" names no recording */
    cfg_defaults(&c);
    assert_int_equal(cfg_set(&c, "replay", "none", "x.conf", 1, err, sizeof(err)), 0);
    assert_int_equal(c.source, CFG_SOURCE_V4L2);
    assert_int_equal(cfg_check(&c, err, sizeof(err)), 0);
    assert_int_equal(cfg_replay_ignored(&c, msg, sizeof(msg)), 0);
}

static void paths_that_would_fail_at_run_time_are_refused_up_front(void **state)
{
    char path[600], err[1024] = "";
    size_t n;
    cfg_t c;
    (void)state;
    cfg_defaults(&c);
    snprintf(path, sizeof(path), "%s/camera", g_dir);
    assert_int_equal(cfg_set(&c, "output", path, "--output", 0, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&c, "control_socket", "none", "--control", 0, err, sizeof(err)), 0);
    if (cfg_check_paths(&c, 1, err, sizeof(err)) != 0)
        fail_msg("a writable directory refused: %s", err);

    /* the output's directory is missing, or a file */
    snprintf(path, sizeof(path), "%s/nodir/camera", g_dir);
    assert_int_equal(cfg_set(&c, "output", path, "x.conf", 7, err, sizeof(err)), 0);
    assert_int_equal(cfg_check_paths(&c, 1, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "x.conf:7: output: the calibration files cannot be created in "));
    assert_non_null(strstr(err, "/nodir: No such file or directory; create the directory first, "
                                "or check the path"));
    write_file("plain", "x", 1);
    snprintf(path, sizeof(path), "%s/plain/camera", g_dir);
    assert_int_equal(cfg_set(&c, "output", path, "--output", 0, err, sizeof(err)), 0);
    assert_int_equal(cfg_check_paths(&c, 1, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "/plain: Not a directory; create the directory first"));
    /* a bare name writes in the working directory, which is writable here */
    assert_int_equal(cfg_set(&c, "output", "camera", "--output", 0, err, sizeof(err)), 0);
    assert_int_equal(cfg_check_paths(&c, 1, err, sizeof(err)), 0);

    /* a V4L2 device that is there must be a device node; one not there is waited for */
    assert_int_equal(cfg_set(&c, "output", "camera", "--output", 0, err, sizeof(err)), 0);
    snprintf(path, sizeof(path), "%s/plain", g_dir);
    assert_int_equal(cfg_set(&c, "device", path, "x.conf", 3, err, sizeof(err)), 0);
    assert_int_equal(cfg_check_paths(&c, 1, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "x.conf:3: device: "));
    assert_non_null(strstr(err, "/plain is a regular file, not a device node: give the camera's "));
    assert_int_equal(cfg_set(&c, "device", g_dir, "x.conf", 3, err, sizeof(err)), 0);
    assert_int_equal(cfg_check_paths(&c, 1, err, sizeof(err)), -1);
    assert_non_null(strstr(err, " is a directory, not a device node"));
    snprintf(path, sizeof(path), "%s/video9", g_dir);
    assert_int_equal(cfg_set(&c, "device", path, "x.conf", 3, err, sizeof(err)), 0);
    assert_int_equal(cfg_check_paths(&c, 1, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&c, "device", "/dev/null", "x.conf", 3, err, sizeof(err)), 0);
    assert_int_equal(cfg_check_paths(&c, 1, err, sizeof(err)), 0); /* a node: open refuses it */
    /* (another source does not look at it) */
    snprintf(path, sizeof(path), "%s/plain", g_dir);
    assert_int_equal(cfg_set(&c, "device", path, "x.conf", 3, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&c, "source", "libcamera", "x.conf", 4, err, sizeof(err)), 0);
    assert_int_equal(cfg_check_paths(&c, 1, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&c, "source", "v4l2", "x.conf", 4, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&c, "device", "/dev/null", "x.conf", 3, err, sizeof(err)), 0);

    /* the control socket: 107 bytes fit sun_path, 108 do not; its directory must exist */
    snprintf(path, sizeof(path), "%s/", g_dir);
    n = strlen(path);
    while (n < 107)
        path[n++] = 's';
    path[n] = '\0';
    assert_int_equal(cfg_set(&c, "control_socket", path, "--control", 0, err, sizeof(err)), 0);
    if (cfg_check_paths(&c, 1, err, sizeof(err)) != 0)
        fail_msg("a 107-byte socket path refused: %s", err);
    path[n++] = 's';
    path[n] = '\0';
    assert_int_equal(cfg_set(&c, "control_socket", path, "--control", 0, err, sizeof(err)), 0);
    assert_int_equal(cfg_check_paths(&c, 1, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "--control: control_socket: "));
    assert_non_null(strstr(err, " is 108 bytes, longer than the 107 a Unix socket's path can "
                                "hold; give a shorter path"));
    snprintf(path, sizeof(path), "%s/nodir/control", g_dir);
    assert_int_equal(cfg_set(&c, "control_socket", path, "--control", 0, err, sizeof(err)), 0);
    assert_int_equal(cfg_check_paths(&c, 1, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "--control: control_socket: the socket cannot be created in "));
    assert_non_null(strstr(err, "/nodir: No such file or directory; create the directory first"));
    /* auto: $RUNTIME_DIRECTORY/control under systemd */
    assert_int_equal(cfg_set(&c, "control_socket", "auto", "--control", 0, err, sizeof(err)), 0);
    snprintf(path, sizeof(path), "%s/gone", g_dir);
    setenv("RUNTIME_DIRECTORY", path, 1);
    assert_int_equal(cfg_check_paths(&c, 1, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "/gone: No such file or directory"));
    setenv("RUNTIME_DIRECTORY", g_dir, 1);
    assert_int_equal(cfg_check_paths(&c, 1, err, sizeof(err)), 0);
    unsetenv("RUNTIME_DIRECTORY");
}

static void at_check_config_a_missing_directory_is_a_warning(void **state)
{
    char path[600], hint[700], err[8192] = "", *nl;
    cfg_t c;
    (void)state;
    /* both directories missing (as on a fresh install, before systemd made
     * StateDirectory and RuntimeDirectory): two warnings, one per line */
    cfg_defaults(&c);
    snprintf(path, sizeof(path), "%s/state/camera", g_dir);
    assert_int_equal(cfg_set(&c, "output", path, "x.conf", 7, err, sizeof(err)), 0);
    snprintf(path, sizeof(path), "%s/run/control", g_dir);
    assert_int_equal(cfg_set(&c, "control_socket", path, "x.conf", 8, err, sizeof(err)), 0);
    assert_int_equal(cfg_check_paths(&c, 0, err, sizeof(err)), 2);
    nl = strchr(err, '\n');
    assert_non_null(nl);
    *nl = '\0';
    assert_non_null(strstr(err, "x.conf:7: output: the calibration files cannot be created in "));
    assert_non_null(strstr(err, "/state: No such file or directory; rectcald will refuse to start "
                                "(exit 2) unless the directory exists and takes new files by then "
                                "(the units' StateDirectory= makes /var/lib/rectcald when they "
                                "start); create the directory first"));
    assert_null(strchr(nl + 1, '\n'));
    assert_non_null(strstr(nl + 1, "x.conf:8: control_socket: the socket cannot be created in "));
    assert_non_null(strstr(nl + 1, "/run: No such file or directory; rectcald will refuse to "
                                   "start (exit 2) unless the directory exists and takes new files "
                                   "by then (rectcald.service's RuntimeDirectory= makes "
                                   "/run/rectcald when it starts)"));
    /* only the socket's */
    snprintf(path, sizeof(path), "%s/camera", g_dir);
    assert_int_equal(cfg_set(&c, "output", path, "x.conf", 7, err, sizeof(err)), 0);
    assert_int_equal(cfg_check_paths(&c, 0, err, sizeof(err)), 1);
    assert_non_null(strstr(err, "x.conf:8: control_socket: "));
    assert_null(strchr(err, '\n'));
    /* what no directory made at start can cure stays an error at the check */
    snprintf(path, sizeof(path), "%s/state/camera", g_dir);
    assert_int_equal(cfg_set(&c, "output", path, "x.conf", 7, err, sizeof(err)), 0);
    write_file("plain2", "x", 1);
    snprintf(path, sizeof(path), "%s/plain2", g_dir);
    assert_int_equal(cfg_set(&c, "device", path, "x.conf", 3, err, sizeof(err)), 0);
    assert_int_equal(cfg_check_paths(&c, 0, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "x.conf:3: device: "));
    assert_null(strstr(err, "output"));
    assert_int_equal(cfg_set(&c, "device", "/dev/video9", "x.conf", 3, err, sizeof(err)), 0);
    memset(path, 's', 200);
    memcpy(path, "/tmp/", 5);
    path[200] = '\0';
    assert_int_equal(cfg_set(&c, "control_socket", path, "x.conf", 8, err, sizeof(err)), 0);
    assert_int_equal(cfg_check_paths(&c, 0, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "x.conf:8: control_socket: /tmp/sss"));
    assert_non_null(strstr(err, " is 200 bytes, longer than the 107"));
    assert_null(strstr(err, "output"));

    /* EROFS under systemd names the drop-in to add; elsewhere nothing */
    unsetenv("INVOCATION_ID");
    assert_int_equal(cfg_systemd_hint(EROFS, "/srv/cal/camera", hint, sizeof(hint)), 0);
    assert_string_equal(hint, "");
    setenv("INVOCATION_ID", "0123456789abcdef", 1);
    assert_int_equal(cfg_systemd_hint(ENOENT, "/srv/cal/camera", hint, sizeof(hint)), 0);
    assert_string_equal(hint, "");
    assert_int_equal(cfg_systemd_hint(EROFS, "/srv/cal/camera", hint, sizeof(hint)), 1);
    assert_string_equal(hint, " (under systemd: systemctl edit rectcald and add "
                              "ReadWritePaths=/srv/cal)");
    unsetenv("INVOCATION_ID");
}

/* The printout without the "(set by ...)" comments, which differ. */
static char *print_plain(const cfg_t *c)
{
    char *buf = NULL, *line, *out, *save = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    cfg_print(c, f);
    fclose(f);
    out = calloc(1, len + 1);
    for (line = strtok_r(buf, "\n", &save); line; line = strtok_r(NULL, "\n", &save))
        if (strncmp(line, "# (set by", 9) != 0)
            strcat(strcat(out, line), "\n");
    free(buf);
    return out;
}

static void printed_config_reads_back_to_the_same_settings(void **state)
{
    static const char text[] = "source = libcamera\ncamera_id = /base/soc/i2c0mux/imx219@10\n"
                               "width = 1280\nheight = 720\nviews = 5\nmax_views = 12\n"
                               "min_tilt_deg = 22.5\naspect = 1.4142135623730951\n"
                               "stats = on\nfps = auto\njackknife_min_views = 0\n"
                               "drop_view_ratio = 7.25\n";
    const char *path = write_file("rt.conf", text, sizeof(text) - 1);
    char *buf = NULL, *a, *b, err[512] = "";
    size_t len = 0;
    cfg_t c1, c2;
    FILE *f;
    (void)state;
    cfg_defaults(&c1);
    assert_int_equal(cfg_load(&c1, path, err, sizeof(err)), 0);
    f = open_memstream(&buf, &len);
    cfg_print(&c1, f);
    fclose(f);
    path = write_file("printed.conf", buf, len);
    cfg_defaults(&c2);
    if (cfg_load(&c2, path, err, sizeof(err)) != 0)
        fail_msg("printed config refused: %s", err);
    a = print_plain(&c1);
    b = print_plain(&c2);
    assert_string_equal(a, b);
    assert_near(c2.aspect, 1.4142135623730951, 0, "aspect after the round trip (%.17g)");
    assert_string_equal(c2.camera_id, "/base/soc/i2c0mux/imx219@10");
    assert_int_equal(c2.jackknife_min_views, 0);
    assert_near(c2.drop_view_ratio, 7.25, 0, "drop_view_ratio after the round trip");
    assert_non_null(strstr(buf, "\njackknife_min_views = 0\n"));
    assert_non_null(strstr(buf, "\ndrop_view_ratio = 7.25\n"));
    free(a);
    free(b);
    free(buf);
}

static void a_replay_directory_that_is_not_played_is_printed_commented_out(void **state)
{
    static const char text[] = "replay = /srv/old-recording\nviews = 4\n";
    const char *path = write_file("rp.conf", text, sizeof(text) - 1);
    char *buf = NULL, err[512] = "", msg[512];
    size_t len = 0;
    cfg_t c1, c2;
    FILE *f;
    (void)state;
    /* --device /dev/video1 over a file that names a recording */
    cfg_defaults(&c1);
    assert_int_equal(cfg_load(&c1, path, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&c1, "source", "v4l2", "--device", 0, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&c1, "device", "/dev/video1", "--device", 0, err, sizeof(err)), 0);
    f = open_memstream(&buf, &len);
    cfg_print(&c1, f);
    fclose(f);
    assert_non_null(strstr(buf, "\nsource = v4l2\n"));
    assert_non_null(strstr(buf, "\n# (ignored: source is v4l2; set source = replay to play it)\n"
                                "# replay = /srv/old-recording\n"));
    assert_null(strstr(buf, "\nreplay = "));
    path = write_file("rp-printed.conf", buf, len);
    cfg_defaults(&c2);
    if (cfg_load(&c2, path, err, sizeof(err)) != 0)
        fail_msg("printed config refused: %s", err);
    assert_int_equal(c2.source, CFG_SOURCE_V4L2);
    assert_string_equal(c2.device, "/dev/video1");
    assert_string_equal(c2.replay, "");
    assert_int_equal(c2.views, 4);
    assert_int_equal(cfg_replay_ignored(&c2, msg, sizeof(msg)), 0); /* and no warning now */
    free(buf);

    /* a recording that is played is printed as it is */
    buf = NULL;
    assert_int_equal(cfg_set(&c1, "source", "replay", "--replay", 0, err, sizeof(err)), 0);
    f = open_memstream(&buf, &len);
    cfg_print(&c1, f);
    fclose(f);
    assert_non_null(strstr(buf, "\nsource = replay\n"));
    assert_non_null(strstr(buf, "\nreplay = /srv/old-recording\n"));
    assert_null(strstr(buf, "(ignored"));
    free(buf);
}

static void strict_numbers_take_c_decimals_only(void **state)
{
    static const char *good[] = {"0", "-12", "+3", "0.5", ".5", "5.", "3e-2", "1E+3", "1e-320"};
    static const double good_v[] = {0, -12, 3, 0.5, 0.5, 5, 0.03, 1000, 1e-320};
    static const char *bad[] = {"", " 1", "1 ", "nan", "inf", "-inf", "0x10", "0x1p3", "1,5",
                                "1e", "e3", ".", "-", "1e999", "12abc", "1..2"};
    size_t i;
    double x;
    long l;
    (void)state;
    for (i = 0; i < sizeof(good) / sizeof(good[0]); i++) {
        if (cnum_double(good[i], &x) != 0)
            fail_msg("'%s' refused", good[i]);
        assert_near(x, good_v[i], 0, good[i]);
    }
    for (i = 0; i < sizeof(bad) / sizeof(bad[0]); i++)
        if (cnum_double(bad[i], &x) == 0)
            fail_msg("'%s' accepted as %g", bad[i], x);
    assert_int_equal(cnum_long("42", 0, 100, &l), 0);
    assert_int_equal(l, 42);
    assert_int_equal(cnum_long("4.0", 0, 100, &l), -1);
    assert_int_equal(cnum_long("1e2", 0, 1000, &l), -1);
    assert_int_equal(cnum_long("101", 0, 100, &l), -1);
    assert_int_equal(cnum_long("-1", 0, 100, &l), -1);
    assert_int_equal(cnum_long("99999999999999999999999", 0, 100, &l), -1);
}

/* aspect takes what `rectcal solve --aspect` takes (one parser,
 * tools/common/aspect.h): a preset in a file or on the command line, and
 * --print-config writes it as the number, which reads back the same. */
static void the_aspect_key_takes_the_presets_of_rectcal_solve(void **state)
{
    static const struct {
        const char *value;
        double want;
    } good[] = {{"a4", 1.4142135623730951}, {"a4-portrait", 1.0 / 1.4142135623730951},
                {"letter", 11.0 / 8.5},     {"16:9", 16.0 / 9.0},
                {"1.5", 1.5},               {"unknown", 0}};
    static const char text[] = "aspect = letter-portrait\n";
    const char *path = write_file("aspect.conf", text, sizeof(text) - 1);
    char *buf = NULL, err[512] = "";
    size_t len = 0, i;
    cfg_t c, back;
    FILE *f;
    (void)state;
    for (i = 0; i < sizeof(good) / sizeof(good[0]); i++) {
        cfg_defaults(&c);
        if (cfg_set(&c, "aspect", good[i].value, "--set", 0, err, sizeof(err)) != 0)
            fail_msg("aspect = %s refused: %s", good[i].value, err);
        assert_near(c.aspect, good[i].want, 0, good[i].value);
    }
    cfg_defaults(&c);
    assert_int_equal(cfg_set(&c, "aspect", "a4-sideways", "x.conf", 3, err, sizeof(err)), -1);
    if (!strstr(err, "x.conf:3: aspect: 'a4-sideways' is not |AB|/|BC|") || !strstr(err, "16:9"))
        fail_msg("message \"%s\" does not name the line and the forms", err);
    assert_int_equal(cfg_set(&c, "aspect", "1000:1", "x.conf", 4, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "from 0.01 to 100"));

    cfg_defaults(&c);
    if (cfg_load(&c, path, err, sizeof(err)) != 0)
        fail_msg("refused: %s", err);
    assert_near(c.aspect, 1.0 / (11.0 / 8.5), 0, "letter-portrait from a file");
    f = open_memstream(&buf, &len);
    cfg_print(&c, f);
    fclose(f);
    path = write_file("aspect-printed.conf", buf, len);
    cfg_defaults(&back);
    if (cfg_load(&back, path, err, sizeof(err)) != 0)
        fail_msg("printed config refused: %s", err);
    assert_near(back.aspect, 1.0 / (11.0 / 8.5), 0, "letter-portrait after --print-config");
    free(buf);
}

/* The sample config (installed as /etc/rectcald.conf) and rectcald(8)
 * document every key of the table, and the sample reads as the defaults. */
static void the_sample_config_and_the_man_page_document_every_key(void **state)
{
    static const char *docs[] = {"daemon/systemd/rectcald.conf", "daemon/rectcald.8"};
    char err[512] = "", *text;
    cfg_t c, d;
    size_t d_i;
    int k;
    (void)state;
    cfg_defaults(&c);
    if (cfg_load(&c, docs[0], err, sizeof(err)) != 0)
        fail_msg("the sample config is refused: %s", err);
    cfg_defaults(&d);
    for (k = 0; k < CFG_KEY_COUNT; k++)
        c.origin[k] = NULL;
    memset(c.config_path, 0, sizeof(c.config_path));
    assert_memory_equal(&c, &d, sizeof(c)); /* every line is commented out */
    for (d_i = 0; d_i < 2; d_i++) {
        FILE *f = fopen(docs[d_i], "r");
        size_t len;
        char want[128];
        assert_non_null(f);
        text = calloc(1, 1 << 16);
        len = fread(text, 1, (1 << 16) - 1, f);
        fclose(f);
        text[len] = '\0';
        for (k = 0; k < CFG_KEY_COUNT; k++) {
            const char *name = cfg_key_name((cfg_key_t)k);
            if (d_i == 0)
                snprintf(want, sizeof(want), "\n# %s = %s\n", name, cfg_key_default((cfg_key_t)k));
            else
                snprintf(want, sizeof(want), "%s", name);
            if (!strstr(text, want))
                fail_msg("%s does not document %s (looked for \"%s\")", docs[d_i], name, want);
        }
        free(text);
    }
}

/* The permission messages name users (the directory's owner, who
 * rectcald runs as): by name when the user database has one, else by
 * number. */
static void users_are_named_or_numbered(void **state)
{
    char name[64];
    (void)state;
    cfg_user_name(0, name, sizeof(name));
    assert_string_equal(name, "root");
    cfg_user_name(3999999999UL, name, sizeof(name)); /* no such user */
    assert_string_equal(name, "uid 3999999999");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(every_default_is_a_value_the_parser_accepts),
        cmocka_unit_test(defaults_are_the_documented_ones),
        cmocka_unit_test(the_solver_checks_default_to_the_librarys_and_reach_the_session),
        cmocka_unit_test(a_file_without_the_solver_check_keys_loads_unchanged),
        cmocka_unit_test(a_good_file_sets_its_keys_and_remembers_the_lines),
        cmocka_unit_test(polarity_takes_the_tools_short_forms),
        cmocka_unit_test(the_command_line_overrides_the_file),
        cmocka_unit_test(every_bad_line_is_an_error_naming_file_and_line),
        cmocka_unit_test(binary_and_overlong_lines_are_refused),
        cmocka_unit_test(a_missing_file_is_an_error_naming_it),
        cmocka_unit_test(keys_are_checked_against_each_other),
        cmocka_unit_test(a_replay_directory_does_not_choose_the_source_and_is_warned_about),
        cmocka_unit_test(paths_that_would_fail_at_run_time_are_refused_up_front),
        cmocka_unit_test(at_check_config_a_missing_directory_is_a_warning),
        cmocka_unit_test(printed_config_reads_back_to_the_same_settings),
        cmocka_unit_test(a_replay_directory_that_is_not_played_is_printed_commented_out),
        cmocka_unit_test(strict_numbers_take_c_decimals_only),
        cmocka_unit_test(the_aspect_key_takes_the_presets_of_rectcal_solve),
        cmocka_unit_test(the_sample_config_and_the_man_page_document_every_key),
        cmocka_unit_test(users_are_named_or_numbered),
    };
    return cmocka_run_group_tests(tests, setup_dir, remove_dir);
}
