/* hal/stm32f4/cpu.h - the few Cortex-M instructions the drivers need (PM0214 3.12),
 * with no-op stand-ins when a driver is compiled for a host test. */
#ifndef HAL_STM32F4_CPU_H
#define HAL_STM32F4_CPU_H

#include <stdint.h>

#if defined(__arm__)
static inline uint32_t cpu_irq_save(void)
{
    uint32_t primask;
    __asm__ volatile("mrs %0, primask\n\tcpsid i" : "=r"(primask)::"memory");
    return primask;
}
static inline void cpu_irq_restore(uint32_t primask)
{
    __asm__ volatile("msr primask, %0" ::"r"(primask) : "memory");
}
static inline void cpu_irq_enable(void) { __asm__ volatile("cpsie i" ::: "memory"); }
static inline void cpu_dsb(void) { __asm__ volatile("dsb" ::: "memory"); }
static inline void cpu_isb(void) { __asm__ volatile("isb" ::: "memory"); }
static inline void cpu_wfi(void) { __asm__ volatile("wfi" ::: "memory"); }
#else
static inline uint32_t cpu_irq_save(void) { return 0; }
static inline void cpu_irq_restore(uint32_t primask) { (void)primask; }
static inline void cpu_irq_enable(void) {}
static inline void cpu_dsb(void) {}
static inline void cpu_isb(void) {}
static inline void cpu_wfi(void) {}
#endif

#endif
