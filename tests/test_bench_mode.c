/* tests/test_bench_mode.c - firmware bench mode: the profile against its
 * closed forms, every safety stop, and the binary record against bytes worked
 * out by hand from the layout in firmware/bench_mode.h and the CRC's check value. */
#include <math.h>
#include <stdint.h>
#include "firmware/bench_mode.h"
#include "tests/harness.h"

#define PI 3.14159265358979323846

static bench_cfg_t base_cfg(void)
{
    bench_cfg_t c;
    memset(&c, 0, sizeof c);
    c.n_rotors = 4;
    c.motor_mask = 0x1;
    c.duty_max = 1.0f;
    c.ramp_down_per_s = 1.0f;
    c.link_timeout_s = 0.5f;
    return c;
}

static void add(bench_cfg_t *c, bench_seg_kind_t k, float duty, float time_s, float hold_s)
{
    bench_segment_t s = {k, duty, time_s, hold_s, 0.0f, 0.0f, 0.0f};
    if (bench_profile_add(&c->profile, &s)) printf("    add failed\n");
}

static bench_in_t in_at(uint32_t t_us)
{
    bench_in_t in;
    memset(&in, 0, sizeof in);
    in.t_us = t_us;
    in.link_frame = 1;
    in.vbat_v = 12.0f;
    in.current_a = 1.0f;
    for (int i = 0; i < AR_MAX_ROTORS; i++) in.erpm[i] = 1000.0f * (float)(i + 1);
    return in;
}

