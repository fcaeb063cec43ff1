/*
 * scene_json.c: the scene file reader and writer (scene_json.h), on top of
 * the shared JSON reader (json.h), which gives every value its line.
 */
#include "scene_json.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

/* The largest integer a JSON number (a double) holds exactly. */
#define MAX_EXACT_INT 9007199254740992.0

typedef struct {
    scene_file_t *sf;
    const char *name;
} ctx_t;

static int fail(ctx_t *c, int line, const char *fmt, ...)
{
    va_list ap;
    int n;
    c->sf->err_line = line;
    if (line > 0)
        n = snprintf(c->sf->err, sizeof(c->sf->err), "%s:%d: ", c->name, line);
    else
        n = snprintf(c->sf->err, sizeof(c->sf->err), "%s: ", c->name);
    if (n >= 0 && (size_t)n < sizeof(c->sf->err)) {
        va_start(ap, fmt);
        vsnprintf(c->sf->err + n, sizeof(c->sf->err) - (size_t)n, fmt, ap);
        va_end(ap);
    }
    return -1;
}

static const char *type_name(json_type_t t)
{
    switch (t) {
    case JSON_NULL: return "null";
    case JSON_BOOL: return "a boolean";
    case JSON_NUMBER: return "a number";
    case JSON_STRING: return "a string";
    case JSON_ARRAY: return "an array";
    default: return "an object";
    }
}

/* Every member of obj is in known (NULL-terminated) and appears once. */
static int check_keys(ctx_t *c, const json_value_t *obj, const char *where,
                      const char *const *known)
{
    const json_value_t *m, *k;
    for (m = obj->child; m; m = m->next) {
        size_t i;
        int ok = 0;
        for (i = 0; known[i]; i++)
            if (strcmp(m->key, known[i]) == 0)
                ok = 1;
        if (!ok) {
            char list[256] = "";
            for (i = 0; known[i]; i++) {
                strncat(list, i ? ", " : "", sizeof(list) - strlen(list) - 1);
                strncat(list, known[i], sizeof(list) - strlen(list) - 1);
            }
            return fail(c, m->line, "unknown key '%.40s' in %s; the keys are %s", m->key, where,
                        list);
        }
        for (k = obj->child; k != m; k = k->next)
            if (strcmp(k->key, m->key) == 0)
                return fail(c, m->line, "key '%s' in %s appears twice (also line %d); keep one",
                            m->key, where, k->line);
    }
    return 0;
}

static const json_value_t *member(ctx_t *c, const json_value_t *obj, const char *key,
                                  const char *where, json_type_t type, int required)
{
    const json_value_t *v = json_get(obj, key);
    if (!v) {
        if (required)
            fail(c, obj->line, "%s needs the key '%s'", *where ? where : "the scene", key);
        return NULL;
    }
    if (v->type != type) {
        fail(c, v->line, "%s%s%s must be %s; got %s", where, *where ? "." : "", key,
             type_name(type), type_name(v->type));
        return NULL;
    }
    return v;
}

/* A number member in [lo, hi] (open at lo when lo_open). */
static int number(ctx_t *c, const json_value_t *obj, const char *where, const char *key,
                  double lo, int lo_open, double hi, const char *unit, double *out)
{
    const json_value_t *v = member(c, obj, key, where, JSON_NUMBER, 1);
    if (!v)
        return -1;
    if ((lo_open ? !(v->number > lo) : !(v->number >= lo)) || !(v->number <= hi)) {
        if (hi < 1e300)
            return fail(c, v->line, "%s.%s must be a number in %s%.10g, %.10g] (%s); got %.10g",
                        where, key, lo_open ? "(" : "[", lo, hi, unit, v->number);
        return fail(c, v->line, "%s.%s must be a number %s %.10g (%s); got %.10g", where, key,
                    lo_open ? ">" : ">=", lo, unit, v->number);
    }
    *out = v->number;
    return 0;
}

static int integer(ctx_t *c, const json_value_t *v, const char *what, double lo, double hi,
                   double *out)
{
    if (v->type != JSON_NUMBER || floor(v->number) != v->number || v->number < lo ||
        v->number > hi)
        return fail(c, v->line, "%s must be an integer from %.17g to %.17g", what, lo, hi);
    *out = v->number;
    return 0;
}

