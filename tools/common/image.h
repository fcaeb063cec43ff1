/*
 * image.h: image files for the tool and the daemon (host-side, allocates).
 *
 * Reads PNG (libpng), JPEG (libjpeg-turbo's libjpeg API) and PGM/PPM
 * (P2, P5, P3, P6) into an 8-bit gray image, and writes 8-bit gray or RGB
 * images as PNG, JPEG (with a quality) or PGM/PPM. Also decodes a JPEG held
 * in memory into a caller's buffer (the daemon's MJPEG frames).
 *
 * Conversions, stated once:
 *   - Colour to gray: BT.601 luma of the stored (gamma-encoded) values,
 *         Y = (299 R + 587 G + 114 B + 500) / 1000   (integer, rounded),
 *     the same weights JPEG's YCbCr uses, so a colour JPEG decodes to its
 *     Y channel and a PNG of the same picture to the same gray levels.
 *   - More than 8 bits (16-bit PNG, PGM/PPM with maxval > 255) and fewer
 *     (maxval < 255, 1/2/4-bit PNG) are rescaled to 0..255 with rounding:
 *     v8 = (v * 255 + maxval / 2) / maxval.
 *   - Alpha is dropped, not composited (a calibration target is opaque).
 *   - Palette PNGs are expanded first.
 *   - JPEG EXIF orientation is ignored: the pixels stay in the sensor's own
 *     order, which is the frame a calibration describes.
 *   - Only regular files are read (no devices or pipes).
 *
 * Every failure is a named status (image_status_name) plus a message that
 * names the file and says what is wrong; libpng and libjpeg errors are
 * caught (setjmp), never exit the process. A libjpeg "premature end"
 * warning is the truncated error and a "corrupt data" warning the corrupt
 * error: a frame with damaged pixels is no frame to measure edges in.
 *
 * Thread safety: every function is reentrant (no globals); libpng and
 * libjpeg objects live on the caller's stack.
 */
#ifndef RECTCAL_IMAGE_H
#define RECTCAL_IMAGE_H

#include <stddef.h>
#include <stdint.h>

#include "rectcal/core.h"

/* The largest image read or written: each side at most IMAGE_MAX_SIDE,
 * and at most IMAGE_MAX_PIXELS pixels (128 Mpx, 384 MB as RGB): a header
 * claiming more is refused before anything is allocated. */
#define IMAGE_MAX_SIDE 65535
#define IMAGE_MAX_PIXELS (1L << 27)

/* X(ENUM, name, message) */
#define IMAGE_STATUS_LIST(X)                                                   \
    X(IMAGE_OK, "ok", "success")                                               \
    X(IMAGE_ERR_ARGUMENT, "bad_argument",                                      \
      "invalid argument (null pointer, size, channel count or quality out "   \
      "of range)")                                                             \
    X(IMAGE_ERR_UNREADABLE, "unreadable_file",                                 \
      "the file cannot be opened or read; check the path and permissions")   \
    X(IMAGE_ERR_UNSUPPORTED, "unsupported_image",                              \
      "not a PNG, JPEG or PGM/PPM (P2, P3, P5, P6) image, or a kind of one "   \
      "that is not supported; convert it to 8-bit PNG")                        \
    X(IMAGE_ERR_TRUNCATED, "truncated_image",                                  \
      "the file ends before the image does; copy or capture it again")       \
    X(IMAGE_ERR_CORRUPT, "corrupt_image",                                      \
      "the file is damaged or not what its header says; re-save it")         \
    X(IMAGE_ERR_TOO_LARGE, "image_too_large",                                  \
      "the image is larger than 65535 pixels a side or 128 Mpx in all (or "   \
      "than the buffer given); scale it down")                                 \
    X(IMAGE_ERR_NO_MEMORY, "out_of_memory", "not enough memory for the image") \
    X(IMAGE_ERR_WRITE, "unwritable_file",                                      \
      "the file cannot be written; check the directory, permissions and "     \
      "free space")

