/* firmware/loop.c - the loop body (loop.h). */
#include "firmware/loop.h"

#include <string.h>
#include "mixer/dshot_reply.h"
#include "model/fmath.h"

void loop_cfg_default(loop_cfg_t *c)
{
    memset(c, 0, sizeof *c);
    c->rotation = LOOP_ROT_YAW_0;
    c->gyro_lpf_hz = 200.0f;
    c->accel_lpf_hz = 40.0f;
    c->notch_harmonics = 2;
    c->notch_q = 5.0f;
    c->notch_min_hz = 60.0f;
    c->cmd_timeout_us[CMD_SRC_LINK] = 500000u;
    c->cmd_timeout_us[CMD_SRC_RC] = 300000u;
    c->cmd_timeout_us[CMD_SRC_GCS] = 100000u;
}

int loop_init(loop_t *lp, const airframe_t *af, float dt_s, const loop_cfg_t *cfg)
{
    memset(lp, 0, sizeof *lp);
    if (cfg) lp->cfg = *cfg;
    else loop_cfg_default(&lp->cfg);
    if (lp->cfg.rotation >= LOOP_ROT_COUNT) lp->cfg.rotation = LOOP_ROT_YAW_0;
    if (lp->cfg.notch_harmonics > FILTER_HARMONICS_MAX) lp->cfg.notch_harmonics = FILTER_HARMONICS_MAX;
    if (!(lp->cfg.notch_q > 0.0f)) lp->cfg.notch_harmonics = 0;
    const float dt = dt_s > 0.0f ? dt_s : 0.001f;
    lp->fs_hz = 1.0f / dt;
    filter_lpf3_init(&lp->gyro_lpf, lp->cfg.gyro_lpf_hz, lp->fs_hz);
    filter_lpf3_init(&lp->accel_lpf, lp->cfg.accel_lpf_hz, lp->fs_hz);
    for (int i = 0; i < AR_MAX_ROTORS; i++)
        for (int h = 0; h < FILTER_HARMONICS_MAX; h++) filter_notch3_init(&lp->notch[i][h]);
    cmd_select_init(&lp->sel, lp->cfg.cmd_timeout_us);
    lp->cnt.cmd_src = -1;
    int rc = fc_init(&lp->fc, af, dt);
    /* notch coefficients: every rotor at least once a millisecond, the
     * fewest per period that does it (an octo at 8 kHz: one) */
    const int n = lp->fc.n;
    int per = (int)((float)n * 1000.0f * dt + 0.999f);
    lp->notch_per_period = (uint8_t)(per < 1 ? 1 : (per > n ? n : per));
    lp->rad_s_per_erpm = dshot_rad_s_of_erpm(1.0f, lp->fc.motor_poles);
    return rc;
}

void loop_put_cmd(loop_t *lp, cmd_src_t src, const fc_cmd_t *c, uint32_t now_us)
{
    cmd_source_put(&lp->sel, src, c, now_us);
}

void loop_attach_rc(loop_t *lp, rc_rx_t *rx, crsf_tlm_t *tlm)
{
    lp->rc = rx;
    lp->rc_tlm = rx ? tlm : NULL;
    memset(&lp->rc_veh, 0, sizeof lp->rc_veh);
    lp->rc_veh.hover_throttle = 0.5f;
}

void loop_attach_mav(loop_t *lp, mav_vehicle_t *mv, airframe_t *af, const fc_output_t *out)
{
    lp->mav = mv && af && out ? mv : NULL;
    lp->mav_af = lp->mav ? af : NULL;
    lp->mav_out = lp->mav ? out : NULL;
}

static mav_env_t mav_env(loop_t *lp, const fc_output_t *out)
{
    mav_env_t e = {&lp->fc, lp->mav_af, out, lp->in.ibat_a};
    return e;
}

void loop_rx_rc(loop_t *lp, const uint8_t *b, size_t n, uint32_t t_us_of_first, uint32_t us_per_byte)
{
    if (!lp->rc) return;
    for (size_t i = 0; i < n; i++) rc_rx_feed(lp->rc, b[i], t_us_of_first + (uint32_t)i * us_per_byte);
    lp->cnt.rc_bytes += (uint32_t)n;
}

