/* host_sim/serial_port.h - a real serial port on the host: DEV[:BAUD], raw 8N1.
 *
 * The port `upload`, `status`, `bench --port` and `hitl --port` reach a board
 * through (a USB-serial adapter, the board's USB CDC port, a telemetry radio,
 * or a pty that QEMU put a USART on). termios raw mode: 8 data bits, no
 * parity, 1 stop bit, no flow control (neither RTS/CTS nor XON/XOFF), no
 * echo, no line editing, no CR/LF translation; reads are non-blocking and
 * the caller polls. Bauds: the standard termios ones from 9600 to 2000000
 * (115200, 230400, 460800, 500000, 576000, 921600, 1000000, 1152000,
 * 1500000, 2000000, ...). The default, 460800, is the board link's
 * (DESIGN.md section 6: USART3 on the Omnibus F4). */
#ifndef HOST_SIM_SERIAL_PORT_H
#define HOST_SIM_SERIAL_PORT_H

#include <stddef.h>

#define SERIAL_DEFAULT_BAUD 460800

/* Split "DEV[:BAUD]" into dev (cap bytes) and *baud (SERIAL_DEFAULT_BAUD when
 * absent). 0, or -1 with a message in why (bad syntax, a baud termios has no
 * constant for). */
int serial_parse_spec(const char *spec, char *dev, size_t cap, int *baud, char *why, size_t why_cap);

/* Open dev at baud, raw 8N1, input flushed. Returns the fd, or -1 with why
 * filled: "no such device", "permission denied (add yourself to the dialout
 * group)", "not a serial port (tty)", the baud refused. */
int serial_open(const char *dev, int baud, char *why, size_t why_cap);

/* serial_parse_spec then serial_open. */
int serial_open_spec(const char *spec, char *why, size_t why_cap);

void serial_close(int fd);

#endif
