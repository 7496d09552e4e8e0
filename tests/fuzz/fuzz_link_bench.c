/* tests/fuzz/fuzz_link_bench.c - fuzz the bench-mode message unpackers of the
 * link (BENCH_START, BENCH_STOP, BENCH_INPUT, BENCH_LOG: firmware/link_frame.h).
 *
 * The input is used twice: as a byte stream into a link_decoder_t (every frame
 * it accepts goes through the unpackers) and as a payload itself. Invariants
 * that abort when broken: whatever unpacks packs back to the same bytes; an
 * accepted BENCH_START is a configuration bench_cfg_check accepts and
 * bench_start takes; an accepted BENCH_INPUT has at most LINK_MAX_ROTORS
 * speeds and NaN beyond them; an accepted BENCH_LOG's record decodes and
 * re-encodes to its own bytes. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "firmware/link_frame.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void check_payload(const uint8_t *p, size_t len)
{
    uint8_t b[LINK_MAX_PAYLOAD];
    uint32_t t;
    bench_cfg_t c;
    if (link_unpack_bench_start(&t, &c, p, len) == LINK_OK) {
        if (bench_cfg_check(&c) != 0) abort();
        bench_t run;
        if (bench_start(&run, &c, t, 0) != 0) abort();
        int n = link_pack_bench_start(t, &c, b, sizeof b);
        if (n != (int)len || memcmp(b, p, len) != 0) abort();
    }
    if (link_unpack_bench_stop(p, len) == LINK_OK && len != 0) abort();
    bench_in_t in;
    unsigned k;
    if (link_unpack_bench_input(&in, &k, p, len) == LINK_OK) {
        if (k > LINK_MAX_ROTORS || in.stop_cmd || in.armed) abort();
        for (unsigned i = k; i < AR_MAX_ROTORS; i++)
            if (!isnan(in.erpm[i])) abort();
        int n = link_pack_bench_input(&in, k, b, sizeof b);
        if (n != (int)len || memcmp(b, p, len) != 0) abort();
    }
    link_bench_log_t m;
    bench_record_t r;
    if (link_unpack_bench_log(&m, &r, p, len) == LINK_OK) {
        if (r.state > 0x0F || r.n_erpm < 0 || r.n_erpm > BENCH_LOG_MOTORS) abort();
        int n = link_pack_bench_log(&m, b, sizeof b);
        if (n != (int)len || memcmp(b, p, len) != 0) abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    link_decoder_t d;
    link_decoder_init(&d);
    for (size_t i = 0; i < size; i++) {
        link_frame_t f;
        if (link_decoder_feed(&d, data[i], &f)) check_payload(f.payload, f.len);
    }
    check_payload(data, size > LINK_MAX_PAYLOAD ? LINK_MAX_PAYLOAD : size);
    return 0;
}
