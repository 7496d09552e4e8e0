/* tests/test_estimator.c - the attitude/position estimator (firmware/estimator.h)
 * fed synthetic IMU and position samples of known trajectories: a still
 * vehicle with a biased gyro, a constant rotation (analytic quaternion), a
 * constant acceleration with a biased accelerometer (analytic p, v), a
 * thrust-vectoring vehicle accelerating at a fixed tilt (what plain Mahony
 * gets wrong), external heading. Truth is computed in double here. */
#include <math.h>
#include <string.h>
#include "firmware/estimator.h"
#include "model/model.h"
#include "tests/harness.h"

#define G 9.80665
#define M_PI 3.14159265358979323846
#define DT 0.001

static est_gains_t gains(void)
{
    est_gains_t g;
    memset(&g, 0, sizeof g);
    g.dt_s = (float)DT;
    g.kp_att_rad_s = 0.5f;
    g.ki_att_rad_s2 = 0.02f;
    g.k_yaw_1_s = 0.5f;
    g.omega_pos_rad_s = 3.0f;
    g.k_vel_meas = 0.1f;
    g.calib_tau_s = 1.0f;
    g.ext_timeout_s = 0.3f;
    g.bias_max_rad_s = 0.2f;
    g.acc_bias_max_m_s2 = 3.0f;
    return g;
}

/* specific force in body axes of a vehicle with attitude q and world acceleration a */
static void specific_force(const double q[4], const double a_w[3], float f_b[3])
{
    double fw[3] = {a_w[0], a_w[1], a_w[2] + G}, fb[3];
    quat_rotate_inv_d(q, fw, fb);
    for (int k = 0; k < 3; k++) f_b[k] = (float)fb[k];
}

static double angle_to(const float qe[4], const double qt[4])
{
    double d = fabs(qe[0] * qt[0] + qe[1] * qt[1] + qe[2] * qt[2] + qe[3] * qt[3]);
    return 2.0 * acos(d > 1.0 ? 1.0 : d);
}

/* tilt error: angle between the estimated and true "up" seen from the body,
 * R^T e3 (the observable part; the heading is not) */
static double tilt_error(const float qe[4], const double qt[4])
{
    double qed[4] = {qe[0], qe[1], qe[2], qe[3]}, z[3] = {0, 0, 1}, a[3], b[3];
    quat_rotate_inv_d(qed, z, a);
    quat_rotate_inv_d(qt, z, b);
    double c = vec3_dot_d(a, b) / (vec3_norm_d(a) * vec3_norm_d(b));
    return acos(c > 1.0 ? 1.0 : c);
}

static void quat_rpy(double roll, double pitch, double yaw, double q[4])
{
    /* q = qz(yaw) qy(pitch) qx(roll) */
    double qx[4] = {cos(roll / 2), sin(roll / 2), 0, 0}, qy[4] = {cos(pitch / 2), 0, sin(pitch / 2), 0};
    double qz[4] = {cos(yaw / 2), 0, 0, sin(yaw / 2)}, t[4];
    quat_mul_d(qz, qy, t);
    quat_mul_d(t, qx, q);
}

TEST(still_tilted_vehicle_learns_x_y_gyro_bias_in_flight_mode)
{
    est_gains_t g = gains();
    estimator_t e;
    est_init(&e, &g);
    double q[4], zero[3] = {0, 0, 0};
    quat_rpy(10.0 * M_PI / 180, -5.0 * M_PI / 180, 0.3, q);
    float f[3], bias[3] = {0.01f, -0.02f, 0.005f};
    specific_force(q, zero, f);
    for (long k = 0; k < 300000; k++) est_predict(&e, bias, f, 0); /* 300 s */
    CHECK(tilt_error(e.q_bw, q) < 0.1 * M_PI / 180, "tilt error %.4f deg", tilt_error(e.q_bw, q) * 180 / M_PI);
    /* bias is observable only about axes normal to gravity: project on the
     * body horizontal plane; the body-vertical part shows up as yaw drift */
    double up_b[3], zed[3] = {0, 0, 1};
    quat_rotate_inv_d(q, zed, up_b);
    double bt[3] = {bias[0], bias[1], bias[2]}, be[3] = {e.gyro_bias_rad_s[0], e.gyro_bias_rad_s[1], e.gyro_bias_rad_s[2]};
    double dt_ = vec3_dot_d(bt, up_b), de = vec3_dot_d(be, up_b);
    for (int k = 0; k < 3; k++) {
        double ht = bt[k] - dt_ * up_b[k], he = be[k] - de * up_b[k];
        CHECK_NEAR(he, ht, 0.1 * 0.02);
    }
}

