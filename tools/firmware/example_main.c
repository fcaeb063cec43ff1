/*
 * example_main.c: the smallest firmware that calibrates its camera with
 * librectcal: grab frames, detect the rectangle, keep VIEWS views, solve.
 * camera_grab() is the board's; README "Linking into firmware" says how
 * this is built (make cross) and run under qemu with a synthetic camera.
 */
#include <string.h>

#include "board.h"
#include "rectcal.h"

#define W 640
#define H 480
#define VIEWS 3
#define PTS RECTCAL_DETECT_MAX_POINTS_PER_SIDE /* the most the detector gives */

int camera_grab(uint8_t *gray, int width, int height); /* 0: a new frame */

static uint8_t frame[W * H];
/* Detector and solver workspace, in the boards' external RAM, sized at
 * compile time by the headers' bounds (the queries below are exact). */
static unsigned char arena[RECTCAL_DETECTOR_SIZE_BOUND(W, H) + RECTCAL_CALIB_SIZE_BOUND(VIEWS)]
    BOARD_PSRAM;
static double pts[VIEWS][4][2 * PTS] BOARD_PSRAM;
static rectcal_result_t res;

int main(void)
{
    size_t dn = rectcal_detector_size(W, H), cn = rectcal_calib_size(VIEWS, PTS);
    rectcal_detector_t *det;
    rectcal_calib_t *cal;
    rectcal_detect_params_t dp = rectcal_detect_params_default();
    rectcal_calib_params_t cp = rectcal_calib_params_default();
    rectcal_image_t img = {W, H, W, 1, frame};
    rectcal_view_t views[VIEWS];
    int n = 0, s;

    if (dn == 0 || cn == 0 || dn + cn > sizeof(arena))
        return 1; /* size the arena from the two queries */
    det = rectcal_detector_init(arena, dn, W, H);
    cal = rectcal_calib_init(arena + dn, cn, VIEWS, PTS);
    if (!det || !cal)
        return 1;
    while (n < VIEWS && camera_grab(frame, W, H) == 0) {
        rectcal_detection_t d;
        if (rectcal_detect(det, &d, &img, &dp) != RECTCAL_OK)
            continue; /* no rectangle, blurred, cut by the border, ... */
        for (s = 0; s < 4; s++) { /* d.view lives in det: copy it out */
            memcpy(pts[n][s], d.view.pts[s], 2 * sizeof(double) * (size_t)d.view.n[s]);
            views[n].pts[s] = pts[n][s];
            views[n].n[s] = d.view.n[s];
        }
        n++;
    }
    if (rectcal_calib_solve(cal, &res, views, n, W, H, &cp) != RECTCAL_OK)
        return 2; /* res.status and rectcal_status_str() say why */
    board_write(rectcal_status_name(res.status)); /* res.cam, res.dist: the calibration */
    board_write("\n");
    return 0;
}
