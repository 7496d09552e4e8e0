/* mixer/alloc_fixed.c - the allocator's fast path in Q16.16 integers (formats, error
 * bound: alloc_fixed.h). */
#include "mixer/alloc_fixed.h"

#include <string.h>
#include "model/fmath.h"

/* round-to-nearest of a float to int32 (|x| < 2^31 checked by the caller) */
static int32_t round_to_i32(float x) { return (int32_t)(x >= 0.0f ? x + 0.5f : x - 0.5f); }

int alloc_fixed_from_float(alloc_fixed_t *fx, const alloc_t *al) { return alloc_fixed_from_float_q(fx, al, 16); }

int alloc_fixed_from_float_q(alloc_fixed_t *fx, const alloc_t *al, int q_frac)
{
    memset(fx, 0, sizeof *fx);
    if (!al->configured || al->n > AR_FIXED_MAX_ROTORS || q_frac < 0 || q_frac > 30) return -1;
    float mmax = 0.0f;
    for (int i = 0; i < al->n; i++)
        for (int k = 0; k < ALLOC_AXES; k++)
            if (fm_fabsf(al->M[i][k]) > mmax) mmax = fm_fabsf(al->M[i][k]);
    /* largest m_frac with mmax 2^m_frac < 2^28 */
    int m_frac = 0;
    float scaled = mmax;
    if (mmax > 0.0f) {
        while (scaled * 2.0f < 268435456.0f && m_frac < 48) { scaled *= 2.0f; m_frac++; }
        while (scaled >= 268435456.0f && m_frac > 0) { scaled *= 0.5f; m_frac--; }
        if (scaled >= 268435456.0f) return -1;
    } else {
        m_frac = 16;
    }
    float scale = 1.0f, f_scale = 1.0f;
    for (int b = 0; b < m_frac; b++) scale *= 2.0f;
    for (int b = 0; b < q_frac; b++) f_scale *= 2.0f;
    fx->n = al->n;
    fx->m_frac = m_frac;
    fx->q_frac = q_frac;
    for (int i = 0; i < al->n; i++) {
        for (int k = 0; k < ALLOC_AXES; k++) fx->M_q[i][k] = round_to_i32(al->M[i][k] * scale);
        float f0 = al->f0[i] * f_scale;
        if (!(fm_fabsf(f0) < 2147483520.0f)) return -1;
        fx->f0_q16[i] = round_to_i32(f0);
    }
    return 0;
}

static int32_t sat_i32(int64_t a)
{
    return a > INT32_MAX ? INT32_MAX : (a < INT32_MIN ? INT32_MIN : (int32_t)a);
}

uint32_t alloc_fixed_fast(const alloc_fixed_t *fx, const int32_t v_q16[ALLOC_AXES],
                          const int32_t *f_min_q16, const int32_t *f_max_q16, int32_t *f_q16)
{
    uint32_t clamped = 0;
    const int sh = fx->m_frac;
    const int64_t half = sh > 0 ? (int64_t)1 << (sh - 1) : 0;
    for (int i = 0; i < fx->n; i++) {
        int64_t acc = 0;
        for (int k = 0; k < ALLOC_AXES; k++) acc += (int64_t)fx->M_q[i][k] * v_q16[k];
        /* round half away from zero without shifting a negative number */
        int64_t q = acc >= 0 ? (acc + half) >> sh : -((-acc + half) >> sh);
        int64_t f = (int64_t)sat_i32(q) + fx->f0_q16[i];
        if (f < f_min_q16[i]) { f = f_min_q16[i]; clamped |= 1u << i; }
        else if (f > f_max_q16[i]) { f = f_max_q16[i]; clamped |= 1u << i; }
        f_q16[i] = (int32_t)f;
    }
    return clamped;
}
