/* tests/test_fc.c - the whole flight step (firmware/fc.h) with synthetic
 * sensor inputs: what fc_init makes of every shipped airframe (against
 * hand-worked authority figures), defined disarmed outputs, arming through
 * fc_step, bad sensor input (NaN, frozen, out of range) and bad commands,
 * determinism, the memory budget, the telemetry record and event queue, and
 * the switch of a fully actuated frame to underactuated flight after a
 * rotor failure, worked out by fc_init for every rotor (checked by exact
 * linear solves of the reduced B) and back on the next arming. */
#include <dirent.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "firmware/fc.h"
#include "host_sim/airframe_file.h"
#include "host_sim/scenarios.h"
#include "mixer/thrust_bounds.h"
#include "mixer/dshot.h"
#include "tests/harness.h"
#include "tests/lib/dense_solve.h"
#include "tests/lib/load_airframe.h"

#define G 9.80665

static fc_t fc_a, fc_b; /* big: keep them off the stack */

/* a vehicle standing still and level on the floor at (0,0,0): gyro and
 * accelerometer with a deterministic 1-LSB dither (real sensors never repeat),
 * position at 50 Hz, rotors stopped, battery nominal */
static void still_input(fc_input_t *in, long k, float vbat)
{
    float d = (k % 3 == 0) ? 1e-3f : ((k % 3 == 1) ? -1e-3f : 0.0f);
    memset(in->gyro_rad_s, 0, sizeof in->gyro_rad_s);
    in->gyro_rad_s[0] = d;
    in->gyro_rad_s[2] = -d;
    in->accel_m_s2[0] = 5.0f * d;
    in->accel_m_s2[1] = -5.0f * d;
    in->accel_m_s2[2] = (float)G;
    in->ext_pos_new = (k % 20) == 0;
    memset(in->ext_pos_w_m, 0, sizeof in->ext_pos_w_m);
    in->ext_yaw_new = in->ext_pos_new;
    in->ext_yaw_rad = 0.0f;
    in->ext_vel_new = 0;
    in->rotor_speed_valid = 0;
    in->vbat_v = vbat;
}

static fc_output_t out_a, out_b;

/* run n periods; returns the number of failsafe events seen, last in *ev */
static int steps(fc_t *fc, fc_input_t *in, long k0, long n, tlm_event_t *ev)
{
    int events = 0;
    for (long k = k0; k < k0 + n; k++) {
        still_input(in, k, (float)mixer_model(&fc->mix)->vcc_v);
        fc_step(fc, in, &out_a);
        for (int e = 0; e < out_a.tlm.n_events; e++) {
            if (out_a.tlm.events[e].kind == TLM_EV_SENSOR) continue;
            events++;
            if (ev) *ev = out_a.tlm.events[e];
        }
    }
    return events;
}

TEST(every_shipped_airframe_gets_a_sound_actuation_summary)
{
    DIR *d = opendir("firmware/airframes");
    CHECK(d != NULL, "firmware/airframes");
    if (!d) return;
    struct dirent *de;
    int n = 0;
    while ((de = readdir(d))) {
        size_t len = strlen(de->d_name);
        if (len < 4 || strcmp(de->d_name + len - 3, ".af")) continue;
        char name[64];
        snprintf(name, sizeof name, "%.*s", (int)(len - 3), de->d_name);
        airframe_t af;
        af = test_load_shipped(name);
        int rc = fc_init(&fc_a, &af, 0.001f);
        n++;
        const ctl_actuation_t *a = &fc_a.act;
        /* the summed rotor axes tell flat frames (all +z) from tilted ones */
        int flat = 1;
        for (int i = 0; i < af.n_rotors; i++)
            if (fabs(af.rotor[i].axis[2] - 1.0) > 1e-6) flat = 0;
        if (flat) {
            CHECK(rc == 0 && a->force_rank == 1, "%s: flat frame, rank %d, rc %d", name, a->force_rank, rc);
            CHECK_NEAR(a->thrust_axis_b[2], 1.0, 1e-5);
        } else {
            CHECK(rc == 0 && a->force_rank == 3, "%s: tilted rotors push sideways, rank %d", name, a->force_rank);
        }
        if (rc == 0) {
            CHECK(a->thrust_max_n > af.mass_kg * G, "%s: thrust %g N above the weight", name, a->thrust_max_n);
            CHECK(fc_a.prm.tau_motor_s > 0.01f && fc_a.prm.tau_motor_s < 0.1f, "%s: tau %g", name,
                  fc_a.prm.tau_motor_s);
        }
    }
    closedir(d);
    CHECK(n >= 8, "found %d airframes", n);
}

TEST(authority_matches_hand_worked_figures_for_quad_x)
{
    /* quad_x: hover 2.4517 N per rotor; the margin to the idle thrust (duty
     * 0.05) is the limit: roll torque 4 (f_h - f_idle) 0.120208 m, yaw 4 (f_h -
     * f_idle) kappa. f_idle from the loaded steady state at 12.4 V. */
    airframe_t af;
    af = test_load_shipped("quad_x");
    CHECK(fc_init(&fc_a, &af, 0.001f) == 0, "init");
    double c = af.r_motor_ohm / af.k_t * af.kappa_m * af.c_lift, v = af.vcc_v * 0.05;
    double phi_idle = 2 * v / (af.k_t + sqrt(af.k_t * af.k_t + 4 * c * v));
    double f_idle = af.c_lift * phi_idle * phi_idle, f_h = af.mass_kg * G / 4;
    /* fc_init's bisection accepts an allocation missing by up to 1e-4 of the
     * weight (0.98 mN m here), so the margins may read that much high */
    double tol = 1e-4 * af.mass_kg * G + 1e-5;
    CHECK_NEAR(fc_a.act.torque_margin_nm[0], 4 * (f_h - f_idle) * 0.120208, tol);
    CHECK_NEAR(fc_a.act.torque_margin_nm[1], 4 * (f_h - f_idle) * 0.120208, tol);
    CHECK_NEAR(fc_a.act.torque_margin_nm[2], 4 * (f_h - f_idle) * af.kappa_m, tol);
    /* all four at duty 1: phi_max from the same root */
    v = af.vcc_v * 1.0;
    double phi_max = 2 * v / (af.k_t + sqrt(af.k_t * af.k_t + 4 * c * v));
    CHECK_REL(fc_a.act.thrust_max_n, 4 * af.c_lift * phi_max * phi_max, 1e-3);
    CHECK_REL(fc_a.prm.hover_speed_rad_s, sqrt(f_h / af.c_lift), 1e-4);
}

