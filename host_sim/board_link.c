/* host_sim/board_link.c - request/answer exchanges with a board on a serial port (see board_link.h). */
#include "host_sim/board_link.h"

#include <stdio.h>
#include <string.h>

#include "host_sim/serial_port.h"

int board_link_open(board_link_t *b, const char *spec)
{
    memset(b, 0, sizeof *b);
    pil_link_init(&b->link);
    b->timeout_ms = BOARD_LINK_TIMEOUT_MS;
    int fd = serial_open_spec(spec, b->why, sizeof b->why);
    if (fd < 0) return -1;
    b->link.rfd = b->link.wfd = fd;  /* pil_link_stop closes it once (rfd == wfd) */
    return 0;
}

void board_link_close(board_link_t *b)
{
    pil_link_stop(&b->link);
}

/* A HELLO: the board (re)booted. Before any answer that is its boot greeting
 * (checked for the protocol); after one, a reset in the middle. */
static int on_hello(board_link_t *b, const pil_frame_t *f)
{
    link_hello_t h;
    if (f->len >= 37 && f->payload[36] != LINK_PROTOCOL_VERSION) {  /* version: after board[16], mcu[16], cpu_hz */
        snprintf(b->why, sizeof b->why, "the board speaks link protocol %u, this host %u: flash the matching image",
                 f->payload[36], LINK_PROTOCOL_VERSION);
        return -1;
    }
    if (link_unpack_hello(&h, f->payload, f->len) != LINK_OK) return 0;
    if (b->answered) {
        snprintf(b->why, sizeof b->why, "the board reset in the middle of the exchange (a HELLO from %s arrived)",
                 h.board);
        return -1;
    }
    return 0;
}

int board_link_request(board_link_t *b, uint8_t type, const uint8_t *payload, int len, uint8_t want,
                       pil_frame_t *out)
{
    b->timed_out = 0;
    if (pil_link_send(&b->link, type, payload, len)) {
        snprintf(b->why, sizeof b->why, "write to the serial port failed (device gone?)");
        return -1;
    }
    double deadline = pil_wall_s() + b->timeout_ms / 1000.0;
    for (;;) {
        int left = (int)((deadline - pil_wall_s()) * 1000.0);
        if (left <= 0 || pil_link_wait(&b->link, 0, left, out)) {
            if (b->link.why[0]) snprintf(b->why, sizeof b->why, "%s", b->link.why);
            else b->timed_out = 1, snprintf(b->why, sizeof b->why, "no answer from an anyrotor board within %d ms "
                          "(wrong port or baud, or not an anyrotor image?)", b->timeout_ms);
            return -1;
        }
        if (out->type == LINK_MSG_HELLO) {
            if (on_hello(b, out)) return -1;
            continue;
        }
        if (out->type == want) {
            b->answered = 1;
            return 0;
        }
    }
}

int board_link_status(board_link_t *b, link_status_t *st)
{
    pil_frame_t f;
    int rc = -1;
    for (int attempt = 0; attempt < 2 && rc; attempt++) {
        rc = board_link_request(b, LINK_MSG_STATUS_REQ, f.payload, 0, LINK_MSG_STATUS, &f);
        if (rc && !b->timed_out) break;  /* a reset or mismatch: no second try */
    }
    if (rc) return -1;
    if (f.len < 1 || f.payload[0] != LINK_PROTOCOL_VERSION) {
        snprintf(b->why, sizeof b->why, "the board speaks link protocol %u, this host %u: flash the matching image",
                 f.len ? f.payload[0] : 0u, LINK_PROTOCOL_VERSION);
        return -1;
    }
    if (link_unpack_status(st, f.payload, f.len) != LINK_OK) {
        snprintf(b->why, sizeof b->why, "the board's STATUS frame does not unpack (%u bytes)", f.len);
        return -1;
    }
    return 0;
}
