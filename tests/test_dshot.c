/* tests/test_dshot.c - DShot command frames and timing (mixer/dshot.h) and the
 * bidirectional reply (mixer/dshot_reply.h), against vectors worked by hand
 * from the bit layouts in those headers (each worked in the comment above it),
 * the published GCR table, and exhaustive/property checks. */
#include <math.h>
#include <stdint.h>
#include <string.h>
#include "mixer/dshot.h"
#include "mixer/dshot_reply.h"
#include "tests/harness.h"

#define PI 3.14159265358979323846

/* ---- command frames ------------------------------------------------------
 * d12 = value << 1 | t, crc = nibble XOR of d12, frame = d12 << 4 | crc.
 *  value 1046 t 0: 1046 = 100 0001 0110b, d12 = 1000 0010 1100 = 0x82C,
 *                  crc = 8^2^C = 6 -> 1000 0010 1100 0110 = 0x82C6; inverted 9 -> 0x82C9
 *  value 1046 t 1: d12 = 0x82D, crc = 8^2^D = 7 -> 0x82D7; inverted 8 -> 0x82D8
 *  value   48 t 0: d12 = 0x060, crc = 6 -> 0x0606; inverted 9 -> 0x0609
 *  value 2047 t 1: d12 = 0xFFF, crc = F^F^F = F -> 0xFFFF; inverted 0 -> 0xFFF0
 *  value    0 t 0: 0x0000; inverted F -> 0x000F
 *  value   12 t 1 (save): d12 = 0x019, crc = 0^1^9 = 8 -> 0x0198; inverted 7 -> 0x0197
 *  value   21 t 1 (reverse): 21 = 10101b, d12 = 10 1011b = 0x02B, crc = 2^B = 9 -> 0x02B9; inv 6 -> 0x02B6
 *  value    1 t 1 (beep 1): d12 = 0x003, crc 3 -> 0x0033; inverted C -> 0x003C */
TEST(frames_by_hand)
{
    static const struct { uint16_t value; int t; uint16_t plain, bidir; } v[] = {
        {1046, 0, 0x82C6, 0x82C9}, {1046, 1, 0x82D7, 0x82D8}, {48, 0, 0x0606, 0x0609},
        {2047, 1, 0xFFFF, 0xFFF0}, {0, 0, 0x0000, 0x000F},    {12, 1, 0x0198, 0x0197},
        {21, 1, 0x02B9, 0x02B6},   {1, 1, 0x0033, 0x003C},
    };
    for (unsigned i = 0; i < sizeof v / sizeof v[0]; i++) {
        CHECK(dshot_frame(v[i].value, v[i].t, 0) == v[i].plain, "v %u t %d: 0x%04X", v[i].value, v[i].t,
              dshot_frame(v[i].value, v[i].t, 0));
        CHECK(dshot_frame(v[i].value, v[i].t, 1) == v[i].bidir, "v %u t %d bidir: 0x%04X", v[i].value,
              v[i].t, dshot_frame(v[i].value, v[i].t, 1));
    }
    CHECK(dshot_checksum(0x82C, 0) == 0x6);
    CHECK(dshot_checksum(0x82C, 1) == 0x9);
    /* a value beyond 11 bits is a bug upstream: sent as stop, never as throttle */
    CHECK(dshot_frame(2048, 0, 0) == 0x0000);
    CHECK(dshot_frame(0xFFFF, 1, 1) == dshot_frame(0, 1, 1));
}

