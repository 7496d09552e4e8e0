/* tests/test_link_service.c - the board's airframe store and status (firmware/link_service.c)
 * over the host HAL, frame by frame as `anyrotor upload` / `status` send them.
 *
 * Truths: the wire layouts of link_frame.h written out by hand (STATUS is
 * 124 B with the protocol version first; STORE_COMMIT 6 B; STORE_REPLY 109 B);
 * the shipped quad_x.af names itself "quad_x" on its line 17 and a value made
 * unparsable on line 18 (mass) is reported at line 18; the store's blob
 * header (link_service.h) is "AFS1", text length, CRC-16, name. What the
 * board must promise: nothing is stored unless the whole text arrived in
 * order with its CRC and parsed; a refusal keeps the old airframe; an
 * upload cut off keeps the old one; 4096 bytes of text fit. */
#include <stdlib.h>

#include "firmware/link_service.h"
#include "firmware/settings.h"
#include "hal/host/hal_host.h"
#include "tests/harness.h"

static link_service_t g_svc;
static uint8_t g_out[LINK_MAX_PAYLOAD];
static uint8_t g_type;

static char *read_file(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    char *b = malloc(8192);
    *len = fread(b, 1, 8192, f);
    fclose(f);
    return b;
}

/* one frame to the service, its answer in g_out / g_type */
static int feed(uint8_t type, const uint8_t *payload, size_t len, const link_service_state_t *st)
{
    link_frame_t f = {type, 0, (uint8_t)len, payload};
    return link_service_handle(&g_svc, &f, st, &g_type, g_out, sizeof g_out);
}

static int send_chunk(const char *text, size_t off, size_t n, link_store_reply_t *r)
{
    link_af_chunk_t c;
    c.offset = (uint16_t)off;
    c.n = (uint8_t)n;
    memcpy(c.bytes, text + off, n);
    uint8_t pl[LINK_MAX_PAYLOAD];
    int len = feed(LINK_MSG_STORE_CHUNK, pl, (size_t)link_pack_af_chunk(&c, pl, sizeof pl), NULL);
    if (len < 0 || g_type != LINK_MSG_STORE_REPLY) return -1;
    return link_unpack_store_reply(r, g_out, (size_t)len);
}

static int commit(uint32_t len, uint16_t crc, const link_service_state_t *st, link_store_reply_t *r)
{
    /* STORE_COMMIT by hand: u32 text_len, u16 text_crc, little-endian */
    uint8_t pl[6] = {(uint8_t)len, (uint8_t)(len >> 8), (uint8_t)(len >> 16), (uint8_t)(len >> 24),
                     (uint8_t)crc, (uint8_t)(crc >> 8)};
    int n = feed(LINK_MSG_STORE_COMMIT, pl, sizeof pl, st);
    if (n < 0 || g_type != LINK_MSG_STORE_REPLY) return -1;
    CHECK(n == 109, "STORE_REPLY is 1+4+4+4+32+64 = 109 B, got %d", n);
    return link_unpack_store_reply(r, g_out, (size_t)n);
}

/* the whole upload as the host does it: 0 and r = the commit's answer */
static int upload(const char *text, size_t len, const link_service_state_t *st, link_store_reply_t *r)
{
    for (size_t off = 0; off < len; off += LINK_AF_CHUNK) {
        size_t n = len - off < LINK_AF_CHUNK ? len - off : LINK_AF_CHUNK;
        if (send_chunk(text, off, n, r) || r->what != LINK_STORE_CHUNK_ACK) return -1;
        if (r->rc != 0 || r->size != off + n) return -1;
    }
    return commit((uint32_t)len, link_crc16(0xFFFF, (const uint8_t *)text, len), st, r);
}

static int status(link_status_t *s)
{
    int n = feed(LINK_MSG_STATUS_REQ, g_out, 0, NULL);
    if (n < 0 || g_type != LINK_MSG_STATUS) return -1;
    CHECK(n == 124, "STATUS is 124 B, got %d", n);
    CHECK(g_out[0] == LINK_PROTOCOL_VERSION && LINK_PROTOCOL_VERSION == 4, "protocol version first: %u", g_out[0]);
    return link_unpack_status(s, g_out, (size_t)n);
}

static void power_on(void)
{
    hal_host_reset();
    link_service_init(&g_svc);
}

