/*
 * test_calfile_yaml.cpp: PREFIX.yaml as cv::FileStorage reads it. The
 * camera matrix, the distortion coefficients (bit-exact: the writer prints
 * numbers that round-trip), the frame size and rectcal's own keys come back
 * as written; the coefficients read from the file, fed to cv::projectPoints,
 * reproduce the paper model within the deviation the file states; and a
 * string with quotes and backslashes survives.
 */
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <unistd.h>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

extern "C" {
#include "calfile.h"
}

static int failures = 0;

#define CHECK(cond, ...)                                                                 \
    do {                                                                                 \
        if (!(cond)) {                                                                   \
            std::printf("FAIL %s:%d: ", __FILE__, __LINE__);                             \
            std::printf(__VA_ARGS__);                                                    \
            std::printf("\n");                                                           \
            failures++;                                                                  \
        }                                                                                \
    } while (0)

static rectcal_result_t paper_result(double k1, double k2)
{
    rectcal_result_t r;
    std::memset(&r, 0, sizeof(r));
    r.status = RECTCAL_OK;
    r.method = RECTCAL_METHOD_REFINED;
    r.cam.fx = 600.0 + 1.0 / 3.0; /* not a short decimal: tests the round trip */
    r.cam.fy = 600.25;
    r.cam.u0 = 450.1;
    r.cam.v0 = 319.9;
    r.lambda = r.cam.fx / r.cam.fy;
    r.dist.n = 2;
    r.dist.k[0] = k1;
    r.dist.k[1] = k2;
    r.aspect = 0.75;
    r.rms_px = 0.05;
    r.n_views = 3;
    r.has_sigma = 1;
    r.sigma.fx = 0.5;
    r.sigma.fy = 0.5;
    r.sigma.u0 = 0.3;
    r.sigma.v0 = 0.4;
    r.sigma.k[0] = 1e-4;
    r.sigma.k[1] = 2e-5;
    r.sigma.aspect = 1e-3;
    r.sigma.lambda = 0.0;
    r.has_jackknife = 1;
    r.sigma_jackknife = r.sigma;
    r.sigma_jackknife.fx = 1.25;
    r.sigma_jackknife.k[1] = 7e-5;
    r.noise_px = 0.05;
    return r;
}

static void check_file(double k1, double k2, rectcal_opencv_form_t want)
{
    char path[] = "/tmp/rectcal-calfile-XXXXXX";
    int fd = mkstemp(path);
    CHECK(fd >= 0, "mkstemp");
    FILE *out = fdopen(fd, "w");
    rectcal_result_t r = paper_result(k1, k2);
    calfile_meta_t meta = {800, 600, "front \"left\"", "solve a\\b.obs", nullptr,
                           "2024-05-01T12:00:00Z", 0.0};
    calfile_opencv_t o;
    char msg[256];
    CHECK(calfile_check_result(&r, &meta, msg, sizeof(msg)) == 0, "check_result: %s", msg);
    CHECK(calfile_opencv_compute(&o, &r, 800, 600, 0.0) == RECTCAL_OK, "opencv fit");
    CHECK(o.chosen == want, "chosen %s, want %s", rectcal_opencv_form_name(o.chosen),
          rectcal_opencv_form_name(want));
    CHECK(calfile_write_opencv_yaml(out, &r, &o, &meta) == 0, "write");
    std::fclose(out);

    cv::FileStorage fs(path, cv::FileStorage::READ);
    CHECK(fs.isOpened(), "FileStorage could not open %s", path);
    cv::Mat K, D;
    fs["camera_matrix"] >> K;
    fs["distortion_coefficients"] >> D;
    CHECK(K.rows == 3 && K.cols == 3 && K.type() == CV_64F, "camera_matrix shape");
    CHECK(K.at<double>(0, 0) == r.cam.fx && K.at<double>(1, 1) == r.cam.fy &&
              K.at<double>(0, 2) == r.cam.u0 && K.at<double>(1, 2) == r.cam.v0 &&
              K.at<double>(2, 2) == 1.0 && K.at<double>(0, 1) == 0.0,
          "camera_matrix values (fx read %.17g, written %.17g)", K.at<double>(0, 0), r.cam.fx);
    const rectcal_opencv_fit_t &f = o.fits[o.chosen];
    CHECK((int)D.total() == f.n_coeffs, "distortion_coefficients: %d values, want %d",
          (int)D.total(), f.n_coeffs);
    for (int i = 0; i < f.n_coeffs && i < (int)D.total(); i++)
        CHECK(D.at<double>(i) == f.coeffs[i], "coefficient %d: read %.17g, written %.17g", i,
              D.at<double>(i), f.coeffs[i]);
    CHECK((int)fs["image_width"] == 800 && (int)fs["image_height"] == 600, "image size");
    CHECK((std::string)fs["distortion_model"] == rectcal_opencv_form_name(o.chosen),
          "distortion_model '%s'", ((std::string)fs["distortion_model"]).c_str());
    CHECK((std::string)fs["camera_name"] == "front \"left\"", "camera_name '%s'",
          ((std::string)fs["camera_name"]).c_str());
    CHECK((std::string)fs["source"] == "solve a\\b.obs", "source '%s'",
          ((std::string)fs["source"]).c_str());
    CHECK((std::string)fs["calibration_time"] == "2024-05-01T12:00:00Z", "calibration_time");
    CHECK((std::string)fs["rectcal_format"] == CALFILE_YAML_FORMAT, "rectcal_format");
    CHECK((double)fs["distortion_max_deviation_px"] == f.max_px, "max deviation");
    CHECK((double)fs["distortion_tolerance_px"] == o.tol_px, "tolerance");
    CHECK((int)fs["distortion_meets_tolerance"] == o.meets, "meets");
    std::vector<double> k;
    fs["paper_k"] >> k;
    CHECK(k.size() == 2 && k[0] == k1 && k[1] == k2, "paper_k");
    CHECK((double)fs["aspect"] == 0.75 && (double)fs["lambda"] == r.lambda, "aspect, lambda");
    cv::FileNode s = fs["sigma"];
    CHECK(s.isMap() && (double)s["fx"] == 0.5 && (double)s["v0"] == 0.4, "sigma map");
    std::vector<double> sk;
    s["k"] >> sk;
    CHECK(sk.size() == 2 && sk[1] == 2e-5, "sigma k");
    cv::FileNode j = fs["sigma_jackknife"];
    CHECK(j.isMap() && (double)j["fx"] == 1.25 && (double)j["v0"] == 0.4, "sigma_jackknife map");
    j["k"] >> sk;
    CHECK(sk.size() == 2 && sk[1] == 7e-5, "sigma_jackknife k");
    fs.release();

    /* The file's coefficients, through OpenCV, against the paper model. */
    std::vector<cv::Point3d> rays;
    std::vector<cv::Point2d> distorted, projected;
    for (int j = 0; j <= 30; j++)
        for (int i = 0; i <= 40; i++) {
            double ud = -0.5 + 800.0 * i / 40, vd = -0.5 + 600.0 * j / 30, u, v;
            rectcal_correct(&u, &v, &r.cam, &r.dist, ud, vd);
            rays.emplace_back((u - r.cam.u0) / r.cam.fx, (v - r.cam.v0) / r.cam.fy, 1.0);
            distorted.emplace_back(ud, vd);
        }
    cv::projectPoints(rays, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, projected);
    double worst = 0;
    for (size_t i = 0; i < rays.size(); i++)
        worst = std::max(worst, cv::norm(projected[i] - distorted[i]));
    std::printf("k = (%g, %g): %s, file says max %.3g px, OpenCV from the file %.3g px\n", k1,
                k2, rectcal_opencv_form_name(o.chosen), f.max_px, worst);
    /* 1%: the grid here is not the fit's check grid (see test_opencv_model). */
    CHECK(worst <= f.max_px * 1.01 + 1e-9, "projectPoints from the file: %.6g > %.6g", worst,
          f.max_px);
    unlink(path);
}

