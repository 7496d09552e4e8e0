/* mixer/rotor_observer.c - rotor-speed observer, float32 (rotor_observer.h). */
#include "mixer/rotor_observer.h"

static inline int finite_f(float x) { return x - x == 0.0f; } /* inf - inf, NaN - NaN: NaN */

float rotor_predict_f(const model_params_f *mp, float phi_rad_s, float duty, float vcc_v,
                      float dt_s)
{
    rotor_quad_t q = rotor_quad(mp, vcc_v);
    return rotor_rk4(&q, q.ku * duty, phi_rad_s, dt_s);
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
    if (!(vcc_v > 0.0f) || !finite_f(vcc_v)) vcc_v = mp->vcc_v;
    if (!(dt_s > 0.0f) || !finite_f(dt_s)) return;
    rotor_quad_t q = rotor_quad(mp, vcc_v);
    for (int i = 0; i < ob->n_rotors; i++) ob->phi_rad_s[i] = rotor_observer_step_f(&q, ob->phi_rad_s[i], duty[i], dt_s);
}

void rotor_observer_correct(rotor_observer_t *ob, const float *phi_meas_rad_s, uint32_t valid_mask)
{
    const float gain = ob->gain; /* a local: the float stores below would make it reload */
    const int n = ob->n_rotors;
    uint32_t measured = 0;
    for (int i = 0; i < n; i++) {
        if (!(valid_mask & (1u << i))) continue;
        float m = phi_meas_rad_s[i];
        if (!(m >= 0.0f) || !finite_f(m)) continue;
        float r = m - ob->phi_rad_s[i];
        ob->residual_rad_s[i] = r;
        ob->phi_rad_s[i] += gain * r;
        measured |= 1u << i;
    }
    ob->measured_mask = measured;
}
