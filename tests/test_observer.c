/* tests/test_observer.c - the rotor-speed observer (float and fixed point) on data
 * from the double plant (host_sim/plant.h): exact prediction with the right Vcc,
 * convergence under a wrong Vcc and measurement noise, the residual when a
 * plant motor is cut, and the fixed-point path against the float one. */
#include <math.h>
#include <stdint.h>
#include "host_sim/plant.h"
#include "mixer/rotor_observer.h"
#include "mixer/rotor_observer_fixed.h"
#include "tests/harness.h"
#include "tests/mixer_test_airframes.h"

#define DT_S 1e-3f
#define SUBSTEPS 10

/* deterministic noise: xorshift64 + Box-Muller */
typedef struct { uint64_t s; } rng_t;
static double rng_u(rng_t *r)
{
    r->s ^= r->s << 13; r->s ^= r->s >> 7; r->s ^= r->s << 17;
    return ((double)(r->s >> 11) + 0.5) / 9007199254740992.0;
}
static double rng_gauss(rng_t *r)
{
    double u1 = rng_u(r), u2 = rng_u(r);
    return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}

/* the plant's rotors after one control period under duties */
static void plant_period(plant_t *p, const float *duty_f)
{
    double d[AR_MAX_ROTORS];
    for (int i = 0; i < p->mp.n_rotors; i++) d[i] = duty_f[i];
    plant_set_duty(p, d);
    for (int s = 0; s < SUBSTEPS; s++) plant_step(p, (double)DT_S / SUBSTEPS);
}

/* a duty sequence that exercises the whole range: held random levels */
static void next_duties(rng_t *r, int k, int n, float *duty)
{
    if (k % 40 == 0)
        for (int i = 0; i < n; i++) duty[i] = (float)(0.05 + 0.9 * rng_u(r));
}

TEST(prediction_alone_follows_the_plant_with_the_right_vcc)
{
    for (int a = 0; a < MTA_N_ALL; a++) {
        airframe_t af;
        mta_get(a, &af);
        model_params_f mp;
        model_params_from_airframe_f(&mp, &af);
        plant_t p;
        plant_init(&p, &af, NULL);
        p.v_oc_v = 0.85 * af.vcc_v;
        rotor_observer_t ob;
        rotor_observer_init(&ob, af.n_rotors, 0.3f, NULL);
        rng_t r = {12345u + (uint64_t)a};
        float duty[AR_MAX_ROTORS];
        double worst = 0, top = 0;
        for (int k = 0; k < 1000; k++) {
            next_duties(&r, k, af.n_rotors, duty);
            plant_period(&p, duty);
            rotor_observer_predict(&ob, &mp, duty, (float)p.v_oc_v, DT_S);
            for (int i = 0; i < af.n_rotors; i++) {
                worst = fmax(worst, fabs(ob.phi_rad_s[i] - p.x.phi_rad_s[i]));
                top = fmax(top, p.x.phi_rad_s[i]);
            }
        }
        /* one RK4 step per ms on a >= 20 ms time constant: float rounding dominates */
        CHECK(worst < 2e-5 * top, "%s: worst %g rad/s of %g", af.name, worst, top);
    }
}

/* Run plant + observer with the observer told a wrong Vcc; returns the RMS
 * speed error over the last half. With gain 0 no correction is made. */
static double run_biased(const airframe_t *af, float gain, double noise_rad_s, double vcc_scale_plant)
{
    model_params_f mp;
    model_params_from_airframe_f(&mp, af);
    plant_t p;
    plant_init(&p, af, NULL);
    p.v_oc_v = vcc_scale_plant * af->vcc_v;
    rotor_observer_t ob;
    rotor_observer_init(&ob, af->n_rotors, gain > 0 ? gain : 1.0f, NULL);
    rng_t r = {777};
    float duty[AR_MAX_ROTORS], meas[AR_MAX_ROTORS];
    double se = 0;
    long cnt = 0;
    for (int k = 0; k < 800; k++) {
        for (int i = 0; i < af->n_rotors; i++)
            meas[i] = (float)(p.x.phi_rad_s[i] + noise_rad_s * rng_gauss(&r));
        if (gain > 0) rotor_observer_correct(&ob, meas, (1u << af->n_rotors) - 1);
        if (k >= 400)
            for (int i = 0; i < af->n_rotors; i++) {
                double e = ob.phi_rad_s[i] - p.x.phi_rad_s[i];
                se += e * e;
                cnt++;
            }
        next_duties(&r, k, af->n_rotors, duty);
        plant_period(&p, duty);
        rotor_observer_predict(&ob, &mp, duty, (float)af->vcc_v, DT_S); /* told the nominal Vcc */
    }
    return sqrt(se / (double)cnt);
}

