/*
 * convert.c: a captured frame as a gray image view (cap_frame_gray), and
 * the pixel-format table's lookups. Every backend (V4L2, libcamera,
 * replay) hands its frames here, so this is where a frame's geometry is
 * checked against the bytes that actually arrived.
 *
 * GREY, YUYV and NV12 are not copied: the view points into the capture
 * buffer, with pixel step 2 over the Y bytes of YUYV (Y0 U Y1 V) and step 1
 * over GREY and the Y plane of NV12, and the driver's bytesperline as the
 * row stride. MJPEG is decoded to gray with libjpeg(-turbo), through the
 * shared decoder of tools/common/image.c, into the caller's scratch. A
 * corrupt or truncated JPEG is an error, never a crash: libjpeg's errors
 * and the warnings by which it reports premature end of data or corrupt
 * entropy data (after which it would carry on with a gray fill) end the
 * decode, and the frame is refused with -EBADMSG. A calibration is better
 * served by a dropped frame than by half an image.
 */
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "capture.h"
#include "image.h"

/* Larger frames are refused as bad geometry; keeps size arithmetic far
 * from overflow on 32-bit machines too (32767^2 * 2 < 2^31). */
#define CAP_MAX_SIDE 32767

#define CAP_FORMAT_NAME_(e, fourcc, bpp) fourcc,
static const char *const format_names[CAP_FMT_COUNT] = {CAP_FORMAT_LIST(CAP_FORMAT_NAME_)};
#undef CAP_FORMAT_NAME_
#define CAP_FORMAT_BPP_(e, fourcc, bpp) bpp,
static const int format_bpp[CAP_FMT_COUNT] = {CAP_FORMAT_LIST(CAP_FORMAT_BPP_)};
#undef CAP_FORMAT_BPP_

const char *cap_format_name(cap_format_t f)
{
    return (unsigned)f < CAP_FMT_COUNT ? format_names[f] : "unknown";
}

int cap_format_from_name(const char *name)
{
    int i;
    if (!name)
        return -1;
    for (i = 0; i < CAP_FMT_COUNT; i++)
        if (strcmp(name, format_names[i]) == 0)
            return i;
    return -1;
}

int cap_format_bpp(cap_format_t f)
{
    return (unsigned)f < CAP_FMT_COUNT ? format_bpp[f] : 0;
}

uint32_t cap_format_fourcc(cap_format_t f)
{
    const char *s = cap_format_name(f);
    if ((unsigned)f >= CAP_FMT_COUNT)
        return 0;
    return (uint32_t)(uint8_t)s[0] | (uint32_t)(uint8_t)s[1] << 8 |
           (uint32_t)(uint8_t)s[2] << 16 | (uint32_t)(uint8_t)s[3] << 24;
}

/* ---- MJPEG ---------------------------------------------------------------- */

/* Decoded by the one JPEG decoder the tool and the daemon share
 * (tools/common/image.c), straight into the caller's scratch. */
static int mjpeg_gray(rectcal_image_t *image, const cap_frame_t *frame, uint8_t *scratch,
                      size_t scratch_size)
{
    size_t need = (size_t)frame->width * (size_t)frame->height;
    int w = 0, h = 0;
    image_status_t st;

    if (!scratch || scratch_size < need)
        return -ENOSPC;
    /* Not even a start-of-image marker: no need to wake libjpeg. */
    if (frame->bytes < 4 || frame->data[0] != 0xFF || frame->data[1] != 0xD8)
        return -EBADMSG;
    /* dst_size = need: a JPEG larger than the frame claims is refused
     * before any pixel is written (IMAGE_ERR_TOO_LARGE). */
    st = image_jpeg_decode_gray(scratch, need, (size_t)frame->width, &w, &h, frame->data,
                                frame->bytes, NULL, 0);
    if (st != IMAGE_OK || w != frame->width || h != frame->height)
        return -EBADMSG;
    image->width = w;
    image->height = h;
    image->stride = w;
    image->step = 1;
    image->data = scratch;
    return 0;
}

/* ---- the view --------------------------------------------------------------- */

int cap_frame_gray(rectcal_image_t *image, const cap_frame_t *frame, uint8_t *scratch,
                   size_t scratch_size)
{
    int bpp;
    size_t row, need;

    if (!image || !frame)
        return -EINVAL;
    if ((unsigned)frame->format >= CAP_FMT_COUNT)
        return -ENOTSUP;
    if (frame->error)
        return -EIO;
    if (frame->width <= 0 || frame->height <= 0 || frame->width > CAP_MAX_SIDE ||
        frame->height > CAP_MAX_SIDE || !frame->data)
        return -EINVAL;
    if (frame->format == CAP_FMT_MJPEG)
        return mjpeg_gray(image, frame, scratch, scratch_size);

    /* Uncompressed: the luma plane must fit in what arrived.
     *   row  = width * bpp            bytes of one row's pixels
     *   need = (height - 1) * bytesperline + row
     * (the last row need not be padded out to bytesperline). */
    bpp = format_bpp[frame->format];
    row = (size_t)frame->width * (size_t)bpp;
    if (frame->bytesperline < row || frame->bytesperline > (size_t)PTRDIFF_MAX / CAP_MAX_SIDE)
        return -EINVAL;
    need = (size_t)(frame->height - 1) * frame->bytesperline + row;
    if (frame->bytes < need)
        return -EINVAL;
    image->width = frame->width;
    image->height = frame->height;
    image->stride = (ptrdiff_t)frame->bytesperline;
    image->step = bpp; /* YUYV: Y0 U Y1 V, so Y of pixel x is at 2x */
    image->data = frame->data;
    return 0;
}

int cap_fail(char *err, size_t size, int rc, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, size, fmt, ap);
    va_end(ap);
    return rc;
}
