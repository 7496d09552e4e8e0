/* tests/test_hal_misc.c - battery ADC, independent watchdog, SysTick time base, SPI and GPIO
 * (hal/stm32f4/adc.c, iwdg.c, timebase.c, spi.c, gpio.c) against fake register blocks.
 *
 * Truths by hand: V = raw / 4095 * 3.3 V * divider (12-bit, VREF 3.3 V), so
 * raw 2048 behind 11:1 is 18.1544 V; SMPR1 holds channels 10-18 at 3 bits
 * each (channel 12 -> bits 8:6), SQR3 SQ1 = channel (RM0090 13.13); the IWDG
 * counts LSI / (4 << PR) with a 12-bit reload (RM0090 19.3): 100 ms at
 * 32 kHz / 4 = 800 ticks; SysTick counts LOAD..0 once per ms at the core
 * clock (PM0214 4.5): LOAD = 167999 at 168 MHz. SPI SCK = PCLK / 2^(BR+1)
 * (RM0090 28.5.1): 84 MHz -> 656 kHz at BR 6 (<= 1 MHz), 10.5 MHz at BR 2
 * (<= 20 MHz); a fake SPI block is a loopback (DR reads what was written).
 * GPIO: 2 mode bits per pin in MODER, 4 AF bits per pin in AFRL/AFRH.
 * Battery current: pin mV = raw * 3300 / 4095 = raw * 220 / 273, so raw 1638
 * (= 6 * 273) is 1320 mV exactly: 33 A at 40 mV/A, (1320 - 120) / 40 = 30 A
 * with a 120 mV offset. Channel 11 -> SMPR1 bits 5:3. */
#include <math.h>

#include "hal/stm32f4/adc.c"
#include "hal/stm32f4/udiv64.c"
#include "hal/stm32f4/iwdg.c"
#include "hal/stm32f4/gpio.c"
#include "hal/stm32f4/spi.c"
#include "hal/stm32f4/timebase.c"
#include "hal/boards/omnibusf4.h"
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
    stm32_adc_vbat_t a;
    stm32_adc_vbat_init(&a, &ADC, &ADCC, 12, 11000);
    CHECK(((ADC.SMPR1 >> 6) & 7u) == 7u && (ADC.SMPR1 & ~(7u << 6)) == 0, "channel 12 longest sample time");
    CHECK(ADC.SQR3 == 12 && ADC.SQR1 == 0, "one conversion of channel 12");
    CHECK(((ADCC.CCR >> 16) & 3u) == 1u, "ADCCLK = PCLK2 / 4");
    CHECK(ADC.CR2 == (ADC_CR2_ADON | ADC_CR2_SWSTART), "on and started");
    CHECK(stm32_adc_vbat_mv(&a, 2048) == 18154, "2048 -> %u mV", stm32_adc_vbat_mv(&a, 2048));
    CHECK(stm32_adc_vbat_mv(&a, 4095) == 36300, "full scale -> %u mV", stm32_adc_vbat_mv(&a, 4095));
    CHECK(stm32_adc_vbat_mv(&a, 0) == 0, "zero");
    stm32_adc_vbat_t b;
    stm32_adc_vbat_init(&b, &ADC, &ADCC, 3, 1000);
    CHECK(((ADC.SMPR2 >> 9) & 7u) == 7u, "channel 3 in SMPR2 bits 11:9");
}

/* the 32-bit scaling against the formula in 64 bits, every raw value, dividers 1:1 .. 1000:1 */
TEST(adc_scaling_exact_in_32_bits)
{
    const uint32_t scales[] = {1000u, 7800u, 11000u, 16000u, 65535u, 123457u, 999999u};
    int bad = 0;
    for (unsigned k = 0; k < sizeof scales / sizeof scales[0]; k++) {
        stm32_adc_vbat_t a;
        stm32_adc_vbat_init(&a, &ADC, &ADCC, 12, scales[k]);
        for (uint32_t raw = 0; raw < 4096u; raw++) {
            uint64_t want = ((uint64_t)raw * 3300u * scales[k] + 4095u * 500u) / (4095u * 1000u);
            if (stm32_adc_vbat_mv(&a, (uint16_t)raw) != (uint32_t)want && bad++ < 3)
                CHECK(0, "scale %u raw %u: %u mV, want %llu", scales[k], raw, stm32_adc_vbat_mv(&a, (uint16_t)raw),
                      (unsigned long long)want);
        }
    }
    CHECK(bad == 0, "%d mismatches", bad);
    stm32_adc_vbat_t big;
    stm32_adc_vbat_init(&big, &ADC, &ADCC, 12, 5000000u);
    CHECK(big.scale_milli < ADC_SCALE_MAX, "an impossible divider is clamped (%u)", big.scale_milli);
}