TEST(converges_on_plant_data_with_a_wrong_vcc_and_noise)
{
    for (int a = 0; a < MTA_N_ALL; a++) {
        airframe_t af;
        mta_get(a, &af);
        model_params_d md;
        model_params_from_airframe_d(&md, &af);
        double phi_top = rotor_speed_steady_rad_s_d(&md, 1.0, af.vcc_v);
        double sigma = 0.01 * phi_top;                      /* 1% of full speed */
        double open = run_biased(&af, 0.0f, 0.0, 0.9);      /* prediction only, 10% Vcc error */
        double corr = run_biased(&af, 0.3f, 0.0, 0.9);      /* corrected, exact measurements */
        double noisy = run_biased(&af, 0.3f, sigma, 0.9);   /* corrected, noisy measurements */
        double clean = run_biased(&af, 0.3f, sigma, 1.0);   /* right Vcc, noisy: a filter */
        printf("    %-12s RMS error: open %.2f, corrected %.3f, +noise %.2f, right Vcc %.2f rad/s "
               "(noise %.2f)\n", af.name, open, corr, noisy, clean, sigma);
        CHECK(open > 0.02 * phi_top, "%s: the Vcc error should show: %g", af.name, open);
        CHECK(corr < 0.1 * open, "%s: corrected %g vs open %g", af.name, corr, open);
        CHECK(noisy < 0.3 * open, "%s: noisy %g vs open %g", af.name, noisy, open);
        CHECK(clean < 0.75 * sigma, "%s: filtered %g vs noise %g", af.name, clean, sigma);
    }
}

TEST(residual_jumps_when_a_plant_motor_is_cut)
{
    for (int a = 0; a < MTA_N_ALL; a++) {
        airframe_t af;
        mta_get(a, &af);
        model_params_f mp;
        model_params_from_airframe_f(&mp, &af);
        model_params_d md;
        model_params_from_airframe_d(&md, &af);
        double sigma = 0.005 * rotor_speed_steady_rad_s_d(&md, 1.0, af.vcc_v);
        plant_t p;
        plant_init(&p, &af, NULL);
        rotor_observer_t ob;
        rotor_observer_init(&ob, af.n_rotors, 0.3f, NULL);
        rng_t r = {99};
        float duty[AR_MAX_ROTORS], meas[AR_MAX_ROTORS];
        for (int i = 0; i < af.n_rotors; i++) duty[i] = 0.5f;
        const int cut = af.n_rotors / 2, k_cut = 500;
        /* a failure detector would average the residual: a 20-period moving
         * mean (noise ~ sigma / 4) must stay within 1 sigma of 0 on healthy
         * rotors and drop below -3 sigma on the cut one from 20 ms after */
        enum { WIN = 20 };
        double hist[AR_MAX_ROTORS][WIN] = {{0}};
        int false_before = 0, missed_after = 0, others_big = 0, n_after = 0;
        double mean_30ms = 0;
        for (int k = 0; k < 700; k++) {
            if (k == k_cut) p.motor_health[cut] = 0.0;
            for (int i = 0; i < af.n_rotors; i++)
                meas[i] = (float)(p.x.phi_rad_s[i] + sigma * rng_gauss(&r));
            rotor_observer_correct(&ob, meas, (1u << af.n_rotors) - 1);
            double mean[AR_MAX_ROTORS];
            for (int i = 0; i < af.n_rotors; i++) {
                hist[i][k % WIN] = ob.residual_rad_s[i];
                mean[i] = 0;
                for (int j = 0; j < WIN; j++) mean[i] += hist[i][j] / WIN;
            }
            if (k > 300 && k < k_cut && fabs(mean[cut]) > sigma) false_before++;
            if (k == k_cut + 30) mean_30ms = mean[cut];
            if (k >= k_cut + 20) {
                n_after++;
                if (!(mean[cut] < -3 * sigma)) missed_after++;
            }
            if (k > 300)
                for (int i = 0; i < af.n_rotors; i++)
                    if (i != cut && fabs(mean[i]) > sigma) others_big++;
            plant_period(&p, duty);
            rotor_observer_predict(&ob, &mp, duty, (float)af.vcc_v, DT_S);
        }
        printf("    %-12s cut rotor %d: mean residual %.1f sigma 30 ms after the cut\n", af.name,
               cut + 1, mean_30ms / sigma);
        CHECK(false_before == 0, "%s: %d false alarms before the cut", af.name, false_before);
        CHECK(missed_after == 0, "%s: residual small in %d of %d periods after", af.name,
              missed_after, n_after);
        CHECK(others_big == 0, "%s: healthy rotors flagged %d times", af.name, others_big);
    }
}

