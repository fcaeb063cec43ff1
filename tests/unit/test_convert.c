/*
 * test_convert.c: cap_frame_gray, the one place a captured frame becomes a
 * gray view. Raw formats are views into the buffer (no copy), with the
 * driver's row stride, odd widths and odd strides included; a buffer too
 * short for its geometry is refused; MJPEG decodes to the picture's luma
 * (with or without Huffman tables), and every truncation, a stray marker,
 * random damage, a JPEG of another size and a short scratch are refused
 * without a crash.
 */
#include "testutil.h"

#include <errno.h>
#include <string.h>

#include <linux/videodev2.h>

#include "../../daemon/capture.h"
#include "image.h"
#include "scene.h"

static cap_frame_t raw_frame(const uint8_t *data, size_t bytes, int w, int h, size_t bpl,
                             cap_format_t f)
{
    cap_frame_t fr;
    memset(&fr, 0, sizeof(fr));
    fr.data = data;
    fr.bytes = bytes;
    fr.width = w;
    fr.height = h;
    fr.bytesperline = bpl;
    fr.format = f;
    return fr;
}

static uint8_t ramp(int x, int y, int w, int h)
{
    return (uint8_t)(30 + (150 * x) / w + (70 * y) / h);
}

/* A gray image of the ramp, JPEG-encoded at quality q (1 channel) or as
 * RGB (3 channels, all equal: its luma is the ramp). */
static uint8_t *ramp_jpeg(size_t *len, int w, int h, int channels, int q)
{
    image_t img;
    uint8_t *out = NULL;
    int x, y, c;
    assert_int_equal(image_alloc(&img, w, h, channels), IMAGE_OK);
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++)
            for (c = 0; c < channels; c++)
                img.data[(size_t)y * img.stride + (size_t)x * channels + c] = ramp(x, y, w, h);
    assert_int_equal(image_encode(&out, len, IMAGE_FORMAT_JPEG, &img, q, NULL, 0), IMAGE_OK);
    image_free(&img);
    return out;
}

static void format_table_agrees_with_v4l2(void **state)
{
    (void)state;
    assert_int_equal(cap_format_fourcc(CAP_FMT_GREY), V4L2_PIX_FMT_GREY);
    assert_int_equal(cap_format_fourcc(CAP_FMT_YUYV), V4L2_PIX_FMT_YUYV);
    assert_int_equal(cap_format_fourcc(CAP_FMT_NV12), V4L2_PIX_FMT_NV12);
    assert_int_equal(cap_format_fourcc(CAP_FMT_MJPEG), V4L2_PIX_FMT_MJPEG);
    assert_int_equal(cap_format_from_name("YUYV"), CAP_FMT_YUYV);
    assert_int_equal(cap_format_from_name("MJPG"), CAP_FMT_MJPEG);
    assert_int_equal(cap_format_from_name("RGB3"), -1);
    assert_int_equal(cap_format_from_name(NULL), -1);
    assert_string_equal(cap_format_name(CAP_FMT_NV12), "NV12");
    assert_string_equal(cap_format_name((cap_format_t)99), "unknown");
    assert_int_equal(cap_format_bpp(CAP_FMT_YUYV), 2);
    assert_int_equal(cap_format_bpp(CAP_FMT_MJPEG), 0);
    assert_int_equal(cap_format_fourcc((cap_format_t)-1), 0);
}

/* 7x5 GREY with rows of 11 bytes: the view is the buffer itself. */
static void grey_is_a_view_with_the_driver_stride(void **state)
{
    uint8_t buf[11 * 5];
    cap_frame_t fr = raw_frame(buf, sizeof(buf), 7, 5, 11, CAP_FMT_GREY);
    rectcal_image_t im;
    int i;
    (void)state;
    for (i = 0; i < (int)sizeof(buf); i++)
        buf[i] = (uint8_t)i;
    assert_int_equal(cap_frame_gray(&im, &fr, NULL, 0), 0);
    assert_ptr_equal(im.data, buf);
    assert_int_equal(im.stride, 11);
    assert_int_equal(im.step, 1);
    assert_int_equal(im.width, 7);
    assert_int_equal(im.height, 5);
    assert_int_equal(im.data[3 * im.stride + 6 * im.step], 3 * 11 + 6);
}