TEST(commands)
{
    /* command frames carry the telemetry bit: hand vectors above */
    CHECK(dshot_command_frame(DSHOT_CMD_SAVE_SETTINGS, 0) == 0x0198);
    CHECK(dshot_command_frame(DSHOT_CMD_SAVE_SETTINGS, 1) == 0x0197);
    CHECK(dshot_command_frame(DSHOT_CMD_SPIN_DIRECTION_REVERSED, 0) == 0x02B9);
    CHECK(dshot_command_frame(DSHOT_CMD_BEEP1, 1) == 0x003C);
    /* 48 is throttle, not a command: sent as stop (d12 = 1, crc 1 -> 0x0011) */
    CHECK(dshot_command_frame((dshot_cmd_t)48, 0) == 0x0011);
    /* enum values as numbered by the BLHeli_32 Dshotprog spec / EDT spec */
    CHECK(DSHOT_CMD_ESC_INFO == 6 && DSHOT_CMD_SPIN_DIRECTION_1 == 7 && DSHOT_CMD_SPIN_DIRECTION_2 == 8);
    CHECK(DSHOT_CMD_3D_MODE_OFF == 9 && DSHOT_CMD_3D_MODE_ON == 10 && DSHOT_CMD_SETTINGS_REQUEST == 11);
    CHECK(DSHOT_CMD_EXTENDED_TELEMETRY_ENABLE == 13 && DSHOT_CMD_EXTENDED_TELEMETRY_DISABLE == 14);
    CHECK(DSHOT_CMD_SPIN_DIRECTION_NORMAL == 20 && DSHOT_CMD_LED0_ON == 22 && DSHOT_CMD_LED3_OFF == 29);
    /* settings-changing commands: 10 frames (>= the 6 the ESCs need), telemetry bit set */
    static const dshot_cmd_t ten[] = {
        DSHOT_CMD_SPIN_DIRECTION_1, DSHOT_CMD_SPIN_DIRECTION_2, DSHOT_CMD_3D_MODE_OFF, DSHOT_CMD_3D_MODE_ON,
        DSHOT_CMD_SAVE_SETTINGS, DSHOT_CMD_EXTENDED_TELEMETRY_ENABLE, DSHOT_CMD_EXTENDED_TELEMETRY_DISABLE,
        DSHOT_CMD_SPIN_DIRECTION_NORMAL, DSHOT_CMD_SPIN_DIRECTION_REVERSED};
    for (unsigned i = 0; i < sizeof ten / sizeof ten[0]; i++) {
        dshot_cmd_rule_t r = dshot_cmd_rule(ten[i]);
        CHECK(r.repeat >= 6 && r.repeat <= 10 && r.telemetry == 1, "cmd %d: %u", ten[i], r.repeat);
        CHECK(r.gap_us >= 1000);
    }
    for (int c = DSHOT_CMD_BEEP1; c <= DSHOT_CMD_BEEP5; c++) {
        dshot_cmd_rule_t r = dshot_cmd_rule((dshot_cmd_t)c);
        CHECK(r.repeat == 1 && r.wait_after_us >= 100000u, "beep %d", c);
    }
    CHECK(dshot_cmd_rule(DSHOT_CMD_SAVE_SETTINGS).wait_after_us >= 35000u);
    CHECK(dshot_cmd_rule(DSHOT_CMD_ESC_INFO).wait_after_us >= 12000u);
    CHECK(dshot_cmd_rule(DSHOT_CMD_LED0_ON).repeat == 1);
}

/* value = 48 + round(duty * 1999): 0 -> 48, 0.25 -> 48 + 500 (499.75) = 548,
 * 0.5 -> 48 + 1000 (999.5 rounds up) = 1048, 1 -> 2047. */
TEST(duty_mapping)
{
    CHECK(dshot_value_of_duty(0.0f, 1) == 48);
    CHECK(dshot_value_of_duty(0.25f, 1) == 548);
    CHECK(dshot_value_of_duty(0.5f, 1) == 1048);
    CHECK(dshot_value_of_duty(1.0f, 1) == 2047);
    CHECK(dshot_value_of_duty(-1.0f, 1) == 48);
    CHECK(dshot_value_of_duty(2.0f, 1) == 2047);
    CHECK(dshot_value_of_duty(INFINITY, 1) == 2047);
    CHECK(dshot_value_of_duty(NAN, 1) == 0, "NaN must stop the motor");
    CHECK(dshot_value_of_duty(0.7f, 0) == 0, "disarmed must stop the motor");
    /* the sim ESC's inverse: within half a step of the duty */
    for (int i = 0; i <= 1000; i++) {
        float d = (float)i / 1000.0f;
        CHECK_NEAR(dshot_duty_of_value(dshot_value_of_duty(d, 1)), d, 0.5 / 1999.0 + 1e-6);
    }
    CHECK(dshot_duty_of_value(0) == 0.0f && dshot_duty_of_value(47) == 0.0f);
    CHECK(dshot_duty_of_value(2047) == 1.0f && dshot_duty_of_value(4000) == 1.0f);
}

/* Exhaustive: of the 65536 words exactly 4096 (one per 12-bit d) pass the
 * check in each mode, each one flip of any bit fails it, and a plain frame
 * never passes as bidirectional (the checksums differ in all 4 bits). */
TEST(frame_parse_exhaustive)
{
    for (int bidir = 0; bidir <= 1; bidir++) {
        int valid = 0;
        for (uint32_t f = 0; f < 65536u; f++) {
            uint16_t value = 0xBEEF;
            int t = 7;
            if (dshot_frame_parse((uint16_t)f, bidir, &value, &t) != DSHOT_OK) {
                CHECK(value == 0xBEEF && t == 7, "refused frame wrote its outputs");
                continue;
            }
            valid++;
            CHECK(((value << 1 | (uint32_t)t) << 4 | (f & 0xF)) == f, "fields of 0x%04X", (unsigned)f);
            uint16_t v2;
            int t2;
            for (int b = 0; b < 16; b++)
                CHECK(dshot_frame_parse((uint16_t)(f ^ (1u << b)), bidir, &v2, &t2) == DSHOT_ERR_CHECKSUM);
            CHECK(dshot_frame_parse((uint16_t)f, !bidir, &v2, &t2) == DSHOT_ERR_CHECKSUM);
        }
        CHECK(valid == 4096, "bidir %d: %d valid", bidir, valid);
    }
    uint16_t v;
    int t;
    CHECK(dshot_frame_parse(0x82C6, 0, &v, &t) == DSHOT_OK && v == 1046 && t == 0);
    CHECK(dshot_frame_parse(0x0197, 1, &v, &t) == DSHOT_OK && v == 12 && t == 1);
}

