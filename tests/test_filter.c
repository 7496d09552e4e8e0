/* tests/test_filter.c - firmware/filter.c against the analog prototypes.
 *
 * Truth: the frequency response of the bilinear transform (prewarped at the
 * cutoff / centre) of 1 / (s^2 + sqrt(2) s + 1) and (s^2 + 1) / (s^2 + s/Q + 1),
 * evaluated in double complex at s = j tan(w/2) / tan(w0/2) - a formula of
 * its own, not the coefficients filter.c computes. The float filters are
 * measured by running a sine through them and correlating a whole number of
 * cycles of the output with sin and cos. */
#include <complex.h>
#include <math.h>
#include <stdint.h>
#include "firmware/filter.h"
#include "tests/harness.h"

static const double PI = 3.14159265358979323846;

static double complex h_lpf(double f, double fc, double fs)
{
    double complex s = I * tan(PI * f / fs) / tan(PI * fc / fs);
    return 1.0 / (s * s + sqrt(2.0) * s + 1.0);
}

static double complex h_notch(double f, double f0, double q, double fs)
{
    double complex s = I * tan(PI * f / fs) / tan(PI * f0 / fs);
    return (s * s + 1.0) / (s * s + s / q + 1.0);
}

/* gain and phase of the filter at f (fs / f * m an integer over `win` samples) */
typedef struct { double gain, phase; } resp_t;

static resp_t measure3(int is_notch, filter_lpf3_t *lp, filter_notch3_t *nt, double f, double fs, int settle, int win)
{
    double si = 0, co = 0;
    for (int n = 0; n < settle + win; n++) {
        double ph = 2 * PI * f * (double)n / fs;
        float v[3] = {(float)sin(ph), (float)(0.5 * sin(ph)), 0.0f};
        if (is_notch) filter_notch3_apply(nt, v);
        else filter_lpf3_apply(lp, v);
        if (n >= settle) {
            si += (double)v[0] * sin(ph);
            co += (double)v[0] * cos(ph);
        }
    }
    si *= 2.0 / win;
    co *= 2.0 / win;
    resp_t r = {sqrt(si * si + co * co), atan2(co, si)};
    return r;
}

static double wrap(double a)
{
    while (a > PI) a -= 2 * PI;
    while (a < -PI) a += 2 * PI;
    return a;
}

TEST(lowpass_gain_and_phase_match_the_butterworth_prototype)
{
    const double rates[] = {1000, 8000};
    const double cutoffs[] = {200, 40, 150};
    const double freqs[] = {5, 20, 40, 100, 150, 200, 300, 400, 440};
    for (int r = 0; r < 2; r++)
        for (int c = 0; c < 3; c++)
            for (int k = 0; k < 9; k++) {
                double fs = rates[r], fc = cutoffs[c], f = freqs[k];
                filter_lpf3_t lp;
                filter_lpf3_init(&lp, (float)fc, (float)fs);
                CHECK(lp.on);
                resp_t m = measure3(0, &lp, NULL, f, fs, (int)fs, (int)fs);
                double complex h = h_lpf(f, fc, fs);
                CHECK_NEAR(m.gain, cabs(h), 2e-5 + 2e-4 * cabs(h));
                if (cabs(h) > 0.01) CHECK_NEAR(wrap(m.phase - carg(h)), 0.0, 1e-3);
            }
}

TEST(notch_gain_and_phase_match_the_prototype)
{
    const double fs = 1000, q = 3;
    const double centres[] = {80, 150, 250, 400};
    const double freqs[] = {10, 50, 100, 140, 150, 160, 200, 300, 420};
    for (int c = 0; c < 4; c++)
        for (int k = 0; k < 9; k++) {
            filter_notch3_t nt;
            filter_notch3_init(&nt);
            filter_notch3_set(&nt, (float)centres[c], (float)q, (float)fs, 60.0f);
            CHECK(nt.on);
            resp_t m = measure3(1, NULL, &nt, freqs[k], fs, 4000, 1000);
            double complex h = h_notch(freqs[k], centres[c], q, fs);
            CHECK_NEAR(m.gain, cabs(h), 2e-5 + 2e-4 * cabs(h));
            if (cabs(h) > 0.05) CHECK_NEAR(wrap(m.phase - carg(h)), 0.0, 1e-3);
        }
}

TEST(a_notch_removes_its_centre_by_more_than_30_db)
{
    const double fs[] = {1000, 2000, 4000, 8000};
    for (int r = 0; r < 4; r++) {
        const double f0[] = {70, 180, 333, 0.4 * fs[r]};
        for (int c = 0; c < 4; c++) {
            filter_notch3_t nt;
            filter_notch3_init(&nt);
            filter_notch3_set(&nt, (float)f0[c], 3.0f, (float)fs[r], 60.0f);
            /* a whole number of cycles of f0 is not needed for the peak */
            double peak = 0;
            for (int n = 0; n < (int)(3 * fs[r]); n++) {
                float v[3] = {(float)sin(2 * PI * f0[c] * n / fs[r]), 0, 0};
                filter_notch3_apply(&nt, v);
                if (n > (int)(2 * fs[r]) && fabs(v[0]) > peak) peak = fabs(v[0]);
            }
            CHECK(20 * log10(peak) < -30.0, "fs %g f0 %g: %.1f dB", fs[r], f0[c], 20 * log10(peak));
        }
    }
}

