/* tests/test_link_frame.c - the host <-> target link protocol (firmware/link_frame.c).
 *
 * Truths used: the CRC-16/CCITT-FALSE catalogue check value (0x29B1 for
 * "123456789") and a bit-by-bit CRC written here from the polynomial; the
 * COBS examples of Cheshire & Baker / the Wikipedia COBS article; frames laid
 * out by hand from the format in link_frame.h; IEEE-754 bit patterns of
 * simple floats (1.0f = 0x3F800000, -2.0f = 0xC0000000). */
#include <stdint.h>
#include <stdlib.h>

#include "firmware/link_frame.h"
#include "tests/harness.h"

/* The CRC by definition: shift each bit through poly 0x1021, MSB first. */
static uint16_t crc_bitwise(const uint8_t *p, size_t n)
{
    uint16_t crc = 0xFFFF;
    for (size_t i = 0; i < n; i++) {
        crc ^= (uint16_t)(p[i] << 8);
        for (int b = 0; b < 8; b++)
            crc = (crc & 0x8000) ? (uint16_t)((crc << 1) ^ 0x1021) : (uint16_t)(crc << 1);
    }
    return crc;
}

static uint64_t rng = 0x1234567890ABCDEFull;
static uint32_t rnd(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return (uint32_t)(rng >> 11);
}

/* Feed a byte string; return frames completed, copy the last into *last. */
static int feed_all(link_decoder_t *d, const uint8_t *p, size_t n, link_frame_t *last,
                    uint8_t *last_payload)
{
    int got = 0;
    for (size_t i = 0; i < n; i++) {
        link_frame_t f;
        if (link_decoder_feed(d, p[i], &f)) {
            got++;
            if (last) *last = f;
            if (last_payload) memcpy(last_payload, f.payload, f.len);
        }
    }
    return got;
}

TEST(crc16_check_value)
{
    const uint8_t s[] = "123456789";
    CHECK(link_crc16(0xFFFF, s, 9) == 0x29B1, "got 0x%04X", link_crc16(0xFFFF, s, 9));
    CHECK(link_crc16(0xFFFF, s, 0) == 0xFFFF, "empty input leaves init");
    /* incremental == one shot */
    uint16_t c = link_crc16(0xFFFF, s, 4);
    c = link_crc16(c, s + 4, 5);
    CHECK(c == 0x29B1, "split update 0x%04X", c);
}

TEST(crc16_matches_bitwise_definition)
{
    uint8_t buf[300];
    for (int trial = 0; trial < 200; trial++) {
        size_t n = rnd() % sizeof buf;
        for (size_t i = 0; i < n; i++) buf[i] = (uint8_t)rnd();
        uint16_t a = link_crc16(0xFFFF, buf, n), b = crc_bitwise(buf, n);
        CHECK(a == b, "n=%zu table 0x%04X bitwise 0x%04X", n, a, b);
    }
}

static void check_cobs(const uint8_t *in, size_t n, const uint8_t *want, size_t want_n)
{
    uint8_t out[600];
    size_t k = link_cobs_encode(in, n, out, sizeof out);
    CHECK(k == want_n, "n=%zu: encoded length %zu want %zu", n, k, want_n);
    if (k == want_n) CHECK(memcmp(out, want, k) == 0, "n=%zu: bytes differ", n);
    for (size_t i = 0; i < k; i++) CHECK(out[i] != 0, "zero at %zu", i);
}

TEST(cobs_published_examples)
{
    { const uint8_t i[] = {0x00}, w[] = {0x01, 0x01}; check_cobs(i, 1, w, 2); }
    { const uint8_t i[] = {0x00, 0x00}, w[] = {0x01, 0x01, 0x01}; check_cobs(i, 2, w, 3); }
    { const uint8_t i[] = {0x00, 0x11, 0x00}, w[] = {0x01, 0x02, 0x11, 0x01}; check_cobs(i, 3, w, 4); }
    { const uint8_t i[] = {0x11, 0x22, 0x00, 0x33}, w[] = {0x03, 0x11, 0x22, 0x02, 0x33}; check_cobs(i, 4, w, 5); }
    { const uint8_t i[] = {0x11, 0x22, 0x33, 0x44}, w[] = {0x05, 0x11, 0x22, 0x33, 0x44}; check_cobs(i, 4, w, 5); }
    { const uint8_t i[] = {0x11, 0x00, 0x00, 0x00}, w[] = {0x02, 0x11, 0x01, 0x01, 0x01}; check_cobs(i, 4, w, 5); }
    uint8_t in[300], want[300];
    /* 01..FE (254 bytes) -> FF 01..FE */
    for (int i = 0; i < 254; i++) in[i] = (uint8_t)(i + 1);
    want[0] = 0xFF;
    for (int i = 0; i < 254; i++) want[1 + i] = (uint8_t)(i + 1);
    check_cobs(in, 254, want, 255);
    /* 00 01..FE (255 bytes) -> 01 FF 01..FE */
    in[0] = 0;
    for (int i = 0; i < 254; i++) in[1 + i] = (uint8_t)(i + 1);
    want[0] = 0x01; want[1] = 0xFF;
    for (int i = 0; i < 254; i++) want[2 + i] = (uint8_t)(i + 1);
    check_cobs(in, 255, want, 256);
    /* 01..FF (255 bytes) -> FF 01..FE 02 FF */
    for (int i = 0; i < 255; i++) in[i] = (uint8_t)(i + 1);
    want[0] = 0xFF;
    for (int i = 0; i < 254; i++) want[1 + i] = (uint8_t)(i + 1);
    want[255] = 0x02; want[256] = 0xFF;
    check_cobs(in, 255, want, 257);
    /* 02..FF 00 (255 bytes) -> FF 02..FF 01 01 */
    for (int i = 0; i < 254; i++) in[i] = (uint8_t)(i + 2);
    in[254] = 0;
    want[0] = 0xFF;
    for (int i = 0; i < 254; i++) want[1 + i] = (uint8_t)(i + 2);
    want[255] = 0x01; want[256] = 0x01;
    check_cobs(in, 255, want, 257);
    /* 03..FF 00 01 (255 bytes) -> FE 03..FF 02 01 */
    for (int i = 0; i < 253; i++) in[i] = (uint8_t)(i + 3);
    in[253] = 0; in[254] = 1;
    want[0] = 0xFE;
    for (int i = 0; i < 253; i++) want[1 + i] = (uint8_t)(i + 3);
    want[254] = 0x02; want[255] = 0x01;
    check_cobs(in, 255, want, 256);
    /* too small an output buffer is refused, not overrun */
    uint8_t small[4];
    CHECK(link_cobs_encode(in, 10, small, sizeof small) == 0, "cap 4 for 10 bytes");
}

