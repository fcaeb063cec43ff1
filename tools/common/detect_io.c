/*
 * detect_io.c: the detector on saved frames: one frame, JSON,
 * overlay (detect_io.h).
 */
#include "detect_io.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "draw.h"

static const char *const SIDE_NAMES[4] = {"AB", "BC", "CD", "DA"};

image_status_t detect_io_frame(detect_io_frame_t *f, const char *path,
                               const rectcal_detect_params_t *p, char *msg, size_t msg_size)
{
    image_status_t st;
    rectcal_image_t view;
    size_t size;
    void *mem;
    rectcal_detector_t *det;
    int k;

    memset(&f->gray, 0, sizeof(f->gray));
    memset(&f->det, 0, sizeof(f->det));
    st = image_read(&f->gray, path, msg, msg_size);
    if (st != IMAGE_OK)
        return st;
    size = rectcal_detector_size(f->gray.width, f->gray.height);
    if (size == 0) {
        snprintf(msg, msg_size, "%s: %dx%d is larger than the detector takes (32767 a side)", path,
                 f->gray.width, f->gray.height);
        image_free(&f->gray);
        return IMAGE_ERR_TOO_LARGE;
    }
    mem = malloc(size);
    if (!mem) {
        snprintf(msg, msg_size, "%s: no memory for the detector (%zu bytes)", path, size);
        image_free(&f->gray);
        return IMAGE_ERR_NO_MEMORY;
    }
    det = rectcal_detector_init(mem, size, f->gray.width, f->gray.height);
    view = image_view(&f->gray);
    rectcal_detect(det, &f->det, &view, p);
    for (k = 0; k < 4; k++) {
        int n = f->det.view.n[k];
        if (n > 0)
            memcpy(f->pts[k], f->det.view.pts[k], (size_t)n * 2 * sizeof(double));
        f->det.view.pts[k] = f->pts[k];
    }
    free(mem);
    return IMAGE_OK;
}

void detect_io_frame_free(detect_io_frame_t *f)
{
    image_free(&f->gray);
}

static int has_quad(const rectcal_detection_t *d)
{
    int k;
    for (k = 0; k < 4; k++)
        if (d->quad[k][0] != 0.0 || d->quad[k][1] != 0.0)
            return 1;
    return 0;
}

static void write_quad(json_writer_t *w, const char *key, const rectcal_detection_t *d)
{
    int k;
    json_key(w, key);
    json_begin_array(w);
    for (k = 0; k < 4; k++) {
        json_begin_array(w);
        json_double(w, d->quad[k][0]);
        json_double(w, d->quad[k][1]);
        json_end_array(w);
    }
    json_end_array(w);
}

void detect_io_write_json(json_writer_t *w, const rectcal_detection_t *d)
{
    int k, ok = d->status == RECTCAL_OK;
    json_kv_str(w, "status", rectcal_status_name(d->status));
    if ((d->status == RECTCAL_ERR_ARGUMENT || d->status == RECTCAL_ERR_CAPACITY) && d->detail &&
        d->detail[0]) {
        /* the generic words say nothing the detail does not say better */
        char msg[256];
        snprintf(msg, sizeof(msg), "%s (%s)", d->detail, rectcal_status_name(d->status));
        json_kv_str(w, "message", msg);
    } else {
        json_kv_str(w, "message", rectcal_status_str(d->status));
    }
    json_kv_str(w, "detail", d->detail ? d->detail : "");
    if (ok)
        write_quad(w, "quad", d);
    else if (has_quad(d))
        write_quad(w, "rejected_quad", d);
    json_kv_int(w, "candidates", d->n_candidates);
    json_kv_int(w, "decimation", d->decimation);
    if (!ok)
        return;
    json_kv_bool(w, "bright_inside", d->bright_inside);
    json_key(w, "points");
    json_begin_array(w);
    for (k = 0; k < 4; k++)
        json_int(w, d->view.n[k]);
    json_end_array(w);
    json_key(w, "sides");
    json_begin_array(w);
    for (k = 0; k < 4; k++) {
        const rectcal_detect_side_t *s = &d->side[k];
        json_begin_object(w);
        json_kv_str(w, "side", SIDE_NAMES[k]);
        json_kv_int(w, "points", s->n);
        json_kv_num(w, "coverage", s->coverage);
        json_kv_num(w, "contrast", s->contrast);
        json_kv_num(w, "blur_px", s->blur_px);
        json_kv_num(w, "rms_px", s->rms_px);
        json_kv_num(w, "sagitta_px", s->sagitta_px);
        json_end_object(w);
    }
    json_end_array(w);
    json_key(w, "score");
    json_begin_object(w);
    json_kv_num(w, "total", d->score.total);
    json_kv_num(w, "contrast", d->score.contrast);
    json_kv_num(w, "straightness_px", d->score.straightness_px);
    json_kv_num(w, "coverage", d->score.coverage);
    json_kv_num(w, "blur_px", d->score.blur_px);
    json_end_object(w);
}

