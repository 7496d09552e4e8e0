/* hal/stm32f4/flash.c - flash sector erase and word programming (RM0090 3.6.3, 3.6.4).
 *
 * The busy-waits run from RAM with interrupts off: while the flash is erased
 * or programmed, code in flash would stall on every fetch (the vector table
 * too), and a 128 KB sector takes 1-2 s to erase. From RAM the loop keeps
 * reloading the independent watchdog. x32 parallelism needs VDD >= 2.7 V.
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

RAMFUNC static int flash_wait(flash_regs_t *f, iwdg_regs_t *iwdg)
{
    for (uint32_t i = 0; i < FLASH_WAIT_LOOPS; i++) {
        if (!(f->SR & FLASH_SR_BSY)) return (f->SR & FLASH_SR_ERRORS) ? HAL_ERR_IO : HAL_OK;
        iwdg->KR = IWDG_KEY_RELOAD;
    }
    return HAL_ERR_TIMEOUT;
}

RAMFUNC static int flash_erase_ram(flash_regs_t *f, iwdg_regs_t *iwdg, uint32_t sector)
{
    f->CR = FLASH_CR_PSIZE_X32 | FLASH_CR_SER | (sector << FLASH_CR_SNB_Pos);
    f->CR |= FLASH_CR_STRT;
    int rc = flash_wait(f, iwdg);
    f->CR = 0;
    return rc;
}

RAMFUNC static int flash_program_ram(flash_regs_t *f, iwdg_regs_t *iwdg, volatile uint32_t *dst,
                                     const uint32_t *src, size_t n)
{
    int rc = HAL_OK;
    f->CR = FLASH_CR_PSIZE_X32 | FLASH_CR_PG;
    for (size_t i = 0; i < n && rc == HAL_OK; i++) {
        dst[i] = src[i];
        rc = flash_wait(f, iwdg);
    }
    f->CR = 0;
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

int stm32_flash_erase_sector(uint8_t sector)
{
    if (sector > 11) return HAL_ERR_ARG;
    flash_regs_t *f = FLASH_P;
    uint32_t primask = cpu_irq_save();
    flash_unlock(f);
    int rc = flash_erase_ram(f, IWDG_P, sector);
    f->CR = FLASH_CR_LOCK;
    cpu_dsb();
    cpu_irq_restore(primask);
    return rc;
}

int stm32_flash_program(uintptr_t addr, const uint32_t *words, size_t n)
{
    if (addr & 3u) return HAL_ERR_ARG;
    flash_regs_t *f = FLASH_P;
    uint32_t primask = cpu_irq_save();
    flash_unlock(f);
    int rc = flash_program_ram(f, IWDG_P, (volatile uint32_t *)addr, words, n);
    f->CR = FLASH_CR_LOCK;
    cpu_dsb();
    cpu_irq_restore(primask);
    return rc;
}