/* An array of exactly n finite numbers (n_max > n: from n to n_max). */
static int numbers(ctx_t *c, const json_value_t *v, const char *what, int n, int n_max,
                   double *out, int *count)
{
    const json_value_t *e;
    int i = 0;
    if (v->type != JSON_ARRAY || v->count < n || v->count > n_max) {
        if (n == n_max)
            return fail(c, v->line, "%s must be an array of %d numbers", what, n);
        return fail(c, v->line, "%s must be an array of %d to %d numbers", what, n, n_max);
    }
    for (e = v->child; e; e = e->next, i++) {
        if (e->type != JSON_NUMBER)
            return fail(c, e->line, "%s[%d] must be a number; got %s", what, i, type_name(e->type));
        out[i] = e->number;
    }
    if (count)
        *count = v->count;
    return 0;
}

static int read_camera(ctx_t *c, const json_value_t *root)
{
    static const char *const keys[] = {"fx", "fy", "u0", "v0", "width", "height", NULL};
    scene_t *s = &c->sf->scene;
    const json_value_t *cam = member(c, root, "camera", "", JSON_OBJECT, 1), *v;
    double w = 0, h = 0;
    if (!cam || check_keys(c, cam, "camera", keys) < 0)
        return -1;
    if (number(c, cam, "camera", "fx", 0, 1, HUGE_VAL, "pixels", &s->cam.fx) < 0 ||
        number(c, cam, "camera", "fy", 0, 1, HUGE_VAL, "pixels", &s->cam.fy) < 0 ||
        number(c, cam, "camera", "u0", -HUGE_VAL, 0, HUGE_VAL, "pixels", &s->cam.u0) < 0 ||
        number(c, cam, "camera", "v0", -HUGE_VAL, 0, HUGE_VAL, "pixels", &s->cam.v0) < 0)
        return -1;
    if (!(v = member(c, cam, "width", "camera", JSON_NUMBER, 1)) ||
        integer(c, v, "camera.width", 1, OBS_MAX_IMAGE_SIDE, &w) < 0)
        return -1;
    if (!(v = member(c, cam, "height", "camera", JSON_NUMBER, 1)) ||
        integer(c, v, "camera.height", 1, OBS_MAX_IMAGE_SIDE, &h) < 0)
        return -1;
    s->width = (int)w;
    s->height = (int)h;
    return 0;
}

static int read_views(ctx_t *c, const json_value_t *root)
{
    static const char *const keys[] = {"name", "angles_deg", "T", NULL};
    scene_t *s = &c->sf->scene;
    const json_value_t *views = member(c, root, "views", "", JSON_ARRAY, 1), *v;
    int i = 0, j;
    if (!views)
        return -1;
    if (views->count < 1 || views->count > SCENE_MAX_VIEWS)
        return fail(c, views->line, "views must hold 1 to %d views; it has %d", SCENE_MAX_VIEWS,
                    views->count);
    for (v = views->child; v; v = v->next, i++) {
        char where[32];
        const json_value_t *a;
        snprintf(where, sizeof(where), "views[%d]", i);
        if (v->type != JSON_OBJECT)
            return fail(c, v->line, "%s must be an object with angles_deg and T", where);
        if (check_keys(c, v, where, keys) < 0)
            return -1;
        if ((a = json_get(v, "name"))) {
            if (a->type != JSON_STRING || !obs_name_valid(a->string))
                return fail(c, a->line,
                            "%s.name must be a string of at most %d letters, digits, '.', '_' "
                            "and '-'",
                            where, OBS_NAME_MAX - 1);
            strcpy(c->sf->names[i], a->string);
        } else {
            snprintf(c->sf->names[i], OBS_NAME_MAX, "%d", i + 1);
        }
        for (j = 0; j < i; j++)
            if (strcmp(c->sf->names[j], c->sf->names[i]) == 0)
                return fail(c, v->line, "%s is named '%s' like views[%d]; view names are unique",
                            where, c->sf->names[i], j);
        if (!(a = member(c, v, "angles_deg", where, JSON_ARRAY, 1)))
            return -1;
        snprintf(where, sizeof(where), "views[%d].angles_deg", i);
        if (numbers(c, a, where, 3, 3, s->angles_deg[i], NULL) < 0)
            return -1;
        snprintf(where, sizeof(where), "views[%d]", i);
        if (!(a = member(c, v, "T", where, JSON_ARRAY, 1)))
            return -1;
        snprintf(where, sizeof(where), "views[%d].T", i);
        if (numbers(c, a, where, 3, 3, s->T[i], NULL) < 0)
            return -1;
        if (!(s->T[i][2] > 0))
            return fail(c, a->line,
                        "%s[2] must be > 0: the rectangle's centre lies in front of the camera",
                        where);
    }
    s->n_views = views->count;
    return 0;
}

