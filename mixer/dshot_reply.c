/* mixer/dshot_reply.c - decode and encode the bidirectional-DShot answer
 * (line -> GCR -> 16 bits -> eRPM / EDT; the layers are in dshot_reply.h). */
#include "mixer/dshot_reply.h"
#include "model/fmath.h"

#define GCR_BAD 0xFFu

/* 5-bit GCR symbol -> nibble; GCR_BAD where no nibble maps. */
static const uint8_t gcr_nibble_of_symbol[32] = {
    GCR_BAD, GCR_BAD, GCR_BAD, GCR_BAD, GCR_BAD, GCR_BAD, GCR_BAD, GCR_BAD, /* 0x00-0x07 */
    GCR_BAD, 0x9,     0xA,     0xB,     GCR_BAD, 0xD,     0xE,     0xF,     /* 0x08-0x0F */
    GCR_BAD, GCR_BAD, 0x2,     0x3,     GCR_BAD, 0x5,     0x6,     0x7,     /* 0x10-0x17 */
    GCR_BAD, 0x0,     0x8,     0x1,     GCR_BAD, 0x4,     0xC,     GCR_BAD, /* 0x18-0x1F */
};

static const uint8_t gcr_symbol_of_nibble[16] = {
    0x19, 0x1B, 0x12, 0x13, 0x1D, 0x15, 0x16, 0x17,
    0x1A, 0x09, 0x0A, 0x0B, 0x1E, 0x0D, 0x0E, 0x0F,
};

uint32_t dshot_reply_gcr_of_line(uint32_t line)
{
    return (line ^ (line >> 1)) & 0xFFFFFu;
}

uint32_t dshot_reply_line_of_gcr(uint32_t gcr20)
{
    /* line bit i = XOR of gcr bits i..19 (start bit 20 low): inverse Gray code */
    uint32_t x = gcr20 & 0xFFFFFu;
    x ^= x >> 1;
    x ^= x >> 2;
    x ^= x >> 4;
    x ^= x >> 8;
    x ^= x >> 16;
    return x;
}

int dshot_reply_gcr_decode(uint32_t gcr20, uint16_t *frame16)
{
    uint32_t f = 0;
    for (int k = 3; k >= 0; k--) {
        uint8_t n = gcr_nibble_of_symbol[(gcr20 >> (5 * k)) & 0x1Fu];
        if (n == GCR_BAD) return DSHOT_REPLY_ERR_GCR;
        f = (f << 4) | n;
    }
    *frame16 = (uint16_t)f;
    return DSHOT_REPLY_OK;
}

uint32_t dshot_reply_gcr_encode(uint16_t frame16)
{
    uint32_t g = 0;
    for (int k = 3; k >= 0; k--)
        g = (g << 5) | gcr_symbol_of_nibble[(frame16 >> (4 * k)) & 0xFu];
    return g;
}

static int decode_line(uint32_t line, unsigned n_bits, int edt_enabled, dshot_reply_t *out)
{
    if (n_bits != DSHOT_REPLY_LINE_BITS || (line >> DSHOT_REPLY_LINE_BITS) != 0)
        return DSHOT_REPLY_ERR_LENGTH;
    if (line >> (DSHOT_REPLY_LINE_BITS - 1)) return DSHOT_REPLY_ERR_START;

    uint16_t f;
    if (dshot_reply_gcr_decode(dshot_reply_gcr_of_line(line), &f) != DSHOT_REPLY_OK)
        return DSHOT_REPLY_ERR_GCR;
    uint32_t x = (uint32_t)f ^ ((uint32_t)f >> 8);
    if (((x ^ (x >> 4)) & 0xFu) != 0xFu) return DSHOT_REPLY_ERR_CHECKSUM;

    uint16_t v = (uint16_t)(f >> 4);
    uint32_t e = v >> 9, m = v & 0x1FFu;
    dshot_reply_t r = {DSHOT_REPLY_ERPM, v, 0, 0.0f, 0, 0.0f};
    if (edt_enabled && e != 0 && !(m & 0x100u)) {
        r.kind = (dshot_reply_kind_t)e;
        r.edt_data = (uint8_t)m;
        r.edt_value = (float)r.edt_data;
        if (e == DSHOT_EDT_VOLTAGE) r.edt_value *= 0.25f;
    } else if (v != DSHOT_REPLY_STOPPED) {
        if (m == 0) return DSHOT_REPLY_ERR_PERIOD;
        r.period_us = m << e;                     /* 1 .. 65280 */
        r.erpm = 60.0e6f / (float)r.period_us;    /* 918 .. 6e7, finite */
    }
    *out = r;
    return DSHOT_REPLY_OK;
}

