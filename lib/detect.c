/*
 * detect.c: finds the rectangle in a gray frame and measures sub-pixel
 * points along its four sides (include/rectcal/detect.h gives the
 * outline). The parts, in the order a frame goes through them:
 *
 *   working image   the frame (or its ROI) read in place, or averaged over
 *                   d x d blocks into the workspace when d > 1;
 *   thresholds      per 8x8 tile: the minimum and maximum over the 3x3
 *                   tiles around it; a pixel is bright above the midpoint,
 *                   dark below, unknown where max - min < min_contrast
 *                   (AprilTag's apriltag_quad_thresh.c does the same; the
 *                   unknown class keeps flat paper and flat desk from
 *                   breaking into noise specks, and keeps them cheap);
 *   loops           the boundary of every 4-connected bright or dark
 *                   region, traced along the cracks between pixels with the
 *                   region on the right, each exactly once (every crack
 *                   with the class on one side belongs to one loop);
 *                   clockwise loops (on screen) are outer boundaries;
 *   quads           a big outer loop is simplified (Douglas-Peucker), its
 *                   edges grouped into straight runs, and four runs clearly
 *                   longer than the rest are its sides; a line fitted to
 *                   the middle of each gives the coarse vertices;
 *   candidates      each quad is checked with sub-pixel edge fits at 16
 *                   points per side (lib/edgefit.h): right polarity, enough
 *                   contrast, near the boundary;
 *   choice          nesting (inner edge of a frame wins, small content
 *                   loses), then the largest, unless another separate
 *                   candidate is nearly as large (MULTIPLE);
 *   tracking        on the winner, full resolution: from each side's middle
 *                   towards both ends, predict the next crossing from the
 *                   last points (a local line), fit it, accept it when it is
 *                   where predicted with the side's polarity and contrast;
 *                   stop short of the adjacent side and where the points
 *                   turn inwards (a rounded corner);
 *   vertices        each the meet of quadratics fitted to the points of its
 *                   two sides nearest it (the sides are bent by distortion,
 *                   so straight lines through distant points miss the
 *                   corner by tenths of a pixel).
 *
 * Coordinates: pixel centres at integers (core.h); a crack vertex (i, j)
 * of the working grid, the corner between working pixels, is at
 * (d i - 1/2, d j - 1/2) in frame pixels.
 */
#include "rectcal/detect.h"

#include <math.h>
#include <string.h>

#include "edgefit.h"
#include "geom.h"
#include "linalg.h"

#define DETECT_MAGIC 0x52434454u /* "RCDT" */
#define TILE 8                   /* threshold tile, working pixels */
#define MAX_SIDE_DIM 32767
#define MAX_CAND 32      /* quads kept from the loops (largest first) */
#define MAX_POLY 64      /* Douglas-Peucker vertices before a loop is "not a quad" */
#define MAX_GROUPS 64
#define SIDE_SAMPLES 16  /* contour samples per side for the edge check */
#define TRACK_HISTORY 8  /* points the local prediction line is fitted to */
#define MAX_MISSES 5     /* consecutive failed fits that end a side's tracking */
#define ROUNDING_PX 0.1  /* inward departure that raises a suspicion of a rounded corner */
#define ROUNDING_CONFIRM_PX 1.0 /* and the departure that confirms it (real paper edges
                                 * have kinks of 0.5-0.8 px) */
#define ROUNDING_ZONE 0.15      /* roundings are looked for in this end fraction of a side
                                  * (a radius up to 15% of the side; further in, a real paper
                                  * edge may have kinks and waves of a pixel) */
#define ROUNDING_REF_POINTS 16 /* the reference: a quadratic through this many last points, */
#define ROUNDING_REF_SPAN_PX 48.0 /* or more, to span this far (4 x ROUNDING_SPAN_PX) */
#define ROUNDING_SPAN_PX 12.0   /* within this far along the side (a rounding of radius R
                                 * departs by d^2 / 2R: 1 px after 7 px for R = 25 px) */
#define PI 3.14159265358979323846
#define RUN_TURN (20.0 * PI / 180.0) /* simplified edges turning less are one run */

/* Classes in the segmentation image; bit 7 marks "this pixel's top crack
 * has been traced" (only a loop of the pixel's own class runs along it
 * eastwards, so one bit is enough). */
#define CLS_UNKNOWN 0
#define CLS_DARK 1
#define CLS_BRIGHT 2
#define CLS_OUTSIDE 3 /* the one-pixel frame around the image */
#define CLS_MASK 3
#define CLS_TOP_DONE 0x80

typedef struct {
    double v[4][2];      /* vertices in loop order (clockwise on screen), ROI pixels */
    double line[4][3];   /* side k from v[k] to v[k+1], normalised lines */
    double samp[4][SIDE_SAMPLES][2]; /* boundary samples along side k, ROI pixels */
    int nsamp[4];
    int bright_inside;
    double area;         /* quad area, px^2 */
    int valid;           /* passed the edge check */
    double blur, contrast; /* medians over the edge check's fits */
    int alive;           /* still in the running during the choice */
    double nest_area;    /* standing for a nest: the area of its outermost candidate */
} cand_t;

typedef struct {
    double t, c;     /* along-axis coordinate (integer) and measured crossing */
    double sigma;    /* blur across the edge, pixels */
    double b;        /* |step|, grey levels */
} tpoint_t;

struct rectcal_detector {
    uint32_t magic;
    int max_w, max_h;
    int cap_w, cap_h;      /* working image bounds */
    size_t cap_px, tile_cap, loop_cap;
    uint8_t *dec;          /* decimated working image (d > 1) */
    uint8_t *cls;          /* classes + top-crack marks, (ww + 2) x (wh + 2) with a frame of
                            * CLS_OUTSIDE, so tracing never tests bounds */
    uint8_t *tmin, *tmax, *dmin, *dmax; /* per tile, raw and dilated */
    int32_t *loop;         /* (loop_cap, 2) crack vertices of the loop being read */

    cand_t cand[MAX_CAND];
    int ncand;
    double cut_area;       /* largest loop touching the border that looks like part of a quad */
    int aspect_rejected;   /* quads of the minimum area refused for their side ratio */

    /* tracking scratch for one side, and the reported points */
    /* point buffers, cap_pts per side: a side has at most one point per
     * pixel along its axis, so no more than the frame's longer side */
    int cap_pts;
    tpoint_t *run[2];
    tpoint_t *side_pts[4];
    int side_n[4];
    int side_axis[4];
    double *pts[4];        /* (cap_pts, 2) each: the reported points */
    double *sortbuf;       /* 4 cap_pts + 8 SIDE_SAMPLES: medians */
};

/* ---- memory ---------------------------------------------------------------- */

#define ALIGN_SLACK 16

static size_t align_up(size_t n)
{
    return (n + 15u) & ~(size_t)15u;
}

typedef struct {
    int cap_w, cap_h, cap_pts;
    size_t cap_px, tile_cap, loop_cap;
    size_t off_dec, off_cls, off_tiles, off_loop, off_pts, total;
} layout_t;

static int layout(layout_t *l, int max_w, int max_h)
{
    size_t tw, th;
    if (max_w < 1 || max_h < 1 || max_w > MAX_SIDE_DIM || max_h > MAX_SIDE_DIM)
        return 0;
    l->cap_w = max_w < RECTCAL_DETECT_WORK_MAX_SIDE ? max_w : RECTCAL_DETECT_WORK_MAX_SIDE;
    l->cap_h = max_h < RECTCAL_DETECT_WORK_MAX_SIDE ? max_h : RECTCAL_DETECT_WORK_MAX_SIDE;
    l->cap_px = (size_t)l->cap_w * (size_t)l->cap_h;
    tw = ((size_t)l->cap_w + TILE - 1) / TILE;
    th = ((size_t)l->cap_h + TILE - 1) / TILE;
    l->tile_cap = tw * th;
    /* A convex region's crack boundary is as long as its bounding box's
     * perimeter; three times the image's leaves room for ragged edges.
     * Longer loops are traced (for the marks) but not kept. */
    l->loop_cap = 6 * ((size_t)l->cap_w + (size_t)l->cap_h) + 64;
    l->off_dec = align_up(sizeof(struct rectcal_detector));
    /* the decimated image exists only for d >= 2: at most half of each
     * dimension, and within the working bounds */
    {
        size_t dw = (size_t)(max_w / 2 < l->cap_w ? max_w / 2 : l->cap_w);
        size_t dh = (size_t)(max_h / 2 < l->cap_h ? max_h / 2 : l->cap_h);
        l->off_cls = l->off_dec + align_up(dw * dh + 1);
    }
    l->off_tiles = l->off_cls + align_up(((size_t)l->cap_w + 2) * ((size_t)l->cap_h + 2));
    l->off_loop = l->off_tiles + align_up(4 * l->tile_cap);
    l->cap_pts = max_w > max_h ? max_w : max_h;
    if (l->cap_pts > RECTCAL_DETECT_MAX_POINTS_PER_SIDE)
        l->cap_pts = RECTCAL_DETECT_MAX_POINTS_PER_SIDE;
    if (l->cap_pts < 16)
        l->cap_pts = 16;
    l->off_pts = l->off_loop + align_up(2 * sizeof(int32_t) * l->loop_cap);
    /* run 2, side_pts 4 (tpoint_t), pts 4 x 2 and sortbuf 4 (double) */
    l->total = l->off_pts + align_up(6 * sizeof(tpoint_t) * (size_t)l->cap_pts) +
               align_up(12 * sizeof(double) * (size_t)l->cap_pts + 8 * SIDE_SAMPLES * sizeof(double)) +
               ALIGN_SLACK;
    return 1;
}

size_t rectcal_detector_size(int max_width, int max_height)
{
    layout_t l;
    return layout(&l, max_width, max_height) ? l.total : 0;
}

rectcal_detector_t *rectcal_detector_init(void *mem, size_t size, int max_width,
                                          int max_height)
{
    layout_t l;
    uint8_t *base;
    rectcal_detector_t *d;
    if (!mem || !layout(&l, max_width, max_height) || size < l.total)
        return NULL;
    base = (uint8_t *)mem;
    base += (16u - ((uintptr_t)base & 15u)) & 15u;
    d = (rectcal_detector_t *)(void *)base;
    memset(d, 0, sizeof(*d));
    d->magic = DETECT_MAGIC;
    d->max_w = max_width;
    d->max_h = max_height;
    d->cap_w = l.cap_w;
    d->cap_h = l.cap_h;
    d->cap_px = l.cap_px;
    d->tile_cap = l.tile_cap;
    d->loop_cap = l.loop_cap;
    d->dec = base + l.off_dec;
    d->cls = base + l.off_cls;
    d->tmin = base + l.off_tiles;
    d->tmax = d->tmin + l.tile_cap;
    d->dmin = d->tmax + l.tile_cap;
    d->dmax = d->dmin + l.tile_cap;
    d->loop = (int32_t *)(void *)(base + l.off_loop);
    d->cap_pts = l.cap_pts;
    {
        tpoint_t *tp = (tpoint_t *)(void *)(base + l.off_pts);
        double *dp = (double *)(void *)(base + l.off_pts +
                                        align_up(6 * sizeof(tpoint_t) * (size_t)l.cap_pts));
        int k;
        for (k = 0; k < 2; k++)
            d->run[k] = tp + (size_t)k * l.cap_pts;
        for (k = 0; k < 4; k++)
            d->side_pts[k] = tp + (size_t)(2 + k) * l.cap_pts;
        for (k = 0; k < 4; k++)
            d->pts[k] = dp + (size_t)k * 2 * l.cap_pts;
        d->sortbuf = dp + (size_t)8 * l.cap_pts;
    }
    return d;
}

