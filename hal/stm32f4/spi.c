/* hal/stm32f4/spi.c - SPI master transfers with bounded waits (RM0090 28.3.3, 28.3.8). */
#include "hal/stm32f4/spi.h"

#include "hal/include/hal.h"
#include "hal/stm32f4/gpio.h"

uint8_t stm32_spi_br_for(uint32_t pclk_hz, uint32_t max_hz)
{
    for (uint8_t br = 0; br < 7; br++)
        if ((pclk_hz >> (br + 1u)) <= max_hz) return br;
    return 7;
}

void stm32_spi_init(stm32_spi_t *s, spi_regs_t *regs, uint8_t br)
{
    s->regs = regs;
    regs->CR1 = 0;
    regs->CR2 = 0;
    /* master, CPOL=1 CPHA=1 (MPU-6000: SCK idle high, sample on the rising edge),
     * software NSS held high so the peripheral stays master */
    regs->CR1 = SPI_CR1_MSTR | SPI_CR1_CPOL | SPI_CR1_CPHA | SPI_CR1_SSM | SPI_CR1_SSI |
                ((uint32_t)(br & 7u) << SPI_CR1_BR_Pos);
    regs->CR1 |= SPI_CR1_SPE;
}

static int wait_flag(volatile uint32_t *sr, uint32_t flag, bool set)
{
    for (uint32_t i = 0; i < SPI_WAIT_LOOPS; i++)
        if (((*sr & flag) != 0) == set) return HAL_OK;
    return HAL_ERR_TIMEOUT;
}

int stm32_spi_xfer(stm32_spi_t *s, const uint8_t *tx, uint8_t *rx, size_t n)
{
    spi_regs_t *r = s->regs;
    for (size_t i = 0; i < n; i++) {
        if (wait_flag(&r->SR, SPI_SR_TXE, true)) return HAL_ERR_TIMEOUT;
        r->DR = tx ? tx[i] : 0xFFu;
        if (wait_flag(&r->SR, SPI_SR_RXNE, true)) return HAL_ERR_TIMEOUT;
        uint8_t b = (uint8_t)r->DR;
        if (rx) rx[i] = b;
    }
    return wait_flag(&r->SR, SPI_SR_BSY, false);
}

int stm32_spi_dev_transfer(stm32_spi_dev_t *d, const uint8_t *tx, uint8_t *rx, size_t n)
{
    stm32_gpio_write(d->cs_port, d->cs_pin, false);
    int rc = stm32_spi_xfer(d->bus, tx, rx, n);
    stm32_gpio_write(d->cs_port, d->cs_pin, true);
    return rc;
}

void stm32_spi_dev_set_fast(stm32_spi_dev_t *d, bool fast)
{
    spi_regs_t *r = d->bus->regs;
    uint8_t br = fast ? d->br_fast : d->br_slow;
    r->CR1 &= ~SPI_CR1_SPE;  /* BR may change only while the SPI is off */
    r->CR1 = (r->CR1 & ~SPI_CR1_BR_Msk) | ((uint32_t)(br & 7u) << SPI_CR1_BR_Pos);
    r->CR1 |= SPI_CR1_SPE;
}
