/*
 * test_detect_status.c: the detector answers honestly. No rectangle, two
 * rectangles, a rectangle cut by the border and a blurred frame each give
 * their named status, never a wrong quad reported as good; polarity and
 * the region of interest choose what they say; bad arguments are named
 * errors; random images of random sizes, strides and pixel steps never
 * crash it (run under `make SANITIZE=1 check` for the memory checks).
 */
#include "testutil.h"

#include "detect_testutil.h"

static const rectcal_detect_params_t *defaults(void)
{
    static rectcal_detect_params_t p;
    p = rectcal_detect_params_default();
    return &p;
}

/* Detects with a detector of its own; the points are copied out of its
 * memory (which goes with it) into static storage, valid until the next
 * call. */
static rectcal_status_t detect_image(rectcal_detection_t *d, const image_t *img,
                                     const rectcal_detect_params_t *p)
{
    static double pts[4][2 * RECTCAL_DETECT_MAX_POINTS_PER_SIDE];
    void *mem;
    rectcal_detector_t *det = dt_detector(&mem, img->width, img->height);
    rectcal_image_t view = image_view(img);
    rectcal_status_t st;
    int k;
    assert_non_null(det);
    st = rectcal_detect(det, d, &view, p);
    for (k = 0; k < 4; k++) {
        if (d->view.n[k] > 0)
            memcpy(pts[k], d->view.pts[k], sizeof(double) * 2 * d->view.n[k]);
        d->view.pts[k] = pts[k];
    }
    free(mem);
    return st;
}

static scene_t view_at(double phi, double psi, double alpha, double tx, double ty, double tz)
{
    scene_t s = dt_scene(640, 480, 0.1);
    s.angles_deg[0][0] = phi;
    s.angles_deg[0][1] = psi;
    s.angles_deg[0][2] = alpha;
    s.T[0][0] = tx;
    s.T[0][1] = ty;
    s.T[0][2] = tz;
    return s;
}

/* ---- no rectangle ------------------------------------------------------- */

/* Anti-aliased shapes (4x4 samples per pixel) on a flat surface, with
 * noise: inside(x, y) says whether a point belongs to the shape. */
typedef int (*shape_fn)(double x, double y);

static int disc(double x, double y)
{
    return (x - 320) * (x - 320) + (y - 240) * (y - 240) < 150.0 * 150.0;
}

static int ellipse(double x, double y)
{
    double u = (x - 300) * 0.8 + (y - 250) * 0.6, v = -(x - 300) * 0.6 + (y - 250) * 0.8;
    return u * u / (220.0 * 220.0) + v * v / (120.0 * 120.0) < 1.0;
}

static int triangle(double x, double y)
{
    /* (100, 400), (540, 380), (300, 60): inside all three edges */
    double e1 = (540 - 100) * (y - 400) - (380 - 400) * (x - 100);
    double e2 = (300 - 540) * (y - 380) - (60 - 380) * (x - 540);
    double e3 = (100 - 300) * (y - 60) - (400 - 60) * (x - 300);
    return (e1 < 0 && e2 < 0 && e3 < 0) || (e1 > 0 && e2 > 0 && e3 > 0);
}

static int cross_shape(double x, double y)
{
    return (fabs(x - 320) < 60 && fabs(y - 240) < 200) || (fabs(y - 240) < 60 && fabs(x - 320) < 250);
}

static int hexagon(double x, double y)
{
    double dx = fabs(x - 320), dy = fabs(y - 240);
    return dy < 180.0 * 0.866 && dx + dy / 1.732 < 180.0;
}

static void draw_shape(image_t *img, shape_fn f, int bright_inside, uint64_t seed)
{
    scene_rng_t rng;
    int x, y, i, j;
    scene_rng_seed(&rng, seed);
    for (y = 0; y < img->height; y++)
        for (x = 0; x < img->width; x++) {
            double cov = 0.0, v;
            for (j = 0; j < 4; j++)
                for (i = 0; i < 4; i++)
                    cov += f(x - 0.375 + 0.25 * i, y - 0.375 + 0.25 * j) / 16.0;
            if (!bright_inside)
                cov = 1.0 - cov;
            v = 80.0 + 100.0 * cov + 2.0 * scene_rng_gauss(&rng);
            img->data[y * img->stride + x] = (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : floor(v + 0.5));
        }
}

