/* tests/test_loop_decoders.c - the loop body with its command decoders
 * attached (firmware/loop.h: loop_attach_rc, loop_attach_mav): a CRSF byte
 * stream and MAVLink frames go in, the vehicle (SITL's plant, flown by
 * loop_step inside sitl_step) and the bytes that come back out are checked:
 * arming and flying by radio, CRSF telemetry, a COMMAND_LONG arm, the owner
 * rule against the ground station, a DO_MOTOR_TEST reaching the bench mode.
 *
 * Independent truth: the CRSF frames are built here bit by bit from the
 * layout in the protocol notes (0xC8, len, type 0x16, 16 x 11 bit LSB first,
 * 172..992..1811 <-> 988..1500..2012 us, CRC-8 poly 0xD5 over type and
 * payload), as are the MAVLink v2 frames (0xFD, X.25 CRC over len..payload
 * then CRC_EXTRA: HEARTBEAT 50, COMMAND_LONG 152, COMMAND_ACK 143), and the
 * frames coming back are parsed by the same rules. SITL's runner puts a
 * neutral, disarmed link command every period: the bystander of the
 * selector's owner rule (firmware/cmd_source.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "firmware/loop.h"
#include "host_sim/sitl.h"
#include "tests/harness.h"
#include "tests/lib/load_airframe.h"

/* ---- an independent CRSF encoder ---- */
static uint8_t crc8_d5(const uint8_t *p, size_t n)
{
    uint8_t c = 0;
    for (size_t i = 0; i < n; i++) {
        c ^= p[i];
        for (int k = 0; k < 8; k++) c = (uint8_t)((c & 0x80u) ? (unsigned)(c << 1) ^ 0xD5u : (unsigned)(c << 1));
    }
    return c;
}

static size_t crsf_channels(const uint16_t us[16], uint8_t f[26])
{
    memset(f, 0, 26);
    f[0] = 0xC8;
    f[1] = 24; /* type + 22 + crc */
    f[2] = 0x16;
    for (int i = 0; i < 16; i++) {
        long v = lround(172.0 + ((double)us[i] - 988.0) * (1811.0 - 172.0) / (2012.0 - 988.0));
        for (int k = 0; k < 11; k++) {
            int bit = i * 11 + k;
            if ((v >> k) & 1) f[3 + bit / 8] |= (uint8_t)(1u << (bit % 8));
        }
    }
    f[25] = crc8_d5(f + 2, 23);
    return 26;
}

static size_t crsf_link_stats(uint8_t lq, uint8_t f[14])
{
    const uint8_t p[10] = {60, 62, lq, 9, 0, 4, 3, 70, lq, 8};
    f[0] = 0xC8;
    f[1] = 12;
    f[2] = 0x14;
    memcpy(f + 3, p, 10);
    f[13] = crc8_d5(f + 2, 11);
    return 14;
}

/* ---- an independent MAVLink v2 encoder / parser ---- */
static uint16_t x25(uint16_t crc, uint8_t b)
{
    uint8_t t = (uint8_t)(b ^ (uint8_t)crc);
    t ^= (uint8_t)(t << 4);
    return (uint16_t)((crc >> 8) ^ ((uint16_t)t << 8) ^ ((uint16_t)t << 3) ^ (t >> 4));
}

static size_t mav2_frame(uint8_t seq, uint32_t msgid, uint8_t crc_extra, const uint8_t *pl, uint8_t len, uint8_t *f)
{
    f[0] = 0xFD;
    f[1] = len;
    f[2] = 0;
    f[3] = 0;
    f[4] = seq;
    f[5] = 255; /* a ground station */
    f[6] = 190;
    f[7] = (uint8_t)msgid;
    f[8] = (uint8_t)(msgid >> 8);
    f[9] = (uint8_t)(msgid >> 16);
    memcpy(f + 10, pl, len);
    uint16_t c = 0xFFFF;
    for (size_t i = 1; i < 10u + len; i++) c = x25(c, f[i]);
    c = x25(c, crc_extra);
    f[10 + len] = (uint8_t)c;
    f[11 + len] = (uint8_t)(c >> 8);
    return 12u + len;
}

static void put_f32(uint8_t *p, float v) { memcpy(p, &v, 4); } /* little-endian host */

