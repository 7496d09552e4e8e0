/* tests/test_mav_frame.c - MAVLink framing and the message table against the
 * protocol definition: every table entry's CRC_EXTRA recomputed from its
 * field names and types (the generator's rule), its length from the field
 * sizes, against the ids / CRC_EXTRA / lengths of the MAVLink definitions;
 * frames produced by node-mavlink 2.3.0 (an implementation that is not ours)
 * parsed, and ours compared with them byte for byte. */
#include <stdint.h>
#include <string.h>
#include "firmware/mavlink/mav_frame.h"
#include "firmware/mavlink/mav_msgs.h"
#include "tests/harness.h"

/* the definition's numbers (c_library_v2 / common.xml; notes/protocols.md) */
static const struct { uint32_t id; uint8_t crc; uint8_t min_len, max_len; } DEF[] = {
    {0, 50, 9, 9}, {1, 124, 31, 43}, {2, 137, 12, 12}, {20, 214, 20, 20}, {21, 159, 2, 2},
    {22, 220, 25, 25}, {23, 168, 23, 23}, {30, 39, 28, 28}, {31, 246, 32, 48}, {32, 185, 28, 28},
    {33, 104, 28, 28}, {36, 222, 21, 37}, {40, 230, 4, 5}, {41, 28, 4, 4}, {42, 28, 2, 18},
    {43, 132, 2, 3}, {44, 221, 4, 9}, {45, 232, 2, 3}, {46, 11, 2, 2}, {47, 153, 3, 8},
    {51, 196, 4, 5}, {65, 118, 42, 42}, {66, 148, 6, 6}, {69, 243, 11, 30}, {73, 38, 37, 38},
    {75, 158, 35, 35}, {76, 152, 33, 33}, {77, 143, 3, 10}, {82, 49, 39, 51}, {84, 143, 53, 53},
    {111, 34, 16, 18}, {147, 154, 36, 54}, {148, 178, 60, 78}, {242, 104, 52, 60}, {244, 95, 6, 6},
    {245, 130, 2, 2}, {253, 83, 51, 54}, {290, 251, 46, 46}, {291, 10, 57, 57}, {300, 217, 22, 22},
};

static void crc_str(uint16_t *c, const char *s)
{
    while (*s) mav_crc_byte(c, (uint8_t)*s++);
    mav_crc_byte(c, ' ');
}

TEST(crc_x25_check_value)
{
    /* CRC-16/MCRF4XX of "123456789" is 0x6F91 (the catalogue's check value) */
    CHECK(mav_crc_buf((const uint8_t *)"123456789", 9) == 0x6F91, "%04x",
          mav_crc_buf((const uint8_t *)"123456789", 9));
}

TEST(table_matches_definition)
{
    CHECK(mav_msg_count() == (int)(sizeof DEF / sizeof DEF[0]), "%d", mav_msg_count());
    for (size_t k = 0; k < sizeof DEF / sizeof DEF[0]; k++) {
        const mav_msg_info_t *mi = mav_msg_find(DEF[k].id);
        CHECK(mi != NULL, "id %u", (unsigned)DEF[k].id);
        if (!mi) continue;
        uint16_t c;
        mav_crc_init(&c);
        crc_str(&c, mi->name);
        unsigned base = 0, full = 0;
        for (unsigned f = 0; f < mi->n_fields; f++) {
            const mav_field_t *fd = &mi->fields[f];
            unsigned sz = mav_type_size((mav_type_t)fd->type) * fd->count;
            full += sz;
            if (fd->ext) continue;
            base += sz;
            crc_str(&c, mav_type_name((mav_type_t)fd->type));
            crc_str(&c, fd->name);
            if (fd->count > 1) mav_crc_byte(&c, fd->count);
        }
        uint8_t extra = (uint8_t)((c & 0xFF) ^ (c >> 8));
        CHECK(extra == DEF[k].crc, "%s: computed CRC_EXTRA %u, definition %u", mi->name, extra, DEF[k].crc);
        CHECK(mi->crc_extra == DEF[k].crc, "%s: table %u", mi->name, mi->crc_extra);
        CHECK(base == DEF[k].min_len && full == DEF[k].max_len && mi->len == full, "%s: %u/%u vs %u/%u",
              mi->name, base, full, DEF[k].min_len, DEF[k].max_len);
        /* wire order: base fields by type size, largest first */
        unsigned prev = 8;
        for (unsigned f = 0; f < mi->n_fields; f++) {
            if (mi->fields[f].ext) continue;
            unsigned sz = mav_type_size((mav_type_t)mi->fields[f].type);
            CHECK(sz <= prev, "%s.%s out of wire order", mi->name, mi->fields[f].name);
            prev = sz;
        }
    }
    CHECK(mav_msg_find(4) == NULL && mav_msg_find(1000000) == NULL);
}

