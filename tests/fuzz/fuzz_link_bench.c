/* tests/fuzz/fuzz_link_bench.c - fuzz the bench-mode message unpackers of the
 * link (BENCH_START, BENCH_STOP, BENCH_INPUT, BENCH_LOG: firmware/link_frame.h).
 *
 * The input is used twice: as a byte stream into a link_decoder_t (every frame
 * it accepts goes through the unpackers) and as a payload itself. Invariants
 * that abort when broken: whatever unpacks packs back to the same bytes; an
 * accepted BENCH_START that bench_start takes runs a few steps with duties in
 * [0, duty_max]; an accepted BENCH_INPUT has at most LINK_MAX_ROTORS
 * speeds and NaN beyond them; an accepted BENCH_LOG's record is in range and
 * its 36-byte record v1 decodes to the same state. */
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
        bench_t run;
        if (bench_start(&run, &c, t, 0) == 0) {
            for (uint32_t k = 0; k < 3; k++) {
                bench_in_t bi;
                memset(&bi, 0, sizeof bi);
                bi.t_us = t + k * 250000u;
                bi.link_frame = 1;
                float duty[AR_MAX_ROTORS];
                bench_step(&run, &bi, duty, NULL);
                for (int i = 0; i < AR_MAX_ROTORS; i++)
                    if (!(duty[i] >= 0.0f && duty[i] <= c.duty_max)) abort();
            }
        }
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
    if (link_unpack_bench_log(&m, p, len) == LINK_OK) {
        const bench_record_t *r = &m.rec;
        if (r->state > BENCH_ABORTED || r->n_erpm < 0 || r->n_erpm > BENCH_LOG_MOTORS) abort();
        int n = link_pack_bench_log(&m, b, sizeof b);
        if (n != (int)len || memcmp(b, p, len) != 0) abort();
        uint8_t rec[BENCH_RECORD_BYTES];
        bench_record_t back;
        bench_record_encode(r, rec);
        if (bench_record_decode(rec, &back) || back.state != r->state || back.abort_reason != r->abort_reason ||
            back.t_us != r->t_us || back.seq != r->seq)
            abort();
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