/* The first omnicopter geometry tried: rotors at the cube's corners c with axes
 * k = (c_z, c_y, c_x)/sqrt3, so four rotors point along their own radius and
 * have no lever arm. An exact vertex enumeration of its allocation LP gives a
 * roll-torque margin of +-0.0065 N m at hover (0.14 rad/s^2). */
static const char NO_AUTHORITY_AF[] =
    "name weak_omni\nmass 1.6\ninertia 0.048 0.048 0.048 0 0 0\n"
    "c_lift 8.9e-6\nkappa 0.016\nk_t 0.0104\nr_motor 0.10\nj_rotor 3.0e-5\nvcc 12.4\n"
    "rotor  0.15  0.15  0.15   0.57735  0.57735  0.57735 cw\n"
    "rotor  0.15 -0.15  0.15   0.57735 -0.57735  0.57735 ccw\n"
    "rotor -0.15 -0.15  0.15   0.57735 -0.57735 -0.57735 cw\n"
    "rotor -0.15  0.15  0.15   0.57735  0.57735 -0.57735 ccw\n"
    "rotor  0.15  0.15 -0.15  -0.57735  0.57735  0.57735 ccw\n"
    "rotor  0.15 -0.15 -0.15  -0.57735 -0.57735  0.57735 cw\n"
    "rotor -0.15 -0.15 -0.15  -0.57735 -0.57735 -0.57735 ccw\n"
    "rotor -0.15  0.15 -0.15  -0.57735  0.57735 -0.57735 cw\n"
    "duty_min 0.05\n";

TEST(an_airframe_without_hover_authority_is_refused)
{
    airframe_t af;
    af_error_t e;
    if (airframe_parse(NO_AUTHORITY_AF, sizeof NO_AUTHORITY_AF - 1, &af, &e)) {
        CHECK(0, "weak_omni: line %d: %s", e.line, e.msg);
        return;
    }
    CHECK(fc_init(&fc_a, &af, 0.001f) == -1 && !fc_a.ok, "refused");
    CHECK(fc_a.act.torque_margin_nm[0] < 0.01f, "roll margin %g", fc_a.act.torque_margin_nm[0]);
    fc_input_t in;
    memset(&in, 0, sizeof in);
    fc_cmd_neutral(&in.cmd);
    in.cmd.link_alive = 1;
    steps(&fc_a, &in, 0, 1000, NULL);
    in.cmd.arm = 1;
    tlm_event_t ev;
    memset(&ev, 0, sizeof ev);
    CHECK(steps(&fc_a, &in, 1000, 1, &ev) == 1 && ev.kind == TLM_EV_ARM_REFUSED &&
          ev.reason == FS_R_REFUSE_AIRFRAME, "arm refused for the airframe: kind %d reason %s", ev.kind,
          fs_reason_name(ev.reason));
    CHECK(out_a.tlm.state == FS_DISARMED, "disarmed");
}

TEST(disarmed_outputs_are_the_stop_values)
{
    const char *names[2] = {"quad_x", "cf21_nano"}; /* DShot600, PWM */
    for (int j = 0; j < 2; j++) {
        airframe_t af;
        af = test_load_shipped(names[j]);
        fc_init(&fc_a, &af, 0.001f);
        fc_input_t in;
        memset(&in, 0, sizeof in);
        fc_cmd_neutral(&in.cmd);
        in.cmd.link_alive = 1;
        steps(&fc_a, &in, 0, 50, NULL);
        for (int i = 0; i < af.n_rotors; i++) {
            CHECK(out_a.duty[i] == 0.0f, "%s duty %d = %g", names[j], i, out_a.duty[i]);
            if (af.esc_protocol >= AF_ESC_DSHOT150) CHECK(out_a.dshot_value[i] == 0, "%s dshot %d", names[j], i);
            else CHECK_NEAR(out_a.pulse_us[i], af.pwm_min_us, 1e-3);
        }
    }
}

/* a quad armed on the floor, position mode, setpoint at the floor */
static void armed_quad(fc_input_t *in, long *k)
{
    airframe_t af;
    af = test_load_shipped("quad_x");
    fc_init(&fc_a, &af, 0.001f);
    memset(in, 0, sizeof *in);
    fc_cmd_neutral(&in->cmd);
    in->cmd.link_alive = 1;
    steps(&fc_a, in, 0, 1000, NULL);
    in->cmd.arm = 1;
    steps(&fc_a, in, 1000, 1, NULL);
    *k = 1001;
}

