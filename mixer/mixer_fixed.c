/* mixer/mixer_fixed.c - the mixer's per-period path in integers (mixer_fixed.h):
 * bounds, allocation fast path, motor inversion and rotor observer in Q formats;
 * floats only where values enter and leave. */
#include "mixer/mixer_fixed.h"

#include <string.h>

#define DUTY_INV_F (1.0f / 32768.0f)   /* Q_DUTY_FRAC = 15 */
#define I32_LIM_F 2147483520.0f        /* the largest float below 2^31 */

_Static_assert(Q_DUTY_FRAC == 15, "DUTY_INV_F assumes Q1.15 duties");
_Static_assert((-3 >> 1) == -2, "arithmetic right shift of negative integers needed");

/* float -> int32 rounded half away from zero, saturated; NaN -> 0 */
static int32_t q_round(float x)
{
    if (!(x == x)) return 0;
    if (x >= I32_LIM_F) return INT32_MAX;
    if (x <= -I32_LIM_F) return -INT32_MAX;
    return (int32_t)(x >= 0.0f ? x + 0.5f : x - 0.5f);
}

/* 2^e as a float, e in 0..62 (exact) */
static float pow2f(int e)
{
    float s = 1.0f;
    for (int b = 0; b < e; b++) s *= 2.0f;
    return s;
}

/* a positive factor as mult / 2^shift, mult a 31-bit mantissa in [2^30, 2^31),
 * shift in 1..62 (so that x mult, x < 2^31, stays in uint64) */
static int mult_shift(float factor, uint32_t *mult, int *shift)
{
    int s = 0;
    if (!(factor > 0.0f) || !(factor < 1e30f)) return -1;
    while (factor < 1073741824.0f && s < 62) { factor *= 2.0f; s++; }
    while (factor >= 2147483520.0f && s > 1) { factor *= 0.5f; s--; }
    if (!(factor >= 1073741824.0f && factor < 2147483520.0f) || s < 1) return -1;
    *mult = (uint32_t)factor;
    *shift = s;
    return 0;
}

static int32_t apply_ms(int32_t x, uint32_t mult, int shift, uint64_t add)
{
    if (x <= 0) return 0;
    uint64_t r = ((uint64_t)x * mult + add) >> shift;
    return r > (uint64_t)INT32_MAX ? INT32_MAX : (int32_t)r;
}

int mixer_fx_prepare(mixer_fx_t *fx, const mixer_t *mx, float dt_s)
{
    memset(fx, 0, sizeof *fx);
    const model_params_f *mp = &mx->mp;
    const int n = mx->n_rotors;
    if (n < 1 || n > AR_FIXED_MAX_ROTORS) return -1;
    if (mx->rate_bounds) return -1; /* per-rotor reachable bounds: the float path only */
    if (motor_inv_fx_init(&fx->inv, mp, mx->inv.duty_min, mx->inv.duty_max, mx->inv.lag_time_s, dt_s) != 0)
        return -1;
    /* F: the most fraction bits with n rotors at 4 f_ref below 2^30 N */
    const float f_sum = 4.0f * (float)n * fx->inv.f_ref_n;
    int F = 28;
    while (F > 8 && !(f_sum * pow2f(F) < 1073741824.0f)) F--;
    if (!(f_sum * pow2f(F) < 1073741824.0f)) return -1;
    fx->f_frac = F;
    fx->f_one = pow2f(F);
    fx->f_lsb = 1.0f / fx->f_one;
    if (alloc_fixed_from_float_q(&fx->al, &mx->al[mx->prio], F) != 0) return -1;
    if (rotor_obs_fx_init(&fx->obs, mp, &fx->inv, dt_s, mx->obs.gain, 14) != 0) return -1;
    const float b_one = pow2f(Q_B_FRAC);
    for (int k = 0; k < ALLOC_AXES; k++)
        for (int i = 0; i < n; i++) {
            float b = mx->B[k][i];
            if (!(b > -8.0f && b < 8.0f)) return -1;
            fx->B_q[k][i] = q_round(b * b_one);
        }
    /* Q28 of f_ref <-> newtons in Q F */
    if (mult_shift(fx->inv.f_ref_n * pow2f(F) / pow2f(Q_THRUST_FRAC), &fx->n_of_t_mult, &fx->n_of_t_shift) ||
        mult_shift(pow2f(Q_THRUST_FRAC) / (fx->inv.f_ref_n * pow2f(F)), &fx->t_of_n_mult, &fx->t_of_n_shift))
        return -1;
    const float speed_one = pow2f(Q_SPEED_FRAC);
    fx->rad_s_per_q = fx->inv.phi_ref_rad_s / speed_one;
    fx->q_per_rad_s = speed_one / fx->inv.phi_ref_rad_s;
    fx->n_per_thrust_q = fx->inv.f_ref_n / pow2f(Q_THRUST_FRAC);
    for (int i = 0; i < n; i++) {
        int32_t p = q_round(mx->obs.phi_rad_s[i] * fx->q_per_rad_s);
        fx->obs.phi_q[i] = p > 0 ? p : 0;
    }
    fx->ready = 1;
    return 0;
}

