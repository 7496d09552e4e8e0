/* firmware/link_frame.h - the host <-> target link protocol (PIL, telemetry, bench).
 *
 * Pure C, no heap, no globals: shared by the firmware and host_sim. One frame:
 *
 *   raw   = len(u8) type(u8) seq(u16 LE) payload[len] crc(u16 LE)
 *   wire  = 0x00  COBS(raw)  0x00
 *
 * COBS (Cheshire & Baker, "Consistent Overhead Byte Stuffing", IEEE/ACM ToN
 * 1999) removes every 0x00 from the frame, so 0x00 only ever delimits frames
 * and the decoder resynchronises at the next 0x00 after any garbage. The CRC
 * is CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, not reflected, no final
 * xor; check value 0x29B1 for "123456789") over len, type, seq and payload.
 * The decoder is fed byte by byte, drops bad frames and counts CRC, length
 * and type errors and sequence gaps separately. A link timeout is the
 * caller's: keep the time of the last good frame.
 *
 * Payloads are generic (type + bytes); the pack/unpack helpers below write
 * little-endian integers and floats as their IEEE-754 bits, so both ends
 * agree whatever their own byte order. */
#ifndef FIRMWARE_LINK_FRAME_H
#define FIRMWARE_LINK_FRAME_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "firmware/fc.h"
#include "firmware/loop.h"

#define LINK_PROTOCOL_VERSION 4
#define LINK_MAX_PAYLOAD 240
#define LINK_HEADER_BYTES 4                 /* len, type, seq lo, seq hi */
#define LINK_CRC_BYTES 2
#define LINK_MAX_RAW (LINK_HEADER_BYTES + LINK_MAX_PAYLOAD + LINK_CRC_BYTES)
/* COBS adds one byte per 254 (and one at the start), plus the two delimiters. */
#define LINK_MAX_WIRE (LINK_MAX_RAW + LINK_MAX_RAW / 254 + 1 + 2)

#define LINK_MAX_ROTORS 12                  /* = AR_MAX_ROTORS */
#define LINK_MAX_CMD 16                     /* command channels in a sensor packet */
#define LINK_MAX_TLM 16                     /* free telemetry floats in an actuator packet */
#define LINK_MAX_NAME 16

typedef enum {
    LINK_MSG_NONE = 0,          /* never sent: a zeroed buffer is not a frame */
    LINK_MSG_HELLO = 1,         /* target -> host at boot: who am I */
    LINK_MSG_SENSORS = 2,       /* host -> target: plant sensors, commands, sim time */
    LINK_MSG_ACTUATORS = 3,     /* target -> host: ESC duties/values, telemetry */
    LINK_MSG_BENCH_REQ = 4,     /* host -> target: measure a code region */
    LINK_MSG_BENCH_RESULT = 5,  /* target -> host: cycles it took */
    LINK_MSG_COMMAND = 6,       /* host -> target: command id + argument */
    LINK_MSG_FAULT = 7,         /* target -> host: HardFault report (sent from the handler) */
    LINK_MSG_LOG = 8,           /* either way: text */
    LINK_MSG_AIRFRAME = 9,      /* host -> target: a chunk of airframe file text (PIL flight) */
    LINK_MSG_FC_START = 10,     /* host -> target: parse the text sent, fc_init */
    LINK_MSG_FC_READY = 11,     /* target -> host: the parser's and fc_init's verdict */
    LINK_MSG_FC_INPUT = 12,     /* host -> target: one period's fc_input_t */
    LINK_MSG_FC_OUTPUT = 13,    /* target -> host: fc_step's ESC commands and its cost */
    LINK_MSG_FC_TLM = 14,       /* target -> host: fc_step's telemetry, in two parts */
    LINK_MSG_BENCH_START = 15,  /* host -> target: run a bench profile (disarmed only) */
    LINK_MSG_BENCH_STOP = 16,   /* host -> target: stop it (ramp-down) */
    LINK_MSG_BENCH_INPUT = 17,  /* host -> target: one bench period's clock and measurements */
    LINK_MSG_BENCH_LOG = 18,    /* target -> host: that period's bench record and ESC output */
    LINK_MSG_STORE_CHUNK = 19,  /* host -> target: a chunk of airframe text for the parameter store */
    LINK_MSG_STORE_COMMIT = 20, /* host -> target: parse the chunks sent and store them */
    LINK_MSG_STORE_REPLY = 21,  /* target -> host: a chunk's ack, or the commit's verdict */
    LINK_MSG_STATUS_REQ = 22,   /* host -> target: what are you, what do you hold, how do you run */
    LINK_MSG_STATUS = 23,       /* target -> host: the answer */
    LINK_MSG_BENCH_BOARD = 24,  /* host -> target: BENCH_START's payload, run on the board's own clock and sensors */
    LINK_MSG_HITL_START = 25,   /* host -> target: HITL on (refused while armed) */
    LINK_MSG_HITL_READY = 26,   /* target -> host: its verdict, the board's IMU rotation */
    LINK_MSG_HITL_SAMPLE = 27,  /* host -> target: one period's raw readings (paces the loop) */
    LINK_MSG_LOOP_STATUS = 28,  /* target -> host: the flight loop's state and counters */
    LINK_MSG_FC_CMD = 29,       /* host -> target: the anyrotor link's command frame (fc_cmd_t) */
    LINK_MSG_TYPE_COUNT
} link_msg_type_t;

