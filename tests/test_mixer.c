/* tests/test_mixer.c - the whole mixer chain (mixer.h) against independent truth:
 * the hover duty worked from the airframe constants, the double model's own
 * wrench (model_wrench_d) at the plant's steady state under the mixer's
 * duties, a closed chain with the double plant, the rank of each shipped
 * airframe's geometry, the ESC spec formulas, and safe output on bad input. */
#include <math.h>
#include <stdint.h>
#include "host_sim/plant.h"
#include "mixer/dshot.h"
#include "mixer/mixer.h"
#include "tests/harness.h"
#include "tests/mixer_test_airframes.h"

static void hover_wrench(const airframe_t *af, float w[6])
{
    for (int k = 0; k < 6; k++) w[k] = 0.0f;
    w[2] = (float)(af->mass_kg * AR_GRAVITY_M_S2);
}

/* steady-state wrench of the double model under duties at vcc: each rotor at
 * its steady speed for its duty, then model_wrench_d (seed Eq. 9) */
static void plant_steady_wrench(const airframe_t *af, const float *duty, double vcc, double w[6])
{
    model_params_d md;
    model_params_from_airframe_d(&md, af);
    double phi[AR_MAX_ROTORS], d[AR_MAX_ROTORS];
    for (int i = 0; i < af->n_rotors; i++) {
        d[i] = duty[i];
        phi[i] = rotor_speed_steady_rad_s_d(&md, d[i], vcc);
    }
    model_wrench_d(&md, phi, d, vcc, &w[0], &w[3]);
}

static double arm_m(const airframe_t *af)
{
    double s = 0;
    for (int i = 0; i < af->n_rotors; i++)
        s += sqrt(af->rotor[i].pos_m[0] * af->rotor[i].pos_m[0] + af->rotor[i].pos_m[1] * af->rotor[i].pos_m[1] +
                  af->rotor[i].pos_m[2] * af->rotor[i].pos_m[2]);
    return s / af->n_rotors;
}

TEST(hover_on_quad_x_gives_the_analytic_duty)
{
    airframe_t af;
    mta_load("quad_x", &af);
    mixer_config_t cfg = {-1.0f, 0, 0, NULL, 0, 0}; /* no lag term: the steady duty */
    mixer_t mx;
    CHECK(mixer_init(&mx, &af, &cfg) == MIXER_OK, "init");
    mixer_input_t in = {{0}, 12.4f, NULL, 1e-3f, 0, 1};
    hover_wrench(&af, in.wrench);
    mixer_output_t out;
    CHECK(mixer_step(&mx, &in, &out) == ALLOC_OK, "status %d", out.alloc_status);
    /* by hand: f = m g / 4, phi = sqrt(f / C_L), alpha = (K_t phi + (R/K_t) kappa C_L phi^2) / Vcc */
    double f = 9.80665 / 4, phi = sqrt(f / 8.9e-6);
    double alpha = (0.0104 * phi + 0.10 / 0.0104 * 0.016 * 8.9e-6 * phi * phi) / 12.4;
    for (int i = 0; i < 4; i++) {
        CHECK_REL(out.thrust_n[i], f, 1e-5);
        CHECK_REL(out.speed_rad_s[i], phi, 1e-5);
        CHECK_NEAR(out.duty[i], alpha, 3e-6);
        CHECK_NEAR(out.duty[i], 0.4706, 5e-5);
        /* DShot600: value = 48 + round(duty 1999) (dshot.h, from the DShot spec) */
        CHECK(out.dshot_value[i] == 48 + (int)lround(alpha * 1999), "dshot %u", out.dshot_value[i]);
    }
    for (int k = 0; k < 6; k++) {
        CHECK_NEAR(out.wrench_achieved[k], in.wrench[k], 1e-4);
        CHECK_NEAR(out.wrench_unmet[k], 0, 1e-4);
    }
    CHECK(out.at_min_mask == 0 && out.at_max_mask == 0 && out.duty_sat_mask == 0, "saturation");
}

