/*
 * bench_render.c: how long the renderer takes per frame (the README's
 * "Renderer" speed table; `make bench`). Median of 7 runs per case, one
 * core, process CPU time (steadier than wall time on a shared machine):
 * issue 3's sheet (k1 = 0.1, 30-degree tilts) at 640x480 and 1280x720,
 * plain and with the heavier settings (texture, clutter, rounded corners,
 * JPEG), and the reference supersampling.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "render.h"

#define RUNS 7

static double seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static scene_t sheet_scene(int w, int h)
{
    scene_t s;
    double scale = w / 640.0;
    memset(&s, 0, sizeof(s));
    s.cam.fx = s.cam.fy = 600.0 * scale;
    s.cam.u0 = 0.5 * w + 2.0;
    s.cam.v0 = 0.5 * h - 3.0;
    s.width = w;
    s.height = h;
    s.dist.n = 1;
    s.dist.k[0] = 0.1;
    s.ab = 21.0;
    s.bc = 29.7;
    s.n_views = 1;
    s.angles_deg[0][0] = 10;
    s.angles_deg[0][1] = 25;
    s.angles_deg[0][2] = -15;
    s.T[0][2] = 50.0;
    s.points_per_side = 10;
    s.seed = 1;
    return s;
}

int main(void)
{
    static const int sizes[2][2] = {{640, 480}, {1280, 720}};
    static const char *const cases[] = {"defaults (blur 0.8, noise 2, PNG path)",
                                        "texture + 12 clutter + corner radius 1 + JPEG q90",
                                        "reference: 8x8 samples in edge pixels"};
    int si, ci, r;
    printf("| frame | settings | median CPU ms per frame |\n|---|---|---|\n");
    for (si = 0; si < 2; si++)
        for (ci = 0; ci < 3; ci++) {
            scene_t s = sheet_scene(sizes[si][0], sizes[si][1]);
            render_params_t p;
            double t[RUNS];
            render_params_default(&p);
            if (ci == 1) {
                p.background = RENDER_BACKGROUND_TEXTURE;
                p.background_amplitude = 15;
                p.clutter = 12;
                p.corner_radius = 1.0;
                p.format = IMAGE_FORMAT_JPEG;
            } else if (ci == 2) {
                p.supersampling = 8;
            }
            for (r = 0; r < RUNS; r++) {
                image_t g;
                char err[256];
                double t0 = seconds();
                if (render_view(&g, &s, 0, &p, err, sizeof(err)) != RENDER_OK) {
                    fprintf(stderr, "bench_render: %s\n", err);
                    return 1;
                }
                t[r] = seconds() - t0;
                image_free(&g);
            }
            qsort(t, RUNS, sizeof(t[0]), cmp_double);
            printf("| %dx%d | %s | %.1f |\n", sizes[si][0], sizes[si][1], cases[ci],
                   1e3 * t[RUNS / 2]);
        }
    return 0;
}
