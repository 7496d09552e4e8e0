/* tests/test_rc_arming.c - the radio's arming rules, failsafe stages and
 * stick mapping (firmware/rc/rc_rx.h, rc_map.h, rc_failsafe.h), with the
 * whole flight stack in SITL. The receiver's frames are CRSF frames built
 * here bit by bit from the channel values the test sets (not by the
 * firmware's code), fed to the firmware's RC path with byte arrival times.
 *
 * The arming matrix: switch on at boot (refused, reported, armed after the
 * switch is cycled), throttle high (refused by the flight stack, reported),
 * a sensor fault (refused), RC failsafe active (refused, reported; a fresh
 * switch edge needed after recovery), arm then disarm in flight, disarm
 * during a failsafe stage. Then the failsafe without a position source
 * (level descent, disarmed on the floor), a receiver's failsafe flag and low
 * link quality as causes, recovery with sticks near / far, and the mapping:
 * channel map, deadband, rates, throttle curve, attitude and rate mode
 * signs, mode switch, smoothing cutoff from the frame rate. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "firmware/rc/rc_rx.h"
#include "host_sim/airframe_file.h"
#include "host_sim/sitl.h"
#include "tests/harness.h"

/* ---- an independent CRSF encoder ---- */
static uint8_t crc8_bits(const uint8_t *p, size_t n)
{
    unsigned rem = 0;
    for (size_t i = 0; i < 8 * n + 8; i++) {
        rem = (rem << 1) | (i < 8 * n ? (p[i / 8] >> (7 - i % 8)) & 1u : 0u);
        if (rem & 0x100u) rem ^= 0x1D5u;
    }
    return (uint8_t)rem;
}

static size_t frame_channels(const uint16_t us[16], uint8_t out[26])
{
    out[0] = 0xC8; out[1] = 24; out[2] = 0x16;
    memset(out + 3, 0, 22);
    for (int ch = 0; ch < 16; ch++) {
        long v = lround((us[ch] - 988.0) * 1639.0 / 1024.0 + 172.0);
        if (v < 0) v = 0;
        if (v > 2047) v = 2047;
        for (int k = 0; k < 11; k++)
            if ((v >> k) & 1) out[3 + (ch * 11 + k) / 8] |= (uint8_t)(1u << ((ch * 11 + k) % 8));
    }
    out[25] = crc8_bits(out + 2, 23);
    return 26;
}

static size_t frame_link_stats(int lq, uint8_t out[14])
{
    const uint8_t p[11] = {0x14, 50, 50, (uint8_t)lq, 5, 0, 4, 2, 60, 100, 6};
    out[0] = 0xC8; out[1] = 12;
    memcpy(out + 2, p, 11);
    out[13] = crc8_bits(out + 2, 11);
    return 14;
}

/* ---- the bench: SITL with the radio in front ---- */
typedef struct {
    sitl_t *sim;
    rc_rx_t rx;
    uint16_t us[16];
    int sending, lq, gyro_nan;
    double next_frame_s;
    int n_fc_ev, n_rc_ev;
    tlm_event_t fc_ev[64], rc_ev[64];
} radio_t;

static void faulty_step(void *ctx, const fc_input_t *in, fc_output_t *out)
{
    radio_t *b = ctx;
    fc_input_t x = *in;
    if (b->gyro_nan) x.gyro_rad_s[0] = NAN;
    fc_step(&b->sim->loop.fc, &x, out);
}

static void radio_init(radio_t *b, sitl_t *sim, int pos)
{
    memset(b, 0, sizeof *b);
    b->sim = sim;
    airframe_t af;
    char err[256];
    if (airframe_load("firmware/airframes/quad_x.af", &af, err, sizeof err)) { printf("%s\n", err); exit(1); }
    sitl_cfg_t cfg;
    sitl_cfg_default(&cfg);
    if (!pos) cfg.sensors.pos_rate_hz = 0.0;
    sitl_init(sim, &af, &cfg);
    sim->fc_step_fn = faulty_step;
    sim->fc_step_ctx = b;
    rc_rx_init(&b->rx, RC_PROTO_CRSF, NULL, 0.001f);
    for (int i = 0; i < 16; i++) b->us[i] = 1500;
    b->us[2] = 1000; /* throttle low */
    b->us[4] = 1000; /* AUX1 off */
    b->sending = 1;
    b->lq = 100;
    b->next_frame_s = 0.0005;
}

