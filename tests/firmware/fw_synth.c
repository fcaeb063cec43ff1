/*
 * fw_synth.c: synthetic frames of a rectangle (fw_synth.h).
 *
 * A pixel (x, y) of the distorted frame sees the ideal pixel
 * rectcal_correct(x, y) (paper eq. 6, closed form), and that sees the
 * rectangle's plane point q = H^-1 (u, v, 1) with H = K [r1 r2 T] the
 * plane-to-image homography of the view (R = R_cam_world, scene.h);
 * q_3 = 1 / depth > 0 in front of the camera. The point is inside when
 * |X| <= |BC| / 2 and |Y| <= |AB| / 2 (scene.h's world frame).
 */
#include "fw_synth.h"

#include <math.h>
#include <string.h>

#define SAMPLES 8 /* point samples per axis in an edge pixel */
#define FULL 65535u

void fw_synth_scene(scene_t *s)
{
    static const double ang[3][3] = {{90, 30, -20}, {60, -25, 25}, {0, 20, 30}};
    static const double T[3][3] = {{0.3, 0.0, 11.0}, {-0.4, -1.0, 11.5}, {0.2, -0.3, 11.5}};
    scene_paper(s);
    s->cam.fx = s->cam.fy = 520.0;
    s->cam.u0 = 322.0;
    s->cam.v0 = 236.0;
    s->width = 640;
    s->height = 480;
    s->dist.n = 1;
    s->dist.k[0] = 0.1;
    s->dist.k[1] = 0.0;
    s->ab = 6.0;
    s->bc = 8.0;
    s->n_views = 3;
    memcpy(s->angles_deg, ang, sizeof(ang));
    memcpy(s->T, T, sizeof(T));
    s->points_per_side = 100;
}

typedef struct {
    const scene_t *s;
    double Hinv[9];
} synth_geom_t;

static int geom_init(synth_geom_t *g, const scene_t *s, int view)
{
    double H[9], det;
    int i;
    scene_homography(H, s, view); /* H = K [r1 r2 T] */
    /* H^-1 = adj(H) / det(H). */
    g->Hinv[0] = H[4] * H[8] - H[5] * H[7];
    g->Hinv[1] = H[2] * H[7] - H[1] * H[8];
    g->Hinv[2] = H[1] * H[5] - H[2] * H[4];
    g->Hinv[3] = H[5] * H[6] - H[3] * H[8];
    g->Hinv[4] = H[0] * H[8] - H[2] * H[6];
    g->Hinv[5] = H[2] * H[3] - H[0] * H[5];
    g->Hinv[6] = H[3] * H[7] - H[4] * H[6];
    g->Hinv[7] = H[1] * H[6] - H[0] * H[7];
    g->Hinv[8] = H[0] * H[4] - H[1] * H[3];
    det = H[0] * g->Hinv[0] + H[1] * g->Hinv[3] + H[2] * g->Hinv[6];
    if (det == 0.0)
        return -1;
    for (i = 0; i < 9; i++)
        g->Hinv[i] /= det;
    g->s = s;
    return 0;
}

/* 1 inside, 0 outside, -1 no plane point in front of the camera. */
static int inside(const synth_geom_t *g, double x, double y)
{
    const scene_t *s = g->s;
    const double *M = g->Hinv;
    double u, v, q0, q1, q2;
    rectcal_correct(&u, &v, &s->cam, &s->dist, x, y);
    q0 = M[0] * u + M[1] * v + M[2];
    q1 = M[3] * u + M[4] * v + M[5];
    q2 = M[6] * u + M[7] * v + M[8];
    if (!(q2 > 0.0))
        return -1;
    return fabs(q0) <= 0.5 * s->bc * q2 && fabs(q1) <= 0.5 * s->ab * q2;
}

/* Gaussian sigma 0.8 px, taps k = -3..3: round(4096 exp(-k^2 / 1.28) / 2.00524),
 * the centre adjusted so the taps sum to 4096. */
static const int blur_tap[4] = {2042, 935, 90, 2};

static int clampi(int v, int lo, int hi)
{
    return v < lo ? lo : v > hi ? hi : v;
}

int fw_synth_render(uint8_t *gray, uint16_t *work, const scene_t *s, int view)
{
    synth_geom_t g;
    int w = s->width, h = s->height, x, y, k;

    if (geom_init(&g, s, view) != 0)
        return -1;
    /* Pixel centres first: 0 or FULL. */
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            int in = inside(&g, x, y);
            if (in < 0)
                return -1;
            work[(long)y * w + x] = in ? FULL : 0;
        }
    /* Edge pixels (a 4-neighbour of the other class): coverage by point
     * samples at the centres of an 8 x 8 grid over the pixel's square.
     * gray[] holds the marks meanwhile, so work keeps the centre classes. */
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            uint16_t c = work[(long)y * w + x];
            gray[(long)y * w + x] = (x > 0 && work[(long)y * w + x - 1] != c) ||
                                    (x + 1 < w && work[(long)y * w + x + 1] != c) ||
                                    (y > 0 && work[(long)(y - 1) * w + x] != c) ||
                                    (y + 1 < h && work[(long)(y + 1) * w + x] != c);
        }
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            int i, j, n = 0;
            if (!gray[(long)y * w + x])
                continue;
            for (j = 0; j < SAMPLES; j++)
                for (i = 0; i < SAMPLES; i++)
                    n += inside(&g, x - 0.5 + (i + 0.5) / SAMPLES, y - 0.5 + (j + 0.5) / SAMPLES) > 0;
            work[(long)y * w + x] = (uint16_t)((FULL * (unsigned)n + SAMPLES * SAMPLES / 2) /
                                               (SAMPLES * SAMPLES));
        }
    /* Blur: rows in place (through a line buffer), then columns into
     * gray with the grey levels; integers only. */
    if (w > FW_SYNTH_MAX_WIDTH)
        return -1;
    for (y = 0; y < h; y++) {
        static uint16_t line[FW_SYNTH_MAX_WIDTH];
        uint16_t *row = work + (long)y * w;
        for (x = 0; x < w; x++) {
            long acc = 0;
            for (k = -3; k <= 3; k++)
                acc += (long)blur_tap[k < 0 ? -k : k] * row[clampi(x + k, 0, w - 1)];
            line[x] = (uint16_t)((acc + 2048) >> 12);
        }
        memcpy(row, line, (size_t)w * sizeof(*row));
    }
    for (x = 0; x < w; x++)
        for (y = 0; y < h; y++) {
            long acc = 0, cov;
            for (k = -3; k <= 3; k++)
                acc += (long)blur_tap[k < 0 ? -k : k] * work[(long)clampi(y + k, 0, h - 1) * w + x];
            cov = (acc + 2048) >> 12; /* 0..FULL */
            gray[(long)y * w + x] = (uint8_t)(FW_SYNTH_OUTSIDE +
                ((FW_SYNTH_INSIDE - FW_SYNTH_OUTSIDE) * cov + (long)FULL / 2) / (long)FULL);
        }
    return 0;
}

uint32_t fw_synth_hash(const uint8_t *p, long n)
{
    uint32_t hsh = 2166136261u;
    long i;
    for (i = 0; i < n; i++) {
        hsh ^= p[i];
        hsh *= 16777619u;
    }
    return hsh;
}
