/* tests/test_model.c - the model against analytic results, conservation laws,
 * symmetry and a second method (DESIGN.md section 3; seed Eq. 3-17). */
#include <stdio.h>
#include <stdlib.h>
#include "host_sim/airframe_file.h"
#include "host_sim/plant.h"
#include "model/model.h"
#include "tests/harness.h"
#include "tests/lib/load_airframe.h"

#define load test_load_airframe

static double urand(unsigned *s, double lo, double hi)
{
    *s = *s * 1103515245u + 12345u;
    return lo + (hi - lo) * ((*s >> 8) & 0xFFFF) / 65535.0;
}

/* The rotor ODE alone integrated to rest lands on the analytic root of the
 * loaded steady state Vcc alpha = K_t phi + (R/K_t) kappa C_L phi^2. */
TEST(steady_rotor_speed_matches_loaded_root)
{
    airframe_t af = load("firmware/airframes/quad_x.af");
    model_params_d mp;
    CHECK(model_params_from_airframe_d(&mp, &af) == 0);
    for (double duty = 0.1; duty <= 1.0001; duty += 0.15) {
        double phi = 0;
        for (int k = 0; k < 200000; k++) { /* RK4 on phi alone, 2 s at 10 us */
            double h = 1e-5;
            double k1 = rotor_accel_rad_s2_d(&mp, phi, duty, mp.vcc_v);
            double k2 = rotor_accel_rad_s2_d(&mp, phi + 0.5 * h * k1, duty, mp.vcc_v);
            double k3 = rotor_accel_rad_s2_d(&mp, phi + 0.5 * h * k2, duty, mp.vcc_v);
            double k4 = rotor_accel_rad_s2_d(&mp, phi + h * k3, duty, mp.vcc_v);
            phi += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
        }
        double root = rotor_speed_steady_rad_s_d(&mp, duty, mp.vcc_v);
        CHECK_REL(phi, root, 1e-9);
        /* the root satisfies the loaded equation, and not the unloaded Eq. 20 */
        double lhs = mp.vcc_v * duty;
        double rhs = mp.k_t * root + mp.r_motor_ohm / mp.k_t * mp.kappa_m * mp.c_lift * root * root;
        CHECK_REL(lhs, rhs, 1e-12);
        CHECK(fabs(lhs - mp.k_t * root) > 1e-3 * lhs, "load term must matter");
        CHECK_REL(rotor_duty_for_speed_d(&mp, root, mp.vcc_v), duty, 1e-12);
    }
    /* time constant: the linearised decay rate, checked by a finite difference */
    double phi0 = 500, eps = 1e-3, d = 0.47;
    double slope = (rotor_accel_rad_s2_d(&mp, phi0 + eps, d, 12.4) -
                    rotor_accel_rad_s2_d(&mp, phi0 - eps, d, 12.4)) / (2 * eps);
    CHECK_REL(rotor_time_constant_s_d(&mp, phi0), -1.0 / slope, 1e-7);
}

/* The analytic hover duty, with rotors at their steady speed, holds a quad still. */
TEST(analytic_hover_duty_holds_still)
{
    airframe_t af = load("firmware/airframes/quad_x.af");
    model_params_d mp;
    model_params_from_airframe_d(&mp, &af);
    double f_hover = af.mass_kg * AR_GRAVITY_M_S2 / 4;
    double phi = sqrt(f_hover / af.c_lift);
    double duty = rotor_duty_for_speed_d(&mp, phi, af.vcc_v);
    CHECK(duty > 0.44 && duty < 0.48, "quad_x hover duty %g must lie in (0.44, 0.48)", duty);
    model_state_d x;
    model_state_rest_d(&x);
    model_input_d u = {.vcc_v = af.vcc_v};
    for (int i = 0; i < 4; i++) { x.phi_rad_s[i] = phi; u.duty[i] = duty; }
    for (int k = 0; k < 10000; k++) model_step_rk4_d(&mp, &x, &u, 1e-3);
    for (int k = 0; k < 3; k++) CHECK_NEAR(x.p_w_m[k], 0, 1e-8);
    for (int i = 0; i < 4; i++) CHECK_REL(x.phi_rad_s[i], phi, 1e-12);
}

