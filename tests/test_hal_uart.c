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

/* ---- stamped ports (RC receiver, MAVLink) ---- */

static uint32_t g_now;
static uint32_t fake_clock(void) { return g_now; }

static void ts_init(stm32_uart_ts_t *u, uint32_t pclk, uint32_t baud, stm32_uart_format_t fmt)
{
    memset(&R, 0, sizeof R);
    g_ispr = 0;
    stm32_uart_ts_init(u, &R, pclk, baud, fmt, fake_clock, &g_ispr, 1u << 7);
}

/* USARTDIV = f_PCLK / (16 * baud) (RM0090 30.3.4, OVER8 = 0); BRR = round(16 * USARTDIV),
 * i.e. DIV_Mantissa in bits 15:4 and DIV_Fraction in 3:0. Worked values by hand:
 *   84 MHz / 420000 = 200 exactly          -> 200 = 0x0C8 (12.5 * 16)
 *   42 MHz / 420000 = 100 exactly          -> 100 = 0x064 (6.25 * 16)
 *   84 MHz / 100000 = 840                  -> 0x348 (52.5 * 16)
 *   42 MHz / 100000 = 420                  -> 0x1A4 (26.25 * 16)
 *   84 MHz / 57600 = 1458.33               -> 1458 = 0x5B2 (91.125 * 16, error 0.02 %)
 *   42 MHz / 57600 = 729.17                -> 729 = 0x2D9 (45.5625: RM0090 table 136's 115200 at 84 MHz)
 *   42 MHz / 115200 = 364.58               -> 365 = 0x16D (22.8125 * 16, error 0.11 %)
 *   84 MHz / 460800 = 182.29               -> 182 = 0x0B6 (11.375 * 16, error 0.16 %) */
TEST(brr_for_rc_and_mavlink_bauds)
{
    static const struct { uint32_t pclk, baud, brr; } t[] = {
        {84000000u, 420000u, 0x0C8u}, {42000000u, 420000u, 0x064u},
        {84000000u, 100000u, 0x348u}, {42000000u, 100000u, 0x1A4u},
        {84000000u, 57600u, 0x5B2u},  {42000000u, 57600u, 0x2D9u},
        {84000000u, 115200u, 0x2D9u}, {42000000u, 115200u, 0x16Du},
        {84000000u, 460800u, 0x0B6u}, {42000000u, 460800u, 0x05Bu},
    };
    for (size_t i = 0; i < sizeof t / sizeof t[0]; i++) {
        uint32_t b = stm32_uart_brr(t[i].pclk, t[i].baud);
        CHECK(b == t[i].brr, "%u Hz %u baud: BRR 0x%X, want 0x%X", t[i].pclk, t[i].baud, b, t[i].brr);
        /* the baud it gives is within 0.2 % of the asked one */
        double got = (double)t[i].pclk / (double)b;
        CHECK(got > 0.998 * t[i].baud && got < 1.002 * t[i].baud, "%u baud off by more than 0.2 %%", t[i].baud);
    }
}

TEST(sbus_frame_format_8e2)
{
    static stm32_uart_ts_t u;
    ts_init(&u, 84000000u, 100000u, STM32_UART_8E2);
    /* RM0090 30.6.4 CR1: M bit 12 (9-bit word: 8 data + parity), PCE bit 10, PS bit 9 = 0 (even);
     * 30.6.5 CR2: STOP bits 13:12 = 10 (2 stop bits) */
    CHECK(R.CR1 == ((1u << 13) | (1u << 12) | (1u << 10) | (1u << 5) | (1u << 3) | (1u << 2)),
          "CR1 0x%X: UE M PCE RXNEIE TE RE, PS clear", R.CR1);
    CHECK(R.CR1 == 0x342Cu, "CR1 = 0x342C");
    CHECK(R.CR2 == 0x2000u, "CR2 0x%X: STOP = 10", R.CR2);
    CHECK(R.BRR == 0x348u, "BRR 0x%X", R.BRR);
    ts_init(&u, 84000000u, 420000u, STM32_UART_8N1);
    CHECK(R.CR1 == 0x202Cu && R.CR2 == 0 && R.BRR == 0x0C8u, "CRSF: 8N1 (CR1 0x%X CR2 0x%X) BRR 0x%X", R.CR1, R.CR2, R.BRR);
}

