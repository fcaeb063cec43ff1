/*
 * test_render.c: the renderer draws the exact model. Pixel coverage at a
 * straight edge (and corner) equals the area found by independent
 * integration; at distorted, tilted edges it matches dense point sampling;
 * the edge measured in a rendered frame lies on the true distorted edge;
 * the truth (vertices, distances to the edge, pose) is consistent; rounded
 * corners, targets, vignetting and clutter do what the settings say; seeds
 * reproduce byte for byte; bad settings and unrenderable scenes are named
 * errors; and issue 3's accuracy frames can be produced.
 */
#include "testutil.h"

#include <string.h>
#include <unistd.h>

#include "render.h"
#include "scene_json.h"

/* A camera looking straight at the rectangle's plane: R = Rz(phi)^T, so the
 * image of the plane is a rotation and scale (affine), k = 0: edges are
 * straight lines. 640x480, f 500, the rectangle 30 x 40 at depth 100 spans
 * 150 x 200 px. */
static scene_t fronto_scene(double phi_deg)
{
    scene_t s;
    memset(&s, 0, sizeof(s));
    s.cam.fx = s.cam.fy = 500.0;
    s.cam.u0 = 319.7;
    s.cam.v0 = 240.2;
    s.width = 640;
    s.height = 480;
    s.ab = 30.0;
    s.bc = 40.0;
    s.n_views = 1;
    s.angles_deg[0][0] = phi_deg;
    s.T[0][0] = 0.31;
    s.T[0][1] = -0.17;
    s.T[0][2] = 100.0;
    s.points_per_side = 10;
    s.inverse = RECTCAL_INVERSE_NEWTON;
    return s;
}

/* Issue 3's accuracy conditions: 640x480, k1 = 0.1, an A4-like sheet at
 * 40-60% of the width, tilts up to 30 degrees. */
static scene_t issue3_scene(void)
{
    static const double ang[4][3] = {{10, 25, -15}, {-5, -30, 10}, {20, 10, 28}, {95, 18, -22}};
    static const double T[4][3] = {{0, 0, 50}, {1, 0, 48}, {0, 1, 52}, {-1, 0.5, 50}};
    scene_t s;
    memset(&s, 0, sizeof(s));
    s.cam.fx = s.cam.fy = 600.0;
    s.cam.u0 = 322.0;
    s.cam.v0 = 237.0;
    s.width = 640;
    s.height = 480;
    s.dist.n = 1;
    s.dist.k[0] = 0.1;
    s.ab = 21.0;
    s.bc = 29.7;
    s.n_views = 4;
    memcpy(s.angles_deg, ang, sizeof(ang));
    memcpy(s.T, T, sizeof(T));
    s.points_per_side = 100;
    s.seed = 3;
    s.inverse = RECTCAL_INVERSE_NEWTON;
    return s;
}

static render_params_t clean_params(void)
{
    render_params_t p;
    render_params_default(&p);
    p.blur_px = 0.0;
    p.noise = 0.0;
    return p;
}

/* Independent reference: the area of pixel (x, y) inside the convex quad
 * q ((4,2), vertices in order), by the midpoint rule over 20000 vertical
 * strips of the pixel; in each strip the quad's extent in v comes from its
 * edges. The integrand is piecewise linear with a few kinks: error below
 * 1e-8 of the pixel's area. */
static double quad_pixel_area(const double q[8], int x, int y)
{
    const int strips = 20000;
    double area = 0.0;
    int k, e;
    for (k = 0; k < strips; k++) {
        double u = x - 0.5 + (k + 0.5) / strips, lo = HUGE_VAL, hi = -HUGE_VAL;
        for (e = 0; e < 4; e++) {
            const double *a = q + 2 * e, *b = q + 2 * ((e + 1) % 4);
            if ((a[0] - u) * (b[0] - u) <= 0.0 && a[0] != b[0]) {
                double v = a[1] + (u - a[0]) / (b[0] - a[0]) * (b[1] - a[1]);
                lo = fmin(lo, v);
                hi = fmax(hi, v);
            }
        }
        if (hi > lo)
            area += fmax(0.0, fmin(hi, y + 0.5) - fmax(lo, y - 0.5)) / strips;
    }
    return area;
}

static void straight_edge_coverage_equals_analytic_area(void **state)
{
    static const double phis[3] = {0.0, 17.0, 63.0};
    int f;
    (void)state;
    for (f = 0; f < 3; f++) {
        scene_t s = fronto_scene(phis[f]);
        render_geom_t g;
        double q[8], worst = 0.0;
        int x, y, n = 0;
        assert_int_equal(render_geom_init(&g, &s, 0), RENDER_OK);
        assert_int_equal(render_true_vertices(q, &s, 0), RENDER_OK);
        for (y = 0; y < s.height; y++)
            for (x = 0; x < s.width; x++) {
                double c = render_pixel_coverage(&g, s.bc / 2, s.ab / 2, 0.0, x, y, 0, 16);
                double ref;
                if (c == 0.0 || c == 1.0)
                    continue;
                ref = quad_pixel_area(q, x, y);
                n++;
                if (fabs(c - ref) > worst)
                    worst = fabs(c - ref);
                if (fabs(c - ref) > 1e-7)
                    fail_msg("phi %g, pixel (%d, %d): coverage %.10f, area %.10f", phis[f], x, y,
                             c, ref);
            }
        print_message("phi %4.0f: %d edge pixels, worst |coverage - area| %.2e\n", phis[f], n,
                      worst);
        assert_true(n > 600); /* the outline is ~700 px long */
    }
}

