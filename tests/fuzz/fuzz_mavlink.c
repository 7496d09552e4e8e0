/* tests/fuzz/fuzz_mavlink.c - fuzz the MAVLink parser (firmware/mavlink/
 * mav_frame.h) and the vehicle's handlers (parameters, commands, missions,
 * offboard targets: mav_vehicle.h) on a real flight stack (quad_x).
 *
 * The input is used twice: as a byte stream into the vehicle (every frame the
 * parser accepts is handled) and, for every message id of the table, as that
 * message's payload from a ground station. Between the two and at the end the
 * vehicle runs a few periods. Invariants that abort when broken: the output
 * buffer stays within MAV_OUT_CAP and re-parses into whole frames with valid
 * CRCs; the parser never reports a payload longer than its message; the
 * mission holds at most MAV_MISSION_MAX items and its current item is within
 * it; every parameter reads back with a name of at most 16 characters; the
 * command for the selector is finite; a parameter-store blob (the input, and
 * a valid blob carrying the input's bytes as values) applies at most every
 * parameter, each through the range checks; so does the input read as a SITL
 * parameter file. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "firmware/fc.h"
#include "firmware/mavlink/mav_vehicle.h"
#include "model/airframe.h"
#include "host_sim/mav_sitl.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static fc_t fc0, fc;
static airframe_t af0, af;
static fc_output_t out;
static mav_vehicle_t mv;
static int ready;

static void setup(void)
{
    static char text[16384];
    FILE *f = fopen("firmware/airframes/quad_x.af", "rb");
    if (!f) abort();
    size_t n = fread(text, 1, sizeof text, f);
    fclose(f);
    af_error_t err;
    if (airframe_parse(text, n, &af0, &err)) abort();
    if (fc_init(&fc0, &af0, 0.001f)) abort();
    ready = 1;
}

static void check_out(void)
{
    if (mv.out_len > MAV_OUT_CAP) abort();
    mav_parser_t p;
    mav_parser_init(&p);
    size_t frames = 0;
    for (size_t i = 0; i < mv.out_len; i++) {
        mav_msg_t m;
        if (mav_parse_byte(&p, mv.out[i], &m)) frames++;
    }
    if (p.n_crc_bad || p.n_unknown_id || p.n_len_bad) abort();
    if (mv.out_len && frames == 0) abort();
    mv.out_len = 0;
}

static void periods(mav_env_t *env, uint32_t *now, int n)
{
    for (int k = 0; k < n; k++) {
        *now += 1000u;
        fc_cmd_t c;
        if (mav_vehicle_cmd(&mv, *now, &c)) {
            for (int i = 0; i < 3; i++)
                if (!fm_isfinitef(c.p_w_m[i]) || !fm_isfinitef(c.v_w_m_s[i])) abort();
            if (!fm_isfinitef(c.throttle) || c.throttle < 0.0f || c.throttle > 1.0f) abort();
        }
        out.tlm.t_ms = *now / 1000u;
        mav_vehicle_step(&mv, env, *now);
        check_out();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (!ready) setup();
    memcpy(&fc, &fc0, sizeof fc);
    af = af0;
    memset(&out, 0, sizeof out);
    out.n_rotors = af.n_rotors;
    out.tlm.q_est[0] = 1.0f;
    out.tlm.vbat_v = 16.0f;
    /* half the inputs see an armed, airborne vehicle */
    if (size && (data[0] & 1)) {
        fc.fs.state = FS_ARMED;
        out.tlm.state = FS_ARMED;
        out.tlm.airborne = 1;
        out.tlm.p_est_m[2] = 2.0f;
    }
    mav_vehicle_init(&mv, NULL);
    mav_env_t env = {&fc, &af, &out, 1.0f};
    uint32_t now = 0;
    periods(&env, &now, 1);
    for (size_t i = 0; i < size; i++) {
        mav_msg_t m;
        if (mav_parse_byte(&mv.rx, data[i], &m)) {
            const mav_msg_info_t *mi = mav_msg_find(m.msgid);
            if (!mi || m.len > mi->len) abort();
            mv.now_us = now;
            mav_vehicle_handle(&mv, &env, &m);
            check_out();
        }
    }
    periods(&env, &now, 3);
    for (int k = 0; k < mav_msg_count(); k++) {
        mav_msg_t m;
        memset(&m, 0, sizeof m);
        m.msgid = mav_msg_at(k)->id;
        m.sysid = 255;
        m.compid = 190;
        m.version = 2;
        size_t n = size < MAV_MAX_PAYLOAD ? size : MAV_MAX_PAYLOAD;
        memcpy(m.payload, data, n);
        if (n >= 1) m.payload[n - 1] = 1; /* target system 1 where it lands there */
        m.len = (uint8_t)n;
        mv.now_us = now;
        mav_vehicle_handle(&mv, &env, &m);
        check_out();
        periods(&env, &now, 1);
    }
    periods(&env, &now, 40); /* paced parameter list, mission retries */
    /* the input as a SITL parameter file (host_sim/mav_sitl.h) */
    int applied = mav_params_text_apply(&env, &mv.set, (const char *)data, size);
    int lines = 1;
    for (size_t i = 0; i < size; i++) lines += data[i] == '\n';
    if (applied < 0 || applied > lines) abort();
    /* the input as a parameter-store blob (and a valid blob with the input's values) */
    int reinit;
    int k = mav_params_unpack(&env, &mv.set, data, size, &reinit);
    if (k < -1 || k > mav_param_count(&env)) abort();
    static uint8_t blob[2048];
    size_t bl = size && (data[0] & 0xFE) == 0x40 ? mav_params_pack(&env, &mv.set, blob, sizeof blob) : 0;
    if (bl == 0) return 0; /* one input in 128 (it runs fc_init, slow under ASan) */
    for (size_t i = 6; i < bl && i - 6 < size; i++)
        if ((i - 6) % 8 >= 4) blob[i] = data[i - 6];
    k = mav_params_unpack(&env, &mv.set, blob, bl, &reinit);
    if (k < 0 || k > mav_param_count(&env)) abort();
    if (mv.n_items > MAV_MISSION_MAX || (mv.n_items && mv.cur >= mv.n_items)) abort();
    for (int i = 0; i < mav_param_count(&env); i++) {
        char name[MAV_PARAM_ID_LEN + 1];
        float v;
        uint8_t t;
        if (mav_param_get(&env, &mv.set, i, name, &v, &t) || strlen(name) > MAV_PARAM_ID_LEN || !name[0]) abort();
    }
    return 0;
}