/* ---- parameters ------------------------------------------------------------ */

rectcal_detect_params_t rectcal_detect_params_default(void)
{
    rectcal_detect_params_t p;
    memset(&p, 0, sizeof(p));
    p.polarity = RECTCAL_POLARITY_AUTO;
    p.min_area_frac = 0.02;
    p.min_aspect = 1.0;
    p.max_aspect = 6.0;
    p.roi_x = p.roi_y = p.roi_w = p.roi_h = 0;
    p.min_contrast = 20.0;
    p.max_blur_px = 2.5;
    p.border_margin_px = 3;
    p.points_per_side = 100;
    p.min_coverage = 0.5;
    p.nest_area_ratio = 0.3;
    p.multiple_area_ratio = 0.5;
    p.decimate = 0;
    return p;
}

static int params_ok(const rectcal_detect_params_t *p)
{
    return (p->polarity == RECTCAL_POLARITY_AUTO ||
            p->polarity == RECTCAL_POLARITY_BRIGHT_ON_DARK ||
            p->polarity == RECTCAL_POLARITY_DARK_ON_BRIGHT) &&
           p->min_area_frac >= 0.0 && p->min_area_frac <= 1.0 && p->min_aspect >= 1.0 &&
           p->max_aspect >= p->min_aspect && p->max_aspect <= 1e3 && p->roi_w >= 0 &&
           p->roi_h >= 0 && p->min_contrast >= 1.0 && p->min_contrast <= 255.0 &&
           p->max_blur_px > 0.0 && p->max_blur_px <= 8.0 && p->border_margin_px >= 0 &&
           p->border_margin_px <= 1000 && p->points_per_side >= 8 &&
           p->points_per_side <= RECTCAL_DETECT_MAX_POINTS_PER_SIDE && p->min_coverage >= 0.0 &&
           p->min_coverage <= 1.0 && p->nest_area_ratio > 0.0 && p->nest_area_ratio <= 1.0 &&
           p->multiple_area_ratio > 0.0 && p->multiple_area_ratio <= 1.0 && p->decimate >= 0 &&
           p->decimate <= 4;
}

/* ---- small numerics -------------------------------------------------------- */

static double sq(double x)
{
    return x * x;
}

/* In-place insertion sort; the arrays here are at most a few thousand
 * long and mostly short. Returns the median (0 for n = 0). */
static double median(double *a, int n)
{
    int i, j;
    if (n <= 0)
        return 0.0;
    for (i = 1; i < n; i++) {
        double v = a[i];
        for (j = i - 1; j >= 0 && a[j] > v; j--)
            a[j + 1] = a[j];
        a[j + 1] = v;
    }
    return n % 2 ? a[n / 2] : 0.5 * (a[n / 2 - 1] + a[n / 2]);
}

/* Least-squares polynomial c(t) = sum_k q[k] x^k, x = (t - t0) / ts,
 * degree 1..3, through points (t_i, c_i); t0 is their mean t and ts
 * their half range, which keeps the normal equations well conditioned.
 * Returns 0 when they are singular. */
#define POLY_MAX_DEGREE 3
typedef struct {
    double q[POLY_MAX_DEGREE + 1];
    double t0, ts;
    int degree;
} poly_t;

static int fit_poly(poly_t *p, const tpoint_t *pt, int n, int degree)
{
    double a[(POLY_MAX_DEGREE + 1) * (POLY_MAX_DEGREE + 1)], r[POLY_MAX_DEGREE + 1];
    double s[2 * POLY_MAX_DEGREE + 1], tmin, tmax;
    int i, k, j, m = degree + 1;
    if (degree < 1 || degree > POLY_MAX_DEGREE || n < m)
        return 0;
    tmin = tmax = pt[0].t;
    p->t0 = 0.0;
    for (i = 0; i < n; i++) {
        p->t0 += pt[i].t;
        tmin = pt[i].t < tmin ? pt[i].t : tmin;
        tmax = pt[i].t > tmax ? pt[i].t : tmax;
    }
    p->t0 /= n;
    p->ts = 0.5 * (tmax - tmin);
    if (!(p->ts > 0.0))
        return 0;
    for (k = 0; k < 2 * m - 1; k++)
        s[k] = 0.0;
    for (k = 0; k < m; k++)
        r[k] = 0.0;
    for (i = 0; i < n; i++) {
        double x = (pt[i].t - p->t0) / p->ts, xk = 1.0;
        for (k = 0; k < 2 * m - 1; k++) {
            s[k] += xk;
            if (k < m)
                r[k] += xk * pt[i].c;
            xk *= x;
        }
    }
    for (k = 0; k < m; k++)
        for (j = 0; j < m; j++)
            a[k * m + j] = s[k + j];
    if (rectcal_la_cholesky(a, m) != 0)
        return 0;
    rectcal_la_cholesky_solve(a, m, r);
    p->degree = degree;
    for (k = 0; k <= POLY_MAX_DEGREE; k++)
        p->q[k] = k < m ? r[k] : 0.0;
    return 1;
}

static double poly_eval(const poly_t *p, double t)
{
    double x = (t - p->t0) / p->ts, v = 0.0;
    int k;
    for (k = p->degree; k >= 0; k--)
        v = v * x + p->q[k];
    return v;
}

static double poly_slope(const poly_t *p, double t)
{
    double x = (t - p->t0) / p->ts, v = 0.0;
    int k;
    for (k = p->degree; k >= 1; k--)
        v = v * x + k * p->q[k];
    return v / p->ts;
}

/* ---- working image and thresholds ------------------------------------------ */

/* Averages d x d blocks of src into dst (ww x wh, step 1). */
static void decimate(uint8_t *dst, int ww, int wh, const rectcal_image_t *src, int d)
{
    int x, y, i, j, half = d * d / 2;
    for (y = 0; y < wh; y++)
        for (x = 0; x < ww; x++) {
            int s = 0;
            for (j = 0; j < d; j++) {
                const uint8_t *row = src->data + (ptrdiff_t)(y * d + j) * src->stride;
                for (i = 0; i < d; i++)
                    s += row[(ptrdiff_t)(x * d + i) * src->step];
            }
            dst[(size_t)y * ww + x] = (uint8_t)((s + half) / (d * d));
        }
}

/* Pixel (x, y) of the class image, x in -1..ww, y in -1..wh. */
static uint8_t *cls_row(const rectcal_detector_t *det, int ww, int y)
{
    return det->cls + (ptrdiff_t)(y + 1) * (ww + 2) + 1;
}

/* Step 1 of classify: the minimum and maximum grey level of each TILE x TILE tile of the
 * working image, into det->tmin and det->tmax ((th, tw) each). */
static void tile_extremes(rectcal_detector_t *det, const rectcal_image_t *w, int tw, int th)
{
    int x, y, tx;
    memset(det->tmin, 255, (size_t)tw * th);
    memset(det->tmax, 0, (size_t)tw * th);
    for (y = 0; y < w->height; y++) {
        const uint8_t *row = w->data + (ptrdiff_t)y * w->stride;
        uint8_t *mn = det->tmin + (size_t)(y / TILE) * tw;
        uint8_t *mx = det->tmax + (size_t)(y / TILE) * tw;
        for (tx = 0; tx < tw; tx++) {
            int x1 = (tx + 1) * TILE < w->width ? (tx + 1) * TILE : w->width;
            int lo = mn[tx], hi = mx[tx];
            if (w->step == 1) { /* the common case, which compilers vectorise */
                const uint8_t *r = row + tx * TILE;
                int nx = x1 - tx * TILE;
                for (x = 0; x < nx; x++) {
                    lo = r[x] < lo ? r[x] : lo;
                    hi = r[x] > hi ? r[x] : hi;
                }
            } else {
                for (x = tx * TILE; x < x1; x++) {
                    int v = row[(ptrdiff_t)x * w->step];
                    lo = v < lo ? v : lo;
                    hi = v > hi ? v : hi;
                }
            }
            mn[tx] = (uint8_t)lo;
            mx[tx] = (uint8_t)hi;
        }
    }
}

/* Step 2: the 3x3 dilation of the tile extremes into det->dmin and det->dmax: every pixel's
 * threshold sees at least one tile (8 px) beyond its own on every side. */
static void dilate_extremes(rectcal_detector_t *det, int tw, int th)
{
    int tx, ty;
    for (ty = 0; ty < th; ty++)
        for (tx = 0; tx < tw; tx++) {
            int lo = 255, hi = 0, i, j;
            for (j = ty - 1; j <= ty + 1; j++)
                for (i = tx - 1; i <= tx + 1; i++) {
                    if (i < 0 || j < 0 || i >= tw || j >= th)
                        continue;
                    lo = det->tmin[j * tw + i] < lo ? det->tmin[j * tw + i] : lo;
                    hi = det->tmax[j * tw + i] > hi ? det->tmax[j * tw + i] : hi;
                }
            det->dmin[ty * tw + tx] = (uint8_t)lo;
            det->dmax[ty * tw + tx] = (uint8_t)hi;
        }
}

/*
 * Step 3: the contrast (grey levels, dilated max - min) a tile needs to set its own
 * threshold: min_contrast, or 0.4 of the contrast of the strongest edges in view (the 95th
 * percentile of the tiles with min_contrast) when that is more. A wood desk's grain (20-40
 * levels) then takes the threshold of the sheet's edge (80-100) instead of its own, which
 * would split it into bright and dark streaks touching the sheet. A target much fainter than
 * the strongest clutter in view needs an ROI.
 */
static int segmentation_contrast(const rectcal_detector_t *det, int ntiles, int min_contrast)
{
    int hist[256], n_contrasted = 0, seg_contrast = min_contrast, acc, i;
    memset(hist, 0, sizeof(hist));
    for (i = 0; i < ntiles; i++) {
        int c = det->dmax[i] - det->dmin[i];
        if (c >= min_contrast) {
            hist[c]++;
            n_contrasted++;
        }
    }
    for (i = 255, acc = 0; i > 0 && n_contrasted > 0; i--) {
        acc += hist[i];
        if (acc >= 0.05 * n_contrasted)
            break;
    }
    if (n_contrasted > 0 && (int)(0.4 * i) > seg_contrast)
        seg_contrast = (int)(0.4 * i);
    return seg_contrast;
}

