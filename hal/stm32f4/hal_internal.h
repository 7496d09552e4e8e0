/* hal/stm32f4/hal_internal.h - what the fault handler needs from the HAL singleton. */
#ifndef HAL_STM32F4_HAL_INTERNAL_H
#define HAL_STM32F4_HAL_INTERNAL_H

#include "hal/stm32f4/board_cfg.h"
#include "hal/stm32f4/esc_timer.h"

const board_cfg_t *hal_stm32f4_cfg(void);   /* the board (const, in flash) */
const stm32_esc_t *hal_stm32f4_esc(void);   /* the ESC state (RAM: check before trusting) */

/* Fault record kept across the reset in .noinit RAM. */
#define FAULT_RECORD_MAGIC 0xFA017ED0u
typedef struct {
    uint32_t magic;
    uint32_t pc, lr, cfsr, hfsr;
} fault_record_t;
fault_record_t *hal_stm32f4_fault_record(void);

#endif