TEST(still_calibration_learns_all_three_axes)
{
    est_gains_t g = gains();
    estimator_t e;
    est_init(&e, &g);
    double q[4], zero[3] = {0, 0, 0};
    quat_rpy(0, 0, 0, q);
    float f[3], bias[3] = {0.01f, -0.02f, 0.015f};
    specific_force(q, zero, f);
    for (long k = 0; k < 8000; k++) est_predict(&e, bias, f, 1); /* 8 s at rest, disarmed */
    for (int k = 0; k < 3; k++) CHECK_NEAR(e.gyro_bias_rad_s[k], bias[k], 0.002 * fabs(bias[k]) + 1e-6);
    /* a moving vehicle is not averaged */
    estimator_t e2;
    est_init(&e2, &g);
    float spin[3] = {0.5f, 0.0f, 0.0f};
    for (long k = 0; k < 2000; k++) est_predict(&e2, spin, f, 1);
    CHECK(fabs(e2.gyro_bias_rad_s[0]) < 1e-6, "no calibration while turning: %g", e2.gyro_bias_rad_s[0]);
}

TEST(constant_rotation_follows_the_analytic_quaternion)
{
    est_gains_t g = gains();
    estimator_t e;
    est_init(&e, &g);
    double w[3] = {0.3, -0.2, 0.5}, q0[4] = {1, 0, 0, 0}, zero[3] = {0, 0, 0};
    float gyro[3] = {(float)w[0], (float)w[1], (float)w[2]}, f[3];
    specific_force(q0, zero, f);
    est_predict(&e, gyro, f, 0); /* initialises level, then turns */
    double worst = 0.0;
    for (long k = 1; k <= 10000; k++) {
        /* q(t) = q0 (x) exp(w t / 2): body rates constant */
        double t = k * DT, rv[3] = {w[0] * t, w[1] * t, w[2] * t}, dq[4], q[4];
        quat_from_rotvec_d(rv, dq);
        quat_mul_d(q0, dq, q);
        double qp[4];
        double rvp[3] = {w[0] * (t - DT), w[1] * (t - DT), w[2] * (t - DT)};
        quat_from_rotvec_d(rvp, dq);
        quat_mul_d(q0, dq, qp);
        specific_force(qp, zero, f); /* accelerometer of the period that ends now */
        est_predict(&e, gyro, f, 0);
        double err = angle_to(e.q_bw, q);
        if (err > worst) worst = err;
    }
    /* the accelerometer sample describes the period that just ended (half a
     * period, 0.3 mrad, behind), so the tilt correction lags a little */
    CHECK(worst < 0.1 * M_PI / 180, "worst angle error %.4f deg over 10 s", worst * 180 / M_PI);
}

TEST(position_observer_tracks_constant_acceleration_and_learns_the_bias)
{
    est_gains_t g = gains();
    estimator_t e;
    est_init(&e, &g);
    double q[4] = {1, 0, 0, 0}, a[3] = {0.3, -0.2, 0.1}, v0[3] = {0.5, 0.0, -0.1};
    float f[3], w0[3] = {0, 0, 0};
    specific_force(q, a, f);
    float fb[3] = {f[0] + 0.05f, f[1] - 0.03f, f[2] + 0.08f}; /* accelerometer bias */
    for (long k = 0; k <= 20000; k++) {
        double t = k * DT;
        if (k % 20 == 0) {
            float p[3];
            for (int i = 0; i < 3; i++) p[i] = (float)(v0[i] * t + 0.5 * a[i] * t * t);
            est_update_pos(&e, p);
        }
        est_predict(&e, w0, fb, 0);
    }
    double t = 20000 * DT + DT;
    for (int i = 0; i < 3; i++) {
        double p = v0[i] * t + 0.5 * a[i] * t * t, v = v0[i] + a[i] * t;
        CHECK_NEAR(e.p_w_m[i], p, 2e-3 + 1e-5 * fabs(p));
        CHECK_NEAR(e.v_w_m_s[i], v, 2e-3);
        CHECK_NEAR(e.a_w_m_s2[i], a[i], 2e-3);
    }
    /* the vertical bias is the vertical acceleration error (no tilt can explain
     * it); the horizontal bias is taken for a tilt of ~6 mrad, which moves
     * ~0.4 m/s^2 x 6 mrad = 2.4e-3 of horizontal specific force into z */
    CHECK_NEAR(e.acc_err_w_m_s2[2], 0.08, 4e-3);
    CHECK(est_pos_ok(&e), "position fresh");
}

