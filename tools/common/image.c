/*
 * image.c: PNG, JPEG and PGM/PPM files to 8-bit gray and back (image.h).
 *
 * Every decoder works on bytes in memory (a file is read whole first), so
 * the daemon's MJPEG frames, tests and files share one code path. libpng
 * and libjpeg report errors by longjmp; each decoder keeps everything that
 * must be released in a context struct that lives in its caller's frame,
 * so nothing the cleanup needs is an automatic variable of the function
 * that called setjmp (C99 7.13.2.1).
 */
#include "image.h"

#include "atomic.h"

#include <errno.h>
#include <limits.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#include <jpeglib.h> /* before jerror.h: its message list depends on jconfig.h */
#include <jerror.h>
#include <png.h>

/* Files larger than this are refused before reading (no image within the
 * pixel limit needs more, even as uncompressed ASCII PGM at 4 bytes per
 * pixel is 512 MB: that is the one case it would cut, and it is absurd). */
#define IMAGE_MAX_FILE_BYTES (1UL << 30)
#define JPEG_DEFAULT_QUALITY 90

/* ---- status names ------------------------------------------------------ */

#define IMAGE_STATUS_NAME_(e, name, msg) name,
#define IMAGE_STATUS_MSG_(e, name, msg) msg,
static const char *const status_names[] = {IMAGE_STATUS_LIST(IMAGE_STATUS_NAME_)};
static const char *const status_msgs[] = {IMAGE_STATUS_LIST(IMAGE_STATUS_MSG_)};
#undef IMAGE_STATUS_NAME_
#undef IMAGE_STATUS_MSG_

const char *image_status_name(image_status_t s)
{
    return (s >= 0 && s < IMAGE_STATUS_COUNT) ? status_names[s] : "unknown";
}

const char *image_status_str(image_status_t s)
{
    return (s >= 0 && s < IMAGE_STATUS_COUNT) ? status_msgs[s] : "unknown image status";
}

/* Writes "WHAT: detail" to err and returns st. */
static image_status_t fail(image_status_t st, char *err, size_t err_size, const char *what,
                           const char *fmt, ...)
{
    if (err && err_size > 0) {
        char detail[256];
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(detail, sizeof(detail), fmt, ap);
        va_end(ap);
        snprintf(err, err_size, "%s: %s", what ? what : "image", detail);
    }
    return st;
}

/* ---- the image type ------------------------------------------------------ */

static int size_ok(long width, long height)
{
    return width > 0 && height > 0 && width <= IMAGE_MAX_SIDE && height <= IMAGE_MAX_SIDE &&
           width * height <= IMAGE_MAX_PIXELS;
}

image_status_t image_alloc(image_t *img, int width, int height, int channels)
{
    if (!img)
        return IMAGE_ERR_ARGUMENT;
    memset(img, 0, sizeof(*img));
    if (width <= 0 || height <= 0 || (channels != 1 && channels != 3))
        return IMAGE_ERR_ARGUMENT;
    if (!size_ok(width, height))
        return IMAGE_ERR_TOO_LARGE;
    img->stride = (size_t)width * (size_t)channels;
    img->data = calloc((size_t)height, img->stride);
    if (!img->data) {
        img->stride = 0;
        return IMAGE_ERR_NO_MEMORY;
    }
    img->width = width;
    img->height = height;
    img->channels = channels;
    return IMAGE_OK;
}

void image_free(image_t *img)
{
    if (!img)
        return;
    free(img->data);
    memset(img, 0, sizeof(*img));
}

rectcal_image_t image_view(const image_t *gray)
{
    rectcal_image_t v;
    v.width = gray->width;
    v.height = gray->height;
    v.stride = (ptrdiff_t)gray->stride;
    v.step = gray->channels;
    v.data = gray->data;
    return v;
}

int image_format_from_name(image_format_t *fmt, const char *path)
{
    const char *dot = path ? strrchr(path, '.') : NULL;
    if (!dot)
        return -1;
    if (strcasecmp(dot, ".png") == 0)
        *fmt = IMAGE_FORMAT_PNG;
    else if (strcasecmp(dot, ".jpg") == 0 || strcasecmp(dot, ".jpeg") == 0)
        *fmt = IMAGE_FORMAT_JPEG;
    else if (strcasecmp(dot, ".pgm") == 0 || strcasecmp(dot, ".ppm") == 0 ||
             strcasecmp(dot, ".pnm") == 0)
        *fmt = IMAGE_FORMAT_PNM;
    else
        return -1;
    return 0;
}

