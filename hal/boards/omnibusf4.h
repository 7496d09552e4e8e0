/* hal/boards/omnibusf4.h - Omnibus F4 (and pin-compatible F405 flight controllers).
 *
 * STM32F405RG, 8 MHz crystal, MPU-6000 on SPI1. Pin map as published in
 * Betaflight's OMNIBUSF4 target (target.c/target.h): motor outputs S1..S6,
 * MPU-6000 chip select PA4 (data ready PC4: EXTI4 stamps each sample), VBAT on
 * PC2 (ADC123_IN12) behind an 11:1 divider, current sensor on PC1 (ADC123_IN11,
 * Betaflight's CURRENT_METER_ADC_PIN; default scale 400 = 40 mV/A), LED0 on PB5,
 * USART1 PA9/PA10 (the receiver: PA10 behind the SBUS inverter switched by PC0),
 * USART3 PB10/PB11, USART6 PC6/PC7. The anyrotor link (upload, status, HITL) uses
 * USART3, the RC receiver USART1, the MAVLink telemetry radio USART6. Included once, by hal_stm32f4.c. */
#ifndef HAL_BOARDS_OMNIBUSF4_H
#define HAL_BOARDS_OMNIBUSF4_H

#include "hal/stm32f4/board_cfg.h"
#include "hal/stm32f4/regs.h"

/* the airframe built into the image (make firmware AIRFRAME=... overrides it;
 * firmware.mk reads this line): what the board flies when its parameter store
 * holds none */
#define BOARD_DEFAULT_AIRFRAME "firmware/airframes/quad_x.af"

static const board_cfg_t board_cfg = {
    .name = "omnibusf4",
    .mcu = "STM32F405",
    .flags = HAL_BOARD_HAS_FPU,
    /* 8 MHz / 8 * 336 / 2 = 168 MHz, USB 8 / 8 * 336 / 7 = 48 MHz; APB1 42, APB2 84 MHz;
     * 5 wait states at 150-168 MHz, 2.7-3.6 V (RM0090 table 10) */
    .clock = {.hse_hz = 8000000u, .pll_m = 8, .pll_n = 336, .pll_p = 2, .pll_q = 7,
              .apb1_div = 4, .apb2_div = 2, .flash_ws = 5, .vos_scale1 = true,
              .emulated_sysclk_hz = 0},
    .n_esc = 6,
    /* DShot: TIMx_UP bursts and TIMx_CHy reply captures, RM0090 tables 42/43 (DMAx, stream, channel);
     * TIM3_UP/TIM3_CH4 and TIM2_UP/TIM2_CH3 share a line, so those two streams do both jobs in turn;
     * TIM2_CH4 takes DMA1 stream 6 because stream 7 carries TIM3_CH3. */
    .esc = {
        {TIM3_BASE, 2, PIN('B', 0), 2, DMA_REQ(1, 7, 5)},   /* S1_OUT TIM3_CH3 */
        {TIM3_BASE, 3, PIN('B', 1), 2, DMA_REQ(1, 2, 5)},   /* S2_OUT TIM3_CH4 */
        {TIM2_BASE, 3, PIN('A', 3), 1, DMA_REQ(1, 6, 3)},   /* S3_OUT TIM2_CH4 */
        {TIM2_BASE, 2, PIN('A', 2), 1, DMA_REQ(1, 1, 3)},   /* S4_OUT TIM2_CH3 */
        {TIM5_BASE, 1, PIN('A', 1), 2, DMA_REQ(1, 4, 6)},   /* S5_OUT TIM5_CH2 */
        {TIM1_BASE, 0, PIN('A', 8), 1, DMA_REQ(2, 1, 6)},   /* S6_OUT TIM1_CH1 (advanced timer: MOE) */
    },
    .esc_burst = {
        {TIM3_BASE, DMA_REQ(1, 2, 5)},  /* TIM3_UP */
        {TIM2_BASE, DMA_REQ(1, 1, 3)},  /* TIM2_UP */
        {TIM5_BASE, DMA_REQ(1, 0, 6)},  /* TIM5_UP */
        {TIM1_BASE, DMA_REQ(2, 5, 6)},  /* TIM1_UP */
    },
    .link_usart = USART3_BASE, .link_irq = USART3_IRQn,
    .link_tx = PIN('B', 10), .link_rx = PIN('B', 11), .link_af = 7, .link_baud = 460800u,
    /* RC receiver: USART1 TX1 PA9 / RX1 PA10 (Betaflight OMNIBUSF4: the serial RX on UART1,
     * INVERTER_PIN_UART1 PC0, high = inverting): SBUS on the SBUS pad (inverter on),
     * CRSF on TX1/RX1 (inverter off, TX1 carries the telemetry back). MAVLink radio: USART6
     * TX6 PC6 / RX6 PC7. Defaults (stored settings later): CRSF, MAVLink at 57600. */
    .uart = {
        [HAL_UART_RC] = {USART1_BASE, USART1_IRQn, PIN('A', 9), PIN('A', 10), 7,
                         true, PIN('C', 0), true},
        [HAL_UART_MAV] = {USART6_BASE, USART6_IRQn, PIN('C', 6), PIN('C', 7), 8, false, PIN_NONE, false},
    },
    .rc_sbus = 0, .mav_baud = 57600u,
    .imu_spi = SPI1_BASE,
    .imu_sck = PIN('A', 5), .imu_miso = PIN('A', 6), .imu_mosi = PIN('A', 7), .imu_cs = PIN('A', 4),
    .imu_af = 5,
    .imu_drdy_wired = true, .imu_drdy = PIN('C', 4),  /* MPU-6000 INT (Betaflight: GYRO_INT_EXTI PC4) */
    /* Betaflight alignment CW180_DEG: the chip is turned 180 deg about z */
    .imu_rot = {-1, 0, 0, 0, -1, 0, 0, 0, 1},
    .vbat_adc = ADC1_BASE, .vbat_channel = 12, .vbat_pin = PIN('C', 2), .vbat_scale_milli = 11000u,
    /* current sensor (CRNT pad): Betaflight's default ibata_scale 400 (0.1 mV/A) = 40 mV/A, offset 0;
     * set these two to the sensor fitted */
    .ibat_wired = true, .ibat_channel = 11, .ibat_pin = PIN('C', 1),
    .ibat_offset_mv = 0, .ibat_scale_01mv_per_a = 400u,
    .led = PIN('B', 5), .led_active_low = true,
    /* buzzer PB4 through a transistor, sounding at high (Betaflight OMNIBUSF4: BEEPER PB4,
     * BEEPER_INVERTED): low from boot, never floating */
    .buzzer_wired = true, .buzzer = PIN('B', 4), .buzzer_on_high = true,
    /* the last two 128 KB sectors of the 1 MB flash */
    .param_sector = {10, 11}, .param_addr = {0x080C0000u, 0x080E0000u},
    .param_sector_bytes = 128u * 1024u,
};

#endif
