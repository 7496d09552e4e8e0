/* host_sim/rc_sim.h - a simulated radio and receiver for SITL: from a
 * scenario's stick inputs (channel microseconds) to the byte stream a real
 * CRSF or SBUS receiver sends, with its frame rate and byte timing, and
 * optional corrupted frames, missing frames and gaps inside frames. The bytes
 * go into the loop body (loop_rx_rc, each with its arrival time), whose
 * attached RC path (firmware/rc/rc_rx.h: decoder, failsafe, stick mapping;
 * the rc_rx_t lives here, rc_sim_attach) and command selector
 * (firmware/cmd_source.h) turn them into the fc_cmd_t that fc_step flies,
 * as on the board.
 *
 * The encoder here is the host's own (an accumulator over the 11-bit
 * channels), not the firmware decoder's inverse. CRSF: 420 kbaud 8N1 (23.8 us
 * a byte), RC_CHANNELS_PACKED at 50/150/250/500 Hz, a LINK_STATISTICS frame
 * after every tenth; SBUS: 100 kbaud 8E2 (120 us a byte) every 7 or 14 ms.
 * The receiver can be switched off (silence) or lose its transmitter (CRSF:
 * no channel frames, link statistics with LQ 0 at 10 Hz; SBUS: frames with
 * the frame-lost and failsafe flags). Random effects draw from their own
 * seeded generator: the same seed, the same bytes.
 * CRSF telemetry back: every 20 ms the loop body's next telemetry frame
 * (loop_tx_rc_tlm: battery, attitude, flight mode) goes to the radio, which
 * parses it here as EdgeTX does and keeps what its screen would show. */
#ifndef HOST_SIM_RC_SIM_H
#define HOST_SIM_RC_SIM_H

#include <stddef.h>
#include <stdint.h>
#include "firmware/fc.h"
#include "firmware/loop.h"
#include "firmware/rc/rc_rx.h"
#include "host_sim/cli.h"

typedef struct {
    int proto;                /* rc_protocol_t; -1: no RC (the default) */
    double period_s;          /* frame period: CRSF 1/50..1/500 s, SBUS 0.007 or 0.014 s */
    double corrupt_p;         /* per frame: one bit flipped */
    double drop_p;            /* per frame: not sent */
    double gap_p;             /* per frame: a 1 ms pause after its first third */
    double dropout_t0_s, dropout_len_s; /* the receiver silent over [t0, t0 + len) */
    uint64_t seed;
    const char *log_path;     /* write the byte stream here (rc-decode reads it) */
} rc_sim_cfg_t;

#define RC_SIM_QUEUE 1024

/* what the radio's telemetry screen shows (EdgeTX sensor names) */
typedef struct {
    double rxbt_v, curr_a;    /* RxBt, Curr */
    long capa_mah;            /* Capa */
    int bat_pct;              /* Bat% */
    double ptch_deg, roll_deg, yaw_deg; /* Ptch, Roll, Yaw */
    char fm[16];              /* FM */
    long frames, bad;         /* telemetry frames taken, refused (CRC, layout) */
} rc_radio_screen_t;

typedef struct {
    rc_sim_cfg_t cfg;
    uint16_t ch_us[RC_MAX_CHANNELS]; /* the sticks and switches the scenario sets */
    int rx_on;                /* receiver powered (0: no bytes at all) */
    int tx_on;                /* transmitter heard (0: the receiver's own failsafe) */
    int lq;                   /* link quality the receiver reports (CRSF), percent */
    double next_frame_s, next_stats_s;
    long n_frames;
    uint8_t q[RC_SIM_QUEUE];  /* bytes on the wire, not yet arrived */
    uint32_t q_t_us[RC_SIM_QUEUE];
    int q_head, q_n;
    uint64_t rng;
    long sent, corrupted, dropped, gapped, silenced, bytes;
    uint8_t *log;             /* the whole byte stream (cfg.log_path) */
    size_t log_n, log_cap;
    rc_rx_t rx;               /* the firmware's RC path (attached to the loop body) */
    crsf_tlm_t tlm;           /* the firmware's telemetry scheduler (attached with it) */
    double next_tlm_s;
    float dt_s;
    rc_radio_screen_t screen;
} rc_sim_t;

void rc_sim_cfg_default(rc_sim_cfg_t *c);
/* --rc, --rc-rate, --rc-corrupt, --rc-drop, --rc-gap, --rc-dropout, --rc-log: 0, or 2 after
 * printing what is wrong */
int rc_sim_cli(const char *cmd, const cli_opt_t *opts, size_t n_opts, rc_sim_cfg_t *c);
#define RC_SIM_CLI_OPTS                                                                          \
    {"--rc", 1, NULL}, {"--rc-rate", 1, NULL}, {"--rc-corrupt", 1, NULL}, {"--rc-drop", 1, NULL}, \
        {"--rc-gap", 1, NULL}, {"--rc-log", 1, NULL}, {"--rc-dropout", 1, NULL}
#define RC_SIM_CLI_HELP                                                                                   \
    "  --rc crsf|sbus  the scenario's sticks reach the firmware as a receiver's byte stream (rc-*\n"    \
    "                  scenarios; default crsf)\n"                                                     \
    "  --rc-rate R     CRSF frame rate 50, 150 (default), 250 or 500 Hz; SBUS frame period 7\n"        \
    "                  (default) or 14 ms\n"                                                            \
    "  --rc-corrupt P  share of frames with a flipped bit (default 0)\n"                                \
    "  --rc-drop P     share of frames not sent (default 0)\n"                                          \
    "  --rc-gap P      share of frames with a 1 ms pause inside (default 0)\n"                          \
    "  --rc-dropout T0,LEN  the receiver silent for LEN s from T0 s\n"                                \
    "  --rc-log F      write the receiver's byte stream to F (anyrotor rc-decode reads it)\n"

/* dt_s: the control period. */
void rc_sim_init(rc_sim_t *r, const rc_sim_cfg_t *cfg, float dt_s);
/* Attach the receiver (and, CRSF, its telemetry) to the loop body; detach
 * with loop_attach_rc(lp, NULL, NULL) before r goes away. */
void rc_sim_attach(rc_sim_t *r, loop_t *lp);
/* The period starting at t_s, before the loop body's step: the radio takes
 * its telemetry frame when the slot is due (loop_tx_rc_tlm), sends what is
 * due, and the bytes that have arrived by t_s go into the loop (loop_rx_rc). */
void rc_sim_step(rc_sim_t *r, loop_t *lp, double t_s);
/* write cfg.log_path (if set) and free the log; 0 or -1 (message printed) */
int rc_sim_finish(rc_sim_t *r, const char *cmd);

/* channel microseconds of a stick in [-1, 1] (1000..2000 about 1500) */
uint16_t rc_sim_stick_us(double x);

#endif
