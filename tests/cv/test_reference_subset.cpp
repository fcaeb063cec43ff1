/*
 * test_reference_subset.cpp: how much the reference calibration itself
 * moves when its own method sees only the corners rectcal uses. The
 * reference (reference_calibration.json, "k1k2_fx_eq_fy") is OpenCV's
 * calibrateCamera on every inner corner of every image used, square
 * pixels, k1 and k2, no tangential terms. rectcal sees only the corner
 * rows along the four sides of the inner rectangle (tools/corners2obs.sh),
 * and only as lines. Here OpenCV is run twice on the same corners.json:
 *   - every corner, the reference's flags: it must reproduce the
 *     reference (f to 1e-4, the principal point to 0.05 px), which checks
 *     the reading of the files;
 *   - the border corners only (their positions, more than rectcal's lines
 *     give): printed, the README's "Accuracy" quotes it. Measured:
 *     udacity-lane-camcal f +0.84%, cx -4.4 px; boofcv-sony-hx5v-chess
 *     f +0.93%, cx -7.5 px. Checked to move f by more than 0.5% on both:
 *     on these two sets the corners do not fit one pinhole camera with two
 *     radial terms to 1% (the reference fits its corners to 0.89 and
 *     0.18 px rms), so a method that sees part of them lands elsewhere.
 * A third radial term (CALIB_FIX_K3 off) moves neither by more than 0.15%.
 */
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

extern "C" {
#include "json.h"
}

static int failures = 0;

#define CHECK(cond, ...)                                                                  \
    do {                                                                                  \
        if (!(cond)) {                                                                    \
            std::printf("FAIL: ");                                                        \
            std::printf(__VA_ARGS__);                                                     \
            std::printf("\n");                                                            \
            failures++;                                                                   \
        }                                                                                 \
    } while (0)

static std::string data_dir()
{
    const char *d = std::getenv("RECTCAL_TESTDATA");
    return d ? d : "tests/data";
}

struct Fit {
    double rms, f, cx, cy;
};

static Fit calibrate(const std::vector<std::vector<cv::Point3f>> &obj,
                     const std::vector<std::vector<cv::Point2f>> &img, cv::Size size, bool k3)
{
    cv::Mat K = cv::Mat::eye(3, 3, CV_64F), D;
    std::vector<cv::Mat> rv, tv;
    int flags = cv::CALIB_FIX_ASPECT_RATIO | cv::CALIB_ZERO_TANGENT_DIST |
                (k3 ? 0 : cv::CALIB_FIX_K3);
    Fit r;
    r.rms = cv::calibrateCamera(obj, img, size, K, D, rv, tv, flags);
    r.f = K.at<double>(0, 0);
    r.cx = K.at<double>(0, 2);
    r.cy = K.at<double>(1, 2);
    return r;
}

static void one_set(const char *set)
{
    std::string dir = data_dir() + "/" + set;
    char err[256];
    json_value_t *corners = json_parse_file((dir + "/corners.json").c_str(), err, sizeof(err));
    json_value_t *ref = json_parse_file((dir + "/reference_calibration.json").c_str(), err,
                                        sizeof(err));
    if (!corners || !ref) {
        std::printf("FAIL %s: %s\n", set, err);
        failures++;
        json_free(corners);
        json_free(ref);
        return;
    }
    const json_value_t *cal = json_get(json_get(ref, "calibrations"), "k1k2_fx_eq_fy");
    const json_value_t *used = json_get(ref, "images_used");
    const json_value_t *inner = json_get(json_get(corners, "pattern"), "inner_corners");
    const json_value_t *images = json_get(corners, "images");
    int nx = (int)json_at(inner, 0)->number, ny = (int)json_at(inner, 1)->number;
    double ref_f = json_get(cal, "fx")->number, ref_cx = json_get(cal, "cx")->number,
           ref_cy = json_get(cal, "cy")->number;
    std::vector<std::vector<cv::Point3f>> obj_all, obj_border;
    std::vector<std::vector<cv::Point2f>> img_all, img_border;
    cv::Size size;
    for (int i = 0; i < images->count; i++) {
        const json_value_t *im = json_at(images, i), *found = json_get(im, "found");
        const char *file = json_get(im, "file")->string;
        bool is_used = false;
        for (int u = 0; u < used->count; u++)
            if (std::strcmp(json_at(used, u)->string, file) == 0)
                is_used = true;
        if (!found || !found->number || !is_used)
            continue;
        const json_value_t *pts = json_get(im, "all_corners");
        std::vector<cv::Point3f> oa, ob;
        std::vector<cv::Point2f> ia, ib;
        size = cv::Size((int)json_get(im, "width")->number, (int)json_get(im, "height")->number);
        for (int k = 0; k < pts->count; k++) {
            const json_value_t *p = json_at(pts, k);
            int gi = k % nx, gj = k / nx;
            cv::Point3f o((float)gi, (float)gj, 0.0f);
            cv::Point2f q((float)json_at(p, 0)->number, (float)json_at(p, 1)->number);
            oa.push_back(o);
            ia.push_back(q);
            if (gi == 0 || gj == 0 || gi == nx - 1 || gj == ny - 1) {
                ob.push_back(o);
                ib.push_back(q);
            }
        }
        obj_all.push_back(oa);
        img_all.push_back(ia);
        obj_border.push_back(ob);
        img_border.push_back(ib);
    }
    CHECK((int)obj_all.size() == used->count, "%s: %zu images with corners, %d used", set,
          obj_all.size(), used->count);
    Fit all = calibrate(obj_all, img_all, size, false);
    Fit border = calibrate(obj_border, img_border, size, false);
    Fit border3 = calibrate(obj_border, img_border, size, true);
    std::printf("%s: reference f %.2f, cx, cy %.2f, %.2f\n", set, ref_f, ref_cx, ref_cy);
    std::printf("%s: OpenCV, every corner (%zu images): f %.2f (%+.2f%%), cx, cy %.2f, %.2f, "
                "rms %.3f px\n",
                set, obj_all.size(), all.f, 100.0 * (all.f / ref_f - 1.0), all.cx, all.cy,
                all.rms);
    std::printf("%s: OpenCV, the border corners only: f %.2f (%+.2f%%), cx, cy %.2f, %.2f "
                "(%+.1f, %+.1f px), rms %.3f px; with k3: f %+.2f%%\n",
                set, border.f, 100.0 * (border.f / ref_f - 1.0), border.cx, border.cy,
                border.cx - ref_cx, border.cy - ref_cy, border.rms,
                100.0 * (border3.f / ref_f - 1.0));
    CHECK(std::fabs(all.f / ref_f - 1.0) < 1e-4, "%s: every corner does not reproduce f", set);
    CHECK(std::hypot(all.cx - ref_cx, all.cy - ref_cy) < 0.05,
          "%s: every corner does not reproduce the principal point", set);
    CHECK(std::fabs(border.f / ref_f - 1.0) > 0.005,
          "%s: the border corners now agree with every corner to 0.5%%: revisit the README", set);
    CHECK(std::fabs(border3.f / border.f - 1.0) < 0.0015, "%s: k3 moves f by more than 0.15%%",
          set);
    json_free(corners);
    json_free(ref);
}

int main()
{
    one_set("udacity-lane-camcal");
    one_set("boofcv-sony-hx5v-chess");
    if (failures) {
        std::printf("%d failure(s)\n", failures);
        return 1;
    }
    std::printf("ok\n");
    return 0;
}
