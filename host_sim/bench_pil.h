/* host_sim/bench_pil.h - bench mode in PIL: `anyrotor bench --board B` runs the
 * SITL bench (host_sim/benchfit_sitl.h: the same plant, measurements, noise and
 * CSV log) with bench_step executed by the firmware image in QEMU over the
 * link (BENCH_START / BENCH_INPUT -> BENCH_LOG, firmware/link_frame.h), in
 * lockstep: one BENCH_INPUT and one BENCH_LOG per loop period. The host also
 * runs bench_step on the same input (the shadow, what SITL computes) and
 * compares every record bit for bit, and checks each period's ESC value
 * against the boot PWM mapping 1000 + 1000 duty us.
 *
 * Test hooks (times on the bench clock, < 0 = off):
 *   stop_at_s     BENCH_STOP before that period's input (the shadow sees the stop too)
 *   silence_at_s  from then on the host sends no more BENCH_INPUT; the target
 *                 must notice the silence on its own clock and ramp down; the
 *                 host logs the records it sends meanwhile (on the semihosting
 *                 link it keeps the line alive with bare 0x00 delimiters, as a
 *                 semihosting read blocks where a UART would just be quiet)
 *   corrupt_at_s  before that period's input, the same frame with one bit
 *                 flipped (CRC) and a BENCH_INPUT one byte short (length):
 *                 both must be dropped and counted, the run unchanged */
#ifndef HOST_SIM_BENCH_PIL_H
#define HOST_SIM_BENCH_PIL_H

#include <stdio.h>
#include "firmware/link_frame.h"
#include "host_sim/benchfit_sitl.h"

typedef struct {
    const char *board;        /* netduinoplus2 | netduino2 */
    const char *elf;          /* image (default build/<board>/anyrotor.elf) */
    const char *qemu_log;     /* QEMU's output (NULL: /dev/null) */
    int semihost;             /* 1: semihosting FIFOs, 0: USART1 */
    int icount;               /* < 0: QEMU's clock; else -icount shift */
    int timeout_s;            /* wall-clock limit for QEMU */
    double stop_at_s, silence_at_s, corrupt_at_s;
} bench_pil_opts_t;

typedef struct {
    link_hello_t hello;
    long periods;             /* lockstep exchanges */
    long own_clock_records;   /* records the target sent on its own clock (silence) */
    long rec_diff;            /* periods whose record differs from the shadow's */
    long first_diff;          /* bench clock us of the first, -1 if none */
    long esc_bad;             /* periods whose ESC value is not the boot PWM pulse of the duty */
    int esc_disarmed;         /* the last record says every output is at its disarmed value */
    unsigned esc_last;        /* its ESC value */
    uint32_t dropped;         /* frames the target's decoder dropped (CRC, length, type) */
    uint32_t refused;         /* payloads its unpackers refused */
    double wall_s;
} bench_pil_report_t;

void bench_pil_opts_default(bench_pil_opts_t *o);

/* Like bf_sitl_run (same arguments, same log), with the target's bench_step.
 * Returns 0, or -1 with msg (QEMU or the image missing, link lost, refused). */
int bench_pil_run(const airframe_t *af, const plant_extras_t *ex, const bench_cfg_t *cfg,
                  const bf_sitl_opts_t *so, const bench_pil_opts_t *po, FILE *csv, FILE *bin,
                  bf_sitl_summary_t *sum, bench_pil_report_t *rep, char *msg, size_t msg_len);

#endif
