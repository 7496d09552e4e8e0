/* tests/test_link_bench.c - the bench-mode messages of the link protocol
 * (BENCH_START, BENCH_STOP, BENCH_INPUT, BENCH_LOG in firmware/link_frame.h).
 *
 * Truths used: payloads laid out here by hand, byte by byte, from the layout
 * in link_frame.h and the IEEE-754 bit patterns of simple floats (1.0f =
 * 0x3F800000, 0.5f = 0x3F000000, 2.0f = 0x40000000, 0.25f = 0x3E800000,
 * 0.125f = 0x3E000000, 4.0f = 0x40800000, 10.0f = 0x41200000); every
 * truncation and extension of a good payload is refused; what the layout
 * cannot carry is refused by the unpacker, out-of-range values by the bench
 * module (bench_cfg_check, which the target's bench_start applies). */
#include <math.h>
#include <string.h>

#include "firmware/link_frame.h"
#include "tests/harness.h"

static size_t put_le(uint8_t *p, size_t at, uint32_t v, int n)
{
    for (int i = 0; i < n; i++) p[at + (size_t)i] = (uint8_t)(v >> (8 * i));
    return at + (size_t)n;
}

/* a two-segment profile: step 0.5 held 1 s, chirp 0.5 +- 0.25 from 1 to 4 Hz over 2 s, held 0.125 s */
static bench_cfg_t two_segments(void)
{
    bench_cfg_t c;
    memset(&c, 0, sizeof c);
    c.n_rotors = 4;
    c.motor_mask = 0x5;
    c.duty_max = 1.0f;
    c.ramp_down_per_s = 2.0f;
    c.abort_ramp_per_s = 4.0f;
    c.link_timeout_s = 0.5f;
    c.current_max_a = 10.0f;
    c.vbat_min_v = 0.0f;
    bench_segment_t st = {BENCH_SEG_STEP, 0.5f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f};
    bench_segment_t ch = {BENCH_SEG_CHIRP, 0.5f, 2.0f, 0.125f, 0.25f, 1.0f, 4.0f};
    bench_profile_add(&c.profile, &st);
    bench_profile_add(&c.profile, &ch);
    return c;
}

static size_t two_segments_bytes(uint8_t *b)
{
    size_t k = 0;
    k = put_le(b, k, 0x01020304u, 4);                     /* t_us */
    k = put_le(b, k, 4, 1);                               /* n_rotors */
    k = put_le(b, k, 0x0005, 2);                          /* motor_mask */
    k = put_le(b, k, 0x3F800000u, 4);                     /* duty_max 1 */
    k = put_le(b, k, 0x40000000u, 4);                     /* ramp_down 2 */
    k = put_le(b, k, 0x40800000u, 4);                     /* abort_ramp 4 */
    k = put_le(b, k, 0x3F000000u, 4);                     /* link_timeout 0.5 */
    k = put_le(b, k, 0x41200000u, 4);                     /* current_max 10 */
    k = put_le(b, k, 0x00000000u, 4);                     /* vbat_min 0 */
    k = put_le(b, k, 2, 1);                               /* n_segments */
    k = put_le(b, k, BENCH_SEG_STEP, 1);
    k = put_le(b, k, 0x3F000000u, 4);                     /* duty 0.5 */
    k = put_le(b, k, 0x3F800000u, 4);                     /* hold 1 */
    k = put_le(b, k, BENCH_SEG_CHIRP, 1);
    k = put_le(b, k, 0x3F000000u, 4);                     /* duty 0.5 */
    k = put_le(b, k, 0x3E000000u, 4);                     /* hold 0.125 */
    k = put_le(b, k, 0x40000000u, 4);                     /* time 2 */
    k = put_le(b, k, 0x3E800000u, 4);                     /* amp 0.25 */
    k = put_le(b, k, 0x3F800000u, 4);                     /* f0 1 */
    k = put_le(b, k, 0x40800000u, 4);                     /* f1 4 */
    return k;
}

