/* firmware/params.c - default gains from the airframe (the rules in params.h). */
#include <string.h>
#include "firmware/params.h"
#include "model/config.h"

#define G_F ((float)AR_GRAVITY_M_S2)
#define DEG_F (FM_PI_F / 180.0f)

static float minf(float a, float b) { return a < b ? a : b; }
static float maxf(float a, float b) { return a > b ? a : b; }

int fc_params_default(fc_params_t *p, const model_params_f *mp, const ctl_actuation_t *act,
                      float hover_speed_rad_s, float dt_s)
{
    memset(p, 0, sizeof *p);
    float m = mp->mass_kg;
    float weight = m * G_F;
    if (!(m > 0.0f) || !(dt_s > 0.0f) || !(hover_speed_rad_s > 0.0f) || !(act->thrust_max_n > weight))
        return -1;
    p->dt_s = dt_s;
    p->hover_speed_rad_s = hover_speed_rad_s;
    p->tau_motor_s = rotor_time_constant_s_f(mp, hover_speed_rad_s);
    if (!(p->tau_motor_s > 0.0f) || !fm_isfinitef(p->tau_motor_s)) return -1;

    /* attitude from the actuator lag: triple pole at -1/(3 tau_a) */
    float tau_a = maxf(FC_LAG_FACTOR * p->tau_motor_s, 4.0f * dt_s);
    float k_w = 1.0f / (3.0f * tau_a), k_r = 1.0f / (27.0f * tau_a * tau_a);
    ctl_gains_t *c = &p->ctl;
    c->dt_s = dt_s;
    c->mass_kg = m;
    memcpy(c->inertia, mp->inertia_kg_m2, sizeof c->inertia);
    c->k_att[0] = c->k_att[1] = k_r;
    c->k_att[2] = 0.25f * k_r;
    c->k_rate[0] = c->k_rate[1] = k_w;
    c->k_rate[2] = 0.5f * k_w;
    c->k_att_i[0] = c->k_att_i[1] = 0.1f * k_r * k_w / 3.0f;
    c->k_att_i[2] = 0.25f * c->k_att_i[0];
    c->att_int_max_rad_s2 = 0.1f * k_r;

    /* position from the attitude loop */
    float w_p = FC_POS_OVER_ATT * k_w;
    for (int k = 0; k < 3; k++) {
        c->k_pos[k] = w_p * w_p;
        c->k_vel[k] = 2.0f * 0.9f * w_p;
        c->k_pos_i[k] = 0.05f * w_p * w_p * w_p;
    }
    c->pos_int_max_m_s2 = 0.15f * G_F;
    c->pos_int_band_m = 0.1f;

    /* limits from the authority */
    float twr = act->thrust_max_n / weight;
    c->a_up_max_m_s2 = minf(0.5f * G_F, 0.6f * (twr - 1.0f) * G_F);
    c->a_down_max_m_s2 = 0.5f * G_F;
    if (act->force_rank >= 3) {
        c->a_xy_max_m_s2 = minf(0.4f * G_F, 0.8f * act->lateral_max_n / m);
        c->tilt_max_rad = 35.0f * DEG_F;
    } else {
        /* keep 20% of the thrust for attitude at the tilt limit */
        float c_lim = 1.0f / (0.8f * twr);
        float tilt = 35.0f * DEG_F;
        if (c_lim < 1.0f) {
            float t2 = fm_atan2f(fm_sqrtf(1.0f - c_lim * c_lim), c_lim);
            tilt = minf(tilt, t2);
        } else {
            tilt = 10.0f * DEG_F;
        }
        c->tilt_max_rad = tilt;
        c->a_xy_max_m_s2 = 0.8f * G_F * fm_sinf(tilt) / fm_cosf(tilt);
    }
    c->thrust_min_frac = 0.2f;
    c->a_ref_max_m_s2 = minf(2.0f, 0.5f * c->a_xy_max_m_s2);
    c->v_ref_max_m_s = 1.5f;
    c->v_ref_down_max_m_s = 0.75f;
    c->v_land_m_s = 0.5f;
    c->rate_max_rad_s = 6.0f;

    /* disturbance observer: a few times slower than the attitude loop */
    float arm = 0.0f;
    for (int i = 0; i < mp->n_rotors; i++) arm += vec3_norm_f(mp->pos_m[i]);
    arm = mp->n_rotors > 0 ? arm / (float)mp->n_rotors : 0.1f;
    c->dob_force_rad_s = minf(10.0f, 0.5f * k_w);
    c->dob_torque_rad_s = minf(10.0f, 0.5f * k_w);
    c->dob_force_max_n = 0.5f * weight;
    c->dob_torque_max_nm = 0.3f * weight * arm;

    est_gains_t *e = &p->est;
    e->dt_s = dt_s;
    e->kp_att_rad_s = 0.5f;
    e->ki_att_rad_s2 = 0.02f;
    e->k_yaw_1_s = 0.5f;
    e->omega_pos_rad_s = 3.0f;
    e->k_vel_meas = 0.1f;
    e->calib_tau_s = 1.0f;
    e->ext_timeout_s = 0.3f;
    e->bias_max_rad_s = 0.2f;
    e->acc_bias_max_m_s2 = 0.3f * G_F;

    fs_cfg_t *f = &p->fs;
    f->dt_s = dt_s;
    f->gyro_max_rad_s = 34.9f;      /* 2000 deg/s full scale */
    f->accel_max_m_s2 = 16.0f * G_F;/* 16 g full scale */
    f->frozen_samples = (int)(0.05f / dt_s) + 1;
    f->vbat_min_v = 0.5f * mp->vcc_v;
    f->vbat_max_v = 1.3f * mp->vcc_v;
    f->vbat_low_samples = (int)(0.5f / dt_s);
    f->link_timeout_s = 0.3f;
    f->hold_s = 3.0f;
    f->crash_angle_rad = 60.0f * DEG_F;
    f->crash_s = 0.3f;
    f->land_detect_s = 0.5f;
    f->arm_tilt_max_rad = 30.0f * DEG_F;
    f->ready_s = 0.5f;

    p->fail_abs_rad_s = 0.05f * hover_speed_rad_s;
    p->fail_rel = 0.05f;
    p->fail_lpf_rad_s = 200.0f;
    p->fail_detect_s = 0.015f;
    p->landed_thrust_frac = 0.75f;
    p->landed_speed_m_s = 0.3f;
    p->arm_throttle_max = 0.05f;
    return 0;
}
