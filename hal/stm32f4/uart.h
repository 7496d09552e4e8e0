/* hal/stm32f4/uart.h - USART driver with interrupt-fed ring buffers (RM0090 section 30). */
#ifndef HAL_STM32F4_UART_H
#define HAL_STM32F4_UART_H

#include <stddef.h>
#include <stdint.h>

#include "hal/stm32f4/regs.h"

#define UART_RX_BYTES 512u    /* power of two; 2 max-size link frames (the host may send
                               * while fc_step runs) */
#define UART_TX_BYTES 256u    /* one max-size frame (~250 B on the wire); the sender waits
                               * for room (target_main.c send), so a larger ring would only
                               * hold RAM: at 460800 baud a period's telemetry needs ~13 ms
                               * on the wire whatever the ring */
_Static_assert((UART_RX_BYTES & (UART_RX_BYTES - 1u)) == 0, "ring size must be a power of two");
_Static_assert((UART_TX_BYTES & (UART_TX_BYTES - 1u)) == 0, "ring size must be a power of two");

/* Single producer, single consumer: the interrupt owns rx_head and tx_tail,
 * the main loop rx_tail and tx_head. Indices run free; size divides 2^16. */
typedef struct {
    usart_regs_t *regs;
    uint8_t rx[UART_RX_BYTES];
    uint8_t tx[UART_TX_BYTES];
    volatile uint16_t rx_head, rx_tail;
    volatile uint16_t tx_head, tx_tail;
    volatile uint32_t *irq_pend;   /* NVIC ISPR word of this USART's line, NULL = none */
    uint32_t irq_pend_bit;
    volatile uint32_t rx_dropped;  /* ring full or hardware overrun (ORE) */
    volatile uint32_t rx_errors;   /* framing, noise or parity errors */
} stm32_uart_t;

/* BRR for 16x oversampling: USARTDIV * 16 = f_PCLK / baud, rounded (RM0090 30.3.4). */
uint32_t stm32_uart_brr(uint32_t pclk_hz, uint32_t baud);
/* 8N1, RX interrupt on; the caller enables the NVIC line and passes its ISPR
 * word and bit (stm32_uart_write pends the interrupt to start sending, see uart.c). */
void stm32_uart_init(stm32_uart_t *u, usart_regs_t *regs, uint32_t pclk_hz, uint32_t baud,
               volatile uint32_t *irq_pend, uint32_t irq_pend_bit);
/* The USARTx interrupt handler's body. */
void stm32_uart_irq(stm32_uart_t *u);
/* Queue up to n bytes; returns how many fitted. */
size_t stm32_uart_write(stm32_uart_t *u, const uint8_t *p, size_t n);
/* Take up to max received bytes; returns the count. */
size_t stm32_uart_read(stm32_uart_t *u, uint8_t *p, size_t max);
/* ---- Stamped ports (RC receiver, MAVLink radio): every received byte with
 * its arrival time, read at its RXNE interrupt. The stamp ring keeps the low
 * 16 bits of the clock (half the RAM); stm32_uart_ts_read widens them against
 * the clock read after the ring's head, so a byte must be read within 65 ms
 * of its arrival (a loop period is <= 2 ms). ---- */
#define UART_TS_RX_BYTES 128u   /* 3 ms of CRSF at 420 kbit/s, 22 ms of MAVLink at 57.6 kbit/s */
#define UART_TS_TX_BYTES 128u   /* refilled between periods (11 ms of MAVLink at 115200 baud); a CRSF frame is <= 64 B */
_Static_assert((UART_TS_RX_BYTES & (UART_TS_RX_BYTES - 1u)) == 0, "ring size must be a power of two");
_Static_assert((UART_TS_TX_BYTES & (UART_TS_TX_BYTES - 1u)) == 0, "ring size must be a power of two");

typedef enum {
    STM32_UART_8N1 = 0,   /* 8 data bits, no parity, 1 stop bit (CRSF, MAVLink) */
    STM32_UART_8E2 = 1    /* 8 data bits, even parity, 2 stop bits (SBUS): CR1 M PCE, CR2 STOP=10 */
} stm32_uart_format_t;

typedef struct {
    usart_regs_t *regs;
    uint32_t (*clock_us)(void);    /* arrival clock (hal_time_us) */
    uint8_t rx[UART_TS_RX_BYTES];
    uint16_t rx_t16[UART_TS_RX_BYTES]; /* low 16 bits of clock_us at each byte's interrupt */
    uint8_t tx[UART_TS_TX_BYTES];
    volatile uint16_t rx_head, rx_tail;
    volatile uint16_t tx_head, tx_tail;
    volatile uint32_t *irq_pend;
    uint32_t irq_pend_bit;
    volatile uint32_t rx_dropped;  /* ring full or hardware overrun (ORE) */
    volatile uint32_t rx_errors;   /* framing, noise or parity errors (the byte is dropped) */
} stm32_uart_ts_t;

/* fmt at baud, RX interrupt on (as stm32_uart_init). */
void stm32_uart_ts_init(stm32_uart_ts_t *u, usart_regs_t *regs, uint32_t pclk_hz, uint32_t baud,
                        stm32_uart_format_t fmt, uint32_t (*clock_us)(void),
                        volatile uint32_t *irq_pend, uint32_t irq_pend_bit);
void stm32_uart_ts_irq(stm32_uart_ts_t *u);
size_t stm32_uart_ts_write(stm32_uart_ts_t *u, const uint8_t *p, size_t n);
/* Up to max bytes and their arrival times (t_us may be NULL); returns the count. */
size_t stm32_uart_ts_read(stm32_uart_ts_t *u, uint8_t *p, uint32_t *t_us, size_t max);
/* hal_uart_rx's run: up to max bytes that arrived back to back (each within
 * gap_us of the one before), *t_first the first one's arrival; a longer
 * pause ends the run (the rest stays for the next call). Returns the count. */
size_t stm32_uart_ts_read_run(stm32_uart_ts_t *u, uint8_t *p, size_t max, uint32_t *t_first, uint32_t gap_us);

/* Polled transmit with interrupts off (fault handler): each byte waits at most loops. */
void stm32_uart_write_polled(usart_regs_t *regs, const uint8_t *p, size_t n, uint32_t loops);

#endif
