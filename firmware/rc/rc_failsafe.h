/* firmware/rc/rc_failsafe.h - the RC link's failsafe stages.
 *
 * The link is bad when no valid channel frame came for rx_timeout_s, when the
 * receiver flags failsafe, or when its link quality stays below lq_min for
 * lq_low_s (rc_rx.c decides; this module only sequences the stages):
 *
 *   OK    --link bad, armed---------------------------> HOLD  (why)
 *   OK    --link bad, disarmed------------------------> IDLE  (why)
 *   HOLD  (the last good sticks) --fs_hold_s, position--> HOVER
 *   HOLD  --fs_hold_s, no position--------------------> LAND  (level descent)
 *   HOVER (level, in place) --fs_hover_s--------------> LAND
 *   HOVER --position lost-----------------------------> LAND
 *   HOLD/HOVER --link good fs_recover_s, sticks near--> OK    (recovered)
 *   HOLD/HOVER/LAND --disarmed------------------------> IDLE  (pilot disarm / landed)
 *   LAND  --no position, fs_land_max_s----------------> IDLE  (land timeout: the radio
 *           disarms, as Betaflight's failsafe_off_delay; the blind descent's landing
 *           check reads a dead-reckoned speed that may never settle)
 *   IDLE  --link good fs_recover_s--------------------> OK
 *   IDLE  --the first good frame since power-on-------> OK    (link up)
 * IDLE puts no command (a vehicle another source armed is that source's).
 * LAND is the flight stack's own (fc_cmd_t.land = 1: it lands where it is and
 * disarms once landed); a returning link does not cancel it, the pilot's
 * disarm switch still works. While not OK the radio cannot arm. Each
 * transition is reported (rc_fs_event_t: from, to, reason). */
#ifndef FIRMWARE_RC_RC_FAILSAFE_H
#define FIRMWARE_RC_RC_FAILSAFE_H

#include <stdint.h>
#include "firmware/rc/rc_map.h"

typedef enum { RC_FS_OK = 0, RC_FS_HOLD, RC_FS_HOVER, RC_FS_LAND, RC_FS_IDLE, RC_FS_STAGE_COUNT } rc_fs_stage_t;

typedef enum {
    RC_R_NONE = 0,
    RC_R_NO_FRAMES,           /* no valid channel frame for rx_timeout_s */
    RC_R_RX_FAILSAFE,         /* the receiver flags failsafe */
    RC_R_LOW_LQ,              /* link quality below lq_min for lq_low_s */
    RC_R_HOLD_ELAPSED,        /* last sticks held fs_hold_s: hover in place */
    RC_R_NO_POSITION,         /* no position source: descend level */
    RC_R_HOVER_ELAPSED,       /* hovered fs_hover_s: land */
    RC_R_DISARMED,            /* landed and disarmed, or the pilot's switch */
    RC_R_RECOVERED,           /* link good fs_recover_s (and sticks near the vehicle's) */
    RC_R_ARM_SWITCH_AT_BOOT,  /* arming refused: the arm switch was on at the first frame */
    RC_R_ARM_IN_FAILSAFE,     /* arming refused: RC failsafe active */
    RC_R_LINK_UP,             /* the first good frame since power-on */
    RC_R_LAND_TIMEOUT,        /* no position: still not landed after fs_land_max_s: motors off */
    RC_R_COUNT
} rc_reason_t;

typedef struct {
    uint8_t link_bad;
    uint8_t why;              /* rc_reason_t of a bad link */
    uint8_t sticks_near;      /* the pilot's sticks are near what the vehicle does */
    uint8_t armed;
    uint8_t pos_ok;
} rc_fs_in_t;

typedef struct {
    uint8_t from, to;         /* rc_fs_stage_t */
    uint8_t reason;           /* rc_reason_t */
} rc_fs_event_t;

typedef struct {
    rc_fs_stage_t stage;
    uint32_t t_stage_us;      /* when the stage was entered */
    uint32_t good_since_us;   /* the link has been good since */
    uint8_t good;             /* ... and is good now */
    uint8_t was_up;           /* the link has been good since power-on */
    uint8_t kill;             /* the land timed out: disarm (cleared once disarmed) */
} rc_fs_t;

void rc_fs_init(rc_fs_t *fs);
/* One loop period at now_us. Returns 1 and fills *ev on a transition. */
int rc_fs_step(rc_fs_t *fs, const rc_settings_t *s, const rc_fs_in_t *in, uint32_t now_us, rc_fs_event_t *ev);

const char *rc_fs_stage_name(rc_fs_stage_t s);
const char *rc_reason_name(rc_reason_t r);

#endif
