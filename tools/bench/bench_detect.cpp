/*
 * bench_detect.cpp: the rectangle detector side by side with AprilTag's
 * quad detector and an OpenCV contour pipeline on the same rendered frames
 * (the README's detector speed table; `make bench`).
 *
 * Frames: issue 3's conditions (tools/common/render.h, its defaults: edge
 * contrast 100 grey levels, blur 0.8 px, noise 2, k1 = 0.1), an A4 sheet
 * at 40% or more of the width, tilts up to 30 degrees, 12 fixed views at
 * 640x480 and 12 at 1280x720 (the same field of view). For each method and
 * frame: the median CPU time of 9 runs (the process's, CLOCK_PROCESS_CPUTIME_ID:
 * steadier than wall time on a shared machine; every method on one thread,
 * OpenCV's pool switched off), and the error of the
 * quad's vertices against the true distorted vertices (each true vertex to
 * the nearest reported one), over the frames where the method returned a
 * quad at all.
 *
 * The methods:
 *   rectcal          rectcal_detect, everything: segmentation, sub-pixel
 *                    edge points along the sides, vertices from them;
 *   apriltag         apriltag_quad_thresh (libapriltag 3.3, Debian): its
 *                    adaptive threshold, clustering and quad fit, on the
 *                    full-resolution frame (quad_decimate 1), with tag
 *                    families of both border polarities so a bright sheet
 *                    on a dark desk qualifies; the largest quad;
 *   apriltag /2      the same on the frame decimated by 2 (its default
 *                    quad_decimate), corners scaled back as apriltag.c does;
 *   opencv           Otsu threshold, findContours, approxPolyDP (2% of the
 *                    perimeter), the largest convex 4-gon; integer contour
 *                    corners;
 *   opencv + lines   the same, then each side's line fitted (cv::fitLine,
 *                    least squares) to the contour points between the
 *                    corners, away from them, and the corners intersected.
 * AprilTag and OpenCV report a quad, not edge points; only rectcal's
 * points (and so its vertices) follow sides bent by distortion.
 */
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

extern "C" {
#include "render.h"
#include "rectcal/detect.h"

#include <apriltag/apriltag.h>
#include <apriltag/common/zarray.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagStandard41h12.h>
/* Exported by libapriltag (apriltag_quad_thresh.c), not in its headers. */
zarray_t *apriltag_quad_thresh(apriltag_detector_t *td, image_u8_t *im);
}

static const int RUNS = 9;
static const int VIEWS = 12;

static double cpu_ms()
{
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return 1e3 * (double)t.tv_sec + 1e-6 * (double)t.tv_nsec;
}

struct Quad {
    bool found;
    double p[4][2];
};

static scene_t sheet_scene(int w, int h)
{
    scene_t s;
    std::memset(&s, 0, sizeof(s));
    s.width = w;
    s.height = h;
    s.cam.fx = s.cam.fy = 600.0 * w / 640.0;
    s.cam.u0 = 0.5 * w + 2.3;
    s.cam.v0 = 0.5 * h - 3.1;
    s.dist.n = 1;
    s.dist.k[0] = 0.1;
    s.ab = 21.0;
    s.bc = 29.7;
    s.n_views = 1;
    s.points_per_side = 10;
    s.inverse = RECTCAL_INVERSE_NEWTON;
    return s;
}

static double tilt_deg(const scene_t *s)
{
    double R[9];
    scene_rotation(R, s, 0);
    return std::acos(std::fabs(R[8])) * 180.0 / M_PI;
}

/* A view within the conditions (any roll, tilt <= 30 degrees, the
 * sheet >= 40% of the width, 10 px inside the frame). */
static void random_view(scene_t *s, scene_rng_t *rng)
{
    for (;;) {
        double uv[8], lo = 1e30, hi = -1e30;
        s->angles_deg[0][0] = (scene_rng_uniform(rng) * 2 - 1) * 180.0;
        s->angles_deg[0][1] = (scene_rng_uniform(rng) * 2 - 1) * 30.0;
        s->angles_deg[0][2] = (scene_rng_uniform(rng) * 2 - 1) * 30.0;
        s->T[0][0] = (scene_rng_uniform(rng) * 2 - 1) * 2.0;
        s->T[0][1] = (scene_rng_uniform(rng) * 2 - 1) * 2.0;
        s->T[0][2] = 42.0 + scene_rng_uniform(rng) * 18.0;
        if (tilt_deg(s) > 30.0 || render_true_vertices(uv, s, 0) != RENDER_OK ||
            !render_rectangle_in_view(s, 0, 10.0))
            continue;
        for (int k = 0; k < 4; k++) {
            lo = std::min(lo, uv[2 * k]);
            hi = std::max(hi, uv[2 * k]);
        }
        if (hi - lo >= 0.4 * s->width)
            return;
    }
}

