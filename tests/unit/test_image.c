/*
 * test_image.c: image files. Every format round-trips (PNG and PGM
 * exactly, JPEG within its quantisation error), colour becomes BT.601
 * luma, 16-bit and low-bit samples are rescaled with rounding, JPEG
 * decodes from memory into a caller's buffer (also MJPEG without Huffman
 * tables), and damaged input gives the named error: unreadable,
 * unsupported, truncated, corrupt, too large; never a crash.
 */
#include "testutil.h"

#include <png.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "image.h"

#define TMPDIR_TEMPLATE "/tmp/rectcal-test-image-XXXXXX"

static char tmpdir[64];

static int setup(void **state)
{
    (void)state;
    strcpy(tmpdir, TMPDIR_TEMPLATE);
    return mkdtemp(tmpdir) ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    return tu_remove_tree(tmpdir);
}

static void tmp_path(char *out, size_t n, const char *name)
{
    snprintf(out, n, "%s/%s", tmpdir, name);
}

/* A test picture: a diagonal gradient with a bright disc, so every row
 * differs and JPEG has edges to quantise. */
static image_t test_picture(int w, int h, int channels)
{
    image_t img;
    int x, y, c;
    assert_int_equal(image_alloc(&img, w, h, channels), IMAGE_OK);
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++)
            for (c = 0; c < channels; c++) {
                int v = (x * 3 + y * 2 + c * 70) % 200 + 20;
                if ((x - w / 2) * (x - w / 2) + (y - h / 2) * (y - h / 2) < (h / 4) * (h / 4))
                    v = 235 - 40 * c;
                img.data[(size_t)y * img.stride + (size_t)x * channels + c] = (uint8_t)v;
            }
    return img;
}

static uint8_t ref_luma(int r, int g, int b)
{
    return (uint8_t)((299 * r + 587 * g + 114 * b + 500) / 1000);
}

static uint8_t *encode_or_fail(size_t *len, image_format_t fmt, const image_t *img, int q)
{
    uint8_t *bytes = NULL;
    char err[256];
    image_status_t st = image_encode(&bytes, len, fmt, img, q, err, sizeof(err));
    if (st != IMAGE_OK)
        fail_msg("encode: %s", err);
    return bytes;
}

static void expect_status(image_status_t got, image_status_t expected, const char *err,
                          const char *what)
{
    if (got != expected)
        fail_msg("%s: got %s (%s), expected %s", what, image_status_name(got), err,
                 image_status_name(expected));
}

/* ---- round trips --------------------------------------------------------- */

static void png_gray_round_trip_is_exact(void **state)
{
    image_t a = test_picture(97, 61, 1), b;
    char path[256], err[256];
    (void)state;
    tmp_path(path, sizeof(path), "gray.png");
    assert_int_equal(image_write(path, IMAGE_FORMAT_PNG, &a, 0, err, sizeof(err)), IMAGE_OK);
    expect_status(image_read(&b, path, err, sizeof(err)), IMAGE_OK, err, "read");
    assert_int_equal(b.width, 97);
    assert_int_equal(b.height, 61);
    assert_int_equal(b.channels, 1);
    assert_memory_equal(a.data, b.data, 97 * 61);
    image_free(&a);
    image_free(&b);
}

static void png_rgb_reads_as_bt601_luma(void **state)
{
    image_t a = test_picture(40, 30, 3), b;
    char path[256], err[256];
    int x, y;
    (void)state;
    /* Pure primaries in the first row: 76, 150, 29 by BT.601. */
    memcpy(a.data, "\xff\x00\x00\x00\xff\x00\x00\x00\xff\xff\xff\xff", 12);
    tmp_path(path, sizeof(path), "rgb.png");
    assert_int_equal(image_write(path, IMAGE_FORMAT_PNG, &a, 0, err, sizeof(err)), IMAGE_OK);
    expect_status(image_read(&b, path, err, sizeof(err)), IMAGE_OK, err, "read");
    assert_int_equal(b.data[0], 76);
    assert_int_equal(b.data[1], 150);
    assert_int_equal(b.data[2], 29);
    assert_int_equal(b.data[3], 255);
    for (y = 0; y < 30; y++)
        for (x = 0; x < 40; x++) {
            const uint8_t *p = a.data + y * a.stride + 3 * x;
            assert_int_equal(b.data[y * b.stride + x], ref_luma(p[0], p[1], p[2]));
        }
    image_free(&a);
    image_free(&b);
}

