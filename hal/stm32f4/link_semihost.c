/* hal/stm32f4/link_semihost.c - PIL link over semihosting SYS_OPEN/SYS_READ/SYS_WRITE (see the header). */
#include "hal/stm32f4/link_semihost.h"


/* The call itself; the host test replaces it with a fake (SEMIHOST_CALL). */
#ifndef SEMIHOST_CALL
static int32_t semihost_call(uint32_t op, uintptr_t *block)
{
    register uint32_t r0 __asm__("r0") = op;
    register uintptr_t *r1 __asm__("r1") = block;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return (int32_t)r0;
}
#define SEMIHOST_CALL semihost_call
#endif

/* Parameter blocks are arrays of register-size fields (32 bits on AArch32). */
static uintptr_t field_of(const void *p)
{
    return (uintptr_t)p;
}

/* Own loop, not newlib's strlen (its 64-byte-aligned assembly pads the image). */
static size_t path_len(const char *p)
{
    size_t n = 0;
    while (p[n] && n < 255u) n++;
    return n;
}

static int32_t sh_open(stm32_link_sh_t *l, const char *path, uint32_t mode)
{
    uintptr_t block[3] = {field_of(path), mode, path_len(path)};
    l->calls++;
    return SEMIHOST_CALL(SH_SYS_OPEN, block);
}

static void sh_close(stm32_link_sh_t *l, int32_t fd)
{
    uintptr_t block[1] = {(uintptr_t)(uint32_t)fd};
    l->calls++;
    (void)SEMIHOST_CALL(SH_SYS_CLOSE, block);
}

bool stm32_link_sh_open(stm32_link_sh_t *l, const char *path_in, const char *path_out)
{
    l->fd_in = l->fd_out = -1;
    l->ok = false;
    l->calls = 0;
    if (!path_in || !path_out) return false;
    l->fd_in = sh_open(l, path_in, SH_MODE_RB);   /* fails cleanly (-1) when the FIFO is not there */
    if (l->fd_in < 0) {
        l->fd_in = -1;
        return false;
    }
    l->fd_out = sh_open(l, path_out, SH_MODE_WB);
    if (l->fd_out < 0) {
        sh_close(l, l->fd_in);
        l->fd_in = l->fd_out = -1;
        return false;
    }
    l->ok = true;
    return true;
}

/* SYS_READ / SYS_WRITE of n bytes at buf on fd: the bytes moved (the call
 * returns how many it did NOT move) */
static size_t sh_transfer(stm32_link_sh_t *l, uint32_t op, int32_t fd, const void *buf, size_t n)
{
    if (!l->ok || !buf || n == 0) return 0;
    uintptr_t block[3] = {(uintptr_t)(uint32_t)fd, field_of(buf), n};
    l->calls++;
    int32_t left = SEMIHOST_CALL(op, block);
    if (left < 0 || (uint32_t)left > n) return 0;
    return n - (size_t)left;
}

size_t stm32_link_sh_read(stm32_link_sh_t *l, uint8_t *buf, size_t max)
{
    return sh_transfer(l, SH_SYS_READ, l->fd_in, buf, max);
}

size_t stm32_link_sh_write(stm32_link_sh_t *l, const uint8_t *buf, size_t n)
{
    return sh_transfer(l, SH_SYS_WRITE, l->fd_out, buf, n);
}