/* For every airframe, wrenches it can produce: the double model at the
 * steady state of the mixer's duties produces the wanted wrench. */
TEST(steady_duties_produce_the_wanted_wrench_in_the_double_model)
{
    int infeasible = 0;
    for (int a = 0; a < MTA_N_ALL; a++) {
        airframe_t af;
        mta_get(a, &af);
        mixer_config_t cfg = {-1.0f, 0, 0, NULL, 0, 0};
        mixer_t mx;
        CHECK(mixer_init(&mx, &af, &cfg) == MIXER_OK, "%s: init", af.name);
        alloc_rank_t rk;
        mixer_rank(&mx, &rk);
        double mg = af.mass_kg * AR_GRAVITY_M_S2, arm = arm_m(&af);
        /* hover, then hover plus small pushes on every axis the frame controls */
        for (int c = 0; c < 7; c++) {
            for (double vs = 0.8; vs <= 1.1001; vs += 0.3) {
                mixer_input_t in = {{0}, (float)(vs * af.vcc_v), NULL, 1e-3f, 0, 1};
                hover_wrench(&af, in.wrench);
                if (c > 0) {
                    int k = c - 1;
                    if (rk.uncontrollable_axes & (1u << k)) continue;
                    in.wrench[k] += (float)(k < 3 ? 0.05 * mg : (k == 5 ? 0.005 : 0.03) * mg * arm);
                }
                mixer_output_t out;
                mixer_step(&mx, &in, &out);
                /* ALLOC_CAPPED (iteration cap) is usable output too */
                CHECK(out.alloc_status >= 0, "%s case %d: status %d", af.name, c, out.alloc_status);
                double w[6];
                plant_steady_wrench(&af, out.duty, vs * af.vcc_v, w);
                /* where a case is out of reach (only the omnicopter, whose
                 * margins are the thinnest, may come near on a flat battery)
                 * the allocator must say so, and the model must still produce
                 * what the mixer reports as achieved */
                int feasible = out.sat_axes == 0;
                if (!feasible) {
                    infeasible++;
                    printf("    not reachable: %s case %d at %.1f Vcc (alloc status %d)\n", af.name, c,
                           vs, out.alloc_status);
                    CHECK(strcmp(af.name, "omnicopter") == 0, "%s case %d cannot be met", af.name, c);
                }
                for (int k = 0; k < 6; k++) {
                    double tol = 2e-5 * mg * (k < 3 ? 1 : arm);
                    CHECK_NEAR(w[k], out.wrench_achieved[k], tol);
                    if (feasible) CHECK_NEAR(out.wrench_achieved[k], in.wrench[k], tol);
                    else CHECK_NEAR(out.wrench_achieved[k] + out.wrench_unmet[k], in.wrench[k], tol);
                }
                for (int i = 0; i < af.n_rotors; i++)
                    CHECK(out.duty[i] >= af.duty_min && out.duty[i] <= af.duty_max, "%s duty %g",
                          af.name, out.duty[i]);
            }
        }
    }
    printf("    %d cases out of reach\n", infeasible);
}

TEST(rank_and_controllable_directions_of_the_shipped_airframes)
{
    struct { const char *name; int rank; uint8_t unctrl; } want[] = {
        {"quad_x", 4, 0x3}, {"quad_plus", 4, 0x3}, {"hexa_x", 4, 0x3}, {"octo_x", 4, 0x3},
        {"y6", 4, 0x3},     {"cf21_nano", 4, 0x3}, {"tilted_hexa", 6, 0}, {"omnicopter", 6, 0},
    };
    for (size_t a = 0; a < sizeof want / sizeof want[0]; a++) {
        airframe_t af;
        mta_load(want[a].name, &af);
        mixer_t mx;
        CHECK(mixer_init(&mx, &af, NULL) == MIXER_OK, "init");
        alloc_rank_t rk;
        int r = mixer_rank(&mx, &rk);
        printf("    %-12s rank %d, uncontrollable axes 0x%02x\n", af.name, r, rk.uncontrollable_axes);
        CHECK(r == want[a].rank, "%s: rank %d, want %d", af.name, r, want[a].rank);
        CHECK(rk.uncontrollable_axes == want[a].unctrl, "%s: axes 0x%x", af.name, rk.uncontrollable_axes);
    }
}

