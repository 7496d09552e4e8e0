/* hal/stm32f4/uart.c - USART driver with interrupt-fed ring buffers (RM0090 section 30.6).
 *
 * Transmit: stm32_uart_write queues the bytes, sets TXEIE and also pends the
 * USART's interrupt in the NVIC. On silicon TXEIE alone would do (TXE is set
 * while idle). QEMU 7.2's USART raises its interrupt only for RXNE, never for
 * TXE, and completes every DR write at once; so the handler sends while TXE
 * is set, which drains the whole queue in one pass under QEMU and one or two
 * bytes per interrupt on silicon. */
#include "hal/stm32f4/uart.h"

#include <string.h>

uint32_t stm32_uart_brr(uint32_t pclk_hz, uint32_t baud)
{
    if (baud == 0) return 0;
    return (pclk_hz + baud / 2u) / baud;  /* mantissa << 4 | fraction, carry included */
}

void stm32_uart_init(stm32_uart_t *u, usart_regs_t *regs, uint32_t pclk_hz, uint32_t baud,
               volatile uint32_t *irq_pend, uint32_t irq_pend_bit)
{
    memset(u, 0, sizeof *u);
    u->regs = regs;
    u->irq_pend = irq_pend;
    u->irq_pend_bit = irq_pend_bit;
    regs->CR1 = 0;
    regs->CR2 = 0;  /* 1 stop bit */
    regs->CR3 = 0;
    regs->BRR = stm32_uart_brr(pclk_hz, baud);
    regs->CR1 = USART_CR1_UE | USART_CR1_TE | USART_CR1_RE | USART_CR1_RXNEIE;
}

void stm32_uart_irq(stm32_uart_t *u)
{
    usart_regs_t *r = u->regs;
    uint32_t sr = r->SR;
    if (sr & (USART_SR_RXNE | USART_SR_ORE)) {
        uint8_t b = (uint8_t)r->DR;  /* SR then DR read clears RXNE, ORE, FE, NF, PE */
        if (sr & USART_SR_ORE) u->rx_dropped++;
        if (sr & (USART_SR_FE | USART_SR_NF | USART_SR_PE)) u->rx_errors++;
        if (sr & USART_SR_RXNE) {
            uint16_t head = u->rx_head;
            if ((uint16_t)(head - u->rx_tail) < UART_RX_BYTES) {
                u->rx[head & (UART_RX_BYTES - 1u)] = b;
                u->rx_head = (uint16_t)(head + 1u);
            } else {
                u->rx_dropped++;
            }
        }
    }
    if (r->CR1 & USART_CR1_TXEIE) {
        uint16_t tail = u->tx_tail;
        while ((sr & USART_SR_TXE) && tail != u->tx_head) {
            r->DR = u->tx[tail & (UART_TX_BYTES - 1u)];
            tail = (uint16_t)(tail + 1u);
            sr = r->SR;
        }
        u->tx_tail = tail;
        if (tail == u->tx_head) r->CR1 &= ~USART_CR1_TXEIE;  /* nothing left: stop the TXE interrupt */
    }
}

size_t stm32_uart_write(stm32_uart_t *u, const uint8_t *p, size_t n)
{
    uint16_t head = u->tx_head;
    size_t room = UART_TX_BYTES - (uint16_t)(head - u->tx_tail);
    if (n > room) n = room;
    for (size_t i = 0; i < n; i++) u->tx[(uint16_t)(head + i) & (UART_TX_BYTES - 1u)] = p[i];
    __asm__ volatile("" ::: "memory");  /* bytes in the ring before the index moves */
    u->tx_head = (uint16_t)(head + n);
    if (n) {
        u->regs->CR1 |= USART_CR1_TXEIE;  /* TXE is set while idle: the interrupt starts sending */
        if (u->irq_pend) *u->irq_pend = u->irq_pend_bit;  /* ISPR: write-1-to-set */
    }
    return n;
}

size_t stm32_uart_read(stm32_uart_t *u, uint8_t *p, size_t max)
{
    uint16_t tail = u->rx_tail;
    size_t have = (uint16_t)(u->rx_head - tail);
    if (max > have) max = have;
    for (size_t i = 0; i < max; i++) p[i] = u->rx[(uint16_t)(tail + i) & (UART_RX_BYTES - 1u)];
    __asm__ volatile("" ::: "memory");
    u->rx_tail = (uint16_t)(tail + max);
    return max;
}

void stm32_uart_write_polled(usart_regs_t *regs, const uint8_t *p, size_t n, uint32_t loops)
{
    for (size_t i = 0; i < n; i++) {
        for (uint32_t k = 0; k < loops && !(regs->SR & USART_SR_TXE); k++) {
        }
        regs->DR = p[i];
    }
}

/* ---- stamped ports ---- */

