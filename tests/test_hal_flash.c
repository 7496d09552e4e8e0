/* tests/test_hal_flash.c - flash erase/program (hal/stm32f4/flash.c) against a register model.
 *
 * The model (RM0090 3.6, PM0214 4.5): the flash is busy (SR.BSY) for a set
 * number of polls after CR.STRT or a word write, and SysTick wraps every
 * POLLS_PER_MS polls (CTRL.COUNTFLAG reads 1 once per wrap). Truths from the
 * manuals: an erase writes CR = PSIZE x32 | SER | SNB, then STRT; the key
 * sequence 0x45670123, 0xCDEF89AB unlocks; LOCK is set after; ST's
 * FLASH_FlushCaches resets a cache only while it is disabled (ICEN/DCEN 0,
 * then ICRST/DCRST set and cleared, then re-enabled). A 1500 ms erase with
 * interrupts off must leave the time base 1500 ms on (today's bug: one
 * pending SysTick survives, so it fell 1499 ms behind). */
#include <stdint.h>
#include <stdlib.h>

static void model_step(void *c);
static uint32_t g_acr_log[16];
static int g_acr_n;
#define FLASH_MODEL_STEP(c) model_step(c)
#define FLASH_ACR_WRITE(f, v) (g_acr_n < 16 ? (void)(g_acr_log[g_acr_n++] = (v)) : (void)0, (f)->ACR = (v))

#include "hal/stm32f4/flash.c"
#include "hal/stm32f4/timebase.c"
#include "tests/harness.h"

#define POLLS_PER_MS 100u

static flash_regs_t FL;
static iwdg_regs_t IW;
static systick_regs_t ST;
static scb_regs_t SCB;
static long g_busy_left;        /* polls the current operation still takes */
static long g_polls;
static uint32_t g_inject_sr;    /* error flags the hardware raises */

static void model_step(void *vc)
{
    flash_op_t *c = (flash_op_t *)vc;
    g_polls++;
    /* SysTick: a wrap every POLLS_PER_MS polls; COUNTFLAG reads 1 once per wrap */
    if (g_polls % POLLS_PER_MS == 0) ST.CTRL |= SYSTICK_CTRL_COUNTFLAG;
    else ST.CTRL &= ~SYSTICK_CTRL_COUNTFLAG;
    /* SR error flags are rc_w1: the unlock's write of 1s cleared them; an injected error stays */
    c->f->SR = (c->f->SR & ~(FLASH_SR_ERRORS | FLASH_SR_EOP)) | g_inject_sr;
    if (g_busy_left > 0) {
        g_busy_left--;
        c->f->SR |= FLASH_SR_BSY;
    } else {
        c->f->SR &= ~FLASH_SR_BSY;
    }
}

static void reset_model(uint32_t acr)
{
    memset(&FL, 0, sizeof FL);
    memset(&IW, 0, sizeof IW);
    memset(&ST, 0, sizeof ST);
    memset(&SCB, 0, sizeof SCB);
    FL.CR = FLASH_CR_LOCK;
    FL.ACR = acr;
    g_acr_n = 0;
    g_polls = 0;
}

TEST(erase_sequence_and_registers)
{
    reset_model(5u | FLASH_ACR_PRFTEN | FLASH_ACR_ICEN | FLASH_ACR_DCEN);
    g_busy_left = 10;
    flash_op_t c = {&FL, &IW, &ST, 0};
    uint32_t missed = 99;
    CHECK(flash_op(&c, &SCB, 1, 11, 0, NULL, 0, &missed) == HAL_OK);
    CHECK(FL.KEYR == FLASH_KEY2, "unlocked with the key sequence (last key written)");
    CHECK(FL.CR == FLASH_CR_LOCK, "locked again: CR = LOCK");
    CHECK(IW.KR == IWDG_KEY_RELOAD, "the watchdog reloaded while waiting");
    CHECK(g_polls == 11, "waited until BSY cleared: %ld polls", g_polls);
    CHECK(missed == 0, "no SysTick period passed");
}