TEST(frame_layout_by_hand)
{
    /* type 2, seq 0x0102, payload {00, AB}: raw = 02 02 02 01 00 AB crc_lo crc_hi */
    const uint8_t payload[] = {0x00, 0xAB};
    const uint8_t raw[] = {0x02, 0x02, 0x02, 0x01, 0x00, 0xAB};
    uint16_t crc = crc_bitwise(raw, sizeof raw);
    uint8_t lo = (uint8_t)crc, hi = (uint8_t)(crc >> 8);
    CHECK(lo != 0 && hi != 0, "vector assumes non-zero CRC bytes (0x%04X)", crc);
    /* COBS: block [02 02 02 01] ends at the zero, then [AB lo hi] */
    const uint8_t want[] = {0x00, 0x05, 0x02, 0x02, 0x02, 0x01, 0x04, 0xAB, lo, hi, 0x00};
    uint8_t out[LINK_MAX_WIRE];
    size_t n = link_frame_encode(out, sizeof out, LINK_MSG_SENSORS, 0x0102, payload, 2);
    CHECK(n == sizeof want, "wire length %zu", n);
    if (n == sizeof want) CHECK(memcmp(out, want, n) == 0, "wire bytes differ");

    link_decoder_t d;
    link_decoder_init(&d);
    link_frame_t f;
    uint8_t got[LINK_MAX_PAYLOAD];
    CHECK(feed_all(&d, want, sizeof want, &f, got) == 1, "one frame");
    CHECK(f.type == LINK_MSG_SENSORS && f.seq == 0x0102 && f.len == 2, "header %u %u %u", f.type, f.seq, f.len);
    CHECK(got[0] == 0x00 && got[1] == 0xAB, "payload");
    CHECK(d.stats.frames_ok == 1 && d.stats.bad_crc == 0 && d.stats.bad_length == 0, "stats");
}

TEST(encode_refuses_bad_arguments)
{
    uint8_t out[LINK_MAX_WIRE], p[LINK_MAX_PAYLOAD + 1];
    memset(p, 0x55, sizeof p);
    CHECK(link_frame_encode(out, sizeof out, LINK_MSG_LOG, 0, p, LINK_MAX_PAYLOAD + 1) == 0, "len > max");
    CHECK(link_frame_encode(out, sizeof out, LINK_MSG_NONE, 0, p, 4) == 0, "type 0");
    CHECK(link_frame_encode(out, sizeof out, LINK_MSG_TYPE_COUNT, 0, p, 4) == 0, "type past the last");
    CHECK(link_frame_encode(out, 8, LINK_MSG_LOG, 0, p, 20) == 0, "cap too small");
    CHECK(link_frame_encode(out, sizeof out, LINK_MSG_LOG, 0, NULL, 3) == 0, "NULL payload");
    CHECK(link_frame_encode(out, sizeof out, LINK_MSG_LOG, 7, NULL, 0) > 0, "empty payload is fine");
}

TEST(max_payloads_round_trip)
{
    uint8_t out[LINK_MAX_WIRE], p[LINK_MAX_PAYLOAD], got[LINK_MAX_PAYLOAD];
    const uint8_t fills[] = {0x00, 0xFF, 0x01};
    for (size_t k = 0; k < sizeof fills; k++) {
        memset(p, fills[k], sizeof p);
        size_t n = link_frame_encode(out, sizeof out, LINK_MSG_LOG, 9, p, sizeof p);
        CHECK(n > 0 && n <= LINK_MAX_WIRE, "fill %02X: wire %zu (max %d)", fills[k], n, LINK_MAX_WIRE);
        link_decoder_t d;
        link_decoder_init(&d);
        link_frame_t f;
        CHECK(feed_all(&d, out, n, &f, got) == 1, "fill %02X decoded", fills[k]);
        CHECK(f.len == LINK_MAX_PAYLOAD && memcmp(got, p, sizeof p) == 0, "fill %02X payload", fills[k]);
    }
}

TEST(stream_with_garbage_resyncs)
{
    uint8_t stream[4096];
    size_t n = 0;
    const char *msgs[] = {"alpha", "bravo", "charlie"};
    const uint8_t garbage[] = {0x13, 0x37, 0xA5, 0x5A, 0x99};  /* no zero: merges with nothing after 00 */
    memcpy(stream + n, garbage, sizeof garbage);
    n += sizeof garbage;
    for (int i = 0; i < 3; i++) {
        n += link_frame_encode(stream + n, sizeof stream - n, LINK_MSG_LOG, (uint16_t)i,
                               (const uint8_t *)msgs[i], strlen(msgs[i]));
        memcpy(stream + n, garbage, sizeof garbage);
        n += sizeof garbage;
    }
    link_decoder_t d;
    link_decoder_init(&d);
    int got = 0;
    for (size_t i = 0; i < n; i++) {
        link_frame_t f;
        if (link_decoder_feed(&d, stream[i], &f)) {
            CHECK(got < 3 && f.len == strlen(msgs[got]) && memcmp(f.payload, msgs[got], f.len) == 0,
                  "frame %d content", got);
            got++;
        }
    }
    CHECK(got == 3, "got %d frames", got);
    /* the 3 leading garbage runs are flushed as bad frames by the next frame's 00;
     * the last one is still pending (no delimiter yet) */
    uint32_t bad = d.stats.bad_crc + d.stats.bad_length + d.stats.bad_type;
    CHECK(bad == 3, "bad frames %u", bad);
    CHECK(d.stats.bytes == n, "bytes %u", d.stats.bytes);
}

