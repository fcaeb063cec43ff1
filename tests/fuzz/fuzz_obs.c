/*
 * fuzz_obs.c: the observation-file reader (tools/common/obs.c) on any
 * bytes.
 *
 * Input: one byte that splits the rest into two "files" read into one set
 * (0: all of it is one file; else the first file is that share of the
 * rest), then the files' text. What must hold:
 *   - the reader returns one of its statuses and, on error, a message that
 *     names the file ("file1" or "file2") and leaves the set with only the
 *     views of the files read before;
 *   - on success every view has 4 sides of 2 or more finite points, a valid
 *     and unique name, and the image size is positive;
 *   - what obs_write makes of the set reads back to the same bits
 *     (%.17g round trip), the same names and the same size.
 */

#include <math.h>

#include "fuzz.h"
#include "obs.h"

static obs_status_t read_part(obs_set_t *set, const uint8_t *text, size_t len, const char *name,
                              obs_error_t *err)
{
    /* fmemopen refuses a zero-sized buffer: an empty file is one newline
     * short of "nothing", which the grammar treats the same. */
    static char empty[1] = {'\n'};
    FILE *in = len ? fmemopen((void *)text, len, "r") : fmemopen(empty, 1, "r");
    obs_status_t st;
    if (!in)
        return OBS_ERR_MEMORY;
    st = obs_read_stream(set, in, name, err);
    fclose(in);
    if (st != OBS_OK && st != OBS_ERR_MEMORY) {
        FUZZ_CHECK(st == OBS_ERR_PARSE || st == OBS_ERR_IO);
        FUZZ_CHECK(strncmp(err->message, name, strlen(name)) == 0);
        FUZZ_CHECK(strcmp(err->file, name) == 0);
    }
    return st;
}

static void check_set(const obs_set_t *set)
{
    int i, j, s, k;
    FUZZ_CHECK(set->width > 0 && set->height > 0);
    FUZZ_CHECK(set->width <= OBS_MAX_IMAGE_SIDE && set->height <= OBS_MAX_IMAGE_SIDE);
    FUZZ_CHECK(set->n_views > 0);
    for (i = 0; i < set->n_views; i++) {
        FUZZ_CHECK(obs_name_valid(set->names[i]));
        for (j = 0; j < i; j++)
            FUZZ_CHECK(strcmp(set->names[i], set->names[j]) != 0);
        for (s = 0; s < 4; s++) {
            FUZZ_CHECK(set->views[i].n[s] >= 2 && set->views[i].n[s] <= OBS_MAX_POINTS_PER_SIDE);
            for (k = 0; k < 2 * set->views[i].n[s]; k++)
                FUZZ_CHECK(isfinite(set->views[i].pts[s][k]));
        }
    }
}

/* obs_write, then read back: the same set, bit for bit. */
static void check_round_trip(const obs_set_t *set)
{
    char *text = NULL;
    size_t len = 0;
    FILE *out = open_memstream(&text, &len);
    obs_set_t back;
    obs_error_t err;
    int i, s;

    if (!out)
        return;
    FUZZ_CHECK(obs_write(out, set->width, set->height, set->views,
                         (const char *const *)set->names, set->n_views, "round trip\n#x") == 0);
    fclose(out);
    obs_init(&back);
    if (read_part(&back, (const uint8_t *)text, len, "written", &err) != OBS_OK) {
        fprintf(stderr, "round trip refused: %s\n", err.message);
        FUZZ_CHECK(!"obs_write output reads back");
    }
    FUZZ_CHECK(back.width == set->width && back.height == set->height);
    FUZZ_CHECK(back.n_views == set->n_views);
    for (i = 0; i < set->n_views; i++) {
        FUZZ_CHECK(strcmp(back.names[i], set->names[i]) == 0);
        for (s = 0; s < 4; s++) {
            FUZZ_CHECK(back.views[i].n[s] == set->views[i].n[s]);
            FUZZ_CHECK(memcmp(back.views[i].pts[s], set->views[i].pts[s],
                              2 * sizeof(double) * (size_t)set->views[i].n[s]) == 0);
        }
    }
    obs_free(&back);
    free(text);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_cursor_t c = fuzz_cursor(data, size);
    unsigned split = fuzz_u8(&c);
    size_t n1, n2, total;
    uint8_t *text = fuzz_rest(&c, &total, 0);
    obs_set_t set;
    obs_error_t err;
    obs_status_t st;
    int views1 = 0;

    if (!text)
        return 0;
    n1 = split ? total * split / 256 : total;
    n2 = total - n1;
    obs_init(&set);
    st = read_part(&set, text, n1, "file1", &err);
    if (st == OBS_OK) {
        check_set(&set);
        views1 = set.n_views;
        if (split) {
            st = read_part(&set, text + n1, n2, "file2", &err);
            if (st != OBS_OK)
                FUZZ_CHECK(set.n_views == views1 && set.n_files == 1);
        }
    } else {
        FUZZ_CHECK(set.n_views == 0 && set.n_files == 0 && set.width == 0);
    }
    if (set.n_views > 0) {
        check_set(&set);
        check_round_trip(&set);
        FUZZ_CHECK(obs_max_points_per_side(&set) >= 2);
    }
    obs_free(&set);
    free(text);
    return 0;
}
