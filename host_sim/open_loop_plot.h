/* host_sim/open_loop_plot.h - the seed's Figures 2-4 panels from a flight log. */
#ifndef HOST_SIM_OPEN_LOOP_PLOT_H
#define HOST_SIM_OPEN_LOOP_PLOT_H
#include "host_sim/flight_log.h"
int open_loop_plot(const flight_log_t *log, int n_rotors, const char *title, const char *path);
#endif
