/*
 * cmd_undistort.c: `rectcal undistort CALIB.json IMAGE -o OUT`: the frame
 * as the ideal pinhole camera would have seen it, so a person can check
 * that straight lines came out straight (undistort.h).
 *
 * The calibration is the PREFIX.json that `rectcal solve -o` or rectcald
 * wrote (calfile.h); it is refused for frames of another size. The output
 * keeps the frame's size and camera matrix; it is gray (the input is read
 * as gray), and its format follows OUT's extension (.png, .jpg, .pgm, or
 * Netpbm's generic .pnm, which holds a gray P5 as well; .ppm, a colour
 * name, is refused).
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "calfile.h"
#include "cli.h"
#include "commands.h"
#include "image.h"
#include "tool_exit.h"
#include "undistort.h"

static const cli_cmd_t cmd = {"undistort", NULL};

static void help(void)
{
    printf("usage: rectcal undistort CALIB.json IMAGE -o OUT.png [--fill G] [--quality Q]\n"
           "\n"
           "Writes IMAGE as the ideal (distortion-free) camera would have seen it, with\n"
           "the same size and camera matrix, so straight lines in the scene are straight.\n"
           "CALIB.json is the PREFIX.json of `rectcal solve -o PREFIX` (or rectcald); it\n"
           "must be for frames of IMAGE's size. The output is gray; its format follows\n"
           "OUT's extension (.png, .jpg/.jpeg, .pgm or .pnm: binary PGM, P5); .ppm is a\n"
           "colour name and is refused.\n"
           "\n"
           "  -o OUT        the output image (required)\n"
           "  --fill G      gray level 0..255 where the frame has no source pixel (the\n"
           "                corners of a pincushion lens); default 0\n"
           "  --quality Q   JPEG quality 1..100; default 90\n"
           "  --help        this text\n"
           "\n"
           "Prints one JSON object on stdout; exit 0 on success, 2 on bad usage, an\n"
           "unreadable file, or a calibration for another frame size.\n");
}

int cmd_undistort(int argc, char **argv)
{
    const char *calib_path = NULL, *image_path = NULL, *out_path = NULL;
    long fill = 0, quality = 0, outside = 0;
    calfile_calib_t cal;
    image_t in, out;
    image_format_t fmt;
    image_status_t st;
    char msg[1024];
    json_writer_t w;
    int rc;
    const char *pos[2] = {NULL, NULL}, *fill_s = NULL, *quality_s = NULL;
    const cli_opt_t opts[] = {{"-o", "--output", &out_path, "an output image name"},
                              {"--fill", NULL, &fill_s, "a gray level from 0 to 255"},
                              {"--quality", NULL, &quality_s, "a JPEG quality from 1 to 100"}};
    cli_args_t args = {opts, 3, NULL, NULL, pos, 2, "one calibration and one image", 0, help,
                       "rectcal undistort CALIB.json IMAGE -o OUT [--fill G] [--quality Q]"};

    if ((rc = cli_scan(&cmd, &args, argc, argv)) >= 0)
        return rc;
    calib_path = pos[0];
    image_path = pos[1];
    if (fill_s && !cli_parse_int(fill_s, 0, 255, &fill))
        return cli_usage_error(&cmd, "--fill needs a gray level from 0 to 255; got '%s'", fill_s);
    if (quality_s && !cli_parse_int(quality_s, 1, 100, &quality))
        return cli_usage_error(&cmd, "--quality needs a JPEG quality from 1 to 100; got '%s'",
                               quality_s);
    if (!calib_path || !image_path)
        return cli_usage_error(&cmd, "give a calibration (PREFIX.json) and an image");
    if (!out_path)
        return cli_usage_error(&cmd, "no output given: -o OUT.png");
    {
        const char *dot = strrchr(out_path, '.');
        /* image_format_from_name also takes .ppm, but the output is gray:
         * a PGM under a .ppm name would claim a colour file. .pnm is
         * Netpbm's name for any of them, so a P5 gray file under it is right. */
        if (image_format_from_name(&fmt, out_path) != 0 ||
            (fmt == IMAGE_FORMAT_PNM && strcasecmp(dot, ".ppm") == 0))
            return cli_usage_error(&cmd,
                                   "'%s': the output is gray and must end in .png, .jpg, .jpeg, "
                                   ".pgm or .pnm (.ppm is for colour)",
                                   out_path);
    }

    rc = calfile_read_json(&cal, calib_path, msg, sizeof(msg));
    if (rc == -EINVAL)
        return cli_error(&cmd, "parse_error", msg, calib_path, 0, EXIT_USAGE);
    if (rc)
        return cli_error(&cmd, "io_error", msg, calib_path, 0, EXIT_USAGE);

    st = image_read(&in, image_path, msg, sizeof(msg));
    if (st != IMAGE_OK)
        return cli_error(&cmd, image_status_name(st), msg, image_path, 0, EXIT_USAGE);
    if (calfile_check_size(&cal, calib_path, image_path, in.width, in.height, msg, sizeof(msg))) {
        image_free(&in);
        return cli_error(&cmd, "size_mismatch", msg, image_path, 0, EXIT_USAGE);
    }

    fprintf(stderr, "rectcal undistort: %s (%dx%d) with %s\n", image_path, in.width, in.height,
            calib_path);
    st = undistort_gray(&out, &outside, &in, &cal.cam, &cal.dist, (uint8_t)fill);
    image_free(&in);
    if (st != IMAGE_OK)
        return cli_error(&cmd, image_status_name(st), image_status_str(st), NULL, 0, EXIT_USAGE);
    st = image_write(out_path, fmt, &out, (int)quality, msg, sizeof(msg));
    image_free(&out);
    if (st != IMAGE_OK)
        return cli_error(&cmd, image_status_name(st), msg, out_path, 0, EXIT_USAGE);

    json_init(&w, stdout, 1);
    json_begin_object(&w);
    json_kv_str(&w, "status", "ok");
    json_kv_str(&w, "message", "undistorted");
    json_kv_str(&w, "calibration", calib_path);
    json_kv_str(&w, "input", image_path);
    json_kv_str(&w, "output", out_path);
    json_key(&w, "image");
    json_begin_array(&w);
    json_int(&w, cal.width);
    json_int(&w, cal.height);
    json_end_array(&w);
    json_kv_int(&w, "outside_px", outside);
    json_end_object(&w);
    return cli_finish(&w, EXIT_OK);
}
