/*
 * calib_real.h: views of the real image sets in tests/data/<set>/ (see
 * /work/shared/data/README.md for the schema): corners.json's sides
 * side_0_1 .. side_3_0 as AB, BC, CD, DA, for the images that
 * reference_calibration.json suggests (suggested_views."2" or ."3"), and
 * that file's recommended calibration. Host-side (heap), for tests.
 */
#ifndef CALIB_REAL_H
#define CALIB_REAL_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "json.h"
#include "rectcal.h"

#define CR_MAX_VIEWS 16
#define CR_MAX_POINTS 64

typedef struct {
    int n_views, width, height;
    char names[CR_MAX_VIEWS][64];
    double pts[CR_MAX_VIEWS][4][2 * CR_MAX_POINTS];
    rectcal_view_t views[CR_MAX_VIEWS];
    double ref_fx, ref_fy, ref_u0, ref_v0; /* the recommended reference calibration */
    double aspect;                         /* the rectangle's |AB| / |BC| */
} cr_set_t;

static inline const json_value_t *cr_image(const json_value_t *corners, const char *file)
{
    const json_value_t *ims = json_get(corners, "images"), *im;
    for (im = ims ? ims->child : NULL; im; im = im->next) {
        const json_value_t *f = json_get(im, "file");
        if (f && f->type == JSON_STRING && strcmp(f->string, file) == 0)
            return im;
    }
    return NULL;
}

static inline double cr_num(const json_value_t *obj, const char *key)
{
    const json_value_t *v = json_get(obj, key);
    return v && v->type == JSON_NUMBER ? v->number : NAN;
}

/* Loads set `set` with its suggested `which` ("2" or "3") views, or, when
 * which is "all", every image with sides. Returns 0, or -1 with a message
 * on stderr. */
static inline int cr_load(cr_set_t *s, const char *dir, const char *set, const char *which)
{
    static const char *side_keys[4] = {"side_0_1", "side_1_2", "side_2_3", "side_3_0"};
    char path[512], err[256];
    json_value_t *corners, *ref;
    const json_value_t *cal, *imgs, *im;
    int k, side, rc = -1;

    memset(s, 0, sizeof(*s));
    snprintf(path, sizeof(path), "%s/%s/corners.json", dir, set);
    corners = json_parse_file(path, err, sizeof(err));
    snprintf(path, sizeof(path), "%s/%s/reference_calibration.json", dir, set);
    ref = json_parse_file(path, err, sizeof(err));
    if (!corners || !ref) {
        fprintf(stderr, "%s: %s\n", path, err);
        goto out;
    }
    cal = json_get(json_get(ref, "calibrations"), json_get(ref, "recommended")->string);
    s->ref_fx = cr_num(cal, "fx");
    s->ref_fy = cr_num(cal, "fy");
    s->ref_u0 = cr_num(cal, "cx");
    s->ref_v0 = cr_num(cal, "cy");
    s->aspect = cr_num(json_get(corners, "rectangle"), "aspect_ratio");
    if (strcmp(which, "all") == 0)
        imgs = json_get(corners, "images");
    else
        imgs = json_get(json_get(json_get(ref, "suggested_views"), which), "images");
    for (k = 0, im = imgs ? imgs->child : NULL; im && s->n_views < CR_MAX_VIEWS; im = im->next, k++) {
        const json_value_t *img = strcmp(which, "all") == 0 ? im : cr_image(corners, im->string);
        const json_value_t *sides = img ? json_get(img, "sides") : NULL;
        int v = s->n_views;
        if (!sides)
            continue;
        snprintf(s->names[v], sizeof(s->names[v]), "%s", json_get(img, "file")->string);
        s->width = (int)cr_num(img, "width");
        s->height = (int)cr_num(img, "height");
        for (side = 0; side < 4; side++) {
            const json_value_t *arr = json_get(sides, side_keys[side]), *p;
            int n = 0;
            for (p = arr ? arr->child : NULL; p && n < CR_MAX_POINTS; p = p->next, n++) {
                s->pts[v][side][2 * n] = json_at(p, 0)->number;
                s->pts[v][side][2 * n + 1] = json_at(p, 1)->number;
            }
            s->views[v].pts[side] = s->pts[v][side];
            s->views[v].n[side] = n;
        }
        s->n_views++;
    }
    rc = s->n_views > 0 ? 0 : -1;
out:
    json_free(corners);
    json_free(ref);
    return rc;
}

#endif /* CALIB_REAL_H */
