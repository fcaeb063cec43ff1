/*
 * test_solve_cli.c: how `rectcal solve -o` / `calibrate -o` answer a
 * calibration the files cannot hold (tools/solve_cli.c,
 * solve_cli_write_files): any failure of rectcal_opencv_fit is reported
 * under its own status name with exit 4 (solved, but no calibration file
 * can hold the result), never as an I/O error; a file that cannot be
 * written stays "io_error", exit 2. Nothing is written in either case.
 */
#include "testutil.h"

#include <string.h>
#include <unistd.h>

#include "../../tools/solve_cli.h"
#include "tool_exit.h"

/* An "ok" calibration for 800 x 600 frames with focal length f and the
 * paper's k1. */
static rectcal_result_t result(double f, double k1)
{
    rectcal_result_t r;
    memset(&r, 0, sizeof(r));
    r.status = RECTCAL_OK;
    r.method = RECTCAL_METHOD_PAPER;
    r.cam.fx = r.cam.fy = f;
    r.cam.u0 = 399.5;
    r.cam.v0 = 299.5;
    r.lambda = 1.0;
    r.aspect = 1.5;
    r.dist.n = 1;
    r.dist.k[0] = k1;
    r.bad_view = r.bad_side = -1;
    return r;
}

static int exists(const char *path)
{
    return access(path, F_OK) == 0;
}

/* Writes r with -o DIR/cam; returns solve_cli_write_files's value. */
static int write_files(const char *prefix, const rectcal_result_t *r, char *msg, size_t size,
                       solve_cli_write_fail_t *wf)
{
    solve_cli_opts_t o;
    solve_cli_init(&o, "solve");
    o.prefix = prefix;
    o.quiet = 1;
    memset(wf, 0, sizeof(*wf));
    return solve_cli_write_files(&o, r, NULL, 800, 600, "test_solve_cli", msg, size, wf);
}

static void no_files_written(const char *prefix)
{
    static const char *const suffix[3] = {".yaml", ".ros.yaml", ".json"};
    char path[128];
    int i;
    for (i = 0; i < 3; i++) {
        snprintf(path, sizeof(path), "%s%s", prefix, suffix[i]);
        if (exists(path))
            fail_msg("%s was written", path);
    }
}

/* The refusal's middle, the same for every calibration no OpenCV form holds. */
static void says_nothing_was_written(const char *msg, const char *prefix)
{
    char tail[256];
    snprintf(tail, sizeof(tail),
             ", so no OpenCV or ROS file can hold it: none of %s.yaml, %s.ros.yaml, %s.json "
             "was written (any previous ones are kept). ",
             prefix, prefix, prefix);
    if (!strstr(msg, tail))
        fail_msg("no \"%s\" in \"%s\"", tail, msg);
}

/* fx = 1e100 px: finite and positive (calfile_check_result lets it pass),
 * but the frame spans a normalised radius of ~1e-97 and the OpenCV
 * coefficients overflow: rectcal_opencv_fit says no_solution. */
static void an_opencv_fit_failure_is_its_status_and_exit_4(void **state)
{
    char dir[] = "/tmp/rectcal-solvecli-XXXXXX", prefix[64], yaml[80], msg[2048];
    rectcal_result_t r = result(1e100, 0.1);
    solve_cli_write_fail_t wf;
    (void)state;
    assert_non_null(mkdtemp(dir));
    snprintf(prefix, sizeof(prefix), "%s/cam", dir);
    snprintf(yaml, sizeof(yaml), "%s.yaml", prefix);
    assert_int_equal(write_files(prefix, &r, msg, sizeof(msg), &wf), -1);
    printf("status %s, exit %d, file %s\n%s\n", wf.status, wf.exit_code, wf.file, msg);
    assert_string_equal(wf.status, "no_solution");
    assert_int_equal(wf.exit_code, EXIT_NO_SOLUTION);
    assert_string_equal(wf.file, yaml);
    assert_non_null(strstr(msg, "has no OpenCV form"));
    says_nothing_was_written(msg, prefix);
    assert_non_null(strstr(msg, "Run without -o")); /* what to do */
    assert_null(strstr(msg, "permissions"));       /* not an I/O error's advice */
    no_files_written(prefix);
    rmdir(dir);
}