/* BT.601 luma of 8-bit R, G, B, rounded (image.h). */
static uint8_t luma(unsigned r, unsigned g, unsigned b)
{
    return (uint8_t)((299u * r + 587u * g + 114u * b + 500u) / 1000u);
}

/* ---- PGM / PPM ----------------------------------------------------------- */

typedef struct {
    const uint8_t *p, *end;
} cursor_t;

static int is_space(int c)
{
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}

/* Skips whitespace and '#' comments (to end of line). */
static void skip_space(cursor_t *c)
{
    while (c->p < c->end) {
        if (*c->p == '#') {
            while (c->p < c->end && *c->p != '\n' && *c->p != '\r')
                c->p++;
        } else if (is_space(*c->p)) {
            c->p++;
        } else {
            break;
        }
    }
}

/* A decimal number; 0 ok, -1 end of data, -2 not a number or > limit. */
static int read_uint(long *out, cursor_t *c, long limit)
{
    long v = 0;
    skip_space(c);
    if (c->p >= c->end)
        return -1;
    if (*c->p < '0' || *c->p > '9')
        return -2;
    while (c->p < c->end && *c->p >= '0' && *c->p <= '9') {
        int d = *c->p - '0';
        if (v > (limit - d) / 10)
            return -2;
        v = v * 10 + d;
        c->p++;
    }
    if (c->p < c->end && !is_space(*c->p) && *c->p != '#')
        return -2;
    *out = v;
    return 0;
}

static image_status_t decode_pnm(image_t *gray, const uint8_t *bytes, size_t len, const char *what,
                                 char *err, size_t err_size)
{
    cursor_t c = {bytes + 2, bytes + len};
    int kind = bytes[1] - '0'; /* 2, 3, 5, 6 */
    int channels = (kind == 3 || kind == 6) ? 3 : 1;
    int binary = kind >= 5;
    long w, h, maxval, x, y;
    int rc;
    image_status_t st;

    if ((rc = read_uint(&w, &c, LONG_MAX / 4)) != 0 || (rc = read_uint(&h, &c, LONG_MAX / 4)) != 0)
        return rc == -1 ? fail(IMAGE_ERR_TRUNCATED, err, err_size, what, "PNM header ends early")
                        : fail(IMAGE_ERR_CORRUPT, err, err_size, what, "bad PNM width or height");
    if (w <= 0 || h <= 0)
        return fail(IMAGE_ERR_CORRUPT, err, err_size, what, "PNM size %ldx%ld", w, h);
    if (!size_ok(w, h))
        return fail(IMAGE_ERR_TOO_LARGE, err, err_size, what,
                    "%ldx%ld pixels is over the limit (65535 a side, 128 Mpx)", w, h);
    if ((rc = read_uint(&maxval, &c, 65535)) != 0)
        return rc == -1 ? fail(IMAGE_ERR_TRUNCATED, err, err_size, what, "PNM header ends early")
                        : fail(IMAGE_ERR_CORRUPT, err, err_size, what,
                               "bad PNM maxval (1..65535)");
    if (maxval < 1)
        return fail(IMAGE_ERR_CORRUPT, err, err_size, what, "PNM maxval 0");
    if (binary) {
        /* Exactly one whitespace byte separates the header from the raster. */
        size_t bps = maxval > 255 ? 2 : 1;
        size_t need = (size_t)w * (size_t)h * (size_t)channels * bps;
        if (c.p >= c.end || !is_space(*c.p))
            return fail(IMAGE_ERR_TRUNCATED, err, err_size, what, "PNM raster missing");
        c.p++;
        if ((size_t)(c.end - c.p) < need)
            return fail(IMAGE_ERR_TRUNCATED, err, err_size, what,
                        "PNM raster has %zu of %zu bytes", (size_t)(c.end - c.p), need);
    } else {
        /* Each ASCII sample takes a digit and all but the last a separator:
         * a header promising more than the file can hold is refused before
         * the raster is allocated. */
        size_t samples = (size_t)w * (size_t)h * (size_t)channels;
        if ((size_t)(c.end - c.p) < 2 * samples - 1)
            return fail(IMAGE_ERR_TRUNCATED, err, err_size, what,
                        "PNM raster of %zu bytes cannot hold %zu samples",
                        (size_t)(c.end - c.p), samples);
    }
    st = image_alloc(gray, (int)w, (int)h, 1);
    if (st != IMAGE_OK)
        return fail(st, err, err_size, what, "%s", image_status_str(st));
    for (y = 0; y < h; y++) {
        uint8_t *row = gray->data + (size_t)y * gray->stride;
        for (x = 0; x < w; x++) {
            unsigned s[3] = {0}; /* (the loop below fills s[0..channels-1]) */
            int k;
            for (k = 0; k < channels; k++) {
                long v;
                if (binary) {
                    v = *c.p++;
                    if (maxval > 255)
                        v = (v << 8) | *c.p++;
                } else if ((rc = read_uint(&v, &c, 65535)) != 0) {
                    image_free(gray);
                    return rc == -1
                               ? fail(IMAGE_ERR_TRUNCATED, err, err_size, what,
                                      "PNM raster ends at pixel (%ld, %ld)", x, y)
                               : fail(IMAGE_ERR_CORRUPT, err, err_size, what,
                                      "bad PNM sample at pixel (%ld, %ld)", x, y);
                }
                if (v > maxval) {
                    image_free(gray);
                    return fail(IMAGE_ERR_CORRUPT, err, err_size, what,
                                "PNM sample %ld over maxval %ld at pixel (%ld, %ld)", v, maxval,
                                x, y);
                }
                s[k] = (unsigned)((v * 255 + maxval / 2) / maxval);
            }
            row[x] = channels == 3 ? luma(s[0], s[1], s[2]) : (uint8_t)s[0];
        }
    }
    return IMAGE_OK;
}

