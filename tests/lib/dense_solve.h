/* tests/lib/dense_solve.h - an exact small linear solve in double for tests
 * that check an allocation against the reduced effectiveness matrix. */
#ifndef TESTS_DENSE_SOLVE_H
#define TESTS_DENSE_SOLVE_H

/* Solve the n x n system (n <= 6) whose augmented matrix is a (column n = the
 * right-hand side) in place by Gaussian elimination with partial pivoting:
 * the solution ends in column n. Returns 0, or -1 when it is singular. */
int test_solve_dense(int n, double a[6][7]);

#endif