/* Away from the simple case: k1 = 0.1, 30-degree tilts. The analytic
 * coverage against 256 x 256 point samples per pixel. The samples'
 * own error is up to 1/512 for an edge nearly parallel to their rows and
 * far less otherwise; measured 2.2e-4 worst, so 1e-3 bounds both. */
static void distorted_edge_coverage_matches_dense_sampling(void **state)
{
    scene_t s = issue3_scene();
    render_geom_t g;
    double worst = 0.0, sum2 = 0.0;
    int x, y, n = 0;
    (void)state;
    assert_int_equal(render_geom_init(&g, &s, 0), RENDER_OK);
    for (y = 0; y < s.height; y += 2)
        for (x = 0; x < s.width; x++) {
            double a = render_pixel_coverage(&g, s.bc / 2, s.ab / 2, 0.0, x, y, 0, 16), b;
            if (a == 0.0 || a == 1.0)
                continue;
            b = render_pixel_coverage(&g, s.bc / 2, s.ab / 2, 0.0, x, y, 256, 16);
            worst = fmax(worst, fabs(a - b));
            sum2 += (a - b) * (a - b);
            n++;
        }
    print_message("%d edge pixels: rms %.2e, worst %.2e\n", n, sqrt(sum2 / n), worst);
    assert_true(n > 500);
    assert_near(worst, 0.0, 1e-3, "worst |analytic - sampled| coverage");
}

/*
 * The edge measured from the frame: along a row crossing a left or right
 * side, sum the normalised levels c = (v - dark) / (bright - dark) over a
 * window that starts outside and ends inside; for a straight edge the sum
 * is (window end + 0.5) - (edge position at the row), exactly, and a blur
 * that fits in the window keeps the sum. The point (edge, row) must lie
 * on the true distorted edge (render_edge_distance). Rows near vertices
 * (t outside 0.1..0.9) are left out: there the window holds two sides.
 */
static void measure_row_edges(const double *lin, const scene_t *s, double bright, double dark,
                              int half, double *rms, double *worst, int *count)
{
    int side, y, n = 0;
    double sum2 = 0.0, maxe = 0.0;
    for (side = 0; side < 4; side++)
        for (y = 0; y < s->height; y++) {
            int x;
            for (x = half; x < s->width - half; x++) {
                double c0 = (lin[y * s->width + x - half] - dark) / (bright - dark);
                double c1 = (lin[y * s->width + x + half] - dark) / (bright - dark);
                double c = (lin[y * s->width + x] - dark) / (bright - dark), sum = 0, e, d, t;
                int k, dir;
                if (!(c > 0.02 && c < 0.98))
                    continue;
                if (c0 < 1e-6 && c1 > 1 - 1e-6)
                    dir = 1; /* dark -> bright going right */
                else if (c0 > 1 - 1e-6 && c1 < 1e-6)
                    dir = -1;
                else
                    continue;
                for (k = -half; k <= half; k++)
                    sum += (lin[y * s->width + x + k] - dark) / (bright - dark);
                e = dir > 0 ? x + half + 0.5 - sum : x - half - 0.5 + sum;
                if (render_edge_distance(&d, &t, s, 0, side, e, y) == RENDER_OK && fabs(d) < 0.5 &&
                    t > 0.1 && t < 0.9) {
                    sum2 += d * d;
                    maxe = fmax(maxe, fabs(d));
                    n++;
                }
                x += half;
            }
        }
    *rms = n ? sqrt(sum2 / n) : HUGE_VAL;
    *worst = maxe;
    *count = n;
}

static void measured_edges_lie_on_the_true_distorted_edge(void **state)
{
    scene_t s = issue3_scene();
    render_params_t p = clean_params();
    double *lin = malloc(sizeof(double) * 640 * 480), rms, worst;
    int n;
    (void)state;
    s.n_views = 1;
    /* Noise-free, blur-free: the curvature of the edge inside the 7-px
     * window is all that is left: measured rms 8e-5 px, worst 2.2e-4 px;
     * bounds 5e-4 and 1e-3 px (the detector's budget is 0.05 px rms). */
    assert_int_equal(render_view_linear(lin, &s, 0, &p, NULL, 0), RENDER_OK);
    measure_row_edges(lin, &s, p.level, p.level - p.contrast, 3, &rms, &worst, &n);
    print_message("no blur: %d rows, rms %.2e px, worst %.2e px\n", n, rms, worst);
    assert_true(n > 300);
    assert_near(rms, 0, 5e-4, "rms distance of measured edge to the true edge, px");
    assert_near(worst, 0, 1e-3, "worst distance, px");
    /* Blur sigma 0.8 (window +-7 px holds the kernel's +-4 sigma): the
     * symmetric kernel keeps the edge (measured rms 8e-5 px, worst 1.7e-4);
     * same bounds. */
    p.blur_px = 0.8;
    assert_int_equal(render_view_linear(lin, &s, 0, &p, NULL, 0), RENDER_OK);
    measure_row_edges(lin, &s, p.level, p.level - p.contrast, 7, &rms, &worst, &n);
    print_message("blur 0.8: %d rows, rms %.2e px, worst %.2e px\n", n, rms, worst);
    assert_true(n > 300);
    assert_near(rms, 0, 5e-4, "rms distance (blurred), px");
    assert_near(worst, 0, 1e-3, "worst distance (blurred), px");
    free(lin);
}

