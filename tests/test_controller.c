/* tests/test_controller.c - the geometric controller (firmware/controller.h)
 * on hand-made states with hand-worked answers: hover wrench, gravity
 * compensation when tilted (underactuated and fully actuated), restoring
 * torque, the gyroscopic term, the tilt/heading split, anti-windup, the tilt
 * limit, the waypoint reference's speed and acceleration limits, the
 * disturbance observer, landing; and a frame whose thrust axis is not body z
 * (tilted 30 deg): the wanted attitude turns u onto the wanted force, the
 * torque law's gains split about u, hover pushes m g along u. */
#include <math.h>
#include <string.h>
#include "firmware/controller.h"
#include "model/model.h"
#include "tests/harness.h"

#define G 9.80665
#define PI 3.14159265358979323846

static ctl_gains_t gains(void)
{
    ctl_gains_t g;
    memset(&g, 0, sizeof g);
    g.dt_s = 0.001f;
    g.mass_kg = 1.5f;
    float inertia[3][3] = {{0.01f, -0.001f, 0.0f}, {-0.001f, 0.012f, 0.0005f}, {0.0f, 0.0005f, 0.02f}};
    memcpy(g.inertia, inertia, sizeof inertia);
    for (int k = 0; k < 3; k++) { g.k_pos[k] = 4.0f; g.k_vel[k] = 3.0f; g.k_pos_i[k] = 0.5f; }
    g.pos_int_max_m_s2 = 1.0f;
    g.pos_int_band_m = 0.1f;
    g.k_att[0] = g.k_att[1] = 200.0f; g.k_att[2] = 50.0f;
    g.k_rate[0] = g.k_rate[1] = 25.0f; g.k_rate[2] = 12.0f;
    g.k_att_i[0] = g.k_att_i[1] = 100.0f; g.k_att_i[2] = 25.0f;
    g.att_int_max_rad_s2 = 20.0f;
    g.a_xy_max_m_s2 = 5.0f;
    g.a_up_max_m_s2 = 5.0f;
    g.a_down_max_m_s2 = 5.0f;
    g.tilt_max_rad = (float)(30.0 * PI / 180);
    g.thrust_min_frac = 0.2f;
    g.v_ref_max_m_s = 1.5f;
    g.v_ref_down_max_m_s = 0.75f;
    g.a_ref_max_m_s2 = 2.0f;
    g.v_land_m_s = 0.5f;
    g.rate_max_rad_s = 6.0f;
    g.dob_force_rad_s = 10.0f;
    g.dob_torque_rad_s = 10.0f;
    g.dob_force_max_n = 10.0f;
    g.dob_torque_max_nm = 1.0f;
    return g;
}

static ctl_actuation_t flat(void) /* a quad: pushes along body z only */
{
    ctl_actuation_t a;
    memset(&a, 0, sizeof a);
    a.force_rank = 1;
    a.force_basis_b[0][2] = 1.0f;
    a.torque_rank = 3;
    a.thrust_axis_b[2] = 1.0f;
    a.thrust_max_n = 40.0f;
    return a;
}

static ctl_actuation_t full(void)
{
    ctl_actuation_t a = flat();
    a.force_rank = 3;
    memset(a.force_basis_b, 0, sizeof a.force_basis_b);
    for (int k = 0; k < 3; k++) a.force_basis_b[k][k] = 1.0f;
    a.lateral_max_n = 6.0f;
    return a;
}

static ctl_state_t at_rest(float z)
{
    ctl_state_t s;
    memset(&s, 0, sizeof s);
    s.q_bw[0] = 1.0f;
    s.p_w_m[2] = z;
    s.f_b_m_s2[2] = (float)G;
    s.pos_ok = 1;
    return s;
}

static ctl_cmd_t hold(float x, float y, float z)
{
    ctl_cmd_t c;
    memset(&c, 0, sizeof c);
    c.mode = CTL_POSITION;
    c.p_w_m[0] = x; c.p_w_m[1] = y; c.p_w_m[2] = z;
    c.q_bw[0] = 1.0f;
    return c;
}