/* Equal duties on a symmetric airframe: x, y and attitude unchanged. For the
 * quads the opposite rotors' terms cancel exactly in binary (partial sums are
 * small multiples of one product), so the check is bit-exact; for the hexa and
 * octo the arm coordinates differ, their sums round, and the bound is rounding. */
TEST(equal_duties_keep_symmetry)
{
    const char *files[] = {"firmware/airframes/quad_x.af", "firmware/airframes/quad_plus.af",
                           "firmware/airframes/hexa_x.af", "firmware/airframes/octo_x.af"};
    for (size_t f = 0; f < sizeof files / sizeof files[0]; f++) {
        airframe_t af = load(files[f]);
        int exact = af.n_rotors == 4;
        plant_t p;
        plant_init(&p, &af, NULL);
        double phi_hover = sqrt(af.mass_kg * AR_GRAVITY_M_S2 / af.n_rotors / af.c_lift);
        double duty[AR_MAX_ROTORS];
        for (int i = 0; i < af.n_rotors; i++)
            duty[i] = rotor_duty_for_speed_d(&p.mp, phi_hover, af.vcc_v) + 0.02;
        plant_set_duty(&p, duty);
        for (int k = 0; k < 20000; k++) plant_step(&p, 1e-3);
        double tol_p = exact ? 0 : 1e-9, tol_q = exact ? 0 : 1e-12;
        CHECK(fabs(p.x.p_w_m[0]) <= tol_p && fabs(p.x.p_w_m[1]) <= tol_p, "%s: x %g y %g", files[f],
              p.x.p_w_m[0], p.x.p_w_m[1]);
        CHECK(fabs(p.x.q_bw[0] - 1) <= tol_q && fabs(p.x.q_bw[1]) <= tol_q &&
              fabs(p.x.q_bw[2]) <= tol_q && fabs(p.x.q_bw[3]) <= tol_q, "%s: attitude moved", files[f]);
        CHECK(p.x.p_w_m[2] > 10, "%s climbs: z %g", files[f], p.x.p_w_m[2]);
    }
}

/* Torque-free rigid body with a full inertia tensor keeps its world-frame
 * angular momentum R I w and its kinetic energy 1/2 w.I w. */
TEST(torque_free_body_conserves_momentum_and_energy)
{
    airframe_t af = load("firmware/airframes/quad_x.af");
    af.inertia_kg_m2[3] = 0.002; af.inertia_kg_m2[4] = -0.001; af.inertia_kg_m2[5] = 0.0015;
    model_params_d mp;
    CHECK(model_params_from_airframe_d(&mp, &af) == 0);
    model_state_d x;
    model_state_rest_d(&x);
    x.w_b_rad_s[0] = 1.0; x.w_b_rad_s[1] = -2.0; x.w_b_rad_s[2] = 3.0;
    model_input_d u = {.vcc_v = af.vcc_v}; /* duty 0, rotors stopped: no torque */
    double L0[3], E0, iw[3], r[3][3];
    mat3_mul_vec_d(mp.inertia_kg_m2, x.w_b_rad_s, iw);
    quat_to_rotm_d(x.q_bw, r);
    mat3_mul_vec_d(r, iw, L0);
    E0 = 0.5 * vec3_dot_d(x.w_b_rad_s, iw);
    for (int k = 0; k < 20000; k++) model_step_rk4_d(&mp, &x, &u, 5e-4);
    double L[3];
    mat3_mul_vec_d(mp.inertia_kg_m2, x.w_b_rad_s, iw);
    quat_to_rotm_d(x.q_bw, r);
    mat3_mul_vec_d(r, iw, L);
    for (int k = 0; k < 3; k++) CHECK_NEAR(L[k], L0[k], 1e-9 * vec3_norm_d(L0));
    CHECK_REL(0.5 * vec3_dot_d(x.w_b_rad_s, iw), E0, 1e-9);
    /* and the body really tumbled (the test is not vacuous) */
    CHECK(fabs(x.w_b_rad_s[0] - 1.0) > 0.01);
}