/* frames serialised by node-mavlink 2.3.0 (MavLinkProtocolV2/V1.serialize,
 * sysid 255 compid 190) */
static const uint8_t NM_HB_V2[] = {0xfd, 0x09, 0x00, 0x00, 0x07, 0xff, 0xbe, 0x00, 0x00, 0x00, 0x04, 0x03, 0x02,
                                   0x01, 0x02, 0x08, 0x81, 0x04, 0x03, 0x26, 0x29};
static const uint8_t NM_HB_V1[] = {0xfe, 0x09, 0x09, 0xff, 0xbe, 0x00, 0x04, 0x03, 0x02, 0x01, 0x02, 0x08, 0x81,
                                   0x04, 0x03, 0x98, 0x63};
static const uint8_t NM_PRL_LEN0[] = {0xfd, 0x00, 0x00, 0x00, 0x02, 0xff, 0xbe, 0x15, 0x00, 0x00, 0xa2, 0xa8};
static const uint8_t NM_CMD_LONG[] = {0xfd, 0x20, 0x00, 0x00, 0x01, 0xff, 0xbe, 0x4c, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x90, 0x01, 0x01, 0x01, 0x67, 0x5c};

static int feed(mav_parser_t *p, const uint8_t *b, size_t n, mav_msg_t *m)
{
    int got = 0;
    for (size_t i = 0; i < n; i++) got += mav_parse_byte(p, b[i], m);
    return got;
}

TEST(parse_node_mavlink_frames)
{
    mav_parser_t p;
    mav_parser_init(&p);
    mav_msg_t m;
    CHECK(feed(&p, NM_HB_V2, sizeof NM_HB_V2, &m) == 1);
    CHECK(m.version == 2 && m.msgid == 0 && m.seq == 7 && m.sysid == 255 && m.compid == 190 && m.len == 9);
    mav_val_t v[6];
    CHECK(mav_unpack(mav_msg_find(0), m.payload, v, 6) == 6);
    CHECK(v[0].u == 0x01020304u && v[1].u == 2 && v[2].u == 8 && v[3].u == 0x81 && v[4].u == 4 && v[5].u == 3);
    CHECK(feed(&p, NM_HB_V1, sizeof NM_HB_V1, &m) == 1);
    CHECK(m.version == 1 && m.seq == 9 && m.msgid == 0 && m.payload[0] == 4);
    /* a zero-length payload (node-mavlink sends all-zero payloads so) is valid and zero-filled */
    memset(&m, 0xAA, sizeof m);
    CHECK(feed(&p, NM_PRL_LEN0, sizeof NM_PRL_LEN0, &m) == 1);
    CHECK(m.msgid == 21 && m.len == 0 && m.payload[0] == 0 && m.payload[1] == 0);
    /* a truncated COMMAND_LONG: zero-filled tail */
    CHECK(feed(&p, NM_CMD_LONG, sizeof NM_CMD_LONG, &m) == 1);
    mav_val_t c[11];
    mav_unpack(mav_msg_find(76), m.payload, c, 11);
    CHECK(m.len == 32 && c[7].u == 400 && c[8].u == 1 && c[9].u == 1 && c[10].u == 0);
    CHECK(p.n_ok == 4 && p.n_crc_bad == 0);
}