typedef enum {
    LINK_OK = 0,
    LINK_ERR_ARG = -1,      /* NULL or a count out of range */
    LINK_ERR_SPACE = -2,    /* output buffer too small */
    LINK_ERR_LENGTH = -3,   /* payload length does not match the message layout */
    LINK_ERR_VALUE = -4     /* a field out of range (NaN/Inf float, count too large) */
} link_err_t;

/* ---- CRC and COBS (exposed for tests and other framings) ---- */

uint16_t link_crc16(uint16_t crc, const uint8_t *p, size_t n); /* CCITT-FALSE update; start with 0xFFFF */
size_t link_cobs_encode(const uint8_t *in, size_t n, uint8_t *out, size_t cap); /* no delimiters; 0 if cap too small */

/* ---- frame encoder ---- */

/* Writes 0x00 COBS(raw) 0x00 into out; returns bytes written, 0 if type is
 * not a message type, len > LINK_MAX_PAYLOAD or out too small. */
size_t link_frame_encode(uint8_t *out, size_t cap, uint8_t type, uint16_t seq,
                         const uint8_t *payload, size_t len);

/* ---- streaming decoder ---- */

typedef struct {
    uint32_t bytes;         /* bytes fed */
    uint32_t frames_ok;     /* frames accepted */
    uint32_t bad_crc;       /* CRC mismatch */
    uint32_t bad_length;    /* too short/long, header length != frame length, broken COBS block */
    uint32_t bad_type;      /* CRC fine but not a known message type */
    uint32_t seq_gaps;      /* frames missing between accepted frames (sum of gaps) */
    uint32_t seq_repeats;   /* accepted frames whose seq went back or repeated */
} link_stats_t;

typedef struct {
    uint8_t type;
    uint16_t seq;
    uint8_t len;
    const uint8_t *payload; /* points into the decoder: valid until the next feed */
} link_frame_t;

typedef struct {
    uint8_t buf[LINK_MAX_RAW];
    uint16_t n;             /* decoded bytes of the frame so far */
    uint8_t block_left;     /* data bytes left in the current COBS block */
    uint8_t code;           /* current COBS code byte, 0 before the first */
    bool overflow;          /* frame outgrew buf: drop it at the next delimiter */
    bool have_seq;          /* a frame has been accepted: next_seq is meaningful */
    uint16_t next_seq;      /* seq expected next */
    link_stats_t stats;
} link_decoder_t;

void link_decoder_init(link_decoder_t *d);
/* Feed one byte; returns true and fills *out when it completes a good frame. */
bool link_decoder_feed(link_decoder_t *d, uint8_t byte, link_frame_t *out);

/* ---- little-endian pack/unpack cursors ---- */

typedef struct {
    uint8_t *p;
    size_t cap, n;
    bool err;               /* set when a put did not fit; later puts do nothing */
} link_wr_t;

typedef struct {
    const uint8_t *p;
    size_t len, pos;
    bool err;               /* set when a get ran past the end; later gets return 0 */
} link_rd_t;

void link_wr_init(link_wr_t *w, uint8_t *p, size_t cap);
void link_put_u8(link_wr_t *w, uint8_t v);
void link_put_u16(link_wr_t *w, uint16_t v);
void link_put_u32(link_wr_t *w, uint32_t v);
void link_put_u64(link_wr_t *w, uint64_t v);
void link_put_f32(link_wr_t *w, float v);       /* IEEE-754 bits, little-endian */
void link_put_bytes(link_wr_t *w, const void *src, size_t n);

