/* host_sim/board_link.h - the framed link to a board on a serial port
 * (anyrotor status, upload; the transport of bench --port and hitl --port).
 *
 * The link state is pil_link_t (host_sim/pil_link.h) with both fds on the
 * serial port and no QEMU behind it, so pil_link_send / pil_link_wait work
 * unchanged. Every exchange is request -> answer with a timeout; a HELLO
 * seen after the first answer means the board reset in the middle. */
#ifndef HOST_SIM_BOARD_LINK_H
#define HOST_SIM_BOARD_LINK_H

#include <stddef.h>

#include "firmware/link_frame.h"
#include "host_sim/pil_link.h"

#define BOARD_LINK_TIMEOUT_MS 1500   /* per answer; a reply comes within a few ms on a live board */
#define BOARD_LINK_SAVE_TIMEOUT_MS 6000 /* a store commit: a 128 KB flash sector erases in 1-2 s (RM0090 /
                                         * DS8626: 2 s max at x32), interrupts off meanwhile */

/* Exit codes of the commands on a serial port (README "A real board over a serial port"). */
enum {
    BOARD_EXIT_OK = 0,
    BOARD_EXIT_REFUSED = 1,     /* the airframe file: unreadable, or refused by the board */
    BOARD_EXIT_USAGE = 2,
    BOARD_EXIT_LINK = 5         /* no device, no anyrotor answer, protocol mismatch, reset mid-exchange */
};

typedef struct {
    pil_link_t link;
    int answered;               /* an answer came: from now on a HELLO means a reset */
    int timed_out;              /* the last request failed by silence alone */
    int timeout_ms;             /* per answer: BOARD_LINK_TIMEOUT_MS unless the caller sets it */
    char why[200];
} board_link_t;

/* Open DEV[:BAUD]: 0, or -1 with why. */
int board_link_open(board_link_t *b, const char *spec);
void board_link_close(board_link_t *b);
/* STATUS_REQ -> STATUS (tried twice: a board that was booting may miss the first): 0 or -1 with why. */
int board_link_status(board_link_t *b, link_status_t *st);
/* Send a frame and wait for an answer of type want: 0, or -1 with why
 * (timeout, board reset, a protocol mismatch in a HELLO). */
int board_link_request(board_link_t *b, uint8_t type, const uint8_t *payload, int len, uint8_t want,
                       pil_frame_t *out);

#endif
