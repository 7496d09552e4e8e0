/* firmware/mavlink/mav_msgs.c - the message table and generic pack/unpack
 * (mav_msgs.h). Fields in wire order; E marks an extension. */
#include <string.h>
#include "firmware/mavlink/mav_msgs.h"

#define F(n, t, c) {#n, MT_##t, c, 0}
#define E(n, t, c) {#n, MT_##t, c, 1}

static const mav_field_t HEARTBEAT[] = {F(custom_mode, U32, 1), F(type, U8, 1), F(autopilot, U8, 1),
    F(base_mode, U8, 1), F(system_status, U8, 1), F(mavlink_version, U8_VER, 1)};
static const mav_field_t SYS_STATUS[] = {F(onboard_control_sensors_present, U32, 1),
    F(onboard_control_sensors_enabled, U32, 1), F(onboard_control_sensors_health, U32, 1),
    F(load, U16, 1), F(voltage_battery, U16, 1), F(current_battery, I16, 1), F(drop_rate_comm, U16, 1),
    F(errors_comm, U16, 1), F(errors_count1, U16, 1), F(errors_count2, U16, 1), F(errors_count3, U16, 1),
    F(errors_count4, U16, 1), F(battery_remaining, I8, 1), E(onboard_control_sensors_present_extended, U32, 1),
    E(onboard_control_sensors_enabled_extended, U32, 1), E(onboard_control_sensors_health_extended, U32, 1)};
static const mav_field_t SYSTEM_TIME[] = {F(time_unix_usec, U64, 1), F(time_boot_ms, U32, 1)};
static const mav_field_t PARAM_REQUEST_READ[] = {F(param_index, I16, 1), F(target_system, U8, 1),
    F(target_component, U8, 1), F(param_id, CHAR, 16)};
static const mav_field_t PARAM_REQUEST_LIST[] = {F(target_system, U8, 1), F(target_component, U8, 1)};
static const mav_field_t PARAM_VALUE[] = {F(param_value, F32, 1), F(param_count, U16, 1),
    F(param_index, U16, 1), F(param_id, CHAR, 16), F(param_type, U8, 1)};
static const mav_field_t PARAM_SET[] = {F(param_value, F32, 1), F(target_system, U8, 1),
    F(target_component, U8, 1), F(param_id, CHAR, 16), F(param_type, U8, 1)};
static const mav_field_t ATTITUDE[] = {F(time_boot_ms, U32, 1), F(roll, F32, 1), F(pitch, F32, 1),
    F(yaw, F32, 1), F(rollspeed, F32, 1), F(pitchspeed, F32, 1), F(yawspeed, F32, 1)};
static const mav_field_t ATTITUDE_QUATERNION[] = {F(time_boot_ms, U32, 1), F(q1, F32, 1), F(q2, F32, 1),
    F(q3, F32, 1), F(q4, F32, 1), F(rollspeed, F32, 1), F(pitchspeed, F32, 1), F(yawspeed, F32, 1),
    E(repr_offset_q, F32, 4)};
static const mav_field_t LOCAL_POSITION_NED[] = {F(time_boot_ms, U32, 1), F(x, F32, 1), F(y, F32, 1),
    F(z, F32, 1), F(vx, F32, 1), F(vy, F32, 1), F(vz, F32, 1)};
static const mav_field_t GLOBAL_POSITION_INT[] = {F(time_boot_ms, U32, 1), F(lat, I32, 1), F(lon, I32, 1),
    F(alt, I32, 1), F(relative_alt, I32, 1), F(vx, I16, 1), F(vy, I16, 1), F(vz, I16, 1), F(hdg, U16, 1)};
static const mav_field_t SERVO_OUTPUT_RAW[] = {F(time_usec, U32, 1), F(servo1_raw, U16, 1),
    F(servo2_raw, U16, 1), F(servo3_raw, U16, 1), F(servo4_raw, U16, 1), F(servo5_raw, U16, 1),
    F(servo6_raw, U16, 1), F(servo7_raw, U16, 1), F(servo8_raw, U16, 1), F(port, U8, 1),
    E(servo9_raw, U16, 1), E(servo10_raw, U16, 1), E(servo11_raw, U16, 1), E(servo12_raw, U16, 1),
    E(servo13_raw, U16, 1), E(servo14_raw, U16, 1), E(servo15_raw, U16, 1), E(servo16_raw, U16, 1)};
