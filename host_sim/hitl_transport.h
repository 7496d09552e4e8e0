/* host_sim/hitl_transport.h - how `anyrotor hitl` reaches the board: a framed
 * link (firmware/link_frame.h) behind two calls, so the same runner drives the
 * image in QEMU (pil_link.h: semihosting FIFOs or USART1 on a socket) or a real
 * board on a serial port (the serial-port transport, `--port DEV[:BAUD]`).
 * A transport fills the struct; the runner never looks behind ctx. */
#ifndef HOST_SIM_HITL_TRANSPORT_H
#define HOST_SIM_HITL_TRANSPORT_H

#include <stdint.h>

#include "host_sim/board_link.h"
#include "host_sim/pil_link.h"

typedef struct {
    void *ctx;
    const char *name;        /* for the summary: "semihosting", "USART1", "/dev/ttyUSB0 460800 Bd" */
    int emulated;            /* QEMU: the ESC outputs drive nothing, HITL may drive them */
    /* one frame (len < 0: a failed pack, refused): 0 or -1 */
    int (*send)(void *ctx, uint8_t type, const uint8_t *payload, int len);
    /* the next frame of type want (0: any) within timeout_ms: 0 or -1 */
    int (*wait)(void *ctx, uint8_t want, int timeout_ms, pil_frame_t *out);
    /* what went wrong last, "" if nothing */
    const char *(*why)(void *ctx);
    void (*close)(void *ctx);
} hitl_transport_t;

/* QEMU -M board with the image elf (pil_link_start's arguments); 0, or -1 with
 * the reason on stderr. t->close stops QEMU. */
int hitl_transport_qemu(hitl_transport_t *t, pil_link_t *link, const char *board, const char *elf, int semihost,
                        int icount, const char *qemu_log, int timeout_s, const char *mavlink);
/* mavlink: QEMU chardev for the image's MAVLink USART (pil_link_t.serial_mav), NULL = none */

/* A real board on a serial port DEV[:BAUD] (host_sim/board_link.h, termios raw);
 * 0, or -1 with the reason on stderr. t->close closes the port. */
int hitl_transport_serial(hitl_transport_t *t, board_link_t *b, const char *spec);

#endif
