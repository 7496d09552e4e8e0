/* tests/fuzz/fuzz_airframe.c - the airframe parser on arbitrary bytes: it must
 * never crash, and on refusal must leave the output untouched and name a line
 * within the input. */
#include <stdint.h>
#include <string.h>
#include "model/airframe.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    airframe_t af, before;
    memset(&af, 0x5a, sizeof af);
    before = af;
    af_error_t err;
    int rc = airframe_parse((const char *)data, size, &af, &err);
    if (rc != 0) {
        if (memcmp(&af, &before, sizeof af) != 0) __builtin_trap(); /* refused file must change nothing */
        int lines = 1;
        for (size_t i = 0; i < size; i++) lines += data[i] == '\n';
        if (err.line < 0 || err.line > lines || err.msg[0] == '\0') __builtin_trap();
    } else {
        if (af.n_rotors < 1 || af.n_rotors > AR_MAX_ROTORS || !(af.mass_kg > 0)) __builtin_trap();
    }
    return 0;
}