/* Bit periods T = clock / bit rate, T0H = 0.375 T, T1H = 0.75 T, reply 0.8 T:
 *  168 MHz DShot600: 280, 105, 210, 224
 *   84 MHz DShot600: 140, 52.5 -> 53, 105, 112
 *   84 MHz DShot300: 280, 105, 210, 224
 *  168 MHz DShot150: 1120, 420, 840, 896
 *  100 MHz DShot600: 166.67 -> 167, 62.6 -> 63, 125.25 -> 125, 133.6 -> 134 */
TEST(bit_timing)
{
    static const struct { af_esc_protocol_t p; uint32_t clk; uint16_t bit, t0, t1, rep; } v[] = {
        {AF_ESC_DSHOT600, 168000000u, 280, 105, 210, 224}, {AF_ESC_DSHOT600, 84000000u, 140, 53, 105, 112},
        {AF_ESC_DSHOT300, 84000000u, 280, 105, 210, 224},  {AF_ESC_DSHOT150, 168000000u, 1120, 420, 840, 896},
        {AF_ESC_DSHOT600, 100000000u, 167, 63, 125, 134},
    };
    for (unsigned i = 0; i < sizeof v / sizeof v[0]; i++) {
        dshot_timing_t t;
        CHECK(dshot_timing_init(&t, v[i].p, v[i].clk) == DSHOT_OK);
        CHECK(t.bit_ticks == v[i].bit && t.t0h_ticks == v[i].t0 && t.t1h_ticks == v[i].t1 &&
                  t.reply_bit_ticks == v[i].rep,
              "case %u: %u %u %u %u", i, t.bit_ticks, t.t0h_ticks, t.t1h_ticks, t.reply_bit_ticks);
    }
    dshot_timing_t t, before;
    memset(&t, 0x5A, sizeof t);
    before = t;
    CHECK(dshot_timing_init(&t, AF_ESC_PWM, 168000000u) == DSHOT_ERR_PROTOCOL);
    CHECK(dshot_timing_init(&t, AF_ESC_PROTOCOL_COUNT, 168000000u) == DSHOT_ERR_PROTOCOL);
    CHECK(dshot_timing_init(&t, AF_ESC_DSHOT600, 1000000u) == DSHOT_ERR_CLOCK);  /* 1.7 ticks */
    CHECK(dshot_timing_init(&t, AF_ESC_DSHOT600, 11600000u) == DSHOT_ERR_CLOCK); /* 19.3 -> 19 */
    CHECK(dshot_timing_init(&t, AF_ESC_DSHOT600, 0u) == DSHOT_ERR_CLOCK);
    CHECK(memcmp(&t, &before, sizeof t) == 0);
    CHECK(dshot_timing_init(&t, AF_ESC_DSHOT600, 12000000u) == DSHOT_OK && t.bit_ticks == 20);
}

/* 0x82C6 = 1000 0010 1100 0110, MSB first, then two idle slots. */
TEST(dma_buffer)
{
    dshot_timing_t t;
    CHECK(dshot_timing_init(&t, AF_ESC_DSHOT600, 168000000u) == DSHOT_OK);
    static const uint8_t bits[16] = {1, 0, 0, 0, 0, 0, 1, 0, 1, 1, 0, 0, 0, 1, 1, 0};
    uint16_t buf[DSHOT_DMA_LEN * 3];
    for (unsigned i = 0; i < sizeof buf / sizeof buf[0]; i++) buf[i] = 0xAAAA;
    dshot_dma_fill(&t, 0x82C6, buf, 1);
    for (int i = 0; i < 16; i++) CHECK(buf[i] == (bits[i] ? 210 : 105), "slot %d = %u", i, buf[i]);
    CHECK(DSHOT_DMA_LEN == 18 && buf[16] == 0 && buf[17] == 0 && buf[18] == 0xAAAA);
    /* interleaved for a 3-channel burst: only every third slot is written */
    for (unsigned i = 0; i < sizeof buf / sizeof buf[0]; i++) buf[i] = 0xAAAA;
    dshot_dma_fill(&t, 0x82C6, buf + 1, 3);
    for (int i = 0; i < DSHOT_DMA_LEN; i++) {
        CHECK(buf[3 * i] == 0xAAAA && buf[3 * i + 2] == 0xAAAA, "slot %d clobbered", i);
        CHECK(buf[3 * i + 1] == (i < 16 ? (bits[i] ? 210 : 105) : 0), "slot %d", i);
    }
}

