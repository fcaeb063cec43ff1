/*
 * bench_capture.c: what a captured 640x480 frame costs before the detector
 * sees it (the README's capture table; `make bench`). For each format:
 * cap_frame_gray (a view for GREY, YUYV and NV12; a JPEG decode for MJPEG)
 * and one pass over every pixel of the resulting view (a sum, standing in
 * for the detector's first read), which shows what the YUYV view's step 2
 * costs. The picture is a synthetic scene with texture and a tilted
 * rectangle plus noise (seeded), so MJPEG's entropy decoding has realistic
 * work; MJPEG frames are encoded at qualities 75 and 90, the range of UVC
 * webcams. Times are medians of 200 runs after 10 warm-up runs.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "../../daemon/capture.h"
#include "image.h"
#include "scene.h"

#define W 640
#define H 480
#define RUNS 200

static double now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e6 + (double)ts.tv_nsec / 1e3;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Background ramp with a fine texture, a dark quadrilateral, noise of 3 levels. */
static void scene(uint8_t *g)
{
    scene_rng_t rng;
    int x, y;
    scene_rng_seed(&rng, 640480);
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++) {
            double v = 150 + 60.0 * x / W - 40.0 * y / H + 10.0 * ((x / 7 + y / 5) % 2);
            /* inside a tilted quad: edges x - 0.3 y in [150, 420], y + 0.2 x in [140, 400] */
            if (x - 0.3 * y > 150 && x - 0.3 * y < 420 && y + 0.2 * x > 140 && y + 0.2 * x < 400)
                v = 40 + 0.05 * x;
            v += 3.0 * scene_rng_gauss(&rng);
            g[y * W + x] = (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : v);
        }
}

typedef struct {
    double convert_us, pass_us;
    unsigned long sum;
} timing_t;

static int measure(timing_t *t, const cap_frame_t *fr, uint8_t *scratch)
{
    static double a[RUNS], b[RUNS];
    int r, rc;
    for (r = -10; r < RUNS; r++) {
        rectcal_image_t im;
        double t0 = now_us(), t1, t2;
        unsigned long sum = 0;
        int x, y;
        rc = cap_frame_gray(&im, fr, scratch, W * H);
        t1 = now_us();
        if (rc < 0)
            return rc;
        for (y = 0; y < im.height; y++) {
            const uint8_t *row = im.data + y * im.stride;
            for (x = 0; x < im.width; x++)
                sum += row[x * im.step];
        }
        t2 = now_us();
        t->sum = sum;
        if (r >= 0) {
            a[r] = t1 - t0;
            b[r] = t2 - t1;
        }
    }
    qsort(a, RUNS, sizeof(double), cmp);
    qsort(b, RUNS, sizeof(double), cmp);
    t->convert_us = a[RUNS / 2];
    t->pass_us = b[RUNS / 2];
    return 0;
}

int main(void)
{
    static uint8_t gray[W * H], buf[W * H * 2], scratch[W * H];
    cap_frame_t fr;
    timing_t t;
    image_t img = {W, H, 1, W, gray};
    unsigned long ref = 0;
    int i, q;
    FILE *cpu = fopen("/proc/cpuinfo", "r");
    char line[256], model[128] = "unknown";

    while (cpu && fgets(line, sizeof(line), cpu))
        if (sscanf(line, "model name : %127[^\n]", model) == 1)
            break;
    if (cpu)
        fclose(cpu);
    scene(gray);
    for (i = 0; i < W * H; i++)
        ref += gray[i];

    printf("Capture: per-frame cost at %dx%d, median of %d runs (%s)\n\n", W, H, RUNS, model);
    printf("| format | frame bytes | cap_frame_gray | one pass over the view | total |\n");
    printf("|---|---|---|---|---|\n");

    memset(&fr, 0, sizeof(fr));
    fr.width = W;
    fr.height = H;

    fr.format = CAP_FMT_GREY;
    fr.data = gray;
    fr.bytes = W * H;
    fr.bytesperline = W;
    if (measure(&t, &fr, scratch) < 0 || t.sum != ref)
        return 1;
    printf("| GREY | %zu | %.2f us | %.0f us | %.0f us |\n", fr.bytes, t.convert_us, t.pass_us,
           t.convert_us + t.pass_us);

    for (i = 0; i < W * H; i++) {
        buf[2 * i] = gray[i];
        buf[2 * i + 1] = 128;
    }
    fr.format = CAP_FMT_YUYV;
    fr.data = buf;
    fr.bytes = W * H * 2;
    fr.bytesperline = W * 2;
    if (measure(&t, &fr, scratch) < 0 || t.sum != ref)
        return 1;
    printf("| YUYV | %zu | %.2f us | %.0f us | %.0f us |\n", fr.bytes, t.convert_us, t.pass_us,
           t.convert_us + t.pass_us);

    memcpy(buf, gray, W * H);
    memset(buf + W * H, 128, W * H / 2);
    fr.format = CAP_FMT_NV12;
    fr.data = buf;
    fr.bytes = W * H * 3 / 2;
    fr.bytesperline = W;
    if (measure(&t, &fr, scratch) < 0 || t.sum != ref)
        return 1;
    printf("| NV12 | %zu | %.2f us | %.0f us | %.0f us |\n", fr.bytes, t.convert_us, t.pass_us,
           t.convert_us + t.pass_us);

    for (q = 75; q <= 90; q += 15) {
        uint8_t *jpg = NULL;
        size_t len = 0;
        int rc;
        if (image_encode(&jpg, &len, IMAGE_FORMAT_JPEG, &img, q, NULL, 0) != IMAGE_OK)
            return 1;
        fr.format = CAP_FMT_MJPEG;
        fr.data = jpg;
        fr.bytes = len;
        fr.bytesperline = 0;
        rc = measure(&t, &fr, scratch);
        free(jpg);
        if (rc < 0) {
            fprintf(stderr, "bench_capture: MJPEG decode failed: %d\n", rc);
            return 1;
        }
        printf("| MJPEG q%d | %zu | %.0f us | %.0f us | %.0f us |\n", q, len, t.convert_us,
               t.pass_us, t.convert_us + t.pass_us);
    }
    printf("\nGREY, YUYV and NV12 are views into the capture buffer (no copy); MJPEG is\n"
           "decoded to gray by libjpeg-turbo into the caller's scratch.\n");
    return 0;
}
