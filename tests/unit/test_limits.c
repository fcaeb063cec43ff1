/*
 * test_limits.c: every documented limit (README "Limits"), at the limit
 * and one past it. At the limit the input is taken; past it the answer is
 * a named error, never a crash, a wrap-around or a silent truncation.
 *
 *   views in one calibration      RECTCAL_MAX_VIEWS (32)       too_large
 *   points per side, calibration  2..4194304 (engine sizing)    size 0 / init NULL / too_large
 *   detector frame                1..32767 a side               size 0 / init NULL / too_large
 *   detector points per side      8..1024                       bad_argument
 *   observation file              1000000 points a side,        parse error naming file:line
 *                                 image 1..1000000 a side
 *   scene file                    1..32 views, 2..1000000       error naming file:line
 *                                 points per side
 *   image files                   65535 a side, 2^27 pixels     image_too_large
 *   captured frames               1..32767 a side               -EINVAL
 *   rectcald config               width/height 16384,           error naming file:line
 *                                 views 2..32
 *   JSON documents                64 levels of nesting          error naming the line
 *
 * Image files past their limits in every format (PNG, JPEG, PNM headers
 * claiming 1e5 a side or 400 Mpx) are in test_image.c; here the PGM
 * boundary itself.
 */
#include "testutil.h"

#include <errno.h>
#include <string.h>

#include "calib_scenes.h"
#include "capture.h"
#include "config.h"
#include "image.h"
#include "json.h"
#include "obs.h"
#include "scene_json.h"

/* ---- calibration: views ------------------------------------------------ */

static void thirty_two_views_calibrate_thirty_three_are_too_large(void **state)
{
    scene_t s;
    scene_rng_t rng;
    cs_obs_t o;
    cs_engine_t e;
    rectcal_result_t r;
    rectcal_calib_params_t p = rectcal_calib_params_default();
    rectcal_view_t views[RECTCAL_MAX_VIEWS + 1];
    size_t n = rectcal_calib_size(RECTCAL_MAX_VIEWS, 50);
    void *mem;
    int v;
    (void)state;

    assert_true(n > 0);
    assert_int_equal(rectcal_calib_size(RECTCAL_MAX_VIEWS + 1, 50), 0);
    mem = malloc(n + 4096);
    assert_non_null(mem);
    assert_null(rectcal_calib_init(mem, n + 4096, RECTCAL_MAX_VIEWS + 1, 50));
    free(mem);

    /* 32 noise-free views without distortion: the truth, to 1e-9 */
    assert_non_null(cs_engine(&e, RECTCAL_MAX_VIEWS, 50));
    scene_rng_seed(&rng, 3232);
    cs_random_scene(&s, &rng, RECTCAL_MAX_VIEWS, 0);
    assert_int_equal(cs_sample(&o, &s, 3232), 0);
    p.n_radial = 0;
    assert_status(rectcal_calib_solve(e.calib, &r, o.views, RECTCAL_MAX_VIEWS, s.width,
                                      s.height, &p),
                  RECTCAL_OK);
    printf("32 views: fx %.9f (true %.9f), u0 %.9f (%.9f)\n", r.cam.fx, s.cam.fx, r.cam.u0,
           s.cam.u0);
    assert_true(cs_max_rel_error(&r.cam, r.aspect, &s) <= 1e-9);

    /* 33: one more than any engine holds */
    for (v = 0; v <= RECTCAL_MAX_VIEWS; v++)
        views[v] = o.views[v % RECTCAL_MAX_VIEWS];
    assert_status(rectcal_calib_solve(e.calib, &r, views, RECTCAL_MAX_VIEWS + 1, s.width,
                                      s.height, &p),
                  RECTCAL_ERR_CAPACITY);
    assert_string_equal(rectcal_status_name(r.status), "too_large");
    assert_true(r.cam.fx == 0.0 && r.n_views == 0);
    cs_free(&o);
    cs_engine_free(&e);
}

/* ---- calibration: points per side ---------------------------------------- */

#define CALIB_MAX_POINTS (1 << 22) /* lib/calib.c MAX_POINTS_PER_SIDE */

