/* mps2-an500.ld: the AN500 (Cortex-M7) memory map as qemu 7.2 models it
 * (hw/arm/mps2.c): 4 MiB ZBT SSRAM1 at 0, 4 MiB SSRAM2/3 at 0x20000000,
 * 16 MiB PSRAM at 0x60000000. */
MEMORY
{
    CODE (rx)   : ORIGIN = 0x00000000, LENGTH = 4M
    RAM (rwx)   : ORIGIN = 0x20000000, LENGTH = 4M
    PSRAM (rwx) : ORIGIN = 0x60000000, LENGTH = 16M
}
INCLUDE mps2-common.ld
