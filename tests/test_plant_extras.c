/* tests/test_plant_extras.c - the plant's extra wrench (host_sim/plant.h,
 * plant_extra_wrench) and its dynamics against second methods:
 *  - rotor drag, worked rotor by rotor in the plant (fd_i = -c phi_i P_i (v
 *    + w x p_i), torque p_i x fd_i), against its sum in closed form for the
 *    frames whose rotors share one axis k: F = -c P (Phi v + w x S), tau =
 *    -c (S x P v + M w), Phi = sum phi_i, S = sum phi_i p_i, M = sum phi_i
 *    M_i, M_i = -[p_i]x P [p_i]x;
 *  - the rotor gyroscopic torque on frames whose rotors are not all along
 *    body z (tilted_hexa, omnicopter): +w x sum J phi_i k*_i with k*_i = spin_i
 *    k_i taken from the airframe file;
 *  - angular momentum: with no aerodynamic torque (C_L = kappa = 0) the
 *    body and its rotors are a free system, so L^w = R (I w - sum J phi_i k*_i)
 *    stays constant while the body tumbles and the motors change speed. */
#include <math.h>
#include <stdio.h>
#include "host_sim/airframe_file.h"
#include "host_sim/plant.h"
#include "tests/harness.h"

static int load(const char *name, airframe_t *af)
{
    char path[128], err[256];
    snprintf(path, sizeof path, "firmware/airframes/%s.af", name);
    if (airframe_load(path, af, err, sizeof err)) {
        printf("%s\n", err);
        return -1;
    }
    return 0;
}

static void cross(const double a[3], const double b[3], double o[3])
{
    double x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2], z = a[0] * b[1] - a[1] * b[0];
    o[0] = x; o[1] = y; o[2] = z;
}

static double dot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* a spinning, tumbling, moving state with unequal rotor speeds */
static void test_state(plant_t *p)
{
    const double w0[3] = {0.5, -0.3, 0.8}, v0[3] = {1.0, -2.0, 0.5};
    for (int k = 0; k < 3; k++) {
        p->x.w_b_rad_s[k] = w0[k];
        p->x.v_b_m_s[k] = v0[k];
    }
    for (int i = 0; i < p->af.n_rotors; i++) p->x.phi_rad_s[i] = 600.0 + 37.0 * i + 23.0 * (i * i % 5);
}

static plant_t pl;

TEST(rotor_drag_equals_its_closed_form_sum)
{
    const char *names[] = {"quad_x", "hexa_x", "octo_x", "cf21_nano", "y6"};
    for (int n = 0; n < 5; n++) {
        airframe_t af;
        CHECK(load(names[n], &af) == 0, "load %s", names[n]);
        CHECK(af.drag_rotor_coef > 0, "%s has no rotor drag to test", names[n]);
        plant_extras_t ex = {.drag = 1};
        plant_init(&pl, &af, &ex);
        test_state(&pl);
        double f[3], tau[3];
        plant_extra_wrench(&pl, &pl.x, f, tau);
        /* the closed form, from the airframe file */
        const double *k = af.rotor[0].axis, c = af.drag_rotor_coef, *v = pl.x.v_b_m_s, *w = pl.x.w_b_rad_s;
        double phi_sum = 0, S[3] = {0, 0, 0}, M[3][3] = {{0}}, P[3][3];
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) P[a][b] = (a == b) - k[a] * k[b];
        for (int i = 0; i < af.n_rotors; i++) {
            const double *r = af.rotor[i].pos_m, phi = pl.x.phi_rad_s[i];
            for (int a = 0; a < 3; a++) CHECK(af.rotor[i].axis[a] == k[a], "%s: rotor %d off the common axis", names[n], i);
            double X[3][3] = {{0, -r[2], r[1]}, {r[2], 0, -r[0]}, {-r[1], r[0], 0}};
            phi_sum += phi;
            for (int a = 0; a < 3; a++) S[a] += phi * r[a];
            for (int a = 0; a < 3; a++)
                for (int b = 0; b < 3; b++) {
                    double acc = 0;
                    for (int m = 0; m < 3; m++)
                        for (int q = 0; q < 3; q++) acc += X[a][m] * P[m][q] * X[q][b];
                    M[a][b] -= phi * acc;
                }
        }
        double wxs[3], y[3], pv[3], sxpv[3];
        cross(w, S, wxs);
        for (int a = 0; a < 3; a++) y[a] = phi_sum * v[a] + wxs[a];
        for (int a = 0; a < 3; a++) pv[a] = dot(P[a], v);
        cross(S, pv, sxpv);
        double scale = 0;
        for (int a = 0; a < 3; a++) {
            double f_want = -c * dot(P[a], y) - af.drag_body_n_s_m * v[a];
            double tau_want = -c * (sxpv[a] + dot(M[a], w));
            CHECK_NEAR(f[a], f_want, 1e-12 * fabs(c * phi_sum) * 10);
            CHECK_NEAR(tau[a], tau_want, 1e-12 * fabs(c * phi_sum) * 10);
            scale = fmax(scale, fabs(tau_want));
        }
        CHECK(scale > 1e-4 * c * phi_sum, "%s: the test torque must not vanish (%g)", names[n], scale);
    }
}