TEST(status_of_an_empty_board)
{
    power_on();
    link_service_state_t st;
    memset(&st, 0, sizeof st);
    st.loop_hz = 8000.0f;
    st.period_cycles = 5600;
    st.period_cycles_max = 7800;
    st.overruns = 3;
    st.battery_v = __builtin_nanf("");
    st.current_a = __builtin_nanf("");
    st.fs_state = 1;
    st.last_reason = 2;
    st.imu_ok = true;
    int n = feed(LINK_MSG_STATUS_REQ, g_out, 0, &st);
    CHECK(n == 124 && g_type == LINK_MSG_STATUS, "n %d", n);
    CHECK(memcmp(g_out + 1, "host", 5) == 0, "board name at bytes 1..16");
    CHECK(memcmp(g_out + 33, ANYROTOR_FW_VERSION, strlen(ANYROTOR_FW_VERSION)) == 0, "firmware version at 33..48");
    link_status_t s;
    CHECK(link_unpack_status(&s, g_out, (size_t)n) == 0);
    CHECK(s.af_name[0] == 0 && s.af_bytes == 0 && !(s.health & LINK_HEALTH_STORE), "nothing stored");
    CHECK(s.health == LINK_HEALTH_IMU, "imu ok, no battery reading, esc silent: %02x", s.health);
    CHECK(s.loop_hz == 8000.0f && s.period_cycles == 5600 && s.period_cycles_max == 7800 && s.overruns == 3);
    CHECK(isnan(s.battery_v) && isnan(s.current_a), "no battery data travels as NaN, not 0 V");
    CHECK(s.fs_state == 1 && s.last_reason == 2);
    CHECK(feed(LINK_MSG_STATUS_REQ, g_out, 1, NULL) == LINK_ERR_LENGTH, "STATUS_REQ has no payload");
    link_frame_t other = {LINK_MSG_SENSORS, 0, 0, g_out};
    CHECK(link_service_handle(&g_svc, &other, NULL, &g_type, g_out, sizeof g_out) == LINK_SERVICE_NOT_MINE);
}

TEST(good_upload_is_stored_and_survives_a_reboot)
{
    power_on();
    size_t len;
    char *text = read_file("firmware/airframes/quad_x.af", &len);
    CHECK(text != NULL);
    if (!text) return;
    link_store_reply_t r;
    CHECK(upload(text, len, NULL, &r) == 0);
    CHECK(r.what == LINK_STORE_COMMIT_DONE && r.rc == 0, "rc %d %s", r.rc, r.msg);
    CHECK(strcmp(r.name, "quad_x") == 0 && r.size == len, "answers with what it stored: %s %u", r.name, r.size);
    /* the blob as link_service.h defines it */
    uint8_t blob[HAL_PARAM_MAX_BYTES];
    size_t blen = 0;
    CHECK(hal_param_load(blob, sizeof blob, &blen) == 0 && blen == 44 + len, "blob %zu B", blen);
    CHECK(memcmp(blob, "AFS1", 4) == 0, "magic");
    CHECK((blob[4] | blob[5] << 8) == (int)len && blob[6] == 0 && blob[7] == 0, "text length");
    uint16_t crc = link_crc16(0xFFFF, (const uint8_t *)text, len);
    CHECK(blob[8] == (crc & 0xFF) && blob[9] == crc >> 8 && blob[10] == 0 && blob[11] == 0, "crc, no settings");
    CHECK(strcmp((const char *)blob + 12, "quad_x") == 0 && memcmp(blob + 44, text, len) == 0);
    /* reboot: a fresh service finds it */
    memset(&g_svc, 0xA5, sizeof g_svc);
    link_service_init(&g_svc);
    link_status_t s;
    CHECK(status(&s) == 0 && strcmp(s.af_name, "quad_x") == 0 && s.af_bytes == len && (s.health & LINK_HEALTH_STORE));
    const char *t;
    size_t tl;
    CHECK(link_service_stored_text(&g_svc, &t, &tl) == 0 && tl == len && memcmp(t, text, len) == 0,
          "the boot path gets the text back");
    free(text);
}

TEST(bad_airframe_is_refused_with_its_line_and_the_old_one_stays)
{
    power_on();
    size_t len;
    char *text = read_file("firmware/airframes/quad_x.af", &len);
    if (!text) return;
    link_store_reply_t r;
    CHECK(upload(text, len, NULL, &r) == 0 && r.rc == 0);
    char *bad = malloc(len + 16);
    char *mass = strstr(text, "\nmass      1.0");
    CHECK(mass != NULL, "line 18 is the mass");
    size_t at = (size_t)(mass - text) + 11;
    memcpy(bad, text, at);
    memcpy(bad + at, "heavy", 5);                       /* "mass      heavy" */
    memcpy(bad + at + 5, text + at + 3, len - at - 3);
    size_t blen = len + 2;
    CHECK(upload(bad, blen, NULL, &r) == 0);
    CHECK(r.rc == LINK_STORE_ERR_PARSE && r.line == 18, "refused at line 18: rc %d line %u", r.rc, r.line);
    CHECK(r.msg[0] != 0, "with the parser's reason: '%s'", r.msg);
    CHECK(strcmp(r.name, "quad_x") == 0, "the reply names what the store still holds");
    link_status_t s;
    CHECK(status(&s) == 0 && strcmp(s.af_name, "quad_x") == 0 && s.af_bytes == len, "the old one stays");
    const char *t;
    size_t tl;
    CHECK(link_service_stored_text(&g_svc, &t, &tl) == 0 && tl == len && memcmp(t, text, len) == 0);
    free(bad);
    free(text);
}

