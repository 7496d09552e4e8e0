/* firmware/settings.c - the parameter store's blob (settings.h). */
#include "firmware/settings.h"

#include <string.h>

bool settings_rate_ok(uint32_t hz)
{
    return hz == 1000u || hz == 2000u || hz == 4000u || hz == 8000u;
}

static uint32_t get_le(const uint8_t *p, unsigned n)
{
    uint32_t v = 0;
    for (unsigned i = 0; i < n; i++) v |= (uint32_t)p[i] << (8u * i);
    return v;
}

static void put_le(uint8_t *p, uint32_t v, unsigned n)
{
    for (unsigned i = 0; i < n; i++) p[i] = (uint8_t)(v >> (8u * i));
}

int settings_parse(const uint8_t *blob, size_t len, settings_t *s)
{
    if (!blob || !s || len == 0) return -1;
    if (len < SETTINGS_HEADER_BYTES || get_le(blob, 4) != SETTINGS_MAGIC) {
        s->loop_rate_hz = SETTINGS_RATE_DEFAULT_HZ;  /* bare airframe text */
        s->text = (const char *)blob;
        s->text_len = len;
        return 0;
    }
    uint32_t rate = get_le(blob + 4, 2), text_len = get_le(blob + 8, 4);
    if (!settings_rate_ok(rate) || get_le(blob + 6, 2) != 0 || text_len != len - SETTINGS_HEADER_BYTES) return -1;
    s->loop_rate_hz = (uint16_t)rate;
    s->text = (const char *)blob + SETTINGS_HEADER_BYTES;
    s->text_len = text_len;
    return 0;
}

int settings_pack(uint8_t *buf, size_t cap, const settings_t *s)
{
    if (!buf || !s || !settings_rate_ok(s->loop_rate_hz) || (s->text_len && !s->text) ||
        s->text_len > cap || cap - s->text_len < SETTINGS_HEADER_BYTES)
        return -1;
    if (s->text != (const char *)buf + SETTINGS_HEADER_BYTES && s->text_len)
        memmove(buf + SETTINGS_HEADER_BYTES, s->text, s->text_len);
    put_le(buf, SETTINGS_MAGIC, 4);
    put_le(buf + 4, s->loop_rate_hz, 2);
    put_le(buf + 6, 0, 2);
    put_le(buf + 8, (uint32_t)s->text_len, 4);
    return (int)(SETTINGS_HEADER_BYTES + s->text_len);
}
