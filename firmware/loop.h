/* firmware/loop.h - the loop body: one control period of work above the HAL.
 *
 * SITL, PIL's successor HITL and the board's standalone loop all call
 * loop_step, so a simulation runs the same filters and command selection as
 * the board (DESIGN.md section 2). The HAL (or the simulator) fills one
 * loop_sample_t per period: the raw IMU sample in the board's sensor frame
 * with its data-ready time, battery, eRPM of bidirectional DShot, external
 * position. The command sources: the anyrotor link (CMD_SRC_LINK) is fed
 * beforehand with loop_put_cmd as its frames arrive; the RC receiver and the
 * ground station are decoded by the loop itself when the caller attached
 * them (loop_attach_rc, loop_attach_mav: structs the caller owns, so a board
 * without them spends no RAM on them): the caller hands it the bytes its
 * UARTs / sockets received (loop_rx_rc with their arrival times, loop_rx_mav)
 * and sends what comes back (loop_tx_mav, loop_tx_rc_tlm). loop_step then,
 * in order:
 *   1. rotates the IMU sample into the body frame (loop_cfg_t.rotation);
 *   2. filters it (firmware/filter.h): gyro low-pass + notches that follow
 *      every rotor's speed (harmonic 1, optionally 2) as the mixer's rotor
 *      observer knows it (the speeds of the previous period's end, which
 *      include this sample's eRPM only from the next period; the centres of
 *      as few rotors per period as keep every one within 1 ms, in turn);
 *      accel low-pass;
 *   3. eRPM -> rotor speed (rad/s, the airframe's pole count);
 *   4. the command: RC attached: rc_rx_step on the vehicle of the last
 *      period -> cmd_source_put(CMD_SRC_RC) (its failsafe stages flagged
 *      with cmd_source_failsafe); MAVLink attached (and not watch-only):
 *      mav_vehicle_cmd -> cmd_source_put(CMD_SRC_GCS), a DO_MOTOR_TEST's
 *      bench start into fc_input_t.bench_start; then cmd_select at the
 *      sample's time (the owner rule of cmd_source.h);
 *   5. fc_step: estimator, failsafe, controller, mixer; the ESC values
 *      (DShot value or pulse width) are in fc_output_t;
 *   6. loop_finish: the vehicle's armed state to the selector
 *      (cmd_select_vehicle), the RC receiver's events into the telemetry's
 *      events (out->tlm.events and the flight stack's queue), the CRSF
 *      used capacity, mav_vehicle_step on the new telemetry (acks, mission,
 *      streams into its output).
 * The MAVLink part's requests the caller acts on (loop_take_requests):
 * LOOP_REQ_REBOOT (re-initialise the flight stack / reset the board),
 * LOOP_REQ_SAVE (store the parameters: mav_params_pack).
 * Float32, no heap, no globals, deterministic: the same samples and commands
 * give the same ESC stream bit for bit on every build. */
#ifndef FIRMWARE_LOOP_H
#define FIRMWARE_LOOP_H

#include <stddef.h>
#include <stdint.h>
#include "firmware/cmd_source.h"
#include "firmware/fc.h"
#include "firmware/filter.h"
#include "firmware/mavlink/mav_vehicle.h"
#include "firmware/rc/rc_rx.h"
#include "model/airframe.h"

/* How the IMU sits on the board: sensor axes -> body axes (x forward, y left,
 * z up). LOOP_ROT_YAW_k: the chip turned k degrees about +z (counter-clockwise
 * seen from above); _FLIP: additionally mounted upside down (turned 180 deg
 * about the body x axis first). v_body = R v_sensor, R a signed permutation. */
typedef enum {
    LOOP_ROT_YAW_0 = 0, LOOP_ROT_YAW_90, LOOP_ROT_YAW_180, LOOP_ROT_YAW_270,
    LOOP_ROT_FLIP_YAW_0, LOOP_ROT_FLIP_YAW_90, LOOP_ROT_FLIP_YAW_180, LOOP_ROT_FLIP_YAW_270,
    LOOP_ROT_COUNT
} loop_rotation_t;

