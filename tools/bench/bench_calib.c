/*
 * bench_calib.c: how long one full calibration takes and how much memory
 * it needs (the README's "Speed" table; `make bench`). A benchmark, not a
 * test: it prints medians and checks nothing but that each solve succeeds.
 *
 * Cases (noise-free, the paper's camera and distortion, METHOD.md §9):
 *   - the paper's scene: 2 views, 501 points per side, 15 rounds, aspect
 *     unknown (two candidates are run through the alternation: the result
 *     is "ambiguous") and aspect known (one);
 *   - 3 views (the paper's two and (phi, psi, alpha) = (0, 35, 30) deg at
 *     T = (0, 0, 10)) with the pixel ratio unknown (the four-parameter
 *     model), 501 points per side, 15 rounds;
 *   - the same 3 views with the paper's stop rule (eq. 55) instead;
 *   - the paper's scene with the library's defaults (method refined, stop rule);
 *   - 4, 8 and 16 views (the paper's two turned by a few degrees each), 30
 *     points per side (a chessboard's corner rows and more), Gaussian noise
 *     0.1 px and every 37th point thrown 8 px: the defaults, where the
 *     automatic robust stage runs and with it the leave-one-view-out
 *     check (and from 5 views the views' jackknife, which reuses the
 *     check's calibrations), the same with that check off
 *     (drop_view_ratio 0: the jackknife alone, refining its own), and
 *     with both off (jackknife_min_views 0), so each cost can be read off;
 *   - 5 and 16 of those views, no outliers, every side bowed by 1 px at its
 *     middle (AB and CD one way, BC and DA the other: a bend no lens
 *     model takes): the target test flags every view, the noise is above 3
 *     times the local, so the check for a view from elsewhere solves the
 *     views without each afresh (n solves; from 6 views 6 more without
 *     pairs; nothing dropped, then the views again), and the same with it
 *     off (drop_view_ratio 0).
 * The first four run RECTCAL_METHOD_PAPER.
 * Each is solved RUNS times; the median wall time is printed (CLOCK_MONOTONIC),
 * with the workspace rectcal_calib_size() asks for.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "rectcal.h"
#include "scene.h"

#define RUNS 21
#define PTS 501

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

#define MAX_VIEWS 16
#define OUTLIER_EVERY 37 /* with outliers: every 37th point of a view thrown 8 px */

/* How the points are spoilt: every 37th thrown, or every side bowed. */
enum { CLEAN, OUTLIERS, BOWED };

/* Side s of a view (n points from its first vertex to its second) bowed
 * by amp px at its middle along its normal, by parabola; the sign by the
 * pair of sides. */
static void bow_side(double *q, int n, int s, double amp)
{
    double dx = q[2 * (n - 1)] - q[0], dy = q[2 * (n - 1) + 1] - q[1], len = sqrt(dx * dx + dy * dy);
    double sign = s % 2 ? 1.0 : -1.0;
    int j;
    for (j = 0; j < n && len > 0.0; j++) {
        double t = (double)j / (n - 1), b = sign * amp * 4.0 * t * (1.0 - t);
        q[2 * j] += b * -dy / len;
        q[2 * j + 1] += b * dx / len;
    }
}

static void bench(const char *name, const scene_t *s, const rectcal_calib_params_t *p,
                  rectcal_status_t expect, int spoil)
{
    static double pts[MAX_VIEWS][4 * PTS * 2];
    rectcal_view_t views[MAX_VIEWS];
    scene_rng_t rng;
    int n = s->points_per_side;
    size_t size = rectcal_calib_size(s->n_views, n);
    void *mem = malloc(size);
    rectcal_calib_t *c = rectcal_calib_init(mem, size, s->n_views, n);
    rectcal_result_t r;
    double t[RUNS];
    int i, v;

    scene_rng_seed(&rng, 1);
    for (v = 0; v < s->n_views; v++) {
        if (!c || s->n_views > MAX_VIEWS || n > PTS ||
            scene_sample_view(&views[v], pts[v], s, v, &rng) != RECTCAL_OK) {
            fprintf(stderr, "bench_calib: %s: cannot set up\n", name);
            exit(1);
        }
        for (i = OUTLIER_EVERY / 2; spoil == OUTLIERS && i < 4 * n; i += OUTLIER_EVERY) {
            pts[v][2 * i] += 6.4;
            pts[v][2 * i + 1] -= 4.8;
        }
        for (i = 0; spoil == BOWED && i < 4; i++)
            bow_side(pts[v] + 2 * n * i, n, i, 1.0);
    }
    for (i = 0; i < RUNS; i++) {
        double t0 = now_s();
        rectcal_status_t st = rectcal_calib_solve(c, &r, views, s->n_views, s->width, s->height, p);
        t[i] = now_s() - t0;
        if (st != expect) {
            fprintf(stderr, "bench_calib: %s: %s\n", name, rectcal_status_name(st));
            exit(1);
        }
    }
    qsort(t, RUNS, sizeof(t[0]), cmp_double);
    printf("| %s | %d | %d | %d | %.2f | %zu | %.4f / %.4f / %.5f |\n", name, s->n_views, n,
           r.iterations, 1e3 * t[RUNS / 2], size, r.cam.fx, r.cam.u0, r.dist.k[0]);
    if (spoil == OUTLIERS && !(r.warnings & (1u << RECTCAL_WARN_OUTLIERS))) {
        fprintf(stderr, "bench_calib: %s: the robust stage did not run\n", name);
        exit(1);
    }
    if (spoil == BOWED && (r.inconsistent_views != (1u << s->n_views) - 1u || r.dropped_views ||
                           !(r.noise_px > 3.0 * r.local_noise_px))) {
        fprintf(stderr, "bench_calib: %s: views flagged %#x, dropped %#x, noise %.3g px (local "
                "%.3g): expected all, none, above 3 times\n",
                name, r.inconsistent_views, r.dropped_views, r.noise_px, r.local_noise_px);
        exit(1);
    }
    free(mem);
}

