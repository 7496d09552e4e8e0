/* mixer/rotor_observer.h - rotor-speed observer (float32): predicts each rotor's
 * speed phi_i from the commanded duty and the measured rail voltage with the
 * seed's loaded motor model (DESIGN.md section 3, seed Eq. 15 row 5:
 * J phi' = (K_t/R)(Vcc alpha - K_t phi) - kappa C_L phi^2), one classical RK4
 * step of rotor_accel_rad_s2_f per control period, and corrects with a fixed
 * gain when a measured speed arrives (bidirectional-DShot eRPM, tachometer):
 *
 *     predict:  phi^-  = RK4(phi, alpha, Vcc, dt)           (>= 0)
 *     correct:  r      = phi_meas - phi^-                    (the residual)
 *               phi    = phi^- + L r                         (0 < L <= 1)
 *
 * The residual is kept per rotor: a motor that stops while commanded shows a
 * large negative residual (motor-failure detection reads it). Timing: a
 * measurement passed to rotor_observer_correct must be of the instant the last
 * prediction was made for (the start of the current control period). */
#ifndef MIXER_ROTOR_OBSERVER_H
#define MIXER_ROTOR_OBSERVER_H

#include <stdint.h>
#include "model/model.h"

#define ROTOR_OBS_GAIN_DEFAULT 0.3f   /* L: a third of the residual per measurement */

typedef struct {
    int n_rotors;
    float gain;                          /* L in (0, 1] */
    float phi_rad_s[AR_MAX_ROTORS];      /* current estimate */
    float residual_rad_s[AR_MAX_ROTORS]; /* last phi_meas - phi^- (0 before any measurement) */
    uint32_t measured_mask;              /* bit i: residual_rad_s[i] is from the last correction */
} rotor_observer_t;

/* Speed after dt_s from phi under constant duty and vcc: one RK4 step of
 * rotor_accel_rad_s2_f, kept >= 0. Shared with the thrust bounds. */
float rotor_predict_f(const model_params_f *mp, float phi_rad_s, float duty, float vcc_v,
                      float dt_s);

/* Start with all speeds at phi0_rad_s (NULL: all 0, the rotors at rest); gain
 * outside (0, 1] or NaN selects ROTOR_OBS_GAIN_DEFAULT. */
void rotor_observer_init(rotor_observer_t *ob, int n_rotors, float gain, const float *phi0_rad_s);

/* Advance every estimate by one period dt_s under the duties that were sent
 * (as the ESC applies them, in [0, 1]) at rail voltage vcc_v. A NaN duty is
 * taken as 0 (the ESC stops), a bad vcc_v (<= 0, NaN) as the nominal one. */
void rotor_observer_predict(rotor_observer_t *ob, const model_params_f *mp, const float *duty,
                            float vcc_v, float dt_s);

/* Correct with measured speeds for the rotors whose bit is set in valid_mask;
 * a measurement that is NaN or negative is ignored (its bit cleared). */
void rotor_observer_correct(rotor_observer_t *ob, const float *phi_meas_rad_s, uint32_t valid_mask);

#endif