/* Settings (loop_cfg_default gives these defaults). */
typedef struct {
    uint8_t rotation;            /* loop_rotation_t (board config); default LOOP_ROT_YAW_0 */
    float gyro_lpf_hz;           /* 2nd-order Butterworth; 0 = off; default 200 */
    float accel_lpf_hz;          /* 2nd-order Butterworth; 0 = off; default 40 */
    uint8_t notch_harmonics;     /* rotor notches on the gyro: 0 = off, 1 = fundamental,
                                  * 2 = also twice it (blade pass); default 2 */
    float notch_q;               /* centre / bandwidth; default 5 */
    float notch_min_hz;          /* a notch whose centre is below this is off; default 60 */
    uint32_t cmd_timeout_us[CMD_SRC_COUNT]; /* freshness per command source; default
                                  * link 500 ms, RC 300 ms, ground station 100 ms (the
                                  * loop asks mav_vehicle_cmd every period; the ground
                                  * station's own timeouts are MAV_GCS_TO_S, MAV_OFFB_TO_S) */
} loop_cfg_t;

/* What the HAL gives for one period. */
typedef struct {
    uint32_t t_us;               /* hal_time_us of the IMU sample's data-ready */
    float gyro_rad_s[3];         /* sensor frame, rad/s */
    float accel_m_s2[3];         /* sensor frame, specific force, m/s^2 */
    float vbat_v;                /* battery voltage; NaN = none yet */
    float ibat_a;                /* battery current, A; NaN = not measured */
    uint32_t erpm_valid;         /* bit i: erpm[i] arrived this period */
    float erpm[AR_MAX_ROTORS];   /* bidirectional DShot eRPM (electrical rev/min) */
    uint8_t ext_pos_new;         /* external position / velocity / heading, world frame, */
    float ext_pos_w_m[3];        /* as in fc_input_t: a flag per new sample */
    uint8_t ext_vel_new;
    float ext_vel_w_m_s[3];
    uint8_t ext_yaw_new;
    float ext_yaw_rad;
    const bench_cfg_t *bench_start; /* link requests of this period, as in fc_input_t */
    uint8_t bench_stop;
} loop_sample_t;

typedef struct {
    uint32_t periods;            /* loop_step calls */
    uint32_t imu_resets;         /* non-finite IMU values that reset the filters */
    int8_t cmd_src;              /* cmd_select's answer of the last period (-1: none fresh) */
    uint32_t rc_bytes, mav_bytes; /* bytes handed to the attached decoders */
    uint32_t rc_events_dropped;  /* RC events that found the period's event list full */
} loop_counters_t;

enum { LOOP_REQ_REBOOT = 1u, LOOP_REQ_SAVE = 2u };

typedef struct {
    loop_cfg_t cfg;
    float fs_hz;                 /* loop rate, 1 / dt */
    filter_lpf3_t gyro_lpf, accel_lpf;
    filter_notch3_t notch[AR_MAX_ROTORS][FILTER_HARMONICS_MAX]; /* per rotor and harmonic */
    float gyro_b[3], accel_b[3]; /* this period's filtered body-frame values */
    float raw_gyro_prev[3], raw_acc_prev[3];
    float rad_s_per_erpm;        /* of the airframe's pole count */
    uint8_t notch_per_period;    /* rotors whose notch centres move each period (in turn) */
    uint8_t notch_next;          /* the next of them */
    cmd_select_t sel;            /* command sources */
    loop_counters_t cnt;
    uint32_t now_us;             /* the last period's sample time */
    /* attached command decoders (NULL: none) */
    rc_rx_t *rc;                 /* RC receiver */
    crsf_tlm_t *rc_tlm;          /* its CRSF telemetry scheduler (NULL: none) */
    rc_vehicle_t rc_veh;         /* the vehicle after the last period, for rc_rx_step */
    float tlm_q[4];              /* attitude estimate after the last period (RC telemetry) */
    uint8_t tlm_armed;
    mav_vehicle_t *mav;          /* MAVLink vehicle */
    airframe_t *mav_af;          /* the airframe its parameters edit */
    const fc_output_t *mav_out;  /* the caller's output block (what loop_step writes) */
    fc_input_t in;               /* what fc_step got in the last period */
    fc_t fc;                     /* the flight stack (big: last) */
} loop_t;

