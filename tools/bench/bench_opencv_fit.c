/*
 * bench_opencv_fit.c: how faithful OpenCV's distortion forms are to the
 * paper's correction model: the largest deviation over the frame against
 * k and the field of view (the README's "OpenCV fit" tables; `make bench`).
 *
 * Table 1: the paper's camera (800x600, f = 600, principal point
 * (450, 320), METHOD.md §9), whose farthest corner is 0.92 focal lengths
 * from the principal point (a 43 degree half-angle).
 * Table 2: plumb_bob against k1 and the field of view: an 800x600 frame,
 * centred principal point, f chosen so the corner (500 px from the centre)
 * lies at r focal lengths (half-angle atan r).
 * Both deviations are distorted-pixel maxima over the whole frame, as the
 * files report them; "folds" marks a fit that is not monotonic over the
 * frame (never written to a file when the other form is).
 */
#include <math.h>
#include <stdio.h>

#include "rectcal.h"

static int fit_both(rectcal_opencv_fit_t fit[RECTCAL_OPENCV_FORM_COUNT],
                    const rectcal_camera_t *cam, double k1, double k2, int w, int h)
{
    rectcal_distortion_t d = {2, {k1, k2}};
    int f;
    for (f = 0; f < RECTCAL_OPENCV_FORM_COUNT; f++)
        if (rectcal_opencv_fit(&fit[f], (rectcal_opencv_form_t)f, cam, &d, w, h, NULL) !=
            RECTCAL_OK)
            return 0;
    return 1;
}

static void cell(const rectcal_opencv_fit_t *f)
{
    printf(" %.1e%s |", f->max_px, f->monotonic ? "" : " folds");
}

int main(void)
{
    static const double ks[][2] = {
        {-0.10, 0.0}, {-0.05, 0.0}, {0.02, 0.0}, {0.05, 0.0}, {0.10, 0.0},
        {0.10, 0.02}, {0.15, 0.02}, {0.25, 0.0}, {0.25, 0.04}, {0.40, 0.10},
    };
    static const double k1s[] = {-0.10, -0.05, 0.02, 0.05, 0.10, 0.15, 0.25};
    static const double rs[] = {0.5, 0.75, 1.0, 1.25, 1.5};
    const rectcal_camera_t paper = {600.0, 600.0, 450.0, 320.0};
    rectcal_opencv_fit_t fit[RECTCAL_OPENCV_FORM_COUNT];
    size_t i, j;

    printf("Table 1: the paper's camera (800x600, f = 600, corner at r = 0.92)\n\n");
    printf("| k1 | k2 | plumb_bob max px | plumb_bob rms px | rational max px | "
           "rational rms px | undistort max px (plumb_bob / rational) |\n");
    printf("|---|---|---|---|---|---|---|\n");
    for (i = 0; i < sizeof(ks) / sizeof(ks[0]); i++) {
        if (!fit_both(fit, &paper, ks[i][0], ks[i][1], 800, 600)) {
            printf("| %g | %g | no fit |\n", ks[i][0], ks[i][1]);
            continue;
        }
        printf("| %g | %g |", ks[i][0], ks[i][1]);
        cell(&fit[0]);
        printf(" %.1e |", fit[0].rms_px);
        cell(&fit[1]);
        printf(" %.1e | %.1e / %.1e |\n", fit[1].rms_px, fit[0].max_undistort_px,
               fit[1].max_undistort_px);
    }

    printf("\nTable 2: plumb_bob (rational_polynomial) max px against k1 (k2 = 0) and the\n"
           "distance r of the frame's corner from the principal point, in focal lengths\n"
           "(800x600, centred, f = 500 / r)\n\n");
    printf("| k1 |");
    for (j = 0; j < sizeof(rs) / sizeof(rs[0]); j++)
        printf(" r = %.2f (%.0f deg) |", rs[j], atan(rs[j]) * 180.0 / 3.14159265358979);
    printf("\n|---|");
    for (j = 0; j < sizeof(rs) / sizeof(rs[0]); j++)
        printf("---|");
    printf("\n");
    for (i = 0; i < sizeof(k1s) / sizeof(k1s[0]); i++) {
        printf("| %g |", k1s[i]);
        for (j = 0; j < sizeof(rs) / sizeof(rs[0]); j++) {
            rectcal_camera_t cam = {500.0 / rs[j], 500.0 / rs[j], 399.5, 299.5};
            if (!fit_both(fit, &cam, k1s[i], 0.0, 800, 600)) {
                printf(" correction folds in the frame |");
                continue;
            }
            printf(" %.1e%s (%.0e) |", fit[0].max_px, fit[0].monotonic ? "" : " folds",
                   fit[1].max_px);
        }
        printf("\n");
    }
    return 0;
}
