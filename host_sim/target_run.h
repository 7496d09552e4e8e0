/* host_sim/target_run.h - flying a scenario with the firmware on a target
 * (anyrotor pil, anyrotor hitl): sim's fc_step_fn already set to the target's
 * period, the log that --csv / --svg ask for, the wall time it took. */
#ifndef HOST_SIM_TARGET_RUN_H
#define HOST_SIM_TARGET_RUN_H

#include "host_sim/flight_log.h"
#include "host_sim/scenarios.h"
#include "host_sim/sitl.h"

/* 0: flown (*res, *wall_s; the caller ends and frees *log); 3: the scenario
 * does not apply (said on stdout); -1: out of memory (said on stderr). On a
 * non-zero return the log is freed. cmd names the command in the messages. */
int target_run(const char *cmd, const scenario_t *sc, sitl_t *sim, const airframe_t *af, double duration_s,
               double rate_hz, const char *csv, const char *svg, flight_log_t *log, flight_log_t **logp,
               scen_result_t *res, double *wall_s);

#endif
