/* tests/test_rc_decode.c - the CRSF and SBUS decoders (firmware/rc/crsf.h,
 * sbus.h) against frames built here from the protocol definitions by an
 * independent encoder: channels packed one bit at a time into a bit array,
 * the CRC-8 (poly 0xD5) as long division over a bit string, checked against
 * the catalogue value of CRC-8/DVB-S2 ("123456789" -> 0xBC); the microsecond
 * mappings in double precision. Every corruption class: bad CRC, bad length,
 * wrong payload size for the type, a gap inside a frame, garbage between
 * frames, a false sync, bad SBUS end byte; SBUS flags and SBUS2 end bytes;
 * CRSF telemetry frames decoded field by field. */
#include <stdint.h>
#include <stdlib.h>
#include "firmware/rc/crsf.h"
#include "firmware/cmd_source.h"
#include "firmware/rc/sbus.h"
#include "tests/harness.h"

/* ---- the test's own encoder ---- */

/* CRC-8, poly x^8+x^7+x^6+x^4+x^2+1 (0xD5), init 0: the message's bits, MSB
 * first, followed by 8 zero bits, divided by the 9-bit polynomial 0x1D5 */
static uint8_t ref_crc8(const uint8_t *p, size_t n)
{
    unsigned rem = 0;
    size_t nbits = 8 * n + 8;
    for (size_t i = 0; i < nbits; i++) {
        unsigned bit = i < 8 * n ? (p[i / 8] >> (7 - i % 8)) & 1u : 0u;
        rem = (rem << 1) | bit;
        if (rem & 0x100u) rem ^= 0x1D5u;
    }
    return (uint8_t)rem;
}

/* 16 x 11-bit values into 22 bytes, bit b of the stream = bit (b % 8) of byte b / 8 */
static void ref_pack11(const uint16_t v[16], uint8_t out[22])
{
    memset(out, 0, 22);
    for (int ch = 0; ch < 16; ch++)
        for (int k = 0; k < 11; k++) {
            int b = ch * 11 + k;
            if ((v[ch] >> k) & 1u) out[b / 8] |= (uint8_t)(1u << (b % 8));
        }
}

static size_t ref_crsf_frame(uint8_t type, const uint8_t *payload, size_t n, uint8_t *out)
{
    out[0] = 0xC8;
    out[1] = (uint8_t)(n + 2);
    out[2] = type;
    memcpy(out + 3, payload, n);
    out[3 + n] = ref_crc8(out + 2, n + 1);
    return n + 4;
}

static size_t ref_crsf_channels(const uint16_t v[16], uint8_t *out)
{
    uint8_t p[22];
    ref_pack11(v, p);
    return ref_crsf_frame(0x16, p, 22, out);
}

static size_t ref_sbus(const uint16_t v[16], uint8_t flags, uint8_t end, uint8_t *out)
{
    out[0] = 0x0F;
    ref_pack11(v, out + 1);
    out[23] = flags;
    out[24] = end;
    return 25;
}

static double ref_crsf_us(unsigned v) { return 988.0 + ((double)v - 172.0) * 1024.0 / 1639.0; }
static double ref_sbus_us(unsigned v) { return 5.0 * v / 8.0 + 880.0; }

static uint32_t rng = 12345u;
static uint32_t rnd(void) { rng = rng * 1664525u + 1013904223u; return rng >> 8; }

/* feed bytes 24 us apart starting at t0; returns the number of channel frames */
static int feed_crsf(crsf_decoder_t *d, const uint8_t *b, size_t n, uint32_t t0, uint32_t step_us)
{
    int got = 0;
    for (size_t i = 0; i < n; i++)
        if (crsf_feed(d, b[i], t0 + (uint32_t)i * step_us) == CRSF_GOT_CHANNELS) got++;
    return got;
}

static int feed_sbus(sbus_decoder_t *d, const uint8_t *b, size_t n, uint32_t t0, uint32_t step_us)
{
    int got = 0;
    for (size_t i = 0; i < n; i++) got += sbus_feed(d, b[i], t0 + (uint32_t)i * step_us);
    return got;
}

/* ---- CRSF ---- */

TEST(crc8_catalogue_value)
{
    const uint8_t s[] = "123456789";
    CHECK(ref_crc8(s, 9) == 0xBC, "ref %02x", ref_crc8(s, 9));
    CHECK(crsf_crc8(s, 9) == 0xBC, "decoder %02x", crsf_crc8(s, 9));
    for (int k = 0; k < 200; k++) {
        uint8_t b[40];
        size_t n = 1 + rnd() % 40;
        for (size_t i = 0; i < n; i++) b[i] = (uint8_t)rnd();
        CHECK(crsf_crc8(b, n) == ref_crc8(b, n));
    }
}

