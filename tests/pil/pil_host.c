/* tests/pil/pil_host.c - host side of the PIL link tests: starts QEMU, talks link frames.
 *
 * Runs qemu-system-arm on a firmware image with the board's link USART
 * (USART1 = QEMU's first -serial) on a Unix socket this program listens on,
 * then checks, in lockstep:
 *   - the HELLO frame (board, protocol version, core clock);
 *   - N sensor frames, each answered by an actuator frame for the same seq and
 *     sim time, whose duties equal the stand-in law of firmware/target_main.c
 *     recomputed here in float32 (bit for bit: same IEEE arithmetic, no FMA);
 *   - the target's decoder counters after injected garbage, CRC-corrupted
 *     frames and skipped sequence numbers (each counted exactly);
 *   - with --icount N: the cycles SysTick measured over hal_spin(n), which is
 *     2n instructions, give 2n within 1% once converted at 2^N ns/instruction;
 *   - the parameter-store round trip (QEMU drops flash writes: must fail cleanly);
 *   - bench mode's rules on the target: a bad or short BENCH_START refused with
 *     its code, a second start and flight frames refused while a run is on, a
 *     BENCH_INPUT answered by the profile's duty on the boot PWM (1000 + 1000 d
 *     us), a malformed BENCH_STOP ignored, a good one ramping down at 2 /s to
 *     aborted with the outputs disarmed, inputs after the end refused, and the
 *     target's refused-payload counter counting exactly those;
 *   - with --fault-test: a HardFault report whose ESC compare values are the
 *     disarmed 1000 us pulse, then a reboot whose HELLO names the faulting PC.
 * QEMU runs in its own process group under `timeout`, and the group is killed
 * at the end whatever happens. Prints "N passed, M failed". */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "firmware/link_frame.h"
#include "host_sim/pil_link.h"

typedef struct {
    const char *machine, *elf, *log_path, *expect_board;
    int frames, icount, fault_test, timeout_s;
    uint32_t disarm_ccr;
    int semihost;   /* --link semihost: FIFOs + QEMU semihosting instead of the USART socket */
    int rate_frames; /* --rate N: N fixed ~100-byte frames each way, frames/s measured */
} opts_t;

typedef struct {
    pil_link_t link;   /* QEMU and the framed link (host_sim/pil_link.c) */
    int passed, failed;
} ctx_t;

static void check(ctx_t *c, int ok, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    printf("  %s  ", ok ? "ok  " : "FAIL");
    vprintf(fmt, ap);
    printf("\n");
    va_end(ap);
    fflush(stdout);
    if (ok) c->passed++;
    else c->failed++;
}

static uint64_t rng = 0x2545F4914F6CDD1Dull;
static uint32_t rnd(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return (uint32_t)(rng >> 16);
}
static float rndf(float lo, float hi) { return lo + (hi - lo) * (float)(rnd() & 0xFFFFFF) / 16777216.0f; }

/* ---- QEMU ---- */

/* ---- link I/O: host_sim/pil_link.c, with the sequence number a check needs ---- */

static int send_all(ctx_t *c, const uint8_t *p, size_t n) { return pil_link_send_raw(&c->link, p, n); }

static uint16_t send_frame(ctx_t *c, uint8_t type, const uint8_t *payload, int len)
{
    uint16_t seq = c->link.tx_seq;
    if (pil_link_send(&c->link, type, payload, len)) fprintf(stderr, "send failed\n");
    return seq;
}

typedef pil_frame_t frame_t;

/* Next frame of the wanted type (0 = any) within timeout_ms; others are dropped. */
static int wait_frame(ctx_t *c, uint8_t want, int timeout_ms, frame_t *out)
{
    return pil_link_wait(&c->link, want, timeout_ms, out);
}

/* ---- the checks ---- */

static int expect_hello(ctx_t *c, link_hello_t *h, int timeout_ms)
{
    frame_t f;
    if (wait_frame(c, LINK_MSG_HELLO, timeout_ms, &f)) return -1;
    return link_unpack_hello(h, f.payload, f.len);
}

