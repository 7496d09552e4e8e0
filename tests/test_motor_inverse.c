/* tests/test_motor_inverse.c - thrust bounds and motor inversion (float and fixed
 * point) against independent truth: the airframe constants worked by hand in
 * double, the double plant's steady state and transient (host_sim/plant.h), and
 * the float path as the second method for the fixed-point one. */
#include <math.h>
#include <stdint.h>
#include "host_sim/plant.h"
#include "mixer/motor_inverse.h"
#include "mixer/motor_inverse_fixed.h"
#include "mixer/rotor_observer.h"
#include "mixer/thrust_bounds.h"
#include "tests/harness.h"
#include "tests/mixer_test_airframes.h"


/* the loaded steady state in double from the airframe's own numbers */
static double duty_of_thrust_d(const airframe_t *af, double f, double vcc)
{
    double phi = sqrt(f / af->c_lift);
    return (af->k_t * phi + af->r_motor_ohm / af->k_t * af->kappa_m * af->c_lift * phi * phi) / vcc;
}

static void setup_af(airframe_t *af, model_params_f *mp, motor_inverse_cfg_t *cfg, float lag_s)
{
    CHECK(model_params_from_airframe_f(mp, af) == 0, "params");
    cfg->duty_min = (float)af->duty_min;
    cfg->duty_max = (float)af->duty_max;
    cfg->lag_time_s = lag_s;
}

static void setup(const char *text, airframe_t *af, model_params_f *mp, motor_inverse_cfg_t *cfg,
                  float lag_s)
{
    mta_parse(text, af);
    setup_af(af, mp, cfg, lag_s);
}

/* airframe k of mixer_test_airframes.h */
static void setup_k(int k, airframe_t *af, model_params_f *mp, motor_inverse_cfg_t *cfg, float lag_s)
{
    mta_get(k, af);
    setup_af(af, mp, cfg, lag_s);
}

TEST(hover_duty_quad_x_is_the_hand_worked_value)
{
    airframe_t af;
    model_params_f mp;
    motor_inverse_cfg_t cfg;
    setup(MTA_QUAD_X, &af, &mp, &cfg, MOTOR_LAG_TIME_DEFAULT_S);
    double f = af.mass_kg * AR_GRAVITY_M_S2 / 4;
    float phi_t;
    int sat;
    /* rotor already at the target speed: no lag term */
    float phi_hover = (float)sqrt(f / af.c_lift);
    float d = motor_inverse_duty_f(&mp, &cfg, (float)f, phi_hover, (float)af.vcc_v, 1e-3f, &phi_t, &sat);
    /* quad_x.af's comment: (5.459 + 0.377) / 12.4 = 0.47065 (it rounds this to 0.4707) */
    CHECK_NEAR(d, 0.47065, 6e-5);
    CHECK_NEAR(d, duty_of_thrust_d(&af, f, af.vcc_v), 2e-6);
    CHECK_REL(phi_t, 524.9, 2e-4);
    CHECK(sat == 0, "sat %d", sat);
}

TEST(steady_duty_gives_the_wanted_thrust_in_the_plant_at_every_vcc)
{
    /* the double plant's steady speed under the command is the truth */
    for (int a = 0; a < MTA_N_ALL; a++) {
        airframe_t af;
        model_params_f mp;
        motor_inverse_cfg_t cfg;
        setup_k(a, &af, &mp, &cfg, 0.0f);
        model_params_d md;
        model_params_from_airframe_d(&md, &af);
        for (double vs = 0.7; vs <= 1.1001; vs += 0.1) {
            double vcc = vs * af.vcc_v;
            double f_top = af.c_lift * pow(rotor_speed_steady_rad_s_d(&md, af.duty_max, vcc), 2);
            double f_bot = af.c_lift * pow(rotor_speed_steady_rad_s_d(&md, af.duty_min, vcc), 2);
            for (int k = 1; k <= 9; k++) {
                double f = f_bot + (f_top - f_bot) * k / 10.0;
                float d = motor_inverse_duty_f(&mp, &cfg, (float)f, -1.0f, (float)vcc, 1e-3f, NULL, NULL);
                double phi = rotor_speed_steady_rad_s_d(&md, d, vcc);
                CHECK_REL(af.c_lift * phi * phi, f, 2e-5);
                /* battery compensation: the same motor voltage Vcc alpha at every Vcc */
                CHECK_REL(d * vcc, duty_of_thrust_d(&af, f, 1.0), 2e-6);
            }
        }
    }
}

