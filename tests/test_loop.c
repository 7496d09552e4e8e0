/* tests/test_loop.c - the loop body (firmware/loop.c): sensor rotation against
 * rotation matrices built from angles, transparency with the filters off (the
 * flight stack gets exactly the raw samples), notch centres against the
 * plant's true rotor speeds, stuck and NaN samples reaching the sensor checks,
 * and the command selection. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "firmware/loop.h"
#include "host_sim/scenarios.h"
#include "host_sim/sitl.h"
#include "mixer/dshot_reply.h"
#include "tests/harness.h"
#include "tests/lib/load_airframe.h"

static const double PI = 3.14159265358979323846;

TEST(rotations_match_matrices_of_their_angles)
{
    for (int r = 0; r < LOOP_ROT_COUNT; r++) {
        double yaw = (r % 4) * PI / 2, roll = r >= 4 ? PI : 0;
        /* R = Rz(yaw) Rx(roll) */
        double cz = cos(yaw), sz = sin(yaw), cx = cos(roll), sx = sin(roll);
        double R[3][3] = {{cz, -sz * cx, sz * sx}, {sz, cz * cx, -cz * sx}, {0, sx, cx}};
        const float v[3] = {0.25f, -1.5f, 9.75f};
        float b[3];
        loop_rotate((uint8_t)r, v, b);
        for (int i = 0; i < 3; i++) {
            double e = R[i][0] * v[0] + R[i][1] * v[1] + R[i][2] * v[2];
            CHECK_NEAR(b[i], e, 1e-12);
        }
    }
    /* a board mounted upside down reads -g on its z: the body sees +g */
    float up[3], acc[3] = {0.0f, 0.0f, -9.80665f};
    loop_rotate(LOOP_ROT_FLIP_YAW_0, acc, up);
    CHECK(up[2] == 9.80665f);
}

static sitl_t *new_sim(const char *af_path, const loop_cfg_t *lc, airframe_t *af)
{
    *af = test_load_airframe(af_path);
    sitl_cfg_t cfg;
    sitl_cfg_default(&cfg);
    if (lc) cfg.loop = *lc;
    sitl_t *s = malloc(sizeof *s);
    if (!s || sitl_init(s, af, &cfg)) {
        free(s);
        return NULL;
    }
    return s;
}

TEST(with_the_filters_off_the_flight_stack_gets_the_raw_samples)
{
    loop_cfg_t lc;
    loop_cfg_default(&lc);
    lc.gyro_lpf_hz = lc.accel_lpf_hz = 0.0f;
    lc.notch_harmonics = 0;
    airframe_t af;
    sitl_t *s = new_sim("firmware/airframes/quad_x.af", &lc, &af);
    CHECK(s != NULL);
    if (!s) return;
    scen_result_t res;
    const scenario_t *sc = scenario_find("hover");
    /* fly a few seconds through the scenario runner, then step on by hand */
    scenario_run(sc, s, 4.0, NULL, 0, &res, NULL, NULL);
    int bad = 0;
    for (int k = 0; k < 500; k++) {
        sitl_step(s);
        const fc_input_t *raw = &s->in, *got = &s->loop.in;
        bad += memcmp(raw->gyro_rad_s, got->gyro_rad_s, sizeof raw->gyro_rad_s) != 0;
        bad += memcmp(raw->accel_m_s2, got->accel_m_s2, sizeof raw->accel_m_s2) != 0;
        bad += memcmp(&raw->cmd, &got->cmd, sizeof raw->cmd) != 0;
        bad += raw->vbat_v != got->vbat_v || raw->rotor_speed_valid != got->rotor_speed_valid;
        for (int i = 0; i < af.n_rotors; i++)
            if (fabsf(raw->rotor_speed_rad_s[i] - got->rotor_speed_rad_s[i]) > 1e-6f * raw->rotor_speed_rad_s[i] + 1e-6f) bad++;
    }
    CHECK(bad == 0, "%d differences", bad);
    CHECK(s->loop.cnt.cmd_src == CMD_SRC_LINK);
    free(s);
}

TEST(notches_sit_on_the_rotors_true_frequencies)
{
    loop_cfg_t lc;
    loop_cfg_default(&lc);
    lc.notch_harmonics = 2;
    lc.notch_min_hz = 30.0f;
    airframe_t af;
    const char *names[] = {"firmware/airframes/quad_x.af", "firmware/airframes/octo_x.af"};
    for (int a = 0; a < 2; a++) {
        sitl_t *s = new_sim(names[a], &lc, &af);
        CHECK(s != NULL);
        if (!s) continue;
        scen_result_t res;
        scenario_run(scenario_find("hover"), s, 5.0, NULL, 0, &res, NULL, NULL);
        for (int i = 0; i < af.n_rotors; i++) {
            double f_true = s->plant.x.phi_rad_s[i] / (2 * PI);
            const filter_notch3_t *n1 = &s->loop.notch[i][0], *n2 = &s->loop.notch[i][1];
            CHECK(n1->on, "%s rotor %d: %.1f Hz", af.name, i, f_true);
            CHECK_REL(n1->centre_hz, f_true, 0.02);
            if (2 * f_true < FILTER_MAX_FRACTION * s->loop.fs_hz) {
                CHECK(n2->on);
                CHECK_REL(n2->centre_hz, 2 * f_true, 0.02);
            } else {
                CHECK(!n2->on, "%s rotor %d: 2x %.1f Hz is above the usable band", af.name, i, 2 * f_true);
            }
        }
        free(s);
    }
}