void loop_cfg_default(loop_cfg_t *c);

/* Set up for an airframe at control period dt_s (cfg NULL = defaults).
 * Returns fc_init's answer: 0, or -1 (the fc stays disarmed, see fc.h). */
int loop_init(loop_t *lp, const airframe_t *af, float dt_s, const loop_cfg_t *cfg);

/* A command source delivered a command at now_us (cmd_source_put on lp->sel). */
void loop_put_cmd(loop_t *lp, cmd_src_t src, const fc_cmd_t *c, uint32_t now_us);

/* Attach (or detach: NULL) an RC receiver set up by rc_rx_init, and its CRSF
 * telemetry scheduler (crsf_tlm_init; NULL: no telemetry). */
void loop_attach_rc(loop_t *lp, rc_rx_t *rx, crsf_tlm_t *tlm);
/* Attach (or detach: NULL) a MAVLink vehicle (mav_vehicle_init); af is the
 * airframe its parameters edit (the one fc_init ran on), out the output block
 * the caller passes to loop_step (replies between periods read it). A
 * watch-only vehicle (mv->watch_only) answers and streams but puts no command. */
void loop_attach_mav(loop_t *lp, mav_vehicle_t *mv, airframe_t *af, const fc_output_t *out);

/* RC bytes received: n bytes, the first arriving at t_us_of_first, each next
 * us_per_byte later (one byte with its own time: n = 1). Nothing when no
 * receiver is attached. */
void loop_rx_rc(loop_t *lp, const uint8_t *b, size_t n, uint32_t t_us_of_first, uint32_t us_per_byte);
/* MAVLink bytes received at now_us (any split). */
void loop_rx_mav(loop_t *lp, const uint8_t *b, size_t n, uint32_t now_us);
/* Up to cap bytes of the MAVLink output (its front); returns the count. */
size_t loop_tx_mav(loop_t *lp, uint8_t *dst, size_t cap);
/* The next CRSF telemetry frame (battery, attitude, flight mode in turn) for
 * the receiver's telemetry slot; returns its length, 0 when no telemetry is
 * attached or cap is too small. */
size_t loop_tx_rc_tlm(loop_t *lp, uint8_t *dst, size_t cap);
/* The MAVLink part's requests since the last call (LOOP_REQ_* bits), cleared. */
unsigned loop_take_requests(loop_t *lp);

/* One period: raw sample in, ESC commands and telemetry out (fc_step's).
 * loop_step = loop_prepare + fc_step(&lp->fc, &lp->in, out) + loop_finish. */
void loop_step(loop_t *lp, const loop_sample_t *raw, fc_output_t *out);

/* Steps 1-4 of loop_step: lp->in is then the period's fc_step input, for a
 * caller that runs fc_step elsewhere (PIL: on the target, over the link),
 * which then calls loop_finish with that fc_step's output. */
void loop_prepare(loop_t *lp, const loop_sample_t *raw);
/* Step 6 after fc_step (out: its output; RC events are appended to it). */
void loop_finish(loop_t *lp, fc_output_t *out);

/* v_body = R(rot) v_sensor (exposed for tests and the HAL's self-test). */
void loop_rotate(uint8_t rot, const float v_sensor[3], float v_body[3]);

#endif