TEST(bad_input_gives_a_safe_duty)
{
    airframe_t af;
    model_params_f mp;
    motor_inverse_cfg_t cfg;
    setup(MTA_QUAD_X, &af, &mp, &cfg, MOTOR_LAG_TIME_DEFAULT_S);
    int sat;
    CHECK(motor_inverse_duty_f(&mp, &cfg, NAN, -1, 12.4f, 1e-3f, NULL, &sat) == cfg.duty_min, "NaN");
    CHECK(sat == MOTOR_SAT_LOW, "sat %d", sat);
    CHECK(motor_inverse_duty_f(&mp, &cfg, -3.0f, -1, 12.4f, 1e-3f, NULL, NULL) == cfg.duty_min, "neg");
    CHECK(motor_inverse_duty_f(&mp, &cfg, INFINITY, -1, 12.4f, 1e-3f, NULL, NULL) == cfg.duty_min, "inf");
    float ref = motor_inverse_duty_f(&mp, &cfg, 2.0f, -1, 12.4f, 1e-3f, NULL, NULL);
    CHECK(motor_inverse_duty_f(&mp, &cfg, 2.0f, NAN, NAN, NAN, NULL, NULL) == ref, "NaN vcc/phi");
    CHECK(motor_inverse_duty_f(&mp, &cfg, 2.0f, -1, -5.0f, 1e-3f, NULL, NULL) == ref, "neg vcc");
    CHECK(motor_inverse_duty_f(&mp, &cfg, 1e6f, -1, 12.4f, 1e-3f, NULL, &sat) == cfg.duty_max, "big");
    CHECK(sat == MOTOR_SAT_HIGH, "sat %d", sat);
}

/* ---- thrust bounds ---- */

TEST(steady_bounds_match_the_plant_steady_state)
{
    for (int a = 0; a < MTA_N_ALL; a++) {
        airframe_t af;
        model_params_f mp;
        motor_inverse_cfg_t cfg;
        setup_k(a, &af, &mp, &cfg, 0.0f);
        model_params_d md;
        model_params_from_airframe_d(&md, &af);
        for (double vs = 0.7; vs <= 1.1001; vs += 0.05) {
            double vcc = vs * af.vcc_v;
            float lo, hi;
            thrust_bounds_steady(&mp, cfg.duty_min, cfg.duty_max, (float)vcc, &lo, &hi);
            double t_lo = af.c_lift * pow(rotor_speed_steady_rad_s_d(&md, af.duty_min, vcc), 2);
            double t_hi = af.c_lift * pow(rotor_speed_steady_rad_s_d(&md, af.duty_max, vcc), 2);
            CHECK_REL(lo, t_lo, 2e-6);
            CHECK_REL(hi, t_hi, 2e-6);
            CHECK(hi > lo, "hi %g lo %g", hi, lo);
        }
    }
}