int main(void)
{
    scene_t s2, s3;
    rectcal_calib_params_t p = rectcal_calib_params_default();
    scene_paper(&s2);
    s3 = s2;
    s3.n_views = 3;
    s3.angles_deg[2][0] = 0.0;
    s3.angles_deg[2][1] = 35.0;
    s3.angles_deg[2][2] = 30.0;
    s3.T[2][0] = 0.0;
    s3.T[2][1] = 0.0;
    s3.T[2][2] = 10.0;

    printf("One full calibration, median of %d runs (make bench):\n\n", RUNS);
    printf("| case | views | points per side | rounds | median ms | workspace bytes | "
           "f / u0 / k1 |\n");
    printf("|---|---:|---:|---:|---:|---:|---|\n");
    p.method = RECTCAL_METHOD_PAPER;
    p.iterations = 15;
    bench("paper scene, aspect unknown (2 candidates)", &s2, &p, RECTCAL_AMBIGUOUS, CLEAN);
    p.aspect = 0.75;
    bench("paper scene, aspect known", &s2, &p, RECTCAL_OK, CLEAN);
    p.aspect = 0.0;
    p.pixel_ratio_known = 0;
    bench("3 views, pixel ratio unknown", &s3, &p, RECTCAL_OK, CLEAN);
    p.iterations = -1;
    bench("3 views, pixel ratio unknown, stop rule", &s3, &p, RECTCAL_OK, CLEAN);
    /* The library's default: the paper's method, then the joint refinement. */
    p = rectcal_calib_params_default();
    bench("paper scene, defaults (method refined)", &s2, &p, RECTCAL_OK, CLEAN);

    /* Many views with outlying points: the robust stage and the check. */
    {
        static const int counts[3] = {4, 8, 16};
        scene_t sm = s2;
        int i, v;
        char name[96];
        sm.points_per_side = 30;
        sm.noise = SCENE_NOISE_GAUSSIAN;
        sm.noise_px = 0.1;
        for (v = 2; v < MAX_VIEWS; v++) {
            double d = 3.0 * (v / 2);
            for (i = 0; i < 3; i++) {
                sm.angles_deg[v][i] = s2.angles_deg[v % 2][i] + (i == 0 ? 0.0 : v % 4 < 2 ? d : -d);
                sm.T[v][i] = s2.T[v % 2][i];
            }
            sm.T[v][0] = 0.1 * (v % 3 - 1);
        }
        for (i = 0; i < 3; i++) {
            sm.n_views = counts[i];
            p = rectcal_calib_params_default();
            snprintf(name, sizeof(name), "%d views, outliers, defaults (the check runs%s)",
                     counts[i], counts[i] >= p.jackknife_min_views ? ", the jackknife" : "");
            bench(name, &sm, &p, RECTCAL_OK, OUTLIERS);
            p.drop_view_ratio = 0.0;
            if (counts[i] >= p.jackknife_min_views) {
                snprintf(name, sizeof(name), "%d views, outliers, the check off (the jackknife)",
                         counts[i]);
                bench(name, &sm, &p, RECTCAL_OK, OUTLIERS);
            }
            p.jackknife_min_views = 0;
            snprintf(name, sizeof(name), "%d views, outliers, the check and the jackknife off",
                     counts[i]);
            bench(name, &sm, &p, RECTCAL_OK, OUTLIERS);
        }
        for (i = 0; i < 2; i++) {
            sm.n_views = i == 0 ? 5 : 16;
            p = rectcal_calib_params_default();
            p.force = 1; /* the bend biases f: the case is about the cost */
            /* the first, each view's others, the pairs' rests from 6 views
             * (none clean), all again */
            snprintf(name, sizeof(name), "%d views, sides bowed 1 px, defaults (%d fresh solves)",
                     sm.n_views, sm.n_views + (sm.n_views >= 6 ? 8 : 2));
            bench(name, &sm, &p, RECTCAL_OK, BOWED);
            p.drop_view_ratio = 0.0;
            snprintf(name, sizeof(name), "%d views, sides bowed 1 px, the check off", sm.n_views);
            bench(name, &sm, &p, RECTCAL_OK, BOWED);
        }
    }
    return 0;
}
