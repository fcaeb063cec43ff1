/*
 * test_detect_calibrate.c: pictures to calibration. Rendered sets of 3 to
 * 6 views (tools/common/render.h, fixed seeds; tilts of 25-50 degrees;
 * k1 = 0.1 and 0.2 with a small k2, "moderate" barrel distortion) are
 * detected (rectcal_detect, default parameters) and calibrated
 * (rectcal_calib_solve, default parameters: the labels are the detector's,
 * the solver relabels what disagrees). Issue 3's end-to-end accuracy: f
 * within 0.3% and the principal point within 2 px of the truth; the
 * aspect ratio comes out within 0.3% as well.
 */
#include "testutil.h"

#include "detect_testutil.h"
#include "rectcal/calib.h"

/* Distance (image diagonals) from the image centre to the meet of lines
 * p0-p1 and p2-p3; 1e9 when parallel. */
static double meet_diagonals(const double *p0, const double *p1, const double *p2,
                             const double *p3)
{
    double l1[3] = {p0[1] - p1[1], p1[0] - p0[0], p0[0] * p1[1] - p0[1] * p1[0]};
    double l2[3] = {p2[1] - p3[1], p3[0] - p2[0], p2[0] * p3[1] - p2[1] * p3[0]};
    double x = l1[1] * l2[2] - l1[2] * l2[1], y = l1[2] * l2[0] - l1[0] * l2[2];
    double w = l1[0] * l2[1] - l1[1] * l2[0];
    if (w == 0.0)
        return 1e9;
    return hypot(x / w - 319.5, y / w - 239.5) / 800.0;
}

/* A view tilted by 25-50 degrees about a random axis, both pairs of
 * opposite sides converging (their meets within 15 image diagonals: a tilt
 * about an axis parallel to a side leaves one pair parallel, which the
 * method cannot use, METHOD.md §10), the rectangle fully in view (10 px
 * margin) and at least 30% of the image width. */
static void tilted_view(scene_t *s, int v, scene_rng_t *rng)
{
    for (;;) {
        double tilt, uv[8], lo = 1e30, hi = -1e30;
        int k;
        s->angles_deg[v][0] = (scene_rng_uniform(rng) * 2.0 - 1.0) * 180.0;
        s->angles_deg[v][1] = (scene_rng_uniform(rng) * 2.0 - 1.0) * 50.0;
        s->angles_deg[v][2] = (scene_rng_uniform(rng) * 2.0 - 1.0) * 50.0;
        s->T[v][0] = (scene_rng_uniform(rng) * 2.0 - 1.0) * 3.0;
        s->T[v][1] = (scene_rng_uniform(rng) * 2.0 - 1.0) * 3.0;
        s->T[v][2] = 40.0 + scene_rng_uniform(rng) * 20.0;
        {
            double R[9];
            scene_rotation(R, s, v);
            tilt = acos(fabs(R[8])) * 180.0 / 3.14159265358979323846;
        }
        if (tilt < 25.0 || tilt > 50.0 || render_true_vertices(uv, s, v) != RENDER_OK ||
            !render_rectangle_in_view(s, v, 10.0))
            continue;
        for (k = 0; k < 4; k++) {
            lo = uv[2 * k] < lo ? uv[2 * k] : lo;
            hi = uv[2 * k] > hi ? uv[2 * k] : hi;
        }
        if (hi - lo >= 0.3 * s->width &&
            meet_diagonals(uv + 0, uv + 2, uv + 6, uv + 4) <= 15.0 &&
            meet_diagonals(uv + 2, uv + 4, uv + 0, uv + 6) <= 15.0)
            return;
    }
}