/* The worst distance from a true vertex to the nearest reported one. */
static double vertex_error(const Quad &q, const double uv[8])
{
    double worst = 0.0;
    for (int j = 0; j < 4; j++) {
        double best = 1e30;
        for (int k = 0; k < 4; k++)
            best = std::min(best, std::hypot(q.p[k][0] - uv[2 * j], q.p[k][1] - uv[2 * j + 1]));
        worst = std::max(worst, best);
    }
    return worst;
}

static double quad_area(const double p[4][2])
{
    double a = 0.0;
    for (int k = 0; k < 4; k++) {
        int k1 = (k + 1) & 3;
        a += p[k][0] * p[k1][1] - p[k1][0] * p[k][1];
    }
    return 0.5 * std::fabs(a);
}

/* ---- the methods ------------------------------------------------------------ */

struct RectcalMethod {
    std::vector<unsigned char> mem;
    rectcal_detector_t *det = nullptr;
    void init(int w, int h)
    {
        mem.resize(rectcal_detector_size(w, h));
        det = rectcal_detector_init(mem.data(), mem.size(), w, h);
    }
    Quad run(const image_t &img)
    {
        rectcal_image_t v = image_view(&img);
        rectcal_detect_params_t p = rectcal_detect_params_default();
        rectcal_detection_t d;
        Quad q;
        q.found = rectcal_detect(det, &d, &v, &p) == RECTCAL_OK;
        std::memcpy(q.p, d.quad, sizeof(q.p));
        return q;
    }
};

/* Debian's libapriltag exports its API only (image_u8_create and friends
 * are hidden), so its image is built here: a plain struct over our buffer
 * with rows aligned as image_u8_create aligns them (96 bytes), and the
 * decimation is image_u8_decimate's for an integer factor (every d-th
 * pixel of every d-th row). */
struct AprilMethod {
    apriltag_detector_t *td = nullptr;
    apriltag_family_t *f1 = nullptr, *f2 = nullptr;
    int decimate = 1;
    std::vector<uint8_t> buf;
    image_u8_t *im = nullptr; /* its sizes are const members: built once, whole */
    void init(int w, int h, int dec)
    {
        decimate = dec;
        td = apriltag_detector_create();
        f1 = tag36h11_create();         /* black border: quads darker inside */
        f2 = tagStandard41h12_create(); /* reversed border: brighter inside */
        apriltag_detector_add_family(td, f1);
        apriltag_detector_add_family(td, f2);
        td->quad_decimate = (float)dec;
        td->quad_sigma = 0.0f;
        td->nthreads = 1;
        int sw = 1 + (w - 1) / dec, sh = 1 + (h - 1) / dec, stride = (sw + 95) / 96 * 96;
        buf.assign((size_t)stride * sh, 0);
        im = new image_u8_t{sw, sh, stride, buf.data()};
        /* apriltag_detector_detect creates the detector's work pool (which
         * apriltag_quad_thresh needs); one call on the blank image does it */
        apriltag_detections_destroy(apriltag_detector_detect(td, im));
    }
    ~AprilMethod()
    {
        delete im;
        if (td)
            apriltag_detector_destroy(td);
        if (f1)
            tag36h11_destroy(f1);
        if (f2)
            tagStandard41h12_destroy(f2);
    }
    Quad run(const image_t &img)
    {
        Quad q;
        q.found = false;
        /* the copy into AprilTag's image (with the decimation) is part of
         * its cost, as in apriltag_detector_detect */
        for (int y = 0; y < im->height; y++) {
            const uint8_t *src = img.data + (size_t)(y * decimate) * img.stride;
            uint8_t *dst = im->buf + (size_t)y * im->stride;
            if (decimate == 1)
                std::memcpy(dst, src, (size_t)img.width);
            else
                for (int x = 0; x < im->width; x++)
                    dst[x] = src[x * decimate];
        }
        image_u8_t *use = im;
        zarray_t *quads = apriltag_quad_thresh(td, use);
        double best = 0.0;
        for (int i = 0; i < zarray_size(quads); i++) {
            struct quad *qq;
            zarray_get_volatile(quads, i, &qq);
            double p[4][2];
            /* AprilTag puts pixel centres at +0.5 (its rescaling of
             * decimated corners, (p - 0.5) d + 0.5, says so, and its mean
             * offset against the truth here is +0.45 px without this);
             * ours are at integers (core.h) */
            for (int k = 0; k < 4; k++)
                for (int c = 0; c < 2; c++)
                    p[k][c] = (decimate > 1 ? (qq->p[k][c] - 0.5) * decimate + 0.5 : qq->p[k][c]) - 0.5;
            double a = quad_area(p);
            if (a > best) {
                best = a;
                std::memcpy(q.p, p, sizeof(p));
                q.found = true;
            }
            /* quad_thresh leaves H and Hinv unset (the decoder fills them) */
        }
        zarray_destroy(quads);
        return q;
    }
};

