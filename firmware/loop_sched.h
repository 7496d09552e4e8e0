/* firmware/loop_sched.h - when the board's loop runs a period, and what it counts.
 *
 * The IMU's data-ready paces the loop: each new sample (a data-ready time
 * stamp not seen before) runs exactly one period, as soon as the loop sees it.
 * Nothing is caught up: a late sample runs one period, never two back to back
 * for the time lost, and a sample seen twice runs once. What went wrong is
 * counted, never silent:
 *   overruns  periods whose work took longer than the period;
 *   missed    whole periods without a sample (the data-ready times jumped by
 *             2 periods or more: samples lost under a long period, or never made);
 *   late      samples begun more than half a period after their data-ready.
 * The watchdog policy: kick only when a period completed (loop_sched_end
 * returns 1), so a hung period, or an IMU that stopped, lets the watchdog
 * reset the board into disarmed outputs.
 * Times are a free-running 32-bit microsecond clock (hal_time_us); all
 * differences are unsigned, so the wrap after 71 minutes is harmless.
 * Portable, no heap, no HAL calls: the board's main passes the times in. */
#ifndef FIRMWARE_LOOP_SCHED_H
#define FIRMWARE_LOOP_SCHED_H

#include <stdint.h>

typedef enum {
    LOOP_SCHED_IDLE = 0,         /* no new sample: do background work, poll again */
    LOOP_SCHED_RUN = 1           /* a new sample: run one period, then loop_sched_end */
} loop_sched_verdict_t;

typedef struct {
    uint32_t period_us;          /* nominal period (the IMU's output data rate) */
    uint32_t last_sample_us;     /* data-ready time of the last sample run */
    uint32_t begin_us;           /* when the running period began */
    uint8_t have_sample;         /* a sample has run since init */
    uint8_t in_period;           /* between begin (RUN) and end */
    uint32_t periods;            /* periods completed */
    uint32_t overruns, missed, late;
    uint32_t last_us, worst_us;  /* work time of the last period and the longest one */
    uint32_t latency_worst_us;   /* longest data-ready -> begin */
} loop_sched_t;

void loop_sched_init(loop_sched_t *s, uint32_t period_us);

/* Poll: the newest sample's data-ready time (sample_new: the HAL has one at
 * all; it may be the one already run) at now_us. RUN starts a period. */
loop_sched_verdict_t loop_sched_begin(loop_sched_t *s, int sample_new, uint32_t sample_us, uint32_t now_us);

/* The period's work is done at now_us. Returns 1: kick the watchdog. */
int loop_sched_end(loop_sched_t *s, uint32_t now_us);

#endif
