/* host_sim/cmd_hitl.c - `anyrotor hitl`: hardware-in-the-loop. The board's own
 * flight loop (firmware/target_main.c, the standalone image) flies the SITL
 * plant: its sensor source is switched to the link, the plant's readings go
 * to it in the board's own sensor frame and units, its ESC commands come back.
 *
 * Start-up: the transport (QEMU, host_sim/hitl_transport.h; a real board on a
 * serial port plugs in the same way) gives the board's HELLO; the airframe
 * file's text goes over in AIRFRAME chunks and HITL_START (loop rate, whether
 * the ESC outputs may be driven) switches the loop to HITL; HITL_READY says
 * the parser's verdict and the board's IMU rotation R (body = R * sensor).
 * Each control period sitl_step hands the period's sensor readings to
 * hitl_step (the sitl_t.fc_step_fn seam): SITL's own loop sample
 * (sitl_loop_sample: its simulated IMU mounted as the board reports its own,
 * so the sample is in the board's sensor frame; eRPM as bidirectional DShot
 * reports it, battery, external position) and the scenario's command as the
 * link's command frame go out as HITL_SAMPLE; its arrival paces the board's
 * loop, which answers with FC_OUTPUT and FC_TLM. SITL's loop body
 * (firmware/loop.h) runs on the same sample: its fc_step answer is compared
 * with the board's bit for bit every period; the plant flies on the board's.
 * The mounting's rotation is exact both ways, so the flight is `anyrotor
 * fly`'s, bit for bit. On a real board the ESC outputs stay at their disarmed value
 * unless --props-off-ok is given; in QEMU they are driven (nothing to spin). */
#define _GNU_SOURCE
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "firmware/link_frame.h"
#include "firmware/imu_mount.h"
#include "firmware/loop.h"
#include "firmware/settings.h"
#include "host_sim/airframe_file.h"
#include "host_sim/stream_compare.h"
#include "host_sim/target_run.h"
#include "host_sim/cli.h"
#include "host_sim/commands.h"
#include "host_sim/fly_plot.h"
#include "host_sim/hitl_transport.h"
#include "host_sim/scenarios.h"
#include "host_sim/sitl_cli.h"

#define HITL_REPLY_TIMEOUT_MS 5000

typedef struct {
    hitl_transport_t tr;
    pil_link_t qemu;
    board_link_t port;
    sitl_t *sim;
    int8_t rot[9];                      /* the board's IMU mounting */
    uint32_t step;
    int failed;
    char why[200];
    long periods, esc_diff, tlm_diff, first_diff;
    uint64_t cycles_sum;
    uint32_t cycles_min, cycles_max;
} hitl_t;

/* ---- the QEMU transport ---- */

static int qemu_send(void *ctx, uint8_t type, const uint8_t *payload, int len)
{
    return pil_link_send(ctx, type, payload, len);
}

static int qemu_wait(void *ctx, uint8_t want, int timeout_ms, pil_frame_t *out)
{
    return pil_link_wait(ctx, want, timeout_ms, out);
}

static const char *qemu_why(void *ctx) { return ((pil_link_t *)ctx)->why; }

static void qemu_close(void *ctx) { pil_link_stop(ctx); }

int hitl_transport_qemu(hitl_transport_t *t, pil_link_t *link, const char *board, const char *elf, int semihost,
                        int icount, const char *qemu_log, int timeout_s, const char *mavlink)
{
    memset(t, 0, sizeof *t);
    pil_link_init(link);
    if (mavlink) snprintf(link->serial_mav, sizeof link->serial_mav, "%s", mavlink);
    t->ctx = link;
    t->name = semihost ? "semihosting" : "USART1";
    t->emulated = 1;
    t->send = qemu_send;
    t->wait = qemu_wait;
    t->why = qemu_why;
    t->close = qemu_close;
    if (pil_link_start(link, board, elf, semihost, icount, qemu_log, timeout_s)) {
        fprintf(stderr, "anyrotor hitl: could not start qemu-system-arm -M %s\n", board);
        return -1;
    }
    return 0;
}

/* ---- the serial-port transport (a real board, or QEMU's USART on a pty) ---- */

static int port_send(void *ctx, uint8_t type, const uint8_t *payload, int len)
{
    return pil_link_send(&((board_link_t *)ctx)->link, type, payload, len);
}

