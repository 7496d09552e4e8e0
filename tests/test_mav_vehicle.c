/* tests/test_mav_vehicle.c - the MAVLink vehicle's handlers on a real flight
 * stack (quad_x), against the protocol's rules: PARAM_SET always answered by
 * PARAM_VALUE (the current value when refused), geometry locked while armed, a
 * changed airframe value re-runs fc_init; NED/FRD at the boundary (values
 * worked out by hand from the frame definitions); streamed setpoints time out
 * into the failsafe; the mission upload handshake; COMMAND_ACK results. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "firmware/mavlink/mav_vehicle.h"
#include "host_sim/airframe_file.h"
#include "tests/harness.h"

#define HAL_PARAM_MAX_BYTES_T 2048 /* hal.h HAL_PARAM_MAX_BYTES */

static fc_t fc;
static airframe_t af;
static fc_output_t out;
static mav_vehicle_t mv;
static mav_env_t env;
static uint32_t now;

static void setup(void)
{
    char err[256];
    if (airframe_load("firmware/airframes/quad_x.af", &af, err, sizeof err)) { printf("%s\n", err); exit(1); }
    fc_init(&fc, &af, 0.001f);
    memset(&out, 0, sizeof out);
    out.n_rotors = af.n_rotors;
    out.tlm.q_est[0] = 1.0f;
    out.tlm.vbat_v = 16.0f;
    mav_vehicle_init(&mv, NULL);
    env.fc = &fc;
    env.af = &af;
    env.out = &out;
    env.ibat_a = 2.0f;
    now = 1000;
}

/* a frame from the ground station (sysid 255), through the vehicle's parser */
static void gcs_send(uint32_t id, const mav_val_t *v, size_t nv)
{
    static mav_tx_t tx = {255, 190, 0};
    uint8_t pl[MAV_MAX_PAYLOAD], buf[MAV_FRAME_MAX];
    const mav_msg_info_t *mi = mav_msg_find(id);
    size_t n = mav_encode(&tx, id, pl, mav_pack(mi, v, nv, pl), buf, sizeof buf);
    mav_vehicle_rx(&mv, &env, buf, n, now);
}

/* find the first message id in the vehicle's output; values into v; clears the output */
static int take(uint32_t id, mav_val_t *v, size_t nv)
{
    mav_parser_t p;
    mav_parser_init(&p);
    int found = 0;
    for (size_t i = 0; i < mv.out_len; i++) {
        mav_msg_t m;
        if (mav_parse_byte(&p, mv.out[i], &m) && m.msgid == id && !found) {
            static mav_msg_t keep;
            keep = m;
            mav_unpack(mav_msg_find(id), keep.payload, v, nv);
            found = 1;
        }
    }
    mv.out_len = 0;
    return found;
}

static void step(int n)
{
    for (int k = 0; k < n; k++) {
        now += 1000;
        mav_vehicle_step(&mv, &env, now);
    }
}

static void param_set(const char *id, float value)
{
    mav_val_t v[5] = {MAV_F(value), MAV_U(1), MAV_U(1), MAV_S(id), MAV_U(9)};
    gcs_send(MAV_ID_PARAM_SET, v, 5);
}