TEST(crsf_channels_and_mapping)
{
    crsf_decoder_t d;
    crsf_init(&d);
    uint16_t v[16] = {172, 992, 1811, 0, 2047, 1000, 173, 991, 1500, 500, 1, 2046, 992, 992, 172, 1811};
    uint8_t f[64];
    size_t n = ref_crsf_channels(v, f);
    CHECK(n == 26);
    CHECK(feed_crsf(&d, f, n, 1000, 24) == 1);
    for (int i = 0; i < 16; i++) CHECK_NEAR(d.last.us[i], ref_crsf_us(v[i]), 0.5);
    CHECK(d.last.us[0] == 988 && d.last.us[1] == 1500 && d.last.us[2] == 2012, "%u %u %u", d.last.us[0],
          d.last.us[1], d.last.us[2]);
    CHECK(d.last.t_us == 1000 + 25 * 24);
    CHECK(d.last.lq == RC_LQ_NONE && d.last.failsafe == 0);
    CHECK(d.cnt.frames == 1 && d.cnt.channel_frames == 1 && d.cnt.crc_errors == 0 && d.cnt.malformed == 0);
    /* random values, many frames back to back */
    for (int k = 0; k < 300; k++) {
        for (int i = 0; i < 16; i++) v[i] = (uint16_t)(rnd() % 2048);
        n = ref_crsf_channels(v, f);
        CHECK(feed_crsf(&d, f, n, 5000u + 3000u * (uint32_t)k, 24) == 1);
        for (int i = 0; i < 16; i++) CHECK_NEAR(d.last.us[i], ref_crsf_us(v[i]), 0.5);
    }
    CHECK(d.cnt.channel_frames == 301 && d.cnt.resyncs == 0);
}

TEST(crsf_link_statistics)
{
    crsf_decoder_t d;
    crsf_init(&d);
    uint8_t p[10] = {67, 80, 87, (uint8_t)(int8_t)-5, 1, 4, 3, 70, 99, 7};
    uint8_t f[64];
    size_t n = ref_crsf_frame(0x14, p, 10, f);
    crsf_result_t last = CRSF_NONE;
    for (size_t i = 0; i < n; i++) last = crsf_feed(&d, f[i], (uint32_t)i * 24);
    CHECK(last == CRSF_GOT_LINK_STATS);
    CHECK(d.last.lq == 87 && d.last.snr_db == -5 && d.last.rf_mode == 4);
    CHECK(d.last.rssi_dbm == -80, "active antenna 2: %d", d.last.rssi_dbm);
    /* the channel frame after it carries the link quality */
    uint16_t v[16];
    for (int i = 0; i < 16; i++) v[i] = 992;
    n = ref_crsf_channels(v, f);
    CHECK(feed_crsf(&d, f, n, 10000, 24) == 1 && d.last.lq == 87);
}

TEST(crsf_bad_crc_dropped_then_resync)
{
    crsf_decoder_t d;
    crsf_init(&d);
    uint16_t v[16];
    for (int i = 0; i < 16; i++) v[i] = (uint16_t)(200 + 100 * i);
    uint8_t f[64], g[64];
    size_t n = ref_crsf_channels(v, f);
    for (int bit = 0; bit < 8 * 23; bit += 7) { /* flip one bit of type, payload or CRC */
        memcpy(g, f, n);
        g[2 + bit / 8] ^= (uint8_t)(1u << (bit % 8));
        uint32_t crc0 = d.cnt.crc_errors, mal0 = d.cnt.malformed;
        CHECK(feed_crsf(&d, g, n, 100000u * (uint32_t)(bit + 1), 24) == 0);
        CHECK(d.cnt.crc_errors + d.cnt.malformed == crc0 + mal0 + 1, "bit %d", bit);
        CHECK(feed_crsf(&d, f, n, 100000u * (uint32_t)(bit + 1) + 5000u, 24) == 1, "bit %d: next frame", bit);
    }
    /* back to back without gaps: the bad frame is followed at once by a good one */
    crsf_init(&d);
    memcpy(g, f, n);
    g[10] ^= 0x10;
    uint8_t s[128];
    memcpy(s, g, n);
    memcpy(s + n, f, n);
    CHECK(feed_crsf(&d, s, 2 * n, 0, 24) == 1);
    CHECK(d.cnt.crc_errors == 1 && d.cnt.resyncs >= 1);
    for (int i = 0; i < 16; i++) CHECK_NEAR(d.last.us[i], ref_crsf_us(v[i]), 0.5);
}

