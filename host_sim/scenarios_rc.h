/* host_sim/scenarios_rc.h - the scenarios flown by a pilot with a radio
 * (rc-acro, rc-angle, rc-failsafe): their stick inputs go through the
 * simulated receiver (host_sim/rc_sim.h) and the firmware's RC path. The
 * table of host_sim/scenarios.c lists them; scenario_run creates the radio
 * for those whose applies is rc_scen_applies (scen_is_rc). */
#ifndef HOST_SIM_SCENARIOS_RC_H
#define HOST_SIM_SCENARIOS_RC_H

#include <stddef.h>
#include "host_sim/scenarios.h"

int rc_scen_applies(scen_run_t *r, char *why, size_t n);
static inline int scen_is_rc(const scenario_t *sc) { return sc->applies == rc_scen_applies; }
void rc_acro_tick(scen_run_t *r, double t);
void rc_acro_finish(scen_run_t *r);
void rc_angle_tick(scen_run_t *r, double t);
void rc_angle_finish(scen_run_t *r);
void rc_failsafe_tick(scen_run_t *r, double t);
void rc_failsafe_finish(scen_run_t *r);

#endif
