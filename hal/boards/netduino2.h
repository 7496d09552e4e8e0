/* hal/boards/netduino2.h - Netduino 2 as QEMU models it (-M netduino2): the M3 build.
 *
 * STM32F205RF on the real board (768 KB flash, 128 KB SRAM); QEMU gives the
 * machine 1 MB flash and 128 KB SRAM, and the linker script uses the sizes
 * both share for code (see linker/stm32f205.ld). Cortex-M3: no FPU (the
 * fixed-point build). Clocked at 120 MHz from a 25 MHz crystal; QEMU runs
 * SysTick at 120 MHz. Link on USART1 (QEMU's first -serial), LED PA10. */
#ifndef HAL_BOARDS_NETDUINO2_H
#define HAL_BOARDS_NETDUINO2_H

#include "hal/stm32f4/board_cfg.h"
#include "hal/stm32f4/regs.h"

/* the airframe built into the image (make firmware AIRFRAME=... overrides it;
 * firmware.mk reads this line): what the board flies when its parameter store
 * holds none */
#define BOARD_DEFAULT_AIRFRAME "firmware/airframes/quad_x.af"

static const board_cfg_t board_cfg = {
    .name = "netduino2",
    .mcu = "STM32F205",
    .flags = HAL_BOARD_SENSORS_FROM_LINK | HAL_BOARD_EMULATED,
    /* 25 MHz / 25 * 240 / 2 = 120 MHz, USB 25 / 25 * 240 / 5 = 48 MHz; APB1 30, APB2 60 MHz;
     * 3 wait states at 90-120 MHz, 2.7-3.6 V (RM0033 table 3). No VOS on the F2. */
    .clock = {.hse_hz = 25000000u, .pll_m = 25, .pll_n = 240, .pll_p = 2, .pll_q = 5,
              .apb1_div = 4, .apb2_div = 2, .flash_ws = 3, .vos_scale1 = false,
              .emulated_sysclk_hz = 120000000u},
    .n_esc = 8,
    .esc = {
        {TIM3_BASE, 0, PIN('C', 6), 2}, {TIM3_BASE, 1, PIN('C', 7), 2},
        {TIM3_BASE, 2, PIN('C', 8), 2}, {TIM3_BASE, 3, PIN('C', 9), 2},
        {TIM2_BASE, 0, PIN('A', 0), 1}, {TIM2_BASE, 1, PIN('A', 1), 1},
        {TIM2_BASE, 2, PIN('A', 2), 1}, {TIM2_BASE, 3, PIN('A', 3), 1},
    },
    /* DShot bursts on TIM3_UP / TIM2_UP (RM0090 table 42); no reply-capture streams: the
     * eight channels' TIMx_CHy requests collide on DMA1 streams 5-7. QEMU models no DMA. */
    .esc_burst = {{TIM3_BASE, DMA_REQ(1, 2, 5)}, {TIM2_BASE, DMA_REQ(1, 7, 3)}},
    .link_usart = USART1_BASE, .link_irq = USART1_IRQn,
    .link_tx = PIN('B', 6), .link_rx = PIN('B', 7), .link_af = 7, .link_baud = 921600u,
    /* MAVLink on USART2 (QEMU's second -serial), the RC receiver on USART3 (the third);
     * pins untouched (USART2's PA2/PA3 drive ESCs here; QEMU models no GPIO), no inverter
     * (QEMU's serial carries bytes, not levels) */
    .uart = {
        [HAL_UART_RC] = {USART3_BASE, USART3_IRQn, PIN_NONE, PIN_NONE, 7, false, PIN_NONE, false},
        [HAL_UART_MAV] = {USART2_BASE, USART2_IRQn, PIN_NONE, PIN_NONE, 7, false, PIN_NONE, false},
    },
    .rc_sbus = 0, .mav_baud = 115200u,
    /* PIL: when QEMU runs with semihosting and the host made these FIFOs in its working
     * directory, the link is semihosting file I/O (hal/stm32f4/link_semihost.h), else USART1 */
    .link_sh_in = "link.h2t", .link_sh_out = "link.t2h",
    .imu_spi = 0,
    /* no IMU in QEMU: the chip turned 90 deg about z (body x = -sensor y, loop.h
     * LOOP_ROT_YAW_90), so HITL in QEMU exercises an axis swap of the rotation */
    .imu_rot = {0, -1, 0, 1, 0, 0, 0, 0, 1},
    .vbat_adc = ADC1_BASE, .vbat_channel = 12, .vbat_pin = PIN('C', 2), .vbat_scale_milli = 11000u,
    .ibat_wired = false,  /* no current sensor: hal_battery_a is NaN */
    .led = PIN('A', 10), .led_active_low = false,
    /* sectors 6 and 7 (128 KB each, 0x08040000 / 0x08060000): inside the 768 KB of the
     * real STM32F205RF and the 1 MB QEMU models */
    .param_sector = {6, 7}, .param_addr = {0x08040000u, 0x08060000u},
    .param_sector_bytes = 128u * 1024u,
};

#endif
