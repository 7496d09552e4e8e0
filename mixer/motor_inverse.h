/* mixer/motor_inverse.h - motor inversion, float32: wanted rotor thrust -> ESC duty
 * through the loaded motor model, battery- and lag-compensated.
 *
 *     phi_t = sqrt(f / C_L)                                      seed Eq. 7
 *     Vcc alpha = K_t phi_t + (R/K_t) kappa C_L phi_t^2          loaded steady state
 *               + (R/K_t) J phi'_wanted                          lag compensation
 *     phi'_wanted = (phi_t - phi_est) / T,   T = max(lag_time_s, dt_s)
 *
 * The first two terms are the model's rotor_duty_for_speed_f (DESIGN.md
 * section 3: the steady state of J phi' = (K_t/R)(Vcc alpha - K_t phi) -
 * kappa C_L phi^2); dividing by the measured Vcc is the battery compensation.
 * The third term adds the torque J phi'_wanted that accelerates the rotor: the
 * speed error then decays with the time constant tau T / (tau + T) instead of
 * the open-loop tau = J / (K_t^2/R + 2 kappa C_L phi) (20-70 ms). T is a
 * documented parameter: MOTOR_LAG_TIME_DEFAULT_S, never shorter than one
 * control period (a shorter T would overshoot in discrete time). The result is
 * limited to [duty_min, duty_max]: saturation is the limit of the lag term.
 * In steady state phi_est = phi_t, the lag term vanishes and the duty is
 * exactly the one that holds the wanted thrust. */
#ifndef MIXER_MOTOR_INVERSE_H
#define MIXER_MOTOR_INVERSE_H

#include <stdint.h>
#include "model/model.h"

#define MOTOR_LAG_TIME_DEFAULT_S 0.002f /* T: 2 ms, about a tenth of a typical tau */

enum { MOTOR_SAT_LOW = 1, MOTOR_SAT_HIGH = 2 }; /* which duty limit clipped the command */

typedef struct {
    float duty_min;     /* ESC duty range, airframe keys duty_min / duty_max */
    float duty_max;
    float lag_time_s;   /* T; <= 0 switches the lag compensation off */
} motor_inverse_cfg_t;

/* Speed whose thrust is f: sqrt(f / C_L); 0 for f <= 0 or NaN. */
float motor_speed_for_thrust_f(const model_params_f *mp, float thrust_n);

/* Duty for a wanted thrust (N) at the measured vcc_v (<= 0 or NaN: nominal).
 * phi_est_rad_s is the rotor's present speed (NaN or < 0: unknown, no lag
 * term); dt_s the control period. Writes the target speed to *phi_target_rad_s
 * and MOTOR_SAT_* flags to *sat (either may be NULL). */
float motor_inverse_duty_f(const model_params_f *mp, const motor_inverse_cfg_t *cfg, float thrust_n,
                           float phi_est_rad_s, float vcc_v, float dt_s, float *phi_target_rad_s,
                           int *sat);

/* The same for n rotors at once, as mixer_step needs it: vcc, dt and the
 * per-airframe factors (1/C_L, 1/Vcc, R J / (K_t T)) are worked out once, not
 * per rotor, and no division or finiteness call is left in the loop. Rotors of
 * skip_mask get thrust 0, target speed 0, duty 0 and no flag. Same results as
 * motor_inverse_duty_f rotor by rotor, up to float rounding. phi_est_rad_s
 * may be NULL (no lag term). Returns the mask of rotors whose duty was clipped. */
uint32_t motor_inverse_duties_f(const model_params_f *mp, const motor_inverse_cfg_t *cfg, int n,
                                const float *thrust_n, const float *phi_est_rad_s, float vcc_v,
                                float dt_s, uint32_t skip_mask, float *duty, float *phi_target_rad_s);

/* motor_inverse_duties_f split for a caller that runs it rotor by rotor in
 * a loop of its own (mixer_step: inversion, ESC value and observer in one
 * pass): the factors worked out once per period at vcc_v and dt_s
 * (have_phi_est: a speed estimate will be passed, so the lag term is on),
 * then one rotor, inline. Same numbers as motor_inverse_duties_f. */
typedef struct {
    float inv_vcc, inv_cl;   /* 1/Vcc, 1/C_L */
    float k_lag;             /* R J / (K_t T); 0: no lag term */
    float kt, load;          /* K_t, (R/K_t) kappa C_L */
    float duty_min, duty_max;
} motor_inverse_k_t;

void motor_inverse_factors_f(const model_params_f *mp, const motor_inverse_cfg_t *cfg, int have_phi_est,
                             float vcc_v, float dt_s, motor_inverse_k_t *k);

#define MOTOR_FLT_BIG 3.40282347e38f /* FLT_MAX: x <= MOTOR_FLT_BIG is false for +inf and NaN */

/* Duty for thrust f_n, speed estimate phi_est (read only when k->k_lag != 0;
 * < 0 or not finite: no lag term); *phi_t the target speed, *clipped 1 when
 * the duty range clipped it. */
static inline float motor_inverse_step_f(const motor_inverse_k_t *k, float f_n, float phi_est, float *phi_t,
                                         int *clipped)
{
    float p = 0.0f;
    if (f_n > 0.0f) {                          /* also NaN */
        p = fm_sqrtf(f_n * k->inv_cl);
        if (!(p <= MOTOR_FLT_BIG)) p = 0.0f;   /* +inf thrust: none, not full */
    }
    float v = p * (k->kt + k->load * p);
    if (k->k_lag != 0.0f && phi_est >= 0.0f && phi_est <= MOTOR_FLT_BIG) v += k->k_lag * (p - phi_est);
    float d = v * k->inv_vcc;
    int c = 0;
    if (d < k->duty_min) { d = k->duty_min; c = 1; }
    if (d > k->duty_max) { d = k->duty_max; c = 1; }
    *phi_t = p;
    *clipped = c;
    return d;
}

#endif
