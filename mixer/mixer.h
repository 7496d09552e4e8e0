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
 * directions reachable with zero torque). Both orders are configured by
 * mixer_init, so a change of order in flight (after a rotor failure) is a
 * switch, not a reconfiguration. A failed rotor gets thrust 0, duty 0 and the
 * DShot stop value. Disarmed, every output is zero thrust, duty 0, DShot stop
 * (value 0), the minimum analog pulse.
 *
 * Backends: the per-period arithmetic (steps 1-5) is float or fixed point
 * (mixer_backend_t below, chosen with mixer_use_backend); set-up is float in
 * both, and a change of priorities or tilt prepares the backend again by
 * itself. Users read the mixer through the functions below, not its fields. */
#ifndef MIXER_MIXER_H
#define MIXER_MIXER_H

#include <stdint.h>
#include "mixer/alloc.h"
#include "mixer/esc_protocol.h"
#include "mixer/motor_inverse.h"
#include "mixer/mixer_fx_state.h"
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
#define MIXER_PRIO_COUNT 2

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

/* Arithmetic of the per-period path, a table (so that an image links only
 * the backends it names): mixer_backend_float (mixer.c) or
 * mixer_backend_fixed (mixer_fixed.h: integers, for FPU-less MCUs; its state
 * is mixer_t.fx). Callers pick one with mixer_use_backend and then call
 * mixer_step / mixer_observe / mixer_advance, which run it. */
typedef struct mixer mixer_t;
typedef struct {
    const char *name;                    /* "float", "fixed" */
    int (*prepare)(mixer_fx_t *fx, const mixer_t *mx, float dt_s); /* after set-up: 0 or -1 */
    int (*step)(mixer_t *mx, mixer_fx_t *fx, const mixer_input_t *in, mixer_output_t *out);
    void (*observe)(mixer_t *mx, mixer_fx_t *fx, const float *phi_meas_rad_s, uint32_t valid_mask);
    void (*advance)(mixer_t *mx, mixer_fx_t *fx, const float *duty, float vcc_v, float dt_s);
} mixer_backend_t;
extern const mixer_backend_t mixer_backend_float;
extern const mixer_backend_t mixer_backend_fixed;

struct mixer {
    int n_rotors;
    model_params_f mp;                   /* the float model (B is rebuilt from it on tilt) */
    float B[ALLOC_AXES][AR_MAX_ROTORS];  /* effectiveness, wrench per newton of thrust */
    /* allocator weights per priority order (0 = the allocator's default), kept
     * to configure again after a tilt: [DEFAULT] as asked, [FORCE_OVER_YAW]
     * the normalised defaults reordered (mixer_set_priority) */
    float al_weight[MIXER_PRIO_COUNT][ALLOC_AXES];
    int al_no_demand_clip;               /* alloc_config_t.no_demand_clip */
    int al_realtime;                     /* mixer_config_t.alloc_realtime */
    motor_inverse_cfg_t inv;             /* duty range and lag time */
    rotor_observer_t obs;                /* rotor-speed estimates (both backends keep them here) */
    int rate_bounds;                     /* mixer_config_t.rate_bounds */
    int weights_given;                   /* weights from mixer_config_t or the airframe: one order */
    int prio;                            /* mixer_priority_t in use: al[prio] allocates */
    uint32_t prio_ready;                 /* bit p: al[p] is configured */
    int esc_is_dshot;                    /* the airframe's ESC protocol is a DShot one */
    esc_pulse_t pulse;                   /* analog protocols: pulse range (timer at MIXER_ESC_CLOCK_HZ) */
    const mixer_backend_t *be;           /* per-period arithmetic (mixer_use_backend) */
    float be_dt_s;                       /* the control period it was prepared for */
    mixer_fx_t fx;                       /* its state when that is fixed point */
    alloc_t al[MIXER_PRIO_COUNT];        /* bounded allocator per priority order (its w[]: weights in use) */
};

/* Set up for an airframe (cfg NULL = defaults); rotors at rest, the float
 * backend, the default priority order. Returns MIXER_OK or a mixer_err_t. */
int mixer_init(mixer_t *mx, const airframe_t *af, const mixer_config_t *cfg);

/* Run the per-period path with this backend (NULL: float), prepared for
 * control period dt_s. Returns MIXER_OK, or -1 when the backend cannot take
 * the airframe (mixer_fx_prepare): the float backend then runs. */