TEST(arming_through_fc_step)
{
    airframe_t af;
    af = test_load_shipped("quad_x");
    fc_init(&fc_a, &af, 0.001f);
    fc_input_t in;
    memset(&in, 0, sizeof in);
    fc_cmd_neutral(&in.cmd);
    in.cmd.link_alive = 1;
    tlm_event_t ev;
    steps(&fc_a, &in, 0, 200, NULL);
    in.cmd.arm = 1;
    CHECK(steps(&fc_a, &in, 200, 1, &ev) == 1 && ev.reason == FS_R_REFUSE_SENSORS, "0.2 s: not ready (%s)",
          fs_reason_name(ev.reason));
    in.cmd.arm = 0;
    steps(&fc_a, &in, 201, 800, NULL);
    in.cmd.arm = 1;
    in.cmd.p_w_m[2] = 1.0f; /* asking to climb is not a low thrust command */
    CHECK(steps(&fc_a, &in, 1001, 1, &ev) == 1 && ev.reason == FS_R_REFUSE_THROTTLE, "climb setpoint refused (%s)",
          fs_reason_name(ev.reason));
    in.cmd.arm = 0;
    steps(&fc_a, &in, 1002, 1, NULL);
    in.cmd.mode = FC_MODE_ATTITUDE;
    in.cmd.throttle = 0.5f;
    in.cmd.arm = 1;
    CHECK(steps(&fc_a, &in, 1003, 1, &ev) == 1 && ev.reason == FS_R_REFUSE_THROTTLE, "throttle up refused");
    in.cmd.arm = 0;
    steps(&fc_a, &in, 1004, 1, NULL);
    in.cmd.throttle = 0.0f;
    in.cmd.arm = 1;
    CHECK(steps(&fc_a, &in, 1005, 1, &ev) == 1 && ev.kind == TLM_EV_STATE && ev.to == FS_ARMED, "armed");
    for (int i = 0; i < 4; i++) CHECK(out_a.duty[i] >= 0.05f - 1e-6f, "armed: idle duty at least duty_min (%g)", out_a.duty[i]);
    CHECK(fc_a.est.gyro_bias_rad_s[0] < 1e-3f, "bias from the dither average %g", fc_a.est.gyro_bias_rad_s[0]);
}

TEST(nan_gyro_disarms_at_once)
{
    fc_input_t in;
    long k;
    armed_quad(&in, &k);
    CHECK(out_a.tlm.state == FS_ARMED, "armed first");
    still_input(&in, k, 12.4f);
    in.gyro_rad_s[1] = NAN;
    fc_step(&fc_a, &in, &out_a);
    CHECK(out_a.tlm.state == FS_DISARMED && out_a.tlm.reason == FS_R_GYRO_FAULT, "state %d reason %s",
          out_a.tlm.state, fs_reason_name(out_a.tlm.reason));
    for (int i = 0; i < 4; i++) CHECK(out_a.duty[i] == 0.0f && out_a.dshot_value[i] == 0, "motor %d stopped", i);
    int found = 0;
    for (int e = 0; e < out_a.tlm.n_events; e++)
        if (out_a.tlm.events[e].kind == TLM_EV_STATE && out_a.tlm.events[e].reason == FS_R_GYRO_FAULT) found = 1;
    CHECK(found, "the transition is in this period's telemetry");
    CHECK(out_a.tlm.sensor_faults & FS_SENS_GYRO_NAN, "fault bit reported");
    /* and the estimate was not fed the NaN */
    for (int i = 0; i < 4; i++) CHECK(fm_isfinitef(out_a.tlm.q_est[i]), "q finite");
}

TEST(frozen_accelerometer_lands)
{
    fc_input_t in;
    long k;
    armed_quad(&in, &k);
    float frozen[3];
    still_input(&in, k, 12.4f);
    memcpy(frozen, in.accel_m_s2, sizeof frozen);
    int landed_at = -1;
    for (int j = 0; j < 100 && landed_at < 0; j++) {
        still_input(&in, k + j, 12.4f);
        memcpy(in.accel_m_s2, frozen, sizeof frozen);
        fc_step(&fc_a, &in, &out_a);
        if (out_a.tlm.state == FS_LAND) landed_at = j;
    }
    /* frozen = 51 identical samples at 1 kHz: the 51st (index 50) trips it */
    CHECK(landed_at == 50, "land after 50 ms of a stuck accelerometer (at %d)", landed_at);
    CHECK(out_a.tlm.reason == FS_R_ACCEL_FAULT, "reason %s", fs_reason_name(out_a.tlm.reason));
}

TEST(out_of_range_and_battery_faults)
{
    fc_input_t in;
    long k;
    armed_quad(&in, &k);
    still_input(&in, k, 12.4f);
    in.accel_m_s2[0] = 1000.0f; /* beyond 16 g */
    fc_step(&fc_a, &in, &out_a);
    CHECK(out_a.tlm.state == FS_LAND && out_a.tlm.reason == FS_R_ACCEL_FAULT, "accel range: %s",
          fs_reason_name(out_a.tlm.reason));
    armed_quad(&in, &k);
    still_input(&in, k, NAN);
    fc_step(&fc_a, &in, &out_a);
    CHECK(out_a.tlm.state == FS_LAND && out_a.tlm.reason == FS_R_VBAT_FAULT, "NaN battery: %s",
          fs_reason_name(out_a.tlm.reason));
    CHECK(fm_isfinitef(out_a.tlm.vbat_v) && out_a.tlm.vbat_v > 12.0f, "the mixer got the nominal Vcc: %g",
          out_a.tlm.vbat_v);
    for (int i = 0; i < 4; i++) CHECK(fm_isfinitef(out_a.duty[i]), "duty finite");
    armed_quad(&in, &k);
    still_input(&in, k, 12.4f);
    in.gyro_rad_s[2] = 100.0f; /* beyond 2000 deg/s */
    fc_step(&fc_a, &in, &out_a);
    CHECK(out_a.tlm.state == FS_DISARMED && out_a.tlm.reason == FS_R_GYRO_FAULT, "gyro range");
}

