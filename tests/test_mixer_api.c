/* tests/test_mixer_api.c - the mixer's calls for its other users (mixer.h):
 * mixer_set_priority (the allocation order a frame that must tilt to push
 * wants, and the flight stack's choice of it by geometry), mixer_probe (a
 * set-up solve on the order asked for, the one in use kept),
 * mixer_set_tilt with the fixed backend (prepared again by the mixer),
 * mixer_esc_value (duty -> ESC value for bench mode) and mixer_advance (the
 * observer under duties sent from elsewhere), against independent truth:
 * what each priority order means for a demand the rotors cannot meet, the
 * tilted rotors' effectiveness by Rodrigues' formula, the DShot and PWM spec
 * formulas worked by hand, and the loaded motor's analytic steady speed. */
#include <math.h>
#include <stdint.h>
#include "firmware/fc.h"
#include "mixer/mixer.h"
#include "mixer/mixer_fixed.h"
#include "tests/harness.h"
#include "tests/mixer_test_airframes.h"

TEST(force_over_yaw_keeps_thrust_when_yaw_cannot_be_met)
{
    airframe_t af;
    mta_load("quad_x", &af);
    mixer_t a, b;
    CHECK(mixer_init(&a, &af, NULL) == MIXER_OK && mixer_init(&b, &af, NULL) == MIXER_OK, "init");
    CHECK(mixer_set_priority(&b, MIXER_PRIO_FORCE_OVER_YAW) == MIXER_OK, "priority");
    CHECK(mixer_priority(&b) == MIXER_PRIO_FORCE_OVER_YAW && mixer_priority(&a) == MIXER_PRIO_DEFAULT, "orders %d %d",
          mixer_priority(&a), mixer_priority(&b));
    /* weights: forces up by 1e3, yaw down by 1e3, roll/pitch kept */
    const float *wa = mixer_allocator(&a)->w, *wb = mixer_allocator(&b)->w;
    for (int k = 0; k < 3; k++) CHECK_REL(wb[k], 1e3 * wa[k], 1e-5);
    CHECK_REL(wb[3], wa[3], 1e-6);
    CHECK_REL(wb[5], 1e-3 * wa[5], 1e-5);
    /* behaviour: hover thrust plus an impossible yaw torque. Default order
     * (yaw > forces) gives up thrust for yaw; forces > yaw keeps the thrust. */
    float w[6] = {0, 0, (float)(af.mass_kg * AR_GRAVITY_M_S2), 0, 0, 5.0f};
    mixer_input_t in;
    memset(&in, 0, sizeof in);
    memcpy(in.wrench, w, sizeof w);
    in.vcc_v = (float)af.vcc_v;
    in.dt_s = 0.001f;
    in.armed = 1;
    mixer_output_t oa, ob;
    mixer_step(&a, &in, &oa);
    mixer_step(&b, &in, &ob);
    double fz_miss_a = fabs(oa.wrench_unmet[2]), fz_miss_b = fabs(ob.wrench_unmet[2]);
    CHECK(fz_miss_b < 1e-3 * w[2], "forces first: fz missed by %g N", fz_miss_b);
    CHECK(fz_miss_a > 10.0 * fz_miss_b + 1e-3, "default order should trade thrust for yaw: %g vs %g", fz_miss_a,
          fz_miss_b);
    CHECK(ob.wrench_achieved[5] > 0.0f && ob.wrench_achieved[5] < oa.wrench_achieved[5],
          "yaw got less under forces first: %g vs %g", ob.wrench_achieved[5], oa.wrench_achieved[5]);
    /* back to the defaults */
    CHECK(mixer_set_priority(&b, MIXER_PRIO_DEFAULT) == MIXER_OK && mixer_priority(&b) == MIXER_PRIO_DEFAULT, "back");
    for (int k = 0; k < ALLOC_AXES; k++) CHECK_REL(mixer_allocator(&b)->w[k], mixer_allocator(&a)->w[k], 1e-6);
}

static fc_t fc; /* big: off the stack */

