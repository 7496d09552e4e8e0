/* host_sim/serial_port.c - open DEV[:BAUD] raw 8N1 with termios (see serial_port.h). */
#define _GNU_SOURCE
#include "host_sim/serial_port.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <unistd.h>

typedef struct {
    int baud;
    speed_t code;
} baud_t;

static const baud_t kBauds[] = {
    {9600, B9600},       {19200, B19200},     {38400, B38400},     {57600, B57600},
    {115200, B115200},   {230400, B230400},   {460800, B460800},   {500000, B500000},
    {576000, B576000},   {921600, B921600},   {1000000, B1000000}, {1152000, B1152000},
    {1500000, B1500000}, {2000000, B2000000},
};

static int baud_code(int baud, speed_t *code)
{
    for (size_t i = 0; i < sizeof kBauds / sizeof kBauds[0]; i++)
        if (kBauds[i].baud == baud) {
            *code = kBauds[i].code;
            return 0;
        }
    return -1;
}

int serial_parse_spec(const char *spec, char *dev, size_t cap, int *baud, char *why, size_t why_cap)
{
    *baud = SERIAL_DEFAULT_BAUD;
    if (!spec || !*spec) {
        snprintf(why, why_cap, "no serial device given (--port DEV[:BAUD])");
        return -1;
    }
    const char *colon = strrchr(spec, ':');
    size_t n = colon ? (size_t)(colon - spec) : strlen(spec);
    if (n == 0 || n >= cap) {
        snprintf(why, why_cap, "bad serial device '%s' (--port DEV[:BAUD])", spec);
        return -1;
    }
    memcpy(dev, spec, n);
    dev[n] = 0;
    if (colon) {
        char *end = NULL;
        errno = 0;
        long b = strtol(colon + 1, &end, 10);
        speed_t code;
        if (colon[1] == 0 || *end || errno || b <= 0 || b > 4000000 || baud_code((int)b, &code)) {
            snprintf(why, why_cap, "baud '%s' not supported (115200, 230400, 460800, 921600, 1000000, 1500000, "
                     "2000000, ...)", colon + 1);
            return -1;
        }
        *baud = (int)b;
    }
    return 0;
}

int serial_open(const char *dev, int baud, char *why, size_t why_cap)
{
    speed_t code;
    if (baud_code(baud, &code)) {
        snprintf(why, why_cap, "baud %d not supported", baud);
        return -1;
    }
    int fd = open(dev, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        int e = errno;
        if (e == ENOENT) snprintf(why, why_cap, "%s: no such device (is the board plugged in?)", dev);
        else if (e == EACCES) snprintf(why, why_cap, "%s: permission denied (add yourself to the dialout group)", dev);
        else snprintf(why, why_cap, "%s: %s", dev, strerror(e));
        return -1;
    }
    if (!isatty(fd)) {
        snprintf(why, why_cap, "%s: not a serial port (tty)", dev);
        close(fd);
        return -1;
    }
    struct termios t;
    if (tcgetattr(fd, &t)) {
        snprintf(why, why_cap, "%s: tcgetattr: %s", dev, strerror(errno));
        close(fd);
        return -1;
    }
    cfmakeraw(&t);                                   /* no echo, no line editing, no translation, 8 bits */
    t.c_cflag &= ~(tcflag_t)(PARENB | CSTOPB | CSIZE | CRTSCTS);
    t.c_cflag |= CS8 | CLOCAL | CREAD;               /* 8N1, ignore modem lines */
    t.c_iflag &= ~(tcflag_t)(IXON | IXOFF | IXANY);  /* no XON/XOFF: the link is binary */
    t.c_cc[VMIN] = 0;
    t.c_cc[VTIME] = 0;                               /* non-blocking: the caller polls */
    if (cfsetispeed(&t, code) || cfsetospeed(&t, code) || tcsetattr(fd, TCSANOW, &t)) {
        snprintf(why, why_cap, "%s: cannot set %d baud raw 8N1: %s", dev, baud, strerror(errno));
        close(fd);
        return -1;
    }
    tcflush(fd, TCIOFLUSH);                          /* nothing stale from before we opened it */
    return fd;
}

int serial_open_spec(const char *spec, char *why, size_t why_cap)
{
    char dev[256];
    int baud;
    if (serial_parse_spec(spec, dev, sizeof dev, &baud, why, why_cap)) return -1;
    return serial_open(dev, baud, why, why_cap);
}

void serial_close(int fd)
{
    if (fd >= 0) close(fd);
}
