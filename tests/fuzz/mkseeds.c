/*
 * mkseeds.c: writes the binary seed corpora of the fuzz harnesses
 * (tests/fuzz/corpus/<harness>/), deterministically, from the project's
 * own scenes, renderer and encoders; tests/fuzz/mkseeds.sh builds and
 * runs it and adds the text seeds. The seeds are committed: regenerate
 * them only when a harness's input layout changes.
 *
 *   mkseeds OUTDIR     (OUTDIR/fuzz_solver/..., OUTDIR/fuzz_convert/...)
 *
 * Layouts are the harnesses' (see the comment at the top of each).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"
#include "image.h"
#include "obs.h"
#include "render.h"
#include "scene.h"

typedef struct {
    unsigned char *b;
    size_t n, cap;
} buf_t;

static void put(buf_t *b, const void *p, size_t n)
{
    if (b->n + n > b->cap) {
        b->cap = 2 * (b->n + n) + 1024;
        b->b = realloc(b->b, b->cap);
        if (!b->b)
            exit(1);
    }
    memcpy(b->b + b->n, p, n);
    b->n += n;
}

static void put_u8(buf_t *b, unsigned v)
{
    unsigned char c = (unsigned char)v;
    put(b, &c, 1);
}

static void put_u16(buf_t *b, unsigned v)
{
    put_u8(b, v & 255);
    put_u8(b, (v >> 8) & 255);
}

static void put_f64(buf_t *b, double v)
{
    put(b, &v, sizeof(v));
}

static void save(const char *dir, const char *harness, const char *name, const buf_t *b)
{
    char path[1024];
    FILE *f;
    snprintf(path, sizeof(path), "%s/%s/%s", dir, harness, name);
    f = fopen(path, "wb");
    if (!f || fwrite(b->b, 1, b->n, f) != b->n || fclose(f) != 0) {
        fprintf(stderr, "mkseeds: cannot write %s\n", path);
        exit(1);
    }
}

/* ---- fuzz_solver: raw doubles (mode 0) of real or simulated views ------- */

static void solver_seed(const char *dir, const char *name, const rectcal_view_t *views,
                        int n_views, int width, int height, unsigned flags, unsigned rounds)
{
    buf_t b = {0};
    int i, s, j, n, stride;
    put_u8(&b, (unsigned)n_views); /* views (bit 7 clear) */
    put_u8(&b, 0);                 /* engine: exact, aligned */
    put_u8(&b, flags);
    put_u8(&b, rounds);
    put_u8(&b, 0); /* mode: raw doubles */
    put_u8(&b, 0); /* sane parameters */
    put_u16(&b, (unsigned)width);
    put_u16(&b, (unsigned)height);
    for (i = 0; i < 5; i++) /* pixel ratio 1, principal point at the centre, k 0 */
        put_u16(&b, 0);
    for (i = 0; i < n_views; i++)
        for (s = 0; s < 4; s++) {
            /* at most 31 points a side: every stride-th */
            n = views[i].n[s];
            stride = (n + 30) / 31;
            put_u8(&b, (unsigned)((n + stride - 1) / stride));
            for (j = 0; j < n; j += stride) {
                put_f64(&b, views[i].pts[s][2 * j]);
                put_f64(&b, views[i].pts[s][2 * j + 1]);
            }
        }
    save(dir, "fuzz_solver", name, &b);
    free(b.b);
}

/* Flags byte of fuzz_solver: known ratio 1, refined 2, n_radial << 2,
 * pp_inside_image 128. */
#define SF(known, refined, nr) ((known) | ((refined) << 1) | ((nr) << 2) | 128)
/* Rounds byte: iterations -1 (stop rule), max_rounds 8. */
#define SR_STOP (7u << 3)