static const mav_field_t MISSION_REQUEST[] = {F(seq, U16, 1), F(target_system, U8, 1),
    F(target_component, U8, 1), E(mission_type, U8, 1)};
static const mav_field_t MISSION_SET_CURRENT[] = {F(seq, U16, 1), F(target_system, U8, 1),
    F(target_component, U8, 1)};
static const mav_field_t MISSION_CURRENT[] = {F(seq, U16, 1), E(total, U16, 1), E(mission_state, U8, 1),
    E(mission_mode, U8, 1), E(mission_id, U32, 1), E(fence_id, U32, 1), E(rally_points_id, U32, 1)};
static const mav_field_t MISSION_REQUEST_LIST[] = {F(target_system, U8, 1), F(target_component, U8, 1),
    E(mission_type, U8, 1)};
static const mav_field_t MISSION_COUNT[] = {F(count, U16, 1), F(target_system, U8, 1),
    F(target_component, U8, 1), E(mission_type, U8, 1), E(opaque_id, U32, 1)};
static const mav_field_t MISSION_CLEAR_ALL[] = {F(target_system, U8, 1), F(target_component, U8, 1),
    E(mission_type, U8, 1)};
static const mav_field_t MISSION_ITEM_REACHED[] = {F(seq, U16, 1)};
static const mav_field_t MISSION_ACK[] = {F(target_system, U8, 1), F(target_component, U8, 1),
    F(type, U8, 1), E(mission_type, U8, 1), E(opaque_id, U32, 1)};
static const mav_field_t MISSION_REQUEST_INT[] = {F(seq, U16, 1), F(target_system, U8, 1),
    F(target_component, U8, 1), E(mission_type, U8, 1)};
static const mav_field_t RC_CHANNELS[] = {F(time_boot_ms, U32, 1), F(chan1_raw, U16, 1),
    F(chan2_raw, U16, 1), F(chan3_raw, U16, 1), F(chan4_raw, U16, 1), F(chan5_raw, U16, 1),
    F(chan6_raw, U16, 1), F(chan7_raw, U16, 1), F(chan8_raw, U16, 1), F(chan9_raw, U16, 1),
    F(chan10_raw, U16, 1), F(chan11_raw, U16, 1), F(chan12_raw, U16, 1), F(chan13_raw, U16, 1),
    F(chan14_raw, U16, 1), F(chan15_raw, U16, 1), F(chan16_raw, U16, 1), F(chan17_raw, U16, 1),
    F(chan18_raw, U16, 1), F(chancount, U8, 1), F(rssi, U8, 1)};
static const mav_field_t REQUEST_DATA_STREAM[] = {F(req_message_rate, U16, 1), F(target_system, U8, 1),
    F(target_component, U8, 1), F(req_stream_id, U8, 1), F(start_stop, U8, 1)};
static const mav_field_t MANUAL_CONTROL[] = {F(x, I16, 1), F(y, I16, 1), F(z, I16, 1), F(r, I16, 1),
    F(buttons, U16, 1), F(target, U8, 1), E(buttons2, U16, 1), E(enabled_extensions, U8, 1),
    E(s, I16, 1), E(t, I16, 1), E(aux1, I16, 1), E(aux2, I16, 1), E(aux3, I16, 1), E(aux4, I16, 1),
    E(aux5, I16, 1), E(aux6, I16, 1)};
static const mav_field_t MISSION_ITEM_INT[] = {F(param1, F32, 1), F(param2, F32, 1), F(param3, F32, 1),
    F(param4, F32, 1), F(x, I32, 1), F(y, I32, 1), F(z, F32, 1), F(seq, U16, 1), F(command, U16, 1),
    F(target_system, U8, 1), F(target_component, U8, 1), F(frame, U8, 1), F(current, U8, 1),
    F(autocontinue, U8, 1), E(mission_type, U8, 1)};
