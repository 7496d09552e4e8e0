/* firmware/mavlink/mav_frame.c - MAVLink framing (mav_frame.h). */
#include <string.h>
#include "firmware/mavlink/mav_frame.h"
#include "firmware/mavlink/mav_msgs.h"

enum { S_IDLE = 0, S_HDR, S_PAYLOAD, S_CRC1, S_CRC2, S_SIG };

void mav_crc_init(uint16_t *crc) { *crc = 0xFFFFu; }

/* CRC-16/MCRF4XX (X.25 as MAVLink computes it) */
void mav_crc_byte(uint16_t *crc, uint8_t b)
{
    uint8_t t = (uint8_t)(b ^ (uint8_t)(*crc & 0xFFu));
    t = (uint8_t)(t ^ (uint8_t)(t << 4));
    *crc = (uint16_t)((*crc >> 8) ^ ((uint16_t)t << 8) ^ ((uint16_t)t << 3) ^ ((uint16_t)t >> 4));
}

uint16_t mav_crc_buf(const uint8_t *b, size_t n)
{
    uint16_t c;
    mav_crc_init(&c);
    for (size_t i = 0; i < n; i++) mav_crc_byte(&c, b[i]);
    return c;
}

void mav_parser_init(mav_parser_t *p)
{
    memset(p, 0, sizeof *p);
}

/* header bytes after STX: v2 len incompat compat seq sysid compid id0 id1 id2;
 * v1 len seq sysid compid id */
static void hdr_byte(mav_parser_t *p, uint8_t b)
{
    mav_msg_t *m = &p->m;
    uint8_t i = p->hdr_n++;
    mav_crc_byte(&p->crc, b);
    if (m->version == 2) {
        switch (i) {
        case 0: m->len = b; break;
        case 1: m->incompat = b; break;
        case 2: m->compat = b; break;
        case 3: m->seq = b; break;
        case 4: m->sysid = b; break;
        case 5: m->compid = b; break;
        default: m->msgid |= (uint32_t)b << (8 * (i - 6)); break;
        }
    } else {
        switch (i) {
        case 0: m->len = b; break;
        case 1: m->seq = b; break;
        case 2: m->sysid = b; break;
        case 3: m->compid = b; break;
        default: m->msgid = b; break;
        }
    }
}

static int finish(mav_parser_t *p, mav_msg_t *out)
{
    p->state = S_IDLE;
    p->n_ok++;
    if (p->m.incompat & MAV_INCOMPAT_SIGNED) p->n_signed++;
    memset(p->m.payload + p->m.len, 0, (size_t)(MAV_MAX_PAYLOAD - p->m.len));
    *out = p->m;
    return 1;
}

int mav_parse_byte(mav_parser_t *p, uint8_t b, mav_msg_t *out)
{
    mav_msg_t *m = &p->m;
    switch (p->state) {
    case S_IDLE:
        if (b != MAV_STX_V2 && b != MAV_STX_V1) return 0;
        m->version = b == MAV_STX_V2 ? 2 : 1;
        m->msgid = 0;
        m->incompat = m->compat = 0;
        p->hdr_n = 0;
        p->hdr_len = m->version == 2 ? 9 : 5;
        p->pay_n = p->sig_n = 0;
        mav_crc_init(&p->crc);
        p->state = S_HDR;
        return 0;
    case S_HDR:
        hdr_byte(p, b);
        if (p->hdr_n < p->hdr_len) return 0;
        if (m->incompat & (uint8_t)~MAV_INCOMPAT_SIGNED) {
            p->n_incompat++;
            p->state = S_IDLE;
            return 0;
        }
        p->state = m->len ? S_PAYLOAD : S_CRC1;
        return 0;
    case S_PAYLOAD:
        m->payload[p->pay_n++] = b;
        mav_crc_byte(&p->crc, b);
        if (p->pay_n == m->len) p->state = S_CRC1;
        return 0;
    case S_CRC1:
        p->crc_lo = b;
        p->state = S_CRC2;
        return 0;
    case S_CRC2: {
        const mav_msg_info_t *mi = mav_msg_find(m->msgid);
        if (!mi) {
            p->n_unknown_id++;
            p->state = S_IDLE;
            return 0;
        }
        uint16_t c = p->crc;
        mav_crc_byte(&c, mi->crc_extra);
        if ((uint16_t)(p->crc_lo | ((uint16_t)b << 8)) != c) {
            p->n_crc_bad++;
            p->state = S_IDLE;
            return 0;
        }
        if (m->len > mi->len) { /* longer than the message: not this message */
            p->n_len_bad++;
            p->state = S_IDLE;
            return 0;
        }
        if (m->version == 2 && (m->incompat & MAV_INCOMPAT_SIGNED)) {
            p->state = S_SIG;
            return 0;
        }
        return finish(p, out);
    }
    case S_SIG:
        m->signature[p->sig_n++] = b;
        if (p->sig_n == MAV_SIGNATURE_LEN) return finish(p, out);
        return 0;
    default:
        p->state = S_IDLE;
        return 0;
    }
}

size_t mav_encode(mav_tx_t *tx, uint32_t msgid, const uint8_t *payload, size_t len, uint8_t *buf,
                  size_t cap)
{
    const mav_msg_info_t *mi = mav_msg_find(msgid);
    if (!mi) return 0;
    if (len > mi->len) len = mi->len;
    if (!payload) len = 0;
    while (len > 1 && payload[len - 1] == 0) len--; /* v2 truncation, first byte kept */
    if (len == 0) len = 1;                          /* an empty input: one zero byte */
    size_t n = 10 + len + 2;
    if (cap < n) return 0;
    buf[0] = MAV_STX_V2;
    buf[1] = (uint8_t)len;
    buf[2] = 0;
    buf[3] = 0;
    buf[4] = tx->seq;
    buf[5] = tx->sysid;
    buf[6] = tx->compid;
    buf[7] = (uint8_t)(msgid & 0xFFu);
    buf[8] = (uint8_t)((msgid >> 8) & 0xFFu);
    buf[9] = (uint8_t)((msgid >> 16) & 0xFFu);
    for (size_t i = 0; i < len; i++) buf[10 + i] = payload ? payload[i] : 0;
    uint16_t c = mav_crc_buf(buf + 1, 9 + len);
    mav_crc_byte(&c, mi->crc_extra);
    buf[10 + len] = (uint8_t)(c & 0xFFu);
    buf[11 + len] = (uint8_t)(c >> 8);
    tx->seq++;
    return n;
}