TEST(flight_stack_orders_priorities_by_geometry)
{
    /* flat frames must tilt to push sideways: forces before yaw; the
     * omnicopter pushes in every direction with zero torque: the defaults */
    const char *tilt[] = {"quad_x", "quad_plus", "hexa_x", "octo_x", "y6"};
    for (int k = 0; k < 5; k++) {
        airframe_t af;
        mta_load(tilt[k], &af);
        fc_init(&fc, &af, 0.001f);
        CHECK(fc.act.force_rank == 1, "%s: force rank %d", tilt[k], fc.act.force_rank);
        CHECK(mixer_priority(&fc.mix) == (af.has_alloc_weight ? MIXER_PRIO_DEFAULT : MIXER_PRIO_FORCE_OVER_YAW),
              "%s: order %d", tilt[k], mixer_priority(&fc.mix));
    }
    airframe_t af;
    mta_load("omnicopter", &af);
    fc_init(&fc, &af, 0.001f);
    CHECK(fc.act.force_rank == 3 && mixer_priority(&fc.mix) == MIXER_PRIO_DEFAULT, "omnicopter: rank %d, order %d",
          fc.act.force_rank, mixer_priority(&fc.mix));
    /* explicit weights are never reordered */
    mixer_t mx;
    mta_load("quad_x", &af);
    float wt[6] = {1, 1, 1, 100, 100, 10};
    mixer_config_t cfg;
    memset(&cfg, 0, sizeof cfg);
    cfg.weight = wt;
    CHECK(mixer_init(&mx, &af, &cfg) == MIXER_OK, "init weights");
    CHECK(mixer_set_priority(&mx, MIXER_PRIO_FORCE_OVER_YAW) == MIXER_OK && mixer_priority(&mx) == MIXER_PRIO_DEFAULT,
          "explicit weights reordered");
    CHECK(mixer_allocator(&mx)->w[5] == 10.0f, "weight %g", mixer_allocator(&mx)->w[5]);
}

TEST(esc_value_follows_the_protocol_specs)
{
    airframe_t af;
    mta_load("quad_x", &af);
    af.esc_protocol = AF_ESC_DSHOT600;
    mixer_t mx;
    CHECK(mixer_init(&mx, &af, NULL) == MIXER_OK, "dshot init");
    uint16_t v;
    float pw;
    /* DShot throttle: 48 + round(duty * 1999), 0 = stop */
    mixer_esc_value(&mx, 0.5f, 1, &v, &pw);
    CHECK(v == 48 + 1000 && pw == 0.0f, "dshot 0.5: %u %g", v, pw);
    mixer_esc_value(&mx, 1.0f, 1, &v, &pw);
    CHECK(v == 2047, "dshot 1: %u", v);
    mixer_esc_value(&mx, 0.0f, 1, &v, &pw);
    CHECK(v == 48, "dshot 0 running: %u", v);
    mixer_esc_value(&mx, 0.7f, 0, &v, &pw);
    CHECK(v == 0, "dshot stopped: %u", v);
    mixer_esc_value(&mx, NAN, 1, &v, &pw);
    CHECK(v == 0, "dshot NaN: %u", v);
    /* PWM 1000..2000 us: 1000 + 1000 duty, the minimum when stopped */
    af.esc_protocol = AF_ESC_PWM;
    af.pwm_min_us = 1000.0;
    af.pwm_max_us = 2000.0;
    af.esc_frame_hz = 400.0;
    CHECK(mixer_init(&mx, &af, NULL) == MIXER_OK, "pwm init");
    mixer_esc_value(&mx, 0.25f, 1, &v, &pw);
    CHECK(v == 0, "pwm value %u", v);
    CHECK_NEAR(pw, 1250.0, 1e-3);
    mixer_esc_value(&mx, 0.25f, 0, &v, &pw);
    CHECK_NEAR(pw, 1000.0, 1e-3);
    mixer_esc_value(&mx, 2.0f, 1, &v, &pw);
    CHECK_NEAR(pw, 2000.0, 1e-3);
}