static const mav_field_t COMMAND_INT[] = {F(param1, F32, 1), F(param2, F32, 1), F(param3, F32, 1),
    F(param4, F32, 1), F(x, I32, 1), F(y, I32, 1), F(z, F32, 1), F(command, U16, 1),
    F(target_system, U8, 1), F(target_component, U8, 1), F(frame, U8, 1), F(current, U8, 1),
    F(autocontinue, U8, 1)};
static const mav_field_t COMMAND_LONG[] = {F(param1, F32, 1), F(param2, F32, 1), F(param3, F32, 1),
    F(param4, F32, 1), F(param5, F32, 1), F(param6, F32, 1), F(param7, F32, 1), F(command, U16, 1),
    F(target_system, U8, 1), F(target_component, U8, 1), F(confirmation, U8, 1)};
static const mav_field_t COMMAND_ACK[] = {F(command, U16, 1), F(result, U8, 1), E(progress, U8, 1),
    E(result_param2, I32, 1), E(target_system, U8, 1), E(target_component, U8, 1)};
static const mav_field_t SET_ATTITUDE_TARGET[] = {F(time_boot_ms, U32, 1), F(q, F32, 4),
    F(body_roll_rate, F32, 1), F(body_pitch_rate, F32, 1), F(body_yaw_rate, F32, 1), F(thrust, F32, 1),
    F(target_system, U8, 1), F(target_component, U8, 1), F(type_mask, U8, 1), E(thrust_body, F32, 3)};
static const mav_field_t SET_POSITION_TARGET_LOCAL_NED[] = {F(time_boot_ms, U32, 1), F(x, F32, 1),
    F(y, F32, 1), F(z, F32, 1), F(vx, F32, 1), F(vy, F32, 1), F(vz, F32, 1), F(afx, F32, 1),
    F(afy, F32, 1), F(afz, F32, 1), F(yaw, F32, 1), F(yaw_rate, F32, 1), F(type_mask, U16, 1),
    F(target_system, U8, 1), F(target_component, U8, 1), F(coordinate_frame, U8, 1)};
static const mav_field_t TIMESYNC[] = {F(tc1, I64, 1), F(ts1, I64, 1), E(target_system, U8, 1),
    E(target_component, U8, 1)};
static const mav_field_t BATTERY_STATUS[] = {F(current_consumed, I32, 1), F(energy_consumed, I32, 1),
    F(temperature, I16, 1), F(voltages, U16, 10), F(current_battery, I16, 1), F(id, U8, 1),
    F(battery_function, U8, 1), F(type, U8, 1), F(battery_remaining, I8, 1), E(time_remaining, I32, 1),
    E(charge_state, U8, 1), E(voltages_ext, U16, 4), E(mode, U8, 1), E(fault_bitmask, U32, 1)};
static const mav_field_t AUTOPILOT_VERSION[] = {F(capabilities, U64, 1), F(uid, U64, 1),
    F(flight_sw_version, U32, 1), F(middleware_sw_version, U32, 1), F(os_sw_version, U32, 1),
    F(board_version, U32, 1), F(vendor_id, U16, 1), F(product_id, U16, 1),
    F(flight_custom_version, U8, 8), F(middleware_custom_version, U8, 8), F(os_custom_version, U8, 8),
    E(uid2, U8, 18)};
static const mav_field_t HOME_POSITION[] = {F(latitude, I32, 1), F(longitude, I32, 1), F(altitude, I32, 1),
    F(x, F32, 1), F(y, F32, 1), F(z, F32, 1), F(q, F32, 4), F(approach_x, F32, 1), F(approach_y, F32, 1),
    F(approach_z, F32, 1), E(time_usec, U64, 1)};
static const mav_field_t MESSAGE_INTERVAL[] = {F(interval_us, I32, 1), F(message_id, U16, 1)};
static const mav_field_t EXTENDED_SYS_STATE[] = {F(vtol_state, U8, 1), F(landed_state, U8, 1)};
static const mav_field_t STATUSTEXT[] = {F(severity, U8, 1), F(text, CHAR, 50), E(id, U16, 1),
    E(chunk_seq, U8, 1)};