TEST(crsf_bad_length_and_payload_size)
{
    uint16_t v[16];
    for (int i = 0; i < 16; i++) v[i] = 992;
    uint8_t f[64];
    size_t n = ref_crsf_channels(v, f);
    const uint8_t bad_len[] = {0, 1, 63, 64, 200, 255};
    for (size_t k = 0; k < sizeof bad_len; k++) {
        crsf_decoder_t d;
        crsf_init(&d);
        uint8_t s[3] = {0xC8, bad_len[k], 0x16};
        feed_crsf(&d, s, 3, 0, 24);
        CHECK(d.cnt.malformed >= 1, "len %u", bad_len[k]);
        CHECK(feed_crsf(&d, f, n, 100, 24) == 1, "len %u: next frame", bad_len[k]);
    }
    /* an RC_CHANNELS frame with 21 or 23 payload bytes and a good CRC is malformed */
    for (int np = 21; np <= 23; np += 2) {
        crsf_decoder_t d;
        crsf_init(&d);
        uint8_t p[23] = {0}, g[64];
        size_t m = ref_crsf_frame(0x16, p, (size_t)np, g);
        CHECK(feed_crsf(&d, g, m, 0, 24) == 0);
        CHECK(d.cnt.malformed >= 1 && d.cnt.frames == 0, "payload %d", np);
        CHECK(feed_crsf(&d, f, n, 10000, 24) == 1);
    }
    /* a link statistics frame of 9 bytes, likewise */
    crsf_decoder_t d;
    crsf_init(&d);
    uint8_t p[9] = {0}, g[64];
    size_t m = ref_crsf_frame(0x14, p, 9, g);
    for (size_t i = 0; i < m; i++) CHECK(crsf_feed(&d, g[i], (uint32_t)i * 24) != CRSF_GOT_LINK_STATS);
    CHECK(d.cnt.malformed >= 1 && !d.have_lq);
}

TEST(crsf_gap_inside_frame)
{
    crsf_decoder_t d;
    crsf_init(&d);
    uint16_t v[16];
    for (int i = 0; i < 16; i++) v[i] = (uint16_t)(172 + 97 * i);
    uint8_t f[64];
    size_t n = ref_crsf_channels(v, f);
    /* the first 12 bytes, then a 2 ms pause, then the rest: dropped */
    CHECK(feed_crsf(&d, f, 12, 0, 24) == 0);
    CHECK(feed_crsf(&d, f + 12, n - 12, 2000, 24) == 0);
    CHECK(d.cnt.malformed >= 1 && d.cnt.channel_frames == 0);
    /* a pause just under the limit is no gap */
    crsf_init(&d);
    CHECK(feed_crsf(&d, f, 12, 0, 24) == 0);
    CHECK(feed_crsf(&d, f + 12, n - 12, 11 * 24 + CRSF_GAP_US, 24) == 1);
    /* the next whole frame after a gap is taken */
    crsf_init(&d);
    feed_crsf(&d, f, 12, 0, 24);
    CHECK(feed_crsf(&d, f, n, 5000, 24) == 1);
    CHECK(d.cnt.malformed == 1);
}

TEST(crsf_garbage_false_sync_and_other_types)
{
    crsf_decoder_t d;
    crsf_init(&d);
    uint16_t v[16];
    for (int i = 0; i < 16; i++) v[i] = (uint16_t)(1811 - 50 * i);
    uint8_t f[64], s[512];
    size_t n = ref_crsf_channels(v, f), m = 0;
    /* garbage, a false sync with a plausible length, the frame, an unknown
     * type (device ping 0x28, good CRC), the frame again */
    const uint8_t junk[] = {0x00, 0xFF, 0x16, 0x18, 0xC8, 0x18, 0x16, 0x01, 0x02};
    memcpy(s, junk, sizeof junk); m += sizeof junk;
    memcpy(s + m, f, n); m += n;
    uint8_t pp[2] = {0x00, 0xEA};
    m += ref_crsf_frame(0x28, pp, 2, s + m);
    memcpy(s + m, f, n); m += n;
    CHECK(feed_crsf(&d, s, m, 0, 24) == 2, "channel frames %u", d.cnt.channel_frames);
    CHECK(d.cnt.frames == 3, "frames %u", d.cnt.frames);
    CHECK(d.cnt.resyncs >= 1);
    for (int i = 0; i < 16; i++) CHECK_NEAR(d.last.us[i], ref_crsf_us(v[i]), 0.5);
    /* the same stream with no arrival times (a file) decodes the same */
    crsf_init(&d);
    CHECK(feed_crsf(&d, s, m, 0, 0) == 2);
}