/* Closed chain: mixer at 1 kHz (observer corrected by the plant's speeds) and
 * the double plant at 0.1 ms. A roll-torque step on hover: the plant's
 * torque settles on the wanted one, faster with the lag compensation. */
static double roll_step_t90(const airframe_t *af, float lag_s, double *final_err)
{
    mixer_config_t cfg = {lag_s, 0.3f, 0, NULL, 0, 0};
    mixer_t mx;
    mixer_init(&mx, af, &cfg);
    model_params_d md;
    model_params_from_airframe_d(&md, af);
    plant_t p;
    plant_init(&p, af, NULL);
    int n = af->n_rotors;
    /* start in steady hover */
    mixer_input_t in = {{0}, (float)af->vcc_v, NULL, 1e-3f, 0, 1};
    hover_wrench(af, in.wrench);
    mixer_output_t out;
    mixer_step(&mx, &in, &out);
    for (int i = 0; i < n; i++) p.x.phi_rad_s[i] = out.speed_rad_s[i];
    mixer_reset(&mx, out.speed_rad_s);
    const double tau_want = 0.1 * af->mass_kg * AR_GRAVITY_M_S2 * arm_m(af);
    in.wrench[3] = (float)tau_want;
    double t90 = -1, tau = 0;
    for (int k = 0; k < 600; k++) {
        float meas[AR_MAX_ROTORS];
        for (int i = 0; i < n; i++) meas[i] = (float)p.x.phi_rad_s[i];
        mixer_observe(&mx, meas, (1u << n) - 1);
        mixer_step(&mx, &in, &out);
        double d[AR_MAX_ROTORS];
        for (int i = 0; i < n; i++) d[i] = out.duty[i];
        plant_set_duty(&p, d);
        for (int s = 0; s < 10; s++) {
            plant_step(&p, 1e-4);
            double f[3], t[3];
            model_wrench_d(&md, p.x.phi_rad_s, d, p.vcc_v, f, t);
            tau = t[0];
            if (t90 < 0 && tau >= 0.9 * tau_want) t90 = k * 1e-3 + (s + 1) * 1e-4;
        }
    }
    *final_err = fabs(tau - tau_want) / tau_want;
    return t90;
}

TEST(closed_chain_with_the_plant_settles_and_lag_compensation_is_faster)
{
    const char *names[] = {"quad_x", "hexa_x", "octo_x", "cf21_nano"};
    for (size_t a = 0; a < 4; a++) {
        airframe_t af;
        mta_load(names[a], &af);
        double e_plain, e_comp;
        double t_plain = roll_step_t90(&af, -1.0f, &e_plain);
        double t_comp = roll_step_t90(&af, 0.0f, &e_comp);
        printf("    %-10s roll-torque step: t90 %.1f ms plain, %.1f ms lag-compensated; final error "
               "%.1e / %.1e\n", af.name, t_plain * 1e3, t_comp * 1e3, e_plain, e_comp);
        CHECK(t_plain > 0 && t_comp > 0, "%s: never reached", af.name);
        CHECK(t_comp < 0.5 * t_plain, "%s: %g vs %g", af.name, t_comp, t_plain);
        CHECK(e_plain < 1e-4 && e_comp < 1e-4, "%s: final %g %g", af.name, e_plain, e_comp);
    }
}

/* Reachable bounds: spinning up from rest, the allocator is only offered what
 * the rotors reach in one period; the chain with the plant still gets there. */
