/* firmware/bench_mode.h - motor + propeller bench mode (issue 6): drive one or
 * all ESCs through a test profile under safety limits and emit one log record
 * per loop, from which `anyrotor benchfit` identifies K_t, R, C_L, kappa and J
 * (DESIGN.md section 3: J phi' = (K_t/R)(Vcc alpha - K_t phi) - kappa C_L phi^2).
 *
 * Pure float32 code: no heap, no globals, no I/O, no libm. All state lives in
 * bench_t; the caller owns the clock, the link and the ESC outputs.
 *
 * The hook for fc_step (firmware helper, branch `fw`):
 *   - while disarmed for flight, a bench command from the link fills a
 *     bench_cfg_t (profile, motors, limits) and calls bench_start();
 *   - every loop while bench_active(): fill a bench_in_t (loop time, link and
 *     stop flags, flight-arming state, battery voltage/current and eRPM where
 *     measured, NaN where not), call bench_step(), send duty_out[] to the ESCs
 *     instead of the mixer's output, and send the record on the serial link
 *     (the BENCH_LOG message of firmware/link_frame.h, 38 bytes a loop on the
 *     wire for one motor: 460800 baud at 1 kHz; firmware/target_main.c does
 *     this for PIL, the host writes the record below to its --bin file);
 *   - bench_step() returns the duties to command; after BENCH_DONE or
 *     BENCH_ABORTED they are 0 and stay 0 until the next bench_start().
 *
 * Safety: duties are clamped to cfg.duty_max; the run aborts on a stop
 * command, when no link frame arrived for link_timeout_s, on over-current or
 * battery under-voltage (when those limits are set and measured): with
 * cfg.abort_ramp_per_s > 0 the duty ramps from where it is to 0 at that rate
 * (state BENCH_RAMP_DOWN with abort_reason set, then BENCH_ABORTED), with 0
 * all duties are 0 at once. Armed for flight or a clock running backwards
 * always cut at once. A profile that ends normally ramps down to 0 at
 * ramp_down_per_s (BENCH_RAMP_DOWN, abort_reason none, then BENCH_DONE).
 *
 * Binary record on the link (BENCH_RECORD_BYTES = 36, all little-endian):
 *   off len field
 *     0   1 0xA5                    sync
 *     1   1 0x42 ('B')              record type: bench log, version 1
 *     2   4 t_us      uint32        microseconds since bench_start (wraps after 71 min)
 *     6   2 seq       uint16        record counter since bench_start (wraps)
 *     8   1 state     uint8         low nibble bench_state_t, high nibble bench_abort_t
 *     9   1 flags     uint8         bit0 vbat valid, bit1 current valid,
 *                                   bits 2..5 eRPM slot 0..3 valid
 *    10   2 duty      uint16        commanded duty * 65535, rounded
 *    12   2 vbat      uint16        battery voltage, mV
 *    14   2 current   int16         battery current, units of 10 mA
 *    16   2 motors    uint16        bit i set: ESC i (0-based) is driven
 *    18  16 erpm[4]   uint32 x 4    electrical rev/min of the first four driven
 *                                   ESCs in ascending order (slot k = k-th set bit)
 *    34   2 crc       uint16        CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF,
 *                                   no reflection, no final xor) of bytes 0..33
 * The host turns records into its CSV bench log (host_sim/benchfit_read.h). */
#ifndef FIRMWARE_BENCH_MODE_H
#define FIRMWARE_BENCH_MODE_H

#include <stddef.h>
#include <stdint.h>
#include "model/config.h"

#define BENCH_MAX_SEGMENTS 16
#define BENCH_LOG_MOTORS 4           /* eRPM slots in one record */
#define BENCH_RECORD_BYTES 36
#define BENCH_RECORD_SYNC 0xA5u
#define BENCH_RECORD_TYPE 0x42u

typedef enum {
    BENCH_SEG_STEP = 0,   /* jump to duty, hold hold_s */
    BENCH_SEG_RAMP,       /* move linearly from the previous duty to duty over time_s, hold hold_s */
    BENCH_SEG_CHIRP,      /* duty + amp sin(2 pi (f0 t + (f1 - f0) t^2 / (2 time_s))) over
                             time_s (linear sweep f0 -> f1), then hold duty for hold_s */
    BENCH_SEG_KIND_COUNT
} bench_seg_kind_t;

typedef struct {
    bench_seg_kind_t kind;
    float duty;           /* target (step, ramp) or centre (chirp), [0, 1] */
    float time_s;         /* ramp or chirp duration, s (unused by a step) */
    float hold_s;         /* hold at duty afterwards, s */
    float amp;            /* chirp amplitude, duty */
    float f0_hz, f1_hz;   /* chirp start and end frequency */
} bench_segment_t;

typedef struct {
    int n_segments;
    bench_segment_t seg[BENCH_MAX_SEGMENTS];
} bench_profile_t;