/* 5x3 YUYV (odd width) in rows of 13 bytes: step 2 over Y0 U Y1 V. */
static void yuyv_reads_the_y_bytes_in_place(void **state)
{
    uint8_t buf[13 * 3];
    cap_frame_t fr = raw_frame(buf, sizeof(buf), 5, 3, 13, CAP_FMT_YUYV);
    rectcal_image_t im;
    int x, y;
    (void)state;
    memset(buf, 0x80, sizeof(buf));
    for (y = 0; y < 3; y++)
        for (x = 0; x < 5; x++)
            buf[y * 13 + 2 * x] = (uint8_t)(10 * y + x);
    assert_int_equal(cap_frame_gray(&im, &fr, NULL, 0), 0);
    assert_ptr_equal(im.data, buf);
    assert_int_equal(im.step, 2);
    assert_int_equal(im.stride, 13);
    for (y = 0; y < 3; y++)
        for (x = 0; x < 5; x++)
            assert_int_equal(im.data[y * im.stride + x * im.step], 10 * y + x);
}

/* NV12: the view is the Y plane; bytes need cover only the Y plane. */
static void nv12_is_its_y_plane(void **state)
{
    uint8_t buf[8 * 4 + 8 * 2];
    cap_frame_t fr = raw_frame(buf, sizeof(buf), 6, 4, 8, CAP_FMT_NV12);
    rectcal_image_t im;
    (void)state;
    memset(buf, 7, 8 * 4);
    memset(buf + 8 * 4, 200, 8 * 2); /* chroma: never read */
    assert_int_equal(cap_frame_gray(&im, &fr, NULL, 0), 0);
    assert_ptr_equal(im.data, buf);
    assert_int_equal(im.step, 1);
    assert_int_equal(im.data[3 * im.stride + 5], 7);
    fr.bytes = 8 * 3 + 6; /* the Y plane and no more */
    assert_int_equal(cap_frame_gray(&im, &fr, NULL, 0), 0);
}

/* need = (height - 1) * bytesperline + width * bpp: one byte less fails. */
static void short_raw_buffers_are_refused(void **state)
{
    static uint8_t buf[4096];
    static const cap_format_t raw[] = {CAP_FMT_GREY, CAP_FMT_YUYV, CAP_FMT_NV12};
    rectcal_image_t im;
    size_t i;
    (void)state;
    for (i = 0; i < 3; i++) {
        int bpp = cap_format_bpp(raw[i]);
        size_t bpl = (size_t)(17 * bpp + 3), need = 9 * bpl + 17 * (size_t)bpp;
        cap_frame_t fr = raw_frame(buf, need, 17, 10, bpl, raw[i]);
        assert_int_equal(cap_frame_gray(&im, &fr, NULL, 0), 0);
        fr.bytes = need - 1;
        if (cap_frame_gray(&im, &fr, NULL, 0) != -EINVAL)
            fail_msg("%s: %zu of %zu bytes accepted", cap_format_name(raw[i]), fr.bytes, need);
        fr.bytes = 0;
        assert_int_equal(cap_frame_gray(&im, &fr, NULL, 0), -EINVAL);
    }
}

static void bad_geometry_and_flags_are_refused(void **state)
{
    static uint8_t buf[64 * 64 * 2];
    rectcal_image_t im;
    cap_frame_t fr;
    (void)state;
    fr = raw_frame(buf, sizeof(buf), 0, 8, 64, CAP_FMT_GREY);
    assert_int_equal(cap_frame_gray(&im, &fr, NULL, 0), -EINVAL);
    fr = raw_frame(buf, sizeof(buf), 8, -1, 64, CAP_FMT_GREY);
    assert_int_equal(cap_frame_gray(&im, &fr, NULL, 0), -EINVAL);
    fr = raw_frame(buf, sizeof(buf), 40, 8, 79, CAP_FMT_YUYV); /* a row needs 80 */
    assert_int_equal(cap_frame_gray(&im, &fr, NULL, 0), -EINVAL);
    fr = raw_frame(buf, sizeof(buf), 40, 8, 0, CAP_FMT_GREY);
    assert_int_equal(cap_frame_gray(&im, &fr, NULL, 0), -EINVAL);
    fr = raw_frame(NULL, sizeof(buf), 8, 8, 8, CAP_FMT_GREY);
    assert_int_equal(cap_frame_gray(&im, &fr, NULL, 0), -EINVAL);
    fr = raw_frame(buf, sizeof(buf), 100000, 1, 100000, CAP_FMT_GREY);
    assert_int_equal(cap_frame_gray(&im, &fr, NULL, 0), -EINVAL);
    fr = raw_frame(buf, sizeof(buf), 8, 8, 8, (cap_format_t)CAP_FMT_COUNT);
    assert_int_equal(cap_frame_gray(&im, &fr, NULL, 0), -ENOTSUP);
    fr = raw_frame(buf, sizeof(buf), 8, 8, 8, CAP_FMT_GREY);
    fr.error = 1;
    assert_int_equal(cap_frame_gray(&im, &fr, NULL, 0), -EIO);
    assert_int_equal(cap_frame_gray(NULL, &fr, NULL, 0), -EINVAL);
}