TEST(bench_start_layout_by_hand)
{
    bench_cfg_t c = two_segments();
    uint8_t want[LINK_MAX_PAYLOAD], got[LINK_MAX_PAYLOAD];
    size_t n = two_segments_bytes(want);
    CHECK(n == 32 + 9 + 25, "hand layout is %zu B", n);
    int len = link_pack_bench_start(0x01020304u, &c, got, sizeof got);
    CHECK(len == (int)n && memcmp(got, want, n) == 0, "pack gives the hand-laid bytes (%d B)", len);
    uint32_t t = 0;
    bench_cfg_t back;
    CHECK(link_unpack_bench_start(&t, &back, want, n) == LINK_OK, "unpack");
    CHECK(t == 0x01020304u && back.n_rotors == 4 && back.motor_mask == 5 && back.abort_ramp_per_s == 4.0f &&
              back.current_max_a == 10.0f && back.profile.n_segments == 2,
          "fields");
    CHECK(memcmp(&back.profile.seg[1], &c.profile.seg[1], sizeof c.profile.seg[1]) == 0, "chirp segment");
    CHECK(bench_profile_duration_s(&back.profile) == 3.125f, "same profile duration");
    /* every truncation and a trailing byte are length errors */
    for (size_t k = 0; k < n; k++)
        CHECK(link_unpack_bench_start(&t, &back, want, k) == LINK_ERR_LENGTH, "truncated to %zu", k);
    want[n] = 0;
    CHECK(link_unpack_bench_start(&t, &back, want, n + 1) == LINK_ERR_LENGTH, "one byte too many");
    CHECK(link_pack_bench_start(0, &c, got, n - 1) == LINK_ERR_SPACE, "pack into too small a buffer");
}

