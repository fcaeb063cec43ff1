/*
 * test_calib_real.c: the corner rows of real photos (tests/data/<set>/
 * corners.json, copied with SOURCE.txt from the shared data sets): the
 * sides side_0_1 .. side_3_0 of the 3 views reference_calibration.json
 * suggests, solved with square pixels and two radial terms by the paper's
 * method (stop rule of eq. 55). The focal length must land within 3% of
 * the set's recommended reference (OpenCV calibrateCameraExtended on all
 * corners of all images) for opencv-left and boofcv-sony-hx5v-chess, the
 * brief's requirement; the rectangle's aspect within 1% of the board's
 * known one (8:5, 3:5) and the principal point within 20 px (the data
 * README puts the floor of agreement between independent calibrations
 * at ~1% in f and 3-5 px; three views of 6-9 corners per side carry less).
 * The other sets are run too and guarded at 5% (measured: see the output).
 */
#include "testutil.h"

#include "calib_real.h"

/* Solves and prints; returns the status, the result in *out, the set in *set_out. */
static rectcal_status_t run_set(rectcal_result_t *out, cr_set_t *s, const char *set,
                                const char *which, int aspect_known)
{
    size_t n = rectcal_calib_size(CR_MAX_VIEWS, CR_MAX_POINTS);
    void *mem = malloc(n);
    rectcal_calib_t *c = rectcal_calib_init(mem, n, CR_MAX_VIEWS, CR_MAX_POINTS);
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_result_t *r = out;
    rectcal_status_t st;
    assert_non_null(c);
    if (cr_load(s, testdata_dir(), set, which) != 0)
        fail_msg("%s: cannot load %s/%s", set, testdata_dir(), set);
    p.method = RECTCAL_METHOD_PAPER;
    if (aspect_known)
        p.aspect = s->aspect;
    st = rectcal_calib_solve(c, r, s->views, s->n_views, s->width, s->height, &p);
    printf("%-24s %s views%s: %s", set, which, aspect_known ? ", aspect given" : "",
           rectcal_status_name(st));
    if (r->bad_view >= 0)
        printf(" (view %s, side %d)", s->names[r->bad_view], r->bad_side);
    if (st == RECTCAL_OK || st == RECTCAL_AMBIGUOUS)
        printf("  f %.2f (reference %.2f, %+.2f%%)  u0 %.2f (%.2f)  v0 %.2f (%.2f)  k %.4f %.4f  "
               "mu %.4f (%.4f)  rms %.3f px  %d rounds (%s)",
               r->cam.fx, s->ref_fx, 100.0 * (r->cam.fx / s->ref_fx - 1.0), r->cam.u0, s->ref_u0,
               r->cam.v0, s->ref_v0, r->dist.k[0], r->dist.k[1], r->aspect, s->aspect, r->rms_px,
               r->iterations, rectcal_stop_name(r->stop_reason));
    printf("\n");
    free(mem);
    return st;
}

static void solve_set(const char *set, const char *which, double f_tol, double pp_tol,
                      int aspect_known)
{
    static cr_set_t s;
    rectcal_result_t r;
    rectcal_status_t st = run_set(&r, &s, set, which, aspect_known);
    int v;
    assert_status(st, RECTCAL_OK);
    for (v = 0; v < r.n_views; v++)
        assert_true(r.views[v].has_pose);
    assert_rel(r.cam.fx, s.ref_fx, f_tol, "f against the reference");
    assert_rel(r.aspect, s.aspect, 0.01, "aspect against the board's");
    assert_near(r.cam.u0, s.ref_u0, pp_tol, "u0 against the reference");
    assert_near(r.cam.v0, s.ref_v0, pp_tol, "v0 against the reference");
}

static void opencv_left_three_views_f_within_3_percent(void **state)
{
    (void)state;
    solve_set("opencv-left", "3", 0.03, 20.0, 0);
    solve_set("opencv-left", "3", 0.03, 20.0, 1);
}

