/*
 * replay.c: runs a fuzz harness without libFuzzer, over committed inputs.
 *
 *   build/tests/fuzz/fuzz_obs FILE|DIR...
 *
 * Every regular file named (and every file in a directory named, in byte
 * order of the names) is read and handed to LLVMFuzzerTestOneInput once.
 * The input's name is printed before it runs, so a crash (a sanitizer
 * report or a broken FUZZ_CHECK, which aborts) is pinned to its input.
 * Exits 0 when every input ran, 1 when a file could not be read, 2 on
 * bad usage. This is how `make check` keeps every crash the fuzzers once
 * found fixed (tests/cli/fuzz_corpus.sh).
 */
#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "fuzz.h"

static int run_file(const char *path)
{
    FILE *f = fopen(path, "rb");
    uint8_t *buf = NULL;
    size_t len = 0, cap = 0;
    int rc = 0;

    if (!f) {
        fprintf(stderr, "replay: %s: %s\n", path, strerror(errno));
        return 1;
    }
    for (;;) {
        size_t got;
        if (len == cap) {
            uint8_t *nb = realloc(buf, cap ? 2 * cap : 4096);
            if (!nb) {
                fprintf(stderr, "replay: %s: out of memory\n", path);
                rc = 1;
                goto out;
            }
            buf = nb;
            cap = cap ? 2 * cap : 4096;
        }
        got = fread(buf + len, 1, cap - len, f);
        len += got;
        if (got == 0)
            break;
    }
    if (ferror(f)) {
        fprintf(stderr, "replay: %s: read error\n", path);
        rc = 1;
        goto out;
    }
    printf("input %s (%zu bytes)\n", path, len);
    fflush(stdout);
    /* An exact-size copy: a read one past the input is caught. */
    {
        uint8_t *exact = malloc(len ? len : 1);
        if (!exact) {
            rc = 1;
            goto out;
        }
        memcpy(exact, buf, len);
        LLVMFuzzerTestOneInput(exact, len);
        free(exact);
    }
out:
    free(buf);
    fclose(f);
    return rc;
}

static int by_name(const struct dirent **a, const struct dirent **b)
{
    return strcmp((*a)->d_name, (*b)->d_name);
}

static int run_path(const char *path, int *count)
{
    struct stat st;
    struct dirent **list;
    int n, i, rc = 0;

    if (stat(path, &st) != 0) {
        fprintf(stderr, "replay: %s: %s\n", path, strerror(errno));
        return 1;
    }
    if (!S_ISDIR(st.st_mode)) {
        (*count)++;
        return run_file(path);
    }
    n = scandir(path, &list, NULL, by_name);
    if (n < 0) {
        fprintf(stderr, "replay: %s: %s\n", path, strerror(errno));
        return 1;
    }
    for (i = 0; i < n; i++) {
        char full[4096];
        if (list[i]->d_name[0] != '.' &&
            snprintf(full, sizeof(full), "%s/%s", path, list[i]->d_name) < (int)sizeof(full)) {
            if (stat(full, &st) == 0 && S_ISREG(st.st_mode)) {
                (*count)++;
                rc |= run_file(full);
            }
        }
        free(list[i]);
    }
    free(list);
    return rc;
}

int main(int argc, char **argv)
{
    int i, rc = 0, count = 0;
    if (argc < 2) {
        fprintf(stderr, "usage: %s FILE|DIR...\n", argv[0]);
        return 2;
    }
    for (i = 1; i < argc; i++)
        rc |= run_path(argv[i], &count);
    printf("replayed %d inputs\n", count);
    return rc;
}
