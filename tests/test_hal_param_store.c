/* tests/test_hal_param_store.c - the two-slot parameter store against a fake flash
 * that can lose power in the middle of any erase or word write.
 *
 * The fake behaves like NOR flash: erase sets a sector to 0xFF, programming
 * can only clear bits (new = old AND word). When the power-loss budget runs
 * out, the operation in progress is cut: nothing, part (random bytes of an
 * erase, random bits of a word) or all of it happens, and every later
 * operation fails until "reboot". The store's promise, checked after every
 * cut: the load gives either the old record or the new one, never garbage
 * and never nothing; a save that reported success is always what loads. CRC
 * truth: CRC-32/ISO-HDLC check value 0xCBF43926 for "123456789". */
#include <stdint.h>
#include <stdlib.h>

#include "hal/stm32f4/param_store.c"
#include "tests/harness.h"

#define SLOT_BYTES 5120u  /* >= HAL_PARAM_MAX_BYTES + the header: the largest blob fits */
#define SECTOR0 10u

static uint8_t g_flash[2][SLOT_BYTES] __attribute__((aligned(8)));
static long g_budget = -1;  /* operations left before the power fails, -1 = never */
static int g_cut_mode;      /* 0 = cut op has no effect, 1 = partial, 2 = completes */
static int g_dead;
static int g_bad_access;
static long g_ops;
static uint64_t g_rng = 0x9E3779B97F4A7C15ull;

static uint32_t rnd(void)
{
    g_rng ^= g_rng << 13;
    g_rng ^= g_rng >> 7;
    g_rng ^= g_rng << 17;
    return (uint32_t)(g_rng >> 20);
}

/* 1 when this operation is the one the power fails in (and afterwards). */
static int power_fails_now(void)
{
    if (g_dead) return 1;
    g_ops++;
    if (g_budget == 0) {
        g_dead = 1;
        return 1;
    }
    if (g_budget > 0) g_budget--;
    return 0;
}

int stm32_flash_erase_sector(uint8_t sector)
{
    if (sector != SECTOR0 && sector != SECTOR0 + 1) {
        g_bad_access++;
        return HAL_ERR_ARG;
    }
    uint8_t *s = g_flash[sector - SECTOR0];
    int was_dead = g_dead;
    if (power_fails_now()) {
        if (!was_dead && g_cut_mode == 1) {
            for (size_t i = 0; i < SLOT_BYTES; i++)
                s[i] = (rnd() & 1) ? 0xFF : (uint8_t)(s[i] | rnd());  /* cells half-way to erased */
        } else if (!was_dead && g_cut_mode == 2) {
            memset(s, 0xFF, SLOT_BYTES);
        }
        return HAL_ERR_IO;
    }
    memset(s, 0xFF, SLOT_BYTES);
    return HAL_OK;
}

int stm32_flash_program(uintptr_t addr, const uint32_t *words, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        uintptr_t a = addr + 4u * i;
        int slot = -1;
        for (int s = 0; s < 2; s++)
            if (a >= (uintptr_t)g_flash[s] && a + 4u <= (uintptr_t)g_flash[s] + SLOT_BYTES) slot = s;
        if (slot < 0 || (a & 3u)) {
            g_bad_access++;
            return HAL_ERR_ARG;
        }
        uint32_t old, w = words[i];
        memcpy(&old, (void *)a, 4);
        int was_dead = g_dead;
        if (power_fails_now()) {
            if (!was_dead && g_cut_mode == 1) w |= rnd() | (rnd() << 12);  /* only some bits cleared */
            if (!was_dead && g_cut_mode >= 1) {
                uint32_t v = old & w;
                memcpy((void *)a, &v, 4);
            }
            return HAL_ERR_IO;
        }
        uint32_t v = old & w;  /* NOR: programming only clears bits */
        memcpy((void *)a, &v, 4);
    }
    return HAL_OK;
}

static pstore_cfg_t cfg(void)
{
    pstore_cfg_t c = {{(uintptr_t)g_flash[0], (uintptr_t)g_flash[1]}, {SECTOR0, SECTOR0 + 1}, SLOT_BYTES, 0};
    return c;
}

static void flash_blank(void)
{
    memset(g_flash, 0xFF, sizeof g_flash);
    g_budget = -1;
    g_dead = 0;
    g_bad_access = 0;
}

static void power_on(void)
{
    g_budget = -1;
    g_dead = 0;
}