static void roll_q(double roll, float q[4])
{
    q[0] = (float)cos(0.5 * roll); q[1] = (float)sin(0.5 * roll); q[2] = 0.0f; q[3] = 0.0f;
}

TEST(hover_at_the_reference_asks_for_the_weight)
{
    ctl_gains_t g = gains();
    ctl_actuation_t a = flat();
    controller_t c;
    ctl_init(&c, &g, &a);
    ctl_state_t s = at_rest(1.0f);
    ctl_reset(&c, &s);
    ctl_cmd_t cmd = hold(0, 0, 1);
    ctl_feedback_t fb;
    memset(&fb, 0, sizeof fb);
    ctl_out_t o;
    ctl_step(&c, &cmd, &s, &fb, &o);
    CHECK_NEAR(o.force_b_n[0], 0.0, 1e-6);
    CHECK_NEAR(o.force_b_n[1], 0.0, 1e-6);
    CHECK_REL(o.force_b_n[2], 1.5 * G, 1e-6);
    for (int k = 0; k < 3; k++) CHECK_NEAR(o.torque_b_nm[k], 0.0, 1e-7);
    CHECK_NEAR(o.q_d[0], 1.0, 1e-6);
    CHECK_NEAR(o.att_err_rad, 0.0, 1e-6);
}

TEST(tilted_underactuated_pushes_its_axis_share_and_rights_itself)
{
    ctl_gains_t g = gains();
    ctl_actuation_t a = flat();
    controller_t c;
    ctl_init(&c, &g, &a);
    ctl_state_t s = at_rest(1.0f);
    double roll = 10.0 * PI / 180;
    roll_q(roll, s.q_bw);
    ctl_reset(&c, &s);
    ctl_cmd_t cmd = hold(0, 0, 1);
    ctl_feedback_t fb;
    memset(&fb, 0, sizeof fb);
    ctl_out_t o;
    ctl_step(&c, &cmd, &s, &fb, &o);
    /* F^w = m g e3; along the body z axis that is m g cos(roll); no side force asked */
    CHECK_REL(o.force_b_n[2], 1.5 * G * cos(roll), 1e-5);
    CHECK_NEAR(o.force_b_n[1], 0.0, 1e-6);
    /* wanted attitude level (heading 0): error rotation -roll about x, so the
     * wanted angular acceleration is k_att * (-2 sin(roll/2)) about x, torque I alpha */
    double ax = g.k_att[0] * (-2.0 * sin(0.5 * roll));
    CHECK_REL(o.torque_b_nm[0], g.inertia[0][0] * ax, 1e-4);
    CHECK_REL(o.torque_b_nm[1], g.inertia[1][0] * ax, 1e-4);
    CHECK_NEAR(o.torque_b_nm[2], g.inertia[2][0] * ax, 1e-7);
    CHECK_NEAR(o.att_err_rad, roll, 1e-5);
}

TEST(fully_actuated_keeps_its_attitude_and_pushes_sideways)
{
    ctl_gains_t g = gains();
    ctl_actuation_t a = full();
    controller_t c;
    ctl_init(&c, &g, &a);
    ctl_state_t s = at_rest(1.0f);
    double roll = 20.0 * PI / 180;
    roll_q(roll, s.q_bw);
    ctl_reset(&c, &s);
    ctl_cmd_t cmd = hold(0, 0, 1);
    cmd.use_q = 1;
    roll_q(roll, cmd.q_bw);
    ctl_feedback_t fb;
    memset(&fb, 0, sizeof fb);
    ctl_out_t o;
    ctl_step(&c, &cmd, &s, &fb, &o);
    /* R^T (0, 0, m g) for a roll about x: (0, m g sin, m g cos) */
    CHECK_NEAR(o.force_b_n[0], 0.0, 1e-5);
    CHECK_REL(o.force_b_n[1], 1.5 * G * sin(roll), 1e-5);
    CHECK_REL(o.force_b_n[2], 1.5 * G * cos(roll), 1e-5);
    for (int k = 0; k < 3; k++) CHECK_NEAR(o.torque_b_nm[k], 0.0, 1e-6);
    CHECK_NEAR(o.att_err_rad, 0.0, 1e-3);
}

