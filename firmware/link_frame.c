/* firmware/link_frame.c - framing, CRC, streaming decoder and message layouts
 * of the host <-> target link (format described in link_frame.h). */
#include "firmware/link_frame.h"

#include <string.h>

/* ---- CRC-16/CCITT-FALSE, four bits at a time ----
 * kCrcNibble[i] is the CRC register after shifting nibble i (placed in the top
 * four bits) through poly 0x1021: 16 entries instead of 256 keep it in 32 bytes. */
static const uint16_t kCrcNibble[16] = {
    0x0000, 0x1021, 0x2042, 0x3063, 0x4084, 0x50A5, 0x60C6, 0x70E7,
    0x8108, 0x9129, 0xA14A, 0xB16B, 0xC18C, 0xD1AD, 0xE1CE, 0xF1EF,
};

uint16_t link_crc16(uint16_t crc, const uint8_t *p, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        crc = (uint16_t)((crc << 4) ^ kCrcNibble[((crc >> 12) ^ (p[i] >> 4)) & 0x0Fu]);
        crc = (uint16_t)((crc << 4) ^ kCrcNibble[((crc >> 12) ^ (p[i] & 0x0Fu)) & 0x0Fu]);
    }
    return crc;
}

/* ---- COBS ----
 * Each block is a code byte c followed by c-1 non-zero data bytes; a block
 * with c < 0xFF stands for its data and then a zero, except the last one. */
size_t link_cobs_encode(const uint8_t *in, size_t n, uint8_t *out, size_t cap)
{
    if (cap < 1) return 0;
    size_t code_pos = 0, o = 1;
    uint8_t code = 1;
    for (size_t i = 0; i < n; i++) {
        if (in[i] == 0) {
            out[code_pos] = code;
            if (o >= cap) return 0;
            code_pos = o++;
            code = 1;
        } else {
            if (o >= cap) return 0;
            out[o++] = in[i];
            code++;
            if (code == 0xFF && i + 1 < n) {  /* full block: no implied zero */
                out[code_pos] = code;
                if (o >= cap) return 0;
                code_pos = o++;
                code = 1;
            }
        }
    }
    out[code_pos] = code;
    return o;
}

size_t link_frame_encode(uint8_t *out, size_t cap, uint8_t type, uint16_t seq,
                         const uint8_t *payload, size_t len)
{
    if (!out || type == LINK_MSG_NONE || type >= LINK_MSG_TYPE_COUNT) return 0;
    if (len > LINK_MAX_PAYLOAD || (len > 0 && !payload)) return 0;
    uint8_t raw[LINK_MAX_RAW];
    raw[0] = (uint8_t)len;
    raw[1] = type;
    raw[2] = (uint8_t)(seq & 0xFFu);
    raw[3] = (uint8_t)(seq >> 8);
    if (len) memcpy(raw + LINK_HEADER_BYTES, payload, len);
    size_t n = LINK_HEADER_BYTES + len;
    uint16_t crc = link_crc16(0xFFFFu, raw, n);
    raw[n++] = (uint8_t)(crc & 0xFFu);
    raw[n++] = (uint8_t)(crc >> 8);
    if (cap < 3) return 0;
    out[0] = 0x00;  /* flushes whatever garbage the receiver holds */
    size_t k = link_cobs_encode(raw, n, out + 1, cap - 2);
    if (k == 0) return 0;
    out[1 + k] = 0x00;
    return k + 2;
}

/* ---- streaming decoder ---- */

static void dec_reset_frame(link_decoder_t *d)
{
    d->n = 0;
    d->block_left = 0;
    d->code = 0;
    d->overflow = false;
}

void link_decoder_init(link_decoder_t *d)
{
    memset(d, 0, sizeof *d);
}

static void dec_emit(link_decoder_t *d, uint8_t b)
{
    if (d->n >= LINK_MAX_RAW) {
        d->overflow = true;
        return;
    }
    d->buf[d->n++] = b;
}

/* A delimiter arrived: judge the frame collected so far. */
static bool dec_finish(link_decoder_t *d, link_frame_t *out)
{
    if (d->overflow || d->block_left != 0 || d->n < LINK_HEADER_BYTES + LINK_CRC_BYTES ||
        d->n != LINK_HEADER_BYTES + (size_t)d->buf[0] + LINK_CRC_BYTES) {
        d->stats.bad_length++;
        return false;
    }
    size_t body = (size_t)d->n - LINK_CRC_BYTES;
    uint16_t want = (uint16_t)(d->buf[body] | (d->buf[body + 1] << 8));
    if (link_crc16(0xFFFFu, d->buf, body) != want) {
        d->stats.bad_crc++;
        return false;
    }
    uint8_t type = d->buf[1];
    if (type == LINK_MSG_NONE || type >= LINK_MSG_TYPE_COUNT) {
        d->stats.bad_type++;
        return false;
    }
    uint16_t seq = (uint16_t)(d->buf[2] | (d->buf[3] << 8));
    if (d->have_seq) {
        uint16_t ahead = (uint16_t)(seq - d->next_seq);
        if (ahead < 0x8000u) {
            d->stats.seq_gaps += ahead;
            d->next_seq = (uint16_t)(seq + 1u);
        } else {
            d->stats.seq_repeats++;  /* old or repeated: keep expecting next_seq */
        }
    } else {
        d->have_seq = true;
        d->next_seq = (uint16_t)(seq + 1u);
    }
    d->stats.frames_ok++;
    out->type = type;
    out->seq = seq;
    out->len = d->buf[0];
    out->payload = d->buf + LINK_HEADER_BYTES;
    return true;
}

bool link_decoder_feed(link_decoder_t *d, uint8_t byte, link_frame_t *out)
{
    d->stats.bytes++;
    if (byte == 0x00) {
        bool ok = false;
        if (d->n != 0 || d->code != 0 || d->overflow) ok = dec_finish(d, out);
        dec_reset_frame(d);  /* an empty frame (two delimiters) is idle, not an error */
        return ok;
    }
    if (d->overflow) return false;
    if (d->block_left == 0) {  /* a code byte */
        if (d->code != 0 && d->code != 0xFF) dec_emit(d, 0x00);
        d->code = byte;
        d->block_left = (uint8_t)(byte - 1u);
    } else {
        dec_emit(d, byte);
        d->block_left--;
    }
    return false;
}

/* ---- cursors ---- */

/* The cursor set-ups and results are not inlined: in the flight image a call
 * is smaller than their copies in each of the packers. */
__attribute__((noinline)) void link_wr_init(link_wr_t *w, uint8_t *p, size_t cap)
{
    w->p = p;
    w->cap = p ? cap : 0;
    w->n = 0;
    w->err = false;
}

void link_put_bytes(link_wr_t *w, const void *src, size_t n)
{
    if (n == 0) return;
    if (w->err || n > w->cap - w->n) {
        w->err = true;
        return;
    }
    memcpy(w->p + w->n, src, n);
    w->n += n;
}

void link_put_u8(link_wr_t *w, uint8_t v) { link_put_bytes(w, &v, 1); }

void link_put_u16(link_wr_t *w, uint16_t v)
{
    uint8_t b[2] = {(uint8_t)v, (uint8_t)(v >> 8)};
    link_put_bytes(w, b, 2);
}

void link_put_u32(link_wr_t *w, uint32_t v)
{
    uint8_t b[4] = {(uint8_t)v, (uint8_t)(v >> 8), (uint8_t)(v >> 16), (uint8_t)(v >> 24)};
    link_put_bytes(w, b, 4);
}

void link_put_u64(link_wr_t *w, uint64_t v)
{
    link_put_u32(w, (uint32_t)v);
    link_put_u32(w, (uint32_t)(v >> 32));
}

void link_put_f32(link_wr_t *w, float v)
{
    uint32_t bits;
    memcpy(&bits, &v, sizeof bits);
    link_put_u32(w, bits);
}

__attribute__((noinline)) void link_rd_init(link_rd_t *r, const uint8_t *p, size_t len)
{
    r->p = p;
    r->len = p ? len : 0;
    r->pos = 0;
    r->err = false;
}

void link_get_bytes(link_rd_t *r, void *dst, size_t n)
{
    if (n == 0) return;
    if (r->err || n > r->len - r->pos) {
        r->err = true;
        memset(dst, 0, n);
        return;
    }
    memcpy(dst, r->p + r->pos, n);
    r->pos += n;
}

