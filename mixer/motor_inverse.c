/* mixer/motor_inverse.c - thrust -> duty through the loaded motor model (motor_inverse.h). */
#include "mixer/motor_inverse.h"

/* finite without a call: x - x is 0 for a finite x, NaN for inf and NaN */
static inline int finite_f(float x) { return x - x == 0.0f; }

float motor_speed_for_thrust_f(const model_params_f *mp, float thrust_n)
{
    if (!(thrust_n > 0.0f)) return 0.0f; /* also NaN */
    return fm_sqrtf(thrust_n / mp->c_lift);
}

float motor_inverse_duty_f(const model_params_f *mp, const motor_inverse_cfg_t *cfg, float thrust_n,
                           float phi_est_rad_s, float vcc_v, float dt_s, float *phi_target_rad_s,
                           int *sat)
{
    if (!(vcc_v > 0.0f) || !finite_f(vcc_v)) vcc_v = mp->vcc_v;
    float phi_t = motor_speed_for_thrust_f(mp, thrust_n);
    if (!finite_f(phi_t)) phi_t = 0.0f; /* +inf thrust: treated as none, not as full */
    float duty = rotor_duty_for_speed_f(mp, phi_t, vcc_v);
    if (cfg->lag_time_s > 0.0f && phi_est_rad_s >= 0.0f && finite_f(phi_est_rad_s)) {
        float t = cfg->lag_time_s;
        if (dt_s > t && finite_f(dt_s)) t = dt_s;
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

void motor_inverse_factors_f(const model_params_f *mp, const motor_inverse_cfg_t *cfg, int have_phi_est,
                             float vcc_v, float dt_s, motor_inverse_k_t *k)
{
    if (!(vcc_v > 0.0f) || !finite_f(vcc_v)) vcc_v = mp->vcc_v;
    k->inv_vcc = 1.0f / vcc_v;
    k->inv_cl = 1.0f / mp->c_lift;
    /* Vcc alpha = phi (K_t + a phi) + (R J / K_t) (phi_t - phi_est) / T */
    k->k_lag = 0.0f;
    if (cfg->lag_time_s > 0.0f && have_phi_est) {
        float t = cfg->lag_time_s;
        if (dt_s > t && finite_f(dt_s)) t = dt_s;
        k->k_lag = mp->r_motor_ohm / mp->k_t * mp->j_rotor_kg_m2 / t;
    }
    k->kt = mp->k_t;
    k->load = mp->load_coef;
    k->duty_min = cfg->duty_min;
    k->duty_max = cfg->duty_max;
}

uint32_t motor_inverse_duties_f(const model_params_f *mp, const motor_inverse_cfg_t *cfg, int n,
                                const float *thrust_n, const float *phi_est_rad_s, float vcc_v,
                                float dt_s, uint32_t skip_mask, float *duty, float *phi_target_rad_s)
{
    motor_inverse_k_t k;
    motor_inverse_factors_f(mp, cfg, phi_est_rad_s != 0, vcc_v, dt_s, &k);
    uint32_t sat = 0;
    for (int i = 0; i < n; i++) {
        if (skip_mask & (1u << i)) { duty[i] = 0.0f; phi_target_rad_s[i] = 0.0f; continue; }
        int clipped;
        duty[i] = motor_inverse_step_f(&k, thrust_n[i], k.k_lag != 0.0f ? phi_est_rad_s[i] : -1.0f,
                                       &phi_target_rad_s[i], &clipped);
        if (clipped) sat |= 1u << i;
    }
    return sat;
}