TEST(cut_off_out_of_order_corrupted_or_armed_store_nothing)
{
    power_on();
    size_t len;
    char *text = read_file("firmware/airframes/quad_x.af", &len);
    if (!text) return;
    link_store_reply_t r;
    CHECK(upload(text, len, NULL, &r) == 0 && r.rc == 0);
    uint8_t before[HAL_PARAM_MAX_BYTES], after[HAL_PARAM_MAX_BYTES];
    size_t nb = 0, na = 0;
    hal_param_load(before, sizeof before, &nb);

    /* cut off: half the chunks, then the host is gone; a status and a reboot see the old one */
    CHECK(send_chunk(text, 0, LINK_AF_CHUNK, &r) == 0 && r.rc == 0 && r.size == LINK_AF_CHUNK);
    CHECK(send_chunk(text, LINK_AF_CHUNK, LINK_AF_CHUNK, &r) == 0 && r.size == 2u * LINK_AF_CHUNK);
    link_status_t s;
    CHECK(status(&s) == 0 && strcmp(s.af_name, "quad_x") == 0);
    CHECK(commit(2u * LINK_AF_CHUNK, link_crc16(0xFFFF, (const uint8_t *)text, 2u * LINK_AF_CHUNK), NULL, &r) == 0 &&
          r.rc == LINK_STORE_ERR_PARSE, "a commit of the first 400 bytes parses (and is refused): rc %d", r.rc);

    /* a chunk skipped */
    CHECK(send_chunk(text, 0, LINK_AF_CHUNK, &r) == 0 && r.rc == 0);
    CHECK(send_chunk(text, 2u * LINK_AF_CHUNK, LINK_AF_CHUNK, &r) == 0 && r.rc == LINK_STORE_ERR_TEXT, "out of order");
    CHECK(commit((uint32_t)len, link_crc16(0xFFFF, (const uint8_t *)text, len), NULL, &r) == 0 &&
          r.rc == LINK_STORE_ERR_TEXT);
    /* the right length, a wrong CRC */
    for (size_t off = 0; off < len; off += LINK_AF_CHUNK)
        send_chunk(text, off, len - off < LINK_AF_CHUNK ? len - off : LINK_AF_CHUNK, &r);
    CHECK(commit((uint32_t)len, (uint16_t)(link_crc16(0xFFFF, (const uint8_t *)text, len) ^ 1u), NULL, &r) == 0 &&
          r.rc == LINK_STORE_ERR_TEXT, "CRC mismatch: rc %d", r.rc);
    /* a commit with nothing sent since */
    CHECK(commit((uint32_t)len, link_crc16(0xFFFF, (const uint8_t *)text, len), NULL, &r) == 0 &&
          r.rc == LINK_STORE_ERR_TEXT, "the text is used once");
    /* armed */
    link_service_state_t st;
    memset(&st, 0, sizeof st);
    st.busy = true;
    st.battery_v = st.current_a = 0.0f;
    CHECK(upload(text, len, &st, &r) == 0 && r.rc == LINK_STORE_ERR_ARMED, "armed: rc %d", r.rc);
    /* too long: 4097 bytes */
    char *big = malloc(LINK_STORE_TEXT_MAX + LINK_AF_CHUNK);
    memset(big, '#', LINK_STORE_TEXT_MAX + LINK_AF_CHUNK);
    int refused = 0;
    for (size_t off = 0; off <= LINK_STORE_TEXT_MAX; off += LINK_AF_CHUNK) {
        send_chunk(big, off, off + LINK_AF_CHUNK > LINK_STORE_TEXT_MAX + 1u ? LINK_STORE_TEXT_MAX + 1u - off : LINK_AF_CHUNK, &r);
        if (r.rc == LINK_STORE_ERR_TEXT) refused = 1;
    }
    CHECK(refused, "a text over 4096 bytes is refused at the chunk that overflows");
    free(big);

    hal_param_load(after, sizeof after, &na);
    CHECK(na == nb && memcmp(before, after, nb) == 0, "the store was never written");
    free(text);
}