static float clamp01(float x) { return x < 0.0f ? 0.0f : (x > 1.0f ? 1.0f : x); }

typedef struct {
    uint32_t garbage, corrupt, skipped, sent;
} inject_t;

/* A frame with a wrong CRC, COBS-framed: the target must count exactly one bad_crc. */
static void send_bad_crc(ctx_t *c)
{
    uint8_t raw[16] = {4, LINK_MSG_LOG, 0x34, 0x12, 'o', 'o', 'p', 's', 0, 0};
    uint16_t crc = link_crc16(0xFFFF, raw, 8) ^ 0x0101u;
    raw[8] = (uint8_t)crc;
    raw[9] = (uint8_t)(crc >> 8);
    uint8_t wire[32];
    wire[0] = 0;
    size_t k = link_cobs_encode(raw, 10, wire + 1, sizeof wire - 2);
    wire[1 + k] = 0;
    send_all(c, wire, k + 2);
}

/* icount: one instruction = 2^shift ns of virtual time; SysTick counts cpu_hz of it */
static double insns_of(uint32_t cycles, uint32_t cpu_hz, int shift)
{
    return (double)cycles * 1e9 / ((double)cpu_hz * (double)(1u << shift));
}

static void run_lockstep(ctx_t *c, const opts_t *o, inject_t *inj, uint32_t cpu_hz)
{
    int bad_ack = 0, bad_duty = 0, bad_tlm = 0, lost = 0, bad_time = 0;
    uint32_t max_cycles = 0, min_cycles = UINT32_MAX;
    link_actuators_t last;
    memset(&last, 0, sizeof last);
    double t0 = pil_wall_s();
    for (int k = 0; k < o->frames; k++) {
        if (k % 97 == 50) {  /* garbage without zeros: flushed as one bad frame by the next 00 */
            uint8_t junk[40];
            size_t n = 5 + rnd() % 30;
            for (size_t i = 0; i < n; i++) junk[i] = (uint8_t)(rnd() | 1u);
            send_all(c, junk, n);
            inj->garbage++;
        }
        if (k % 131 == 70) {
            send_bad_crc(c);
            inj->corrupt++;
        }
        if (k % 151 == 80) {
            c->link.tx_seq++;  /* skip one sequence number */
            inj->skipped++;
        }
        link_sensors_t s;
        memset(&s, 0, sizeof s);
        s.sim_time_us = 1000ull * (uint64_t)k + 7;
        for (int i = 0; i < 3; i++) {
            s.gyro_rad_s[i] = rndf(-5.0f, 5.0f);
            s.accel_m_s2[i] = rndf(-3.0f, 3.0f);
        }
        s.accel_m_s2[2] += 9.80665f;
        s.battery_v = rndf(10.0f, 12.6f);
        s.flags = (uint8_t)(rnd() & 3u);
        s.n_rotors = (uint8_t)(1 + rnd() % 8);
        s.n_cmd = (uint8_t)(rnd() % 5);
        for (int i = 0; i < 3; i++) {
            s.pos_m[i] = rndf(-10, 10);
            s.vel_m_s[i] = rndf(-2, 2);
        }
        s.att_q[0] = 1.0f;
        for (int i = 0; i < s.n_rotors; i++) s.rotor_rad_s[i] = rndf(-100.0f, 1200.0f);
        for (int i = 0; i < s.n_cmd; i++) s.cmd[i] = rndf(-1, 1);
        uint8_t pl[LINK_MAX_PAYLOAD];
        int len = link_pack_sensors(&s, pl, sizeof pl);
        uint16_t seq = send_frame(c, LINK_MSG_SENSORS, pl, len);
        inj->sent++;

        frame_t f;
        link_actuators_t a;
        if (wait_frame(c, LINK_MSG_ACTUATORS, 3000, &f) || link_unpack_actuators(&a, f.payload, f.len)) {
            lost++;
            printf("# no actuator frame for sensor frame %d\n", k);
            if (lost > 3) break;
            continue;
        }
        if (a.ack_seq != seq) bad_ack++;
        if (a.sim_time_us != s.sim_time_us) bad_time++;
        float coupling = s.gyro_rad_s[0] * s.accel_m_s2[2] * 0.0001f;
        int dut_ok = a.n == s.n_rotors;
        for (int i = 0; i < s.n_rotors && dut_ok; i++) {
            float d = clamp01(s.rotor_rad_s[i] * 0.001f + coupling);
            uint16_t esc = (uint16_t)((1000000u + (uint32_t)(d * 1000000.0f)) / 1000u);
            if (memcmp(&d, &a.duty[i], sizeof d) != 0 || a.esc_value[i] != esc) dut_ok = 0;
        }
        if (!dut_ok) bad_duty++;
        float gsum = s.gyro_rad_s[0] + s.gyro_rad_s[1] + s.gyro_rad_s[2];
        if (a.n_tlm != 3 || a.tlm[0] != (float)(k + 1) || memcmp(&gsum, &a.tlm[1], sizeof gsum) != 0 ||
            a.tlm[2] != 0.0f)
            bad_tlm++;
        if (k > 0) {
            if (a.loop_cycles > max_cycles) max_cycles = a.loop_cycles;
            if (a.loop_cycles < min_cycles) min_cycles = a.loop_cycles;
        }
        last = a;
    }
    double dt = pil_wall_s() - t0;
    int got = o->frames - lost;
    check(c, lost == 0, "lockstep: %d/%d actuator frames (%.0f frames/s wall)", got, o->frames,
          dt > 0 ? got / dt : 0.0);
    check(c, bad_ack == 0 && bad_time == 0, "every reply names its sensor frame (seq %d bad, sim time %d bad)",
          bad_ack, bad_time);
    check(c, bad_duty == 0, "duties bit-identical to the host's float32 recomputation (%d frames differ)", bad_duty);
    check(c, bad_tlm == 0, "telemetry: frame counter and gyro sum (%d frames differ)", bad_tlm);
    /* every injection precedes a sensor frame, so the last reply's counters have seen them all */
    const link_stats_t *r = &last.rx;
    uint32_t bad_total = r->bad_crc + r->bad_length + r->bad_type;
    check(c, r->bad_crc == inj->corrupt, "target counted %u CRC errors, %u injected", r->bad_crc, inj->corrupt);
    check(c, bad_total == inj->corrupt + inj->garbage, "target counted %u bad frames, %u injected (%u garbage runs)",
          bad_total, inj->corrupt + inj->garbage, inj->garbage);
    check(c, r->seq_gaps == inj->skipped && r->seq_repeats == 0, "target counted %u sequence gaps, %u skipped",
          r->seq_gaps, inj->skipped);
    if (got > 1) {
        printf("# echo step cost (sensor unpack .. actuator frame queued): %u..%u cycles", min_cycles, max_cycles);
        if (o->icount >= 0)
            printf(" = %.0f..%.0f instructions", insns_of(min_cycles, cpu_hz, o->icount),
                   insns_of(max_cycles, cpu_hz, o->icount));
        printf("\n");
    }
}