TEST(rate_bounds_spin_up_from_rest)
{
    airframe_t af;
    mta_load("quad_x", &af);
    mixer_config_t cfg = {0.0f, 0.3f, 1, NULL, 0, 0};
    mixer_t mx;
    mixer_init(&mx, &af, &cfg);
    model_params_d md;
    model_params_from_airframe_d(&md, &af);
    plant_t p;
    plant_init(&p, &af, NULL);
    mixer_input_t in = {{0}, 12.4f, NULL, 1e-3f, 0, 1};
    hover_wrench(&af, in.wrench);
    mixer_output_t out;
    double first_max = -1, first_unmet = 0;
    for (int k = 0; k < 400; k++) {
        float meas[4];
        for (int i = 0; i < 4; i++) meas[i] = (float)p.x.phi_rad_s[i];
        mixer_observe(&mx, meas, 0xF);
        mixer_step(&mx, &in, &out);
        if (k == 0) { first_max = out.thrust_max_n[0]; first_unmet = out.wrench_unmet[2]; }
        double d[4];
        for (int i = 0; i < 4; i++) d[i] = out.duty[i];
        plant_set_duty(&p, d);
        for (int s = 0; s < 10; s++) plant_step(&p, 1e-4);
    }
    /* from rest at full duty for 1 ms: phi ~ (K_t Vcc / (R J)) dt = 43 rad/s, f ~ 0.016 N */
    CHECK(first_max > 0.005 && first_max < 0.05, "first bound %g", first_max);
    CHECK(first_unmet > 9.0, "first unmet fz %g", first_unmet);
    double f[3], t[3];
    model_wrench_d(&md, p.x.phi_rad_s, p.duty_esc, p.vcc_v, f, t);
    CHECK_REL(f[2], af.mass_kg * AR_GRAVITY_M_S2, 1e-4);
    CHECK_NEAR(out.wrench_unmet[2], 0, 1e-3);
}

TEST(failed_rotor_is_left_out)
{
    airframe_t af;
    mta_load("hexa_x", &af);
    mixer_config_t cfg = {-1.0f, 0, 0, NULL, 0, 0};
    mixer_t mx;
    mixer_init(&mx, &af, &cfg);
    mixer_input_t in = {{0}, 12.4f, NULL, 1e-3f, 1u << 0, 1};
    hover_wrench(&af, in.wrench);
    mixer_output_t out;
    mixer_step(&mx, &in, &out);
    CHECK(out.thrust_n[0] == 0 && out.duty[0] == 0 && out.dshot_value[0] == DSHOT_VALUE_STOP,
          "failed rotor: f %g duty %g dshot %u", out.thrust_n[0], out.duty[0], out.dshot_value[0]);
    CHECK(out.thrust_min_n[0] == 0 && out.thrust_max_n[0] == 0, "bounds");
    /* a hexa without one rotor still holds thrust, roll and pitch (yaw is what gives) */
    double w[6];
    plant_steady_wrench(&af, out.duty, 12.4, w);
    double mg = af.mass_kg * AR_GRAVITY_M_S2;
    CHECK_NEAR(w[2], mg, 1e-3 * mg);
    CHECK_NEAR(w[3], 0, 1e-3);
    CHECK_NEAR(w[4], 0, 1e-3);
    for (int k = 0; k < 6; k++) CHECK_NEAR(out.wrench_achieved[k] + out.wrench_unmet[k], in.wrench[k], 1e-4);
    /* a quad without a rotor cannot: the unmet part and the saturation say so */
    mta_load("quad_x", &af);
    mixer_init(&mx, &af, &cfg);
    hover_wrench(&af, in.wrench);
    in.failed_mask = 1u << 2;
    mixer_step(&mx, &in, &out);
    double unmet = 0;
    for (int k = 0; k < 6; k++) unmet += fabs(out.wrench_unmet[k]);
    CHECK(unmet > 1e-3 && out.sat_axes != 0, "unmet %g sat 0x%x", unmet, out.sat_axes);
    CHECK(out.thrust_n[2] == 0 && out.duty[2] == 0, "failed rotor");
}

