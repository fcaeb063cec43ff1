/*
 * draw.h: overlays on an RGB canvas made from a gray frame, so a person
 * sees at once what the detector found (`rectcal detect --overlay`,
 * `rectcal report`): lines (plain or anti-aliased), dots, crosses and text
 * labels in a small built-in 5x7 bitmap font (digits, A-Z, a few signs).
 *
 * Coordinates are pixels in the image convention of core.h: (0, 0) is the
 * centre of the top-left pixel, so a detector's sub-pixel points can be
 * drawn as they are. Anything outside the canvas is clipped; non-finite
 * coordinates draw nothing. Host-side (the canvas allocates); reentrant.
 */
#ifndef RECTCAL_DRAW_H
#define RECTCAL_DRAW_H

#include "image.h"

typedef struct {
    uint8_t r, g, b;
} draw_color_t;

#define DRAW_GLYPH_W 5
#define DRAW_GLYPH_H 7
#define DRAW_GLYPH_ADVANCE 6 /* columns from one glyph to the next */
#define DRAW_MAX_SCALE 64     /* larger text scales draw nothing */

/* A few colours that read well over gray. */
#define DRAW_RED ((draw_color_t){255, 40, 40})
#define DRAW_GREEN ((draw_color_t){40, 220, 40})
#define DRAW_BLUE ((draw_color_t){60, 120, 255})
#define DRAW_YELLOW ((draw_color_t){255, 220, 0})
#define DRAW_CYAN ((draw_color_t){0, 220, 220})
#define DRAW_MAGENTA ((draw_color_t){230, 60, 230})
#define DRAW_WHITE ((draw_color_t){255, 255, 255})
#define DRAW_BLACK ((draw_color_t){0, 0, 0})

/* An RGB canvas (channels 3) holding a copy of the gray view (any step). */
image_status_t draw_canvas_from_gray(image_t *canvas, const rectcal_image_t *gray);

/* Blends colour into pixel (x, y) with opacity a in [0, 1]; outside: no-op. */
void draw_blend(image_t *canvas, int x, int y, draw_color_t color, double a);

/*
 * A segment from (x0, y0) to (x1, y1). antialias 1: Xiaolin Wu's line, each
 * step's unit of ink split between the two pixels nearest the true line
 * (so a column's ink sums to 1); 0: Bresenham between the nearest pixels.
 */
void draw_line(image_t *canvas, double x0, double y0, double x1, double y1, draw_color_t color,
               int antialias);

/* A filled disc of the given radius (pixels), its rim anti-aliased. */
void draw_dot(image_t *canvas, double x, double y, double radius, draw_color_t color);

/* A '+' centred on (x, y), each arm half pixels long (plain lines). */
void draw_cross(image_t *canvas, double x, double y, double half, draw_color_t color);

/* The closed polygon through n points ((n,2) pixels), anti-aliased. */
void draw_polygon(image_t *canvas, const double *pts, int n, draw_color_t color);

/*
 * Text in the 5x7 font, each font pixel a scale x scale block, the top-left
 * of the first glyph at pixel (x, y). Glyphs: 0-9, A-Z (a-z drawn as
 * capitals), space and . , : - + = / # % ( ) ; anything else is drawn as a
 * hollow box. draw_label puts a filled background box (1 font pixel of
 * margin) behind the text. draw_text_width is the width in pixels (0 for
 * empty text, a scale outside 1..DRAW_MAX_SCALE or over 10000 characters).
 */
void draw_text(image_t *canvas, int x, int y, const char *text, int scale, draw_color_t color);
void draw_label(image_t *canvas, int x, int y, const char *text, int scale, draw_color_t fg,
                draw_color_t bg);
int draw_text_width(const char *text, int scale);
/* One glyph's rows into rows[7] (bit 4 = leftmost column); returns 0, or
 * -1 when the character has no glyph (rows then hold the hollow box). */
int draw_glyph(uint8_t rows[DRAW_GLYPH_H], char c);

#endif /* RECTCAL_DRAW_H */
