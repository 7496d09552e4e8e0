/* mixer/motor_inverse_fixed.h - motor inversion in fixed point (no FPU in the
 * hot path: integer ops only), the same equations as motor_inverse.h:
 *
 *     phi_t = sqrt(f / C_L)
 *     Vcc alpha = K_t phi_t + (R/K_t) kappa C_L phi_t^2 + (R/K_t) J (phi_t - phi_est) / T
 *
 * Per-airframe scaling makes one set of Q formats fit every vehicle, from a
 * nano quad (C_L ~ 1e-8, 4 V) to a big octo (C_L ~ 1e-4, 50 V): speeds are
 * carried relative to phi_ref, the steady speed at full duty and nominal Vcc,
 * thrusts relative to f_ref = C_L phi_ref^2, voltages relative to the nominal
 * Vcc. In those units the loaded steady state reads
 *
 *     (Vcc/Vnom) alpha = k1 phi_n + k2 phi_n^2 + k3 (phi_t_n - phi_est_n)
 *     k1 = K_t phi_ref / Vnom,  k2 = (R/K_t) kappa C_L phi_ref^2 / Vnom  (k1 + k2 = 1)
 *     k3 = (R/K_t) J phi_ref / (T Vnom)
 *
 * and phi_t_n = sqrt(f_n). motor_inv_fx_init computes the constants once, in
 * float, from model_params_f (the only float code here); everything else is
 * int32/int64 arithmetic with round-to-nearest shifts. Float <-> Q helpers at
 * the end are for init, tests and host tools, not the hot path.
 *
 * Q formats (Qm.n: m integer bits including the sign, n = *_FRAC fraction bits): */
#ifndef MIXER_MOTOR_INVERSE_FIXED_H
#define MIXER_MOTOR_INVERSE_FIXED_H

#include <stdint.h>
#include "model/model.h"

#define Q_SPEED_FRAC 28    /* phi / phi_ref,  Q4.28 int32, [0, 8) */
#define Q_THRUST_FRAC 28   /* f / f_ref,      Q4.28 int32, [0, 8) */
#define Q_VCC_FRAC 20      /* rail voltage in volts, Q12.20 int32 (measured input), nominal < 500 V */
#define Q_VRATIO_FRAC 28   /* Vcc / Vnom and Vnom / Vcc, Q4.28 int32, clamped to [1/4, 4] */
#define Q_DUTY_FRAC 15     /* duty, Q1.15 in int32: 1.0 = 32768 */
#define Q_K12_FRAC 28      /* k1, k2: Q4.28 int32 */
#define Q_K3_FRAC 20       /* k3: Q12.20 int32, at most 2047 */

#define Q_ONE(frac) ((int32_t)1 << (frac))

/* Per-airframe constants of the fixed-point motor code (from motor_inv_fx_init). */
typedef struct {
    float phi_ref_rad_s;   /* steady speed at duty 1, nominal Vcc (scale, init/tests only) */
    float f_ref_n;         /* C_L phi_ref^2 (scale, init/tests only) */
    int32_t vnom_q;        /* nominal Vcc, Q_VCC_FRAC */
    int32_t k1_q;          /* K_t phi_ref / Vnom, Q_K12_FRAC */
    int32_t k2_q;          /* (R/K_t) kappa C_L phi_ref^2 / Vnom, Q_K12_FRAC */
    int32_t k3_q;          /* (R/K_t) J phi_ref / (T Vnom), Q_K3_FRAC; 0 = no lag compensation */
    int32_t duty_min_q;    /* Q_DUTY_FRAC */
    int32_t duty_max_q;    /* Q_DUTY_FRAC */
    uint32_t n16_mult;     /* Q16.16 newtons -> Q_THRUST_FRAC: (f * n16_mult) >> n16_shift */
    int n16_shift;
} motor_inv_fx_t;

/* The measured rail voltage in the two forms the hot path needs; made once
 * per control step by motor_fx_vcc (one division), shared by all rotors and
 * by the fixed-point observer. */
typedef struct {
    int32_t v_n_q;         /* Vcc / Vnom, Q_VRATIO_FRAC */
    int32_t inv_v_n_q;     /* Vnom / Vcc, Q_VRATIO_FRAC */
} motor_fx_vcc_t;

/* Constants for an airframe's motor, a duty range and a lag time T (T <= 0:
 * no lag compensation; T is raised to dt_s, the control period, if shorter).
 * Returns 0, or -1 when the motor is outside what the formats hold (k3 > 2047,
 * Vnom >= 500 V): then *c is left untouched. */
int motor_inv_fx_init(motor_inv_fx_t *c, const model_params_f *mp, float duty_min, float duty_max,
                      float lag_time_s, float dt_s);

/* Vcc (Q_VCC_FRAC volts) -> ratios; vcc_q <= 0 means "not measured": nominal. */
void motor_fx_vcc(const motor_inv_fx_t *c, int32_t vcc_q, motor_fx_vcc_t *v);

/* sqrt of a 64-bit unsigned integer, rounded down (bit by bit, no division). */
uint32_t motor_fx_isqrt64(uint64_t x);

/* Target speed of a thrust: sqrt(f_n), Q_SPEED_FRAC; f_n <= 0 gives 0. */
int32_t motor_inv_fx_speed(int32_t thrust_q);

/* Duty (Q_DUTY_FRAC) for a wanted thrust (Q_THRUST_FRAC). phi_est_q < 0 means
 * unknown (no lag term). *phi_target_q and *sat (MOTOR_SAT_* of motor_inverse.h)
 * may be NULL. */
int32_t motor_inv_fx_duty(const motor_inv_fx_t *c, const motor_fx_vcc_t *v, int32_t thrust_q,
                          int32_t phi_est_q, int32_t *phi_target_q, int *sat);

/* Steady thrust (Q_THRUST_FRAC) at a duty (Q_DUTY_FRAC): the fixed-point thrust
 * bound, root of (Vcc/Vnom) alpha = k1 phi_n + k2 phi_n^2, squared. */
int32_t motor_inv_fx_thrust_of_duty(const motor_inv_fx_t *c, const motor_fx_vcc_t *v, int32_t duty_q);

/* Thrust in newtons, Q16.16 (the allocator's fixed path, alloc_fixed.h) ->
 * Q_THRUST_FRAC, one multiply and shift. Q16.16 steps of 1.5e-5 N are coarse
 * for a nano quad near zero thrust (duty ~ sqrt(f)): see test_motor_inverse. */
int32_t motor_fx_thrust_q_of_n_q16(const motor_inv_fx_t *c, int32_t f_n_q16);

/* Float <-> Q conversions (init, tests, host tools; they use the FPU). */
int32_t motor_fx_thrust_q(const motor_inv_fx_t *c, float thrust_n);
int32_t motor_fx_speed_q(const motor_inv_fx_t *c, float phi_rad_s);
int32_t motor_fx_vcc_q(float vcc_v);
float motor_fx_duty_f(int32_t duty_q);
float motor_fx_speed_f(const motor_inv_fx_t *c, int32_t phi_q);
float motor_fx_thrust_f(const motor_inv_fx_t *c, int32_t thrust_q);

#endif
