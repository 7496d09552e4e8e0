/* firmware/mavlink/mav_vehicle.c - the MAVLink vehicle (mav_vehicle.h):
 * streams, parameters, commands with their acknowledgements, offboard
 * targets, the mission protocol and its execution, STATUSTEXT of events. */
#include <string.h>
#include "firmware/mavlink/mav_vehicle.h"
#include "model/fmath.h"

/* protocol constants (common.xml) */
enum {
    MAV_TYPE_QUADROTOR = 2, MAV_TYPE_HEXAROTOR = 13, MAV_TYPE_OCTOROTOR = 14, MAV_TYPE_TRICOPTER = 15,
    MAV_TYPE_GENERIC_MULTIROTOR = 43, MAV_AUTOPILOT_GENERIC = 0,
    MODE_FLAG_CUSTOM = 1, MODE_FLAG_AUTO = 4, MODE_FLAG_GUIDED = 8, MODE_FLAG_STABILIZE = 16,
    MODE_FLAG_MANUAL = 64, MODE_FLAG_ARMED = 128,
    STATE_STANDBY = 3, STATE_ACTIVE = 4, STATE_CRITICAL = 5, STATE_EMERGENCY = 6,
    RES_ACCEPTED = 0, RES_TEMP_REJECTED = 1, RES_DENIED = 2, RES_UNSUPPORTED = 3, RES_FAILED = 4,
    SEV_CRITICAL = 2, SEV_ERROR = 3, SEV_WARNING = 4, SEV_NOTICE = 5, SEV_INFO = 6,
    LANDED_ON_GROUND = 1, LANDED_IN_AIR = 2, LANDED_TAKEOFF = 3, LANDED_LANDING = 4,
    MIS_ACCEPTED = 0, MIS_ERROR = 1, MIS_UNSUPPORTED_FRAME = 2, MIS_UNSUPPORTED = 3, MIS_NO_SPACE = 4,
    MIS_INVALID_SEQUENCE = 13,
    FRAME_GLOBAL = 0, FRAME_LOCAL_NED = 1, FRAME_MISSION = 2, FRAME_GLOBAL_REL = 3, FRAME_GLOBAL_INT = 5,
    FRAME_GLOBAL_REL_INT = 6, FRAME_LOCAL_OFFSET_NED = 7,
    CMD_NAV_WAYPOINT = 16, CMD_NAV_LOITER_UNLIM = 17, CMD_NAV_LAND = 21, CMD_NAV_TAKEOFF = 22,
    CMD_DO_SET_MODE = 176, CMD_DO_REPOSITION = 192, CMD_DO_MOTOR_TEST = 209, CMD_PREFLIGHT_STORAGE = 245,
    CMD_REBOOT = 246, CMD_MISSION_START = 300, CMD_ARM_DISARM = 400, CMD_GET_HOME = 410,
    CMD_GET_MESSAGE_INTERVAL = 510, CMD_SET_MESSAGE_INTERVAL = 511, CMD_REQUEST_MESSAGE = 512,
    CMD_REQUEST_PROTOCOL_VERSION = 519, CMD_REQUEST_AUTOPILOT_CAPABILITIES = 520,
    ARM_FORCE_MAGIC = 21196,
    CAP_PARAM_FLOAT = 2, CAP_MISSION_INT = 4, CAP_COMMAND_INT = 8, CAP_SET_ATTITUDE_TARGET = 64,
    CAP_SET_POSITION_TARGET_LOCAL_NED = 128, CAP_MAVLINK2 = 8192, CAP_PARAM_ENCODE_C_CAST = 131072
};

#define EARTH_R_M 6371000.0f
#define DEG_PER_RAD (180.0f / FM_PI_F)
#define ARM_WAIT_US 1500000u
#define PARAM_GAP_US 2000u       /* PARAM_VALUE pacing of a list */
#define MIS_RETRY_US 300000u     /* mission upload: re-request after this */
#define MIS_TRIES 5

/* the streams and their default intervals */
static const uint16_t STREAM_ID[MAV_STREAM_COUNT] = {
    MAV_ID_HEARTBEAT, MAV_ID_SYS_STATUS, MAV_ID_ATTITUDE, MAV_ID_ATTITUDE_QUATERNION,
    MAV_ID_LOCAL_POSITION_NED, MAV_ID_GLOBAL_POSITION_INT, MAV_ID_EXTENDED_SYS_STATE, MAV_ID_BATTERY_STATUS,
    MAV_ID_SERVO_OUTPUT_RAW, MAV_ID_ESC_STATUS, MAV_ID_ESC_INFO, MAV_ID_RC_CHANNELS, MAV_ID_MISSION_CURRENT,
    MAV_ID_HOME_POSITION};
static const uint16_t STREAM_MS[MAV_STREAM_COUNT] = {1000, 1000, 100, 100, 100, 200, 1000, 1000,
                                                     200, 200, 2000, 0, 1000, 5000};

static int stream_of(uint32_t id)
{
    for (int i = 0; i < MAV_STREAM_COUNT; i++)
        if (STREAM_ID[i] == id) return i;
    return -1;
}

/* ---- frames at the boundary ---- */

void mav_ned_of_world(const float w[3], float ned[3])
{
    ned[0] = w[0];
    ned[1] = -w[1];
    ned[2] = -w[2];
}

void mav_q_ned_of_world(const float q[4], float o[4])
{
    o[0] = q[0];
    o[1] = q[1];
    o[2] = -q[2];
    o[3] = -q[3];
}

static void euler_zyx(const float q[4], float e[3])
{
    float w = q[0], x = q[1], y = q[2], z = q[3];
    e[0] = fm_atan2f(2.0f * (w * x + y * z), 1.0f - 2.0f * (x * x + y * y));
    e[1] = fm_asinf(2.0f * (w * y - z * x));
    e[2] = fm_atan2f(2.0f * (w * z + x * y), 1.0f - 2.0f * (y * y + z * z));
}

static float yaw_of(const float q[4])
{
    float e[3];
    euler_zyx(q, e);
    return e[2];
}

/* q = Rz(yaw) Ry(pitch) Rx(roll), world z-up / FLU */
static void q_of_euler(float roll, float pitch, float yaw, float q[4])
{
    float sr, cr, sp, cp, sy, cy;
    fm_sincosf(0.5f * roll, &sr, &cr);
    fm_sincosf(0.5f * pitch, &sp, &cp);
    fm_sincosf(0.5f * yaw, &sy, &cy);
    q[0] = cr * cp * cy + sr * sp * sy;
    q[1] = sr * cp * cy - cr * sp * sy;
    q[2] = cr * sp * cy + sr * cp * sy;
    q[3] = cr * cp * sy - sr * sp * cy;
}

static int32_t e7_of_deg(float deg) { return (int32_t)(deg * 1e7f); }

/* a global position (deg E7, altitude m) to world (flat earth around the origin) */
static void world_of_global(const mav_settings_t *s, int32_t lat, int32_t lon, float up_m, float w[3])
{
    float lat0r = s->origin_lat_deg / DEG_PER_RAD;
    float dlat = (float)(lat - e7_of_deg(s->origin_lat_deg)) * 1e-7f / DEG_PER_RAD;
    float dlon = (float)(lon - e7_of_deg(s->origin_lon_deg)) * 1e-7f / DEG_PER_RAD;
    float north = dlat * EARTH_R_M, east = dlon * EARTH_R_M * fm_cosf(lat0r);
    w[0] = north;
    w[1] = -east;
    w[2] = up_m;
}

static void global_of_world(const mav_settings_t *s, const float w[3], int32_t *lat, int32_t *lon)
{
    float lat0r = s->origin_lat_deg / DEG_PER_RAD;
    float north = w[0], east = -w[1];
    float c = fm_cosf(lat0r);
    *lat = e7_of_deg(s->origin_lat_deg) + (int32_t)(north / EARTH_R_M * DEG_PER_RAD * 1e7f);
    *lon = e7_of_deg(s->origin_lon_deg) + (int32_t)(c > 1e-6f ? east / (EARTH_R_M * c) * DEG_PER_RAD * 1e7f : 0.0f);
}

/* a mission item's or COMMAND_INT's position in world; 0 when the frame is not supported */
static int world_of_item(const mav_settings_t *s, uint8_t frame, int32_t x, int32_t y, float z, float w[3])
{
    switch (frame) {
    case FRAME_LOCAL_NED: {
        float ned[3] = {(float)x * 1e-4f, (float)y * 1e-4f, z};
        w[0] = ned[0]; w[1] = -ned[1]; w[2] = -ned[2];
        return 1;
    }
    case FRAME_GLOBAL: case FRAME_GLOBAL_INT:
        world_of_global(s, x, y, z - s->origin_alt_m, w);
        return 1;
    case FRAME_GLOBAL_REL: case FRAME_GLOBAL_REL_INT:
        world_of_global(s, x, y, z, w);
        return 1;
    default:
        return 0;
    }
}

/* ---- output ---- */

