/* tests/test_hal_esc.c - ESC timer outputs (hal/stm32f4/esc_timer.c) against fake timer blocks.
 *
 * Truths worked by hand from RM0090: a timer counts at f_kernel / (PSC + 1)
 * and its period is ARR + 1 ticks; PWM mode 1 is OCxM = 110 with the preload
 * bit OCxPE (CCMRx byte 0x68); CCxE is CCER bit 4x; TIM1/8 need BDTR.MOE
 * (bit 15); CR1 = ARPE | CEN = 0x81. E.g. 84 MHz at 490 Hz: the smallest
 * prescaler with a 16-bit period is /3 (171428 ticks > 65536 at /1 and /2),
 * 28 MHz, period 57143 ticks, 1000 us = 28000 ticks. Protocol pulse ranges:
 * PWM 1000-2000 us, OneShot125 125-250 us. */
#include "hal/stm32f4/esc_timer.c"
#include "hal/stm32f4/udiv64.c"
#include "tests/harness.h"

static tim_regs_t T3, T2, T1;

static void reset_fakes(void)
{
    memset(&T3, 0, sizeof T3);
    memset(&T2, 0, sizeof T2);
    memset(&T1, 0, sizeof T1);
}

TEST(divider_by_hand)
{
    uint32_t psc, arr;
    stm32_esc_divider(84000000u, 490u, &psc, &arr);
    CHECK(psc == 2 && arr == 57142, "84 MHz 490 Hz: psc %u arr %u", psc, arr);
    stm32_esc_divider(84000000u, 50u, &psc, &arr);   /* 1.68 M ticks: /26 -> 3230769 Hz, 64615 ticks */
    CHECK(psc == 25 && arr == 64614, "84 MHz 50 Hz: psc %u arr %u", psc, arr);
    stm32_esc_divider(84000000u, 400u, &psc, &arr);  /* /4 -> 21 MHz, 52500 ticks */
    CHECK(psc == 3 && arr == 52499, "84 MHz 400 Hz: psc %u arr %u", psc, arr);
    stm32_esc_divider(168000000u, 400u, &psc, &arr); /* /7 (420000 / 65536 = 6.4) -> 24 MHz, 60000 */
    CHECK(psc == 6 && arr == 59999, "168 MHz 400 Hz: psc %u arr %u", psc, arr);
    stm32_esc_divider(84000000u, 2000u, &psc, &arr); /* 42000 ticks fit at /1 */
    CHECK(psc == 0 && arr == 41999, "84 MHz 2 kHz: psc %u arr %u", psc, arr);
}

static stm32_esc_hw_t hw(tim_regs_t *t, uint8_t ch, bool adv, uint32_t clk)
{
    stm32_esc_hw_t h = {t, ch, adv, clk};
    return h;
}

TEST(pwm_configuration_registers)
{
    reset_fakes();
    stm32_esc_hw_t h[4] = {hw(&T3, 2, false, 84000000u), hw(&T3, 3, false, 84000000u), hw(&T2, 0, false, 84000000u),
                     hw(&T1, 1, true, 168000000u)};
    stm32_esc_t e;
    CHECK(stm32_esc_config(&e, h, 4, HAL_ESC_PWM, 490u) == HAL_OK, "config");
    CHECK(T3.PSC == 2 && T3.ARR == 57142, "TIM3 psc %u arr %u", T3.PSC, T3.ARR);
    CHECK(T3.CCMR2 == 0x6868u && T3.CCMR1 == 0, "TIM3 CH3+CH4 PWM1 preload: CCMR2 0x%X", T3.CCMR2);
    CHECK(T3.CCER == ((1u << 8) | (1u << 12)), "TIM3 CC3E CC4E: 0x%X", T3.CCER);
    CHECK(T2.CCMR1 == 0x68u && T2.CCER == 1u, "TIM2 CH1");
    CHECK(T1.CCMR1 == 0x6800u && T1.CCER == (1u << 4) && (T1.BDTR & (1u << 15)), "TIM1 CH2 with MOE");
    CHECK(T3.CR1 == 0x81u && T3.EGR == 1u, "ARPE|CEN, update generated");
    CHECK(T3.CCR[2] == 28000 && T3.CCR[3] == 28000 && T2.CCR[0] == 28000, "disarmed 1000 us = 28000 ticks");
    /* TIM1 at 168 MHz, 490 Hz: /6 -> 28 MHz as well */
    CHECK(T1.PSC == 5 && T1.CCR[1] == 28000, "TIM1 psc %u ccr %u", T1.PSC, T1.CCR[1]);
    CHECK(!(T3.BDTR & (1u << 15)), "no MOE on a general-purpose timer");
}

