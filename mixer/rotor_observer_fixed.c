/* mixer/rotor_observer_fixed.c - fixed-point rotor-speed observer (rotor_observer_fixed.h).
 * Only rotor_obs_fx_init touches floats. */
#include "mixer/rotor_observer_fixed.h"
#include "mixer/rotor_observer.h"

_Static_assert((-3 >> 1) == -2, "arithmetic right shift of negative integers needed");

static inline int64_t rshr(int64_t x, int s) { return (x + ((int64_t)1 << (s - 1))) >> s; }

static inline int32_t sat32(int64_t x)
{
    return x > INT32_MAX ? INT32_MAX : (x < INT32_MIN ? INT32_MIN : (int32_t)x);
}

int rotor_obs_fx_init(rotor_obs_fx_t *ob, const model_params_f *mp, const motor_inv_fx_t *c,
                      float dt_s, float gain, int motor_poles)
{
    float phi_ref = c->phi_ref_rad_s;
    float rj = mp->r_motor_ohm * mp->j_rotor_kg_m2;
    float g0 = mp->k_t * mp->vcc_v * dt_s / (rj * phi_ref);
    float g1 = mp->k_t * mp->k_t * dt_s / rj;
    float g2 = mp->kappa_m * mp->c_lift * phi_ref * dt_s / mp->j_rotor_kg_m2;
    float lim = 2.0f; /* a G >= 2 would mean dt beyond the motor's time constant */
    if (mp->n_rotors < 0 || mp->n_rotors > AR_FIXED_MAX_ROTORS) return -1;
    if (!(dt_s > 0.0f) || !(g0 < lim) || !(g1 < lim) || !(g2 < lim) || !(phi_ref > 0.0f)) return -1;
    if (!(gain > 0.0f && gain <= 1.0f)) gain = ROTOR_OBS_GAIN_DEFAULT;
    if (motor_poles < 2 || (motor_poles & 1)) motor_poles = 14;
    /* stored as G/6: RK4's weights 1/2, 1 and 1/6 then become x3, x6 and x1 */
    float one6 = (float)Q_ONE(Q_OBS_G_FRAC) / 6.0f;
    ob->n_rotors = mp->n_rotors;
    ob->g0_q = (int32_t)(g0 * one6 + 0.5f);
    ob->g1_q = (int32_t)(g1 * one6 + 0.5f);
    ob->g2_q = (int32_t)(g2 * one6 + 0.5f);
    ob->gain_q = (int32_t)(gain * (float)Q_ONE(Q_OBS_GAIN_FRAC) + 0.5f);
    /* phi = 2 pi / (T_e pole_pairs), T_e = period_us 1e-6 s */
    float k = 2.0f * FM_PI_F * 1e6f / ((float)(motor_poles / 2) * phi_ref) * (float)Q_ONE(Q_SPEED_FRAC);
    ob->period_to_speed_q = (k < 1.8e19f) ? (uint64_t)k : UINT64_MAX;
    ob->measured_mask = 0;
    for (int i = 0; i < AR_FIXED_MAX_ROTORS; i++) ob->phi_q[i] = ob->residual_q[i] = 0;
    return 0;
}

#define PHI_LIM ((int64_t)1 << 30) /* |phi_n| < 4: with G < 2 no product leaves int64 */

/* a sixth of the per-step increment, (G0 u - G1 p - G2 p^2) / 6 (u = v_n alpha), Q28 */
static int64_t step_incr(const rotor_obs_fx_t *ob, int64_t u, int64_t p)
{
    p = p > PHI_LIM ? PHI_LIM : (p < -PHI_LIM ? -PHI_LIM : p);
    int64_t p2 = rshr(p * p, Q_SPEED_FRAC);
    return rshr((int64_t)ob->g0_q * u - (int64_t)ob->g1_q * p - (int64_t)ob->g2_q * p2, Q_OBS_G_FRAC);
}

void rotor_obs_fx_predict(rotor_obs_fx_t *ob, const motor_fx_vcc_t *v, const int32_t *duty_q)
{
    for (int i = 0; i < ob->n_rotors; i++) {
        int32_t d = duty_q[i];
        d = d < 0 ? 0 : (d > Q_ONE(Q_DUTY_FRAC) ? Q_ONE(Q_DUTY_FRAC) : d);
        int64_t u = rshr((int64_t)v->v_n_q * d, Q_DUTY_FRAC);   /* Q28, <= 4 */
        int64_t p = ob->phi_q[i];
        /* classical RK4 with k_i / 6 carried: no division */
        int64_t k1 = step_incr(ob, u, p);
        int64_t k2 = step_incr(ob, u, p + 3 * k1);
        int64_t k3 = step_incr(ob, u, p + 3 * k2);
        int64_t k4 = step_incr(ob, u, p + 6 * k3);
        int64_t next = p + k1 + 2 * k2 + 2 * k3 + k4;
        if (next < 0) next = 0;                                  /* phi >= 0 */
        if (next > PHI_LIM) next = PHI_LIM;
        ob->phi_q[i] = (int32_t)next;
    }
}

void rotor_obs_fx_correct(rotor_obs_fx_t *ob, const int32_t *phi_meas_q, uint32_t valid_mask)
{
    ob->measured_mask = 0;
    for (int i = 0; i < ob->n_rotors; i++) {
        if (!(valid_mask & (1u << i)) || phi_meas_q[i] < 0) continue;
        int64_t r = (int64_t)phi_meas_q[i] - ob->phi_q[i];
        ob->residual_q[i] = sat32(r);
        ob->phi_q[i] = sat32(ob->phi_q[i] + rshr(r * ob->gain_q, Q_OBS_GAIN_FRAC));
        ob->measured_mask |= 1u << i;
    }
}

int32_t rotor_obs_fx_speed_of_period(const rotor_obs_fx_t *ob, uint32_t period_us)
{
    if (period_us == 0) return 0;
    uint64_t s = (ob->period_to_speed_q + period_us / 2) / period_us;
    return s > (uint64_t)INT32_MAX ? INT32_MAX : (int32_t)s;
}
