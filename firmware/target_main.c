/* firmware/target_main.c - the board's main(): the PIL flight loop, plus link self-tests.
 *
 * Boots the HAL and says HELLO on the link until the host speaks. Flight
 * (anyrotor pil, host_sim/cmd_pil.c): the host sends the airframe file's text
 * (AIRFRAME chunks), then FC_START; the text is parsed here by the one parser
 * (model/airframe.c) and fc_init sets up the flight stack, which then runs in
 * lockstep: every FC_INPUT frame (the sensors and commands of one period) goes
 * through fc_step, its ESC commands drive the outputs (PWM/OneShot pulses or
 * DShot frames, as the airframe says; where the board cannot run that, the
 * nearest it can) and go back in FC_OUTPUT with fc_step's cycle count, its
 * telemetry in two FC_TLM frames. The airframe text shares its buffer with
 * fc_t: it is dead once parsed.
 * Link self-tests (tests/pil/pil_host.c): every SENSORS frame is answered by an
 * ACTUATORS frame from a stand-in law the host recomputes bit for bit
 *     duty_i = rotor_i * 0.001 + gyro_x * accel_z * 0.0001
 * clamped to [0, 1]; BENCH_REQ (cost of hal_spin(n): 2n instructions; RAM use);
 * COMMANDs (fault test, parameter store round trip); HardFaults are reported
 * from the fault handler. All state lives in one struct on main's stack.
 * Bench mode (anyrotor bench --board, host_sim/bench_pil.c; messages in
 * link_frame.h): next to flight, disarmed only. BENCH_START (answered by a
 * COMMAND reply) starts firmware/bench_mode.c on the profile sent; each
 * BENCH_INPUT (the bench clock and the measured eRPM, Vcc, current) is one
 * bench_step, its duties drive the ESC outputs (the airframe's protocol once
 * FC_START set one up, else the boot PWM) and its record goes back in
 * BENCH_LOG. BENCH_STOP and silence longer than the link timeout (the target
 * then steps on its own clock) abort with the ramp-down; at the end every
 * output goes to its disarmed value. While a run is on, flight frames are
 * refused (FC_INPUT and FC_START answered by FC_READY LINK_FC_ERR_BENCH;
 * AIRFRAME and the self-test SENSORS only counted). BENCH_BOARD (anyrotor
 * bench --port) starts the same run on the board's own clock and sensors: a
 * period every 2 ms with the battery ADC and the DShot eRPM, the host's
 * BENCH_INPUT frames only keep the link alive.
 * Upload / status (anyrotor upload, status): firmware/link_service.c answers
 * STORE_* and STATUS_REQ through one hook, services(). */
#include <string.h>

#include "firmware/fc.h"
#include "firmware/link_frame.h"
#include "firmware/link_service.h"
#include "hal/include/hal.h"
#include "mixer/dshot.h"
#include "mixer/dshot_reply.h"
#include "model/airframe.h"

#define HELLO_PERIOD_US 200000u
#define ESC_RATE_HZ 400u

enum { CMD_FAULT_TEST = 1, CMD_PARAM_ROUND_TRIP = 2, CMD_REPLY = 0x80 };
enum { BENCH_SPIN = 1, BENCH_RAM = 2, BENCH_LINK = 3 };
#define LINK_FC_ERR_BENCH (-103)   /* FC_READY rc: a bench run owns the ESCs */
#define BENCH_SELF_STEP_US 1000u   /* own-clock period once the host went silent */

#define AF_TEXT_MAX 4096u   /* longest airframe text accepted (the shipped ones are < 2 KB) */

typedef struct {
    bool ready;               /* fc_init ran on a parsed airframe */
    uint32_t text_len;        /* text received so far, in order */
    union {
        struct {
            char text[AF_TEXT_MAX];  /* until FC_START parses it */
            airframe_t work;         /* the parser's work space */
        } boot;
        fc_t fc;                     /* from then on */
    } u;
    union {
        airframe_t af;           /* from the parser until fc_init and the ESC set-up have it */
        struct {
            union {
                fc_input_t in;   /* then one period's input and output */
                bench_t bench;   /* or a bench run's state (flight frames are refused meanwhile) */
            };
            fc_output_t out;
        } io;
    } v;
    hal_esc_protocol_t esc_proto;
    bool esc_on, esc_bidir;
    unsigned n_out;
} flight_t;

