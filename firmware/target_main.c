/* firmware/target_main.c - the board's main(): link echo for the first PIL milestone.
 *
 * Boots the HAL, says HELLO on the link until the host speaks, then answers
 * every sensor frame with an actuator frame in lockstep. The "control law" is
 * a stand-in the host can recompute bit for bit (float32, no contraction):
 *     duty_i = rotor_i * 0.001 + gyro_x * accel_z * 0.0001
 * clamped to [0, 1] and sent to the ESC outputs as PWM. It will be replaced
 * by fc_step(). Also serves BENCH_REQ (cost of hal_spin(n): 2n instructions),
 * COMMANDs (fault test, parameter store round trip) and reports HardFaults
 * from the fault handler. State lives in one struct on main's stack. */
#include <string.h>

#include "firmware/link_frame.h"
#include "hal/include/hal.h"

#define HELLO_PERIOD_US 200000u
#define ESC_RATE_HZ 400u

enum { CMD_FAULT_TEST = 1, CMD_PARAM_ROUND_TRIP = 2, CMD_REPLY = 0x80 };
enum { BENCH_SPIN = 1 };

typedef struct {
    link_decoder_t dec;
    uint16_t tx_seq;
    uint32_t frames_handled;
    uint32_t bad_payloads;
    uint32_t last_cycles;     /* cost of the previous sensor -> actuator step */
    bool host_spoke;
    uint32_t last_hello_us;
    uint8_t wire[LINK_MAX_WIRE];
    uint8_t payload[LINK_MAX_PAYLOAD];
} pil_t;

static void send(pil_t *p, uint8_t type, int len)
{
    if (len < 0) return;
    size_t n = link_frame_encode(p->wire, sizeof p->wire, type, p->tx_seq++, p->payload, (size_t)len);
    size_t off = 0;
    /* the queue drains under interrupts; wait (bounded) if it is full */
    for (uint32_t tries = 0; off < n && tries < 100000u; tries++) {
        off += hal_link_write(p->wire + off, n - off);
        if (off < n) hal_idle();
    }
}

static void send_hello(pil_t *p)
{
    const hal_board_t *b = hal_board();
    link_hello_t h;
    memset(&h, 0, sizeof h);
    strncpy(h.board, b->name, LINK_MAX_NAME - 1);
    strncpy(h.mcu, b->mcu, LINK_MAX_NAME - 1);
    h.cpu_hz = b->cpu_hz;
    h.protocol_version = LINK_PROTOCOL_VERSION;
    h.n_esc = b->n_esc;
    h.board_flags = (uint16_t)b->flags;
    h.last_fault_pc = hal_last_fault_pc();
    send(p, LINK_MSG_HELLO, link_pack_hello(&h, p->payload, sizeof p->payload));
}

static float clamp01(float x)
{
    return x < 0.0f ? 0.0f : (x > 1.0f ? 1.0f : x);
}

static void on_sensors(pil_t *p, const link_frame_t *f)
{
    uint32_t t0 = hal_cycles();
    link_sensors_t s;
    if (link_unpack_sensors(&s, f->payload, f->len) != LINK_OK) {
        p->bad_payloads++;
        return;
    }
    p->frames_handled++;
    link_actuators_t a;
    memset(&a, 0, sizeof a);
    a.sim_time_us = s.sim_time_us;
    a.ack_seq = f->seq;
    a.n = s.n_rotors;
    a.status = 0;
    uint32_t pulse_ns[LINK_MAX_ROTORS];
    float coupling = s.gyro_rad_s[0] * s.accel_m_s2[2] * 0.0001f;
    for (unsigned i = 0; i < a.n; i++) {
        a.duty[i] = clamp01(s.rotor_rad_s[i] * 0.001f + coupling);
        pulse_ns[i] = 1000000u + (uint32_t)(a.duty[i] * 1000000.0f);
        a.esc_value[i] = (uint16_t)(pulse_ns[i] / 1000u);
    }
    unsigned n_out = a.n < hal_board()->n_esc ? a.n : hal_board()->n_esc;
    (void)hal_esc_write_pulse_ns(pulse_ns, n_out);
    a.loop_cycles = p->last_cycles;
    a.rx = p->dec.stats;
    a.n_tlm = 3;
    a.tlm[0] = (float)p->frames_handled;
    a.tlm[1] = s.gyro_rad_s[0] + s.gyro_rad_s[1] + s.gyro_rad_s[2];
    a.tlm[2] = (float)p->bad_payloads;
    send(p, LINK_MSG_ACTUATORS, link_pack_actuators(&a, p->payload, sizeof p->payload));
    p->last_cycles = hal_cycles() - t0;
}