TEST(bench_start_refuses_bad_values)
{
    uint8_t b[LINK_MAX_PAYLOAD];
    size_t n = two_segments_bytes(b);
    uint32_t t;
    bench_cfg_t c;
    struct { size_t at; uint32_t v; int bytes; const char *what; } bad[] = {
        {4, 0, 1, "no rotors"},           {4, 13, 1, "13 rotors"},
        {5, 0x0010, 2, "ESC 5 of 4"},     {5, 0, 2, "no ESC"},
        {7, 0x7FC00000u, 4, "NaN duty_max"}, {7, 0x3FC00000u, 4, "duty_max 1.5"},
        {11, 0, 4, "ramp-down 0"},        {15, 0xBF800000u, 4, "abort ramp -1"},
        {19, 0x7F800000u, 4, "Inf timeout"}, {31, 0, 1, "no segments"},
        {31, 17, 1, "17 segments"},       {32, 3, 1, "segment kind 3"},
        {33, 0x3FC00000u, 4, "step duty 1.5"}, {37, 0xBF800000u, 4, "negative hold"},
        {46, 0x7FC00000u, 4, "NaN chirp hold"}, {54, 0x3F000000u, 4, "chirp 0.5 +- 0.5 is fine"},
        {54, 0x3F400000u, 4, "chirp 0.5 +- 0.75 leaves [0, 1]"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        uint8_t m[LINK_MAX_PAYLOAD];
        memcpy(m, b, n);
        put_le(m, bad[i].at, bad[i].v, bad[i].bytes);
        int rc = link_unpack_bench_start(&t, &c, m, n);
        /* what the layout cannot carry is the unpacker's to refuse; ranges are bench_cfg_check's */
        int shape = strstr(bad[i].what, "rotors") || strstr(bad[i].what, "NaN") || strstr(bad[i].what, "Inf") ||
                    strstr(bad[i].what, "segments") || strstr(bad[i].what, "kind");
        if (i == 15) CHECK(rc == LINK_OK && bench_cfg_check(&c) == 0, "%s (%d)", bad[i].what, rc);
        else if (shape) CHECK(rc == LINK_ERR_VALUE || rc == LINK_ERR_LENGTH, "%s refused by unpack (%d)", bad[i].what, rc);
        else CHECK(rc == LINK_OK && bench_cfg_check(&c) != 0, "%s refused by bench_cfg_check (%d)", bad[i].what, rc);
    }
    bench_cfg_t g = two_segments();
    g.motor_mask = 1u << 16;
    g.n_rotors = 12;
    CHECK(link_pack_bench_start(0, &g, b, sizeof b) == LINK_ERR_VALUE, "pack refuses a 17-bit mask");
    g = two_segments();
    g.profile.seg[1].f1_hz = nanf("");
    CHECK(link_pack_bench_start(0, &g, b, sizeof b) == LINK_ERR_VALUE, "pack refuses NaN");
    /* the longest profile that fits: 8 chirps (32 + 8 * 25 = 232 B); 9 do not */
    bench_cfg_t l = two_segments();
    l.profile.n_segments = 0;
    bench_segment_t ch = {BENCH_SEG_CHIRP, 0.5f, 0.5f, 0.0f, 0.1f, 1.0f, 2.0f};
    for (int i = 0; i < 9; i++) bench_profile_add(&l.profile, &ch);
    CHECK(link_pack_bench_start(0, &l, b, sizeof b) == LINK_ERR_SPACE, "9 chirps do not fit a frame");
    l.profile.n_segments = 8;
    CHECK(link_pack_bench_start(0, &l, b, sizeof b) == 232, "8 chirps do");
    CHECK(link_unpack_bench_stop(b, 0) == LINK_OK && link_unpack_bench_stop(b, 1) == LINK_ERR_LENGTH,
          "BENCH_STOP is the empty payload");
}

TEST(bench_input_layout_and_nan_bits)
{
    bench_in_t in;
    memset(&in, 0, sizeof in);
    in.t_us = 0xA0B0C0D0u;
    in.link_frame = 1;
    in.stop_cmd = 1;  /* not carried: the stop is its own message */
    in.armed = 1;     /* not carried: the target knows */
    in.vbat_v = 0.5f;
    in.current_a = nanf("");
    in.erpm[0] = 2.0f;
    in.erpm[1] = -1.0f;
    uint8_t want[64], got[64];
    size_t k = 0;
    k = put_le(want, k, 0xA0B0C0D0u, 4);
    k = put_le(want, k, 0x01, 1);
    k = put_le(want, k, 0x3F000000u, 4);
    uint32_t nan_bits;
    memcpy(&nan_bits, &in.current_a, 4);
    k = put_le(want, k, nan_bits, 4);
    k = put_le(want, k, 2, 1);
    k = put_le(want, k, 0x40000000u, 4);
    k = put_le(want, k, 0xBF800000u, 4);
    int len = link_pack_bench_input(&in, 2, got, sizeof got);
    CHECK(len == (int)k && k == 14 + 8 && memcmp(got, want, k) == 0, "pack gives the hand-laid bytes");
    bench_in_t back;
    unsigned n = 0;
    CHECK(link_unpack_bench_input(&back, &n, want, k) == LINK_OK && n == 2, "unpack");
    CHECK(back.t_us == in.t_us && back.link_frame == 1 && back.stop_cmd == 0 && back.armed == 0, "header");
    CHECK(back.vbat_v == 0.5f && isnan(back.current_a) && back.erpm[0] == 2.0f && back.erpm[1] == -1.0f,
          "floats as their bits, NaN included");
    CHECK(isnan(back.erpm[2]) && isnan(back.erpm[AR_MAX_ROTORS - 1]), "ESCs not sent: not measured");
    for (size_t j = 0; j < k; j++) CHECK(link_unpack_bench_input(&back, &n, want, j) == LINK_ERR_LENGTH, "short %zu", j);
    want[4] = 0x03;
    CHECK(link_unpack_bench_input(&back, &n, want, k) == LINK_ERR_VALUE, "unknown flag bit");
    want[4] = 0x01;
    want[13] = 13;
    CHECK(link_unpack_bench_input(&back, &n, want, k) != LINK_OK, "13 ESCs");
    CHECK(link_pack_bench_input(&in, 13, got, sizeof got) == LINK_ERR_VALUE, "pack refuses 13 ESCs");
}

TEST(bench_log_layout_by_hand)
{
    link_bench_log_t m;
    memset(&m, 0, sizeof m);
    bench_record_t *r = &m.rec;
    r->t_us = 0x00030201u;
    r->seq = 0x0504;
    r->state = BENCH_RAMP_DOWN;          /* 2 */
    r->abort_reason = BENCH_ABORT_STOP;  /* 1 */
    r->motor_mask = 0x0009;
    r->duty = 0.25f;
    r->vbat_v = 2.0f;
    r->current_a = nanf("");
    r->n_erpm = 2;
    r->erpm[0] = 4.0f;
    r->erpm[1] = 10.0f;
    m.esc_disarmed = 0;
    m.esc_value = 1250;
    uint8_t want[64], got[64];
    uint32_t nan_bits;
    memcpy(&nan_bits, &r->current_a, 4);
    size_t k = 0;
    k = put_le(want, k, 0x00030201u, 4);
    k = put_le(want, k, 0x0504, 2);
    k = put_le(want, k, 0x12, 1);
    k = put_le(want, k, 0x0009, 2);
    k = put_le(want, k, 0x3E800000u, 4);
    k = put_le(want, k, 0x40000000u, 4);
    k = put_le(want, k, nan_bits, 4);
    k = put_le(want, k, 2, 1);
    k = put_le(want, k, 0x40800000u, 4);
    k = put_le(want, k, 0x41200000u, 4);
    k = put_le(want, k, 0, 1);
    k = put_le(want, k, 1250, 2);
    CHECK(k == 25 + 8, "33 B");
    CHECK(link_pack_bench_log(&m, got, sizeof got) == (int)k && memcmp(got, want, k) == 0, "pack by hand");
    link_bench_log_t back;
    CHECK(link_unpack_bench_log(&back, want, k) == LINK_OK, "unpack");
    const bench_record_t *b = &back.rec;
    CHECK(b->state == BENCH_RAMP_DOWN && b->abort_reason == BENCH_ABORT_STOP && b->t_us == 0x00030201u &&
              b->seq == 0x0504 && b->motor_mask == 9 && b->duty == 0.25f && b->vbat_v == 2.0f &&
              isnan(b->current_a) && b->n_erpm == 2 && b->erpm[1] == 10.0f && isnan(b->erpm[2]) &&
              back.esc_value == 1250 && back.esc_disarmed == 0,
          "fields");
    /* the host's record file: the same 36 bytes as the record bench_step would have encoded */
    uint8_t r1[BENCH_RECORD_BYTES], r2[BENCH_RECORD_BYTES];
    bench_record_encode(r, r1);
    bench_record_encode(b, r2);
    CHECK(memcmp(r1, r2, sizeof r1) == 0, "record v1 bytes survive the link");
    for (size_t j = 0; j < k; j++) CHECK(link_unpack_bench_log(&back, want, j) == LINK_ERR_LENGTH, "short %zu", j);
    want[k] = 0;
    CHECK(link_unpack_bench_log(&back, want, k + 1) == LINK_ERR_LENGTH, "long");
    struct { size_t at; uint32_t v; int n; const char *what; } bad[] = {
        {6, 0x05, 1, "state 5"}, {6, 0x72, 1, "abort reason 7"}, {21, 5, 1, "5 eRPM slots"},
        {9, 0x7FC00000u, 4, "NaN duty"}, {30, 2, 1, "esc_disarmed 2"}};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        uint8_t x[64];
        memcpy(x, want, k);
        put_le(x, bad[i].at, bad[i].v, bad[i].n);
        int rc = link_unpack_bench_log(&back, x, k);
        CHECK(rc == LINK_ERR_VALUE || rc == LINK_ERR_LENGTH, "%s refused (%d)", bad[i].what, rc);
    }
    m.rec.n_erpm = 5;
    CHECK(link_pack_bench_log(&m, got, sizeof got) == LINK_ERR_VALUE, "pack refuses 5 slots");
}