TEST(reachable_bounds_are_what_the_plant_reaches_in_one_period)
{
    airframe_t af;
    model_params_f mp;
    motor_inverse_cfg_t cfg;
    setup(MTA_QUAD_X, &af, &mp, &cfg, 0.0f);
    const float dt = 1e-3f;
    /* four rotors at different speeds; rotor 3 failed */
    float phi[4] = {300.0f, 524.9f, 900.0f, 500.0f};
    float lo[4], hi[4], slo, shi;
    thrust_bounds_steady(&mp, cfg.duty_min, cfg.duty_max, 12.4f, &slo, &shi);
    thrust_bounds_all(&mp, cfg.duty_min, cfg.duty_max, 12.4f, phi, dt, 1u << 3, lo, hi);
    plant_t p;
    CHECK(plant_init(&p, &af, NULL) == 0, "plant");
    for (int i = 0; i < 3; i++) {
        /* truth: the plant from phi_i at duty_max and at duty_min for dt (10 RK4 substeps) */
        double reach[2];
        for (int s = 0; s < 2; s++) {
            plant_init(&p, &af, NULL);
            double duty[4];
            for (int k = 0; k < 4; k++) {
                p.x.phi_rad_s[k] = phi[i];
                duty[k] = s ? af.duty_max : af.duty_min;
            }
            plant_set_duty(&p, duty);
            for (int k = 0; k < 10; k++) plant_step(&p, dt / 10);
            reach[s] = af.c_lift * p.x.phi_rad_s[0] * p.x.phi_rad_s[0];
        }
        double want_hi = fmin(reach[1], shi), want_lo = fmax(reach[0], slo);
        if (want_lo > want_hi) want_lo = want_hi = reach[0] > shi ? reach[0] : reach[1];
        CHECK_REL(hi[i], want_hi, 1e-5);
        CHECK_REL(lo[i], want_lo, 1e-5);
        CHECK(lo[i] <= hi[i], "rotor %d", i);
    }
    CHECK(lo[3] == 0 && hi[3] == 0, "failed rotor %g %g", lo[3], hi[3]);
    /* a rotor well above its steady range (900 rad/s > 870 at duty 1 and 0.8 Vcc) */
    float phi2[4] = {900, 900, 900, 900};
    thrust_bounds_all(&mp, cfg.duty_min, cfg.duty_max, 0.8f * 12.4f, phi2, dt, 0, lo, hi);
    thrust_bounds_steady(&mp, cfg.duty_min, cfg.duty_max, 0.8f * 12.4f, &slo, &shi);
    CHECK(lo[0] == hi[0] && lo[0] > shi, "above range: [%g, %g], steady max %g", lo[0], hi[0], shi);
    /* from rest, only a sliver of thrust is reachable in 1 ms */
    float rest[4] = {0, 0, 0, 0};
    thrust_bounds_all(&mp, cfg.duty_min, cfg.duty_max, 12.4f, rest, dt, 0, lo, hi);
    CHECK(hi[0] < 0.01f * shi && lo[0] == hi[0], "from rest [%g, %g]", lo[0], hi[0]);
    /* NULL speeds: steady bounds */
    thrust_bounds_all(&mp, cfg.duty_min, cfg.duty_max, 12.4f, NULL, dt, 0, lo, hi);
    thrust_bounds_steady(&mp, cfg.duty_min, cfg.duty_max, 12.4f, &slo, &shi);
    CHECK(lo[2] == slo && hi[2] == shi, "steady");
}

/* ---- lag compensation against the plant ---- */

typedef struct {
    double t90_s;        /* first time thrust passes 90% of the step */
    double final_n;      /* thrust after the settling time */
} step_result_t;

/* A thrust step f0 -> f1 on rotor 0 flown by the float mixer path at 1 kHz:
 * motor_inverse_duty_f with speed estimates from the float observer corrected
 * by the plant's speed (a tachometer), the plant integrated at 0.1 ms. */