TEST(encode_matches_node_mavlink)
{
    mav_tx_t tx = {255, 190, 7};
    mav_val_t v[6] = {MAV_U(0x01020304u), MAV_U(2), MAV_U(8), MAV_U(0x81), MAV_U(4), MAV_U(3)};
    uint8_t pl[MAV_MAX_PAYLOAD], buf[MAV_FRAME_MAX];
    size_t n = mav_pack(mav_msg_find(0), v, 6, pl);
    CHECK(n == 9);
    size_t fl = mav_encode(&tx, 0, pl, n, buf, sizeof buf);
    CHECK(fl == sizeof NM_HB_V2 && memcmp(buf, NM_HB_V2, fl) == 0);
    CHECK(tx.seq == 8);
    /* truncation: COMMAND_LONG with a zero confirmation ends at target_component */
    mav_val_t c[11] = {MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0), MAV_F(0), MAV_U(400),
                       MAV_U(1), MAV_U(1), MAV_U(0)};
    mav_pack(mav_msg_find(76), c, 11, pl);
    tx.seq = 1;
    fl = mav_encode(&tx, 76, pl, 33, buf, sizeof buf);
    CHECK(fl == sizeof NM_CMD_LONG && memcmp(buf, NM_CMD_LONG, fl) == 0);
    /* an all-zero payload keeps its first byte (the spec's rule) */
    memset(pl, 0, 2);
    fl = mav_encode(&tx, 21, pl, 2, buf, sizeof buf);
    CHECK(fl == 13 && buf[1] == 1);
    mav_parser_t p;
    mav_parser_init(&p);
    mav_msg_t m;
    CHECK(feed(&p, buf, fl, &m) == 1 && m.msgid == 21);
    CHECK(mav_encode(&tx, 4, pl, 2, buf, sizeof buf) == 0);
    CHECK(mav_encode(&tx, 0, pl, 9, buf, 10) == 0);
}

TEST(bad_frames_dropped_and_resync)
{
    mav_parser_t p;
    mav_parser_init(&p);
    mav_msg_t m;
    uint8_t b[64];
    memcpy(b, NM_HB_V2, sizeof NM_HB_V2);
    b[12] ^= 1; /* payload bit flip: CRC fails */
    CHECK(feed(&p, b, sizeof NM_HB_V2, &m) == 0 && p.n_crc_bad == 1);
    memcpy(b, NM_HB_V2, sizeof NM_HB_V2);
    b[2] = 0x02; /* unknown incompat flag */
    CHECK(feed(&p, b, sizeof NM_HB_V2, &m) == 0 && p.n_incompat == 1);
    /* garbage, then a good frame */
    uint8_t g[] = {0x00, 0xfd, 0xfd, 0x13};
    feed(&p, g, sizeof g, &m);
    int got = 0;
    for (int k = 0; k < 3; k++) got += feed(&p, NM_HB_V2, sizeof NM_HB_V2, &m);
    CHECK(got >= 2, "%d", got);
    /* a signed frame: accepted, the 13 signature bytes consumed */
    mav_parser_init(&p);
    mav_tx_t tx = {1, 1, 0};
    uint8_t pl[9] = {1, 2, 3, 4, 2, 8, 0, 3, 3};
    size_t fl = mav_encode(&tx, 0, pl, 9, b, sizeof b);
    b[2] = MAV_INCOMPAT_SIGNED;
    uint16_t c = mav_crc_buf(b + 1, fl - 3);
    mav_crc_byte(&c, 50);
    b[fl - 2] = (uint8_t)c;
    b[fl - 1] = (uint8_t)(c >> 8);
    for (int i = 0; i < MAV_SIGNATURE_LEN; i++) b[fl + (size_t)i] = (uint8_t)(0xA0 + i);
    CHECK(feed(&p, b, fl + MAV_SIGNATURE_LEN, &m) == 1 && m.signature[12] == 0xAC && p.n_signed == 1);
    CHECK(feed(&p, NM_HB_V2, sizeof NM_HB_V2, &m) == 1);
}

TEST(pack_unpack_roundtrip_all)
{
    for (int k = 0; k < mav_msg_count(); k++) {
        const mav_msg_info_t *mi = mav_msg_at(k);
        uint8_t pl[MAV_MAX_PAYLOAD], pl2[MAV_MAX_PAYLOAD];
        for (unsigned i = 0; i < mi->len; i++) pl[i] = (uint8_t)(37 * i + (unsigned)k + 1);
        mav_val_t v[64];
        size_t nv = mav_unpack(mi, pl, v, 64);
        CHECK(nv == mav_msg_nvals(mi), "%s", mi->name);
        mav_pack(mi, v, nv, pl2);
        /* chars stop at NUL, so compare only messages without char arrays byte for byte */
        int has_char = 0;
        for (unsigned f = 0; f < mi->n_fields; f++) has_char |= mi->fields[f].type == MT_CHAR;
        if (!has_char) CHECK(memcmp(pl, pl2, mi->len) == 0, "%s", mi->name);
    }
}

int main(void)
{
    RUN(crc_x25_check_value);
    RUN(table_matches_definition);
    RUN(parse_node_mavlink_frames);
    RUN(encode_matches_node_mavlink);
    RUN(bad_frames_dropped_and_resync);
    RUN(pack_unpack_roundtrip_all);
    TEST_MAIN_END();
}
