/* tests/test_hal_misc.c - battery ADC, independent watchdog and SysTick time base
 * (hal/stm32f4/adc.c, iwdg.c, timebase.c) against fake register blocks.
 *
 * Truths by hand: V = raw / 4095 * 3.3 V * divider (12-bit, VREF 3.3 V), so
 * raw 2048 behind 11:1 is 18.1544 V; SMPR1 holds channels 10-18 at 3 bits
 * each (channel 12 -> bits 8:6), SQR3 SQ1 = channel (RM0090 13.13); the IWDG
 * counts LSI / (4 << PR) with a 12-bit reload (RM0090 19.3): 100 ms at
 * 32 kHz / 4 = 800 ticks; SysTick counts LOAD..0 once per ms at the core
 * clock (PM0214 4.5): LOAD = 167999 at 168 MHz. */
#include "hal/stm32f4/adc.c"
#include "hal/stm32f4/iwdg.c"
#include "hal/stm32f4/timebase.c"
#include "tests/harness.h"

static adc_regs_t ADC;
static adc_common_regs_t ADCC;
static iwdg_regs_t IW;
static systick_regs_t ST;
static scb_regs_t SCB;

TEST(adc_setup_and_scaling)
{
    memset(&ADC, 0, sizeof ADC);
    memset(&ADCC, 0, sizeof ADCC);
    adc_vbat_t a;
    adc_vbat_init(&a, &ADC, &ADCC, 12, 11000);
    CHECK(((ADC.SMPR1 >> 6) & 7u) == 7u && (ADC.SMPR1 & ~(7u << 6)) == 0, "channel 12 longest sample time");
    CHECK(ADC.SQR3 == 12 && ADC.SQR1 == 0, "one conversion of channel 12");
    CHECK(((ADCC.CCR >> 16) & 3u) == 1u, "ADCCLK = PCLK2 / 4");
    CHECK(ADC.CR2 == (ADC_CR2_ADON | ADC_CR2_SWSTART), "on and started");
    CHECK(adc_vbat_mv(&a, 2048) == 18154, "2048 -> %u mV", adc_vbat_mv(&a, 2048));
    CHECK(adc_vbat_mv(&a, 4095) == 36300, "full scale -> %u mV", adc_vbat_mv(&a, 4095));
    CHECK(adc_vbat_mv(&a, 0) == 0, "zero");
    adc_vbat_t b;
    adc_vbat_init(&b, &ADC, &ADCC, 3, 1000);
    CHECK(((ADC.SMPR2 >> 9) & 7u) == 7u, "channel 3 in SMPR2 bits 11:9");
}

TEST(adc_poll_never_waits)
{
    memset(&ADC, 0, sizeof ADC);
    adc_vbat_t a;
    adc_vbat_init(&a, &ADC, &ADCC, 12, 11000);
    CHECK(adc_vbat_poll_mv(&a) == 0 && a.conversions == 0, "nothing converted yet: last value (0)");
    ADC.SR = ADC_SR_EOC;
    ADC.DR = 2048;
    CHECK(adc_vbat_poll_mv(&a) == 18154 && a.conversions == 1, "takes the finished conversion");
    ADC.SR = 0;
    ADC.CR2 = 0;
    CHECK(adc_vbat_poll_mv(&a) == 18154, "keeps the last value while converting");
    CHECK(ADC.CR2 & ADC_CR2_SWSTART, "and starts the next conversion");
}

TEST(iwdg_dividers_by_hand)
{
    uint32_t pr, rlr;
    iwdg_divider(100, &pr, &rlr);
    CHECK(pr == 0 && rlr == 799, "100 ms: PR %u RLR %u", pr, rlr);
    iwdg_divider(500, &pr, &rlr);   /* 4000 ticks at /4 fit 4096 */
    CHECK(pr == 0 && rlr == 3999, "500 ms: PR %u RLR %u", pr, rlr);
    iwdg_divider(1000, &pr, &rlr);  /* /8: 4 kHz, 4000 ticks */
    CHECK(pr == 1 && rlr == 3999, "1 s: PR %u RLR %u", pr, rlr);
    iwdg_divider(32768, &pr, &rlr); /* /256: 125 Hz, 4096 ticks: the longest */
    CHECK(pr == 6 && rlr == 4095, "32.768 s: PR %u RLR %u", pr, rlr);
    iwdg_divider(100000, &pr, &rlr);
    CHECK(pr == 6 && rlr == 4095, "longer: clamped");
    iwdg_divider(0, &pr, &rlr);
    CHECK(pr == 0 && rlr <= 7, "0 ms: the shortest");
}

TEST(iwdg_start_is_bounded)
{
    memset(&IW, 0, sizeof IW);
    CHECK(iwdg_start(&IW, 100) == HAL_OK, "start");
    CHECK(IW.PR == 0 && IW.RLR == 799 && IW.KR == IWDG_KEY_RELOAD, "programmed and reloaded");
    memset(&IW, 0, sizeof IW);
    IW.SR = IWDG_SR_PVU | IWDG_SR_RVU;  /* update never completes */
    CHECK(iwdg_start(&IW, 100) == HAL_ERR_TIMEOUT, "stuck status: reported, not hung");
    CHECK(IW.KR == IWDG_KEY_RELOAD, "still reloaded");
}

TEST(systick_time_base)
{
    memset(&ST, 0, sizeof ST);
    memset(&SCB, 0, sizeof SCB);
    timebase_t t;
    timebase_init(&t, &ST, &SCB, 168000000u);
    CHECK(ST.LOAD == 167999 && ST.CTRL == 7u, "LOAD %u CTRL %u", ST.LOAD, ST.CTRL);
    for (int i = 0; i < 5; i++) timebase_tick(&t);
    ST.VAL = 167999 - 168 * 250;  /* 250 us into the 6th ms */
    CHECK(timebase_us(&t) == 5250, "5250 us: %u", timebase_us(&t));
    CHECK(timebase_cycles(&t) == 5u * 168000u + 42000u, "cycles %u", timebase_cycles(&t));
    /* the counter wrapped but the interrupt has not run yet */
    SCB.ICSR = SCB_ICSR_PENDSTSET;
    ST.VAL = 167999 - 168 * 3;
    CHECK(timebase_us(&t) == 6003, "pending tick counted: %u", timebase_us(&t));
    SCB.ICSR = 0;
    t.ms = 4294967u;  /* ms * 1000 wraps 2^32: time stays continuous modulo 2^32 */
    ST.VAL = 167999;
    uint32_t a = timebase_us(&t);
    timebase_tick(&t);
    uint32_t b = timebase_us(&t);
    CHECK(b - a == 1000u, "1000 us across the wrap (%u)", b - a);
    timebase_t q;
    timebase_init(&q, &ST, &SCB, 16000000u);
    CHECK(ST.LOAD == 15999 && q.cycles_per_us == 16, "HSI fallback: 16 MHz");
}

int main(void)
{
    RUN(adc_setup_and_scaling);
    RUN(adc_poll_never_waits);
    RUN(iwdg_dividers_by_hand);
    RUN(iwdg_start_is_bounded);
    RUN(systick_time_base);
    TEST_MAIN_END();
}
