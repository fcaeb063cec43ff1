/*
 * draw.c: overlay primitives on an RGB canvas (draw.h).
 *
 * Segments are clipped to the canvas (grown by one pixel so anti-aliased
 * ink at the border survives) before any stepping, so a wild coordinate
 * (1e9, a diverged fit) costs nothing and draws only what is visible.
 */
#include "draw.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

image_status_t draw_canvas_from_gray(image_t *canvas, const rectcal_image_t *gray)
{
    image_status_t st;
    int x, y;
    if (!canvas || !gray || !gray->data || gray->step < 1)
        return IMAGE_ERR_ARGUMENT;
    st = image_alloc(canvas, gray->width, gray->height, 3);
    if (st != IMAGE_OK)
        return st;
    for (y = 0; y < gray->height; y++) {
        const uint8_t *s = gray->data + (ptrdiff_t)y * gray->stride;
        uint8_t *d = canvas->data + (size_t)y * canvas->stride;
        for (x = 0; x < gray->width; x++, s += gray->step, d += 3)
            d[0] = d[1] = d[2] = *s;
    }
    return IMAGE_OK;
}

void draw_blend(image_t *canvas, int x, int y, draw_color_t color, double a)
{
    uint8_t *p;
    if (x < 0 || y < 0 || x >= canvas->width || y >= canvas->height || !(a > 0.0))
        return;
    if (a > 1.0)
        a = 1.0;
    p = canvas->data + (size_t)y * canvas->stride + (size_t)x * (size_t)canvas->channels;
    if (canvas->channels == 3) {
        p[0] = (uint8_t)lround(p[0] + a * (color.r - p[0]));
        p[1] = (uint8_t)lround(p[1] + a * (color.g - p[1]));
        p[2] = (uint8_t)lround(p[2] + a * (color.b - p[2]));
    } else {
        int yv = (299 * color.r + 587 * color.g + 114 * color.b + 500) / 1000;
        p[0] = (uint8_t)lround(p[0] + a * (yv - p[0]));
    }
}

/* Liang-Barsky: clips the segment to [xmin, xmax] x [ymin, ymax]; returns
 * 0 when nothing is left. */
static int clip_segment(double *x0, double *y0, double *x1, double *y1, double xmin, double ymin,
                        double xmax, double ymax)
{
    double dx = *x1 - *x0, dy = *y1 - *y0, t0 = 0.0, t1 = 1.0;
    double p[4] = {-dx, dx, -dy, dy};
    double q[4] = {*x0 - xmin, xmax - *x0, *y0 - ymin, ymax - *y0};
    int i;
    for (i = 0; i < 4; i++) {
        if (p[i] == 0.0) {
            if (q[i] < 0.0)
                return 0;
        } else {
            double t = q[i] / p[i];
            if (p[i] < 0.0) {
                if (t > t1)
                    return 0;
                if (t > t0)
                    t0 = t;
            } else {
                if (t < t0)
                    return 0;
                if (t < t1)
                    t1 = t;
            }
        }
    }
    *x1 = *x0 + t1 * dx;
    *y1 = *y0 + t1 * dy;
    *x0 = *x0 + t0 * dx;
    *y0 = *y0 + t0 * dy;
    return 1;
}

void draw_line(image_t *canvas, double x0, double y0, double x1, double y1, draw_color_t color,
               int antialias)
{
    if (!isfinite(x0) || !isfinite(y0) || !isfinite(x1) || !isfinite(y1))
        return;
    if (!clip_segment(&x0, &y0, &x1, &y1, -1.0, -1.0, canvas->width, canvas->height))
        return;
    if (antialias) {
        /* Step along the major axis at integer positions; the minor
         * coordinate's ink goes to its two nearest pixels by distance. */
        int steep = fabs(y1 - y0) > fabs(x1 - x0);
        double a0 = steep ? y0 : x0, b0 = steep ? x0 : y0;
        double a1 = steep ? y1 : x1, b1 = steep ? x1 : y1;
        long i, ia, ib;
        double slope;
        if (a0 > a1) {
            double t = a0;
            a0 = a1;
            a1 = t;
            t = b0;
            b0 = b1;
            b1 = t;
        }
        slope = (a1 > a0) ? (b1 - b0) / (a1 - a0) : 0.0;
        ia = lround(a0);
        ib = lround(a1);
        for (i = ia; i <= ib; i++) {
            double b = b0 + slope * ((double)i - a0);
            double fl = floor(b), fr = b - fl;
            int lo = (int)fl;
            if (steep) {
                draw_blend(canvas, lo, (int)i, color, 1.0 - fr);
                draw_blend(canvas, lo + 1, (int)i, color, fr);
            } else {
                draw_blend(canvas, (int)i, lo, color, 1.0 - fr);
                draw_blend(canvas, (int)i, lo + 1, color, fr);
            }
        }
    } else {
        /* Bresenham between the nearest pixels of the clipped ends. */
        long xa = lround(x0), ya = lround(y0), xb = lround(x1), yb = lround(y1);
        long dx = labs(xb - xa), dy = -labs(yb - ya), err = dx + dy;
        long sx = xa < xb ? 1 : -1, sy = ya < yb ? 1 : -1;
        for (;;) {
            draw_blend(canvas, (int)xa, (int)ya, color, 1.0);
            if (xa == xb && ya == yb)
                break;
            if (2 * err >= dy) {
                err += dy;
                xa += sx;
            }
            if (2 * err <= dx) {
                err += dx;
                ya += sy;
            }
        }
    }
}