static void fill_sample(loop_sample_t *smp, uint32_t t_us, int k)
{
    memset(smp, 0, sizeof *smp);
    smp->t_us = t_us;
    for (int j = 0; j < 3; j++) {
        smp->gyro_rad_s[j] = 0.001f * (float)((k * 7 + j * 3) % 11);
        smp->accel_m_s2[j] = (j == 2 ? 9.8f : 0.0f) + 0.01f * (float)((k * 5 + j) % 7);
    }
    smp->vbat_v = 16.0f;
    smp->ibat_a = 1.0f;
}

TEST(a_stuck_imu_reaches_the_frozen_check_and_nan_the_nan_check)
{
    airframe_t af = test_load_airframe("firmware/airframes/quad_x.af");
    loop_t *lp = malloc(sizeof *lp);
    CHECK(lp && loop_init(lp, &af, 0.001f, NULL) == 0);
    if (!lp) return;
    fc_output_t out;
    loop_sample_t smp;
    uint32_t t = 0;
    for (int k = 0; k < 200; k++, t += 1000) {
        fill_sample(&smp, t, k);
        loop_step(lp, &smp, &out);
    }
    CHECK(!(out.tlm.sensor_faults & (FS_SENS_GYRO_ANY | FS_SENS_ACC_ANY)), "healthy: %x", out.tlm.sensor_faults);
    /* the same raw words for longer than the frozen window (50 ms) */
    fill_sample(&smp, t, 3);
    for (int k = 0; k < 80; k++, t += 1000) {
        smp.t_us = t;
        loop_step(lp, &smp, &out);
    }
    CHECK(out.tlm.sensor_faults & FS_SENS_GYRO_FROZEN, "faults %x", out.tlm.sensor_faults);
    CHECK(out.tlm.sensor_faults & FS_SENS_ACC_FROZEN, "faults %x", out.tlm.sensor_faults);
    /* NaN: passed on (the check sees it), counted, and then forgotten */
    uint32_t resets = lp->cnt.imu_resets;
    fill_sample(&smp, t, 5);
    smp.gyro_rad_s[1] = (float)NAN;
    loop_step(lp, &smp, &out);
    t += 1000;
    CHECK(out.tlm.sensor_faults & FS_SENS_GYRO_NAN, "faults %x", out.tlm.sensor_faults);
    CHECK(lp->cnt.imu_resets == resets + 1);
    for (int k = 0; k < 100; k++, t += 1000) {
        fill_sample(&smp, t, k);
        loop_step(lp, &smp, &out);
        CHECK(isfinite(lp->in.gyro_rad_s[0]) && isfinite(lp->in.gyro_rad_s[1]) && isfinite(lp->in.gyro_rad_s[2]));
    }
    CHECK(!(out.tlm.sensor_faults & FS_SENS_GYRO_ANY), "faults %x", out.tlm.sensor_faults);
    free(lp);
}

TEST(erpm_becomes_mechanical_speed_and_only_where_valid)
{
    airframe_t af = test_load_airframe("firmware/airframes/quad_x.af");
    loop_t *lp = malloc(sizeof *lp);
    CHECK(lp && loop_init(lp, &af, 0.001f, NULL) == 0);
    if (!lp) return;
    loop_sample_t smp;
    fc_output_t out;
    fill_sample(&smp, 0, 0);
    smp.erpm_valid = 0x5u;
    for (int i = 0; i < 4; i++) smp.erpm[i] = 12000.0f + 1000.0f * (float)i;
    loop_step(lp, &smp, &out);
    int poles = af.motor_poles > 0 ? af.motor_poles : 14;
    /* eRPM / (poles / 2) rev/min -> rad/s */
    CHECK_REL(lp->in.rotor_speed_rad_s[0], 12000.0 / (poles / 2.0) * 2 * PI / 60, 1e-6);
    CHECK_REL(lp->in.rotor_speed_rad_s[2], 14000.0 / (poles / 2.0) * 2 * PI / 60, 1e-6);
    CHECK(lp->in.rotor_speed_rad_s[1] == 0.0f && lp->in.rotor_speed_valid == 0x5u);
    free(lp);
}

