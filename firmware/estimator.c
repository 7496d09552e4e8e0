/* firmware/estimator.c - Mahony complementary filter and per-axis position
 * observer (see estimator.h for the equations and their source). */
#include <string.h>
#include "firmware/estimator.h"
#include "model/config.h"
#include "model/model.h"

#define G_F ((float)AR_GRAVITY_M_S2)

/* fm_clampf, one shared copy for the sample updates (flash is tight; est_predict keeps it inline) */
__attribute__((noinline)) static float clampf_shared(float x, float lo, float hi) { return fm_clampf(x, lo, hi); }

void est_init(estimator_t *e, const est_gains_t *g)
{
    memset(e, 0, sizeof *e);
    e->g = *g;
    e->q_bw[0] = 1.0f;
    e->since_pos_s = 1e9f;
    e->since_yaw_s = 1e9f;
}


float est_yaw_of(const float q[4])
{
    return fm_atan2f(2.0f * (q[0] * q[3] + q[1] * q[2]), 1.0f - 2.0f * (q[2] * q[2] + q[3] * q[3]));
}

/* q with R(q) v = e3 and no rotation about e3 beyond the shortest arc */
static void att_from_up(const float v_b[3], float q[4])
{
    /* shortest rotation taking v to e3: [1 + v.e3, v x e3] normalised */
    float w = 1.0f + v_b[2];
    if (w < 1e-6f) { q[0] = 0.0f; q[1] = 1.0f; q[2] = 0.0f; q[3] = 0.0f; return; }
    q[0] = w;
    q[1] = v_b[1];      /* v x e3 = (vy, -vx, 0) */
    q[2] = -v_b[0];
    q[3] = 0.0f;
    quat_normalize_f(q);
}

/* q <- q (x) exp(w dt / 2) with a second-order increment, renormalised */
static void att_integrate(float q[4], const float w_b[3], float dt_s)
{
    float h[3] = {0.5f * dt_s * w_b[0], 0.5f * dt_s * w_b[1], 0.5f * dt_s * w_b[2]};
    float dq[4] = {1.0f - 0.5f * (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]), h[0], h[1], h[2]};
    float out[4];
    quat_mul_f(q, dq, out);
    quat_normalize_f(out);
    memcpy(q, out, sizeof out);
}

void est_predict(estimator_t *e, const float gyro[3], const float accel[3], int still_calib)
{
    const est_gains_t *g = &e->g;
    float dt = g->dt_s;
    float w_mes[3] = {0.0f, 0.0f, 0.0f};
    float fn = 0.0f;
    if (accel) {
        memcpy(e->f_b_m_s2, accel, sizeof e->f_b_m_s2);
        fn = vec3_norm_f(accel);
    }
    int acc_usable = accel && fn > 0.2f * G_F && fn < 3.0f * G_F;
    float kp = g->kp_att_rad_s;
    if (acc_usable) {
        float inv_fn = 1.0f / fn;
        float v[3] = {accel[0] * inv_fn, accel[1] * inv_fn, accel[2] * inv_fn};
        if (!e->att_init) {
            att_from_up(v, e->q_bw);
            e->att_init = 1;
        }
        float vhat[3];
        float weight = 1.0f;
        if (est_pos_ok(e)) {
            /* v0 = R f - b_h (horizontal part of the learned acceleration error) */
            float b_h[3] = {e->acc_err_w_m_s2[0], e->acc_err_w_m_s2[1], 0.0f}, b_b[3];
            quat_rotate_inv_f(e->q_bw, b_h, b_b);
            for (int k = 0; k < 3; k++) vhat[k] = accel[k] - b_b[k];
            float n = vec3_norm_f(vhat);
            if (n < 1e-3f) { weight = 0.0f; n = 1.0f; }
            float inv_n = 1.0f / n;
            for (int k = 0; k < 3; k++) vhat[k] *= inv_n;
        } else {
            /* unaided: gravity is "up"; trust it less the further |f| is from g */
            float up[3] = {0.0f, 0.0f, 1.0f};
            quat_rotate_inv_f(e->q_bw, up, vhat);
            weight = fm_clampf(1.0f - fm_fabsf(fn - G_F) / (0.3f * G_F), 0.0f, 1.0f);
        }
        vec3_cross_f(v, vhat, w_mes);
        for (int k = 0; k < 3; k++) w_mes[k] *= weight;
    }
    if (still_calib) {
        /* disarmed: average the gyro while it looks still (all three axes, the
         * only way to learn the yaw-axis bias without a heading sensor), and
         * level quickly */
        float wn = vec3_norm_f(gyro);
        if (wn < 0.2f && acc_usable && fm_fabsf(fn - G_F) < 0.05f * G_F) {
            float a = dt / (g->calib_tau_s + dt);
            for (int k = 0; k < 3; k++) e->gyro_bias_rad_s[k] += a * (gyro[k] - e->gyro_bias_rad_s[k]);
        }
        kp = 5.0f * g->kp_att_rad_s;
    }
    float w_corr[3];
    for (int k = 0; k < 3; k++) {
        float b = e->gyro_bias_rad_s[k];
        if (!still_calib) b -= g->ki_att_rad_s2 * w_mes[k] * dt; /* in flight: Mahony's bias law */
        b = fm_clamp_symf(b, g->bias_max_rad_s);
        float w = gyro[k] - b;
        e->gyro_bias_rad_s[k] = b;
        e->w_b_rad_s[k] = w;
        w_corr[k] = w + kp * w_mes[k];
    }
    att_integrate(e->q_bw, w_corr, dt);

    /* translational prediction in the world frame */
    float a_w[3] = {0.0f, 0.0f, 0.0f};
    if (accel) {
        quat_rotate_f(e->q_bw, accel, a_w);
        a_w[2] -= G_F;
        for (int k = 0; k < 3; k++) a_w[k] -= e->acc_err_w_m_s2[k];
    }
    /* then the held innovation, continuous observer gains l1 = 3 w, l2 = 3 w^2,
     * l3 = w^3 (h: the part of this period it still covers) */
    int innov = e->innov_left_s > 0.0f;
    float l1 = 0.0f, l2 = 0.0f, l3 = 0.0f;
    if (innov) {
        float w = g->omega_pos_rad_s, h = dt < e->innov_left_s ? dt : e->innov_left_s;
        l1 = 3.0f * w * h; l2 = 3.0f * w * w * h; l3 = w * w * w * h;
        e->innov_left_s -= h;
    }
    for (int k = 0; k < 3; k++) {
        float p = e->p_w_m[k] + (dt * e->v_w_m_s[k] + 0.5f * dt * dt * a_w[k]);
        float v = e->v_w_m_s[k] + dt * a_w[k];
        e->a_w_m_s2[k] = a_w[k];
        if (innov) {
            float y = e->innov_m[k];
            p += l1 * y;
            v += l2 * y;
            e->acc_err_w_m_s2[k] = fm_clamp_symf(e->acc_err_w_m_s2[k] - l3 * y, g->acc_bias_max_m_s2);
        }
        e->p_w_m[k] = p;
        e->v_w_m_s[k] = v;
    }
    /* (1e9, "never", absorbs dt: its ulp is 64; a real age stops growing
     * at 2^15 s, past every timeout) */
    e->since_pos_s += dt;
    e->since_yaw_s += dt;
}