void mav_vehicle_send(mav_vehicle_t *mv, uint32_t msgid, const mav_val_t *v, size_t nv)
{
    const mav_msg_info_t *mi = mav_msg_find(msgid);
    if (!mi) return;
    uint8_t pl[MAV_MAX_PAYLOAD];
    size_t len = mav_pack(mi, v, nv, pl);
    size_t n = mav_encode(&mv->tx, msgid, pl, len, mv->out + mv->out_len, MAV_OUT_CAP - mv->out_len);
    if (n == 0) mv->out_dropped++;
    mv->out_len += n;
}

size_t mav_vehicle_take(mav_vehicle_t *mv, uint8_t *dst, size_t cap)
{
    size_t n = mv->out_len < cap ? mv->out_len : cap;
    memcpy(dst, mv->out, n);
    memmove(mv->out, mv->out + n, mv->out_len - n);
    mv->out_len -= n;
    return n;
}

static size_t str_add(char *dst, size_t at, size_t cap, const char *s)
{
    while (*s && at + 1 < cap) dst[at++] = *s++;
    dst[at] = '\0';
    return at;
}

static size_t uint_add(char *dst, size_t at, size_t cap, uint32_t v)
{
    char t[11];
    int n = 0;
    do { t[n++] = (char)('0' + v % 10u); v /= 10u; } while (v && n < 10);
    while (n > 0 && at + 1 < cap) dst[at++] = t[--n];
    dst[at] = '\0';
    return at;
}

void mav_vehicle_text(mav_vehicle_t *mv, uint8_t severity, const char *text)
{
    mav_val_t v[2] = {MAV_U(severity), MAV_S(text)};
    mav_vehicle_send(mv, MAV_ID_STATUSTEXT, v, 2);
}

static void ack(mav_vehicle_t *mv, uint16_t cmd, uint8_t result, uint8_t sys, uint8_t comp)
{
    mav_val_t v[6] = {MAV_U(cmd), MAV_U(result), MAV_U(0), MAV_I(0), MAV_U(sys), MAV_U(comp)};
    mav_vehicle_send(mv, MAV_ID_COMMAND_ACK, v, 6);
}

/* ---- telemetry messages ---- */

static uint8_t mav_type(int n)
{
    switch (n) {
    case 3: return MAV_TYPE_TRICOPTER;
    case 4: return MAV_TYPE_QUADROTOR;
    case 6: return MAV_TYPE_HEXAROTOR;
    case 8: return MAV_TYPE_OCTOROTOR;
    default: return MAV_TYPE_GENERIC_MULTIROTOR;
    }
}

static void send_heartbeat(mav_vehicle_t *mv, const mav_env_t *env)
{
    const fc_telemetry_t *t = &env->out->tlm;
    uint8_t st = t->state, base = MODE_FLAG_CUSTOM;
    if (fs_is_armed((fs_state_t)st)) base |= MODE_FLAG_ARMED;
    if (mv->mode == MAV_MODE_POSITION) base |= MODE_FLAG_GUIDED | MODE_FLAG_STABILIZE;
    if (mv->mode == MAV_MODE_MISSION || mv->mode == MAV_MODE_LAND) base |= MODE_FLAG_AUTO | MODE_FLAG_STABILIZE;
    if (mv->mode == MAV_MODE_ATTITUDE || mv->mode == MAV_MODE_RATE) base |= MODE_FLAG_STABILIZE;
    if (mv->mode == MAV_MODE_MANUAL) base |= MODE_FLAG_MANUAL | MODE_FLAG_STABILIZE;
    uint8_t sys = st == FS_DISARMED ? STATE_STANDBY
                : st == FS_ARMED    ? STATE_ACTIVE
                : st == FS_HOLD     ? STATE_CRITICAL
                : (t->reason == FS_R_LAND_REQUEST ? STATE_ACTIVE : STATE_EMERGENCY);
    mav_val_t v[6] = {MAV_U(mv->mode), MAV_U(mav_type(env->af->n_rotors)), MAV_U(MAV_AUTOPILOT_GENERIC),
                      MAV_U(base), MAV_U(sys), MAV_U(3)};
    mav_vehicle_send(mv, MAV_ID_HEARTBEAT, v, 6);
}

static void send_sys_status(mav_vehicle_t *mv, const mav_env_t *env)
{
    const fc_telemetry_t *t = &env->out->tlm;
    /* gyro, accel, vision position, rate/attitude/yaw/z/xy control, motors, AHRS, battery, pre-arm */
    uint32_t present = 1u | 2u | 128u | 1024u | 2048u | 4096u | 8192u | 16384u | 32768u | 2097152u |
                       33554432u | 268435456u;
    uint32_t health = present;
    uint32_t f = t->sensor_faults;
    if (f & FS_SENS_GYRO_ANY) health &= ~1u;
    if (f & FS_SENS_ACC_ANY) health &= ~2u;
    if (f & (FS_SENS_POS_STALE | FS_SENS_POS_BAD)) health &= ~128u;
    if (t->failed_rotors) health &= ~32768u;
    if (f & FS_SENS_VBAT) health &= ~33554432u;
    if (!env->fc->ok) health &= ~268435456u;
    float ia = env->ibat_a;
    int32_t i_ca = fm_isfinitef(ia) ? (int32_t)(ia * 100.0f) : -1;
    mav_val_t v[13] = {MAV_U(present), MAV_U(present), MAV_U(health), MAV_U(0),
                       MAV_U((uint16_t)(t->vbat_v * 1000.0f)), MAV_I(i_ca), MAV_U(0),
                       MAV_U(mv->rx.n_crc_bad & 0xFFFFu), MAV_U(0), MAV_U(0), MAV_U(0), MAV_U(0), MAV_I(-1)};
    mav_vehicle_send(mv, MAV_ID_SYS_STATUS, v, 13);
}

static void send_attitude(mav_vehicle_t *mv, const mav_env_t *env, int quat)
{
    const fc_telemetry_t *t = &env->out->tlm;
    float q[4], e[3];
    mav_q_ned_of_world(t->q_est, q);
    euler_zyx(q, e);
    const float *w = env->fc->est.w_b_rad_s; /* FLU -> FRD: (p, -q, -r) */
    if (quat) {
        mav_val_t v[8] = {MAV_U(t->t_ms), MAV_F(q[0]), MAV_F(q[1]), MAV_F(q[2]), MAV_F(q[3]),
                          MAV_F(w[0]), MAV_F(-w[1]), MAV_F(-w[2])};
        mav_vehicle_send(mv, MAV_ID_ATTITUDE_QUATERNION, v, 8);
    } else {
        mav_val_t v[7] = {MAV_U(t->t_ms), MAV_F(e[0]), MAV_F(e[1]), MAV_F(e[2]), MAV_F(w[0]), MAV_F(-w[1]),
                          MAV_F(-w[2])};
        mav_vehicle_send(mv, MAV_ID_ATTITUDE, v, 7);
    }
}

static void send_local(mav_vehicle_t *mv, const mav_env_t *env)
{
    const fc_telemetry_t *t = &env->out->tlm;
    float p[3], vv[3];
    mav_ned_of_world(t->p_est_m, p);
    mav_ned_of_world(t->v_est_m_s, vv);
    mav_val_t v[7] = {MAV_U(t->t_ms), MAV_F(p[0]), MAV_F(p[1]), MAV_F(p[2]), MAV_F(vv[0]), MAV_F(vv[1]),
                      MAV_F(vv[2])};
    mav_vehicle_send(mv, MAV_ID_LOCAL_POSITION_NED, v, 7);
}

static void send_global(mav_vehicle_t *mv, const mav_env_t *env)
{
    const fc_telemetry_t *t = &env->out->tlm;
    int32_t lat, lon;
    global_of_world(&mv->set, t->p_est_m, &lat, &lon);
    float vv[3], q[4];
    mav_ned_of_world(t->v_est_m_s, vv);
    mav_q_ned_of_world(t->q_est, q);
    float hdg = yaw_of(q) * DEG_PER_RAD;
    if (hdg < 0.0f) hdg += 360.0f;
    uint16_t hdg_cd = (uint16_t)(hdg * 100.0f);
    if (hdg_cd >= 36000u) hdg_cd = 0;
    mav_val_t v[9] = {MAV_U(t->t_ms), MAV_I(lat), MAV_I(lon),
                      MAV_I((int32_t)((mv->set.origin_alt_m + t->p_est_m[2]) * 1000.0f)),
                      MAV_I((int32_t)(t->p_est_m[2] * 1000.0f)), MAV_I((int16_t)(vv[0] * 100.0f)),
                      MAV_I((int16_t)(vv[1] * 100.0f)), MAV_I((int16_t)(vv[2] * 100.0f)), MAV_U(hdg_cd)};
    mav_vehicle_send(mv, MAV_ID_GLOBAL_POSITION_INT, v, 9);
}