TEST(every_single_bit_flip_is_rejected)
{
    uint8_t p[32], wire[LINK_MAX_WIRE], bad[LINK_MAX_WIRE], good[LINK_MAX_WIRE];
    for (int i = 0; i < 32; i++) p[i] = (uint8_t)(i * 37 + 1);
    size_t n = link_frame_encode(wire, sizeof wire, LINK_MSG_SENSORS, 77, p, sizeof p);
    size_t gn = link_frame_encode(good, sizeof good, LINK_MSG_LOG, 78, p, 4);
    int accepted = 0, lost_next = 0;
    for (size_t byte = 1; byte + 1 < n; byte++) {  /* not the delimiters */
        for (int bit = 0; bit < 8; bit++) {
            memcpy(bad, wire, n);
            bad[byte] ^= (uint8_t)(1u << bit);
            link_decoder_t d;
            link_decoder_init(&d);
            link_frame_t f;
            accepted += feed_all(&d, bad, n, &f, NULL);
            if (feed_all(&d, good, gn, &f, NULL) != 1) lost_next++;
        }
    }
    CHECK(accepted == 0, "%d corrupted frames accepted", accepted);
    CHECK(lost_next == 0, "%d times the next good frame was lost", lost_next);
}

/* Raw frame with a chosen header, CRC made right, COBS-framed. */
static size_t craft(uint8_t *out, size_t cap, uint8_t len_field, uint8_t type, uint16_t seq,
                    const uint8_t *payload, size_t n)
{
    uint8_t raw[LINK_MAX_RAW + 16];
    raw[0] = len_field;
    raw[1] = type;
    raw[2] = (uint8_t)seq;
    raw[3] = (uint8_t)(seq >> 8);
    memcpy(raw + 4, payload, n);
    uint16_t crc = crc_bitwise(raw, 4 + n);
    raw[4 + n] = (uint8_t)crc;
    raw[5 + n] = (uint8_t)(crc >> 8);
    out[0] = 0;
    size_t k = link_cobs_encode(raw, 6 + n, out + 1, cap - 2);
    out[1 + k] = 0;
    return k + 2;
}

