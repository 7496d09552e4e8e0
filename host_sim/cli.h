/* host_sim/cli.h - small helpers shared by the anyrotor subcommands:
 * "--flag value" option lookup, strict number and list parsing. */
#ifndef HOST_SIM_CLI_H
#define HOST_SIM_CLI_H

#include <stddef.h>

typedef struct {
    const char *name;    /* "--airframe" */
    int takes_value;     /* 0 for a switch like --json */
    const char *value;   /* filled by cli_parse: the value, "1" for a present switch, or NULL */
} cli_opt_t;

/* Match argv[0..argc) against opts; unknown options or a missing value print a
 * message naming the command and return -1. */
int cli_parse(const char *cmd, int argc, char **argv, cli_opt_t *opts, size_t n_opts);

/* Value of an option by name (NULL when absent). */
const char *cli_get(const cli_opt_t *opts, size_t n_opts, const char *name);

/* Strict double: the whole string must be a finite number. */
int cli_number(const char *s, double *out);

/* Comma-separated finite numbers; returns the count or -1 (bad item / more than max). */
int cli_number_list(const char *s, double *out, int max);

#endif