uint8_t link_get_u8(link_rd_t *r)
{
    uint8_t v;
    link_get_bytes(r, &v, 1);
    return v;
}

uint16_t link_get_u16(link_rd_t *r)
{
    uint8_t b[2];
    link_get_bytes(r, b, 2);
    return (uint16_t)(b[0] | (b[1] << 8));
}

uint32_t link_get_u32(link_rd_t *r)
{
    uint8_t b[4];
    link_get_bytes(r, b, 4);
    return (uint32_t)b[0] | ((uint32_t)b[1] << 8) | ((uint32_t)b[2] << 16) | ((uint32_t)b[3] << 24);
}

uint64_t link_get_u64(link_rd_t *r)
{
    uint64_t lo = link_get_u32(r);
    uint64_t hi = link_get_u32(r);
    return lo | (hi << 32);
}

float link_get_f32(link_rd_t *r)
{
    uint32_t bits = link_get_u32(r);
    float v;
    memcpy(&v, &bits, sizeof v);
    return v;
}

/* ---- message layouts ---- */

static bool f32_finite(float v)
{
    uint32_t bits;
    memcpy(&bits, &v, sizeof bits);
    return (bits & 0x7F800000u) != 0x7F800000u;
}

static bool all_finite(const float *v, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (!f32_finite(v[i])) return false;
    return true;
}

_Static_assert(AR_MAX_ROTORS <= LINK_MAX_ROTORS, "an image's rotors must fit the wire format");

static void put_f32s(link_wr_t *w, const float *v, size_t n)
{
    for (size_t i = 0; i < n; i++) link_put_f32(w, v[i]);
}

static void get_f32s(link_rd_t *r, float *v, size_t n)
{
    for (size_t i = 0; i < n; i++) v[i] = link_get_f32(r);
}

__attribute__((noinline)) static int wr_result(const link_wr_t *w)
{
    return w->err ? LINK_ERR_SPACE : (int)w->n;
}

/* Unpack epilogue: the reader must have used exactly the whole payload. */
__attribute__((noinline)) static int rd_result(const link_rd_t *r)
{
    return (r->err || r->pos != r->len) ? LINK_ERR_LENGTH : LINK_OK;
}

/* ---- fixed runs of fields, as tables ----
 * A message's fixed fields are a table of {offset in its struct, size, count}
 * in wire order; one loop packs or unpacks them (a table row is 4 bytes of
 * flash, a put/get call at each field ~10). A field travels as an unsigned
 * little-endian integer of its own size: a float as its IEEE bits, an int8_t
 * or int32_t as its two's complement. LF checks at compile time that the
 * member is of that size (an array: its elements). */
typedef struct {
    uint16_t off;
    uint8_t size;   /* bytes of one value: 1, 2, 4, 8 */
    uint8_t n;      /* values (array elements) */
} link_field_t;

#define LF_CHECK(cond) (0 * sizeof(char[(cond) ? 1 : -1]))
/* scalar member */
#define LF(type, member, sz) \
    {(uint16_t)offsetof(type, member), sz, (uint8_t)(1 + LF_CHECK(sizeof(((type *)0)->member) == (sz)))}
/* array member, all of it (at most 255 elements) */
#define LFA(type, member, sz)                                                                          \
    {(uint16_t)offsetof(type, member), sz,                                                             \
     (uint8_t)(sizeof(((type *)0)->member) / (sz) + LF_CHECK(sizeof(((type *)0)->member[0]) == (sz)) + \
               LF_CHECK(sizeof(((type *)0)->member) / (sz) <= 255))}
#define LF_COUNT(t) (sizeof(t) / sizeof((t)[0]))

static void put_fields(link_wr_t *w, const void *m, const link_field_t *f, size_t nf)
{
    for (; nf; nf--, f++) {
        const uint8_t *p = (const uint8_t *)m + f->off;
        for (unsigned i = 0; i < f->n; i++, p += f->size) {
            uint8_t u8;
            uint16_t u16;
            uint32_t u32;
            uint64_t u64;
            switch (f->size) {
            case 1: memcpy(&u8, p, 1); link_put_u8(w, u8); break;
            case 2: memcpy(&u16, p, 2); link_put_u16(w, u16); break;
            case 4: memcpy(&u32, p, 4); link_put_u32(w, u32); break;
            default: memcpy(&u64, p, 8); link_put_u64(w, u64); break;
            }
        }
    }
}

static void get_fields(link_rd_t *r, void *m, const link_field_t *f, size_t nf)
{
    for (; nf; nf--, f++) {
        uint8_t *p = (uint8_t *)m + f->off;
        for (unsigned i = 0; i < f->n; i++, p += f->size) {
            uint8_t u8;
            uint16_t u16;
            uint32_t u32;
            uint64_t u64;
            switch (f->size) {
            case 1: u8 = link_get_u8(r); memcpy(p, &u8, 1); break;
            case 2: u16 = link_get_u16(r); memcpy(p, &u16, 2); break;
            case 4: u32 = link_get_u32(r); memcpy(p, &u32, 4); break;
            default: u64 = link_get_u64(r); memcpy(p, &u64, 8); break;
            }
        }
    }
}

/* a message that is one table: pack it, or unpack it (exact length) into *v */
__attribute__((noinline)) static int pack_table(const void *m, const link_field_t *f, size_t nf, uint8_t *buf,
                                                size_t cap)
{
    link_wr_t w;
    link_wr_init(&w, buf, cap);
    put_fields(&w, m, f, nf);
    return wr_result(&w);
}

__attribute__((noinline)) static int unpack_table(void *v, const link_field_t *f, size_t nf, const uint8_t *p,
                                                  size_t len)
{
    link_rd_t r;
    link_rd_init(&r, p, len);
    get_fields(&r, v, f, nf);
    return rd_result(&r);
}


/* Sensors: u64 time, f32 gyro[3], f32 accel[3], f32 battery, u8 flags,
 * u8 n_rotors, u8 n_cmd, u8 0, then [pos[3] vel[3]] [att_q[4]] rotor[n] cmd[n]. */
#define SENS_FIXED_BYTES 40u

static const link_field_t SENS_HEAD[] = {
    LF(link_sensors_t, sim_time_us, 8), LFA(link_sensors_t, gyro_rad_s, 4), LFA(link_sensors_t, accel_m_s2, 4),
    LF(link_sensors_t, battery_v, 4), LF(link_sensors_t, flags, 1), LF(link_sensors_t, n_rotors, 1),
    LF(link_sensors_t, n_cmd, 1),
};

int link_pack_sensors(const link_sensors_t *m, uint8_t *buf, size_t cap)
{
    if (!m || !buf) return LINK_ERR_ARG;
    if (m->n_rotors > LINK_MAX_ROTORS || m->n_cmd > LINK_MAX_CMD ||
        (m->flags & ~(LINK_SENS_POSVEL | LINK_SENS_ATTITUDE)))
        return LINK_ERR_VALUE;
    link_wr_t w;
    link_wr_init(&w, buf, cap);
    put_fields(&w, m, SENS_HEAD, LF_COUNT(SENS_HEAD));
    link_put_u8(&w, 0);
    if (m->flags & LINK_SENS_POSVEL) {
        put_f32s(&w, m->pos_m, 3);
        put_f32s(&w, m->vel_m_s, 3);
    }
    if (m->flags & LINK_SENS_ATTITUDE) put_f32s(&w, m->att_q, 4);
    put_f32s(&w, m->rotor_rad_s, m->n_rotors);
    put_f32s(&w, m->cmd, m->n_cmd);
    return wr_result(&w);
}

