/* tests/fuzz/fuzz_link_service.c - fuzz the board's store and status service
 * (firmware/link_service.c) with frame sequences, on the host HAL.
 *
 * The input is a byte stream for a link_decoder_t; every frame it accepts is
 * handed to link_service_handle as the board would. A store is seeded first
 * with a known-good airframe. Invariants that abort when broken: an answer
 * always packs and unpacks (a STORE_REPLY, a STATUS of 124 bytes); the store
 * changes only after a commit answered LINK_STORE_OK, and then holds a blob
 * whose text parses with the name the answer gave; a refused commit leaves the
 * store byte for byte as it was; an armed (busy) board never changes it. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "firmware/link_service.h"
#include "hal/host/hal_host.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static const char kGood[] =
    "name fuzzquad\nmass 1.0\ninertia 0.011 0.011 0.021 0 0 0\nc_lift 8.9e-6\nkappa 0.016\n"
    "k_t 0.0104\nr_motor 0.10\nj_rotor 3.0e-5\nvcc 12.4\n"
    "rotor 0.12 0.12 0 0 0 1 cw\nrotor 0.12 -0.12 0 0 0 1 ccw\n"
    "rotor -0.12 -0.12 0 0 0 1 cw\nrotor -0.12 0.12 0 0 0 1 ccw\n";

static link_service_t g_svc;
static uint8_t g_before[HAL_PARAM_MAX_BYTES], g_after[HAL_PARAM_MAX_BYTES];

static size_t store_now(uint8_t *b)
{
    size_t n = 0;
    return hal_param_load(b, HAL_PARAM_MAX_BYTES, &n) == HAL_OK ? n : 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    hal_host_reset();
    /* a stored airframe to protect: the blob link_service.h defines */
    static uint8_t blob[HAL_PARAM_MAX_BYTES];
    size_t tl = sizeof kGood - 1;
    memset(blob, 0, 44);
    memcpy(blob, "AFS1", 4);
    blob[4] = (uint8_t)tl;
    blob[5] = (uint8_t)(tl >> 8);
    uint16_t crc = link_crc16(0xFFFF, (const uint8_t *)kGood, tl);
    blob[8] = (uint8_t)crc;
    blob[9] = (uint8_t)(crc >> 8);
    memcpy(blob + 12, "fuzzquad", 8);
    memcpy(blob + 44, kGood, tl);
    if (hal_param_save(blob, 44 + tl) != HAL_OK) abort();
    link_service_init(&g_svc);
    if (!g_svc.stored || strcmp(g_svc.stored_name, "fuzzquad") != 0) abort();

    link_decoder_t d;
    link_decoder_init(&d);
    link_service_state_t st;
    memset(&st, 0, sizeof st);
    st.battery_v = st.current_a = __builtin_nanf("");
    for (size_t i = 0; i < size; i++) {
        link_frame_t f;
        if (!link_decoder_feed(&d, data[i], &f)) continue;
        st.busy = (f.seq & 0x100u) != 0;  /* some frames arrive while "armed" */
        size_t nb = store_now(g_before);
        uint8_t out[LINK_MAX_PAYLOAD], type = 0;
        int n = link_service_handle(&g_svc, &f, &st, &type, out, sizeof out);
        size_t na = store_now(g_after);
        int changed = na != nb || memcmp(g_before, g_after, na) != 0;
        if (n == LINK_SERVICE_NOT_MINE || n < 0) {
            if (changed) abort();
            continue;
        }
        if (type == LINK_MSG_STATUS) {
            link_status_t s;
            if (n != 124 || link_unpack_status(&s, out, (size_t)n) != LINK_OK) abort();
            if (changed) abort();
            continue;
        }
        link_store_reply_t r;
        if (type != LINK_MSG_STORE_REPLY || link_unpack_store_reply(&r, out, (size_t)n) != LINK_OK) abort();
        if (r.what == LINK_STORE_CHUNK_ACK || r.rc != LINK_STORE_OK) {
            if (changed) abort();
            continue;
        }
        /* a commit that stored: it must be what the answer says, and parse */
        if (st.busy || na < 44 || memcmp(g_after, "AFS1", 4) != 0) abort();
        uint32_t len = (uint32_t)g_after[4] | (uint32_t)g_after[5] << 8;
        if (len != r.size || na != 44 + len || strcmp((const char *)g_after + 12, r.name) != 0) abort();
        static airframe_t af, work;
        af_error_t err;
        if (airframe_parse_work((const char *)g_after + 44, len, &af, &work, &err) != 0) abort();
        if (strcmp(af.name, r.name) != 0) abort();
    }
    return 0;
}
