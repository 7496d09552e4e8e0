/* hal/stm32f4/clock.h - clock tree start-up: HSE -> PLL -> SYSCLK, bus prescalers,
 * flash wait states (RM0090 section 6 and 7). Every wait is bounded. */
#ifndef HAL_STM32F4_CLOCK_H
#define HAL_STM32F4_CLOCK_H

#include <stdint.h>

#include "hal/stm32f4/board_cfg.h"
#include "hal/stm32f4/regs.h"

/* Poll budget of each ready-bit wait, in loop iterations. A loop is >= 4 cycles,
 * so 200000 iterations are >= 12 ms at the 16 MHz HSI we start on: longer than
 * the HSE start-up (2 ms typ., RM0090 datasheet) and the PLL lock (~0.3 ms). */
#define CLOCK_WAIT_LOOPS 200000u

typedef enum {
    CLOCK_SRC_HSI = 0,      /* HSE or PLL did not come up: running on the 16 MHz HSI */
    CLOCK_SRC_PLL_HSE,      /* as configured */
    CLOCK_SRC_EMULATED      /* RCC absent (QEMU): assume the machine's nominal clock */
} stm32_clock_source_t;

typedef struct {
    stm32_clock_source_t source;
    uint32_t sysclk_hz;     /* = HCLK = core clock */
    uint32_t pclk1_hz, pclk2_hz;
    uint32_t tim_apb1_hz, tim_apb2_hz; /* timer kernels: x2 when the APB prescaler is not 1 */
} stm32_clock_result_t;

/* The configuration is within the RM0090 / datasheet limits: VCO input 1-2 MHz,
 * VCO 100-432 MHz, P in {2,4,6,8}, Q 2..15, SYSCLK <= 168 MHz, APB1 <= 42 MHz,
 * APB2 <= 84 MHz, wait states <= 7. stm32_clock_init() stays on the HSI otherwise. */
bool stm32_clock_cfg_valid(const stm32_clock_cfg_t *cfg);
/* PLLCFGR value for cfg (PLLSRC = HSE). */
uint32_t stm32_clock_pllcfgr(const stm32_clock_cfg_t *cfg);
/* SYSCLK the configuration gives, Hz. */
uint32_t stm32_clock_pll_sysclk_hz(const stm32_clock_cfg_t *cfg);
/* Bring the clock tree up; falls back to HSI when a ready bit never comes. */
stm32_clock_result_t stm32_clock_init(rcc_regs_t *rcc, flash_regs_t *flash, pwr_regs_t *pwr, const stm32_clock_cfg_t *cfg);

#endif