/* JPEG at quality 95 on this picture: the error is quantisation only.
 * Measured 0.35 mean / 6 max here (libjpeg-turbo 2.1, islow DCT); the
 * bounds leave room for another libjpeg: mean |error| <= 1.5 grey levels,
 * max <= 20 (at the disc's sharp rim). */
static void jpeg_gray_round_trip_within_quantisation(void **state)
{
    image_t a = test_picture(160, 120, 1), b;
    char path[256], err[256];
    double sum = 0;
    int maxd = 0, i;
    (void)state;
    tmp_path(path, sizeof(path), "gray.jpg");
    assert_int_equal(image_write(path, IMAGE_FORMAT_JPEG, &a, 95, err, sizeof(err)), IMAGE_OK);
    expect_status(image_read(&b, path, err, sizeof(err)), IMAGE_OK, err, "read");
    assert_int_equal(b.width, 160);
    assert_int_equal(b.height, 120);
    for (i = 0; i < 160 * 120; i++) {
        int d = abs((int)a.data[i] - (int)b.data[i]);
        sum += d;
        if (d > maxd)
            maxd = d;
    }
    print_message("jpeg q95 gray: mean |err| %.3f, max %d\n", sum / (160 * 120), maxd);
    assert_near(sum / (160 * 120), 0, 1.5, "mean |error|");
    assert_true(maxd <= 20);
    image_free(&a);
    image_free(&b);
}

/* A flat colour JPEG decodes to the luma of the colour: Y of YCbCr is
 * BT.601 luma (tolerance 2 grey levels for the colour-space rounding). */
static void jpeg_colour_reads_as_luma(void **state)
{
    image_t a, b;
    size_t len, i;
    uint8_t *bytes;
    char err[256];
    (void)state;
    assert_int_equal(image_alloc(&a, 32, 16, 3), IMAGE_OK);
    for (i = 0; i < 32 * 16; i++)
        memcpy(a.data + 3 * i, "\xc8\x50\x1e", 3); /* (200, 80, 30) */
    bytes = encode_or_fail(&len, IMAGE_FORMAT_JPEG, &a, 100);
    expect_status(image_decode(&b, bytes, len, "mem", err, sizeof(err)), IMAGE_OK, err, "decode");
    for (i = 0; i < 32 * 16; i++)
        assert_near(b.data[i], ref_luma(200, 80, 30), 2, "luma of (200, 80, 30)");
    free(bytes);
    image_free(&a);
    image_free(&b);
}

static void pnm_binary_round_trips_exact(void **state)
{
    image_t g = test_picture(33, 17, 1), c = test_picture(33, 17, 3), b;
    char path[256], err[256];
    int x, y;
    (void)state;
    tmp_path(path, sizeof(path), "gray.pgm");
    assert_int_equal(image_write(path, IMAGE_FORMAT_PNM, &g, 0, err, sizeof(err)), IMAGE_OK);
    expect_status(image_read(&b, path, err, sizeof(err)), IMAGE_OK, err, "read P5");
    assert_memory_equal(g.data, b.data, 33 * 17);
    image_free(&b);
    tmp_path(path, sizeof(path), "rgb.ppm");
    assert_int_equal(image_write(path, IMAGE_FORMAT_PNM, &c, 0, err, sizeof(err)), IMAGE_OK);
    expect_status(image_read(&b, path, err, sizeof(err)), IMAGE_OK, err, "read P6");
    for (y = 0; y < 17; y++)
        for (x = 0; x < 33; x++) {
            const uint8_t *p = c.data + y * c.stride + 3 * x;
            assert_int_equal(b.data[y * b.stride + x], ref_luma(p[0], p[1], p[2]));
        }
    image_free(&g);
    image_free(&c);
    image_free(&b);
}

