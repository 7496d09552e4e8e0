/* firmware/controller.c - geometric position/attitude control for any rotor
 * geometry (see controller.h for the laws and their sources). Float only. */
#include <stddef.h>
#include <string.h>
#include "firmware/controller.h"
#include "model/config.h"
#include "model/model.h"

#define G_F ((float)AR_GRAVITY_M_S2)
#define REF_D_LIN_M 0.02f /* waypoint reference: linear last stretch (ref_waypoint) */

/* shortest rotation taking unit a to unit b */
static void quat_arc(const float a[3], const float b[3], float q[4])
{
    float c = vec3_dot_f(a, b);
    if (c < -0.999999f) {
        /* half turn about any axis normal to a */
        float t[3] = {1.0f, 0.0f, 0.0f};
        if (fm_fabsf(a[0]) > 0.9f) { t[0] = 0.0f; t[1] = 1.0f; }
        float ax[3];
        vec3_cross_f(a, t, ax);
        q[0] = 0.0f; q[1] = ax[0]; q[2] = ax[1]; q[3] = ax[2];
    } else {
        float ax[3];
        vec3_cross_f(a, b, ax);
        q[0] = 1.0f + c; q[1] = ax[0]; q[2] = ax[1]; q[3] = ax[2];
    }
    quat_normalize_f(q);
}

/* heading quaternion about the world vertical; cos and sin of the half angle
 * are kept while the commanded heading does not change */
static void yaw_quat(controller_t *c, float yaw, float q[4])
{
    if (yaw != c->yaw_cached) {
        c->yaw_cached = yaw;
        fm_sincosf(0.5f * yaw, &c->sin_yaw, &c->cos_yaw);
    }
    q[0] = c->cos_yaw; q[1] = 0.0f; q[2] = 0.0f; q[3] = c->sin_yaw;
}

/* I v; a diagonal inertia (the usual symmetric airframe) skips the products
 * with its zero off-diagonal terms (they add signed zeros only) */
static inline void inertia_mul(const controller_t *c, const float v[3], float out[3])
{
    const float (*in)[3] = c->g.inertia;
    if (c->inertia_diag) {
        out[0] = in[0][0] * v[0]; out[1] = in[1][1] * v[1]; out[2] = in[2][2] * v[2];
    } else {
        mat3_mul_vec_f(in, v, out);
    }
}

static inline void vec3_limit_norm(float v[3], float max)
{
    float n2 = vec3_dot_f(v, v);
    if (!(n2 > max * max)) return; /* the usual case costs no square root */
    float n = fm_sqrtf(n2);
    if (n > 0.0f) {
        float s = max / n;
        v[0] *= s; v[1] *= s; v[2] *= s;
    }
}

void ctl_set_actuation(controller_t *c, const ctl_actuation_t *act)
{
    c->act = *act;
    float e3[3] = {0.0f, 0.0f, 1.0f};
    float u[3] = {act->thrust_axis_b[0], act->thrust_axis_b[1], act->thrust_axis_b[2]};
    if (!(vec3_norm_f(u) > 0.5f)) { u[0] = 0.0f; u[1] = 0.0f; u[2] = 1.0f; }
    quat_arc(e3, u, c->q0c);
    quat_conj_f(c->q0c, c->q0c);
    c->u_is_e3 = u[0] == 0.0f && u[1] == 0.0f && u[2] > 0.0f;
}

void ctl_init(controller_t *c, const ctl_gains_t *g, const ctl_actuation_t *act)
{
    memset(c, 0, sizeof *c);
    c->g = *g;
    ctl_set_actuation(c, act);
    fm_sincosf(g->tilt_max_rad, &c->sin_tilt_max, &c->cos_tilt_max);
    c->yaw_cached = 0.0f;
    c->cos_yaw = 1.0f;  /* of half the heading */
    c->sin_yaw = 0.0f;
    c->last_mode = CTL_IDLE;
    c->ref_k_lin = fm_sqrtf(2.0f * g->a_ref_max_m_s2 / REF_D_LIN_M);
    c->inv_dt = g->dt_s > 0.0f ? 1.0f / g->dt_s : 0.0f;
    c->dob_force_a = fm_clampf(g->dob_force_rad_s * g->dt_s, 0.0f, 1.0f);
    c->inertia_diag = 1;
    for (int k = 1; k < 8; k++)
        if (k % 4 && g->inertia[k / 3][k % 3] != 0.0f) c->inertia_diag = 0; /* off the diagonal */
}