TEST(bytes_come_with_their_arrival_times)
{
    static stm32_uart_ts_t u;
    ts_init(&u, 84000000u, 420000u, STM32_UART_8N1);
    /* a CRSF byte every 23.8 us (10 bits at 420 kbit/s); the clock runs past 2^16 and 2^32 */
    g_now = 0xFFFFFF00u;
    uint32_t want[40];
    for (int i = 0; i < 40; i++) {
        g_now += 24u;
        want[i] = g_now;
        R.SR = USART_SR_RXNE | USART_SR_TXE;
        R.DR = (uint32_t)(0xC8 + i) & 0xFFu;
        stm32_uart_ts_irq(&u);
    }
    g_now += 1500u;  /* read 1.5 ms later (the next period) */
    uint8_t b[64];
    uint32_t t[64];
    size_t n = stm32_uart_ts_read(&u, b, t, sizeof b);
    int ok = n == 40;
    for (int i = 0; i < 40 && ok; i++) ok = b[i] == (uint8_t)(0xC8 + i) && t[i] == want[i];
    CHECK(ok, "40 bytes with the clock at their interrupt, across the 32-bit wrap (n %zu)", n);
    /* a byte 60 ms old still gets its own time (the stamp keeps 16 bits: 65.5 ms) */
    R.SR = USART_SR_RXNE;
    R.DR = 0x55;
    uint32_t t_arr = g_now;
    stm32_uart_ts_irq(&u);
    g_now += 60000u;
    n = stm32_uart_ts_read(&u, b, t, sizeof b);
    CHECK(n == 1 && b[0] == 0x55 && t[0] == t_arr, "60 ms later: t %u want %u", t[0], t_arr);
    CHECK(stm32_uart_ts_read(&u, b, NULL, sizeof b) == 0, "empty");
}

TEST(stamped_overflow_and_parity_errors_counted)
{
    static stm32_uart_ts_t u;
    ts_init(&u, 84000000u, 100000u, STM32_UART_8E2);
    for (unsigned i = 0; i < UART_TS_RX_BYTES + 7; i++) {
        R.SR = USART_SR_RXNE;
        R.DR = 0x100u | (i & 0xFFu);  /* bit 8 = the parity bit with M=1 PCE=1: not data */
        stm32_uart_ts_irq(&u);
    }
    CHECK(u.rx_dropped == 7, "ring full: dropped %u", u.rx_dropped);
    R.SR = USART_SR_RXNE | USART_SR_PE;  /* a parity error: counted, the byte not handed on */
    R.DR = 0x42;
    stm32_uart_ts_irq(&u);
    R.SR = USART_SR_RXNE | USART_SR_ORE;  /* overrun: the one before was lost in hardware */
    stm32_uart_ts_irq(&u);
    CHECK(u.rx_errors == 1 && u.rx_dropped == 9, "errors %u dropped %u", u.rx_errors, u.rx_dropped);
    static uint8_t b[UART_TS_RX_BYTES];
    size_t n = stm32_uart_ts_read(&u, b, NULL, sizeof b);
    int ok = n == UART_TS_RX_BYTES;
    for (size_t i = 0; i < n && ok; i++) ok = b[i] == (uint8_t)i;
    CHECK(ok, "the first %u kept in order, data bits only", UART_TS_RX_BYTES);
    R.SR = USART_SR_RXNE | USART_SR_FE;
    stm32_uart_ts_irq(&u);
    CHECK(u.rx_errors == 2 && stm32_uart_ts_read(&u, b, NULL, sizeof b) == 0, "framing error: dropped byte");
}

