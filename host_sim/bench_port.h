/* host_sim/bench_port.h - `anyrotor bench --port DEV[:BAUD]`: the bench on a real board.
 *
 * The board runs the profile on its own clock, drives its ESCs and measures
 * with its own sensors (battery ADC, bidirectional-DShot eRPM); the host only
 * starts (BENCH_BOARD), keeps the link alive (a BENCH_INPUT every 20 ms),
 * stops (BENCH_STOP) and records each period's BENCH_LOG into the same log
 * as the SITL bench (`# anyrotor bench log v1`, `# source <board>`, no load
 * cell columns), so `anyrotor benchfit` reads it. Link loss is handled on the
 * board: it aborts and ramps down on its own clock. Messages: link_frame.h. */
#ifndef HOST_SIM_BENCH_PORT_H
#define HOST_SIM_BENCH_PORT_H

#include <stdio.h>

#include "firmware/bench_mode.h"
#include "host_sim/benchfit_sitl.h"
#include "model/airframe.h"

#define BENCH_PORT_KEEPALIVE_S 0.02

typedef struct {
    const char *port;         /* DEV[:BAUD] */
    double stop_at_s;         /* send BENCH_STOP this long after the start (< 0: never) */
    double silence_at_s;      /* test hook: no keepalive from then on (< 0: off): the board must abort */
} bench_port_opts_t;

typedef struct {
    char board[16];           /* the board's name, from STATUS */
    long records;             /* BENCH_LOG frames recorded */
    long seq_gaps;            /* records missing by their sequence numbers */
    int esc_disarmed;         /* the last record: every output at its disarmed value */
    double wall_s;
} bench_port_report_t;

/* Returns 0 (sum filled: rows, duration, final state), or -1 with msg; *link_failed
 * is set when the failure is the link's (no device, no answer, reset, version). */
int bench_port_run(const airframe_t *af, const bench_cfg_t *cfg, const bench_port_opts_t *o, FILE *csv, FILE *bin,
                   bf_sitl_summary_t *sum, bench_port_report_t *rep, int *link_failed, char *msg, size_t msg_len);

#endif