int mixer_use_backend(mixer_t *mx, const mixer_backend_t *backend, float dt_s);

/* The backend that runs (mixer_backend_float or mixer_backend_fixed). */
const mixer_backend_t *mixer_backend(const mixer_t *mx);

/* Order of the default weights (no effect when weights were given). Both
 * orders are configured at mixer_init, so this is a switch in constant time
 * (plus preparing the fixed backend again): the warm start is dropped.
 * Returns MIXER_OK or MIXER_ERR_ALLOC (the order could not be configured;
 * the previous one is kept). */
int mixer_set_priority(mixer_t *mx, mixer_priority_t prio);

/* The order in use (MIXER_PRIO_DEFAULT when weights were given). */
mixer_priority_t mixer_priority(const mixer_t *mx);

/* Tilt angles theta_i (rad, NULL = 0) of tilting rotors: rebuilds B, both
 * allocators and the backend's copy (set-up cost, not for every period). */
int mixer_set_tilt(mixer_t *mx, const float *tilt_rad);

/* One control period on the backend in use: in -> out (always filled; safe
 * values on bad input). Disarmed, every field is zeroed first. Armed, the
 * per-rotor arrays are written for rotors 0..n-1; beyond them the duties and
 * ESC values are 0, the bounds, thrusts and speeds keep what they held.
 * Returns out->alloc_status. */
int mixer_step(mixer_t *mx, const mixer_input_t *in, mixer_output_t *out);

/* Measured rotor speeds (rad/s) for the rotors of valid_mask, of the instant
 * the next step starts: the observer's correction (backend in use). */
void mixer_observe(mixer_t *mx, const float *phi_meas_rad_s, uint32_t valid_mask);

/* Advance the rotor observer over a period in which the ESCs got these duties
 * from elsewhere (bench mode), as mixer_step does under its own. */
void mixer_advance(mixer_t *mx, const float *duty, float vcc_v, float dt_s);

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

/* The rotor observer: speed estimates (rad/s, N values, of the instant the
 * next step starts), the residuals of the last mixer_observe (measured -
 * predicted, rad/s) and the rotors that the last mixer_observe measured. */
static inline const float *mixer_speeds(const mixer_t *mx) { return mx->obs.phi_rad_s; }
static inline const float *mixer_residuals(const mixer_t *mx) { return mx->obs.residual_rad_s; }
static inline uint32_t mixer_measured_mask(const mixer_t *mx) { return mx->obs.measured_mask; }

/* The float model the mixer was set up with (mass, inertia, rotors, nominal Vcc). */
static inline const model_params_f *mixer_model(const mixer_t *mx) { return &mx->mp; }

/* Steady thrust range of every rotor at the nominal Vcc over the duty range
 * (thrust_bounds_steady), rotors of failed_mask [0, 0]: the bounds of a
 * set-up probe. */
void mixer_nominal_bounds(const mixer_t *mx, uint32_t failed_mask, float *f_min_n, float *f_max_n);

/* A set-up allocation: w within the bounds, exact, from a cold start, on the
 * allocator of priority order prio (whichever is in use). The warm start of
 * that allocator is dropped afterwards (its next step starts cold, as after
 * any set-up change), so a caller never resets it. Returns res->status, or
 * ALLOC_ERR_CONFIG when that order is not configured. Not for every period:
 * a cold solve costs ~6-28 k M4 instructions. */
int mixer_probe(mixer_t *mx, mixer_priority_t prio, const float w[ALLOC_AXES], const float *f_min_n,
                const float *f_max_n, alloc_result_t *res);

/* The allocator in use, read-only (its weights w[] and priorities prio[]). */
const alloc_t *mixer_allocator(const mixer_t *mx);

/* Rank and controllable wrench directions of the airframe (alloc_rank_report
 * of B); _without: of B without the columns of the rotors in failed_mask. */
int mixer_rank(const mixer_t *mx, alloc_rank_t *rk);
int mixer_rank_without(const mixer_t *mx, uint32_t failed_mask, alloc_rank_t *rk);

/* Forget the past: observer speeds set to phi_rad_s (NULL = rest), allocator warm start dropped. */
void mixer_reset(mixer_t *mx, const float *phi_rad_s);

#endif
