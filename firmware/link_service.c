/* firmware/link_service.c - the airframe store and status over the link (see link_service.h). */
#include "firmware/link_service.h"

#include <string.h>

#include "hal/include/hal.h"

_Static_assert(LINK_STORE_BLOB_MAX <= HAL_PARAM_MAX_BYTES, "the store holds the largest airframe the link takes");
_Static_assert(LINK_AF_NAME == AF_NAME_LEN, "the airframe's name travels whole");
_Static_assert(LINK_STORE_TEXT_MAX <= 0xFFFFu, "STORE_CHUNK offsets are u16");

static uint32_t rd32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static void wr32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

static void copy_str(char *dst, size_t cap, const char *src)
{
    memset(dst, 0, cap);
    for (size_t i = 0; i + 1 < cap && src[i]; i++) dst[i] = src[i];
}

/* Load the stored blob into s->blob and check it: 0 or a hal_err_t. */
static int load_stored(link_service_t *s)
{
    size_t len = 0;
    s->blob_is_stored = false;
    int rc = hal_param_load(s->blob, sizeof s->blob, &len);
    if (rc != HAL_OK) return rc;
    uint32_t text_len = len >= LINK_STORE_HEADER_BYTES ? rd32(s->blob + 4) : 0;
    if (len < LINK_STORE_HEADER_BYTES || rd32(s->blob) != LINK_STORE_MAGIC || text_len > LINK_STORE_TEXT_MAX ||
        LINK_STORE_HEADER_BYTES + text_len > len ||
        link_crc16(0xFFFF, s->blob + LINK_STORE_HEADER_BYTES, text_len) !=
            (uint16_t)(s->blob[8] | s->blob[9] << 8))
        return HAL_ERR_NODATA;  /* not ours (e.g. an older parameter blob): as if empty */
    s->blob_is_stored = true;
    s->stored = true;
    s->stored_bytes = text_len;
    memcpy(s->stored_name, s->blob + 12, LINK_AF_NAME);
    s->stored_name[LINK_AF_NAME - 1] = 0;
    return HAL_OK;
}

void link_service_init(link_service_t *s)
{
    memset(s, 0, sizeof *s);
    s->inited = true;
    (void)load_stored(s);
}

int link_service_stored_text(link_service_t *s, const char **text, size_t *len)
{
    if (!s->blob_is_stored && load_stored(s) != HAL_OK) return HAL_ERR_NODATA;
    *text = (const char *)s->blob + LINK_STORE_HEADER_BYTES;
    *len = s->stored_bytes;
    return HAL_OK;
}

static int reply(uint8_t *type_out, uint8_t *payload, size_t cap, const link_store_reply_t *r)
{
    *type_out = LINK_MSG_STORE_REPLY;
    return link_pack_store_reply(r, payload, cap);
}

/* An upload starts: the stored blob's settings area aside (the chunks overwrite the buffer). */
static void keep_settings(link_service_t *s)
{
    s->keep_len = 0;
    if (!s->blob_is_stored && load_stored(s) != HAL_OK) return;
    size_t off = LINK_STORE_HEADER_BYTES + rd32(s->blob + 4), n = (size_t)(s->blob[10] | s->blob[11] << 8);
    if (n > LINK_STORE_SETTINGS_MAX || off + n > sizeof s->blob) return;
    memcpy(s->keep, s->blob + off, n);
    s->keep_len = (uint8_t)n;
}

static int on_chunk(link_service_t *s, const link_frame_t *f, uint8_t *type_out, uint8_t *payload, size_t cap)
{
    link_af_chunk_t c;
    int rc = link_unpack_af_chunk(&c, f->payload, f->len);
    if (rc != LINK_OK) return rc;
    link_store_reply_t r;
    memset(&r, 0, sizeof r);
    r.what = LINK_STORE_CHUNK_ACK;
    if (c.offset == 0) {  /* a new upload starts over */
        keep_settings(s);
        s->text_len = 0;
    }
    if (c.offset != s->text_len || s->text_len + c.n > LINK_STORE_TEXT_MAX) {
        s->text_len = LINK_STORE_TEXT_MAX + 1u;  /* out of order or too long: the commit is refused */
        r.rc = LINK_STORE_ERR_TEXT;
        copy_str(r.msg, sizeof r.msg, c.offset != 0 && c.offset + c.n <= LINK_STORE_TEXT_MAX ?
                 "chunk out of order" : "airframe text longer than 4096 bytes");
    } else {
        s->blob_is_stored = false;  /* the staging buffer now holds the upload */
        memcpy(s->blob + LINK_STORE_HEADER_BYTES + s->text_len, c.bytes, c.n);
        s->text_len += c.n;
    }
    r.size = s->text_len > LINK_STORE_TEXT_MAX ? 0u : s->text_len;
    return reply(type_out, payload, cap, &r);
}

static const char *hal_err_text(int rc)
{
    switch (rc) {
    case HAL_ERR_ARG: return "parameter store: blob too large";
    case HAL_ERR_TIMEOUT: return "parameter store: flash timed out";
    case HAL_ERR_IO: return "parameter store: write or verify failed";
    default: return "parameter store: failed";
    }
}