void draw_dot(image_t *canvas, double x, double y, double radius, draw_color_t color)
{
    int xa, xb, ya, yb, i, j;
    if (!isfinite(x) || !isfinite(y) || !(radius > 0.0) || radius > 1e4)
        return;
    if (x + radius + 1.0 < 0.0 || y + radius + 1.0 < 0.0 || x - radius - 1.0 > canvas->width ||
        y - radius - 1.0 > canvas->height)
        return;
    xa = (int)floor(fmax(x - radius - 1.0, 0.0));
    ya = (int)floor(fmax(y - radius - 1.0, 0.0));
    xb = (int)ceil(fmin(x + radius + 1.0, canvas->width - 1.0));
    yb = (int)ceil(fmin(y + radius + 1.0, canvas->height - 1.0));
    for (j = ya; j <= yb; j++)
        for (i = xa; i <= xb; i++) {
            /* Coverage of the pixel by the disc, to first order in the
             * distance of its centre from the rim. */
            double d = hypot(i - x, j - y);
            double a = radius + 0.5 - d;
            draw_blend(canvas, i, j, color, a > 1.0 ? 1.0 : a);
        }
}

void draw_cross(image_t *canvas, double x, double y, double half, draw_color_t color)
{
    draw_line(canvas, x - half, y, x + half, y, color, 0);
    draw_line(canvas, x, y - half, x, y + half, color, 0);
}

void draw_polygon(image_t *canvas, const double *pts, int n, draw_color_t color)
{
    int i;
    for (i = 0; i < n; i++) {
        int j = (i + 1) % n;
        draw_line(canvas, pts[2 * i], pts[2 * i + 1], pts[2 * j], pts[2 * j + 1], color, 1);
    }
}

/* ---- the font ----------------------------------------------------------- */

/* 5x7 glyphs, rows top to bottom, '#' ink. */
static const struct {
    char c;
    const char *rows;
} font[] = {
    {'0', ".###." "#...#" "#..##" "#.#.#" "##..#" "#...#" ".###."},
    {'1', "..#.." ".##.." "..#.." "..#.." "..#.." "..#.." ".###."},
    {'2', ".###." "#...#" "....#" "...#." "..#.." ".#..." "#####"},
    {'3', "#####" "...#." "..#.." "...#." "....#" "#...#" ".###."},
    {'4', "...#." "..##." ".#.#." "#..#." "#####" "...#." "...#."},
    {'5', "#####" "#...." "####." "....#" "....#" "#...#" ".###."},
    {'6', "..##." ".#..." "#...." "####." "#...#" "#...#" ".###."},
    {'7', "#####" "....#" "...#." "..#.." ".#..." ".#..." ".#..."},
    {'8', ".###." "#...#" "#...#" ".###." "#...#" "#...#" ".###."},
    {'9', ".###." "#...#" "#...#" ".####" "....#" "...#." ".##.."},
    {'A', ".###." "#...#" "#...#" "#####" "#...#" "#...#" "#...#"},
    {'B', "####." "#...#" "#...#" "####." "#...#" "#...#" "####."},
    {'C', ".###." "#...#" "#...." "#...." "#...." "#...#" ".###."},
    {'D', "###.." "#..#." "#...#" "#...#" "#...#" "#..#." "###.."},
    {'E', "#####" "#...." "#...." "####." "#...." "#...." "#####"},
    {'F', "#####" "#...." "#...." "####." "#...." "#...." "#...."},
    {'G', ".###." "#...#" "#...." "#.###" "#...#" "#...#" ".####"},
    {'H', "#...#" "#...#" "#...#" "#####" "#...#" "#...#" "#...#"},
    {'I', ".###." "..#.." "..#.." "..#.." "..#.." "..#.." ".###."},
    {'J', "..###" "...#." "...#." "...#." "...#." "#..#." ".##.."},
    {'K', "#...#" "#..#." "#.#.." "##..." "#.#.." "#..#." "#...#"},
    {'L', "#...." "#...." "#...." "#...." "#...." "#...." "#####"},
    {'M', "#...#" "##.##" "#.#.#" "#.#.#" "#...#" "#...#" "#...#"},
    {'N', "#...#" "#...#" "##..#" "#.#.#" "#..##" "#...#" "#...#"},
    {'O', ".###." "#...#" "#...#" "#...#" "#...#" "#...#" ".###."},
    {'P', "####." "#...#" "#...#" "####." "#...." "#...." "#...."},
    {'Q', ".###." "#...#" "#...#" "#...#" "#.#.#" "#..#." ".##.#"},
    {'R', "####." "#...#" "#...#" "####." "#.#.." "#..#." "#...#"},
    {'S', ".####" "#...." "#...." ".###." "....#" "....#" "####."},
    {'T', "#####" "..#.." "..#.." "..#.." "..#.." "..#.." "..#.."},
    {'U', "#...#" "#...#" "#...#" "#...#" "#...#" "#...#" ".###."},
    {'V', "#...#" "#...#" "#...#" "#...#" "#...#" ".#.#." "..#.."},
    {'W', "#...#" "#...#" "#...#" "#.#.#" "#.#.#" "#.#.#" ".#.#."},
    {'X', "#...#" "#...#" ".#.#." "..#.." ".#.#." "#...#" "#...#"},
    {'Y', "#...#" "#...#" ".#.#." "..#.." "..#.." "..#.." "..#.."},
    {'Z', "#####" "....#" "...#." "..#.." ".#..." "#...." "#####"},
    {' ', "....." "....." "....." "....." "....." "....." "....."},
    {'.', "....." "....." "....." "....." "....." ".##.." ".##.."},
    {',', "....." "....." "....." "....." ".##.." "..#.." ".#..."},
    {':', "....." ".##.." ".##.." "....." ".##.." ".##.." "....."},
    {'-', "....." "....." "....." "#####" "....." "....." "....."},
    {'+', "....." "..#.." "..#.." "#####" "..#.." "..#.." "....."},
    {'=', "....." "....." "#####" "....." "#####" "....." "....."},
    {'/', "....." "....#" "...#." "..#.." ".#..." "#...." "....."},
    {'#', ".#.#." ".#.#." "#####" ".#.#." "#####" ".#.#." ".#.#."},
    {'%', "##..." "##..#" "...#." "..#.." ".#..." "#..##" "...##"},
    {'(', "...#." "..#.." ".#..." ".#..." ".#..." "..#.." "...#."},
    {')', ".#..." "..#.." "...#." "...#." "...#." "..#.." ".#..."},
    {'_', "....." "....." "....." "....." "....." "....." "#####"}, /* status names */
};

