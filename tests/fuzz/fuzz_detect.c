/*
 * fuzz_detect.c: the rectangle detector (lib/detect*.c) on arbitrary
 * images of arbitrary sizes, row strides and pixel steps, with arbitrary
 * parameters. Built once the detector is in lib/ (the Makefile looks for
 * lib/detect*.c).
 *
 * Input, in order:
 *   u16  width, height: 0..1023 (0 and 1 included: bad or tiny images)
 *   u8   layout: pixel step 1..4 (bits 0-1), row padding 0..63 (bits 2-7)
 *   u8   engine: 0 sized exactly for the image; 1 larger; 2 one pixel too
 *        narrow (RECTCAL_ERR_CAPACITY expected); 3 one row too short;
 *        bits 2-7: alignment offset of its memory
 *   u8   params: bit 0 polarity from the next byte (0..3, 3 out of range),
 *        bit 1 ROI from four i16, bit 2 points_per_side from an i16, bit 3
 *        thresholds (min_area_frac, aspect range, contrast, blur) as raw
 *        doubles, bit 4 border margin from an i8, bit 5 min_coverage,
 *        nest_area_ratio and multiple_area_ratio as raw doubles, bit 6
 *        decimation from the next byte (0..7: 5..7 out of range)
 *   then the pixels, row by row (step and padding bytes included), tiled
 *   when the input is shorter than the image: a raw gray frame of the
 *   size given is read as that frame.
 * What must hold: the status is one of the list and equals out.status; on
 * RECTCAL_OK the quad is finite and near the image, each side has 2 to
 * points_per_side finite points, and the scores are finite, coverage and
 * total within [0, 1]. AddressSanitizer checks that no pixel is read
 * outside the rows the view describes (the buffer is exactly
 * (height - 1) * stride + (width - 1) * step + 1 bytes).
 */
#include <math.h>

#include "fuzz.h"
#include "rectcal.h"

static int finite_pts(const double *p, int n)
{
    int i;
    for (i = 0; i < 2 * n; i++)
        if (!isfinite(p[i]))
            return 0;
    return 1;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_cursor_t c = fuzz_cursor(data, size);
    int width = (int)(fuzz_u16(&c) % 1024), height = (int)(fuzz_u16(&c) % 1024);
    unsigned layout = fuzz_u8(&c), eng = fuzz_u8(&c), pf = fuzz_u8(&c);
    int step = 1 + (int)(layout & 3), pad = (int)(layout >> 2), max_w, max_h, s;
    ptrdiff_t stride = (ptrdiff_t)width * step + pad;
    rectcal_detect_params_t p = rectcal_detect_params_default();
    rectcal_detection_t out;
    rectcal_detector_t *det;
    rectcal_image_t img;
    rectcal_status_t st;
    size_t bytes, msize, off = eng >> 2, i, n;
    uint8_t *pix, *rest, *mem;

    if (pf & 1)
        p.polarity = (rectcal_polarity_t)(fuzz_u8(&c) & 3);
    if (pf & 2) {
        p.roi_x = fuzz_i16(&c);
        p.roi_y = fuzz_i16(&c);
        p.roi_w = fuzz_i16(&c);
        p.roi_h = fuzz_i16(&c);
    }
    if (pf & 4)
        p.points_per_side = fuzz_i16(&c);
    if (pf & 8) {
        p.min_area_frac = fuzz_f64(&c);
        p.min_aspect = fuzz_f64(&c);
        p.max_aspect = fuzz_f64(&c);
        p.min_contrast = fuzz_f64(&c);
        p.max_blur_px = fuzz_f64(&c);
    }
    if (pf & 16)
        p.border_margin_px = (int8_t)fuzz_u8(&c);
    if (pf & 32) {
        p.min_coverage = fuzz_f64(&c);
        p.nest_area_ratio = fuzz_f64(&c);
        p.multiple_area_ratio = fuzz_f64(&c);
    }
    if (pf & 64)
        p.decimate = (int)(fuzz_u8(&c) & 7);

    /* The pixels: exactly as many bytes as the view spans. */
    bytes = width > 0 && height > 0
                ? (size_t)(height - 1) * (size_t)stride + (size_t)(width - 1) * (size_t)step + 1
                : 1;
    pix = malloc(bytes);
    rest = fuzz_rest(&c, &n, 0);
    if (!pix || !rest) {
        free(pix);
        free(rest);
        return 0;
    }
    for (i = 0; i < bytes; i++)
        pix[i] = n ? rest[i % n] : (uint8_t)(i * 7);
    free(rest);
    img.width = width;
    img.height = height;
    img.stride = stride;
    img.step = step;
    img.data = pix;

    max_w = width > 0 ? width : 1;
    max_h = height > 0 ? height : 1;
    switch (eng & 3) {
    case 1: max_w += 17; max_h += 5; break;
    case 2: max_w = max_w > 1 ? max_w - 1 : 1; break;
    case 3: max_h = max_h > 1 ? max_h - 1 : 1; break;
    }
    msize = rectcal_detector_size(max_w, max_h);
    FUZZ_CHECK(msize > 0);
    mem = malloc(msize + off);
    if (!mem) {
        free(pix);
        return 0;
    }
    det = rectcal_detector_init(mem + off, msize, max_w, max_h);
    FUZZ_CHECK(det != NULL);
    FUZZ_CHECK(rectcal_detector_init(mem + off, msize - 1, max_w, max_h) == NULL ||
               !"init takes less than its size query");
    det = rectcal_detector_init(mem + off, msize, max_w, max_h);
    FUZZ_CHECK(det != NULL);

    memset(&out, 0xA5, sizeof(out));
    st = rectcal_detect(det, &out, &img, &p);
    FUZZ_CHECK((unsigned)st < RECTCAL_STATUS_COUNT);
    FUZZ_CHECK(out.status == st);
    if ((width > max_w || height > max_h) && width > 0 && height > 0)
        FUZZ_CHECK(st == RECTCAL_ERR_CAPACITY || st == RECTCAL_ERR_ARGUMENT);
    if (st == RECTCAL_OK) {
        int pps = p.points_per_side;
        FUZZ_CHECK(finite_pts(&out.quad[0][0], 4));
        for (s = 0; s < 4; s++) {
            FUZZ_CHECK(out.quad[s][0] >= -1.0 && out.quad[s][0] <= width &&
                       out.quad[s][1] >= -1.0 && out.quad[s][1] <= height);
            FUZZ_CHECK(out.view.n[s] >= 2 && out.view.n[s] <= pps &&
                       out.view.n[s] <= RECTCAL_DETECT_MAX_POINTS_PER_SIDE);
            FUZZ_CHECK(finite_pts(out.view.pts[s], out.view.n[s]));
        }
        FUZZ_CHECK(isfinite(out.score.contrast) && isfinite(out.score.straightness_px) &&
                   isfinite(out.score.blur_px));
        FUZZ_CHECK(out.score.coverage >= 0 && out.score.coverage <= 1);
        FUZZ_CHECK(out.score.total >= 0 && out.score.total <= 1);
    }
    free(mem);
    free(pix);
    return 0;
}