/* The frame fills whole tiles of pixels at once where they lie clear of
 * every edge; each pixel must still get exactly what its own coverage
 * says. Checked on every pixel of the issue 3 views (rounded corners) and
 * of the paper's strongly distorted views (k = 0.25, 0.04). */
static void tiles_give_every_pixel_its_own_coverage(void **state)
{
    scene_t scenes[2];
    int si, v, x, y, mismatches = 0;
    (void)state;
    scenes[0] = issue3_scene();
    scene_paper(&scenes[1]);
    for (si = 0; si < 2; si++)
        for (v = 0; v < scenes[si].n_views; v++) {
            const scene_t *s = &scenes[si];
            render_params_t p = clean_params();
            render_geom_t g;
            double *lin = malloc(sizeof(double) * s->width * s->height);
            double dark = p.level - p.contrast;
            p.corner_radius = si == 0 ? 1.5 : 0.0;
            assert_int_equal(render_view_linear(lin, s, v, &p, NULL, 0), RENDER_OK);
            assert_int_equal(render_geom_init(&g, s, v), RENDER_OK);
            for (y = 0; y < s->height; y++)
                for (x = 0; x < s->width; x++) {
                    double c = render_pixel_coverage(&g, s->bc / 2, s->ab / 2, p.corner_radius,
                                                     x, y, 0, p.corner_samples);
                    double expect = c == 0.0 ? dark : dark + c * (p.level - dark);
                    if (lin[y * s->width + x] != expect && mismatches++ < 5)
                        print_message("scene %d view %d pixel (%d, %d): %.17g, coverage says "
                                      "%.17g\n",
                                      si, v, x, y, lin[y * s->width + x], expect);
                }
            free(lin);
        }
    assert_int_equal(mismatches, 0);
}

static void truth_vertices_and_edge_distances_agree(void **state)
{
    scene_t s = issue3_scene();
    double uv[8];
    int side, v;
    (void)state;
    for (v = 0; v < s.n_views; v++) {
        assert_int_equal(render_true_vertices(uv, &s, v), RENDER_OK);
        for (side = 0; side < 4; side++) {
            double d, t, a[2], b[2], m[2], tx, ty, len;
            const double *P = uv + 2 * side, *Q = uv + 2 * ((side + 1) % 4);
            /* Each vertex lies on both its sides, at t = 0 and t = 1. */
            assert_int_equal(render_edge_distance(&d, &t, &s, v, side, P[0], P[1]), RENDER_OK);
            assert_near(d, 0, 1e-9, "vertex on its side");
            assert_near(t, 0, 1e-9, "vertex at t = 0");
            assert_int_equal(render_edge_distance(&d, &t, &s, v, side, Q[0], Q[1]), RENDER_OK);
            assert_near(d, 0, 1e-9, "next vertex on the side");
            assert_near(t, 1, 1e-9, "next vertex at t = 1");
            /* A point pushed off the curve along its normal by 0.3 px is
             * 0.3 px away, positive outside the rectangle, negative inside. */
            assert_int_equal(render_edge_point(&a[0], &a[1], &s, v, side, 0.4 - 1e-6), RENDER_OK);
            assert_int_equal(render_edge_point(&b[0], &b[1], &s, v, side, 0.4 + 1e-6), RENDER_OK);
            assert_int_equal(render_edge_point(&m[0], &m[1], &s, v, side, 0.4), RENDER_OK);
            tx = b[0] - a[0];
            ty = b[1] - a[1];
            len = hypot(tx, ty);
            tx /= len;
            ty /= len;
            {
                double nx = ty, ny = -tx, d1, d2; /* one of the two normals */
                double cx = 0, cy = 0;
                int k;
                for (k = 0; k < 4; k++) {
                    cx += uv[2 * k] / 4;
                    cy += uv[2 * k + 1] / 4;
                }
                if ((m[0] - cx) * nx + (m[1] - cy) * ny < 0) { /* make it point outward */
                    nx = -nx;
                    ny = -ny;
                }
                assert_int_equal(
                    render_edge_distance(&d1, &t, &s, v, side, m[0] + 0.3 * nx, m[1] + 0.3 * ny),
                    RENDER_OK);
                assert_near(d1, 0.3, 1e-6, "0.3 px outside");
                assert_near(t, 0.4, 1e-3, "nearest point's t");
                assert_int_equal(
                    render_edge_distance(&d2, &t, &s, v, side, m[0] - 0.3 * nx, m[1] - 0.3 * ny),
                    RENDER_OK);
                assert_near(d2, -0.3, 1e-6, "0.3 px inside");
            }
        }
    }
}

/* Sum of coverage over the frame = the rounded rectangle's image area.
 * In the fronto-parallel view the image is the plane scaled by f / Z =
 * 5 px per unit: area (w h - (4 - pi) r^2) * 25 px^2. Corner pixels are
 * sampled 16 x 16 (error ~1/256 per pixel over ~40 pixels): 0.2 px^2. */