void ctl_reset(controller_t *c, const ctl_state_t *s)
{
    /* integrals, reference speed, disturbances, a_prev_valid, airborne */
    memset(c->pos_int, 0, offsetof(controller_t, ref_p) - offsetof(controller_t, pos_int));
    memcpy(c->ref_p, s->p_w_m, sizeof c->ref_p);
    c->ref_init = 1;
    c->z_takeoff_m = s->p_w_m[2];
    c->land_z_m = s->p_w_m[2];
    c->last_mode = CTL_IDLE;
}

/* Disturbance observer (controller.h): force by low-passing the unexplained
 * specific force, torque by the momentum observer. h = I w and w x h are the
 * caller's (the torque law needs them too). */
static void dob_update(controller_t *c, const ctl_state_t *s, const ctl_feedback_t *fb, const float h[3],
                       const float wxh[3])
{
    const ctl_gains_t *g = &c->g;
    float dt = g->dt_s;
    if (!c->airborne) {
        memset(c->dob_f_b, 0, sizeof c->dob_f_b);
        memset(c->dob_tau_b, 0, sizeof c->dob_tau_b);
        memcpy(c->dob_mom_s, h, sizeof c->dob_mom_s);
        return;
    }
    float a = c->dob_force_a;
    for (int k = 0; k < 3; k++) {
        float unexplained = g->mass_kg * s->f_b_m_s2[k] - fb->force_pred_b_n[k];
        c->dob_f_b[k] += a * (unexplained - c->dob_f_b[k]);
    }
    vec3_limit_norm(c->dob_f_b, g->dob_force_max_n);
    for (int k = 0; k < 3; k++) {
        c->dob_mom_s[k] += dt * (fb->torque_pred_b_nm[k] - wxh[k] + c->dob_tau_b[k]);
        c->dob_tau_b[k] = fm_clamp_symf(g->dob_torque_rad_s * (h[k] - c->dob_mom_s[k]), g->dob_torque_max_nm);
    }
}

/* the waypoint reference: approach the target along the straight line at
 * speed min(v_max, sqrt(2 a_max d), k d), velocity changing at <= a_max. The
 * square root brakes at exactly a_max; its infinite slope at d = 0 would
 * chatter in discrete time, so the last REF_D_LIN_M go linearly, k =
 * sqrt(2 a_max / REF_D_LIN_M) (the two meet there). */
static void ref_waypoint(controller_t *c, const float target[3], float a_ff[3])
{
    const ctl_gains_t *g = &c->g;
    float dt = g->dt_s, d[3], dist;
    for (int k = 0; k < 3; k++) d[k] = target[k] - c->ref_p[k];
    dist = vec3_norm_f(d);
    float v_des[3] = {0.0f, 0.0f, 0.0f};
    if (dist > 1e-6f) {
        /* speed along the line: k d near the target (no root needed there) */
        float sp = c->ref_k_lin * dist;
        if (dist > REF_D_LIN_M) sp = fm_sqrtf(2.0f * g->a_ref_max_m_s2 * dist);
        if (sp > g->v_ref_max_m_s) sp = g->v_ref_max_m_s;
        float sp_per_m = sp / dist;
        for (int k = 0; k < 3; k++) v_des[k] = sp_per_m * d[k];
        /* descend no faster than v_ref_down: a vehicle sinking into its own
         * downwash, or lagging its reference, should not meet the floor fast */
        if (v_des[2] < -g->v_ref_down_max_m_s) {
            float sc = -g->v_ref_down_max_m_s / v_des[2];
            for (int k = 0; k < 3; k++) v_des[k] *= sc;
        }
    }
    float dv[3];
    dv[0] = v_des[0] - c->ref_v[0]; dv[1] = v_des[1] - c->ref_v[1]; dv[2] = v_des[2] - c->ref_v[2];
    vec3_limit_norm(dv, g->a_ref_max_m_s2 * dt);
    for (int k = 0; k < 3; k++) {
        c->ref_v[k] += dv[k];
        c->ref_p[k] += c->ref_v[k] * dt;
        a_ff[k] = dv[k] * c->inv_dt;
    }
}

