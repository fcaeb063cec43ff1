/*
 * obs.h: the observation file ("rectcal-obs 1", DESIGN.md) read into the
 * library's view arrays, and written back.
 *
 *   rectcal-obs 1
 *   image <width> <height>
 *   view <name>
 *   side AB <n>
 *   <u> <v>          n lines, from A to B
 *   side BC <n>      then CD, DA
 *   ...
 *
 * The reader is strict, and every error names the file and the line and
 * says what to do:
 *   - the first line that is not blank or a comment is the header
 *     "rectcal-obs 1" (another version is refused by number);
 *   - "image W H" (positive integers) comes once, before the first view,
 *     and is the same in every file read into one set;
 *   - "view NAME": NAME is [A-Za-z0-9._-]+, at most OBS_NAME_MAX - 1
 *     bytes, unique across every file read into one set;
 *   - each view has the sides AB, BC, CD, DA exactly once, in that order,
 *     each "side XY n" with 2 <= n <= OBS_MAX_POINTS_PER_SIDE followed by
 *     exactly n point lines "u v";
 *   - numbers are C-locale decimals: [+-]digits[.digits][e[+-]digits]
 *     (or .digits); nan, inf, hex floats, decimal commas and values that
 *     overflow a double are errors;
 *   - tokens are separated by spaces or tabs; a line may end in LF or CRLF;
 *     blank lines and lines whose first non-blank character is '#' are
 *     ignored anywhere; any other text (including a trailing comment after
 *     data) is an error.
 * A file must hold at least one view.
 *
 * Memory: the set owns its arrays on the heap (host-side only); obs_free
 * releases them. views[] is ready for rectcal_calib_solve().
 */
#ifndef RECTCAL_OBS_H
#define RECTCAL_OBS_H

#include <stdio.h>

#include "rectcal.h"

#define OBS_NAME_MAX 64 /* bytes of a view name, with its NUL */
#define OBS_MAX_POINTS_PER_SIDE 1000000
#define OBS_MAX_IMAGE_SIDE 1000000 /* pixels */
#define OBS_PATH_MAX 1024

typedef enum {
    OBS_OK = 0,
    OBS_ERR_IO,    /* the file cannot be opened or read */
    OBS_ERR_PARSE, /* the file breaks the grammar or the rules above */
    OBS_ERR_MEMORY /* out of memory */
} obs_status_t;

typedef struct {
    obs_status_t status;
    char file[OBS_PATH_MAX]; /* the file the error is in */
    int line;                /* its line, from 1; 0 when about the whole file */
    char message[OBS_PATH_MAX + 512]; /* "FILE:LINE: what; what to do" */
} obs_error_t;

typedef struct {
    int file; /* index into obs_set_t.files */
    int line; /* line of "view NAME" */
} obs_origin_t;

typedef struct {
    int width, height; /* pixels; 0 until the first file's image line */
    int n_views;
    rectcal_view_t *views; /* (n_views); each side's points on the heap */
    char **names;          /* (n_views) view names */
    obs_origin_t *origins; /* (n_views) where each view was read */
    int n_files;
    char **files;          /* (n_files) paths (or stream names) read */
    int image_file, image_line; /* where the image size was first given */
    int cap;               /* allocated length of views, names, origins */
} obs_set_t;

void obs_init(obs_set_t *set);
void obs_free(obs_set_t *set);

/* Appends the views of one file (or stream, named name in messages) to
 * set. On error returns the status, fills *err, and leaves set holding
 * only the views of earlier successful calls. */
obs_status_t obs_read_file(obs_set_t *set, const char *path, obs_error_t *err);
obs_status_t obs_read_stream(obs_set_t *set, FILE *in, const char *name, obs_error_t *err);

/* The largest n[s] over all sides of all views (0 when empty). */
int obs_max_points_per_side(const obs_set_t *set);

/* 1 when name is a valid view name: [A-Za-z0-9._-]+, < OBS_NAME_MAX bytes. */
int obs_name_valid(const char *name);

/* 1 when tok is a C-locale decimal number as the grammar above allows,
 * and its value is finite (stored in *value). */
int obs_parse_number(const char *tok, double *value);

/*
 * Writes one observation file: header, image, each view with its four
 * sides, numbers as %.17g (so reading it back gives the same bits).
 * comment (may be NULL) is written first, each of its lines prefixed
 * with "# ". Returns 0; -EINVAL when a name is invalid, a side has fewer
 * than 2 points, a coordinate is not finite or the size is not positive
 * (nothing is written then); when the stream fails, the write's -errno
 * (atomic_stream_error: -ENOSPC on a full disk), -EIO if unknown.
 */
int obs_write(FILE *out, int width, int height, const rectcal_view_t *views,
              const char *const *names, int n_views, const char *comment);

#endif /* RECTCAL_OBS_H */
