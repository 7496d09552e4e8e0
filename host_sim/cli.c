/* host_sim/cli.c - option and number parsing for the anyrotor subcommands. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "host_sim/cli.h"

int cli_parse(const char *cmd, int argc, char **argv, cli_opt_t *opts, size_t n_opts)
{
    for (int i = 0; i < argc; i++) {
        size_t k = 0;
        while (k < n_opts && strcmp(argv[i], opts[k].name) != 0) k++;
        if (k == n_opts) {
            fprintf(stderr, "anyrotor %s: unknown option '%s' (see anyrotor %s --help)\n", cmd,
                    argv[i], cmd);
            return -1;
        }
        if (opts[k].takes_value) {
            if (i + 1 >= argc) {
                fprintf(stderr, "anyrotor %s: option %s needs a value\n", cmd, argv[i]);
                return -1;
            }
            opts[k].value = argv[++i];
        } else {
            opts[k].value = "1";
        }
    }
    return 0;
}

const char *cli_get(const cli_opt_t *opts, size_t n_opts, const char *name)
{
    for (size_t k = 0; k < n_opts; k++)
        if (strcmp(opts[k].name, name) == 0) return opts[k].value;
    return NULL;
}

int cli_number(const char *s, double *out)
{
    if (!s || !*s) return -1;
    char *end;
    double v = strtod(s, &end);
    if (*end != '\0' || !isfinite(v)) return -1;
    *out = v;
    return 0;
}

int cli_number_list(const char *s, double *out, int max)
{
    int n = 0;
    char item[64];
    while (s && *s) {
        size_t len = strcspn(s, ",");
        if (len == 0 || len >= sizeof item || n >= max) return -1;
        memcpy(item, s, len);
        item[len] = '\0';
        if (cli_number(item, &out[n])) return -1;
        n++;
        s += len;
        if (*s == ',') {
            s++;
            if (!*s) return -1;
        }
    }
    return n;
}
