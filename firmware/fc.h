/* firmware/fc.h - the flight stack as one step function.
 *
 * fc_step runs one control period: sensor samples and pilot/link commands in,
 * ESC commands (duties and protocol values, from the mixer) and telemetry out.
 * Inside, in order: sensor health checks; rotor observer correction with the
 * measured speeds and motor-failure detection from its residual; attitude and
 * position estimate; arming/failsafe state machine; controller (wanted body
 * wrench); mixer (thrusts, duties, ESC values); rotor observer prediction and
 * the predicted actual wrench for the next period's disturbance observer.
 * SITL, PIL and the board call the same function. Float32 only, no heap, no
 * globals, no libm, deterministic: the same inputs give the same bits.
 * Bench mode (firmware/bench_mode.h): while disarmed, fc_input_t.bench_start
 * starts a motor test profile; while it runs, its duties go to the ESCs instead
 * of the mixer's, arming is ignored, and fc_output_t carries its log record
 * each period. Starts and ends are telemetry events. */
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
 * flies on underactuated (fc.c degrade_actuation) with the hover axis,
 * within FC_DEGRADE_TILT_RAD of the old thrust axis, that keeps
 * FC_DEGRADE_MARGIN of every working rotor's thrust range free at hover and
 * leaves the least yaw torque unmet. */
#define FC_DEGRADE_TILT_RAD 0.785398f /* 45 deg */
#define FC_DEGRADE_MARGIN 0.005f
#define FC_DEGRADE_SPIN_RAD_S2 2.0f /* yaw spin-up that costs as much as all the headroom */
/* after a rotor failure, yaw saturated this long frees the heading (fc.c step 5) */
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
    fc_telemetry_t tlm;
    uint8_t bench_active;               /* the bench profile, not the mixer, drives the ESCs */
    uint8_t bench_record_new;           /* bench_record is this period's log record (send it) */
    bench_record_t bench_record;
} fc_output_t;

typedef struct {
    int ok;                     /* fc_init succeeded: the airframe can fly */
    int n;
    fc_params_t prm;
    ctl_actuation_t act;        /* what the controller flies with (changes after a failure) */
    ctl_actuation_t act_init;   /* of fc_init: restored on arming */
    uint8_t degraded;           /* act is the reduced one of a failure (fc.c degrade_actuation) */
    estimator_t est;
    controller_t ctl;
    failsafe_t fs;
    fs_sensors_t sens;
    int motor_poles;            /* for eRPM in the bench record */
    uint8_t bench_state_prev;
    uint32_t steps;
    uint32_t dt_us;             /* control period in microseconds */
    uint32_t t_ms, t_us_frac;   /* time of the current period: ms and the us beyond */
    uint8_t cmd_bad_prev;
    uint32_t failed_mask;
    float resid_lpf[AR_MAX_ROTORS];
    float fail_s[AR_MAX_ROTORS];
    float duty_prev[AR_MAX_ROTORS];
    float vcc_prev_v;
    ctl_feedback_t fb;          /* for the next period's controller: the predicted actual
                                 * wrench (step 7) and the axes the mixer left unmet */
    uint32_t faults_prev;
    float att_err_prev, thrust_up_prev_n;
    float hold_p[3], hold_yaw;
    float yaw_sat_s;             /* time yaw has been saturated since a rotor failed */
    uint8_t yaw_free;            /* latched: the heading is let go (fc.c step 5) */
    uint8_t state_prev;
    tlm_queue_t events;
    /* the big members last: the fields above stay within reach of one load's
     * offset (4 KB on Thumb-2) from the fc_t pointer */
    mixer_t mix;                /* allocation, motor inversion, ESC values, rotor observer;
                                 * mix.mp is the vehicle's float model (one copy) */
    const mixer_backend_t *mix_be; /* the mixer's per-period arithmetic (fc_init_mixer) */
    mixer_fx_t mix_fx;          /* its state when that is fixed point */
    bench_t bench;              /* motor bench mode (only while disarmed) */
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
 * fc->mix_be says which runs. fc_init(fc, af, dt) = fc_init_mixer(.., NULL). */
int fc_init_mixer(fc_t *fc, const airframe_t *af, float dt_s, const mixer_backend_t *backend);

void fc_step(fc_t *fc, const fc_input_t *in, fc_output_t *out);

#endif