static void solver_seeds(const char *dir)
{
    const char *sets[] = {"opencv-left/opencv-left-3.obs", "zhang-msr-1998/zhang-msr-1998-2.obs",
                          "boofcv-sony-hx5v-chess/boofcv-sony-hx5v-chess-3.obs"};
    const char *names[] = {"real-opencv-left-3", "real-zhang-2", "real-boofcv-3"};
    scene_t s;
    scene_rng_t rng;
    rectcal_view_t v[4];
    double *pts;
    size_t k;
    int i;

    for (k = 0; k < sizeof(sets) / sizeof(sets[0]); k++) {
        obs_set_t set;
        obs_error_t err;
        char path[512];
        snprintf(path, sizeof(path), "tests/data/%s", sets[k]);
        obs_init(&set);
        if (obs_read_file(&set, path, &err) != OBS_OK) {
            fprintf(stderr, "mkseeds: %s\n", err.message);
            exit(1);
        }
        solver_seed(dir, names[k], set.views, set.n_views, set.width, set.height,
                    SF(1, 1, 2), SR_STOP);
        obs_free(&set);
    }

    /* The paper's scene (2 views, distortion), 31 points a side. */
    scene_paper(&s);
    s.points_per_side = 31;
    pts = malloc(sizeof(double) * 8 * 31 * 4);
    scene_rng_seed(&rng, 1);
    for (i = 0; i < s.n_views; i++)
        scene_sample_view(&v[i], pts + 8 * 31 * i, &s, i, &rng);
    solver_seed(dir, "paper-2views", v, 2, s.width, s.height, SF(1, 0, 2), 2); /* 1 round */
    solver_seed(dir, "paper-2views-refined", v, 2, s.width, s.height, SF(1, 1, 2), SR_STOP);

    /* A third view for the unknown pixel ratio and relabelling. */
    s.n_views = 3;
    s.angles_deg[2][0] = 20;
    s.angles_deg[2][1] = 10;
    s.angles_deg[2][2] = 38;
    s.T[2][0] = 0.5;
    s.T[2][1] = 0;
    s.T[2][2] = 11;
    s.noise = SCENE_NOISE_UNIFORM;
    s.noise_px = 0.5;
    scene_rng_seed(&rng, 2);
    for (i = 0; i < 3; i++)
        scene_sample_view(&v[i], pts + 8 * 31 * i, &s, i, &rng);
    solver_seed(dir, "paper-3views-noise-unknown-ratio", v, 3, s.width, s.height, SF(0, 1, 2),
                SR_STOP);
    solver_seed(dir, "paper-3views-noise-no-distortion", v, 3, s.width, s.height, SF(1, 0, 0),
                SR_STOP);
    /* The first view twice: identical views. */
    v[1] = v[0];
    solver_seed(dir, "identical-views", v, 2, s.width, s.height, SF(1, 0, 1), SR_STOP);
    free(pts);
}

/* ---- frames: fuzz_convert, fuzz_detect, fuzz_image ---------------------- */

/* A small tilted sheet, rendered (160 x 120, k1 0.1). */
static void render_frame(image_t *gray, int width, int height, int view)
{
    scene_t s;
    render_params_t p;
    char err[256];
    memset(&s, 0, sizeof(s));
    s.width = width;
    s.height = height;
    s.cam.fx = s.cam.fy = 0.9 * width;
    s.cam.u0 = 0.5 * (width - 1) + 2;
    s.cam.v0 = 0.5 * (height - 1) - 1;
    s.dist.n = 1;
    s.dist.k[0] = 0.1;
    s.ab = 21;
    s.bc = 29.7;
    s.n_views = 2;
    s.angles_deg[0][0] = 10;
    s.angles_deg[0][1] = 25;
    s.angles_deg[0][2] = -15;
    s.angles_deg[1][0] = 95;
    s.angles_deg[1][1] = 18;
    s.angles_deg[1][2] = -22;
    s.T[0][2] = s.T[1][2] = 50;
    s.points_per_side = 10;
    s.seed = 7;
    s.inverse = RECTCAL_INVERSE_NEWTON;
    render_params_default(&p);
    if (render_view(gray, &s, view, &p, err, sizeof(err)) != RENDER_OK) {
        fprintf(stderr, "mkseeds: render: %s\n", err);
        exit(1);
    }
}