/*
 * Step 4: each tile's threshold thr, (th, tw) grey levels. A tile with seg_contrast sets its
 * own, the midpoint of its dilated extremes; one with less takes the threshold of the
 * nearest tile that has enough (chamfer distance, two raster passes): flat paper then stays
 * solidly bright and flat desk solidly dark instead of breaking into noise specks, and a
 * region reaching the border keeps its outline. dist is that distance, tiles (255: no tile
 * with the contrast anywhere).
 */
static void spread_thresholds(uint8_t *thr, uint8_t *dist, const rectcal_detector_t *det,
                              int tw, int th, int seg_contrast)
{
    int pass, tx, ty, i;
    for (i = 0; i < tw * th; i++) {
        int ok = det->dmax[i] - det->dmin[i] >= seg_contrast;
        thr[i] = (uint8_t)((det->dmin[i] + det->dmax[i] + 1) / 2);
        dist[i] = ok ? 0 : 255;
    }
    for (pass = 0; pass < 2; pass++) {
        int dy = pass == 0 ? 1 : -1;
        for (ty = pass == 0 ? 0 : th - 1; ty >= 0 && ty < th; ty += dy)
            for (tx = pass == 0 ? 0 : tw - 1; tx >= 0 && tx < tw; tx += dy) {
                /* the four neighbours already visited in this pass */
                static const int NX[4] = {-1, -1, 0, 1}, NY[4] = {0, -1, -1, -1};
                int t = ty * tw + tx, n;
                for (n = 0; n < 4; n++) {
                    int nx = tx + dy * NX[n], ny = ty + dy * NY[n], u;
                    if (nx < 0 || ny < 0 || nx >= tw || ny >= th)
                        continue;
                    u = ny * tw + nx;
                    if (dist[u] < 254 && dist[u] + 1 < dist[t]) {
                        dist[t] = (uint8_t)(dist[u] + 1);
                        thr[t] = thr[u];
                    }
                }
            }
    }
}

/* Step 5: each pixel's class into det->cls: bright at or above its tile's threshold, dark
 * below, unknown where no tile has the contrast; the one-pixel frame around the image
 * CLS_OUTSIDE. */
static void write_classes(rectcal_detector_t *det, const rectcal_image_t *w, const uint8_t *thr,
                          const uint8_t *dist, int tw)
{
    int x, y, tx;
    for (y = 0; y < w->height; y++) {
        const uint8_t *row = w->data + (ptrdiff_t)y * w->stride;
        uint8_t *out = cls_row(det, w->width, y);
        const uint8_t *tt = thr + (size_t)(y / TILE) * tw, *td = dist + (size_t)(y / TILE) * tw;
        for (tx = 0; tx < tw; tx++) {
            int x1 = (tx + 1) * TILE < w->width ? (tx + 1) * TILE : w->width, t2 = 2 * tt[tx];
            if (td[tx] == 255) {
                for (x = tx * TILE; x < x1; x++)
                    out[x] = CLS_UNKNOWN;
            } else if (w->step == 1) {
                for (x = tx * TILE; x < x1; x++)
                    out[x] = (uint8_t)(1 + (2 * row[x] >= t2));
            } else {
                for (x = tx * TILE; x < x1; x++)
                    out[x] = (uint8_t)(1 + (2 * row[(ptrdiff_t)x * w->step] >= t2));
            }
        }
        out[-1] = out[w->width] = CLS_OUTSIDE;
    }
    memset(cls_row(det, w->width, -1) - 1, CLS_OUTSIDE, (size_t)w->width + 2);
    memset(cls_row(det, w->width, w->height) - 1, CLS_OUTSIDE, (size_t)w->width + 2);
}

/* The class of every pixel of the working image w (the file's "thresholds" part). The
 * thresholds reuse the raw tile extremes' memory once they are dilated: thr in tmax, the
 * distance in tmin. */
static void classify(rectcal_detector_t *det, const rectcal_image_t *w, int min_contrast)
{
    int tw = (w->width + TILE - 1) / TILE, th = (w->height + TILE - 1) / TILE;
    tile_extremes(det, w, tw, th);
    dilate_extremes(det, tw, th);
    spread_thresholds(det->tmax, det->tmin, det, tw, th,
                      segmentation_contrast(det, tw * th, min_contrast));
    write_classes(det, w, det->tmax, det->tmin, tw);
}

/* ---- loops ----------------------------------------------------------------- */

typedef struct {
    int n;             /* vertices stored (the loop closes back to vertex 0) */
    int overflow;      /* longer than the buffer: not kept */
    long long area2;   /* twice the signed area, working px^2; > 0 outer */
    long cracks, edge_cracks, border_cracks; /* left side opposite class / outside */
} loop_info_t;

/* Moves E, S, W, N (v down); the pixel on the right and on the left of a
 * move starting at crack vertex (i, j) is (i + R_DX, j + R_DY), etc. A
 * crack vertex is named by the pixel below and right of it. */
static const int MOVE_DX[4] = {1, 0, -1, 0}, MOVE_DY[4] = {0, 1, 0, -1};
static const int R_DX[4] = {0, -1, -1, 0}, R_DY[4] = {0, 0, -1, -1};
static const int L_DX[4] = {0, 0, -1, -1}, L_DY[4] = {-1, 0, 0, -1};

/*
 * Traces the loop of class c that starts with the top crack of pixel
 * (x0, y0), eastwards, with the class on the right. At each crack vertex:
 * turn right when the pixel ahead on the right is not c, left when the one
 * ahead on the left is c (4-connectivity: diagonal neighbours are not
 * joined), else go straight. Every directed crack has one successor and
 * one predecessor under this rule, so the loops are disjoint cycles.
 * Twice the area accumulates as sum (i j' - i' j): -j, i, j, -i for a move
 * E, S, W, N.
 */
static void trace_loop(rectcal_detector_t *det, loop_info_t *li, int ww, int wh, int x0,
                       int y0, int c)
{
    const ptrdiff_t S = ww + 2;
    uint8_t *g = cls_row(det, ww, 0);
    ptrdiff_t off_r[4], off_l[4], mv[4], p = (ptrdiff_t)y0 * S + x0, p0 = p;
    int i = x0, j = y0, dir = 0, d, opp = c == CLS_BRIGHT ? CLS_DARK : CLS_BRIGHT;
    long steps = 0, max_steps = 4L * (ww + 1) * (wh + 1) + 8;
    size_t cap = det->loop_cap;
    int32_t *out = det->loop;
    for (d = 0; d < 4; d++) {
        off_r[d] = R_DY[d] * S + R_DX[d];
        off_l[d] = L_DY[d] * S + L_DX[d];
        mv[d] = MOVE_DY[d] * S + MOVE_DX[d];
    }
    memset(li, 0, sizeof(*li));
    do {
        int lc = g[p + off_l[dir]] & CLS_MASK;
        li->cracks++;
        li->border_cracks += lc == CLS_OUTSIDE;
        li->edge_cracks += lc == opp;
        switch (dir) {
        case 0:
            g[p] |= CLS_TOP_DONE;
            li->area2 -= j;
            break;
        case 1:
            li->area2 += i;
            break;
        case 2:
            li->area2 += j;
            break;
        default:
            li->area2 -= i;
            break;
        }
        p += mv[dir];
        i += MOVE_DX[dir];
        j += MOVE_DY[dir];
        if ((size_t)li->n < cap) {
            out[2 * li->n] = i;
            out[2 * li->n + 1] = j;
            li->n++;
        } else {
            li->overflow = 1;
        }
        if ((g[p + off_r[dir]] & CLS_MASK) != c)
            dir = (dir + 1) & 3;
        else if ((g[p + off_l[dir]] & CLS_MASK) == c)
            dir = (dir + 3) & 3;
    } while (!(p == p0 && dir == 0) && ++steps < max_steps);
    (void)wh;
}

/* ---- quads from loops ------------------------------------------------------ */

typedef struct {
    const int32_t *v; /* (n, 2) crack vertices */
    int n;
    int d;            /* decimation */
} loopv_t;

static double lx(const loopv_t *L, int k)
{
    return L->v[2 * (((k % L->n) + L->n) % L->n)];
}

static double ly(const loopv_t *L, int k)
{
    return L->v[2 * (((k % L->n) + L->n) % L->n) + 1];
}

/*
 * Douglas-Peucker simplification of the closed loop with tolerance eps
 * (working px). Writes the kept vertex indices, ascending, to idx; returns
 * their count, or 0 when more than MAX_POLY are needed (not a polygon
 * with a few sides).
 */
static int simplify(int *idx, const loopv_t *L, double eps)
{
    int stack[2 * MAX_POLY + 8][2], sp = 0, m = 0, k, far = 0;
    double best = -1.0;
    for (k = 1; k < L->n; k++) {
        double dd = sq(lx(L, k) - lx(L, 0)) + sq(ly(L, k) - ly(L, 0));
        if (dd > best) {
            best = dd;
            far = k;
        }
    }
    if (far == 0)
        return 0;
    stack[sp][0] = far;
    stack[sp][1] = L->n;
    sp++;
    stack[sp][0] = 0;
    stack[sp][1] = far;
    sp++;
    while (sp > 0) {
        int s, e, kmax = -1;
        double ax, ay, bx, by, nx, ny, len, dmax = 0.0;
        sp--;
        s = stack[sp][0];
        e = stack[sp][1];
        ax = lx(L, s);
        ay = ly(L, s);
        bx = lx(L, e);
        by = ly(L, e);
        nx = ay - by;
        ny = bx - ax;
        len = sqrt(nx * nx + ny * ny);
        for (k = s + 1; k < e; k++) {
            double dist = len > 0.0 ? fabs((lx(L, k) - ax) * nx + (ly(L, k) - ay) * ny) / len
                                    : sqrt(sq(lx(L, k) - ax) + sq(ly(L, k) - ay));
            if (dist > dmax) {
                dmax = dist;
                kmax = k;
            }
        }
        if (kmax >= 0 && dmax > eps) {
            if (sp + 2 > (int)(sizeof(stack) / sizeof(stack[0])))
                return 0;
            stack[sp][0] = kmax;
            stack[sp][1] = e;
            sp++;
            stack[sp][0] = s;
            stack[sp][1] = kmax;
            sp++;
        } else {
            if (m >= MAX_POLY)
                return 0;
            idx[m++] = s;
        }
    }
    return m;
}

/* TLS line through loop vertices k0..k1 (cyclic, k1 >= k0), in frame
 * pixels, refitted twice without the vertices farther than a few pixels
 * (a blob touching the side, the start of a rounding). */
