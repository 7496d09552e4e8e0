/* host_sim/sitl_cli.h - the simulation options that `anyrotor fly` and
 * `anyrotor pil` share: --duration, --seed, --rate, --noise, --extras, --substeps,
 * --mixer. */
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

/* --mixer float|fixed: the firmware mixer's per-period arithmetic (fc.h
 * fc_init_mixer); dflt ("float" or "fixed") when absent. Prints "anyrotor CMD:
 * ..." and returns 2 on a bad value, else 0 with *backend set. */
int sitl_cli_mixer(const char *cmd, const cli_opt_t *opts, size_t n_opts, const char *dflt,
                   const mixer_backend_t **backend);

/* After sitl_init: set the flight stack up again with that mixer backend.
 * Returns 0, or -1 (after saying so on stderr) when the airframe does not fit
 * the fixed-point formats and the float mixer would run instead. */
int sitl_use_mixer(const char *cmd, sitl_t *s, const mixer_backend_t *backend);

#endif