static int port_wait(void *ctx, uint8_t want, int timeout_ms, pil_frame_t *out)
{
    return pil_link_wait(&((board_link_t *)ctx)->link, want, timeout_ms, out);
}

static const char *port_why(void *ctx)
{
    board_link_t *b = ctx;
    return b->link.why[0] ? b->link.why : b->why;
}

static void port_close(void *ctx) { board_link_close(ctx); }

int hitl_transport_serial(hitl_transport_t *t, board_link_t *b, const char *spec)
{
    memset(t, 0, sizeof *t);
    t->ctx = b;
    t->name = spec;
    t->emulated = 0;
    t->send = port_send;
    t->wait = port_wait;
    t->why = port_why;
    t->close = port_close;
    if (board_link_open(b, spec)) {
        fprintf(stderr, "anyrotor hitl: %s\n", b->why);
        return -1;
    }
    return 0;
}

/* ---- the seam: one period on the board ---- */

static void void_output(const fc_output_t *shadow, fc_output_t *out)
{
    memset(out, 0, sizeof *out);  /* void run: motors off until it ends */
    out->n_rotors = shadow->n_rotors;
    out->tlm = shadow->tlm;
}

static void hitl_step(void *ctx, const fc_input_t *in, fc_output_t *out)
{
    hitl_t *h = ctx;
    /* sitl_step ran the loop body's first steps on SITL's sample (loop_prepare):
     * *in is what fc_step gets; SITL's answer is fc_step on it */
    fc_output_t shadow;
    memset(&shadow, 0, sizeof shadow);
    fc_step(&h->sim->loop.fc, in, &shadow);
    loop_sample_t s;
    sitl_loop_sample(h->sim, &s);  /* that sample: SITL's IMU mounted as the board's */
    const fc_cmd_t *cmd = &h->sim->in.cmd;         /* the scenario's command: the link's frame */
    if (h->failed) {
        void_output(&shadow, out);
        return;
    }
    uint8_t pl[LINK_MAX_PAYLOAD];
    uint32_t step = h->step++, k, cycles = 0, seen = 0;
    fc_output_t got;
    memset(&got, 0, sizeof got);
    pil_frame_t f;
    if (h->tr.send(h->tr.ctx, LINK_MSG_HITL_SAMPLE, pl, link_pack_hitl_sample(step, &s, cmd, pl, sizeof pl))) goto lost;
    while (seen != 7u) {
        if (h->tr.wait(h->tr.ctx, 0, HITL_REPLY_TIMEOUT_MS, &f)) goto lost;
        if (f.type == LINK_MSG_FC_OUTPUT) {
            if (link_unpack_fc_output(&k, &cycles, &got, f.payload, f.len) || k != step) goto bad;
            seen |= 1u;
        } else if (f.type == LINK_MSG_FC_TLM) {
            unsigned part;
            if (link_unpack_fc_tlm(&k, &part, &got.tlm, f.payload, f.len) || k != step) goto bad;
            seen |= 2u << part;
        } else if (f.type == LINK_MSG_FC_READY) {
            snprintf(h->why, sizeof h->why, "the board left HITL (it rebooted, or the link timed out)");
            goto lost;
        }
    }
    h->periods++;
    h->cycles_sum += cycles;
    if (cycles < h->cycles_min) h->cycles_min = cycles;
    if (cycles > h->cycles_max) h->cycles_max = cycles;
    int esc_ok = stream_esc_equal(&got, &shadow), tlm_ok = stream_tlm_equal(&got.tlm, &shadow.tlm);
    if (!esc_ok) h->esc_diff++;
    if (!tlm_ok) h->tlm_diff++;
    if ((!esc_ok || !tlm_ok) && h->first_diff < 0) h->first_diff = (long)step;
    *out = got;
    return;
bad:
    snprintf(h->why, sizeof h->why, "a bad or out-of-order reply at period %u", step);
lost:
    if (!h->why[0]) {
        const char *w = h->tr.why(h->tr.ctx);
        snprintf(h->why, sizeof h->why, "%s", w && w[0] ? w : "no reply from the board");
    }
    h->failed = 1;
    void_output(&shadow, out);
}

/* ---- start-up ---- */