TEST(crsf_random_streams_never_lose_good_frames)
{
    /* good frames separated by random junk (no 0xC8 in it) and 1-6 ms gaps:
     * every good frame is found */
    crsf_decoder_t d;
    crsf_init(&d);
    uint32_t t = 0;
    int sent = 0, got = 0;
    for (int k = 0; k < 500; k++) {
        uint8_t junk[8];
        size_t nj = rnd() % 8;
        for (size_t i = 0; i < nj; i++) { junk[i] = (uint8_t)rnd(); if (junk[i] == 0xC8) junk[i] = 0; }
        got += feed_crsf(&d, junk, nj, t, 24);
        t += 1000 + rnd() % 5000;
        uint16_t v[16];
        for (int i = 0; i < 16; i++) v[i] = (uint16_t)(rnd() % 2048);
        uint8_t f[64];
        size_t n = ref_crsf_channels(v, f);
        got += feed_crsf(&d, f, n, t, 24);
        sent++;
        for (int i = 0; i < 16; i++) CHECK_NEAR(d.last.us[i], ref_crsf_us(v[i]), 0.5);
        t += 1000 + rnd() % 5000;
    }
    CHECK(got == sent, "%d of %d", got, sent);
}

/* ---- CRSF telemetry out, decoded here field by field ---- */

static int be16(const uint8_t *p) { return (int)(((unsigned)p[0] << 8) | p[1]); }

TEST(crsf_telemetry_frames)
{
    uint8_t f[64];
    size_t n = crsf_tlm_battery(16.84f, 12.35f, 1234u, 57, f, sizeof f);
    CHECK(n == 12 && f[0] == 0xC8 && f[1] == 10 && f[2] == 0x08);
    CHECK(ref_crc8(f + 2, 9) == f[11]);
    CHECK(be16(f + 3) == 168 && be16(f + 5) == 124, "%d %d", be16(f + 3), be16(f + 5));
    CHECK(((unsigned)f[7] << 16 | (unsigned)f[8] << 8 | f[9]) == 1234u && f[10] == 57);
    n = crsf_tlm_attitude(-0.1f, 0.5f, -3.0f, f, sizeof f);
    CHECK(n == 10 && f[1] == 8 && f[2] == 0x1E && ref_crc8(f + 2, 7) == f[9]);
    CHECK((int16_t)be16(f + 3) == -1000 && (int16_t)be16(f + 5) == 5000 && (int16_t)be16(f + 7) == -30000);
    n = crsf_tlm_flight_mode("ANGL*", f, sizeof f);
    CHECK(n == 10 && f[1] == 8 && f[2] == 0x21 && memcmp(f + 3, "ANGL*", 6) == 0 && ref_crc8(f + 2, 7) == f[9]);
    CHECK(crsf_tlm_battery(1, 1, 1, 1, f, 11) == 0, "too small a buffer");
    /* the decoder takes them as valid frames of other types */
    crsf_decoder_t d;
    crsf_init(&d);
    n = crsf_tlm_battery(16.84f, 12.35f, 1234u, 57, f, sizeof f);
    crsf_result_t r = CRSF_NONE;
    for (size_t i = 0; i < n; i++) r = crsf_feed(&d, f[i], 0);
    CHECK(r == CRSF_GOT_OTHER && d.cnt.frames == 1);
}

