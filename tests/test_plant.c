/* tests/test_plant.c - the plant's extras against analytic results: battery sag
 * (the steady state of motor + pack solved independently), the ESC's
 * zero-order hold and duty resolution, the rotor gyroscopic torque formula,
 * and the terminal velocity under linear drag. Extras off = the seed model. */
#include <stdio.h>
#include <stdlib.h>
#include "host_sim/airframe_file.h"
#include "host_sim/plant.h"
#include "tests/harness.h"
#include "tests/lib/load_airframe.h"

#define load test_load_airframe

TEST(extras_parse)
{
    plant_extras_t ex;
    CHECK(plant_extras_parse("none", &ex) == 0 && !ex.battery && !ex.esc && !ex.gyro && !ex.drag);
    CHECK(plant_extras_parse("all", &ex) == 0 && ex.battery && ex.esc && ex.gyro && ex.drag);
    CHECK(plant_extras_parse("gyro,drag", &ex) == 0 && !ex.battery && ex.gyro && ex.drag);
    CHECK(plant_extras_parse("gyro,turbo", &ex) == -1);
    CHECK(plant_extras_parse("batteryx", &ex) == -1);
}

/* Steady state with sag: phi solves Vcc a = K_t phi + c2 phi^2 with
 * Vcc = V_oc - R_int * N a (Vcc a - K_t phi)/R; solved here by bisection on phi. */
TEST(battery_sag_steady_state)
{
    airframe_t af = load("firmware/airframes/quad_x.af");
    af.battery_r_ohm = 0.05;
    plant_extras_t ex = {.battery = 1};
    plant_t p;
    plant_init(&p, &af, &ex);
    double a = 0.6, duty[4] = {a, a, a, a};
    plant_set_duty(&p, duty);
    for (int k = 0; k < 4000; k++) plant_step(&p, 5e-4); /* 2 s >> 24 ms */
    double kt = af.k_t, r = af.r_motor_ohm, c2 = r / kt * af.kappa_m * af.c_lift;
    double lo = 0, hi = 2000;
    for (int it = 0; it < 200; it++) {
        double phi = 0.5 * (lo + hi);
        /* Vcc from the pack equation with 4 motors at this phi */
        double vcc = (af.vcc_v + af.battery_r_ohm / r * 4 * a * kt * phi) / (1 + af.battery_r_ohm / r * 4 * a * a);
        if (vcc * a - kt * phi - c2 * phi * phi > 0) lo = phi; else hi = phi;
    }
    CHECK_REL(p.x.phi_rad_s[0], lo, 1e-9);
    /* the pack sags: Vcc = V_oc - R_int I_bat, and the speed is lower than without sag */
    CHECK_REL(p.vcc_v, af.vcc_v - af.battery_r_ohm * p.i_bat_a, 1e-12);
    CHECK(p.vcc_v < af.vcc_v - 0.1, "sag %g V", af.vcc_v - p.vcc_v);
    model_params_d mp;
    model_params_from_airframe_d(&mp, &af);
    CHECK(p.x.phi_rad_s[0] < rotor_speed_steady_rad_s_d(&mp, a, af.vcc_v) - 1);
    /* energy drawn over the last second ~ V I t at steady state */
    double e0 = p.energy_j;
    for (int k = 0; k < 2000; k++) plant_step(&p, 5e-4);
    CHECK_REL(p.energy_j - e0, p.vcc_v * p.i_bat_a * 1.0, 1e-6);
}

/* ESC extra: the applied duty changes only at update instants (zero-order
 * hold at esc_rate_hz) and is rounded to esc_resolution steps. */
TEST(esc_rate_and_resolution)
{
    airframe_t af = load("firmware/airframes/quad_x.af");
    af.esc_rate_hz = 400;    /* 2.5 ms */
    af.esc_resolution = 2000; /* 0.0005 duty steps */
    plant_extras_t ex = {.esc = 1};
    plant_t p;
    plant_init(&p, &af, &ex);
    double d1[4] = {0.30012, 0.30012, 0.30012, 0.30012};
    plant_set_duty(&p, d1);
    plant_step(&p, 1e-4);
    CHECK(p.duty_esc[0] == 0.3, "quantised %.9g", p.duty_esc[0]); /* 600.24 steps -> 600 */
    double d2[4] = {0.5, 0.5, 0.5, 0.5};
    int changed_at = -1;
    for (int k = 1; k < 60; k++) {
        plant_set_duty(&p, d2);
        plant_step(&p, 1e-4);
        if (changed_at < 0 && p.duty_esc[0] == 0.5) changed_at = k;
    }
    /* the first update after t = 0 is at 2.5 ms = step 25 */
    CHECK(changed_at == 25, "changed at step %d", changed_at);
}

