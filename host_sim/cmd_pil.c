/* host_sim/cmd_pil.c - `anyrotor pil`: processor-in-the-loop. The same plant,
 * sensors and scenario as `anyrotor fly` (host_sim/sitl.c, scenarios.c), with
 * fc_step run by the real firmware image on an emulated Cortex-M (QEMU
 * netduinoplus2: M4F, or netduino2: M3, soft float) over the link protocol of
 * firmware/link_frame.h.
 *
 * Start-up: QEMU boots build/<board>/anyrotor.elf; the link is ARM semihosting
 * on two FIFOs in a temporary directory (default, ~10^4 exchanges/s) or
 * USART1 on a Unix socket (~10^2/s, --link usart). After the target's HELLO
 * the airframe file's text goes over in AIRFRAME chunks and FC_START: the
 * target parses it with the one parser (model/airframe.c) and runs fc_init.
 * Each control period sitl_step hands fc_step's input to pil_step (the
 * sitl_t.fc_step_fn seam), which sends it as FC_INPUT and returns what comes
 * back (FC_OUTPUT + FC_TLM) as the period's output; the plant then flies on
 * the target's ESC commands. The host also runs its own fc_step on the same
 * input (the shadow: what SITL would have commanded) and compares the two bit
 * for bit every period; the shadow also keeps the host's fc_t (which the
 * scenarios read, e.g. after a rotor is declared failed) in step. With
 * --icount N QEMU counts instructions (2^N ns each) and the target's SysTick
 * cycles of fc_step become instruction counts. stdout: the same summary as
 * fly plus the PIL lines; --csv/--svg as fly. */
#define _GNU_SOURCE
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "firmware/link_frame.h"
#include "host_sim/airframe_file.h"
#include "host_sim/stream_compare.h"
#include "host_sim/target_run.h"
#include "host_sim/cli.h"
#include "host_sim/commands.h"
#include "host_sim/fly_plot.h"
#include "host_sim/pil_link.h"
#include "host_sim/scenarios.h"
#include "host_sim/sitl_cli.h"

#define PIL_REPLY_TIMEOUT_MS 5000

typedef struct {
    pil_link_t link;                    /* QEMU and the link (host_sim/pil_link.h) */
    /* the flight */
    sitl_t *sim;
    uint32_t step;
    int failed;                         /* link lost: the run is void */
    long periods, esc_diff, tlm_diff, first_diff;
    uint64_t cycles_sum;
    uint32_t cycles_min, cycles_max;
    double t_wall0;
} pil_t;

/* Airframe text in chunks, then FC_START; the target's verdict. */
static int send_airframe(pil_t *p, const char *text, size_t len, float dt_s, link_fc_ready_t *ready)
{
    uint8_t pl[LINK_MAX_PAYLOAD];
    for (size_t off = 0; off < len; off += LINK_AF_CHUNK) {
        link_af_chunk_t c;
        c.offset = (uint16_t)off;
        c.n = (uint8_t)(len - off < LINK_AF_CHUNK ? len - off : LINK_AF_CHUNK);
        memcpy(c.bytes, text + off, c.n);
        if (pil_link_send(&p->link, LINK_MSG_AIRFRAME, pl, link_pack_af_chunk(&c, pl, sizeof pl))) return -1;
    }
    link_fc_start_t st = {(uint32_t)len, link_crc16(0xFFFF, (const uint8_t *)text, len), dt_s};
    if (pil_link_send(&p->link, LINK_MSG_FC_START, pl, link_pack_fc_start(&st, pl, sizeof pl))) return -1;
    pil_frame_t f;
    if (pil_link_wait(&p->link, LINK_MSG_FC_READY, PIL_REPLY_TIMEOUT_MS, &f)) return -1;
    return link_unpack_fc_ready(ready, f.payload, f.len) == LINK_OK ? 0 : -1;
}

/* ---- the seam: one period's fc_step on the target ---- */