TEST(crsf_telemetry_schedule_modes_and_battery)
{
    char m[16];
    crsf_flight_mode_str(FC_MODE_RATE, 1, 0, m);
    CHECK(strcmp(m, "ACRO") == 0, "%s", m);
    crsf_flight_mode_str(FC_MODE_ATTITUDE, 0, 0, m);
    CHECK(strcmp(m, "ANGL*") == 0, "%s", m);
    crsf_flight_mode_str(FC_MODE_POSITION, 1, 0, m);
    CHECK(strcmp(m, "POS") == 0, "%s", m);
    crsf_flight_mode_str(FC_MODE_ATTITUDE, 1, 1, m);
    CHECK(strcmp(m, "!FS!") == 0, "%s", m);
    crsf_flight_mode_str(FC_MODE_RATE, 0, 1, m);
    CHECK(strcmp(m, "!FS!*") == 0, "%s", m);
    /* 10 A for 360 s = 1000 mAh of 2000 */
    crsf_tlm_t t;
    crsf_tlm_init(&t, 2000.0f);
    for (int k = 0; k < 360000; k++) crsf_tlm_account(&t, 10.0f, 0.001f);
    crsf_tlm_account(&t, NAN, 1.0f);
    crsf_tlm_in_t in = {11.1f, 10.0f, 0.1f, -0.2f, 1.5f, FC_MODE_ATTITUDE, 1, 0};
    uint8_t f[64];
    int seen = 0;
    for (int k = 0; k < 6; k++) {
        size_t n = crsf_tlm_next(&t, &in, f, sizeof f);
        CHECK(n >= 5 && f[0] == 0xC8 && f[1] + 2u == n && ref_crc8(f + 2, n - 3) == f[n - 1]);
        if (f[2] == 0x08) {
            seen |= 1;
            unsigned mah = (unsigned)f[7] << 16 | (unsigned)f[8] << 8 | f[9];
            CHECK(be16(f + 3) == 111 && be16(f + 5) == 100, "%d %d", be16(f + 3), be16(f + 5));
            CHECK(mah >= 999 && mah <= 1001 && f[10] == 50, "%u mAh %u %%", mah, f[10]);
        } else if (f[2] == 0x1E) {
            seen |= 2;
            CHECK((int16_t)be16(f + 3) == -2000 && (int16_t)be16(f + 5) == 1000 && (int16_t)be16(f + 7) == 15000);
        } else if (f[2] == 0x21) {
            seen |= 4;
            CHECK(memcmp(f + 3, "ANGL", 5) == 0);
        }
    }
    CHECK(seen == 7, "battery, attitude and flight mode in turn: %x", seen);
    /* remaining from the voltage without a capacity: 3S at 12.6 V full, 4S at 14.8 V (3.7 V a cell) */
    crsf_tlm_init(&t, 0.0f);
    in.vbat_v = 12.6f;
    size_t n = crsf_tlm_next(&t, &in, f, sizeof f);
    CHECK(n == 12 && f[10] == 100 && t.cells == 3, "%u %% %u cells", f[10], t.cells);
    crsf_tlm_init(&t, 0.0f);
    in.vbat_v = 14.8f;
    crsf_tlm_next(&t, &in, f, sizeof f);
    CHECK(t.cells == 4 && f[10] == 29, "%u %% %u cells", f[10], t.cells);
}

/* ---- SBUS ---- */

TEST(sbus_channels_flags_and_mapping)
{
    sbus_decoder_t d;
    sbus_init(&d);
    uint16_t v[16] = {172, 992, 1811, 0, 2047, 1000, 173, 991, 1500, 500, 1, 2046, 992, 992, 172, 1811};
    uint8_t f[25];
    ref_sbus(v, 0, 0x00, f);
    CHECK(feed_sbus(&d, f, 25, 0, 120) == 1);
    for (int i = 0; i < 16; i++) CHECK_NEAR(d.last.us[i], ref_sbus_us(v[i]), 0.5);
    CHECK(d.last.us[1] == 1500 && d.last.us[3] == 880);
    CHECK(!d.last.failsafe && !d.last.frame_lost && !d.last.ch17 && !d.last.ch18 && d.last.lq == RC_LQ_NONE);
    const uint8_t fl[] = {0x01, 0x02, 0x04, 0x08, 0x0F};
    for (size_t k = 0; k < sizeof fl; k++) {
        ref_sbus(v, fl[k], 0x00, f);
        CHECK(feed_sbus(&d, f, 25, 10000u * (uint32_t)(k + 1), 120) == 1);
        CHECK(d.last.ch17 == ((fl[k] & 1) != 0) && d.last.ch18 == ((fl[k] & 2) != 0) &&
              d.last.frame_lost == ((fl[k] & 4) != 0) && d.last.failsafe == ((fl[k] & 8) != 0), "flags %x", fl[k]);
    }
    for (int k = 0; k < 300; k++) {
        for (int i = 0; i < 16; i++) v[i] = (uint16_t)(rnd() % 2048);
        ref_sbus(v, 0, 0x00, f);
        CHECK(feed_sbus(&d, f, 25, 100000u + 7000u * (uint32_t)k, 120) == 1);
        for (int i = 0; i < 16; i++) CHECK_NEAR(d.last.us[i], ref_sbus_us(v[i]), 0.5);
    }
    CHECK(d.cnt.malformed == 0 && d.cnt.resyncs == 0);
}

