/* host_sim/pil_link.h - the target image in QEMU and the framed link to it,
 * for processor-in-the-loop runs (`anyrotor pil`, `anyrotor bench --board`).
 *
 * pil_link_start boots build/<board>/anyrotor.elf in qemu-system-arm -M
 * <machine> under `timeout -s KILL`, in its own process group; the link is
 * ARM semihosting on two FIFOs in a temporary directory (fast, ~10^4
 * exchanges/s; the target's read blocks until a byte comes) or USART1 on a
 * Unix socket (~10^2/s). Frames are firmware/link_frame.h's; LOG frames from
 * the target are printed on stderr, a FAULT frame ends the wait with the PC in
 * why. pil_link_stop ends QEMU and removes the directory. */
#ifndef HOST_SIM_PIL_LINK_H
#define HOST_SIM_PIL_LINK_H

#include <stddef.h>
#include <stdint.h>
#include <sys/types.h>

#include "firmware/link_frame.h"

#define PIL_LINK_BOOT_TIMEOUT_MS 10000

typedef struct {
    pid_t qemu_pgid;
    int wfd, rfd;                       /* host -> target, target -> host */
    char dir[64], sock[128], fifo_in[128], fifo_out[128];
    link_decoder_t dec;                 /* the host's receive side */
    uint16_t tx_seq;
    uint8_t rbuf[8192];
    size_t rhave, rpos;
    uint32_t n_log;                     /* LOG frames seen */
    char why[160];                      /* what went wrong, for the message */
    char serial_mav[160];               /* QEMU chardev of the image's MAVLink USART (its second
                                         * -serial, USART2: hal/boards/netduino*.h), "" = null;
                                         * e.g. "udp:127.0.0.1:14550" bridges it to a ground station */
} pil_link_t;

typedef struct {
    uint8_t type, len;
    uint16_t seq;
    uint8_t payload[LINK_MAX_PAYLOAD];
} pil_frame_t;

double pil_wall_s(void);                /* monotonic wall clock, s */
void pil_link_init(pil_link_t *p);
/* icount < 0: QEMU's own clock; else -icount shift=icount. log_path takes QEMU's output. */
int pil_link_start(pil_link_t *p, const char *machine, const char *elf, int semihost, int icount,
                   const char *log_path, int timeout_s);
void pil_link_stop(pil_link_t *p);
/* One frame of type with payload[0..len) (len < 0: a failed pack, refused); 0 or -1. */
int pil_link_send(pil_link_t *p, uint8_t type, const uint8_t *payload, int len);
int pil_link_send_raw(pil_link_t *p, const uint8_t *bytes, size_t n);
/* Next frame of type want (0: any) within timeout_ms: 0, or -1 (timeout, EOF, a FAULT frame
 * unless want is LINK_MSG_FAULT). */
int pil_link_wait(pil_link_t *p, uint8_t want, int timeout_ms, pil_frame_t *out);
/* The target's HELLO after boot, and its protocol version checked: 0 or -1 (why says). */
int pil_link_hello(pil_link_t *p, link_hello_t *hello);

#endif
