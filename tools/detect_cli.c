/*
 * detect_cli.c: the detection options of `rectcal detect` and `rectcal
 * calibrate` (detect_cli.h).
 */
#include "detect_cli.h"

#include <stdio.h>
#include <string.h>

#include "cli.h"

int detect_cli_parse_option(rectcal_detect_params_t *p, int argc, char **argv, int *i, char *msg,
                            size_t msg_size)
{
    const char *a = argv[*i], *v;
    double d[2];
    long n;
    if (strcmp(a, "--polarity") == 0) {
        v = cli_value(argc, argv, i);
        if (v && strcmp(v, "auto") == 0)
            p->polarity = RECTCAL_POLARITY_AUTO;
        else if (v && (strcmp(v, "bright-on-dark") == 0 || strcmp(v, "bright") == 0))
            p->polarity = RECTCAL_POLARITY_BRIGHT_ON_DARK;
        else if (v && (strcmp(v, "dark-on-bright") == 0 || strcmp(v, "dark") == 0))
            p->polarity = RECTCAL_POLARITY_DARK_ON_BRIGHT;
        else {
            /* the names of rectcald's config key `polarity`, and their short forms */
            snprintf(msg, msg_size,
                     "--polarity needs auto, bright-on-dark (or bright) or dark-on-bright (or dark)");
            return -1;
        }
        return 1;
    }
    if (strcmp(a, "--min-area") == 0) {
        if (!cli_parse_double(cli_value(argc, argv, i), &d[0]) || d[0] < 0.0 || d[0] > 1.0) {
            snprintf(msg, msg_size, "--min-area needs a fraction of the image from 0 to 1");
            return -1;
        }
        p->min_area_frac = d[0];
        return 1;
    }
    if (strcmp(a, "--aspect-range") == 0) {
        if (!cli_parse_pair(cli_value(argc, argv, i), d) || d[0] < 1.0 || d[1] < d[0] ||
            d[1] > 1e3) {
            snprintf(msg, msg_size, "--aspect-range needs MIN,MAX with 1 <= MIN <= MAX");
            return -1;
        }
        p->min_aspect = d[0];
        p->max_aspect = d[1];
        return 1;
    }
    if (strcmp(a, "--roi") == 0) {
        const char *s = cli_value(argc, argv, i);
        long r[4];
        int k;
        char buf[128], *tok, *save = NULL;
        if (!s || strlen(s) >= sizeof(buf)) {
            snprintf(msg, msg_size, "--roi needs X,Y,W,H in pixels");
            return -1;
        }
        strcpy(buf, s);
        for (k = 0, tok = strtok_r(buf, ",", &save); k < 4 && tok;
             k++, tok = strtok_r(NULL, ",", &save))
            if (!cli_parse_int(tok, k < 2 ? 0 : 1, 1000000, &r[k]))
                break;
        if (k != 4 || tok) {
            snprintf(msg, msg_size, "--roi needs X,Y,W,H in pixels (W, H > 0)");
            return -1;
        }
        p->roi_x = (int)r[0];
        p->roi_y = (int)r[1];
        p->roi_w = (int)r[2];
        p->roi_h = (int)r[3];
        return 1;
    }
    if (strcmp(a, "--min-contrast") == 0) {
        if (!cli_parse_double(cli_value(argc, argv, i), &d[0]) || d[0] < 1.0 || d[0] > 255.0) {
            snprintf(msg, msg_size, "--min-contrast needs grey levels from 1 to 255");
            return -1;
        }
        p->min_contrast = d[0];
        return 1;
    }
    if (strcmp(a, "--max-blur") == 0) {
        if (!cli_parse_double(cli_value(argc, argv, i), &d[0]) || d[0] <= 0.0 || d[0] > 8.0) {
            snprintf(msg, msg_size, "--max-blur needs a blur sigma in pixels, above 0 and up to 8");
            return -1;
        }
        p->max_blur_px = d[0];
        return 1;
    }
    if (strcmp(a, "--points") == 0) {
        if (!cli_parse_int(cli_value(argc, argv, i), 8, RECTCAL_DETECT_MAX_POINTS_PER_SIDE, &n)) {
            snprintf(msg, msg_size, "--points needs a count from 8 to %d",
                     RECTCAL_DETECT_MAX_POINTS_PER_SIDE);
            return -1;
        }
        p->points_per_side = (int)n;
        return 1;
    }
    return 0;
}


int detect_cli_option(void *ctx, int argc, char **argv, int *i, char *msg, size_t msg_size)
{
    return detect_cli_parse_option(ctx, argc, argv, i, msg, msg_size);
}

int detect_cli_roi_outside(const rectcal_detect_params_t *p, int width, int height, char *msg,
                           size_t msg_size)
{
    if (p->roi_w <= 0 || p->roi_h <= 0)
        return 0; /* none: the whole frame */
    if (p->roi_x >= 0 && p->roi_y >= 0 && p->roi_x <= width - p->roi_w &&
        p->roi_y <= height - p->roi_h)
        return 0;
    snprintf(msg, msg_size,
             "--roi %d,%d,%d,%d reaches outside the %dx%d frame (x + w must be at most %d, "
             "y + h at most %d); give a region inside it, or leave --roi out for the whole frame",
             p->roi_x, p->roi_y, p->roi_w, p->roi_h, width, height, width, height);
    return 1;
}
