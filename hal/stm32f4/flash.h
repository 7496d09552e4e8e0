/* hal/stm32f4/flash.h - internal flash erase and program (RM0090 section 3.6).
 *
 * The seam under the parameter store: the store calls these two and reads
 * flash through plain pointers; a host test links fakes in their place. */
#ifndef HAL_STM32F4_FLASH_H
#define HAL_STM32F4_FLASH_H

#include <stddef.h>
#include <stdint.h>

#include "hal/stm32f4/timebase.h"

/* Erase one sector (0..11). 0, HAL_ERR_TIMEOUT or HAL_ERR_IO. */
int stm32_flash_erase_sector(uint8_t sector);
/* The time base to catch up after an operation (interrupts are off meanwhile). */
void stm32_flash_set_timebase(stm32_timebase_t *t);
/* Program n 32-bit words at addr (word aligned, erased). 0 or a negative hal_err_t. */
int stm32_flash_program(uintptr_t addr, const uint32_t *words, size_t n);

#endif