/* v limited to [lo, hi]; lo when the range is empty (a frame smaller than a label). */
static int clamp_int(int v, int lo, int hi)
{
    if (v > hi)
        v = hi;
    return v < lo ? lo : v;
}

image_status_t detect_io_overlay(image_t *canvas, const rectcal_image_t *gray,
                                 const rectcal_detection_t *d)
{
    static const char *const LABELS[4] = {"A", "B", "C", "D"};
    image_status_t st = draw_canvas_from_gray(canvas, gray);
    int ok = d->status == RECTCAL_OK, k, i, scale;
    double cx = 0.0, cy = 0.0, poly[8];
    char line[160];
    if (st != IMAGE_OK)
        return st;
    scale = gray->width >= 1000 ? 3 : 2;
    /* The status line first: where the quad reaches the top left, its lines,
     * points and labels are drawn over the text, not hidden by it. */
    if (ok)
        snprintf(line, sizeof(line), "OK %d %d %d %d POINTS, SCORE %.2f", d->view.n[0], d->view.n[1],
                 d->view.n[2], d->view.n[3], d->score.total);
    else
        snprintf(line, sizeof(line), "%s", rectcal_status_name(d->status));
    draw_label(canvas, 4, 4, line, scale, DRAW_BLACK, ok ? DRAW_GREEN : DRAW_RED);
    if (has_quad(d)) {
        for (k = 0; k < 4; k++) {
            poly[2 * k] = d->quad[k][0];
            poly[2 * k + 1] = d->quad[k][1];
            cx += 0.25 * d->quad[k][0];
            cy += 0.25 * d->quad[k][1];
        }
        draw_polygon(canvas, poly, 4, ok ? DRAW_GREEN : DRAW_RED);
        for (k = 0; k < 4; k++)
            for (i = 0; i < d->view.n[k]; i++)
                draw_dot(canvas, d->view.pts[k][2 * i], d->view.pts[k][2 * i + 1], 1.2,
                         DRAW_YELLOW);
        for (k = 0; k < 4; k++) {
            /* each label just outside its vertex, away from the centre */
            double dx = d->quad[k][0] - cx, dy = d->quad[k][1] - cy, len = sqrt(dx * dx + dy * dy);
            double off = 6.0 * scale;
            int x, y;
            if (len > 0.0) {
                dx /= len;
                dy /= len;
            }
            x = (int)floor(d->quad[k][0] + dx * off - 0.5 * DRAW_GLYPH_W * scale);
            y = (int)floor(d->quad[k][1] + dy * off - 0.5 * DRAW_GLYPH_H * scale);
            /* a vertex near the border: keep the whole box (text and its
             * margin of one font pixel) in the frame, so the label stays legible */
            x = clamp_int(x, scale, gray->width - DRAW_GLYPH_W * scale - scale);
            y = clamp_int(y, scale, gray->height - DRAW_GLYPH_H * scale - scale);
            draw_label(canvas, x, y, LABELS[k], scale, DRAW_BLACK, ok ? DRAW_GREEN : DRAW_RED);
        }
    }
    return IMAGE_OK;
}

void detect_io_view_name(char name[OBS_NAME_MAX], const char *path)
{
    const char *base = strrchr(path, '/'), *dot;
    size_t n, i;
    base = base ? base + 1 : path;
    dot = strrchr(base, '.');
    n = dot && dot > base ? (size_t)(dot - base) : strlen(base);
    if (n > OBS_NAME_MAX - 1)
        n = OBS_NAME_MAX - 1;
    for (i = 0; i < n; i++) {
        char c = base[i];
        int good = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                   c == '.' || c == '_' || c == '-';
        name[i] = good ? c : '_';
    }
    if (n == 0)
        name[n++] = 'v';
    name[n] = '\0';
}

double detect_io_quad_distance(const double a[4][2], const double b[4][2])
{
    double best = HUGE_VAL;
    int shift, dir, i;
    for (dir = 0; dir < 2; dir++)
        for (shift = 0; shift < 4; shift++) {
            double worst = 0.0;
            for (i = 0; i < 4; i++) {
                int j = dir ? (shift - i + 4) % 4 : (shift + i) % 4;
                double d = hypot(a[i][0] - b[j][0], a[i][1] - b[j][1]);
                worst = d > worst ? d : worst;
            }
            best = worst < best ? worst : best;
        }
    return best;
}
