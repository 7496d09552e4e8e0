/* linker/stm32f405.ld - STM32F405xG: 1 MB flash, 128 KB SRAM (SRAM1 112 KB + SRAM2 16 KB,
 * contiguous), 64 KB CCM data RAM (RM0090 section 2.3, table 5).
 *
 * Flash sectors 0-9 (768 KB) hold the image; sectors 10 and 11 (2 x 128 KB
 * at 0x080C0000) are the parameter store's two slots (hal/boards/*.h).
 * The stack sits at the top of SRAM; CCM (CPU-only, no DMA, not executable)
 * takes whatever is placed in .ccm. No heap. */
ENTRY(Reset_Handler)

MEMORY
{
    FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 768K
    PARAMS (r)  : ORIGIN = 0x080C0000, LENGTH = 256K
    RAM (rwx)   : ORIGIN = 0x20000000, LENGTH = 128K
    CCM (rw)    : ORIGIN = 0x10000000, LENGTH = 64K
}

_estack = ORIGIN(RAM) + LENGTH(RAM);
_min_stack = 4K;

INCLUDE stm32_sections.ld

SECTIONS
{
    .ccm (NOLOAD) :
    {
        . = ALIGN(4);
        *(.ccm .ccm.*)
        . = ALIGN(4);
    } > CCM
}