void loop_rx_mav(loop_t *lp, const uint8_t *b, size_t n, uint32_t now_us)
{
    if (!lp->mav) return;
    mav_env_t env = mav_env(lp, lp->mav_out);
    mav_vehicle_rx(lp->mav, &env, b, n, now_us);
    lp->cnt.mav_bytes += (uint32_t)n;
}

size_t loop_tx_mav(loop_t *lp, uint8_t *dst, size_t cap)
{
    return lp->mav ? mav_vehicle_take(lp->mav, dst, cap) : 0;
}

unsigned loop_take_requests(loop_t *lp)
{
    mav_vehicle_t *mv = lp->mav;
    if (!mv) return 0;
    unsigned r = (mv->reboot_req ? LOOP_REQ_REBOOT : 0u) | (mv->save_req ? LOOP_REQ_SAVE : 0u);
    mv->reboot_req = mv->save_req = 0;
    return r;
}

size_t loop_tx_rc_tlm(loop_t *lp, uint8_t *dst, size_t cap)
{
    if (!lp->rc || !lp->rc_tlm) return 0;
    /* Z-Y-X Euler angles of the estimate (body FLU in world z-up) */
    const float *q = lp->tlm_q;
    const float w = q[0], x = q[1], y = q[2], z = q[3];
    crsf_tlm_in_t ti;
    ti.vbat_v = lp->in.vbat_v;
    ti.ibat_a = lp->in.ibat_a;
    ti.roll_rad = fm_atan2f(2.0f * (w * x + y * z), 1.0f - 2.0f * (x * x + y * y));
    ti.pitch_rad = fm_asinf(2.0f * (w * y - z * x));
    ti.yaw_rad = fm_atan2f(2.0f * (w * z + x * y), 1.0f - 2.0f * (y * y + z * z));
    ti.mode = lp->sel.src[CMD_SRC_RC].cmd.mode;
    ti.armed = lp->tlm_armed;
    ti.failsafe = lp->rc->fs.stage != RC_FS_OK;
    return crsf_tlm_next(lp->rc_tlm, &ti, dst, cap);
}

/* signed permutations: body axis k = sign[k] * sensor axis idx[k] */
static const struct { uint8_t idx[3]; int8_t sign[3]; } kRot[LOOP_ROT_COUNT] = {
    /* yaw by t about +z: body = Rz(t) sensor */
    [LOOP_ROT_YAW_0] = {{0, 1, 2}, {1, 1, 1}},
    [LOOP_ROT_YAW_90] = {{1, 0, 2}, {-1, 1, 1}},
    [LOOP_ROT_YAW_180] = {{0, 1, 2}, {-1, -1, 1}},
    [LOOP_ROT_YAW_270] = {{1, 0, 2}, {1, -1, 1}},
    /* Rz(t) Rx(180): Rx(180) = diag(1, -1, -1) first */
    [LOOP_ROT_FLIP_YAW_0] = {{0, 1, 2}, {1, -1, -1}},
    [LOOP_ROT_FLIP_YAW_90] = {{1, 0, 2}, {1, 1, -1}},
    [LOOP_ROT_FLIP_YAW_180] = {{0, 1, 2}, {-1, 1, -1}},
    [LOOP_ROT_FLIP_YAW_270] = {{1, 0, 2}, {-1, -1, -1}},
};

void loop_rotate(uint8_t rot, const float v_sensor[3], float v_body[3])
{
    if (rot >= LOOP_ROT_COUNT) rot = LOOP_ROT_YAW_0;
    for (int k = 0; k < 3; k++) {
        float v = v_sensor[kRot[rot].idx[k]];
        v_body[k] = kRot[rot].sign[k] < 0 ? -v : v;
    }
}

static int same_bits(const float a[3], const float b[3])
{
    return memcmp(a, b, 3 * sizeof(float)) == 0;
}

/* notch centres at the rotor speeds the observer holds for this period's
 * start: lp->notch_per_period rotors per period, in turn (every rotor at
 * least once a millisecond) */