/* A recognisable blob: tag repeated, length varies with the tag. */
static size_t blob(uint8_t *b, uint32_t tag)
{
    size_t len = 40 + tag % 57;
    for (size_t i = 0; i < len; i++) b[i] = (uint8_t)(tag * 31u + i * 7u);
    return len;
}

/* Reboot and load; returns the tag found (by matching against the candidates) or -1. */
static long load_tag(const uint32_t *cands, int nc)
{
    pstore_t ps;
    pstore_cfg_t c = cfg();
    pstore_init(&ps, &c);
    uint8_t got[SLOT_BYTES], want[SLOT_BYTES];
    size_t len = 0;
    if (pstore_load(&ps, got, sizeof got, &len) != HAL_OK) return -1;
    for (int i = 0; i < nc; i++) {
        size_t wl = blob(want, cands[i]);
        if (wl == len && memcmp(want, got, len) == 0) return (long)cands[i];
    }
    return -2;  /* something else: garbage */
}

static int save_tag(uint32_t tag)
{
    pstore_t ps;
    pstore_cfg_t c = cfg();
    pstore_init(&ps, &c);
    uint8_t b[SLOT_BYTES];
    size_t len = blob(b, tag);
    return pstore_save(&ps, b, len);
}

TEST(crc32_check_value)
{
    const uint8_t s[] = "123456789";
    uint32_t c = ~pstore_crc32(0xFFFFFFFFu, s, 9);
    CHECK(c == 0xCBF43926u, "got 0x%08X", c);
}

TEST(blank_flash_has_no_record)
{
    flash_blank();
    CHECK(load_tag(NULL, 0) == -1, "blank flash loads nothing");
    memset(g_flash, 0x00, sizeof g_flash);  /* all zero (what QEMU's ROM shows) */
    CHECK(load_tag(NULL, 0) == -1, "zeroed flash loads nothing");
}

TEST(save_load_alternates_slots)
{
    flash_blank();
    uint32_t tags[] = {1, 2, 3, 4, 5};
    for (int i = 0; i < 5; i++) {
        CHECK(save_tag(tags[i]) == HAL_OK, "save %d", i);
        CHECK(load_tag(tags, 5) == (long)tags[i], "after save %d", i);
        uint32_t magic0, magic1;
        memcpy(&magic0, g_flash[0], 4);
        memcpy(&magic1, g_flash[1], 4);
        /* the first save goes to slot 0, then they alternate; the other slot keeps the previous */
        int slot = i & 1;
        uint32_t magic_here = slot == 0 ? magic0 : magic1;
        CHECK(magic_here == PSTORE_MAGIC, "save %d in slot %d", i, slot);
        if (i > 0) CHECK(magic0 == PSTORE_MAGIC && magic1 == PSTORE_MAGIC, "both slots hold a record");
    }
    CHECK(g_bad_access == 0, "no access outside the slots");
}

TEST(refuses_bad_arguments)
{
    flash_blank();
    pstore_t ps;
    pstore_cfg_t c = cfg();
    pstore_init(&ps, &c);
    uint8_t b[SLOT_BYTES] = {0};
    CHECK(pstore_save(&ps, b, SLOT_BYTES - PSTORE_HEADER_BYTES + 1) == HAL_ERR_ARG, "too long");
    CHECK(pstore_save(&ps, NULL, 4) == HAL_ERR_ARG, "NULL");
    CHECK(load_tag(NULL, 0) == -1, "nothing written");
    CHECK(pstore_save(&ps, b, SLOT_BYTES - PSTORE_HEADER_BYTES) == HAL_OK, "exactly full");
    uint8_t small[8];
    size_t len = 0;
    CHECK(pstore_load(&ps, small, sizeof small, &len) == HAL_ERR_ARG, "load into too small a buffer");
    CHECK(pstore_save(&ps, b, 0) == HAL_OK, "empty blob");
    CHECK(pstore_load(&ps, small, sizeof small, &len) == HAL_OK && len == 0, "empty blob loads");
}

TEST(corrupt_newest_falls_back_to_older)
{
    flash_blank();
    uint32_t tags[] = {7, 8};
    CHECK(save_tag(7) == HAL_OK && save_tag(8) == HAL_OK, "two saves");
    g_flash[1][PSTORE_HEADER_BYTES + 3] ^= 0x10;  /* one bit of the newest payload */
    CHECK(load_tag(tags, 2) == 7, "CRC catches the flip: older record loads");
    g_flash[1][PSTORE_HEADER_BYTES + 3] ^= 0x10;
    CHECK(load_tag(tags, 2) == 8, "restored");
    g_flash[1][8] ^= 0x01;  /* the length word */
    CHECK(load_tag(tags, 2) == 7, "length flip caught");
}

