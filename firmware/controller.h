/* firmware/controller.h - position, attitude and rate control for any rotor
 * geometry: each period, from the vehicle's state, the command and the
 * mixer's report of what the airframe can do, the wanted body wrench (force,
 * torque) for the mixer. The laws and their sources are in controller.c.
 *
 * Frames and units: world z up, body as DESIGN.md section 3, SI, q_bw the
 * Hamilton body-to-world quaternion [w, x, y, z]. Float only, no heap; all
 * state is in controller_t. */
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
    float yaw_rad;               /* heading, unless a fully actuated frame holds q_bw */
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

/* The controller's state, one record per step of ctl_step (controller.c);
 * the caller embeds it and reads it only through the fields noted here. */
typedef struct {
    int airborne;                /* 1 once off the ground (read by the fc: failure watch, telemetry) */
    float z_takeoff_m;           /* height at arming */
} ctl_airborne_t;

typedef struct {
    float f_b_n[3];              /* force disturbance estimate, body (telemetry) */
    float tau_b_nm[3];           /* torque disturbance estimate, body (telemetry) */
    float mom_s[3];              /* the momentum observer's integral, N m s */
} ctl_dob_t;

typedef struct {
    int init;                    /* p_w_m, v_w_m_s hold a reference */
    float p_w_m[3], v_w_m_s[3];  /* the reference tracked */
    float a_prev[3];             /* last setpoint acceleration (jerk lead) */
    int a_prev_valid;
    float land_z_m;              /* descending setpoint while landing */
    ctl_mode_t last_mode;        /* the previous step's mode */
} ctl_ref_t;

typedef struct {
    float int_m_s2[3];           /* K_i int e_p, world */
} ctl_pos_t;

typedef struct {
    float yaw_rad;               /* the heading q_y is for */
    float q_y[4];                /* heading quaternion about the world vertical */
    float q_y_q0c[4];            /* q_y (x) q0^* */
} ctl_target_t;

typedef struct {
    float int_rad_s2[3];         /* K_I int e_R, body */
} ctl_torque_t;

/* worked out from the gains and the actuation report (ctl_init, ctl_set_actuation) */
typedef struct {
    float q0c[4];                /* conjugate of the shortest rotation taking e3 to u^b */
    float cos_tilt_max, sin_tilt_max;
    float ref_k_lin;             /* waypoint reference's last-stretch gain, 1/s */
    float inv_dt;                /* 1 / dt_s */
    float dob_force_a;           /* force disturbance low-pass share per period */
    int inertia_diag;            /* g.inertia has zero off-diagonal terms */
} ctl_consts_t;

typedef struct {
    ctl_gains_t g;
    ctl_actuation_t act;         /* (read by the fc's tests) */
    ctl_consts_t k;
    ctl_airborne_t air;
    ctl_dob_t dob;
    ctl_ref_t ref;
    ctl_pos_t pos;
    ctl_target_t tgt;
    ctl_torque_t att;
} controller_t;

/* Take the gains and the actuation report; everything else starts at zero,
 * idle, on the ground. */
void ctl_init(controller_t *c, const ctl_gains_t *g, const ctl_actuation_t *act);

/* A new actuation report in flight (the fc after a rotor failure): the
 * thrust axis and force directions change; integrals, reference and
 * disturbance estimates are kept. act->thrust_axis_b is a unit vector. */
void ctl_set_actuation(controller_t *c, const ctl_actuation_t *act);

/* On arming: forget integrals, disturbance estimates and the airborne flag;
 * the reference starts at the state's position, at rest. */
void ctl_reset(controller_t *c, const ctl_state_t *s);

/* One period: every field of *out is written. CTL_IDLE gives a zero wrench
 * and changes no state but the mode. Integrals and the disturbance observer
 * run only while airborne; the integrals stop while the feedback reports
 * the corresponding wrench axes unmet. */
void ctl_step(controller_t *c, const ctl_cmd_t *cmd, const ctl_state_t *s, const ctl_feedback_t *fb,
              ctl_out_t *out);

/* Read-only views for the flight stack (fc.c): whether the controller
 * considers the vehicle airborne (its disturbance observer runs), and the
 * disturbance estimates it subtracts (body force N, torque N m). */
int ctl_is_airborne(const controller_t *c);
void ctl_disturbance(const controller_t *c, float force_b_n[3], float torque_b_nm[3]);

#endif
