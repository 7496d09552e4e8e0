/* firmware/controller.c - geometric position/attitude control for any rotor
 * geometry (controller.h). Float only. ctl_step runs seven steps in order:
 *
 *  1. airborne detection: off the take-off height, or pushing hard without
 *     position; the integrals and the disturbance observer wait for it
 *     (ground contact is not a disturbance to fight).
 *  2. disturbance observer: the rotor-speed observer's predicted wrench W
 *     against what the vehicle measurably does: d_f = LPF(m f_meas - F_pred)
 *     (accelerometer), d_tau from the momentum observer
 *     r = K_o (I w - int(tau_pred - w x I w + r)) (no differentiated gyro).
 *  3. reference: a setpoint (with a jerk lead for frames that tilt to push),
 *     a waypoint approached at v_ref_max / a_ref_max, or the landing descent.
 *  4. position law (world): a = a_ref - K_p e_p - K_v e_v - K_i int(e_p),
 *     limited; wanted force F^w = m (a - g^w) - d^w.
 *  5. attitude target, from the mixer's report of what the airframe can push:
 *     force rank 3 (fully actuated): keep the commanded attitude, push along
 *     F^b = R^T F^w; force rank < 3: turn the thrust axis u^b toward F^w
 *     (Lee, Leok, McClamroch, "Geometric tracking control of a quadrotor UAV
 *     on SE(3)", CDC 2010, Eq. 12-15: b3_d = F/|F|, b1_d from the heading)
 *     and push with the projection of R^T F^w on the reachable directions.
 *  6. tilt/heading split of the attitude error q_e = q^* (x) q_d into a tilt
 *     normal to u and a turn about u (Brescianini, D'Andrea, "Tilt-
 *     prioritized quadrocopter attitude control", IEEE TCST 2020, Sec. III),
 *     so a weak yaw never costs tilt.
 *  7. torque law: tau = I (K_R e_R + K_w (w_d - w) + K_I int e_R) + w x I w
 *     - d_tau, with the gyroscopic term of Euler's equation (seed Eq. 3,
 *     row 4); gains about u from the heading axis, normal to u from the tilt
 *     axis.
 * Integrals stop while the mixer reports the corresponding wrench axes unmet
 * (saturated): conditional integration. */
#include <string.h>
#include "firmware/controller.h"
#include "model/config.h"
#include "model/model.h"

#define G_F ((float)AR_GRAVITY_M_S2)
/* the three-component loops of a period, unrolled: tests/bench/fc_m4 octo
 * worst 8,074 -> 7,778 M4 instructions (goal <= 8,000) */
#define UNROLL3 _Pragma("GCC unroll 3")
#define REF_D_LIN_M 0.02f /* waypoint reference: linear last stretch (ref_waypoint) */

/* the attitude error split about the thrust axis (att_error_split) */
typedef struct {
    float tilt[3];               /* 2 vec(q_red): the tilt normal to u, rad (small angles) */
    float heading;               /* 2 sin(half the turn about u); 0 with a free heading */
    float tilt_sin_half;         /* sin of half the tilt angle */
} att_err_t;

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

/* I v; a diagonal inertia (the usual symmetric airframe) skips the products
 * with its zero off-diagonal terms (they add signed zeros only) */