/* the float copy of the fixed estimates that callers read (mixer_t.obs) */
static void mirror_phi(mixer_t *mx, const mixer_fx_t *fx)
{
    const float k = fx->rad_s_per_q;
    for (int i = 0; i < fx->obs.n_rotors; i++) mx->obs.phi_rad_s[i] = (float)fx->obs.phi_q[i] * k;
}

/* rail voltage as the float path reads it: not positive or not finite -> nominal */
static void vcc_fx(const mixer_fx_t *fx, float vcc_v, motor_fx_vcc_t *v)
{
    int32_t q = (vcc_v > 0.0f && vcc_v - vcc_v == 0.0f) ? motor_fx_vcc_q(vcc_v) : 0;
    motor_fx_vcc(&fx->inv, q, v);
}

/* Q_THRUST_FRAC -> newtons in Q F, rounded down (round_up: up) */
static int32_t n_of_thrust_q(const mixer_fx_t *fx, int32_t f_q, int round_up)
{
    uint64_t add = round_up ? ((uint64_t)1 << fx->n_of_t_shift) - 1u : 0u;
    return apply_ms(f_q, fx->n_of_t_mult, fx->n_of_t_shift, add);
}

/* newtons in Q F -> Q_THRUST_FRAC, rounded to nearest */
static int32_t thrust_q_of_n(const mixer_fx_t *fx, int32_t f_n)
{
    return apply_ms(f_n, fx->t_of_n_mult, fx->t_of_n_shift, (uint64_t)1 << (fx->t_of_n_shift - 1));
}

