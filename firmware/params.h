/* firmware/params.h - every tunable of the flight stack, with defaults derived
 * from the airframe so that a new vehicle flies without hand tuning.
 *
 * The one design rule (params.c has the arithmetic): the attitude loop is
 * placed from the actuator bandwidth, the position loop from the attitude
 * loop, limits from the thrust and side-force authority the mixer reports.
 *  tau_m   motor time constant at hover, rotor_time_constant_s_f (20-70 ms),
 *          the rotor's lag from duty to thrust (the mixer's lag compensation
 *          is off: FC_MIXER_LAG_S).
 *  attitude: PD on the rigid body through that lag,
 *          tau_m s^3 + s^2 + K_w s + K_R = 0 with K_w = 2/(3 tau_m),
 *          K_R = 4/(27 tau_m^2): a real pole at -1/(3 tau_m) and a pair at
 *          omega_n = 2/(3 tau_m), damping 0.5 (written below as the triple
 *          pole of a lag tau_a = FC_LAG_FACTOR tau_m = tau_m / 2, which gives
 *          the same gains); heading (about the thrust axis): K_R/4, K_w/2.
 *  position: PD with omega_p = FC_POS_OVER_ATT K_w, damping 0.9, K_i =
 *          0.05 omega_p^3 (the disturbance observer does the heavy lifting).
 *          At a tenth of the attitude loop the two loops do not trade noise.
 *  estimator: Mahony k_P 0.5 rad/s, k_I 0.02 rad/s^2, still-calibration of the
 *          gyro bias over 1 s; position observer poles at 3 rad/s, heading
 *          gain 0.5 1/s, external position considered lost after 0.3 s.
 *  failsafe: link timeout 0.3 s, hold 3 s, crash 60 deg for 0.3 s, landed
 *          0.5 s, gyro 2000 deg/s and accelerometer 16 g full scale, frozen
 *          after 50 ms of bit-identical samples, battery below half or above
 *          1.3 x nominal (low only when it lasts 0.5 s).
 *  motor failure: the rotor observer's residual (measured - predicted speed),
 *          low-passed at 200 rad/s, below -(5% of hover speed + 5% of the
 *          predicted speed) for fail_detect_s = 15 ms: declared failed, the
 *          mixer re-allocates without it. Needs measured rotor speeds
 *          (bidirectional DShot); without them no failure is declared. */
#ifndef FIRMWARE_PARAMS_H
#define FIRMWARE_PARAMS_H

#include "firmware/controller.h"
#include "firmware/estimator.h"
#include "firmware/failsafe.h"
#include "model/model.h"

#define FC_LAG_FACTOR 0.5f
/* Mixer lag compensation off: it multiplies the duty activity by tau_m / T,
 * and with T = 2 ms the rotor-acceleration reaction torque (J phi', seed
 * Eq. 9) makes the yaw loop ring at the Nyquist rate. */
#define FC_MIXER_LAG_S (-1.0f)
#define FC_OBS_GAIN 0.3f         /* rotor observer correction gain L */
/* fc_init refuses an airframe whose torque margin at hover, about any body
 * axis, gives less angular acceleration than this (it could not hold its
 * attitude against the smallest disturbance) */
#define FC_MIN_HOVER_ALPHA_RAD_S2 1.0f
#define FC_POS_OVER_ATT (1.0f / 10.0f)

typedef struct {
    float dt_s;
    float hover_speed_rad_s;   /* mean rotor speed at hover */
    float tau_motor_s;         /* rotor_time_constant_s_f at hover */
    est_gains_t est;
    ctl_gains_t ctl;
    fs_cfg_t fs;
    float fail_abs_rad_s;      /* motor-failure residual threshold, absolute part */
    float fail_rel;            /* ... relative to the predicted speed */
    float fail_lpf_rad_s;      /* residual low-pass */
    float fail_detect_s;       /* residual beyond threshold this long = failed */
    float landed_thrust_frac;  /* landed: thrust below this share of the weight ... */
    float landed_speed_m_s;    /* ... and slower than this */
    float arm_throttle_max;    /* attitude/rate modes: arm only below this throttle */
} fc_params_t;

/* Defaults for a vehicle. act: the controllable-directions summary
 * (thrust_max_n, lateral_max_n, force_rank), hover_speed: mean rotor speed at
 * hover. Returns 0, or -1 if the numbers make no flyable vehicle (NaN, zero
 * mass, thrust below weight). */
int fc_params_default(fc_params_t *p, const model_params_f *mp, const ctl_actuation_t *act,
                      float hover_speed_rad_s, float dt_s);

#endif
