/* host_sim/cmd_open_loop.c - `anyrotor open-loop`: the plant alone under constant
 * duties, as in the seed's Section 4: it starts at rest at the origin, level,
 * rotors stopped, with no ground, so the vehicle first falls until its rotors
 * spin up. Logs the DESIGN.md columns at --rate and plots the seed's panels. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "host_sim/airframe_file.h"
#include "host_sim/cli.h"
#include "host_sim/commands.h"
#include "host_sim/flight_log.h"
#include "host_sim/open_loop.h"
#include "host_sim/open_loop_plot.h"
#include "host_sim/plant.h"

static void help(void)
{
    printf("usage: anyrotor open-loop --airframe F --duty a1,...,aN --duration S\n"
           "                          [--rate HZ] [--dt S] [--extras LIST] [--csv F] [--svg F]\n"
           "  --airframe F   airframe file (README: airframe file format)\n"
           "  --duty LIST    N duties in [0,1], one per rotor in file order\n"
           "  --duration S   simulated seconds (> 0)\n"
           "  --rate HZ      log rate, default 100; rows at t = k/rate from t = 0\n"
           "  --dt S         integration step, default 1e-4 s (RK4; rounded so rows land on steps)\n"
           "  --extras LIST  plant extras: none (default), all, or battery,esc,gyro,drag\n"
           "  --csv F        write the log (t,px..qz,wx..wz,phi1..N,u1..N)\n"
           "  --svg F        write the figure (position, body velocity, ZYX Euler, rates, rotor speeds)\n");
}

int cmd_open_loop(int argc, char **argv)
{
    cli_opt_t opt[] = {{"--airframe", 1, NULL}, {"--duty", 1, NULL},  {"--duration", 1, NULL},
                       {"--rate", 1, NULL},     {"--dt", 1, NULL},    {"--extras", 1, NULL},
                       {"--csv", 1, NULL},      {"--svg", 1, NULL},   {"--help", 0, NULL}};
    const size_t n_opt = sizeof opt / sizeof opt[0];
    if (cli_parse("open-loop", argc, argv, opt, n_opt)) return 2;
    if (cli_get(opt, n_opt, "--help")) { help(); return 0; }

    const char *af_path = cli_get(opt, n_opt, "--airframe");
    const char *duty_s = cli_get(opt, n_opt, "--duty");
    const char *dur_s = cli_get(opt, n_opt, "--duration");
    if (!af_path || !duty_s || !dur_s) {
        fprintf(stderr, "anyrotor open-loop: --airframe, --duty and --duration are required\n");
        return 2;
    }
    airframe_t af;
    char err[256];
    if (airframe_load(af_path, &af, err, sizeof err)) {
        fprintf(stderr, "anyrotor open-loop: %s\n", err);
        return 1;
    }
    double duty[AR_MAX_ROTORS], duration, rate = 100.0, dt = OPEN_LOOP_DEFAULT_DT_S;
    int n = cli_number_list(duty_s, duty, AR_MAX_ROTORS);
    if (n != af.n_rotors) {
        fprintf(stderr, "anyrotor open-loop: --duty needs %d comma-separated numbers (one per rotor)\n",
                af.n_rotors);
        return 2;
    }
    for (int i = 0; i < n; i++)
        if (!(duty[i] >= 0 && duty[i] <= 1)) {
            fprintf(stderr, "anyrotor open-loop: duty %d = %g is outside [0, 1]\n", i + 1, duty[i]);
            return 2;
        }
    if (cli_number(dur_s, &duration) || !(duration > 0 && duration <= 1e6)) {
        fprintf(stderr, "anyrotor open-loop: --duration must be a number of seconds > 0\n");
        return 2;
    }
    const char *s;
    if ((s = cli_get(opt, n_opt, "--rate")) && (cli_number(s, &rate) || !(rate > 0 && rate <= 1e6))) {
        fprintf(stderr, "anyrotor open-loop: --rate must be a positive number of Hz\n");
        return 2;
    }
    if ((s = cli_get(opt, n_opt, "--dt")) && (cli_number(s, &dt) || !(dt > 0 && dt <= 0.01))) {
        fprintf(stderr, "anyrotor open-loop: --dt must be in (0, 0.01] s\n");
        return 2;
    }
    plant_extras_t ex;
    if (plant_extras_parse((s = cli_get(opt, n_opt, "--extras")) ? s : "none", &ex)) {
        fprintf(stderr, "anyrotor open-loop: --extras: expected none, all or a list of battery,esc,gyro,drag\n");
        return 2;
    }
    open_loop_cfg_t cfg = {.duration_s = duration, .rate_hz = rate, .dt_s = dt, .extras = ex};
    for (int i = 0; i < n; i++) cfg.duty[i] = duty[i];
    long steps_per_row;
    dt = open_loop_step_s(&af, &cfg, &steps_per_row);
    long rows = (long)floor(duration * rate + 1e-9);
    if ((double)rows * (double)steps_per_row > 5e9) {
        fprintf(stderr, "anyrotor open-loop: run too long (%.3g steps)\n", (double)rows * steps_per_row);
        return 2;
    }
    plant_t p;
    flight_log_t log;
    flight_log_init(&log);
    if (open_loop_run(&af, &cfg, &p, &log)) {
        fprintf(stderr, "anyrotor open-loop: out of memory for the log\n");
        flight_log_free(&log);
        return 1;
    }

    double rpy[3];
    quat_to_euler_zyx_d(p.x.q_bw, rpy);
    printf("open-loop %s: %d rotors, %.6g s at dt %.3g s, %ld rows at %g Hz\n", af.name, n, duration,
           dt, rows + 1, rate);
    printf("  final position   %12.6f %12.6f %12.6f m\n", p.x.p_w_m[0], p.x.p_w_m[1], p.x.p_w_m[2]);
    printf("  final velocity^b %12.6f %12.6f %12.6f m/s\n", p.x.v_b_m_s[0], p.x.v_b_m_s[1],
           p.x.v_b_m_s[2]);
    printf("  final attitude   roll %.4f  pitch %.4f  yaw %.4f deg (ZYX)\n", rpy[0] * 180 / 3.14159265358979323846,
           rpy[1] * 180 / 3.14159265358979323846, rpy[2] * 180 / 3.14159265358979323846);
    printf("  final body rates %12.6f %12.6f %12.6f rad/s\n", p.x.w_b_rad_s[0], p.x.w_b_rad_s[1],
           p.x.w_b_rad_s[2]);
    for (int i = 0; i < n; i++) {
        double ss = rotor_speed_steady_rad_s_d(&p.mp, duty[i], p.vcc_v);
        printf("  rotor %2d  duty %.4f  speed %10.4f rad/s  steady-state (analytic) %10.4f rad/s  "
               "tau %.1f ms\n", i + 1, duty[i], p.x.phi_rad_s[i], ss,
               1e3 * rotor_time_constant_s_d(&p.mp, ss));
    }
    int rc = 0;
    if ((s = cli_get(opt, n_opt, "--csv"))) {
        if (flight_log_write_csv(&log, s)) {
            fprintf(stderr, "anyrotor open-loop: cannot write %s: %s\n", s, strerror(errno));
            rc = 1;
        } else {
            printf("  wrote %s\n", s);
        }
    }
    if ((s = cli_get(opt, n_opt, "--svg"))) {
        char title[96];
        snprintf(title, sizeof title, "%s open loop, duty %s", af.name, duty_s);
        if (open_loop_plot(&log, n, title, s)) {
            fprintf(stderr, "anyrotor open-loop: cannot write %s: %s\n", s, strerror(errno));
            rc = 1;
        } else {
            printf("  wrote %s\n", s);
        }
    }
    flight_log_free(&log);
    return rc;
}