static void convert_seed(const char *dir, const char *name, unsigned fmt, const image_t *g,
                         unsigned pad, const unsigned char *jpeg, size_t jpeg_len)
{
    buf_t b = {0};
    int x, y;
    put_u8(&b, fmt);
    put_u8(&b, 0); /* no error flag, data, exact scratch, bytesperline = width * bpp + pad */
    put_u16(&b, (unsigned)g->width);
    put_u16(&b, (unsigned)g->height);
    put_u16(&b, pad);
    if (fmt == 3) {
        put(&b, jpeg, jpeg_len);
    } else {
        for (y = 0; y < g->height; y++) {
            for (x = 0; x < g->width; x++) {
                put_u8(&b, g->data[y * g->stride + x]);
                if (fmt == 1)
                    put_u8(&b, 128); /* YUYV: U or V between the Ys */
            }
            for (x = 0; x < (int)pad && y < g->height - 1; x++)
                put_u8(&b, 0);
        }
        if (fmt == 2) /* NV12: the interleaved UV plane after Y */
            for (x = 0; x < g->width * g->height / 2; x++)
                put_u8(&b, 128);
    }
    save(dir, "fuzz_convert", name, &b);
    free(b.b);
}

static void detect_seed(const char *dir, const char *name, const image_t *g, int step, int pad)
{
    buf_t b = {0};
    int x, y, k;
    put_u16(&b, (unsigned)g->width);
    put_u16(&b, (unsigned)g->height);
    put_u8(&b, (unsigned)((step - 1) | (pad << 2)));
    put_u8(&b, 0); /* detector sized exactly */
    put_u8(&b, 0); /* default parameters */
    for (y = 0; y < g->height; y++) {
        for (x = 0; x < g->width; x++) {
            put_u8(&b, g->data[y * g->stride + x]);
            if (x < g->width - 1 || y < g->height - 1)
                for (k = 1; k < step; k++)
                    put_u8(&b, 128);
        }
        for (x = 0; x < pad && y < g->height - 1; x++)
            put_u8(&b, 0);
    }
    save(dir, "fuzz_detect", name, &b);
    free(b.b);
}

static void image_seed(const char *dir, const char *name, const image_t *img, image_format_t fmt,
                       int quality, size_t cut)
{
    buf_t b = {0};
    unsigned char *enc;
    size_t len;
    char err[256];
    if (image_encode(&enc, &len, fmt, img, quality, err, sizeof(err)) != IMAGE_OK) {
        fprintf(stderr, "mkseeds: encode: %s\n", err);
        exit(1);
    }
    put_u8(&b, 3); /* JPEG decoder row padding */
    put(&b, enc, cut && cut < len ? cut : len);
    save(dir, "fuzz_image", name, &b);
    free(b.b);
    free(enc);
}

