/*
 * cmd_detect.c: `rectcal detect IMAGE [--overlay OUT.png] [--obs OUT.obs]`:
 * finds the rectangle in one saved frame (rectcal/detect.h) and prints the
 * quad, the points per side and the scores as one JSON object; the overlay
 * shows what was found, the observation file feeds `rectcal solve`.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "atomic.h"
#include "cli.h"
#include "commands.h"
#include "detect_cli.h"
#include "detect_io.h"
#include "obs.h"
#include "tool_exit.h"

static const cli_cmd_t cmd = {"detect", NULL};

static void help(void)
{
    printf("usage: rectcal detect IMAGE [--overlay OUT.png] [--obs OUT.obs] [options]\n"
           "\n"
           "Finds the rectangle (a sheet of paper, a screen, the inner edge of a printed\n"
           "frame) in IMAGE (PNG, JPEG, PGM/PPM) and measures sub-pixel points along its\n"
           "four sides. Vertices are labelled A, B, C, D clockwise on screen, AB being the\n"
           "longer pair of sides in the image.\n"
           "\n"
           "  --overlay OUT   draw the quad, the edge points and the labels over the frame\n"
           "                  (.png, .jpg or .pgm by the name)\n"
           "  --obs OUT.obs   write the points as an observation file for `rectcal solve`\n"
           "                  (only when the rectangle was found)\n" DETECT_CLI_HELP
           "  --help          this text\n"
           "\n"
           "Prints one JSON object: status (ok, not_found, multiple_candidates, cut_by_border,\n"
           "blurred, or an input error), message, detail, quad, points per side, sides,\n"
           "score. Exit 0 when found, 4 when no usable rectangle was found, 2 on bad usage\n"
           "or an unreadable image.\n");
}

/* The observation file, replaced atomically (atomic.h). */
typedef struct {
    const detect_io_frame_t *f;
    const char *image_path;
} obs_ctx_t;

static int obs_writer(FILE *out, void *ctx)
{
    const obs_ctx_t *c = ctx;
    char name[OBS_NAME_MAX], comment[1200];
    const char *names[1];
    detect_io_view_name(name, c->image_path);
    names[0] = name;
    snprintf(comment, sizeof(comment), "rectcal detect %s", c->image_path);
    return obs_write(out, c->f->gray.width, c->f->gray.height, &c->f->det.view, names, 1, comment);
}

static int write_obs(const char *path, const char *image_path, const detect_io_frame_t *f,
                     char *msg, size_t msg_size)
{
    obs_ctx_t ctx;
    atomic_step_t failed = ATOMIC_STEP_NONE;
    int rc;
    ctx.f = f;
    ctx.image_path = image_path;
    rc = atomic_write_file(path, obs_writer, &ctx, &failed);
    if (rc)
        atomic_error_message(msg, msg_size, path, failed, rc);
    return rc;
}

int cmd_detect(int argc, char **argv)
{
    const char *image_path = NULL, *overlay_path = NULL, *obs_path = NULL;
    rectcal_detect_params_t p = rectcal_detect_params_default();
    detect_io_frame_t *f;
    image_format_t fmt;
    image_status_t st;
    json_writer_t w;
    char msg[1024];
    int rc, exit_code;
    const cli_opt_t opts[] = {{"--overlay", NULL, &overlay_path, "an output image name"},
                              {"--obs", NULL, &obs_path, "an output file name"}};
    cli_args_t args = {opts, 2, detect_cli_option, &p, &image_path, 1, "one image at a time", 0, help,
                       "rectcal detect IMAGE [--overlay OUT.png] [--obs OUT.obs] [options]"};

    if ((rc = cli_scan(&cmd, &args, argc, argv)) >= 0)
        return rc;
    if (overlay_path && image_format_from_name(&fmt, overlay_path) != 0)
        return cli_usage_error(&cmd, "'%s': the overlay must end in .png, .jpg or .pgm",
                               overlay_path);
    if (!image_path)
        return cli_usage_error(&cmd, "give an image (PNG, JPEG or PGM)");

    f = malloc(sizeof(*f));
    if (!f)
        return cli_error(&cmd, "out_of_memory", "not enough memory", NULL, 0, EXIT_USAGE);
    st = detect_io_frame(f, image_path, &p, msg, sizeof(msg));
    if (st != IMAGE_OK) {
        free(f);
        return cli_error(&cmd, image_status_name(st), msg, image_path, 0, EXIT_USAGE);
    }
    if (detect_cli_roi_outside(&p, f->gray.width, f->gray.height, msg, sizeof(msg))) {
        detect_io_frame_free(f);
        free(f);
        return cli_usage_error(&cmd, "%s: %s", image_path, msg);
    }
    fprintf(stderr, "rectcal detect: %s (%dx%d): %s%s%s\n", image_path, f->gray.width,
            f->gray.height, rectcal_status_name(f->det.status), f->det.detail[0] ? ": " : "",
            f->det.detail);

    if (overlay_path) {
        image_t canvas;
        rectcal_image_t view = image_view(&f->gray);
        image_format_from_name(&fmt, overlay_path);
        st = detect_io_overlay(&canvas, &view, &f->det);
        if (st == IMAGE_OK) {
            st = image_write(overlay_path, fmt, &canvas, 0, msg, sizeof(msg));
            image_free(&canvas);
        } else {
            snprintf(msg, sizeof(msg), "%s: %s", overlay_path, image_status_str(st));
        }
        if (st != IMAGE_OK) {
            detect_io_frame_free(f);
            free(f);
            return cli_error(&cmd, image_status_name(st), msg, overlay_path, 0, EXIT_USAGE);
        }
    }
    if (obs_path && f->det.status == RECTCAL_OK) {
        if (write_obs(obs_path, image_path, f, msg, sizeof(msg)) != 0) {
            detect_io_frame_free(f);
            free(f);
            return cli_error(&cmd, "io_error", msg, obs_path, 0, EXIT_USAGE);
        }
    } else if (obs_path) {
        fprintf(stderr, "rectcal detect: %s not written: no rectangle to write\n", obs_path);
    }

    json_init(&w, stdout, 1);
    json_begin_object(&w);
    detect_io_write_json(&w, &f->det);
    json_kv_str(&w, "file", image_path);
    json_key(&w, "image");
    json_begin_array(&w);
    json_int(&w, f->gray.width);
    json_int(&w, f->gray.height);
    json_end_array(&w);
    if (overlay_path)
        json_kv_str(&w, "overlay", overlay_path);
    if (obs_path && f->det.status == RECTCAL_OK)
        json_kv_str(&w, "obs", obs_path);
    json_end_object(&w);
    exit_code = tool_exit_for_status(f->det.status);
    detect_io_frame_free(f);
    free(f);
    return cli_finish(&w, exit_code);
}