/* the drivers' set-up division against the C operator: edges and a sweep */
TEST(udiv64_matches_the_operator)
{
    const uint64_t edge[] = {0, 1, 2, 3, 999, 1000, 65535, 65536, 4294967295ull, 4294967296ull,
                             168000000ull << 32, 0x8000000000000000ull, UINT64_MAX};
    int bad = 0;
    for (unsigned i = 0; i < sizeof edge / sizeof edge[0]; i++)
        for (unsigned j = 0; j < sizeof edge / sizeof edge[0]; j++) {
            if (edge[j] == 0) continue;
            if (stm32_udiv64(edge[i], edge[j]) != edge[i] / edge[j]) bad++;
        }
    uint64_t x = 0x9E3779B97F4A7C15ull;
    for (int k = 0; k < 20000; k++) {
        x ^= x << 13; x ^= x >> 7; x ^= x << 17;
        uint64_t n = x, d = (x >> (k % 64)) | 1u;
        if (stm32_udiv64(n, d) != n / d) bad++;
        if (stm32_udiv64(n >> 32, d & 0xFFFFFFFFu) != (n >> 32) / (d & 0xFFFFFFFFu)) bad++;
    }
    CHECK(bad == 0, "%d mismatches", bad);
    CHECK(stm32_udiv64(5, 0) == UINT64_MAX, "division by 0: UINT64_MAX");
}

TEST(adc_poll_never_waits)
{
    memset(&ADC, 0, sizeof ADC);
    stm32_adc_vbat_t a;
    stm32_adc_vbat_init(&a, &ADC, &ADCC, 12, 11000);
    CHECK(stm32_adc_vbat_poll_mv(&a) == 0 && a.conversions == 0, "nothing converted yet: last value (0)");
    ADC.SR = ADC_SR_EOC;
    ADC.DR = 2048;
    CHECK(stm32_adc_vbat_poll_mv(&a) == 18154 && a.conversions == 1, "takes the finished conversion");
    ADC.SR = 0;
    ADC.CR2 = 0;
    CHECK(stm32_adc_vbat_poll_mv(&a) == 18154, "keeps the last value while converting");
    CHECK(ADC.CR2 & ADC_CR2_SWSTART, "and starts the next conversion");
}

/* issue 13 point 7: the first battery reading is "no data" until a conversion
 * has finished (EOC, RM0090 13.13.1), never 0 V */
TEST(adc_first_reading_is_no_data)
{
    memset(&ADC, 0, sizeof ADC);
    stm32_adc_vbat_t a;
    stm32_adc_vbat_init(&a, &ADC, &ADCC, 12, 11000);
    uint32_t mv = 12345;
    CHECK(stm32_adc_vbat_poll(&a, &mv) == -5 && mv == 12345, "no conversion finished: HAL_ERR_NODATA, mv untouched");
    CHECK(stm32_adc_vbat_poll(&a, &mv) == -5, "still none");
    CHECK(ADC.CR2 & ADC_CR2_SWSTART, "a conversion is asked for meanwhile");
    ADC.SR = ADC_SR_EOC;
    ADC.DR = 2048;
    CHECK(stm32_adc_vbat_poll(&a, &mv) == 0 && mv == 18154, "the first finished conversion: %u mV", mv);
    ADC.SR = 0;
    ADC.DR = 0;
    CHECK(stm32_adc_vbat_poll(&a, &mv) == 0 && mv == 18154, "then the last one while converting");
}

/* the register model's converter: one conversion of the channel in SQR3.SQ1
 * (RM0090 13.13.11, bits 4:0) finishes, DR = that pin's sample, EOC set */