int link_unpack_sensors(link_sensors_t *m, const uint8_t *p, size_t len)
{
    if (!m || (!p && len)) return LINK_ERR_ARG;
    link_sensors_t s;
    memset(&s, 0, sizeof s);
    link_rd_t r;
    link_rd_init(&r, p, len);
    get_fields(&r, &s, SENS_HEAD, LF_COUNT(SENS_HEAD));
    uint8_t reserved = link_get_u8(&r);
    if (r.err) return LINK_ERR_LENGTH;
    if (s.n_rotors > LINK_MAX_ROTORS || s.n_cmd > LINK_MAX_CMD || reserved != 0 ||
        (s.flags & ~(LINK_SENS_POSVEL | LINK_SENS_ATTITUDE)))
        return LINK_ERR_VALUE;
    if (s.flags & LINK_SENS_POSVEL) {
        get_f32s(&r, s.pos_m, 3);
        get_f32s(&r, s.vel_m_s, 3);
    }
    if (s.flags & LINK_SENS_ATTITUDE) get_f32s(&r, s.att_q, 4);
    get_f32s(&r, s.rotor_rad_s, s.n_rotors);
    get_f32s(&r, s.cmd, s.n_cmd);
    int rc = rd_result(&r);
    if (rc) return rc;
    if (!all_finite(s.gyro_rad_s, 3) || !all_finite(s.accel_m_s2, 3) || !f32_finite(s.battery_v) ||
        !all_finite(s.pos_m, 3) || !all_finite(s.vel_m_s, 3) || !all_finite(s.att_q, 4) ||
        !all_finite(s.rotor_rad_s, s.n_rotors) || !all_finite(s.cmd, s.n_cmd))
        return LINK_ERR_VALUE;
    *m = s;
    return LINK_OK;
}

static const link_field_t ACT_HEAD[] = {
    LF(link_actuators_t, sim_time_us, 8), LF(link_actuators_t, ack_seq, 2), LF(link_actuators_t, n, 1),
    LF(link_actuators_t, status, 1),
};
/* loop_cycles, then the decoder counters in link_stats_t's order (bytes .. seq_repeats) */
static const link_field_t ACT_STATS[] = {
    LF(link_actuators_t, loop_cycles, 4), LF(link_actuators_t, rx.bytes, 4), LF(link_actuators_t, rx.frames_ok, 4),
    LF(link_actuators_t, rx.bad_crc, 4), LF(link_actuators_t, rx.bad_length, 4), LF(link_actuators_t, rx.bad_type, 4),
    LF(link_actuators_t, rx.seq_gaps, 4), LF(link_actuators_t, rx.seq_repeats, 4),
};

/* Actuators: u64 time, u16 ack_seq, u8 n, u8 status, f32 duty[n],
 * u16 esc_value[n], u32 loop_cycles, 7 x u32 rx stats, u8 n_tlm, f32 tlm[n_tlm]. */
int link_pack_actuators(const link_actuators_t *m, uint8_t *buf, size_t cap)
{
    if (!m || !buf) return LINK_ERR_ARG;
    if (m->n > LINK_MAX_ROTORS || m->n_tlm > LINK_MAX_TLM) return LINK_ERR_VALUE;
    link_wr_t w;
    link_wr_init(&w, buf, cap);
    put_fields(&w, m, ACT_HEAD, LF_COUNT(ACT_HEAD));
    put_f32s(&w, m->duty, m->n);
    for (unsigned i = 0; i < m->n; i++) link_put_u16(&w, m->esc_value[i]);
    put_fields(&w, m, ACT_STATS, LF_COUNT(ACT_STATS));
    link_put_u8(&w, m->n_tlm);
    put_f32s(&w, m->tlm, m->n_tlm);
    return wr_result(&w);
}

int link_unpack_actuators(link_actuators_t *m, const uint8_t *p, size_t len)
{
    if (!m || (!p && len)) return LINK_ERR_ARG;
    link_actuators_t a;
    memset(&a, 0, sizeof a);
    link_rd_t r;
    link_rd_init(&r, p, len);
    get_fields(&r, &a, ACT_HEAD, LF_COUNT(ACT_HEAD));
    if (r.err) return LINK_ERR_LENGTH;
    if (a.n > LINK_MAX_ROTORS) return LINK_ERR_VALUE;
    get_f32s(&r, a.duty, a.n);
    for (unsigned i = 0; i < a.n; i++) a.esc_value[i] = link_get_u16(&r);
    get_fields(&r, &a, ACT_STATS, LF_COUNT(ACT_STATS));
    a.n_tlm = link_get_u8(&r);
    if (r.err) return LINK_ERR_LENGTH;
    if (a.n_tlm > LINK_MAX_TLM) return LINK_ERR_VALUE;
    get_f32s(&r, a.tlm, a.n_tlm);
    int rc = rd_result(&r);
    if (rc) return rc;
    if (!all_finite(a.duty, a.n) || !all_finite(a.tlm, a.n_tlm)) return LINK_ERR_VALUE;
    *m = a;
    return LINK_OK;
}

/* Hello: char board[16], char mcu[16], u32 cpu_hz, u8 version, u8 n_esc,
 * u16 board_flags, u32 last_fault_pc. */
static const link_field_t HELLO[] = {
    LFA(link_hello_t, board, 1), LFA(link_hello_t, mcu, 1), LF(link_hello_t, cpu_hz, 4),
    LF(link_hello_t, protocol_version, 1), LF(link_hello_t, n_esc, 1), LF(link_hello_t, board_flags, 2),
    LF(link_hello_t, last_fault_pc, 4),
};
_Static_assert(sizeof(((link_hello_t *)0)->board) == LINK_MAX_NAME, "board[16] on the wire");

int link_pack_hello(const link_hello_t *m, uint8_t *buf, size_t cap)
{
    if (!m || !buf) return LINK_ERR_ARG;
    return pack_table(m, HELLO, LF_COUNT(HELLO), buf, cap);
}

int link_unpack_hello(link_hello_t *m, const uint8_t *p, size_t len)
{
    if (!m || (!p && len)) return LINK_ERR_ARG;
    link_hello_t h;
    int rc = unpack_table(&h, HELLO, LF_COUNT(HELLO), p, len);
    if (rc) return rc;
    h.board[LINK_MAX_NAME - 1] = '\0';  /* always a C string for the reader */
    h.mcu[LINK_MAX_NAME - 1] = '\0';
    *m = h;
    return LINK_OK;
}

/* Bench: u8 id, u32 arg, u32 cycles, u32 cpu_hz (request and result alike). */
static const link_field_t BENCH[] = {
    LF(link_bench_t, id, 1), LF(link_bench_t, arg, 4), LF(link_bench_t, cycles, 4), LF(link_bench_t, cpu_hz, 4),
};

int link_pack_bench(const link_bench_t *m, uint8_t *buf, size_t cap)
{
    if (!m || !buf) return LINK_ERR_ARG;
    return pack_table(m, BENCH, LF_COUNT(BENCH), buf, cap);
}

int link_unpack_bench(link_bench_t *m, const uint8_t *p, size_t len)
{
    if (!m || (!p && len)) return LINK_ERR_ARG;
    link_bench_t b;
    int rc = unpack_table(&b, BENCH, LF_COUNT(BENCH), p, len);
    if (rc) return rc;
    *m = b;
    return LINK_OK;
}

/* Command: u8 id, u32 arg. */
static const link_field_t COMMAND[] = {LF(link_command_t, id, 1), LF(link_command_t, arg, 4)};

int link_pack_command(const link_command_t *m, uint8_t *buf, size_t cap)
{
    if (!m || !buf) return LINK_ERR_ARG;
    return pack_table(m, COMMAND, LF_COUNT(COMMAND), buf, cap);
}

int link_unpack_command(link_command_t *m, const uint8_t *p, size_t len)
{
    if (!m || (!p && len)) return LINK_ERR_ARG;
    link_command_t c;
    int rc = unpack_table(&c, COMMAND, LF_COUNT(COMMAND), p, len);
    if (rc) return rc;
    *m = c;
    return LINK_OK;
}

/* Fault: u32 pc, lr, cfsr, hfsr, u8 n, u32 esc_ccr[n]. */
static const link_field_t FAULT[] = {
    LF(link_fault_t, pc, 4), LF(link_fault_t, lr, 4), LF(link_fault_t, cfsr, 4), LF(link_fault_t, hfsr, 4),
    LF(link_fault_t, n, 1),
};

int link_pack_fault(const link_fault_t *m, uint8_t *buf, size_t cap)
{
    if (!m || !buf) return LINK_ERR_ARG;
    if (m->n > LINK_MAX_ROTORS) return LINK_ERR_VALUE;
    link_wr_t w;
    link_wr_init(&w, buf, cap);
    put_fields(&w, m, FAULT, LF_COUNT(FAULT));
    for (unsigned i = 0; i < m->n; i++) link_put_u32(&w, m->esc_ccr[i]);
    return wr_result(&w);
}