static void rendered_sets_calibrate_within_the_issues_tolerances(void **state)
{
    static const int n_views[] = {3, 4, 5, 6, 3, 4, 5, 6};
    static const double k1[] = {0.1, 0.1, 0.1, 0.1, 0.2, 0.2, 0.2, 0.2};
    int set;
    double worst_f = 0.0, worst_pp = 0.0, worst_aspect = 0.0;
    void *dmem;
    rectcal_detector_t *det = dt_detector(&dmem, 640, 480);
    (void)state;
    assert_non_null(det);
    for (set = 0; set < 8; set++) {
        scene_t s = dt_scene(640, 480, k1[set]);
        render_params_t p;
        scene_rng_t rng;
        rectcal_detect_params_t dp = rectcal_detect_params_default();
        rectcal_calib_params_t cp = rectcal_calib_params_default();
        rectcal_view_t views[6];
        double *pts = malloc(sizeof(double) * 6 * 4 * 2 * RECTCAL_DETECT_MAX_POINTS_PER_SIDE);
        rectcal_result_t *res = calloc(1, sizeof(*res));
        size_t csize;
        void *cmem;
        rectcal_calib_t *calib;
        double ef, epp, ea, f = s.cam.fx;
        int v, k;
        assert_non_null(pts);
        assert_non_null(res);
        if (set >= 4) {
            s.dist.n = 2;
            s.dist.k[1] = 0.02;
        }
        s.n_views = n_views[set];
        s.seed = 500 + (uint64_t)set;
        scene_rng_seed(&rng, 500 + (uint64_t)set);
        render_params_default(&p);
        for (v = 0; v < s.n_views; v++)
            tilted_view(&s, v, &rng);
        for (v = 0; v < s.n_views; v++) {
            image_t img;
            rectcal_image_t view;
            rectcal_detection_t d;
            char err[256];
            if (render_view(&img, &s, v, &p, err, sizeof(err)) != RENDER_OK)
                fail_msg("set %d view %d: %s", set, v, err);
            view = image_view(&img);
            rectcal_detect(det, &d, &view, &dp);
            if (d.status != RECTCAL_OK)
                fail_msg("set %d view %d: detection %s (%s)", set, v, rectcal_status_name(d.status),
                         d.detail);
            for (k = 0; k < 4; k++) {
                double *dst = pts + ((size_t)v * 4 + k) * 2 * RECTCAL_DETECT_MAX_POINTS_PER_SIDE;
                memcpy(dst, d.view.pts[k], sizeof(double) * 2 * d.view.n[k]);
                views[v].pts[k] = dst;
                views[v].n[k] = d.view.n[k];
            }
            image_free(&img);
        }
        csize = rectcal_calib_size(s.n_views, RECTCAL_DETECT_MAX_POINTS_PER_SIDE);
        cmem = malloc(csize);
        calib = rectcal_calib_init(cmem, csize, s.n_views, RECTCAL_DETECT_MAX_POINTS_PER_SIDE);
        assert_non_null(calib);
        rectcal_calib_solve(calib, res, views, s.n_views, 640, 480, &cp);
        if (res->status != RECTCAL_OK)
            fail_msg("set %d (%d views, k1 %.1f): calibration %s", set, s.n_views, k1[set],
                     rectcal_status_name(res->status));
        ef = fabs(res->cam.fx - f) / f;
        epp = hypot(res->cam.u0 - s.cam.u0, res->cam.v0 - s.cam.v0);
        /* the detector names AB the longer image pair; the rectangle's is
         * |AB| = 21 < |BC| = 29.7, so either labelling may come out */
        ea = fabs(res->aspect - s.ab / s.bc) / (s.ab / s.bc);
        if (fabs(res->aspect - s.bc / s.ab) / (s.bc / s.ab) < ea)
            ea = fabs(res->aspect - s.bc / s.ab) / (s.bc / s.ab);
        printf("set %d: %d views, k1 %.1f: fx %.3f (truth %.1f, %.3f%%), u0 %.2f v0 %.2f (truth "
               "%.1f %.1f, %.2f px off), k1 %.4f, aspect %.5f (%.3f%% off), rms %.3f px\n",
               set, s.n_views, k1[set], res->cam.fx, f, 100.0 * ef, res->cam.u0, res->cam.v0,
               s.cam.u0, s.cam.v0, epp, res->dist.k[0], res->aspect, 100.0 * ea, res->rms_px);
        assert_true(ef <= 0.003);
        assert_true(epp <= 2.0);
        assert_true(ea <= 0.003);
        worst_f = ef > worst_f ? ef : worst_f;
        worst_pp = epp > worst_pp ? epp : worst_pp;
        worst_aspect = ea > worst_aspect ? ea : worst_aspect;
        free(cmem);
        free(res);
        free(pts);
    }
    printf("worst: f %.3f%% (tol 0.3%%), principal point %.2f px (tol 2), aspect %.3f%% (tol 0.3%%)\n",
           100.0 * worst_f, worst_pp, 100.0 * worst_aspect);
    free(dmem);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(rendered_sets_calibrate_within_the_issues_tolerances),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
