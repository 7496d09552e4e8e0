/* host_sim/benchfit_plot.h - the SVG figure of `anyrotor benchfit`: data
 * against fit in six panels: thrust vs speed, torque vs thrust, speed vs duty
 * (loaded fit and the unloaded Eq. 20 line), effective K_t(alpha), the step
 * responses (measured and the fitted ODE, time from each step), and the
 * speed over the whole log. */
#ifndef HOST_SIM_BENCHFIT_PLOT_H
#define HOST_SIM_BENCHFIT_PLOT_H

#include "host_sim/benchfit_fit.h"

/* 0, or -1 with errno set. */
int bf_plot_svg(const bf_data_t *d, const bf_fit_opts_t *o, const bf_result_t *r, const char *path);

#endif
