/* tests/test_esc_protocol.c - the protocol table and duty -> pulse of the
 * analog ESC protocols (mixer/esc_protocol.h), against the published pulse
 * ranges: PWM 1000-2000 us, OneShot125 125-250 us, OneShot42 125/3-250/3 us,
 * Multishot 5-25 us, and ticks = pulse_us * timer MHz worked by hand. */
#include <math.h>
#include <stdint.h>
#include <string.h>
#include "mixer/esc_protocol.h"
#include "tests/harness.h"

#define CLK_84MHZ 84000000u

TEST(table_covers_every_protocol)
{
    for (int p = 0; p < AF_ESC_PROTOCOL_COUNT; p++)
        CHECK(esc_protocol_info((af_esc_protocol_t)p) != NULL, "protocol %d", p);
    CHECK(esc_protocol_info(AF_ESC_PROTOCOL_COUNT) == NULL);
    CHECK(esc_protocol_info((af_esc_protocol_t)-1) == NULL);
    CHECK(!esc_protocol_info(AF_ESC_PWM)->is_dshot);
    CHECK(!esc_protocol_info(AF_ESC_MULTISHOT)->is_dshot);
    CHECK(esc_protocol_info(AF_ESC_DSHOT150)->is_dshot);
    CHECK(esc_protocol_info(AF_ESC_DSHOT150)->bit_rate_hz == 150000u);
    CHECK(esc_protocol_info(AF_ESC_DSHOT300)->bit_rate_hz == 300000u);
    CHECK(esc_protocol_info(AF_ESC_DSHOT600)->bit_rate_hz == 600000u);
}

/* Pulses at duty 0, 0.5, 1 and their ticks at 84 MHz (84 ticks per us):
 *   PWM        1000 / 1500 / 2000 us  -> 84000 / 126000 / 168000
 *   OneShot125  125 / 187.5 / 250 us  -> 10500 /  15750 /  21000
 *   OneShot42  41.667 / 62.5 / 83.333 -> 3500 /    5250 /   7000
 *   Multishot     5 / 15 / 25 us      ->  420 /    1260 /   2100 */
TEST(pulse_widths_at_0_half_1)
{
    static const struct {
        af_esc_protocol_t p;
        float rate_hz;
        double us[3];
        uint32_t ticks[3];
    } v[] = {
        {AF_ESC_PWM, 400.0f, {1000.0, 1500.0, 2000.0}, {84000, 126000, 168000}},
        {AF_ESC_ONESHOT125, 2000.0f, {125.0, 187.5, 250.0}, {10500, 15750, 21000}},
        {AF_ESC_ONESHOT42, 8000.0f, {125.0 / 3.0, 62.5, 250.0 / 3.0}, {3500, 5250, 7000}},
        {AF_ESC_MULTISHOT, 20000.0f, {5.0, 15.0, 25.0}, {420, 1260, 2100}},
    };
    static const float duty[3] = {0.0f, 0.5f, 1.0f};
    for (unsigned i = 0; i < sizeof v / sizeof v[0]; i++) {
        esc_pulse_t ep;
        CHECK(esc_pulse_init(&ep, v[i].p, 0.0f, 0.0f, v[i].rate_hz, CLK_84MHZ) == ESC_OK, "p %d", v[i].p);
        for (int k = 0; k < 3; k++) {
            CHECK_NEAR(esc_pulse_us(&ep, duty[k]), v[i].us[k], 1e-4 * v[i].us[k]);
            CHECK(esc_pulse_ticks(&ep, duty[k]) == v[i].ticks[k], "p %d duty %g: %u ticks, want %u",
                  v[i].p, duty[k], (unsigned)esc_pulse_ticks(&ep, duty[k]), (unsigned)v[i].ticks[k]);
        }
        /* frame period in ticks: 84e6 / rate */
        CHECK(ep.period_ticks == (uint32_t)(84000000.0 / v[i].rate_hz + 0.5), "period %u", (unsigned)ep.period_ticks);
    }
}