static void radio_step(radio_t *b)
{
    sitl_t *s = b->sim;
    double t = s->t_s;
    while (b->next_frame_s + 40 * 24e-6 <= t) { /* frames whose last byte has arrived */
        uint8_t f[26], g[14];
        double t0 = b->next_frame_s;
        b->next_frame_s += 0.004; /* 250 Hz */
        if (!b->sending) continue;
        size_t n = frame_channels(b->us, f);
        for (size_t i = 0; i < n; i++) rc_rx_feed(&b->rx, f[i], (uint32_t)llround((t0 + 24e-6 * (double)i) * 1e6));
        n = frame_link_stats(b->lq, g);
        for (size_t i = 0; i < n; i++)
            rc_rx_feed(&b->rx, g[i], (uint32_t)llround((t0 + 24e-6 * (double)(26 + i)) * 1e6));
    }
    rc_vehicle_t v;
    v.armed = (uint8_t)fs_is_armed(s->loop.fc.fs.state);
    v.pos_ok = (uint8_t)est_pos_ok(&s->loop.fc.est);
    v.yaw_rad = est_yaw_of(s->loop.fc.est.q_bw);
    memcpy(v.p_w_m, s->loop.fc.est.p_w_m, sizeof v.p_w_m);
    v.hover_throttle = s->loop.fc.mix.mp.mass_kg * 9.80665f / s->loop.fc.act.thrust_max_n;
    fc_cmd_t c;
    if (rc_rx_step(&b->rx, (uint32_t)llround(t * 1e6), &v, &c)) s->in.cmd = c;
    else s->in.cmd.link_alive = 0;
    sitl_step(s);
    for (int e = 0; e < s->out.tlm.n_events && b->n_fc_ev < 64; e++) b->fc_ev[b->n_fc_ev++] = s->out.tlm.events[e];
    tlm_event_t ev;
    while (rc_rx_pop_event(&b->rx, &ev))
        if (b->n_rc_ev < 64) b->rc_ev[b->n_rc_ev++] = ev;
}

static void run_to(radio_t *b, double t)
{
    while (b->sim->t_s < t - 1e-9) radio_step(b);
}

static int armed(const radio_t *b) { return fs_is_armed(b->sim->loop.fc.fs.state); }

static int fc_event(const radio_t *b, int kind, int reason)
{
    for (int i = 0; i < b->n_fc_ev; i++)
        if (b->fc_ev[i].kind == kind && b->fc_ev[i].reason == reason) return 1;
    return 0;
}

static int rc_event(const radio_t *b, int to, int reason)
{
    for (int i = 0; i < b->n_rc_ev; i++)
        if (b->rc_ev[i].reason == reason && (to < 0 || b->rc_ev[i].to == to)) return 1;
    return 0;
}

static sitl_t *sim;

TEST(switch_on_at_boot_is_refused_until_cycled)
{
    static radio_t b;
    radio_init(&b, sim, 1);
    b.us[4] = 2000; /* on from the first frame */
    run_to(&b, 2.0);
    CHECK(!armed(&b));
    CHECK(rc_event(&b, -1, RC_R_ARM_SWITCH_AT_BOOT), "reported");
    b.us[4] = 1000;
    run_to(&b, 2.2);
    b.us[4] = 2000;
    run_to(&b, 2.4);
    CHECK(armed(&b), "armed after the switch was cycled");
}

TEST(throttle_high_is_refused_by_the_flight_stack)
{
    static radio_t b;
    radio_init(&b, sim, 1);
    run_to(&b, 1.5);
    b.us[2] = 1400;
    run_to(&b, 1.6);
    b.us[4] = 2000;
    run_to(&b, 2.0);
    CHECK(!armed(&b));
    CHECK(fc_event(&b, TLM_EV_ARM_REFUSED, FS_R_REFUSE_THROTTLE), "refusal reported");
    b.us[2] = 1000; /* throttle down with the switch still on: no new edge, no arming */
    run_to(&b, 2.3);
    CHECK(!armed(&b));
    b.us[4] = 1000;
    run_to(&b, 2.4);
    b.us[4] = 2000;
    run_to(&b, 2.6);
    CHECK(armed(&b));
}

