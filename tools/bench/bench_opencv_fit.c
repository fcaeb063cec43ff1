/*
 * bench_opencv_fit.c: how faithful OpenCV's distortion forms are to the
 * paper's correction model, as a table of k against the largest deviation
 * over the image (the README's "OpenCV fit" table; `make bench`).
 *
 * Cameras: the paper's (800x600, f = 600, principal point (450, 320),
 * METHOD.md §9) and a wider one (1280x720, f = 500, centred: a 104 degree
 * diagonal field of view).
 */
#include <stdio.h>

#include "rectcal.h"

typedef struct {
    const char *name;
    rectcal_camera_t cam;
    int w, h;
} camera_case_t;

int main(void)
{
    static const camera_case_t cams[] = {
        {"paper 800x600 f600", {600.0, 600.0, 450.0, 320.0}, 800, 600},
        {"wide 1280x720 f500", {500.0, 500.0, 639.5, 359.5}, 1280, 720},
    };
    static const double ks[][2] = {
        {-0.10, 0.0}, {-0.05, 0.0}, {0.02, 0.0}, {0.05, 0.0}, {0.10, 0.0}, {0.10, 0.02},
        {0.25, 0.04}, {0.25, 0.0},  {0.40, 0.1}, {0.5, 0.0},
    };
    size_t c, i;
    int f;

    printf("| camera | k1 | k2 | r_max | plumb_bob max px | rms px | rational max px | rms px |"
           " undistort max px (pb / rat) |\n");
    printf("|---|---|---|---|---|---|---|---|---|\n");
    for (c = 0; c < sizeof(cams) / sizeof(cams[0]); c++)
        for (i = 0; i < sizeof(ks) / sizeof(ks[0]); i++) {
            rectcal_distortion_t d = {2, {ks[i][0], ks[i][1]}};
            rectcal_opencv_fit_t fit[RECTCAL_OPENCV_FORM_COUNT];
            rectcal_status_t st = RECTCAL_OK;
            for (f = 0; f < RECTCAL_OPENCV_FORM_COUNT && st == RECTCAL_OK; f++)
                st = rectcal_opencv_fit(&fit[f], (rectcal_opencv_form_t)f, &cams[c].cam, &d,
                                        cams[c].w, cams[c].h, NULL);
            if (st != RECTCAL_OK) {
                printf("| %s | %g | %g | %s |\n", cams[c].name, ks[i][0], ks[i][1],
                       rectcal_status_name(st));
                continue;
            }
            printf("| %s | %g | %g | %.3f | %.2e%s | %.1e | %.2e%s | %.1e | %.1e / %.1e | %.2f / %.2f |\n",
                   cams[c].name, ks[i][0], ks[i][1], fit[0].r_max, fit[0].max_px,
                   fit[0].monotonic ? "" : " (folds)", fit[0].rms_px, fit[1].max_px,
                   fit[1].monotonic ? "" : " (folds)", fit[1].rms_px, fit[0].max_undistort_px,
                   fit[1].max_undistort_px, fit[0].r_monotonic / fit[0].r_max, fit[1].r_monotonic / fit[1].r_max);
        }
    return 0;
}
