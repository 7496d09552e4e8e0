/* tests/fuzz/fuzz_scenario_csv.c - fuzz the scenario-file parser
 * (host_sim/scenario_file.h). Invariants that abort when broken: an accepted
 * file has 1..SCEN_FILE_MAX_ROWS rows with strictly increasing times from 0,
 * finite values and land in {0, 1}; a refused one says why. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "host_sim/scenario_file.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static scen_file_t f;
    char err[200];
    err[0] = '\0';
    if (scen_file_parse((const char *)data, size, &f, err, sizeof err)) {
        if (!err[0]) abort();
        return 0;
    }
    if (f.n < 1 || f.n > SCEN_FILE_MAX_ROWS) abort();
    for (int i = 0; i < f.n; i++) {
        const scen_row_t *r = &f.row[i];
        if (!(r->t >= 0.0) || (i && !(r->t > f.row[i - 1].t)) || (r->land != 0 && r->land != 1)) abort();
        for (int k = 0; k < 3; k++)
            if (!isfinite(r->p[k]) || !isfinite(r->v[k])) abort();
        if (!isfinite(r->yaw)) abort();
    }
    return 0;
}