typedef struct {           /* a bench run; bench_t itself is in flight_t.v.io */
    bool on;                  /* a run owns the ESCs: not yet released to their disarmed value */
    bool stop;                /* BENCH_STOP arrived: the next step sees it */
    uint32_t t_in_us;         /* bench clock of the last BENCH_INPUT */
    uint32_t rx_us;           /* hal_time_us when it arrived */
    uint32_t self_us;         /* hal_time_us of the last own-clock step */
    bool board_clock;         /* BENCH_BOARD: the board's clock and sensors (bench --port) */
    bool link_seen;           /* board clock: a host frame since the last step */
} benchrun_t;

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
    flight_t fl;
    benchrun_t bench;
    link_service_t svc;       /* upload / status (firmware/link_service.c) */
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

/* strncpy(dst, src, LINK_MAX_NAME - 1) into a zeroed dst, without newlib's strncpy */
static void copy_name(char dst[LINK_MAX_NAME], const char *src)
{
    for (unsigned i = 0; i < LINK_MAX_NAME - 1u && src[i]; i++) dst[i] = src[i];
}

static void send_hello(pil_t *p)
{
    const hal_board_t *b = hal_board();
    link_hello_t h;
    memset(&h, 0, sizeof h);
    copy_name(h.board, b->name);
    copy_name(h.mcu, b->mcu);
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
    if (b.id == BENCH_RAM) hal_ram_usage(&b.arg, &b.cycles);  /* arg: static bytes, cycles: stack peak bytes */
    if (b.id == BENCH_LINK) {  /* arg: frames the decoder dropped, cycles: payloads refused */
        b.arg = p->dec.stats.bad_crc + p->dec.stats.bad_length + p->dec.stats.bad_type;
        b.cycles = p->bad_payloads;
    }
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
        if (rc == HAL_OK && len != sizeof blob) rc = HAL_ERR_IO;
        for (unsigned i = 0; rc == HAL_OK && i < 4u; i++)  /* word compare: no memcmp in the image */
            if (back[i] != blob[i]) rc = HAL_ERR_IO;
    }
    link_command_t r = {(uint8_t)(c.id | CMD_REPLY), (uint32_t)rc};
    send(p, LINK_MSG_COMMAND, link_pack_command(&r, p->payload, sizeof p->payload));
}

/* ---- the flight loop ---- */

static void on_af_chunk(pil_t *p, const link_frame_t *f)
{
    link_af_chunk_t c;
    if (link_unpack_af_chunk(&c, f->payload, f->len) != LINK_OK) {
        p->bad_payloads++;
        return;
    }
    flight_t *fl = &p->fl;
    if (c.offset == 0) fl->text_len = 0;       /* a new upload starts over */
    if (fl->ready) hal_esc_disarm();
    fl->ready = false;                          /* the text overwrites fc_t */
    if (c.offset != fl->text_len || fl->text_len + c.n > AF_TEXT_MAX) {
        fl->text_len = AF_TEXT_MAX + 1u;       /* out of order or too long: FC_START will refuse */
        return;
    }
    memcpy(fl->u.boot.text + fl->text_len, c.bytes, c.n);
    fl->text_len += c.n;
}

/* The airframe's ESC protocol at the control rate, else what this board can do. */
static int esc_setup(flight_t *fl, float dt_s)
{
    unsigned n = (unsigned)fl->v.af.n_rotors;
    if (n > hal_board()->n_esc) n = hal_board()->n_esc;
    fl->n_out = n;
    uint32_t rate = (uint32_t)(1.0f / dt_s + 0.5f);
    hal_esc_protocol_t proto = (hal_esc_protocol_t)fl->v.af.esc_protocol;
    bool bidir = fl->v.af.esc_telemetry == AF_ESC_TELEM_BIDIR && proto >= HAL_ESC_DSHOT150;
    int rc = hal_esc_config_flags(proto, rate, n, bidir ? HAL_ESC_F_BIDIR : 0u);
    int first = rc;
    if (rc != HAL_OK && bidir) {  /* no reply capture on this board: plain DShot */
        bidir = false;
        rc = hal_esc_config_flags(proto, rate, n, 0u);
    }
    if (rc != HAL_OK && proto < HAL_ESC_DSHOT150 && rate > 400u) {  /* PWM caps at 490 Hz */
        rate = 400u;
        rc = hal_esc_config(proto, rate, n);
    }
    fl->esc_proto = proto;
    fl->esc_bidir = bidir;
    fl->esc_on = rc == HAL_OK;
    return first;
}