/* ---- bidirectional reply -------------------------------------------------
 * Vector A: period 1000 us (eRPM 60000). 1000 = 11 1110 1000b needs 10 bits:
 *   e = 1, m = 1000 >> 1 = 500 = 1 1111 0100b -> value 001 1 1111 0100 = 0x3F4
 *   checksum ~(3^F^4) = ~8 = 7 -> frame 0x3F47
 *   GCR 3,F,4,7 -> 0x13 0x0F 0x1D 0x17 = 10011 01111 11101 10111 = 0x9BFB7
 *   line (start 0, then L_i = L_i+1 ^ g_i):
 *     0 1110 1101 0101 0010 0101 = 0x0ED525
 * Vector B: stopped 0xFFF: checksum ~(F^F^F) = 0 -> 0xFFF0
 *   GCR F,F,F,0 -> 01111 01111 01111 11001 = 0x7BDF9
 *   line 0 0101 0010 1001 0101 0001 = 0x052951
 * Vector C: period 100 us (eRPM 600000): e = 0, value 0x064,
 *   checksum ~(0^6^4) = ~2 = D -> 0x064D
 *   GCR 0,6,4,D -> 11001 10110 11101 01101 = 0xCDBAD
 *   line 0 1000 1001 0010 1100 1001 = 0x0892C9 */
static const struct {
    uint16_t value12, frame16;
    uint32_t gcr, line, period_us;
    double erpm;
} reply_vec[] = {
    {0x3F4, 0x3F47, 0x9BFB7, 0x0ED525, 1000, 60000.0},
    {0xFFF, 0xFFF0, 0x7BDF9, 0x052951, 0, 0.0},
    {0x064, 0x064D, 0xCDBAD, 0x0892C9, 100, 600000.0},
};
#define N_VEC (sizeof reply_vec / sizeof reply_vec[0])

TEST(reply_vectors_by_hand)
{
    for (unsigned i = 0; i < N_VEC; i++) {
        CHECK(dshot_reply_gcr_of_line(reply_vec[i].line) == reply_vec[i].gcr, "vec %u gcr 0x%05X", i,
              (unsigned)dshot_reply_gcr_of_line(reply_vec[i].line));
        CHECK(dshot_reply_line_of_gcr(reply_vec[i].gcr) == reply_vec[i].line, "vec %u", i);
        CHECK(dshot_reply_gcr_encode(reply_vec[i].frame16) == reply_vec[i].gcr, "vec %u", i);
        uint16_t f = 0;
        CHECK(dshot_reply_gcr_decode(reply_vec[i].gcr, &f) == DSHOT_REPLY_OK && f == reply_vec[i].frame16);
        CHECK(dshot_reply_line_of_value(reply_vec[i].value12) == reply_vec[i].line, "vec %u: 0x%06X", i,
              (unsigned)dshot_reply_line_of_value(reply_vec[i].value12));

        dshot_reply_t r;
        CHECK(dshot_reply_decode(reply_vec[i].line, 21, 0, &r, NULL) == DSHOT_REPLY_OK, "vec %u", i);
        CHECK(r.kind == DSHOT_REPLY_ERPM && r.value12 == reply_vec[i].value12);
        CHECK(r.period_us == reply_vec[i].period_us, "vec %u: %u us", i, (unsigned)r.period_us);
        CHECK_REL(r.erpm, reply_vec[i].erpm, 1e-6);
        /* EDT on changes nothing for canonical eRPM values */
        dshot_reply_t r2;
        CHECK(dshot_reply_decode(reply_vec[i].line, 21, 1, &r2, NULL) == DSHOT_REPLY_OK);
        CHECK(r2.kind == DSHOT_REPLY_ERPM && r2.period_us == r.period_us);
    }
}

/* The table as published (BLHeli/Betaflight/AM32): nibble -> symbol. */
TEST(gcr_table_and_invalid_symbols)
{
    static const uint8_t sym[16] = {0x19, 0x1B, 0x12, 0x13, 0x1D, 0x15, 0x16, 0x17,
                                    0x1A, 0x09, 0x0A, 0x0B, 0x1E, 0x0D, 0x0E, 0x0F};
    static const uint8_t bad[16] = {0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07,
                                    0x08, 0x0C, 0x10, 0x11, 0x14, 0x18, 0x1C, 0x1F};
    for (int n = 0; n < 16; n++) {
        /* the nibble in each of the four positions, the others 0 (symbol 0x19) */
        for (int k = 0; k < 4; k++) {
            uint16_t frame = (uint16_t)(n << (4 * k));
            uint32_t g = 0;
            for (int j = 3; j >= 0; j--) g = (g << 5) | (j == k ? sym[n] : 0x19u);
            CHECK(dshot_reply_gcr_encode(frame) == g, "nibble %X pos %d", n, k);
            uint16_t f = 0;
            CHECK(dshot_reply_gcr_decode(g, &f) == DSHOT_REPLY_OK && f == frame);
        }
    }
    dshot_reply_stats_t st;
    memset(&st, 0, sizeof st);
    int n_err = 0;
    for (int b = 0; b < 16; b++)
        for (int k = 0; k < 4; k++) {
            /* vector A with symbol k replaced by an invalid one */
            uint32_t g = (reply_vec[0].gcr & ~(0x1Fu << (5 * k))) | ((uint32_t)bad[b] << (5 * k));
            uint16_t f = 0x1234;
            CHECK(dshot_reply_gcr_decode(g, &f) == DSHOT_REPLY_ERR_GCR && f == 0x1234, "bad 0x%02X pos %d",
                  bad[b], k);
            dshot_reply_t r;
            CHECK(dshot_reply_decode(dshot_reply_line_of_gcr(g), 21, 0, &r, &st) == DSHOT_REPLY_ERR_GCR);
            n_err++;
        }
    CHECK(st.err_gcr == (uint32_t)n_err && st.frames == (uint32_t)n_err && st.ok == 0);
}