TEST(dc_gain_is_one)
{
    filter_lpf3_t lp;
    filter_notch3_t nt;
    filter_lpf3_init(&lp, 30.0f, 8000.0f);
    filter_notch3_init(&nt);
    filter_notch3_set(&nt, 100.0f, 3.0f, 1000.0f, 60.0f);
    float a[3] = {0, 0, 0}, b[3] = {0, 0, 0};
    filter_lpf3_apply(&lp, a); /* start at rest at 0, then a step */
    filter_notch3_apply(&nt, b);
    for (int n = 0; n < 20000; n++) {
        float x[3] = {3.7f, -9.80665f, 1e-3f}, y[3] = {3.7f, -9.80665f, 1e-3f};
        filter_lpf3_apply(&lp, x);
        filter_notch3_apply(&nt, y);
        if (n == 19999) {
            CHECK_REL(x[0], 3.7, 1e-6);
            CHECK_REL(x[1], -9.80665, 1e-6);
            CHECK_REL(y[0], 3.7, 1e-6);
            CHECK_REL(y[1], -9.80665, 1e-6);
            CHECK_REL(y[2], 1e-3, 1e-5);
        }
    }
}

TEST(bad_settings_give_a_pass_through)
{
    filter_lpf3_t lp;
    filter_lpf3_init(&lp, 0.0f, 1000.0f);
    CHECK(!lp.on);
    filter_lpf3_init(&lp, 460.0f, 1000.0f);
    CHECK(!lp.on);
    filter_lpf3_init(&lp, (float)NAN, 1000.0f);
    CHECK(!lp.on);
    filter_notch3_t nt;
    filter_notch3_init(&nt);
    filter_notch3_set(&nt, 50.0f, 3.0f, 1000.0f, 60.0f); /* below the minimum */
    CHECK(!nt.on);
    filter_notch3_set(&nt, 480.0f, 3.0f, 1000.0f, 60.0f); /* too near Nyquist */
    CHECK(!nt.on);
    uint32_t seed = 1;
    for (int n = 0; n < 100; n++) {
        seed = seed * 1664525u + 1013904223u;
        float x = (float)(seed >> 8) * 1e-6f - 8.0f;
        float a[3] = {x, -x, 2 * x}, b[3] = {x, -x, 2 * x};
        filter_lpf3_apply(&lp, a);
        filter_notch3_apply(&nt, b);
        CHECK(a[0] == x && a[1] == -x && a[2] == 2 * x);
        CHECK(b[0] == x && b[1] == -x && b[2] == 2 * x);
    }
}

/* a notch that follows a sweeping tone: bounded, and the tone stays removed */
TEST(a_sweeping_notch_stays_stable_and_tracks)
{
    const double fs = 1000;
    filter_notch3_t nt;
    filter_notch3_init(&nt);
    double ph = 0, peak_late = 0, peak_all = 0;
    const int N = 4000;
    for (int n = 0; n < N; n++) {
        /* 60 -> 400 Hz and back, a rotor spinning up and down (~170 Hz/s) */
        double u = (double)n / N;
        double f = 60 + 340 * (u < 0.5 ? 2 * u : 2 * (1 - u));
        filter_notch3_set(&nt, (float)f, 3.0f, (float)fs, 50.0f);
        ph += 2 * PI * f / fs;
        float v[3] = {(float)sin(ph), (float)cos(ph), 0.25f};
        filter_notch3_apply(&nt, v);
        CHECK(fabsf(v[0]) < 2.0f && fabsf(v[1]) < 2.0f, "n %d: %g %g", n, v[0], v[1]);
        if (fabs(v[0]) > peak_all) peak_all = fabs(v[0]);
        if (n > 200 && fabs(v[0]) > peak_late) peak_late = fabs(v[0]);
        if (n == N - 1) CHECK_NEAR(v[2], 0.25, 1e-4);
    }
    CHECK(peak_late < 0.1, "the swept tone got through: %g", peak_late);
    /* rotor speed steps: the centre ramps 80 <-> 400 Hz within 20 ms and dwells
     * 80 ms, under a broadband input of amplitude 2: the output stays bounded */
    uint32_t seed = 7;
    filter_notch3_init(&nt);
    for (int n = 0; n < 20000; n++) {
        int k = n % 200;
        double u = k < 20 ? k / 20.0 : (k < 100 ? 1.0 : (k < 120 ? 1.0 - (k - 100) / 20.0 : 0.0));
        filter_notch3_set(&nt, (float)(80 + 320 * u), 3.0f, 1000.0f, 60.0f);
        seed = seed * 1664525u + 1013904223u;
        float noise = (float)(seed >> 8) / 16777216.0f * 2.0f - 1.0f;
        float v[3] = {(float)sin(0.37 * n) + noise, 1.0f, -1.0f};
        filter_notch3_apply(&nt, v);
        CHECK(fabsf(v[0]) < 4.0f && fabsf(v[1]) < 4.0f, "n %d: %g %g", n, v[0], v[1]);
    }
}

