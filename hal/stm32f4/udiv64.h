/* hal/stm32f4/udiv64.h - 64-bit unsigned division by shift and subtract.
 *
 * The drivers compute clock dividers and rates in 64 bits once, at set-up;
 * the C operator would link libgcc's __aeabi_uldivmod / __udivmoddi4 (~0.8 KB
 * of flash) for those few calls. This is the schoolbook binary long division,
 * at most 64 steps (udiv64.c). Division by 0 gives UINT64_MAX (callers check
 * divisors). */
#ifndef HAL_STM32F4_UDIV64_H
#define HAL_STM32F4_UDIV64_H

#include <stdint.h>

uint64_t stm32_udiv64(uint64_t n, uint64_t d);

#endif
