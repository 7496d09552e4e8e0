/* hal/stm32f4/iwdg.h - independent watchdog (RM0090 section 19), clocked by the ~32 kHz LSI. */
#ifndef HAL_STM32F4_IWDG_H
#define HAL_STM32F4_IWDG_H

#include <stdint.h>

#include "hal/stm32f4/regs.h"

#define IWDG_LSI_HZ 32000u        /* nominal; the datasheet allows 17-47 kHz */
#define IWDG_WAIT_LOOPS 100000u   /* PVU/RVU clear within 5 LSI cycles (~160 us) */

/* Prescaler code PR (0..6 for /4../256) and reload RLR for timeout_ms at the
 * nominal LSI; the longest possible (~32.8 s) when timeout_ms is larger. */
void stm32_iwdg_divider(uint32_t timeout_ms, uint32_t *pr, uint32_t *rlr);
/* Start it: 0, or HAL_ERR_TIMEOUT if the register update never finished (it still runs). */
int stm32_iwdg_start(iwdg_regs_t *iwdg, uint32_t timeout_ms);
void stm32_iwdg_kick(iwdg_regs_t *iwdg);

#endif
