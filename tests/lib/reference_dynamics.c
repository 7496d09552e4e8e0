/* tests/lib/reference_dynamics.c - see reference_dynamics.h. */
#include <math.h>
#include <string.h>
#include "tests/lib/reference_dynamics.h"

static void solve3(double a[3][3], double b[3], double x[3])
{
    /* Gaussian elimination with partial pivoting */
    for (int c = 0; c < 3; c++) {
        int piv = c;
        for (int r = c + 1; r < 3; r++)
            if (fabs(a[r][c]) > fabs(a[piv][c])) piv = r;
        for (int k = 0; k < 3; k++) { double t = a[c][k]; a[c][k] = a[piv][k]; a[piv][k] = t; }
        double t = b[c]; b[c] = b[piv]; b[piv] = t;
        for (int r = c + 1; r < 3; r++) {
            double f = a[r][c] / a[c][c];
            for (int k = c; k < 3; k++) a[r][k] -= f * a[c][k];
            b[r] -= f * b[c];
        }
    }
    for (int r = 2; r >= 0; r--) {
        double s = b[r];
        for (int k = r + 1; k < 3; k++) s -= a[r][k] * x[k];
        x[r] = s / a[r][r];
    }
}

void ref_deriv(const ref_problem_t *pr, const double *x, double *xdot)
{
    const airframe_t *af = pr->af;
    int n = af->n_rotors;
    const double *p = x, *v = x + 3, *q = x + 6, *w = x + 10, *phi = x + 13;
    (void)p;
    double qw = q[0], qx = q[1], qy = q[2], qz = q[3];
    double nq = sqrt(qw * qw + qx * qx + qy * qy + qz * qz);
    qw /= nq; qx /= nq; qy /= nq; qz /= nq;
    double R[3][3] = {
        {qw * qw + qx * qx - qy * qy - qz * qz, 2 * (qx * qy - qw * qz), 2 * (qx * qz + qw * qy)},
        {2 * (qx * qy + qw * qz), qw * qw - qx * qx + qy * qy - qz * qz, 2 * (qy * qz - qw * qx)},
        {2 * (qx * qz - qw * qy), 2 * (qy * qz + qw * qx), qw * qw - qx * qx - qy * qy + qz * qz},
    };
    /* rotor rows and the wrench, Eq. 9 in its own form */
    double f[3] = {0, 0, 0}, tau[3] = {0, 0, 0};
    for (int i = 0; i < n; i++) {
        double lift = af->c_lift * phi[i] * phi[i];
        double motor = af->k_t / af->r_motor_ohm * (af->vcc_v * pr->duty[i] - af->k_t * phi[i]);
        double phidot = (motor - af->kappa_m * lift) / af->j_rotor_kg_m2;
        xdot[13 + i] = phidot;
        const double *k = pr->k[i], *r = af->rotor[i].pos_m;
        double s = (double)af->rotor[i].spin;
        double rxk[3] = {r[1] * k[2] - r[2] * k[1], r[2] * k[0] - r[0] * k[2], r[0] * k[1] - r[1] * k[0]};
        double yaw = af->kappa_m * lift + af->j_rotor_kg_m2 * phidot;
        for (int c = 0; c < 3; c++) {
            f[c] += k[c] * lift;
            tau[c] += rxk[c] * lift + s * k[c] * yaw;
        }
    }
    for (int r = 0; r < 3; r++) xdot[r] = R[r][0] * v[0] + R[r][1] * v[1] + R[r][2] * v[2];
    double gw[3] = {0, 0, -AR_GRAVITY_M_S2};
    double wxv[3] = {w[1] * v[2] - w[2] * v[1], w[2] * v[0] - w[0] * v[2], w[0] * v[1] - w[1] * v[0]};
    for (int r = 0; r < 3; r++)
        xdot[3 + r] = f[r] / af->mass_kg - wxv[r] + (R[0][r] * gw[0] + R[1][r] * gw[1] + R[2][r] * gw[2]);
    double Om[4][4] = {
        {0, -w[0], -w[1], -w[2]},
        {w[0], 0, w[2], -w[1]},
        {w[1], -w[2], 0, w[0]},
        {w[2], w[1], -w[0], 0},
    };
    for (int r = 0; r < 4; r++)
        xdot[6 + r] = 0.5 * (Om[r][0] * q[0] + Om[r][1] * q[1] + Om[r][2] * q[2] + Om[r][3] * q[3]);
    const double *in = af->inertia_kg_m2;
    double I[3][3] = {{in[0], -in[3], -in[4]}, {-in[3], in[1], -in[5]}, {-in[4], -in[5], in[2]}};
    double Iw[3];
    for (int r = 0; r < 3; r++) Iw[r] = I[r][0] * w[0] + I[r][1] * w[1] + I[r][2] * w[2];
    double rhs[3] = {tau[0] - (w[1] * Iw[2] - w[2] * Iw[1]), tau[1] - (w[2] * Iw[0] - w[0] * Iw[2]),
                     tau[2] - (w[0] * Iw[1] - w[1] * Iw[0])};
    solve3(I, rhs, xdot + 10);
}

