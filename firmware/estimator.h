/* firmware/estimator.h - attitude, position and velocity from the IMU and an
 * external position sensor.
 *
 * Attitude: the explicit complementary filter with gyro-bias estimation of
 * Mahony, Hamel, Pflimlin, "Nonlinear complementary filters on the special
 * orthogonal group", IEEE TAC 53(5), 2008, Eq. 32-33:
 *   q' = 1/2 q (x) (0, w_gyro - b + k_P w_mes),  b' = -k_I w_mes,
 *   w_mes = v x v_hat, v = f/|f| (accelerometer), v_hat = R^T v0.
 * A multirotor's accelerometer reads mostly thrust/m along its thrust axis even
 * while it accelerates, so the reference v0 is not simply "up": while the
 * external position is fresh, v0 is the expected specific force
 * normalize(R f - b_w), with b_w the world-frame acceleration error the
 * position filter learned. A tilt error delta shows up there as
 * b_w ~ g e3 x delta, so this drives the tilt error out during manoeuvres
 * (the GPS-aided AHRS idea); without position, v0 = e3.
 * Heading: no magnetometer; an optional external heading (motion capture)
 * corrects yaw, and the gyro bias of all three axes is averaged while the
 * vehicle sits still and disarmed (start-up calibration).
 *
 * Position/velocity: per world axis a constant-gain observer with states
 * (p, v, b): p' = v, v' = a_meas - b, b' = 0, a_meas = R f + g^w, propagated at
 * the control rate and corrected by each external position sample (50-100 Hz).
 * The gains place the continuous observer's three poles at -omega_o:
 * l1 = 3 omega_o, l2 = 3 omega_o^2, l3 = omega_o^3. Each sample's innovation
 * y = p_meas - p is held for the T seconds until the next sample and fed in
 * at the control rate (l y per second), so the estimate never steps at the
 * sample rate (valid while omega_o T << 1).
 * Rates and gains: see fc_params (firmware/params.c). Float only, no libm. */
#ifndef FIRMWARE_ESTIMATOR_H
#define FIRMWARE_ESTIMATOR_H

#include <stdint.h>

typedef struct {
    float dt_s;              /* control (IMU) period */
    float kp_att_rad_s;      /* Mahony k_P */
    float ki_att_rad_s2;     /* Mahony k_I (gyro bias) */
    float k_yaw_1_s;         /* external heading correction gain */
    float omega_pos_rad_s;   /* position observer pole */
    float k_vel_meas;        /* share of an external velocity sample taken per update (0..1) */
    float calib_tau_s;       /* gyro-bias averaging time at rest */
    float ext_timeout_s;     /* external position older than this: not aided */
    float bias_max_rad_s;    /* gyro bias estimate limit */
    float acc_bias_max_m_s2; /* world acceleration-error estimate limit */
} est_gains_t;

/* The estimator's state. Its published estimate, which callers read and never
 * write: q_bw, w_b_rad_s, gyro_bias_rad_s, f_b_m_s2, p_w_m, v_w_m_s,
 * acc_err_w_m_s2, a_w_m_s2, att_init, have_pos (and est_pos_ok). The other
 * fields are its own working state. */
typedef struct {
    est_gains_t g;
    float q_bw[4];           /* attitude estimate, Hamilton [w,x,y,z] body to world */
    float gyro_bias_rad_s[3];
    float w_b_rad_s[3];      /* bias-corrected body rate of the last step */
    float f_b_m_s2[3];       /* last specific force (accelerometer) */
    float p_w_m[3], v_w_m_s[3];
    float acc_err_w_m_s2[3]; /* b_w: world acceleration error (accel bias, tilt error) */
    float a_w_m_s2[3];       /* last world acceleration estimate R f + g - b */
    float innov_m[3];        /* last position innovation, fed in over innov_left_s */
    float innov_left_s;
    float since_pos_s;       /* time since the last external position sample */
    float since_yaw_s;       /* time since the last external heading sample */
    int have_pos;            /* a position sample has ever arrived */
    int have_yaw;            /* a heading sample has ever arrived */
    int att_init;            /* attitude initialised from the accelerometer */
} estimator_t;

void est_init(estimator_t *e, const est_gains_t *g);

/* One IMU period: gyro (rad/s, body) and specific force (m/s^2, body).
 * still_calib != 0 when the caller knows the vehicle is disarmed and may be at
 * rest: the gyro bias then follows the averaged gyro (when it looks still). */
void est_predict(estimator_t *e, const float gyro_rad_s[3], const float accel_m_s2[3],
                 int still_calib);

/* An external position sample in the world frame, m. */
void est_update_pos(estimator_t *e, const float p_w_m[3]);
/* An external velocity sample in the world frame, m/s. */
void est_update_vel(estimator_t *e, const float v_w_m_s[3]);
/* An external heading sample (ZYX yaw), rad; one beyond 64 rad (ten turns)
 * is no heading and is ignored. */
void est_update_yaw(estimator_t *e, float yaw_rad);

/* The external position is fresh enough to aid the estimate. */
static inline int est_pos_ok(const estimator_t *e)
{
    return e->have_pos && e->since_pos_s <= e->g.ext_timeout_s;
}

/* ZYX yaw of a quaternion without libm beyond fm_atan2f. */
float est_yaw_of(const float q_bw[4]);

#endif