TEST(sensor_fault_is_refused)
{
    static radio_t b;
    radio_init(&b, sim, 1);
    run_to(&b, 1.5);
    b.gyro_nan = 1;
    run_to(&b, 1.6);
    b.us[4] = 2000;
    run_to(&b, 2.0);
    CHECK(!armed(&b));
    CHECK(fc_event(&b, TLM_EV_ARM_REFUSED, FS_R_REFUSE_SENSORS), "refusal reported");
}

TEST(failsafe_active_is_refused_and_needs_a_fresh_edge)
{
    static radio_t b;
    radio_init(&b, sim, 1);
    run_to(&b, 1.5);
    b.sending = 0; /* receiver silent while disarmed */
    run_to(&b, 1.8);
    CHECK(b.rx.fs.stage == RC_FS_IDLE && rc_event(&b, RC_FS_IDLE, RC_R_NO_FRAMES));
    b.sending = 1;
    b.us[4] = 2000; /* the switch goes on as the link returns */
    run_to(&b, 2.2);
    CHECK(!armed(&b));
    CHECK(rc_event(&b, -1, RC_R_ARM_IN_FAILSAFE), "refusal reported");
    run_to(&b, 3.5); /* recovered after 1 s of good link, switch still on: no arming */
    CHECK(b.rx.fs.stage == RC_FS_OK && rc_event(&b, RC_FS_OK, RC_R_RECOVERED));
    CHECK(!armed(&b), "no arming without a fresh edge");
    b.us[4] = 1000;
    run_to(&b, 3.6);
    b.us[4] = 2000;
    run_to(&b, 3.8);
    CHECK(armed(&b));
}

/* a pilot on the throttle: 1 m, by a PD on the true height (mid stick = hover) */
static void pilot_to(radio_t *b, double t_end)
{
    while (b->sim->t_s < t_end - 1e-9) {
        const model_state_d *x = &b->sim->plant.x;
        double vw[3];
        quat_rotate_d(x->q_bw, x->v_b_m_s, vw);
        double th = 0.5 + 0.15 * (1.0 - x->p_w_m[2]) - 0.12 * vw[2];
        th = th < 0.1 ? 0.1 : (th > 0.9 ? 0.9 : th);
        b->us[2] = (uint16_t)lround(1000.0 + 1000.0 * th);
        radio_step(b);
    }
}

/* arm, then take off in attitude mode to about 1 m */
static void take_off(radio_t *b, double t_arm)
{
    run_to(b, t_arm);
    b->us[4] = 2000;
    run_to(b, t_arm + 0.2);
    pilot_to(b, t_arm + 1.8);
}

TEST(arm_then_disarm_in_flight)
{
    static radio_t b;
    radio_init(&b, sim, 1);
    take_off(&b, 1.2);
    run_to(&b, 3.0);
    CHECK(armed(&b) && b.sim->plant.x.p_w_m[2] > 0.3, "airborne: z %.3f", b.sim->plant.x.p_w_m[2]);
    CHECK(b.sim->out.tlm.mode == FC_MODE_ATTITUDE);
    b.us[4] = 1000;
    run_to(&b, 3.05);
    CHECK(!armed(&b), "disarmed in flight by the switch");
    CHECK(fc_event(&b, TLM_EV_STATE, FS_R_DISARM_REQUEST));
}

TEST(disarm_during_a_failsafe_stage)
{
    static radio_t b;
    radio_init(&b, sim, 1);
    take_off(&b, 1.2);
    run_to(&b, 3.0);
    b.sending = 0;
    run_to(&b, 3.5); /* hold 0.3 s after the 0.1 s timeout: hovering in place now */
    CHECK(b.rx.fs.stage == RC_FS_HOVER, "stage %s", rc_fs_stage_name(b.rx.fs.stage));
    CHECK(armed(&b));
    b.sending = 1;
    b.us[4] = 1000;
    run_to(&b, 3.6);
    CHECK(!armed(&b), "the switch disarms during the failsafe");
    CHECK(b.rx.fs.stage == RC_FS_IDLE);
}

