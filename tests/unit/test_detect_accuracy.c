/*
 * test_detect_accuracy.c: the detector's points lie on the true distorted
 * edges of rendered frames (tools/common/render.h, regenerated here from
 * fixed seeds), at issue 3's conditions: 640x480, edge contrast 100 grey
 * levels, blur sigma 0.8 px, noise sigma 2, the sheet at least 40% of the
 * image width, tilts up to 30 degrees, k1 = 0.1 (paper model).
 *
 * Tolerances (issue 3): edge-point rms <= 0.05 px, measured as the
 * perpendicular distance to the true distorted edge; vertex error <= 0.1 px;
 * at least 50 points per side covering at least 70% of its length. For
 * the harder scenes (rounded corners, textured surfaces, JPEG) the
 * tolerance used is stated where it differs, with the reason.
 */
#include "testutil.h"

#include "detect_testutil.h"

#define RMS_TOL_PX 0.05
#define VERTEX_TOL_PX 0.1
#define MIN_POINTS 50
#define MIN_COVERAGE 0.7

typedef struct {
    double rms, max, vertex, side_rms;
    int min_points;
    double min_cov;
} worst_t;

static void worst_update(worst_t *w, const dt_measure_t *m)
{
    w->rms = m->rms_px > w->rms ? m->rms_px : w->rms;
    w->max = m->max_px > w->max ? m->max_px : w->max;
    w->vertex = m->vertex_px > w->vertex ? m->vertex_px : w->vertex;
    w->side_rms = m->max_side_rms_px > w->side_rms ? m->max_side_rms_px : w->side_rms;
    w->min_points = m->min_points < w->min_points ? m->min_points : w->min_points;
    w->min_cov = m->min_coverage < w->min_cov ? m->min_coverage : w->min_cov;
}

/*
 * Renders n random views of s's camera with settings p, detects, and
 * checks each against the tolerances; prints one line per view and the
 * worst. Returns the worst over the views.
 */
static worst_t run_views(scene_t s, const render_params_t *p, int n, uint64_t seed,
                         double max_tilt, double rms_tol, double vertex_tol, const char *what)
{
    scene_rng_t rng;
    void *mem;
    rectcal_detector_t *det = dt_detector(&mem, s.width, s.height);
    rectcal_detect_params_t dp = rectcal_detect_params_default();
    worst_t w = {0, 0, 0, 0, 1 << 30, 1.0};
    int i;
    assert_non_null(det);
    scene_rng_seed(&rng, seed);
    for (i = 0; i < n; i++) {
        image_t img;
        rectcal_image_t view;
        rectcal_detection_t d;
        dt_measure_t m;
        s.seed = seed * 1000 + (uint64_t)i;
        dt_random_view(&s, &rng, max_tilt, 0.4, 10.0);
        dt_render(&img, &s, p);
        view = image_view(&img);
        rectcal_detect(det, &d, &view, &dp);
        if (d.status != RECTCAL_OK)
            fail_msg("%s view %d (angles %.1f %.1f %.1f, tilt %.1f): status %s (%s), expected ok",
                     what, i, s.angles_deg[0][0], s.angles_deg[0][1], s.angles_deg[0][2],
                     dt_tilt_deg(&s), rectcal_status_name(d.status), d.detail);
        assert_int_equal(dt_measure(&m, &d, &s), 0);
        printf("%s view %2d tilt %4.1f: rms %.4f px (max %.3f), vertex %.3f px, >= %d points, "
               "coverage >= %.2f, blur %.2f, score %.2f\n",
               what, i, dt_tilt_deg(&s), m.rms_px, m.max_px, m.vertex_px, m.min_points,
               m.min_coverage, d.score.blur_px, d.score.total);
        assert_true(m.rms_px <= rms_tol);
        assert_true(m.vertex_px <= vertex_tol);
        assert_true(m.min_points >= MIN_POINTS);
        assert_true(m.min_coverage >= MIN_COVERAGE);
        worst_update(&w, &m);
        image_free(&img);
    }
    printf("%s: worst rms %.4f px (tol %.3f), worst point %.3f px, worst vertex %.3f px (tol %.3f), "
           "fewest points %d (>= %d), least coverage %.2f (>= %.2f)\n",
           what, w.rms, rms_tol, w.max, w.vertex, vertex_tol, w.min_points, MIN_POINTS, w.min_cov,
           MIN_COVERAGE);
    free(mem);
    return w;
}

static void sheet_points_lie_on_the_true_distorted_edge(void **state)
{
    render_params_t p;
    (void)state;
    render_params_default(&p); /* issue 3's conditions are the renderer's defaults */
    run_views(dt_scene(640, 480, 0.1), &p, 24, 11, 30.0, RMS_TOL_PX, VERTEX_TOL_PX, "sheet");
}