TEST(rate_mode_torque_is_the_gyroscopic_term_when_on_target)
{
    /* a full inertia matrix and a diagonal one (the controller's shortcut
     * for the latter must give the same w x I w) */
    for (int diag = 0; diag < 2; diag++) {
        ctl_gains_t g = gains();
        if (diag)
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++)
                    if (i != j) g.inertia[i][j] = 0.0f;
        ctl_actuation_t a = flat();
        controller_t c;
        ctl_init(&c, &g, &a);
        CHECK(c.k.inertia_diag == diag, "diagonal inertia detected: %d (want %d)", c.k.inertia_diag, diag);
        ctl_state_t s = at_rest(1.0f);
        float w[3] = {1.0f, -2.0f, 3.0f};
        memcpy(s.w_b_rad_s, w, sizeof w);
        ctl_reset(&c, &s);
        ctl_cmd_t cmd;
        memset(&cmd, 0, sizeof cmd);
        cmd.mode = CTL_RATE;
        memcpy(cmd.rate_b_rad_s, w, sizeof w);
        cmd.throttle = 0.5f;
        ctl_feedback_t fb;
        memset(&fb, 0, sizeof fb);
        ctl_out_t o;
        ctl_step(&c, &cmd, &s, &fb, &o);
        double iw[3], wxiw[3], wd[3] = {w[0], w[1], w[2]}, id[3][3];
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) id[i][j] = g.inertia[i][j];
        mat3_mul_vec_d(id, wd, iw);
        vec3_cross_d(wd, iw, wxiw);
        for (int k = 0; k < 3; k++) CHECK_NEAR(o.torque_b_nm[k], wxiw[k], 1e-6);
        CHECK_REL(o.force_b_n[2], 0.5 * 40.0, 1e-6);
    }
}

TEST(heading_error_turns_about_the_thrust_axis_only)
{
    ctl_gains_t g = gains();
    g.inertia[0][1] = g.inertia[1][0] = 0.0f; /* diagonal, so I alpha keeps the axis */
    g.inertia[1][2] = g.inertia[2][1] = 0.0f;
    ctl_actuation_t a = flat();
    controller_t c;
    ctl_init(&c, &g, &a);
    ctl_state_t s = at_rest(1.0f);
    double yaw = 0.3;
    s.q_bw[0] = (float)cos(0.5 * yaw); s.q_bw[3] = (float)sin(0.5 * yaw);
    ctl_reset(&c, &s);
    ctl_cmd_t cmd = hold(0, 0, 1);
    ctl_feedback_t fb;
    memset(&fb, 0, sizeof fb);
    ctl_out_t o;
    ctl_step(&c, &cmd, &s, &fb, &o);
    CHECK_NEAR(o.torque_b_nm[0], 0.0, 1e-7);
    CHECK_NEAR(o.torque_b_nm[1], 0.0, 1e-7);
    CHECK_REL(o.torque_b_nm[2], g.inertia[2][2] * g.k_att[2] * (-2.0 * sin(0.5 * yaw)), 1e-4);
    CHECK_NEAR(o.att_err_rad, 0.0, 1e-5); /* tilt error only, for an underactuated frame */
}