/* a whole BENCH_INPUT frame with any one bit flipped is dropped and counted, never handed on */
TEST(corrupt_bench_frame_is_dropped_and_counted)
{
    bench_in_t in;
    memset(&in, 0, sizeof in);
    in.t_us = 123456;
    in.vbat_v = 11.1f;
    in.current_a = 2.0f;
    for (int i = 0; i < 4; i++) in.erpm[i] = 1000.0f * (float)(i + 1);
    uint8_t pl[LINK_MAX_PAYLOAD], wire[LINK_MAX_WIRE];
    int len = link_pack_bench_input(&in, 4, pl, sizeof pl);
    size_t n = link_frame_encode(wire, sizeof wire, LINK_MSG_BENCH_INPUT, 7, pl, (size_t)len);
    CHECK(n > 0, "encoded");
    int passed = 0;
    for (size_t byte = 1; byte + 1 < n; byte++)
        for (int bit = 0; bit < 8; bit++) {
            uint8_t w[LINK_MAX_WIRE];
            memcpy(w, wire, n);
            w[byte] ^= (uint8_t)(1u << bit);
            link_decoder_t d;
            link_decoder_init(&d);
            link_frame_t f;
            int got = 0;
            for (size_t i = 0; i < n; i++) got += link_decoder_feed(&d, w[i], &f);
            uint32_t dropped = d.stats.bad_crc + d.stats.bad_length + d.stats.bad_type;
            if (got == 0 && dropped >= 1) passed++;
            else CHECK(0, "flip of byte %zu bit %d: %d frames, %u dropped", byte, bit, got, dropped);
        }
    CHECK(passed == (int)(n - 2) * 8, "%d of %zu flips dropped and counted", passed, (n - 2) * 8);
}

int main(void)
{
    RUN(bench_start_layout_by_hand);
    RUN(bench_start_refuses_bad_values);
    RUN(bench_input_layout_and_nan_bits);
    RUN(bench_log_layout_by_hand);
    RUN(corrupt_bench_frame_is_dropped_and_counted);
    TEST_MAIN_END();
}
