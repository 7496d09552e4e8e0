/* firmware/filter.h - float32 biquad filters for the IMU: a 2nd-order
 * Butterworth low-pass and a notch whose centre may move every period.
 *
 * Both are the bilinear transform of an analog prototype, prewarped at the
 * cutoff / centre (R. Bristow-Johnson, "Cookbook formulae for audio EQ biquad
 * filter coefficients"): low-pass 1 / (s^2 + sqrt(2) s + 1), notch
 * (s^2 + 1) / (s^2 + s/Q + 1), s in units of the prewarped frequency. They run
 * in direct form I (the state is the last two inputs and outputs), which stays
 * well behaved when the coefficients change between samples (a notch following
 * a rotor). Both have a symmetric numerator and DC gain 1, so
 *   H(z) = (b0 + b1 z^-1 + b0 z^-2) / (1 + a1 z^-1 + a2 z^-2), k = 1 + a1 + a2 = 2 b0 + b1,
 * and the recursion is computed as
 *   y = y1 + a2 (y1 - y2) + b0 (x - 2 x1 + x2) + k (x1 - y1):
 * every term is small in steady state, so a low cutoff (k ~ 1e-3 at 30 Hz and
 * 8 kHz) does not magnify the rounding of big products by 1 / k as the plain
 * form does (1e-4 of the value at DC in float32); and it is 4 products, not 5.
 * What the addition y1 + d rounds off is carried into the next sample, so
 * increments below half an ulp add up (no dead band around the steady state).
 * A non-finite input (or output) resets the filter: that sample passes through
 * unchanged (so the sensor checks downstream still see the NaN) and the next
 * finite one restarts it at rest at its value, with no transient. */
#ifndef FIRMWARE_FILTER_H
#define FIRMWARE_FILTER_H

#include <stdint.h>

#define FILTER_HARMONICS_MAX 2
#define FILTER_MAX_FRACTION 0.45f /* a cutoff / centre above this share of the rate is off */

typedef struct {
    float b0, k, a2;             /* see above: b1 = k - 2 b0, a1 = k - 1 - a2 */
} filter_biquad_t;

typedef struct {                 /* direct form I state of three axes */
    float x1[3], x2[3], y1[3], y2[3];
    float e[3];                  /* what the last y = y1 + d rounded off (carried) */
    uint8_t primed;              /* 0: the next sample restarts the filter at rest */
} filter_state3_t;

typedef struct {                 /* low-pass on a 3-vector */
    filter_biquad_t c;
    filter_state3_t s;
    uint8_t on;                  /* 0: pass-through (cutoff 0 or above FILTER_MAX_FRACTION fs) */
} filter_lpf3_t;

typedef struct {                 /* notch on a 3-vector, centre set each period */
    filter_biquad_t c;
    filter_state3_t s;
    float centre_hz;             /* of the coefficients in c (0: off) */
    uint8_t on;
} filter_notch3_t;

/* Coefficients. Bad arguments (cutoff <= 0, above FILTER_MAX_FRACTION fs, NaN)
 * return 0 (the filter is then off: a pass-through); else 1. */
int filter_lpf_coeffs(filter_biquad_t *c, float cutoff_hz, float fs_hz);
int filter_notch_coeffs(filter_biquad_t *c, float centre_hz, float q, float fs_hz);
/* The notch from sin and cos of w0 = 2 pi centre / fs (no trigonometry: for
 * harmonics from the fundamental's by the double-angle formulas). */
void filter_notch_coeffs_sc(filter_biquad_t *c, float sin_w0, float cos_w0, float q);

/* One sample of one axis (direct form I); the state arrays are the axis'. */
float filter_biquad_step(const filter_biquad_t *c, float *x1, float *x2, float *y1, float *y2, float *e, float x);

void filter_lpf3_init(filter_lpf3_t *f, float cutoff_hz, float fs_hz);
/* Filter v in place. Returns 1 if it reset (a non-finite value), else 0. */
int filter_lpf3_apply(filter_lpf3_t *f, float v[3]);

void filter_notch3_init(filter_notch3_t *f);
/* Move the centre (0 or below min_hz, or above FILTER_MAX_FRACTION fs: off; the
 * state keeps following the signal meanwhile, so turning on is smooth). */
void filter_notch3_set(filter_notch3_t *f, float centre_hz, float q, float fs_hz, float min_hz);
/* filter_notch3_set with sin/cos of w0 given (the caller checked the range): on. */
void filter_notch3_set_sc(filter_notch3_t *f, float centre_hz, float sin_w0, float cos_w0, float q);
void filter_notch3_off(filter_notch3_t *f);
int filter_notch3_apply(filter_notch3_t *f, float v[3]);
/* filter_notch3_apply without the checks, for a chain whose caller checks
 * its input and output (finite in: the caller resets every stage on a bad
 * output, as apply would have), and without the carried rounding (a notch's
 * k is not small: its dead band stays under 1.5e-5 of the value above 60 Hz
 * at 8 kHz). */
void filter_notch3_run(filter_notch3_t *f, float v[3]);

/* Forget the past: the next sample restarts at rest. */
void filter_state3_reset(filter_state3_t *s);

#endif