TEST(pwm_custom_range)
{
    esc_pulse_t ep;
    /* 800 us over 1 MHz is 800 ticks, coarser than 1e-3 of the range: refused */
    CHECK(esc_pulse_init(&ep, AF_ESC_PWM, 1100.0f, 1900.0f, 400.0f, 1000000u) == ESC_ERR_CLOCK);
    CHECK(esc_pulse_init(&ep, AF_ESC_PWM, 1100.0f, 1900.0f, 400.0f, 2000000u) == ESC_OK);
    CHECK_NEAR(esc_pulse_us(&ep, 0.0f), 1100.0, 1e-3);
    CHECK_NEAR(esc_pulse_us(&ep, 0.25f), 1300.0, 1e-3);
    CHECK_NEAR(esc_pulse_us(&ep, 0.5f), 1500.0, 1e-3);
    CHECK_NEAR(esc_pulse_us(&ep, 1.0f), 1900.0, 1e-3);
    CHECK(esc_pulse_ticks(&ep, 0.25f) == 2600u);   /* 2 MHz: two ticks per us */
    CHECK(ep.period_ticks == 5000u);               /* 2e6 / 400 */
    /* the range is PWM's only: OneShot125 keeps 125-250 us */
    CHECK(esc_pulse_init(&ep, AF_ESC_ONESHOT125, 1100.0f, 1900.0f, 1000.0f, CLK_84MHZ) == ESC_OK);
    CHECK_NEAR(esc_pulse_us(&ep, 1.0f), 250.0, 1e-3);
}

TEST(clamping_nan_and_out_of_range)
{
    CHECK(esc_duty_clamp(NAN) == 0.0f);
    CHECK(esc_duty_clamp(-NAN) == 0.0f);
    CHECK(esc_duty_clamp(-0.5f) == 0.0f);
    CHECK(esc_duty_clamp(-INFINITY) == 0.0f);
    CHECK(esc_duty_clamp(1.5f) == 1.0f);
    CHECK(esc_duty_clamp(INFINITY) == 1.0f);
    CHECK(esc_duty_clamp(0.3f) == 0.3f);
    for (int p = AF_ESC_PWM; p <= AF_ESC_MULTISHOT; p++) {
        esc_pulse_t ep;
        CHECK(esc_pulse_init(&ep, (af_esc_protocol_t)p, 0.0f, 0.0f, 50.0f, CLK_84MHZ) == ESC_OK);
        const esc_protocol_info_t *in = esc_protocol_info((af_esc_protocol_t)p);
        CHECK(esc_pulse_us(&ep, NAN) == in->pulse_min_us, "p %d NaN", p);
        CHECK(esc_pulse_us(&ep, -3.0f) == in->pulse_min_us, "p %d", p);
        CHECK_NEAR(esc_pulse_us(&ep, 7.0f), in->pulse_max_us, 1e-4);
        CHECK(esc_pulse_ticks(&ep, NAN) == esc_pulse_ticks(&ep, 0.0f));
        CHECK(esc_pulse_ticks(&ep, INFINITY) == esc_pulse_ticks(&ep, 1.0f));
    }
}

TEST(rate_bounds)
{
    esc_pulse_t ep;
    /* PWM: 50..490 Hz */
    CHECK(esc_pulse_init(&ep, AF_ESC_PWM, 0.0f, 0.0f, 50.0f, CLK_84MHZ) == ESC_OK);
    CHECK(esc_pulse_init(&ep, AF_ESC_PWM, 0.0f, 0.0f, 490.0f, CLK_84MHZ) == ESC_OK);
    CHECK(esc_pulse_init(&ep, AF_ESC_PWM, 0.0f, 0.0f, 49.0f, CLK_84MHZ) == ESC_ERR_RATE);
    CHECK(esc_pulse_init(&ep, AF_ESC_PWM, 0.0f, 0.0f, 491.0f, CLK_84MHZ) == ESC_ERR_RATE);
    CHECK(esc_pulse_init(&ep, AF_ESC_PWM, 0.0f, 0.0f, NAN, CLK_84MHZ) == ESC_ERR_RATE);
    /* a 2100 us pulse does not fit 490 Hz (2040.8 us < 1.02 * 2100) */
    CHECK(esc_pulse_init(&ep, AF_ESC_PWM, 1000.0f, 2100.0f, 490.0f, CLK_84MHZ) == ESC_ERR_RATE);
    CHECK(esc_pulse_init(&ep, AF_ESC_PWM, 1000.0f, 2100.0f, 400.0f, CLK_84MHZ) == ESC_OK);
    /* OneShot125: 4000 Hz = 250 us period < 255; 3900 Hz = 256.4 us fits */
    CHECK(esc_pulse_init(&ep, AF_ESC_ONESHOT125, 0.0f, 0.0f, 4000.0f, CLK_84MHZ) == ESC_ERR_RATE);
    CHECK(esc_pulse_init(&ep, AF_ESC_ONESHOT125, 0.0f, 0.0f, 3900.0f, CLK_84MHZ) == ESC_OK);
    /* OneShot42: 12 kHz = 83.3 us < 85; 11 kHz = 90.9 us fits */
    CHECK(esc_pulse_init(&ep, AF_ESC_ONESHOT42, 0.0f, 0.0f, 12000.0f, CLK_84MHZ) == ESC_ERR_RATE);
    CHECK(esc_pulse_init(&ep, AF_ESC_ONESHOT42, 0.0f, 0.0f, 11000.0f, CLK_84MHZ) == ESC_OK);
    /* Multishot: 32 kHz = 31.25 us fits 25.5; 40 kHz = 25 us does not */
    CHECK(esc_pulse_init(&ep, AF_ESC_MULTISHOT, 0.0f, 0.0f, 32000.0f, CLK_84MHZ) == ESC_OK);
    CHECK(esc_pulse_init(&ep, AF_ESC_MULTISHOT, 0.0f, 0.0f, 40000.0f, CLK_84MHZ) == ESC_ERR_RATE);
}

