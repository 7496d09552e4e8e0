/* mixer/dshot.h - DShot150/300/600 command frames: throttle and special
 * commands -> 16-bit frame -> per-bit timer compare values for DMA.
 *
 * Frame (16 bits, sent MSB first):
 *
 *     bit  15 14 13 12 11 10  9  8  7  6  5 | 4 | 3  2  1  0
 *          v10 ..........................v0 | t | c3 c2 c1 c0
 *
 *   v   11-bit value: 0 = motor stop (disarmed), 1..47 special commands,
 *       48..2047 throttle (48 = zero throttle, 2047 = full; 2000 steps)
 *   t   telemetry request: the ESC answers (bidirectional DShot: on the same
 *       wire, mixer/dshot_reply.h; plain DShot: on its serial telemetry wire)
 *   c   checksum over the 12 bits d = v << 1 | t, the XOR of its nibbles:
 *           c = (d ^ (d >> 4) ^ (d >> 8)) & 0xF
 *       bidirectional DShot sends the inverted checksum, ~c & 0xF; that is
 *       how the ESC knows to answer on the signal wire.
 *
 * Duty -> value (armed): value = 48 + round(duty * 1999), duty clamped to
 * [0, 1], so duty 0 -> 48 (zero throttle) and duty 1 -> 2047. Disarmed, and
 * for a NaN duty, the value is 0: the stop command (NaN means the upstream
 * computation failed; stopping is the safe reading).
 *
 * Special commands are obeyed only while the motor is stopped. Each is sent
 * with the telemetry bit set, some repeatedly: dshot_cmd_rule() gives the
 * count and the wait after (BLHeli_32 "Dshotprog spec" asks for 6 frames for
 * direction, 3D, save; we send 10 like Betaflight, spaced >= 1 ms).
 *
 * Waveform: every bit takes one bit period T; the line goes active at the
 * start of the bit and returns after T0H = 0.375 T for a 0 or T1H = 0.75 T
 * for a 1:
 *
 *     protocol   bit rate    T        T0H      T1H      frame (16 T)
 *     DShot150   150 kbit/s  6.667us  2.500us  5.000us  106.7 us
 *     DShot300   300 kbit/s  3.333us  1.250us  2.500us   53.3 us
 *     DShot600   600 kbit/s  1.667us  0.625us  1.250us   26.7 us
 *
 * Plain DShot idles low and pulses high. Bidirectional ("inverted") DShot
 * idles high and pulses low: the HAL sets the channel's output polarity
 * active-low and uses the same compare values. The HAL runs the timer at
 * period bit_ticks and DMAs one compare value per bit from the buffer that
 * dshot_dma_fill() writes: 16 bit slots, then DSHOT_DMA_TRAILING zero slots
 * that hold the line idle while the DMA stops (and, bidirectional, until the
 * pin turns to input for the ESC's answer, which comes ~30 us later at 5/4 of
 * the bit rate: reply_bit_ticks). */
#ifndef MIXER_DSHOT_H
#define MIXER_DSHOT_H

#include <stdint.h>
#include "model/airframe.h"

#define DSHOT_FRAME_BITS 16
#define DSHOT_DMA_TRAILING 2
#define DSHOT_DMA_LEN (DSHOT_FRAME_BITS + DSHOT_DMA_TRAILING)
#define DSHOT_VALUE_STOP 0u
#define DSHOT_CMD_MAX 47u
#define DSHOT_THROTTLE_MIN 48u
#define DSHOT_THROTTLE_MAX 2047u
#define DSHOT_MIN_BIT_TICKS 20u   /* at least 20 ticks per bit: edges within 2.5 % of T */

typedef enum {
    DSHOT_OK = 0,
    DSHOT_ERR_PROTOCOL = -1,   /* not a DShot protocol */
    DSHOT_ERR_CLOCK = -2,      /* bit period outside DSHOT_MIN_BIT_TICKS..65535 timer ticks */
    DSHOT_ERR_CHECKSUM = -3    /* dshot_frame_parse: checksum does not match */
} dshot_err_t;

