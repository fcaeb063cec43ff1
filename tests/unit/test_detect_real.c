/*
 * test_detect_real.c: the detector on real photos nobody here made:
 * tests/data/boofcv-sony-hx5v-chess (BoofCV-Data, CC BY 4.0, SOURCE.txt),
 * 13 JPEG frames of a chessboard printed on a US-letter sheet lying on a
 * wooden desk, taken by a compact camera with strong barrel distortion.
 * The target is the white sheet itself (8.5 x 11 in).
 *
 * sheet.txt (judged by eye) says in which frames the sheet is fully in
 * view. There the detector must find it: status ok, at least 50 points
 * per side covering at least 70% of it, the points close to one smooth
 * curve per side (rms to the side's quadratic <= 0.3 px: paper edges and
 * JPEG are rougher than rendered frames), and the quad must be the sheet's:
 * every chessboard corner found by OpenCV (corners.json) lies inside it,
 * at least 10 px from its sides (the board is printed on the sheet with a
 * margin of about a square). In the other frames it must say
 * cut_by_border, never report a quad. Then the sheet calibrates the
 * camera (the_sheet_calibrates_the_camera).
 */
#include "testutil.h"

#include <string.h>

#include "detect_io.h"
#include "json.h"

#define SET "boofcv-sony-hx5v-chess"

/* Signed distance of (u, v) inside the quad (positive inside; the
 * detector's quads run clockwise on screen). */
static double inside_distance(const double q[4][2], double u, double v)
{
    double worst = 1e30;
    int k;
    for (k = 0; k < 4; k++) {
        const double *a = q[k], *b = q[(k + 1) & 3];
        double ex = b[0] - a[0], ey = b[1] - a[1], len = sqrt(ex * ex + ey * ey);
        double d = -((u - a[0]) * ey - (v - a[1]) * ex) / len;
        worst = d < worst ? d : worst;
    }
    return worst;
}

static const json_value_t *corners_of(const json_value_t *root, const char *file)
{
    const json_value_t *images = json_get(root, "images");
    int i;
    for (i = 0; images && i < images->count; i++) {
        const json_value_t *im = json_at(images, i), *f = json_get(im, "file");
        if (f && f->string && strcmp(f->string, file) == 0)
            return json_get(im, "all_corners");
    }
    return NULL;
}

static void the_sheet_is_found_where_it_is_fully_in_view(void **state)
{
    char path[512], line[512], err[512];
    FILE *list;
    json_value_t *corners;
    rectcal_detect_params_t p = rectcal_detect_params_default();
    int n_ok = 0, n_cut = 0;
    (void)state;
    snprintf(path, sizeof(path), "%s/" SET "/corners.json", testdata_dir());
    corners = json_parse_file(path, err, sizeof(err));
    if (!corners)
        fail_msg("%s: %s", path, err);
    snprintf(path, sizeof(path), "%s/" SET "/sheet.txt", testdata_dir());
    list = fopen(path, "r");
    assert_non_null(list);
    while (fgets(line, sizeof(line), list)) {
        char file[64], expect[16];
        detect_io_frame_t *f;
        const rectcal_detection_t *d;
        image_status_t st;
        int k;
        if (line[0] == '#' || sscanf(line, "%63s %15s", file, expect) != 2)
            continue;
        snprintf(path, sizeof(path), "%s/" SET "/%s", testdata_dir(), file);
        f = malloc(sizeof(*f));
        assert_non_null(f);
        st = detect_io_frame(f, path, &p, err, sizeof(err));
        if (st != IMAGE_OK)
            fail_msg("%s", err);
        d = &f->det;
        printf("%s (expected %s): %s (%s)", file, expect, rectcal_status_name(d->status), d->detail);
        if (strcmp(expect, "ok") == 0) {
            const json_value_t *cs = corners_of(corners, file);
            double closest = 1e30;
            int i;
            assert_status(d->status, RECTCAL_OK);
            assert_non_null(cs);
            for (i = 0; i < cs->count; i++) {
                const json_value_t *c = json_at(cs, i);
                double dist = inside_distance(d->quad, json_at(c, 0)->number, json_at(c, 1)->number);
                closest = dist < closest ? dist : closest;
            }
            printf(", points %d %d %d %d, coverage >= %.2f, rms to the side curves %.3f px, "
                   "blur %.2f px, chessboard corners >= %.1f px inside, score %.2f\n",
                   d->view.n[0], d->view.n[1], d->view.n[2], d->view.n[3], d->score.coverage,
                   d->score.straightness_px, d->score.blur_px, closest, d->score.total);
            for (k = 0; k < 4; k++) {
                assert_true(d->view.n[k] >= 50);
                assert_true(d->side[k].coverage >= 0.7);
                assert_true(d->side[k].rms_px <= 0.3);
            }
            assert_true(closest >= 10.0);
            n_ok++;
        } else {
            printf("\n");
            assert_status(d->status, RECTCAL_ERR_CUT_BY_BORDER);
            for (k = 0; k < 4; k++)
                assert_int_equal(d->view.n[k], 0);
            n_cut++;
        }
        detect_io_frame_free(f);
        free(f);
    }
    fclose(list);
    json_free(corners);
    printf("sheet found in %d frames, cut_by_border in %d\n", n_ok, n_cut);
    assert_int_equal(n_ok + n_cut, 13);
    assert_true(n_ok >= 4);
}