TEST(nan_passes_through_once_then_the_filter_restarts)
{
    filter_lpf3_t lp;
    filter_notch3_t nt;
    filter_lpf3_init(&lp, 100.0f, 1000.0f);
    filter_notch3_init(&nt);
    filter_notch3_set(&nt, 150.0f, 3.0f, 1000.0f, 60.0f);
    for (int n = 0; n < 50; n++) {
        float a[3] = {(float)sin(n), 1, 2}, b[3] = {(float)sin(n), 1, 2};
        CHECK(filter_lpf3_apply(&lp, a) == 0);
        CHECK(filter_notch3_apply(&nt, b) == 0);
    }
    float a[3] = {0, (float)NAN, 0}, b[3] = {(float)INFINITY, 0, 0};
    CHECK(filter_lpf3_apply(&lp, a) == 1);
    CHECK(filter_notch3_apply(&nt, b) == 1);
    CHECK(isnan(a[1]) && isinf(b[0]), "the bad value reaches the sensor checks");
    /* the next finite sample restarts at rest there: no NaN forever, no transient */
    for (int n = 0; n < 100; n++) {
        float x[3] = {5, -5, 0.5f}, y[3] = {5, -5, 0.5f};
        CHECK(filter_lpf3_apply(&lp, x) == 0);
        CHECK(filter_notch3_apply(&nt, y) == 0);
        CHECK_NEAR(x[0], 5.0, 1e-5);
        CHECK_NEAR(x[1], -5.0, 1e-5);
        CHECK_NEAR(y[0], 5.0, 1e-5);
        CHECK_NEAR(y[2], 0.5, 1e-5);
    }
}

TEST(harmonic_coefficients_from_the_double_angle_match_direct_ones)
{
    /* the loop makes the 2nd harmonic's notch from sin/cos of the first */
    for (double f = 60; f < 220; f += 7.3) {
        double w = 2 * PI * f / 1000;
        filter_biquad_t a, b;
        float s = (float)sin(w), c = (float)cos(w);
        filter_notch_coeffs_sc(&a, 2 * s * c, 1 - 2 * s * s, 3.0f);
        filter_notch_coeffs(&b, (float)(2 * f), 3.0f, 1000.0f);
        CHECK_NEAR(a.b0, b.b0, 2e-6);
        CHECK_REL(a.k, b.k, 2e-6);
        CHECK_NEAR(a.a2, b.a2, 2e-6);
    }
}

/* the unchecked chain stage (filter_notch3_run) is the same filter as apply */
TEST(a_notch_run_matches_apply)
{
    filter_notch3_t a, b;
    filter_notch3_init(&a);
    filter_notch3_init(&b);
    filter_notch3_set(&a, 120.0f, 5.0f, 8000.0f, 60.0f);
    filter_notch3_set(&b, 120.0f, 5.0f, 8000.0f, 60.0f);
    double worst = 0;
    for (int n = 0; n < 16000; n++) {
        float x = (float)(sin(2 * PI * 37.0 * n / 8000) + 0.5 * sin(2 * PI * 120.0 * n / 8000) + 0.2);
        float u[3] = {x, -x, 2 * x}, v[3] = {x, -x, 2 * x};
        filter_notch3_apply(&a, u);
        filter_notch3_run(&b, v);
        for (int k = 0; k < 3; k++)
            if (fabs((double)u[k] - v[k]) > worst) worst = fabs((double)u[k] - v[k]);
    }
    CHECK(worst < 1e-5, "run and apply differ by %g", worst);
}

int main(void)
{
    RUN(a_notch_run_matches_apply);
    RUN(lowpass_gain_and_phase_match_the_butterworth_prototype);
    RUN(notch_gain_and_phase_match_the_prototype);
    RUN(a_notch_removes_its_centre_by_more_than_30_db);
    RUN(dc_gain_is_one);
    RUN(bad_settings_give_a_pass_through);
    RUN(a_sweeping_notch_stays_stable_and_tracks);
    RUN(nan_passes_through_once_then_the_filter_restarts);
    RUN(harmonic_coefficients_from_the_double_angle_match_direct_ones);
    TEST_MAIN_END();
}