int mixer_fx_step(mixer_t *mx, mixer_fx_t *fx, const mixer_input_t *in, mixer_output_t *out)
{
    const int n = mx->n_rotors;
    memset(out, 0, sizeof *out);
    memcpy(out->wrench_wanted, in->wrench, sizeof out->wrench_wanted);
    uint32_t failed = in->failed_mask & ((1u << n) - 1u);
    motor_fx_vcc_t v;
    vcc_fx(fx, in->vcc_v, &v);
    int32_t duty_q[AR_MAX_ROTORS];
    memset(duty_q, 0, sizeof duty_q);

    if (!in->armed) {
        mixer_esc_outputs(mx, out, 0xffffffffu);
        memcpy(out->wrench_unmet, in->wrench, sizeof out->wrench_unmet);
        rotor_obs_fx_predict(&fx->obs, &v, duty_q);
        mirror_phi(mx, fx);
        out->alloc_status = ALLOC_OK;
        return ALLOC_OK;
    }

    /* 1. bounds: steady thrust at the duty range, the same for every rotor */
    int32_t lo_q = n_of_thrust_q(fx, motor_inv_fx_thrust_of_duty(&fx->inv, &v, fx->inv.duty_min_q), 1);
    int32_t hi_q = n_of_thrust_q(fx, motor_inv_fx_thrust_of_duty(&fx->inv, &v, fx->inv.duty_max_q), 0);
    if (lo_q > hi_q) lo_q = hi_q;
    int32_t fmin_q[AR_MAX_ROTORS], fmax_q[AR_MAX_ROTORS], f_q[AR_MAX_ROTORS];
    for (int i = 0; i < n; i++) {
        int off = (failed >> i) & 1u;
        fmin_q[i] = off ? 0 : lo_q;
        fmax_q[i] = off ? 0 : hi_q;
        out->thrust_min_n[i] = (float)fmin_q[i] * fx->f_lsb;
        out->thrust_max_n[i] = (float)fmax_q[i] * fx->f_lsb;
    }

    /* 2. allocation: the fast path in integers; a clamped demand, or one
     * that is not finite or beyond the format (|v| 2^F >= 2^30), goes to the float solver */
    int32_t v_q[ALLOC_AXES];
    int bad = 0;
    for (int k = 0; k < ALLOC_AXES; k++) {
        float w = in->wrench[k] * fx->f_one;
        if (!(w > -1073741824.0f && w < 1073741824.0f)) bad = 1; /* also NaN */
        v_q[k] = q_round(w);
    }
    uint32_t clamped = bad ? 1u : alloc_fixed_fast(&fx->al, v_q, fmin_q, fmax_q, f_q);
    if (clamped) {
        alloc_result_t res;
        out->alloc_status = alloc_solve_bounded(&mx->al[mx->prio], in->wrench, out->thrust_min_n, out->thrust_max_n,
                                                mx->al_realtime ? ALLOC_RT_MAX_ITER : 0,
                                                mx->al_realtime ? ALLOC_RT_COUNT_FACTOR : 0, &res);
        for (int i = 0; i < n; i++) {
            int32_t f = q_round(res.f_n[i] * fx->f_one);
            f_q[i] = f < fmin_q[i] ? fmin_q[i] : (f > fmax_q[i] ? fmax_q[i] : f);
        }
        memcpy(out->wrench_achieved, res.wrench, sizeof out->wrench_achieved);
        memcpy(out->wrench_unmet, res.unmet, sizeof out->wrench_unmet);
        out->at_min_mask = res.at_min;
        out->at_max_mask = res.at_max;
        out->sat_axes = res.sat_axes;
    } else {
        alloc_reset(&mx->al[mx->prio]); /* its warm start is stale now: the next saturated call starts from the fast path */
        out->alloc_status = ALLOC_OK;
        for (int k = 0; k < ALLOC_AXES; k++) {
            int64_t acc = 0;
            for (int i = 0; i < n; i++) acc += (int64_t)fx->B_q[k][i] * f_q[i];
            int64_t w_q = (acc + ((int64_t)1 << (Q_B_FRAC - 1))) >> Q_B_FRAC;
            out->wrench_achieved[k] = (float)w_q * fx->f_lsb;
            out->wrench_unmet[k] = in->wrench[k] - out->wrench_achieved[k];
        }
    }

    /* 3. motor inversion on the fixed observer's speeds (or the caller's) */
    const float *phi_in = in->phi_est_rad_s;
    uint32_t sat_mask = 0;
    for (int i = 0; i < n; i++) {
        if (failed & (1u << i)) continue; /* thrust, duty, speed 0 */
        out->thrust_n[i] = (float)f_q[i] * fx->f_lsb;
        int32_t pe = fx->obs.phi_q[i];
        if (phi_in) pe = (phi_in[i] >= 0.0f && phi_in[i] - phi_in[i] == 0.0f) ? q_round(phi_in[i] * fx->q_per_rad_s) : -1;
        int32_t phi_t = 0;
        int sat = 0;
        duty_q[i] = motor_inv_fx_duty(&fx->inv, &v, thrust_q_of_n(fx, f_q[i]), pe, &phi_t, &sat);
        if (sat) sat_mask |= 1u << i;
        out->duty[i] = (float)duty_q[i] * DUTY_INV_F;
        out->speed_rad_s[i] = (float)phi_t * fx->rad_s_per_q;
    }
    out->duty_sat_mask = sat_mask;

    /* 4. ESC values of those duties, 5. the observer over the period */
    mixer_esc_outputs(mx, out, failed);
    rotor_obs_fx_predict(&fx->obs, &v, duty_q);
    mirror_phi(mx, fx);
    return out->alloc_status;
}

void mixer_fx_observe(mixer_t *mx, mixer_fx_t *fx, const float *phi_meas_rad_s, uint32_t valid_mask)
{
    int32_t m_q[AR_MAX_ROTORS];
    const int n = fx->obs.n_rotors;
    for (int i = 0; i < AR_MAX_ROTORS; i++) {
        float m = (i < n && (valid_mask & (1u << i))) ? phi_meas_rad_s[i] : -1.0f;
        m_q[i] = (m >= 0.0f && m - m == 0.0f) ? q_round(m * fx->q_per_rad_s) : -1; /* < 0: ignored */
    }
    rotor_obs_fx_correct(&fx->obs, m_q, valid_mask);
    const float k = fx->rad_s_per_q;
    for (int i = 0; i < n; i++)
        if (fx->obs.measured_mask & (1u << i)) mx->obs.residual_rad_s[i] = (float)fx->obs.residual_q[i] * k;
    mx->obs.measured_mask = fx->obs.measured_mask;
    mirror_phi(mx, fx);
}

void mixer_fx_advance(mixer_t *mx, mixer_fx_t *fx, const float *duty, float vcc_v, float dt_s)
{
    (void)dt_s; /* the fixed observer's period is the one given to mixer_fx_prepare */
    motor_fx_vcc_t v;
    vcc_fx(fx, vcc_v, &v);
    int32_t duty_q[AR_MAX_ROTORS];
    for (int i = 0; i < fx->obs.n_rotors; i++) duty_q[i] = q_round(duty[i] * 32768.0f); /* NaN -> 0 */
    rotor_obs_fx_predict(&fx->obs, &v, duty_q);
    mirror_phi(mx, fx);
}

const mixer_backend_t mixer_backend_fixed = {"fixed", mixer_fx_prepare, mixer_fx_step, mixer_fx_observe,
                                             mixer_fx_advance};