TEST(caches_flushed_the_way_st_does)
{
    const uint32_t base = 5u | FLASH_ACR_PRFTEN;
    const uint32_t on = base | FLASH_ACR_ICEN | FLASH_ACR_DCEN;
    reset_model(on);
    g_busy_left = 3;
    flash_op_t c = {&FL, &IW, &ST, 0};
    uint32_t missed;
    flash_op(&c, &SCB, 1, 10, 0, NULL, 0, &missed);
    const uint32_t want[8] = {
        on & ~FLASH_ACR_ICEN, (on & ~FLASH_ACR_ICEN) | FLASH_ACR_ICRST, on & ~FLASH_ACR_ICEN, on,
        on & ~FLASH_ACR_DCEN, (on & ~FLASH_ACR_DCEN) | FLASH_ACR_DCRST, on & ~FLASH_ACR_DCEN, on,
    };
    CHECK(g_acr_n == 8, "8 ACR writes, got %d", g_acr_n);
    for (int i = 0; i < 8 && i < g_acr_n; i++) CHECK(g_acr_log[i] == want[i], "write %d: %08x, want %08x", i, g_acr_log[i], want[i]);
    CHECK(FL.ACR == on, "caches and latency as before");
    /* after programming too */
    g_acr_n = 0;
    uint32_t dst[2] = {0xFFFFFFFFu, 0xFFFFFFFFu}, src[2] = {1, 2};
    g_busy_left = 2;
    CHECK(flash_op(&c, &SCB, 0, 0, (uintptr_t)dst, src, 2, &missed) == HAL_OK && dst[0] == 1 && dst[1] == 2);
    CHECK(g_acr_n == 8, "programming flushes too");
    /* caches off: nothing touched */
    reset_model(base);
    g_busy_left = 1;
    flash_op(&c, &SCB, 1, 10, 0, NULL, 0, &missed);
    CHECK(g_acr_n == 0 && FL.ACR == base, "disabled caches are not reset or enabled");
}

TEST(time_base_catches_up_across_a_long_erase)
{
    stm32_timebase_t t;
    reset_model(0);
    stm32_timebase_init(&t, &ST, &SCB, 168000000u);
    t.ms = 1000;
    ST.CTRL |= SYSTICK_CTRL_COUNTFLAG;  /* stale flag from long ago: must not count */
    g_busy_left = 1500 * (long)POLLS_PER_MS;  /* a 1.5 s sector erase */
    flash_op_t c = {&FL, &IW, &ST, 0};
    uint32_t missed = 0;
    CHECK(flash_op(&c, &SCB, 1, 11, 0, NULL, 0, &missed) == HAL_OK);
    CHECK(c.wraps == 1500, "1500 periods seen, got %u", c.wraps);
    CHECK(missed == 1499, "the pending interrupt counts one, 1499 are handed over: %u", missed);
    stm32_timebase_add_ms(&t, missed);
    stm32_timebase_tick(&t);  /* the pending SysTick, once interrupts are back */
    CHECK(t.ms == 2500, "time base 1500 ms on after the erase: %u", t.ms);
    /* a tick already pending when the erase began */
    CHECK(flash_ticks_missed(1, 0) == 0 && flash_ticks_missed(1, 3) == 3 && flash_ticks_missed(0, 0) == 0 &&
          flash_ticks_missed(0, 1) == 0, "pending + wraps - 1");
}

TEST(errors_and_timeouts)
{
    reset_model(0);
    g_busy_left = 2;
    FL.SR = 0;
    flash_op_t c = {&FL, &IW, &ST, 0};
    uint32_t missed;
    FL.SR = FLASH_SR_PGSERR;  /* an old flag: the unlock clears it */
    CHECK(flash_op(&c, &SCB, 1, 0, 0, NULL, 0, &missed) == HAL_OK, "old error flags do not fail a new erase");
    g_inject_sr = FLASH_SR_WRPERR;  /* a write-protected sector */
    g_busy_left = 2;
    CHECK(flash_op(&c, &SCB, 1, 0, 0, NULL, 0, &missed) == HAL_ERR_IO, "an error flag when BSY clears: HAL_ERR_IO");
    CHECK(FL.CR == FLASH_CR_LOCK, "locked again after a failure");
    g_inject_sr = 0;
    CHECK(stm32_flash_erase_sector(12) == HAL_ERR_ARG && stm32_flash_program(2, NULL, 0) == HAL_ERR_ARG);
}

int main(void)
{
    RUN(erase_sequence_and_registers);
    RUN(caches_flushed_the_way_st_does);
    RUN(time_base_catches_up_across_a_long_erase);
    RUN(errors_and_timeouts);
    TEST_MAIN_END();
}