/* 66x50 (partial MCUs at the right and bottom edges). Tolerance 4 gray
 * levels: quality 95 of a smooth ramp; the measured worst error is 1-2
 * levels, and a wrong stride or plane would be off by tens. */
static void mjpeg_decodes_to_the_pictures_luma(void **state)
{
    int channels;
    (void)state;
    for (channels = 1; channels <= 3; channels += 2) {
        size_t len;
        uint8_t *jpg = ramp_jpeg(&len, 66, 50, channels, 95);
        uint8_t scratch[66 * 50];
        cap_frame_t fr = raw_frame(jpg, len, 66, 50, 0, CAP_FMT_MJPEG);
        rectcal_image_t im;
        int x, y, worst = 0;
        assert_int_equal(cap_frame_gray(&im, &fr, scratch, sizeof(scratch)), 0);
        assert_ptr_equal(im.data, scratch);
        assert_int_equal(im.stride, 66);
        assert_int_equal(im.step, 1);
        for (y = 0; y < 50; y++)
            for (x = 0; x < 66; x++) {
                int e = abs(im.data[y * 66 + x] - ramp(x, y, 66, 50));
                worst = e > worst ? e : worst;
            }
        if (worst > 4)
            fail_msg("%d-channel JPEG: worst error %d gray levels > 4", channels, worst);
        free(jpg);
    }
}

/* Drops every DHT segment (FF C4) before the scan, as UVC cameras send MJPEG. */
static size_t strip_dht(uint8_t *j, size_t len)
{
    size_t i = 2;
    while (i + 4 <= len && j[i] == 0xFF && j[i + 1] != 0xDA) {
        size_t seg = 2 + ((size_t)j[i + 2] << 8 | j[i + 3]);
        if (j[i + 1] == 0xC4) {
            memmove(j + i, j + i + seg, len - i - seg);
            len -= seg;
        } else {
            i += seg;
        }
    }
    return len;
}

static void mjpeg_without_huffman_tables_decodes_the_same(void **state)
{
    size_t len, stripped;
    uint8_t *jpg = ramp_jpeg(&len, 64, 48, 3, 80);
    uint8_t a[64 * 48], b[64 * 48];
    cap_frame_t fr = raw_frame(jpg, len, 64, 48, 0, CAP_FMT_MJPEG);
    rectcal_image_t im;
    (void)state;
    assert_int_equal(cap_frame_gray(&im, &fr, a, sizeof(a)), 0);
    stripped = strip_dht(jpg, len);
    assert_true(stripped < len); /* there were tables to strip */
    fr.bytes = stripped;
    assert_int_equal(cap_frame_gray(&im, &fr, b, sizeof(b)), 0);
    assert_memory_equal(a, b, sizeof(a));
    free(jpg);
}

/* Every cut of the file, from 0 bytes to one byte short: refused. */
static void every_truncated_mjpeg_is_refused(void **state)
{
    size_t len, cut, accepted = 0;
    uint8_t *jpg = ramp_jpeg(&len, 48, 32, 1, 90);
    static uint8_t scratch[48 * 32];
    (void)state;
    for (cut = 0; cut < len; cut++) {
        cap_frame_t fr = raw_frame(jpg, cut, 48, 32, 0, CAP_FMT_MJPEG);
        rectcal_image_t im;
        int rc = cap_frame_gray(&im, &fr, scratch, sizeof(scratch));
        if (rc != -EBADMSG) {
            print_message("cut at %zu of %zu bytes: %d\n", cut, len, rc);
            accepted++;
        }
    }
    assert_int_equal(accepted, 0);
    free(jpg);
}