/* The screen (display in a bezel) and the printed frame (a dark band on
 * paper, the rectangle being its inner edge, the paper's Fig. 15). */
static void screen_and_printed_frame_give_their_inner_rectangle(void **state)
{
    render_params_t p;
    (void)state;
    render_params_default(&p);
    p.target = RENDER_TARGET_SCREEN;
    run_views(dt_scene(640, 480, 0.1), &p, 8, 12, 30.0, RMS_TOL_PX, VERTEX_TOL_PX, "screen");
    p.target = RENDER_TARGET_FRAME;
    run_views(dt_scene(640, 480, 0.1), &p, 8, 13, 30.0, RMS_TOL_PX, VERTEX_TOL_PX, "frame");
}

/*
 * Rounded corners (radius 1.5 units on a 21 x 29.7 sheet, 15-20 px): no
 * point may lie on a rounding (a point there is off the straight side by
 * up to 0.41 r, several pixels; the tolerance 0.15 px on the worst point is
 * 5 sigma of the points' noise), and the vertices, where the straight
 * sides meet, come from the sides alone. The vertex tolerance is 0.15 px:
 * the points stop 15-20 px short of each corner, so the quadratics are
 * extrapolated further than with sharp corners.
 */
static void rounded_corners_keep_points_off_the_rounding(void **state)
{
    render_params_t p;
    worst_t w;
    (void)state;
    render_params_default(&p);
    p.corner_radius = 1.5;
    w = run_views(dt_scene(640, 480, 0.1), &p, 12, 14, 30.0, RMS_TOL_PX, 0.15, "rounded");
    assert_true(w.max <= 0.15);
    p.target = RENDER_TARGET_SCREEN;
    run_views(dt_scene(640, 480, 0.1), &p, 6, 15, 30.0, RMS_TOL_PX, 0.15, "rounded screen");
}

static void clutter_around_the_sheet_changes_nothing(void **state)
{
    render_params_t p;
    (void)state;
    render_params_default(&p);
    p.clutter = 16;
    run_views(dt_scene(640, 480, 0.1), &p, 12, 16, 30.0, RMS_TOL_PX, VERTEX_TOL_PX, "clutter");
}

/*
 * Sides visibly bent by distortion (k1 = 0.3: sagittas of several
 * pixels): the points follow the curve. Shown two ways: they stay within
 * the accuracy tolerance of the true curved edge, and the most bent side
 * is far from straight (a line through its points leaves residuals well
 * above the tolerance, so points projected onto a line would fail).
 */
static void points_follow_sides_bent_by_distortion(void **state)
{
    scene_t s = dt_scene(640, 480, 0.3);
    render_params_t p;
    scene_rng_t rng;
    void *mem;
    rectcal_detector_t *det = dt_detector(&mem, 640, 480);
    rectcal_detect_params_t dp = rectcal_detect_params_default();
    int i;
    (void)state;
    render_params_default(&p);
    scene_rng_seed(&rng, 17);
    for (i = 0; i < 8; i++) {
        image_t img;
        rectcal_image_t view;
        rectcal_detection_t d;
        dt_measure_t m;
        double worst_line_rms = 0.0, sag = 0.0;
        int k;
        s.seed = 17000 + (uint64_t)i;
        dt_random_view(&s, &rng, 30.0, 0.5, 10.0);
        dt_render(&img, &s, &p);
        view = image_view(&img);
        assert_status(rectcal_detect(det, &d, &view, &dp), RECTCAL_OK);
        assert_int_equal(dt_measure(&m, &d, &s), 0);
        for (k = 0; k < 4; k++) {
            /* a total-least-squares line through the side's points: its mean
             * squared residual is the scatter's smaller eigenvalue / n */
            double cu = 0, cv = 0, suu = 0, suv = 0, svv = 0, line_rms;
            int j, n = d.view.n[k];
            for (j = 0; j < n; j++) {
                cu += d.view.pts[k][2 * j] / n;
                cv += d.view.pts[k][2 * j + 1] / n;
            }
            for (j = 0; j < n; j++) {
                double du = d.view.pts[k][2 * j] - cu, dv = d.view.pts[k][2 * j + 1] - cv;
                suu += du * du;
                suv += du * dv;
                svv += dv * dv;
            }
            line_rms = sqrt(0.5 * (suu + svv - sqrt((suu - svv) * (suu - svv) + 4 * suv * suv)) / n);
            worst_line_rms = line_rms > worst_line_rms ? line_rms : worst_line_rms;
            sag = d.side[k].sagitta_px > sag ? d.side[k].sagitta_px : sag;
        }
        printf("k1 0.3 view %d: rms %.4f px to the true curve, vertex %.3f px; most bent side: "
               "sagitta %.2f px, a straight line through its points leaves rms %.3f px\n",
               i, m.rms_px, m.vertex_px, sag, worst_line_rms);
        assert_true(m.rms_px <= RMS_TOL_PX);
        assert_true(m.vertex_px <= VERTEX_TOL_PX);
        assert_true(m.min_points >= MIN_POINTS);
        assert_true(sag >= 1.5);
        assert_true(worst_line_rms >= 5.0 * RMS_TOL_PX);
        image_free(&img);
    }
    free(mem);
}