/* Round trips: every 16-bit frame through GCR and the line, every 12-bit
 * value through the whole chain. */
TEST(gcr_round_trips)
{
    for (uint32_t f = 0; f < 65536u; f++) {
        uint32_t line = dshot_reply_line_of_gcr(dshot_reply_gcr_encode((uint16_t)f));
        CHECK(line < (1u << 20), "start bit of 0x%04X", (unsigned)f);
        uint16_t back = 0;
        CHECK(dshot_reply_gcr_decode(dshot_reply_gcr_of_line(line), &back) == DSHOT_REPLY_OK && back == f);
    }
    for (uint16_t v = 0; v < 4096; v++) {
        dshot_reply_t r;
        int err = dshot_reply_decode(dshot_reply_line_of_value(v), 21, 0, &r, NULL);
        if ((v & 0x1FF) == 0) { /* m = 0: period 0 */
            CHECK(err == DSHOT_REPLY_ERR_PERIOD, "v 0x%03X", v);
            continue;
        }
        CHECK(err == DSHOT_REPLY_OK && r.value12 == v, "v 0x%03X", v);
        if (v != 0xFFF) CHECK(r.period_us == (uint32_t)(v & 0x1FF) << (v >> 9));
    }
}

/* Canonical eeem mmmm mmmm encodings worked by hand:
 *   1 -> 0x001, 511 -> 0x1FF (e 0), 512 -> e 1 m 256 = 0x300, 1023 -> e 1 m 511 = 0x3FF,
 *   1024 -> e 2 m 256 = 0x500, 4095 -> e 3 m 511 = 0x7FF, 4096 -> e 4 m 256 = 0x900,
 *   65407 -> e 7 m 510 = 0xFFE (65280 us), 65408 and above -> 0xFFF (stopped), 0 -> 1 us */
TEST(period_encoding)
{
    static const struct { uint32_t p; uint16_t v; } v[] = {
        {1, 0x001}, {511, 0x1FF}, {512, 0x300}, {1000, 0x3F4}, {1023, 0x3FF}, {1024, 0x500},
        {4095, 0x7FF}, {4096, 0x900}, {65407, 0xFFE}, {65408, 0xFFF}, {100000, 0xFFF}, {0, 0x001},
    };
    for (unsigned i = 0; i < sizeof v / sizeof v[0]; i++)
        CHECK(dshot_reply_value_of_period(v[i].p) == v[i].v, "%u us -> 0x%03X", (unsigned)v[i].p,
              dshot_reply_value_of_period(v[i].p));
    /* every period: canonical (e > 0 => m >= 256), truncated by < 1/256 */
    for (uint32_t p = 1; p < 65408u; p++) {
        uint16_t val = dshot_reply_value_of_period(p);
        uint32_t e = val >> 9, m = val & 0x1FF;
        CHECK(e == 0 || m >= 256, "%u: 0x%03X", (unsigned)p, val);
        uint32_t q = m << e;
        CHECK(q <= p && (p - q) * 256u < p + 256u, "%u -> %u", (unsigned)p, (unsigned)q);
    }
    /* eRPM: 60000 -> 1000 us; 920 -> 65217.4 -> 65217 us -> e 7 m 509 = 0xFFD;
     * 917 -> 65430 us, beyond the range: stopped */
    CHECK(dshot_reply_value_of_erpm(60000.0f) == 0x3F4);
    CHECK(dshot_reply_value_of_erpm(920.0f) == 0xFFD);
    CHECK(dshot_reply_value_of_erpm(917.0f) == 0xFFF);
    CHECK(dshot_reply_value_of_erpm(0.0f) == 0xFFF);
    CHECK(dshot_reply_value_of_erpm(-5.0f) == 0xFFF);
    CHECK(dshot_reply_value_of_erpm(NAN) == 0xFFF);
    CHECK(dshot_reply_value_of_erpm(INFINITY) == 0x001);
}