TEST(stamped_transmit_queue)
{
    static stm32_uart_ts_t u;
    ts_init(&u, 84000000u, 57600u, STM32_UART_8N1);
    static uint8_t f[300];
    for (int i = 0; i < 300; i++) f[i] = (uint8_t)i;
    size_t n = stm32_uart_ts_write(&u, f, sizeof f);
    CHECK(n == UART_TS_TX_BYTES, "took %zu of 300", n);
    CHECK((R.CR1 & USART_CR1_TXEIE) && g_ispr == (1u << 7), "TXEIE on and the line pended");
    R.SR = USART_SR_TXE;
    stm32_uart_ts_irq(&u);
    CHECK(u.tx_tail == UART_TS_TX_BYTES && R.DR == (uint8_t)(UART_TS_TX_BYTES - 1u), "drained");
    CHECK(!(R.CR1 & USART_CR1_TXEIE), "TXEIE off");
    CHECK(stm32_uart_ts_write(&u, f + n, 300 - n) == UART_TS_TX_BYTES, "room again after draining");
    static stm32_uart_ts_t closed;  /* never opened: nothing in, nothing out */
    memset(&closed, 0, sizeof closed);
    CHECK(stm32_uart_ts_write(&closed, f, 3) == 0 && stm32_uart_ts_read(&closed, f, NULL, 3) == 0, "closed port");
}

/* hal_uart_rx's contract (hal.h): a run of back-to-back bytes with its first
 * one's time; a pause on the line ends it. Two CRSF frames' worth: 3 bytes
 * 24 us apart (10 bits at 420 kbit/s = 23.8 us), a 4 ms pause, 2 more. */
TEST(runs_end_at_a_pause_on_the_line)
{
    static stm32_uart_ts_t u;
    ts_init(&u, 84000000u, 420000u, STM32_UART_8N1);
    const uint32_t at[5] = {1000, 1024, 1048, 5048, 5072};
    for (int i = 0; i < 5; i++) {
        g_now = at[i];
        R.SR = USART_SR_RXNE;
        R.DR = (uint32_t)(0x10 + i);
        stm32_uart_ts_irq(&u);
    }
    g_now = 6000;
    uint8_t b[8];
    uint32_t t0 = 0;
    const uint32_t gap = 36;  /* 1.5 byte times, as hal_uart_rx */
    size_t n = stm32_uart_ts_read_run(&u, b, sizeof b, &t0, gap);
    CHECK(n == 3 && t0 == 1000 && b[0] == 0x10 && b[2] == 0x12, "first run: %zu bytes from t %u", n, t0);
    n = stm32_uart_ts_read_run(&u, b, sizeof b, &t0, gap);
    CHECK(n == 2 && t0 == 5048 && b[0] == 0x13 && b[1] == 0x14, "second run: %zu bytes from t %u", n, t0);
    CHECK(stm32_uart_ts_read_run(&u, b, sizeof b, &t0, gap) == 0, "then nothing");
    /* max cuts a run: the rest continues it */
    for (int i = 0; i < 4; i++) {
        g_now = 7000u + 24u * (uint32_t)i;
        R.SR = USART_SR_RXNE;
        R.DR = (uint32_t)i;
        stm32_uart_ts_irq(&u);
    }
    n = stm32_uart_ts_read_run(&u, b, 3, &t0, gap);
    CHECK(n == 3 && t0 == 7000, "cut at max");
    n = stm32_uart_ts_read_run(&u, b, 3, &t0, gap);
    CHECK(n == 1 && t0 == 7072 && b[0] == 3, "the rest with its own time %u", t0);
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
    RUN(brr_for_rc_and_mavlink_bauds);
    RUN(sbus_frame_format_8e2);
    RUN(bytes_come_with_their_arrival_times);
    RUN(stamped_overflow_and_parity_errors_counted);
    RUN(stamped_transmit_queue);
    RUN(runs_end_at_a_pause_on_the_line);
    TEST_MAIN_END();
}