TEST(sequence_wraps)
{
    flash_blank();
    pstore_t ps;
    pstore_cfg_t c = cfg();
    pstore_init(&ps, &c);
    uint8_t b[SLOT_BYTES];
    size_t len = blob(b, 1);
    CHECK(pstore_save(&ps, b, len) == HAL_OK, "first");
    ps.seq = 0xFFFFFFFEu;  /* as if after 4 billion saves */
    len = blob(b, 2);
    CHECK(pstore_save(&ps, b, len) == HAL_OK && ps.seq == 0xFFFFFFFFu, "seq 0xFFFFFFFF");
    len = blob(b, 3);
    CHECK(pstore_save(&ps, b, len) == HAL_OK && ps.seq == 0u, "seq wraps to 0");
    uint32_t tags[] = {1, 2, 3};
    CHECK(load_tag(tags, 3) == 3, "0 is newer than 0xFFFFFFFF");
}

/* Power fails at operation k of a save, for every k and every cut mode. */
static void power_cut_sweep(int preloaded)
{
    uint32_t tags[] = {11, 12, 13, 99};
    int checked = 0, new_won = 0, old_won = 0;
    for (int mode = 0; mode < 3; mode++) {
        for (long k = 0; k < 60; k++) {
            flash_blank();
            uint32_t old = 0;
            if (preloaded >= 1) CHECK(save_tag(11) == HAL_OK, "preload 11");
            if (preloaded >= 2) CHECK(save_tag(12) == HAL_OK, "preload 12");
            if (preloaded) old = preloaded == 1 ? 11 : 12;
            g_budget = k;
            g_cut_mode = mode;
            int rc = save_tag(13);
            power_on();
            long got = load_tag(tags, 4);
            checked++;
            if (rc == HAL_OK) CHECK(got == 13, "mode %d cut at %ld: save said OK, loaded %ld", mode, k, got);
            if (preloaded)
                CHECK(got == 13 || got == (long)old, "mode %d cut at %ld: loaded %ld (old %u)", mode, k, got, old);
            else
                CHECK(got == 13 || got == -1, "mode %d cut at %ld: loaded %ld from blank", mode, k, got);
            if (got == 13) new_won++;
            if (got == (long)old && preloaded) old_won++;
            /* and the store recovers: the next save works and wins */
            CHECK(save_tag(99) == HAL_OK && load_tag(tags, 4) == 99, "mode %d cut at %ld: recovers", mode, k);
        }
    }
    CHECK(new_won > 0 && (preloaded == 0 || old_won > 0), "both outcomes occurred (new %d, old %d)", new_won, old_won);
    CHECK(g_bad_access == 0, "no access outside the slots");
    (void)checked;
}

TEST(power_cut_at_every_operation_from_blank) { power_cut_sweep(0); }
TEST(power_cut_at_every_operation_one_record) { power_cut_sweep(1); }
TEST(power_cut_at_every_operation_two_records) { power_cut_sweep(2); }

TEST(random_power_cuts_over_many_saves)
{
    flash_blank();
    long committed = -1;  /* tag that must load (or a newer attempted one) */
    uint32_t cands[2];
    int bad = 0;
    for (uint32_t round = 1; round <= 400; round++) {
        g_budget = (rnd() % 3 == 0) ? (long)(rnd() % 40) : -1;
        g_cut_mode = (int)(rnd() % 3);
        int rc = save_tag(round);
        power_on();
        cands[0] = round;
        cands[1] = committed < 0 ? round : (uint32_t)committed;
        long got = load_tag(cands, 2);
        if (rc == HAL_OK && got != (long)round) bad++;
        if (got != (long)round && got != committed) bad++;
        if (got == (long)round) committed = round;  /* durable now */
    }
    CHECK(bad == 0, "%d rounds broke the promise", bad);
}

/* The largest blob the HAL takes (4 KB of airframe text and its header,
 * firmware/link_service.h): a power cut at every 5th operation of its save
 * (~1160 word writes) still loads the old record or the new one. */
static size_t big_blob(uint8_t *b, uint32_t tag)
{
    for (size_t i = 0; i < HAL_PARAM_MAX_BYTES; i++) b[i] = (uint8_t)(tag * 13u + i * 5u + (i >> 8));
    return HAL_PARAM_MAX_BYTES;
}