/* Throughput: fixed frames of ~100 bytes each way (8 rotors, position and velocity). */
static void run_rate(ctx_t *c, const opts_t *o)
{
    link_sensors_t s;
    memset(&s, 0, sizeof s);
    s.flags = LINK_SENS_POSVEL;
    s.n_rotors = 8;
    s.battery_v = 12.0f;
    s.accel_m_s2[2] = 9.80665f;
    for (int i = 0; i < 8; i++) s.rotor_rad_s[i] = 500.0f + (float)i;
    uint8_t pl[LINK_MAX_PAYLOAD], wire[LINK_MAX_WIRE];
    int len = link_pack_sensors(&s, pl, sizeof pl);
    size_t sens_wire = link_frame_encode(wire, sizeof wire, LINK_MSG_SENSORS, 0, pl, (size_t)len);
    size_t act_wire = 0;
    int got = 0;
    double t0 = pil_wall_s();
    for (int k = 0; k < o->rate_frames; k++) {
        s.sim_time_us = 1000ull * (uint64_t)k;
        len = link_pack_sensors(&s, pl, sizeof pl);
        uint16_t seq = send_frame(c, LINK_MSG_SENSORS, pl, len);
        frame_t f;
        link_actuators_t a;
        if (wait_frame(c, LINK_MSG_ACTUATORS, 3000, &f) || link_unpack_actuators(&a, f.payload, f.len)) break;
        if (a.ack_seq != seq || a.sim_time_us != s.sim_time_us) break;
        act_wire = link_frame_encode(wire, sizeof wire, f.type, f.seq, f.payload, f.len);
        got++;
    }
    double dt = pil_wall_s() - t0;
    printf("# rate: %d lockstep exchanges, %zu-byte sensor frames, %zu-byte actuator frames (wire), "
           "%.0f frames/s wall (%.1f us per exchange)\n",
           got, sens_wire, act_wire, dt > 0 ? got / dt : 0.0, got ? 1e6 * dt / got : 0.0);
    check(c, got == o->rate_frames, "rate test: %d/%d exchanges answered in order", got, o->rate_frames);
}