static void rounded_corners_remove_their_area(void **state)
{
    scene_t s = fronto_scene(12.0);
    render_params_t p = clean_params();
    double *lin = malloc(sizeof(double) * 640 * 480), sum = 0.0, expect;
    const double r = 4.0, dark = p.level - p.contrast;
    int i;
    (void)state;
    p.corner_radius = r;
    assert_int_equal(render_view_linear(lin, &s, 0, &p, NULL, 0), RENDER_OK);
    for (i = 0; i < 640 * 480; i++)
        sum += (lin[i] - dark) / p.contrast;
    expect = (s.ab * s.bc - (4.0 - 3.14159265358979323846) * r * r) * 25.0;
    print_message("rounded area: %.4f px^2, expected %.4f\n", sum, expect);
    assert_near(sum, expect, 0.2, "rounded rectangle's area, px^2");
    p.corner_radius = 0.0;
    assert_int_equal(render_view_linear(lin, &s, 0, &p, NULL, 0), RENDER_OK);
    for (sum = 0.0, i = 0; i < 640 * 480; i++)
        sum += (lin[i] - dark) / p.contrast;
    assert_near(sum, s.ab * s.bc * 25.0, 1e-6, "sharp rectangle's area, px^2");
    free(lin);
}

/* Level at the pixel seeing plane point (X, Y) of the fronto scene (phi 0):
 * u = u0 + 5 (X + Tx), v = v0 + 5 (Y + Ty). */
static double level_at(const double *lin, const scene_t *s, double X, double Y)
{
    int u = (int)lround(s->cam.u0 + 5.0 * (X + s->T[0][0]));
    int v = (int)lround(s->cam.v0 + 5.0 * (Y + s->T[0][1]));
    return lin[v * s->width + u];
}

static void targets_have_their_levels(void **state)
{
    scene_t s = fronto_scene(0.0);
    render_params_t p = clean_params();
    double *lin = malloc(sizeof(double) * 640 * 480);
    (void)state;
    /* Screen: display 200, bezel 200 - 100 = 100 (3 units wide), beyond 60. */
    p.target = RENDER_TARGET_SCREEN;
    p.border = 3.0;
    assert_int_equal(render_view_linear(lin, &s, 0, &p, NULL, 0), RENDER_OK);
    assert_near(level_at(lin, &s, 0, 0), 200, 1e-9, "screen display");
    assert_near(level_at(lin, &s, 21.5, 0), 100, 1e-9, "bezel");
    assert_near(level_at(lin, &s, 0, -16.5), 100, 1e-9, "bezel above");
    assert_near(level_at(lin, &s, 25, 0), 60, 1e-9, "beyond the bezel");
    /* Frame: inner paper 230, band 230 - 170 = 60 (2 wide), margin paper
     * 230 (1.5 wide), surface 90. */
    p.target = RENDER_TARGET_FRAME;
    p.level = 230;
    p.contrast = 170;
    p.border = 2.0;
    p.margin = 1.5;
    p.background_level = 90;
    assert_int_equal(render_view_linear(lin, &s, 0, &p, NULL, 0), RENDER_OK);
    assert_near(level_at(lin, &s, 0, 0), 230, 1e-9, "frame inside");
    assert_near(level_at(lin, &s, 21, 0), 60, 1e-9, "band");
    assert_near(level_at(lin, &s, 22.8, 0), 230, 1e-9, "margin");
    assert_near(level_at(lin, &s, 0, 18.3), 230, 1e-9, "margin below");
    assert_near(level_at(lin, &s, 24.5, 0), 90, 1e-9, "surface");
    /* Dark sheet on a bright surface: negative contrast. */
    p = clean_params();
    p.level = 40;
    p.contrast = -150;
    assert_int_equal(render_view_linear(lin, &s, 0, &p, NULL, 0), RENDER_OK);
    assert_near(level_at(lin, &s, 0, 0), 40, 1e-9, "dark sheet");
    assert_near(level_at(lin, &s, 30, 0), 190, 1e-9, "bright surface");
    free(lin);
}

static void vignetting_darkens_the_far_corner_by_its_fraction(void **state)
{
    scene_t s = fronto_scene(0.0);
    render_params_t p = clean_params();
    double *lin = malloc(sizeof(double) * 640 * 480), du, dv, r2, r2c;
    (void)state;
    p.vignetting = 0.4;
    assert_int_equal(render_view_linear(lin, &s, 0, &p, NULL, 0), RENDER_OK);
    /* u0 = 319.7, v0 = 240.2: the image corner farthest from it is the
     * top-left one, (-0.5, -0.5); pixel (0, 479) is on the surface (100). */
    du = 0 - s.cam.u0;
    dv = 479 - s.cam.v0;
    r2 = du * du + dv * dv;
    r2c = (s.cam.u0 + 0.5) * (s.cam.u0 + 0.5) + (s.cam.v0 + 0.5) * (s.cam.v0 + 0.5);
    assert_near(lin[479 * 640], 100.0 * (1.0 - 0.4 * r2 / r2c), 1e-9, "corner pixel");
    /* Pixel (320, 240), 0.3 and 0.2 px from the principal point. */
    assert_near(level_at(lin, &s, -s.T[0][0], -s.T[0][1]), 200.0 * (1.0 - 0.4 * (0.3 * 0.3 + 0.2 * 0.2) / r2c), 1e-9,
                "near the principal point");
    free(lin);
}

