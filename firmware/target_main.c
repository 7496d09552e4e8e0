/* firmware/target_main.c - the board's main(): the standalone flight loop, HITL,
 * the PIL lockstep, plus link self-tests.
 *
 * Boot: the HAL, then the airframe and its loop rate from the parameter store
 * (firmware/link_service.h: what anyrotor upload stored; the rate in its
 * settings area, firmware/settings.h), or when it holds none, the airframe
 * built into the image (firmware.mk AIRFRAME=, else the board file's default)
 * at 1 kHz; the one parser, loop_init (fc_init and the loop body's filters),
 * the ESC outputs set up for the airframe's protocol (nothing sent before;
 * disarmed values from the first period). Then the standalone loop
 * (firmware/loop_sched.h): each new IMU sample starts a period, the driver's
 * data-ready where it reports HAL_ERR_NODATA between samples, else a timer at
 * the loop rate; the period reads the IMU, battery and bidirectional-DShot
 * eRPM, runs the loop body (firmware/loop.h loop_step: filters, command
 * selection, fc_step) and writes the ESC outputs; the link is served after
 * the period's outputs, never before, and what went late is counted
 * (overruns, missed, late; LOOP_STATUS, STATUS). The watchdog is kicked once
 * per completed period; a hung loop resets into disarmed outputs. Nothing
 * arms without a command source's arm edge (the RC receiver and MAVLink on
 * their UARTs, see radio_t; the link's FC_CMD frames) and fc_step's checks. The status LED: disarmed = a 50 ms flash every second, armed = on,
 * failsafe (hold/land) = 4 Hz blink, fault (no flyable airframe, IMU error,
 * a HardFault before this boot) = 10 Hz blink. COMMAND SET_LOOP_RATE stores
 * a new rate with the stored airframe (disarmed only) and restarts the loop;
 * a successful upload is flown at once.
 * HITL (anyrotor hitl, host_sim/cmd_hitl.c; link_frame.h): HITL_START, refused
 * while armed, (re)starts the flight stack on the airframe the host sent or
 * on the board's own, at the rate it names, the loop body turning samples
 * with the board's IMU mounting; each HITL_SAMPLE then is one period of the
 * same loop on the host's readings (sensor frame, board units), answered like
 * FC_INPUT. ESC outputs stay disarmed unless LINK_HITL_F_ESC. Silence longer
 * than LINK_HITL_TIMEOUT_MS disarms the outputs and ends HITL; a reset too.
 * Parameter saves are refused while armed (a sector erase stalls the F405 up
 * to 2 s). A link self-test frame (SENSORS) or a host-clocked bench run takes
 * the board out of the flight loop: boot PWM outputs, no airframe, until a
 * reset or an upload.
 * PIL flight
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
#include "firmware/imu_mount.h"
#include "firmware/loop.h"
#include "firmware/loop_sched.h"
#include "firmware/settings.h"
#include "firmware/link_service.h"
#include "firmware/mavlink/mav_vehicle.h"
#include "firmware/rc/rc_rx.h"
#include "hal/include/hal.h"
#include "mixer/dshot.h"
#include "mixer/dshot_reply.h"
#include "model/airframe.h"

/* the airframe text built into the image (hal/stm32f4/airframe_default.S) */
extern const char fw_default_airframe[], fw_default_airframe_end[];

#define HELLO_PERIOD_US 200000u
#define ESC_RATE_HZ 400u

enum { CMD_FAULT_TEST = 1, CMD_PARAM_ROUND_TRIP = 2, CMD_REPLY = 0x80 };
enum { BENCH_SPIN = 1, BENCH_RAM = 2, BENCH_LINK = 3 };
#define LINK_FC_ERR_BENCH LINK_FC_ERR_BENCH_ON  /* FC_READY rc: a bench run owns the ESCs */
#define BENCH_SELF_STEP_US 1000u   /* own-clock period once the host went silent */

#define AF_TEXT_MAX 4096u   /* longest airframe text accepted (the shipped ones are < 2.5 KB) */

enum { LED_DISARMED = 0, LED_ARMED = 1, LED_FAILSAFE = 2, LED_FAULT = 3 };

