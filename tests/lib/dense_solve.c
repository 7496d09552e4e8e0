/* tests/lib/dense_solve.c - see dense_solve.h. */
#include <math.h>
#include "tests/lib/dense_solve.h"

int test_solve_dense(int n, double a[6][7])
{
    for (int c = 0; c < n; c++) {
        int p = c;
        for (int r = c + 1; r < n; r++)
            if (fabs(a[r][c]) > fabs(a[p][c])) p = r;
        for (int k = 0; k <= n; k++) { double t = a[c][k]; a[c][k] = a[p][k]; a[p][k] = t; }
        if (fabs(a[c][c]) < 1e-12) return -1;
        for (int r = 0; r < n; r++)
            if (r != c) {
                double f = a[r][c] / a[c][c];
                for (int k = 0; k <= n; k++) a[r][k] -= f * a[c][k];
            }
    }
    for (int c = 0; c < n; c++) a[c][n] /= a[c][c];
    return 0;
}
