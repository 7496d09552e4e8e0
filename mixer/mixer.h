/* mixer/mixer.h - the mixer: wanted body wrench -> rotor thrusts -> speeds ->
 * ESC duties -> ESC values, for any airframe, float32, no heap, all state in
 * mixer_t. This is what the firmware's fc_step calls once per control period.
 *
 * Chain (one mixer_step):
 *   1. thrust bounds per rotor from the duty range at the measured Vcc
 *      (thrust_bounds.h; optionally narrowed to what each rotor reaches in one
 *      period), failed rotors [0, 0];
 *   2. bounded weighted allocation f = argmin sum_k w_k (B f - v)_k^2 over the
 *      bounds (alloc.h; B = effectiveness.h, seed Eq. 9 per unit thrust);
 *   3. motor inversion f -> phi -> duty, battery- and lag-compensated
 *      (motor_inverse.h), using the rotor-speed estimates;
 *   4. ESC values: DShot throttle value or analog pulse width (esc_protocol.h,
 *      dshot.h), as the airframe's esc_protocol says;
 *   5. the rotor observer (rotor_observer.h) advances its estimates under the
 *      duties just sent; mixer_observe corrects them with measured speeds.
 *
 * Weights: mixer_config_t.weight, else the airframe's alloc_weights, else the
 * allocator's defaults (alloc.h: priorities roll/pitch > yaw > forces,
 * normalised by each axis's authority), reordered by mixer_set_priority:
 * MIXER_PRIO_FORCE_OVER_YAW gives roll/pitch > forces > yaw (the normalised
 * weights of the force and yaw groups swapped: forces x 1e3, yaw x 1e-3),
 * which suits a frame that must tilt to push sideways (thrust keeps the
 * altitude; one that cannot hold its heading spins slowly and keeps flying;
 * the flight stack picks it for frames with fewer than three body force
 * directions reachable with zero torque). A failed rotor gets thrust 0, duty 0
 * and the DShot stop value. Disarmed, every output is zero thrust, duty 0, DShot stop (value 0),
 * the minimum analog pulse. */
#ifndef MIXER_MIXER_H
#define MIXER_MIXER_H

#include <stdint.h>
#include "mixer/alloc.h"
#include "mixer/esc_protocol.h"
#include "mixer/motor_inverse.h"
#include "mixer/rotor_observer.h"
#include "model/airframe.h"
#include "model/model.h"

#define MIXER_DT_DEFAULT_S 0.001f        /* control period when mixer_input_t.dt_s is bad */
#define MIXER_ESC_CLOCK_HZ 84000000u     /* timer clock assumed for the analog pulse config */

typedef enum {
    MIXER_OK = 0,
    MIXER_ERR_AIRFRAME = -1,   /* model parameters refused (singular inertia, no rotors) */
    MIXER_ERR_ALLOC = -2,      /* allocator refused B or the weights */
    MIXER_ERR_ESC = -3         /* analog ESC protocol refused its pulse range / frame rate */
} mixer_err_t;

/* Order of the allocator's default weights (mixer_set_priority). */
typedef enum {
    MIXER_PRIO_DEFAULT = 0,        /* alloc.h defaults: roll/pitch > yaw > forces */
    MIXER_PRIO_FORCE_OVER_YAW = 1  /* roll/pitch > forces > yaw */
} mixer_priority_t;

/* Options for mixer_init; zero-initialise for the defaults. */
typedef struct {
    float lag_time_s;          /* T of the lag compensation: 0 = MOTOR_LAG_TIME_DEFAULT_S, < 0 = off */
    float observer_gain;       /* L of the rotor observer: 0 = ROTOR_OBS_GAIN_DEFAULT */
    int rate_bounds;           /* 1: narrow thrust bounds to what each rotor reaches in one period */
    const float *weight;       /* 6 allocation weights overriding the airframe's; NULL = airframe/defaults */
    int weighted_only;         /* 1: the weighted problem exactly as stated, one level (alloc.h
                                  no_demand_clip); 0: strict priority levels (the flight default) */
    int alloc_realtime;        /* 1: each mixer step's allocation does at most one unit of work
                                  (ALLOC_RT_* of alloc.h: bounded time, feasible, the optimum
                                  within some periods of a change); 0: exact every step */
} mixer_config_t;

typedef struct {
    int n_rotors;
    model_params_f mp;                   /* the float model (B is rebuilt from it on tilt) */
    float B[ALLOC_AXES][AR_MAX_ROTORS];  /* effectiveness, wrench per newton of thrust */
    float al_weight[ALLOC_AXES];         /* allocator weights asked for (0 = its default), kept
                                          * to reconfigure after a tilt or priority change */
    int al_no_demand_clip;               /* alloc_config_t.no_demand_clip */
    int al_realtime;                     /* mixer_config_t.alloc_realtime */
    motor_inverse_cfg_t inv;             /* duty range and lag time */
    rotor_observer_t obs;                /* rotor-speed estimates */
    int rate_bounds;
    int weights_given;                   /* weights from mixer_config_t or the airframe */
    int force_over_yaw;                  /* the default weights are reordered (mixer_set_priority) */
    af_esc_protocol_t esc_protocol;
    int esc_is_dshot;
    esc_pulse_t pulse;                   /* analog protocols: pulse range (timer at MIXER_ESC_CLOCK_HZ) */
    /* the allocator, the big member, last: the fields above stay within one
     * load's offset (4 KB on Thumb-2) of the mixer_t pointer */
    alloc_t al;                          /* bounded allocator (its w[] are the weights in use) */
} mixer_t;

