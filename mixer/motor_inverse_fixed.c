/* mixer/motor_inverse_fixed.c - fixed-point motor inversion (motor_inverse_fixed.h).
 * Only motor_inv_fx_init and the float <-> Q helpers touch floats. */
#include "mixer/motor_inverse_fixed.h"
#include "mixer/motor_inverse.h"

/* Signed right shifts below round toward -inf on every compiler we use (GCC,
 * Clang, arm-none-eabi-gcc); C11 leaves it to the implementation, so check. */
_Static_assert((-3 >> 1) == -2, "arithmetic right shift of negative integers needed");

/* x / 2^s rounded to nearest (ties up) */
static inline int64_t rshr(int64_t x, int s) { return (x + ((int64_t)1 << (s - 1))) >> s; }

static inline int64_t clamp64(int64_t x, int64_t lo, int64_t hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

/* float -> Q with round to nearest, saturated to [0, INT32_MAX] (NaN -> 0). */
static int32_t q_of_float_pos(float x, int frac)
{
    float s = x * (float)((int64_t)1 << frac);
    if (!(s > 0.0f)) return 0;
    if (s >= 2147483520.0f) return INT32_MAX; /* the largest float below 2^31 */
    return (int32_t)(s + 0.5f);
}

uint32_t motor_fx_isqrt64(uint64_t x)
{
    uint64_t rem = x, res = 0, bit = (uint64_t)1 << 62;
    while (bit > rem) bit >>= 2;
    while (bit) {
        if (rem >= res + bit) {
            rem -= res + bit;
            res = (res >> 1) + bit;
        } else {
            res >>= 1;
        }
        bit >>= 2;
    }
    /* rem = x - res^2; x >= (res + 1/2)^2 exactly when rem > res: round up */
    if (rem > res) res++;
    return (uint32_t)res;
}

int motor_inv_fx_init(motor_inv_fx_t *c, const model_params_f *mp, float duty_min, float duty_max,
                      float lag_time_s, float dt_s)
{
    float vnom = mp->vcc_v;
    float phi_ref = rotor_speed_steady_rad_s_f(mp, 1.0f, vnom);
    if (!(phi_ref > 0.0f) || !(vnom > 0.0f) || !(vnom < 500.0f)) return -1;
    float a = mp->r_motor_ohm / mp->k_t * mp->kappa_m * mp->c_lift; /* (R/K_t) kappa C_L */
    float k1 = mp->k_t * phi_ref / vnom;
    float k2 = a * phi_ref * phi_ref / vnom;
    float k3 = 0.0f;
    if (lag_time_s > 0.0f) {
        float t = lag_time_s > dt_s ? lag_time_s : dt_s;
        k3 = mp->r_motor_ohm / mp->k_t * mp->j_rotor_kg_m2 * phi_ref / (t * vnom);
        if (!(k3 < 2047.0f)) return -1;
    }
    motor_inv_fx_t n;
    n.phi_ref_rad_s = phi_ref;
    n.f_ref_n = mp->c_lift * phi_ref * phi_ref;
    n.vnom_q = q_of_float_pos(vnom, Q_VCC_FRAC);
    n.k1_q = q_of_float_pos(k1, Q_K12_FRAC);
    n.k2_q = q_of_float_pos(k2, Q_K12_FRAC);
    n.k3_q = q_of_float_pos(k3, Q_K3_FRAC);
    n.duty_min_q = q_of_float_pos(duty_min, Q_DUTY_FRAC);
    n.duty_max_q = q_of_float_pos(duty_max, Q_DUTY_FRAC);
    if (n.duty_max_q > Q_ONE(Q_DUTY_FRAC)) n.duty_max_q = Q_ONE(Q_DUTY_FRAC);
    if (n.duty_min_q > n.duty_max_q) n.duty_min_q = n.duty_max_q;
    if (n.vnom_q <= 0 || n.k1_q <= 0) return -1;
    /* Q16.16 N -> Q28 of f_ref: scale 2^12 / f_ref as a 31-bit mantissa and a shift */
    float scale = 4096.0f / n.f_ref_n;
    int shift = 30;  /* factor = scale 2^(30 - shift), scale brought into [1, 2) */
    while (scale >= 2.0f && shift > 1) { scale *= 0.5f; shift--; }
    while (scale < 1.0f && shift < 62) { scale *= 2.0f; shift++; }
    if (!(scale >= 1.0f && scale < 2.0f)) return -1;
    n.n16_mult = (uint32_t)(scale * 1073741824.0f); /* 2^30: < 2^31 */
    n.n16_shift = shift;
    *c = n;
    return 0;
}

void motor_fx_vcc(const motor_inv_fx_t *c, int32_t vcc_q, motor_fx_vcc_t *v)
{
    int64_t vn = c->vnom_q;
    int64_t vc = vcc_q > 0 ? vcc_q : vn;
    vc = clamp64(vc, (vn + 2) / 4, 4 * vn); /* ratios stay in [1/4, 4] */
    v->v_n_q = (int32_t)(((vc << Q_VRATIO_FRAC) + vn / 2) / vn);
    v->inv_v_n_q = (int32_t)(((vn << Q_VRATIO_FRAC) + vc / 2) / vc);
}

int32_t motor_inv_fx_speed(int32_t thrust_q)
{
    if (thrust_q <= 0) return 0;
    /* sqrt(f 2^28 2^28) = sqrt(f) 2^28: Q_THRUST_FRAC + Q_SPEED_FRAC = 2 * 28 */
    return (int32_t)motor_fx_isqrt64((uint64_t)thrust_q << Q_SPEED_FRAC);
}

int32_t motor_inv_fx_duty(const motor_inv_fx_t *c, const motor_fx_vcc_t *v, int32_t thrust_q,
                          int32_t phi_est_q, int32_t *phi_target_q, int *sat)
{
    int32_t phi_t = motor_inv_fx_speed(thrust_q);                 /* Q28, < 2^29.5 */
    int64_t phi2 = rshr((int64_t)phi_t * phi_t, Q_SPEED_FRAC);   /* Q28 */
    /* the loaded steady state, in Vnom units, Q28 */
    int64_t num = rshr((int64_t)c->k1_q * phi_t, Q_K12_FRAC) + rshr((int64_t)c->k2_q * phi2, Q_K12_FRAC);
    if (c->k3_q > 0 && phi_est_q >= 0)                            /* lag term, Q20 x Q28 -> Q28 */
        num += rshr((int64_t)c->k3_q * ((int64_t)phi_t - phi_est_q), Q_K3_FRAC);
    /* |num| <= 16 keeps num * (Vnom/Vcc <= 4) inside int64; duty saturates long before */
    num = clamp64(num, -((int64_t)1 << 32), (int64_t)1 << 32);
    int64_t duty = rshr(num * v->inv_v_n_q, Q_SPEED_FRAC + Q_VRATIO_FRAC - Q_DUTY_FRAC);
    int s = 0;
    if (duty < c->duty_min_q) { duty = c->duty_min_q; s = MOTOR_SAT_LOW; }
    if (duty > c->duty_max_q) { duty = c->duty_max_q; s = MOTOR_SAT_HIGH; }
    if (phi_target_q) *phi_target_q = phi_t;
    if (sat) *sat = s;
    return (int32_t)duty;
}

int32_t motor_inv_fx_thrust_of_duty(const motor_inv_fx_t *c, const motor_fx_vcc_t *v, int32_t duty_q)
{
    /* phi_n = 2 u / (k1 + sqrt(k1^2 + 4 k2 u)), u = (Vcc/Vnom) alpha: no cancellation */
    int64_t u = rshr((int64_t)v->v_n_q * duty_q, Q_DUTY_FRAC);     /* Q28, <= 2^30 */
    if (u <= 0) return 0;
    uint64_t disc = (uint64_t)((int64_t)c->k1_q * c->k1_q) + 4u * (uint64_t)((int64_t)c->k2_q * u);
    int64_t den = (int64_t)c->k1_q + motor_fx_isqrt64(disc);       /* Q28 */
    int64_t phi = ((2 * u << Q_SPEED_FRAC) + den / 2) / den;       /* Q28 */
    int64_t f = rshr(phi * phi, Q_SPEED_FRAC);
    return (int32_t)clamp64(f, 0, INT32_MAX);
}

int32_t motor_fx_thrust_q_of_n_q16(const motor_inv_fx_t *c, int32_t f_n_q16)
{
    if (f_n_q16 <= 0) return 0;
    uint64_t f = ((uint64_t)f_n_q16 * c->n16_mult + ((uint64_t)1 << (c->n16_shift - 1))) >> c->n16_shift;
    return f > (uint64_t)INT32_MAX ? INT32_MAX : (int32_t)f;
}

int32_t motor_fx_thrust_q(const motor_inv_fx_t *c, float thrust_n)
{
    return q_of_float_pos(thrust_n / c->f_ref_n, Q_THRUST_FRAC);
}

int32_t motor_fx_speed_q(const motor_inv_fx_t *c, float phi_rad_s)
{
    return q_of_float_pos(phi_rad_s / c->phi_ref_rad_s, Q_SPEED_FRAC);
}

int32_t motor_fx_vcc_q(float vcc_v) { return q_of_float_pos(vcc_v, Q_VCC_FRAC); }

float motor_fx_duty_f(int32_t duty_q) { return (float)duty_q / (float)Q_ONE(Q_DUTY_FRAC); }

float motor_fx_speed_f(const motor_inv_fx_t *c, int32_t phi_q)
{
    return (float)phi_q / (float)Q_ONE(Q_SPEED_FRAC) * c->phi_ref_rad_s;
}

float motor_fx_thrust_f(const motor_inv_fx_t *c, int32_t thrust_q)
{
    return (float)thrust_q / (float)Q_ONE(Q_THRUST_FRAC) * c->f_ref_n;
}
