/* firmware/fc.h - the flight stack as one step function.
 *
 * fc_step runs one control period: sensor samples and pilot/link commands in,
 * ESC commands (duties and protocol values, from the mixer) and telemetry out.
 * Its steps, in order (fc.c, one function each):
 *   1. check_sensors       sensor health, the rail voltage for the mixer
 *   2. detect_failures     rotor observer correction with the measured speeds;
 *                          a rotor whose residual stays low is declared failed
 *                          (a fully actuated frame then switches to the
 *                          actuation fc_init worked out for that rotor)
 *   3. estimate            attitude and position estimate
 *   4. run_failsafe        bench start, arming / failsafe state machine
 *   5. track_modes         what a state change resets; the hold point
 *   6. controller_command  the controller's command (heading released after a
 *                          failure that costs the yaw) and its step: the wanted wrench
 *   7. mix                 mixer (thrusts, duties, ESC values) or bench profile
 *   8. feedback            the predicted actual wrench and the unmet axes for
 *                          the next period
 *   9. telemetry           the period's record
 * Every period's work is bounded: no search runs in flight (the degraded
 * actuation is precomputed, a priority change is a switch of the mixer's
 * allocators). SITL, PIL and the board call the same function. Float32 only,
 * no heap, no globals, no libm, deterministic: the same inputs give the same
 * bits. Bench mode (firmware/bench_mode.h): while disarmed,
 * fc_input_t.bench_start starts a motor test profile; while it runs, its
 * duties go to the ESCs instead of the mixer's, arming is ignored, and
 * fc_output_t carries its log record each period. Starts and ends are
 * telemetry events. */
#ifndef FIRMWARE_FC_H
#define FIRMWARE_FC_H

#include <stdint.h>
#include "firmware/cmd_source.h"
#include "firmware/controller.h"
#include "firmware/estimator.h"
#include "firmware/bench_mode.h"
#include "firmware/failsafe.h"
#include "firmware/params.h"
#include "firmware/telemetry.h"
#include "mixer/mixer.h"
#include "mixer/mixer_fixed.h"
#include "model/airframe.h"
#include "model/model.h"

/* A fully actuated frame that loses its full actuation to a rotor failure
 * flies on underactuated with the hover axis, within FC_DEGRADE_TILT_RAD of
 * the old thrust axis, that keeps FC_DEGRADE_MARGIN of every working rotor's
 * thrust range free at hover and leaves the least yaw torque unmet (a yaw
 * torque that spins it up at FC_DEGRADE_SPIN_RAD_S2 costs as much as all the
 * headroom). fc_init works this actuation out for each rotor in turn; the
 * period that declares a failure only switches to it. */
#define FC_DEGRADE_TILT_RAD 0.785398f /* 45 deg */
#define FC_DEGRADE_MARGIN 0.005f
#define FC_DEGRADE_SPIN_RAD_S2 2.0f
/* After a rotor failure, yaw saturated this long lets the heading go (no
 * heading error, only yaw-rate damping) until disarmed. */
#define FC_YAW_FREE_S 0.5f

typedef struct {
    float gyro_rad_s[3];        /* body rate, rad/s */
    float accel_m_s2[3];        /* specific force, body, m/s^2 (+g up at rest) */
    uint8_t ext_pos_new;        /* a new external position sample this period */
    float ext_pos_w_m[3];
    uint8_t ext_vel_new;        /* a new external velocity sample */
    float ext_vel_w_m_s[3];
    uint8_t ext_yaw_new;        /* a new external heading sample */
    float ext_yaw_rad;
    uint32_t rotor_speed_valid; /* bit i: rotor_speed_rad_s[i] measured this period */
    float rotor_speed_rad_s[AR_MAX_ROTORS];
    float vbat_v;               /* battery (rail) voltage */
    float ibat_a;               /* battery current, A; NaN when not measured (bench mode) */
    fc_cmd_t cmd;
    /* bench mode (firmware/bench_mode.h): a bench command from the link */
    const bench_cfg_t *bench_start; /* non-NULL for one period: start this profile (disarmed only) */
    uint8_t bench_stop;         /* stop a running profile now */
} fc_input_t;

typedef struct {
    int n_rotors;
    float duty[AR_MAX_ROTORS];          /* [0, 1]: 0 when disarmed */
    uint16_t dshot_value[AR_MAX_ROTORS];/* DShot protocols: 0 = stop (disarmed), 48..2047 */
    float pulse_us[AR_MAX_ROTORS];      /* analog protocols: pulse width (minimum when disarmed) */
    fc_telemetry_t tlm;                 /* events beyond tlm.n_events are zero */
    uint8_t bench_active;               /* the bench profile, not the mixer, drives the ESCs */
    uint8_t bench_record_new;           /* bench_record is this period's log record (send it) */
    bench_record_t bench_record;
} fc_output_t;

/* Motor-failure detection: a rotor is declared failed when its observer
 * residual, low-passed, stays below -(fail_abs + fail_rel phi) for
 * fail_detect_s while airborne. Forgotten on arming. */
