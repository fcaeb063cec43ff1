/*
 * cmd_render.c: `rectcal render SCENE [-o DIR]`: frames of the scene's
 * rectangle through the exact camera and distortion model, plus a truth
 * file (tools/common/render.h; settings in the scene's "render" object,
 * README.md "Renderer").
 *
 * Writes DIR/<view name>.<png|jpg|pgm> per view and DIR/truth.json, each
 * atomically; DIR (default ".") is created when its parent exists. The
 * frames are a pure function of the scene file (and --seed): the same
 * bytes on every run. stdout gets one JSON object; progress goes to stderr.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "cli.h"
#include "commands.h"
#include "image.h"
#include "render.h"
#include "scene_json.h"
#include "tool_exit.h"

static const cli_cmd_t cmd = {"render", NULL};

static void help(void)
{
    printf("usage: rectcal render SCENE.json [-o DIR] [--seed N]\n"
           "\n"
           "Renders each view of a scene file (camera, k, rectangle, views; see README.md,\n"
           "\"Scene file\") through the exact camera and distortion model, with the image\n"
           "settings of its \"render\" object (target, level, contrast, blur_px, noise,\n"
           "vignetting, corner_radius, border, margin, background, clutter, format,\n"
           "jpeg_quality, ...; README.md, \"Renderer\").\n"
           "\n"
           "  -o DIR      write DIR/<view name>.png (or .jpg, .pgm) and DIR/truth.json\n"
           "              (default: the current directory; DIR is created if missing)\n"
           "  --seed N    image noise seed (0 .. 2^53) instead of the scene's\n"
           "  --help      this text\n"
           "\n"
           "truth.json holds the scene's keys, the effective render settings and per view\n"
           "the true distorted vertices A-D and the pose. The same scene gives the same\n"
           "bytes on every run. Prints one JSON object on stdout; exit 0 on success, 2 on\n"
           "bad usage, a bad scene file or an unwritable output.\n");
}

static const char *extension(image_format_t f)
{
    return f == IMAGE_FORMAT_JPEG ? "jpg" : f == IMAGE_FORMAT_PNM ? "pgm" : "png";
}

static double seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int cmd_render(int argc, char **argv)
{
    const char *scene_path = NULL, *dir = ".";
    char *files[SCENE_MAX_VIEWS] = {0};
    char err[OBS_PATH_MAX + 256], truth[OBS_PATH_MAX + 16];
    scene_file_t sf;
    render_params_t p;
    json_writer_t w;
    int i, rc, line = 0, seed_given;
    uint64_t seed = 0;
    struct stat stt;

    if ((rc = cli_scan_scene_args(&cmd, &scene_path, &dir, "a directory", &seed_given, &seed, help,
                                  "rectcal render SCENE.json [-o DIR] [--seed N]", argc,
                                  argv)) >= 0)
        return rc;
    if (strlen(dir) >= OBS_PATH_MAX)
        return cli_usage_error(&cmd, "the output directory's path is too long");
    if ((rc = cli_load_scene(&cmd, &sf, scene_path)) >= 0)
        return rc;
    rc = EXIT_OK;
    if (render_params_from_json(&p, json_get(sf.root, "render"), &sf.scene, scene_path, err,
                                sizeof(err), &line) != RENDER_OK) {
        rc = cli_error(&cmd, "parse_error", err, scene_path, line, EXIT_USAGE);
        goto free_scene;
    }
    if (seed_given) {
        p.has_seed = 1;
        p.seed = seed;
    }
    if (stat(dir, &stt) != 0) {
        if (mkdir(dir, 0777) != 0) {
            int e = errno;
            snprintf(err, sizeof(err), "cannot create the output directory %s: %s%s", dir,
                     strerror(e),
                     e == ENOENT ? "; its parent directory must exist (render creates "
                                       "one level)"
                                     : "");
            rc = cli_error(&cmd, "io_error", err, dir, 0, EXIT_USAGE);
            goto free_scene;
        }
    } else if (!S_ISDIR(stt.st_mode)) {
        snprintf(err, sizeof(err), "%s is not a directory; -o names a directory", dir);
        rc = cli_error(&cmd, "io_error", err, dir, 0, EXIT_USAGE);
        goto free_scene;
    }

    for (i = 0; i < sf.scene.n_views; i++) {
        image_t frame;
        render_status_t st;
        double t0 = seconds();
        size_t n = strlen(dir) + strlen(sf.names[i]) + 8;
        files[i] = malloc(n);
        if (!files[i]) {
            rc = cli_error(&cmd, "io_error", "out of memory", NULL, 0, EXIT_USAGE);
            goto free_files;
        }
        snprintf(files[i], n, "%s%s%s.%s", dir, dir[strlen(dir) - 1] == '/' ? "" : "/",
                 sf.names[i], extension(p.format));
        st = render_view(&frame, &sf.scene, i, &p, err, sizeof(err));
        if (st != RENDER_OK) {
            char msg[sizeof(err) + OBS_PATH_MAX + 16];
            snprintf(msg, sizeof(msg), "%s: %s", scene_path, err);
            rc = cli_error(&cmd, st == RENDER_ERR_SCENE ? "bad_scene" : "io_error", msg,
                           scene_path, 0, EXIT_USAGE);
            goto free_files;
        }
        if (image_write(files[i], p.format, &frame, p.jpeg_quality, err, sizeof(err)) !=
            IMAGE_OK) {
            image_free(&frame);
            rc = cli_error(&cmd, "io_error", err, files[i], 0, EXIT_USAGE);
            goto free_files;
        }
        image_free(&frame);
        fprintf(stderr, "rectcal render: view %s (%d of %d) -> %s, %.2f s\n", sf.names[i], i + 1,
                sf.scene.n_views, files[i], seconds() - t0);
    }
    snprintf(truth, sizeof(truth), "%s%struth.json", dir, dir[strlen(dir) - 1] == '/' ? "" : "/");
    {
        const char *fp[SCENE_MAX_VIEWS];
        for (i = 0; i < sf.scene.n_views; i++) {
            /* The truth names files relative to its own directory. */
            const char *slash = strrchr(files[i], '/');
            fp[i] = slash ? slash + 1 : files[i];
        }
        if (render_write_truth(truth, &sf.scene, &p, (const char(*)[OBS_NAME_MAX])sf.names, fp,
                               err, sizeof(err)) !=
            RENDER_OK) {
            rc = cli_error(&cmd, "io_error", err, truth, 0, EXIT_USAGE);
            goto free_files;
        }
    }
    fprintf(stderr, "rectcal render: truth -> %s\n", truth);

    json_init(&w, stdout, 1);
    json_begin_object(&w);
    json_kv_str(&w, "status", "ok");
    snprintf(err, sizeof(err), "rendered %d view%s", sf.scene.n_views,
             sf.scene.n_views == 1 ? "" : "s");
    json_kv_str(&w, "message", err);
    json_key(&w, "files");
    json_begin_array(&w);
    for (i = 0; i < sf.scene.n_views; i++)
        json_str(&w, files[i]);
    json_end_array(&w);
    json_kv_str(&w, "truth", truth);
    json_key(&w, "views");
    json_begin_array(&w);
    for (i = 0; i < sf.scene.n_views; i++) {
        json_begin_object(&w);
        json_kv_str(&w, "name", sf.names[i]);
        json_kv_str(&w, "file", files[i]);
        json_kv_bool(&w, "in_view", render_rectangle_in_view(&sf.scene, i, 0.0));
        json_end_object(&w);
    }
    json_end_array(&w);
    json_key(&w, "image");
    json_begin_array(&w);
    json_int(&w, sf.scene.width);
    json_int(&w, sf.scene.height);
    json_end_array(&w);
    json_kv_int(&w, "seed", (long long)(p.has_seed ? p.seed : sf.scene.seed));
    json_end_object(&w);
    rc = cli_finish(&w, EXIT_OK);

free_files:
    for (i = 0; i < SCENE_MAX_VIEWS; i++)
        free(files[i]);
free_scene:
    scene_file_free(&sf);
    return rc;
}