/* Airframe text in chunks, then HITL_START; the board's verdict. */
static int hitl_start(hitl_t *h, const char *text, size_t len, unsigned rate_hz, uint8_t flags,
                      link_hitl_ready_t *ready)
{
    uint8_t pl[LINK_MAX_PAYLOAD];
    for (size_t off = 0; off < len; off += LINK_AF_CHUNK) {
        link_af_chunk_t c;
        c.offset = (uint16_t)off;
        c.n = (uint8_t)(len - off < LINK_AF_CHUNK ? len - off : LINK_AF_CHUNK);
        memcpy(c.bytes, text + off, c.n);
        if (h->tr.send(h->tr.ctx, LINK_MSG_AIRFRAME, pl, link_pack_af_chunk(&c, pl, sizeof pl))) return -1;
    }
    link_hitl_start_t st = {(uint32_t)len, link_crc16(0xFFFF, (const uint8_t *)text, len), (uint16_t)rate_hz, flags};
    if (h->tr.send(h->tr.ctx, LINK_MSG_HITL_START, pl, link_pack_hitl_start(&st, pl, sizeof pl))) return -1;
    pil_frame_t f;
    if (h->tr.wait(h->tr.ctx, LINK_MSG_HITL_READY, HITL_REPLY_TIMEOUT_MS, &f)) return -1;
    return link_unpack_hitl_ready(ready, f.payload, f.len) == LINK_OK ? 0 : -1;
}

static int loop_status(hitl_t *h, link_loop_status_t *st)
{
    uint8_t pl[LINK_MAX_PAYLOAD];
    link_command_t c = {LINK_CMD_LOOP_STATUS, 0};
    pil_frame_t f;
    if (h->tr.send(h->tr.ctx, LINK_MSG_COMMAND, pl, link_pack_command(&c, pl, sizeof pl)) ||
        h->tr.wait(h->tr.ctx, LINK_MSG_LOOP_STATUS, HITL_REPLY_TIMEOUT_MS, &f))
        return -1;
    return link_unpack_loop_status(st, f.payload, f.len) == LINK_OK ? 0 : -1;
}

/* The flight ended armed: the board must refuse a parameter save (a flash erase
 * would stall its loop) and a HITL restart. "" if it did; else what it did. */
static void armed_interlocks(hitl_t *h, char *msg, size_t cap)
{
    uint8_t pl[LINK_MAX_PAYLOAD];
    pil_frame_t f;
    link_command_t c = {2, 0x1234u}, r = {0, 0};  /* target_main.c CMD_PARAM_ROUND_TRIP */
    int save = 999, restart = 999;
    if (!h->tr.send(h->tr.ctx, LINK_MSG_COMMAND, pl, link_pack_command(&c, pl, sizeof pl)) &&
        !h->tr.wait(h->tr.ctx, LINK_MSG_COMMAND, HITL_REPLY_TIMEOUT_MS, &f) && !link_unpack_command(&r, f.payload, f.len))
        save = (int)(int32_t)r.arg;
    link_hitl_start_t st = {0, 0, 1000, 0};
    link_hitl_ready_t rd;
    if (!h->tr.send(h->tr.ctx, LINK_MSG_HITL_START, pl, link_pack_hitl_start(&st, pl, sizeof pl)) &&
        !h->tr.wait(h->tr.ctx, LINK_MSG_HITL_READY, HITL_REPLY_TIMEOUT_MS, &f) && !link_unpack_hitl_ready(&rd, f.payload, f.len))
        restart = rd.rc;
    snprintf(msg, cap, "parameter save %s (%d), HITL restart %s (%d)", save == -7 ? "refused" : "NOT REFUSED", save,
             restart == LINK_HITL_ERR_ARMED ? "refused" : "NOT REFUSED", restart);
}

static const char *hitl_err_text(int32_t rc)
{
    switch (rc) {
    case LINK_HITL_ERR_ARMED: return "the board is armed: disarm it first";
    case LINK_HITL_ERR_RATE: return "the board refuses the loop rate";
    case LINK_FC_ERR_BENCH_ON: return "a bench run owns the ESC outputs";
    case LINK_FC_ERR_TEXT: return "the airframe text did not arrive whole";
    case LINK_HITL_ERR_MOUNT: return "the board's IMU mounting is no rotation the loop knows";
    default: return "refused";
    }
}