static void shapes_that_are_not_quads_are_not_found(void **state)
{
    static const shape_fn shapes[] = {disc, ellipse, triangle, cross_shape, hexagon};
    static const char *const names[] = {"disc", "ellipse", "triangle", "cross", "hexagon"};
    image_t img;
    int i, b;
    (void)state;
    assert_int_equal(image_alloc(&img, 640, 480, 1), IMAGE_OK);
    for (i = 0; i < 5; i++)
        for (b = 0; b < 2; b++) {
            rectcal_detection_t d;
            draw_shape(&img, shapes[i], b, 100 + i);
            detect_image(&d, &img, defaults());
            printf("%s (%s): %s (%s)\n", names[i], b ? "bright" : "dark",
                   rectcal_status_name(d.status), d.detail);
            assert_status(d.status, RECTCAL_ERR_NOT_FOUND);
            assert_int_equal(d.view.n[0] + d.view.n[1] + d.view.n[2] + d.view.n[3], 0);
        }
    image_free(&img);
}

/* The sheet far out of view, a textured surface with clutter: nothing. */
static void clutter_alone_is_not_found(void **state)
{
    scene_t s = view_at(10, 10, 5, 80.0, 0.0, 50.0);
    render_params_t p;
    int seed;
    (void)state;
    assert_false(render_rectangle_in_view(&s, 0, 0.0));
    render_params_default(&p);
    p.clutter = 24;
    for (seed = 0; seed < 4; seed++) {
        image_t img;
        rectcal_detection_t d;
        p.background = seed % 2 ? RENDER_BACKGROUND_TEXTURE : RENDER_BACKGROUND_FLAT;
        s.seed = 300 + (uint64_t)seed;
        dt_render(&img, &s, &p);
        detect_image(&d, &img, defaults());
        printf("clutter only, seed %d: %s (%s), %d candidates\n", seed,
               rectcal_status_name(d.status), d.detail, d.n_candidates);
        /* clutter boxes are small (below min_area): nothing is a candidate */
        assert_status(d.status, RECTCAL_ERR_NOT_FOUND);
        image_free(&img);
    }
}

static void flat_and_noise_images_are_not_found(void **state)
{
    image_t img;
    rectcal_detection_t d;
    scene_rng_t rng;
    int x, y;
    (void)state;
    assert_int_equal(image_alloc(&img, 320, 240, 1), IMAGE_OK);
    memset(img.data, 128, img.stride * 240);
    assert_status(detect_image(&d, &img, defaults()), RECTCAL_ERR_NOT_FOUND);
    scene_rng_seed(&rng, 5);
    for (y = 0; y < 240; y++)
        for (x = 0; x < 320; x++)
            img.data[y * img.stride + x] = (uint8_t)(256.0 * scene_rng_uniform(&rng));
    assert_status(detect_image(&d, &img, defaults()), RECTCAL_ERR_NOT_FOUND);
    image_free(&img);
}

/* ---- several rectangles --------------------------------------------------- */

/* Two sheets in one frame: each rendered alone without noise, combined by
 * taking the brighter pixel (both surfaces are at the same level), then
 * the noise added. */
static void render_two(image_t *out, const scene_t *a, const scene_t *b, double noise)
{
    render_params_t p;
    double *la = malloc(sizeof(double) * 640 * 480), *lb = malloc(sizeof(double) * 640 * 480);
    scene_rng_t rng;
    int i;
    assert_non_null(la);
    assert_non_null(lb);
    render_params_default(&p);
    assert_int_equal(render_view_linear(la, a, 0, &p, NULL, 0), RENDER_OK);
    assert_int_equal(render_view_linear(lb, b, 0, &p, NULL, 0), RENDER_OK);
    assert_int_equal(image_alloc(out, 640, 480, 1), IMAGE_OK);
    scene_rng_seed(&rng, 77);
    for (i = 0; i < 640 * 480; i++) {
        double v = (la[i] > lb[i] ? la[i] : lb[i]) + noise * scene_rng_gauss(&rng);
        out->data[(i / 640) * out->stride + i % 640] =
            (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : floor(v + 0.5));
    }
    free(la);
    free(lb);
}

