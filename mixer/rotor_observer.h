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

/* rotor_accel_rad_s2_f (seed Eq. 15 row 5) written as a quadratic in phi:
 *   phi' = (K_t/R)(Vcc alpha - K_t phi)/J - kappa C_L phi^2 / J
 *        = u - phi (b + c phi),  u = (K_t/(R J)) Vcc alpha, b = K_t^2/(R J), c = kappa C_L / J,
 * so that one RK4 step costs a few multiplies and no call (the observer runs
 * for every rotor every period). Inline here for mixer_step's per-rotor pass. */
typedef struct { float ku, b, c; } rotor_quad_t;
static inline rotor_quad_t rotor_quad(const model_params_f *mp, float vcc_v)
{
    rotor_quad_t q;
    q.ku = mp->kt_over_r * mp->inv_j * vcc_v;
    q.b = mp->kt_over_r * mp->k_t * mp->inv_j;
    q.c = mp->kappa_m * mp->c_lift * mp->inv_j;
    return q;
}

/* classical RK4 on phi' = u - phi (b + c phi), u held over the step; >= 0 */
static inline float rotor_rk4(const rotor_quad_t *q, float u, float p, float h)
{
    float hh = 0.5f * h;
    float k1 = u - p * (q->b + q->c * p);
    float p2 = p + hh * k1;
    float k2 = u - p2 * (q->b + q->c * p2);
    float p3 = p + hh * k2;
    float k3 = u - p3 * (q->b + q->c * p3);
    float p4 = p + h * k3;
    float k4 = u - p4 * (q->b + q->c * p4);
    float next = p + h * (1.0f / 6.0f) * (k1 + 2.0f * (k2 + k3) + k4);
    return next > 0.0f ? next : 0.0f; /* the ESC is unidirectional: phi >= 0 */
}

/* One rotor of rotor_observer_predict (q = rotor_quad at the valid vcc): the
 * speed after dt_s from phi under duty (clamped to [0, 1], NaN as 0). */
static inline float rotor_observer_step_f(const rotor_quad_t *q, float phi_rad_s, float duty, float dt_s)
{
    float d = duty > 1.0f ? 1.0f : (duty >= 0.0f ? duty : 0.0f); /* NaN -> 0 */
    return rotor_rk4(q, q->ku * d, phi_rad_s, dt_s);
}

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