TEST(param_set_answers_with_the_value_in_force)
{
    setup();
    int n = mav_param_count(&env);
    CHECK(n == mav_param_find(&env, "AF_R1_PX") + 7 * af.n_rotors, "%d", n);
    param_set("AF_MASS", 1.25f);
    mav_val_t v[5];
    CHECK(take(MAV_ID_PARAM_VALUE, v, 5));
    CHECK(v[0].f == 1.25f && v[1].u == (unsigned)n && strncmp(v[3].s, "AF_MASS", 16) == 0);
    CHECK(af.mass_kg == 1.25 && fabsf(fc.mix.mp.mass_kg - 1.25f) < 1e-6f, "fc_init ran again: %g", fc.mix.mp.mass_kg);
    param_set("AF_MASS", 2e7f); /* the parser's range is up to 1e6 kg */
    CHECK(take(MAV_ID_PARAM_VALUE, v, 5) && v[0].f == 1.25f);
    param_set("AF_IXY", 1.0f); /* not positive definite any more */
    CHECK(take(MAV_ID_PARAM_VALUE, v, 5) && v[0].f == (float)af.inertia_kg_m2[3] && af.inertia_kg_m2[3] != 1.0);
    param_set("AF_MOTOR_POLES", 14.5f);
    CHECK(take(MAV_ID_PARAM_VALUE, v, 5) && v[0].f == (float)af.motor_poles && v[4].u == MAV_PARAM_INT32);
    int poles = af.motor_poles;
    param_set("AF_MOTOR_POLES", 13.0f); /* the parser wants them even */
    CHECK(take(MAV_ID_PARAM_VALUE, v, 5) && af.motor_poles == poles && v[0].f == (float)poles);
    param_set("AF_DUTY_MIN", (float)af.duty_max); /* duty_min < duty_max */
    CHECK(take(MAV_ID_PARAM_VALUE, v, 5) && af.duty_min < af.duty_max);
    /* armed: geometry refused, a gain taken into the running controller */
    fc.fs.state = FS_ARMED;
    param_set("AF_R2_PX", 0.5f);
    CHECK(take(MAV_ID_PARAM_VALUE, v, 5) && v[0].f == (float)af.rotor[1].pos_m[0] && af.rotor[1].pos_m[0] != 0.5);
    param_set("CTL_KPOS_XY", 2.5f);
    CHECK(take(MAV_ID_PARAM_VALUE, v, 5) && v[0].f == 2.5f);
    CHECK(fc.ctl.g.k_pos[0] == 2.5f && fc.ctl.g.k_pos[1] == 2.5f && fc.ctl.g.k_pos[2] != 2.5f);
    fc.fs.state = FS_DISARMED;
    /* a read by index and by name */
    mav_val_t r[4] = {MAV_I(3), MAV_U(1), MAV_U(1), MAV_S("")};
    gcs_send(MAV_ID_PARAM_REQUEST_READ, r, 4);
    CHECK(take(MAV_ID_PARAM_VALUE, v, 5) && v[2].u == 3);
    /* the list: every index once, paced */
    mav_val_t l[2] = {MAV_U(1), MAV_U(0)};
    gcs_send(MAV_ID_PARAM_REQUEST_LIST, l, 2);
    int seen = 0;
    for (int k = 0; k < 4 * n && seen < n; k++) {
        step(1);
        mav_parser_t p;
        mav_parser_init(&p);
        for (size_t i = 0; i < mv.out_len; i++) {
            mav_msg_t m;
            if (mav_parse_byte(&p, mv.out[i], &m) && m.msgid == MAV_ID_PARAM_VALUE) {
                mav_val_t pv[5];
                mav_unpack(mav_msg_find(22), m.payload, pv, 5);
                CHECK(pv[2].u == (unsigned)seen && pv[1].u == (unsigned)n, "%u %u", (unsigned)pv[2].u, seen);
                seen++;
            }
        }
        mv.out_len = 0;
    }
    CHECK(seen == n, "%d of %d", seen, n);
}

