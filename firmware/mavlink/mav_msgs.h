/* firmware/mavlink/mav_msgs.h - the MAVLink messages anyrotor uses, as one
 * table: id, name, CRC_EXTRA, payload length, and the fields in wire order
 * (type, array count, extension flag), from the protocol definition
 * (common.xml / minimal.xml / standard.xml; lengths and CRC_EXTRA are listed
 * in DESIGN's notes/protocols.md). Wire order is the XML's base fields sorted
 * by type size, largest first (stable), then the extensions in XML order; the
 * offsets follow from that order. Field names are kept because CRC_EXTRA is a
 * hash of them: the unit test recomputes every CRC_EXTRA and length from the
 * table, so a wrong field, type or order fails the build's tests.
 *
 * One generic pack/unpack moves a message's field values (mav_val_t, one per
 * scalar or array element; a char array is one value, a string) between the
 * table's layout and a little-endian payload. 64-bit integers are carried
 * whole; floats as float32. */
#ifndef FIRMWARE_MAVLINK_MAV_MSGS_H
#define FIRMWARE_MAVLINK_MAV_MSGS_H

#include <stddef.h>
#include <stdint.h>

typedef enum {
    MT_U8 = 0, MT_I8, MT_U16, MT_I16, MT_U32, MT_I32, MT_U64, MT_I64, MT_F32, MT_F64, MT_CHAR,
    MT_U8_VER, /* uint8_t_mavlink_version: a uint8_t, hashed as "uint8_t" */
    MT_COUNT
} mav_type_t;

typedef struct {
    const char *name;
    uint8_t type;       /* mav_type_t */
    uint8_t count;      /* array length, 1 for a scalar */
    uint8_t ext;        /* an extension field (not in CRC_EXTRA, may be cut) */
} mav_field_t;

typedef struct {
    uint32_t id;
    const char *name;
    uint8_t crc_extra;
    uint8_t len;        /* full payload length, extensions included */
    uint8_t n_fields;
    const mav_field_t *fields;
} mav_msg_info_t;

typedef union {
    uint64_t u;
    int64_t i;
    float f;
    double d;
    const char *s;      /* MT_CHAR arrays: pack reads up to count chars (stops at NUL);
                         * unpack points into the payload (not NUL-terminated) */
} mav_val_t;

#define MAV_U(x) {.u = (uint64_t)(x)}
#define MAV_I(x) {.i = (int64_t)(x)}
#define MAV_F(x) {.f = (float)(x)}
#define MAV_S(x) {.s = (x)}

enum {
    MAV_ID_HEARTBEAT = 0, MAV_ID_SYS_STATUS = 1, MAV_ID_SYSTEM_TIME = 2,
    MAV_ID_PARAM_REQUEST_READ = 20, MAV_ID_PARAM_REQUEST_LIST = 21, MAV_ID_PARAM_VALUE = 22,
    MAV_ID_PARAM_SET = 23, MAV_ID_ATTITUDE = 30, MAV_ID_ATTITUDE_QUATERNION = 31,
    MAV_ID_LOCAL_POSITION_NED = 32, MAV_ID_GLOBAL_POSITION_INT = 33, MAV_ID_SERVO_OUTPUT_RAW = 36,
    MAV_ID_MISSION_REQUEST = 40, MAV_ID_MISSION_SET_CURRENT = 41, MAV_ID_MISSION_CURRENT = 42,
    MAV_ID_MISSION_REQUEST_LIST = 43, MAV_ID_MISSION_COUNT = 44, MAV_ID_MISSION_CLEAR_ALL = 45,
    MAV_ID_MISSION_ITEM_REACHED = 46, MAV_ID_MISSION_ACK = 47, MAV_ID_MISSION_REQUEST_INT = 51,
    MAV_ID_RC_CHANNELS = 65, MAV_ID_REQUEST_DATA_STREAM = 66, MAV_ID_MANUAL_CONTROL = 69,
    MAV_ID_MISSION_ITEM_INT = 73, MAV_ID_COMMAND_INT = 75, MAV_ID_COMMAND_LONG = 76,
    MAV_ID_COMMAND_ACK = 77, MAV_ID_SET_ATTITUDE_TARGET = 82, MAV_ID_SET_POSITION_TARGET_LOCAL_NED = 84,
    MAV_ID_TIMESYNC = 111, MAV_ID_BATTERY_STATUS = 147, MAV_ID_AUTOPILOT_VERSION = 148,
    MAV_ID_HOME_POSITION = 242, MAV_ID_MESSAGE_INTERVAL = 244, MAV_ID_EXTENDED_SYS_STATE = 245,
    MAV_ID_STATUSTEXT = 253, MAV_ID_ESC_INFO = 290, MAV_ID_ESC_STATUS = 291, MAV_ID_PROTOCOL_VERSION = 300
};

int mav_msg_count(void);
const mav_msg_info_t *mav_msg_at(int i);
const mav_msg_info_t *mav_msg_find(uint32_t id);

/* wire size of one element of a type */
unsigned mav_type_size(mav_type_t t);
/* C type name as CRC_EXTRA hashes it ("uint8_t", "float", "char", ...) */
const char *mav_type_name(mav_type_t t);
/* number of mav_val_t values of a message (arrays: one per element, char arrays: one) */
unsigned mav_msg_nvals(const mav_msg_info_t *mi);

/* Pack nv values (missing ones are zero) into payload[0 .. mi->len). Returns mi->len. */
size_t mav_pack(const mav_msg_info_t *mi, const mav_val_t *v, size_t nv, uint8_t *payload);
/* Unpack a (zero-filled, mi->len long) payload into up to nv values. Returns
 * the number of values written. */
size_t mav_unpack(const mav_msg_info_t *mi, const uint8_t *payload, mav_val_t *v, size_t nv);

#endif
