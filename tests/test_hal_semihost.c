/* tests/test_hal_semihost.c - the semihosting link (hal/stm32f4/link_semihost.c) against a fake host.
 *
 * Truths from the ARM semihosting specification (v2, "Semihosting for AArch32
 * and AArch64"): SYS_OPEN = 0x01 takes {path, mode, strlen(path)} and returns
 * a handle or -1; mode 1 is fopen "rb", 5 is "wb"; SYS_CLOSE = 0x02 takes
 * {handle}; SYS_WRITE = 0x05 and SYS_READ = 0x06 take {handle, buffer, length}
 * and return the number of bytes NOT transferred (SYS_READ: length = end of
 * file). The fake records every call and plays a host whose input FIFO holds
 * a script of chunks. */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

typedef struct {
    uint32_t op;
    uintptr_t a[3];
    char path[32];
} call_t;
static call_t g_calls[64];
static unsigned g_ncalls;
static int32_t g_open_result[2];   /* what the next SYS_OPENs return */
static unsigned g_opens;
static uint8_t g_host_in[256];     /* bytes the host has queued for the target */
static size_t g_in_len, g_in_pos, g_chunk; /* the host delivers at most g_chunk per read */
static uint8_t g_host_out[256];
static size_t g_out_len, g_out_cap;        /* the host takes at most g_out_cap per write */
static int32_t g_force_result;             /* != 0: return this from READ/WRITE instead */

static int32_t fake_call(uint32_t op, uintptr_t *block)
{
    call_t *c = &g_calls[g_ncalls < 64 ? g_ncalls++ : 63];
    c->op = op;
    for (int i = 0; i < 3; i++) c->a[i] = op == 0x02 && i > 0 ? 0 : block[i];
    c->path[0] = 0;
    if (op == 0x01) {
        const char *p = (const char *)block[0];
        size_t n = block[2] < sizeof c->path - 1 ? block[2] : sizeof c->path - 1;
        memcpy(c->path, p, n);
        c->path[n] = 0;
        return g_open_result[g_opens++ & 1];
    }
    if (g_force_result) return g_force_result;
    if (op == 0x06) {
        size_t want = block[2], n = g_in_len - g_in_pos;
        if (n > g_chunk) n = g_chunk;
        if (n > want) n = want;
        memcpy((uint8_t *)block[1], g_host_in + g_in_pos, n);
        g_in_pos += n;
        return (int32_t)(want - n);
    }
    if (op == 0x05) {
        size_t n = block[2] < g_out_cap ? block[2] : g_out_cap;
        memcpy(g_host_out + g_out_len, (const uint8_t *)block[1], n);
        g_out_len += n;
        return (int32_t)(block[2] - n);
    }
    return 0;
}
#define SEMIHOST_CALL fake_call

#include "hal/stm32f4/link_semihost.c"
#include "tests/harness.h"

static void reset(int32_t fd_in, int32_t fd_out)
{
    memset(g_calls, 0, sizeof g_calls);
    g_ncalls = 0;
    g_open_result[0] = fd_in;
    g_open_result[1] = fd_out;
    g_opens = 0;
    g_in_len = g_in_pos = 0;
    g_chunk = 1000;
    g_out_len = 0;
    g_out_cap = 1000;
    g_force_result = 0;
}

TEST(open_both_paths)
{
    reset(3, 4);
    stm32_link_sh_t l;
    CHECK(stm32_link_sh_open(&l, "link.h2t", "link.t2h") && l.ok && l.fd_in == 3 && l.fd_out == 4, "open");
    CHECK(g_ncalls == 2, "two calls");
    CHECK(g_calls[0].op == 0x01 && strcmp(g_calls[0].path, "link.h2t") == 0 && g_calls[0].a[1] == 1 &&
              g_calls[0].a[2] == 8,
          "SYS_OPEN(\"link.h2t\", rb, 8)");
    CHECK(g_calls[1].op == 0x01 && strcmp(g_calls[1].path, "link.t2h") == 0 && g_calls[1].a[1] == 5 &&
              g_calls[1].a[2] == 8,
          "SYS_OPEN(\"link.t2h\", wb, 8)");
}

TEST(no_semihosting_means_no_link)
{
    reset(-1, 4);  /* the HardFault probe hands back -1 */
    stm32_link_sh_t l;
    CHECK(!stm32_link_sh_open(&l, "link.h2t", "link.t2h") && !l.ok && g_ncalls == 1, "first open fails: stop");
    uint8_t b[8];
    unsigned before = g_ncalls;
    CHECK(stm32_link_sh_read(&l, b, sizeof b) == 0 && stm32_link_sh_write(&l, b, 8) == 0 && g_ncalls == before,
          "no calls on a link that is not open");
    reset(3, -1);
    CHECK(!stm32_link_sh_open(&l, "a", "b") && !l.ok, "second open fails");
    CHECK(g_ncalls == 3 && g_calls[2].op == 0x02 && g_calls[2].a[0] == 3, "the first handle is closed again");
    CHECK(!stm32_link_sh_open(&l, NULL, "b") && !l.ok, "no path");
}

TEST(read_and_write_blocks)
{
    reset(3, 4);
    stm32_link_sh_t l;
    stm32_link_sh_open(&l, "i", "o");
    for (int i = 0; i < 100; i++) g_host_in[i] = (uint8_t)(i * 7);
    g_in_len = 100;
    g_chunk = 60;  /* a FIFO read returns what is there */
    uint8_t b[64];
    size_t n = stm32_link_sh_read(&l, b, sizeof b);
    CHECK(n == 60 && b[59] == (uint8_t)(59 * 7), "first read: 60 of 64 (%zu)", n);
    CHECK(g_calls[2].op == 0x06 && g_calls[2].a[0] == 3 && g_calls[2].a[1] == (uintptr_t)b && g_calls[2].a[2] == 64,
          "SYS_READ(fd 3, buf, 64)");
    n = stm32_link_sh_read(&l, b, sizeof b);
    CHECK(n == 40 && b[0] == (uint8_t)(60 * 7), "second read: the rest");
    CHECK(stm32_link_sh_read(&l, b, sizeof b) == 0, "end of file (host closed): 0");
    const uint8_t msg[5] = {0, 1, 2, 3, 0};
    CHECK(stm32_link_sh_write(&l, msg, 5) == 5 && g_out_len == 5 && memcmp(g_host_out, msg, 5) == 0, "write");
    CHECK(g_calls[5].op == 0x05 && g_calls[5].a[0] == 4 && g_calls[5].a[2] == 5, "SYS_WRITE(fd 4, buf, 5)");
    g_out_cap = 3;
    CHECK(stm32_link_sh_write(&l, msg, 5) == 3, "partial write reported");
    g_force_result = -1;
    CHECK(stm32_link_sh_read(&l, b, 8) == 0 && stm32_link_sh_write(&l, msg, 5) == 0, "error results read as nothing");
    g_force_result = 99;
    CHECK(stm32_link_sh_read(&l, b, 8) == 0 && stm32_link_sh_write(&l, msg, 5) == 0, "impossible counts too");
    CHECK(l.calls == g_ncalls, "calls counted (%u vs %u)", l.calls, g_ncalls);
}

int main(void)
{
    RUN(open_both_paths);
    RUN(no_semihosting_means_no_link);
    RUN(read_and_write_blocks);
    TEST_MAIN_END();
}