static void clutter_stays_off_the_target(void **state)
{
    scene_t s = issue3_scene();
    render_params_t p = clean_params();
    double *a = malloc(sizeof(double) * 640 * 480), *b = malloc(sizeof(double) * 640 * 480);
    double uv[8], lo_u = 1e9, lo_v = 1e9, hi_u = -1e9, hi_v = -1e9;
    int i, x, y, changed = 0;
    (void)state;
    assert_int_equal(render_view_linear(a, &s, 0, &p, NULL, 0), RENDER_OK);
    p.clutter = 20;
    assert_int_equal(render_view_linear(b, &s, 0, &p, NULL, 0), RENDER_OK);
    assert_int_equal(render_true_vertices(uv, &s, 0), RENDER_OK);
    for (i = 0; i < 4; i++) {
        lo_u = fmin(lo_u, uv[2 * i]);
        hi_u = fmax(hi_u, uv[2 * i]);
        lo_v = fmin(lo_v, uv[2 * i + 1]);
        hi_v = fmax(hi_v, uv[2 * i + 1]);
    }
    for (y = 0; y < 480; y++)
        for (x = 0; x < 640; x++) {
            int inside_box = x > lo_u - 5 && x < hi_u + 5 && y > lo_v - 5 && y < hi_v + 5;
            if (a[y * 640 + x] != b[y * 640 + x]) {
                changed++;
                if (inside_box)
                    fail_msg("clutter at (%d, %d), inside the target's box", x, y);
            }
        }
    print_message("clutter changed %d pixels\n", changed);
    assert_true(changed > 2000);
    free(a);
    free(b);
}

static void pixels_past_the_distortion_domain_see_nothing(void **state)
{
    scene_t s = fronto_scene(0.0);
    render_params_t p = clean_params();
    double *lin = malloc(sizeof(double) * 640 * 480);
    render_geom_t g;
    double X, Y;
    (void)state;
    /* k1 = -0.6, f 300: the correction folds at r^2 = 1/1.8, 224 px from
     * the centre; the sheet (120 x 160 units at depth 100, 360 x 480 px
     * ideal) fills the middle. */
    s.cam.fx = s.cam.fy = 300.0;
    s.dist.n = 1;
    s.dist.k[0] = -0.6;
    s.ab = 30.0;
    s.bc = 40.0;
    s.T[0][2] = 30.0;
    assert_int_equal(render_geom_init(&g, &s, 0), RENDER_OK);
    assert_near(g.r2_max, 1.0 / 1.8, 1e-15, "monotonic limit r^2");
    assert_int_equal(render_plane_point(&X, &Y, &g, s.cam.u0 + 230.0, s.cam.v0), -1);
    assert_int_equal(render_plane_point(&X, &Y, &g, s.cam.u0 + 200.0, s.cam.v0), 0);
    /* The vertices are past the fold: the scene is refused, named. */
    assert_int_equal(render_view_linear(lin, &s, 0, &p, NULL, 0), RENDER_ERR_SCENE);
    free(lin);
}

static void same_scene_same_bytes_and_seeded_noise(void **state)
{
    scene_t s = issue3_scene();
    render_params_t p;
    image_t a, b, c;
    double *lin = malloc(sizeof(double) * 640 * 480), sum = 0, sum2 = 0;
    int i, n = 0;
    (void)state;
    render_params_default(&p);
    p.clutter = 8;
    p.background = RENDER_BACKGROUND_TEXTURE;
    p.background_amplitude = 10;
    assert_int_equal(render_view(&a, &s, 1, &p, NULL, 0), RENDER_OK);
    assert_int_equal(render_view(&b, &s, 1, &p, NULL, 0), RENDER_OK);
    assert_memory_equal(a.data, b.data, 640 * 480);
    p.has_seed = 1;
    p.seed = 99;
    assert_int_equal(render_view(&c, &s, 1, &p, NULL, 0), RENDER_OK);
    assert_true(memcmp(a.data, c.data, 640 * 480) != 0);
    /* The noise is N(0, 2^2): against the noise-free linear frame, where
     * it is not clipped. 307200 samples: the sd's sd is 2 / sqrt(2n),
     * 0.0026; 1% bounds it with 4-sigma margin. */
    assert_int_equal(render_view_linear(lin, &s, 1, &p, NULL, 0), RENDER_OK);
    for (i = 0; i < 640 * 480; i++) {
        double d = c.data[i] - lin[i];
        sum += d;
        sum2 += d * d;
        n++;
    }
    /* Rounding to 8 bits adds 1/12 grey^2 of variance. */
    assert_near(sum / n, 0, 0.02, "noise mean, grey levels");
    assert_rel(sqrt(sum2 / n - 1.0 / 12.0), 2.0, 0.01, "noise sigma, grey levels");
    image_free(&a);
    image_free(&b);
    image_free(&c);
    free(lin);
}