typedef struct {
    int n_rotors;             /* ESC outputs present, 1..AR_MAX_ROTORS */
    uint32_t motor_mask;      /* bit i: drive ESC i (others get 0) */
    float duty_max;           /* hard ceiling on every duty, (0, 1] */
    float ramp_down_per_s;    /* end-of-profile ramp to 0, duty per second, > 0 */
    float link_timeout_s;     /* abort when no link frame for longer than this, > 0 */
    float current_max_a;      /* abort above this battery current; 0 = no limit */
    float vbat_min_v;         /* abort below this battery voltage; 0 = no limit */
    float abort_ramp_per_s;   /* stop, link loss, limits: ramp to 0 at this rate, duty/s; 0 = cut at once */
    bench_profile_t profile;
} bench_cfg_t;

typedef enum {
    BENCH_IDLE = 0,       /* never started */
    BENCH_RUNNING,        /* following the profile */
    BENCH_RAMP_DOWN,      /* profile finished, ramping to 0 */
    BENCH_DONE,           /* finished normally, duties 0 */
    BENCH_ABORTED         /* stopped by a safety condition, duties 0 */
} bench_state_t;

typedef enum {
    BENCH_ABORT_NONE = 0,
    BENCH_ABORT_STOP,         /* stop command */
    BENCH_ABORT_LINK,         /* command link silent longer than link_timeout_s */
    BENCH_ABORT_ARMED,        /* armed for flight */
    BENCH_ABORT_OVERCURRENT,
    BENCH_ABORT_UNDERVOLTAGE,
    BENCH_ABORT_TIME,         /* loop clock ran backwards */
    BENCH_ABORT_COUNT
} bench_abort_t;

/* What the loop hands in each step. Measurements not available: NaN (or < 0). */
typedef struct {
    uint32_t t_us;                /* loop time, microseconds (any origin; wraps modulo 2^32) */
    int link_frame;               /* a frame from the host arrived since the last step */
    int stop_cmd;                 /* the host (or a switch) asked to stop */
    int armed;                    /* armed for flight */
    float vbat_v;                 /* battery voltage */
    float current_a;              /* battery current */
    float erpm[AR_MAX_ROTORS];    /* measured electrical rev/min per ESC (bidirectional DShot) */
} bench_in_t;

/* One log record (decoded form of the binary record above). */
typedef struct {
    uint32_t t_us;
    uint16_t seq;
    uint8_t state;                /* bench_state_t */
    uint8_t abort_reason;         /* bench_abort_t */
    float duty;                   /* commanded to the driven ESCs */
    float vbat_v;                 /* NaN when not measured */
    float current_a;              /* NaN when not measured */
    uint16_t motor_mask;
    int n_erpm;                   /* slots used, 0..BENCH_LOG_MOTORS */
    float erpm[BENCH_LOG_MOTORS]; /* NaN when not measured */
} bench_record_t;

/* A bench run. Callers read cfg, state and abort_reason and never write
 * them; the rest is the run's own. */
typedef struct {
    bench_cfg_t cfg;
    bench_state_t state;
    bench_abort_t abort_reason;
    uint32_t t0_us;               /* time of bench_start */
    uint32_t t_last_us;           /* time of the last step */
    uint32_t t_link_us;           /* last time a link frame arrived */
    int seg;                      /* current segment */
    float seg_t0_s;               /* its start, relative to t0 */
    float seg_duty0;              /* duty at its start */
    float duty;                   /* last commanded duty (before clamping to duty_max) */
    uint16_t seq;
} bench_t;

/* Append a segment; -1 (profile unchanged) when full or the segment is invalid
 * (duty or chirp excursion outside [0, 1], negative or non-finite times,
 * frequencies negative). */
int bench_profile_add(bench_profile_t *p, const bench_segment_t *s);

/* 0 when cfg is usable, else -1 (no segments, no motor, bad limits). */
int bench_cfg_check(const bench_cfg_t *cfg);

/* Start at time t_us. Refused (-1, state unchanged) when armed for flight or the
 * configuration fails bench_cfg_check. */
int bench_start(bench_t *b, const bench_cfg_t *cfg, uint32_t t_us, int armed);

/* One loop: duties for every ESC in duty_out[0..n_rotors) (0 for ESCs not driven)
 * and the record of this step in *rec (may be NULL). Returns the new state. */
bench_state_t bench_step(bench_t *b, const bench_in_t *in, float duty_out[AR_MAX_ROTORS],
                         bench_record_t *rec);

/* 1 while the bench owns the ESCs (running or ramping down). */
int bench_active(const bench_t *b);

/* Total profile duration without the final ramp-down, s. */
float bench_profile_duration_s(const bench_profile_t *p);

/* Profile duty at time tau_s since start (no clamping, no ramp-down). */
float bench_profile_duty(const bench_profile_t *p, float tau_s);

/* Binary record: encode always writes BENCH_RECORD_BYTES; decode returns 0,
 * or -1 when sync, type or CRC do not match (rec untouched). */
void bench_record_encode(const bench_record_t *rec, uint8_t out[BENCH_RECORD_BYTES]);
int bench_record_decode(const uint8_t in[BENCH_RECORD_BYTES], bench_record_t *rec);

/* CRC-16/CCITT-FALSE of n bytes. */
uint16_t bench_crc16(const uint8_t *data, size_t n);

const char *bench_state_name(bench_state_t s);
const char *bench_abort_name(bench_abort_t a);

#endif