static void notches_follow(loop_t *lp)
{
    const int nh = lp->cfg.notch_harmonics;
    const int n = lp->fc.n;
    if (nh <= 0 || n <= 0) return;
    const float fmax = FILTER_MAX_FRACTION * lp->fs_hz;
    const float w_per_rad_s = 1.0f / lp->fs_hz; /* w0 = 2 pi f / fs = phi / fs */
    const float inv_2pi = 1.0f / (2.0f * FM_PI_F);
    for (int j = 0; j < lp->notch_per_period; j++) {
        int i = lp->notch_next;
        lp->notch_next = (uint8_t)(i + 1 < n ? i + 1 : 0);
        const float phi = mixer_speeds(&lp->fc.mix)[i];
        const float f1 = phi * inv_2pi;
        if (!(f1 >= lp->cfg.notch_min_hz && f1 <= fmax)) {
            for (int h = 0; h < nh; h++) filter_notch3_off(&lp->notch[i][h]);
            continue;
        }
        float s, c;
        fm_sincosf(phi * w_per_rad_s, &s, &c);
        filter_notch3_set_sc(&lp->notch[i][0], f1, s, c, lp->cfg.notch_q);
        if (nh > 1) {
            /* double angle: sin 2w = 2 s c, cos 2w = 1 - 2 s^2 */
            if (2.0f * f1 <= fmax)
                filter_notch3_set_sc(&lp->notch[i][1], 2.0f * f1, 2.0f * s * c, 1.0f - 2.0f * s * s, lp->cfg.notch_q);
            else
                filter_notch3_off(&lp->notch[i][1]);
        }
    }
}

static int finite3(const float v[3]) { return fm_isfinitef(v[0]) & fm_isfinitef(v[1]) & fm_isfinitef(v[2]); }

/* gyro: low-pass, then the rotor notches; checked at the ends of the chain.
 * Returns 1 when it reset (a non-finite value in, or out of the chain). */
static int gyro_chain(loop_t *lp, float g[3])
{
    const int nh = lp->cfg.notch_harmonics, n = lp->fc.n;
    if (!finite3(g)) {
        filter_state3_reset(&lp->gyro_lpf.s);
        for (int i = 0; i < n; i++)
            for (int h = 0; h < nh; h++) filter_state3_reset(&lp->notch[i][h].s);
        return 1; /* passed on as it is: the sensor checks see it */
    }
    float v[3] = {g[0], g[1], g[2]};
    int reset = filter_lpf3_apply(&lp->gyro_lpf, v);
    notches_follow(lp);
    for (int i = 0; i < n; i++)
        for (int h = 0; h < nh; h++) filter_notch3_run(&lp->notch[i][h], v);
    if (reset || !finite3(v)) {
        /* a stage blew up on finite input: start again from this sample */
        filter_state3_reset(&lp->gyro_lpf.s);
        for (int i = 0; i < n; i++)
            for (int h = 0; h < nh; h++) filter_state3_reset(&lp->notch[i][h].s);
        return 1;
    }
    memcpy(g, v, sizeof v);
    return 0;
}

