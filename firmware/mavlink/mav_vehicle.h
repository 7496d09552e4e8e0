/* firmware/mavlink/mav_vehicle.h - anyrotor as a MAVLink vehicle (system id
 * MAV_SYS_ID, component 1, MAV_AUTOPILOT_GENERIC): what a ground station
 * needs to show, tune and command it.
 *
 * The loop hands it received bytes (mav_vehicle_rx) and calls mav_vehicle_step
 * once per control period after fc_step; it answers and streams into its
 * output buffer (mv->out, mv->out_len: the loop sends and empties it), and
 * yields the ground station's command for the command selector
 * (mav_vehicle_cmd -> cmd_source_put(CMD_SRC_GCS)). It reads the flight
 * stack's telemetry; it writes into fc_t only to apply a parameter (and then
 * re-runs fc_init / ctl_init / fs_init while disarmed).
 *
 * Frames: inside, world x north, y west, z up and body FLU; at this boundary
 * NED / FRD (x, -y, -z; a quaternion (w, x, -y, -z)). Global positions are the
 * local ones around the origin ORIGIN_LAT/LON/ALT (flat earth).
 *
 * Modes (HEARTBEAT custom_mode, base_mode has CUSTOM_MODE_ENABLED):
 *   1 POSITION  hold; takeoff, position targets (SET_POSITION_TARGET_LOCAL_NED)
 *   2 ATTITUDE  SET_ATTITUDE_TARGET quaternion + thrust (streamed)
 *   3 RATE      SET_ATTITUDE_TARGET body rates + thrust (streamed)
 *   4 MISSION   the uploaded mission, flown by the onboard waypoint reference
 *   5 LAND      land where it is, then disarm
 *   6 MANUAL    MANUAL_CONTROL joystick as the sticks (attitude, streamed)
 * A streamed mode whose stream stops for MAV_OFFB_TO_S, or a ground station
 * silent for MAV_GCS_TO_S, stops the command source: the failsafe (hold,
 * land, disarm) takes over. Portable, no heap. */
#ifndef FIRMWARE_MAVLINK_MAV_VEHICLE_H
#define FIRMWARE_MAVLINK_MAV_VEHICLE_H

#include <stddef.h>
#include <stdint.h>
#include "firmware/fc.h"
#include "firmware/mavlink/mav_frame.h"
#include "firmware/mavlink/mav_msgs.h"
#include "model/airframe.h"

#ifndef MAV_OUT_CAP
#define MAV_OUT_CAP 2048  /* the board images set 512 (firmware.mk): parameters are paced, a UART drains it every period */
#endif
#ifndef MAV_MISSION_MAX
#define MAV_MISSION_MAX 64  /* the F405 images set 16 (firmware.mk): 32 B an item in 32 KB of RAM */
#endif
#define MAV_COMP_ID 1

enum {
    MAV_MODE_POSITION = 1, MAV_MODE_ATTITUDE, MAV_MODE_RATE, MAV_MODE_MISSION, MAV_MODE_LAND,
    MAV_MODE_MANUAL, MAV_MODE_COUNT
};

/* MAVLink-side settings (parameters MAV_*, ORIGIN_*, ports, loop rate). */
typedef struct {
    int32_t sys_id;
    float gcs_timeout_s, offb_timeout_s, takeoff_alt_m, accept_radius_m;
    float origin_lat_deg, origin_lon_deg, origin_alt_m;
    int32_t mav_uart, mav_baud, rc_uart, rc_baud;   /* board: applied at boot */
    float loop_rate_hz;                             /* applied at boot */
    int32_t save_on_set;                            /* 1: every accepted set is stored */
} mav_settings_t;

void mav_settings_default(mav_settings_t *s);

/* What the vehicle works with: the loop's flight stack and its airframe. */
typedef struct {
    fc_t *fc;
    airframe_t *af;
    const fc_output_t *out;     /* this period's output (after fc_step) */
    float ibat_a;               /* battery current, NaN when not measured */
} mav_env_t;

/* ---- parameters (mav_params.c) ---- */
#define MAV_PARAM_ID_LEN 16
enum { MAV_PARAM_REAL32 = 9, MAV_PARAM_INT32 = 6 };
typedef enum { MAV_PSET_OK = 0, MAV_PSET_UNKNOWN, MAV_PSET_RANGE, MAV_PSET_ARMED } mav_pset_t;

int mav_param_count(const mav_env_t *env);
/* index of a name (up to 16 chars, need not be NUL-terminated), -1 when unknown */
int mav_param_find(const mav_env_t *env, const char *id);
/* name (NUL-terminated, <= 16 chars) into name[17], value, MAV_PARAM_* type; -1 when out of range */
int mav_param_get(const mav_env_t *env, const mav_settings_t *set, int idx, char name[MAV_PARAM_ID_LEN + 1],
                  float *value, uint8_t *type);
/* Check and apply; *reinit set when fc_init must run (an airframe value changed). */
mav_pset_t mav_param_set(mav_env_t *env, mav_settings_t *set, int idx, float value, int *reinit);

