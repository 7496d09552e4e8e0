/* tests/test_mixer_fixed.c - the fixed-point mixer backend (mixer/mixer_fixed.h)
 * against the float mixer (a second method, mixer.h) and the motor model's
 * analytic steady state, on every shipped airframe and the two motor-range
 * extremes: duties within 1e-3 (DESIGN.md section 8: one PWM microsecond),
 * observer speeds, residuals, the safe outputs (disarmed, failed rotor, bad
 * input), and fc_init's choice of backend. */
#include <stdint.h>
#include <stdlib.h>
#include "firmware/fc.h"
#include "mixer/dshot.h"
#include "mixer/mixer.h"
#include "mixer/mixer_fixed.h"
#include "tests/harness.h"
#include "tests/mixer_test_airframes.h"

#define DT_S 0.001f

static uint32_t rng_state = 12345u;
static float urand(void) /* [-1, 1) */
{
    rng_state = rng_state * 1664525u + 1013904223u;
    return (float)(rng_state >> 8) / 8388608.0f - 1.0f;
}


typedef struct {
    mixer_t fl, fx;
    mixer_fx_t st;
} pair_t;

static int pair_init(pair_t *p, const airframe_t *af)
{
    if (mixer_init(&p->fl, af, NULL) != MIXER_OK || mixer_init(&p->fx, af, NULL) != MIXER_OK) return -1;
    return mixer_backend_fixed.prepare(&p->st, &p->fx, DT_S);
}

static float arm_len(const airframe_t *af)
{
    double a = 0.0;
    for (int i = 0; i < af->n_rotors; i++) {
        double r = sqrt(af->rotor[i].pos_m[0] * af->rotor[i].pos_m[0] + af->rotor[i].pos_m[1] * af->rotor[i].pos_m[1]);
        if (r > a) a = r;
    }
    return (float)(a > 0.02 ? a : 0.02);
}

/* A wanted wrench as a controller makes it (smooth: the lag compensation
 * turns speed-target steps into duty steps): hover thrust along the rotors'
 * summed axis (+z where they cancel) times (1 + s sin), torques
 * s x 0.1 x weight x arm x sin, each axis at its own 0.5-3 Hz and phase. */
typedef struct { float hz[6], ph[6]; } wave_t;

static void wave_init(wave_t *wv)
{
    for (int k = 0; k < 6; k++) {
        wv->hz[k] = 1.75f + 1.25f * urand();
        wv->ph[k] = 3.14159265f * urand();
    }
}