static void pnm_ascii_with_comments_and_scaled_maxval(void **state)
{
    /* P2 maxval 15: v8 = (v * 255 + 7) / 15, so 0, 17, 255, 136. */
    const char p2[] = "P2\n# a comment\n2 2 # trailing\n15\n0 1\n15 8\n";
    /* P3 maxval 255: one pixel per primary plus white. */
    const char p3[] = "P3 4 1 255  255 0 0  0 255 0  0 0 255  255 255 255\n";
    image_t b;
    char err[256];
    (void)state;
    expect_status(image_decode(&b, (const uint8_t *)p2, strlen(p2), "p2", err, sizeof(err)),
                  IMAGE_OK, err, "P2");
    assert_int_equal(b.data[0], 0);
    assert_int_equal(b.data[1], 17);
    assert_int_equal(b.data[b.stride], 255);
    assert_int_equal(b.data[b.stride + 1], 136);
    image_free(&b);
    expect_status(image_decode(&b, (const uint8_t *)p3, strlen(p3), "p3", err, sizeof(err)),
                  IMAGE_OK, err, "P3");
    assert_int_equal(b.data[0], 76);
    assert_int_equal(b.data[1], 150);
    assert_int_equal(b.data[2], 29);
    assert_int_equal(b.data[3], 255);
    image_free(&b);
}

static void pnm_16bit_scales_down_with_rounding(void **state)
{
    /* P5 maxval 65535, big-endian: 0, 257 (= 1), 32896 (128), 65535. */
    const uint8_t p5[] = "P5\n4 1\n65535\n\x00\x00\x01\x01\x80\x80\xff\xff";
    /* P5 maxval 1000: 500 -> (500 * 255 + 500) / 1000 = 128 */
    const uint8_t p5b[] = "P5 1 1 1000\n\x01\xf4";
    image_t b;
    char err[256];
    (void)state;
    expect_status(image_decode(&b, p5, sizeof(p5) - 1, "p5", err, sizeof(err)), IMAGE_OK, err,
                  "P5/16");
    assert_int_equal(b.data[0], 0);
    assert_int_equal(b.data[1], 1);
    assert_int_equal(b.data[2], 128);
    assert_int_equal(b.data[3], 255);
    image_free(&b);
    expect_status(image_decode(&b, p5b, sizeof(p5b) - 1, "p5b", err, sizeof(err)), IMAGE_OK,
                  err, "P5/1000");
    assert_int_equal(b.data[0], 128);
    image_free(&b);
}

/* ---- PNG variants libpng can hold --------------------------------------- */

typedef struct {
    uint8_t *data;
    size_t len, cap;
} buf_t;

static void buf_write(png_structp png, png_bytep p, size_t n)
{
    buf_t *b = png_get_io_ptr(png);
    if (b->len + n > b->cap) {
        b->cap = 2 * (b->len + n);
        b->data = realloc(b->data, b->cap);
    }
    memcpy(b->data + b->len, p, n);
    b->len += n;
}

static void buf_flush(png_structp png)
{
    (void)png;
}

