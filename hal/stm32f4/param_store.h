/* hal/stm32f4/param_store.h - parameter blob in two flash sectors, safe against power loss.
 *
 * Two slots (one sector each). A slot holds one record:
 *   word 0 magic, word 1 sequence, word 2 length (bytes), word 3 CRC-32, then the payload.
 * The CRC (CRC-32/ISO-HDLC, the zlib/Ethernet one: reflected poly 0xEDB88320,
 * init and final xor 0xFFFFFFFF, check 0xCBF43926) covers sequence, length and
 * payload. A save writes the slot that does NOT hold the newest record:
 * erase, payload, sequence/length/CRC, read-back check, and the magic word
 * last. Until that last word is complete the old record is untouched and
 * still the newest valid one; a half-programmed magic word (flash only
 * clears bits) never equals the magic. Load takes the valid record with the
 * later sequence number (serial-number arithmetic, so the wrap is fine).
 * In RAM (in_ram, the QEMU boards) the same record and order of writes sit in
 * a never-zeroed RAM area: it survives a reset but not a power cycle. */
#ifndef HAL_STM32F4_PARAM_STORE_H
#define HAL_STM32F4_PARAM_STORE_H

#include <stddef.h>
#include <stdint.h>

#define PSTORE_MAGIC 0x31505241u   /* "ARP1" little-endian */
#define PSTORE_HEADER_BYTES 16u

typedef struct {
    uintptr_t addr[2];      /* slot addresses (sector starts) */
    uint8_t sector[2];      /* their sector numbers, for the erase */
    uint32_t slot_bytes;    /* sector size */
    uint8_t in_ram;         /* 1: the slots are RAM (emulated boards: QEMU drops flash writes);
                             * erase and program then act on RAM with flash's rules */
} pstore_cfg_t;

typedef struct {
    pstore_cfg_t cfg;
    int newest;             /* slot holding the newest valid record, -1 none */
    uint32_t seq;           /* its sequence number */
} pstore_t;

/* CRC-32 register update (no pre/post inversion): ~pstore_crc32(~0u, p, n) is the CRC of p. */
uint32_t pstore_crc32(uint32_t crc, const uint8_t *p, size_t n);
/* Scan both slots. */
void pstore_init(pstore_t *ps, const pstore_cfg_t *cfg);
/* Copy the newest record into buf (cap bytes); HAL_ERR_NODATA if none, HAL_ERR_ARG if too big. */
int pstore_load(pstore_t *ps, void *buf, size_t cap, size_t *len_out);
/* Store len bytes as the new newest record. 0 or HAL_ERR_IO / HAL_ERR_ARG / HAL_ERR_TIMEOUT. */
int pstore_save(pstore_t *ps, const void *buf, size_t len);

#endif
