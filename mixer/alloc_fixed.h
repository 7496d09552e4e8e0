/* mixer/alloc_fixed.h - fixed-point hot path of the allocator, for MCUs without an FPU.
 *
 * It is the fast path of alloc_solve in integers: f = clamp(f0 + M v) with M
 * the weighted pseudo-inverse and f0 the secondary offset precomputed by
 * alloc_configure (float, done once, soft-float is fine there). It is the exact
 * optimum whenever no rotor is clamped (mask 0); a clamped result is feasible
 * but only the clamped pseudo-inverse (no active-set iterations).
 *
 * Q formats (Qm.n: n fractional bits, two's complement int32):
 *   v_q16[6]       Q16.16  wanted wrench, N and N m (LSB 1.5e-5, range +-32768)
 *   f_q16, bounds  Q16.16  rotor thrust, N
 *   f0_q16         Q16.16  N
 *   M_q            Q(31-m_frac).m_frac, m_frac chosen per matrix so that
 *                  |M_q| < 2^28: a sum of 6 products |M_q v_q| < 2^28 2^31 stays
 *                  inside int64 (6 * 2^59 < 2^63)
 * Accumulation is exact in int64; one rounding (half away from zero) back to
 * Q16.16, then a saturating add of f0 and the clamp.
 *
 * Error bound against the exact value of the float expression f0 + M v (with
 * v = v_q16 / 2^16 exactly), before the clamp (which cannot increase it):
 *   |f_q16 / 2^16 - (f0 + M v)_i| <= 2^-(m_frac+1) sum_k |v_k|  (M rounding)
 *                                  + 2^-17                     (f0 rounding)
 *                                  + 2^-17                     (final rounding)
 * e.g. m_frac = 22 for |M| < 64 and |v| sums < 100: 1.2e-5 + 1.5e-5 N.
 *
 * Other formats: the arithmetic only needs v, f, f0 and the bounds in one
 * and the same Q(31-q).q. alloc_fixed_from_float_q quantises f0 for any q
 * (the mixer picks q per airframe, so that a nano quad's milli-newton
 * thrusts and micro-newton-metre torques keep their resolution: with Q16.16
 * a 1.5e-5 N m yaw step is already ~1e-3 of its rotors' thrust); the bound
 * above then reads with 2^-(q+1) for 2^-17. */
#ifndef MIXER_ALLOC_FIXED_H
#define MIXER_ALLOC_FIXED_H

#include <stdint.h>
#include "mixer/alloc.h"

typedef struct {
    int n;
    int m_frac;                               /* fractional bits of M_q */
    int q_frac;                               /* fractional bits of v, f, f0 (16: Q16.16) */
    int32_t M_q[AR_FIXED_MAX_ROTORS][ALLOC_AXES];
    int32_t f0_q16[AR_FIXED_MAX_ROTORS];
} alloc_fixed_t;

/* Quantise the fast path of a configured float allocator. Returns 0, or -1
 * when al is not configured, has more than AR_FIXED_MAX_ROTORS rotors
 * (model/config.h) or f0 does not fit Q16.16. */
int alloc_fixed_from_float(alloc_fixed_t *fx, const alloc_t *al);

/* The same for v, f and the bounds in Q(31-q_frac).q_frac, q_frac in 0..30. */
int alloc_fixed_from_float_q(alloc_fixed_t *fx, const alloc_t *al, int q_frac);

/* f = clamp(f0 + M v) in Q16.16. Returns the mask of rotors that were clamped
 * (0: the exact unbounded optimum fits, as alloc_solve's fast path). */
uint32_t alloc_fixed_fast(const alloc_fixed_t *fx, const int32_t v_q16[ALLOC_AXES],
                          const int32_t *f_min_q16, const int32_t *f_max_q16, int32_t *f_q16);

#endif
