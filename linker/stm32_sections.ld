/* linker/stm32_sections.ld - output sections shared by the STM32 scripts
 * (they define the FLASH and RAM regions, _estack and _min_stack, then include this). */
SECTIONS
{
    .isr_vector :
    {
        . = ALIGN(4);
        KEEP(*(.isr_vector))
    } > FLASH

    .text :
    {
        . = ALIGN(4);
        *(.text .text.*)
        *(.rodata .rodata.*)
        *(.glue_7) *(.glue_7t) *(.eh_frame)
        KEEP(*(.init)) KEEP(*(.fini))
        . = ALIGN(4);
    } > FLASH

    .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

    /* .data and the RAM-resident functions (flash busy-waits), copied at reset */
    .data :
    {
        . = ALIGN(4);
        _sdata = .;
        *(.ramfunc .ramfunc.*)
        *(.data .data.*)
        . = ALIGN(4);
        _edata = .;
    } > RAM AT > FLASH
    _sidata = LOADADDR(.data);

    .bss (NOLOAD) :
    {
        . = ALIGN(4);
        _sbss = .;
        *(.bss .bss.*)
        *(COMMON)
        . = ALIGN(4);
        _ebss = .;
    } > RAM

    /* kept across a reset (fault record): never zeroed, never loaded */
    .noinit (NOLOAD) :
    {
        . = ALIGN(4);
        *(.noinit .noinit.*)
        . = ALIGN(4);
    } > RAM

    _end_of_ram_use = .;
    ASSERT(_end_of_ram_use + _min_stack <= _estack, "RAM: no room left for the stack")
    ASSERT(LOADADDR(.data) + SIZEOF(.data) <= ORIGIN(PARAMS), "flash image runs into the parameter sectors")

    /DISCARD/ : { *(.note.GNU-stack) *(.gnu_debuglink) }
}