/* ---- the command ---- */

static void help(void)
{
    printf("usage: anyrotor hitl --airframe F --scenario NAME (--board B | --port DEV[:BAUD]) [--rate-hz R]\n"
           "                     [--duration S] [--seed N] [--csv F] [--svg F] [--rate HZ] [--noise on|off]\n"
           "                     [--extras LIST] [--substeps N] [--props-off-ok] [--elf F] [--link semihost|usart]\n"
           "                     [--icount N] [--qemu-log F] [--timeout S] [--mixer float|fixed]\n"
           "                     [--mavlink udp:HOST:PORT]\n"
           "  the board's own flight loop (the standalone image) against the plant of `anyrotor fly`:\n"
           "  its readings come from the link, in its sensor frame and units; its ESC commands are\n"
           "  compared bit for bit with SITL's (the same period code on the host, same readings)\n"
           "  --board B       netduinoplus2 (Cortex-M4F, default) or netduino2 (Cortex-M3) in QEMU\n"
           "  --port DEV[:BAUD]  a real board on a serial port (needs the serial-port transport)\n"
           "  --rate-hz R     the loop rate: 1000 (default), 2000, 4000 or 8000\n"
           "  --props-off-ok  a real board drives its ESC outputs in HITL (TAKE THE PROPELLERS OFF);\n"
           "                  without it they stay at their disarmed value\n"
           "  --elf F         firmware image (default build/<board>/anyrotor.elf)\n"
           "  --link L        semihost (default: FIFOs, fast) or usart (QEMU's USART1)\n"
           "  --icount N      QEMU counts instructions, 2^N ns each: the period's cost in instructions\n"
           "  --qemu-log F    QEMU's output (default /dev/null)\n"
           "  --timeout S     wall-clock limit for QEMU (default 600)\n"
           "  --mixer M       the host reference's mixer: by default the image's (fixed on netduino2)\n"
           "  --mavlink udp:HOST:PORT  QEMU: the image's MAVLink UART (USART2) bridged to a ground station\n"
           "                  at HOST:PORT (answer to the sender's port); in HITL the board's vehicle\n"
           "                  watches: it streams and answers, the scenario flies\n");
}

