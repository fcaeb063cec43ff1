/*
 * test_draw.c: overlay drawing. The canvas copies a strided gray view; an
 * anti-aliased line puts one unit of ink in every column it crosses, a
 * plain one is an unbroken 8-connected run; dots hold pi r^2 of ink; text
 * lights exactly the font's pixels; wild or NaN coordinates are clipped or
 * ignored, never a hang or a write out of bounds.
 */
#include "testutil.h"

#include <string.h>

#include "draw.h"

static image_t black_canvas(int w, int h)
{
    image_t c;
    assert_int_equal(image_alloc(&c, w, h, 3), IMAGE_OK);
    return c;
}

/* Ink of pixel (x, y) in [0, 1]: the red channel of white on black. */
static double ink(const image_t *c, int x, int y)
{
    return c->data[(size_t)y * c->stride + 3 * (size_t)x] / 255.0;
}

static double total_ink(const image_t *c)
{
    double s = 0;
    int x, y;
    for (y = 0; y < c->height; y++)
        for (x = 0; x < c->width; x++)
            s += ink(c, x, y);
    return s;
}

static void canvas_copies_gray_view_with_pixel_step(void **state)
{
    /* YUYV-like: Y bytes at even offsets, stride 10 for 4 pixels. */
    uint8_t yuyv[2 * 10];
    rectcal_image_t v = {4, 2, 10, 2, yuyv};
    image_t c;
    int i;
    (void)state;
    for (i = 0; i < 20; i++)
        yuyv[i] = (uint8_t)(i % 2 ? 0x80 : 10 * i);
    assert_int_equal(draw_canvas_from_gray(&c, &v), IMAGE_OK);
    assert_int_equal(c.channels, 3);
    for (i = 0; i < 4; i++) {
        assert_int_equal(c.data[3 * i], 20 * i);
        assert_int_equal(c.data[3 * i + 2], 20 * i);
        assert_int_equal(c.data[c.stride + 3 * i + 1], 10 * (10 + 2 * i));
    }
    image_free(&c);
}

static void antialiased_line_puts_one_unit_of_ink_per_column(void **state)
{
    image_t c = black_canvas(64, 32);
    int x, y;
    (void)state;
    draw_line(&c, 5.0, 10.3, 50.0, 21.7, DRAW_WHITE, 1);
    for (x = 5; x <= 50; x++) {
        double s = 0;
        for (y = 0; y < 32; y++)
            s += ink(&c, x, y);
        /* Two 8-bit roundings per column: 1/255 each. */
        assert_near(s, 1.0, 2.0 / 255.0, "ink in a column");
    }
    assert_near(ink(&c, 4, 10), 0, 0, "nothing before the start");
    assert_near(ink(&c, 51, 22), 0, 0, "nothing past the end");
    image_free(&c);
}

static void plain_line_is_an_unbroken_run(void **state)
{
    image_t c = black_canvas(40, 40);
    int x, y, lit = 0;
    (void)state;
    draw_line(&c, 3, 4, 30, 17, DRAW_WHITE, 0);
    for (y = 0; y < 40; y++)
        for (x = 0; x < 40; x++)
            lit += ink(&c, x, y) > 0;
    assert_int_equal(lit, 28); /* max(|dx|, |dy|) + 1 */
    assert_near(ink(&c, 3, 4), 1, 0, "start");
    assert_near(ink(&c, 30, 17), 1, 0, "end");
    for (x = 3; x <= 30; x++) {
        int n = 0;
        for (y = 0; y < 40; y++)
            n += ink(&c, x, y) > 0;
        assert_int_equal(n, 1);
    }
    image_free(&c);
}

static void wild_coordinates_are_clipped_and_nan_ignored(void **state)
{
    image_t c = black_canvas(50, 20);
    int x;
    (void)state;
    draw_line(&c, -1e12, 10, 1e12, 10, DRAW_WHITE, 1);
    draw_line(&c, -1e12, 5, 1e12, 5, DRAW_WHITE, 0);
    for (x = 0; x < 50; x++) {
        assert_near(ink(&c, x, 10), 1, 0, "aa row 10");
        assert_near(ink(&c, x, 5), 1, 0, "plain row 5");
    }
    assert_near(total_ink(&c), 100, 1e-9, "only the two rows");
    draw_line(&c, NAN, 1, 3, 3, DRAW_RED, 1);
    draw_line(&c, 1e300, -1e300, -1e300, -1e300, DRAW_RED, 0);
    draw_dot(&c, INFINITY, 3, 2, DRAW_RED);
    draw_dot(&c, 1e300, 1e300, 2, DRAW_RED);
    draw_cross(&c, -1e200, 3, 5, DRAW_RED);
    draw_text(&c, 1 << 30, -(1 << 30), "ABC", 3, DRAW_RED);
    draw_label(&c, -1000000, 3, "ABC", 64, DRAW_RED, DRAW_BLUE);
    assert_near(total_ink(&c), 100, 1e-9, "nothing more drawn");
    image_free(&c);
}

