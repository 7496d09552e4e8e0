/* host_sim/benchfit_lsq.h - small dense linear least squares with the
 * parameter covariance, for the bench fits (host only, heap allowed).
 *
 * min |A x - y|^2 by Householder QR on column-scaled A (no normal equations,
 * so phi and phi^2 columns of very different size stay accurate). The
 * covariance is sigma^2 (A^T A)^-1 with sigma^2 = SSR / (n - p), its variances
 * raised where the heteroscedasticity-consistent (HC1) estimate
 * (A^T A)^-1 A^T diag(e^2) A (A^T A)^-1 n/(n-p) is larger (bench noise grows
 * with the signal); the 95 % half-width is t_{0.975, n-p} sqrt(cov_ii). */
#ifndef HOST_SIM_BENCHFIT_LSQ_H
#define HOST_SIM_BENCHFIT_LSQ_H

#include <stddef.h>

#define BF_LSQ_MAX 4

typedef struct {
    int p;                              /* parameters */
    size_t n;                           /* points */
    double x[BF_LSQ_MAX];               /* estimate */
    double cov[BF_LSQ_MAX][BF_LSQ_MAX]; /* sigma^2 (A^T A)^-1, variances at least HC1 */
    double ci95[BF_LSQ_MAX];            /* half-width of the 95 % interval */
    double rms;                         /* sqrt(SSR / n): the fit residual */
    double sigma;                       /* sqrt(SSR / (n - p)) */
} bf_lsq_t;

/* A is n x p row-major. Returns 0, -1 when n <= p (no degree of freedom left)
 * or -2 when the columns are (numerically) dependent. */
int bf_lsq_solve(const double *a, const double *y, size_t n, int p, bf_lsq_t *out);

/* Student-t 0.975 quantile for dof degrees of freedom (table to 30, then a
 * Cornish-Fisher expansion; 1.96 in the limit). */
double bf_t975(double dof);

#endif
