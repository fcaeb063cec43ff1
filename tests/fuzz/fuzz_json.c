/*
 * fuzz_json.c: the JSON reader (tools/common/json.c) and what reads JSON
 * documents through it: the scene file (scene_json.c), the renderer's
 * "render" settings (render.c) and a calibration read back
 * (calfile_read_json, as rectcal undistort and the daemon do).
 *
 * Input: the document's bytes (NUL bytes and invalid UTF-8 included).
 * What must hold:
 *   - json_parse returns a tree or NULL with "line N: what" in err;
 *   - scene_file_parse returns OK or PARSE with a message that names the
 *     document; on OK the scene is within the documented ranges and
 *     writing it (scene_json_write_members) and reading that back gives
 *     the same scene, bit for bit, and the same view names;
 *   - the "render" settings are read or refused with a message, and the
 *     settings written back (render_params_write_json) read back too;
 *   - calfile_read_json returns 0 with finite intrinsics and a positive
 *     size, or -EINVAL / -errno with a message naming the file.
 */
#define _GNU_SOURCE 1 /* memfd_create */
#include <errno.h>
#include <math.h>
#include <sys/mman.h>
#include <unistd.h>

#include "calfile.h"
#include "fuzz.h"
#include "json.h"
#include "render.h"
#include "scene_json.h"

static int memfd = -1;
static char path[64];

static void write_scene(char **text, size_t *len, const scene_file_t *sf, const render_params_t *rp)
{
    FILE *out = open_memstream(text, len);
    json_writer_t w;
    if (!out) {
        *text = NULL;
        return;
    }
    json_init(&w, out, 1);
    json_begin_object(&w);
    scene_json_write_members(&w, &sf->scene, sf->names);
    if (rp) {
        json_key(&w, "render");
        json_begin_object(&w);
        render_params_write_json(&w, rp, &sf->scene);
        json_end_object(&w);
    }
    json_end_object(&w);
    FUZZ_CHECK(json_finish(&w) == 0);
    fclose(out);
}

static void check_same_scene(const scene_file_t *a, const scene_file_t *b)
{
    const scene_t *x = &a->scene, *y = &b->scene;
    int i;
    FUZZ_CHECK(memcmp(&x->cam, &y->cam, sizeof(x->cam)) == 0);
    FUZZ_CHECK(x->width == y->width && x->height == y->height);
    FUZZ_CHECK(x->dist.n == y->dist.n);
    FUZZ_CHECK(memcmp(x->dist.k, y->dist.k, sizeof(double) * (size_t)x->dist.n) == 0);
    FUZZ_CHECK(x->ab == y->ab && x->bc == y->bc && x->n_views == y->n_views);
    for (i = 0; i < x->n_views; i++) {
        FUZZ_CHECK(memcmp(x->angles_deg[i], y->angles_deg[i], sizeof(x->angles_deg[i])) == 0);
        FUZZ_CHECK(memcmp(x->T[i], y->T[i], sizeof(x->T[i])) == 0);
        FUZZ_CHECK(strcmp(a->names[i], b->names[i]) == 0);
    }
    FUZZ_CHECK(x->points_per_side == y->points_per_side && x->noise == y->noise);
    FUZZ_CHECK(x->noise_px == y->noise_px && x->seed == y->seed && x->inverse == y->inverse);
}

static void check_scene(const uint8_t *data, size_t size)
{
    static scene_file_t sf, back;
    render_params_t rp;
    char err[512], *text = NULL;
    size_t len = 0;
    int have_rp = 0, line = 0;

    if (scene_file_parse(&sf, (const char *)data, size, "doc.json") != SCENE_FILE_OK) {
        FUZZ_CHECK(sf.root == NULL);
        FUZZ_CHECK(strncmp(sf.err, "doc.json", 8) == 0);
        scene_file_free(&sf);
        return;
    }
    FUZZ_CHECK(sf.root != NULL);
    FUZZ_CHECK(sf.scene.n_views >= 1 && sf.scene.n_views <= SCENE_MAX_VIEWS);
    FUZZ_CHECK(sf.scene.width > 0 && sf.scene.height > 0);
    FUZZ_CHECK(sf.scene.points_per_side >= 2 &&
               sf.scene.points_per_side <= SCENE_MAX_POINTS_PER_SIDE);
    FUZZ_CHECK(isfinite(sf.scene.cam.fx) && sf.scene.cam.fx > 0 && isfinite(sf.scene.cam.fy));
    FUZZ_CHECK(sf.scene.dist.n >= 0 && sf.scene.dist.n <= RECTCAL_MAX_RADIAL);

    render_params_default(&rp);
    err[0] = '\0';
    if (render_params_from_json(&rp, json_get(sf.root, "render"), &sf.scene, "doc.json", err,
                                sizeof(err), &line) == RENDER_OK)
        have_rp = 1;
    else
        FUZZ_CHECK(strncmp(err, "doc.json", 8) == 0);

    write_scene(&text, &len, &sf, have_rp ? &rp : NULL);
    if (text) {
        if (scene_file_parse(&back, text, len, "written") != SCENE_FILE_OK) {
            fprintf(stderr, "written scene does not read back: %s\n%s", back.err, text);
            FUZZ_CHECK(!"scene round trip");
        }
        check_same_scene(&sf, &back);
        if (have_rp) {
            render_params_t rp2;
            render_params_default(&rp2);
            if (render_params_from_json(&rp2, json_get(back.root, "render"), &back.scene,
                                        "written", err, sizeof(err), &line) != RENDER_OK) {
                fprintf(stderr, "written render settings do not read back: %s\n%s", err, text);
                FUZZ_CHECK(!"render settings round trip");
            }
        }
        scene_file_free(&back);
        free(text);
    }
    scene_file_free(&sf);
}

static void check_calfile(const uint8_t *data, size_t size)
{
    calfile_calib_t cal;
    char msg[1024];
    int rc;
    if (memfd < 0) {
        memfd = memfd_create("fuzz-calib.json", 0);
        if (memfd < 0)
            return;
        snprintf(path, sizeof(path), "/proc/self/fd/%d", memfd);
    }
    if (ftruncate(memfd, 0) != 0 || pwrite(memfd, data, size, 0) != (ssize_t)size)
        return;
    msg[0] = '\0';
    rc = calfile_read_json(&cal, path, msg, sizeof(msg));
    if (rc == 0) {
        FUZZ_CHECK(cal.width > 0 && cal.height > 0);
        FUZZ_CHECK(isfinite(cal.cam.fx) && isfinite(cal.cam.fy) && isfinite(cal.cam.u0) &&
                   isfinite(cal.cam.v0) && isfinite(cal.lambda));
        FUZZ_CHECK(cal.dist.n >= 0 && cal.dist.n <= RECTCAL_MAX_RADIAL);
        FUZZ_CHECK(isfinite(cal.dist.k[0]) && isfinite(cal.dist.k[1]));
        FUZZ_CHECK(memchr(cal.camera_name, 0, sizeof(cal.camera_name)) != NULL);
        FUZZ_CHECK(memchr(cal.source, 0, sizeof(cal.source)) != NULL);
    } else {
        FUZZ_CHECK(rc < 0);
        FUZZ_CHECK(strstr(msg, path) != NULL);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char err[256];
    json_value_t *v;

    err[0] = '\0';
    v = json_parse((const char *)data, size, err, sizeof(err));
    if (!v)
        FUZZ_CHECK(strncmp(err, "line ", 5) == 0);
    json_free(v);
    check_scene(data, size);
    check_calfile(data, size);
    return 0;
}