static void adc_model_convert(const uint16_t pin_raw[19])
{
    ADC.DR = pin_raw[ADC.SQR3 & 0x1Fu];
    ADC.SR |= ADC_SR_EOC;
}

/* a poll reads DR whenever EOC is set, and reading DR clears EOC (RM0090
 * 13.13.1): a plain struct cannot see the read, so these clear it after */
static int vpoll(stm32_adc_vbat_t *a, uint32_t *mv)
{
    int rc = stm32_adc_vbat_poll(a, mv);
    ADC.SR &= ~ADC_SR_EOC;
    return rc;
}

static int ipoll(stm32_adc_vbat_t *a, float *amps)
{
    int rc = stm32_adc_cur_poll(a, amps);
    ADC.SR &= ~ADC_SR_EOC;
    return rc;
}

/* issue 13: current on a second channel, converted in turn with the voltage */
TEST(adc_current_channel_setup)
{
    memset(&ADC, 0, sizeof ADC);
    memset(&ADCC, 0, sizeof ADCC);
    stm32_adc_vbat_t a;
    stm32_adc_batt_init(&a, &ADC, &ADCC, 12, 11000, 11, 0, 400);
    CHECK(((ADC.SMPR1 >> 6) & 7u) == 7u && ((ADC.SMPR1 >> 3) & 7u) == 7u, "channels 12 and 11: 480 cycles");
    CHECK((ADC.SMPR1 & ~((7u << 6) | (7u << 3))) == 0 && ADC.SMPR2 == 0, "no other channel's sample time");
    CHECK(((ADC.SQR1 >> 20) & 0xFu) == 0, "SQR1.L = 0: one conversion per start");
    CHECK(ADC.SQR3 == 12, "the voltage converts first");
    CHECK((ADC.CR1 & (1u << 8)) == 0, "CR1.SCAN off");
    CHECK(ADC.CR2 == (ADC_CR2_ADON | ADC_CR2_SWSTART), "on and started");
    stm32_adc_vbat_t b;
    memset(&ADC, 0, sizeof ADC);
    stm32_adc_batt_init(&b, &ADC, &ADCC, 12, 11000, 3, 0, 400);
    CHECK(((ADC.SMPR2 >> 9) & 7u) == 7u && ADC.SQR3 == 12, "a current channel below 10 in SMPR2 bits 11:9");
}

TEST(adc_voltage_and_current_from_their_own_channels)
{
    memset(&ADC, 0, sizeof ADC);
    stm32_adc_vbat_t a;
    stm32_adc_batt_init(&a, &ADC, &ADCC, 12, 11000, 11, 0, 400);
    uint16_t pin[19] = {0};
    pin[12] = 2048;  /* 18.154 V behind 11:1 */
    pin[11] = 1638;  /* 1320 mV: 33 A */
    uint32_t mv = 777;
    float amps = 7.0f;
    CHECK(ipoll(&a, &amps) == -5 && amps == 7.0f, "no conversion yet: current no data");
    CHECK(vpoll(&a, &mv) == -5 && mv == 777, "nor voltage");
    CHECK(ADC.SQR3 == 12, "the channel is not changed while its conversion is in flight");
    adc_model_convert(pin);
    CHECK(vpoll(&a, &mv) == 0 && mv == 18154, "voltage from channel 12: %u mV", mv);
    CHECK(ADC.SQR3 == 11 && (ADC.CR2 & ADC_CR2_SWSTART), "then channel 11 started");
    CHECK(ipoll(&a, &amps) == -5, "current still no data while its conversion runs");
    CHECK(ADC.SQR3 == 11, "and its channel left alone");
    adc_model_convert(pin);
    CHECK(ipoll(&a, &amps) == 0 && fabsf(amps - 33.0f) < 1e-4f, "current from channel 11: %g A",
          (double)amps);
    CHECK(ADC.SQR3 == 12, "back to the voltage");
    CHECK(vpoll(&a, &mv) == 0 && mv == 18154, "the voltage kept meanwhile");
    pin[12] = 4095;  /* 36.3 V */
    pin[11] = 0;
    adc_model_convert(pin);
    CHECK(ipoll(&a, &amps) == 0 && fabsf(amps - 33.0f) < 1e-4f, "a voltage sample leaves the current");
    CHECK(vpoll(&a, &mv) == 0 && mv == 36300, "and updates the voltage: %u mV", mv);
    adc_model_convert(pin);
    CHECK(vpoll(&a, &mv) == 0 && mv == 36300, "a current sample leaves the voltage");
    CHECK(ipoll(&a, &amps) == 0 && amps == 0.0f, "and updates the current: %g A", (double)amps);
    CHECK(a.conversions == 2 && a.i_conversions == 2, "two of each");
}