TEST(pulse_writes_and_clamps)
{
    reset_fakes();
    stm32_esc_hw_t h[2] = {hw(&T3, 0, false, 84000000u), hw(&T3, 1, false, 84000000u)};
    stm32_esc_t e;
    CHECK(stm32_esc_config(&e, h, 2, HAL_ESC_PWM, 490u) == HAL_OK, "config");
    uint32_t p[2] = {1500000u, 2000000u};
    CHECK(stm32_esc_write_ns(&e, p, 2) == HAL_OK, "write");
    CHECK(T3.CCR[0] == 42000 && T3.CCR[1] == 56000, "1500 us = 42000, 2000 us = 56000 (%u %u)", T3.CCR[0], T3.CCR[1]);
    uint32_t q[2] = {200000u, 5000000u};
    CHECK(stm32_esc_write_ns(&e, q, 2) == HAL_OK, "write out of range");
    CHECK(T3.CCR[0] == 28000 && T3.CCR[1] == 56000, "clamped to 1000..2000 us (%u %u)", T3.CCR[0], T3.CCR[1]);
    uint32_t r[1] = {1000036u};  /* 1000.036 us = 28001.008 ticks -> 28001 */
    stm32_esc_write_ns(&e, r, 1);
    CHECK(T3.CCR[0] == 28001, "rounding to the nearest tick: %u", T3.CCR[0]);
    CHECK(stm32_esc_write_ns(&e, p, 3) == HAL_ERR_ARG, "more channels than configured");
    stm32_esc_disarm(&e);
    CHECK(T3.CCR[0] == 28000 && T3.CCR[1] == 28000, "disarm");
}

TEST(oneshot125)
{
    reset_fakes();
    stm32_esc_hw_t h[1] = {hw(&T3, 0, false, 84000000u)};
    stm32_esc_t e;
    CHECK(stm32_esc_config(&e, h, 1, HAL_ESC_ONESHOT125, 2000u) == HAL_OK, "config");
    CHECK(T3.PSC == 0 && T3.ARR == 41999, "84 MHz undivided, 2 kHz");
    CHECK(T3.CCR[0] == 10500, "disarmed 125 us = 10500 ticks (%u)", T3.CCR[0]);
    uint32_t p[1] = {250000u};
    stm32_esc_write_ns(&e, p, 1);
    CHECK(T3.CCR[0] == 21000, "250 us = 21000 ticks");
}

TEST(refuses_what_it_cannot_do)
{
    reset_fakes();
    stm32_esc_hw_t h[1] = {hw(&T3, 0, false, 84000000u)};
    stm32_esc_t e;
    memset(&e, 0, sizeof e);
    CHECK(stm32_esc_config(&e, h, 1, HAL_ESC_DSHOT600, 8000u) == HAL_ERR_UNSUPPORTED, "DShot is dshot_timer.c's");
    CHECK(stm32_esc_config(&e, h, 1, HAL_ESC_PWM, 500u) == HAL_ERR_ARG, "PWM above 490 Hz");
    CHECK(stm32_esc_config(&e, h, 1, HAL_ESC_PWM, 49u) == HAL_ERR_ARG, "below 50 Hz");
    CHECK(stm32_esc_config(&e, h, 1, HAL_ESC_ONESHOT125, 4000u) == HAL_ERR_ARG, "OneShot125 faster than its 250 us pulse");
    CHECK(stm32_esc_config(&e, h, HAL_ESC_MAX + 1, HAL_ESC_PWM, 400u) == HAL_ERR_ARG, "too many outputs");
    stm32_esc_hw_t bad = hw(&T3, 4, false, 84000000u);
    CHECK(stm32_esc_config(&e, &bad, 1, HAL_ESC_PWM, 400u) == HAL_ERR_ARG, "channel 5");
    CHECK(stm32_esc_config(&e, h, 1, (hal_esc_protocol_t)99, 400u) == HAL_ERR_ARG, "unknown protocol");
    uint32_t p[1] = {1500000u};
    CHECK(stm32_esc_write_ns(&e, p, 1) == HAL_ERR_ARG, "write before a good config");
    CHECK(T3.CR1 == 0 && T3.CCR[0] == 0, "refused configs touch nothing");
}

TEST(fault_path_distrusts_corrupt_state)
{
    reset_fakes();
    stm32_esc_hw_t h[2] = {hw(&T3, 0, false, 84000000u), hw(&T3, 1, false, 84000000u)};
    stm32_esc_t e;
    CHECK(stm32_esc_config(&e, h, 2, HAL_ESC_PWM, 490u) == HAL_OK, "config");
    CHECK(stm32_esc_disarm_ccr_checked(&e, 1, T3.ARR) == 28000, "intact: the disarm value");
    CHECK(stm32_esc_disarm_ccr_checked(&e, 1, 12345) == 0, "ARR disagrees: no pulse");
    CHECK(stm32_esc_disarm_ccr_checked(&e, 2, T3.ARR) == 0, "output not configured: no pulse");
    e.ch[0].disarm_ccr = 60000;  /* beyond the period */
    CHECK(stm32_esc_disarm_ccr_checked(&e, 0, T3.ARR) == 0, "out-of-period value: no pulse");
    e.magic ^= 1u;
    CHECK(stm32_esc_disarm_ccr_checked(&e, 1, T3.ARR) == 0, "bad magic: no pulse");
    uint32_t before = T3.CCR[1];
    stm32_esc_disarm(&e);
    CHECK(T3.CCR[1] == before, "stm32_esc_disarm ignores a corrupt state");
}

int main(void)
{
    RUN(divider_by_hand);
    RUN(pwm_configuration_registers);
    RUN(pulse_writes_and_clamps);
    RUN(oneshot125);
    RUN(refuses_what_it_cannot_do);
    RUN(fault_path_distrusts_corrupt_state);
    TEST_MAIN_END();
}