static int fit_side_line(double line[3], const loopv_t *L, int k0, int k1)
{
    double d = L->d, tol = 1e30;
    int pass, k;
    for (pass = 0; pass < 3; pass++) {
        double su = 0, sv = 0, suu = 0, suv = 0, svv = 0, cu, cv, ss = 0;
        int n = 0;
        rectcal_line_fit_t fit;
        for (k = k0; k <= k1; k++) {
            double u = d * lx(L, k) - 0.5, v = d * ly(L, k) - 0.5;
            if (pass > 0 && fabs(rectcal_geom_line_dist(line, u, v)) > tol)
                continue;
            su += u;
            sv += v;
            n++;
        }
        if (n < 3)
            return 0;
        cu = su / n;
        cv = sv / n;
        for (k = k0; k <= k1; k++) {
            double u = d * lx(L, k) - 0.5, v = d * ly(L, k) - 0.5;
            if (pass > 0 && fabs(rectcal_geom_line_dist(line, u, v)) > tol)
                continue;
            suu += (u - cu) * (u - cu);
            suv += (u - cu) * (v - cv);
            svv += (v - cv) * (v - cv);
        }
        if (rectcal_geom_fit_moments(&fit, n, cu, cv, suu, suv, svv) != RECTCAL_OK)
            return 0;
        line[0] = fit.line[0];
        line[1] = fit.line[1];
        line[2] = fit.line[2];
        ss = fit.ss_res;
        /* the staircase of the crack boundary alone is +-d/2 */
        tol = 2.5 * sqrt(ss / n) + 1.0 * d;
    }
    return 1;
}

/* Signed area (twice) of the polygon v[0..3], frame pixels. */
static double quad_area2(double v[4][2])
{
    double a = 0.0;
    int k;
    for (k = 0; k < 4; k++) {
        int k1 = (k + 1) & 3;
        a += v[k][0] * v[k1][1] - v[k1][0] * v[k][1];
    }
    return a;
}

typedef struct {
    int first, last; /* loop vertex indices (last may exceed n: cyclic) */
    double len;      /* chord length, working px */
    double ang;      /* chord direction, radians */
} group_t;

static double angle_diff(double a, double b)
{
    double d = fmod(fabs(a - b), 2.0 * PI);
    return d > PI ? 2.0 * PI - d : d;
}

/* The chord of run p: its length (working px) and direction from its first to its last loop
 * vertex. */
static void run_chord(group_t *p, const loopv_t *L)
{
    double dx = lx(L, p->last) - lx(L, p->first), dy = ly(L, p->last) - ly(L, p->first);
    p->len = sqrt(dx * dx + dy * dy);
    p->ang = atan2(dy, dx);
}

/*
 * Step 1 of loop_to_quad: the simplified loop idx[0..m-1] read as runs of edges that turn by
 * less than RUN_TURN (20 degrees), into grp, and the simplified loop's perimeter (working px)
 * into *perim. A run that the loop's start fell inside is joined into one. The number of
 * runs, or -1 when there are more than MAX_GROUPS (not a quad).
 */
static int edge_runs(group_t grp[MAX_GROUPS], double *perim, const loopv_t *L, const int *idx,
                     int m)
{
    int k, ng = 0;
    *perim = 0.0;
    for (k = 0; k < m; k++) {
        int a = idx[k], b = k + 1 < m ? idx[k + 1] : idx[0] + L->n;
        double dx = lx(L, b) - lx(L, a), dy = ly(L, b) - ly(L, a);
        double len = sqrt(dx * dx + dy * dy), ang = atan2(dy, dx);
        *perim += len;
        if (ng > 0 && angle_diff(ang, grp[ng - 1].ang) < RUN_TURN) {
            grp[ng - 1].last = b;
            run_chord(&grp[ng - 1], L);
            continue;
        }
        if (ng >= MAX_GROUPS)
            return -1;
        grp[ng].first = a;
        grp[ng].last = b;
        grp[ng].len = len;
        grp[ng].ang = ang;
        ng++;
    }
    if (ng > 1 && angle_diff(grp[0].ang, grp[ng - 1].ang) < RUN_TURN) {
        /* the loop's start fell inside a side: join its two halves */
        grp[ng - 1].last = grp[0].last + L->n;
        run_chord(&grp[ng - 1], L);
        memmove(grp, grp + 1, (size_t)(ng - 1) * sizeof(grp[0]));
        ng--;
    }
    return ng;
}

/*
 * Step 2, for a loop that touches the border of the ww x wh working image: whether its runs
 * grp[0..ng-1] look like part of a quad cut by the border: a convex outline (no turn from
 * one run to the next against the loop's way by more than 0.35 rad) with two or more runs
 * longer than a tenth of the perimeter off the border.
 */
static int cut_quad_part(const group_t *grp, int ng, const loopv_t *L, int ww, int wh,
                         double perim)
{
    int long_off = 0, convex = 1, g;
    for (g = 0; g < ng; g++) {
        double mx = 0.5 * (lx(L, grp[g].first) + lx(L, grp[g].last));
        double my = 0.5 * (ly(L, grp[g].first) + ly(L, grp[g].last));
        int on_border = (mx < 1.5 || my < 1.5 || mx > ww - 1.5 || my > wh - 1.5) &&
                        (fmod(fabs(grp[g].ang), PI / 2) < 0.05 ||
                         fmod(fabs(grp[g].ang), PI / 2) > PI / 2 - 0.05);
        double turn = grp[(g + 1) % ng].ang - grp[g].ang;
        while (turn > PI)
            turn -= 2.0 * PI;
        while (turn < -PI)
            turn += 2.0 * PI;
        if (turn < -0.35)
            convex = 0;
        if (!on_border && grp[g].len > 0.1 * perim)
            long_off++;
    }
    return convex && long_off >= 2;
}

/* Step 3a: neighbouring runs of side[0..ns-1] that point the same way (within RUN_TURN) joined
 * into one (a side split by a speck or a blob touching it, once the short runs between are
 * gone). The number of runs left. */
static int join_aligned_runs(group_t *side, int ns, const loopv_t *L)
{
    for (;;) {
        int merged = 0, g;
        for (g = 0; g < ns && ns > 1 && !merged; g++) {
            int h = (g + 1) % ns;
            group_t *keep;
            if (angle_diff(side[g].ang, side[h].ang) >= RUN_TURN)
                continue;
            if (h == 0) { /* the last run joins the first */
                side[0].first = side[g].first - L->n;
                keep = &side[0];
            } else {
                side[g].last = side[h].last;
                memmove(side + h, side + h + 1, (size_t)(ns - h - 1) * sizeof(side[0]));
                keep = &side[g];
            }
            ns--;
            run_chord(keep, L);
            merged = 1;
        }
        if (!merged)
            return ns;
    }
}

/*
 * Step 3: the quad's four sides from the runs grp[0..ng-1], into side[0..3]: runs shorter
 * than 5% of the perimeter (rounded corners, specks) dropped, the runs they split joined,
 * and of more than four the four longest, when the fifth is at most 0.35 of the fourth.
 * 1 when that leaves four sides, else 0.
 */
static int four_sides(group_t side[MAX_GROUPS], const group_t *grp, int ng, const loopv_t *L,
                      double perim)
{
    int ns = 0, g;
    for (g = 0; g < ng; g++)
        if (grp[g].len >= 0.05 * perim)
            side[ns++] = grp[g];
    ns = join_aligned_runs(side, ns, L);
    if (ns > 4) {
        /* keep the four longest when they clearly stand out */
        double l4, l5, lens[MAX_GROUPS];
        int keep[MAX_GROUPS], nk = 0;
        for (g = 0; g < ns; g++)
            lens[g] = -side[g].len;
        median(lens, ns); /* sorts ascending: lens[3] is minus the 4th longest */
        l4 = -lens[3];
        l5 = -lens[4];
        if (l5 > 0.35 * l4)
            return 0;
        for (g = 0; g < ns; g++)
            if (side[g].len >= l4 && nk < 4)
                keep[nk++] = g;
        for (g = 0; g < nk; g++)
            side[g] = side[keep[g]];
        ns = nk;
    }
    return ns == 4;
}

/*
 * Step 4: the coarse lines and vertices of q (ROI pixels) from its four sides: a line
 * through the middle 80% of each side's run, and their meets. 0 when a run is too short to
 * fit (under 6 loop vertices), two sides do not meet, or a vertex is more than a quarter of
 * the frame_w x frame_h ROI outside it (sides nearly parallel, or a shape that is not a
 * quad).
 */
static int coarse_vertices(cand_t *q, const group_t *side, const loopv_t *L, double frame_w,
                           double frame_h)
{
    int k;
    for (k = 0; k < 4; k++) {
        int a = side[k].first, b = side[k].last, span = b - a, trim = span / 10;
        if (span < 6 || !fit_side_line(q->line[k], L, a + trim, b - trim))
            return 0;
    }
    for (k = 0; k < 4; k++) {
        const double *l0 = q->line[(k + 3) & 3], *l1 = q->line[k];
        if (!rectcal_geom_meet(&q->v[k][0], &q->v[k][1], l0, l1))
            return 0;
        if (q->v[k][0] < -0.25 * frame_w || q->v[k][0] > 1.25 * frame_w ||
            q->v[k][1] < -0.25 * frame_h || q->v[k][1] > 1.25 * frame_h)
            return 0;
    }
    return 1;
}

/* Step 5: whether q's vertices make a quad worth checking: convex, clockwise on screen
 * (positive in v-down axes), sides longer than 4 px, corners between 15 and 165 degrees. */
static int plausible_corners(const cand_t *q)
{
    int k;
    for (k = 0; k < 4; k++) {
        const double *p0 = q->v[(k + 3) & 3], *p1 = q->v[k], *p2 = q->v[(k + 1) & 3];
        double ax = p0[0] - p1[0], ay = p0[1] - p1[1], bx = p2[0] - p1[0], by = p2[1] - p1[1];
        double cr = bx * ay - by * ax, la = sqrt(ax * ax + ay * ay), lb = sqrt(bx * bx + by * by);
        if (!(la > 4.0 && lb > 4.0) || cr <= 0.0 || fabs(cr) / (la * lb) < sin(15.0 * PI / 180.0))
            return 0;
    }
    return 1;
}

/* Step 6: q's boundary samples for the edge check (ROI pixels): SIDE_SAMPLES per side, each
 * the mean of 5 crack vertices, evenly spread over the middle 80% of the side's run. */
static void boundary_samples(cand_t *q, const group_t *side, const loopv_t *L)
{
    int k;
    for (k = 0; k < 4; k++) {
        int a = side[k].first, b = side[k].last, span = b - a, s, w = 2;
        q->nsamp[k] = 0;
        for (s = 0; s < SIDE_SAMPLES; s++) {
            int c = a + span / 10 + (int)((double)(span * 8 / 10) * (s + 0.5) / SIDE_SAMPLES);
            double su = 0.0, sv = 0.0;
            int o;
            for (o = -w; o <= w; o++) {
                su += L->d * lx(L, c + o) - 0.5;
                sv += L->d * ly(L, c + o) - 0.5;
            }
            q->samp[k][q->nsamp[k]][0] = su / (2 * w + 1);
            q->samp[k][q->nsamp[k]][1] = sv / (2 * w + 1);
            q->nsamp[k]++;
        }
    }
}

/*
 * Reads a loop as four sides. 1 when it is a quad (written to *q, minus
 * the edge check); 2 when it touches the border and looks like a part of
 * one (a rectangle cut by the border); 0 otherwise.
 */