/* 1280x720 (segmented at 640x360, measured at full resolution). */
static void hd_frames_are_measured_at_full_resolution(void **state)
{
    scene_t s = dt_scene(1280, 720, 0.1);
    render_params_t p;
    void *mem;
    rectcal_detector_t *det = dt_detector(&mem, 1280, 720);
    rectcal_detect_params_t dp = rectcal_detect_params_default();
    image_t img;
    rectcal_image_t view;
    rectcal_detection_t d;
    scene_rng_t rng;
    (void)state;
    render_params_default(&p);
    scene_rng_seed(&rng, 18);
    s.seed = 18;
    dt_random_view(&s, &rng, 30.0, 0.4, 10.0);
    dt_render(&img, &s, &p);
    view = image_view(&img);
    assert_status(rectcal_detect(det, &d, &view, &dp), RECTCAL_OK);
    assert_int_equal(d.decimation, 2);
    free(mem);
    image_free(&img);
    run_views(dt_scene(1280, 720, 0.1), &p, 6, 18, 30.0, RMS_TOL_PX, VERTEX_TOL_PX, "1280x720");
}

/*
 * Harder surfaces. A textured surface (value noise, +-20 grey levels in
 * cells of 24, 12 and 6 px) varies within the fit's patch, which a step
 * model cannot absorb: the points move by a few hundredths along the
 * texture (smoothly, so it is a bias, not noise). Tolerances 0.06 px rms,
 * 0.3 px vertex (measured worst over 60 views: 0.039, 0.25). JPEG at
 * quality 90 keeps the tolerances.
 */
static void textured_surfaces_and_jpeg_frames(void **state)
{
    render_params_t p;
    (void)state;
    render_params_default(&p);
    p.background = RENDER_BACKGROUND_TEXTURE;
    run_views(dt_scene(640, 480, 0.1), &p, 12, 19, 30.0, 0.06, 0.3, "texture");
    render_params_default(&p);
    p.format = IMAGE_FORMAT_JPEG;
    p.jpeg_quality = 90;
    run_views(dt_scene(640, 480, 0.1), &p, 8, 20, 30.0, RMS_TOL_PX, VERTEX_TOL_PX, "jpeg q90");
}

/* YUYV read in place (luma at even bytes, chroma in between), with a
 * padded row stride: the same points, bit for bit, as the gray copy. */
static void yuyv_luma_is_read_in_place(void **state)
{
    scene_t s = dt_scene(640, 480, 0.1);
    render_params_t p;
    scene_rng_t rng;
    void *mem;
    rectcal_detector_t *det = dt_detector(&mem, 640, 480);
    rectcal_detect_params_t dp = rectcal_detect_params_default();
    rectcal_detection_t a, b;
    rectcal_image_t gray, yuyv;
    image_t img;
    uint8_t *buf;
    ptrdiff_t stride = 2 * 640 + 64;
    double pts_a[4][2 * RECTCAL_DETECT_MAX_POINTS_PER_SIDE];
    int x, y, k;
    (void)state;
    render_params_default(&p);
    scene_rng_seed(&rng, 21);
    dt_random_view(&s, &rng, 30.0, 0.4, 10.0);
    dt_render(&img, &s, &p);
    buf = malloc((size_t)stride * 480);
    assert_non_null(buf);
    for (y = 0; y < 480; y++)
        for (x = 0; x < (int)stride; x++)
            buf[y * stride + x] = x < 1280 && x % 2 == 0 ? img.data[y * img.stride + x / 2]
                                                       : (uint8_t)(37 * x + 11 * y);
    gray = image_view(&img);
    yuyv.width = 640;
    yuyv.height = 480;
    yuyv.stride = stride;
    yuyv.step = 2;
    yuyv.data = buf;
    assert_status(rectcal_detect(det, &a, &gray, &dp), RECTCAL_OK);
    for (k = 0; k < 4; k++)
        memcpy(pts_a[k], a.view.pts[k], sizeof(double) * 2 * a.view.n[k]);
    assert_status(rectcal_detect(det, &b, &yuyv, &dp), RECTCAL_OK);
    for (k = 0; k < 4; k++) {
        assert_int_equal(a.view.n[k], b.view.n[k]);
        assert_memory_equal(pts_a[k], b.view.pts[k], sizeof(double) * 2 * a.view.n[k]);
        assert_memory_equal(a.quad[k], b.quad[k], sizeof(a.quad[k]));
    }
    free(buf);
    free(mem);
    image_free(&img);
}

