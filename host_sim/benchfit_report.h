/* host_sim/benchfit_report.h - the text report of `anyrotor benchfit`: every
 * estimate with its 95 % interval and fit residual, the effective K_t(alpha)
 * table, the step responses, and the airframe keys ready to paste. */
#ifndef HOST_SIM_BENCHFIT_REPORT_H
#define HOST_SIM_BENCHFIT_REPORT_H

#include <stdio.h>
#include "host_sim/benchfit_fit.h"

void bf_report(FILE *f, const bf_data_t *d, const bf_fit_opts_t *o, const bf_result_t *r);

/* The airframe lines: c_lift, kappa, k_t, r_motor, j_rotor (a '#' line saying
 * why for each one the data could not identify). */
void bf_report_keys(FILE *f, const bf_data_t *d, const bf_result_t *r);

#endif