void loop_prepare(loop_t *lp, const loop_sample_t *raw)
{
    fc_input_t *in = &lp->in;
    lp->cnt.periods++;

    /* 1-2. IMU: body frame, filtered. A sample that repeats the previous one
     * bit for bit is no new data (a stuck sensor or bus): the filtered value
     * is held, so the frozen-sensor check downstream sees the repeat too. */
    float g[3], a[3];
    loop_rotate(lp->cfg.rotation, raw->gyro_rad_s, g);
    loop_rotate(lp->cfg.rotation, raw->accel_m_s2, a);
    const int periods_before = lp->cnt.periods > 1;
    if (periods_before && same_bits(raw->gyro_rad_s, lp->raw_gyro_prev)) {
        memcpy(g, lp->gyro_b, sizeof g);
    } else {
        lp->cnt.imu_resets += (uint32_t)gyro_chain(lp, g);
    }
    if (periods_before && same_bits(raw->accel_m_s2, lp->raw_acc_prev)) {
        memcpy(a, lp->accel_b, sizeof a);
    } else {
        lp->cnt.imu_resets += (uint32_t)filter_lpf3_apply(&lp->accel_lpf, a);
    }
    memcpy(lp->raw_gyro_prev, raw->gyro_rad_s, sizeof lp->raw_gyro_prev);
    memcpy(lp->raw_acc_prev, raw->accel_m_s2, sizeof lp->raw_acc_prev);
    memcpy(lp->gyro_b, g, sizeof g);
    memcpy(lp->accel_b, a, sizeof a);
    memcpy(in->gyro_rad_s, g, sizeof g);
    memcpy(in->accel_m_s2, a, sizeof a);

    /* 3. rotor speeds, battery, external samples */
    const uint32_t valid = raw->erpm_valid;
    in->rotor_speed_valid = valid;
    for (int i = 0; i < AR_MAX_ROTORS; i++)
        in->rotor_speed_rad_s[i] = (valid & (1u << i)) ? raw->erpm[i] * lp->rad_s_per_erpm : 0.0f;
    in->vbat_v = raw->vbat_v;
    in->ibat_a = raw->ibat_a;
    in->ext_pos_new = raw->ext_pos_new;
    memcpy(in->ext_pos_w_m, raw->ext_pos_w_m, sizeof in->ext_pos_w_m);
    in->ext_vel_new = raw->ext_vel_new;
    memcpy(in->ext_vel_w_m_s, raw->ext_vel_w_m_s, sizeof in->ext_vel_w_m_s);
    in->ext_yaw_new = raw->ext_yaw_new;
    in->ext_yaw_rad = raw->ext_yaw_rad;
    in->bench_start = raw->bench_start;
    in->bench_stop = raw->bench_stop;

    /* 4. the command: the attached decoders, then the selector */
    const uint32_t now = raw->t_us;
    lp->now_us = now;
    fc_cmd_t c;
    if (lp->rc) {
        if (rc_rx_step(lp->rc, now, &lp->rc_veh, &c)) cmd_source_put(&lp->sel, CMD_SRC_RC, &c, now);
        cmd_source_failsafe(&lp->sel, CMD_SRC_RC, lp->rc->fs.stage != RC_FS_OK);
    }
    mav_vehicle_t *mv = lp->mav;
    if (mv && !mv->watch_only) {
        if (mav_vehicle_cmd(mv, now, &c)) cmd_source_put(&lp->sel, CMD_SRC_GCS, &c, now);
        if (mv->bench_req && !in->bench_start) {
            mv->bench_req = 0;
            in->bench_start = &mv->bench;
        }
    }
    lp->cnt.cmd_src = (int8_t)cmd_select(&lp->sel, now, &in->cmd);
}

void loop_finish(loop_t *lp, fc_output_t *out)
{
    const fc_telemetry_t *t = &out->tlm;
    const int armed = fs_is_armed((fs_state_t)t->state);
    cmd_select_vehicle(&lp->sel, armed);
    lp->tlm_armed = (uint8_t)armed;
    memcpy(lp->tlm_q, t->q_est, sizeof lp->tlm_q);
    if (lp->rc) {
        tlm_event_t ev;
        while (rc_rx_pop_event(lp->rc, &ev)) {
            if (out->tlm.n_events >= TLM_EVENTS_PER_STEP) lp->cnt.rc_events_dropped++;
            tlm_add_event(&out->tlm, &lp->fc.events, &ev);
        }
        const fc_t *fc = &lp->fc;
        const float hover = fc->act.thrust_max_n > 0.0f
                                ? fc->mix.mp.mass_kg * (float)AR_GRAVITY_M_S2 / fc->act.thrust_max_n
                                : 0.5f;
        rc_vehicle_from_tlm(t, hover, &lp->rc_veh);
        if (lp->rc_tlm) crsf_tlm_account(lp->rc_tlm, lp->in.ibat_a, 1.0f / lp->fs_hz);
    }
    if (lp->mav) {
        mav_env_t env = mav_env(lp, out);
        mav_vehicle_step(lp->mav, &env, lp->now_us);
    }
}

void loop_step(loop_t *lp, const loop_sample_t *raw, fc_output_t *out)
{
    loop_prepare(lp, raw);
    /* 5. the flight stack */
    fc_step(&lp->fc, &lp->in, out);
    loop_finish(lp, out);
}