TEST(bad_input_is_ignored)
{
    airframe_t af;
    mta_parse(MTA_QUAD_X, &af);
    model_params_f mp;
    model_params_from_airframe_f(&mp, &af);
    rotor_observer_t ob, ref;
    float phi0[4] = {500, 500, 500, 500};
    rotor_observer_init(&ob, 4, NAN, phi0);
    CHECK(ob.gain == ROTOR_OBS_GAIN_DEFAULT, "gain %g", ob.gain);
    ref = ob;
    float meas[4] = {NAN, -3.0f, INFINITY, 400.0f};
    rotor_observer_correct(&ob, meas, 0xFu);
    CHECK(ob.measured_mask == 0x8u, "mask %x", ob.measured_mask);
    CHECK(ob.phi_rad_s[0] == 500 && ob.phi_rad_s[1] == 500 && ob.phi_rad_s[2] == 500, "bad meas used");
    CHECK_NEAR(ob.residual_rad_s[3], -100.0, 1e-4);
    CHECK_NEAR(ob.phi_rad_s[3], 500 - 30.0, 1e-3);
    /* NaN duty = ESC stop; NaN vcc = nominal; NaN dt = no step */
    float duty_nan[4] = {NAN, 0, 0, 0}, duty_zero[4] = {0, 0, 0, 0};
    rotor_observer_t a = ref, b = ref;
    rotor_observer_predict(&a, &mp, duty_nan, NAN, DT_S);
    rotor_observer_predict(&b, &mp, duty_zero, 12.4f, DT_S);
    CHECK(a.phi_rad_s[0] == b.phi_rad_s[0] && a.phi_rad_s[0] < 500, "NaN duty/vcc");
    a = ref;
    rotor_observer_predict(&a, &mp, duty_zero, 12.4f, NAN);
    CHECK(a.phi_rad_s[0] == 500, "NaN dt stepped");
    /* speeds never negative, even over a long step at zero duty */
    a = ref;
    rotor_observer_predict(&a, &mp, duty_zero, 12.4f, 0.5f);
    CHECK(a.phi_rad_s[0] >= 0, "negative speed %g", a.phi_rad_s[0]);
}

/* ---- fixed point ---- */

