/* tests/test_hal_exti.c - the IMU data-ready line: EXTI set-up and edge stamps
 * (hal/stm32f4/exti.c) against SYSCFG/EXTI register models.
 *
 * Truths (RM0090 9.2.3-9.2.6, 12.3, table 61): SYSCFG_EXTICR1..4 hold 4 bits
 * per line, line n in EXTICR[n / 4] at bits 4 (n % 4); port C is 0b0010; so
 * PC4 (the Omnibus F4's MPU-6000 INT) is EXTICR2 bits 3:0 = 2. RTSR/FTSR/IMR
 * bit n; PR is rc_w1 (a 1 clears, a 0 leaves). EXTI0..4 are NVIC lines 6..10,
 * EXTI9_5 23, EXTI15_10 40. */
#include "hal/stm32f4/exti.c"
#include "tests/harness.h"

static syscfg_regs_t SC;
static exti_regs_t EX;

TEST(pc4_rising_edge_on_exti4)
{
    memset(&SC, 0, sizeof SC);
    memset(&EX, 0, sizeof EX);
    SC.EXTICR[1] = 0x3330u;        /* lines 5..7 routed elsewhere: must stay */
    EX.FTSR = 0xFFFFu;
    EX.RTSR = 0x0001u;
    stm32_exti_rising(&SC, &EX, 2, 4);
    CHECK(SC.EXTICR[1] == 0x3332u, "EXTICR2 bits 3:0 = 2 (port C): 0x%04X", SC.EXTICR[1]);
    CHECK(SC.EXTICR[0] == 0 && SC.EXTICR[2] == 0 && SC.EXTICR[3] == 0, "other registers untouched");
    CHECK(EX.RTSR == 0x0011u && EX.FTSR == 0xFFEFu, "rising only on line 4, others kept");
    CHECK(EX.IMR == 0x0010u, "line 4 unmasked");
    CHECK(EX.PR == 0x0010u, "a stale pending bit cleared (1 written to bit 4 only)");
    stm32_exti_rising(&SC, &EX, 7, 15);
    CHECK((SC.EXTICR[3] >> 12) == 7u && EX.IMR == 0x8010u, "PH15 on line 15");
    stm32_exti_rising(&SC, &EX, 2, 16);
    CHECK(EX.IMR == 0x8010u, "line 16 refused");
}

TEST(nvic_lines)
{
    CHECK(stm32_exti_irq(0) == 6 && stm32_exti_irq(4) == 10, "EXTI0..4: 6..10");
    CHECK(stm32_exti_irq(5) == 23 && stm32_exti_irq(9) == 23, "EXTI9_5: 23");
    CHECK(stm32_exti_irq(10) == 40 && stm32_exti_irq(15) == 40, "EXTI15_10: 40");
}

TEST(handler_takes_only_its_line)
{
    memset(&EX, 0, sizeof EX);
    EX.PR = 0x0001u;  /* line 0 pending, not ours */
    CHECK(!stm32_exti_take(&EX, 4), "line 4 not pending");
    CHECK(EX.PR == 0x0001u, "nothing written");
    EX.PR = 0x0011u;
    CHECK(stm32_exti_take(&EX, 4), "line 4 pending");
    CHECK(EX.PR == 0x0010u, "the write is 1 << 4 (rc_w1: clears line 4 alone)");
}

TEST(samples_get_their_edge_time_once)
{
    stm32_edge_stamp_t s;
    memset(&s, 0, sizeof s);
    uint32_t t = 777;
    CHECK(!stm32_edge_take(&s, &t) && t == 777, "no edge yet: the reader keeps its own time");
    stm32_edge_stamp(&s, 1000);
    CHECK(stm32_edge_take(&s, &t) && t == 1000, "the edge's time");
    CHECK(!stm32_edge_take(&s, &t), "used once");
    stm32_edge_stamp(&s, 1125);
    stm32_edge_stamp(&s, 1250);  /* two samples between reads: the registers hold the newer */
    CHECK(stm32_edge_take(&s, &t) && t == 1250, "the newest edge: %u", t);
    s.edges = 0xFFFFFFFFu;
    s.used = 0xFFFFFFFFu;
    stm32_edge_stamp(&s, 5);
    CHECK(stm32_edge_take(&s, &t) && t == 5, "the count wraps");
}

int main(void)
{
    RUN(pc4_rising_edge_on_exti4);
    RUN(nvic_lines);
    RUN(handler_takes_only_its_line);
    RUN(samples_get_their_edge_time_once);
    TEST_MAIN_END();
}