TEST(length_and_type_errors_are_counted_apart)
{
    uint8_t w[600], p[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    link_decoder_t d;
    link_decoder_init(&d);
    size_t n = craft(w, sizeof w, 9, LINK_MSG_LOG, 0, p, 8);  /* says 9, carries 8 */
    CHECK(feed_all(&d, w, n, NULL, NULL) == 0, "header length lie accepted");
    CHECK(d.stats.bad_length == 1 && d.stats.bad_crc == 0, "len %u crc %u", d.stats.bad_length, d.stats.bad_crc);
    n = craft(w, sizeof w, 8, 200, 0, p, 8);
    CHECK(feed_all(&d, w, n, NULL, NULL) == 0, "unknown type accepted");
    CHECK(d.stats.bad_type == 1, "type %u", d.stats.bad_type);
    n = craft(w, sizeof w, 8, LINK_MSG_NONE, 0, p, 8);
    CHECK(feed_all(&d, w, n, NULL, NULL) == 0 && d.stats.bad_type == 2, "type 0 accepted");
    /* a short frame: fewer bytes than header + CRC */
    const uint8_t tiny[] = {0x00, 0x03, 0x11, 0x22, 0x00};
    CHECK(feed_all(&d, tiny, sizeof tiny, NULL, NULL) == 0 && d.stats.bad_length == 2, "tiny");
    /* a run far longer than any frame, then a good frame */
    uint8_t longrun[1000];
    memset(longrun, 0x42, sizeof longrun);
    CHECK(feed_all(&d, longrun, sizeof longrun, NULL, NULL) == 0, "long run");
    n = link_frame_encode(w, sizeof w, LINK_MSG_LOG, 1, p, 8);
    CHECK(feed_all(&d, w, n, NULL, NULL) == 1, "good frame after overflow");
    CHECK(d.stats.bad_length == 3, "overflow counted once: %u", d.stats.bad_length);
    /* a COBS block cut short by a delimiter */
    const uint8_t cut[] = {0x00, 0x09, 0x11, 0x22, 0x00};
    CHECK(feed_all(&d, cut, sizeof cut, NULL, NULL) == 0 && d.stats.bad_length == 4, "cut block");
    CHECK(d.stats.frames_ok == 1, "ok %u", d.stats.frames_ok);
}

static void feed_seqs(link_decoder_t *d, const uint16_t *seqs, size_t n)
{
    uint8_t w[64];
    link_decoder_init(d);
    for (size_t i = 0; i < n; i++) {
        size_t k = link_frame_encode(w, sizeof w, LINK_MSG_LOG, seqs[i], (const uint8_t *)"x", 1);
        CHECK(feed_all(d, w, k, NULL, NULL) == 1, "frame %zu", i);
    }
}

TEST(sequence_gaps_and_repeats)
{
    /* 12 -> 15: 2 missing; 16 again and then 14 are repeats; 17 is the expected one */
    const uint16_t a[] = {10, 11, 12, 15, 16, 16, 14, 17, 18};
    link_decoder_t d;
    feed_seqs(&d, a, sizeof a / sizeof a[0]);
    CHECK(d.stats.seq_gaps == 2, "gaps %u", d.stats.seq_gaps);
    CHECK(d.stats.seq_repeats == 2, "repeats %u", d.stats.seq_repeats);
    CHECK(d.stats.frames_ok == 9, "ok %u", d.stats.frames_ok);
    /* across the 16-bit wrap: only 0x0001 is missing */
    const uint16_t b[] = {0xFFFE, 0xFFFF, 0x0000, 0x0002, 0x0003};
    feed_seqs(&d, b, sizeof b / sizeof b[0]);
    CHECK(d.stats.seq_gaps == 1 && d.stats.seq_repeats == 0, "wrap: gaps %u repeats %u",
          d.stats.seq_gaps, d.stats.seq_repeats);
}

TEST(random_frames_in_random_garbage)
{
    link_decoder_t d;
    link_decoder_init(&d);
    uint8_t p[LINK_MAX_PAYLOAD], w[LINK_MAX_WIRE], junk[64];
    int sent = 0, got = 0, wrong = 0;
    for (int i = 0; i < 2000; i++) {
        size_t j = rnd() % sizeof junk;
        for (size_t k = 0; k < j; k++) junk[k] = (uint8_t)(rnd() | 1);  /* junk without zeros */
        feed_all(&d, junk, j, NULL, NULL);
        size_t len = rnd() % (LINK_MAX_PAYLOAD + 1);
        for (size_t k = 0; k < len; k++) p[k] = (uint8_t)((rnd() & 3) ? rnd() : 0);
        size_t n = link_frame_encode(w, sizeof w, (uint8_t)(1 + rnd() % (LINK_MSG_TYPE_COUNT - 1)),
                                     (uint16_t)i, p, len);
        sent++;
        for (size_t k = 0; k < n; k++) {
            link_frame_t f;
            if (link_decoder_feed(&d, w[k], &f)) {
                got++;
                if (f.len != len || memcmp(f.payload, p, len) != 0 || f.seq != (uint16_t)i) wrong++;
            }
        }
    }
    CHECK(got == sent && wrong == 0, "sent %d got %d wrong %d", sent, got, wrong);
    CHECK(d.stats.seq_gaps == 0 && d.stats.seq_repeats == 0, "gaps %u", d.stats.seq_gaps);
}

static void fill_sensors(link_sensors_t *s)
{
    memset(s, 0, sizeof *s);
    s->sim_time_us = 0x0102030405060708ull;
    s->gyro_rad_s[0] = 1.0f;
    s->gyro_rad_s[1] = -2.0f;
    s->gyro_rad_s[2] = 0.125f;
    s->accel_m_s2[2] = 9.80665f;
    s->battery_v = 12.4f;
    s->flags = LINK_SENS_POSVEL;
    s->n_rotors = 4;
    s->n_cmd = 2;
    for (int i = 0; i < 3; i++) {
        s->pos_m[i] = (float)i - 1.5f;
        s->vel_m_s[i] = 0.5f * (float)i;
    }
    for (int i = 0; i < 4; i++) s->rotor_rad_s[i] = 400.0f + (float)i;
    s->cmd[0] = 0.25f;
    s->cmd[1] = -1.0f;
}

TEST(sensors_layout_and_round_trip)
{
    link_sensors_t s, u;
    fill_sensors(&s);
    uint8_t b[LINK_MAX_PAYLOAD];
    int n = link_pack_sensors(&s, b, sizeof b);
    /* 40 fixed + 24 pos/vel + 4*4 rotors + 2*4 cmd */
    CHECK(n == 88, "length %d", n);
    const uint8_t t_le[8] = {8, 7, 6, 5, 4, 3, 2, 1};
    CHECK(memcmp(b, t_le, 8) == 0, "u64 little-endian");
    const uint8_t one[4] = {0x00, 0x00, 0x80, 0x3F}, mtwo[4] = {0x00, 0x00, 0x00, 0xC0};
    CHECK(memcmp(b + 8, one, 4) == 0, "gyro x = 1.0f bits");
    CHECK(memcmp(b + 12, mtwo, 4) == 0, "gyro y = -2.0f bits");
    CHECK(b[36] == LINK_SENS_POSVEL && b[37] == 4 && b[38] == 2 && b[39] == 0, "counts at 36..39");
    const uint8_t quarter[4] = {0x00, 0x00, 0x80, 0x3E};  /* 0.25f = 0x3E800000 */
    CHECK(memcmp(b + 80, quarter, 4) == 0, "cmd[0] after the rotors");
    CHECK(link_unpack_sensors(&u, b, (size_t)n) == LINK_OK, "unpack");
    CHECK(u.sim_time_us == s.sim_time_us && u.n_rotors == 4 && u.n_cmd == 2, "header fields");
    CHECK(memcmp(u.gyro_rad_s, s.gyro_rad_s, sizeof s.gyro_rad_s) == 0, "gyro bits");
    CHECK(memcmp(u.rotor_rad_s, s.rotor_rad_s, 4 * sizeof(float)) == 0, "rotors");
    CHECK(memcmp(u.vel_m_s, s.vel_m_s, sizeof s.vel_m_s) == 0, "vel");
    CHECK(u.cmd[1] == -1.0f && u.battery_v == 12.4f, "cmd, battery");
    /* the attitude block, when flagged, sits between vel and rotors */
    s.flags = LINK_SENS_ATTITUDE;
    s.att_q[0] = 1.0f;
    n = link_pack_sensors(&s, b, sizeof b);
    CHECK(n == 40 + 16 + 16 + 8, "attitude-only length %d", n);
    CHECK(memcmp(b + 40, one, 4) == 0, "q_w at 40");
}

TEST(sensors_unpack_refuses_bad_input)
{
    link_sensors_t s, u;
    fill_sensors(&s);
    uint8_t b[LINK_MAX_PAYLOAD];
    int n = link_pack_sensors(&s, b, sizeof b);
    memset(&u, 0x5A, sizeof u);
    link_sensors_t before = u;
    CHECK(link_unpack_sensors(&u, b, (size_t)n - 1) == LINK_ERR_LENGTH, "short");
    CHECK(link_unpack_sensors(&u, b, (size_t)n + 1) == LINK_ERR_LENGTH, "long");
    CHECK(link_unpack_sensors(&u, b, 10) == LINK_ERR_LENGTH, "truncated header");
    uint8_t c[LINK_MAX_PAYLOAD];
    memcpy(c, b, (size_t)n);
    c[37] = LINK_MAX_ROTORS + 1;
    CHECK(link_unpack_sensors(&u, c, (size_t)n) == LINK_ERR_VALUE, "too many rotors");
    memcpy(c, b, (size_t)n);
    c[36] |= 0x80;
    CHECK(link_unpack_sensors(&u, c, (size_t)n) == LINK_ERR_VALUE, "unknown flag");
    memcpy(c, b, (size_t)n);
    c[8] = 0x00; c[9] = 0x00; c[10] = 0xC0; c[11] = 0x7F;  /* quiet NaN */
    CHECK(link_unpack_sensors(&u, c, (size_t)n) == LINK_ERR_VALUE, "NaN gyro");
    memcpy(c, b, (size_t)n);
    c[32] = 0x00; c[33] = 0x00; c[34] = 0x80; c[35] = 0x7F;  /* +Inf battery */
    CHECK(link_unpack_sensors(&u, c, (size_t)n) == LINK_ERR_VALUE, "Inf battery");
    CHECK(memcmp(&u, &before, sizeof u) == 0, "refused input leaves the output untouched");
    s.n_rotors = 13;
    CHECK(link_pack_sensors(&s, b, sizeof b) == LINK_ERR_VALUE, "pack refuses 13 rotors");
    s.n_rotors = 4;
    CHECK(link_pack_sensors(&s, b, 20) == LINK_ERR_SPACE, "pack into a small buffer");
}

TEST(actuators_layout_and_round_trip)
{
    link_actuators_t a, u;
    memset(&a, 0, sizeof a);
    a.sim_time_us = 5000;
    a.ack_seq = 0xBEEF;
    a.n = 4;
    a.status = LINK_ACT_ARMED;
    for (int i = 0; i < 4; i++) {
        a.duty[i] = 0.25f * (float)i;
        a.esc_value[i] = (uint16_t)(1000 + 250 * i);
    }
    a.loop_cycles = 1234;
    a.rx.frames_ok = 99;
    a.rx.bad_crc = 3;
    a.n_tlm = 2;
    a.tlm[1] = -2.0f;
    uint8_t b[LINK_MAX_PAYLOAD];
    int n = link_pack_actuators(&a, b, sizeof b);
    /* 12 header + 4*4 duty + 4*2 esc + 4 cycles + 28 stats + 1 + 2*4 tlm */
    CHECK(n == 77, "length %d", n);
    CHECK(b[8] == 0xEF && b[9] == 0xBE && b[10] == 4 && b[11] == LINK_ACT_ARMED, "header bytes");
    CHECK(b[28] == 0xE8 && b[29] == 0x03, "esc_value[0] = 1000 LE at 28");
    CHECK(b[68] == 2, "n_tlm at 68");
    CHECK(b[73] == 0x00 && b[74] == 0x00 && b[75] == 0x00 && b[76] == 0xC0, "tlm[1] = -2.0f at 73");
    CHECK(link_unpack_actuators(&u, b, (size_t)n) == LINK_OK, "unpack");
    CHECK(u.ack_seq == 0xBEEF && u.n == 4 && u.esc_value[3] == 1750 && u.duty[2] == 0.5f, "fields");
    CHECK(u.rx.frames_ok == 99 && u.rx.bad_crc == 3 && u.loop_cycles == 1234 && u.tlm[1] == -2.0f, "tlm");
    CHECK(link_unpack_actuators(&u, b, (size_t)n - 1) == LINK_ERR_LENGTH, "short");
    b[10] = 13;
    CHECK(link_unpack_actuators(&u, b, (size_t)n) == LINK_ERR_VALUE, "n 13");
}

TEST(small_messages_round_trip)
{
    uint8_t b[LINK_MAX_PAYLOAD];
    link_hello_t h, hu;
    memset(&h, 0, sizeof h);
    strcpy(h.board, "netduinoplus2");
    strcpy(h.mcu, "STM32F405");
    h.cpu_hz = 168000000u;
    h.protocol_version = LINK_PROTOCOL_VERSION;
    h.n_esc = 4;
    h.board_flags = 3;
    h.last_fault_pc = 0x08001234u;
    int n = link_pack_hello(&h, b, sizeof b);
    CHECK(n == 44, "hello length %d", n);
    CHECK(link_unpack_hello(&hu, b, (size_t)n) == LINK_OK && strcmp(hu.board, "netduinoplus2") == 0 &&
          hu.cpu_hz == 168000000u && hu.last_fault_pc == 0x08001234u, "hello");
    memset(b, 'A', 32);  /* names without NUL still come back as C strings */
    CHECK(link_unpack_hello(&hu, b, (size_t)n) == LINK_OK && strlen(hu.board) == LINK_MAX_NAME - 1, "NUL");

    link_bench_t q = {3, 100000, 33600, 168000000u}, qu;
    n = link_pack_bench(&q, b, sizeof b);
    CHECK(n == 13 && link_unpack_bench(&qu, b, 13) == LINK_OK && qu.arg == 100000 && qu.cycles == 33600, "bench");
    link_command_t c = {7, 0xDEADBEEF}, cu;
    n = link_pack_command(&c, b, sizeof b);
    CHECK(n == 5 && b[0] == 7 && b[1] == 0xEF && b[4] == 0xDE, "command bytes");
    CHECK(link_unpack_command(&cu, b, 5) == LINK_OK && cu.arg == 0xDEADBEEF, "command");
    CHECK(link_unpack_command(&cu, b, 4) == LINK_ERR_LENGTH, "command short");
    link_fault_t f, fu;
    memset(&f, 0, sizeof f);
    f.pc = 0x0800ABCD;
    f.cfsr = 0x00000100;
    f.n = 3;
    f.esc_ccr[2] = 999;
    n = link_pack_fault(&f, b, sizeof b);
    CHECK(n == 17 + 12, "fault length %d", n);
    CHECK(link_unpack_fault(&fu, b, (size_t)n) == LINK_OK && fu.pc == 0x0800ABCD && fu.esc_ccr[2] == 999, "fault");
    b[16] = 200;
    CHECK(link_unpack_fault(&fu, b, (size_t)n) == LINK_ERR_VALUE, "fault n 200");
    CHECK(link_unpack_bench(NULL, b, 13) == LINK_ERR_ARG, "NULL out");
}

/* little-endian u32 at b + at */
static uint32_t le32(const uint8_t *b, size_t at)
{
    return (uint32_t)b[at] | ((uint32_t)b[at + 1] << 8) | ((uint32_t)b[at + 2] << 16) | ((uint32_t)b[at + 3] << 24);
}

/* The messages packed from field tables: every field at the byte offset the
 * layout comments in link_frame.c give, counted by hand, each with its own value. */
TEST(table_messages_at_hand_counted_offsets)
{
    uint8_t b[LINK_MAX_PAYLOAD];
    link_hello_t h;
    memset(&h, 0, sizeof h);
    strcpy(h.board, "omnibusf4");
    strcpy(h.mcu, "STM32F405");
    h.cpu_hz = 0x0A041A00u;
    h.protocol_version = 3;
    h.n_esc = 6;
    h.board_flags = 0x0102;
    h.last_fault_pc = 0x08004321u;
    CHECK(link_pack_hello(&h, b, sizeof b) == 44);
    CHECK(memcmp(b, "omnibusf4\0", 10) == 0 && memcmp(b + 16, "STM32F405\0", 10) == 0, "names at 0, 16");
    CHECK(le32(b, 32) == 0x0A041A00u && b[36] == 3 && b[37] == 6 && b[38] == 0x02 && b[39] == 0x01 &&
          le32(b, 40) == 0x08004321u, "cpu_hz 32, version 36, n_esc 37, flags 38, fault pc 40");

    link_bench_t q = {5, 0x11223344u, 0x55667788u, 0x99AABBCCu};
    CHECK(link_pack_bench(&q, b, sizeof b) == 13 && b[0] == 5 && le32(b, 1) == 0x11223344u &&
          le32(b, 5) == 0x55667788u && le32(b, 9) == 0x99AABBCCu, "bench: id 0, arg 1, cycles 5, cpu_hz 9");

    link_fault_t f;
    memset(&f, 0, sizeof f);
    f.pc = 0x08000101u;
    f.lr = 0x08000202u;
    f.cfsr = 0x00000303u;
    f.hfsr = 0x40000000u;
    f.n = 2;
    f.esc_ccr[0] = 1500;
    f.esc_ccr[1] = 1600;
    CHECK(link_pack_fault(&f, b, sizeof b) == 25 && le32(b, 0) == f.pc && le32(b, 4) == f.lr && le32(b, 8) == f.cfsr &&
          le32(b, 12) == f.hfsr && b[16] == 2 && le32(b, 17) == 1500 && le32(b, 21) == 1600, "fault");

    link_fc_start_t st = {0x00000ABCu, 0xC0DE, 0.001f};  /* 0.001f = 0x3A83126F */
    CHECK(link_pack_fc_start(&st, b, sizeof b) == 10 && le32(b, 0) == 0xABC && b[4] == 0xDE && b[5] == 0xC0 &&
          le32(b, 6) == 0x3A83126Fu, "fc_start: text_len 0, crc 4, dt 6");

    link_fc_ready_t r;
    memset(&r, 0, sizeof r);
    r.rc = -100;  /* 0xFFFFFF9C */
    r.line = 17;
    r.fc_ok = 1;
    r.n_rotors = 8;
    r.esc_proto = 6;
    r.esc_rc = -2;
    r.fc_bytes = 7888;
    strcpy(r.msg, "ok");
    CHECK(link_pack_fc_ready(&r, b, sizeof b) == 16 + LINK_FC_MSG && le32(b, 0) == 0xFFFFFF9Cu && le32(b, 4) == 17 &&
          b[8] == 1 && b[9] == 8 && b[10] == 6 && b[11] == 0xFE && le32(b, 12) == 7888 && b[16] == 'o' && b[17] == 'k' &&
          b[18] == 0, "fc_ready: rc 0, line 4, fc_ok 8, n_rotors 9, proto 10, esc_rc 11, fc_bytes 12, msg 16");

    /* FC_TLM part 0: u32 step, u8 part, then t_ms at 5 ... vbat at 193 */
    fc_telemetry_t t;
    memset(&t, 0, sizeof t);
    t.t_ms = 0x01020304u;
    t.state = 11;
    t.reason = 12;
    t.mode = 13;
    t.ctl_mode = 14;
    t.sensor_faults = 0x0F0F0F0Fu;
    t.failed_rotors = 0x00000081u;
    t.unmet_axes = 21;
    t.saturated = 22;
    t.pos_ok = 23;
    t.airborne = 24;
    t.q_est[0] = 1.0f;            /* 0x3F800000 */
    t.p_est_m[0] = 2.0f;          /* 0x40000000 */
    t.v_est_m_s[2] = -2.0f;       /* 0xC0000000 */
    t.gyro_bias_rad_s[0] = 0.5f;  /* 0x3F000000 */
    t.ref_p_m[0] = 4.0f;          /* 0x40800000 */
    t.ref_v_m_s[0] = 8.0f;        /* 0x41000000 */
    t.q_d[3] = -1.0f;             /* 0xBF800000 */
    t.att_err_rad = 0.25f;        /* 0x3E800000 */
    t.wrench_wanted[5] = 16.0f;   /* 0x41800000 */
    t.wrench_achieved[0] = 3.0f;  /* 0x40400000 */
    t.dist_force_b_n[0] = 1.5f;   /* 0x3FC00000 */
    t.dist_torque_b_nm[2] = 6.0f; /* 0x40C00000 */
    t.vbat_v = 12.0f;             /* 0x41400000 */
    CHECK(link_pack_fc_tlm(0xCAFEu, 0, &t, b, sizeof b) == 197);
    CHECK(le32(b, 0) == 0xCAFEu && b[4] == 0 && le32(b, 5) == 0x01020304u && b[9] == 11 && b[10] == 12 &&
          b[11] == 13 && b[12] == 14 && le32(b, 13) == 0x0F0F0F0Fu && le32(b, 17) == 0x81 && b[21] == 21 &&
          b[22] == 22 && b[23] == 23 && b[24] == 24, "tlm part 0 head");
    CHECK(le32(b, 25) == 0x3F800000u && le32(b, 41) == 0x40000000u && le32(b, 61) == 0xC0000000u &&
          le32(b, 65) == 0x3F000000u && le32(b, 77) == 0x40800000u && le32(b, 89) == 0x41000000u &&
          le32(b, 113) == 0xBF800000u && le32(b, 117) == 0x3E800000u && le32(b, 141) == 0x41800000u &&
          le32(b, 145) == 0x40400000u && le32(b, 169) == 0x3FC00000u && le32(b, 189) == 0x40C00000u &&
          le32(b, 193) == 0x41400000u, "tlm part 0 floats: q 25, p 41, v 53, bias 65, ref_p 77, ref_v 89, q_d 101, "
          "att_err 117, wanted 121, achieved 145, dist_f 169, dist_t 181, vbat 193");
    /* part 1: u32 step, u8 1, u8 n, phi[n], residual[n], u8 n_events, events of 12 bytes */
    t.n_rotors = 1;
    t.phi_est_rad_s[0] = 2.0f;
    t.residual_rad_s[0] = 4.0f;
    t.n_events = 1;
    t.events[0].t_ms = 0x00ABCDEFu;
    t.events[0].kind = 1;
    t.events[0].from = 2;
    t.events[0].to = 3;
    t.events[0].reason = 4;
    t.events[0].arg = 0xFEEDF00Du;
    CHECK(link_pack_fc_tlm(7, 1, &t, b, sizeof b) == 27 && b[4] == 1 && b[5] == 1 && le32(b, 6) == 0x40000000u &&
          le32(b, 10) == 0x40800000u && b[14] == 1 && le32(b, 15) == 0x00ABCDEFu && b[19] == 1 && b[20] == 2 &&
          b[21] == 3 && b[22] == 4 && le32(b, 23) == 0xFEEDF00Du, "tlm part 1: the event at 15");

    /* ACTUATORS: after the ESC values, loop_cycles and the 7 decoder counters in link_stats_t's order */
    link_actuators_t a;
    memset(&a, 0, sizeof a);
    a.sim_time_us = 0x0102030405060708ull;
    a.ack_seq = 0xBEEF;
    a.n = 1;
    a.status = 2;
    a.esc_value[0] = 1234;
    a.loop_cycles = 99;
    a.rx.bytes = 1;
    a.rx.frames_ok = 2;
    a.rx.bad_crc = 3;
    a.rx.bad_length = 4;
    a.rx.bad_type = 5;
    a.rx.seq_gaps = 6;
    a.rx.seq_repeats = 7;
    CHECK(link_pack_actuators(&a, b, sizeof b) == 12 + 4 + 2 + 4 + 28 + 1);
    CHECK(le32(b, 0) == 0x05060708u && le32(b, 4) == 0x01020304u && b[8] == 0xEF && b[9] == 0xBE && b[10] == 1 &&
          b[11] == 2 && b[16] == 0xD2 && b[17] == 0x04 && le32(b, 18) == 99, "actuators head, esc_value 16, cycles 18");
    for (uint32_t k = 0; k < 7; k++) CHECK(le32(b, 22 + 4 * k) == k + 1, "counter %u at %u", (unsigned)k, (unsigned)(22 + 4 * k));
}


/* PIL flight messages: byte offsets counted by hand from the layouts in link_frame.c. */
TEST(fc_input_layout_and_bits)
{
    fc_input_t in, out;
    memset(&in, 0, sizeof in);
    in.gyro_rad_s[0] = 1.5f;             /* 0x3FC00000 */
    in.ext_pos_new = 1;
    in.rotor_speed_valid = 0x00000A5Bu;
    in.rotor_speed_rad_s[11] = -2.0f;    /* 0xC0000000 */
    uint32_t nan_bits = 0x7FC00123u;     /* a NaN with a payload: must arrive as these bits */
    memcpy(&in.vbat_v, &nan_bits, 4);
    in.cmd.mode = 2;
    in.cmd.arm = 1;
    in.cmd.use_q = 1;
    in.cmd.throttle = 0.25f;             /* 0x3E800000 */
    uint8_t b[LINK_MAX_PAYLOAD];
    int n = link_pack_fc_input(0x01020304u, &in, b, sizeof b);
    /* 4 step, 24 gyro+accel, 1+12 pos, 1+12 vel, 1+4 yaw, 4 valid, 48 rotors, 4 vbat = 115;
     * cmd: 4 u8, 36 p v a, 4 yaw, 1 use_q, 16 q, 12 rate, 4 throttle = 77 */
    CHECK(n == 192, "length %d", n);
    CHECK(b[0] == 0x04 && b[3] == 0x01, "step LE");
    CHECK(b[4] == 0x00 && b[6] == 0xC0 && b[7] == 0x3F, "gyro x = 1.5f at 4");
    CHECK(b[28] == 1, "ext_pos_new at 28");
    CHECK(b[59] == 0x5B && b[60] == 0x0A, "rotor_speed_valid at 59");
    CHECK(b[110] == 0xC0, "rotor 12 = -2.0f ends at 110");
    CHECK(b[111] == 0x23 && b[112] == 0x01 && b[113] == 0xC0 && b[114] == 0x7F, "vbat NaN bits at 111");
    CHECK(b[115] == 2 && b[116] == 1, "cmd mode, arm at 115");
    CHECK(b[159] == 1, "use_q at 159");
    CHECK(b[191] == 0x3E && b[190] == 0x80, "throttle last");
    uint32_t step = 0;
    CHECK(link_unpack_fc_input(&step, &out, b, (size_t)n) == LINK_OK && step == 0x01020304u, "unpack");
    uint32_t got;
    memcpy(&got, &out.vbat_v, 4);
    CHECK(got == nan_bits && memcmp(&in, &out, sizeof in) == 0, "every byte back, the NaN too");
    CHECK(link_unpack_fc_input(&step, &out, b, (size_t)n - 1) == LINK_ERR_LENGTH, "short");
    CHECK(link_unpack_fc_input(&step, &out, b, (size_t)n + 1) == LINK_ERR_LENGTH, "long");
    CHECK(link_pack_fc_input(0, &in, b, 191) == LINK_ERR_SPACE, "no room");
}

TEST(fc_output_and_tlm_round_trip)
{
    fc_output_t o, u;
    memset(&o, 0, sizeof o);
    o.n_rotors = 12;
    for (int i = 0; i < 12; i++) {
        o.duty[i] = 0.1f * (float)i;
        o.dshot_value[i] = (uint16_t)(48 + i);
        o.pulse_us[i] = 1000.0f + (float)i;
    }
    uint8_t b[LINK_MAX_PAYLOAD];
    int n = link_pack_fc_output(7, 12345, &o, b, sizeof b);
    CHECK(n == 4 + 4 + 1 + 48 + 24 + 48, "12 rotors: %d", n);
    CHECK(b[8] == 12 && b[57] == 48 && b[58] == 0, "n at 8, dshot[0] = 48 at 57");
    memset(&u, 0, sizeof u);
    u.tlm.vbat_v = 11.5f;
    uint32_t step, cyc;
    CHECK(link_unpack_fc_output(&step, &cyc, &u, b, (size_t)n) == LINK_OK && step == 7 && cyc == 12345, "unpack");
    CHECK(u.n_rotors == 12 && memcmp(u.duty, o.duty, sizeof o.duty) == 0 && u.dshot_value[11] == 59 &&
              u.pulse_us[11] == 1011.0f && u.tlm.vbat_v == 11.5f,
          "ESC part back, telemetry untouched");
    b[8] = 13;
    CHECK(link_unpack_fc_output(&step, &cyc, &u, b, (size_t)n) == LINK_ERR_VALUE, "13 rotors refused");
    o.n_rotors = 13;
    CHECK(link_pack_fc_output(0, 0, &o, b, sizeof b) == LINK_ERR_VALUE, "13 rotors not packed");

    fc_telemetry_t t, tu;
    memset(&t, 0, sizeof t);
    t.t_ms = 4000;
    t.state = 2;
    t.q_est[0] = 1.0f;
    t.vbat_v = 12.25f;
    t.n_rotors = 8;
    t.phi_est_rad_s[7] = 700.0f;
    t.n_events = 2;
    t.events[1].kind = 3;
    t.events[1].arg = 0xCAFE;
    n = link_pack_fc_tlm(9, 0, &t, b, sizeof b);
    CHECK(n == 5 + 20 + 4 * 43, "part 0: %d", n);
    memset(&tu, 0, sizeof tu);
    unsigned part = 9;
    CHECK(link_unpack_fc_tlm(&step, &part, &tu, b, (size_t)n) == LINK_OK && part == 0 && step == 9 && tu.t_ms == 4000 &&
              tu.state == 2 && tu.vbat_v == 12.25f && tu.n_rotors == 0,
          "part 0 back, part 1's fields untouched");
    n = link_pack_fc_tlm(9, 1, &t, b, sizeof b);
    CHECK(n == 5 + 1 + 32 + 32 + 1 + 2 * 12, "part 1 (8 rotors, 2 events): %d", n);
    CHECK(link_unpack_fc_tlm(&step, &part, &tu, b, (size_t)n) == LINK_OK && part == 1 && tu.n_rotors == 8 &&
              tu.phi_est_rad_s[7] == 700.0f && tu.n_events == 2 && tu.events[1].arg == 0xCAFE && tu.t_ms == 4000,
          "part 1 back");
    b[5 + 1 + 64] = 5;  /* n_events */
    CHECK(link_unpack_fc_tlm(&step, &part, &tu, b, (size_t)n) != LINK_OK, "5 events refused");
    b[4] = 2;
    CHECK(link_unpack_fc_tlm(&step, &part, &tu, b, (size_t)n) == LINK_ERR_VALUE, "part 2 refused");
    CHECK(link_pack_fc_tlm(0, 2, &t, b, sizeof b) == LINK_ERR_ARG, "no part 2");
    t.n_events = 5;
    CHECK(link_pack_fc_tlm(0, 1, &t, b, sizeof b) == LINK_ERR_VALUE, "5 events not packed");
}

TEST(airframe_upload_messages)
{
    uint8_t b[LINK_MAX_PAYLOAD];
    link_af_chunk_t c, cu;
    memset(&c, 0, sizeof c);
    c.offset = 400;
    c.n = LINK_AF_CHUNK;
    memset(c.bytes, 'x', sizeof c.bytes);
    int n = link_pack_af_chunk(&c, b, sizeof b);
    CHECK(n == 3 + 200 && b[0] == 0x90 && b[1] == 0x01 && b[2] == 200, "chunk layout %d", n);
    CHECK(link_unpack_af_chunk(&cu, b, (size_t)n) == LINK_OK && cu.offset == 400 && cu.n == 200 && cu.bytes[199] == 'x',
          "chunk back");
    b[2] = 201;
    CHECK(link_unpack_af_chunk(&cu, b, (size_t)n) == LINK_ERR_VALUE, "n 201 refused");
    link_fc_start_t st = {1656, 0xBEEF, 0.001f}, su;
    n = link_pack_fc_start(&st, b, sizeof b);
    CHECK(n == 10 && link_unpack_fc_start(&su, b, 10) == LINK_OK && su.text_len == 1656 && su.text_crc == 0xBEEF &&
              su.dt_s == 0.001f,
          "start");
    st.dt_s = 0.0f;
    n = link_pack_fc_start(&st, b, sizeof b);
    CHECK(link_unpack_fc_start(&su, b, (size_t)n) == LINK_ERR_VALUE, "dt 0 refused");
    link_fc_ready_t r, ru;
    memset(&r, 0, sizeof r);
    r.rc = -101;
    r.line = 12;
    r.fc_ok = 1;
    r.n_rotors = 8;
    r.esc_rc = -4;
    r.fc_bytes = 6556;
    memset(r.msg, 'm', sizeof r.msg);  /* no NUL: comes back cut to a C string */
    n = link_pack_fc_ready(&r, b, sizeof b);
    CHECK(n == 16 + LINK_FC_MSG, "ready length %d", n);
    CHECK(link_unpack_fc_ready(&ru, b, (size_t)n) == LINK_OK && ru.rc == -101 && ru.line == 12 && ru.n_rotors == 8 &&
              ru.esc_rc == -4 && ru.fc_bytes == 6556 && strlen(ru.msg) == LINK_FC_MSG - 1,
          "ready back");
    b[9] = 13;
    CHECK(link_unpack_fc_ready(&ru, b, (size_t)n) == LINK_ERR_VALUE, "13 rotors refused");
}

int main(void)
{
    RUN(crc16_check_value);
    RUN(crc16_matches_bitwise_definition);
    RUN(cobs_published_examples);
    RUN(frame_layout_by_hand);
    RUN(encode_refuses_bad_arguments);
    RUN(max_payloads_round_trip);
    RUN(stream_with_garbage_resyncs);
    RUN(every_single_bit_flip_is_rejected);
    RUN(length_and_type_errors_are_counted_apart);
    RUN(sequence_gaps_and_repeats);
    RUN(random_frames_in_random_garbage);
    RUN(sensors_layout_and_round_trip);
    RUN(sensors_unpack_refuses_bad_input);
    RUN(actuators_layout_and_round_trip);
    RUN(small_messages_round_trip);
    RUN(table_messages_at_hand_counted_offsets);
    RUN(fc_input_layout_and_bits);
    RUN(fc_output_and_tlm_round_trip);
    RUN(airframe_upload_messages);
    TEST_MAIN_END();
}