static void frame_seeds(const char *dir)
{
    image_t g, small, rgb;
    unsigned char *jpeg;
    size_t jlen;
    char err[256];
    int x, y;

    render_frame(&g, 160, 120, 0);
    if (image_encode(&jpeg, &jlen, IMAGE_FORMAT_JPEG, &g, 75, err, sizeof(err)) != IMAGE_OK)
        exit(1);
    convert_seed(dir, "grey-160x120", 0, &g, 0, NULL, 0);
    convert_seed(dir, "yuyv-160x120-pad8", 1, &g, 8, NULL, 0);
    convert_seed(dir, "nv12-160x120", 2, &g, 0, NULL, 0);
    convert_seed(dir, "mjpeg-160x120", 3, &g, 0, jpeg, jlen);
    convert_seed(dir, "mjpeg-160x120-truncated", 3, &g, 0, jpeg, jlen / 2);
    detect_seed(dir, "sheet-160x120", &g, 1, 0);
    detect_seed(dir, "sheet-160x120-yuyv-pad6", &g, 2, 6);
    image_free(&g);
    free(jpeg);
    render_frame(&g, 320, 240, 1);
    detect_seed(dir, "sheet-320x240", &g, 1, 0);
    image_free(&g);

    /* Small images for the readers: every format, gray and colour. */
    render_frame(&g, 40, 30, 0);
    image_seed(dir, "gray.png", &g, IMAGE_FORMAT_PNG, 0, 0);
    image_seed(dir, "gray.jpg", &g, IMAGE_FORMAT_JPEG, 80, 0);
    image_seed(dir, "gray.pgm", &g, IMAGE_FORMAT_PNM, 0, 0);
    image_seed(dir, "gray-truncated.png", &g, IMAGE_FORMAT_PNG, 0, 200);
    if (image_alloc(&rgb, 24, 16, 3) != IMAGE_OK || image_alloc(&small, 8, 6, 1) != IMAGE_OK)
        exit(1);
    for (y = 0; y < 16; y++)
        for (x = 0; x < 24; x++) {
            rgb.data[y * rgb.stride + 3 * x] = (uint8_t)(x * 10);
            rgb.data[y * rgb.stride + 3 * x + 1] = (uint8_t)(y * 15);
            rgb.data[y * rgb.stride + 3 * x + 2] = (uint8_t)((x + y) * 5);
        }
    for (y = 0; y < 6; y++)
        for (x = 0; x < 8; x++)
            small.data[y * small.stride + x] = (uint8_t)(x * 30 + y);
    image_seed(dir, "rgb.png", &rgb, IMAGE_FORMAT_PNG, 0, 0);
    image_seed(dir, "rgb.jpg", &rgb, IMAGE_FORMAT_JPEG, 60, 0);
    image_seed(dir, "rgb.ppm", &rgb, IMAGE_FORMAT_PNM, 0, 0);
    image_seed(dir, "small.jpg", &small, IMAGE_FORMAT_JPEG, 95, 0);
    image_free(&rgb);
    image_free(&small);
    image_free(&g);
}

/* ---- fuzz_config: the full --print-config file, and its dictionary ------- */

static void config_seeds(const char *dir)
{
    cfg_t c;
    char path[1024], *text = NULL;
    size_t len = 0;
    FILE *out = open_memstream(&text, &len), *f;
    buf_t b = {0};
    int k;
    cfg_defaults(&c);
    cfg_print(&c, out);
    fclose(out);
    put_u8(&b, 0); /* mode: a file */
    put(&b, text, len);
    save(dir, "fuzz_config", "print-config-defaults", &b);
    free(b.b);
    free(text);

    snprintf(path, sizeof(path), "%s/fuzz_config.dict", dir);
    f = fopen(path, "w");
    if (!f)
        exit(1);
    fprintf(f, "# fuzz_config dictionary: every key (written by tests/fuzz/mkseeds.c)\n");
    for (k = 0; k < CFG_KEY_COUNT; k++)
        fprintf(f, "\"%s\"\n", cfg_key_name((cfg_key_t)k));
    fprintf(f, "\" = \"\n\"#\"\n\"yes\"\n\"no\"\n\"auto\"\n\"none\"\n\"unknown\"\n\"1e-3\"\n");
    fprintf(f, "\"replay\"\n\"libcamera\"\n\"YUYV\"\n\"MJPG\"\n\"NV12\"\n\"GREY\"\n");
    fprintf(f, "\"bright-on-dark\"\n\"dark-on-bright\"\n\"paper\"\n\"refined\"\n\"debug\"\n");
    fclose(f);
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: mkseeds OUTDIR\n");
        return 2;
    }
    solver_seeds(argv[1]);
    frame_seeds(argv[1]);
    config_seeds(argv[1]);
    return 0;
}
