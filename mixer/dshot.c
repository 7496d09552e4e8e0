/* mixer/dshot.c - DShot command frames, command rules, bit timing and the DMA
 * compare buffer (formats in dshot.h). */
#include "mixer/dshot.h"
#include "mixer/esc_protocol.h"

uint16_t dshot_checksum(uint16_t d12, int bidir)
{
    uint16_t c = (uint16_t)(d12 ^ (d12 >> 4) ^ (d12 >> 8));
    if (bidir) c = (uint16_t)~c;
    return (uint16_t)(c & 0xFu);
}

uint16_t dshot_frame(uint16_t value, int telemetry, int bidir)
{
    if (value > DSHOT_THROTTLE_MAX) value = DSHOT_VALUE_STOP;
    uint16_t d12 = (uint16_t)((value << 1) | (telemetry ? 1u : 0u));
    return (uint16_t)((d12 << 4) | dshot_checksum(d12, bidir));
}

uint16_t dshot_command_frame(dshot_cmd_t cmd, int bidir)
{
    uint16_t v = (uint16_t)cmd;
    if (v > DSHOT_CMD_MAX) v = DSHOT_VALUE_STOP; /* never let a "command" become throttle */
    return dshot_frame(v, 1, bidir);
}

dshot_cmd_rule_t dshot_cmd_rule(dshot_cmd_t cmd)
{
    dshot_cmd_rule_t r = {1, 1, 1000, 1000};
    switch (cmd) {
    case DSHOT_CMD_BEEP1: case DSHOT_CMD_BEEP2: case DSHOT_CMD_BEEP3:
    case DSHOT_CMD_BEEP4: case DSHOT_CMD_BEEP5:
        r.wait_after_us = 100000; /* the beep must finish (260..1020 ms on BLHeli_32: caller may wait longer) */
        break;
    case DSHOT_CMD_ESC_INFO:
        r.wait_after_us = 12000;
        break;
    case DSHOT_CMD_SAVE_SETTINGS:
        r.repeat = 10;
        r.wait_after_us = 35000;
        break;
    case DSHOT_CMD_SPIN_DIRECTION_1: case DSHOT_CMD_SPIN_DIRECTION_2:
    case DSHOT_CMD_3D_MODE_OFF: case DSHOT_CMD_3D_MODE_ON:
    case DSHOT_CMD_EXTENDED_TELEMETRY_ENABLE: case DSHOT_CMD_EXTENDED_TELEMETRY_DISABLE:
    case DSHOT_CMD_SPIN_DIRECTION_NORMAL: case DSHOT_CMD_SPIN_DIRECTION_REVERSED:
        r.repeat = 10;
        break;
    default:
        break;
    }
    return r;
}

float dshot_duty_of_value(uint16_t value)
{
    if (value <= DSHOT_THROTTLE_MIN) return 0.0f;
    if (value >= DSHOT_THROTTLE_MAX) return 1.0f;
    return (float)(value - DSHOT_THROTTLE_MIN) / 1999.0f;
}

int dshot_frame_parse(uint16_t frame, int bidir, uint16_t *value, int *telemetry)
{
    uint16_t d12 = (uint16_t)(frame >> 4);
    if ((frame & 0xFu) != dshot_checksum(d12, bidir)) return DSHOT_ERR_CHECKSUM;
    *value = (uint16_t)(d12 >> 1);
    *telemetry = (int)(d12 & 1u);
    return DSHOT_OK;
}

int dshot_timing_init(dshot_timing_t *t, af_esc_protocol_t p, uint32_t timer_clock_hz)
{
    const esc_protocol_info_t *info = esc_protocol_info(p);
    if (!info || !info->is_dshot) return DSHOT_ERR_PROTOCOL;
    uint32_t rate = info->bit_rate_hz;
    uint32_t bit = timer_clock_hz / rate;
    if (timer_clock_hz % rate >= rate - rate / 2) bit++; /* round to nearest, no overflow */
    if (bit < DSHOT_MIN_BIT_TICKS || bit > 65535u) return DSHOT_ERR_CLOCK;
    t->bit_ticks = (uint16_t)bit;
    t->t0h_ticks = (uint16_t)((3u * bit + 4u) / 8u);  /* 0.375 T, half up */
    t->t1h_ticks = (uint16_t)((3u * bit + 2u) / 4u);  /* 0.75 T */
    t->reply_bit_ticks = (uint16_t)((4u * bit + 2u) / 5u); /* reply at 5/4 the bit rate */
    return DSHOT_OK;
}

void dshot_dma_fill(const dshot_timing_t *t, uint16_t frame, uint16_t *buf, unsigned stride)
{
    /* runs per motor per loop: branch-free, a nibble per pass, MSB first */
    const uint32_t t0 = t->t0h_ticks, dt = (uint32_t)t->t1h_ticks - t->t0h_ticks;
    for (int shift = 12; shift >= 0; shift -= 4, buf += 4 * stride) {
        uint32_t nib = (uint32_t)frame >> shift;
        buf[0] = (uint16_t)(t0 + ((nib >> 3) & 1u) * dt);
        buf[stride] = (uint16_t)(t0 + ((nib >> 2) & 1u) * dt);
        buf[2 * stride] = (uint16_t)(t0 + ((nib >> 1) & 1u) * dt);
        buf[3 * stride] = (uint16_t)(t0 + (nib & 1u) * dt);
    }
    for (unsigned i = DSHOT_FRAME_BITS; i < DSHOT_DMA_LEN; i++, buf += stride)
        *buf = 0;
}