static void points_per_side_past_the_engine_are_too_large(void **state)
{
    scene_t s;
    scene_rng_t rng;
    cs_obs_t o;
    cs_engine_t e;
    rectcal_result_t r;
    rectcal_calib_params_t p = rectcal_calib_params_default();
    (void)state;

    assert_true(rectcal_calib_size(2, CALIB_MAX_POINTS) > 0);
    assert_int_equal(rectcal_calib_size(2, CALIB_MAX_POINTS + 1), 0);
    assert_int_equal(rectcal_calib_size(2, 1), 0);
    /* the engine's memory does not grow with the points (it reads the
     * caller's views): the largest costs what the smallest does */
    assert_int_equal(rectcal_calib_size(2, CALIB_MAX_POINTS), rectcal_calib_size(2, 2));

    /* an engine sized for 49 points a side, views of 50: named, not read */
    assert_non_null(cs_engine(&e, 3, 49));
    scene_rng_seed(&rng, 4949);
    cs_random_scene(&s, &rng, 3, 0);
    assert_int_equal(cs_sample(&o, &s, 4949), 0);
    assert_status(rectcal_calib_solve(e.calib, &r, o.views, 3, s.width, s.height, &p),
                  RECTCAL_ERR_CAPACITY);
    printf("50 points a side on an engine of 49: %s, view %d side %d\n",
           rectcal_status_name(r.status), r.bad_view, r.bad_side);
    assert_int_equal(r.bad_view, 0);
    cs_engine_free(&e);
    /* ... and at its size, taken */
    assert_non_null(cs_engine(&e, 3, 50));
    assert_status(rectcal_calib_solve(e.calib, &r, o.views, 3, s.width, s.height, &p),
                  RECTCAL_OK);
    cs_engine_free(&e);
    cs_free(&o);
}

/* ---- the detector ---------------------------------------------------------- */

static void detector_frames_up_to_32767_a_side(void **state)
{
    rectcal_detect_params_t p = rectcal_detect_params_default();
    rectcal_detection_t d;
    rectcal_image_t img;
    rectcal_detector_t *det;
    size_t n;
    void *mem;
    uint8_t *pix;
    (void)state;

    assert_true(rectcal_detector_size(32767, 32767) > 0);
    assert_int_equal(rectcal_detector_size(32768, 100), 0);
    assert_int_equal(rectcal_detector_size(100, 32768), 0);
    assert_int_equal(rectcal_detector_size(0, 100), 0);
    printf("detector for 32767 x 32767: %.2f MB\n", rectcal_detector_size(32767, 32767) / 1e6);

    /* the widest frame, 32767 x 64: searched (decimated to the working
     * size), an answer, no crash */
    n = rectcal_detector_size(32767, 64);
    mem = malloc(n);
    pix = malloc(32767 * 64);
    assert_non_null(mem);
    assert_non_null(pix);
    memset(pix, 90, 32767 * 64);
    det = rectcal_detector_init(mem, n, 32767, 64);
    assert_non_null(det);
    assert_null(rectcal_detector_init(mem, n, 32768, 64));
    img.width = 32767;
    img.height = 64;
    img.stride = 32767;
    img.step = 1;
    img.data = pix;
    assert_status(rectcal_detect(det, &d, &img, &p), RECTCAL_ERR_NOT_FOUND);
    /* a frame larger than the detector was sized for */
    img.height = 65;
    img.width = 1000;
    assert_status(rectcal_detect(det, &d, &img, &p), RECTCAL_ERR_CAPACITY);

    /* points per side: 1024 taken, 1025 refused */
    img.width = 640;
    img.height = 64;
    p.points_per_side = RECTCAL_DETECT_MAX_POINTS_PER_SIDE;
    assert_true(rectcal_detect(det, &d, &img, &p) != RECTCAL_ERR_ARGUMENT);
    p.points_per_side = RECTCAL_DETECT_MAX_POINTS_PER_SIDE + 1;
    assert_status(rectcal_detect(det, &d, &img, &p), RECTCAL_ERR_ARGUMENT);
    free(pix);
    free(mem);
}

/* ---- observation files ------------------------------------------------------ */

static obs_status_t read_text(obs_set_t *set, const char *text, size_t len, obs_error_t *err)
{
    FILE *in = fmemopen((void *)text, len, "r");
    obs_status_t st;
    assert_non_null(in);
    st = obs_read_stream(set, in, "limits.obs", err);
    fclose(in);
    return st;
}