static void pil_step(void *ctx, const fc_input_t *in, fc_output_t *out)
{
    pil_t *p = ctx;
    fc_output_t shadow;
    memset(&shadow, 0, sizeof shadow);
    fc_step(&p->sim->loop.fc, in, &shadow);    /* SITL's answer; keeps the host's fc_t in step */
    if (p->failed) {
        memset(out, 0, sizeof *out);      /* void run: motors off until it ends */
        out->n_rotors = shadow.n_rotors;
        out->tlm = shadow.tlm;
        return;
    }
    uint8_t pl[LINK_MAX_PAYLOAD];
    uint32_t step = p->step++;
    fc_output_t got;
    memset(&got, 0, sizeof got);
    pil_frame_t f;
    uint32_t k, cycles = 0, seen = 0;
    if (pil_link_send(&p->link, LINK_MSG_FC_INPUT, pl, link_pack_fc_input(step, in, pl, sizeof pl))) goto lost;
    while (seen != 7u) {
        if (pil_link_wait(&p->link, 0, PIL_REPLY_TIMEOUT_MS, &f)) goto lost;
        if (f.type == LINK_MSG_FC_OUTPUT) {
            if (link_unpack_fc_output(&k, &cycles, &got, f.payload, f.len) || k != step) goto bad;
            seen |= 1u;
        } else if (f.type == LINK_MSG_FC_TLM) {
            unsigned part;
            if (link_unpack_fc_tlm(&k, &part, &got.tlm, f.payload, f.len) || k != step) goto bad;
            seen |= 2u << part;
        } else if (f.type == LINK_MSG_FC_READY) {
            snprintf(p->link.why, sizeof p->link.why, "the target has no airframe (it rebooted?)");
            goto lost;
        }
    }
    p->periods++;
    p->cycles_sum += cycles;
    if (cycles < p->cycles_min) p->cycles_min = cycles;
    if (cycles > p->cycles_max) p->cycles_max = cycles;
    int esc_ok = stream_esc_equal(&got, &shadow), tlm_ok = stream_tlm_equal(&got.tlm, &shadow.tlm);
    if (!esc_ok) p->esc_diff++;
    if (!tlm_ok) p->tlm_diff++;
    if ((!esc_ok || !tlm_ok) && p->first_diff < 0) p->first_diff = (long)step;
    *out = got;
    return;
bad:
    snprintf(p->link.why, sizeof p->link.why, "a bad or out-of-order reply at period %u", step);
lost:
    if (!p->link.why[0]) snprintf(p->link.why, sizeof p->link.why, "no reply from the target for period %u", step);
    p->failed = 1;
    memset(out, 0, sizeof *out);
    out->n_rotors = shadow.n_rotors;
    out->tlm = shadow.tlm;
}

/* ---- the command ---- */

static void help(void)
{
    printf("usage: anyrotor pil --airframe F --scenario NAME [--board B] [--duration S] [--seed N]\n"
           "                    [--csv F] [--svg F] [--rate HZ] [--noise on|off] [--extras LIST]\n"
           "                    [--substeps N] [--elf F] [--link semihost|usart] [--icount N]\n"
           "                    [--qemu-log F] [--timeout S] [--mixer float|fixed]\n"
           "  the options of `anyrotor fly` (same plant, sensors, scenario, log, figure), and:\n"
           "  --board B       netduinoplus2 (Cortex-M4F, default) or netduino2 (Cortex-M3)\n"
           "  --elf F         firmware image (default build/<board>/anyrotor.elf: make firmware BOARD=<board>)\n"
           "  --link L        semihost (default: FIFOs, fast) or usart (QEMU's USART1, ~100 periods/s)\n"
           "  --icount N      QEMU counts instructions, 2^N ns each: fc_step's cost in instructions\n"
           "  --qemu-log F    QEMU's output (default /dev/null)\n"
           "  --timeout S     wall-clock limit for QEMU (default 600)\n"
           "  --mixer M       mixer arithmetic of the host's reference run: by default the image's\n"
           "                  (fixed on netduino2, built with AR_MIXER_FIXED=1; float on netduinoplus2)\n");
}

static void print_summary(const scen_result_t *res, const sitl_t *sim, const airframe_t *af, const scenario_t *sc,
                          const char *board)
{
    const sitl_cfg_t *cfg = &sim->cfg;
    printf("pil %s %s on %s: %.6g s, seed %llu, control %.0f Hz, plant %d RK4 step(s) per period, noise %s\n",
           af->name, sc->name, board, res->duration_s, (unsigned long long)cfg->seed, 1.0 / cfg->dt_s,
           cfg->substeps, cfg->sensors.pos_noise_m > 0 ? "on" : "off");
    scen_print_metrics(res, sim);
}