static void two_similar_sheets_are_multiple_and_an_roi_picks_one(void **state)
{
    scene_t a = view_at(5, 15, -10, -17.0, 0.0, 80.0), b = view_at(-8, -12, 10, 17.0, 1.0, 82.0);
    rectcal_detect_params_t p = rectcal_detect_params_default();
    rectcal_detection_t d;
    image_t img;
    dt_measure_t m;
    (void)state;
    assert_true(render_rectangle_in_view(&a, 0, 10.0));
    assert_true(render_rectangle_in_view(&b, 0, 10.0));
    render_two(&img, &a, &b, 2.0);
    detect_image(&d, &img, &p);
    printf("two sheets: %s (%s), %d candidates\n", rectcal_status_name(d.status), d.detail,
           d.n_candidates);
    assert_status(d.status, RECTCAL_ERR_MULTIPLE);
    assert_int_equal(d.n_candidates, 2);
    assert_int_equal(d.view.n[0], 0);

    /* the left half holds sheet a only */
    p.roi_x = 0;
    p.roi_y = 0;
    p.roi_w = 320;
    p.roi_h = 480;
    assert_status(detect_image(&d, &img, &p), RECTCAL_OK);
    assert_int_equal(dt_measure(&m, &d, &a), 0);
    printf("ROI on the left sheet: vertex error %.3f px, rms %.4f px\n", m.vertex_px, m.rms_px);
    assert_true(m.vertex_px <= 0.1);
    assert_true(m.rms_px <= 0.05);
    image_free(&img);
}

/* A sheet with a much smaller one beside it: the larger is the target.
 * (Touching or overlapping, they would be one region with no quad
 * outline: not found, honestly.) */
static void a_much_smaller_second_sheet_loses(void **state)
{
    scene_t a = view_at(5, 15, -10, -8.0, 3.0, 52.0), b = view_at(30, 0, 0, 45.0, -25.0, 160.0);
    rectcal_detection_t d;
    image_t img;
    dt_measure_t m;
    (void)state;
    assert_true(render_rectangle_in_view(&a, 0, 5.0));
    assert_true(render_rectangle_in_view(&b, 0, 5.0));
    render_two(&img, &a, &b, 2.0);
    detect_image(&d, &img, defaults());
    printf("a sheet and a small one: %s (%s), %d candidates\n", rectcal_status_name(d.status),
           d.detail, d.n_candidates);
    assert_status(d.status, RECTCAL_OK);
    assert_int_equal(d.n_candidates, 2);
    assert_int_equal(dt_measure(&m, &d, &a), 0);
    assert_true(m.vertex_px <= 0.1);
    image_free(&img);
}

/* ---- cut, blurred ----------------------------------------------------------- */

static void sheets_reaching_the_border_are_cut(void **state)
{
    /* a side out of view, a corner out of view, two corners out, nearly
     * filling the frame */
    static const double T[4][3] = {{-14.0, 0.0, 50.0}, {12.0, 9.0, 50.0}, {0.0, -11.0, 48.0},
                                   {0.0, 0.0, 33.0}};
    int i;
    (void)state;
    for (i = 0; i < 4; i++) {
        scene_t s = view_at(8, 12, -9, T[i][0], T[i][1], T[i][2]);
        render_params_t p;
        image_t img;
        rectcal_detection_t d;
        render_params_default(&p);
        assert_false(render_rectangle_in_view(&s, 0, 0.0));
        dt_render(&img, &s, &p);
        detect_image(&d, &img, defaults());
        printf("cut case %d: %s (%s)\n", i, rectcal_status_name(d.status), d.detail);
        assert_status(d.status, RECTCAL_ERR_CUT_BY_BORDER);
        assert_int_equal(d.view.n[0], 0);
        image_free(&img);
    }
}

