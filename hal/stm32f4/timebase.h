/* hal/stm32f4/timebase.h - microsecond clock and cycle counter from SysTick (PM0214 4.5).
 *
 * SysTick counts the core clock down from LOAD to 0 and interrupts once per
 * millisecond; the handler counts milliseconds. DWT's cycle counter is not
 * used: QEMU does not model it. With `qemu -icount shift=N` the core clock,
 * and so this counter, advances a fixed amount per instruction. */
#ifndef HAL_STM32F4_TIMEBASE_H
#define HAL_STM32F4_TIMEBASE_H

#include <stdint.h>

#include "hal/stm32f4/regs.h"

typedef struct {
    systick_regs_t *systick;
    scb_regs_t *scb;
    volatile uint32_t ms;   /* milliseconds since init (the interrupt's count) */
    uint32_t reload;        /* LOAD = cycles per ms - 1 */
    uint32_t cycles_per_us;
} stm32_timebase_t;

void stm32_timebase_init(stm32_timebase_t *t, systick_regs_t *systick, scb_regs_t *scb, uint32_t cpu_hz);
void stm32_timebase_tick(stm32_timebase_t *t);          /* SysTick_Handler body */
/* Count ms milliseconds the interrupt missed (interrupts were off for longer than a
 * period: a flash erase); call with interrupts off. */
void stm32_timebase_add_ms(stm32_timebase_t *t, uint32_t ms);
uint32_t stm32_timebase_us(stm32_timebase_t *t);        /* microseconds, wraps at 2^32 */
uint32_t stm32_timebase_cycles(stm32_timebase_t *t);    /* core cycles, wraps at 2^32 */

#endif
