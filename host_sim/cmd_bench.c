/* host_sim/cmd_bench.c - `anyrotor bench`: the firmware's bench mode
 * (firmware/bench_mode.h) in SITL against the plant, or with --board in PIL
 * (the image in QEMU runs bench_step over the link, host_sim/bench_pil.h), or
 * with --port on a real board (its own clock and sensors, host_sim/bench_port.h);
 * writes the CSV bench log (host_sim/benchfit_sitl.h) that `anyrotor
 * benchfit` reads, and optionally the raw binary records. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "host_sim/airframe_file.h"
#include "host_sim/bench_pil.h"
#include "host_sim/bench_port.h"
#include "host_sim/board_link.h"
#include "host_sim/benchfit_sitl.h"
#include "host_sim/cli.h"
#include "host_sim/commands.h"

static void help(void)
{
    printf("usage: anyrotor bench --airframe F [options]\n"
           "  --airframe F     airframe file (motor, propeller, battery, motor_poles)\n"
           "  --motor N|all    ESC to drive, 1-based (default 1), or all\n"
           "  --profile P      steps | identify (default) | a list of segments:\n"
           "                   step:DUTY:HOLD, ramp:DUTY:TIME:HOLD, chirp:DUTY:AMP:F0:F1:TIME:HOLD\n"
           "  --duration S     cut the profile after S seconds (then the ramp-down)\n"
           "  --duty-max D     safety ceiling on the duty (default 1)\n"
           "  --ramp-down R    end-of-profile ramp, duty per second (default 2)\n"
           "  --current-max A  abort above this battery current (default: none)\n"
           "  --vbat-min V     abort below this battery voltage (default: none)\n"
           "  --rate HZ        loop and log rate (default 1000)\n"
           "  --extras LIST    plant extras: battery (default), none, all, or battery,esc,gyro,drag\n"
           "  --noise          realistic sensor noise: rpm 0.5 %%, thrust and torque 1 %%,\n"
           "                   10 mV, 20 mA, loop jitter 0.1 loop, 1 %% empty cells\n"
           "  --seed N         noise seed (default 1)\n"
           "  --csv F          write the CSV bench log\n"
           "  --bin F          write the binary link records\n"
           "  --no-load-cell   leave thrust and torque out of the log (a plain ESC log)\n"
           "  --abort-ramp R   stop, link loss, limits: ramp down at R duty/s (default: --ramp-down; 0 cuts at once)\n"
           "  --link-timeout S abort when the command link is silent for S s (default 0.5)\n"
           "  --stop-at S      send the stop command at S s of bench time\n"
           "PIL (the firmware image in QEMU runs the bench; the same log as SITL):\n"
           "  --board B        netduinoplus2 (Cortex-M4F) or netduino2 (Cortex-M3)\n"
           "  --elf F          image (default build/<board>/anyrotor.elf: make firmware BOARD=<board>)\n"
           "  --link L         semihost (default, fast) or usart (QEMU's USART1, slow)\n"
           "  --icount N       QEMU counts instructions, 2^N ns each\n"
           "  --qemu-log F     QEMU's output (default /dev/null)\n"
           "  --timeout S      wall-clock limit for QEMU (default 600)\n"
           "A real board (its own clock, ESCs, eRPM and battery; the host starts, stops and records):\n"
           "  --port DEV[:BAUD] the board's link serial port (default baud 460800); logs at 500 Hz\n"
           "  --silence-at S   tests: the host stops talking at S s; the target must ramp down on its own\n"
           "  --corrupt-at S   tests: a corrupt and a short BENCH_INPUT frame at S s; both dropped and counted\n");
}

/* SITL with --stop-at: the stop command in the period PIL sends it */
typedef struct {
    double stop_at_s;
    int sent;
} sitl_stop_t;

static bench_state_t sitl_stop_step(void *ctx, bench_t *b, bench_in_t *in, float duty[AR_MAX_ROTORS],
                                    bench_record_t *rec)
{
    sitl_stop_t *s = ctx;
    if (!s->sent && (double)in->t_us * 1e-6 >= s->stop_at_s) {
        in->stop_cmd = 1;
        s->sent = 1;
    }
    return bench_step(b, in, duty, rec);
}

