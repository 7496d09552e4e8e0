/* host_sim/cmd_fly.c - `anyrotor fly`: the firmware (fc_step) flying the plant
 * in lockstep (SITL) through one of the scenarios of host_sim/scenarios.c,
 * printing its metrics; the log (--csv) and figure (--svg) on request.
 * stdout depends only on the arguments (same seed, same bytes); the speed
 * and progress lines go to stderr. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include "host_sim/airframe_file.h"
#include "host_sim/cli.h"
#include "host_sim/commands.h"
#include "host_sim/fly_plot.h"
#include "host_sim/mav_sitl.h"
#include "host_sim/scenario_file.h"
#include "host_sim/scenarios.h"
#include "host_sim/scenarios_rc.h"
#include "host_sim/sitl_cli.h"

static void help(void)
{
    printf("usage: anyrotor fly --airframe F --scenario NAME [--duration S] [--seed N]\n"
           "                    [--csv F] [--svg F] [--rate HZ] [--noise on|off] [--extras LIST]\n"
           "                    [--substeps N] [--mixer float|fixed] [--list]\n"
           "                    [--rc crsf|sbus] [--rc-rate R] [--rc-corrupt P] [--rc-drop P]\n"
           "                    [--rc-gap P] [--rc-dropout T0,LEN] [--rc-log F]\n"
           "                    [--mavlink udp:HOST:PORT] [--realtime] [--speed X] [--params F]\n"
           "  --airframe F    airframe file\n"
           "  --scenario NAME one of the scenarios below, or FILE.csv: your own trajectory\n"
           "                  (columns t,x,y,z[,yaw][,vx,vy,vz][,land]; README: scenario files)\n"
           "  --duration S    simulated seconds (default: the scenario's)\n"
           "  --seed N        sensor noise seed (default 1); the same seed gives the same output\n"
           "  --csv F         log (DESIGN.md columns, then reference, command, estimate, state...)\n"
           "  --svg F         figure: trajectory against reference, attitude error, rotors, state\n"
           "  --rate HZ       log rate, default 100\n"
           "  --noise on|off  sensor noise and biases (default on; off leaves a 1-LSB IMU dither)\n"
           "  --extras LIST   plant extras: all (default), none, or battery,esc,gyro,drag\n"
           "  --substeps N    plant RK4 steps per 1 ms control period (default 1)\n"
           "  --mixer M       firmware mixer arithmetic: float (default) or fixed (integer\n"
           "                  allocation fast path, motor inversion, observer: the netduino2 image's)\n"
           RC_SIM_CLI_HELP
           "  --list          list the scenarios\n"
           "  --mavlink udp:HOST:PORT  be a MAVLink vehicle for a ground station at HOST:PORT\n"
           "                  (e.g. udp:127.0.0.1:14550, QGroundControl's port); paced to the wall\n"
           "                  clock; scenario gcs: commanded by it, ends 5 s after it falls silent\n"
           "  --realtime      pace the simulation to the wall clock (--speed 1)\n"
           "  --speed X       pace at X times real time (with --mavlink: default 1)\n"
           "  --params F      MAVLink parameter file: read at start, written on every store\n"
           "scenarios:\n");
    for (int i = 0; i < scenario_count(); i++)
        printf("  %-14s %s\n", scenario_at(i)->name, scenario_at(i)->help);
}

static double wall_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct {
    int show;
    double t_wall0, t_wall_last;
} progress_t;

static void progress(double t_s, double duration_s, void *ctx)
{
    progress_t *p = ctx;
    if (!p->show) return;
    double now = wall_s();
    if (now - p->t_wall_last < 0.25 && t_s < duration_s) return;
    p->t_wall_last = now;
    fprintf(stderr, "\r  fly: t = %.0f / %.0f s", t_s, duration_s);
    fflush(stderr);
}

int cmd_fly(int argc, char **argv)
{
    cli_opt_t opt[] = {{"--airframe", 1, NULL}, {"--scenario", 1, NULL}, {"--duration", 1, NULL},
                       {"--seed", 1, NULL},     {"--csv", 1, NULL},      {"--svg", 1, NULL},
                       {"--rate", 1, NULL},     {"--noise", 1, NULL},    {"--extras", 1, NULL},
                       {"--substeps", 1, NULL}, {"--list", 0, NULL},     {"--help", 0, NULL},
                       {"--mixer", 1, NULL},    {"--mavlink", 1, NULL},  {"--realtime", 0, NULL},
                       {"--speed", 1, NULL},    {"--params", 1, NULL},   RC_SIM_CLI_OPTS};
    const size_t n_opt = sizeof opt / sizeof opt[0];
    if (cli_parse("fly", argc, argv, opt, n_opt)) return 2;
    if (cli_get(opt, n_opt, "--help")) { help(); return 0; }
    if (cli_get(opt, n_opt, "--list")) {
        for (int i = 0; i < scenario_count(); i++)
            printf("%-14s %s\n", scenario_at(i)->name, scenario_at(i)->help);
        return 0;
    }
    const char *af_path = cli_get(opt, n_opt, "--airframe");
    const char *sc_name = cli_get(opt, n_opt, "--scenario");
    if (!af_path || !sc_name) {
        fprintf(stderr, "anyrotor fly: --airframe and --scenario are required (--help lists scenarios)\n");
        return 2;
    }
    const scenario_t *sc = scenario_find(sc_name);
    static scen_file_t sfile;
    if (!sc && scen_file_is_path(sc_name)) {
        char ferr[300];
        if (scen_file_load(sc_name, &sfile, ferr, sizeof ferr)) {
            fprintf(stderr, "anyrotor fly: --scenario %s\n", ferr);
            return 2;
        }
        sc = &sfile.sc;
    }
    if (!sc) {
        fprintf(stderr, "anyrotor fly: unknown scenario '%s'; one of:", sc_name);
        for (int i = 0; i < scenario_count(); i++) fprintf(stderr, " %s", scenario_at(i)->name);
        fprintf(stderr, "\n");
        return 2;
    }
    sitl_cfg_t cfg;
    sitl_cfg_default(&cfg);
    double duration = 0.0, rate = 100.0;
    if (sitl_cli_options("fly", opt, n_opt, &cfg, &duration, &rate)) return 2;
    const mixer_backend_t *mixer;
    if (sitl_cli_mixer("fly", opt, n_opt, "float", &mixer)) return 2;
    if (rc_sim_cli("fly", opt, n_opt, &cfg.rc)) return 2;
    if (cfg.rc.proto >= 0 && !scen_is_rc(sc)) {
        fprintf(stderr, "anyrotor fly: --rc: scenario '%s' has no stick inputs (the rc-* scenarios have)\n", sc_name);
        return 2;
    }
    airframe_t af;
    char err[256];
    if (airframe_load(af_path, &af, err, sizeof err)) {
        fprintf(stderr, "anyrotor fly: %s\n", err);
        return 1;
    }
    sitl_t *sim = malloc(sizeof *sim);
    if (!sim) { fprintf(stderr, "anyrotor fly: out of memory\n"); return 1; }
    if (sitl_init(sim, &af, &cfg)) {
        fprintf(stderr, "anyrotor fly: %s: the plant refuses this airframe (singular inertia)\n", af_path);
        free(sim);
        return 1;
    }
    if (mixer != &mixer_backend_float && sitl_use_mixer("fly", sim, mixer)) { free(sim); return 1; }
    if (!sim->loop.fc.ok)
        fprintf(stderr, "anyrotor fly: warning: %s cannot hover by the mixer's numbers; the firmware "
                        "will refuse to arm\n", af_path);
    const char *mav_spec = cli_get(opt, n_opt, "--mavlink");
    double speed = cli_get(opt, n_opt, "--realtime") || mav_spec ? 1.0 : 0.0;
    const char *speed_s = cli_get(opt, n_opt, "--speed");
    if (speed_s) {
        char *end;
        speed = strtod(speed_s, &end);
        if (*end || !(speed >= 0.0) || speed > 1e6) {
            fprintf(stderr, "anyrotor fly: --speed: expected a factor >= 0, got '%s'\n", speed_s);
            free(sim);
            return 2;
        }
    }
    static mav_sitl_t mavs;
    sitl_pace_t pace = {speed, 0.0};
    if (mav_spec) {
        char merr[256];
        if (mav_sitl_open(&mavs, sim, mav_spec, strcmp(sc->name, "gcs") == 0, speed,
                          cli_get(opt, n_opt, "--params"), merr, sizeof merr)) {
            fprintf(stderr, "anyrotor fly: %s\n", merr);
            mav_sitl_close(&mavs);
            free(sim);
            return 2;
        }
        sim->io_fn = mav_sitl_io;
        sim->io_ctx = &mavs;
    } else if (speed > 0.0) {
        sim->io_fn = sitl_pace_io;
        sim->io_ctx = &pace;
    }
    const char *csv = cli_get(opt, n_opt, "--csv"), *svg = cli_get(opt, n_opt, "--svg");
    flight_log_t log;
    flight_log_t *logp = fly_log_begin(&log, af.n_rotors, csv, svg);

    scen_result_t res;
    progress_t pr = {0, 0, 0};
    double dur = duration > 0 ? duration : sc->duration_s;
    pr.show = isatty(2) || dur > 300.0;
    pr.t_wall0 = pr.t_wall_last = wall_s();
    double w0 = wall_s();
    if (scenario_run(sc, sim, duration, logp, rate, &res, progress, &pr)) {
        fprintf(stderr, "anyrotor fly: out of memory for the log\n");
        flight_log_free(&log);
        free(sim);
        return 1;
    }
    double wall = wall_s() - w0;
    if (mav_spec) {
        fprintf(stderr, "fly: mavlink: %ld datagrams sent, %ld received, %u frames dropped (buffer), "
                        "%u bad CRC\n", mavs.tx_datagrams, mavs.rx_datagrams, (unsigned)mavs.mv.out_dropped,
                (unsigned)mavs.mv.rx.n_crc_bad);
        mav_sitl_close(&mavs);
    }
    if (pr.show) fprintf(stderr, "\n");
    if (!res.applicable) {
        printf("fly %s %s: not applicable: %s\n", af.name, sc->name, res.why);
        flight_log_free(&log);
        free(sim);
        return 3;
    }
    printf("fly %s %s: %.6g s, seed %llu, control %.0f Hz, plant %d RK4 step(s) per period, noise %s\n",
           af.name, sc->name, res.duration_s, (unsigned long long)cfg.seed, 1.0 / cfg.dt_s, cfg.substeps,
           cfg.sensors.pos_noise_m > 0 ? "on" : "off");
    if (scen_is_rc(sc))
        printf("  radio                        %s, a frame every %.3g ms\n",
               cfg.rc.proto == RC_PROTO_SBUS ? "SBUS" : "CRSF", 1e3 * cfg.rc.period_s);
    scen_print_metrics(&res, sim);
    fprintf(stderr, "fly: %.1f s simulated in %.3f s wall (%.0fx real time)\n", res.duration_s, wall,
            wall > 0 ? res.duration_s / wall : 0.0);
    char title[128];
    snprintf(title, sizeof title, "%s, %s (seed %llu)", af.name, sc->name, (unsigned long long)cfg.seed);
    int rc = fly_write_outputs(&log, af.n_rotors, title, csv, svg, "fly");
    flight_log_free(&log);
    free(sim);
    return rc;
}
