/* host_sim/sitl_cli.h - the simulation options that `anyrotor fly` and
 * `anyrotor pil` share: --duration, --seed, --rate, --noise, --extras, --substeps. */
#ifndef HOST_SIM_SITL_CLI_H
#define HOST_SIM_SITL_CLI_H

#include <stddef.h>
#include "host_sim/cli.h"
#include "host_sim/sitl.h"

/* Read those options from opts into *cfg, *duration_s and *rate_hz (left as
 * they are when absent). Prints "anyrotor CMD: ..." and returns 2 on a bad
 * value, else 0. */
int sitl_cli_options(const char *cmd, const cli_opt_t *opts, size_t n_opts, sitl_cfg_t *cfg,
                     double *duration_s, double *rate_hz);

#endif