TEST(ned_frd_at_the_boundary)
{
    setup();
    /* world (north, west, up) = (1, 2, 3): NED (1, -2, -3) */
    out.tlm.p_est_m[0] = 1; out.tlm.p_est_m[1] = 2; out.tlm.p_est_m[2] = 3;
    /* yawed 90 deg to the west (left, counter-clockwise from above): NED yaw -90 deg */
    out.tlm.q_est[0] = 0.70710678f; out.tlm.q_est[3] = 0.70710678f;
    mv.once[4] = 1; /* LOCAL_POSITION_NED */
    mv.once[2] = 1; /* ATTITUDE */
    step(1);
    uint8_t keep[MAV_OUT_CAP];
    size_t kl = mv.out_len;
    memcpy(keep, mv.out, kl);
    mav_val_t v[7];
    CHECK(take(MAV_ID_LOCAL_POSITION_NED, v, 7) && v[1].f == 1 && v[2].f == -2 && v[3].f == -3);
    memcpy(mv.out, keep, kl);
    mv.out_len = kl;
    CHECK(take(MAV_ID_ATTITUDE, v, 7));
    CHECK_NEAR(v[3].f, -1.5707963, 1e-5);
    CHECK_NEAR(v[1].f, 0, 1e-6);
    /* a position target in NED goes to world z-up */
    mv.gcs_seen = 1;
    mav_val_t t[16] = {MAV_U(0), MAV_F(4), MAV_F(5), MAV_F(-6), MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0),
                       MAV_F(0), MAV_F(0), MAV_F(0.5f), MAV_F(0), MAV_U(0x0BF8), MAV_U(1), MAV_U(1), MAV_U(1)};
    gcs_send(MAV_ID_SET_POSITION_TARGET_LOCAL_NED, t, 16);
    fc_cmd_t c;
    CHECK(mav_vehicle_cmd(&mv, now, &c) == 1);
    CHECK(c.p_w_m[0] == 4 && c.p_w_m[1] == -5 && c.p_w_m[2] == 6 && c.waypoint == 1 && c.mode == FC_MODE_POSITION);
    CHECK(c.yaw_rad == -0.5f);
    /* an attitude target: roll right 0.2 rad in FRD is a roll about forward by +0.2 in FLU too;
     * pitch up in FRD (+) is nose up = rotation about FLU y (left) by -: q (w, x, -y, -z) */
    float h = 0.1f;
    mav_val_t a[13] = {MAV_U(0), MAV_F(cosf(h)), MAV_F(sinf(h)), MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0),
                       MAV_F(0.6f), MAV_U(1), MAV_U(1), MAV_U(7), MAV_F(0)};
    gcs_send(MAV_ID_SET_ATTITUDE_TARGET, a, 13);
    CHECK(mav_vehicle_cmd(&mv, now, &c) == 1);
    CHECK(c.mode == FC_MODE_ATTITUDE && fabsf(c.q_bw[1] - sinf(h)) < 1e-6f && c.throttle == 0.6f);
    mav_val_t b[13] = {MAV_U(0), MAV_F(cosf(h)), MAV_F(0), MAV_F(sinf(h)), MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0),
                       MAV_F(0.6f), MAV_U(1), MAV_U(1), MAV_U(7), MAV_F(0)};
    gcs_send(MAV_ID_SET_ATTITUDE_TARGET, b, 13);
    CHECK(mav_vehicle_cmd(&mv, now, &c) == 1 && fabsf(c.q_bw[2] + sinf(h)) < 1e-6f);
    /* rates only (attitude ignored): FRD (p, q, r) -> FLU (p, -q, -r) */
    mav_val_t rr[13] = {MAV_U(0), MAV_F(1), MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0.1f), MAV_F(0.2f), MAV_F(0.3f),
                        MAV_F(0.5f), MAV_U(1), MAV_U(1), MAV_U(128), MAV_F(0)};
    gcs_send(MAV_ID_SET_ATTITUDE_TARGET, rr, 13);
    CHECK(mav_vehicle_cmd(&mv, now, &c) == 1 && c.mode == FC_MODE_RATE && c.rate_b_rad_s[0] == 0.1f &&
          c.rate_b_rad_s[1] == -0.2f && c.rate_b_rad_s[2] == -0.3f);
    /* a fully actuated frame, thrust masked: the attitude apart, the position held */
    fc.act.force_rank = 3;
    mav_val_t fa[13] = {MAV_U(0), MAV_F(cosf(h)), MAV_F(sinf(h)), MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0),
                        MAV_F(0), MAV_F(0), MAV_U(1), MAV_U(1), MAV_U(7 | 64), MAV_F(0)};
    gcs_send(MAV_ID_SET_ATTITUDE_TARGET, fa, 13);
    CHECK(mav_vehicle_cmd(&mv, now, &c) == 1 && c.mode == FC_MODE_POSITION && c.use_q == 1 &&
          fabsf(c.q_bw[1] - sinf(h)) < 1e-6f && mv.mode == MAV_MODE_POSITION);
    fc.act.force_rank = 1;
    gcs_send(MAV_ID_SET_ATTITUDE_TARGET, rr, 13);
    /* the stream stops: after MAV_OFFB_TO_S the source is no longer delivered (failsafe) */
    step((int)(mv.set.offb_timeout_s * 1000.0f) - 10);
    CHECK(mav_vehicle_cmd(&mv, now, &c) == 1);
    step(20);
    CHECK(mav_vehicle_cmd(&mv, now, &c) == 0);
}