TEST(bad_commands_hold_in_place)
{
    fc_input_t in;
    long k;
    armed_quad(&in, &k);
    in.cmd.p_w_m[0] = NAN;
    in.cmd.arm = 1;
    /* a bad frame is no disarm: it holds where it is; a stream of them is as
     * good as no link, so after the link timeout the failsafe takes over */
    for (int j = 0; j < 299; j++) {
        still_input(&in, k + j, 12.4f);
        fc_step(&fc_a, &in, &out_a);
    }
    CHECK(out_a.tlm.state == FS_ARMED, "armed for 0.3 s: %d", out_a.tlm.state);
    CHECK(out_a.tlm.ctl_mode == CTL_POSITION, "holding position");
    for (int j = 299; j < 500; j++) {
        still_input(&in, k + j, 12.4f);
        fc_step(&fc_a, &in, &out_a);
    }
    CHECK(out_a.tlm.state == FS_HOLD && out_a.tlm.reason == FS_R_LINK_LOST, "then hold: %d %s", out_a.tlm.state,
          fs_reason_name(out_a.tlm.reason));
    for (int j = 0; j < 3; j++) CHECK(fm_isfinitef(out_a.tlm.ref_p_m[j]) && fabsf(out_a.tlm.ref_p_m[j]) < 0.01f,
                                      "hold point %g", out_a.tlm.ref_p_m[j]);
    for (int i = 0; i < 4; i++) CHECK(fm_isfinitef(out_a.duty[i]), "duty finite");
    /* a mode out of range is bad too */
    in.cmd.p_w_m[0] = 0.0f;
    in.cmd.mode = 7;
    still_input(&in, k + 500, 12.4f);
    fc_step(&fc_a, &in, &out_a);
    CHECK(out_a.tlm.mode == 0xff && out_a.tlm.ctl_mode == CTL_POSITION, "bad mode held: %d", out_a.tlm.mode);
}

/* a deterministic, varied input stream */
static void wild_input(fc_input_t *in, long k, uint32_t *seed)
{
    *seed = *seed * 1664525u + 1013904223u;
    float r = (float)(*seed >> 8) / 16777216.0f - 0.5f;
    still_input(in, k, 12.0f + r);
    in->gyro_rad_s[1] = 0.3f * r;
    in->accel_m_s2[0] = r;
    in->rotor_speed_valid = 0xf;
    for (int i = 0; i < 4; i++) in->rotor_speed_rad_s[i] = k > 1100 ? 400.0f + 50.0f * r * (float)i : 0.0f;
    in->cmd.link_alive = (k % 1000) < 900;
    in->cmd.arm = k > 1000;
    in->cmd.p_w_m[2] = k > 1500 ? 1.0f : 0.0f;
}

TEST(same_inputs_same_bits)
{
    airframe_t af;
    af = test_load_shipped("quad_x");
    fc_init(&fc_a, &af, 0.001f);
    fc_init(&fc_b, &af, 0.001f);
    CHECK(memcmp(&fc_a, &fc_b, sizeof fc_a) == 0, "init is deterministic (no uninitialised padding either)");
    fc_input_t in;
    memset(&in, 0, sizeof in);
    fc_cmd_neutral(&in.cmd);
    uint32_t seed = 7;
    long diff = -1;
    for (long k = 0; k < 4000; k++) {
        wild_input(&in, k, &seed);
        fc_step(&fc_a, &in, &out_a);
        fc_step(&fc_b, &in, &out_b);
        if (diff < 0 && memcmp(&out_a, &out_b, sizeof out_a) != 0) diff = k;
    }
    CHECK(diff < 0, "outputs differ first at step %ld", diff);
    CHECK(memcmp(&fc_a, &fc_b, sizeof fc_a) == 0, "states identical after 4 s");
    CHECK(out_a.tlm.state != FS_DISARMED || out_a.tlm.reason != FS_R_NONE, "the stream did exercise the stack");
}

TEST(fits_the_target_memory)
{
    CHECK(sizeof(fc_t) <= 16 * 1024, "fc_t is %zu bytes", sizeof(fc_t));
    /* 12 KB at 12 rotors: the allocator caches the factorisations of its
     * last faces, and the mixer keeps one allocator per priority order
     * (3.5 KB each here), so that the switch after a rotor failure is no
     * ~30 k-instruction reconfiguration inside the period that declares it;
     * the whole image's RAM is measured by make bench against its goal */
    CHECK(sizeof(fc_t) <= 12 * 1024, "and leaves room: %zu bytes", sizeof(fc_t));
}

TEST(telemetry_record_layout)
{
    fc_telemetry_t t;
    memset(&t, 0, sizeof t);
    t.t_ms = 0x04030201u;
    t.state = FS_HOLD;
    t.reason = FS_R_LINK_LOST;
    t.mode = 1;
    t.ctl_mode = 2;
    t.sensor_faults = 0x0a0b0c0du;
    t.failed_rotors = 0x20u;
    t.unmet_axes = 0x21;
    t.saturated = 1;
    t.pos_ok = 1;
    t.q_est[0] = 1.0f;         /* 0x3f800000 */
    t.wrench_achieved[5] = -2.0f; /* 0xc0000000, the last float */
    uint8_t buf[TLM_PACKED_LEN + 4];
    CHECK(tlm_pack(&t, buf, 10) == 0, "too small");
    size_t n = tlm_pack(&t, buf, sizeof buf);
    CHECK(n == TLM_PACKED_LEN, "length %zu", n);
    const uint8_t head[20] = {1, 2, 3, 4, FS_HOLD, FS_R_LINK_LOST, 1, 2, 0x0d, 0x0c, 0x0b, 0x0a,
                              0x20, 0, 0, 0, 0x21, 1, 1, 0};
    CHECK(memcmp(buf, head, 20) == 0, "header bytes");
    const uint8_t one[4] = {0x00, 0x00, 0x80, 0x3f}, m2[4] = {0x00, 0x00, 0x00, 0xc0};
    CHECK(memcmp(buf + 20, one, 4) == 0, "q_est[0] = 1.0f little-endian");
    CHECK(memcmp(buf + n - 4, m2, 4) == 0, "last float -2.0f");
}

