/* tests/fuzz/fuzz_bench_record.c - the firmware's binary bench record decoder
 * (firmware/bench_mode.h) on every 36-byte window of the input: whatever it
 * accepts must encode back to the same header, duty, motors and the fields
 * marked valid (where the float carries them exactly). */
#include <stdint.h>
#include <string.h>
#include "firmware/bench_mode.h"

static uint32_t le(const uint8_t *p, int n)
{
    uint32_t v = 0;
    for (int i = n - 1; i >= 0; i--) v = (v << 8) | p[i];
    return v;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    for (size_t i = 0; i + BENCH_RECORD_BYTES <= size; i++) {
        const uint8_t *in = data + i;
        bench_record_t r;
        if (bench_record_decode(in, &r) != 0) continue;
        if (r.n_erpm < 0 || r.n_erpm > BENCH_LOG_MOTORS) __builtin_trap();
        uint8_t out[BENCH_RECORD_BYTES];
        bench_record_encode(&r, out);
        if (memcmp(out, in, 9) != 0 || memcmp(out + 10, in + 10, 2) != 0 || memcmp(out + 16, in + 16, 2) != 0)
            __builtin_trap();
        if ((in[9] & 1) && le(out + 12, 2) != le(in + 12, 2)) __builtin_trap();
        if ((in[9] & 2) && le(in + 14, 2) != 0x8000u && le(out + 14, 2) != le(in + 14, 2)) __builtin_trap();
        for (int k = 0; k < r.n_erpm; k++)
            if ((in[9] & (4u << k)) && le(in + 18 + 4 * k, 4) < (1u << 24) &&
                le(out + 18 + 4 * k, 4) != le(in + 18 + 4 * k, 4))
                __builtin_trap();
    }
    return 0;
}