static void jpeg_frames_are_what_the_file_decodes_to(void **state)
{
    scene_t s = issue3_scene();
    render_params_t p;
    image_t png, jpg, back;
    uint8_t *bytes;
    size_t len;
    int i, maxd = 0;
    (void)state;
    render_params_default(&p);
    assert_int_equal(render_view(&png, &s, 2, &p, NULL, 0), RENDER_OK);
    p.format = IMAGE_FORMAT_JPEG;
    p.jpeg_quality = 80;
    assert_int_equal(render_view(&jpg, &s, 2, &p, NULL, 0), RENDER_OK);
    for (i = 0; i < 640 * 480; i++)
        maxd = abs(png.data[i] - jpg.data[i]) > maxd ? abs(png.data[i] - jpg.data[i]) : maxd;
    assert_true(maxd > 0 && maxd < 40);
    /* Encoding the PNG-path frame at the same quality gives those pixels. */
    assert_int_equal(image_encode(&bytes, &len, IMAGE_FORMAT_JPEG, &png, 80, NULL, 0), IMAGE_OK);
    assert_int_equal(image_decode(&back, bytes, len, "jpeg", NULL, 0), IMAGE_OK);
    assert_memory_equal(back.data, jpg.data, 640 * 480);
    free(bytes);
    image_free(&png);
    image_free(&jpg);
    image_free(&back);
}

/* ---- settings ----------------------------------------------------------------- */

static render_status_t parse_settings(render_params_t *p, const char *text, char *err, int *line)
{
    scene_t s = issue3_scene();
    json_value_t *v = json_parse(text, strlen(text), err, 256);
    render_status_t st;
    assert_non_null(v);
    st = render_params_from_json(p, v, &s, "scene.json", err, 256, line);
    json_free(v);
    return st;
}

static void settings_are_read_and_bad_ones_named(void **state)
{
    static const struct {
        const char *text, *expect;
        int line;
    } bad[] = {
        {"{\"blur\": 1}", "unknown key 'blur'", 1},
        {"{\n\"blur_px\": -1}", "render.blur_px", 2},
        {"{\"target\": \"circle\"}", "render.target must be one of \"sheet\"", 1},
        {"{\"contrast\": 0}", "must not be 0", 1},
        {"{\"level\": 50,\n \"contrast\": 80}", "level - render.contrast is -30", 2},
        {"{\"corner_radius\": 11}", "below half the shorter side", 1},
        {"{\"jpeg_quality\": 0}", "render.jpeg_quality", 1},
        {"{\"clutter\": 2.5}", "render.clutter must be an integer", 1},
        {"{\"format\": \"gif\"}", "render.format", 1},
        {"{\"noise\": \"2\"}", "render.noise must be a number", 1},
        {"{\"background\": {\"level\": 50}}", "a sheet's surface is level - contrast", 1},
        {"{\"background\": {\"type\": \"texture\", \"amplitude\": 150}}", "outside 0..255", 1},
        {"{\"background\": {\"kind\": \"flat\"}}", "unknown key 'kind' in render.background", 1},
        {"{\"noise\": 1, \"noise\": 2}", "given twice", 1},
        {"[1]", "render must be an object", 1},
    };
    render_params_t p;
    char err[256];
    int line;
    size_t i;
    (void)state;
    for (i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
        line = -1;
        if (parse_settings(&p, bad[i].text, err, &line) != RENDER_ERR_SETTINGS)
            fail_msg("accepted %s", bad[i].text);
        if (!strstr(err, bad[i].expect) || strncmp(err, "scene.json:", 11) != 0)
            fail_msg("%s: message '%s' lacks '%s'", bad[i].text, err, bad[i].expect);
        assert_int_equal(line, bad[i].line);
    }
    assert_string_equal(render_status_name(RENDER_ERR_SETTINGS), "bad_render_settings");
    assert_int_equal(parse_settings(&p,
                                    "{\"target\": \"frame\", \"level\": 230, \"contrast\": 170, "
                                    "\"blur_px\": 1.5, \"noise\": 3, \"border\": 2, \"margin\": 1,"
                                    " \"background\": {\"type\": \"gradient\", \"level\": 90, "
                                    "\"amplitude\": 30}, \"format\": \"jpeg\", \"jpeg_quality\": "
                                    "70, \"seed\": 12, \"clutter\": 5, \"corner_radius\": 0.5}",
                                    err, &line),
                     RENDER_OK);
    assert_int_equal(p.target, RENDER_TARGET_FRAME);
    assert_near(p.level, 230, 0, "level");
    assert_near(p.blur_px, 1.5, 0, "blur_px");
    assert_near(p.background_level, 90, 0, "background.level");
    assert_int_equal(p.background, RENDER_BACKGROUND_GRADIENT);
    assert_int_equal(p.format, IMAGE_FORMAT_JPEG);
    assert_int_equal(p.jpeg_quality, 70);
    assert_int_equal(p.has_seed, 1);
    assert_int_equal(p.clutter, 5);
}

static void unrenderable_scenes_are_named(void **state)
{
    scene_t s = issue3_scene();
    render_params_t p = clean_params();
    image_t g;
    char err[256];
    double uv[8];
    (void)state;
    assert_int_equal(render_view(&g, &s, 7, &p, err, sizeof(err)), RENDER_ERR_SCENE);
    assert_non_null(strstr(err, "4 views"));
    s.T[0][2] = 5.0; /* the sheet reaches behind the camera */
    assert_int_equal(render_true_vertices(uv, &s, 0), RENDER_ERR_SCENE);
    assert_int_equal(render_view(&g, &s, 0, &p, err, sizeof(err)), RENDER_ERR_SCENE);
    assert_non_null(strstr(err, "behind the camera"));
    assert_null(g.data);
    assert_string_equal(render_status_name(RENDER_ERR_SCENE), "bad_scene");
}

