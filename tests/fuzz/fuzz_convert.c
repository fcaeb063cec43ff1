/*
 * fuzz_convert.c: cap_frame_gray (daemon/convert.c), the frame conversion
 * every capture backend hands its frames to: GREY, YUYV and NV12 viewed in
 * place, MJPEG decoded into scratch.
 *
 * Input, in order:
 *   u8   format: 0..3 the cap_format_t list (GREY, YUYV, NV12, MJPG), else
 *        an out-of-range value
 *   u8   flags: bit 0 the driver's error flag; bit 1 no data pointer;
 *        bits 2-3 scratch: exact (width * height), one byte short, none,
 *        or twice; bit 4 bytesperline taken raw (u32) instead of
 *        width * bpp + pad
 *   i16  width, height (negative and zero included)
 *   u16  pad (bytes after each row's pixels) or u32 raw bytesperline
 *   then the frame's bytes (exactly as many as arrived: frame.bytes).
 * What must hold: the return is 0 or one of the documented codes
 * (-EINVAL, -EIO, -EBADMSG, -ENOSPC, -ENOTSUP); on 0 the view has the
 * frame's size and every pixel (x, y) it describes lies inside the frame
 * buffer (or the scratch for MJPEG): each is read, and AddressSanitizer
 * watches both allocations, which are exactly their sizes.
 */
#include <errno.h>

#include "capture.h"
#include "fuzz.h"

static volatile unsigned fuzz_sink;

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_cursor_t c = fuzz_cursor(data, size);
    unsigned fmt = fuzz_u8(&c), fl = fuzz_u8(&c);
    int width = fuzz_i16(&c), height = fuzz_i16(&c);
    cap_frame_t f;
    rectcal_image_t img;
    uint8_t *frame, *scratch = NULL;
    size_t n, scratch_size = 0, need;
    int rc, bpp, x, y;
    unsigned sum = 0;

    memset(&f, 0, sizeof(f));
    f.format = (cap_format_t)(int)fmt; /* 4..255: not one of ours */
    f.error = fl & 1;
    f.width = width;
    f.height = height;
    bpp = cap_format_bpp(f.format);
    if (fl & 16)
        f.bytesperline = fuzz_u32(&c);
    else
        f.bytesperline = (size_t)(width > 0 ? width : 0) * (size_t)bpp + fuzz_u16(&c) % 64;
    frame = fuzz_rest(&c, &n, 0);
    if (!frame)
        return 0;
    f.data = (fl & 2) ? NULL : frame;
    f.bytes = n;

    need = width > 0 && height > 0 ? (size_t)width * (size_t)height : 0;
    switch ((fl >> 2) & 3) {
    case 0: scratch_size = need; break;
    case 1: scratch_size = need ? need - 1 : 0; break;
    case 2: scratch_size = 0; break;
    case 3: scratch_size = 2 * need; break;
    }
    /* Frames this large would only test malloc. */
    if (scratch_size > (4u << 20)) {
        free(frame);
        return 0;
    }
    if (scratch_size)
        scratch = malloc(scratch_size);

    memset(&img, 0, sizeof(img));
    rc = cap_frame_gray(&img, &f, scratch, scratch ? scratch_size : 0);
    FUZZ_CHECK(rc == 0 || rc == -EINVAL || rc == -EIO || rc == -EBADMSG || rc == -ENOSPC ||
               rc == -ENOTSUP);
    if (rc == 0) {
        FUZZ_CHECK(f.format < CAP_FMT_COUNT && !f.error);
        FUZZ_CHECK(img.width == width && img.height == height);
        FUZZ_CHECK(img.step >= 1 && img.stride >= (ptrdiff_t)img.width * img.step);
        if (f.format == CAP_FMT_MJPEG)
            FUZZ_CHECK(img.data == scratch && img.step == 1);
        else
            FUZZ_CHECK(img.data == frame && img.step == bpp);
        for (y = 0; y < img.height; y++)
            for (x = 0; x < img.width; x++)
                sum += img.data[(ptrdiff_t)y * img.stride + (ptrdiff_t)x * img.step];
    }
    free(scratch);
    free(frame);
    fuzz_sink = sum; /* keeps the reads */
    return 0;
}