static void on_bench(pil_t *p, const link_frame_t *f)
{
    link_bench_t b;
    if (link_unpack_bench(&b, f->payload, f->len) != LINK_OK) {
        p->bad_payloads++;
        return;
    }
    uint32_t t0 = hal_cycles(), t1 = t0;
    if (b.id == BENCH_SPIN) {
        hal_spin(b.arg);
        t1 = hal_cycles();
    }
    b.cycles = t1 - t0;
    b.cpu_hz = hal_board()->cpu_hz;
    send(p, LINK_MSG_BENCH_RESULT, link_pack_bench(&b, p->payload, sizeof p->payload));
}

static void on_command(pil_t *p, const link_frame_t *f)
{
    link_command_t c;
    if (link_unpack_command(&c, f->payload, f->len) != LINK_OK) {
        p->bad_payloads++;
        return;
    }
    int rc = HAL_ERR_UNSUPPORTED;
    if (c.id == CMD_FAULT_TEST) {
        rc = hal_fault_test();  /* does not return on the target */
    } else if (c.id == CMD_PARAM_ROUND_TRIP) {
        uint32_t blob[4] = {c.arg, ~c.arg, c.arg * 3u, 0x5A5A5A5Au}, back[4];
        size_t len = 0;
        rc = hal_param_save(blob, sizeof blob);
        if (rc == HAL_OK) rc = hal_param_load(back, sizeof back, &len);
        if (rc == HAL_OK && (len != sizeof blob || memcmp(back, blob, sizeof blob) != 0)) rc = HAL_ERR_IO;
    }
    link_command_t r = {(uint8_t)(c.id | CMD_REPLY), (uint32_t)rc};
    send(p, LINK_MSG_COMMAND, link_pack_command(&r, p->payload, sizeof p->payload));
}

/* Runs inside the HardFault handler, outputs already disarmed: polled I/O only. */
void hal_fault_hook(const hal_fault_t *f)
{
    link_fault_t m;
    memset(&m, 0, sizeof m);
    m.pc = f->pc;
    m.lr = f->lr;
    m.cfsr = f->cfsr;
    m.hfsr = f->hfsr;
    m.n = f->n_esc > LINK_MAX_ROTORS ? LINK_MAX_ROTORS : f->n_esc;
    for (unsigned i = 0; i < m.n; i++) m.esc_ccr[i] = f->esc_ccr[i];
    uint8_t payload[LINK_MAX_PAYLOAD], wire[LINK_MAX_WIRE];
    int len = link_pack_fault(&m, payload, sizeof payload);
    if (len < 0) return;
    size_t n = link_frame_encode(wire, sizeof wire, LINK_MSG_FAULT, 0xFFFF, payload, (size_t)len);
    hal_link_write_polled(wire, n);
}

int main(void)
{
    (void)hal_init();  /* a missing IMU is reported by hal_imu_read; the link still runs */
    pil_t p;
    memset(&p, 0, sizeof p);
    link_decoder_init(&p.dec);
    (void)hal_esc_config(HAL_ESC_PWM, ESC_RATE_HZ, hal_board()->n_esc);
    hal_watchdog_start(500);
    send_hello(&p);
    p.last_hello_us = hal_time_us();
    for (;;) {
        uint8_t in[64];
        size_t n = hal_link_read(in, sizeof in);
        for (size_t i = 0; i < n; i++) {
            link_frame_t f;
            if (!link_decoder_feed(&p.dec, in[i], &f)) continue;
            p.host_spoke = true;
            if (f.type == LINK_MSG_SENSORS) on_sensors(&p, &f);
            else if (f.type == LINK_MSG_BENCH_REQ) on_bench(&p, &f);
            else if (f.type == LINK_MSG_COMMAND) on_command(&p, &f);
        }
        if (!p.host_spoke && hal_time_us() - p.last_hello_us > HELLO_PERIOD_US) {
            send_hello(&p);
            p.last_hello_us = hal_time_us();
        }
        hal_watchdog_kick();
        if (n == 0) hal_idle();
    }
}