TEST(too_much_wanted_saturates_within_bounds)
{
    airframe_t af;
    mta_load("quad_x", &af);
    mixer_t mx;
    mixer_init(&mx, &af, NULL);
    mixer_input_t in = {{0, 0, 200.0f, 5.0f, 0, 0}, 11.0f, NULL, 1e-3f, 0, 1};
    mixer_output_t out;
    mixer_step(&mx, &in, &out);
    for (int i = 0; i < 4; i++) {
        CHECK(out.thrust_n[i] >= out.thrust_min_n[i] - 1e-6f && out.thrust_n[i] <= out.thrust_max_n[i] + 1e-6f,
              "rotor %d thrust %g outside [%g, %g]", i, out.thrust_n[i], out.thrust_min_n[i], out.thrust_max_n[i]);
        CHECK(out.duty[i] >= 0.05f && out.duty[i] <= 1.0f, "duty %g", out.duty[i]);
    }
    CHECK(out.at_max_mask != 0 && out.sat_axes != 0, "flags %x %x", out.at_max_mask, out.sat_axes);
    for (int k = 0; k < 6; k++) CHECK_NEAR(out.wrench_achieved[k] + out.wrench_unmet[k], in.wrench[k], 1e-4);
}

TEST(battery_compensation_holds_the_thrust)
{
    airframe_t af;
    mta_load("quad_x", &af);
    mixer_config_t cfg = {-1.0f, 0, 0, NULL, 0, 0};
    mixer_t mx;
    mixer_init(&mx, &af, &cfg);
    float prev = 0;
    for (double v = 13.6; v >= 8.6; v -= 1.0) {
        mixer_input_t in = {{0}, (float)v, NULL, 1e-3f, 0, 1};
        hover_wrench(&af, in.wrench);
        mixer_output_t out;
        mixer_step(&mx, &in, &out);
        CHECK(out.duty[0] > prev, "duty must rise as Vcc falls: %g after %g", out.duty[0], prev);
        prev = out.duty[0];
        double w[6];
        plant_steady_wrench(&af, out.duty, v, w);
        CHECK_REL(w[2], af.mass_kg * AR_GRAVITY_M_S2, 2e-5);
    }
}

TEST(esc_values_follow_the_protocol_formulas)
{
    airframe_t af;
    mta_load("cf21_nano", &af); /* PWM 1000-2000 us */
    mixer_config_t cfg = {-1.0f, 0, 0, NULL, 0, 0};
    mixer_t mx;
    CHECK(mixer_init(&mx, &af, &cfg) == MIXER_OK, "init");
    mixer_input_t in = {{0}, 3.7f, NULL, 1e-3f, 0, 1};
    hover_wrench(&af, in.wrench);
    mixer_output_t out;
    mixer_step(&mx, &in, &out);
    for (int i = 0; i < 4; i++) {
        CHECK_NEAR(out.pulse_us[i], 1000.0 + 1000.0 * out.duty[i], 1e-3);
        CHECK(out.dshot_value[i] == 0, "dshot on pwm");
    }
    af.esc_protocol = AF_ESC_ONESHOT125;    /* 125 + 125 duty us */
    CHECK(mixer_init(&mx, &af, &cfg) == MIXER_OK, "init oneshot");
    mixer_step(&mx, &in, &out);
    CHECK_NEAR(out.pulse_us[1], 125.0 + 125.0 * out.duty[1], 1e-4);
    af.esc_protocol = AF_ESC_MULTISHOT;     /* 5 + 20 duty us */
    CHECK(mixer_init(&mx, &af, &cfg) == MIXER_OK, "init multishot");
    mixer_step(&mx, &in, &out);
    CHECK_NEAR(out.pulse_us[2], 5.0 + 20.0 * out.duty[2], 1e-5);
    af.esc_protocol = AF_ESC_PWM;
    af.esc_frame_hz = 5000;                 /* 2 ms pulses cannot repeat at 5 kHz */
    CHECK(mixer_init(&mx, &af, &cfg) == MIXER_ERR_ESC, "impossible PWM rate accepted");
}