static void send_home(mav_vehicle_t *mv)
{
    mav_val_t v[14] = {MAV_I(e7_of_deg(mv->set.origin_lat_deg)), MAV_I(e7_of_deg(mv->set.origin_lon_deg)),
                       MAV_I((int32_t)(mv->set.origin_alt_m * 1000.0f)), MAV_F(0), MAV_F(0), MAV_F(0),
                       MAV_F(1), MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0), MAV_U(0)};
    mav_vehicle_send(mv, MAV_ID_HOME_POSITION, v, 14);
}

static void send_ext_state(mav_vehicle_t *mv, const mav_env_t *env)
{
    const fc_telemetry_t *t = &env->out->tlm;
    uint8_t ls = LANDED_ON_GROUND;
    if (t->state == FS_LAND) ls = LANDED_LANDING;
    else if (fs_is_armed((fs_state_t)t->state)) ls = t->airborne ? LANDED_IN_AIR : (mv->takeoff_z > 0.0f ? LANDED_TAKEOFF : LANDED_ON_GROUND);
    mav_val_t v[2] = {MAV_U(0), MAV_U(ls)};
    mav_vehicle_send(mv, MAV_ID_EXTENDED_SYS_STATE, v, 2);
}

static void send_battery(mav_vehicle_t *mv, const mav_env_t *env)
{
    const fc_telemetry_t *t = &env->out->tlm;
    float ia = env->ibat_a;
    mav_val_t v[19];
    size_t k = 0;
    v[k++].i = -1;                       /* current_consumed: not measured */
    v[k++].i = -1;                       /* energy_consumed */
    v[k++].i = 32767;                    /* temperature: unknown */
    float mv_f = t->vbat_v * 1000.0f;
    v[k++].u = mv_f > 0.0f && mv_f < 65534.0f ? (uint16_t)mv_f : 65534u;
    for (int i = 1; i < 10; i++) v[k++].u = 65535u;
    v[k++].i = fm_isfinitef(ia) ? (int16_t)(ia * 100.0f) : -1;
    v[k++].u = 0;                        /* id */
    v[k++].u = 0;                        /* function: unknown */
    v[k++].u = 0;                        /* type: unknown */
    v[k++].i = -1;                       /* remaining: unknown */
    mav_vehicle_send(mv, MAV_ID_BATTERY_STATUS, v, k);
}

static void send_servo(mav_vehicle_t *mv, const mav_env_t *env)
{
    const fc_output_t *o = env->out;
    mav_val_t v[18];
    memset(v, 0, sizeof v);
    v[0].u = o->tlm.t_ms * 1000u;
    int analog = env->af->esc_protocol < AF_ESC_DSHOT150;
    for (int i = 0; i < 16; i++) {
        float us = i >= o->n_rotors ? 0.0f : (analog ? o->pulse_us[i] : 1000.0f + 1000.0f * o->duty[i]);
        uint32_t u = us > 0.0f && us < 65535.0f ? (uint32_t)us : 0u;
        v[i < 8 ? 1 + i : 10 + (i - 8)].u = u;
    }
    v[9].u = 0; /* port */
    mav_vehicle_send(mv, MAV_ID_SERVO_OUTPUT_RAW, v, 18);
}

static void send_esc(mav_vehicle_t *mv, const mav_env_t *env, int info)
{
    const fc_output_t *o = env->out;
    int n = o->n_rotors;
    for (int base = 0; base < n; base += 4) {
        mav_val_t v[20];
        memset(v, 0, sizeof v);
        v[0].u = (uint64_t)o->tlm.t_ms * 1000u;
        if (info) {
            /* time, error_count[4], counter, failure_flags[4], temperature[4], index, count,
             * connection_type, info */
            uint8_t online = 0;
            for (int k = 0; k < 4; k++) {
                int i = base + k;
                v[10 + k].i = 32767; /* temperature unknown (INT16_MAX) */
                if (i >= n) continue;
                int failed = (o->tlm.failed_rotors >> i) & 1u;
                v[6 + k].u = failed ? 32u : 0u; /* ESC_FAILURE_MOTOR_STUCK */
                if (!failed) online |= (uint8_t)(1u << k);
            }
            v[5].u = mv->tx.seq;
            v[14].u = (uint64_t)base;
            v[15].u = (uint64_t)n;
            int p = env->af->esc_protocol;
            v[16].u = p >= AF_ESC_DSHOT150 ? 5u : (p == AF_ESC_PWM ? 0u : 2u); /* DSHOT, PPM, ONESHOT */
            v[17].u = online;
            mav_vehicle_send(mv, MAV_ID_ESC_INFO, v, 18);
        } else {
            /* time, rpm[4], voltage[4], current[4], index */
            for (int k = 0; k < 4; k++) {
                int i = base + k;
                if (i >= n) continue;
                v[1 + k].i = (int32_t)(o->tlm.phi_est_rad_s[i] * (60.0f / (2.0f * FM_PI_F)));
                v[5 + k].f = o->tlm.vbat_v;
                v[9 + k].f = 0.0f;
            }
            v[13].u = (uint64_t)base;
            mav_vehicle_send(mv, MAV_ID_ESC_STATUS, v, 14);
        }
    }
}

static void send_rc(mav_vehicle_t *mv, const mav_env_t *env)
{
    /* no RC channels known here (the RC decoder's own telemetry): chancount 0 */
    mav_val_t v[21];
    v[0].u = env->out->tlm.t_ms;
    for (int i = 1; i <= 18; i++) v[i].u = 65535u;
    v[19].u = 0;
    v[20].u = 255;
    mav_vehicle_send(mv, MAV_ID_RC_CHANNELS, v, 21);
}

static void send_mission_current(mav_vehicle_t *mv)
{
    uint8_t state = mv->n_items == 0 ? 1 : (mv->mis_active ? 3 : (mv->mis_done ? 5 : 2));
    mav_val_t v[7] = {MAV_U(mv->cur), MAV_U(mv->n_items), MAV_U(state), MAV_U(mv->mode == MAV_MODE_MISSION),
                      MAV_U(0), MAV_U(0), MAV_U(0)};
    mav_vehicle_send(mv, MAV_ID_MISSION_CURRENT, v, 7);
}

static void send_version(mav_vehicle_t *mv)
{
    uint32_t caps = CAP_PARAM_FLOAT | CAP_MISSION_INT | CAP_COMMAND_INT | CAP_SET_ATTITUDE_TARGET |
                    CAP_SET_POSITION_TARGET_LOCAL_NED | CAP_MAVLINK2 | CAP_PARAM_ENCODE_C_CAST;
    mav_val_t v[8] = {MAV_U(caps), MAV_U(0), MAV_U(0x00010000u), MAV_U(0), MAV_U(0), MAV_U(0), MAV_U(0), MAV_U(0)};
    mav_vehicle_send(mv, MAV_ID_AUTOPILOT_VERSION, v, 8);
}

static void send_protocol(mav_vehicle_t *mv)
{
    mav_val_t v[3] = {MAV_U(200), MAV_U(100), MAV_U(200)};
    mav_vehicle_send(mv, MAV_ID_PROTOCOL_VERSION, v, 3);
}

static void send_stream(mav_vehicle_t *mv, const mav_env_t *env, int i)
{
    switch (STREAM_ID[i]) {
    case MAV_ID_HEARTBEAT: send_heartbeat(mv, env); break;
    case MAV_ID_SYS_STATUS: send_sys_status(mv, env); break;
    case MAV_ID_ATTITUDE: send_attitude(mv, env, 0); break;
    case MAV_ID_ATTITUDE_QUATERNION: send_attitude(mv, env, 1); break;
    case MAV_ID_LOCAL_POSITION_NED: send_local(mv, env); break;
    case MAV_ID_GLOBAL_POSITION_INT: send_global(mv, env); break;
    case MAV_ID_EXTENDED_SYS_STATE: send_ext_state(mv, env); break;
    case MAV_ID_BATTERY_STATUS: send_battery(mv, env); break;
    case MAV_ID_SERVO_OUTPUT_RAW: send_servo(mv, env); break;
    case MAV_ID_ESC_STATUS: send_esc(mv, env, 0); break;
    case MAV_ID_ESC_INFO: send_esc(mv, env, 1); break;
    case MAV_ID_RC_CHANNELS: send_rc(mv, env); break;
    case MAV_ID_MISSION_CURRENT: send_mission_current(mv); break;
    case MAV_ID_HOME_POSITION: send_home(mv); break;
    default: break;
    }
}

/* ---- parameters ---- */

static void send_param(mav_vehicle_t *mv, const mav_env_t *env, int idx)
{
    char name[MAV_PARAM_ID_LEN + 1];
    float value;
    uint8_t type;
    if (mav_param_get(env, &mv->set, idx, name, &value, &type)) return;
    mav_val_t v[5] = {MAV_F(value), MAV_U(mav_param_count(env)), MAV_U(idx), MAV_S(name), MAV_U(type)};
    mav_vehicle_send(mv, MAV_ID_PARAM_VALUE, v, 5);
}