void link_rd_init(link_rd_t *r, const uint8_t *p, size_t len);
uint8_t link_get_u8(link_rd_t *r);
uint16_t link_get_u16(link_rd_t *r);
uint32_t link_get_u32(link_rd_t *r);
uint64_t link_get_u64(link_rd_t *r);
float link_get_f32(link_rd_t *r);
void link_get_bytes(link_rd_t *r, void *dst, size_t n);

/* ---- message layouts ----
 * Each pack returns the payload length (> 0) or a negative link_err_t; each
 * unpack returns LINK_OK or a negative link_err_t, needs the exact length and
 * refuses NaN/Inf floats and counts over their maxima. */

#define LINK_SENS_POSVEL 0x01u      /* pos_m, vel_m_s present */
#define LINK_SENS_ATTITUDE 0x02u    /* att_q present (true attitude, for tests) */

typedef struct {                    /* LINK_MSG_SENSORS */
    uint64_t sim_time_us;           /* plant time of this sample */
    float gyro_rad_s[3];            /* body rate */
    float accel_m_s2[3];            /* specific force, body frame */
    float battery_v;
    uint8_t flags;                  /* LINK_SENS_* */
    uint8_t n_rotors;               /* <= LINK_MAX_ROTORS */
    uint8_t n_cmd;                  /* <= LINK_MAX_CMD */
    float pos_m[3];                 /* world frame, if LINK_SENS_POSVEL */
    float vel_m_s[3];               /* world frame, if LINK_SENS_POSVEL */
    float att_q[4];                 /* q_b^w [w,x,y,z], if LINK_SENS_ATTITUDE */
    float rotor_rad_s[LINK_MAX_ROTORS];
    float cmd[LINK_MAX_CMD];        /* pilot/scenario commands (sticks, modes) */
} link_sensors_t;

#define LINK_ACT_ARMED 0x01u
#define LINK_ACT_FAILSAFE 0x02u

typedef struct {                    /* LINK_MSG_ACTUATORS */
    uint64_t sim_time_us;           /* sim time of the sensor packet this answers */
    uint16_t ack_seq;               /* seq of that sensor frame */
    uint8_t n;                      /* outputs, <= LINK_MAX_ROTORS */
    uint8_t status;                 /* LINK_ACT_* */
    float duty[LINK_MAX_ROTORS];    /* alpha_i in [0, 1] */
    uint16_t esc_value[LINK_MAX_ROTORS]; /* protocol value sent (pulse us, DShot value) */
    uint32_t loop_cycles;           /* core cycles the step took (hal_cycles) */
    link_stats_t rx;                /* the target's decoder counters (bytes..seq_repeats) */
    uint8_t n_tlm;                  /* <= LINK_MAX_TLM */
    float tlm[LINK_MAX_TLM];        /* free telemetry */
} link_actuators_t;

typedef struct {                    /* LINK_MSG_HELLO */
    char board[LINK_MAX_NAME];      /* NUL-padded */
    char mcu[LINK_MAX_NAME];
    uint32_t cpu_hz;
    uint8_t protocol_version;       /* LINK_PROTOCOL_VERSION */
    uint8_t n_esc;
    uint16_t board_flags;           /* HAL_BOARD_* */
    uint32_t last_fault_pc;         /* PC of the last HardFault before this boot, 0 if none */
} link_hello_t;

typedef struct {                    /* LINK_MSG_BENCH_REQ, LINK_MSG_BENCH_RESULT */
    uint8_t id;                     /* which region */
    uint32_t arg;                   /* e.g. iterations */
    uint32_t cycles;                /* result only: core cycles measured */
    uint32_t cpu_hz;                /* result only */
} link_bench_t;

typedef struct {                    /* LINK_MSG_COMMAND */
    uint8_t id;
    uint32_t arg;
} link_command_t;

typedef struct {                    /* LINK_MSG_FAULT */
    uint32_t pc, lr, cfsr, hfsr;    /* stacked PC/LR, SCB CFSR/HFSR */
    uint8_t n;                      /* ESC outputs reported, <= LINK_MAX_ROTORS */
    uint32_t esc_ccr[LINK_MAX_ROTORS]; /* compare registers read back after the disarm */
} link_fault_t;