/* A file with one view whose side AB has n points (and image w x h). */
static char *obs_text(size_t *len, int w, int h, long n)
{
    size_t cap = 128 + (size_t)(n + 8) * 8, k = 0;
    char *t = malloc(cap);
    long i;
    int s;
    assert_non_null(t);
    k += (size_t)sprintf(t + k, "rectcal-obs 1\nimage %d %d\nview big\n", w, h);
    for (s = 0; s < 4; s++) {
        long m = s == 0 ? n : 2;
        k += (size_t)sprintf(t + k, "side %s %ld\n", (const char *[]){"AB", "BC", "CD", "DA"}[s],
                             m);
        for (i = 0; i < m && k + 16 < cap; i++) {
            memcpy(t + k, "1 2\n", 4);
            k += 4;
        }
    }
    *len = k;
    return t;
}

static void observation_files_take_a_million_points_a_side(void **state)
{
    obs_set_t set;
    obs_error_t err;
    size_t len;
    char *t;
    (void)state;

    t = obs_text(&len, 640, 480, OBS_MAX_POINTS_PER_SIDE);
    obs_init(&set);
    assert_int_equal(read_text(&set, t, len, &err), OBS_OK);
    assert_int_equal(set.views[0].n[0], OBS_MAX_POINTS_PER_SIDE);
    obs_free(&set);
    free(t);

    t = obs_text(&len, 640, 480, OBS_MAX_POINTS_PER_SIDE + 1L);
    obs_init(&set);
    assert_int_equal(read_text(&set, t, len, &err), OBS_ERR_PARSE);
    printf("%s\n", err.message);
    assert_non_null(strstr(err.message, "limits.obs:4:"));
    assert_int_equal(set.n_views, 0);
    obs_free(&set);
    free(t);

    t = obs_text(&len, OBS_MAX_IMAGE_SIDE, OBS_MAX_IMAGE_SIDE, 2);
    obs_init(&set);
    assert_int_equal(read_text(&set, t, len, &err), OBS_OK);
    obs_free(&set);
    free(t);
    t = obs_text(&len, OBS_MAX_IMAGE_SIDE + 1, 480, 2);
    obs_init(&set);
    assert_int_equal(read_text(&set, t, len, &err), OBS_ERR_PARSE);
    printf("%s\n", err.message);
    assert_non_null(strstr(err.message, "limits.obs:2:"));
    obs_free(&set);
    free(t);
}

/* ---- scene files -------------------------------------------------------------- */

static scene_file_status_t scene_with(scene_file_t *sf, int n_views, long points)
{
    char *t = malloc(512 + 64 * (size_t)n_views);
    size_t k = 0;
    int v;
    scene_file_status_t st;
    assert_non_null(t);
    k += (size_t)sprintf(t + k, "{\"camera\": {\"fx\": 600, \"fy\": 600, \"u0\": 320, \"v0\": 240, "
                                "\"width\": 640, \"height\": 480},\n\"rectangle\": [6, 8],\n"
                                "\"points_per_side\": %ld,\n\"views\": [",
                         points);
    for (v = 0; v < n_views; v++)
        k += (size_t)sprintf(t + k, "%s{\"angles_deg\": [%d, 30, 20], \"T\": [0, 0, 20]}",
                             v ? ",\n" : "\n", v * 10);
    k += (size_t)sprintf(t + k, "]}\n");
    st = scene_file_parse(sf, t, k, "limits.json");
    free(t);
    return st;
}

static void scene_files_take_32_views_and_a_million_points(void **state)
{
    scene_file_t sf;
    (void)state;
    assert_int_equal(scene_with(&sf, SCENE_MAX_VIEWS, SCENE_MAX_POINTS_PER_SIDE), SCENE_FILE_OK);
    assert_int_equal(sf.scene.n_views, SCENE_MAX_VIEWS);
    scene_file_free(&sf);
    assert_int_equal(scene_with(&sf, SCENE_MAX_VIEWS + 1, 10), SCENE_FILE_PARSE);
    printf("%s\n", sf.err);
    assert_non_null(strstr(sf.err, "limits.json:"));
    scene_file_free(&sf);
    assert_int_equal(scene_with(&sf, 2, SCENE_MAX_POINTS_PER_SIDE + 1L), SCENE_FILE_PARSE);
    printf("%s\n", sf.err);
    assert_non_null(strstr(sf.err, "limits.json:"));
    scene_file_free(&sf);
}

/* ---- image files ------------------------------------------------------------------ */

