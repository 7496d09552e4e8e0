/* linker/stm32f205.ld - STM32F205 (Netduino 2 / QEMU netduino2): 128 KB SRAM
 * (SRAM1 112 KB + SRAM2 16 KB, contiguous), no CCM (RM0033 section 2.3).
 *
 * Flash: the STM32F205RF of the real Netduino 2 has 768 KB, QEMU models
 * 1 MB. Sectors 0-5 (256 KB) hold the image; sectors 6 and 7 (2 x 128 KB at
 * 0x08040000), inside both, are the parameter store's slots. No heap. */
ENTRY(Reset_Handler)

MEMORY
{
    FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 256K
    PARAMS (r)  : ORIGIN = 0x08040000, LENGTH = 256K
    RAM (rwx)   : ORIGIN = 0x20000000, LENGTH = 128K
}

_estack = ORIGIN(RAM) + LENGTH(RAM);
_min_stack = 4K;

INCLUDE stm32_sections.ld
