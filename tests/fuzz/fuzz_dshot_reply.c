/* tests/fuzz/fuzz_dshot_reply.c - fuzz the bidirectional-DShot reply decoder
 * (mixer/dshot_reply.h) and the command-frame check (mixer/dshot.h).
 *
 * The input is read in records of 6 bytes: a control byte, 4 bytes of a raw
 * line word (little endian), 1 byte of extra. Control bits 0-1 choose the
 * path: 0 the raw word at a length from the extra byte (mostly 21), 1 the raw
 * word masked to 21 bits, 2 a good frame of a 12-bit value with extra's bits
 * flipped into it, 3 the rest of the input as 16-bit edge times. Bit 2 turns
 * EDT on. Every decode must: not crash; keep the stats consistent; on success
 * give a finite speed >= 0 that matches the period, and re-encode to the very
 * line it came from (the chain is a bijection on good frames). The raw word
 * is also taken as a float eRPM through the simulated ESC's encoder, and as a
 * DShot command frame. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include "mixer/dshot.h"
#include "mixer/dshot_reply.h"

static void must(int cond)
{
    if (!cond) abort();
}

static void check_reply(const dshot_reply_t *r)
{
    if (r->kind == DSHOT_REPLY_ERPM) {
        must(isfinite(r->erpm) && r->erpm >= 0.0f);
        must((r->erpm == 0.0f) == (r->period_us == 0));
        must((r->period_us == 0) == (r->value12 == DSHOT_REPLY_STOPPED));
        must(r->period_us < DSHOT_REPLY_PERIOD_MAX_US);
        float w = dshot_rad_s_of_erpm(r->erpm, 14);
        must(isfinite(w) && w >= 0.0f);
    } else {
        must(r->kind >= DSHOT_EDT_TEMPERATURE && r->kind <= DSHOT_EDT_STATUS);
        must(isfinite(r->edt_value) && r->edt_value >= 0.0f);
    }
}

static uint32_t stats_sum(const dshot_reply_stats_t *s)
{
    return s->ok + s->err_length + s->err_start + s->err_edges + s->err_gcr + s->err_checksum + s->err_period;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    dshot_reply_stats_t st;
    memset(&st, 0, sizeof st);
    size_t i = 0;
    while (i + 6 <= size) {
        const uint8_t ctl = data[i], extra = data[i + 5];
        uint32_t raw = (uint32_t)data[i + 1] | (uint32_t)data[i + 2] << 8 | (uint32_t)data[i + 3] << 16 |
                       (uint32_t)data[i + 4] << 24;
        int edt = (ctl >> 2) & 1;
        dshot_reply_t r;
        int err;
        uint32_t line = raw;
        i += 6;
        switch (ctl & 3u) {
        case 0: {
            unsigned n_bits = (extra & 0x80u) ? extra & 0x3Fu : 21u;
            err = dshot_reply_decode(raw, n_bits, edt, &r, &st);
            if (err == DSHOT_REPLY_OK) must(n_bits == 21);
            break;
        }
        case 1:
            line = raw & 0x1FFFFFu;
            err = dshot_reply_decode(line, 21, edt, &r, &st);
            break;
        case 2:
            line = dshot_reply_line_of_value((uint16_t)(raw & 0xFFFu)) ^ ((uint32_t)extra << (raw >> 28));
            err = dshot_reply_decode(line, 21, edt, &r, &st);
            if (extra == 0) must(err == DSHOT_REPLY_OK || err == DSHOT_REPLY_ERR_PERIOD);
            break;
        default: {
            uint16_t edges[32];
            unsigned n = 0;
            while (n < 32 && i + 2 <= size) {
                edges[n++] = (uint16_t)(data[i] | data[i + 1] << 8);
                i += 2;
            }
            err = dshot_reply_decode_edges(edges, n, raw & 0x7FFFu, edt, &r, &st);
            line = 0;
            break;
        }
        }
        if (err == DSHOT_REPLY_OK) {
            check_reply(&r);
            if (line) must(dshot_reply_line_of_value(r.value12) == line);
        }
        must(st.frames == stats_sum(&st));

        /* the same bytes as a float eRPM for the simulated ESC: always a good
         * frame, read back within the encoding's truncation (< 1/256 of the period) */
        float want;
        memcpy(&want, &raw, sizeof want);
        err = dshot_reply_decode(dshot_reply_line_of_value(dshot_reply_value_of_erpm(want)), 21, 0, &r, &st);
        must(err == DSHOT_REPLY_OK);
        check_reply(&r);
        if (want > 0.0f) {
            double p_true = 6.0e7 / (double)want; /* rounded to whole us, then truncated to 9 bits */
            if (r.erpm == 0.0f) must(p_true >= DSHOT_REPLY_PERIOD_MAX_US - 0.5 - 1e-3 * p_true);
            else must(r.period_us <= (p_true < 1.0 ? 1.0 : p_true + 0.5 + 1e-6 * p_true) &&
                      r.period_us >= p_true * (1.0 - 1.0 / 256.0) - 0.5 - 1e-6 * p_true);
        } else {
            must(r.erpm == 0.0f);
        }
        must(st.frames == stats_sum(&st));

        /* the same bytes as a DShot command frame: a frame that passes rebuilds to itself */
        uint16_t value;
        int telem;
        for (int bidir = 0; bidir <= 1; bidir++)
            if (dshot_frame_parse((uint16_t)raw, bidir, &value, &telem) == DSHOT_OK)
                must(value <= 2047 && dshot_frame(value, telem, bidir) == (uint16_t)raw);
    }
    return 0;
}