TEST(largest_blob_survives_power_cuts)
{
    static uint8_t b[HAL_PARAM_MAX_BYTES], got[SLOT_BYTES], want[HAL_PARAM_MAX_BYTES];
    int bad = 0, new_won = 0, old_won = 0;
    for (int mode = 0; mode < 3; mode++) {
        for (long k = 0; k < 1200; k += 5) {
            flash_blank();
            pstore_t ps;
            pstore_cfg_t c = cfg();
            pstore_init(&ps, &c);
            size_t n = big_blob(b, 1);
            if (pstore_save(&ps, b, n) != HAL_OK) bad++;
            g_budget = k;
            g_cut_mode = mode;
            pstore_init(&ps, &c);
            n = big_blob(b, 2);
            int rc = pstore_save(&ps, b, n);
            power_on();
            pstore_init(&ps, &c);
            size_t len = 0;
            if (pstore_load(&ps, got, sizeof got, &len) != HAL_OK || len != HAL_PARAM_MAX_BYTES) { bad++; continue; }
            big_blob(want, 2);
            int is_new = memcmp(got, want, len) == 0;
            big_blob(want, 1);
            int is_old = memcmp(got, want, len) == 0;
            if (!is_new && !is_old) bad++;
            if (rc == HAL_OK && !is_new) bad++;
            new_won += is_new;
            old_won += is_old;
        }
    }
    CHECK(bad == 0, "%d cuts broke the promise", bad);
    CHECK(new_won > 0 && old_won > 0, "both outcomes occurred (new %d, old %d)", new_won, old_won);
    CHECK(g_bad_access == 0);
}

/* in_ram (the emulated boards): the same record and order of writes on RAM,
 * erase = 0xFF, program = AND; the flash interface is never called. */
TEST(ram_slots_behave_like_flash_without_the_flash_interface)
{
    static uint8_t ram[2][SLOT_BYTES] __attribute__((aligned(8)));
    memset(ram, 0x00, sizeof ram);  /* RAM after a cold start in QEMU: zeros, no record */
    flash_blank();
    long ops0 = g_ops;
    pstore_cfg_t c = {{(uintptr_t)ram[0], (uintptr_t)ram[1]}, {0, 0}, SLOT_BYTES, 1};
    pstore_t ps;
    pstore_init(&ps, &c);
    uint8_t b[SLOT_BYTES], got[SLOT_BYTES];
    size_t len = 0;
    CHECK(pstore_load(&ps, got, sizeof got, &len) == HAL_ERR_NODATA, "zeroed RAM holds no record");
    size_t n = blob(b, 5);
    CHECK(pstore_save(&ps, b, n) == HAL_OK && ps.newest == 0);
    uint32_t magic;
    memcpy(&magic, ram[0], 4);
    CHECK(magic == PSTORE_MAGIC && ram[0][16 + n] == 0xFF, "slot 0: the record, then erased bytes");
    n = blob(b, 6);
    CHECK(pstore_save(&ps, b, n) == HAL_OK && ps.newest == 1, "the next save takes the other slot");
    pstore_t again;
    pstore_init(&again, &c);  /* a reset: RAM kept */
    CHECK(pstore_load(&again, got, sizeof got, &len) == HAL_OK && len == n && memcmp(got, b, n) == 0, "newest loads");
    ram[1][20] ^= 0x01;  /* a corrupted newest record: the older one loads */
    pstore_init(&again, &c);
    CHECK(pstore_load(&again, got, sizeof got, &len) == HAL_OK && len == blob(b, 5) && memcmp(got, b, len) == 0);
    CHECK(g_ops == ops0, "no flash erase or program was called");
}

int main(void)
{
    RUN(largest_blob_survives_power_cuts);
    RUN(ram_slots_behave_like_flash_without_the_flash_interface);
    RUN(crc32_check_value);
    RUN(blank_flash_has_no_record);
    RUN(save_load_alternates_slots);
    RUN(refuses_bad_arguments);
    RUN(corrupt_newest_falls_back_to_older);
    RUN(sequence_wraps);
    RUN(power_cut_at_every_operation_from_blank);
    RUN(power_cut_at_every_operation_one_record);
    RUN(power_cut_at_every_operation_two_records);
    RUN(random_power_cuts_over_many_saves);
    TEST_MAIN_END();
}