static void corrupt_mjpeg_is_refused_without_a_crash(void **state)
{
    size_t len, i;
    uint8_t *jpg = ramp_jpeg(&len, 64, 48, 1, 90);
    uint8_t *bad = malloc(len);
    static uint8_t scratch[64 * 48];
    scene_rng_t rng;
    int trial, refused = 0;
    cap_frame_t fr;
    rectcal_image_t im;
    (void)state;

    /* A stray marker in the middle of the scan data (between the SOS
     * segment and the EOI): "premature end of data segment". */
    memcpy(bad, jpg, len);
    for (i = 2; i + 1 < len && !(jpg[i] == 0xFF && jpg[i + 1] == 0xDA); i++)
        ;
    assert_true(i + 4 < len);
    i += 2 + ((size_t)jpg[i + 2] << 8 | jpg[i + 3]); /* the first byte of scan data */
    assert_true(i + 8 < len - 2);
    i = (i + len - 2) / 2;
    print_message("stray marker at byte %zu of %zu\n", i, len);
    bad[i] = 0xFF;
    bad[i + 1] = 0xC4;
    fr = raw_frame(bad, len, 64, 48, 0, CAP_FMT_MJPEG);
    assert_int_equal(cap_frame_gray(&im, &fr, scratch, sizeof(scratch)), -EBADMSG);

    /* Not a JPEG at all. */
    memset(bad, 0x55, len);
    assert_int_equal(cap_frame_gray(&im, &fr, scratch, sizeof(scratch)), -EBADMSG);
    bad[0] = 0xFF;
    bad[1] = 0xD8; /* an SOI and then junk */
    assert_int_equal(cap_frame_gray(&im, &fr, scratch, sizeof(scratch)), -EBADMSG);

    /* Random damage (seeded): a flipped bit may still decode to a wrong
     * picture (JPEG has no checksum), but it never crashes and every
     * result is 0 or -EBADMSG. Run under make SANITIZE=1 for the
     * memory-safety half of this claim. */
    scene_rng_seed(&rng, 20240605);
    for (trial = 0; trial < 300; trial++) {
        int flips = 1 + (int)(scene_rng_uniform(&rng) * 8), k, rc;
        memcpy(bad, jpg, len);
        for (k = 0; k < flips; k++) {
            size_t at = (size_t)(scene_rng_uniform(&rng) * (double)len);
            bad[at] ^= (uint8_t)(1u << (int)(scene_rng_uniform(&rng) * 8));
        }
        rc = cap_frame_gray(&im, &fr, scratch, sizeof(scratch));
        if (rc != 0 && rc != -EBADMSG)
            fail_msg("trial %d: %d", trial, rc);
        refused += rc == -EBADMSG;
    }
    print_message("random damage: %d of 300 refused, the rest decoded\n", refused);
    assert_true(refused > 0);
    free(bad);
    free(jpg);
}

static void mjpeg_of_another_size_or_short_scratch_is_refused(void **state)
{
    size_t len;
    uint8_t *jpg = ramp_jpeg(&len, 66, 50, 1, 90);
    static uint8_t scratch[80 * 60];
    cap_frame_t fr;
    rectcal_image_t im;
    (void)state;
    fr = raw_frame(jpg, len, 64, 48, 0, CAP_FMT_MJPEG); /* the JPEG is larger */
    assert_int_equal(cap_frame_gray(&im, &fr, scratch, sizeof(scratch)), -EBADMSG);
    fr = raw_frame(jpg, len, 80, 60, 0, CAP_FMT_MJPEG); /* the JPEG is smaller */
    assert_int_equal(cap_frame_gray(&im, &fr, scratch, sizeof(scratch)), -EBADMSG);
    fr = raw_frame(jpg, len, 66, 50, 0, CAP_FMT_MJPEG);
    assert_int_equal(cap_frame_gray(&im, &fr, scratch, 66 * 50 - 1), -ENOSPC);
    assert_int_equal(cap_frame_gray(&im, &fr, NULL, 0), -ENOSPC);
    assert_int_equal(cap_frame_gray(&im, &fr, scratch, 66 * 50), 0);
    free(jpg);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(format_table_agrees_with_v4l2),
        cmocka_unit_test(grey_is_a_view_with_the_driver_stride),
        cmocka_unit_test(yuyv_reads_the_y_bytes_in_place),
        cmocka_unit_test(nv12_is_its_y_plane),
        cmocka_unit_test(short_raw_buffers_are_refused),
        cmocka_unit_test(bad_geometry_and_flags_are_refused),
        cmocka_unit_test(mjpeg_decodes_to_the_pictures_luma),
        cmocka_unit_test(mjpeg_without_huffman_tables_decodes_the_same),
        cmocka_unit_test(every_truncated_mjpeg_is_refused),
        cmocka_unit_test(corrupt_mjpeg_is_refused_without_a_crash),
        cmocka_unit_test(mjpeg_of_another_size_or_short_scratch_is_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
