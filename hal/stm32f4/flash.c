/* hal/stm32f4/flash.c - flash sector erase and word programming (RM0090 3.6.3, 3.6.4).
 *
 * The busy-waits run from RAM with interrupts off: while the flash is erased
 * or programmed, code in flash would stall on every fetch (the vector table
 * too), and a 128 KB sector takes 1-2 s to erase. From RAM the loop keeps
 * reloading the independent watchdog. x32 parallelism needs VDD >= 2.7 V.
 * The time base stays right across it: with interrupts off only one SysTick
 * interrupt stays pending however many periods pass, so the wait counts the
 * periods (SysTick CTRL.COUNTFLAG, set at each wrap, cleared by the read) and
 * hands the ones the interrupt will not count to the time base. After an
 * erase or a program the instruction and data caches are reset as ST's own
 * HAL does (FLASH_FlushCaches: disable, reset, re-enable; RM0090 3.5.2: the
 * data cache may otherwise serve the old contents of an erased sector).
 * QEMU does not model the flash interface (SR reads 0, writes to flash are
 * dropped): the store's read-back verification then reports HAL_ERR_IO. */
#include "hal/stm32f4/flash.h"

#include "hal/include/hal.h"
#include "hal/stm32f4/cpu.h"
#include "hal/stm32f4/regs.h"

/* Loop bound: > 4 s at 168 MHz, longer than the worst-case sector erase. */
#define FLASH_WAIT_LOOPS 100000000u

#if defined(__arm__)
#define RAMFUNC __attribute__((section(".ramfunc"), noinline, long_call))
#else
#define RAMFUNC
#endif

/* Test seams (tests/test_hal_flash.c): a register model that advances each wait
 * step, and the ACR writes recorded in order. */
#ifndef FLASH_MODEL_STEP
#define FLASH_MODEL_STEP(c) ((void)0)
#endif
#ifndef FLASH_ACR_WRITE
#define FLASH_ACR_WRITE(f, v) ((f)->ACR = (v))
#endif

typedef struct {
    flash_regs_t *f;
    iwdg_regs_t *iwdg;
    systick_regs_t *systick;
    uint32_t wraps;        /* SysTick periods that ended during the operation */
} flash_op_t;

static stm32_timebase_t *g_flash_time;  /* the HAL's time base, to catch up after an operation */

void stm32_flash_set_timebase(stm32_timebase_t *t) { g_flash_time = t; }

RAMFUNC static int flash_wait(flash_op_t *c)
{
    for (uint32_t i = 0; i < FLASH_WAIT_LOOPS; i++) {
        FLASH_MODEL_STEP(c);
        if (c->systick->CTRL & SYSTICK_CTRL_COUNTFLAG) c->wraps++;
        if (!(c->f->SR & FLASH_SR_BSY)) return (c->f->SR & FLASH_SR_ERRORS) ? HAL_ERR_IO : HAL_OK;
        c->iwdg->KR = IWDG_KEY_RELOAD;
    }
    return HAL_ERR_TIMEOUT;
}

RAMFUNC static int flash_erase_ram(flash_op_t *c, uint32_t sector)
{
    c->f->CR = FLASH_CR_PSIZE_X32 | FLASH_CR_SER | (sector << FLASH_CR_SNB_Pos);
    c->f->CR |= FLASH_CR_STRT;
    int rc = flash_wait(c);
    c->f->CR = 0;
    return rc;
}

RAMFUNC static int flash_program_ram(flash_op_t *c, volatile uint32_t *dst, const uint32_t *src, size_t n)
{
    int rc = HAL_OK;
    c->f->CR = FLASH_CR_PSIZE_X32 | FLASH_CR_PG;
    for (size_t i = 0; i < n && rc == HAL_OK; i++) {
        dst[i] = src[i];
        rc = flash_wait(c);
    }
    c->f->CR = 0;
    return rc;
}

static void flash_unlock(flash_regs_t *f)
{
    if (f->CR & FLASH_CR_LOCK) {
        f->KEYR = FLASH_KEY1;
        f->KEYR = FLASH_KEY2;
    }
    f->SR = FLASH_SR_EOP | FLASH_SR_ERRORS;  /* rc_w1: clear old flags */
}

/* ST's FLASH_FlushCaches: a cache is reset only while it is disabled (ICRST/DCRST) */
static void flash_flush_caches(flash_regs_t *f)
{
    uint32_t acr = f->ACR;
    if (acr & FLASH_ACR_ICEN) {
        FLASH_ACR_WRITE(f, acr & ~FLASH_ACR_ICEN);
        FLASH_ACR_WRITE(f, (acr & ~FLASH_ACR_ICEN) | FLASH_ACR_ICRST);
        FLASH_ACR_WRITE(f, acr & ~FLASH_ACR_ICEN);
        FLASH_ACR_WRITE(f, acr);
    }
    if (acr & FLASH_ACR_DCEN) {
        FLASH_ACR_WRITE(f, acr & ~FLASH_ACR_DCEN);
        FLASH_ACR_WRITE(f, (acr & ~FLASH_ACR_DCEN) | FLASH_ACR_DCRST);
        FLASH_ACR_WRITE(f, acr & ~FLASH_ACR_DCEN);
        FLASH_ACR_WRITE(f, acr);
    }
}

/* Periods the SysTick interrupt will not count: it counts one when it was
 * pending at the start or a period ended meanwhile. */
static uint32_t flash_ticks_missed(int pending_at_start, uint32_t wraps)
{
    uint32_t total = (pending_at_start ? 1u : 0u) + wraps;
    return total ? total - 1u : 0u;
}

/* One operation with interrupts off: unlock, erase (n == 0) or program, lock, flush. */
static int flash_op(flash_op_t *c, scb_regs_t *scb, int erase, uint8_t sector, uintptr_t addr, const uint32_t *words,
                    size_t n, uint32_t *missed)
{
    (void)c->systick->CTRL;  /* clears a stale COUNTFLAG: count only this operation's wraps */
    int pending = (scb->ICSR & SCB_ICSR_PENDSTSET) != 0;
    c->wraps = 0;
    flash_unlock(c->f);
    int rc = erase ? flash_erase_ram(c, sector) : flash_program_ram(c, (volatile uint32_t *)addr, words, n);
    c->f->CR = FLASH_CR_LOCK;
    flash_flush_caches(c->f);
    cpu_dsb();
    *missed = flash_ticks_missed(pending, c->wraps);
    return rc;
}

static int flash_run(int erase, uint8_t sector, uintptr_t addr, const uint32_t *words, size_t n)
{
    flash_op_t c = {FLASH_P, IWDG_P, SYSTICK_P, 0};
    uint32_t missed = 0;
    uint32_t primask = cpu_irq_save();
    int rc = flash_op(&c, SCB_P, erase, sector, addr, words, n, &missed);
    if (g_flash_time) stm32_timebase_add_ms(g_flash_time, missed);
    cpu_irq_restore(primask);
    return rc;
}

int stm32_flash_erase_sector(uint8_t sector)
{
    if (sector > 11) return HAL_ERR_ARG;
    return flash_run(1, sector, 0, NULL, 0);
}

int stm32_flash_program(uintptr_t addr, const uint32_t *words, size_t n)
{
    if (addr & 3u) return HAL_ERR_ARG;
    return flash_run(0, 0, addr, words, n);
}