static int read_noise(ctx_t *c, const json_value_t *root)
{
    static const char *const keys[] = {"type", "amplitude", NULL};
    scene_t *s = &c->sf->scene;
    const json_value_t *n = json_get(root, "noise"), *t;
    s->noise = SCENE_NOISE_NONE;
    s->noise_px = 0;
    if (!n)
        return 0;
    if (n->type != JSON_OBJECT)
        return fail(c, n->line, "noise must be an object {\"type\": ..., \"amplitude\": ...}");
    if (check_keys(c, n, "noise", keys) < 0 || !(t = member(c, n, "type", "noise", JSON_STRING, 1)))
        return -1;
    if (strcmp(t->string, "none") == 0)
        s->noise = SCENE_NOISE_NONE;
    else if (strcmp(t->string, "uniform") == 0)
        s->noise = SCENE_NOISE_UNIFORM;
    else if (strcmp(t->string, "gaussian") == 0)
        s->noise = SCENE_NOISE_GAUSSIAN;
    else
        return fail(c, t->line,
                    "noise.type must be \"none\", \"uniform\" or \"gaussian\"; got \"%.40s\"",
                    t->string);
    if (s->noise == SCENE_NOISE_NONE && !json_get(n, "amplitude"))
        return 0;
    return number(c, n, "noise", "amplitude", 0, 0, HUGE_VAL,
                  s->noise == SCENE_NOISE_GAUSSIAN ? "sigma, pixels" : "half-width, pixels",
                  &s->noise_px);
}

static int read_scene(ctx_t *c, const json_value_t *root)
{
    static const char *const keys[] = {"camera", "k",    "rectangle", "views",  "points_per_side",
                                       "noise",  "seed", "inverse",   "render", "description",
                                       "truth",  NULL};
    scene_t *s = &c->sf->scene;
    const json_value_t *v;
    double k[RECTCAL_MAX_RADIAL], rect[2], x = 0;
    int nk = 0, i;

    if (root->type != JSON_OBJECT)
        return fail(c, root->line, "a scene file is one JSON object; got %s",
                    type_name(root->type));
    if (check_keys(c, root, "the scene", keys) < 0 || read_camera(c, root) < 0)
        return -1;
    if ((v = json_get(root, "k"))) {
        if (numbers(c, v, "k", 0, RECTCAL_MAX_RADIAL, k, &nk) < 0)
            return -1;
        s->dist.n = nk;
        for (i = 0; i < nk; i++)
            s->dist.k[i] = k[i];
    }
    if (!(v = member(c, root, "rectangle", "", JSON_ARRAY, 1)) ||
        numbers(c, v, "rectangle", 2, 2, rect, NULL) < 0)
        return -1;
    if (!(rect[0] > 0) || !(rect[1] > 0))
        return fail(c, v->line, "rectangle is [|AB|, |BC|], two lengths > 0");
    s->ab = rect[0];
    s->bc = rect[1];
    if (read_views(c, root) < 0)
        return -1;
    if (!(v = member(c, root, "points_per_side", "", JSON_NUMBER, 1)) ||
        integer(c, v, "points_per_side", 2, SCENE_MAX_POINTS_PER_SIDE, &x) < 0)
        return -1;
    s->points_per_side = (int)x;
    if (read_noise(c, root) < 0)
        return -1;
    s->seed = 0;
    if ((v = json_get(root, "seed"))) {
        if (integer(c, v, "seed", 0, MAX_EXACT_INT, &x) < 0)
            return -1;
        s->seed = (uint64_t)x;
    }
    s->inverse = RECTCAL_INVERSE_NEWTON;
    if ((v = json_get(root, "inverse"))) {
        if (v->type == JSON_STRING && strcmp(v->string, "newton") == 0)
            s->inverse = RECTCAL_INVERSE_NEWTON;
        else if (v->type == JSON_STRING && strcmp(v->string, "paper15") == 0)
            s->inverse = RECTCAL_INVERSE_PAPER15;
        else
            return fail(c, v->line, "inverse must be \"newton\" or \"paper15\"");
    }
    if ((v = json_get(root, "description")) && v->type != JSON_STRING)
        return fail(c, v->line, "description must be a string");
    return 0;
}

