/* tests/test_hitl_link.c - the pieces of the standalone loop and HITL that run
 * on the host too: the stored settings (firmware/settings.h), the IMU
 * mounting as the loop's rotation (firmware/imu_mount.h), and
 * the HITL / loop-status messages (firmware/link_frame.h).
 * Truth: hand-written byte layouts and the loop body's own loop_rotate. */
#include <math.h>
#include <string.h>

#include "firmware/imu_mount.h"
#include "firmware/link_frame.h"
#include "firmware/loop.h"
#include "firmware/settings.h"
#include "tests/harness.h"

TEST(settings_rates)
{
    CHECK(settings_rate_ok(1000) && settings_rate_ok(2000) && settings_rate_ok(4000) && settings_rate_ok(8000));
    CHECK(!settings_rate_ok(0) && !settings_rate_ok(500) && !settings_rate_ok(3000) && !settings_rate_ok(16000));
}

TEST(settings_area)
{
    uint8_t a[4] = {0, 0, 0xEE, 0xEE};
    CHECK(settings_put(a, sizeof a, 4000) == 2 && a[0] == 0xA0 && a[1] == 0x0F && a[2] == 0xEE, "u16 LE, 2 bytes");
    CHECK(settings_loop_rate(a, 2) == 4000);
    CHECK(settings_loop_rate(a, 1) == SETTINGS_RATE_DEFAULT_HZ, "too short: the default");
    CHECK(settings_loop_rate(NULL, 0) == 1000, "an upload writes none: 1 kHz");
    CHECK(settings_put(a, sizeof a, 3000) == 0 && settings_put(a, 1, 1000) == 0, "bad rate, no room");
    a[0] = 0xB8;  /* 3000 stored: out of range, the default */
    a[1] = 0x0B;
    CHECK(settings_loop_rate(a, 2) == SETTINGS_RATE_DEFAULT_HZ);
}

/* The mounting matrix of each loop rotation, from loop_rotate itself. */
static void matrix_of(int rot, int8_t m[9])
{
    for (int j = 0; j < 3; j++) {
        float e[3] = {0, 0, 0}, c[3];
        e[j] = 1.0f;
        loop_rotate((uint8_t)rot, e, c);
        for (int i = 0; i < 3; i++) m[3 * i + j] = (int8_t)c[i];
    }
}