/* end the profile at dur_s: the segment running then is shortened (a ramp or
 * a chirp keeps its rate and stops where it is) and the rest dropped */
static void profile_cut(bench_profile_t *p, float dur_s)
{
    float t = 0.0f;
    for (int i = 0; i < p->n_segments; i++) {
        bench_segment_t *g = &p->seg[i];
        float active = g->kind == BENCH_SEG_STEP ? 0.0f : g->time_s;
        if (t + active + g->hold_s <= dur_s) {
            t += active + g->hold_s;
            continue;
        }
        float left = dur_s - t;
        if (left < active) {
            if (g->kind == BENCH_SEG_RAMP) {
                float d0 = i > 0 ? p->seg[i - 1].duty : 0.0f;
                g->duty = d0 + (g->duty - d0) * left / g->time_s;
            } else {
                g->f1_hz = g->f0_hz + (g->f1_hz - g->f0_hz) * left / g->time_s;
            }
            g->time_s = left;
            g->hold_s = 0.0f;
        } else {
            g->hold_s = left - active;
        }
        p->n_segments = i + 1;
        return;
    }
}

int cmd_bench(int argc, char **argv)
{
    cli_opt_t opt[] = {{"--airframe", 1, NULL},  {"--motor", 1, NULL},     {"--profile", 1, NULL},
                       {"--duty-max", 1, NULL},  {"--ramp-down", 1, NULL}, {"--current-max", 1, NULL},
                       {"--vbat-min", 1, NULL},  {"--rate", 1, NULL},      {"--extras", 1, NULL},
                       {"--noise", 0, NULL},     {"--seed", 1, NULL},      {"--csv", 1, NULL},
                       {"--bin", 1, NULL},       {"--no-load-cell", 0, NULL}, {"--duration", 1, NULL},
                       {"--abort-ramp", 1, NULL}, {"--link-timeout", 1, NULL}, {"--stop-at", 1, NULL},
                       {"--board", 1, NULL},     {"--elf", 1, NULL},       {"--link", 1, NULL},
                       {"--icount", 1, NULL},    {"--qemu-log", 1, NULL},  {"--timeout", 1, NULL},
                       {"--silence-at", 1, NULL}, {"--corrupt-at", 1, NULL}, {"--port", 1, NULL},
                       {"--help", 0, NULL}};
    const size_t n_opt = sizeof opt / sizeof opt[0];
    if (cli_parse("bench", argc, argv, opt, n_opt)) return 2;
    if (cli_get(opt, n_opt, "--help")) { help(); return 0; }
    const char *af_path = cli_get(opt, n_opt, "--airframe"), *s;
    if (!af_path) {
        fprintf(stderr, "anyrotor bench: --airframe is required\n");
        return 2;
    }
    airframe_t af;
    char err[256];
    if (airframe_load(af_path, &af, err, sizeof err)) {
        fprintf(stderr, "anyrotor bench: %s\n", err);
        return 1;
    }
    bench_cfg_t cfg;
    memset(&cfg, 0, sizeof cfg);
    cfg.n_rotors = af.n_rotors;
    cfg.motor_mask = 1;
    cfg.duty_max = 1.0f;
    cfg.ramp_down_per_s = 2.0f;
    cfg.link_timeout_s = 0.5f;
    if ((s = cli_get(opt, n_opt, "--motor"))) {
        double m;
        if (strcmp(s, "all") == 0) {
            cfg.motor_mask = (af.n_rotors >= 32) ? 0xFFFFFFFFu : ((1u << af.n_rotors) - 1u);
        } else if (cli_number(s, &m) == 0 && m == (int)m && m >= 1 && m <= af.n_rotors) {
            cfg.motor_mask = 1u << ((int)m - 1);
        } else {
            fprintf(stderr, "anyrotor bench: --motor is 1..%d or all\n", af.n_rotors);
            return 2;
        }
    }
    char msg[256];
    if (bf_profile_parse((s = cli_get(opt, n_opt, "--profile")) ? s : "identify", &cfg.profile, msg, sizeof msg)) {
        fprintf(stderr, "anyrotor bench: %s\n", msg);
        return 2;
    }
    if ((s = cli_get(opt, n_opt, "--duration"))) {
        double dur;
        if (cli_number(s, &dur) || !(dur > 0 && dur <= 3600)) {
            fprintf(stderr, "anyrotor bench: --duration must be in (0, 3600] s\n");
            return 2;
        }
        profile_cut(&cfg.profile, (float)dur);
    }
    cfg.abort_ramp_per_s = -1.0f; /* unset: the ramp-down rate */
    struct { const char *name; float *dst; double lo, hi; } fl[] = {
        {"--duty-max", &cfg.duty_max, 1e-3, 1}, {"--ramp-down", &cfg.ramp_down_per_s, 0.01, 1e3},
        {"--current-max", &cfg.current_max_a, 1e-3, 1e4}, {"--vbat-min", &cfg.vbat_min_v, 1e-3, 1e3},
        {"--abort-ramp", &cfg.abort_ramp_per_s, 0, 1e3}, {"--link-timeout", &cfg.link_timeout_s, 1e-3, 60}};
    for (size_t i = 0; i < sizeof fl / sizeof fl[0]; i++) {
        double v;
        if (!(s = cli_get(opt, n_opt, fl[i].name))) continue;
        if (cli_number(s, &v) || !(v >= fl[i].lo && v <= fl[i].hi)) {
            fprintf(stderr, "anyrotor bench: %s must be in [%g, %g]\n", fl[i].name, fl[i].lo, fl[i].hi);
            return 2;
        }
        *fl[i].dst = (float)v;
    }
    if (cfg.abort_ramp_per_s < 0.0f) cfg.abort_ramp_per_s = cfg.ramp_down_per_s;
    if (cfg.abort_ramp_per_s > 0.0f && cfg.abort_ramp_per_s < 0.01f) {
        fprintf(stderr, "anyrotor bench: --abort-ramp is 0 (cut at once) or in [0.01, 1000]\n");
        return 2;
    }
    /* PIL options and the test hooks */
    bench_pil_opts_t po;
    bench_pil_opts_default(&po);
    const char *board = cli_get(opt, n_opt, "--board"), *port = cli_get(opt, n_opt, "--port");
    if (board && port) {
        fprintf(stderr, "anyrotor bench: --board (QEMU) or --port (a real board), not both\n");
        return 2;
    }
    struct { const char *name; double *dst; double lo, hi; int pil_only; } tm[] = {
        {"--stop-at", &po.stop_at_s, 0, 3600, 0}, {"--silence-at", &po.silence_at_s, 0, 3600, 1},
        {"--corrupt-at", &po.corrupt_at_s, 0, 3600, 1}};
    for (size_t i = 0; i < sizeof tm / sizeof tm[0]; i++) {
        if (!(s = cli_get(opt, n_opt, tm[i].name))) continue;
        if (tm[i].pil_only && !board && !(port && !strcmp(tm[i].name, "--silence-at"))) {
            fprintf(stderr, "anyrotor bench: %s needs --board (it tests the link)\n", tm[i].name);
            return 2;
        }
        if (cli_number(s, tm[i].dst) || !(*tm[i].dst >= tm[i].lo && *tm[i].dst <= tm[i].hi)) {
            fprintf(stderr, "anyrotor bench: %s must be in [0, 3600] s\n", tm[i].name);
            return 2;
        }
    }
    const char *pil_only[] = {"--elf", "--link", "--icount", "--qemu-log", "--timeout"};
    for (size_t i = 0; i < sizeof pil_only / sizeof pil_only[0]; i++)
        if (!board && cli_get(opt, n_opt, pil_only[i])) {
            fprintf(stderr, "anyrotor bench: %s needs --board\n", pil_only[i]);
            return 2;
        }
    if (board) {
        if (strcmp(board, "netduinoplus2") && strcmp(board, "netduino2")) {
            fprintf(stderr, "anyrotor bench: --board must be netduinoplus2 or netduino2 (the boards QEMU models)\n");
            return 2;
        }
        po.board = board;
        po.elf = cli_get(opt, n_opt, "--elf");
        po.qemu_log = cli_get(opt, n_opt, "--qemu-log");
        if ((s = cli_get(opt, n_opt, "--link"))) {
            if (!strcmp(s, "usart")) po.semihost = 0;
            else if (strcmp(s, "semihost")) { fprintf(stderr, "anyrotor bench: --link must be semihost or usart\n"); return 2; }
        }
        double v;
        if ((s = cli_get(opt, n_opt, "--icount"))) {
            if (cli_number(s, &v) || !(v >= 0 && v <= 10) || v != (double)(int)v) {
                fprintf(stderr, "anyrotor bench: --icount must be an integer shift in 0..10\n");
                return 2;
            }
            po.icount = (int)v;
        }
        if ((s = cli_get(opt, n_opt, "--timeout"))) {
            if (cli_number(s, &v) || !(v >= 1 && v <= 86400)) { fprintf(stderr, "anyrotor bench: --timeout in 1..86400 s\n"); return 2; }
            po.timeout_s = (int)v;
        }
    }
    bf_sitl_opts_t so;
    bf_sitl_opts_default(&so);
    so.load_cell = cli_get(opt, n_opt, "--no-load-cell") == NULL;
    if ((s = cli_get(opt, n_opt, "--rate")) && (cli_number(s, &so.rate_hz) || !(so.rate_hz >= 10 && so.rate_hz <= 1e5))) {
        fprintf(stderr, "anyrotor bench: --rate must be in [10, 1e5] Hz\n");
        return 2;
    }
    if ((s = cli_get(opt, n_opt, "--seed"))) {
        double v;
        if (cli_number(s, &v) || v < 0 || v != (double)(unsigned long long)v) {
            fprintf(stderr, "anyrotor bench: --seed must be a non-negative integer\n");
            return 2;
        }
        so.seed = (unsigned long long)v;
    }
    if (cli_get(opt, n_opt, "--noise")) {
        so.noise_rpm_rel = 0.005;
        so.noise_thrust_rel = so.noise_torque_rel = 0.01;
        so.noise_v_abs = 0.01;
        so.noise_i_abs = 0.02;
        so.jitter_s = 0.1 / so.rate_hz;
        so.missing_frac = 0.01;
    }
    plant_extras_t ex;
    if (plant_extras_parse((s = cli_get(opt, n_opt, "--extras")) ? s : "battery", &ex)) {
        fprintf(stderr, "anyrotor bench: --extras: expected none, all or a list of battery,esc,gyro,drag\n");
        return 2;
    }
    FILE *csv = NULL, *bin = NULL;
    const char *csv_path = cli_get(opt, n_opt, "--csv"), *bin_path = cli_get(opt, n_opt, "--bin");
    if (csv_path && !(csv = fopen(csv_path, "w"))) {
        fprintf(stderr, "anyrotor bench: cannot write %s: %s\n", csv_path, strerror(errno));
        return 1;
    }
    if (bin_path && !(bin = fopen(bin_path, "wb"))) {
        fprintf(stderr, "anyrotor bench: cannot write %s: %s\n", bin_path, strerror(errno));
        if (csv) fclose(csv);
        return 1;
    }
    bf_sitl_summary_t sum;
    bench_pil_report_t rep;
    sitl_stop_t stop = {po.stop_at_s, 0};
    if (!board && po.stop_at_s >= 0) {
        so.step_fn = sitl_stop_step;
        so.step_ctx = &stop;
    }
    if (port) {
        bench_port_opts_t bo = {port, po.stop_at_s, po.silence_at_s};
        bench_port_report_t brep;
        int link_failed = 0;
        int prc = bench_port_run(&af, &cfg, &bo, csv, bin, &sum, &brep, &link_failed, msg, sizeof msg);
        if (csv && fclose(csv) && prc == 0) { snprintf(msg, sizeof msg, "cannot write %s", csv_path); prc = -1; }
        if (bin && fclose(bin) && prc == 0) { snprintf(msg, sizeof msg, "cannot write %s", bin_path); prc = -1; }
        if (prc) {
            fprintf(stderr, "anyrotor bench: %s\n", msg);
            return link_failed ? BOARD_EXIT_LINK : 1;
        }
        printf("bench %s on %s (board clock): %d segment%s, %.3f s, %ld records at %g Hz, %s%s%s\n", af.name,
               brep.board, cfg.profile.n_segments, cfg.profile.n_segments == 1 ? "" : "s", sum.duration_s, sum.rows,
               1e6 / LINK_BENCH_BOARD_PERIOD_US, bench_state_name(sum.final_state),
               sum.final_state == BENCH_ABORTED ? ": " : "",
               sum.final_state == BENCH_ABORTED ? bench_abort_name(sum.abort_reason) : "");
        printf("  records lost on the link     %ld\n", brep.seq_gaps);
        printf("  ESC outputs at the end       %s\n", brep.esc_disarmed ? "disarmed" : "NOT DISARMED");
        if (csv_path) printf("  wrote %s\n", csv_path);
        if (bin_path) printf("  wrote %s\n", bin_path);
        return sum.final_state == BENCH_DONE ? 0 : 3;
    }
    int rc = board ? bench_pil_run(&af, &ex, &cfg, &so, &po, csv, bin, &sum, &rep, msg, sizeof msg)
                   : bf_sitl_run(&af, &ex, &cfg, &so, csv, bin, &sum, msg, sizeof msg);
    if (csv && fclose(csv) && rc == 0) { snprintf(msg, sizeof msg, "cannot write %s", csv_path); rc = -1; }
    if (bin && fclose(bin) && rc == 0) { snprintf(msg, sizeof msg, "cannot write %s", bin_path); rc = -1; }
    if (rc) {
        fprintf(stderr, "anyrotor bench: %s\n", msg);
        return 1;
    }
    printf("bench %s%s%s: %d segment%s, %.3f s, %ld records at %g Hz, max speed %.1f rad/s, %s%s%s\n", af.name,
           board ? " on " : "", board ? board : "",
           cfg.profile.n_segments, cfg.profile.n_segments == 1 ? "" : "s", sum.duration_s, sum.rows, so.rate_hz,
           sum.phi_max_rad_s, bench_state_name(sum.final_state),
           sum.final_state == BENCH_ABORTED ? ": " : "",
           sum.final_state == BENCH_ABORTED ? bench_abort_name(sum.abort_reason) : "");
    if (board) {
        printf("  target                       %s (%s), %u Hz, link %s\n", rep.hello.board, rep.hello.mcu,
               rep.hello.cpu_hz, po.semihost ? "semihosting" : "USART1");
        printf("  records vs SITL              %s (%ld of %ld periods differ)\n", rep.rec_diff ? "DIFFER" : "bit-identical",
               rep.rec_diff, rep.periods);
        if (rep.first_diff >= 0) printf("  first difference             t = %.6f s\n", rep.first_diff * 1e-6);
        if (rep.own_clock_records)
            printf("  after the host went silent   %ld records on the target's own clock\n", rep.own_clock_records);
        printf("  ESC output                   %s (%ld periods off the PWM pulse of the duty); at the end %s, %u us\n",
               rep.esc_bad ? "WRONG" : "as commanded", rep.esc_bad, rep.esc_disarmed ? "disarmed" : "NOT DISARMED",
               rep.esc_last);
        printf("  target link                  %u frames dropped, %u payloads refused\n", rep.dropped, rep.refused);
        fprintf(stderr, "bench pil: %.3f s of bench in %.2f s wall\n", sum.duration_s, rep.wall_s);
    }
    if (csv_path) printf("  wrote %s\n", csv_path);
    if (bin_path) printf("  wrote %s\n", bin_path);
    if (board && (rep.rec_diff || rep.esc_bad || !rep.esc_disarmed)) return 4;
    return sum.final_state == BENCH_DONE ? 0 : 3;
}