static void run_bench(ctx_t *c, const opts_t *o, uint32_t cpu_hz)
{
    const uint32_t iters[] = {1000, 100000};
    for (size_t i = 0; i < 2; i++) {
        link_bench_t b = {1, iters[i], 0, 0};
        uint8_t pl[32];
        send_frame(c, LINK_MSG_BENCH_REQ, pl, link_pack_bench(&b, pl, sizeof pl));
        frame_t f;
        link_bench_t r;
        if (wait_frame(c, LINK_MSG_BENCH_RESULT, 3000, &f) || link_unpack_bench(&r, f.payload, f.len)) {
            check(c, 0, "bench reply for hal_spin(%u)", iters[i]);
            continue;
        }
        double insns = insns_of(r.cycles, cpu_hz, o->icount);
        double want = 2.0 * iters[i];
        printf("# hal_spin(%u): %u SysTick cycles = %.0f instructions (expected %.0f + call overhead)\n",
               iters[i], r.cycles, insns, want);
        if (iters[i] >= 100000)
            check(c, insns >= want && insns <= want * 1.01, "icount: SysTick measures hal_spin(%u) as %.0f instructions (2n = %.0f, within 1%%)",
                  iters[i], insns, want);
    }
}

static void run_param(ctx_t *c, const char *board)
{
    link_command_t cmd = {2, 0xC0FFEE};
    uint8_t pl[16];
    send_frame(c, LINK_MSG_COMMAND, pl, link_pack_command(&cmd, pl, sizeof pl));
    frame_t f;
    link_command_t r;
    int ok = !wait_frame(c, LINK_MSG_COMMAND, 3000, &f) && !link_unpack_command(&r, f.payload, f.len) && r.id == 0x82;
    /* QEMU models flash as ROM and no flash interface: a store in flash (netduino2) must be
     * refused by the read-back check; netduinoplus2 keeps its store in RAM (its board file) */
    if (!strcmp(board, "netduinoplus2"))
        check(c, ok && (int32_t)r.arg == 0, "parameter save and load on netduinoplus2's RAM store (got %d)",
              ok ? (int)(int32_t)r.arg : 999);
    else
        check(c, ok && (int32_t)r.arg == -6, "parameter save under QEMU fails cleanly with HAL_ERR_IO (got %d)",
              ok ? (int)(int32_t)r.arg : 999);
}


/* ---- bench mode's rules (firmware/target_main.c, messages in link_frame.h) ---- */

static int bench_start_rc(ctx_t *c, const bench_cfg_t *cfg, int cut)
{
    uint8_t pl[LINK_MAX_PAYLOAD];
    int len = link_pack_bench_start(0, cfg, pl, sizeof pl);
    send_frame(c, LINK_MSG_BENCH_START, pl, len - cut);
    frame_t f;
    link_command_t r;
    if (wait_frame(c, LINK_MSG_COMMAND, 3000, &f) || link_unpack_command(&r, f.payload, f.len) ||
        r.id != LINK_BENCH_START_REPLY)
        return 999;
    return (int32_t)r.arg;
}