TEST(fixed_observer_tracks_the_float_one)
{
    double worst_duty = 0;
    for (int a = 0; a < MTA_N_ALL; a++) {
        airframe_t af;
        mta_get(a, &af);
        model_params_f mp;
        model_params_from_airframe_f(&mp, &af);
        motor_inv_fx_t c;
        CHECK(motor_inv_fx_init(&c, &mp, (float)af.duty_min, (float)af.duty_max, 0.0f, DT_S) == 0, "init");
        rotor_obs_fx_t ox;
        CHECK(rotor_obs_fx_init(&ox, &mp, &c, DT_S, 0.3f, af.motor_poles) == 0, "%s: fx init", af.name);
        rotor_observer_t of;
        rotor_observer_init(&of, af.n_rotors, 0.3f, NULL);
        plant_t p;
        plant_init(&p, &af, NULL);
        rng_t r = {4242u + (uint64_t)a};
        float duty[AR_MAX_ROTORS];
        double worst_phi = 0, af_worst_duty = 0;
        for (int k = 0; k < 3000; k++) {
            /* Vcc wanders over 0.7..1.1 nominal; measurements every third period */
            float vcc = (float)af.vcc_v * (0.9f + 0.2f * (float)sin(k * 0.003));
            if (k % 3 == 0) {
                float meas_f[AR_MAX_ROTORS];
                int32_t meas_q[AR_MAX_ROTORS];
                for (int i = 0; i < af.n_rotors; i++) {
                    meas_f[i] = (float)(p.x.phi_rad_s[i] * (1.0 + 0.01 * rng_gauss(&r)));
                    meas_q[i] = motor_fx_speed_q(&c, meas_f[i]);
                    meas_f[i] = motor_fx_speed_f(&c, meas_q[i]); /* both see the same number */
                }
                rotor_observer_correct(&of, meas_f, (1u << af.n_rotors) - 1);
                rotor_obs_fx_correct(&ox, meas_q, (1u << af.n_rotors) - 1);
            }
            next_duties(&r, k, af.n_rotors, duty);
            int32_t duty_q[AR_MAX_ROTORS];
            for (int i = 0; i < af.n_rotors; i++) {
                duty_q[i] = (int32_t)lrintf(duty[i] * Q_ONE(Q_DUTY_FRAC));
                duty[i] = motor_fx_duty_f(duty_q[i]);
            }
            p.v_oc_v = vcc;
            plant_period(&p, duty);
            rotor_observer_predict(&of, &mp, duty, vcc, DT_S);
            motor_fx_vcc_t v;
            motor_fx_vcc(&c, motor_fx_vcc_q(vcc), &v);
            rotor_obs_fx_predict(&ox, &v, duty_q);
            for (int i = 0; i < af.n_rotors; i++) {
                float pf = of.phi_rad_s[i], px = motor_fx_speed_f(&c, ox.phi_q[i]);
                worst_phi = fmax(worst_phi, fabs(pf - px) / c.phi_ref_rad_s);
                /* the same speed error seen as the duty that would hold it */
                double dd = fabs(rotor_duty_for_speed_f(&mp, pf, vcc) - rotor_duty_for_speed_f(&mp, px, vcc));
                af_worst_duty = fmax(af_worst_duty, dd);
            }
        }
        printf("    %-12s max |phi_fixed - phi_float| = %.2e phi_ref, as duty %.2e\n", af.name,
               worst_phi, af_worst_duty);
        CHECK(af_worst_duty <= 1e-3, "%s: %g", af.name, af_worst_duty);
        CHECK(worst_phi <= 1e-4, "%s: %g", af.name, worst_phi);
        worst_duty = fmax(worst_duty, af_worst_duty);
    }
    printf("    worst as duty %.2e (limit 1e-3)\n", worst_duty);
}

