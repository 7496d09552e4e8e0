/* hal/boards/netduinoplus2.h - Netduino Plus 2 as QEMU models it (-M netduinoplus2): PIL.
 *
 * STM32F405RG (Cortex-M4F). QEMU 7.2 models the USARTs, SysTick at 168 MHz,
 * TIM2-5 and the ADC, but not RCC, flash interface, IWDG, GPIO or TIM1/8, so
 * the sensors come in and the ESC commands go out as link frames on USART1
 * (QEMU's first -serial / serial_hd(0)); the timers are still driven so
 * the same code runs. LED on PA10 (blue LED of the real board), 25 MHz crystal. */
#ifndef HAL_BOARDS_NETDUINOPLUS2_H
#define HAL_BOARDS_NETDUINOPLUS2_H

#include "hal/stm32f4/board_cfg.h"
#include "hal/stm32f4/regs.h"

/* the airframe built into the image (make firmware AIRFRAME=... overrides it;
 * firmware.mk reads this line): what the board flies when its parameter store
 * holds none */
#define BOARD_DEFAULT_AIRFRAME "firmware/airframes/quad_x.af"
#define BOARD_PARAM_RAM_BYTES (5u * 1024u)  /* one slot: HAL_PARAM_MAX_BYTES + the record header */

static const board_cfg_t board_cfg = {
    .name = "netduinoplus2",
    .mcu = "STM32F405",
    .flags = HAL_BOARD_HAS_FPU | HAL_BOARD_SENSORS_FROM_LINK | HAL_BOARD_EMULATED,
    /* 25 MHz / 25 * 336 / 2 = 168 MHz, USB 48 MHz */
    .clock = {.hse_hz = 25000000u, .pll_m = 25, .pll_n = 336, .pll_p = 2, .pll_q = 7,
              .apb1_div = 4, .apb2_div = 2, .flash_ws = 5, .vos_scale1 = true,
              .emulated_sysclk_hz = 168000000u},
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
    /* no IMU in QEMU: the mounting is the Omnibus F4's (CW180, LOOP_ROT_YAW_180), so HITL in QEMU
     * exercises the sensor-frame rotation as that board needs it */
    .imu_rot = {-1, 0, 0, 0, -1, 0, 0, 0, 1},
    .vbat_adc = ADC1_BASE, .vbat_channel = 12, .vbat_pin = PIN('C', 2), .vbat_scale_milli = 11000u,
    .ibat_wired = false,  /* no current sensor: hal_battery_a is NaN */
    .led = PIN('A', 10), .led_active_low = false,
    /* QEMU drops flash writes (and models no CCM): the store's two slots are a
     * never-zeroed RAM array (BOARD_PARAM_RAM_BYTES, hal_stm32f4.c), so a stored
     * airframe survives a reset but not a restart of QEMU */
    .param_in_ram = true, .param_sector_bytes = BOARD_PARAM_RAM_BYTES,
};

#endif
