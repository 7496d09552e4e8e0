/* host_sim/bench_pil.c - bench mode in PIL: the SITL bench loop with the
 * target's bench_step (see bench_pil.h; messages in firmware/link_frame.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "host_sim/bench_pil.h"
#include "host_sim/pil_link.h"

#define REPLY_TIMEOUT_MS 5000
#define IDLE_POLL_MS 1          /* silence: a 0x00 this often keeps a semihosting read returning */

typedef struct {
    pil_link_t link;
    const bench_pil_opts_t *po;
    bench_pil_report_t *rep;
    int n_rotors;
    int stop_sent, corrupt_sent, silent, failed;
} bp_t;

void bench_pil_opts_default(bench_pil_opts_t *o)
{
    memset(o, 0, sizeof *o);
    o->board = "netduinoplus2";
    o->semihost = 1;
    o->icount = -1;
    o->timeout_s = 600;
    o->stop_at_s = o->silence_at_s = o->corrupt_at_s = -1.0;
}

/* The next BENCH_LOG; while silent, bare delimiters keep the target's read going. */
static int wait_log(bp_t *p, link_bench_log_t *m)
{
    pil_frame_t f;
    double deadline = pil_wall_s() + REPLY_TIMEOUT_MS / 1000.0 + (p->silent ? 60.0 : 0.0);
    while (pil_wall_s() < deadline) {
        int to = p->silent ? IDLE_POLL_MS : REPLY_TIMEOUT_MS;
        if (pil_link_wait(&p->link, LINK_MSG_BENCH_LOG, to, &f) == 0)
            return link_unpack_bench_log(m, f.payload, f.len) == LINK_OK ? 0 : -1;
        if (p->link.why[0]) return -1;  /* a fault, not a timeout */
        if (!p->silent) break;
        static const uint8_t idle = 0x00;
        if (p->po->semihost && pil_link_send_raw(&p->link, &idle, 1)) return -1;
    }
    snprintf(p->link.why, sizeof p->link.why, "no BENCH_LOG from the target within %d s", REPLY_TIMEOUT_MS / 1000);
    return -1;
}

static void send_corrupt(bp_t *p, const uint8_t *pl, int len)
{
    uint8_t wire[LINK_MAX_WIRE];
    /* one bit flipped in the middle of the frame: the CRC fails */
    size_t n = link_frame_encode(wire, sizeof wire, LINK_MSG_BENCH_INPUT, p->link.tx_seq++, pl, (size_t)len);
    wire[n / 2] ^= (wire[n / 2] == 0x01u) ? 0x02u : 0x01u;  /* never a 0x00 (that would be a delimiter) */
    (void)pil_link_send_raw(&p->link, wire, n);
    /* a well-framed BENCH_INPUT one byte short: the unpacker refuses it */
    (void)pil_link_send(&p->link, LINK_MSG_BENCH_INPUT, pl, len - 1);
}

/* The seam of bf_sitl_run: this period's bench_step on the target. */
static bench_state_t pil_bench_step(void *ctx, bench_t *b, bench_in_t *in, float duty[AR_MAX_ROTORS],
                                    bench_record_t *rec)
{
    bp_t *p = ctx;
    const bench_pil_opts_t *po = p->po;
    bench_pil_report_t *rep = p->rep;
    double t_s = (double)in->t_us * 1e-6;
    uint8_t pl[LINK_MAX_PAYLOAD];
    if (p->failed) goto lost;
    if (po->stop_at_s >= 0 && !p->stop_sent && t_s >= po->stop_at_s) {
        if (pil_link_send(&p->link, LINK_MSG_BENCH_STOP, NULL, 0)) goto lost;
        p->stop_sent = 1;
        in->stop_cmd = 1;  /* the shadow sees it in the same period as the target */
    }
    if (po->silence_at_s >= 0 && t_s >= po->silence_at_s) p->silent = 1;
    bench_record_t shadow;
    float shadow_duty[AR_MAX_ROTORS];
    if (!p->silent) {
        bench_step(b, in, shadow_duty, &shadow);
        int len = link_pack_bench_input(in, (unsigned)p->n_rotors, pl, sizeof pl);
        if (po->corrupt_at_s >= 0 && !p->corrupt_sent && t_s >= po->corrupt_at_s) {
            send_corrupt(p, pl, len);
            p->corrupt_sent = 1;
        }
        if (pil_link_send(&p->link, LINK_MSG_BENCH_INPUT, pl, len)) goto lost;
    }
    link_bench_log_t m;
    if (wait_log(p, &m)) goto lost;
    *rec = m.rec;
    if (p->silent) {
        rep->own_clock_records++;
        b->state = (bench_state_t)rec->state;  /* the shadow cannot follow the target's own clock */
        b->abort_reason = (bench_abort_t)rec->abort_reason;
    } else {
        rep->periods++;
        uint8_t x[LINK_MAX_PAYLOAD], y[LINK_MAX_PAYLOAD];
        link_bench_log_t sm = m;
        sm.rec = shadow;
        int nx = link_pack_bench_log(&m, x, sizeof x), ny = link_pack_bench_log(&sm, y, sizeof y);
        if (nx < 0 || nx != ny || memcmp(x, y, (size_t)nx) != 0) {
            if (rep->rec_diff++ == 0) rep->first_diff = (long)in->t_us;
        }
    }
    /* the boot PWM (no airframe sent): pulse = 1000 + 1000 duty us, the target's float expression */
    uint16_t want = (uint16_t)(1000.0f + 1000.0f * rec->duty + 0.5f);
    if (m.esc_value != want) rep->esc_bad++;
    rep->esc_disarmed = m.esc_disarmed;
    rep->esc_last = m.esc_value;
    for (int i = 0; i < AR_MAX_ROTORS; i++)
        duty[i] = (i < p->n_rotors && (rec->motor_mask >> i) & 1u) ? rec->duty : 0.0f;
    return (bench_state_t)rec->state;
lost:
    if (!p->link.why[0]) snprintf(p->link.why, sizeof p->link.why, "the link to the target failed");
    p->failed = 1;
    /* void run: motors off, end it now */
    memset(rec, 0, sizeof *rec);
    rec->t_us = in->t_us;
    rec->state = BENCH_ABORTED;
    rec->abort_reason = BENCH_ABORT_LINK;
    rec->vbat_v = rec->current_a = NAN;
    for (int k = 0; k < BENCH_LOG_MOTORS; k++) rec->erpm[k] = NAN;
    memset(duty, 0, AR_MAX_ROTORS * sizeof duty[0]);
    return BENCH_ABORTED;
}