static int bench_in(ctx_t *c, uint32_t t_us, link_bench_log_t *m)
{
    bench_in_t in;
    memset(&in, 0, sizeof in);
    in.t_us = t_us;
    in.link_frame = 1;
    in.vbat_v = 12.0f;
    in.current_a = 1.0f;
    in.erpm[0] = 5000.0f;
    uint8_t pl[LINK_MAX_PAYLOAD];
    send_frame(c, LINK_MSG_BENCH_INPUT, pl, link_pack_bench_input(&in, 4, pl, sizeof pl));
    frame_t f;
    return wait_frame(c, LINK_MSG_BENCH_LOG, 3000, &f) || link_unpack_bench_log(m, f.payload, f.len) ? -1 : 0;
}

static uint32_t refused_count(ctx_t *c)
{
    link_bench_t q = {3, 0, 0, 0};  /* target_main.c BENCH_LINK: cycles = payloads refused */
    uint8_t pl[32];
    send_frame(c, LINK_MSG_BENCH_REQ, pl, link_pack_bench(&q, pl, sizeof pl));
    frame_t f;
    if (wait_frame(c, LINK_MSG_BENCH_RESULT, 3000, &f) || link_unpack_bench(&q, f.payload, f.len)) return 0xFFFFFFFFu;
    return q.cycles;
}

static void run_bench_mode(ctx_t *c)
{
    bench_cfg_t cfg;
    memset(&cfg, 0, sizeof cfg);
    cfg.n_rotors = 4;
    cfg.motor_mask = 0x2;
    cfg.duty_max = 1.0f;
    cfg.ramp_down_per_s = cfg.abort_ramp_per_s = 2.0f;
    cfg.link_timeout_s = 5.0f;
    bench_segment_t st = {BENCH_SEG_STEP, 0.3f, 0.0f, 10.0f, 0.0f, 0.0f, 0.0f};
    cfg.profile.seg[0] = st;
    cfg.profile.n_segments = 1;
    uint32_t refused0 = refused_count(c);
    bench_cfg_t bad = cfg;
    bad.profile.seg[0].duty = 1.5f;
    int rc = bench_start_rc(c, &bad, 0);
    check(c, rc == LINK_BENCH_REFUSED, "bench: a profile at duty 1.5 refused by bench_start (%d)", rc);
    rc = bench_start_rc(c, &cfg, 1);
    check(c, rc == LINK_ERR_LENGTH, "bench: a BENCH_START one byte short refused as a length error (%d)", rc);
    rc = bench_start_rc(c, &cfg, 0);
    check(c, rc == 0, "bench: started (%d)", rc);
    rc = bench_start_rc(c, &cfg, 0);
    check(c, rc == LINK_BENCH_REFUSED, "bench: a second start while running refused (%d)", rc);
    fc_input_t fi;
    memset(&fi, 0, sizeof fi);
    uint8_t pl[LINK_MAX_PAYLOAD];
    send_frame(c, LINK_MSG_FC_INPUT, pl, link_pack_fc_input(0, &fi, pl, sizeof pl));
    frame_t f;
    link_fc_ready_t ready;
    int ok = !wait_frame(c, LINK_MSG_FC_READY, 3000, &f) && !link_unpack_fc_ready(&ready, f.payload, f.len);
    check(c, ok && ready.rc == -103, "bench: a flight frame during the run refused (FC_READY %d)", ok ? ready.rc : 999);
    link_bench_log_t m;
    ok = bench_in(c, 1000, &m) == 0;
    check(c, ok && m.rec.state == BENCH_RUNNING && m.rec.duty == 0.3f && m.esc_value == 1300 && !m.esc_disarmed &&
              m.rec.motor_mask == 2 && m.rec.n_erpm == 1 && m.rec.erpm[0] == 0.0f,
          "bench: the input answered with duty 0.3 on ESC 2, 1300 us (state %d, %u us)", ok ? m.rec.state : -1,
          ok ? m.esc_value : 0);
    send_frame(c, LINK_MSG_BENCH_STOP, pl, 1);  /* a stop with a payload: malformed, ignored */
    ok = bench_in(c, 2000, &m) == 0;
    check(c, ok && m.rec.state == BENCH_RUNNING, "bench: a malformed BENCH_STOP changes nothing");
    send_frame(c, LINK_MSG_BENCH_STOP, pl, 0);
    int steps = 0, monotone = 1;
    float prev = 0.3f;
    uint32_t t = 3000;
    while (ok && steps < 1000) {
        ok = bench_in(c, t, &m) == 0;
        if (!ok || m.rec.state != BENCH_RAMP_DOWN) break;
        if (m.rec.duty > prev || m.rec.abort_reason != BENCH_ABORT_STOP) monotone = 0;
        prev = m.rec.duty;
        steps++;
        t += 1000;
    }
    check(c, ok && monotone && steps >= 145 && steps <= 151, "bench: the stop ramps 0.3 down at 2 /s (%d ms)", steps);
    check(c, ok && m.rec.state == BENCH_ABORTED && m.rec.abort_reason == BENCH_ABORT_STOP && m.rec.duty == 0.0f &&
              m.esc_disarmed && m.esc_value == 1000,
          "bench: ends aborted by the stop, outputs disarmed (1000 us)");
    bench_in_t late;
    memset(&late, 0, sizeof late);
    send_frame(c, LINK_MSG_BENCH_INPUT, pl, link_pack_bench_input(&late, 0, pl, sizeof pl));
    uint32_t refused = refused_count(c) - refused0;
    check(c, refused == 4, "bench: 4 payloads refused (short start, flight frame, malformed stop, late input): %u",
          refused);
}

