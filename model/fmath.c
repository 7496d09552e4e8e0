/* model/fmath.c - float32 kernels (see fmath.h): Cody-Waite range reduction and
 * short minimax polynomials (the published Cephes single-precision coefficients).
 * Only + - * / and sqrt, so every IEEE-754 float32 machine gives the same bits
 * when compiled with -ffp-contract=off. */
#include <stdint.h>
#include <string.h>
#include "model/fmath.h"

static const float PIO2_HI = 1.57079637050628662109375f;   /* float nearest pi/2 */
/* pi/2 in three parts with short mantissas, so that k * part is exact (Cody-Waite) */
static const float PIO2_1 = 1.5703125f;
static const float PIO2_2 = 4.837512969970703125e-4f;
static const float PIO2_3 = 7.54978995489188216e-8f;
static const float TWO_OVER_PI = 0.636619772367581343f;

static float round_half_away(float x)
{
    return (float)(int32_t)(x < 0.0f ? x - 0.5f : x + 0.5f);
}

/* sin and cos of r in [-pi/4, pi/4] */
static float sin_poly(float r)
{
    float z = r * r;
    return ((-1.9515295891e-4f * z + 8.3321608736e-3f) * z - 1.6666654611e-1f) * z * r + r;
}
static float cos_poly(float r)
{
    float z = r * r;
    float y = ((2.443315711809948e-5f * z - 1.388731625493765e-3f) * z + 4.166664568298827e-2f) * z * z;
    return y - 0.5f * z + 1.0f;
}

/* x = k pi/2 + r; returns r, quadrant k mod 4 in *q */
static float reduce(float x, int *q)
{
    float ax = fm_fabsf(x);
    /* below pi/4, k is 0 and r = x exactly (x - 0 = x): skip the work (small
     * angles, e.g. a heading correction, are the common case) */
    if (ax < 0.78f) { *q = 0; return x; }
    if (!(ax < 1.0e5f)) { *q = 0; return x != x ? x : 0.0f; } /* NaN stays NaN */
    float k = round_half_away(x * TWO_OVER_PI);
    *q = (int)((int32_t)k & 3);
    return ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
}

/* sin and cos share the reduction and both polynomials: every caller but
 * one wants the pair, and one function is smaller than two */
void fm_sincosf(float x, float *sin_x, float *cos_x)
{
    int q;
    float r = reduce(x, &q);
    float s = sin_poly(r), c = cos_poly(r);
    if (q & 1) { float t = s; s = c; c = -t; } /* + pi/2: (sin, cos) -> (cos, -sin) */
    if (q & 2) { s = -s; c = -c; }             /* + pi */
    *sin_x = s;
    *cos_x = c;
}

float fm_sinf(float x)
{
    float s, c;
    fm_sincosf(x, &s, &c);
    return s;
}

float fm_cosf(float x)
{
    float s, c;
    fm_sincosf(x, &s, &c);
    return c;
}

/* atan of x >= 0 */
static float atan_pos(float x)
{
    float y = 0.0f;
    if (x > 2.414213562373095f) {          /* tan(3 pi/8) */
        y = PIO2_HI;
        x = -1.0f / x;
    } else if (x > 0.4142135623730950f) {  /* tan(pi/8) */
        y = 0.78539818525314331f;
        x = (x - 1.0f) / (x + 1.0f);
    }
    float z = x * x;
    return y + (((8.05374449538e-2f * z - 1.38776856032e-1f) * z + 1.99777106478e-1f) * z -
                3.33329491539e-1f) * z * x + x;
}

float fm_atan2f(float y, float x)
{
    if (x != x || y != y) return x + y;
    float ax = fm_fabsf(x), ay = fm_fabsf(y);
    float a;
    if (ax == 0.0f && ay == 0.0f) a = 0.0f;
    else if (ax >= ay) a = atan_pos(ay / ax);
    else a = PIO2_HI - atan_pos(ax / ay);
    if (x < 0.0f) a = 3.14159274101257324f - a;
    return y < 0.0f ? -a : a;
}

float fm_asinf(float x)
{
    if (x != x) return x;
    float a = fm_fabsf(x);
    if (a > 1.0f) a = 1.0f;
    float z, r;
    int big = a > 0.5f;
    if (big) { z = 0.5f * (1.0f - a); r = fm_sqrtf(z); }
    else { z = a * a; r = a; }
    float p = ((((4.2163199048e-2f * z + 2.4181311049e-2f) * z + 4.5470025998e-2f) * z +
                7.4953002686e-2f) * z + 1.6666752422e-1f) * z * r + r;
    if (big) p = PIO2_HI - (p + p);
    return x < 0.0f ? -p : p;
}

float fm_expf(float x)
{
    if (x != x) return x;
    if (x > 88.0f) return __builtin_inff();
    if (x < -87.0f) return 0.0f;
    float k = round_half_away(x * 1.44269504088896341f);
    float r = (x - k * 0.693359375f) - k * -2.12194440e-4f;
    float z = r * r;
    float p = (((((1.9875691500e-4f * r + 1.3981999507e-3f) * r + 8.3334519073e-3f) * r +
                 4.1665795894e-2f) * r + 1.6666665459e-1f) * r + 5.0000001201e-1f) * z + r + 1.0f;
    /* p * 2^k, k in [-126, 127] */
    int32_t ki = (int32_t)k;
    uint32_t bits = (uint32_t)(ki + 127) << 23;
    float scale;
    memcpy(&scale, &bits, sizeof scale);
    return p * scale;
}

int fm_isfinitef(float x)
{
    uint32_t b;
    memcpy(&b, &x, sizeof b);
    return (b & 0x7f800000u) != 0x7f800000u;
}
