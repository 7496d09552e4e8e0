/* host_sim/sitl_cli.c - see sitl_cli.h. */
#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "host_sim/sitl_cli.h"

static int parse_u64(const char *s, uint64_t *out)
{
    char *end;
    errno = 0;
    if (!s || !*s || *s == '-') return -1;
    unsigned long long v = strtoull(s, &end, 10);
    if (errno || *end) return -1;
    *out = (uint64_t)v;
    return 0;
}

int sitl_cli_options(const char *cmd, const cli_opt_t *opts, size_t n_opts, sitl_cfg_t *cfg,
                     double *duration_s, double *rate_hz)
{
    const char *s;
    double v;
    if ((s = cli_get(opts, n_opts, "--duration")) &&
        (cli_number(s, duration_s) || !(*duration_s > 0 && *duration_s <= 1e6))) {
        fprintf(stderr, "anyrotor %s: --duration must be a number of seconds in (0, 1e6]\n", cmd);
        return 2;
    }
    if ((s = cli_get(opts, n_opts, "--seed")) && parse_u64(s, &cfg->seed)) {
        fprintf(stderr, "anyrotor %s: --seed must be a non-negative integer\n", cmd);
        return 2;
    }
    if ((s = cli_get(opts, n_opts, "--rate")) &&
        (cli_number(s, rate_hz) || !(*rate_hz > 0 && *rate_hz <= 1000))) {
        fprintf(stderr, "anyrotor %s: --rate must be in (0, 1000] Hz\n", cmd);
        return 2;
    }
    if ((s = cli_get(opts, n_opts, "--noise"))) {
        if (strcmp(s, "on") == 0) sensors_cfg_default(&cfg->sensors, 1);
        else if (strcmp(s, "off") == 0) sensors_cfg_default(&cfg->sensors, 0);
        else { fprintf(stderr, "anyrotor %s: --noise must be on or off\n", cmd); return 2; }
    }
    if ((s = cli_get(opts, n_opts, "--extras")) && plant_extras_parse(s, &cfg->extras)) {
        fprintf(stderr, "anyrotor %s: --extras: expected none, all or a list of battery,esc,gyro,drag\n",
                cmd);
        return 2;
    }
    if ((s = cli_get(opts, n_opts, "--substeps"))) {
        if (cli_number(s, &v) || !(v >= 1 && v <= 100) || v != (double)(int)v) {
            fprintf(stderr, "anyrotor %s: --substeps must be an integer in 1..100\n", cmd);
            return 2;
        }
        cfg->substeps = (int)v;
    }
    return 0;
}

int sitl_cli_mixer(const char *cmd, const cli_opt_t *opts, size_t n_opts, const char *dflt,
                   const mixer_backend_t **backend)
{
    const char *s = cli_get(opts, n_opts, "--mixer");
    if (!s) s = dflt;
    if (strcmp(s, "float") == 0) *backend = &mixer_backend_float;
    else if (strcmp(s, "fixed") == 0) *backend = &mixer_backend_fixed;
    else { fprintf(stderr, "anyrotor %s: --mixer must be float or fixed\n", cmd); return 2; }
    return 0;
}

int sitl_use_mixer(const char *cmd, sitl_t *s, const mixer_backend_t *backend)
{
    fc_init_mixer(&s->loop.fc, &s->af, (float)s->cfg.dt_s, backend);
    if (mixer_backend(&s->loop.fc.mix) != backend) {
        fprintf(stderr, "anyrotor %s: %s: the motor or airframe does not fit the fixed-point mixer's formats\n",
                cmd, s->af.name);
        return -1;
    }
    return 0;
}