/* Quaternion: unit after every step; the raw RK4 drift is what renormalising removes. */
TEST(quaternion_stays_unit)
{
    airframe_t af = load("firmware/airframes/quad_x.af");
    model_params_d mp;
    model_params_from_airframe_d(&mp, &af);
    model_state_d x;
    model_state_rest_d(&x);
    x.w_b_rad_s[0] = 5; x.w_b_rad_s[1] = 3; x.w_b_rad_s[2] = -7;
    model_input_d u = {.vcc_v = 12.4, .duty = {0.5, 0.4, 0.3, 0.6}};
    for (int k = 0; k < 5000; k++) {
        model_step_rk4_d(&mp, &x, &u, 1e-3);
        double n = sqrt(x.q_bw[0] * x.q_bw[0] + x.q_bw[1] * x.q_bw[1] + x.q_bw[2] * x.q_bw[2] +
                        x.q_bw[3] * x.q_bw[3]);
        if (fabs(n - 1) > 4e-16) { CHECK_NEAR(n, 1, 4e-16); break; }
    }
}

/* RK4 is fourth order: halving the step divides the error by ~16. */
TEST(rk4_error_falls_16x_when_step_halves)
{
    airframe_t af = load("firmware/airframes/quad_x.af");
    model_params_d mp;
    model_params_from_airframe_d(&mp, &af);
    model_input_d u = {.vcc_v = 12.4, .duty = {0.48, 0.48, 0.46, 0.46}}; /* the pitch command */
    double end[3][AR_STATE_MAX];
    double dts[3] = {8e-3, 4e-3, 1e-3 / 16};
    for (int c = 0; c < 3; c++) {
        int steps = (int)lround(1.0 / dts[c]);
        model_state_d x;
        /* model_step_rk4_d (its renormalisation is O(h^5) too) */
        model_state_rest_d(&x);
        for (int k = 0; k < steps; k++) model_step_rk4_d(&mp, &x, &u, dts[c]);
        memcpy(end[c], model_state_as_array_d(&x), sizeof end[c]);
    }
    double e1 = 0, e2 = 0;
    for (int k = 0; k < 17; k++) {
        e1 = fmax(e1, fabs(end[0][k] - end[2][k]));
        e2 = fmax(e2, fabs(end[1][k] - end[2][k]));
    }
    double ratio = e1 / e2;
    printf("    error at 8 ms %.3g, at 4 ms %.3g, ratio %.2f\n", e1, e2, ratio);
    CHECK(ratio > 13 && ratio < 19, "ratio %g", ratio);
}