static void on_fc_start(pil_t *p, const link_frame_t *f)
{
    flight_t *fl = &p->fl;
    link_fc_start_t st;
    link_fc_ready_t r;
    memset(&r, 0, sizeof r);
    r.fc_bytes = (uint32_t)sizeof(fc_t);
    if (link_unpack_fc_start(&st, f->payload, f->len) != LINK_OK) {
        p->bad_payloads++;
        return;
    }
    af_error_t err;
    memset(&err, 0, sizeof err);
    if (fl->ready || st.text_len != fl->text_len || st.text_len > AF_TEXT_MAX ||
        link_crc16(0xFFFF, (const uint8_t *)fl->u.boot.text, st.text_len) != st.text_crc) {
        r.rc = LINK_FC_ERR_TEXT;
    } else if (airframe_parse_work(fl->u.boot.text, st.text_len, &fl->v.af, &fl->u.boot.work, &err) != 0) {
        r.rc = 1;
        r.line = (uint32_t)err.line;
        for (unsigned i = 0; i < LINK_FC_MSG - 1u && err.msg[i]; i++) r.msg[i] = err.msg[i];  /* cut to fit */
    } else {
        int ok = fc_init(&fl->u.fc, &fl->v.af, st.dt_s) == 0;  /* text is dead from here */
        fl->ready = true;
        fl->text_len = 0;
        r.rc = ok ? LINK_FC_OK : LINK_FC_ERR_UNFLYABLE;
        r.fc_ok = (uint8_t)ok;
        r.n_rotors = (uint8_t)fl->v.af.n_rotors;
        r.esc_rc = (int8_t)esc_setup(fl, st.dt_s);
        r.esc_proto = (uint8_t)fl->esc_proto;
        memset(&fl->v.io, 0, sizeof fl->v.io);  /* the airframe is dead from here */
    }
    send(p, LINK_MSG_FC_READY, link_pack_fc_ready(&r, p->payload, sizeof p->payload));
}

static void esc_write(flight_t *fl)
{
    if (!fl->esc_on) return;
    unsigned n = fl->n_out < (unsigned)fl->v.io.out.n_rotors ? fl->n_out : (unsigned)fl->v.io.out.n_rotors;
    if (fl->esc_proto >= HAL_ESC_DSHOT150) {
        uint16_t frame[HAL_ESC_MAX];
        for (unsigned i = 0; i < n; i++) frame[i] = dshot_frame(fl->v.io.out.dshot_value[i], 0, fl->esc_bidir);
        (void)hal_esc_write_dshot(frame, n);  /* busy: the previous frame still runs; this one is skipped */
    } else {
        uint32_t ns[HAL_ESC_MAX];
        for (unsigned i = 0; i < n; i++) {
            float us = fl->v.io.out.pulse_us[i];
            ns[i] = us > 0.0f && us < 4.0e6f ? (uint32_t)(us * 1000.0f + 0.5f) : 0u;  /* 0 clamps to the minimum */
        }
        (void)hal_esc_write_pulse_ns(ns, n);
    }
}

static void fc_ready_reply(pil_t *p, int32_t rc)
{
    link_fc_ready_t r;
    memset(&r, 0, sizeof r);
    r.rc = rc;
    send(p, LINK_MSG_FC_READY, link_pack_fc_ready(&r, p->payload, sizeof p->payload));
}

static void on_fc_input(pil_t *p, const link_frame_t *f)
{
    flight_t *fl = &p->fl;
    uint32_t step;
    if (link_unpack_fc_input(&step, &fl->v.io.in, f->payload, f->len) != LINK_OK) {
        p->bad_payloads++;
        return;
    }
    if (!fl->ready) {
        fc_ready_reply(p, LINK_FC_ERR_NOT_READY);
        return;
    }
    uint32_t t0 = hal_cycles();
    fc_step(&fl->u.fc, &fl->v.io.in, &fl->v.io.out);
    uint32_t cycles = hal_cycles() - t0;
    esc_write(fl);
    p->frames_handled++;
    send(p, LINK_MSG_FC_OUTPUT, link_pack_fc_output(step, cycles, &fl->v.io.out, p->payload, sizeof p->payload));
    send(p, LINK_MSG_FC_TLM, link_pack_fc_tlm(step, 0, &fl->v.io.out.tlm, p->payload, sizeof p->payload));
    send(p, LINK_MSG_FC_TLM, link_pack_fc_tlm(step, 1, &fl->v.io.out.tlm, p->payload, sizeof p->payload));
}

/* ---- bench mode ---- */

static bool flight_armed(const flight_t *fl)
{
    return fl->ready && fs_is_armed(fl->u.fc.fs.state);
}

/* not inlined: its 480-byte cfg must not join main's frame, which is under
 * fc_step's at the stack peak */
