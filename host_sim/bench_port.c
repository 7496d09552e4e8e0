/* host_sim/bench_port.c - the bench on a real board over a serial port (see bench_port.h). */
#include "host_sim/bench_port.h"

#include <math.h>
#include <string.h>

#include "firmware/link_frame.h"
#include "host_sim/board_link.h"

static void cell(FILE *f, float v, int last)
{
    if (isfinite(v)) fprintf(f, "%.7g", (double)v);
    fputc(last ? '\n' : ',', f);
}

int bench_port_run(const airframe_t *af, const bench_cfg_t *cfg, const bench_port_opts_t *o, FILE *csv, FILE *bin,
                   bf_sitl_summary_t *sum, bench_port_report_t *rep, int *link_failed, char *msg, size_t msg_len)
{
    memset(sum, 0, sizeof *sum);
    memset(rep, 0, sizeof *rep);
    *link_failed = 1;
    if (cfg->n_rotors > LINK_MAX_ROTORS) {
        snprintf(msg, msg_len, "the link carries at most %d ESCs", LINK_MAX_ROTORS);
        *link_failed = 0;
        return -1;
    }
    double w0 = pil_wall_s();
    board_link_t b;
    link_status_t st;
    if (board_link_open(&b, o->port) || board_link_status(&b, &st)) {
        snprintf(msg, msg_len, "%s", b.why);
        board_link_close(&b);
        return -1;
    }
    snprintf(rep->board, sizeof rep->board, "%s", st.board);
    uint8_t pl[LINK_MAX_PAYLOAD];
    pil_frame_t f;
    link_command_t reply;
    int len = link_pack_bench_start(0, cfg, pl, sizeof pl);
    if (len < 0) {
        snprintf(msg, msg_len, "the bench configuration does not fit the link (%d)", len);
        *link_failed = 0;
        board_link_close(&b);
        return -1;
    }
    if (board_link_request(&b, LINK_MSG_BENCH_BOARD, pl, len, LINK_MSG_COMMAND, &f) ||
        link_unpack_command(&reply, f.payload, f.len) || reply.id != LINK_BENCH_START_REPLY) {
        snprintf(msg, msg_len, "%s", b.why[0] ? b.why : "no answer to BENCH_BOARD");
        board_link_close(&b);
        return -1;
    }
    if ((int32_t)reply.arg != 0) {
        snprintf(msg, msg_len, "the board refused the bench (%d: armed, a run on, or limits out of range)",
                 (int)(int32_t)reply.arg);
        *link_failed = 0;
        board_link_close(&b);
        return -1;
    }
    int driven[BENCH_LOG_MOTORS], n_driven = 0;
    for (int i = 0; i < cfg->n_rotors && n_driven < BENCH_LOG_MOTORS; i++)
        if (cfg->motor_mask & (1u << i)) driven[n_driven++] = i;
    if (csv) {
        fprintf(csv, "# anyrotor bench log v1\n# poles %d\n# motors ", af->motor_poles);
        for (int k = 0; k < n_driven; k++) fprintf(csv, "%s%d", k ? "," : "", driven[k] + 1);
        fprintf(csv, "\n# airframe %s\n# rate_hz %g\n# source %s\nt_s,state,duty,vbat_v,current_a", af->name,
                1e6 / LINK_BENCH_BOARD_PERIOD_US, st.board);
        for (int k = 0; k < n_driven; k++) fprintf(csv, ",erpm%d", k + 1);
        fputc('\n', csv);
    }
    double t0 = pil_wall_s(), last_keep = t0;
    double limit = bench_profile_duration_s(&cfg->profile) + 1.0 / cfg->ramp_down_per_s + 5.0;
    int stop_sent = 0, have_seq = 0, rc = -1;
    uint16_t next_seq = 0;
    bench_state_t state = BENCH_RUNNING;
    for (;;) {
        double now = pil_wall_s(), t = now - t0;
        if (t > limit) {
            snprintf(msg, msg_len, "the board's bench did not end within %.1f s", limit);
            break;
        }
        int silent = o->silence_at_s >= 0 && t >= o->silence_at_s;
        if (!silent && now - last_keep >= BENCH_PORT_KEEPALIVE_S) {
            bench_in_t keep;
            memset(&keep, 0, sizeof keep);
            keep.t_us = (uint32_t)(t * 1e6);
            keep.link_frame = 1;
            keep.vbat_v = keep.current_a = NAN;
            if (pil_link_send(&b.link, LINK_MSG_BENCH_INPUT, pl, link_pack_bench_input(&keep, 0, pl, sizeof pl))) {
                snprintf(msg, msg_len, "write to the serial port failed");
                break;
            }
            last_keep = now;
        }
        if (o->stop_at_s >= 0 && !stop_sent && t >= o->stop_at_s) {
            if (pil_link_send(&b.link, LINK_MSG_BENCH_STOP, pl, 0)) break;
            stop_sent = 1;
        }
        if (pil_link_wait(&b.link, 0, 5, &f)) {
            if (b.link.why[0]) {  /* a HardFault report, or the port gone */
                snprintf(msg, msg_len, "%s", b.link.why);
                break;
            }
            continue;
        }
        if (f.type == LINK_MSG_HELLO) {
            snprintf(msg, msg_len, "the board reset during the bench (a HELLO arrived): its outputs are at their "
                     "boot state");
            break;
        }
        link_bench_log_t m;
        if (f.type != LINK_MSG_BENCH_LOG || link_unpack_bench_log(&m, f.payload, f.len)) continue;
        if (have_seq && m.rec.seq != next_seq) rep->seq_gaps += (uint16_t)(m.rec.seq - next_seq);
        have_seq = 1;
        next_seq = (uint16_t)(m.rec.seq + 1u);
        uint8_t bytes[BENCH_RECORD_BYTES];
        bench_record_encode(&m.rec, bytes);
        bench_record_t got;
        if (bench_record_decode(bytes, &got)) {
            snprintf(msg, msg_len, "record failed its own CRC");
            break;
        }
        if (bin && fwrite(bytes, 1, sizeof bytes, bin) != sizeof bytes) {
            snprintf(msg, msg_len, "write error (records)");
            break;
        }
        if (csv) {
            fprintf(csv, "%.6f,%d,%.7g,", (double)got.t_us * 1e-6, got.state, (double)got.duty);
            cell(csv, got.vbat_v, 0);
            cell(csv, got.current_a, got.n_erpm == 0);
            for (int j = 0; j < got.n_erpm; j++) cell(csv, got.erpm[j], j == got.n_erpm - 1);
        }
        rep->records++;
        sum->rows++;
        sum->duration_s = (double)got.t_us * 1e-6;
        rep->esc_disarmed = m.esc_disarmed;
        state = (bench_state_t)got.state;
        sum->abort_reason = (bench_abort_t)got.abort_reason;
        if ((state == BENCH_DONE || state == BENCH_ABORTED) && m.esc_disarmed) {
            rc = 0;
            *link_failed = 0;
            break;
        }
    }
    sum->final_state = state;
    rep->wall_s = pil_wall_s() - w0;
    board_link_close(&b);
    return rc;
}
