/* mixer/esc_protocol.c - the ESC protocol table and duty -> pulse for the
 * analog protocols (formats and rules in esc_protocol.h). */
#include "mixer/esc_protocol.h"

/* Indexed by af_esc_protocol_t (designated initialisers keep the order honest). */
static const esc_protocol_info_t esc_protocols[AF_ESC_PROTOCOL_COUNT] = {
    [AF_ESC_PWM]        = {0, 1000.0f, 2000.0f, 490.0f, 0},
    [AF_ESC_ONESHOT125] = {0, 125.0f, 250.0f, 1.0e6f, 0},
    [AF_ESC_ONESHOT42]  = {0, 125.0f / 3.0f, 250.0f / 3.0f, 1.0e6f, 0},
    [AF_ESC_MULTISHOT]  = {0, 5.0f, 25.0f, 1.0e6f, 0},
    [AF_ESC_DSHOT150]   = {1, 0.0f, 0.0f, 0.0f, 150000u},
    [AF_ESC_DSHOT300]   = {1, 0.0f, 0.0f, 0.0f, 300000u},
    [AF_ESC_DSHOT600]   = {1, 0.0f, 0.0f, 0.0f, 600000u},
};

const esc_protocol_info_t *esc_protocol_info(af_esc_protocol_t p)
{
    if ((unsigned)p >= (unsigned)AF_ESC_PROTOCOL_COUNT) return 0;
    return &esc_protocols[p];
}

float esc_duty_clamp(float duty)
{
    if (!(duty > 0.0f)) return 0.0f; /* also NaN: stop is the safe reading */
    if (duty > 1.0f) return 1.0f;
    return duty;
}

int esc_pulse_init(esc_pulse_t *ep, af_esc_protocol_t p, float pulse_min_us, float pulse_max_us,
                   float rate_hz, uint32_t timer_clock_hz)
{
    const esc_protocol_info_t *info = esc_protocol_info(p);
    if (!info || info->is_dshot) return ESC_ERR_PROTOCOL;

    float lo = info->pulse_min_us, hi = info->pulse_max_us;
    if (p == AF_ESC_PWM && !(pulse_min_us == 0.0f && pulse_max_us == 0.0f)) {
        /* written so that NaN fails too */
        if (!(pulse_min_us > 0.0f && pulse_max_us > pulse_min_us && pulse_max_us < 1.0e6f))
            return ESC_ERR_PULSE_RANGE;
        lo = pulse_min_us;
        hi = pulse_max_us;
    }

    if (!(rate_hz >= ESC_RATE_MIN_HZ && rate_hz <= info->rate_max_hz)) return ESC_ERR_RATE;
    if (!(1.0e6f / rate_hz >= ESC_GAP_FACTOR * hi)) return ESC_ERR_RATE;

    if (timer_clock_hz == 0) return ESC_ERR_CLOCK;
    float ticks_per_us = (float)timer_clock_hz / 1.0e6f; /* exact for whole-MHz clocks */
    float period_ticks = (float)timer_clock_hz / rate_hz;
    float ticks_span = (hi - lo) * ticks_per_us;
    if (!(ticks_span >= ESC_MIN_TICKS_SPAN)) return ESC_ERR_CLOCK;
    if (!(period_ticks + 0.5f <= (float)ESC_MAX_PERIOD_TICKS)) return ESC_ERR_CLOCK;

    ep->protocol = p;
    ep->pulse_min_us = lo;
    ep->pulse_span_us = hi - lo;
    ep->ticks_min = lo * ticks_per_us;
    ep->ticks_span = ticks_span;
    ep->period_ticks = (uint32_t)(period_ticks + 0.5f);
    ep->rate_hz = rate_hz;
    return ESC_OK;
}

float esc_pulse_us(const esc_pulse_t *ep, float duty)
{
    return ep->pulse_min_us + esc_duty_clamp(duty) * ep->pulse_span_us;
}

uint32_t esc_pulse_ticks(const esc_pulse_t *ep, float duty)
{
    /* < 2^24 by the init checks, so the float sum is exact to the tick */
    return (uint32_t)(ep->ticks_min + esc_duty_clamp(duty) * ep->ticks_span + 0.5f);
}
