/* model/fmath.h - float32 math kernels of our own.
 *
 * The firmware must compute the same bits on the host (glibc) and on the
 * Cortex-M (newlib), whose libm kernels differ (DESIGN.md section 6). These are
 * plain polynomial kernels built from + - * / and sqrt only (sqrt is correctly
 * rounded by IEEE 754 on both), so with -ffp-contract=off they round alike. */
#ifndef MODEL_FMATH_H
#define MODEL_FMATH_H

#define FM_PI_F 3.14159265358979f

static inline float fm_sqrtf(float x) { return __builtin_sqrtf(x); }
static inline float fm_fabsf(float x) { return x < 0.0f ? -x : x; }
/* x limited to [lo, hi] (NaN gives hi); fm_clamp_symf: to [-m, m], the
 * in-range case with one compare (|x| <= m is false for NaN and m < 0,
 * which fm_clampf then handles) */
static inline float fm_clampf(float x, float lo, float hi) { return x < lo ? lo : (x > hi ? hi : x); }
static inline float fm_clamp_symf(float x, float m) { return __builtin_fabsf(x) <= m ? x : fm_clampf(x, -m, m); }

float fm_sinf(float x);           /* abs error < 1e-7 for abs(x) < 1e3 (the reduction is float) */
float fm_cosf(float x);
void fm_sincosf(float x, float *sin_x, float *cos_x); /* both, the same bits as the two */
float fm_atan2f(float y, float x);/* |error| < 3e-7 rad */
float fm_asinf(float x);          /* x clamped to [-1, 1] */
float fm_expf(float x);           /* relative error < 3e-7; 0 below -87, +inf above 88 */
int fm_isfinitef(float x);        /* no libc isfinite: bit test */

#endif
