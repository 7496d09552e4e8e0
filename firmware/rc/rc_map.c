/* firmware/rc/rc_map.c - sticks to fc_cmd_t (rc_map.h). */
#include <string.h>
#include "firmware/rc/rc_map.h"
#include "model/fmath.h"

#define DEG_F 0.017453292519943295f
#define PI_F 3.14159265358979f

void rc_settings_default(rc_settings_t *s)
{
    memset(s, 0, sizeof *s);
    s->map[RC_ROLL] = 0;
    s->map[RC_PITCH] = 1;
    s->map[RC_THROTTLE] = 2;
    s->map[RC_YAW] = 3;
    s->arm_ch = 4;
    s->arm_on_us = 1700;
    s->mode_ch = 5;
    s->mode_low_us = 1300;
    s->mode_high_us = 1700;
    s->min_us = 1000;
    s->mid_us = 1500;
    s->max_us = 2000;
    s->deadband_us = 5;
    s->thr_low_us = 1050;
    for (int a = 0; a < 2; a++) {
        s->rate[a].center_rad_s = 100.0f * DEG_F;
        s->rate[a].max_rad_s = 340.0f * DEG_F;
        s->rate[a].expo = 0.5f;
    }
    s->rate[2].center_rad_s = 100.0f * DEG_F;
    s->rate[2].max_rad_s = 200.0f * DEG_F;
    s->rate[2].expo = 0.0f;
    s->angle_max_rad = 30.0f * DEG_F;
    s->thr_mid = 0.0f;
    s->thr_expo = 0.3f;
    s->vel_xy_max_m_s = 3.0f;
    s->vel_z_max_m_s = 1.5f;
    s->smooth_cutoff_hz = 0.0f;
    s->smooth_auto_div = 4.0f;
    s->rx_timeout_s = 0.1f;
    s->lq_min = 20;
    s->lq_low_s = 0.5f;
    s->fs_hold_s = 0.3f;
    s->fs_hover_s = 1.5f;
    s->fs_land_max_s = 20.0f;
    s->fs_recover_s = 1.0f;
    s->recover_stick = 0.15f;
    s->recover_thr = 0.15f;
}

int rc_settings_check(const rc_settings_t *s)
{
    for (int i = 0; i < RC_STICKS; i++)
        if (s->map[i] >= RC_MAX_CHANNELS) return -1;
    if (s->arm_ch >= RC_MAX_CHANNELS || s->mode_ch >= RC_MAX_CHANNELS) return -1;
    if (!(s->min_us < s->mid_us && s->mid_us < s->max_us)) return -1;
    if (s->mode_low_us > s->mode_high_us) return -1;
    for (int a = 0; a < 3; a++) {
        const rc_rate_t *r = &s->rate[a];
        if (!(r->center_rad_s >= 0.0f && r->max_rad_s >= r->center_rad_s && r->max_rad_s <= 40.0f &&
              r->expo >= 0.0f && r->expo <= 1.0f))
            return -1;
    }
    if (!(s->angle_max_rad > 0.0f && s->angle_max_rad < 80.0f * DEG_F)) return -1;
    if (!(s->thr_mid >= 0.0f && s->thr_mid < 1.0f && s->thr_expo >= 0.0f && s->thr_expo <= 1.0f)) return -1;
    if (!(s->vel_xy_max_m_s > 0.0f && s->vel_z_max_m_s > 0.0f)) return -1;
    if (!(s->smooth_cutoff_hz >= 0.0f && s->smooth_auto_div >= 1.0f)) return -1;
    if (!(s->rx_timeout_s > 0.0f && s->lq_low_s >= 0.0f && s->fs_hold_s >= 0.0f && s->fs_hover_s >= 0.0f && s->fs_land_max_s > 0.0f &&
          s->fs_recover_s >= 0.0f && s->recover_stick > 0.0f && s->recover_thr > 0.0f))
        return -1;
    return 0;
}

static float centred(const rc_settings_t *s, uint16_t us)
{
    int32_t d = (int32_t)us - (int32_t)s->mid_us;
    int32_t db = s->deadband_us;
    if (d > db) d -= db;
    else if (d < -db) d += db;
    else d = 0;
    float span = (float)((int32_t)s->max_us - (int32_t)s->mid_us - db);
    return fm_clamp_symf((float)d / span, 1.0f);
}