/* float and double variants agree to float precision on random states. */
TEST(float_and_double_agree)
{
    const char *files[] = {"firmware/airframes/quad_x.af", "firmware/airframes/tilted_hexa.af",
                           "firmware/airframes/cf21_nano.af", "firmware/airframes/omnicopter.af"};
    unsigned s = 7;
    for (size_t f = 0; f < sizeof files / sizeof files[0]; f++) {
        airframe_t af = load(files[f]);
        model_params_d md;
        model_params_f mf;
        model_params_from_airframe_d(&md, &af);
        model_params_from_airframe_f(&mf, &af);
        double phi_hover = sqrt(af.mass_kg * AR_GRAVITY_M_S2 / af.n_rotors / af.c_lift);
        for (int trial = 0; trial < 50; trial++) {
            model_state_d xd;
            model_state_f xf;
            model_input_d ud = {.vcc_v = af.vcc_v};
            model_input_f uf = {.vcc_v = (float)af.vcc_v};
            double q[4];
            for (int k = 0; k < 4; k++) q[k] = urand(&s, -1, 1);
            quat_normalize_d(q);
            for (int k = 0; k < 3; k++) {
                xd.p_w_m[k] = urand(&s, -5, 5);
                xd.v_b_m_s[k] = urand(&s, -3, 3);
                xd.w_b_rad_s[k] = urand(&s, -4, 4);
            }
            memcpy(xd.q_bw, q, sizeof q);
            for (int i = 0; i < af.n_rotors; i++) {
                xd.phi_rad_s[i] = phi_hover * urand(&s, 0.5, 1.5);
                ud.duty[i] = urand(&s, 0.2, 0.8);
                uf.duty[i] = (float)ud.duty[i];
            }
            float *a = model_state_as_array_f(&xf);
            double *b = model_state_as_array_d(&xd);
            for (int k = 0; k < AR_STATE_MAX; k++) a[k] = (float)b[k];
            /* re-round the double state to the float inputs so both see the same x */
            for (int k = 0; k < AR_STATE_MAX; k++) b[k] = (double)a[k];
            model_state_d dd;
            model_state_f df;
            model_deriv_d(&md, &xd, &ud, &dd);
            model_deriv_f(&mf, &xf, &uf, &df);
            double *pd = model_state_as_array_d(&dd);
            float *pf = model_state_as_array_f(&df);
            for (int blk = 0; blk < 5; blk++) {
                /* compare block-wise, scaled by the block's magnitude */
                static const int lo[5] = {0, 3, 6, 10, 13}, hi[5] = {3, 6, 10, 13, 13 + AR_MAX_ROTORS};
                int end = blk == 4 ? 13 + af.n_rotors : hi[blk];
                double scale = 1e-30;
                for (int k = lo[blk]; k < end; k++) scale = fmax(scale, fabs(pd[k]));
                for (int k = lo[blk]; k < end; k++)
                    if (fabs(pd[k] - pf[k]) > 2e-5 * scale) {
                        CHECK_NEAR(pf[k], pd[k], 2e-5 * scale);
                        break;
                    }
            }
        }
    }
}

/* f(x) + g(x) u from the affine split equals f(x, u) (seed Eq. 16-17 corrected). */
TEST(affine_split_agrees_with_full_derivative)
{
    const char *files[] = {"firmware/airframes/quad_x.af", "firmware/airframes/tilted_hexa.af",
                           "firmware/airframes/omnicopter.af"};
    unsigned s = 11;
    for (size_t f = 0; f < sizeof files / sizeof files[0]; f++) {
        airframe_t af = load(files[f]);
        af.inertia_kg_m2[3] = 0.001; /* with a product of inertia */
        model_params_d mp;
        model_params_from_airframe_d(&mp, &af);
        int n = af.n_rotors;
        for (int trial = 0; trial < 20; trial++) {
            model_state_d x, full, fx;
            model_state_rest_d(&x);
            for (int k = 0; k < 3; k++) {
                x.v_b_m_s[k] = urand(&s, -2, 2);
                x.w_b_rad_s[k] = urand(&s, -3, 3);
            }
            x.q_bw[0] = 0.9; x.q_bw[1] = 0.3; x.q_bw[2] = -0.2; x.q_bw[3] = 0.1;
            quat_normalize_d(x.q_bw);
            model_input_d u = {.vcc_v = 11.7, .f_ext_b_n = {0.1, -0.2, 0.3}, .tau_ext_b_nm = {0.01, 0, -0.02}};
            for (int i = 0; i < n; i++) { x.phi_rad_s[i] = urand(&s, 0, 900); u.duty[i] = urand(&s, 0, 1); }
            static double g[AR_STATE_MAX][AR_MAX_ROTORS];
            model_deriv_d(&mp, &x, &u, &full);
            model_affine_d(&mp, &x, &u, &fx, g);
            double *a = model_state_as_array_d(&full), *b = model_state_as_array_d(&fx);
            for (int r = 0; r < 13 + n; r++) {
                double gu = 0;
                for (int c = 0; c < n; c++) gu += g[r][c] * u.duty[c];
                if (r < 10) CHECK(gu == 0, "row %d of g must be zero", r);
                double scale = fmax(1.0, fabs(a[r]));
                if (fabs(b[r] + gu - a[r]) > 1e-12 * scale) {
                    CHECK_NEAR(b[r] + gu, a[r], 1e-12 * scale);
                    break;
                }
            }
        }
    }
}