static int loop_to_quad(cand_t *q, const loopv_t *L, const loop_info_t *li, int ww, int wh,
                        double frame_w, double frame_h)
{
    int idx[MAX_POLY], m, ng;
    group_t grp[MAX_GROUPS], side[MAX_GROUPS];
    double perim, area = 0.5 * (double)li->area2;
    /* Tolerance: the staircase plus a few percent of the size, so that a
     * side bent by distortion (a sagitta of 1-3% of its length) stays one
     * run while a quarter circle (29% of its chord) does not. */
    double eps = 1.5 + 0.02 * sqrt(area), loop_area;
    m = simplify(idx, L, eps);
    if (m < 3)
        return 0;
    ng = edge_runs(grp, &perim, L, idx, m);
    if (ng < 0)
        return 0;
    if (li->border_cracks > 0)
        return cut_quad_part(grp, ng, L, ww, wh, perim) ? 2 : 0;
    if (!four_sides(side, grp, ng, L, perim))
        return 0;
    memset(q, 0, sizeof(*q));
    if (!coarse_vertices(q, side, L, frame_w, frame_h) || !plausible_corners(q))
        return 0;
    q->area = 0.5 * quad_area2(q->v);
    /* the loop encloses about the quad: rounded corners take a little
     * away, a blob touching a side adds a little */
    loop_area = area * L->d * L->d;
    if (!(loop_area > 0.75 * q->area && loop_area < 1.25 * q->area))
        return 0;
    boundary_samples(q, side, L);
    return 1;
}

/* ---- sub-pixel measurement helpers ------------------------------------------ */

/* The measurement frame of side k: axis 0 (columns: t = u, cross = v)
 * when the side runs more along u, else axis 1; the unit inward normal
 * (right of the direction v[k] -> v[k+1], v down); the slope d cross/d t
 * of the coarse line. */
typedef struct {
    int axis;
    double n_in[2];
    double slope;
    double cosphi; /* |normal . cross axis|: along-column blur = sigma / cosphi */
    int sign_b;    /* expected sign of the fitted step along +cross */
} side_frame_t;

static void side_frame(side_frame_t *f, const cand_t *q, int k)
{
    const double *p = q->v[k], *r = q->v[(k + 1) & 3];
    double dx = r[0] - p[0], dy = r[1] - p[1], len = sqrt(dx * dx + dy * dy);
    double inward_cross;
    f->axis = fabs(dx) >= fabs(dy) ? 0 : 1;
    f->n_in[0] = -dy / len;
    f->n_in[1] = dx / len;
    f->slope = f->axis == 0 ? dy / dx : dx / dy;
    inward_cross = f->axis == 0 ? f->n_in[1] : f->n_in[0];
    f->cosphi = fabs(inward_cross);
    f->sign_b = (q->bright_inside ? 1 : -1) * (inward_cross > 0 ? 1 : -1);
}

static double to_t(const side_frame_t *f, double u, double v)
{
    return f->axis == 0 ? u : v;
}

static double to_c(const side_frame_t *f, double u, double v)
{
    return f->axis == 0 ? v : u;
}

/* One fit at column t around pred; 1 and *fit when it shows an edge of
 * the expected polarity and at least min_contrast. */
static int measure(rectcal_edgefit_t *fit, const rectcal_image_t *img, const side_frame_t *f,
                   int t, double pred, double slope, int half_len, double sigma0,
                   double min_contrast)
{
    rectcal_edgefit_query_t q;
    /* near the image border the patch shrinks to what is inside (an edge
     * a few pixels from the border is still measured) */
    int cross_len = f->axis == 0 ? img->height : img->width, room;
    room = (int)floor(pred - fabs(slope) + 0.5);
    if (cross_len - 1 - (int)floor(pred + fabs(slope) + 0.5) < room)
        room = cross_len - 1 - (int)floor(pred + fabs(slope) + 0.5);
    if (room < half_len)
        half_len = room;
    if (half_len < 3)
        return 0;
    q.axis = f->axis;
    q.t = t;
    q.half_width = 1;
    q.half_len = half_len;
    q.pred = pred;
    q.slope = slope;
    q.sigma0 = sigma0;
    if (rectcal_edgefit(fit, img, &q) != RECTCAL_OK)
        return 0;
    if ((fit->b > 0 ? 1 : -1) != f->sign_b || fabs(fit->b) < min_contrast)
        return 0;
    return 1;
}

/*
 * The edge check: at each boundary sample, a wide fit must find an edge
 * of the side's polarity within a few pixels of the boundary. A side
 * passes with 60% of its samples; the quad with all four (1). Sets q->blur
 * (median across-edge sigma) and q->contrast. 2 when a side fails because
 * its boundary runs within border_margin of the image border (a rectangle
 * cut, or so nearly cut that its edge cannot be measured), 0 otherwise.
 */
static int check_edges(cand_t *q, const rectcal_image_t *img, double min_contrast, int dec,
                       int border_margin, double *scratch)
{
    double *sig = scratch, *con = scratch + 4 * SIDE_SAMPLES;
    int k, s, nall = 0;
    for (k = 0; k < 4; k++) {
        side_frame_t f;
        int tried = 0, hits = 0, at_border = 0;
        side_frame(&f, q, k);
        for (s = 0; s < q->nsamp[k]; s++) {
            double u = q->samp[k][s][0], v = q->samp[k][s][1];
            double ts = to_t(&f, u, v), cs = to_c(&f, u, v);
            int t = (int)floor(ts + 0.5), h = 8;
            double pred = cs + f.slope * (t - ts);
            rectcal_edgefit_t fit;
            int ok, cross_len = f.axis == 0 ? img->height : img->width;
            tried++;
            if (cs < border_margin + 0.5 || cs > cross_len - 1.5 - border_margin)
                at_border++;
            ok = measure(&fit, img, &f, t, pred, f.slope, h, 1.0, min_contrast);
            if (ok && fit.sigma > h / 3.0) {
                /* a wide edge: look again with room for it */
                h = (int)ceil(4.0 * fit.sigma);
                h = h > RECTCAL_EDGEFIT_MAX_HALF_LEN ? RECTCAL_EDGEFIT_MAX_HALF_LEN : h;
                ok = measure(&fit, img, &f, t, pred, f.slope, h, fit.sigma, min_contrast);
            }
            if (ok && fabs(fit.e - pred) <= 3.0 + 1.5 * dec) {
                hits++;
                sig[nall] = fit.sigma * f.cosphi;
                con[nall] = fabs(fit.b);
                nall++;
            }
        }
        if (tried == 0 || hits < 0.6 * tried)
            return at_border >= 0.3 * tried ? 2 : 0;
    }
    q->blur = median(sig, nall);
    q->contrast = median(con, nall);
    return 1;
}

/* ---- choosing among candidates --------------------------------------------- */

static int inside_quad(const double v[4][2], double u, double w, double tol)
{
    int k;
    for (k = 0; k < 4; k++) {
        const double *a = v[k], *b = v[(k + 1) & 3];
        double ex = b[0] - a[0], ey = b[1] - a[1], len = sqrt(ex * ex + ey * ey);
        /* inside is on the right of each edge (clockwise on screen) */
        double side = ((u - a[0]) * ey - (w - a[1]) * ex) / len;
        if (side > tol)
            return 0;
    }
    return 1;
}

static int contains(const cand_t *outer, const cand_t *inner)
{
    int k;
    for (k = 0; k < 4; k++)
        if (!inside_quad(outer->v, inner->v[k][0], inner->v[k][1], 2.0))
            return 0;
    return outer->area > inner->area;
}

/* ---- tracking ---------------------------------------------------------------- */

typedef struct {
    const rectcal_image_t *img;
    const cand_t *q;
    int k;                /* side */
    side_frame_t f;
    int half_len;
    double sigma0;        /* along-column blur to start fits from */
    double b_ref;         /* |step| at the start point */
    double min_contrast;
    double margin;        /* distance kept from the adjacent sides, pixels */
    int step;             /* along-axis step between points */
    double t_end[2];      /* along-axis limits (the vertices' t) towards v[k], v[k+1] */
} track_t;

/* Can a patch centred at (t, c) be fitted without seeing the adjacent
 * sides? Their lines pass through v[k] and v[k+1]. */
static int clear_of_corners(const track_t *tr, double t, double c)
{
    const cand_t *q = tr->q;
    int side, j;
    double u = tr->f.axis == 0 ? t : c, v = tr->f.axis == 0 ? c : t;
    double ext_u = tr->f.axis == 0 ? 1.5 : tr->half_len + 0.5;
    double ext_v = tr->f.axis == 0 ? tr->half_len + 0.5 : 1.5;
    for (j = 0; j < 2; j++) {
        const double *l;
        double dist, ext;
        side = j == 0 ? (tr->k + 3) & 3 : (tr->k + 1) & 3;
        l = q->line[side];
        /* the quad is on the right of each side, i.e. where the inward
         * normal points; lines' normals have arbitrary sign, so orient by
         * the opposite vertex */
        dist = rectcal_geom_line_dist(l, u, v);
        {
            const double *opp = q->v[(side + 2) & 3];
            if (rectcal_geom_line_dist(l, opp[0], opp[1]) < 0.0)
                dist = -dist;
        }
        ext = fabs(l[0]) * ext_u + fabs(l[1]) * ext_v;
        if (dist - ext < tr->margin)
            return 0;
    }
    return 1;
}

/*
 * Walks from the start point in direction dir (+1 towards larger t) and
 * writes accepted points to out (in walking order, the start excluded);
 * returns their count.
 *
 * Each step predicts the crossing from a line through the last
 * TRACK_HISTORY points (a local prediction, so the points follow sides
 * bent by distortion), fits it there (lib/edgefit.h) and keeps it when it
 * is within a pixel or so of the prediction, with the side's polarity, a
 * step height within a factor of two of the start's and a similar blur.
 *
 * A rounded corner leaves the side's smooth curve inwards and keeps going;
 * a real paper edge also wobbles by a few tenths of a pixel, and comes
 * back. So: the reference is a quadratic through the last
 * ROUNDING_REF_POINTS points, or more to span ROUNDING_REF_SPAN_PX (it
 * follows the bend of even a strongly distorted side, which one over the
 * whole run would not, and is extrapolated a quarter of its span at
 * most, which keeps its noise near the points'), sigma the local
 * lines' residual over the first 16 points. A point inwards of it by
 * more than tau1 = max(ROUNDING_PX, 3 sigma) opens a suspicion, judged
 * from then on against the quadratic frozen at that moment: past
 * tau2 = max(ROUNDING_CONFIRM_PX, 6 sigma) within ROUNDING_SPAN_PX it is a
 * rounding, and the run is cut where the suspicion began, with the points
 * before it that lean inwards by more than 1.5 sigma; back within tau1 / 2
 * it was a wobble, still below tau2 after ROUNDING_SPAN_PX the slow bend
 * of distortion.
 * Roundings are only looked for in the last ROUNDING_ZONE of the side
 * (a paper edge cut by hand can have a kink anywhere; a rounding is at a
 * corner). When the run ends otherwise (at the corner, on misses) during a
 * suspicion that has gone past 2 tau1, it is cut the same way: a rounding
 * the corner stop came before.
 */
