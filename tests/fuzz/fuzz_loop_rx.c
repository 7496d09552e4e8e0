/* tests/fuzz/fuzz_loop_rx.c - fuzz the loop body's byte entry points with
 * both decoders attached (firmware/loop.h: loop_rx_rc into a CRSF receiver,
 * loop_rx_mav into the MAVLink vehicle) between loop_step periods, on a
 * real flight stack (quad_x) at rest, 1.5 s after start (ready to arm).
 *
 * The input is a run of chunks: a header byte (bit 7: MAVLink or RC; bits
 * 0-5: length), that many bytes into the chosen port, and every fourth chunk
 * a control period (at most 16 per input). Invariants that abort when broken:
 * the selected source is -1 or a source; an armed vehicle has an owner that
 * is a source; the command flown has finite numbers; the MAVLink output
 * re-parses into whole frames with valid CRCs; every CRSF telemetry frame has
 * its sync byte, its length and a valid CRC-8; the request bits are only
 * LOOP_REQ_*. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "firmware/loop.h"
#include "firmware/rc/crsf.h"
#include "model/fmath.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static loop_t lp0, lp;
static rc_rx_t rx0, rx;
static crsf_tlm_t tlm0, tlm;
static mav_vehicle_t mv0, mv;
static airframe_t af0, af;
static fc_output_t out;
static int ready;
static uint32_t t0_us;

/* at rest, a little noise so the sensors do not read as frozen */
static void rest_sample(loop_sample_t *s, uint32_t t, int k)
{
    memset(s, 0, sizeof *s);
    s->t_us = t;
    s->vbat_v = 16.0f;
    s->ibat_a = 1.0f;
    s->ext_pos_new = (uint8_t)(k % 10 == 0); /* a position source at 100 Hz, at the origin */
    s->ext_yaw_new = s->ext_pos_new;
    uint32_t h = (uint32_t)k * 2654435761u;
    for (int i = 0; i < 3; i++) {
        h ^= h >> 13;
        h *= 0x5bd1e995u;
        const float u = (float)(h >> 16) * (1.0f / 65536.0f) - 0.5f;
        s->gyro_rad_s[i] = 2e-3f * u;
        s->accel_m_s2[i] = (i == 2 ? 9.80665f : 0.0f) + 2e-2f * u;
    }
}

static void setup(void)
{
    static char text[16384];
    FILE *f = fopen("firmware/airframes/quad_x.af", "rb");
    if (!f) abort();
    size_t n = fread(text, 1, sizeof text, f);
    fclose(f);
    af_error_t err;
    if (airframe_parse(text, n, &af0, &err)) abort();
    if (loop_init(&lp0, &af0, 0.001f, NULL)) abort();
    if (rc_rx_init(&rx0, RC_PROTO_CRSF, NULL, 0.001f)) abort();
    crsf_tlm_init(&tlm0, 0.0f);
    mav_vehicle_init(&mv0, NULL);
    /* 1.5 s at rest first: the flight stack's checks pass, so inputs can arm it
     * (every period of an input below brings a position sample) */
    loop_sample_t smp;
    uint32_t t = 1000u;
    for (int k = 0; k < 1500; k++, t += 1000u) {
        rest_sample(&smp, t, k);
        loop_step(&lp0, &smp, &out);
    }
    t0_us = t;
    ready = 1;
}

static void check_cmd(const fc_cmd_t *c)
{
    const float *v[] = {c->p_w_m, c->v_w_m_s, c->a_w_m_s2, c->rate_b_rad_s};
    for (int k = 0; k < 4; k++)
        for (int i = 0; i < 3; i++)
            if (!fm_isfinitef(v[k][i])) abort();
    for (int i = 0; i < 4; i++)
        if (!fm_isfinitef(c->q_bw[i])) abort();
    if (!fm_isfinitef(c->yaw_rad) || !fm_isfinitef(c->throttle)) abort();
}

static void check_outputs(void)
{
    static uint8_t buf[MAV_OUT_CAP];
    size_t n = loop_tx_mav(&lp, buf, sizeof buf);
    mav_parser_t p;
    mav_parser_init(&p);
    size_t frames = 0;
    for (size_t i = 0; i < n; i++) {
        mav_msg_t m;
        if (mav_parse_byte(&p, buf[i], &m)) frames++;
    }
    if (p.n_crc_bad || p.n_unknown_id || p.n_len_bad) abort();
    if (n && frames == 0) abort();
    uint8_t f[CRSF_MAX_FRAME];
    size_t k = loop_tx_rc_tlm(&lp, f, sizeof f);
    if (k) {
        if (k < 4 || f[0] != CRSF_SYNC || (size_t)f[1] + 2u != k || crsf_crc8(f + 2, k - 3u) != f[k - 1]) abort();
    }
    if (loop_take_requests(&lp) & ~(unsigned)(LOOP_REQ_REBOOT | LOOP_REQ_SAVE)) abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (!ready) setup();
    lp = lp0;
    rx = rx0;
    tlm = tlm0;
    mv = mv0;
    af = af0;
    memset(&out, 0, sizeof out);
    loop_attach_rc(&lp, &rx, &tlm);
    loop_attach_mav(&lp, &mv, &af, &out);
    memset(&out, 0, sizeof out);
    loop_sample_t s;
    uint32_t t = t0_us;
    size_t pos = 0;
    int chunks = 0, periods = 0;
    while (pos < size && periods < 16) {
        uint8_t h = data[pos++];
        size_t n = h & 0x3Fu;
        if (n > size - pos) n = size - pos;
        if (h & 0x80u) loop_rx_mav(&lp, data + pos, n, t);
        else loop_rx_rc(&lp, data + pos, n, t, 24u);
        pos += n;
        t += 24u * (uint32_t)n;
        if (++chunks % 4 == 0 || pos >= size) {
            rest_sample(&s, t, 1500 + periods);
            s.ext_pos_new = s.ext_yaw_new = 1;
            loop_step(&lp, &s, &out);
            periods++;
            t += 1000u;
            const int src = lp.cnt.cmd_src;
            if (src < -1 || src >= CMD_SRC_COUNT) abort();
            if (lp.sel.armed && lp.sel.owner >= CMD_SRC_COUNT) abort();
            check_cmd(&lp.in.cmd);
            check_outputs();
        }
    }
    return 0;
}