/* ---- PIL flight (anyrotor pil, host_sim/cmd_pil.c <-> firmware/target_main.c) ----
 * At start the host sends the airframe file's text in AIRFRAME chunks (u16
 * offset, u8 n, n bytes), then FC_START; the target checks length and CRC,
 * parses the text with the one parser (model/airframe.c), runs fc_init and
 * answers FC_READY. Each control period: FC_INPUT (u32 step, the whole
 * fc_input_t) -> fc_step -> FC_OUTPUT (u32 step, u32 cycles, ESC commands) and
 * FC_TLM parts 0 and 1 (u32 step, u8 part, the telemetry). Floats travel as
 * their IEEE bits and are not judged: a NaN the plant's sensor fault put in
 * must reach fc_step as that NaN (the firmware's own checks handle it). */

#define LINK_AF_CHUNK 200           /* airframe text bytes per AIRFRAME frame */
#define LINK_FC_MSG 64              /* FC_READY message text */

typedef enum {
    LINK_FC_OK = 0,
    LINK_FC_ERR_TEXT = -100,        /* text length / CRC / chunk order wrong, or too long for the target */
    LINK_FC_ERR_NOT_READY = -101,   /* FC_INPUT before a good FC_START */
    LINK_FC_ERR_UNFLYABLE = -102    /* parsed, but fc_init refuses it (it stays disarmed) */
} link_fc_err_t;

typedef struct {                    /* LINK_MSG_AIRFRAME */
    uint16_t offset;                /* where the chunk goes in the text */
    uint8_t n;                      /* <= LINK_AF_CHUNK */
    uint8_t bytes[LINK_AF_CHUNK];
} link_af_chunk_t;

typedef struct {                    /* LINK_MSG_FC_START */
    uint32_t text_len;
    uint16_t text_crc;              /* link_crc16(0xFFFF, text, text_len) */
    float dt_s;                     /* fc_init's control period, the host's float bits */
} link_fc_start_t;

typedef struct {                    /* LINK_MSG_FC_READY */
    int32_t rc;                     /* LINK_FC_OK, a link_fc_err_t, or the parser's af_err code (> 0) */
    uint32_t line;                  /* the parser's line of the first error */
    uint8_t fc_ok;                  /* fc_init: the airframe can hover */
    uint8_t n_rotors;
    uint8_t esc_proto;              /* hal_esc_protocol_t the outputs run */
    int8_t esc_rc;                  /* hal_esc_config's result for the airframe's protocol */
    uint32_t fc_bytes;              /* sizeof(fc_t) on the target */
    char msg[LINK_FC_MSG];          /* the parser's message, NUL-padded */
} link_fc_ready_t;

int link_pack_af_chunk(const link_af_chunk_t *m, uint8_t *buf, size_t cap);
int link_unpack_af_chunk(link_af_chunk_t *m, const uint8_t *p, size_t len);
int link_pack_fc_start(const link_fc_start_t *m, uint8_t *buf, size_t cap);
int link_unpack_fc_start(link_fc_start_t *m, const uint8_t *p, size_t len);
int link_pack_fc_ready(const link_fc_ready_t *m, uint8_t *buf, size_t cap);
int link_unpack_fc_ready(link_fc_ready_t *m, const uint8_t *p, size_t len);
/* fc_input_t: every field, all AR_MAX_ROTORS rotor speeds. */
int link_pack_fc_input(uint32_t step, const fc_input_t *in, uint8_t *buf, size_t cap);
int link_unpack_fc_input(uint32_t *step, fc_input_t *in, const uint8_t *p, size_t len);
/* fc_output_t's ESC part (n_rotors, duty, dshot_value, pulse_us) and fc_step's cycles; tlm untouched. */
int link_pack_fc_output(uint32_t step, uint32_t cycles, const fc_output_t *o, uint8_t *buf, size_t cap);
int link_unpack_fc_output(uint32_t *step, uint32_t *cycles, fc_output_t *o, const uint8_t *p, size_t len);
/* fc_telemetry_t, part 0 (the fixed fields) or 1 (per-rotor arrays and the period's events);
 * unpack fills only its part's fields. */
int link_pack_fc_tlm(uint32_t step, unsigned part, const fc_telemetry_t *t, uint8_t *buf, size_t cap);
int link_unpack_fc_tlm(uint32_t *step, unsigned *part, fc_telemetry_t *t, const uint8_t *p, size_t len);

