/* firmware/rc/crsf.c - CRSF decoder and telemetry frames (crsf.h). */
#include <string.h>
#include "firmware/rc/crsf.h"

/* CRC-8 poly 0xD5 of each byte value (entry i: i shifted through 8 steps of
 * "shift left, xor 0xD5 when the top bit falls out"): one lookup a byte */
static const uint8_t CRC8_D5[256] = {
    0x00, 0xD5, 0x7F, 0xAA, 0xFE, 0x2B, 0x81, 0x54, 0x29, 0xFC, 0x56, 0x83,
    0xD7, 0x02, 0xA8, 0x7D, 0x52, 0x87, 0x2D, 0xF8, 0xAC, 0x79, 0xD3, 0x06,
    0x7B, 0xAE, 0x04, 0xD1, 0x85, 0x50, 0xFA, 0x2F, 0xA4, 0x71, 0xDB, 0x0E,
    0x5A, 0x8F, 0x25, 0xF0, 0x8D, 0x58, 0xF2, 0x27, 0x73, 0xA6, 0x0C, 0xD9,
    0xF6, 0x23, 0x89, 0x5C, 0x08, 0xDD, 0x77, 0xA2, 0xDF, 0x0A, 0xA0, 0x75,
    0x21, 0xF4, 0x5E, 0x8B, 0x9D, 0x48, 0xE2, 0x37, 0x63, 0xB6, 0x1C, 0xC9,
    0xB4, 0x61, 0xCB, 0x1E, 0x4A, 0x9F, 0x35, 0xE0, 0xCF, 0x1A, 0xB0, 0x65,
    0x31, 0xE4, 0x4E, 0x9B, 0xE6, 0x33, 0x99, 0x4C, 0x18, 0xCD, 0x67, 0xB2,
    0x39, 0xEC, 0x46, 0x93, 0xC7, 0x12, 0xB8, 0x6D, 0x10, 0xC5, 0x6F, 0xBA,
    0xEE, 0x3B, 0x91, 0x44, 0x6B, 0xBE, 0x14, 0xC1, 0x95, 0x40, 0xEA, 0x3F,
    0x42, 0x97, 0x3D, 0xE8, 0xBC, 0x69, 0xC3, 0x16, 0xEF, 0x3A, 0x90, 0x45,
    0x11, 0xC4, 0x6E, 0xBB, 0xC6, 0x13, 0xB9, 0x6C, 0x38, 0xED, 0x47, 0x92,
    0xBD, 0x68, 0xC2, 0x17, 0x43, 0x96, 0x3C, 0xE9, 0x94, 0x41, 0xEB, 0x3E,
    0x6A, 0xBF, 0x15, 0xC0, 0x4B, 0x9E, 0x34, 0xE1, 0xB5, 0x60, 0xCA, 0x1F,
    0x62, 0xB7, 0x1D, 0xC8, 0x9C, 0x49, 0xE3, 0x36, 0x19, 0xCC, 0x66, 0xB3,
    0xE7, 0x32, 0x98, 0x4D, 0x30, 0xE5, 0x4F, 0x9A, 0xCE, 0x1B, 0xB1, 0x64,
    0x72, 0xA7, 0x0D, 0xD8, 0x8C, 0x59, 0xF3, 0x26, 0x5B, 0x8E, 0x24, 0xF1,
    0xA5, 0x70, 0xDA, 0x0F, 0x20, 0xF5, 0x5F, 0x8A, 0xDE, 0x0B, 0xA1, 0x74,
    0x09, 0xDC, 0x76, 0xA3, 0xF7, 0x22, 0x88, 0x5D, 0xD6, 0x03, 0xA9, 0x7C,
    0x28, 0xFD, 0x57, 0x82, 0xFF, 0x2A, 0x80, 0x55, 0x01, 0xD4, 0x7E, 0xAB,
    0x84, 0x51, 0xFB, 0x2E, 0x7A, 0xAF, 0x05, 0xD0, 0xAD, 0x78, 0xD2, 0x07,
    0x53, 0x86, 0x2C, 0xF9,
};

uint8_t crsf_crc8(const uint8_t *p, size_t n)
{
    uint8_t crc = 0;
    for (size_t i = 0; i < n; i++) crc = CRC8_D5[crc ^ p[i]];
    return crc;
}

uint16_t crsf_value_to_us(uint16_t v)
{
    /* 988 + (v - 172) * 1024 / 1639, rounded to nearest (v in 0..2047: 881..2159) */
    int32_t num = ((int32_t)v - (int32_t)CRSF_CH_MIN) * 1024;
    int32_t q = num >= 0 ? (num + 819) / 1639 : -((-num + 819) / 1639);
    return (uint16_t)(988 + q);
}

void crsf_init(crsf_decoder_t *d)
{
    memset(d, 0, sizeof *d);
    d->last.lq = RC_LQ_NONE;
    for (int i = 0; i < RC_MAX_CHANNELS; i++) d->last.us[i] = 1500;
}