/*
 * Issue 3's end to end on these photos: the sheet's edge points, as the
 * detector finds them in frames 02, 06 and 13 (the frames rectcal
 * calibrate keeps: 01 is too frontal, its long sides meet 213 diagonals
 * away; the others are cut), calibrate the camera: f within 2% of
 * BoofCV's intrinsic.yaml (fx 701.01) and the sheet's aspect within 1% of
 * 11/8.5 or its inverse. The limit is the sheet: curled paper, its sides
 * 0.06-0.35 px from straight after BoofCV's own undistortion (README).
 * Both methods, and the paper's stage on all three frames (no view left
 * out and joined later, no fallback): before the distortion-first start
 * and the input-label preference (lib/alternate.c, lib/lsolve.c) the paper's
 * t = 0 solve found no valid root with the three, the refined method
 * joined a frame (f -0.007%) and method paper failed.
 */
static void the_sheet_calibrates_the_camera(void **state)
{
    static const char *const frames[] = {"frame02.jpg", "frame06.jpg", "frame13.jpg"};
    static detect_io_frame_t f[3];
    rectcal_detect_params_t dp = rectcal_detect_params_default();
    rectcal_view_t views[3];
    static rectcal_result_t r;
    size_t size = rectcal_calib_size(3, RECTCAL_DETECT_MAX_POINTS_PER_SIDE);
    void *mem = malloc(size);
    rectcal_calib_t *c = rectcal_calib_init(mem, size, 3, RECTCAL_DETECT_MAX_POINTS_PER_SIDE);
    const double fx_ref = 701.0116882676376, aspect = 11.0 / 8.5;
    int i, m;
    (void)state;
    assert_non_null(c);
    for (i = 0; i < 3; i++) {
        char path[512], err[512];
        snprintf(path, sizeof(path), "%s/" SET "/%s", testdata_dir(), frames[i]);
        if (detect_io_frame(&f[i], path, &dp, err, sizeof(err)) != IMAGE_OK)
            fail_msg("%s", err);
        assert_status(f[i].det.status, RECTCAL_OK);
        views[i] = f[i].det.view;
    }
    for (m = 0; m < 2; m++) {
        rectcal_calib_params_t p = rectcal_calib_params_default();
        double ea;
        p.method = m ? RECTCAL_METHOD_PAPER : RECTCAL_METHOD_REFINED;
        assert_status(rectcal_calib_solve(c, &r, views, 3, 640, 480, &p), RECTCAL_OK);
        ea = fmin(fabs(r.aspect - aspect) / aspect, fabs(r.aspect - 1.0 / aspect) * aspect);
        printf("frames 02, 06, 13, method %s: fx %.2f (intrinsic.yaml %.2f, %+.2f%%), u0 %.1f v0 "
               "%.1f (308.5, 246.8), aspect %.4f (11/8.5 = %.4f, %.2f%% off), k %.4f %.4f, "
               "stop %s\n",
               m ? "paper" : "refined", r.cam.fx, fx_ref, 100.0 * (r.cam.fx / fx_ref - 1.0),
               r.cam.u0, r.cam.v0, r.aspect, aspect, 100.0 * ea, r.dist.k[0], r.dist.k[1],
               rectcal_stop_name(r.stop_reason));
        assert_rel(r.cam.fx, fx_ref, 0.02, "fx against intrinsic.yaml");
        assert_true(ea <= 0.01);
        assert_int_equal(r.joined_views, 0);
        assert_true(r.stop_reason == RECTCAL_STOP_RULE);
    }
    for (i = 0; i < 3; i++)
        detect_io_frame_free(&f[i]);
    free(mem);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_sheet_is_found_where_it_is_fully_in_view),
        cmocka_unit_test(the_sheet_calibrates_the_camera),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