/* ---- PNG ----------------------------------------------------------------- */

typedef struct {
    png_structp png;
    png_infop info;
    const uint8_t *src;
    size_t len, pos;
    int truncated;
    image_status_t status; /* set before a deliberate png_error */
    char msg[200];
    uint8_t *rgb;             /* temporary RGB raster */
    png_bytep *rows;          /* row pointers */
    image_t *out;
} png_ctx_t;

static void png_on_error(png_structp png, png_const_charp msg)
{
    png_ctx_t *c = png_get_error_ptr(png);
    snprintf(c->msg, sizeof(c->msg), "%s", msg);
    png_longjmp(png, 1);
}

static void png_on_warning(png_structp png, png_const_charp msg)
{
    /* Ancillary-chunk complaints (e.g. iCCP profiles) do not touch pixels. */
    (void)png;
    (void)msg;
}

static void png_read_mem(png_structp png, png_bytep data, size_t n)
{
    png_ctx_t *c = png_get_io_ptr(png);
    if (n > c->len - c->pos) {
        c->truncated = 1;
        png_error(png, "file ends early");
    }
    memcpy(data, c->src + c->pos, n);
    c->pos += n;
}

/* Runs the decode; on a libpng error returns through the setjmp with
 * c->msg set. Everything allocated hangs off c. */
static image_status_t png_run(png_ctx_t *c)
{
    png_uint_32 w, h, y;
    int channels;
    size_t rowbytes;

    if (setjmp(png_jmpbuf(c->png)))
        return c->status != IMAGE_OK ? c->status
               : c->truncated        ? IMAGE_ERR_TRUNCATED
                                     : IMAGE_ERR_CORRUPT;
    png_set_read_fn(c->png, c, png_read_mem);
    /* Our own limits below decide; libpng's (1e6 a side) would say corrupt. */
    png_set_user_limits(c->png, 0x7fffffff, 0x7fffffff);
    png_read_info(c->png, c->info);
    w = png_get_image_width(c->png, c->info);
    h = png_get_image_height(c->png, c->info);
    if (!size_ok((long)w, (long)h)) {
        snprintf(c->msg, sizeof(c->msg),
                 "%lux%lu pixels is over the limit (65535 a side, 128 Mpx)", (unsigned long)w,
                 (unsigned long)h);
        return IMAGE_ERR_TOO_LARGE;
    }
    png_set_expand(c->png); /* palette -> RGB, 1/2/4-bit gray -> 8, tRNS -> alpha */
    png_set_scale_16(c->png);
    png_set_strip_alpha(c->png);
    png_set_interlace_handling(c->png);
    png_read_update_info(c->png, c->info);
    channels = png_get_channels(c->png, c->info);
    rowbytes = png_get_rowbytes(c->png, c->info);
    if ((channels != 1 && channels != 3) || rowbytes != (size_t)w * (size_t)channels) {
        c->status = IMAGE_ERR_UNSUPPORTED;
        png_error(c->png, "unexpected PNG pixel layout");
    }
    c->status = image_alloc(c->out, (int)w, (int)h, 1);
    if (c->status != IMAGE_OK)
        png_error(c->png, image_status_str(c->status));
    c->rows = malloc((size_t)h * sizeof(*c->rows));
    if (channels == 3)
        c->rgb = malloc((size_t)h * rowbytes);
    if (!c->rows || (channels == 3 && !c->rgb)) {
        c->status = IMAGE_ERR_NO_MEMORY;
        png_error(c->png, image_status_str(c->status));
    }
    for (y = 0; y < h; y++)
        c->rows[y] = channels == 3 ? c->rgb + (size_t)y * rowbytes
                                   : c->out->data + (size_t)y * c->out->stride;
    png_read_image(c->png, c->rows);
    png_read_end(c->png, NULL);
    if (channels == 3) {
        for (y = 0; y < h; y++) {
            const uint8_t *s = c->rows[y];
            uint8_t *d = c->out->data + (size_t)y * c->out->stride;
            png_uint_32 x;
            for (x = 0; x < w; x++, s += 3)
                d[x] = luma(s[0], s[1], s[2]);
        }
    }
    return IMAGE_OK;
}

