/* tests/fuzz/fuzz_crsf.c - fuzz the CRSF decoder (firmware/rc/crsf.h) and,
 * behind it, the RC command source (firmware/rc/rc_rx.h).
 *
 * The input is a byte stream; its first byte picks the arrival spacing of
 * the rest (0: all at t = 0, as from a file; else that many microseconds,
 * every 16th byte after a pause of 300 us times its low nibble). Invariants
 * that abort when broken: the counters only grow and account for no more
 * frames than bytes / 4; every channel lies in the mapping's range
 * 881..2159 us; link quality is -1 or 0..100; the RC source's command is
 * valid (finite, throttle in [0, 1], unit quaternion, mode in range) every
 * period. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include "firmware/rc/crsf.h"
#include "firmware/rc/rc_rx.h"
#include "tests/fuzz/rc_cmd_check.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size == 0) return 0;
    uint32_t step = data[0];
    crsf_decoder_t d;
    crsf_init(&d);
    static rc_rx_t rx; /* (large: off the stack) */
    rc_rx_init(&rx, RC_PROTO_CRSF, NULL, 0.001f);
    rc_vehicle_t v = {0, 1, 0.3f, {0.0f, 0.0f, 0.0f}, 0.4f};
    uint32_t t = 0, now = 0;
    rc_counters_t prev = d.cnt;
    for (size_t i = 1; i < size; i++) {
        t += step + ((i % 16) == 0 ? 300u * (data[i] & 0x0Fu) : 0u);
        crsf_result_t r = crsf_feed(&d, data[i], t);
        rc_rx_feed(&rx, data[i], t);
        const rc_counters_t *c = &d.cnt;
        if (c->frames < prev.frames || c->crc_errors < prev.crc_errors || c->malformed < prev.malformed ||
            c->resyncs < prev.resyncs || c->channel_frames > c->frames)
            abort();
        prev = *c;
        if (r == CRSF_GOT_CHANNELS)
            for (int k = 0; k < RC_MAX_CHANNELS; k++)
                if (d.last.us[k] < 881 || d.last.us[k] > 2159) abort();
        if (!(d.last.lq == RC_LQ_NONE || (d.last.lq >= 0 && d.last.lq <= 100))) abort();
        while (now + 1000u <= t) {
            now += 1000u;
            fc_cmd_t cmd;
            if (rc_rx_step(&rx, now, &v, &cmd)) {
                rc_cmd_check(&cmd);
                v.armed = cmd.arm; /* a vehicle that does what the radio says */
            }
            tlm_event_t ev;
            while (rc_rx_pop_event(&rx, &ev))
                if (ev.kind != TLM_EV_RC || ev.to >= RC_FS_STAGE_COUNT || ev.reason >= RC_R_COUNT) abort();
        }
    }
    if (d.cnt.frames > size / 4) abort();
    return 0;
}