TEST(disarmed_stops_everything)
{
    airframe_t af;
    mta_load("quad_x", &af);
    mixer_t mx;
    mixer_init(&mx, &af, NULL);
    mixer_input_t in = {{0}, 12.4f, NULL, 1e-3f, 0, 0};
    hover_wrench(&af, in.wrench);
    mixer_output_t out;
    mixer_step(&mx, &in, &out);
    for (int i = 0; i < 4; i++)
        CHECK(out.duty[i] == 0 && out.dshot_value[i] == 0 && out.thrust_n[i] == 0, "rotor %d", i);
    CHECK(out.wrench_unmet[2] == in.wrench[2], "unmet");
}

TEST(bad_input_gives_safe_output)
{
    airframe_t af;
    mta_load("quad_x", &af);
    mixer_t mx;
    mixer_init(&mx, &af, NULL);
    mixer_input_t in = {{0, 0, NAN, 0, 0, 0}, NAN, NULL, NAN, 0xFFFF0000u, 1};
    mixer_output_t out;
    int st = mixer_step(&mx, &in, &out);
    CHECK(st == ALLOC_ERR_INPUT, "status %d", st);
    for (int i = 0; i < 4; i++) {
        CHECK(fm_isfinitef(out.duty[i]) && out.duty[i] >= 0 && out.duty[i] <= 1, "duty %g", out.duty[i]);
        CHECK(out.dshot_value[i] == 0 || (out.dshot_value[i] >= 48 && out.dshot_value[i] <= 2047), "dshot");
    }
    /* NaN speed estimates: no lag term (the steady duty) */
    float bad_phi[4] = {NAN, NAN, NAN, NAN};
    mixer_input_t in2 = {{0}, 12.4f, bad_phi, 1e-3f, 0, 1};
    hover_wrench(&af, in2.wrench);
    mixer_step(&mx, &in2, &out);
    CHECK_NEAR(out.duty[0], 0.47061, 1e-4);
    /* a NaN tilt is refused and the mixer keeps working */
    float tilt[4] = {NAN, 0, 0, 0};
    CHECK(mixer_set_tilt(&mx, tilt) != MIXER_OK, "NaN tilt accepted");
    mixer_step(&mx, &in2, &out);
    CHECK(out.alloc_status == ALLOC_OK, "after refused tilt %d", out.alloc_status);
    /* airframe with no rotors */
    airframe_t empty = af;
    empty.n_rotors = 0;
    CHECK(mixer_init(&mx, &empty, NULL) == MIXER_ERR_AIRFRAME, "no rotors");
}

/* A hexa whose rotors tilt about their arms (tilt axes radial): B follows
 * model_set_tilt_f, checked against Rodrigues' formula worked here in double,
 * and tilting in alternate directions makes all six axes controllable. */
static const char TILT_HEXA[] =
    "name tilt_hexa\nmass 1.8\ninertia 0.03 0.03 0.06 0 0 0\nc_lift 8.9e-6\nkappa 0.016\n"
    "k_t 0.0104\nr_motor 0.10\nj_rotor 3.0e-5\nvcc 12.4\n"
    "rotor 0.2 0 0 0 0 1 cw 1 0 0\n"
    "rotor 0.1 0.173205 0 0 0 1 ccw 0.5 0.866025 0\n"
    "rotor -0.1 0.173205 0 0 0 1 cw -0.5 0.866025 0\n"
    "rotor -0.2 0 0 0 0 1 ccw -1 0 0\n"
    "rotor -0.1 -0.173205 0 0 0 1 cw -0.5 -0.866025 0\n"
    "rotor 0.1 -0.173205 0 0 0 1 ccw 0.5 -0.866025 0\n";