/* Writes a PNG with the given layout from rows of raw bytes. */
static buf_t make_png(int w, int h, int depth, int color, int interlace, const uint8_t *raw,
                      size_t rowbytes, const png_color *palette, int npal)
{
    buf_t b = {NULL, 0, 0};
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png_create_info_struct(png);
    int y, pass, passes;
    assert_int_equal(setjmp(png_jmpbuf(png)), 0);
    png_set_write_fn(png, &b, buf_write, buf_flush);
    png_set_IHDR(png, info, w, h, depth, color, interlace, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    if (palette)
        png_set_PLTE(png, info, palette, npal);
    png_write_info(png, info);
    passes = png_set_interlace_handling(png);
    for (pass = 0; pass < passes; pass++)
        for (y = 0; y < h; y++)
            png_write_row(png, raw + (size_t)y * rowbytes);
    png_write_end(png, NULL);
    png_destroy_write_struct(&png, &info);
    return b;
}

static void png_16bit_palette_alpha_and_interlace_decode(void **state)
{
    uint8_t raw16[2 * 4] = {0x00, 0x00, 0x01, 0x01, 0x80, 0x80, 0xff, 0xff};
    uint8_t rawpal[4] = {0, 1, 2, 1};
    uint8_t rawga[2 * 2 * 4];
    uint8_t rawbit[1] = {0xA0}; /* 1-bit gray: 1 0 1 0 */
    png_color pal[3] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}};
    image_t g;
    char err[256];
    buf_t b;
    int i;
    (void)state;

    b = make_png(4, 1, 16, PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE, raw16, 8, NULL, 0);
    expect_status(image_decode(&g, b.data, b.len, "16", err, sizeof(err)), IMAGE_OK, err, "16");
    assert_int_equal(g.data[0], 0);
    assert_int_equal(g.data[1], 1);
    assert_int_equal(g.data[2], 128);
    assert_int_equal(g.data[3], 255);
    image_free(&g);
    free(b.data);

    b = make_png(4, 1, 8, PNG_COLOR_TYPE_PALETTE, PNG_INTERLACE_NONE, rawpal, 4, pal, 3);
    expect_status(image_decode(&g, b.data, b.len, "pal", err, sizeof(err)), IMAGE_OK, err, "pal");
    assert_int_equal(g.data[0], 76);
    assert_int_equal(g.data[1], 150);
    assert_int_equal(g.data[2], 29);
    assert_int_equal(g.data[3], 150);
    image_free(&g);
    free(b.data);

    /* Gray + alpha, 4x2, Adam7: alpha dropped, gray kept. */
    for (i = 0; i < 8; i++) {
        rawga[2 * i] = (uint8_t)(30 * i);
        rawga[2 * i + 1] = (uint8_t)(i * 37);
    }
    b = make_png(4, 2, 8, PNG_COLOR_TYPE_GRAY_ALPHA, PNG_INTERLACE_ADAM7, rawga, 8, NULL, 0);
    expect_status(image_decode(&g, b.data, b.len, "ga", err, sizeof(err)), IMAGE_OK, err, "ga");
    for (i = 0; i < 8; i++)
        assert_int_equal(g.data[(i / 4) * g.stride + i % 4], 30 * i);
    image_free(&g);
    free(b.data);

    b = make_png(4, 1, 1, PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE, rawbit, 1, NULL, 0);
    expect_status(image_decode(&g, b.data, b.len, "1bit", err, sizeof(err)), IMAGE_OK, err,
                  "1bit");
    assert_int_equal(g.data[0], 255);
    assert_int_equal(g.data[1], 0);
    assert_int_equal(g.data[2], 255);
    assert_int_equal(g.data[3], 0);
    image_free(&g);
    free(b.data);
}

/* ---- JPEG in memory, caller buffer -------------------------------------- */

static void jpeg_decodes_into_caller_buffer_with_stride(void **state)
{
    image_t a = test_picture(64, 48, 1), ref;
    size_t len, stride = 80;
    uint8_t *bytes = encode_or_fail(&len, IMAGE_FORMAT_JPEG, &a, 90);
    uint8_t *dst = malloc(48 * stride);
    char err[256];
    int w = 0, h = 0, y;
    (void)state;
    memset(dst, 0xAB, 48 * stride);
    expect_status(image_jpeg_size(&w, &h, bytes, len, err, sizeof(err)), IMAGE_OK, err, "size");
    assert_int_equal(w, 64);
    assert_int_equal(h, 48);
    expect_status(image_jpeg_decode_gray(dst, 47 * stride + 64, stride, &w, &h, bytes, len, err,
                                         sizeof(err)),
                  IMAGE_OK, err, "decode");
    expect_status(image_decode(&ref, bytes, len, "ref", err, sizeof(err)), IMAGE_OK, err, "ref");
    for (y = 0; y < 48; y++) {
        assert_memory_equal(dst + y * stride, ref.data + y * ref.stride, 64);
        if (y < 47)
            assert_int_equal(dst[y * stride + 64], 0xAB); /* padding untouched */
    }
    /* One byte short: refused, nothing written. */
    memset(dst, 0xAB, 48 * stride);
    expect_status(image_jpeg_decode_gray(dst, 47 * stride + 63, stride, &w, &h, bytes, len, err,
                                         sizeof(err)),
                  IMAGE_ERR_TOO_LARGE, err, "small buffer");
    assert_int_equal(dst[0], 0xAB);
    expect_status(image_jpeg_decode_gray(dst, 48 * stride, 63, &w, &h, bytes, len, err,
                                         sizeof(err)),
                  IMAGE_ERR_TOO_LARGE, err, "stride below width");
    free(dst);
    free(bytes);
    image_free(&a);
    image_free(&ref);
}

