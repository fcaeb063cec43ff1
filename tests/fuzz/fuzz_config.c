/*
 * fuzz_config.c: rectcald's config parser (daemon/config.c) on any bytes.
 *
 * Input: one mode byte, then
 *   even: the text of a config file, loaded with cfg_load;
 *   odd:  NUL-separated key, value, key, value... set with cfg_set, as the
 *         command line does (--key value).
 * What must hold: cfg_load and cfg_set return 0 or -1; on -1 the message
 * names where ("PATH:LINE: " for a file); on 0, cfg_check decides without
 * crashing, and what cfg_print writes loads back (cfg_load) to the same
 * settings, key by key (config.h: "cfg_load reads it back"; a replay
 * directory that is not played is printed commented out, and reads back as
 * none).
 *
 * The file lives in a memfd (a regular file to fstat, no trace on disk),
 * opened by its /proc/self/fd path.
 */
#define _GNU_SOURCE 1 /* memfd_create */
#include <sys/mman.h>
#include <unistd.h>

#include "config.h"
#include "fuzz.h"

static int memfd = -1, memfd2 = -1;
static char path1[64], path2[64];

static int put_file(int fd, const void *bytes, size_t len)
{
    if (ftruncate(fd, 0) != 0 || pwrite(fd, bytes, len, 0) != (ssize_t)len)
        return -1;
    return 0;
}

static int open_files(void)
{
    if (memfd >= 0)
        return 0;
    memfd = memfd_create("fuzz-config", 0);
    memfd2 = memfd_create("fuzz-config-printed", 0);
    if (memfd < 0 || memfd2 < 0)
        return -1;
    snprintf(path1, sizeof(path1), "/proc/self/fd/%d", memfd);
    snprintf(path2, sizeof(path2), "/proc/self/fd/%d", memfd2);
    return 0;
}

/* The settings of a and b are the same (origins aside). */
static void check_same(const cfg_t *a, const cfg_t *b)
{
#define SAME_STR_(key) FUZZ_CHECK(strcmp(a->key, b->key) == 0);
#define SAME_INT_(key) FUZZ_CHECK(a->key == b->key);
#define SAME_DBL_(key) FUZZ_CHECK(memcmp(&a->key, &b->key, sizeof(double)) == 0 || a->key == b->key);
#define SAME_ASPECT_(key) SAME_DBL_(key)
#define SAME_BOOL_(key) SAME_INT_(key)
#define SAME_ENUM_(key) SAME_INT_(key)
#define SAME_(key, kind, choices, lo, hi, zero, def, doc) SAME_##kind##_(key)
    CFG_KEY_LIST(SAME_)
#undef SAME_
#undef SAME_STR_
#undef SAME_INT_
#undef SAME_DBL_
#undef SAME_ASPECT_
#undef SAME_BOOL_
#undef SAME_ENUM_
}

static void check_print_reloads(const cfg_t *c)
{
    char *text = NULL, err[CFG_STR_MAX + 256];
    size_t len = 0;
    FILE *out = open_memstream(&text, &len);
    static cfg_t back, want;
    if (!out)
        return;
    cfg_print(c, out);
    fclose(out);
    if (put_file(memfd2, text, len) != 0) {
        free(text);
        return;
    }
    cfg_defaults(&back);
    err[0] = '\0';
    if (cfg_load(&back, path2, err, sizeof(err)) != 0) {
        fprintf(stderr, "printed config does not load: %s\n--- printed:\n%s", err, text);
        FUZZ_CHECK(!"cfg_print output loads back");
    }
    /* a replay directory that is not played is printed commented out
     * (config.h): it reads back as none, which means the same */
    want = *c;
    if (want.source != CFG_SOURCE_REPLAY)
        want.replay[0] = '\0';
    check_same(&want, &back);
    free(text);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static cfg_t c;
    char err[CFG_STR_MAX + 256];
    int rc = 0;

    if (open_files() != 0 || size == 0)
        return 0;
    cfg_defaults(&c);
    err[0] = '\0';
    if (!(data[0] & 1)) {
        if (put_file(memfd, data + 1, size - 1) != 0)
            return 0;
        rc = cfg_load(&c, path1, err, sizeof(err));
        FUZZ_CHECK(rc == 0 || rc == -1);
        if (rc != 0)
            FUZZ_CHECK(strncmp(err, path1, strlen(path1)) == 0);
    } else {
        /* key\0value\0key\0value...: a pair cut short is left out */
        size_t n;
        fuzz_cursor_t cur = fuzz_cursor(data + 1, size - 1);
        char *buf = (char *)fuzz_rest(&cur, &n, 1), *p = buf, *end;
        if (!buf)
            return 0;
        end = buf + n;
        while (p < end && rc == 0) {
            char *key = p, *value = p + strlen(p) + 1;
            if (value >= end)
                break;
            p = value + strlen(value) + 1;
            rc = cfg_set(&c, key, value, "command line", 0, err, sizeof(err));
            FUZZ_CHECK(rc == 0 || rc == -1);
            if (rc != 0)
                FUZZ_CHECK(strncmp(err, "command line: ", 14) == 0);
        }
        free(buf);
    }
    if (rc == 0) {
        int ck = cfg_check(&c, err, sizeof(err));
        FUZZ_CHECK(ck == 0 || ck == -1);
        check_print_reloads(&c);
    }
    return 0;
}