TEST(tilt_rebuilds_the_effectiveness)
{
    airframe_t af;
    mta_parse(TILT_HEXA, &af);
    mixer_t mx;
    CHECK(mixer_init(&mx, &af, NULL) == MIXER_OK, "init");
    alloc_rank_t rk;
    CHECK(mixer_rank(&mx, &rk) == 4, "untilted rank %d", rk.rank);
    float th[6] = {0.3f, -0.3f, 0.3f, -0.3f, 0.3f, -0.3f};
    CHECK(mixer_set_tilt(&mx, th) == MIXER_OK, "tilt");
    for (int i = 0; i < 6; i++) {
        /* Rodrigues: k = z cos t + (n x z) sin t (n perpendicular to z) */
        const double *n = af.rotor[i].tilt_axis, *p = af.rotor[i].pos_m;
        double k[3] = {n[1] * sin((double)th[i]), -n[0] * sin((double)th[i]), cos((double)th[i])};
        double pxk[3] = {p[1] * k[2] - p[2] * k[1], p[2] * k[0] - p[0] * k[2], p[0] * k[1] - p[1] * k[0]};
        for (int a = 0; a < 3; a++) {
            CHECK_NEAR(mx.B[a][i], k[a], 1e-6);
            CHECK_NEAR(mx.B[3 + a][i], pxk[a] + 0.016 * af.rotor[i].spin * k[a], 1e-6);
        }
    }
    CHECK(mixer_rank(&mx, &rk) == 6, "tilted rank %d", rk.rank);
    /* and the mixer now produces a sideways force while level */
    mixer_config_t cfg = {-1.0f, 0, 0, NULL, 0, 0};
    mixer_init(&mx, &af, &cfg);
    mixer_set_tilt(&mx, th);
    mixer_input_t in = {{1.0f, 0, (float)(1.8 * AR_GRAVITY_M_S2), 0, 0, 0}, 12.4f, NULL, 1e-3f, 0, 1};
    mixer_output_t out;
    mixer_step(&mx, &in, &out);
    for (int k = 0; k < 6; k++) CHECK_NEAR(out.wrench_achieved[k], in.wrench[k], 1e-4);
    CHECK(mixer_set_tilt(&mx, NULL) == MIXER_OK && mixer_rank(&mx, &rk) == 4, "untilt");
}

TEST(observer_residual_through_the_mixer)
{
    airframe_t af;
    mta_load("quad_x", &af);
    mixer_t mx;
    mixer_init(&mx, &af, NULL);
    float phi[4] = {500, 500, 500, 500};
    mixer_reset(&mx, phi);
    float meas[4] = {500, 400, 500, 500};
    mixer_observe(&mx, meas, 0xF);
    const float *r = mixer_residuals(&mx);
    CHECK_NEAR(r[1], -100.0, 1e-4);
    CHECK_NEAR(r[0], 0.0, 1e-6);
}

int main(void)
{
    RUN(hover_on_quad_x_gives_the_analytic_duty);
    RUN(steady_duties_produce_the_wanted_wrench_in_the_double_model);
    RUN(rank_and_controllable_directions_of_the_shipped_airframes);
    RUN(closed_chain_with_the_plant_settles_and_lag_compensation_is_faster);
    RUN(rate_bounds_spin_up_from_rest);
    RUN(failed_rotor_is_left_out);
    RUN(too_much_wanted_saturates_within_bounds);
    RUN(battery_compensation_holds_the_thrust);
    RUN(esc_values_follow_the_protocol_formulas);
    RUN(disarmed_stops_everything);
    RUN(bad_input_gives_safe_output);
    RUN(tilt_rebuilds_the_effectiveness);
    RUN(observer_residual_through_the_mixer);
    TEST_MAIN_END();
}
