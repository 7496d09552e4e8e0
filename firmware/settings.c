/* firmware/settings.c - the settings area of the stored blob (settings.h). */
#include "firmware/settings.h"

bool settings_rate_ok(uint32_t hz)
{
    return hz == 1000u || hz == 2000u || hz == 4000u || hz == 8000u;
}

uint16_t settings_loop_rate(const uint8_t *area, size_t len)
{
    if (!area || len < 2) return SETTINGS_RATE_DEFAULT_HZ;
    uint32_t hz = (uint32_t)area[0] | (uint32_t)area[1] << 8;
    return settings_rate_ok(hz) ? (uint16_t)hz : (uint16_t)SETTINGS_RATE_DEFAULT_HZ;
}

size_t settings_put(uint8_t *area, size_t cap, uint32_t loop_rate_hz)
{
    if (!area || cap < SETTINGS_AREA_BYTES || !settings_rate_ok(loop_rate_hz)) return 0;
    area[0] = (uint8_t)loop_rate_hz;
    area[1] = (uint8_t)(loop_rate_hz >> 8);
    return SETTINGS_AREA_BYTES;
}