static image_status_t decode_png(image_t *gray, const uint8_t *bytes, size_t len, const char *what,
                                 char *err, size_t err_size)
{
    png_ctx_t c;
    image_status_t st;
    memset(&c, 0, sizeof(c));
    c.src = bytes;
    c.len = len;
    c.out = gray;
    c.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &c, png_on_error, png_on_warning);
    if (c.png)
        c.info = png_create_info_struct(c.png);
    if (!c.png || !c.info) {
        png_destroy_read_struct(c.png ? &c.png : NULL, NULL, NULL);
        return fail(IMAGE_ERR_NO_MEMORY, err, err_size, what, "cannot create the PNG decoder");
    }
    st = png_run(&c);
    png_destroy_read_struct(&c.png, &c.info, NULL);
    free(c.rows);
    free(c.rgb);
    if (st != IMAGE_OK) {
        image_free(gray);
        return fail(st, err, err_size, what, "PNG: %s", c.msg[0] ? c.msg : image_status_str(st));
    }
    return IMAGE_OK;
}

/* ---- JPEG decoding ------------------------------------------------------- */

typedef struct {
    struct jpeg_error_mgr mgr;
    jmp_buf jmp;
    image_status_t status;
    char msg[JMSG_LENGTH_MAX];
} jpeg_err_t;

static void jpeg_fail_now(j_common_ptr cinfo, image_status_t st)
{
    jpeg_err_t *e = (jpeg_err_t *)cinfo->err;
    e->status = st;
    (*cinfo->err->format_message)(cinfo, e->msg);
    longjmp(e->jmp, 1);
}

static void jpeg_on_error(j_common_ptr cinfo)
{
    int code = cinfo->err->msg_code;
    jpeg_fail_now(cinfo, (code == JERR_INPUT_EOF || code == JERR_INPUT_EMPTY) ? IMAGE_ERR_TRUNCATED
                         : code == JERR_IMAGE_TOO_BIG                         ? IMAGE_ERR_TOO_LARGE
                                                                              : IMAGE_ERR_CORRUPT);
}

/* Warnings (level -1) that mean the pixels are incomplete or damaged stop
 * the decode; trace messages and metadata warnings are dropped. Stray
 * bytes before the EOI marker (common in webcam MJPEG) come after the last
 * pixel and are harmless. */
static void jpeg_on_message(j_common_ptr cinfo, int level)
{
    int code = cinfo->err->msg_code;
    if (level != -1)
        return;
    switch (code) {
    case JWRN_JPEG_EOF:
        jpeg_fail_now(cinfo, IMAGE_ERR_TRUNCATED);
        break;
    case JWRN_EXTRANEOUS_DATA:
        if (cinfo->err->msg_parm.i[1] == 0xD9)
            break;
        jpeg_fail_now(cinfo, IMAGE_ERR_CORRUPT);
        break;
    case JWRN_HIT_MARKER:
    case JWRN_HUFF_BAD_CODE:
#if JPEG_LIB_VERSION >= 70 || defined(C_ARITH_CODING_SUPPORTED) || \
    defined(D_ARITH_CODING_SUPPORTED)
    case JWRN_ARITH_BAD_CODE: /* declared by jerror.h only in these builds */
#endif
    case JWRN_MUST_RESYNC:
    case JWRN_NOT_SEQUENTIAL:
    case JWRN_BOGUS_PROGRESSION:
        jpeg_fail_now(cinfo, IMAGE_ERR_CORRUPT);
        break;
    default:
        break;
    }
}