void rc_sticks_from_us(const rc_settings_t *s, const uint16_t us[RC_MAX_CHANNELS], rc_sticks_t *out)
{
    out->x[RC_ROLL] = centred(s, us[s->map[RC_ROLL]]);
    out->x[RC_PITCH] = centred(s, us[s->map[RC_PITCH]]);
    out->x[RC_YAW] = centred(s, us[s->map[RC_YAW]]);
    uint16_t t = us[s->map[RC_THROTTLE]];
    out->x[RC_THROTTLE] =
        fm_clampf((float)((int32_t)t - (int32_t)s->min_us) / (float)(s->max_us - s->min_us), 0.0f, 1.0f);
    out->thr_low = t <= s->thr_low_us;
    out->arm_switch = us[s->arm_ch] > s->arm_on_us;
    uint16_t m = us[s->mode_ch];
    out->mode_pos = m < s->mode_low_us ? 0 : (m > s->mode_high_us ? 2 : 1);
}

float rc_rate_curve(const rc_rate_t *r, float x)
{
    float ax = fm_fabsf(x), x2 = x * x;
    float shaped = ax * (r->expo * x2 * x2 * x + (1.0f - r->expo) * x);
    return r->center_rad_s * x + (r->max_rad_s - r->center_rad_s) * shaped;
}

float rc_throttle_curve(float t, float hover, float expo)
{
    float d = 2.0f * (fm_clampf(t, 0.0f, 1.0f) - 0.5f);
    float de = d * (1.0f - expo) + expo * d * d * d;
    return de < 0.0f ? hover + de * hover : hover + de * (1.0f - hover);
}

void rc_map_init(rc_map_t *m, const rc_settings_t *s, float dt_s)
{
    memset(m, 0, sizeof *m);
    m->set = *s;
    m->dt_s = dt_s;
    m->frame_dt_s = 0.02f; /* until measured */
    m->mode_prev = FC_MODE_COUNT;
    m->cutoff_hz = 0.0f;
}

static void set_cutoff(rc_map_t *m, float hz)
{
    float nyq = 0.25f / m->dt_s;
    if (hz > nyq) hz = nyq;
    m->cutoff_hz = hz;
    /* per stage of the PT2: the cutoff moved up by 1 / sqrt(2^(1/2) - 1) so the
     * pair is -3 dB at hz */
    float rc = 1.0f / (2.0f * PI_F * hz * 1.553774f);
    m->k = m->dt_s / (rc + m->dt_s);
}

void rc_map_frame(rc_map_t *m, uint32_t t_us)
{
    if (m->have_frame) {
        float d = (float)(uint32_t)(t_us - m->last_frame_us) * 1e-6f;
        if (d > 0.0005f && d < 0.1f) m->frame_dt_s += 0.1f * (d - m->frame_dt_s); /* dropouts left out */
    }
    m->last_frame_us = t_us;
    m->have_frame = 1;
}

static float wrap_pi(float a)
{
    while (a > PI_F) a -= 2.0f * PI_F;
    while (a < -PI_F) a += 2.0f * PI_F;
    return a;
}

