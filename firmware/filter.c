/* firmware/filter.c - biquad low-pass and notch (filter.h). */
#include "firmware/filter.h"

#include <string.h>
#include "model/fmath.h"

static void identity(filter_biquad_t *c)
{
    c->b0 = c->k = c->a2 = 0.0f;
}

static int in_range(float f_hz, float fs_hz)
{
    /* false for NaN too */
    return f_hz > 0.0f && fs_hz > 0.0f && f_hz <= FILTER_MAX_FRACTION * fs_hz;
}

/* 1 - cos w0 without the cancellation at small w0: sin^2 / (1 + cos) */
static float one_minus_cos(float s, float c) { return c > 0.0f ? s * s / (1.0f + c) : 1.0f - c; }

int filter_lpf_coeffs(filter_biquad_t *c, float cutoff_hz, float fs_hz)
{
    if (!in_range(cutoff_hz, fs_hz)) {
        identity(c);
        return 0;
    }
    /* cookbook LPF, Q = 1/sqrt(2), alpha = sin w0 / (2 Q): b0 = (1 - cos w0) / (2 a0),
     * a2 = (1 - alpha) / a0, k = 1 + a1 + a2 = 2 (1 - cos w0) / a0 = 4 b0 */
    float s, co;
    fm_sincosf(2.0f * FM_PI_F * cutoff_hz / fs_hz, &s, &co);
    const float alpha = s * 0.70710678f;
    const float inv_a0 = 1.0f / (1.0f + alpha);
    c->k = 2.0f * one_minus_cos(s, co) * inv_a0;
    c->b0 = 0.25f * c->k;
    c->a2 = (1.0f - alpha) * inv_a0;
    return 1;
}

void filter_notch_coeffs_sc(filter_biquad_t *c, float sin_w0, float cos_w0, float q)
{
    /* cookbook notch: b0 = 1 / a0, b1 = a1 = -2 cos w0 / a0, a2 = (1 - alpha) / a0,
     * alpha = sin w0 / (2 Q); k = 2 b0 + b1 = 2 (1 - cos w0) / a0 */
    const float alpha = sin_w0 / (2.0f * q);
    const float inv_a0 = 1.0f / (1.0f + alpha);
    c->b0 = inv_a0;
    c->k = 2.0f * one_minus_cos(sin_w0, cos_w0) * inv_a0;
    c->a2 = (1.0f - alpha) * inv_a0;
}

int filter_notch_coeffs(filter_biquad_t *c, float centre_hz, float q, float fs_hz)
{
    if (!in_range(centre_hz, fs_hz) || !(q > 0.0f)) {
        identity(c);
        return 0;
    }
    float s, co;
    fm_sincosf(2.0f * FM_PI_F * centre_hz / fs_hz, &s, &co);
    filter_notch_coeffs_sc(c, s, co, q);
    return 1;
}

float filter_biquad_step(const filter_biquad_t *c, float *x1, float *x2, float *y1, float *y2, float *e, float x)
{
    /* y1 + d, with the part of d that the addition rounded off carried to the
     * next sample (Fast2Sum: exact while |d| <= |y1|, which holds but for the
     * first samples of a step): increments below half an ulp of y, which a
     * low cutoff makes (k (x1 - y1) with k ~ 1e-3), add up instead of being
     * lost (a dead band of 1e-4 of the value otherwise) */
    const float d = c->a2 * (*y1 - *y2) + c->b0 * (x - 2.0f * *x1 + *x2) + c->k * (*x1 - *y1) + *e;
    const float y = *y1 + d;
    *e = d - (y - *y1);
    *x2 = *x1;
    *x1 = x;
    *y2 = *y1;
    *y1 = y;
    return y;
}

void filter_state3_reset(filter_state3_t *s) { memset(s, 0, sizeof *s); }

/* all three finite: one test of the OR of the exponent bits (inline: the
 * loop calls this for every filter of a chain) */
