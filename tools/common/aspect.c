/*
 * aspect.c: the aspect-ratio parser (aspect.h).
 */
#include "aspect.h"

#include <math.h>
#include <string.h>

#include "cnum.h"

typedef struct {
    const char *name;
    double ratio; /* |AB| / |BC| with AB the long side */
} preset_t;

/* ISO 216 A series (1 : sqrt 2), US letter (8.5 x 11 in), US legal
 * (8.5 x 14 in). */
static const preset_t presets[] = {
    {"a3", 1.4142135623730951}, {"a4", 1.4142135623730951}, {"a5", 1.4142135623730951},
    {"letter", 11.0 / 8.5},     {"legal", 14.0 / 8.5},
};

static int positive(double v) { return isfinite(v) && v > 0.0; }

int aspect_parse(const char *s, double *out)
{
    const char *colon;
    double w, h;
    size_t i, n;
    if (!s)
        return -1;
    n = strlen(s);
    for (i = 0; i < sizeof(presets) / sizeof(presets[0]); i++) {
        size_t k = strlen(presets[i].name);
        if (strncmp(s, presets[i].name, k) != 0)
            continue;
        if (n == k || strcmp(s + k, "-landscape") == 0) {
            *out = presets[i].ratio;
            return 0;
        }
        if (strcmp(s + k, "-portrait") == 0) {
            *out = 1.0 / presets[i].ratio;
            return 0;
        }
    }
    colon = strchr(s, ':');
    if (colon) {
        char buf[64];
        size_t len = (size_t)(colon - s);
        if (len >= sizeof(buf))
            return -1;
        memcpy(buf, s, len);
        buf[len] = '\0';
        if (cnum_double(buf, &w) != 0 || cnum_double(colon + 1, &h) != 0 || !positive(w) ||
            !positive(h) || !positive(w / h))
            return -1;
        *out = w / h;
        return 0;
    }
    if (cnum_double(s, &w) != 0 || !positive(w))
        return -1;
    *out = w;
    return 0;
}
