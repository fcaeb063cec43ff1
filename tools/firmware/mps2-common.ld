/*
 * mps2-common.ld: sections of the firmware images rectcal builds for the
 * MPS2 boards qemu emulates (included by mps2-an500.ld and mps2-an386.ld,
 * which give the MEMORY map). Code and constants in CODE from address 0
 * (the vector table first: an M-profile core fetches its initial SP and
 * PC from there), initialised data copied from CODE to RAM at reset, a
 * stack at the top of RAM, and big zeroed buffers (frames, workspaces) in
 * PSRAM. No heap: nothing provides _sbrk, so any malloc fails to link.
 */
ENTRY(Reset_Handler)

STACK_SIZE = 64K;

SECTIONS
{
    .text : {
        KEEP(*(.isr_vector))
        *(.text .text.*)
        *(.rodata .rodata.*)
        . = ALIGN(8);
    } > CODE

    .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > CODE

    .data : {
        . = ALIGN(8);
        _sdata = .;
        *(.data .data.*)
        . = ALIGN(8);
        _edata = .;
    } > RAM AT > CODE
    _sidata = LOADADDR(.data);

    .bss (NOLOAD) : {
        . = ALIGN(8);
        _sbss = .;
        *(.bss .bss.* COMMON)
        . = ALIGN(8);
        _ebss = .;
    } > RAM

    .stack (NOLOAD) : {
        . = ALIGN(8);
        _stack_limit = .;
        . = . + STACK_SIZE;
        _stack_top = .;
    } > RAM

    .psram (NOLOAD) : {
        . = ALIGN(8);
        _spsram = .;
        *(.psram .psram.*)
        . = ALIGN(8);
        _epsram = .;
    } > PSRAM

    /DISCARD/ : { *(.ARM.attributes) *(.comment) }
}
