/* hal/stm32f4/board_cfg.h - what a board file (hal/boards/<name>.h) describes.
 *
 * One const board_cfg_t per board: clock tree, ESC timer channels and pins,
 * the link USART, the IMU's SPI bus and chip select, the battery ADC channel,
 * the status LED and the two flash sectors of the parameter store. The board
 * file is included once, by hal_stm32f4.c; -DBOARD_HEADER picks it. */
#ifndef HAL_STM32F4_BOARD_CFG_H
#define HAL_STM32F4_BOARD_CFG_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/include/hal.h"

#define PORT_NONE 0xFFu
typedef struct {
    uint8_t port;  /* 0 = GPIOA .. 8 = GPIOI, PORT_NONE = not wired */
    uint8_t pin;   /* 0..15 */
} stm32_pin_t;
#define PIN(letter, n) {(uint8_t)((letter) - 'A'), (uint8_t)(n)}
#define PIN_NONE {PORT_NONE, 0}

/* One DMA request line (RM0090 tables 42, 43: DMAx, stream, channel). */
typedef struct {
    uint8_t dma;        /* 1 = DMA1, 2 = DMA2, 0 = none */
    uint8_t stream;     /* 0..7 */
    uint8_t channel;    /* request channel, SxCR.CHSEL 0..7 */
} stm32_dma_req_t;
#define DMA_REQ(d, s, c) {(uint8_t)(d), (uint8_t)(s), (uint8_t)(c)}

typedef struct {
    uint32_t tim_base;  /* TIMx base address */
    uint8_t channel;    /* 0..3 for CH1..CH4 */
    stm32_pin_t pin;
    uint8_t af;         /* alternate function number of the pin for this timer */
    stm32_dma_req_t cap_dma; /* TIMx_CHy request: bidirectional-DShot reply capture (dma 0 = none) */
} stm32_esc_pin_t;

/* DShot output: one TIMx_UP request per motor timer drives a DMA burst into
 * CCR[first..last] through TIMx_DMAR on every update (one bit period). */
typedef struct {
    uint32_t tim_base;  /* 0 ends the table */
    stm32_dma_req_t up_dma;
} stm32_esc_burst_t;
#define ESC_BURST_MAX 4

/* A serial port next to the link (hal_uart_port_t: the RC receiver's, the
 * MAVLink radio's). The F405 USART cannot invert its lines: boards meant for
 * SBUS put an inverter in front of one RX pin, switched by a GPIO. */
typedef struct {
    uint32_t usart;               /* USARTx base, 0 = not wired */
    uint8_t irq;                  /* its NVIC line */
    stm32_pin_t tx, rx;
    uint8_t af;                   /* AF7 for USART1-3, AF8 for UART4-USART6 */
    bool inverter_wired;          /* a switchable inverter in front of rx */
    stm32_pin_t inverter;         /* its control pin */
    bool inverter_on_high;        /* the level that inverts */
} stm32_uart_port_cfg_t;

/* PLL: SYSCLK = hse_hz / pll_m * pll_n / pll_p; 48 MHz domain = hse / m * n / q. */
typedef struct {
    uint32_t hse_hz;        /* crystal */
    uint8_t pll_m, pll_p, pll_q;
    uint16_t pll_n;
    uint8_t apb1_div, apb2_div; /* 1, 2, 4, 8 or 16 */
    uint8_t flash_ws;       /* wait states at the target SYSCLK (RM0090 table 10) */
    bool vos_scale1;        /* F405: set PWR_CR VOS for > 144 MHz */
    uint32_t emulated_sysclk_hz; /* core clock QEMU runs the machine at (RCC absent), 0 on hardware */
} stm32_clock_cfg_t;

typedef struct {
    const char *name;
    const char *mcu;
    uint32_t flags;               /* HAL_BOARD_* */
    stm32_clock_cfg_t clock;

    uint8_t n_esc;
    stm32_esc_pin_t esc[HAL_ESC_MAX];
    stm32_esc_burst_t esc_burst[ESC_BURST_MAX]; /* DShot: the UP request of each motor timer */

    uint32_t link_usart;          /* USARTx base */
    uint8_t link_irq;             /* its NVIC line */
    stm32_pin_t link_tx, link_rx;
    uint8_t link_af;              /* AF7 for USART1-3, AF8 for UART4-USART6 */
    uint32_t link_baud;
    const char *link_sh_in, *link_sh_out; /* emulated boards: semihosting FIFOs (host paths), NULL = USART only */

    stm32_uart_port_cfg_t uart[HAL_UART_PORTS]; /* [HAL_UART_RC], [HAL_UART_MAV] */
    uint8_t rc_sbus;              /* settings' default: 0 CRSF (420000 8N1), 1 SBUS (100000 8E2, inverted) */
    uint32_t mav_baud;            /* settings' default baud of the MAVLink port */

    uint32_t imu_spi;             /* SPIx base, 0 = no SPI IMU */
    stm32_pin_t imu_sck, imu_miso, imu_mosi, imu_cs;
    bool imu_drdy_wired;          /* the IMU's data-ready line reaches a GPIO (EXTI): samples stamped by its edge */
    stm32_pin_t imu_drdy;
    uint8_t imu_af;               /* AF5 for SPI1/2, AF6 for SPI3 */
    int8_t imu_rot[9];            /* body = R * sensor, row-major, entries -1/0/1 */

    uint32_t vbat_adc;            /* ADCx base, 0 = none */
    uint8_t vbat_channel;
    stm32_pin_t vbat_pin;
    uint32_t vbat_scale_milli;    /* battery V = pin V * scale / 1000 (divider ratio) */
    bool ibat_wired;              /* a current sensor on the same ADC (false: hal_battery_a is NaN) */
    uint8_t ibat_channel;
    stm32_pin_t ibat_pin;
    int32_t ibat_offset_mv;       /* pin mV at 0 A */
    uint32_t ibat_scale_01mv_per_a; /* pin mV per A x 10 (Betaflight's ibata_scale): A = (mV - offset) * 10 / scale */

    stm32_pin_t led;
    bool led_active_low;

    bool buzzer_wired;            /* a buzzer on a GPIO: driven off at boot */
    stm32_pin_t buzzer;
    bool buzzer_on_high;          /* the level that sounds it (Betaflight's BEEPER_INVERTED) */

    uint8_t param_sector[2];      /* flash sector numbers of the two slots */
    uint32_t param_addr[2];       /* their addresses */
    uint32_t param_sector_bytes;
    bool param_in_ram;            /* emulated boards: the slots are RAM at param_addr (param_store.h) */
} board_cfg_t;

#endif