TEST(integrals_stop_while_the_mixer_reports_saturation)
{
    ctl_gains_t g = gains();
    ctl_actuation_t a = flat();
    controller_t c;
    ctl_init(&c, &g, &a);
    ctl_state_t s = at_rest(0.95f);  /* 5 cm low: inside the integration band */
    roll_q(0.05, s.q_bw);            /* and a small attitude error */
    ctl_reset(&c, &s);
    c.air.airborne = 1;
    ctl_cmd_t cmd = hold(0, 0, 1);
    ctl_feedback_t fb;
    memset(&fb, 0, sizeof fb);
    ctl_out_t o;
    fb.unmet_axes = 0x3f; /* everything saturated */
    for (int k = 0; k < 100; k++) ctl_step(&c, &cmd, &s, &fb, &o);
    CHECK(c.pos.int_m_s2[2] == 0.0f && c.att.int_rad_s2[0] == 0.0f, "frozen: %g %g", c.pos.int_m_s2[2], c.att.int_rad_s2[0]);
    fb.unmet_axes = 0;
    for (int k = 0; k < 100; k++) ctl_step(&c, &cmd, &s, &fb, &o);
    /* 0.1 s of K_i e: the position integral (subtracted) goes negative for a
     * height below the reference; the attitude one against the roll */
    CHECK_NEAR(c.pos.int_m_s2[2], 0.1 * g.k_pos_i[2] * (-0.05), 2e-4);
    CHECK(c.att.int_rad_s2[0] < 0.0f, "attitude integral grows: %g", c.att.int_rad_s2[0]);
    /* far from the reference the position integral waits */
    ctl_state_t far = at_rest(0.5f);
    float before = c.pos.int_m_s2[2];
    for (int k = 0; k < 100; k++) ctl_step(&c, &cmd, &far, &fb, &o);
    CHECK(c.pos.int_m_s2[2] == before, "outside the band: %g vs %g", c.pos.int_m_s2[2], before);
}

TEST(tilt_is_limited)
{
    ctl_gains_t g = gains();
    g.a_xy_max_m_s2 = 100.0f; /* only the tilt limit binds */
    ctl_actuation_t a = flat();
    controller_t c;
    ctl_init(&c, &g, &a);
    ctl_state_t s = at_rest(1.0f);
    ctl_reset(&c, &s);
    ctl_cmd_t cmd = hold(100, 0, 1);
    cmd.waypoint = 0;
    ctl_feedback_t fb;
    memset(&fb, 0, sizeof fb);
    ctl_out_t o;
    ctl_step(&c, &cmd, &s, &fb, &o);
    float z[3] = {0, 0, 1}, zd[3];
    quat_rotate_f(o.q_d, z, zd);
    double tilt = acos(zd[2]);
    CHECK_NEAR(tilt, g.tilt_max_rad, 1e-4);
    CHECK(zd[0] > 0.49f, "tilts toward +x: %g", zd[0]);
}

TEST(waypoint_reference_respects_speed_and_acceleration)
{
    ctl_gains_t g = gains();
    ctl_actuation_t a = flat();
    controller_t c;
    ctl_init(&c, &g, &a);
    ctl_state_t s = at_rest(1.0f);
    ctl_reset(&c, &s);
    ctl_cmd_t cmd = hold(2, 0, 1);
    cmd.waypoint = 1;
    ctl_feedback_t fb;
    memset(&fb, 0, sizeof fb);
    ctl_out_t o;
    double vmax = 0, amax = 0, xmax = -1, vprev = 0;
    for (int k = 0; k < 5000; k++) {
        ctl_step(&c, &cmd, &s, &fb, &o);
        double v = o.ref_v_w_m_s[0];
        if (fabs(v) > vmax) vmax = fabs(v);
        if (fabs(v - vprev) / 0.001 > amax) amax = fabs(v - vprev) / 0.001;
        if (o.ref_p_w_m[0] > xmax) xmax = o.ref_p_w_m[0];
        vprev = v;
    }
    CHECK(vmax <= g.v_ref_max_m_s + 1e-5, "speed %g", vmax);
    CHECK(amax <= g.a_ref_max_m_s2 * 1.0001, "acceleration %g", amax);
    CHECK_NEAR(o.ref_p_w_m[0], 2.0, 1e-3);
    CHECK(xmax <= 2.0 + 1e-3, "no overshoot: %g", xmax);
    /* the move takes at least d/v_max + v_max/a_max (trapezoid) */
    ctl_reset(&c, &s);
    int k_reach = -1;
    for (int k = 0; k < 5000 && k_reach < 0; k++) {
        ctl_step(&c, &cmd, &s, &fb, &o);
        if (o.ref_p_w_m[0] > 1.999f) k_reach = k;
    }
    /* the minimum-time trapezoid to 1 mm short of 2 m: d/v + v/a less the
     * last millimetre's braking time sqrt(2 * 0.001 / a); the discrete
     * reference may lead by about one period's travel (< 1.5 mm, ~15 ms here) */
    double t_min = 2.0 / 1.5 + 1.5 / 2.0 - sqrt(2 * 0.001 / 2.0);
    double t_reach = (k_reach + 1) * 0.001;
    CHECK(t_reach >= t_min - 0.02 && t_reach < t_min + 0.3, "reached at %g s (trapezoid %g s)", t_reach, t_min);
}