__attribute__((noinline)) static void on_bench_start(pil_t *p, const link_frame_t *f)
{
    benchrun_t *br = &p->bench;
    bench_cfg_t cfg;
    uint32_t t_us;
    int rc = link_unpack_bench_start(&t_us, &cfg, f->payload, f->len);
    bool board = f->type == LINK_MSG_BENCH_BOARD;  /* bench --port: our clock, not the host's */
    if (rc == LINK_OK && board) t_us = hal_time_us();
    if (rc != LINK_OK) p->bad_payloads++;
    else if (br->on || bench_start(&p->fl.v.io.bench, &cfg, t_us, flight_armed(&p->fl)) != 0) rc = LINK_BENCH_REFUSED;
    if (rc == LINK_OK) {
        br->on = true;
        br->stop = false;
        br->board_clock = board;
        br->link_seen = true;
        br->t_in_us = t_us;
        br->rx_us = br->self_us = hal_time_us();
    }
    link_command_t r = {LINK_BENCH_START_REPLY, (uint32_t)rc};
    send(p, LINK_MSG_COMMAND, link_pack_command(&r, p->payload, sizeof p->payload));
}

/* One bench period: bench_step, the ESC outputs, the BENCH_LOG frame. */
static void bench_period(pil_t *p, bench_in_t *in)
{
    benchrun_t *br = &p->bench;
    flight_t *fl = &p->fl;
    bench_t *b = &fl->v.io.bench;
    in->stop_cmd = br->stop;
    in->armed = flight_armed(fl);
    float duty[AR_MAX_ROTORS];
    bench_record_t rec;
    bench_step(b, in, duty, &rec);
    bool active = bench_active(b);
    fc_output_t *o = &fl->v.io.out;  /* the flight path's output buffer and writer */
    o->n_rotors = b->cfg.n_rotors;
    for (int i = 0; i < o->n_rotors; i++) {
        int run = active && duty[i] > 0.0f;
        if (fl->ready) {
            mixer_esc_value(&fl->u.fc.mix, duty[i], run, &o->dshot_value[i], &o->pulse_us[i]);
        } else {  /* boot PWM, 1000-2000 us */
            o->dshot_value[i] = 0;
            o->pulse_us[i] = 1000.0f + 1000.0f * duty[i];
        }
    }
    unsigned first = 0;  /* the lowest driven ESC reports the value sent */
    while (first + 1u < (unsigned)o->n_rotors && !(b->cfg.motor_mask & (1u << first))) first++;
    link_bench_log_t m;
    m.rec = rec;
    m.esc_disarmed = !active;
    if (active) esc_write(fl);
    else {
        hal_esc_disarm();  /* the run is over: every output to its disarmed value */
        br->on = false;
    }
    m.esc_value = fl->esc_proto >= HAL_ESC_DSHOT150 ? o->dshot_value[first] : (uint16_t)(o->pulse_us[first] + 0.5f);
    send(p, LINK_MSG_BENCH_LOG, link_pack_bench_log(&m, p->payload, sizeof p->payload));
}

static void on_bench_input(pil_t *p, const link_frame_t *f)
{
    benchrun_t *br = &p->bench;
    bench_in_t in;
    unsigned n;
    if (!br->on || link_unpack_bench_input(&in, &n, f->payload, f->len) != LINK_OK) {
        p->bad_payloads++;
        return;
    }
    if (br->board_clock) {  /* the host only keeps the link alive */
        br->link_seen = true;
        return;
    }
    br->t_in_us = in.t_us;
    br->rx_us = br->self_us = hal_time_us();
    bench_period(p, &in);
}

/* The host went silent for longer than the link timeout: step on our own
 * clock, nothing measured and no link frame, so the run aborts and ramps down. */
static void bench_board_step(pil_t *p);

static void bench_watch(pil_t *p)
{
    benchrun_t *br = &p->bench;
    uint32_t now = hal_time_us();
    if (br->on && br->board_clock) {
        bench_board_step(p);
        return;
    }
    if (!br->on || (float)(now - br->rx_us) * 1e-6f <= p->fl.v.io.bench.cfg.link_timeout_s ||
        now - br->self_us < BENCH_SELF_STEP_US)
        return;
    br->self_us = now;
    bench_in_t in;
    memset(&in, 0, sizeof in);
    in.t_us = br->t_in_us + (now - br->rx_us);
    in.vbat_v = in.current_a = __builtin_nanf("");
    for (unsigned i = 0; i < AR_MAX_ROTORS; i++) in.erpm[i] = -1.0f;
    bench_period(p, &in);
}