TEST(commands_answered)
{
    setup();
    mav_val_t v[11] = {MAV_F(1), MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0), MAV_U(400), MAV_U(1),
                       MAV_U(1), MAV_U(0)};
    gcs_send(MAV_ID_COMMAND_LONG, v, 11);
    mav_val_t a[6];
    CHECK(take(MAV_ID_COMMAND_ACK, a, 6) == 0, "no ACK before the flight stack answers");
    /* the flight stack refuses: DENIED */
    out.tlm.n_events = 1;
    out.tlm.events[0].kind = TLM_EV_ARM_REFUSED;
    out.tlm.events[0].reason = FS_R_REFUSE_SENSORS;
    step(1);
    out.tlm.n_events = 0;
    CHECK(take(MAV_ID_COMMAND_ACK, a, 6) && a[0].u == 400 && a[1].u == 2 && a[4].u == 255 && a[5].u == 190);
    /* it arms: ACCEPTED; a retry and a request in between do not answer it early */
    gcs_send(MAV_ID_COMMAND_LONG, v, 11);
    gcs_send(MAV_ID_COMMAND_LONG, v, 11);
    mav_val_t rq[11] = {MAV_F(148), MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0), MAV_U(512),
                        MAV_U(1), MAV_U(1), MAV_U(0)};
    gcs_send(MAV_ID_COMMAND_LONG, rq, 11);
    CHECK(take(MAV_ID_COMMAND_ACK, a, 6) && a[0].u == 512, "only the request's ACK so far");
    fc_cmd_t c;
    CHECK(mav_vehicle_cmd(&mv, now, &c) == 1 && c.arm == 0, "the edge: low first");
    CHECK(mav_vehicle_cmd(&mv, now, &c) == 1 && c.arm == 1 && c.link_alive == 1);
    out.tlm.state = FS_ARMED;
    step(1);
    CHECK(take(MAV_ID_COMMAND_ACK, a, 6) && a[1].u == 0);
    /* motor test while armed: DENIED; reboot while armed: DENIED; unknown: UNSUPPORTED */
    v[7].u = 209; v[0].f = 1; v[2].f = 10; v[3].f = 1;
    gcs_send(MAV_ID_COMMAND_LONG, v, 11);
    CHECK(take(MAV_ID_COMMAND_ACK, a, 6) && a[0].u == 209 && a[1].u == 2);
    v[7].u = 246; v[0].f = 1;
    gcs_send(MAV_ID_COMMAND_LONG, v, 11);
    CHECK(take(MAV_ID_COMMAND_ACK, a, 6) && a[1].u == 2);
    v[7].u = 31000;
    gcs_send(MAV_ID_COMMAND_LONG, v, 11);
    CHECK(take(MAV_ID_COMMAND_ACK, a, 6) && a[1].u == 3);
    /* LAND: accepted, fc_cmd_t.land */
    v[7].u = 21;
    gcs_send(MAV_ID_COMMAND_LONG, v, 11);
    CHECK(take(MAV_ID_COMMAND_ACK, a, 6) && a[1].u == 0);
    CHECK(mav_vehicle_cmd(&mv, now, &c) == 1 && c.land == 1);
    /* disarmed (landed): land and arm drop */
    out.tlm.state = FS_DISARMED;
    step(1);
    CHECK(mav_vehicle_cmd(&mv, now, &c) == 1 && c.land == 0 && c.arm == 0);
    /* motor test disarmed: accepted, a bench profile for rotor 1 at 10 % for 1 s */
    v[7].u = 209; v[0].f = 1; v[1].f = 0; v[2].f = 10; v[3].f = 1; v[4].f = 0;
    gcs_send(MAV_ID_COMMAND_LONG, v, 11);
    CHECK(take(MAV_ID_COMMAND_ACK, a, 6) && a[1].u == 0 && mv.bench_req && mv.bench.motor_mask == 1u &&
          fabsf(mv.bench.profile.seg[0].duty - 0.1f) < 1e-6f);
    /* the ground station silent for MAV_GCS_TO_S: not delivered any more */
    step((int)(mv.set.gcs_timeout_s * 1000.0f) + 1);
    CHECK(mav_vehicle_cmd(&mv, now, &c) == 0);
}