typedef struct {
    struct jpeg_decompress_struct d;
    jpeg_err_t err;
    int created;
    image_t *alloc_into;  /* allocate the output here, or */
    uint8_t *dst;         /* decode into caller memory */
    size_t dst_size, stride;
    int header_only;
    int width, height;
} jpeg_dctx_t;

static image_status_t jpeg_decode_run(jpeg_dctx_t *c, const uint8_t *jpeg, size_t len)
{
    c->d.err = jpeg_std_error(&c->err.mgr);
    c->err.mgr.error_exit = jpeg_on_error;
    c->err.mgr.emit_message = jpeg_on_message;
    c->err.status = IMAGE_OK;
    if (setjmp(c->err.jmp))
        return c->err.status;
    jpeg_create_decompress(&c->d);
    c->created = 1;
    if (len > ULONG_MAX) {
        snprintf(c->err.msg, sizeof(c->err.msg), "JPEG data too long");
        return IMAGE_ERR_TOO_LARGE;
    }
    jpeg_mem_src(&c->d, jpeg, (unsigned long)len);
    jpeg_read_header(&c->d, TRUE);
    c->width = (int)c->d.image_width;
    c->height = (int)c->d.image_height;
    if (!size_ok((long)c->d.image_width, (long)c->d.image_height)) {
        snprintf(c->err.msg, sizeof(c->err.msg),
                 "%ux%u pixels is over the limit (65535 a side, 128 Mpx)", c->d.image_width,
                 c->d.image_height);
        return IMAGE_ERR_TOO_LARGE;
    }
    if (c->d.jpeg_color_space != JCS_GRAYSCALE && c->d.jpeg_color_space != JCS_YCbCr &&
        c->d.jpeg_color_space != JCS_RGB) {
        snprintf(c->err.msg, sizeof(c->err.msg),
                 "JPEG colour space %d (CMYK or YCCK) is not supported",
                 (int)c->d.jpeg_color_space);
        return IMAGE_ERR_UNSUPPORTED;
    }
    if (c->header_only)
        return IMAGE_OK;
    c->d.out_color_space = JCS_GRAYSCALE; /* Y; RGB by BT.601 (jdcolor.c) */
    c->d.dct_method = JDCT_ISLOW;
    if (c->alloc_into) {
        image_status_t st = image_alloc(c->alloc_into, c->width, c->height, 1);
        if (st != IMAGE_OK) {
            snprintf(c->err.msg, sizeof(c->err.msg), "%s", image_status_str(st));
            return st;
        }
        c->dst = c->alloc_into->data;
        c->stride = c->alloc_into->stride;
        c->dst_size = c->stride * (size_t)c->height;
    } else {
        if (c->stride == 0)
            c->stride = (size_t)c->width;
        if (c->stride < (size_t)c->width ||
            c->dst_size < (size_t)(c->height - 1) * c->stride + (size_t)c->width) {
            snprintf(c->err.msg, sizeof(c->err.msg),
                     "a %dx%d frame does not fit the %zu-byte buffer with stride %zu", c->width,
                     c->height, c->dst_size, c->stride);
            return IMAGE_ERR_TOO_LARGE;
        }
    }
    jpeg_start_decompress(&c->d);
    while (c->d.output_scanline < c->d.output_height) {
        JSAMPROW row = c->dst + (size_t)c->d.output_scanline * c->stride;
        jpeg_read_scanlines(&c->d, &row, 1);
    }
    jpeg_finish_decompress(&c->d);
    return IMAGE_OK;
}

static image_status_t jpeg_decode_common(jpeg_dctx_t *c, const uint8_t *jpeg, size_t len,
                                         const char *what, char *err, size_t err_size)
{
    image_status_t st;
    c->err.msg[0] = '\0';
    st = jpeg_decode_run(c, jpeg, len);
    if (c->created)
        jpeg_destroy_decompress(&c->d);
    if (st != IMAGE_OK) {
        if (c->alloc_into)
            image_free(c->alloc_into);
        return fail(st, err, err_size, what, "JPEG: %s",
                    c->err.msg[0] ? c->err.msg : image_status_str(st));
    }
    return IMAGE_OK;
}