struct OpencvMethod {
    bool refine = false;
    Quad run(const image_t &img)
    {
        Quad q;
        q.found = false;
        cv::Mat gray(img.height, img.width, CV_8UC1, img.data, img.stride), bin;
        cv::threshold(gray, bin, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
        std::vector<std::vector<cv::Point>> contours;
        cv::findContours(bin, contours, cv::RETR_LIST, cv::CHAIN_APPROX_NONE);
        double best = 0.0;
        size_t best_i = 0;
        std::vector<cv::Point> best_poly;
        for (size_t i = 0; i < contours.size(); i++) {
            std::vector<cv::Point> poly;
            double per = cv::arcLength(contours[i], true);
            if (per < 100.0)
                continue;
            cv::approxPolyDP(contours[i], poly, 0.02 * per, true);
            if (poly.size() != 4 || !cv::isContourConvex(poly))
                continue;
            double a = std::fabs(cv::contourArea(poly));
            if (a > best && a < 0.95 * img.width * img.height) {
                best = a;
                best_poly = poly;
                best_i = i;
            }
        }
        if (best_poly.empty())
            return q;
        q.found = true;
        for (int k = 0; k < 4; k++) {
            q.p[k][0] = best_poly[k].x;
            q.p[k][1] = best_poly[k].y;
        }
        if (!refine)
            return q;
        /* lines through each side's contour points (the middle 80% between
         * the two corners), then their meets */
        const std::vector<cv::Point> &c = contours[best_i];
        int idx[4];
        for (int k = 0; k < 4; k++) {
            idx[k] = 0;
            for (size_t i = 0; i < c.size(); i++)
                if (c[i] == best_poly[k])
                    idx[k] = (int)i;
        }
        cv::Vec4f line[4];
        for (int k = 0; k < 4; k++) {
            int a = idx[k], b = idx[(k + 1) & 3], n = (int)c.size();
            int len = ((b - a) % n + n) % n;
            std::vector<cv::Point2f> pts;
            for (int i = len / 10; i <= len - len / 10; i++)
                pts.push_back(cv::Point2f((float)c[(a + i) % n].x, (float)c[(a + i) % n].y));
            if (pts.size() < 2)
                return q;
            cv::fitLine(pts, line[k], cv::DIST_L2, 0, 0.01, 0.01);
        }
        for (int k = 0; k < 4; k++) {
            const cv::Vec4f &l0 = line[(k + 3) & 3], &l1 = line[k];
            /* p0 + s d0 = p1 + t d1 */
            double det = l0[0] * (-l1[1]) - (-l1[0]) * l0[1];
            if (std::fabs(det) < 1e-9)
                return q;
            double rx = l1[2] - l0[2], ry = l1[3] - l0[3];
            double s = (rx * (-l1[1]) - (-l1[0]) * ry) / det;
            q.p[k][0] = l0[2] + s * l0[0];
            q.p[k][1] = l0[3] + s * l0[1];
        }
        return q;
    }
};

/* ---- the table ----------------------------------------------------------------- */

struct Row {
    const char *name;
    std::vector<double> ms, err;
    int found = 0;
    double off[2] = {0, 0}; /* mean signed offset, reported - true (convention check) */
    int noff = 0;
};

template <class F> static void measure(Row &row, F &&fn, const image_t &img, const double uv[8])
{
    double t[RUNS];
    Quad q;
    for (int r = 0; r < RUNS; r++) {
        double t0 = cpu_ms();
        q = fn(img);
        t[r] = cpu_ms() - t0;
    }
    std::sort(t, t + RUNS);
    row.ms.push_back(t[RUNS / 2]);
    if (q.found) {
        row.found++;
        row.err.push_back(vertex_error(q, uv));
        for (int j = 0; j < 4; j++) {
            int best = 0;
            for (int k = 1; k < 4; k++)
                if (std::hypot(q.p[k][0] - uv[2 * j], q.p[k][1] - uv[2 * j + 1]) <
                    std::hypot(q.p[best][0] - uv[2 * j], q.p[best][1] - uv[2 * j + 1]))
                    best = k;
            row.off[0] += q.p[best][0] - uv[2 * j];
            row.off[1] += q.p[best][1] - uv[2 * j + 1];
            row.noff++;
        }
    }
}

static double median(std::vector<double> v)
{
    if (v.empty())
        return NAN;
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

static double worst(const std::vector<double> &v)
{
    return v.empty() ? NAN : *std::max_element(v.begin(), v.end());
}

int main()
{
    cv::setNumThreads(0); /* OpenCV's parallel_for_ runs on the calling thread */
    static const int sizes[2][2] = {{640, 480}, {1280, 720}};
    std::printf("| frame | method | median ms | worst ms | found | vertex error median / worst, px |\n");
    std::printf("|---|---|---|---|---|---|\n");
    for (const auto &sz : sizes) {
        int w = sz[0], h = sz[1];
        scene_t s = sheet_scene(w, h);
        render_params_t p;
        scene_rng_t rng;
        RectcalMethod rc;
        AprilMethod at1, at2;
        OpencvMethod cv1, cv2;
        Row rows[5] = {{"rectcal", {}, {}, 0},
                       {"apriltag quad_thresh", {}, {}, 0},
                       {"apriltag quad_thresh, decimate 2", {}, {}, 0},
                       {"opencv contour + approxPolyDP", {}, {}, 0},
                       {"opencv + fitLine per side", {}, {}, 0}};
        render_params_default(&p);
        scene_rng_seed(&rng, 4242);
        rc.init(w, h);
        at1.init(w, h, 1);
        at2.init(w, h, 2);
        cv2.refine = true;
        for (int v = 0; v < VIEWS; v++) {
            image_t img;
            char err[256];
            double uv[8];
            s.seed = 4242 + (uint64_t)v;
            random_view(&s, &rng);
            if (render_view(&img, &s, 0, &p, err, sizeof(err)) != RENDER_OK) {
                std::fprintf(stderr, "bench_detect: %s\n", err);
                return 1;
            }
            render_true_vertices(uv, &s, 0);
            measure(rows[0], [&](const image_t &im) { return rc.run(im); }, img, uv);
            measure(rows[1], [&](const image_t &im) { return at1.run(im); }, img, uv);
            measure(rows[2], [&](const image_t &im) { return at2.run(im); }, img, uv);
            measure(rows[3], [&](const image_t &im) { return cv1.run(im); }, img, uv);
            measure(rows[4], [&](const image_t &im) { return cv2.run(im); }, img, uv);
            image_free(&img);
        }
        for (const Row &r : rows)
            std::printf("| %dx%d | %s | %.2f | %.2f | %d/%d | %.3f / %.3f |\n", w, h, r.name,
                        median(r.ms), worst(r.ms), r.found, VIEWS, median(r.err), worst(r.err));
        for (const Row &r : rows)
            std::fprintf(stderr, "%dx%d %s: mean vertex offset (%.3f, %.3f) px\n", w, h, r.name,
                         r.off[0] / (r.noff ? r.noff : 1), r.off[1] / (r.noff ? r.noff : 1));
    }
    std::printf("\n(rectcal_detector_size: %zu bytes for 640x480, %zu for 1280x720)\n",
                rectcal_detector_size(640, 480), rectcal_detector_size(1280, 720));
    return 0;
}