int cmd_pil(int argc, char **argv)
{
    cli_opt_t opt[] = {{"--airframe", 1, NULL}, {"--scenario", 1, NULL}, {"--duration", 1, NULL},
                       {"--seed", 1, NULL},     {"--csv", 1, NULL},      {"--svg", 1, NULL},
                       {"--rate", 1, NULL},     {"--noise", 1, NULL},    {"--extras", 1, NULL},
                       {"--substeps", 1, NULL}, {"--board", 1, NULL},    {"--elf", 1, NULL},
                       {"--link", 1, NULL},     {"--icount", 1, NULL},   {"--qemu-log", 1, NULL},
                       {"--timeout", 1, NULL},  {"--help", 0, NULL},     {"--mixer", 1, NULL}};
    const size_t n_opt = sizeof opt / sizeof opt[0];
    if (cli_parse("pil", argc, argv, opt, n_opt)) return 2;
    if (cli_get(opt, n_opt, "--help")) { help(); return 0; }
    const char *af_path = cli_get(opt, n_opt, "--airframe"), *sc_name = cli_get(opt, n_opt, "--scenario");
    if (!af_path || !sc_name) {
        fprintf(stderr, "anyrotor pil: --airframe and --scenario are required (anyrotor fly --list lists scenarios)\n");
        return 2;
    }
    const scenario_t *sc = scenario_find(sc_name);
    if (!sc) { fprintf(stderr, "anyrotor pil: unknown scenario '%s' (anyrotor fly --list)\n", sc_name); return 2; }
    const char *board = cli_get(opt, n_opt, "--board");
    if (!board) board = "netduinoplus2";
    if (strcmp(board, "netduinoplus2") && strcmp(board, "netduino2")) {
        fprintf(stderr, "anyrotor pil: --board must be netduinoplus2 or netduino2 (the boards QEMU models)\n");
        return 2;
    }
    char elf_default[256];
    snprintf(elf_default, sizeof elf_default, "build/%s/anyrotor.elf", board);
    const char *elf = cli_get(opt, n_opt, "--elf");
    if (!elf) elf = elf_default;
    const char *s;
    int semihost = 1;
    if ((s = cli_get(opt, n_opt, "--link"))) {
        if (!strcmp(s, "usart")) semihost = 0;
        else if (strcmp(s, "semihost")) { fprintf(stderr, "anyrotor pil: --link must be semihost or usart\n"); return 2; }
    }
    double v, duration = 0.0, rate = 100.0;
    int icount = -1, timeout_s = 600;
    if ((s = cli_get(opt, n_opt, "--icount"))) {
        if (cli_number(s, &v) || !(v >= 0 && v <= 10) || v != (double)(int)v) {
            fprintf(stderr, "anyrotor pil: --icount must be an integer shift in 0..10\n");
            return 2;
        }
        icount = (int)v;
    }
    if ((s = cli_get(opt, n_opt, "--timeout"))) {
        if (cli_number(s, &v) || !(v >= 1 && v <= 86400)) { fprintf(stderr, "anyrotor pil: --timeout in 1..86400 s\n"); return 2; }
        timeout_s = (int)v;
    }
    sitl_cfg_t cfg;
    sitl_cfg_default(&cfg);
    if (sitl_cli_options("pil", opt, n_opt, &cfg, &duration, &rate)) return 2;
    const mixer_backend_t *mixer;
    if (sitl_cli_mixer("pil", opt, n_opt, strcmp(board, "netduino2") ? "float" : "fixed", &mixer)) return 2;
    airframe_t af;
    char err[256];
    if (airframe_load(af_path, &af, err, sizeof err)) { fprintf(stderr, "anyrotor pil: %s\n", err); return 1; }
    size_t text_len = 0;
    char *text = airframe_file_text(af_path, &text_len);
    if (!text) { fprintf(stderr, "anyrotor pil: cannot read %s\n", af_path); return 1; }

    pil_t *p = calloc(1, sizeof *p);
    sitl_t *sim = malloc(sizeof *sim);
    if (!p || !sim) { fprintf(stderr, "anyrotor pil: out of memory\n"); free(p); free(sim); free(text); return 1; }
    pil_link_init(&p->link);
    p->cycles_min = UINT32_MAX;
    p->first_diff = -1;
    if (sitl_init(sim, &af, &cfg)) {
        fprintf(stderr, "anyrotor pil: %s: the plant refuses this airframe (singular inertia)\n", af_path);
        free(p); free(sim); free(text);
        return 1;
    }
    if (mixer != &mixer_backend_float && sitl_use_mixer("pil", sim, mixer)) {
        free(p); free(sim); free(text);
        return 1;
    }
    p->sim = sim;
    const char *qlog = cli_get(opt, n_opt, "--qemu-log");
    int rc = 1;
    link_hello_t hello;
    link_fc_ready_t ready;
    pil_frame_t f;
    if (pil_link_start(&p->link, board, elf, semihost, icount, qlog ? qlog : "/dev/null", timeout_s)) {
        fprintf(stderr, "anyrotor pil: could not start qemu-system-arm -M %s\n", board);
        goto out;
    }
    if (pil_link_hello(&p->link, &hello)) {
        fprintf(stderr, "anyrotor pil: %s\n", p->link.why);
        goto out;
    }
    if (send_airframe(p, text, text_len, (float)cfg.dt_s, &ready)) {
        fprintf(stderr, "anyrotor pil: the target did not take the airframe%s%s\n", p->link.why[0] ? ": " : "", p->link.why);
        goto out;
    }
    if (ready.rc > 0) {
        fprintf(stderr, "anyrotor pil: the target's parser refuses %s:%u: %s\n", af_path, ready.line, ready.msg);
        goto out;
    }
    if (ready.rc != LINK_FC_OK && ready.rc != LINK_FC_ERR_UNFLYABLE) {
        fprintf(stderr, "anyrotor pil: airframe upload failed (%d)\n", ready.rc);
        goto out;
    }
    if (!ready.fc_ok != !sim->loop.fc.ok)
        fprintf(stderr, "anyrotor pil: warning: fc_init's verdict differs: target %d, host %d\n", ready.fc_ok, sim->loop.fc.ok);
    if (!sim->loop.fc.ok)
        fprintf(stderr, "anyrotor pil: warning: %s cannot hover by the mixer's numbers; the firmware will refuse to arm\n",
                af_path);
    sim->fc_step_fn = pil_step;
    sim->fc_step_ctx = p;

    const char *csv = cli_get(opt, n_opt, "--csv"), *svg = cli_get(opt, n_opt, "--svg");
    flight_log_t log, *logp;
    scen_result_t res;
    double wall;
    int flown = target_run("pil", sc, sim, &af, duration, rate, csv, svg, &log, &logp, &res, &wall);
    if (flown != 0) {
        if (flown == 3) rc = 3;
        goto out;
    }
    if (p->failed) {
        fprintf(stderr, "anyrotor pil: link lost: %s; the run is void\n", p->link.why);
        flight_log_free(&log);
        goto out;
    }
    print_summary(&res, sim, &af, sc, board);
    printf("  target                       %s (%s), %u Hz, ESC outputs %s%s (airframe: %s)\n", hello.board,
           hello.mcu, hello.cpu_hz, airframe_esc_protocol_name((af_esc_protocol_t)ready.esc_proto),
           ready.esc_rc ? ", fallback" : "", airframe_esc_protocol_name(af.esc_protocol));
    printf("  link                         %s, %ld periods\n", (hello.board_flags & 0x8u) ? "semihosting" : "USART1",
           p->periods);
    printf("  ESC commands vs SITL         %s (%ld of %ld periods differ)\n",
           p->esc_diff ? "DIFFER" : "bit-identical", p->esc_diff, p->periods);
    printf("  telemetry vs SITL            %s (%ld of %ld periods differ)\n",
           p->tlm_diff ? "DIFFER" : "bit-identical", p->tlm_diff, p->periods);
    if (p->first_diff >= 0) printf("  first difference             period %ld\n", p->first_diff);
    if (p->periods > 0 && icount >= 0) {
        double mean = (double)p->cycles_sum / (double)p->periods;
        double per = 1e9 / ((double)hello.cpu_hz * (double)(1u << icount));  /* instructions per SysTick cycle */
        printf("  fc_step instructions         min %.0f  mean %.0f  max %.0f  (icount shift %d)\n",
               p->cycles_min * per, mean * per, p->cycles_max * per, icount);
    } else if (p->periods > 0) {
        printf("  fc_step cost                 --icount N counts instructions (SysTick runs on wall time here)\n");
    }
    link_bench_t ram = {2, 0, 0, 0};  /* target_main.c BENCH_RAM */
    uint8_t pl[LINK_MAX_PAYLOAD];
    if (!pil_link_send(&p->link, LINK_MSG_BENCH_REQ, pl, link_pack_bench(&ram, pl, sizeof pl)) &&
        !pil_link_wait(&p->link, LINK_MSG_BENCH_RESULT, PIL_REPLY_TIMEOUT_MS, &f) && !link_unpack_bench(&ram, f.payload, f.len))
        printf("  target RAM                   %u B static + %u B stack peak = %u B (fc_t %u B)\n", ram.arg, ram.cycles,
               ram.arg + ram.cycles, ready.fc_bytes);
    fprintf(stderr, "pil: %.1f s simulated in %.3f s wall (%.1fx real time, %.0f periods/s)\n", res.duration_s, wall,
            wall > 0 ? res.duration_s / wall : 0.0, wall > 0 ? (double)p->periods / wall : 0.0);
    rc = (p->esc_diff || p->tlm_diff) ? 4 : 0;
    {
        char title[160];
        snprintf(title, sizeof title, "%s, %s (seed %llu, PIL %s)", af.name, sc->name, (unsigned long long)cfg.seed, board);
        if (fly_write_outputs(&log, af.n_rotors, title, csv, svg, "pil")) rc = 1;
    }
    flight_log_free(&log);
out:
    pil_link_stop(&p->link);
    free(text);
    free(sim);
    free(p);
    return rc;
}