/*
 * Gain 0.5-2 and offset +-40 grey levels (without clipping) change the
 * status of nothing and move the vertices by at most 0.02 px (issue 7):
 * the step model's levels absorb both, and the segmentation thresholds
 * are relative to the local contrast. What is left is the rounding of
 * the transformed pixels to 8 bits, which adds noise when the gain shrinks
 * the contrast; so each gain is applied to the most contrasty frame it
 * can take without clipping: surface 90 / sheet 220 for the gains below 1,
 * surface 38 / sheet 98 for those above (noise 2 grey levels).
 */
static void gain_and_offset_move_the_vertices_by_at_most_0_02_px(void **state)
{
    static const double gains[] = {0.5, 0.7, 1.5, 2.0};
    static const double offsets[] = {-40.0, 40.0, 0.0};
    scene_t s = dt_scene(640, 480, 0.1);
    render_params_t p;
    scene_rng_t rng;
    void *mem;
    rectcal_detector_t *det = dt_detector(&mem, 640, 480);
    rectcal_detect_params_t dp = rectcal_detect_params_default();
    int v, g, o, k, x, y, base, tried = 0;
    double worst = 0.0;
    (void)state;
    render_params_default(&p);
    scene_rng_seed(&rng, 22);
    for (v = 0; v < 3; v++) {
        s.seed = 2200 + (uint64_t)v;
        dt_random_view(&s, &rng, 30.0, 0.4, 10.0);
        for (base = 0; base < 2; base++) {
            image_t img, t;
            rectcal_image_t view;
            rectcal_detection_t ref, d;
            int lo, hi;
            p.level = base == 0 ? 220.0 : 98.0;
            p.contrast = base == 0 ? 130.0 : 60.0;
            dt_render(&img, &s, &p);
            view = image_view(&img);
            assert_status(rectcal_detect(det, &ref, &view, &dp), RECTCAL_OK);
            lo = 255;
            hi = 0;
            for (y = 0; y < 480; y++)
                for (x = 0; x < 640; x++) {
                    int val = img.data[y * img.stride + x];
                    lo = val < lo ? val : lo;
                    hi = val > hi ? val : hi;
                }
            assert_int_equal(image_alloc(&t, 640, 480, 1), IMAGE_OK);
            for (g = 0; g < 4; g++)
                for (o = 0; o < 3; o++) {
                    double gain = gains[g], off = offsets[o], worst_here = 0.0;
                    if ((base == 0) != (gain < 1.0) || gain * lo + off < 0.0 ||
                        gain * hi + off > 255.0)
                        continue; /* the other base, or it would clip */
                    for (y = 0; y < 480; y++)
                        for (x = 0; x < 640; x++)
                            t.data[y * t.stride + x] =
                                (uint8_t)floor(gain * img.data[y * img.stride + x] + off + 0.5);
                    view = image_view(&t);
                    rectcal_detect(det, &d, &view, &dp);
                    assert_status(d.status, ref.status);
                    for (k = 0; k < 4; k++) {
                        double e = hypot(d.quad[k][0] - ref.quad[k][0],
                                         d.quad[k][1] - ref.quad[k][1]);
                        worst_here = e > worst_here ? e : worst_here;
                    }
                    printf("view %d gain %.1f offset %+.0f (levels %d..%d): vertices moved by at "
                           "most %.4f px\n",
                           v, gain, off, lo, hi, worst_here);
                    assert_true(worst_here <= 0.02);
                    worst = worst_here > worst ? worst_here : worst;
                    tried++;
                }
            image_free(&t);
            image_free(&img);
        }
    }
    printf("%d gain/offset pairs, worst vertex change %.4f px (tol 0.02)\n", tried, worst);
    assert_true(tried >= 15);
    free(mem);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(sheet_points_lie_on_the_true_distorted_edge),
        cmocka_unit_test(screen_and_printed_frame_give_their_inner_rectangle),
        cmocka_unit_test(rounded_corners_keep_points_off_the_rounding),
        cmocka_unit_test(clutter_around_the_sheet_changes_nothing),
        cmocka_unit_test(points_follow_sides_bent_by_distortion),
        cmocka_unit_test(hd_frames_are_measured_at_full_resolution),
        cmocka_unit_test(textured_surfaces_and_jpeg_frames),
        cmocka_unit_test(yuyv_luma_is_read_in_place),
        cmocka_unit_test(gain_and_offset_move_the_vertices_by_at_most_0_02_px),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