scene_file_status_t scene_file_parse(scene_file_t *sf, const char *text, size_t len,
                                     const char *name)
{
    ctx_t c;
    char err[256];
    memset(sf, 0, sizeof(*sf));
    c.sf = sf;
    c.name = name ? name : "(scene)";
    sf->root = json_parse(text, len, err, sizeof(err));
    if (!sf->root) {
        /* json.h writes "line N: what". */
        int line = 0;
        const char *what = err;
        if (sscanf(err, "line %d: ", &line) == 1 && strchr(err, ':'))
            what = strchr(err, ':') + 2;
        fail(&c, line, "not valid JSON: %s", what);
        return SCENE_FILE_PARSE;
    }
    if (read_scene(&c, sf->root) < 0) {
        json_free(sf->root);
        sf->root = NULL;
        return SCENE_FILE_PARSE;
    }
    return SCENE_FILE_OK;
}

scene_file_status_t scene_file_load(scene_file_t *sf, const char *path)
{
    FILE *in = fopen(path, "rb");
    char *buf = NULL;
    size_t len = 0, cap = 0;
    scene_file_status_t st;
    memset(sf, 0, sizeof(*sf));
    if (!in) {
        snprintf(sf->err, sizeof(sf->err), "%s: cannot open: %s; check the path", path,
                 strerror(errno));
        return SCENE_FILE_IO;
    }
    for (;;) {
        size_t got;
        if (cap - len < 4096) {
            char *nb = realloc(buf, cap ? 2 * cap : 8192);
            if (!nb)
                break;
            buf = nb;
            cap = cap ? 2 * cap : 8192;
        }
        got = fread(buf + len, 1, cap - len, in);
        len += got;
        if (got == 0)
            break;
    }
    if (ferror(in) || !buf) {
        snprintf(sf->err, sizeof(sf->err), "%s: cannot read: %s", path,
                 buf ? strerror(errno) : "out of memory");
        free(buf);
        fclose(in);
        return SCENE_FILE_IO;
    }
    fclose(in);
    st = scene_file_parse(sf, buf, len, path);
    free(buf);
    return st;
}

void scene_file_free(scene_file_t *sf)
{
    json_free(sf->root);
    sf->root = NULL;
}

void scene_file_name_ptrs(const char *ptrs[SCENE_MAX_VIEWS], const scene_file_t *sf)
{
    int i;
    for (i = 0; i < SCENE_MAX_VIEWS; i++)
        ptrs[i] = sf->names[i];
}

static const char *noise_name(scene_noise_t n)
{
    switch (n) {
    case SCENE_NOISE_UNIFORM: return "uniform";
    case SCENE_NOISE_GAUSSIAN: return "gaussian";
    default: return "none";
    }
}

void scene_json_write_members(json_writer_t *w, const scene_t *s,
                              const char (*names)[OBS_NAME_MAX])
{
    int i;
    double rect[2];
    json_key(w, "camera");
    json_begin_object(w);
    json_kv_num(w, "fx", s->cam.fx);
    json_kv_num(w, "fy", s->cam.fy);
    json_kv_num(w, "u0", s->cam.u0);
    json_kv_num(w, "v0", s->cam.v0);
    json_kv_int(w, "width", s->width);
    json_kv_int(w, "height", s->height);
    json_end_object(w);
    json_kv_nums(w, "k", s->dist.k, s->dist.n);
    rect[0] = s->ab;
    rect[1] = s->bc;
    json_kv_nums(w, "rectangle", rect, 2);
    json_key(w, "views");
    json_begin_array(w);
    for (i = 0; i < s->n_views; i++) {
        json_begin_object(w);
        if (names)
            json_kv_str(w, "name", names[i]);
        json_kv_nums(w, "angles_deg", s->angles_deg[i], 3);
        json_kv_nums(w, "T", s->T[i], 3);
        json_end_object(w);
    }
    json_end_array(w);
    json_kv_int(w, "points_per_side", s->points_per_side);
    json_key(w, "noise");
    json_begin_object(w);
    json_kv_str(w, "type", noise_name(s->noise));
    json_kv_num(w, "amplitude", s->noise_px);
    json_end_object(w);
    json_kv_int(w, "seed", (long long)s->seed);
    json_kv_str(w, "inverse", s->inverse == RECTCAL_INVERSE_PAPER15 ? "paper15" : "newton");
}