/* ---- bench mode over the link (firmware/bench_mode.h; anyrotor bench --board, host_sim/bench_pil.c) ----
 * BENCH_START carries the profile and limits; the target answers with a
 * COMMAND frame {id LINK_BENCH_START_REPLY, arg rc}: 0 started, a link_err_t
 * of the unpacker, or LINK_BENCH_REFUSED (armed for flight, a run already on).
 * Each period BENCH_INPUT (the bench clock and what was measured) -> one
 * bench_step on the target -> BENCH_LOG. BENCH_STOP (no payload) makes the
 * next step see the stop command. When no BENCH_INPUT arrives for
 * link_timeout_s the target steps on its own clock (1 ms) with nothing
 * measured and no link frame, so the run aborts on link loss and ramps down;
 * its BENCH_LOG frames still go out. Floats of BENCH_INPUT travel as their
 * IEEE bits and are not judged (NaN = not measured, as bench_step takes it).
 *
 * BENCH_START: u32 t_us (the bench clock at the start), u8 n_rotors, u16 motor_mask,
 *   f32 duty_max, ramp_down_per_s, abort_ramp_per_s, link_timeout_s, current_max_a,
 *   vbat_min_v, u8 n_segments, then per segment u8 kind, f32 duty, f32 hold_s,
 *   [ramp, chirp: f32 time_s], [chirp: f32 amp, f0_hz, f1_hz]  (32 + 9/13/25 B a segment)
 * BENCH_INPUT: u32 t_us, u8 flags (bit 0: the command link delivered a frame this
 *   period), f32 vbat_v, f32 current_a, u8 n, f32 erpm[n]     (14 + 4n B)
 * BENCH_LOG: u32 t_us (since the start), u16 seq, u8 state (low nibble bench_state_t,
 *   high nibble bench_abort_t), u16 motor_mask, f32 duty (what every driven ESC got),
 *   f32 vbat_v, f32 current_a, u8 n_erpm (<= 4), f32 erpm[n_erpm] (the driven ESCs
 *   in ascending order), u8 esc_disarmed (1: the run is over and every output is
 *   at its disarmed value), u16 esc_value (what the driven ESCs were sent: pulse
 *   us, or the DShot value)                                     (25 + 4 n_erpm B)
 *   These are the fields of bench_record_t as floats, not yet rounded: the host
 *   turns them into the 36-byte record v1 (bench_record_encode) as SITL does. */

/* On a real board (anyrotor bench --port, host_sim/bench_port.c): BENCH_BOARD
 * carries BENCH_START's payload (its t_us ignored) and is answered the same
 * way; the board then steps the bench every LINK_BENCH_BOARD_PERIOD_US on its
 * own clock with its own measurements (battery ADC, bidirectional-DShot eRPM;
 * NaN where it has none) and sends each period's BENCH_LOG. The host only
 * keeps the link alive: a BENCH_INPUT (any content) at least every
 * link_timeout_s marks a command-link frame; without one the board aborts on
 * link loss and ramps down on its own. BENCH_STOP stops as before. */
#define LINK_BENCH_BOARD_PERIOD_US 2000u  /* 500 Hz: a 4-motor BENCH_LOG stream fits 460800 baud */

#define LINK_BENCH_IN_LINK 0x01u        /* BENCH_INPUT flags: a command-link frame this period */
#define LINK_BENCH_START_REPLY 0x83u    /* COMMAND id of the answer to BENCH_START */
#define LINK_BENCH_REFUSED (-5)         /* its arg: armed for flight, or a run already on */

typedef struct {                        /* LINK_MSG_BENCH_LOG */
    bench_record_t rec;                 /* bench_step's record of the period */
    uint8_t esc_disarmed;
    uint16_t esc_value;
} link_bench_log_t;

/* pack and unpack refuse (LINK_ERR_VALUE) what the layout cannot carry: no or
 * more than 12 rotors, masks over 16 bits, no or more than 16 segments,
 * unknown segment kinds, NaN/Inf. The ranges (duties in [0, 1], rates, times,
 * the mask against n_rotors) are judged by bench_start (bench_cfg_check) on
 * the target, which then answers LINK_BENCH_REFUSED. */
int link_pack_bench_start(uint32_t t_us, const bench_cfg_t *c, uint8_t *buf, size_t cap);
int link_unpack_bench_start(uint32_t *t_us, bench_cfg_t *c, const uint8_t *p, size_t len);
int link_unpack_bench_stop(const uint8_t *p, size_t len);   /* LINK_OK for the empty payload */
/* n: erpm[0..n) are sent (n <= LINK_MAX_ROTORS); unpack sets erpm[n..] to NaN, stop_cmd and armed to 0. */
int link_pack_bench_input(const bench_in_t *in, unsigned n, uint8_t *buf, size_t cap);
int link_unpack_bench_input(bench_in_t *in, unsigned *n, const uint8_t *p, size_t len);
/* refuse states and reasons out of their enums, n_erpm > 4, a NaN/Inf duty; unpack sets erpm[n_erpm..] to NaN. */
int link_pack_bench_log(const link_bench_log_t *m, uint8_t *buf, size_t cap);
int link_unpack_bench_log(link_bench_log_t *m, const uint8_t *p, size_t len);

