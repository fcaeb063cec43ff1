/*
 * board_mps2.c: startup, semihosting I/O, an instruction counter and a
 * stack meter for the MPS2 boards qemu emulates (AN500 Cortex-M7, AN386
 * Cortex-M4). Written from the ARMv7-M Architecture Reference Manual
 * (vector table B1.5.3, CPACR B3.2.20, SysTick B3.3) and ARM's
 * "Semihosting for AArch32 and AArch64" (SYS_WRITE0 0x04, SYS_GET_CMDLINE
 * 0x15, SYS_EXIT_EXTENDED 0x20); no vendor code.
 *
 * Reset: enable the FPU (CP10/CP11 full access) before any floating-point
 * instruction, copy .data from its load address, zero .bss and .psram,
 * call main, and report main's return value as the exit status.
 */
#include <stdint.h>

#include "board.h"

#ifndef BOARD_NAME
#define BOARD_NAME "cortex-m"
#endif
/* The MPS2 FPGA images run the CPU at 25 MHz (qemu: mps2.c SYSCLK_FRQ). */
#ifndef BOARD_CPU_HZ
#define BOARD_CPU_HZ 25000000u
#endif

extern uint32_t _sidata[], _sdata[], _edata[], _sbss[], _ebss[], _spsram[], _epsram[];
extern uint32_t _stack_limit[], _stack_top[];

int main(void);

/* ---- semihosting ---------------------------------------------------------- */

#define SYS_WRITE0 0x04
#define SYS_GET_CMDLINE 0x15
#define SYS_EXIT_EXTENDED 0x20
#define ADP_STOPPED_APPLICATION_EXIT 0x20026