void ref_integrate(const ref_problem_t *pr, double *x, double t0, double t1, double tol)
{
    /* Dormand-Prince 5(4) coefficients */
    static const double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
    static const double a21 = 1.0 / 5;
    static const double a31 = 3.0 / 40, a32 = 9.0 / 40;
    static const double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
    static const double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                        a54 = -212.0 / 729;
    static const double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247,
                        a64 = 49.0 / 176, a65 = -5103.0 / 18656;
    static const double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192, b5 = -2187.0 / 6784,
                        b6 = 11.0 / 84;
    static const double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920,
                        e5 = -17253.0 / 339200, e6 = 22.0 / 525, e7 = -1.0 / 40;
    (void)c2; (void)c3; (void)c4; (void)c5;
    int n = 13 + pr->af->n_rotors;
    double k1[32], k2[32], k3[32], k4[32], k5[32], k6[32], k7[32], y[32], xn[32];
    double t = t0, h = 1e-4;
    ref_deriv(pr, x, k1);
    while (t < t1) {
        if (t + h > t1) h = t1 - t;
        for (int i = 0; i < n; i++) y[i] = x[i] + h * a21 * k1[i];
        ref_deriv(pr, y, k2);
        for (int i = 0; i < n; i++) y[i] = x[i] + h * (a31 * k1[i] + a32 * k2[i]);
        ref_deriv(pr, y, k3);
        for (int i = 0; i < n; i++) y[i] = x[i] + h * (a41 * k1[i] + a42 * k2[i] + a43 * k3[i]);
        ref_deriv(pr, y, k4);
        for (int i = 0; i < n; i++)
            y[i] = x[i] + h * (a51 * k1[i] + a52 * k2[i] + a53 * k3[i] + a54 * k4[i]);
        ref_deriv(pr, y, k5);
        for (int i = 0; i < n; i++)
            y[i] = x[i] + h * (a61 * k1[i] + a62 * k2[i] + a63 * k3[i] + a64 * k4[i] + a65 * k5[i]);
        ref_deriv(pr, y, k6);
        for (int i = 0; i < n; i++)
            xn[i] = x[i] + h * (b1 * k1[i] + b3 * k3[i] + b4 * k4[i] + b5 * k5[i] + b6 * k6[i]);
        ref_deriv(pr, xn, k7);
        double err = 0;
        for (int i = 0; i < n; i++) {
            double e = h * (e1 * k1[i] + e3 * k3[i] + e4 * k4[i] + e5 * k5[i] + e6 * k6[i] + e7 * k7[i]);
            double sc = tol + tol * fmax(fabs(x[i]), fabs(xn[i]));
            double r = e / sc;
            err += r * r;
        }
        err = sqrt(err / n);
        if (err <= 1.0) {
            t += h;
            memcpy(x, xn, (size_t)n * sizeof(double));
            memcpy(k1, k7, (size_t)n * sizeof(double));
        }
        double fac = err > 0 ? 0.9 * pow(err, -0.2) : 5.0;
        if (fac > 5.0) fac = 5.0;
        if (fac < 0.2) fac = 0.2;
        h *= fac;
        if (h < 1e-12) h = 1e-12;
    }
}