TEST(adc_current_scale_and_offset_by_hand)
{
    memset(&ADC, 0, sizeof ADC);
    stm32_adc_vbat_t a;
    stm32_adc_batt_init(&a, &ADC, &ADCC, 12, 11000, 11, 120, 400);
    CHECK(fabsf(stm32_adc_cur_a(&a, 1638) - 30.0f) < 1e-4f, "(1320 - 120) mV / 40 mV/A = 30 A: %g",
          (double)stm32_adc_cur_a(&a, 1638));
    CHECK(fabsf(stm32_adc_cur_a(&a, 0) + 3.0f) < 1e-4f, "0 mV: -120 / 40 = -3 A (offset below zero current)");
    stm32_adc_vbat_t b;
    stm32_adc_batt_init(&b, &ADC, &ADCC, 12, 11000, 11, 0, 250);  /* 25 mV/A */
    CHECK(fabsf(stm32_adc_cur_a(&b, 1638) - 52.8f) < 1e-3f, "1320 / 25 = 52.8 A: %g", (double)stm32_adc_cur_a(&b, 1638));
    CHECK(fabsf(stm32_adc_cur_a(&b, 4095) - 132.0f) < 1e-3f, "full scale 3300 / 25 = 132 A");
}

TEST(adc_no_current_sensor_is_no_data)
{
    memset(&ADC, 0, sizeof ADC);
    stm32_adc_vbat_t a;
    stm32_adc_vbat_init(&a, &ADC, &ADCC, 12, 11000);
    uint16_t pin[19] = {0};
    pin[12] = 2048;
    float amps = 7.0f;
    uint32_t mv = 0;
    for (int k = 0; k < 3; k++) {
        adc_model_convert(pin);
        CHECK(ipoll(&a, &amps) == -5 && amps == 7.0f, "no sensor: no data, after %d conversions", k + 1);
        CHECK(ADC.SQR3 == 12, "the voltage channel only");
    }
    CHECK(vpoll(&a, &mv) == 0 && mv == 18154 && a.conversions == 3, "every conversion the voltage's");
    stm32_adc_vbat_t b;
    stm32_adc_batt_init(&b, &ADC, &ADCC, 12, 11000, 11, 0, 0);
    CHECK(b.i_channel == ADC_NO_CHANNEL, "a zero scale is no sensor");
    stm32_adc_batt_init(&b, &ADC, &ADCC, 12, 11000, 19, 0, 400);
    CHECK(b.i_channel == ADC_NO_CHANNEL, "channel 19 does not exist");
    CHECK(isnan(stm32_adc_cur_a(&a, 1638)), "no scale: NaN");
}

/* the Omnibus F4's current sensor per Betaflight's OMNIBUSF4 target
 * (CURRENT_METER_ADC_PIN PC1; PC1 is ADC123_IN11 in the STM32F405 datasheet's
 * pin table), default scale 400 x 0.1 mV/A */
TEST(omnibusf4_current_sensor_constants)
{
    CHECK(board_cfg.ibat_wired && board_cfg.ibat_channel == 11, "channel 11");
    CHECK(board_cfg.ibat_pin.port == 2 && board_cfg.ibat_pin.pin == 1, "PC1");
    CHECK(board_cfg.ibat_scale_01mv_per_a == 400u && board_cfg.ibat_offset_mv == 0, "40 mV/A, no offset");
    CHECK(board_cfg.vbat_adc == ADC1_BASE, "on the voltage's ADC");
}

