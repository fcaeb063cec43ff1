/*
 * fuzz_image.c: the image file readers (tools/common/image.c): PNG through
 * libpng, JPEG through libjpeg, PGM/PPM (P2, P3, P5, P6) of our own, and
 * the in-memory JPEG decoder the daemon's MJPEG frames go through.
 *
 * Input: one byte choosing the row stride padding for the JPEG decoder
 * (0..255 bytes), then the file's bytes.
 * What must hold:
 *   - image_decode returns a status of the list; on IMAGE_OK the image is
 *     gray, within IMAGE_MAX_SIDE and IMAGE_MAX_PIXELS, and every pixel of
 *     it is readable (AddressSanitizer watches the allocation); on an error
 *     the image is zeroed and the message names the source;
 *   - image_jpeg_size agrees with image_jpeg_decode_gray, which decodes
 *     into a buffer of exactly (height - 1) * stride + width bytes, and
 *     refuses a buffer one byte short with IMAGE_ERR_TOO_LARGE.
 */
#include "fuzz.h"
#include "image.h"

static volatile unsigned fuzz_sink;

static void check_decode(const uint8_t *bytes, size_t len)
{
    image_t img;
    char err[512];
    image_status_t st;
    unsigned sum = 0;
    int x, y;

    err[0] = '\0';
    st = image_decode(&img, bytes, len, "input", err, sizeof(err));
    FUZZ_CHECK((unsigned)st < IMAGE_STATUS_COUNT);
    if (st != IMAGE_OK) {
        FUZZ_CHECK(img.data == NULL && img.width == 0 && img.height == 0);
        FUZZ_CHECK(strncmp(err, "input", 5) == 0);
        return;
    }
    FUZZ_CHECK(img.channels == 1 && img.data != NULL);
    FUZZ_CHECK(img.width > 0 && img.height > 0 && img.width <= IMAGE_MAX_SIDE &&
               img.height <= IMAGE_MAX_SIDE);
    FUZZ_CHECK((long)img.width * img.height <= IMAGE_MAX_PIXELS);
    FUZZ_CHECK(img.stride >= (size_t)img.width);
    for (y = 0; y < img.height; y++)
        for (x = 0; x < img.width; x++)
            sum += img.data[(size_t)y * img.stride + (size_t)x];
    fuzz_sink = sum;
    image_free(&img);
}

static void check_jpeg(const uint8_t *bytes, size_t len, unsigned pad)
{
    int w = 0, h = 0, w2 = 0, h2 = 0;
    char err[512];
    image_status_t st;
    size_t stride, need;
    uint8_t *dst;

    st = image_jpeg_size(&w, &h, bytes, len, err, sizeof(err));
    FUZZ_CHECK((unsigned)st < IMAGE_STATUS_COUNT);
    if (st != IMAGE_OK)
        return;
    FUZZ_CHECK(w > 0 && h > 0);
    if ((double)w * h > 16e6) /* only malloc to learn past this */
        return;
    stride = (size_t)w + pad;
    need = (size_t)(h - 1) * stride + (size_t)w;
    dst = malloc(need);
    if (!dst)
        return;
    st = image_jpeg_decode_gray(dst, need - 1, stride, &w2, &h2, bytes, len, err, sizeof(err));
    FUZZ_CHECK(st == IMAGE_ERR_TOO_LARGE);
    st = image_jpeg_decode_gray(dst, need, stride, &w2, &h2, bytes, len, err, sizeof(err));
    FUZZ_CHECK((unsigned)st < IMAGE_STATUS_COUNT);
    if (st == IMAGE_OK) {
        unsigned sum = 0;
        int x, y;
        FUZZ_CHECK(w2 == w && h2 == h);
        for (y = 0; y < h; y++)
            for (x = 0; x < w; x++)
                sum += dst[(size_t)y * stride + (size_t)x];
        fuzz_sink = sum;
    }
    free(dst);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_cursor_t c = fuzz_cursor(data, size);
    unsigned pad = fuzz_u8(&c);
    size_t n;
    uint8_t *bytes = fuzz_rest(&c, &n, 0);
    if (!bytes)
        return 0;
    check_decode(bytes, n);
    check_jpeg(bytes, n, pad);
    free(bytes);
    return 0;
}