/* ---- the bench: SITL's plant and loop body, the decoders attached ---- */
typedef struct {
    sitl_t *s;
    airframe_t af, af_mav;
    rc_rx_t rx;
    crsf_tlm_t tlm;
    mav_vehicle_t *mv;
    uint16_t us[16];
    int sending;
    double next_frame_s, next_hb_s, next_tlm_s;
    uint8_t seq;
    /* what came back */
    int n_acks;
    uint16_t ack_cmd[32];
    uint8_t ack_res[32];
    long mav_bad_crc, mav_frames;
    int n_rc_ev;
    tlm_event_t rc_ev[64];
    long tlm_frames, tlm_bad;
    double tlm_vbat;
    char tlm_fm[17];
    int saw_pitch_roll_yaw;
} rig_t;

static int rig_init(rig_t *b, int with_rc, int with_mav)
{
    memset(b, 0, sizeof *b);
    b->af = test_load_airframe("firmware/airframes/quad_x.af");
    sitl_cfg_t cfg;
    sitl_cfg_default(&cfg);
    b->s = malloc(sizeof *b->s);
    if (!b->s || sitl_init(b->s, &b->af, &cfg)) return -1;
    loop_t *lp = &b->s->loop;
    if (with_rc) {
        rc_rx_init(&b->rx, RC_PROTO_CRSF, NULL, (float)cfg.dt_s);
        crsf_tlm_init(&b->tlm, 0.0f);
        loop_attach_rc(lp, &b->rx, &b->tlm);
    }
    if (with_mav) {
        b->mv = malloc(sizeof *b->mv);
        if (!b->mv) return -1;
        mav_vehicle_init(b->mv, NULL);
        b->af_mav = b->af;
        loop_attach_mav(lp, b->mv, &b->af_mav, &b->s->out);
    }
    for (int i = 0; i < 16; i++) b->us[i] = 1500;
    b->us[2] = 1000; /* throttle low */
    b->us[4] = 1000; /* AUX1 (arm) off */
    b->us[5] = 1500; /* AUX2 mid: attitude mode */
    b->sending = 1;
    b->next_frame_s = 0.0007;
    b->next_tlm_s = 0.02;
    b->next_hb_s = 1e9; /* no ground station until one says so */
    return 0;
}

static void rig_free(rig_t *b)
{
    free(b->mv);
    free(b->s);
}

static uint32_t now_us(const rig_t *b) { return (uint32_t)llround(b->s->t_s * 1e6); }

static void mav_send(rig_t *b, uint32_t msgid, uint8_t extra, const uint8_t *pl, uint8_t len)
{
    uint8_t f[300];
    size_t n = mav2_frame(b->seq++, msgid, extra, pl, len, f);
    loop_rx_mav(&b->s->loop, f, n, now_us(b));
}

static void heartbeat(rig_t *b)
{
    uint8_t p[9] = {0, 0, 0, 0, 6 /* MAV_TYPE_GCS */, 8 /* AUTOPILOT_INVALID */, 0, 0, 3};
    mav_send(b, 0, 50, p, 9);
}

/* COMMAND_LONG: param1..7 (f32), command (u16), target system, component, confirmation */
static void command_long7(rig_t *b, uint16_t cmd, const float prm[7])
{
    uint8_t p[33];
    memset(p, 0, sizeof p);
    for (int i = 0; i < 7; i++) put_f32(p + 4 * i, prm[i]);
    p[28] = (uint8_t)cmd;
    p[29] = (uint8_t)(cmd >> 8);
    p[30] = 1; /* target system: the vehicle's MAV_SYS_ID default */
    p[31] = 1;
    mav_send(b, 76, 152, p, 33);
}

static void command_long(rig_t *b, uint16_t cmd, float p1)
{
    const float prm[7] = {p1, 0, 0, 0, 0, 0, 0};
    command_long7(b, cmd, prm);
}

/* the vehicle's output: every v2 frame, COMMAND_ACKs kept */
static void mav_take(rig_t *b)
{
    uint8_t buf[MAV_OUT_CAP];
    size_t n = loop_tx_mav(&b->s->loop, buf, sizeof buf);
    size_t i = 0;
    while (i + 12 <= n) {
        if (buf[i] != 0xFD) { i++; continue; }
        uint8_t len = buf[i + 1];
        size_t fl = 12u + len + ((buf[i + 2] & 1u) ? 13u : 0u);
        if (i + fl > n) break;
        uint32_t id = buf[i + 7] | ((uint32_t)buf[i + 8] << 8) | ((uint32_t)buf[i + 9] << 16);
        if (id == 77) {
            uint16_t c = 0xFFFF;
            for (size_t k = 1; k < 10u + len; k++) c = x25(c, buf[i + k]);
            c = x25(c, 143);
            if ((uint8_t)c != buf[i + 10 + len] || (uint8_t)(c >> 8) != buf[i + 11 + len]) {
                b->mav_bad_crc++;
            } else if (b->n_acks < 32) {
                uint8_t pl[10] = {0}; /* zero-filled past the (truncated) length */
                memcpy(pl, buf + i + 10, len < 10 ? len : 10);
                b->ack_cmd[b->n_acks] = (uint16_t)(pl[0] | (pl[1] << 8));
                b->ack_res[b->n_acks++] = pl[2];
            }
        }
        b->mav_frames++;
        i += fl;
    }
}

