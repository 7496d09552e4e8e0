/* tests/test_hal_uart.c - USART driver (hal/stm32f4/uart.c) against a fake register block.
 *
 * Truths: RM0090 table 136 (USARTDIV 45.5625 -> BRR 0x2D9 for 115.2 kbit/s at
 * f_PCLK = 84 MHz, 16x oversampling); the SR/DR/CR1 bit positions of RM0090
 * 30.6; the QEMU 7.2 behaviour the driver copes with (TXE always set, no TXE
 * interrupt): the handler must drain the queue while TXE stays set. */
#include "hal/stm32f4/uart.c"
#include "tests/harness.h"

static usart_regs_t R;
static uint32_t g_ispr;

static void init(stm32_uart_t *u, uint32_t pclk, uint32_t baud)
{
    memset(&R, 0, sizeof R);
    g_ispr = 0;
    stm32_uart_init(u, &R, pclk, baud, &g_ispr, 1u << 5);
}

TEST(brr_from_the_reference_manual)
{
    CHECK(stm32_uart_brr(84000000u, 115200u) == 0x2D9u, "84 MHz 115200: 0x%X", stm32_uart_brr(84000000u, 115200u));
    /* 42 MHz / 460800 = 91.15 -> 91 (USARTDIV 5.6875, error 0.16 %) */
    CHECK(stm32_uart_brr(42000000u, 460800u) == 91u, "42 MHz 460800: %u", stm32_uart_brr(42000000u, 460800u));
    /* the fraction rounds up into the mantissa: 16 MHz / 9600 = 1666.67 -> 1667 = 0x683 */
    CHECK(stm32_uart_brr(16000000u, 9600u) == 0x683u, "16 MHz 9600: 0x%X", stm32_uart_brr(16000000u, 9600u));
    CHECK(stm32_uart_brr(84000000u, 0) == 0, "baud 0 refused");
}

TEST(init_sets_8n1_rx_interrupt)
{
    static stm32_uart_t u;
    init(&u, 84000000u, 115200u);
    CHECK(R.BRR == 0x2D9u, "BRR");
    CHECK(R.CR1 == (USART_CR1_UE | USART_CR1_TE | USART_CR1_RE | USART_CR1_RXNEIE), "CR1 0x%X", R.CR1);
    CHECK(R.CR1 == 0x202Cu, "CR1 by bit number: UE 13, RXNEIE 5, TE 3, RE 2");
    CHECK(R.CR2 == 0 && R.CR3 == 0, "1 stop bit, no flow control");
}

TEST(receive_through_the_handler)
{
    static stm32_uart_t u;
    init(&u, 84000000u, 115200u);
    const char *msg = "hello";
    for (int i = 0; msg[i]; i++) {
        R.SR = USART_SR_RXNE | USART_SR_TXE;
        R.DR = (uint8_t)msg[i];
        stm32_uart_irq(&u);
    }
    R.SR = USART_SR_TXE;  /* an interrupt with nothing received adds nothing */
    stm32_uart_irq(&u);
    uint8_t got[16];
    size_t n = stm32_uart_read(&u, got, sizeof got);
    CHECK(n == 5 && memcmp(got, "hello", 5) == 0, "read %zu", n);
    CHECK(stm32_uart_read(&u, got, sizeof got) == 0, "empty after read");
}

TEST(receive_overflow_and_errors_are_counted)
{
    static stm32_uart_t u;
    init(&u, 84000000u, 115200u);
    for (unsigned i = 0; i < UART_RX_BYTES + 10; i++) {
        R.SR = USART_SR_RXNE;
        R.DR = i & 0xFFu;
        stm32_uart_irq(&u);
    }
    CHECK(u.rx_dropped == 10, "dropped %u", u.rx_dropped);
    R.SR = USART_SR_RXNE | USART_SR_ORE | USART_SR_FE;  /* hardware overrun + framing error */
    stm32_uart_irq(&u);
    CHECK(u.rx_dropped == 12 && u.rx_errors == 1, "dropped %u errors %u", u.rx_dropped, u.rx_errors);
    uint8_t got[UART_RX_BYTES];
    size_t n = stm32_uart_read(&u, got, sizeof got);
    int order = n == UART_RX_BYTES;
    for (size_t i = 0; i < n && order; i++) order = got[i] == (uint8_t)i;
    CHECK(order, "the first %u bytes kept in order", UART_RX_BYTES);
}

