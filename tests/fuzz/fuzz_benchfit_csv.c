/* tests/fuzz/fuzz_benchfit_csv.c - every bench-log reader of host_sim/benchfit_read.h
 * (CSV layouts and binary records, sniffed from the bytes), with and without
 * --poles and --columns, and then the fits on whatever was accepted: any input
 * must give a table or a message, never a crash, a hang or UB. */
#include <stdint.h>
#include <string.h>
#include "host_sim/benchfit_fit.h"
#include "host_sim/benchfit_read.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    bf_read_opts_t o;
    bf_read_opts_default(&o);
    /* the first byte picks the options, so the mutator explores them too */
    unsigned sel = size ? data[0] : 0;
    if (sel & 1) o.poles = 14;
    if (sel & 2) o.pwm_full = 65535;
    if (sel & 4) o.vcc_v = 12.0;
    if (sel & 8) o.columns = "thrust=Thrust (gf),rpm=rpm";
    bf_data_t d;
    bf_err_t e;
    if (bf_read_buffer((const char *)data, size, "fuzz.csv", &o, &d, &e) != 0) {
        if (memchr(e.msg, '\0', sizeof e.msg) == NULL) __builtin_trap(); /* message terminated */
        return 0;
    }
    if (d.n == 0 || d.n_motors < 1 || d.n_motors > BF_MAX_MOTORS) __builtin_trap();
    bf_fit_opts_t fo;
    bf_fit_opts_default(&fo);
    if (sel & 16) fo.fit_delay = 1;
    if (sel & 32) fo.tare = BF_TARE_FIT;
    fo.hover_thrust_n = 1.0;
    bf_result_t r;
    bf_fit(&d, &fo, &r);
    bf_result_free(&r);
    bf_data_free(&d);
    return 0;
}