TEST(config_errors_leave_output_untouched)
{
    esc_pulse_t ep, before;
    memset(&ep, 0xA5, sizeof ep);
    before = ep;
    CHECK(esc_pulse_init(&ep, AF_ESC_DSHOT600, 0.0f, 0.0f, 400.0f, CLK_84MHZ) == ESC_ERR_PROTOCOL);
    CHECK(esc_pulse_init(&ep, AF_ESC_PROTOCOL_COUNT, 0.0f, 0.0f, 400.0f, CLK_84MHZ) == ESC_ERR_PROTOCOL);
    CHECK(esc_pulse_init(&ep, AF_ESC_PWM, 2000.0f, 1000.0f, 400.0f, CLK_84MHZ) == ESC_ERR_PULSE_RANGE);
    CHECK(esc_pulse_init(&ep, AF_ESC_PWM, 0.0f, 2000.0f, 400.0f, CLK_84MHZ) == ESC_ERR_PULSE_RANGE);
    CHECK(esc_pulse_init(&ep, AF_ESC_PWM, NAN, 2000.0f, 400.0f, CLK_84MHZ) == ESC_ERR_PULSE_RANGE);
    CHECK(esc_pulse_init(&ep, AF_ESC_PWM, 1000.0f, NAN, 400.0f, CLK_84MHZ) == ESC_ERR_PULSE_RANGE);
    CHECK(esc_pulse_init(&ep, AF_ESC_PWM, 0.0f, 0.0f, 400.0f, 0u) == ESC_ERR_CLOCK);
    /* Multishot at 1 MHz: 20 ticks over the range, coarser than 1e-3 */
    CHECK(esc_pulse_init(&ep, AF_ESC_MULTISHOT, 0.0f, 0.0f, 1000.0f, 1000000u) == ESC_ERR_CLOCK);
    /* PWM at 1 MHz: exactly 1000 ticks, accepted; at 999 kHz refused */
    esc_pulse_t ok;
    CHECK(esc_pulse_init(&ok, AF_ESC_PWM, 0.0f, 0.0f, 400.0f, 1000000u) == ESC_OK);
    CHECK(esc_pulse_init(&ep, AF_ESC_PWM, 0.0f, 0.0f, 400.0f, 999000u) == ESC_ERR_CLOCK);
    /* 1 GHz at 50 Hz: 2e7 ticks per frame > 2^24 */
    CHECK(esc_pulse_init(&ep, AF_ESC_PWM, 0.0f, 0.0f, 50.0f, 1000000000u) == ESC_ERR_CLOCK);
    CHECK(memcmp(&ep, &before, sizeof ep) == 0, "a refused init wrote the struct");
}

/* 1000 duty steps at 1 MHz PWM: ticks never go down, each step moves <= 1 tick,
 * and they span exactly 1000..2000. */
TEST(ticks_monotone_and_resolving)
{
    esc_pulse_t ep;
    CHECK(esc_pulse_init(&ep, AF_ESC_PWM, 0.0f, 0.0f, 490.0f, 1000000u) == ESC_OK);
    uint32_t prev = esc_pulse_ticks(&ep, 0.0f);
    CHECK(prev == 1000u);
    int distinct = 1;
    for (int i = 1; i <= 1000; i++) {
        uint32_t t = esc_pulse_ticks(&ep, (float)i / 1000.0f);
        CHECK(t >= prev && t - prev <= 1u, "step %d: %u after %u", i, (unsigned)t, (unsigned)prev);
        distinct += t != prev;
        prev = t;
    }
    CHECK(prev == 2000u);
    CHECK(distinct == 1001, "%d distinct", distinct);
}

int main(void)
{
    RUN(table_covers_every_protocol);
    RUN(pulse_widths_at_0_half_1);
    RUN(pwm_custom_range);
    RUN(clamping_nan_and_out_of_range);
    RUN(rate_bounds);
    RUN(config_errors_leave_output_untouched);
    RUN(ticks_monotone_and_resolving);
    TEST_MAIN_END();
}