TEST(transmit_waits_for_txe_like_silicon)
{
    static stm32_uart_t u;
    init(&u, 84000000u, 115200u);
    CHECK(stm32_uart_write(&u, (const uint8_t *)"abc", 3) == 3, "queued");
    CHECK(R.CR1 & USART_CR1_TXEIE, "TXEIE set");
    CHECK(g_ispr == (1u << 5), "interrupt pended in the NVIC (ISPR bit of the line)");
    R.SR = 0;  /* data register still full: nothing may be written */
    R.DR = 0x1FF;
    stm32_uart_irq(&u);
    CHECK(u.tx_tail == 0 && R.DR == 0x1FF, "no write while TXE is clear");
    CHECK(R.CR1 & USART_CR1_TXEIE, "TXEIE kept while bytes wait");
    R.SR = USART_SR_TXE;
    stm32_uart_irq(&u);
    CHECK(u.tx_tail == 3 && R.DR == 'c', "sent once TXE is set");
    stm32_uart_irq(&u);
    CHECK(!(R.CR1 & USART_CR1_TXEIE), "TXEIE cleared when the queue is empty");
    CHECK(R.CR1 & USART_CR1_RXNEIE, "RX interrupt untouched");
}

TEST(transmit_drains_while_txe_stays_set_like_qemu)
{
    static stm32_uart_t u;
    init(&u, 84000000u, 115200u);
    uint8_t buf[250]; /* a max-size link frame: fits the 256-byte ring */
    for (int i = 0; i < 250; i++) buf[i] = (uint8_t)(i + 1);
    CHECK(stm32_uart_write(&u, buf, 250) == 250, "queued");
    R.SR = USART_SR_TXE | USART_SR_TC;  /* QEMU: always set */
    stm32_uart_irq(&u);
    CHECK(u.tx_tail == 250 && R.DR == 250u, "one interrupt sent all 250 (last byte %u)", R.DR);
    CHECK(!(R.CR1 & USART_CR1_TXEIE), "and stopped the TXE interrupt");
}

TEST(transmit_queue_full_returns_short)
{
    static stm32_uart_t u;
    init(&u, 84000000u, 115200u);
    static uint8_t big[UART_TX_BYTES + 100];
    memset(big, 0x55, sizeof big);
    size_t n = stm32_uart_write(&u, big, sizeof big);
    CHECK(n == UART_TX_BYTES, "took %zu", n);
    CHECK(stm32_uart_write(&u, big, 1) == 0, "full");
    R.SR = USART_SR_TXE;
    stm32_uart_irq(&u);
    CHECK(stm32_uart_write(&u, big, 10) == 10, "room again after draining");
}

TEST(indices_wrap_past_65535)
{
    static stm32_uart_t u;
    init(&u, 84000000u, 115200u);
    u.rx_head = u.rx_tail = 65530;
    u.tx_head = u.tx_tail = 65530;
    for (int i = 0; i < 20; i++) {
        R.SR = USART_SR_RXNE;
        R.DR = (uint32_t)(100 + i);
        stm32_uart_irq(&u);
    }
    uint8_t got[32];
    size_t n = stm32_uart_read(&u, got, sizeof got);
    int ok = n == 20;
    for (int i = 0; i < 20 && ok; i++) ok = got[i] == 100 + i;
    CHECK(ok, "rx across the wrap (%zu)", n);
    CHECK(stm32_uart_write(&u, got, 20) == 20, "tx across the wrap");
    R.SR = USART_SR_TXE;
    stm32_uart_irq(&u);
    CHECK(u.tx_tail == u.tx_head && R.DR == 119u, "drained");
}

int main(void)
{
    RUN(brr_from_the_reference_manual);
    RUN(init_sets_8n1_rx_interrupt);
    RUN(receive_through_the_handler);
    RUN(receive_overflow_and_errors_are_counted);
    RUN(transmit_waits_for_txe_like_silicon);
    RUN(transmit_drains_while_txe_stays_set_like_qemu);
    RUN(transmit_queue_full_returns_short);
    RUN(indices_wrap_past_65535);
    TEST_MAIN_END();
}