static void dot_holds_its_area_of_ink(void **state)
{
    image_t c = black_canvas(40, 40);
    (void)state;
    draw_dot(&c, 20.3, 19.6, 6.0, DRAW_WHITE);
    /* First-order rim coverage: the error is O(1/r) of the rim length
     * times 1/255 rounding; 1% of pi r^2 covers both here. */
    assert_rel(total_ink(&c), 3.14159265358979323846 * 36.0, 0.01, "ink of a radius-6 disc");
    assert_near(ink(&c, 20, 20), 1, 0, "centre fully inked");
    image_free(&c);
}

static void text_lights_exactly_the_font_pixels(void **state)
{
    image_t c = black_canvas(60, 30);
    uint8_t rows[DRAW_GLYPH_H];
    int r, k, expected = 0;
    (void)state;
    assert_int_equal(draw_glyph(rows, 'A'), 0);
    assert_int_equal(rows[0], 0x0E); /* .###. */
    assert_int_equal(rows[3], 0x1F); /* ##### */
    draw_text(&c, 2, 3, "A", 2, DRAW_WHITE);
    for (r = 0; r < DRAW_GLYPH_H; r++)
        for (k = 0; k < DRAW_GLYPH_W; k++) {
            int on = (rows[r] >> (DRAW_GLYPH_W - 1 - k)) & 1;
            expected += 4 * on;
            assert_near(ink(&c, 2 + 2 * k, 3 + 2 * r), on, 0, "font pixel");
            assert_near(ink(&c, 3 + 2 * k, 4 + 2 * r), on, 0, "font pixel, scaled");
        }
    assert_near(total_ink(&c), expected, 0, "no other ink");
    assert_int_equal(draw_text_width("ABCD", 1), 23);
    assert_int_equal(draw_text_width("AB", 3), 33);
    assert_int_equal(draw_text_width("", 3), 0);
    assert_int_equal(draw_glyph(rows, 'a'), 0); /* lower case as capitals */
    assert_int_equal(rows[3], 0x1F);
    assert_int_equal(draw_glyph(rows, '@'), -1);
    assert_int_equal(rows[0], 0x1F);
    assert_int_equal(rows[1], 0x11);
    image_free(&c);
}

/* Copy-paste errors in a hand-made font show up as two equal glyphs. */
static void every_glyph_is_distinct(void **state)
{
    const char *chars = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZ .,:-+=/#%()_";
    size_t n = strlen(chars), i, j;
    (void)state;
    for (i = 0; i < n; i++) {
        uint8_t a[DRAW_GLYPH_H];
        if (draw_glyph(a, chars[i]) != 0)
            fail_msg("no glyph for '%c'", chars[i]);
        for (j = i + 1; j < n; j++) {
            uint8_t b[DRAW_GLYPH_H];
            draw_glyph(b, chars[j]);
            if (memcmp(a, b, sizeof(a)) == 0)
                fail_msg("glyphs '%c' and '%c' are the same", chars[i], chars[j]);
        }
    }
}

static void label_draws_a_box_behind_the_text(void **state)
{
    image_t c = black_canvas(30, 20);
    (void)state;
    draw_label(&c, 2, 2, "1", 1, DRAW_WHITE, (draw_color_t){0, 0, 255});
    /* The box spans x 1..7, y 1..9 (glyph 5x7 plus one pixel of margin). */
    assert_int_equal(c.data[1 * c.stride + 3 * 1 + 2], 255);
    assert_int_equal(c.data[9 * c.stride + 3 * 7 + 2], 255);
    assert_int_equal(c.data[10 * c.stride + 3 * 8 + 2], 0);
    /* '1' top row ..#.. -> pixel (4, 2) white. */
    assert_int_equal(c.data[2 * c.stride + 3 * 4], 255);
    /* At the corner of the canvas: clipped, no crash. */
    draw_label(&c, 27, 17, "88", 2, DRAW_WHITE, DRAW_BLACK);
    image_free(&c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(canvas_copies_gray_view_with_pixel_step),
        cmocka_unit_test(antialiased_line_puts_one_unit_of_ink_per_column),
        cmocka_unit_test(plain_line_is_an_unbroken_run),
        cmocka_unit_test(wild_coordinates_are_clipped_and_nan_ignored),
        cmocka_unit_test(dot_holds_its_area_of_ink),
        cmocka_unit_test(text_lights_exactly_the_font_pixels),
        cmocka_unit_test(every_glyph_is_distinct),
        cmocka_unit_test(label_draws_a_box_behind_the_text),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