static void boofcv_three_views_f_within_3_percent(void **state)
{
    (void)state;
    solve_set("boofcv-sony-hx5v-chess", "3", 0.03, 20.0, 0);
    solve_set("boofcv-sony-hx5v-chess", "3", 0.03, 20.0, 1);
}

/* Regression guards on the other sets (not the brief's requirement):
 * Zhang's views are tilted only 9-25 degrees; udacity's lens has strong
 * barrel distortion; mrpt's is wide. */
static void other_sets_three_views_within_5_percent(void **state)
{
    (void)state;
    solve_set("zhang-msr-1998", "3", 0.05, 30.0, 0);
    solve_set("udacity-lane-camcal", "3", 0.05, 50.0, 0);
    solve_set("mrpt-stereo-left", "3", 0.05, 30.0, 0);
}

/* Every usable image of a set: more views average the noise, and a view
 * that cannot take part is named. boofcv's frame01.jpg is tilted 3.6
 * degrees; udacity's calibration7.jpg is turned about an axis parallel to
 * its sides BC and DA, which stay parallel in the image. */
static void all_views_solve_or_name_the_view_that_cannot(void **state)
{
    static cr_set_t s;
    rectcal_result_t r;
    (void)state;
    solve_set("opencv-left", "all", 0.03, 20.0, 0);
    solve_set("zhang-msr-1998", "all", 0.03, 20.0, 0);
    solve_set("mrpt-stereo-left", "all", 0.03, 30.0, 0);
    assert_status(run_set(&r, &s, "boofcv-sony-hx5v-chess", "all", 0), RECTCAL_ERR_PARALLEL_SIDES);
    assert_string_equal(s.names[r.bad_view], "frame01.jpg");
    assert_status(run_set(&r, &s, "udacity-lane-camcal", "all", 0), RECTCAL_ERR_PARALLEL_SIDES);
    assert_string_equal(s.names[r.bad_view], "calibration7.jpg");
    assert_int_equal(r.bad_side, 1);
}

/* Two views, what the paper's method makes of them (a characterisation,
 * not a target): boofcv within 3%; opencv-left 5% off (strong barrel
 * distortion, two views); Zhang's two views ambiguous, the preferred
 * candidate right; udacity's alternation oscillates (not_converged); on
 * mrpt's wide lens the round-0 solve (k = 0) has its only valid root with
 * the principal point far outside the image (no_valid_root). Only
 * opencv-left's "ok" is off by more than 3%: two views are the method's
 * minimum, and a third removes it (above). */
static void two_views_say_what_they_can(void **state)
{
    static cr_set_t s;
    rectcal_result_t r;
    (void)state;
    solve_set("boofcv-sony-hx5v-chess", "2", 0.03, 30.0, 0);
    assert_status(run_set(&r, &s, "opencv-left", "2", 0), RECTCAL_OK);
    assert_rel(r.cam.fx, s.ref_fx, 0.06, "opencv-left two views");
    assert_status(run_set(&r, &s, "zhang-msr-1998", "2", 0), RECTCAL_AMBIGUOUS);
    assert_rel(r.cam.fx, s.ref_fx, 0.01, "zhang two views, preferred candidate");
    assert_status(run_set(&r, &s, "udacity-lane-camcal", "2", 0), RECTCAL_ERR_NOT_CONVERGED);
    assert_status(run_set(&r, &s, "mrpt-stereo-left", "2", 0), RECTCAL_ERR_NO_ROOT);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(opencv_left_three_views_f_within_3_percent),
        cmocka_unit_test(boofcv_three_views_f_within_3_percent),
        cmocka_unit_test(other_sets_three_views_within_5_percent),
        cmocka_unit_test(all_views_solve_or_name_the_view_that_cannot),
        cmocka_unit_test(two_views_say_what_they_can),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