/* The distortion folds over inside the frame: its own words, exit 4. */
static void a_folding_distortion_is_distortion_domain_and_exit_4(void **state)
{
    char dir[] = "/tmp/rectcal-solvecli-XXXXXX", prefix[64], msg[2048];
    rectcal_result_t r = result(600.0, -0.5);
    solve_cli_write_fail_t wf;
    (void)state;
    assert_non_null(mkdtemp(dir));
    snprintf(prefix, sizeof(prefix), "%s/cam", dir);
    assert_int_equal(write_files(prefix, &r, msg, sizeof(msg), &wf), -1);
    printf("status %s, exit %d\n%s\n", wf.status, wf.exit_code, msg);
    assert_string_equal(wf.status, "distortion_domain");
    assert_int_equal(wf.exit_code, EXIT_NO_SOLUTION);
    assert_non_null(strstr(msg, "folds over inside the 800x600 frame"));
    says_nothing_was_written(msg, prefix);
    assert_non_null(strstr(msg, "kept). Few lenses do this: add views")); /* what to do */
    no_files_written(prefix);
    rmdir(dir);
}

/* The same fold where the target test flags every view: the advice is
 * about the views (a stranger among them, a bent target), not the lens;
 * one view unflagged and it is the lens's again. */
static void a_fold_with_every_view_flagged_points_at_the_views(void **state)
{
    char dir[] = "/tmp/rectcal-solvecli-XXXXXX", prefix[64], msg[2048];
    rectcal_result_t r = result(600.0, -0.5);
    solve_cli_write_fail_t wf;
    (void)state;
    assert_non_null(mkdtemp(dir));
    snprintf(prefix, sizeof(prefix), "%s/cam", dir);
    r.n_views = 4;
    r.inconsistent_views = 0xf;
    assert_int_equal(write_files(prefix, &r, msg, sizeof(msg), &wf), -1);
    printf("%s\n", msg);
    assert_string_equal(wf.status, "distortion_domain");
    assert_int_equal(wf.exit_code, EXIT_NO_SOLUTION);
    says_nothing_was_written(msg, prefix);
    assert_non_null(strstr(msg, "kept). Every view's residuals are systematic"));
    assert_null(strstr(msg, "Few lenses"));
    r.inconsistent_views = 0x7;
    assert_int_equal(write_files(prefix, &r, msg, sizeof(msg), &wf), -1);
    assert_non_null(strstr(msg, "kept). Few lenses do this"));
    no_files_written(prefix);
    rmdir(dir);
}

/* A directory that does not exist: an I/O error, exit 2, the file named. */
static void an_unwritable_file_is_io_error_and_exit_2(void **state)
{
    char msg[2048];
    rectcal_result_t r = result(600.0, 0.1);
    solve_cli_write_fail_t wf;
    (void)state;
    assert_int_equal(write_files("/nonexistent-dir/cam", &r, msg, sizeof(msg), &wf), -1);
    printf("status %s, exit %d, file %s\n%s\n", wf.status, wf.exit_code, wf.file, msg);
    assert_string_equal(wf.status, "io_error");
    assert_int_equal(wf.exit_code, EXIT_USAGE);
    assert_string_equal(wf.file, "/nonexistent-dir/cam.yaml");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(an_opencv_fit_failure_is_its_status_and_exit_4),
        cmocka_unit_test(a_folding_distortion_is_distortion_domain_and_exit_4),
        cmocka_unit_test(a_fold_with_every_view_flagged_points_at_the_views),
        cmocka_unit_test(an_unwritable_file_is_io_error_and_exit_2),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