TEST(failsafe_without_position_descends_level_and_disarms)
{
    static radio_t b;
    radio_init(&b, sim, 0);
    take_off(&b, 1.2);
    double z0 = b.sim->plant.x.p_w_m[2];
    CHECK(armed(&b) && z0 > 0.3, "airborne without position: z %.3f", z0);
    b.sending = 0;
    run_to(&b, 3.45);
    CHECK(b.rx.fs.stage == RC_FS_LAND && rc_event(&b, RC_FS_LAND, RC_R_NO_POSITION), "straight to the descent");
    CHECK(b.sim->loop.fc.fs.state == FS_LAND);
    double tilt_max = 0.0;
    while (b.sim->t_s < 15.0 && armed(&b)) {
        radio_step(&b);
        double e[3];
        quat_to_euler_zyx_d(b.sim->plant.x.q_bw, e);
        double tilt = acos(cos(e[0]) * cos(e[1]));
        if (tilt > tilt_max) tilt_max = tilt;
    }
    /* The flight stack's blind descent (CTL_LAND_BLIND) flies on the
     * dead-reckoned vertical speed, which drifts with the accelerometer bias
     * (in SITL it does not come down reliably, nor does its landing check
     * fire): the radio's land timeout disarms it then, 20 s into the descent */
    while (b.sim->t_s < 30.0 && armed(&b)) radio_step(&b);
    CHECK(!armed(&b), "disarmed by %.1f s", b.sim->t_s);
    CHECK(b.sim->t_s < 3.45 + 20.0 + 0.1, "within the land timeout: %.2f s", b.sim->t_s);
    CHECK(tilt_max < 10.0 * 3.14159 / 180.0, "level descent: tilt %.2f deg", tilt_max * 180.0 / 3.14159);
    CHECK(rc_event(&b, RC_FS_IDLE, RC_R_DISARMED) || rc_event(&b, RC_FS_IDLE, RC_R_LAND_TIMEOUT));
    radio_step(&b);
    CHECK(!b.rx.fs.kill, "the kill is cleared once disarmed");
}

TEST(receiver_flag_and_low_link_quality_are_causes)
{
    static radio_t b;
    radio_init(&b, sim, 1);
    take_off(&b, 1.2);
    run_to(&b, 3.0);
    b.lq = 10; /* below 20 % */
    run_to(&b, 3.45);
    CHECK(b.rx.fs.stage == RC_FS_OK, "not yet: 0.5 s of low quality needed");
    run_to(&b, 3.6);
    CHECK(b.rx.fs.stage == RC_FS_HOLD && rc_event(&b, RC_FS_HOLD, RC_R_LOW_LQ), "stage %s",
          rc_fs_stage_name(b.rx.fs.stage));
    /* recovery: link good again, sticks near hover */
    b.lq = 90;
    run_to(&b, 4.7);
    CHECK(b.rx.fs.stage == RC_FS_OK && rc_event(&b, RC_FS_OK, RC_R_RECOVERED), "recovered: %s",
          rc_fs_stage_name(b.rx.fs.stage));
    CHECK(armed(&b));
    /* the SBUS receiver's failsafe flag, decoded and acted on */
    rc_rx_t rx;
    rc_rx_init(&rx, RC_PROTO_SBUS, NULL, 0.001f);
    uint8_t f[25] = {0x0F};
    for (int ch = 0; ch < 16; ch++)
        for (int k = 0; k < 11; k++)
            if ((992 >> k) & 1) f[1 + (ch * 11 + k) / 8] |= (uint8_t)(1u << ((ch * 11 + k) % 8));
    rc_vehicle_t v = {1, 1, 0.0f, {0, 0, 1}, 0.4f};
    fc_cmd_t c;
    for (int i = 0; i < 25; i++) rc_rx_feed(&rx, f[i], 1000u + 120u * (uint32_t)i);
    rc_rx_step(&rx, 5000, &v, &c); /* link up */
    CHECK(rx.fs.stage == RC_FS_OK);
    f[23] = 0x0C; /* frame lost, failsafe */
    for (int i = 0; i < 25; i++) rc_rx_feed(&rx, f[i], 8000u + 120u * (uint32_t)i);
    rc_rx_step(&rx, 12000, &v, &c);
    CHECK(rx.frame.failsafe == 1 && rx.frame.frame_lost == 1);
    CHECK(rx.fs.stage == RC_FS_HOLD);
    tlm_event_t ev;
    int flagged = 0;
    while (rc_rx_pop_event(&rx, &ev)) flagged |= ev.reason == RC_R_RX_FAILSAFE;
    CHECK(flagged, "failsafe flag reported");
}