/* eRPM 60000 on a 14-pole motor: 60000 / 7 rev/min = 2000 pi / 7 rad/s. */
TEST(mechanical_speed)
{
    CHECK_REL(dshot_rad_s_of_erpm(60000.0f, 14), 2000.0 * PI / 7.0, 1e-6);
    CHECK_REL(dshot_rad_s_of_erpm(600.0f, 2), 20.0 * PI, 1e-6);
    CHECK(dshot_rad_s_of_erpm(60000.0f, 0) == 0.0f);
    CHECK(dshot_rad_s_of_erpm(60000.0f, 7) == 0.0f);
    CHECK(dshot_rad_s_of_erpm(60000.0f, -14) == 0.0f);
}

/* EDT: temperature 50 degC = 001 0 0011 0010 = 0x232, checksum ~(2^3^2) = C -> 0x232C,
 * GCR 2,3,2,C -> 10010 10011 10010 11110 = 0x94E5E. With EDT off the same
 * bits are a period of 0x32 << 1 = 100 us.
 * Voltage 12 V = 48 * 0.25 V: 010 0 0011 0000 = 0x430. */
TEST(extended_telemetry)
{
    CHECK(dshot_reply_value_of_edt(DSHOT_EDT_TEMPERATURE, 50) == 0x232);
    CHECK(dshot_reply_value_of_edt(DSHOT_EDT_VOLTAGE, 48) == 0x430);
    CHECK(dshot_reply_value_of_edt(DSHOT_REPLY_ERPM, 48) == 0xFFF);
    CHECK(dshot_reply_value_of_edt((dshot_reply_kind_t)8, 48) == 0xFFF);
    CHECK(dshot_reply_gcr_encode(0x232C) == 0x94E5E);
    uint32_t line = dshot_reply_line_of_gcr(0x94E5E);
    dshot_reply_t r;
    CHECK(dshot_reply_decode(line, 21, 1, &r, NULL) == DSHOT_REPLY_OK);
    CHECK(r.kind == DSHOT_EDT_TEMPERATURE && r.edt_data == 50 && r.edt_value == 50.0f && r.erpm == 0.0f);
    CHECK(dshot_reply_decode(line, 21, 0, &r, NULL) == DSHOT_REPLY_OK);
    CHECK(r.kind == DSHOT_REPLY_ERPM && r.period_us == 100 && r.erpm == 600000.0f);
    CHECK(dshot_reply_decode(dshot_reply_line_of_value(0x430), 21, 1, &r, NULL) == DSHOT_REPLY_OK);
    CHECK(r.kind == DSHOT_EDT_VOLTAGE && r.edt_value == 12.0f);
    /* current 3 A, status, stress */
    CHECK(dshot_reply_decode(dshot_reply_line_of_value(0x603), 21, 1, &r, NULL) == DSHOT_REPLY_OK);
    CHECK(r.kind == DSHOT_EDT_CURRENT && r.edt_value == 3.0f);
    CHECK(dshot_reply_decode(dshot_reply_line_of_value(0xEFF), 21, 1, &r, NULL) == DSHOT_REPLY_OK);
    CHECK(r.kind == DSHOT_EDT_STATUS && r.edt_data == 0xFF);
    CHECK(dshot_reply_decode(dshot_reply_line_of_value(0xC07), 21, 1, &r, NULL) == DSHOT_REPLY_OK);
    CHECK(r.kind == DSHOT_EDT_STRESS && r.edt_data == 7);
    /* e = 1, m = 0: EDT temperature 0 degC when on; period 0 (refused) when off */
    CHECK(dshot_reply_decode(dshot_reply_line_of_value(0x200), 21, 1, &r, NULL) == DSHOT_REPLY_OK);
    CHECK(r.kind == DSHOT_EDT_TEMPERATURE && r.edt_value == 0.0f);
    CHECK(dshot_reply_decode(dshot_reply_line_of_value(0x200), 21, 0, &r, NULL) == DSHOT_REPLY_ERR_PERIOD);
    /* prefix 0001 (e 0, m >= 256) stays eRPM with EDT on: 0x1FF = 511 us */
    CHECK(dshot_reply_decode(dshot_reply_line_of_value(0x1FF), 21, 1, &r, NULL) == DSHOT_REPLY_OK);
    CHECK(r.kind == DSHOT_REPLY_ERPM && r.period_us == 511);
}