/* Gyro extra: the plant's extra torque is +omega x sum(J phi_i k*_i). */
TEST(gyroscopic_torque_formula)
{
    airframe_t af = load("firmware/airframes/quad_x.af");
    plant_extras_t on = {.gyro = 1}, off = {0};
    plant_t a, b;
    plant_init(&a, &af, &on);
    plant_init(&b, &af, &off);
    double phi[4] = {500, 520, 480, 560};
    double w[3] = {0.5, -1.0, 0.3};
    for (int i = 0; i < 4; i++) a.x.phi_rad_s[i] = b.x.phi_rad_s[i] = phi[i];
    memcpy(a.x.w_b_rad_s, w, sizeof w);
    memcpy(b.x.w_b_rad_s, w, sizeof w);
    /* hold each rotor at its speed with its steady duty, so only omega moves */
    model_params_d mp;
    model_params_from_airframe_d(&mp, &af);
    double d[4];
    for (int i = 0; i < 4; i++) d[i] = rotor_duty_for_speed_d(&mp, phi[i], af.vcc_v);
    plant_set_duty(&a, d);
    plant_set_duty(&b, d);
    /* one tiny step: the difference in angular velocity change is I^-1 tau_gyro dt */
    double dt = 1e-7;
    plant_step(&a, dt);
    plant_step(&b, dt);
    double h[3] = {0, 0, 0};
    for (int i = 0; i < 4; i++) h[2] += af.j_rotor_kg_m2 * phi[i] * af.rotor[i].spin;
    double tau[3] = {w[1] * h[2] - w[2] * h[1], w[2] * h[0] - w[0] * h[2], w[0] * h[1] - w[1] * h[0]};
    double inertia[3] = {af.inertia_kg_m2[0], af.inertia_kg_m2[1], af.inertia_kg_m2[2]};
    for (int k = 0; k < 3; k++)
        CHECK_NEAR((a.x.w_b_rad_s[k] - b.x.w_b_rad_s[k]) / dt, tau[k] / inertia[k],
                   1e-6 * fabs(tau[k] / inertia[k]) + 1e-9);
    CHECK(fabs(tau[0]) > 1e-3, "the test torque must not vanish");
}

/* Drag extra: with the rotors stopped a body falls to the terminal speed m g / d. */
TEST(terminal_velocity_under_body_drag)
{
    airframe_t af = load("firmware/airframes/quad_x.af");
    af.drag_body_n_s_m = 0.5;
    plant_extras_t ex = {.drag = 1};
    plant_t p;
    plant_init(&p, &af, &ex);
    for (int k = 0; k < 40000; k++) plant_step(&p, 1e-3); /* 40 s = 20 time constants m/d */
    CHECK_REL(p.x.v_b_m_s[2], -af.mass_kg * AR_GRAVITY_M_S2 / af.drag_body_n_s_m, 1e-7);
    /* and the exponential approach: v(t) = -v_inf (1 - exp(-t d/m)) at t = 2 s */
    plant_init(&p, &af, &ex);
    for (int k = 0; k < 2000; k++) plant_step(&p, 1e-3);
    double vinf = af.mass_kg * AR_GRAVITY_M_S2 / af.drag_body_n_s_m;
    CHECK_REL(p.x.v_b_m_s[2], -vinf * (1 - exp(-2.0 * af.drag_body_n_s_m / af.mass_kg)), 1e-9);
}

/* External world-frame force (gusts) enters as a force, whatever the attitude. */
TEST(external_force_in_world_frame)
{
    airframe_t af = load("firmware/airframes/quad_x.af");
    plant_t p;
    plant_init(&p, &af, NULL);
    p.x.q_bw[0] = cos(0.3); p.x.q_bw[3] = sin(0.3); /* yawed 0.6 rad */
    p.f_ext_w_n[0] = 2.0;
    p.f_ext_w_n[2] = af.mass_kg * AR_GRAVITY_M_S2; /* cancels gravity */
    for (int k = 0; k < 1000; k++) plant_step(&p, 1e-3);
    CHECK_REL(p.x.p_w_m[0], 0.5 * 2.0 / af.mass_kg * 1.0, 1e-9);
    CHECK_NEAR(p.x.p_w_m[1], 0, 1e-12);
    CHECK_NEAR(p.x.p_w_m[2], 0, 1e-12);
}

/* A failed motor (health 0) gets no duty: it spins down. */
TEST(motor_failure_spins_down)
{
    airframe_t af = load("firmware/airframes/hexa_x.af");
    plant_t p;
    plant_init(&p, &af, NULL);
    double d[6] = {0.5, 0.5, 0.5, 0.5, 0.5, 0.5};
    plant_set_duty(&p, d);
    for (int k = 0; k < 500; k++) plant_step(&p, 1e-3);
    p.motor_health[2] = 0;
    for (int k = 0; k < 500; k++) plant_step(&p, 1e-3);
    CHECK(p.x.phi_rad_s[2] < 0.01 * p.x.phi_rad_s[0], "phi3 %g", p.x.phi_rad_s[2]);
    CHECK(p.x.phi_rad_s[2] >= 0);
}

int main(void)
{
    RUN(extras_parse);
    RUN(battery_sag_steady_state);
    RUN(esc_rate_and_resolution);
    RUN(gyroscopic_torque_formula);
    RUN(terminal_velocity_under_body_drag);
    RUN(external_force_in_world_frame);
    RUN(motor_failure_spins_down);
    TEST_MAIN_END();
}