int draw_glyph(uint8_t rows[DRAW_GLYPH_H], char c)
{
    size_t i;
    int r, k;
    if (c >= 'a' && c <= 'z')
        c = (char)(c - 'a' + 'A');
    for (i = 0; i < sizeof(font) / sizeof(font[0]); i++) {
        if (font[i].c != c)
            continue;
        for (r = 0; r < DRAW_GLYPH_H; r++) {
            rows[r] = 0;
            for (k = 0; k < DRAW_GLYPH_W; k++)
                if (font[i].rows[r * DRAW_GLYPH_W + k] == '#')
                    rows[r] |= (uint8_t)(1u << (DRAW_GLYPH_W - 1 - k));
        }
        return 0;
    }
    /* No glyph: a hollow box. */
    for (r = 0; r < DRAW_GLYPH_H; r++)
        rows[r] = (r == 0 || r == DRAW_GLYPH_H - 1) ? 0x1F : 0x11;
    return -1;
}

int draw_text_width(const char *text, int scale)
{
    size_t n = text ? strlen(text) : 0;
    if (n == 0 || scale < 1 || scale > DRAW_MAX_SCALE || n > 10000)
        return 0;
    return (int)((n - 1) * DRAW_GLYPH_ADVANCE + DRAW_GLYPH_W) * scale;
}

void draw_text(image_t *canvas, int x, int y, const char *text, int scale, draw_color_t color)
{
    long gx = x;
    if (!text || scale < 1 || scale > DRAW_MAX_SCALE)
        return;
    for (; *text && gx < canvas->width; text++, gx += DRAW_GLYPH_ADVANCE * scale) {
        uint8_t rows[DRAW_GLYPH_H];
        int r, k, i, j;
        draw_glyph(rows, *text);
        for (r = 0; r < DRAW_GLYPH_H; r++)
            for (k = 0; k < DRAW_GLYPH_W; k++) {
                if (!(rows[r] & (1u << (DRAW_GLYPH_W - 1 - k))))
                    continue;
                for (j = 0; j < scale; j++)
                    for (i = 0; i < scale; i++)
                        draw_blend(canvas, (int)(gx + k * scale + i), y + r * scale + j, color,
                                   1.0);
            }
    }
}

void draw_label(image_t *canvas, int x, int y, const char *text, int scale, draw_color_t fg,
                draw_color_t bg)
{
    long w = draw_text_width(text, scale), h = (long)DRAW_GLYPH_H * scale, i, j;
    long x0 = (long)x - scale, y0 = (long)y - scale, x1 = (long)x + w + scale,
         y1 = (long)y + h + scale;
    if (w == 0 || scale > DRAW_MAX_SCALE)
        return;
    /* The box, clipped to the canvas. */
    for (j = y0 < 0 ? 0 : y0; j < y1 && j < canvas->height; j++)
        for (i = x0 < 0 ? 0 : x0; i < x1 && i < canvas->width; i++)
            draw_blend(canvas, (int)i, (int)j, bg, 1.0);
    draw_text(canvas, x, y, text, scale, fg);
}