/* the radio's side of a CRSF telemetry frame */
static void tlm_take(rig_t *b, const uint8_t *f, size_t n)
{
    if (n < 4 || f[0] != 0xC8 || f[1] + 2u != n || crc8_d5(f + 2, n - 3) != f[n - 1]) {
        b->tlm_bad++;
        return;
    }
    b->tlm_frames++;
    const uint8_t *p = f + 3;
    if (f[2] == 0x08) b->tlm_vbat = ((p[0] << 8) | p[1]) / 10.0;
    if (f[2] == 0x1E && n == 10) b->saw_pitch_roll_yaw = 1;
    if (f[2] == 0x21 && n - 4 <= 16) memcpy(b->tlm_fm, p, n - 4);
}

static int is_armed(const rig_t *b) { return fs_is_armed((fs_state_t)b->s->out.tlm.state); }

static void rig_step(rig_t *b)
{
    sitl_t *s = b->s;
    loop_t *lp = &s->loop;
    double t = s->t_s;
    /* frames whose last byte arrived by now */
    while (b->next_frame_s + 40 * 24e-6 <= t) {
        double t0 = b->next_frame_s;
        b->next_frame_s += 0.004; /* 250 Hz */
        if (!b->sending) continue;
        uint8_t f[26], g[14];
        size_t n = crsf_channels(b->us, f);
        loop_rx_rc(lp, f, n, (uint32_t)llround(t0 * 1e6), 24u);
        n = crsf_link_stats(100, g);
        loop_rx_rc(lp, g, n, (uint32_t)llround((t0 + 26 * 24e-6) * 1e6), 24u);
    }
    if (t >= b->next_tlm_s) { /* the receiver's telemetry slot */
        b->next_tlm_s += 0.02;
        uint8_t f[64];
        size_t n = loop_tx_rc_tlm(lp, f, sizeof f);
        if (n) tlm_take(b, f, n);
    }
    if (t >= b->next_hb_s) {
        b->next_hb_s += 0.5;
        heartbeat(b);
    }
    sitl_step(s);
    for (int e = 0; e < s->out.tlm.n_events; e++)
        if (s->out.tlm.events[e].kind == TLM_EV_RC && b->n_rc_ev < 64) b->rc_ev[b->n_rc_ev++] = s->out.tlm.events[e];
    if (b->mv) mav_take(b);
}

static void run_to(rig_t *b, double t)
{
    while (b->s->t_s < t - 1e-9) rig_step(b);
}

static int rc_event_to(const rig_t *b, int stage)
{
    for (int i = 0; i < b->n_rc_ev; i++)
        if (b->rc_ev[i].to == stage && b->rc_ev[i].from != stage) return 1;
    return 0;
}

static int ack_of(const rig_t *b, uint16_t cmd, int from)
{
    for (int i = b->n_acks - 1; i >= from; i--)
        if (b->ack_cmd[i] == cmd) return b->ack_res[i];
    return -1;
}

/* the pilot: climb to about 1 m by the throttle (PD on the true height) */
static void pilot_to(rig_t *b, double t_end)
{
    while (b->s->t_s < t_end - 1e-9) {
        const model_state_d *x = &b->s->plant.x;
        double vw[3];
        quat_rotate_d(x->q_bw, x->v_b_m_s, vw);
        double th = 0.5 + 0.15 * (1.0 - x->p_w_m[2]) - 0.12 * vw[2];
        th = th < 0.1 ? 0.1 : (th > 0.9 ? 0.9 : th);
        b->us[2] = (uint16_t)lround(1000.0 + 1000.0 * th);
        rig_step(b);
    }
}