int link_unpack_fault(link_fault_t *m, const uint8_t *p, size_t len)
{
    if (!m || (!p && len)) return LINK_ERR_ARG;
    link_fault_t f;
    memset(&f, 0, sizeof f);
    link_rd_t r;
    link_rd_init(&r, p, len);
    get_fields(&r, &f, FAULT, LF_COUNT(FAULT));
    if (r.err) return LINK_ERR_LENGTH;
    if (f.n > LINK_MAX_ROTORS) return LINK_ERR_VALUE;
    for (unsigned i = 0; i < f.n; i++) f.esc_ccr[i] = link_get_u32(&r);
    int rc = rd_result(&r);
    if (rc) return rc;
    *m = f;
    return LINK_OK;
}

/* ---- PIL flight messages ---- */

/* AIRFRAME: u16 offset, u8 n, n bytes. */
int link_pack_af_chunk(const link_af_chunk_t *m, uint8_t *buf, size_t cap)
{
    if (!m || !buf) return LINK_ERR_ARG;
    if (m->n > LINK_AF_CHUNK) return LINK_ERR_VALUE;
    link_wr_t w;
    link_wr_init(&w, buf, cap);
    link_put_u16(&w, m->offset);
    link_put_u8(&w, m->n);
    link_put_bytes(&w, m->bytes, m->n);
    return wr_result(&w);
}

int link_unpack_af_chunk(link_af_chunk_t *m, const uint8_t *p, size_t len)
{
    if (!m || (!p && len)) return LINK_ERR_ARG;
    link_af_chunk_t c;
    memset(&c, 0, sizeof c);
    link_rd_t r;
    link_rd_init(&r, p, len);
    c.offset = link_get_u16(&r);
    c.n = link_get_u8(&r);
    if (r.err) return LINK_ERR_LENGTH;
    if (c.n > LINK_AF_CHUNK) return LINK_ERR_VALUE;
    link_get_bytes(&r, c.bytes, c.n);
    int rc = rd_result(&r);
    if (rc) return rc;
    *m = c;
    return LINK_OK;
}

/* FC_START: u32 text_len, u16 text_crc, f32 dt_s (finite, > 0). */
static const link_field_t FC_START[] = {
    LF(link_fc_start_t, text_len, 4), LF(link_fc_start_t, text_crc, 2), LF(link_fc_start_t, dt_s, 4),
};

int link_pack_fc_start(const link_fc_start_t *m, uint8_t *buf, size_t cap)
{
    if (!m || !buf) return LINK_ERR_ARG;
    return pack_table(m, FC_START, LF_COUNT(FC_START), buf, cap);
}

int link_unpack_fc_start(link_fc_start_t *m, const uint8_t *p, size_t len)
{
    if (!m || (!p && len)) return LINK_ERR_ARG;
    link_fc_start_t c;
    int rc = unpack_table(&c, FC_START, LF_COUNT(FC_START), p, len);
    if (rc) return rc;
    if (!f32_finite(c.dt_s) || !(c.dt_s > 0.0f)) return LINK_ERR_VALUE;
    *m = c;
    return LINK_OK;
}

/* FC_READY: i32 rc, u32 line, u8 fc_ok, u8 n_rotors, u8 esc_proto, i8 esc_rc, u32 fc_bytes, msg[64]. */
static const link_field_t FC_READY[] = {
    LF(link_fc_ready_t, rc, 4), LF(link_fc_ready_t, line, 4), LF(link_fc_ready_t, fc_ok, 1),
    LF(link_fc_ready_t, n_rotors, 1), LF(link_fc_ready_t, esc_proto, 1), LF(link_fc_ready_t, esc_rc, 1),
    LF(link_fc_ready_t, fc_bytes, 4), LFA(link_fc_ready_t, msg, 1),
};
_Static_assert(sizeof(((link_fc_ready_t *)0)->msg) == LINK_FC_MSG, "msg[64] on the wire");

int link_pack_fc_ready(const link_fc_ready_t *m, uint8_t *buf, size_t cap)
{
    if (!m || !buf) return LINK_ERR_ARG;
    return pack_table(m, FC_READY, LF_COUNT(FC_READY), buf, cap);
}

int link_unpack_fc_ready(link_fc_ready_t *m, const uint8_t *p, size_t len)
{
    if (!m || (!p && len)) return LINK_ERR_ARG;
    link_fc_ready_t c;
    int rc = unpack_table(&c, FC_READY, LF_COUNT(FC_READY), p, len);
    if (rc) return rc;
    c.msg[LINK_FC_MSG - 1] = 0;
    if (c.n_rotors > LINK_MAX_ROTORS) return LINK_ERR_VALUE;
    *m = c;
    return LINK_OK;
}

/* FC_INPUT: u32 step; gyro[3] accel[3]; u8 ext_pos_new, pos[3]; u8 ext_vel_new, vel[3];
 * u8 ext_yaw_new, yaw; u32 rotor_speed_valid, rotor_speed[12]; vbat; cmd: u8 mode, arm,
 * link_alive, waypoint; p[3] v[3] a[3] yaw; u8 use_q; q_bw[4] rate[3] throttle. */
static const link_field_t FC_IN_HEAD[] = {
    LFA(fc_input_t, gyro_rad_s, 4), LFA(fc_input_t, accel_m_s2, 4), LF(fc_input_t, ext_pos_new, 1),
    LFA(fc_input_t, ext_pos_w_m, 4), LF(fc_input_t, ext_vel_new, 1), LFA(fc_input_t, ext_vel_w_m_s, 4),
    LF(fc_input_t, ext_yaw_new, 1), LF(fc_input_t, ext_yaw_rad, 4), LF(fc_input_t, rotor_speed_valid, 4),
    LFA(fc_input_t, rotor_speed_rad_s, 4),
};
/* after the 12 rotor speeds of the wire */
static const link_field_t FC_IN_TAIL[] = {
    LF(fc_input_t, vbat_v, 4), LF(fc_input_t, cmd.mode, 1), LF(fc_input_t, cmd.arm, 1),
    LF(fc_input_t, cmd.link_alive, 1), LF(fc_input_t, cmd.waypoint, 1), LFA(fc_input_t, cmd.p_w_m, 4),
    LFA(fc_input_t, cmd.v_w_m_s, 4), LFA(fc_input_t, cmd.a_w_m_s2, 4), LF(fc_input_t, cmd.yaw_rad, 4),
    LF(fc_input_t, cmd.use_q, 1), LFA(fc_input_t, cmd.q_bw, 4), LFA(fc_input_t, cmd.rate_b_rad_s, 4),
    LF(fc_input_t, cmd.throttle, 4),
};

int link_pack_fc_input(uint32_t step, const fc_input_t *in, uint8_t *buf, size_t cap)
{
    if (!in || !buf) return LINK_ERR_ARG;
    link_wr_t w;
    link_wr_init(&w, buf, cap);
    link_put_u32(&w, step);
    put_fields(&w, in, FC_IN_HEAD, LF_COUNT(FC_IN_HEAD));
    for (int i = AR_MAX_ROTORS; i < LINK_MAX_ROTORS; i++) link_put_f32(&w, 0.0f); /* the wire has 12 */
    put_fields(&w, in, FC_IN_TAIL, LF_COUNT(FC_IN_TAIL));
    return wr_result(&w);
}

int link_unpack_fc_input(uint32_t *step, fc_input_t *in, const uint8_t *p, size_t len)
{
    if (!step || !in || (!p && len)) return LINK_ERR_ARG;
    fc_input_t v;
    memset(&v, 0, sizeof v);
    link_rd_t r;
    link_rd_init(&r, p, len);
    uint32_t k = link_get_u32(&r);
    get_fields(&r, &v, FC_IN_HEAD, LF_COUNT(FC_IN_HEAD));
    for (int i = AR_MAX_ROTORS; i < LINK_MAX_ROTORS; i++) (void)link_get_f32(&r); /* an image built for fewer */
    get_fields(&r, &v, FC_IN_TAIL, LF_COUNT(FC_IN_TAIL));
    int rc = rd_result(&r);
    if (rc) return rc;
    *step = k;
    *in = v;
    return LINK_OK;
}