static void truth_file_reads_back_as_its_scene(void **state)
{
    scene_t s = issue3_scene();
    render_params_t p;
    scene_file_t sf;
    char dir[] = "/tmp/rectcal-test-render-XXXXXX", path[64], err[256];
    const char *files[4] = {"a.png", "b.png", "c.png", "d.png"};
    const json_value_t *views, *v0, *verts;
    double uv[8], Rr[9], Tr[3], dot;
    int i, j;
    (void)state;
    render_params_default(&p);
    p.target = RENDER_TARGET_SCREEN;
    assert_non_null(mkdtemp(dir));
    snprintf(path, sizeof(path), "%s/truth.json", dir);
    assert_int_equal(render_write_truth(path, &s, &p, NULL, files, err, sizeof(err)), RENDER_OK);
    if (scene_file_load(&sf, path) != SCENE_FILE_OK)
        fail_msg("truth does not read as a scene: %s", sf.err);
    assert_near(sf.scene.cam.fx, s.cam.fx, 0, "fx");
    assert_near(sf.scene.dist.k[0], s.dist.k[0], 0, "k1");
    assert_int_equal(sf.scene.n_views, 4);
    assert_near(sf.scene.angles_deg[3][0], s.angles_deg[3][0], 0, "phi of view 4");
    {
        render_params_t q;
        assert_int_equal(render_params_from_json(&q, json_get(sf.root, "render"), &sf.scene, path,
                                                 err, sizeof(err), NULL),
                         RENDER_OK);
        assert_int_equal(q.target, RENDER_TARGET_SCREEN);
        assert_near(q.border, 0.08 * 21.0, 1e-12, "border resolved");
    }
    views = json_get(json_get(sf.root, "truth"), "views");
    assert_int_equal(views->count, 4);
    v0 = json_at(views, 0);
    assert_string_equal(json_get(v0, "file")->string, "a.png");
    verts = json_get(v0, "vertices");
    assert_int_equal(render_true_vertices(uv, &s, 0), RENDER_OK);
    for (i = 0; i < 4; i++)
        for (j = 0; j < 2; j++)
            assert_near(json_at(json_at(verts, i), j)->number, uv[2 * i + j], 0, "vertex");
    /* The pose maps rectangle coordinates (A origin, x to B, y to D, |AB|
     * units) to camera coordinates: B = (1, 0, 0) and D = (0, |AD|/|AB|, 0)
     * must project to the true ideal vertices. */
    for (i = 0; i < 9; i++)
        Rr[i] = json_at(json_get(json_get(v0, "pose"), "R_cam_rect"), i)->number;
    for (i = 0; i < 3; i++)
        Tr[i] = json_at(json_get(json_get(v0, "pose"), "T_cam_rect"), i)->number;
    for (i = 0; i < 3; i++) {
        dot = Rr[i] * Rr[i] + Rr[3 + i] * Rr[3 + i] + Rr[6 + i] * Rr[6 + i];
        assert_near(dot, 1.0, 1e-12, "unit column");
    }
    {
        const double P[2][3] = {{1, 0, 0}, {0, s.bc / s.ab, 0}};
        const int vi[2] = {1, 3};
        for (j = 0; j < 2; j++) {
            double c[3], u, v;
            const json_value_t *ideal = json_at(json_get(v0, "vertices_ideal"), vi[j]);
            for (i = 0; i < 3; i++)
                c[i] = Rr[3 * i] * P[j][0] + Rr[3 * i + 1] * P[j][1] + Rr[3 * i + 2] * P[j][2] +
                       Tr[i];
            u = s.cam.fx * c[0] / c[2] + s.cam.u0;
            v = s.cam.fy * c[1] / c[2] + s.cam.v0;
            assert_near(u, json_at(ideal, 0)->number, 1e-9, "pose reprojects B/D: u");
            assert_near(v, json_at(ideal, 1)->number, 1e-9, "pose reprojects B/D: v");
        }
    }
    assert_int_equal(json_get(v0, "in_view")->type, JSON_BOOL);
    scene_file_free(&sf);
    unlink(path);
    rmdir(dir);
}

/* A steep view of a large plane puts its horizon inside the frame: the
 * sky above it sees no plane (the surface level), pixels below the horizon
 * see the plane, and nothing is NaN. */
static void horizon_in_the_frame_renders_sky_as_surface(void **state)
{
    scene_t s = fronto_scene(0.0);
    render_params_t p = clean_params();
    double *lin = malloc(sizeof(double) * 640 * 480);
    int i;
    (void)state;
    /* Tilt 80 degrees about x at depth 250: the plane's horizon crosses
     * the frame between rows 120 and 160; the rectangle (30 x 400 units)
     * reaches from near the horizon (row ~201) down past the frame. */
    s.angles_deg[0][2] = 80.0;
    s.ab = 400.0;
    s.T[0][0] = 0;
    s.T[0][1] = 0;
    s.T[0][2] = 250.0;
    render_geom_t g;
    double X, Y;
    assert_int_equal(render_geom_init(&g, &s, 0), RENDER_OK);
    assert_int_equal(render_plane_point(&X, &Y, &g, 320, 100), -1); /* above the horizon */
    assert_int_equal(render_plane_point(&X, &Y, &g, 320, 160), 0);
    assert_int_equal(render_view_linear(lin, &s, 0, &p, NULL, 0), RENDER_OK);
    for (i = 0; i < 640 * 480; i++)
        assert_true(isfinite(lin[i]) && lin[i] >= 100.0 - 1e-9 && lin[i] <= 200.0 + 1e-9);
    assert_near(lin[0 * 640 + 320], 100, 0, "sky");
    assert_near(lin[300 * 640 + 320], 200, 0, "the sheet, below the horizon");
    free(lin);
}