/* The files calfile_write puts on disk (atomically, through atomic.h):
 * FileStorage reads PREFIX.yaml, and also the JSON (FileStorage reads JSON
 * too), whose "fx" and "opencv" agree with the YAML. */
static void check_written_files()
{
    char dir[] = "/tmp/rectcal-calfile-XXXXXX";
    CHECK(mkdtemp(dir) != nullptr, "mkdtemp");
    std::string prefix = std::string(dir) + "/cam";
    rectcal_result_t r = paper_result(0.1, 0.0);
    calfile_meta_t meta = {800, 600, "cam0", "test", nullptr, nullptr, 0.0};
    calfile_opencv_t o;
    char msg[512];
    CHECK(calfile_write(prefix.c_str(), &r, nullptr, &meta, &o, msg, sizeof(msg)) == 0,
          "calfile_write: %s", msg);
    cv::FileStorage y(prefix + ".yaml", cv::FileStorage::READ);
    cv::FileStorage j(prefix + ".json", cv::FileStorage::READ);
    CHECK(y.isOpened() && j.isOpened(), "FileStorage cannot open the written files");
    cv::Mat K, D;
    y["camera_matrix"] >> K;
    y["distortion_coefficients"] >> D;
    CHECK(K.at<double>(0, 0) == r.cam.fx, "fx in the .yaml");
    CHECK((double)j["fx"] == r.cam.fx, "fx in the .json");
    CHECK((std::string)j["opencv"]["chosen"] == (std::string)y["distortion_model"],
          "the .json's chosen form is the .yaml's");
    std::vector<double> jd;
    j["opencv"][(std::string)y["distortion_model"]]["coefficients"] >> jd;
    CHECK(jd.size() == D.total(), "coefficient count .json vs .yaml");
    for (size_t i = 0; i < jd.size() && i < D.total(); i++)
        CHECK(jd[i] == D.at<double>((int)i), "coefficient %d: .json %.17g, .yaml %.17g", (int)i,
              jd[i], D.at<double>((int)i));
    std::string date = (std::string)y["calibration_time"];
    CHECK(date.size() == 20 && date == (std::string)j["date"],
          "one date in both files ('%s' vs '%s')", date.c_str(),
          ((std::string)j["date"]).c_str());
    y.release();
    j.release();
    for (const char *s : {".yaml", ".ros.yaml", ".json"})
        unlink((prefix + s).c_str());
    rmdir(dir);
}

int main()
{
    check_written_files();
    check_file(0.05, 0.0, RECTCAL_OPENCV_PLUMB_BOB);  /* mild: plumb_bob meets 0.02 px */
    check_file(0.25, 0.04, RECTCAL_OPENCV_RATIONAL);  /* the paper's: it does not */
    if (failures) {
        std::printf("%d check(s) failed\n", failures);
        return 1;
    }
    std::printf("all FileStorage checks passed\n");
    return 0;
}