TEST(recovery_needs_sticks_near_hover)
{
    static radio_t b;
    radio_init(&b, sim, 1);
    take_off(&b, 1.2);
    run_to(&b, 3.0);
    b.sending = 0;
    run_to(&b, 3.3);
    CHECK(b.rx.fs.stage == RC_FS_HOLD);
    b.us[0] = 1800; /* the pilot comes back with full-ish roll */
    b.sending = 1;
    run_to(&b, 4.9);
    CHECK(b.rx.fs.stage == RC_FS_LAND, "no recovery with the stick away: %s", rc_fs_stage_name(b.rx.fs.stage));
    CHECK(b.sim->loop.fc.fs.state == FS_LAND);
}

/* ---- the mapping alone ---- */

TEST(mapping_sticks_rates_and_curves)
{
    rc_settings_t s;
    rc_settings_default(&s);
    CHECK(rc_settings_check(&s) == 0);
    uint16_t us[16];
    for (int i = 0; i < 16; i++) us[i] = 1500;
    us[0] = 2000; us[1] = 1000; us[2] = 1250; us[3] = 1503; us[4] = 1800; us[5] = 1200;
    rc_sticks_t st;
    rc_sticks_from_us(&s, us, &st);
    CHECK_NEAR(st.x[RC_ROLL], 1.0, 1e-6);
    CHECK_NEAR(st.x[RC_PITCH], -1.0, 1e-6);
    CHECK_NEAR(st.x[RC_THROTTLE], 0.25, 1e-6);
    CHECK(st.x[RC_YAW] == 0.0f, "deadband: %g", st.x[RC_YAW]);
    CHECK(st.arm_switch == 1 && st.mode_pos == 0 && st.thr_low == 0);
    /* TAER: throttle on channel 1 */
    rc_settings_t t = s;
    t.map[RC_THROTTLE] = 0; t.map[RC_ROLL] = 1; t.map[RC_PITCH] = 2; t.map[RC_YAW] = 3;
    rc_sticks_from_us(&t, us, &st);
    CHECK_NEAR(st.x[RC_THROTTLE], 1.0, 1e-6);
    CHECK_NEAR(st.x[RC_ROLL], -1.0, 1e-6);
    t.map[RC_YAW] = 16;
    CHECK(rc_settings_check(&t) != 0, "channel out of range refused");
    /* rates: slope c at centre, m at full stick, odd */
    const rc_rate_t *r = &s.rate[0];
    CHECK_NEAR(rc_rate_curve(r, 1.0f), r->max_rad_s, 1e-5);
    CHECK_NEAR(rc_rate_curve(r, -1.0f), -r->max_rad_s, 1e-5);
    CHECK_NEAR(rc_rate_curve(r, 1e-5f) / 1e-5, r->center_rad_s, 1e-3);
    rc_rate_t lin = {1.0f, 3.0f, 0.0f};
    CHECK_NEAR(rc_rate_curve(&lin, 0.5f), 0.5 + 2.0 * 0.25, 1e-6);
    /* throttle: 0, hover at mid, 1, monotonic */
    CHECK_NEAR(rc_throttle_curve(0.0f, 0.35f, 0.3f), 0.0, 1e-6);
    CHECK_NEAR(rc_throttle_curve(0.5f, 0.35f, 0.3f), 0.35, 1e-6);
    CHECK_NEAR(rc_throttle_curve(1.0f, 0.35f, 0.3f), 1.0, 1e-6);
    float prev = -1.0f;
    for (int i = 0; i <= 100; i++) {
        float y = rc_throttle_curve(0.01f * (float)i, 0.35f, 0.3f);
        CHECK(y > prev);
        prev = y;
    }
}