/* FC_OUTPUT: u32 step, u32 cycles, u8 n, duty[n], u16 dshot_value[n], pulse_us[n]. */
int link_pack_fc_output(uint32_t step, uint32_t cycles, const fc_output_t *o, uint8_t *buf, size_t cap)
{
    if (!o || !buf) return LINK_ERR_ARG;
    if (o->n_rotors < 0 || o->n_rotors > AR_MAX_ROTORS) return LINK_ERR_VALUE;
    unsigned n = (unsigned)o->n_rotors;
    link_wr_t w;
    link_wr_init(&w, buf, cap);
    link_put_u32(&w, step);
    link_put_u32(&w, cycles);
    link_put_u8(&w, (uint8_t)n);
    put_f32s(&w, o->duty, n);
    for (unsigned i = 0; i < n; i++) link_put_u16(&w, o->dshot_value[i]);
    put_f32s(&w, o->pulse_us, n);
    return wr_result(&w);
}

int link_unpack_fc_output(uint32_t *step, uint32_t *cycles, fc_output_t *o, const uint8_t *p, size_t len)
{
    if (!step || !cycles || !o || (!p && len)) return LINK_ERR_ARG;
    link_rd_t r;
    link_rd_init(&r, p, len);
    uint32_t k = link_get_u32(&r), cy = link_get_u32(&r);
    unsigned n = link_get_u8(&r);
    if (r.err) return LINK_ERR_LENGTH;
    if (n > AR_MAX_ROTORS) return LINK_ERR_VALUE;
    float duty[AR_MAX_ROTORS], pulse[AR_MAX_ROTORS];
    uint16_t dv[AR_MAX_ROTORS];
    get_f32s(&r, duty, n);
    for (unsigned i = 0; i < n; i++) dv[i] = link_get_u16(&r);
    get_f32s(&r, pulse, n);
    int rc = rd_result(&r);
    if (rc) return rc;
    *step = k;
    *cycles = cy;
    o->n_rotors = (int)n;
    memset(o->duty, 0, sizeof o->duty);
    memset(o->dshot_value, 0, sizeof o->dshot_value);
    memset(o->pulse_us, 0, sizeof o->pulse_us);
    memcpy(o->duty, duty, n * sizeof duty[0]);
    memcpy(o->dshot_value, dv, n * sizeof dv[0]);
    memcpy(o->pulse_us, pulse, n * sizeof pulse[0]);
    return LINK_OK;
}

/* FC_TLM part 0: u32 step, u8 0, u32 t_ms, u8 state reason mode ctl_mode, u32 sensor_faults,
 * u32 failed_rotors, u8 unmet saturated pos_ok airborne, floats q_est[4] p_est[3] v_est[3]
 * gyro_bias[3] ref_p[3] ref_v[3] q_d[4] att_err wrench_wanted[6] wrench_achieved[6]
 * dist_force[3] dist_torque[3] vbat.
 * Part 1: u32 step, u8 1, u8 n_rotors, phi_est[n], residual[n], u8 n_events, then per event
 * u32 t_ms, u8 kind from to reason, u32 arg. */
static const link_field_t FC_TLM0[] = {
    LF(fc_telemetry_t, t_ms, 4), LF(fc_telemetry_t, state, 1), LF(fc_telemetry_t, reason, 1),
    LF(fc_telemetry_t, mode, 1), LF(fc_telemetry_t, ctl_mode, 1), LF(fc_telemetry_t, sensor_faults, 4),
    LF(fc_telemetry_t, failed_rotors, 4), LF(fc_telemetry_t, unmet_axes, 1), LF(fc_telemetry_t, saturated, 1),
    LF(fc_telemetry_t, pos_ok, 1), LF(fc_telemetry_t, airborne, 1), LFA(fc_telemetry_t, q_est, 4),
    LFA(fc_telemetry_t, p_est_m, 4), LFA(fc_telemetry_t, v_est_m_s, 4), LFA(fc_telemetry_t, gyro_bias_rad_s, 4),
    LFA(fc_telemetry_t, ref_p_m, 4), LFA(fc_telemetry_t, ref_v_m_s, 4), LFA(fc_telemetry_t, q_d, 4),
    LF(fc_telemetry_t, att_err_rad, 4), LFA(fc_telemetry_t, wrench_wanted, 4),
    LFA(fc_telemetry_t, wrench_achieved, 4), LFA(fc_telemetry_t, dist_force_b_n, 4),
    LFA(fc_telemetry_t, dist_torque_b_nm, 4), LF(fc_telemetry_t, vbat_v, 4),
};
static const link_field_t TLM_EVENT[] = {
    LF(tlm_event_t, t_ms, 4), LF(tlm_event_t, kind, 1), LF(tlm_event_t, from, 1), LF(tlm_event_t, to, 1),
    LF(tlm_event_t, reason, 1), LF(tlm_event_t, arg, 4),
};

int link_pack_fc_tlm(uint32_t step, unsigned part, const fc_telemetry_t *t, uint8_t *buf, size_t cap)
{
    if (!t || !buf || part > 1) return LINK_ERR_ARG;
    link_wr_t w;
    link_wr_init(&w, buf, cap);
    link_put_u32(&w, step);
    link_put_u8(&w, (uint8_t)part);
    if (part == 0) {
        put_fields(&w, t, FC_TLM0, LF_COUNT(FC_TLM0));
        return wr_result(&w);
    }
    if (t->n_rotors < 0 || t->n_rotors > AR_MAX_ROTORS || t->n_events < 0 || t->n_events > TLM_EVENTS_PER_STEP)
        return LINK_ERR_VALUE;
    link_put_u8(&w, (uint8_t)t->n_rotors);
    put_f32s(&w, t->phi_est_rad_s, (size_t)t->n_rotors);
    put_f32s(&w, t->residual_rad_s, (size_t)t->n_rotors);
    link_put_u8(&w, (uint8_t)t->n_events);
    for (int e = 0; e < t->n_events; e++) put_fields(&w, &t->events[e], TLM_EVENT, LF_COUNT(TLM_EVENT));
    return wr_result(&w);
}

int link_unpack_fc_tlm(uint32_t *step, unsigned *part, fc_telemetry_t *t, const uint8_t *p, size_t len)
{
    if (!step || !part || !t || (!p && len)) return LINK_ERR_ARG;
    fc_telemetry_t v = *t;
    link_rd_t r;
    link_rd_init(&r, p, len);
    uint32_t k = link_get_u32(&r);
    unsigned pt = link_get_u8(&r);
    if (r.err) return LINK_ERR_LENGTH;
    if (pt > 1) return LINK_ERR_VALUE;
    if (pt == 0) {
        get_fields(&r, &v, FC_TLM0, LF_COUNT(FC_TLM0));
    } else {
        unsigned n = link_get_u8(&r);
        if (r.err) return LINK_ERR_LENGTH;
        if (n > AR_MAX_ROTORS) return LINK_ERR_VALUE;
        v.n_rotors = (int)n;
        memset(v.phi_est_rad_s, 0, sizeof v.phi_est_rad_s);
        memset(v.residual_rad_s, 0, sizeof v.residual_rad_s);
        get_f32s(&r, v.phi_est_rad_s, n);
        get_f32s(&r, v.residual_rad_s, n);
        unsigned ne = link_get_u8(&r);
        if (r.err) return LINK_ERR_LENGTH;
        if (ne > TLM_EVENTS_PER_STEP) return LINK_ERR_VALUE;
        v.n_events = (int)ne;
        memset(v.events, 0, sizeof v.events);
        for (unsigned e = 0; e < ne; e++) get_fields(&r, &v.events[e], TLM_EVENT, LF_COUNT(TLM_EVENT));
    }
    int rc = rd_result(&r);
    if (rc) return rc;
    *step = k;
    *part = pt;
    *t = v;
    return LINK_OK;
}

/* ---- bench mode messages (layouts in link_frame.h) ---- */

/* What the layout can carry: counts in range, known kinds, finite floats. The
 * ranges (duties in [0, 1], rates, times) are bench_start's (bench_cfg_check),
 * so the link code does not depend on the bench module. */