TEST(event_queue_keeps_the_newest)
{
    tlm_queue_t q;
    tlm_queue_init(&q);
    for (uint32_t i = 0; i < 20; i++) {
        tlm_event_t ev;
        memset(&ev, 0, sizeof ev);
        ev.arg = i;
        tlm_queue_push(&q, &ev);
    }
    CHECK(q.count == TLM_QUEUE_LEN && q.dropped == 20 - TLM_QUEUE_LEN, "count %d dropped %u", q.count, q.dropped);
    tlm_event_t ev;
    uint32_t expect = 20 - TLM_QUEUE_LEN;
    int n = 0;
    while (tlm_queue_pop(&q, &ev)) {
        CHECK(ev.arg == expect, "order: %u vs %u", ev.arg, expect);
        expect++;
        n++;
    }
    CHECK(n == TLM_QUEUE_LEN && !tlm_queue_pop(&q, &ev), "drained");
}

TEST(bench_mode_drives_the_escs_while_disarmed)
{
    airframe_t af;
    af = test_load_shipped("quad_x"); /* DShot600 */
    fc_init(&fc_a, &af, 0.001f);
    fc_input_t in;
    memset(&in, 0, sizeof in);
    fc_cmd_neutral(&in.cmd);
    in.cmd.link_alive = 1;
    in.ibat_a = NAN;
    steps(&fc_a, &in, 0, 1000, NULL);
    bench_cfg_t cfg;
    memset(&cfg, 0, sizeof cfg);
    cfg.n_rotors = 4;
    cfg.motor_mask = 1u << 2;   /* the third ESC only */
    cfg.duty_max = 0.8f;
    cfg.ramp_down_per_s = 1.0f;
    cfg.link_timeout_s = 0.5f;
    bench_segment_t seg = {BENCH_SEG_STEP, 0.3f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f};
    CHECK(bench_profile_add(&cfg.profile, &seg) == 0, "profile");
    in.bench_start = &cfg;
    still_input(&in, 1000, 12.4f);
    fc_step(&fc_a, &in, &out_a);
    in.bench_start = NULL;
    CHECK(out_a.bench_active && out_a.bench_record_new, "bench running");
    int ev_start = 0;
    for (int e = 0; e < out_a.tlm.n_events; e++)
        if (out_a.tlm.events[e].kind == TLM_EV_BENCH && out_a.tlm.events[e].arg == BENCH_RUNNING) ev_start = 1;
    CHECK(ev_start, "start reported");
    for (long k = 1001; k < 1300; k++) {
        still_input(&in, k, 12.4f);
        in.cmd.arm = k > 1100; /* the pilot tries to arm meanwhile */
        fc_step(&fc_a, &in, &out_a);
    }
    CHECK(out_a.tlm.state == FS_DISARMED, "arming ignored during the bench");
    CHECK_NEAR(out_a.duty[2], 0.3, 1e-6);
    CHECK(out_a.dshot_value[2] == dshot_value_of_duty(0.3f, 1), "driven ESC: throttle value %u", out_a.dshot_value[2]);
    for (int i = 0; i < 4; i++)
        if (i != 2) CHECK(out_a.duty[i] == 0.0f && out_a.dshot_value[i] == 0, "ESC %d stopped", i);
    CHECK_NEAR(out_a.bench_record.duty, 0.3, 1e-4);
    /* the stop command aborts at once and is reported */
    in.bench_stop = 1;
    still_input(&in, 1300, 12.4f);
    fc_step(&fc_a, &in, &out_a);
    CHECK(!out_a.bench_active && out_a.duty[2] == 0.0f && out_a.dshot_value[2] == 0, "stopped");
    int ev_abort = 0;
    for (int e = 0; e < out_a.tlm.n_events; e++)
        if (out_a.tlm.events[e].kind == TLM_EV_BENCH &&
            out_a.tlm.events[e].arg == ((uint32_t)BENCH_ABORTED | ((uint32_t)BENCH_ABORT_STOP << 8))) ev_abort = 1;
    CHECK(ev_abort, "abort reported");
    /* a profile the bench module refuses is reported as a refused start */
    in.bench_stop = 0;
    bench_cfg_t bad = cfg;
    bad.duty_max = 0.0f;
    in.bench_start = &bad;
    still_input(&in, 1301, 12.4f);
    fc_step(&fc_a, &in, &out_a);
    in.bench_start = NULL;
    int refused = 0;
    for (int e = 0; e < out_a.tlm.n_events; e++)
        if (out_a.tlm.events[e].kind == TLM_EV_BENCH && out_a.tlm.events[e].arg == 0xffffffffu) refused = 1;
    CHECK(refused && !out_a.bench_active, "bad profile refused and reported");
    /* armed for flight, a bench start is not taken */
    fc_input_t in2;
    long k;
    armed_quad(&in2, &k);
    in2.bench_start = &cfg;
    still_input(&in2, k, 12.4f);
    fc_step(&fc_a, &in2, &out_a);
    CHECK(!out_a.bench_active && out_a.tlm.state == FS_ARMED, "armed: no bench");
}