/* The parameters as a blob for the board's parameter store (hal_param_save):
 * "MVP1", count u16, then per parameter its name's FNV-1a hash u32 and value
 * f32, little-endian (8 bytes each: 128 parameters take 1 KB). Pack returns
 * the length (0 when cap is too small). Unpack applies what it recognises
 * (airframe values first, then the rest, as mav_param_set checks them) and
 * returns the number applied, -1 for a blob that is not one; when airframe
 * values changed it re-runs the flight stack's set-up between the two passes
 * (mav_reinit_fc) and sets *reinit. */
size_t mav_params_pack(const mav_env_t *env, const mav_settings_t *set, uint8_t *buf, size_t cap);
int mav_params_unpack(mav_env_t *env, mav_settings_t *set, const uint8_t *buf, size_t len, int *reinit);
/* fc_init again on env->af (same period, same mixer arithmetic): after an airframe value changed */
void mav_reinit_fc(mav_env_t *env);

/* ---- the vehicle ---- */
typedef struct {
    uint16_t cmd;
    uint8_t frame, autocontinue;
    float p[4];
    int32_t x, y;
    float z;
} mav_item_t;

enum { MAV_STREAM_COUNT = 14 };

typedef struct {
    mav_settings_t set;
    mav_parser_t rx;
    mav_tx_t tx;
    uint8_t out[MAV_OUT_CAP];
    size_t out_len;
    uint32_t out_dropped;       /* frames that did not fit */
    uint32_t now_us;
    /* the ground station last heard */
    uint8_t gcs_sys, gcs_comp, gcs_seen;
    uint32_t gcs_last_us;
    /* streams: interval (0 = off) and next due time */
    uint32_t interval_us[MAV_STREAM_COUNT], due_us[MAV_STREAM_COUNT];
    uint8_t once[MAV_STREAM_COUNT];  /* one-shot requests of stream messages */
    uint8_t send_version, send_protocol, send_home;
    /* parameters being listed */
    int16_t param_next;         /* next index of a PARAM_REQUEST_LIST, -1 idle */
    uint32_t param_due_us;
    /* the command this source yields */
    fc_cmd_t cmd;
    uint8_t mode;               /* MAV_MODE_* */
    uint8_t arm_want, arm_edge; /* arming wanted; edge: hold arm low one period first */
    uint32_t stream_last_us;    /* last setpoint of a streamed mode */
    float yaw_manual;           /* MANUAL: heading integrated from the yaw stick */
    float vel_sp[3];            /* velocity-only position target, world m/s */
    uint8_t vel_only;
    uint8_t takeoff_pending;    /* climb to takeoff_z once armed */
    float takeoff_z;
    /* a command waiting for the flight stack's answer */
    uint16_t ack_cmd;
    uint8_t ack_pending, ack_sys, ack_comp, ack_want_armed;
    uint32_t ack_deadline_us;
    uint8_t state_prev;         /* fs_state_t last period */
    /* mission */
    mav_item_t items[MAV_MISSION_MAX];
    uint16_t n_items;
    uint16_t up_count, up_next; /* upload in progress: items expected, next seq */
    uint8_t up_active, up_sys, up_comp, up_tries;
    uint32_t up_due_us;
    uint16_t cur;               /* current item */
    uint8_t mis_active, mis_done;
    float mis_target[3];
    uint32_t mis_hold_us;       /* time the current waypoint was reached (0: not yet) */
    uint8_t mis_started_item;
    uint8_t watch_only;         /* another command source flies (a SITL scenario): flight
                                 * commands TEMPORARILY_REJECTED, setpoints ignored */
    /* requests to the loop */
    uint8_t reboot_req, save_req, bench_req;
    bench_cfg_t bench;
    /* counters */
    uint32_t n_rx, n_cmd;
} mav_vehicle_t;

void mav_vehicle_init(mav_vehicle_t *mv, const mav_settings_t *set);
/* Bytes received (any split; frames are found byte by byte). */
void mav_vehicle_rx(mav_vehicle_t *mv, mav_env_t *env, const uint8_t *b, size_t n, uint32_t now_us);
/* One frame already parsed (the fuzz target and tests use it). */
void mav_vehicle_handle(mav_vehicle_t *mv, mav_env_t *env, const mav_msg_t *m);
/* Once per control period after fc_step: events, acks, mission, streams. */
void mav_vehicle_step(mav_vehicle_t *mv, mav_env_t *env, uint32_t now_us);
/* The ground station's command for this period into *out; 1 when it is to be
 * delivered (ground station heard, streamed setpoints fresh), else 0. */
int mav_vehicle_cmd(mav_vehicle_t *mv, uint32_t now_us, fc_cmd_t *out);

/* Take up to cap bytes of pending output from its front (a UART that takes
 * part of it now); returns the count. */
size_t mav_vehicle_take(mav_vehicle_t *mv, uint8_t *dst, size_t cap);

/* Append one message (values in the table's field order) to the output. */
void mav_vehicle_send(mav_vehicle_t *mv, uint32_t msgid, const mav_val_t *v, size_t nv);
/* STATUSTEXT (severity MAV_SEVERITY_*) */
void mav_vehicle_text(mav_vehicle_t *mv, uint8_t severity, const char *text);

/* NED/FRD <-> world z-up / FLU */
void mav_ned_of_world(const float w[3], float ned[3]);
void mav_q_ned_of_world(const float q_bw[4], float q_ned[4]);

#endif