static void blurred_frames_are_blurred_and_focused_ones_are_not(void **state)
{
    static const double blur[] = {0.5, 1.5, 2.0, 3.5, 5.0};
    scene_t s = view_at(8, 18, -12, 0.5, 0.0, 50.0);
    int i;
    (void)state;
    for (i = 0; i < 5; i++) {
        render_params_t p;
        image_t img;
        rectcal_detection_t d;
        render_params_default(&p);
        p.blur_px = blur[i];
        dt_render(&img, &s, &p);
        detect_image(&d, &img, defaults());
        printf("blur %.1f px: %s, measured blur %.2f px\n", blur[i], rectcal_status_name(d.status),
               d.score.blur_px);
        /* max_blur_px is 2.5; the estimate follows the rendered blur
         * within 0.15 px (the renderer's kernel is sampled at whole
         * pixels, so its effective width is close to the nominal one) */
        assert_status(d.status, blur[i] < 2.5 ? RECTCAL_OK : RECTCAL_ERR_BLURRED);
        assert_near(d.score.blur_px, blur[i], 0.15, "blur estimate");
        image_free(&img);
    }
}

/* ---- polarity ---------------------------------------------------------------- */

static void polarity_chooses_the_edge_of_a_printed_frame(void **state)
{
    scene_t s = view_at(8, 18, -12, 0.5, 0.0, 60.0);
    render_params_t p;
    rectcal_detect_params_t dp = rectcal_detect_params_default();
    rectcal_detection_t d;
    image_t img;
    dt_measure_t m;
    double uv[8], inner_w, found_w;
    (void)state;
    render_params_default(&p);
    p.target = RENDER_TARGET_FRAME;
    dt_render(&img, &s, &p);
    /* auto and bright: the band's inner edge, the rectangle */
    dp.polarity = RECTCAL_POLARITY_AUTO;
    assert_status(detect_image(&d, &img, &dp), RECTCAL_OK);
    assert_int_equal(dt_measure(&m, &d, &s), 0);
    assert_true(m.vertex_px <= 0.1);
    assert_true(d.bright_inside);
    dp.polarity = RECTCAL_POLARITY_BRIGHT_ON_DARK;
    assert_status(detect_image(&d, &img, &dp), RECTCAL_OK);
    assert_int_equal(dt_measure(&m, &d, &s), 0);
    assert_true(m.vertex_px <= 0.1);
    /* dark: the band's outer edge, a larger quad around it */
    dp.polarity = RECTCAL_POLARITY_DARK_ON_BRIGHT;
    assert_status(detect_image(&d, &img, &dp), RECTCAL_OK);
    assert_false(d.bright_inside);
    render_true_vertices(uv, &s, 0);
    inner_w = hypot(uv[2] - uv[0], uv[3] - uv[1]) + hypot(uv[6] - uv[4], uv[7] - uv[5]);
    found_w = hypot(d.quad[1][0] - d.quad[0][0], d.quad[1][1] - d.quad[0][1]) +
              hypot(d.quad[3][0] - d.quad[2][0], d.quad[3][1] - d.quad[2][1]);
    printf("frame: inner edge pair %.1f px, dark-polarity quad's pair %.1f px\n", inner_w, found_w);
    assert_true(found_w > inner_w + 10.0);
    image_free(&img);
}

static void a_dark_rectangle_on_a_bright_surface_is_found(void **state)
{
    scene_t s = view_at(-20, 15, 20, 0.0, -1.0, 52.0);
    render_params_t p;
    rectcal_detection_t d;
    image_t img;
    dt_measure_t m;
    (void)state;
    render_params_default(&p);
    p.level = 80.0;
    p.contrast = -100.0;
    dt_render(&img, &s, &p);
    assert_status(detect_image(&d, &img, defaults()), RECTCAL_OK);
    assert_false(d.bright_inside);
    assert_int_equal(dt_measure(&m, &d, &s), 0);
    printf("dark sheet: rms %.4f px, vertex %.3f px\n", m.rms_px, m.vertex_px);
    assert_true(m.rms_px <= 0.05);
    assert_true(m.vertex_px <= 0.1);
    image_free(&img);
}

/* ---- arguments ----------------------------------------------------------------- */