static int track_run(const track_t *tr, tpoint_t *out, int cap, const tpoint_t *start, int dir,
                     double start_slope)
{
    tpoint_t hist[TRACK_HISTORY];
    int nh = 1, n = 0, misses = 0, noise_n = 0, suspect = -1;
    double t = start->t, inward, noise = 0.05, noise_acc = 0.0, suspect_t = 0.0;
    double limit = dir > 0 ? tr->t_end[1] : tr->t_end[0];
    poly_t ref = {{0, 0, 0, 0}, 0.0, 1.0, 1};
    hist[0] = *start;
    inward = tr->f.axis == 0 ? tr->f.n_in[1] : tr->f.n_in[0];
    inward = inward > 0 ? 1.0 : -1.0;
    while (n < cap) {
        double pred, slope = start_slope, res_rms = 0.0, tol;
        rectcal_edgefit_t fit;
        poly_t lin;
        t += dir * tr->step;
        if ((dir > 0 && t >= limit) || (dir < 0 && t <= limit))
            break;
        if (nh >= 3 && fit_poly(&lin, hist, nh, 1)) {
            int i;
            pred = poly_eval(&lin, t);
            slope = poly_slope(&lin, t);
            for (i = 0; i < nh; i++)
                res_rms += sq(hist[i].c - poly_eval(&lin, hist[i].t));
            res_rms = sqrt(res_rms / (nh - 2));
        } else {
            const tpoint_t *last = &hist[nh - 1];
            pred = last->c + slope * (t - last->t);
        }
        if (!clear_of_corners(tr, t, pred))
            break;
        tol = nh >= 3 ? 1.0 + 4.0 * res_rms : 2.5;
        if (measure(&fit, tr->img, &tr->f, (int)t, pred, slope, tr->half_len, tr->sigma0,
                    tr->min_contrast) &&
            fabs(fit.e - pred) <= tol && fabs(fit.b) > 0.5 * tr->b_ref &&
            fabs(fit.b) < 2.0 * tr->b_ref && fit.sigma < 2.5 * tr->sigma0 + 0.5) {
            tpoint_t p;
            double tau1 = noise * 3.0 > ROUNDING_PX ? noise * 3.0 : ROUNDING_PX;
            double tau2 = noise * 6.0 > ROUNDING_CONFIRM_PX ? noise * 6.0 : ROUNDING_CONFIRM_PX;
            p.t = t;
            p.c = fit.e;
            p.sigma = fit.sigma * tr->f.cosphi;
            p.b = fabs(fit.b);
            if (n >= 10 && fabs(limit - t) < ROUNDING_ZONE * (tr->t_end[1] - tr->t_end[0])) {
                if (suspect < 0) {
                    poly_t qd;
                    int m = ROUNDING_REF_POINTS < n ? ROUNDING_REF_POINTS : n;
                    while (m < n && fabs(out[n - 1].t - out[n - m].t) < ROUNDING_REF_SPAN_PX)
                        m++;
                    if (fit_poly(&qd, out + n - m, m, 2) && (p.c - poly_eval(&qd, t)) * inward > tau1) {
                        suspect = n;
                        suspect_t = t;
                        ref = qd;
                    }
                } else {
                    double dev = (p.c - poly_eval(&ref, t)) * inward;
                    if (dev > tau2)
                        break; /* a rounding: cut below */
                    if (dev < 0.5 * tau1 || fabs(t - suspect_t) > ROUNDING_SPAN_PX)
                        suspect = -1; /* a wobble, or the slow bend of distortion */
                }
            }
            out[n++] = p;
            if (nh < TRACK_HISTORY) {
                hist[nh++] = p;
            } else {
                memmove(hist, hist + 1, (TRACK_HISTORY - 1) * sizeof(hist[0]));
                hist[TRACK_HISTORY - 1] = p;
            }
            if (n <= 16 && nh >= 4) {
                noise_acc += res_rms;
                noise = noise_acc / ++noise_n;
            }
            misses = 0;
        } else if (++misses >= MAX_MISSES) {
            break;
        }
    }
    if (suspect >= 0) {
        n = suspect;
        while (n > 0 && (out[n - 1].c - poly_eval(&ref, out[n - 1].t)) * inward > 1.5 * noise + 0.02)
            n--;
    }
    return n;
}

/* Tracks side k of q into det->side_pts[k]; returns the point count. */
static int track_side(rectcal_detector_t *det, const rectcal_image_t *img, const cand_t *q,
                      int k, const rectcal_detect_params_t *p, double blur)
{
    track_t tr;
    tpoint_t start = {0}; /* (set before use: track_run runs only when found) */
    double tp, tq, tmid, span;
    int i, n0, n1, n = 0, found = 0, dirq;
    rectcal_edgefit_t fit;

    memset(&tr, 0, sizeof(tr));
    tr.img = img;
    tr.q = q;
    tr.k = k;
    side_frame(&tr.f, q, k);
    tr.sigma0 = (blur > 0.3 ? blur : 1.0) / tr.f.cosphi;
    tr.half_len = (int)ceil(3.0 * tr.sigma0 + 2.0);
    if (tr.half_len < 4)
        tr.half_len = 4;
    if (tr.half_len > RECTCAL_EDGEFIT_MAX_HALF_LEN)
        tr.half_len = RECTCAL_EDGEFIT_MAX_HALF_LEN;
    tr.min_contrast = p->min_contrast;
    tr.margin = 2.0 * blur + 1.5;
    tp = to_t(&tr.f, q->v[k][0], q->v[k][1]);
    tq = to_t(&tr.f, q->v[(k + 1) & 3][0], q->v[(k + 1) & 3][1]);
    dirq = tq > tp ? 1 : -1;
    span = fabs(tq - tp);
    /* points_per_side is a maximum (callers size their copies by it): the
     * span holds at most floor(span / step) + 1 points */
    tr.step = (int)ceil(span / (p->points_per_side - 1));
    if (tr.step < 1)
        tr.step = 1;
    tr.t_end[0] = tp < tq ? tp : tq;
    tr.t_end[1] = tp < tq ? tq : tp;

    /* start near the middle, from the boundary sample nearest it */
    tmid = 0.5 * (tp + tq);
    for (i = 0; i < 9 && !found; i++) {
        int off = (i % 2 ? 1 : -1) * ((i + 1) / 2) * (tr.step > 2 ? tr.step : 3);
        int t = (int)floor(tmid + 0.5) + off, s, best = 0;
        double bd = 1e30, pred;
        for (s = 0; s < q->nsamp[k]; s++) {
            double dd = fabs(to_t(&tr.f, q->samp[k][s][0], q->samp[k][s][1]) - t);
            if (dd < bd) {
                bd = dd;
                best = s;
            }
        }
        pred = to_c(&tr.f, q->samp[k][best][0], q->samp[k][best][1]) +
               tr.f.slope * (t - to_t(&tr.f, q->samp[k][best][0], q->samp[k][best][1]));
        if (measure(&fit, img, &tr.f, t, pred, tr.f.slope, tr.half_len + 4, tr.sigma0,
                    p->min_contrast)) {
            start.t = t;
            start.c = fit.e;
            start.sigma = fit.sigma * tr.f.cosphi;
            start.b = fabs(fit.b);
            tr.b_ref = start.b;
            tr.sigma0 = fit.sigma;
            found = 1;
        }
    }
    if (!found)
        return 0;
    n0 = track_run(&tr, det->run[0], det->cap_pts, &start, -dirq, tr.f.slope);
    n1 = track_run(&tr, det->run[1], det->cap_pts, &start, dirq, tr.f.slope);
    /* in order from v[k] to v[k+1], at most points_per_side of them (and
     * what the buffers hold) */
    {
        int cap = p->points_per_side < det->cap_pts ? p->points_per_side : det->cap_pts;
        for (i = n0 - 1; i >= 0 && n < cap; i--)
            det->side_pts[k][n++] = det->run[0][i];
        if (n < cap)
            det->side_pts[k][n++] = start;
        for (i = 0; i < n1 && n < cap; i++)
            det->side_pts[k][n++] = det->run[1][i];
    }
    det->side_axis[k] = tr.f.axis;
    return n;
}

/*
 * Cleans a tracked side: points whose residual to the side's quadratic is
 * an outlier (over 4 robust sigmas and 0.3 px) go, twice. (An extra trim
 * of the ends against a quadratic was tried for rounded corners: on sharp
 * ones its reference's own error trims good points by the dozen; the
 * tracking's rounding test does the job.) Returns the new count.
 */
static int prune_side(tpoint_t *pt, int n, double *scratch)
{
    int pass, i, m;
    poly_t qd;
    for (pass = 0; pass < 2; pass++) {
        double mad, tol;
        if (n < 8 || !fit_poly(&qd, pt, n, 2))
            return n;
        for (i = 0; i < n; i++)
            scratch[i] = fabs(pt[i].c - poly_eval(&qd, pt[i].t));
        mad = median(scratch, n);
        tol = 4.0 * 1.4826 * mad;
        tol = tol > 0.3 ? tol : 0.3;
        for (i = 0, m = 0; i < n; i++)
            if (fabs(pt[i].c - poly_eval(&qd, pt[i].t)) <= tol)
                pt[m++] = pt[i];
        if (m == n)
            break;
        n = m;
    }
    return n;
}

/* Side k's points as frame points. */
static void side_uv(const rectcal_detector_t *det, int k, int i, double *u, double *v)
{
    const tpoint_t *p = &det->side_pts[k][i];
    *u = det->side_axis[k] == 0 ? p->t : p->c;
    *v = det->side_axis[k] == 0 ? p->c : p->t;
}

/*
 * Vertex between side a (ending there) and side b (starting there): the
 * meet of quadratics fitted to the points of each side nearest it (the
 * nearer half, at least 6 points), by Newton's method on
 * P_a(t_a) = P_b(t_b) started at the coarse vertex. Falls back to lines
 * when the points are few; returns 0 when no meet is found.
 */
