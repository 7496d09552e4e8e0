/* tests/pil/board_host.c - the standalone image's own loop in QEMU, over its USART link.
 *
 * Boots the image with nothing sent to it and checks, from the board's
 * LOOP_STATUS answers (firmware/link_frame.h):
 *   - it boots into the standalone loop on its built-in airframe (the board
 *     file's default, quad_x) at the default 1 kHz, disarmed, and since QEMU
 *     models no IMU, with the IMU error reported and the LED on "fault";
 *   - the loop runs on the board's own clock: its period count grows by
 *     itself between two queries, at no more than the loop rate;
 *   - the link's command frame (FC_CMD) with an arm edge does not arm it: the
 *     arming checks refuse without an IMU;
 *   - the loop-rate setting (kept with the stored airframe): 3 kHz refused, and
 *     with nothing stored; an upload (anyrotor upload's frames) is flown at
 *     once; then 2 kHz is stored and the loop runs at it;
 *   - HITL: a loop rate other than 1/2/4/8 kHz is refused; HITL_START without
 *     the ESC flag switches the loop to HITL on the board's own (stored) airframe with
 *     the outputs held disarmed; a sample is answered by its period's output
 *     (disarmed: every duty 0); silence past the HITL timeout ends HITL (mode
 *     idle) and a later sample is refused; FC_CMD frames outside the
 *     standalone loop are not taken.
 * Prints "N passed, M failed". */
#define _GNU_SOURCE
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "firmware/link_frame.h"
#include "host_sim/pil_link.h"

static int passed, failed;

static void check(int ok, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    printf("  %s  ", ok ? "ok  " : "FAIL");
    vprintf(fmt, ap);
    printf("\n");
    va_end(ap);
    fflush(stdout);
    if (ok) passed++;
    else failed++;
}

static void sleep_ms(int ms)
{
    struct timespec ts = {ms / 1000, (long)(ms % 1000) * 1000000L};
    nanosleep(&ts, NULL);
}

static int status(pil_link_t *l, link_loop_status_t *st)
{
    uint8_t pl[LINK_MAX_PAYLOAD];
    link_command_t c = {LINK_CMD_LOOP_STATUS, 0};
    pil_frame_t f;
    if (pil_link_send(l, LINK_MSG_COMMAND, pl, link_pack_command(&c, pl, sizeof pl)) ||
        pil_link_wait(l, LINK_MSG_LOOP_STATUS, 3000, &f))
        return -1;
    return link_unpack_loop_status(st, f.payload, f.len);
}

/* anyrotor upload's exchange: STORE_CHUNK frames, each acknowledged, then STORE_COMMIT. */
static int upload(pil_link_t *l, const char *path)
{
    static char text[4096];
    FILE *fp = fopen(path, "rb");
    if (!fp) return -1;
    size_t n = fread(text, 1, sizeof text, fp);
    fclose(fp);
    uint8_t pl[LINK_MAX_PAYLOAD];
    pil_frame_t f;
    link_store_reply_t r;
    for (size_t off = 0; off < n; off += LINK_AF_CHUNK) {
        link_af_chunk_t c;
        c.offset = (uint16_t)off;
        c.n = (uint8_t)(n - off < LINK_AF_CHUNK ? n - off : LINK_AF_CHUNK);
        memcpy(c.bytes, text + off, c.n);
        if (pil_link_send(l, LINK_MSG_STORE_CHUNK, pl, link_pack_af_chunk(&c, pl, sizeof pl)) ||
            pil_link_wait(l, LINK_MSG_STORE_REPLY, 3000, &f) || link_unpack_store_reply(&r, f.payload, f.len) || r.rc)
            return -1;
    }
    link_store_commit_t cm = {(uint32_t)n, link_crc16(0xFFFF, (const uint8_t *)text, n)};
    if (pil_link_send(l, LINK_MSG_STORE_COMMIT, pl, link_pack_store_commit(&cm, pl, sizeof pl)) ||
        pil_link_wait(l, LINK_MSG_STORE_REPLY, 8000, &f) || link_unpack_store_reply(&r, f.payload, f.len))
        return -1;
    return r.rc == 0 && r.what == LINK_STORE_COMMIT_DONE ? 0 : -1;
}

static int hitl_start(pil_link_t *l, uint16_t rate, uint8_t flags, link_hitl_ready_t *r)
{
    uint8_t pl[LINK_MAX_PAYLOAD];
    link_hitl_start_t st = {0, 0, rate, flags};
    pil_frame_t f;
    if (pil_link_send(l, LINK_MSG_HITL_START, pl, link_pack_hitl_start(&st, pl, sizeof pl)) ||
        pil_link_wait(l, LINK_MSG_HITL_READY, 5000, &f))
        return -1;
    return link_unpack_hitl_ready(r, f.payload, f.len);
}