typedef struct {
    bool ready;               /* fc_init ran on a parsed airframe */
    uint32_t text_len;        /* text received so far, in order */
    union {
        struct {
            char text[AF_TEXT_MAX];  /* until FC_START parses it */
            airframe_t work;         /* the parser's work space */
        } boot;
        loop_t loop;                 /* from then on: the loop body, loop.fc the flight stack */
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

typedef struct {           /* the flight loop around the flight stack */
    uint8_t mode;             /* link_loop_mode_t */
    uint8_t af_source;        /* link_af_source_t of the airframe flying */
    uint8_t hitl_flags;       /* LINK_HITL_F_* of the HITL session */
    uint8_t led;
    int8_t imu_rc;
    bool imu_paced;           /* the IMU driver said NODATA: its data-ready paces the loop */
    uint16_t rate_hz;         /* loop rate in use */
    uint32_t period_us;
    uint32_t next_us;         /* timer pacing: the next period's virtual data-ready */
    uint32_t t_sample;        /* this period's data-ready (the IMU's, or the timer's) */
    uint32_t hitl_rx_us;      /* arrival of the last HITL_SAMPLE */
    uint32_t param_refused;
    uint32_t cycles_max;      /* the longest period's work, core cycles */
    char af_name[LINK_MAX_NAME];
    loop_sched_t sched;       /* when periods run, and what went wrong (firmware/loop_sched.h) */
    loop_sample_t smp;        /* this period's readings */
    fc_cmd_t cmd;             /* HITL: the command frame of the sample */
    hal_imu_sample_t imu;
    dshot_reply_stats_t reply_stats;
} board_loop_t;

typedef struct {           /* a bench run; bench_t itself is in flight_t.v.io */
    bool on;                  /* a run owns the ESCs: not yet released to their disarmed value */
    bool stop;                /* BENCH_STOP arrived: the next step sees it */
    uint32_t t_in_us;         /* bench clock of the last BENCH_INPUT */
    uint32_t rx_us;           /* hal_time_us when it arrived */
    uint32_t self_us;         /* hal_time_us of the last own-clock step */
    bool board_clock;         /* BENCH_BOARD: the board's clock and sensors (bench --port) */
    bool link_seen;           /* board clock: a host frame since the last step */
} benchrun_t;

/* The pilot's radio and the ground station on their own UARTs (hal_uart_*,
 * the board file names them): the RC receiver's bytes with their arrival
 * times into the loop body (loop_rx_rc), its CRSF telemetry back every 20 ms;
 * MAVLink both ways (loop_rx_mav, loop_tx_mav). The standalone loop takes
 * both as command sources. In HITL the host's link carries the commands, so
 * a HITL run stays bit-identical to SITL: the receiver is detached and the
 * MAVLink vehicle watch-only (a ground station sees the HITL flight, its
 * commands are answered, not flown). PIL lockstep: the host runs the loop
 * body, both UARTs are read and dropped. Protocol and bauds are the board file's defaults (stored
 * settings come later). The MAVLink parameters edit the link service's
 * parser output (svc.af, free outside a commit: the flight stack's own
 * airframe copy is dead once fc_init ran); flight_setup refreshes it. */
/* off the control path: optimised for size (GCC: cold = -Os for the function) */
#define COLD __attribute__((cold))
#define RC_TLM_PERIOD_US 20000u
#define MAV_PEND 64u
typedef struct {
    bool rc_open, mav_open;
    uint8_t rc_proto;         /* rc_protocol_t */
    uint8_t mav_pend_len, mav_pend_off; /* MAVLink bytes taken from the vehicle, not yet in the UART */
    uint32_t tlm_next_us;     /* CRSF telemetry slot */
    uint32_t rc_bytes, mav_bytes;
    uint8_t mav_pend[MAV_PEND];
    rc_rx_t rx;
    crsf_tlm_t tlm;
    mav_vehicle_t mav;
} radio_t;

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
    board_loop_t lp;
    link_service_t svc;       /* upload / status (firmware/link_service.c) */
    radio_t radio;            /* RC receiver and MAVLink on their UARTs */
} pil_t;

static void send_loop_status(pil_t *p);
static void radio_attach(pil_t *p, float dt_s);
static uint8_t own_airframe(pil_t *p, const char **text, size_t *len, uint16_t *rate_hz);
static void flight_boot(pil_t *p);
static void flight_release(pil_t *p);

static bool flight_armed(const flight_t *fl)
{
    return fl->ready && fs_is_armed(fl->u.loop.fc.fs.state);
}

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
COLD static void copy_name(char dst[LINK_MAX_NAME], const char *src)
{
    for (unsigned i = 0; i < LINK_MAX_NAME - 1u && src[i]; i++) dst[i] = src[i];
}

COLD static void send_hello(pil_t *p)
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

COLD static void on_sensors(pil_t *p, const link_frame_t *f)
{
    uint32_t t0 = hal_cycles();
    link_sensors_t s;
    if (link_unpack_sensors(&s, f->payload, f->len) != LINK_OK) {
        p->bad_payloads++;
        return;
    }
    p->frames_handled++;
    flight_release(p);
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

COLD static void on_bench(pil_t *p, const link_frame_t *f)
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

/* Store a new loop rate with the stored airframe (anyrotor upload first), then
 * restart the flight loop from the store. Disarmed only: the sector erase
 * stalls the CPU for up to 2 s. */
COLD __attribute__((noinline)) static int set_loop_rate(pil_t *p, uint32_t hz)
{
    if (!settings_rate_ok(hz)) return HAL_ERR_ARG;
    if (flight_armed(&p->fl) || p->bench.on) {
        p->lp.param_refused++;
        return HAL_ERR_BUSY;
    }
    const char *text;
    size_t len;
    uint16_t old;
    if (own_airframe(p, &text, &len, &old) != LINK_AF_STORED) {  /* the flight stack stops here */
        flight_boot(p);
        return HAL_ERR_NODATA;
    }
    uint8_t *b = p->svc.blob;
    size_t off = LINK_STORE_HEADER_BYTES + len;
    int rc = HAL_ERR_ARG;
    if (off + SETTINGS_AREA_BYTES <= sizeof p->svc.blob && off + SETTINGS_AREA_BYTES <= HAL_PARAM_MAX_BYTES &&
        settings_put(b + off, SETTINGS_AREA_BYTES, hz) == SETTINGS_AREA_BYTES) {
        b[10] = (uint8_t)SETTINGS_AREA_BYTES;  /* settings_len */
        b[11] = 0;
        rc = hal_param_save(b, off + SETTINGS_AREA_BYTES);
    }
    if (rc != HAL_OK) link_service_init(&p->svc);  /* the store still holds what it held */
    flight_boot(p);
    return rc;
}

COLD static void on_command(pil_t *p, const link_frame_t *f)
{
    link_command_t c;
    if (link_unpack_command(&c, f->payload, f->len) != LINK_OK) {
        p->bad_payloads++;
        return;
    }
    int rc = HAL_ERR_UNSUPPORTED;
    if (c.id == CMD_FAULT_TEST) {
        rc = hal_fault_test();  /* does not return on the target */
    } else if (c.id == CMD_PARAM_ROUND_TRIP && flight_armed(&p->fl)) {
        rc = HAL_ERR_BUSY;  /* a sector erase would stall the loop for up to 2 s */
        p->lp.param_refused++;
    } else if (c.id == LINK_CMD_LOOP_STATUS) {
        send_loop_status(p);
        return;
    } else if (c.id == LINK_CMD_SET_LOOP_RATE) {
        rc = set_loop_rate(p, c.arg);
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

COLD static void on_af_chunk(pil_t *p, const link_frame_t *f)
{
    link_af_chunk_t c;
    if (link_unpack_af_chunk(&c, f->payload, f->len) != LINK_OK) {
        p->bad_payloads++;
        return;
    }
    flight_t *fl = &p->fl;
    if (c.offset == 0) fl->text_len = 0;       /* a new upload starts over */
    if (fl->ready && fs_is_armed(fl->u.loop.fc.fs.state)) {
        p->bad_payloads++;                      /* never replace the airframe of a flying vehicle */
        return;
    }
    if (fl->ready) hal_esc_disarm();
    fl->ready = false;                          /* the text overwrites fc_t */
    p->lp.mode = LINK_LOOP_IDLE;
    if (c.offset != fl->text_len || fl->text_len + c.n > AF_TEXT_MAX) {
        fl->text_len = AF_TEXT_MAX + 1u;       /* out of order or too long: FC_START will refuse */
        return;
    }
    memcpy(fl->u.boot.text + fl->text_len, c.bytes, c.n);
    fl->text_len += c.n;
}

/* The airframe's ESC protocol at the control rate, else what this board can do. */
COLD static int esc_setup(flight_t *fl, float dt_s)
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

/* The RC and MAVLink UARTs at the board's defaults (once, at boot). */
COLD static void radio_open(pil_t *p)
{
    radio_t *r = &p->radio;
    const hal_board_t *b = hal_board();
    bool sbus = b->rc_sbus != 0;
    r->rc_proto = sbus ? RC_PROTO_SBUS : RC_PROTO_CRSF;
    r->rc_open = (b->uart_wired & (1u << HAL_UART_RC)) &&
                 hal_uart_config(HAL_UART_RC, sbus ? HAL_SBUS_BAUD : HAL_CRSF_BAUD,
                                 sbus ? HAL_UART_F_8E2 | HAL_UART_F_INVERTED : 0u) == HAL_OK;
    r->mav_open = (b->uart_wired & (1u << HAL_UART_MAV)) && b->mav_baud &&
                  hal_uart_config(HAL_UART_MAV, b->mav_baud, 0u) == HAL_OK;
    mav_vehicle_init(&r->mav, NULL);
}

/* A new flight stack (after loop_init, before the airframe struct dies): the
 * receiver and the vehicle attached to it, fresh receiver state. */
COLD static void radio_attach(pil_t *p, float dt_s)
{
    radio_t *r = &p->radio;
    flight_t *fl = &p->fl;
    (void)rc_rx_init(&r->rx, (rc_protocol_t)r->rc_proto, NULL, dt_s);
    crsf_tlm_init(&r->tlm, 0.0f);
    if (r->rc_open) loop_attach_rc(&fl->u.loop, &r->rx, r->rc_proto == RC_PROTO_CRSF ? &r->tlm : NULL);
    p->svc.af = fl->v.af;
    if (r->mav_open) loop_attach_mav(&fl->u.loop, &r->mav, &p->svc.af, &fl->v.io.out);
    r->mav.watch_only = 0;
    r->mav_pend_len = r->mav_pend_off = 0;
}

/* Between periods: the UARTs' bytes into the loop body, its answers out.
 * Outside the standalone loop the bytes are read and dropped (the loop body
 * is not running, or not theirs: HITL, PIL). */
COLD static void radio_io(pil_t *p)
{
    radio_t *r = &p->radio;
    flight_t *fl = &p->fl;
    bool on = fl->ready && p->lp.mode == LINK_LOOP_STANDALONE && !p->bench.on;
    bool mav_on = on || (fl->ready && p->lp.mode == LINK_LOOP_HITL);  /* watch-only there */
    uint8_t b[32];
    uint32_t t0;
    size_t n;
    const uint32_t rc_us = (hal_uart_byte_ns(HAL_UART_RC) + 500u) / 1000u;
    while ((n = hal_uart_rx(HAL_UART_RC, b, sizeof b, &t0)) > 0) {  /* runs of back-to-back bytes */
        r->rc_bytes += (uint32_t)n;
        if (on) loop_rx_rc(&fl->u.loop, b, n, t0, rc_us);
    }
    while ((n = hal_uart_rx(HAL_UART_MAV, b, sizeof b, &t0)) > 0) {
        r->mav_bytes += (uint32_t)n;
        if (mav_on) loop_rx_mav(&fl->u.loop, b, n, hal_time_us());
    }
    if (!mav_on) return;
    loop_t *lp = &fl->u.loop;
    for (int k = 0; k < 8 && r->mav_open; k++) {  /* the UART's ring holds 4 of these at most */
        if (r->mav_pend_off == r->mav_pend_len) {
            r->mav_pend_off = 0;
            r->mav_pend_len = (uint8_t)loop_tx_mav(lp, r->mav_pend, MAV_PEND);
            if (!r->mav_pend_len) break;
        }
        size_t w = hal_uart_tx(HAL_UART_MAV, r->mav_pend + r->mav_pend_off, (size_t)(r->mav_pend_len - r->mav_pend_off));
        r->mav_pend_off = (uint8_t)(r->mav_pend_off + w);
        if (r->mav_pend_off < r->mav_pend_len) break;  /* the ring is full: the rest next time */
    }
    uint32_t now = hal_time_us();
    if (on && r->rc_open && r->rc_proto == RC_PROTO_CRSF && (int32_t)(now - r->tlm_next_us) >= 0) {
        r->tlm_next_us = now + RC_TLM_PERIOD_US;
        uint8_t f[64];
        size_t m = loop_tx_rc_tlm(lp, f, sizeof f);
        if (m) (void)hal_uart_tx(HAL_UART_RC, f, m);  /* a full ring drops the frame: the next one follows */
    }
    unsigned req = loop_take_requests(lp);
    if ((req & LOOP_REQ_SAVE) && r->mav_open)
        mav_vehicle_text(&r->mav, 4, "parameters not stored: the board keeps its airframe store only");
    if ((req & LOOP_REQ_REBOOT) && on && !flight_armed(fl)) flight_boot(p);  /* the stored airframe, from scratch */
}

/* Parse text (which may live in fl->u.boot.text: fc_init overwrites it) and
 * set up the flight stack at dt_s and the ESC outputs; the verdict in *r. */
COLD static void flight_setup(pil_t *p, const char *text, size_t len, float dt_s, uint8_t rotation, link_fc_ready_t *r)
{
    flight_t *fl = &p->fl;
    af_error_t err;
    memset(&err, 0, sizeof err);
    memset(r, 0, sizeof *r);
    r->fc_bytes = (uint32_t)sizeof(fc_t);
    if (fl->ready) hal_esc_disarm();
    fl->ready = false;
    p->lp.mode = LINK_LOOP_IDLE;
    if (airframe_parse_work(text, len, &fl->v.af, &fl->u.boot.work, &err) != 0) {
        r->rc = 1;
        r->line = (uint32_t)err.line;
        for (unsigned i = 0; i < LINK_FC_MSG - 1u && err.msg[i]; i++) r->msg[i] = err.msg[i];  /* cut to fit */
        return;
    }
    loop_cfg_t cfg;
    loop_cfg_default(&cfg);
    cfg.rotation = rotation;
    int ok = loop_init(&fl->u.loop, &fl->v.af, dt_s, &cfg) == 0;  /* text is dead from here */
    fl->ready = true;
    fl->text_len = 0;
    memset(p->lp.af_name, 0, sizeof p->lp.af_name);
    copy_name(p->lp.af_name, fl->v.af.name);
    r->rc = ok ? LINK_FC_OK : LINK_FC_ERR_UNFLYABLE;
    r->fc_ok = (uint8_t)ok;
    r->n_rotors = (uint8_t)fl->v.af.n_rotors;
    r->esc_rc = (int8_t)esc_setup(fl, dt_s);
    r->esc_proto = (uint8_t)fl->esc_proto;
    radio_attach(p, dt_s);
    memset(&fl->v.io, 0, sizeof fl->v.io);  /* the airframe is dead from here */
}

/* The board's own airframe: the one in the parameter store (firmware/link_service.h,
 * with its settings), else the one built into the image. Stops the flight stack.
 * Returns the source; *text, *len, *rate_hz what to fly. */
COLD static uint8_t own_airframe(pil_t *p, const char **text, size_t *len, uint16_t *rate_hz)
{
    flight_t *fl = &p->fl;
    if (fl->ready) hal_esc_disarm();
    fl->ready = false;
    if (!p->svc.inited) link_service_init(&p->svc);
    if (link_service_stored_text(&p->svc, text, len) == HAL_OK) {
        const uint8_t *b = p->svc.blob;
        size_t off = LINK_STORE_HEADER_BYTES + *len, n = (size_t)(b[10] | b[11] << 8);  /* settings_len */
        *rate_hz = off + n <= sizeof p->svc.blob ? settings_loop_rate(b + off, n) : (uint16_t)SETTINGS_RATE_DEFAULT_HZ;
        return LINK_AF_STORED;
    }
    *text = fw_default_airframe;
    *len = (size_t)(fw_default_airframe_end - fw_default_airframe);
    *rate_hz = SETTINGS_RATE_DEFAULT_HZ;
    return LINK_AF_BUILT_IN;
}

static float dt_of_rate(uint32_t rate_hz)
{
    return 1.0f / (float)rate_hz;
}

static void loop_rate(board_loop_t *lp, uint16_t rate_hz)
{
    lp->rate_hz = rate_hz;
    lp->period_us = 1000000u / rate_hz;
    lp->next_us = hal_time_us() + lp->period_us;
    loop_sched_init(&lp->sched, lp->period_us);
    lp->cycles_max = 0;
}

/* Boot: the board's own airframe, standalone loop; a stored airframe that does
 * not parse leaves the built-in one flying. */
COLD static void flight_boot(pil_t *p)
{
    const char *text;
    size_t len;
    uint16_t rate;
    link_fc_ready_t r;
    uint8_t src = own_airframe(p, &text, &len, &rate);
    flight_setup(p, text, len, dt_of_rate(rate), LOOP_ROT_YAW_0, &r);  /* hal_imu_read rotates */
    if (src == LINK_AF_STORED && r.rc > 0) {
        src = LINK_AF_BUILT_IN;
        rate = SETTINGS_RATE_DEFAULT_HZ;
        flight_setup(p, fw_default_airframe, (size_t)(fw_default_airframe_end - fw_default_airframe),
                     dt_of_rate(rate), LOOP_ROT_YAW_0, &r);
    }
    loop_rate(&p->lp, rate);
    p->lp.af_source = p->fl.ready ? src : LINK_AF_NONE;
    p->lp.mode = p->fl.ready ? LINK_LOOP_STANDALONE : LINK_LOOP_IDLE;
}

/* A host test takes the ESCs: out of the flight loop, boot PWM, no airframe. */
COLD static void flight_release(pil_t *p)
{
    flight_t *fl = &p->fl;
    if (!fl->ready && p->lp.mode == LINK_LOOP_IDLE) return;
    if (fl->ready && fs_is_armed(fl->u.loop.fc.fs.state)) return;  /* never under a flying vehicle */
    hal_esc_disarm();
    fl->ready = false;
    fl->text_len = 0;
    p->lp.mode = LINK_LOOP_IDLE;
    p->lp.af_source = LINK_AF_NONE;
    fl->n_out = hal_board()->n_esc;
    fl->esc_proto = HAL_ESC_PWM;
    fl->esc_bidir = false;
    fl->esc_on = hal_esc_config(HAL_ESC_PWM, ESC_RATE_HZ, fl->n_out) == HAL_OK;
}

COLD static void on_fc_start(pil_t *p, const link_frame_t *f)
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
    if (fl->ready || st.text_len != fl->text_len || st.text_len > AF_TEXT_MAX ||
        link_crc16(0xFFFF, (const uint8_t *)fl->u.boot.text, st.text_len) != st.text_crc) {
        r.rc = LINK_FC_ERR_TEXT;
    } else {
        flight_setup(p, fl->u.boot.text, st.text_len, st.dt_s, LOOP_ROT_YAW_0, &r);
        if (fl->ready) {
            p->lp.mode = LINK_LOOP_PIL;
            p->lp.af_source = LINK_AF_UPLOADED;
        }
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

COLD static void fc_ready_reply(pil_t *p, int32_t rc)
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
    p->lp.mode = LINK_LOOP_PIL;  /* the host's lockstep owns the flight stack from here */
    uint32_t t0 = hal_cycles();
    fc_step(&fl->u.loop.fc, &fl->v.io.in, &fl->v.io.out);
    uint32_t cycles = hal_cycles() - t0;
    esc_write(fl);
    p->frames_handled++;
    send(p, LINK_MSG_FC_OUTPUT, link_pack_fc_output(step, cycles, &fl->v.io.out, p->payload, sizeof p->payload));
    send(p, LINK_MSG_FC_TLM, link_pack_fc_tlm(step, 0, &fl->v.io.out.tlm, p->payload, sizeof p->payload));
    send(p, LINK_MSG_FC_TLM, link_pack_fc_tlm(step, 1, &fl->v.io.out.tlm, p->payload, sizeof p->payload));
}

/* ---- bench mode ---- */

/* not inlined: its 480-byte cfg must not join main's frame, which is under
 * fc_step's at the stack peak */
COLD __attribute__((noinline)) static void on_bench_start(pil_t *p, const link_frame_t *f)
{
    benchrun_t *br = &p->bench;
    bench_cfg_t cfg;
    uint32_t t_us;
    int rc = link_unpack_bench_start(&t_us, &cfg, f->payload, f->len);
    bool board = f->type == LINK_MSG_BENCH_BOARD;  /* bench --port: our clock, not the host's */
    /* the host-clocked bench (QEMU) runs on the boot PWM, as without an airframe; a
     * board's own bench keeps its airframe's outputs (the loop pauses meanwhile) */
    if (rc == LINK_OK && !br->on && !board) flight_release(p);  /* armed: stays, and bench_start refuses */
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
            mixer_esc_value(&fl->u.loop.fc.mix, duty[i], run, &o->dshot_value[i], &o->pulse_us[i]);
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

COLD static void bench_watch(pil_t *p)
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

/* ---- the standalone loop and HITL ---- */

static uint8_t led_state(const pil_t *p)
{
    const flight_t *fl = &p->fl;
    bool imu_bad = p->lp.mode == LINK_LOOP_STANDALONE && p->lp.imu_rc != HAL_OK && p->lp.imu_rc != HAL_ERR_NODATA;
    if (!fl->ready || !fl->u.loop.fc.ok || imu_bad || hal_last_fault_pc() != 0) return LED_FAULT;
    fs_state_t st = fl->u.loop.fc.fs.state;
    if (st == FS_HOLD || st == FS_LAND) return LED_FAILSAFE;
    return st == FS_ARMED ? LED_ARMED : LED_DISARMED;
}

static void led_update(pil_t *p)
{
    p->lp.led = led_state(p);
    uint32_t ms = hal_time_us() / 1000u;
    bool on;
    switch (p->lp.led) {
    case LED_ARMED: on = true; break;
    case LED_FAILSAFE: on = (ms / 125u) & 1u; break;   /* 4 Hz */
    case LED_FAULT: on = (ms / 50u) & 1u; break;       /* 10 Hz */
    default: on = ms % 1000u < 50u; break;             /* a flash a second */
    }
    hal_led_set(0, on);
}

COLD static void send_loop_status(pil_t *p)
{
    const flight_t *fl = &p->fl;
    const loop_sched_t *sc = &p->lp.sched;
    link_loop_status_t m;
    memset(&m, 0, sizeof m);
    m.mode = p->bench.on ? LINK_LOOP_BENCH : p->lp.mode;
    m.fs_state = fl->ready ? (uint8_t)fl->u.loop.fc.fs.state : 0u;
    m.af_source = p->lp.af_source;
    m.fc_ok = fl->ready ? (uint8_t)fl->u.loop.fc.ok : 0u;
    m.rate_hz = p->lp.rate_hz;
    m.imu_rc = p->lp.imu_rc;
    m.led = led_state(p);
    m.periods = sc->periods;
    m.overruns = sc->overruns;
    m.missed = sc->missed;
    m.late = sc->late;
    m.worst_us = sc->worst_us;
    m.cycles_max = p->lp.cycles_max;
    m.param_refused = p->lp.param_refused;
    for (unsigned i = 0; fl->ready && i < LINK_MAX_NAME - 1u && p->lp.af_name[i]; i++) m.airframe[i] = p->lp.af_name[i];
    send(p, LINK_MSG_LOOP_STATUS, link_pack_loop_status(&m, p->payload, sizeof p->payload));
}

/* One period of the loop body on p->lp.smp (begun by loop_sched_begin): loop_step,
 * the ESC outputs, the counters; the watchdog is kicked when it completed.
 * clock_us: the scheduler's clock minus hal_time_us (HITL: the host's). */
static void loop_period(pil_t *p, bool drive_esc, uint32_t clock_us)
{
    flight_t *fl = &p->fl;
    uint32_t t0 = hal_cycles();
    loop_step(&fl->u.loop, &p->lp.smp, &fl->v.io.out);
    if (drive_esc) esc_write(fl);
    uint32_t cycles = hal_cycles() - t0;
    if (cycles > p->lp.cycles_max) p->lp.cycles_max = cycles;
    p->last_cycles = cycles;
    if (loop_sched_end(&p->lp.sched, hal_time_us() + clock_us)) hal_watchdog_kick();
}

/* eRPM of every output whose bidirectional-DShot reply came in since the last period. */
static void read_erpm(pil_t *p, loop_sample_t *s)
{
    s->erpm_valid = 0;
    if (!p->fl.esc_bidir) return;
    for (unsigned i = 0; i < p->fl.n_out && i < AR_MAX_ROTORS; i++) {
        hal_dshot_edges_t e;
        dshot_reply_t r;
        if (hal_esc_read_dshot_edges(i, &e) != HAL_OK || e.n_edges == 0) continue;
        if (dshot_reply_decode_edges(e.edge_ticks, e.n_edges, e.bit_ticks, 0, &r, &p->lp.reply_stats) != DSHOT_REPLY_OK ||
            r.kind != DSHOT_REPLY_ERPM)
            continue;
        s->erpm[i] = r.erpm;
        s->erpm_valid |= 1u << i;
    }
}

/* Is a standalone period due? A new IMU sample starts one (loop_sched.h). With
 * a data-ready line (the driver answers HAL_ERR_NODATA between samples) the
 * sample's own time stamp paces; without one the loop rate's timer makes a
 * virtual data-ready every period and the sample is read at it. */
static bool period_due(pil_t *p)
{
    board_loop_t *lp = &p->lp;
    uint32_t now = hal_time_us();
    int fresh = 0;
    uint32_t t_sample = 0;
    if (lp->imu_paced) {
        int rc = hal_imu_read(&lp->imu);
        if (rc == HAL_ERR_NODATA) return false;
        lp->imu_rc = (int8_t)rc;
        fresh = 1;
        t_sample = lp->imu.t_us;
    } else {
        if ((int32_t)(now - lp->next_us) < 0) return false;
        int rc = hal_imu_read(&lp->imu);
        if (rc == HAL_ERR_NODATA) {  /* this driver has data-ready: from now on it paces */
            lp->imu_paced = true;
            return false;
        }
        lp->imu_rc = (int8_t)rc;
        fresh = 1;
        t_sample = lp->next_us;
        lp->next_us += lp->period_us;
        if ((int32_t)(now - lp->next_us) >= 0) lp->next_us = now + lp->period_us;  /* lost periods: never caught up */
    }
    lp->t_sample = t_sample;
    return loop_sched_begin(&lp->sched, fresh, t_sample, now) == LOOP_SCHED_RUN;
}

static void standalone_period(pil_t *p)
{
    board_loop_t *lp = &p->lp;
    loop_sample_t *s = &lp->smp;
    /* a failed read leaves no stamp: the period's own data-ready keeps the loop's
     * clock running (command timeouts, the MAVLink streams) */
    s->t_us = lp->imu_rc == HAL_OK ? lp->imu.t_us : lp->t_sample;
    if (lp->imu_rc == HAL_OK) {
        for (int k = 0; k < 3; k++) {
            s->gyro_rad_s[k] = lp->imu.gyro_rad_s[k];
            s->accel_m_s2[k] = lp->imu.accel_m_s2[k];
        }
    } else {  /* no sample: fc_step's health checks refuse to fly */
        for (int k = 0; k < 3; k++) s->gyro_rad_s[k] = s->accel_m_s2[k] = __builtin_nanf("");
    }
    s->vbat_v = hal_battery_v();
    s->ibat_a = hal_battery_a();
    read_erpm(p, s);
    s->ext_pos_new = s->ext_vel_new = s->ext_yaw_new = 0;
    s->bench_start = NULL;
    s->bench_stop = 0;
    loop_period(p, true, 0);  /* the command: whatever source is fresh (none yet: link_alive 0) */
}

COLD __attribute__((noinline)) static void on_hitl_start(pil_t *p, const link_frame_t *f)
{
    flight_t *fl = &p->fl;
    link_hitl_start_t st;
    link_hitl_ready_t r;
    memset(&r, 0, sizeof r);
    r.fc_bytes = (uint32_t)sizeof(fc_t);
    if (link_unpack_hitl_start(&st, f->payload, f->len) != LINK_OK) {
        p->bad_payloads++;
        return;
    }
    int rot = imu_mount_rotation(hal_board()->imu_rot);
    if (flight_armed(fl)) r.rc = LINK_HITL_ERR_ARMED;
    else if (p->bench.on) r.rc = LINK_FC_ERR_BENCH_ON;
    else if (!settings_rate_ok(st.rate_hz)) r.rc = LINK_HITL_ERR_RATE;
    else if (rot < 0) r.rc = LINK_HITL_ERR_MOUNT;
    else if (st.text_len && (fl->ready || st.text_len != fl->text_len || st.text_len > AF_TEXT_MAX ||
                             link_crc16(0xFFFF, (const uint8_t *)fl->u.boot.text, st.text_len) != st.text_crc))
        r.rc = LINK_FC_ERR_TEXT;
    else {
        const char *text = fl->u.boot.text;
        size_t len = st.text_len;
        uint16_t stored_rate;
        uint8_t src = LINK_AF_UPLOADED;
        if (!len) src = own_airframe(p, &text, &len, &stored_rate);
        link_fc_ready_t fr;
        flight_setup(p, text, len, dt_of_rate(st.rate_hz), (uint8_t)rot, &fr);
        r.rc = fr.rc;
        r.line = fr.line;
        r.fc_ok = fr.fc_ok;
        r.n_rotors = fr.n_rotors;
        r.esc_proto = fr.esc_proto;
        for (unsigned i = 0; i < LINK_FC_MSG; i++) r.msg[i] = fr.msg[i];
        if (fl->ready) {
            p->lp.mode = LINK_LOOP_HITL;
            p->lp.af_source = src;
            p->lp.hitl_flags = st.flags;
            p->lp.hitl_rx_us = hal_time_us();
            loop_rate(&p->lp, st.rate_hz);  /* the session's own counts from here */
            loop_attach_rc(&fl->u.loop, NULL, NULL);  /* the host's commands only: bit-identical to SITL */
            p->radio.mav.watch_only = 1;
            r.esc_driven = (st.flags & LINK_HITL_F_ESC) != 0;
            if (!r.esc_driven) hal_esc_disarm();
        }
    }
    r.rate_hz = p->lp.mode == LINK_LOOP_HITL ? p->lp.rate_hz : 0u;
    for (unsigned i = 0; i < 9; i++) r.imu_rot[i] = hal_board()->imu_rot[i];
    send(p, LINK_MSG_HITL_READY, link_pack_hitl_ready(&r, p->payload, sizeof p->payload));
}

/* One HITL period: the host's readings; their arrival is the data-ready. */
static void on_hitl_sample(pil_t *p, const link_frame_t *f)
{
    uint32_t step;
    board_loop_t *lp = &p->lp;
    if (lp->mode != LINK_LOOP_HITL || !p->fl.ready) {
        p->bad_payloads++;
        fc_ready_reply(p, LINK_FC_ERR_NOT_READY);
        return;
    }
    if (link_unpack_hitl_sample(&step, &lp->smp, &lp->cmd, f->payload, f->len) != LINK_OK) {
        p->bad_payloads++;
        return;
    }
    /* the sample's time is its data-ready, on the host's clock; the period begins
     * on arrival, and its work is timed by the board's clock */
    uint32_t now = hal_time_us();
    lp->hitl_rx_us = now;
    (void)loop_sched_begin(&lp->sched, 1, lp->smp.t_us, lp->smp.t_us);
    loop_put_cmd(&p->fl.u.loop, CMD_SRC_LINK, &lp->cmd, lp->smp.t_us);  /* as SITL delivers the scenario's */
    loop_period(p, (lp->hitl_flags & LINK_HITL_F_ESC) != 0, lp->smp.t_us - now);
    fc_output_t *o = &p->fl.v.io.out;
    send(p, LINK_MSG_FC_OUTPUT, link_pack_fc_output(step, p->last_cycles, o, p->payload, sizeof p->payload));
    send(p, LINK_MSG_FC_TLM, link_pack_fc_tlm(step, 0, &o->tlm, p->payload, sizeof p->payload));
    send(p, LINK_MSG_FC_TLM, link_pack_fc_tlm(step, 1, &o->tlm, p->payload, sizeof p->payload));
}

/* The link's command frame: a command source of the standalone loop. */
COLD static void on_fc_cmd(pil_t *p, const link_frame_t *f)
{
    fc_cmd_t c;
    if (link_unpack_fc_cmd(&c, f->payload, f->len) != LINK_OK || !p->fl.ready || p->lp.mode != LINK_LOOP_STANDALONE) {
        p->bad_payloads++;
        return;
    }
    loop_put_cmd(&p->fl.u.loop, CMD_SRC_LINK, &c, hal_time_us());
}

/* HITL's host went silent: outputs to their disarmed value, HITL over (the
 * flight stack stays on the host's airframe, idle, until a reset). */
COLD static void hitl_watch(pil_t *p)
{
    if (p->lp.mode != LINK_LOOP_HITL || hal_time_us() - p->lp.hitl_rx_us <= LINK_HITL_TIMEOUT_MS * 1000u) return;
    hal_esc_disarm();
    p->lp.mode = LINK_LOOP_IDLE;
}

/* ---- upload / status (firmware/link_service.c): a frame it answers is done ---- */

COLD static bool services(pil_t *p, const link_frame_t *f)
{
    if (f->type < LINK_MSG_STORE_CHUNK || f->type > LINK_MSG_STATUS) return false;
    link_service_state_t st;
    memset(&st, 0, sizeof st);
    st.battery_v = st.current_a = __builtin_nanf("");
    st.esc_ok = p->fl.esc_on;
    st.busy = flight_armed(&p->fl) || p->bench.on;
    st.fs_state = p->fl.ready ? (uint8_t)p->fl.u.loop.fc.fs.state : 0u;
    bool running = p->fl.ready && (p->lp.mode == LINK_LOOP_STANDALONE || p->lp.mode == LINK_LOOP_HITL);
    st.loop_hz = running ? (float)p->lp.rate_hz : 0.0f;
    st.period_cycles = p->last_cycles;
    st.period_cycles_max = p->lp.cycles_max;
    st.overruns = p->lp.sched.overruns;
    st.imu_ok = p->lp.imu_rc == HAL_OK;
    if (!p->svc.inited) link_service_init(&p->svc);
    uint8_t type = 0;
    int n = link_service_handle(&p->svc, f, &st, &type, p->payload, sizeof p->payload);
    if (n >= 0) send(p, type, n);
    else p->bad_payloads++;
    /* an airframe stored while the board flies its own loop: fly it from now
     * (a refused commit reloads what the store held) */
    if (f->type == LINK_MSG_STORE_COMMIT && !st.busy &&
        (p->lp.mode == LINK_LOOP_STANDALONE || (p->lp.mode == LINK_LOOP_IDLE && p->lp.af_source != LINK_AF_NONE)))
        flight_boot(p);
    return true;
}

/* Board clock (bench --port): a period every LINK_BENCH_BOARD_PERIOD_US with the
 * board's own battery reading and bidirectional-DShot eRPM (NaN where absent). */
COLD static void bench_board_step(pil_t *p)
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
    in.current_a = hal_battery_a();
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
    int hal_rc = hal_init();  /* a missing IMU is reported by hal_imu_read too; the link still runs */
    pil_t p;
    memset(&p, 0, sizeof p);
    p.lp.imu_rc = (int8_t)hal_rc;
    link_decoder_init(&p.dec);
    fc_cmd_neutral(&p.lp.cmd);  /* no command source yet: link_alive 0, never armed */
    radio_open(&p);
    flight_boot(&p);
    if (!p.fl.ready) {  /* no flyable airframe: boot PWM, what the bench drives */
        p.fl.n_out = hal_board()->n_esc;
        p.fl.esc_on = hal_esc_config(HAL_ESC_PWM, ESC_RATE_HZ, p.fl.n_out) == HAL_OK;
    }
    hal_watchdog_start(500);
    send_hello(&p);
    p.last_hello_us = hal_time_us();
    p.lp.next_us = hal_time_us() + p.lp.period_us;  /* the first period: from now, not from the parse */
    for (;;) {
        bool standalone = p.lp.mode == LINK_LOOP_STANDALONE && p.fl.ready && !p.bench.on;
        if (standalone && period_due(&p)) standalone_period(&p);  /* kicks the watchdog when done */
        /* background: the link, after the period's outputs */
        uint8_t in[64];
        size_t n = hal_link_read(in, sizeof in);
        for (size_t i = 0; i < n; i++) {
            link_frame_t f;
            if (!link_decoder_feed(&p.dec, in[i], &f)) continue;
            p.host_spoke = true;
            if (services(&p, &f)) continue;  /* issue 13: anyrotor upload / status */
            if (p.bench.on && (f.type == LINK_MSG_FC_INPUT || f.type == LINK_MSG_AIRFRAME ||
                               f.type == LINK_MSG_FC_START || f.type == LINK_MSG_SENSORS ||
                               f.type == LINK_MSG_HITL_SAMPLE)) {
                p.bad_payloads++;  /* the bench owns the ESCs and the output buffer */
                if (f.type == LINK_MSG_FC_INPUT || f.type == LINK_MSG_FC_START) fc_ready_reply(&p, LINK_FC_ERR_BENCH);
            }
            else if (f.type == LINK_MSG_HITL_SAMPLE) on_hitl_sample(&p, &f);
            else if (f.type == LINK_MSG_FC_CMD) on_fc_cmd(&p, &f);
            else if (f.type == LINK_MSG_HITL_START) on_hitl_start(&p, &f);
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
        radio_io(&p);  /* after the period's outputs, like the link */
        bench_watch(&p);
        hitl_watch(&p);
        led_update(&p);
        if (!standalone && p.lp.mode != LINK_LOOP_HITL) hal_watchdog_kick();  /* lockstep and idle: the host paces */
        if (n == 0 && !standalone) hal_idle();
    }
}