/* ---- HITL and the standalone loop (anyrotor hitl, host_sim/cmd_hitl.c <-> firmware/target_main.c) ----
 * HITL_START: u32 text_len, u16 text_crc (of AIRFRAME chunks sent before, as
 * for FC_START; text_len 0: the board's own airframe, stored or built in),
 * u16 rate_hz (the loop rate: 1000, 2000, 4000 or 8000), u8 flags. The target
 * refuses it while armed or while a bench run is on; else it parses the
 * airframe, runs fc_init at 1/rate_hz and answers HITL_READY: the parser's
 * verdict as FC_READY's, the rate, whether the ESC outputs are driven, and
 * the board's IMU rotation (body = R * sensor). From then on the loop takes
 * its readings from HITL_SAMPLE frames instead of its drivers: each one
 * (u32 step, a loop_sample_t in the sensor frame, the link's command frame)
 * runs one period of the loop body (firmware/loop.h: loop_put_cmd as
 * CMD_SRC_LINK at the sample's time, loop_step) and is answered by FC_OUTPUT
 * and the two FC_TLM parts, as in PIL. The ESC
 * outputs stay at their disarmed value unless flags has LINK_HITL_F_ESC
 * (props off, or QEMU). Without a sample for LINK_HITL_TIMEOUT_MS the
 * outputs go to their disarmed value and HITL ends; a reset ends it too.
 * LOOP_STATUS answers the COMMAND LINK_CMD_LOOP_STATUS.
 * FC_CMD (the HITL_SAMPLE command layout alone) is the anyrotor link's command
 * source (CMD_SRC_LINK) for the standalone loop, stamped on arrival; fresh
 * for loop_cfg_t.cmd_timeout_us. Arming still needs its rising arm edge and
 * fc_step's checks (sensors healthy, airframe flyable). */

#define LINK_HITL_F_ESC 0x01u           /* drive the ESC outputs in HITL (props off!) */
#define LINK_HITL_TIMEOUT_MS 200u            /* well inside the board's 500 ms watchdog */
#define LINK_CMD_LOOP_STATUS 3u         /* COMMAND id: answered by LOOP_STATUS */
#define LINK_CMD_SET_LOOP_RATE 4u       /* COMMAND id, arg Hz: store the loop rate (disarmed only);
                                         * answered by COMMAND {id | 0x80, hal_err_t} */

typedef enum {
    LINK_FC_ERR_BENCH_ON = -103,        /* a bench run owns the ESCs */
    LINK_HITL_ERR_ARMED = -104,         /* HITL_START while armed */
    LINK_HITL_ERR_RATE = -105,          /* rate_hz not 1000/2000/4000/8000 */
    LINK_HITL_ERR_MOUNT = -106          /* the board's IMU mounting is no loop rotation */
} link_hitl_err_t;

typedef struct {                        /* LINK_MSG_HITL_START */
    uint32_t text_len;
    uint16_t text_crc;
    uint16_t rate_hz;
    uint8_t flags;                      /* LINK_HITL_F_* */
} link_hitl_start_t;

typedef struct {                        /* LINK_MSG_HITL_READY */
    int32_t rc;                         /* as FC_READY's, or a link_hitl_err_t */
    uint32_t line;                      /* the parser's line of the first error */
    uint8_t fc_ok, n_rotors, esc_proto;
    uint8_t esc_driven;                 /* 1: HITL drives the ESC outputs */
    uint16_t rate_hz;
    int8_t imu_rot[9];                  /* body = R * sensor, row-major */
    uint32_t fc_bytes;                  /* sizeof(fc_t) on the target */
    char msg[LINK_FC_MSG];              /* the parser's message, NUL-padded */
} link_hitl_ready_t;

typedef enum {
    LINK_LOOP_IDLE = 0,                 /* no flyable airframe: outputs disarmed */
    LINK_LOOP_STANDALONE = 1,           /* the board's own sensors, own clock */
    LINK_LOOP_PIL = 2,                  /* FC_INPUT lockstep (anyrotor pil) */
    LINK_LOOP_HITL = 3,                 /* HITL_SAMPLE paced */
    LINK_LOOP_BENCH = 4                 /* a bench run owns the ESCs */
} link_loop_mode_t;

