/*
 * test_opencv_model.cpp: the coefficients rectcal_opencv_fit outputs, fed
 * to OpenCV itself, reproduce the paper model within the deviations the fit
 * reports, across the frame:
 *   - cv::projectPoints of each ideal point lands within max_px of the
 *     paper's distorted pixel;
 *   - cv::undistortPoints of each distorted pixel lands within
 *     max_undistort_px of the paper's correction (OpenCV's iteration run
 *     to convergence: its default 5 rounds stop short for strong lenses,
 *     which is OpenCV's approximation, not the fit's);
 *   - rectcal_opencv_distort is OpenCV's projection (to 1e-9 px), so the
 *     library's own checks speak for OpenCV.
 * The points are a 53 x 41 grid over the frame's outer pixel edges, offset
 * from the fit's 256-wide check grid, so the fit never saw them.
 */
#include <cmath>
#include <cstdio>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "rectcal.h"

static int failures = 0;

#define CHECK_LE(got, bound, what)                                                       \
    do {                                                                                 \
        double g_ = (got), b_ = (bound);                                                 \
        if (!(g_ <= b_)) {                                                               \
            std::printf("FAIL %s: got %.6g, bound %.6g\n", (what), g_, b_);              \
            failures++;                                                                  \
        }                                                                                \
    } while (0)

struct Case {
    const char *name;
    rectcal_camera_t cam;
    int w, h;
    double k1, k2;
};

static void check_case(const Case &c, rectcal_opencv_form_t form)
{
    rectcal_distortion_t d = {2, {c.k1, c.k2}};
    rectcal_opencv_fit_t fit;
    rectcal_status_t st = rectcal_opencv_fit(&fit, form, &c.cam, &d, c.w, c.h, nullptr);
    if (st != RECTCAL_OK) {
        std::printf("FAIL %s %s: fit returned %s\n", c.name, rectcal_opencv_form_name(form),
                    rectcal_status_name(st));
        failures++;
        return;
    }
    cv::Matx33d K(c.cam.fx, 0, c.cam.u0, 0, c.cam.fy, c.cam.v0, 0, 0, 1);
    cv::Mat D(1, fit.n_coeffs, CV_64F);
    for (int i = 0; i < fit.n_coeffs; i++)
        D.at<double>(0, i) = fit.coeffs[i];

    const int nu = 53, nv = 41;
    std::vector<cv::Point3d> rays;
    std::vector<cv::Point2d> distorted, ideal, mine;
    for (int j = 0; j < nv; j++)
        for (int i = 0; i < nu; i++) {
            double ud = -0.5 + c.w * (i + 0.37) / (nu - 1 + 0.74);
            double vd = -0.5 + c.h * (j + 0.37) / (nv - 1 + 0.74);
            if (i == 0 && j == 0) { /* and the corner, where the worst case usually is */
                ud = -0.5;
                vd = -0.5;
            }
            double u, v, uo, vo;
            rectcal_correct(&u, &v, &c.cam, &d, ud, vd);
            distorted.emplace_back(ud, vd);
            ideal.emplace_back(u, v);
            rays.emplace_back((u - c.cam.u0) / c.cam.fx, (v - c.cam.v0) / c.cam.fy, 1.0);
            rectcal_opencv_distort(&uo, &vo, &c.cam, &fit, u, v);
            mine.emplace_back(uo, vo);
        }

    std::vector<cv::Point2d> projected, undistorted;
    cv::projectPoints(rays, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, projected);
    cv::undistortPoints(distorted, undistorted, K, D, cv::noArray(), K,
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 500,
                                         1e-14));

    double worst_proj = 0, worst_undist = 0, worst_mine = 0;
    for (size_t i = 0; i < rays.size(); i++) {
        worst_proj = std::max(worst_proj, cv::norm(projected[i] - distorted[i]));
        worst_undist = std::max(worst_undist, cv::norm(undistorted[i] - ideal[i]));
        worst_mine = std::max(worst_mine, cv::norm(projected[i] - mine[i]));
    }
    std::printf("%-26s %-19s projectPoints %.3g px (reported %.3g), undistortPoints %.3g px "
                "(reported %.3g), rectcal vs OpenCV %.2g px\n",
                c.name, rectcal_opencv_form_name(form), worst_proj, fit.max_px, worst_undist,
                fit.max_undistort_px, worst_mine);
    /* 1% of the reported value: the check grid is 3 px apart, the error
     * curve changes by less over that; 1e-9 px: rounding. */
    CHECK_LE(worst_proj, fit.max_px * 1.01 + 1e-9, "projectPoints vs reported max_px");
    /* undistortPoints iterates; 1e-6 px covers where its iteration stops. */
    CHECK_LE(worst_undist, fit.max_undistort_px * 1.01 + 1e-6,
             "undistortPoints vs reported max_undistort_px");
    CHECK_LE(worst_mine, 1e-9, "rectcal_opencv_distort vs projectPoints");
}

int main()
{
    const Case cases[] = {
        {"paper k=(0.25,0.04)", {600, 600, 450, 320}, 800, 600, 0.25, 0.04},
        {"paper k1=0.1", {600, 600, 450, 320}, 800, 600, 0.1, 0.0},
        {"paper k1=-0.1", {600, 600, 450, 320}, 800, 600, -0.1, 0.0},
        {"lambda 1.05, pp off", {820, 780, 700, 300}, 1024, 768, 0.12, 0.01},
        {"wide k1=0.1", {500, 500, 639.5, 359.5}, 1280, 720, 0.1, 0.0},
        {"no distortion", {1000, 1000, 640, 480}, 1280, 960, 0.0, 0.0},
    };
    for (const Case &c : cases)
        for (int f = 0; f < RECTCAL_OPENCV_FORM_COUNT; f++)
            check_case(c, (rectcal_opencv_form_t)f);
    if (failures) {
        std::printf("%d check(s) failed\n", failures);
        return 1;
    }
    std::printf("all OpenCV checks passed\n");
    return 0;
}
