/*
 * undistort.c: remap a distorted gray frame to the ideal image
 * (undistort.h).
 */
#include "undistort.h"

#include <math.h>
#include <string.h>

/* Bilinear read at (x, y), pixel centres at integers. A point within half a
 * pixel of the frame (the outer edge of the border pixels) reads the
 * border; farther out returns -1. */
static int sample(const image_t *in, double x, double y)
{
    int x0, y0, x1, y1;
    double fx, fy, a, b, c, d, v;
    if (!(x >= -0.5 && x <= in->width - 0.5 && y >= -0.5 && y <= in->height - 0.5))
        return -1;
    if (x < 0.0)
        x = 0.0;
    if (y < 0.0)
        y = 0.0;
    if (x > in->width - 1)
        x = in->width - 1;
    if (y > in->height - 1)
        y = in->height - 1;
    x0 = (int)x;
    y0 = (int)y;
    x1 = x0 + 1 < in->width ? x0 + 1 : x0;
    y1 = y0 + 1 < in->height ? y0 + 1 : y0;
    fx = x - x0;
    fy = y - y0;
    a = in->data[(size_t)y0 * in->stride + (size_t)x0];
    b = in->data[(size_t)y0 * in->stride + (size_t)x1];
    c = in->data[(size_t)y1 * in->stride + (size_t)x0];
    d = in->data[(size_t)y1 * in->stride + (size_t)x1];
    v = (a * (1.0 - fx) + b * fx) * (1.0 - fy) + (c * (1.0 - fx) + d * fx) * fy;
    return (int)(v + 0.5);
}

image_status_t undistort_gray(image_t *out, long *outside, const image_t *in,
                              const rectcal_camera_t *cam, const rectcal_distortion_t *dist,
                              uint8_t fill)
{
    image_status_t st;
    long n_out = 0;
    int x, y;
    if (outside)
        *outside = 0;
    if (!out || !in || !in->data || in->channels != 1 || !cam || !(cam->fx > 0.0) ||
        !(cam->fy > 0.0))
        return IMAGE_ERR_ARGUMENT;
    st = image_alloc(out, in->width, in->height, 1);
    if (st != IMAGE_OK)
        return st;
    for (y = 0; y < in->height; y++) {
        uint8_t *row = out->data + (size_t)y * out->stride;
        for (x = 0; x < in->width; x++) {
            double ud, vd;
            int v = -1;
            if (rectcal_distort(&ud, &vd, cam, dist, x, y, RECTCAL_INVERSE_NEWTON) == RECTCAL_OK)
                v = sample(in, ud, vd);
            if (v < 0) {
                row[x] = fill;
                n_out++;
            } else {
                row[x] = (uint8_t)v;
            }
        }
    }
    if (outside)
        *outside = n_out;
    return IMAGE_OK;
}