typedef enum {
    LINK_AF_NONE = 0, LINK_AF_STORED = 1, LINK_AF_BUILT_IN = 2, LINK_AF_UPLOADED = 3
} link_af_source_t;

typedef struct {                        /* LINK_MSG_LOOP_STATUS */
    uint8_t mode;                       /* link_loop_mode_t */
    uint8_t fs_state;                   /* failsafe state (firmware/failsafe.h) */
    uint8_t af_source;                  /* link_af_source_t */
    uint8_t fc_ok;
    uint16_t rate_hz;                   /* the loop rate in use */
    int8_t imu_rc;                      /* last hal_imu_read result (0 or a hal_err_t) */
    uint8_t led;                        /* status LED pattern (target_main.c) */
    uint32_t periods;                   /* periods run since boot */
    uint32_t overruns;                  /* periods whose work outlasted the period (loop_sched.h) */
    uint32_t missed;                    /* whole periods without a sample */
    uint32_t late;                      /* samples begun more than half a period after data-ready */
    uint32_t worst_us;                  /* the longest period's work, us */
    uint32_t cycles_max;                /* the longest period's work, core cycles */
    uint32_t param_refused;             /* parameter saves refused while armed */
    char airframe[LINK_MAX_NAME];       /* the airframe's name, NUL-padded */
} link_loop_status_t;

int link_pack_hitl_start(const link_hitl_start_t *m, uint8_t *buf, size_t cap);
int link_unpack_hitl_start(link_hitl_start_t *m, const uint8_t *p, size_t len);
int link_pack_hitl_ready(const link_hitl_ready_t *m, uint8_t *buf, size_t cap);
int link_unpack_hitl_ready(link_hitl_ready_t *m, const uint8_t *p, size_t len);
/* loop_sample_t (all but the bench requests: unpack sets them NULL/0) and fc_cmd_t;
 * LINK_MAX_ROTORS eRPMs on the wire; floats as their bits (not judged). */
int link_pack_hitl_sample(uint32_t step, const loop_sample_t *s, const fc_cmd_t *cmd, uint8_t *buf, size_t cap);
int link_unpack_hitl_sample(uint32_t *step, loop_sample_t *s, fc_cmd_t *cmd, const uint8_t *p, size_t len);
int link_pack_fc_cmd(const fc_cmd_t *c, uint8_t *buf, size_t cap);
int link_unpack_fc_cmd(fc_cmd_t *c, const uint8_t *p, size_t len);
int link_pack_loop_status(const link_loop_status_t *m, uint8_t *buf, size_t cap);
int link_unpack_loop_status(link_loop_status_t *m, const uint8_t *p, size_t len);
/* ---- the board's store and status (anyrotor upload / status, firmware/link_service.c) ----
 * upload: STORE_CHUNK frames (the AIRFRAME chunk layout: u16 offset, u8 n, n
 * bytes; offset 0 starts over), each answered by a STORE_REPLY {what CHUNK,
 * rc, size = text bytes held}, so the host never outruns the board; then
 * STORE_COMMIT {u32 text_len, u16 text_crc}: the board parses the text with
 * the one parser and stores it only when it parses, answering STORE_REPLY
 * {what COMMIT, rc, line, size, name, msg}: rc 0 and the stored name and
 * size, or the parser's line and message. A chunk or commit out of order,
 * too long or with the wrong CRC is refused (LINK_STORE_ERR_TEXT) and the
 * store is untouched. The store keeps the old airframe until the new one is
 * completely written (hal_param_save's promise).
 * status: STATUS_REQ (no payload) -> STATUS. Its first byte is the link
 * protocol version, so a host reads at least that from any image. */

#define LINK_STORE_TEXT_MAX 4096u   /* longest airframe text the store takes (= the PIL flight's) */
#define LINK_STORE_MSG 64           /* STORE_REPLY message text */
#define LINK_AF_NAME 32             /* = AF_NAME_LEN */
#define LINK_FW_VERSION_LEN 16

enum { LINK_STORE_CHUNK_ACK = 0, LINK_STORE_COMMIT_DONE = 1 };

typedef enum {
    LINK_STORE_OK = 0,
    LINK_STORE_ERR_TEXT = -110,     /* chunk out of order, text too long, length or CRC wrong */
    LINK_STORE_ERR_ARMED = -111,    /* a save only while disarmed (and no bench run on) */
    LINK_STORE_ERR_PARSE = -112,    /* the parser refused the text: line and msg say why */
    LINK_STORE_ERR_SAVE = -113      /* hal_param_save failed (msg: the HAL error); the old one stays */
} link_store_err_t;