image_status_t image_jpeg_size(int *width, int *height, const uint8_t *jpeg, size_t len,
                               char *err, size_t err_size)
{
    jpeg_dctx_t c;
    image_status_t st;
    if (!width || !height || !jpeg)
        return fail(IMAGE_ERR_ARGUMENT, err, err_size, NULL, "null argument");
    memset(&c, 0, sizeof(c));
    c.header_only = 1;
    st = jpeg_decode_common(&c, jpeg, len, "frame", err, err_size);
    if (st == IMAGE_OK) {
        *width = c.width;
        *height = c.height;
    }
    return st;
}

image_status_t image_jpeg_decode_gray(uint8_t *dst, size_t dst_size, size_t stride, int *width,
                                      int *height, const uint8_t *jpeg, size_t len, char *err,
                                      size_t err_size)
{
    jpeg_dctx_t c;
    image_status_t st;
    if (!dst || !width || !height || !jpeg)
        return fail(IMAGE_ERR_ARGUMENT, err, err_size, NULL, "null argument");
    memset(&c, 0, sizeof(c));
    c.dst = dst;
    c.dst_size = dst_size;
    c.stride = stride;
    st = jpeg_decode_common(&c, jpeg, len, "frame", err, err_size);
    if (st == IMAGE_OK) {
        *width = c.width;
        *height = c.height;
    }
    return st;
}

/* ---- reading: sniff and dispatch ----------------------------------------- */

image_status_t image_decode(image_t *gray, const uint8_t *bytes, size_t len, const char *what,
                            char *err, size_t err_size)
{
    static const uint8_t png_sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
    if (!gray)
        return fail(IMAGE_ERR_ARGUMENT, err, err_size, what, "null image");
    memset(gray, 0, sizeof(*gray));
    if (!bytes && len > 0)
        return fail(IMAGE_ERR_ARGUMENT, err, err_size, what, "null data");
    if (len == 0)
        return fail(IMAGE_ERR_TRUNCATED, err, err_size, what, "empty file");
    if (len >= 8 && memcmp(bytes, png_sig, 8) == 0)
        return decode_png(gray, bytes, len, what, err, err_size);
    if (len >= 2 && bytes[0] == 0xFF && bytes[1] == 0xD8) {
        jpeg_dctx_t c;
        memset(&c, 0, sizeof(c));
        c.alloc_into = gray;
        return jpeg_decode_common(&c, bytes, len, what, err, err_size);
    }
    if (len >= 2 && bytes[0] == 'P') {
        if (bytes[1] == '2' || bytes[1] == '3' || bytes[1] == '5' || bytes[1] == '6')
            return decode_pnm(gray, bytes, len, what, err, err_size);
        if (bytes[1] == '1' || bytes[1] == '4' || bytes[1] == '7')
            return fail(IMAGE_ERR_UNSUPPORTED, err, err_size, what,
                        "P%c (bitmap or PAM) is not supported; use P2/P3/P5/P6", bytes[1]);
    }
    if ((len < 8 && memcmp(bytes, png_sig, len) == 0) || (len == 1 && bytes[0] == 0xFF))
        return fail(IMAGE_ERR_TRUNCATED, err, err_size, what, "file ends inside the signature");
    return fail(IMAGE_ERR_UNSUPPORTED, err, err_size, what,
                "not a PNG, JPEG or PGM/PPM file (unknown signature)");
}

image_status_t image_read(image_t *gray, const char *path, char *err, size_t err_size)
{
    FILE *f;
    uint8_t *buf = NULL;
    size_t len = 0, cap = 0;
    image_status_t st;

    if (!gray || !path)
        return fail(IMAGE_ERR_ARGUMENT, err, err_size, path, "null argument");
    memset(gray, 0, sizeof(*gray));
    f = fopen(path, "rb");
    if (!f)
        return fail(IMAGE_ERR_UNREADABLE, err, err_size, path, "%s", strerror(errno));
    {
        /* Devices and pipes could feed us without end: regular files only. */
        struct stat sb;
        if (fstat(fileno(f), &sb) != 0 || !S_ISREG(sb.st_mode)) {
            fclose(f);
            return fail(IMAGE_ERR_UNREADABLE, err, err_size, path, "not a regular file");
        }
    }
    for (;;) {
        size_t got;
        if (len == cap) {
            size_t ncap = cap ? 2 * cap : 1 << 16;
            uint8_t *nb;
            if (cap >= IMAGE_MAX_FILE_BYTES) {
                free(buf);
                fclose(f);
                return fail(IMAGE_ERR_TOO_LARGE, err, err_size, path, "file over 1 GiB");
            }
            nb = realloc(buf, ncap);
            if (!nb) {
                free(buf);
                fclose(f);
                return fail(IMAGE_ERR_NO_MEMORY, err, err_size, path, "cannot buffer the file");
            }
            buf = nb;
            cap = ncap;
        }
        got = fread(buf + len, 1, cap - len, f);
        len += got;
        if (got == 0) {
            if (ferror(f)) {
                int e = errno;
                free(buf);
                fclose(f);
                return fail(IMAGE_ERR_UNREADABLE, err, err_size, path, "read error: %s",
                            strerror(e));
            }
            break;
        }
    }
    fclose(f);
    st = image_decode(gray, buf, len, path, err, err_size);
    free(buf);
    return st;
}