TEST(fixed_residual_jumps_when_a_motor_is_cut)
{
    airframe_t af;
    mta_get(MTA_N_SHIPPED - 1, &af); /* cf21_nano: the smallest numbers */
    model_params_f mp;
    model_params_from_airframe_f(&mp, &af);
    motor_inv_fx_t c;
    motor_inv_fx_init(&c, &mp, 0.0f, 1.0f, 0.0f, DT_S);
    rotor_obs_fx_t ox;
    CHECK(rotor_obs_fx_init(&ox, &mp, &c, DT_S, 0.3f, af.motor_poles) == 0, "init");
    plant_t p;
    plant_init(&p, &af, NULL);
    motor_fx_vcc_t v;
    motor_fx_vcc(&c, motor_fx_vcc_q((float)af.vcc_v), &v);
    float duty[4] = {0.55f, 0.55f, 0.55f, 0.55f};
    int32_t duty_q[4];
    for (int i = 0; i < 4; i++) duty_q[i] = (int32_t)lrintf(duty[i] * Q_ONE(Q_DUTY_FRAC));
    int32_t before = 0, after = 0, other = 0;
    for (int k = 0; k < 600; k++) {
        if (k == 400) p.motor_health[1] = 0.0;
        int32_t m[4];
        for (int i = 0; i < 4; i++) m[i] = motor_fx_speed_q(&c, (float)p.x.phi_rad_s[i]);
        rotor_obs_fx_correct(&ox, m, 0xF);
        if (k == 399) before = ox.residual_q[1];
        if (k == 450) { after = ox.residual_q[1]; other = ox.residual_q[2]; }
        for (int i = 0; i < 4; i++) duty[i] = motor_fx_duty_f(duty_q[i]);
        plant_period(&p, duty);
        rotor_obs_fx_predict(&ox, &v, duty_q);
    }
    double b = before / (double)Q_ONE(Q_SPEED_FRAC), aa = after / (double)Q_ONE(Q_SPEED_FRAC),
           o = other / (double)Q_ONE(Q_SPEED_FRAC);
    printf("    residual before %.2e, 50 ms after the cut %.3f, healthy rotor %.2e (phi_ref units)\n",
           b, aa, o);
    CHECK(fabs(b) < 1e-4 && fabs(o) < 1e-4, "before %g other %g", b, o);
    CHECK(aa < -0.01, "after %g", aa);
}

TEST(fixed_speed_of_dshot_period)
{
    airframe_t af;
    mta_parse(MTA_QUAD_X, &af);
    model_params_f mp;
    model_params_from_airframe_f(&mp, &af);
    motor_inv_fx_t c;
    motor_inv_fx_init(&c, &mp, 0.05f, 1.0f, 0.0f, DT_S);
    rotor_obs_fx_t ox;
    CHECK(rotor_obs_fx_init(&ox, &mp, &c, DT_S, 0.3f, 14) == 0, "init");
    /* 7 pole pairs: phi = 2 pi / (7 T_e) */
    for (uint32_t per = 60; per < 65408; per = per * 11 / 10 + 1) {
        double truth = 2 * 3.141592653589793 * 1e6 / (7.0 * per);
        if (truth > 7.9 * c.phi_ref_rad_s) { /* beyond Q4.28: saturates */
            CHECK(rotor_obs_fx_speed_of_period(&ox, per) == INT32_MAX, "period %u", (unsigned)per);
            continue;
        }
        double got = (double)rotor_obs_fx_speed_of_period(&ox, per) / Q_ONE(Q_SPEED_FRAC) * c.phi_ref_rad_s;
        CHECK_REL(got, truth, 2e-6);
    }
    CHECK(rotor_obs_fx_speed_of_period(&ox, 0) == 0, "stopped");
    CHECK(rotor_obs_fx_speed_of_period(&ox, 1) == INT32_MAX, "saturates");
    /* an odd pole count is refused in favour of 14 */
    rotor_obs_fx_t o2;
    rotor_obs_fx_init(&o2, &mp, &c, DT_S, 0.3f, 7);
    CHECK(o2.period_to_speed_q == ox.period_to_speed_q, "odd poles");
    /* a control period longer than the formats allow is refused */
    CHECK(rotor_obs_fx_init(&o2, &mp, &c, 1.0f, 0.3f, 14) == -1, "dt 1 s accepted");
}

int main(void)
{
    RUN(prediction_alone_follows_the_plant_with_the_right_vcc);
    RUN(converges_on_plant_data_with_a_wrong_vcc_and_noise);
    RUN(residual_jumps_when_a_plant_motor_is_cut);
    RUN(bad_input_is_ignored);
    RUN(fixed_observer_tracks_the_float_one);
    RUN(fixed_residual_jumps_when_a_motor_is_cut);
    RUN(fixed_speed_of_dshot_period);
    TEST_MAIN_END();
}