/* Webcam MJPEG frames omit the DHT segment and rely on the standard
 * Huffman tables; libjpeg's encoder uses those tables by default, so the
 * frame without its DHT must decode to the same pixels. */
static void mjpeg_without_huffman_tables_decodes(void **state)
{
    image_t a = test_picture(64, 48, 3), ref, got;
    size_t len, i, o = 0;
    uint8_t *bytes = encode_or_fail(&len, IMAGE_FORMAT_JPEG, &a, 80), *stripped = malloc(len);
    char err[256];
    int removed = 0;
    (void)state;
    /* Copy marker segments, dropping FFC4 (DHT), up to SOS; then the rest. */
    i = 2;
    memcpy(stripped, bytes, 2);
    o = 2;
    while (i + 4 <= len && bytes[i] == 0xFF && bytes[i + 1] != 0xDA) {
        size_t seg = 2 + ((size_t)bytes[i + 2] << 8 | bytes[i + 3]);
        if (bytes[i + 1] == 0xC4)
            removed++;
        else {
            memcpy(stripped + o, bytes + i, seg);
            o += seg;
        }
        i += seg;
    }
    memcpy(stripped + o, bytes + i, len - i);
    o += len - i;
    assert_true(removed > 0);
    expect_status(image_decode(&ref, bytes, len, "ref", err, sizeof(err)), IMAGE_OK, err, "ref");
    expect_status(image_decode(&got, stripped, o, "nodht", err, sizeof(err)), IMAGE_OK, err,
                  "no DHT");
    assert_memory_equal(ref.data, got.data, 64 * 48);
    free(bytes);
    free(stripped);
    image_free(&a);
    image_free(&ref);
    image_free(&got);
}

/* ---- failures ------------------------------------------------------------ */

static void missing_file_is_unreadable(void **state)
{
    image_t g;
    char err[256];
    (void)state;
    expect_status(image_read(&g, "/nonexistent/x.png", err, sizeof(err)), IMAGE_ERR_UNREADABLE,
                  err, "missing");
    assert_non_null(strstr(err, "/nonexistent/x.png"));
    assert_null(g.data);
    expect_status(image_read(&g, tmpdir, err, sizeof(err)), IMAGE_ERR_UNREADABLE, err,
                  "directory");
    expect_status(image_read(&g, "/dev/zero", err, sizeof(err)), IMAGE_ERR_UNREADABLE, err,
                  "a device");
    assert_non_null(strstr(err, "not a regular file"));
}

static void unknown_formats_are_unsupported(void **state)
{
    static const char *samples[] = {"hello world", "P4\n8 1\n\x55", "P1\n1 1\n1\n",
                                    "P7\nWIDTH 1\n", "GIF89a....", "BM......"};
    image_t g;
    char err[256];
    size_t i;
    (void)state;
    for (i = 0; i < sizeof(samples) / sizeof(samples[0]); i++)
        expect_status(image_decode(&g, (const uint8_t *)samples[i], strlen(samples[i]), "s", err,
                                   sizeof(err)),
                      IMAGE_ERR_UNSUPPORTED, err, samples[i]);
}