#define IMAGE_STATUS_ENUM_(e, name, msg) e,
typedef enum { IMAGE_STATUS_LIST(IMAGE_STATUS_ENUM_) IMAGE_STATUS_COUNT } image_status_t;
#undef IMAGE_STATUS_ENUM_

/* Stable lower-case name ("truncated_image"), for JSON "status". */
const char *image_status_name(image_status_t s);
/* What it means and what to do. Never NULL. */
const char *image_status_str(image_status_t s);

/*
 * An image that owns its pixels (malloc). channels 1: gray; 3: RGB,
 * interleaved. Pixel (x, y), channel c is data[y * stride + x * channels + c].
 */
typedef struct {
    int width, height; /* pixels */
    int channels;      /* 1 or 3 */
    size_t stride;     /* bytes from one row to the next, >= width * channels */
    uint8_t *data;
} image_t;

/* Allocates a zeroed width x height image with stride width * channels.
 * IMAGE_ERR_TOO_LARGE past the limits above, IMAGE_ERR_ARGUMENT for
 * non-positive sizes or channels other than 1 and 3. */
image_status_t image_alloc(image_t *img, int width, int height, int channels);
/* Releases the pixels and zeroes the struct; safe on a zeroed struct. */
void image_free(image_t *img);

/* A librectcal view of a gray image (step 1). The view borrows the pixels. */
rectcal_image_t image_view(const image_t *gray);

/* File formats, for writing (reading sniffs the contents, not the name). */
typedef enum { IMAGE_FORMAT_PNG, IMAGE_FORMAT_JPEG, IMAGE_FORMAT_PNM } image_format_t;

/* The format a file name asks for: .png, .jpg/.jpeg, .pgm/.ppm/.pnm
 * (case-insensitive). Returns -1 when the extension is none of them. */
int image_format_from_name(image_format_t *fmt, const char *path);

/*
 * Reads an image file into gray (channels 1). On failure gray is zeroed
 * and err (when not NULL) holds "PATH: what went wrong".
 */
image_status_t image_read(image_t *gray, const char *path, char *err, size_t err_size);

/* The same from bytes in memory (any of the formats, sniffed). what names
 * the source in messages (e.g. a file name; NULL for "image"). */
image_status_t image_decode(image_t *gray, const uint8_t *bytes, size_t len, const char *what,
                            char *err, size_t err_size);

/*
 * JPEG in memory into caller memory (the daemon's MJPEG frames).
 * image_jpeg_size reads the header only. image_jpeg_decode_gray decodes
 * to 8-bit gray (the JPEG's Y channel; RGB JPEGs with BT.601 weights)
 * into dst: height rows of stride bytes (stride >= width; 0 means width),
 * dst_size >= (height - 1) * stride + width, else IMAGE_ERR_TOO_LARGE
 * (nothing decoded). MJPEG frames without Huffman tables (DHT) decode with
 * the standard tables. The output is the accurate integer IDCT's, the
 * same on every machine.
 */
image_status_t image_jpeg_size(int *width, int *height, const uint8_t *jpeg, size_t len,
                               char *err, size_t err_size);
image_status_t image_jpeg_decode_gray(uint8_t *dst, size_t dst_size, size_t stride, int *width,
                                      int *height, const uint8_t *jpeg, size_t len, char *err,
                                      size_t err_size);

/*
 * Writes img (gray or RGB) to path in fmt. quality 1..100 is used by JPEG
 * only (pass 0 for the default, 90). PNM writes P5 for gray and P6 for RGB.
 * The file is replaced atomically (atomic.h: temporary file, fsync,
 * rename, mode 0644), so a reader never sees half an image; on failure
 * nothing is left behind.
 */
image_status_t image_write(const char *path, image_format_t fmt, const image_t *img, int quality,
                           char *err, size_t err_size);
/* Encoders to memory: *out is malloc'd (free it), *out_len its size. */
image_status_t image_encode(uint8_t **out, size_t *out_len, image_format_t fmt, const image_t *img,
                            int quality, char *err, size_t err_size);

#endif /* RECTCAL_IMAGE_H */