static void send_cmd(pil_link_t *l, uint8_t arm)
{
    uint8_t pl[LINK_MAX_PAYLOAD];
    fc_cmd_t c;
    fc_cmd_neutral(&c);
    c.arm = arm;
    c.link_alive = 1;
    (void)pil_link_send(l, LINK_MSG_FC_CMD, pl, link_pack_fc_cmd(&c, pl, sizeof pl));
}

/* A board at rest, level, in its sensor frame (the netduinoplus2 mounting is yaw 180: z is z). */
static int send_sample(pil_link_t *l, uint32_t step)
{
    uint8_t pl[LINK_MAX_PAYLOAD];
    loop_sample_t s;
    memset(&s, 0, sizeof s);
    s.t_us = step * 1000u;
    s.accel_m_s2[2] = 9.80665f;
    s.gyro_rad_s[0] = (step & 1u) ? 1e-4f : -1e-4f;
    s.vbat_v = 12.4f;
    s.ibat_a = 1.0f;
    fc_cmd_t c;
    fc_cmd_neutral(&c);
    c.link_alive = 1;
    return pil_link_send(l, LINK_MSG_HITL_SAMPLE, pl, link_pack_hitl_sample(step, &s, &c, pl, sizeof pl));
}

int main(int argc, char **argv)
{
    const char *machine = NULL, *elf = NULL, *log = "/dev/null", *af_path = "firmware/airframes/hexa_x.af";
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!strcmp(argv[i], "--machine")) machine = argv[i + 1];
        else if (!strcmp(argv[i], "--elf")) elf = argv[i + 1];
        else if (!strcmp(argv[i], "--log")) log = argv[i + 1];
    }
    if (!machine || !elf) {
        fprintf(stderr, "usage: board_host --machine M --elf F [--log FILE]\n");
        return 2;
    }
    signal(SIGPIPE, SIG_IGN);
    pil_link_t l;
    pil_link_init(&l);
    link_hello_t h;
    if (pil_link_start(&l, machine, elf, 0, -1, log, 60) || pil_link_hello(&l, &h)) {
        check(0, "QEMU booted the image and it said HELLO on USART1 (%s)", l.why);
        pil_link_stop(&l);
        printf("%d passed, %d failed\n", passed, failed);
        return 1;
    }
    check(1, "HELLO from %s on USART1", h.board);

    link_loop_status_t a, b;
    pil_frame_t f;
    sleep_ms(50);  /* a few periods */
    int ok = status(&l, &a) == 0;
    check(ok && a.mode == LINK_LOOP_STANDALONE, "boots into the standalone loop (mode %d)", ok ? a.mode : -1);
    check(ok && a.af_source == LINK_AF_BUILT_IN && !strcmp(a.airframe, "quad_x") && a.fc_ok,
          "on its built-in airframe, quad_x, flyable (source %d, '%s')", ok ? a.af_source : -1, ok ? a.airframe : "");
    check(ok && a.rate_hz == 1000, "at the default loop rate, 1000 Hz (%u)", ok ? a.rate_hz : 0);
    check(ok && a.fs_state == 0, "disarmed (state %d)", ok ? a.fs_state : -1);
    check(ok && a.imu_rc == -2 && a.led == 3, "no IMU in QEMU: HAL_ERR_NODEV reported, LED on fault (%d, %d)",
          ok ? a.imu_rc : 0, ok ? a.led : -1);
    sleep_ms(300);
    ok = ok && status(&l, &b) == 0;
    uint32_t grew = ok ? b.periods - a.periods : 0;
    printf("# standalone: %u periods in ~300 ms of wall clock; %u overruns, %u missed, %u late, worst %u us\n", grew,
           ok ? b.overruns : 0, ok ? b.missed : 0, ok ? b.late : 0, ok ? b.worst_us : 0);
    check(ok && grew >= 50 && grew <= 1000 + 200, "the loop runs on the board's clock: +%u periods between queries", grew);

    for (int i = 0; i < 5; i++) send_cmd(&l, 0);
    for (int i = 0; i < 20; i++) {
        send_cmd(&l, 1);
        sleep_ms(10);
    }
    ok = status(&l, &a) == 0;
    check(ok && a.fs_state == 0 && a.mode == LINK_LOOP_STANDALONE,
          "an arm edge on the link's command frame does not arm it without an IMU (state %d)", ok ? a.fs_state : -1);

    /* the loop-rate setting: refused at 3 kHz; refused with nothing stored (it is
     * kept with the stored airframe); after an upload of hexa_x (anyrotor
     * upload's frames; the netduinoplus2 store is RAM) the board flies it, and
     * 2 kHz is stored and in use */
    uint8_t pl[LINK_MAX_PAYLOAD];
    link_command_t c = {LINK_CMD_SET_LOOP_RATE, 3000}, rr = {0, 0};
    ok = pil_link_send(&l, LINK_MSG_COMMAND, pl, link_pack_command(&c, pl, sizeof pl)) == 0 &&
         pil_link_wait(&l, LINK_MSG_COMMAND, 3000, &f) == 0 && link_unpack_command(&rr, f.payload, f.len) == 0;
    check(ok && rr.id == (LINK_CMD_SET_LOOP_RATE | 0x80u) && (int32_t)rr.arg == -1, "loop rate 3 kHz refused (%d)",
          ok ? (int)(int32_t)rr.arg : 0);
    c.arg = 2000;
    ok = pil_link_send(&l, LINK_MSG_COMMAND, pl, link_pack_command(&c, pl, sizeof pl)) == 0 &&
         pil_link_wait(&l, LINK_MSG_COMMAND, 8000, &f) == 0 && link_unpack_command(&rr, f.payload, f.len) == 0;
    check(ok && (int32_t)rr.arg == -5, "loop rate 2 kHz with no airframe stored: refused, nothing to keep it with (%d)",
          ok ? (int)(int32_t)rr.arg : 0);
    ok = ok && status(&l, &a) == 0;
    check(ok && a.mode == LINK_LOOP_STANDALONE && a.rate_hz == 1000 && a.af_source == LINK_AF_BUILT_IN,
          "and the loop is back on its built-in airframe at 1 kHz");
    ok = upload(&l, af_path) == 0 && status(&l, &a) == 0;
    check(ok && a.mode == LINK_LOOP_STANDALONE && a.af_source == LINK_AF_STORED && !strcmp(a.airframe, "hexa_x") &&
              a.rate_hz == 1000,
          "an upload is flown at once: stored hexa_x at 1 kHz ('%s', source %d)", ok ? a.airframe : "", ok ? a.af_source : -1);
    ok = pil_link_send(&l, LINK_MSG_COMMAND, pl, link_pack_command(&c, pl, sizeof pl)) == 0 &&
         pil_link_wait(&l, LINK_MSG_COMMAND, 8000, &f) == 0 && link_unpack_command(&rr, f.payload, f.len) == 0;
    check(ok && rr.arg == 0, "loop rate 2 kHz stored (%d)", ok ? (int)(int32_t)rr.arg : 0);
    ok = ok && status(&l, &a) == 0;
    check(ok && a.mode == LINK_LOOP_STANDALONE && a.rate_hz == 2000 && a.af_source == LINK_AF_STORED,
          "the loop runs at 2 kHz on the stored airframe (%u Hz)", ok ? a.rate_hz : 0);

    link_hitl_ready_t r;
    ok = hitl_start(&l, 3000, 0, &r) == 0;
    check(ok && r.rc == LINK_HITL_ERR_RATE, "HITL at 3 kHz refused (%d)", ok ? r.rc : 0);
    ok = hitl_start(&l, 1000, 0, &r) == 0;
    check(ok && r.rc == LINK_FC_OK && r.fc_ok && r.rate_hz == 1000 && r.n_rotors == 6,
          "HITL on the board's own (stored) airframe at 1 kHz (rc %d)", ok ? r.rc : 0);
    check(ok && r.esc_driven == 0, "without the ESC flag its outputs are held disarmed");
    check(ok && r.imu_rot[0] == -1 && r.imu_rot[4] == -1 && r.imu_rot[8] == 1, "it reports its IMU mounting (yaw 180)");
    ok = status(&l, &a) == 0;
    check(ok && a.mode == LINK_LOOP_HITL && a.af_source == LINK_AF_STORED, "the loop is in HITL (mode %d)",
          ok ? a.mode : -1);
    fc_output_t o;
    uint32_t step = 0, cyc = 0;
    memset(&o, 0, sizeof o);
    ok = send_sample(&l, 41) == 0 && pil_link_wait(&l, LINK_MSG_FC_OUTPUT, 3000, &f) == 0 &&
         link_unpack_fc_output(&step, &cyc, &o, f.payload, f.len) == 0;
    int zero = ok && o.n_rotors == 6;
    for (int i = 0; zero && i < 6; i++) zero = o.duty[i] == 0.0f && o.dshot_value[i] == 0;
    check(ok && step == 41 && zero, "a sample is answered by its period's output, disarmed (step %u)", step);
    sleep_ms(1500);
    ok = status(&l, &a) == 0;
    check(ok && a.mode == LINK_LOOP_IDLE, "silence past the HITL timeout ends HITL (mode %d)", ok ? a.mode : -1);
    link_fc_ready_t fr;
    ok = send_sample(&l, 42) == 0 && pil_link_wait(&l, LINK_MSG_FC_READY, 3000, &f) == 0 &&
         link_unpack_fc_ready(&fr, f.payload, f.len) == 0;
    check(ok && fr.rc == LINK_FC_ERR_NOT_READY, "a sample after it is refused (%d)", ok ? fr.rc : 0);
    send_cmd(&l, 1);
    ok = status(&l, &b) == 0;
    check(ok && b.mode == LINK_LOOP_IDLE && b.fs_state == 0, "a command frame outside the standalone loop changes nothing");
    pil_link_stop(&l);
    printf("%d passed, %d failed\n", passed, failed);
    return failed ? 1 : 0;
}