TEST(disturbance_observer_cancels_a_steady_push)
{
    ctl_gains_t g = gains();
    ctl_actuation_t a = flat();
    controller_t c;
    ctl_init(&c, &g, &a);
    ctl_state_t s = at_rest(1.0f);
    ctl_reset(&c, &s);
    c.air.airborne = 1;
    ctl_cmd_t cmd = hold(0, 0, 1);
    ctl_feedback_t fb;
    memset(&fb, 0, sizeof fb);
    fb.force_pred_b_n[2] = 1.5f * (float)G; /* the rotors give the weight ... */
    s.f_b_m_s2[0] = 2.0f;                    /* ... but something pushes 3 N along x */
    ctl_out_t o;
    for (int k = 0; k < 2000; k++) ctl_step(&c, &cmd, &s, &fb, &o);
    CHECK_NEAR(c.dob.f_b_n[0], 3.0, 1e-3);
    CHECK_NEAR(o.f_w_n[0], -3.0, 1e-3);      /* the wanted force leans against it */
    /* on the ground the observer is off (contact is not a disturbance) */
    c.air.airborne = 0;
    ctl_step(&c, &cmd, &s, &fb, &o);
    CHECK(c.dob.f_b_n[0] == 0.0f, "off on the ground");
}

TEST(land_descends_at_v_land_and_idle_is_zero)
{
    ctl_gains_t g = gains();
    ctl_actuation_t a = flat();
    controller_t c;
    ctl_init(&c, &g, &a);
    ctl_state_t s = at_rest(2.0f);
    ctl_reset(&c, &s);
    ctl_cmd_t cmd;
    memset(&cmd, 0, sizeof cmd);
    cmd.mode = CTL_LAND;
    ctl_feedback_t fb;
    memset(&fb, 0, sizeof fb);
    ctl_out_t o;
    for (int k = 0; k < 1000; k++) ctl_step(&c, &cmd, &s, &fb, &o);
    CHECK_NEAR(o.ref_p_w_m[2], 2.0 - 0.5, 2e-3);
    CHECK_NEAR(o.ref_v_w_m_s[2], -0.5, 1e-6);
    cmd.mode = CTL_IDLE;
    ctl_step(&c, &cmd, &s, &fb, &o);
    for (int k = 0; k < 3; k++) CHECK(o.force_b_n[k] == 0.0f && o.torque_b_nm[k] == 0.0f, "idle axis %d", k);
}

/* A frame whose thrust axis u is tilted TILT_U off body z, toward body +x
 * (u = R_y(TILT_U) e3): the general law with u != e3. By hand: q0 = arc(e3
 * -> u) is the turn by TILT_U about +y, so at hover the wanted attitude is
 * q0^* (u pointing up), and a small error about a body axis n gives
 * tau = I K (-2 sin(eps/2)) n, K the tilt gain for n normal to u and the
 * heading gain for n = u. */