typedef struct {                    /* LINK_MSG_STORE_COMMIT */
    uint32_t text_len;
    uint16_t text_crc;              /* link_crc16(0xFFFF, text, text_len) */
} link_store_commit_t;

typedef struct {                    /* LINK_MSG_STORE_REPLY */
    uint8_t what;                   /* LINK_STORE_CHUNK_ACK or LINK_STORE_COMMIT_DONE */
    int32_t rc;                     /* LINK_STORE_OK or a link_store_err_t */
    uint32_t line;                  /* the parser's line of the first error (PARSE) */
    uint32_t size;                  /* ACK: text bytes held; COMMIT: text bytes stored */
    char name[LINK_AF_NAME];        /* COMMIT ok: the stored airframe's name */
    char msg[LINK_STORE_MSG];       /* the parser's (or the HAL's) message, NUL-padded */
} link_store_reply_t;

/* STATUS sensor health bits */
#define LINK_HEALTH_IMU 0x01u       /* the IMU answers */
#define LINK_HEALTH_BATTERY 0x02u   /* the battery ADC has a reading */
#define LINK_HEALTH_ESC 0x04u       /* the ESC outputs run the airframe's protocol */
#define LINK_HEALTH_STORE 0x08u     /* a valid airframe is in the store */

typedef struct {                    /* LINK_MSG_STATUS */
    uint8_t protocol_version;       /* first on the wire: LINK_PROTOCOL_VERSION */
    char board[LINK_MAX_NAME];
    char mcu[LINK_MAX_NAME];
    char fw_version[LINK_FW_VERSION_LEN];
    uint32_t cpu_hz;
    uint32_t uptime_ms;
    char af_name[LINK_AF_NAME];     /* the stored airframe's name, "" when none */
    uint32_t af_bytes;              /* its text length, 0 when none */
    uint8_t health;                 /* LINK_HEALTH_* */
    float loop_hz;                  /* control loop rate, 0 when not running */
    uint32_t period_cycles;         /* cost of the last period, core cycles */
    uint32_t period_cycles_max;     /* the worst since boot */
    uint32_t overruns;              /* periods that ran past their deadline */
    float battery_v;                /* NaN: no reading yet */
    float current_a;                /* NaN: not measured */
    uint8_t fs_state;               /* fs_state_t (firmware/failsafe.h): disarmed, armed, ... */
    uint8_t last_reason;            /* the failsafe's last reason, 0 none */
    uint32_t last_fault_pc;         /* PC of the HardFault before this boot, 0 none */
} link_status_t;

int link_unpack_status_req(const uint8_t *p, size_t len);   /* LINK_OK for the empty payload */
int link_pack_store_commit(const link_store_commit_t *m, uint8_t *buf, size_t cap);
int link_unpack_store_commit(link_store_commit_t *m, const uint8_t *p, size_t len);
int link_pack_store_reply(const link_store_reply_t *m, uint8_t *buf, size_t cap);
int link_unpack_store_reply(link_store_reply_t *m, const uint8_t *p, size_t len);
int link_pack_status(const link_status_t *m, uint8_t *buf, size_t cap);
int link_unpack_status(link_status_t *m, const uint8_t *p, size_t len);

int link_pack_sensors(const link_sensors_t *m, uint8_t *buf, size_t cap);
int link_unpack_sensors(link_sensors_t *m, const uint8_t *p, size_t len);
int link_pack_actuators(const link_actuators_t *m, uint8_t *buf, size_t cap);
int link_unpack_actuators(link_actuators_t *m, const uint8_t *p, size_t len);
int link_pack_hello(const link_hello_t *m, uint8_t *buf, size_t cap);
int link_unpack_hello(link_hello_t *m, const uint8_t *p, size_t len);
int link_pack_bench(const link_bench_t *m, uint8_t *buf, size_t cap);
int link_unpack_bench(link_bench_t *m, const uint8_t *p, size_t len);
int link_pack_command(const link_command_t *m, uint8_t *buf, size_t cap);
int link_unpack_command(link_command_t *m, const uint8_t *p, size_t len);
int link_pack_fault(const link_fault_t *m, uint8_t *buf, size_t cap);
int link_unpack_fault(link_fault_t *m, const uint8_t *p, size_t len);

#endif
