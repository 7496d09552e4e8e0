/* host_sim/fly_plot.h - the figure of an `anyrotor fly` run: trajectory
 * against the reference (top view and x, y, z over time), attitude error,
 * rotor speeds and duties, failsafe state and saturation. */
#ifndef HOST_SIM_FLY_PLOT_H
#define HOST_SIM_FLY_PLOT_H
#include "host_sim/flight_log.h"
/* 0, or -1 with errno set. */
int fly_plot(const flight_log_t *log, int n_rotors, const char *title, const char *path);
/* An empty log for a run that writes a CSV or a figure (csv or svg not NULL):
 * the scenario columns for n_rotors added; returns log, or NULL when neither
 * is wanted (scenario_run then logs nothing). *log is initialised either way,
 * so flight_log_free may always be called. */
flight_log_t *fly_log_begin(flight_log_t *log, int n_rotors, const char *csv, const char *svg);
/* The CSV (csv != NULL) and the figure (svg != NULL) of a run, each reported
 * as "  wrote F" on stdout or as "anyrotor CMD: cannot write F: why" on
 * stderr. Returns 0, or 1 when a file could not be written. */
int fly_write_outputs(const flight_log_t *log, int n_rotors, const char *title, const char *csv, const char *svg,
                      const char *cmd);
#endif