static inline int finite3(const float v[3])
{
    uint32_t b[3];
    memcpy(b, v, sizeof b);
    return ((b[0] & 0x7f800000u) != 0x7f800000u) & ((b[1] & 0x7f800000u) != 0x7f800000u) &
           ((b[2] & 0x7f800000u) != 0x7f800000u);
}

/* v through c (on) or through unchanged with the state following (off) */
static int apply3(const filter_biquad_t *c, filter_state3_t *s, float v[3], int on)
{
    if (!finite3(v)) {
        s->primed = 0;
        return 1;
    }
    if (!s->primed || !on) {
        /* at rest at v (DC gain 1: y = x), or the identity's history */
        for (int k = 0; k < 3; k++) {
            s->x2[k] = s->primed ? s->x1[k] : v[k];
            s->y2[k] = s->primed ? s->y1[k] : v[k];
            s->x1[k] = s->y1[k] = v[k];
            s->e[k] = 0.0f;
        }
        s->primed = 1;
        return 0;
    }
    float y[3];
    for (int k = 0; k < 3; k++) y[k] = filter_biquad_step(c, &s->x1[k], &s->x2[k], &s->y1[k], &s->y2[k], &s->e[k], v[k]);
    if (!finite3(y)) {
        s->primed = 0;
        return 1;
    }
    v[0] = y[0];
    v[1] = y[1];
    v[2] = y[2];
    return 0;
}

void filter_lpf3_init(filter_lpf3_t *f, float cutoff_hz, float fs_hz)
{
    memset(f, 0, sizeof *f);
    f->on = (uint8_t)filter_lpf_coeffs(&f->c, cutoff_hz, fs_hz);
}

int filter_lpf3_apply(filter_lpf3_t *f, float v[3]) { return apply3(&f->c, &f->s, v, f->on); }

void filter_notch3_init(filter_notch3_t *f)
{
    memset(f, 0, sizeof *f);
    identity(&f->c);
}

void filter_notch3_off(filter_notch3_t *f)
{
    f->on = 0;
    f->centre_hz = 0.0f;
}

void filter_notch3_set_sc(filter_notch3_t *f, float centre_hz, float sin_w0, float cos_w0, float q)
{
    filter_notch_coeffs_sc(&f->c, sin_w0, cos_w0, q);
    f->centre_hz = centre_hz;
    f->on = 1;
}

void filter_notch3_set(filter_notch3_t *f, float centre_hz, float q, float fs_hz, float min_hz)
{
    if (!(centre_hz >= min_hz) || !filter_notch_coeffs(&f->c, centre_hz, q, fs_hz)) {
        filter_notch3_off(f);
        return;
    }
    f->centre_hz = centre_hz;
    f->on = 1;
}

int filter_notch3_apply(filter_notch3_t *f, float v[3]) { return apply3(&f->c, &f->s, v, f->on); }

void filter_notch3_run(filter_notch3_t *f, float v[3])
{
    filter_state3_t *s = &f->s;
    if (!s->primed || !f->on) {
        (void)apply3(&f->c, s, v, 0);
        return;
    }
    /* without the carried rounding: a notch's k = 2 (1 - cos w0) / a0 is not
     * small enough for its dead band to matter (k > 4e-3 above 60 Hz at 8 kHz:
     * under 1.5e-5 of the value), and a chain of sixteen saves the work */
    const float b0 = f->c.b0, k1 = f->c.k, a2 = f->c.a2;
    for (int k = 0; k < 3; k++) {
        const float x = v[k], x1 = s->x1[k], x2 = s->x2[k], y1 = s->y1[k], y2 = s->y2[k];
        const float y = y1 + (a2 * (y1 - y2) + b0 * (x - 2.0f * x1 + x2) + k1 * (x1 - y1));
        s->x2[k] = x1;
        s->x1[k] = x;
        s->y2[k] = y1;
        s->y1[k] = y;
        v[k] = y;
    }
}