void rc_map_step(rc_map_t *m, const rc_sticks_t *st, const rc_vehicle_t *v, fc_cmd_t *out)
{
    const rc_settings_t *s = &m->set;
    float dt = m->dt_s;
    /* smoothing */
    float hz = s->smooth_cutoff_hz > 0.0f ? s->smooth_cutoff_hz : 1.0f / (m->frame_dt_s * s->smooth_auto_div);
    hz = fm_clampf(hz, RC_SMOOTH_MIN_HZ, RC_SMOOTH_MAX_HZ);
    if (hz != m->cutoff_hz) set_cutoff(m, hz);
    if (!m->sm_init) {
        memcpy(m->sm1, st->x, sizeof m->sm1);
        memcpy(m->sm2, st->x, sizeof m->sm2);
        m->sm_init = 1;
    }
    for (int i = 0; i < RC_STICKS; i++) {
        m->sm1[i] += m->k * (st->x[i] - m->sm1[i]);
        m->sm2[i] += m->k * (m->sm1[i] - m->sm2[i]);
    }
    const float *x = m->sm2;

    fc_cmd_neutral(out);
    out->arm = st->arm_switch;
    out->link_alive = 1;
    uint8_t mode = st->mode_pos == 0 ? FC_MODE_RATE : (st->mode_pos == 2 && v->pos_ok ? FC_MODE_POSITION
                                                                                       : FC_MODE_ATTITUDE);
    out->mode = mode;
    int fresh = mode != m->mode_prev || !v->armed || !m->armed_prev;
    if (fresh) {
        m->yaw_sp = v->yaw_rad;
        memcpy(m->p_sp, v->p_w_m, sizeof m->p_sp);
    }
    m->mode_prev = mode;
    m->armed_prev = v->armed;
    float yaw_rate = -rc_rate_curve(&s->rate[2], x[RC_YAW]); /* yaw right is -z */
    float hover = s->thr_mid > 0.0f ? s->thr_mid : fm_clampf(v->hover_throttle, 0.05f, 0.95f);
    float thr = rc_throttle_curve(x[RC_THROTTLE], hover, s->thr_expo);
    if (st->thr_low) thr = 0.0f; /* below mincheck: idle (and the arming check sees it low) */

    if (mode == FC_MODE_RATE) {
        out->rate_b_rad_s[0] = rc_rate_curve(&s->rate[0], x[RC_ROLL]);
        out->rate_b_rad_s[1] = rc_rate_curve(&s->rate[1], x[RC_PITCH]);
        out->rate_b_rad_s[2] = yaw_rate;
        out->throttle = thr;
        out->yaw_rad = v->yaw_rad;
        return;
    }
    /* heading: integrate the yaw rate, kept within 0.5 rad of the vehicle's */
    if (v->armed) {
        m->yaw_sp = wrap_pi(m->yaw_sp + yaw_rate * dt);
        float e = wrap_pi(m->yaw_sp - v->yaw_rad);
        if (e > 0.5f) m->yaw_sp = wrap_pi(v->yaw_rad + 0.5f);
        if (e < -0.5f) m->yaw_sp = wrap_pi(v->yaw_rad - 0.5f);
    }
    out->yaw_rad = m->yaw_sp;
    float sy, cy;
    fm_sincosf(m->yaw_sp, &sy, &cy);
    if (mode == FC_MODE_ATTITUDE) {
        float roll = x[RC_ROLL] * s->angle_max_rad, pitch = x[RC_PITCH] * s->angle_max_rad;
        float sr, cr, sp, cp, sh, ch;
        fm_sincosf(0.5f * roll, &sr, &cr);
        fm_sincosf(0.5f * pitch, &sp, &cp);
        fm_sincosf(0.5f * m->yaw_sp, &sh, &ch);
        /* q = q_z(yaw) (x) q_y(pitch) (x) q_x(roll) */
        out->q_bw[0] = ch * cp * cr + sh * sp * sr;
        out->q_bw[1] = ch * cp * sr - sh * sp * cr;
        out->q_bw[2] = ch * sp * cr + sh * cp * sr;
        out->q_bw[3] = sh * cp * cr - ch * sp * sr;
        out->throttle = thr;
        return;
    }
    /* position: velocity in the heading frame (forward, left, up) */
    float vf = x[RC_PITCH] * s->vel_xy_max_m_s, vl = -x[RC_ROLL] * s->vel_xy_max_m_s;
    float dz = 2.0f * (x[RC_THROTTLE] - 0.5f);
    dz = dz > 0.1f ? (dz - 0.1f) / 0.9f : (dz < -0.1f ? (dz + 0.1f) / 0.9f : 0.0f);
    float vel[3] = {cy * vf - sy * vl, sy * vf + cy * vl, dz * s->vel_z_max_m_s};
    if (!v->armed) {
        /* on the ground: hold here; a throttle not low asks to climb (the arming check refuses it) */
        memcpy(m->p_sp, v->p_w_m, sizeof m->p_sp);
        if (!st->thr_low) m->p_sp[2] += 1.0f;
        memset(vel, 0, sizeof vel);
    } else {
        for (int k = 0; k < 3; k++) {
            m->p_sp[k] += vel[k] * dt;
            m->p_sp[k] = v->p_w_m[k] + fm_clamp_symf(m->p_sp[k] - v->p_w_m[k], RC_POS_LEASH_M);
        }
    }
    out->waypoint = 0;
    memcpy(out->p_w_m, m->p_sp, sizeof out->p_w_m);
    memcpy(out->v_w_m_s, vel, sizeof out->v_w_m_s);
    out->throttle = 0.0f;
}
