/*
 * test_detect_overlay.c: what `rectcal detect --overlay` draws
 * (tools/common/detect_io.c) is what issue 3 asks a person to see at once:
 * the quad, the edge points and the labels A-D at their vertices, read
 * back from the canvas, not assumed. On a rendered frame of issue 3's
 * conditions:
 *   - every edge point's pixel is the point colour (yellow: a dot of
 *     radius 1.2 px covers the pixel it is centred in);
 *   - next to every vertex the quad's line passes (a green pixel within
 *     1 px of the vertex);
 *   - within 30 px of every vertex a label box (green, the text black)
 *     spells the vertex's letter, decoded from the box's pixels against the
 *     font (draw_glyph), so a wrong letter, a missing label or a label at
 *     the wrong vertex fails;
 *   - pixels away from the drawing keep the frame's gray;
 *   - a frame where nothing is found shows its status and no points.
 */
#include "testutil.h"

#include <string.h>

#include "detect_io.h"
#include "detect_testutil.h"
#include "draw.h"

static const uint8_t *px(const image_t *c, int x, int y)
{
    return c->data + (size_t)y * c->stride + (size_t)x * 3;
}

static int is_color(const image_t *c, int x, int y, draw_color_t k)
{
    const uint8_t *p;
    if (x < 0 || y < 0 || x >= c->width || y >= c->height)
        return 0;
    p = px(c, x, y);
    return p[0] == k.r && p[1] == k.g && p[2] == k.b;
}

/*
 * Looks for a one-letter label box of scale s whose top-left box corner is
 * within the window [x0, x1) x [y0, y1): a (5 s + 2 s) x (7 s + 2 s) box
 * of background bg, the glyph's ink cells black. Returns the letter among
 * "ABCD" that the pixels spell, or 0 if no box is there.
 */
static char find_label(const image_t *c, int x0, int y0, int x1, int y1, int s, draw_color_t bg)
{
    const char *letters = "ABCD";
    int bw = DRAW_GLYPH_W * s + 2 * s, bh = DRAW_GLYPH_H * s + 2 * s, x, y, l;
    for (y = y0; y < y1; y++)
        for (x = x0; x < x1; x++)
            for (l = 0; l < 4; l++) {
                uint8_t rows[DRAW_GLYPH_H];
                int i, j, match = 1;
                draw_glyph(rows, letters[l]);
                for (j = 0; j < bh && match; j++)
                    for (i = 0; i < bw && match; i++) {
                        int gx = (i - s) / s, gy = (j - s) / s;
                        int inside = i >= s && j >= s && gx < DRAW_GLYPH_W && gy < DRAW_GLYPH_H;
                        int ink = inside && (rows[gy] >> (DRAW_GLYPH_W - 1 - gx)) & 1;
                        match = is_color(c, x + i, y + j, ink ? DRAW_BLACK : bg);
                    }
                if (match)
                    return letters[l];
            }
    return 0;
}

