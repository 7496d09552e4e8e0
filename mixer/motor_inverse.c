/* mixer/motor_inverse.c - thrust -> duty through the loaded motor model (motor_inverse.h). */
#include "mixer/motor_inverse.h"

float motor_speed_for_thrust_f(const model_params_f *mp, float thrust_n)
{
    if (!(thrust_n > 0.0f)) return 0.0f; /* also NaN */
    return fm_sqrtf(thrust_n / mp->c_lift);
}

float motor_inverse_duty_f(const model_params_f *mp, const motor_inverse_cfg_t *cfg, float thrust_n,
                           float phi_est_rad_s, float vcc_v, float dt_s, float *phi_target_rad_s,
                           int *sat)
{
    if (!(vcc_v > 0.0f) || !fm_isfinitef(vcc_v)) vcc_v = mp->vcc_v;
    float phi_t = motor_speed_for_thrust_f(mp, thrust_n);
    if (!fm_isfinitef(phi_t)) phi_t = 0.0f; /* +inf thrust: treated as none, not as full */
    float duty = rotor_duty_for_speed_f(mp, phi_t, vcc_v);
    if (cfg->lag_time_s > 0.0f && phi_est_rad_s >= 0.0f && fm_isfinitef(phi_est_rad_s)) {
        float t = cfg->lag_time_s;
        if (dt_s > t && fm_isfinitef(dt_s)) t = dt_s;
        float accel = (phi_t - phi_est_rad_s) / t;                     /* phi'_wanted */
        duty += mp->r_motor_ohm / mp->k_t * mp->j_rotor_kg_m2 * accel / vcc_v;
    }
    int s = 0;
    if (duty < cfg->duty_min) { duty = cfg->duty_min; s = MOTOR_SAT_LOW; }
    if (duty > cfg->duty_max) { duty = cfg->duty_max; s = MOTOR_SAT_HIGH; }
    if (phi_target_rad_s) *phi_target_rad_s = phi_t;
    if (sat) *sat = s;
    return duty;
}
