/*
 * board.h: the little a firmware test needs from its board, the same
 * calls on the emulated Cortex-M (board_mps2.c: semihosting and SysTick)
 * and on the host (board_host.c: stdio), so one test program runs on both
 * and their outputs can be compared line by line.
 */
#ifndef RECTCAL_BOARD_H
#define RECTCAL_BOARD_H

#include <stddef.h>
#include <stdint.h>

/* Writes a NUL-terminated string to the console (semihosting SYS_WRITE0). */
void board_write(const char *s);

/* Ends the program with an exit status the host sees (qemu's own). */
void board_exit(int status);

/* The command line (qemu -append), "" when none; at most size - 1 chars. */
void board_cmdline(char *buf, size_t size);

/* Instructions executed since board_count_start(): qemu -icount shift=0
 * ties the virtual clock to the instruction count (1 ns per instruction)
 * and SysTick counts that clock at the CPU frequency, so instructions =
 * ticks * 1e9 / f_cpu. Returns 0 on the host (nothing to count). The
 * resolution is one tick (40 instructions at 25 MHz). */
void board_count_start(void);
uint64_t board_count_instructions(void);
/* SysTick interrupts taken since start (each pushes a frame on the stack). */
uint32_t board_count_interrupts(void);

/* Stack high-water mark: paint the free stack below the caller, run, then
 * ask how many bytes below the painting call were touched. 0 on the host. */
void board_stack_paint(void);
size_t board_stack_used(void);

/* Big buffers (frames, workspaces) go to the boards' 16 MiB PSRAM; on
 * the host they are ordinary static arrays. */
#if defined(__arm__) && !defined(__linux__)
#define BOARD_PSRAM __attribute__((section(".psram")))
#else
#define BOARD_PSRAM
#endif

/* A name for the target in reports ("cortex-m7", "host"). */
const char *board_name(void);

/* Compare mode (host only, FW_COMPARE=FILE): the bits of the value a
 * target run reported under `name` in FILE. 1 found, 0 absent, -1 when
 * not comparing (always on the target). board_expected_unused() counts
 * the file's values never asked for, printing each through board_write. */
int board_expected(const char *name, uint64_t *bits);
int board_expected_unused(void);

#endif /* RECTCAL_BOARD_H */