void ctl_step(controller_t *c, const ctl_cmd_t *cmd, const ctl_state_t *s, const ctl_feedback_t *fb,
              ctl_out_t *out)
{
    const ctl_gains_t *g = &c->g;
    const ctl_actuation_t *act = &c->act;
    float dt = g->dt_s, m = g->mass_kg;
    if (cmd->mode == CTL_IDLE) { /* flying, every field of *out is written at the end */
        memset(out, 0, sizeof *out);
        memcpy(out->q_d, s->q_bw, sizeof out->q_d);
        c->last_mode = CTL_IDLE;
        return;
    }
    float r[3][3], u_b[3] = {act->thrust_axis_b[0], act->thrust_axis_b[1], act->thrust_axis_b[2]};
    quat_to_rotm_f(s->q_bw, r);

    /* airborne: climbed off the take-off height (or pushing hard without position) */
    if (!c->airborne) {
        float t_pred = vec3_dot_f(fb->force_pred_b_n, u_b);
        if ((s->pos_ok && s->p_w_m[2] > c->z_takeoff_m + 0.15f) || t_pred > 1.3f * m * G_F) c->airborne = 1;
    }
    float iw[3], wxiw[3]; /* angular momentum I w and w x I w (observer and torque law) */
    inertia_mul(c, s->w_b_rad_s, iw);
    vec3_cross_f(s->w_b_rad_s, iw, wxiw);
    dob_update(c, s, fb, iw, wxiw);
    float d_w[3];
    mat3_mul_vec_f(r, c->dob_f_b, d_w);

    int full = act->force_rank >= 3;
    int position_like = cmd->mode == CTL_POSITION || cmd->mode == CTL_LAND || cmd->mode == CTL_LAND_BLIND;
    float f_w[3] = {0.0f, 0.0f, 0.0f};
    uint8_t force_unmet = fb->unmet_axes & 0x07u, torque_unmet = fb->unmet_axes & 0x38u;

    if (cmd->mode == CTL_POSITION || cmd->mode == CTL_LAND) {
        float a_ref[3] = {0.0f, 0.0f, 0.0f};
        if (!c->ref_init || c->last_mode == CTL_IDLE || c->last_mode == CTL_ATTITUDE ||
            c->last_mode == CTL_RATE || c->last_mode == CTL_LAND_BLIND) {
            memcpy(c->ref_p, s->p_w_m, sizeof c->ref_p);
            memcpy(c->ref_v, s->v_w_m_s, sizeof c->ref_v);
            c->ref_init = 1;
        }
        if (cmd->mode == CTL_LAND) {
            c->a_prev_valid = 0;
            if (c->last_mode != CTL_LAND) c->land_z_m = c->ref_p[2];
            c->land_z_m -= g->v_land_m_s * dt;
            if (c->land_z_m < s->p_w_m[2] - 1.0f) c->land_z_m = s->p_w_m[2] - 1.0f;
            c->ref_p[2] = c->land_z_m;
            c->ref_v[0] = c->ref_v[1] = 0.0f;
            c->ref_v[2] = -g->v_land_m_s;
        } else if (cmd->waypoint) {
            ref_waypoint(c, cmd->p_w_m, a_ref);
            c->a_prev_valid = 0;
        } else {
            memcpy(c->ref_p, cmd->p_w_m, sizeof c->ref_p);
            memcpy(c->ref_v, cmd->v_w_m_s, sizeof c->ref_v);
            memcpy(a_ref, cmd->a_w_m_s2, sizeof a_ref);
            /* a frame that tilts to push reaches a new acceleration only as
             * fast as its attitude loop, which lags by about K_w/K_R: lead the
             * feed-forward by that much with the setpoint's jerk */
            if (!full && c->a_prev_valid) {
                float lead = g->k_rate[0] / g->k_att[0];
                for (int k = 0; k < 3; k++) {
                    float da = fm_clamp_symf(lead * (cmd->a_w_m_s2[k] - c->a_prev[k]) / dt, g->a_xy_max_m_s2);
                    a_ref[k] += da;
                }
            }
            memcpy(c->a_prev, cmd->a_w_m_s2, sizeof c->a_prev);
            c->a_prev_valid = 1;
        }
        float a[3];
        int clipped = 0;
        for (int k = 0; k < 3; k++) {
            float ep = s->p_w_m[k] - c->ref_p[k], ev = s->v_w_m_s[k] - c->ref_v[k];
            a[k] = a_ref[k] - g->k_pos[k] * ep - g->k_vel[k] * ev - c->pos_int[k];
        }
        float ah2 = a[0] * a[0] + a[1] * a[1];
        if (ah2 > g->a_xy_max_m_s2 * g->a_xy_max_m_s2) {
            float sc = g->a_xy_max_m_s2 / fm_sqrtf(ah2);
            a[0] *= sc; a[1] *= sc;
            clipped = 1;
        }
        if (a[2] > g->a_up_max_m_s2) { a[2] = g->a_up_max_m_s2; clipped = 1; }
        if (a[2] < -g->a_down_max_m_s2) { a[2] = -g->a_down_max_m_s2; clipped = 1; }
        if (c->airborne && !force_unmet && !clipped) {
            /* only near the reference: the integral trims a steady bias; a
             * step's transient would wind it up into a slow overshoot */
            for (int k = 0; k < 3; k++) {
                float ep = s->p_w_m[k] - c->ref_p[k];
                if (__builtin_fabsf(ep) > g->pos_int_band_m) continue; /* (vabs: a compare only) */
                c->pos_int[k] = fm_clamp_symf(c->pos_int[k] + dt * g->k_pos_i[k] * ep, g->pos_int_max_m_s2);
            }
        }
        f_w[0] = m * a[0] - d_w[0]; f_w[1] = m * a[1] - d_w[1]; f_w[2] = m * a[2] - d_w[2];
        f_w[2] += m * G_F;
    } else if (cmd->mode == CTL_LAND_BLIND) {
        /* no position: level, descend at v_land on the dead-reckoned vertical speed */
        float az = -g->k_vel[2] * (s->v_w_m_s[2] + g->v_land_m_s);
        az = fm_clampf(az, -g->a_down_max_m_s2, g->a_up_max_m_s2);
        f_w[2] = m * (az + G_F) - d_w[2];
    }

    /* the attitude to turn to and the body force to ask for */
    float q_d[4], f_b[3] = {0.0f, 0.0f, 0.0f};
    if (position_like) {
        float f_rb[3];
        mat3_tmul_vec_f(r, f_w, f_rb);
        /* the heading quaternion (one call site: flash is tight) */
        float q_y[4];
        int hold_q = full && cmd->use_q && cmd->mode == CTL_POSITION;
        if (!hold_q) yaw_quat(c, cmd->yaw_rad, q_y);
        if (full) {
            memcpy(q_d, hold_q ? cmd->q_bw : q_y, sizeof q_d);
            memcpy(f_b, f_rb, sizeof f_b);
        } else {
            /* Lee et al.: thrust axis b3 along F^w (tilt limited); the wanted
             * attitude turns to the heading, then tilts the shortest way to b3:
             * q_d = arc(e3 -> b3) (x) yaw (x) q0^*, where q0 takes e3 to u, so
             * R(q_d) u = b3 */
            float b3[3] = {f_w[0], f_w[1], f_w[2]};
            float n = vec3_norm_f(b3);
            if (!(n > 1e-3f * m * G_F)) { b3[0] = 0.0f; b3[1] = 0.0f; b3[2] = 1.0f; n = 1.0f; }
            float inv_n = 1.0f / n;
            for (int k = 0; k < 3; k++) b3[k] *= inv_n;
            if (b3[2] < c->cos_tilt_max) {
                float h = fm_sqrtf(b3[0] * b3[0] + b3[1] * b3[1]);
                if (h > 1e-6f) {
                    float sc = c->sin_tilt_max / h;
                    b3[0] *= sc; b3[1] *= sc;
                } else {
                    b3[0] = 0.0f; b3[1] = 0.0f;
                }
                b3[2] = c->cos_tilt_max;
            }
            float q_arc[4] = {1.0f + b3[2], -b3[1], b3[0], 0.0f}, q_t[4];
            quat_normalize_f(q_arc);
            /* q_arc (x) q_y with q_arc = (a0, a1, a2, 0), q_y = (cy, 0, 0, sy) */
            q_t[0] = q_arc[0] * q_y[0];
            q_t[1] = q_arc[1] * q_y[0] + q_arc[2] * q_y[3];
            q_t[2] = q_arc[2] * q_y[0] - q_arc[1] * q_y[3];
            q_t[3] = q_arc[0] * q_y[3];
            if (c->u_is_e3) memcpy(q_d, q_t, sizeof q_d);
            else quat_mul_f(q_t, c->q0c, q_d);
            /* the reachable part of R^T F^w: its projection on the force basis */
            for (int i = 0; i < act->force_rank; i++) {
                const float *b = act->force_basis_b[i];
                float p = vec3_dot_f(b, f_rb);
                f_b[0] += p * b[0]; f_b[1] += p * b[1]; f_b[2] += p * b[2];
            }
            float t = vec3_dot_f(f_b, u_b), t_min = c->airborne ? g->thrust_min_frac * m * G_F : 0.0f;
            if (t < t_min)
                for (int k = 0; k < 3; k++) f_b[k] += (t_min - t) * u_b[k];
        }
    } else {
        /* stick modes: thrust along u from the throttle */
        float t = fm_clampf(cmd->throttle, 0.0f, 1.0f) * act->thrust_max_n;
        for (int k = 0; k < 3; k++) f_b[k] = t * u_b[k];
        mat3_mul_vec_f(r, f_b, f_w);
        if (cmd->mode == CTL_ATTITUDE) memcpy(q_d, cmd->q_bw, sizeof q_d);
        else memcpy(q_d, s->q_bw, sizeof q_d);
    }
    quat_normalize_f(q_d);

    /* attitude error, tilt about axes normal to u, heading about u: the
     * swing-twist split qe = q_red (x) q_yaw about u. With qe = (w, v) and
     * p = v . u, s = sqrt(w^2 + p^2): q_yaw = (w, p u) / s and
     * q_red = (s^2, w (v - p u) - p v x u) / s, whose axis is normal to u, so
     * it is the shortest arc from u to R(qe) u. Only a half turn about an axis
     * normal to u (s = 0) needs the arc itself. */
    float qc[4], qe[4];
    quat_conj_f(s->q_bw, qc);
    quat_mul_f(qc, q_d, qe);
    if (qe[0] < 0.0f) { qe[0] = -qe[0]; qe[1] = -qe[1]; qe[2] = -qe[2]; qe[3] = -qe[3]; }
    const int e3 = c->u_is_e3; /* u = body z: dot products with u are one component */
    float pu = e3 ? qe[3] : vec3_dot_f(&qe[1], u_b), s2 = qe[0] * qe[0] + pu * pu;
    float e_tilt[3], yaw_along, tilt_sin;
    if (e3 && s2 > 1e-12f) {
        /* the same with u = e3: v x u = (v_y, -v_x, 0), the tilt axis has no
         * z part (the general form gives a signed zero there) */
        float inv_s = 1.0f / fm_sqrtf(s2);
        float rx = (qe[0] * qe[1] - pu * qe[2]) * inv_s, ry = (qe[0] * qe[2] + pu * qe[1]) * inv_s;
        e_tilt[0] = 2.0f * rx; e_tilt[1] = 2.0f * ry; e_tilt[2] = 0.0f;
        yaw_along = cmd->heading_free ? 0.0f : 2.0f * (pu * inv_s);
        tilt_sin = fm_sqrtf(rx * rx + ry * ry);
    } else {
        float q_red[4], q_yaw[4];
        if (s2 > 1e-12f) {
            float inv_s = 1.0f / fm_sqrtf(s2);
            q_red[0] = s2 * inv_s;
            q_yaw[0] = qe[0] * inv_s;
            float vxu[3];
            vec3_cross_f(&qe[1], u_b, vxu);
            for (int k = 0; k < 3; k++) {
                q_red[1 + k] = (qe[0] * (qe[1 + k] - pu * u_b[k]) - pu * vxu[k]) * inv_s;
                q_yaw[1 + k] = pu * inv_s * u_b[k];
            }
        } else {
            float ut[3], q_redc[4];
            quat_rotate_f(qe, u_b, ut);
            quat_arc(u_b, ut, q_red);
            quat_conj_f(q_red, q_redc);
            quat_mul_f(q_redc, qe, q_yaw);
            if (q_yaw[0] < 0.0f) { q_yaw[1] = -q_yaw[1]; q_yaw[2] = -q_yaw[2]; q_yaw[3] = -q_yaw[3]; }
        }
        for (int k = 0; k < 3; k++) e_tilt[k] = 2.0f * q_red[1 + k];
        yaw_along = cmd->heading_free ? 0.0f : 2.0f * (e3 ? q_yaw[3] : vec3_dot_f(&q_yaw[1], u_b));
        tilt_sin = vec3_norm_f(&q_red[1]);
    }
    /* (fm_asinf clamps its argument to [-1, 1]; a norm is never below 0) */
    out->att_err_rad = 2.0f * fm_asinf(full ? vec3_norm_f(&qe[1]) : tilt_sin);

    /* wanted angular acceleration: body axes x, y take the tilt gains, u the heading gain */
    float alpha[3], w_d[3] = {0.0f, 0.0f, 0.0f};
    if (cmd->mode == CTL_RATE) {
        for (int k = 0; k < 3; k++)
            w_d[k] = fm_clamp_symf(cmd->rate_b_rad_s[k], g->rate_max_rad_s);
    }
    float w_err[3];
    for (int k = 0; k < 3; k++) w_err[k] = w_d[k] - s->w_b_rad_s[k];
    int att = cmd->mode != CTL_RATE;
    float e_i[3]; /* K_I e_R */
    if (e3) {
        /* the general law below with u = e3 written out (its terms times the
         * zero components of u are signed zeros) */
        float e_r[3] = {0.0f, 0.0f, 0.0f};
        if (att) {
            e_r[0] = g->k_att[0] * e_tilt[0];
            e_r[1] = g->k_att[0] * e_tilt[1];
            e_r[2] = g->k_att[2] * yaw_along;
        }
        alpha[0] = e_r[0] + g->k_rate[0] * w_err[0] + c->att_int[0];
        alpha[1] = e_r[1] + g->k_rate[0] * w_err[1] + c->att_int[1];
        alpha[2] = e_r[2] + g->k_rate[2] * w_err[2] + c->att_int[2];
        e_i[0] = g->k_att_i[0] * e_tilt[0];
        e_i[1] = g->k_att_i[0] * e_tilt[1];
        e_i[2] = g->k_att_i[2] * yaw_along;
    } else {
        float w_err_u = vec3_dot_f(w_err, u_b);
        for (int k = 0; k < 3; k++) {
            float e_r = 0.0f;
            if (att) e_r = g->k_att[0] * e_tilt[k] + g->k_att[2] * yaw_along * u_b[k];
            float w_perp = w_err[k] - w_err_u * u_b[k];
            alpha[k] = e_r + g->k_rate[0] * w_perp + g->k_rate[2] * w_err_u * u_b[k] + c->att_int[k];
            e_i[k] = g->k_att_i[0] * e_tilt[k] + g->k_att_i[2] * yaw_along * u_b[k];
        }
    }
    if (c->airborne && !torque_unmet && att) {
        for (int k = 0; k < 3; k++)
            c->att_int[k] = fm_clamp_symf(c->att_int[k] + dt * e_i[k], g->att_int_max_rad_s2);
    }
    float tau[3];
    inertia_mul(c, alpha, tau);
    out->torque_b_nm[0] = tau[0] + (wxiw[0] - c->dob_tau_b[0]);
    out->torque_b_nm[1] = tau[1] + (wxiw[1] - c->dob_tau_b[1]);
    out->torque_b_nm[2] = tau[2] + (wxiw[2] - c->dob_tau_b[2]);

    memcpy(out->force_b_n, f_b, sizeof f_b);
    memcpy(out->q_d, q_d, sizeof q_d);
    memcpy(out->ref_p_w_m, c->ref_p, sizeof c->ref_p);
    memcpy(out->ref_v_w_m_s, c->ref_v, sizeof c->ref_v);
    memcpy(out->f_w_n, f_w, sizeof f_w);
    c->last_mode = cmd->mode;
}

int ctl_is_airborne(const controller_t *c) { return c->airborne; }

void ctl_disturbance(const controller_t *c, float force_b_n[3], float torque_b_nm[3])
{
    memcpy(force_b_n, c->dob_f_b, 3 * sizeof(float));
    memcpy(torque_b_nm, c->dob_tau_b, 3 * sizeof(float));
}
