/* firmware/controller.h - position, attitude and rate control for any rotor
 * geometry, giving the wanted body wrench (force, torque) to the mixer.
 *
 * Position (world frame): a = a_ref - K_p e_p - K_v e_v - K_i int(e_p) (limited),
 * wanted world force F^w = m (a - g^w) - d^w, with d the force disturbance
 * estimate below. What the airframe can do with F^w comes from the mixer's
 * controllable-directions report (ctl_actuation_t):
 *  - force rank 3 (fully actuated): keep the commanded attitude, push along
 *    F^b = R^T F^w directly;
 *  - force rank < 3: turn the thrust axis u^b toward F^w (Lee, Leok,
 *    McClamroch, "Geometric tracking control of a quadrotor UAV on SE(3)",
 *    CDC 2010, Eq. 12-15: b3_d = F/|F|, b1_d from the heading, thrust
 *    F . R u), and push with the projection of R^T F^w on the reachable force
 *    directions.
 * Attitude: quaternion error q_e = q^* (x) q_d split into a tilt part and a
 * part about the thrust axis (Brescianini, D'Andrea, "Tilt-prioritized
 * quadrocopter attitude control", IEEE TCST 2020, Sec. III), so a weak yaw
 * never costs tilt; torque
 *   tau = I (K_R e_R + K_w (w_d - w) + K_I int e_R) + w x I w - d_tau
 * with the gyroscopic term w x I w of Euler's equation (seed Eq. 3, row 4).
 * Integrals stop while the mixer reports the corresponding wrench axes unmet
 * (saturated): conditional integration.
 * Disturbance observer: the rotor-speed observer's predicted actual wrench W
 * (model_wrench at the estimated rotor speeds) is compared with what the
 * vehicle measurably does: d_f = LPF(m f_meas - F_pred) (accelerometer),
 * d_tau from the momentum observer r = K_o (I w - int(tau_pred - w x I w + r))
 * (no differentiated gyro). The wanted wrench subtracts d. Off until the
 * vehicle is airborne (ground contact is not a disturbance to fight). */
#ifndef FIRMWARE_CONTROLLER_H
#define FIRMWARE_CONTROLLER_H

#include <stdint.h>

/* What the mixer says the airframe can push and turn (its controllable-
 * directions report, reduced to what the controller needs). */
typedef struct {
    int force_rank;              /* body force directions reachable with zero torque (0..3) */
    float force_basis_b[3][3];   /* orthonormal rows 0..force_rank-1 spanning them */
    int torque_rank;             /* torque directions reachable (3 for a flyable frame) */
    float thrust_axis_b[3];      /* u^b: main thrust direction (unit), e.g. +z on a flat frame */
    float thrust_max_n;          /* largest thrust along u^b (all rotors at their limit) */
    float lateral_max_n;         /* fully actuated: side force reachable while hovering (N) */
    float torque_margin_nm[3];   /* torque about each body axis reachable while hovering (N m) */
} ctl_actuation_t;

typedef struct {
    float dt_s;
    float mass_kg;
    float inertia[3][3];
    float k_pos[3], k_vel[3], k_pos_i[3];  /* 1/s^2, 1/s, 1/s^3 per world axis */
    float pos_int_max_m_s2;                /* |K_i int e| limit */
    float pos_int_band_m;                  /* integrate only while |e| is below this */
    float k_att[3], k_rate[3], k_att_i[3]; /* 1/s^2, 1/s, 1/s^3 per body axis (z: about u) */
    float att_int_max_rad_s2;
    float a_xy_max_m_s2;                   /* horizontal acceleration limit */
    float a_up_max_m_s2, a_down_max_m_s2;  /* vertical limits (down is a positive number) */
    float tilt_max_rad;                    /* underactuated: thrust axis vs up */
    float thrust_min_frac;                 /* minimum thrust, share of the weight, while flying */
    float v_ref_max_m_s, a_ref_max_m_s2;   /* waypoint reference generator */
    float v_ref_down_max_m_s;              /* its descent speed limit */
    float v_land_m_s;                      /* landing descent speed */
    float rate_max_rad_s;                  /* rate-mode stick limit */
    float dob_force_rad_s;                 /* force disturbance low-pass */
    float dob_torque_rad_s;                /* momentum observer gain */
    float dob_force_max_n, dob_torque_max_nm;
} ctl_gains_t;