static uint32_t semihost(uint32_t op, const void *arg)
{
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void board_write(const char *s)
{
    semihost(SYS_WRITE0, s);
}

void board_exit(int status)
{
    uint32_t block[2];
    block[0] = ADP_STOPPED_APPLICATION_EXIT;
    block[1] = (uint32_t)status;
    for (;;)
        semihost(SYS_EXIT_EXTENDED, block);
}

void board_cmdline(char *buf, size_t size)
{
    uint32_t block[2];
    block[0] = (uint32_t)(uintptr_t)buf;
    block[1] = (uint32_t)size;
    if (size == 0)
        return;
    buf[0] = '\0';
    if (semihost(SYS_GET_CMDLINE, block) != 0)
        buf[0] = '\0';
    else if (block[1] < size)
        buf[block[1]] = '\0';
    else
        buf[size - 1] = '\0';
}

const char *board_name(void)
{
    return BOARD_NAME;
}

int board_expected(const char *name, uint64_t *bits)
{
    (void)name;
    (void)bits;
    return -1;
}

int board_expected_unused(void)
{
    return 0;
}

/* ---- SysTick as an instruction counter ------------------------------------ */

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define SYST_CSR_ENABLE 1u
#define SYST_CSR_TICKINT 2u
#define SYST_CSR_CLKSOURCE 4u /* 1: the processor clock */
/* The 24-bit maximum: one interrupt every 2^24 ticks (671 million
 * instructions at 25 MHz), so a measured run is rarely interrupted. */
#ifndef BOARD_SYST_RELOAD
#define BOARD_SYST_RELOAD 0x00FFFFFFu
#endif

static volatile uint32_t systick_wraps;
static uint32_t systick_start;

void SysTick_Handler(void)
{
    systick_wraps++;
}

/* The counter runs s, s-1, ..., 1, 0 (the interrupt), R, R-1, ..., 1, 0, R,
 * ... Reading 0 as R + 1 makes every period R + 1 ticks long, so
 *   elapsed = wraps (R + 1) + s - v.
 * A read of 0 is repeated (it lasts one tick) so that the interrupt of
 * that wrap has been counted. */
static uint32_t systick_value(void)
{
    uint32_t v;
    while ((v = SYST_CVR) == 0)
        ;
    return v;
}

void board_count_start(void)
{
    SYST_CSR = 0;
    SYST_RVR = BOARD_SYST_RELOAD;
    SYST_CVR = 0; /* any write clears the counter; it reloads on the next tick */
    SYST_CSR = SYST_CSR_ENABLE | SYST_CSR_TICKINT | SYST_CSR_CLKSOURCE;
    systick_start = systick_value();
    systick_wraps = 0;
}

uint64_t board_count_instructions(void)
{
    uint32_t w1, w2, v;
    uint64_t ticks;
    do {
        w1 = systick_wraps;
        v = systick_value();
        w2 = systick_wraps;
    } while (w1 != w2);
    ticks = (uint64_t)w1 * (BOARD_SYST_RELOAD + 1u) + systick_start - v;
    /* 1 instruction = 1 ns of virtual time (-icount shift=0). */
    return ticks * (1000000000u / BOARD_CPU_HZ);
}

uint32_t board_count_interrupts(void)
{
    return systick_wraps;
}

/* ---- stack meter ------------------------------------------------------------ */

#define STACK_PAINT 0x5AC3A55Cu

static uintptr_t stack_sp;          /* the caller's SP (this function is a leaf) */
static uintptr_t stack_painted_top; /* painting stops 64 bytes below it */

void board_stack_paint(void)
{
    uint32_t *p;
    __asm__ volatile("mov %0, sp" : "=r"(stack_sp));
    stack_painted_top = stack_sp - 64u; /* room for this function's own use */
    for (p = _stack_limit; (uintptr_t)p < stack_painted_top; p++)
        *p = STACK_PAINT;
}

/* Bytes below the caller's SP touched since the painting: exact above 64
 * bytes, 64 at least (the unpainted margin counts as used). */
size_t board_stack_used(void)
{
    const uint32_t *p = _stack_limit;
    while ((uintptr_t)p < stack_painted_top && *p == STACK_PAINT)
        p++;
    return (size_t)(stack_sp - (uintptr_t)p);
}

/* ---- reset and faults --------------------------------------------------------- */

#define SCB_CPACR (*(volatile uint32_t *)0xE000ED88u)

void Reset_Handler(void)
{
    uint32_t *src, *dst;

    SCB_CPACR |= 0xFu << 20; /* CP10, CP11: full access */
    __asm__ volatile("dsb\n\tisb" ::: "memory");

    /* (the linker's section symbols bound one object each, which
     * cppcheck cannot know) */
    /* cppcheck-suppress comparePointers */
    for (src = _sidata, dst = _sdata; dst < _edata;)
        *dst++ = *src++;
    /* cppcheck-suppress comparePointers */
    for (dst = _sbss; dst < _ebss;)
        *dst++ = 0;
    /* cppcheck-suppress comparePointers */
    for (dst = _spsram; dst < _epsram;)
        *dst++ = 0;
    board_exit(main());
}

static void fault(const char *what)
{
    board_write("fatal: ");
    board_write(what);
    board_write("\n");
    board_exit(70);
}

void HardFault_Handler(void)
{
    fault("hard fault");
}

void Default_Handler(void)
{
    fault("unexpected exception");
}

typedef void (*vector_t)(void);

/* The vector table (ARMv7-M B1.5.3): initial SP, then the exceptions. */
__attribute__((section(".isr_vector"), used)) static const vector_t vectors[16] = {
    (vector_t)(uintptr_t)_stack_top,
    Reset_Handler,
    Default_Handler,   /* NMI */
    HardFault_Handler, /* HardFault */
    Default_Handler,   /* MemManage */
    Default_Handler,   /* BusFault */
    Default_Handler,   /* UsageFault */
    0, 0, 0, 0,
    Default_Handler,   /* SVCall */
    Default_Handler,   /* DebugMonitor */
    0,
    Default_Handler,   /* PendSV */
    SysTick_Handler,
};
