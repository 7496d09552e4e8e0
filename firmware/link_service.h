/* firmware/link_service.h - the board's link services: the airframe store and status.
 *
 * `anyrotor upload` and `anyrotor status` (host_sim/cmd_upload.c, cmd_status.c)
 * talk to these over the framed link (messages in link_frame.h). Portable:
 * the board's main feeds it every decoded frame; it answers the store and
 * status frames, takes the parameter store through hal.h, and leaves every
 * other frame to the caller. The loop's figures (rate, cost, overruns,
 * battery, arming) are the caller's, handed in as a link_service_state_t.
 *
 * The stored blob (hal_param_save), little-endian:
 *   u32 magic "AFS1", u32 text_len, u16 text_crc (link_crc16), u16 settings_len,
 *   char name[32] (the parsed airframe's), text[text_len], settings[settings_len]
 * (firmware/settings.h). An upload keeps the stored settings: the first
 * chunk copies them aside (up to LINK_STORE_SETTINGS_MAX bytes) before the
 * new text overwrites the buffer, the commit writes them after the new text.
 * The text is stored only after the one parser (model/airframe.c) took it;
 * the blob is written by hal_param_save, which keeps the old one on power
 * loss at any point. At boot, link_service_stored_text gives the text to
 * parse and run (the board's main). */
#ifndef FIRMWARE_LINK_SERVICE_H
#define FIRMWARE_LINK_SERVICE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "firmware/link_frame.h"
#include "model/airframe.h"

#define ANYROTOR_FW_VERSION "0.13.0"      /* firmware release, in STATUS */
#define LINK_STORE_MAGIC 0x31534641u      /* "AFS1" little-endian */
#define LINK_STORE_HEADER_BYTES 44u
#define LINK_STORE_SETTINGS_MAX 16u     /* settings kept across an upload */
#define LINK_STORE_BLOB_MAX (LINK_STORE_HEADER_BYTES + LINK_STORE_TEXT_MAX + LINK_STORE_SETTINGS_MAX)

#define LINK_SERVICE_NOT_MINE (-1000)     /* link_service_handle: not a service frame */

typedef struct {            /* what the board's loop reports in STATUS */
    float loop_hz;          /* control loop rate, 0 when not running */
    uint32_t period_cycles, period_cycles_max, overruns;
    float battery_v;        /* NaN: no reading yet */
    float current_a;        /* NaN: not measured */
    uint8_t fs_state;       /* fs_state_t */
    uint8_t last_reason;    /* fs_reason_t of the last transition, 0 none */
    bool imu_ok, esc_ok;
    bool busy;              /* armed or a bench run on: the store is not written */
} link_service_state_t;

typedef struct {
    bool inited;            /* link_service_init ran (a zeroed struct has not) */
    uint32_t text_len;      /* upload text received in order so far; > LINK_STORE_TEXT_MAX: broken */
    bool stored;            /* a valid blob is in the store */
    char stored_name[LINK_AF_NAME];
    uint32_t stored_bytes;
    uint8_t blob[LINK_STORE_BLOB_MAX]; /* the upload being assembled (header + text), or the stored blob */
    bool blob_is_stored;    /* blob holds the stored one (after init or a good commit) */
    uint8_t keep[LINK_STORE_SETTINGS_MAX]; /* the stored settings, taken at an upload's first chunk */
    uint8_t keep_len;
    airframe_t af, work;    /* the parser's output and work space */
} link_service_t;

/* Read the store's header: which airframe it holds. */
void link_service_init(link_service_t *s);
/* One decoded frame. A service frame is handled and answered: *type_out and
 * payload[0..return) are the answer to send (a frame whose payload does not
 * unpack gets no answer: LINK_ERR_LENGTH/VALUE returned). Any other frame:
 * LINK_SERVICE_NOT_MINE. */
int link_service_handle(link_service_t *s, const link_frame_t *f, const link_service_state_t *st,
                        uint8_t *type_out, uint8_t *payload, size_t cap);
/* The stored airframe's text (into s->blob, reloaded from the store): 0 and
 * *text and *len, or HAL_ERR_NODATA when the store holds none. */
int link_service_stored_text(link_service_t *s, const char **text, size_t *len);

#endif