static void bad_arguments_are_named_errors(void **state)
{
    void *mem;
    rectcal_detector_t *det = dt_detector(&mem, 320, 240);
    rectcal_detect_params_t p = rectcal_detect_params_default();
    rectcal_detection_t d;
    uint8_t pix[64 * 48];
    rectcal_image_t img = {64, 48, 64, 1, pix};
    rectcal_image_t big = {321, 240, 321, 1, pix};
    char small[64];
    (void)state;
    memset(pix, 100, sizeof(pix));
    assert_non_null(det);
    assert_int_equal(rectcal_detector_size(0, 10), 0);
    assert_int_equal(rectcal_detector_size(10, 40000), 0);
    assert_null(rectcal_detector_init(small, sizeof(small), 320, 240));
    assert_null(rectcal_detector_init(NULL, 1 << 20, 320, 240));
    assert_status(rectcal_detect(NULL, &d, &img, &p), RECTCAL_ERR_ARGUMENT);
    assert_status(rectcal_detect(det, NULL, &img, &p), RECTCAL_ERR_ARGUMENT);
    assert_status(rectcal_detect(det, &d, NULL, &p), RECTCAL_ERR_ARGUMENT);
    assert_status(rectcal_detect(det, &d, &img, NULL), RECTCAL_ERR_ARGUMENT);
    assert_status(rectcal_detect(det, &d, &big, &p), RECTCAL_ERR_CAPACITY);
    img.step = 0;
    assert_status(rectcal_detect(det, &d, &img, &p), RECTCAL_ERR_ARGUMENT);
    img.step = 1;
    img.stride = 10; /* shorter than a row */
    assert_status(rectcal_detect(det, &d, &img, &p), RECTCAL_ERR_ARGUMENT);
    img.stride = 64;
    p.points_per_side = 3;
    assert_status(rectcal_detect(det, &d, &img, &p), RECTCAL_ERR_ARGUMENT);
    p = rectcal_detect_params_default();
    p.roi_x = 40;
    p.roi_w = 40;
    p.roi_h = 10;
    assert_status(rectcal_detect(det, &d, &img, &p), RECTCAL_ERR_ARGUMENT);
    assert_non_null(d.detail);
    p = rectcal_detect_params_default();
    p.decimate = 1; /* 320 wide is within the bound either way */
    assert_status(rectcal_detect(det, &d, &img, &p), RECTCAL_ERR_NOT_FOUND);
    free(mem);
    /* a detector sized for 1280x720 refuses to segment it undecimated */
    det = dt_detector(&mem, 1280, 720);
    {
        uint8_t *buf = calloc(1280 * 720, 1);
        rectcal_image_t hd = {1280, 720, 1280, 1, buf};
        assert_non_null(buf);
        p.decimate = 1;
        assert_status(rectcal_detect(det, &d, &hd, &p), RECTCAL_ERR_CAPACITY);
        p.decimate = 0;
        assert_status(rectcal_detect(det, &d, &hd, &p), RECTCAL_ERR_NOT_FOUND);
        free(buf);
    }
    free(mem);
}

/*
 * Random images: sizes 1..700 x 1..500, row strides with padding, pixel
 * steps 1..3, contents from noise to blocks to the sheets with
 * random garbage over them; the detector is sized exactly for each. It
 * must return one of its statuses, and when it says ok its points must be
 * finite and inside the image.
 */
