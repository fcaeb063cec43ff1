/*
 * cmd_simulate.c: `rectcal simulate SCENE -o OUT`: observation files from
 * a scene file (DESIGN.md), so users and tests can make their own views.
 *
 * The points are sampled by scene_sample_view (tools/common/scene.h): each
 * side from its first vertex to its second, vertices included, distorted
 * with the scene's k, plus the scene's noise drawn from one PRNG seeded
 * with the scene's seed, views in order. The output is therefore a pure
 * function of the scene file (and --seed): the same bytes on every run and
 * machine, whether the views go to one file or one file per view.
 *
 * Output (-o is required):
 *   -o PREFIX     one file PREFIX.obs with every view (PREFIX may already
 *                 end in .obs);
 *   -o DIR/       (a trailing slash, or an existing directory) one file per
 *                 view, DIR/<name>.obs, named after the view ("1", "2", ...
 *                 or the scene's "name").
 * Files are written atomically (atomic.h). stdout gets one JSON object.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "atomic.h"
#include "cli.h"
#include "commands.h"
#include "obs.h"
#include "scene_json.h"
#include "tool_exit.h"

static const cli_cmd_t cmd = {"simulate", NULL};

static void help(void)
{
    printf("usage: rectcal simulate SCENE.json -o PREFIX|DIR/ [--seed N]\n"
           "\n"
           "Writes observation files (rectcal-obs 1) sampled from a scene file: the\n"
           "camera, its distortion, the rectangle, the views as angles and translations,\n"
           "points per side, noise and seed (see README.md, \"Scene file\").\n"
           "\n"
           "  -o PREFIX   write every view to PREFIX.obs\n"
           "  -o DIR/     write one file per view, DIR/<view name>.obs (DIR must exist)\n"
           "  --seed N    use seed N (0 .. 2^53) instead of the scene's\n"
           "  --help      this text\n"
           "\n"
           "The same scene and seed give the same bytes on every run. Prints one JSON\n"
           "object on stdout; exit 0 on success, 2 on bad usage or a bad scene file.\n");
}

typedef struct {
    int width, height;
    const rectcal_view_t *views;
    const char *const *names;
    int n_views;
    const char *comment;
} obs_job_t;

static int write_obs(FILE *out, void *ctx)
{
    const obs_job_t *j = ctx;
    return obs_write(out, j->width, j->height, j->views, j->names, j->n_views, j->comment);
}

static int is_directory_target(const char *out)
{
    struct stat st;
    size_t n = strlen(out);
    return (n > 0 && out[n - 1] == '/') || (stat(out, &st) == 0 && S_ISDIR(st.st_mode));
}

/* Writes one file; on failure prints the JSON error and returns its exit code. */
static int write_one(const char *path, obs_job_t *job)
{
    atomic_step_t step;
    int r = atomic_write_file(path, write_obs, job, &step);
    if (r < 0) {
        char msg[OBS_PATH_MAX + 256];
        atomic_error_message(msg, sizeof(msg), path, step, r);
        return cli_error(&cmd, "io_error", msg, path, 0, EXIT_USAGE);
    }
    return EXIT_OK;
}

