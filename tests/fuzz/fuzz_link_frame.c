/* tests/fuzz/fuzz_link_frame.c - fuzz the link decoder and every message unpacker.
 *
 * The input is fed byte by byte to a link_decoder_t; every frame it accepts
 * is run through all unpackers, and whatever unpacks must pack back to the
 * same bytes. Invariants that abort when broken: no frame longer than the
 * maximum or of an unknown type is ever accepted; every judged frame (good
 * or bad) ends at a 0x00 in the input; the input used as a payload survives
 * encode -> decode unchanged. HITL_START/READY/SAMPLE, FC_CMD and LOOP_STATUS too. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "firmware/link_frame.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* The PIL flight unpackers: whatever unpacks packs back to the same bytes (FC_READY's
 * message is cut to a C string, so its last byte is not compared). */
static void check_repack_fc(const uint8_t *p, size_t len)
{
    uint8_t b[LINK_MAX_PAYLOAD];
    int n;
    uint32_t step, cyc;
    unsigned part;
    fc_input_t in;
    fc_output_t o;
    link_af_chunk_t ch;
    link_fc_start_t st;
    link_fc_ready_t rd;
    if (link_unpack_fc_input(&step, &in, p, len) == LINK_OK) {
        n = link_pack_fc_input(step, &in, b, sizeof b);
        if (n != (int)len || memcmp(b, p, len) != 0) abort();
    }
    memset(&o, 0, sizeof o);
    if (link_unpack_fc_output(&step, &cyc, &o, p, len) == LINK_OK) {
        if (o.n_rotors < 0 || o.n_rotors > AR_MAX_ROTORS) abort();
        n = link_pack_fc_output(step, cyc, &o, b, sizeof b);
        if (n != (int)len || memcmp(b, p, len) != 0) abort();
    }
    if (link_unpack_fc_tlm(&step, &part, &o.tlm, p, len) == LINK_OK) {
        if (part > 1 || o.tlm.n_events > TLM_EVENTS_PER_STEP || o.tlm.n_rotors > AR_MAX_ROTORS) abort();
        n = link_pack_fc_tlm(step, part, &o.tlm, b, sizeof b);
        if (n != (int)len || memcmp(b, p, len) != 0) abort();
    }
    if (link_unpack_af_chunk(&ch, p, len) == LINK_OK) {
        n = link_pack_af_chunk(&ch, b, sizeof b);
        if (n != (int)len || memcmp(b, p, len) != 0) abort();
    }
    if (link_unpack_fc_start(&st, p, len) == LINK_OK) {
        if (!(st.dt_s > 0.0f)) abort();
        n = link_pack_fc_start(&st, b, sizeof b);
        if (n != (int)len || memcmp(b, p, len) != 0) abort();
    }
    if (link_unpack_fc_ready(&rd, p, len) == LINK_OK) {
        n = link_pack_fc_ready(&rd, b, sizeof b);
        if (n != (int)len || memcmp(b, p, len - 1) != 0 || strlen(rd.msg) >= LINK_FC_MSG) abort();
    }
}

/* HITL and the loop status (their text fields are cut to C strings: last byte not compared). */
static void check_repack_hitl(const uint8_t *p, size_t len)
{
    uint8_t b[LINK_MAX_PAYLOAD];
    int n;
    uint32_t step;
    link_hitl_start_t st;
    link_hitl_ready_t rd;
    loop_sample_t s;
    fc_cmd_t c;
    link_loop_status_t ls;
    if (link_unpack_hitl_start(&st, p, len) == LINK_OK) {
        if (st.flags & ~LINK_HITL_F_ESC) abort();
        n = link_pack_hitl_start(&st, b, sizeof b);
        if (n != (int)len || memcmp(b, p, len) != 0) abort();
    }
    if (link_unpack_hitl_ready(&rd, p, len) == LINK_OK) {
        n = link_pack_hitl_ready(&rd, b, sizeof b);
        if (n != (int)len || memcmp(b, p, len - 1) != 0 || strlen(rd.msg) >= LINK_FC_MSG) abort();
    }
    if (link_unpack_hitl_sample(&step, &s, &c, p, len) == LINK_OK) {
        if (s.bench_start || s.bench_stop) abort();
        n = link_pack_hitl_sample(step, &s, &c, b, sizeof b);
        if (n != (int)len || memcmp(b, p, len) != 0) abort();
    }
    if (link_unpack_fc_cmd(&c, p, len) == LINK_OK) {
        n = link_pack_fc_cmd(&c, b, sizeof b);
        if (n != (int)len || memcmp(b, p, len) != 0) abort();
    }
    if (link_unpack_loop_status(&ls, p, len) == LINK_OK) {
        if (ls.mode > LINK_LOOP_BENCH || strlen(ls.airframe) >= LINK_MAX_NAME) abort();
        n = link_pack_loop_status(&ls, b, sizeof b);
        if (n != (int)len || memcmp(b, p, len - 1) != 0) abort();
    }
}

/* The store and status unpackers (anyrotor upload / status): what unpacks packs back to
 * the same bytes, but for the text fields' last bytes (cut to C strings). */
