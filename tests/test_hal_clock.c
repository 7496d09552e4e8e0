/* tests/test_hal_clock.c - clock start-up (hal/stm32f4/clock.c) against fake RCC/FLASH/PWR blocks.
 *
 * Truths: the PLLCFGR fields of RM0090 7.3.2 laid out by hand for the
 * Omnibus F4 (8 MHz HSE, M 8, N 336, P 2, Q 7 -> 0x07405408) and the
 * Netduino 2 (25 MHz, M 25, N 240, P 2, Q 5 -> 0x05403C19); CFGR PPRE1 = 101
 * (/4) at bits 12:10, PPRE2 = 100 (/2) at 15:13, SW = 10; FLASH_ACR latency
 * 5 with prefetch and both caches (0x705); timer kernels at twice a divided
 * APB clock (RM0090 figure 21). And every wait ends: a ready bit that never
 * comes (QEMU: RCC reads 0) must not hang - alarm() fails the test if it does. */
#include <signal.h>
#include <unistd.h>

#include "hal/stm32f4/clock.c"
#include "hal/stm32f4/udiv64.c"
#include "tests/harness.h"

static const stm32_clock_cfg_t kOmnibus = {8000000u, 8, 2, 7, 336, 4, 2, 5, true, 0};
static const stm32_clock_cfg_t kNetduino2 = {25000000u, 25, 2, 5, 240, 4, 2, 3, false, 120000000u};

static rcc_regs_t RCC;
static flash_regs_t FL;
static pwr_regs_t PWR;

static void on_alarm(int sig)
{
    (void)sig;
    printf("    stm32_clock_init did not return within 5 s: an unbounded wait\n0 passed, 1 failed\n");
    _exit(1);
}

TEST(pllcfgr_by_hand)
{
    CHECK(stm32_clock_pllcfgr(&kOmnibus) == 0x07405408u, "omnibus 0x%08X", stm32_clock_pllcfgr(&kOmnibus));
    CHECK(stm32_clock_pllcfgr(&kNetduino2) == 0x05403C19u, "netduino2 0x%08X", stm32_clock_pllcfgr(&kNetduino2));
    CHECK(stm32_clock_pll_sysclk_hz(&kOmnibus) == 168000000u, "168 MHz");
    CHECK(stm32_clock_pll_sysclk_hz(&kNetduino2) == 120000000u, "120 MHz");
    stm32_clock_cfg_t p4 = kOmnibus;
    p4.pll_p = 4;
    CHECK(((stm32_clock_pllcfgr(&p4) >> 16) & 3u) == 1u, "PLLP /4 = 01");
}

TEST(configuration_limits)
{
    CHECK(stm32_clock_cfg_valid(&kOmnibus) && stm32_clock_cfg_valid(&kNetduino2), "the shipped boards");
    stm32_clock_cfg_t c = kOmnibus;
    c.pll_n = 360;  /* 180 MHz: an F427, not an F405 */
    CHECK(!stm32_clock_cfg_valid(&c), "SYSCLK over 168 MHz");
    c = kOmnibus;
    c.pll_m = 4;    /* 2 MHz in is fine, but then VCO 672 MHz */
    CHECK(!stm32_clock_cfg_valid(&c), "VCO over 432 MHz");
    c = kOmnibus;
    c.apb1_div = 2; /* 84 MHz APB1 */
    CHECK(!stm32_clock_cfg_valid(&c), "APB1 over 42 MHz");
    c = kOmnibus;
    c.pll_p = 3;
    CHECK(!stm32_clock_cfg_valid(&c), "PLLP 3");
    c = kOmnibus;
    c.hse_hz = 25000000u;  /* wrong crystal for M = 8: 3.125 MHz VCO input */
    CHECK(!stm32_clock_cfg_valid(&c), "VCO input over 2 MHz");
    memset(&RCC, 0, sizeof RCC);
    RCC.CR = RCC_CR_HSION | RCC_CR_HSIRDY | RCC_CR_HSERDY | RCC_CR_PLLRDY;
    RCC.CFGR = RCC_CFGR_SWS_PLL;
    stm32_clock_result_t r = stm32_clock_init(&RCC, &FL, &PWR, &c);
    CHECK(r.source == CLOCK_SRC_HSI && RCC.PLLCFGR == 0 && !(RCC.CR & RCC_CR_HSEON), "a bad configuration is never applied");
}