static step_result_t thrust_step(const airframe_t *af, double vcc, double f0, double f1, float lag_s)
{
    model_params_f mp;
    model_params_from_airframe_f(&mp, af);
    motor_inverse_cfg_t cfg = {(float)af->duty_min, (float)af->duty_max, lag_s};
    plant_t p;
    plant_init(&p, af, NULL);
    p.v_oc_v = vcc;
    int n = af->n_rotors;
    double phi0 = sqrt(f0 / af->c_lift);
    float phi0f[AR_MAX_ROTORS];
    for (int i = 0; i < n; i++) { p.x.phi_rad_s[i] = phi0; phi0f[i] = (float)phi0; }
    rotor_observer_t ob;
    rotor_observer_init(&ob, n, 0.3f, phi0f);
    const float dt = 1e-3f;
    step_result_t r = {-1, 0};
    double f90 = f0 + 0.9 * (f1 - f0);
    for (int k = 0; k < 1000; k++) {
        float meas[AR_MAX_ROTORS];
        for (int i = 0; i < n; i++) meas[i] = (float)p.x.phi_rad_s[i];
        rotor_observer_correct(&ob, meas, (1u << n) - 1);
        float duty_f[AR_MAX_ROTORS];
        double duty[AR_MAX_ROTORS];
        for (int i = 0; i < n; i++) {
            duty_f[i] = motor_inverse_duty_f(&mp, &cfg, (float)f1, ob.phi_rad_s[i], (float)vcc, dt,
                                             NULL, NULL);
            duty[i] = duty_f[i];
        }
        plant_set_duty(&p, duty);
        for (int s = 0; s < 10; s++) {
            plant_step(&p, dt / 10);
            double f = af->c_lift * p.x.phi_rad_s[0] * p.x.phi_rad_s[0];
            if (r.t90_s < 0 && ((f1 > f0) ? f >= f90 : f <= f90)) r.t90_s = k * 1e-3 + (s + 1) * 1e-4;
        }
        rotor_observer_predict(&ob, &mp, duty_f, (float)vcc, dt);
    }
    r.final_n = af->c_lift * p.x.phi_rad_s[0] * p.x.phi_rad_s[0];
    return r;
}

TEST(lag_compensation_reaches_90_percent_faster_and_settles_on_the_wanted_thrust)
{
    /* quad_x, the big octo, cf21_nano, the inline nano quad */
    const int frames[] = {0, MTA_N_SHIPPED, MTA_N_SHIPPED - 1, MTA_N_SHIPPED + 1};
    for (size_t a = 0; a < sizeof frames / sizeof frames[0]; a++) {
        airframe_t af;
        mta_get(frames[a], &af);
        model_params_d md;
        model_params_from_airframe_d(&md, &af);
        double hover = af.mass_kg * AR_GRAVITY_M_S2 / af.n_rotors;
        for (double vs = 0.8; vs <= 1.1001; vs += 0.15) {
            double vcc = vs * af.vcc_v;
            double f_top = af.c_lift * pow(rotor_speed_steady_rad_s_d(&md, af.duty_max, vcc), 2);
            double f_bot = af.c_lift * pow(rotor_speed_steady_rad_s_d(&md, af.duty_min, vcc), 2);
            /* up: 0.6 hover -> the larger of 1.3 hover and 85% of the range; down: the reverse */
            double lo = fmax(0.6 * hover, f_bot * 1.2), hi = fmin(1.3 * hover, 0.85 * f_top);
            for (int dir = 0; dir < 2; dir++) {
                double f0 = dir ? hi : lo, f1 = dir ? lo : hi;
                step_result_t plain = thrust_step(&af, vcc, f0, f1, 0.0f);
                step_result_t comp = thrust_step(&af, vcc, f0, f1, MOTOR_LAG_TIME_DEFAULT_S);
                printf("    %-10s Vcc %5.2f V  %s %6.3f -> %6.3f N: t90 %5.1f ms plain, %5.1f ms "
                       "compensated (x%.1f)\n", af.name, vcc, dir ? "down" : "up  ", f0, f1,
                       plain.t90_s * 1e3, comp.t90_s * 1e3, plain.t90_s / comp.t90_s);
                CHECK(plain.t90_s > 0 && comp.t90_s > 0, "%s: step never reached 90%%", af.name);
                CHECK(comp.t90_s < 0.6 * plain.t90_s, "%s Vcc %g dir %d: t90 %g vs %g", af.name,
                      vcc, dir, comp.t90_s, plain.t90_s);
                CHECK_REL(plain.final_n, f1, 1e-4);
                CHECK_REL(comp.final_n, f1, 1e-4);
            }
        }
    }
}

