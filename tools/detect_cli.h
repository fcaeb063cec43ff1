/*
 * detect_cli.h: the detection options `rectcal detect` and `rectcal
 * calibrate` share (one parser, one help text).
 */
#ifndef RECTCAL_DETECT_CLI_H
#define RECTCAL_DETECT_CLI_H

#include <stddef.h>

#include "rectcal/detect.h"

#define DETECT_CLI_HELP                                                                          \
    "  --polarity P      auto | bright-on-dark, or bright (inside brighter: paper on a desk,\n"  \
    "                    a lit screen, the inner edge of a printed dark frame) |\n"             \
    "                    dark-on-bright, or dark; default auto (rectcald's names too)\n"        \
    "  --min-area F      smallest quad, fraction of the image area; default 0.02\n"             \
    "  --aspect-range A,B  image aspect accepted (longer / shorter pair of sides); default 1,6\n" \
    "  --roi X,Y,W,H     search only this region (pixels)\n"                                   \
    "  --min-contrast G  grey levels across an edge; default 20\n"                             \
    "  --max-blur S      edge blur sigma (px) above which a frame is 'blurred'; default 2.5\n"  \
    "  --points N        edge points per side, 8..1024; default 100\n"

/*
 * Parses the detection option at argv[*i] into p (advancing *i past its
 * value). Returns 1 when it was one (and valid), 0 when argv[*i] is not a
 * detection option, -1 when it is one with a bad value (msg says why).
 */
int detect_cli_parse_option(rectcal_detect_params_t *p, int argc, char **argv, int *i, char *msg,
                            size_t msg_size);

/* The same for cli_scan (cli.h): ctx is the rectcal_detect_params_t. */
int detect_cli_option(void *ctx, int argc, char **argv, int *i, char *msg, size_t msg_size);

/*
 * 1 when p's --roi does not lie inside a width x height frame (the
 * detector's own rule, which refuses it as bad_argument), with msg saying
 * so with the numbers and what to give instead; 0 when it fits (or there
 * is none).
 */
int detect_cli_roi_outside(const rectcal_detect_params_t *p, int width, int height, char *msg,
                           size_t msg_size);

#endif /* RECTCAL_DETECT_CLI_H */