typedef enum { CTL_POSITION = 0, CTL_ATTITUDE, CTL_RATE, CTL_LAND, CTL_LAND_BLIND, CTL_IDLE } ctl_mode_t;

typedef struct {
    ctl_mode_t mode;
    /* CTL_POSITION: a setpoint (p, v, a feed-forward) or a waypoint that the
     * reference generator approaches at v_ref_max / a_ref_max */
    int waypoint;
    float p_w_m[3], v_w_m_s[3], a_w_m_s2[3];
    float yaw_rad;               /* heading of the thrust frame (underactuated) */
    int heading_free;            /* 1: no heading error (the heading is let go: yaw keeps
                                    only its rate damping) */
    int use_q;                   /* fully actuated / attitude mode: hold q_bw below */
    float q_bw[4];
    /* CTL_ATTITUDE / CTL_RATE (stick style) */
    float rate_b_rad_s[3];
    float throttle;              /* [0, 1] of thrust_max along u */
} ctl_cmd_t;

/* The vehicle's state as the controller sees it. */
typedef struct {
    float q_bw[4];
    float w_b_rad_s[3];
    float p_w_m[3], v_w_m_s[3];
    float f_b_m_s2[3];           /* measured specific force (for the disturbance observer) */
    int pos_ok;
} ctl_state_t;

/* From the mixer / rotor observer, the previous period. */
typedef struct {
    float force_pred_b_n[3];     /* predicted actual wrench (observer speeds) */
    float torque_pred_b_nm[3];
    uint8_t unmet_axes;          /* bit k: axis k of (fx fy fz tx ty tz) saturated/unmet */
} ctl_feedback_t;

typedef struct {
    float force_b_n[3], torque_b_nm[3]; /* the wanted wrench */
    float q_d[4];                /* the attitude the controller turns toward */
    float att_err_rad;           /* angle between q and q_d (tilt part for underactuated) */
    float ref_p_w_m[3], ref_v_w_m_s[3]; /* the reference it tracks */
    float f_w_n[3];              /* the wanted world force */
} ctl_out_t;

typedef struct {
    ctl_gains_t g;
    ctl_actuation_t act;
    float q0c[4];                /* conjugate of the rotation taking e3 to u^b */
    int u_is_e3;                 /* the thrust axis is body +z (no q0 needed) */
    float cos_tilt_max, sin_tilt_max;
    float yaw_cached, cos_yaw, sin_yaw; /* heading of the last step and its cosine and sine */
    /* pos_int .. airborne: what ctl_reset zeroes, kept together (one memset) */
    float pos_int[3];            /* K_i int e_p, m/s^2, world */
    float att_int[3];            /* K_I int e_R, rad/s^2, body */
    float ref_v[3];              /* reference generator state (with ref_p) */
    float dob_f_b[3], dob_tau_b[3];
    int a_prev_valid;
    int airborne;
    float ref_p[3];
    float a_prev[3];             /* last setpoint acceleration (jerk lead) */
    int ref_init;
    float dob_mom_s[3];
    float z_takeoff_m;
    ctl_mode_t last_mode;
    float land_z_m;              /* descending setpoint while landing */
    /* per-airframe constants worked out once (ctl_init) */
    float ref_k_lin;             /* waypoint reference: sqrt(2 a_ref_max / REF_D_LIN_M), 1/s */
    float inv_dt;                /* 1 / dt_s */
    float dob_force_a;           /* force disturbance low-pass share per period */
    int inertia_diag;            /* g.inertia has zero off-diagonal terms (I w: 3 products) */
} controller_t;

void ctl_init(controller_t *c, const ctl_gains_t *g, const ctl_actuation_t *act);

/* A new actuation report in flight (the fc after a rotor failure): the
 * thrust axis and force directions change, integrals, reference and
 * disturbance estimates are kept. */
void ctl_set_actuation(controller_t *c, const ctl_actuation_t *act);

/* Forget integrals, reference and disturbance (on arming). */
void ctl_reset(controller_t *c, const ctl_state_t *s);

void ctl_step(controller_t *c, const ctl_cmd_t *cmd, const ctl_state_t *s, const ctl_feedback_t *fb,
              ctl_out_t *out);

/* Read-only views for the flight stack (fc.c): whether the controller
 * considers the vehicle airborne (its disturbance observer runs), and the
 * disturbance estimates it subtracts (body force N, torque N m). */
int ctl_is_airborne(const controller_t *c);
void ctl_disturbance(const controller_t *c, float force_b_n[3], float torque_b_nm[3]);

#endif