TEST(advance_settles_at_the_loaded_steady_speed)
{
    /* under a constant duty the observer must settle where the loaded motor
     * does: Vcc alpha = K_t phi + (R/K_t) kappa C_L phi^2, solved here in
     * double from the airframe constants */
    airframe_t af;
    mta_load("quad_x", &af);
    mixer_t mx;
    CHECK(mixer_init(&mx, &af, NULL) == MIXER_OK, "init");
    float duty[AR_MAX_ROTORS] = {0.3f, 0.5f, 0.7f, 0.9f};
    for (int k = 0; k < 3000; k++) mixer_advance(&mx, duty, (float)af.vcc_v, 0.001f);
    for (int i = 0; i < 4; i++) {
        double a = af.r_motor_ohm / af.k_t * af.kappa_m * af.c_lift, b = af.k_t, c = -af.vcc_v * duty[i];
        double phi = (-b + sqrt(b * b - 4 * a * c)) / (2 * a);
        CHECK_REL(mixer_speeds(&mx)[i], phi, 2e-6);
    }
    /* and it is the step mixer_step itself takes when disarmed (duty 0) */
    mixer_t m2 = mx;
    float zero[AR_MAX_ROTORS] = {0};
    mixer_advance(&mx, zero, (float)af.vcc_v, 0.001f);
    mixer_input_t in;
    memset(&in, 0, sizeof in);
    in.vcc_v = (float)af.vcc_v;
    in.dt_s = 0.001f;
    mixer_output_t out;
    mixer_step(&m2, &in, &out);
    for (int i = 0; i < 4; i++) CHECK(mixer_speeds(&mx)[i] == mixer_speeds(&m2)[i], "rotor %d", i);
}

/* mixer_probe solves on the order it is asked for, whichever is in use, and
 * leaves the one in use as it was. Truth as in the first test: with hover
 * thrust and a yaw torque the rotors cannot give, forces before yaw keeps
 * the thrust, the default order gives some up. */
TEST(probe_uses_the_order_asked_for_and_keeps_the_one_in_use)
{
    airframe_t af;
    mta_load("quad_x", &af);
    mixer_t mx;
    CHECK(mixer_init(&mx, &af, NULL) == MIXER_OK, "init");
    const float w[6] = {0, 0, (float)(af.mass_kg * AR_GRAVITY_M_S2), 0, 0, 5.0f};
    float lo[AR_MAX_ROTORS], hi[AR_MAX_ROTORS];
    mixer_nominal_bounds(&mx, 0, lo, hi);
    alloc_result_t r_foy, r_def;
    CHECK(mixer_probe(&mx, MIXER_PRIO_FORCE_OVER_YAW, w, lo, hi, &r_foy) >= 0, "probe, forces first");
    CHECK(mixer_priority(&mx) == MIXER_PRIO_DEFAULT, "the order in use is kept");
    CHECK(mixer_probe(&mx, MIXER_PRIO_DEFAULT, w, lo, hi, &r_def) >= 0, "probe, default order");
    CHECK(fabs(r_foy.unmet[2]) < 1e-3 * w[2], "forces first: fz missed by %g N", fabs(r_foy.unmet[2]));
    CHECK(fabs(r_def.unmet[2]) > 10.0 * fabs(r_foy.unmet[2]) + 1e-3, "default: fz missed by %g N",
          fabs(r_def.unmet[2]));
    /* the flight's step still runs the default order */
    mixer_input_t in;
    memset(&in, 0, sizeof in);
    memcpy(in.wrench, w, sizeof w);
    in.vcc_v = (float)af.vcc_v;
    in.dt_s = 0.001f;
    in.armed = 1;
    mixer_output_t o;
    mixer_step(&mx, &in, &o);
    CHECK(fabs(o.wrench_unmet[2]) > 10.0 * fabs(r_foy.unmet[2]) + 1e-3, "step after the probes: fz missed by %g N",
          fabs(o.wrench_unmet[2]));
    /* the bounds of a failed rotor are [0, 0] */
    mixer_nominal_bounds(&mx, 1u << 2, lo, hi);
    CHECK(lo[2] == 0.0f && hi[2] == 0.0f && hi[1] > lo[1] && lo[1] > 0.0f, "failed rotor bounds");
}

/* A hexa whose rotors tilt about their arms (10 deg steps of the tilt give
 * a side force): radius 0.2 m, quad_x's motors. */