void stm32_uart_ts_init(stm32_uart_ts_t *u, usart_regs_t *regs, uint32_t pclk_hz, uint32_t baud,
                        stm32_uart_format_t fmt, uint32_t (*clock_us)(void),
                        volatile uint32_t *irq_pend, uint32_t irq_pend_bit)
{
    memset(u, 0, sizeof *u);
    u->regs = regs;
    u->clock_us = clock_us;
    u->irq_pend = irq_pend;
    u->irq_pend_bit = irq_pend_bit;
    regs->CR1 = 0;  /* UE off while the frame format changes (RM0090 30.6.4: M, PCE, PS) */
    regs->CR2 = fmt == STM32_UART_8E2 ? USART_CR2_STOP_2 : 0u;
    regs->CR3 = 0;
    regs->BRR = stm32_uart_brr(pclk_hz, baud);
    uint32_t cr1 = USART_CR1_UE | USART_CR1_TE | USART_CR1_RE | USART_CR1_RXNEIE;
    if (fmt == STM32_UART_8E2) cr1 |= USART_CR1_M | USART_CR1_PCE;  /* PS = 0: even; 9th bit = parity */
    regs->CR1 = cr1;
}

void stm32_uart_ts_irq(stm32_uart_ts_t *u)
{
    usart_regs_t *r = u->regs;
    uint32_t sr = r->SR;
    if (sr & (USART_SR_RXNE | USART_SR_ORE)) {
        uint16_t t = (uint16_t)u->clock_us();
        uint8_t b = (uint8_t)r->DR;  /* data bits 7:0 (with M=1 PCE=1 bit 8 is the parity) */
        if (sr & USART_SR_ORE) u->rx_dropped++;
        if (sr & (USART_SR_FE | USART_SR_NF | USART_SR_PE)) {
            u->rx_errors++;  /* a corrupt byte is not handed on: the decoders resync on their own */
        } else if (sr & USART_SR_RXNE) {
            uint16_t head = u->rx_head;
            if ((uint16_t)(head - u->rx_tail) < UART_TS_RX_BYTES) {
                u->rx[head & (UART_TS_RX_BYTES - 1u)] = b;
                u->rx_t16[head & (UART_TS_RX_BYTES - 1u)] = t;
                __asm__ volatile("" ::: "memory");
                u->rx_head = (uint16_t)(head + 1u);
            } else {
                u->rx_dropped++;
            }
        }
    }
    if (r->CR1 & USART_CR1_TXEIE) {
        uint16_t tail = u->tx_tail;
        while ((sr & USART_SR_TXE) && tail != u->tx_head) {
            r->DR = u->tx[tail & (UART_TS_TX_BYTES - 1u)];
            tail = (uint16_t)(tail + 1u);
            sr = r->SR;
        }
        u->tx_tail = tail;
        if (tail == u->tx_head) r->CR1 &= ~USART_CR1_TXEIE;
    }
}

size_t stm32_uart_ts_write(stm32_uart_ts_t *u, const uint8_t *p, size_t n)
{
    if (!u->regs) return 0;
    uint16_t head = u->tx_head;
    size_t room = UART_TS_TX_BYTES - (uint16_t)(head - u->tx_tail);
    if (n > room) n = room;
    for (size_t i = 0; i < n; i++) u->tx[(uint16_t)(head + i) & (UART_TS_TX_BYTES - 1u)] = p[i];
    __asm__ volatile("" ::: "memory");
    u->tx_head = (uint16_t)(head + n);
    if (n) {
        u->regs->CR1 |= USART_CR1_TXEIE;
        if (u->irq_pend) *u->irq_pend = u->irq_pend_bit;
    }
    return n;
}

size_t stm32_uart_ts_read(stm32_uart_ts_t *u, uint8_t *p, uint32_t *t_us, size_t max)
{
    if (!u->regs) return 0;
    uint16_t tail = u->rx_tail;
    size_t have = (uint16_t)(u->rx_head - tail);
    __asm__ volatile("" ::: "memory");  /* head first, then the clock: every stamp is <= now */
    uint32_t now = u->clock_us();
    if (max > have) max = have;
    for (size_t i = 0; i < max; i++) {
        unsigned k = (uint16_t)(tail + i) & (UART_TS_RX_BYTES - 1u);
        p[i] = u->rx[k];
        if (t_us) t_us[i] = now - (uint16_t)((uint16_t)now - u->rx_t16[k]);
    }
    __asm__ volatile("" ::: "memory");
    u->rx_tail = (uint16_t)(tail + max);
    return max;
}

size_t stm32_uart_ts_read_run(stm32_uart_ts_t *u, uint8_t *p, size_t max, uint32_t *t_first, uint32_t gap_us)
{
    if (!u->regs) return 0;
    uint16_t tail = u->rx_tail;
    size_t have = (uint16_t)(u->rx_head - tail);
    __asm__ volatile("" ::: "memory");
    uint32_t now = u->clock_us();
    size_t n = 0;
    uint32_t prev = 0;
    while (n < max && n < have) {
        unsigned k = (uint16_t)(tail + n) & (UART_TS_RX_BYTES - 1u);
        uint32_t t = now - (uint16_t)((uint16_t)now - u->rx_t16[k]);
        if (n > 0 && t - prev > gap_us) break;  /* a pause on the line: the next run */
        if (n == 0) *t_first = t;
        p[n++] = u->rx[k];
        prev = t;
    }
    __asm__ volatile("" ::: "memory");
    u->rx_tail = (uint16_t)(tail + n);
    return n;
}
