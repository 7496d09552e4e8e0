/* firmware/telemetry.h - what the flight stack reports every period: state,
 * estimate, setpoint, wrench, saturation, rotor health, and the events
 * (failsafe transitions, refused arm requests, motor failures) of the period.
 *
 * Events also go into a small queue inside fc_t so that a link slower than
 * the control loop can drain them without losing any (tlm_queue_*); when the
 * queue overflows, the oldest is dropped and counted. tlm_pack lays the
 * periodic record out little-endian for a link payload (layout below). */
#ifndef FIRMWARE_TELEMETRY_H
#define FIRMWARE_TELEMETRY_H

#include <stddef.h>
#include <stdint.h>
#include "model/config.h"

#define TLM_EVENTS_PER_STEP 4
#define TLM_QUEUE_LEN 16

typedef enum {
    TLM_EV_STATE = 0,   /* failsafe transition: from -> to, reason (fs_reason_t) */
    TLM_EV_ARM_REFUSED, /* from = to = disarmed, reason = FS_R_REFUSE_* */
    TLM_EV_ROTOR_FAILED,/* arg = rotor index; the mixer re-allocates without it */
    TLM_EV_SENSOR,      /* arg = new FS_SENS_* fault bits (reported when they appear) */
    TLM_EV_BENCH,       /* bench mode: arg = bench_state_t (+ 0x100 x bench_abort_t); a
                         * refused start has arg 0xffffffff */
    TLM_EV_ACTUATION,   /* after a rotor failure a fully actuated frame flies underactuated:
                         * arg = force directions it pushes along now (1, 2) + 0x100 x
                         * the failed rotor's index;
                         * arg 0xffffffff: no zero-torque force of m g is left (kept as it was) */
    TLM_EV_RC           /* RC receiver (firmware/rc/rc_rx.h): from -> to = rc_fs_stage_t,
                         * reason = rc_reason_t; from == to: the radio refused to arm */
} tlm_event_kind_t;

typedef struct {
    uint32_t t_ms;
    uint8_t kind;       /* tlm_event_kind_t */
    uint8_t from, to;   /* fs_state_t */
    uint8_t reason;     /* fs_reason_t */
    uint32_t arg;
} tlm_event_t;

typedef struct {
    tlm_event_t ev[TLM_QUEUE_LEN];
    uint8_t head, count;
    uint32_t dropped;
} tlm_queue_t;

typedef struct {
    uint32_t t_ms;
    uint8_t state, reason;          /* fs_state_t, fs_reason_t of the current state */
    uint8_t mode;                   /* pilot mode (fc_mode_t) */
    uint8_t ctl_mode;               /* what the controller ran (ctl_mode_t) */
    uint32_t sensor_faults;         /* FS_SENS_* */
    uint32_t failed_rotors;         /* bit i: rotor i declared failed */
    uint8_t unmet_axes;             /* bit k of (fx fy fz tx ty tz): mixer could not meet it */
    uint8_t saturated;              /* any rotor at a thrust limit */
    uint8_t pos_ok, airborne;
    float q_est[4], p_est_m[3], v_est_m_s[3], gyro_bias_rad_s[3];
    float ref_p_m[3], ref_v_m_s[3], q_d[4];
    float att_err_rad;
    float wrench_wanted[6];         /* body force N, torque N m */
    float wrench_achieved[6];       /* what the mixer's allocation gives */
    float dist_force_b_n[3], dist_torque_b_nm[3]; /* disturbance observer */
    float vbat_v;
    int n_rotors;
    float phi_est_rad_s[AR_MAX_ROTORS];
    float residual_rad_s[AR_MAX_ROTORS]; /* low-passed observer residual */
    int n_events;                   /* events of this period */
    tlm_event_t events[TLM_EVENTS_PER_STEP];
} fc_telemetry_t;

void tlm_queue_init(tlm_queue_t *q);
void tlm_queue_push(tlm_queue_t *q, const tlm_event_t *ev);
/* Take the oldest event; 0 when empty. */
int tlm_queue_pop(tlm_queue_t *q, tlm_event_t *ev);

/* Add an event to this period's record (and the queue). */
void tlm_add_event(fc_telemetry_t *t, tlm_queue_t *q, const tlm_event_t *ev);

/* Pack the periodic record: t_ms u32, state u8, reason u8, mode u8, ctl_mode u8,
 * sensor_faults u32, failed_rotors u32, unmet u8, saturated u8, pos_ok u8,
 * airborne u8, then floats q_est[4] p_est[3] v_est[3] ref_p[3] att_err vbat
 * wrench_wanted[6] wrench_achieved[6], all little-endian: TLM_PACKED_LEN bytes.
 * Returns the length, or 0 if cap is too small. */
#define TLM_PACKED_LEN (20 + 4 * 27)
size_t tlm_pack(const fc_telemetry_t *t, uint8_t *buf, size_t cap);

const char *tlm_event_kind_name(tlm_event_kind_t k);

#endif