static int refine_vertex(double out[2], const rectcal_detector_t *det, int a, int b,
                         const double coarse[2])
{
    poly_t pa, pb;
    int na = det->side_n[a], nb = det->side_n[b], ma, mb, it;
    double ta, tb;
    ma = na / 2 > 6 ? na / 2 : (na < 6 ? na : 6);
    mb = nb / 2 > 6 ? nb / 2 : (nb < 6 ? nb : 6);
    if (ma < 3 || mb < 3)
        return 0;
    if (!fit_poly(&pa, det->side_pts[a] + (na - ma), ma, ma >= 8 ? 2 : 1) ||
        !fit_poly(&pb, det->side_pts[b], mb, mb >= 8 ? 2 : 1))
        return 0;
    ta = det->side_axis[a] == 0 ? coarse[0] : coarse[1];
    tb = det->side_axis[b] == 0 ? coarse[0] : coarse[1];
    for (it = 0; it < 20; it++) {
        /* P(t) = (t, c(t)) for axis 0, (c(t), t) for axis 1 */
        double ca = poly_eval(&pa, ta), cb = poly_eval(&pb, tb);
        double sa = poly_slope(&pa, ta), sb = poly_slope(&pb, tb);
        double pax = det->side_axis[a] == 0 ? ta : ca, pay = det->side_axis[a] == 0 ? ca : ta;
        double pbx = det->side_axis[b] == 0 ? tb : cb, pby = det->side_axis[b] == 0 ? cb : tb;
        double dax = det->side_axis[a] == 0 ? 1.0 : sa, day = det->side_axis[a] == 0 ? sa : 1.0;
        double dbx = det->side_axis[b] == 0 ? 1.0 : sb, dby = det->side_axis[b] == 0 ? sb : 1.0;
        double fx = pax - pbx, fy = pay - pby;
        /* J = [da, -db]; solve J (dta, dtb) = -f */
        double det2 = dax * (-dby) - (-dbx) * day, dta, dtb;
        if (fabs(det2) < 1e-9)
            return 0;
        dta = (-fx * (-dby) - (-dbx) * (-fy)) / det2;
        dtb = (dax * (-fy) - day * (-fx)) / det2;
        ta += dta;
        tb += dtb;
        if (fabs(dta) + fabs(dtb) < 1e-10)
            break;
    }
    {
        double ca = poly_eval(&pa, ta);
        out[0] = det->side_axis[a] == 0 ? ta : ca;
        out[1] = det->side_axis[a] == 0 ? ca : ta;
    }
    if (!isfinite(out[0]) || !isfinite(out[1]) ||
        sq(out[0] - coarse[0]) + sq(out[1] - coarse[1]) > 100.0)
        return 0;
    return 1;
}

/* ---- the detector ------------------------------------------------------------ */

static void clear_result(rectcal_detection_t *out)
{
    memset(out, 0, sizeof(*out));
    out->status = RECTCAL_ERR_NOT_FOUND;
    out->detail = "";
}

static rectcal_status_t finish(rectcal_detection_t *out, rectcal_status_t s, const char *why)
{
    out->status = s;
    out->detail = why;
    return s;
}


/* Step 1 of measure_winner: each side of win tracked at full resolution (track_side) and
 * cleaned (prune_side) into det->side_pts and det->side_n. 1 when every side keeps the 8
 * points a vertex and the scores need, else 0. */
static int track_sides(rectcal_detector_t *det, const rectcal_image_t *roi, const cand_t *win,
                       const rectcal_detect_params_t *params)
{
    int k;
    for (k = 0; k < 4; k++) {
        det->side_n[k] = track_side(det, roi, win, k, params, win->blur);
        det->side_n[k] = prune_side(det->side_pts[k], det->side_n[k], det->sortbuf);
    }
    for (k = 0; k < 4; k++)
        if (det->side_n[k] < 8)
            return 0;
    return 1;
}

/* Step 2: the vertices v (ROI pixels, win's order) from the tracked points (refine_vertex).
 * 1 when every pair of adjacent sides meets; else 0, and the vertices that did not are
 * win's coarse ones. */
static int point_vertices(double v[4][2], const rectcal_detector_t *det, const cand_t *win)
{
    int k, okv = 1;
    for (k = 0; k < 4; k++)
        if (!refine_vertex(v[k], det, (k + 3) & 3, k, win->v[k])) {
            okv = 0;
            v[k][0] = win->v[k][0];
            v[k][1] = win->v[k][1];
        }
    return okv;
}

/* Step 3: which of win's vertices is labelled A: AB is the longer pair of sides in the
 * image, and A the end of it nearer the top-left (smaller u + v; the higher on a tie). */
static int label_shift(double v[4][2])
{
    double p0 = sqrt(sq(v[1][0] - v[0][0]) + sq(v[1][1] - v[0][1])) +
                sqrt(sq(v[3][0] - v[2][0]) + sq(v[3][1] - v[2][1]));
    double p1 = sqrt(sq(v[2][0] - v[1][0]) + sq(v[2][1] - v[1][1])) +
                sqrt(sq(v[0][0] - v[3][0]) + sq(v[0][1] - v[3][1]));
    int a0 = p0 >= p1 ? 0 : 1, a1 = a0 + 2;
    double s0 = v[a0][0] + v[a0][1], s1 = v[a1][0] + v[a1][1];
    return (s0 < s1 || (s0 == s1 && v[a0][1] <= v[a1][1])) ? a0 : a1;
}

/*
 * Step 4: labelled side k (win's side src) written to out: its start vertex and points in
 * frame pixels (the ROI's origin (rx, ry) added), and its scores: coverage (the span of the
 * points over the side's length, at most 1), the rms across the side about a quadratic,
 * the sagitta (the farthest point from the chord), and the median contrast and blur.
 * Returns the sum of the squared residuals about the quadratic (px^2), for the frame's
 * straightness.
 */
static double write_side(rectcal_detector_t *det, rectcal_detection_t *out, int k, int src,
                         double v[4][2], const cand_t *win, int rx, int ry)
{
    int n = det->side_n[src], j;
    rectcal_detect_side_t *sd = &out->side[k];
    poly_t qd;
    double *tmp = det->sortbuf, chord[3], sag = 0.0, rms = 0.0, cosphi;
    const double *pa = v[src], *pb = v[(src + 1) & 3];
    double len = sqrt(sq(pb[0] - pa[0]) + sq(pb[1] - pa[1]));
    double u0, v0, u1, v1;
    side_frame_t f;
    side_frame(&f, win, src);
    cosphi = f.cosphi;
    out->quad[k][0] = v[src][0] + rx;
    out->quad[k][1] = v[src][1] + ry;
    for (j = 0; j < n; j++) {
        double u, w;
        side_uv(det, src, j, &u, &w);
        det->pts[k][2 * j] = u + rx;
        det->pts[k][2 * j + 1] = w + ry;
    }
    out->view.pts[k] = det->pts[k];
    out->view.n[k] = n;
    sd->n = n;
    side_uv(det, src, 0, &u0, &v0);
    side_uv(det, src, n - 1, &u1, &v1);
    sd->coverage = len > 0.0 ? sqrt(sq(u1 - u0) + sq(v1 - v0)) / len : 0.0;
    if (sd->coverage > 1.0)
        sd->coverage = 1.0;
    if (fit_poly(&qd, det->side_pts[src], n, 2))
        for (j = 0; j < n; j++)
            rms += sq((det->side_pts[src][j].c - poly_eval(&qd, det->side_pts[src][j].t)) *
                      cosphi);
    sd->rms_px = sqrt(rms / n);
    rectcal_geom_line_through(chord, pa[0], pa[1], pb[0], pb[1]);
    for (j = 0; j < n; j++) {
        double dd = fabs(rectcal_geom_line_dist(chord, det->pts[k][2 * j] - rx,
                                                det->pts[k][2 * j + 1] - ry));
        sag = dd > sag ? dd : sag;
    }
    sd->sagitta_px = sag;
    for (j = 0; j < n; j++)
        tmp[j] = det->side_pts[src][j].b;
    sd->contrast = median(tmp, n);
    for (j = 0; j < n; j++)
        tmp[j] = det->side_pts[src][j].sigma;
    sd->blur_px = median(tmp, n);
    return rms;
}

/*
 * Step 5: the frame's scores in out->score: contrast and blur, the medians over every point
 * of the four sides; coverage, the worst side's (worst_cov); straightness, the rms about
 * the sides' quadratics over all all_n points (sum_sq, px^2); and the total, their product
 * as weights in 0..1 (contrast against 4 min_contrast, blur against 1.2 px, straightness
 * against 0.25 px).
 */
static void frame_scores(rectcal_detector_t *det, rectcal_detection_t *out, double worst_cov,
                         double sum_sq, int all_n, double min_contrast)
{
    double *tmp = det->sortbuf;
    int m = 0, j, k;
    double c, b, r;
    for (k = 0; k < 4; k++)
        for (j = 0; j < det->side_n[k]; j++)
            tmp[m++] = det->side_pts[k][j].b;
    out->score.contrast = median(tmp, m);
    m = 0;
    for (k = 0; k < 4; k++)
        for (j = 0; j < det->side_n[k]; j++)
            tmp[m++] = det->side_pts[k][j].sigma;
    out->score.blur_px = median(tmp, m);
    out->score.coverage = worst_cov;
    out->score.straightness_px = sqrt(sum_sq / (all_n > 0 ? all_n : 1));
    c = out->score.contrast / (4.0 * min_contrast);
    b = out->score.blur_px > 0.0 ? 1.2 / out->score.blur_px : 1.0;
    r = out->score.straightness_px / 0.25;
    out->score.total = worst_cov * (c < 1.0 ? c : 1.0) * (b < 1.0 ? b : 1.0) / (1.0 + r * r);
}

/* A measured detection refused: the quad and scores stay in out, but no points. */
static rectcal_status_t refuse(rectcal_detection_t *out, rectcal_status_t s, const char *why)
{
    int i;
    for (i = 0; i < 4; i++)
        out->view.n[i] = 0;
    return finish(out, s, why);
}

/* Step 6: the last checks on the measured detection: no vertex within the border margin of
 * the rw x rh ROI, edges no wider than max_blur_px, every side covered to min_coverage. */
static rectcal_status_t final_checks(rectcal_detection_t *out, int rw, int rh, int rx, int ry,
                                     const rectcal_detect_params_t *params)
{
    int k;
    for (k = 0; k < 4; k++) {
        double u = out->quad[k][0] - rx, w = out->quad[k][1] - ry;
        double m = params->border_margin_px;
        if (u < m - 0.5 || w < m - 0.5 || u > rw - 0.5 - m || w > rh - 0.5 - m)
            return refuse(out, RECTCAL_ERR_CUT_BY_BORDER,
                          "a vertex lies within border_margin_px of the image border");
    }
    if (out->score.blur_px > params->max_blur_px)
        return refuse(out, RECTCAL_ERR_BLURRED, "the edges are wider than max_blur_px");
    if (out->score.coverage < params->min_coverage)
        return refuse(out, RECTCAL_ERR_NOT_FOUND,
                      "the points cover too little of a side (occluded or ragged edge)");
    return finish(out, RECTCAL_OK, "found");
}

/*
 * The winner measured: each side tracked (track_side) and cleaned
 * (prune_side), the vertices from the points (refine_vertex), the labels
 * (AB the longer image pair, A nearer the top-left), the points and the
 * scores written to out (frame coordinates: the ROI's origin added), and
 * the last checks: a vertex within the border margin, too much blur, too
 * little coverage. Returns the status.
 */
static rectcal_status_t measure_winner(rectcal_detector_t *det, rectcal_detection_t *out,
                                       const cand_t *win, const rectcal_image_t *roi, int rx,
                                       int ry, const rectcal_detect_params_t *params)
{
    double v[4][2], worst_cov = 1.0, all_rms = 0.0;
    int k, shift, all_n = 0;
    if (!track_sides(det, roi, win, params))
        return finish(out, RECTCAL_ERR_NOT_FOUND,
                      "a side of the chosen quad could not be followed");
    if (!point_vertices(v, det, win))
        return finish(out, RECTCAL_ERR_NOT_FOUND, "the sides' points do not meet at the corners");
    shift = label_shift(v);
    for (k = 0; k < 4; k++) {
        int src = (shift + k) & 3;
        all_rms += write_side(det, out, k, src, v, win, rx, ry);
        all_n += det->side_n[src];
        worst_cov = out->side[k].coverage < worst_cov ? out->side[k].coverage : worst_cov;
    }
    frame_scores(det, out, worst_cov, all_rms, all_n, params->min_contrast);
    return final_checks(out, roi->width, roi->height, rx, ry, params);
}