TEST(tilted_thrust_vectoring_flight_is_not_mistaken_for_level)
{
    /* a multirotor holding 15 deg roll accelerates sideways at g tan(15 deg):
     * its accelerometer reads pure body z, exactly as when level and still.
     * Plain Mahony converges to level; the position-aided reference does not. */
    double roll = 15.0 * M_PI / 180, q[4], a[3] = {0, -G * tan(roll), 0};
    quat_rpy(roll, 0, 0, q);
    float f[3], w0[3] = {0, 0, 0};
    specific_force(q, a, f);
    CHECK(fabs(f[0]) < 1e-6 && fabs(f[1]) < 1e-6, "the accelerometer sees only body z: %g %g", f[0], f[1]);
    est_gains_t g = gains();
    estimator_t aided, plain;
    est_init(&aided, &g);
    est_init(&plain, &g);
    for (long k = 0; k <= 30000; k++) {
        double t = k * DT;
        if (k % 20 == 0) {
            float p[3] = {0.0f, (float)(0.5 * a[1] * t * t), 0.0f};
            est_update_pos(&aided, p);
        }
        est_predict(&aided, w0, f, 0);
        est_predict(&plain, w0, f, 0);
    }
    double ea = tilt_error(aided.q_bw, q), ep = tilt_error(plain.q_bw, q);
    CHECK(ea < 0.5 * M_PI / 180, "aided tilt error %.3f deg", ea * 180 / M_PI);
    CHECK(ep > 14.0 * M_PI / 180, "plain Mahony thinks it is level: error %.3f deg", ep * 180 / M_PI);
}

TEST(external_heading_sets_and_holds_yaw)
{
    est_gains_t g = gains();
    estimator_t e;
    est_init(&e, &g);
    double q[4], zero[3] = {0, 0, 0};
    quat_rpy(0, 0, 1.0, q);
    float f[3], gyro[3] = {0.0f, 0.0f, 0.01f}; /* 0.01 rad/s of unlearned z bias */
    specific_force(q, zero, f);
    est_predict(&e, gyro, f, 0);
    est_update_yaw(&e, 1.0f);
    CHECK_NEAR(est_yaw_of(e.q_bw), 1.0, 2e-6);
    double worst = 0.0;
    for (long k = 0; k < 60000; k++) {
        if (k % 20 == 0) est_update_yaw(&e, 1.0f);
        est_predict(&e, gyro, f, 0);
        if (k > 20000) {
            double err = fabs(est_yaw_of(e.q_bw) - 1.0);
            if (err > worst) worst = err;
        }
    }
    /* equilibrium error = bias / k_yaw = 0.02 rad */
    CHECK(worst < 0.025, "yaw error %.4f rad", worst);
    CHECK(worst > 0.01, "and not zero: the z bias is not learned in flight (%.4f)", worst);
    /* across +-pi the correction takes the short way: from ~1 rad to -3.1 rad
     * means turning up through +pi, never back through 0 */
    float nobias[3] = {0, 0, 0};
    double lowest = 10.0;
    for (long k = 0; k < 30000; k++) {
        if (k % 20 == 0) est_update_yaw(&e, -3.1f);
        est_predict(&e, nobias, f, 0);
        double y = est_yaw_of(e.q_bw);
        if (y < 0) y += 2 * M_PI;
        if (y < lowest) lowest = y;
    }
    CHECK(fabs(est_yaw_of(e.q_bw) + 3.1) < 0.01, "yaw %.4f reaches -3.1", est_yaw_of(e.q_bw));
    CHECK(lowest > 0.9, "never went the long way (lowest %.3f rad)", lowest);
}

/* one heading sample against the law in double: q <- q_z(a) (x) q with
 * a = share * wrap(yaw_meas - yaw(q)), share = 1 for the first sample and
 * k_yaw T after it (the small-angle series and the sincos branch) */