int bench_pil_run(const airframe_t *af, const plant_extras_t *ex, const bench_cfg_t *cfg,
                  const bf_sitl_opts_t *so, const bench_pil_opts_t *po, FILE *csv, FILE *bin,
                  bf_sitl_summary_t *sum, bench_pil_report_t *rep, char *msg, size_t msg_len)
{
    memset(rep, 0, sizeof *rep);
    rep->first_diff = -1;
    if (cfg->n_rotors > LINK_MAX_ROTORS) {
        snprintf(msg, msg_len, "the link carries at most %d ESCs", LINK_MAX_ROTORS);
        return -1;
    }
    bp_t *p = calloc(1, sizeof *p);
    if (!p) {
        snprintf(msg, msg_len, "out of memory");
        return -1;
    }
    pil_link_init(&p->link);
    p->po = po;
    p->rep = rep;
    p->n_rotors = cfg->n_rotors;
    char elf_default[256];
    snprintf(elf_default, sizeof elf_default, "build/%s/anyrotor.elf", po->board);
    int rc = -1;
    double w0 = pil_wall_s();
    uint8_t pl[LINK_MAX_PAYLOAD];
    pil_frame_t f;
    link_command_t reply;
    if (pil_link_start(&p->link, po->board, po->elf ? po->elf : elf_default, po->semihost, po->icount,
                       po->qemu_log ? po->qemu_log : "/dev/null", po->timeout_s)) {
        snprintf(msg, msg_len, "could not start qemu-system-arm -M %s with %s", po->board,
                 po->elf ? po->elf : elf_default);
        goto out;
    }
    if (pil_link_hello(&p->link, &rep->hello)) {
        snprintf(msg, msg_len, "%s", p->link.why);
        goto out;
    }
    /* the bench clock starts at 0 on both sides, as in SITL; the shadow runs what the target unpacked */
    int len = link_pack_bench_start(0, cfg, pl, sizeof pl);
    bench_cfg_t sent;
    uint32_t t0;
    if (len < 0 || link_unpack_bench_start(&t0, &sent, pl, (size_t)len) != LINK_OK) {
        snprintf(msg, msg_len, "the profile does not fit one BENCH_START frame (%d B at most; fewer chirps)",
                 LINK_MAX_PAYLOAD);
        goto out;
    }
    if (pil_link_send(&p->link, LINK_MSG_BENCH_START, pl, len)) {
        snprintf(msg, msg_len, "cannot write to the target");
        goto out;
    }
    if (pil_link_wait(&p->link, LINK_MSG_COMMAND, REPLY_TIMEOUT_MS, &f) ||
        link_unpack_command(&reply, f.payload, f.len) || reply.id != LINK_BENCH_START_REPLY) {
        snprintf(msg, msg_len, "no answer to BENCH_START%s%s", p->link.why[0] ? ": " : "", p->link.why);
        goto out;
    }
    if (reply.arg != 0) {
        snprintf(msg, msg_len, "the target refused the bench start (%d)", (int)reply.arg);
        goto out;
    }
    bf_sitl_opts_t o = *so;
    o.step_fn = pil_bench_step;
    o.step_ctx = p;
    o.source = po->board;
    rc = bf_sitl_run(af, ex, &sent, &o, csv, bin, sum, msg, msg_len);
    if (rc == 0 && p->failed) {
        snprintf(msg, msg_len, "link lost: %s; the run is void", p->link.why);
        rc = -1;
    }
    if (rc == 0) {  /* the target's receive counters */
        link_bench_t q = {3, 0, 0, 0};  /* target_main.c BENCH_LINK */
        if (!pil_link_send(&p->link, LINK_MSG_BENCH_REQ, pl, link_pack_bench(&q, pl, sizeof pl)) &&
            !pil_link_wait(&p->link, LINK_MSG_BENCH_RESULT, REPLY_TIMEOUT_MS, &f) &&
            !link_unpack_bench(&q, f.payload, f.len)) {
            rep->dropped = q.arg;
            rep->refused = q.cycles;
        } else {
            snprintf(msg, msg_len, "the target did not report its link counters");
            rc = -1;
        }
    }
out:
    rep->wall_s = pil_wall_s() - w0;
    pil_link_stop(&p->link);
    free(p);
    return rc;
}