static const mav_field_t ESC_INFO[] = {F(time_usec, U64, 1), F(error_count, U32, 4), F(counter, U16, 1),
    F(failure_flags, U16, 4), F(temperature, I16, 4), F(index, U8, 1), F(count, U8, 1),
    F(connection_type, U8, 1), F(info, U8, 1)};
static const mav_field_t ESC_STATUS[] = {F(time_usec, U64, 1), F(rpm, I32, 4), F(voltage, F32, 4),
    F(current, F32, 4), F(index, U8, 1)};
static const mav_field_t PROTOCOL_VERSION[] = {F(version, U16, 1), F(min_version, U16, 1),
    F(max_version, U16, 1), F(spec_version_hash, U8, 8), F(library_version_hash, U8, 8)};

#define M(id, name, crc, len) {id, #name, crc, len, (uint8_t)(sizeof name / sizeof name[0]), name}
/* sorted by id (mav_msg_find bisects) */
static const mav_msg_info_t MSGS[] = {
    M(0, HEARTBEAT, 50, 9),
    M(1, SYS_STATUS, 124, 43),
    M(2, SYSTEM_TIME, 137, 12),
    M(20, PARAM_REQUEST_READ, 214, 20),
    M(21, PARAM_REQUEST_LIST, 159, 2),
    M(22, PARAM_VALUE, 220, 25),
    M(23, PARAM_SET, 168, 23),
    M(30, ATTITUDE, 39, 28),
    M(31, ATTITUDE_QUATERNION, 246, 48),
    M(32, LOCAL_POSITION_NED, 185, 28),
    M(33, GLOBAL_POSITION_INT, 104, 28),
    M(36, SERVO_OUTPUT_RAW, 222, 37),
    M(40, MISSION_REQUEST, 230, 5),
    M(41, MISSION_SET_CURRENT, 28, 4),
    M(42, MISSION_CURRENT, 28, 18),
    M(43, MISSION_REQUEST_LIST, 132, 3),
    M(44, MISSION_COUNT, 221, 9),
    M(45, MISSION_CLEAR_ALL, 232, 3),
    M(46, MISSION_ITEM_REACHED, 11, 2),
    M(47, MISSION_ACK, 153, 8),
    M(51, MISSION_REQUEST_INT, 196, 5),
    M(65, RC_CHANNELS, 118, 42),
    M(66, REQUEST_DATA_STREAM, 148, 6),
    M(69, MANUAL_CONTROL, 243, 30),
    M(73, MISSION_ITEM_INT, 38, 38),
    M(75, COMMAND_INT, 158, 35),
    M(76, COMMAND_LONG, 152, 33),
    M(77, COMMAND_ACK, 143, 10),
    M(82, SET_ATTITUDE_TARGET, 49, 51),
    M(84, SET_POSITION_TARGET_LOCAL_NED, 143, 53),
    M(111, TIMESYNC, 34, 18),
    M(147, BATTERY_STATUS, 154, 54),
    M(148, AUTOPILOT_VERSION, 178, 78),
    M(242, HOME_POSITION, 104, 60),
    M(244, MESSAGE_INTERVAL, 95, 6),
    M(245, EXTENDED_SYS_STATE, 130, 2),
    M(253, STATUSTEXT, 83, 54),
    M(290, ESC_INFO, 251, 46),
    M(291, ESC_STATUS, 10, 57),
    M(300, PROTOCOL_VERSION, 217, 22),
};

int mav_msg_count(void) { return (int)(sizeof MSGS / sizeof MSGS[0]); }

const mav_msg_info_t *mav_msg_at(int i)
{
    return i >= 0 && i < mav_msg_count() ? &MSGS[i] : NULL;
}

