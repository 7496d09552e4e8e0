/* host_sim/target_run.c - a scenario flown against a target (target_run.h). */
#include <stdio.h>
#include "host_sim/fly_plot.h"
#include "host_sim/pil_link.h"
#include "host_sim/target_run.h"

int target_run(const char *cmd, const scenario_t *sc, sitl_t *sim, const airframe_t *af, double duration_s,
               double rate_hz, const char *csv, const char *svg, flight_log_t *log, flight_log_t **logp,
               scen_result_t *res, double *wall_s)
{
    *logp = fly_log_begin(log, af->n_rotors, csv, svg);
    double w0 = pil_wall_s();
    if (scenario_run(sc, sim, duration_s, *logp, rate_hz, res, NULL, NULL)) {
        fprintf(stderr, "anyrotor %s: out of memory for the log\n", cmd);
        flight_log_free(log);
        return -1;
    }
    *wall_s = pil_wall_s() - w0;
    if (!res->applicable) {
        printf("%s %s %s: not applicable: %s\n", cmd, af->name, sc->name, res->why);
        flight_log_free(log);
        return 3;
    }
    return 0;
}