/* tilted_hexa in SITL through the motor-failure scenario (rotor 1 cut at
 * 7 s), run to 8 s; NULL (a failed check) if it cannot be set up. The
 * caller frees the simulation. */
static sitl_t *tilted_hexa_after_failure(airframe_t *af, scen_result_t *res)
{
    *af = test_load_shipped("tilted_hexa");
    sitl_t *sim = malloc(sizeof *sim);
    if (!sim) { CHECK(0, "memory"); return NULL; }
    sitl_cfg_t cfg;
    sitl_cfg_default(&cfg);
    CHECK(sitl_init(sim, af, &cfg) == 0 && sim->loop.fc.ok, "sitl up");
    CHECK(sim->loop.fc.act.force_rank == 3, "fully actuated before: force rank %d", sim->loop.fc.act.force_rank);
    scenario_run(scenario_find("motor-failure"), sim, 8.0, NULL, 0.0, res, NULL, NULL);
    return sim;
}

/* tilted_hexa loses rotor 1 in flight (SITL, the motor-failure scenario
 * cut at 7 s, run to 8 s): the fc must have switched to the underactuated
 * path and said so, and its new thrust axis u must carry the weight with
 * the five rotors left. Independent truth: with rotor 1 gone the 5 thrusts
 * that give force m g u and zero roll and pitch torque are unique (5
 * equations of the reduced B, 5 unknowns): solved exactly in double, they
 * must lie within the thrust bounds, and the yaw torque they leave (the
 * heading is given up, as on a flat hexa) must spin the frame up by less
 * than FC_DEGRADE_SPIN_RAD_S2. And the reason for the switch: the level
 * hover of before is out of reach (m g along body z at zero roll and pitch
 * torque needs a rotor below its lower thrust bound). */
TEST(tilted_hexa_flies_underactuated_after_a_rotor_failure)
{
    airframe_t af;
    static scen_result_t res;
    sitl_t *sim = tilted_hexa_after_failure(&af, &res);
    if (!sim) return;
    const fc_t *fc = &sim->loop.fc;
    CHECK(res.applicable && fc->failure.failed_mask == 1u, "rotor 1 declared failed (mask 0x%x)", fc->failure.failed_mask);
    CHECK(fc->degrade.degraded && fc->act.force_rank < 3, "underactuated after: force rank %d", fc->act.force_rank);
    CHECK(fc->ctl.act.force_rank == fc->act.force_rank, "the controller has the new actuation");
    const fc_degraded_t *d = &fc->degrade.by_rotor[0];
    CHECK(fc->act.force_rank == d->force_rank && fc->act.thrust_max_n == d->thrust_max_n &&
              memcmp(fc->act.thrust_axis_b, d->thrust_axis_b, sizeof d->thrust_axis_b) == 0,
          "the failure period switched to what fc_init worked out for rotor 1");
    int told = 0;
    for (int e = 0; e < res.n_events; e++)
        if (res.events[e].kind == TLM_EV_ACTUATION && (res.events[e].arg >> 8) == 0u &&
            (res.events[e].arg & 0xffu) == (uint32_t)fc->act.force_rank)
            told = 1;
    CHECK(told, "the switch is a telemetry event");
    const float *u = fc->act.thrust_axis_b;
    CHECK_NEAR(sqrt((double)u[0] * u[0] + (double)u[1] * u[1] + (double)u[2] * u[2]), 1.0, 1e-5);
    CHECK(fc->act.thrust_max_n > mixer_model(&fc->mix)->mass_kg * G, "thrust limit %.2f N above the weight",
          fc->act.thrust_max_n);

    /* the exact hover along u with rotors 2..6 */
    const double weight = mixer_model(&fc->mix)->mass_kg * G;
    float lo, hi;
    float fmin[AR_MAX_ROTORS], fmax[AR_MAX_ROTORS];
    mixer_nominal_bounds(&fc->mix, 0, fmin, fmax);
    lo = fmin[0];
    hi = fmax[0];
    double a[6][7];
    for (int r = 0; r < 5; r++) {
        for (int c = 0; c < 5; c++) a[r][c] = fc->mix.B[r][c + 1];
        a[r][5] = r < 3 ? weight * u[r] : 0.0;
    }
    CHECK(test_solve_dense(5, a) == 0, "reduced B regular");
    double tz = 0.0, f_least = 1e9;
    for (int c = 0; c < 5; c++) {
        double f = a[c][5];
        CHECK(f >= lo - 1e-4 && f <= hi + 1e-4, "rotor %d thrust %.4f N within [%.4f, %.4f]", c + 2, f, lo, hi);
        tz += fc->mix.B[5][c + 1] * f;
        if (f < f_least) f_least = f;
    }
    double j_u = 0.0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) j_u += u[i] * mixer_model(&fc->mix)->inertia_kg_m2[i][j] * u[j];
    CHECK(fabs(tz) / j_u < FC_DEGRADE_SPIN_RAD_S2, "yaw spin-up %.3f rad/s^2 (yaw torque %.4f N m)", fabs(tz) / j_u,
          tz);
    printf("    tilted_hexa without rotor 1: u = (%.3f %.3f %.3f), %.1f deg off body z, thrusts from %.3f N, "
           "yaw torque %.3f N m, thrust limit %.2f N\n",
           u[0], u[1], u[2], acos(u[2]) / (3.14159265358979 / 180.0), f_least, tz, fc->act.thrust_max_n);

    /* the old level hover is out of reach: m g along body z at zero roll
     * and pitch torque needs a thrust below the bounds */
    for (int r = 0; r < 5; r++) {
        for (int c = 0; c < 5; c++) a[r][c] = fc->mix.B[r][c + 1];
        a[r][5] = r == 2 ? weight : 0.0;
    }
    CHECK(test_solve_dense(5, a) == 0, "reduced B regular");
    double f_min_level = 1e9;
    for (int c = 0; c < 5; c++) if (a[c][5] < f_min_level) f_min_level = a[c][5];
    CHECK(f_min_level < lo, "level hover needs %.4f N from a rotor, below its %.4f N", f_min_level, lo);
    free(sim);
}