static void truncated_files_are_named_truncated(void **state)
{
    image_t a = test_picture(64, 48, 1), g;
    static const image_format_t fmts[3] = {IMAGE_FORMAT_PNG, IMAGE_FORMAT_JPEG, IMAGE_FORMAT_PNM};
    static const char *names[3] = {"png", "jpeg", "pgm"};
    const char p2[] = "P2 3 2 255 1 2 3 4 5";
    char err[256];
    int f;
    (void)state;
    for (f = 0; f < 3; f++) {
        size_t len, cut;
        uint8_t *bytes = encode_or_fail(&len, fmts[f], &a, 90);
        /* Cut at several places: inside the header, half way, one byte short. */
        size_t cuts[4] = {4, 20, len / 2, len - 1};
        for (cut = 0; cut < 4; cut++) {
            image_status_t st = image_decode(&g, bytes, cuts[cut], names[f], err, sizeof(err));
            if (st != IMAGE_ERR_TRUNCATED)
                fail_msg("%s cut at %zu of %zu: got %s (%s)", names[f], cuts[cut], len,
                         image_status_name(st), err);
            assert_null(g.data);
        }
        free(bytes);
    }
    expect_status(image_decode(&g, (const uint8_t *)p2, strlen(p2), "p2", err, sizeof(err)),
                  IMAGE_ERR_TRUNCATED, err, "P2 short");
    expect_status(image_decode(&g, (const uint8_t *)"", 0, "empty", err, sizeof(err)),
                  IMAGE_ERR_TRUNCATED, err, "empty");
    image_free(&a);
}

static void damaged_files_are_named_corrupt(void **state)
{
    image_t a = test_picture(64, 48, 1), g;
    size_t len, i;
    uint8_t *png = encode_or_fail(&len, IMAGE_FORMAT_PNG, &a, 0), *jpg;
    char err[256];
    const char p2[] = "P2 2 1 255 12 300";
    const char p5bad[] = "P5 x 1 255 ";
    (void)state;
    /* A flipped byte in the middle of the IDAT: the chunk's CRC fails. */
    png[len / 2] ^= 0x55;
    expect_status(image_decode(&g, png, len, "png", err, sizeof(err)), IMAGE_ERR_CORRUPT, err,
                  "png bit flip");
    assert_null(g.data);
    free(png);

    jpg = encode_or_fail(&len, IMAGE_FORMAT_JPEG, &a, 90);
    /* Entropy-coded data of all one bits (FF 00 is a stuffed FF): no valid
     * Huffman code in the standard tables, libjpeg warns "bad Huffman code". */
    for (i = len / 3; i + 2 < len - 2; i += 2) {
        jpg[i] = 0xFF;
        jpg[i + 1] = 0x00;
    }
    expect_status(image_decode(&g, jpg, len, "jpeg", err, sizeof(err)), IMAGE_ERR_CORRUPT, err,
                  "jpeg bad data");
    free(jpg);

    jpg = encode_or_fail(&len, IMAGE_FORMAT_JPEG, &a, 90);
    /* SOF0 with 13-bit precision: libjpeg's error exit, caught. */
    for (i = 2; i + 4 < len; i++)
        if (jpg[i] == 0xFF && jpg[i + 1] == 0xC0) {
            jpg[i + 4] = 13;
            break;
        }
    expect_status(image_decode(&g, jpg, len, "jpeg", err, sizeof(err)), IMAGE_ERR_CORRUPT, err,
                  "jpeg bad precision");
    assert_non_null(strstr(err, "JPEG"));
    free(jpg);

    expect_status(image_decode(&g, (const uint8_t *)p2, strlen(p2), "p2", err, sizeof(err)),
                  IMAGE_ERR_CORRUPT, err, "P2 sample over maxval");
    expect_status(image_decode(&g, (const uint8_t *)p5bad, strlen(p5bad), "p5", err, sizeof(err)),
                  IMAGE_ERR_CORRUPT, err, "P5 bad width");
    image_free(&a);
}