static bool bench_start_shape_ok(const bench_cfg_t *c)
{
    if (c->n_rotors < 1 || c->n_rotors > LINK_MAX_ROTORS || c->motor_mask > 0xFFFFu ||
        c->profile.n_segments < 1 || c->profile.n_segments > BENCH_MAX_SEGMENTS)
        return false;
    float lim[6] = {c->duty_max, c->ramp_down_per_s, c->abort_ramp_per_s, c->link_timeout_s, c->current_max_a,
                    c->vbat_min_v};
    if (!all_finite(lim, 6)) return false;
    for (int i = 0; i < c->profile.n_segments; i++) {
        const bench_segment_t *g = &c->profile.seg[i];
        float f[6] = {g->duty, g->time_s, g->hold_s, g->amp, g->f0_hz, g->f1_hz};
        if ((unsigned)g->kind >= (unsigned)BENCH_SEG_KIND_COUNT || !all_finite(f, 6)) return false;
    }
    return true;
}

int link_pack_bench_start(uint32_t t_us, const bench_cfg_t *c, uint8_t *buf, size_t cap)
{
    if (!c || !buf) return LINK_ERR_ARG;
    if (!bench_start_shape_ok(c)) return LINK_ERR_VALUE;
    link_wr_t w;
    link_wr_init(&w, buf, cap);
    link_put_u32(&w, t_us);
    link_put_u8(&w, (uint8_t)c->n_rotors);
    link_put_u16(&w, (uint16_t)c->motor_mask);
    link_put_f32(&w, c->duty_max);
    link_put_f32(&w, c->ramp_down_per_s);
    link_put_f32(&w, c->abort_ramp_per_s);
    link_put_f32(&w, c->link_timeout_s);
    link_put_f32(&w, c->current_max_a);
    link_put_f32(&w, c->vbat_min_v);
    link_put_u8(&w, (uint8_t)c->profile.n_segments);
    for (int i = 0; i < c->profile.n_segments; i++) {
        const bench_segment_t *g = &c->profile.seg[i];
        link_put_u8(&w, (uint8_t)g->kind);
        link_put_f32(&w, g->duty);
        link_put_f32(&w, g->hold_s);
        if (g->kind != BENCH_SEG_STEP) link_put_f32(&w, g->time_s);
        if (g->kind == BENCH_SEG_CHIRP) {
            link_put_f32(&w, g->amp);
            link_put_f32(&w, g->f0_hz);
            link_put_f32(&w, g->f1_hz);
        }
    }
    return wr_result(&w);
}

/* a float that must be finite: a NaN/Inf marks the reader bad (as a value error) */
static float get_fin(link_rd_t *r, bool *bad)
{
    float v = link_get_f32(r);
    if (!f32_finite(v)) *bad = true;
    return v;
}

int link_unpack_bench_start(uint32_t *t_us, bench_cfg_t *c, const uint8_t *p, size_t len)
{
    if (!t_us || !c || (!p && len)) return LINK_ERR_ARG;
    bench_cfg_t v;
    memset(&v, 0, sizeof v);
    link_rd_t r;
    link_rd_init(&r, p, len);
    bool bad = false;
    uint32_t t = link_get_u32(&r);
    v.n_rotors = link_get_u8(&r);
    v.motor_mask = link_get_u16(&r);
    float f[6];  /* the limits in their order on the wire, then each segment's floats */
    for (int k = 0; k < 6; k++) f[k] = get_fin(&r, &bad);
    v.duty_max = f[0];
    v.ramp_down_per_s = f[1];
    v.abort_ramp_per_s = f[2];
    v.link_timeout_s = f[3];
    v.current_max_a = f[4];
    v.vbat_min_v = f[5];
    unsigned n = link_get_u8(&r);
    if (r.err) return LINK_ERR_LENGTH;
    if (n < 1 || n > BENCH_MAX_SEGMENTS || v.n_rotors < 1 || v.n_rotors > LINK_MAX_ROTORS) return LINK_ERR_VALUE;
    for (unsigned i = 0; i < n; i++) {
        bench_segment_t *g = &v.profile.seg[i];
        unsigned kind = link_get_u8(&r);
        if (kind >= (unsigned)BENCH_SEG_KIND_COUNT) return r.err ? LINK_ERR_LENGTH : LINK_ERR_VALUE;
        /* duty, hold_s, [time_s], [amp, f0_hz, f1_hz] */
        int nf = kind == BENCH_SEG_STEP ? 2 : (kind == BENCH_SEG_RAMP ? 3 : 6);
        memset(f, 0, sizeof f);
        for (int k = 0; k < nf; k++) f[k] = get_fin(&r, &bad);
        g->kind = (bench_seg_kind_t)kind;
        g->duty = f[0];
        g->hold_s = f[1];
        g->time_s = f[2];
        g->amp = f[3];
        g->f0_hz = f[4];
        g->f1_hz = f[5];
    }
    v.profile.n_segments = (int)n;
    int rc = rd_result(&r);
    if (rc) return rc;
    if (bad) return LINK_ERR_VALUE;
    *t_us = t;
    *c = v;
    return LINK_OK;
}

int link_unpack_bench_stop(const uint8_t *p, size_t len)
{
    (void)p;
    return len == 0 ? LINK_OK : LINK_ERR_LENGTH;
}

int link_pack_bench_input(const bench_in_t *in, unsigned n, uint8_t *buf, size_t cap)
{
    if (!in || !buf) return LINK_ERR_ARG;
    if (n > LINK_MAX_ROTORS) return LINK_ERR_VALUE;
    link_wr_t w;
    link_wr_init(&w, buf, cap);
    link_put_u32(&w, in->t_us);
    link_put_u8(&w, in->link_frame ? LINK_BENCH_IN_LINK : 0u);
    link_put_f32(&w, in->vbat_v);
    link_put_f32(&w, in->current_a);
    link_put_u8(&w, (uint8_t)n);
    put_f32s(&w, in->erpm, n);
    return wr_result(&w);
}

int link_unpack_bench_input(bench_in_t *in, unsigned *n, const uint8_t *p, size_t len)
{
    if (!in || !n || (!p && len)) return LINK_ERR_ARG;
    bench_in_t v;
    memset(&v, 0, sizeof v);
    link_rd_t r;
    link_rd_init(&r, p, len);
    v.t_us = link_get_u32(&r);
    unsigned flags = link_get_u8(&r);
    v.vbat_v = link_get_f32(&r);
    v.current_a = link_get_f32(&r);
    unsigned k = link_get_u8(&r);
    if (r.err) return LINK_ERR_LENGTH;
    if (k > LINK_MAX_ROTORS || (flags & ~LINK_BENCH_IN_LINK)) return LINK_ERR_VALUE;
    v.link_frame = (int)(flags & LINK_BENCH_IN_LINK);
    for (unsigned i = k; i < AR_MAX_ROTORS; i++) v.erpm[i] = __builtin_nanf("");
    get_f32s(&r, v.erpm, k);
    int rc = rd_result(&r);
    if (rc) return rc;
    *in = v;
    *n = k;
    return LINK_OK;
}

static bool bench_log_ok(const bench_record_t *r)
{
    return r->state <= BENCH_ABORTED && r->abort_reason < BENCH_ABORT_COUNT && r->n_erpm >= 0 &&
           r->n_erpm <= BENCH_LOG_MOTORS && f32_finite(r->duty);
}

int link_pack_bench_log(const link_bench_log_t *m, uint8_t *buf, size_t cap)
{
    if (!m || !buf) return LINK_ERR_ARG;
    const bench_record_t *r = &m->rec;
    if (!bench_log_ok(r)) return LINK_ERR_VALUE;
    link_wr_t w;
    link_wr_init(&w, buf, cap);
    link_put_u32(&w, r->t_us);
    link_put_u16(&w, r->seq);
    link_put_u8(&w, (uint8_t)(r->state | (r->abort_reason << 4)));
    link_put_u16(&w, r->motor_mask);
    link_put_f32(&w, r->duty);
    link_put_f32(&w, r->vbat_v);
    link_put_f32(&w, r->current_a);
    link_put_u8(&w, (uint8_t)r->n_erpm);
    put_f32s(&w, r->erpm, (size_t)r->n_erpm);
    link_put_u8(&w, m->esc_disarmed);
    link_put_u16(&w, m->esc_value);
    return wr_result(&w);
}