TEST(the_largest_airframe_fits)
{
    power_on();
    size_t len;
    char *text = read_file("firmware/airframes/quad_x.af", &len);
    if (!text) return;
    char *big = malloc(LINK_STORE_TEXT_MAX);
    memcpy(big, text, len);
    for (size_t i = len; i < LINK_STORE_TEXT_MAX; i++) big[i] = (i + 1) % 64 == 0 ? '\n' : '#';  /* comment lines */
    big[len] = '\n';
    big[LINK_STORE_TEXT_MAX - 1] = '\n';
    link_store_reply_t r;
    CHECK(upload(big, LINK_STORE_TEXT_MAX, NULL, &r) == 0 && r.rc == 0, "rc %d line %u %s", r.rc, r.line, r.msg);
    CHECK(r.size == 4096 && strcmp(r.name, "quad_x") == 0);
    link_status_t s;
    CHECK(status(&s) == 0 && s.af_bytes == 4096);
    free(big);
    free(text);
}

/* Bug: an upload wrote settings_len 0, so the loop rate went back to 1 kHz.
 * The settings area as settings.h lays it out, by hand: u16 loop_rate_hz LE
 * after the text (4000 = 0x0FA0: A0 0F), settings_len 2 at bytes 10..11. */
TEST(an_upload_keeps_the_stored_settings)
{
    power_on();
    size_t len, len2;
    char *text = read_file("firmware/airframes/quad_x.af", &len);
    char *text2 = read_file("firmware/airframes/octo_x.af", &len2);
    CHECK(text && text2);
    if (!text || !text2) return;
    link_store_reply_t r;
    CHECK(upload(text, len, NULL, &r) == 0 && r.rc == 0);
    /* what COMMAND SET_LOOP_RATE 4000 stores (target_main.c set_loop_rate) */
    static uint8_t blob[HAL_PARAM_MAX_BYTES];
    size_t blen = 0;
    CHECK(hal_param_load(blob, sizeof blob, &blen) == 0 && blen == 44 + len);
    blob[44 + len] = 0xA0;
    blob[45 + len] = 0x0F;
    blob[10] = 2;
    blob[11] = 0;
    CHECK(hal_param_save(blob, 46 + len) == 0);
    /* 0: the board reloaded the store after SET_LOOP_RATE; 1: after a reboot; 2: right
     * after the last upload's commit, nothing reloaded */
    for (int boot = 0; boot < 3; boot++) {
        if (boot < 2) link_service_init(&g_svc);
        const char *up = boot == 1 ? text : text2;
        size_t ul = boot == 1 ? len : len2;
        /* an upload cut off first: the next one must still find the settings */
        CHECK(send_chunk(up, 0, LINK_AF_CHUNK, &r) == 0 && r.rc == 0);
        CHECK(upload(up, ul, NULL, &r) == 0 && r.rc == 0, "upload rc %d %s", r.rc, r.msg);
        memset(blob, 0, sizeof blob);
        CHECK(hal_param_load(blob, sizeof blob, &blen) == 0, "stored");
        CHECK(blen == 44 + ul + 2 && blob[10] == 2 && blob[11] == 0, "boot %d: %zu B, settings_len %u", boot, blen, blob[10]);
        CHECK(memcmp(blob + 44, up, ul) == 0, "the new text");
        CHECK(blob[44 + ul] == 0xA0 && blob[45 + ul] == 0x0F, "loop rate 4000 kept: %02X %02X", blob[44 + ul], blob[45 + ul]);
        CHECK(settings_loop_rate(blob + 44 + ul, 2) == 4000, "settings.h reads 4000");
    }
    free(text);
    free(text2);
}

TEST(layouts_refuse_what_they_cannot_carry)
{
    link_store_reply_t r;
    memset(&r, 0, sizeof r);
    uint8_t b[LINK_MAX_PAYLOAD];
    r.what = 2;
    CHECK(link_pack_store_reply(&r, b, sizeof b) == LINK_ERR_VALUE);
    link_status_t s;
    memset(&s, 0, sizeof s);
    s.loop_hz = __builtin_nanf("");
    CHECK(link_pack_status(&s, b, sizeof b) == LINK_ERR_VALUE, "loop rate must be a number");
    s.loop_hz = 0.0f;
    s.battery_v = __builtin_inff();
    CHECK(link_pack_status(&s, b, sizeof b) == LINK_ERR_VALUE, "infinite volts");
    s.battery_v = __builtin_nanf("");
    s.current_a = __builtin_nanf("");
    CHECK(link_pack_status(&s, b, sizeof b) == 124);
    link_store_commit_t c;
    CHECK(link_unpack_store_commit(&c, b, 5) == LINK_ERR_LENGTH && link_unpack_store_commit(&c, b, 7) == LINK_ERR_LENGTH);
}

int main(void)
{
    RUN(status_of_an_empty_board);
    RUN(good_upload_is_stored_and_survives_a_reboot);
    RUN(bad_airframe_is_refused_with_its_line_and_the_old_one_stays);
    RUN(cut_off_out_of_order_corrupted_or_armed_store_nothing);
    RUN(the_largest_airframe_fits);
    RUN(an_upload_keeps_the_stored_settings);
    RUN(layouts_refuse_what_they_cannot_carry);
    TEST_MAIN_END();
}
