/* host_sim/cmd_benchfit.c - `anyrotor benchfit LOG`: identify C_L, kappa, K_t,
 * R and J of a motor + propeller from a bench log (issue 6; the fits are
 * host_sim/benchfit_fit.h, the readers host_sim/benchfit_read.h). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "host_sim/airframe_file.h"
#include "host_sim/benchfit_fit.h"
#include "host_sim/benchfit_plot.h"
#include "host_sim/benchfit_read.h"
#include "host_sim/benchfit_report.h"
#include "host_sim/cli.h"
#include "host_sim/commands.h"

static void help(void)
{
    printf("usage: anyrotor benchfit LOG [options]\n"
           "  LOG               anyrotor bench log (CSV or binary records), RCbenchmark/Tyto CSV export,\n"
           "                    the Crazyflie thrust-stand sweep, or a CSV with named columns\n"
           "  --poles N         magnet poles, for electrical rpm (eRPM = rpm * N / 2)\n"
           "  --pwm-range A,B   ESC pulse (us) at duty 0 and 1, default 1000,2000\n"
           "  --pwm-full N      raw 'pwm' count at duty 1 (Crazyflie layout: 65535)\n"
           "  --vcc V           supply voltage when the log has none\n"
           "  --columns LIST    choose columns: quantity=Header,... (time duty pulse pwm rpm erpm\n"
           "                    thrust torque voltage current)\n"
           "  --settle S        a row is steady when the duty held for S s (default 0.4)\n"
           "  --steady-tol D    duty change allowed within a hold (default 0.002)\n"
           "  --step-min D      smallest duty step used for J (default 0.02)\n"
           "  --bins W          duty bin width of the K_t(alpha) table (default 0.05)\n"
           "  --duty-min D      the motor fits (K_t, c2, R) use duties >= D only (default 0)\n"
           "  --tare MODE       none (fit through the origin, default), zero (remove the mean\n"
           "                    reading at zero speed) or fit (fit an offset)\n"
           "  --hover-thrust N  thrust per rotor at hover, N, for the hover time constant\n"
           "  --airframe F      take the hover thrust (m g / N) and the poles from an airframe\n"
           "  --delay S         input delay of the J fit, s;  --fit-delay  fit it with J\n"
           "  --keys F          write the airframe keys to F\n"
           "  --svg F           plot data against fit (thrust-speed, torque-thrust, duty-speed,\n"
           "                    step responses)\n");
}

int cmd_benchfit(int argc, char **argv)
{
    const char *log_path = NULL;
    if (argc > 0 && strncmp(argv[0], "--", 2) != 0) {
        log_path = argv[0];
        argc--;
        argv++;
    }
    cli_opt_t opt[] = {{"--poles", 1, NULL},      {"--pwm-range", 1, NULL}, {"--pwm-full", 1, NULL},
                       {"--vcc", 1, NULL},        {"--columns", 1, NULL},   {"--settle", 1, NULL},
                       {"--steady-tol", 1, NULL}, {"--step-min", 1, NULL},  {"--bins", 1, NULL},       {"--duty-min", 1, NULL},
                       {"--tare", 1, NULL},       {"--hover-thrust", 1, NULL}, {"--airframe", 1, NULL},
                       {"--delay", 1, NULL},      {"--fit-delay", 0, NULL}, {"--keys", 1, NULL},
                       {"--svg", 1, NULL},        {"--log", 1, NULL},       {"--help", 0, NULL}};
    const size_t n_opt = sizeof opt / sizeof opt[0];
    if (cli_parse("benchfit", argc, argv, opt, n_opt)) return 2;
    if (cli_get(opt, n_opt, "--help")) { help(); return 0; }
    if (!log_path) log_path = cli_get(opt, n_opt, "--log");
    if (!log_path) {
        fprintf(stderr, "anyrotor benchfit: give the log file (anyrotor benchfit LOG [options])\n");
        return 2;
    }

    bf_read_opts_t ro;
    bf_read_opts_default(&ro);
    bf_fit_opts_t fo;
    bf_fit_opts_default(&fo);
    const char *s;
    double v, pr[2];
    if ((s = cli_get(opt, n_opt, "--airframe"))) {
        airframe_t af;
        char err[256];
        if (airframe_load(s, &af, err, sizeof err)) {
            fprintf(stderr, "anyrotor benchfit: %s\n", err);
            return 1;
        }
        fo.hover_thrust_n = af.mass_kg * AR_GRAVITY_M_S2 / af.n_rotors;
        ro.poles = af.motor_poles;
    }
    struct { const char *name; double *dst; double lo, hi; } nums[] = {
        {"--pwm-full", &ro.pwm_full, 1, 1e9},     {"--vcc", &ro.vcc_v, 1e-3, 1e4},
        {"--settle", &fo.settle_s, 0, 1e4},       {"--steady-tol", &fo.steady_tol, 0, 1},
        {"--step-min", &fo.step_min, 1e-6, 1},    {"--bins", &fo.bin_width, 1.0 / BF_MAX_BINS, 1},
        {"--hover-thrust", &fo.hover_thrust_n, 1e-9, 1e6}, {"--delay", &fo.delay_s, 0, 0.5},
        {"--duty-min", &fo.duty_min, 0, 1}};
    for (size_t i = 0; i < sizeof nums / sizeof nums[0]; i++) {
        if (!(s = cli_get(opt, n_opt, nums[i].name))) continue;
        if (cli_number(s, &v) || !(v >= nums[i].lo && v <= nums[i].hi)) {
            fprintf(stderr, "anyrotor benchfit: %s must be a number in [%g, %g]\n", nums[i].name, nums[i].lo,
                    nums[i].hi);
            return 2;
        }
        *nums[i].dst = v;
    }
    if ((s = cli_get(opt, n_opt, "--poles"))) {
        if (cli_number(s, &v) || v != (int)v || (int)v < 2 || (int)v % 2 || v > 200) {
            fprintf(stderr, "anyrotor benchfit: --poles must be an even number of magnet poles in 2..200\n");
            return 2;
        }
        ro.poles = (int)v;
    }
    if ((s = cli_get(opt, n_opt, "--pwm-range"))) {
        if (cli_number_list(s, pr, 2) != 2 || !(pr[1] > pr[0]) || pr[0] < 0) {
            fprintf(stderr, "anyrotor benchfit: --pwm-range needs MIN,MAX in us with MAX > MIN\n");
            return 2;
        }
        ro.pwm_min_us = pr[0];
        ro.pwm_max_us = pr[1];
    }
    if ((s = cli_get(opt, n_opt, "--tare"))) {
        if (strcmp(s, "none") == 0) fo.tare = BF_TARE_NONE;
        else if (strcmp(s, "zero") == 0) fo.tare = BF_TARE_ZERO;
        else if (strcmp(s, "fit") == 0) fo.tare = BF_TARE_FIT;
        else {
            fprintf(stderr, "anyrotor benchfit: --tare is none, zero or fit\n");
            return 2;
        }
    }
    fo.fit_delay = cli_get(opt, n_opt, "--fit-delay") != NULL;
    ro.columns = cli_get(opt, n_opt, "--columns");

    bf_data_t d;
    bf_err_t e;
    if (bf_read_file(log_path, &ro, &d, &e)) {
        fprintf(stderr, "anyrotor benchfit: %s\n", e.msg);
        return 1;
    }
    bf_result_t r;
    int fit_rc = bf_fit(&d, &fo, &r);
    bf_report(stdout, &d, &fo, &r);
    int rc = 0;
    if (fit_rc) {
        fprintf(stderr, "anyrotor benchfit: %s: no parameter could be identified (see the report)\n", log_path);
        rc = 1;
    }
    if ((s = cli_get(opt, n_opt, "--keys"))) {
        FILE *f = fopen(s, "w");
        if (!f) {
            fprintf(stderr, "anyrotor benchfit: cannot write %s: %s\n", s, strerror(errno));
            rc = 1;
        } else {
            bf_report_keys(f, &d, &r);
            if (fclose(f)) rc = 1;
            else printf("  wrote %s\n", s);
        }
    }
    if ((s = cli_get(opt, n_opt, "--svg"))) {
        if (bf_plot_svg(&d, &fo, &r, s)) {
            fprintf(stderr, "anyrotor benchfit: cannot write %s: %s\n", s, strerror(errno));
            rc = 1;
        } else {
            printf("  wrote %s\n", s);
        }
    }
    bf_result_free(&r);
    bf_data_free(&d);
    return rc;
}
