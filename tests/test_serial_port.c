/* tests/test_serial_port.c - host_sim/serial_port.c through a pseudo-terminal.
 *
 * The pty's slave is opened by path with serial_open, the code that opens
 * /dev/ttyACM0 on a bench; the test holds the master. Truths from POSIX
 * termios: raw 8N1 means CS8 without PARENB/CSTOPB, no CRTSCTS, no
 * IXON/IXOFF (0x11/0x13 are data), no ICANON/ECHO/ISIG, no OPOST and no
 * ICRNL/INLCR (0x0D/0x0A pass unchanged); every byte 0x00-0xFF must cross
 * in both directions unchanged. Bauds: the termios constants (B921600 ...). */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdint.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include "host_sim/serial_port.h"
#include "tests/harness.h"

static int open_master(char *slave, size_t cap)
{
    int m = posix_openpt(O_RDWR | O_NOCTTY);
    if (m < 0 || grantpt(m) || unlockpt(m) || !ptsname(m)) return -1;
    snprintf(slave, cap, "%s", ptsname(m));
    return m;
}

/* read exactly n bytes from fd within 2 s */
static size_t read_n(int fd, uint8_t *buf, size_t n)
{
    size_t got = 0;
    for (int spins = 0; got < n && spins < 200; spins++) {
        struct pollfd p = {fd, POLLIN, 0};
        if (poll(&p, 1, 10) <= 0) continue;
        ssize_t r = read(fd, buf + got, n - got);
        if (r > 0) got += (size_t)r;
    }
    return got;
}

static void write_all(int fd, const uint8_t *b, size_t n)
{
    while (n) {
        ssize_t w = write(fd, b, n);
        if (w < 0 && errno == EAGAIN) { usleep(1000); continue; }
        if (w <= 0) return;
        b += w;
        n -= (size_t)w;
    }
}

