/* hal/stm32f4/exti.c - rising-edge interrupt and its time stamp (see exti.h). */
#include "hal/stm32f4/exti.h"

void stm32_exti_rising(syscfg_regs_t *syscfg, exti_regs_t *exti, uint8_t port, uint8_t line)
{
    if (line > 15 || port > 8) return;
    uint32_t bit = 1u << line, sh = 4u * (line & 3u);
    exti->IMR &= ~bit;  /* masked while it is set up */
    syscfg->EXTICR[line >> 2] = (syscfg->EXTICR[line >> 2] & ~(0xFu << sh)) | ((uint32_t)port << sh);
    exti->FTSR &= ~bit;
    exti->RTSR |= bit;
    exti->PR = bit;     /* rc_w1: drop an edge from before */
    exti->IMR |= bit;
}

uint8_t stm32_exti_irq(uint8_t line)
{
    if (line <= 4) return (uint8_t)(EXTI0_IRQn + line);
    return line <= 9 ? (uint8_t)EXTI9_5_IRQn : (uint8_t)EXTI15_10_IRQn;
}

bool stm32_exti_take(exti_regs_t *exti, uint8_t line)
{
    uint32_t bit = 1u << (line & 15u);
    if (!(exti->PR & bit)) return false;
    exti->PR = bit;  /* only this line's bit: writing 0 leaves the others pending */
    return true;
}

void stm32_edge_stamp(stm32_edge_stamp_t *s, uint32_t now_us)
{
    s->t_us = now_us;
    s->edges = s->edges + 1u;
}

bool stm32_edge_take(stm32_edge_stamp_t *s, uint32_t *t_us)
{
    uint32_t n, t;
    do {  /* the handler may run between the two reads: take a consistent pair */
        n = s->edges;
        t = s->t_us;
    } while (n != s->edges);
    if (n == s->used) return false;
    s->used = n;
    *t_us = t;
    return true;
}