static void run_fault(ctx_t *c, const opts_t *o)
{
    /* drive the outputs away from the disarmed value first: duties ~0.9 */
    link_sensors_t s;
    memset(&s, 0, sizeof s);
    s.n_rotors = 8;
    for (int i = 0; i < 8; i++) s.rotor_rad_s[i] = 900.0f;
    uint8_t pl[LINK_MAX_PAYLOAD];
    send_frame(c, LINK_MSG_SENSORS, pl, link_pack_sensors(&s, pl, sizeof pl));
    frame_t f;
    link_actuators_t a;
    int ok = !wait_frame(c, LINK_MSG_ACTUATORS, 3000, &f) && !link_unpack_actuators(&a, f.payload, f.len);
    check(c, ok && a.esc_value[0] == 1900, "outputs driven to 1900 us before the fault (%u)", ok ? a.esc_value[0] : 0);

    link_command_t cmd = {1, 0};
    send_frame(c, LINK_MSG_COMMAND, pl, link_pack_command(&cmd, pl, sizeof pl));
    link_fault_t flt;
    ok = !wait_frame(c, LINK_MSG_FAULT, 5000, &f) && !link_unpack_fault(&flt, f.payload, f.len);
    check(c, ok, "HardFault report received");
    if (!ok) return;
    printf("# fault: pc 0x%08x lr 0x%08x cfsr 0x%08x hfsr 0x%08x\n", flt.pc, flt.lr, flt.cfsr, flt.hfsr);
    /* CFSR.UFSR.UNDEFINSTR (bit 16), HFSR.FORCED (bit 30): PM0214 4.4.14, 4.4.16 */
    check(c, (flt.cfsr & (1u << 16)) && (flt.hfsr & (1u << 30)), "fault is an escalated UNDEFINSTR UsageFault");
    check(c, flt.pc >= 0x08000000u && flt.pc < 0x08100000u, "faulting PC is in flash");
    int all = flt.n > 0;
    for (unsigned i = 0; i < flt.n; i++)
        if (flt.esc_ccr[i] != o->disarm_ccr) all = 0;
    check(c, all, "all %u ESC compare registers at the disarmed 1000 us value (%u ticks; first %u)", flt.n,
          o->disarm_ccr, flt.n ? flt.esc_ccr[0] : 0);
    link_hello_t h;
    /* after the reset the decoder sees the target's sequence restart */
    ok = expect_hello(c, &h, 8000) == 0;
    check(c, ok && h.last_fault_pc == flt.pc, "rebooted; HELLO reports the faulting PC 0x%08x", ok ? h.last_fault_pc : 0);
}

