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
 * cut_by_border, never report a quad.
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_sheet_is_found_where_it_is_fully_in_view),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