static void image_files_up_to_65535_a_side(void **state)
{
    image_t g;
    char err[256];
    uint8_t *pgm = malloc(64 + 65536);
    int k;
    (void)state;
    assert_non_null(pgm);
    /* 65535 x 1: taken */
    k = sprintf((char *)pgm, "P5\n65535 1\n255\n");
    memset(pgm + k, 7, 65535);
    assert_int_equal(image_decode(&g, pgm, (size_t)k + 65535, "wide.pgm", err, sizeof(err)),
                     IMAGE_OK);
    assert_int_equal(g.width, 65535);
    image_free(&g);
    /* 65536 x 1: refused before anything is allocated */
    k = sprintf((char *)pgm, "P5\n65536 1\n255\n");
    memset(pgm + k, 7, 65536);
    assert_int_equal(image_decode(&g, pgm, (size_t)k + 65536, "wider.pgm", err, sizeof(err)),
                     IMAGE_ERR_TOO_LARGE);
    printf("%s\n", err);
    assert_null(g.data);
    free(pgm);
    /* 2^27 pixels: the allocation limit */
    assert_int_equal(image_alloc(&g, 16384, 8192, 1), IMAGE_OK);
    image_free(&g);
    assert_int_equal(image_alloc(&g, 16384, 8193, 1), IMAGE_ERR_TOO_LARGE);
}

/* ---- captured frames ------------------------------------------------------------------ */

static void captured_frames_up_to_32767_a_side(void **state)
{
    uint8_t *buf = calloc(32768, 2);
    cap_frame_t f;
    rectcal_image_t img;
    (void)state;
    assert_non_null(buf);
    memset(&f, 0, sizeof(f));
    f.data = buf;
    f.format = CAP_FMT_GREY;
    f.width = 32767;
    f.height = 1;
    f.bytesperline = 32767;
    f.bytes = 32767;
    assert_int_equal(cap_frame_gray(&img, &f, NULL, 0), 0);
    assert_int_equal(img.width, 32767);
    f.width = 32768;
    f.bytesperline = 32768;
    f.bytes = 32768;
    assert_int_equal(cap_frame_gray(&img, &f, NULL, 0), -EINVAL);
    f.width = 1;
    f.height = 32768;
    f.bytesperline = 1;
    f.bytes = 32768;
    assert_int_equal(cap_frame_gray(&img, &f, NULL, 0), -EINVAL);
    free(buf);
}

/* ---- rectcald's config ----------------------------------------------------------------- */

static void config_sizes_and_views_within_their_ranges(void **state)
{
    cfg_t c;
    char err[512];
    (void)state;
    cfg_defaults(&c);
    assert_int_equal(cfg_set(&c, "width", "16384", "command line", 0, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&c, "width", "16385", "command line", 0, err, sizeof(err)), -1);
    printf("%s\n", err);
    assert_int_equal(cfg_set(&c, "views", "32", "command line", 0, err, sizeof(err)), 0);
    assert_int_equal(cfg_set(&c, "views", "33", "command line", 0, err, sizeof(err)), -1);
    printf("%s\n", err);
    assert_int_equal(cfg_set(&c, "max_views", "33", "command line", 0, err, sizeof(err)), -1);
}

/* ---- JSON ----------------------------------------------------------------------------------- */

static void json_nests_64_levels_deep(void **state)
{
    char text[200], err[128];
    json_value_t *v;
    int i;
    (void)state;
    for (i = 0; i < 65; i++)
        text[i] = '[';
    for (i = 0; i < 65; i++)
        text[65 + i] = ']';
    /* 65 brackets: the document's value at depth 0, 64 levels inside it */
    v = json_parse(text, 130, err, sizeof(err));
    assert_non_null(v);
    json_free(v);
    memmove(text + 1, text, 130);
    text[0] = '[';
    text[131] = ']';
    v = json_parse(text, 132, err, sizeof(err));
    assert_null(v);
    printf("66 brackets: %s\n", err);
    assert_non_null(strstr(err, "line 1: nesting deeper than 64"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(thirty_two_views_calibrate_thirty_three_are_too_large),
        cmocka_unit_test(points_per_side_past_the_engine_are_too_large),
        cmocka_unit_test(detector_frames_up_to_32767_a_side),
        cmocka_unit_test(observation_files_take_a_million_points_a_side),
        cmocka_unit_test(scene_files_take_32_views_and_a_million_points),
        cmocka_unit_test(image_files_up_to_65535_a_side),
        cmocka_unit_test(captured_frames_up_to_32767_a_side),
        cmocka_unit_test(config_sizes_and_views_within_their_ranges),
        cmocka_unit_test(json_nests_64_levels_deep),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