TEST(crc_check_value)
{
    /* CRC-16/CCITT-FALSE check value from the CRC catalogue: "123456789" -> 0x29B1 */
    const uint8_t msg[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
    CHECK(bench_crc16(msg, sizeof msg) == 0x29B1u, "crc %04x", bench_crc16(msg, sizeof msg));
    CHECK(bench_crc16(msg, 0) == 0xFFFFu, "empty crc is the init value");
}

TEST(record_bytes_by_hand)
{
    bench_record_t r;
    memset(&r, 0, sizeof r);
    r.t_us = 0x01020304u;
    r.seq = 0xBEEF;
    r.state = BENCH_ABORTED;
    r.abort_reason = BENCH_ABORT_LINK;
    r.duty = 0.5f;           /* 32767.5 -> 32768 = 0x8000 */
    r.vbat_v = 12.345f;      /* 12345 mV = 0x3039 */
    r.current_a = -1.5f;     /* -150 x 10 mA = 0xFF6A */
    r.motor_mask = 0x0005;   /* ESC 0 and 2 */
    r.n_erpm = 2;
    r.erpm[0] = 70000.0f;    /* 0x00011170 */
    r.erpm[1] = NAN;         /* not measured */
    uint8_t b[BENCH_RECORD_BYTES];
    bench_record_encode(&r, b);
    const uint8_t want[34] = {0xA5, 0x42, 0x04, 0x03, 0x02, 0x01, 0xEF, 0xBE,
                              (uint8_t)(BENCH_ABORTED | (BENCH_ABORT_LINK << 4)),
                              0x01 | 0x02 | 0x04, /* vbat, current, slot 0 */
                              0x00, 0x80, 0x39, 0x30, 0x6A, 0xFF, 0x05, 0x00,
                              0x70, 0x11, 0x01, 0x00, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
    for (int i = 0; i < 34; i++) CHECK(b[i] == want[i], "byte %d: %02x, want %02x", i, b[i], want[i]);
    /* the CRC sits little-endian in bytes 34..35 and covers 0..33 (check value tested above) */
    uint16_t crc = bench_crc16(b, 34);
    CHECK(b[34] == (crc & 0xFF) && b[35] == (crc >> 8), "crc bytes");

    bench_record_t d;
    CHECK(bench_record_decode(b, &d) == 0, "decodes");
    CHECK(d.t_us == r.t_us && d.seq == r.seq && d.state == r.state && d.abort_reason == r.abort_reason,
          "header fields");
    CHECK_NEAR(d.duty, 32768.0 / 65535.0, 1e-7);
    CHECK_NEAR(d.vbat_v, 12.345, 1e-5);
    CHECK_NEAR(d.current_a, -1.5, 1e-6);
    CHECK(d.n_erpm == 2 && d.erpm[0] == 70000.0f && isnan(d.erpm[1]), "erpm slots");
    for (int i = 0; i < BENCH_RECORD_BYTES; i++) {
        uint8_t c[BENCH_RECORD_BYTES];
        memcpy(c, b, sizeof c);
        c[i] ^= 0x10;
        CHECK(bench_record_decode(c, &d) != 0, "a flipped bit in byte %d is refused", i);
    }
}

TEST(record_clamps)
{
    bench_record_t r;
    memset(&r, 0, sizeof r);
    r.duty = 2.0f;
    r.vbat_v = 100.0f;       /* 100000 mV does not fit: saturates */
    r.current_a = 1e6f;
    r.n_erpm = 9;            /* more than the slots */
    for (int k = 0; k < BENCH_LOG_MOTORS; k++) r.erpm[k] = 1e12f;
    r.motor_mask = 0xFFFF;
    uint8_t b[BENCH_RECORD_BYTES];
    bench_record_encode(&r, b);
    bench_record_t d;
    CHECK(bench_record_decode(b, &d) == 0, "decodes");
    CHECK(d.duty == 1.0f, "duty saturates at 1");
    CHECK_NEAR(d.vbat_v, 65.535, 1e-4);
    CHECK_NEAR(d.current_a, 327.67, 1e-3);
    CHECK(d.n_erpm == BENCH_LOG_MOTORS, "slots");
    CHECK(d.erpm[3] == 4294967040.0f, "erpm saturates");
}

TEST(profile_closed_forms)
{
    bench_cfg_t c = base_cfg();
    add(&c, BENCH_SEG_STEP, 0.2f, 0.0f, 1.0f);          /* 0..1 s at 0.2 */
    add(&c, BENCH_SEG_RAMP, 0.6f, 2.0f, 0.5f);          /* 1..3 s ramp 0.2 -> 0.6, hold to 3.5 */
    bench_segment_t ch = {BENCH_SEG_CHIRP, 0.5f, 2.0f, 0.5f, 0.1f, 3.0f, 3.0f}; /* 3.5..5.5, hold to 6 */
    CHECK(bench_profile_add(&c.profile, &ch) == 0, "chirp accepted");
    ch.f1_hz = 7.0f;                                      /* 6..8 s sweep 3 -> 7 Hz, hold to 8.5 */
    CHECK(bench_profile_add(&c.profile, &ch) == 0, "sweep accepted");
    const bench_profile_t *p = &c.profile;
    CHECK_NEAR(bench_profile_duration_s(p), 8.5, 1e-6);
    CHECK_NEAR(bench_profile_duty(p, 0.5f), 0.2, 1e-7);
    CHECK_NEAR(bench_profile_duty(p, 2.0f), 0.4, 1e-6);   /* ramp midpoint */
    CHECK_NEAR(bench_profile_duty(p, 3.2f), 0.6, 1e-7);
    for (double t = 3.5; t < 5.5; t += 0.0371) {         /* constant frequency: sin(2 pi f t) */
        double want = 0.5 + 0.1 * sin(2 * PI * 3.0 * (t - 3.5));
        CHECK_NEAR(bench_profile_duty(p, (float)t), want, 2e-6);
    }
    for (double t = 6.0; t < 8.0; t += 0.0371) {         /* phase 2 pi (f0 u + (f1-f0) u^2 / 2T) */
        double u = t - 6.0, ph = 2 * PI * (3.0 * u + 4.0 * u * u / 4.0);
        CHECK_NEAR(bench_profile_duty(p, (float)t), 0.5 + 0.1 * sin(ph), 1e-5);
    }
    CHECK_NEAR(bench_profile_duty(p, 100.0f), 0.5, 1e-7);
}

TEST(profile_refuses_bad_segments)
{
    bench_profile_t p;
    memset(&p, 0, sizeof p);
    bench_segment_t s = {BENCH_SEG_STEP, 1.2f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f};
    CHECK(bench_profile_add(&p, &s) != 0, "duty > 1");
    s.duty = NAN;
    CHECK(bench_profile_add(&p, &s) != 0, "NaN duty");
    s.duty = 0.5f;
    s.hold_s = -1.0f;
    CHECK(bench_profile_add(&p, &s) != 0, "negative hold");
    s.hold_s = 1.0f;
    s.kind = BENCH_SEG_CHIRP;
    s.time_s = 1.0f;
    s.amp = 0.6f;
    CHECK(bench_profile_add(&p, &s) != 0, "chirp leaves [0, 1]");
    s.amp = 0.1f;
    s.f0_hz = -1.0f;
    CHECK(bench_profile_add(&p, &s) != 0, "negative frequency");
    s.kind = (bench_seg_kind_t)99;
    CHECK(bench_profile_add(&p, &s) != 0, "unknown kind");
    CHECK(p.n_segments == 0, "nothing added");
    s.kind = BENCH_SEG_STEP;
    for (int i = 0; i < BENCH_MAX_SEGMENTS; i++) CHECK(bench_profile_add(&p, &s) == 0, "room");
    CHECK(bench_profile_add(&p, &s) != 0, "full");
}

TEST(start_refusals)
{
    bench_t b;
    memset(&b, 0, sizeof b);
    bench_cfg_t c = base_cfg();
    CHECK(bench_start(&b, &c, 0, 0) != 0, "empty profile");
    add(&c, BENCH_SEG_STEP, 0.3f, 0.0f, 1.0f);
    CHECK(bench_start(&b, &c, 0, 1) != 0, "armed for flight");
    CHECK(b.state == BENCH_IDLE, "state unchanged");
    c.motor_mask = 0x10; /* ESC 5 of 4 */
    CHECK(bench_start(&b, &c, 0, 0) != 0, "motor outside n_rotors");
    c.motor_mask = 0x1;
    c.duty_max = 0.0f;
    CHECK(bench_start(&b, &c, 0, 0) != 0, "duty_max 0");
    c.duty_max = 1.0f;
    c.link_timeout_s = NAN;
    CHECK(bench_start(&b, &c, 0, 0) != 0, "NaN timeout");
    c.link_timeout_s = 0.5f;
    CHECK(bench_start(&b, &c, 0, 0) == 0, "valid");
    float duty[AR_MAX_ROTORS];
    bench_in_t in = in_at(0);
    bench_t idle;
    memset(&idle, 0, sizeof idle);
    idle.cfg = c;
    CHECK(bench_step(&idle, &in, duty, NULL) == BENCH_IDLE && duty[0] == 0.0f, "idle drives nothing");
}

/* run a profile at 1 kHz, return the state at the end; duty trace in out[] */
TEST(runs_profile_and_ramps_down)
{
    bench_cfg_t c = base_cfg();
    c.motor_mask = 0x5;       /* ESC 0 and 2 */
    c.duty_max = 0.5f;        /* clamps the 0.8 step */
    c.ramp_down_per_s = 2.0f;
    add(&c, BENCH_SEG_STEP, 0.3f, 0.0f, 0.2f);
    add(&c, BENCH_SEG_STEP, 0.8f, 0.0f, 0.2f);
    bench_t b;
    uint32_t t0 = 0xFFFFFF00u; /* the clock wraps during the run */
    CHECK(bench_start(&b, &c, t0, 0) == 0, "start");
    float duty[AR_MAX_ROTORS];
    bench_record_t rec;
    int done_at = -1;
    for (int k = 0; k <= 1000; k++) {
        bench_in_t in = in_at(t0 + (uint32_t)k * 1000u);
        bench_state_t s = bench_step(&b, &in, duty, &rec);
        double t = k * 1e-3;
        double want;
        if (t < 0.2) want = 0.3;
        else if (t < 0.4) want = 0.5;
        else want = fmax(0.0, 0.5 - 2.0 * (t - 0.4)); /* ramp from the clamped 0.5 */
        CHECK_NEAR(duty[0], want, 2e-6);
        CHECK(duty[2] == duty[0] && duty[1] == 0.0f && duty[3] == 0.0f, "only ESC 0 and 2");
        CHECK(rec.seq == (uint16_t)k && rec.t_us == (uint32_t)k * 1000u, "seq and time");
        CHECK(rec.n_erpm == 2 && rec.erpm[0] == 1000.0f && rec.erpm[1] == 3000.0f, "erpm slots");
        if (s == BENCH_DONE && done_at < 0) done_at = k;
        if (k < 650) CHECK(s == (t < 0.4 ? BENCH_RUNNING : BENCH_RAMP_DOWN), "state at %d", k);
    }
    CHECK(done_at >= 649 && done_at <= 651, "done when the ramp reaches 0 (k = %d)", done_at);
    CHECK(b.abort_reason == BENCH_ABORT_NONE, "no abort");
}

/* one safety condition: runs at 0.4 until step `at`, where `mod` is applied */
static void abort_case(int which, bench_abort_t expect)
{
    bench_cfg_t c = base_cfg();
    c.current_max_a = 10.0f;
    c.vbat_min_v = 10.0f;
    add(&c, BENCH_SEG_STEP, 0.4f, 0.0f, 10.0f);
    bench_t b;
    CHECK(bench_start(&b, &c, 1000, 0) == 0, "start");
    float duty[AR_MAX_ROTORS];
    bench_record_t rec;
    for (int k = 1; k <= 100; k++) {
        bench_in_t in = in_at(1000 + (uint32_t)k * 1000u);
        if (k >= 50) {
            switch (which) {
            case 0: in.stop_cmd = 1; break;
            case 1: in.armed = 1; break;
            case 2: in.current_a = 10.5f; break;
            case 3: in.vbat_v = 9.5f; break;
            case 4: in.t_us = 1000 + 40u * 1000u; break; /* clock jumps back */
            }
        }
        bench_state_t s = bench_step(&b, &in, duty, &rec);
        if (k < 50) CHECK(s == BENCH_RUNNING && duty[0] == 0.4f, "running at %d", k);
        else {
            CHECK(s == BENCH_ABORTED && duty[0] == 0.0f, "cut at once (k %d)", k);
            CHECK(b.abort_reason == expect, "reason %s", bench_abort_name(b.abort_reason));
            CHECK(rec.state == BENCH_ABORTED && rec.abort_reason == expect, "record says why");
        }
    }
}

TEST(safety_stops)
{
    abort_case(0, BENCH_ABORT_STOP);
    abort_case(1, BENCH_ABORT_ARMED);
    abort_case(2, BENCH_ABORT_OVERCURRENT);
    abort_case(3, BENCH_ABORT_UNDERVOLTAGE);
    abort_case(4, BENCH_ABORT_TIME);
}

TEST(link_loss)
{
    bench_cfg_t c = base_cfg();
    c.link_timeout_s = 0.1f;
    add(&c, BENCH_SEG_STEP, 0.4f, 0.0f, 10.0f);
    bench_t b;
    CHECK(bench_start(&b, &c, 0, 0) == 0, "start");
    float duty[AR_MAX_ROTORS];
    /* a frame every 50 ms keeps it running; then silence from t = 1.0 s */
    for (int k = 1; k <= 1200; k++) {
        bench_in_t in = in_at((uint32_t)k * 1000u);
        in.link_frame = (k <= 1000 && k % 50 == 0);
        bench_state_t s = bench_step(&b, &in, duty, NULL);
        if (k <= 1100) CHECK(s == BENCH_RUNNING, "still running at %d ms", k);
        else CHECK(s == BENCH_ABORTED && b.abort_reason == BENCH_ABORT_LINK && duty[0] == 0.0f,
                   "aborted at %d ms", k);
    }
}

TEST(missing_measurements)
{
    bench_cfg_t c = base_cfg();
    add(&c, BENCH_SEG_STEP, 0.4f, 0.0f, 10.0f);
    c.current_max_a = 5.0f;
    c.vbat_min_v = 3.0f;
    bench_t b;
    CHECK(bench_start(&b, &c, 0, 0) == 0, "start");
    bench_in_t in = in_at(1000);
    in.vbat_v = NAN;
    in.current_a = NAN;
    in.erpm[0] = -1.0f;
    float duty[AR_MAX_ROTORS];
    bench_record_t rec;
    CHECK(bench_step(&b, &in, duty, &rec) == BENCH_RUNNING, "unmeasured limits do not abort");
    CHECK(isnan(rec.vbat_v) && isnan(rec.current_a) && isnan(rec.erpm[0]), "NaN in the record");
    uint8_t buf[BENCH_RECORD_BYTES];
    bench_record_encode(&rec, buf);
    CHECK(buf[9] == 0, "no valid flags (%02x)", buf[9]);
}

/* with abort_ramp_per_s set, stop / link loss / limits ramp from the applied
 * duty to 0 at that rate (closed form d = 0.4 - 2 (t - t_abort)), then end
 * aborted; armed and a clock jump still cut at once */
static void abort_ramp_case(int which, bench_abort_t expect)
{
    bench_cfg_t c = base_cfg();
    c.current_max_a = 10.0f;
    c.vbat_min_v = 10.0f;
    c.link_timeout_s = 0.1f;
    c.abort_ramp_per_s = 2.0f;
    add(&c, BENCH_SEG_STEP, 0.4f, 0.0f, 10.0f);
    bench_t b;
    CHECK(bench_start(&b, &c, 0, 0) == 0, "start");
    float duty[AR_MAX_ROTORS];
    bench_record_t rec;
    int cut = which == 1 || which == 4, t_abort_ms = which == 5 ? 150 : 50, end_ms = -1;
    for (int k = 1; k <= 500; k++) {
        bench_in_t in = in_at((uint32_t)k * 1000u);
        if (k >= 50) {
            switch (which) {
            case 0: in.stop_cmd = (k == 50); break;          /* one stop frame is enough */
            case 1: in.armed = 1; break;
            case 2: in.current_a = 10.5f; break;
            case 3: in.vbat_v = 9.5f; break;
            case 4: in.t_us = 40u * 1000u; break;
            case 5: in.link_frame = 0; break;                  /* last frame at 49 ms: lost at 150 */
            }
        } else if (which == 5) {
            in.link_frame = 1;
        }
        bench_state_t s = bench_step(&b, &in, duty, &rec);
        if (which == 5 && k >= 50 && k < 150) { CHECK(s == BENCH_RUNNING, "not lost yet at %d", k); continue; }
        if (k < t_abort_ms) { CHECK(s == BENCH_RUNNING && duty[0] == 0.4f, "running at %d", k); continue; }
        if (cut) {
            CHECK(s == BENCH_ABORTED && duty[0] == 0.0f && b.abort_reason == expect, "cut at once (%d)", k);
            continue;
        }
        /* which == 5: the abort is seen at the first step past the timeout (> 0.1 s after 49 ms) */
        double t0 = (which == 5 ? 150 : 50) * 1e-3, want = 0.4 - 2.0 * (k * 1e-3 - t0);
                if (want > 1e-5) {
            CHECK(s == BENCH_RAMP_DOWN && rec.state == BENCH_RAMP_DOWN && rec.abort_reason == expect,
                  "ramping down for %s at %d", bench_abort_name(expect), k);
            CHECK_NEAR(duty[0], want, 2e-6);
        } else if (want < -1e-5) {
            CHECK(s == BENCH_ABORTED && duty[0] == 0.0f && rec.abort_reason == expect, "ended aborted at %d", k);
            if (end_ms < 0) end_ms = k;
        }
    }
    if (!cut) CHECK(end_ms > 0 && end_ms <= (which == 5 ? 352 : 251), "ramp ended at %d ms", end_ms);
}

TEST(aborts_ramp_down)
{
    abort_ramp_case(0, BENCH_ABORT_STOP);
    abort_ramp_case(1, BENCH_ABORT_ARMED);
    abort_ramp_case(2, BENCH_ABORT_OVERCURRENT);
    abort_ramp_case(3, BENCH_ABORT_UNDERVOLTAGE);
    abort_ramp_case(4, BENCH_ABORT_TIME);
    abort_ramp_case(5, BENCH_ABORT_LINK);
    /* a stop during the end-of-profile ramp (1 /s) switches to the abort ramp (4 /s) from where it is */
    bench_cfg_t c = base_cfg();
    c.abort_ramp_per_s = 4.0f;
    add(&c, BENCH_SEG_STEP, 0.5f, 0.0f, 0.1f);
    bench_t b;
    CHECK(bench_start(&b, &c, 0, 0) == 0, "start");
    float duty[AR_MAX_ROTORS];
    for (int k = 1; k <= 300; k++) {
        bench_in_t in = in_at((uint32_t)k * 1000u);
        in.stop_cmd = k == 200;
        bench_state_t s = bench_step(&b, &in, duty, NULL);
        double t = k * 1e-3, want = k <= 100 ? 0.5 : k < 200 ? 0.5 - 1.0 * (t - 0.1) : 0.401 - 4.0 * (t - 0.2); /* from the 0.401 applied at 199 ms */
        if (want > 1e-5) CHECK_NEAR(duty[0], want, 2e-6);
        if (want < -1e-5) CHECK(s == BENCH_ABORTED && b.abort_reason == BENCH_ABORT_STOP, "aborted at %d", k);
    }
    c.abort_ramp_per_s = 1e-3f; /* below the minimum ramp rate */
    CHECK(bench_cfg_check(&c) != 0, "too slow an abort ramp is refused");
    c.abort_ramp_per_s = -1.0f;
    CHECK(bench_cfg_check(&c) != 0, "a negative one too");
}

int main(void)
{
    RUN(crc_check_value);
    RUN(record_bytes_by_hand);
    RUN(record_clamps);
    RUN(profile_closed_forms);
    RUN(profile_refuses_bad_segments);
    RUN(start_refusals);
    RUN(runs_profile_and_ramps_down);
    RUN(safety_stops);
    RUN(link_loss);
    RUN(aborts_ramp_down);
    RUN(missing_measurements);
    TEST_MAIN_END();
}