/* Every error path, counted, with *out untouched. */
TEST(reply_errors_counted)
{
    dshot_reply_stats_t st;
    memset(&st, 0, sizeof st);
    dshot_reply_t r, before;
    memset(&r, 0x77, sizeof r);
    before = r;
    uint32_t a = reply_vec[0].line;
    /* length */
    CHECK(dshot_reply_decode(a, 20, 0, &r, &st) == DSHOT_REPLY_ERR_LENGTH);
    CHECK(dshot_reply_decode(a, 22, 0, &r, &st) == DSHOT_REPLY_ERR_LENGTH);
    CHECK(dshot_reply_decode(a | (1u << 21), 21, 0, &r, &st) == DSHOT_REPLY_ERR_LENGTH);
    CHECK(dshot_reply_decode(0xFFFFFFFFu, 32, 0, &r, &st) == DSHOT_REPLY_ERR_LENGTH);
    /* start bit high */
    CHECK(dshot_reply_decode(a | (1u << 20), 21, 0, &r, &st) == DSHOT_REPLY_ERR_START);
    /* GCR: all-zero line = GCR 0 = symbols 0x00 */
    CHECK(dshot_reply_decode(0, 21, 0, &r, &st) == DSHOT_REPLY_ERR_GCR);
    /* checksum: vector A with the plain (not inverted) checksum 8, 0x3F48 */
    CHECK(dshot_reply_decode(dshot_reply_line_of_gcr(dshot_reply_gcr_encode(0x3F48)), 21, 0, &r, &st) ==
          DSHOT_REPLY_ERR_CHECKSUM);
    /* every wrong checksum of vector A */
    for (uint16_t c = 0; c < 16; c++) {
        if (c == 7) continue;
        CHECK(dshot_reply_decode(dshot_reply_line_of_gcr(dshot_reply_gcr_encode((uint16_t)(0x3F40 | c))), 21,
                                 0, &r, &st) == DSHOT_REPLY_ERR_CHECKSUM, "crc %X", c);
    }
    /* period 0: value 0x000, checksum ~0 = F -> frame 0x000F */
    CHECK(dshot_reply_decode(dshot_reply_line_of_gcr(dshot_reply_gcr_encode(0x000F)), 21, 0, &r, &st) ==
          DSHOT_REPLY_ERR_PERIOD);
    CHECK(memcmp(&r, &before, sizeof r) == 0, "a refused frame wrote *out");
    CHECK(st.err_length == 4 && st.err_start == 1 && st.err_gcr == 1, "%u %u %u", (unsigned)st.err_length,
          (unsigned)st.err_start, (unsigned)st.err_gcr);
    CHECK(st.err_checksum == 16 && st.err_period == 1 && st.ok == 0 && st.err_edges == 0);
    CHECK(dshot_reply_decode(a, 21, 0, &r, &st) == DSHOT_REPLY_OK);
    CHECK(st.ok == 1 && st.frames == 24, "frames %u", (unsigned)st.frames);
}

/* Vector A's line 0 111 0 11 0 1 0 1 0 1 00 1 00 1 0 1 as levels and their
 * lengths in bits: 1,3,1,2,1,1,1,1,1,1,2,1,2,1,1 and a last high 1 that the
 * decoder infers (16 levels, 16 edges, 21 bits). */
static const uint8_t run_a[16] = {1, 3, 1, 2, 1, 1, 1, 1, 1, 1, 2, 1, 2, 1, 1, 1};

/* Edge times of levels (low first); a line that ends low gets the rising
 * edge back to idle at its end. Returns the edge count. */
static unsigned edges_of_runs(const uint8_t *runs, unsigned n, uint16_t t0, uint32_t bit, const int *jitter,
                              uint16_t *edges)
{
    uint32_t t = t0;
    for (unsigned k = 0; k < n; k++) {
        edges[k] = (uint16_t)(t + (uint32_t)(jitter ? jitter[k] : 0));
        t += runs[k] * bit;
    }
    if (n & 1u) edges[n++] = (uint16_t)t;
    return n;
}

/* Level lengths of a 21-bit line word (test helper: count equal neighbours). */
static unsigned runs_of_line(uint32_t line, uint8_t *runs)
{
    unsigned n = 0, len = 1;
    for (int b = 19; b >= 0; b--) {
        if (((line >> b) & 1u) == ((line >> (b + 1)) & 1u)) {
            len++;
        } else {
            runs[n++] = (uint8_t)len;
            len = 1;
        }
    }
    runs[n++] = (uint8_t)len;
    return n;
}