typedef struct {
    float wrench[ALLOC_AXES];            /* wanted body wrench: fx fy fz (N), tx ty tz (N m) */
    float vcc_v;                         /* measured rail voltage; <= 0 or NaN: nominal */
    const float *phi_est_rad_s;          /* N speed estimates; NULL: the mixer's own observer */
    float dt_s;                          /* control period, s; bad: MIXER_DT_DEFAULT_S */
    uint32_t failed_mask;                /* bit i: rotor i failed, excluded (bounds [0, 0]) */
    int armed;                           /* 0: everything stopped */
} mixer_input_t;

typedef struct {
    float thrust_min_n[AR_MAX_ROTORS];   /* bounds given to the allocator */
    float thrust_max_n[AR_MAX_ROTORS];
    float thrust_n[AR_MAX_ROTORS];       /* allocated thrust */
    float speed_rad_s[AR_MAX_ROTORS];    /* target speed sqrt(f / C_L) */
    float duty[AR_MAX_ROTORS];           /* ESC duty in [0, 1] (duty_min..duty_max when armed) */
    uint16_t dshot_value[AR_MAX_ROTORS]; /* DShot: 0 stop, 48..2047 throttle; 0 for analog */
    float pulse_us[AR_MAX_ROTORS];       /* analog: pulse width, us; 0 for DShot */
    float wrench_wanted[ALLOC_AXES];     /* the input, echoed */
    float wrench_achieved[ALLOC_AXES];   /* B f */
    float wrench_unmet[ALLOC_AXES];      /* wanted - achieved */
    uint32_t at_min_mask, at_max_mask;   /* rotors whose thrust sits on a bound */
    uint32_t duty_sat_mask;              /* rotors whose duty was clipped to the duty range */
    uint8_t sat_axes;                    /* ALLOC_AXIS_BIT(k): axis k saturated (anti-windup) */
    int alloc_status;                    /* alloc_status_t of the allocation */
} mixer_output_t;

/* Arithmetic of the per-period path, chosen by the caller at run time as a
 * table (so an image links only the backends it names): mixer_backend_float
 * (this file's mixer_step / mixer_observe / mixer_advance; fx unused, may be
 * NULL) or mixer_backend_fixed (mixer_fixed.h: integers, for FPU-less MCUs;
 * fx holds its state). Set-up (mixer_init, priorities, tilt) is float in both. */
typedef struct mixer_fx mixer_fx_t;
typedef struct {
    const char *name;                    /* "float", "fixed" */
    int (*prepare)(mixer_fx_t *fx, const mixer_t *mx, float dt_s); /* after set-up: 0 or -1 */
    int (*step)(mixer_t *mx, mixer_fx_t *fx, const mixer_input_t *in, mixer_output_t *out);
    void (*observe)(mixer_t *mx, mixer_fx_t *fx, const float *phi_meas_rad_s, uint32_t valid_mask);
    void (*advance)(mixer_t *mx, mixer_fx_t *fx, const float *duty, float vcc_v, float dt_s);
} mixer_backend_t;
extern const mixer_backend_t mixer_backend_float;
extern const mixer_backend_t mixer_backend_fixed;

/* Set up for an airframe (cfg NULL = defaults); rotors at rest. Returns MIXER_OK or a mixer_err_t. */
int mixer_init(mixer_t *mx, const airframe_t *af, const mixer_config_t *cfg);

/* Order of the default weights (no effect when weights were given): the
 * allocator is reconfigured (warm start dropped). Returns MIXER_OK or
 * MIXER_ERR_ALLOC (the previous weights are then kept). */
int mixer_set_priority(mixer_t *mx, mixer_priority_t prio);

/* Tilt angles theta_i (rad, NULL = 0) of tilting rotors: rebuilds B and the allocator. */
int mixer_set_tilt(mixer_t *mx, const float *tilt_rad);

/* One control period: in -> out (always filled; safe values on bad input).
 * Disarmed, every field is zeroed first. Armed, the per-rotor arrays are
 * written for rotors 0..n-1; beyond them the duties and ESC values are 0,
 * the bounds, thrusts and speeds keep what they held. Returns out->alloc_status. */
int mixer_step(mixer_t *mx, const mixer_input_t *in, mixer_output_t *out);

/* out->dshot_value and out->pulse_us of rotors 0..n-1 from out->duty, as
 * mixer_esc_value gives them (the value the protocol does not use 0), rotors
 * with a bit in stopped sent the stop value (their duty must be 0): what
 * both backends send. */
void mixer_esc_outputs(const mixer_t *mx, mixer_output_t *out, uint32_t stopped);

/* ESC values of one output at a duty, as mixer_step sends them: DShot value
 * (0 = stop when !run or NaN, else 48..2047) and pulse 0 for DShot; value 0
 * and the pulse of the duty (the minimum pulse when !run) for analog. For
 * callers that drive the ESCs with duties of their own (bench mode). */
void mixer_esc_value(const mixer_t *mx, float duty, int run, uint16_t *dshot_value, float *pulse_us);

/* Advance the rotor observer over a period in which the ESCs got these duties
 * from elsewhere (bench mode), as mixer_step does under its own. */
void mixer_advance(mixer_t *mx, const float *duty, float vcc_v, float dt_s);

/* Measured rotor speeds (rad/s) for the rotors of valid_mask, of the instant the next step starts. */
void mixer_observe(mixer_t *mx, const float *phi_meas_rad_s, uint32_t valid_mask);

/* Observer residuals (measured - predicted, rad/s) of the last mixer_observe, N values. */
const float *mixer_residuals(const mixer_t *mx);

/* Rank and controllable wrench directions of the airframe (alloc_rank_report of B). */
int mixer_rank(const mixer_t *mx, alloc_rank_t *rk);

/* Forget the past: observer speeds set to phi_rad_s (NULL = rest), allocator warm start dropped. */
void mixer_reset(mixer_t *mx, const float *phi_rad_s);

#endif