static void param_set(mav_vehicle_t *mv, mav_env_t *env, const mav_val_t *v)
{
    char id[MAV_PARAM_ID_LEN + 1];
    memcpy(id, v[3].s, MAV_PARAM_ID_LEN);
    id[MAV_PARAM_ID_LEN] = '\0';
    int idx = mav_param_find(env, id);
    if (idx < 0) {
        char t[50];
        size_t k = str_add(t, 0, sizeof t, "param set: unknown ");
        str_add(t, k, sizeof t, id);
        mav_vehicle_text(mv, SEV_WARNING, t);
        return;
    }
    int reinit = 0;
    mav_pset_t r = mav_param_set(env, &mv->set, idx, v[0].f, &reinit);
    if (r == MAV_PSET_OK) {
        if (reinit) mav_reinit_fc(env);
        if (mv->set.save_on_set) mv->save_req = 1;
        mv->tx.sysid = (uint8_t)mv->set.sys_id;
    } else {
        char t[50];
        size_t k = str_add(t, 0, sizeof t, id);
        str_add(t, k, sizeof t, r == MAV_PSET_ARMED ? ": refused while armed" : ": out of range");
        mav_vehicle_text(mv, SEV_WARNING, t);
    }
    send_param(mv, env, idx); /* always: the value now in force */
}

/* ---- commands ---- */

typedef struct {
    uint16_t cmd;
    float p[7];
    int32_t x, y;     /* COMMAND_INT */
    uint8_t is_int, frame, sys, comp;
} cmd_t;

static void hold_here(mav_vehicle_t *mv, const mav_env_t *env)
{
    const fc_telemetry_t *t = &env->out->tlm;
    fc_cmd_t *c = &mv->cmd;
    c->mode = FC_MODE_POSITION;
    c->waypoint = 1;
    c->use_q = 0;
    memcpy(c->p_w_m, t->p_est_m, sizeof c->p_w_m);
    memset(c->v_w_m_s, 0, sizeof c->v_w_m_s);
    memset(c->a_w_m_s2, 0, sizeof c->a_w_m_s2);
    c->yaw_rad = yaw_of(t->q_est);
    mv->vel_only = 0;
}

static int armed(const mav_env_t *env) { return fs_is_armed((fs_state_t)env->out->tlm.state); }

/* ask the flight stack to arm; the ACK waits for its answer */
static int request_arm(mav_vehicle_t *mv, const mav_env_t *env, const cmd_t *c)
{
    if (!env->fc->ok) {
        mav_vehicle_text(mv, SEV_CRITICAL, "arm refused: the airframe cannot fly");
        return RES_DENIED;
    }
    mv->mode = MAV_MODE_POSITION;
    hold_here(mv, env);
    mv->cmd.land = 0;
    mv->arm_want = 1;
    mv->arm_edge = 1;
    mv->ack_pending = 1;
    mv->ack_want_armed = 1;
    mv->ack_cmd = c->cmd;
    mv->ack_sys = c->sys;
    mv->ack_comp = c->comp;
    mv->ack_deadline_us = mv->now_us + ARM_WAIT_US;
    return -1;
}

static void mission_begin(mav_vehicle_t *mv, uint16_t first)
{
    mv->cur = first < mv->n_items ? first : 0;
    mv->mis_active = 1;
    mv->mis_done = 0;
    mv->mis_started_item = 0;
    mv->mis_hold_us = 0;
    mv->mode = MAV_MODE_MISSION;
    mv->once[stream_of(MAV_ID_MISSION_CURRENT)] = 1;
}

static float takeoff_alt(const mav_vehicle_t *mv, float p7)
{
    /* COMMAND_LONG takeoff: param7 is an altitude; above the origin's AMSL
     * height it is taken as AMSL, else as height above the origin */
    if (!fm_isfinitef(p7) || p7 <= 0.0f) return mv->set.takeoff_alt_m;
    if (p7 > mv->set.origin_alt_m && p7 < mv->set.origin_alt_m + 1000.0f) return p7 - mv->set.origin_alt_m;
    return p7;
}

static int motor_test(mav_vehicle_t *mv, const mav_env_t *env, const cmd_t *c)
{
    int n = env->af->n_rotors;
    int first = (int)c->p[0], count = (int)c->p[4];
    if (armed(env) || first < 1 || first > n) return RES_DENIED;
    if (count < 1) count = 1;
    float duty;
    if ((int)c->p[1] == 0) duty = c->p[2] / 100.0f;                  /* MOTOR_TEST_THROTTLE_PERCENT */
    else if ((int)c->p[1] == 1) duty = (c->p[2] - 1000.0f) / 1000.0f; /* PWM */
    else return RES_UNSUPPORTED;
    if (!(duty >= 0.0f && duty <= 1.0f) || !(c->p[3] > 0.0f && c->p[3] <= 30.0f)) return RES_DENIED;
    bench_cfg_t *b = &mv->bench;
    memset(b, 0, sizeof *b);
    b->n_rotors = n;
    for (int i = first - 1; i < first - 1 + count && i < n; i++) b->motor_mask |= 1u << i;
    b->duty_max = duty > 0.0f ? duty : 0.01f;
    b->ramp_down_per_s = 2.0f;
    b->link_timeout_s = mv->set.gcs_timeout_s;
    b->abort_ramp_per_s = 0.0f;
    b->profile.n_segments = 1;
    b->profile.seg[0].kind = BENCH_SEG_STEP;
    b->profile.seg[0].duty = duty;
    b->profile.seg[0].hold_s = c->p[3];
    mv->bench_req = 1;
    return RES_ACCEPTED;
}

static int set_mode(mav_vehicle_t *mv, const mav_env_t *env, uint32_t mode)
{
    switch (mode) {
    case MAV_MODE_POSITION:
        mv->mis_active = 0;
        if (mv->mode != MAV_MODE_POSITION) hold_here(mv, env);
        mv->mode = (uint8_t)mode;
        return RES_ACCEPTED;
    case MAV_MODE_ATTITUDE: case MAV_MODE_RATE: case MAV_MODE_MANUAL:
        mv->mis_active = 0;
        mv->mode = (uint8_t)mode;
        mv->stream_last_us = mv->now_us; /* the stream has offb_timeout_s to begin */
        mv->cmd.mode = mode == MAV_MODE_RATE ? FC_MODE_RATE : FC_MODE_ATTITUDE;
        if (mode == MAV_MODE_MANUAL) mv->yaw_manual = yaw_of(env->out->tlm.q_est);
        mv->cmd.throttle = 0.0f;
        return RES_ACCEPTED;
    case MAV_MODE_MISSION:
        if (mv->n_items == 0) return RES_DENIED;
        mission_begin(mv, mv->cur);
        return RES_ACCEPTED;
    case MAV_MODE_LAND:
        if (!armed(env)) return RES_DENIED;
        mv->mis_active = 0;
        mv->mode = MAV_MODE_LAND;
        mv->cmd.land = 1;
        return RES_ACCEPTED;
    default:
        return RES_DENIED;
    }
}

static int flight_command(uint16_t cmd)
{
    return cmd == CMD_ARM_DISARM || cmd == CMD_NAV_TAKEOFF || cmd == CMD_NAV_LAND || cmd == CMD_DO_SET_MODE ||
           cmd == CMD_MISSION_START || cmd == CMD_DO_REPOSITION || cmd == CMD_DO_MOTOR_TEST || cmd == CMD_REBOOT;
}