typedef struct {
    uint32_t failed_mask;                  /* bit i: rotor i declared failed */
    float resid_lpf_rad_s[AR_MAX_ROTORS];  /* low-passed residual (measured - predicted speed) */
    float below_s[AR_MAX_ROTORS];          /* how long it has stayed below the threshold */
} fc_failure_t;

/* The actuation a fully actuated frame flies with once rotor i has failed
 * (worked out by fc_init; the other fields are those of fc_init's). */
typedef struct {
    int8_t force_rank;          /* 1, 2: the force directions it pushes along; 3: unchanged;
                                 * -1: no hover at zero torque is left (kept as it was) */
    float thrust_axis_b[3];     /* u: the new hover axis (unit, body) */
    float side_b[3];            /* force_rank 2: the second force direction (unit, normal to u) */
    float thrust_max_n;         /* largest thrust along u */
} fc_degraded_t;

/* Degraded actuation after a rotor failure. */
typedef struct {
    ctl_actuation_t act_init;   /* of fc_init: restored on disarming */
    uint8_t degraded;           /* fc_t.act is a degraded one */
    uint8_t have_table;         /* fully actuated at fc_init: by_rotor[] is set */
    fc_degraded_t by_rotor[AR_MAX_ROTORS];
} fc_degrade_t;

/* Hold and mode memory: what the state changes need from earlier periods. */
typedef struct {
    float p_w_m[3];             /* hold point (link loss, bad commands, failsafe land) */
    float yaw_rad;              /* heading held there */
    uint8_t cmd_bad_prev;       /* the last period was armed with a bad command (point taken) */
    uint8_t state_prev;         /* fs_state_t of the last period */
} fc_hold_t;

/* Heading release after a rotor failure (FC_YAW_FREE_S). */
typedef struct {
    float saturated_s;          /* time yaw has stayed saturated since a rotor failed */
    uint8_t released;           /* latched until disarmed */
} fc_yaw_release_t;

/* What one period leaves for the next. */
typedef struct {
    ctl_feedback_t ctl;         /* the predicted actual wrench and the axes the mixer left unmet */
    float att_err_rad;          /* the controller's attitude error (failsafe crash check) */
    float thrust_up_n;          /* the world-up force it wanted (landing check) */
} fc_feedback_t;

/* Sensor checks and the rail voltage. */
typedef struct {
    fs_sensors_t checks;        /* frozen / range / NaN monitors */
    uint32_t faults_prev;       /* FS_SENS_* of the last period (events for new ones) */
    float vcc_v;                /* rail voltage as the mixer gets it (low-passed) */
} fc_sensing_t;

/* Time: whole ms and the us beyond, counted up each period (exact). */
typedef struct {
    uint32_t dt_us;             /* control period */
    uint32_t t_ms, t_us_frac;
} fc_clock_t;

typedef struct {
    int ok;                     /* fc_init succeeded: the airframe can fly */
    int n;                      /* rotors */
    fc_params_t prm;
    ctl_actuation_t act;        /* what the controller flies with (changes after a failure) */
    estimator_t est;
    controller_t ctl;
    failsafe_t fs;
    fc_sensing_t sens;
    fc_clock_t clock;
    fc_failure_t failure;
    fc_degrade_t degrade;
    fc_hold_t hold;
    fc_yaw_release_t yaw;
    fc_feedback_t fb;
    tlm_queue_t events;
    int motor_poles;            /* for eRPM in the bench record */
    uint8_t bench_state_prev;
    bench_t bench;              /* motor bench mode (only while disarmed) */
    mixer_t mix;                /* allocation, motor inversion, ESC values, rotor observer and
                                 * its backend; used through mixer.h's functions */
} fc_t;

/* Set up for an airframe with control period dt_s (e.g. 0.001). Returns 0,
 * or -1 when the airframe cannot hover (the fc then stays disarmed and
 * refuses to arm, reporting why). */
int fc_init(fc_t *fc, const airframe_t *af, float dt_s);

/* fc_init with the mixer's per-period arithmetic chosen: &mixer_backend_float,
 * &mixer_backend_fixed (integers: allocation fast path, motor inversion,
 * rotor observer; for FPU-less MCUs), or NULL for the build's default
 * (model/config.h AR_MIXER_FIXED: fixed in the netduino2 image, float
 * elsewhere). An airframe outside the fixed formats falls back to float;
 * mixer_backend(&fc->mix) says which runs. fc_init(fc, af, dt) =
 * fc_init_mixer(.., NULL). */
int fc_init_mixer(fc_t *fc, const airframe_t *af, float dt_s, const mixer_backend_t *backend);

/* One control period (the steps at the top of this file): *out is written
 * (bench_record only when bench_record_new says so). in->cmd is the
 * selected command source's (cmd_source.h). */
void fc_step(fc_t *fc, const fc_input_t *in, fc_output_t *out);

#endif
