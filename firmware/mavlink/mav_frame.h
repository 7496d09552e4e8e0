/* firmware/mavlink/mav_frame.h - MAVLink framing: a byte-at-a-time parser
 * (v2 and v1), the X.25 CRC with each message's CRC_EXTRA, and an encoder
 * with v2 payload truncation and sequence numbers.
 *
 * v2 frame: 0xFD len incompat compat seq sysid compid msgid(3 LE) payload
 * crc(2 LE) [signature 13]; v1: 0xFE len seq sysid compid msgid payload crc.
 * The CRC (X.25, init 0xFFFF) runs over len..payload, then CRC_EXTRA of the
 * message id (firmware/mavlink/mav_msgs.h). A frame is accepted only for a
 * message id the table knows (else its CRC cannot be checked) and with a valid
 * CRC. Received payloads are zero-filled to MAV_MAX_PAYLOAD, so a truncated
 * payload (length 0 included) reads its missing trailing fields as zero.
 * Signing (incompat bit 0): this node keeps no key, so, as the signing spec
 * asks of a system that does not sign, a signed frame is accepted like an
 * unsigned one; its 13 signature bytes are read and kept in the message. A
 * frame with any other incompat bit is dropped (the spec: unknown
 * incompatibility flags must not be parsed). Portable, no heap. */
#ifndef FIRMWARE_MAVLINK_MAV_FRAME_H
#define FIRMWARE_MAVLINK_MAV_FRAME_H

#include <stddef.h>
#include <stdint.h>

#define MAV_STX_V2 0xFDu
#define MAV_STX_V1 0xFEu
#define MAV_MAX_PAYLOAD 255
#define MAV_SIGNATURE_LEN 13
#define MAV_INCOMPAT_SIGNED 0x01u
#define MAV_FRAME_MAX (10 + MAV_MAX_PAYLOAD + 2 + MAV_SIGNATURE_LEN)

typedef struct {
    uint32_t msgid;
    uint8_t sysid, compid, seq;
    uint8_t len;                    /* payload length on the wire (before zero-fill) */
    uint8_t version;                /* 1 or 2 */
    uint8_t incompat, compat;
    uint8_t payload[MAV_MAX_PAYLOAD];
    uint8_t signature[MAV_SIGNATURE_LEN]; /* valid when incompat & MAV_INCOMPAT_SIGNED */
} mav_msg_t;

typedef struct {
    uint8_t state;                  /* where in the frame the next byte goes */
    uint8_t hdr_n, hdr_len;         /* header bytes read / to read after STX */
    uint16_t pay_n, sig_n;
    uint16_t crc;                   /* running CRC */
    uint8_t crc_lo;
    mav_msg_t m;                    /* the frame being read */
    /* counters */
    uint32_t n_ok, n_crc_bad, n_unknown_id, n_incompat, n_len_bad, n_signed;
} mav_parser_t;

void mav_crc_init(uint16_t *crc);
void mav_crc_byte(uint16_t *crc, uint8_t b);
uint16_t mav_crc_buf(const uint8_t *b, size_t n);

void mav_parser_init(mav_parser_t *p);
/* Feed one byte. Returns 1 and copies the frame to *out when it completes a
 * valid frame; else 0. Resynchronises on the next STX after any fault. */
int mav_parse_byte(mav_parser_t *p, uint8_t b, mav_msg_t *out);

typedef struct {
    uint8_t sysid, compid;
    uint8_t seq;                    /* next sequence number */
} mav_tx_t;

/* Encode a v2 frame of message msgid with payload (its full length is the
 * table's, shorter input is zero-padded; trailing zero bytes are cut, the
 * first byte is always sent). Returns the frame length, or 0 when the id is
 * not in the table or cap is too small (seq then unchanged). */
size_t mav_encode(mav_tx_t *tx, uint32_t msgid, const uint8_t *payload, size_t len, uint8_t *buf,
                  size_t cap);

#endif