/* CRC-32 (PNG's, ISO 3309) so the test can patch IHDR honestly. */
static uint32_t crc32_png(const uint8_t *p, size_t n)
{
    uint32_t c = 0xFFFFFFFFu;
    size_t i;
    int k;
    for (i = 0; i < n; i++) {
        c ^= p[i];
        for (k = 0; k < 8; k++)
            c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
    }
    return c ^ 0xFFFFFFFFu;
}

static void put_be32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24);
    p[1] = (uint8_t)(v >> 16);
    p[2] = (uint8_t)(v >> 8);
    p[3] = (uint8_t)v;
}

static void huge_dimensions_are_refused_before_allocating(void **state)
{
    image_t a = test_picture(16, 16, 1), g;
    const char pgm[] = "P5\n100000 100000\n255\n\x01\x02";
    const char pgm2[] = "P5 20000 20000 255 \x01"; /* 400 Mpx, under the side limit */
    const char p2big[] = "P2 10000 10000 255 1 2 3"; /* 1e8 samples promised in 6 bytes */
    size_t len, i;
    uint8_t *png = encode_or_fail(&len, IMAGE_FORMAT_PNG, &a, 0), *jpg;
    char err[256];
    int k;
    (void)state;
    expect_status(image_decode(&g, (const uint8_t *)pgm, sizeof(pgm) - 1, "pgm", err, sizeof(err)),
                  IMAGE_ERR_TOO_LARGE, err, "pgm 1e5 a side");
    expect_status(
        image_decode(&g, (const uint8_t *)pgm2, sizeof(pgm2) - 1, "pgm", err, sizeof(err)),
        IMAGE_ERR_TOO_LARGE, err, "pgm 400 Mpx");
    expect_status(
        image_decode(&g, (const uint8_t *)p2big, sizeof(p2big) - 1, "p2", err, sizeof(err)),
        IMAGE_ERR_TRUNCATED, err, "P2 promising 1e8 samples");
    assert_non_null(strstr(err, "cannot hold"));
    /* IHDR at byte 8: length, "IHDR", width, height, ..., CRC over type+data. */
    put_be32(png + 16, 60000);
    put_be32(png + 20, 60000);
    put_be32(png + 29, crc32_png(png + 12, 17));
    expect_status(image_decode(&g, png, len, "png", err, sizeof(err)), IMAGE_ERR_TOO_LARGE, err,
                  "png 60000^2");
    free(png);
    /* SOF0: FF C0, length, precision, height, width (big-endian). 20000^2
     * is 400 Mpx (our limit); 65535^2 is past libjpeg's own 65500. */
    for (k = 0; k < 2; k++) {
        jpg = encode_or_fail(&len, IMAGE_FORMAT_JPEG, &a, 90);
        for (i = 2; i + 8 < len; i++)
            if (jpg[i] == 0xFF && jpg[i + 1] == 0xC0) {
                jpg[i + 5] = jpg[i + 7] = k ? 0xFF : 0x4E;
                jpg[i + 6] = jpg[i + 8] = k ? 0xFF : 0x20;
                break;
            }
        expect_status(image_decode(&g, jpg, len, "jpeg", err, sizeof(err)), IMAGE_ERR_TOO_LARGE,
                      err, k ? "jpeg 65535^2" : "jpeg 20000^2");
        free(jpg);
    }
    expect_status(image_alloc(&g, 70000, 1, 1), IMAGE_ERR_TOO_LARGE, "", "alloc");
    expect_status(image_alloc(&g, 0, 1, 1), IMAGE_ERR_ARGUMENT, "", "alloc 0");
    expect_status(image_alloc(&g, 1, 1, 2), IMAGE_ERR_ARGUMENT, "", "alloc 2 channels");
    image_free(&a);
}