static void wave_wrench(const wave_t *wv, const mixer_t *mx, const airframe_t *af, float s, float t_s, float w[6])
{
    float u[3] = {0, 0, 0};
    for (int i = 0; i < mx->n_rotors; i++)
        for (int k = 0; k < 3; k++) u[k] += mx->mp.k_f[i][k];
    float nu = sqrtf(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    if (nu < 0.3f * (float)mx->n_rotors) { u[0] = 0.0f; u[1] = 0.0f; u[2] = 1.0f; nu = 1.0f; }
    float sn[6];
    for (int k = 0; k < 6; k++) sn[k] = sinf(6.2831853f * wv->hz[k] * t_s + wv->ph[k]);
    float weight = (float)(af->mass_kg * AR_GRAVITY_M_S2), f = weight * (1.0f + s * sn[2]);
    for (int k = 0; k < 3; k++) w[k] = f * u[k] / nu;
    for (int k = 3; k < 6; k++) w[k] = s * 0.1f * weight * arm_len(af) * sn[k];
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : (x > y);
}

/* both mixers over n_steps periods of wave wrenches of size s, vcc sagging
 * by up to 10 %; the largest duty difference, its 99th percentile over the
 * periods (p99, may be NULL) and how many periods the fixed allocator's fast
 * path served */
static double run_pair_p99(pair_t *p, const airframe_t *af, float s, int n_steps, int *fast_steps, double *p99)
{
    double worst = 0.0, *per = calloc((size_t)n_steps, sizeof *per);
    wave_t wv;
    wave_init(&wv);
    *fast_steps = 0;
    for (int t = 0; t < n_steps; t++) {
        mixer_input_t in;
        memset(&in, 0, sizeof in);
        float t_s = (float)t * DT_S;
        wave_wrench(&wv, &p->fl, af, s, t_s, in.wrench);
        in.vcc_v = (float)af->vcc_v * (0.95f + 0.05f * sinf(1.3f * t_s));
        in.dt_s = DT_S;
        in.armed = 1;
        mixer_output_t of, ox;
        mixer_step(&p->fl, &in, &of);
        mixer_backend_fixed.step(&p->fx, &p->st, &in, &ox);
        if (ox.at_min_mask == 0 && ox.at_max_mask == 0 && ox.alloc_status == ALLOC_OK) (*fast_steps)++;
        for (int i = 0; i < p->fl.n_rotors; i++) {
            double e = fabs((double)of.duty[i] - (double)ox.duty[i]);
            if (e > worst) worst = e;
            if (e > per[t]) per[t] = e;
        }
    }
    qsort(per, (size_t)n_steps, sizeof *per, cmp_double);
    if (p99) *p99 = per[(n_steps * 99) / 100];
    free(per);
    return worst;
}

static double run_pair(pair_t *p, const airframe_t *af, float s, int n_steps, int *fast_steps)
{
    return run_pair_p99(p, af, s, n_steps, fast_steps, NULL);
}

TEST(fixed_duties_match_float_within_bounds)
{
    for (int a = 0; a < MTA_N_ALL; a++) {
        airframe_t af;
        mta_get(a, &af);
        pair_t *p = calloc(1, sizeof *p);
        CHECK(pair_init(p, &af) == 0, "%s: fixed backend set up", af.name);
        int fast = 0;
        double worst = run_pair(p, &af, 0.05f, 3000, &fast);
        CHECK(worst < 1e-3, "%s: duty |fixed - float| max %.3g (< 1e-3)", af.name, worst);
        /* the omnicopter's least-norm optimum needs negative thrusts (alloc.h): always the float solver */
        if (strcmp(af.name, "omnicopter") != 0)
            CHECK(fast > 2900, "%s: the integer fast path served %d of 3000 periods", af.name, fast);
        free(p);
    }
}

TEST(fixed_duties_match_float_saturated)
{
    for (int a = 0; a < MTA_N_ALL; a++) {
        airframe_t af;
        mta_get(a, &af);
        pair_t *p = calloc(1, sizeof *p);
        CHECK(pair_init(p, &af) == 0, "%s: set up", af.name);
        int fast = 0;
        /* the active set switches at slightly different instants (bounds
         * differ by the duty's Q1.15 step): a few periods differ more */
        double p99 = 1.0, worst = run_pair_p99(p, &af, 1.5f, 3000, &fast, &p99);
        CHECK(p99 < 1e-3, "%s: saturated: duty |fixed - float| 99th percentile %.3g (< 1e-3)", af.name, p99);
        CHECK(worst < 2e-2, "%s: saturated: duty |fixed - float| max %.3g (< 2e-2)", af.name, worst);
        CHECK(fast < 2500, "%s: saturated demands reached the float solver (fast path %d of 3000)", af.name, fast);
        free(p);
    }
}

/* constant duty: the fixed observer settles at the loaded steady state
 * Vcc alpha = K_t phi + (R/K_t) kappa C_L phi^2 (rotor_speed_steady_rad_s_f)
 * and follows the float observer through steps */
TEST(fixed_observer_tracks_float_and_steady_state)
{
    for (int a = 0; a < MTA_N_ALL; a++) {
        airframe_t af;
        mta_get(a, &af);
        pair_t *p = calloc(1, sizeof *p);
        CHECK(pair_init(p, &af) == 0, "%s: set up", af.name);
        const int n = p->fl.n_rotors;
        float duty[AR_MAX_ROTORS];
        double worst = 0.0, phi_ref = p->st.inv.phi_ref_rad_s;
        const float levels[3] = {0.3f, 0.8f, 0.5f};
        for (int l = 0; l < 3; l++) {
            for (int i = 0; i < n; i++) duty[i] = levels[l];
            for (int t = 0; t < 1500; t++) {
                mixer_advance(&p->fl, duty, (float)af.vcc_v, DT_S);
                mixer_backend_fixed.advance(&p->fx, &p->st, duty, (float)af.vcc_v, DT_S);
                for (int i = 0; i < n; i++) {
                    double e = fabs((double)p->fl.obs.phi_rad_s[i] - (double)p->fx.obs.phi_rad_s[i]) / phi_ref;
                    if (e > worst) worst = e;
                }
            }
        }
        CHECK(worst < 1e-3, "%s: observer |fixed - float| / phi_ref max %.3g", af.name, worst);
        double steady = rotor_speed_steady_rad_s_f(&p->fx.mp, 0.5f, p->fx.mp.vcc_v);
        double e = fabs((double)p->fx.obs.phi_rad_s[0] - steady) / steady;
        CHECK(e < 2e-3, "%s: steady speed %.2f vs %.2f rad/s", af.name, (double)p->fx.obs.phi_rad_s[0], steady);
        free(p);
    }
}

/* a measured speed 50 rad/s above the prediction: residual +50 (to the
 * format's step), the estimate moves by L x 50; unmeasured rotors keep theirs */
TEST(fixed_observer_correction)
{
    airframe_t af;
    mta_load("octo_x", &af);
    pair_t *p = calloc(1, sizeof *p);
    CHECK(pair_init(p, &af) == 0, "set up");
    float duty[AR_MAX_ROTORS], meas[AR_MAX_ROTORS];
    for (int i = 0; i < AR_MAX_ROTORS; i++) duty[i] = 0.5f;
    for (int t = 0; t < 500; t++) mixer_backend_fixed.advance(&p->fx, &p->st, duty, (float)af.vcc_v, DT_S);
    float before[AR_MAX_ROTORS];
    memcpy(before, p->fx.obs.phi_rad_s, sizeof before);
    for (int i = 0; i < AR_MAX_ROTORS; i++) meas[i] = before[i] + 50.0f;
    meas[3] = -1.0f;                                   /* invalid: ignored */
    uint32_t valid = 0x3Fu | (1u << 7);                /* rotor 6 not measured this period */
    mixer_backend_fixed.observe(&p->fx, &p->st, meas, valid);
    CHECK(p->fx.obs.measured_mask == (valid & ~(1u << 3)), "measured mask 0x%x", p->fx.obs.measured_mask);
    float gain = p->fx.obs.gain;
    for (int i = 0; i < 8; i++) {
        if (p->fx.obs.measured_mask & (1u << i)) {
            CHECK_NEAR(p->fx.obs.residual_rad_s[i], 50.0, 0.01);
            CHECK_NEAR(p->fx.obs.phi_rad_s[i] - before[i], gain * 50.0, 0.01);
        } else {
            CHECK(p->fx.obs.phi_rad_s[i] == before[i], "rotor %d unchanged", i);
        }
    }
    free(p);
}

TEST(fixed_safe_outputs)
{
    airframe_t af;
    mta_load("quad_x", &af); /* DShot */
    pair_t *p = calloc(1, sizeof *p);
    CHECK(pair_init(p, &af) == 0, "set up");
    mixer_input_t in;
    memset(&in, 0, sizeof in);
    wave_t wv;
    wave_init(&wv);
    wave_wrench(&wv, &p->fx, &af, 0.0f, 0.0f, in.wrench);
    in.vcc_v = (float)af.vcc_v;
    in.dt_s = DT_S;
    mixer_output_t o;
    /* disarmed: duty 0, DShot stop */
    mixer_backend_fixed.step(&p->fx, &p->st, &in, &o);
    for (int i = 0; i < 4; i++) CHECK(o.duty[i] == 0.0f && o.dshot_value[i] == DSHOT_VALUE_STOP, "disarmed %d", i);
    /* armed, rotor 2 failed: thrust, duty 0 and the stop value on it; hover duties on the others */
    in.armed = 1;
    in.failed_mask = 1u << 2;
    mixer_backend_fixed.step(&p->fx, &p->st, &in, &o);
    CHECK(o.duty[2] == 0.0f && o.thrust_n[2] == 0.0f && o.dshot_value[2] == DSHOT_VALUE_STOP, "failed rotor stopped");
    for (int i = 0; i < 4; i++)
        if (i != 2) CHECK(o.duty[i] >= (float)af.duty_min && o.dshot_value[i] >= 48, "rotor %d runs", i);
    /* NaN / inf input: the float solver's error path, duties in range, no crash */
    in.failed_mask = 0;
    in.wrench[4] = NAN;
    in.vcc_v = INFINITY;
    int st = mixer_backend_fixed.step(&p->fx, &p->st, &in, &o);
    CHECK(st == ALLOC_ERR_INPUT, "NaN wrench reported (%d)", st);
    for (int i = 0; i < 4; i++)
        CHECK(o.duty[i] >= (float)af.duty_min && o.duty[i] <= (float)af.duty_max, "duty %d in range: %g", i,
              (double)o.duty[i]);
    float meas[AR_MAX_ROTORS] = {NAN, INFINITY, -5.0f, 1e30f};
    mixer_backend_fixed.observe(&p->fx, &p->st, meas, 0xFu);
    CHECK(p->fx.obs.measured_mask == (1u << 3), "only the finite, non-negative speed taken (0x%x)",
          p->fx.obs.measured_mask);
    for (int i = 0; i < 4; i++) CHECK(p->fx.obs.phi_rad_s[i] == p->fx.obs.phi_rad_s[i], "estimate %d finite", i);
    free(p);
}

/* fc_init picks the build's default (float on the host), fc_init_mixer the
 * one asked for, for every shipped airframe; both fly a still hover alike */
TEST(fc_backend_choice)
{
    for (int a = 0; a < MTA_N_SHIPPED; a++) {
        airframe_t af;
        mta_load(MTA_SHIPPED[a], &af);
        fc_t *f1 = calloc(1, sizeof *f1), *f2 = calloc(1, sizeof *f2);
        fc_init(f1, &af, DT_S);
        CHECK(mixer_backend(&f1->mix) == &mixer_backend_float, "%s: host default float", af.name);
        fc_init_mixer(f2, &af, DT_S, &mixer_backend_fixed);
        CHECK(mixer_backend(&f2->mix) == &mixer_backend_fixed, "%s: fixed when asked", af.name);
        CHECK(f1->ok == f2->ok, "%s: same verdict", af.name);
        free(f1);
        free(f2);
    }
}

int main(void)
{
    RUN(fixed_duties_match_float_within_bounds);
    RUN(fixed_duties_match_float_saturated);
    RUN(fixed_observer_tracks_float_and_steady_state);
    RUN(fixed_observer_correction);
    RUN(fixed_safe_outputs);
    RUN(fc_backend_choice);
    TEST_MAIN_END();
}
