/* tests/test_controller.c - the geometric controller (firmware/controller.h)
 * on hand-made states with hand-worked answers: hover wrench, gravity
 * compensation when tilted (underactuated and fully actuated), restoring
 * torque, the gyroscopic term, the tilt/heading split, anti-windup, the tilt
 * limit, the waypoint reference's speed and acceleration limits, the
 * disturbance observer, landing. */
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
    TEST_MAIN_END();
}