/*
 * Traces every loop of the class image once and keeps the quads among the
 * outer ones of the minimum area (det->cand, the largest MAX_CAND) and the
 * area of the largest region that reaches the border like part of a quad
 * (det->cut_area).
 */
static void find_quads(rectcal_detector_t *det, int ww, int wh, int d, int rw, int rh,
                       const rectcal_detect_params_t *params)
{
    int x, y, i;
    double min_area, area_scale;
    det->ncand = 0;
    det->cut_area = 0.0;
    det->aspect_rejected = 0;
    area_scale = (double)d * d;
    min_area = params->min_area_frac * (double)rw * rh;
    if (min_area < 64.0)
        min_area = 64.0;
    for (y = 0; y < wh; y++) {
        const uint8_t *row = cls_row(det, ww, y), *above = row - (ww + 2);
        for (x = 0; x < ww; x++) {
            int c;
            /* A loop starts only where a pixel's class differs from the one
             * above it: skip eight equal pairs at a time. */
            while (x + 8 <= ww) {
                uint64_t a, b;
                memcpy(&a, row + x, 8);
                memcpy(&b, above + x, 8);
                if (((a ^ b) & 0x0303030303030303ull) != 0)
                    break;
                x += 8;
            }
            if (x >= ww)
                break;
            c = row[x] & CLS_MASK;
            loop_info_t li;
            loopv_t L;
            cand_t q;
            int kind;
            double a;
            if (c == CLS_UNKNOWN || (row[x] & CLS_TOP_DONE) ||
                (above[x] & CLS_MASK) == c)
                continue;
            trace_loop(det, &li, ww, wh, x, y, c);
            a = 0.5 * (double)li.area2 * area_scale;
            if (a < min_area || li.overflow)
                continue;
            if (params->polarity == RECTCAL_POLARITY_BRIGHT_ON_DARK && c != CLS_BRIGHT)
                continue;
            if (params->polarity == RECTCAL_POLARITY_DARK_ON_BRIGHT && c != CLS_DARK)
                continue;
            /* most of the boundary off the border must face the other
             * class: a region ending in "unknown" is a threshold artefact */
            if (li.cracks - li.border_cracks <= 0 ||
                li.edge_cracks < 0.75 * (double)(li.cracks - li.border_cracks))
                continue;
            L.v = det->loop;
            L.n = li.n;
            L.d = d;
            kind = loop_to_quad(&q, &L, &li, ww, wh, rw, rh);
            if (kind == 2) {
                det->cut_area = a > det->cut_area ? a : det->cut_area;
            } else if (kind == 1) {
                q.bright_inside = c == CLS_BRIGHT;
                {
                    double la = 0.5 * (sqrt(sq(q.v[1][0] - q.v[0][0]) + sq(q.v[1][1] - q.v[0][1])) +
                                       sqrt(sq(q.v[3][0] - q.v[2][0]) + sq(q.v[3][1] - q.v[2][1])));
                    double lb = 0.5 * (sqrt(sq(q.v[2][0] - q.v[1][0]) + sq(q.v[2][1] - q.v[1][1])) +
                                       sqrt(sq(q.v[0][0] - q.v[3][0]) + sq(q.v[0][1] - q.v[3][1])));
                    double asp = la > lb ? la / lb : lb / la;
                    if (asp < params->min_aspect || asp > params->max_aspect) {
                        det->aspect_rejected++;
                        continue;
                    }
                }
                if (det->ncand < MAX_CAND) {
                    det->cand[det->ncand++] = q;
                } else {
                    /* keep the largest */
                    int smallest = 0;
                    for (i = 1; i < MAX_CAND; i++)
                        if (det->cand[i].area < det->cand[smallest].area)
                            smallest = i;
                    if (det->cand[smallest].area < q.area)
                        det->cand[smallest] = q;
                }
            }
        }
    }

}

/*
 * The choice among the candidates that passed the edge check. Nesting:
 * for each outermost candidate, the innermost candidate inside it that
 * covers at least nest_area_ratio of it stands for it (the inner edge of a
 * printed frame, a screen in its bezel); smaller ones inside are content.
 * Then the largest nest wins, by its outer extent (a frame's inner edge
 * must not lose to a smaller separate sheet because it is smaller than
 * its frame), and *multiple says whether another nest comes within
 * multiple_area_ratio of it. Returns the winner's index, or -1.
 */
static int choose(rectcal_detector_t *det, const rectcal_detect_params_t *params, int *multiple)
{
    int i, best = -1, second = -1, nalive = 0;
    double area_best = 0.0, area_second = 0.0;
    for (i = 0; i < det->ncand; i++)
        det->cand[i].alive = 0;
    for (i = 0; i < det->ncand; i++) {
        const cand_t *o = &det->cand[i];
        int j, top = 1, inner = i;
        if (!o->valid)
            continue;
        for (j = 0; j < det->ncand && top; j++)
            if (j != i && det->cand[j].valid && contains(&det->cand[j], o))
                top = 0;
        if (!top)
            continue;
        for (j = 0; j < det->ncand; j++) {
            const cand_t *c = &det->cand[j];
            if (j != i && c->valid && contains(o, c) &&
                c->area >= params->nest_area_ratio * o->area && c->area < det->cand[inner].area)
                inner = j;
        }
        det->cand[inner].alive = 2; /* stands for its nest */
        det->cand[inner].nest_area = o->area;
    }
    for (i = 0; i < det->ncand; i++) {
        double a = det->cand[i].nest_area;
        if (det->cand[i].alive != 2)
            continue;
        nalive++;
        if (a > area_best) {
            second = best;
            area_second = area_best;
            best = i;
            area_best = a;
        } else if (a > area_second) {
            second = i;
            area_second = a;
        }
    }
    *multiple = best >= 0 && nalive > 1 && second >= 0 &&
                area_second >= params->multiple_area_ratio * area_best;
    return best;
}



rectcal_status_t rectcal_detect(rectcal_detector_t *det, rectcal_detection_t *out,
                                const rectcal_image_t *image,
                                const rectcal_detect_params_t *params)
{
    rectcal_image_t roi, work;
    int rx, ry, rw, rh, d, ww, wh, k, i, best, multiple = 0, nvalid = 0;
    cand_t *win;

    if (!out)
        return RECTCAL_ERR_ARGUMENT;
    clear_result(out);
    if (!det || det->magic != DETECT_MAGIC || !image || !params || !image->data ||
        image->width < 1 || image->height < 1 || image->step < 1 ||
        image->stride < (ptrdiff_t)(image->width - 1) * image->step + 1 || !params_ok(params))
        return finish(out, RECTCAL_ERR_ARGUMENT, "null pointer, bad image view or parameter");
    if (image->width > det->max_w || image->height > det->max_h)
        return finish(out, RECTCAL_ERR_CAPACITY, "image larger than the detector was sized for");
    rx = params->roi_x;
    ry = params->roi_y;
    rw = params->roi_w > 0 && params->roi_h > 0 ? params->roi_w : image->width;
    rh = params->roi_w > 0 && params->roi_h > 0 ? params->roi_h : image->height;
    if (params->roi_w == 0 || params->roi_h == 0)
        rx = ry = 0;
    if (rx < 0 || ry < 0 || rw < 1 || rh < 1 || rx > image->width - rw ||
        ry > image->height - rh)
        return finish(out, RECTCAL_ERR_ARGUMENT, "region of interest outside the image");
    roi = *image;
    roi.data = image->data + (ptrdiff_t)ry * image->stride + (ptrdiff_t)rx * image->step;
    roi.width = rw;
    roi.height = rh;

    d = params->decimate;
    if (d == 0) {
        int side = rw > rh ? rw : rh;
        d = (side + RECTCAL_DETECT_WORK_MAX_SIDE - 1) / RECTCAL_DETECT_WORK_MAX_SIDE;
        d = d < 1 ? 1 : d;
    }
    ww = rw / d;
    wh = rh / d;
    out->decimation = d;
    if (ww > det->cap_w || wh > det->cap_h)
        return finish(out, RECTCAL_ERR_CAPACITY,
                      "working image larger than the detector was sized for; decimate more");
    if (ww < 16 || wh < 16)
        return finish(out, RECTCAL_ERR_NOT_FOUND, "image (or ROI) too small to search");
    if (d == 1) {
        work = roi;
    } else {
        decimate(det->dec, ww, wh, &roi, d);
        work.width = ww;
        work.height = wh;
        work.stride = ww;
        work.step = 1;
        work.data = det->dec;
    }
    classify(det, &work, (int)ceil(params->min_contrast));

    find_quads(det, ww, wh, d, rw, rh, params);

    /* the edge check, at full resolution */
    for (i = 0; i < det->ncand; i++) {
        cand_t *q = &det->cand[i];
        int r = check_edges(q, &roi, params->min_contrast, d, params->border_margin_px,
                            det->sortbuf);
        q->valid = r == 1;
        q->alive = q->valid;
        if (r == 2 && q->area > det->cut_area)
            det->cut_area = q->area;
        nvalid += q->valid;
    }
    out->n_candidates = nvalid;
    if (nvalid == 0) {
        if (det->cut_area > 0.0)
            return finish(out, RECTCAL_ERR_CUT_BY_BORDER,
                          "the only quad-like region reaches (or nearly reaches) the image border");
        if (det->ncand == 0 && det->aspect_rejected > 0)
            return finish(out, RECTCAL_ERR_NOT_FOUND,
                          "quad-shaped regions of the minimum area were found, but their side "
                          "ratio is outside [min_aspect, max_aspect]: widen the aspect range");
        return finish(out, RECTCAL_ERR_NOT_FOUND,
                      det->ncand ? "no quad-shaped region has edges that hold up"
                                 : "no quad-shaped region of the minimum area");
    }

    best = choose(det, params, &multiple);
    if (best < 0)
        return finish(out, RECTCAL_ERR_NOT_FOUND, "no candidate survived the nesting rule");
    win = &det->cand[best];
    for (k = 0; k < 4; k++) {
        out->quad[k][0] = win->v[k][0] + rx;
        out->quad[k][1] = win->v[k][1] + ry;
    }
    out->bright_inside = win->bright_inside;
    if (multiple)
        return finish(out, RECTCAL_ERR_MULTIPLE, "two or more separate rectangles of similar size");
    if (win->blur > params->max_blur_px) {
        out->score.blur_px = win->blur;
        out->score.contrast = win->contrast;
        return finish(out, RECTCAL_ERR_BLURRED, "the edges are wider than max_blur_px");
    }

    return measure_winner(det, out, win, &roi, rx, ry, params);
}