static void usage(void)
{
    fprintf(stderr, "usage: pil_host --machine M --elf F [--frames N] [--icount SHIFT] [--fault-test CCR]\n"
                    "                [--board NAME] [--timeout S] [--log FILE] [--link usart|semihost] [--rate N]\n");
    exit(2);
}

int main(int argc, char **argv)
{
    opts_t o = {NULL, NULL, "qemu.log", NULL, 1000, -1, 0, 120, 0, 0, 0};
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!v) usage();
        if (!strcmp(a, "--machine")) o.machine = v;
        else if (!strcmp(a, "--elf")) o.elf = v;
        else if (!strcmp(a, "--frames")) o.frames = atoi(v);
        else if (!strcmp(a, "--icount")) o.icount = atoi(v);
        else if (!strcmp(a, "--fault-test")) { o.fault_test = 1; o.disarm_ccr = (uint32_t)strtoul(v, NULL, 0); }
        else if (!strcmp(a, "--board")) o.expect_board = v;
        else if (!strcmp(a, "--timeout")) o.timeout_s = atoi(v);
        else if (!strcmp(a, "--log")) o.log_path = v;
        else if (!strcmp(a, "--rate")) o.rate_frames = atoi(v);
        else if (!strcmp(a, "--link")) {
            if (!strcmp(v, "semihost")) o.semihost = 1;
            else if (!strcmp(v, "usart")) o.semihost = 0;
            else usage();
        }
        else usage();
        i++;
    }
    if (!o.machine || !o.elf) usage();
    signal(SIGPIPE, SIG_IGN);

    ctx_t c;
    memset(&c, 0, sizeof c);
    pil_link_init(&c.link);
    if (pil_link_start(&c.link, o.machine, o.elf, o.semihost, o.icount, o.log_path, o.timeout_s)) {
        check(&c, 0, "QEMU started and connected its link chardev");
        pil_link_stop(&c.link);
        printf("%d passed, %d failed\n", c.passed, c.failed);
        return 1;
    }
    link_hello_t h;
    int ok = expect_hello(&c, &h, 10000) == 0;
    check(&c, ok, "HELLO received");
    if (ok) {
        printf("# board %s, mcu %s, %u Hz, %u ESC outputs, flags 0x%x, protocol %u\n", h.board, h.mcu, h.cpu_hz,
               h.n_esc, h.board_flags, h.protocol_version);
        check(&c, h.protocol_version == LINK_PROTOCOL_VERSION, "protocol version %u", h.protocol_version);
        if (o.expect_board) check(&c, strcmp(h.board, o.expect_board) == 0, "board is %s", o.expect_board);
        check(&c, h.cpu_hz > 0, "core clock reported");
        check(&c, !!(h.board_flags & 0x8u) == o.semihost, "link is %s (HELLO board flags 0x%x)",
              o.semihost ? "semihosting file I/O" : "the USART", h.board_flags);
        inject_t inj = {0, 0, 0, 0};
        run_lockstep(&c, &o, &inj, h.cpu_hz);
        if (o.rate_frames > 0) run_rate(&c, &o);
        run_param(&c, h.board);
        run_bench_mode(&c);
        if (o.icount >= 0) run_bench(&c, &o, h.cpu_hz);
        if (o.fault_test) run_fault(&c, &o);
    }
    pil_link_stop(&c.link);
    printf("%d passed, %d failed\n", c.passed, c.failed);
    return c.failed ? 1 : 0;
}