TEST(rc_bytes_arm_and_fly_the_vehicle_through_the_loop)
{
    static rig_t b;
    CHECK(rig_init(&b, 1, 0) == 0);
    if (!b.s) return;
    run_to(&b, 1.2);
    CHECK(!is_armed(&b));
    CHECK(b.s->loop.cnt.cmd_src == CMD_SRC_RC, "the radio's frames are the command (src %d; frames %u crc %u malformed %u)",
          b.s->loop.cnt.cmd_src, rc_rx_counters(&b.rx)->frames, rc_rx_counters(&b.rx)->crc_errors,
          rc_rx_counters(&b.rx)->malformed);
    CHECK(strchr(b.tlm_fm, '*') != NULL, "disarmed: FM '%s' has the '*'", b.tlm_fm);
    b.us[4] = 2000; /* arm switch on */
    run_to(&b, 1.4);
    CHECK(is_armed(&b), "armed by the switch");
    CHECK(b.s->loop.sel.owner == CMD_SRC_RC);
    CHECK(b.s->loop.in.cmd.mode == FC_MODE_ATTITUDE && b.s->loop.in.cmd.arm == 1);
    pilot_to(&b, 4.0);
    CHECK(is_armed(&b) && b.s->plant.x.p_w_m[2] > 0.5, "flown up by the sticks: z %.3f", b.s->plant.x.p_w_m[2]);
    /* telemetry came back: battery as the sensor read it, attitude, mode without '*' */
    CHECK(b.tlm_frames > 100 && b.tlm_bad == 0, "frames %ld bad %ld", b.tlm_frames, b.tlm_bad);
    CHECK(fabs(b.tlm_vbat - (double)b.s->in.vbat_v) < 0.2, "RxBt %.1f V vs %.2f", b.tlm_vbat,
          (double)b.s->in.vbat_v);
    CHECK(b.saw_pitch_roll_yaw);
    CHECK(strcmp(b.tlm_fm, "ANGL") == 0, "FM '%s'", b.tlm_fm);
    CHECK(b.s->loop.cnt.rc_bytes > 0 && b.rx.seen);
    rig_free(&b);
}

TEST(radio_loss_while_flying_is_the_radio_failsafe_not_the_links_disarm)
{
    static rig_t b;
    CHECK(rig_init(&b, 1, 0) == 0);
    if (!b.s) return;
    run_to(&b, 1.2);
    b.us[4] = 2000;
    run_to(&b, 1.4);
    pilot_to(&b, 3.5);
    CHECK(is_armed(&b));
    b.sending = 0; /* the radio goes away; the link's neutral command (arm 0) stays fresh */
    run_to(&b, 4.5);
    CHECK(is_armed(&b), "still armed 1 s after the loss");
    CHECK(b.s->loop.sel.owner == CMD_SRC_RC && b.s->loop.in.cmd.arm == 1);
    CHECK(rc_event_to(&b, RC_FS_HOLD) && rc_event_to(&b, RC_FS_HOVER), "the receiver's stages, as events in the "
                                                                      "flight stack's telemetry");
    CHECK(b.s->plant.x.p_w_m[2] > 0.4, "hovering: z %.3f", b.s->plant.x.p_w_m[2]);
    rig_free(&b);
}

TEST(a_ground_station_arms_by_command_long)
{
    static rig_t b;
    CHECK(rig_init(&b, 0, 1) == 0);
    if (!b.s) return;
    b.next_hb_s = 0.1;
    run_to(&b, 1.2);
    CHECK(!is_armed(&b) && b.mv->gcs_seen);
    command_long(&b, 400, 1.0f); /* MAV_CMD_COMPONENT_ARM_DISARM, arm */
    run_to(&b, 1.5);
    CHECK(is_armed(&b), "armed by the ground station");
    CHECK(b.s->loop.cnt.cmd_src == CMD_SRC_GCS && b.s->loop.sel.owner == CMD_SRC_GCS);
    CHECK(ack_of(&b, 400, 0) == 0, "COMMAND_ACK accepted (%d)", ack_of(&b, 400, 0));
    CHECK(b.mav_bad_crc == 0 && b.mav_frames > 10);
    command_long(&b, 400, 0.0f); /* disarm: the owner may */
    run_to(&b, 1.7);
    CHECK(!is_armed(&b), "disarmed by its owner");
    /* requests the runner acts on */
    CHECK(loop_take_requests(&b.s->loop) == 0);
    command_long(&b, 246, 1.0f); /* PREFLIGHT_REBOOT_SHUTDOWN: reboot */
    command_long(&b, 245, 1.0f); /* PREFLIGHT_STORAGE: store */
    CHECK(loop_take_requests(&b.s->loop) == (LOOP_REQ_REBOOT | LOOP_REQ_SAVE));
    CHECK(loop_take_requests(&b.s->loop) == 0, "taken once");
    rig_free(&b);
}

