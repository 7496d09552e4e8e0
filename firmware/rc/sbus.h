/* firmware/rc/sbus.h - FrSky/Futaba SBUS decoder.
 *
 * 100000 baud 8E2, inverted on the wire (the board's hardware inverter, or
 * the UART's own inversion, undoes that before the bytes get here; the board
 * file says which UART has one). A frame is 25 bytes:
 *   [0x0F][22 bytes: 16 channels of 11 bits, LSB first][flags][end]
 * flags: bit 0 channel 17, bit 1 channel 18, bit 2 frame lost, bit 3 failsafe;
 * end 0x00 (SBUS2 receivers send 0x04, 0x14, 0x24, 0x34: any end whose low
 * nibble is 0x0 or 0x4 is taken). us = 5 v / 8 + 880 (v = 0..2047: 880..2159;
 * 172..992..1811 <-> 987.5..1500..2011.9). Frames come every ~7 ms (high
 * speed) or ~14 ms; SBUS has no CRC, so a frame start is a 0x0F after a gap
 * of SBUS_GAP_US or more (when arrival times are given) or, in a stream
 * without times, a 0x0F whose byte 24 is a valid end byte. A frame cut by a
 * gap or with a bad end byte is dropped and counted and the search goes on
 * from the byte after its start byte. */
#ifndef FIRMWARE_RC_SBUS_H
#define FIRMWARE_RC_SBUS_H

#include <stdint.h>
#include "firmware/rc/rc_input.h"

#define SBUS_BAUD 100000u
#define SBUS_FRAME_LEN 25u
#define SBUS_START 0x0Fu
#define SBUS_GAP_US 600u          /* 5 byte times (120 us each, 8E2): more is a gap between frames */
#define SBUS_FLAG_CH17 0x01u
#define SBUS_FLAG_CH18 0x02u
#define SBUS_FLAG_FRAME_LOST 0x04u
#define SBUS_FLAG_FAILSAFE 0x08u

typedef struct {
    uint8_t buf[SBUS_FRAME_LEN];
    uint8_t n;
    uint8_t hunting;
    uint32_t t_last_us;
    rc_frame_t last;
    rc_counters_t cnt;
} sbus_decoder_t;

void sbus_init(sbus_decoder_t *d);
/* One byte that arrived at t_us; returns 1 when it completed a valid frame (in d->last). */
int sbus_feed(sbus_decoder_t *d, uint8_t byte, uint32_t t_us);
uint16_t sbus_value_to_us(uint16_t v);
int sbus_end_byte_ok(uint8_t b);

#endif
