/* host_sim/stream_compare.c - a target's period against the host's (stream_compare.h). */
#include <string.h>
#include "firmware/link_frame.h"
#include "host_sim/stream_compare.h"

int stream_esc_equal(const fc_output_t *a, const fc_output_t *b)
{
    if (a->n_rotors != b->n_rotors) return 0;
    size_t n = (size_t)a->n_rotors;
    return memcmp(a->duty, b->duty, n * sizeof a->duty[0]) == 0 &&
           memcmp(a->dshot_value, b->dshot_value, n * sizeof a->dshot_value[0]) == 0 &&
           memcmp(a->pulse_us, b->pulse_us, n * sizeof a->pulse_us[0]) == 0;
}

int stream_tlm_equal(const fc_telemetry_t *a, const fc_telemetry_t *b)
{
    for (unsigned part = 0; part < 2; part++) {
        uint8_t x[LINK_MAX_PAYLOAD], y[LINK_MAX_PAYLOAD];
        int nx = link_pack_fc_tlm(0, part, a, x, sizeof x), ny = link_pack_fc_tlm(0, part, b, y, sizeof y);
        if (nx != ny || nx < 0 || memcmp(x, y, (size_t)nx) != 0) return 0;
    }
    return 1;
}