/* fc_init works out, for every rotor of a fully actuated frame, the
 * actuation it flies with once that rotor fails, so that the period that
 * declares a failure only switches. Independent truth, tilted_hexa, every
 * rotor i the table gives an underactuated hover axis u for: without rotor i
 * the 5 thrusts that give the force m g u and zero roll and pitch torque are
 * unique (5 equations of the reduced B): solved exactly in double they must
 * lie within the thrust bounds, and the yaw torque they leave must spin the
 * frame up by less than FC_DEGRADE_SPIN_RAD_S2; u lies within
 * FC_DEGRADE_TILT_RAD of the thrust axis before, a second force direction is
 * a unit vector normal to u, and the thrust limit is above the weight.
 * Flat frames have no table (they never change their actuation). */
TEST(a_fully_actuated_frame_knows_each_rotors_degraded_actuation_from_init)
{
    airframe_t af = test_load_shipped("tilted_hexa");
    CHECK(fc_init(&fc_a, &af, 0.001f) == 0 && fc_a.degrade.have_table, "tilted_hexa: table made");
    const model_params_f *mp = mixer_model(&fc_a.mix);
    const double weight = mp->mass_kg * G;
    float fmin[AR_MAX_ROTORS], fmax[AR_MAX_ROTORS];
    mixer_nominal_bounds(&fc_a.mix, 0, fmin, fmax);
    int n_under = 0;
    for (int i = 0; i < af.n_rotors; i++) {
        const fc_degraded_t *d = &fc_a.degrade.by_rotor[i];
        if (d->force_rank != 1 && d->force_rank != 2) continue;
        n_under++;
        const float *u = d->thrust_axis_b, *u0 = fc_a.act.thrust_axis_b;
        double nu = sqrt((double)u[0] * u[0] + (double)u[1] * u[1] + (double)u[2] * u[2]);
        CHECK_NEAR(nu, 1.0, 1e-5);
        double c = (u[0] * u0[0] + u[1] * u0[1] + u[2] * u0[2]) / nu;
        CHECK(acos(c > 1.0 ? 1.0 : c) <= FC_DEGRADE_TILT_RAD + 1e-4, "rotor %d: u %.1f deg off the old axis", i + 1,
              acos(c) * 180.0 / 3.14159265358979);
        if (d->force_rank == 2) {
            const float *v = d->side_b;
            CHECK_NEAR(sqrt((double)v[0] * v[0] + (double)v[1] * v[1] + (double)v[2] * v[2]), 1.0, 1e-5);
            CHECK_NEAR((double)v[0] * u[0] + (double)v[1] * u[1] + (double)v[2] * u[2], 0.0, 1e-5);
        }
        CHECK(d->thrust_max_n > weight, "rotor %d: thrust limit %.2f N", i + 1, d->thrust_max_n);
        double a[6][7];
        int col[5], m = 0;
        for (int j = 0; j < af.n_rotors; j++)
            if (j != i) col[m++] = j;
        for (int r = 0; r < 5; r++) {
            for (int k = 0; k < 5; k++) a[r][k] = fc_a.mix.B[r][col[k]];
            a[r][5] = r < 3 ? weight * u[r] : 0.0;
        }
        CHECK(test_solve_dense(5, a) == 0, "rotor %d: reduced B regular", i + 1);
        double tz = 0.0;
        for (int k = 0; k < 5; k++) {
            double f = a[k][5];
            CHECK(f >= fmin[col[k]] - 1e-4 && f <= fmax[col[k]] + 1e-4, "rotor %d out: rotor %d thrust %.4f N", i + 1,
                  col[k] + 1, f);
            tz += fc_a.mix.B[5][col[k]] * f;
        }
        double j_u = 0.0;
        for (int p = 0; p < 3; p++)
            for (int q = 0; q < 3; q++) j_u += u[p] * mp->inertia_kg_m2[p][q] * u[q];
        CHECK(fabs(tz) / j_u < FC_DEGRADE_SPIN_RAD_S2, "rotor %d out: yaw spin-up %.3f rad/s^2", i + 1, fabs(tz) / j_u);
    }
    CHECK(n_under >= 4, "%d of 6 rotors give an underactuated hover", n_under);
    af = test_load_shipped("octo_x");
    CHECK(fc_init(&fc_a, &af, 0.001f) == 0 && !fc_a.degrade.have_table, "octo_x: flat, no table");
}

/* After the failure of tilted_hexa above, the pilot lands, disarms and arms
 * again. Its degraded thrust axis lies 30.9 deg off body z, beyond the 30 deg
 * arming tilt limit: while the degraded actuation stayed in place until
 * arming, a level frame was refused for tilt. Truth: arming is accepted, and
 * the actuation, the controller's copy and the allocator's priority weights
 * are those of a freshly initialised fc on the same airframe. */