/* ---- fixed point ---- */

TEST(isqrt64_rounds_to_nearest)
{
    uint64_t s = 0x9E3779B97F4A7C15ull;
    for (int k = 0; k < 20000; k++) {
        s ^= s << 13; s ^= s >> 7; s ^= s << 17;
        uint64_t x = s >> (k % 63);
        if (x > ((uint64_t)1 << 62)) x >>= 1;
        uint64_t r = motor_fx_isqrt64(x);
        /* (r - 1/2)^2 < x < (r + 1/2)^2  <=>  r^2 - r < x <= r^2 + r  (integers) */
        CHECK((r == 0 || x > r * r - r) && x <= r * r + r, "x %llu r %llu", (unsigned long long)x,
              (unsigned long long)r);
    }
    CHECK(motor_fx_isqrt64(0) == 0 && motor_fx_isqrt64(1) == 1 && motor_fx_isqrt64(2) == 1 &&
          motor_fx_isqrt64(3) == 2 && motor_fx_isqrt64(1ull << 62) == (1u << 31), "small cases");
}

/* Over thrust 0..1.05 f_max, Vcc 0.7..1.1 nominal, several speed estimates and
 * every test airframe, the fixed-point duty is within 1e-3 of the float one. */
TEST(fixed_duty_matches_float_on_a_dense_grid)
{
    const float dt = 1e-3f;
    double worst = 0;
    long points = 0;
    for (int a = 0; a < MTA_N_ALL; a++) {
        for (int lag = 0; lag < 2; lag++) {
            airframe_t af;
            model_params_f mp;
            motor_inverse_cfg_t cfg;
            setup_k(a, &af, &mp, &cfg, lag ? MOTOR_LAG_TIME_DEFAULT_S : 0.0f);
            motor_inv_fx_t fx;
            CHECK(motor_inv_fx_init(&fx, &mp, cfg.duty_min, cfg.duty_max, cfg.lag_time_s, dt) == 0,
                  "%s: init", af.name);
            double af_worst = 0;
            for (int iv = 0; iv <= 16; iv++) {
                float vcc = (float)af.vcc_v * (0.7f + 0.025f * (float)iv);
                motor_fx_vcc_t v;
                motor_fx_vcc(&fx, motor_fx_vcc_q(vcc), &v);
                float lo, hi;
                thrust_bounds_steady(&mp, 0.0f, cfg.duty_max, vcc, &lo, &hi);
                for (int it = 0; it <= 600; it++) {
                    /* denser near 0, where duty ~ sqrt(f) is steepest */
                    float u = (float)it / 600.0f;
                    float f = 1.05f * hi * u * u;
                    float phi_t = motor_speed_for_thrust_f(&mp, f);
                    float ests[6] = {-1.0f, phi_t, 0.5f * phi_t, 0.0f, phi_t * 1.02f + 1.0f,
                                     phi_t + 0.05f * fx.phi_ref_rad_s};
                    for (int ie = 0; ie < 6; ie++) {
                        float df = motor_inverse_duty_f(&mp, &cfg, f, ests[ie], vcc, dt, NULL, NULL);
                        int32_t est_q = ests[ie] < 0 ? -1 : motor_fx_speed_q(&fx, ests[ie]);
                        int32_t dq = motor_inv_fx_duty(&fx, &v, motor_fx_thrust_q(&fx, f), est_q, NULL, NULL);
                        double e = fabs(motor_fx_duty_f(dq) - df);
                        if (e > af_worst) af_worst = e;
                        points++;
                    }
                }
            }
            printf("    %-12s lag %s: max |duty_fixed - duty_float| = %.2e\n", af.name,
                   lag ? "on " : "off", af_worst);
            CHECK(af_worst <= 1e-3, "%s: %g", af.name, af_worst);
            if (af_worst > worst) worst = af_worst;
        }
    }
    printf("    %ld points, worst %.2e (limit 1e-3)\n", points, worst);
}

