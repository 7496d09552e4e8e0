/* host_sim/benchfit_sitl.h - firmware bench mode (firmware/bench_mode.h) run in
 * SITL against the plant: the loop calls bench_step at the loop rate, feeds
 * its duties to the plant, measures eRPM, battery voltage and current (and,
 * as a load cell would, thrust and reaction torque) with optional noise,
 * timing jitter and dropped cells, sends each record through the binary link
 * format, and writes the host's CSV bench log (and optionally the raw records).
 *
 * CSV bench log v1 (what `anyrotor benchfit` reads back):
 *   # anyrotor bench log v1
 *   # poles P            magnet poles (eRPM = rpm * P / 2)
 *   # motors 1,3         the ESCs (1-based) behind erpm1, erpm2, ...
 *   # airframe NAME / rate_hz R / source sitl
 *   t_s,state,duty,vbat_v,current_a,erpm1[,erpm2..],thrust_n,torque_nm
 * t_s: loop time since the bench start; state: bench_state_t; duty: commanded
 * (applied from this row to the next); vbat_v, current_a: battery; erpmK:
 * electrical rev/min of the K-th driven ESC; thrust_n, torque_nm: the summed
 * thrust and motor reaction torque of the driven rotors (load cell; SITL only).
 * An empty cell is a measurement that was not available. */
#ifndef HOST_SIM_BENCHFIT_SITL_H
#define HOST_SIM_BENCHFIT_SITL_H

#include <stdio.h>
#include "firmware/bench_mode.h"
#include "host_sim/plant.h"

typedef struct {
    double rate_hz;           /* loop and log rate (default 1000) */
    double dt_max_s;          /* plant RK4 step bound (default 1e-4) */
    int poles;                /* motor poles for eRPM (default: airframe motor_poles) */
    double jitter_s;          /* loop instants k/rate + uniform(-j, j) */
    double noise_rpm_rel;     /* Gaussian relative noise (1 sigma) on eRPM */
    double noise_thrust_rel, noise_torque_rel;
    double noise_v_abs, noise_i_abs; /* V, A (1 sigma) */
    double missing_frac;      /* probability that a measured cell is left empty */
    unsigned long long seed;
    int load_cell;            /* write thrust_n and torque_nm */
    int log_current;          /* write current_a (else empty) */
    /* The bench step: NULL runs bench_step here (SITL); `anyrotor bench --board`
     * puts the target's in its place (host_sim/bench_pil.c). It may change *in
     * (a stop command) before stepping. source: the "# source" header word. */
    bench_state_t (*step_fn)(void *ctx, bench_t *b, bench_in_t *in, float duty[AR_MAX_ROTORS],
                             bench_record_t *rec);
    void *step_ctx;
    const char *source;       /* NULL: "sitl" */
} bf_sitl_opts_t;

typedef struct {
    long rows;
    double duration_s;
    bench_state_t final_state;
    bench_abort_t abort_reason;
    double phi_max_rad_s;
} bf_sitl_summary_t;

void bf_sitl_opts_default(bf_sitl_opts_t *o);

/* Run cfg against a plant of af with extras ex from rest. csv and bin may be
 * NULL. Returns 0, or -1 with msg (bad configuration, write error). */
int bf_sitl_run(const airframe_t *af, const plant_extras_t *ex, const bench_cfg_t *cfg,
                const bf_sitl_opts_t *o, FILE *csv, FILE *bin, bf_sitl_summary_t *sum, char *msg,
                size_t msg_len);

/* Parse a profile "step:D:HOLD,ramp:D:T:HOLD,chirp:D:AMP:F0:F1:T:HOLD,..."
 * (duties in [0,1], times s, frequencies Hz) or a preset name:
 *   "steps"    0.1, 0.2, .. 0.9, then 0.8, 0.6, 0.4, 0.2, each held 0.8 s
 *   "identify" steps 0.1, 0.3, .. 0.9, 0.8, .. 0.2 (1.2 s each), then a ramp 0.2 -> 0.8 over 4 s, a chirp 0.5 +- 0.1 from
 *              0.5 to 15 Hz over 6 s, and a hold
 * Returns 0, or -1 with msg. */
int bf_profile_parse(const char *s, bench_profile_t *p, char *msg, size_t msg_len);

#endif