static void found_quad_points_and_labels_are_drawn(void **state)
{
    scene_t s = dt_scene(640, 480, 0.1);
    scene_rng_t rng;
    render_params_t p;
    image_t img, canvas;
    rectcal_image_t view;
    rectcal_detection_t d;
    void *mem;
    rectcal_detector_t *det = dt_detector(&mem, 640, 480);
    int k, i, v, n_points = 0, yellow = 0;
    double cx = 0.0, cy = 0.0;
    (void)state;
    assert_non_null(det);
    render_params_default(&p);
    scene_rng_seed(&rng, 77);
    for (v = 0; v < 3; v++) {
        rectcal_detect_params_t dp = rectcal_detect_params_default();
        s.seed = 7700 + (uint64_t)v;
        dt_random_view(&s, &rng, 30.0, 0.4, 10.0);
        dt_render(&img, &s, &p);
        view = image_view(&img);
        assert_status(rectcal_detect(det, &d, &view, &dp), RECTCAL_OK);
        assert_int_equal(detect_io_overlay(&canvas, &view, &d), IMAGE_OK);
        assert_int_equal(canvas.channels, 3);
        assert_int_equal(canvas.width, 640);
        assert_int_equal(canvas.height, 480);
        cx = cy = 0.0;
        for (k = 0; k < 4; k++) {
            cx += 0.25 * d.quad[k][0];
            cy += 0.25 * d.quad[k][1];
        }
        /* every edge point's own pixel is yellow */
        for (k = 0; k < 4; k++)
            for (i = 0; i < d.view.n[k]; i++) {
                int x = (int)floor(d.view.pts[k][2 * i] + 0.5),
                    y = (int)floor(d.view.pts[k][2 * i + 1] + 0.5);
                n_points++;
                yellow += is_color(&canvas, x, y, DRAW_YELLOW);
            }
        /* the quad's line at every vertex, and the vertex's label nearby */
        for (k = 0; k < 4; k++) {
            int x = (int)floor(d.quad[k][0] + 0.5), y = (int)floor(d.quad[k][1] + 0.5), gx, gy,
                green = 0;
            char got;
            for (gy = -1; gy <= 1; gy++)
                for (gx = -1; gx <= 1; gx++) {
                    const uint8_t *q = px(&canvas, x + gx, y + gy);
                    green |= q[1] > 150 && q[1] > q[0] + 100 && q[1] > q[2] + 100;
                }
            if (!green)
                fail_msg("view %d: no green quad line within 1 px of vertex %c (%.1f, %.1f)", v,
                         "ABCD"[k], d.quad[k][0], d.quad[k][1]);
            got = find_label(&canvas, x - 30, y - 30, x + 30, y + 30, 2, DRAW_GREEN);
            printf("view %d vertex %c at (%.1f, %.1f): label read back '%c'\n", v, "ABCD"[k],
                   d.quad[k][0], d.quad[k][1], got ? got : '?');
            if (got != "ABCD"[k])
                fail_msg("view %d: the label within 30 px of vertex %c reads '%c'", v, "ABCD"[k],
                         got ? got : '?');
        }
        /* the status line, top left, on green */
        assert_true(is_color(&canvas, 3, 3, DRAW_GREEN));
        /* the sheet's centre keeps its gray */
        {
            int x = (int)floor(cx + 0.5), y = (int)floor(cy + 0.5);
            const uint8_t *q = px(&canvas, x, y);
            uint8_t g = img.data[(size_t)y * img.stride + (size_t)x];
            assert_true(q[0] == g && q[1] == g && q[2] == g);
        }
        image_free(&canvas);
        image_free(&img);
    }
    printf("%d of %d edge points drawn yellow at their pixel\n", yellow, n_points);
    assert_int_equal(yellow, n_points);
    free(mem);
}

/* Nothing found: the status is shown (red), no point and no quad drawn. */
static void not_found_shows_the_status_and_nothing_else(void **state)
{
    uint8_t *buf = malloc(320 * 240);
    rectcal_image_t view = {320, 240, 320, 1, buf};
    rectcal_detect_params_t dp = rectcal_detect_params_default();
    rectcal_detection_t d;
    image_t canvas;
    void *mem;
    rectcal_detector_t *det = dt_detector(&mem, 320, 240);
    int x, y, colored = 0;
    (void)state;
    assert_non_null(buf);
    assert_non_null(det);
    memset(buf, 128, 320 * 240);
    assert_status(rectcal_detect(det, &d, &view, &dp), RECTCAL_ERR_NOT_FOUND);
    assert_int_equal(detect_io_overlay(&canvas, &view, &d), IMAGE_OK);
    assert_true(is_color(&canvas, 3, 3, DRAW_RED));
    for (y = 40; y < 240; y++)
        for (x = 0; x < 320; x++) {
            const uint8_t *q = px(&canvas, x, y);
            colored += !(q[0] == 128 && q[1] == 128 && q[2] == 128);
        }
    assert_int_equal(colored, 0);
    image_free(&canvas);
    free(mem);
    free(buf);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(found_quad_points_and_labels_are_drawn),
        cmocka_unit_test(not_found_shows_the_status_and_nothing_else),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
