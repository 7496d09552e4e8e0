/* mixer/rotor_observer_fixed.h - the rotor-speed observer of rotor_observer.h in
 * fixed point (integer ops only in the hot path), for FPU-less targets.
 *
 * In the scaled units of motor_inverse_fixed.h (phi_n = phi / phi_ref,
 * v_n = Vcc / Vnom) the motor ODE J phi' = (K_t/R)(Vcc alpha - K_t phi) -
 * kappa C_L phi^2 becomes, per control period dt (fixed at init),
 *
 *     d(phi_n) per step = G0 v_n alpha - G1 phi_n - G2 phi_n^2
 *     G0 = K_t Vnom dt / (R J phi_ref),  G1 = K_t^2 dt / (R J),  G2 = kappa C_L phi_ref dt / J
 *
 * integrated by one classical RK4 step per period like the float observer
 * (with the coefficients stored divided by 6, so no division in the loop),
 * then corrected with a fixed gain L when a measured speed arrives:
 * phi = phi^- + L (phi_meas - phi^-). The residual phi_meas - phi^- is kept
 * for motor-failure detection. Speeds from bidirectional DShot come as the
 * electrical period in microseconds (mixer/dshot_reply.h):
 * rotor_obs_fx_speed_of_period turns one into Q_SPEED_FRAC with one division.
 *
 * Q formats: */
#ifndef MIXER_ROTOR_OBSERVER_FIXED_H
#define MIXER_ROTOR_OBSERVER_FIXED_H

#include <stdint.h>
#include "mixer/motor_inverse_fixed.h"

#define Q_OBS_G_FRAC 30     /* G0/6, G1/6, G2/6: Q2.30 int32 (each G < 2: dt below the motor's tau) */
#define Q_OBS_GAIN_FRAC 15  /* L: Q1.15 int32, (0, 1] */

typedef struct {
    int n_rotors;
    int32_t g0_q, g1_q, g2_q;             /* per-step ODE coefficients / 6, Q_OBS_G_FRAC */
    int32_t gain_q;                       /* L, Q_OBS_GAIN_FRAC */
    uint64_t period_to_speed_q;           /* 2 pi 1e6 / (pole pairs phi_ref), Q_SPEED_FRAC */
    int32_t phi_q[AR_FIXED_MAX_ROTORS];      /* estimate, Q_SPEED_FRAC, [0, 4) */
    int32_t residual_q[AR_FIXED_MAX_ROTORS]; /* last phi_meas - phi^-, Q_SPEED_FRAC (signed) */
    uint32_t measured_mask;               /* bit i: residual_q[i] is from the last correction */
} rotor_obs_fx_t;

/* Set up for a motor (mp, scales from c = motor_inv_fx_init of the same mp),
 * control period dt_s, gain (outside (0, 1]: ROTOR_OBS_GAIN_DEFAULT) and
 * motor_poles (for periods; even, >= 2, else 14). All speeds start at 0.
 * Returns 0, or -1 when dt_s is too long for the formats (a G >= 2) or the
 * airframe has more than AR_FIXED_MAX_ROTORS rotors (model/config.h). */
int rotor_obs_fx_init(rotor_obs_fx_t *ob, const model_params_f *mp, const motor_inv_fx_t *c,
                      float dt_s, float gain, int motor_poles);

/* One period under the duties sent (Q_DUTY_FRAC, clamped to [0, 1]) at the
 * rail voltage of v (motor_fx_vcc). */
void rotor_obs_fx_predict(rotor_obs_fx_t *ob, const motor_fx_vcc_t *v, const int32_t *duty_q);

/* Correct the rotors of valid_mask with measured speeds (Q_SPEED_FRAC, >= 0;
 * a negative one is ignored). */
void rotor_obs_fx_correct(rotor_obs_fx_t *ob, const int32_t *phi_meas_q, uint32_t valid_mask);

/* Mechanical speed (Q_SPEED_FRAC) of an electrical period in us; 0 (stopped
 * or no speed) gives 0, a period too short for the format saturates. */
int32_t rotor_obs_fx_speed_of_period(const rotor_obs_fx_t *ob, uint32_t period_us);

#endif