/* The allocator's fixed path gives thrust in Q16.16 newtons (alloc_fixed.h):
 * converted exactly enough, and what its 1.5e-5 N steps cost in duty. */
TEST(allocator_q16_thrust_into_the_fixed_inversion)
{
    for (int a = 0; a < MTA_N_ALL; a++) {
        airframe_t af;
        model_params_f mp;
        motor_inverse_cfg_t cfg;
        setup_k(a, &af, &mp, &cfg, 0.0f);
        motor_inv_fx_t fx;
        CHECK(motor_inv_fx_init(&fx, &mp, cfg.duty_min, cfg.duty_max, 0.0f, 1e-3f) == 0, "init");
        motor_fx_vcc_t v;
        motor_fx_vcc(&fx, motor_fx_vcc_q((float)af.vcc_v), &v);
        double worst_conv = 0, worst_low = 0, worst_rest = 0;
        float lo, hi;
        thrust_bounds_steady(&mp, 0.0f, 1.0f, (float)af.vcc_v, &lo, &hi);
        int32_t top = (int32_t)(hi * 65536.0f);
        for (int32_t f16 = 0; f16 <= top; f16 += (f16 < 256 ? 1 : 1 + top / 3000)) {
            double f = f16 / 65536.0;
            double conv = motor_inv_fx_speed(motor_fx_thrust_q_of_n_q16(&fx, f16)) / (double)Q_ONE(Q_SPEED_FRAC);
            worst_conv = fmax(worst_conv, fabs(conv - sqrt(f / fx.f_ref_n)));
            /* duty of the Q16.16 thrust vs the float path at the thrust wanted
             * before quantisation (up to half a step away) */
            for (int h = -1; h <= 1; h += 2) {
                double want = f + h * 0.5 / 65536.0;
                if (want < 0) continue;
                float df = motor_inverse_duty_f(&mp, &cfg, (float)want, -1.0f, (float)af.vcc_v, 1e-3f, NULL, NULL);
                int32_t dq = motor_inv_fx_duty(&fx, &v, motor_fx_thrust_q_of_n_q16(&fx, f16), -1, NULL, NULL);
                double e = fabs(motor_fx_duty_f(dq) - df);
                if (f16 < 8) worst_low = fmax(worst_low, e);
                else worst_rest = fmax(worst_rest, e);
            }
        }
        printf("    %-12s Q16.16 N -> Q4.28: speed error %.1e phi_ref; duty error below 8 LSB (1.2e-4 N) %.1e, "
               "above %.1e\n", af.name, worst_conv, worst_low, worst_rest);
        CHECK(worst_conv < 2e-6, "%s: conversion %g", af.name, worst_conv);
        CHECK(worst_rest <= 1e-3, "%s: %g", af.name, worst_rest);
    }
}

TEST(fixed_thrust_bound_matches_the_steady_state)
{
    double worst = 0;
    for (int a = 0; a < MTA_N_ALL; a++) {
        airframe_t af;
        model_params_f mp;
        motor_inverse_cfg_t cfg;
        setup_k(a, &af, &mp, &cfg, 0.0f);
        model_params_d md;
        model_params_from_airframe_d(&md, &af);
        motor_inv_fx_t fx;
        CHECK(motor_inv_fx_init(&fx, &mp, cfg.duty_min, cfg.duty_max, 0.0f, 1e-3f) == 0, "init");
        for (int iv = 0; iv <= 8; iv++) {
            float vcc = (float)af.vcc_v * (0.7f + 0.05f * (float)iv);
            motor_fx_vcc_t v;
            motor_fx_vcc(&fx, motor_fx_vcc_q(vcc), &v);
            for (int id = 1; id <= 100; id++) {
                int32_t dq = id * Q_ONE(Q_DUTY_FRAC) / 100;
                float duty = motor_fx_duty_f(dq);
                float lo, hi;
                thrust_bounds_steady(&mp, duty, duty, vcc, &lo, &hi);
                float ff = motor_fx_thrust_f(&fx, motor_inv_fx_thrust_of_duty(&fx, &v, dq));
                double truth = af.c_lift * pow(rotor_speed_steady_rad_s_d(&md, duty, vcc), 2);
                /* thrust ~ duty^2 near 0: compare relative to the full-duty thrust */
                CHECK_NEAR(ff, truth, 1e-5 * fx.f_ref_n);
                CHECK_NEAR(hi, truth, 2e-6 * fx.f_ref_n);
                double e = fabs(ff - truth) / fx.f_ref_n;
                if (e > worst) worst = e;
            }
        }
    }
    printf("    max |thrust_fixed - thrust_double| = %.2e f_ref\n", worst);
}