static void check_repack_store(const uint8_t *p, size_t len)
{
    uint8_t b[LINK_MAX_PAYLOAD];
    link_store_commit_t c;
    link_store_reply_t r;
    link_status_t s;
    if (link_unpack_store_commit(&c, p, len) == LINK_OK) {
        if (len != 6 || link_pack_store_commit(&c, b, sizeof b) != 6 || memcmp(b, p, 6) != 0) abort();
    }
    if (link_unpack_store_reply(&r, p, len) == LINK_OK) {
        if (r.what > LINK_STORE_COMMIT_DONE || r.name[LINK_AF_NAME - 1] || r.msg[LINK_STORE_MSG - 1]) abort();
        if (link_pack_store_reply(&r, b, sizeof b) != (int)len || memcmp(b, p, 13 + LINK_AF_NAME - 1) != 0) abort();
    }
    if (link_unpack_status(&s, p, len) == LINK_OK) {
        if (len != 124 || s.board[LINK_MAX_NAME - 1] || s.af_name[LINK_AF_NAME - 1]) abort();
        /* whole but the last bytes of board, mcu, fw_version (16, 32, 48) and af_name (88) */
        if (link_pack_status(&s, b, sizeof b) != 124 || memcmp(b, p, 16) || memcmp(b + 17, p + 17, 15) ||
            memcmp(b + 33, p + 33, 15) || memcmp(b + 49, p + 49, 39) || memcmp(b + 89, p + 89, 124 - 89))
            abort();
    }
    (void)link_unpack_status_req(p, len);
}

static void check_repack(const link_frame_t *f)
{
    check_repack_fc(f->payload, f->len);
    check_repack_hitl(f->payload, f->len);
    check_repack_store(f->payload, f->len);
    uint8_t b[LINK_MAX_PAYLOAD];
    int n = -1;
    link_sensors_t s;
    link_actuators_t a;
    link_hello_t h;
    link_bench_t q;
    link_command_t c;
    link_fault_t x;
    if (link_unpack_sensors(&s, f->payload, f->len) == LINK_OK) {
        n = link_pack_sensors(&s, b, sizeof b);
        if (n != f->len || memcmp(b, f->payload, f->len) != 0) abort();
    }
    if (link_unpack_actuators(&a, f->payload, f->len) == LINK_OK) {
        n = link_pack_actuators(&a, b, sizeof b);
        if (n != f->len || memcmp(b, f->payload, f->len) != 0) abort();
    }
    if (link_unpack_hello(&h, f->payload, f->len) == LINK_OK) {
        n = link_pack_hello(&h, b, sizeof b);
        if (n != f->len) abort();
    }
    if (link_unpack_bench(&q, f->payload, f->len) == LINK_OK) {
        n = link_pack_bench(&q, b, sizeof b);
        if (n != f->len || memcmp(b, f->payload, f->len) != 0) abort();
    }
    if (link_unpack_command(&c, f->payload, f->len) == LINK_OK) {
        n = link_pack_command(&c, b, sizeof b);
        if (n != f->len || memcmp(b, f->payload, f->len) != 0) abort();
    }
    if (link_unpack_fault(&x, f->payload, f->len) == LINK_OK) {
        n = link_pack_fault(&x, b, sizeof b);
        if (n != f->len || memcmp(b, f->payload, f->len) != 0) abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    link_decoder_t d;
    link_decoder_init(&d);
    uint32_t zeros = 0;
    for (size_t i = 0; i < size; i++) {
        link_frame_t f;
        if (data[i] == 0) zeros++;
        if (link_decoder_feed(&d, data[i], &f)) {
            if (f.len > LINK_MAX_PAYLOAD || f.type == LINK_MSG_NONE || f.type >= LINK_MSG_TYPE_COUNT)
                abort();
            check_repack(&f);
        }
    }
    const link_stats_t *s = &d.stats;
    if (s->bytes != size) abort();
    if (s->frames_ok + s->bad_crc + s->bad_length + s->bad_type > zeros) abort();

    /* the input itself as a payload of each flight message */
    check_repack_fc(data, size > LINK_MAX_PAYLOAD ? LINK_MAX_PAYLOAD : size);
    check_repack_store(data, size > LINK_MAX_PAYLOAD ? LINK_MAX_PAYLOAD : size);
    check_repack_hitl(data, size > LINK_MAX_PAYLOAD ? LINK_MAX_PAYLOAD : size);

    /* the input as a payload must survive the round trip */
    size_t len = size > LINK_MAX_PAYLOAD ? LINK_MAX_PAYLOAD : size;
    uint8_t type = (uint8_t)(1 + (size ? data[0] : 0) % (LINK_MSG_TYPE_COUNT - 1));
    uint8_t wire[LINK_MAX_WIRE];
    size_t n = link_frame_encode(wire, sizeof wire, type, (uint16_t)size, data, len);
    if (n == 0 || n > LINK_MAX_WIRE) abort();
    link_decoder_init(&d);
    int got = 0;
    for (size_t i = 0; i < n; i++) {
        link_frame_t f;
        if (link_decoder_feed(&d, wire[i], &f)) {
            got++;
            if (f.type != type || f.len != len || f.seq != (uint16_t)size ||
                (len && memcmp(f.payload, data, len) != 0))
                abort();
        }
    }
    if (got != 1) abort();
    return 0;
}
