/* firmware/rc/rc_map.h - from a receiver's channels to the flight stack's
 * command (fc_cmd_t): the RC settings with their defaults, stick scaling,
 * rates, throttle curve, mode switch and RC smoothing.
 *
 * Sticks (channel map AETR1234 by default: ch1 roll, ch2 pitch, ch3 throttle,
 * ch4 yaw, ch5 AUX1 arm, ch6 AUX2 mode): roll, pitch and yaw are scaled to
 * [-1, 1] about mid_us over (max_us - mid_us), with a deadband about mid;
 * throttle to [0, 1] over min_us..max_us. Body frame x forward, y left, z up:
 * roll right is +x rate, pitch forward (nose down) +y, yaw right -z.
 * Rates (rate mode, and yaw in every mode), per axis, of stick x:
 *   rate = c x + (m - c) |x| (e x^5 + (1 - e) x)     c centre sensitivity,
 *                                                    m maximum rate, e expo
 * so the slope at centre is c and full stick gives m.
 * Mode switch (AUX2): below mode_low_us rate, above mode_high_us position (where
 * a position source is fresh; attitude otherwise), attitude between.
 * Attitude mode: roll/pitch stick to tilt angle (angle_max at full stick), the
 * heading follows the yaw rate; throttle curve through (0, 0), (0.5, hover),
 * (1, 1) with expo thr_expo about mid (hover = thr_mid, or the vehicle's hover
 * throttle when thr_mid is 0); the same curve in rate mode.
 * Position mode: roll/pitch stick to horizontal velocity in the heading frame,
 * throttle stick to climb rate (deadband 0.1 about mid), the setpoint is
 * integrated and kept within RC_POS_LEASH_M of the estimate.
 * RC smoothing: the four sticks pass a second-order low-pass (two PT1 stages)
 * run every loop period; its cutoff is smooth_cutoff_hz, or (0: auto) the
 * measured frame rate / smooth_auto_div, within [5, 100] Hz. */
#ifndef FIRMWARE_RC_RC_MAP_H
#define FIRMWARE_RC_RC_MAP_H

#include <stdint.h>
#include "firmware/cmd_source.h"
#include "firmware/rc/rc_input.h"

#define RC_POS_LEASH_M 1.0f
#define RC_SMOOTH_MIN_HZ 5.0f
#define RC_SMOOTH_MAX_HZ 100.0f

enum { RC_ROLL = 0, RC_PITCH, RC_THROTTLE, RC_YAW, RC_STICKS };

typedef struct {
    float center_rad_s;       /* slope at centre (rad/s per full stick) */
    float max_rad_s;          /* at full stick */
    float expo;               /* 0..1 */
} rc_rate_t;

typedef struct {
    uint8_t map[RC_STICKS];   /* channel index (0-based) of roll, pitch, throttle, yaw */
    uint8_t arm_ch;           /* AUX1: index 4 (channel 5) */
    uint16_t arm_on_us;       /* arm switch on above this (1700) */
    uint8_t mode_ch;          /* AUX2: index 5 (channel 6) */
    uint16_t mode_low_us, mode_high_us; /* 1300, 1700 */
    uint16_t min_us, mid_us, max_us;    /* stick end points and centre: 1000, 1500, 2000 */
    uint16_t deadband_us;     /* roll, pitch, yaw about mid (5) */
    uint16_t thr_low_us;      /* throttle low enough to arm (1050, Betaflight's mincheck) */
    rc_rate_t rate[3];        /* roll, pitch, yaw */
    float angle_max_rad;      /* attitude mode tilt at full stick (30 deg) */
    float thr_mid;            /* throttle at mid stick, [0, 1]; 0: the vehicle's hover throttle */
    float thr_expo;           /* 0..1 (0.3) */
    float vel_xy_max_m_s;     /* position mode (3) */
    float vel_z_max_m_s;      /* position mode (1.5) */
    float smooth_cutoff_hz;   /* 0: auto */
    float smooth_auto_div;    /* auto cutoff = frame rate / this (4) */
    /* RC failsafe (rc_failsafe.h) */
    float rx_timeout_s;       /* no valid channel frame this long: link bad (0.1) */
    uint8_t lq_min;           /* link quality below this percentage ... (20) */
    float lq_low_s;           /* ... for this long: link bad (0.5) */
    float fs_hold_s;          /* stage 0: hold the last sticks (0.3) */
    float fs_hover_s;         /* stage 1 with a position source: hover in place (1.5), then land */
    float fs_land_max_s;      /* no position source: disarm after this long descending (20) */
    float fs_recover_s;       /* link good this long to recover (1.0) */
    float recover_stick;      /* ... with roll/pitch/yaw sticks within this of centre (0.15) */
    float recover_thr;        /* ... and the throttle within this of the hover stick (0.15) */
} rc_settings_t;

void rc_settings_default(rc_settings_t *s);
/* 0, or -1 when a setting is out of range (channel index, end points, rates) */
int rc_settings_check(const rc_settings_t *s);

/* One frame's sticks and switches, scaled. */
typedef struct {
    float x[RC_STICKS];       /* roll, pitch, yaw in [-1, 1]; throttle in [0, 1] */
    uint8_t arm_switch;       /* AUX1 on */
    uint8_t mode_pos;         /* AUX2: 0 low, 1 mid, 2 high */
    uint8_t thr_low;          /* throttle at or below thr_low_us */
} rc_sticks_t;

void rc_sticks_from_us(const rc_settings_t *s, const uint16_t us[RC_MAX_CHANNELS], rc_sticks_t *out);

/* What the mapping needs to know about the vehicle (the loop body fills it
 * from the flight stack every period). */
typedef struct {
    uint8_t armed;            /* the failsafe state is not disarmed */
    uint8_t pos_ok;           /* a fresh position source: position mode available */
    float yaw_rad;            /* estimated heading */
    float p_w_m[3];           /* estimated position (world, z up) */
    float hover_throttle;     /* m g / thrust limit along the thrust axis */
} rc_vehicle_t;

typedef struct {
    rc_settings_t set;
    float dt_s;               /* loop period */
    float sm1[RC_STICKS], sm2[RC_STICKS]; /* smoothing stages */
    uint8_t sm_init;
    float cutoff_hz;          /* in use */
    float k;                  /* PT1 coefficient per stage */
    float frame_dt_s;         /* measured frame interval (running mean) */
    uint32_t last_frame_us;
    uint8_t have_frame;
    uint8_t mode_prev;        /* fc_mode_t last produced; FC_MODE_COUNT: none */
    uint8_t armed_prev;
    float yaw_sp;             /* heading setpoint */
    float p_sp[3];            /* position setpoint */
} rc_map_t;

void rc_map_init(rc_map_t *m, const rc_settings_t *s, float dt_s);
/* A channel frame arrived at t_us (frame-rate measurement for the auto cutoff). */
void rc_map_frame(rc_map_t *m, uint32_t t_us);
/* One loop period: smooth the sticks, apply the mode's curves, write the
 * pilot's command (arm from the switch, link_alive 1, land 0). */
void rc_map_step(rc_map_t *m, const rc_sticks_t *st, const rc_vehicle_t *v, fc_cmd_t *out);
/* the rates curve of one axis (rad/s) for stick x in [-1, 1] */
float rc_rate_curve(const rc_rate_t *r, float x);
/* the throttle curve for stick t in [0, 1] and mid-stick throttle hover */
float rc_throttle_curve(float t, float hover, float expo);
/* the throttle stick that gives hover (0.5 by construction) */
#define RC_HOVER_STICK 0.5f

#endif