static int do_command(mav_vehicle_t *mv, mav_env_t *env, const cmd_t *c)
{
    if (mv->watch_only && flight_command(c->cmd)) return RES_TEMP_REJECTED;
    switch (c->cmd) {
    case CMD_ARM_DISARM:
        if (c->p[0] == 1.0f) {
            if (armed(env)) {
                /* armed by another source (the radio): an ARM is the ground
                 * station's bid to take over (firmware/cmd_source.h: an arm edge
                 * from here, holding where the vehicle is) */
                if (!mv->arm_want) {
                    mv->mode = MAV_MODE_POSITION;
                    hold_here(mv, env);
                    mv->cmd.land = 0;
                    mv->arm_want = 1;
                    mv->arm_edge = 1;
                }
                return RES_ACCEPTED;
            }
            return request_arm(mv, env, c);
        }
        if (c->p[0] != 0.0f) return RES_DENIED;
        if (!armed(env)) {
            mv->arm_want = 0;
            return RES_ACCEPTED;
        }
        /* the failsafe obeys a disarm request at any time (force or not) */
        mv->arm_want = 0;
        mv->ack_pending = 1;
        mv->ack_want_armed = 0;
        mv->ack_cmd = c->cmd;
        mv->ack_sys = c->sys;
        mv->ack_comp = c->comp;
        mv->ack_deadline_us = mv->now_us + ARM_WAIT_US;
        return -1;
    case CMD_NAV_TAKEOFF: {
        float alt = c->is_int && (c->frame == FRAME_GLOBAL_REL || c->frame == FRAME_GLOBAL_REL_INT ||
                                  c->frame == FRAME_LOCAL_NED)
                        ? (c->frame == FRAME_LOCAL_NED ? -c->p[6] : c->p[6])
                        : takeoff_alt(mv, c->p[6]);
        if (!(alt > 0.0f)) alt = mv->set.takeoff_alt_m;
        if (env->out->tlm.state == FS_LAND) return RES_DENIED;
        mv->mis_active = 0;
        mv->takeoff_z = alt;
        if (armed(env)) {
            mv->mode = MAV_MODE_POSITION;
            hold_here(mv, env);
            mv->cmd.p_w_m[2] = alt;
            return RES_ACCEPTED;
        }
        int r = request_arm(mv, env, c);
        if (r < 0) mv->takeoff_pending = 1;
        return r;
    }
    case CMD_NAV_LAND:
        return set_mode(mv, env, MAV_MODE_LAND);
    case CMD_DO_SET_MODE:
        if (!((int)c->p[0] & MODE_FLAG_CUSTOM)) return RES_DENIED;
        return set_mode(mv, env, (uint32_t)c->p[1]);
    case CMD_MISSION_START: {
        if (mv->n_items == 0) return RES_DENIED;
        uint16_t first = c->p[0] > 0.0f ? (uint16_t)c->p[0] : 0;
        mission_begin(mv, first);
        if (armed(env)) return RES_ACCEPTED;
        int r = request_arm(mv, env, c);
        mv->mode = MAV_MODE_MISSION; /* request_arm put it in POSITION */
        return r;
    }
    case CMD_DO_REPOSITION: {
        float w[3];
        if (!c->is_int || !armed(env)) return RES_DENIED;
        if (!world_of_item(&mv->set, c->frame, c->x, c->y, c->p[6], w)) return RES_UNSUPPORTED;
        mv->mis_active = 0;
        if (mv->mode != MAV_MODE_POSITION) hold_here(mv, env);
        mv->mode = MAV_MODE_POSITION;
        mv->vel_only = 0;
        memcpy(mv->cmd.p_w_m, w, sizeof w);
        mv->cmd.waypoint = 1;
        if (fm_isfinitef(c->p[3])) mv->cmd.yaw_rad = -c->p[3];
        return RES_ACCEPTED;
    }
    case CMD_DO_MOTOR_TEST:
        return motor_test(mv, env, c);
    case CMD_REBOOT:
        if ((int)c->p[0] == 0) return RES_ACCEPTED;
        if ((int)c->p[0] != 1) return RES_UNSUPPORTED;
        if (armed(env)) return RES_DENIED;
        mv->reboot_req = 1;
        return RES_ACCEPTED;
    case CMD_PREFLIGHT_STORAGE:
        if ((int)c->p[0] == 1) { mv->save_req = 1; return RES_ACCEPTED; }
        if ((int)c->p[0] == 0) return RES_ACCEPTED; /* the store is read at boot */
        return RES_UNSUPPORTED;
    case CMD_SET_MESSAGE_INTERVAL: {
        int s = stream_of((uint32_t)c->p[0]);
        if (s < 0) return RES_DENIED;
        float us = c->p[1];
        if (us < 0.0f) mv->interval_us[s] = 0;
        else if (us == 0.0f) mv->interval_us[s] = STREAM_MS[s] * 1000u;
        else mv->interval_us[s] = us < 10000.0f ? 10000u : (us > 6e7f ? 60000000u : (uint32_t)us); /* <= 100 Hz */
        mv->due_us[s] = mv->now_us;
        return RES_ACCEPTED;
    }
    case CMD_GET_MESSAGE_INTERVAL: {
        int s = stream_of((uint32_t)c->p[0]);
        int32_t us = s < 0 ? 0 : (mv->interval_us[s] ? (int32_t)mv->interval_us[s] : -1);
        mav_val_t v[2] = {MAV_I(us), MAV_U((uint32_t)c->p[0])};
        mav_vehicle_send(mv, MAV_ID_MESSAGE_INTERVAL, v, 2);
        return RES_ACCEPTED;
    }
    case CMD_REQUEST_MESSAGE: {
        uint32_t id = (uint32_t)c->p[0];
        int s = stream_of(id);
        if (s >= 0) mv->once[s] = 1;
        else if (id == MAV_ID_AUTOPILOT_VERSION) mv->send_version = 1;
        else if (id == MAV_ID_PROTOCOL_VERSION) mv->send_protocol = 1;
        else if (id == MAV_ID_PARAM_VALUE && c->p[1] >= 0.0f) send_param(mv, env, (int)c->p[1]);
        else return RES_UNSUPPORTED;
        return RES_ACCEPTED;
    }
    case CMD_REQUEST_PROTOCOL_VERSION: mv->send_protocol = 1; return RES_ACCEPTED;
    case CMD_REQUEST_AUTOPILOT_CAPABILITIES: mv->send_version = 1; return RES_ACCEPTED;
    case CMD_GET_HOME: mv->once[stream_of(MAV_ID_HOME_POSITION)] = 1; return RES_ACCEPTED;
    default:
        return RES_UNSUPPORTED;
    }
}

static void command(mav_vehicle_t *mv, mav_env_t *env, const cmd_t *c)
{
    mv->n_cmd++;
    if (mv->ack_pending && c->cmd == mv->ack_cmd) return; /* a retry: the answer is on its way */
    if (mv->ack_pending && flight_command(c->cmd)) { /* another flight command supersedes it */
        ack(mv, mv->ack_cmd, mv->ack_want_armed ? RES_DENIED : RES_FAILED, mv->ack_sys, mv->ack_comp);
        mv->ack_pending = 0;
    }
    int r = do_command(mv, env, c);
    if (r >= 0) ack(mv, c->cmd, (uint8_t)r, c->sys, c->comp);
    if (mv->send_version) { send_version(mv); mv->send_version = 0; }
    if (mv->send_protocol) { send_protocol(mv); mv->send_protocol = 0; }
}

/* ---- offboard targets ---- */

static void position_target(mav_vehicle_t *mv, const mav_env_t *env, const mav_val_t *v)
{
    /* time, x y z, vx vy vz, afx afy afz, yaw, yaw_rate, type_mask, target sys, comp, frame */
    uint16_t mask = (uint16_t)v[12].u;
    uint8_t frame = (uint8_t)v[15].u;
    if (frame != FRAME_LOCAL_NED && frame != FRAME_LOCAL_OFFSET_NED) return;
    if (mv->mode != MAV_MODE_POSITION || mv->mis_active) {
        mv->mis_active = 0;
        hold_here(mv, env);
        mv->mode = MAV_MODE_POSITION;
    }
    fc_cmd_t *c = &mv->cmd;
    int pos = (mask & 7u) != 7u, vel = (mask & 0x38u) != 0x38u, acc = (mask & 0x1C0u) != 0x1C0u;
    float base[3] = {0, 0, 0};
    if (frame == FRAME_LOCAL_OFFSET_NED) memcpy(base, env->out->tlm.p_est_m, sizeof base);
    for (int k = 0; k < 3; k++) {
        float sgn = k == 0 ? 1.0f : -1.0f; /* NED -> world */
        if (pos && !(mask & (1u << k))) c->p_w_m[k] = base[k] + sgn * v[1 + k].f;
        c->v_w_m_s[k] = vel && !(mask & (8u << k)) ? sgn * v[4 + k].f : 0.0f;
        c->a_w_m_s2[k] = acc && !(mask & (64u << k)) ? sgn * v[7 + k].f : 0.0f;
    }
    if (!(mask & 0x400u) && fm_isfinitef(v[10].f)) c->yaw_rad = -v[10].f;
    c->mode = FC_MODE_POSITION;
    c->use_q = 0;
    /* a position alone is a waypoint for the onboard reference; with velocity
     * or acceleration it is the setpoint itself; a velocity alone moves the
     * setpoint (streamed) */
    c->waypoint = pos && !vel && !acc;
    mv->vel_only = !pos && vel;
    if (mv->vel_only) memcpy(mv->vel_sp, c->v_w_m_s, sizeof mv->vel_sp);
    mv->stream_last_us = mv->now_us;
}