TEST(iwdg_dividers_by_hand)
{
    uint32_t pr, rlr;
    stm32_iwdg_divider(100, &pr, &rlr);
    CHECK(pr == 0 && rlr == 799, "100 ms: PR %u RLR %u", pr, rlr);
    stm32_iwdg_divider(500, &pr, &rlr);   /* 4000 ticks at /4 fit 4096 */
    CHECK(pr == 0 && rlr == 3999, "500 ms: PR %u RLR %u", pr, rlr);
    stm32_iwdg_divider(1000, &pr, &rlr);  /* /8: 4 kHz, 4000 ticks */
    CHECK(pr == 1 && rlr == 3999, "1 s: PR %u RLR %u", pr, rlr);
    stm32_iwdg_divider(32768, &pr, &rlr); /* /256: 125 Hz, 4096 ticks: the longest */
    CHECK(pr == 6 && rlr == 4095, "32.768 s: PR %u RLR %u", pr, rlr);
    stm32_iwdg_divider(100000, &pr, &rlr);
    CHECK(pr == 6 && rlr == 4095, "longer: clamped");
    stm32_iwdg_divider(0, &pr, &rlr);
    CHECK(pr == 0 && rlr <= 7, "0 ms: the shortest");
}

TEST(iwdg_start_is_bounded)
{
    memset(&IW, 0, sizeof IW);
    CHECK(stm32_iwdg_start(&IW, 100) == HAL_OK, "start");
    CHECK(IW.PR == 0 && IW.RLR == 799 && IW.KR == IWDG_KEY_RELOAD, "programmed and reloaded");
    memset(&IW, 0, sizeof IW);
    IW.SR = IWDG_SR_PVU | IWDG_SR_RVU;  /* update never completes */
    CHECK(stm32_iwdg_start(&IW, 100) == HAL_ERR_TIMEOUT, "stuck status: reported, not hung");
    CHECK(IW.KR == IWDG_KEY_RELOAD, "still reloaded");
}

TEST(systick_time_base)
{
    memset(&ST, 0, sizeof ST);
    memset(&SCB, 0, sizeof SCB);
    stm32_timebase_t t;
    stm32_timebase_init(&t, &ST, &SCB, 168000000u);
    CHECK(ST.LOAD == 167999 && ST.CTRL == 7u, "LOAD %u CTRL %u", ST.LOAD, ST.CTRL);
    for (int i = 0; i < 5; i++) stm32_timebase_tick(&t);
    ST.VAL = 167999 - 168 * 250;  /* 250 us into the 6th ms */
    CHECK(stm32_timebase_us(&t) == 5250, "5250 us: %u", stm32_timebase_us(&t));
    CHECK(stm32_timebase_cycles(&t) == 5u * 168000u + 42000u, "cycles %u", stm32_timebase_cycles(&t));
    /* the counter wrapped but the interrupt has not run yet */
    SCB.ICSR = SCB_ICSR_PENDSTSET;
    ST.VAL = 167999 - 168 * 3;
    CHECK(stm32_timebase_us(&t) == 6003, "pending tick counted: %u", stm32_timebase_us(&t));
    SCB.ICSR = 0;
    t.ms = 4294967u;  /* ms * 1000 wraps 2^32: time stays continuous modulo 2^32 */
    ST.VAL = 167999;
    uint32_t a = stm32_timebase_us(&t);
    stm32_timebase_tick(&t);
    uint32_t b = stm32_timebase_us(&t);
    CHECK(b - a == 1000u, "1000 us across the wrap (%u)", b - a);
    stm32_timebase_t q;
    stm32_timebase_init(&q, &ST, &SCB, 16000000u);
    CHECK(ST.LOAD == 15999 && q.cycles_per_us == 16, "HSI fallback: 16 MHz");
}

static spi_regs_t SPI;
static gpio_regs_t GA;