/* Random scenes (fixed seed): each renders with every value finite and in
 * range, or is refused as bad_scene; never a crash. */
static void random_scenes_render_or_are_refused_by_name(void **state)
{
    scene_rng_t rng;
    int trial, ok = 0;
    (void)state;
    scene_rng_seed(&rng, 2024);
    for (trial = 0; trial < 40; trial++) {
        scene_t s;
        render_params_t p;
        image_t g;
        render_status_t st;
        int i;
        memset(&s, 0, sizeof(s));
        s.width = 80 + (int)(160 * scene_rng_uniform(&rng));
        s.height = 60 + (int)(120 * scene_rng_uniform(&rng));
        s.cam.fx = 50 + 400 * scene_rng_uniform(&rng);
        s.cam.fy = s.cam.fx * (0.8 + 0.4 * scene_rng_uniform(&rng));
        s.cam.u0 = s.width * scene_rng_uniform(&rng);
        s.cam.v0 = s.height * scene_rng_uniform(&rng);
        s.dist.n = 2;
        s.dist.k[0] = 0.6 * scene_rng_uniform(&rng) - 0.3;
        s.dist.k[1] = 0.2 * scene_rng_uniform(&rng) - 0.1;
        s.ab = 1 + 20 * scene_rng_uniform(&rng);
        s.bc = 1 + 20 * scene_rng_uniform(&rng);
        s.n_views = 1;
        for (i = 0; i < 3; i++) {
            s.angles_deg[0][i] = 180 * scene_rng_uniform(&rng) - 90;
            s.T[0][i] = 20 * scene_rng_uniform(&rng) - 10;
        }
        s.T[0][2] += 15.0;
        render_params_default(&p);
        p.target = (render_target_t)(trial % 3);
        p.corner_radius = 0.3 * fmin(s.ab, s.bc) * scene_rng_uniform(&rng);
        p.clutter = trial % 4;
        p.vignetting = 0.5 * scene_rng_uniform(&rng);
        st = render_view(&g, &s, 0, &p, NULL, 0);
        if (st == RENDER_OK) {
            ok++;
            assert_int_equal(g.width, s.width);
            image_free(&g);
        } else {
            assert_int_equal(st, RENDER_ERR_SCENE);
        }
    }
    print_message("%d of 40 random scenes rendered\n", ok);
    assert_true(ok >= 10);
}

/* Issue 3's accuracy frames: every view fully in view, the sheet at least
 * 40% of the width, the edge contrast 100 grey levels, the noise 2. */
static void issue3_accuracy_frames_can_be_rendered(void **state)
{
    scene_t s = issue3_scene();
    render_params_t p;
    int v;
    (void)state;
    render_params_default(&p);
    assert_near(p.contrast, 100, 0, "default contrast");
    assert_near(p.blur_px, 0.8, 0, "default blur");
    assert_near(p.noise, 2, 0, "default noise");
    for (v = 0; v < s.n_views; v++) {
        image_t g;
        double uv[8], lo = 1e9, hi = -1e9;
        int i;
        assert_int_equal(render_view(&g, &s, v, &p, NULL, 0), RENDER_OK);
        assert_int_equal(render_rectangle_in_view(&s, v, 5.0), 1);
        assert_int_equal(render_true_vertices(uv, &s, v), RENDER_OK);
        for (i = 0; i < 4; i++) {
            lo = fmin(lo, uv[2 * i]);
            hi = fmax(hi, uv[2 * i]);
        }
        print_message("view %d: sheet spans %.0f%% of the width\n", v + 1, 100 * (hi - lo) / 640);
        assert_true(hi - lo >= 0.4 * 640);
        image_free(&g);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(straight_edge_coverage_equals_analytic_area),
        cmocka_unit_test(distorted_edge_coverage_matches_dense_sampling),
        cmocka_unit_test(measured_edges_lie_on_the_true_distorted_edge),
        cmocka_unit_test(tiles_give_every_pixel_its_own_coverage),
        cmocka_unit_test(truth_vertices_and_edge_distances_agree),
        cmocka_unit_test(rounded_corners_remove_their_area),
        cmocka_unit_test(targets_have_their_levels),
        cmocka_unit_test(vignetting_darkens_the_far_corner_by_its_fraction),
        cmocka_unit_test(clutter_stays_off_the_target),
        cmocka_unit_test(pixels_past_the_distortion_domain_see_nothing),
        cmocka_unit_test(same_scene_same_bytes_and_seeded_noise),
        cmocka_unit_test(jpeg_frames_are_what_the_file_decodes_to),
        cmocka_unit_test(settings_are_read_and_bad_ones_named),
        cmocka_unit_test(unrenderable_scenes_are_named),
        cmocka_unit_test(truth_file_reads_back_as_its_scene),
        cmocka_unit_test(horizon_in_the_frame_renders_sky_as_surface),
        cmocka_unit_test(random_scenes_render_or_are_refused_by_name),
        cmocka_unit_test(issue3_accuracy_frames_can_be_rendered),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