static void attitude_target(mav_vehicle_t *mv, const mav_env_t *env, const mav_val_t *v)
{
    /* time, q[4], body roll/pitch/yaw rate, thrust, sys, comp, type_mask, thrust_body[3] */
    uint8_t mask = (uint8_t)v[11].u;
    fc_cmd_t *c = &mv->cmd;
    float q[4] = {v[1].f, v[2].f, -v[3].f, -v[4].f}; /* NED/FRD -> world/FLU */
    int att = !(mask & 128u), thr = !(mask & 64u);
    float n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
    if (att && !(n2 > 0.5f && n2 < 1.5f)) return;
    mv->mis_active = 0;
    mv->vel_only = 0;
    if (att && !thr && env->fc->act.force_rank >= 3) {
        /* fully actuated: the attitude apart, the position held */
        if (mv->mode != MAV_MODE_POSITION) hold_here(mv, env);
        mv->mode = MAV_MODE_POSITION;
        c->mode = FC_MODE_POSITION;
        c->use_q = 1;
        float inv = 1.0f / fm_sqrtf(n2);
        for (int k = 0; k < 4; k++) c->q_bw[k] = q[k] * inv;
        return;
    }
    if (att) {
        float inv = 1.0f / fm_sqrtf(n2);
        for (int k = 0; k < 4; k++) c->q_bw[k] = q[k] * inv;
        c->mode = FC_MODE_ATTITUDE;
        mv->mode = MAV_MODE_ATTITUDE;
    } else {
        c->rate_b_rad_s[0] = mask & 1u ? 0.0f : v[5].f;
        c->rate_b_rad_s[1] = mask & 2u ? 0.0f : -v[6].f;
        c->rate_b_rad_s[2] = mask & 4u ? 0.0f : -v[7].f;
        c->mode = FC_MODE_RATE;
        mv->mode = MAV_MODE_RATE;
    }
    c->use_q = 0;
    if (thr) c->throttle = fm_clampf(v[8].f, 0.0f, 1.0f);
    mv->stream_last_us = mv->now_us;
}

static void manual_control(mav_vehicle_t *mv, const mav_env_t *env, const mav_val_t *v)
{
    /* x pitch (forward +), y roll (right +), z thrust 0..1000, r yaw (right +) */
    if (armed(env) && mv->mode != MAV_MODE_MANUAL) return; /* a flying mode keeps its source */
    if (mv->mode != MAV_MODE_MANUAL) set_mode(mv, env, MAV_MODE_MANUAL);
    float tilt = env->fc->prm.ctl.tilt_max_rad;
    float x = fm_clampf((float)(int32_t)v[0].i / 1000.0f, -1.0f, 1.0f), y = fm_clampf((float)(int32_t)v[1].i / 1000.0f, -1.0f, 1.0f);
    float z = fm_clampf((float)(int32_t)v[2].i / 1000.0f, 0.0f, 1.0f), r = fm_clampf((float)(int32_t)v[3].i / 1000.0f, -1.0f, 1.0f);
    float dt = mv->stream_last_us ? (float)(mv->now_us - mv->stream_last_us) * 1e-6f : 0.0f;
    if (dt > 0.2f) dt = 0.2f;
    if (armed(env)) mv->yaw_manual -= r * 1.5f * dt; /* yaw right = clockwise from above */
    q_of_euler(y * tilt, x * tilt, mv->yaw_manual, mv->cmd.q_bw);
    mv->cmd.mode = FC_MODE_ATTITUDE;
    mv->cmd.use_q = 0;
    mv->cmd.throttle = z;
    mv->stream_last_us = mv->now_us;
}

/* ---- missions ---- */

static void mission_ack(mav_vehicle_t *mv, uint8_t sys, uint8_t comp, uint8_t type, uint8_t mtype)
{
    mav_val_t v[5] = {MAV_U(sys), MAV_U(comp), MAV_U(type), MAV_U(mtype), MAV_U(0)};
    mav_vehicle_send(mv, MAV_ID_MISSION_ACK, v, 5);
}

static void mission_request(mav_vehicle_t *mv)
{
    mav_val_t v[4] = {MAV_U(mv->up_next), MAV_U(mv->up_sys), MAV_U(mv->up_comp), MAV_U(0)};
    mav_vehicle_send(mv, MAV_ID_MISSION_REQUEST_INT, v, 4);
    mv->up_due_us = mv->now_us + MIS_RETRY_US;
}

static void send_item(mav_vehicle_t *mv, uint16_t seq, uint8_t sys, uint8_t comp)
{
    if (seq >= mv->n_items) {
        mission_ack(mv, sys, comp, MIS_INVALID_SEQUENCE, 0);
        return;
    }
    const mav_item_t *it = &mv->items[seq];
    mav_val_t v[15] = {MAV_F(it->p[0]), MAV_F(it->p[1]), MAV_F(it->p[2]), MAV_F(it->p[3]), MAV_I(it->x),
                       MAV_I(it->y), MAV_F(it->z), MAV_U(seq), MAV_U(it->cmd), MAV_U(sys), MAV_U(comp),
                       MAV_U(it->frame), MAV_U(seq == mv->cur), MAV_U(it->autocontinue), MAV_U(0)};
    mav_vehicle_send(mv, MAV_ID_MISSION_ITEM_INT, v, 15);
}

static uint8_t item_check(const mav_item_t *it)
{
    switch (it->cmd) {
    case CMD_NAV_WAYPOINT: case CMD_NAV_LOITER_UNLIM: case CMD_NAV_LAND: case CMD_NAV_TAKEOFF:
        break;
    default:
        return MIS_UNSUPPORTED;
    }
    switch (it->frame) {
    case FRAME_GLOBAL: case FRAME_LOCAL_NED: case FRAME_GLOBAL_REL: case FRAME_GLOBAL_INT:
    case FRAME_GLOBAL_REL_INT: case FRAME_MISSION:
        return MIS_ACCEPTED;
    default:
        return MIS_UNSUPPORTED_FRAME;
    }
}

static void mission_item(mav_vehicle_t *mv, const mav_msg_t *m, const mav_val_t *v)
{
    uint16_t seq = (uint16_t)v[7].u;
    if ((uint8_t)v[14].u != 0) return; /* not a mission item */
    if (!mv->up_active || m->sysid != mv->up_sys) return;
    if (seq != mv->up_next) { /* out of order: ask again for the one we need */
        mission_request(mv);
        return;
    }
    mav_item_t it;
    for (int k = 0; k < 4; k++) it.p[k] = v[k].f;
    it.x = (int32_t)v[4].i;
    it.y = (int32_t)v[5].i;
    it.z = v[6].f;
    it.cmd = (uint16_t)v[8].u;
    it.frame = (uint8_t)v[11].u;
    it.autocontinue = (uint8_t)v[13].u;
    uint8_t r = item_check(&it);
    if (r != MIS_ACCEPTED) {
        mv->up_active = 0;
        mission_ack(mv, mv->up_sys, mv->up_comp, r, 0);
        return;
    }
    mv->items[seq] = it;
    mv->up_next++;
    mv->up_tries = 0;
    if (mv->up_next < mv->up_count) {
        mission_request(mv);
        return;
    }
    mv->up_active = 0;
    mv->n_items = mv->up_count;
    mv->cur = 0;
    mv->mis_active = 0;
    mv->mis_done = 0;
    mission_ack(mv, mv->up_sys, mv->up_comp, MIS_ACCEPTED, 0);
    mv->once[stream_of(MAV_ID_MISSION_CURRENT)] = 1;
}

static void mission_count(mav_vehicle_t *mv, const mav_msg_t *m, const mav_val_t *v)
{
    uint16_t n = (uint16_t)v[0].u;
    uint8_t mtype = (uint8_t)v[3].u;
    if (mtype != 0) { mission_ack(mv, m->sysid, m->compid, MIS_UNSUPPORTED, mtype); return; }
    if (n > MAV_MISSION_MAX) { mission_ack(mv, m->sysid, m->compid, MIS_NO_SPACE, 0); return; }
    if (mv->mis_active) { mission_ack(mv, m->sysid, m->compid, MIS_ERROR, 0); return; } /* not while flying it */
    if (n == 0) {
        mv->n_items = 0;
        mv->up_active = 0;
        mission_ack(mv, m->sysid, m->compid, MIS_ACCEPTED, 0);
        return;
    }
    mv->up_active = 1;
    mv->up_count = n;
    mv->up_next = 0;
    mv->up_sys = m->sysid;
    mv->up_comp = m->compid;
    mv->up_tries = 0;
    mission_request(mv);
}