static inline void inertia_mul(const controller_t *c, const float v[3], float out[3])
{
    const float (*in)[3] = c->g.inertia;
    if (c->k.inertia_diag) {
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
    quat_arc(e3, u, c->k.q0c);
    quat_conj_f(c->k.q0c, c->k.q0c);
    quat_mul_f(c->tgt.q_y, c->k.q0c, c->tgt.q_y_q0c);
}

void ctl_init(controller_t *c, const ctl_gains_t *g, const ctl_actuation_t *act)
{
    *c = (controller_t){.g = *g, .tgt = {.yaw_rad = 0.0f, .q_y = {1.0f, 0.0f, 0.0f, 0.0f}}};
    ctl_set_actuation(c, act);
    ctl_consts_t *k = &c->k;
    fm_sincosf(g->tilt_max_rad, &k->sin_tilt_max, &k->cos_tilt_max);
    k->ref_k_lin = fm_sqrtf(2.0f * g->a_ref_max_m_s2 / REF_D_LIN_M);
    k->inv_dt = g->dt_s > 0.0f ? 1.0f / g->dt_s : 0.0f;
    k->dob_force_a = fm_clampf(g->dob_force_rad_s * g->dt_s, 0.0f, 1.0f);
    k->inertia_diag = 1;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            if (i != j && g->inertia[i][j] != 0.0f) k->inertia_diag = 0;
    c->ref.last_mode = CTL_IDLE;
}

void ctl_reset(controller_t *c, const ctl_state_t *s)
{
    c->air = (ctl_airborne_t){.airborne = 0, .z_takeoff_m = s->p_w_m[2]};
    c->dob = (ctl_dob_t){0};
    c->pos = (ctl_pos_t){0};
    c->att = (ctl_torque_t){0};
    c->ref = (ctl_ref_t){.init = 1, .land_z_m = s->p_w_m[2], .last_mode = CTL_IDLE};
    memcpy(c->ref.p_w_m, s->p_w_m, sizeof c->ref.p_w_m);
}

/* 1. airborne: climbed off the take-off height (or pushing hard without position) */
static void airborne_update(controller_t *c, const ctl_state_t *s, const ctl_feedback_t *fb, const float u_b[3])
{
    ctl_airborne_t *air = &c->air;
    if (air->airborne) return;
    float t_pred = vec3_dot_f(fb->force_pred_b_n, u_b);
    if ((s->pos_ok && s->p_w_m[2] > air->z_takeoff_m + 0.15f) || t_pred > 1.3f * c->g.mass_kg * G_F)
        air->airborne = 1;
}

/* 2. disturbance observer: force by low-passing the unexplained specific
 * force, torque by the momentum observer. h = I w and w x h are the caller's
 * (the torque law needs them too). */
static void dob_update(controller_t *c, const ctl_state_t *s, const ctl_feedback_t *fb, const float h[3],
                       const float wxh[3])
{
    const ctl_gains_t *g = &c->g;
    ctl_dob_t *d = &c->dob;
    if (!c->air.airborne) {
        *d = (ctl_dob_t){0};
        memcpy(d->mom_s, h, sizeof d->mom_s);
        return;
    }
    float a = c->k.dob_force_a;
    UNROLL3 for (int k = 0; k < 3; k++) {
        float unexplained = g->mass_kg * s->f_b_m_s2[k] - fb->force_pred_b_n[k];
        d->f_b_n[k] += a * (unexplained - d->f_b_n[k]);
    }
    vec3_limit_norm(d->f_b_n, g->dob_force_max_n);
    UNROLL3 for (int k = 0; k < 3; k++) {
        d->mom_s[k] += g->dt_s * (fb->torque_pred_b_nm[k] - wxh[k] + d->tau_b_nm[k]);
        d->tau_b_nm[k] = fm_clamp_symf(g->dob_torque_rad_s * (h[k] - d->mom_s[k]), g->dob_torque_max_nm);
    }
}

/* 3a. the waypoint reference: approach the target along the straight line
 * at speed min(v_max, sqrt(2 a_max d), k d), velocity changing at <= a_max.
 * The square root brakes at exactly a_max; its infinite slope at d = 0 would
 * chatter in discrete time, so the last REF_D_LIN_M go linearly, k =
 * sqrt(2 a_max / REF_D_LIN_M) (the two meet there). */
static void ref_waypoint(controller_t *c, const float target[3], float a_ff[3])
{
    const ctl_gains_t *g = &c->g;
    ctl_ref_t *ref = &c->ref;
    float dt = g->dt_s, d[3], dist;
    for (int k = 0; k < 3; k++) d[k] = target[k] - ref->p_w_m[k];
    dist = vec3_norm_f(d);
    float v_des[3] = {0.0f, 0.0f, 0.0f};
    if (dist > 1e-6f) {
        /* speed along the line: k d near the target (no root needed there) */
        float sp = c->k.ref_k_lin * dist;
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
    for (int k = 0; k < 3; k++) dv[k] = v_des[k] - ref->v_w_m_s[k];
    vec3_limit_norm(dv, g->a_ref_max_m_s2 * dt);
    for (int k = 0; k < 3; k++) {
        ref->v_w_m_s[k] += dv[k];
        ref->p_w_m[k] += ref->v_w_m_s[k] * dt;
        a_ff[k] = dv[k] * c->k.inv_dt;
    }
}

/* 3. the reference (CTL_POSITION, CTL_LAND) and its acceleration feed-forward */
static void ref_update(controller_t *c, const ctl_cmd_t *cmd, const ctl_state_t *s, float a_ref[3])
{
    const ctl_gains_t *g = &c->g;
    ctl_ref_t *ref = &c->ref;
    float dt = g->dt_s;
    a_ref[0] = a_ref[1] = a_ref[2] = 0.0f;
    ctl_mode_t last = ref->last_mode;
    if (!ref->init || last == CTL_IDLE || last == CTL_ATTITUDE || last == CTL_RATE || last == CTL_LAND_BLIND) {
        memcpy(ref->p_w_m, s->p_w_m, sizeof ref->p_w_m);
        memcpy(ref->v_w_m_s, s->v_w_m_s, sizeof ref->v_w_m_s);
        ref->init = 1;
    }
    if (cmd->mode == CTL_LAND) {
        ref->a_prev_valid = 0;
        if (last != CTL_LAND) ref->land_z_m = ref->p_w_m[2];
        ref->land_z_m -= g->v_land_m_s * dt;
        if (ref->land_z_m < s->p_w_m[2] - 1.0f) ref->land_z_m = s->p_w_m[2] - 1.0f;
        ref->p_w_m[2] = ref->land_z_m;
        ref->v_w_m_s[0] = ref->v_w_m_s[1] = 0.0f;
        ref->v_w_m_s[2] = -g->v_land_m_s;
    } else if (cmd->waypoint) {
        ref_waypoint(c, cmd->p_w_m, a_ref);
        ref->a_prev_valid = 0;
    } else {
        memcpy(ref->p_w_m, cmd->p_w_m, sizeof ref->p_w_m);
        memcpy(ref->v_w_m_s, cmd->v_w_m_s, sizeof ref->v_w_m_s);
        memcpy(a_ref, cmd->a_w_m_s2, 3 * sizeof *a_ref);
        /* a frame that tilts to push reaches a new acceleration only as fast
         * as its attitude loop, which lags by about K_w/K_R: lead the
         * feed-forward by that much with the setpoint's jerk */
        if (c->act.force_rank < 3 && ref->a_prev_valid) {
            float lead = g->k_rate[0] / g->k_att[0];
            for (int k = 0; k < 3; k++)
                a_ref[k] += fm_clamp_symf(lead * (cmd->a_w_m_s2[k] - ref->a_prev[k]) / dt, g->a_xy_max_m_s2);
        }
        memcpy(ref->a_prev, cmd->a_w_m_s2, sizeof ref->a_prev);
        ref->a_prev_valid = 1;
    }
}

/* 4. position law: the wanted world force for the reference (d_w: the force
 * disturbance in the world frame); its integral only near the reference,
 * airborne, unclipped and unsaturated */
static void position_law(controller_t *c, const ctl_state_t *s, const float a_ref[3], const float d_w[3],
                         int force_unmet, float f_w[3])
{
    const ctl_gains_t *g = &c->g;
    const float *ref_p = c->ref.p_w_m, *ref_v = c->ref.v_w_m_s;
    float *pos_int = c->pos.int_m_s2, a[3], m = g->mass_kg;
    int clipped = 0;
    UNROLL3 for (int k = 0; k < 3; k++) {
        float ep = s->p_w_m[k] - ref_p[k], ev = s->v_w_m_s[k] - ref_v[k];
        a[k] = a_ref[k] - g->k_pos[k] * ep - g->k_vel[k] * ev - pos_int[k];
    }
    float ah2 = a[0] * a[0] + a[1] * a[1];
    if (ah2 > g->a_xy_max_m_s2 * g->a_xy_max_m_s2) {
        float sc = g->a_xy_max_m_s2 / fm_sqrtf(ah2);
        a[0] *= sc; a[1] *= sc;
        clipped = 1;
    }
    if (a[2] > g->a_up_max_m_s2) { a[2] = g->a_up_max_m_s2; clipped = 1; }
    if (a[2] < -g->a_down_max_m_s2) { a[2] = -g->a_down_max_m_s2; clipped = 1; }
    if (c->air.airborne && !force_unmet && !clipped) {
        /* only near the reference: the integral trims a steady bias; a
         * step's transient would wind it up into a slow overshoot */
        UNROLL3 for (int k = 0; k < 3; k++) {
            float ep = s->p_w_m[k] - ref_p[k];
            if (__builtin_fabsf(ep) > g->pos_int_band_m) continue; /* (vabs: a compare only) */
            pos_int[k] = fm_clamp_symf(pos_int[k] + g->dt_s * g->k_pos_i[k] * ep, g->pos_int_max_m_s2);
        }
    }
    UNROLL3 for (int k = 0; k < 3; k++) f_w[k] = m * a[k] - d_w[k];
    f_w[2] += m * G_F;
}

/* 4'. CTL_LAND_BLIND, no position: level, descend at v_land on the
 * dead-reckoned vertical speed */
static void land_blind_law(const controller_t *c, const ctl_state_t *s, const float d_w[3], float f_w[3])
{
    const ctl_gains_t *g = &c->g;
    float az = -g->k_vel[2] * (s->v_w_m_s[2] + g->v_land_m_s);
    az = fm_clampf(az, -g->a_down_max_m_s2, g->a_up_max_m_s2);
    f_w[0] = f_w[1] = 0.0f;
    f_w[2] = g->mass_kg * (az + G_F) - d_w[2];
}

/* the heading quaternion q_y about the world vertical and q_y (x) q0^*,
 * worked out again only when the commanded heading changes (and the latter
 * by ctl_set_actuation) */
static const float *yaw_quat(controller_t *c, float yaw, int with_q0c)
{
    ctl_target_t *t = &c->tgt;
    if (yaw != t->yaw_rad) {
        float sn, cs;
        fm_sincosf(0.5f * yaw, &sn, &cs);
        t->yaw_rad = yaw;
        t->q_y[0] = cs; t->q_y[1] = 0.0f; t->q_y[2] = 0.0f; t->q_y[3] = sn;
        quat_mul_f(t->q_y, c->k.q0c, t->q_y_q0c);
    }
    return with_q0c ? t->q_y_q0c : t->q_y;
}

/* 5b. underactuated (Lee et al.): the thrust axis b3 along F^w, tilt
 * limited; the wanted attitude turns to the heading, then tilts the
 * shortest way to b3: q_d = arc(e3 -> b3) (x) yaw (x) q0^*, where q0 takes
 * e3 to u, so R(q_d) u = b3. The body force is the reachable part of f_rb =
 * R^T F^w (its projection on the force basis), with at least thrust_min
 * along u while airborne. */
static void target_underactuated(controller_t *c, const float f_w[3], const float f_rb[3], float yaw,
                                 float q_d[4], float f_b[3])
{
    const ctl_actuation_t *act = &c->act;
    const float *u_b = act->thrust_axis_b;
    float m = c->g.mass_kg, b3[3] = {f_w[0], f_w[1], f_w[2]};
    float n = vec3_norm_f(b3);
    if (!(n > 1e-3f * m * G_F)) { b3[0] = 0.0f; b3[1] = 0.0f; b3[2] = 1.0f; n = 1.0f; }
    float inv_n = 1.0f / n;
    for (int k = 0; k < 3; k++) b3[k] *= inv_n;
    if (b3[2] < c->k.cos_tilt_max) {
        float h = fm_sqrtf(b3[0] * b3[0] + b3[1] * b3[1]);
        if (h > 1e-6f) {
            float sc = c->k.sin_tilt_max / h;
            b3[0] *= sc; b3[1] *= sc;
        } else {
            b3[0] = 0.0f; b3[1] = 0.0f;
        }
        b3[2] = c->k.cos_tilt_max;
    }
    /* arc(e3 -> b3): (1 + b3_z, e3 x b3), normalised */
    float q_arc[4] = {1.0f + b3[2], -b3[1], b3[0], 0.0f};
    quat_normalize_f(q_arc);
    quat_mul_f(q_arc, yaw_quat(c, yaw, 1), q_d);
    f_b[0] = f_b[1] = f_b[2] = 0.0f;
    for (int i = 0; i < act->force_rank; i++) {
        const float *b = act->force_basis_b[i];
        float p = vec3_dot_f(b, f_rb);
        for (int k = 0; k < 3; k++) f_b[k] += p * b[k];
    }
    float t = vec3_dot_f(f_b, u_b), t_min = c->air.airborne ? c->g.thrust_min_frac * m * G_F : 0.0f;
    if (t < t_min)
        for (int k = 0; k < 3; k++) f_b[k] += (t_min - t) * u_b[k];
}

/* 5. the attitude to turn to (q_d) and the body force to ask for (f_b); the
 * stick modes push along u from the throttle and give f_w from it */
static void attitude_target(controller_t *c, const ctl_cmd_t *cmd, const ctl_state_t *s, const float r[3][3],
                            float f_w[3], float q_d[4], float f_b[3])
{
    const ctl_actuation_t *act = &c->act;
    int full = act->force_rank >= 3;
    if (cmd->mode == CTL_POSITION || cmd->mode == CTL_LAND || cmd->mode == CTL_LAND_BLIND) {
        float f_rb[3];
        mat3_tmul_vec_f(r, f_w, f_rb);
        if (full) {
            int hold_q = cmd->use_q && cmd->mode == CTL_POSITION;
            memcpy(q_d, hold_q ? cmd->q_bw : yaw_quat(c, cmd->yaw_rad, 0), 4 * sizeof *q_d);
            memcpy(f_b, f_rb, sizeof f_rb);
        } else {
            target_underactuated(c, f_w, f_rb, cmd->yaw_rad, q_d, f_b);
        }
    } else {
        float t = fm_clampf(cmd->throttle, 0.0f, 1.0f) * act->thrust_max_n;
        for (int k = 0; k < 3; k++) f_b[k] = t * act->thrust_axis_b[k];
        mat3_mul_vec_f(r, f_b, f_w);
        memcpy(q_d, cmd->mode == CTL_ATTITUDE ? cmd->q_bw : s->q_bw, 4 * sizeof *q_d);
    }
    quat_normalize_f(q_d);
}

/* 6. the attitude error qe = q^* (x) q_d split about the thrust axis u
 * (swing-twist): qe = q_red (x) q_yaw. With qe = (w, v), p = v . u and
 * s = sqrt(w^2 + p^2): q_yaw = (w, p u) / s and q_red = (s^2, w (v - p u) -
 * p v x u) / s, whose axis is normal to u, so it is the shortest arc from u
 * to R(qe) u. Only a half turn about an axis normal to u (s = 0) needs the
 * arc itself. Gives e_tilt = 2 vec(q_red), the heading error 2 vec(q_yaw) . u
 * = 2 p / s (0 with a free heading) and sin of half the tilt angle. */
static void att_error_split(const float qe[4], const float u[3], int heading_free, att_err_t *e)
{
    float q_red[4], twist; /* twist: sin of half the turn about u */
    float pu = vec3_dot_f(&qe[1], u), s2 = qe[0] * qe[0] + pu * pu;
    if (s2 > 1e-12f) {
        float inv_s = 1.0f / fm_sqrtf(s2), vxu[3];
        q_red[0] = s2 * inv_s;
        vec3_cross_f(&qe[1], u, vxu);
        UNROLL3 for (int k = 0; k < 3; k++)
            q_red[1 + k] = (qe[0] * (qe[1 + k] - pu * u[k]) - pu * vxu[k]) * inv_s;
        twist = pu * inv_s;
    } else {
        float ut[3], q_redc[4], q_yaw[4];
        quat_rotate_f(qe, u, ut);
        quat_arc(u, ut, q_red);
        quat_conj_f(q_red, q_redc);
        quat_mul_f(q_redc, qe, q_yaw);
        twist = vec3_dot_f(&q_yaw[1], u);
        if (q_yaw[0] < 0.0f) twist = -twist;
    }
    UNROLL3 for (int k = 0; k < 3; k++) e->tilt[k] = 2.0f * q_red[1 + k];
    e->heading = heading_free ? 0.0f : 2.0f * twist;
    e->tilt_sin_half = vec3_norm_f(&q_red[1]);
}

/* 7. the torque law: wanted angular acceleration with the tilt gains normal
 * to u and the heading gains about u, times I, plus w x I w less the torque
 * disturbance. The attitude terms (and the integral) are off in rate mode. */
static void torque_law(controller_t *c, const ctl_cmd_t *cmd, const ctl_state_t *s, const att_err_t *e,
                       const float wxiw[3], int torque_unmet, float torque[3])
{
    const ctl_gains_t *g = &c->g;
    const float *u = c->act.thrust_axis_b;
    float *att_int = c->att.int_rad_s2;
    float w_d[3] = {0.0f, 0.0f, 0.0f}, w_err[3], alpha[3], e_i[3];
    int att = cmd->mode != CTL_RATE;
    if (!att)
        for (int k = 0; k < 3; k++) w_d[k] = fm_clamp_symf(cmd->rate_b_rad_s[k], g->rate_max_rad_s);
    UNROLL3 for (int k = 0; k < 3; k++) w_err[k] = w_d[k] - s->w_b_rad_s[k];
    float w_err_u = vec3_dot_f(w_err, u);
    UNROLL3 for (int k = 0; k < 3; k++) {
        float e_r = 0.0f;
        if (att) e_r = g->k_att[0] * e->tilt[k] + g->k_att[2] * e->heading * u[k];
        float w_perp = w_err[k] - w_err_u * u[k];
        alpha[k] = e_r + g->k_rate[0] * w_perp + g->k_rate[2] * w_err_u * u[k] + att_int[k];
        e_i[k] = g->k_att_i[0] * e->tilt[k] + g->k_att_i[2] * e->heading * u[k];
    }
    if (c->air.airborne && !torque_unmet && att) {
        UNROLL3 for (int k = 0; k < 3; k++)
            att_int[k] = fm_clamp_symf(att_int[k] + g->dt_s * e_i[k], g->att_int_max_rad_s2);
    }
    float tau[3];
    inertia_mul(c, alpha, tau);
    UNROLL3 for (int k = 0; k < 3; k++) torque[k] = tau[k] + (wxiw[k] - c->dob.tau_b_nm[k]);
}

void ctl_step(controller_t *c, const ctl_cmd_t *cmd, const ctl_state_t *s, const ctl_feedback_t *fb,
              ctl_out_t *out)
{
    if (cmd->mode == CTL_IDLE) {
        *out = (ctl_out_t){0};
        memcpy(out->q_d, s->q_bw, sizeof out->q_d);
        c->ref.last_mode = CTL_IDLE;
        return;
    }
    const float *u_b = c->act.thrust_axis_b;
    float r[3][3];
    quat_to_rotm_f(s->q_bw, r);

    airborne_update(c, s, fb, u_b);
    float iw[3], wxiw[3]; /* angular momentum I w and w x I w (observer and torque law) */
    inertia_mul(c, s->w_b_rad_s, iw);
    vec3_cross_f(s->w_b_rad_s, iw, wxiw);
    dob_update(c, s, fb, iw, wxiw);

    float d_w[3], f_w[3] = {0.0f, 0.0f, 0.0f};
    mat3_mul_vec_f(r, c->dob.f_b_n, d_w);
    if (cmd->mode == CTL_POSITION || cmd->mode == CTL_LAND) {
        float a_ref[3];
        ref_update(c, cmd, s, a_ref);
        position_law(c, s, a_ref, d_w, fb->unmet_axes & 0x07u, f_w);
    } else if (cmd->mode == CTL_LAND_BLIND) {
        land_blind_law(c, s, d_w, f_w);
    }

    float q_d[4], f_b[3];
    attitude_target(c, cmd, s, r, f_w, q_d, f_b);

    float qc[4], qe[4];
    quat_conj_f(s->q_bw, qc);
    quat_mul_f(qc, q_d, qe);
    if (qe[0] < 0.0f) { qe[0] = -qe[0]; qe[1] = -qe[1]; qe[2] = -qe[2]; qe[3] = -qe[3]; }
    att_err_t e;
    att_error_split(qe, u_b, cmd->heading_free, &e);
    /* (fm_asinf clamps its argument to [-1, 1]; a norm is never below 0) */
    out->att_err_rad = 2.0f * fm_asinf(c->act.force_rank >= 3 ? vec3_norm_f(&qe[1]) : e.tilt_sin_half);

    torque_law(c, cmd, s, &e, wxiw, fb->unmet_axes & 0x38u, out->torque_b_nm);
    memcpy(out->force_b_n, f_b, sizeof f_b);
    memcpy(out->q_d, q_d, sizeof q_d);
    memcpy(out->ref_p_w_m, c->ref.p_w_m, sizeof out->ref_p_w_m);
    memcpy(out->ref_v_w_m_s, c->ref.v_w_m_s, sizeof out->ref_v_w_m_s);
    memcpy(out->f_w_n, f_w, sizeof f_w);
    c->ref.last_mode = cmd->mode;
}

int ctl_is_airborne(const controller_t *c) { return c->air.airborne; }

void ctl_disturbance(const controller_t *c, float force_b_n[3], float torque_b_nm[3])
{
    memcpy(force_b_n, c->dob.f_b_n, 3 * sizeof(float));
    memcpy(torque_b_nm, c->dob.tau_b_nm, 3 * sizeof(float));
}
