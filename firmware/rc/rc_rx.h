/* firmware/rc/rc_rx.h - the RC receiver as a command source: bytes in (with
 * their arrival times), the flight stack's command out.
 *
 * The loop body feeds every received byte (rc_rx_feed), then once a period
 * calls rc_rx_step with the vehicle's state; when it returns 1 the command
 * goes to the selector as CMD_SRC_RC (cmd_source_put). Inside: the
 * protocol's decoder (crsf.h or sbus.h, chosen at run time), the link check
 * (frame timeout, receiver failsafe flag, link quality), the failsafe stages
 * (rc_failsafe.h), the stick mapping (rc_map.h) and the arming rules:
 *  - arming is the flight stack's (rising edge of AUX1, throttle low, its
 *    checks, each refusal reported by it); on top of that the radio refuses,
 *    with an event, while the arm switch has been on since the first frame
 *    (switch on at boot) and while the RC failsafe is active; a refused
 *    switch must go off before it can arm;
 *  - the switch off disarms at any time a frame gets through, also during a
 *    failsafe stage.
 * Events (rc_rx_pop_event) are telemetry events of kind TLM_EV_RC: from/to
 * the rc_fs_stage_t, reason an rc_reason_t (a refused arm: from == to).
 * Nothing is put before the first valid frame, nor while the failsafe is idle
 * (disarmed, link bad): the selector then moves on to the other sources. */
#ifndef FIRMWARE_RC_RC_RX_H
#define FIRMWARE_RC_RC_RX_H

#include <stdint.h>
#include "firmware/cmd_source.h"
#include "firmware/rc/crsf.h"
#include "firmware/rc/rc_failsafe.h"
#include "firmware/rc/rc_map.h"
#include "firmware/rc/sbus.h"
#include "firmware/telemetry.h"

typedef enum { RC_PROTO_CRSF = 0, RC_PROTO_SBUS, RC_PROTO_COUNT } rc_protocol_t;

#define RC_EVENT_QUEUE 8

typedef struct {
    rc_protocol_t proto;
    union {
        crsf_decoder_t crsf;
        sbus_decoder_t sbus;
    } dec;
    rc_map_t map;
    rc_fs_t fs;
    rc_frame_t frame;         /* the last valid channel frame */
    uint8_t seen;             /* a valid channel frame has arrived */
    uint8_t frame_new;        /* one arrived since the last step */
    uint8_t boot_checked;     /* the first frame's arm switch was looked at */
    uint8_t arm_latch;        /* arming blocked until the switch goes off */
    uint8_t switch_prev;
    uint8_t lq_low;           /* link quality below lq_min ... */
    uint32_t lq_low_since_us; /* ... since */
    rc_sticks_t sticks;       /* of the last valid frame */
    fc_cmd_t held;            /* the last command from good sticks (HOLD stage) */
    float hover_p[3], hover_yaw; /* HOVER stage: where */
    uint8_t stage_prev;
    tlm_event_t ev[RC_EVENT_QUEUE];
    uint8_t ev_head, ev_n;
    uint32_t ev_dropped;
} rc_rx_t;

/* s NULL: defaults. Returns 0, or -1 for bad settings (the defaults are used). */
int rc_rx_init(rc_rx_t *rx, rc_protocol_t proto, const rc_settings_t *s, float dt_s);
/* one received byte at t_us; returns 1 when it completed a channel frame */
int rc_rx_feed(rc_rx_t *rx, uint8_t byte, uint32_t t_us);
/* One loop period at now_us; returns 1 with *cmd to put as CMD_SRC_RC. */
int rc_rx_step(rc_rx_t *rx, uint32_t now_us, const rc_vehicle_t *v, fc_cmd_t *cmd);
int rc_rx_pop_event(rc_rx_t *rx, tlm_event_t *ev);
/* The vehicle as the flight stack's last telemetry shows it (the loop body's
 * way to fill rc_rx_step's input); hover_throttle = m g / thrust limit. */
void rc_vehicle_from_tlm(const fc_telemetry_t *t, float hover_throttle, rc_vehicle_t *v);
const rc_counters_t *rc_rx_counters(const rc_rx_t *rx);

#endif