TEST(silicon_that_comes_up)
{
    memset(&RCC, 0, sizeof RCC);
    memset(&FL, 0, sizeof FL);
    memset(&PWR, 0, sizeof PWR);
    /* a cooperative fake: every ready/status bit already reads as done */
    RCC.CR = RCC_CR_HSION | RCC_CR_HSIRDY | RCC_CR_HSERDY | RCC_CR_PLLRDY;
    RCC.CFGR = RCC_CFGR_SWS_PLL;
    stm32_clock_result_t r = stm32_clock_init(&RCC, &FL, &PWR, &kOmnibus);
    CHECK(r.source == CLOCK_SRC_PLL_HSE, "source %d", r.source);
    CHECK(r.sysclk_hz == 168000000u && r.pclk1_hz == 42000000u && r.pclk2_hz == 84000000u, "buses %u %u %u",
          r.sysclk_hz, r.pclk1_hz, r.pclk2_hz);
    CHECK(r.tim_apb1_hz == 84000000u && r.tim_apb2_hz == 168000000u, "timer kernels %u %u", r.tim_apb1_hz,
          r.tim_apb2_hz);
    CHECK(RCC.PLLCFGR == 0x07405408u, "PLLCFGR 0x%08X", RCC.PLLCFGR);
    CHECK((RCC.CFGR & 0xFCF3u) == 0x9402u, "CFGR 0x%08X", RCC.CFGR);
    CHECK(FL.ACR == 0x705u, "ACR 0x%X", FL.ACR);
    CHECK((PWR.CR & PWR_CR_VOS) && (RCC.APB1ENR & RCC_APB1ENR_PWREN), "VOS scale 1 with PWR clocked");
    CHECK((RCC.CR & (RCC_CR_HSEON | RCC_CR_PLLON)) == (RCC_CR_HSEON | RCC_CR_PLLON), "HSE and PLL on");
}

TEST(crystal_that_never_starts_falls_back_to_hsi)
{
    memset(&RCC, 0, sizeof RCC);
    memset(&FL, 0, sizeof FL);
    memset(&PWR, 0, sizeof PWR);
    RCC.CR = RCC_CR_HSION | RCC_CR_HSIRDY;  /* HSERDY never comes */
    stm32_clock_result_t r = stm32_clock_init(&RCC, &FL, &PWR, &kOmnibus);
    CHECK(r.source == CLOCK_SRC_HSI && r.sysclk_hz == 16000000u, "HSI 16 MHz (%d, %u)", r.source, r.sysclk_hz);
    CHECK(r.pclk1_hz == 16000000u && r.tim_apb1_hz == 16000000u, "undivided buses");
    CHECK(!(RCC.CR & RCC_CR_HSEON) && (RCC.CFGR & RCC_CFGR_SW_Msk) == RCC_CFGR_SW_HSI, "HSE off again, SW = HSI");
}

TEST(pll_that_never_locks_falls_back_to_hsi)
{
    memset(&RCC, 0, sizeof RCC);
    RCC.CR = RCC_CR_HSION | RCC_CR_HSIRDY | RCC_CR_HSERDY;
    stm32_clock_result_t r = stm32_clock_init(&RCC, &FL, &PWR, &kOmnibus);
    CHECK(r.source == CLOCK_SRC_HSI && !(RCC.CR & RCC_CR_PLLON), "HSI, PLL off");
}

TEST(switch_that_never_happens_falls_back_to_hsi)
{
    memset(&RCC, 0, sizeof RCC);
    RCC.CR = RCC_CR_HSION | RCC_CR_HSIRDY | RCC_CR_HSERDY | RCC_CR_PLLRDY;  /* SWS stays HSI */
    stm32_clock_result_t r = stm32_clock_init(&RCC, &FL, &PWR, &kOmnibus);
    CHECK(r.source == CLOCK_SRC_HSI && r.sysclk_hz == 16000000u, "HSI");
    CHECK((RCC.CFGR & (RCC_CFGR_SW_Msk | RCC_CFGR_PPRE1_Msk | RCC_CFGR_PPRE2_Msk)) == 0, "SW and prescalers back");
    CHECK((FL.ACR & 7u) == 5u, "wait states left high (safe at any clock)");
}

TEST(no_rcc_at_all_like_qemu)
{
    memset(&RCC, 0, sizeof RCC);  /* QEMU: RCC reads 0, HSIRDY included (impossible on silicon) */
    stm32_clock_result_t r = stm32_clock_init(&RCC, &FL, &PWR, &kNetduino2);
    CHECK(r.source == CLOCK_SRC_EMULATED && r.sysclk_hz == 120000000u, "emulated 120 MHz (%d)", r.source);
    CHECK(r.pclk1_hz == 30000000u && r.pclk2_hz == 60000000u && r.tim_apb1_hz == 60000000u, "buses");
    memset(&RCC, 0, sizeof RCC);
    r = stm32_clock_init(&RCC, &FL, &PWR, &kOmnibus);  /* a hardware board with no emulated clock: HSI */
    CHECK(r.source == CLOCK_SRC_HSI && r.sysclk_hz == 16000000u, "hardware board: HSI");
}

int main(void)
{
    signal(SIGALRM, on_alarm);
    alarm(5);
    RUN(pllcfgr_by_hand);
    RUN(configuration_limits);
    RUN(silicon_that_comes_up);
    RUN(crystal_that_never_starts_falls_back_to_hsi);
    RUN(pll_that_never_locks_falls_back_to_hsi);
    RUN(switch_that_never_happens_falls_back_to_hsi);
    RUN(no_rcc_at_all_like_qemu);
    TEST_MAIN_END();
}