/* Rodrigues tilt (Eq. 10-11): axes stay unit, keep their component along n, and
 * turn by exactly theta when perpendicular to n; K_tau follows K_f with the spin. */
TEST(tilt_rotation_keeps_axes_unit_and_orthogonal)
{
    airframe_t af = load("firmware/airframes/quad_x.af");
    unsigned s = 3;
    for (int i = 0; i < 4; i++) {
        double n[3] = {urand(&s, -1, 1), urand(&s, -1, 1), 0}, nn = sqrt(n[0] * n[0] + n[1] * n[1]);
        for (int k = 0; k < 3; k++) af.rotor[i].tilt_axis[k] = n[k] / nn;
    }
    model_params_d mp;
    model_params_from_airframe_d(&mp, &af);
    for (int trial = 0; trial < 100; trial++) {
        double th[AR_MAX_ROTORS];
        for (int i = 0; i < 4; i++) th[i] = urand(&s, -1.5, 1.5);
        model_set_tilt_d(&mp, th);
        for (int i = 0; i < 4; i++) {
            CHECK_NEAR(vec3_norm_d(mp.k_f[i]), 1, 1e-14);
            CHECK_NEAR(vec3_dot_d(mp.k_f[i], mp.tilt_axis[i]), vec3_dot_d(mp.axis0[i], mp.tilt_axis[i]), 1e-14);
            /* axis0 = z is perpendicular to the horizontal n: the angle is theta */
            CHECK_NEAR(acos(fmin(1, vec3_dot_d(mp.k_f[i], mp.axis0[i]))), fabs(th[i]), 1e-7);
            /* and the rotation is right-handed about n: (k0 x k) . n = sin(theta) */
            double c[3];
            vec3_cross_d(mp.axis0[i], mp.k_f[i], c);
            CHECK_NEAR(vec3_dot_d(c, mp.tilt_axis[i]), sin(th[i]), 1e-14);
            for (int k = 0; k < 3; k++) CHECK(mp.k_tau[i][k] == mp.spin[i] * mp.k_f[i][k]);
        }
    }
}

/* Spin convention (seed Eq. 8): cw rotors give +k reaction torque. A quad with
 * its cw rotors (1, 3) driven harder yaws positive; more thrust on the front
 * rotors pitches the nose up (negative rate about body y, y left). */
TEST(spin_and_pitch_directions)
{
    airframe_t af = load("firmware/airframes/quad_x.af");
    model_params_d mp;
    model_params_from_airframe_d(&mp, &af);
    model_state_d x, xd;
    model_state_rest_d(&x);
    for (int i = 0; i < 4; i++) x.phi_rad_s[i] = 500;
    model_input_d yaw = {.vcc_v = 12.4, .duty = {0.48, 0.46, 0.48, 0.46}};
    model_deriv_d(&mp, &x, &yaw, &xd);
    CHECK(xd.w_b_rad_s[2] > 0, "yaw accel %g", xd.w_b_rad_s[2]);
    model_input_d pitch = {.vcc_v = 12.4, .duty = {0.48, 0.48, 0.46, 0.46}};
    x.phi_rad_s[2] = x.phi_rad_s[3] = 480;
    model_deriv_d(&mp, &x, &pitch, &xd);
    CHECK(xd.w_b_rad_s[1] < 0, "pitch accel %g", xd.w_b_rad_s[1]);
}

int main(void)
{
    RUN(steady_rotor_speed_matches_loaded_root);
    RUN(analytic_hover_duty_holds_still);
    RUN(equal_duties_keep_symmetry);
    RUN(torque_free_body_conserves_momentum_and_energy);
    RUN(quaternion_stays_unit);
    RUN(rk4_error_falls_16x_when_step_halves);
    RUN(float_and_double_agree);
    RUN(affine_split_agrees_with_full_derivative);
    RUN(tilt_rotation_keeps_axes_unit_and_orthogonal);
    RUN(spin_and_pitch_directions);
    TEST_MAIN_END();
}