TEST(sbus_end_bytes)
{
    uint16_t v[16];
    for (int i = 0; i < 16; i++) v[i] = 992;
    uint8_t f[25];
    const uint8_t ok[] = {0x00, 0x04, 0x14, 0x24, 0x34};
    for (size_t k = 0; k < sizeof ok; k++) {
        sbus_decoder_t d;
        sbus_init(&d);
        ref_sbus(v, 0, ok[k], f);
        CHECK(feed_sbus(&d, f, 25, 0, 120) == 1, "end %02x", ok[k]);
    }
    const uint8_t bad[] = {0xFF, 0x0F, 0x01, 0x80 | 0x03};
    for (size_t k = 0; k < sizeof bad; k++) {
        sbus_decoder_t d;
        sbus_init(&d);
        ref_sbus(v, 0, bad[k], f);
        CHECK(feed_sbus(&d, f, 25, 0, 120) == 0, "end %02x", bad[k]);
        CHECK(d.cnt.malformed >= 1);
        ref_sbus(v, 0, 0x00, f);
        CHECK(feed_sbus(&d, f, 25, 10000, 120) == 1, "end %02x: next frame", bad[k]);
    }
}

TEST(sbus_gap_garbage_and_untimed_stream)
{
    uint16_t v[16];
    for (int i = 0; i < 16; i++) v[i] = (uint16_t)(100 * i + 50);
    uint8_t f[25];
    ref_sbus(v, 0x08, 0x00, f);
    sbus_decoder_t d;
    sbus_init(&d);
    /* a frame cut after 10 bytes by a 3 ms pause, then a whole one */
    CHECK(feed_sbus(&d, f, 10, 0, 120) == 0);
    CHECK(feed_sbus(&d, f, 25, 10 * 120 + 3000, 120) == 1);
    CHECK(d.cnt.malformed == 1 && d.last.failsafe == 1);
    /* garbage then frames back to back without times */
    sbus_init(&d);
    uint8_t s[25 * 40 + 16];
    size_t m = 0;
    for (int i = 0; i < 7; i++) s[m++] = (uint8_t)(0x30 + i);
    for (int k = 0; k < 40; k++) {
        for (int i = 0; i < 16; i++) v[i] = (uint16_t)(rnd() % 2048);
        ref_sbus(v, (uint8_t)(k & 0x3), 0x00, s + m);
        m += 25;
    }
    int got = feed_sbus(&d, s, m, 0, 0);
    CHECK(got == 40, "%d", got);
    CHECK(d.cnt.resyncs == 1);
    for (int i = 0; i < 16; i++) CHECK_NEAR(d.last.us[i], ref_sbus_us(v[i]), 0.5);
    /* timed stream at 7 ms with a dropped byte in one frame: that frame is
     * lost, the next is taken */
    sbus_init(&d);
    got = 0;
    for (int k = 0; k < 20; k++) {
        ref_sbus(v, 0, 0x00, f);
        uint8_t g[25];
        size_t n = 25;
        memcpy(g, f, 25);
        if (k == 7) { memmove(g + 5, g + 6, 19); n = 24; }
        got += feed_sbus(&d, g, n, 7000u * (uint32_t)k, 120);
    }
    CHECK(got == 19, "%d", got);
    CHECK(d.cnt.malformed == 1);
}

int main(void)
{
    RUN(crc8_catalogue_value);
    RUN(crsf_channels_and_mapping);
    RUN(crsf_link_statistics);
    RUN(crsf_bad_crc_dropped_then_resync);
    RUN(crsf_bad_length_and_payload_size);
    RUN(crsf_gap_inside_frame);
    RUN(crsf_garbage_false_sync_and_other_types);
    RUN(crsf_random_streams_never_lose_good_frames);
    RUN(crsf_telemetry_frames);
    RUN(crsf_telemetry_schedule_modes_and_battery);
    RUN(sbus_channels_flags_and_mapping);
    RUN(sbus_end_bytes);
    RUN(sbus_gap_garbage_and_untimed_stream);
    TEST_MAIN_END();
}
