/* firmware/rc/rc_input.h - what every RC receiver decoder yields: one record
 * per valid frame (channels in microseconds, the receiver's own flags, link
 * quality where the protocol has it, the frame's arrival time) and the
 * counters of what it had to drop. The decoders (crsf.h, sbus.h) are pure
 * functions of the byte stream and the bytes' arrival times, as the board's
 * HAL gives them (DMA or interrupt): portable, byte at a time, no heap. */
#ifndef FIRMWARE_RC_RC_INPUT_H
#define FIRMWARE_RC_RC_INPUT_H

#include <stdint.h>

#define RC_MAX_CHANNELS 16
#define RC_LQ_NONE (-1)       /* the protocol has no link quality (SBUS) */

typedef struct {
    uint16_t us[RC_MAX_CHANNELS]; /* channel pulse widths, microseconds */
    uint8_t failsafe;         /* the receiver says it has lost the transmitter */
    uint8_t frame_lost;       /* SBUS: the receiver missed a frame from the transmitter */
    uint8_t ch17, ch18;       /* SBUS digital channels (0/1) */
    int16_t lq;               /* link quality, percent; RC_LQ_NONE when unknown */
    int16_t rssi_dbm;         /* CRSF uplink RSSI (active antenna), dBm; 0 when unknown */
    int8_t snr_db;            /* CRSF uplink SNR, dB */
    uint8_t rf_mode;          /* CRSF RF mode (ELRS: packet-rate index) */
    uint32_t t_us;            /* arrival time of the frame's last byte */
} rc_frame_t;

/* What a decoder counted since its init. */
typedef struct {
    uint32_t frames;          /* valid frames (CRC good / layout good) of any type */
    uint32_t channel_frames;  /* ... of them carrying channels */
    uint32_t crc_errors;      /* complete frames whose CRC failed */
    uint32_t malformed;       /* bad length, gap inside a frame, bad end byte, bad payload size */
    uint32_t resyncs;         /* times bytes were skipped to find the next frame start */
} rc_counters_t;

#endif