/* ---- upload / status (firmware/link_service.c): a frame it answers is done ---- */

static bool services(pil_t *p, const link_frame_t *f)
{
    if (f->type < LINK_MSG_STORE_CHUNK || f->type > LINK_MSG_STATUS) return false;
    link_service_state_t st;
    memset(&st, 0, sizeof st);
    st.battery_v = st.current_a = __builtin_nanf("");
    st.esc_ok = p->fl.esc_on;
    st.busy = flight_armed(&p->fl) || p->bench.on;
    st.fs_state = p->fl.ready ? (uint8_t)p->fl.u.fc.fs.state : 0u;
    if (!p->svc.inited) link_service_init(&p->svc);
    uint8_t type = 0;
    int n = link_service_handle(&p->svc, f, &st, &type, p->payload, sizeof p->payload);
    if (n >= 0) send(p, type, n);
    else p->bad_payloads++;
    return true;
}

/* Board clock (bench --port): a period every LINK_BENCH_BOARD_PERIOD_US with the
 * board's own battery reading and bidirectional-DShot eRPM (NaN where absent). */
static void bench_board_step(pil_t *p)
{
    benchrun_t *br = &p->bench;
    uint32_t now = hal_time_us();
    if (now - br->self_us < LINK_BENCH_BOARD_PERIOD_US) return;
    br->self_us = now;
    bench_in_t in;
    memset(&in, 0, sizeof in);
    in.t_us = now;
    in.link_frame = br->link_seen;
    br->link_seen = false;
    in.vbat_v = hal_battery_v();
    in.current_a = __builtin_nanf("");  /* no current sensor in the HAL yet */
    for (unsigned i = 0; i < AR_MAX_ROTORS; i++) {
        in.erpm[i] = __builtin_nanf("");
        hal_dshot_edges_t e;
        dshot_reply_t r;
        if (p->fl.esc_bidir && i < p->fl.n_out && hal_esc_read_dshot_edges(i, &e) == HAL_OK &&
            dshot_reply_decode_edges(e.edge_ticks, e.n_edges, e.bit_ticks, 0, &r, NULL) == DSHOT_REPLY_OK &&
            r.kind == DSHOT_REPLY_ERPM)
            in.erpm[i] = r.erpm;
    }
    bench_period(p, &in);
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
    p.fl.n_out = hal_board()->n_esc;  /* boot PWM: what the bench drives until FC_START sets up the airframe's */
    p.fl.esc_on = hal_esc_config(HAL_ESC_PWM, ESC_RATE_HZ, p.fl.n_out) == HAL_OK;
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
            if (services(&p, &f)) continue;  /* issue 13: anyrotor upload / status */
            if (p.bench.on && (f.type == LINK_MSG_FC_INPUT || f.type == LINK_MSG_AIRFRAME ||
                               f.type == LINK_MSG_FC_START || f.type == LINK_MSG_SENSORS)) {
                p.bad_payloads++;  /* the bench owns the ESCs and the output buffer */
                if (f.type == LINK_MSG_FC_INPUT || f.type == LINK_MSG_FC_START) fc_ready_reply(&p, LINK_FC_ERR_BENCH);
            }
            else if (f.type == LINK_MSG_BENCH_INPUT) on_bench_input(&p, &f);
            else if (f.type == LINK_MSG_BENCH_START || f.type == LINK_MSG_BENCH_BOARD) on_bench_start(&p, &f);
            else if (f.type == LINK_MSG_BENCH_STOP) {
                if (link_unpack_bench_stop(f.payload, f.len) == LINK_OK && p.bench.on) p.bench.stop = p.bench.link_seen = true;
                else p.bad_payloads++;
            }
            else if (f.type == LINK_MSG_SENSORS) on_sensors(&p, &f);
            else if (f.type == LINK_MSG_BENCH_REQ) on_bench(&p, &f);
            else if (f.type == LINK_MSG_COMMAND) on_command(&p, &f);
            else if (f.type == LINK_MSG_FC_INPUT) on_fc_input(&p, &f);
            else if (f.type == LINK_MSG_AIRFRAME) on_af_chunk(&p, &f);
            else if (f.type == LINK_MSG_FC_START) on_fc_start(&p, &f);
        }
        if (!p.host_spoke && hal_time_us() - p.last_hello_us > HELLO_PERIOD_US) {
            send_hello(&p);
            p.last_hello_us = hal_time_us();
        }
        bench_watch(&p);
        hal_watchdog_kick();
        if (n == 0) hal_idle();
    }
}
