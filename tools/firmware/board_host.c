/*
 * board_host.c: board.h on the host, so the firmware test program also
 * runs natively: stdio for the console, FW_ARGS for the command line, and
 * the compare mode that checks a target's report (FW_COMPARE=FILE, the
 * output of a qemu run) against the host's own values. No counters: the
 * instruction and stack figures come from the target.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "board.h"

void board_write(const char *s)
{
    fputs(s, stdout);
}

void board_exit(int status)
{
    fflush(stdout);
    exit(status);
}

void board_cmdline(char *buf, size_t size)
{
    const char *a = getenv("FW_ARGS");
    if (size == 0)
        return;
    snprintf(buf, size, "fw_test %s", a ? a : "");
}

void board_count_start(void)
{
}

uint64_t board_count_instructions(void)
{
    return 0;
}

uint32_t board_count_interrupts(void)
{
    return 0;
}

void board_stack_paint(void)
{
}

size_t board_stack_used(void)
{
    return 0;
}

const char *board_name(void)
{
    return "host";
}

/* ---- compare mode ------------------------------------------------------------ */

#define MAX_EXPECTED 4096

typedef struct {
    char name[96];
    uint64_t bits;
    int used;
} expected_t;

static expected_t expected[MAX_EXPECTED];
static int n_expected = -1; /* -1: not loaded yet */

/* Reads "value NAME HEX ..." and "int NAME N" lines of a target's report. */
static void expected_load(void)
{
    const char *path = getenv("FW_COMPARE");
    char line[512];
    FILE *f;

    n_expected = 0;
    if (!path)
        return;
    f = fopen(path, "r");
    if (!f) {
        fprintf(stderr, "fw_test: cannot open FW_COMPARE=%s\n", path);
        exit(2);
    }
    while (fgets(line, sizeof(line), f)) {
        char kind[16], name[96], val[64];
        if (sscanf(line, "%15s %95s %63s", kind, name, val) != 3)
            continue;
        if (strcmp(kind, "value") != 0 && strcmp(kind, "int") != 0)
            continue;
        if (n_expected == MAX_EXPECTED) {
            fprintf(stderr, "fw_test: more than %d values in %s\n", MAX_EXPECTED, path);
            exit(2);
        }
        memcpy(expected[n_expected].name, name, sizeof(name));
        expected[n_expected].bits = strtoull(val, NULL, strcmp(kind, "value") == 0 ? 16 : 10);
        expected[n_expected].used = 0;
        n_expected++;
    }
    fclose(f);
}

int board_expected(const char *name, uint64_t *bits)
{
    int i;
    if (n_expected < 0)
        expected_load();
    if (!getenv("FW_COMPARE"))
        return -1;
    for (i = 0; i < n_expected; i++)
        if (!expected[i].used && strcmp(expected[i].name, name) == 0) {
            expected[i].used = 1;
            *bits = expected[i].bits;
            return 1;
        }
    return 0;
}

int board_expected_unused(void)
{
    int i, n = 0;
    if (n_expected < 0)
        expected_load();
    for (i = 0; i < n_expected; i++)
        if (!expected[i].used) {
            printf("compare %s only-on-target FAIL\n", expected[i].name);
            n++;
        }
    return n;
}
