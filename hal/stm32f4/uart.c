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