static const char TILTING_HEXA[] =
    "name tilting_hexa\nmass 1.5\ninertia 0.02 0.02 0.04 0 0 0\nc_lift 8.9e-6\nkappa 0.016\n"
    "k_t 0.0104\nr_motor 0.10\nj_rotor 3.0e-5\nvcc 12.4\n"
    "rotor 0.2 0 0 0 0 1 cw 1 0 0\n"
    "rotor 0.1 0.173205 0 0 0 1 ccw 0.5 0.866025 0\n"
    "rotor -0.1 0.173205 0 0 0 1 cw -0.5 0.866025 0\n"
    "rotor -0.2 0 0 0 0 1 ccw -1 0 0\n"
    "rotor -0.1 -0.173205 0 0 0 1 cw -0.5 -0.866025 0\n"
    "rotor 0.1 -0.173205 0 0 0 1 ccw 0.5 -0.866025 0\n"
    "duty_min 0.05\nduty_max 1.0\nesc_protocol dshot600\nmotor_poles 14\n";

/* After a tilt change the fixed-point backend runs on the new geometry
 * without its caller preparing it again. Truth: the effectiveness of the
 * tilted rotors by Rodrigues' formula (k = z cos t + (n x z) sin t, torque
 * p x k + kappa spin k), worked here in double: the fixed backend's thrusts
 * must give the wanted wrench, a side force the untilted frame cannot make. */
TEST(a_tilt_change_prepares_the_fixed_backend_again)
{
    airframe_t af;
    af_error_t e;
    CHECK(airframe_parse(TILTING_HEXA, sizeof TILTING_HEXA - 1, &af, &e) == 0, "fixture: line %d %s", e.line, e.msg);
    mixer_t mx;
    CHECK(mixer_init(&mx, &af, NULL) == MIXER_OK, "init");
    CHECK(mixer_use_backend(&mx, &mixer_backend_fixed, 0.001f) == MIXER_OK &&
              mixer_backend(&mx) == &mixer_backend_fixed, "fixed backend");
    float th[6] = {0.2f, -0.2f, 0.2f, -0.2f, 0.2f, -0.2f};
    CHECK(mixer_set_tilt(&mx, th) == MIXER_OK && mixer_backend(&mx) == &mixer_backend_fixed, "tilted, still fixed");
    double weight = af.mass_kg * AR_GRAVITY_M_S2;
    mixer_input_t in = {{1.0f, 0.5f, (float)weight, 0, 0, 0}, 12.4f, NULL, 1e-3f, 0, 1};
    mixer_output_t out;
    mixer_step(&mx, &in, &out);
    double achieved[6] = {0};
    for (int i = 0; i < 6; i++) {
        const double *n = af.rotor[i].tilt_axis, *p = af.rotor[i].pos_m, t = (double)th[i];
        double k[3] = {n[1] * sin(t), -n[0] * sin(t), cos(t)};
        double pxk[3] = {p[1] * k[2] - p[2] * k[1], p[2] * k[0] - p[0] * k[2], p[0] * k[1] - p[1] * k[0]};
        for (int a = 0; a < 3; a++) {
            achieved[a] += k[a] * out.thrust_n[i];
            achieved[3 + a] += (pxk[a] + af.kappa_m * af.rotor[i].spin * k[a]) * out.thrust_n[i];
        }
    }
    for (int a = 0; a < 6; a++)
        CHECK(fabs(achieved[a] - in.wrench[a]) < 2e-3 * weight, "axis %d: %.5f of %.5f", a, achieved[a], in.wrench[a]);
}

int main(void)
{
    RUN(force_over_yaw_keeps_thrust_when_yaw_cannot_be_met);
    RUN(flight_stack_orders_priorities_by_geometry);
    RUN(esc_value_follows_the_protocol_specs);
    RUN(advance_settles_at_the_loaded_steady_speed);
    RUN(probe_uses_the_order_asked_for_and_keeps_the_one_in_use);
    RUN(a_tilt_change_prepares_the_fixed_backend_again);
    TEST_MAIN_END();
}
