/* host_sim/fly_plot.h - the figure of an `anyrotor fly` run: trajectory
 * against the reference (top view and x, y, z over time), attitude error,
 * rotor speeds and duties, failsafe state and saturation. */
#ifndef HOST_SIM_FLY_PLOT_H
#define HOST_SIM_FLY_PLOT_H
#include "host_sim/flight_log.h"
/* 0, or -1 with errno set. */
int fly_plot(const flight_log_t *log, int n_rotors, const char *title, const char *path);
#endif
