/* host_sim/fly_plot.h - the figure of an `anyrotor fly` run: trajectory
 * against the reference (top view and x, y, z over time), attitude error,
 * rotor speeds and duties, failsafe state and saturation. */
#ifndef HOST_SIM_FLY_PLOT_H
#define HOST_SIM_FLY_PLOT_H
#include "host_sim/flight_log.h"
/* 0, or -1 with errno set. */
int fly_plot(const flight_log_t *log, int n_rotors, const char *title, const char *path);
/* The CSV (csv != NULL) and the figure (svg != NULL) of a run, each reported
 * as "  wrote F" on stdout or as "anyrotor CMD: cannot write F: why" on
 * stderr. Returns 0, or 1 when a file could not be written. */
int fly_write_outputs(const flight_log_t *log, int n_rotors, const char *title, const char *csv, const char *svg,
                      const char *cmd);
#endif