static void unwritable_path_fails_and_leaves_nothing(void **state)
{
    image_t a = test_picture(8, 8, 1);
    char path[256], err[256], cmd[300];
    (void)state;
    expect_status(image_write("/nonexistent/dir/x.png", IMAGE_FORMAT_PNG, &a, 0, err, sizeof(err)),
                  IMAGE_ERR_WRITE, err, "no dir");
    assert_non_null(strstr(err, "/nonexistent/dir/x.png"));
    expect_status(image_write(tmpdir, IMAGE_FORMAT_PNG, &a, 0, err, sizeof(err)),
                  IMAGE_ERR_WRITE, err, "onto a directory");
    snprintf(cmd, sizeof(cmd), "test -z \"$(ls -A '%s' | grep -e '^\\.' -e tmp)\"", tmpdir);
    assert_int_equal(system(cmd), 0);
    tmp_path(path, sizeof(path), "q.jpg");
    expect_status(image_write(path, IMAGE_FORMAT_JPEG, &a, 101, err, sizeof(err)),
                  IMAGE_ERR_ARGUMENT, err, "quality 101");
    image_free(&a);
}

static void format_from_name_and_status_names(void **state)
{
    image_format_t f;
    (void)state;
    assert_int_equal(image_format_from_name(&f, "a/b.PNG"), 0);
    assert_int_equal(f, IMAGE_FORMAT_PNG);
    assert_int_equal(image_format_from_name(&f, "x.jpeg"), 0);
    assert_int_equal(f, IMAGE_FORMAT_JPEG);
    assert_int_equal(image_format_from_name(&f, "x.pgm"), 0);
    assert_int_equal(f, IMAGE_FORMAT_PNM);
    assert_int_equal(image_format_from_name(&f, "x.tif"), -1);
    assert_int_equal(image_format_from_name(&f, "noext"), -1);
    assert_string_equal(image_status_name(IMAGE_ERR_TRUNCATED), "truncated_image");
    assert_string_equal(image_status_name((image_status_t)99), "unknown");
    assert_non_null(image_status_str(IMAGE_ERR_CORRUPT));
}

/* Random bytes behind each signature never crash a decoder (fixed seed). */
static void random_bytes_behind_signatures_never_crash(void **state)
{
    static const char *sigs[] = {"\x89PNG\r\n\x1a\n", "\xff\xd8\xff", "P5 8 8 255 ", "P2 3 3 9 "};
    uint32_t x = 12345u;
    uint8_t buf[600];
    image_t g;
    char err[256];
    int s, trial;
    size_t i;
    (void)state;
    for (s = 0; s < 4; s++)
        for (trial = 0; trial < 200; trial++) {
            size_t sl = strlen(sigs[s]), n = sl + (size_t)(trial * 3 % 580);
            memcpy(buf, sigs[s], sl);
            for (i = sl; i < n; i++) {
                x = x * 1664525u + 1013904223u;
                buf[i] = (uint8_t)(x >> 24);
            }
            if (image_decode(&g, buf, n, "rand", err, sizeof(err)) == IMAGE_OK)
                image_free(&g);
        }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(png_gray_round_trip_is_exact),
        cmocka_unit_test(png_rgb_reads_as_bt601_luma),
        cmocka_unit_test(jpeg_gray_round_trip_within_quantisation),
        cmocka_unit_test(jpeg_colour_reads_as_luma),
        cmocka_unit_test(pnm_binary_round_trips_exact),
        cmocka_unit_test(pnm_ascii_with_comments_and_scaled_maxval),
        cmocka_unit_test(pnm_16bit_scales_down_with_rounding),
        cmocka_unit_test(png_16bit_palette_alpha_and_interlace_decode),
        cmocka_unit_test(jpeg_decodes_into_caller_buffer_with_stride),
        cmocka_unit_test(mjpeg_without_huffman_tables_decodes),
        cmocka_unit_test(missing_file_is_unreadable),
        cmocka_unit_test(unknown_formats_are_unsupported),
        cmocka_unit_test(truncated_files_are_named_truncated),
        cmocka_unit_test(damaged_files_are_named_corrupt),
        cmocka_unit_test(huge_dimensions_are_refused_before_allocating),
        cmocka_unit_test(unwritable_path_fails_and_leaves_nothing),
        cmocka_unit_test(format_from_name_and_status_names),
        cmocka_unit_test(random_bytes_behind_signatures_never_crash),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