void est_update_pos(estimator_t *e, const float p_meas[3])
{
    const est_gains_t *g = &e->g;
    if (!e->have_pos) {
        memcpy(e->p_w_m, p_meas, sizeof e->p_w_m);
        memset(e->v_w_m_s, 0, sizeof e->v_w_m_s);
        e->have_pos = 1;
        e->since_pos_s = 0.0f;
        return;
    }
    /* the innovation is held until the next sample and fed in continuously
     * (est_predict), so the estimate moves smoothly instead of stepping at
     * the sample rate; over one interval T it adds l T y, as a jump would */
    for (int k = 0; k < 3; k++) e->innov_m[k] = p_meas[k] - e->p_w_m[k];
    e->innov_left_s = clampf_shared(e->since_pos_s, g->dt_s, 0.1f);
    e->since_pos_s = 0.0f;
}

void est_update_vel(estimator_t *e, const float v_meas[3])
{
    float k = clampf_shared(e->g.k_vel_meas, 0.0f, 1.0f);
    for (int i = 0; i < 3; i++) e->v_w_m_s[i] += k * (v_meas[i] - e->v_w_m_s[i]);
}

void est_update_yaw(estimator_t *e, float yaw_meas)
{
    /* beyond ten turns it is no heading (and the wrap below would take
     * forever, or never end for a huge value): ignore the sample */
    if (!(__builtin_fabsf(yaw_meas) <= 64.0f)) return;
    float err = yaw_meas - est_yaw_of(e->q_bw);
    while (err > FM_PI_F) err -= 2.0f * FM_PI_F;
    while (err < -FM_PI_F) err += 2.0f * FM_PI_F;
    /* the first sample sets the heading; later ones take a share k_yaw T of the
     * error (T: time since the previous sample); rotate about the world
     * vertical: q <- q_z(a) (x) q */
    float share = e->have_yaw ? clampf_shared(e->g.k_yaw_1_s * clampf_shared(e->since_yaw_s, e->g.dt_s, 0.1f), 0.0f, 1.0f)
                              : 1.0f;
    float a = share * err;
    e->have_yaw = 1;
    e->since_yaw_s = 0.0f;
    /* q_z(a) = (cos x, 0, 0, sin x), x = a/2. Past the first sample x is
     * small (share = k_yaw T, 0.01 at 0.5/s and 50 Hz), and for |x| < 0.02
     * sin x = x - x^3/6 and cos x = 1 - x^2/2 to within float rounding (the
     * next terms, x^5/120 and x^4/24, are below 7e-9, under 1/16 ulp of 1) */
    float x = 0.5f * a, sx, cx;
    if (__builtin_fabsf(x) < 0.02f) {
        float z = x * x;
        sx = x - x * z * (1.0f / 6.0f);
        cx = 1.0f - 0.5f * z;
    } else {
        fm_sincosf(x, &sx, &cx);
    }
    /* quat_mul_f(q_z, q) without its zero terms. No renormalisation: |q_z| is 1
     * to an ulp, so |q| stays 1 to a few ulp until est_predict renormalises */
    float *q = e->q_bw, q0 = q[0], q1 = q[1], q2 = q[2], q3 = q[3];
    q[0] = cx * q0 - sx * q3;
    q[1] = cx * q1 - sx * q2;
    q[2] = cx * q2 + sx * q1;
    q[3] = cx * q3 + sx * q0;
}