TEST(mission_upload_handshake)
{
    setup();
    mav_val_t cnt[5] = {MAV_U(2), MAV_U(1), MAV_U(1), MAV_U(0), MAV_U(0)};
    gcs_send(MAV_ID_MISSION_COUNT, cnt, 5);
    mav_val_t r[4];
    CHECK(take(MAV_ID_MISSION_REQUEST_INT, r, 4) && r[0].u == 0);
    mav_val_t it[15] = {MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0), MAV_I(0), MAV_I(0), MAV_F(2), MAV_U(1),
                        MAV_U(16), MAV_U(1), MAV_U(1), MAV_U(1), MAV_U(0), MAV_U(1), MAV_U(0)};
    gcs_send(MAV_ID_MISSION_ITEM_INT, it, 15); /* seq 1 first: out of order */
    CHECK(take(MAV_ID_MISSION_REQUEST_INT, r, 4) && r[0].u == 0);
    it[7].u = 0;
    gcs_send(MAV_ID_MISSION_ITEM_INT, it, 15);
    CHECK(take(MAV_ID_MISSION_REQUEST_INT, r, 4) && r[0].u == 1);
    step(350); /* no answer: asked again */
    CHECK(take(MAV_ID_MISSION_REQUEST_INT, r, 4) && r[0].u == 1);
    it[7].u = 1;
    it[8].u = 5000; /* a command we cannot fly: MAV_MISSION_UNSUPPORTED */
    gcs_send(MAV_ID_MISSION_ITEM_INT, it, 15);
    mav_val_t a[5];
    CHECK(take(MAV_ID_MISSION_ACK, a, 5) && a[2].u == 3 && mv.n_items == 0);
    cnt[0].u = MAV_MISSION_MAX + 1;
    gcs_send(MAV_ID_MISSION_COUNT, cnt, 5);
    CHECK(take(MAV_ID_MISSION_ACK, a, 5) && a[2].u == 4, "no space");
    /* fence / rally: none, answered with count 0 */
    mav_val_t rl[3] = {MAV_U(1), MAV_U(1), MAV_U(1)};
    gcs_send(MAV_ID_MISSION_REQUEST_LIST, rl, 3);
    mav_val_t c[5];
    CHECK(take(MAV_ID_MISSION_COUNT, c, 5) && c[0].u == 0 && c[3].u == 1);
}

static int count_over(uint32_t id, int ms)
{
    int n = 0;
    for (int k = 0; k < ms; k++) {
        step(1);
        mav_parser_t p;
        mav_parser_init(&p);
        for (size_t i = 0; i < mv.out_len; i++) {
            mav_msg_t m;
            if (mav_parse_byte(&p, mv.out[i], &m) && m.msgid == id) n++;
        }
        mv.out_len = 0;
    }
    return n;
}

TEST(message_rates)
{
    setup();
    int hb = count_over(MAV_ID_HEARTBEAT, 5000);
    CHECK(hb >= 5 && hb <= 6, "HEARTBEAT at 1 Hz: %d in 5 s", hb);
    int at = count_over(MAV_ID_ATTITUDE, 1000);
    CHECK(at >= 10 && at <= 11, "ATTITUDE at 10 Hz by default: %d", at);
    mav_val_t v[11] = {MAV_F(30), MAV_F(20000), MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0), MAV_U(511),
                       MAV_U(1), MAV_U(1), MAV_U(0)};
    gcs_send(MAV_ID_COMMAND_LONG, v, 11);
    mav_val_t a[6];
    CHECK(take(MAV_ID_COMMAND_ACK, a, 6) && a[0].u == 511 && a[1].u == 0);
    int n = count_over(MAV_ID_ATTITUDE, 1000);
    CHECK(n >= 49 && n <= 51, "SET_MESSAGE_INTERVAL 20 ms: %d in 1 s", n);
    mav_val_t d[6] = {MAV_U(0), MAV_U(1), MAV_U(1), MAV_U(10), MAV_U(0)}; /* EXTRA1 off */
    gcs_send(MAV_ID_REQUEST_DATA_STREAM, d, 6);
    CHECK(count_over(MAV_ID_ATTITUDE, 1000) == 0, "REQUEST_DATA_STREAM stop");
    mav_val_t r[11] = {MAV_F(30), MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0), MAV_U(512),
                       MAV_U(1), MAV_U(1), MAV_U(0)};
    gcs_send(MAV_ID_COMMAND_LONG, r, 11);
    CHECK(count_over(MAV_ID_ATTITUDE, 100) == 1, "REQUEST_MESSAGE: one now");
}

TEST(store_blob_roundtrip)
{
    setup();
    param_set("CTL_KVEL_Z", 3.25f);
    param_set("MAV_TKOFF_ALT", 4.0f);
    mv.out_len = 0;
    uint8_t blob[HAL_PARAM_MAX_BYTES_T];
    size_t n = mav_params_pack(&env, &mv.set, blob, sizeof blob);
    CHECK(n == 6u + 8u * (unsigned)mav_param_count(&env) && n <= HAL_PARAM_MAX_BYTES_T, "%zu", n);
    CHECK(mav_params_pack(&env, &mv.set, blob, 10) == 0);
    /* a fresh vehicle and flight stack ("after a reset") */
    fc_init(&fc, &af, 0.001f);
    mav_settings_t set;
    mav_settings_default(&set);
    CHECK(fc.prm.ctl.k_vel[2] != 3.25f && set.takeoff_alt_m != 4.0f);
    int reinit;
    int k = mav_params_unpack(&env, &set, blob, n, &reinit);
    CHECK(k == mav_param_count(&env), "%d applied", k);
    CHECK(fc.prm.ctl.k_vel[2] == 3.25f && set.takeoff_alt_m == 4.0f);
    blob[0] = 'X';
    CHECK(mav_params_unpack(&env, &set, blob, n, &reinit) == -1);
    CHECK(mav_params_unpack(&env, &set, blob, 3, &reinit) == -1);
}