static int on_commit(link_service_t *s, const link_frame_t *f, const link_service_state_t *st, uint8_t *type_out,
                     uint8_t *payload, size_t cap)
{
    link_store_commit_t c;
    int rc = link_unpack_store_commit(&c, f->payload, f->len);
    if (rc != LINK_OK) return rc;
    link_store_reply_t r;
    memset(&r, 0, sizeof r);
    r.what = LINK_STORE_COMMIT_DONE;
    uint8_t *text = s->blob + LINK_STORE_HEADER_BYTES;
    af_error_t err;
    memset(&err, 0, sizeof err);
    if (st && st->busy) {
        r.rc = LINK_STORE_ERR_ARMED;
        copy_str(r.msg, sizeof r.msg, "armed or a bench run on: disarm first");
    } else if (s->blob_is_stored || c.text_len != s->text_len || c.text_len > LINK_STORE_TEXT_MAX ||
               link_crc16(0xFFFF, text, c.text_len) != c.text_crc) {
        r.rc = LINK_STORE_ERR_TEXT;
        copy_str(r.msg, sizeof r.msg, "text incomplete or corrupted on the way (length/CRC)");
    } else if (airframe_parse_work((const char *)text, c.text_len, &s->af, &s->work, &err) != 0) {
        r.rc = LINK_STORE_ERR_PARSE;
        r.line = (uint32_t)(err.line > 0 ? err.line : 0);
        copy_str(r.msg, sizeof r.msg, err.msg);  /* cut to fit */
    } else {
        wr32(s->blob, LINK_STORE_MAGIC);
        wr32(s->blob + 4, c.text_len);
        s->blob[8] = (uint8_t)c.text_crc;
        s->blob[9] = (uint8_t)(c.text_crc >> 8);
        size_t n_set = LINK_STORE_HEADER_BYTES + c.text_len + s->keep_len <= sizeof s->blob ? s->keep_len : 0u;
        memcpy(s->blob + LINK_STORE_HEADER_BYTES + c.text_len, s->keep, n_set);  /* the settings stay */
        s->blob[10] = (uint8_t)n_set;  /* settings_len */
        s->blob[11] = 0;
        copy_str((char *)s->blob + 12, LINK_AF_NAME, s->af.name);
        int hrc = hal_param_save(s->blob, LINK_STORE_HEADER_BYTES + c.text_len + n_set);
        if (hrc != HAL_OK) {
            r.rc = LINK_STORE_ERR_SAVE;
            copy_str(r.msg, sizeof r.msg, hal_err_text(hrc));
        } else {
            s->stored = true;
            s->blob_is_stored = true;
            s->stored_bytes = c.text_len;
            copy_str(s->stored_name, sizeof s->stored_name, s->af.name);
            copy_str(r.name, sizeof r.name, s->af.name);
            r.size = c.text_len;
        }
    }
    s->text_len = 0;
    if (r.rc != LINK_STORE_OK) {  /* what the store holds is still what it held */
        copy_str(r.name, sizeof r.name, s->stored ? s->stored_name : "");
        r.size = s->stored ? s->stored_bytes : 0u;
    }
    return reply(type_out, payload, cap, &r);
}

static int on_status(link_service_t *s, const link_frame_t *f, const link_service_state_t *st, uint8_t *type_out,
                     uint8_t *payload, size_t cap)
{
    int rc = link_unpack_status_req(f->payload, f->len);
    if (rc != LINK_OK) return rc;
    const hal_board_t *b = hal_board();
    link_status_t m;
    memset(&m, 0, sizeof m);
    m.protocol_version = LINK_PROTOCOL_VERSION;
    copy_str(m.board, sizeof m.board, b->name);
    copy_str(m.mcu, sizeof m.mcu, b->mcu);
    copy_str(m.fw_version, sizeof m.fw_version, ANYROTOR_FW_VERSION);
    m.cpu_hz = b->cpu_hz;
    m.uptime_ms = hal_time_us() / 1000u;
    if (s->stored) {
        copy_str(m.af_name, sizeof m.af_name, s->stored_name);
        m.af_bytes = s->stored_bytes;
        m.health |= LINK_HEALTH_STORE;
    }
    m.battery_v = m.current_a = __builtin_nanf("");
    if (st) {
        m.loop_hz = st->loop_hz == st->loop_hz ? st->loop_hz : 0.0f;
        m.period_cycles = st->period_cycles;
        m.period_cycles_max = st->period_cycles_max;
        m.overruns = st->overruns;
        m.battery_v = st->battery_v;
        m.current_a = st->current_a;
        m.fs_state = st->fs_state;
        m.last_reason = st->last_reason;
        if (st->imu_ok) m.health |= LINK_HEALTH_IMU;
        if (st->esc_ok) m.health |= LINK_HEALTH_ESC;
        if (st->battery_v == st->battery_v) m.health |= LINK_HEALTH_BATTERY;
    }
    m.last_fault_pc = hal_last_fault_pc();
    *type_out = LINK_MSG_STATUS;
    return link_pack_status(&m, payload, cap);
}

int link_service_handle(link_service_t *s, const link_frame_t *f, const link_service_state_t *st,
                        uint8_t *type_out, uint8_t *payload, size_t cap)
{
    switch (f->type) {
    case LINK_MSG_STORE_CHUNK: return on_chunk(s, f, type_out, payload, cap);
    case LINK_MSG_STORE_COMMIT: return on_commit(s, f, st, type_out, payload, cap);
    case LINK_MSG_STATUS_REQ: return on_status(s, f, st, type_out, payload, cap);
    default: return LINK_SERVICE_NOT_MINE;
    }
}