static void mission_step(mav_vehicle_t *mv, const mav_env_t *env)
{
    if (!mv->mis_active || !armed(env) || mv->arm_edge) return;
    if (mv->cur >= mv->n_items) { mv->mis_active = 0; mv->mis_done = 1; return; }
    const mav_item_t *it = &mv->items[mv->cur];
    const fc_telemetry_t *t = &env->out->tlm;
    fc_cmd_t *c = &mv->cmd;
    if (!mv->mis_started_item) {
        mv->mis_started_item = 1;
        mv->mis_hold_us = 0;
        float w[3];
        int have = world_of_item(&mv->set, it->frame, it->x, it->y, it->z, w);
        int no_xy = it->x == 0 && it->y == 0 && it->frame != FRAME_LOCAL_NED;
        if (!have || no_xy) { w[0] = c->p_w_m[0]; w[1] = c->p_w_m[1]; }
        if (!have) w[2] = c->p_w_m[2];
        if (it->cmd == CMD_NAV_TAKEOFF) {
            w[0] = c->p_w_m[0];
            w[1] = c->p_w_m[1];
            if (!(w[2] > 0.0f)) w[2] = mv->set.takeoff_alt_m;
            mv->takeoff_z = w[2];
        }
        memcpy(mv->mis_target, w, sizeof w);
        c->mode = FC_MODE_POSITION;
        c->use_q = 0;
        c->waypoint = 1;
        memset(c->v_w_m_s, 0, sizeof c->v_w_m_s);
        memset(c->a_w_m_s2, 0, sizeof c->a_w_m_s2);
        if (it->cmd == CMD_NAV_LAND) {
            c->land = 1;
        } else {
            memcpy(c->p_w_m, w, sizeof w);
            if (it->cmd == CMD_NAV_WAYPOINT && fm_isfinitef(it->p[3])) c->yaw_rad = -it->p[3] / DEG_PER_RAD;
        }
        mv->once[stream_of(MAV_ID_MISSION_CURRENT)] = 1;
    }
    if (it->cmd == CMD_NAV_LAND || it->cmd == CMD_NAV_LOITER_UNLIM) return; /* ends by disarming / never */
    float d2 = 0.0f;
    for (int k = 0; k < 3; k++) d2 += (t->p_est_m[k] - mv->mis_target[k]) * (t->p_est_m[k] - mv->mis_target[k]);
    float rad = it->cmd == CMD_NAV_WAYPOINT && it->p[1] > 0.0f ? it->p[1] : mv->set.accept_radius_m;
    if (d2 > rad * rad) return;
    if (mv->mis_hold_us == 0) mv->mis_hold_us = mv->now_us | 1u;
    float hold = it->cmd == CMD_NAV_WAYPOINT ? it->p[0] : 0.0f;
    if ((float)(mv->now_us - mv->mis_hold_us) * 1e-6f < hold) return;
    mav_val_t v[1] = {MAV_U(mv->cur)};
    mav_vehicle_send(mv, MAV_ID_MISSION_ITEM_REACHED, v, 1);
    mv->cur++;
    mv->mis_started_item = 0;
    if (mv->cur >= mv->n_items) {
        mv->mis_active = 0;
        mv->mis_done = 1;
        mv->cur = (uint16_t)(mv->n_items - 1);
        mv->mode = MAV_MODE_POSITION; /* hold at the last item */
    }
    mv->once[stream_of(MAV_ID_MISSION_CURRENT)] = 1;
}

/* REQUEST_DATA_STREAM (deprecated; MAVProxy and Mission Planner still send
 * it): a MAV_DATA_STREAM group at rate_hz, or off (start 0) */
static void data_stream(mav_vehicle_t *mv, uint8_t group, uint16_t rate_hz, uint8_t start)
{
    static const struct { uint8_t group; uint16_t id; } G[] = {
        {2, MAV_ID_SYS_STATUS}, {2, MAV_ID_MISSION_CURRENT}, {2, MAV_ID_EXTENDED_SYS_STATE},
        {3, MAV_ID_RC_CHANNELS}, {3, MAV_ID_SERVO_OUTPUT_RAW},
        {6, MAV_ID_LOCAL_POSITION_NED}, {6, MAV_ID_GLOBAL_POSITION_INT},
        {10, MAV_ID_ATTITUDE}, {10, MAV_ID_ATTITUDE_QUATERNION},
        {12, MAV_ID_BATTERY_STATUS}, {12, MAV_ID_ESC_STATUS}, {12, MAV_ID_ESC_INFO}};
    for (size_t k = 0; k < sizeof G / sizeof G[0]; k++) {
        if (group != 0 && G[k].group != group) continue; /* 0: MAV_DATA_STREAM_ALL */
        int s = stream_of(G[k].id);
        mv->interval_us[s] = start && rate_hz ? 1000000u / (rate_hz > 50 ? 50u : rate_hz) : 0u; /* <= 50 Hz */
        mv->due_us[s] = mv->now_us;
    }
}

/* ---- receive ---- */

void mav_vehicle_handle(mav_vehicle_t *mv, mav_env_t *env, const mav_msg_t *m)
{
    const mav_msg_info_t *mi = mav_msg_find(m->msgid);
    if (!mi) return;
    mav_val_t v[64];
    mav_unpack(mi, m->payload, v, 64);
    uint8_t me = (uint8_t)mv->set.sys_id;
    if (m->sysid == me) return; /* our own echo */
    mv->n_rx++;
    mv->gcs_seen = 1;
    mv->gcs_last_us = mv->now_us;
    mv->gcs_sys = m->sysid;
    mv->gcs_comp = m->compid;
/* a message for us: target system 0 (broadcast) or ours, component 0 or ours */
#define FOR_US(s, c) (((s) == 0 || (s) == me) && ((c) == 0 || (c) == MAV_COMP_ID))
    switch (m->msgid) {
    case MAV_ID_HEARTBEAT:
        break;
    case MAV_ID_PARAM_REQUEST_LIST:
        if (FOR_US(v[0].u, v[1].u)) { mv->param_next = 0; mv->param_due_us = mv->now_us; }
        break;
    case MAV_ID_PARAM_REQUEST_READ:
        if (FOR_US(v[1].u, v[2].u)) {
            int idx = (int)v[0].i;
            if (idx < 0) {
                char id[MAV_PARAM_ID_LEN + 1];
                memcpy(id, v[3].s, MAV_PARAM_ID_LEN);
                id[MAV_PARAM_ID_LEN] = '\0';
                idx = mav_param_find(env, id);
            }
            if (idx >= 0) send_param(mv, env, idx);
        }
        break;
    case MAV_ID_PARAM_SET:
        if (FOR_US(v[1].u, v[2].u)) param_set(mv, env, v);
        break;
    case MAV_ID_COMMAND_LONG:
        if (FOR_US(v[8].u, v[9].u)) {
            cmd_t c;
            memset(&c, 0, sizeof c);
            for (int k = 0; k < 7; k++) c.p[k] = v[k].f;
            c.cmd = (uint16_t)v[7].u;
            c.sys = m->sysid;
            c.comp = m->compid;
            command(mv, env, &c);
        }
        break;
    case MAV_ID_COMMAND_INT:
        if (FOR_US(v[8].u, v[9].u)) {
            cmd_t c;
            memset(&c, 0, sizeof c);
            for (int k = 0; k < 4; k++) c.p[k] = v[k].f;
            c.x = (int32_t)v[4].i;
            c.y = (int32_t)v[5].i;
            c.p[4] = (float)c.x;
            c.p[5] = (float)c.y;
            c.p[6] = v[6].f;
            c.cmd = (uint16_t)v[7].u;
            c.frame = (uint8_t)v[10].u;
            c.is_int = 1;
            c.sys = m->sysid;
            c.comp = m->compid;
            command(mv, env, &c);
        }
        break;
    case MAV_ID_SET_POSITION_TARGET_LOCAL_NED:
        if (!mv->watch_only && FOR_US(v[13].u, v[14].u)) position_target(mv, env, v);
        break;
    case MAV_ID_SET_ATTITUDE_TARGET:
        if (!mv->watch_only && FOR_US(v[9].u, v[10].u)) attitude_target(mv, env, v);
        break;
    case MAV_ID_MANUAL_CONTROL:
        if (!mv->watch_only && v[5].u == me) manual_control(mv, env, v);
        break;
    case MAV_ID_REQUEST_DATA_STREAM:
        if (FOR_US(v[1].u, v[2].u)) data_stream(mv, (uint8_t)v[3].u, (uint16_t)v[0].u, (uint8_t)v[4].u);
        break;
    case MAV_ID_MISSION_COUNT:
        if (FOR_US(v[1].u, v[2].u)) mission_count(mv, m, v);
        break;
    case MAV_ID_MISSION_ITEM_INT:
        if (FOR_US(v[9].u, v[10].u)) mission_item(mv, m, v);
        break;
    case MAV_ID_MISSION_REQUEST_LIST:
        if (FOR_US(v[0].u, v[1].u)) {
            uint16_t n = v[2].u == 0 ? mv->n_items : 0; /* no fence or rally points */
            mav_val_t c[5] = {MAV_U(n), MAV_U(m->sysid), MAV_U(m->compid), MAV_U(v[2].u), MAV_U(0)};
            mav_vehicle_send(mv, MAV_ID_MISSION_COUNT, c, 5);
        }
        break;
    case MAV_ID_MISSION_REQUEST_INT:
    case MAV_ID_MISSION_REQUEST:
        if (FOR_US(v[1].u, v[2].u) && v[3].u == 0) send_item(mv, (uint16_t)v[0].u, m->sysid, m->compid);
        break;
    case MAV_ID_MISSION_CLEAR_ALL:
        if (FOR_US(v[0].u, v[1].u)) {
            if (v[2].u == 0 && !mv->mis_active) { mv->n_items = 0; mv->cur = 0; mv->mis_done = 0; }
            mission_ack(mv, m->sysid, m->compid, mv->mis_active ? MIS_ERROR : MIS_ACCEPTED, (uint8_t)v[2].u);
        }
        break;
    case MAV_ID_MISSION_SET_CURRENT:
        if (FOR_US(v[1].u, v[2].u) && v[0].u < mv->n_items) {
            mv->cur = (uint16_t)v[0].u;
            mv->mis_started_item = 0;
            send_mission_current(mv);
        }
        break;
    case MAV_ID_MISSION_ACK:
        break;
    case MAV_ID_TIMESYNC:
        if (v[0].i == 0) { /* a request: our clock in tc1, theirs back in ts1 (ns) */
            mav_val_t t[4] = {MAV_I((int64_t)mv->now_us * 1000), MAV_I(v[1].i), MAV_U(m->sysid), MAV_U(m->compid)};
            mav_vehicle_send(mv, MAV_ID_TIMESYNC, t, 4);
        }
        break;
    default:
        break;
    }
#undef FOR_US
}

