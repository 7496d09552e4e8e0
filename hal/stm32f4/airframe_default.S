/* hal/stm32f4/airframe_default.S - the airframe file built into the image.
 * firmware.mk assembles this with AF_PATH = AIRFRAME=..., else the board
 * file's BOARD_DEFAULT_AIRFRAME; firmware/target_main.c flies it when the
 * parameter store holds no valid airframe. The text, as the file has it. */
    .section .rodata.fw_default_airframe, "a"
    .global fw_default_airframe
    .global fw_default_airframe_end
fw_default_airframe:
    .incbin AF_PATH
fw_default_airframe_end:
    .byte 0