#define TILT_U (30.0 * PI / 180)

static ctl_actuation_t tilted_u(void)
{
    ctl_actuation_t a = flat();
    float u[3] = {(float)sin(TILT_U), 0.0f, (float)cos(TILT_U)};
    memcpy(a.force_basis_b[0], u, sizeof u);
    memcpy(a.thrust_axis_b, u, sizeof u);
    return a;
}

/* q = (cos(eps/2), sin(eps/2) n) */
static void axis_angle(const double n[3], double eps, double q[4])
{
    q[0] = cos(0.5 * eps);
    for (int k = 0; k < 3; k++) q[1 + k] = sin(0.5 * eps) * n[k];
}

static void qmul(const double a[4], const double b[4], double o[4])
{
    o[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    o[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    o[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    o[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

/* R(q) v, in double, by q (0, v) q^* */
static void qrot(const double q[4], const double v[3], double o[3])
{
    double pv[4] = {0, v[0], v[1], v[2]}, qc[4] = {q[0], -q[1], -q[2], -q[3]}, t[4], r[4];
    qmul(q, pv, t);
    qmul(t, qc, r);
    for (int k = 0; k < 3; k++) o[k] = r[1 + k];
}

TEST(tilted_thrust_axis_hover_turns_u_up_and_pushes_the_weight)
{
    ctl_gains_t g = gains();
    ctl_actuation_t a = tilted_u();
    controller_t c;
    ctl_init(&c, &g, &a);
    double u[3] = {sin(TILT_U), 0, cos(TILT_U)};
    /* level: F^w = m g e3 is straight up, R = I, so the body force is its
     * projection on u, m g cos(TILT_U) u, and q_d = q0^* */
    ctl_state_t s = at_rest(1.0f);
    ctl_reset(&c, &s);
    ctl_cmd_t cmd = hold(0, 0, 1);
    ctl_feedback_t fb;
    memset(&fb, 0, sizeof fb);
    ctl_out_t o;
    ctl_step(&c, &cmd, &s, &fb, &o);
    for (int k = 0; k < 3; k++) CHECK_NEAR(o.force_b_n[k], 1.5 * G * cos(TILT_U) * u[k], 1e-5);
    CHECK_NEAR(o.q_d[0], cos(0.5 * TILT_U), 1e-6);
    CHECK_NEAR(o.q_d[1], 0.0, 1e-6);
    CHECK_NEAR(o.q_d[2], -sin(0.5 * TILT_U), 1e-6);
    CHECK_NEAR(o.q_d[3], 0.0, 1e-6);
    CHECK_NEAR(o.att_err_rad, TILT_U, 1e-5);
    /* at q0^* (u up): the whole weight along u, no torque */
    double q0c[4] = {cos(0.5 * TILT_U), 0, -sin(0.5 * TILT_U), 0};
    for (int k = 0; k < 4; k++) s.q_bw[k] = (float)q0c[k];
    ctl_reset(&c, &s);
    ctl_step(&c, &cmd, &s, &fb, &o);
    for (int k = 0; k < 3; k++) CHECK_NEAR(o.force_b_n[k], 1.5 * G * u[k], 1e-5);
    CHECK_REL(sqrt(o.force_b_n[0] * o.force_b_n[0] + o.force_b_n[1] * o.force_b_n[1] +
                   o.force_b_n[2] * o.force_b_n[2]), 1.5 * G, 1e-6);
    for (int k = 0; k < 3; k++) CHECK_NEAR(o.torque_b_nm[k], 0.0, 1e-6);
    CHECK_NEAR(o.att_err_rad, 0.0, 1e-3);
}

TEST(tilted_thrust_axis_wanted_attitude_turns_u_onto_the_force)
{
    ctl_gains_t g = gains();
    ctl_actuation_t a = tilted_u();
    double u[3] = {sin(TILT_U), 0, cos(TILT_U)};
    /* 0.25 m short in x and y: a = K_p e = (1, 1, 0) m/s^2 (inside every
     * limit), F^w = m (1, 1, g); at any heading R(q_d) u = F^w / |F^w| */
    double yaws[3] = {0.0, 0.7, -2.5};
    for (int y = 0; y < 3; y++) {
        controller_t c;
        ctl_init(&c, &g, &a);
        ctl_state_t s = at_rest(1.0f);
        ctl_reset(&c, &s);
        ctl_cmd_t cmd = hold(0.25f, 0.25f, 1);
        cmd.yaw_rad = (float)yaws[y];
        ctl_feedback_t fb;
        memset(&fb, 0, sizeof fb);
        ctl_out_t o;
        ctl_step(&c, &cmd, &s, &fb, &o);
        double f[3] = {1.5 * 4.0 * 0.25, 1.5 * 4.0 * 0.25, 1.5 * G}, nf = sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
        double qd[4] = {o.q_d[0], o.q_d[1], o.q_d[2], o.q_d[3]}, ud[3];
        qrot(qd, u, ud);
        for (int k = 0; k < 3; k++) CHECK_NEAR(ud[k], f[k] / nf, 2e-6);
        /* and the heading: the body x axis's horizontal part turns with yaw
         * (the turn about the world vertical comes before the tilt) */
        double q0[4] = {cos(0.5 * TILT_U), 0, sin(0.5 * TILT_U), 0}, qt[4], x0[3], ex[3] = {1, 0, 0};
        qmul(qd, q0, qt); /* q_d q0 = arc(e3 -> b3) q_y: takes e3 to b3 */
        qrot(qt, ex, x0);
        double e3[3] = {0, 0, 1}, z0[3];
        qrot(qt, e3, z0);
        for (int k = 0; k < 3; k++) CHECK_NEAR(z0[k], f[k] / nf, 2e-6);
        /* x0 is R(arc) (cos yaw, sin yaw, 0): with b3 nearly vertical its
         * heading is close to yaw; exactly, arc keeps the component along
         * e3 x b3 */
        double ax[3] = {-f[1] / nf, f[0] / nf, 0}, na = sqrt(ax[0] * ax[0] + ax[1] * ax[1]);
        double along = (x0[0] * ax[0] + x0[1] * ax[1]) / na;
        double want = (cos(yaws[y]) * ax[0] + sin(yaws[y]) * ax[1]) / na;
        CHECK_NEAR(along, want, 2e-6);
    }
    /* the tilt limit binds the thrust axis, not body z: far off in +x,
     * u leans exactly tilt_max from the vertical */
    controller_t c;
    ctl_init(&c, &g, &a);
    ctl_state_t s = at_rest(1.0f);
    ctl_reset(&c, &s);
    g.a_xy_max_m_s2 = 100.0f;
    ctl_init(&c, &g, &a);
    ctl_reset(&c, &s);
    ctl_cmd_t cmd = hold(100, 0, 1);
    ctl_feedback_t fb;
    memset(&fb, 0, sizeof fb);
    ctl_out_t o;
    ctl_step(&c, &cmd, &s, &fb, &o);
    double qd[4] = {o.q_d[0], o.q_d[1], o.q_d[2], o.q_d[3]}, ud[3];
    qrot(qd, u, ud);
    CHECK_NEAR(acos(ud[2]), g.tilt_max_rad, 1e-5);
    CHECK(ud[0] > 0.49 && fabs(ud[1]) < 1e-6, "u leans toward +x: (%g, %g, %g)", ud[0], ud[1], ud[2]);
}

TEST(tilted_thrust_axis_torque_law_sign_and_size)
{
    ctl_gains_t g = gains(); /* full inertia matrix: I n is not along n */
    ctl_actuation_t a = tilted_u();
    double u[3] = {sin(TILT_U), 0, cos(TILT_U)};
    double q0c[4] = {cos(0.5 * TILT_U), 0, -sin(0.5 * TILT_U), 0};
    /* body axes: n1, n2 normal to u (tilt gains), u itself (heading gains) */
    double axes[3][3] = {{0, 1, 0}, {cos(TILT_U), 0, -sin(TILT_U)}, {u[0], u[1], u[2]}};
    double eps = 0.02;
    for (int i = 0; i < 3; i++) {
        /* attitude error: q = q_d (x) d, d = eps about n, so q^* q_d = d^* */
        controller_t c;
        ctl_init(&c, &g, &a);
        double d[4], q[4];
        axis_angle(axes[i], eps, d);
        qmul(q0c, d, q);
        ctl_state_t s = at_rest(1.0f);
        for (int k = 0; k < 4; k++) s.q_bw[k] = (float)q[k];
        ctl_reset(&c, &s);
        ctl_cmd_t cmd = hold(0, 0, 1);
        ctl_feedback_t fb;
        memset(&fb, 0, sizeof fb);
        ctl_out_t o;
        ctl_step(&c, &cmd, &s, &fb, &o);
        double k_r = i < 2 ? g.k_att[0] : g.k_att[2];
        double alpha[3], tau[3];
        for (int k = 0; k < 3; k++) alpha[k] = k_r * (-2.0 * sin(0.5 * eps)) * axes[i][k];
        for (int r = 0; r < 3; r++) tau[r] = g.inertia[r][0] * alpha[0] + g.inertia[r][1] * alpha[1] + g.inertia[r][2] * alpha[2];
        for (int k = 0; k < 3; k++) CHECK_NEAR(o.torque_b_nm[k], tau[k], 1e-6);
        CHECK_NEAR(o.att_err_rad, i < 2 ? eps : 0.0, 1e-4); /* the tilt part only */
        /* rate damping: w = 0.5 rad/s about n, at the wanted attitude:
         * alpha = -K_w w (tilt or heading rate gain), plus w x I w */
        for (int k = 0; k < 4; k++) s.q_bw[k] = (float)q0c[k];
        double w[3], iw[3];
        for (int k = 0; k < 3; k++) { w[k] = 0.5 * axes[i][k]; s.w_b_rad_s[k] = (float)w[k]; }
        ctl_reset(&c, &s);
        ctl_step(&c, &cmd, &s, &fb, &o);
        double k_w = i < 2 ? g.k_rate[0] : g.k_rate[2];
        for (int r = 0; r < 3; r++) iw[r] = g.inertia[r][0] * w[0] + g.inertia[r][1] * w[1] + g.inertia[r][2] * w[2];
        double wxiw[3] = {w[1] * iw[2] - w[2] * iw[1], w[2] * iw[0] - w[0] * iw[2], w[0] * iw[1] - w[1] * iw[0]};
        for (int k = 0; k < 3; k++) CHECK_NEAR(o.torque_b_nm[k], -k_w * iw[k] + wxiw[k], 1e-5);
    }
}

int main(void)
{
    RUN(hover_at_the_reference_asks_for_the_weight);
    RUN(tilted_underactuated_pushes_its_axis_share_and_rights_itself);
    RUN(fully_actuated_keeps_its_attitude_and_pushes_sideways);
    RUN(rate_mode_torque_is_the_gyroscopic_term_when_on_target);
    RUN(heading_error_turns_about_the_thrust_axis_only);
    RUN(integrals_stop_while_the_mixer_reports_saturation);
    RUN(tilt_is_limited);
    RUN(waypoint_reference_respects_speed_and_acceleration);
    RUN(disturbance_observer_cancels_a_steady_push);
    RUN(land_descends_at_v_land_and_idle_is_zero);
    RUN(tilted_thrust_axis_hover_turns_u_up_and_pushes_the_weight);
    RUN(tilted_thrust_axis_wanted_attitude_turns_u_onto_the_force);
    RUN(tilted_thrust_axis_torque_law_sign_and_size);
    TEST_MAIN_END();
}