TEST(the_ground_station_cannot_disarm_what_the_radio_flies)
{
    static rig_t b;
    CHECK(rig_init(&b, 1, 1) == 0);
    if (!b.s) return;
    b.next_hb_s = 0.1;
    run_to(&b, 1.2);
    b.us[4] = 2000;
    run_to(&b, 1.4);
    pilot_to(&b, 3.0);
    CHECK(is_armed(&b) && b.s->loop.sel.owner == CMD_SRC_RC);
    /* its ARM: a bid to take over a fresh radio, refused by the rule (the
     * vehicle is armed, so the vehicle side accepts it at once) */
    command_long(&b, 400, 1.0f);
    pilot_to(&b, 3.2);
    CHECK(b.s->loop.sel.owner == CMD_SRC_RC && b.s->loop.cnt.cmd_src == CMD_SRC_RC);
    int from = b.n_acks;
    command_long(&b, 400, 0.0f); /* its disarm */
    pilot_to(&b, 4.8);
    CHECK(is_armed(&b), "the radio's vehicle stays armed");
    CHECK(ack_of(&b, 400, from) > 0, "and the disarm is answered as failed (%d)", ack_of(&b, 400, from));
    /* the radio goes: the receiver's failsafe flies; now the ground station's ARM takes over */
    b.sending = 0;
    run_to(&b, 5.3);
    CHECK(b.rx.fs.stage != RC_FS_OK && is_armed(&b) && b.s->loop.sel.owner == CMD_SRC_RC);
    command_long(&b, 400, 1.0f);
    run_to(&b, 5.6);
    CHECK(b.s->loop.sel.owner == CMD_SRC_GCS && b.s->loop.cnt.cmd_src == CMD_SRC_GCS, "owner %d",
          b.s->loop.sel.owner);
    CHECK(is_armed(&b) && b.s->plant.x.p_w_m[2] > 0.3, "held in the air by the ground station: z %.3f",
          b.s->plant.x.p_w_m[2]);
    rig_free(&b);
}

TEST(a_motor_test_from_the_ground_station_reaches_the_flight_stack)
{
    static rig_t b;
    CHECK(rig_init(&b, 0, 1) == 0);
    if (!b.s) return;
    b.next_hb_s = 0.1;
    run_to(&b, 1.2);
    /* DO_MOTOR_TEST: motor 2, throttle in percent, 20 %, for 1 s, one motor */
    const float prm[7] = {2.0f, 0.0f, 20.0f, 1.0f, 1.0f, 0.0f, 0.0f};
    command_long7(&b, 209, prm);
    int bench_ev = 0;
    float duty_max[4] = {0};
    while (b.s->t_s < 1.8 - 1e-9) {
        rig_step(&b);
        for (int e = 0; e < b.s->out.tlm.n_events; e++) bench_ev |= b.s->out.tlm.events[e].kind == TLM_EV_BENCH;
        for (int i = 0; i < 4; i++)
            if (b.s->out.duty[i] > duty_max[i]) duty_max[i] = b.s->out.duty[i];
    }
    CHECK(ack_of(&b, 209, 0) == 0, "accepted (%d)", ack_of(&b, 209, 0));
    CHECK(bench_ev, "the bench mode started in the flight stack");
    CHECK(duty_max[1] > 0.15f && duty_max[1] < 0.25f, "motor 2 at 20 %%: %.3f", (double)duty_max[1]);
    CHECK(duty_max[0] == 0.0f && duty_max[2] == 0.0f && duty_max[3] == 0.0f, "the others still");
    rig_free(&b);
}

TEST(nothing_attached_is_the_plain_loop)
{
    static rig_t b;
    CHECK(rig_init(&b, 0, 0) == 0);
    if (!b.s) return;
    uint8_t f[64];
    const uint8_t junk[3] = {0xC8, 0x18, 0x16};
    loop_rx_rc(&b.s->loop, junk, 3, 0, 24);
    loop_rx_mav(&b.s->loop, junk, 3, 0);
    CHECK(loop_tx_mav(&b.s->loop, f, sizeof f) == 0 && loop_tx_rc_tlm(&b.s->loop, f, sizeof f) == 0);
    CHECK(loop_take_requests(&b.s->loop) == 0);
    CHECK(b.s->loop.cnt.rc_bytes == 0 && b.s->loop.cnt.mav_bytes == 0);
    rig_free(&b);
}

int main(void)
{
    RUN(rc_bytes_arm_and_fly_the_vehicle_through_the_loop);
    RUN(radio_loss_while_flying_is_the_radio_failsafe_not_the_links_disarm);
    RUN(a_ground_station_arms_by_command_long);
    RUN(the_ground_station_cannot_disarm_what_the_radio_flies);
    RUN(a_motor_test_from_the_ground_station_reaches_the_flight_stack);
    RUN(nothing_attached_is_the_plain_loop);
    TEST_MAIN_END();
}
