/* tests/lib/reference_dynamics.h - an independent second implementation of
 * DESIGN.md section 3's equations, for the fidelity tests only.
 *
 * Written apart from model/ on purpose, in other forms: the quaternion rate by
 * the matrix Omega(omega) of Eq. 4 re-ordered for [w,x,y,z], the body torque by
 * Eq. 9's K_tau (kappa C_L phi^2 + J phi') rather than the motor torque, the
 * angular acceleration by solving I w' = tau - w x I w with Gaussian
 * elimination, and an adaptive Dormand-Prince 5(4) integrator with a tight
 * tolerance. Agreement with the product is then evidence, not an echo. */
#ifndef TESTS_REFERENCE_DYNAMICS_H
#define TESTS_REFERENCE_DYNAMICS_H

#include "model/airframe.h"

typedef struct {
    const airframe_t *af;
    double duty[AR_MAX_ROTORS];
    double k[AR_MAX_ROTORS][3];   /* thrust axes (may be tilted by the caller) */
} ref_problem_t;

/* x = p(3) v(3) q(4) w(3) phi(N) */
void ref_deriv(const ref_problem_t *pr, const double *x, double *xdot);

/* Integrate from t0 to t1 with Dormand-Prince 5(4), relative/absolute tolerance tol. */
void ref_integrate(const ref_problem_t *pr, double *x, double t0, double t1, double tol);

#endif