/* ---- encoding ------------------------------------------------------------ */

typedef struct {
    uint8_t *data;
    size_t len, cap;
    int oom;
} membuf_t;

static int membuf_put(membuf_t *m, const void *p, size_t n)
{
    if (m->oom)
        return -1;
    if (n > m->cap - m->len) {
        size_t ncap = m->cap ? m->cap : 1 << 16;
        uint8_t *nb;
        while (ncap - m->len < n)
            ncap *= 2;
        nb = realloc(m->data, ncap);
        if (!nb) {
            m->oom = 1;
            return -1;
        }
        m->data = nb;
        m->cap = ncap;
    }
    memcpy(m->data + m->len, p, n);
    m->len += n;
    return 0;
}

typedef struct {
    png_structp png;
    png_infop info;
    membuf_t out;
    char msg[200];
} png_wctx_t;

static void png_write_mem(png_structp png, png_bytep data, size_t n)
{
    png_wctx_t *c = png_get_io_ptr(png);
    if (membuf_put(&c->out, data, n) != 0)
        png_error(png, "out of memory");
}

static void png_flush_mem(png_structp png)
{
    (void)png;
}

static void png_on_werror(png_structp png, png_const_charp msg)
{
    png_wctx_t *c = png_get_error_ptr(png);
    snprintf(c->msg, sizeof(c->msg), "%s", msg);
    png_longjmp(png, 1);
}

static image_status_t png_encode_run(png_wctx_t *c, const image_t *img)
{
    int y;
    if (setjmp(png_jmpbuf(c->png)))
        return c->out.oom ? IMAGE_ERR_NO_MEMORY : IMAGE_ERR_WRITE;
    png_set_write_fn(c->png, c, png_write_mem, png_flush_mem);
    png_set_IHDR(c->png, c->info, (png_uint_32)img->width, (png_uint_32)img->height, 8,
                 img->channels == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(c->png, c->info);
    for (y = 0; y < img->height; y++)
        png_write_row(c->png, img->data + (size_t)y * img->stride);
    png_write_end(c->png, NULL);
    return IMAGE_OK;
}

static image_status_t encode_png(membuf_t *out, const image_t *img, char *msg, size_t msg_size)
{
    png_wctx_t c;
    image_status_t st;
    memset(&c, 0, sizeof(c));
    c.png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &c, png_on_werror, png_on_warning);
    if (c.png)
        c.info = png_create_info_struct(c.png);
    if (!c.png || !c.info) {
        png_destroy_write_struct(c.png ? &c.png : NULL, NULL);
        snprintf(msg, msg_size, "cannot create the PNG encoder");
        return IMAGE_ERR_NO_MEMORY;
    }
    st = png_encode_run(&c, img);
    png_destroy_write_struct(&c.png, &c.info);
    if (st != IMAGE_OK) {
        free(c.out.data);
        snprintf(msg, msg_size, "PNG: %s", c.msg);
        return st;
    }
    *out = c.out;
    return IMAGE_OK;
}

typedef struct {
    struct jpeg_compress_struct cj;
    jpeg_err_t err;
    int created;
    unsigned char *buf;
    unsigned long len;
} jpeg_cctx_t;

