/* firmware/rc/crsf.c - CRSF decoder and telemetry frames (crsf.h). */
#include <string.h>
#include "firmware/rc/crsf.h"

uint8_t crsf_crc8(const uint8_t *p, size_t n)
{
    uint8_t crc = 0;
    for (size_t i = 0; i < n; i++) {
        crc ^= p[i];
        for (int b = 0; b < 8; b++) crc = (uint8_t)((crc & 0x80u) ? ((unsigned)crc << 1) ^ 0xD5u : (unsigned)crc << 1);
    }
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