/* payload size a known type must have (0: any) */
static uint8_t payload_size(uint8_t type)
{
    if (type == CRSF_TYPE_RC_CHANNELS) return CRSF_RC_PAYLOAD;
    if (type == CRSF_TYPE_LINK_STATS) return CRSF_LINK_STATS_PAYLOAD;
    return 0;
}

/* drop buf[0] (a sync that led nowhere) and keep the rest for the search */
static void drop_first(crsf_decoder_t *d)
{
    memmove(d->buf, d->buf + 1, (size_t)d->n - 1u);
    d->n--;
}

static crsf_result_t take_frame(crsf_decoder_t *d, uint32_t t_us)
{
    const uint8_t *f = d->buf;
    uint8_t type = f[2];
    const uint8_t *p = f + 3;
    d->cnt.frames++;
    if (type == CRSF_TYPE_RC_CHANNELS) {
        uint32_t acc = 0;
        int bits = 0, k = 0;
        for (int i = 0; i < (int)CRSF_RC_PAYLOAD && k < RC_MAX_CHANNELS; i++) {
            acc |= (uint32_t)p[i] << bits;
            bits += 8;
            while (bits >= 11 && k < RC_MAX_CHANNELS) {
                d->last.us[k++] = crsf_value_to_us((uint16_t)(acc & 0x7FFu));
                acc >>= 11;
                bits -= 11;
            }
        }
        d->last.t_us = t_us;
        d->last.failsafe = 0;
        d->last.frame_lost = 0;
        d->cnt.channel_frames++;
        return CRSF_GOT_CHANNELS;
    }
    if (type == CRSF_TYPE_LINK_STATS) {
        uint8_t ant = p[4] ? 1 : 0;
        d->last.rssi_dbm = (int16_t)-(int16_t)p[ant];
        d->last.lq = p[2] > 100 ? 100 : p[2];
        d->last.snr_db = (int8_t)p[3];
        d->last.rf_mode = p[5];
        d->have_lq = 1;
        return CRSF_GOT_LINK_STATS;
    }
    return CRSF_GOT_OTHER;
}

crsf_result_t crsf_feed(crsf_decoder_t *d, uint8_t byte, uint32_t t_us)
{
    if (d->n > 0 && (uint32_t)(t_us - d->t_last_us) > CRSF_GAP_US) {
        /* a frame cut short by a gap: nothing held can continue after it */
        if (!d->hunting && d->buf[0] == CRSF_SYNC) d->cnt.malformed++;
        d->n = 0;
        d->hunting = 0;
    }
    d->t_last_us = t_us;
    d->buf[d->n++] = byte; /* n < CRSF_MAX_FRAME here: a frame of len + 2 <= 64 is taken or dropped */
    /* the held bytes start a frame, or are searched for one; a candidate that
     * fails while searching (a false sync inside dropped bytes) is not counted */
    for (;;) {
        while (d->n > 0 && d->buf[0] != CRSF_SYNC) { drop_first(d); d->hunting = 1; }
        if (d->n < 2) return CRSF_NONE;
        uint8_t len = d->buf[1];
        uint8_t want = d->n >= 3 ? payload_size(d->buf[2]) : 0;
        if (len < CRSF_LEN_MIN || len > CRSF_LEN_MAX || (want && len != want + 2u)) {
            if (!d->hunting) d->cnt.malformed++;
            drop_first(d);
            d->hunting = 1;
            continue;
        }
        if (d->n < (unsigned)len + 2u) return CRSF_NONE;
        if (crsf_crc8(d->buf + 2, (size_t)len - 1u) != d->buf[len + 1]) {
            if (!d->hunting) d->cnt.crc_errors++;
            drop_first(d);
            d->hunting = 1;
            continue;
        }
        if (d->hunting) { d->cnt.resyncs++; d->hunting = 0; }
        crsf_result_t r = take_frame(d, t_us);
        d->n = 0;
        return r;
    }
}

/* ---- telemetry ---- */

size_t crsf_frame_build(uint8_t type, const uint8_t *payload, size_t n, uint8_t *out, size_t cap)
{
    if (n + 2u > CRSF_LEN_MAX || cap < n + 4u) return 0;
    out[0] = CRSF_SYNC;
    out[1] = (uint8_t)(n + 2u);
    out[2] = type;
    if (n) memcpy(out + 3, payload, n);
    out[3 + n] = crsf_crc8(out + 2, n + 1u);
    return n + 4u;
}

static void put_be16(uint8_t *p, uint16_t v) { p[0] = (uint8_t)(v >> 8); p[1] = (uint8_t)v; }