TEST(spi_speed_setup_and_loopback)
{
    CHECK(stm32_spi_br_for(84000000u, 1000000u) == 6, "1 MHz at 84 MHz: BR %u", stm32_spi_br_for(84000000u, 1000000u));
    CHECK(stm32_spi_br_for(84000000u, 20000000u) == 2, "20 MHz at 84 MHz: BR %u", stm32_spi_br_for(84000000u, 20000000u));
    CHECK(stm32_spi_br_for(84000000u, 100u) == 7, "slowest");
    memset(&SPI, 0, sizeof SPI);
    stm32_spi_t s;
    stm32_spi_init(&s, &SPI, 6);
    CHECK(SPI.CR1 == (SPI_CR1_MSTR | SPI_CR1_CPOL | SPI_CR1_CPHA | SPI_CR1_SSM | SPI_CR1_SSI | (6u << 3) | SPI_CR1_SPE),
          "CR1 0x%X: master, mode 3, software NSS, BR 6, on", SPI.CR1);
    SPI.SR = SPI_SR_TXE | SPI_SR_RXNE;  /* loopback fake: ready, DR reads back */
    uint8_t tx[3] = {0xA5, 0x5A, 0x3C}, rx[3] = {0};
    CHECK(stm32_spi_xfer(&s, tx, rx, 3) == HAL_OK && memcmp(tx, rx, 3) == 0, "loopback");
    SPI.SR = 0;  /* TXE never comes */
    CHECK(stm32_spi_xfer(&s, tx, rx, 1) == HAL_ERR_TIMEOUT, "bounded wait");
    SPI.SR = SPI_SR_TXE | SPI_SR_RXNE | SPI_SR_BSY;  /* never idles */
    CHECK(stm32_spi_xfer(&s, tx, rx, 1) == HAL_ERR_TIMEOUT, "busy forever: bounded");
    memset(&GA, 0xFF, sizeof GA);
    GA.BSRR = 0;
    stm32_spi_dev_t d = {&s, &GA, 4, 6, 2};
    SPI.SR = SPI_SR_TXE | SPI_SR_RXNE;
    CHECK(stm32_spi_dev_transfer(&d, tx, rx, 1) == HAL_OK && GA.BSRR == (1u << 4), "CS released high at the end");
    stm32_spi_dev_set_fast(&d, true);
    CHECK(((SPI.CR1 >> 3) & 7u) == 2u && (SPI.CR1 & SPI_CR1_SPE), "fast: BR 2, re-enabled");
}

TEST(gpio_modes_and_alternate_functions)
{
    memset(&GA, 0, sizeof GA);
    stm32_gpio_config(&GA, 10, GPIO_MODE_AF, 7);   /* e.g. USART1_RX on PA10, AF7 */
    CHECK(((GA.MODER >> 20) & 3u) == 2u && ((GA.AFR[1] >> 8) & 0xFu) == 7u, "PA10 AF7 in AFRH");
    CHECK(((GA.OSPEEDR >> 20) & 3u) == 3u, "very high speed");
    stm32_gpio_config(&GA, 4, GPIO_MODE_OUT, 0);
    CHECK(((GA.MODER >> 8) & 3u) == 1u && ((GA.MODER >> 20) & 3u) == 2u, "PA4 out, PA10 untouched");
    stm32_gpio_config(&GA, 2, GPIO_MODE_ANALOG, 0);
    CHECK(((GA.MODER >> 4) & 3u) == 3u, "analog");
    stm32_gpio_write(&GA, 4, false);
    CHECK(GA.BSRR == (1u << 20), "reset through BSRR high half");
    stm32_gpio_write(&GA, 4, true);
    CHECK(GA.BSRR == (1u << 4), "set through BSRR low half");
    uint32_t before = GA.MODER;
    stm32_gpio_config(&GA, 16, GPIO_MODE_OUT, 0);
    CHECK(GA.MODER == before, "pin 16 refused");
}

int main(void)
{
    RUN(adc_setup_and_scaling);
    RUN(adc_scaling_exact_in_32_bits);
    RUN(udiv64_matches_the_operator);
    RUN(adc_poll_never_waits);
    RUN(adc_first_reading_is_no_data);
    RUN(adc_current_channel_setup);
    RUN(adc_voltage_and_current_from_their_own_channels);
    RUN(adc_current_scale_and_offset_by_hand);
    RUN(adc_no_current_sensor_is_no_data);
    RUN(omnibusf4_current_sensor_constants);
    RUN(iwdg_dividers_by_hand);
    RUN(iwdg_start_is_bounded);
    RUN(systick_time_base);
    RUN(spi_speed_setup_and_loopback);
    RUN(gpio_modes_and_alternate_functions);
    TEST_MAIN_END();
}