TEST(manual_control_as_sticks)
{
    setup();
    mav_val_t sm[11] = {MAV_F(1), MAV_F(6), MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0), MAV_U(176),
                        MAV_U(1), MAV_U(1), MAV_U(0)};
    gcs_send(MAV_ID_COMMAND_LONG, sm, 11); /* DO_SET_MODE custom 6: MANUAL */
    mav_val_t a[6];
    CHECK(take(MAV_ID_COMMAND_ACK, a, 6) && a[0].u == 176 && a[1].u == 0 && mv.mode == MAV_MODE_MANUAL);
    /* full forward stick, half right roll, 60 % thrust */
    mav_val_t mc[6] = {MAV_I(1000), MAV_I(500), MAV_I(600), MAV_I(0), MAV_U(0), MAV_U(1)};
    gcs_send(MAV_ID_MANUAL_CONTROL, mc, 6);
    fc_cmd_t c;
    CHECK(mav_vehicle_cmd(&mv, now, &c) == 1 && c.mode == FC_MODE_ATTITUDE && fabsf(c.throttle - 0.6f) < 1e-6f);
    /* FLU: nose down is a positive rotation about y (left), right side down about x (forward) */
    float tilt = fc.prm.ctl.tilt_max_rad;
    float e_pitch = 2.0f * asinf(c.q_bw[2]), e_roll = 2.0f * asinf(c.q_bw[1]);
    CHECK(fabsf(e_pitch - tilt) < 0.05f * tilt && fabsf(e_roll - 0.5f * tilt) < 0.1f * tilt, "%g %g (tilt %g)",
          e_pitch, e_roll, tilt);
    /* the joystick falls silent: after MAV_OFFB_TO_S the failsafe takes over */
    step((int)(mv.set.offb_timeout_s * 1000.0f) + 5);
    CHECK(mav_vehicle_cmd(&mv, now, &c) == 0);
    /* watching only (another source flies): flight commands rejected for now */
    mv.watch_only = 1;
    sm[7].u = 400;
    gcs_send(MAV_ID_COMMAND_LONG, sm, 11);
    CHECK(take(MAV_ID_COMMAND_ACK, a, 6) && a[0].u == 400 && a[1].u == 1);
}

TEST(heartbeat_type_from_rotor_count)
{
    static const char *const names[] = {"quad_x", "octo_x", "tilted_hexa", "omnicopter", "y6", "cf21_nano"};
    setup();
    for (int k = 0; k < 6; k++) {
        char path[128], err[256];
        snprintf(path, sizeof path, "firmware/airframes/%s.af", names[k]);
        if (airframe_load(path, &af, err, sizeof err)) { CHECK(0, "%s", err); continue; }
        fc_init(&fc, &af, 0.001f);
        mav_vehicle_init(&mv, NULL);
        now = 1000;
        step(1);
        mav_val_t v[6];
        CHECK(take(MAV_ID_HEARTBEAT, v, 6));
        /* MAV_TYPE: QUADROTOR 2, HEXAROTOR 13, OCTOROTOR 14, TRICOPTER 15, GENERIC_MULTIROTOR 43 */
        unsigned want = af.n_rotors == 4 ? 2 : af.n_rotors == 6 ? 13 : af.n_rotors == 8 ? 14 : af.n_rotors == 3 ? 15 : 43;
        CHECK(v[1].u == want && v[2].u == 0 && v[5].u == 3, "%s: %d rotors, type %u", names[k], af.n_rotors,
              (unsigned)v[1].u);
    }
}

int main(void)
{
    RUN(heartbeat_type_from_rotor_count);
    RUN(manual_control_as_sticks);
    RUN(store_blob_roundtrip);
    RUN(message_rates);
    RUN(param_set_answers_with_the_value_in_force);
    RUN(ned_frd_at_the_boundary);
    RUN(commands_answered);
    RUN(mission_upload_handshake);
    TEST_MAIN_END();
}