TEST(imu_mount_rotations)
{
    /* the board files' mountings: identity, the Omnibus F4's CW180, the netduino2's yaw 90 */
    static const int8_t id[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, cw180[9] = {-1, 0, 0, 0, -1, 0, 0, 0, 1},
                        yaw90[9] = {0, -1, 0, 1, 0, 0, 0, 0, 1}, bad[9] = {1, 1, 0, 0, 1, 0, 0, 0, 1};
    CHECK(imu_mount_rotation(id) == LOOP_ROT_YAW_0);
    CHECK(imu_mount_rotation(cw180) == LOOP_ROT_YAW_180);
    CHECK(imu_mount_rotation(yaw90) == LOOP_ROT_YAW_90);
    CHECK(imu_mount_rotation(bad) == -1);
    for (int rot = 0; rot < LOOP_ROT_COUNT; rot++) {
        int8_t m[9];
        matrix_of(rot, m);
        CHECK(imu_mount_rotation(m) == rot, "rotation %d", rot);
        m[0] = (int8_t)(m[0] ? 0 : 1);  /* one entry changed: no rotation any more */
        CHECK(imu_mount_rotation(m) == -1, "rotation %d altered", rot);
    }
}

TEST(hitl_sample_round_trip)
{
    loop_sample_t s, r;
    fc_cmd_t c, rc;
    memset(&s, 0, sizeof s);
    s.t_us = 123456u;
    s.gyro_rad_s[0] = 0.5f;
    s.gyro_rad_s[2] = __builtin_nanf("");  /* floats travel as bits, not judged */
    s.accel_m_s2[2] = 9.80665f;
    s.vbat_v = 12.4f;
    s.ibat_a = 3.5f;
    s.erpm_valid = 0x5u;
    s.erpm[0] = 12000.0f;
    s.erpm[2] = 13000.0f;
    s.ext_pos_new = 1;
    s.ext_pos_w_m[1] = -2.0f;
    s.ext_yaw_new = 1;
    s.ext_yaw_rad = 0.25f;
    fc_cmd_neutral(&c);
    c.arm = 1;
    c.link_alive = 1;
    c.land = 1;
    c.p_w_m[2] = 1.0f;
    c.throttle = 0.4f;
    uint8_t b[LINK_MAX_PAYLOAD];
    int n = link_pack_hitl_sample(77u, &s, &c, b, sizeof b);
    CHECK(n == 201, "length %d", n); /* 4 step + 88 IMU, battery, eRPM + 31 external + 78 command */
    CHECK(b[0] == 77 && b[4] == 0x40 && b[5] == 0xE2 && b[6] == 0x01, "step, then t_us little-endian");
    uint32_t step = 0;
    CHECK(link_unpack_hitl_sample(&step, &r, &rc, b, (size_t)n) == LINK_OK && step == 77u);
    CHECK(memcmp(r.gyro_rad_s, s.gyro_rad_s, sizeof s.gyro_rad_s) == 0 && r.t_us == s.t_us && r.erpm_valid == 5u &&
          r.erpm[2] == 13000.0f && r.ext_pos_w_m[1] == -2.0f && r.ext_yaw_rad == 0.25f && r.ibat_a == 3.5f);
    CHECK(rc.arm == 1 && rc.land == 1 && rc.link_alive == 1 && rc.p_w_m[2] == 1.0f && rc.throttle == 0.4f &&
          rc.q_bw[0] == c.q_bw[0]);
    CHECK(link_unpack_hitl_sample(&step, &r, &rc, b, (size_t)n - 1) == LINK_ERR_LENGTH);
    CHECK(link_pack_hitl_sample(1u, &s, &c, b, 100) == LINK_ERR_SPACE);
    /* the command alone: FC_CMD */
    n = link_pack_fc_cmd(&c, b, sizeof b);
    CHECK(n == 78, "FC_CMD length %d", n);  /* 5 u8, 10 f32, u8, 8 f32 */
    memset(&rc, 0, sizeof rc);
    CHECK(link_unpack_fc_cmd(&rc, b, (size_t)n) == LINK_OK && rc.arm == 1 && rc.throttle == 0.4f);
}

TEST(hitl_start_ready_status)
{
    uint8_t b[LINK_MAX_PAYLOAD];
    link_hitl_start_t st = {1656u, 0xBEEFu, 2000u, LINK_HITL_F_ESC}, st2;
    int n = link_pack_hitl_start(&st, b, sizeof b);
    CHECK(n == 9 && b[4] == 0xEF && b[5] == 0xBE && b[6] == 0xD0 && b[7] == 0x07 && b[8] == 1, "layout (%d)", n);
    CHECK(link_unpack_hitl_start(&st2, b, 9) == LINK_OK && st2.rate_hz == 2000u && st2.text_len == 1656u);
    b[8] = 0x02;
    CHECK(link_unpack_hitl_start(&st2, b, 9) == LINK_ERR_VALUE, "unknown flag");

    link_hitl_ready_t r, r2;
    memset(&r, 0, sizeof r);
    r.rc = LINK_HITL_ERR_ARMED;
    r.rate_hz = 1000;
    r.imu_rot[0] = -1;
    r.imu_rot[4] = -1;
    r.imu_rot[8] = 1;
    memcpy(r.msg, "hi", 2);
    n = link_pack_hitl_ready(&r, b, sizeof b);
    CHECK(n == 91, "length %d", n);
    CHECK(link_unpack_hitl_ready(&r2, b, (size_t)n) == LINK_OK && r2.rc == LINK_HITL_ERR_ARMED && r2.imu_rot[0] == -1 &&
          !strcmp(r2.msg, "hi"));
    b[14] = 2;  /* imu_rot[0] = 2: not a signed permutation entry */
    CHECK(link_unpack_hitl_ready(&r2, b, (size_t)n) == LINK_ERR_VALUE);

    link_loop_status_t s, s2;
    memset(&s, 0, sizeof s);
    s.mode = LINK_LOOP_STANDALONE;
    s.af_source = LINK_AF_BUILT_IN;
    s.rate_hz = 8000;
    s.imu_rc = -2;
    s.periods = 100000u;
    s.overruns = 3;
    memcpy(s.airframe, "quad_x", 6);
    n = link_pack_loop_status(&s, b, sizeof b);
    CHECK(n == 52, "length %d", n);
    CHECK(link_unpack_loop_status(&s2, b, (size_t)n) == LINK_OK && s2.periods == 100000u && s2.imu_rc == -2 &&
          s2.rate_hz == 8000 && !strcmp(s2.airframe, "quad_x"));
    b[0] = 9;
    CHECK(link_unpack_loop_status(&s2, b, (size_t)n) == LINK_ERR_VALUE, "unknown mode");
}

int main(void)
{
    RUN(settings_rates);
    RUN(settings_area);
    RUN(imu_mount_rotations);
    RUN(hitl_sample_round_trip);
    RUN(hitl_start_ready_status);
    TEST_MAIN_END();
}