/* Special commands (value field 1..47, BLHeli_32 / Bluejay / AM32 numbering). */
typedef enum {
    DSHOT_CMD_MOTOR_STOP = 0,
    DSHOT_CMD_BEEP1 = 1,                        /* beacons 1..5: wait >= 100 ms after */
    DSHOT_CMD_BEEP2 = 2,
    DSHOT_CMD_BEEP3 = 3,
    DSHOT_CMD_BEEP4 = 4,
    DSHOT_CMD_BEEP5 = 5,
    DSHOT_CMD_ESC_INFO = 6,                     /* ESC answers on its telemetry wire; wait >= 12 ms */
    DSHOT_CMD_SPIN_DIRECTION_1 = 7,             /* x10 */
    DSHOT_CMD_SPIN_DIRECTION_2 = 8,             /* x10 */
    DSHOT_CMD_3D_MODE_OFF = 9,                  /* x10 */
    DSHOT_CMD_3D_MODE_ON = 10,                  /* x10 */
    DSHOT_CMD_SETTINGS_REQUEST = 11,
    DSHOT_CMD_SAVE_SETTINGS = 12,               /* x10, wait >= 35 ms after */
    DSHOT_CMD_EXTENDED_TELEMETRY_ENABLE = 13,   /* x10 (EDT spec: >= 6), mixer/dshot_reply.h */
    DSHOT_CMD_EXTENDED_TELEMETRY_DISABLE = 14,  /* x10 */
    DSHOT_CMD_SPIN_DIRECTION_NORMAL = 20,       /* x10 */
    DSHOT_CMD_SPIN_DIRECTION_REVERSED = 21,     /* x10 */
    DSHOT_CMD_LED0_ON = 22,
    DSHOT_CMD_LED1_ON = 23,
    DSHOT_CMD_LED2_ON = 24,
    DSHOT_CMD_LED3_ON = 25,
    DSHOT_CMD_LED0_OFF = 26,
    DSHOT_CMD_LED1_OFF = 27,
    DSHOT_CMD_LED2_OFF = 28,
    DSHOT_CMD_LED3_OFF = 29
} dshot_cmd_t;

/* How a command must be sent. */
typedef struct {
    uint8_t repeat;            /* frames in a row (>= 1) */
    uint8_t telemetry;         /* telemetry bit to set on each (always 1) */
    uint16_t gap_us;           /* at least this between repeats */
    uint32_t wait_after_us;    /* before the next command */
} dshot_cmd_rule_t;

/* Per-bit timing in timer ticks, for a timer counting at timer_clock_hz. */
typedef struct {
    uint16_t bit_ticks;        /* one bit period T (the HAL's ARR + 1) */
    uint16_t t0h_ticks;        /* compare value of a 0 bit, round(0.375 T) */
    uint16_t t1h_ticks;        /* compare value of a 1 bit, round(0.75 T) */
    uint16_t reply_bit_ticks;  /* bidirectional reply bit, round(0.8 T) */
} dshot_timing_t;

/* The 4-bit checksum of the 12 bits d = value << 1 | telemetry; inverted for bidirectional. */
uint16_t dshot_checksum(uint16_t d12, int bidir);

/* The 16-bit frame. A value above 2047 is a bug upstream: it is sent as 0
 * (stop) rather than masked into some other throttle. */
uint16_t dshot_frame(uint16_t value, int telemetry, int bidir);

/* Frame of a special command, telemetry bit set as the ESCs require. */
uint16_t dshot_command_frame(dshot_cmd_t cmd, int bidir);

/* Repeat count and waits for a command (values outside 1..47: repeat 1). */
dshot_cmd_rule_t dshot_cmd_rule(dshot_cmd_t cmd);

/* Throttle value of a duty (rules above): 0 disarmed or NaN, else 48..2047.
 * Inline: the mixer runs it for every rotor every period. */
static inline uint16_t dshot_throttle_of_duty(float duty01) /* duty01 in [0, 1], not NaN */
{
    return (uint16_t)(DSHOT_THROTTLE_MIN + (uint16_t)(duty01 * 1999.0f + 0.5f));
}
static inline uint16_t dshot_value_of_duty(float duty, int armed)
{
    if (!armed || duty != duty) return DSHOT_VALUE_STOP;
    return dshot_throttle_of_duty(duty > 0.0f ? (duty < 1.0f ? duty : 1.0f) : 0.0f);
}

/* Inverse for the simulated ESC: duty of a throttle value, 0 for 0..48. */
float dshot_duty_of_value(uint16_t value);

/* Check a received frame (simulated ESC); on success *value and *telemetry
 * are set and DSHOT_OK returned, else DSHOT_ERR_CHECKSUM and nothing set. */
int dshot_frame_parse(uint16_t frame, int bidir, uint16_t *value, int *telemetry);

/* Bit timing of protocol p at timer_clock_hz (after the prescaler). Returns
 * DSHOT_OK, or an error with *t untouched. */
int dshot_timing_init(dshot_timing_t *t, af_esc_protocol_t p, uint32_t timer_clock_hz);

/* Write the DMA compare values of a frame: DSHOT_DMA_LEN entries at
 * buf[0], buf[stride], ... (stride 1 for one channel; the number of channels
 * for an interleaved burst over several channels of one timer). */
void dshot_dma_fill(const dshot_timing_t *t, uint16_t frame, uint16_t *buf, unsigned stride);

#endif