int link_unpack_bench_log(link_bench_log_t *m, const uint8_t *p, size_t len)
{
    if (!m || (!p && len)) return LINK_ERR_ARG;
    link_bench_log_t v;
    memset(&v, 0, sizeof v);
    bench_record_t *r = &v.rec;
    link_rd_t rd;
    link_rd_init(&rd, p, len);
    r->t_us = link_get_u32(&rd);
    r->seq = link_get_u16(&rd);
    uint8_t st = link_get_u8(&rd);
    r->state = st & 0x0Fu;
    r->abort_reason = (uint8_t)(st >> 4);
    r->motor_mask = link_get_u16(&rd);
    r->duty = link_get_f32(&rd);
    r->vbat_v = link_get_f32(&rd);
    r->current_a = link_get_f32(&rd);
    r->n_erpm = link_get_u8(&rd);
    if (rd.err) return LINK_ERR_LENGTH;
    if (!bench_log_ok(r)) return LINK_ERR_VALUE;
    for (int k = r->n_erpm; k < BENCH_LOG_MOTORS; k++) r->erpm[k] = __builtin_nanf("");
    get_f32s(&rd, r->erpm, (size_t)r->n_erpm);
    v.esc_disarmed = link_get_u8(&rd);
    v.esc_value = link_get_u16(&rd);
    int rc = rd_result(&rd);
    if (rc) return rc;
    if (v.esc_disarmed > 1) return LINK_ERR_VALUE;
    *m = v;
    return LINK_OK;
}

/* ---- HITL and the loop status ---- */

/* HITL_START: u32 text_len, u16 text_crc, u16 rate_hz, u8 flags. */
static const link_field_t HITL_START[] = {
    LF(link_hitl_start_t, text_len, 4), LF(link_hitl_start_t, text_crc, 2), LF(link_hitl_start_t, rate_hz, 2),
    LF(link_hitl_start_t, flags, 1),
};

int link_pack_hitl_start(const link_hitl_start_t *m, uint8_t *buf, size_t cap)
{
    if (!m || !buf) return LINK_ERR_ARG;
    return pack_table(m, HITL_START, LF_COUNT(HITL_START), buf, cap);
}

int link_unpack_hitl_start(link_hitl_start_t *m, const uint8_t *p, size_t len)
{
    if (!m || (!p && len)) return LINK_ERR_ARG;
    link_hitl_start_t c;
    int rc = unpack_table(&c, HITL_START, LF_COUNT(HITL_START), p, len);
    if (rc) return rc;
    if (c.flags & ~LINK_HITL_F_ESC) return LINK_ERR_VALUE;
    *m = c;
    return LINK_OK;
}

/* HITL_READY: i32 rc, u32 line, u8 fc_ok, n_rotors, esc_proto, esc_driven, u16 rate_hz,
 * i8 imu_rot[9], u32 fc_bytes, msg[64]. */
static const link_field_t HITL_READY[] = {
    LF(link_hitl_ready_t, rc, 4),         LF(link_hitl_ready_t, line, 4),       LF(link_hitl_ready_t, fc_ok, 1),
    LF(link_hitl_ready_t, n_rotors, 1),   LF(link_hitl_ready_t, esc_proto, 1),  LF(link_hitl_ready_t, esc_driven, 1),
    LF(link_hitl_ready_t, rate_hz, 2),    LFA(link_hitl_ready_t, imu_rot, 1),   LF(link_hitl_ready_t, fc_bytes, 4),
    LFA(link_hitl_ready_t, msg, 1),
};

int link_pack_hitl_ready(const link_hitl_ready_t *m, uint8_t *buf, size_t cap)
{
    if (!m || !buf) return LINK_ERR_ARG;
    return pack_table(m, HITL_READY, LF_COUNT(HITL_READY), buf, cap);
}

int link_unpack_hitl_ready(link_hitl_ready_t *m, const uint8_t *p, size_t len)
{
    if (!m || (!p && len)) return LINK_ERR_ARG;
    link_hitl_ready_t c;
    int rc = unpack_table(&c, HITL_READY, LF_COUNT(HITL_READY), p, len);
    if (rc) return rc;
    c.msg[LINK_FC_MSG - 1] = 0;
    if (c.n_rotors > LINK_MAX_ROTORS || c.esc_driven > 1) return LINK_ERR_VALUE;
    for (int i = 0; i < 9; i++)
        if (c.imu_rot[i] < -1 || c.imu_rot[i] > 1) return LINK_ERR_VALUE;
    *m = c;
    return LINK_OK;
}

/* HITL_SAMPLE: u32 step, u32 t_us; gyro[3] accel[3] (sensor frame); vbat, ibat;
 * u32 erpm_valid, erpm[12]; u8 ext_pos_new, pos[3]; u8 ext_vel_new, vel[3];
 * u8 ext_yaw_new, yaw; cmd: u8 mode, arm, link_alive, land, waypoint;
 * p[3] v[3] a[3] yaw; u8 use_q; q_bw[4] rate[3] throttle.  (201 B) */
static const link_field_t HITL_HEAD[] = {
    LF(loop_sample_t, t_us, 4),   LFA(loop_sample_t, gyro_rad_s, 4), LFA(loop_sample_t, accel_m_s2, 4),
    LF(loop_sample_t, vbat_v, 4), LF(loop_sample_t, ibat_a, 4),      LF(loop_sample_t, erpm_valid, 4),
    LFA(loop_sample_t, erpm, 4),
};
static const link_field_t HITL_EXT[] = {
    LF(loop_sample_t, ext_pos_new, 1),    LFA(loop_sample_t, ext_pos_w_m, 4), LF(loop_sample_t, ext_vel_new, 1),
    LFA(loop_sample_t, ext_vel_w_m_s, 4), LF(loop_sample_t, ext_yaw_new, 1),  LF(loop_sample_t, ext_yaw_rad, 4),
};
static const link_field_t HITL_CMD[] = {
    LF(fc_cmd_t, mode, 1),      LF(fc_cmd_t, arm, 1),         LF(fc_cmd_t, link_alive, 1), LF(fc_cmd_t, land, 1),
    LF(fc_cmd_t, waypoint, 1),  LFA(fc_cmd_t, p_w_m, 4),      LFA(fc_cmd_t, v_w_m_s, 4),   LFA(fc_cmd_t, a_w_m_s2, 4),
    LF(fc_cmd_t, yaw_rad, 4),   LF(fc_cmd_t, use_q, 1),       LFA(fc_cmd_t, q_bw, 4),      LFA(fc_cmd_t, rate_b_rad_s, 4),
    LF(fc_cmd_t, throttle, 4),
};

int link_pack_hitl_sample(uint32_t step, const loop_sample_t *s, const fc_cmd_t *cmd, uint8_t *buf, size_t cap)
{
    if (!s || !cmd || !buf) return LINK_ERR_ARG;
    link_wr_t w;
    link_wr_init(&w, buf, cap);
    link_put_u32(&w, step);
    put_fields(&w, s, HITL_HEAD, LF_COUNT(HITL_HEAD));
    for (int i = AR_MAX_ROTORS; i < LINK_MAX_ROTORS; i++) link_put_f32(&w, 0.0f); /* the wire has 12 */
    put_fields(&w, s, HITL_EXT, LF_COUNT(HITL_EXT));
    put_fields(&w, cmd, HITL_CMD, LF_COUNT(HITL_CMD));
    return wr_result(&w);
}

int link_unpack_hitl_sample(uint32_t *step, loop_sample_t *s, fc_cmd_t *cmd, const uint8_t *p, size_t len)
{
    if (!step || !s || !cmd || (!p && len)) return LINK_ERR_ARG;
    loop_sample_t v;
    fc_cmd_t c;
    memset(&v, 0, sizeof v);
    memset(&c, 0, sizeof c);
    link_rd_t r;
    link_rd_init(&r, p, len);
    uint32_t k = link_get_u32(&r);
    get_fields(&r, &v, HITL_HEAD, LF_COUNT(HITL_HEAD));
    for (int i = AR_MAX_ROTORS; i < LINK_MAX_ROTORS; i++) (void)link_get_f32(&r); /* an image built for fewer */
    get_fields(&r, &v, HITL_EXT, LF_COUNT(HITL_EXT));
    get_fields(&r, &c, HITL_CMD, LF_COUNT(HITL_CMD));
    int rc = rd_result(&r);
    if (rc) return rc;
    *step = k;
    *s = v;
    *cmd = c;
    return LINK_OK;
}