int cmd_hitl(int argc, char **argv)
{
    cli_opt_t opt[] = {{"--airframe", 1, NULL}, {"--scenario", 1, NULL},  {"--duration", 1, NULL},
                       {"--seed", 1, NULL},     {"--csv", 1, NULL},       {"--svg", 1, NULL},
                       {"--rate", 1, NULL},     {"--noise", 1, NULL},     {"--extras", 1, NULL},
                       {"--substeps", 1, NULL}, {"--board", 1, NULL},     {"--elf", 1, NULL},
                       {"--link", 1, NULL},     {"--icount", 1, NULL},    {"--qemu-log", 1, NULL},
                       {"--timeout", 1, NULL},  {"--help", 0, NULL},      {"--mixer", 1, NULL},
                       {"--port", 1, NULL},     {"--rate-hz", 1, NULL},   {"--props-off-ok", 0, NULL},
                       {"--mavlink", 1, NULL}};
    const size_t n_opt = sizeof opt / sizeof opt[0];
    if (cli_parse("hitl", argc, argv, opt, n_opt)) return 2;
    if (cli_get(opt, n_opt, "--help")) { help(); return 0; }
    const char *af_path = cli_get(opt, n_opt, "--airframe"), *sc_name = cli_get(opt, n_opt, "--scenario");
    if (!af_path || !sc_name) {
        fprintf(stderr, "anyrotor hitl: --airframe and --scenario are required (anyrotor fly --list lists scenarios)\n");
        return 2;
    }
    const scenario_t *sc = scenario_find(sc_name);
    if (!sc) { fprintf(stderr, "anyrotor hitl: unknown scenario '%s' (anyrotor fly --list)\n", sc_name); return 2; }
    const char *board = cli_get(opt, n_opt, "--board"), *port = cli_get(opt, n_opt, "--port");
    if (board && port) { fprintf(stderr, "anyrotor hitl: --board (QEMU) or --port (a real board), not both\n"); return 2; }
    if (!board && !port) board = "netduinoplus2";
    if (port) board = NULL;
    const char *mavlink = cli_get(opt, n_opt, "--mavlink");
    if (mavlink && (port || strncmp(mavlink, "udp:", 4) || !strchr(mavlink + 4, ':'))) {
        fprintf(stderr, "anyrotor hitl: --mavlink udp:HOST:PORT, with --board only (a real board's MAVLink UART "
                        "goes to its telemetry radio)\n");
        return 2;
    }
    if (board && strcmp(board, "netduinoplus2") && strcmp(board, "netduino2")) {
        fprintf(stderr, "anyrotor hitl: --board must be netduinoplus2 or netduino2 (the boards QEMU models; "
                        "a real board: --port)\n");
        return 2;
    }
    char elf_default[256];
    snprintf(elf_default, sizeof elf_default, "build/%s/anyrotor.elf", board ? board : "");
    const char *elf = cli_get(opt, n_opt, "--elf");
    if (!elf) elf = elf_default;
    const char *s;
    int semihost = 1;
    if ((s = cli_get(opt, n_opt, "--link"))) {
        if (!strcmp(s, "usart")) semihost = 0;
        else if (strcmp(s, "semihost")) { fprintf(stderr, "anyrotor hitl: --link must be semihost or usart\n"); return 2; }
    }
    double v, duration = 0.0, rate = 100.0;
    int icount = -1, timeout_s = 600;
    unsigned rate_hz = SETTINGS_RATE_DEFAULT_HZ;
    if ((s = cli_get(opt, n_opt, "--rate-hz"))) {
        if (cli_number(s, &v) || v != (double)(unsigned)v || !settings_rate_ok((uint32_t)v)) {
            fprintf(stderr, "anyrotor hitl: --rate-hz must be 1000, 2000, 4000 or 8000\n");
            return 2;
        }
        rate_hz = (unsigned)v;
    }
    if ((s = cli_get(opt, n_opt, "--icount"))) {
        if (cli_number(s, &v) || !(v >= 0 && v <= 10) || v != (double)(int)v) {
            fprintf(stderr, "anyrotor hitl: --icount must be an integer shift in 0..10\n");
            return 2;
        }
        icount = (int)v;
    }
    if ((s = cli_get(opt, n_opt, "--timeout"))) {
        if (cli_number(s, &v) || !(v >= 1 && v <= 86400)) { fprintf(stderr, "anyrotor hitl: --timeout in 1..86400 s\n"); return 2; }
        timeout_s = (int)v;
    }
    sitl_cfg_t cfg;
    sitl_cfg_default(&cfg);
    if (sitl_cli_options("hitl", opt, n_opt, &cfg, &duration, &rate)) return 2;
    cfg.dt_s = 1.0 / (double)rate_hz;
    if ((float)cfg.dt_s != 1.0f / (float)rate_hz) {  /* the board computes its period so */
        fprintf(stderr, "anyrotor hitl: internal: the control period's float differs\n");
        return 1;
    }
    const mixer_backend_t *mixer;
    if (sitl_cli_mixer("hitl", opt, n_opt, board && !strcmp(board, "netduino2") ? "fixed" : "float", &mixer)) return 2;
    airframe_t af;
    char err[256];
    if (airframe_load(af_path, &af, err, sizeof err)) { fprintf(stderr, "anyrotor hitl: %s\n", err); return 1; }
    size_t text_len = 0;
    char *text = airframe_file_text(af_path, &text_len);
    if (!text) { fprintf(stderr, "anyrotor hitl: cannot read %s\n", af_path); return 1; }

    hitl_t *h = calloc(1, sizeof *h);
    sitl_t *sim = malloc(sizeof *sim);
    if (!h || !sim) { fprintf(stderr, "anyrotor hitl: out of memory\n"); free(h); free(sim); free(text); return 1; }
    h->cycles_min = UINT32_MAX;
    h->first_diff = -1;
    int rc = 1, tr_open = 0;
    if (sitl_init(sim, &af, &cfg)) {
        fprintf(stderr, "anyrotor hitl: %s: the plant refuses this airframe (singular inertia)\n", af_path);
        goto out;
    }
    if (mixer != &mixer_backend_float && sitl_use_mixer("hitl", sim, mixer)) goto out;
    h->sim = sim;
    const char *qlog = cli_get(opt, n_opt, "--qemu-log");
    link_hello_t hello;
    memset(&hello, 0, sizeof hello);
    if (port) {  /* a board that is up: it said HELLO long ago; STATUS tells the same */
        link_status_t bs;
        if (hitl_transport_serial(&h->tr, &h->port, port)) goto out;
        tr_open = 1;
        if (board_link_status(&h->port, &bs)) {
            fprintf(stderr, "anyrotor hitl: %s\n", h->port.why);
            goto out;
        }
        memcpy(hello.board, bs.board, sizeof hello.board);
        memcpy(hello.mcu, bs.mcu, sizeof hello.mcu);
        hello.cpu_hz = bs.cpu_hz;
        hello.protocol_version = bs.protocol_version;
        h->port.timeout_ms = HITL_REPLY_TIMEOUT_MS;
    } else {
        if (hitl_transport_qemu(&h->tr, &h->qemu, board, elf, semihost, icount, qlog ? qlog : "/dev/null", timeout_s,
                                mavlink))
            goto out;
        tr_open = 1;
        pil_frame_t f;
        if (h->tr.wait(h->tr.ctx, LINK_MSG_HELLO, PIL_LINK_BOOT_TIMEOUT_MS, &f) ||
            link_unpack_hello(&hello, f.payload, f.len)) {
            fprintf(stderr, "anyrotor hitl: no HELLO from the board within %d s\n", PIL_LINK_BOOT_TIMEOUT_MS / 1000);
            goto out;
        }
    }
    if (hello.protocol_version != LINK_PROTOCOL_VERSION) {
        fprintf(stderr, "anyrotor hitl: the image speaks link protocol %u, this host %u: rebuild it\n",
                hello.protocol_version, LINK_PROTOCOL_VERSION);
        goto out;
    }
    link_loop_status_t boot;
    int boot_ok = loop_status(h, &boot) == 0;
    int props_off = cli_get(opt, n_opt, "--props-off-ok") != NULL;
    if (props_off && !h->tr.emulated)
        fprintf(stderr, "anyrotor hitl: --props-off-ok: the board's ESC outputs follow the simulated flight. "
                        "THE PROPELLERS MUST BE OFF.\n");
    uint8_t flags = (h->tr.emulated || props_off) ? LINK_HITL_F_ESC : 0u;
    link_hitl_ready_t ready;
    if (hitl_start(h, text, text_len, rate_hz, flags, &ready)) {
        const char *w = h->tr.why(h->tr.ctx);
        fprintf(stderr, "anyrotor hitl: the board did not answer HITL_START%s%s\n", w && w[0] ? ": " : "", w ? w : "");
        goto out;
    }
    if (ready.rc > 0) {
        fprintf(stderr, "anyrotor hitl: the board's parser refuses %s:%u: %s\n", af_path, ready.line, ready.msg);
        goto out;
    }
    if (ready.rc != LINK_FC_OK && ready.rc != LINK_FC_ERR_UNFLYABLE) {
        fprintf(stderr, "anyrotor hitl: HITL refused (%d): %s\n", ready.rc, hitl_err_text(ready.rc));
        goto out;
    }
    if (ready.rate_hz != rate_hz) {
        fprintf(stderr, "anyrotor hitl: the board runs %u Hz, %u asked\n", ready.rate_hz, rate_hz);
        goto out;
    }
    memcpy(h->rot, ready.imu_rot, sizeof h->rot);
    int rot = imu_mount_rotation(h->rot);
    if (rot < 0) {
        fprintf(stderr, "anyrotor hitl: the board's IMU mounting is no rotation the loop knows\n");
        goto out;
    }
    /* SITL again, its simulated IMU mounted as the board's: its samples are in
     * the board's sensor frame, and its loop body turns them back exactly */
    cfg.loop.rotation = (uint8_t)rot;
    if (sitl_init(sim, &af, &cfg) || (mixer != &mixer_backend_float && sitl_use_mixer("hitl", sim, mixer))) goto out;
    if (!ready.fc_ok != !sim->loop.fc.ok)
        fprintf(stderr, "anyrotor hitl: warning: fc_init's verdict differs: board %d, host %d\n", ready.fc_ok,
                sim->loop.fc.ok);
    sim->fc_step_fn = hitl_step;
    sim->fc_step_ctx = h;

    const char *csv = cli_get(opt, n_opt, "--csv"), *svg = cli_get(opt, n_opt, "--svg");
    flight_log_t log, *logp;
    scen_result_t res;
    double wall;
    int flown = target_run("hitl", sc, sim, &af, duration, rate, csv, svg, &log, &logp, &res, &wall);
    if (flown != 0) {
        if (flown == 3) rc = 3;
        goto out;
    }
    if (h->failed) {
        fprintf(stderr, "anyrotor hitl: link lost: %s; the run is void\n", h->why);
        flight_log_free(&log);
        goto out;
    }
    printf("hitl %s %s on %s: %.6g s, seed %llu, loop %u Hz, plant %d RK4 step(s) per period, noise %s\n", af.name,
           sc->name, board ? board : hello.board, res.duration_s, (unsigned long long)cfg.seed, rate_hz, cfg.substeps,
           cfg.sensors.pos_noise_m > 0 ? "on" : "off");
    scen_print_metrics(&res, sim);
    printf("  board                        %s (%s), %u Hz, ESC outputs %s, %s in HITL\n", hello.board, hello.mcu,
           hello.cpu_hz, airframe_esc_protocol_name((af_esc_protocol_t)ready.esc_proto),
           ready.esc_driven ? "driven" : "held disarmed");
    printf("  IMU mounting                 body = [%d %d %d; %d %d %d; %d %d %d] sensor\n", h->rot[0], h->rot[1],
           h->rot[2], h->rot[3], h->rot[4], h->rot[5], h->rot[6], h->rot[7], h->rot[8]);
    if (boot_ok)
        printf("  at boot                      %s airframe %s, loop %u Hz, mode %u\n",
               boot.af_source == LINK_AF_STORED ? "stored" : boot.af_source == LINK_AF_BUILT_IN ? "built-in" : "no",
               boot.airframe, boot.rate_hz, boot.mode);
    printf("  link                         %s, %ld periods\n", h->tr.name, h->periods);
    printf("  ESC commands vs SITL         %s (%ld of %ld periods differ)\n", h->esc_diff ? "DIFFER" : "bit-identical",
           h->esc_diff, h->periods);
    printf("  telemetry vs SITL            %s (%ld of %ld periods differ)\n", h->tlm_diff ? "DIFFER" : "bit-identical",
           h->tlm_diff, h->periods);
    if (h->first_diff >= 0) printf("  first difference             period %ld\n", h->first_diff);
    if (h->periods > 0 && icount >= 0) {
        double mean = (double)h->cycles_sum / (double)h->periods;
        double per = 1e9 / ((double)hello.cpu_hz * (double)(1u << icount));  /* instructions per SysTick cycle */
        printf("  period instructions          min %.0f  mean %.0f  max %.0f  (icount shift %d; budget at %u Hz: %.0f)\n",
               h->cycles_min * per, mean * per, h->cycles_max * per, icount, rate_hz,
               (double)hello.cpu_hz / (double)rate_hz);
    }
    link_loop_status_t end;
    int end_ok = loop_status(h, &end) == 0;
    if (end_ok)
        printf("  board loop                   mode %u, %u periods, %u overruns, %u missed, %u late, worst %u us\n",
               end.mode, end.periods, end.overruns, end.missed, end.late, end.worst_us);
    if (end_ok && end.fs_state != 0) {  /* armed at the end: the interlocks must hold */
        char msg[160];
        armed_interlocks(h, msg, sizeof msg);
        printf("  armed interlocks             %s\n", msg);
    }
    fprintf(stderr, "hitl: %.1f s simulated in %.3f s wall (%.1fx real time, %.0f periods/s)\n", res.duration_s, wall,
            wall > 0 ? res.duration_s / wall : 0.0, wall > 0 ? (double)h->periods / wall : 0.0);
    rc = (h->esc_diff || h->tlm_diff) ? 4 : 0;
    {
        char title[160];
        snprintf(title, sizeof title, "%s, %s (seed %llu, HITL %s)", af.name, sc->name, (unsigned long long)cfg.seed,
                 board ? board : hello.board);
        if (fly_write_outputs(&log, af.n_rotors, title, csv, svg, "hitl")) rc = 1;
    }
    flight_log_free(&log);
out:
    if (tr_open) h->tr.close(h->tr.ctx);
    free(text);
    free(sim);
    free(h);
    return rc;
}
