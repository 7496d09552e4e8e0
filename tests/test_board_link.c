/* tests/test_board_link.c - the host's side of `status` / `upload` on a serial port
 * (host_sim/board_link.c, cmd_status.c, cmd_upload.c) against a fake board on a pty.
 *
 * A child process holds the pty's master and plays a board that is silent,
 * speaks an older link protocol (in its HELLO or its STATUS), or resets in
 * the middle (a boot HELLO where an answer was due). The host must say so
 * and exit 5; a good exchange exits 0. Frames are built here from the layout
 * in link_frame.h (HELLO: board[16] mcu[16] u32 cpu_hz u8 version ...;
 * STATUS: u8 version first, 124 B). */
#define _GNU_SOURCE
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdint.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "firmware/link_frame.h"
#include "host_sim/board_link.h"
#include "host_sim/commands.h"
#include "tests/harness.h"

enum { FAKE_SILENT, FAKE_OLD_HELLO, FAKE_OLD_STATUS, FAKE_GOOD, FAKE_RESET_AFTER_STATUS };

static void fake_send(int m, uint8_t type, const uint8_t *p, size_t n, uint16_t seq)
{
    uint8_t w[LINK_MAX_WIRE];
    size_t k = link_frame_encode(w, sizeof w, type, seq, p, n);
    if (write(m, w, k) != (ssize_t)k) _exit(3);
}

static void hello(int m, uint8_t version)
{
    uint8_t p[44];
    memset(p, 0, sizeof p);
    memcpy(p, "fakeboard", 9);
    memcpy(p + 16, "STM32F405", 9);
    p[32] = 0x00; p[33] = 0x75; p[34] = 0x03; p[35] = 0x0A;  /* 168 MHz = 0x0A037500 */
    p[36] = version;
    p[37] = 6;
    fake_send(m, LINK_MSG_HELLO, p, sizeof p, 0);
}

static void status(int m, uint8_t version)
{
    uint8_t p[124];
    memset(p, 0, sizeof p);
    p[0] = version;
    memcpy(p + 1, "fakeboard", 9);
    memcpy(p + 17, "STM32F405", 9);
    memcpy(p + 33, "9.9.9", 5);
    memcpy(p + 57, "quad_x", 6);
    const uint8_t nan_bits[4] = {0, 0, 0xC0, 0x7F};
    memcpy(p + 110, nan_bits, 4);  /* battery_v: no data */
    memcpy(p + 114, nan_bits, 4);  /* current_a */
    fake_send(m, LINK_MSG_STATUS, p, sizeof p, 1);
}

static void fake_board(int m, int mode)
{
    link_decoder_t d;
    link_decoder_init(&d);
    int requests = 0;
    int idle_ms = 0;
    for (;;) {
        uint8_t b[256];
        struct pollfd pf = {m, POLLIN, 0};
        if (idle_ms >= 5000 || poll(&pf, 1, 5000) <= 0) _exit(0);
        /* between two host sessions no slave is open: the master reads EIO
         * (POLLHUP). The board stays: wait for the next session to open it. */
        ssize_t n = (pf.revents & POLLIN) ? read(m, b, sizeof b) : -1;
        if (n <= 0) {
            struct timespec ts = {0, 2000000L};
            nanosleep(&ts, NULL);
            idle_ms += 2;
            continue;
        }
        idle_ms = 0;
        for (ssize_t i = 0; i < n; i++) {
            link_frame_t f;
            if (!link_decoder_feed(&d, b[i], &f)) continue;
            requests++;
            if (mode == FAKE_SILENT) continue;
            if (mode == FAKE_OLD_HELLO) hello(m, 3);
            if (mode == FAKE_OLD_STATUS) status(m, 3);
            if (mode == FAKE_GOOD || (mode == FAKE_RESET_AFTER_STATUS && requests == 1)) {
                hello(m, LINK_PROTOCOL_VERSION);  /* a boot greeting before the answer is fine */
                status(m, LINK_PROTOCOL_VERSION);
            } else if (mode == FAKE_RESET_AFTER_STATUS) {
                hello(m, LINK_PROTOCOL_VERSION);  /* rebooted: no answer, a HELLO */
            }
        }
    }
}

static pid_t start_fake(int mode, char *slave, size_t cap)
{
    int m = posix_openpt(O_RDWR | O_NOCTTY);
    if (m < 0 || grantpt(m) || unlockpt(m)) return -1;
    snprintf(slave, cap, "%s", ptsname(m));
    pid_t pid = fork();
    if (pid == 0) fake_board(m, mode);
    close(m);
    return pid;
}