/* x / unit rounded into [lo, hi] (NaN: lo) */
static int32_t scaled(float x, float per_unit, int32_t lo, int32_t hi)
{
    float v = x * per_unit;
    if (!(v > (float)lo)) return lo;
    if (v >= (float)hi) return hi;
    return (int32_t)(v + (v >= 0.0f ? 0.5f : -0.5f));
}

size_t crsf_tlm_battery(float voltage_v, float current_a, uint32_t used_mah, uint8_t remaining_pct,
                        uint8_t *out, size_t cap)
{
    uint8_t p[8];
    put_be16(p, (uint16_t)scaled(voltage_v, 10.0f, 0, 65535));
    put_be16(p + 2, (uint16_t)scaled(current_a, 10.0f, 0, 65535));
    if (used_mah > 0xFFFFFFu) used_mah = 0xFFFFFFu;
    p[4] = (uint8_t)(used_mah >> 16);
    p[5] = (uint8_t)(used_mah >> 8);
    p[6] = (uint8_t)used_mah;
    p[7] = remaining_pct > 100 ? 100 : remaining_pct;
    return crsf_frame_build(CRSF_TYPE_BATTERY, p, sizeof p, out, cap);
}

size_t crsf_tlm_attitude(float pitch_rad, float roll_rad, float yaw_rad, uint8_t *out, size_t cap)
{
    uint8_t p[6];
    put_be16(p, (uint16_t)(int16_t)scaled(pitch_rad, 10000.0f, -32768, 32767));
    put_be16(p + 2, (uint16_t)(int16_t)scaled(roll_rad, 10000.0f, -32768, 32767));
    put_be16(p + 4, (uint16_t)(int16_t)scaled(yaw_rad, 10000.0f, -32768, 32767));
    return crsf_frame_build(CRSF_TYPE_ATTITUDE, p, sizeof p, out, cap);
}

size_t crsf_tlm_flight_mode(const char *mode, uint8_t *out, size_t cap)
{
    uint8_t p[16];
    size_t n = 0;
    while (mode[n] && n < 15) { p[n] = (uint8_t)mode[n]; n++; }
    p[n++] = 0;
    return crsf_frame_build(CRSF_TYPE_FLIGHT_MODE, p, n, out, cap);
}

void crsf_tlm_init(crsf_tlm_t *t, float capacity_mah)
{
    memset(t, 0, sizeof *t);
    t->capacity_mah = capacity_mah > 0.0f ? capacity_mah : 0.0f;
}

void crsf_tlm_account(crsf_tlm_t *t, float ibat_a, float dt_s)
{
    if (!(ibat_a > 0.0f && ibat_a < 1000.0f)) return;
    t->used_frac_mah += ibat_a * dt_s * (1000.0f / 3600.0f);
    if (t->used_frac_mah >= 1.0f) {
        uint32_t whole = (uint32_t)t->used_frac_mah;
        t->used_mah += whole;
        t->used_frac_mah -= (float)whole;
    }
}

void crsf_flight_mode_str(uint8_t mode, int armed, int failsafe, char out[16])
{
    static const char *const names[3] = {"POS", "ANGL", "ACRO"}; /* fc_mode_t order */
    const char *m = failsafe ? "!FS!" : (mode < 3 ? names[mode] : "WAIT");
    size_t n = 0;
    while (m[n]) { out[n] = m[n]; n++; }
    if (!armed) out[n++] = '*';
    out[n] = 0;
}

static uint8_t remaining_pct(crsf_tlm_t *t, float v)
{
    float pct;
    if (t->capacity_mah > 0.0f) {
        pct = 100.0f * (1.0f - ((float)t->used_mah + t->used_frac_mah) / t->capacity_mah);
    } else {
        if (!t->cells && v > 3.0f) t->cells = (uint8_t)(v / 4.25f) + 1u;
        if (!t->cells) return 0;
        pct = 100.0f * (v / (float)t->cells - 3.5f) / 0.7f;
    }
    if (!(pct > 0.0f)) return 0;
    return pct >= 100.0f ? 100 : (uint8_t)(pct + 0.5f);
}

size_t crsf_tlm_next(crsf_tlm_t *t, const crsf_tlm_in_t *in, uint8_t *out, size_t cap)
{
    uint8_t slot = t->slot;
    t->slot = (uint8_t)((slot + 1u) % 3u);
    if (slot == 0) {
        float i = in->ibat_a == in->ibat_a ? in->ibat_a : 0.0f;
        return crsf_tlm_battery(in->vbat_v, i, t->used_mah + (t->used_frac_mah >= 0.5f ? 1u : 0u), remaining_pct(t, in->vbat_v), out,
                                cap);
    }
    if (slot == 1) return crsf_tlm_attitude(in->pitch_rad, in->roll_rad, in->yaw_rad, out, cap);
    char m[16];
    crsf_flight_mode_str(in->mode, in->armed, in->failsafe, m);
    return crsf_tlm_flight_mode(m, out, cap);
}
