/* mixer/rotor_observer.c - rotor-speed observer, float32 (rotor_observer.h). */
#include "mixer/rotor_observer.h"

static inline int finite_f(float x) { return x - x == 0.0f; } /* inf - inf, NaN - NaN: NaN */

/* rotor_accel_rad_s2_f (seed Eq. 15 row 5) written as a quadratic in phi:
 *   phi' = (K_t/R)(Vcc alpha - K_t phi)/J - kappa C_L phi^2 / J
 *        = u - phi (b + c phi),  u = (K_t/(R J)) Vcc alpha, b = K_t^2/(R J), c = kappa C_L / J,
 * so that one RK4 step costs a few multiplies and no call (the observer runs
 * for every rotor every period). */
typedef struct { float ku, b, c; } rotor_quad_t;

static rotor_quad_t rotor_quad(const model_params_f *mp, float vcc_v)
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
    for (int i = 0; i < ob->n_rotors; i++) {
        float d = duty[i];
        d = d > 1.0f ? 1.0f : (d >= 0.0f ? d : 0.0f); /* NaN -> 0 */
        ob->phi_rad_s[i] = rotor_rk4(&q, q.ku * d, ob->phi_rad_s[i], dt_s);
    }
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
