/* host_sim/open_loop.h - the seed's Section 4 experiment as a function: the
 * plant alone under constant duties from rest, logged at a fixed rate. Used by
 * `anyrotor open-loop`, `make sim` and the fidelity tests. */
#ifndef HOST_SIM_OPEN_LOOP_H
#define HOST_SIM_OPEN_LOOP_H

#include "host_sim/flight_log.h"
#include "host_sim/plant.h"

#define OPEN_LOOP_DEFAULT_DT_S 1e-4
#define OPEN_LOOP_MAX_ANGLE_STEP_RAD 0.01  /* at most this much rotation per RK4 step */
#define OPEN_LOOP_STEPS_PER_TAU 50.0       /* at least this many steps per motor time constant */

typedef struct {
    double duty[AR_MAX_ROTORS];
    double duration_s;
    double rate_hz;          /* log rate: rows at t = k / rate_hz, k = 0 .. duration * rate */
    double dt_s;             /* requested step; shortened to a 50th of the fastest motor
                                time constant, rounded so that rows land on steps, and
                                shortened while the body spins fast */
    plant_extras_t extras;
} open_loop_cfg_t;

/* Run; fills *p (final state) and *log (rows, must be initialised empty).
 * Returns 0, or -1 on a bad configuration or out of memory. */
int open_loop_run(const airframe_t *af, const open_loop_cfg_t *cfg, plant_t *p, flight_log_t *log);

/* The step open_loop_run uses for cfg on this airframe (before any shortening
 * for fast rotation) and the whole number of steps per logged row. */
double open_loop_step_s(const airframe_t *af, const open_loop_cfg_t *cfg, long *steps_per_row);

#endif