TEST(spec_parsing)
{
    char dev[64], why[200];
    int baud = 0;
    CHECK(serial_parse_spec("/dev/ttyACM0", dev, sizeof dev, &baud, why, sizeof why) == 0);
    CHECK(strcmp(dev, "/dev/ttyACM0") == 0 && baud == 460800, "default baud is the board link's 460800, got %d", baud);
    const int good[] = {115200, 230400, 460800, 921600, 1000000, 1500000, 2000000};
    for (size_t i = 0; i < sizeof good / sizeof good[0]; i++) {
        char spec[64];
        snprintf(spec, sizeof spec, "/dev/ttyUSB1:%d", good[i]);
        CHECK(serial_parse_spec(spec, dev, sizeof dev, &baud, why, sizeof why) == 0 && baud == good[i] &&
              strcmp(dev, "/dev/ttyUSB1") == 0, "%s", spec);
    }
    const char *bad[] = {"/dev/ttyACM0:123", "/dev/ttyACM0:", "/dev/ttyACM0:115200x", ":115200", "",
                         "/dev/ttyACM0:-115200", "/dev/ttyACM0:4000001", "/dev/ttyACM0:3000000000"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
        CHECK(serial_parse_spec(bad[i], dev, sizeof dev, &baud, why, sizeof why) == -1 && why[0], "'%s' refused", bad[i]);
    CHECK(serial_parse_spec("/dev/x:123", dev, sizeof dev, &baud, why, sizeof why) == -1 && strstr(why, "not supported"),
          "the message names the baud: %s", why);
}

TEST(missing_device_and_not_a_tty)
{
    char why[200] = "";
    CHECK(serial_open("/dev/ttyACM-does-not-exist", 460800, why, sizeof why) == -1);
    CHECK(strstr(why, "no such device") != NULL, "%s", why);
    why[0] = 0;
    CHECK(serial_open("/dev/null", 460800, why, sizeof why) == -1);
    CHECK(strstr(why, "not a serial port") != NULL, "%s", why);
    why[0] = 0;
    CHECK(serial_open_spec("/dev/null:300", why, sizeof why) == -1 && strstr(why, "not supported"), "%s", why);
    if (geteuid() != 0) {  /* root ignores the mode bits */
        char path[] = "/tmp/anyrotor-serial-XXXXXX";
        int fd = mkstemp(path);
        if (fd >= 0) {
            close(fd);
            chmod(path, 0);
            why[0] = 0;
            CHECK(serial_open(path, 460800, why, sizeof why) == -1 && strstr(why, "dialout"), "%s", why);
            unlink(path);
        }
    }
}

TEST(pty_raw_8n1_at_the_baud_asked)
{
    char slave[128], why[200] = "";
    int m = open_master(slave, sizeof slave);
    CHECK(m >= 0, "a pty");
    if (m < 0) return;
    int fd = serial_open_spec(strcat(slave, ":921600"), why, sizeof why);
    CHECK(fd >= 0, "opened: %s", why);
    if (fd < 0) { close(m); return; }
    struct termios t;
    CHECK(tcgetattr(fd, &t) == 0);
    CHECK((t.c_cflag & CSIZE) == CS8 && !(t.c_cflag & (PARENB | CSTOPB | CRTSCTS)), "8N1, no RTS/CTS: cflag %o",
          (unsigned)t.c_cflag);
    CHECK((t.c_cflag & (CLOCAL | CREAD)) == (CLOCAL | CREAD), "receiver on, modem lines ignored");
    CHECK(!(t.c_iflag & (IXON | IXOFF | IXANY | ICRNL | INLCR | IGNCR | ISTRIP | BRKINT | PARMRK)), "iflag %o",
          (unsigned)t.c_iflag);
    CHECK(!(t.c_lflag & (ICANON | ECHO | ECHONL | ISIG | IEXTEN)), "no line discipline: lflag %o", (unsigned)t.c_lflag);
    CHECK(!(t.c_oflag & OPOST), "no output processing");
    CHECK(cfgetospeed(&t) == B921600 && cfgetispeed(&t) == B921600, "921600 baud");
    CHECK(fcntl(fd, F_GETFL) & O_NONBLOCK, "non-blocking");

    uint8_t all[512], back[512];
    for (int i = 0; i < 512; i++) all[i] = (uint8_t)(i * 7 + (i >> 8));  /* every byte value, twice, shuffled */
    write_all(m, all, sizeof all);
    size_t got = read_n(fd, back, sizeof back);
    CHECK(got == sizeof all && memcmp(all, back, sizeof all) == 0, "host <- board: %zu of 512 bytes unchanged", got);
    write_all(fd, all, sizeof all);
    memset(back, 0, sizeof back);
    got = read_n(m, back, sizeof back);
    CHECK(got == sizeof all && memcmp(all, back, sizeof all) == 0, "host -> board: %zu of 512 bytes unchanged", got);
    uint8_t one;
    CHECK(read(fd, &one, 1) <= 0, "nothing more: a read returns at once (VMIN 0, VTIME 0)");
    serial_close(fd);
    close(m);
}

TEST(input_flushed_at_open)
{
    char slave[128], why[200] = "";
    int m = open_master(slave, sizeof slave);
    if (m < 0) return;
    int fd0 = open(slave, O_RDWR | O_NOCTTY);  /* someone had it open: stale bytes queued */
    const uint8_t stale[4] = {1, 2, 3, 4};
    write_all(m, stale, sizeof stale);
    usleep(20000);
    int fd = serial_open(slave, 115200, why, sizeof why);
    CHECK(fd >= 0, "%s", why);
    uint8_t b[8];
    CHECK(read_n(fd, b, 1) == 0, "bytes from before the open are dropped");
    const uint8_t fresh = 0x5A;
    write_all(m, &fresh, 1);
    CHECK(read_n(fd, b, 1) == 1 && b[0] == 0x5A, "later bytes arrive");
    serial_close(fd);
    if (fd0 >= 0) close(fd0);
    close(m);
}

int main(void)
{
    RUN(spec_parsing);
    RUN(missing_device_and_not_a_tty);
    RUN(pty_raw_8n1_at_the_baud_asked);
    RUN(input_flushed_at_open);
    TEST_MAIN_END();
}
