/*
 * fuzz.h: what the libFuzzer harnesses (tests/fuzz/fuzz_*.c) share.
 *
 * Each harness defines LLVMFuzzerTestOneInput(data, size) and nothing
 * else that is global. It is built two ways:
 *   - `make fuzz`: with clang -fsanitize=fuzzer,address,undefined under
 *     build/fuzz/, and run by `make fuzz-run FUZZ_SECONDS=60` on its seed
 *     corpus tests/fuzz/corpus/<harness>/;
 *   - in `make check`: with the ordinary compiler (and the sanitizers when
 *     SANITIZE=1), linked with tests/fuzz/replay.c instead of libFuzzer, and
 *     run by tests/cli/fuzz_corpus.sh over every committed input: the seeds
 *     and the crashes found (tests/fuzz/regress/<harness>/), so a crash once
 *     found stays fixed.
 * A harness checks the contract of what it calls (finite numbers on
 * success, statuses in range, round trips) and calls FUZZ_CHECK, which
 * traps: libFuzzer reports it as a crash with the input that caused it.
 *
 * The input is consumed from the front by a cursor: fixed-size fields
 * first (shapes, flags), then the bulk (points, pixels, text). Reading past
 * the end yields zeros, so every input is a valid one.
 */
#ifndef RECTCAL_FUZZ_H
#define RECTCAL_FUZZ_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* A broken contract: say which, then trap (libFuzzer and the replay
 * driver both report the signal and the input). */
#define FUZZ_CHECK(cond)                                                                 \
    do {                                                                                 \
        if (!(cond)) {                                                                   \
            fprintf(stderr, "%s:%d: contract broken: %s\n", __FILE__, __LINE__, #cond);   \
            abort();                                                                     \
        }                                                                                \
    } while (0)

typedef struct {
    const uint8_t *p;
    size_t left;
} fuzz_cursor_t;

static inline fuzz_cursor_t fuzz_cursor(const uint8_t *data, size_t size)
{
    fuzz_cursor_t c;
    c.p = data;
    c.left = size;
    return c;
}

static inline void fuzz_take(fuzz_cursor_t *c, void *out, size_t n)
{
    size_t k = n < c->left ? n : c->left;
    memset(out, 0, n);
    if (k)
        memcpy(out, c->p, k);
    c->p += k;
    c->left -= k;
}

static inline unsigned fuzz_u8(fuzz_cursor_t *c)
{
    uint8_t v;
    fuzz_take(c, &v, 1);
    return v;
}

static inline unsigned fuzz_u16(fuzz_cursor_t *c)
{
    uint8_t b[2];
    fuzz_take(c, b, 2);
    return (unsigned)b[0] | (unsigned)b[1] << 8;
}

static inline uint32_t fuzz_u32(fuzz_cursor_t *c)
{
    uint8_t b[4];
    fuzz_take(c, b, 4);
    return (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
}

static inline int16_t fuzz_i16(fuzz_cursor_t *c)
{
    unsigned v = fuzz_u16(c);
    return (int16_t)(v >= 0x8000u ? (int)v - 0x10000 : (int)v);
}

/* Any 64-bit pattern as a double: NaN, infinities, denormals included. */
static inline double fuzz_f64(fuzz_cursor_t *c)
{
    double d;
    fuzz_take(c, &d, sizeof(d));
    return d;
}

/* A copy of the rest of the input in its own allocation of exactly its
 * size (so AddressSanitizer sees any read past it), with a NUL after it
 * when nul is 1 (not counted in *n). NULL when out of memory. */
static inline uint8_t *fuzz_rest(fuzz_cursor_t *c, size_t *n, int nul)
{
    uint8_t *b = malloc(c->left + (nul ? 1 : 0) + (c->left == 0 && !nul));
    if (!b)
        return NULL;
    if (c->left)
        memcpy(b, c->p, c->left);
    if (nul)
        b[c->left] = 0;
    *n = c->left;
    c->p += c->left;
    c->left = 0;
    return b;
}

#endif /* RECTCAL_FUZZ_H */
