/* host_sim/benchfit_lsq.c - Householder least squares with covariance (benchfit_lsq.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "host_sim/benchfit_lsq.h"

double bf_t975(double dof)
{
    static const double T[31] = {0,      12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365,
                                 2.306,  2.262,  2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
                                 2.120,  2.110,  2.101, 2.093, 2.086, 2.080, 2.074, 2.069,
                                 2.064,  2.060,  2.056, 2.052, 2.048, 2.045, 2.042};
    if (!(dof >= 1)) return INFINITY;
    if (dof <= 30) return T[(int)dof];
    const double z = 1.959963984540054;
    return z + (z * z * z + z) / (4 * dof) + (5 * pow(z, 5) + 16 * z * z * z + 3 * z) / (96 * dof * dof);
}

int bf_lsq_solve(const double *a, const double *y, size_t n, int p, bf_lsq_t *out)
{
    memset(out, 0, sizeof *out);
    out->p = p;
    out->n = n;
    if (p < 1 || p > BF_LSQ_MAX || n <= (size_t)p) return -1;
    double *q = malloc(n * (size_t)p * sizeof *q), *b = malloc(n * sizeof *b);
    if (!q || !b) {
        free(q);
        free(b);
        return -1;
    }
    /* column scaling */
    double scale[BF_LSQ_MAX];
    for (int j = 0; j < p; j++) {
        double s = 0;
        for (size_t i = 0; i < n; i++) s += a[i * (size_t)p + j] * a[i * (size_t)p + j];
        scale[j] = sqrt(s);
        if (!(scale[j] > 0) || !isfinite(scale[j])) {
            free(q);
            free(b);
            return -2;
        }
    }
    for (size_t i = 0; i < n; i++) {
        for (int j = 0; j < p; j++) q[i * (size_t)p + j] = a[i * (size_t)p + j] / scale[j];
        b[i] = y[i];
    }
    /* Householder: Q^T A = R (upper p x p in the first rows), Q^T y in b */
    double r[BF_LSQ_MAX][BF_LSQ_MAX];
    memset(r, 0, sizeof r);
    double rmax = 0;
    int rc = 0;
    for (int k = 0; k < p && rc == 0; k++) {
        double norm = 0;
        for (size_t i = (size_t)k; i < n; i++) norm += q[i * (size_t)p + k] * q[i * (size_t)p + k];
        norm = sqrt(norm);
        double akk = q[(size_t)k * (size_t)p + k];
        double alpha = akk > 0 ? -norm : norm;
        double v0 = akk - alpha;
        double vnorm2 = v0 * v0 + (norm * norm - akk * akk);
        if (!(fabs(alpha) > 1e-12 * (rmax > 1 ? rmax : 1)) || !(vnorm2 > 0)) {
            rc = -2;
            break;
        }
        q[(size_t)k * (size_t)p + k] = v0; /* v = (v0, a_{k+1..n-1,k}) */
        for (int j = k + 1; j < p; j++) {
            double dot = 0;
            for (size_t i = (size_t)k; i < n; i++) dot += q[i * (size_t)p + k] * q[i * (size_t)p + j];
            double f = 2 * dot / vnorm2;
            for (size_t i = (size_t)k; i < n; i++) q[i * (size_t)p + j] -= f * q[i * (size_t)p + k];
        }
        double dot = 0;
        for (size_t i = (size_t)k; i < n; i++) dot += q[i * (size_t)p + k] * b[i];
        double f = 2 * dot / vnorm2;
        for (size_t i = (size_t)k; i < n; i++) b[i] -= f * q[i * (size_t)p + k];
        r[k][k] = alpha;
        for (int j = k + 1; j < p; j++) r[k][j] = q[(size_t)k * (size_t)p + j];
        if (fabs(alpha) > rmax) rmax = fabs(alpha);
    }
    if (rc == 0)
        for (int k = 0; k < p; k++)
            if (!(fabs(r[k][k]) > 1e-10 * rmax)) rc = -2;
    if (rc == 0) {
        /* R z = (Q^T y)_{0..p-1}; x = z / scale */
        double z[BF_LSQ_MAX];
        for (int k = p - 1; k >= 0; k--) {
            double s = b[k];
            for (int j = k + 1; j < p; j++) s -= r[k][j] * z[j];
            z[k] = s / r[k][k];
        }
        for (int j = 0; j < p; j++) out->x[j] = z[j] / scale[j];
        /* residuals from the original data */
        double ssr = 0;
        for (size_t i = 0; i < n; i++) {
            double e = y[i];
            for (int j = 0; j < p; j++) e -= a[i * (size_t)p + j] * out->x[j];
            ssr += e * e;
        }
        out->rms = sqrt(ssr / (double)n);
        out->sigma = sqrt(ssr / (double)(n - (size_t)p));
        /* (A_s^T A_s)^-1 = R^-1 R^-T, then unscale */
        double ri[BF_LSQ_MAX][BF_LSQ_MAX];
        memset(ri, 0, sizeof ri);
        for (int c = 0; c < p; c++) {
            for (int k = p - 1; k >= 0; k--) {
                double s = (k == c) ? 1.0 : 0.0;
                for (int j = k + 1; j < p; j++) s -= r[k][j] * ri[j][c];
                ri[k][c] = s / r[k][k];
            }
        }
        double t = bf_t975((double)(n - (size_t)p));
        double ainv[BF_LSQ_MAX][BF_LSQ_MAX]; /* (A^T A)^-1 in the original units */
        for (int i = 0; i < p; i++)
            for (int j = 0; j < p; j++) {
                double s = 0;
                for (int k = 0; k < p; k++) s += ri[i][k] * ri[j][k];
                ainv[i][j] = s / (scale[i] * scale[j]);
                out->cov[i][j] = out->sigma * out->sigma * ainv[i][j];
            }
        /* heteroscedasticity-consistent (HC1, White) covariance: bench noise grows
         * with the signal, which sigma^2 (A^T A)^-1 alone understates */
        double meat[BF_LSQ_MAX][BF_LSQ_MAX];
        memset(meat, 0, sizeof meat);
        for (size_t r_ = 0; r_ < n; r_++) {
            double e = y[r_];
            for (int j = 0; j < p; j++) e -= a[r_ * (size_t)p + j] * out->x[j];
            for (int i = 0; i < p; i++)
                for (int j = 0; j < p; j++) meat[i][j] += e * e * a[r_ * (size_t)p + i] * a[r_ * (size_t)p + j];
        }
        double infl[BF_LSQ_MAX];
        for (int i = 0; i < p; i++) {
            double hc = 0;
            for (int k = 0; k < p; k++)
                for (int l = 0; l < p; l++) hc += ainv[i][k] * meat[k][l] * ainv[l][i];
            hc *= (double)n / (double)(n - (size_t)p);
            infl[i] = (out->cov[i][i] > 0 && hc > out->cov[i][i]) ? sqrt(hc / out->cov[i][i]) : 1.0;
        }
        for (int i = 0; i < p; i++)
            for (int j = 0; j < p; j++) out->cov[i][j] *= infl[i] * infl[j];
        for (int i = 0; i < p; i++) out->ci95[i] = t * sqrt(out->cov[i][i]);
    }
    free(q);
    free(b);
    return rc;
}