int cmd_simulate(int argc, char **argv)
{
    const char *scene_path = NULL, *out = NULL, *names[SCENE_MAX_VIEWS];
    scene_file_t sf;
    scene_t *s;
    scene_rng_t rng;
    rectcal_view_t views[SCENE_MAX_VIEWS];
    double *pts = NULL;
    char comment[256], path[OBS_PATH_MAX + OBS_NAME_MAX + 8];
    char **files = NULL;
    int i, n_files = 0, rc, per_view, seed_given;
    uint64_t seed = 0;
    json_writer_t w;

    if ((rc = cli_scan_scene_args(&cmd, &scene_path, &out, "a PREFIX or DIR/", &seed_given, &seed,
                                  help, "rectcal simulate SCENE.json -o PREFIX|DIR/ [--seed N]",
                                  argc, argv)) >= 0)
        return rc;
    if (!out)
        return cli_usage_error(&cmd, "no output given: -o PREFIX (one file) or -o DIR/ (one "
                                    "file per view)");
    if (strlen(out) >= OBS_PATH_MAX)
        return cli_usage_error(&cmd, "the output path is too long");
    if ((rc = cli_load_scene(&cmd, &sf, scene_path)) >= 0)
        return rc;
    rc = EXIT_OK;
    s = &sf.scene;
    if (seed_given)
        s->seed = seed;
    scene_file_name_ptrs(names, &sf);

    pts = malloc((size_t)s->n_views * 8 * (size_t)s->points_per_side * sizeof(*pts));
    if (!pts) {
        rc = cli_error(&cmd, "io_error", "out of memory for the points", NULL, 0, EXIT_USAGE);
        goto free_scene;
    }
    scene_rng_seed(&rng, s->seed);
    for (i = 0; i < s->n_views; i++) {
        rectcal_status_t st = scene_sample_view(&views[i], pts + (size_t)i * 8 * s->points_per_side,
                                                s, i, &rng);
        if (st != RECTCAL_OK) {
            char msg[OBS_PATH_MAX + 256];
            snprintf(msg, sizeof(msg), "%s: view %s: %s", scene_path, names[i],
                     st == RECTCAL_ERR_ARGUMENT
                         ? "part of the rectangle is behind the camera; move it further away "
                           "(increase T[2]) or tilt it less"
                         : "a point cannot be distorted with this k (outside the domain where the "
                           "correction is invertible); use a smaller |k| or keep the rectangle "
                           "nearer the image centre");
            rc = cli_error(&cmd, "bad_scene", msg, scene_path, 0, EXIT_USAGE);
            goto free_pts;
        }
    }
    snprintf(comment, sizeof(comment),
             "simulated by rectcal simulate: %d views, %d points per side, noise %s %.17g px, "
             "seed %llu",
             s->n_views, s->points_per_side,
             s->noise == SCENE_NOISE_UNIFORM ? "uniform +-"
                                             : s->noise == SCENE_NOISE_GAUSSIAN ? "gaussian sigma"
                                                                                : "none",
             s->noise_px, (unsigned long long)s->seed);

    per_view = is_directory_target(out);
    files = calloc((size_t)s->n_views, sizeof(*files));
    if (!files) {
        rc = cli_error(&cmd, "io_error", "out of memory", NULL, 0, EXIT_USAGE);
        goto free_pts;
    }
    for (i = 0; i < (per_view ? s->n_views : 1); i++) {
        obs_job_t job;
        size_t n = strlen(out);
        job.width = s->width;
        job.height = s->height;
        job.comment = comment;
        if (per_view) {
            job.views = &views[i];
            job.names = &names[i];
            job.n_views = 1;
            snprintf(path, sizeof(path), "%s%s%s.obs", out, out[n - 1] == '/' ? "" : "/",
                     names[i]);
        } else {
            job.views = views;
            job.names = names;
            job.n_views = s->n_views;
            snprintf(path, sizeof(path), "%s%s", out,
                     n > 4 && strcmp(out + n - 4, ".obs") == 0 ? "" : ".obs");
        }
        fprintf(stderr, "rectcal simulate: writing %s\n", path);
        rc = write_one(path, &job);
        if (rc != EXIT_OK)
            goto free_files;
        files[n_files] = malloc(strlen(path) + 1);
        if (files[n_files])
            strcpy(files[n_files++], path);
    }

    json_init(&w, stdout, 1);
    json_begin_object(&w);
    json_kv_str(&w, "status", "ok");
    snprintf(comment, sizeof(comment), "wrote %d views to %d file%s", s->n_views, n_files,
             n_files == 1 ? "" : "s");
    json_kv_str(&w, "message", comment);
    json_key(&w, "files");
    json_begin_array(&w);
    for (i = 0; i < n_files; i++)
        json_str(&w, files[i]);
    json_end_array(&w);
    json_key(&w, "views");
    json_begin_array(&w);
    for (i = 0; i < s->n_views; i++)
        json_str(&w, names[i]);
    json_end_array(&w);
    json_key(&w, "image");
    json_begin_array(&w);
    json_int(&w, s->width);
    json_int(&w, s->height);
    json_end_array(&w);
    json_kv_int(&w, "points_per_side", s->points_per_side);
    json_kv_int(&w, "seed", (long long)s->seed);
    json_end_object(&w);
    rc = cli_finish(&w, EXIT_OK);

free_files:
    for (i = 0; i < n_files; i++)
        free(files[i]);
    free(files);
free_pts:
    free(pts);
free_scene:
    scene_file_free(&sf);
    return rc;
}
