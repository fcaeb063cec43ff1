/*
 * cmd_undistort.c: `rectcal undistort CALIB.json IMAGE -o OUT`: the frame
 * as the ideal pinhole camera would have seen it, so a person can check
 * that straight lines came out straight (undistort.h).
 *
 * The calibration is the PREFIX.json that `rectcal solve -o` or rectcald
 * wrote (calfile.h); it is refused for frames of another size. The output
 * keeps the frame's size and camera matrix; it is gray (the input is read
 * as gray), and its format follows OUT's extension (.png, .jpg, .pgm).
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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
           "OUT's extension (.png, .jpg/.jpeg, .pgm).\n"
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
    int i, rc;

    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            help();
            return EXIT_OK;
        } else if (strcmp(a, "-o") == 0 || strcmp(a, "--output") == 0) {
            if (!(out_path = cli_value(argc, argv, &i)) || !*out_path)
                return cli_usage_error(&cmd, "%s needs an output image name", a);
        } else if (strcmp(a, "--fill") == 0) {
            if (!cli_parse_int(cli_value(argc, argv, &i), 0, 255, &fill))
                return cli_usage_error(&cmd, "--fill needs a gray level from 0 to 255");
        } else if (strcmp(a, "--quality") == 0) {
            if (!cli_parse_int(cli_value(argc, argv, &i), 1, 100, &quality))
                return cli_usage_error(&cmd, "--quality needs a JPEG quality from 1 to 100");
        } else if (a[0] == '-' && a[1]) {
            return cli_usage_error(&cmd, "unknown option '%s'", a);
        } else if (!calib_path) {
            calib_path = a;
        } else if (!image_path) {
            image_path = a;
        } else {
            return cli_usage_error(&cmd, "one calibration and one image; '%s' is a third", a);
        }
    }
    if (!calib_path || !image_path)
        return cli_usage_error(&cmd, "give a calibration (PREFIX.json) and an image");
    if (!out_path)
        return cli_usage_error(&cmd, "no output given: -o OUT.png");
    if (image_format_from_name(&fmt, out_path) != 0)
        return cli_usage_error(&cmd, "'%s': the output must end in .png, .jpg, .jpeg or .pgm",
                               out_path);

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