static void yaw_step_vs_double(estimator_t *e, float yaw_meas, double tol)
{
    double q[4] = {e->q_bw[0], e->q_bw[1], e->q_bw[2], e->q_bw[3]};
    double yaw = atan2(2.0 * (q[0] * q[3] + q[1] * q[2]), 1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]));
    double err = remainder((double)yaw_meas - yaw, 2.0 * M_PI);
    double t = e->since_yaw_s < e->g.dt_s ? e->g.dt_s : (e->since_yaw_s > 0.1f ? 0.1 : e->since_yaw_s);
    double share = e->have_yaw ? e->g.k_yaw_1_s * t : 1.0;
    if (share > 1.0) share = 1.0;
    double a = share * err, qz[4] = {cos(a / 2), 0, 0, sin(a / 2)}, want[4];
    quat_mul_d(qz, q, want);
    est_update_yaw(e, yaw_meas);
    double n2 = 0.0;
    for (int k = 0; k < 4; k++) {
        CHECK_NEAR(e->q_bw[k], want[k], tol);
        n2 += (double)e->q_bw[k] * e->q_bw[k];
    }
    /* no renormalisation in there: the norm must stay 1 to float rounding */
    CHECK(fabs(sqrt(n2) - 1.0) < 3e-7, "|q| - 1 = %.3g", sqrt(n2) - 1.0);
}

TEST(heading_sample_follows_the_law_and_bad_ones_are_ignored)
{
    est_gains_t g = gains();
    estimator_t e;
    est_init(&e, &g);
    double q[4];
    quat_rpy(0.1, -0.2, 0.5, q);
    for (int k = 0; k < 4; k++) e.q_bw[k] = (float)q[k];
    float q0[4];
    memcpy(q0, e.q_bw, sizeof q0);
    /* not a heading: ignored (a wrap by 2 pi steps would never end for 1e30) */
    est_update_yaw(&e, 1e30f);
    est_update_yaw(&e, -65.0f);
    CHECK(memcmp(q0, e.q_bw, sizeof q0) == 0 && !e.have_yaw, "out-of-range headings left q alone");
    /* the first sample turns all the way (x = a/2 = 1.2: the sincos branch);
     * float products of unit quaternions round to ~2 ulp of 1, 2.4e-7 */
    yaw_step_vs_double(&e, -1.9f, 3e-7);
    CHECK_NEAR(est_yaw_of(e.q_bw), -1.9, 2e-6);
    /* later ones a share k_yaw T: 0.5/s x 20 ms of 0.3 rad (x = 0.0015, the series) */
    e.since_yaw_s = 0.02f;
    yaw_step_vs_double(&e, -1.6f, 3e-7);
    /* ... across +-pi the short way */
    e.since_yaw_s = 0.05f;
    yaw_step_vs_double(&e, 3.0f, 3e-7);
    /* share 0.05 of 0.79 rad, x = 0.0198 (the series at its edge, where a
     * missing x^3/6 would be 1.3e-6 off), the heading given 2 turns off */
    e.since_yaw_s = 0.1f;
    yaw_step_vs_double(&e, est_yaw_of(e.q_bw) + 0.79f - 4.0f * (float)M_PI, 3e-7);
    /* a long gap: share = 0.5/s x 0.1 s (T is held at 0.1 s) of ~1 rad: x = 0.025,
     * just past the series, through sincos */
    e.since_yaw_s = 1.0f;
    yaw_step_vs_double(&e, -1.0f, 3e-7);
}

TEST(without_accelerometer_it_still_propagates)
{
    est_gains_t g = gains();
    estimator_t e;
    est_init(&e, &g);
    float gyro[3] = {0.0f, 0.0f, 0.2f};
    float p0[3] = {1, 2, 3};
    est_update_pos(&e, p0);
    for (int k = 0; k < 1000; k++) est_predict(&e, gyro, NULL, 0);
    CHECK_NEAR(est_yaw_of(e.q_bw), 0.2, 1e-4);
    for (int i = 0; i < 3; i++) CHECK_NEAR(e.p_w_m[i], p0[i], 1e-6);
    CHECK(!est_pos_ok(&e), "1 s without samples: position stale");
}

int main(void)
{
    RUN(still_tilted_vehicle_learns_x_y_gyro_bias_in_flight_mode);
    RUN(still_calibration_learns_all_three_axes);
    RUN(constant_rotation_follows_the_analytic_quaternion);
    RUN(position_observer_tracks_constant_acceleration_and_learns_the_bias);
    RUN(tilted_thrust_vectoring_flight_is_not_mistaken_for_level);
    RUN(external_heading_sets_and_holds_yaw);
    RUN(heading_sample_follows_the_law_and_bad_ones_are_ignored);
    RUN(without_accelerometer_it_still_propagates);
    TEST_MAIN_END();
}
