/* hal/stm32f4/timebase.c - SysTick millisecond interrupt + counter interpolation. */
#include "hal/stm32f4/timebase.h"

#include "hal/stm32f4/cpu.h"

void stm32_timebase_init(stm32_timebase_t *t, systick_regs_t *systick, scb_regs_t *scb, uint32_t cpu_hz)
{
    t->systick = systick;
    t->scb = scb;
    t->ms = 0;
    t->cycles_per_us = cpu_hz / 1000000u;
    if (t->cycles_per_us == 0) t->cycles_per_us = 1;
    t->reload = cpu_hz / 1000u - 1u;  /* 24-bit LOAD: fine up to 16.7 GHz */
    systick->CTRL = 0;
    systick->LOAD = t->reload;
    systick->VAL = 0;
    systick->CTRL = SYSTICK_CTRL_CLKSOURCE | SYSTICK_CTRL_TICKINT | SYSTICK_CTRL_ENABLE;
}

void stm32_timebase_tick(stm32_timebase_t *t)
{
    t->ms++;
}

void stm32_timebase_add_ms(stm32_timebase_t *t, uint32_t ms)
{
    t->ms += ms;
}

/* ms and the down-counter read together: with interrupts off, a tick that is
 * pending but not yet counted means the counter has already wrapped. */
static void snapshot(stm32_timebase_t *t, uint32_t *ms, uint32_t *elapsed)
{
    uint32_t primask = cpu_irq_save();
    uint32_t m = t->ms;
    uint32_t val = t->systick->VAL;
    if (t->scb->ICSR & SCB_ICSR_PENDSTSET) {
        val = t->systick->VAL;
        m++;
    }
    cpu_irq_restore(primask);
    *ms = m;
    *elapsed = val <= t->reload ? t->reload - val : 0u;
}

uint32_t stm32_timebase_us(stm32_timebase_t *t)
{
    uint32_t ms, el;
    snapshot(t, &ms, &el);
    return ms * 1000u + el / t->cycles_per_us;
}

uint32_t stm32_timebase_cycles(stm32_timebase_t *t)
{
    uint32_t ms, el;
    snapshot(t, &ms, &el);
    return ms * (t->reload + 1u) + el;
}
