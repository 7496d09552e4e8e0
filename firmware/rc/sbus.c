/* firmware/rc/sbus.c - SBUS decoder (sbus.h). */
#include <string.h>
#include "firmware/rc/sbus.h"

uint16_t sbus_value_to_us(uint16_t v) { return (uint16_t)(880u + (5u * (uint32_t)v + 4u) / 8u); }

int sbus_end_byte_ok(uint8_t b) { return (b & 0x0Fu) == 0x00u || (b & 0x0Fu) == 0x04u; }

void sbus_init(sbus_decoder_t *d)
{
    memset(d, 0, sizeof *d);
    d->last.lq = RC_LQ_NONE;
    for (int i = 0; i < RC_MAX_CHANNELS; i++) d->last.us[i] = 1500;
}

static void drop_first(sbus_decoder_t *d)
{
    memmove(d->buf, d->buf + 1, (size_t)d->n - 1u);
    d->n--;
    d->hunting = 1;
}

static void take_frame(sbus_decoder_t *d, uint32_t t_us)
{
    const uint8_t *p = d->buf + 1;
    uint32_t acc = 0;
    int bits = 0, k = 0;
    for (int i = 0; i < 22 && k < RC_MAX_CHANNELS; i++) {
        acc |= (uint32_t)p[i] << bits;
        bits += 8;
        while (bits >= 11 && k < RC_MAX_CHANNELS) {
            d->last.us[k++] = sbus_value_to_us((uint16_t)(acc & 0x7FFu));
            acc >>= 11;
            bits -= 11;
        }
    }
    uint8_t fl = d->buf[23];
    d->last.ch17 = (fl & SBUS_FLAG_CH17) ? 1 : 0;
    d->last.ch18 = (fl & SBUS_FLAG_CH18) ? 1 : 0;
    d->last.frame_lost = (fl & SBUS_FLAG_FRAME_LOST) ? 1 : 0;
    d->last.failsafe = (fl & SBUS_FLAG_FAILSAFE) ? 1 : 0;
    d->last.t_us = t_us;
    d->cnt.frames++;
    d->cnt.channel_frames++;
}

int sbus_feed(sbus_decoder_t *d, uint8_t byte, uint32_t t_us)
{
    int gap = (uint32_t)(t_us - d->t_last_us) > SBUS_GAP_US;
    if (d->n > 0 && gap) {
        if (!d->hunting && d->buf[0] == SBUS_START) d->cnt.malformed++; /* cut short by a gap */
        d->n = 0;           /* what is held came before the gap: none of it starts this frame */
        d->hunting = 0;
    }
    d->t_last_us = t_us;
    d->buf[d->n++] = byte;
    for (;;) {
        while (d->n > 0 && d->buf[0] != SBUS_START) drop_first(d);
        if (d->n == 0) return 0;
        if (d->n < SBUS_FRAME_LEN) return 0;
        if (!sbus_end_byte_ok(d->buf[SBUS_FRAME_LEN - 1])) {
            if (!d->hunting) d->cnt.malformed++;
            drop_first(d);
            continue;
        }
        if (d->hunting) { d->cnt.resyncs++; d->hunting = 0; }
        take_frame(d, t_us);
        d->n = 0;
        return 1;
    }
}