TEST(a_degraded_frame_can_be_armed_again_and_flies_its_original_actuation)
{
    airframe_t af;
    static scen_result_t res;
    sitl_t *sim = tilted_hexa_after_failure(&af, &res);
    if (!sim) return;
    fc_t *fc = &sim->loop.fc;
    CHECK(fc->degrade.degraded && fc->act.force_rank < 3, "degraded after the failure (force rank %d)", fc->act.force_rank);

    fc_input_t in;
    memset(&in, 0, sizeof in);
    fc_cmd_neutral(&in.cmd);
    in.cmd.link_alive = 1;
    in.cmd.mode = FC_MODE_ATTITUDE;
    in.cmd.throttle = 0.0f;
    in.cmd.arm = 1;                      /* still armed: the switch is up */
    steps(fc, &in, 0, 1, NULL);
    in.cmd.arm = 0;
    tlm_event_t ev;
    steps(fc, &in, 1, 1, &ev);
    CHECK(fc->fs.state == FS_DISARMED, "disarmed (state %d)", fc->fs.state);
    steps(fc, &in, 2, 1500, NULL);       /* level and still on the floor */
    in.cmd.arm = 1;
    memset(&ev, 0, sizeof ev);
    int n_ev = steps(fc, &in, 1502, 1, &ev);
    CHECK(n_ev == 1 && ev.kind == TLM_EV_STATE && ev.to == FS_ARMED, "armed again (event %d, reason %s)",
          (int)ev.kind, fs_reason_name(ev.reason));

    fc_init(&fc_b, &af, 0.001f);
    CHECK(!fc->degrade.degraded && fc->failure.failed_mask == 0u, "failures forgotten");
    CHECK(fc->act.force_rank == fc_b.act.force_rank && fc->ctl.act.force_rank == fc_b.act.force_rank,
          "force rank %d / controller %d, fresh %d", fc->act.force_rank, fc->ctl.act.force_rank,
          fc_b.act.force_rank);
    for (int k = 0; k < 3; k++) {
        CHECK(fc->act.thrust_axis_b[k] == fc_b.act.thrust_axis_b[k] &&
                  fc->ctl.act.thrust_axis_b[k] == fc_b.act.thrust_axis_b[k],
              "thrust axis[%d] %g, fresh %g", k, fc->act.thrust_axis_b[k], fc_b.act.thrust_axis_b[k]);
    }
    CHECK(fc->act.thrust_max_n == fc_b.act.thrust_max_n, "thrust limit %g N, fresh %g N", fc->act.thrust_max_n,
          fc_b.act.thrust_max_n);
    for (int k = 0; k < ALLOC_AXES; k++)
        CHECK(mixer_allocator(&fc->mix)->w[k] == mixer_allocator(&fc_b.mix)->w[k] &&
                  mixer_allocator(&fc->mix)->prio[k] == mixer_allocator(&fc_b.mix)->prio[k],
              "allocation weight[%d] %g (priority %g), fresh %g (%g)", k, mixer_allocator(&fc->mix)->w[k],
              mixer_allocator(&fc->mix)->prio[k], mixer_allocator(&fc_b.mix)->w[k],
              mixer_allocator(&fc_b.mix)->prio[k]);
    free(sim);
}

/* A flat PNPNPN hexa without a rotor cannot cancel the reaction torque of
 * the rest (yaw stays saturated): after FC_YAW_FREE_S of that the heading
 * setpoint follows the vehicle (fc.c yaw_release) until disarmed. An octo that
 * loses a rotor keeps its heading: its yaw must stay held. */
TEST(a_hexa_that_loses_its_heading_lets_it_go)
{
    sitl_t *sim = malloc(sizeof *sim);
    if (!sim) { CHECK(0, "memory"); return; }
    static const char *const names[2] = {"hexa_x", "octo_x"};
    for (int k = 0; k < 2; k++) {
        airframe_t af;
        af = test_load_shipped(names[k]);
        sitl_cfg_t cfg;
        sitl_cfg_default(&cfg);
        CHECK(sitl_init(sim, &af, &cfg) == 0 && sim->loop.fc.ok, "%s: sitl up", names[k]);
        static scen_result_t res;
        scenario_run(scenario_find("motor-failure"), sim, 0.0, NULL, 0.0, &res, NULL, NULL);
        const fc_t *fc = &sim->loop.fc;
        CHECK(res.applicable && fc->failure.failed_mask == 1u, "%s: rotor 1 declared failed", names[k]);
        if (k == 0) {
            CHECK(fc->yaw.released == 1, "hexa_x: heading freed after the failure");
            CHECK(fs_is_armed(fc->fs.state), "hexa_x: still flying (state %d)", fc->fs.state);
        } else {
            CHECK(fc->yaw.released == 0, "octo_x: heading kept (it can hold it without a rotor)");
        }
    }
    free(sim);
}

int main(void)
{
    RUN(every_shipped_airframe_gets_a_sound_actuation_summary);
    RUN(authority_matches_hand_worked_figures_for_quad_x);
    RUN(an_airframe_without_hover_authority_is_refused);
    RUN(disarmed_outputs_are_the_stop_values);
    RUN(arming_through_fc_step);
    RUN(nan_gyro_disarms_at_once);
    RUN(frozen_accelerometer_lands);
    RUN(out_of_range_and_battery_faults);
    RUN(bad_commands_hold_in_place);
    RUN(same_inputs_same_bits);
    RUN(fits_the_target_memory);
    RUN(telemetry_record_layout);
    RUN(event_queue_keeps_the_newest);
    RUN(bench_mode_drives_the_escs_while_disarmed);
    RUN(tilted_hexa_flies_underactuated_after_a_rotor_failure);
    RUN(a_fully_actuated_frame_knows_each_rotors_degraded_actuation_from_init);
    RUN(a_degraded_frame_can_be_armed_again_and_flies_its_original_actuation);
    RUN(a_hexa_that_loses_its_heading_lets_it_go);
    TEST_MAIN_END();
}
