/* mixer/rotor_observer.c - rotor-speed observer, float32 (rotor_observer.h). */
#include "mixer/rotor_observer.h"

float rotor_predict_f(const model_params_f *mp, float phi_rad_s, float duty, float vcc_v,
                      float dt_s)
{
    /* classical RK4 on the scalar motor ODE, duty and vcc held over the step */
    float h = dt_s, p = phi_rad_s;
    float k1 = rotor_accel_rad_s2_f(mp, p, duty, vcc_v);
    float k2 = rotor_accel_rad_s2_f(mp, p + 0.5f * h * k1, duty, vcc_v);
    float k3 = rotor_accel_rad_s2_f(mp, p + 0.5f * h * k2, duty, vcc_v);
    float k4 = rotor_accel_rad_s2_f(mp, p + h * k3, duty, vcc_v);
    float next = p + h / 6.0f * (k1 + 2.0f * k2 + 2.0f * k3 + k4);
    return next > 0.0f ? next : 0.0f; /* the ESC is unidirectional: phi >= 0 */
}

void rotor_observer_init(rotor_observer_t *ob, int n_rotors, float gain, const float *phi0_rad_s)
{
    if (n_rotors < 0) n_rotors = 0;
    if (n_rotors > AR_MAX_ROTORS) n_rotors = AR_MAX_ROTORS;
    ob->n_rotors = n_rotors;
    ob->gain = (gain > 0.0f && gain <= 1.0f) ? gain : ROTOR_OBS_GAIN_DEFAULT;
    ob->measured_mask = 0;
    for (int i = 0; i < AR_MAX_ROTORS; i++) {
        float p = (phi0_rad_s && i < n_rotors) ? phi0_rad_s[i] : 0.0f;
        ob->phi_rad_s[i] = p > 0.0f ? p : 0.0f; /* NaN -> 0 too */
        ob->residual_rad_s[i] = 0.0f;
    }
}

void rotor_observer_predict(rotor_observer_t *ob, const model_params_f *mp, const float *duty,
                            float vcc_v, float dt_s)
{
    if (!(vcc_v > 0.0f) || !fm_isfinitef(vcc_v)) vcc_v = mp->vcc_v;
    if (!(dt_s > 0.0f) || !fm_isfinitef(dt_s)) return;
    for (int i = 0; i < ob->n_rotors; i++) {
        float d = duty[i];
        d = d > 1.0f ? 1.0f : (d >= 0.0f ? d : 0.0f); /* NaN -> 0 */
        ob->phi_rad_s[i] = rotor_predict_f(mp, ob->phi_rad_s[i], d, vcc_v, dt_s);
    }
}

void rotor_observer_correct(rotor_observer_t *ob, const float *phi_meas_rad_s, uint32_t valid_mask)
{
    ob->measured_mask = 0;
    for (int i = 0; i < ob->n_rotors; i++) {
        if (!(valid_mask & (1u << i))) continue;
        float m = phi_meas_rad_s[i];
        if (!(m >= 0.0f) || !fm_isfinitef(m)) continue;
        float r = m - ob->phi_rad_s[i];
        ob->residual_rad_s[i] = r;
        ob->phi_rad_s[i] += ob->gain * r;
        ob->measured_mask |= 1u << i;
    }
}
