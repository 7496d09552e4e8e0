/* hal/stm32f4/link_semihost.h - the PIL link over ARM semihosting file I/O (emulated boards only).
 *
 * QEMU started with -semihosting-config enable=on,target=native carries out
 * the semihosting calls of the guest (BKPT 0xAB, ARM "Semihosting for
 * AArch32 and AArch64" v2: r0 = operation, r1 = parameter block, result in
 * r0) on the host: SYS_OPEN (0x01) opens a host path relative to QEMU's
 * working directory, SYS_READ (0x06) and SYS_WRITE (0x05) move a whole block
 * per call and return the count NOT transferred. The host (tests/pil/pil_host.c)
 * makes two FIFOs there, host-to-target and target-to-host; a block call
 * costs a few microseconds, where QEMU's USART model delivers one received
 * byte per main-loop pass (~50-100 us): this is what makes a 1 kHz lockstep
 * PIL run faster than real time.
 *
 * Reads block until at least one byte is there (a FIFO read): fine for
 * lockstep, where the host always speaks next; a read that finds the host's
 * end closed returns 0 bytes. Without semihosting in QEMU (or on hardware
 * with no debugger) BKPT escalates to HardFault; fault.c resumes such a
 * probe with r0 = -1, so stm32_link_sh_open() fails and the USART stays the
 * link. The board file names the two paths (board_cfg_t link_sh_in/out). */
#ifndef HAL_STM32F4_LINK_SEMIHOST_H
#define HAL_STM32F4_LINK_SEMIHOST_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define SH_SYS_OPEN 0x01u
#define SH_SYS_CLOSE 0x02u
#define SH_SYS_WRITE 0x05u
#define SH_SYS_READ 0x06u
#define SH_MODE_RB 1u          /* fopen "rb" */
#define SH_MODE_WB 5u          /* fopen "wb" (a FIFO is not truncated) */
#define SH_BKPT_INSN 0xBEABu   /* Thumb BKPT 0xAB */

typedef struct {
    int32_t fd_in, fd_out;     /* host handles, -1 = closed */
    bool ok;                   /* both open: this is the link */
    uint32_t calls;            /* semihosting calls made (cost accounting) */
} stm32_link_sh_t;

/* Open path_in for reading and path_out for writing; false (and ok false) if
 * semihosting is absent or a path does not open. */
bool stm32_link_sh_open(stm32_link_sh_t *l, const char *path_in, const char *path_out);
/* Up to max bytes from the host (waits for at least one); 0 if closed or not ok. */
size_t stm32_link_sh_read(stm32_link_sh_t *l, uint8_t *buf, size_t max);
/* Write n bytes; returns how many the host took. */
size_t stm32_link_sh_write(stm32_link_sh_t *l, const uint8_t *buf, size_t n);

#endif