TEST(fixed_handles_bad_and_extreme_input)
{
    airframe_t af;
    model_params_f mp;
    motor_inverse_cfg_t cfg;
    setup(MTA_NANO_QUAD, &af, &mp, &cfg, MOTOR_LAG_TIME_DEFAULT_S);
    motor_inv_fx_t fx;
    CHECK(motor_inv_fx_init(&fx, &mp, cfg.duty_min, cfg.duty_max, cfg.lag_time_s, 1e-3f) == 0, "init");
    motor_fx_vcc_t v, vnom;
    motor_fx_vcc(&fx, 0, &vnom);       /* not measured: nominal */
    CHECK(vnom.v_n_q == Q_ONE(Q_VRATIO_FRAC) && vnom.inv_v_n_q == Q_ONE(Q_VRATIO_FRAC), "nominal");
    motor_fx_vcc(&fx, -5, &v);
    CHECK(v.v_n_q == vnom.v_n_q, "negative vcc");
    motor_fx_vcc(&fx, INT32_MAX, &v);  /* clamped to 4 x nominal */
    CHECK(v.v_n_q == 4 * Q_ONE(Q_VRATIO_FRAC), "huge vcc %d", v.v_n_q);
    int sat;
    int32_t d = motor_inv_fx_duty(&fx, &vnom, INT32_MAX, 0, NULL, &sat);
    CHECK(d == fx.duty_max_q && sat == MOTOR_SAT_HIGH, "max thrust %d", d);
    d = motor_inv_fx_duty(&fx, &vnom, -100, INT32_MAX, NULL, &sat);
    CHECK(d == fx.duty_min_q && sat == MOTOR_SAT_LOW, "negative thrust, rotor fast %d", d);
    d = motor_inv_fx_duty(&fx, &vnom, 0, -1, NULL, &sat);
    CHECK(d == fx.duty_min_q, "zero thrust %d", d);
    /* a lag time too short for Q12.20 is refused, leaving the config alone */
    motor_inv_fx_t keep = fx;
    CHECK(motor_inv_fx_init(&fx, &mp, 0, 1, 1e-9f, 1e-9f) == -1, "tiny T accepted");
    CHECK(memcmp(&keep, &fx, sizeof fx) == 0, "config changed on refusal");
}

int main(void)
{
    RUN(hover_duty_quad_x_is_the_hand_worked_value);
    RUN(steady_duty_gives_the_wanted_thrust_in_the_plant_at_every_vcc);
    RUN(bad_input_gives_a_safe_duty);
    RUN(steady_bounds_match_the_plant_steady_state);
    RUN(reachable_bounds_are_what_the_plant_reaches_in_one_period);
    RUN(lag_compensation_reaches_90_percent_faster_and_settles_on_the_wanted_thrust);
    RUN(isqrt64_rounds_to_nearest);
    RUN(fixed_duty_matches_float_on_a_dense_grid);
    RUN(allocator_q16_thrust_into_the_fixed_inversion);
    RUN(fixed_thrust_bound_matches_the_steady_state);
    RUN(fixed_handles_bad_and_extreme_input);
    TEST_MAIN_END();
}
