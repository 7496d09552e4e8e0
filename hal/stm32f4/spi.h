/* hal/stm32f4/spi.h - SPI master, polled, 8-bit, mode 3, software chip select (RM0090 section 28). */
#ifndef HAL_STM32F4_SPI_H
#define HAL_STM32F4_SPI_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "hal/stm32f4/regs.h"

#define SPI_WAIT_LOOPS 10000u   /* per byte: >= 40000 cycles, a byte takes 8 SCK periods */

typedef struct {
    spi_regs_t *regs;
} stm32_spi_t;

/* A device on a bus: its chip select pin (active low) and two speeds. */
typedef struct {
    stm32_spi_t *bus;
    gpio_regs_t *cs_port;
    uint8_t cs_pin;
    uint8_t br_slow, br_fast;   /* BR codes: SCK = PCLK / 2^(BR+1) */
} stm32_spi_dev_t;

/* Prescaler code BR (0..7) for the fastest SCK <= max_hz. */
uint8_t stm32_spi_br_for(uint32_t pclk_hz, uint32_t max_hz);
void stm32_spi_init(stm32_spi_t *s, spi_regs_t *regs, uint8_t br);
/* Full duplex: n bytes out of tx (0xFF when NULL), into rx (dropped when NULL). */
int stm32_spi_xfer(stm32_spi_t *s, const uint8_t *tx, uint8_t *rx, size_t n);

/* The device seam used by sensor drivers (host tests replace these two). */
int stm32_spi_dev_transfer(stm32_spi_dev_t *d, const uint8_t *tx, uint8_t *rx, size_t n); /* CS low, xfer, CS high */
void stm32_spi_dev_set_fast(stm32_spi_dev_t *d, bool fast);                               /* pick br_fast or br_slow */

#endif
