/* firmware/rc/crsf.h - TBS Crossfire / ExpressLRS serial protocol (CRSF):
 * the receiver-to-FC decoder and the FC-to-receiver telemetry frames.
 *
 * 420000 baud 8N1, non-inverted, half or full duplex. A frame is
 *   [sync 0xC8][len][type][payload: len - 2 bytes][crc8]
 * with len = 2..62 counting type, payload and CRC, and the CRC-8 (polynomial
 * 0xD5, init 0, no reflection) over type and payload. Frames decoded here:
 *   0x16 RC_CHANNELS_PACKED: 22 bytes, 16 channels of 11 bits, LSB first;
 *        172..992..1811 <-> 988..1500..2012 us (us = 988 + (v - 172) 1024/1639)
 *   0x14 LINK_STATISTICS: 10 bytes: uplink RSSI ant. 1, ant. 2 (-dBm), uplink
 *        link quality (%), uplink SNR (dB, signed), active antenna, RF mode,
 *        uplink TX power, downlink RSSI, LQ, SNR.
 * Any other type with a good CRC is counted and skipped. A frame with a bad
 * CRC, a bad length, a payload size wrong for its type, or a gap of more than
 * CRSF_GAP_US between two of its bytes is dropped and counted; the decoder
 * then looks for the next sync byte from the byte after the dropped frame's
 * sync (a good frame hidden inside the bad one's bytes is still found; false
 * syncs met on the way are not counted again). A gap ends any search: the
 * byte after it starts afresh. resyncs counts the valid frames found by such
 * a search (after skipped bytes), not those that begin after a gap.
 * Telemetry out (crsf_tlm_*): BATTERY_SENSOR 0x08, ATTITUDE 0x1E,
 * FLIGHT_MODE 0x21, big-endian, as EdgeTX/OpenTX show them. */
#ifndef FIRMWARE_RC_CRSF_H
#define FIRMWARE_RC_CRSF_H

#include <stddef.h>
#include <stdint.h>
#include "firmware/rc/rc_input.h"

#define CRSF_BAUD 420000u
#define CRSF_SYNC 0xC8u
#define CRSF_MAX_FRAME 64u        /* sync + len + up to 62 */
#define CRSF_LEN_MIN 2u
#define CRSF_LEN_MAX 62u
#define CRSF_GAP_US 250u          /* 10 byte times at 420 kbaud: more is a gap inside a frame */
#define CRSF_TYPE_BATTERY 0x08u
#define CRSF_TYPE_LINK_STATS 0x14u
#define CRSF_TYPE_RC_CHANNELS 0x16u
#define CRSF_TYPE_ATTITUDE 0x1Eu
#define CRSF_TYPE_FLIGHT_MODE 0x21u
#define CRSF_RC_PAYLOAD 22u
#define CRSF_LINK_STATS_PAYLOAD 10u
#define CRSF_CH_MIN 172u
#define CRSF_CH_MID 992u
#define CRSF_CH_MAX 1811u

typedef struct {
    uint8_t buf[CRSF_MAX_FRAME];
    uint8_t n;                /* bytes held in buf (buf[0] is a sync byte when n > 0) */
    uint8_t hunting;          /* bytes were skipped since the last sync */
    uint32_t t_last_us;       /* arrival of the last byte */
    rc_frame_t last;          /* channels and link statistics as last received */
    uint8_t have_lq;          /* a LINK_STATISTICS frame has arrived */
    rc_counters_t cnt;
} crsf_decoder_t;

typedef enum { CRSF_NONE = 0, CRSF_GOT_CHANNELS, CRSF_GOT_LINK_STATS, CRSF_GOT_OTHER } crsf_result_t;

void crsf_init(crsf_decoder_t *d);
/* One byte that arrived at t_us. Returns what it completed; on CRSF_GOT_CHANNELS
 * (and CRSF_GOT_LINK_STATS) d->last holds the channels with the latest link
 * statistics, t_us the frame's last byte. */
crsf_result_t crsf_feed(crsf_decoder_t *d, uint8_t byte, uint32_t t_us);

uint8_t crsf_crc8(const uint8_t *p, size_t n);
/* 11-bit channel value <-> microseconds (the mapping above; us rounded) */
uint16_t crsf_value_to_us(uint16_t v);

/* Telemetry: each writes one whole frame into out (cap bytes) and returns its
 * length, or 0 when cap is too small. */
size_t crsf_frame_build(uint8_t type, const uint8_t *payload, size_t n, uint8_t *out, size_t cap);
/* voltage 0.1 V, current 0.1 A, used capacity mAh (24 bit), remaining % */
size_t crsf_tlm_battery(float voltage_v, float current_a, uint32_t used_mah, uint8_t remaining_pct,
                        uint8_t *out, size_t cap);
/* pitch, roll, yaw in rad (sent as int16 rad x 10000, in that order) */
size_t crsf_tlm_attitude(float pitch_rad, float roll_rad, float yaw_rad, uint8_t *out, size_t cap);
/* a NUL-terminated mode string of at most 15 characters */
size_t crsf_tlm_flight_mode(const char *mode, uint8_t *out, size_t cap);

/* The telemetry the FC sends back, one frame per call in turn: battery,
 * attitude, flight mode. The mode string is Betaflight's convention, which
 * EdgeTX/OpenTX show as "FM": ACRO (rate), ANGL (attitude), POS (position),
 * !FS! while the RC failsafe is active, with '*' appended while disarmed. */
typedef struct {
    float vbat_v;             /* battery voltage */
    float ibat_a;             /* battery current (NaN: not measured, sent as 0) */
    float roll_rad, pitch_rad, yaw_rad;
    uint8_t mode;             /* fc_mode_t */
    uint8_t armed, failsafe;
} crsf_tlm_in_t;

typedef struct {
    float capacity_mah;       /* for the remaining %; 0: from the voltage (3.5-4.2 V a cell) */
    uint32_t used_mah;        /* integrated current: whole mAh ... */
    float used_frac_mah;      /* ... and the part below one (keeps float sums exact enough) */
    uint8_t cells;            /* 0 until the first voltage: floor(v / 4.25) + 1 */
    uint8_t slot;
} crsf_tlm_t;

void crsf_tlm_init(crsf_tlm_t *t, float capacity_mah);
/* one loop period: integrate the current (NaN: nothing) */
void crsf_tlm_account(crsf_tlm_t *t, float ibat_a, float dt_s);
size_t crsf_tlm_next(crsf_tlm_t *t, const crsf_tlm_in_t *in, uint8_t *out, size_t cap);
void crsf_flight_mode_str(uint8_t mode, int armed, int failsafe, char out[16]);

#endif