/* FC_CMD: the command part of HITL_SAMPLE (78 B). */
int link_pack_fc_cmd(const fc_cmd_t *c, uint8_t *buf, size_t cap)
{
    if (!c || !buf) return LINK_ERR_ARG;
    return pack_table(c, HITL_CMD, LF_COUNT(HITL_CMD), buf, cap);
}

int link_unpack_fc_cmd(fc_cmd_t *c, const uint8_t *p, size_t len)
{
    if (!c || (!p && len)) return LINK_ERR_ARG;
    fc_cmd_t v;
    memset(&v, 0, sizeof v);
    int rc = unpack_table(&v, HITL_CMD, LF_COUNT(HITL_CMD), p, len);
    if (rc) return rc;
    *c = v;
    return LINK_OK;
}

/* LOOP_STATUS: u8 mode, fs_state, af_source, fc_ok; u16 rate_hz; i8 imu_rc; u8 led;
 * u32 periods, overruns, missed, late, worst_us, cycles_max, param_refused; airframe[16]. */
static const link_field_t LOOP_STATUS[] = {
    LF(link_loop_status_t, mode, 1),          LF(link_loop_status_t, fs_state, 1),
    LF(link_loop_status_t, af_source, 1),     LF(link_loop_status_t, fc_ok, 1),
    LF(link_loop_status_t, rate_hz, 2),       LF(link_loop_status_t, imu_rc, 1),
    LF(link_loop_status_t, led, 1),           LF(link_loop_status_t, periods, 4),
    LF(link_loop_status_t, overruns, 4),      LF(link_loop_status_t, missed, 4),
    LF(link_loop_status_t, late, 4),          LF(link_loop_status_t, worst_us, 4),
    LF(link_loop_status_t, cycles_max, 4),
    LF(link_loop_status_t, param_refused, 4), LFA(link_loop_status_t, airframe, 1),
};

int link_pack_loop_status(const link_loop_status_t *m, uint8_t *buf, size_t cap)
{
    if (!m || !buf) return LINK_ERR_ARG;
    return pack_table(m, LOOP_STATUS, LF_COUNT(LOOP_STATUS), buf, cap);
}

int link_unpack_loop_status(link_loop_status_t *m, const uint8_t *p, size_t len)
{
    if (!m || (!p && len)) return LINK_ERR_ARG;
    link_loop_status_t c;
    int rc = unpack_table(&c, LOOP_STATUS, LF_COUNT(LOOP_STATUS), p, len);
    if (rc) return rc;
    c.airframe[LINK_MAX_NAME - 1] = 0;
    if (c.mode > LINK_LOOP_BENCH || c.af_source > LINK_AF_UPLOADED) return LINK_ERR_VALUE;
    *m = c;
    return LINK_OK;
}

/* ---- the board's store and status ---- */

int link_unpack_status_req(const uint8_t *p, size_t len)
{
    (void)p;
    return len == 0 ? LINK_OK : LINK_ERR_LENGTH;
}

/* STORE_COMMIT: u32 text_len, u16 text_crc. */
static const link_field_t STORE_COMMIT[] = {
    LF(link_store_commit_t, text_len, 4), LF(link_store_commit_t, text_crc, 2),
};

int link_pack_store_commit(const link_store_commit_t *m, uint8_t *buf, size_t cap)
{
    if (!m || !buf) return LINK_ERR_ARG;
    return pack_table(m, STORE_COMMIT, LF_COUNT(STORE_COMMIT), buf, cap);
}

int link_unpack_store_commit(link_store_commit_t *m, const uint8_t *p, size_t len)
{
    if (!m || (!p && len)) return LINK_ERR_ARG;
    link_store_commit_t c;
    int rc = unpack_table(&c, STORE_COMMIT, LF_COUNT(STORE_COMMIT), p, len);
    if (rc) return rc;
    *m = c;
    return LINK_OK;
}

/* STORE_REPLY: u8 what, i32 rc, u32 line, u32 size, name[32], msg[64]. */
static const link_field_t STORE_REPLY[] = {
    LF(link_store_reply_t, what, 1), LF(link_store_reply_t, rc, 4), LF(link_store_reply_t, line, 4),
    LF(link_store_reply_t, size, 4), LFA(link_store_reply_t, name, 1), LFA(link_store_reply_t, msg, 1),
};
_Static_assert(sizeof(((link_store_reply_t *)0)->name) == LINK_AF_NAME, "name[32] on the wire");

int link_pack_store_reply(const link_store_reply_t *m, uint8_t *buf, size_t cap)
{
    if (!m || !buf) return LINK_ERR_ARG;
    if (m->what > LINK_STORE_COMMIT_DONE) return LINK_ERR_VALUE;
    return pack_table(m, STORE_REPLY, LF_COUNT(STORE_REPLY), buf, cap);
}

int link_unpack_store_reply(link_store_reply_t *m, const uint8_t *p, size_t len)
{
    if (!m || (!p && len)) return LINK_ERR_ARG;
    link_store_reply_t c;
    int rc = unpack_table(&c, STORE_REPLY, LF_COUNT(STORE_REPLY), p, len);
    if (rc) return rc;
    if (c.what > LINK_STORE_COMMIT_DONE) return LINK_ERR_VALUE;
    c.name[LINK_AF_NAME - 1] = 0;
    c.msg[LINK_STORE_MSG - 1] = 0;
    *m = c;
    return LINK_OK;
}

/* STATUS: u8 version, board[16], mcu[16], fw_version[16], u32 cpu_hz, u32 uptime_ms,
 * af_name[32], u32 af_bytes, u8 health, f32 loop_hz, u32 period_cycles,
 * u32 period_cycles_max, u32 overruns, f32 battery_v, f32 current_a, u8 fs_state,
 * u8 last_reason, u32 last_fault_pc (124 B). */
static const link_field_t STATUS[] = {
    LF(link_status_t, protocol_version, 1), LFA(link_status_t, board, 1), LFA(link_status_t, mcu, 1),
    LFA(link_status_t, fw_version, 1), LF(link_status_t, cpu_hz, 4), LF(link_status_t, uptime_ms, 4),
    LFA(link_status_t, af_name, 1), LF(link_status_t, af_bytes, 4), LF(link_status_t, health, 1),
    LF(link_status_t, loop_hz, 4), LF(link_status_t, period_cycles, 4), LF(link_status_t, period_cycles_max, 4),
    LF(link_status_t, overruns, 4), LF(link_status_t, battery_v, 4), LF(link_status_t, current_a, 4),
    LF(link_status_t, fs_state, 1), LF(link_status_t, last_reason, 1), LF(link_status_t, last_fault_pc, 4),
};
_Static_assert(sizeof(((link_status_t *)0)->fw_version) == LINK_FW_VERSION_LEN, "fw_version[16] on the wire");

/* finite, or NaN for "no reading" (an infinity is refused) */
static bool f32_finite_or_nan(float v)
{
    return f32_finite(v) || v != v;
}

int link_pack_status(const link_status_t *m, uint8_t *buf, size_t cap)
{
    if (!m || !buf) return LINK_ERR_ARG;
    if (!f32_finite(m->loop_hz) || !f32_finite_or_nan(m->battery_v) || !f32_finite_or_nan(m->current_a))
        return LINK_ERR_VALUE;
    return pack_table(m, STATUS, LF_COUNT(STATUS), buf, cap);
}

int link_unpack_status(link_status_t *m, const uint8_t *p, size_t len)
{
    if (!m || (!p && len)) return LINK_ERR_ARG;
    link_status_t c;
    int rc = unpack_table(&c, STATUS, LF_COUNT(STATUS), p, len);
    if (rc) return rc;
    if (!f32_finite(c.loop_hz) || !f32_finite_or_nan(c.battery_v) || !f32_finite_or_nan(c.current_a))
        return LINK_ERR_VALUE;
    c.board[LINK_MAX_NAME - 1] = c.mcu[LINK_MAX_NAME - 1] = 0;
    c.fw_version[LINK_FW_VERSION_LEN - 1] = 0;
    c.af_name[LINK_AF_NAME - 1] = 0;
    *m = c;
    return LINK_OK;
}