static image_status_t jpeg_encode_run(jpeg_cctx_t *c, const image_t *img, int quality)
{
    int y;
    c->cj.err = jpeg_std_error(&c->err.mgr);
    c->err.mgr.error_exit = jpeg_on_error;
    c->err.mgr.emit_message = jpeg_on_message;
    if (setjmp(c->err.jmp))
        return IMAGE_ERR_WRITE;
    jpeg_create_compress(&c->cj);
    c->created = 1;
    jpeg_mem_dest(&c->cj, &c->buf, &c->len);
    c->cj.image_width = (JDIMENSION)img->width;
    c->cj.image_height = (JDIMENSION)img->height;
    c->cj.input_components = img->channels;
    c->cj.in_color_space = img->channels == 3 ? JCS_RGB : JCS_GRAYSCALE;
    jpeg_set_defaults(&c->cj);
    jpeg_set_quality(&c->cj, quality, TRUE);
    c->cj.dct_method = JDCT_ISLOW;
    jpeg_start_compress(&c->cj, TRUE);
    for (y = 0; y < img->height; y++) {
        JSAMPROW row = img->data + (size_t)y * img->stride;
        jpeg_write_scanlines(&c->cj, &row, 1);
    }
    jpeg_finish_compress(&c->cj);
    return IMAGE_OK;
}

static image_status_t encode_jpeg(membuf_t *out, const image_t *img, int quality, char *msg,
                                  size_t msg_size)
{
    jpeg_cctx_t c;
    image_status_t st;
    memset(&c, 0, sizeof(c));
    st = jpeg_encode_run(&c, img, quality);
    if (c.created)
        jpeg_destroy_compress(&c.cj);
    if (st != IMAGE_OK) {
        free(c.buf); /* libjpeg's mem destination allocates with malloc */
        snprintf(msg, msg_size, "JPEG: %s", c.err.msg);
        return st;
    }
    out->data = c.buf;
    out->len = out->cap = (size_t)c.len;
    return IMAGE_OK;
}

static image_status_t encode_pnm(membuf_t *out, const image_t *img)
{
    char head[64];
    int n = snprintf(head, sizeof(head), "P%c\n%d %d\n255\n", img->channels == 3 ? '6' : '5',
                     img->width, img->height);
    int y;
    membuf_put(out, head, (size_t)n);
    for (y = 0; y < img->height; y++)
        membuf_put(out, img->data + (size_t)y * img->stride,
                   (size_t)img->width * (size_t)img->channels);
    if (out->oom) {
        free(out->data);
        memset(out, 0, sizeof(*out));
        return IMAGE_ERR_NO_MEMORY;
    }
    return IMAGE_OK;
}

static int image_ok_for_write(const image_t *img)
{
    return img && img->data && (img->channels == 1 || img->channels == 3) &&
           size_ok(img->width, img->height) &&
           img->stride >= (size_t)img->width * (size_t)img->channels;
}

image_status_t image_encode(uint8_t **out, size_t *out_len, image_format_t fmt, const image_t *img,
                            int quality, char *err, size_t err_size)
{
    membuf_t m;
    char msg[256] = "";
    image_status_t st;
    if (!out || !out_len || !image_ok_for_write(img) || quality < 0 || quality > 100)
        return fail(IMAGE_ERR_ARGUMENT, err, err_size, NULL,
                    "no image, a bad layout, or a JPEG quality outside 1..100");
    memset(&m, 0, sizeof(m));
    switch (fmt) {
    case IMAGE_FORMAT_PNG: st = encode_png(&m, img, msg, sizeof(msg)); break;
    case IMAGE_FORMAT_JPEG:
        st = encode_jpeg(&m, img, quality ? quality : JPEG_DEFAULT_QUALITY, msg, sizeof(msg));
        break;
    case IMAGE_FORMAT_PNM: st = encode_pnm(&m, img); break;
    default: return fail(IMAGE_ERR_ARGUMENT, err, err_size, NULL, "unknown format %d", (int)fmt);
    }
    if (st != IMAGE_OK)
        return fail(st, err, err_size, NULL, "%s", msg[0] ? msg : image_status_str(st));
    *out = m.data;
    *out_len = m.len;
    return IMAGE_OK;
}

image_status_t image_write(const char *path, image_format_t fmt, const image_t *img, int quality,
                           char *err, size_t err_size)
{
    uint8_t *bytes = NULL;
    size_t len = 0;
    atomic_step_t step = ATOMIC_STEP_NONE;
    image_status_t st;
    int rc;

    if (!path)
        return fail(IMAGE_ERR_ARGUMENT, err, err_size, NULL, "null path");
    st = image_encode(&bytes, &len, fmt, img, quality, err, err_size);
    if (st != IMAGE_OK)
        return st;
    rc = atomic_write_buffer(path, bytes, len, &step);
    free(bytes);
    if (rc != 0)
        return fail(IMAGE_ERR_WRITE, err, err_size, path, "%s: %s%s%s", atomic_step_name(step),
                    strerror(-rc), *atomic_hint(rc) ? "; " : "", atomic_hint(rc));
    return IMAGE_OK;
}
