/* hal/stm32f4/exti.h - a pin's rising edge as an interrupt, stamped (RM0090 section 12).
 *
 * The IMU's data-ready line (PC4 on the Omnibus F4): SYSCFG routes the port to
 * EXTI line n (EXTICR), the line triggers on the rising edge, the handler
 * stamps the edge with the clock; hal_imu_read then stamps its sample with
 * that time instead of its own, the moment the sample was actually taken. */
#ifndef HAL_STM32F4_EXTI_H
#define HAL_STM32F4_EXTI_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/stm32f4/regs.h"

typedef struct {
    volatile uint32_t t_us;     /* time of the last edge */
    volatile uint32_t edges;    /* edges seen (the handler's count) */
    uint32_t used;              /* edges already given to a sample */
} stm32_edge_stamp_t;

/* Route port (0 = A) to EXTI line (0..15), rising edge, interrupt enabled, stale pending cleared. */
void stm32_exti_rising(syscfg_regs_t *syscfg, exti_regs_t *exti, uint8_t port, uint8_t line);
/* The NVIC line of EXTI line (0..15). */
uint8_t stm32_exti_irq(uint8_t line);
/* Handler body: true (and PR cleared) when the line's edge is what interrupted. */
bool stm32_exti_take(exti_regs_t *exti, uint8_t line);
/* Handler: record an edge at now_us. */
void stm32_edge_stamp(stm32_edge_stamp_t *s, uint32_t now_us);
/* A reader: the newest edge's time if an edge came since the last call (true),
 * else false (*t_us untouched). Safe against the handler running meanwhile. */
bool stm32_edge_take(stm32_edge_stamp_t *s, uint32_t *t_us);

#endif