TEST(reply_from_edges)
{
    const uint32_t bit = 224; /* DShot600 reply at 168 MHz */
    uint16_t e[24];
    dshot_reply_t r;
    dshot_reply_stats_t st;
    memset(&st, 0, sizeof st);
    unsigned n = edges_of_runs(run_a, 16, 1000, bit, NULL, e);
    CHECK(dshot_reply_decode_edges(e, n, bit, 0, &r, &st) == DSHOT_REPLY_OK);
    CHECK(r.period_us == 1000 && r.value12 == 0x3F4);
    /* the capture timer wraps inside the frame */
    n = edges_of_runs(run_a, 16, 63000, bit, NULL, e);
    CHECK(dshot_reply_decode_edges(e, n, bit, 0, &r, &st) == DSHOT_REPLY_OK && r.period_us == 1000);
    /* edges moved so each level is off by up to 110 ticks, just under half a bit */
    static const int jit[16] = {0, 50, -50, 40, -60, 50, 0, -40, 40, 55, -55, 50, -50, 20, -20, 0};
    n = edges_of_runs(run_a, 16, 5, bit, jit, e);
    CHECK(dshot_reply_decode_edges(e, n, bit, 0, &r, &st) == DSHOT_REPLY_OK && r.period_us == 1000);
    CHECK(st.ok == 3);

    /* errors: odd count (ends low), too few, a 4-bit level, a zero-length level,
     * more than 20 bits before the tail, a bad bit period */
    n = edges_of_runs(run_a, 16, 1000, bit, NULL, e);
    CHECK(dshot_reply_decode_edges(e, 15, bit, 0, &r, &st) == DSHOT_REPLY_ERR_EDGES);
    CHECK(dshot_reply_decode_edges(e, 1, bit, 0, &r, &st) == DSHOT_REPLY_ERR_EDGES);
    CHECK(dshot_reply_decode_edges(NULL, 0, bit, 0, &r, &st) == DSHOT_REPLY_ERR_EDGES);
    static const uint8_t run4[4] = {1, 4, 1, 1};
    edges_of_runs(run4, 4, 0, bit, NULL, e);
    CHECK(dshot_reply_decode_edges(e, 4, bit, 0, &r, &st) == DSHOT_REPLY_ERR_EDGES);
    e[0] = 100; e[1] = 150; e[2] = 400; e[3] = 700; /* 50 ticks: 0 bits */
    CHECK(dshot_reply_decode_edges(e, 4, bit, 0, &r, &st) == DSHOT_REPLY_ERR_EDGES);
    static const uint8_t longrun[16] = {3, 3, 3, 3, 3, 3, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1};
    edges_of_runs(longrun, 16, 0, bit, NULL, e);
    CHECK(dshot_reply_decode_edges(e, 16, bit, 0, &r, &st) == DSHOT_REPLY_ERR_EDGES);
    n = edges_of_runs(run_a, 16, 1000, bit, NULL, e);
    CHECK(dshot_reply_decode_edges(e, n, 0, 0, &r, &st) == DSHOT_REPLY_ERR_EDGES);
    CHECK(st.err_edges == 7 && st.frames == 10);
    /* the edges of vector A with its plain checksum (0x3F48) reach the checksum check */
    uint8_t runs[21];
    n = edges_of_runs(runs, runs_of_line(dshot_reply_line_of_gcr(dshot_reply_gcr_encode(0x3F48)), runs), 0,
                      bit, NULL, e);
    CHECK(dshot_reply_decode_edges(e, n, bit, 0, &r, &st) == DSHOT_REPLY_ERR_CHECKSUM);
    CHECK(st.err_checksum == 1 && st.frames == 11);
    /* and the helper agrees with the hand-written levels of vector A */
    CHECK(runs_of_line(reply_vec[0].line, runs) == 16 && memcmp(runs, run_a, 16) == 0);
    /* every value's frame, ending high or low, reads the same from edges as from levels */
    int ends_low = 0;
    for (uint16_t v = 0; v < 4096; v++) {
        uint32_t line = dshot_reply_line_of_value(v);
        ends_low += !(line & 1u);
        n = edges_of_runs(runs, runs_of_line(line, runs), 777, bit, NULL, e);
        dshot_reply_t r1, r2;
        int e1 = dshot_reply_decode(line, 21, 1, &r1, NULL);
        int e2 = dshot_reply_decode_edges(e, n, bit, 1, &r2, NULL);
        CHECK(e1 == e2 && (e1 != DSHOT_REPLY_OK || memcmp(&r1, &r2, sizeof r1) == 0), "v 0x%03X: %d %d", v, e1, e2);
    }
    /* Every good reply ends high, so needs no extra edge back to idle: the last
     * line level is the parity of the GCR word; a symbol's parity is its
     * nibble's parity, flipped for nibbles 0-7 (table above). Good frames have
     * nibble XOR F, so even nibble parity overall and an odd number of nibbles
     * 8-F: an odd number of 0-7 flips, parity 1, line high. The bad-checksum
     * frame 0x3F48 (nibbles 3,F,4,8: two of 8-F) ends low, and was read above. */
    CHECK(ends_low == 0, "%d end low", ends_low);
    CHECK((dshot_reply_line_of_gcr(dshot_reply_gcr_encode(0x3F48)) & 1u) == 0);
}

int main(void)
{
    RUN(frames_by_hand);
    RUN(commands);
    RUN(duty_mapping);
    RUN(frame_parse_exhaustive);
    RUN(bit_timing);
    RUN(dma_buffer);
    RUN(reply_vectors_by_hand);
    RUN(gcr_table_and_invalid_symbols);
    RUN(gcr_round_trips);
    RUN(period_encoding);
    RUN(mechanical_speed);
    RUN(extended_telemetry);
    RUN(reply_errors_counted);
    RUN(reply_from_edges);
    TEST_MAIN_END();
}