void mav_vehicle_rx(mav_vehicle_t *mv, mav_env_t *env, const uint8_t *b, size_t n, uint32_t now_us)
{
    mv->now_us = now_us;
    for (size_t i = 0; i < n; i++) {
        mav_msg_t m;
        if (mav_parse_byte(&mv->rx, b[i], &m)) mav_vehicle_handle(mv, env, &m);
    }
}

/* ---- the period ---- */

void mav_vehicle_init(mav_vehicle_t *mv, const mav_settings_t *set)
{
    memset(mv, 0, sizeof *mv);
    if (set) mv->set = *set;
    else mav_settings_default(&mv->set);
    mav_parser_init(&mv->rx);
    mv->tx.sysid = (uint8_t)mv->set.sys_id;
    mv->tx.compid = MAV_COMP_ID;
    for (int i = 0; i < MAV_STREAM_COUNT; i++) {
        mv->interval_us[i] = STREAM_MS[i] * 1000u;
        mv->due_us[i] = (uint32_t)i * 7000u; /* phases apart: no burst on a slow UART */
    }
    mv->param_next = -1;
    fc_cmd_neutral(&mv->cmd);
    mv->cmd.waypoint = 1;
    mv->mode = MAV_MODE_POSITION;
}

static void event_text(mav_vehicle_t *mv, const tlm_event_t *e)
{
    char t[51];
    size_t k = 0;
    uint8_t sev = SEV_INFO;
    switch (e->kind) {
    case TLM_EV_STATE:
        k = str_add(t, k, sizeof t, fs_state_name((fs_state_t)e->from));
        k = str_add(t, k, sizeof t, " -> ");
        k = str_add(t, k, sizeof t, fs_state_name((fs_state_t)e->to));
        k = str_add(t, k, sizeof t, ": ");
        k = str_add(t, k, sizeof t, fs_reason_name((fs_reason_t)e->reason));
        sev = e->reason == FS_R_ARM_REQUEST || e->reason == FS_R_DISARM_REQUEST || e->reason == FS_R_LANDED ||
                      e->reason == FS_R_LAND_REQUEST
                  ? SEV_INFO
                  : SEV_CRITICAL;
        break;
    case TLM_EV_ARM_REFUSED:
        k = str_add(t, k, sizeof t, "arm refused: ");
        k = str_add(t, k, sizeof t, fs_reason_name((fs_reason_t)e->reason));
        sev = SEV_CRITICAL;
        break;
    case TLM_EV_ROTOR_FAILED:
        k = str_add(t, k, sizeof t, "rotor ");
        k = uint_add(t, k, sizeof t, e->arg + 1u);
        k = str_add(t, k, sizeof t, " failed");
        sev = SEV_CRITICAL;
        break;
    case TLM_EV_SENSOR:
        k = str_add(t, k, sizeof t, "sensor fault bits ");
        k = uint_add(t, k, sizeof t, e->arg);
        sev = SEV_ERROR;
        break;
    case TLM_EV_BENCH:
        k = str_add(t, k, sizeof t, "motor test: ");
        k = e->arg == 0xffffffffu ? str_add(t, k, sizeof t, "refused") : uint_add(t, k, sizeof t, e->arg & 0xFFu);
        sev = SEV_NOTICE;
        break;
    case TLM_EV_ACTUATION:
        if (e->arg == 0xffffffffu) {
            k = str_add(t, k, sizeof t, "actuation: no zero-torque hover force left");
        } else {
            k = str_add(t, k, sizeof t, "actuation: ");
            k = uint_add(t, k, sizeof t, e->arg & 0xFFu);
            k = str_add(t, k, sizeof t, " force directions, rotor ");
            k = uint_add(t, k, sizeof t, (e->arg >> 8) + 1u);
            k = str_add(t, k, sizeof t, " out");
        }
        sev = SEV_WARNING;
        break;
    default:
        k = str_add(t, k, sizeof t, "event");
        break;
    }
    (void)k;
    mav_vehicle_text(mv, sev, t);
}

void mav_vehicle_step(mav_vehicle_t *mv, mav_env_t *env, uint32_t now_us)
{
    mv->now_us = now_us;
    const fc_telemetry_t *t = &env->out->tlm;
    int refused = 0;
    for (int e = 0; e < t->n_events; e++) {
        event_text(mv, &t->events[e]);
        if (t->events[e].kind == TLM_EV_ARM_REFUSED) refused = 1;
    }
    uint8_t st = t->state;
    /* disarmed (by request, landing or failsafe): back to a quiet command */
    if (st == FS_DISARMED && mv->state_prev != FS_DISARMED) {
        mv->arm_want = 0;
        mv->cmd.land = 0;
        mv->mis_active = 0;
        mv->takeoff_pending = 0;
        mv->takeoff_z = 0.0f;
        mv->vel_only = 0;
        mv->mode = MAV_MODE_POSITION;
    }
    if (st != FS_DISARMED && mv->state_prev == FS_DISARMED && mv->takeoff_pending) {
        mv->takeoff_pending = 0;
        mv->cmd.p_w_m[2] = mv->takeoff_z;
    }
    if (mv->ack_pending) {
        int done = mv->ack_want_armed ? st != FS_DISARMED : st == FS_DISARMED;
        if (done) {
            ack(mv, mv->ack_cmd, RES_ACCEPTED, mv->ack_sys, mv->ack_comp);
            mv->ack_pending = 0;
        } else if ((mv->ack_want_armed && refused) || (int32_t)(now_us - mv->ack_deadline_us) >= 0) {
            ack(mv, mv->ack_cmd, mv->ack_want_armed ? RES_DENIED : RES_FAILED, mv->ack_sys, mv->ack_comp);
            mv->ack_pending = 0;
            if (mv->ack_want_armed) {
                mv->arm_want = 0;
                mv->takeoff_pending = 0;
                mv->mis_active = 0;
            }
        }
    }
    mv->state_prev = st;
    mission_step(mv, env);
    /* mission upload: re-request, give up after MIS_TRIES */
    if (mv->up_active && (int32_t)(now_us - mv->up_due_us) >= 0) {
        if (++mv->up_tries > MIS_TRIES) {
            mv->up_active = 0;
            mission_ack(mv, mv->up_sys, mv->up_comp, MIS_ERROR, 0);
        } else {
            mission_request(mv);
        }
    }
    /* a velocity target moves the setpoint */
    if (mv->vel_only) {
        float dt = env->fc->prm.dt_s;
        for (int k = 0; k < 3; k++) mv->cmd.p_w_m[k] += mv->vel_sp[k] * dt;
    }
    /* parameter list, paced */
    if (mv->param_next >= 0 && (int32_t)(now_us - mv->param_due_us) >= 0) {
        send_param(mv, env, mv->param_next);
        mv->param_next++;
        mv->param_due_us = now_us + PARAM_GAP_US;
        if (mv->param_next >= mav_param_count(env)) mv->param_next = -1;
    }
    for (int i = 0; i < MAV_STREAM_COUNT; i++) {
        int due = mv->interval_us[i] && (int32_t)(now_us - mv->due_us[i]) >= 0;
        if (!due && !mv->once[i]) continue;
        send_stream(mv, env, i);
        mv->once[i] = 0;
        if (due) {
            mv->due_us[i] += mv->interval_us[i];
            if ((int32_t)(now_us - mv->due_us[i]) >= 0) mv->due_us[i] = now_us + mv->interval_us[i];
        }
    }
}

int mav_vehicle_cmd(mav_vehicle_t *mv, uint32_t now_us, fc_cmd_t *out)
{
    if (!mv->gcs_seen) return 0;
    if ((float)(now_us - mv->gcs_last_us) * 1e-6f >= mv->set.gcs_timeout_s) return 0;
    int streamed = mv->mode == MAV_MODE_ATTITUDE || mv->mode == MAV_MODE_RATE || mv->mode == MAV_MODE_MANUAL ||
                   mv->vel_only;
    if (streamed && (float)(now_us - mv->stream_last_us) * 1e-6f >= mv->set.offb_timeout_s) return 0;
    *out = mv->cmd;
    out->link_alive = 1;
    out->arm = mv->arm_want && !mv->arm_edge;
    mv->arm_edge = 0;
    return 1;
}