static void stop_fake(pid_t pid)
{
    kill(pid, SIGKILL);
    waitpid(pid, NULL, 0);
}

static int run_cmd(int (*cmd)(int, char **), const char *a0, const char *a1, const char *a2, const char *a3)
{
    char *argv[5] = {(char *)a0, (char *)a1, (char *)a2, (char *)a3, NULL};
    int argc = a2 ? (a3 ? 4 : 3) : 2;
    fflush(stdout);
    return cmd(argc, argv);
}

TEST(good_board)
{
    char slave[128];
    pid_t pid = start_fake(FAKE_GOOD, slave, sizeof slave);
    board_link_t b;
    link_status_t st;
    CHECK(board_link_open(&b, slave) == 0, "%s", b.why);
    CHECK(board_link_status(&b, &st) == 0, "%s", b.why);
    CHECK(strcmp(st.board, "fakeboard") == 0 && strcmp(st.af_name, "quad_x") == 0 && isnan(st.battery_v));
    board_link_close(&b);
    CHECK(run_cmd(cmd_status, "--port", slave, NULL, NULL) == 0, "status exits 0");
    stop_fake(pid);
}

TEST(silent_port_is_not_an_anyrotor_board)
{
    char slave[128];
    pid_t pid = start_fake(FAKE_SILENT, slave, sizeof slave);
    board_link_t b;
    link_status_t st;
    CHECK(board_link_open(&b, slave) == 0);
    CHECK(board_link_status(&b, &st) == -1 && strstr(b.why, "no answer from an anyrotor board"), "%s", b.why);
    board_link_close(&b);
    stop_fake(pid);
}

TEST(protocol_mismatch_in_hello_or_status)
{
    char slave[128];
    pid_t pid = start_fake(FAKE_OLD_HELLO, slave, sizeof slave);
    board_link_t b;
    link_status_t st;
    CHECK(board_link_open(&b, slave) == 0);
    CHECK(board_link_status(&b, &st) == -1 && strstr(b.why, "link protocol 3, this host 4"), "%s", b.why);
    board_link_close(&b);
    CHECK(run_cmd(cmd_status, "--port", slave, NULL, NULL) == BOARD_EXIT_LINK, "status exits 5");
    stop_fake(pid);
    pid = start_fake(FAKE_OLD_STATUS, slave, sizeof slave);
    CHECK(board_link_open(&b, slave) == 0);
    CHECK(board_link_status(&b, &st) == -1 && strstr(b.why, "link protocol 3, this host 4"), "%s", b.why);
    board_link_close(&b);
    stop_fake(pid);
}

TEST(reset_mid_exchange)
{
    char slave[128];
    pid_t pid = start_fake(FAKE_RESET_AFTER_STATUS, slave, sizeof slave);
    CHECK(run_cmd(cmd_upload, "--port", slave, "--airframe", "firmware/airframes/quad_x.af") == BOARD_EXIT_LINK,
          "upload exits 5");
    stop_fake(pid);
    pid = start_fake(FAKE_RESET_AFTER_STATUS, slave, sizeof slave);
    board_link_t b;
    link_status_t st;
    pil_frame_t f;
    uint8_t pl[8] = {0};
    CHECK(board_link_open(&b, slave) == 0 && board_link_status(&b, &st) == 0, "%s", b.why);
    CHECK(board_link_request(&b, LINK_MSG_STATUS_REQ, pl, 0, LINK_MSG_STATUS, &f) == -1 &&
          strstr(b.why, "reset in the middle"), "%s", b.why);
    board_link_close(&b);
    stop_fake(pid);
}

TEST(missing_device_and_usage)
{
    CHECK(run_cmd(cmd_status, "--port", "/dev/ttyACM-not-here", NULL, NULL) == BOARD_EXIT_LINK);
    CHECK(run_cmd(cmd_upload, "--port", "/dev/ttyACM-not-here", "--airframe", "firmware/airframes/quad_x.af") ==
          BOARD_EXIT_LINK);
    CHECK(run_cmd(cmd_upload, "--port", "/dev/ttyACM-not-here", "--airframe", "/nonexistent.af") ==
          BOARD_EXIT_REFUSED, "an unreadable file is the file's fault, found before the port");
    char *argv[2] = {(char *)"--bogus", NULL};
    CHECK(cmd_status(1, argv) == BOARD_EXIT_USAGE);
}

int main(void)
{
    signal(SIGPIPE, SIG_IGN);
    RUN(good_board);
    RUN(silent_port_is_not_an_anyrotor_board);
    RUN(protocol_mismatch_in_hello_or_status);
    RUN(reset_mid_exchange);
    RUN(missing_device_and_usage);
    TEST_MAIN_END();
}