TEST(commands_come_through_the_selector)
{
    airframe_t af = test_load_airframe("firmware/airframes/quad_x.af");
    loop_t *lp = malloc(sizeof *lp);
    CHECK(lp && loop_init(lp, &af, 0.001f, NULL) == 0);
    if (!lp) return;
    loop_sample_t smp;
    fc_output_t out;
    fc_cmd_t link, rc;
    fc_cmd_neutral(&link);
    fc_cmd_neutral(&rc);
    link.link_alive = rc.link_alive = 1;
    link.p_w_m[0] = 1.0f;
    rc.mode = FC_MODE_ATTITUDE;
    rc.throttle = 0.25f;
    fill_sample(&smp, 1000000u, 0);
    loop_step(lp, &smp, &out);
    CHECK(lp->cnt.cmd_src == -1 && lp->in.cmd.link_alive == 0, "nothing yet: not alive");
    loop_put_cmd(lp, CMD_SRC_LINK, &link, 1000500u);
    fill_sample(&smp, 1001000u, 1);
    loop_step(lp, &smp, &out);
    CHECK(lp->cnt.cmd_src == CMD_SRC_LINK && lp->in.cmd.p_w_m[0] == 1.0f);
    loop_put_cmd(lp, CMD_SRC_RC, &rc, 1001500u);
    fill_sample(&smp, 1002000u, 2);
    loop_step(lp, &smp, &out);
    CHECK(lp->cnt.cmd_src == CMD_SRC_RC && lp->in.cmd.throttle == 0.25f, "the radio overrides the link");
    /* the radio goes silent past its timeout: back to the link (still fresh) */
    loop_put_cmd(lp, CMD_SRC_LINK, &link, 1400000u);
    fill_sample(&smp, 1400000u, 3);
    loop_step(lp, &smp, &out);
    CHECK(lp->cnt.cmd_src == CMD_SRC_LINK, "src %d", lp->cnt.cmd_src);
    CHECK(lp->cnt.periods == 4);
    free(lp);
}

TEST(every_notch_moves_at_least_once_a_millisecond)
{
    const char *names[] = {"firmware/airframes/quad_x.af", "firmware/airframes/octo_x.af"};
    const float rates[] = {1000, 2000, 4000, 8000};
    for (int a = 0; a < 2; a++) {
        airframe_t af = test_load_airframe(names[a]);
        loop_t *lp = malloc(sizeof *lp);
        for (int r = 0; r < 4 && lp; r++) {
            CHECK(loop_init(lp, &af, 1.0f / rates[r], NULL) == 0);
            /* rotors per period, times periods per ms, covers them all */
            int per = lp->notch_per_period, ppm = (int)(rates[r] / 1000.0f);
            CHECK(per * ppm >= af.n_rotors && (per - 1) * ppm < af.n_rotors, "%s %g Hz: %d per period",
                  af.name, rates[r], per);
        }
        free(lp);
    }
}

/* The simulated IMU mounted in each of the eight ways, the loop told so: the
 * same flight bit for bit (the rotations are exact); told wrong, not. */
TEST(a_rotated_imu_flies_the_same_flight)
{
    airframe_t af;
    fc_output_t ref;
    for (int r = 0; r < LOOP_ROT_COUNT; r++) {
        loop_cfg_t lc;
        loop_cfg_default(&lc);
        lc.rotation = (uint8_t)r;
        sitl_t *s = new_sim("firmware/airframes/quad_x.af", &lc, &af);
        CHECK(s != NULL);
        if (!s) continue;
        scen_result_t res;
        scenario_run(scenario_find("hover"), s, 3.0, NULL, 0, &res, NULL, NULL);
        if (r == 0) {
            ref = s->out;
            CHECK(s->out.tlm.state == FS_ARMED && s->plant.x.p_w_m[2] > 0.8, "flying");
        } else {
            CHECK(memcmp(ref.dshot_value, s->out.dshot_value, sizeof ref.dshot_value) == 0 &&
                  memcmp(ref.duty, s->out.duty, sizeof ref.duty) == 0, "rotation %d: another flight", r);
        }
        free(s);
    }
    /* mounted upside down, the loop not told: it does not fly */
    loop_cfg_t lc;
    loop_cfg_default(&lc);
    lc.rotation = LOOP_ROT_FLIP_YAW_0;
    sitl_t *s = new_sim("firmware/airframes/quad_x.af", &lc, &af);
    CHECK(s != NULL);
    if (!s) return;
    s->loop.cfg.rotation = LOOP_ROT_YAW_0;
    scen_result_t res;
    scenario_run(scenario_find("hover"), s, 3.0, NULL, 0, &res, NULL, NULL);
    CHECK(!(s->plant.x.p_w_m[2] > 0.8 && s->out.tlm.state == FS_ARMED), "flew with a wrong mounting");
    free(s);
}

int main(void)
{
    RUN(a_rotated_imu_flies_the_same_flight);
    RUN(every_notch_moves_at_least_once_a_millisecond);
    RUN(rotations_match_matrices_of_their_angles);
    RUN(with_the_filters_off_the_flight_stack_gets_the_raw_samples);
    RUN(notches_sit_on_the_rotors_true_frequencies);
    RUN(a_stuck_imu_reaches_the_frozen_check_and_nan_the_nan_check);
    RUN(erpm_becomes_mechanical_speed_and_only_where_valid);
    RUN(commands_come_through_the_selector);
    TEST_MAIN_END();
}