const mav_msg_info_t *mav_msg_find(uint32_t id)
{
    int lo = 0, hi = mav_msg_count() - 1;
    while (lo <= hi) {
        int mid = (lo + hi) / 2;
        if (MSGS[mid].id == id) return &MSGS[mid];
        if (MSGS[mid].id < id) lo = mid + 1;
        else hi = mid - 1;
    }
    return NULL;
}

static const uint8_t SIZES[MT_COUNT] = {1, 1, 2, 2, 4, 4, 8, 8, 4, 8, 1, 1};
static const char *const NAMES[MT_COUNT] = {"uint8_t", "int8_t", "uint16_t", "int16_t", "uint32_t",
    "int32_t", "uint64_t", "int64_t", "float", "double", "char", "uint8_t"};

unsigned mav_type_size(mav_type_t t) { return (unsigned)t < MT_COUNT ? SIZES[t] : 0u; }
const char *mav_type_name(mav_type_t t) { return (unsigned)t < MT_COUNT ? NAMES[t] : ""; }

unsigned mav_msg_nvals(const mav_msg_info_t *mi)
{
    unsigned n = 0;
    for (unsigned k = 0; k < mi->n_fields; k++) n += mi->fields[k].type == MT_CHAR ? 1u : mi->fields[k].count;
    return n;
}

static void put_le(uint8_t *p, uint64_t v, unsigned n)
{
    for (unsigned i = 0; i < n; i++) p[i] = (uint8_t)(v >> (8 * i));
}

static uint64_t get_le(const uint8_t *p, unsigned n)
{
    uint64_t v = 0;
    for (unsigned i = 0; i < n; i++) v |= (uint64_t)p[i] << (8 * i);
    return v;
}

size_t mav_pack(const mav_msg_info_t *mi, const mav_val_t *v, size_t nv, uint8_t *payload)
{
    memset(payload, 0, mi->len);
    size_t off = 0, iv = 0;
    for (unsigned k = 0; k < mi->n_fields; k++) {
        const mav_field_t *f = &mi->fields[k];
        unsigned sz = SIZES[f->type];
        if (f->type == MT_CHAR) {
            const char *s = iv < nv ? v[iv].s : NULL;
            for (unsigned c = 0; s && c < f->count && s[c]; c++) payload[off + c] = (uint8_t)s[c];
            iv++;
            off += f->count;
            continue;
        }
        for (unsigned e = 0; e < f->count; e++, iv++, off += sz) {
            if (iv >= nv) continue;
            uint64_t bits;
            if (f->type == MT_F32) {
                uint32_t b32;
                memcpy(&b32, &v[iv].f, 4);
                bits = b32;
            } else if (f->type == MT_F64) {
                memcpy(&bits, &v[iv].d, 8);
            } else {
                bits = v[iv].u;
            }
            put_le(payload + off, bits, sz);
        }
    }
    return mi->len;
}

size_t mav_unpack(const mav_msg_info_t *mi, const uint8_t *payload, mav_val_t *v, size_t nv)
{
    size_t off = 0, iv = 0;
    for (unsigned k = 0; k < mi->n_fields; k++) {
        const mav_field_t *f = &mi->fields[k];
        unsigned sz = SIZES[f->type];
        if (f->type == MT_CHAR) {
            if (iv < nv) v[iv++].s = (const char *)payload + off;
            off += f->count;
            continue;
        }
        for (unsigned e = 0; e < f->count; e++, off += sz) {
            if (iv >= nv) continue;
            uint64_t bits = get_le(payload + off, sz);
            mav_val_t *o = &v[iv++];
            switch (f->type) {
            case MT_I8: o->i = (int8_t)(uint8_t)bits; break;
            case MT_I16: o->i = (int16_t)(uint16_t)bits; break;
            case MT_I32: o->i = (int32_t)(uint32_t)bits; break;
            case MT_I64: o->i = (int64_t)bits; break;
            case MT_F32: { uint32_t b32 = (uint32_t)bits; o->u = 0; memcpy(&o->f, &b32, 4); } break;
            case MT_F64: memcpy(&o->d, &bits, 8); break;
            default: o->u = bits; break;
            }
        }
    }
    return iv;
}