TEST(gyroscopic_torque_on_tilted_rotors)
{
    const char *names[] = {"tilted_hexa", "omnicopter"};
    for (int n = 0; n < 2; n++) {
        airframe_t af;
        CHECK(load(names[n], &af) == 0, "load %s", names[n]);
        plant_extras_t ex = {.gyro = 1};
        plant_init(&pl, &af, &ex);
        test_state(&pl);
        double h[3] = {0, 0, 0}, off_z = 0;
        for (int i = 0; i < af.n_rotors; i++) {
            const double *k = af.rotor[i].axis;
            for (int a = 0; a < 3; a++) h[a] += af.j_rotor_kg_m2 * pl.x.phi_rad_s[i] * af.rotor[i].spin * k[a];
            off_z = fmax(off_z, hypot(k[0], k[1]));
        }
        CHECK(off_z > 0.5, "%s: rotors off body z", names[n]);
        CHECK(hypot(h[0], h[1]) > 1e-3, "%s: the rotors' momentum has a part off body z (%g %g)", names[n], h[0], h[1]);
        double want[3], f[3], tau[3];
        cross(pl.x.w_b_rad_s, h, want);
        plant_extra_wrench(&pl, &pl.x, f, tau);
        for (int a = 0; a < 3; a++) {
            CHECK_NEAR(tau[a], want[a], 1e-12);
            CHECK(f[a] == 0.0, "%s: no force from the gyro extra", names[n]);
        }
        /* and off: nothing */
        pl.ex.gyro = 0;
        plant_extra_wrench(&pl, &pl.x, f, tau);
        for (int a = 0; a < 3; a++) CHECK(tau[a] == 0.0 && f[a] == 0.0, "%s: gyro off", names[n]);
    }
}

/* L^w = R(q) (I w - sum J phi_i k*_i), I from the file (Eq. 5: products negated) */
static void momentum_w(const airframe_t *af, const plant_t *p, double l_w[3])
{
    const double *in = af->inertia_kg_m2, *w = p->x.w_b_rad_s, *q = p->x.q_bw;
    double I[3][3] = {{in[0], -in[3], -in[4]}, {-in[3], in[1], -in[5]}, {-in[4], -in[5], in[2]}}, l[3];
    for (int a = 0; a < 3; a++) l[a] = dot(I[a], w);
    for (int i = 0; i < af->n_rotors; i++)
        for (int a = 0; a < 3; a++) l[a] -= af->j_rotor_kg_m2 * p->x.phi_rad_s[i] * af->rotor[i].spin * af->rotor[i].axis[a];
    /* R(q) l = l + 2 w_q (u x l) + 2 u x (u x l), u = vec(q) */
    double u[3] = {q[1], q[2], q[3]}, t[3], ut[3];
    cross(u, l, t);
    for (int a = 0; a < 3; a++) t[a] *= 2;
    cross(u, t, ut);
    for (int a = 0; a < 3; a++) l_w[a] = l[a] + q[0] * t[a] + ut[a];
}

TEST(angular_momentum_of_body_and_rotors_is_conserved)
{
    const char *names[] = {"tilted_hexa", "omnicopter", "quad_x"};
    for (int n = 0; n < 3; n++) {
        airframe_t af;
        CHECK(load(names[n], &af) == 0, "load %s", names[n]);
        af.c_lift = 0; /* no thrust and no drag torque: a free system */
        af.kappa_m = 0;
        plant_extras_t ex = {.gyro = 1};
        CHECK(plant_init(&pl, &af, &ex) == 0, "%s: plant", names[n]);
        test_state(&pl);
        pl.x.w_b_rad_s[0] = 2.0; /* a brisk tumble */
        double duty[AR_MAX_ROTORS];
        for (int i = 0; i < af.n_rotors; i++) duty[i] = 0.2 + 0.1 * (i % 4); /* the motors change speed too */
        plant_set_duty(&pl, duty);
        double l0[3], l1[3];
        momentum_w(&af, &pl, l0);
        double phi0 = pl.x.phi_rad_s[0], q0 = pl.x.q_bw[0];
        for (int s = 0; s < 2000; s++) plant_step(&pl, 5e-4);
        momentum_w(&af, &pl, l1);
        double nl = sqrt(dot(l0, l0));
        for (int a = 0; a < 3; a++) CHECK_NEAR(l1[a], l0[a], 1e-9 * nl);
        /* the test has teeth: the body turned and the rotors sped up or down */
        CHECK(fabs(pl.x.q_bw[0] - q0) > 0.1, "%s: the body turned (%g -> %g)", names[n], q0, pl.x.q_bw[0]);
        CHECK(fabs(pl.x.phi_rad_s[0] - phi0) > 50, "%s: rotor 1 changed speed (%g -> %g)", names[n], phi0,
              pl.x.phi_rad_s[0]);
        /* without the gyroscopic term the total is not conserved: the term matters here */
        plant_init(&pl, &af, NULL);
        test_state(&pl);
        pl.x.w_b_rad_s[0] = 2.0;
        plant_set_duty(&pl, duty);
        for (int s = 0; s < 2000; s++) plant_step(&pl, 5e-4);
        momentum_w(&af, &pl, l1);
        double dl = 0;
        for (int a = 0; a < 3; a++) dl = fmax(dl, fabs(l1[a] - l0[a]));
        CHECK(dl > 1e-4 * nl, "%s: without the gyro extra L drifts by only %g", names[n], dl);
    }
}

int main(void)
{
    RUN(rotor_drag_equals_its_closed_form_sum);
    RUN(gyroscopic_torque_on_tilted_rotors);
    RUN(angular_momentum_of_body_and_rotors_is_conserved);
    TEST_MAIN_END();
}
