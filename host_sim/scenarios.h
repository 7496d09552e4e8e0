/* host_sim/scenarios.h - the SITL flights of `anyrotor fly` and the scenario
 * tests: each scenario is a script of commands and events (motor cut, gust,
 * link loss) over time, plus the metrics that judge it.
 *
 * Every scenario starts disarmed on the floor at the origin: sensors settle
 * (gyro bias averaging) until t = 1 s, the pilot arms at 1 s and asks for
 * (0, 0, 1) m at 1.5 s; the scenario's own part starts at SCEN_T0 = 6 s.
 * Generic metrics over the scenario's window: RMS and maximum distance of the
 * true position from the reference the firmware tracks (its setpoint, or the
 * smoothed waypoint reference), attitude error (true against wanted: the
 * thrust-axis angle for an airframe that must tilt to push sideways, the
 * whole rotation for a fully actuated one), share of control periods with
 * the mixer saturated or a wrench axis unmet, energy drawn from the battery
 * over the run (plant). Scenario items (settling times, altitude loss, ...)
 * follow, by name. */
#ifndef HOST_SIM_SCENARIOS_H
#define HOST_SIM_SCENARIOS_H

#include <stddef.h>
#include "host_sim/flight_log.h"
#include "host_sim/metrics.h"
#include "host_sim/sitl.h"

#define SCEN_T_ARM 1.0
#define SCEN_T_TAKEOFF 1.5
#define SCEN_H0 1.0
#define SCEN_T0 6.0

#define SCEN_MAX_ITEMS 32
#define SCEN_MAX_EVENTS 32
#define SCEN_MAX_SETTLE 8

typedef struct {
    char name[40];
    double value;
    char unit[12];
} scen_item_t;

typedef struct {
    double t_s;
    int kind, from, to, reason;  /* tlm_event_kind_t, fs_state_t, fs_reason_t */
    unsigned arg;
} scen_event_t;

typedef struct {
    int applicable;
    char why[160];               /* when not applicable */
    double duration_s;
    double pos_rms_m, pos_max_m, att_rms_deg, att_max_deg, sat_share, energy_j;
    int final_state;             /* fs_state_t at the end */
    int crashed;                 /* a crash disarm happened */
    int n_items;
    scen_item_t items[SCEN_MAX_ITEMS];
    int n_events;
    scen_event_t events[SCEN_MAX_EVENTS];
    char radio[128];             /* rc-* with CRSF: what the radio's telemetry screen shows last */
} scen_result_t;

typedef struct scen_run scen_run_t;

typedef struct {
    const char *name;
    const char *help;
    double duration_s;
    /* NULL: every airframe; else returns 0 with a reason when it does not apply */
    int (*applies)(scen_run_t *r, char *why, size_t n);
    void (*tick)(scen_run_t *r, double t);   /* commands and events for the period at t */
    void (*finish)(scen_run_t *r);           /* scenario items */
} scenario_t;

enum { SETTLE_POS = 0, SETTLE_ATT };

struct scen_run {
    const scenario_t *sc;
    sitl_t *s;
    scen_result_t *res;
    double duration_s;
    double t_meas0;              /* generic metrics from here to the end */
    metric_err_t pos, att;
    long sat_steps, meas_steps;
    settle_t st[SCEN_MAX_SETTLE];
    int st_kind[SCEN_MAX_SETTLE];
    int n_st;                    /* st[n_st..] never begun (the runner looks at st[0..n_st)) */
    double q_cmd[4];             /* commanded attitude (SETTLE_ATT) */
    double cmd_p[3];             /* what the scenario asks for, for the log */
    double v[16];                /* scenario scratch */
    int full;                    /* fully actuated */
    rc_sim_t *rc;                /* the radio of an rc-* scenario (scenarios_rc.h), else NULL */
};

int scenario_count(void);
const scenario_t *scenario_at(int i);
const scenario_t *scenario_find(const char *name);

typedef void (*scen_progress_fn)(double t_s, double duration_s, void *ctx);

/* Fly scenario sc on s (set up by sitl_init) for duration_s (<= 0: the
 * scenario's default). log (may be NULL) gets one row per 1/log_rate_hz s
 * from t = 0. Returns 0; res->applicable = 0 (nothing flown) when the
 * scenario does not apply to the airframe. -1 when the log runs out of memory. */
int scenario_run(const scenario_t *sc, sitl_t *s, double duration_s, flight_log_t *log,
                 double log_rate_hz, scen_result_t *res, scen_progress_fn progress, void *ctx);

/* Add a scenario item (the finish functions). */
void scen_add_item(scen_run_t *r, const char *name, double value, const char *unit);

/* A scenario item by name, NAN when absent. */
double scen_item(const scen_result_t *r, const char *name);

/* The CSV columns of a fly log (DESIGN.md ones, then reference, command,
 * estimate, wanted attitude, state...). */
void scen_log_add_cols(flight_log_t *log, int n_rotors);

/* One telemetry event as the CLI prints it ("    t = ...  what"), on stdout. */
void scen_print_event(const scen_event_t *e);
/* The metrics block of `anyrotor fly` and `pil` after their first line: errors,
 * saturation, energy, the mixer if not float, the scenario's items, the
 * events and the final state, on stdout. */
void scen_print_metrics(const scen_result_t *res, const sitl_t *sim);

#endif