static void count(dshot_reply_stats_t *st, int err)
{
    if (!st) return;
    st->frames++;
    switch (err) {
    case DSHOT_REPLY_OK: st->ok++; break;
    case DSHOT_REPLY_ERR_LENGTH: st->err_length++; break;
    case DSHOT_REPLY_ERR_START: st->err_start++; break;
    case DSHOT_REPLY_ERR_EDGES: st->err_edges++; break;
    case DSHOT_REPLY_ERR_GCR: st->err_gcr++; break;
    case DSHOT_REPLY_ERR_CHECKSUM: st->err_checksum++; break;
    default: st->err_period++; break;
    }
}

int dshot_reply_decode(uint32_t line, unsigned n_bits, int edt_enabled, dshot_reply_t *out,
                       dshot_reply_stats_t *stats)
{
    int err = decode_line(line, n_bits, edt_enabled, out);
    count(stats, err);
    return err;
}

/* Edge times -> line levels: level k (low first) lasts round(dt / bit) bits. */
static int line_of_edges(const uint16_t *t, unsigned n, uint32_t bit, uint32_t *line)
{
    /* an even count ends on a rising edge: the last level is the idle high */
    if (n < 2 || n > DSHOT_REPLY_LINE_BITS || (n & 1u)) return DSHOT_REPLY_ERR_EDGES;
    if (bit < 4u || bit > 16384u) return DSHOT_REPLY_ERR_EDGES;
    uint32_t x = 0, bits = 0;
    for (unsigned k = 0; k + 1 < n; k++) {
        uint32_t dt = (uint16_t)(t[k + 1] - t[k]);
        uint32_t len = (dt + bit / 2u) / bit;
        if (len < 1u || len > 3u) return DSHOT_REPLY_ERR_EDGES; /* GCR has no longer runs */
        bits += len;
        /* only a last low level may reach bit 0: its rising edge is the return to idle */
        if (bits > DSHOT_REPLY_LINE_BITS || (bits == DSHOT_REPLY_LINE_BITS && k + 2 < n))
            return DSHOT_REPLY_ERR_EDGES;
        x = (x << len) | ((k & 1u) ? (1u << len) - 1u : 0u);
    }
    uint32_t rest = DSHOT_REPLY_LINE_BITS - bits; /* the high tail, 0 if the line ended low */
    *line = (x << rest) | ((1u << rest) - 1u);
    return DSHOT_REPLY_OK;
}

int dshot_reply_decode_edges(const uint16_t *edge_ticks, unsigned n_edges, uint32_t bit_ticks,
                             int edt_enabled, dshot_reply_t *out, dshot_reply_stats_t *stats)
{
    uint32_t line = 0;
    int err = line_of_edges(edge_ticks, n_edges, bit_ticks, &line);
    if (err == DSHOT_REPLY_OK) err = decode_line(line, DSHOT_REPLY_LINE_BITS, edt_enabled, out);
    count(stats, err);
    return err;
}

uint16_t dshot_reply_value_of_period(uint32_t period_us)
{
    if (period_us >= DSHOT_REPLY_PERIOD_MAX_US) return DSHOT_REPLY_STOPPED;
    if (period_us == 0) period_us = 1;
    uint32_t e = 0;
    while ((period_us >> e) > 0x1FFu) e++;   /* at most 7 */
    return (uint16_t)((e << 9) | (period_us >> e));
}

uint16_t dshot_reply_value_of_erpm(float erpm)
{
    if (!(erpm > 0.0f)) return DSHOT_REPLY_STOPPED;  /* also NaN */
    float period = 60.0e6f / erpm;                   /* +inf erpm -> 0 -> 1 us */
    if (!(period < (float)DSHOT_REPLY_PERIOD_MAX_US)) return DSHOT_REPLY_STOPPED;
    return dshot_reply_value_of_period((uint32_t)(period + 0.5f));
}

uint16_t dshot_reply_value_of_edt(dshot_reply_kind_t kind, uint8_t data)
{
    if (kind < DSHOT_EDT_TEMPERATURE || kind > DSHOT_EDT_STATUS) return DSHOT_REPLY_STOPPED;
    return (uint16_t)(((uint32_t)kind << 9) | data);
}

uint32_t dshot_reply_line_of_value(uint16_t value12)
{
    uint32_t v = value12 & 0xFFFu;
    uint32_t c = ~(v ^ (v >> 4) ^ (v >> 8)) & 0xFu;
    return dshot_reply_line_of_gcr(dshot_reply_gcr_encode((uint16_t)((v << 4) | c)));
}

float dshot_rad_s_of_erpm(float erpm, int motor_poles)
{
    if (motor_poles < 2 || (motor_poles & 1)) return 0.0f;
    /* 2 pi / 60 = pi / 30 rad/s per rev/min */
    return erpm * (FM_PI_F / 30.0f) / (float)(motor_poles / 2);
}
