/* hal/stm32f4/param_store.c - two-slot power-loss-safe parameter record (format in the header). */
#include "hal/stm32f4/param_store.h"

#include <string.h>

#include "hal/include/hal.h"
#include "hal/stm32f4/flash.h"

/* CRC-32/ISO-HDLC, 4 bits at a time: entry i is nibble i shifted through the reflected poly. */
static const uint32_t kCrc32Nibble[16] = {
    0x00000000u, 0x1DB71064u, 0x3B6E20C8u, 0x26D930ACu, 0x76DC4190u, 0x6B6B51F4u, 0x4DB26158u, 0x5005713Cu,
    0xEDB88320u, 0xF00F9344u, 0xD6D6A3E8u, 0xCB61B38Cu, 0x9B64C2B0u, 0x86D3D2D4u, 0xA00AE278u, 0xBDBDF21Cu,
};

uint32_t pstore_crc32(uint32_t crc, const uint8_t *p, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        crc = (crc >> 4) ^ kCrc32Nibble[(crc ^ p[i]) & 0xFu];
        crc = (crc >> 4) ^ kCrc32Nibble[(crc ^ (uint32_t)(p[i] >> 4)) & 0xFu];
    }
    return crc;
}

static void le32(uint8_t *b, uint32_t v)
{
    b[0] = (uint8_t)v;
    b[1] = (uint8_t)(v >> 8);
    b[2] = (uint8_t)(v >> 16);
    b[3] = (uint8_t)(v >> 24);
}

static uint32_t record_crc(uint32_t seq, uint32_t len, const uint8_t *payload)
{
    uint8_t h[8];
    le32(h, seq);
    le32(h + 4, len);
    uint32_t c = pstore_crc32(0xFFFFFFFFu, h, 8);
    return ~pstore_crc32(c, payload, len);
}

/* Erase and program, on flash or (in_ram) on RAM behaving like it: erase sets
 * every byte to 0xFF, programming can only clear bits. */
static int slot_erase(const pstore_t *ps, int s)
{
    if (!ps->cfg.in_ram) return stm32_flash_erase_sector(ps->cfg.sector[s]);
    memset((void *)ps->cfg.addr[s], 0xFF, ps->cfg.slot_bytes);
    return HAL_OK;
}

static int slot_program(const pstore_t *ps, uintptr_t addr, const uint32_t *words, size_t n)
{
    if (!ps->cfg.in_ram) return stm32_flash_program(addr, words, n);
    if (addr & 3u) return HAL_ERR_ARG;
    volatile uint32_t *dst = (volatile uint32_t *)addr;
    for (size_t i = 0; i < n; i++) dst[i] &= words[i];
    return HAL_OK;
}

static const volatile uint32_t *slot_words(const pstore_t *ps, int s)
{
    return (const volatile uint32_t *)ps->cfg.addr[s];
}

/* A slot's record is valid: the magic, a length that fits, and the CRC. */
static int slot_valid(const pstore_t *ps, int s, uint32_t *seq, uint32_t *len)
{
    const volatile uint32_t *w = slot_words(ps, s);
    if (w[0] != PSTORE_MAGIC) return 0;
    uint32_t l = w[2];
    if (l > ps->cfg.slot_bytes - PSTORE_HEADER_BYTES) return 0;
    const uint8_t *payload = (const uint8_t *)(ps->cfg.addr[s] + PSTORE_HEADER_BYTES);
    if (record_crc(w[1], l, payload) != w[3]) return 0;
    *seq = w[1];
    *len = l;
    return 1;
}

void pstore_init(pstore_t *ps, const pstore_cfg_t *cfg)
{
    ps->cfg = *cfg;
    ps->newest = -1;
    ps->seq = 0;
    if (cfg->slot_bytes < PSTORE_HEADER_BYTES) return;
    uint32_t seq[2], len[2];
    int ok0 = slot_valid(ps, 0, &seq[0], &len[0]);
    int ok1 = slot_valid(ps, 1, &seq[1], &len[1]);
    if (ok0 && ok1) {
        /* the later one in serial-number order; seq[1] - seq[0] in (0, 2^31) means 1 is newer */
        uint32_t d = seq[1] - seq[0];
        ps->newest = (d != 0 && d < 0x80000000u) ? 1 : 0;
    } else if (ok0) {
        ps->newest = 0;
    } else if (ok1) {
        ps->newest = 1;
    }
    if (ps->newest >= 0) ps->seq = seq[ps->newest];
}

int pstore_load(pstore_t *ps, void *buf, size_t cap, size_t *len_out)
{
    uint32_t seq, len;
    if (ps->newest < 0 || !slot_valid(ps, ps->newest, &seq, &len)) return HAL_ERR_NODATA;
    if (len > cap || (!buf && len)) return HAL_ERR_ARG;
    if (len) memcpy(buf, (const void *)(ps->cfg.addr[ps->newest] + PSTORE_HEADER_BYTES), len);
    if (len_out) *len_out = len;
    return HAL_OK;
}

int pstore_save(pstore_t *ps, const void *buf, size_t len)
{
    if ((!buf && len) || ps->cfg.slot_bytes < PSTORE_HEADER_BYTES ||
        len > ps->cfg.slot_bytes - PSTORE_HEADER_BYTES)
        return HAL_ERR_ARG;
    int target = ps->newest == 0 ? 1 : 0;
    uint32_t seq = ps->newest < 0 ? 1u : ps->seq + 1u;
    uintptr_t base = ps->cfg.addr[target];
    const uint8_t *src = (const uint8_t *)buf;

    int rc = slot_erase(ps, target);
    if (rc) return rc;
    /* payload, in word chunks (the last one padded with erased 0xFF bytes) */
    uint32_t chunk[16];
    size_t done = 0;
    while (done < len) {
        size_t n = len - done > sizeof chunk ? sizeof chunk : len - done;
        memset(chunk, 0xFF, sizeof chunk);
        memcpy(chunk, src + done, n);
        rc = slot_program(ps, base + PSTORE_HEADER_BYTES + done, chunk, (n + 3u) / 4u);
        if (rc) return rc;
        done += n;
    }
    uint32_t hdr[3] = {seq, (uint32_t)len, record_crc(seq, (uint32_t)len, src)};
    rc = slot_program(ps, base + 4u, hdr, 3);
    if (rc) return rc;
    /* read back before committing: payload and header as intended */
    const volatile uint32_t *w = (const volatile uint32_t *)base;
    if (w[1] != hdr[0] || w[2] != hdr[1] || w[3] != hdr[2]) return HAL_ERR_IO;
    const volatile uint8_t *back = (const volatile uint8_t *)(base + PSTORE_HEADER_BYTES);
    for (size_t i = 0; i < len; i++)  /* a loop, not newlib's memcmp (its only other user is a self-test) */
        if (back[i] != src[i]) return HAL_ERR_IO;
    const uint32_t magic = PSTORE_MAGIC;
    rc = slot_program(ps, base, &magic, 1);
    if (rc) return rc;
    uint32_t s2, l2;
    if (!slot_valid(ps, target, &s2, &l2) || s2 != seq) return HAL_ERR_IO;
    ps->newest = target;
    ps->seq = seq;
    return HAL_OK;
}
