/* mixer/esc_protocol.h - the ESC output protocols: a run-time table keyed by
 * af_esc_protocol_t (the airframe file chooses), and duty -> pulse for the
 * analog-style ones (PWM, OneShot125, OneShot42, Multishot).
 *
 * Analog protocols carry the throttle in the width of one high pulse per frame:
 *
 *     pulse_us = pulse_min_us + duty * (pulse_max_us - pulse_min_us)
 *
 *     protocol     duty 0     duty 1     frame rate
 *     PWM          1000 us    2000 us    50..490 Hz  (range configurable)
 *     OneShot125    125 us     250 us    50 Hz .. period >= 1.02 * 250 us
 *     OneShot42   41.67 us   83.33 us    (125/3, 250/3: OneShot125 / 3)
 *     Multishot       5 us      25 us
 *
 * Frame-rate rule for all of them: rate >= 50 Hz, and the frame period must
 * be at least 1.02 times the longest pulse so the ESC sees a low gap before
 * the next rising edge (for 2000 us PWM that is exactly the usual 490 Hz
 * limit); PWM is also capped at 490 Hz, the classic servo-ESC input limit.
 *
 * Duty is clamped before use: NaN and duty <= 0 give 0 (motor stop: the
 * minimum pulse), duty > 1 gives 1. The DShot protocols are digital; their
 * frames and timing are in mixer/dshot.h (this table only gives their bit
 * rate). */
#ifndef MIXER_ESC_PROTOCOL_H
#define MIXER_ESC_PROTOCOL_H

#include <stdint.h>
#include "model/airframe.h"

typedef enum {
    ESC_OK = 0,
    ESC_ERR_PROTOCOL = -1,    /* unknown enum value, or a DShot protocol where a pulse one is needed */
    ESC_ERR_PULSE_RANGE = -2, /* PWM range not 0 < min < max (or NaN) */
    ESC_ERR_RATE = -3,        /* frame rate outside the protocol's bounds for this pulse range */
    ESC_ERR_CLOCK = -4        /* timer clock too slow (< 1000 ticks over the duty range) or too fast (> 2^24 ticks per frame) */
} esc_err_t;

#define ESC_RATE_MIN_HZ 50.0f
#define ESC_GAP_FACTOR 1.02f           /* frame period >= this * longest pulse */
#define ESC_MIN_TICKS_SPAN 1000.0f     /* duty resolution 1e-3 (DESIGN.md section 8) */
#define ESC_MAX_PERIOD_TICKS 16777216u /* 2^24: ticks stay exact in float */

typedef struct {
    uint8_t is_dshot;          /* 0 analog pulse, 1 DShot (mixer/dshot.h) */
    float pulse_min_us;        /* analog: pulse at duty 0 (PWM: the default) */
    float pulse_max_us;        /* analog: pulse at duty 1 */
    float rate_max_hz;         /* analog: upper frame-rate cap (the gap rule may be tighter) */
    uint32_t bit_rate_hz;      /* DShot: command bits per second; 0 for analog */
} esc_protocol_info_t;

/* The table row of protocol p, or NULL for a value outside the enum. */
const esc_protocol_info_t *esc_protocol_info(af_esc_protocol_t p);

/* An analog output configured once (esc_pulse_init), then used every loop. */
typedef struct {
    af_esc_protocol_t protocol;
    float pulse_min_us;        /* pulse at duty 0 */
    float pulse_span_us;       /* pulse_max_us - pulse_min_us */
    float ticks_min;           /* pulse_min_us in timer ticks */
    float ticks_span;          /* pulse_span_us in timer ticks */
    uint32_t period_ticks;     /* timer ticks per frame (the HAL's ARR + 1) */
    float rate_hz;             /* frame rate */
} esc_pulse_t;

/* Configure an analog output. pulse_min_us/pulse_max_us apply to AF_ESC_PWM
 * only (0, 0 selects 1000-2000 us; the airframe's pwm_min_us/pwm_max_us go
 * here); the other protocols have fixed ranges and ignore them.
 * timer_clock_hz is the counter clock after the prescaler. Returns ESC_OK or
 * an esc_err_t, leaving *ep untouched on error. */
int esc_pulse_init(esc_pulse_t *ep, af_esc_protocol_t p, float pulse_min_us, float pulse_max_us,
                   float rate_hz, uint32_t timer_clock_hz);

/* Duty clamped to [0, 1]; NaN -> 0 (motor stop). */
float esc_duty_clamp(float duty);

/* Pulse width for a duty (clamped), in microseconds. */
float esc_pulse_us(const esc_pulse_t *ep, float duty);

/* The same pulse in timer ticks (compare value), rounded to nearest. */
uint32_t esc_pulse_ticks(const esc_pulse_t *ep, float duty);

#endif