static void random_images_never_crash(void **state)
{
    scene_rng_t rng;
    int trial, n_ok = 0, n_found[RECTCAL_STATUS_COUNT];
    (void)state;
    memset(n_found, 0, sizeof(n_found));
    scene_rng_seed(&rng, 2024);
    for (trial = 0; trial < 400; trial++) {
        int w = 1 + (int)(scene_rng_uniform(&rng) * 700), h = 1 + (int)(scene_rng_uniform(&rng) * 500);
        int step = 1 + (int)(scene_rng_uniform(&rng) * 3), pad = (int)(scene_rng_uniform(&rng) * 9);
        int kind = (int)(scene_rng_uniform(&rng) * 4), x, y, k, i;
        ptrdiff_t stride = (ptrdiff_t)w * step + pad;
        size_t bytes = (size_t)stride * h;
        uint8_t *buf = malloc(bytes);
        void *mem;
        rectcal_detector_t *det = dt_detector(&mem, w, h);
        rectcal_detect_params_t p = rectcal_detect_params_default();
        rectcal_image_t img;
        rectcal_detection_t d;
        rectcal_status_t st;
        assert_non_null(buf);
        assert_non_null(det);
        for (i = 0; i < (int)bytes; i++)
            buf[i] = (uint8_t)(256.0 * scene_rng_uniform(&rng));
        if (kind == 1) { /* blocks */
            int bs = 2 + (int)(scene_rng_uniform(&rng) * 40);
            for (y = 0; y < h; y++)
                for (x = 0; x < w; x++)
                    buf[y * stride + x * step] = (uint8_t)((((x / bs) * 7 + (y / bs) * 13) % 5) * 60);
        } else if (kind == 2) { /* a random quad of random contrast */
            double cx = w * scene_rng_uniform(&rng), cy = h * scene_rng_uniform(&rng);
            double rx = w * scene_rng_uniform(&rng), ry = h * scene_rng_uniform(&rng);
            int lo = (int)(scene_rng_uniform(&rng) * 256), hi = (int)(scene_rng_uniform(&rng) * 256);
            for (y = 0; y < h; y++)
                for (x = 0; x < w; x++)
                    buf[y * stride + x * step] =
                        (uint8_t)(fabs(x - cx) < rx / 2 && fabs(y - cy) < ry / 2 ? hi : lo);
        } else if (kind == 3) { /* smooth gradients */
            for (y = 0; y < h; y++)
                for (x = 0; x < w; x++)
                    buf[y * stride + x * step] = (uint8_t)((x * 3 + y * 5) % 256);
        }
        if (scene_rng_uniform(&rng) < 0.3) {
            p.decimate = (int)(scene_rng_uniform(&rng) * 5);
            p.points_per_side = 8 + (int)(scene_rng_uniform(&rng) * 1017);
            p.polarity = (rectcal_polarity_t)(int)(scene_rng_uniform(&rng) * 3);
            p.min_area_frac = scene_rng_uniform(&rng) * 0.5;
        }
        img.width = w;
        img.height = h;
        img.stride = stride;
        img.step = step;
        img.data = buf;
        st = rectcal_detect(det, &d, &img, &p);
        assert_int_equal(st, d.status);
        assert_true(st == RECTCAL_OK || st == RECTCAL_ERR_NOT_FOUND || st == RECTCAL_ERR_MULTIPLE ||
                    st == RECTCAL_ERR_CUT_BY_BORDER || st == RECTCAL_ERR_BLURRED ||
                    st == RECTCAL_ERR_CAPACITY);
        assert_non_null(d.detail);
        n_found[st]++;
        if (st == RECTCAL_OK) {
            n_ok++;
            for (k = 0; k < 4; k++) {
                assert_true(d.view.n[k] >= 8 && d.view.n[k] <= RECTCAL_DETECT_MAX_POINTS_PER_SIDE);
                for (i = 0; i < d.view.n[k]; i++) {
                    double u = d.view.pts[k][2 * i], v = d.view.pts[k][2 * i + 1];
                    assert_true(isfinite(u) && isfinite(v));
                    assert_true(u >= -0.5 && u <= w - 0.5 && v >= -0.5 && v <= h - 0.5);
                }
                assert_true(isfinite(d.quad[k][0]) && isfinite(d.quad[k][1]));
            }
        }
        free(mem);
        free(buf);
    }
    printf("400 random images: ok %d, not_found %d, multiple %d, cut %d, blurred %d, too_large %d\n",
           n_ok, n_found[RECTCAL_ERR_NOT_FOUND], n_found[RECTCAL_ERR_MULTIPLE],
           n_found[RECTCAL_ERR_CUT_BY_BORDER], n_found[RECTCAL_ERR_BLURRED],
           n_found[RECTCAL_ERR_CAPACITY]);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(shapes_that_are_not_quads_are_not_found),
        cmocka_unit_test(clutter_alone_is_not_found),
        cmocka_unit_test(flat_and_noise_images_are_not_found),
        cmocka_unit_test(two_similar_sheets_are_multiple_and_an_roi_picks_one),
        cmocka_unit_test(a_much_smaller_second_sheet_loses),
        cmocka_unit_test(sheets_reaching_the_border_are_cut),
        cmocka_unit_test(blurred_frames_are_blurred_and_focused_ones_are_not),
        cmocka_unit_test(polarity_chooses_the_edge_of_a_printed_frame),
        cmocka_unit_test(a_dark_rectangle_on_a_bright_surface_is_found),
        cmocka_unit_test(bad_arguments_are_named_errors),
        cmocka_unit_test(random_images_never_crash),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