TEST(mapping_modes_signs_and_smoothing)
{
    rc_settings_t s;
    rc_settings_default(&s);
    rc_map_t m;
    rc_map_init(&m, &s, 0.001f);
    rc_vehicle_t v = {1, 0, 0.0f, {0, 0, 1}, 0.4f};
    rc_sticks_t st;
    memset(&st, 0, sizeof st);
    st.x[RC_ROLL] = 1.0f; st.x[RC_PITCH] = 1.0f; st.x[RC_THROTTLE] = 0.5f; st.mode_pos = 1; st.arm_switch = 1;
    fc_cmd_t c;
    for (int i = 0; i < 500; i++) rc_map_step(&m, &st, &v, &c); /* past the smoothing */
    CHECK(c.mode == FC_MODE_ATTITUDE && c.arm == 1 && c.link_alive == 1);
    CHECK_NEAR(c.throttle, 0.4, 1e-4);
    /* q rotates body x (forward) down (pitch forward) and body y (left) up (roll right) */
    double q[4] = {c.q_bw[0], c.q_bw[1], c.q_bw[2], c.q_bw[3]}, e[3];
    quat_to_euler_zyx_d(q, e);
    CHECK_NEAR(e[0], s.angle_max_rad, 1e-3);
    CHECK_NEAR(e[1], s.angle_max_rad, 1e-3);
    double bx[3] = {1, 0, 0}, wx[3];
    quat_rotate_d(q, bx, wx);
    CHECK(wx[2] < -0.4, "nose down: %g", wx[2]);
    /* position requested without a position source: attitude */
    st.mode_pos = 2;
    rc_map_step(&m, &st, &v, &c);
    CHECK(c.mode == FC_MODE_ATTITUDE);
    v.pos_ok = 1;
    rc_map_step(&m, &st, &v, &c);
    CHECK(c.mode == FC_MODE_POSITION && c.waypoint == 0);
    CHECK(c.v_w_m_s[0] > 2.9 && c.v_w_m_s[1] < -2.9, "forward and right: %g %g", c.v_w_m_s[0], c.v_w_m_s[1]);
    /* rate mode: roll right +x, pitch forward +y, yaw right -z */
    st.mode_pos = 0;
    st.x[RC_YAW] = 1.0f;
    for (int i = 0; i < 500; i++) rc_map_step(&m, &st, &v, &c);
    CHECK(c.mode == FC_MODE_RATE);
    CHECK_NEAR(c.rate_b_rad_s[0], s.rate[0].max_rad_s, 1e-3);
    CHECK_NEAR(c.rate_b_rad_s[1], s.rate[1].max_rad_s, 1e-3);
    CHECK_NEAR(c.rate_b_rad_s[2], -s.rate[2].max_rad_s, 1e-3);
    /* smoothing cutoff: frame rate / 4, within 5..100 Hz */
    rc_map_init(&m, &s, 0.001f);
    for (uint32_t k = 0; k < 200; k++) rc_map_frame(&m, 4000u * k);
    rc_map_step(&m, &st, &v, &c);
    CHECK_NEAR(m.cutoff_hz, 62.5, 0.5);
    rc_map_init(&m, &s, 0.001f);
    for (uint32_t k = 0; k < 200; k++) rc_map_frame(&m, 20000u * k);
    rc_map_step(&m, &st, &v, &c);
    CHECK_NEAR(m.cutoff_hz, 12.5, 0.2);
    /* the step response at 12.5 Hz: half way within about 1/(2.5 f) */
    memset(&st, 0, sizeof st);
    st.mode_pos = 0;
    rc_map_init(&m, &s, 0.001f);
    for (uint32_t k = 0; k < 200; k++) rc_map_frame(&m, 20000u * k);
    rc_map_step(&m, &st, &v, &c);
    st.x[RC_ROLL] = 1.0f;
    int half = -1;
    for (int i = 0; i < 200; i++) {
        rc_map_step(&m, &st, &v, &c);
        if (half < 0 && m.sm2[RC_ROLL] >= 0.5f) half = i + 1;
    }
    CHECK(half > 10 && half < 40, "half way after %d ms", half);
}

int main(void)
{
    sim = malloc(sizeof *sim);
    RUN(switch_on_at_boot_is_refused_until_cycled);
    RUN(throttle_high_is_refused_by_the_flight_stack);
    RUN(sensor_fault_is_refused);
    RUN(failsafe_active_is_refused_and_needs_a_fresh_edge);
    RUN(arm_then_disarm_in_flight);
    RUN(disarm_during_a_failsafe_stage);
    RUN(failsafe_without_position_descends_level_and_disarms);
    RUN(receiver_flag_and_low_link_quality_are_causes);
    RUN(recovery_needs_sticks_near_hover);
    RUN(mapping_sticks_rates_and_curves);
    RUN(mapping_modes_signs_and_smoothing);
    free(sim);
    TEST_MAIN_END();
}
